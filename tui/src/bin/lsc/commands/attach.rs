//! `lsc attach NAME` (and `lsc` alone: the only running daemon, or one the user picks): the
//! interactive client on a live daemon; q detaches and the daemon keeps running.

use super::demo::Launched;
use super::list::list_text;
use lsc_tui::app::{App, SourceKind};
use lsc_tui::bus_client::{Client, LIST_STATUS_WAIT, nobody_running};
use lsc_tui::event_loop;
use lsc_tui::failure::Failure;
use lsc_tui::palette::Palette;
use lsc_tui::source::{self, LiveSource};
use lsc_tui::view_options::ViewOptions;
use std::io::{BufRead, IsTerminal};
use std::time::Duration;

/// `lsc` without a subcommand: attach to the only running daemon, or to one the user picks.
pub fn attach_chosen(view: &ViewOptions) -> Result<(), Failure> {
    let name = choose_daemon()?;
    attach(&name, view, None)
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
            let table = list_text(&daemons);
            lsc_shared::note!("lsc: {n} daemons are running:");
            for (i, line) in table.lines().enumerate() {
                let number = if i == 0 {
                    "    ".to_string()
                } else {
                    format!("{i:>3} ")
                };
                lsc_shared::note!("{number}{line}");
            }
            lsc_shared::console::print_err(&format!("attach to which one (1–{n})? "));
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

/// Attach to daemon `name` (started by `lsc demo` when `launched` says so) until the user
/// detaches; says on stderr whether the daemon keeps running.
pub fn attach(name: &str, view: &ViewOptions, launched: Option<Launched>) -> Result<(), Failure> {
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
    let app = event_loop::interactive(app, handle, view).map_err(Failure::other)?;
    if app.daemon_stopped {
        lsc_shared::note!("lsc: daemon {name} stopped");
    } else {
        lsc_shared::note!(
            "lsc: detached from daemon {name}; it keeps running (`lsc ctl {name} stop` ends it)"
        );
    }
    if let Some(l) = launched {
        lsc_shared::note!(
            "lsc: demo log {} · recording {} (replay it with `lsc replay {}`)",
            l.log.display(),
            l.recording.display(),
            l.recording.display()
        );
    }
    Ok(())
}
