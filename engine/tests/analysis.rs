//! Coarse-graining checks at the level of the grid and the engine: exact volume
//! shares, lattice packing fraction, conservation, contact stress of a pressed pair and of a
//! wall contact by hand, kinetic stress, rigid bodies' volume and alignment, and the
//! hydrostatic stress of a settled bed.
//!
//! `cargo test --release -p lsc-daemon --test analysis`. Two slow checks are ignored by default
//! (`-- --ignored --nocapture`): the analysis cost on the bench bed and the hydrostatic stress
//! of a bed of rigid rods.

use lsc_engine::analysis::overlap::sphere_prism_overlap_volume;
use lsc_engine::analysis::{
    AveragingSettings, CoarseGrainer, DeriveSettings, Field, FieldSelection, Grid, GridSpec,
    RunningAverage, Sample, SamplingOptions,
};
use lsc_engine::physics::{BodySet, ContactView, Simulation, SphereInit, SphereState};
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::Scene;
use std::f64::consts::PI;
use std::time::Instant;

/// Paper particle diameter, m.
const D: f64 = 8.55e-3;

fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

fn grid(spec: GridSpec) -> Grid {
    spec.build().unwrap_or_else(|e| panic!("grid: {e}"))
}

fn state_of(spheres: &[([f64; 3], [f64; 3], f64)]) -> SphereState {
    let mut s = SphereState::default();
    for &(position, velocity, radius) in spheres {
        s.push(SphereInit {
            position,
            velocity,
            omega: [0.0; 3],
            radius,
            density: 850.0,
            material: 0,
            kinematic: false,
        });
    }
    s
}

fn sample(grid: Grid, fields: &[Field], state: &SphereState, contacts: &[ContactView]) -> Sample {
    let g = CoarseGrainer::new(
        grid,
        fields.iter().copied().collect(),
        SamplingOptions::default(),
    );
    g.sample(0.0, state, &BodySet::default(), contacts)
}

fn derive_one(
    grid: Grid,
    fields: &[Field],
    state: &SphereState,
    contacts: &[ContactView],
) -> lsc_engine::analysis::Derived {
    let g = CoarseGrainer::new(
        grid,
        fields.iter().copied().collect(),
        SamplingOptions::default(),
    );
    let s = g.sample(0.0, state, &BodySet::default(), contacts);
    g.derive(
        s.values(),
        &DeriveSettings::for_particles(state, &BodySet::default()),
    )
}

fn field<'a>(d: &'a lsc_engine::analysis::Derived, name: &str) -> &'a [f64] {
    d.cell_field(name)
        .unwrap_or_else(|| panic!("field {name} missing"))
}

fn scene(toml_text: &str) -> Scene {
    toml::from_str(toml_text).unwrap_or_else(|e| panic!("scene: {e}"))
}

fn simulation(s: &Scene) -> Box<dyn Simulation> {
    build(s, BuildOptions::default())
        .unwrap_or_else(|e| panic!("build: {e}"))
        .simulation
}

