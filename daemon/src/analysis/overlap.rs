//! Exact geometric weights for the y–z coarse-graining grid.
//!
//! The coarse-graining grid lives in the y–z plane; every grid cell is the prism
//! `[y0, y1] × [z0, z1]` extended over the whole periodic length in x. Two weights
//! are needed to distribute particle quantities over cells:
//!
//! * [`sphere_prism_overlap_volume`]: the exact volume of a sphere inside such a
//!   prism (mass, volume fraction, kinetic stress), computed in closed form so that
//!   the shares of one sphere over a partition of the plane sum to `(4/3)πR³` to
//!   round-off;
//! * [`segment_rectangle_overlap_fraction`]: the fraction of a contact branch
//!   vector (projected on the y–z plane) inside a cell (contact stress), by
//!   Liang–Barsky clipping, with a half-open convention so that the shares over a
//!   partition of the plane sum to 1.
//!
//! # Closed form used for the sphere
//!
//! Work in units of the radius with the sphere centre at the origin (the result is
//! scaled back by `R³`). Integrating the sphere's x-chord over the y–z plane gives
//! the volume inside a region `A` as `∫∫_A 2·sqrt(1 − y² − z²) dy dz` over `A ∩ disc`.
//! Let `Q(a, b)` be that volume for the quadrant `{y > a, z > b}` (signed offsets).
//! Inclusion–exclusion over the rectangle's corners gives
//!
//! `V = Q(a0, b0) − Q(a1, b0) − Q(a0, b1) + Q(a1, b1)`.
//!
//! For a corner strictly inside the unit disc, with `s = sqrt(1 − a² − b²)`,
//!
//! `3·Q(a, b) = 2·atan2(s, ab) − a(3 − a²)·atan2(s, b) − b(3 − b²)·atan2(s, a) + 2abs`.
//!
//! It is obtained for `a, b ≥ 0` from the inner integral
//! `∫_b^c 2 sqrt(c² − z²) dz = c²·acos(b/c) − b·sqrt(c² − b²)`, `c² = 1 − y²`,
//! integrated over `y ∈ [a, sqrt(1 − b²)]` (by parts, then the standard integral
//! `∫ dy / ((1 − y²) sqrt(1 − b² − y²)) = atan(b y / s) / b`). Written with `atan2`
//! the expression is real-analytic on the whole open disc, as is the true `Q`, so the
//! same formula holds for every sign of `a` and `b`. For a corner outside the disc
//! the quadrant is either empty, a spherical cap `C(t) = π(1 − t)²(2 + t)/3`
//! (volume with `y > t`), or the sphere minus two disjoint caps.

use crate::math::atan2;
use std::f64::consts::PI;

/// Volume of the unit sphere, `4π/3`.
const UNIT_SPHERE_VOLUME: f64 = 4.0 * PI / 3.0;

