//! Estimates with their standard errors and degrees of freedom: Student-t 95 % intervals,
//! Welch–Satterthwaite combinations of independent estimates, batch means and their lag-1
//! autocorrelation, and (the engine's) integrated autocorrelation time of a series.
//!
//! Plain arithmetic on `f64` that never panics: undefined inputs (NaN, too few points) give
//! `None` or NaN.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The integrated autocorrelation time of a series (Sokal's automatic windowing, c = 5, with
/// the Madras–Sokal error): the engine's, which writes it into the fields JSON, so that the
/// report and the engine estimate it the same way.
pub use lsc_engine::analysis::average::{
    CannotEstimate, IntegratedAutocorrelation, integrated_autocorrelation_time,
};

/// The standard normal 0.975 quantile (the limit of t_{0.975, ν} for ν → ∞).
const NORMAL_975: f64 = 1.959_963_984_540_054;

/// Degrees of freedom up to which t_{0.975, ν} is statrs's inverse of Student's t; beyond, the
/// Cornish–Fisher expansion in 1/ν (error below 1e-5 from ν = 30 on, and exact in the limit),
/// since statrs's inversion loses digits for large ν (1e-4 at ν = 1e6) and does not return for
/// ν ≥ 1e9 or ∞.
const STATRS_DOF_LIMIT: f64 = 30.0;

/// The two-sided 95 % quantile t_{0.975, ν} of Student's t with `dof` degrees of freedom, for
/// fractional ν too (Welch–Satterthwaite): statrs's inverse CDF up to ν = 30, the
/// Cornish–Fisher expansion beyond, the normal quantile 1.96 for ν = ∞. ν below 1 is taken as 1
/// (the widest interval used); NaN as ∞ is *not* assumed: NaN gives NaN.
pub fn student_t_975(dof: f64) -> f64 {
    if dof.is_nan() {
        return f64::NAN;
    }
    if dof.is_infinite() {
        return NORMAL_975;
    }
    let nu = dof.max(1.0);
    if nu <= STATRS_DOF_LIMIT {
        return StudentsT::new(0.0, 1.0, nu).map_or(f64::NAN, |t| t.inverse_cdf(0.975));
    }
    let z = NORMAL_975;
    let (z3, z5, z7, z9) = (z.powi(3), z.powi(5), z.powi(7), z.powi(9));
    z + (z3 + z) / (4.0 * nu)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * nu.powi(2))
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * nu.powi(3))
        + (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z) / (92160.0 * nu.powi(4))
}

/// A measured value with its standard error and the degrees of freedom of that error (B − 1 for
/// B batch means; ∞ for an error taken as exact).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The value, in the unit of the quantity.
    pub value: f64,
    /// Its standard error, same unit (NaN when unknown).
    pub standard_error: f64,
    /// Degrees of freedom of the standard error.
    pub dof: f64,
}

impl Estimate {
    /// An estimate of `value` ± `standard_error` with `dof` degrees of freedom.
    pub fn new(value: f64, standard_error: f64, dof: f64) -> Self {
        Self {
            value,
            standard_error,
            dof,
        }
    }

    /// Half-width of the 95 % interval, t_{0.975, ν} × SE (NaN when the SE is unknown).
    pub fn half_width_95(&self) -> f64 {
        student_t_975(self.dof) * self.standard_error
    }

    /// The 95 % interval [value − h, value + h] (NaN ends when unknown).
    pub fn interval_95(&self) -> [f64; 2] {
        let h = self.half_width_95();
        [self.value - h, self.value + h]
    }

    /// True when the value and a finite, non-negative error are known.
    pub fn is_usable(&self) -> bool {
        self.value.is_finite() && self.standard_error.is_finite() && self.standard_error >= 0.0
    }

    /// The same estimate with the error multiplied by `factor` (e.g. for autocorrelation).
    pub fn with_error_scaled(self, factor: f64) -> Self {
        Self {
            standard_error: self.standard_error * factor,
            ..self
        }
    }
}