#[test]
fn simple_cubic_lattice_has_pi_over_six_in_interior_cells() {
    // Touching spheres on a simple-cubic lattice of spacing d, 3 per x period.
    let (nx, n) = (3, 8);
    let mut spheres = Vec::new();
    for k in 0..nx {
        for j in 0..n {
            for l in 0..n {
                let c = |i: usize| (i as f64 + 0.5) * D;
                spheres.push(([c(k), c(j), c(l)], [0.0; 3], 0.5 * D));
            }
        }
    }
    let state = state_of(&spheres);
    let target = PI / 6.0;
    // Cells of d/2 aligned with the lattice (each a quarter of a unit cell), then cells of d
    // and of 0.7 d shifted by an arbitrary offset (interior cells only: the lattice ends at 0
    // and 8 d).
    for (size, offset, interior_margin) in [
        (0.5 * D, 0.0, 0.0),
        (D, 0.37 * D, D),
        (0.7 * D, 0.21 * D, D),
    ] {
        // A range of whole cells of `size` covering the lattice with a margin.
        let lo = offset - D;
        let hi = lo + ((n as f64 + 2.0) * D / size).ceil() * size;
        let g = grid(GridSpec {
            x_length: nx as f64 * D,
            y_range: [lo, hi],
            z_range: [lo, hi],
            cell_size: [size, size],
            y_periodic: false,
        });
        let d = derive_one(g.clone(), &[Field::PackingFraction], &state, &[]);
        let phi = field(&d, "packing_fraction");
        let mut checked = 0;
        for (c, &p) in phi.iter().enumerate() {
            let (iy, iz) = g.cell(c);
            let inside = |e: &[f64], i: usize| {
                e[i] >= interior_margin && e[i + 1] <= n as f64 * D - interior_margin
            };
            if inside(&g.y_edges, iy) && inside(&g.z_edges, iz) {
                // A cell of size d (any offset) or of d/2 aligned sees exactly π/6; a cell of
                // 0.7 d does not in general, so only the average over a d-periodic block is
                // exact there: check it separately below.
                if size != 0.7 * D {
                    assert!((p - target).abs() <= 1e-12, "size {size} cell {c}: {p}");
                    checked += 1;
                }
            }
        }
        if size == 0.7 * D {
            // 10 cells of 0.7 d span 7 d, a whole number of lattice periods, so the mean over a
            // 10 × 10 block inside the lattice is exactly π/6.
            let first = g.y_edges.iter().position(|&e| e >= 0.0).unwrap_or(0);
            assert!(g.y_edges[first + 10] <= n as f64 * D);
            let mut sum = 0.0;
            for iz in first..first + 10 {
                for iy in first..first + 10 {
                    sum += phi[g.index(iy, iz)];
                }
            }
            let mean = sum / 100.0;
            assert!((mean - target).abs() <= 1e-12, "0.7 d block mean {mean}");
            checked += 1;
        }
        assert!(checked > 0);
    }
}

#[test]
fn packing_fraction_times_cell_volume_sums_to_the_solid_volume() {
    // Random polydisperse spheres, some across the periodic y edge.
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (ly, lz) = (10.0 * D, 8.0 * D);
    let spheres: Vec<_> = (0..400)
        .map(|_| {
            let r = (0.3 + 0.4 * uniform()) * D;
            (
                [
                    uniform() * 5.0 * D,
                    uniform() * ly,
                    r + uniform() * (lz - 2.0 * r),
                ],
                [0.0; 3],
                r,
            )
        })
        .collect();
    let state = state_of(&spheres);
    let total: f64 = spheres.iter().map(|s| sphere_volume(s.2)).sum();
    for size in [0.5 * D, 0.31 * D, 1.7 * D] {
        let g = grid(GridSpec {
            x_length: 5.0 * D,
            y_range: [0.0, ly],
            z_range: [0.0, lz],
            cell_size: [size, size],
            y_periodic: true,
        });
        let s = sample(g.clone(), &[Field::PackingFraction], &state, &[]);
        let sum: f64 = s.values()[..g.len()]
            .iter()
            .enumerate()
            .map(|(c, phi)| phi * g.cell_volume(c))
            .sum();
        let rel = (sum - total).abs() / total;
        eprintln!(
            "cell {:.3} d: Σ φ V = {sum:e} m³ vs {total:e} m³, rel {rel:e}",
            size / D
        );
        assert!(rel <= 1e-13, "rel {rel}");
        assert!((s.solid_volume_in_grid - total).abs() <= 1e-13 * total);
        assert!((s.solid_volume - total).abs() <= 1e-13 * total);
    }
}

