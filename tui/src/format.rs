//! Number and time formatting shared by `lsc ctl` and the views (SI values in, short text out).

pub use lsc_shared::format::duration;

/// Seconds since the Unix epoch now.
pub fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(f64::NAN, |d| d.as_secs_f64())
}

/// The local wall-clock time `HH:MM` of `unix_s` (seconds since the epoch), with the day
/// (`Thu 14:05`) when it is not the day of `now_s`; `--:--` when not finite.
pub fn clock_time(unix_s: f64, now_s: f64) -> String {
    let local = |t: f64| -> Option<libc::tm> {
        if !t.is_finite() || t.abs() > 1e15 {
            return None;
        }
        let secs = t as libc::time_t;
        // SAFETY: both pointers are valid for the call; localtime_r is thread-safe.
        unsafe {
            let mut tm: libc::tm = std::mem::zeroed();
            (!libc::localtime_r(&secs, &mut tm).is_null()).then_some(tm)
        }
    };
    let (Some(tm), Some(today)) = (local(unix_s), local(now_s)) else {
        return "--:--".to_string();
    };
    let hm = format!("{:02}:{:02}", tm.tm_hour, tm.tm_min);
    if (tm.tm_year, tm.tm_yday) == (today.tm_year, today.tm_yday) {
        hm
    } else {
        const DAYS: [&str; 7] = ["Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"];
        format!("{} {hm}", DAYS[tm.tm_wday.rem_euclid(7) as usize])
    }
}

/// A clock position `m:ss` (replay).
pub fn clock(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "-:--".to_string();
    }
    let s = seconds.max(0.0).floor() as u64;
    format!("{}:{:02}", s / 60, s % 60)
}

/// A value with about `digits` significant digits, plain or in e-notation; `—` for NaN.
pub fn number(v: f64, digits: usize) -> String {
    // NaN, and the largest floats that stand for "not yet" (a window that has not opened).
    if v.is_nan() || (v.is_finite() && v.abs() >= 1e300) {
        return "—".to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞" } else { "-∞" }.to_string();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        return format!("{:.*e}", digits.saturating_sub(1), v);
    }
    let int_digits = if a >= 1.0 {
        a.log10().floor() as usize + 1
    } else {
        0
    };
    let lead_zeros = if a > 0.0 && a < 1.0 {
        (-a.log10()).floor() as usize
    } else {
        0
    };
    let decimals = digits.saturating_sub(int_digits) + lead_zeros;
    format!("{v:.decimals$}")
}

/// A value with `decimals` fixed decimals (wall velocities: 0.050, 0.105); `—` when undefined.
pub fn fixed(v: f64, decimals: usize) -> String {
    if v.is_finite() && v.abs() < 1e300 {
        format!("{v:.decimals$}")
    } else {
        "—".to_string()
    }
}

/// `value ± error` with the same number of decimals; the error left out when it is NaN.
pub fn with_error(value: f64, error: f64, digits: usize) -> String {
    if error.is_finite() && value.is_finite() {
        format!("{} ± {}", number(value, digits), number(error, 2))
    } else {
        number(value, digits)
    }
}

/// A value as an editor shows it: six significant digits, the shortest text of those
/// (`0.05`, `16.6667`, `1e-5`), not the sixteen of a float's full form.
pub fn short(v: f64) -> String {
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    lsc_shared::format::number(rounded)
}

/// A size in bytes: `812 B`, `4.1 MB`, `212 MB`, `2.3 GB` (decimal units, about three digits).
pub fn bytes(n: u64) -> String {
    let v = n as f64;
    let (scaled, unit) = [(1e12, "TB"), (1e9, "GB"), (1e6, "MB"), (1e3, "kB")]
        .into_iter()
        .find(|(u, _)| v >= *u)
        .map_or((v, "B"), |(u, name)| (v / u, name));
    if unit == "B" || scaled >= 100.0 {
        format!("{scaled:.0} {unit}")
    } else {
        format!("{scaled:.1} {unit}")
    }
}

/// A rate in steps per second: `8.1 k`, `950`.
pub fn rate(v: f64) -> String {
    if !v.is_finite() {
        "—".to_string()
    } else if v >= 1e6 {
        format!("{:.1} M", v / 1e6)
    } else if v >= 1e3 {
        format!("{:.1} k", v / 1e3)
    } else {
        format!("{v:.0}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_and_numbers_read_well() {
        assert_eq!(duration(6720.0), "1 h 52 m");
        assert_eq!(duration(185.0), "3 m 05 s");
        assert_eq!(duration(12.44), "12.4 s");
        assert_eq!(duration(f64::INFINITY), "—");
        assert_eq!(clock(133.9), "2:13");
        assert_eq!(number(0.0192, 2), "0.019");
        assert_eq!(number(12.43, 3), "12.4");
        assert_eq!(number(3.1e-6, 2), "3.1e-6");
        assert_eq!(number(f64::NAN, 2), "—");
        assert_eq!(with_error(0.503, 0.031, 3), "0.503 ± 0.031");
        assert_eq!(rate(8123.0), "8.1 k");
        assert_eq!(short(0.1 + 0.2), "0.3");
        assert_eq!(short(16.666_666_666), "16.6667");
        assert_eq!(short(1e-5), "1e-5");
        assert_eq!(bytes(4_123_456), "4.1 MB");
        assert_eq!(bytes(212_000_000), "212 MB");
        assert_eq!(bytes(812), "812 B");
    }
}