/// Volume (m³) of the sphere of radius `radius` centred at (`centre_y`, `centre_z`)
/// that lies inside `y ∈ [y0, y1]`, `z ∈ [z0, z1]` (x unbounded).
///
/// This is the sphere's share of one coarse-graining cell: the cell is a prism
/// spanning the whole periodic length in x, so the sphere's x-extent is always
/// inside and only its y–z footprint matters. The value is exact (closed form, see
/// the module documentation), lies in `[0, (4/3)π·radius³]`, and the shares of one
/// sphere over any partition of the y–z plane sum to `(4/3)π·radius³` to a few
/// units of round-off of that total. Cell boundaries may be open or closed: the
/// boundaries have zero volume.
///
/// Lengths are in metres (any consistent unit works; the result is in that unit
/// cubed).
///
/// # Degenerate input
///
/// Returns `0.0` if any argument is not finite (NaN or ±∞), if `radius <= 0`, or if
/// the rectangle is empty (`y1 <= y0` or `z1 <= z0`). It never returns NaN and never
/// panics. If the true volume exceeds `f64::MAX` the result saturates to `+∞`.
///
/// # Accuracy
///
/// The absolute error is a few ULPs of `(4/3)π·radius³`, so for a cell that
/// catches only a tiny sliver of the sphere the *relative* error of that share is
/// correspondingly larger (e.g. ~1e-10 for a share of 1e-6 of the sphere), while
/// conservation of the total is unaffected.
///
/// # Cost
///
/// Four divisions and a few comparisons always. No `sqrt` or trigonometry is
/// evaluated when the cell misses the sphere, when the cell contains the whole
/// footprint, or when it spans the footprint in y or in z (then it is a difference
/// of two spherical caps, a polynomial). Otherwise the four corners are evaluated;
/// each corner strictly inside the sphere's footprint costs one `sqrt` and three
/// `atan2`, each corner outside it only a polynomial: at most 4 `sqrt` + 12 `atan2`
/// per call, typically far fewer when cells are not much smaller than spheres.
pub fn sphere_prism_overlap_volume(
    radius: f64,
    centre_y: f64,
    centre_z: f64,
    y0: f64,
    y1: f64,
    z0: f64,
    z1: f64,
) -> f64 {
    let all_finite = [radius, centre_y, centre_z, y0, y1, z0, z1]
        .iter()
        .all(|v| v.is_finite());
    if !all_finite || radius <= 0.0 || y1 <= y0 || z1 <= z0 {
        return 0.0;
    }
    // Offsets in units of the radius, clamped to the sphere's bounding square.
    // Differences of finite numbers may overflow to ±∞ but never give NaN; the
    // clamp maps them to ±1, which is exact for the volume.
    let a0 = clamp_unit((y0 - centre_y) / radius);
    let a1 = clamp_unit((y1 - centre_y) / radius);
    let b0 = clamp_unit((z0 - centre_z) / radius);
    let b1 = clamp_unit((z1 - centre_z) / radius);
    let v = unit_overlap(a0, a1, b0, b1);
    if v <= 0.0 {
        return 0.0;
    }
    // Multiply left to right so a small share of a huge sphere does not overflow
    // through `radius³` alone.
    v * radius * radius * radius
}

/// Exact volumes (m³) of one sphere inside every cell of a rectilinear block of cells:
/// cell `(i, j)` is `y ∈ [y_edges[i], y_edges[i + 1]]`, `z ∈ [z_edges[j], z_edges[j + 1]]`
/// (x unbounded) and its volume is written to `volumes[j * (y_edges.len() − 1) + i]`;
/// `volumes` is resized to the number of cells.
///
/// Same values as [`sphere_prism_overlap_volume`] cell by cell (to round-off), but the
/// quadrant volumes `Q` of the module documentation are evaluated once per grid node
/// and shared by the four cells meeting there, which costs a quarter of the `sqrt` and
/// `atan2` calls when a sphere covers several cells (the coarse-graining case). The
/// node values telescope: the cell volumes of the block sum to the sphere's volume
/// inside the whole block to a few units of round-off of `(4/3)π·radius³`.
/// `nodes` is scratch space (resized to the number of nodes), passed in so that a
/// caller looping over many spheres allocates nothing.
///
/// Edges must be finite and non-decreasing; otherwise, or for a non-finite or
/// non-positive radius or centre, every volume is `0.0`. Never panics or returns NaN.
pub fn sphere_block_overlap_volumes(
    radius: f64,
    centre_y: f64,
    centre_z: f64,
    y_edges: &[f64],
    z_edges: &[f64],
    nodes: &mut Vec<f64>,
    volumes: &mut Vec<f64>,
) {
    let cells_y = y_edges.len().saturating_sub(1);
    let cells_z = z_edges.len().saturating_sub(1);
    volumes.clear();
    volumes.resize(cells_y * cells_z, 0.0);
    let ordered = |e: &[f64]| e.iter().all(|v| v.is_finite()) && e.windows(2).all(|w| w[0] <= w[1]);
    let valid = radius.is_finite()
        && radius > 0.0
        && centre_y.is_finite()
        && centre_z.is_finite()
        && ordered(y_edges)
        && ordered(z_edges);
    if !valid || volumes.is_empty() {
        return;
    }
    let nodes_y = y_edges.len();
    nodes.clear();
    nodes.reserve(nodes_y * z_edges.len());
    for &z in z_edges {
        let b = clamp_unit((z - centre_z) / radius);
        for &y in y_edges {
            nodes.push(quadrant(clamp_unit((y - centre_y) / radius), b));
        }
    }
    let r3 = radius * radius * radius;
    for j in 0..cells_z {
        for i in 0..cells_y {
            let k = j * nodes_y + i;
            let v = (nodes[k] - nodes[k + 1]) - (nodes[k + nodes_y] - nodes[k + nodes_y + 1]);
            let v = v.clamp(0.0, UNIT_SPHERE_VOLUME);
            if v > 0.0 {
                volumes[j * cells_y + i] = v * r3;
            }
        }
    }
}