#[test]
fn sphere_split_by_cell_corners_gets_exact_shares() {
    let r = 0.5 * D;
    let h = 0.5 * D;
    let spec = GridSpec {
        x_length: 2.0 * D,
        y_range: [0.0, 4.0 * h],
        z_range: [0.0, 4.0 * h],
        cell_size: [h, h],
        y_periodic: false,
    };
    let g = grid(spec);
    let vol = sphere_volume(r);
    let share = |state: &SphereState, iy: usize, iz: usize| {
        let s = sample(g.clone(), &[Field::PackingFraction], state, &[]);
        let c = g.index(iy, iz);
        s.values()[c] * g.cell_volume(c)
    };
    // Centre on the grid node (2h, 2h) with radius h: the four cells meeting there each hold
    // exactly a quarter.
    let at_node = state_of(&[([0.3 * D, 2.0 * h, 2.0 * h], [0.0; 3], r)]);
    let corner_cells = [(1, 1), (2, 1), (1, 2), (2, 2)];
    let first = share(&at_node, 1, 1);
    for (iy, iz) in corner_cells {
        let v = share(&at_node, iy, iz);
        assert!((v - first).abs() <= 1e-15 * vol, "{v} vs {first}");
        assert!(
            (v - 0.25 * vol).abs() <= 1e-14 * vol,
            "{v} vs {}",
            0.25 * vol
        );
    }
    // Off-node: every cell's share equals the closed form for that cell, and they sum to V.
    let off = state_of(&[([0.0, 1.63 * h, 2.41 * h], [0.0; 3], r)]);
    let s = sample(g.clone(), &[Field::PackingFraction], &off, &[]);
    let mut sum = 0.0;
    for c in 0..g.len() {
        let (iy, iz) = g.cell(c);
        let v = s.values()[c] * g.cell_volume(c);
        let expected = sphere_prism_overlap_volume(
            r,
            1.63 * h,
            2.41 * h,
            g.y_edges[iy],
            g.y_edges[iy + 1],
            g.z_edges[iz],
            g.z_edges[iz + 1],
        );
        assert!(
            (v - expected).abs() <= 1e-14 * vol,
            "cell {c}: {v} vs {expected}"
        );
        sum += v;
    }
    assert!((sum - vol).abs() <= 1e-14 * vol);
    // Centre on a cell edge midway between nodes: halves on either side.
    let on_edge = state_of(&[([0.0, 2.0 * h, 2.5 * h], [0.0; 3], 0.5 * h)]);
    let left = share(&on_edge, 1, 2);
    let right = share(&on_edge, 2, 2);
    let half = 0.5 * sphere_volume(0.5 * h);
    assert!((left - half).abs() <= 1e-14 * half && (right - half).abs() <= 1e-14 * half);
}

#[test]
fn kinetic_stress_is_the_mass_weighted_fluctuation_about_the_local_mean() {
    // Two equal spheres in one cell moving at ±u (plus a common drift w): mean w, σᵏ_xx =
    // 2 m u² / V, no other component.
    let (u, w) = (0.3, 0.05);
    let r = 0.4 * D;
    let state = state_of(&[
        ([0.0, 1.0 * D, 1.0 * D], [w + u, 0.0, 0.0], r),
        ([0.0, 2.9 * D, 2.7 * D], [w - u, 0.0, 0.0], r),
    ]);
    let g = grid(GridSpec {
        x_length: 2.0 * D,
        y_range: [0.0, 4.0 * D],
        z_range: [0.0, 4.0 * D],
        cell_size: [4.0 * D, 4.0 * D],
        y_periodic: false,
    });
    let volume = g.cell_volume(0);
    let d = derive_one(g, &[Field::KineticStress], &state, &[]);
    let m = state.mass[0];
    let xx = field(&d, "kinetic_stress_xx")[0];
    assert!((xx - 2.0 * m * u * u / volume).abs() <= 1e-12 * xx, "{xx}");
    assert!((field(&d, "velocity_x")[0] - w).abs() <= 1e-14);
    for other in [
        "kinetic_stress_yy",
        "kinetic_stress_zz",
        "kinetic_stress_xy",
    ] {
        assert_eq!(field(&d, other)[0], 0.0, "{other}");
    }
}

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

