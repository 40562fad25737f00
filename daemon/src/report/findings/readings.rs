//! What the claims read off one run, in the paper's own terms: θx in and outside the band from
//! the z-averaged profile θx(y), the normal stress differences over the band above the bottom
//! 2 d, N/P, μ as the slope of τ(P), σxx at a given τ, and the ln η–ln I slope; each as a
//! [`Reading`] of one run, turned into an [`Estimate`] by [`estimate_of`]: from the scatter
//! between replicas when the result merges two or more, else from the run's own error where it
//! has an honest one.

use crate::report::input::RunResult;
use crate::report::input::replicas::replica_estimate;
use crate::stats::{Estimate, ordinary_line_fit};

/// Depth above the floor, in grain diameters d_p, below which the band's cells are left out
/// of the normal stress differences the verdicts use: the layers that order against the floor
/// (N of ±100 Pa alternating in sign from one layer to the next on every floor tried).
pub const FLOOR_LAYERS_DIAMETERS: f64 = 2.0;

/// Cells of the θx(y) profile next to each side wall left out of the plateau (the wall layers).
pub const WALL_PROFILE_CELLS: usize = 2;

/// Distance from the band centre, in band widths W (the erf fit's), beyond which θx(y) counts
/// as the plateau outside the band.
pub const PLATEAU_BAND_WIDTHS: f64 = 2.0;

/// One number read off one run, with the standard error the run alone gives (None where it
/// gives none worth using: fits over cells whose errors are correlated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// The value, SI.
    pub value: f64,
    /// The run's own standard error (batch means), SI.
    pub own_error: Option<f64>,
}

impl Reading {
    fn new(value: f64, own_error: Option<f64>) -> Option<Self> {
        value.is_finite().then_some(Self { value, own_error })
    }
}

/// Degrees of freedom of a single run's batch-means errors, B − 1 (NaN below two batches).
pub fn batch_dof(run: &RunResult) -> f64 {
    if run.complete_batches >= 2 {
        (run.complete_batches - 1) as f64
    } else {
        f64::NAN
    }
}

/// The estimate of `read` on `run`, with a note on where its error comes from: the scatter
/// between its replicas (ν = K − 1) when it merges two or more; else the run's own error
/// (ν = B − 1, which batch means of one run understate) or, without one, no error at all.
pub fn estimate_of(
    run: &RunResult,
    read: impl Fn(&RunResult) -> Option<Reading>,
) -> Option<(Estimate, String)> {
    if run.replicas.len() >= 2 {
        let e = replica_estimate(run, |r| read(r).map(|x| x.value))?;
        return Some((
            e,
            format!("error from the scatter of {} replicas", e.dof + 1.0),
        ));
    }
    let reading = read(run)?;
    Some(match reading.own_error {
        Some(se) if se.is_finite() && se >= 0.0 => (
            Estimate::new(reading.value, se, batch_dof(run)),
            "one run: batch-means error (understates the scatter between fillings)".to_string(),
        ),
        _ => (
            Estimate::new(reading.value, f64::NAN, f64::NAN),
            "one run: no error without replicas (cells are not independent)".to_string(),
        ),
    })
}

/// θx read off the z-averaged profile θx(y): the minimum within the band and the mean of the
/// plateau away from the band and the walls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThetaProfile {
    /// min θx(y) over the columns within half a band width of the band centre, rad.
    pub band: Reading,
    /// Mean θx(y) over the columns ≥ [`PLATEAU_BAND_WIDTHS`] W from the centre and not among
    /// the [`WALL_PROFILE_CELLS`] next to a wall, rad.
    pub outside: Reading,
}

/// The band's centre and erf width W at the highest row with a fit, m.
fn band_at_surface(run: &RunResult) -> Option<(f64, f64)> {
    let (centre, width) = (
        run.z_profiles.get("band_centre")?,
        run.z_profiles.get("band_width")?,
    );
    (0..centre.value.len())
        .rev()
        .map(|k| (centre.at(k), width.at(k)))
        .find(|(c, w)| c.is_finite() && w.is_finite() && *w > 0.0)
}

