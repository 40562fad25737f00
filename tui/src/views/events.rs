//! The event log: the newest lines that fit, warnings highlighted.

use crate::app::App;
use crate::format;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Clear, Paragraph};

/// The last `rows` lines of the log.
pub fn lines(app: &App, rows: usize) -> Vec<Line<'static>> {
    let skip = app.log.len().saturating_sub(rows);
    app.log
        .iter()
        .skip(skip)
        .map(|l| {
            let when = if l.sim_time_s.is_nan() {
                "      ·".to_string()
            } else {
                format!("{:>7}", format!("{} s", format::number(l.sim_time_s, 3)))
            };
            let line = Line::from(format!(" {when}  {}", l.text));
            if l.warning {
                line.style(
                    Style::default()
                        .fg(Color::Yellow)
                        .add_modifier(Modifier::BOLD),
                )
            } else {
                line
            }
        })
        .collect()
}

/// The whole log (as much as fits, newest at the bottom) over `area`.
pub fn draw_overlay(f: &mut Frame, app: &App, area: Rect) {
    let popup = Rect {
        x: area.x + 1,
        y: area.y + 1,
        width: area.width.saturating_sub(2),
        height: area.height.saturating_sub(2),
    };
    let rows = usize::from(popup.height.saturating_sub(2));
    let block = Block::bordered().title(format!(
        " event log · {} lines · any key closes ",
        app.log.len()
    ));
    f.render_widget(Clear, popup);
    f.render_widget(Paragraph::new(lines(app, rows)).block(block), popup);
}
