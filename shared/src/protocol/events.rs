//! What happened in the run: the event kinds and the event frame, kept in a history for late
//! subscribers.

use super::{FrameHeader, Text};
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

/// What an event reports (its name is also its JSON spelling).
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
#[strum(serialize_all = "snake_case")]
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
    /// The automatic time step was chosen again (value: new, previous: old; s; the text says
    /// why), or a contact was faster than the step assumes (text only).
    TimeStep,
}

wire_codes!(EventKind, "kind");

impl EventKind {
    /// Warnings and guard trips are shown prominently.
    pub fn is_warning(self) -> bool {
        matches!(self, Self::Warning | Self::GuardTripped)
    }
}

/// One event of the run, as published and recorded: what happened, in words and as numbers.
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
