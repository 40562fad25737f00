//! What the user asks for, carried out: [`App::update`] of an [`Action`] changes what is shown
//! and returns the commands for the source (control requests, the replay's player).

use super::{App, HEATMAP_FIELDS, Profile, STEP_KEY_COUNT, WALL_VELOCITY_STEP_M_S};
use crate::bus_client::next_request_id;
use crate::input::{Action, Mode};
use crate::params::{PARAMETERS, WALL_VELOCITY, run_now};
use crate::source::SourceCommand;
use lsc_shared::protocol::{Command, ControlRequest, MAX_WALL_VELOCITY, RunState};

impl App {
    fn control(&mut self, request: ControlRequest) -> Vec<SourceCommand> {
        if self.daemon_stopped {
            self.flash("the daemon stopped: nothing to control (q quits)", true);
            return Vec::new();
        }
        if !self.connected {
            self.note(f64::NAN, "not connected: request not sent", true);
            return Vec::new();
        }
        vec![SourceCommand::Control(request)]
    }

    fn live_only(&mut self, what: &str) -> Vec<SourceCommand> {
        self.note(
            f64::NAN,
            format!("{what}: only when attached to a daemon"),
            false,
        );
        Vec::new()
    }

    fn replay_only(&mut self, what: &str) -> Vec<SourceCommand> {
        self.note(f64::NAN, format!("{what}: only in a replay"), false);
        Vec::new()
    }

