//! Serde helpers writing non-finite f64 as `null` and reading `null` back as NaN (JSON has no
//! NaN or infinity; serde_json would write `null` and then refuse to read it). Infinity is
//! `null` too, so that every number in our JSON is a number or `null` (plot panels and schema
//! validators take nothing else); files written before, with `"inf"` / `"-inf"`, still read.

use serde::{Deserialize, Deserializer, Serializer};

/// Write a finite value as a number, anything else as `null`.
pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        s.serialize_f64(*value)
    } else {
        s.serialize_none()
    }
}

/// Read a number, `null` (NaN) or `"inf"` / `"-inf"` (as written before).
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
        Null(()),
    }
    Ok(match Option::<Repr>::deserialize(d)? {
        Some(Repr::Number(v)) => v,
        Some(Repr::Text(t)) if t == "inf" => f64::INFINITY,
        Some(Repr::Text(t)) if t == "-inf" => f64::NEG_INFINITY,
        _ => f64::NAN,
    })
}
