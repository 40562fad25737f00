//! The estimates the claims use from one result: scalars and within-run differences with the
//! scatter between replicas as their error (ν = K − 1) when the result merges replicas, else
//! the run's batch-means error (inflated where the batch means are correlated); the viscosity
//! points; the batch-independence checks; and how an estimate is written.

use super::BatchCheck;
use super::readings::batch_dof;
use crate::report::input::RunResult;
use crate::report::input::replicas::replica_estimate;
use crate::stats::{
    Estimate, autocorrelation_inflation, batch_mean_estimate, lag1_autocorrelation,
};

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

/// The batch check of `series` (batch means in time order) of `quantity` in `run`.
fn check_series(run: &RunResult, quantity: &str, series: Option<Vec<f64>>) -> BatchCheck {
    let mut check = BatchCheck {
        run: run.name.clone(),
        quantity: quantity.to_string(),
        batch_duration: run.batch_duration,
        batches: run.complete_batches,
        r1: None,
        independent: None,
        autocorrelation_time: "—".to_string(),
        error_inflation: 1.0,
        status: String::new(),
    };
    let Some(series) = series else {
        check.status = match run.origin {
            crate::report::input::Origin::Recording => "not available (recording)".to_string(),
            crate::report::input::Origin::FieldsJson => "no batch means of it".to_string(),
        };
        return check;
    };
    let finite = series.iter().filter(|v| v.is_finite()).count();
    check.batches = finite as u64;
    let Some(r1) = (finite >= 3)
        .then(|| lag1_autocorrelation(&series))
        .flatten()
    else {
        check.status = if finite < 3 {
            "too few batches".to_string()
        } else {
            "no spread in the batch means".to_string()
        };
        return check;
    };
    let independent = r1.abs() < 2.0 / (finite as f64).sqrt();
    check.r1 = Some(r1);
    check.independent = Some(independent);
    check.error_inflation = autocorrelation_inflation(r1);
    check.autocorrelation_time = match run.batch_duration {
        Some(t) if r1 > 0.0 && r1 < 1.0 => format!("≈ {} s", sig(-t / r1.ln())),
        Some(t) if r1 <= 0.0 => format!("< {} s", sig(t)),
        _ if r1 <= 0.0 => "< T_batch".to_string(),
        _ => "?".to_string(),
    };
    check.status = if independent {
        "ok".to_string()
    } else {
        "correlated".to_string()
    };
    check
}

/// The batch check of scalar `quantity` of `run`.
pub fn batch_check(run: &RunResult, quantity: &str) -> BatchCheck {
    let series = run.batch_means.as_ref().and_then(|b| b.column(quantity));
    check_series(run, quantity, series)
}

/// The note on an error inflated by `check`, or empty.
fn inflation_note(check: &BatchCheck) -> String {
    match check.r1 {
        Some(r1) if check.error_inflation > 1.0 => format!(
            "SE ×{:.2} for batch autocorrelation (r1 = {r1:.2})",
            check.error_inflation
        ),
        _ => String::new(),
    }
}

/// The note of an estimate whose error is the scatter between `k` replicas.
fn replica_note(k: f64) -> String {
    format!("error from the scatter of {k} replicas")
}

/// Scalar `name` of `run` as an estimate with its note: the replicas' mean and scatter
/// (ν = K − 1) for a merged result, else the batch-means SE inflated for autocorrelation.
pub fn scalar_estimate(run: &RunResult, name: &str) -> Option<(Estimate, String)> {
    if run.replicas.len() >= 2 {
        let e = replica_estimate(run, |r| r.scalar(name).map(|s| s.value))?;
        return Some((e, replica_note(e.dof + 1.0)));
    }
    let s = run.scalar(name)?;
    let check = batch_check(run, name);
    let estimate = Estimate::new(s.value, s.standard_error, batch_dof(run))
        .with_error_scaled(check.error_inflation);
    let mut note = inflation_note(&check);
    if !estimate.standard_error.is_finite() {
        note = "no standard error (fewer than 2 batches)".to_string();
    } else {
        note = super::claims::join_notes(&[
            "one run: batch-means error (understates the scatter between fillings)".to_string(),
            note,
        ]);
    }
    Some((estimate, note))
}

/// `a − b` within one run: replica by replica for a merged result (mean and scatter of the
/// replicas' differences), else batch by batch when the batch means hold both (SE of the batch
/// differences, inflated for their autocorrelation), else the two SEs as if independent.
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
        if let Some(e) = batch_mean_estimate(&series) {
            let check = check_series(run, &format!("{a} − {b}"), Some(series));
            let mut note = "SE of the batch-by-batch difference".to_string();
            let extra = inflation_note(&check);
            if !extra.is_empty() {
                note = format!("{note}; {extra}");
            }
            return Some((
                Estimate::new(value, e.standard_error * check.error_inflation, e.dof),
                note,
            ));
        }
    }
    let (ea, _) = scalar_estimate(run, a)?;
    let (eb, _) = scalar_estimate(run, b)?;
    Some((
        Estimate::new(value, ea.standard_error.hypot(eb.standard_error), ea.dof),
        "no batch means: SEs combined as if independent".to_string(),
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
