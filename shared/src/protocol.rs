//! The live protocol between `lscd` and its clients over iceoryx2 shared memory: service names,
//! payload types (`#[repr(C)]`, each with a versioned header) and the service settings, defined
//! once here so that the daemon (which creates the services) and every client (which opens them)
//! agree bit for bit.
//!
//! Per daemon name N there are:
//! - `lsc/N/status` — [`StatusFrame`], latest wins, a late subscriber gets the last one;
//! - `lsc/N/fields` — `[f32]` with a [`FieldsHeader`], the running averages on the y–z grid laid
//!   out by `fields::FieldsLayout` next to the catalogue of quantities;
//! - `lsc/N/particles` — `[f32]` with a [`ParticlesHeader`], positions and orientations, thinned;
//! - `lsc/N/events` — [`EventFrame`], with a history so a late subscriber sees recent events;
//! - `lsc/N/control` — request-response, [`ControlRequest`] → [`ControlReply`];
//! - `lsc/N/notify` — an event service the daemon notifies after each publication (the id says
//!   which stream), so clients can wait instead of polling; its dead-notifier event tells them
//!   the daemon died.
//!
//! Every service carries the attribute [`PROTOCOL_ATTRIBUTE`] = [`PROTOCOL_VERSION`]; a client of
//! another version reads it (see [`protocol_mismatch`]) and says so instead of reading garbage.
//! Every frame header carries [`MAGIC`] and the version too.

use iceoryx2::prelude::*;
use iceoryx2::service::builder::{
    event as event_builder, publish_subscribe as pubsub_builder,
    request_response as request_builder,
};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Version of the payload types and service settings; bumped on any change to them.
pub const PROTOCOL_VERSION: u32 = 1;
/// First word of every header: "LSC" and a zero byte, little-endian.
pub const MAGIC: u32 = u32::from_le_bytes(*b"LSC\0");
/// Service attribute holding [`PROTOCOL_VERSION`] as decimal text.
pub const PROTOCOL_ATTRIBUTE: &str = "lsc.protocol";
/// Longest daemon name, bytes.
pub const MAX_DAEMON_NAME: usize = 64;
/// Events kept for late subscribers.
pub const EVENT_HISTORY: usize = 64;
/// Largest grid the fields service is sized for at first (it grows by powers of two).
pub const INITIAL_FIELDS_SLICE: usize = 64 * 1024;
/// Floats per published particle: x, y, z (m), then the orientation quaternion w, x, y, z.
pub const FLOATS_PER_PARTICLE: usize = 7;

/// Serde helpers writing non-finite f64 as `null` and reading `null` back as NaN (JSON has no
/// NaN; serde_json would write `null` and then refuse to read it).
pub mod nullable {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Write a finite value as a number, anything else as `null`.
    pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
        if value.is_finite() {
            s.serialize_f64(*value)
        } else if value.is_infinite() {
            s.serialize_str(if *value > 0.0 { "inf" } else { "-inf" })
        } else {
            s.serialize_none()
        }
    }

    /// Read a number, `null` (NaN) or `"inf"` / `"-inf"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Number(f64),
            Text(String),
            Null(()),
        }
        Ok(match Option::<Repr>::deserialize(d)? {
            Some(Repr::Number(v)) => v,
            Some(Repr::Text(t)) if t == "inf" => f64::INFINITY,
            Some(Repr::Text(t)) if t == "-inf" => f64::NEG_INFINITY,
            _ => f64::NAN,
        })
    }
}

/// A daemon name that is not allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct NameError {
    /// The name given.
    pub name: String,
}

impl fmt::Display for NameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "daemon name = {:?}: allowed 1 to {MAX_DAEMON_NAME} characters of A–Z, a–z, 0–9, '.', '_', '-'",
            self.name
        )
    }
}

impl std::error::Error for NameError {}

/// Check a daemon name: 1–64 characters of letters, digits, `.`, `_`, `-` (it becomes part of
/// service and file names).
pub fn validate_daemon_name(name: &str) -> Result<(), NameError> {
    let ok = !name.is_empty()
        && name.len() <= MAX_DAEMON_NAME
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'.' || b == b'_' || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(NameError {
            name: name.to_string(),
        })
    }
}

/// A daemon name derived from a scene name: invalid characters become `-`, cut to the maximum.
pub fn daemon_name_for_scene(scene: &str) -> String {
    let mut name: String = scene
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '_' || c == '-' {
                c
            } else {
                '-'
            }
        })
        .take(MAX_DAEMON_NAME)
        .collect();
    if name.is_empty() {
        name.push_str("lsc");
    }
    name
}

