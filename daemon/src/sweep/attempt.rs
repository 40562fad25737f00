//! One attempt at a run: its `lscd run` child, which the sweep owns (it is told to stop when the
//! sweep dies, even by SIGKILL), and how the attempt ended, read from its exit status and the
//! part of `run.log` it wrote.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, ExitStatus};

/// Lines of an attempt's log kept in `failed.json`.
pub const LOG_TAIL_LINES: usize = 12;
/// Characters kept of each such line.
const LOG_LINE_CHARS: usize = 300;
/// What `lscd run` says when another live daemon holds the run's name (then nothing of the run
/// was touched: the attempt did not happen, the run has not failed).
const NAME_TAKEN: &str = "is already running";

/// Start `command` as a child that receives SIGTERM when this process dies (it then finishes
/// its step, closes the recording and writes its checkpoint, as when the sweep is stopped), so
/// no run goes on without its sweep. Call it from the thread that lives as long as the sweep:
/// the kernel sends the signal when the thread that forked the child ends.
pub fn spawn_owned(command: &mut Command) -> std::io::Result<Child> {
    let sweep = std::process::id() as libc::pid_t;
    // SAFETY: the closure runs in the child between fork and exec and only makes
    // async-signal-safe system calls (prctl, getppid); it allocates nothing.
    unsafe {
        command.pre_exec(move || {
            if libc::prctl(
                libc::PR_SET_PDEATHSIG,
                libc::SIGTERM as libc::c_ulong,
                0,
                0,
                0,
            ) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            // The sweep died before the prctl: nobody would signal this child.
            if libc::getppid() != sweep {
                return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
            }
            Ok(())
        });
    }
    command.spawn()
}

/// The length of `log` now, bytes: where the next attempt's output starts.
pub fn log_length(log: &Path) -> u64 {
    std::fs::metadata(log).map_or(0, |m| m.len())
}

/// What an attempt wrote to `log` from byte `start` on, as lines (clipped, blank ones left out;
/// a last line without its newline, cut off as it was written — the disk filled — left out too).
pub fn attempt_lines(log: &Path, start: u64) -> Vec<String> {
    let Ok(bytes) = std::fs::read(log) else {
        return Vec::new();
    };
    let from = usize::try_from(start)
        .unwrap_or(usize::MAX)
        .min(bytes.len());
    let whole = bytes[from..]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(from, |k| from + k + 1);
    String::from_utf8_lossy(&bytes[from..whole])
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(|l| l.chars().take(LOG_LINE_CHARS).collect())
        .collect()
}

/// The last [`LOG_TAIL_LINES`] of `lines`.
pub fn tail(lines: &[String]) -> Vec<String> {
    lines[lines.len().saturating_sub(LOG_TAIL_LINES)..].to_vec()
}

/// Why an attempt that wrote `lines` and ended with `status` failed: its last error line
/// (`lscd: error: …`, clap's `error: …`, an ERROR or WARN line), else its last line, else the
/// exit status.
pub fn failure_reason(lines: &[String], status: ExitStatus) -> String {
    lines
        .iter()
        .rev()
        .find(|l| {
            l.starts_with("lscd: error:")
                || l.starts_with("error:")
                || l.contains(" ERROR ")
                || l.contains(" WARN ")
        })
        .or(lines.last())
        .cloned()
        .unwrap_or_else(|| format!("lscd run {status}"))
}

/// How an attempt ended, apart from reaching its end.
#[derive(Debug, Clone, PartialEq)]
pub enum Unfinished {
    /// Killed by a signal, or stopped (`lsc ctl NAME stop`, SIGTERM) before its end: it
    /// resumes from its checkpoint next time, without `--retry-failed`.
    Interrupted(String),
    /// Another live daemon holds the run's name: the attempt did not start.
    NameTaken(String),
    /// A real failure (bad input, a write that failed, a guard trip): waits for
    /// `--retry-failed`.
    Failed(String),
}

/// Classify an attempt that did not end done: `lines` of its log, its exit `status`.
pub fn unfinished(lines: &[String], status: ExitStatus) -> Unfinished {
    if let Some(signal) = status.signal() {
        return Unfinished::Interrupted(format!("killed by signal {signal}"));
    }
    if status.success() {
        return Unfinished::Interrupted("stopped before its end".into());
    }
    let reason = failure_reason(lines, status);
    if status.code() == Some(2) && reason.contains(NAME_TAKEN) {
        return Unfinished::NameTaken(reason);
    }
    Unfinished::Failed(reason)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(text: &[&str]) -> Vec<String> {
        text.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn an_attempt_is_classified_by_its_status_and_log() {
        let killed = ExitStatus::from_raw(libc::SIGKILL);
        let exited = |code: i32| ExitStatus::from_raw(code << 8);
        assert_eq!(
            unfinished(&[], killed),
            Unfinished::Interrupted("killed by signal 9".into())
        );
        assert!(matches!(
            unfinished(&[], exited(0)),
            Unfinished::Interrupted(_)
        ));
        let taken = lines(&["lscd: error: a daemon named \"tiny\" is already running (pid 7)"]);
        assert!(matches!(
            unfinished(&taken, exited(2)),
            Unfinished::NameTaken(_)
        ));
        let bad = lines(&[
            "error: the argument '--resume <CHECKPOINT>' cannot be used with '--scene <SCENE>'",
            "",
            "For more information, try '--help'.",
        ]);
        assert_eq!(
            unfinished(&bad, exited(2)),
            Unfinished::Failed(bad[0].clone())
        );
        assert_eq!(
            unfinished(&[], exited(1)),
            Unfinished::Failed("lscd run exit status: 1".into())
        );
    }

    #[test]
    fn only_the_attempts_own_lines_are_read() {
        let dir = std::env::temp_dir().join(format!("lsc-sweep-attempt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("run.log");
        std::fs::write(&log, "lscd: error: the earlier attempt\n").unwrap();
        let start = log_length(&log);
        std::fs::OpenOptions::new()
            .append(true)
            .open(&log)
            .and_then(|mut f| std::io::Write::write_all(&mut f, b"\nthis one\n"))
            .unwrap();
        assert_eq!(attempt_lines(&log, start), lines(&["this one"]));
        // A line cut off as it was written (no newline: the disk filled) is not a line.
        std::fs::OpenOptions::new()
            .append(true)
            .open(&log)
            .and_then(|mut f| std::io::Write::write_all(&mut f, b"ERROR cannot write /t"))
            .unwrap();
        assert_eq!(attempt_lines(&log, start), lines(&["this one"]));
        let many: Vec<String> = (0..30).map(|k| k.to_string()).collect();
        assert_eq!(tail(&many).len(), LOG_TAIL_LINES);
        assert_eq!(tail(&many)[LOG_TAIL_LINES - 1], "29");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
