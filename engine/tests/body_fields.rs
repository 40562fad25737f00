//! Rigid bodies in the fields: their true volume and their alignment θx.

mod analysis_support;

use analysis_support::*;
use lsc_engine::analysis::{
    CoarseGrainer, DeriveSettings, Field, FieldSelection, GridSpec, SamplingOptions,
};
use std::f64::consts::PI;

#[test]
fn rigid_bodies_count_their_true_volume_and_their_alignment() {
    // Three AR = 5 rods of 9 overlapping subspheres, at rest and apart, no gravity: along x
    // (θx = 0), along y (π/2) and at 60° from x in the x–z plane (π/3).
    let half = std::f64::consts::FRAC_PI_4; // half of a 90° turn
    let sixth = PI / 6.0; // half of a 60° turn
    let rods = [
        ([0.05, 0.02, 0.03], [1.0, 0.0, 0.0, 0.0]),
        ([0.05, 0.06, 0.03], [half.cos(), 0.0, 0.0, half.sin()]),
        ([0.05, 0.10, 0.03], [sixth.cos(), 0.0, -sixth.sin(), 0.0]),
    ];
    let mut text = String::from(
        r#"
        [domain]
        min = [0.0, 0.0, 0.0]
        max = [0.1, 0.12, 0.06]
        periodic = [true, false, false]
        "#,
    );
    for (p, q) in rods {
        text.push_str(&format!(
            r#"
            [[body]]
            shape = {{ aspect_ratio = 5.0, layout = "overlapping", subspheres = 9 }}
            equivalent_diameter = {D}
            position = [{}, {}, {}]
            orientation = [{}, {}, {}, {}]
            "#,
            p[0], p[1], p[2], q[0], q[1], q[2], q[3]
        ));
    }
    let sim = simulation(&scene(&text));
    let bodies = sim.bodies();
    assert_eq!(bodies.len(), 3);
    let g = grid(GridSpec {
        x_length: 0.1,
        y_range: [0.0, 0.12],
        z_range: [0.0, 0.06],
        cell_size: [0.5 * D, 0.5 * D],
        y_periodic: false,
    });
    let grainer = CoarseGrainer::new(
        g.clone(),
        FieldSelection::from_iter([Field::PackingFraction, Field::AlignmentAngle]),
        SamplingOptions::default(),
    );
    let s = grainer.sample(0.0, sim.state(), bodies, &sim.contacts());
    // Each body has the volume of a sphere of diameter D (its equivalent diameter), although
    // its 9 subspheres overlap and hold much more together.
    let body_volume = 3.0 * sphere_volume(0.5 * D);
    let subsphere_volume: f64 = sim.state().radius.iter().map(|&r| sphere_volume(r)).sum();
    assert!(subsphere_volume > 1.2 * body_volume);
    let in_cells: f64 = (0..g.len()).map(|c| s.values()[c] * g.cell_volume(c)).sum();
    eprintln!(
        "bodies: Σ φ V = {in_cells:e} m³, true volume {body_volume:e} m³, subspheres {subsphere_volume:e} m³"
    );
    assert!((in_cells - body_volume).abs() <= 1e-12 * body_volume);
    assert!((s.solid_volume - body_volume).abs() <= 1e-12 * body_volume);
    assert_eq!(s.bodies, 3);
    let d = grainer.derive(
        s.values(),
        &DeriveSettings::for_particles(sim.state(), bodies),
    );
    let theta = d
        .y_profile("theta_x_profile")
        .unwrap_or_else(|| panic!("no profile"));
    let expected = [0.0, 0.5 * PI, PI / 3.0];
    for ((p, _), e) in rods.iter().zip(expected) {
        let iy = g.y_edges.iter().rposition(|&y| y <= p[1]).unwrap_or(0);
        assert!(
            (theta[iy] - e).abs() < 1e-12,
            "θx at y = {}: {} vs {e}",
            p[1],
            theta[iy]
        );
    }
    let mean = d.scalar("theta_x_mean").unwrap_or(f64::NAN);
    assert!(
        (mean - (0.5 + 1.0 / 3.0) * PI / 3.0).abs() < 1e-12,
        "{mean}"
    );
    let settings = DeriveSettings::for_particles(sim.state(), bodies);
    assert!(
        (settings.particle_diameter - D).abs() < 1e-12 * D,
        "{settings:?}"
    );
}