    /// Carry out what the user asked for; returns the commands for the source.
    pub fn update(&mut self, action: Action) -> Vec<SourceCommand> {
        let replay = self.is_replay();
        let id = next_request_id();
        match action {
            Action::Quit => {
                self.quit = true;
                Vec::new()
            }
            Action::Help => {
                self.mode = if self.mode == Mode::Help {
                    Mode::Normal
                } else {
                    Mode::Help
                };
                Vec::new()
            }
            Action::Log => {
                self.mode = if self.mode == Mode::Log {
                    Mode::Normal
                } else {
                    Mode::Log
                };
                self.log_scroll = 0;
                Vec::new()
            }
            Action::LogScroll(rows) => {
                let max = self.log.len().saturating_sub(1);
                self.log_scroll = self.log_scroll.saturating_add_signed(rows).min(max);
                Vec::new()
            }
            Action::ToggleBulk => {
                self.bulk_only = !self.bulk_only;
                Vec::new()
            }
            Action::Rewind if replay => self.live_only("rewind"),
            Action::Rewind => self.control(ControlRequest::new(id, Command::Rewind)),
            Action::Close => {
                self.mode = Mode::Normal;
                Vec::new()
            }
            Action::TogglePause if replay => vec![SourceCommand::TogglePlay],
            Action::TogglePause => {
                let command = match self.run_state() {
                    // A halted run (the guard stopped it) is resumed too: the daemon says when it cannot be.
                    Some(RunState::Paused | RunState::Halted) => Command::Resume,
                    _ => Command::Pause,
                };
                self.control(ControlRequest::new(id, command))
            }
            Action::Increase | Action::Decrease if replay => {
                vec![SourceCommand::Speed(action == Action::Increase)]
            }
            Action::Increase | Action::Decrease => {
                let Some(s) = self.status else {
                    self.note(f64::NAN, "no status from the daemon yet", true);
                    return Vec::new();
                };
                let base = self
                    .requested_wall_velocity
                    .unwrap_or(s.target_wall_velocity_m_s);
                if !base.is_finite() {
                    self.note(f64::NAN, "this scene has no moving walls", true);
                    return Vec::new();
                }
                let step = if action == Action::Increase {
                    WALL_VELOCITY_STEP_M_S
                } else {
                    -WALL_VELOCITY_STEP_M_S
                };
                // Round to the step so repeated presses land on round values.
                let v = (((base + step) / WALL_VELOCITY_STEP_M_S).round() * WALL_VELOCITY_STEP_M_S)
                    .clamp(-MAX_WALL_VELOCITY, MAX_WALL_VELOCITY);
                self.requested_wall_velocity = Some(v);
                self.control(WALL_VELOCITY.request(id, v))
            }
            Action::OpenEditor if replay => self.live_only("the parameter editor"),
            Action::OpenEditor => {
                self.mode = Mode::Editor;
                self.editor.message = None;
                self.fill_editor();
                Vec::new()
            }
            Action::Checkpoint if replay => self.live_only("checkpoint"),
            Action::Checkpoint => self.control(ControlRequest::new(id, Command::Checkpoint)),
            Action::Step if replay => self.live_only("step"),
            Action::Step => {
                self.control(ControlRequest::new(id, Command::Step).with_count(STEP_KEY_COUNT))
            }
            Action::NextField => {
                self.field = (self.field + 1) % HEATMAP_FIELDS.len();
                Vec::new()
            }
            Action::PreviousField => {
                self.field = (self.field + HEATMAP_FIELDS.len() - 1) % HEATMAP_FIELDS.len();
                Vec::new()
            }
            Action::SelectField(n) => {
                self.field = n.min(HEATMAP_FIELDS.len() - 1);
                Vec::new()
            }
            Action::NextProfile => {
                let i = Profile::ALL
                    .iter()
                    .position(|p| *p == self.profile)
                    .unwrap_or(0);
                self.profile = Profile::ALL[(i + 1) % Profile::ALL.len()];
                Vec::new()
            }
            Action::Height(up) => {
                let nz = self.fields.as_ref().map_or(1, |f| f.layout().nz.max(1)) as i32;
                self.height_offset = (self.height_offset + if up { 1 } else { -1 }).clamp(-nz, nz);
                Vec::new()
            }
            Action::SeekBy(dt) if replay => vec![SourceCommand::SeekBy(dt)],
            Action::SeekEnd(end) if replay => vec![SourceCommand::SeekEnd(end)],
            Action::SeekEvent(next) if replay => vec![SourceCommand::SeekEvent(next)],
            Action::SeekBy(_) | Action::SeekEnd(_) | Action::SeekEvent(_) => {
                self.replay_only("seeking")
            }
            Action::EditorMove(down) => {
                let n = PARAMETERS.len();
                self.editor.selected = (self.editor.selected + if down { 1 } else { n - 1 }) % n;
                self.editor.message = None;
                self.fill_editor();
                Vec::new()
            }
            Action::EditorChar(c) => {
                if self.editor.input.len() < 24 {
                    self.editor.input.push(c);
                }
                self.check_editor();
                Vec::new()
            }
            Action::EditorBackspace => {
                self.editor.input.pop();
                self.check_editor();
                Vec::new()
            }
            Action::EditorSubmit => {
                let p = PARAMETERS[self.editor.selected];
                match p.parse(&self.editor.input, run_now(self.status.as_ref())) {
                    Ok(v) => {
                        self.editor.message = Some((
                            format!(
                                "sent {} = {} {}…",
                                p.full_name(),
                                lsc_shared::format::number(v),
                                p.unit()
                            ),
                            false,
                        ));
                        if p.setting == lsc_shared::limits::Setting::WallVelocity {
                            self.requested_wall_velocity = Some(v);
                        }
                        self.control(p.request(id, v))
                    }
                    Err(e) => {
                        self.editor.message = Some((e, true));
                        Vec::new()
                    }
                }
            }
        }
    }

    fn fill_editor(&mut self) {
        let p = PARAMETERS[self.editor.selected];
        self.editor.input = match self.status.map(|s| p.current(&s)) {
            Some(v) if v.is_finite() && v.abs() < 1e300 => lsc_shared::format::short(v),
            _ => String::new(),
        };
        self.check_editor();
    }

