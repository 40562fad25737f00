//! The rigid bodies of an exported scene posed from one atoms frame of LAMMPS's `fix
//! rigid/small` (which dumps only the atoms): each body's centre of mass, velocity, axis and spin
//! read off its subspheres, the subspheres placed beside their centre as the engine keeps them,
//! so the engine's coarse-graining sees the bodies LAMMPS moved.
//!
//! Exact for the paper's grains: rods of equal subspheres along the body's x axis, symmetric
//! about their middle, so the centre of mass is the mean of the subsphere centres and the
//! rotation about the axis is not seen by any field. Other shapes are refused (a subsphere is
//! then not where the pose puts it).

use lsc_engine::physics::{BodySet, SphereState};
use nalgebra::{UnitQuaternion, Vector3};

/// How far a subsphere may lie from where its posed body puts it, in its radii: LAMMPS keeps
/// rigid bodies rigid to round-off.
pub const POSE_TOLERANCE_RADII: f64 = 1e-6;

/// The bodies of `template` (the built scene's) posed from the subspheres of `state` (one
/// atoms frame read into the sphere arrays), whose positions are set beside each body's centre;
/// `period_x` is the box along a periodic x (its start and length, m). The error names the
/// atom that is not where its body's shape puts it.
pub fn pose_bodies(
    template: &BodySet,
    state: &mut SphereState,
    period_x: Option<(f64, f64)>,
) -> Result<BodySet, String> {
    let mut bodies = template.clone();
    let base = template.first_sphere.first().copied().unwrap_or(0);
    let unwrap = |reference: f64, x: f64| match period_x {
        Some((_, length)) => x - length * ((x - reference) / length).round(),
        None => x,
    };
    for b in 0..template.len() {
        let members = template.first_sphere[b]..template.first_sphere[b + 1];
        if members.is_empty() {
            continue;
        }
        let first = members.start;
        let mut at: Vec<[f64; 3]> = Vec::with_capacity(members.len());
        for s in members.clone() {
            let p = state.position[s];
            at.push([unwrap(state.position[first][0], p[0]), p[1], p[2]]);
        }
        let n = at.len() as f64;
        let mut centre = [0.0; 3];
        let mut velocity = [0.0; 3];
        for (k, s) in members.clone().enumerate() {
            for a in 0..3 {
                centre[a] += at[k][a] / n;
                velocity[a] += state.velocity[s][a] / n;
            }
        }
        let last = at.len() - 1;
        let axis = Vector3::from(at[last]) - Vector3::from(at[0]);
        let orientation = if last == 0 {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::rotation_between(&Vector3::x(), &axis).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
            })
        };
        for (k, s) in members.clone().enumerate() {
            let arm = orientation.transform_vector(&Vector3::from(template.offsets[s - base]));
            let expected = Vector3::from(centre) + arm;
            let miss = (Vector3::from(at[k]) - expected).norm();
            // A NaN position is as wrong as a far one.
            if miss.is_nan() || miss > POSE_TOLERANCE_RADII * state.radius[s] {
                return Err(format!(
                    "atom {}: {miss:.3e} m from where body {b}'s shape puts it (allowed {POSE_TOLERANCE_RADII} of its radius; only rods of subspheres along their axis are read)",
                    s + 1
                ));
            }
        }
        // The centre wrapped into the box as the engine keeps it, its subspheres beside it.
        let shift = match period_x {
            Some((start, length)) => length * ((centre[0] - start) / length).floor(),
            None => 0.0,
        };
        for (k, s) in members.clone().enumerate() {
            state.position[s] = [at[k][0] - shift, at[k][1], at[k][2]];
        }
        centre[0] -= shift;
        let spin = orientation.inverse_transform_vector(&Vector3::from(state.omega[first]));
        let inertia = template.inertia[b];
        bodies.position[b] = centre;
        bodies.velocity[b] = velocity;
        bodies.orientation[b] = [orientation.w, orientation.i, orientation.j, orientation.k];
        bodies.angular_momentum[b] = [0, 1, 2].map(|a| inertia[a] * spin[a]);
    }
    Ok(bodies)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_engine::physics::NewBody;

    const R: f64 = 0.004;
    /// Box along x: start and length, m.
    const PERIOD: (f64, f64) = (0.0, 0.1);

    /// One rod of three touching subspheres along body x, its template pose at the origin.
    fn rod() -> (BodySet, SphereState) {
        let offsets = [[-2.0 * R, 0.0, 0.0], [0.0, 0.0, 0.0], [2.0 * R, 0.0, 0.0]];
        let mut bodies = BodySet::default();
        bodies.push(NewBody {
            position: [0.05, 0.0, 0.02],
            velocity: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
            angular_velocity_space: [0.0; 3],
            mass: 1e-3,
            inertia: [1e-8, 2e-8, 2e-8],
            first_sphere: 0,
            offsets: &offsets,
        });
        let state = SphereState {
            position: vec![[0.0; 3]; 3],
            velocity: vec![[0.0; 3]; 3],
            omega: vec![[0.0; 3]; 3],
            radius: vec![R; 3],
            ..SphereState::default()
        };
        (bodies, state)
    }

    #[test]
    fn a_rod_across_the_periodic_boundary_is_posed_whole() {
        let (template, mut state) = rod();
        // Along (1, 1, 0)/√2 with its middle at x = 0.001: LAMMPS wraps the first atom to the far end.
        let axis = [
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
            0.0,
        ];
        let middle = [0.001, 0.01, 0.02];
        for (k, s) in [-1.0, 0.0, 1.0].iter().enumerate() {
            let mut p = [0, 1, 2].map(|a| middle[a] + s * 2.0 * R * axis[a]);
            p[0] = p[0].rem_euclid(PERIOD.1);
            state.position[k] = p;
            state.velocity[k] = [0.3, 0.0, -0.1];
        }
        assert!(state.position[0][0] > 0.09, "the first atom is wrapped");
        let bodies = pose_bodies(&template, &mut state, Some(PERIOD)).unwrap();
        for a in 0..3 {
            assert!((bodies.position[0][a] - middle[a]).abs() < 1e-15);
            assert!((bodies.axis(0)[a] - axis[a]).abs() < 1e-12);
        }
        assert_eq!(bodies.velocity[0], [0.3, 0.0, -0.1]);
        // The subspheres lie beside the centre, the first just below x = 0, as the engine keeps them.
        assert!(state.position[0][0] < 0.0 && state.position[0][0] > -0.01);
    }

    #[test]
    fn a_shape_that_is_not_the_rod_is_refused_naming_the_atom() {
        let (template, mut state) = rod();
        state.position = vec![
            [0.05, 0.0, 0.02],
            [0.05 + 2.0 * R, 0.0, 0.02],
            [0.05 + 2.0 * R, 2.0 * R, 0.02],
        ];
        let e = pose_bodies(&template, &mut state, Some(PERIOD)).unwrap_err();
        assert!(e.starts_with("atom 1:") || e.starts_with("atom 2:"), "{e}");
        assert!(e.contains("body 0"), "{e}");
    }
}