/// The service names of one daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceNames {
    /// `lsc/N/status`.
    pub status: String,
    /// `lsc/N/fields`.
    pub fields: String,
    /// `lsc/N/particles`.
    pub particles: String,
    /// `lsc/N/events`.
    pub events: String,
    /// `lsc/N/control`.
    pub control: String,
    /// `lsc/N/notify`.
    pub notify: String,
}

impl ServiceNames {
    /// The names for daemon `daemon` (checked by [`validate_daemon_name`]).
    pub fn new(daemon: &str) -> Result<Self, NameError> {
        validate_daemon_name(daemon)?;
        let n = |s: &str| format!("lsc/{daemon}/{s}");
        Ok(Self {
            status: n("status"),
            fields: n("fields"),
            particles: n("particles"),
            events: n("events"),
            control: n("control"),
            notify: n("notify"),
        })
    }
}

/// The daemon name in a status service name `lsc/N/status`, if it is one.
pub fn daemon_of_status_service(service: &str) -> Option<&str> {
    let rest = service.strip_prefix("lsc/")?;
    let name = rest.strip_suffix("/status")?;
    validate_daemon_name(name).ok().map(|_| name)
}

/// Ids of the notifications on `lsc/N/notify`: which stream has a new sample.
#[repr(usize)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// A new [`StatusFrame`].
    Status = 1,
    /// New fields.
    Fields = 2,
    /// New particles.
    Particles = 3,
    /// A new event.
    Events = 4,
}

impl Stream {
    /// The stream of a notification id.
    pub fn from_id(id: usize) -> Option<Self> {
        match id {
            1 => Some(Self::Status),
            2 => Some(Self::Fields),
            3 => Some(Self::Particles),
            4 => Some(Self::Events),
            _ => None,
        }
    }
}

/// Why a frame cannot be read.
#[derive(Debug, Clone, PartialEq)]
pub enum ProtocolError {
    /// The first word is not [`MAGIC`].
    BadMagic(u32),
    /// Another protocol version.
    Version {
        /// The peer's version.
        theirs: u32,
    },
    /// The slice is shorter than its header says.
    Truncated {
        /// Floats needed.
        needed: usize,
        /// Floats present.
        present: usize,
    },
}

impl fmt::Display for ProtocolError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadMagic(m) => write!(f, "not an lsc frame (magic {m:#010x})"),
            Self::Version { theirs } => write!(
                f,
                "the daemon speaks protocol version {theirs}, this program version {PROTOCOL_VERSION}: use an lsc and lscd of the same release"
            ),
            Self::Truncated { needed, present } => write!(
                f,
                "frame truncated: {present} values where the header announces {needed}"
            ),
        }
    }
}

impl std::error::Error for ProtocolError {}

/// The header at the start of every frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("lsc::FrameHeader")]
pub struct FrameHeader {
    /// [`MAGIC`].
    pub magic: u32,
    /// [`PROTOCOL_VERSION`].
    pub version: u32,
    /// Sequence number of this frame on its stream, from 1; a gap means frames were lost.
    pub seq: u64,
    /// Simulation step the frame describes.
    pub step: u64,
    /// Simulated time, s.
    #[serde(with = "crate::protocol::nullable")]
    pub sim_time_s: f64,
}

impl Default for FrameHeader {
    fn default() -> Self {
        Self::new(0, 0, 0.0)
    }
}

impl FrameHeader {
    /// A header of this protocol version.
    pub fn new(seq: u64, step: u64, sim_time_s: f64) -> Self {
        Self {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            seq,
            step,
            sim_time_s,
        }
    }

    /// Ok when the frame is of this protocol version.
    pub fn check(&self) -> Result<(), ProtocolError> {
        if self.magic != MAGIC {
            return Err(ProtocolError::BadMagic(self.magic));
        }
        if self.version != PROTOCOL_VERSION {
            return Err(ProtocolError::Version {
                theirs: self.version,
            });
        }
        Ok(())
    }
}

