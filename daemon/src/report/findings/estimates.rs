//! The estimates the claims use from one result: scalars and within-run differences with the
//! scatter between replicas as their error (ν = K − 1) when the result merges replicas, else
//! the run's batch-means error from blocks of batches at least 10 integrated autocorrelation
//! times long; the viscosity points; the batch checks; and how an estimate is written.

use super::BatchCheck;
use super::readings::batch_dof;
use crate::report::input::RunResult;
use crate::report::input::replicas::replica_estimate;
use crate::stats::{Estimate, batch_mean_estimate};

/// Scalars whose batch independence is checked (the ones the claims use).
pub const CHECKED_QUANTITIES: [&str; 11] = [
    "theta_x_mean",
    "theta_x_band",
    "theta_x_outside_band",
    "packing_fraction_band",
    "packing_fraction_outside_band",
    "surface_depression_band",
    "n1_band",
    "n2_band",
    "n3_band",
    "friction_coefficient_band",
    "viscosity_band",
];

/// Batches of one run merged into blocks of at least the batch length its τ_int asks for
/// (10 τ_int), and the error of the mean from those blocks.
#[derive(Debug, Clone, Copy)]
struct Blocked {
    /// Batches per block.
    merged: u64,
    /// Blocks behind the error.
    blocks: u64,
    /// Standard error of the mean from the block means (NaN below two blocks).
    standard_error: f64,
}

/// `series` (batch means of `batch_duration` s, time order) in blocks of ⌈`needed` /
/// `batch_duration`⌉ batches (the earliest batches that do not fill a block left out: they are
/// nearest the window's start), or the batches as they are without a `needed`.
fn blocked(series: &[f64], batch_duration: Option<f64>, needed: Option<f64>) -> Blocked {
    let finite: Vec<f64> = series.iter().copied().filter(|v| v.is_finite()).collect();
    let merged = match (batch_duration, needed) {
        (Some(t), Some(n)) if t > 0.0 && n.is_finite() && n > t => (n / t).ceil() as u64,
        _ => 1,
    };
    let blocks = finite.len() as u64 / merged;
    let skip = finite.len() - (blocks * merged) as usize;
    let means: Vec<f64> = finite[skip..]
        .chunks(merged as usize)
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    Blocked {
        merged,
        blocks,
        standard_error: batch_mean_estimate(&means).map_or(f64::NAN, |e| e.standard_error),
    }
}

/// The batch check of scalar `quantity` of `run`: its τ_int (from the run's fine series), the
/// batch length that asks for, and the blocks of batches the error is then taken from.
pub fn batch_check(run: &RunResult, quantity: &str) -> BatchCheck {
    let tau = run.autocorrelation.get(quantity);
    let estimated = tau.filter(|t| t.not_estimated.is_none() && t.tau_int.is_finite());
    let mut check = BatchCheck {
        run: run.name.clone(),
        quantity: quantity.to_string(),
        batch_duration: run.batch_duration,
        batches: run.complete_batches,
        tau_int: estimated.map(|t| t.tau_int),
        tau_int_error: estimated.map(|t| t.tau_int_error),
        effective_samples: estimated.map(|t| t.effective_samples),
        batch_needed: estimated.map(|t| t.batch_duration_needed),
        merged: 1,
        blocks: 0,
        status: String::new(),
    };
    let Some(series) = run.batch_means.as_ref().and_then(|b| b.column(quantity)) else {
        check.status = match run.origin {
            crate::report::input::Origin::Recording => "not available (recording)".to_string(),
            crate::report::input::Origin::FieldsJson => "no batch means of it".to_string(),
        };
        return check;
    };
    check.batches = series.iter().filter(|v| v.is_finite()).count() as u64;
    let b = blocked(&series, run.batch_duration, check.batch_needed);
    (check.merged, check.blocks) = (b.merged, b.blocks);
    check.status = match (tau, estimated) {
        (None, _) => {
            "no τ_int in the input (an older fields file): batches taken as independent".to_string()
        }
        (Some(t), None) => format!(
            "τ_int not estimated ({}): no error",
            t.not_estimated.as_deref().unwrap_or("undefined")
        ),
        _ if b.blocks < 2 => "fewer than 2 blocks of 10 τ_int: no error".to_string(),
        _ if b.merged > 1 => format!(
            "batches shorter than 10 τ_int: merged {} by {}",
            b.merged, b.merged
        ),
        _ => "ok: batches ≥ 10 τ_int".to_string(),
    };
    check
}

/// The batch-means error of `series` of one run with the check behind it: blocks of 10 τ_int
/// (τ_int of `quantity`, or the largest of the two of a difference), none when τ_int could not
/// be estimated.
fn single_run_error(run: &RunResult, quantities: &[&str], series: &[f64]) -> (f64, f64, String) {
    let checks: Vec<BatchCheck> = quantities.iter().map(|q| batch_check(run, q)).collect();
    if let Some(c) = checks
        .iter()
        .find(|c| c.status.starts_with("τ_int not estimated"))
    {
        return (f64::NAN, f64::NAN, format!("{}: {}", c.quantity, c.status));
    }
    let needed = checks
        .iter()
        .filter_map(|c| c.batch_needed)
        .fold(None, |m: Option<f64>, n| Some(m.map_or(n, |m| m.max(n))));
    let b = blocked(series, run.batch_duration, needed);
    let dof = if b.blocks >= 2 {
        (b.blocks - 1) as f64
    } else {
        f64::NAN
    };
    let note = match (needed, b.merged) {
        (None, _) => {
            "batch-means error, batches taken as independent (no τ_int in the input)".to_string()
        }
        (Some(_), 1) => format!("batch-means error from {} batches ≥ 10 τ_int", b.blocks),
        (Some(n), m) => format!(
            "batch-means error from {} blocks of {m} batches (≥ 10 τ_int = {} s)",
            b.blocks,
            sig(n)
        ),
    };
    (b.standard_error, dof, note)
}

