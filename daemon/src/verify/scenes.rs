//! Scenes shared by the work–precision sweeps and the stability matrix: a lattice bed of the
//! paper's spheres and a pile of AR-5 grains.

use lsc_engine::scene::anchors::{bench_scene, lattice_bed};
use lsc_engine::scene::paper::{PAPER_DIAMETER, aspect_ratio_five};
use lsc_shared::scene::{Domain, FillSpec, Material, PlaneSpec, Scene, TimeSettings, TimeStep};

/// Spheres of the paper's material (d = 8.55 mm) in a lattice filling a cell `footprint`
/// diameters wide (periodic in x and y) from a floor plane at z = 0 upwards, just tall enough
/// for them, under gravity `gravity` (m/s², along −z), dt = auto at `impact_speed` (m/s; `None`:
/// the builder's free-fall estimate).
pub fn lattice_bed_scene(
    spheres: usize,
    footprint_diameters: f64,
    gravity: f64,
    impact_speed: Option<f64>,
) -> Scene {
    let d = PAPER_DIAMETER;
    let width = footprint_diameters * d;
    // The lattice of spacing 1.05 d closes on itself across the periodic sides.
    let per_row = ((footprint_diameters / 1.05).floor() as usize).max(1);
    let layers = spheres.div_ceil(per_row * per_row).max(1);
    let height = (layers as f64 - 1.0) * 1.05 * d + 1.02 * d;
    // Start from the bench scene (same material, lattice, floor) so that this stays a complete
    // scene as the format grows; only the cell, gravity and walls differ.
    let mut scene = bench_scene(spheres);
    scene.name = "lattice bed".into();
    scene.seed = 7;
    scene.material = Material::default();
    scene.domain = Domain {
        min: [0.0; 3],
        max: [width, width, height],
        periodic: [true, true, false],
        gravity: [0.0, 0.0, -gravity],
    };
    scene.time = TimeSettings {
        dt: TimeStep::Auto,
        until: 1.0,
        impact_speed,
        ..TimeSettings::default()
    };
    let (lattice, floor) = lattice_bed(spheres, d, [width, width, height]);
    scene.generated = vec![lattice];
    scene.planes = vec![floor];
    scene
}

/// `bodies` AR = 5 grains of the paper's material (volume of a d_p sphere each) filled at random
/// into a 6 d_p × 6 d_p cell, periodic in x and y, 8 d_p tall, over a floor plane, under
/// gravity, dt = auto.
pub fn multisphere_pile_scene(bodies: usize) -> Scene {
    let d = PAPER_DIAMETER;
    let (width, height) = (6.0 * d, 8.0 * d);
    let mut scene = Scene::with_domain(Domain {
        min: [0.0; 3],
        max: [width, width, height],
        periodic: [true, true, false],
        gravity: [0.0, 0.0, -9.81],
    });
    scene.name = "AR 5 pile".into();
    scene.seed = 3;
    scene.fills.push(FillSpec {
        count: bodies,
        shape: aspect_ratio_five(),
        equivalent_diameter: d,
        region_min: [0.0; 3],
        region_max: [width, width, height],
        material: "default".into(),
    });
    scene.planes.push(PlaneSpec {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        velocity: [0.0; 3],
        material: "default".into(),
    });
    scene
}