/// `ALL` (every variant, in wire-code order), `code` and `from_code` of a fieldless enum whose
/// discriminants are 0, 1, 2, … in declaration order: the one way the protocol's enums travel.
macro_rules! wire_codes {
    ($ty:ident, $what:literal: $($v:ident),+ $(,)?) => {
        impl $ty {
            #[doc = concat!("Every ", $what, ", in code order.")]
            pub const ALL: [$ty; [$(stringify!($v)),+].len()] = [$(Self::$v),+];

            /// The wire code.
            pub fn code(self) -> u32 {
                self as u32
            }

            #[doc = concat!("The ", $what, " of a wire code.")]
            pub fn from_code(code: u32) -> Option<Self> {
                Self::ALL.get(code as usize).copied()
            }
        }
    };
}

/// What the run is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Shear cell: the filling settles with the walls at rest.
    Filling,
    /// Stepping (walls moving in a shear cell).
    Running,
    /// Paused by a request; resumes on request.
    Paused,
    /// The stability guard stopped the run; it waits for a checkpoint or stop (see the events).
    Halted,
    /// Reached its end time; still serving until stopped.
    Finished,
    /// Shutting down (finishing the recording and the checkpoint).
    Stopping,
}

wire_codes!(RunState, "state": Filling, Running, Paused, Halted, Finished, Stopping);

impl RunState {
    /// Lower-case name, as `lsc list` prints it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Filling => "filling",
            Self::Running => "running",
            Self::Paused => "paused",
            Self::Halted => "halted",
            Self::Finished => "finished",
            Self::Stopping => "stopping",
        }
    }
}

impl fmt::Display for RunState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The daemon's status, published a few times a second (SI units).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("lsc::StatusFrame")]
pub struct StatusFrame {
    /// Header (step and simulated time of the status).
    pub header: FrameHeader,
    /// [`RunState`] code.
    pub state: u32,
    /// Process id of the daemon.
    pub pid: u32,
    /// Worker threads of the force computation.
    pub threads: u32,
    /// 1 while a recording is being written.
    pub recording: u32,
    /// Time step, s.
    #[serde(with = "crate::protocol::nullable")]
    pub dt_s: f64,
    /// End time of the run, s.
    #[serde(with = "crate::protocol::nullable")]
    pub end_time_s: f64,
    /// Steps per wall-clock second over the last status interval.
    #[serde(with = "crate::protocol::nullable")]
    pub steps_per_second: f64,
    /// Estimated wall-clock seconds to the end time (infinite when paused).
    #[serde(with = "crate::protocol::nullable")]
    pub eta_s: f64,
    /// Kinetic energy of the grains, J.
    #[serde(with = "crate::protocol::nullable")]
    pub kinetic_energy_j: f64,
    /// Largest overlap as a fraction of the smaller radius of the pair.
    #[serde(with = "crate::protocol::nullable")]
    pub max_overlap_fraction: f64,
    /// Contacts in the last step.
    pub contacts: u64,
    /// Spheres in the engine (grain members and walls).
    pub spheres: u64,
    /// Grains (rigid bodies, or mobile spheres in a scene of spheres).
    pub grains: u64,
    /// Shear velocity V of the cell (walls at ∓V/2 along x), m/s; NaN when the scene has none.
    #[serde(with = "crate::protocol::nullable")]
    pub wall_velocity_m_s: f64,
    /// Set shear velocity that applies once the filling has settled, m/s (NaN without a cell).
    #[serde(with = "crate::protocol::nullable")]
    pub target_wall_velocity_m_s: f64,
    /// Start of the averaging window, s.
    #[serde(with = "crate::protocol::nullable")]
    pub averaging_from_s: f64,
    /// Simulated time averaged so far, s.
    #[serde(with = "crate::protocol::nullable")]
    pub averaged_time_s: f64,
    /// Samples in the running averages.
    pub averaging_samples: u64,
    /// Headline average θx in the shear band, rad (NaN until defined).
    #[serde(with = "crate::protocol::nullable")]
    pub theta_x_band_rad: f64,
    /// Its batch-means standard error, rad (NaN until two batches).
    #[serde(with = "crate::protocol::nullable")]
    pub theta_x_band_error_rad: f64,
    /// Headline average packing fraction in the shear band.
    #[serde(with = "crate::protocol::nullable")]
    pub packing_fraction_band: f64,
    /// Its standard error.
    #[serde(with = "crate::protocol::nullable")]
    pub packing_fraction_band_error: f64,
    /// Headline average effective friction coefficient in the band.
    #[serde(with = "crate::protocol::nullable")]
    pub friction_coefficient_band: f64,
    /// Its standard error.
    #[serde(with = "crate::protocol::nullable")]
    pub friction_coefficient_band_error: f64,
    /// Status publications per second (wall clock).
    #[serde(with = "crate::protocol::nullable")]
    pub status_rate_hz: f64,
    /// Field publications per second (wall clock).
    #[serde(with = "crate::protocol::nullable")]
    pub fields_rate_hz: f64,
    /// Particle publications per second (wall clock).
    #[serde(with = "crate::protocol::nullable")]
    pub particles_rate_hz: f64,
    /// Particle snapshots recorded per second (wall clock; status and events are recorded as
    /// published).
    #[serde(with = "crate::protocol::nullable")]
    pub record_particles_rate_hz: f64,
    /// Field frames recorded per second (wall clock; 0 in recordings made before it existed).
    #[serde(with = "crate::protocol::nullable", default)]
    pub record_fields_rate_hz: f64,
    /// Simulated seconds between periodic checkpoints (0: none).
    #[serde(with = "crate::protocol::nullable")]
    pub checkpoint_every_s: f64,
    /// Step of the last checkpoint written (0: none yet).
    pub last_checkpoint_step: u64,
    /// Events published so far (the seq of the newest).
    pub events: u64,
    /// Name of the scene being run.
    pub scene: Text,
}

