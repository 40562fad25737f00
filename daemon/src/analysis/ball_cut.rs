//! Volume of a ball cut by up to three planes, in closed form.
//!
//! The cut ball `K = B ∩ H₁ ∩ H₂ ∩ H₃` (`Hⱼ = {nⱼ·x ≥ dⱼ}`, x from the centre) is convex; by the
//! divergence theorem `3V = ∮ x·n dS = R·A_S − Σⱼ dⱼ Aⱼ`, with `Aⱼ` the area of its flat face on
//! plane j (a disc cut by at most two lines: [`two_line_face`]) and `A_S` the area
//! of its spherical part Ω. Ω is bounded by arcs of the small circles where the planes meet the
//! sphere, so Gauss–Bonnet gives (unit sphere)
//! `A_S = 2π χ(Ω) − Σ_vertices θ − Σⱼ dⱼ Δφⱼ`:
//! θ is the turning angle at a corner of Ω (the angle between the two planes' normals projected
//! on the tangent plane there), `Δφⱼ` the angle of circle j that bounds Ω (its geodesic
//! curvature integrates to `dⱼ Δφⱼ`). The boundary of K is a sphere made of Ω and the flat faces,
//! so `χ(Ω) = 2 − χ(faces) = 2 − (F − E + T)`: F faces, E edges (pairs of faces that share a
//! segment) and T = 1 if the three planes meet inside the ball.
//!
//! Every discrete choice (whether a line of two planes meets the sphere, whether a corner lies
//! inside the third half-space, whether the planes' common point lies inside the ball) is made
//! only with a margin of [`MARGIN`]; nearer a degenerate configuration [`cut_ball_volume`] says
//! so, and the caller integrates numerically instead. Used for the node values of multisphere
//! pieces ([`super::piece`]), where it replaces a quadrature of a few hundred slice areas.

use crate::math::{Vec3, add, atan2, cross, dot, norm, scale};
use std::f64::consts::PI;

/// Least distance (in units of the radius) from a degenerate configuration at which the closed
/// form is used: an error of round-off ε in an input moves the result by about ε/√MARGIN there,
/// 1e-12 of the ball's volume.
const MARGIN: f64 = 1e-8;

/// A half-space `normal·x ≥ offset`, x measured from the ball's centre in m (|normal| = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    /// Unit normal pointing into the kept side.
    pub normal: [f64; 3],
    /// Offset of the plane from the centre along the normal, m.
    pub offset: f64,
}

/// Volume (m³) of the ball of radius `radius` (centred at the origin) inside every half-space of
/// `cuts`, or `None` when there are more than three or the configuration is within [`MARGIN`] of
/// a degenerate one (a corner on a plane, two planes meeting on the sphere, three planes meeting
/// on it), where the caller should integrate instead.
pub fn cut_ball_volume(radius: f64, cuts: &[HalfSpace]) -> Option<f64> {
    if cuts.len() > 3 {
        return None;
    }
    let mut normals = [[0.0; 3]; 3];
    let mut offsets = [0.0; 3];
    for (k, c) in cuts.iter().enumerate() {
        normals[k] = c.normal;
        offsets[k] = c.offset;
    }
    CutBall::new(&normals[..cuts.len()]).volume(radius, &offsets[..cuts.len()])
}

/// The directions of up to three cutting planes, with everything about them that does not
/// depend on where the planes are, so that many offsets (the nodes of a grid) cost only the
/// part of [`cut_ball_volume`] that does.
#[derive(Debug, Clone)]
pub struct CutBall {
    normals: [Vec3; 3],
    count: usize,
    /// Pairs (0, 1), (0, 2), (1, 2): how their planes meet.
    pairs: [Pair; 3],
    /// Per plane: the other planes' lines in its own coordinates.
    faces: [Face; 3],
    /// The point where the three planes meet is `Σᵢ dᵢ crossesᵢ / det` (crosses: n₁ × n₂,
    /// n₂ × n₀, n₀ × n₁; det = n₀·(n₁ × n₂)): the crosses and 1 / det, `None` when det = 0.
    common_point: Option<([Vec3; 3], f64)>,
    /// Whether [`Self::grid_line`] and [`Self::grid_node_volume`] serve it.
    grid_lines: bool,
}

