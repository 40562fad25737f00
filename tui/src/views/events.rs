//! The event log: the newest lines that fit, wrapped at the pane's width (nothing is cut off),
//! warnings highlighted; `L` shows the whole log over the screen with the daemon's files in
//! full, scrolled with PgUp/PgDn.

use crate::app::{App, LogLine};
use lsc_shared::format;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Clear, Paragraph};

/// Columns of the time in front of each line (` 12.3 s  `).
const TIME_COLUMNS: usize = 10;

/// `text` broken into rows of at most `width` characters, at spaces where it can be (a long
/// path is broken where it must).
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(1);
    let mut rows = Vec::new();
    let mut row = String::new();
    let mut row_len = 0;
    for word in text.split(' ') {
        let mut word: Vec<char> = word.chars().collect();
        let space = usize::from(row_len > 0);
        if row_len + space + word.len() <= width {
            if space == 1 {
                row.push(' ');
            }
            row.extend(word.iter());
            row_len += space + word.len();
            continue;
        }
        if row_len > 0 {
            rows.push(std::mem::take(&mut row));
        }
        while word.len() > width {
            rows.push(word.drain(..width).collect());
        }
        row_len = word.len();
        row = word.into_iter().collect();
    }
    if row_len > 0 || rows.is_empty() {
        rows.push(row);
    }
    rows
}

/// The rows of one log line at `width` columns: the time, then the text wrapped and indented.
fn rows_of(l: &LogLine, width: usize) -> Vec<Line<'static>> {
    let when = if l.sim_time_s.is_nan() {
        "      ·".to_string()
    } else {
        format!(
            "{:>7}",
            format!("{} s", format::significant(l.sim_time_s, 3))
        )
    };
    let style = if l.warning {
        Style::default()
            .fg(Color::Yellow)
            .add_modifier(Modifier::BOLD)
    } else {
        Style::default()
    };
    wrap(&l.text, width.saturating_sub(TIME_COLUMNS))
        .into_iter()
        .enumerate()
        .map(|(i, text)| {
            let lead = if i == 0 {
                format!(" {when}  ")
            } else {
                " ".repeat(TIME_COLUMNS)
            };
            Line::from(format!("{lead}{text}")).style(style)
        })
        .collect()
}

/// The last `rows` rows of the log at `width` columns, `scroll` rows up from the newest.
pub fn lines(app: &App, rows: usize, width: usize, scroll: usize) -> Vec<Line<'static>> {
    numbered_rows(app, rows, width, scroll)
        .into_iter()
        .map(|(_, line)| line)
        .collect()
}

/// [`lines`], each row with the index in the log of the line it belongs to.
fn numbered_rows(
    app: &App,
    rows: usize,
    width: usize,
    scroll: usize,
) -> Vec<(usize, Line<'static>)> {
    let mut out: Vec<(usize, Line<'static>)> = Vec::new();
    // From the newest back, only as far as needed.
    for (i, l) in app.log.iter().enumerate().rev() {
        let mut r: Vec<(usize, Line<'static>)> =
            rows_of(l, width).into_iter().map(|row| (i, row)).collect();
        r.extend(out);
        out = r;
        if out.len() >= rows + scroll {
            break;
        }
    }
    let scroll = scroll.min(out.len().saturating_sub(rows));
    let end = out.len() - scroll;
    let start = end.saturating_sub(rows);
    out[start..end].to_vec()
}

/// The daemon's files in full (from its status), for the log overlay.
fn files(app: &App) -> Vec<String> {
    let Some(s) = app.status else {
        return Vec::new();
    };
    [
        ("log", s.log_path.as_str()),
        ("recording", s.recording_path.as_str()),
        ("checkpoint", s.checkpoint_path.as_str()),
    ]
    .into_iter()
    .filter(|(_, p)| !p.is_empty())
    .map(|(what, p)| format!("{what}: {p}"))
    .collect()
}

/// The whole log over the screen (newest at the bottom), with the daemon's files in full;
/// scrolled up by the app's `log_scroll`.
pub fn draw_overlay(f: &mut Frame, app: &App, area: Rect) {
    let width = usize::from(area.width.saturating_sub(2));
    let mut head: Vec<Line<'static>> = Vec::new();
    for file in files(app) {
        head.extend(
            wrap(&file, width.saturating_sub(1))
                .into_iter()
                .map(|r| Line::from(format!(" {r}")).style(Style::default().fg(Color::Cyan))),
        );
    }
    let inner_rows = usize::from(area.height.saturating_sub(2));
    let rows = inner_rows.saturating_sub(head.len());
    let scroll = app.log_scroll;
    let body = numbered_rows(app, rows, width, scroll);
    // Which lines of the log are in view: a line may wrap over several rows, and the files
    // above take rows too, so a count of rows would not be one of lines.
    let shown = match (body.first(), body.last()) {
        (Some((first, _)), Some((last, _))) if first == last => {
            format!("line {} of {}", first + 1, app.log.len())
        }
        (Some((first, _)), Some((last, _))) => {
            format!("lines {}–{} of {}", first + 1, last + 1, app.log.len())
        }
        _ => "no lines yet".to_string(),
    };
    let block = Block::bordered().title(format!(
        " event log · {shown}{} · PgUp/PgDn scroll · any other key closes ",
        if scroll > 0 {
            format!(" · {scroll} rows up")
        } else {
            String::new()
        }
    ));
    let body: Vec<Line<'static>> = body.into_iter().map(|(_, line)| line).collect();
    head.extend(body);
    f.render_widget(Clear, area);
    f.render_widget(Paragraph::new(head).block(block), area);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_keeps_every_character() {
        let text = "checkpoint (periodic) at step 1200: /home/researcher/.local/state/lsc/demo-20261217-045100.checkpoint.json";
        let rows = wrap(text, 30);
        assert!(rows.iter().all(|r| r.chars().count() <= 30), "{rows:?}");
        assert_eq!(rows.join(" ").replace(' ', ""), text.replace(' ', ""));
        assert_eq!(wrap("", 10), vec![String::new()]);
        assert_eq!(wrap("a b", 10), vec!["a b".to_string()]);
    }
}