/// The note of an estimate whose error is the scatter between `k` replicas.
fn replica_note(k: f64) -> String {
    format!("error from the scatter of {k} replicas")
}

/// What every single-run note says first.
const ONE_RUN: &str = "one run (understates the scatter between fillings)";

/// Scalar `name` of `run` as an estimate with its note: the replicas' mean and scatter
/// (ν = K − 1) for a merged result, else the run's value with the batch-means error from
/// blocks of at least 10 τ_int.
pub fn scalar_estimate(run: &RunResult, name: &str) -> Option<(Estimate, String)> {
    if run.replicas.len() >= 2 {
        let e = replica_estimate(run, |r| r.scalar(name).map(|s| s.value))?;
        return Some((e, replica_note(e.dof + 1.0)));
    }
    let s = run.scalar(name)?;
    let Some(series) = run.batch_means.as_ref().and_then(|b| b.column(name)) else {
        // A recording: the mean of the cells' errors, ν = B − 1.
        let e = Estimate::new(s.value, s.standard_error, batch_dof(run));
        let note = if e.standard_error.is_finite() {
            format!("{ONE_RUN}: no batch means, the recorded error")
        } else {
            "no standard error (fewer than 2 batches)".to_string()
        };
        return Some((e, note));
    };
    let (se, dof, note) = single_run_error(run, &[name], &series);
    Some((
        Estimate::new(s.value, se, dof),
        format!("{ONE_RUN}: {note}"),
    ))
}

/// `a − b` within one run: replica by replica for a merged result (mean and scatter of the
/// replicas' differences), else batch by batch when the batch means hold both (blocks of
/// 10 τ_int), else the two errors as if independent.
pub fn paired_difference(run: &RunResult, a: &str, b: &str) -> Option<(Estimate, String)> {
    if run.replicas.len() >= 2 {
        let e = replica_estimate(run, |r| Some(r.scalar(a)?.value - r.scalar(b)?.value))?;
        return Some((e, replica_note(e.dof + 1.0)));
    }
    let (sa, sb) = (run.scalar(a)?, run.scalar(b)?);
    let value = sa.value - sb.value;
    let columns = run
        .batch_means
        .as_ref()
        .and_then(|m| Some((m.column(a)?, m.column(b)?)));
    if let Some((ca, cb)) = columns {
        let series: Vec<f64> = ca.iter().zip(&cb).map(|(x, y)| x - y).collect();
        let (se, dof, note) = single_run_error(run, &[a, b], &series);
        return Some((
            Estimate::new(value, se, dof),
            format!("{ONE_RUN}: batch by batch; {note}"),
        ));
    }
    let (ea, _) = scalar_estimate(run, a)?;
    let (eb, _) = scalar_estimate(run, b)?;
    Some((
        Estimate::new(value, ea.standard_error.hypot(eb.standard_error), ea.dof),
        format!("{ONE_RUN}: no batch means, errors combined as if independent"),
    ))
}

/// Positive (η, I) pairs of the band cells of `run`.
pub fn band_viscosity_points(run: &RunResult) -> Vec<(f64, f64)> {
    let (Some(eta), Some(i)) = (run.cell("viscosity"), run.cell("inertial_number")) else {
        return Vec::new();
    };
    run.band_cells()
        .into_iter()
        .map(|c| (i.at(c), eta.at(c)))
        .filter(|&(i, e)| i.is_finite() && e.is_finite() && i > 0.0 && e > 0.0)
        .collect()
}

/// A number with three significant digits, plain or in exponent form.
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "—".to_string();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// `value ± SE unit [low, high] ν = n`.
pub fn describe(e: &Estimate, unit: &str) -> String {
    let unit = if unit == "1" || unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    if !e.standard_error.is_finite() {
        return format!("{}{unit} (no error)", sig(e.value));
    }
    let [low, high] = e.interval_95();
    format!(
        "{} ± {}{unit} (95 %: [{}, {}], ν = {})",
        sig(e.value),
        sig(e.standard_error),
        sig(low),
        sig(high),
        if e.dof.is_finite() {
            format!("{:.1}", e.dof)
        } else {
            "∞".to_string()
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_shorter_than_ten_tau_are_merged_into_blocks() {
        // 10 batches of 0.5 s, τ_int asking for 1.2 s: blocks of 3 batches, the earliest
        // batch left out, 3 blocks.
        let series: Vec<f64> = (0..10).map(f64::from).collect();
        let b = blocked(&series, Some(0.5), Some(1.2));
        assert_eq!((b.merged, b.blocks), (3, 3));
        // Block means 2, 5, 8: s = 3, SE = √3.
        assert!((b.standard_error - 3f64.sqrt()).abs() < 1e-12, "{b:?}");
        // Long enough batches are used as they are; too few blocks give no error.
        assert_eq!(blocked(&series, Some(0.5), Some(0.4)).merged, 1);
        assert_eq!(blocked(&series, Some(0.5), None).blocks, 10);
        assert!(
            blocked(&series, Some(0.5), Some(4.0))
                .standard_error
                .is_nan()
        );
    }
}
