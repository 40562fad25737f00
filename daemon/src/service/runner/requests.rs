//! Control requests: each is checked against the run's state and carried out between two steps;
//! every path answers, with the reason when it refuses.

use super::Loop;
use crate::service::checkpoint::tripped_path;
use lsc_engine::physics::GuardTrip;
use lsc_shared::format::number;
use lsc_shared::limits::{RunNow, Setting, check_step_count};
use lsc_shared::protocol::{
    Command, ControlReply, ControlRequest, EventKind, FrameHeader, MAGIC, PROTOCOL_VERSION,
    ReplyCode, RunState, Stream, Text,
};
use std::time::{Duration, Instant};

/// Shortest wall time between two checkpoints written on request: later requests are answered
/// with the one just written (94 requests a second cut the steps per second by 3.4×).
pub const MIN_CHECKPOINT_REQUEST_INTERVAL: Duration = Duration::from_secs(1);
/// … and at least this many times as long as the last one took to write, so that a flood costs
/// a large scene at most about a tenth of its time.
pub const CHECKPOINT_REQUEST_COST_FACTOR: u32 = 10;
/// Window of the log of refused requests: the first one is logged, the rest counted and summed
/// up in one line when the window has passed.
pub const REFUSAL_LOG_WINDOW: Duration = Duration::from_secs(10);

/// What keeps a flood of requests cheap: the last checkpoint written on request (for
/// coalescing) and the refusals not yet logged.
#[derive(Debug, Default)]
pub(super) struct Floods {
    /// Changes made by control requests (and guard trips) so far: a checkpoint request is
    /// coalesced with the last one only while this has not moved.
    pub(super) revision: u64,
    /// The last checkpoint written on request: when, how long it took, the revision of the
    /// settings then, the step and the reply's text.
    last_checkpoint: Option<(Instant, Duration, u64, u64, String)>,
    /// When the current window of the refusal log opened (`None`: no refusal logged lately).
    refusals_from: Option<Instant>,
    /// Refusals counted, not logged, in the current window.
    refusals_unlogged: u64,
}

impl Floods {
    /// Log a refused request: the first of a window as it is, the rest counted.
    pub(super) fn refused(&mut self, line: String) {
        let now = Instant::now();
        match self.refusals_from {
            Some(from) if now.duration_since(from) < REFUSAL_LOG_WINDOW => {
                self.refusals_unlogged += 1;
            }
            _ => {
                self.summarise_refusals();
                tracing::warn!("{line}");
                self.refusals_from = Some(now);
            }
        }
    }

    /// Log how many refusals were counted and not logged, once their window has passed (or
    /// at once with `now`, at the end of the run).
    pub(super) fn summarise_refusals_due(&mut self, now: bool) {
        if let Some(from) = self.refusals_from
            && (now || from.elapsed() >= REFUSAL_LOG_WINDOW)
        {
            self.summarise_refusals();
            self.refusals_from = None;
        }
    }

    fn summarise_refusals(&mut self) {
        if self.refusals_unlogged > 0 {
            tracing::warn!(
                "{} more requests refused in the last {} s (logged once per {} s)",
                self.refusals_unlogged,
                self.refusals_from.map_or(0, |t| t
                    .elapsed()
                    .as_secs()
                    .min(REFUSAL_LOG_WINDOW.as_secs())),
                REFUSAL_LOG_WINDOW.as_secs()
            );
            self.refusals_unlogged = 0;
        }
    }
}

impl Loop {
    /// The reply to a checkpoint request when one was written on request so recently (and
    /// nothing was changed by a request since) that this one is coalesced with it.
    fn coalesced_checkpoint(&self) -> Option<ControlReply> {
        let (at, took, revision, step, text) = self.floods.last_checkpoint.as_ref()?;
        let wait = MIN_CHECKPOINT_REQUEST_INTERVAL.max(*took * CHECKPOINT_REQUEST_COST_FACTOR);
        let age = at.elapsed();
        if *revision != self.floods.revision || age >= wait {
            return None;
        }
        Some(self.reply(
            ReplyCode::Ok,
            *step as f64,
            format!(
                "{text} (written {:.2} s ago; checkpoint requests are served at most once per {:.1} s, the next in {:.2} s)",
                age.as_secs_f64(),
                wait.as_secs_f64(),
                (wait - age).as_secs_f64()
            ),
        ))
    }

    /// What the limits of a setting depend on: the simulated time and time step now.
    fn now(&self) -> RunNow {
        RunNow {
            sim_time_s: self.run.sim.stats().time,
            dt_s: self.run.sim.dt(),
        }
    }

