//! The scenes of the side-by-side benchmarks against LIGGGHTS and LAMMPS
//! (`daemon/benches/anchors_side_by_side.sh` runs both tools on them): a settled bed of the
//! paper's spheres and a bed of AR-3 rods. `lscd bench` and the verification suite build on them.

use super::paper::PAPER_DIAMETER;
use lsc_shared::scene::{
    Arrangement, BodySpec, Domain, GenerateSpec, Layout, Material, PlaneSpec, Scene, SceneError,
    ShapeSpec, TimeSettings, TimeStep,
};

/// Spheres of the reference bed (the LIGGGHTS anchor's count).
pub const REFERENCE_SPHERES: usize = super::paper::PAPER_BODIES;
/// Time step of the anchor, s.
pub(crate) const BENCH_DT: f64 = 2.0e-5;

/// Simulated time the anchors' beds settle before `lscd bench` measures, s.
pub const BENCH_SETTLE_TIME: f64 = 0.5;
/// The bench scene for `particles` mobile spheres: the 25 d × 25 d footprint of the anchor for
/// 4318 spheres, widened in x and y (as the anchor replicates it) for more.
pub fn bench_scene(particles: usize) -> Scene {
    let d = PAPER_DIAMETER;
    let scale = (particles as f64 / REFERENCE_SPHERES as f64)
        .max(1.0)
        .sqrt();
    let lx = (25.0 * scale).ceil() * d;
    let ly = (25.0 * scale).ceil() * d;
    let lz = 60.0 * d;
    let (lattice, floor) = lattice_bed(particles, d, [lx, ly, lz]);
    Scene {
        name: "bench".into(),
        seed: 12345,
        material: Material::default(),
        materials: Default::default(),
        domain: Domain {
            min: [0.0; 3],
            max: [lx, ly, lz],
            periodic: [true, false, false],
            gravity: [0.0, 0.0, -9.81],
        },
        time: TimeSettings {
            dt: TimeStep::Fixed(BENCH_DT),
            until: 1.0,
            impact_speed: Some(0.5),
            ..TimeSettings::default()
        },
        neighbour: Default::default(),
        guard: Default::default(),
        spheres: Vec::new(),
        generated: vec![lattice],
        planes: vec![
            floor,
            PlaneSpec {
                point: [0.0; 3],
                normal: [0.0, 1.0, 0.0],
                velocity: [0.0; 3],
                material: "default".into(),
            },
            PlaneSpec {
                point: [0.0, ly, 0.0],
                normal: [0.0, -1.0, 0.0],
                velocity: [0.0; 3],
                material: "default".into(),
            },
        ],
        bodies: Vec::new(),
        fills: Vec::new(),
        cell: None,
    }
}

/// `count` spheres of `diameter` (m) of the default material at rest on a lattice filling the
/// box from the origin to `box_max` (m), and the floor plane z = 0 under them: the bed of
/// [`bench_scene`], which the verification suite's lattice beds reuse.
pub fn lattice_bed(count: usize, diameter: f64, box_max: [f64; 3]) -> (GenerateSpec, PlaneSpec) {
    let lattice = GenerateSpec {
        count,
        diameter,
        region_min: [0.0; 3],
        region_max: box_max,
        arrangement: Arrangement::Lattice,
        velocity: [0.0; 3],
        material: "default".into(),
    };
    let floor = PlaneSpec {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        velocity: [0.0; 3],
        material: "default".into(),
    };
    (lattice, floor)
}

/// The LAMMPS anchor's rod bed (the LAMMPS side of `daemon/benches/anchors_side_by_side.sh`): 4318 rigid rods of 5
/// overlapping spheres of d = 8.55 mm spaced d/2 (AR 3), in layers alternately along x and y on
/// a loose lattice (gap 0.05 d, jitter 2 % d), 25 d × 25 d, periodic x, flat floor and side walls.
pub fn rods_scene() -> Result<Scene, SceneError> {
    let d = PAPER_DIAMETER;
    let shape = ShapeSpec {
        aspect_ratio: 3.0,
        layout: Layout::Overlapping,
        subspheres: 5,
    };
    // The equivalent diameter that makes the subspheres d wide.
    let unit = crate::scene::template(shape, d, "rods")?;
    let equivalent = d * d / unit.subsphere_diameter;
    let mut scene = bench_scene(REFERENCE_SPHERES);
    scene.name = "rods".into();
    scene.generated.clear();
    let l = 25.0 * d;
    let mut rng = crate::scene::Rng::new(12345);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let mut z = 0.55 * d;
    let mut layer = 0;
    let mut centres: Vec<([f64; 3], [f64; 4])> = Vec::new();
    while centres.len() < REFERENCE_SPHERES {
        if layer % 2 == 0 {
            for j in 0..23 {
                for i in 0..8 {
                    centres.push((
                        [
                            (i as f64 + 0.5) * l / 8.0,
                            0.55 * d + j as f64 * 1.05 * d,
                            z,
                        ],
                        [1.0, 0.0, 0.0, 0.0],
                    ));
                }
            }
        } else {
            for i in 0..24 {
                for j in 0..8 {
                    centres.push((
                        [(i as f64 + 0.5) * l / 24.0, (j as f64 + 0.5) * l / 8.0, z],
                        [h, 0.0, 0.0, h],
                    ));
                }
            }
        }
        z += 1.05 * d;
        layer += 1;
    }
    centres.truncate(REFERENCE_SPHERES);
    for (mut p, q) in centres {
        p[0] += rng.range(-0.02, 0.02) * d;
        p[1] += rng.range(-0.02, 0.02) * d;
        scene.bodies.push(BodySpec {
            shape,
            equivalent_diameter: equivalent,
            position: p,
            orientation: q,
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            material: "default".into(),
        });
    }
    Ok(scene)
}
