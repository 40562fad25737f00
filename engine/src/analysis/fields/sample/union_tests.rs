//! The union shares of multisphere bodies against Monte Carlo and against the true solid
//! volume inside the grid.

use super::*;
use crate::analysis::grid::{Grid, GridSpec};
use crate::analysis::overlap::sphere_prism_overlap_volume;
use crate::analysis::piece::rectangle_volume;
use crate::shape::{Layout, ShapeSpec, ShapeTemplate};

/// splitmix64: deterministic pseudo-random numbers.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn axis(&mut self) -> [f64; 3] {
        loop {
            let v = [
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            ];
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n > 0.1 && n <= 1.0 {
                return v.map(|x| x / n);
            }
        }
    }
}

/// Equivalent diameter of the test bodies, m.
const D: f64 = 0.01;

/// Shapes of the paper's AR range in both layouts.
fn shapes() -> Vec<ShapeTemplate> {
    use Layout::{Overlapping, Touching};
    [
        (1.2, Overlapping, 2),
        (1.6, Overlapping, 2),
        (2.0, Overlapping, 3),
        (3.0, Overlapping, 5),
        (4.0, Overlapping, 7),
        (5.0, Overlapping, 9),
        (2.0, Touching, 2),
        (3.0, Touching, 3),
        (5.0, Touching, 5),
    ]
    .into_iter()
    .map(|(aspect_ratio, layout, subspheres)| {
        let spec = ShapeSpec {
            aspect_ratio,
            layout,
            subspheres,
        };
        ShapeTemplate::new(spec, D).unwrap_or_else(|e| panic!("{e}"))
    })
    .collect()
}

/// The subspheres of `shape` centred at `centre` along `axis`, as a state.
fn posed(shape: &ShapeTemplate, centre: [f64; 3], axis: [f64; 3]) -> SphereState {
    let mut state = SphereState::default();
    let r = 0.5 * shape.subsphere_diameter;
    for o in &shape.offsets {
        state
            .position
            .push([0, 1, 2].map(|a| centre[a] + o[0] * axis[a]));
        state.radius.push(r);
    }
    state
}

