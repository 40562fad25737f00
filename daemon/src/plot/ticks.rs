//! Ticks of logarithmic axes: at decades (and at 2 and 5, or every digit, times them when few
//! decades show), labelled as a reader writes them (`0.1`, `1`, `10`, `300`, `10²`, `10⁻⁵`,
//! `2·10⁴`) rather than as the float at a fractional power (`316.228`).

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use std::ops::Range;

/// A linear f64 axis with ticks of its own (plotters' `WithKeyPoints` over f64 has no label
/// formatter): the charts' log axes are linear in log10 of the values.
pub struct TickedAxis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl TickedAxis {
    /// The axis over `range` with ticks at `ticks` (coordinates, not values).
    pub fn new(range: Range<f64>, ticks: Vec<f64>) -> Self {
        Self {
            inner: range.into(),
            ticks,
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Bold points only: the light mesh lines stay off.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

/// Superscript digits and minus, for exponents.
const SUPERSCRIPT: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

/// `10` with exponent `n` in superscript (`10²`, `10⁻⁵`).
fn power_of_ten(n: i32) -> String {
    let mut s = String::from("10");
    if n < 0 {
        s.push('⁻');
    }
    for d in n.unsigned_abs().to_string().chars() {
        let k = d.to_digit(10).unwrap_or(0) as usize;
        s.push(SUPERSCRIPT[k]);
    }
    s
}

/// Ticks of a log axis over the values [low, high] (positive): the values `m·10ⁿ` inside it for
/// the first of the mantissa sets {1}, {1, 2, 5}, {1, …, 9} that gives at least three ticks
/// (two for the last); the two ends when even that gives fewer.
pub fn log_ticks(low: f64, high: f64) -> Vec<f64> {
    if !(low.is_finite() && high.is_finite() && low > 0.0 && high > low) {
        return Vec::new();
    }
    let (first, last) = (low.log10().floor() as i32, high.log10().ceil() as i32);
    let sets: [&[f64]; 3] = [
        &[1.0],
        &[1.0, 2.0, 5.0],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ];
    for (k, set) in sets.iter().enumerate() {
        let ticks: Vec<f64> = (first..=last)
            .flat_map(|n| set.iter().map(move |m| m * 10f64.powi(n)))
            .filter(|v| (low * (1.0 - 1e-9)..=high * (1.0 + 1e-9)).contains(v))
            .collect();
        if ticks.len() >= 3 || (k == sets.len() - 1 && ticks.len() >= 2) {
            return ticks;
        }
    }
    vec![low, high]
}

/// The label of a log-axis tick at `value`: a decade as `0.1`, `1`, `10` or `10ⁿ`; `m·10ⁿ` plain
/// from 0.01 to below 10⁴ (`0.02`, `300`), else `m·10ⁿ`; any other value with three
/// significant digits.
pub fn log_tick_label(value: f64) -> String {
    if !(value.is_finite() && value > 0.0) {
        return String::new();
    }
    let n = value.log10().floor() as i32;
    let mantissa = value / 10f64.powi(n);
    let whole = mantissa.round();
    if (mantissa - whole).abs() > 1e-6 * whole.max(1.0) || whole >= 10.0 {
        return lsc_shared::format::significant(value, 3);
    }
    let m = whole as u32;
    if m == 1 && !(-1..=1).contains(&n) {
        return power_of_ten(n);
    }
    if (-2..4).contains(&n) {
        let decimals = (-n).max(0) as usize;
        format!("{value:.decimals$}")
    } else {
        format!("{m}·{}", power_of_ten(n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_sit_at_decades_and_read_as_written() {
        // The 4.7 decades of η: decades only.
        let t = log_ticks(0.063, 5e4);
        assert_eq!(t, vec![0.1, 1.0, 10.0, 100.0, 1000.0, 10_000.0]);
        let labels: Vec<String> = t.iter().map(|&v| log_tick_label(v)).collect();
        assert_eq!(labels, ["0.1", "1", "10", "10²", "10³", "10⁴"]);
        // One decade and a half: 1, 2, 5 times them.
        let t = log_ticks(30.0, 1000.0);
        let labels: Vec<String> = t.iter().map(|&v| log_tick_label(v)).collect();
        assert_eq!(labels, ["50", "10²", "200", "500", "10³"]);
        // Within a decade: every digit.
        assert_eq!(log_ticks(2.5, 4.5), vec![3.0, 4.0]);
        assert_eq!(log_tick_label(3e-5), "3·10⁻⁵");
        assert_eq!(log_tick_label(0.02), "0.02");
        assert_eq!(log_tick_label(316.228), "316");
        assert!(log_ticks(0.0, 1.0).is_empty());
        assert_eq!(log_ticks(2.1, 2.2), vec![2.1, 2.2]);
    }
}
