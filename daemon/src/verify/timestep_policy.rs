//! Is the shear phase's time step safe? (`lscd verify time-step-policy`): the same settled bed
//! of a sheared cell run on with the filling's step and with the step `dt = "auto"` chooses when
//! the walls start; the band averages of φ, μ and θx of the two runs are compared with their
//! batch-means standard errors. A control run with the filling's step made longer by one part
//! in 1e9 (the same physics to 1e-9, a different trajectory) shows how far the chaos of the
//! trajectory alone moves the averages in those units.

use super::statistics::{HEADLINES, shear_and_average};
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::Scene;
use serde::Serialize;
use std::fmt::Write as _;

/// The band averages compared.
pub const COMPARED: [&str; 3] = [
    "packing_fraction_band",
    "friction_coefficient_band",
    "theta_x_band",
];

/// How much longer the control run's step is than the filling's (relative): far too little to
/// change the physics, enough to give another trajectory of the chaotic flow.
pub const CONTROL_STRETCH: f64 = 1e-9;

/// How the comparison is made.
#[derive(Debug, Clone)]
pub struct PolicySettings {
    /// The sheared scene (a cell, `dt = "auto"`).
    pub scene: Scene,
    /// Shear before averaging, s.
    pub warm_up: f64,
    /// Averaging time of each run, s.
    pub averaging: f64,
    /// Batch length of the standard errors, s.
    pub batch_duration: f64,
    /// Sample every this many steps (of the filling's step; the longer step samples as often in
    /// simulated time).
    pub sample_every_steps: u64,
}

