//! What the status says of the daemon process and its files: CPU, memory and threads (from
//! `/proc/self`), the log file (its standard error when that is a file), the recording's size and
//! the free space on its file system, and a steps-per-second rate averaged over a stated window
//! so that the ETA does not jump with every status.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Wall-clock window of the published steps per second and ETA.
pub const RATE_WINDOW: Duration = Duration::from_secs(30);

/// Seconds since the Unix epoch now.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(f64::NAN, |d| d.as_secs_f64())
}

/// Steps per second over the last [`RATE_WINDOW`] of stepping (pauses leave it out).
#[derive(Debug, Default)]
pub struct RateWindow {
    samples: VecDeque<(Instant, u64)>,
}

impl RateWindow {
    /// Take a sample of the step count at `now`.
    pub fn sample(&mut self, now: Instant, steps: u64) {
        if self.samples.back().is_some_and(|&(_, s)| s > steps) {
            // Steps went back (a rewind): start afresh.
            self.samples.clear();
        }
        self.samples.push_back((now, steps));
        while self
            .samples
            .front()
            .is_some_and(|&(t, _)| now.duration_since(t) > RATE_WINDOW)
            && self.samples.len() > 2
        {
            self.samples.pop_front();
        }
    }

    /// Forget the samples (the run paused, or stepped on request): the rate restarts when
    /// stepping does.
    pub fn clear(&mut self) {
        self.samples.clear();
    }

    /// Steps per second over the window (0 until two samples half a second apart).
    pub fn rate(&self) -> f64 {
        match (self.samples.front(), self.samples.back()) {
            (Some(&(t0, s0)), Some(&(t1, s1))) => {
                let dt = t1.duration_since(t0).as_secs_f64();
                if dt >= 0.5 {
                    (s1 - s0) as f64 / dt
                } else {
                    0.0
                }
            }
            _ => 0.0,
        }
    }
}

/// CPU, memory and threads of this process, sampled from `/proc/self`.
#[derive(Debug)]
pub struct ProcessProbe {
    last: Option<(Instant, f64)>,
    /// CPU used between the last two samples, cores.
    pub cpu_cores: f64,
    /// Resident memory, bytes.
    pub memory_bytes: u64,
    /// Threads of the process.
    pub threads: u32,
    /// Free bytes on the file system of the watched file.
    pub free_disk_bytes: u64,
    /// Bytes of the recording so far.
    pub recording_bytes: u64,
}

impl Default for ProcessProbe {
    fn default() -> Self {
        Self {
            last: None,
            cpu_cores: f64::NAN,
            memory_bytes: 0,
            threads: 0,
            free_disk_bytes: 0,
            recording_bytes: 0,
        }
    }
}

/// CPU seconds (user and system) this process has used, from `/proc/self/stat`.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name may hold spaces: the fields after it start after the last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // After the name: state is field 3 of stat(5), utime 14 and stime 15.
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // SAFETY: sysconf has no preconditions.
    let ticks = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (ticks > 0).then(|| (utime + stime) / ticks as f64)
}

/// Resident bytes and thread count from `/proc/self/status`.
fn memory_and_threads() -> (u64, u32) {
    let text = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:") * 1024, field("Threads:") as u32)
}

/// Free bytes for an unprivileged user on the file system holding `path` (0: not known).
pub fn free_disk_bytes(path: &Path) -> u64 {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(c) = std::ffi::CString::new(dir.as_os_str().as_encoded_bytes()) else {
        return 0;
    };
    // SAFETY: `c` is a valid NUL-terminated path and `s` a properly sized out-parameter.
    unsafe {
        let mut s: libc::statvfs = std::mem::zeroed();
        if libc::statvfs(c.as_ptr(), &mut s) == 0 {
            (s.f_bavail as u64).saturating_mul(s.f_frsize as u64)
        } else {
            0
        }
    }
}

/// The daemon's log: its standard error when that is a regular file (as `lsc demo` starts it).
pub fn log_path() -> Option<PathBuf> {
    let target = std::fs::read_link("/proc/self/fd/2").ok()?;
    std::fs::metadata(&target)
        .ok()
        .filter(|m| m.is_file())
        .map(|_| target)
}

impl ProcessProbe {
    /// Sample the process now; `recording` and `disk_of`: the files whose size and file system
    /// the status reports.
    pub fn sample(&mut self, recording: Option<&Path>, disk_of: &Path) {
        let now = Instant::now();
        if let Some(cpu) = cpu_seconds() {
            if let Some((t0, c0)) = self.last {
                let wall = now.duration_since(t0).as_secs_f64();
                if wall > 0.0 {
                    self.cpu_cores = (cpu - c0) / wall;
                }
            }
            self.last = Some((now, cpu));
        }
        (self.memory_bytes, self.threads) = memory_and_threads();
        self.recording_bytes = recording
            .and_then(|p| std::fs::metadata(p).ok())
            .map_or(0, |m| m.len());
        self.free_disk_bytes = free_disk_bytes(recording.unwrap_or(disk_of));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_is_averaged_over_the_window() {
        let t0 = Instant::now();
        let mut w = RateWindow::default();
        w.sample(t0, 0);
        assert_eq!(w.rate(), 0.0);
        // 1000 steps/s for 10 s, then 3000 steps/s for a second: the window's mean moves a
        // little, not by 200 %.
        for i in 1..=10 {
            w.sample(t0 + Duration::from_secs(i), 1000 * i);
        }
        assert!((w.rate() - 1000.0).abs() < 1e-9);
        w.sample(t0 + Duration::from_secs(11), 13_000);
        assert!((w.rate() - 13_000.0 / 11.0).abs() < 1e-9, "{}", w.rate());
        // Older samples than the window fall out.
        w.sample(t0 + Duration::from_secs(100), 14_000);
        w.sample(t0 + Duration::from_secs(101), 15_000);
        assert!((w.rate() - 1000.0).abs() < 1e-9, "{}", w.rate());
        // A rewind starts afresh.
        w.sample(t0 + Duration::from_secs(102), 10);
        assert_eq!(w.rate(), 0.0);
    }

    #[test]
    fn the_process_is_measured() {
        let mut p = ProcessProbe::default();
        p.sample(None, Path::new("/tmp/x"));
        std::thread::sleep(Duration::from_millis(20));
        p.sample(None, Path::new("/tmp/x"));
        assert!(p.memory_bytes > 0 && p.threads >= 1, "{p:?}");
        assert!(p.cpu_cores.is_finite() && p.cpu_cores >= 0.0, "{p:?}");
        assert!(p.free_disk_bytes > 0, "{p:?}");
    }
}
