//! Volumes of sphere pieces inside the y–z grid prisms, for the exact union volume of a
//! multisphere body.
//!
//! The union of collinear subspheres splits exactly into pieces cut by the radical planes
//! between neighbouring centres (the midplanes for equal spheres): a point of the union belongs
//! to the sphere whose power (here: distance) is least, and along a line of centres that is the
//! sphere whose slab between consecutive radical planes contains the point's axial coordinate.
//! Each piece is its sphere minus the caps beyond its planes, so the union is
//! `Σ spheres − Σ caps`; the spheres' shares are closed form ([`super::overlap`]), the caps'
//! shares come from here.
//!
//! A [`SpherePiece`] is a sphere of radius R cut to the slab `t_lo ≤ (p − c)·v ≤ t_hi` along a
//! unit axis v. Its volume in the quadrant prism `{y > a, z > b}` (x unbounded) is
//! `Q(a, b) = ∫ A(t) dt` over the slab, with A(t) the area of the slice disc (radius
//! `√(R² − t²)`, perpendicular to v) on the positive side of the two lines where the planes
//! y = a and z = b cross the slice. A(t) is closed form (a circular segment, or a disc cut by
//! two lines), but it has square-root kinks where a line becomes tangent to the slice disc or
//! where the lines' crossing point leaves it; those t (roots of quadratics) split the slab, and
//! on each part Gauss–Legendre in θ with `t = m − h cos θ` integrates to round-off (the
//! substitution makes the endpoint square roots analytic). Parts where neither line cuts the
//! disc are integrated exactly (`π ∫ (R² − t²) dt`). Cell volumes follow from the node values by
//! inclusion–exclusion, as for whole spheres, so the shares of one piece over the cells of a
//! block sum to its volume inside the block to round-off whatever the quadrature error.

pub(crate) mod quadrature;

use super::ball_cut::{CutBall, GridLine};
use super::overlap::{cell_volumes, unit_sphere_node_values};
use quadrature::{integrate, rule, segment_area, two_line_area};
use std::f64::consts::PI;

/// Most columns of nodes of a cap's block whose grid lines are made once (the caps of a body
/// span a few cells; a wider block, on a grid much finer than its grains, evaluates each node
/// on its own, to the same values).
const CACHED_LINES: usize = 5;

/// Gauss–Legendre points per part of the slab (after the substitution `t = m − h cos θ`).
/// 12 gives node values within 2.4e-13 of the sphere's volume of those with 64 points (10:
/// 1.6e-11, 16: 4e-16; `piece_node_values_converge`).
const POINTS: usize = 12;

/// A sphere cut to a slab along an axis: what one subsphere contributes to a union, or a cap
/// it has to give up.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SpherePiece {
    /// Centre of the sphere, m.
    pub centre: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Unit axis the slab is measured along.
    pub axis: [f64; 3],
    /// Slab `[t_lo, t_hi]` along the axis from the centre, m (clipped to `[−R, R]`).
    pub slab: [f64; 2],
}

impl SpherePiece {
    /// The piece with its slab clipped to the sphere, or `None` when it is empty or any input
    /// is not finite (the axis must have length 1 to 1e-9).
    pub fn new(centre: [f64; 3], radius: f64, axis: [f64; 3], slab: [f64; 2]) -> Option<Self> {
        let norm2 = axis.iter().map(|a| a * a).sum::<f64>();
        let finite = centre
            .iter()
            .chain(&axis)
            .chain(&slab)
            .all(|v| v.is_finite());
        if !(finite && radius.is_finite() && radius > 0.0 && (norm2 - 1.0).abs() < 1e-9) {
            return None;
        }
        let lo = slab[0].max(-radius);
        let hi = slab[1].min(radius);
        (hi > lo).then_some(Self {
            centre,
            radius,
            axis,
            slab: [lo, hi],
        })
    }

    /// Volume of the piece, m³ (closed form).
    pub fn volume(&self) -> f64 {
        full_slices(self.radius, self.slab[0], self.slab[1])
    }

    /// The piece's one plane of its own when it is a cap (a single cut): its unit normal into
    /// the kept side and its offset from the centre along it, m. `None` for a whole sphere or a
    /// slab cut on both sides.
    pub(crate) fn own_plane(&self) -> Option<([f64; 3], f64)> {
        let r = self.radius;
        match (self.slab[0] > -r, self.slab[1] < r) {
            (true, false) => Some((self.axis, self.slab[0])),
            (false, true) => Some((self.axis.map(|x| -x), -self.slab[1])),
            _ => None,
        }
    }

