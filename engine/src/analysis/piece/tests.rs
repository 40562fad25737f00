use super::quadrature::{gauss_legendre, substituted_rule};
use super::*;
use crate::analysis::overlap::sphere_prism_overlap_volume;

/// splitmix64: deterministic pseudo-random numbers.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A random unit vector; one in four is a coordinate axis or lies in a coordinate plane
    /// (the degenerate orientations of the slices).
    pub(crate) fn axis(&mut self) -> [f64; 3] {
        let mut v = loop {
            let v = [
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            ];
            let n = v.iter().map(|x| x * x).sum::<f64>();
            if n > 0.01 && n <= 1.0 {
                break v;
            }
        };
        if self.unit() < 0.25 {
            let k = (self.unit() * 3.0) as usize;
            if self.unit() < 0.5 {
                v = [0.0; 3];
                v[k] = if self.unit() < 0.5 { 1.0 } else { -1.0 };
            } else {
                v[k] = 0.0;
            }
        }
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.map(|x| x / n)
    }
}

/// [`piece_block_overlap_volumes`] of a piece on its own (no prepared cut).
fn block_volumes(
    piece: &SpherePiece,
    y_edges: &[f64],
    z_edges: &[f64],
    nodes: &mut Vec<f64>,
    volumes: &mut Vec<f64>,
) {
    let extents = [piece.extent(1), piece.extent(2)];
    piece_block_overlap_volumes(
        std::slice::from_ref(piece),
        None,
        &[extents],
        y_edges,
        z_edges,
        nodes,
        volumes,
    );
}

/// Edges of `n` cells of size `h` starting at `start`.
fn edges(start: f64, h: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| start + i as f64 * h).collect()
}

#[test]
fn gauss_legendre_integrates_polynomials_of_degree_below_2n() {
    for n in [1, 2, 5, 16, 64] {
        let rule = gauss_legendre(n);
        for degree in 0..2 * n {
            let exact = if degree % 2 == 1 {
                0.0
            } else {
                2.0 / (degree as f64 + 1.0)
            };
            let sum: f64 = rule.iter().map(|&(x, w)| w * x.powi(degree as i32)).sum();
            assert!((sum - exact).abs() < 1e-13, "n {n} degree {degree}: {sum}");
        }
    }
}

#[test]
fn a_whole_sphere_as_a_piece_matches_the_closed_form_in_every_cell() {
    // The slab [−R, R] leaves the sphere whole, so every cell's share must equal the
    // independent closed form of `overlap`, for any axis: this exercises the slice geometry
    // (segments, wedges, corner events, degenerate axes) everywhere.
    let mut rng = Rng(5);
    let (mut nodes, mut volumes) = (Vec::new(), Vec::new());
    let mut worst: f64 = 0.0;
    for _ in 0..400 {
        let r = rng.range(0.5, 2.0);
        let c = [
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ];
        let piece = SpherePiece::new(c, r, rng.axis(), [-r, r]).expect("piece");
        let h = rng.range(0.2, 1.5) * r;
        let n = (2.0 * r / h).ceil() as usize + 2;
        let y = edges(c[1] - r - rng.range(0.0, h), h, n);
        let z = edges(c[2] - r - rng.range(0.0, h), h, n);
        block_volumes(&piece, &y, &z, &mut nodes, &mut volumes);
        let whole = piece.volume();
        for j in 0..n {
            for i in 0..n {
                let exact =
                    sphere_prism_overlap_volume(r, c[1], c[2], y[i], y[i + 1], z[j], z[j + 1]);
                let e = (volumes[j * n + i] - exact).abs() / whole;
                worst = worst.max(e);
                assert!(e < 1e-11, "axis {:?} cell ({i}, {j}): {e:e}", piece.axis);
            }
        }
    }
    eprintln!("whole sphere as a piece: worst cell error {worst:e} of the sphere's volume");
}

