//! Value parsers for the command-line options of `lscd` that share a range check, so each rule
//! and its message is written once. `lscd` prints a refused value as `--flag = value: allowed …`
//! (exit status 2).

use lsc_shared::limits::MAX_END_TIME_S;
use std::str::FromStr;

/// A finite number of seconds ≥ 0 (end times, intervals where 0 means "never").
pub fn seconds_at_least_zero(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        _ => Err("allowed a finite number of seconds >= 0".into()),
    }
}

/// A simulated end time, s: 0 to [`MAX_END_TIME_S`] (the latest `lsc ctl set end-time`
/// accepts).
pub fn end_time(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(t) if (0.0..=MAX_END_TIME_S).contains(&t) => Ok(t),
        _ => Err(format!(
            "allowed 0 to {} seconds",
            lsc_shared::format::number(MAX_END_TIME_S)
        )),
    }
}

/// A finite number of seconds > 0 (periods that must elapse).
pub fn seconds_above_zero(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        _ => Err("allowed a finite number of seconds > 0".into()),
    }
}

/// A memory bound in GiB: finite and > 0.
pub fn gib_above_zero(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(g) if g.is_finite() && g > 0.0 => Ok(g),
        _ => Err("allowed a finite number of GiB > 0".into()),
    }
}

/// An interval between recorded field frames, s: finite and > 0, and its rate (1 / interval)
/// within the record rates of `lsc_shared::limits` (as `lsc ctl set record-fields-rate`).
pub fn record_interval(text: &str) -> Result<f64, String> {
    let t = seconds_above_zero(text)?;
    lsc_shared::limits::check_stream_rate(1.0 / t, false).map_err(|_| {
        format!(
            "allowed {} to {} s",
            1.0 / lsc_shared::protocol::MAX_RATE_HZ,
            1.0 / lsc_shared::protocol::MIN_RATE_HZ
        )
    })?;
    Ok(t)
}

/// Shortest and longest flush interval of a recording, s.
pub const FLUSH_INTERVAL_RANGE: (f64, f64) = (1e-3, 3600.0);

/// A flush interval of the recording, s, within [`FLUSH_INTERVAL_RANGE`].
pub fn flush_interval(text: &str) -> Result<f64, String> {
    let (lo, hi) = FLUSH_INTERVAL_RANGE;
    match text.trim().parse::<f64>() {
        Ok(t) if (lo..=hi).contains(&t) => Ok(t),
        _ => Err(format!("allowed {lo} to {hi} seconds")),
    }
}

/// Permission bits of the files a run writes, octal (`0600`, `640`, `0o644`): at most 0777, and
/// the owner may read and write (a run reads its own checkpoint back on `lsc ctl rewind`).
pub fn file_mode(text: &str) -> Result<u32, String> {
    let t = text.trim();
    let digits = t.strip_prefix("0o").unwrap_or(t);
    match u32::from_str_radix(digits, 8) {
        Ok(mode) if mode <= 0o777 && mode & 0o600 == 0o600 => Ok(mode),
        _ => Err("allowed an octal mode up to 0777 that lets the owner read and write, e.g. 0600 (the default), 0640, 0644".into()),
    }
}

/// A whole number ≥ 1 (counts of steps, particles, samples).
pub fn count_at_least_one<T: FromStr + Default + PartialEq>(text: &str) -> Result<T, String> {
    match text.trim().parse::<T>() {
        Ok(n) if n != T::default() => Ok(n),
        _ => Err("allowed an integer >= 1".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_messages() {
        assert_eq!(seconds_at_least_zero("0"), Ok(0.0));
        assert!(seconds_at_least_zero("-1").unwrap_err().contains(">= 0"));
        assert!(seconds_at_least_zero("inf").is_err());
        assert!(seconds_at_least_zero("nan").is_err());
        assert!(seconds_above_zero("0").unwrap_err().contains("> 0"));
        assert_eq!(seconds_above_zero("2.5"), Ok(2.5));
        assert_eq!(count_at_least_one::<u64>("3"), Ok(3));
        assert_eq!(record_interval("0.5"), Ok(0.5));
        assert_eq!(
            record_interval("1e30").unwrap_err(),
            "allowed 0.01 to 1000 s"
        );
        assert!(record_interval("0").unwrap_err().contains("> 0"));
        assert!(count_at_least_one::<usize>("0").is_err());
        assert!(count_at_least_one::<u64>("-2").is_err());
        assert_eq!(end_time("1e6"), Ok(1e6));
        for bad in ["1e300", "1.1e6", "-1", "nan", "inf"] {
            assert_eq!(
                end_time(bad).unwrap_err(),
                "allowed 0 to 1e6 seconds",
                "{bad}"
            );
        }
        assert!(average_from("1e300").unwrap_err().ends_with("or auto"));
        assert_eq!(file_mode("0644"), Ok(0o644));
        assert_eq!(file_mode("600"), Ok(0o600));
        assert_eq!(file_mode("0o640"), Ok(0o640));
        for bad in ["0400", "1777", "rw", "0999", ""] {
            assert!(file_mode(bad).unwrap_err().contains("octal"), "{bad}");
        }
    }
}

/// One target of `lscd run --until-error`: a published headline average and the batch-means
/// standard error at or below which the run may end.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ErrorGoal {
    /// Name of a scalar of the fields catalogue (e.g. `friction_coefficient_band`).
    pub name: String,
    /// Standard error to reach, in the average's unit (> 0).
    pub target: f64,
}

/// The targets of `--until-error NAME=SE[,NAME=SE…]`.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct ErrorGoals(pub Vec<ErrorGoal>);

/// Names `--until-error` accepts: the headline scalars of the published catalogue.
pub fn error_goal_names() -> Vec<&'static str> {
    lsc_shared::fields::CATALOGUE
        .iter()
        .filter(|e| e.shape == lsc_shared::fields::Shape::Scalar)
        .map(|e| e.name)
        .collect()
}

