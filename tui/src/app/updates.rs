//! What a source reports, taken in: [`App::apply`] of an [`Update`] (status, fields, events,
//! the link, replies to requests, the replay's position).

use super::{App, History};
use crate::input::Mode;
use crate::source::Update;
use lsc_shared::protocol::{
    Command, ControlReply, ControlRequest, EventFrame, EventKind, ReplyCode, RunState,
};

impl App {
    /// The averaging window as the details line shows it (`short`: at 80 columns): its span
    /// once open; before, when it opens (a start still ahead, or the walls' start).
    pub fn averaging_window(&self, short: bool) -> String {
        use lsc_shared::format::significant;
        let Some(s) = &self.status else {
            return String::new();
        };
        let from = s.averaging_from_s;
        let ahead = from - s.header.sim_time_s;
        if from.is_nan() {
            if short {
                "avg once the walls move"
            } else {
                "averaging from when the walls move"
            }
            .to_string()
        } else if ahead > 0.0 && s.averaging_samples == 0 {
            format!(
                "{} {} s (opens in {} s)",
                if short { "avg from" } else { "averaging from" },
                significant(from, 3),
                significant(ahead, 2)
            )
        } else {
            format!(
                "avg {}–{} s",
                significant(from, 3),
                significant(from + s.averaged_time_s, 3)
            )
        }
    }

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

#[cfg(test)]
mod tests {
    use crate::app::{App, SourceKind};
    use crate::palette::Palette;
    use crate::source::Update;

    /// The window's text with the status at `t` (s), the window from `from` with `samples`.
    fn window(t: f64, from: f64, samples: u64, short: bool) -> String {
        let mut app = App::new(
            SourceKind::Live {
                daemon: "demo".into(),
            },
            Palette::Indexed,
        );
        let mut s = crate::synthetic::status(t, 1);
        s.averaging_from_s = from;
        s.averaging_samples = samples;
        s.averaged_time_s = 0.0;
        app.apply(Update::Status(Box::new(s)));
        app.averaging_window(short)
    }

    #[test]
    fn a_window_not_yet_open_says_when_it_opens_not_an_empty_span() {
        assert_eq!(
            window(0.25, 0.6, 0, false),
            "averaging from 0.600 s (opens in 0.35 s)"
        );
        assert_eq!(
            window(0.25, 0.6, 0, true),
            "avg from 0.600 s (opens in 0.35 s)"
        );
        assert_eq!(
            window(0.25, f64::NAN, 0, false),
            "averaging from when the walls move"
        );
        assert_eq!(window(0.7, 0.6, 3, true), "avg 0.600–0.600 s");
    }
}