#[test]
fn band_and_surface_of_a_synthetic_shear_profile() {
    // A simple-cubic lattice of touching spheres, 24 d wide and 8 layers deep (one layer less
    // within 2 d of the band centre: a depression of one diameter), moving along x with
    // v_x = A erf((y − y_c)/w): the erf fit must find y_c and w (widened a little by the
    // coarse-graining over spheres), the band mask must sit around y_c, h(y) must dip by d.
    let (amplitude, yc, w) = (0.019, 12.0 * D, 3.0 * D);
    let (ny, nz) = (24, 8);
    let mut spheres = Vec::new();
    for k in 0..2 {
        for j in 0..ny {
            let y = (j as f64 + 0.5) * D;
            let layers = if (y - yc).abs() < 2.0 * D { nz - 1 } else { nz };
            for l in 0..layers {
                let v = amplitude * statrs::function::erf::erf((y - yc) / w);
                spheres.push((
                    [(k as f64 + 0.5) * D, y, (l as f64 + 0.5) * D],
                    [v, 0.0, 0.0],
                    0.5 * D,
                ));
            }
        }
    }
    let state = state_of(&spheres);
    let g = grid(GridSpec {
        x_length: 2.0 * D,
        y_range: [0.0, ny as f64 * D],
        z_range: [0.0, (nz + 2) as f64 * D],
        cell_size: [0.5 * D, 0.5 * D],
        y_periodic: false,
    });
    let d = derive_one(g.clone(), &[Field::ShearBand], &state, &[]);
    let centre = d
        .z_profile("band_centre")
        .unwrap_or_else(|| panic!("no centre"));
    let width = d
        .z_profile("band_width")
        .unwrap_or_else(|| panic!("no width"));
    let zc = g.z_centres();
    for iz in 0..g.nz() {
        if zc[iz] < 6.0 * D {
            eprintln!(
                "z = {:.2} d: band centre {:.3} d, width {:.3} d",
                zc[iz] / D,
                centre[iz] / D,
                width[iz] / D
            );
            assert!(
                (centre[iz] - yc).abs() < 1e-6 * D,
                "row {iz}: {}",
                centre[iz]
            );
            assert!(
                (width[iz] / w - 1.0).abs() < 0.05,
                "row {iz}: {}",
                width[iz]
            );
        }
    }
    // Band cells: the mask of the densest rows spans the centre symmetrically.
    let band = field(&d, "shear_band");
    let row = g.nz() / 2 - 1;
    let in_band: Vec<f64> = (0..g.ny())
        .filter(|&iy| band[g.index(iy, row)] > 0.5)
        .map(|iy| g.y_centres()[iy])
        .collect();
    assert!(!in_band.is_empty());
    let mid = 0.5 * (in_band[0] + in_band[in_band.len() - 1]);
    assert!((mid - yc).abs() < 1e-9, "{in_band:?}");
    let h = d
        .y_profile("surface_height")
        .unwrap_or_else(|| panic!("no h(y)"));
    let yc_cells = g.y_centres();
    let far = h[1];
    let near = h[yc_cells.iter().position(|&y| y > yc).unwrap_or(0)];
    eprintln!(
        "surface: {:.3} d far from the band, {:.3} d at it",
        far / D,
        near / D
    );
    assert!(((far - near) / D - 1.0).abs() < 0.05);
    let depression = d.scalar("surface_depression_band").unwrap_or(f64::NAN);
    eprintln!("surface depression at the band: {:.3} d", depression / D);
    assert!(
        depression > 0.5 * D && depression < 1.05 * D,
        "{depression}"
    );
}

/// Footprint of the hydrostatic beds: 12 d × 12 d, periodic in x and y (no side walls, so no
/// wall friction carries weight: the row average of σ_zz must equal the weight above).
/// Side of the square footprint of the sphere bed (periodic in x and y).
const BED_WIDTH: f64 = 12.0 * D;
/// Side of the rod bed's footprint: narrower, so the bed is as deep with half the rods.
const ROD_BED_WIDTH: f64 = 8.0 * D;

/// A bed of `particles` (a `[[generate]]` or `[[fill]]` block without its region, which is the
/// footprint `width` × `width` up to `region_height`) on a floor, with time settings `time` (a
/// `[time]` table), settled for `settle_seconds`.
fn settled_bed(
    particles: &str,
    width: f64,
    region_height: f64,
    time: &str,
    settle_seconds: f64,
) -> Box<dyn Simulation> {
    let l = width;
    let text = format!(
        r#"
        seed = 7
        [domain]
        min = [0.0, 0.0, 0.0]
        max = [{l}, {l}, {top}]
        periodic = [true, true, false]
        gravity = [0.0, 0.0, -9.81]
        {time}
        {particles}
        region_min = [0.0, 0.0, 0.0]
        region_max = [{l}, {l}, {region_height}]
        [[plane]]
        point = [0.0, 0.0, 0.0]
        normal = [0.0, 0.0, 1.0]
        "#,
        top = 40.0 * D,
    );
    let mut sim = simulation(&scene(&text));
    let steps = (settle_seconds / sim.dt()).round() as u64;
    for _ in 0..steps {
        sim.step().unwrap_or_else(|e| panic!("settling: {e}"));
    }
    sim
}

