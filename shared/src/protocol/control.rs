//! Control requests and their replies: the commands a client may send, the limits of their
//! values and how the daemon answers.

use super::{FrameHeader, MAGIC, PROTOCOL_VERSION, RunState, Text};
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

/// What a control request asks for (its name is how `lsc ctl` spells it).
#[repr(u32)]
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::VariantArray,
    strum::FromRepr,
    strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "lowercase")]
pub enum Command {
    /// Pause after the current step.
    Pause,
    /// Resume stepping.
    Resume,
    /// While paused: take `count` steps (1 ..= [`MAX_STEP_REQUEST`]), then stay paused.
    Step,
    /// Set the shear velocity V (m/s, walls at ∓V/2) to `value`, from the next step.
    #[strum(serialize = "set wall-velocity")]
    SetWallVelocity,
    /// Restart the running averages with the window starting at `value` (s; from now to the end
    /// time: the samples before now were not kept, so a time in the past is refused).
    #[strum(serialize = "set averaging-from")]
    SetAveragingFrom,
    /// Set the publish rate of stream `count` ([`Stream`](super::Stream) id) to `value` Hz.
    #[strum(serialize = "set publish-rate")]
    SetPublishRate,
    /// Set the rate of recorded particle snapshots to `value` Hz (0: none).
    #[strum(serialize = "set record-particles-rate")]
    SetRecordParticlesRate,
    /// Set the simulated end time to `value` s (after the current time).
    #[strum(serialize = "set end-time")]
    SetEndTime,
    /// Set the simulated interval of periodic checkpoints to `value` s (0: none).
    #[strum(serialize = "set checkpoint-every")]
    SetCheckpointEvery,
    /// Write a checkpoint now.
    Checkpoint,
    /// Finish the step, close the recording, write a checkpoint and exit.
    Stop,
    /// Set the rate of recorded field frames to `value` Hz (0: none).
    #[strum(serialize = "set record-fields-rate")]
    SetRecordFieldsRate,
    /// Go back to the last good checkpoint this run wrote (or resumed from): the way out of a
    /// guard trip. The engine state, the schedule's start and the averages come from the file;
    /// the settings in force (wall velocity, end time, rates) stay as they are now, so a wall
    /// velocity set while halted applies from the rewound step.
    Rewind,
}

wire_codes!(Command, "command");

/// Most steps one `step` request may ask for.
pub const MAX_STEP_REQUEST: u64 = 10_000_000;
/// Largest shear velocity accepted, m/s (the paper uses 0.01–0.1 m/s; beyond a few m/s the
/// grains would be flung out of the cell within a few steps).
pub const MAX_WALL_VELOCITY: f64 = 10.0;
/// Highest publish or record rate accepted, Hz.
pub const MAX_RATE_HZ: f64 = 100.0;
/// Lowest non-zero publish or record rate accepted, Hz: one frame per 1000 s of wall clock
/// (anything slower cannot be told from off, and periods of 1e19 s overflowed the timers).
pub const MIN_RATE_HZ: f64 = 1e-3;

/// Check a publish or record rate of `hz`: within `lowest..=`[`MAX_RATE_HZ`], or 0 (off) when
/// `off_allowed`. The error says what is allowed; the caller names the field and the value, so
/// `lsc ctl set …`, the command line and the checkpoint loader apply one rule.
pub fn check_rate(hz: f64, lowest: f64, off_allowed: bool) -> Result<(), String> {
    if (off_allowed && hz == 0.0) || (lowest..=MAX_RATE_HZ).contains(&hz) {
        Ok(())
    } else if off_allowed {
        Err(format!("allowed 0 (off) or {lowest:e} to {MAX_RATE_HZ} Hz"))
    } else {
        Err(format!("allowed {lowest:e} to {MAX_RATE_HZ} Hz"))
    }
}

/// A control request: a command with its value or count. It has no frame header, so it carries
/// magic and version itself and the daemon refuses another release's request.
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
    #[serde(with = "crate::nullable")]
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

    /// The request with `value` (SI) set.
    pub fn with_value(mut self, value: f64) -> Self {
        self.value = value;
        self
    }

    /// The request with `count` set.
    pub fn with_count(mut self, count: u64) -> Self {
        self.count = count;
        self
    }
}

/// How a request was answered (its name is how `lsc ctl` reports a refusal).
#[repr(u32)]
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::VariantArray,
    strum::FromRepr,
    strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "lowercase")]
pub enum ReplyCode {
    /// Done (or, for pause/step/stop, accepted and applied between steps).
    Ok,
    /// A value is not allowed (NaN, out of range); the message names it and the range.
    #[strum(serialize = "invalid value")]
    InvalidValue,
    /// Not allowed in the current state (e.g. step while running).
    #[strum(serialize = "not allowed")]
    NotAllowed,
    /// Unknown command code.
    #[strum(serialize = "unknown command")]
    UnknownCommand,
    /// The request is of another protocol version.
    #[strum(serialize = "version mismatch")]
    VersionMismatch,
    /// The request could be carried out only in part (e.g. a checkpoint write failed).
    Failed,
    /// The request does not start with [`MAGIC`]: not an LSC request at all (another program's
    /// bytes, or a client whose layout is off), so no version can be read from it either.
    #[strum(serialize = "bad magic")]
    BadMagic,
}

wire_codes!(ReplyCode, "reply code");

/// The reply to a control request: the outcome, the state afterwards and the value now in
/// effect, so a client can show the result without waiting for the next status.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_off_or_between_a_thousandth_and_a_hundred_hertz() {
        assert!(check_rate(0.0, MIN_RATE_HZ, true).is_ok());
        assert!(check_rate(1e-3, MIN_RATE_HZ, true).is_ok());
        assert!(check_rate(100.0, MIN_RATE_HZ, true).is_ok());
        for bad in [1e-30, 1e-4, 100.5, f64::NAN, f64::INFINITY, -1.0] {
            let e = check_rate(bad, MIN_RATE_HZ, true).unwrap_err();
            assert!(e.contains("0 (off) or 1e-3 to 100 Hz"), "{bad}: {e}");
        }
        let e = check_rate(0.0, 0.2, false).unwrap_err();
        assert!(e.contains("allowed 2e-1 to 100 Hz"), "{e}");
    }
}