/// The estimate of Σ cᵢ xᵢ for independent estimates xᵢ: SE² = Σ cᵢ² SEᵢ² and the
/// Welch–Satterthwaite degrees of freedom ν = (Σ cᵢ² SEᵢ²)² / Σ (cᵢ² SEᵢ²)² / νᵢ. With one term
/// (or all others exact) ν is that term's ν. An empty sum is 0 ± 0 with ν = ∞.
pub fn linear_combination(terms: &[(f64, Estimate)]) -> Estimate {
    let value = terms.iter().map(|(c, e)| c * e.value).sum();
    let variance: f64 = terms
        .iter()
        .map(|(c, e)| (c * e.standard_error).powi(2))
        .sum();
    let denominator: f64 = terms
        .iter()
        .map(|(c, e)| {
            let v = (c * e.standard_error).powi(2);
            if v == 0.0 { 0.0 } else { v * v / e.dof }
        })
        .sum();
    let dof = if denominator > 0.0 {
        variance * variance / denominator
    } else if variance == 0.0 {
        terms
            .iter()
            .map(|(_, e)| e.dof)
            .fold(f64::INFINITY, f64::min)
    } else {
        f64::NAN
    };
    Estimate::new(value, variance.sqrt(), dof)
}

/// The difference `a − b` of two independent estimates (Welch).
pub fn difference(a: Estimate, b: Estimate) -> Estimate {
    linear_combination(&[(1.0, a), (-1.0, b)])
}

/// Mean, standard error s/√B and ν = B − 1 of batch means (non-finite values skipped); `None`
/// with fewer than two finite values.
pub fn batch_mean_estimate(batch_means: &[f64]) -> Option<Estimate> {
    let x: Vec<f64> = batch_means
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    if x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let variance = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    Some(Estimate::new(mean, (variance / n).sqrt(), n - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_t_quantiles_match_tables() {
        for (dof, expected) in [
            (1.0, 12.71),
            (2.0, 4.303),
            (4.0, 2.776),
            (9.0, 2.262),
            (30.0, 2.042),
            (f64::INFINITY, 1.96),
        ] {
            let t = student_t_975(dof);
            assert!(
                (t - expected).abs() < 5e-3,
                "t(0.975, {dof}) = {t}, expected {expected}"
            );
        }
        // Beyond the table: Cornish–Fisher against the tabulated t(0.975, 60) = 2.000298 and
        // t(0.975, 120) = 1.979930.
        assert!((student_t_975(60.0) - 2.000298).abs() < 1e-4);
        assert!((student_t_975(120.0) - 1.979930).abs() < 1e-4);
        // Continuous across the table's end, monotone in between.
        assert!((student_t_975(30.0) - student_t_975(30.000001)).abs() < 1e-4);
        let t = student_t_975(2.5);
        assert!(t < student_t_975(2.0) && t > student_t_975(3.0));
        assert!(student_t_975(f64::NAN).is_nan());
    }

    #[test]
    fn report_welch_dof_of_two_equal_runs() {
        // Two estimates with equal errors and ν = 4 each: ν = (2s²)² / (2 s⁴/4) = 8.
        let a = Estimate::new(1.0, 0.1, 4.0);
        let d = difference(a, Estimate::new(0.5, 0.1, 4.0));
        assert!((d.value - 0.5).abs() < 1e-12);
        assert!((d.standard_error - 0.1 * 2f64.sqrt()).abs() < 1e-12);
        assert!((d.dof - 8.0).abs() < 1e-9);
    }

    #[test]
    fn report_batch_means_give_mean_error_and_dof() {
        let b = batch_mean_estimate(&[1.0, 2.0, 3.0]).unwrap_or_else(|| panic!("mean"));
        assert!((b.value - 2.0).abs() < 1e-12 && (b.dof - 2.0).abs() < 1e-12);
        assert!((b.standard_error - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!(batch_mean_estimate(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn report_integrated_autocorrelation_time_is_the_engines() {
        // An alternating series: ρ(1) = −39/40, so τ_int(1) = ½ + ρ(1) < 0 already meets
        // M ≥ 5 τ_int at M = 1 (anti-correlated: its mean is better known than white noise's);
        // 40 points are enough, 6 batch means are not.
        let alternating: Vec<f64> = (0..40).map(|k| f64::from(k % 2)).collect();
        let e = integrated_autocorrelation_time(&alternating).unwrap_or_else(|e| panic!("{e}"));
        assert!((e.tau_steps - (0.5 - 39.0 / 40.0)).abs() < 1e-12, "{e:?}");
        assert_eq!(e.window, 1);
        assert_eq!(
            integrated_autocorrelation_time(&alternating[..6]),
            Err(CannotEstimate::TooFewPoints)
        );
    }
}
