//! The run parameters a client may change, in one place for `lsc ctl N set ...` and the editor
//! of the interactive client: their command-line names, units, allowed ranges (checked here so
//! bad input is refused before it reaches the daemon, which checks again) and how each becomes a
//! [`ControlRequest`].

use lsc_shared::protocol::{
    Command, ControlRequest, MAX_RATE_HZ, MAX_STEP_REQUEST, MAX_WALL_VELOCITY, StatusFrame, Stream,
};

/// Values a parameter accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Allowed {
    /// A finite number in `min ..= max`.
    Closed {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
    },
    /// A finite number above `min` (exclusive) and at most `max`.
    AboveUpTo {
        /// Exclusive lower bound.
        min: f64,
        /// Largest value.
        max: f64,
    },
    /// A finite number of at least `min`.
    AtLeast {
        /// Smallest value.
        min: f64,
    },
    /// A finite number above `min`.
    Above {
        /// Exclusive lower bound.
        min: f64,
    },
}

impl Allowed {
    /// True when `v` is allowed.
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Self::Closed { min, max } => (min..=max).contains(&v),
                Self::AboveUpTo { min, max } => v > min && v <= max,
                Self::AtLeast { min } => v >= min,
                Self::Above { min } => v > min,
            }
    }

    /// The range in words, with `unit`.
    pub fn describe(self, unit: &str) -> String {
        match self {
            Self::Closed { min, max } => format!("a number from {min} to {max} {unit}"),
            Self::AboveUpTo { min, max } => format!("a number above {min} and up to {max} {unit}"),
            Self::AtLeast { min } => format!("a number >= {min} {unit}"),
            Self::Above { min } => format!("a number > {min} {unit}"),
        }
    }
}

/// One parameter of the run a client may set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Name on the command line (`lsc ctl N set NAME V`); publish rates add the stream.
    pub name: &'static str,
    /// Label in the editor.
    pub label: &'static str,
    /// SI unit of the value.
    pub unit: &'static str,
    /// The command that sets it.
    pub command: Command,
    /// For publish rates: the stream.
    pub stream: Option<Stream>,
    /// Allowed values.
    pub allowed: Allowed,
}

impl Parameter {
    /// The value in effect according to `status` (NaN when the status does not say).
    pub fn current(&self, status: &StatusFrame) -> f64 {
        match (self.command, self.stream) {
            (Command::SetWallVelocity, _) => status.target_wall_velocity_m_s,
            (Command::SetEndTime, _) => status.end_time_s,
            (Command::SetAveragingFrom, _) => status.averaging_from_s,
            (Command::SetCheckpointEvery, _) => status.checkpoint_every_s,
            (Command::SetPublishRate, Some(Stream::Status)) => status.status_rate_hz,
            (Command::SetPublishRate, Some(Stream::Fields)) => status.fields_rate_hz,
            (Command::SetPublishRate, Some(Stream::Particles)) => status.particles_rate_hz,
            (Command::SetRecordParticlesRate, _) => status.record_particles_rate_hz,
            (Command::SetRecordFieldsRate, _) => status.record_fields_rate_hz,
            _ => f64::NAN,
        }
    }

    /// Name with the stream for publish rates (`publish-rate fields`).
    pub fn full_name(&self) -> String {
        match self.stream {
            Some(s) => format!("{} {}", self.name, s.name()),
            None => self.name.to_string(),
        }
    }

    /// Parse and check `text`; the error names the parameter, the value and what is allowed.
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let what = self.full_name();
        let allowed = self.allowed.describe(self.unit);
        let t = text.trim();
        let v: f64 = t
            .parse()
            .map_err(|_| format!("{what} = {t:?}: not a number; allowed {allowed}"))?;
        if !self.allowed.contains(v) {
            return Err(format!("{what} = {t}: allowed {allowed}"));
        }
        Ok(v)
    }

    /// The request setting the parameter to `value`.
    pub fn request(&self, id: u64, value: f64) -> ControlRequest {
        let r = ControlRequest::new(id, self.command).with_value(value);
        match self.stream {
            Some(s) => r.with_count(s as u64),
            None => r,
        }
    }
}

const fn p(
    name: &'static str,
    label: &'static str,
    unit: &'static str,
    command: Command,
    stream: Option<Stream>,
    allowed: Allowed,
) -> Parameter {
    Parameter {
        name,
        label,
        unit,
        command,
        stream,
        allowed,
    }
}