    /// The refusal of `v` for `setting` by the one rule of `lsc_shared::limits`, if it is
    /// outside the range.
    fn refusal(&self, setting: Setting, v: f64) -> Option<ControlReply> {
        setting
            .check(v, self.now())
            .err()
            .map(|e| self.reply(ReplyCode::InvalidValue, f64::NAN, e))
    }

    /// The reply to a request that sets `setting` to the value it has already: done, and no
    /// event (a change that changes nothing is not one).
    fn unchanged(&self, setting: Setting, v: f64) -> ControlReply {
        self.reply(
            ReplyCode::Ok,
            v,
            format!(
                "{} is {} {} already: nothing changed",
                setting.name(),
                number(v),
                setting.unit()
            ),
        )
    }

    fn reply(&self, code: ReplyCode, value: f64, message: impl AsRef<str>) -> ControlReply {
        let s = self.run.sim.stats();
        ControlReply {
            header: FrameHeader::new(0, s.steps, s.time),
            code: code.code(),
            state: self.state().code(),
            value,
            message: Text::new(message.as_ref()),
        }
    }

    /// Check a request and carry it out; every path answers.
    pub(super) fn answer(&mut self, q: &ControlRequest) -> ControlReply {
        let mut reply = self.answer_inner(q);
        reply.header.seq = q.id;
        reply.state = self.state().code();
        reply
    }

