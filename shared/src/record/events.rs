//! The `/events` channel (`foxglove.Log`): the event text at its [`LogLevel`], kind, header,
//! value and previous under `lsc`.

use super::codec::{DecodeError, timestamp};
use crate::nullable;
use crate::protocol::{EventFrame, EventKind, FrameHeader, Text};
use serde::{Deserialize, Serialize};
use serde_json::json;

#[derive(Serialize, Deserialize)]
struct EventDetails {
    header: FrameHeader,
    kind: EventKind,
    #[serde(with = "nullable")]
    value: f64,
    #[serde(with = "nullable")]
    previous: f64,
}

#[derive(Deserialize)]
struct EventRecord {
    message: String,
    lsc: EventDetails,
}

/// How serious a recorded event is: its `foxglove.LogLevel` in `/events`, and the level the
/// daemon logs it at. The recording's, not the wire's: a live [`EventFrame`] has only its kind,
/// and a failure goes out live as a [`EventKind::Warning`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    /// Information (`foxglove.LogLevel` INFO = 2).
    Info,
    /// Needs the user's attention, nothing failed (WARNING = 3).
    Warning,
    /// Something failed: the guard stopped the run, or a file (checkpoint, recording, state
    /// file) could not be written, or a service could not be offered (ERROR = 4).
    Error,
}

impl LogLevel {
    /// The level of an event of `kind` that reports no failure: a guard trip stops the run
    /// (ERROR), a warning needs the user's attention (WARNING), everything else is INFO.
    /// Failures reported as warnings are recorded at [`LogLevel::Error`] by their sender.
    pub fn of(kind: EventKind) -> Self {
        match kind {
            EventKind::GuardTripped => Self::Error,
            EventKind::Warning => Self::Warning,
            _ => Self::Info,
        }
    }

    /// The `foxglove.LogLevel` code.
    pub fn foxglove_code(self) -> u32 {
        match self {
            Self::Info => 2,
            Self::Warning => 3,
            Self::Error => 4,
        }
    }
}

/// Encode an event as a `foxglove.Log` at `level` stamped `wall_ns` ([`CLOCK_POLICY`](super::CLOCK_POLICY)).
pub fn encode_event(event: &EventFrame, level: LogLevel, wall_ns: u64) -> Vec<u8> {
    let kind = event.event_kind();
    serde_json::to_vec(&json!({
        "timestamp": timestamp(wall_ns),
        "level": level.foxglove_code(),
        "message": event.text.as_str(),
        "name": format!("lscd.{}", kind.name()),
        "file": "",
        "line": 0,
        "lsc": EventDetails {
            header: event.header,
            kind,
            value: event.value,
            previous: event.previous,
        },
    }))
    .unwrap_or_default()
}

/// Decode an event.
pub fn decode_event(bytes: &[u8]) -> Result<EventFrame, DecodeError> {
    let r: EventRecord = serde_json::from_slice(bytes)?;
    r.lsc.header.check_recorded()?;
    Ok(EventFrame {
        header: r.lsc.header,
        kind: r.lsc.kind.code(),
        reserved: 0,
        value: r.lsc.value,
        previous: r.lsc.previous,
        text: Text::new(&r.message),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    #[test]
    fn guard_trips_are_errors_warnings_warnings_the_rest_information() {
        for kind in EventKind::ALL {
            let expected = match kind {
                EventKind::GuardTripped => 4,
                EventKind::Warning => 3,
                _ => 2,
            };
            assert_eq!(LogLevel::of(kind).foxglove_code(), expected, "{kind:?}");
        }
    }

    #[test]
    fn a_failure_reported_as_a_warning_is_recorded_at_error() {
        let event = EventFrame {
            kind: EventKind::Warning.code(),
            text: Text::new("checkpoint x.json: cannot write it: No space left on device"),
            ..EventFrame::default()
        };
        let json: Value =
            serde_json::from_slice(&encode_event(&event, LogLevel::Error, 0)).unwrap_or_default();
        assert_eq!(json["level"], 4);
        assert_eq!(json["lsc"]["kind"], "warning", "the kind stays the wire's");
        let back = decode_event(&encode_event(&event, LogLevel::Error, 0))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.event_kind(), EventKind::Warning);
    }
}