/// Parse `NAME=SE[,NAME=SE…]`: known names, each once, finite targets > 0, at most
/// [`lsc_shared::protocol::MAX_ERROR_TARGETS`].
pub fn error_goals(text: &str) -> Result<ErrorGoals, String> {
    let known = error_goal_names();
    let allowed = || {
        format!(
            "allowed NAME=SE[,NAME=SE…] with SE > 0, at most {} targets, NAME one of {}",
            lsc_shared::protocol::MAX_ERROR_TARGETS,
            known.join(", ")
        )
    };
    let mut goals: Vec<ErrorGoal> = Vec::new();
    for part in text.split(',').map(str::trim) {
        let Some((name, se)) = part.split_once('=') else {
            return Err(format!("\"{part}\" is not NAME=SE: {}", allowed()));
        };
        let Ok(target) = se.trim().parse::<f64>() else {
            return Err(format!("{} = {}: {}", name.trim(), se.trim(), allowed()));
        };
        goals.push(ErrorGoal {
            name: name.trim().to_string(),
            target,
        });
    }
    let goals = ErrorGoals(goals);
    goals.check().map_err(|e| format!("{e}: {}", allowed()))?;
    Ok(goals)
}

impl ErrorGoals {
    /// Check the targets: known names, each once, finite targets > 0, at most
    /// [`lsc_shared::protocol::MAX_ERROR_TARGETS`]; the error names the one at fault (the
    /// command line and the checkpoint loader add what is allowed).
    pub fn check(&self) -> Result<(), String> {
        let known = error_goal_names();
        for (k, goal) in self.0.iter().enumerate() {
            let name = goal.name.as_str();
            if !known.contains(&name) {
                return Err(format!(
                    "unknown average \"{}\"",
                    lsc_shared::format::clipped(name)
                ));
            }
            if self.0[..k].iter().any(|g| g.name == name) {
                return Err(format!("\"{name}\" given twice"));
            }
            if !(goal.target.is_finite() && goal.target > 0.0) {
                return Err(format!("{name} = {:?}", goal.target));
            }
        }
        if self.0.len() > lsc_shared::protocol::MAX_ERROR_TARGETS {
            return Err(format!("{} targets", self.0.len()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod error_goal_tests {
    use super::*;

    #[test]
    fn targets_are_parsed_and_bad_ones_named() {
        let g = error_goals("friction_coefficient_band=0.005, theta_x_band=0.01").unwrap();
        assert_eq!(g.0.len(), 2);
        assert_eq!(g.0[1].name, "theta_x_band");
        assert_eq!(g.0[0].target, 0.005);
        let e = error_goals("mu_band=0.005").unwrap_err();
        assert!(
            e.contains("unknown average \"mu_band\"") && e.contains("theta_x_band"),
            "{e}"
        );
        assert!(
            error_goals("theta_x_band=0")
                .unwrap_err()
                .contains("theta_x_band = 0")
        );
        assert!(error_goals("theta_x_band=-1").is_err());
        assert!(error_goals("theta_x_band=nan").is_err());
        assert!(error_goals("theta_x_band").is_err());
        assert!(
            error_goals("theta_x_band=1,theta_x_band=2")
                .unwrap_err()
                .contains("twice")
        );
        assert!(error_goals("").is_err());
    }
}

/// Where `--average-from` opens the averaging window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AverageFrom {
    /// At this simulated time, s.
    At(f64),
    /// When the walls start, restarted at a later batch boundary for as long as the
    /// steady-state check finds the window's halves drifting apart.
    Auto,
}

/// `auto` or a time of 0 to [`MAX_END_TIME_S`] (the run checks it against its end time).
pub fn average_from(text: &str) -> Result<AverageFrom, String> {
    if text.trim() == "auto" {
        return Ok(AverageFrom::Auto);
    }
    end_time(text)
        .map(AverageFrom::At)
        .map_err(|e| format!("{e}, or auto"))
}
