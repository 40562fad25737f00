//! `lsc`: the terminal client of the LSC daemon. See `lsc --help` and the crate docs.
//!
//! Exit status: 0 ok; 2 the request was refused or the input is bad; 3 no such daemon, or it did
//! not answer in time; 1 anything else. Each command lives in a file of its own under
//! `commands/`; the command line is in `args.rs`; this file parses it and dispatches.

mod args;
mod commands;

use args::{Cli, CliCommand};
use clap::Parser;
use lsc_tui::failure::Failure;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            // The reply still goes to stdout; if stdout is gone, stderr says why we failed.
            let _ = lsc_shared::console::print_out(&f.stdout);
            lsc_shared::note!("lsc: {}", f.message);
            ExitCode::from(f.exit)
        }
    }
}

fn dispatch(cli: Cli) -> Result<(), Failure> {
    let view = match &cli.command {
        Some(
            CliCommand::Attach { view, .. }
            | CliCommand::Replay { view, .. }
            | CliCommand::Demo { view, .. },
        ) => view.or(&cli.view),
        _ => cli.view.clone(),
    };
    view.check().map_err(Failure::rejected)?;
    match cli.command {
        Some(CliCommand::List { json }) => commands::list::list(json),
        Some(CliCommand::Ctl(args)) => commands::ctl::ctl(&args),
        Some(CliCommand::Attach { name, .. }) => commands::attach::attach(&name, &view, None),
        Some(CliCommand::Demo { name, .. }) => {
            let launched = commands::demo::start(&name)?;
            commands::attach::attach(&name, &view, launched)
        }
        Some(CliCommand::Replay { file, speed, .. }) => {
            commands::replay::replay(&file, speed, &view)
        }
        Some(CliCommand::Export { file, vtk }) => commands::export::export(&file, &vtk),
        None => commands::attach::attach_chosen(&view),
    }
}
