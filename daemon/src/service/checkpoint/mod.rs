//! Checkpoints: everything `lscd run --resume` needs to continue a run bit for bit — the scene,
//! the engine snapshot, the shear schedule, the run's settings and where its recording stands.
//!
//! Written atomically (temporary file + rename, owner-only permissions by default), so a crash
//! or a full disk never leaves half a checkpoint. Self-checking: a SHA-256 over the content
//! (`checksum`) and a digest of every key of the scene (`scene_digest`) tell an edited or
//! damaged file from an intact one ([`Checkpoint::read`]), and every field is checked against
//! the range the run itself allows ([`Checkpoint::validate`]) before anything is resumed.
//!
//! This file holds the format (what a checkpoint file is and where it goes); `load` reads and
//! checks one, `write` seals and writes one, `digest` hashes its content and its scene,
//! `consistency` checks the restored state against the engine its scene builds.

mod consistency;
mod digest;
mod load;
mod write;

pub use consistency::{MAX_SUBSPHERE_OFFSET_ERROR, check_restored};
pub use digest::scene_digest;
use lsc_engine::physics::EngineSnapshot;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The `kind` of a checkpoint file.
pub const CHECKPOINT_KIND: &str = "lsc checkpoint";
/// Layout version of the checkpoint file: 2 adds `checksum`, `scene_digest` and `halted_by`.
pub const CHECKPOINT_FORMAT: u32 = 2;
/// The layout before checksums: still read, but only with `--accept-edited` (nothing tells
/// whether it was edited).
pub const UNCHECKED_CHECKPOINT_FORMAT: u32 = 1;
/// Prefix of the `checksum` member.
pub const CHECKSUM_PREFIX: &str = "sha256:";
/// Most events a run may have published (far beyond any run; the counter must not overflow).
pub const MAX_EVENTS: u64 = 1 << 53;
/// Highest recording segment number (a resume adds one).
pub const MAX_SEGMENT: u32 = 1_000_000;
/// Largest deviation of a body orientation quaternion's norm from 1 (integration keeps it
/// within about 1e-12).
pub const MAX_QUATERNION_NORM_ERROR: f64 = 1e-6;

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
    pub averages: Option<lsc_engine::analysis::AveragingState>,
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
    pub timestep: Option<lsc_engine::physics::TimeStepReport>,
    /// `--average-from auto`: the window restarts while it is not in steady state.
    #[serde(default)]
    pub average_auto: bool,
    /// Targets of `--until-error` (empty: none; absent in checkpoints of older versions).
    #[serde(default)]
    pub until_error: crate::args::ErrorGoals,
    /// The engine state.
    pub snapshot: EngineSnapshot,
    /// Set when the checkpoint was written while the stability guard had halted the run: the
    /// trip. Such a state goes to a side file ([`tripped_path`]), never over the last good one.
    #[serde(default)]
    pub halted_by: Option<String>,
    /// Digest of every key of `scene_toml` ([`scene_digest`]), so that an edited scene is
    /// detected and what changed is named.
    #[serde(default)]
    pub scene_digest: BTreeMap<String, String>,
    /// `sha256:HEX` of the file's content without this member ([`Checkpoint::content_checksum`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checksum: Option<String>,
}

/// A checkpoint read from a file, with what its checks found.
#[derive(Debug, Clone)]
pub struct ReadCheckpoint {
    /// The checkpoint (every field valid: [`Checkpoint::validate`]).
    pub checkpoint: Checkpoint,
    /// What differs from the content as written: a checksum that does not match, each scene key
    /// changed, added or removed. Empty for an intact file.
    pub edits: Vec<String>,
}

/// Where a checkpoint taken while the guard has halted the run goes, beside the last good one:
/// `NAME.checkpoint.json` → `NAME.tripped.checkpoint.json` (any other name gets `.tripped`
/// before its extension).
pub fn tripped_path(checkpoint: &Path) -> PathBuf {
    let name = checkpoint
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "checkpoint.json".to_string());
    let tripped = if let Some(stem) = name.strip_suffix(".checkpoint.json") {
        format!("{stem}.tripped.checkpoint.json")
    } else if let Some((stem, ext)) = name.rsplit_once('.') {
        format!("{stem}.tripped.{ext}")
    } else {
        format!("{name}.tripped")
    };
    checkpoint.with_file_name(tripped)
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
    fn a_tripped_state_goes_beside_the_last_good_checkpoint() {
        let p = |s: &str| tripped_path(Path::new(s));
        assert_eq!(
            p("/r/demo.checkpoint.json"),
            Path::new("/r/demo.tripped.checkpoint.json")
        );
        assert_eq!(p("ck.json"), Path::new("ck.tripped.json"));
        assert_eq!(p("ck"), Path::new("ck.tripped"));
    }

    #[test]
    fn segments_sit_beside_the_first_file() {
        let first = Path::new("/tmp/run/demo.mcap");
        assert_eq!(segment_path(first, 1), first);
        assert_eq!(segment_path(first, 2), Path::new("/tmp/run/demo.2.mcap"));
        let second = segment_path(first, 2);
        assert_eq!(segment_path(&second, 3), Path::new("/tmp/run/demo.3.mcap"));
    }
}