    /// Check the input as typed (nothing typed yet is not a problem).
    fn check_editor(&mut self) {
        let p = PARAMETERS[self.editor.selected];
        self.editor.problem = if self.editor.input.trim().is_empty() {
            None
        } else {
            p.parse(&self.editor.input, run_now(self.status.as_ref()))
                .err()
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::SourceKind;
    use crate::palette::Palette;
    use crate::source::Update;
    use crate::synthetic;
    use lsc_shared::protocol::{ControlReply, ReplyCode, Text};

    fn live() -> App {
        let mut app = App::new(
            SourceKind::Live {
                daemon: "demo".into(),
            },
            Palette::Rgb,
        );
        app.apply(Update::Status(Box::new(synthetic::status(3.0, 1))));
        app
    }

    #[test]
    fn space_pauses_a_running_daemon_and_resumes_a_paused_one() {
        let mut app = live();
        let c = app.update(Action::TogglePause);
        assert!(matches!(c[..], [SourceCommand::Control(r)] if r.command == Command::Pause.code()));
        let mut s = synthetic::status(3.1, 2);
        s.state = RunState::Paused.code();
        app.apply(Update::Status(Box::new(s)));
        let c = app.update(Action::TogglePause);
        assert!(
            matches!(c[..], [SourceCommand::Control(r)] if r.command == Command::Resume.code())
        );
    }

    #[test]
    fn plus_steps_the_wall_velocity_from_the_last_request() {
        let mut app = live();
        let v = |c: &[SourceCommand]| match c {
            [SourceCommand::Control(r)] => r.value,
            _ => f64::NAN,
        };
        let a = v(&app.update(Action::Increase));
        let b = v(&app.update(Action::Increase));
        assert!(
            (a - 0.055).abs() < 1e-12 && (b - 0.06).abs() < 1e-12,
            "{a} {b}"
        );
    }

    #[test]
    fn editor_refuses_bad_input_and_shows_the_reply() {
        let mut app = live();
        app.update(Action::OpenEditor);
        assert_eq!(app.mode, Mode::Editor);
        assert_eq!(app.editor.input, "0.05");
        app.update(Action::EditorBackspace);
        app.update(Action::EditorChar('x'));
        assert!(app.update(Action::EditorSubmit).is_empty());
        let (msg, bad) = app.editor.message.clone().unwrap_or_default();
        assert!(bad && msg.contains("wall-velocity = \"0.0x\""), "{msg}");
        app.editor.input = "0.08".into();
        let c = app.update(Action::EditorSubmit);
        let [SourceCommand::Control(request)] = c[..] else {
            panic!("{c:?}")
        };
        app.apply(Update::Reply {
            request,
            outcome: Ok(ControlReply {
                code: ReplyCode::NotAllowed.code(),
                message: Text::new("still filling"),
                ..ControlReply::default()
            }),
        });
        let (msg, bad) = app.editor.message.clone().unwrap_or_default();
        assert!(bad && msg.contains("not allowed — still filling"), "{msg}");
    }

    #[test]
    fn replay_keys_drive_the_player() {
        let mut app = App::new(
            SourceKind::Replay {
                file: "x.mcap".into(),
            },
            Palette::Rgb,
        );
        assert_eq!(
            app.update(Action::TogglePause),
            vec![SourceCommand::TogglePlay]
        );
        assert_eq!(
            app.update(Action::Increase),
            vec![SourceCommand::Speed(true)]
        );
        assert_eq!(
            app.update(Action::SeekBy(-10.0)),
            vec![SourceCommand::SeekBy(-10.0)]
        );
        assert!(app.update(Action::Checkpoint).is_empty());
        assert!(
            app.log
                .back()
                .is_some_and(|l| l.text.contains("only when attached"))
        );
    }

    #[test]
    fn requests_wait_for_the_connection() {
        let mut app = App::new(
            SourceKind::Live {
                daemon: "demo".into(),
            },
            Palette::Rgb,
        );
        assert!(app.update(Action::Checkpoint).is_empty());
        app.apply(Update::Link {
            up: true,
            reason: "connected".into(),
        });
        assert_eq!(app.update(Action::Checkpoint).len(), 1);
        app.apply(Update::Link {
            up: false,
            reason: "daemon demo went away".into(),
        });
        assert!(!app.connected);
    }
}
