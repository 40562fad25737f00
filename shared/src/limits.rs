//! The allowed range of every value a control request carries (rates, wall velocity, end time,
//! averaging start, checkpoint interval, step count), defined once so that the daemon, `lsc ctl`
//! and the client's editor accept the same values and refuse the rest with the same words:
//! `NAME = VALUE UNIT: allowed …`.
//!
//! Some ranges depend on the run (the end time must lie after now, the checkpoint interval is
//! at least [`MIN_CHECKPOINT_STEPS`] time steps): [`RunNow`] says what is known of it; a client
//! that does not know (NaN) checks the rest and the daemon, which knows, checks again.

use crate::format::number;
use crate::protocol::{
    Command, MAX_RATE_HZ, MAX_STEP_REQUEST, MAX_WALL_VELOCITY, MIN_RATE_HZ, Stream, check_rate,
};

/// Latest end time accepted, s (also the latest averaging start and the longest checkpoint
/// interval): the scene's own bound on `time.until`.
pub const MAX_END_TIME_S: f64 = crate::scene::MAX_END_TIME_S;
/// Lowest status rate accepted, Hz (never off: clients must see the state change).
pub const MIN_STATUS_RATE_HZ: f64 = 0.2;
/// Shortest periodic checkpoint interval, in time steps.
pub const MIN_CHECKPOINT_STEPS: f64 = 1000.0;
/// Most worker threads a run may use (`lscd run --threads`, a checkpoint's `threads`).
pub const MAX_THREADS: usize = 1024;

/// What a range may depend on: the run's simulated time and time step now (NaN: unknown, the
/// part of the range that needs it is left to the daemon).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunNow {
    /// Simulated time now, s.
    pub sim_time_s: f64,
    /// Time step, s.
    pub dt_s: f64,
}

impl RunNow {
    /// Nothing known of the run (`lsc ctl` before it has asked).
    pub const UNKNOWN: RunNow = RunNow {
        sim_time_s: f64::NAN,
        dt_s: f64::NAN,
    };
}

/// A value a control request sets; its name is the `lsc ctl N set` spelling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    /// Shear velocity V, m/s.
    WallVelocity,
    /// Simulated end time, s.
    EndTime,
    /// Start of the averaging window, s.
    AveragingFrom,
    /// Simulated seconds between periodic checkpoints (0: none).
    CheckpointEvery,
    /// Publish rate of a stream (status, fields or particles), Hz.
    PublishRate(Stream),
    /// Recorded particle snapshots per second (0: none).
    RecordParticlesRate,
    /// Recorded field frames per second (0: none).
    RecordFieldsRate,
}

impl Setting {
    /// The name as `lsc ctl N set` spells it (`publish-rate fields`).
    pub fn name(self) -> String {
        match self {
            Self::WallVelocity => "wall-velocity".into(),
            Self::EndTime => "end-time".into(),
            Self::AveragingFrom => "averaging-from".into(),
            Self::CheckpointEvery => "checkpoint-every".into(),
            Self::PublishRate(s) => format!("publish-rate {}", s.name()),
            Self::RecordParticlesRate => "record-particles-rate".into(),
            Self::RecordFieldsRate => "record-fields-rate".into(),
        }
    }