/// Two planes' normals and their common line's direction.
#[derive(Debug, Clone, Copy, Default)]
struct Pair {
    /// Cosine of the angle between the normals.
    cos: f64,
    /// `1 − cos²`; 0 for parallel planes.
    sin2: f64,
    /// `√sin2`, the sine of that angle.
    sin: f64,
    /// Unit direction of the common line (zero for parallel planes).
    direction: Vec3,
}

/// Another plane's line as seen in the disc of a plane: kept where `normal·u ≥ δ`, with
/// `δ = (d_other − cos·d_own) / amplitude`.
#[derive(Debug, Clone, Copy, Default)]
struct Line {
    /// Cosine of the angle between the planes' normals.
    cos: f64,
    /// Length of the other normal's projection on the plane (0: parallel planes).
    amplitude: f64,
    /// Unit in-plane normal of the line.
    normal: [f64; 2],
}

/// The lines on one plane from the two others, in index order, and how they sit to each other.
#[derive(Debug, Clone, Copy, Default)]
struct Face {
    lines: [Line; 2],
    /// The second line's normal in the frame where the first's is (1, 0).
    relative: [f64; 2],
    /// Angle from the first line's normal to the second's, rad.
    gap: f64,
}

impl CutBall {
    /// Prepares up to three unit normals (more are ignored).
    pub fn new(normals: &[Vec3]) -> Self {
        let count = normals.len().min(3);
        let mut n = [[0.0; 3]; 3];
        n[..count].copy_from_slice(&normals[..count]);
        let mut pairs = [Pair::default(); 3];
        for (k, (i, j)) in PAIRS.into_iter().enumerate() {
            let cos = dot(n[i], n[j]);
            let sin2 = 1.0 - cos * cos;
            let direction = if sin2 > 0.0 {
                scale(cross(n[i], n[j]), 1.0 / sin2.sqrt())
            } else {
                [0.0; 3]
            };
            pairs[k] = Pair {
                cos,
                sin2,
                sin: sin2.max(0.0).sqrt(),
                direction,
            };
        }
        let mut faces = [Face::default(); 3];
        for (j, face) in faces.iter_mut().enumerate() {
            let (e1, e2) = basis(n[j]);
            for (slot, i) in others(j).into_iter().enumerate() {
                let along = [dot(n[i], e1), dot(n[i], e2)];
                let amplitude = (along[0] * along[0] + along[1] * along[1]).sqrt();
                face.lines[slot] = Line {
                    cos: dot(n[i], n[j]),
                    amplitude,
                    normal: if amplitude > 0.0 {
                        [along[0] / amplitude, along[1] / amplitude]
                    } else {
                        [0.0; 2]
                    },
                };
            }
            let [m1, m2] = [face.lines[0].normal, face.lines[1].normal];
            face.relative = [m1[0] * m2[0] + m1[1] * m2[1], m1[0] * m2[1] - m1[1] * m2[0]];
            face.gap = atan2(face.relative[1], face.relative[0]);
        }
        let crosses = [cross(n[1], n[2]), cross(n[2], n[0]), cross(n[0], n[1])];
        let det = dot(n[0], crosses[0]);
        let mut ball = Self {
            normals: n,
            count,
            pairs,
            faces,
            common_point: (det != 0.0).then(|| (crosses, 1.0 / det)),
            grid_lines: false,
        };
        ball.grid_lines = ball.grid_lines_serve();
        ball
    }

    /// The preparation for the same planes with the first normal reversed (a cap kept on the
    /// other side of its plane), made from this one: at a third of the cost of [`Self::new`]
    /// (one angle per face instead of a basis and an angle), the same values to round-off.
    pub fn with_first_reversed(&self) -> Self {
        let mut reversed = self.clone();
        reversed.normals[0] = self.normals[0].map(|x| -x);
        // n₂ × n₀ and n₀ × n₁ turn around, and so does det = n₀·(n₁ × n₂).
        if let Some((crosses, inverse_det)) = &mut reversed.common_point {
            for c in &mut crosses[1..] {
                *c = c.map(|x| -x);
            }
            *inverse_det = -*inverse_det;
        }
        // Pairs (0, 1) and (0, 2): the angle between the normals becomes its supplement, the
        // common line turns around.
        for pair in &mut reversed.pairs[..2] {
            pair.cos = -pair.cos;
            pair.direction = pair.direction.map(|x| -x);
        }
        // The first plane's own face, seen from its other side: the same lines in a basis of the
        // other handedness (e2 = −n × e1 turns around), so only the turn from one line's normal
        // to the other's changes sign.
        let own = &mut reversed.faces[0];
        for line in &mut own.lines {
            line.cos = -line.cos;
            line.normal[1] = -line.normal[1];
        }
        own.relative[1] = -own.relative[1];
        own.gap = atan2(own.relative[1], own.relative[0]);
        // The other planes' faces: the first plane's line (slot 0) keeps the other side.
        for face in &mut reversed.faces[1..] {
            let line = &mut face.lines[0];
            line.cos = -line.cos;
            line.normal = line.normal.map(|x| -x);
            face.relative = face.relative.map(|x| -x);
            face.gap = atan2(face.relative[1], face.relative[0]);
        }
        reversed
    }

