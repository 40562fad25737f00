//! Straight lines through points: weighted least squares through estimates (errors and
//! degrees of freedom by Welch–Satterthwaite), ordinary least squares with errors from the
//! scatter, and the slope of a log–log line (the order of a method, the decay of an error).

use super::estimate::{Estimate, linear_combination};
use serde::Serialize;

/// The means and centred sums of squares of `(x, y)` points, from which the least-squares line
/// follows: slope = sxy / sxx, intercept = ȳ − slope · x̄.
struct CentredSums {
    x_mean: f64,
    y_mean: f64,
    /// Σ (x − x̄)².
    sxx: f64,
    /// Σ (x − x̄)(y − ȳ).
    sxy: f64,
}

impl CentredSums {
    fn of(points: &[(f64, f64)]) -> Self {
        let n = points.len() as f64;
        let x_mean = points.iter().map(|p| p.0).sum::<f64>() / n;
        let y_mean = points.iter().map(|p| p.1).sum::<f64>() / n;
        let sxx = points.iter().map(|p| (p.0 - x_mean).powi(2)).sum();
        let sxy = points.iter().map(|p| (p.0 - x_mean) * (p.1 - y_mean)).sum();
        Self {
            x_mean,
            y_mean,
            sxx,
            sxy,
        }
    }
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
    let CentredSums {
        x_mean,
        y_mean,
        sxx,
        sxy,
    } = CentredSums::of(&used);
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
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

/// Least-squares slope of ln y against ln x over the points whose x and y are finite and
/// positive, with the number of points used; `None` with fewer than `min_points` such points
/// (at least two) or a single x.
pub fn log_log_slope(points: &[(f64, f64)], min_points: usize) -> Option<(f64, usize)> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < min_points.max(2) {
        return None;
    }
    let sums = CentredSums::of(&logs);
    (sums.sxx > 0.0).then(|| (sums.sxy / sums.sxx, logs.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn log_log_slope_recovers_a_power_law() {
        let p: Vec<(f64, f64)> = (1..10)
            .map(|k| (k as f64, 3.0 / (k as f64).sqrt()))
            .collect();
        assert!((log_log_slope(&p, 2).map_or(f64::NAN, |s| s.0) + 0.5).abs() < 1e-12);
        assert!(log_log_slope(&p[..1], 2).is_none());
    }
}