impl Default for StatusFrame {
    fn default() -> Self {
        let nan = f64::NAN;
        Self {
            header: FrameHeader::default(),
            state: RunState::Filling.code(),
            pid: 0,
            threads: 0,
            recording: 0,
            dt_s: nan,
            end_time_s: nan,
            steps_per_second: 0.0,
            eta_s: f64::INFINITY,
            kinetic_energy_j: nan,
            max_overlap_fraction: nan,
            contacts: 0,
            spheres: 0,
            grains: 0,
            wall_velocity_m_s: nan,
            target_wall_velocity_m_s: nan,
            averaging_from_s: nan,
            averaged_time_s: 0.0,
            averaging_samples: 0,
            theta_x_band_rad: nan,
            theta_x_band_error_rad: nan,
            packing_fraction_band: nan,
            packing_fraction_band_error: nan,
            friction_coefficient_band: nan,
            friction_coefficient_band_error: nan,
            status_rate_hz: 0.0,
            fields_rate_hz: 0.0,
            particles_rate_hz: 0.0,
            record_particles_rate_hz: 0.0,
            record_fields_rate_hz: 0.0,
            checkpoint_every_s: 0.0,
            last_checkpoint_step: 0,
            events: 0,
            scene: Text::default(),
        }
    }
}

impl StatusFrame {
    /// The run state (Halted for an unknown code, which a checked header rules out).
    pub fn run_state(&self) -> RunState {
        RunState::from_code(self.state).unwrap_or(RunState::Halted)
    }
}

/// Bytes of text in an [`EventFrame`] or [`ControlReply`].
pub const TEXT_BYTES: usize = 240;

/// UTF-8 text of at most [`TEXT_BYTES`] bytes in a fixed buffer (cut at a character boundary).
#[repr(C)]
#[derive(Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lsc::Text")]
pub struct Text {
    len: u32,
    bytes: [u8; TEXT_BYTES],
}

impl Default for Text {
    fn default() -> Self {
        Self {
            len: 0,
            bytes: [0; TEXT_BYTES],
        }
    }
}

impl Text {
    /// `s`, cut to fit at a character boundary.
    pub fn new(s: &str) -> Self {
        let mut end = s.len().min(TEXT_BYTES);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        let mut t = Self::default();
        t.bytes[..end].copy_from_slice(&s.as_bytes()[..end]);
        t.len = end as u32;
        t
    }

    /// The text (empty if the bytes are not valid UTF-8).
    pub fn as_str(&self) -> &str {
        let n = (self.len as usize).min(TEXT_BYTES);
        std::str::from_utf8(&self.bytes[..n]).unwrap_or("")
    }
}

impl Serialize for Text {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Self::new(&String::deserialize(d)?))
    }
}

impl fmt::Debug for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

/// What an event reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The run started (or resumed from a checkpoint).
    Started,
    /// Shear cell: the filling settled and the walls started.
    WallsStarted,
    /// Paused on request.
    Paused,
    /// Resumed on request.
    Resumed,
    /// K steps taken on request while paused.
    Stepped,
    /// The shear velocity changed (value: new, previous: old; m/s).
    WallVelocity,
    /// The averaging window changed (value: new start, s).
    AveragingWindow,
    /// A publish or record rate changed (value: Hz).
    Rate,
    /// The end time changed (value: new, previous: old; s).
    EndTime,
    /// A checkpoint was written (the text names the file).
    Checkpoint,
    /// Something the user should know (a refused request, a failed write, ...).
    Warning,
    /// The stability guard stopped the run (the text says why).
    GuardTripped,
    /// The run reached its end time.
    Finished,
    /// The daemon is stopping.
    Stopping,
}