/// A grid of cells of `D / 2` around `centre` that leaves out a band on some sides, so that
/// grains are cut by its edges.
fn cutting_grid(rng: &mut Rng, centre: [f64; 3], reach: f64) -> Grid {
    let side = |c: f64, rng: &mut Rng| {
        let lo = c - reach * rng.range(0.3, 1.2);
        let hi = c + reach * rng.range(0.3, 1.2);
        [lo, hi]
    };
    let y_range = side(centre[1], rng);
    let z_range = side(centre[2], rng);
    GridSpec {
        x_length: 1.0,
        y_range,
        z_range,
        cell_size: [0.5 * D, 0.5 * D],
        y_periodic: false,
    }
    .build()
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Cell volumes of the union per cell and its total, m³.
fn union_per_cell(grid: &Grid, state: &SphereState) -> (Vec<f64>, f64) {
    let mut shares = Vec::new();
    let volume = union_shares(
        grid,
        state,
        0..state.radius.len(),
        &mut UnionScratch::default(),
        &mut shares,
    );
    let mut cells = vec![0.0; grid.len()];
    for (c, v) in shares {
        assert!(v > 0.0, "cell {c}: {v}");
        cells[c as usize] += v;
    }
    (cells, volume)
}

#[test]
fn union_shares_match_monte_carlo_cell_by_cell() {
    // Points uniform in the bodies' bounding box, counted per cell where they fall inside a
    // subsphere; every cell's share must be within 5 standard errors of the count. The old
    // scaled-subsphere shares are measured alongside (they fail for overlapping layouts).
    let mut rng = Rng(2016);
    let samples = 1_000_000;
    for shape in shapes() {
        let mut worst = (0.0_f64, 0.0_f64);
        for _ in 0..2 {
            let centre = [0.0, rng.range(-D, D), rng.range(-D, D)];
            let axis = rng.axis();
            let state = posed(&shape, centre, axis);
            let grid = cutting_grid(&mut rng, centre, 0.5 * shape.length);
            let (cells, volume) = union_per_cell(&grid, &state);
            assert!((volume - shape.volume).abs() < 1e-13 * shape.volume);
            let r = 0.5 * shape.subsphere_diameter;
            let (lo, hi) = state.position.iter().fold(
                ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
                |(lo, hi), p| {
                    (
                        [0, 1, 2].map(|a| lo[a].min(p[a] - r)),
                        [0, 1, 2].map(|a| hi[a].max(p[a] + r)),
                    )
                },
            );
            let box_volume: f64 = (0..3).map(|a| hi[a] - lo[a]).product();
            let mut counts = vec![0u64; grid.len()];
            for _ in 0..samples {
                let p = [0, 1, 2].map(|a| rng.range(lo[a], hi[a]));
                let inside = state
                    .position
                    .iter()
                    .any(|c| (0..3).map(|a| (p[a] - c[a]).powi(2)).sum::<f64>() < r * r);
                if inside && let Some(c) = grid.locate(p[1], p[2]) {
                    counts[c] += 1;
                }
            }
            // The old shares: every subsphere scaled by V_union / Σ V_sub.
            let subspheres: f64 = state.radius.iter().map(|&r| sphere_volume(r)).sum();
            for c in 0..grid.len() {
                let (iy, iz) = grid.cell(c);
                let (y0, y1) = (grid.y_edges[iy], grid.y_edges[iy + 1]);
                let (z0, z1) = (grid.z_edges[iz], grid.z_edges[iz + 1]);
                let old: f64 = state
                    .position
                    .iter()
                    .map(|p| sphere_prism_overlap_volume(r, p[1], p[2], y0, y1, z0, z1))
                    .sum::<f64>()
                    * shape.volume
                    / subspheres;
                let p = cells[c] / box_volume;
                let expected = samples as f64 * p;
                let sigma = (samples as f64 * p * (1.0 - p)).sqrt().max(1.0);
                let z_new = (counts[c] as f64 - expected) / sigma;
                let z_old = (counts[c] as f64 - samples as f64 * old / box_volume) / sigma;
                worst = (worst.0.max(z_new.abs()), worst.1.max(z_old.abs()));
                assert!(
                    z_new.abs() < 5.0,
                    "AR {} {:?} cell {c}: {} vs Monte Carlo {} ({z_new:.1} σ)",
                    shape.aspect_ratio,
                    shape.layout,
                    expected,
                    counts[c]
                );
            }
        }
        eprintln!(
            "AR {} {:?} n {}: worst cell {:.1} σ from Monte Carlo (old scaled shares {:.1} σ)",
            shape.aspect_ratio, shape.layout, shape.subspheres, worst.0, worst.1
        );
    }
}

#[test]
fn union_shares_sum_to_the_true_solid_volume_inside_the_grid() {
    // Σ_cells φ V against the union's volume inside the grid computed on its own: the spheres
    // in closed form over the grid's rectangle minus each cap over it with 64 points per part.
    // Random poses, every shape, grids that cut the grains or cover them.
    let mut rng = Rng(11);
    let mut worst: f64 = 0.0;
    for shape in shapes() {
        for pose in 0..40 {
            let centre = [rng.range(-D, D), rng.range(-D, D), rng.range(-D, D)];
            let axis = rng.axis();
            let state = posed(&shape, centre, axis);
            let grid = cutting_grid(&mut rng, centre, 0.5 * shape.length);
            let (cells, volume) = union_per_cell(&grid, &state);
            let in_grid: f64 = cells.iter().sum();
            let y = [grid.y_edges[0], grid.y_edges[grid.ny()]];
            let z = [grid.z_edges[0], grid.z_edges[grid.nz()]];
            let r = 0.5 * shape.subsphere_diameter;
            let mut truth: f64 = state
                .position
                .iter()
                .map(|p| sphere_prism_overlap_volume(r, p[1], p[2], y[0], y[1], z[0], z[1]))
                .sum();
            for k in 1..state.position.len() {
                let s = shape.spacing;
                if s >= 2.0 * r {
                    continue;
                }
                let (ci, cj) = (state.position[k - 1], state.position[k]);
                for cap in [
                    SpherePiece::new(ci, r, axis, [0.5 * s, r]),
                    SpherePiece::new(cj, r, axis, [-r, -0.5 * s]),
                ]
                .into_iter()
                .flatten()
                {
                    truth -= rectangle_volume(&cap, y, z, 64);
                }
            }
            let e = (in_grid - truth).abs() / volume;
            worst = worst.max(e);
            assert!(
                e < 1e-10,
                "AR {} {:?} pose {pose}: Σ φ V {in_grid:e} vs {truth:e} ({e:e})",
                shape.aspect_ratio,
                shape.layout
            );
            assert!(in_grid <= volume * (1.0 + 1e-14));
        }
    }
    eprintln!("Σ φ V against the union inside the grid: worst {worst:e} of the body's volume");
}

#[test]
fn bodies_across_a_periodic_y_edge_keep_their_union_volume() {
    let mut rng = Rng(3);
    for shape in shapes() {
        let grid = GridSpec {
            x_length: 1.0,
            y_range: [0.0, 4.0 * D],
            z_range: [-3.0 * D, 3.0 * D],
            cell_size: [0.5 * D, 0.5 * D],
            y_periodic: true,
        }
        .build()
        .unwrap_or_else(|e| panic!("{e}"));
        for _ in 0..10 {
            let centre = [0.0, rng.range(-0.5 * D, 0.5 * D), rng.range(-D, D)];
            let state = posed(&shape, centre, rng.axis());
            let (cells, volume) = union_per_cell(&grid, &state);
            let in_grid: f64 = cells.iter().sum();
            assert!(
                (in_grid - shape.volume).abs() < 1e-12 * shape.volume,
                "{in_grid} vs {}",
                shape.volume
            );
            assert!((volume - shape.volume).abs() < 1e-13 * shape.volume);
        }
    }
}

/// Σ φ V of the demo against the rods' true solid volume inside the grid, old scaled shares
/// and union shares (the measurement of the coarse-graining's cost): the demo cell filled and settled for
/// `LSC_DEMO_SETTLE` s (default 0.2).
/// `cargo test --release -p lsc-daemon --lib demo_solid_volume -- --ignored --nocapture`
#[test]
#[ignore = "settles the demo cell (a minute in release)"]
fn demo_solid_volume_in_the_grid() {
    use crate::analysis::fields::{CoarseGrainer, Field, FieldSelection};
    use crate::scene::{BuildOptions, build, presets};
    let scene = presets::preset("demo").expect("demo preset").scene;
    let mut sim = build(&scene, BuildOptions::default())
        .expect("demo builds")
        .simulation;
    let settle: f64 = std::env::var("LSC_DEMO_SETTLE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.2);
    let steps = (settle / sim.dt()).round() as u64;
    for _ in 0..steps {
        sim.step().expect("a stable settling run");
    }
    let grid = GridSpec::for_scene(&scene, None)
        .build()
        .unwrap_or_else(|e| panic!("{e}"));
    let grainer = CoarseGrainer::new(
        grid.clone(),
        FieldSelection::from_iter([Field::PackingFraction]),
        SamplingOptions::default(),
    );
    let (state, bodies) = (sim.state(), sim.bodies());
    let sample = grainer.sample(0.0, state, bodies, &[]);
    let new: f64 = (0..grid.len())
        .map(|c| sample.values()[c] * grid.cell_volume(c))
        .sum();
    let y = [grid.y_edges[0], grid.y_edges[grid.ny()]];
    let z = [grid.z_edges[0], grid.z_edges[grid.nz()]];
    let (mut truth, mut old) = (0.0, 0.0);
    for b in 0..bodies.len() {
        let members = bodies.first_sphere[b]..bodies.first_sphere[b + 1];
        let in_grid = |i: usize| {
            let (p, r) = (state.position[i], state.radius[i]);
            sphere_prism_overlap_volume(r, p[1], p[2], y[0], y[1], z[0], z[1])
        };
        let spheres: f64 = members.clone().map(in_grid).sum();
        let member_mass: f64 = state.mass[members.clone()].iter().sum();
        old += spheres * bodies.mass[b] / member_mass;
        truth += spheres;
        for k in members.start + 1..members.end {
            let (ci, cj) = (state.position[k - 1], state.position[k]);
            let r = state.radius[k];
            let gap = sub(cj, ci);
            let d = (gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2]).sqrt();
            let axis = gap.map(|g| g / d);
            for cap in [
                SpherePiece::new(ci, r, axis, [0.5 * d, r]),
                SpherePiece::new(cj, r, axis, [-r, -0.5 * d]),
            ]
            .into_iter()
            .flatten()
            {
                truth -= rectangle_volume(&cap, y, z, 64);
            }
        }
    }
    eprintln!(
        "demo after {settle} s, {} rods: true solid volume inside the grid {truth:e} m³ \
         (all rods {:e} m³); Σ φ V old {old:e} (rel. error {:e}), new {new:e} (rel. error {:e})",
        bodies.len(),
        sample.solid_volume,
        (old - truth) / truth,
        (new - truth) / truth
    );
    assert!(((new - truth) / truth).abs() < 1e-10);
}
