use super::*;
use crate::analysis::piece::tests::Rng;
use std::f64::consts::FRAC_PI_2;

fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

fn rel_err(x: f64, y: f64) -> f64 {
    (x - y).abs() / y.abs()
}

/// Tanh–sinh (double exponential) quadrature of `f` over `[lo, hi]`; robust to
/// integrable endpoint singularities such as `sqrt` and `(·)^{3/2}` kinks.
fn tanh_sinh(lo: f64, hi: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    if hi <= lo {
        return 0.0;
    }
    let half = 0.5 * (hi - lo);
    let h = 1.0 / 32.0;
    let n = (3.3 / h) as i32;
    let mut sum = 0.0;
    for k in -n..=n {
        let t = f64::from(k) * h;
        let u = FRAC_PI_2 * t.sinh();
        let cu = u.cosh();
        let w = FRAC_PI_2 * t.cosh() / (cu * cu);
        // Distance of the node from the nearer end, 1 − |tanh u|, without
        // cancellation.
        let d = (-u.abs()).exp() / cu;
        let x = if u >= 0.0 {
            hi - half * d
        } else {
            lo + half * d
        };
        sum += w * f(x);
    }
    sum * h * half
}

/// Fully numerical reference: nested tanh–sinh quadrature of
/// 2·sqrt(R² − y² − z²) over rect ∩ disc (sphere at the origin), with the outer
/// interval split where the inner limits switch between rectangle and circle.
fn reference_overlap(r: f64, y0: f64, y1: f64, z0: f64, z1: f64) -> f64 {
    let ylo = y0.max(-r);
    let yhi = y1.min(r);
    if yhi <= ylo {
        return 0.0;
    }
    let mut breaks = vec![ylo, yhi];
    for z in [z0, z1] {
        if z.abs() < r {
            let yk = (r * r - z * z).sqrt();
            for y in [-yk, yk] {
                if y > ylo && y < yhi {
                    breaks.push(y);
                }
            }
        }
    }
    breaks.sort_by(f64::total_cmp);
    let inner = |y: f64| {
        let c2 = (r * r - y * y).max(0.0);
        let c = c2.sqrt();
        tanh_sinh(z0.max(-c), z1.min(c), |z| {
            2.0 * (c2 - z * z).max(0.0).sqrt()
        })
    };
    breaks
        .windows(2)
        .map(|w| tanh_sinh(w[0], w[1], inner))
        .sum()
}

#[test]
fn sphere_fully_inside_cell_gets_whole_volume() {
    for &(r, cy, cz, y0, y1, z0, z1) in &[
        (1.0, 0.0, 0.0, -1.0, 1.0, -1.0, 1.0),
        (1e-3, 0.5e-3, 0.2, -1.0, 1.0, 0.19, 0.3),
        (2.5e-4, 3.0, -2.0, 2.9997, 3.01, -2.0003, -1.9997),
    ] {
        let v = sphere_prism_overlap_volume(r, cy, cz, y0, y1, z0, z1);
        assert!(rel_err(v, sphere_volume(r)) <= 1e-14, "{v}");
    }
}

#[test]
fn sphere_at_corner_gives_quarters_and_on_edge_gives_halves() {
    let (r, cy, cz) = (1.7e-3, 0.31, -0.73);
    let vol = sphere_volume(r);
    // Four cells of size >= R meeting at the centre.
    for l in [r, 1.3 * r, 5.0 * r] {
        for (y0, y1) in [(cy - l, cy), (cy, cy + l)] {
            for (z0, z1) in [(cz - l, cz), (cz, cz + l)] {
                let v = sphere_prism_overlap_volume(r, cy, cz, y0, y1, z0, z1);
                assert!(rel_err(v, 0.25 * vol) <= 1e-13, "l={l} v={v}");
            }
        }
    }
    // A quadrant cut into 4×4 smaller cells still sums to a quarter.
    let h = 0.3 * r;
    let mut s = 0.0;
    for i in 0..4 {
        for j in 0..4 {
            let (y0, y1) = (cy + f64::from(i) * h, cy + f64::from(i + 1) * h);
            let (z0, z1) = (cz + f64::from(j) * h, cz + f64::from(j + 1) * h);
            s += sphere_prism_overlap_volume(r, cy, cz, y0, y1, z0, z1);
        }
    }
    assert!(rel_err(s, 0.25 * vol) <= 1e-13, "{s}");
    // Centred on an edge: halves (both edge orientations, cell larger than or
    // smaller than the sphere in the other direction).
    let l = 2.0 * r;
    for (y0, y1) in [(cy - l, cy), (cy, cy + l)] {
        let v = sphere_prism_overlap_volume(r, cy, cz, y0, y1, cz - l, cz + l);
        assert!(rel_err(v, 0.5 * vol) <= 1e-13, "{v}");
        let w = sphere_prism_overlap_volume(r, cz, cy, cz - l, cz + l, y0, y1);
        assert!(rel_err(w, 0.5 * vol) <= 1e-13, "{w}");
    }
    let mut half = 0.0;
    for j in -4..4 {
        let (z0, z1) = (
            cz + f64::from(j) * 0.27 * r,
            cz + f64::from(j + 1) * 0.27 * r,
        );
        half += sphere_prism_overlap_volume(r, cy, cz, cy - l, cy, z0, z1);
    }
    assert!(rel_err(half, 0.5 * vol) <= 1e-13, "{half}");
}

