//! Work–precision report (`lscd verify work-precision`): how the error of each
//! observable falls as the time step shrinks, against the wall-clock time each step costs, and
//! the observed order of convergence.
//!
//! Sweeps:
//! - the elastic normal impact (Chung & Ooi test 1, glass), against the Hertz solution: e = 1,
//!   the contact time with the exact constant (see [`hertz_contact_time_exact`]) and the maximum
//!   overlap;
//! - the visco-elastic normal impact (the paper's material) and an oblique impact (the paper's
//!   material, 70° on a fixed sphere), against the same collision at dt = t_c /
//!   [`REFERENCE_STEPS_PER_CONTACT`] (no closed form holds there);
//! - a small dense packing of the paper's spheres sheared by a rough lid, against its own run at
//!   the finest step: packing fraction and mean stress of a control volume at a fixed simulated
//!   time.
//!
//! The step levels are dt = t_c / N with t_c the elastic Hertz contact time of the case (for the
//! packing: the builder's shortest contact time at the scene's impact speed). Errors are relative,
//! |x − x_ref| / |x_ref|. The order is the least-squares slope of ln(error) against ln(dt) over
//! the levels whose error is above round-off ([`ROUNDOFF_FLOOR`]).
//!
//! - falling AR = 5 grains (multisphere bodies): θx (the angle of the long axis to x) and the
//!   mean height at a fixed time, against the finest step.
//!
//! The statistical error of averages against averaging time is a report of its own
//! (`lscd verify statistics`, [`super::statistics`]).

mod collisions;
mod packing;

pub use collisions::{elastic_sweep, oblique_sweep, viscoelastic_sweep};
pub use packing::{
    GRAIN_REFERENCE_STEPS_PER_CONTACT, GrainPileSettings, PackingSettings, grain_pile_sweep,
    packing_sweep,
};

use crate::plot::{LogLogLine, log_log_svg};
use crate::stats::log_log_slope;
use lsc_engine::physics::timestep::hertz_max_overlap;
use serde::Serialize;
use statrs::function::gamma::gamma;
use std::fmt::Write as _;

/// Steps per contact time of the swept levels (dt = t_c / N, halving from level to level).
pub const LEVELS: [f64; 7] = [12.5, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0];
/// Steps per contact time of the fine-dt reference of the collisions without a closed form.
pub const REFERENCE_STEPS_PER_CONTACT: f64 = 25600.0;
/// Relative errors at or below this are round-off and left out of the order fit.
pub const ROUNDOFF_FLOOR: f64 = 1e-12;
/// Most repeats of one collision level when timing it.
const MAX_REPEATS: usize = 1000;
/// Fewest repeats of one collision level when timing it.
const MIN_REPEATS: usize = 5;
/// Levels (the finest ones) of the second, asymptotic order fit.
pub const FINE_FIT_LEVELS: usize = 4;

/// The constant of the exact elastic Hertz contact time t_c = C δ_max / v:
/// C = 2 ∫₀¹ dx / √(1 − x^{5/2}) = (4/5) B(2/5, 1/2) = 2.94328… (the 2.868 of the usual formula
/// is C (15/16)^{2/5} rounded to four digits, 1e-4 off: too coarse to measure convergence).
pub fn hertz_contact_time_constant() -> f64 {
    0.8 * gamma(0.4) * gamma(0.5) / gamma(0.9)
}

/// Exact elastic Hertz contact time, s, for effective mass (kg), radius (m), modulus (Pa) and
/// impact speed (m/s).
pub fn hertz_contact_time_exact(
    effective_mass: f64,
    effective_radius: f64,
    effective_youngs: f64,
    speed: f64,
) -> f64 {
    hertz_contact_time_constant()
        * hertz_max_overlap(effective_mass, effective_radius, effective_youngs, speed)
        / speed
}

/// Least-squares slope of ln(error) against ln(dt) over the points whose error is finite and
/// above [`ROUNDOFF_FLOOR`]; `None` with fewer than three such points. Returns the slope and the
/// number of points used.
pub fn observed_order(dts: &[f64], errors: &[f64]) -> Option<(f64, usize)> {
    let points: Vec<(f64, f64)> = dts
        .iter()
        .zip(errors)
        .filter(|(_, e)| **e > ROUNDOFF_FLOOR)
        .map(|(&dt, &e)| (dt, e))
        .collect();
    log_log_slope(&points, 3)
}

/// One time-step level of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Level {
    /// N of dt = t_c / N.
    pub steps_per_contact: f64,
    /// Time step, s.
    pub dt: f64,
    /// Wall-clock seconds of the stepping loop of one run at this level (median over `repeats`).
    pub wall_seconds: f64,
    /// Runs timed for `wall_seconds`.
    pub repeats: u32,
    /// Set when the stability guard stopped this level (its values are then left out).
    pub stopped_by_guard: Option<String>,
}

