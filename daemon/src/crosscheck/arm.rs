//! The one difference of LAMMPS's `pair_style granular` from our law that a two-sphere collision
//! sees: LAMMPS takes the contact point's velocity with the full radii (`R_i ω_i + R_j ω_j`),
//! we with the distances to the contact point (`(R − ξ/2) ω`); both apply the torque at
//! `R − ξ/2`. This module integrates one collision with our contact law
//! ([`contact_force`]) and either arm, to measure what that difference does.

use super::collision::{Measurement, Sample, Tracker};
use crate::verify::collision::Collision;
use lsc_engine::math::{Vec3, add, norm, scale, sub};
use lsc_engine::physics::MindlinCoulomb;
use lsc_engine::physics::contact::{ContactKinematics, contact_force};
use lsc_shared::scene::TimeStep;
use std::f64::consts::PI;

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
            let k = ContactKinematics {
                normal: scale(d, 1.0 / norm(d)),
                overlap,
                effective_radius: 0.5 * r,
                arm_i: velocity_arm,
                arm_j: velocity_arm,
                relative_velocity: sub(s.velocity[1], s.velocity[0]),
                omega_i: s.omega[1],
                omega_j: s.omega[0],
            };
            let cf = contact_force::<MindlinCoulomb>(&k, &coef, &mut spring, dt);
            s.force = [scale(cf.force_on_i, -1.0), cf.force_on_i];
            let t = scale(cf.normal_cross_tangential, -lever);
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