/// One compared average.
#[derive(Debug, Clone, Serialize)]
pub struct PolicyRow {
    /// Name of the average.
    pub name: String,
    /// Value and standard error with the filling's step.
    pub filling_step: [f64; 2],
    /// Value and standard error with the shear phase's step.
    pub shear_step: [f64; 2],
    /// Value and standard error of the control (the filling's step × (1 + 1e-9)).
    pub control: [f64; 2],
    /// |difference| / standard error of the difference (√(SE₁² + SE₂²)).
    pub change_in_standard_errors: f64,
    /// |difference| / standard error of the run with the filling's step.
    pub change_in_filling_standard_errors: f64,
    /// The control's |difference| from the filling's step / its standard error of the
    /// difference: how far chaos alone moves the average.
    pub control_change_in_standard_errors: f64,
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct PolicyReport {
    /// Scene name.
    pub scene: String,
    /// The filling's step, s.
    pub filling_dt: f64,
    /// The shear phase's step, s.
    pub shear_dt: f64,
    /// Impact speed the shear step was chosen for, m/s.
    pub shear_impact_speed: f64,
    /// Wall seconds of the shear with each step (filling's, shear phase's, control).
    pub wall_seconds: [f64; 3],
    /// Complete batches of each run.
    pub batches: [u64; 3],
    /// The compared averages.
    pub rows: Vec<PolicyRow>,
}

impl PolicyReport {
    /// True when every average moved by less than one standard error of the difference.
    pub fn passed(&self) -> bool {
        self.rows.iter().all(|r| r.change_in_standard_errors < 1.0)
    }
}

/// Settle the scene once, then shear that bed with each step and compare the band averages.
pub fn run_policy_check(settings: &PolicySettings) -> Result<PolicyReport, String> {
    let mut scene = settings.scene.clone();
    scene.time.shear_step = lsc_shared::scene::ShearStep::Auto;
    let built = build(&scene, BuildOptions::default()).map_err(|e| e.to_string())?;
    let model = built
        .timestep_model
        .ok_or("the scene fixes dt: the policy applies to dt = \"auto\"")?;
    let filling = built.timestep;
    let mut sim = built.simulation;
    let mut schedule = built
        .schedule
        .ok_or("the time-step check needs a shear cell ([cell])")?;
    schedule.settle(sim.as_mut())?;
    let settled = sim.snapshot();
    let (contact_speed, fastest_sphere) = lsc_engine::physics::bed_speeds(sim.as_ref());
    let shear = model.shear_phase(
        contact_speed.max(fastest_sphere),
        schedule.shear_velocity,
        &filling,
    );
    let mut results = Vec::new();
    for dt in [filling.dt, shear.dt, filling.dt * (1.0 + CONTROL_STRETCH)] {
        let mut run = build(&settings.scene, BuildOptions::default())
            .map_err(|e| e.to_string())?
            .simulation;
        run.restore(&settled)?;
        schedule.set_walls(run.as_mut(), schedule.shear_velocity)?;
        run.set_dt(dt)?;
        let every = ((settings.sample_every_steps as f64 * filling.dt / dt).round() as u64).max(1);
        let start = std::time::Instant::now();
        let averages = shear_and_average(
            run.as_mut(),
            &settings.scene,
            settings.warm_up,
            settings.averaging,
            settings.batch_duration,
            every,
            &mut |_, _| {},
        )?;
        results.push((averages, start.elapsed().as_secs_f64()));
    }
    let value = |k: usize, name: &str| {
        results[k]
            .0
            .scalar(name)
            .map_or([f64::NAN; 2], |s| [s.value, s.standard_error])
    };
    let rows = COMPARED
        .iter()
        .map(|name| {
            let (a, b, c) = (value(0, name), value(1, name), value(2, name));
            let change = (a[0] - b[0]).abs();
            PolicyRow {
                name: name.to_string(),
                filling_step: a,
                shear_step: b,
                control: c,
                change_in_standard_errors: change / a[1].hypot(b[1]),
                change_in_filling_standard_errors: change / a[1],
                control_change_in_standard_errors: (a[0] - c[0]).abs() / a[1].hypot(c[1]),
            }
        })
        .collect();
    debug_assert!(COMPARED.iter().all(|c| HEADLINES.contains(c)));
    Ok(PolicyReport {
        scene: settings.scene.name.clone(),
        filling_dt: filling.dt,
        shear_dt: shear.dt,
        shear_impact_speed: shear.impact_speed,
        wall_seconds: [results[0].1, results[1].1, results[2].1],
        batches: [
            results[0].0.complete_batches,
            results[1].0.complete_batches,
            results[2].0.complete_batches,
        ],
        rows,
    })
}

impl std::fmt::Display for PolicyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "time-step policy, scene \"{}\": filling dt {:.4e} s, shear-phase dt {:.4e} s (impacts at {:.4} m/s), {:.2}x longer; shear wall time {:.1} s vs {:.1} s (control {:.1} s); {} / {} / {} batches",
            self.scene,
            self.filling_dt,
            self.shear_dt,
            self.shear_impact_speed,
            self.shear_dt / self.filling_dt,
            self.wall_seconds[0],
            self.wall_seconds[1],
            self.wall_seconds[2],
            self.batches[0],
            self.batches[1],
            self.batches[2],
        );
        let _ = writeln!(
            out,
            "{:<28} {:>22} {:>22} {:>10} {:>12} {:>22} {:>10}",
            "average",
            "filling dt (± SE)",
            "shear dt (± SE)",
            "|Δ|/SE_Δ",
            "|Δ|/SE_fill",
            "control (± SE)",
            "control |Δ|/SE_Δ"
        );
        for r in &self.rows {
            let _ = writeln!(
                out,
                "{:<28} {:>11.5} ± {:<8.2e} {:>11.5} ± {:<8.2e} {:>10.2} {:>12.2} {:>11.5} ± {:<8.2e} {:>10.2}",
                r.name,
                r.filling_step[0],
                r.filling_step[1],
                r.shear_step[0],
                r.shear_step[1],
                r.change_in_standard_errors,
                r.change_in_filling_standard_errors,
                r.control[0],
                r.control[1],
                r.control_change_in_standard_errors
            );
        }
        let _ = writeln!(
            out,
            "{} (SE_Δ = √(SE₁² + SE₂²)); the control, the same physics on another trajectory, moved them by {} SE_Δ",
            if self.passed() {
                "safe: every average moved by less than one standard error of the difference"
            } else {
                "NOT SHOWN SAFE: an average moved by one standard error of the difference or more"
            },
            self.rows
                .iter()
                .map(|r| format!("{:.2}", r.control_change_in_standard_errors))
                .collect::<Vec<_>>()
                .join(" / ")
        );
        f.write_str(&out)
    }
}
