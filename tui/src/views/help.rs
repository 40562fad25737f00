//! The `?` help: every key, what it does live and in a replay.

use crate::input::KEYS;
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::widgets::{Block, Cell, Clear, Row, Table};

/// Draw the help centred over `area`.
pub fn draw(f: &mut Frame, area: Rect) {
    let width = area.width.min(100);
    let height = area.height.min(KEYS.len() as u16 + 4);
    let popup = Rect {
        x: area.x + (area.width - width) / 2,
        y: area.y + (area.height - height) / 2,
        width,
        height,
    };
    let bold = Style::default().add_modifier(Modifier::BOLD);
    let rows = KEYS.iter().map(|(k, live, replay)| {
        Row::new([
            Cell::from(*k).style(bold),
            Cell::from(*live),
            Cell::from(*replay),
        ])
    });
    let table = Table::new(
        rows,
        [
            Constraint::Length(11),
            Constraint::Length(38),
            Constraint::Min(10),
        ],
    )
    .header(Row::new(["key", "attached", "replay"]).style(bold))
    .block(
        Block::bordered()
            .title(" help · any key closes ")
            .title_bottom(" lsc · q detaches, the daemon keeps running "),
    );
    f.render_widget(Clear, popup);
    f.render_widget(table, popup);
}
