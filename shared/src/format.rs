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

#[cfg(test)]
mod tests {
    use super::*;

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

/// Longest text echoed whole in a message, characters.
pub const MAX_ECHOED_CHARS: usize = 80;

/// `text` for a message: whole when it is at most [`MAX_ECHOED_CHARS`] characters, else its
/// start and how long it was (a 10 MB name in a file must not become a 10 MB log line).
pub fn clipped(text: &str) -> String {
    match text.char_indices().nth(MAX_ECHOED_CHARS) {
        None => text.to_string(),
        Some((end, _)) => format!("{}… ({} bytes)", &text[..end], text.len()),
    }
}

#[cfg(test)]
mod clipped_tests {
    use super::*;

    #[test]
    fn long_text_is_cut_with_its_length() {
        assert_eq!(clipped("demo"), "demo");
        let long = "é".repeat(1000);
        let c = clipped(&long);
        assert!(
            c.starts_with(&"é".repeat(MAX_ECHOED_CHARS)) && c.ends_with("(2000 bytes)"),
            "{c}"
        );
    }
}
