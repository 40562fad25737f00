//! The replay timeline: play state, speed, position and a bar with the events marked.

use crate::app::App;
use lsc_shared::format;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};

/// Draw the timeline of `app` (a replay) into one row of `area`.
pub fn draw(app: &App, area: Rect, buf: &mut Buffer) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let (Some(t), Some(p)) = (&app.timeline, &app.position) else {
        buf.set_string(area.x, area.y, " loading the recording…", Style::default());
        return;
    };
    let head = format!(
        " {} ×{} {} / {} ",
        if p.playing { "▶" } else { "⏸" },
        format::significant(p.speed, 2),
        format::clock(p.at_s),
        format::clock(t.duration_s)
    );
    buf.set_stringn(
        area.x,
        area.y,
        &head,
        usize::from(area.width),
        Style::default().add_modifier(Modifier::BOLD),
    );
    let x0 = area.x + head.chars().count() as u16;
    let end = area.x + area.width;
    if end <= x0 + 3 {
        return;
    }
    let width = end - x0 - 1;
    let col = |s: f64| -> u16 {
        if t.duration_s > 0.0 {
            ((s / t.duration_s) * f64::from(width - 1))
                .round()
                .clamp(0.0, f64::from(width - 1)) as u16
        } else {
            0
        }
    };
    for x in 0..width {
        buf.set_string(x0 + x, area.y, "─", Style::default().fg(Color::DarkGray));
    }
    for (at, warning) in &t.events {
        let (g, c) = if *warning {
            ("!", Color::Yellow)
        } else {
            ("│", Color::Cyan)
        };
        buf.set_string(x0 + col(*at), area.y, g, Style::default().fg(c));
    }
    buf.set_string(
        x0 + col(p.at_s),
        area.y,
        "●",
        Style::default().add_modifier(Modifier::BOLD),
    );
}
