//! The state of the interactive client and how it changes: [`App::apply`] takes what a source
//! reports, [`App::update`] takes what the user asks for and returns the commands for the source.
//! No I/O here and no drawing (see [`crate::views`]).

use crate::client::next_request_id;
use crate::history::History;
use crate::input::{Action, Mode};
use crate::palette::Palette;
use crate::params::{PARAMETERS, WALL_VELOCITY, run_now};
use crate::source::{Position, SourceCommand, Timeline, Update};
use lsc_shared::fields::FieldsFrame;
use lsc_shared::protocol::{
    Command, ControlRequest, EventFrame, EventKind, MAX_WALL_VELOCITY, ParticlesHeader, ReplyCode,
    RunState, StatusFrame,
};
use std::collections::VecDeque;

/// Fields the heat map can show, in key order (1 … 0, then the rest by `f`).
pub const HEATMAP_FIELDS: [&str; 12] = [
    "packing_fraction",
    "theta_x",
    "stress_xx",
    "stress_yy",
    "stress_zz",
    "shear_stress",
    "pressure",
    "friction_coefficient",
    "strain_rate",
    "velocity_x",
    "viscosity",
    "inertial_number",
];

/// Step of `+`/`-` on the wall velocity, m/s.
pub const WALL_VELOCITY_STEP_M_S: f64 = 0.005;
/// Steps taken by `s` while paused.
pub const STEP_KEY_COUNT: u64 = 100;
/// Lines of the event log kept.
pub const LOG_LINES: usize = 200;
/// Seconds (ticks) a reply stays in the key line.
pub const FLASH_TICKS: u32 = 8;

/// A profile along y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, strum::VariantArray)]
pub enum Profile {
    /// θx(y), averaged over the height (the daemon's `theta_x_profile`).
    ThetaX,
    /// φ(y) in the selected row of cells.
    PackingFraction,
    /// v_x(y) in the selected row of cells.
    VelocityX,
    /// Surface height h(y) (the depression over the band).
    SurfaceHeight,
}

impl Profile {
    /// Every profile, in `v` order (the declaration order).
    pub const ALL: &[Profile] = <Self as strum::VariantArray>::VARIANTS;

    /// The catalogue entry the profile reads.
    pub fn field(self) -> &'static str {
        match self {
            Self::ThetaX => "theta_x_profile",
            Self::PackingFraction => "packing_fraction",
            Self::VelocityX => "velocity_x",
            Self::SurfaceHeight => "surface_height",
        }
    }

    /// True for profiles taken at a chosen height.
    pub fn at_height(self) -> bool {
        matches!(self, Self::PackingFraction | Self::VelocityX)
    }
}

/// Live or replay.
#[derive(Debug, Clone, PartialEq)]
pub enum SourceKind {
    /// Attached to daemon `daemon`.
    Live {
        /// Its name.
        daemon: String,
    },
    /// Replaying recording `file`.
    Replay {
        /// Its file name.
        file: String,
    },
}

/// One line of the event log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// Simulated time, s (NaN for the client's own notes).
    pub sim_time_s: f64,
    /// The text.
    pub text: String,
    /// Shown as a warning.
    pub warning: bool,
}

/// The parameter editor.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Editor {
    /// Index into [`PARAMETERS`].
    pub selected: usize,
    /// The value being typed.
    pub input: String,
    /// What is wrong with the input as typed so far (checked at every key by the daemon's rule).
    pub problem: Option<String>,
    /// Why the input was refused, or the daemon's reply.
    pub message: Option<(String, bool)>,
}

