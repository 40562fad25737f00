//! Rigid multisphere bodies in the engine: free rotation conserves angular momentum and energy,
//! rods dropped flat and on their end onto a floor of spheres come to rest without creeping or
//! exploding, and a rod spinning about its long axis keeps its axis.

use lsc_engine::math::{Vec3, cross, norm, sub};
use lsc_engine::physics::Simulation;
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::{BodySpec, Domain, Layout, Scene, ShapeSpec, SphereSpec, TimeStep};

const D: f64 = 8.55e-3;

fn rod_shape() -> ShapeSpec {
    ShapeSpec {
        aspect_ratio: 3.0,
        layout: Layout::Overlapping,
        subspheres: 5,
    }
}

fn rod(position: Vec3, orientation: [f64; 4], angular_velocity: Vec3) -> BodySpec {
    BodySpec {
        shape: rod_shape(),
        equivalent_diameter: D,
        position,
        orientation,
        velocity: [0.0; 3],
        angular_velocity,
        material: "default".into(),
    }
}

/// Space-frame angular momentum of body 0 about its centre, kg m²/s.
fn angular_momentum(sim: &dyn Simulation) -> Vec3 {
    let b = sim.bodies();
    let w = b.angular_velocity(0);
    let axis = b.axis(0);
    let i = b.inertia[0];
    // Axially symmetric: L = I_t ω + (I_a − I_t)(ω·a) a.
    let wa = w[0] * axis[0] + w[1] * axis[1] + w[2] * axis[2];
    [0, 1, 2].map(|k| i[1] * w[k] + (i[0] - i[1]) * wa * axis[k])
}

