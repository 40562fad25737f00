//! Serde helpers writing non-finite f64 as `null` and reading `null` back as NaN (JSON has no
//! NaN; serde_json would write `null` and then refuse to read it).

use serde::{Deserialize, Deserializer, Serializer};

/// Write a finite value as a number, anything else as `null`.
pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        s.serialize_f64(*value)
    } else if value.is_infinite() {
        s.serialize_str(if *value > 0.0 { "inf" } else { "-inf" })
    } else {
        s.serialize_none()
    }
}

/// Read a number, `null` (NaN) or `"inf"` / `"-inf"`.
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
