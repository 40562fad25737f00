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

/// Largest |N|/P for a normal stress difference to count as "nearly zero" (the paper's
/// spheres): 5 % of the pressure of the same cells.
pub const NEAR_ZERO_PRESSURE_FRACTION: f64 = 0.05;

/// A "≈ 0" claim as an equivalence test with margin `margin` (same unit as the estimate):
/// agrees when the whole 95 % interval lies within ±margin, disagrees when the whole interval
/// lies beyond it (|value| > margin for sure), else — an interval that straddles a margin, or
/// an unknown error — inconclusive. The second item says which case applied.
pub fn within_margin_verdict(estimate: &Estimate, margin: f64) -> (Verdict, String) {
    if !estimate.is_usable() || !margin.is_finite() || margin <= 0.0 {
        return (Verdict::Inconclusive, "no error or no margin".to_string());
    }
    let [low, high] = estimate.interval_95();
    if low >= -margin && high <= margin {
        (
            Verdict::Agrees,
            format!(
                "95 % interval inside ±{}",
                crate::report::findings::sig(margin)
            ),
        )
    } else if low > margin || high < -margin {
        (
            Verdict::Disagrees,
            format!(
                "95 % interval beyond ±{}",
                crate::report::findings::sig(margin)
            ),
        )
    } else {
        (
            Verdict::Inconclusive,
            format!(
                "95 % interval straddles ±{}",
                crate::report::findings::sig(margin)
            ),
        )
    }
}

/// A monotone trend against AR, judged by contrasts rather than a line: the endpoint contrast
/// (largest AR − smallest) must have the claimed sign and no step between neighbouring ARs
/// may have the opposite one. Agrees when the endpoint contrast's 95 % interval has the sign
/// and no step's interval has the opposite sign; disagrees when the endpoint contrast or any
/// step has the opposite sign at 95 %; else inconclusive.
pub fn monotone_verdict(endpoint: &Estimate, steps: &[Estimate], claimed: Sign) -> Verdict {
    let end = sign_verdict(endpoint, claimed);
    let against = steps
        .iter()
        .any(|s| sign_verdict(s, claimed) == Verdict::Disagrees);
    if end == Verdict::Disagrees || against {
        Verdict::Disagrees
    } else if end == Verdict::Agrees {
        Verdict::Agrees
    } else {
        Verdict::Inconclusive
    }
}

/// Saturation of a rising quantity: the last step (per unit AR) smaller than the first, while
/// still not falling. Agrees when first − last > 0 at 95 % and the last step is not < 0 at
/// 95 %; disagrees when the last step is < 0 at 95 % (a maximum, not saturation) or
/// first − last < 0 at 95 % (the rise steepens); else inconclusive.
pub fn saturation_verdict(first_minus_last: &Estimate, last_step: &Estimate) -> Verdict {
    let slowing = sign_verdict(first_minus_last, Sign::Positive);
    let falling = sign_verdict(last_step, Sign::Negative) == Verdict::Agrees;
    if falling || slowing == Verdict::Disagrees {
        Verdict::Disagrees
    } else if slowing == Verdict::Agrees {
        Verdict::Agrees
    } else {
        Verdict::Inconclusive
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
        // ≈ 0 within ±0.05: inside, beyond, straddling.
        assert_eq!(
            within_margin_verdict(&e(0.01, 0.005), 0.05).0,
            Verdict::Agrees
        );
        assert_eq!(
            within_margin_verdict(&e(0.2, 0.01), 0.05).0,
            Verdict::Disagrees
        );
        assert_eq!(
            within_margin_verdict(&e(-0.2, 0.01), 0.05).0,
            Verdict::Disagrees
        );
        assert_eq!(
            within_margin_verdict(&e(0.04, 0.01), 0.05).0,
            Verdict::Inconclusive
        );
        assert_eq!(
            within_margin_verdict(&e(0.0, f64::NAN), 0.05).0,
            Verdict::Inconclusive
        );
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

    #[test]
    fn monotone_trends_are_judged_by_contrasts() {
        let e = |v: f64, se: f64| Estimate::new(v, se, 4.0);
        // Falling at both steps: agrees; one step rising clearly: disagrees though the ends fall.
        let falling = [e(-0.05, 0.005), e(-0.04, 0.005)];
        assert_eq!(
            monotone_verdict(&e(-0.09, 0.007), &falling, Sign::Negative),
            Verdict::Agrees
        );
        let kinked = [e(-0.2, 0.005), e(0.1, 0.005)];
        assert_eq!(
            monotone_verdict(&e(-0.1, 0.007), &kinked, Sign::Negative),
            Verdict::Disagrees
        );
        assert_eq!(
            monotone_verdict(&e(0.1, 0.007), &[], Sign::Negative),
            Verdict::Disagrees
        );
        // Ends within the error: inconclusive.
        assert_eq!(
            monotone_verdict(&e(-0.01, 0.05), &[e(-0.01, 0.05)], Sign::Negative),
            Verdict::Inconclusive
        );
    }

    #[test]
    fn saturation_is_a_smaller_last_step_not_a_maximum() {
        let e = |v: f64, se: f64| Estimate::new(v, se, 4.0);
        // First step 0.1 per AR, last 0.01: saturating.
        assert_eq!(
            saturation_verdict(&e(0.09, 0.01), &e(0.01, 0.005)),
            Verdict::Agrees
        );
        // The last step falls: a maximum, however much smaller than the first.
        assert_eq!(
            saturation_verdict(&e(0.15, 0.01), &e(-0.05, 0.005)),
            Verdict::Disagrees
        );
        // The rise steepens.
        assert_eq!(
            saturation_verdict(&e(-0.09, 0.01), &e(0.2, 0.005)),
            Verdict::Disagrees
        );
        assert_eq!(
            saturation_verdict(&e(0.01, 0.05), &e(0.01, 0.05)),
            Verdict::Inconclusive
        );
    }
}
