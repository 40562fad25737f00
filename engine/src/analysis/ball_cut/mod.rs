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
/// The reference of the tests only.
#[cfg(test)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HalfSpace {
    /// Unit normal pointing into the kept side.
    pub normal: [f64; 3],
    /// Offset of the plane from the centre along the normal, m.
    pub offset: f64,
}

/// Volume (m³) of the ball of radius `radius` (centred at the origin) inside every half-space of
/// `cuts`, or `None` when there are more than three or the configuration is within [`MARGIN`] of
/// a degenerate one (a corner on a plane, two planes meeting on the sphere, three planes meeting
/// on it), where the caller should integrate instead. The reference of the tests only.
#[cfg(test)]
pub(crate) fn cut_ball_volume(radius: f64, cuts: &[HalfSpace]) -> Option<f64> {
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
pub(crate) struct CutBall {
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
    /// `1 / sin2` (0 for parallel planes): the line's offsets take a product, not a division.
    inverse_sin2: f64,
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
    /// `1 / amplitude` (0 for parallel planes).
    inverse_amplitude: f64,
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
            let sin = sin2.max(0.0).sqrt();
            let direction = if sin2 > 0.0 {
                scale(cross(n[i], n[j]), 1.0 / sin)
            } else {
                [0.0; 3]
            };
            pairs[k] = Pair {
                cos,
                sin2,
                inverse_sin2: if sin2 > 0.0 { 1.0 / sin2 } else { 0.0 },
                sin,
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
                    inverse_amplitude: if amplitude > 0.0 {
                        1.0 / amplitude
                    } else {
                        0.0
                    },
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
    pub(crate) fn with_first_reversed(&self) -> Self {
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
        // atan2 is odd in its first argument.
        own.gap = -own.gap;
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
        // Half the length of each pair's line inside the ball, which is also half the chord it
        // makes on both planes' discs (0 where it misses; `None` for parallel planes).
        let mut halves = [None; 3];
        for (k, (i, j)) in PAIRS.into_iter().enumerate() {
            if !(present[i] && present[j]) {
                continue;
            }
            let line = self.pair_line(k, d).ok()?;
            if self.pairs[k].sin2 > 0.0 {
                halves[k] = Some(line.map_or(0.0, |l| l.half));
            }
            if let Some(line) = line {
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
                let mut chords = [None; 2];
                for ((chord, delta), i) in chords.iter_mut().zip(cutting).zip(others(j)) {
                    *chord = delta.map(|delta| match halves[pair_index(i, j)] {
                        Some(half) => Chord::on_line(delta, half),
                        None => Chord::new(rho2, delta),
                    });
                }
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
        let a = (d[i] - pair.cos * d[j]) * pair.inverse_sin2;
        let b = (d[j] - pair.cos * d[i]) * pair.inverse_sin2;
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
            half,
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
}

/// A configuration within [`MARGIN`] of a degenerate one: the caller integrates instead.
#[derive(Debug, Clone, Copy)]
struct Degenerate;

/// Where the line of two planes pierces the unit sphere, and the turning angle there as
/// `atan2` arguments.
#[derive(Debug, Clone, Copy)]
struct PairLine {
    /// Half its length inside the unit ball.
    half: f64,
    corners: [Vec3; 2],
    turning: [f64; 2],
}

impl PairLine {
    /// The turning angle at either corner, rad.
    fn angle(&self) -> f64 {
        atan2(self.turning[0], self.turning[1])
    }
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
        (d_other - line.cos * d_own) * line.inverse_amplitude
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

/// The index in [`PAIRS`] of the pair of planes `i` and `j` (different).
fn pair_index(i: usize, j: usize) -> usize {
    i + j - 1
}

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
        Self::on_line(delta, if q > 0.0 { q.sqrt() } else { 0.0 })
    }

    /// The chord at `delta` whose half-length `half` is already known (from the line where the
    /// two planes meet, [`PairLine`]; 0 when the line misses the disc): the same as
    /// [`Self::new`] without its square root.
    fn on_line(delta: f64, half: f64) -> Self {
        if half <= 0.0 {
            let angle = if delta < 0.0 { PI } else { 0.0 };
            return Self {
                delta,
                half: 0.0,
                angle,
            };
        }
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

mod grid;
pub(crate) use grid::GridLine;

#[cfg(test)]
mod tests;
