//! The steady-state check: whether the headline averages still drift between the earlier and the
//! later half of the averaging window.

use serde::Serialize;

/// Headline averages whose drift the steady-state check looks for.
pub(crate) const STEADY_STATE_AVERAGES: [&str; 5] = [
    "theta_x_band",
    "theta_x_outside_band",
    "packing_fraction_band",
    "packing_fraction_outside_band",
    "friction_coefficient_band",
];

/// A drift between the halves of the window larger than this many standard errors of the
/// difference counts as "not steady" (five averages at 3 SE: about 1 % false alarms).
pub const STEADY_STATE_LIMIT: f64 = 3.0;

/// Fewest complete batches for a verdict (two per half).
pub(crate) const STEADY_STATE_MIN_BATCHES: usize = 4;

/// The verdict of the steady-state check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SteadyVerdict {
    /// Fewer than [`STEADY_STATE_MIN_BATCHES`] batches.
    Unknown,
    /// No average drifted by more than [`STEADY_STATE_LIMIT`] standard errors.
    Steady,
    /// Some average did: the window starts too early.
    Drifting,
}

/// One average's two halves of the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HalfComparison {
    /// Name of the average.
    pub name: &'static str,
    /// Mean of the batch values of the first and of the second half.
    pub halves: [f64; 2],
    /// |second − first| over the standard error of the difference.
    pub drift: f64,
}

/// The steady-state check: the batches of the window split into an earlier and a later half,
/// each of [`STEADY_STATE_AVERAGES`] compared between them (a drift still going on when
/// averaging starts shows as a difference of the halves).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyState {
    /// The verdict.
    pub verdict: SteadyVerdict,
    /// Complete batches in each half (an odd one in the middle is left out).
    pub batches_per_half: usize,
    /// The largest drift, standard errors (NaN before a verdict).
    pub largest_drift: f64,
    /// Per average.
    pub averages: Vec<HalfComparison>,
}

impl SteadyState {
    /// Compare the halves of `batches` (values of `names`, batch by batch).
    pub(super) fn check(names: &[&'static str], batches: &[Vec<f64>]) -> Self {
        let half = batches.len() / 2;
        let mut out = Self {
            verdict: SteadyVerdict::Unknown,
            batches_per_half: half,
            largest_drift: f64::NAN,
            averages: Vec::new(),
        };
        if batches.len() < STEADY_STATE_MIN_BATCHES {
            return out;
        }
        let (first, second) = (&batches[..half], &batches[batches.len() - half..]);
        for name in STEADY_STATE_AVERAGES {
            let Some(k) = names.iter().position(|n| *n == name) else {
                continue;
            };
            let mean_and_variance = |part: &[Vec<f64>]| {
                let x: Vec<f64> = part
                    .iter()
                    .map(|b| b[k])
                    .filter(|v| v.is_finite())
                    .collect();
                let n = x.len() as f64;
                let mean = x.iter().sum::<f64>() / n;
                let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
                (mean, var / n)
            };
            let ((m1, v1), (m2, v2)) = (mean_and_variance(first), mean_and_variance(second));
            let drift = (m2 - m1).abs() / (v1 + v2).sqrt();
            if !drift.is_finite() {
                continue;
            }
            out.largest_drift = if out.largest_drift.is_nan() {
                drift
            } else {
                out.largest_drift.max(drift)
            };
            out.averages.push(HalfComparison {
                name,
                halves: [m1, m2],
                drift,
            });
        }
        if !out.averages.is_empty() {
            out.verdict = if out.largest_drift > STEADY_STATE_LIMIT {
                SteadyVerdict::Drifting
            } else {
                SteadyVerdict::Steady
            };
        }
        out
    }
}
