//! Checkpoints: everything `lscd run --resume` needs to continue a run bit for bit — the scene,
//! the engine snapshot, the shear schedule, the run's settings and where its recording stands.
//! Written atomically (temporary file + rename), so a crash never leaves half a checkpoint.

use super::state_files::write_json_atomically;
use crate::physics::EngineSnapshot;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `kind` of a checkpoint file.
pub const CHECKPOINT_KIND: &str = "lsc checkpoint";
/// Layout version of the checkpoint file.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// The shear cell's schedule at the checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScheduleState {
    /// Shear velocity V, m/s.
    pub shear_velocity: f64,
    /// Simulated time the walls started, s (`null`: still settling).
    pub started_at: Option<f64>,
}

/// Publish and record rates, Hz (wall clock).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rates {
    /// Status publications per second.
    pub status_hz: f64,
    /// Field publications per second.
    pub fields_hz: f64,
    /// Particle publications per second.
    pub particles_hz: f64,
    /// Recorded particle snapshots per second.
    pub record_particles_hz: f64,
    /// Recorded field frames per second (status and events are recorded as published).
    pub record_fields_hz: f64,
}

impl Default for Rates {
    /// 10 Hz status, 1 Hz fields and particles live; fields and a particle snapshot recorded
    /// every 5 s (a 10-minute demo records in about 4 MB, a 19-hour paper run in a few GB).
    fn default() -> Self {
        Self {
            status_hz: 10.0,
            fields_hz: 1.0,
            particles_hz: 1.0,
            record_particles_hz: 0.2,
            record_fields_hz: 0.2,
        }
    }
}

/// A checkpoint file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Always [`CHECKPOINT_KIND`].
    pub kind: String,
    /// [`CHECKPOINT_FORMAT`].
    pub format: u32,
    /// `lscd` version that wrote it.
    pub version: String,
    /// Daemon name.
    pub daemon: String,
    /// The scene, as TOML.
    pub scene_toml: String,
    /// Whether the scene's time step was forced past the stability limit.
    pub force_dt: bool,
    /// Simulated end time, s.
    pub until: f64,
    /// Step at which the run ends (kept, not recomputed, so a resumed run ends where the
    /// uninterrupted one would).
    pub end_step: u64,
    /// Whether the run was paused.
    pub paused: bool,
    /// The shear schedule (`null` without a cell).
    pub schedule: Option<ScheduleState>,
    /// Start of the averaging window, s (`null`: when the walls start).
    pub average_from: Option<f64>,
    /// Sampling interval of the averages, steps.
    pub sample_every: Option<u64>,
    /// Batch length of the standard errors, s (`null`: 1 s).
    #[serde(default)]
    pub batch_duration: Option<f64>,
    /// The running averages so far (`null`: none), so they continue across the resume.
    pub averages: Option<crate::analysis::AveragingState>,
    /// Simulated seconds between periodic checkpoints (0: none).
    pub checkpoint_every: f64,
    /// Publish and record rates.
    pub rates: Rates,
    /// Events published so far (numbering continues after a resume).
    pub events: u64,
    /// The recording being written, if any.
    pub recording: Option<PathBuf>,
    /// Its segment number (1 for the first file of a run).
    pub segment: u32,
    /// Worker threads of the run (the bitwise continuation holds for the same count).
    pub threads: usize,
    /// How the time step in force was chosen (`null` in checkpoints of older versions); a
    /// resumed `dt = "auto"` run takes the step of the shear phase from here after checking it.
    #[serde(default)]
    pub timestep: Option<crate::physics::TimeStepReport>,
    /// `--average-from auto`: the window restarts while it is not in steady state.
    #[serde(default)]
    pub average_auto: bool,
    /// Targets of `--until-error` (empty: none; absent in checkpoints of older versions).
    #[serde(default)]
    pub until_error: crate::args::ErrorGoals,
    /// The engine state.
    pub snapshot: EngineSnapshot,
}

impl Checkpoint {
    /// Write atomically to `path`.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        write_json_atomically(path, self)
    }

    /// Read and check a checkpoint (kind and format); errors name the file and what is wrong.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("--resume = {}: cannot read it: {e}", path.display()))?;
        let c: Checkpoint = serde_json::from_str(&text)
            .map_err(|e| format!("--resume = {}: not an lscd checkpoint: {e}", path.display()))?;
        if c.kind != CHECKPOINT_KIND {
            return Err(format!(
                "--resume = {}: kind \"{}\": allowed \"{CHECKPOINT_KIND}\"",
                path.display(),
                c.kind
            ));
        }
        if c.format != CHECKPOINT_FORMAT {
            return Err(format!(
                "--resume = {}: format {}: allowed {CHECKPOINT_FORMAT} (written by lscd {})",
                path.display(),
                c.format,
                c.version
            ));
        }
        Ok(c)
    }
}

/// The recording file of segment `segment` of a run first recorded to `first`: the first
/// segment is `first` itself, segment k > 1 is `<stem>.<k>.mcap` beside it.
pub fn segment_path(first: &Path, segment: u32) -> PathBuf {
    if segment <= 1 {
        return first.to_path_buf();
    }
    let stem = first
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".to_string());
    // A resumed segment's own path is `<stem>.<k>.mcap`: strip an earlier segment number.
    let base = match stem.rsplit_once('.') {
        Some((b, n)) if n.parse::<u32>().is_ok() => b.to_string(),
        _ => stem,
    };
    first.with_file_name(format!("{base}.{segment}.mcap"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_sit_beside_the_first_file() {
        let first = Path::new("/tmp/run/demo.mcap");
        assert_eq!(segment_path(first, 1), first);
        assert_eq!(segment_path(first, 2), Path::new("/tmp/run/demo.2.mcap"));
        let second = segment_path(first, 2);
        assert_eq!(segment_path(&second, 3), Path::new("/tmp/run/demo.3.mcap"));
    }
}
