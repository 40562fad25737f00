//! Text forms of quantities shared by the daemon's log and the client's views.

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
pub const MAX_ECHOED_CHARS: usize = 80;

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
}
