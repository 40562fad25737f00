//! Checkpoints of the run: periodic (by simulated time), on request, at the end time and at
//! stop; a tripped state goes to a side file and the last good checkpoint stays, which is where
//! `lsc ctl rewind` goes back to.

use super::{Loop, num};
use crate::service::checkpoint::{
    CHECKPOINT_FORMAT, CHECKPOINT_KIND, Checkpoint, ScheduleState, scene_digest, tripped_path,
};
use lsc_shared::protocol::EventKind;
use lsc_shared::scene::Scene;
use std::path::PathBuf;

/// When checkpoints are written and the last good one.
pub(super) struct Checkpointer {
    /// Simulated seconds between periodic checkpoints (0: none).
    pub(super) every: f64,
    /// Simulated time of the next periodic checkpoint, s (infinite: none).
    next_time: f64,
    /// Step of the last good checkpoint written by this run.
    pub(super) last_step: u64,
    /// Wall clock of the last good checkpoint written by this run, s since the epoch.
    pub(super) last_unix_s: f64,
    /// The last checkpoint of a good (not tripped) state, where `lsc ctl rewind` goes: the
    /// checkpoint resumed from, then each one written while not halted.
    pub(super) last_good: Option<PathBuf>,
    /// Write a checkpoint when the run stops (a stop request or a signal).
    pub(super) on_exit: bool,
}

impl Checkpointer {
    /// Every `every` simulated seconds (0: never) from `time`, s; `last_good`: the checkpoint
    /// resumed from, if good.
    pub(super) fn new(every: f64, time: f64, last_good: Option<PathBuf>) -> Self {
        let mut c = Self {
            every,
            next_time: f64::INFINITY,
            last_step: 0,
            last_unix_s: f64::NAN,
            last_good,
            on_exit: false,
        };
        c.schedule_from(time);
        c
    }

    /// The next periodic checkpoint one interval after `time`, s (none when off).
    pub(super) fn schedule_from(&mut self, time: f64) {
        self.next_time = if self.every > 0.0 {
            time + self.every
        } else {
            f64::INFINITY
        };
    }

    /// Whether a periodic checkpoint is due at simulated time `time`, s; then the next one is
    /// set an interval later.
    fn periodic_due(&mut self, time: f64) -> bool {
        let due = time >= self.next_time;
        if due {
            self.next_time = time + self.every;
        }
        due
    }
}

impl Loop {
    /// Write a periodic checkpoint when one is due.
    pub(super) fn checkpoint_if_due(&mut self) {
        let t = self.run.sim.stats().time;
        if self.checkpoints.periodic_due(t)
            && let Err(e) = self.write_checkpoint("periodic")
        {
            self.write_failed("checkpoint", e);
        }
    }

    /// The checkpoint of the run now.
    fn checkpoint(&self) -> Checkpoint {
        let scene_toml = self.run.scene.to_toml();
        Checkpoint {
            kind: CHECKPOINT_KIND.to_string(),
            format: CHECKPOINT_FORMAT,
            version: env!("CARGO_PKG_VERSION").to_string(),
            daemon: self.run.daemon.clone(),
            scene_toml: scene_toml.clone(),
            force_dt: self.timing.force_dt,
            until: self.run.scene.time.until,
            end_step: self.run.end_step,
            schedule: self.run.schedule.as_ref().map(|s| ScheduleState {
                shear_velocity: s.shear_velocity,
                started_at: s.started_at,
            }),
            average_from: self.averaging.from,
            sample_every: self.averaging.sample_every,
            batch_duration: self.averaging.batch_duration,
            averages: self.averaging.averages.as_ref().map(|a| a.state()),
            checkpoint_every: self.checkpoints.every,
            rates: self.run.rates,
            events: self.events.count + 1,
            recording: self.run.files.recording.as_ref().map(|(p, _)| p.clone()),
            segment: self
                .run
                .files
                .recording
                .as_ref()
                .map(|(_, s)| *s)
                .unwrap_or(1),
            threads: rayon::current_num_threads(),
            paused: self.phase.paused,
            timestep: Some(self.timing.timestep),
            until_error: self.goals.until_error.clone(),
            average_auto: self.averaging.auto,
            snapshot: self.run.sim.snapshot(),
            halted_by: self.phase.halted.as_ref().map(|t| t.to_string()),
            scene_digest: scene_digest(&scene_toml),
            checksum: None,
        }
    }

    /// Write a checkpoint. While the guard has halted the run the state is not a good one: it
    /// goes to the side file ([`tripped_path`]) and the last good checkpoint stays as it was.
    pub(super) fn write_checkpoint(&mut self, why: &str) -> Result<String, String> {
        let good = self.run.files.checkpoint.clone();
        let path = if self.phase.halted.is_some() {
            tripped_path(&good)
        } else {
            good.clone()
        };
        let c = self.checkpoint();
        c.write(&path, self.run.files.file_mode)?;
        self.events.failed_writes.remove("checkpoint");
        let s = self.run.sim.stats();
        let text = if self.phase.halted.is_some() {
            let good = self.last_good_text();
            format!(
                "checkpoint ({why}) of the tripped state at step {}, t = {:.6} s: {} ({good})",
                s.steps,
                s.time,
                path.display(),
            )
        } else {
            self.checkpoints.last_step = s.steps;
            self.checkpoints.last_unix_s = super::process::unix_now();
            self.checkpoints.last_good = Some(path.clone());
            format!(
                "checkpoint ({why}) at step {}, t = {:.6} s: {}",
                s.steps,
                s.time,
                path.display()
            )
        };
        self.emit(
            EventKind::Checkpoint,
            s.steps as f64,
            f64::NAN,
            text.clone(),
        );
        Ok(text)
    }

