//! The event log: the newest lines that fit, warnings highlighted.

use crate::app::App;
use crate::format;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;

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
