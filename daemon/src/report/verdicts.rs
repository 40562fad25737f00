//! The verdict rules of the report: how a measured [`Estimate`] compares with a claim of the
//! paper (its sign, a value near zero, a value within a tolerance), by its 95 % interval.

use crate::stats::Estimate;
use serde::Serialize;

/// How a measurement compares with a claim of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The 95 % interval supports the claim.
    Agrees,
    /// The 95 % interval contradicts the claim.
    Disagrees,
    /// The interval is too wide (or the error unknown) to decide.
    Inconclusive,
    /// The inputs lack what the claim needs (e.g. an aspect ratio).
    NotMeasured,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Agrees => "agrees",
            Self::Disagrees => "disagrees",
            Self::Inconclusive => "inconclusive",
            Self::NotMeasured => "not measured",
        })
    }
}

/// The sign the paper claims for a quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sign {
    /// Claimed > 0.
    Positive,
    /// Claimed < 0.
    Negative,
}

/// A sign claim: agrees when the whole 95 % interval has the claimed sign, disagrees when it
/// has the opposite sign, else (or with an unknown error) inconclusive.
pub fn sign_verdict(estimate: &Estimate, claimed: Sign) -> Verdict {
    if !estimate.is_usable() {
        return Verdict::Inconclusive;
    }
    let [low, high] = estimate.interval_95();
    let (all_positive, all_negative) = (low > 0.0, high < 0.0);
    match (claimed, all_positive, all_negative) {
        (Sign::Positive, true, _) | (Sign::Negative, _, true) => Verdict::Agrees,
        (Sign::Positive, _, true) | (Sign::Negative, true, _) => Verdict::Disagrees,
        _ => Verdict::Inconclusive,
    }
}

/// Largest half-width of the 95 % interval, as a fraction of the reference magnitude, for a
/// "≈ 0" claim to count as resolved.
pub const NEAR_ZERO_RESOLUTION: f64 = 0.25;

/// Largest |value| + half-width, as a fraction of the reference magnitude, for a value whose
/// interval excludes 0 still to count as "nearly zero".
pub const NEAR_ZERO_SMALL: f64 = 0.1;

/// A "≈ 0" claim against `reference` (the magnitude of the same quantity where the paper finds
/// it large): agrees when the 95 % interval contains 0 and its half-width is at most
/// [`NEAR_ZERO_RESOLUTION`] × |reference|, or when it excludes 0 but lies within
/// ±[`NEAR_ZERO_SMALL`] × |reference|; inconclusive when it contains 0 but is wider; disagrees
/// when it excludes 0 and reaches beyond that. The second item says which case applied.
pub fn near_zero_verdict(estimate: &Estimate, reference: f64) -> (Verdict, String) {
    if !estimate.is_usable() || !reference.is_finite() || reference == 0.0 {
        return (
            Verdict::Inconclusive,
            "no error or no reference magnitude".to_string(),
        );
    }
    let scale = reference.abs();
    let h = estimate.half_width_95();
    let contains_zero = estimate.value.abs() <= h;
    let relative = (estimate.value.abs() + h) / scale;
    if contains_zero && h <= NEAR_ZERO_RESOLUTION * scale {
        (
            Verdict::Agrees,
            format!(
                "interval contains 0, half-width {:.0} % of the reference",
                100.0 * h / scale
            ),
        )
    } else if contains_zero {
        (
            Verdict::Inconclusive,
            format!(
                "interval contains 0 but its half-width is {:.0} % of the reference (> {:.0} %)",
                100.0 * h / scale,
                100.0 * NEAR_ZERO_RESOLUTION
            ),
        )
    } else if relative <= NEAR_ZERO_SMALL {
        (
            Verdict::Agrees,
            format!(
                "nonzero at this error, but |value| + half-width is only {:.0} % of the reference",
                100.0 * relative
            ),
        )
    } else {
        (
            Verdict::Disagrees,
            format!(
                "interval excludes 0 and reaches {:.0} % of the reference",
                100.0 * relative
            ),
        )
    }
}

/// A claim that a quantity is about `paper` (a number read off the paper, taken as ±`tolerance`
/// relative): disagrees when the 95 % interval misses [paper(1 − tol), paper(1 + tol)];
/// agrees when it meets it and is no wider than that band (half-width ≤ tol × |paper|);
/// inconclusive when it meets it only by being wide, or the error is unknown.
pub fn value_verdict(estimate: &Estimate, paper: f64, tolerance: f64) -> Verdict {
    if !estimate.is_usable() {
        return Verdict::Inconclusive;
    }
    let [low, high] = estimate.interval_95();
    let band = tolerance * paper.abs();
    let meets = high >= paper - band && low <= paper + band;
    if !meets {
        Verdict::Disagrees
    } else if estimate.half_width_95() <= band {
        Verdict::Agrees
    } else {
        Verdict::Inconclusive
    }
}

/// The claims' verdicts combined into one: disagrees if any disagrees, agrees if all agree,
/// not measured if all are, else inconclusive.
pub fn all_of(verdicts: &[Verdict]) -> Verdict {
    if verdicts.contains(&Verdict::Disagrees) {
        Verdict::Disagrees
    } else if !verdicts.is_empty() && verdicts.iter().all(|v| *v == Verdict::Agrees) {
        Verdict::Agrees
    } else if !verdicts.is_empty() && verdicts.iter().all(|v| *v == Verdict::NotMeasured) {
        Verdict::NotMeasured
    } else {
        Verdict::Inconclusive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_verdicts_follow_the_interval() {
        // 3 batches: ν = 2, t = 4.303.
        let e = |v: f64, se: f64| Estimate::new(v, se, 2.0);
        assert_eq!(sign_verdict(&e(1.0, 0.2), Sign::Positive), Verdict::Agrees);
        assert_eq!(
            sign_verdict(&e(1.0, 0.2), Sign::Negative),
            Verdict::Disagrees
        );
        // 1 − 4.303 × 0.25 < 0: the interval straddles 0.
        assert_eq!(
            sign_verdict(&e(1.0, 0.25), Sign::Positive),
            Verdict::Inconclusive
        );
        assert_eq!(
            sign_verdict(&e(1.0, f64::NAN), Sign::Positive),
            Verdict::Inconclusive
        );
        assert_eq!(near_zero_verdict(&e(0.01, 0.01), 1.0).0, Verdict::Agrees);
        assert_eq!(
            near_zero_verdict(&e(0.01, 0.2), 1.0).0,
            Verdict::Inconclusive
        );
        assert_eq!(near_zero_verdict(&e(0.5, 0.01), 1.0).0, Verdict::Disagrees);
        assert_eq!(near_zero_verdict(&e(0.05, 0.001), 1.0).0, Verdict::Agrees);
        let paper = 0.15 * std::f64::consts::PI;
        assert_eq!(value_verdict(&e(paper, 0.001), paper, 0.1), Verdict::Agrees);
        assert_eq!(
            value_verdict(&e(2.0 * paper, 0.001), paper, 0.1),
            Verdict::Disagrees
        );
        assert_eq!(
            value_verdict(&e(paper, 0.1), paper, 0.1),
            Verdict::Inconclusive
        );
        assert_eq!(
            all_of(&[Verdict::Agrees, Verdict::Inconclusive]),
            Verdict::Inconclusive
        );
        assert_eq!(all_of(&[Verdict::Agrees, Verdict::Agrees]), Verdict::Agrees);
    }
}
