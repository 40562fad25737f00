//! Particle alignment with the flow (paper §V.A): the angle θx between a body's principal axis
//! and the flow direction x, folded so that an axis and its reverse give the same angle.
//!
//! Spheres have no axis, so for sphere-only scenes this stage has nothing to do; rigid bodies
//! pass their long axis (body x in the space frame, `BodySet::axis`).

use crate::math::{Vec3, norm};
use std::f64::consts::FRAC_PI_2;

/// The flow direction X of the shear cell.
pub(crate) const FLOW_DIRECTION: Vec3 = [1.0, 0.0, 0.0];

/// θx of a body with principal axis `axis`, rad, in `[0, π/2]`: the paper's
/// `θx = π/2 − |π/2 − arccos(P_v·X / (|P_v| |X|))|` with X the flow direction x. 0 means aligned
/// with the flow, π/2 perpendicular to it. `None` for a zero or non-finite axis.
pub fn alignment_angle(axis: Vec3) -> Option<f64> {
    let length = norm(axis);
    if !(length.is_finite() && length > 0.0) {
        return None;
    }
    // |X| = 1. Rounding can push the cosine a hair outside [−1, 1].
    let cosine =
        (axis[0] * FLOW_DIRECTION[0] + axis[1] * FLOW_DIRECTION[1] + axis[2] * FLOW_DIRECTION[2])
            / length;
    let angle = cosine.clamp(-1.0, 1.0).acos();
    Some(FRAC_PI_2 - (FRAC_PI_2 - angle).abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_4, PI};

    #[test]
    fn alignment_angle_limits_and_symmetry() {
        let close = |a: Option<f64>, b: f64| (a.unwrap_or(f64::NAN) - b).abs() < 1e-15;
        assert!(close(alignment_angle([2.0, 0.0, 0.0]), 0.0));
        assert!(close(alignment_angle([-3.0, 0.0, 0.0]), 0.0));
        assert!(close(alignment_angle([0.0, 1.0, 0.0]), FRAC_PI_2));
        assert!(close(alignment_angle([0.0, 0.0, -1.0]), FRAC_PI_2));
        assert!(close(alignment_angle([1.0, 1.0, 0.0]), FRAC_PI_4));
        assert!(close(alignment_angle([-1.0, 0.0, 1.0]), FRAC_PI_4));
        // The folded form equals arccos(|cos|) for every direction.
        for k in 0..100 {
            let phi = k as f64 * PI / 50.0;
            let a = [phi.cos(), 0.3 * phi.sin(), phi.sin()];
            let expected = (a[0].abs() / norm(a)).min(1.0).acos();
            assert!(close(alignment_angle(a), expected), "{a:?}");
        }
        assert_eq!(alignment_angle([0.0; 3]), None);
        assert_eq!(alignment_angle([f64::NAN, 1.0, 0.0]), None);
        assert_eq!(alignment_angle([f64::INFINITY, 1.0, 0.0]), None);
    }
}