    /// SI unit of the value.
    pub fn unit(self) -> &'static str {
        match self {
            Self::WallVelocity => "m/s",
            Self::EndTime | Self::AveragingFrom | Self::CheckpointEvery => "s",
            Self::PublishRate(_) | Self::RecordParticlesRate | Self::RecordFieldsRate => "Hz",
        }
    }

    /// The control command that sets it.
    pub fn command(self) -> Command {
        match self {
            Self::WallVelocity => Command::SetWallVelocity,
            Self::EndTime => Command::SetEndTime,
            Self::AveragingFrom => Command::SetAveragingFrom,
            Self::CheckpointEvery => Command::SetCheckpointEvery,
            Self::PublishRate(_) => Command::SetPublishRate,
            Self::RecordParticlesRate => Command::SetRecordParticlesRate,
            Self::RecordFieldsRate => Command::SetRecordFieldsRate,
        }
    }

    /// What is allowed, in words (after "allowed "), for the run as `now` knows it.
    pub fn allowed(self, now: RunNow) -> String {
        match self {
            Self::WallVelocity => format!(
                "-{MAX_WALL_VELOCITY} to {MAX_WALL_VELOCITY} m/s (the shear velocity; walls at ∓V/2)"
            ),
            Self::EndTime if now.sim_time_s.is_finite() => format!(
                "a time after now ({} s) and at most {} s",
                // Six digits: the time moves on while the message is read.
                number(
                    format!("{:.5e}", now.sim_time_s)
                        .parse()
                        .unwrap_or(now.sim_time_s)
                ),
                number(MAX_END_TIME_S)
            ),
            Self::EndTime => format!("a time after now and at most {} s", number(MAX_END_TIME_S)),
            Self::AveragingFrom if now.sim_time_s.is_finite() => format!(
                "a time from now ({} s) to {} s: the window cannot open in the past (the samples before now were not kept)",
                number(
                    format!("{:.5e}", now.sim_time_s)
                        .parse()
                        .unwrap_or(now.sim_time_s)
                ),
                number(MAX_END_TIME_S)
            ),
            Self::AveragingFrom => format!(
                "a time from now to {} s: the window cannot open in the past (the samples before now were not kept)",
                number(MAX_END_TIME_S)
            ),
            Self::CheckpointEvery if now.dt_s.is_finite() => format!(
                "0 (off) or {:.4e} s ({MIN_CHECKPOINT_STEPS} time steps) to {} s",
                MIN_CHECKPOINT_STEPS * now.dt_s,
                number(MAX_END_TIME_S)
            ),
            Self::CheckpointEvery => format!(
                "0 (off) or {MIN_CHECKPOINT_STEPS} time steps to {} s",
                number(MAX_END_TIME_S)
            ),
            Self::PublishRate(Stream::Status) => format!(
                "{} to {} Hz (never off)",
                number(MIN_STATUS_RATE_HZ),
                number(MAX_RATE_HZ)
            ),
            Self::PublishRate(_) | Self::RecordParticlesRate | Self::RecordFieldsRate => format!(
                "0 (off) or {} to {} Hz",
                number(MIN_RATE_HZ),
                number(MAX_RATE_HZ)
            ),
        }
    }

    /// True when `v` lies in the range (the parts `now` does not know taken as met).
    pub fn contains(self, v: f64, now: RunNow) -> bool {
        if !v.is_finite() {
            return false;
        }
        match self {
            Self::WallVelocity => v.abs() <= MAX_WALL_VELOCITY,
            // An unknown time now (NaN) leaves "after now" to the daemon.
            Self::EndTime => {
                v > 0.0 && v <= MAX_END_TIME_S && (now.sim_time_s.is_nan() || v > now.sim_time_s)
            }
            // Now as the message prints it (six digits) still counts as now.
            Self::AveragingFrom => {
                (0.0..=MAX_END_TIME_S).contains(&v)
                    && (now.sim_time_s.is_nan() || v >= now.sim_time_s * (1.0 - 1e-5))
            }
            Self::CheckpointEvery => {
                let min = MIN_CHECKPOINT_STEPS * now.dt_s;
                v == 0.0 || (v > 0.0 && v <= MAX_END_TIME_S && (min.is_nan() || v >= min))
            }
            Self::PublishRate(Stream::Status) => check_rate(v, MIN_STATUS_RATE_HZ, false).is_ok(),
            Self::PublishRate(_) | Self::RecordParticlesRate | Self::RecordFieldsRate => {
                check_rate(v, MIN_RATE_HZ, true).is_ok()
            }
        }
    }

    /// Check `v`: the error is the one message every program gives,
    /// `NAME = VALUE UNIT: allowed …`.
    pub fn check(self, v: f64, now: RunNow) -> Result<f64, String> {
        if self.contains(v, now) {
            Ok(v)
        } else {
            Err(format!(
                "{} = {} {}: allowed {}",
                self.name(),
                number(v),
                self.unit(),
                self.allowed(now)
            ))
        }
    }

    /// Parse typed text and check it; the error names the setting, the text and the range.
    pub fn parse(self, text: &str, now: RunNow) -> Result<f64, String> {
        let t = text.trim();
        match t.parse::<f64>() {
            Ok(v) => self.check(v, now),
            Err(_) => Err(format!(
                "{} = {}: not a number; allowed {}",
                self.name(),
                crate::format::echoed(t),
                self.allowed(now)
            )),
        }
    }
}

/// Check a publish or record rate of `hz` by the rule of [`Setting::contains`]: the status rate
/// (`status`) within [`MIN_STATUS_RATE_HZ`] to the maximum (never off), every other rate 0 (off)
/// or within the lowest to the highest. The error is `allowed …`: the caller (a checkpoint's
/// field, a command-line flag) names the field and the value.
pub fn check_stream_rate(hz: f64, status: bool) -> Result<(), String> {
    let setting = if status {
        Setting::PublishRate(Stream::Status)
    } else {
        Setting::RecordFieldsRate
    };
    allowed_or(setting, hz, RunNow::UNKNOWN)
}

/// Check a periodic checkpoint interval of `seconds` (simulated) for time step `dt` (s): 0
/// (off) or [`MIN_CHECKPOINT_STEPS`] steps to [`MAX_END_TIME_S`]. The error is `allowed …`: the
/// caller names the field and the value.
pub fn check_checkpoint_every(seconds: f64, dt: f64) -> Result<(), String> {
    allowed_or(
        Setting::CheckpointEvery,
        seconds,
        RunNow {
            sim_time_s: f64::NAN,
            dt_s: dt,
        },
    )
}

