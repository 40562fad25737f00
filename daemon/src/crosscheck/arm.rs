//! The one difference of LAMMPS's `pair_style granular` from our law that a two-sphere collision
//! sees: LAMMPS takes the contact point's velocity with the full radii (`R_i ω_i + R_j ω_j`),
//! we with the distances to the contact point (`(R − ξ/2) ω`); both apply the torque at
//! `R − ξ/2`. This module integrates one collision with our law restated for one contact
//! ([`contact_law`], an independent second writing of the engine's, which it must reproduce with
//! our arm) and either arm, to measure what that difference does.

use super::collision::{Measurement, Sample, Tracker};
use crate::verify::collision::Collision;
use lsc_engine::math::{Vec3, add, cross, dot, norm, scale, sub};
use lsc_engine::physics::PairCoefficients;
use lsc_shared::scene::TimeStep;
use std::f64::consts::PI;

/// Geometry and motion of one contact between spheres i and j.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// Unit normal from j to i.
    pub normal: Vec3,
    /// Overlap ξ > 0, m.
    pub overlap: f64,
    /// R*, m.
    pub effective_radius: f64,
    /// Distance from each centre at which the contact point's velocity is taken, m.
    pub velocity_arm: f64,
    /// v_i − v_j, m/s.
    pub relative_velocity: Vec3,
    /// ω_i + ω_j, rad/s.
    pub omega_sum: Vec3,
}

/// Our visco-elastic Hertz–Mindlin law for one contact: the force on i, N, with the stored
/// tangential spring force `spring`, N, updated (rotated into the tangent plane with its length
/// kept, incremented by −8 G* a v_t dt, reset to cap − damping when sliding).
pub fn contact_law(k: &Contact, coef: &PairCoefficients, spring: &mut Vec3, dt: f64) -> Vec3 {
    let n = k.normal;
    let rho = 4.0 / 3.0 * coef.effective_youngs_modulus * k.effective_radius.sqrt();
    let overlap_rate = -dot(k.relative_velocity, n);
    let normal =
        (rho * k.overlap.sqrt() * (k.overlap + 1.5 * coef.normal_damping * overlap_rate)).max(0.0);
    let v_contact = sub(
        k.relative_velocity,
        cross(scale(k.omega_sum, k.velocity_arm), n),
    );
    let v_t = sub(v_contact, scale(n, dot(v_contact, n)));
    let projected = sub(*spring, scale(n, dot(*spring, n)));
    *spring = if norm(projected) > 0.0 {
        scale(projected, norm(*spring) / norm(projected))
    } else {
        [0.0; 3]
    };
    let a = (k.effective_radius * k.overlap).sqrt();
    *spring = sub(
        *spring,
        scale(v_t, 8.0 * coef.effective_shear_modulus * a * dt),
    );
    let damping = scale(v_t, -coef.tangential_damping * a);
    let mut tangential = add(*spring, damping);
    let cap = coef.friction * normal;
    if norm(tangential) > cap {
        tangential = scale(tangential, cap / norm(tangential));
        *spring = sub(tangential, damping);
    }
    add(scale(n, normal), tangential)
}

/// Which distance from a centre the contact point's velocity uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocityArm {
    /// R − ξ/2, the distance to the contact point (ours).
    ContactPoint,
    /// R, the full radius (LAMMPS 29 Sep 2021 `pair_style granular`).
    FullRadius,
}

/// Integrate `c` (velocity Verlet, as both codes) with our law and the contact-point velocity of
/// `arm`, and measure it with the cross-check's [`Tracker`].
pub fn run_with_arm(c: &Collision, arm: VelocityArm) -> Result<Measurement, String> {
    let scene = c.scene();
    let TimeStep::Fixed(dt) = scene.time.dt else {
        return Err("collision scene without a fixed step".into());
    };
    let r = c.radius;
    let mass = c.material.density * 4.0 / 3.0 * PI * r.powi(3);
    let inertia = 0.4 * mass * r * r;
    let coef = c.coefficients();
    let mobile = [!c.fixed_target, true];
    let mut s = Sample::default();
    for k in 0..2 {
        s.position[k] = scene.spheres[k].position;
        s.velocity[k] = scene.spheres[k].velocity;
        s.omega[k] = scene.spheres[k].angular_velocity;
    }
    let mut spring: Vec3 = [0.0; 3];
    let mut torque = [[0.0; 3]; 2];
    let mut tracker = Tracker::new(r, dt);
    tracker.push(&s);
    let max_steps = (200.0 * c.steps_per_contact) as u64;
    for step in 1..=max_steps {
        let kick = |s: &mut Sample, torque: &[Vec3; 2]| {
            for k in (0..2).filter(|&k| mobile[k]) {
                s.velocity[k] = add(s.velocity[k], scale(s.force[k], 0.5 * dt / mass));
                s.omega[k] = add(s.omega[k], scale(torque[k], 0.5 * dt / inertia));
            }
        };
        kick(&mut s, &torque);
        for k in (0..2).filter(|&k| mobile[k]) {
            s.position[k] = add(s.position[k], scale(s.velocity[k], dt));
        }
        let d = sub(s.position[1], s.position[0]);
        let overlap = 2.0 * r - norm(d);
        s.force = [[0.0; 3]; 2];
        torque = [[0.0; 3]; 2];
        if overlap > 0.0 {
            let lever = r - 0.5 * overlap;
            let velocity_arm = match arm {
                VelocityArm::ContactPoint => lever,
                VelocityArm::FullRadius => r,
            };
            let normal = scale(d, 1.0 / norm(d));
            let k = Contact {
                normal,
                overlap,
                effective_radius: 0.5 * r,
                velocity_arm,
                relative_velocity: sub(s.velocity[1], s.velocity[0]),
                omega_sum: add(s.omega[1], s.omega[0]),
            };
            let force = contact_law(&k, &coef, &mut spring, dt);
            s.force = [scale(force, -1.0), force];
            // The torque −(R − ξ/2) e_n × F_t on both spheres.
            let t = scale(cross(normal, force), -lever);
            torque = [t, t];
        } else {
            spring = [0.0; 3];
        }
        kick(&mut s, &torque);
        s.time = step as f64 * dt;
        if tracker.push(&s) {
            break;
        }
    }
    tracker
        .result()
        .ok_or_else(|| "the spheres never parted".to_string())
}
