//! Drawing: the whole screen from an [`App`], nothing else (no state, no I/O). Laid out for 80×24
//! at least and growing with the terminal: status line, heat map, two profiles, details, event
//! log, the replay timeline, the key line; help and editor as overlays.

mod editor;
mod events;
mod heatmap;
mod help;
mod profile;
mod status;
mod timeline;

pub use heatmap::{HeatMap, band_edges, range};
pub use profile::points as profile_points;

use crate::app::{App, HEATMAP_FIELDS, Profile};
use crate::input::Mode;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Paragraph};

/// Shown where fields would be before the first fields frame.
pub const NO_FIELDS: &str =
    "no field averages yet: they come once the averaging window opens (when the walls move)";

/// The key line of live use.
pub const LIVE_KEYS: &str =
    " space pause · +/- wall · e edit · c checkpoint · f field · ? help · q detach";
/// The key line of a replay.
pub const REPLAY_KEYS: &str =
    " space play · ←/→ 10 s · n/p event · +/- speed · f field · ? help · q quit";

/// Draw the screen.
pub fn draw(f: &mut Frame, app: &App) {
    let area = f.area();
    let replay = app.is_replay();
    let h = area.height;
    let profile_rows = (h / 4).max(6);
    let log_rows = if h >= 40 { h / 6 } else { 3 };
    let [header, heat, profiles, details, log, timeline, keys] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(5),
        Constraint::Length(profile_rows),
        Constraint::Length(status::details_rows(app)),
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
            block: Block::bordered(),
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

    f.render_widget(Paragraph::new(status::details(app, area.width)), details);
    f.render_widget(
        Paragraph::new(events::lines(app, usize::from(log_rows))),
        log,
    );
    if replay {
        timeline::draw(app, timeline, f.buffer_mut());
    }
    let keys_text = if replay { REPLAY_KEYS } else { LIVE_KEYS };
    f.render_widget(
        Paragraph::new(Line::from(keys_text).style(Style::default().add_modifier(Modifier::DIM))),
        keys,
    );
    match app.mode {
        Mode::Help => help::draw(f, area),
        Mode::Log => events::draw_overlay(f, app, area),
        Mode::Editor => editor::draw(f, app, area),
        Mode::Normal => {}
    }
}
