//! The report's profile figures: the normal stress differences over the band row by row, N(z)
//! and N/P(z), with the bottom 1 and 2 d_p marked (the layers that order against the floor and
//! that the verdicts leave out), and the surface height h(y).

use super::figures::{Palette, y_profile_points};
use super::input::RunResult;
use crate::plot::{Panel, PlotLine, PlotPoint, PlotSeries};

/// Per z row, the mean over the row's band cells of `n` (divided by the row's mean pressure
/// when `over_pressure`), with the mean cell error.
fn band_row_profile(run: &RunResult, n: &str, over_pressure: bool) -> Vec<PlotPoint> {
    let (Some(field), Some(pressure)) = (run.cell(n), run.cell("pressure")) else {
        return Vec::new();
    };
    let band = run.band_cells();
    let ny = run.ny().max(1);
    run.z_centres()
        .into_iter()
        .enumerate()
        .filter_map(|(iz, z)| {
            let cells: Vec<usize> = band
                .iter()
                .copied()
                .filter(|&c| c / ny == iz && field.at(c).is_finite())
                .collect();
            if cells.is_empty() {
                return None;
            }
            let count = cells.len() as f64;
            let mean = |f: &dyn Fn(usize) -> f64| cells.iter().map(|&c| f(c)).sum::<f64>() / count;
            let (value, error) = (mean(&|c| field.at(c)), mean(&|c| field.error_at(c)));
            let scale = if over_pressure {
                mean(&|c| pressure.at(c))
            } else {
                1.0
            };
            (scale > 0.0 && value.is_finite()).then(|| PlotPoint {
                x: z,
                y: value / scale,
                y_error: error / scale,
            })
        })
        .collect()
}

/// Dashed vertical lines at z = 1 and 2 d_p over the ordinate span of `panel`'s points.
fn mark_floor_layers(panel: &mut Panel, diameter: Option<f64>) {
    let Some(d) = diameter else { return };
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.y));
    let (low, high) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
        (l.min(y), h.max(y))
    });
    if !(low.is_finite() && high.is_finite()) {
        return;
    }
    for (k, label) in [
        (1.0, "1 d above the floor"),
        (2.0, "2 d: below, left out of the verdicts"),
    ] {
        panel.lines.push(PlotLine {
            label: label.to_string(),
            colour: (120, 120, 120),
            dashed: k == 1.0,
            points: vec![(k * d, low), (k * d, high)],
        });
    }
}

/// fig5e: N1, N2, N3 over the band row by row (z), as Pa and as N/P.
pub fn normal_stress_profiles(runs: &[RunResult], palette: &Palette) -> Vec<Panel> {
    let mut panels = Vec::new();
    for over_pressure in [false, true] {
        for (n, title) in [("n1", "N1"), ("n2", "N2"), ("n3", "N3")] {
            let (title, y_label) = if over_pressure {
                (
                    format!("(5e) {title}/P over the band, by depth"),
                    format!("{title}/P"),
                )
            } else {
                (
                    format!("(5e) {title} over the band, by depth"),
                    format!("{title} (Pa)"),
                )
            };
            let mut panel = Panel {
                title,
                x_label: "height above the floor z (m)".to_string(),
                y_label,
                ..Panel::default()
            };
            for run in runs {
                let points = band_row_profile(run, n, over_pressure);
                if !points.is_empty() {
                    panel.series.push(PlotSeries {
                        label: run.name.clone(),
                        colour: palette.colour(&run.grain),
                        marker: Palette::marker(run),
                        points,
                        connect: true,
                    });
                }
            }
            let diameter = runs.iter().find_map(|r| r.wall_sphere_diameter);
            mark_floor_layers(&mut panel, diameter);
            panels.push(panel);
        }
    }
    panels
}

/// fig4b: the surface height h(y) per run.
pub fn surface_height(runs: &[RunResult], palette: &Palette) -> Panel {
    let mut panel = Panel {
        title: "(4b) surface height h(y) (φ falls to half the bulk's)".to_string(),
        x_label: "y (m)".to_string(),
        y_label: "h (m)".to_string(),
        ..Panel::default()
    };
    for run in runs {
        let points = y_profile_points(run, "surface_height");
        if !points.is_empty() {
            panel.series.push(PlotSeries {
                label: run.name.clone(),
                colour: palette.colour(&run.grain),
                marker: Palette::marker(run),
                points,
                connect: true,
            });
        }
    }
    panel
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::input::{FieldValues, Grain, Origin};
    use std::collections::BTreeMap;

    #[test]
    fn the_stress_profile_is_the_band_row_mean_and_marks_the_floor_layers() {
        let (ny, nz) = (2usize, 3usize);
        let field = |f: &dyn Fn(usize) -> f64| FieldValues {
            unit: "Pa".into(),
            value: (0..ny * nz).map(f).collect(),
            standard_error: vec![1.0; ny * nz],
        };
        let run = RunResult {
            name: "r".into(),
            source: "r".into(),
            origin: Origin::FieldsJson,
            scene: "r".into(),
            grain: Grain {
                aspect_ratio: 1.0,
                subspheres: 1,
                layout: None,
            },
            shear_velocity: Some(0.1),
            wall_sphere_diameter: Some(0.01),
            floor: None,
            y_edges: vec![0.0, 0.01, 0.02],
            z_edges: vec![0.0, 0.01, 0.02, 0.03],
            cells: BTreeMap::from([
                ("n1".to_string(), field(&|c| (c / ny) as f64 * 10.0)),
                ("pressure".to_string(), field(&|_| 100.0)),
                ("packing_fraction".to_string(), field(&|_| 0.6)),
                (
                    "shear_band".to_string(),
                    field(&|c| (c % ny == 0) as u8 as f64),
                ),
            ]),
            y_profiles: BTreeMap::new(),
            z_profiles: BTreeMap::new(),
            scalars: BTreeMap::new(),
            complete_batches: 4,
            batch_duration: Some(1.0),
            steady_state: "steady".into(),
            largest_drift: None,
            batch_means: None,
            replicas: Vec::new(),
            autocorrelation: BTreeMap::new(),
        };
        let points = band_row_profile(&run, "n1", true);
        let ys: Vec<f64> = points.iter().map(|p| p.y).collect();
        assert_eq!(ys, [0.0, 0.1, 0.2]);
        let palette = Palette::new([&run.grain]);
        let panels = normal_stress_profiles(std::slice::from_ref(&run), &palette);
        assert_eq!(panels.len(), 6);
        let marks: Vec<f64> = panels[0].lines.iter().map(|l| l.points[0].0).collect();
        assert_eq!(marks, [0.01, 0.02]);
    }
}
