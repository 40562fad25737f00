//! Drawing: the whole screen from an [`App`], nothing else (no state, no I/O). Laid out for 80×24
//! at least and growing with the terminal: status line, heat map, two profiles (at least 3
//! rows), the history sparklines, details, event log, the replay timeline, the key line; help,
//! editor and the whole log as overlays.

mod editor;
mod events;
mod heatmap;
mod help;
mod history;
mod profile;
mod status;
mod timeline;

pub use events::wrap;
pub use heatmap::{HeatMap, band_edges, bulk_cells, range};
pub use history::bars as history_bars;
pub use profile::points as profile_points;

use crate::app::{App, HEATMAP_FIELDS, Profile};
use crate::input::Mode;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Paragraph};

/// Shown where fields would be before the first fields frame.
pub(crate) const NO_FIELDS: &str = "no field averages yet: they come once the averaging window opens (its start is in the details)";

/// The key line of live use.
pub(crate) const LIVE_KEYS: &str =
    " space pause · +/- wall · e edit · c checkpoint · f field · ? help · q detach";
/// The key line of a replay.
pub(crate) const REPLAY_KEYS: &str =
    " space play · ←/→ 10 s · n/p event · +/- speed · f field · ? help · q quit";
/// The key line once the daemon has stopped.
pub(crate) const STOPPED_KEYS: &str =
    " the daemon stopped · L the whole log · f field · v profile · ? help · q quit";

/// Draw the screen.
pub fn draw(f: &mut Frame, app: &App) {
    let area = f.area();
    let replay = app.is_replay();
    let h = area.height;
    // 80×24: header 1, heat map 6, profiles 8 (5 rows of plot), history 3, details 2, log 3,
    // keys 1 (a replay's timeline takes a row of the map); the heat map takes what grows. A
    // monochrome map has one cell row per text row (a colour one two): it takes two rows of the
    // profiles, which keep three rows of plot.
    let profile_rows = if h >= 40 {
        h / 4
    } else if app.palette.is_mono() {
        6
    } else {
        8
    };
    let log_rows = if h >= 40 { h / 6 } else { 3 };
    let [
        header,
        heat,
        profiles,
        history_area,
        details,
        log,
        timeline,
        keys,
    ] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(5),
        Constraint::Length(profile_rows),
        Constraint::Length(history::rows(h)),
        Constraint::Length(status::details_rows(app, area.width)),
        Constraint::Length(log_rows),
        Constraint::Length(u16::from(replay)),
        Constraint::Length(1),
    ])
    .areas(area);

    f.render_widget(Paragraph::new(status::header(app, area.width)), header);

    let field = HEATMAP_FIELDS[app.field];
    f.render_widget(
        HeatMap {
            frame: app.fields.as_ref(),
            field,
            palette: app.palette,
            block: Block::new().borders(Borders::TOP),
            bulk_only: app.bulk_only,
        },
        heat,
    );

    let [left, right] =
        Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
            .areas(profiles);
    let row = app.profile_row();
    let second = if app.profile == Profile::SurfaceHeight {
        Profile::ThetaX
    } else {
        Profile::SurfaceHeight
    };
    profile::draw(f, left, app.fields.as_ref(), app.profile, row);
    profile::draw(f, right, app.fields.as_ref(), second, row);

    history::draw(f, app, history_area);
    f.render_widget(Paragraph::new(status::details(app, area.width)), details);
    f.render_widget(
        Paragraph::new(events::lines(
            app,
            usize::from(log_rows),
            usize::from(area.width),
            0,
        )),
        log,
    );
    if replay {
        timeline::draw(app, timeline, f.buffer_mut());
    }
    let keys_line = match &app.flash {
        Some((text, bad, _)) => {
            let style = if *bad {
                Style::default()
                    .fg(Color::Yellow)
                    .add_modifier(Modifier::BOLD)
            } else {
                Style::default().fg(Color::Green)
            };
            Line::from(format!(" {text}")).style(style)
        }
        None => {
            let text = if replay {
                REPLAY_KEYS
            } else if app.daemon_stopped {
                STOPPED_KEYS
            } else {
                LIVE_KEYS
            };
            Line::from(text).style(Style::default().add_modifier(Modifier::DIM))
        }
    };
    f.render_widget(Paragraph::new(keys_line), keys);
    match app.mode {
        Mode::Help => help::draw(f, area),
        Mode::Log => events::draw_overlay(f, app, area),
        Mode::Editor => editor::draw(f, app, area),
        Mode::Normal => {}
    }
}