#[test]
fn random_spheres_on_random_grids_conserve_volume() {
    let mut rng = Rng(0x1234_5678);
    let mut worst: f64 = 0.0;
    for _ in 0..3000 {
        let r = 10f64.powf(rng.range(-5.0, 1.0));
        let cy = rng.range(-10.0, 10.0) * r;
        let cz = rng.range(-10.0, 10.0) * r;
        let hy = rng.range(0.2, 3.0) * r;
        let hz = rng.range(0.2, 3.0) * r;
        let oy = rng.range(-1.0, 1.0);
        let oz = rng.range(-1.0, 1.0);
        let gy = |i: i64| oy + i as f64 * hy;
        let gz = |j: i64| oz + j as f64 * hz;
        let i0 = ((cy - r - oy) / hy).floor() as i64 - 1;
        let i1 = ((cy + r - oy) / hy).floor() as i64 + 1;
        let j0 = ((cz - r - oz) / hz).floor() as i64 - 1;
        let j1 = ((cz + r - oz) / hz).floor() as i64 + 1;
        let vol = sphere_volume(r);
        let mut sum = 0.0;
        for i in i0..=i1 {
            for j in j0..=j1 {
                let v = sphere_prism_overlap_volume(r, cy, cz, gy(i), gy(i + 1), gz(j), gz(j + 1));
                assert!(v >= 0.0 && v <= vol * (1.0 + 1e-15), "share {v} of {vol}");
                sum += v;
            }
        }
        let e = rel_err(sum, vol);
        worst = worst.max(e);
        assert!(e <= 1e-12, "sum {sum} vs {vol}: rel {e}");
    }
    eprintln!("random grids: worst relative conservation error {worst:e}");
}

#[test]
fn single_cells_match_numerical_integration() {
    let mut rng = Rng(42);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    while checked < 400 {
        let r = 10f64.powf(rng.range(-4.0, 0.0));
        let cy = rng.range(-1.0, 1.0);
        let cz = rng.range(-1.0, 1.0);
        // Random cell corners within ±1.3 R of the centre, random sizes.
        let mut ys = [rng.range(-1.3, 1.3), rng.range(-1.3, 1.3)];
        let mut zs = [rng.range(-1.3, 1.3), rng.range(-1.3, 1.3)];
        ys.sort_by(f64::total_cmp);
        zs.sort_by(f64::total_cmp);
        let exact = sphere_prism_overlap_volume(
            r,
            cy,
            cz,
            cy + ys[0] * r,
            cy + ys[1] * r,
            cz + zs[0] * r,
            cz + zs[1] * r,
        );
        // Reference in units of R (scale by R³), independent of the closed form.
        let reference = reference_overlap(1.0, ys[0], ys[1], zs[0], zs[1]) * r * r * r;
        if reference < 1e-6 * sphere_volume(r) {
            // Both must then be tiny in absolute terms.
            assert!((exact - reference).abs() <= 1e-12 * sphere_volume(r));
            continue;
        }
        let e = rel_err(exact, reference);
        worst = worst.max(e);
        assert!(
            e <= 1e-6,
            "cell {ys:?}×{zs:?}: {exact} vs {reference} (rel {e})"
        );
        checked += 1;
    }
    // A few hand-picked awkward cases: corners on the circle, thin cells.
    for &(ya, yb, za, zb) in &[
        (0.6, 1.0, 0.7, 1.0),
        (0.599, 1.0, 0.799, 1.0),
        (-0.6, 0.6, -0.8, 0.8),
        (-1.0, -0.999, -0.01, 0.02),
        (0.0, 1e-3, -1.0, 1.0),
        (-0.3, 0.2, 0.9, 0.95),
        (-2.0, 0.5, -0.2, 3.0),
    ] {
        let exact = sphere_prism_overlap_volume(1.0, 0.0, 0.0, ya, yb, za, zb);
        let reference = reference_overlap(1.0, ya, yb, za, zb);
        let e = rel_err(exact, reference);
        worst = worst.max(e);
        assert!(e <= 1e-6, "{exact} vs {reference} (rel {e})");
    }
    eprintln!("numerical reference: worst relative difference {worst:e}");
}