#[test]
fn torque_free_tumbling_rod_conserves_angular_momentum_and_energy_over_1e5_steps() {
    let mut scene = Scene::with_domain(Domain {
        min: [-0.1; 3],
        max: [0.1; 3],
        periodic: [false; 3],
        gravity: [0.0; 3],
    });
    scene
        .bodies
        .push(rod([0.0; 3], [0.9, 0.1, 0.3, 0.2], [2.0, 15.0, -6.0]));
    scene.time.dt = TimeStep::Fixed(2e-5);
    let mut sim = build(&scene, BuildOptions::default()).unwrap().simulation;
    let l0 = angular_momentum(sim.as_ref());
    let e0 = sim.stats().kinetic_energy;
    let mut worst = 0.0f64;
    for _ in 0..100_000 {
        sim.step().unwrap();
        worst = worst.max((sim.stats().kinetic_energy / e0 - 1.0).abs());
    }
    let l1 = angular_momentum(sim.as_ref());
    let drift = norm(sub(l1, l0)) / norm(l0);
    eprintln!(
        "angular momentum drift {drift:.2e}, largest energy error {worst:.2e} over 1e5 steps"
    );
    assert!(drift < 1e-10, "{drift}");
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn rod_spinning_about_its_long_axis_keeps_axis_and_spin() {
    let mut scene = Scene::with_domain(Domain {
        min: [-0.1; 3],
        max: [0.1; 3],
        periodic: [false; 3],
        gravity: [0.0; 3],
    });
    // Body axis along space z: rotate body x onto z (90° about y).
    let h = std::f64::consts::FRAC_1_SQRT_2;
    scene
        .bodies
        .push(rod([0.0; 3], [h, 0.0, -h, 0.0], [0.0, 0.0, 100.0]));
    scene.time.dt = TimeStep::Fixed(2e-5);
    let mut sim = build(&scene, BuildOptions::default()).unwrap().simulation;
    for _ in 0..20_000 {
        sim.step().unwrap();
    }
    let axis = sim.bodies().axis(0);
    assert!((axis[2] - 1.0).abs() < 1e-12, "{axis:?}");
    let w = sim.bodies().angular_velocity(0);
    assert!(
        (w[2] - 100.0).abs() < 1e-9 && w[0].abs() < 1e-9 && w[1].abs() < 1e-9,
        "{w:?}"
    );
    // Subspheres move with the body: v = ω × r.
    let st = sim.state();
    let m = sim.member_start();
    let c = sim.bodies().position[0];
    for s in m..st.len() {
        let expect = cross(w, sub(st.position[s], c));
        assert!(norm(sub(st.velocity[s], expect)) < 1e-12);
    }
}

/// A floor of fixed spheres (paper material, d on a square lattice, tops at z = 0).
fn floor_scene() -> Scene {
    let mut scene = Scene::with_domain(Domain {
        min: [-0.06, -0.06, -0.01],
        max: [0.06, 0.06, 0.1],
        periodic: [false; 3],
        gravity: [0.0, 0.0, -9.81],
    });
    for i in -6..=6 {
        for j in -6..=6 {
            scene.spheres.push(SphereSpec {
                diameter: D,
                position: [i as f64 * D, j as f64 * D, -0.5 * D],
                velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
                fixed: true,
                material: "default".into(),
            });
        }
    }
    scene
}

/// What a dropped rod did.
struct Settled {
    /// Kinetic energy at the end, J.
    kinetic_energy: f64,
    /// Centre height at the end, m.
    height: f64,
    /// How far the centre moved over the last 0.1 s, m.
    creep: f64,
    /// Vertical component of the body axis at the end.
    axis_z: f64,
    /// Largest overlap seen / smaller radius.
    max_overlap: f64,
}

fn drop_and_settle(orientation: [f64; 4], height: f64, seconds: f64) -> Settled {
    let mut scene = floor_scene();
    scene
        .bodies
        .push(rod([0.3 * D, 0.2 * D, height], orientation, [0.0; 3]));
    let mut sim = build(&scene, BuildOptions::default()).unwrap().simulation;
    let steps = (seconds / sim.dt()).ceil() as usize;
    let last = (0.1 / sim.dt()).ceil() as usize;
    let mut max_overlap = 0.0f64;
    let mut before = [0.0; 3];
    for k in 0..steps {
        sim.step().expect("stable");
        max_overlap = max_overlap.max(sim.stats().max_overlap.fraction);
        if k + last == steps {
            before = sim.bodies().position[0];
        }
    }
    let after = sim.bodies().position[0];
    Settled {
        kinetic_energy: sim.stats().kinetic_energy,
        height: after[2],
        creep: norm(sub(after, before)),
        axis_z: sim.bodies().axis(0)[2],
        max_overlap,
    }
}

/// At rest, not creeping, not sunk into the floor (its centre above the floor spheres' centres
/// plus its own radius would be the deepest possible), no large overlaps.
fn assert_resting(s: &Settled, what: &str) {
    eprintln!(
        "{what}: KE {:.2e} J, centre height {:.4e} m, creep over the last 0.1 s {:.2e} m, axis z {:.3}, max overlap {:.3} R",
        s.kinetic_energy, s.height, s.creep, s.axis_z, s.max_overlap
    );
    assert!(s.kinetic_energy < 1e-12, "{what}: still moving");
    assert!(s.creep < 1e-7, "{what}: creeping");
    assert!(
        s.height > -0.5 * D && s.height < 0.5 * D,
        "{what}: not on the floor"
    );
    assert!(s.max_overlap < 0.1, "{what}: overlap");
}

#[test]
fn rod_dropped_flat_comes_to_rest_on_the_floor() {
    let s = drop_and_settle([1.0, 0.0, 0.0, 0.0], 3.0 * D, 0.6);
    assert_resting(&s, "flat");
    assert!(s.axis_z.abs() < 0.2);
}

#[test]
fn rod_dropped_on_its_end_topples_and_comes_to_rest() {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // Nearly upright (axis tilted a little from z) so it falls over.
    let s = drop_and_settle([h * 0.999, 0.02, -h, 0.0], 3.5 * D, 1.5);
    assert_resting(&s, "end-on");
    assert!(
        s.axis_z.abs() < 0.4,
        "did not lie down: axis z {}",
        s.axis_z
    );
}

/// What a scene does not need is left out: no tangential history without friction, no
/// quaternion update without bodies, and the start-up stages say so.
#[test]
fn stages_leave_out_what_the_scene_does_not_need() {
    let mut spheres = lsc_engine::scene::anchors::bench_scene(300);
    spheres.material.friction = 0.0;
    let sim = build(&spheres, BuildOptions::default()).unwrap().simulation;
    assert_eq!(sim.history_bytes(), 0, "μ = 0 stores no tangential history");
    let stages = sim.stages().join("\n");
    assert!(
        stages.contains("frictionless (no history, no spin update)"),
        "{stages}"
    );
    assert!(
        stages.contains("rigid bodies: none (no quaternion update)"),
        "{stages}"
    );

    let mut rods = Scene::with_domain(Domain {
        min: [-0.1; 3],
        max: [0.1; 3],
        periodic: [false; 3],
        gravity: [0.0; 3],
    });
    rods.bodies
        .push(rod([0.0; 3], [1.0, 0.0, 0.0, 0.0], [0.0; 3]));
    rods.bodies
        .push(rod([0.0, 0.006, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0; 3]));
    let sim = build(&rods, BuildOptions::default()).unwrap().simulation;
    let stages = sim.stages().join("\n");
    assert!(
        stages.contains("rigid bodies: 2 multisphere bodies of 10 subspheres"),
        "{stages}"
    );
    assert!(stages.contains("Mindlin spring + Coulomb cap"), "{stages}");
    assert!(
        sim.history_bytes() > 0,
        "neighbouring rods with friction keep springs"
    );
}