wire_codes!(EventKind, "kind":
    Started, WallsStarted, Paused, Resumed, Stepped, WallVelocity, AveragingWindow, Rate, EndTime,
    Checkpoint, Warning, GuardTripped, Finished, Stopping,
);

impl EventKind {
    /// Lower-case name (the JSON spelling).
    pub fn name(self) -> &'static str {
        match self {
            Self::Started => "started",
            Self::WallsStarted => "walls_started",
            Self::Paused => "paused",
            Self::Resumed => "resumed",
            Self::Stepped => "stepped",
            Self::WallVelocity => "wall_velocity",
            Self::AveragingWindow => "averaging_window",
            Self::Rate => "rate",
            Self::EndTime => "end_time",
            Self::Checkpoint => "checkpoint",
            Self::Warning => "warning",
            Self::GuardTripped => "guard_tripped",
            Self::Finished => "finished",
            Self::Stopping => "stopping",
        }
    }

    /// Warnings and guard trips are shown prominently.
    pub fn is_warning(self) -> bool {
        matches!(self, Self::Warning | Self::GuardTripped)
    }
}

/// One event of the run.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Default)]
#[type_name("lsc::EventFrame")]
pub struct EventFrame {
    /// Header (seq counts events from 1).
    pub header: FrameHeader,
    /// [`EventKind`] code.
    pub kind: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// The new value where the kind has one (SI), else NaN.
    pub value: f64,
    /// The previous value where the kind has one, else NaN.
    pub previous: f64,
    /// What happened, in words.
    pub text: Text,
}

impl EventFrame {
    /// The kind (Warning for an unknown code).
    pub fn event_kind(&self) -> EventKind {
        EventKind::from_code(self.kind).unwrap_or(EventKind::Warning)
    }
}

/// Header of a fields frame: the slice holds `fields::FieldsLayout::len` floats.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Default, Serialize, Deserialize)]
#[type_name("lsc::FieldsHeader")]
pub struct FieldsHeader {
    /// Header (step and time of the last sample).
    pub header: FrameHeader,
    /// Grid cells along y.
    pub ny: u32,
    /// Grid cells along z.
    pub nz: u32,
    /// Samples averaged.
    pub samples: u64,
    /// Complete batches behind the standard errors.
    pub complete_batches: u64,
    /// Start of the averaging window, s.
    #[serde(with = "crate::protocol::nullable")]
    pub window_from_s: f64,
    /// Simulated time spanned by the samples, s.
    #[serde(with = "crate::protocol::nullable")]
    pub averaged_time_s: f64,
    /// Length of the periodic x extent averaged over, m.
    #[serde(with = "crate::protocol::nullable")]
    pub x_length_m: f64,
}

/// Header of a particles frame: `count` particles of [`FLOATS_PER_PARTICLE`] floats.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Default, Serialize, Deserialize)]
#[type_name("lsc::ParticlesHeader")]
pub struct ParticlesHeader {
    /// Header.
    pub header: FrameHeader,
    /// Grains in the run.
    pub total: u64,
    /// Grains in this frame (every `stride`-th).
    pub count: u64,
    /// Thinning: every this many grains is sent.
    pub stride: u32,
    /// [`FLOATS_PER_PARTICLE`].
    pub floats_per_particle: u32,
}

/// What a control request asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Command {
    /// Pause after the current step.
    Pause,
    /// Resume stepping.
    Resume,
    /// While paused: take `count` steps (1 ..= [`MAX_STEP_REQUEST`]), then stay paused.
    Step,
    /// Set the shear velocity V (m/s, walls at ∓V/2) to `value`, from the next step.
    SetWallVelocity,
    /// Restart the running averages with the window starting at `value` (s; the current time if
    /// it lies in the past).
    SetAveragingFrom,
    /// Set the publish rate of stream `count` ([`Stream`] id) to `value` Hz.
    SetPublishRate,
    /// Set the rate of recorded particle snapshots to `value` Hz (0: none).
    SetRecordParticlesRate,
    /// Set the simulated end time to `value` s (after the current time).
    SetEndTime,
    /// Set the simulated interval of periodic checkpoints to `value` s (0: none).
    SetCheckpointEvery,
    /// Write a checkpoint now.
    Checkpoint,
    /// Finish the step, close the recording, write a checkpoint and exit.
    Stop,
    /// Set the rate of recorded field frames to `value` Hz (0: none).
    SetRecordFieldsRate,
}

