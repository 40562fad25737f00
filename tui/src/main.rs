//! `lsc`: the terminal client of the LSC daemon. See `lsc --help` and the crate docs.

use clap::Parser;
use lsc_tui::app::{App, SourceKind};
use lsc_tui::cli::{Cli, CliCommand, ViewOptions};
use lsc_tui::client::{Client, LIST_STATUS_WAIT, nobody_running};
use lsc_tui::failure::Failure;
use lsc_tui::palette::Palette;
use lsc_tui::source::{self, LiveSource, Recording, ReplaySource, SPEEDS};
use lsc_tui::{ctl, export, launch, run};
use std::io::{BufRead, IsTerminal, Write};
use std::process::ExitCode;
use std::time::Duration;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            print!("{}", f.stdout);
            eprintln!("lsc: {}", f.message);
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
        Some(CliCommand::List { json }) => {
            let text = ctl::list(json)?;
            if text.is_empty() && !json {
                eprintln!("lsc: {}", nobody_running());
            }
            print!("{text}");
            Ok(())
        }
        Some(CliCommand::Ctl(args)) => {
            let text = ctl::ctl(&args)?;
            print!("{text}");
            Ok(())
        }
        Some(CliCommand::Attach { name, .. }) => attach(&name, &view, None),
        Some(CliCommand::Demo { name, .. }) => {
            let client = Client::new()?;
            let launched = launch::ensure_demo(&client, &name)?;
            drop(client);
            attach(&name, &view, launched)
        }
        Some(CliCommand::Replay { file, speed, .. }) => {
            if !SPEEDS.contains(&speed) {
                return Err(Failure::rejected(format!(
                    "--speed = {speed}: allowed one of {}",
                    SPEEDS.map(|s| s.to_string()).join(", ")
                )));
            }
            let recording =
                Recording::open(&file).map_err(|e| Failure::rejected(format!("FILE = {e}")))?;
            let name = file.display().to_string();
            let app = App::new(
                SourceKind::Replay { file: name },
                Palette::detect(view.mono),
            );
            let handle = source::spawn(move || Ok(ReplaySource::new(recording, speed)));
            run::interactive(app, handle, &view)
                .map(|_| ())
                .map_err(Failure::other)
        }
        Some(CliCommand::Export { file, vtk }) => {
            let summary = export::export_vtk(&file, &vtk).map_err(Failure::rejected)?;
            for note in &summary.notes {
                eprintln!("lsc: {note}");
            }
            println!(
                "{} particle files (.vtp) and {} field files (.vtr) written to {}: open {} and {} in ParaView",
                summary.particles,
                summary.fields,
                vtk.display(),
                export::PARTICLES_COLLECTION,
                export::FIELDS_COLLECTION
            );
            Ok(())
        }
        None => {
            let name = choose_daemon()?;
            attach(&name, &view, None)
        }
    }
}

/// The only running daemon, or one the user picks from a numbered list.
fn choose_daemon() -> Result<String, Failure> {
    let client = Client::new()?;
    let daemons: Vec<_> = client
        .list(LIST_STATUS_WAIT)?
        .into_iter()
        .filter(|d| d.status.is_some())
        .collect();
    match daemons.len() {
        0 => Err(Failure::no_daemon(nobody_running())),
        1 => Ok(daemons[0].name.clone()),
        n => {
            if !std::io::stdin().is_terminal() {
                let names: Vec<_> = daemons.iter().map(|d| d.name.as_str()).collect();
                return Err(Failure::rejected(format!(
                    "{n} daemons are running ({}): choose one with `lsc attach NAME`",
                    names.join(", ")
                )));
            }
            let table = ctl::list_text(&daemons);
            eprintln!("lsc: {n} daemons are running:");
            for (i, line) in table.lines().enumerate() {
                let number = if i == 0 {
                    "    ".to_string()
                } else {
                    format!("{i:>3} ")
                };
                eprintln!("{number}{line}");
            }
            eprint!("attach to which one (1–{n})? ");
            let _ = std::io::stderr().flush();
            let mut answer = String::new();
            std::io::stdin()
                .lock()
                .read_line(&mut answer)
                .map_err(|e| Failure::other(format!("stdin: {e}")))?;
            let a = answer.trim();
            match a.parse::<usize>() {
                Ok(k) if (1..=n).contains(&k) => Ok(daemons[k - 1].name.clone()),
                _ => daemons
                    .iter()
                    .find(|d| d.name == a)
                    .map(|d| d.name.clone())
                    .ok_or_else(|| {
                        Failure::rejected(format!(
                            "choice = {a:?}: allowed a number from 1 to {n} or a daemon's name"
                        ))
                    }),
            }
        }
    }
}

fn attach(
    name: &str,
    view: &ViewOptions,
    launched: Option<launch::Launched>,
) -> Result<(), Failure> {
    {
        let client = Client::new()?;
        client.status(name, Duration::from_secs(5))?;
    }
    let mut app = App::new(
        SourceKind::Live {
            daemon: name.to_string(),
        },
        Palette::detect(view.mono),
    );
    if let Some(l) = &launched {
        app.note(
            f64::NAN,
            format!(
                "started lscd (pid {}); log {} · recording {} · checkpoint {}",
                l.pid,
                l.log.display(),
                l.recording.display(),
                l.checkpoint.display()
            ),
            false,
        );
    }
    let daemon = name.to_string();
    let handle = source::spawn(move || LiveSource::new(&daemon));
    let app = run::interactive(app, handle, view).map_err(Failure::other)?;
    if app.daemon_stopped {
        eprintln!("lsc: daemon {name} stopped");
    } else {
        eprintln!(
            "lsc: detached from daemon {name}; it keeps running (`lsc ctl {name} stop` ends it)"
        );
    }
    if let Some(l) = launched {
        eprintln!(
            "lsc: demo log {} · recording {} (replay it with `lsc replay {}`)",
            l.log.display(),
            l.recording.display(),
            l.recording.display()
        );
    }
    Ok(())
}
