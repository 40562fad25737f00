//! The state of the interactive client and how it changes: [`App::apply`] (in `updates`) takes
//! what a source reports, [`App::update`] (in `actions`) takes what the user asks for and returns
//! the commands for the source. No I/O here and no drawing (see [`crate::views`]).

mod actions;
mod updates;

use crate::history::History;
use crate::input::Mode;
use crate::palette::Palette;
use crate::source::{Position, Timeline};
use lsc_shared::fields::FieldsFrame;
use lsc_shared::protocol::{ParticlesHeader, RunState, StatusFrame};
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

/// Heat-map fields that span decades in one bed (η from ~1 Pa s in the band to ~10⁵ Pa s in the
/// creeping bed, I and γ̇ alike): coloured on a log scale, which their legend says.
pub const LOG_SCALE_FIELDS: [&str; 3] = ["strain_rate", "viscosity", "inertial_number"];

/// Step of `+`/`-` on the wall velocity, m/s.
pub(crate) const WALL_VELOCITY_STEP_M_S: f64 = 0.005;
/// Steps taken by `s` while paused.
pub(crate) const STEP_KEY_COUNT: u64 = 100;
/// Lines of the event log kept.
pub(crate) const LOG_LINES: usize = 200;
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
    pub(crate) fn at_height(self) -> bool {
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
            now_unix_s: crate::wall_clock::unix_now(),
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
        self.now_unix_s = crate::wall_clock::unix_now();
        if let Some((_, _, age)) = &mut self.flash {
            *age += 1;
            if *age >= FLASH_TICKS {
                self.flash = None;
            }
        }
    }

    /// Show `text` in the key line for a few seconds.
    pub(crate) fn flash(&mut self, text: impl Into<String>, bad: bool) {
        self.flash = Some((text.into(), bad, 0));
    }

    /// Whether the bell is due (and clear it).
    pub fn take_bell(&mut self) -> bool {
        std::mem::take(&mut self.bell)
    }

    /// True when replaying.
    pub(crate) fn is_replay(&self) -> bool {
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
}