/// [`ThetaProfile`] of `run` (None without the profile, the band fit or plateau columns).
pub fn theta_profile(run: &RunResult) -> Option<ThetaProfile> {
    let profile = run.y_profiles.get("theta_x_profile")?;
    let (centre, width) = band_at_surface(run)?;
    let y = run.y_centres();
    let ny = y.len().min(profile.value.len());
    let cell = run
        .y_edges
        .get(1)
        .zip(run.y_edges.first())
        .map(|(b, a)| b - a)?;
    let half = (0.5 * width).max(0.5 * cell);
    let band = (0..ny)
        .filter(|&k| (y[k] - centre).abs() <= half && profile.at(k).is_finite())
        .min_by(|&a, &b| profile.at(a).total_cmp(&profile.at(b)))?;
    let plateau: Vec<usize> = (WALL_PROFILE_CELLS..ny.saturating_sub(WALL_PROFILE_CELLS))
        .filter(|&k| (y[k] - centre).abs() >= PLATEAU_BAND_WIDTHS * width)
        .filter(|&k| profile.at(k).is_finite())
        .collect();
    if plateau.is_empty() {
        return None;
    }
    let n = plateau.len() as f64;
    let mean = plateau.iter().map(|&k| profile.at(k)).sum::<f64>() / n;
    // The columns' errors are correlated: their mean, not mean/√n, bounds the plateau's.
    let error = plateau.iter().map(|&k| profile.error_at(k)).sum::<f64>() / n;
    Some(ThetaProfile {
        band: Reading::new(profile.at(band), Some(profile.error_at(band)))?,
        outside: Reading::new(mean, Some(error))?,
    })
}

/// The band cells the normal stress differences use: above [`FLOOR_LAYERS_DIAMETERS`] d_p
/// when `above_floor_layers` and the run knows d_p, else all of them. The second item says
/// which.
pub fn stress_cells(run: &RunResult, above_floor_layers: bool) -> (Vec<usize>, &'static str) {
    let band = run.band_cells();
    match (above_floor_layers, run.wall_sphere_diameter) {
        (true, Some(d)) => {
            let z = run.z_centres();
            let ny = run.ny().max(1);
            let cells = band
                .into_iter()
                .filter(|&c| {
                    z.get(c / ny)
                        .is_some_and(|&zc| zc >= FLOOR_LAYERS_DIAMETERS * d)
                })
                .collect();
            (cells, "band above the bottom 2 d")
        }
        (true, None) => (band, "whole band (the input does not give d_p)"),
        (false, _) => (band, "whole band"),
    }
}

/// Mean of cell field `name` over `cells` with the mean of the cell errors (an upper bound of
/// the error of the mean, the cells being correlated).
fn cell_mean(run: &RunResult, name: &str, cells: &[usize]) -> Option<Reading> {
    let field = run.cell(name)?;
    let used: Vec<usize> = cells
        .iter()
        .copied()
        .filter(|&c| field.at(c).is_finite())
        .collect();
    if used.is_empty() {
        return None;
    }
    let n = used.len() as f64;
    let value = used.iter().map(|&c| field.at(c)).sum::<f64>() / n;
    let error = used.iter().map(|&c| field.error_at(c)).sum::<f64>() / n;
    Reading::new(value, Some(error))
}

/// The band mean of normal stress difference `n` (`n1`, `n2`, `n3`), Pa.
pub fn normal_stress(run: &RunResult, n: &str, above_floor_layers: bool) -> Option<Reading> {
    let (cells, _) = stress_cells(run, above_floor_layers);
    cell_mean(run, n, &cells)
}

/// The band mean of `n` over the band mean of the pressure of the same cells (N/P).
pub fn normal_stress_ratio(run: &RunResult, n: &str, above_floor_layers: bool) -> Option<Reading> {
    let (cells, _) = stress_cells(run, above_floor_layers);
    let (stress, pressure) = (
        cell_mean(run, n, &cells)?,
        cell_mean(run, "pressure", &cells)?,
    );
    if pressure.value <= 0.0 {
        return None;
    }
    Reading::new(
        stress.value / pressure.value,
        stress.own_error.map(|e| e / pressure.value),
    )
}