wire_codes!(Command, "command":
    Pause, Resume, Step, SetWallVelocity, SetAveragingFrom, SetPublishRate,
    SetRecordParticlesRate, SetEndTime, SetCheckpointEvery, Checkpoint, Stop, SetRecordFieldsRate,
);

impl Command {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pause => "pause",
            Self::Resume => "resume",
            Self::Step => "step",
            Self::SetWallVelocity => "set wall-velocity",
            Self::SetAveragingFrom => "set averaging-from",
            Self::SetPublishRate => "set publish-rate",
            Self::SetRecordParticlesRate => "set record-particles-rate",
            Self::SetEndTime => "set end-time",
            Self::SetCheckpointEvery => "set checkpoint-every",
            Self::Checkpoint => "checkpoint",
            Self::Stop => "stop",
            Self::SetRecordFieldsRate => "set record-fields-rate",
        }
    }
}

/// Most steps one `step` request may ask for.
pub const MAX_STEP_REQUEST: u64 = 10_000_000;
/// Largest shear velocity accepted, m/s (the paper uses 0.01–0.1 m/s; beyond a few m/s the
/// grains would be flung out of the cell within a few steps).
pub const MAX_WALL_VELOCITY: f64 = 10.0;
/// Highest publish or record rate accepted, Hz.
pub const MAX_RATE_HZ: f64 = 100.0;

/// A control request.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("lsc::ControlRequest")]
pub struct ControlRequest {
    /// [`MAGIC`].
    pub magic: u32,
    /// [`PROTOCOL_VERSION`].
    pub version: u32,
    /// Chosen by the client; echoed in the reply.
    pub id: u64,
    /// [`Command`] code.
    pub command: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// The value (SI) where the command has one.
    #[serde(with = "crate::protocol::nullable")]
    pub value: f64,
    /// The count where the command has one.
    pub count: u64,
}

impl Default for ControlRequest {
    fn default() -> Self {
        Self::new(0, Command::Pause)
    }
}

impl ControlRequest {
    /// A request for `command` without value or count.
    pub fn new(id: u64, command: Command) -> Self {
        Self {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            id,
            command: command.code(),
            reserved: 0,
            value: f64::NAN,
            count: 0,
        }
    }

    /// With `value`.
    pub fn with_value(mut self, value: f64) -> Self {
        self.value = value;
        self
    }

    /// With `count`.
    pub fn with_count(mut self, count: u64) -> Self {
        self.count = count;
        self
    }
}

/// How a request was answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplyCode {
    /// Done (or, for pause/step/stop, accepted and applied between steps).
    Ok,
    /// A value is not allowed (NaN, out of range); the message names it and the range.
    InvalidValue,
    /// Not allowed in the current state (e.g. step while running).
    NotAllowed,
    /// Unknown command code.
    UnknownCommand,
    /// The request is of another protocol version.
    VersionMismatch,
    /// The request could be carried out only in part (e.g. a checkpoint write failed).
    Failed,
}

wire_codes!(ReplyCode, "reply code":
    Ok, InvalidValue, NotAllowed, UnknownCommand, VersionMismatch, Failed,
);

/// The reply to a control request.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lsc::ControlReply")]
pub struct ControlReply {
    /// Header (the daemon's step and time when it answered; seq = the request id).
    pub header: FrameHeader,
    /// [`ReplyCode`] code.
    pub code: u32,
    /// [`RunState`] code after the request.
    pub state: u32,
    /// The value now in effect where the command has one (SI), else NaN.
    pub value: f64,
    /// What was done, or why not.
    pub message: Text,
}

impl Default for ControlReply {
    fn default() -> Self {
        Self {
            header: FrameHeader::default(),
            code: ReplyCode::Ok.code(),
            state: RunState::Running.code(),
            value: f64::NAN,
            message: Text::default(),
        }
    }
}

impl ControlReply {
    /// The reply code (Failed for an unknown code).
    pub fn reply_code(&self) -> ReplyCode {
        ReplyCode::from_code(self.code).unwrap_or(ReplyCode::Failed)
    }
}

