//! Scatter panels with error bars, fit and guide lines and optional log10 axes, several to a
//! document (the report's figures 3, 5, 6 and 7), and the binning of local values into points.

use super::draw_error;
use super::ticks::{TickedAxis, log_tick_label, log_ticks};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// A marker shape: one per layout, so runs of one AR in the two layouts stay apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Overlapping subspheres.
    Circle,
    /// Touching subspheres.
    Triangle,
    /// Spheres.
    Square,
}

/// One plotted point with its error bars (NaN or 0: none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotPoint {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Standard error of y.
    pub y_error: f64,
}

/// A set of points of one run or series.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSeries {
    /// Legend text.
    pub label: String,
    /// Colour (r, g, b).
    pub colour: (u8, u8, u8),
    /// Marker.
    pub marker: Marker,
    /// Points, drawn in order.
    pub points: Vec<PlotPoint>,
    /// Join the points by a line.
    pub connect: bool,
}

/// A fit or guide line.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotLine {
    /// Legend text (empty: none).
    pub label: String,
    /// Colour.
    pub colour: (u8, u8, u8),
    /// Dashed rather than solid.
    pub dashed: bool,
    /// The line's points.
    pub points: Vec<(f64, f64)>,
}

/// One chart of a figure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// Abscissa label with unit.
    pub x_label: String,
    /// Ordinate label with unit.
    pub y_label: String,
    /// Logarithmic abscissa.
    pub log_x: bool,
    /// Logarithmic ordinate.
    pub log_y: bool,
    /// Point sets.
    pub series: Vec<PlotSeries>,
    /// Lines.
    pub lines: Vec<PlotLine>,
}

/// A value on an axis: log10 of it on a log axis (None when not positive).
fn axis_value(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

/// Padded [low, high] of `values`, [0, 1] when empty.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        low = low.min(v);
        high = high.max(v);
    }
    if !low.is_finite() {
        return (0.0, 1.0);
    }
    let span = if high > low {
        high - low
    } else {
        low.abs().max(1e-12)
    };
    (low - 0.06 * span, high + 0.06 * span)
}

/// The panels as one SVG document, `columns` charts per row, each `panel_size` pixels.
pub fn panels_svg(
    panels: &[Panel],
    columns: usize,
    panel_size: (u32, u32),
) -> Result<String, String> {
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(
            &mut svg,
            (panel_size.0 * columns as u32, panel_size.1 * rows as u32),
        )
        .into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let areas = root.split_evenly((rows, columns));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (lx, ly) = (panel.log_x, panel.log_y);
    let xs = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.x))
        .chain(
            panel
                .lines
                .iter()
                .flat_map(|l| l.points.iter().map(|p| p.0)),
        )
        .filter_map(|v| axis_value(v, lx));
    let ys = panel
        .series
        .iter()
        .flat_map(|s| {
            s.points.iter().flat_map(|p| {
                let e = if p.y_error.is_finite() {
                    p.y_error
                } else {
                    0.0
                };
                [p.y, p.y - e, p.y + e]
            })
        })
        .chain(
            panel
                .lines
                .iter()
                .flat_map(|l| l.points.iter().map(|p| p.1)),
        )
        .filter_map(|v| axis_value(v, ly));
    let (x0, x1) = padded_range(xs);
    let (y0, y1) = padded_range(ys);
    // Headroom for the legend in the upper right, so it does not hide the data.
    let entries = panel.series.len() + panel.lines.iter().filter(|l| !l.label.is_empty()).count();
    let y1 = y1 + (y1 - y0) * (0.06 * entries as f64).min(0.45);
    // Ticks: plotters' own on a linear axis; decades (and 2, 5 times them when few show) on a
    // log axis, whose coordinates are the log10 of the values.
    let ticks = |low: f64, high: f64, log: bool| -> Vec<f64> {
        if log {
            log_ticks(10f64.powf(low), 10f64.powf(high))
                .into_iter()
                .map(f64::log10)
                .collect()
        } else {
            RangedCoordf64::from(low..high).key_points(6)
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(
            TickedAxis::new(x0..x1, ticks(x0, x1, lx)),
            TickedAxis::new(y0..y1, ticks(y0, y1, ly)),
        )
        .map_err(draw_error)?;
    let (x_span, y_span) = (x1 - x0, y1 - y0);
    let x_format = move |v: &f64| tick_label(*v, lx, x_span);
    let y_format = move |v: &f64| tick_label(*v, ly, y_span);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .max_light_lines(0)
        .draw()
        .map_err(draw_error)?;
    let mut labelled = false;
    for line in &panel.lines {
        let points: Vec<(f64, f64)> = line
            .points
            .iter()
            .filter_map(|&(x, y)| Some((axis_value(x, lx)?, axis_value(y, ly)?)))
            .collect();
        if points.len() < 2 {
            continue;
        }
        let (r, g, b) = line.colour;
        let style = RGBColor(r, g, b).stroke_width(2);
        let anno = if line.dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 8, 5, style))
                .map_err(draw_error)?
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(draw_error)?
        };
        if !line.label.is_empty() {
            labelled = true;
            let dashed = line.dashed;
            anno.label(line.label.as_str()).legend(move |(x, y)| {
                let style = RGBColor(r, g, b).stroke_width(2);
                let second = if dashed { (11, 18) } else { (0, 18) };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (7, 0)], style)
                    + PathElement::new(vec![(second.0, 0), (second.1, 0)], style)
            });
        }
    }
    for s in &panel.series {
        let points: Vec<ChartPoint> = s
            .points
            .iter()
            .filter_map(|p| {
                let x = axis_value(p.x, lx)?;
                let y = axis_value(p.y, ly)?;
                let bar = (p.y_error.is_finite() && p.y_error > 0.0).then(|| {
                    let low = axis_value(p.y - p.y_error, ly).unwrap_or(y0);
                    let high = axis_value(p.y + p.y_error, ly).unwrap_or(y);
                    (low, high)
                });
                Some((x, y, bar))
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        let (r, g, b) = s.colour;
        let colour = RGBColor(r, g, b);
        if s.connect && points.len() > 1 {
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|p| (p.0, p.1)),
                    colour.mix(0.6).stroke_width(1),
                ))
                .map_err(draw_error)?;
        }
        let cap = 0.008 * (x1 - x0);
        for &(x, _, bar) in &points {
            if let Some((low, high)) = bar {
                chart
                    // One polyline per bar: lower cap, stem, upper cap.
                    .draw_series([PathElement::new(
                        vec![
                            (x - cap, low),
                            (x + cap, low),
                            (x, low),
                            (x, high),
                            (x - cap, high),
                            (x + cap, high),
                        ],
                        colour.stroke_width(1),
                    )])
                    .map_err(draw_error)?;
            }
        }
        let marker = s.marker;
        let anno = chart
            .draw_series(
                points
                    .iter()
                    .map(move |&(x, y, _)| marker_element((x, y), marker, colour)),
            )
            .map_err(draw_error)?;
        labelled = true;
        anno.label(s.label.as_str())
            .legend(move |(x, y)| marker_element((x + 9, y), marker, colour));
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(draw_error)?;
    }
    Ok(())
}