/// Every settable parameter, in editor order.
pub const PARAMETERS: [Parameter; 9] = [
    p(
        "wall-velocity",
        "wall velocity V",
        "m/s",
        Command::SetWallVelocity,
        None,
        Allowed::Closed {
            min: -MAX_WALL_VELOCITY,
            max: MAX_WALL_VELOCITY,
        },
    ),
    p(
        "end-time",
        "end time",
        "s",
        Command::SetEndTime,
        None,
        Allowed::Above { min: 0.0 },
    ),
    p(
        "averaging-from",
        "averaging from",
        "s",
        Command::SetAveragingFrom,
        None,
        Allowed::AtLeast { min: 0.0 },
    ),
    p(
        "checkpoint-every",
        "checkpoint every (0: none)",
        "s",
        Command::SetCheckpointEvery,
        None,
        Allowed::AtLeast { min: 0.0 },
    ),
    p(
        "publish-rate",
        "status rate",
        "Hz",
        Command::SetPublishRate,
        Some(Stream::Status),
        Allowed::AboveUpTo {
            min: 0.0,
            max: MAX_RATE_HZ,
        },
    ),
    p(
        "publish-rate",
        "fields rate",
        "Hz",
        Command::SetPublishRate,
        Some(Stream::Fields),
        Allowed::AboveUpTo {
            min: 0.0,
            max: MAX_RATE_HZ,
        },
    ),
    p(
        "publish-rate",
        "particles rate",
        "Hz",
        Command::SetPublishRate,
        Some(Stream::Particles),
        Allowed::AboveUpTo {
            min: 0.0,
            max: MAX_RATE_HZ,
        },
    ),
    p(
        "record-particles-rate",
        "recorded particles rate (0: none)",
        "Hz",
        Command::SetRecordParticlesRate,
        None,
        Allowed::Closed {
            min: 0.0,
            max: MAX_RATE_HZ,
        },
    ),
    p(
        "record-fields-rate",
        "recorded fields rate (0: none)",
        "Hz",
        Command::SetRecordFieldsRate,
        None,
        Allowed::Closed {
            min: 0.0,
            max: MAX_RATE_HZ,
        },
    ),
];

/// The wall-velocity parameter (what `+`/`-` and `lsc ctl N set wall-velocity` change).
pub const WALL_VELOCITY: Parameter = PARAMETERS[0];

/// Parse a step count for `step K`: 1 ..= [`MAX_STEP_REQUEST`].
pub fn parse_step_count(text: &str) -> Result<u64, String> {
    let t = text.trim();
    match t.parse::<u64>() {
        Ok(k) if (1..=MAX_STEP_REQUEST).contains(&k) => Ok(k),
        _ => Err(format!(
            "step count = {t:?}: allowed an integer from 1 to {MAX_STEP_REQUEST}"
        )),
    }
}

/// The parameter of a command-line name (and stream for publish rates).
pub fn find(name: &str, stream: Option<Stream>) -> Option<&'static Parameter> {
    PARAMETERS
        .iter()
        .find(|p| p.name == name && (p.stream.is_none() || p.stream == stream))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_checked_with_messages_naming_the_parameter() {
        assert_eq!(WALL_VELOCITY.parse("0.05"), Ok(0.05));
        assert_eq!(WALL_VELOCITY.parse(" -0.1 "), Ok(-0.1));
        let e = WALL_VELOCITY.parse("fast").expect_err("not a number");
        assert!(
            e.contains("wall-velocity") && e.contains("\"fast\"") && e.contains("m/s"),
            "{e}"
        );
        let e = WALL_VELOCITY.parse("11").expect_err("too fast");
        assert!(e.contains("from -10 to 10 m/s"), "{e}");
        assert!(WALL_VELOCITY.parse("NaN").is_err());
        let fields = find("publish-rate", Some(Stream::Fields)).expect("fields rate");
        assert!(fields.parse("0").is_err());
        assert_eq!(fields.parse("100"), Ok(100.0));
        let e = fields.parse("101").expect_err("too often");
        assert!(e.contains("publish-rate fields = 101"), "{e}");
        assert_eq!(parse_step_count("5"), Ok(5));
        assert!(parse_step_count("0").is_err());
        assert!(parse_step_count("-1").is_err());
    }

    #[test]
    fn requests_carry_value_and_stream() {
        let fields = find("publish-rate", Some(Stream::Fields)).expect("fields rate");
        let r = fields.request(7, 2.0);
        assert_eq!(
            (r.id, r.command, r.value, r.count),
            (7, Command::SetPublishRate.code(), 2.0, 2)
        );
        let status = StatusFrame {
            fields_rate_hz: 1.5,
            ..StatusFrame::default()
        };
        assert_eq!(fields.current(&status), 1.5);
    }
}
