//! Volume of a ball cut by up to three planes, in closed form.
//!
//! The cut ball `K = B ∩ H₁ ∩ H₂ ∩ H₃` (`Hⱼ = {nⱼ·x ≥ dⱼ}`, x from the centre) is convex; by the
//! divergence theorem `3V = ∮ x·n dS = R·A_S − Σⱼ dⱼ Aⱼ`, with `Aⱼ` the area of its flat face on
//! plane j (a disc cut by at most two lines: [`super::piece::two_line_area`]) and `A_S` the area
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

use super::piece::{segment_area, two_line_area};
use crate::math::{Vec3, add, cross, dot, norm, scale};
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
}

/// Two planes' normals and their common line's direction.
#[derive(Debug, Clone, Copy, Default)]
struct Pair {
    /// Cosine of the angle between the normals.
    cos: f64,
    /// `1 − cos²`; 0 for parallel planes.
    sin2: f64,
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
            face.gap = face.relative[1].atan2(face.relative[0]);
        }
        Self {
            normals: n,
            count,
            pairs,
            faces,
        }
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
        let n = &self.normals;
        if !present.iter().any(|&p| p) {
            return Some(4.0 * PI / 3.0);
        }
        // Corners: the points where the lines of two planes pierce the sphere, kept when they
        // lie in the remaining half-space.
        let mut turning = 0.0;
        let mut edges = 0;
        for (k, (i, j)) in PAIRS.into_iter().enumerate() {
            let pair = &self.pairs[k];
            if !(present[i] && present[j]) || pair.sin2 <= 0.0 {
                continue; // Absent or parallel: no common line.
            }
            // The line: p0 + t u, p0 in the span of the normals.
            let a = (d[i] - pair.cos * d[j]) / pair.sin2;
            let b = (d[j] - pair.cos * d[i]) / pair.sin2;
            let p0 = add(scale(n[i], a), scale(n[j], b));
            let disc = 1.0 - dot(p0, p0);
            if disc.abs() < MARGIN {
                return None;
            }
            if disc < 0.0 {
                continue;
            }
            let third = 3 - i - j;
            let half = disc.sqrt();
            let mut kept_ends = 0;
            for corner in [
                add(p0, scale(pair.direction, -half)),
                add(p0, scale(pair.direction, half)),
            ] {
                if present[third] {
                    let margin = dot(n[third], corner) - d[third];
                    if margin.abs() < MARGIN {
                        return None;
                    }
                    if margin < 0.0 {
                        continue;
                    }
                }
                kept_ends += 1;
                let project = |v: Vec3| add(v, scale(corner, -dot(v, corner)));
                let (mi, mj) = (project(n[i]), project(n[j]));
                turning += norm(cross(mi, mj)).atan2(dot(mi, mj));
            }
            // The segment inside the ball lies partly in the remaining half-space iff an end
            // does (a half-space meets a segment in a segment).
            if kept_ends > 0 {
                edges += 1;
            }
        }
        let triple = if present == [true; 3] {
            let det = dot(n[0], cross(n[1], n[2]));
            if det == 0.0 {
                0
            } else {
                let p = scale(
                    add(
                        add(
                            scale(cross(n[1], n[2]), d[0]),
                            scale(cross(n[2], n[0]), d[1]),
                        ),
                        scale(cross(n[0], n[1]), d[2]),
                    ),
                    1.0 / det,
                );
                let inside = 1.0 - dot(p, p);
                if inside.abs() < MARGIN {
                    return None;
                }
                usize::from(inside > 0.0)
            }
        } else {
            0
        };
        // Faces: each plane's disc cut by the other planes' lines; a face is there iff an arc of
        // its circle bounds Ω (two lines cannot close a region inside a disc).
        let mut faces = 0;
        let mut arcs = 0.0;
        let mut flat = 0.0;
        for j in 0..3 {
            if !present[j] {
                continue;
            }
            let rho2 = 1.0 - d[j] * d[j];
            let rho = rho2.sqrt();
            let face = &self.faces[j];
            // The lines that cut the disc: their distance δ from its centre.
            let mut cutting = [None; 2];
            let mut empty = false;
            for (slot, i) in others(j).into_iter().enumerate() {
                if !present[i] {
                    continue;
                }
                let line = &face.lines[slot];
                if line.amplitude == 0.0 {
                    empty |= line.cos * d[j] < d[i];
                    continue;
                }
                cutting[slot] = Some((d[i] - line.cos * d[j]) / line.amplitude);
            }
            if empty {
                continue;
            }
            let (angle, area) = match cutting {
                [None, None] => (2.0 * PI, PI * rho2),
                [Some(delta), None] | [None, Some(delta)] => {
                    (kept_arc(delta / rho), segment_area(rho2, delta))
                }
                [Some(d1), Some(d2)] => (
                    two_arcs(d1 / rho, d2 / rho, face.gap),
                    two_line_area(rho2, d1, face.relative, d2),
                ),
            };
            if angle <= 0.0 {
                continue;
            }
            faces += 1;
            arcs += d[j] * angle;
            flat += d[j] * area;
        }
        if faces == 0 {
            // No flat face although a plane cuts the ball: nothing is left.
            return Some(0.0);
        }
        let chi = 2.0 - (faces as f64 - edges as f64 + triple as f64);
        let sphere_area = 2.0 * PI * chi - turning - arcs;
        Some(((sphere_area - flat) / 3.0).clamp(0.0, 4.0 * PI / 3.0))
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

/// Angle (rad) of a circle kept by one line at `g` radii from its centre (kept side beyond).
fn kept_arc(g: f64) -> f64 {
    if g >= 1.0 {
        0.0
    } else if g <= -1.0 {
        2.0 * PI
    } else {
        2.0 * g.acos()
    }
}

/// Angle (rad) of a circle kept by two lines at `g1` and `g2` radii from its centre whose
/// normals are `gap` rad apart: each keeps an arc centred on its normal of half-width acos(g).
fn two_arcs(g1: f64, g2: f64, gap: f64) -> f64 {
    if g1 >= 1.0 || g2 >= 1.0 {
        return 0.0;
    }
    if g1 <= -1.0 {
        return kept_arc(g2);
    }
    if g2 <= -1.0 {
        return kept_arc(g1);
    }
    let (w1, w2) = (g1.acos(), g2.acos());
    [-2.0 * PI, 0.0, 2.0 * PI]
        .iter()
        .map(|s| {
            let (lo, hi) = (gap + s - w2, gap + s + w2);
            (hi.min(w1) - lo.max(-w1)).max(0.0)
        })
        .sum()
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