    /// Volume (m³) of the ball of radius `radius` at the origin inside `normal·x ≥ offset` for
    /// every prepared normal (offsets in m, one per normal), or `None` as for
    /// [`cut_ball_volume`].
    pub fn volume(&self, radius: f64, offsets: &[f64]) -> Option<f64> {
        if offsets.len() != self.count || radius.is_nan() || radius <= 0.0 {
            return None;
        }
        // Unit ball; planes that miss it are all or nothing (a plane within 1e-9 of tangent
        // cuts off under 1e-17 of the volume).
        let mut d = [0.0; 3];
        let mut present = [false; 3];
        for (k, &offset) in offsets.iter().enumerate() {
            let dk = offset / radius;
            if !dk.is_finite() || self.normals[k].iter().any(|v| !v.is_finite()) {
                return None;
            }
            if dk >= 1.0 - 1e-9 {
                return Some(0.0);
            }
            d[k] = dk;
            present[k] = dk > -1.0 + 1e-9;
        }
        let unit = self.unit_volume(present, d)?;
        Some(unit * radius * radius * radius)
    }

    /// [`Self::volume`] for the unit ball and the `present` planes, which all cut it.
    fn unit_volume(&self, present: [bool; 3], d: [f64; 3]) -> Option<f64> {
        if !present.iter().any(|&p| p) {
            return Some(4.0 * PI / 3.0);
        }
        let mut boundary = Boundary::default();
        for (k, (i, j)) in PAIRS.into_iter().enumerate() {
            if !(present[i] && present[j]) {
                continue;
            }
            if let Some(line) = self.pair_line(k, d).ok()? {
                let kept = self.kept_ends(&line, 3 - i - j, present, d)?;
                boundary.corners(kept, || line.angle());
            }
        }
        let triple = self.triple(present, d)?;
        for j in 0..3 {
            if !present[j] {
                continue;
            }
            let rho2 = 1.0 - d[j] * d[j];
            if let Some(cutting) = self.face_lines(j, present, d) {
                let chords = cutting.map(|delta| delta.map(|delta| Chord::new(rho2, delta)));
                boundary.face(d[j], self.faces[j].shape(rho2, chords));
            }
        }
        Some(boundary.volume(triple))
    }

    /// The line where the planes of pair `k` meet, for the unit ball and unit offsets `d`:
    /// `Ok(None)` when the planes are parallel or the line misses the sphere, `Err` within
    /// [`MARGIN`] of tangent.
    fn pair_line(&self, k: usize, d: [f64; 3]) -> Result<Option<PairLine>, Degenerate> {
        let (i, j) = PAIRS[k];
        let n = &self.normals;
        let pair = &self.pairs[k];
        if pair.sin2 <= 0.0 {
            return Ok(None);
        }
        // The line: p0 + t u, p0 in the span of the normals.
        let a = (d[i] - pair.cos * d[j]) / pair.sin2;
        let b = (d[j] - pair.cos * d[i]) / pair.sin2;
        let p0 = add(scale(n[i], a), scale(n[j], b));
        let disc = 1.0 - dot(p0, p0);
        if disc.abs() < MARGIN {
            return Err(Degenerate);
        }
        if disc < 0.0 {
            return Ok(None);
        }
        let half = disc.sqrt();
        Ok(Some(PairLine {
            corners: [
                add(p0, scale(pair.direction, -half)),
                add(p0, scale(pair.direction, half)),
            ],
            // The turning angle at a corner c is the angle between the normals projected on
            // the tangent plane, mᵢ = nᵢ − dᵢ c: mᵢ·mⱼ = cos − dᵢ dⱼ and |mᵢ × mⱼ| = sin · half,
            // the same at both ends of the line.
            turning: [pair.sin * half, pair.cos - d[i] * d[j]],
        }))
    }

