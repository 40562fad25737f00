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

/// The shear cell's schedule: walls at rest while the filling settles, then moving at ∓V/2.
#[derive(Debug, Clone)]
pub struct ShearSchedule {
    /// Kinematic groups of the left and right wall.
    pub walls: (usize, usize),
    /// Shear velocity V, m/s.
    pub shear_velocity: f64,
    /// Mean kinetic energy per grain below which the filling counts as settled, J.
    pub settle_kinetic_energy: f64,
    /// Latest simulated time to start the walls, s.
    pub settle_max_time: f64,
    /// Number of grains (bodies, or mobile spheres in a scene of spheres).
    pub grains: usize,
    /// Simulated time at which the walls started, once they have.
    pub started_at: Option<f64>,
}

impl ShearSchedule {
    /// Start the walls if the filling has settled (or the time is up); returns true when it
    /// started them now.
    pub fn update(&mut self, sim: &mut dyn Simulation) -> Result<bool, String> {
        if self.started_at.is_some() {
            return Ok(false);
        }
        let stats = sim.stats();
        let per_grain = stats.kinetic_energy / self.grains.max(1) as f64;
        if per_grain < self.settle_kinetic_energy || stats.time >= self.settle_max_time {
            self.set_walls(sim, self.shear_velocity)?;
            self.started_at = Some(stats.time);
            return Ok(true);
        }
        Ok(false)
    }

    /// Set the wall speeds for shear velocity `v` (m/s): left −v/2, right +v/2 along x.
    pub fn set_walls(&mut self, sim: &mut dyn Simulation, v: f64) -> Result<(), String> {
        self.shear_velocity = v;
        sim.set_group_velocity(self.walls.0, [-0.5 * v, 0.0, 0.0])?;
        sim.set_group_velocity(self.walls.1, [0.5 * v, 0.0, 0.0])
    }
}

/// Step `sim` until its time reaches `until` (s) or the guard trips. `progress` is called about
/// every `progress_interval` wall seconds with the latest figures and the wall seconds so far.
/// With a `schedule`, the walls start once the filling has settled (checked every 64 steps) and
/// `on_walls_started` is called then. `after_step` sees every step (the running averages).
pub fn run_until(
    sim: &mut dyn Simulation,
    until: f64,
    progress_interval: f64,
    mut schedule: Option<&mut ShearSchedule>,
    progress: &mut dyn FnMut(&StepStats, f64),
    on_walls_started: &mut dyn FnMut(&dyn Simulation),
    after_step: &mut dyn FnMut(&dyn Simulation),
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
        after_step(sim);
        // Look at the clock and the schedule only every few steps; cheap but not free.
        if sim.stats().steps.is_multiple_of(64) {
            if let Some(s) = schedule.as_deref_mut()
                && let Ok(true) = s.update(sim)
            {
                on_walls_started(sim);
            }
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
    /// Index in scene order: explicit spheres, generated spheres, then bodies (whose id is the
    /// index of their first subsphere's body slot: the sphere count before the bodies plus the
    /// body number).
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
    /// Every particle in scene order (spheres, then multisphere bodies by their centre of mass);
    /// empty when the state holds non-finite numbers (they are never written).
    pub particles: Vec<ParticleState>,
}

impl FinalState {
    /// Collect the final state of `sim` after `report`; `wall_spheres` (the shear cell's) are
    /// boundary, not particles, and are left out.
    pub fn new(
        sim: &dyn Simulation,
        report: &RunReport,
        timestep: TimeStepReport,
        wall_spheres: std::ops::Range<usize>,
    ) -> Self {
        let st = sim.state();
        let finite = (0..st.len()).all(|i| {
            is_finite(st.position[i]) && is_finite(st.velocity[i]) && is_finite(st.omega[i])
        });
        let particles = if finite {
            let member_start = sim.member_start();
            let mut out: Vec<ParticleState> = (0..member_start)
                .filter(|&i| !wall_spheres.contains(&i))
                .map(|i| ParticleState {
                    id: i,
                    position: st.position[i],
                    velocity: st.velocity[i],
                    angular_velocity: st.omega[i],
                    orientation: None,
                    fixed: st.kinematic[i],
                })
                .collect();
            let bodies = sim.bodies();
            out.extend((0..bodies.len()).map(|b| ParticleState {
                id: member_start + b,
                position: bodies.position[b],
                velocity: bodies.velocity[b],
                angular_velocity: bodies.angular_velocity(b),
                orientation: Some(bodies.orientation[b]),
                fixed: false,
            }));
            out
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

/// The file `--settled-state` writes when the walls start and `--start-from` reads: the settled
/// filling, so that runs differing only in shear speed start from the same bed.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct SettledState {
    /// Always "lsc settled state".
    pub kind: String,
    /// Name of the scene it was made from.
    pub scene: String,
    /// Simulated time at which the filling counted as settled, s.
    pub time: f64,
    /// The engine state.
    pub snapshot: crate::physics::EngineSnapshot,
}

/// The `kind` of a settled-state file.
pub const SETTLED_STATE_KIND: &str = "lsc settled state";

/// A rayon pool of `threads` workers (default: one per core), for the time loop to run in.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    builder
        .build()
        .map_err(|e| format!("cannot start the worker threads: {e}"))
}

/// Write `value` as JSON to `path` atomically (a temporary file renamed over it), so a reader
/// never sees half a file.
pub fn write_json_atomically(path: &std::path::Path, value: &impl Serialize) -> Result<(), String> {
    let text = serde_json::to_string(value)
        .map_err(|e| format!("cannot encode {}: {e}", path.display()))?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, text + "\n")
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}
