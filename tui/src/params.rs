//! The run parameters a client may change, in one place for `lsc ctl N set ...` and the editor
//! of the interactive client: their labels and how each becomes a [`ControlRequest`]. Names,
//! units, ranges and messages are the daemon's own (`lsc_shared::limits`), so bad input is
//! refused before it is sent with the words the daemon would use.

use lsc_shared::limits::{RunNow, Setting};
use lsc_shared::protocol::{ControlRequest, StatusFrame, Stream};

/// One parameter of the run a client may set: its range and messages are those of
/// [`Setting`] in `lsc_shared::limits`, the daemon's own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Label in the editor.
    pub label: &'static str,
    /// What it sets (name, unit, command, range).
    pub setting: Setting,
}

/// What the limits may depend on, from the last `status` (unknown without one).
pub(crate) fn run_now(status: Option<&StatusFrame>) -> RunNow {
    status.map_or(RunNow::UNKNOWN, |s| RunNow {
        sim_time_s: s.header.sim_time_s,
        dt_s: s.dt_s,
    })
}

impl Parameter {
    /// The value in effect according to `status` (NaN when the status does not say).
    pub fn current(&self, status: &StatusFrame) -> f64 {
        match self.setting {
            Setting::WallVelocity => status.target_wall_velocity_m_s,
            Setting::EndTime => status.end_time_s,
            Setting::AveragingFrom => status.averaging_from_s,
            Setting::CheckpointEvery => status.checkpoint_every_s,
            Setting::PublishRate(Stream::Status) => status.status_rate_hz,
            Setting::PublishRate(Stream::Fields) => status.fields_rate_hz,
            // The grains go with the particles.
            Setting::PublishRate(Stream::Particles | Stream::Grains) => status.particles_rate_hz,
            Setting::PublishRate(Stream::Events) => f64::NAN,
            Setting::RecordParticlesRate => status.record_particles_rate_hz,
            Setting::RecordFieldsRate => status.record_fields_rate_hz,
        }
    }

    /// Name as `lsc ctl N set` spells it (`publish-rate fields`).
    pub(crate) fn full_name(&self) -> String {
        self.setting.name()
    }

    /// SI unit of the value.
    pub fn unit(&self) -> &'static str {
        self.setting.unit()
    }

    /// Parse and check `text` for the run as `now` knows it; the error names the parameter,
    /// the value and what is allowed, in the daemon's words.
    pub fn parse(&self, text: &str, now: RunNow) -> Result<f64, String> {
        self.setting.parse(text, now)
    }

    /// The request setting the parameter to `value`.
    pub fn request(&self, id: u64, value: f64) -> ControlRequest {
        let r = ControlRequest::new(id, self.setting.command()).with_value(value);
        match self.setting {
            Setting::PublishRate(s) => r.with_count(s as u64),
            _ => r,
        }
    }
}

const fn p(label: &'static str, setting: Setting) -> Parameter {
    Parameter { label, setting }
}

/// Every settable parameter, in editor order.
pub(crate) const PARAMETERS: [Parameter; 9] = [
    p("wall velocity V", Setting::WallVelocity),
    p("end time", Setting::EndTime),
    p("averaging from", Setting::AveragingFrom),
    p("checkpoint every (0: none)", Setting::CheckpointEvery),
    p("status rate", Setting::PublishRate(Stream::Status)),
    p("fields rate (0: off)", Setting::PublishRate(Stream::Fields)),
    p(
        "particles rate (0: off)",
        Setting::PublishRate(Stream::Particles),
    ),
    p(
        "recorded particles rate (0: none)",
        Setting::RecordParticlesRate,
    ),
    p("recorded fields rate (0: none)", Setting::RecordFieldsRate),
];

/// The wall-velocity parameter (what `+`/`-` and `lsc ctl N set wall-velocity` change).
pub(crate) const WALL_VELOCITY: Parameter = PARAMETERS[0];

/// Parse a step count for `step K` (the daemon's rule, `lsc_shared::limits`).
pub fn parse_step_count(text: &str) -> Result<u64, String> {
    lsc_shared::limits::parse_step_count(text)
}

/// The parameter of a setting.
pub fn find(setting: Setting) -> &'static Parameter {
    PARAMETERS
        .iter()
        .find(|p| p.setting == setting)
        .unwrap_or(&PARAMETERS[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_shared::protocol::Command;

    const UNKNOWN: RunNow = RunNow::UNKNOWN;

    #[test]
    fn values_are_checked_with_messages_naming_the_parameter() {
        assert_eq!(WALL_VELOCITY.parse("0.05", UNKNOWN), Ok(0.05));
        assert_eq!(WALL_VELOCITY.parse(" -0.1 ", UNKNOWN), Ok(-0.1));
        let e = WALL_VELOCITY
            .parse("fast", UNKNOWN)
            .expect_err("not a number");
        assert!(
            e.contains("wall-velocity") && e.contains("\"fast\"") && e.contains("m/s"),
            "{e}"
        );
        let e = WALL_VELOCITY.parse("11", UNKNOWN).expect_err("too fast");
        assert!(e.contains("allowed -10 to 10 m/s"), "{e}");
        assert!(WALL_VELOCITY.parse("NaN", UNKNOWN).is_err());
        let fields = find(Setting::PublishRate(Stream::Fields));
        // Off is allowed, as the daemon allows it (the issue: refused by the old client).
        assert_eq!(fields.parse("0", UNKNOWN), Ok(0.0));
        assert!(fields.parse("1e-4", UNKNOWN).is_err());
        assert_eq!(fields.parse("100", UNKNOWN), Ok(100.0));
        let e = fields.parse("101", UNKNOWN).expect_err("too often");
        assert!(e.contains("publish-rate fields = 101 Hz"), "{e}");
        // The status rate: 0.1 Hz was passed by the old client and refused by the daemon.
        let status = find(Setting::PublishRate(Stream::Status));
        assert!(status.parse("0.1", UNKNOWN).is_err());
        assert_eq!(parse_step_count("5"), Ok(5));
        assert!(parse_step_count("0").is_err());
        assert!(parse_step_count("-1").is_err());
    }

    #[test]
    fn the_end_time_must_lie_after_the_status_time() {
        let s = StatusFrame {
            header: lsc_shared::protocol::FrameHeader::new(1, 10, 4.0),
            dt_s: 1e-5,
            ..StatusFrame::default()
        };
        let end = find(Setting::EndTime);
        let e = end.parse("3", run_now(Some(&s))).expect_err("in the past");
        assert!(e.contains("after now (4 s) and at most 1e6 s"), "{e}");
        assert_eq!(end.parse("3", run_now(None)), Ok(3.0));
    }

    #[test]
    fn requests_carry_value_and_stream() {
        let fields = find(Setting::PublishRate(Stream::Fields));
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