    /// How many ends of `line` lie in the half-space of plane `third` (both when it is not
    /// present), or `None` within [`MARGIN`] of its plane.
    fn kept_ends(
        &self,
        line: &PairLine,
        third: usize,
        present: [bool; 3],
        d: [f64; 3],
    ) -> Option<usize> {
        if !present[third] {
            return Some(2);
        }
        let mut kept = 0;
        for corner in line.corners {
            let margin = dot(self.normals[third], corner) - d[third];
            if margin.abs() < MARGIN {
                return None;
            }
            kept += usize::from(margin >= 0.0);
        }
        Some(kept)
    }

    /// 1 when all three planes are present and meet inside the ball, else 0; `None` within
    /// [`MARGIN`] of the sphere.
    fn triple(&self, present: [bool; 3], d: [f64; 3]) -> Option<usize> {
        if present != [true; 3] {
            return Some(0);
        }
        let Some((crosses, inverse_det)) = &self.common_point else {
            return Some(0);
        };
        let p = scale(
            add(
                add(scale(crosses[0], d[0]), scale(crosses[1], d[1])),
                scale(crosses[2], d[2]),
            ),
            *inverse_det,
        );
        let inside = 1.0 - dot(p, p);
        if inside.abs() < MARGIN {
            return None;
        }
        Some(usize::from(inside > 0.0))
    }

    /// The distances δ from the centre of plane `j`'s disc of the lines of the other present
    /// planes that are not parallel to it (in the order of [`others`]), or `None` when a
    /// parallel plane leaves none of the disc.
    fn face_lines(&self, j: usize, present: [bool; 3], d: [f64; 3]) -> Option<[Option<f64>; 2]> {
        let mut cutting = [None; 2];
        let mut empty = false;
        for (slot, i) in others(j).into_iter().enumerate() {
            if !present[i] {
                continue;
            }
            let line = &self.faces[j].lines[slot];
            if line.amplitude == 0.0 {
                empty |= line.cos * d[j] < d[i];
                continue;
            }
            cutting[slot] = Some(self.faces[j].delta(slot, d[i], d[j]));
        }
        (!empty).then_some(cutting)
    }

    /// Whether the grid-line path ([`Self::grid_line`], [`Self::grid_node_volume`]) serves this
    /// preparation: three normals, the second and third the grid's y and z, none parallel to
    /// another.
    pub fn serves_grid_lines(&self) -> bool {
        self.grid_lines
    }

    /// See [`Self::serves_grid_lines`] (made once, in [`Self::new`]).
    fn grid_lines_serve(&self) -> bool {
        self.count == 3
            && self.normals[1] == [0.0, 1.0, 0.0]
            && self.normals[2] == [0.0, 0.0, 1.0]
            && self.pairs.iter().all(|p| p.sin2 > 0.0)
            && self
                .faces
                .iter()
                .all(|f| f.lines.iter().all(|l| l.amplitude > 0.0))
            && self.normals[0].iter().all(|v| v.is_finite())
    }

    /// What the grid plane `axis` (1: y, 2: z) at `offset` from the centre (m) contributes to
    /// every node value of a ball of `radius` (m) whose own plane (the first) is at `own` (m),
    /// made once for all the nodes on that grid line: for a preparation that
    /// [`Self::serves_grid_lines`].
    pub fn grid_line(&self, radius: f64, own: f64, axis: usize, offset: f64) -> GridLine {
        let d_own = own / radius;
        let d_line = offset / radius;
        let mut d = [d_own, 0.0, 0.0];
        d[axis] = d_line;
        let rho2 = 1.0 - d_line * d_line;
        let own_rho2 = 1.0 - d_own * d_own;
        let (corners, turning) = match self.pair_line(axis - 1, d) {
            Ok(Some(line)) => (Ok(Some(line)), line.angle()),
            other => (other, 0.0),
        };
        let on_own_face = Chord::new(own_rho2, self.faces[0].delta(axis - 1, d_line, d_own));
        let own_on_face = Chord::new(rho2, self.faces[axis].delta(0, d_own, d_line));
        // The node where this is the only grid plane that cuts: both ends of the line bound Ω
        // and each face is cut by one line (the general formula's steps, in its order).
        let cuts = |dk: f64| dk > -1.0 + 1e-9 && dk < 1.0 - 1e-9;
        let alone = match corners {
            Ok(line) if cuts(d_own) && cuts(d_line) && radius > 0.0 => {
                let mut boundary = Boundary::default();
                if line.is_some() {
                    boundary.corners(2, || turning);
                }
                boundary.face(d_own, on_own_face.face(own_rho2));
                boundary.face(d_line, own_on_face.face(rho2));
                Some(boundary.volume(0) * radius * radius * radius)
            }
            _ => None,
        };
        GridLine {
            offset,
            d: d_line,
            corners,
            turning,
            on_own_face,
            own_on_face,
            rho2,
            alone,
        }
    }

