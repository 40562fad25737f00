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
use crate::math::{add, cross, dot, norm, scale};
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
    if cuts.len() > 3 || radius.is_nan() || radius <= 0.0 {
        return None;
    }
    // Unit ball; planes that miss it are all or nothing (a plane within 1e-9 of tangent cuts off
    // under 1e-17 of the volume).
    let mut planes = [([0.0; 3], 0.0); 3];
    let mut count = 0;
    for c in cuts {
        let d = c.offset / radius;
        if !d.is_finite() || c.normal.iter().any(|v| !v.is_finite()) {
            return None;
        }
        if d >= 1.0 - 1e-9 {
            return Some(0.0);
        }
        if d > -1.0 + 1e-9 {
            planes[count] = (c.normal, d);
            count += 1;
        }
    }
    let planes = &planes[..count];
    let unit = unit_volume(planes)?;
    Some(unit * radius * radius * radius)
}

/// [`cut_ball_volume`] for the unit ball and planes that all cut it.
fn unit_volume(planes: &[([f64; 3], f64)]) -> Option<f64> {
    if planes.is_empty() {
        return Some(4.0 * PI / 3.0);
    }
    let m = planes.len();
    // Corners: the points where the lines of two planes pierce the sphere, kept when they lie
    // in the remaining half-space.
    let mut turning = 0.0;
    let mut edges = 0;
    for i in 0..m {
        for j in i + 1..m {
            let (ni, di) = planes[i];
            let (nj, dj) = planes[j];
            let c = dot(ni, nj);
            let s2 = 1.0 - c * c;
            if s2 <= 0.0 {
                continue; // Parallel: no common line.
            }
            // The line: p0 + t u, p0 in the span of the normals.
            let a = (di - c * dj) / s2;
            let b = (dj - c * di) / s2;
            let p0 = add(scale(ni, a), scale(nj, b));
            let disc = 1.0 - dot(p0, p0);
            if disc.abs() < MARGIN {
                return None;
            }
            if disc < 0.0 {
                continue;
            }
            let u = scale(cross(ni, nj), 1.0 / s2.sqrt());
            let half = disc.sqrt();
            let mut kept_ends = 0;
            for corner in [add(p0, scale(u, -half)), add(p0, scale(u, half))] {
                let mut kept = true;
                for (k, &(nk, dk)) in planes.iter().enumerate() {
                    if k != i && k != j {
                        let margin = dot(nk, corner) - dk;
                        if margin.abs() < MARGIN {
                            return None;
                        }
                        kept &= margin > 0.0;
                    }
                }
                if kept {
                    kept_ends += 1;
                    let project = |n: [f64; 3]| add(n, scale(corner, -dot(n, corner)));
                    let (mi, mj) = (project(ni), project(nj));
                    turning += norm(cross(mi, mj)).atan2(dot(mi, mj));
                }
            }
            // The segment inside the ball lies partly in the remaining half-space iff an end
            // does (a half-space meets a segment in a segment).
            if kept_ends > 0 {
                edges += 1;
            }
        }
    }
    let triple = if m == 3 {
        let (n0, d0) = planes[0];
        let (n1, d1) = planes[1];
        let (n2, d2) = planes[2];
        let det = dot(n0, cross(n1, n2));
        if det == 0.0 {
            0
        } else {
            let p = scale(
                add(
                    add(scale(cross(n1, n2), d0), scale(cross(n2, n0), d1)),
                    scale(cross(n0, n1), d2),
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
    // Faces: each plane's disc cut by the other planes' lines; a face is there iff an arc of its
    // circle bounds Ω (two lines cannot close a region inside a disc).
    let mut faces = 0;
    let mut arcs = 0.0;
    let mut flat = 0.0;
    for (j, &(nj, dj)) in planes.iter().enumerate() {
        let rho2 = 1.0 - dj * dj;
        let rho = rho2.sqrt();
        let (e1, e2) = basis(nj);
        // In the plane's own coordinates: kept iff m·u ≥ δ (|m| = 1), or all/nothing.
        let mut lines: [([f64; 2], f64); 2] = [([0.0; 2], 0.0); 2];
        let mut count = 0;
        let mut empty = false;
        for (i, &(ni, di)) in planes.iter().enumerate() {
            if i == j {
                continue;
            }
            let c = dot(ni, nj);
            let along = [dot(ni, e1), dot(ni, e2)];
            let amplitude = (along[0] * along[0] + along[1] * along[1]).sqrt();
            if amplitude == 0.0 {
                empty |= c * dj < di;
                continue;
            }
            lines[count] = (
                [along[0] / amplitude, along[1] / amplitude],
                (di - c * dj) / amplitude,
            );
            count += 1;
        }
        if empty {
            continue;
        }
        let lines = &lines[..count];
        let angle = kept_angle(lines, rho);
        if angle <= 0.0 {
            continue;
        }
        faces += 1;
        arcs += dj * angle;
        flat += dj * disc_area(rho2, lines);
    }
    if faces == 0 {
        // No flat face although a plane cuts the ball: nothing is left.
        return Some(0.0);
    }
    let chi = 2.0 - (faces as f64 - edges as f64 + triple as f64);
    let sphere_area = 2.0 * PI * chi - turning - arcs;
    Some(((sphere_area - flat) / 3.0).clamp(0.0, 4.0 * PI / 3.0))
}

/// Angle (rad) of the circle of radius `rho` on the kept side of every line `m·u ≥ δ`.
fn kept_angle(lines: &[([f64; 2], f64)], rho: f64) -> f64 {
    // Each line keeps an arc centred on its normal's direction, of half-width acos(δ/ρ).
    let mut arcs = [(0.0, 0.0); 2];
    let mut count = 0;
    for &(m, delta) in lines {
        let g = delta / rho;
        if g >= 1.0 {
            return 0.0;
        }
        if g > -1.0 {
            arcs[count] = (m[1].atan2(m[0]), g.acos());
            count += 1;
        }
    }
    match &arcs[..count] {
        [] => 2.0 * PI,
        [(_, w)] => 2.0 * w,
        [(c1, w1), (c2, w2), ..] => {
            let gap = c2 - c1;
            [-2.0 * PI, 0.0, 2.0 * PI]
                .iter()
                .map(|s| {
                    let (lo, hi) = (gap + s - w2, gap + s + w2);
                    (hi.min(*w1) - lo.max(-w1)).max(0.0)
                })
                .sum()
        }
    }
}

/// Area of the disc of radius² `rho2` at the origin on the kept side of every line `m·u ≥ δ`.
fn disc_area(rho2: f64, lines: &[([f64; 2], f64)]) -> f64 {
    match lines {
        [] => PI * rho2,
        [(_, d)] => segment_area(rho2, *d),
        [(m1, d1), (m2, d2), ..] => {
            // Rotate so the first normal is (1, 0).
            let n2 = [m1[0] * m2[0] + m1[1] * m2[1], m1[0] * m2[1] - m1[1] * m2[0]];
            two_line_area(rho2, *d1, n2, *d2)
        }
    }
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