    fn answer_inner(&mut self, q: &ControlRequest) -> ControlReply {
        use ReplyCode::*;
        // -0 is 0: a value is set, compared and echoed without its sign bit.
        let q = &ControlRequest {
            value: q.value + 0.0,
            ..*q
        };
        if q.magic != MAGIC {
            return self.reply(
                BadMagic,
                f64::NAN,
                format!(
                    "not an LSC request: magic {:#010x}, allowed {MAGIC:#010x} (\"LSC\\0\"); use lsc, or a client that follows the wire contract",
                    q.magic
                ),
            );
        }
        if q.version != PROTOCOL_VERSION {
            return self.reply(
                VersionMismatch,
                f64::NAN,
                format!(
                    "request of protocol version {}; this daemon speaks version {PROTOCOL_VERSION}: use lsc and lscd of the same release",
                    q.version
                ),
            );
        }
        let Some(command) = Command::from_code(q.command) else {
            let known: Vec<&str> = Command::ALL.iter().map(|c| c.name()).collect();
            return self.reply(
                UnknownCommand,
                f64::NAN,
                format!(
                    "command code {}: allowed 0..={} ({})",
                    q.command,
                    Command::ALL.len() - 1,
                    known.join(", ")
                ),
            );
        };
        let s = self.run.sim.stats();
        let state = self.state();
        let not_in = |me: &Self, what: &str| {
            me.reply(
                NotAllowed,
                f64::NAN,
                format!("{what} is not allowed while the run is {state}"),
            )
        };
        match command {
            Command::Pause => match state {
                RunState::Paused => self.reply(Ok, f64::NAN, "already paused"),
                RunState::Halted => {
                    self.phase.paused = true;
                    self.reply(
                        Ok,
                        f64::NAN,
                        "the run stays halted by the guard; after rewind or resume it will be paused",
                    )
                }
                RunState::Running | RunState::Filling => {
                    self.phase.paused = true;
                    self.phase.stepping = 0;
                    let text = format!("paused at step {}, t = {:.6} s", s.steps, s.time);
                    self.emit(EventKind::Paused, f64::NAN, f64::NAN, text.clone());
                    self.reply(Ok, f64::NAN, text)
                }
                _ => not_in(self, "pause"),
            },
            Command::Resume => match state {
                RunState::Running | RunState::Filling => {
                    self.reply(Ok, f64::NAN, "already running")
                }
                RunState::Paused => {
                    self.phase.paused = false;
                    let text = format!("resumed at step {}, t = {:.6} s", s.steps, s.time);
                    self.emit(EventKind::Resumed, f64::NAN, f64::NAN, text.clone());
                    self.reply(Ok, f64::NAN, text)
                }
                RunState::Halted => {
                    if matches!(self.phase.halted, Some(GuardTrip::NonFinite { .. })) {
                        return self.reply(
                            NotAllowed,
                            f64::NAN,
                            "resume is not allowed after non-finite values: the state is lost past the last checkpoint; stop and resume from the checkpoint with a smaller time step",
                        );
                    }
                    self.phase.halted = None;
                    self.phase.paused = false;
                    let text = format!(
                        "resumed after the guard trip at step {}, t = {:.6} s, from the tripped state (the guard keeps watching; lsc ctl rewind goes back to the last good checkpoint instead)",
                        s.steps, s.time
                    );
                    self.emit(EventKind::Resumed, f64::NAN, f64::NAN, text.clone());
                    self.reply(Ok, f64::NAN, text)
                }
                _ => not_in(self, "resume"),
            },
            Command::Step => {
                if state != RunState::Paused {
                    return self.reply(
                        NotAllowed,
                        f64::NAN,
                        format!("step K is for a paused run; the run is {state}: pause first"),
                    );
                }
                if let Err(e) = check_step_count(q.count) {
                    return self.reply(InvalidValue, f64::NAN, e);
                }
                let room = self.run.end_step.saturating_sub(s.steps);
                if room == 0 {
                    return self.reply(
                        NotAllowed,
                        f64::NAN,
                        "the run is at its end time: set a later end-time first",
                    );
                }
                self.phase.stepping = q.count.min(room);
                self.reply(
                    Ok,
                    self.phase.stepping as f64,
                    format!(
                        "stepping {} steps from step {}, then paused",
                        self.phase.stepping, s.steps
                    ),
                )
            }
            Command::SetWallVelocity => self.set_wall_velocity(q.value),
            Command::SetAveragingFrom => {
                let v = q.value;
                if let Some(refusal) = self.refusal(Setting::AveragingFrom, v) {
                    return refusal;
                }
                if self.averaging.averages.is_none() {
                    return self.reply(
                        NotAllowed,
                        f64::NAN,
                        "this run computes no averages (start it with services or --fields-out)",
                    );
                }
                let until = self.run.scene.time.until;
                if v > until {
                    return self.reply(
                        InvalidValue,
                        f64::NAN,
                        format!(
                            "averaging-from = {} s: allowed up to the end time ({} s): a window opening later averages nothing; set end-time first",
                            number(v),
                            number(until)
                        ),
                    );
                }
                // Within the rounding of the time as printed, "now" is now.
                let from = v.max(s.time);
                match self.restart_averages(from) {
                    Err(e) => self.reply(Failed, f64::NAN, e),
                    Result::Ok(()) => {
                        let old = self.averaging.from.unwrap_or(f64::NAN);
                        self.averaging.from = Some(from);
                        let text = if from > s.time {
                            format!(
                                "averaging window restarted: it opens at t = {from:.6} s (in {} s of simulated time)",
                                number(
                                    format!("{:.4e}", from - s.time)
                                        .parse()
                                        .unwrap_or(from - s.time)
                                )
                            )
                        } else {
                            format!("averaging window restarted from now, t = {from:.6} s")
                        };
                        self.emit(EventKind::AveragingWindow, from, old, text.clone());
                        self.reply(Ok, from, text)
                    }
                }
            }
            Command::SetPublishRate => {
                let v = q.value;
                let Some(stream) = Stream::from_id(q.count as usize)
                    .filter(|s| !matches!(s, Stream::Events | Stream::Grains))
                else {
                    return self.reply(
                        InvalidValue,
                        f64::NAN,
                        format!(
                            "publish-rate stream = {}: allowed 1 (status), 2 (fields), 3 (particles); events are never rate-limited, grains go with the particles",
                            q.count
                        ),
                    );
                };
                let setting = Setting::PublishRate(stream);
                if let Some(refusal) = self.refusal(setting, v) {
                    return refusal;
                }
                let rates = &self.run.rates;
                let now = match stream {
                    Stream::Status => rates.status_hz,
                    Stream::Fields => rates.fields_hz,
                    _ => rates.particles_hz,
                };
                if now == v {
                    return self.unchanged(setting, v);
                }
                let old = match stream {
                    Stream::Status => std::mem::replace(&mut self.run.rates.status_hz, v),
                    Stream::Fields => std::mem::replace(&mut self.run.rates.fields_hz, v),
                    _ => std::mem::replace(&mut self.run.rates.particles_hz, v),
                };
                let text = format!("{stream:?} publish rate {} → {} Hz", number(old), number(v));
                self.emit(EventKind::Rate, v, old, text.clone());
                self.reply(Ok, v, text)
            }
            Command::SetRecordParticlesRate | Command::SetRecordFieldsRate => {
                let (what, setting) = if command == Command::SetRecordFieldsRate {
                    ("fields", Setting::RecordFieldsRate)
                } else {
                    ("particles", Setting::RecordParticlesRate)
                };
                let v = q.value;
                if let Some(refusal) = self.refusal(setting, v) {
                    return refusal;
                }
                if !self.out.recording() {
                    return self.reply(
                        NotAllowed,
                        f64::NAN,
                        "this daemon is not recording (start it with --record FILE.mcap)",
                    );
                }
                let rate = if command == Command::SetRecordFieldsRate {
                    &mut self.run.rates.record_fields_hz
                } else {
                    &mut self.run.rates.record_particles_hz
                };
                if *rate == v {
                    return self.unchanged(setting, v);
                }
                let old = std::mem::replace(rate, v);
                let text = format!("recorded {what} {} → {} Hz", number(old), number(v));
                self.emit(EventKind::Rate, v, old, text.clone());
                self.reply(Ok, v, text)
            }
            Command::SetEndTime => {
                let v = q.value;
                if let Some(refusal) = self.refusal(Setting::EndTime, v) {
                    return refusal;
                }
                let old = self.run.scene.time.until;
                if old == v {
                    return self.unchanged(Setting::EndTime, v);
                }
                self.run.scene.time.until = v;
                let dt = self.run.sim.dt();
                self.run.end_step =
                    lsc_engine::physics::end_step(v, s.time - s.steps as f64 * dt, dt);
                if self.phase.finished {
                    self.phase.finished = false;
                    self.phase.paused = true;
                }
                let text = format!("end time {} → {} s", number(old), number(v));
                self.emit(EventKind::EndTime, v, old, text.clone());
                self.reply(Ok, v, text)
            }
            Command::SetCheckpointEvery => {
                let v = q.value;
                if let Some(refusal) = self.refusal(Setting::CheckpointEvery, v) {
                    return refusal;
                }
                if self.checkpoints.every == v {
                    return self.unchanged(Setting::CheckpointEvery, v);
                }
                let old = std::mem::replace(&mut self.checkpoints.every, v);
                self.checkpoints.schedule_from(s.time);
                let text = format!(
                    "periodic checkpoints every {} → {} s of simulated time",
                    number(old),
                    number(v)
                );
                self.emit(EventKind::Rate, v, old, text.clone());
                self.reply(Ok, v, text)
            }
            Command::Checkpoint => {
                if matches!(self.phase.halted, Some(GuardTrip::NonFinite { .. })) {
                    return self.reply(
                        NotAllowed,
                        f64::NAN,
                        format!(
                            "checkpoint is not allowed: the state holds non-finite values ({})",
                            self.last_good_text()
                        ),
                    );
                }
                if let Some(reply) = self.coalesced_checkpoint() {
                    return reply;
                }
                let started = Instant::now();
                match self.write_checkpoint("on request") {
                    Result::Ok(text) => {
                        self.floods.last_checkpoint = Some((
                            Instant::now(),
                            started.elapsed(),
                            self.floods.revision,
                            s.steps,
                            text.clone(),
                        ));
                        self.reply(Ok, s.steps as f64, text)
                    }
                    Err(e) => self.reply(Failed, f64::NAN, e),
                }
            }
            Command::Stop => {
                self.checkpoints.on_exit = true;
                self.phase.stopping = Some("stop requested".to_string());
                let checkpoint = if self.phase.halted.is_some() {
                    format!(
                        "writing the tripped state to {} ({})",
                        tripped_path(&self.run.files.checkpoint).display(),
                        self.last_good_text()
                    )
                } else {
                    "writing the checkpoint".to_string()
                };
                self.reply(
                    Ok,
                    f64::NAN,
                    format!(
                        "stopping at step {}: closing the recording and {checkpoint}",
                        s.steps
                    ),
                )
            }
            Command::Rewind => {
                if !matches!(
                    state,
                    RunState::Halted | RunState::Paused | RunState::Finished
                ) {
                    return self.reply(
                        NotAllowed,
                        f64::NAN,
                        format!("rewind is for a halted, paused or finished run; the run is {state}: pause first"),
                    );
                }
                match self.rewind() {
                    Result::Ok(text) => {
                        let s = self.run.sim.stats();
                        self.emit(EventKind::Resumed, s.steps as f64, f64::NAN, text.clone());
                        self.reply(Ok, s.steps as f64, text)
                    }
                    Err(e) => self.reply(Failed, f64::NAN, e),
                }
            }
        }
    }

    fn set_wall_velocity(&mut self, v: f64) -> ControlReply {
        use ReplyCode::*;
        if let Some(refusal) = self.refusal(Setting::WallVelocity, v) {
            return refusal;
        }
        let Some(schedule) = self.run.schedule.as_mut() else {
            return self.reply(
                NotAllowed,
                f64::NAN,
                "this scene has no shear cell walls to move",
            );
        };
        let old = schedule.shear_velocity;
        if old == v {
            return self.unchanged(Setting::WallVelocity, v);
        }
        let text = if schedule.started_at.is_some() {
            if let Err(e) = schedule.set_walls(self.run.sim.as_mut(), v) {
                return self.reply(Failed, f64::NAN, e);
            }
            format!(
                "wall velocity {} → {} m/s (walls at ∓{} m/s)",
                number(old),
                number(v),
                number(0.5 * v)
            )
        } else {
            schedule.shear_velocity = v;
            format!(
                "wall velocity {} → {} m/s, from when the filling has settled",
                number(old),
                number(v)
            )
        };
        self.emit(EventKind::WallVelocity, v, old, text.clone());
        self.reply(Ok, v, text)
    }
}
