//! Profiles along y: θx(y), φ(y) and v_x(y) at a chosen height, the surface height h(y) with the
//! depression over the band.

use super::heatmap::{display_unit, range};
use crate::app::Profile;
use lsc_shared::fields::FieldsFrame;
use lsc_shared::format;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Borders, Chart, Dataset, GraphType, Paragraph};

/// Points (y in mm, value in display units) of `profile`, its title and unit.
pub fn points(
    frame: &FieldsFrame,
    profile: Profile,
    row: usize,
) -> (Vec<(f64, f64)>, String, String) {
    let Some(values) = frame.get(profile.field()) else {
        return (Vec::new(), String::new(), String::new());
    };
    let layout = frame.layout();
    let (unit, scale) = display_unit(values.entry.unit);
    let y = frame.y_edges();
    let slice = if profile.at_height() {
        let r = row.min(layout.nz.saturating_sub(1));
        values
            .value
            .get(r * layout.ny..(r + 1) * layout.ny)
            .unwrap_or(&[])
    } else {
        values.value
    };
    let pts = slice
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(i, v)| {
            let yc = 0.5 * (f64::from(y[i]) + f64::from(y[i + 1]));
            (yc * 1e3, f64::from(*v) * scale)
        })
        .collect();
    let label = match profile {
        Profile::ThetaX => "θx(y) · over the height".to_string(),
        Profile::SurfaceHeight => {
            let d = frame
                .get("surface_depression_band")
                .and_then(|v| v.value.first().copied())
                .map_or(f64::NAN, |v| f64::from(v) * 1e3);
            format!("surface h(y) · depression {} mm", format::significant(d, 2))
        }
        p => {
            let z = frame.z_edges();
            let r = row.min(layout.nz.saturating_sub(1));
            let edge = |i: usize| z.get(i).map_or(f64::NAN, |&v| f64::from(v));
            let zc = 0.5 * (edge(r) + edge(r + 1)) * 1e3;
            let name = if p == Profile::PackingFraction {
                "φ(y)"
            } else {
                "v_x(y)"
            };
            format!("{name} at z = {} mm (↑/↓)", format::significant(zc, 3))
        }
    };
    (pts, label, unit.to_string())
}

/// True when row `row` of cells starts at or above the highest point of the surface (no grain
/// there, so a profile at that height has no values).
fn above_surface(frame: &FieldsFrame, row: usize) -> bool {
    let z = frame.z_edges();
    let Some(bottom) = z.get(row.min(z.len().saturating_sub(2))) else {
        return false;
    };
    frame
        .get("surface_height")
        .and_then(|h| range(h.value))
        .is_some_and(|(_, top)| f64::from(*bottom) >= top)
}

/// Draw `profile` of `frame` into `area`.
pub fn draw(f: &mut Frame, area: Rect, frame: Option<&FieldsFrame>, profile: Profile, row: usize) {
    // The title on the top border only: at 80×24 the plot keeps five rows of eight.
    let block = Block::new().borders(Borders::TOP);
    let Some(frame) = frame else {
        f.render_widget(
            Paragraph::new(super::NO_FIELDS)
                .wrap(ratatui::widgets::Wrap { trim: true })
                .block(block.title(" profile ")),
            area,
        );
        return;
    };
    let (pts, label, unit) = points(frame, profile, row);
    let block = block.title(Line::from(format!(" {label} ")));
    let y = frame.y_edges();
    let (ya, yb) = (
        f64::from(y.first().copied().unwrap_or(0.0)) * 1e3,
        f64::from(y.last().copied().unwrap_or(1.0)) * 1e3,
    );
    let ys: Vec<f32> = pts.iter().map(|p| p.1 as f32).collect();
    let Some((lo, hi)) = range(&ys) else {
        let text = if profile.at_height() && above_surface(frame, row) {
            "above the surface: ↓ lowers it"
        } else {
            "no values yet"
        };
        f.render_widget(Paragraph::new(text).block(block), area);
        return;
    };
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-9)
    };
    let (lo, hi) = (lo - pad, hi + pad);
    let data = Dataset::default()
        .marker(Marker::Braille)
        .graph_type(GraphType::Line)
        .style(Style::default().fg(Color::Cyan))
        .data(&pts);
    let chart = Chart::new(vec![data])
        .block(block)
        .x_axis(Axis::default().bounds([ya, yb]).labels([
            format::significant(ya, 3),
            "y mm".into(),
            format::significant(yb, 3),
        ]))
        .y_axis(Axis::default().bounds([lo, hi]).labels([
            format::significant(lo, 3),
            format!("{} {unit}", format::significant(hi, 3)),
        ]));
    f.render_widget(chart, area);
}
