//! `lscd run --resume CHECKPOINT`: read the checkpoint (refused when edited, unless
//! `--accept-edited`), check it against its own scene, and put its state into the built engine.

use super::engine::Engine;
use super::{bad_input, other};
use crate::error::CommandError;
use crate::service::Checkpoint;
use crate::service::checkpoint::{ScheduleState, check_restored};
use lsc_engine::physics::TimeStepReport;
use lsc_engine::scene::TimeStepModel;
use lsc_shared::scene::Scene;
use std::path::Path;

/// A checkpoint to continue and the file it was read from.
pub(super) struct Resume {
    /// The checkpoint (every field checked).
    pub(super) checkpoint: Checkpoint,
    /// Its file, as given to `--resume`.
    pub(super) path: std::path::PathBuf,
}

impl Resume {
    /// Read the checkpoint of `--resume` ([`Checkpoint::read`]): an edited or damaged one (or
    /// one of format 1, without checksum) is refused unless `accept_edited`, which logs what
    /// differs. Its `recording` is resolved against the checkpoint's directory
    /// ([`recording_beside`]) unless `record_given` (`--record` says where the segment goes).
    pub(super) fn read(
        path: &Path,
        accept_edited: bool,
        record_given: bool,
    ) -> Result<Self, CommandError> {
        let read = Checkpoint::read(path).map_err(|e| bad_input(format!("--resume = {e}")))?;
        if !read.edits.is_empty() {
            if !accept_edited {
                return Err(bad_input(format!(
                    "--resume = {}: the checkpoint is not as lscd wrote it:\n  {}\nallowed: an intact checkpoint; resume it anyway with --accept-edited (every field is still checked)",
                    path.display(),
                    read.edits.join("\n  ")
                )));
            }
            for edit in &read.edits {
                tracing::warn!("--accept-edited: {}: {edit}", path.display());
            }
        }
        let mut c = read.checkpoint;
        if let Some(recording) = c.recording.take().filter(|_| !record_given) {
            let beside = recording_beside(path, &recording)
                .map_err(|e| bad_input(format!("--resume = {}: {e}", path.display())))?;
            c.recording = Some(beside);
        }
        if let Some(trip) = &c.halted_by {
            tracing::warn!(
                "{} was written while the stability guard had halted the run ({}); it continues from that state",
                path.display(),
                lsc_shared::format::clipped(trip)
            );
        }
        Ok(Self {
            checkpoint: c,
            path: path.to_path_buf(),
        })
    }

    /// A refusal of the checkpoint's content: `--resume = FILE: what`.
    pub(super) fn refused(&self, what: impl std::fmt::Display) -> CommandError {
        bad_input(format!("--resume = {}: {what}", self.path.display()))
    }

    /// The checkpoint's scene, checked against the rest of the checkpoint.
    pub(super) fn scene(&self) -> Result<Scene, CommandError> {
        let scene = Scene::from_toml(&self.checkpoint.scene_toml)
            .map_err(|e| bad_input(format!("--resume: the checkpoint's scene: {e}")))?;
        check_checkpoint_against_scene(&self.checkpoint, &scene).map_err(|e| self.refused(e))?;
        Ok(scene)
    }

    /// Put the checkpoint's state into the engine built from its scene: its time step (when
    /// the scene's is automatic), the snapshot, the shear schedule's start and velocity. Warns
    /// when `threads` differ from the checkpoint's (the continuation is then not bit for bit).
    pub(super) fn restore(&self, engine: &mut Engine, threads: usize) -> Result<(), CommandError> {
        let c = &self.checkpoint;
        if let Some(ts) = resumed_timestep(c, engine.timestep_model.as_ref(), &engine.timestep)
            .map_err(|e| self.refused(e))?
        {
            engine.sim.set_dt(ts.dt).map_err(other)?;
            engine.timestep = ts;
        }
        engine
            .sim
            .restore(&c.snapshot)
            .map_err(|e| self.refused(format!("snapshot: {e}")))?;
        check_restored(engine.sim.as_ref(), &c.snapshot).map_err(|e| self.refused(e))?;
        if let (
            Some(s),
            Some(ScheduleState {
                shear_velocity,
                started_at,
            }),
        ) = (engine.schedule.as_mut(), c.schedule)
        {
            s.shear_velocity = shear_velocity;
            s.started_at = started_at;
            if started_at.is_some() {
                s.set_walls(engine.sim.as_mut(), shear_velocity)
                    .map_err(other)?;
            }
        }
        if c.threads != threads {
            tracing::warn!(
                "the checkpoint was written with {} threads: the continuation is bit for bit only with --threads {}",
                c.threads,
                c.threads
            );
        }
        Ok(())
    }
}

/// Where the recording `recording` named by the checkpoint at `checkpoint` is: in the
/// checkpoint's own directory, where lscd writes the two side by side. A path from a file is
/// not followed elsewhere: one whose directory is another (`../x`, `/elsewhere/x`) is refused,
/// naming the field and what is allowed.
fn recording_beside(checkpoint: &Path, recording: &Path) -> Result<std::path::PathBuf, String> {
    let dir = match checkpoint.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let refused = || {
        format!(
            "recording = \"{}\": allowed a file in the checkpoint's directory ({}), where lscd writes it; give --record FILE to write the next segment elsewhere",
            lsc_shared::format::clipped(&recording.display().to_string()),
            dir.display()
        )
    };
    let name = match recording.file_name() {
        Some(n)
            if recording
                .components()
                .next_back()
                .is_some_and(|c| matches!(c, std::path::Component::Normal(_))) =>
        {
            n
        }
        _ => return Err(refused()),
    };
    if let Some(parent) = recording.parent().filter(|p| !p.as_os_str().is_empty()) {
        let same = match (parent.canonicalize(), dir.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if !same {
            return Err(refused());
        }
    }
    Ok(dir.join(name))
}

/// The checks of a checkpoint that need its scene: the end time is the scene's, and the shear
/// schedule is there exactly when the scene has a cell.
fn check_checkpoint_against_scene(c: &Checkpoint, scene: &Scene) -> Result<(), String> {
    if c.until != scene.time.until {
        return Err(format!(
            "until = {:?} s: allowed the end time of its scene_toml, time.until = {:?} s",
            c.until, scene.time.until
        ));
    }
    match (&c.schedule, scene.cell.is_some()) {
        (Some(_), false) => {
            Err("schedule = {…}: allowed null (its scene_toml has no shear cell)".to_string())
        }
        (None, true) => Err(
            "schedule = null: allowed the shear schedule (its scene_toml has a shear cell)"
                .to_string(),
        ),
        _ => Ok(()),
    }
}

/// The time step a resumed run continues with: the checkpoint's, when the scene's is automatic
/// and the checkpoint's is the one the scene's model gives for its impact speed (the shear
/// phase's); `None` to keep the scene's own. Errors say why the checkpoint's step is refused.
fn resumed_timestep(
    checkpoint: &Checkpoint,
    model: Option<&TimeStepModel>,
    built: &TimeStepReport,
) -> Result<Option<TimeStepReport>, String> {
    let (Some(ts), Some(model)) = (checkpoint.timestep, model) else {
        return Ok(None);
    };
    if ts.dt == built.dt {
        return Ok(None);
    }
    let expected = model.automatic(ts.impact_speed);
    if expected.dt == ts.dt && ts.dt == checkpoint.snapshot.dt {
        Ok(Some(expected))
    } else {
        Err(format!(
            "time step {} s for impacts at {} m/s: allowed the scene's automatic step for that speed, {} s",
            ts.dt, ts.impact_speed, expected.dt
        ))
    }
}