/// The state of the client.
#[derive(Debug, Clone)]
pub struct App {
    /// Live or replay.
    pub kind: SourceKind,
    /// Latest status.
    pub status: Option<StatusFrame>,
    /// Latest field averages.
    pub fields: Option<FieldsFrame>,
    /// Latest particle frame header.
    pub particles: Option<ParticlesHeader>,
    /// Event log, oldest first.
    pub log: VecDeque<LogLine>,
    /// Live: connected to the daemon.
    pub connected: bool,
    /// Live: what happened to the link last.
    pub link: String,
    /// Replay: the recording's timeline.
    pub timeline: Option<Timeline>,
    /// Replay: where the player is.
    pub position: Option<Position>,
    /// Index into [`HEATMAP_FIELDS`].
    pub field: usize,
    /// Profile shown on the left.
    pub profile: Profile,
    /// Rows of cells above (+) or below (−) the automatic height of the height profiles (half
    /// the mean surface height, so it starts inside the bed and follows it).
    pub height_offset: i32,
    /// Heat maps colour only bulk cells (φ ≥ [`lsc_shared::fields::BULK_MIN_PACKING_FRACTION`]).
    pub bulk_only: bool,
    /// The log overlay: lines scrolled up from the newest.
    pub log_scroll: usize,
    /// The last reply (or note) for the key line, with whether it is a refusal, and its age.
    pub flash: Option<(String, bool, u32)>,
    /// Live: the daemon stopped (its `stopping` event came, or its state said so).
    pub daemon_stopped: bool,
    /// The run over time (sparklines).
    pub history: History,
    /// Live: events up to this number were published before this client saw a status (no
    /// bell for them).
    events_seen_at_start: Option<u64>,
    /// Ring the terminal bell at the next draw (a run finished, halted or lost its recording).
    pub bell: bool,
    /// Wall clock, s since the epoch, as of the last tick (what "done at", uptimes and ages
    /// are reckoned from; tests set it).
    pub now_unix_s: f64,
    /// Where keys go.
    pub mode: Mode,
    /// The parameter editor.
    pub editor: Editor,
    /// How values become colours or glyphs.
    pub palette: Palette,
    /// Set when the user quits.
    pub quit: bool,
    /// Live: seconds (ticks) since the last status.
    pub status_age_s: u32,
    /// The wall velocity last asked for, m/s (until the status shows it).
    requested_wall_velocity: Option<f64>,
}

impl App {
    /// A client of `kind`, drawing with `palette`.
    pub fn new(kind: SourceKind, palette: Palette) -> Self {
        Self {
            kind,
            status: None,
            fields: None,
            particles: None,
            log: VecDeque::new(),
            connected: false,
            link: "connecting…".into(),
            timeline: None,
            position: None,
            field: 0,
            profile: Profile::ThetaX,
            height_offset: 0,
            bulk_only: true,
            log_scroll: 0,
            flash: None,
            daemon_stopped: false,
            history: History::default(),
            events_seen_at_start: None,
            bell: false,
            now_unix_s: crate::format::unix_now(),
            mode: Mode::Normal,
            editor: Editor::default(),
            palette,
            quit: false,
            status_age_s: 0,
            requested_wall_velocity: None,
        }
    }

    /// Once a second: age the status and the reply in the key line.
    pub fn tick(&mut self) {
        self.status_age_s = self.status_age_s.saturating_add(1);
        self.now_unix_s = crate::format::unix_now();
        if let Some((_, _, age)) = &mut self.flash {
            *age += 1;
            if *age >= FLASH_TICKS {
                self.flash = None;
            }
        }
    }

    /// Show `text` in the key line for a few seconds.
    pub fn flash(&mut self, text: impl Into<String>, bad: bool) {
        self.flash = Some((text.into(), bad, 0));
    }

    /// Whether the bell is due (and clear it).
    pub fn take_bell(&mut self) -> bool {
        std::mem::take(&mut self.bell)
    }

    /// True when replaying.
    pub fn is_replay(&self) -> bool {
        matches!(self.kind, SourceKind::Replay { .. })
    }

    /// The run state, if a status arrived.
    pub fn run_state(&self) -> Option<RunState> {
        self.status.map(|s| s.run_state())
    }

    /// Add a line to the log.
    pub fn note(&mut self, sim_time_s: f64, text: impl Into<String>, warning: bool) {
        self.log.push_back(LogLine {
            sim_time_s,
            text: text.into(),
            warning,
        });
        while self.log.len() > LOG_LINES {
            self.log.pop_front();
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

    /// The row of cells the height profiles use: half the mean surface height (inside the bed,
    /// following it), moved by ↑/↓.
    pub fn profile_row(&self) -> usize {
        let Some(f) = self.fields.as_ref() else {
            return 0;
        };
        let nz = f.layout().nz.max(1);
        let z = f.z_edges();
        let surface = f.get("surface_height").map(|h| {
            let finite: Vec<f64> = h
                .value
                .iter()
                .filter(|v| v.is_finite())
                .map(|&v| f64::from(v))
                .collect();
            finite.iter().sum::<f64>() / finite.len().max(1) as f64
        });
        let auto = match (surface, z.first()) {
            (Some(h), Some(&z0)) if h.is_finite() && h > f64::from(z0) => {
                let half = 0.5 * (f64::from(z0) + h);
                z.partition_point(|&e| f64::from(e) <= half)
                    .saturating_sub(1)
            }
            _ => nz / 3,
        };
        (auto as i64 + i64::from(self.height_offset)).clamp(0, nz as i64 - 1) as usize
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

    fn reply(
        &mut self,
        request: ControlRequest,
        outcome: Result<lsc_shared::protocol::ControlReply, String>,
    ) {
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
            Some(v) if v.is_finite() && v.abs() < 1e300 => crate::format::short(v),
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
    use crate::synthetic;
    use lsc_shared::protocol::{ControlReply, Text};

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
