//! `lsc demo`: start the demo daemon in the background unless it runs (`main` then attaches to
//! it with `attach`). `lscd` is looked for beside this executable first, then on `PATH`; it runs in
//! its own process group (a Ctrl-C in this terminal does not reach it) with its output in a log
//! file, recording to an MCAP file and checkpointing to a file next to the log, all three named
//! with the start's time stamp (the next demo does not overwrite this one's checkpoint).

use lsc_tui::bus_client::Client;
use lsc_tui::failure::Failure;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// `lsc demo [--name NAME]`: make sure the demo daemon `name` runs (then `main` attaches to it);
/// returns `Some` when this call started it.
pub fn start(name: &str) -> Result<Option<Launched>, Failure> {
    let client = Client::new()?;
    ensure_demo(&client, name)
}

/// Default name of the demo daemon.
pub const DEMO_NAME: &str = "demo";
/// How long to wait for a started daemon's first status.
pub const START_TIMEOUT: Duration = Duration::from_secs(120);

/// A daemon started by `lsc demo`.
#[derive(Debug, Clone, PartialEq)]
pub struct Launched {
    /// Process id.
    pub pid: u32,
    /// Its log file.
    pub log: PathBuf,
    /// Its recording.
    pub recording: PathBuf,
    /// Its checkpoint.
    pub checkpoint: PathBuf,
}

/// The log, recording and checkpoint of a demo daemon `name` started at `t`, in `dir`: one
/// time stamp for the three.
pub fn demo_files(dir: &Path, name: &str, t: SystemTime) -> (PathBuf, PathBuf, PathBuf) {
    let base = format!("{name}-{}", stamp(t));
    (
        dir.join(format!("{base}.log")),
        dir.join(format!("{base}.mcap")),
        dir.join(format!("{base}.checkpoint.json")),
    )
}

/// `lscd` beside the running executable, else on `PATH`.
pub fn find_lscd() -> Option<PathBuf> {
    let beside = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join("lscd")))
        .filter(|p| p.is_file());
    beside.or_else(|| {
        std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|d| d.join("lscd"))
                .find(|p| p.is_file())
        })
    })
}

/// Where `lsc demo` keeps logs and recordings: `$XDG_STATE_HOME/lsc`, `~/.local/state/lsc`, or
/// the temporary directory.
pub fn state_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_STATE_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("lsc");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(h).join(".local/state/lsc");
    }
    std::env::temp_dir().join("lsc")
}

/// `YYYYMMDD-HHMMSS` (UTC) of `t`.
pub fn stamp(t: SystemTime) -> String {
    let s = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = (s / 86_400, s % 86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        (rem % 3600) / 60,
        rem % 60
    )
}

fn tail(path: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// Make sure the demo daemon `name` runs: returns `Some` when this call started it. Progress
/// goes to stderr (the screen is not taken over yet).
pub fn ensure_demo(client: &Client, name: &str) -> Result<Option<Launched>, Failure> {
    lsc_shared::protocol::validate_daemon_name(name)
        .map_err(|e| Failure::rejected(format!("--name: {e}")))?;
    if client.status(name, Duration::from_millis(1500)).is_ok() {
        lsc_shared::note!("lsc: the demo daemon {name} runs already; attaching");
        return Ok(None);
    }
    let lscd = find_lscd().ok_or_else(|| {
        Failure::other(
            "lscd not found beside lsc nor on PATH: build it (`cargo build --release`) or put it on PATH",
        )
    })?;
    let dir = state_dir();
    std::fs::create_dir_all(&dir)
        .map_err(|e| Failure::other(format!("{}: cannot create it: {e}", dir.display())))?;
    let (log, recording, checkpoint) = demo_files(&dir, name, SystemTime::now());
    let out = std::fs::File::create(&log)
        .map_err(|e| Failure::other(format!("{}: cannot create it: {e}", log.display())))?;
    let err = out
        .try_clone()
        .map_err(|e| Failure::other(format!("{}: {e}", log.display())))?;
    use std::os::unix::process::CommandExt;
    let mut child = Command::new(&lscd)
        .args([
            "run", "--preset", "demo", "--name", name, "--linger", "--record",
        ])
        .arg(&recording)
        .arg("--checkpoint")
        .arg(&checkpoint)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .process_group(0)
        .spawn()
        .map_err(|e| Failure::other(format!("cannot start {}: {e}", lscd.display())))?;
    let pid = child.id();
    lsc_shared::note!(
        "lsc: started the demo daemon (pid {pid}): {} run --preset demo --name {name} --linger --record {} --checkpoint {}",
        lscd.display(),
        recording.display(),
        checkpoint.display()
    );
    lsc_shared::note!("lsc: its log: {}", log.display());
    // Reap it if it ends while this client runs (no zombie that looks alive).
    let exited = Arc::new(AtomicBool::new(false));
    let flag = exited.clone();
    std::thread::spawn(move || {
        let _ = child.wait();
        flag.store(true, Ordering::Relaxed);
    });
    let start = Instant::now();
    loop {
        if client.status(name, Duration::from_millis(500)).is_ok() {
            return Ok(Some(Launched {
                pid,
                log,
                recording,
                checkpoint,
            }));
        }
        if exited.load(Ordering::Relaxed) {
            return Err(Failure::other(format!(
                "the demo daemon exited at once; the end of its log ({}):\n{}",
                log.display(),
                tail(&log, 15)
            )));
        }
        if start.elapsed() > START_TIMEOUT {
            return Err(Failure::no_daemon(format!(
                "the demo daemon (pid {pid}) published no status within {} s; see {}",
                START_TIMEOUT.as_secs(),
                log.display()
            )));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_are_utc_dates() {
        let t = UNIX_EPOCH + Duration::from_secs(1_765_600_000);
        assert_eq!(stamp(t), "20251213-042640");
        assert_eq!(stamp(UNIX_EPOCH), "19700101-000000");
    }

    #[test]
    fn a_demo_s_files_share_its_time_stamp() {
        // Before: demo.checkpoint.json had none, so the next demo overwrote it.
        let t = UNIX_EPOCH + Duration::from_secs(1_765_600_000);
        let (log, rec, ckpt) = demo_files(Path::new("/s"), "demo", t);
        assert_eq!(log, PathBuf::from("/s/demo-20251213-042640.log"));
        assert_eq!(rec, PathBuf::from("/s/demo-20251213-042640.mcap"));
        assert_eq!(
            ckpt,
            PathBuf::from("/s/demo-20251213-042640.checkpoint.json")
        );
    }
}