/// `Ok` when `v` lies in the range of `setting`, else `allowed …` in its words.
fn allowed_or(setting: Setting, v: f64, now: RunNow) -> Result<(), String> {
    if setting.contains(v, now) {
        Ok(())
    } else {
        Err(format!("allowed {}", setting.allowed(now)))
    }
}

/// Check the count of a `step` request: 1 to [`MAX_STEP_REQUEST`].
pub fn check_step_count(count: u64) -> Result<u64, String> {
    if (1..=MAX_STEP_REQUEST).contains(&count) {
        Ok(count)
    } else {
        Err(format!(
            "step count = {count}: allowed 1 to {MAX_STEP_REQUEST}"
        ))
    }
}

/// Parse and check the typed count of a `step` request.
pub fn parse_step_count(text: &str) -> Result<u64, String> {
    let t = text.trim();
    match t.parse::<u64>() {
        Ok(k) => check_step_count(k),
        Err(_) => Err(format!(
            "step count = {}: not a whole number; allowed 1 to {MAX_STEP_REQUEST}",
            crate::format::echoed(t)
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOW: RunNow = RunNow {
        sim_time_s: 3.5,
        dt_s: 1e-5,
    };

    #[test]
    fn the_issue_s_disagreements_are_settled_one_way() {
        // `set publish-rate fields 0` is allowed (off); `status 0.1` is not.
        let fields = Setting::PublishRate(Stream::Fields);
        assert_eq!(fields.check(0.0, RunNow::UNKNOWN), Ok(0.0));
        let e = Setting::PublishRate(Stream::Status)
            .check(0.1, RunNow::UNKNOWN)
            .unwrap_err();
        assert_eq!(
            e,
            "publish-rate status = 0.1 Hz: allowed 0.2 to 100 Hz (never off)"
        );
        // Rates between 0 and a thousandth of a hertz are refused.
        let e = fields.check(1e-4, NOW).unwrap_err();
        assert!(e.ends_with("allowed 0 (off) or 1e-3 to 100 Hz"), "{e}");
    }

    #[test]
    fn ranges_that_depend_on_the_run_use_what_is_known() {
        let e = Setting::EndTime.check(2.0, NOW).unwrap_err();
        assert_eq!(
            e,
            "end-time = 2 s: allowed a time after now (3.5 s) and at most 1e6 s"
        );
        assert_eq!(Setting::EndTime.check(2.0, RunNow::UNKNOWN), Ok(2.0));
        assert!(Setting::EndTime.check(0.0, RunNow::UNKNOWN).is_err());
        assert!(Setting::EndTime.check(1.1e6, RunNow::UNKNOWN).is_err());
        let e = Setting::CheckpointEvery.check(0.001, NOW).unwrap_err();
        assert!(
            e.contains("0 (off) or 1.0000e-2 s (1000 time steps) to 1e6 s"),
            "{e}"
        );
        assert_eq!(
            Setting::CheckpointEvery.check(0.001, RunNow::UNKNOWN),
            Ok(0.001)
        );
        assert_eq!(Setting::CheckpointEvery.check(0.0, NOW), Ok(0.0));
        assert!(
            Setting::CheckpointEvery
                .check(-1.0, RunNow::UNKNOWN)
                .is_err()
        );
    }

    #[test]
    fn bad_text_and_non_finite_values_are_named() {
        let e = Setting::WallVelocity
            .parse("10abc", RunNow::UNKNOWN)
            .unwrap_err();
        assert!(
            e.starts_with("wall-velocity = \"10abc\": not a number; allowed -10 to 10 m/s"),
            "{e}"
        );
        let e = Setting::WallVelocity.check(f64::NAN, NOW).unwrap_err();
        assert!(e.starts_with("wall-velocity = NaN m/s: allowed"), "{e}");
        assert!(Setting::AveragingFrom.check(1e300, NOW).is_err());
        // The window cannot open in the past: the samples before now were not kept.
        let e = Setting::AveragingFrom.check(2.0, NOW).unwrap_err();
        assert!(
            e.starts_with("averaging-from = 2 s: allowed a time from now (3.5 s) to 1e6 s"),
            "{e}"
        );
        assert!(e.contains("samples before now were not kept"), "{e}");
        assert_eq!(Setting::AveragingFrom.check(2.0, RunNow::UNKNOWN), Ok(2.0));
        assert_eq!(Setting::AveragingFrom.check(3.49999, NOW), Ok(3.49999));
        assert_eq!(parse_step_count(" 20 "), Ok(20));
        assert!(
            parse_step_count("0")
                .unwrap_err()
                .contains("allowed 1 to 10000000")
        );
        assert!(
            parse_step_count("-1")
                .unwrap_err()
                .contains("not a whole number")
        );
    }
}