    /// [`Self::volume`] (m³) of the ball of `radius` (m) at the node where its own plane at `own`
    /// (m) meets the grid lines `y` and `z` (from [`Self::grid_line`] with this radius and
    /// plane; `None` for a grid plane that does not cut), bit for bit: only the angle where the
    /// two grid planes meet and the chords they make on each other's discs are new at a node.
    pub fn grid_node_volume(
        &self,
        radius: f64,
        own: f64,
        y: Option<&GridLine>,
        z: Option<&GridLine>,
    ) -> Option<f64> {
        match (y, z) {
            (Some(line), None) | (None, Some(line)) => {
                if let Some(volume) = line.alone {
                    return Some(volume);
                }
            }
            (Some(yl), Some(zl)) => {
                if let Some(volume) = self.corner_node_volume(radius, own, yl, zl) {
                    return volume;
                }
            }
            (None, None) => {}
        }
        self.grid_node_in_general(radius, own, y, z)
    }

    /// [`Self::grid_node_volume`] at a node where both grid planes, and the own plane, cut the
    /// ball (`None` otherwise): the general formula's steps in its order, with the grid planes'
    /// directions put in (the kept tests of the lines' corners are their coordinates).
    fn corner_node_volume(
        &self,
        radius: f64,
        own: f64,
        yl: &GridLine,
        zl: &GridLine,
    ) -> Option<Option<f64>> {
        let d_own = own / radius;
        let cuts = |dk: f64| dk > -1.0 + 1e-9 && dk < 1.0 - 1e-9;
        if !(cuts(d_own) && cuts(yl.d) && cuts(zl.d) && radius > 0.0) {
            return None;
        }
        let (d1, d2) = (yl.d, zl.d);
        // Ends of a line kept by the grid plane through `at` along `axis`: its coordinate.
        let kept = |line: &PairLine, axis: usize, at: f64| {
            let mut kept = 0;
            for corner in line.corners {
                let margin = corner[axis] - at;
                if margin.abs() < MARGIN {
                    return None;
                }
                kept += usize::from(margin >= 0.0);
            }
            Some(kept)
        };
        let mut boundary = Boundary::default();
        for (line, axis, at) in [(yl, 2, d2), (zl, 1, d1)] {
            match line.corners {
                Err(Degenerate) => return Some(None),
                Ok(Some(corners)) => match kept(&corners, axis, at) {
                    Some(k) => boundary.corners(k, || line.turning),
                    None => return Some(None),
                },
                Ok(None) => {}
            }
        }
        // The line of the grid planes: along x through (d1, d2).
        let disc = 1.0 - (d1 * d1 + d2 * d2);
        if disc.abs() < MARGIN {
            return Some(None);
        }
        if disc > 0.0 {
            let half = disc.sqrt();
            let n = self.normals[0];
            let mut ends = 0;
            for x in [-half, half] {
                let margin = n[0] * x + n[1] * d1 + n[2] * d2 - d_own;
                if margin.abs() < MARGIN {
                    return Some(None);
                }
                ends += usize::from(margin >= 0.0);
            }
            boundary.corners(ends, || atan2(half, 0.0 - d1 * d2));
        }
        let Some(triple) = self.triple([true; 3], [d_own, d1, d2]) else {
            return Some(None);
        };
        let own_rho2 = 1.0 - d_own * d_own;
        let on_own = [Some(yl.on_own_face), Some(zl.on_own_face)];
        boundary.face(d_own, self.faces[0].shape(own_rho2, on_own));
        for (j, line, d_line, d_other) in [(1, yl, d1, d2), (2, zl, d2, d1)] {
            let across = Chord::new(line.rho2, self.faces[j].delta(1, d_other, d_line));
            boundary.face(
                d_line,
                self.faces[j].shape(line.rho2, [Some(line.own_on_face), Some(across)]),
            );
        }
        Some(Some(boundary.volume(triple) * radius * radius * radius))
    }

