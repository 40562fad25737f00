//! Headless runs: step a simulation to an end time with a progress report, and the final-state
//! document written by `lscd run --final-state`.

use crate::math::is_finite;
use crate::physics::{GuardTrip, Simulation, StepStats, TimeStepReport};
use serde::Serialize;
use std::time::Instant;

/// How a headless run ended.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Simulated time reached, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Wall-clock seconds of the stepping loop.
    pub wall_seconds: f64,
    /// Set when the stability guard stopped the run.
    pub stopped_by_guard: Option<GuardTrip>,
}

/// Step `sim` until its time reaches `until` (s) or the guard trips. `progress` is called about
/// every `progress_interval` wall seconds with the latest figures and the wall seconds so far.
pub fn run_until(
    sim: &mut dyn Simulation,
    until: f64,
    progress_interval: f64,
    progress: &mut dyn FnMut(&StepStats, f64),
) -> RunReport {
    let dt = sim.dt();
    let start = Instant::now();
    let mut last_report = 0.0;
    let mut stopped_by_guard = None;
    // Whole steps to reach `until` (the last one may end slightly past it).
    let remaining = ((until - sim.stats().time) / dt - 1e-9).ceil().max(0.0) as u64;
    for _ in 0..remaining {
        if let Err(trip) = sim.step() {
            stopped_by_guard = Some(trip);
            break;
        }
        // Look at the clock only every few steps; it is cheap but not free.
        if sim.stats().steps.is_multiple_of(64) {
            let wall = start.elapsed().as_secs_f64();
            if wall - last_report >= progress_interval {
                last_report = wall;
                progress(&sim.stats(), wall);
            }
        }
    }
    let stats = sim.stats();
    RunReport {
        time: stats.time,
        steps: stats.steps,
        dt,
        wall_seconds: start.elapsed().as_secs_f64(),
        stopped_by_guard,
    }
}

/// One progress line: simulated time, steps per second and the estimated time to `until`.
pub fn progress_line(
    stats: &StepStats,
    wall: f64,
    steps_at_start: u64,
    time_at_start: f64,
    until: f64,
) -> String {
    let steps = (stats.steps - steps_at_start) as f64;
    let rate = if wall > 0.0 { steps / wall } else { 0.0 };
    let sim_rate = (stats.time - time_at_start) / wall.max(1e-9);
    let eta = if sim_rate > 0.0 {
        (until - stats.time).max(0.0) / sim_rate
    } else {
        f64::INFINITY
    };
    format!(
        "t = {:.5} / {} s · step {} · {:.0} steps/s · ETA {} · KE {:.3e} J · {} contacts · max overlap {:.2} % R",
        stats.time,
        until,
        stats.steps,
        rate,
        format_duration(eta),
        stats.kinetic_energy,
        stats.contacts,
        100.0 * stats.max_overlap.fraction
    )
}

/// A duration in seconds as "1 h 02 m", "3 m 05 s" or "12 s".
pub fn format_duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "unknown".to_string();
    }
    let s = seconds.round() as u64;
    if s >= 3600 {
        format!("{} h {:02} m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{} m {:02} s", s / 60, s % 60)
    } else {
        format!("{s} s")
    }
}

/// Per-sphere entry of the final state.
#[derive(Debug, Clone, Serialize)]
pub struct ParticleState {
    /// Index in scene order (explicit spheres, then generated ones).
    pub id: usize,
    /// Centre, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
    /// Orientation quaternion [w, x, y, z] of a multisphere body; `null` for a sphere.
    pub orientation: Option<[f64; 4]>,
    /// Kinematic (prescribed motion).
    pub fixed: bool,
}

/// The document `--final-state` writes.
#[derive(Debug, Clone, Serialize)]
pub struct FinalState {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Wall seconds of the stepping loop.
    pub wall_seconds: f64,
    /// How the time step was chosen.
    pub timestep: TimeStepReport,
    /// Figures of the last step (`null` when they are not finite).
    pub last_step: Option<StepStats>,
    /// Set when the stability guard stopped the run.
    pub stopped_by_guard: Option<GuardTrip>,
    /// Every particle in scene order; empty when the state holds non-finite numbers (they are
    /// never written).
    pub particles: Vec<ParticleState>,
}

impl FinalState {
    /// Collect the final state of `sim` after `report`.
    pub fn new(sim: &dyn Simulation, report: &RunReport, timestep: TimeStepReport) -> Self {
        let st = sim.state();
        let finite = (0..st.len()).all(|i| {
            is_finite(st.position[i]) && is_finite(st.velocity[i]) && is_finite(st.omega[i])
        });
        let particles = if finite {
            (0..st.len())
                .map(|i| ParticleState {
                    id: i,
                    position: st.position[i],
                    velocity: st.velocity[i],
                    angular_velocity: st.omega[i],
                    orientation: None,
                    fixed: st.kinematic[i],
                })
                .collect()
        } else {
            Vec::new()
        };
        let stats = sim.stats();
        let last_step = (stats.kinetic_energy.is_finite()
            && stats.max_overlap.fraction.is_finite())
        .then_some(stats);
        Self {
            time: report.time,
            steps: report.steps,
            dt: report.dt,
            wall_seconds: report.wall_seconds,
            timestep,
            last_step,
            stopped_by_guard: report.stopped_by_guard.clone(),
            particles,
        }
    }
}