/// Averages σ_zz over 50 samples (2500 steps) of a settled bed and compares its row averages with
/// the weight above per area; returns the worst relative error over rows more than 2 d above
/// the floor and below the highest particle centre, after printing the profile.
fn hydrostatic_error(
    mut sim: Box<dyn Simulation>,
    width: f64,
    label: &str,
    min_rows: usize,
) -> f64 {
    let state = sim.state();
    let bodies = sim.bodies();
    let mobile_mass: f64 = (0..state.len())
        .filter(|&i| !state.kinematic[i])
        .map(|i| state.mass[i])
        .sum::<f64>();
    let body_mass: f64 = bodies.mass.iter().sum();
    let member_mass: f64 = if bodies.is_empty() {
        0.0
    } else {
        state.mass[bodies.first_sphere[0]..].iter().sum()
    };
    let total_mass = mobile_mass - member_mass + body_mass;
    let g_acc = 9.81;
    let kinetic = sim.stats().kinetic_energy;
    // Particle centres: spheres, or the bodies' centres of mass.
    let centres: Vec<(f64, f64)> = if bodies.is_empty() {
        (0..state.len())
            .map(|i| (state.position[i][2], state.mass[i]))
            .collect()
    } else {
        (0..bodies.len())
            .map(|b| (bodies.position[b][2], bodies.mass[b]))
            .collect()
    };
    let top = centres.iter().map(|c| c.0).fold(f64::MIN, f64::max);
    eprintln!(
        "{label}: kinetic energy {kinetic:.3e} J (m g d = {:.3e} J); highest centre {:.2} d",
        total_mass * g_acc * D,
        top / D
    );
    assert!(
        kinetic < 1e-4 * total_mass * g_acc * D,
        "{label}: not settled"
    );

    let l = width;
    let spec = GridSpec {
        x_length: l,
        y_range: [0.0, l],
        z_range: [0.0, top + 3.0 * D],
        cell_size: [0.5 * D, 0.5 * D],
        y_periodic: true,
    };
    let fields = FieldSelection::from_iter([Field::Stress, Field::PackingFraction]);
    let grainer = CoarseGrainer::new(grid(spec), fields, SamplingOptions::default());
    let settings = AveragingSettings {
        start_time: 0.0,
        end_time: f64::INFINITY,
        sample_every_steps: 50,
        batch_duration: 0.01,
    };
    let derive = DeriveSettings::for_particles(state, bodies);
    let mut average =
        RunningAverage::new(grainer, settings, derive).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..2500 {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        average.observe(sim.as_ref());
    }
    let a = average.averages();
    assert_eq!(a.samples, 50);
    let g = &a.grid;
    let (ny, nz) = (g.ny(), g.nz());
    let area = l * l;
    let szz = a
        .cell_field("stress_zz")
        .unwrap_or_else(|| panic!("no stress"));
    let phi = a
        .cell_field("packing_fraction")
        .unwrap_or_else(|| panic!("no φ"));
    // Weight above height z per area, centre based: what momentum balance gives exactly for
    // branch paths between particle centres in a static packing. For spheres also volume based
    // (each sphere's mass times the fraction of its volume above z, a spherical cap), the
    // physical "weight of the material above".
    let state = sim.state();
    let spheres_only = sim.bodies().is_empty();
    let weight_above = |z: f64| -> (f64, f64) {
        let (mut by_volume, mut by_centre) = (0.0, 0.0);
        if spheres_only {
            for i in 0..state.len() {
                let (zi, r, m) = (state.position[i][2], state.radius[i], state.mass[i]);
                let t = ((z - zi) / r).clamp(-1.0, 1.0);
                let cap = PI / 3.0 * (1.0 - t).powi(2) * (2.0 + t) / (4.0 * PI / 3.0);
                by_volume += m * g_acc * cap;
            }
        }
        let bodies = sim.bodies();
        let centres = if spheres_only {
            (0..state.len())
                .map(|i| (state.position[i][2], state.mass[i]))
                .collect::<Vec<_>>()
        } else {
            (0..bodies.len())
                .map(|b| (bodies.position[b][2], bodies.mass[b]))
                .collect()
        };
        for (zi, m) in centres {
            if zi > z {
                by_centre += m * g_acc;
            }
        }
        (by_volume / area, by_centre / area)
    };
    let mut worst: f64 = 0.0;
    let mut worst_centre: f64 = 0.0;
    let mut rows = 0;
    eprintln!("  z/d     φ      σzz (Pa)   W_vol/A (Pa)  err     W_centre/A  err   ±(batch se)");
    for iz in 0..nz {
        let (z0, z1) = (g.z_edges[iz], g.z_edges[iz + 1]);
        let row: Vec<usize> = (0..ny).map(|iy| g.index(iy, iz)).collect();
        let mean = |v: &[f64]| row.iter().map(|&c| v[c]).sum::<f64>() / ny as f64;
        let sigma = mean(&szz.value);
        let se = (row
            .iter()
            .map(|&c| szz.standard_error[c].powi(2))
            .sum::<f64>())
        .sqrt()
            / ny as f64;
        // Row averages of the weight profiles (midpoint rule, 32 points).
        let (mut wv, mut wc) = (0.0, 0.0);
        for k in 0..32 {
            let (v, c) = weight_above(z0 + (k as f64 + 0.5) / 32.0 * (z1 - z0));
            wv += v / 32.0;
            wc += c / 32.0;
        }
        let (ev, ec) = (sigma / wv - 1.0, sigma / wc - 1.0);
        let away = z0 >= 2.0 * D && z1 <= top - 2.0 * D;
        eprintln!(
            "{:6.2} {:6.3} {:10.3} {:10.3} {:+7.2}% {:10.3} {:+7.2}% {:8.3}{}",
            0.5 * (z0 + z1) / D,
            mean(&phi.value),
            sigma,
            wv,
            100.0 * ev,
            wc,
            100.0 * ec,
            se,
            if away { "  *" } else { "" }
        );
        if away {
            rows += 1;
            worst = worst.max(if spheres_only { ev.abs() } else { ec.abs() });
            worst_centre = worst_centre.max(ec.abs());
        }
    }
    eprintln!(
        "{label}: rows 2 d away from floor and surface (*): {rows}, worst |σzz/W − 1| = {:.2} % \
         ({}), {:.2} % (centre based)",
        100.0 * worst,
        if spheres_only {
            "volume based"
        } else {
            "centre based"
        },
        100.0 * worst_centre
    );
    assert!(rows >= min_rows, "{label}: bed too shallow: {rows} rows");
    worst
}

