//! One module per `lsc` command, and what `list` and `ctl` share: how far a run is, and NaN as
//! JSON null.

pub mod attach;
pub mod ctl;
pub mod demo;
pub mod export;
pub mod list;
pub mod replay;

use lsc_shared::protocol::{RunState, StatusFrame};
use lsc_tui::wall_clock::unix_now;
use serde_json::{Value, json};

/// A number as JSON: `null` when it is not finite (NaN means "not known yet").
pub fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// What `lsc list` and `status` derive from a status: how far the run is and how long the
/// daemon has been up.
pub struct Progress {
    /// Simulated time over end time, %.
    pub percent_done: f64,
    /// Wall seconds since the daemon started this run.
    pub uptime_s: f64,
    /// Wall seconds since the last good checkpoint (NaN: none yet).
    pub checkpoint_age_s: f64,
    /// When the run will reach its end time at the current pace, s since the epoch.
    pub done_at_unix_s: f64,
}

/// The progress of the run that published `s`, as of now.
pub fn progress(s: &StatusFrame) -> Progress {
    let now = unix_now();
    Progress {
        percent_done: if s.end_time_s > 0.0 {
            (100.0 * s.header.sim_time_s / s.end_time_s).clamp(0.0, 100.0)
        } else {
            f64::NAN
        },
        uptime_s: now - s.started_unix_s,
        checkpoint_age_s: (now - s.last_checkpoint_unix_s).max(0.0),
        done_at_unix_s: if matches!(s.run_state(), RunState::Running | RunState::Filling) {
            now + s.eta_s
        } else {
            f64::NAN
        },
    }
}