    /// [`Self::grid_node_volume`] by the general formula, for any grid planes present.
    fn grid_node_in_general(
        &self,
        radius: f64,
        own: f64,
        y: Option<&GridLine>,
        z: Option<&GridLine>,
    ) -> Option<f64> {
        let mut offsets = [own, -2.0 * radius, -2.0 * radius];
        for (k, line) in [(1, y), (2, z)] {
            if let Some(l) = line {
                offsets[k] = l.offset;
            }
        }
        let miss = GridLine::MISSING;
        let (yl, zl) = (y.unwrap_or(&miss), z.unwrap_or(&miss));
        let d_own = own / radius;
        if !d_own.is_finite() || radius.is_nan() || radius <= 0.0 {
            return None;
        }
        let d = [d_own, yl.d, zl.d];
        if d.iter().any(|&dk| dk >= 1.0 - 1e-9) {
            return Some(0.0);
        }
        let present = d.map(|dk| dk > -1.0 + 1e-9);
        if !present[0] {
            return self.volume(radius, &offsets);
        }
        let mut boundary = Boundary::default();
        for (k, line) in [(0, yl), (1, zl)] {
            if !present[k + 1] {
                continue;
            }
            if let Some(corners) = line.corners.ok()? {
                let kept = self.kept_ends(&corners, 2 - k, present, d)?;
                boundary.corners(kept, || line.turning);
            }
        }
        if present[1]
            && present[2]
            && let Some(line) = self.pair_line(2, d).ok()?
        {
            let kept = self.kept_ends(&line, 0, present, d)?;
            boundary.corners(kept, || line.angle());
        }
        let triple = self.triple(present, d)?;
        let own_rho2 = 1.0 - d_own * d_own;
        let on_own = [
            present[1].then_some(yl.on_own_face),
            present[2].then_some(zl.on_own_face),
        ];
        boundary.face(d_own, self.faces[0].shape(own_rho2, on_own));
        for (j, line, other) in [(1, yl, 2), (2, zl, 1)] {
            if !present[j] {
                continue;
            }
            let across = present[other]
                .then(|| Chord::new(line.rho2, self.faces[j].delta(1, d[other], d[j])));
            boundary.face(
                d[j],
                self.faces[j].shape(line.rho2, [Some(line.own_on_face), across]),
            );
        }
        Some(boundary.volume(triple) * radius * radius * radius)
    }
}

/// A configuration within [`MARGIN`] of a degenerate one: the caller integrates instead.
#[derive(Debug, Clone, Copy)]
struct Degenerate;

/// Where the line of two planes pierces the unit sphere, and the turning angle there as
/// `atan2` arguments.
#[derive(Debug, Clone, Copy)]
struct PairLine {
    corners: [Vec3; 2],
    turning: [f64; 2],
}

impl PairLine {
    /// The turning angle at either corner, rad.
    fn angle(&self) -> f64 {
        atan2(self.turning[0], self.turning[1])
    }
}

/// What one grid plane contributes to the node values of a cap ([`CutBall::grid_line`]): its
/// line with the cap's own plane and the chords the two make on each other's discs.
#[derive(Debug, Clone, Copy)]
pub struct GridLine {
    /// Offset of the grid plane from the centre, m.
    offset: f64,
    /// The same in radii.
    d: f64,
    /// Where its line with the own plane pierces the sphere (`Err` near tangent).
    corners: Result<Option<PairLine>, Degenerate>,
    /// The turning angle at those corners, rad (0 when there are none).
    turning: f64,
    /// Its line on the own plane's disc.
    on_own_face: Chord,
    /// The own plane's line on its disc.
    own_on_face: Chord,
    /// Radius² of its disc, in radii².
    rho2: f64,
    /// The volume (m³) at a node where this is the only grid plane that cuts, when it and the
    /// own plane both cut the ball and nothing is near degenerate (else the node is made in
    /// full).
    alone: Option<f64>,
}