/// A point in chart coordinates with its error bar's ends, if any.
type ChartPoint = (f64, f64, Option<(f64, f64)>);

/// The marker of `shape` at `at`.
fn marker_element<DB: DrawingBackend, C: Clone + 'static>(
    at: C,
    shape: Marker,
    colour: RGBColor,
) -> DynElement<'static, DB, C> {
    match shape {
        Marker::Circle => Circle::new(at, 4, colour.filled()).into_dyn(),
        Marker::Triangle => TriangleMarker::new(at, 5, colour.filled()).into_dyn(),
        Marker::Square => Cross::new(at, 4, colour.stroke_width(2)).into_dyn(),
    }
}

/// A tick label: the value, or on a log axis (whose coordinate `v` is log10 of the value) the
/// value as [`log_tick_label`] writes it; on a linear axis a value within rounding of zero
/// (relative to the axis `span`) is 0.
fn tick_label(v: f64, log: bool, span: f64) -> String {
    if log {
        return log_tick_label(10f64.powf(v));
    }
    if v.abs() < 1e-9 * span {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-2..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

/// `(x, y)` points binned along x into at most `bins` groups of about equal count: mean x,
/// mean y and the standard error of the mean of y (NaN for a group of one).
pub fn binned(points: &[(f64, f64)], bins: usize) -> Vec<PlotPoint> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if p.is_empty() || bins == 0 {
        return Vec::new();
    }
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let per_bin = p.len().div_ceil(bins);
    p.chunks(per_bin)
        .map(|chunk| {
            let n = chunk.len() as f64;
            let x = chunk.iter().map(|c| c.0).sum::<f64>() / n;
            let y = chunk.iter().map(|c| c.1).sum::<f64>() / n;
            let y_error = if chunk.len() > 1 {
                (chunk.iter().map(|c| (c.1 - y).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
            } else {
                f64::NAN
            };
            PlotPoint { x, y, y_error }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_log_axes_are_ticked_at_decades() {
        let points = [0.063, 1.0, 31.623, 316.228]
            .iter()
            .map(|&y| PlotPoint {
                x: y,
                y,
                y_error: f64::NAN,
            })
            .collect();
        let panel = Panel {
            log_x: true,
            log_y: true,
            series: vec![PlotSeries {
                label: "AR 3 touching".into(),
                colour: (0, 0, 0),
                marker: Marker::Triangle,
                points,
                connect: false,
            }],
            ..Panel::default()
        };
        let svg = panels_svg(&[panel], 1, (600, 400)).unwrap_or_else(|e| panic!("{e}"));
        // plotters writes each text on the line after its <text> tag.
        let lines: Vec<&str> = svg.lines().map(str::trim).collect();
        for tick in ["0.1", "1", "10", "10²"] {
            assert!(lines.contains(&tick), "no tick {tick}");
        }
        for bad in ["316.228", "31.623", "0.063"] {
            assert!(!svg.contains(bad), "tick {bad}");
        }
    }

    #[test]
    fn report_binning_means_and_errors() {
        let points: Vec<(f64, f64)> = (0..6).map(|k| (k as f64, 2.0 * k as f64)).collect();
        let bins = binned(&points, 3);
        assert_eq!(bins.len(), 3);
        assert!((bins[0].x - 0.5).abs() < 1e-12 && (bins[0].y - 1.0).abs() < 1e-12);
        // Two values 0 and 2: s = √2, SE = s/√2 = 1.
        assert!((bins[0].y_error - 1.0).abs() < 1e-12);
        assert!(binned(&[(f64::NAN, 1.0)], 3).is_empty());
    }
}
