//! How a command of `lsc` fails: a message for stderr and the exit status scripts rely on.

use std::fmt;

/// Exit status: the request was refused or the command line is bad.
pub const EXIT_REJECTED: u8 = 2;
/// Exit status: no such daemon, or it did not answer in time.
pub const EXIT_NO_DAEMON: u8 = 3;
/// Exit status: the recording is damaged or cut short: what could be read was used (exported),
/// and the message names every damaged place and how many bytes were skipped.
pub const EXIT_DAMAGED: u8 = 4;
/// Exit status: anything else (I/O, shared memory, a recording that cannot be read).
pub const EXIT_OTHER: u8 = 1;

/// A failed command: what to print on stderr and the exit status.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Exit status ([`EXIT_REJECTED`], [`EXIT_NO_DAEMON`], [`EXIT_DAMAGED`] or [`EXIT_OTHER`]).
    pub exit: u8,
    /// The message, naming what was wrong.
    pub message: String,
    /// What still goes to stdout (the daemon's refusal as JSON under `--json`), else empty.
    pub stdout: String,
}

impl Failure {
    /// Bad input or a refused request (exit 2).
    pub fn rejected(message: impl Into<String>) -> Self {
        Self {
            exit: EXIT_REJECTED,
            message: message.into(),
            stdout: String::new(),
        }
    }

    /// No such daemon or no answer (exit 3).
    pub fn no_daemon(message: impl Into<String>) -> Self {
        Self {
            exit: EXIT_NO_DAEMON,
            message: message.into(),
            stdout: String::new(),
        }
    }

    /// A damaged recording (exit 4).
    pub fn damaged(message: impl Into<String>) -> Self {
        Self {
            exit: EXIT_DAMAGED,
            message: message.into(),
            stdout: String::new(),
        }
    }

    /// Anything else (exit 1).
    pub fn other(message: impl Into<String>) -> Self {
        Self {
            exit: EXIT_OTHER,
            message: message.into(),
            stdout: String::new(),
        }
    }
}

impl Failure {
    /// With `text` for stdout as well.
    pub fn with_stdout(mut self, text: String) -> Self {
        self.stdout = text;
        self
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Failure {}
