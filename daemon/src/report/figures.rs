//! The report's SVG figures (the paper's figures 3–7): what each shows, drawn as the scatter
//! panels and heat maps of [`crate::plot`]: φ heat maps with a colour bar, the rest panels.
//!
//! Local values are those of the band cells ([`RunResult::band_cells`]); to keep the figures
//! readable and small they are binned along the abscissa into groups of about equal count, each
//! drawn as the mean with the standard error of the mean of its cells.

use super::findings::{LAYOUTS, band_viscosity_points, distinct_count, series};
use super::input::{Grain, MIN_BULK_PACKING_FRACTION, RunResult};
use crate::plot::{
    HEAT_LEVELS, LINE_COLOURS, Marker, Panel, PlotLine, PlotPoint, PlotSeries, binned,
    compact_rectangles, draw_error, panels_svg, ramp,
};
use crate::stats::{Estimate, weighted_line_fit};
use lsc_shared::scene::Layout;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Fewest distinct aspect ratios through which the figures draw the a + b/AR curve (two
/// parameters: with two points it would pass through both whatever the data).
pub const MIN_POINTS_FOR_FIT: usize = 3;

/// Bins of the local (per-cell) values per run.
pub const LOCAL_BINS: usize = 6;

/// The colour and marker of each run: a colour of its own for each aspect ratio and layout (the
/// two layouts of one AR differ in colour as well as marker; the legend names both), marker by
/// layout.
pub struct Palette {
    /// Aspect ratio and layout of each colour, in colour order (by AR, then layout).
    kinds: Vec<(f64, Option<Layout>)>,
}

/// A layout's place in the colour order (spheres first).
fn layout_rank(layout: Option<Layout>) -> u8 {
    match layout {
        None => 0,
        Some(Layout::Overlapping) => 1,
        Some(Layout::Touching) => 2,
    }
}

impl Palette {
    /// A palette over the grains of the runs.
    pub fn new<'a>(grains: impl IntoIterator<Item = &'a Grain>) -> Self {
        let mut kinds: Vec<(f64, Option<Layout>)> = grains
            .into_iter()
            .map(|g| (g.aspect_ratio, g.layout))
            .collect();
        kinds.sort_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then(layout_rank(a.1).cmp(&layout_rank(b.1)))
        });
        kinds.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-6 && a.1 == b.1);
        Self { kinds }
    }

    /// Colour of a run of `grain`: one of [`LINE_COLOURS`], darkened on each further pass
    /// through them when there are more kinds of grain than colours.
    pub fn colour(&self, grain: &Grain) -> (u8, u8, u8) {
        let k = self
            .kinds
            .iter()
            .position(|&(ar, layout)| {
                (ar - grain.aspect_ratio).abs() < 1e-6 && layout == grain.layout
            })
            .unwrap_or(0);
        let (r, g, b) = LINE_COLOURS[k % LINE_COLOURS.len()];
        let pass = (k / LINE_COLOURS.len()) as u32;
        let dim = |c: u8| (u32::from(c) * 2 / (2 + pass)) as u8;
        (dim(r), dim(g), dim(b))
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
        // A two-parameter curve through two points says nothing: three ARs or no fit.
        let fitted = (distinct_count(points.iter().map(|p| p.0)) >= MIN_POINTS_FOR_FIT)
            .then(|| weighted_line_fit(&inverse))
            .flatten();
        if let Some(fit) = fitted {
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
        colour: palette.colour(&run.grain),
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
        let points = y_profile_points(run, "theta_x_profile");
        if !points.is_empty() {
            panel.series.push(run_series(palette, run, points));
        }
    }
    panel
}

