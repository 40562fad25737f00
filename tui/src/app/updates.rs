//! What a source reports, taken in: [`App::apply`] of an [`Update`] (status, fields, events,
//! the link, replies to requests, the replay's position).

use super::{App, History};
use crate::input::Mode;
use crate::source::Update;
use lsc_shared::protocol::{
    Command, ControlReply, ControlRequest, EventFrame, EventKind, ReplyCode, RunState,
};

impl App {
    /// Take in what a source reported.
    pub fn apply(&mut self, update: Update) {
        match update {
            Update::Status(s) => {
                if self
                    .requested_wall_velocity
                    .is_some_and(|v| (v - s.target_wall_velocity_m_s).abs() < 1e-12)
                {
                    self.requested_wall_velocity = None;
                }
                if !self.is_replay() {
                    if self.events_seen_at_start.is_none() {
                        self.events_seen_at_start = Some(s.events);
                    }
                    if s.run_state() == RunState::Stopping {
                        self.daemon_stopped = true;
                    }
                    // The recording was lost while the run goes on.
                    if let Some(old) = self.status
                        && old.recording != 0
                        && s.recording == 0
                        && !self.daemon_stopped
                    {
                        self.bell = true;
                        self.note(
                            s.header.sim_time_s,
                            "the daemon stopped recording (see the warning above)",
                            true,
                        );
                    }
                }
                self.history.push(&s);
                self.status = Some(*s);
                self.status_age_s = 0;
                if !self.is_replay() {
                    self.connected = true;
                }
            }
            Update::History(s) => self.history.push(&s),
            Update::Fields(f) => self.fields = Some(*f),
            Update::Particles(p) => self.particles = Some(p),
            Update::Event(e) => self.event(&e),
            Update::Link { up, reason } => {
                self.connected = up;
                if up {
                    // The daemon's event history follows: do not show it twice.
                    self.log.retain(|l| l.sim_time_s.is_nan());
                }
                self.note(f64::NAN, reason.clone(), !up);
                self.link = reason;
            }
            Update::Reply { request, outcome } => self.reply(request, outcome),
            Update::Timeline(t) => self.timeline = Some(t),
            Update::Position(p) => self.position = Some(p),
            Update::Reset => {
                self.status = None;
                self.fields = None;
                self.particles = None;
                self.history = History::default();
                self.log.retain(|l| l.sim_time_s.is_nan());
            }
            Update::Note(n) => self.note(f64::NAN, n, true),
        }
    }

    fn event(&mut self, e: &EventFrame) {
        let kind = e.event_kind();
        self.note(
            e.header.sim_time_s,
            e.text.as_str().to_string(),
            kind.is_warning(),
        );
        if self.is_replay() {
            return;
        }
        if kind == EventKind::Stopping {
            self.daemon_stopped = true;
        }
        let new = self
            .events_seen_at_start
            .is_some_and(|seen| e.header.seq > seen);
        if new && matches!(kind, EventKind::Finished | EventKind::GuardTripped) {
            self.bell = true;
        }
    }

    fn reply(&mut self, request: ControlRequest, outcome: Result<ControlReply, String>) {
        let command = Command::from_code(request.command).map_or("?", Command::name);
        let (text, ok) = match &outcome {
            Ok(r) if r.reply_code() == ReplyCode::Ok => {
                if request.command == Command::SetWallVelocity.code()
                    && r.value.is_finite()
                    && let Some(s) = &mut self.status
                {
                    s.target_wall_velocity_m_s = r.value;
                }
                (format!("{command}: ok — {}", r.message.as_str()), true)
            }
            Ok(r) => (
                format!(
                    "{command}: {} — {}",
                    r.reply_code().name(),
                    r.message.as_str()
                ),
                false,
            ),
            Err(e) => (format!("{command}: {e}"), false),
        };
        if !ok {
            self.requested_wall_velocity = None;
        }
        if self.mode == Mode::Editor {
            self.editor.message = Some((text.clone(), !ok));
        }
        // What was done is logged once, by the daemon's event; refusals have none.
        if !ok {
            self.note(f64::NAN, text.clone(), true);
        }
        self.flash(text, !ok);
    }
}
