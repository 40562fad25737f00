//! `lscd run`: the daemon (or a headless batch run); the work is in `lsc_daemon::run`.

use lsc_daemon::error::CommandError;
use lsc_daemon::run::{RunArgs, init_logging};

/// Start the log and run the scene; a guard trip is an error (exit status 1).
pub fn run(args: RunArgs) -> Result<(), CommandError> {
    init_logging();
    lsc_daemon::run::run(args).map(|_| ())
}
