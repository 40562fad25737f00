//! The statistical-error report on a tiny sheared cell: read-outs grow in averaging time and
//! batches, and the standard errors become finite once there are batches to compare.

use lsc_daemon::verify::statistics::{HEADLINES, StatisticsSettings, run_statistics};
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::presets::{CellSceneSpec, cell_scene};
use lsc_shared::scene::{Layout, Material, ShapeSpec};

#[test]
fn errors_are_read_out_as_the_averaging_grows() {
    let shape = ShapeSpec {
        aspect_ratio: 2.0,
        layout: Layout::Overlapping,
        subspheres: 3,
    };
    let mut scene = cell_scene(CellSceneSpec {
        name: "tiny",
        shape,
        count: 60,
        cells_x: 6,
        cells_y: 6,
        fill_height: 7.0 * PAPER_DIAMETER,
        shear_velocity: 0.1,
        until: 1.0,
        material: Material::default(),
    });
    if let Some(c) = scene.cell.as_mut() {
        c.settle_max_time = 0.05;
    }
    let report = run_statistics(&StatisticsSettings {
        scene,
        warm_up: 0.01,
        averaging: 0.06,
        batch_duration: 0.01,
        sample_every_steps: 10,
        report_every: 0.01,
    })
    .unwrap();
    assert_eq!(report.headlines.len(), HEADLINES.len());
    assert!(report.rows.len() >= 5, "{} rows", report.rows.len());
    for w in report.rows.windows(2) {
        assert!(w[1].averaged_time > w[0].averaged_time);
        assert!(w[1].batches >= w[0].batches);
    }
    let last = report.rows.last().unwrap();
    assert!(last.batches >= 4, "{}", last.batches);
    // φ outside the band is defined in any sheared bed, and so is its error after some batches.
    let k = HEADLINES
        .iter()
        .position(|h| *h == "packing_fraction_outside_band")
        .unwrap();
    let [value, error] = last.values[k];
    assert!(value > 0.2 && value < 0.8, "{value}");
    assert!(error.is_finite() && error >= 0.0, "{error}");
    let svg = lsc_daemon::verify::statistics::plot_statistics_svg(&report).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("1/√t"),
        "{}",
        &svg[..svg.len().min(200)]
    );
}
