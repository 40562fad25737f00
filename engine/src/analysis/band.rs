//! Shear band and free surface (paper §IV, Ries et al. 2007): the band centre and width per
//! height from an error-function fit of the flow profile `v_x(y)`, and the surface height h(y).

use nalgebra::{Matrix4, Vector4};
use statrs::function::erf::erf;
use std::f64::consts::PI;

/// Result of fitting `v(y) = amplitude · erf((y − centre)/width) + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ErfFit {
    /// Half the velocity jump across the band, m/s.
    pub amplitude: f64,
    /// Velocity at the band centre, m/s.
    pub offset: f64,
    /// Band centre, m.
    pub centre: f64,
    /// Band width W (the 1/e half-width of the strain-rate Gaussian), m, > 0.
    pub width: f64,
    /// Root-mean-square residual, m/s.
    pub rms_residual: f64,
}

/// Least-squares fit (Levenberg–Marquardt) of `v = A erf((y − y_c)/W) + B` to the points
/// `(y, v)` (non-finite points are skipped). `None` with fewer than 5 points, a flat profile, or
/// when the fit does not settle on a finite width inside a few times the y span.
pub(crate) fn fit_erf(points: &[(f64, f64)]) -> Option<ErfFit> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(y, v)| y.is_finite() && v.is_finite())
        .collect();
    if pts.len() < 5 {
        return None;
    }
    let (ymin, ymax) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (vmin, vmax) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let span = ymax - ymin;
    let varies = span > 0.0 && vmax - vmin > 1e-12 * (vmax.abs() + vmin.abs()).max(1e-300);
    if !varies {
        return None;
    }
    // Start: the jump between the extremes, centred where the profile crosses its middle.
    let ordered = {
        let mut p = pts.clone();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    let increasing = ordered[ordered.len() - 1].1 >= ordered[0].1;
    let offset = 0.5 * (vmax + vmin);
    let amplitude = if increasing { 0.5 } else { -0.5 } * (vmax - vmin);
    let centre = ordered
        .windows(2)
        .find(|w| (w[0].1 - offset) * (w[1].1 - offset) <= 0.0 && w[0].1 != w[1].1)
        .map(|w| w[0].0 + (offset - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .unwrap_or(0.5 * (ymin + ymax));
    let mut p = Vector4::new(amplitude, offset, centre, 0.1 * span);
    let cost = |p: &Vector4<f64>| -> f64 {
        pts.iter()
            .map(|&(y, v)| {
                let r = v - (p[0] * erf((y - p[2]) / p[3]) + p[1]);
                r * r
            })
            .sum()
    };
    let mut current = cost(&p);
    let mut lambda = 1e-3;
    for _ in 0..200 {
        let mut jtj = Matrix4::<f64>::zeros();
        let mut jtr = Vector4::<f64>::zeros();
        for &(y, v) in &pts {
            let u = (y - p[2]) / p[3];
            let e = erf(u);
            let g = 2.0 / PI.sqrt() * (-u * u).exp();
            let r = v - (p[0] * e + p[1]);
            let j = Vector4::new(e, 1.0, -p[0] * g / p[3], -p[0] * g * u / p[3]);
            jtj += j * j.transpose();
            jtr += j * r;
        }
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj;
            for k in 0..4 {
                a[(k, k)] *= 1.0 + lambda;
                a[(k, k)] += 1e-300;
            }
            let Some(step) = a.lu().solve(&jtr) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = p + step;
            trial[3] = trial[3].abs().max(1e-6 * span);
            let c = cost(&trial);
            if c.is_finite() && c < current {
                let relative = (current - c) / current.max(1e-300);
                p = trial;
                current = c;
                lambda = (lambda * 0.3).max(1e-12);
                improved = relative > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let fit = ErfFit {
        amplitude: p[0],
        offset: p[1],
        centre: p[2],
        width: p[3],
        rms_residual: (current / pts.len() as f64).sqrt(),
    };
    let sane = [fit.amplitude, fit.offset, fit.centre, fit.width]
        .iter()
        .all(|v| v.is_finite())
        && fit.width > 0.0
        && fit.width < 10.0 * span
        && fit.centre > ymin - span
        && fit.centre < ymax + span;
    sane.then_some(fit)
}

/// Height (m) where the column's packing fraction `phi[k]` at heights `z[k]` (increasing) last
/// falls to `level` going up: the top of the material, linearly interpolated between cell
/// centres. `None` when no cell reaches `level`.
pub fn surface_height(z: &[f64], phi: &[f64], level: f64) -> Option<f64> {
    let top = (0..z.len().min(phi.len()))
        .rev()
        .find(|&k| phi[k] >= level)?;
    if top + 1 >= z.len().min(phi.len()) {
        return Some(z[top]);
    }
    let (p0, p1) = (phi[top], phi[top + 1]);
    let t = if p0 > p1 {
        (p0 - level) / (p0 - p1)
    } else {
        0.0
    };
    Some(z[top] + t.clamp(0.0, 1.0) * (z[top + 1] - z[top]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_matches_known_values() {
        for (x, e) in [
            (0.0, 0.0),
            (0.5, 0.520_499_877_813_046_5),
            (1.0, 0.842_700_792_949_714_9),
            (2.0, 0.995_322_265_018_952_7),
            (-1.5, -0.966_105_146_475_310_7),
            (4.0, 0.999_999_984_582_742_1),
        ] {
            assert!((erf(x) - e).abs() < 2e-7, "erf({x}) = {} vs {e}", erf(x));
        }
    }

    #[test]
    fn erf_fit_recovers_a_noisy_band() {
        let (a, b, c, w) = (0.019, 0.001, 0.012, 0.021);
        let mut seed = 12345u64;
        let points: Vec<(f64, f64)> = (0..50)
            .map(|k| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let noise = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4e-4;
                let y = -0.107 + k as f64 * 0.214 / 49.0;
                (y, a * erf((y - c) / w) + b + noise)
            })
            .collect();
        let fit = fit_erf(&points).unwrap_or_else(|| panic!("no fit"));
        assert!((fit.centre - c).abs() < 5e-4, "{fit:?}");
        assert!((fit.width - w).abs() < 1e-3, "{fit:?}");
        assert!((fit.amplitude - a).abs() < 5e-4, "{fit:?}");
        assert!(fit.rms_residual < 2e-4, "{fit:?}");
        // Decreasing profile, no noise: exact.
        let points: Vec<(f64, f64)> = (0..30)
            .map(|k| {
                let y = k as f64 * 0.01;
                (y, -2.0 * erf((y - 0.13) / 0.04))
            })
            .collect();
        let fit = fit_erf(&points).unwrap_or_else(|| panic!("no fit"));
        assert!(
            (fit.centre - 0.13).abs() < 1e-6 && (fit.width - 0.04).abs() < 1e-6,
            "{fit:?}"
        );
        // Flat or too short: nothing.
        assert!(fit_erf(&[(0.0, 1.0); 10]).is_none());
        assert!(fit_erf(&[(0.0, 1.0), (1.0, 2.0)]).is_none());
        assert!(fit_erf(&[(f64::NAN, 1.0); 10]).is_none());
    }

    #[test]
    fn surface_height_interpolates_the_top() {
        let z = [0.5, 1.5, 2.5, 3.5, 4.5];
        let phi = [0.6, 0.6, 0.6, 0.2, 0.0];
        // 0.3 is crossed three quarters of the way from 2.5 to 3.5.
        let h = surface_height(&z, &phi, 0.3).unwrap_or(f64::NAN);
        assert!((h - 2.5 - 0.75).abs() < 1e-12, "{h}");
        assert_eq!(surface_height(&z, &[0.0; 5], 0.3), None);
        assert_eq!(surface_height(&z, &[0.6; 5], 0.3), Some(4.5));
    }
}