#[test]
fn pieces_of_a_sphere_cut_by_parallel_planes_add_up_to_it_in_every_cell() {
    // Three slabs of one sphere are disjoint and fill it: their cell shares must add up to the
    // closed-form sphere share, which tests the caps' flat faces.
    let mut rng = Rng(17);
    let (mut nodes, mut volumes) = (Vec::new(), Vec::new());
    let mut worst: f64 = 0.0;
    for _ in 0..400 {
        let r = rng.range(0.5, 2.0);
        let c = [0.0, rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        let axis = rng.axis();
        let mut cuts = [rng.range(-r, r), rng.range(-r, r)];
        cuts.sort_by(f64::total_cmp);
        let h = rng.range(0.2, 1.5) * r;
        let n = (2.0 * r / h).ceil() as usize + 2;
        let y = edges(c[1] - r - rng.range(0.0, h), h, n);
        let z = edges(c[2] - r - rng.range(0.0, h), h, n);
        let mut sum = vec![0.0; n * n];
        let mut total = 0.0;
        for slab in [[-r, cuts[0]], [cuts[0], cuts[1]], [cuts[1], r]] {
            let Some(piece) = SpherePiece::new(c, r, axis, slab) else {
                continue;
            };
            total += piece.volume();
            block_volumes(&piece, &y, &z, &mut nodes, &mut volumes);
            sum.iter_mut().zip(&volumes).for_each(|(s, v)| *s += v);
        }
        let whole = 4.0 / 3.0 * PI * r * r * r;
        assert!((total - whole).abs() < 1e-14 * whole);
        for j in 0..n {
            for i in 0..n {
                let exact =
                    sphere_prism_overlap_volume(r, c[1], c[2], y[i], y[i + 1], z[j], z[j + 1]);
                let e = (sum[j * n + i] - exact).abs() / whole;
                worst = worst.max(e);
                assert!(
                    e < 1e-11,
                    "axis {axis:?} cuts {cuts:?} cell ({i}, {j}): {e:e}"
                );
            }
        }
    }
    eprintln!("split sphere: worst cell error {worst:e} of the sphere's volume");
}

#[test]
fn piece_node_values_converge() {
    // The production rule against 64 points per part, on caps of random poses and nodes.
    let mut rng = Rng(23);
    let fine = substituted_rule(64);
    let coarse = substituted_rule(10);
    let (mut worst, mut worst_coarse, mut closed_form): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for _ in 0..4000 {
        let r = 1.0;
        let lo = rng.range(-0.2, 0.95);
        let piece = SpherePiece::new([0.0; 3], r, rng.axis(), [lo, r]).expect("piece");
        let q = Quadrants::new(&piece, None, [piece.extent(1), piece.extent(2)]);
        let (a, b) = (rng.range(-1.1, 1.1), rng.range(-1.1, 1.1));
        let reference = q.integrated(a, b, &fine);
        let whole = 4.0 / 3.0 * PI;
        worst = worst.max((q.integrated(a, b, rule()) - reference).abs() / whole);
        worst_coarse = worst_coarse.max((q.integrated(a, b, &coarse) - reference).abs() / whole);
        closed_form = closed_form.max((q.value(a, b) - reference).abs() / whole);
    }
    eprintln!(
        "node values: {POINTS} points {worst:e}, 10 points {worst_coarse:e}, closed form \
         {closed_form:e} of the sphere's volume"
    );
    assert!(worst < 1e-12, "{worst:e}");
    assert!(closed_form < 1e-12, "closed form {closed_form:e}");
}

#[test]
fn degenerate_pieces_are_none_or_empty_and_never_nan() {
    assert!(SpherePiece::new([0.0; 3], 1.0, [1.0, 0.0, 0.0], [0.5, 0.5]).is_none());
    assert!(SpherePiece::new([0.0; 3], 1.0, [1.0, 0.0, 0.0], [1.0, 2.0]).is_none());
    assert!(SpherePiece::new([0.0; 3], 0.0, [1.0, 0.0, 0.0], [-1.0, 1.0]).is_none());
    assert!(SpherePiece::new([0.0; 3], 1.0, [2.0, 0.0, 0.0], [-1.0, 1.0]).is_none());
    assert!(SpherePiece::new([f64::NAN, 0.0, 0.0], 1.0, [1.0, 0.0, 0.0], [-1.0, 1.0]).is_none());
    let piece = SpherePiece::new([0.0; 3], 1.0, [0.0, 1.0, 0.0], [0.0, 1.0]).expect("piece");
    let (mut nodes, mut volumes) = (Vec::new(), Vec::new());
    block_volumes(&piece, &[1.0, 0.0], &[0.0, 1.0], &mut nodes, &mut volumes);
    assert_eq!(volumes, vec![0.0]);
    block_volumes(
        &piece,
        &[f64::NAN, 0.0],
        &[0.0, 1.0],
        &mut nodes,
        &mut volumes,
    );
    assert_eq!(volumes, vec![0.0]);
    // Axis along y: the half sphere with y > 0 lies in the cells with y > 0 only.
    block_volumes(
        &piece,
        &[-1.0, 0.0, 1.0],
        &[-1.0, 1.0],
        &mut nodes,
        &mut volumes,
    );
    assert_eq!(volumes[0], 0.0);
    assert!(
        (volumes[1] - 2.0 / 3.0 * PI).abs() < 1e-14,
        "{}",
        volumes[1]
    );
}

#[test]
fn a_subsphere_part_matches_its_slab_by_quadrature_in_every_cell() {
    // The sphere in closed form less its caps (closed form, with the axis prepared once, as a
    // body's subspheres are shared out) against the same slab as one piece cut on both sides,
    // which only the quadrature evaluates: two independent routes to the same cell volumes.
    let mut rng = Rng(29);
    let (mut nodes, mut volumes, mut reference) = (Vec::new(), Vec::new(), Vec::new());
    let mut worst: f64 = 0.0;
    for case in 0..400 {
        let r = rng.range(0.5, 2.0);
        let c = [0.0, rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        let axis = rng.axis();
        let mut cuts = [rng.range(-r, r), rng.range(-r, r)];
        cuts.sort_by(f64::total_cmp);
        // One case in three keeps only the upper cap (an end sphere of a body).
        let slab = if case % 3 == 0 { [-r, cuts[1]] } else { cuts };
        let caps: Vec<_> = [[-r, slab[0]], [slab[1], r]]
            .into_iter()
            .filter_map(|s| SpherePiece::new(c, r, axis, s))
            .collect();
        let extents: Vec<_> = caps.iter().map(|p| [p.extent(1), p.extent(2)]).collect();
        let h = rng.range(0.2, 1.5) * r;
        let n = (2.0 * r / h).ceil() as usize + 2;
        let y = edges(c[1] - r - rng.range(0.0, h), h, n);
        let z = edges(c[2] - r - rng.range(0.0, h), h, n);
        let prepared = AxisCuts::new(axis);
        let part = SubspherePart {
            radius: r,
            centre: [c[1], c[2]],
            caps: &caps,
            cuts: Some(&prepared),
        };
        subsphere_block_overlap_volumes(&part, &extents, &y, &z, &mut nodes, &mut volumes);
        let piece = SpherePiece::new(c, r, axis, slab).expect("a slab of the sphere");
        block_volumes(&piece, &y, &z, &mut nodes, &mut reference);
        let whole = 4.0 / 3.0 * PI * r * r * r;
        let total: f64 = volumes.iter().sum();
        assert!(
            (total - piece.volume()).abs() < 1e-13 * whole,
            "case {case}: {total} against {}",
            piece.volume()
        );
        for (k, (v, want)) in volumes.iter().zip(&reference).enumerate() {
            let e = (v - want).abs() / whole;
            worst = worst.max(e);
            assert!(
                e < 1e-11,
                "case {case}, axis {axis:?}, slab {slab:?}, cell {k}: {e:e}"
            );
        }
    }
    eprintln!("subsphere parts: worst cell error {worst:e} of the sphere's volume");
}
