//! The documents a run writes beside its checkpoints: the final state (`--final-state`), the
//! settled state (`--settled-state`, read back by `--start-from`), and the atomic JSON writer
//! they and the checkpoints share.

use crate::math::is_finite;
use crate::physics::{GuardTrip, Simulation, StepStats, TimeStepReport};
use serde::Serialize;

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
    /// Whether the run reached its end (the end time or its error targets); false when it was
    /// stopped (signal, `lsc ctl stop`) or halted before: such a run resumes from its checkpoint.
    pub complete: bool,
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
    /// Whether the run reached its end ([`RunReport::complete`]).
    pub complete: bool,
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
            complete: report.complete,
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
