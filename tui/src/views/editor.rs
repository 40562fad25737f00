//! The parameter editor (`e`): the parameters the daemon accepts with their values in effect, the
//! value being typed (checked at every key by the daemon's rule, marked when it would be
//! refused), what is allowed now, and the outcome (refused input, or the daemon's reply).

use crate::app::App;
use crate::params::{PARAMETERS, run_now};
use lsc_shared::format;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Wrap};

/// Draw the editor centred over `area`.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let width = area.width.min(76);
    let height = area.height.min(PARAMETERS.len() as u16 + 7);
    let popup = Rect {
        x: area.x + (area.width - width) / 2,
        y: area.y + (area.height - height) / 2,
        width,
        height,
    };
    let mut lines = Vec::new();
    for (i, p) in PARAMETERS.iter().enumerate() {
        let current = app.status.map_or(f64::NAN, |s| p.current(&s));
        let selected = i == app.editor.selected;
        let value = if selected {
            let style = if app.editor.problem.is_some() {
                Style::default()
                    .fg(Color::Red)
                    .add_modifier(Modifier::REVERSED | Modifier::BOLD)
            } else {
                Style::default().add_modifier(Modifier::REVERSED)
            };
            let mark = if app.editor.problem.is_some() {
                " ✗"
            } else {
                ""
            };
            Span::styled(format!("{}▏{mark}", app.editor.input), style)
        } else {
            Span::raw(if current.is_finite() && current.abs() < 1e300 {
                format::short(current)
            } else {
                "—".to_string()
            })
        };
        let marker = if selected { "▸ " } else { "  " };
        let style = if selected {
            Style::default().add_modifier(Modifier::BOLD)
        } else {
            Style::default()
        };
        lines.push(Line::from(vec![
            Span::styled(
                format!("{marker}{:<40}", format!("{} ({})", p.label, p.unit())),
                style,
            ),
            value,
        ]));
    }
    lines.push(Line::from(""));
    let p = PARAMETERS[app.editor.selected];
    lines.push(Line::from(format!(
        " allowed: {}",
        p.setting.allowed(run_now(app.status.as_ref()))
    )));
    if let Some(problem) = &app.editor.problem {
        lines.push(Line::from(Span::styled(
            format!(" ✗ {problem}"),
            Style::default().fg(Color::Red),
        )));
    } else if let Some((m, bad)) = &app.editor.message {
        let style = if *bad {
            Style::default()
                .fg(Color::Yellow)
                .add_modifier(Modifier::BOLD)
        } else {
            Style::default().fg(Color::Green)
        };
        lines.push(Line::from(Span::styled(format!(" {m}"), style)));
    }
    let block = Block::bordered()
        .title(" edit parameters ")
        .title_bottom(" ↑/↓ choose · type a value · Enter send · Esc close ");
    f.render_widget(Clear, popup);
    f.render_widget(
        Paragraph::new(lines)
            .block(block)
            .wrap(Wrap { trim: false }),
        popup,
    );
}
