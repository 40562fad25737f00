//! The statistics behind the report's verdicts: Student-t 95 % intervals with the degrees of
//! freedom of the batch means, Welch–Satterthwaite degrees of freedom for combinations of
//! independent runs, weighted and ordinary least-squares lines, the lag-1 autocorrelation of
//! batch means, and the verdict rules.
//!
//! Everything here is plain arithmetic on `f64` that never panics: undefined inputs (NaN, too
//! few points) give `None` or NaN, which the verdict rules turn into "inconclusive".

use serde::Serialize;

/// Two-sided 95 % quantiles t_{0.975, ν} of Student's t for ν = 1 … 30 degrees of freedom.
const STUDENT_T_975: [f64; 30] = [
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
    2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
    2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
    2.048407, 2.045230, 2.042272,
];

/// The standard normal 0.975 quantile.
const NORMAL_975: f64 = 1.959_963_984_540_054;

/// The two-sided 95 % quantile t_{0.975, ν} of Student's t with `dof` degrees of freedom: the
/// table for ν ≤ 30 (linear in 1/ν between whole ν, so Welch's fractional ν work), the
/// Cornish–Fisher expansion in 1/ν beyond (error below 1e-5 from ν = 30 on), the normal quantile
/// 1.96 for ν = ∞. ν below 1 is taken as 1 (the widest tabulated interval); NaN as ∞ is *not*
/// assumed: NaN gives NaN.
pub fn student_t_975(dof: f64) -> f64 {
    if dof.is_nan() {
        return f64::NAN;
    }
    if dof.is_infinite() {
        return NORMAL_975;
    }
    let nu = dof.max(1.0);
    if nu <= 30.0 {
        let lower = nu.floor();
        let upper = nu.ceil();
        let t_lower = STUDENT_T_975[lower as usize - 1];
        if upper == lower {
            return t_lower;
        }
        let t_upper = STUDENT_T_975[upper as usize - 1];
        let weight = (1.0 / lower - 1.0 / nu) / (1.0 / lower - 1.0 / upper);
        return t_lower + weight * (t_upper - t_lower);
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

/// Lag-1 autocorrelation r₁ = Σ (xₖ − x̄)(xₖ₊₁ − x̄) / Σ (xₖ − x̄)² of a series in time order
/// (non-finite values skipped); `None` with fewer than three values or no spread.
pub fn lag1_autocorrelation(series: &[f64]) -> Option<f64> {
    let x: Vec<f64> = series.iter().copied().filter(|v| v.is_finite()).collect();
    if x.len() < 3 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let denominator: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
    if denominator <= 0.0 {
        return None;
    }
    let numerator: f64 = x.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    Some(numerator / denominator)
}

/// The factor √((1 + r₁)/(1 − r₁)) by which positively correlated batch means understate the
/// standard error (AR(1) model); 1 for r₁ ≤ 0, capped at 10 for r₁ near 1.
pub fn autocorrelation_inflation(r1: f64) -> f64 {
    if r1.is_nan() || r1 <= 0.0 {
        return 1.0;
    }
    ((1.0 + r1) / (1.0 - r1).max(1e-9)).sqrt().min(10.0)
}

/// A straight line y = intercept + slope · x with the estimates of both.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LineFit {
    /// Value at x = 0.
    pub intercept: Estimate,
    /// dy/dx.
    pub slope: Estimate,
    /// χ² per degree of freedom of the weighted fit (NaN with two points; 1 for ordinary
    /// least squares, whose errors come from the scatter).
    pub reduced_chi_squared: f64,
    /// Points used.
    pub points: usize,
}

/// Weighted least-squares line through `(x, y ± SE)` points, weights 1/SE². The coefficients
/// are linear combinations of the yᵢ, so their errors and degrees of freedom follow from
/// [`linear_combination`] (Welch–Satterthwaite over the runs). With three or more points and a
/// χ²/(n − 2) above 1 (scatter beyond the errors) the errors are scaled by √(χ²/(n − 2)) and
/// ν is at most n − 2. Points without a finite positive error are left out; `None` with fewer
/// than two points or a single x.
pub fn weighted_line_fit(points: &[(f64, Estimate)]) -> Option<LineFit> {
    let used: Vec<(f64, Estimate)> = points
        .iter()
        .copied()
        .filter(|(x, e)| x.is_finite() && e.is_usable() && e.standard_error > 0.0)
        .collect();
    if used.len() < 2 {
        return None;
    }
    let weights: Vec<f64> = used
        .iter()
        .map(|(_, e)| 1.0 / e.standard_error.powi(2))
        .collect();
    let total: f64 = weights.iter().sum();
    let x_mean = used
        .iter()
        .zip(&weights)
        .map(|((x, _), w)| w * x)
        .sum::<f64>()
        / total;
    let sxx: f64 = used
        .iter()
        .zip(&weights)
        .map(|((x, _), w)| w * (x - x_mean).powi(2))
        .sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let slope_terms: Vec<(f64, Estimate)> = used
        .iter()
        .zip(&weights)
        .map(|(&(x, e), w)| (w * (x - x_mean) / sxx, e))
        .collect();
    let intercept_terms: Vec<(f64, Estimate)> = used
        .iter()
        .zip(&slope_terms)
        .zip(&weights)
        .map(|((&(_, e), (c, _)), w)| (w / total - x_mean * c, e))
        .collect();
    let mut slope = linear_combination(&slope_terms);
    let mut intercept = linear_combination(&intercept_terms);
    let n = used.len();
    let reduced_chi_squared = if n > 2 {
        let chi2: f64 = used
            .iter()
            .map(|(x, e)| {
                ((e.value - intercept.value - slope.value * x) / e.standard_error).powi(2)
            })
            .sum();
        chi2 / (n - 2) as f64
    } else {
        f64::NAN
    };
    if reduced_chi_squared > 1.0 {
        let factor = reduced_chi_squared.sqrt();
        let cap = (n - 2) as f64;
        slope = Estimate::new(
            slope.value,
            slope.standard_error * factor,
            slope.dof.min(cap),
        );
        intercept = Estimate::new(
            intercept.value,
            intercept.standard_error * factor,
            intercept.dof.min(cap),
        );
    }
    Some(LineFit {
        intercept,
        slope,
        reduced_chi_squared,
        points: n,
    })
}

/// Ordinary least-squares line through `(x, y)` points, errors from the residual scatter with
/// ν = n − 2 (for local values of one run, whose cells have no independent errors), together
/// with the fitted value at `x0` and its error. `None` with fewer than three finite points or
/// a single x.
pub fn ordinary_line_fit(points: &[(f64, f64)], x0: f64) -> Option<(LineFit, Estimate)> {
    let used: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let n = used.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let x_mean = used.iter().map(|p| p.0).sum::<f64>() / nf;
    let y_mean = used.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = used.iter().map(|p| (p.0 - x_mean).powi(2)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = used.iter().map(|p| (p.0 - x_mean) * (p.1 - y_mean)).sum();
    let slope = sxy / sxx;
    let intercept = y_mean - slope * x_mean;
    let residual_variance = used
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum::<f64>()
        / (nf - 2.0);
    let dof = nf - 2.0;
    let fit = LineFit {
        intercept: Estimate::new(
            intercept,
            (residual_variance * (1.0 / nf + x_mean * x_mean / sxx)).sqrt(),
            dof,
        ),
        slope: Estimate::new(slope, (residual_variance / sxx).sqrt(), dof),
        reduced_chi_squared: 1.0,
        points: n,
    };
    let at_x0 = Estimate::new(
        intercept + slope * x0,
        (residual_variance * (1.0 / nf + (x0 - x_mean).powi(2) / sxx)).sqrt(),
        dof,
    );
    Some((fit, at_x0))
}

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
    fn report_weighted_fit_recovers_exact_line() {
        // y = 0.6 − 0.3 / AR on exact data: fitting in x = 1/AR gives a = 0.6, b = −0.3.
        let points: Vec<(f64, Estimate)> = [1.0, 2.0, 3.0, 5.0]
            .iter()
            .map(|ar| (1.0 / ar, Estimate::new(0.6 - 0.3 / ar, 0.01, 9.0)))
            .collect();
        let fit = weighted_line_fit(&points).unwrap_or_else(|| panic!("fit"));
        assert!((fit.intercept.value - 0.6).abs() < 1e-12, "{fit:?}");
        assert!((fit.slope.value + 0.3).abs() < 1e-12, "{fit:?}");
        assert!(fit.reduced_chi_squared < 1e-12);
        let (ols, at) = ordinary_line_fit(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)], 4.0)
            .unwrap_or_else(|| panic!("ols"));
        assert!((ols.slope.value - 2.0).abs() < 1e-12 && (at.value - 9.0).abs() < 1e-12);
        assert!(weighted_line_fit(&points[..1]).is_none());
    }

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

    #[test]
    fn report_autocorrelation_of_batch_means() {
        // Alternating series: r1 < 0, no inflation; a trend: r1 > 0, inflation > 1.
        let alternating = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let r = lag1_autocorrelation(&alternating).unwrap_or(0.0);
        assert!(r < -0.5, "{r}");
        assert_eq!(autocorrelation_inflation(r), 1.0);
        let trend = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let r = lag1_autocorrelation(&trend).unwrap_or(0.0);
        assert!(r > 0.4, "{r}");
        assert!(autocorrelation_inflation(r) > 1.5);
        assert!(lag1_autocorrelation(&[1.0, 2.0]).is_none());
        let b = batch_mean_estimate(&[1.0, 2.0, 3.0]).unwrap_or_else(|| panic!("mean"));
        assert!((b.value - 2.0).abs() < 1e-12 && (b.dof - 2.0).abs() < 1e-12);
        assert!((b.standard_error - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