    /// Range of y (axis 1) or z (axis 2) the piece occupies, m.
    pub fn extent(&self, axis: usize) -> [f64; 2] {
        let (r, v) = (self.radius, self.axis[axis]);
        let spread = (1.0 - v * v).max(0.0).sqrt();
        let [lo, hi] = self.slab;
        // Farthest reach along +e of the slice discs: t v + √(R² − t²)·spread, greatest at
        // t = R v (the sphere's own extreme point) when that is in the slab.
        let reach = |v: f64| {
            let t = (r * v).clamp(lo, hi);
            t * v + (r * r - t * t).max(0.0).sqrt() * spread
        };
        let c = self.centre[axis];
        [c - reach(-v), c + reach(v)]
    }
}

/// How far (per component) a cap's axis may be from the axis of an [`AxisCuts`] that serves it.
const AXIS_TOLERANCE: f64 = 1e-12;

/// The closed form's preparation ([`CutBall`]: the directions of a cap's own plane and of the
/// grid's y and z planes) for the caps along one unit axis, facing either way: every cap of a
/// multisphere body lies along its axis, so one of these serves them all and a cap costs only
/// what depends on where it is.
#[derive(Debug, Clone)]
pub(crate) struct AxisCuts {
    axis: [f64; 3],
    /// For caps kept on the +axis side of their plane, and on the −axis side.
    facing: [CutBall; 2],
}

