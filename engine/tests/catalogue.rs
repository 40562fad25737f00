//! The published catalogue (`lsc_shared::fields::CATALOGUE`) against what the analysis really
//! produces: in a sheared cell of multisphere grains and in one of spheres, every entry must be
//! among the averages (so the daemon's fields frame never carries a name nobody fills), and it
//! must hold finite values, except the alignment angle θx and its averages in a cell of spheres,
//! which are undefined there (no body axis; documented in `analysis::fields`).

use lsc_engine::analysis::{FieldAverages, all_fields_average};
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::presets::{CellSceneSpec, cell_scene};
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::fields::{CATALOGUE, Shape};
use lsc_shared::scene::{Layout, Material, ShapeSpec};

/// Entries that are NaN by definition in a cell of spheres.
const UNDEFINED_FOR_SPHERES: [&str; 5] = [
    "theta_x",
    "theta_x_profile",
    "theta_x_mean",
    "theta_x_band",
    "theta_x_outside_band",
];

/// Fill a small cell with `count` grains of `shape`, start the walls at once and average every
/// field over `seconds` of shear.
fn sheared_averages(shape: ShapeSpec, count: usize, seconds: f64) -> FieldAverages {
    let d = PAPER_DIAMETER;
    let scene = cell_scene(CellSceneSpec {
        name: "catalogue",
        shape,
        count,
        cells_x: 6,
        cells_y: 10,
        fill_height: 6.0 * d,
        shear_velocity: 0.2,
        until: seconds,
        material: Material::default(),
    });
    let built = build(&scene, BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = built.simulation;
    let mut schedule = built.schedule.expect("a cell scene has a wall schedule");
    schedule
        .set_walls(sim.as_mut(), schedule.shear_velocity)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut averages = all_fields_average(&scene, sim.as_ref(), 0.0, Some(25), None)
        .unwrap_or_else(|e| panic!("{e}"));
    let steps = (seconds / sim.dt()).ceil() as u64;
    for _ in 0..steps {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        averages.observe(sim.as_ref());
    }
    averages.averages()
}

/// The values of catalogue entry `name` of `shape` in `a`, if the analysis produced it.
fn produced(a: &FieldAverages, name: &str, shape: Shape) -> Option<Vec<f64>> {
    match shape {
        Shape::Cells => a.cell_field(name).map(|f| f.value.clone()),
        Shape::AlongY => a.y_profile(name).map(|f| f.value.clone()),
        Shape::AlongZ => a.z_profile(name).map(|f| f.value.clone()),
        Shape::Scalar => a.scalar(name).map(|s| vec![s.value]),
    }
}

/// Check every catalogue entry against `a`; `undefined` may be all NaN.
fn check(a: &FieldAverages, what: &str, undefined: &[&str]) {
    let mut missing = Vec::new();
    let mut empty = Vec::new();
    for entry in CATALOGUE {
        match produced(a, entry.name, entry.shape) {
            None => missing.push(entry.name),
            Some(values) => {
                let finite = values.iter().any(|v| v.is_finite());
                if undefined.contains(&entry.name) {
                    assert!(!finite, "{what}: {} should be undefined", entry.name);
                } else if !finite {
                    empty.push(entry.name);
                }
            }
        }
    }
    assert!(missing.is_empty(), "{what}: not produced: {missing:?}");
    assert!(empty.is_empty(), "{what}: no finite value: {empty:?}");
}

#[test]
fn every_catalogue_entry_is_produced_for_multisphere_grains() {
    let rods = ShapeSpec {
        aspect_ratio: 3.0,
        layout: Layout::Overlapping,
        subspheres: 5,
    };
    check(&sheared_averages(rods, 120, 0.15), "AR 3 rods", &[]);
}

#[test]
fn every_catalogue_entry_is_produced_for_spheres_and_theta_x_is_undefined() {
    let sphere = ShapeSpec {
        aspect_ratio: 1.0,
        layout: Layout::Touching,
        subspheres: 1,
    };
    check(
        &sheared_averages(sphere, 150, 0.15),
        "spheres",
        &UNDEFINED_FOR_SPHERES,
    );
}
