//! The run at a glance: sparklines (ratatui's own widget) of kinetic energy, steps per second and
//! the band's θx, φ and μ over the whole run, each with its value now and its scale (lowest and
//! highest shown); the band's sparklines have their standard error's beneath when there is room,
//! on a log scale, so convergence is visible.

use crate::app::App;
use crate::history::Series;
use lsc_shared::format;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Sparkline};

/// Rows of the history strip for a terminal `height` rows high: the labels, the sparklines and
/// their scales (at 40 rows and more also the standard errors' sparklines with theirs).
pub fn rows(height: u16) -> u16 {
    if height >= 40 { 6 } else { 3 }
}

/// `values` resampled to `width` columns (evenly over the run) and scaled to 0..=100 between
/// their finite minimum and maximum (of their logarithms when `log`: a standard error falls
/// over decades as the window grows); `None` where a value is not finite (or not positive on a
/// log scale). With the range the bars span, for the sparkline's scale.
pub fn bars(values: &[f64], width: usize, log: bool) -> (Vec<Option<u64>>, Option<(f64, f64)>) {
    if values.is_empty() || width == 0 {
        return (Vec::new(), None);
    }
    let picked: Vec<f64> = if values.len() <= width {
        values.to_vec()
    } else {
        (0..width)
            .map(|i| values[i * (values.len() - 1) / (width - 1).max(1)])
            .collect()
    };
    let shown = |v: f64| v.is_finite() && (!log || v > 0.0);
    let axis = |v: f64| if log { v.log10() } else { v };
    let finite = picked.iter().copied().filter(|&v| shown(v));
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (a, b) = (axis(lo), axis(hi));
    let heights = picked
        .iter()
        .map(|&v| {
            shown(v).then(|| {
                if b > a {
                    // At least one eighth so that the lowest point still shows.
                    (12.0 + 88.0 * (axis(v) - a) / (b - a)).round() as u64
                } else {
                    50
                }
            })
        })
        .collect();
    (heights, lo.is_finite().then_some((lo, hi)))
}

/// The scale of a sparkline: `↓lowest ↑highest` of what it shows (`= value` when flat),
/// `prefix` before it and `log` after it on a log scale.
fn scale_text(prefix: &str, range: Option<(f64, f64)>, log: bool) -> String {
    let v = |x: f64| format::significant(x, 2);
    let tag = if log { " log" } else { "" };
    match range {
        Some((lo, hi)) if hi > lo => format!(" {prefix}↓{} ↑{}{tag}", v(lo), v(hi)),
        Some((lo, _)) => format!(" {prefix}= {}", v(lo)),
        None => String::new(),
    }
}

/// One sparkline with its label above and its scale below, and the standard errors' under it
/// when given and there is room (on a log scale, with their scale).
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
    let errors = errors.filter(|_| body.height >= 5);
    let [value_area, value_scale, error_area, error_scale] = match errors {
        Some(_) => Layout::vertical([
            Constraint::Min(1),
            Constraint::Length(1),
            Constraint::Length(1),
            Constraint::Length(1),
        ])
        .areas(body),
        None => Layout::vertical([
            Constraint::Min(1),
            Constraint::Length(1),
            Constraint::Length(0),
            Constraint::Length(0),
        ])
        .areas(body),
    };
    let dim = Style::default().add_modifier(Modifier::DIM);
    let (heights, range) = bars(values, width, false);
    f.render_widget(
        Sparkline::default()
            .data(heights)
            .max(100)
            .absent_value_symbol(" ")
            .style(Style::default().fg(Color::Cyan)),
        value_area,
    );
    f.render_widget(
        Paragraph::new(Line::from(scale_text("", range, false)).style(dim)),
        value_scale,
    );
    if let Some(errors) = errors {
        let (heights, range) = bars(errors, width, true);
        f.render_widget(
            Sparkline::default()
                .data(heights)
                .max(100)
                .absent_value_symbol(" ")
                .style(Style::default().fg(Color::Magenta)),
            error_area,
        );
        f.render_widget(
            Paragraph::new(Line::from(scale_text("SE ", range, true)).style(dim)),
            error_scale,
        );
    }
}

/// Draw the history strip into `area`: kinetic energy, steps per second (from 120 columns; the
/// header has them at every width) and the band's θx, φ and μ, each labelled as the band's.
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
    let wide = area.width >= 120;
    let columns = if wide {
        Layout::horizontal([Constraint::Ratio(1, 5); 5]).split(area)
    } else {
        // At 80 columns: KE 17, each band value 21 (`θx band 0.577±0.018`).
        Layout::horizontal([
            Constraint::Ratio(17, 80),
            Constraint::Ratio(21, 80),
            Constraint::Ratio(21, 80),
            Constraint::Ratio(21, 80),
        ])
        .split(area)
    };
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
    let band_from = if wide {
        column(
            f,
            columns[1],
            format!(" {} st/s", format::rate(now(Series::StepsPerSecond))),
            &h.series(Series::StepsPerSecond),
            None,
        );
        2
    } else {
        1
    };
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
            format!(" {name} band {}", e(v, err))
        };
        column(
            f,
            columns[band_from + i],
            label,
            &h.series(v),
            Some(&errors),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_span_the_run_and_leave_gaps_for_missing_values() {
        let v: Vec<f64> = (0..1000).map(f64::from).collect();
        let (b, range) = bars(&v, 10, false);
        assert_eq!(b.len(), 10);
        assert_eq!((b[0], b[9]), (Some(12), Some(100)));
        assert_eq!(range, Some((0.0, 999.0)));
        let (b, _) = bars(&[1.0, f64::NAN, 3.0], 10, false);
        assert_eq!(b, vec![Some(12), None, Some(100)]);
        assert_eq!(bars(&[2.0, 2.0], 5, false).0, vec![Some(50), Some(50)]);
        assert!(bars(&[], 5, false).0.is_empty());
    }

    #[test]
    fn a_log_scale_spreads_a_decaying_error_over_the_bar() {
        // 1/√n from 1 to 0.01: linearly, all but the first point sit on the bottom.
        let v: Vec<f64> = (1..=10_000).map(|n| 1.0 / f64::from(n).sqrt()).collect();
        let (linear, _) = bars(&v, 20, false);
        let (log, range) = bars(&v, 20, true);
        let second = |b: &[Option<u64>]| b[1].unwrap_or(0);
        assert!(second(&linear) < 20, "{linear:?}");
        assert!(second(&log) > 35, "{log:?}");
        assert_eq!(range, Some((0.01, 1.0)));
        assert_eq!(bars(&[0.0, -1.0], 5, true), (vec![None, None], None));
    }
}