/// The closed form of a cap whose own plane has the unit `normal`, against the grid's y and z
/// planes.
fn cap_cut(normal: [f64; 3]) -> CutBall {
    CutBall::new(&[normal, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
}

impl AxisCuts {
    /// The preparation for caps along the unit `axis`.
    pub fn new(axis: [f64; 3]) -> Self {
        let forward = cap_cut(axis);
        let backward = forward.with_first_reversed();
        Self {
            axis,
            facing: [forward, backward],
        }
    }

    /// The prepared cut for `piece`: `Some` when it is a cap along this axis to 1e-12 (a rigid
    /// body's subsphere centres are collinear to round-off, and a normal off by 1e-12 moves a
    /// node value by about 1e-12 of the ball's volume).
    fn for_piece(&self, piece: &SpherePiece) -> Option<&CutBall> {
        let (normal, _) = piece.own_plane()?;
        let along = |axis: [f64; 3]| {
            normal
                .iter()
                .zip(&axis)
                .all(|(a, b)| (a - b).abs() <= AXIS_TOLERANCE)
        };
        if along(self.axis) {
            Some(&self.facing[0])
        } else if along(self.axis.map(|x| -x)) {
            Some(&self.facing[1])
        } else {
            None
        }
    }
}

/// `π ∫_lo^hi (R² − t²) dt`: the volume of whole slices, m³.
fn full_slices(r: f64, lo: f64, hi: f64) -> f64 {
    let f = |t: f64| t * (r * r - t * t / 3.0);
    PI * (f(hi) - f(lo))
}

/// Exact volumes (to the quadrature's 1e-12 of the sphere's volume) of `pieces` together (the
/// sum of their volumes: disjoint pieces, such as the two caps of a lens) inside every cell of a
/// rectilinear block: cell `(i, j)` is `y ∈ [y_edges[i], y_edges[i + 1]]`,
/// `z ∈ [z_edges[j], z_edges[j + 1]]` (x unbounded), written to
/// `volumes[j * (y_edges.len() − 1) + i]`; `volumes` is resized to the number of cells and
/// `nodes` is scratch. As for [`super::overlap::sphere_block_overlap_volumes`], node values are
/// shared by the four cells meeting there, so the block's volumes sum to the pieces' volume
/// inside the block to round-off. Edges must be finite and non-decreasing, else every volume
/// is 0. `extents` are the y and z ranges of each piece ([`SpherePiece::extent`], m); `cuts`,
/// for caps of a body, the closed form prepared for its axis (else it is made here). The
/// reference of the tests only.
#[cfg(test)]
pub(crate) fn piece_block_overlap_volumes(
    pieces: &[SpherePiece],
    cuts: Option<&AxisCuts>,
    extents: &[[[f64; 2]; 2]],
    y_edges: &[f64],
    z_edges: &[f64],
    nodes: &mut Vec<f64>,
    volumes: &mut Vec<f64>,
) {
    let cells = y_edges.len().saturating_sub(1) * z_edges.len().saturating_sub(1);
    volumes.clear();
    volumes.resize(cells, 0.0);
    if volumes.is_empty()
        || !super::overlap::edges_ordered(y_edges)
        || !super::overlap::edges_ordered(z_edges)
    {
        return;
    }
    let nodes_y = y_edges.len();
    nodes.clear();
    nodes.resize(nodes_y * z_edges.len(), 0.0);
    let mut whole = 0.0;
    for (piece, &extents) in pieces.iter().zip(extents) {
        let quadrant = Quadrants::new(piece, cuts.and_then(|c| c.for_piece(piece)), extents);
        whole += quadrant.volume;
        quadrant.add_node_values(y_edges, z_edges, 1.0, nodes);
    }
    cell_volumes(nodes, nodes_y, whole, 1.0, volumes);
}

/// A subsphere's part of a multisphere union: its sphere of `radius` (m) centred at `centre`
/// (y, z; m) less the `caps` it gives up beyond its radical planes; `cuts`, when given, is the
/// closed form prepared for the caps' axis (see [`AxisCuts`]; else it is made where needed).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SubspherePart<'a> {
    /// Radius of the subsphere, m.
    pub radius: f64,
    /// Its centre's y and z, m.
    pub centre: [f64; 2],
    /// The caps it gives up (at most two).
    pub caps: &'a [SpherePiece],
    /// The closed form prepared for the caps' axis.
    pub cuts: Option<&'a AxisCuts>,
}

/// Exact volumes (to the quadrature's 1e-12 of the sphere's volume) of a subsphere's `part` of a
/// multisphere union inside every cell of a block, laid out as for
/// [`piece_block_overlap_volumes`]; `cap_extents` are the y and z extents of its caps, cap by
/// cap ([`SpherePiece::extent`], m). The sphere's node values are closed form
/// ([`unit_sphere_node_values`]) and the caps' are taken off them node by node, so the sphere
/// and its caps cost one block of cells; the block's volumes sum to the part's volume inside
/// it to round-off. Edges must be finite and non-decreasing, else every volume is 0.
pub(crate) fn subsphere_block_overlap_volumes(
    part: &SubspherePart,
    cap_extents: &[[[f64; 2]; 2]],
    y_edges: &[f64],
    z_edges: &[f64],
    nodes: &mut Vec<f64>,
    volumes: &mut Vec<f64>,
) {
    let SubspherePart {
        radius,
        centre,
        caps,
        cuts,
    } = *part;
    let cells = y_edges.len().saturating_sub(1) * z_edges.len().saturating_sub(1);
    volumes.clear();
    volumes.resize(cells, 0.0);
    if cells == 0 || !unit_sphere_node_values(radius, centre[0], centre[1], y_edges, z_edges, nodes)
    {
        return;
    }
    let r3 = radius * radius * radius;
    nodes.iter_mut().for_each(|v| *v *= r3);
    let mut whole = full_slices(radius, -radius, radius);
    for (cap, extents) in caps.iter().zip(cap_extents) {
        let quadrant = Quadrants::new(cap, cuts.and_then(|c| c.for_piece(cap)), *extents);
        whole -= quadrant.volume;
        quadrant.add_node_values(y_edges, z_edges, -1.0, nodes);
    }
    cell_volumes(nodes, y_edges.len(), whole.max(0.0), 1.0, volumes);
}

/// One coordinate plane (y = a or z = b) as seen in the slices of a piece.
#[derive(Debug, Clone, Copy)]
struct Cut {
    /// Offset of the plane from the sphere's centre along its coordinate, m.
    offset: f64,
    /// That coordinate of the axis.
    along: f64,
    /// Length of the coordinate's gradient within a slice, `√(1 − along²)`.
    spread: f64,
}

impl Cut {
    /// Signed distance in the slice at `t` from the disc centre to the line, positive when the
    /// centre is on the excluded side: the kept side is `n·p > d` (`None` when the plane is
    /// parallel to the slices; then `keeps_slice` says all or nothing).
    fn distance(&self, t: f64) -> Option<f64> {
        (self.spread > 0.0).then(|| (self.offset - t * self.along) / self.spread)
    }

    /// For a plane parallel to the slices: whether the slice at `t` is on the kept side.
    fn keeps_slice(&self, t: f64) -> bool {
        t * self.along > self.offset
    }
}

/// Where the line of `cut` (if any) is tangent to the slice disc of a sphere of radius `r` (or,
/// for a plane parallel to the slices, where it is the slice), passed to `out`.
fn push_events(cut: Option<Cut>, r: f64, out: &mut impl FnMut(f64)) {
    let Some(c) = cut else { return };
    if c.spread > 0.0 {
        let disc = r * r - c.offset * c.offset;
        if disc > 0.0 {
            let half = c.spread * disc.sqrt();
            out(c.offset * c.along - half);
            out(c.offset * c.along + half);
        }
    } else if c.along != 0.0 {
        out(c.offset / c.along);
    }
}

/// Node values `Q(a, b)` of one piece (see the module documentation).
struct Quadrants<'a> {
    piece: &'a SpherePiece,
    volume: f64,
    y_range: [f64; 2],
    z_range: [f64; 2],
    /// For a piece with one plane of its own (a cap): the directions of that plane, y and z,
    /// and the plane's offset from the centre, m.
    closed_form: Option<(std::borrow::Cow<'a, CutBall>, f64)>,
}

impl<'a> Quadrants<'a> {
    /// The node values of `piece` with its y and z `extents` (m); `prepared`, when given, must
    /// be the cut of the piece's own plane (see [`AxisCuts`]), else it is made here.
    fn new(piece: &'a SpherePiece, prepared: Option<&'a CutBall>, extents: [[f64; 2]; 2]) -> Self {
        let closed_form = piece.own_plane().map(|(normal, offset)| {
            let cut = match prepared {
                Some(c) => std::borrow::Cow::Borrowed(c),
                None => std::borrow::Cow::Owned(cap_cut(normal)),
            };
            (cut, offset)
        });
        Self {
            piece,
            volume: piece.volume(),
            y_range: extents[0],
            z_range: extents[1],
            closed_form,
        }
    }

    /// In the slice basis (e1 along the y line's normal, e2 = v × e1): the z line's normal.
    fn z_normal(&self) -> [f64; 2] {
        let v = self.piece.axis;
        // Normals in the slice plane of the lines y = a and z = b: the projections of ŷ and ẑ.
        let gy = [-v[1] * v[0], 1.0 - v[1] * v[1], -v[1] * v[2]];
        let gz = [-v[2] * v[0], -v[2] * v[1], 1.0 - v[2] * v[2]];
        let norm = |g: [f64; 3]| g.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (ny, nz) = (norm(gy), norm(gz));
        if ny > 0.0 && nz > 0.0 {
            let e1 = gy.map(|x| x / ny);
            let e2 = [
                v[1] * e1[2] - v[2] * e1[1],
                v[2] * e1[0] - v[0] * e1[2],
                v[0] * e1[1] - v[1] * e1[0],
            ];
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            [dot(gz, e1) / nz, dot(gz, e2) / nz]
        } else {
            [0.0, 1.0]
        }
    }

    fn cut(&self, axis: usize, at: f64) -> Cut {
        let v = self.piece.axis[axis];
        Cut {
            offset: at - self.piece.centre[axis],
            along: v,
            spread: (1.0 - v * v).max(0.0).sqrt(),
        }
    }

    /// Volume of the piece with y > a and z > b, m³: in closed form ([`CutBall`]) when the piece
    /// has one plane of its own (a cap) and the configuration is not within 1e-8 R of a
    /// degenerate one, else by the quadrature of [`Self::integrated`].
    fn value(&self, a: f64, b: f64) -> f64 {
        if a >= self.y_range[1] || b >= self.z_range[1] {
            return 0.0;
        }
        let y_cut = a > self.y_range[0];
        let z_cut = b > self.z_range[0];
        if !y_cut && !z_cut {
            return self.volume;
        }
        let p = self.piece;
        if let Some((cut, own)) = &self.closed_form {
            // A plane that misses the ball stands for a missing cut.
            let miss = -2.0 * p.radius;
            let offsets = [
                *own,
                if y_cut { a - p.centre[1] } else { miss },
                if z_cut { b - p.centre[2] } else { miss },
            ];
            if let Some(volume) = cut.volume(p.radius, &offsets) {
                return volume.clamp(0.0, self.volume);
            }
        }
        self.integrated(a, b, rule())
    }

    /// Adds `sign` (±1) times the node values at every crossing of `y_edges` and `z_edges` to
    /// `nodes` (row by row in z, as many as there are crossings).
    fn add_node_values(&self, y_edges: &[f64], z_edges: &[f64], sign: f64, nodes: &mut [f64]) {
        let nodes_y = y_edges.len();
        let rows = nodes.chunks_exact_mut(nodes_y).zip(z_edges);
        match &self.closed_form {
            // A cap in a block of at most CACHED_LINES columns: what depends on one grid line
            // only is made once per line (the same values, a third of the angles at a corner
            // node).
            Some((cut, own)) if nodes_y <= CACHED_LINES && cut.serves_grid_lines() => {
                let mut columns = [None; CACHED_LINES];
                for (column, &a) in columns.iter_mut().zip(y_edges) {
                    *column = self.grid_line(cut, *own, 1, a);
                }
                for (row_nodes, &b) in rows {
                    // Beyond the piece's z range every node is 0.
                    if b >= self.z_range[1] {
                        break;
                    }
                    let row = self.grid_line(cut, *own, 2, b);
                    for ((node, column), &a) in row_nodes.iter_mut().zip(&columns).zip(y_edges) {
                        *node += sign * self.value_on_lines(a, b, cut, *own, column, &row);
                    }
                }
            }
            _ => {
                for (row_nodes, &b) in rows {
                    for (node, &a) in row_nodes.iter_mut().zip(y_edges) {
                        *node += sign * self.value(a, b);
                    }
                }
            }
        }
    }

    /// The grid line at `at` (m) along `axis` (1: y, 2: z) for the closed form `cut` of a cap
    /// whose own plane is at `own` (m), or `None` where no node value needs it (the line does
    /// not cross the piece's range).
    fn grid_line(&self, cut: &CutBall, own: f64, axis: usize, at: f64) -> Option<GridLine> {
        let range = if axis == 1 {
            self.y_range
        } else {
            self.z_range
        };
        let p = self.piece;
        (at > range[0] && at < range[1])
            .then(|| cut.grid_line(p.radius, own, axis, at - p.centre[axis]))
    }

    /// [`Self::value`] at the node (a, b) of a cap with the closed form `cut` (own plane at `own`,
    /// m) from the grid lines through it ([`Self::grid_line`]): the same value.
    fn value_on_lines(
        &self,
        a: f64,
        b: f64,
        cut: &CutBall,
        own: f64,
        column: &Option<GridLine>,
        row: &Option<GridLine>,
    ) -> f64 {
        if a >= self.y_range[1] || b >= self.z_range[1] {
            return 0.0;
        }
        if column.is_none() && row.is_none() {
            return self.volume;
        }
        match cut.grid_node_volume(self.piece.radius, own, column.as_ref(), row.as_ref()) {
            Some(volume) => volume.clamp(0.0, self.volume),
            None => self.integrated(a, b, rule()),
        }
    }

    /// [`Self::value`] by quadrature: each part of the slab between the integrand's kinks with
    /// `rule` (pairs from [`rule`]).
    fn integrated(&self, a: f64, b: f64, rule: &[(f64, f64)]) -> f64 {
        if a >= self.y_range[1] || b >= self.z_range[1] {
            return 0.0;
        }
        let y_cut = (a > self.y_range[0]).then(|| self.cut(1, a));
        let z_cut = (b > self.z_range[0]).then(|| self.cut(2, b));
        if y_cut.is_none() && z_cut.is_none() {
            return self.volume;
        }
        let r = self.piece.radius;
        let [lo, hi] = self.piece.slab;
        let z_normal = self.z_normal();
        // Where the integrand has square-root kinks: two tangencies per line, two corner
        // events and the poles ±R (where the slice radius √(R² − t²) branches), at most 8, in
        // the slab or not (those outside still slow the quadrature down near the ends of the
        // parts, see `integrate`).
        let mut kinks = [-r, r, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut count = 2;
        let mut push = |t: f64| {
            kinks[count] = t;
            count += 1;
        };
        push_events(y_cut, r, &mut push);
        push_events(z_cut, r, &mut push);
        if let (Some(yc), Some(zc)) = (y_cut, z_cut) {
            // Where the x-line through (a, b) pierces the sphere, its slices' corner is on the
            // circle.
            let (al, be) = (yc.offset, zc.offset);
            let disc = r * r - al * al - be * be;
            if disc > 0.0 {
                let v = self.piece.axis;
                let mid = v[1] * al + v[2] * be;
                let half = v[0].abs() * disc.sqrt();
                push(mid - half);
                push(mid + half);
            }
        }
        let kinks = &mut kinks[..count];
        kinks.sort_by(f64::total_cmp);
        let mut total = 0.0;
        let mut p = lo;
        let inside = kinks.iter().copied().filter(|&t| t > lo && t < hi);
        for q in inside.chain([hi]) {
            let p = std::mem::replace(&mut p, q);
            if q <= p {
                continue;
            }
            let m = 0.5 * (p + q);
            // Which lines cut the disc in the middle of the part decides the integrand's form.
            let rho = (r * r - m * m).max(0.0).sqrt();
            let state = |c: Option<Cut>| match c {
                None => Side::Kept,
                Some(c) => match c.distance(m) {
                    None if c.keeps_slice(m) => Side::Kept,
                    None => Side::Dropped,
                    Some(d) if d <= -rho => Side::Kept,
                    Some(d) if d >= rho => Side::Dropped,
                    Some(_) => Side::Cuts,
                },
            };
            match (state(y_cut), state(z_cut)) {
                (Side::Dropped, _) | (_, Side::Dropped) => {}
                (Side::Kept, Side::Kept) => total += full_slices(r, p, q),
                _ => {
                    // Nearest kinks beyond the part's ends.
                    let before = kinks
                        .iter()
                        .rev()
                        .find(|&&t| t < p)
                        .map_or(f64::INFINITY, |t| p - t);
                    let after = kinks
                        .iter()
                        .find(|&&t| t > q)
                        .map_or(f64::INFINITY, |t| t - q);
                    let area = |t: f64| self.slice_area(t, y_cut, z_cut, z_normal);
                    total += integrate(&area, p, q, before, after, rule, 0);
                }
            }
        }
        total.clamp(0.0, self.volume)
    }

    /// Area of the slice disc at `t` on the kept side of both lines, m².
    fn slice_area(
        &self,
        t: f64,
        y_cut: Option<Cut>,
        z_cut: Option<Cut>,
        z_normal: [f64; 2],
    ) -> f64 {
        let r = self.piece.radius;
        let rho2 = (r * r - t * t).max(0.0);
        // A line parallel to the slices keeps all or nothing; a missing line keeps all.
        let line = |c: Option<Cut>| match c {
            None => Ok(None),
            Some(c) => match c.distance(t) {
                Some(d) => Ok(Some(d)),
                None if c.keeps_slice(t) => Ok(None),
                None => Err(()),
            },
        };
        match (line(y_cut), line(z_cut)) {
            (Err(()), _) | (_, Err(())) => 0.0,
            (Ok(None), Ok(None)) => PI * rho2,
            (Ok(Some(d)), Ok(None)) | (Ok(None), Ok(Some(d))) => segment_area(rho2, d),
            (Ok(Some(d1)), Ok(Some(d2))) => two_line_area(rho2, d1, z_normal, d2),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Kept,
    Dropped,
    Cuts,
}

/// Volume (m³) of `piece` inside `y ∈ [y0, y1]`, `z ∈ [z0, z1]` with an `points`-point rule
/// per part: an independent high-resolution value for tests.
#[cfg(test)]
pub(crate) fn rectangle_volume(
    piece: &SpherePiece,
    y: [f64; 2],
    z: [f64; 2],
    points: usize,
) -> f64 {
    let rule = quadrature::substituted_rule(points);
    let q = Quadrants::new(piece, None, [piece.extent(1), piece.extent(2)]);
    (q.integrated(y[0], z[0], &rule) - q.integrated(y[1], z[0], &rule))
        - (q.integrated(y[0], z[1], &rule) - q.integrated(y[1], z[1], &rule))
}

#[cfg(test)]
pub(crate) mod tests;