#[test]
fn settled_bed_of_spheres_has_hydrostatic_vertical_stress() {
    let start = Instant::now();
    let sim = settled_bed(
        &format!(
            r#"[[generate]]
            count = 2500
            diameter = {D}
            arrangement = "lattice""#
        ),
        BED_WIDTH,
        40.0 * D,
        "[time]\ndt = 2.0e-5\nimpact_speed = 0.5",
        0.8,
    );
    eprintln!(
        "settled 2500 spheres for 0.8 s in {:.1} s wall",
        start.elapsed().as_secs_f64()
    );
    let worst = hydrostatic_error(sim, BED_WIDTH, "spheres", 15);
    assert!(worst <= 0.03, "hydrostatic error {worst}");
}

#[test]
fn settled_bed_of_rods_has_hydrostatic_vertical_stress() {
    // AR = 3 rods of 5 overlapping subspheres: the stress of rigid bodies (contact legs to the
    // centres of mass) must balance their weight as for spheres, within 1 %.
    let start = Instant::now();
    let sim = settled_bed(
        &format!(
            r#"[[fill]]
            count = 540
            shape = {{ aspect_ratio = 3.0, layout = "overlapping", subspheres = 5 }}
            equivalent_diameter = {D}"#
        ),
        ROD_BED_WIDTH,
        25.0 * D,
        "[time]\ndt = \"auto\"",
        1.0,
    );
    eprintln!(
        "settled 540 rods for 1.0 s in {:.1} s wall",
        start.elapsed().as_secs_f64()
    );
    let worst = hydrostatic_error(sim, ROD_BED_WIDTH, "rods", 5);
    assert!(worst <= 0.01, "hydrostatic error {worst}");
}

