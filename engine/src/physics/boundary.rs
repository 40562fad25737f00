//! Boundaries: the periodic box (minimum image, wrapping) and flat rigid walls.

use crate::math::{Vec3, add, dot, scale};

/// The box and its periodic axes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Periodicity {
    /// Lower corner, m.
    pub lo: Vec3,
    /// Edge lengths, m.
    pub length: Vec3,
    /// Periodic axes.
    pub periodic: [bool; 3],
}

impl Periodicity {
    /// Minimum-image form of a separation vector whose components are within 1.5 box lengths
    /// (always true here: positions are wrapped at every neighbour-list build and move less than
    /// half the skin between builds). Branches instead of `round`, which is a libm call on the
    /// baseline x86-64 target.
    #[inline(always)]
    pub(crate) fn min_image(&self, mut d: Vec3) -> Vec3 {
        for a in 0..3 {
            if self.periodic[a] {
                let l = self.length[a];
                if d[a] > 0.5 * l {
                    d[a] -= l;
                } else if d[a] < -0.5 * l {
                    d[a] += l;
                }
            }
        }
        d
    }

    /// Map a point back into the box along the periodic axes.
    #[inline]
    pub fn wrap(&self, p: &mut Vec3) {
        for a in 0..3 {
            if self.periodic[a] {
                let rel = p[a] - self.lo[a];
                let w = rel - self.length[a] * (rel / self.length[a]).floor();
                // floor can round up to exactly L for tiny negative rel
                p[a] = self.lo[a] + if w >= self.length[a] { 0.0 } else { w };
            }
        }
    }
}

/// An infinite flat wall moving with a constant velocity; particles live on the side its normal
/// points to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlaneWall {
    /// A point of the plane at time 0, m.
    pub point: Vec3,
    /// Unit normal into the domain.
    pub normal: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Material index.
    pub material: u16,
}

impl PlaneWall {
    /// Signed distance of `p` from the plane at time `t`, m (positive on the particles' side).
    #[inline(always)]
    pub(crate) fn distance(&self, p: Vec3, t: f64) -> f64 {
        dot(p, self.normal) - self.offset(t)
    }

    /// `n · q(t)` for a point `q(t)` of the plane at time `t`, m: the distance of `p` is
    /// `n · p` minus this (the force pass computes it once per step, not once per sphere).
    #[inline(always)]
    pub fn offset(&self, t: f64) -> f64 {
        dot(add(self.point, scale(self.velocity, t)), self.normal)
    }
}
