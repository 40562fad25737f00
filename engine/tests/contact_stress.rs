//! The contact stress by hand: a pressed pair (f ⊗ r / V) and a wall contact (the segment from
//! the contact point to the centre).

mod analysis_support;

use analysis_support::*;
use lsc_engine::analysis::{Field, GridSpec};
use lsc_engine::physics::{ContactView, SphereState};

/// Two spheres of diameter d pressed together along `separation` (overlap ~2 % of R), no
/// gravity, in a box periodic in x: the engine's contact list and state.
fn pressed_pair(first: [f64; 3], separation: [f64; 3]) -> (SphereState, Vec<ContactView>) {
    // Wrapped into the periodic x range [0, 0.06) m.
    let second = [
        (first[0] + separation[0]).rem_euclid(0.06),
        first[1] + separation[1],
        first[2] + separation[2],
    ];
    let text = format!(
        r#"
        [domain]
        min = [0.0, 0.0, 0.0]
        max = [0.06, 0.06, 0.06]
        periodic = [true, false, false]
        [[sphere]]
        diameter = {D}
        position = [{}, {}, {}]
        [[sphere]]
        diameter = {D}
        position = [{}, {}, {}]
        "#,
        first[0], first[1], first[2], second[0], second[1], second[2]
    );
    let sim = simulation(&scene(&text));
    (sim.state().clone(), sim.contacts())
}

#[test]
fn contact_stress_of_a_pressed_pair_matches_f_times_r_over_v() {
    let gap = 0.99 * D;
    // (a) Pair along z, both centres inside one big cell: σᶜ = f ⊗ r / V_cell there.
    // (b) The same pair in cells of d/2: shared by the segment's length in each cell.
    // (c) A pair touching across the periodic x edge, oblique in y–z: no y–z shift of the
    //     branch, shares along the true (minimum-image) segment.
    let sep_oblique = [-0.6 * gap, 0.48 * gap, 0.64 * gap];
    let cases = [
        ([0.03, 0.03, 0.02], [0.0, 0.0, gap], 0.06),
        ([0.03, 0.0301, 0.0203], [0.0, 0.0, gap], 0.5 * D),
        ([0.002, 0.021, 0.0203], sep_oblique, 0.5 * D),
    ];
    for (n, (first, sep, cell)) in cases.into_iter().enumerate() {
        let (state, contacts) = pressed_pair(first, sep);
        let pairs: Vec<_> = contacts.iter().filter(|c| c.partner.is_some()).collect();
        assert_eq!(pairs.len(), 1, "case {n}: {contacts:?}");
        let c = pairs[0];
        // Repulsive and along the branch: compression.
        let dot: f64 = (0..3).map(|a| c.force[a] * c.branch[a]).sum();
        assert!(
            dot > 0.0,
            "case {n}: force {:?} branch {:?}",
            c.force,
            c.branch
        );
        let g = grid(GridSpec {
            x_length: 0.06,
            y_range: [0.0, 0.06],
            z_range: [0.0, 0.06],
            cell_size: [cell, cell],
            y_periodic: false,
        });
        let d = derive_one(g.clone(), &[Field::ContactStress], &state, &contacts);
        // Segment from the partner's image to the sphere, in y–z.
        let ri = state.position[c.sphere];
        let p = [ri[1] - c.branch[1], ri[2] - c.branch[2]];
        let q = [ri[1], ri[2]];
        let names = ["x", "y", "z"];
        let mut sum = [0.0; 9];
        let mut cells_hit = 0;
        for cell_index in 0..g.len() {
            let (iy, iz) = g.cell(cell_index);
            let fraction = lsc_engine::analysis::overlap::segment_rectangle_overlap_fraction(
                p,
                q,
                g.y_edges[iy],
                g.y_edges[iy + 1],
                g.z_edges[iz],
                g.z_edges[iz + 1],
            );
            if fraction > 0.0 {
                cells_hit += 1;
            }
            let v = g.cell_volume(cell_index);
            for a in 0..3 {
                for b in 0..3 {
                    let name = format!("contact_stress_{}{}", names[a], names[b]);
                    let got = field(&d, &name)[cell_index];
                    let by_hand = fraction * c.force[a] * c.branch[b] / v;
                    let scale = (c.force[a] * c.branch[b]).abs().max(1e-300) / v;
                    assert!(
                        (got - by_hand).abs() <= 1e-12 * scale.max(got.abs()),
                        "case {n} cell {cell_index} {name}: {got} vs {by_hand}"
                    );
                    sum[3 * a + b] += got * v;
                }
            }
        }
        // The shares add up to the whole f ⊗ r.
        for a in 0..3 {
            for b in 0..3 {
                let whole = c.force[a] * c.branch[b];
                assert!((sum[3 * a + b] - whole).abs() <= 1e-12 * whole.abs().max(1e-30));
            }
        }
        let zz = (0..g.len())
            .map(|k| field(&d, "contact_stress_zz")[k])
            .fold(0.0, f64::max);
        assert!(zz > 0.0, "case {n}: compression must be positive");
        eprintln!(
            "case {n}: |f| = {:.4e} N, branch {:?} m, {cells_hit} cells share it",
            c.force.iter().map(|f| f * f).sum::<f64>().sqrt(),
            c.branch
        );
        assert!(if n == 0 {
            cells_hit == 1
        } else {
            cells_hit >= 2
        });
    }
}

#[test]
fn wall_contact_uses_the_segment_from_the_contact_point_to_the_centre() {
    let r = 0.5 * D;
    let text = format!(
        r#"
        [domain]
        min = [0.0, 0.0, 0.0]
        max = [0.06, 0.06, 0.06]
        periodic = [true, false, false]
        [[sphere]]
        diameter = {D}
        position = [0.03, 0.03, {}]
        [[plane]]
        point = [0.0, 0.0, 0.0]
        normal = [0.0, 0.0, 1.0]
        "#,
        0.99 * r
    );
    let sim = simulation(&scene(&text));
    let contacts = sim.contacts();
    assert_eq!(contacts.len(), 1);
    let c = contacts[0];
    assert_eq!(c.partner, None);
    // Cells of about r/2 in z: the segment from the contact point (z = 0) to the centre
    // (z = 0.99 r) is shared between the first two cells by its length in each.
    let g = grid(GridSpec {
        x_length: 0.06,
        y_range: [0.0, 0.06],
        z_range: [0.0, 24.0 * r],
        cell_size: [0.06, 0.5 * r],
        y_periodic: false,
    });
    let d = derive_one(g.clone(), &[Field::ContactStress], sim.state(), &contacts);
    let zz = field(&d, "contact_stress_zz");
    let whole = c.force[2] * c.branch[2];
    assert!(whole > 0.0, "floor pushes up, branch points up");
    let v = g.cell_volume(0);
    let (z0, z1, z2) = (g.z_edges[0], g.z_edges[1], g.z_edges[2]);
    let centre = 0.99 * r;
    assert!(z1 < centre && centre < z2 && z0 == 0.0);
    let expected = [
        z1 / centre * whole / v,
        (centre - z1) / centre * whole / v,
        0.0,
    ];
    for (k, e) in expected.iter().enumerate() {
        let got = zz[g.index(0, k)];
        assert!(
            (got - e).abs() <= 1e-12 * whole / v,
            "cell {k}: {got} vs {e}"
        );
    }
}