/// Fraction (dimensionless, in `[0, 1]`) of the segment from `p` to `q` that lies
/// inside the rectangle `y ∈ [y0, y1)`, `z ∈ [z0, z1)`; points are `[y, z]` in
/// metres (any consistent unit).
///
/// Used to share a contact's stress contribution among cells along its branch
/// vector (projected on the y–z plane): the length inside the cell is this
/// fraction times `|q − p|`. Computed by Liang–Barsky clipping of the parameter
/// interval `t ∈ [0, 1]`. Because the clip parameters of a grid line are computed
/// identically by the cells on both sides of it, the fractions over a partition of
/// the plane into such rectangles sum to 1 to round-off.
///
/// The rectangle is half-open, `[y0, y1) × [z0, z1)`, which only matters for sets of
/// zero length: a zero-length segment gives 1 if the point is inside the half-open
/// rectangle and 0 otherwise, and a segment lying exactly on a grid line belongs to
/// the cell above/right of that line. Hence every point of the plane is counted by
/// exactly one cell of a partition, and the shares still sum to 1.
///
/// Returns `0.0` if any coordinate is not finite or the rectangle is empty
/// (`y1 <= y0` or `z1 <= z0`). Never returns NaN and never panics (huge finite
/// coordinates are rescaled by a power of two to avoid overflow).
///
/// Cost: a handful of comparisons and at most four divisions; no `sqrt`.
pub fn segment_rectangle_overlap_fraction(
    p: [f64; 2],
    q: [f64; 2],
    y0: f64,
    y1: f64,
    z0: f64,
    z1: f64,
) -> f64 {
    let vals = [p[0], p[1], q[0], q[1], y0, y1, z0, z1];
    if !vals.iter().all(|v| v.is_finite()) || y1 <= y0 || z1 <= z0 {
        return 0.0;
    }
    // Differences of coordinates of magnitude <= 4e307 (< 2^1022) cannot overflow,
    // so the clip parameters are finite. The fraction is scale invariant, so huge
    // input is scaled by 1/16 (exact, up to negligible subnormal rounding of
    // coordinates that are tiny compared with the huge ones).
    const HUGE: f64 = 4.0e307;
    const SCALE: f64 = 0.0625;
    if vals.iter().any(|v| v.abs() > HUGE) {
        return segment_fraction_unchecked(
            [p[0] * SCALE, p[1] * SCALE],
            [q[0] * SCALE, q[1] * SCALE],
            y0 * SCALE,
            y1 * SCALE,
            z0 * SCALE,
            z1 * SCALE,
        );
    }
    segment_fraction_unchecked(p, q, y0, y1, z0, z1)
}

/// Liang–Barsky clipping for finite, non-overflowing input and a non-empty
/// rectangle.
fn segment_fraction_unchecked(p: [f64; 2], q: [f64; 2], y0: f64, y1: f64, z0: f64, z1: f64) -> f64 {
    let mut t_in = 0.0_f64;
    let mut t_out = 1.0_f64;
    for (start, end, lo, hi) in [(p[0], q[0], y0, y1), (p[1], q[1], z0, z1)] {
        let d = end - start;
        if d == 0.0 {
            // Parallel to this pair of boundaries (or a point): inside or not, by
            // the half-open convention.
            if !(lo <= start && start < hi) {
                return 0.0;
            }
        } else {
            let ta = (lo - start) / d;
            let tb = (hi - start) / d;
            let (enter, exit) = if d > 0.0 { (ta, tb) } else { (tb, ta) };
            t_in = t_in.max(enter);
            t_out = t_out.min(exit);
            if t_out <= t_in {
                return 0.0;
            }
        }
    }
    // 0 <= t_in < t_out <= 1 here, so the difference is in (0, 1].
    (t_out - t_in).clamp(0.0, 1.0)
}

