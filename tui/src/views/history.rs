//! The run at a glance: sparklines (ratatui's own widget) of kinetic energy, steps per second and
//! the band's θx, φ and μ over the whole run, each with its value now; the band's sparklines
//! have their standard error's beneath when there is room, so convergence is visible.

use crate::app::App;
use crate::history::Series;
use lsc_shared::format;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Sparkline};

/// Rows of the history strip for a terminal `height` rows high.
pub fn rows(height: u16) -> u16 {
    if height >= 40 { 5 } else { 2 }
}

/// `values` resampled to `width` columns (evenly over the run) and scaled to 0..=100 between
/// their finite minimum and maximum; `None` where a value is not finite.
pub fn bars(values: &[f64], width: usize) -> Vec<Option<u64>> {
    if values.is_empty() || width == 0 {
        return Vec::new();
    }
    let picked: Vec<f64> = if values.len() <= width {
        values.to_vec()
    } else {
        (0..width)
            .map(|i| values[i * (values.len() - 1) / (width - 1).max(1)])
            .collect()
    };
    let finite = picked.iter().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    picked
        .iter()
        .map(|&v| {
            v.is_finite().then(|| {
                if hi > lo {
                    // At least one eighth so that the lowest point still shows.
                    (12.0 + 88.0 * (v - lo) / (hi - lo)).round() as u64
                } else {
                    50
                }
            })
        })
        .collect()
}

/// One sparkline with its label above: `label` and the value now.
fn column(f: &mut Frame, area: Rect, label: String, values: &[f64], errors: Option<&[f64]>) {
    if area.height == 0 || area.width < 4 {
        return;
    }
    let [head, body] = Layout::vertical([Constraint::Length(1), Constraint::Min(0)]).areas(area);
    f.render_widget(
        Paragraph::new(Line::from(Span::styled(
            label,
            Style::default().add_modifier(Modifier::BOLD),
        ))),
        head,
    );
    let width = usize::from(body.width.saturating_sub(1));
    let (value_area, error_area) = match errors {
        Some(_) if body.height >= 3 => {
            let [v, e] = Layout::vertical([Constraint::Min(1), Constraint::Length(1)]).areas(body);
            (v, Some(e))
        }
        _ => (body, None),
    };
    f.render_widget(
        Sparkline::default()
            .data(bars(values, width))
            .max(100)
            .absent_value_symbol(" ")
            .style(Style::default().fg(Color::Cyan)),
        value_area,
    );
    if let (Some(area), Some(errors)) = (error_area, errors) {
        f.render_widget(
            Sparkline::default()
                .data(bars(errors, width))
                .max(100)
                .absent_value_symbol(" ")
                .style(Style::default().fg(Color::DarkGray)),
            area,
        );
    }
}

/// Draw the history strip into `area`.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    if area.height == 0 {
        return;
    }
    let h = &app.history;
    if h.is_empty() {
        f.render_widget(
            Paragraph::new(" history: the sparklines fill as the run steps"),
            area,
        );
        return;
    }
    let now = |s: Series| h.series(s).last().copied().unwrap_or(f64::NAN);
    let e = |v: Series, err: Series| format::with_error(now(v), now(err), 3).replace(" ± ", "±");
    let columns = Layout::horizontal([Constraint::Ratio(1, 5); 5]).split(area);
    let wide = area.width >= 120;
    let ke = h.series(Series::KineticEnergy);
    column(
        f,
        columns[0],
        format!(
            " KE {} J",
            format::significant(now(Series::KineticEnergy), 2)
        ),
        &ke,
        None,
    );
    column(
        f,
        columns[1],
        format!(" {} st/s", format::rate(now(Series::StepsPerSecond))),
        &h.series(Series::StepsPerSecond),
        None,
    );
    let band = [
        ("θx", Series::ThetaXBand, Series::ThetaXBandError),
        (
            "φ",
            Series::PackingFractionBand,
            Series::PackingFractionBandError,
        ),
        ("μ", Series::FrictionBand, Series::FrictionBandError),
    ];
    for (i, (name, v, err)) in band.into_iter().enumerate() {
        let errors = h.series(err);
        let label = if wide {
            format!(" {name} band {} (SE below)", e(v, err))
        } else {
            format!(" {name} {}", e(v, err))
        };
        column(f, columns[2 + i], label, &h.series(v), Some(&errors));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_span_the_run_and_leave_gaps_for_missing_values() {
        let v: Vec<f64> = (0..1000).map(f64::from).collect();
        let b = bars(&v, 10);
        assert_eq!(b.len(), 10);
        assert_eq!((b[0], b[9]), (Some(12), Some(100)));
        let b = bars(&[1.0, f64::NAN, 3.0], 10);
        assert_eq!(b, vec![Some(12), None, Some(100)]);
        assert_eq!(bars(&[2.0, 2.0], 5), vec![Some(50), Some(50)]);
        assert!(bars(&[], 5).is_empty());
    }
}
