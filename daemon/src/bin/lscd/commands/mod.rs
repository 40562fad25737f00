//! One module per `lscd` command, and what they share: printing JSON and running in a worker
//! pool.

pub mod bench;
pub mod coarse_grain;
pub mod compare;
pub mod export;
pub mod presets;
pub mod report;
pub mod run;
pub mod shapes;
pub mod sweep;
pub mod verify;

use lsc_daemon::error::CommandError;

/// The `--json` switch of the listing commands.
#[derive(clap::Args)]
pub struct JsonFlag {
    /// Print as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Print `text` on standard output; a stream that cannot be written (a closed pipe, a full disk)
/// is an error of the command, not a panic.
pub fn print_text(text: &str) -> Result<(), CommandError> {
    lsc_shared::console::print_out(text).map_err(CommandError::failed)
}

/// Print `value` as pretty JSON on standard output.
pub fn print_json(value: &impl serde::Serialize) -> Result<(), CommandError> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| CommandError::failed(e.to_string()))?;
    print_text(&format!("{text}\n"))
}

/// Print `report` as JSON with `json`, else as its text.
pub fn print_report(
    json: bool,
    report: &(impl serde::Serialize + std::fmt::Display),
) -> Result<(), CommandError> {
    if json {
        print_json(report)
    } else {
        print_text(&report.to_string())
    }
}

/// Run `f` inside a rayon pool of `threads` workers (default: one per core). Running the time
/// loop on a pool thread lets parallel passes start without waking the caller each time.
pub fn with_threads<R: Send>(
    threads: Option<u32>,
    f: impl FnOnce() -> R + Send,
) -> Result<R, CommandError> {
    let pool = lsc_engine::physics::parallel::thread_pool(threads.map(|t| t as usize))
        .map_err(CommandError::Failed)?;
    Ok(pool.install(f))
}