/// Clamps a non-NaN offset (in radii) to `[-1, 1]`.
#[inline]
fn clamp_unit(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

/// Volume of the unit sphere at the origin inside `[a0, a1] × [b0, b1]` (all in
/// `[-1, 1]`, x unbounded), with fast paths that avoid `sqrt`/trig where possible.
#[inline]
fn unit_overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    if a1 <= a0 || b1 <= b0 {
        return 0.0;
    }
    // Closest point of the rectangle to the centre; if it is outside the disc the
    // rectangle misses the footprint.
    let ny = if a0 > 0.0 {
        a0
    } else if a1 < 0.0 {
        a1
    } else {
        0.0
    };
    let nz = if b0 > 0.0 {
        b0
    } else if b1 < 0.0 {
        b1
    } else {
        0.0
    };
    if ny * ny + nz * nz >= 1.0 {
        return 0.0;
    }
    let spans_y = a0 <= -1.0 && a1 >= 1.0;
    let spans_z = b0 <= -1.0 && b1 >= 1.0;
    match (spans_y, spans_z) {
        (true, true) => UNIT_SPHERE_VOLUME,
        (false, true) => (cap(a0) - cap(a1)).clamp(0.0, UNIT_SPHERE_VOLUME),
        (true, false) => (cap(b0) - cap(b1)).clamp(0.0, UNIT_SPHERE_VOLUME),
        (false, false) => unit_overlap_corners(a0, a1, b0, b1),
    }
}

/// General path: inclusion–exclusion over the four corners, valid for any
/// rectangle with coordinates in `[-1, 1]` (and `a0 <= a1`, `b0 <= b1`).
#[inline]
fn unit_overlap_corners(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    let v = (quadrant(a0, b0) - quadrant(a1, b0)) - (quadrant(a0, b1) - quadrant(a1, b1));
    v.clamp(0.0, UNIT_SPHERE_VOLUME)
}

/// Volume of the unit sphere with `y > t`, `t ∈ [-1, 1]`: the spherical cap
/// `π(1 − t)²(2 + t)/3`.
#[inline]
fn cap(t: f64) -> f64 {
    let h = 1.0 - t;
    PI / 3.0 * h * h * (2.0 + t)
}

/// Volume of the unit sphere at the origin in the quadrant `{y > a, z > b}`, for
/// `a, b ∈ [-1, 1]`.
#[inline]
fn quadrant(a: f64, b: f64) -> f64 {
    let s2 = (1.0 - a * a) - b * b;
    if s2 > 0.0 {
        let s = s2.sqrt();
        let t = 2.0 * atan2(s, a * b)
            - a * (3.0 - a * a) * atan2(s, b)
            - b * (3.0 - b * b) * atan2(s, a)
            + 2.0 * a * b * s;
        (t / 3.0).clamp(0.0, UNIT_SPHERE_VOLUME)
    } else if a >= 0.0 {
        // Corner outside the disc: the footprint part with y > a has |z| < |b|.
        if b >= 0.0 { 0.0 } else { cap(a) }
    } else if b >= 0.0 {
        cap(b)
    } else {
        // Complement is {y < a} ∪ {z < b}, two caps that are disjoint inside the
        // disc because the corner (a, b) is outside it.
        (UNIT_SPHERE_VOLUME - cap(-a) - cap(-b)).clamp(0.0, UNIT_SPHERE_VOLUME)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// splitmix64: deterministic, dependency-free pseudo-random numbers.
    struct Rng(u64);

    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [0, 1).
        fn unit(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.unit()
        }
    }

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
                    let v =
                        sphere_prism_overlap_volume(r, cy, cz, gy(i), gy(i + 1), gz(j), gz(j + 1));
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
            let w =
                sphere_prism_overlap_volume(r, cy, 0.0, cy - zspan, cy + zspan, t[0] * r, t[1] * r);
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
            let f = segment_rectangle_overlap_fraction(
                [x[1], x[2]],
                [x[3], x[0]],
                x[4],
                x[5],
                x[6],
                x[1],
            );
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
        let f = segment_rectangle_overlap_fraction(
            [f64::MIN, 0.0],
            [f64::MAX, 0.0],
            -1.0,
            1.0,
            -1.0,
            1.0,
        );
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
                    let single =
                        sphere_prism_overlap_volume(r, cy, cz, y[i], y[i + 1], z[j], z[j + 1]);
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
                    let f = segment_rectangle_overlap_fraction(
                        p,
                        q,
                        gy(i),
                        gy(i + 1),
                        gz(j),
                        gz(j + 1),
                    );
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
}