impl GridLine {
    /// A grid plane that does not cut.
    const MISSING: GridLine = GridLine {
        offset: f64::NEG_INFINITY,
        d: -2.0,
        corners: Ok(None),
        turning: 0.0,
        on_own_face: Chord {
            delta: -2.0,
            half: 0.0,
            angle: PI,
        },
        own_on_face: Chord {
            delta: -2.0,
            half: 0.0,
            angle: PI,
        },
        rho2: 0.0,
        alone: None,
    };
}

/// The boundary of the cut ball as it is gathered: corners, edges and flat faces, and the
/// volume they give by the divergence and Gauss–Bonnet theorems (module documentation).
#[derive(Debug, Default)]
struct Boundary {
    turning: f64,
    edges: usize,
    faces: usize,
    arcs: f64,
    flat: f64,
}

impl Boundary {
    /// A line of two planes with `kept` of its ends on Ω, turning by `angle()` there; its
    /// segment inside the ball is an edge iff an end is kept (a half-space meets a segment in a
    /// segment).
    fn corners(&mut self, kept: usize, angle: impl FnOnce() -> f64) {
        if kept > 0 {
            self.turning += kept as f64 * angle();
            self.edges += 1;
        }
    }

    /// The face on a plane at unit offset `d` with the (angle, area) of its disc that is kept;
    /// a face is there iff an arc of its circle bounds Ω (two lines cannot close a region
    /// inside a disc).
    fn face(&mut self, d: f64, (angle, area): (f64, f64)) {
        if angle > 0.0 {
            self.faces += 1;
            self.arcs += d * angle;
            self.flat += d * area;
        }
    }

    /// Volume of the unit ball's part, with `triple` = 1 when the three planes meet inside.
    fn volume(&self, triple: usize) -> f64 {
        if self.faces == 0 {
            // No flat face although a plane cuts the ball: nothing is left.
            return 0.0;
        }
        let chi = 2.0 - (self.faces as f64 - self.edges as f64 + triple as f64);
        let sphere_area = 2.0 * PI * chi - self.turning - self.arcs;
        ((sphere_area - self.flat) / 3.0).clamp(0.0, 4.0 * PI / 3.0)
    }
}

impl Face {
    /// Distance from the disc's centre of the line of the plane in `slot` (unit offset
    /// `d_other`) on this face's plane (unit offset `d_own`).
    fn delta(&self, slot: usize, d_other: f64, d_own: f64) -> f64 {
        let line = &self.lines[slot];
        (d_other - line.cos * d_own) / line.amplitude
    }

    /// Angle of the circle (rad) and area of the disc of radius² `rho2` kept by the lines of
    /// `chords` (by slot, `None` for an absent one).
    fn shape(&self, rho2: f64, chords: [Option<Chord>; 2]) -> (f64, f64) {
        match chords {
            [None, None] => (2.0 * PI, PI * rho2),
            [Some(c), None] | [None, Some(c)] => c.face(rho2),
            [Some(c1), Some(c2)] => two_line_face(rho2, c1, c2, self.relative, self.gap),
        }
    }
}

/// The pairs of three planes, in the order of [`CutBall::pairs`].
const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// The two planes other than `j`, in index order.
fn others(j: usize) -> [usize; 2] {
    match j {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    }
}

/// A line at signed distance `delta` from the centre of a disc of radius² `rho2`, kept side
/// beyond: the half-width of the arc it keeps and of its chord.
#[derive(Debug, Clone, Copy)]
struct Chord {
    delta: f64,
    /// Half the chord's length, `√(ρ² − δ²)`, m (0 for a line that misses the disc).
    half: f64,
    /// Half-angle of the kept arc, `acos(δ / ρ)` ∈ [0, π], rad.
    angle: f64,
}

impl Chord {
    fn new(rho2: f64, delta: f64) -> Self {
        let q = rho2 - delta * delta;
        if q <= 0.0 {
            let angle = if delta < 0.0 { PI } else { 0.0 };
            return Self {
                delta,
                half: 0.0,
                angle,
            };
        }
        let half = q.sqrt();
        Self {
            delta,
            half,
            angle: atan2(half, delta),
        }
    }

    /// Whether the line misses the disc (all of it kept for δ < 0, none for δ > 0).
    fn misses(&self) -> bool {
        self.half == 0.0
    }

