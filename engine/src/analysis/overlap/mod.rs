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
pub(crate) fn sphere_block_overlap_volumes(
    radius: f64,
    centre_y: f64,
    centre_z: f64,
    y_edges: &[f64],
    z_edges: &[f64],
    nodes: &mut Vec<f64>,
    volumes: &mut Vec<f64>,
) {
    let cells = y_edges.len().saturating_sub(1) * z_edges.len().saturating_sub(1);
    volumes.clear();
    volumes.resize(cells, 0.0);
    if volumes.is_empty()
        || !unit_sphere_node_values(radius, centre_y, centre_z, y_edges, z_edges, nodes)
    {
        return;
    }
    let r3 = radius * radius * radius;
    cell_volumes(nodes, y_edges.len(), UNIT_SPHERE_VOLUME, r3, volumes);
}

/// Cell volumes of a block from its node values (`nodes_y` to a row) by inclusion–exclusion,
/// each clamped to `[0, whole]` (in the nodes' unit) and then multiplied by `scale`, written to
/// `volumes` (sized to the cells; zeros are left where nothing is).
pub(crate) fn cell_volumes(
    nodes: &[f64],
    nodes_y: usize,
    whole: f64,
    scale: f64,
    volumes: &mut [f64],
) {
    let cells_y = nodes_y - 1;
    for (j, row) in volumes.chunks_exact_mut(cells_y).enumerate() {
        for (i, volume) in row.iter_mut().enumerate() {
            let k = j * nodes_y + i;
            let v = (nodes[k] - nodes[k + 1]) - (nodes[k + nodes_y] - nodes[k + nodes_y + 1]);
            let v = v.clamp(0.0, whole);
            if v > 0.0 {
                *volume = v * scale;
            }
        }
    }
}

/// Whether block edges are finite and non-decreasing (what the block functions need).
pub(crate) fn edges_ordered(e: &[f64]) -> bool {
    e.iter().all(|v| v.is_finite()) && e.windows(2).all(|w| w[0] <= w[1])
}

/// The node values of [`sphere_block_overlap_volumes`] for the unit sphere (volumes in radii³,
/// the quadrant volumes `Q` of the module documentation) at every crossing of `y_edges` and
/// `z_edges` (row by row in z), written to `nodes`; false (and `nodes` untouched) for input
/// that function gives zeros for.
pub(crate) fn unit_sphere_node_values(
    radius: f64,
    centre_y: f64,
    centre_z: f64,
    y_edges: &[f64],
    z_edges: &[f64],
    nodes: &mut Vec<f64>,
) -> bool {
    let valid = radius.is_finite()
        && radius > 0.0
        && centre_y.is_finite()
        && centre_z.is_finite()
        && edges_ordered(y_edges)
        && edges_ordered(z_edges);
    if !valid {
        return false;
    }
    let nodes_y = y_edges.len();
    nodes.clear();
    nodes.reserve(nodes_y * z_edges.len());
    // The offsets of the y edges, made once for all the rows (as the rows' are).
    let mut offsets = [0.0; HOISTED_EDGES];
    let hoisted = nodes_y <= HOISTED_EDGES;
    if hoisted {
        for (a, &y) in offsets.iter_mut().zip(y_edges) {
            *a = clamp_unit((y - centre_y) / radius);
        }
    }
    for &z in z_edges {
        let b = clamp_unit((z - centre_z) / radius);
        for (k, &y) in y_edges.iter().enumerate() {
            let a = if hoisted {
                offsets[k]
            } else {
                clamp_unit((y - centre_y) / radius)
            };
            nodes.push(quadrant(a, b));
        }
    }
    true
}

/// Most y edges of a sphere's block whose offsets [`sphere_block_overlap_volumes`] makes once
/// (a sphere spans a few cells; a wider block makes them node by node, to the same values).
const HOISTED_EDGES: usize = 16;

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
mod tests;