/// (x, y) of cell fields `x` and `y` over the band cells, finite pairs only.
fn band_pairs(run: &RunResult, x: &str, y: &str) -> Vec<(f64, f64)> {
    let (Some(fx), Some(fy)) = (run.cell(x), run.cell(y)) else {
        return Vec::new();
    };
    run.band_cells()
        .into_iter()
        .map(|c| (fx.at(c), fy.at(c)))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect()
}

/// μ as the paper's Fig. 6a reads it: the least-squares slope of τ against P over the band
/// cells (no error of its own: the cells are not independent).
pub fn friction_slope(run: &RunResult) -> Option<Reading> {
    let (fit, _) = ordinary_line_fit(&band_pairs(run, "pressure", "shear_stress"), 0.0)?;
    Reading::new(fit.slope.value, None)
}

/// μ as the band mean of the cells' τ/P, with the run's batch-means error.
pub fn friction_mean_ratio(run: &RunResult) -> Option<Reading> {
    let s = run.scalar("friction_coefficient_band")?;
    Reading::new(s.value, Some(s.standard_error))
}

/// σxx at shear stress `tau_ref` Pa, from the least-squares line of σxx against τ over the band
/// cells.
pub fn sigma_xx_at(run: &RunResult, tau_ref: f64) -> Option<Reading> {
    let (_, at) = ordinary_line_fit(&band_pairs(run, "shear_stress", "stress_xx"), tau_ref)?;
    Reading::new(at.value, None)
}

/// The median τ of the band cells of `runs` together, Pa: a shear stress every run reaches.
pub fn common_shear_stress(runs: &[&RunResult]) -> Option<f64> {
    let mut all: Vec<f64> = runs
        .iter()
        .flat_map(|r| band_pairs(r, "shear_stress", "shear_stress"))
        .map(|p| p.0)
        .collect();
    if all.is_empty() {
        return None;
    }
    all.sort_by(f64::total_cmp);
    Some(all[all.len() / 2])
}

/// (ln I, ln η) of the band cells with positive η and I.
pub fn log_viscosity_points(run: &RunResult) -> Vec<(f64, f64)> {
    super::estimates::band_viscosity_points(run)
        .into_iter()
        .map(|(i, e)| (i.ln(), e.ln()))
        .collect()
}

/// The slope of ln η against ln I over the band cells.
pub fn viscosity_slope(run: &RunResult) -> Option<Reading> {
    let (fit, _) = ordinary_line_fit(&log_viscosity_points(run), 0.0)?;
    Reading::new(fit.slope.value, None)
}

/// The slope the same cells give for a rate-independent friction (η = μ d √(ρP) / I with μ
/// constant): of ln(√P / I) against ln I. −1 where P is the same in every cell.
pub fn rate_independent_viscosity_slope(run: &RunResult) -> Option<Reading> {
    let (Some(i), Some(p), Some(eta)) = (
        run.cell("inertial_number"),
        run.cell("pressure"),
        run.cell("viscosity"),
    ) else {
        return None;
    };
    let points: Vec<(f64, f64)> = run
        .band_cells()
        .into_iter()
        .filter(|&c| i.at(c) > 0.0 && p.at(c) > 0.0 && eta.at(c) > 0.0)
        .map(|c| (i.at(c).ln(), 0.5 * p.at(c).ln() - i.at(c).ln()))
        .collect();
    let (fit, _) = ordinary_line_fit(&points, 0.0)?;
    Reading::new(fit.slope.value, None)
}

/// ln η at ln I = `log_i_ref` from the run's ln η–ln I line.
pub fn log_viscosity_at(run: &RunResult, log_i_ref: f64) -> Option<Reading> {
    let (_, at) = ordinary_line_fit(&log_viscosity_points(run), log_i_ref)?;
    Reading::new(at.value, None)
}