    /// Angle of the kept arc (rad) and area of the kept segment of the disc of radius² `rho2`
    /// (the one it was made for): `ρ² w − δ √(ρ² − δ²)` with w the half-angle.
    fn face(&self, rho2: f64) -> (f64, f64) {
        match (self.misses(), self.delta < 0.0) {
            (true, true) => (2.0 * PI, PI * rho2),
            (true, false) => (0.0, 0.0),
            _ => (2.0 * self.angle, rho2 * self.angle - self.delta * self.half),
        }
    }
}

/// Angle of the circle (rad) and area of the disc of radius² `rho2` kept by two lines: the
/// first with normal (1, 0), the second with unit normal `n2` at `gap` rad from it
/// (`n2 = (cos gap, sin gap)`). Each line keeps an arc centred on its normal of half-width
/// `acos(δ / ρ)`; where the lines cross inside the disc the region is bounded by one arc and
/// the two chords from their crossing point, so Green's theorem gives its area from the arc's
/// ends (no further angles), else it is the smaller segment, their overlap or nothing.
fn two_line_face(rho2: f64, first: Chord, second: Chord, n2: [f64; 2], gap: f64) -> (f64, f64) {
    if first.misses() {
        return if first.delta < 0.0 {
            second.face(rho2)
        } else {
            (0.0, 0.0)
        };
    }
    if second.misses() {
        return if second.delta < 0.0 {
            first.face(rho2)
        } else {
            (0.0, 0.0)
        };
    }
    let (d1, d2) = (first.delta, second.delta);
    let (w1, w2) = (first.angle, second.angle);
    let mut angle = 0.0;
    // The kept arc that matters for a crossing inside the disc: the widest overlap of
    // [−w1, w1] with [gap − w2, gap + w2] over the turns, and which line each end is on.
    let mut widest = (0.0, false, false);
    for turn in [-2.0 * PI, 0.0, 2.0 * PI] {
        let (lo, hi) = (gap + turn - w2, gap + turn + w2);
        let length = (hi.min(w1) - lo.max(-w1)).max(0.0);
        angle += length;
        if length > widest.0 {
            widest = (length, -w1 >= lo, w1 <= hi);
        }
    }
    // Crossing point P: p·(1, 0) = d1, p·n2 = d2.
    let corner = (n2[1] != 0.0).then(|| [d1, (d2 - n2[0] * d1) / n2[1]]);
    let area = match corner {
        Some(p) if p[0] * p[0] + p[1] * p[1] < rho2 => {
            let (length, lo_on_first, hi_on_first) = widest;
            // Ends of the arc: on line 1 at (d1, ∓h1), on line 2 at d2 n2 ∓ h2 t2 with t2 the
            // normal turned by +π/2.
            let t2 = [-n2[1], n2[0]];
            let on_second = |sign: f64| {
                [
                    d2 * n2[0] + sign * second.half * t2[0],
                    d2 * n2[1] + sign * second.half * t2[1],
                ]
            };
            let start = if lo_on_first {
                [d1, -first.half]
            } else {
                on_second(-1.0)
            };
            let end = if hi_on_first {
                [d1, first.half]
            } else {
                on_second(1.0)
            };
            let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
            // Counter-clockwise: the arc from start to end, then end → P → start.
            (0.5 * (rho2 * length + cross(end, p) + cross(p, start))).clamp(0.0, PI * rho2)
        }
        _ => {
            // The chords do not cross inside the disc: each lies wholly on one side of the
            // other line (tested at its midpoint, the foot of the perpendicular δ n).
            let first_kept_by_second = d1 * n2[0] > d2;
            let second_kept_by_first = d2 * n2[0] > d1;
            let (s1, s2) = (first.face(rho2).1, second.face(rho2).1);
            match (first_kept_by_second, second_kept_by_first) {
                (true, true) => (s1 + s2 - PI * rho2).max(0.0),
                (true, false) => s1,
                (false, true) => s2,
                (false, false) => 0.0,
            }
        }
    };
    (angle, area)
}

/// Two unit vectors completing `n` (unit) to an orthonormal basis.
fn basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let helper = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = cross(n, helper);
    let e1 = scale(e1, 1.0 / norm(e1));
    (e1, cross(n, e1))
}

#[cfg(test)]
#[path = "ball_cut_tests.rs"]
mod tests;
