//! Value parsers for the command-line options of `lscd` that share a range check, so each rule
//! and its message is written once. `lscd` prints a refused value as `--flag = value: allowed …`
//! (exit status 2).

use std::str::FromStr;

/// A finite number of seconds ≥ 0 (end times, intervals where 0 means "never").
pub fn seconds_at_least_zero(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        _ => Err("allowed a finite number of seconds >= 0".into()),
    }
}

/// A finite number of seconds > 0 (periods that must elapse).
pub fn seconds_above_zero(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        _ => Err("allowed a finite number of seconds > 0".into()),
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
        assert!(count_at_least_one::<usize>("0").is_err());
        assert!(count_at_least_one::<u64>("-2").is_err());
    }
}