/// One observable across the levels of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct ObservableSweep {
    /// Name and unit.
    pub name: String,
    /// The value the errors are measured against.
    pub reference: f64,
    /// Where the reference comes from (formula, or the fine-dt run).
    pub reference_source: String,
    /// Value at each level (`null` in JSON where a level did not run).
    pub values: Vec<f64>,
    /// Relative error at each level.
    pub errors: Vec<f64>,
    /// Observed order of convergence (least-squares slope), if at least three levels are above
    /// round-off.
    pub order: Option<f64>,
    /// Levels used in the order fit.
    pub fitted_levels: usize,
    /// Observed order over the finest [`FINE_FIT_LEVELS`] levels only (the asymptotic range).
    pub order_fine: Option<f64>,
}

impl ObservableSweep {
    fn new(
        name: &str,
        reference: f64,
        reference_source: String,
        values: Vec<f64>,
        dts: &[f64],
    ) -> Self {
        let errors: Vec<f64> = values
            .iter()
            .map(|v| {
                let e = if reference == 0.0 {
                    (v - reference).abs()
                } else {
                    ((v - reference) / reference).abs()
                };
                if e.is_finite() { e } else { f64::INFINITY }
            })
            .collect();
        let fit = observed_order(dts, &errors);
        let fine = |v: &[f64]| v[v.len().saturating_sub(FINE_FIT_LEVELS)..].to_vec();
        let fine_fit = observed_order(&fine(dts), &fine(&errors));
        Self {
            order_fine: fine_fit.map(|f| f.0),
            name: name.to_string(),
            reference,
            reference_source,
            values,
            order: fit.map(|f| f.0),
            fitted_levels: fit.map_or(0, |f| f.1),
            errors,
        }
    }
}

/// One work–precision sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    /// What was simulated.
    pub name: String,
    /// The contact time t_c the levels are fractions of, s.
    pub contact_time: f64,
    /// The levels, coarse to fine.
    pub levels: Vec<Level>,
    /// The observables.
    pub observables: Vec<ObservableSweep>,
    /// Remarks: what is not reported and why, how values are defined.
    pub notes: Vec<String>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct WorkPrecisionReport {
    /// The sweeps.
    pub sweeps: Vec<Sweep>,
    /// Observables of the issue that are not reported, with the reason.
    pub not_reported: Vec<String>,
}

/// What to sweep and how hard to time it.
#[derive(Debug, Clone)]
pub struct WorkPrecisionSettings {
    /// Steps per contact time of the levels; successive levels should halve dt.
    pub levels: Vec<f64>,
    /// Steps per contact time of the fine-dt reference.
    pub reference_steps_per_contact: f64,
    /// A collision level is repeated until its stepping loops add up to this many wall seconds
    /// (5 to 1000 repeats) and timed by the median, to time short runs reliably.
    pub min_wall_seconds: f64,
    /// The packing sweep; `None` leaves it out.
    pub packing: Option<PackingSettings>,
    /// The sweep of falling AR = 5 grains (θx); `None` leaves it out.
    pub grains: Option<GrainPileSettings>,
}

impl Default for WorkPrecisionSettings {
    fn default() -> Self {
        Self {
            levels: LEVELS.to_vec(),
            reference_steps_per_contact: REFERENCE_STEPS_PER_CONTACT,
            min_wall_seconds: 2e-2,
            packing: Some(PackingSettings::default()),
            grains: Some(GrainPileSettings::default()),
        }
    }
}

/// Run every sweep.
pub fn run_work_precision(settings: &WorkPrecisionSettings) -> WorkPrecisionReport {
    // Two spheres gain nothing from parallel passes: time them on one worker thread, where the
    // run time is the integration's rather than the thread pool's.
    let collisions = || {
        vec![
            elastic_sweep(settings),
            viscoelastic_sweep(settings),
            oblique_sweep(settings),
        ]
    };
    let mut sweeps = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool.install(collisions),
        Err(_) => collisions(),
    };
    let mut not_reported = vec![
        "θx in a sheared packing: the sheared packing is of spheres; θx is measured on falling AR = 5 grains"
            .to_string(),
        "statistical error of averages against averaging time: see `lscd verify statistics`"
            .to_string(),
    ];
    if let Some(p) = &settings.packing {
        // Levels at least 8x coarser than the reference, so that its own error stays small.
        let levels: Vec<f64> = settings
            .levels
            .iter()
            .cloned()
            .filter(|n| 8.0 * n <= PACKING_REFERENCE_STEPS_PER_CONTACT)
            .collect();
        match packing_sweep(p, &levels, PACKING_REFERENCE_STEPS_PER_CONTACT) {
            Ok(s) => sweeps.push(s),
            Err(e) => not_reported.push(format!("dense packing sweep: {e}")),
        }
    }
    if let Some(g) = &settings.grains {
        let levels: Vec<f64> = settings
            .levels
            .iter()
            .cloned()
            .filter(|n| 8.0 * n <= GRAIN_REFERENCE_STEPS_PER_CONTACT)
            .collect();
        match grain_pile_sweep(g, &levels, GRAIN_REFERENCE_STEPS_PER_CONTACT) {
            Ok(s) => sweeps.push(s),
            Err(e) => not_reported.push(format!("falling-grain sweep: {e}")),
        }
    }
    WorkPrecisionReport {
        sweeps,
        not_reported,
    }
}