/// Prints the cost of sampling `sim` for several field selections against its step time
/// (measured over `steps` steps first), at the default sampling interval.
fn print_analysis_cost(label: &str, sim: &mut dyn Simulation, grid_spec: GridSpec, steps: u64) {
    let t = Instant::now();
    for _ in 0..steps {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let step_seconds = t.elapsed().as_secs_f64() / steps as f64;
    let g = grid(grid_spec);
    eprintln!(
        "{label}: {} mobile spheres, {} contacts, grid {} × {} cells of {:.2} d, step {:.3} ms",
        sim.state().mobile_count(),
        sim.stats().contacts,
        g.ny(),
        g.nz(),
        (g.y_edges[1] - g.y_edges[0]) / D,
        1e3 * step_seconds
    );
    let repeats = 20;
    let t = Instant::now();
    for _ in 0..repeats {
        std::hint::black_box(sim.contacts());
    }
    let contacts_seconds = t.elapsed().as_secs_f64() / repeats as f64;
    eprintln!(
        "  engine contact list (Simulation::contacts): {:.3} ms",
        1e3 * contacts_seconds
    );
    let every = AveragingSettings::default().sample_every_steps;
    for (what, fields) in [
        (
            "packing fraction only",
            FieldSelection::from_iter([Field::PackingFraction]),
        ),
        (
            "velocity + strain rate",
            FieldSelection::from_iter([Field::StrainRate]),
        ),
        (
            "contact stress only",
            FieldSelection::from_iter([Field::ContactStress]),
        ),
        (
            "stress (all of it)",
            FieldSelection::from_iter([Field::Stress]),
        ),
        ("all fields", FieldSelection::all()),
    ] {
        let grainer = CoarseGrainer::new(g.clone(), fields, SamplingOptions::default());
        // Sample at every call (the simulation is not stepped; equal times are accepted).
        let settings = AveragingSettings {
            sample_every_steps: 1,
            ..AveragingSettings::default()
        };
        let derive = DeriveSettings::for_particles(sim.state(), sim.bodies());
        let mut average =
            RunningAverage::new(grainer, settings, derive).unwrap_or_else(|e| panic!("{e}"));
        let t = Instant::now();
        for _ in 0..repeats {
            assert!(average.observe(&*sim));
        }
        let observe_seconds = t.elapsed().as_secs_f64() / repeats as f64;
        let t = Instant::now();
        std::hint::black_box(average.averages());
        let averages_seconds = t.elapsed().as_secs_f64();
        eprintln!(
            "  {what:24}: one sample {:.3} ms = {:.2} steps -> {:.2} % of the step time at one \
             sample per {every} steps; averages() {:.2} ms",
            1e3 * observe_seconds,
            observe_seconds / step_seconds,
            100.0 * observe_seconds / step_seconds / every as f64,
            1e3 * averages_seconds,
        );
    }
}

#[test]
#[ignore = "timing on the 4318-grain bench bed and paper AR = 5 cell (minutes); run with --ignored --nocapture"]
fn analysis_cost_on_the_bench_bed_and_the_paper_cell() {
    let scene =
        lsc_engine::scene::anchors::bench_scene(lsc_engine::scene::anchors::REFERENCE_SPHERES);
    let mut sim = simulation(&scene);
    let settle = (lsc_engine::scene::anchors::BENCH_SETTLE_TIME / sim.dt()).round() as u64;
    for _ in 0..settle {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
    }
    print_analysis_cost(
        "bench bed of spheres (settled)",
        sim.as_mut(),
        GridSpec::for_scene(&scene, None),
        2000,
    );
    // The paper's AR = 5 cell right after filling (few contacts yet: the contact part is a lower
    // bound there).
    let preset = lsc_engine::scene::presets::preset("paper-ar5-overlap")
        .unwrap_or_else(|names| panic!("no preset paper-ar5-overlap among {names:?}"));
    let mut sim = simulation(&preset.scene);
    print_analysis_cost(
        "paper AR = 5 cell (just filled)",
        sim.as_mut(),
        GridSpec::for_scene(&preset.scene, None),
        200,
    );
}
