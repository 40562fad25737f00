//! The documents a run writes beside its checkpoints: the final state (`--final-state`), the
//! settled state (`--settled-state`, read back by `--start-from`), and the atomic JSON writer
//! they and the checkpoints share.

use lsc_engine::math::is_finite;
use lsc_engine::physics::{GuardTrip, Simulation, StepStats, TimeStepReport};
use serde::Serialize;
use std::path::{Path, PathBuf};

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
    /// Whether the run reached its end (the end time or its error targets) with every output
    /// written; false when it was stopped (signal, `lsc ctl stop`) or halted before (such a run
    /// resumes from its checkpoint), or when a write failed.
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
    pub snapshot: lsc_engine::physics::EngineSnapshot,
}

/// The `kind` of a settled-state file.
pub const SETTLED_STATE_KIND: &str = "lsc settled state";

/// Permission bits of the files a run writes (checkpoints and their temporary files,
/// recordings, state files) unless `lscd run --file-mode` says otherwise: read and write for the
/// owner only, as a run's state is nobody else's to read (the umask still applies).
pub const DEFAULT_FILE_MODE: u32 = 0o600;

/// The temporary file beside `path` that [`write_atomically`] writes first: `PATH.tmp`.
pub fn temporary_path(path: &Path) -> PathBuf {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    PathBuf::from(tmp)
}

/// Write a file atomically: `write` fills a new temporary file ([`temporary_path`], created
/// with permission bits `mode`, never through a link left in its place), which is flushed to
/// the disk and renamed over `path`, so a reader never sees half a file. When any step fails
/// (a full disk, a quota) the temporary file is removed: the previous file stays as it was and
/// nothing partial is left beside it. The error names `path` and the cause.
pub fn write_atomically(
    path: &Path,
    mode: u32,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), String> {
    use std::os::unix::fs::OpenOptionsExt;
    let tmp = temporary_path(path);
    // A stale temporary file (a crash mid-write) or anything planted under its name goes.
    match std::fs::remove_file(&tmp) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(format!(
                "cannot write {}: {}: {e}",
                path.display(),
                tmp.display()
            ));
        }
        _ => {}
    }
    let result = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(mode)
        .open(&tmp)
        .and_then(|mut file| {
            write(&mut file)?;
            file.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write {}: {e}", path.display())
    })
}

/// Write `value` as JSON to `path` atomically ([`write_atomically`], permission bits `mode`).
pub fn write_json_atomically(path: &Path, value: &impl Serialize, mode: u32) -> Result<(), String> {
    let text = serde_json::to_string(value)
        .map_err(|e| format!("cannot encode {}: {e}", path.display()))?;
    write_atomically(path, mode, |file| {
        use std::io::Write;
        file.write_all(text.as_bytes())?;
        file.write_all(b"\n")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;
    use std::os::unix::fs::PermissionsExt;

    fn scratch(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("lsc-state-files-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch directory");
        dir
    }

    #[test]
    fn a_failed_write_leaves_the_previous_file_and_no_temporary_file() {
        let dir = scratch("enospc");
        let path = dir.join("ck.json");
        write_json_atomically(&path, &"good", DEFAULT_FILE_MODE).expect("first write");
        // The disk fills up half-way through the next one.
        let e = write_atomically(&path, DEFAULT_FILE_MODE, |file| {
            file.write_all(b"{\"half")?;
            Err(std::io::Error::from_raw_os_error(libc::ENOSPC))
        })
        .expect_err("the write fails");
        assert!(e.contains("ck.json") && e.contains("No space left"), "{e}");
        assert!(!temporary_path(&path).exists(), "no partial ck.json.tmp");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "\"good\"\n");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn files_are_written_for_the_owner_only_unless_told() {
        let dir = scratch("mode");
        let path = dir.join("ck.json");
        // A world-readable file from before is replaced by an owner-only one.
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
        // A link planted as the temporary file is removed, not followed.
        let target = dir.join("elsewhere");
        std::fs::write(&target, "keep").unwrap();
        std::os::unix::fs::symlink(&target, temporary_path(&path)).unwrap();
        write_json_atomically(&path, &1, DEFAULT_FILE_MODE).unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
        write_json_atomically(&path, &2, 0o640).unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode & 0o640, 0o640, "{mode:o}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
