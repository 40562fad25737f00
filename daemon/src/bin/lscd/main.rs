//! `lscd`: the LSC simulation daemon and its tools (run, sweep, report, compare, verify, bench,
//! presets, shapes, export, coarse-grain).
//!
//! Exit status: 0 ok; 2 bad input (the message names the field, the value and what is allowed);
//! 3 the bus (iceoryx2 shared memory) cannot be used: permission denied, a damaged segment, or no
//! node within the timeout; 1 anything else (including a run stopped by the stability guard). Each command lives in a
//! file of its own under `commands/`; this file parses the command line and dispatches.

mod commands;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Parser, Subcommand};
use std::error::Error as _;
use std::io::Write as _;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "lscd",
    version,
    about = "LSC simulation daemon: DEM of elongated grains in a linear split-bottom shear cell"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene as a daemon (live services, control, optional recording), or --headless.
    Run(Box<lsc_daemon::run::RunArgs>),
    /// Run the verification suite: analytic cases (default), stability, work-precision,
    /// statistics.
    Verify(commands::verify::VerifyArgs),
    /// Measure throughput on a settled bed of spheres (the LIGGGHTS anchor scene).
    Bench(commands::bench::BenchArgs),
    /// List the presets compiled into the binary.
    Presets(commands::JsonFlag),
    /// List the multisphere shapes of the paper.
    Shapes(commands::JsonFlag),
    /// Run a set of runs (presets, scene files, AR series) K at a time or as a Slurm job
    /// array, into one directory; an interrupted sweep carries on where it stopped.
    Sweep(Box<commands::sweep::SweepArgs>),
    /// Figures 3–7 of the paper and its claims tested against runs (fields JSON or MCAP).
    Report(commands::report::ReportArgs),
    /// One cell from two sources (codes, builds, settings) side by side, each difference in
    /// units of the combined replica error.
    Compare(commands::compare::CompareArgs),
    /// Write a shear-cell scene as a LAMMPS data file and input script (--lammps).
    Export(commands::export::ExportArgs),
    /// Coarse-grain LAMMPS's dumps of an exported scene into our fields file (--lammps DIR).
    CoarseGrain(commands::coarse_grain::CoarseGrainArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return refused_argument(e),
    };
    // iceoryx2's own log: errors only (it warns that no config file exists, which is fine).
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let result = match cli.command {
        Command::Run(args) => commands::run::run(*args),
        Command::Verify(args) => commands::verify::verify(args),
        Command::Bench(args) => commands::bench::bench(args),
        Command::Presets(args) => commands::presets::presets(args.json),
        Command::Shapes(args) => commands::shapes::shapes(args.json),
        Command::Sweep(args) => commands::sweep::sweep(*args),
        Command::Report(args) => commands::report::report(args),
        Command::Compare(args) => commands::compare::compare(args),
        Command::Export(args) => commands::export::export_scene(args),
        Command::CoarseGrain(args) => commands::coarse_grain::coarse_grain(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Not eprintln!: it panics when stderr cannot be written (a log on a full disk),
            // and the exit status must stay the error's.
            let _ = writeln!(std::io::stderr(), "lscd: error: {e}");
            ExitCode::from(e.exit_status())
        }
    }
}

/// A value refused by one of the shared value parsers is printed as `--flag = value: allowed …`
/// (exit status 2), like every other bad input; any other parse error as clap prints it.
fn refused_argument(e: clap::Error) -> ExitCode {
    if e.kind() == ErrorKind::ValueValidation
        && let (Some(ContextValue::String(arg)), Some(ContextValue::String(value))) = (
            e.get(ContextKind::InvalidArg),
            e.get(ContextKind::InvalidValue),
        )
        && let Some(reason) = e.source()
    {
        let flag = arg.split_whitespace().next().unwrap_or(arg);
        let _ = writeln!(std::io::stderr(), "lscd: error: {flag} = {value}: {reason}");
        return ExitCode::from(2);
    }
    e.exit()
}
