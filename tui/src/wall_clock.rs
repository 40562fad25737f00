//! The wall clock as the client shows it: now, and a time of day in local time (`done at 14:05`).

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
