//! The report's SVG figures (the paper's figures 3–7) drawn with `plotters`: scatter panels with
//! error bars, fit and guide lines, optional log10 axes, and φ heat maps with a colour bar.
//!
//! Local values are those of the band cells ([`RunResult::band_cells`]); to keep the figures
//! readable and small they are binned along the abscissa into groups of about equal count, each
//! drawn as the mean with the standard error of the mean of its cells.

use super::findings::{LAYOUTS, band_viscosity_points, series};
use super::input::RunResult;
use crate::stats::{Estimate, weighted_line_fit};
use crate::verify::plot::LINE_COLOURS;
use lsc_shared::scene::Layout;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Bins of the local (per-cell) values per run.
pub const LOCAL_BINS: usize = 6;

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

fn draw_error(e: impl std::fmt::Display) -> String {
    format!("cannot draw the figure: {e}")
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
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_error)?;
    let (x_span, y_span) = (x1 - x0, y1 - y0);
    let x_format = move |v: &f64| tick_label(*v, lx, x_span);
    let y_format = move |v: &f64| tick_label(*v, ly, y_span);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(6)
        .y_labels(6)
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

/// A tick label: the value, or 10^value on a log axis; on a linear axis a value within rounding
/// of zero (relative to the axis `span`) is 0.
fn tick_label(v: f64, log: bool, span: f64) -> String {
    if !log && v.abs() < 1e-9 * span {
        return "0".to_string();
    }
    let v = if log { 10f64.powf(v) } else { v };
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

/// The colour and marker of each run: colour by aspect ratio, marker by layout.
pub struct Palette {
    aspect_ratios: Vec<f64>,
}

impl Palette {
    /// A palette over the aspect ratios of `runs`.
    pub fn new(runs: &[RunResult]) -> Self {
        let mut aspect_ratios: Vec<f64> = runs.iter().map(|r| r.grain.aspect_ratio).collect();
        aspect_ratios.sort_by(f64::total_cmp);
        aspect_ratios.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        Self { aspect_ratios }
    }

    /// Colour of aspect ratio `ar`.
    pub fn colour(&self, ar: f64) -> (u8, u8, u8) {
        let k = self
            .aspect_ratios
            .iter()
            .position(|a| (a - ar).abs() < 1e-6)
            .unwrap_or(0);
        LINE_COLOURS[k % LINE_COLOURS.len()]
    }

    /// Colour of a layout series in the plots against AR.
    pub fn layout_colour(layout: Layout) -> (u8, u8, u8) {
        match layout {
            Layout::Overlapping => LINE_COLOURS[0],
            Layout::Touching => LINE_COLOURS[3],
        }
    }

    /// Marker of a run.
    pub fn marker(run: &RunResult) -> Marker {
        match run.grain.layout {
            Some(Layout::Overlapping) => Marker::Circle,
            Some(Layout::Touching) => Marker::Triangle,
            None => Marker::Square,
        }
    }

    /// Marker of a layout series.
    pub fn layout_marker(layout: Layout) -> Marker {
        match layout {
            Layout::Overlapping => Marker::Circle,
            Layout::Touching => Marker::Triangle,
        }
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

/// `(x, y)` of two cell fields over the band cells of `run`.
fn band_pairs(run: &RunResult, x: &str, y: &dyn Fn(usize) -> f64) -> Vec<(f64, f64)> {
    let Some(xf) = run.cell(x) else {
        return Vec::new();
    };
    run.band_cells()
        .into_iter()
        .map(|c| (xf.at(c), y(c)))
        .collect()
}

/// The sampled curve a + b/AR over [low, high].
fn saturating_curve(a: f64, b: f64, low: f64, high: f64) -> Vec<(f64, f64)> {
    (0..=40)
        .map(|k| {
            let ar = low + (high - low) * k as f64 / 40.0;
            (ar, a + b / ar)
        })
        .collect()
}

/// A panel of scalar `name` (± SE) against AR for both layouts with a weighted fit
/// a + b/AR per layout (least squares in 1/AR).
fn against_aspect_ratio(runs: &[RunResult], name: &str, title: &str, y_label: &str) -> Panel {
    let mut panel = Panel {
        title: title.to_string(),
        x_label: "aspect ratio AR".to_string(),
        y_label: y_label.to_string(),
        ..Panel::default()
    };
    for layout in LAYOUTS {
        let members = series(runs, layout);
        let points: Vec<(f64, Estimate)> = members
            .iter()
            .filter_map(|r| {
                let s = r.scalar(name)?;
                Some((
                    r.grain.aspect_ratio,
                    Estimate::new(s.value, s.standard_error, f64::INFINITY),
                ))
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        let colour = Palette::layout_colour(layout);
        panel.series.push(PlotSeries {
            label: layout.as_str().to_string(),
            colour,
            marker: Palette::layout_marker(layout),
            points: points
                .iter()
                .map(|(x, e)| PlotPoint {
                    x: *x,
                    y: e.value,
                    y_error: e.standard_error,
                })
                .collect(),
            connect: false,
        });
        let inverse: Vec<(f64, Estimate)> = points.iter().map(|(x, e)| (1.0 / x, *e)).collect();
        if let Some(fit) = weighted_line_fit(&inverse) {
            let low = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
            let high = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
            let (a, b) = (fit.intercept.value, fit.slope.value);
            panel.lines.push(PlotLine {
                label: format!(
                    "{} fit a + b/AR: a = {:.3}, b = {:.3}",
                    layout.as_str(),
                    a,
                    b
                ),
                colour,
                dashed: true,
                points: saturating_curve(a, b, low, high),
            });
        }
    }
    panel
}

/// A series of one run for a local plot.
fn run_series(palette: &Palette, run: &RunResult, points: Vec<PlotPoint>) -> PlotSeries {
    PlotSeries {
        label: run.grain.label(),
        colour: palette.colour(run.grain.aspect_ratio),
        marker: Palette::marker(run),
        points,
        connect: true,
    }
}

/// fig3a: θx(y) per run.
fn theta_profile(runs: &[RunResult], palette: &Palette) -> Panel {
    let mut panel = Panel {
        title: "(3a) alignment angle θx across the cell".to_string(),
        x_label: "y (m)".to_string(),
        y_label: "θx (rad)".to_string(),
        ..Panel::default()
    };
    for run in runs {
        let Some(profile) = run.y_profiles.get("theta_x_profile") else {
            continue;
        };
        let points: Vec<PlotPoint> = run
            .y_centres()
            .into_iter()
            .enumerate()
            .map(|(k, y)| PlotPoint {
                x: y,
                y: profile.at(k),
                y_error: profile.error_at(k),
            })
            .filter(|p| p.y.is_finite())
            .collect();
        if !points.is_empty() {
            panel.series.push(run_series(palette, run, points));
        }
    }
    panel
}

/// fig5: N1, N2, N3 and σxx against τ over the band cells.
fn normal_stresses(runs: &[RunResult], palette: &Palette) -> Vec<Panel> {
    let quantities = [
        ("n1", "(5a) N1 = σxx − σyy", "N1 (Pa)"),
        ("n2", "(5b) N2 = σyy − σzz", "N2 (Pa)"),
        ("n3", "(5c) N3 = σzz − σxx", "N3 (Pa)"),
        ("stress_xx", "(5d) σxx", "σxx (Pa)"),
    ];
    quantities
        .iter()
        .map(|(name, title, y_label)| {
            let mut panel = Panel {
                title: format!("{title} against τ (band cells)"),
                x_label: "shear stress τ (Pa)".to_string(),
                y_label: y_label.to_string(),
                ..Panel::default()
            };
            for run in runs {
                let Some(field) = run.cell(name) else {
                    continue;
                };
                let pairs = band_pairs(run, "shear_stress", &|c| field.at(c));
                let points = binned(&pairs, LOCAL_BINS);
                if !points.is_empty() {
                    panel.series.push(run_series(palette, run, points));
                }
            }
            panel
        })
        .collect()
}

/// fig6a: τ against P over the band cells with τ = μ_band P.
fn shear_against_pressure(runs: &[RunResult], palette: &Palette) -> Panel {
    let mut panel = Panel {
        title: "(6a) shear stress against pressure (band cells)".to_string(),
        x_label: "pressure P (Pa)".to_string(),
        y_label: "shear stress τ (Pa)".to_string(),
        ..Panel::default()
    };
    for run in runs {
        let Some(tau) = run.cell("shear_stress") else {
            continue;
        };
        let pairs = band_pairs(run, "pressure", &|c| tau.at(c));
        let points = binned(&pairs, LOCAL_BINS);
        if points.is_empty() {
            continue;
        }
        let p_max = points.iter().map(|p| p.x).fold(0.0, f64::max);
        if let Some(mu) = run.scalar("friction_coefficient_band") {
            panel.lines.push(PlotLine {
                label: format!(
                    "τ = μ_band P, μ_band = {:.3} ({})",
                    mu.value,
                    run.grain.label()
                ),
                colour: palette.colour(run.grain.aspect_ratio),
                dashed: true,
                points: vec![(0.0, 0.0), (p_max, mu.value * p_max)],
            });
        }
        panel.series.push(run_series(palette, run, points));
    }
    panel
}

/// fig7a (η(I)) or fig7b (η/μ against I with slopes −1 and −2).
fn viscosity(runs: &[RunResult], palette: &Palette, scaled: bool) -> Panel {
    let mut panel = Panel {
        title: if scaled {
            "(7b) scaled viscosity η/μ against I (band cells)".to_string()
        } else {
            "(7a) effective viscosity η(I) (band cells)".to_string()
        },
        x_label: "inertial number I".to_string(),
        y_label: if scaled {
            "η/μ_band (Pa s)".to_string()
        } else {
            "η (Pa s)".to_string()
        },
        log_x: true,
        log_y: true,
        ..Panel::default()
    };
    let mut all: Vec<(f64, f64)> = Vec::new();
    for run in runs {
        let divisor = if scaled {
            match run.scalar("friction_coefficient_band") {
                Some(mu) if mu.value > 0.0 => mu.value,
                _ => continue,
            }
        } else {
            1.0
        };
        // Bin in ln I, so the means are geometric and sit on the log axes.
        let pairs: Vec<(f64, f64)> = band_viscosity_points(run)
            .into_iter()
            .map(|(i, e)| (i.ln(), e / divisor))
            .collect();
        let points: Vec<PlotPoint> = binned(&pairs, LOCAL_BINS)
            .into_iter()
            .map(|p| PlotPoint { x: p.x.exp(), ..p })
            .collect();
        all.extend(points.iter().map(|p| (p.x, p.y)));
        if !points.is_empty() {
            panel.series.push(run_series(palette, run, points));
        }
    }
    if scaled && !all.is_empty() {
        let (ln_x, ln_y): (Vec<f64>, Vec<f64>) = all.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
        let n = ln_x.len() as f64;
        let (cx, cy) = (ln_x.iter().sum::<f64>() / n, ln_y.iter().sum::<f64>() / n);
        let low = ln_x.iter().copied().fold(f64::INFINITY, f64::min);
        let high = ln_x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for (slope, dashed) in [(-1.0, false), (-2.0, true)] {
            panel.lines.push(PlotLine {
                label: format!("slope {slope}"),
                colour: (60, 60, 60),
                dashed,
                points: [low, high]
                    .iter()
                    .map(|&x| (x.exp(), (cy + slope * (x - cx)).exp()))
                    .collect(),
            });
        }
    }
    panel
}

/// The SVG with its opaque filled rectangles (the heat-map cells, one `<rect>` line each as
/// plotters writes them) gathered into one `<path>` per fill colour, placed where the first
/// rectangle of that colour was: a heat map of a few thousand cells shrinks about sixfold.
/// White rectangles (backgrounds) and anything else are left as they are; heat-map cells do not
/// overlap, and moving a cell earlier never puts it above the lines drawn after it.
pub fn compact_rectangles(svg: &str) -> String {
    fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
        let key = format!(" {name}=\"");
        let start = line.find(&key)? + key.len();
        let len = line[start..].find('"')?;
        Some(&line[start..start + len])
    }
    // The placeholder of a colour's path: a line starting with NUL, then the fill.
    let mut paths: std::collections::HashMap<String, String> = std::collections::HashMap::new();
    let mut lines: Vec<String> = Vec::new();
    for line in svg.lines() {
        let trimmed = line.trim_start();
        let cell = trimmed.starts_with("<rect ")
            && trimmed.ends_with("/>")
            && attribute(trimmed, "opacity") == Some("1")
            && attribute(trimmed, "stroke") == Some("none");
        let parsed = cell
            .then(|| {
                let fill = attribute(trimmed, "fill")?;
                let number = |n: &str| attribute(trimmed, n)?.parse::<i64>().ok();
                let (x, y, w, h) = (
                    number("x")?,
                    number("y")?,
                    number("width")?,
                    number("height")?,
                );
                (fill != "#FFFFFF").then(|| (fill.to_string(), format!("M{x} {y}h{w}v{h}h-{w}z")))
            })
            .flatten();
        match parsed {
            Some((fill, d)) => {
                if !paths.contains_key(&fill) {
                    lines.push(format!("\u{0}{fill}"));
                }
                paths.entry(fill).or_default().push_str(&d);
            }
            None => lines.push(line.to_string()),
        }
    }
    let mut out = String::with_capacity(svg.len() / 3);
    for line in lines {
        if let Some(fill) = line.strip_prefix('\u{0}') {
            let d = paths.get(fill).map_or("", |d| d.as_str());
            out.push_str(&format!(
                "<path fill=\"{fill}\" stroke=\"none\" d=\"{d}\"/>\n"
            ));
        } else {
            out.push_str(&line);
            out.push('\n');
        }
    }
    out
}

/// True for at least two finite, increasing cell edges.
fn edges_usable(edges: &[f64]) -> bool {
    edges.len() >= 2 && edges.iter().all(|e| e.is_finite()) && edges.windows(2).all(|w| w[0] < w[1])
}

/// One heat map of fig4.
struct HeatPanel<'a> {
    run: &'a RunResult,
}

/// Viridis-like colour ramp at t ∈ [0, 1].
fn ramp(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |u: f64, v: f64| (u + f * (v - u)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Colour levels of the heat maps (adjacent cells of one level are merged into one rectangle,
/// which keeps the SVG small).
const HEAT_LEVELS: usize = 16;

/// fig4: φ over y–z per run, band edges dashed, one colour bar.
fn packing_maps(runs: &[RunResult]) -> Result<String, String> {
    let panels: Vec<HeatPanel> = runs
        .iter()
        .filter(|r| {
            r.cell("packing_fraction").is_some()
                && edges_usable(&r.y_edges)
                && edges_usable(&r.z_edges)
        })
        .map(|run| HeatPanel { run })
        .collect();
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &panels {
        if let Some(phi) = p.run.cell("packing_fraction") {
            for &v in phi.value.iter().filter(|v| v.is_finite()) {
                low = low.min(v);
                high = high.max(v);
            }
        }
    }
    if low.is_nan() || high.is_nan() || low >= high {
        low = 0.0;
        high = 0.7;
    }
    let columns = panels.len().clamp(1, 4);
    let rows = panels.len().div_ceil(columns).max(1);
    let (width, height) = (360u32, 420u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(
            &mut svg,
            (width * columns as u32 + 110, height * rows as u32),
        )
        .into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let (maps, bar) = root.split_horizontally(width * columns as u32);
        let areas = maps.split_evenly((rows, columns));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_heat_panel(panel.run, area, low, high)?;
        }
        // The colour bar.
        let mut chart = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(60)
            .margin_right(10)
            .y_label_area_size(55)
            .caption("φ", ("sans-serif", 18))
            .build_cartesian_2d(0.0..1.0, low..high)
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .y_labels(8)
            .label_style(("sans-serif", 13))
            .max_light_lines(0)
            .draw()
            .map_err(draw_error)?;
        let step = (high - low) / HEAT_LEVELS as f64;
        chart
            .draw_series((0..HEAT_LEVELS).map(|k| {
                let v0 = low + step * k as f64;
                Rectangle::new(
                    [(0.0, v0), (1.0, v0 + step)],
                    ramp((k as f64 + 0.5) / HEAT_LEVELS as f64).filled(),
                )
            }))
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

fn draw_heat_panel<DB: DrawingBackend>(
    run: &RunResult,
    area: &DrawingArea<DB, plotters::coord::Shift>,
    low: f64,
    high: f64,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (ny, nz) = (run.ny(), run.nz());
    let (ye, ze) = (&run.y_edges, &run.z_edges);
    let Some(phi) = run.cell("packing_fraction") else {
        return Ok(());
    };
    // Up to a little above the highest row holding material (the grid reaches the box top).
    let top_row = (0..nz)
        .rev()
        .find(|&iz| (0..ny).any(|iy| phi.at(iz * ny + iy) >= 0.05))
        .map_or(nz, |iz| (iz + 1 + nz / 20 + 1).min(nz));
    let mut chart = ChartBuilder::on(area)
        .caption(format!("(4) φ, {}", run.grain.label()), ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(ye[0]..ye[ny], ze[0]..ze[top_row])
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc("y (m)")
        .y_desc("z (m)")
        .x_labels(4)
        .y_labels(8)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .max_light_lines(0)
        .draw()
        .map_err(draw_error)?;
    let level = |v: f64| -> Option<usize> {
        v.is_finite().then(|| {
            (((v - low) / (high - low) * HEAT_LEVELS as f64) as usize).min(HEAT_LEVELS - 1)
        })
    };
    // Runs of one level along y, merged with identical runs of the rows above: few rectangles.
    let mut rectangles = Vec::new();
    let mut open: Vec<(usize, usize, usize, usize)> = Vec::new(); // (iy, end, level, iz start)
    for iz in 0..=top_row {
        let mut row = Vec::new();
        let mut iy = 0;
        while iz < top_row && iy < ny {
            let current = level(phi.at(iz * ny + iy));
            let mut end = iy + 1;
            while end < ny && level(phi.at(iz * ny + end)) == current {
                end += 1;
            }
            if let Some(k) = current {
                row.push((iy, end, k));
            }
            iy = end;
        }
        let mut still_open = Vec::new();
        for &(iy, end, k, z_start) in &open {
            if row.contains(&(iy, end, k)) {
                still_open.push((iy, end, k, z_start));
            } else {
                rectangles.push(Rectangle::new(
                    [(ye[iy], ze[z_start]), (ye[end], ze[iz])],
                    ramp((k as f64 + 0.5) / HEAT_LEVELS as f64).filled(),
                ));
            }
        }
        for &(iy, end, k) in &row {
            if !still_open.iter().any(|o| (o.0, o.1, o.2) == (iy, end, k)) {
                still_open.push((iy, end, k, iz));
            }
        }
        open = still_open;
    }
    chart.draw_series(rectangles).map_err(draw_error)?;
    if let (Some(centre), Some(width)) = (
        run.z_profiles.get("band_centre"),
        run.z_profiles.get("band_width"),
    ) {
        let zc = run.z_centres();
        for side in [-0.5, 0.5] {
            let edge: Vec<(f64, f64)> = (0..top_row)
                .filter_map(|iz| {
                    let (c, w) = (centre.at(iz), width.at(iz));
                    (c.is_finite() && w.is_finite()).then(|| (c + side * w, zc[iz]))
                })
                .collect();
            if edge.len() > 1 {
                chart
                    .draw_series(DashedLineSeries::new(edge, 6, 4, WHITE.stroke_width(2)))
                    .map_err(draw_error)?;
            }
        }
    }
    Ok(())
}

/// Write every figure of `runs` into `out`, returning the files written.
pub fn write_figures(runs: &[RunResult], out: &Path) -> Result<Vec<PathBuf>, String> {
    let palette = Palette::new(runs);
    let single = (900, 620);
    let documents: Vec<(&str, String)> = vec![
        (
            "fig3a_theta_x_profile.svg",
            panels_svg(&[theta_profile(runs, &palette)], 1, single)?,
        ),
        (
            "fig3b_theta_x_mean.svg",
            panels_svg(
                &[against_aspect_ratio(
                    runs,
                    "theta_x_mean",
                    "(3b) mean alignment angle ⟨θx⟩ against AR",
                    "⟨θx⟩ (rad)",
                )],
                1,
                single,
            )?,
        ),
        ("fig4_packing.svg", compact_rectangles(&packing_maps(runs)?)),
        (
            "fig5_normal_stress.svg",
            panels_svg(&normal_stresses(runs, &palette), 2, (760, 540))?,
        ),
        (
            "fig6a_tau_vs_p.svg",
            panels_svg(&[shear_against_pressure(runs, &palette)], 1, single)?,
        ),
        (
            "fig6b_mu.svg",
            panels_svg(
                &[against_aspect_ratio(
                    runs,
                    "friction_coefficient_band",
                    "(6b) friction coefficient μ_band against AR",
                    "μ_band = τ/P in the band",
                )],
                1,
                single,
            )?,
        ),
        (
            "fig7a_viscosity.svg",
            panels_svg(&[viscosity(runs, &palette, false)], 1, single)?,
        ),
        (
            "fig7b_scaled_viscosity.svg",
            panels_svg(&[viscosity(runs, &palette, true)], 1, single)?,
        ),
    ];
    let mut written = Vec::new();
    for (name, svg) in documents {
        let path = out.join(name);
        std::fs::write(&path, svg)
            .map_err(|e| format!("{}: cannot write it: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_heat_map_cells_gathered_by_colour() {
        let svg = "<svg>\n<rect x=\"0\" y=\"0\" width=\"9\" height=\"9\" opacity=\"1\" fill=\"#FFFFFF\" stroke=\"none\"/>\n\
                   <rect x=\"1\" y=\"2\" width=\"3\" height=\"4\" opacity=\"1\" fill=\"#112233\" stroke=\"none\"/>\n\
                   <line x1=\"0\"/>\n\
                   <rect x=\"5\" y=\"2\" width=\"3\" height=\"4\" opacity=\"1\" fill=\"#112233\" stroke=\"none\"/>\n</svg>";
        let out = compact_rectangles(svg);
        assert!(out.contains("fill=\"#FFFFFF\""), "{out}");
        assert!(
            out.contains("<path fill=\"#112233\" stroke=\"none\" d=\"M1 2h3v4h-3zM5 2h3v4h-3z\"/>"),
            "{out}"
        );
        // The path stands where the first cell of its colour was, before the line.
        assert!(out.find("<path").unwrap_or(usize::MAX) < out.find("<line").unwrap_or(0));
        assert_eq!(out.matches("<rect").count(), 1);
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