    /// What a halted run has to go back to, in words: the last good checkpoint (kept, where
    /// `lsc ctl rewind` goes), or that none was written before the trip.
    pub(super) fn last_good_text(&self) -> String {
        match &self.checkpoints.last_good {
            Some(p) => format!(
                "the last good checkpoint {} is kept; lsc ctl rewind goes back to it",
                p.display()
            ),
            None => format!(
                "no good checkpoint was written to {} before the trip, so lsc ctl rewind has none to go back to",
                self.run.files.checkpoint.display()
            ),
        }
    }

    /// Go back to the last good checkpoint: its engine state, time step, schedule start and
    /// averages; the settings in force now (wall velocity, end time, rates, pause) stay, so a
    /// wall velocity set while halted applies from the rewound step. The run is no longer
    /// halted. Returns what was done; an error leaves the run as it was.
    pub(super) fn rewind(&mut self) -> Result<String, String> {
        let Some(path) = self.checkpoints.last_good.clone() else {
            return Err(format!(
                "this run has no good checkpoint to go back to yet (none written to {} before the trip); stop it, or resume from the tripped state",
                self.run.files.checkpoint.display()
            ));
        };
        let read = Checkpoint::read(&path).map_err(|e| format!("rewind: {e}"))?;
        if !read.edits.is_empty() {
            return Err(format!(
                "rewind: {} is not as this run wrote it: {}",
                path.display(),
                read.edits.join("; ")
            ));
        }
        let c = read.checkpoint;
        // The same scene (the end time aside, which `set end-time` may have moved).
        let mut scene = Scene::from_toml(&c.scene_toml)
            .map_err(|e| format!("rewind: {}: its scene: {e}", path.display()))?;
        scene.time.until = self.run.scene.time.until;
        if scene.to_toml() != self.run.scene.to_toml() {
            return Err(format!(
                "rewind: {} holds another scene than this run's (\"{}\")",
                path.display(),
                lsc_shared::format::clipped(&scene.name)
            ));
        }
        // The averages first, on a copy: a refusal leaves the run as it was.
        let averages = match (self.averaging.averages.as_ref(), c.averages) {
            (None, _) => None,
            (Some(a), state) => {
                let mut a = a.clone();
                match state {
                    Some(state) => a.restore(state).map_err(|e| format!("rewind: {e}"))?,
                    None => a.reset(),
                }
                Some(a)
            }
        };
        let old_dt = self.run.sim.dt();
        if c.snapshot.dt != old_dt {
            self.run.sim.set_dt(c.snapshot.dt)?;
        }
        if let Err(e) = self.run.sim.restore(&c.snapshot) {
            let _ = self.run.sim.set_dt(old_dt);
            return Err(format!("rewind: {}: snapshot: {e}", path.display()));
        }
        if let Some(ts) = c.timestep {
            self.timing.timestep = ts;
        }
        let mut wall_velocity = f64::NAN;
        if let (Some(s), Some(state)) = (self.run.schedule.as_mut(), c.schedule) {
            s.started_at = state.started_at;
            wall_velocity = s.shear_velocity;
            if s.started_at.is_some() {
                // The velocity in force (perhaps set while halted) from the rewound step on.
                let v = s.shear_velocity;
                s.set_walls(self.run.sim.as_mut(), v)?;
            }
        }
        let stats = self.run.sim.stats();
        let dt = self.run.sim.dt();
        self.run.end_step = if self.run.scene.time.until == c.until {
            c.end_step
        } else {
            lsc_engine::physics::end_step(self.run.scene.time.until, c.snapshot.start_time, dt)
        };
        self.averaging.from = c.average_from;
        self.averaging.averages = averages;
        self.goals.forget();
        self.timing.warned_normal_speed = 0.0;
        self.phase.halted = None;
        self.phase.finished = false;
        self.phase.stepping = 0;
        self.checkpoints.last_step = stats.steps;
        self.checkpoints.schedule_from(stats.time);
        if let Some(vtk) = self.run.vtk.as_mut() {
            vtk.rewound_to(stats.time);
        }
        // Steps went back: the samples, the headline and the rate start afresh.
        self.publisher.rewound_to(stats.steps);
        Ok(format!(
            "rewound to the last good checkpoint {} at step {}, t = {:.6} s, dt = {} s; wall velocity {} m/s, end time {} s; {}",
            path.display(),
            stats.steps,
            stats.time,
            num(dt),
            lsc_shared::format::number(wall_velocity),
            lsc_shared::format::number(self.run.scene.time.until),
            if self.phase.paused {
                "paused (resume to continue)"
            } else {
                "running"
            }
        ))
    }
}