/// Steps per contact time of the packing's reference run (fewer than the collisions': it is a
/// few hundred spheres).
pub const PACKING_REFERENCE_STEPS_PER_CONTACT: f64 = 3200.0;

/// A number for a table: scientific, or "n/a" when not finite.
fn cell(v: f64, width: usize) -> String {
    if v.is_finite() {
        format!("{v:>width$.3e}")
    } else {
        format!("{:>width$}", "n/a")
    }
}

/// The report as text tables: per sweep, the references, then one row per level with dt, the
/// wall-clock time and the relative error of each observable, then the observed orders.
pub fn format_work_precision(report: &WorkPrecisionReport) -> String {
    let mut out = String::new();
    for s in &report.sweeps {
        let _ = writeln!(out, "\n== {} ==", s.name);
        let _ = writeln!(out, "t_c = {:.4e} s; references:", s.contact_time);
        for (k, o) in s.observables.iter().enumerate() {
            let _ = writeln!(
                out,
                "  [{}] {} = {:.6e} ({})",
                k + 1,
                o.name,
                o.reference,
                o.reference_source
            );
        }
        let _ = write!(out, "{:>9} {:>11} {:>11}", "dt", "dt s", "wall s");
        for k in 0..s.observables.len() {
            let _ = write!(out, " {:>11}", format!("err [{}]", k + 1));
        }
        out.push('\n');
        for (i, l) in s.levels.iter().enumerate() {
            let _ = write!(
                out,
                "{:>9} {} {}",
                format!("t_c/{}", l.steps_per_contact),
                cell(l.dt, 11),
                cell(l.wall_seconds, 11)
            );
            for o in &s.observables {
                let _ = write!(out, " {}", cell(o.errors[i], 11));
            }
            if let Some(g) = &l.stopped_by_guard {
                let _ = write!(out, "  (stopped: {g})");
            }
            out.push('\n');
        }
        let _ = write!(out, "{:>9} {:>11} {:>11}", "order", "", "");
        for o in &s.observables {
            match o.order {
                Some(p) => {
                    let _ = write!(out, " {:>11}", format!("{p:.2} ({})", o.fitted_levels));
                }
                None => {
                    let _ = write!(out, " {:>11}", "n/a");
                }
            }
        }
        out.push('\n');
        let _ = write!(
            out,
            "{:>9} {:>11} {:>11}",
            format!("finest {FINE_FIT_LEVELS}"),
            "",
            ""
        );
        for o in &s.observables {
            let text = o
                .order_fine
                .map_or("n/a".to_string(), |p| format!("{p:.2}"));
            let _ = write!(out, " {text:>11}");
        }
        out.push('\n');
        for n in &s.notes {
            let _ = writeln!(out, "  note: {n}");
        }
    }
    let _ = writeln!(
        out,
        "\nerrors are relative to the reference; order = least-squares slope of ln(error) against ln(dt) over \
         the levels (count in brackets) with error above {ROUNDOFF_FLOOR:e}; \"finest {FINE_FIT_LEVELS}\": the same over \
         the {FINE_FIT_LEVELS} finest levels only"
    );
    for n in &report.not_reported {
        let _ = writeln!(out, "not reported: {n}");
    }
    out
}

/// Draw error against wall-clock time (log–log), one line per observable of every sweep, as an
/// SVG document.
pub fn plot_svg(report: &WorkPrecisionReport) -> Result<String, String> {
    // The marker tells the sweep, the colour the line.
    let mut lines: Vec<LogLogLine> = Vec::new();
    for (sweep_index, s) in report.sweeps.iter().enumerate() {
        let short = s.name.split(':').next().unwrap_or(&s.name);
        for o in &s.observables {
            let points: Vec<(f64, f64)> = s
                .levels
                .iter()
                .zip(&o.errors)
                .map(|(l, e)| (l.wall_seconds, *e))
                .filter(|(w, e)| w.is_finite() && *w > 0.0 && e.is_finite() && *e > 0.0)
                .collect();
            if !points.is_empty() {
                lines.push((format!("{short}: {}", o.name), sweep_index, points));
            }
        }
    }
    log_log_svg(
        "work–precision: relative error against wall-clock time of one run",
        "wall-clock time of one run, s (log)",
        "relative error (log)",
        &lines,
    )
}

impl std::fmt::Display for WorkPrecisionReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&format_work_precision(self))
    }
}