#[test]
fn slab_cells_equal_cap_differences() {
    // Cap of height h on a sphere of radius r: π h² (3r − h) / 3.
    let cap_volume = |r: f64, h: f64| {
        let h = h.clamp(0.0, 2.0 * r);
        PI * h * h * (3.0 * r - h) / 3.0
    };
    let mut rng = Rng(7);
    for _ in 0..2000 {
        let r = 10f64.powf(rng.range(-4.0, 0.0));
        let (cy, cz) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let mut t = [rng.range(-1.2, 1.2), rng.range(-1.2, 1.2)];
        t.sort_by(f64::total_cmp);
        // Volume with offset in [t0, t1] = cap above t0 − cap above t1.
        let (y0, y1) = (cy + t[0] * r, cy + t[1] * r);
        // Use the offsets actually represented (cy + t·r rounds), so the test
        // measures this function and not the conditioning of its input.
        let t = [(y0 - cy) / r, (y1 - cy) / r];
        let expected = cap_volume(r, r - t[0] * r) - cap_volume(r, r - t[1] * r);
        let tol = 1e-13 * sphere_volume(r);
        let zspan = rng.range(1.0, 3.0) * r;
        let v = sphere_prism_overlap_volume(r, cy, cz, y0, y1, cz - zspan, cz + zspan);
        assert!((v - expected).abs() <= tol, "{v} vs {expected}");
        // Transposed: slab in z (centre at z = 0 so the offsets are t·r).
        let w = sphere_prism_overlap_volume(r, cy, 0.0, cy - zspan, cy + zspan, t[0] * r, t[1] * r);
        assert!((w - expected).abs() <= tol, "{w} vs {expected}");
        // The general corner path must agree with the cap formula too (its
        // corners then lie on or outside the circle).
        let a0 = t[0].clamp(-1.0, 1.0);
        let a1 = t[1].clamp(-1.0, 1.0);
        let g = unit_overlap_corners(a0, a1, -1.0, 1.0) * r * r * r;
        assert!((g - expected).abs() <= tol, "{g} vs {expected}");
    }
}

#[test]
fn fast_paths_agree_with_corner_path() {
    let mut rng = Rng(99);
    for _ in 0..100_000 {
        let mut a = [rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)];
        let mut b = [rng.range(-1.5, 1.5), rng.range(-1.5, 1.5)];
        // Often snap to the bounding square to hit the slab / full paths.
        for x in a.iter_mut().chain(b.iter_mut()) {
            if rng.unit() < 0.3 {
                *x = if *x < 0.0 { -1.0 } else { 1.0 };
            }
            *x = x.clamp(-1.0, 1.0);
        }
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        let fast = unit_overlap(a[0], a[1], b[0], b[1]);
        let general = unit_overlap_corners(a[0], a[1], b[0], b[1]);
        assert!(
            (fast - general).abs() <= 1e-14,
            "{a:?} {b:?}: {fast} vs {general}"
        );
    }
}

#[test]
fn simple_cubic_lattice_gives_pi_over_six() {
    // Touching spheres of diameter d on a simple-cubic lattice of spacing d;
    // per x-period d each y–z column holds one sphere per lattice site.
    let d = 2.0e-3;
    let r = 0.5 * d;
    let target = PI / 6.0;
    let fraction = |oy: f64, oz: f64| {
        let (y0, y1, z0, z1) = (oy, oy + d, oz, oz + d);
        let mut v = 0.0;
        for j in -3..=3 {
            for k in -3..=3 {
                let cy = (f64::from(j) + 0.5) * d;
                let cz = (f64::from(k) + 0.5) * d;
                v += sphere_prism_overlap_volume(r, cy, cz, y0, y1, z0, z1);
            }
        }
        v / (d * d * d)
    };
    // Aligned: one whole sphere per cell.
    for (oy, oz) in [(0.0, 0.0), (d, -d), (-2.0 * d, 2.0 * d)] {
        let f = fraction(oy, oz);
        assert!((f - target).abs() <= 1e-12, "aligned: {f}");
    }
    // Offset by d/2: four quarter spheres; offsets in one direction only: two
    // halves; arbitrary offsets: pieces of four spheres.
    let mut rng = Rng(3);
    let mut offsets = vec![(0.5 * d, 0.5 * d), (0.5 * d, 0.0), (0.0, -0.5 * d)];
    offsets.extend((0..200).map(|_| (rng.range(-d, d), rng.range(-d, d))));
    for (oy, oz) in offsets {
        let f = fraction(oy, oz);
        assert!((f - target).abs() <= 1e-12, "offset ({oy}, {oz}): {f}");
    }
}