/// Status service: latest wins, the last one kept for late subscribers, one publisher (which is
/// how a second daemon of the same name is refused).
pub fn status_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<StatusFrame, (), S> {
    builder
        .publish_subscribe::<StatusFrame>()
        .max_publishers(1)
        .max_subscribers(32)
        .history_size(1)
        .subscriber_max_buffer_size(4)
        .enable_safe_overflow(true)
}

/// Fields service: slices grown by powers of two, latest wins, last one kept.
pub fn fields_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<[f32], FieldsHeader, S> {
    builder
        .publish_subscribe::<[f32]>()
        .user_header::<FieldsHeader>()
        .max_publishers(1)
        .max_subscribers(32)
        .history_size(1)
        .subscriber_max_buffer_size(2)
        .enable_safe_overflow(true)
}

/// Particles service: like the fields.
pub fn particles_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<[f32], ParticlesHeader, S> {
    builder
        .publish_subscribe::<[f32]>()
        .user_header::<ParticlesHeader>()
        .max_publishers(1)
        .max_subscribers(32)
        .history_size(1)
        .subscriber_max_buffer_size(2)
        .enable_safe_overflow(true)
}

/// Events service: the last [`EVENT_HISTORY`] kept for late subscribers.
pub fn events_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<EventFrame, (), S> {
    builder
        .publish_subscribe::<EventFrame>()
        .max_publishers(1)
        .max_subscribers(32)
        .history_size(EVENT_HISTORY)
        .subscriber_max_buffer_size(EVENT_HISTORY)
        .enable_safe_overflow(true)
}

/// Control service: one server (the daemon), many clients.
pub fn control_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> request_builder::Builder<ControlRequest, (), ControlReply, (), S> {
    builder
        .request_response::<ControlRequest, ControlReply>()
        .max_servers(1)
        .max_clients(32)
        .max_active_requests_per_client(4)
        .max_response_buffer_size(4)
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
}

/// Notify service: one notifier (the daemon), many listeners; ids are [`Stream`]s.
pub fn notify_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> event_builder::Builder<S> {
    builder
        .event()
        .max_notifiers(1)
        .max_listeners(32)
        .event_id_max_value(8)
}

/// The attributes every side opens services with: this protocol version. The daemon passes it to
/// `open_or_create_with_attributes` (a new service gets the attribute, an existing one must have
/// it); clients to `open_with_attributes`. Nothing else is an attribute: a service outlives its
/// daemon while clients hold it, so a scene name or pid would go stale (they are in
/// [`StatusFrame`]).
pub fn client_requirements() -> Result<AttributeVerifier, Box<dyn std::error::Error>> {
    Ok(AttributeVerifier::new().require(
        &PROTOCOL_ATTRIBUTE.try_into()?,
        &PROTOCOL_VERSION.to_string().as_str().try_into()?,
    )?)
}

/// The value of attribute `key` in `attributes`, if set.
pub fn attribute(attributes: &AttributeSet, key: &str) -> Option<String> {
    attributes
        .iter()
        .find(|a| a.key().as_bytes() == key.as_bytes())
        .map(|a| a.value().to_string())
}

