//! Text forms of quantities: the daemon's log and error messages, `lsc ctl` and the client's
//! views (SI values in, short text out).

/// A duration in seconds as `1 h 52 m`, `3 m 05 s`, `12.4 s`; `—` when not finite.
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() || seconds < 0.0 {
        return "—".to_string();
    }
    let s = seconds.round() as u64;
    if s >= 86_400 {
        format!("{} d {} h", s / 86_400, (s % 86_400) / 3600)
    } else if s >= 3600 {
        format!("{} h {:02} m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{} m {:02} s", s / 60, s % 60)
    } else {
        format!("{seconds:.1} s")
    }
}

/// A number as an error message echoes it: the shortest text that reads back to the same value,
/// in exponent form when long (`1e300`, not 301 digits; `7.796158191784612e-6`).
pub fn number(v: f64) -> String {
    let plain = v.to_string();
    let short = format!("{v:e}");
    if plain.len() <= short.len() {
        plain
    } else {
        short
    }
}

/// Longest text an error message echoes of what it was given, characters.
pub(crate) const MAX_ECHOED_CHARS: usize = 80;

/// Given text as an error message echoes it: quoted, cut after [`MAX_ECHOED_CHARS`] characters
/// with its full length said (a 10 MB name is not echoed whole).
pub fn echoed(text: &str) -> String {
    match text.char_indices().nth(MAX_ECHOED_CHARS) {
        None => format!("{text:?}"),
        Some((cut, _)) => format!("{:?}… ({} bytes)", &text[..cut], text.len()),
    }
}

/// `text` for a message, unquoted: whole when it is at most [`MAX_ECHOED_CHARS`] characters,
/// else its start and how long it was (a 10 MB name in a file must not become a 10 MB log line).
pub fn clipped(text: &str) -> String {
    match text.char_indices().nth(MAX_ECHOED_CHARS) {
        None => text.to_string(),
        Some((end, _)) => format!("{}… ({} bytes)", &text[..end], text.len()),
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

/// A value with about `digits` significant digits, plain or in e-notation; `—` for NaN (what the
/// client shows; [`number`] is what an error message echoes).
pub fn significant(v: f64, digits: usize) -> String {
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
        format!("{} ± {}", significant(value, digits), significant(error, 2))
    } else {
        significant(value, digits)
    }
}

/// A value as an editor shows it: six significant digits, the shortest text of those
/// (`0.05`, `16.6667`, `1e-5`), not the sixteen of a float's full form.
pub fn short(v: f64) -> String {
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    number(rounded)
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
    fn echoed_values_stay_short() {
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(0.35), "0.35");
        assert_eq!(number(10.0), "10");
        assert_eq!(number(7.796158191784612e-6), "7.796158191784612e-6");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(echoed("demo"), "\"demo\"");
        let long = "x".repeat(10 << 20);
        let e = echoed(&long);
        assert!(e.len() < 120 && e.ends_with("(10485760 bytes)"), "{e}");
        assert!(clipped(&long).len() < 120);
        assert_eq!(clipped("demo"), "demo");
        // Cut on a character boundary.
        assert!(echoed(&"é".repeat(200)).contains("(400 bytes)"));
    }

    #[test]
    fn durations_read_well() {
        assert_eq!(duration(2.0 * 86_400.0 + 7200.0), "2 d 2 h");
        assert_eq!(duration(6720.0), "1 h 52 m");
        assert_eq!(duration(185.0), "3 m 05 s");
        assert_eq!(duration(12.44), "12.4 s");
        assert_eq!(duration(f64::INFINITY), "—");
        assert_eq!(duration(-1.0), "—");
    }

    #[test]
    fn client_numbers_read_well() {
        assert_eq!(clock(133.9), "2:13");
        assert_eq!(significant(0.0192, 2), "0.019");
        assert_eq!(significant(12.43, 3), "12.4");
        assert_eq!(significant(3.1e-6, 2), "3.1e-6");
        assert_eq!(significant(f64::NAN, 2), "—");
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