/// The finite values ± errors of y profile `name` of `run` against the y centres (empty
/// without the profile).
pub(super) fn y_profile_points(run: &RunResult, name: &str) -> Vec<PlotPoint> {
    let Some(profile) = run.y_profiles.get(name) else {
        return Vec::new();
    };
    run.y_centres()
        .into_iter()
        .enumerate()
        .map(|(k, y)| PlotPoint {
            x: y,
            y: profile.at(k),
            y_error: profile.error_at(k),
        })
        .filter(|p| p.y.is_finite())
        .collect()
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
                colour: palette.colour(&run.grain),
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

/// True for at least two finite, increasing cell edges.
fn edges_usable(edges: &[f64]) -> bool {
    edges.len() >= 2 && edges.iter().all(|e| e.is_finite()) && edges.windows(2).all(|w| w[0] < w[1])
}

/// One heat map of fig4.
struct HeatPanel<'a> {
    run: &'a RunResult,
}

/// fig4: φ over y–z per run (bulk cells; the colour bar spans the bulk's φ), band edges
/// dashed, the surface height h(y) black, one colour bar.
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
    // The colour range is the bulk's (φ ≥ the bulk threshold), so that a contrast of ±0.01
    // between band and outside spans levels; the dilute cells above are left white, so the
    // surface shows.
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &panels {
        if let Some(phi) = p.run.cell("packing_fraction") {
            for &v in phi
                .value
                .iter()
                .filter(|v| v.is_finite() && **v >= MIN_BULK_PACKING_FRACTION)
            {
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
        (v.is_finite() && v >= MIN_BULK_PACKING_FRACTION).then(|| {
            (((v - low) / (high - low) * HEAT_LEVELS as f64).max(0.0) as usize).min(HEAT_LEVELS - 1)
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
    if let Some(h) = run.y_profiles.get("surface_height") {
        let surface: Vec<(f64, f64)> = run
            .y_centres()
            .into_iter()
            .enumerate()
            .map(|(k, y)| (y, h.at(k)))
            .filter(|p| p.1.is_finite())
            .collect();
        if surface.len() > 1 {
            chart
                .draw_series(LineSeries::new(surface, BLACK.stroke_width(2)))
                .map_err(draw_error)?;
        }
    }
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
    let palette = Palette::new(runs.iter().map(|r| &r.grain));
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
            "fig4b_surface_height.svg",
            panels_svg(
                &[super::profiles::surface_height(runs, &palette)],
                1,
                single,
            )?,
        ),
        (
            "fig5_normal_stress.svg",
            panels_svg(&normal_stresses(runs, &palette), 2, (760, 540))?,
        ),
        (
            "fig5e_normal_stress_profiles.svg",
            panels_svg(
                &super::profiles::normal_stress_profiles(runs, &palette),
                3,
                (640, 480),
            )?,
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

    fn grain(aspect_ratio: f64, layout: Option<Layout>) -> Grain {
        Grain {
            aspect_ratio,
            subspheres: 3,
            layout,
        }
    }

    #[test]
    fn report_runs_of_one_aspect_ratio_in_two_layouts_differ_in_colour() {
        let grains = [
            grain(3.0, Some(Layout::Touching)),
            grain(3.0, Some(Layout::Overlapping)),
            grain(1.0, None),
            grain(2.0, Some(Layout::Overlapping)),
            grain(3.0, Some(Layout::Touching)),
        ];
        let palette = Palette::new(&grains);
        let colours: Vec<(u8, u8, u8)> = grains.iter().map(|g| palette.colour(g)).collect();
        assert_ne!(colours[0], colours[1], "AR 3 touching and overlapping");
        assert_eq!(colours[0], colours[4], "one colour per kind of grain");
        let mut distinct = colours.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), 4, "{colours:?}");
        // Beyond the sixteen colours, darker shades rather than repeats.
        let many: Vec<Grain> = (1..=20)
            .map(|k| grain(f64::from(k), Some(Layout::Overlapping)))
            .collect();
        let palette = Palette::new(&many);
        assert_ne!(palette.colour(&many[0]), palette.colour(&many[16]));
    }
}
