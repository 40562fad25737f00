//! The interactive client's main loop: one [`Event`] stream fed by `tokio::select!` over the
//! keys (crossterm `EventStream`), the source's updates, a 1 Hz tick and the render interval.
//! The screen is redrawn only when something changed, at most `fps` times a second, so the client
//! stays responsive over a slow SSH link. Generic over the ratatui backend.

use crate::app::App;
use crate::input::action_for;
use crate::source::{SourceHandle, Update};
use crate::view_options::ViewOptions;
use crate::views;
use crossterm::event::Event as TermEvent;
use futures_core::Stream;
use ratatui::Terminal;
use ratatui::backend::Backend;
use std::io;
use std::pin::Pin;
use std::time::Duration;
use tokio::time::MissedTickBehavior;

/// What the loop reacts to.
#[derive(Debug)]
pub enum Event {
    /// A terminal event (key, resize).
    Terminal(TermEvent),
    /// The terminal's event stream ended or failed.
    TerminalClosed,
    /// Something from the source.
    Data(Box<Update>),
    /// The source ended (its thread stopped).
    SourceEnded,
    /// Once a second.
    Tick,
    /// Time to redraw if anything changed.
    Render,
    /// SIGTERM or SIGHUP: leave.
    Signal,
}

async fn next_key<S>(keys: &mut S) -> Option<io::Result<TermEvent>>
where
    S: Stream<Item = io::Result<TermEvent>> + Unpin,
{
    std::future::poll_fn(|cx| Pin::new(&mut *keys).poll_next(cx)).await
}

async fn signal() {
    use tokio::signal::unix::{SignalKind, signal};
    match (
        signal(SignalKind::terminate()),
        signal(SignalKind::hangup()),
    ) {
        (Ok(mut term), Ok(mut hup)) => {
            tokio::select! {
                _ = term.recv() => {}
                _ = hup.recv() => {}
            }
        }
        _ => std::future::pending().await,
    }
}

/// Run the client until the user quits (or the terminal goes away): draw `app` on `terminal`,
/// feed it `keys` and the updates of `source`, pass its commands to the source.
pub async fn run_loop<B, S>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    source: &mut SourceHandle,
    keys: &mut S,
    view: &ViewOptions,
) -> Result<(), String>
where
    B: Backend,
    S: Stream<Item = io::Result<TermEvent>> + Unpin,
{
    let mut render = tokio::time::interval(Duration::from_secs_f64(1.0 / view.fps()));
    render.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut source_open = true;
    let mut dirty = true;
    let signals = signal();
    tokio::pin!(signals);
    loop {
        let event = tokio::select! {
            k = next_key(keys) => match k {
                Some(Ok(e)) => Event::Terminal(e),
                _ => Event::TerminalClosed,
            },
            u = source.updates.recv(), if source_open => match u {
                Some(u) => Event::Data(Box::new(u)),
                None => Event::SourceEnded,
            },
            _ = tick.tick() => Event::Tick,
            _ = render.tick() => Event::Render,
            _ = &mut signals => Event::Signal,
        };
        match event {
            Event::Terminal(TermEvent::Key(key)) => {
                if let Some(action) = action_for(key, app.mode) {
                    for command in app.update(action) {
                        source.send(command);
                    }
                    dirty = true;
                }
            }
            Event::Terminal(TermEvent::Resize(..)) => {
                terminal
                    .autoresize()
                    .map_err(|e| format!("terminal: {e}"))?;
                dirty = true;
            }
            Event::Terminal(_) => {}
            Event::TerminalClosed | Event::Signal => app.quit = true,
            Event::Data(u) => {
                app.apply(*u);
                // Take whatever else is waiting before the next draw.
                while let Ok(u) = source.updates.try_recv() {
                    app.apply(u);
                }
                dirty = true;
            }
            Event::SourceEnded => {
                source_open = false;
                app.note(f64::NAN, "the source stopped", true);
                dirty = true;
            }
            Event::Tick => {
                app.tick();
                dirty = true;
            }
            Event::Render => {
                if dirty {
                    terminal
                        .draw(|f| views::draw(f, app))
                        .map_err(|e| format!("terminal: {e}"))?;
                    dirty = false;
                }
                if app.take_bell() && !view.quiet {
                    // BEL: the terminal (or tmux) rings or flags the window.
                    let mut out = io::stdout();
                    let _ = io::Write::write_all(&mut out, b"\x07");
                    let _ = io::Write::flush(&mut out);
                }
            }
        }
        if app.quit {
            return Ok(());
        }
    }
}

/// Take over the terminal (raw mode, alternate screen; restored on exit and on panic), run the
/// loop on a tokio runtime, give the terminal back; returns the app as it was at the end.
pub fn interactive(
    mut app: App,
    mut source: SourceHandle,
    view: &ViewOptions,
) -> Result<App, String> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| format!("tokio runtime: {e}"))?;
    let mut terminal = ratatui::try_init().map_err(|e| format!("terminal: {e}"))?;
    let mut keys = crossterm::event::EventStream::new();
    let result = runtime.block_on(run_loop(
        &mut terminal,
        &mut app,
        &mut source,
        &mut keys,
        view,
    ));
    ratatui::restore();
    result.map(|()| app)
}