#[test]
fn degenerate_and_non_finite_inputs_are_safe() {
    let specials = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        1e-320,
        -1e-320,
        f64::MIN_POSITIVE,
        1e300,
        -1e300,
        f64::MAX,
        f64::MIN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    let mut rng = Rng(11);
    for _ in 0..200_000 {
        let mut x = [0.0; 7];
        for v in &mut x {
            *v = if rng.unit() < 0.7 {
                specials[(rng.next_u64() % specials.len() as u64) as usize]
            } else {
                rng.range(-2.0, 2.0)
            };
        }
        let v = sphere_prism_overlap_volume(x[0], x[1], x[2], x[3], x[4], x[5], x[6]);
        assert!(!v.is_nan() && v >= 0.0, "{x:?} -> {v}");
        if x.iter().any(|t| !t.is_finite()) {
            assert_eq!(v, 0.0);
        } else if x[0] > 0.0 {
            assert!(v <= sphere_volume(x[0]) * (1.0 + 1e-15), "{x:?} -> {v}");
        }
        let f =
            segment_rectangle_overlap_fraction([x[1], x[2]], [x[3], x[0]], x[4], x[5], x[6], x[1]);
        assert!((0.0..=1.0).contains(&f), "{x:?} -> {f}");
        if x.iter().any(|t| !t.is_finite()) {
            assert_eq!(f, 0.0);
        }
    }
    // Empty rectangles and non-positive radius.
    assert_eq!(
        sphere_prism_overlap_volume(1.0, 0.0, 0.0, 0.5, 0.5, -1.0, 1.0),
        0.0
    );
    assert_eq!(
        sphere_prism_overlap_volume(1.0, 0.0, 0.0, 0.5, 0.2, -1.0, 1.0),
        0.0
    );
    assert_eq!(
        sphere_prism_overlap_volume(0.0, 0.0, 0.0, -1.0, 1.0, -1.0, 1.0),
        0.0
    );
    assert_eq!(
        sphere_prism_overlap_volume(-1.0, 0.0, 0.0, -1.0, 1.0, -1.0, 1.0),
        0.0
    );
    // Cell outside the footprint but inside its bounding square.
    assert_eq!(
        sphere_prism_overlap_volume(1.0, 0.0, 0.0, 0.8, 1.0, 0.8, 1.0),
        0.0
    );
    // Huge but finite coordinates.
    let f =
        segment_rectangle_overlap_fraction([f64::MIN, 0.0], [f64::MAX, 0.0], -1.0, 1.0, -1.0, 1.0);
    assert!((0.0..1e-300).contains(&f), "{f}");
    let f = segment_rectangle_overlap_fraction(
        [f64::MIN, 0.0],
        [f64::MAX, 0.0],
        0.0,
        f64::MAX,
        -1.0,
        1.0,
    );
    assert!((f - 0.5).abs() < 1e-15, "{f}");
}