/// If a service's attributes say another protocol version, the error a client reports.
pub fn protocol_mismatch(attributes: &AttributeSet) -> Option<ProtocolError> {
    let theirs = attribute(attributes, PROTOCOL_ATTRIBUTE)?;
    let theirs: u32 = theirs.parse().unwrap_or(u32::MAX);
    (theirs != PROTOCOL_VERSION).then_some(ProtocolError::Version { theirs })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked_and_parsed_back() {
        let names = ServiceNames::new("demo-1").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(names.status, "lsc/demo-1/status");
        assert_eq!(daemon_of_status_service(&names.status), Some("demo-1"));
        assert_eq!(daemon_of_status_service("lsc/a/b/status"), None);
        assert_eq!(daemon_of_status_service("lsc/demo/fields"), None);
        for bad in ["", "a/b", "a b", &"x".repeat(65)] {
            let e = validate_daemon_name(bad).expect_err(bad);
            assert!(e.to_string().contains("allowed"), "{e}");
        }
        assert_eq!(
            daemon_name_for_scene("paper ar5/overlap"),
            "paper-ar5-overlap"
        );
    }

    #[test]
    fn header_versions_are_checked() {
        let mut h = FrameHeader::new(1, 2, 3.0);
        assert_eq!(h.check(), Ok(()));
        h.version = PROTOCOL_VERSION + 1;
        let e = h.check().expect_err("other version");
        assert!(e.to_string().contains("protocol version"), "{e}");
        h.magic = 7;
        assert!(matches!(h.check(), Err(ProtocolError::BadMagic(7))));
    }

    #[test]
    fn codes_round_trip() {
        for s in RunState::ALL {
            assert_eq!(RunState::from_code(s.code()), Some(s));
        }
        for k in EventKind::ALL {
            assert_eq!(EventKind::from_code(k.code()), Some(k));
        }
        for c in Command::ALL {
            assert_eq!(Command::from_code(c.code()), Some(c));
        }
        for r in ReplyCode::ALL {
            assert_eq!(ReplyCode::from_code(r.code()), Some(r));
        }
        assert_eq!(Command::from_code(99), None);
    }

    #[test]
    fn text_is_cut_at_a_character_boundary() {
        let long = "é".repeat(200);
        let t = Text::new(&long);
        assert!(t.as_str().len() <= TEXT_BYTES);
        assert!(long.starts_with(t.as_str()));
        assert_eq!(Text::new("paused").as_str(), "paused");
    }

    #[test]
    fn services_open_with_the_settings_they_were_created_with()
    -> Result<(), Box<dyn std::error::Error>> {
        let node = NodeBuilder::new().create::<local::Service>()?;
        let names = ServiceNames::new("protocol-test")?;
        let attrs = client_requirements()?;
        let created = status_service(node.service_builder(&names.status.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let publisher = created.publisher_builder().create()?;
        let frame = StatusFrame {
            header: FrameHeader::new(1, 2, 0.5),
            ..StatusFrame::default()
        };
        publisher.send_copy(frame)?;
        let opened = status_service(node.service_builder(&names.status.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?;
        assert_eq!(
            attribute(opened.attributes(), PROTOCOL_ATTRIBUTE),
            Some(PROTOCOL_VERSION.to_string())
        );
        assert_eq!(protocol_mismatch(opened.attributes()), None);
        let subscriber = opened.subscriber_builder().create()?;
        // A second publisher of the same name is refused: how a second daemon is kept out.
        assert!(opened.publisher_builder().create().is_err());
        // The late subscriber gets the last status as soon as the publisher looks for new
        // connections (the daemon does at every publication and between steps while paused).
        iceoryx2::port::update_connections::UpdateConnections::update_connections(&publisher)?;
        let got = subscriber.receive()?.map(|s| *s);
        assert_eq!(got.map(|s| s.header), Some(frame.header));

        let fields = fields_service(node.service_builder(&names.fields.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let fields_pub = fields
            .publisher_builder()
            .initial_max_slice_len(16)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()?;
        let fields_sub = fields_service(node.service_builder(&names.fields.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?
            .subscriber_builder()
            .create()?;
        let mut sample = fields_pub.loan_slice_uninit(100)?;
        *sample.user_header_mut() = FieldsHeader {
            ny: 7,
            ..FieldsHeader::default()
        };
        let sample = sample.write_from_fn(|i| i as f32);
        sample.send()?;
        let got = fields_sub.receive()?.ok_or("no fields")?;
        assert_eq!(
            (got.user_header().ny, got.payload().len(), got.payload()[99]),
            (7, 100, 99.0)
        );

        let control = control_service(node.service_builder(&names.control.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let server = control.server_builder().create()?;
        let client = control_service(node.service_builder(&names.control.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?
            .client_builder()
            .create()?;
        let pending = client.send_copy(ControlRequest::new(5, Command::Pause))?;
        let request = server.receive()?.ok_or("no request")?;
        assert_eq!(request.id, 5);
        request.send_copy(ControlReply {
            message: Text::new("paused"),
            ..ControlReply::default()
        })?;
        let reply = pending.receive()?.ok_or("no reply")?;
        assert_eq!(reply.message.as_str(), "paused");

        let notify = notify_service(node.service_builder(&names.notify.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let notifier = notify.notifier_builder().create()?;
        let listener = notify_service(node.service_builder(&names.notify.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?
            .listener_builder()
            .create()?;
        notifier.notify_with_custom_event_id(EventId::new(Stream::Fields as usize))?;
        let mut ids = Vec::new();
        listener.try_wait(|a| ids.push(Stream::from_id(a.id.as_value())))?;
        assert_eq!(ids, vec![Some(Stream::Fields)]);
        Ok(())
    }
}