#[test]
fn block_volumes_match_cell_by_cell_and_conserve() {
    let mut rng = Rng(77);
    let (mut nodes, mut volumes) = (Vec::new(), Vec::new());
    for _ in 0..2000 {
        let r = 10f64.powf(rng.range(-4.0, 0.0));
        let (cy, cz) = (rng.range(-3.0, 3.0) * r, rng.range(-3.0, 3.0) * r);
        let h = rng.range(0.15, 2.5) * r;
        let (oy, oz) = (rng.range(-1.0, 1.0) * h, rng.range(-1.0, 1.0) * h);
        let n = ((2.0 * r / h).ceil() as usize) + 3;
        let y: Vec<f64> = (0..=n).map(|i| cy - r - h + oy + i as f64 * h).collect();
        let z: Vec<f64> = (0..=n).map(|j| cz - r - h + oz + j as f64 * h).collect();
        sphere_block_overlap_volumes(r, cy, cz, &y, &z, &mut nodes, &mut volumes);
        assert_eq!(volumes.len(), n * n);
        let vol = sphere_volume(r);
        let mut sum = 0.0;
        for j in 0..n {
            for i in 0..n {
                let v = volumes[j * n + i];
                let single = sphere_prism_overlap_volume(r, cy, cz, y[i], y[i + 1], z[j], z[j + 1]);
                assert!((v - single).abs() <= 1e-13 * vol, "{v} vs {single}");
                sum += v;
            }
        }
        assert!(rel_err(sum, vol) <= 1e-13, "sum {sum} vs {vol}");
    }
    // Degenerate input: zeros, no panic.
    sphere_block_overlap_volumes(
        f64::NAN,
        0.0,
        0.0,
        &[0.0, 1.0],
        &[0.0, 1.0],
        &mut nodes,
        &mut volumes,
    );
    assert_eq!(volumes, vec![0.0]);
    sphere_block_overlap_volumes(
        1.0,
        0.0,
        0.0,
        &[1.0, 0.0],
        &[0.0, 1.0],
        &mut nodes,
        &mut volumes,
    );
    assert_eq!(volumes, vec![0.0]);
    sphere_block_overlap_volumes(1.0, 0.0, 0.0, &[], &[0.0, 1.0], &mut nodes, &mut volumes);
    assert!(volumes.is_empty());
}

#[test]
fn segment_fractions_over_a_partition_sum_to_one() {
    let mut rng = Rng(2024);
    let mut worst: f64 = 0.0;
    for n in 0..5000 {
        let hy = rng.range(0.05, 2.0);
        let hz = rng.range(0.05, 2.0);
        let (oy, oz) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let gy = |i: i64| oy + i as f64 * hy;
        let gz = |j: i64| oz + j as f64 * hz;
        let mut p = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        let mut q = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        // Special cases: endpoints/segments exactly on grid lines, axis-parallel
        // and zero-length segments.
        match n % 6 {
            1 => {
                p[1] = gz(2);
                q[1] = p[1];
            }
            2 => {
                p[0] = gy(-1);
                q[0] = p[0];
            }
            3 => q = p,
            4 => {
                p = [gy(1), gz(-2)];
                q = p;
            }
            5 => {
                p = [gy(0), gz(0)];
                q = [gy(3), gz(2)];
            }
            _ => {}
        }
        let lo = [p[0].min(q[0]), p[1].min(q[1])];
        let hi = [p[0].max(q[0]), p[1].max(q[1])];
        let i0 = ((lo[0] - oy) / hy).floor() as i64 - 1;
        let i1 = ((hi[0] - oy) / hy).floor() as i64 + 1;
        let j0 = ((lo[1] - oz) / hz).floor() as i64 - 1;
        let j1 = ((hi[1] - oz) / hz).floor() as i64 + 1;
        let mut sum = 0.0;
        for i in i0..=i1 {
            for j in j0..=j1 {
                let f =
                    segment_rectangle_overlap_fraction(p, q, gy(i), gy(i + 1), gz(j), gz(j + 1));
                assert!((0.0..=1.0).contains(&f));
                sum += f;
            }
        }
        let e = (sum - 1.0).abs();
        worst = worst.max(e);
        assert!(e <= 1e-12, "case {n}: {p:?} -> {q:?}: sum {sum}");
    }
    eprintln!("segment partition: worst |sum − 1| {worst:e}");
    // Simple explicit values.
    let f = segment_rectangle_overlap_fraction([0.0, 0.5], [4.0, 0.5], 1.0, 2.0, 0.0, 1.0);
    assert!((f - 0.25).abs() < 1e-15);
    assert_eq!(
        segment_rectangle_overlap_fraction([0.2, 0.2], [0.8, 0.7], 0.0, 1.0, 0.0, 1.0),
        1.0
    );
    assert_eq!(
        segment_rectangle_overlap_fraction([2.0, 2.0], [3.0, 5.0], 0.0, 1.0, 0.0, 1.0),
        0.0
    );
    // Zero-length segments use the half-open convention.
    assert_eq!(
        segment_rectangle_overlap_fraction([0.0, 0.0], [0.0, 0.0], 0.0, 1.0, 0.0, 1.0),
        1.0
    );
    assert_eq!(
        segment_rectangle_overlap_fraction([1.0, 0.5], [1.0, 0.5], 0.0, 1.0, 0.0, 1.0),
        0.0
    );
}
