//! Two-sphere collisions integrated by the real engine, and the analytic results they are checked
//! against: Hertz contact time, visco-elastic restitution (series and Padé forms), Γ.

use lsc_engine::math::{dot, norm, sub};
use lsc_engine::physics::PairCoefficients;
use lsc_engine::physics::timestep::hertz_contact_time;
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::{Domain, Material, Scene, SphereSpec, TimeStep};
use statrs::function::gamma::gamma;
use std::f64::consts::PI;

/// A two-sphere collision to integrate.
#[derive(Debug, Clone, Copy)]
pub struct Collision {
    /// Material of both spheres.
    pub material: Material,
    /// Radius of both spheres, m.
    pub radius: f64,
    /// Relative approach speed, m/s.
    pub speed: f64,
    /// Angle of incidence from the normal, rad.
    pub angle: f64,
    /// The target sphere is kinematic (fixed) instead of free.
    pub fixed_target: bool,
    /// Steps per elastic Hertz contact time.
    pub steps_per_contact: f64,
}

/// What a collision produced.
#[derive(Debug, Clone, Copy, Default)]
pub struct CollisionResult {
    /// Duration of ξ > 0, s (crossings interpolated linearly).
    pub overlap_time: f64,
    /// Duration of a non-zero contact force, s.
    pub force_time: f64,
    /// Largest overlap, m.
    pub max_overlap: f64,
    /// Normal coefficient of restitution.
    pub restitution: f64,
    /// Tangential velocity after / before (of the centre, relative to the target).
    pub tangential_ratio: f64,
    /// Rebound spin of the projectile times its radius, m/s (positive = rolling sense).
    pub spin_times_radius: f64,
    /// Normal restitution from the normal impulse, J_n/(m* v_n) − 1 (the normal turns during an
    /// oblique contact on a sphere, so this is the definition the impulse theory uses).
    pub impulse_restitution: f64,
    /// Tangential restitution from the tangential impulse, 1 + J_t/(m v_t) (J_t opposes v_t).
    pub impulse_tangential_ratio: f64,
    /// Time step used, s.
    pub dt: f64,
    /// Wall seconds spent stepping.
    pub wall_seconds: f64,
}

impl Collision {
    /// Effective mass of the pair, kg.
    pub fn effective_mass(&self) -> f64 {
        let m = self.material.density * 4.0 / 3.0 * PI * self.radius.powi(3);
        if self.fixed_target { m } else { m / 2.0 }
    }

    /// Effective radius R*, m.
    pub fn effective_radius(&self) -> f64 {
        self.radius / 2.0
    }

    /// Contact constants of the pair.
    pub fn coefficients(&self) -> PairCoefficients {
        PairCoefficients::new(&self.material, &self.material)
    }

    /// Elastic Hertz contact time at this speed, s.
    pub fn hertz_contact_time(&self) -> f64 {
        hertz_contact_time(
            self.effective_mass(),
            self.effective_radius(),
            self.coefficients().effective_youngs_modulus,
            self.speed,
        )
    }

    /// The scene of this collision: the target at the origin, the projectile on the +x side moving
    /// in the x–y plane at `angle` from −x, placed so that the line of centres is along x at the
    /// moment of first contact, 1 % of the radius (along x) before it.
    pub fn scene(&self) -> Scene {
        let r = self.radius;
        let dir = [-self.angle.cos(), self.angle.sin(), 0.0];
        let travel = 0.01 * r / self.angle.cos().max(1e-3);
        let start = [2.0 * r - travel * dir[0], -travel * dir[1], 0.0];
        let (v_projectile, v_target) = if self.fixed_target {
            (dir.map(|c| c * self.speed), [0.0; 3])
        } else {
            (
                dir.map(|c| c * 0.5 * self.speed),
                dir.map(|c| -c * 0.5 * self.speed),
            )
        };
        let l = 20.0 * r;
        Scene {
            name: "collision".to_string(),
            seed: 0,
            material: self.material,
            materials: Default::default(),
            domain: Domain {
                min: [-l; 3],
                max: [l; 3],
                periodic: [false; 3],
                gravity: [0.0; 3],
            },
            time: lsc_shared::scene::TimeSettings {
                dt: TimeStep::Fixed(self.hertz_contact_time() / self.steps_per_contact),
                until: 1.0,
                impact_speed: Some(self.speed),
                ..Default::default()
            },
            neighbour: Default::default(),
            guard: Default::default(),
            spheres: vec![
                SphereSpec {
                    diameter: 2.0 * r,
                    position: [0.0; 3],
                    velocity: v_target,
                    angular_velocity: [0.0; 3],
                    fixed: self.fixed_target,
                    material: "default".into(),
                },
                SphereSpec {
                    diameter: 2.0 * r,
                    position: if self.fixed_target {
                        start
                    } else {
                        // Both move: the approach is shared, so start twice as far back.
                        [2.0 * r - 2.0 * travel * dir[0], -2.0 * travel * dir[1], 0.0]
                    },
                    velocity: v_projectile,
                    angular_velocity: [0.0; 3],
                    fixed: false,
                    material: "default".into(),
                },
            ],
            generated: Vec::new(),
            planes: Vec::new(),
            bodies: Vec::new(),
            fills: Vec::new(),
            cell: None,
        }
    }

    /// Integrate the collision with the engine and measure it.
    pub fn run(&self) -> CollisionResult {
        let scene = self.scene();
        let built = build(
            &scene,
            BuildOptions {
                force_dt: true,
                ..BuildOptions::default()
            },
        )
        .expect("verification scene is valid");
        let mut sim = built.simulation;
        let dt = sim.dt();
        let r = self.radius;
        let start = std::time::Instant::now();
        let state = sim.state();
        let v0 = sub(state.velocity[1], state.velocity[0]);
        let n0 = [1.0, 0.0, 0.0];
        let vn0 = dot(v0, n0);
        let vt0 = v0[1];
        let mut prev_overlap = 2.0 * r - norm(sub(state.position[1], state.position[0]));
        let mut t_prev = 0.0;
        let (mut t_in, mut t_out) = (None, None);
        let mut force_steps = 0u64;
        let mut max_overlap: f64 = 0.0;
        let (mut impulse_n, mut impulse_t) = (0.0, 0.0);
        let max_steps = (40.0 * self.steps_per_contact) as u64 + 10_000;
        for _ in 0..max_steps {
            if sim.step().is_err() {
                break;
            }
            let st = sim.state();
            let t = sim.stats().time;
            let overlap = 2.0 * r - norm(sub(st.position[1], st.position[0]));
            if norm(st.force[1]) > 0.0 {
                force_steps += 1;
                // Impulse on the projectile in the instantaneous contact frame.
                let d = sub(st.position[1], st.position[0]);
                let n = d.map(|c| c / norm(d));
                impulse_n += dot(st.force[1], n) * dt;
                impulse_t += dot(st.force[1], [-n[1], n[0], 0.0]) * dt;
            }
            max_overlap = max_overlap.max(overlap);
            if prev_overlap <= 0.0 && overlap > 0.0 && t_in.is_none() {
                t_in = Some(t_prev + dt * (-prev_overlap) / (overlap - prev_overlap));
            }
            if prev_overlap > 0.0 && overlap <= 0.0 && t_in.is_some() {
                t_out = Some(t_prev + dt * prev_overlap / (prev_overlap - overlap));
                break;
            }
            prev_overlap = overlap;
            t_prev = t;
        }
        let st = sim.state();
        let v1 = sub(st.velocity[1], st.velocity[0]);
        let d = sub(st.position[1], st.position[0]);
        let n1 = d.map(|c| c / norm(d));
        let vn1 = dot(v1, n1);
        // Tangent of the final normal in the x–y plane.
        let t1 = [-n1[1], n1[0], 0.0];
        let vt1 = dot(v1, t1);
        // Spin about z: a projectile on the +x side sliding along +y rolls with ω_z > 0.
        let spin = st.omega[1][2] * r;
        CollisionResult {
            overlap_time: match (t_in, t_out) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            },
            force_time: force_steps as f64 * dt,
            max_overlap,
            restitution: -vn1 / vn0,
            tangential_ratio: if vt0 != 0.0 { vt1 / vt0 } else { vt1 },
            spin_times_radius: spin,
            impulse_restitution: impulse_n / (self.effective_mass() * -vn0) - 1.0,
            impulse_tangential_ratio: if vt0 != 0.0 {
                1.0 + impulse_t / (self.effective_mass() * vt0)
            } else {
                0.0
            },
            dt,
            wall_seconds: start.elapsed().as_secs_f64(),
        }
    }
}

/// Dimensionless impact speed v* = β^{1/2} v^{1/10} with β = (3/2) A_n (ρ/m*)^{2/5}.
pub fn scaled_impact_speed(c: &Collision) -> f64 {
    let coef = c.coefficients();
    let rho = 4.0 / 3.0 * coef.effective_youngs_modulus * c.effective_radius().sqrt();
    let beta = 1.5 * coef.normal_damping * (rho / c.effective_mass()).powf(0.4);
    beta.sqrt() * c.speed.powf(0.1)
}

/// C₁ = √π Γ(3/5) / (2^{1/5} 5^{2/5} Γ(21/10)) of the restitution series (Ramírez et al. 1999).
pub fn restitution_series_c1() -> f64 {
    PI.sqrt() * gamma(0.6) / (2f64.powf(0.2) * 5f64.powf(0.4) * gamma(2.1))
}

/// Restitution series to second order: ε = 1 − C₁ v*² + C₂ v*⁴, C₂ = (3/5) C₁².
pub fn restitution_series(v_star: f64) -> f64 {
    let c1 = restitution_series_c1();
    let c2 = 0.6 * c1 * c1;
    1.0 - c1 * v_star.powi(2) + c2 * v_star.powi(4)
}

/// Padé approximant of the restitution (Müller & Pöschel 2011), valid across v*.
pub fn restitution_pade(v_star: f64) -> f64 {
    let a = 0.501086;
    let v = v_star;
    (1.0 + a * v)
        / (1.0
            + a * v
            + restitution_series_c1() * v * v
            + 0.577977 * v.powi(3)
            + 0.532178 * v.powi(4))
}

/// Chung & Ooi (2011) test 1: glass spheres (E 48 GPa, ν 0.2, ρ 2800 kg/m³, R 10 mm).
pub fn glass() -> Material {
    Material {
        youngs_modulus: 48e9,
        poisson_ratio: 0.2,
        friction: 0.0,
        density: 2800.0,
        normal_damping: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_and_series_constant_match_the_reference_values() {
        assert!((gamma(0.5) - PI.sqrt()).abs() < 1e-14);
        assert!((gamma(5.0) - 24.0).abs() < 1e-12);
        // Ramírez et al. (1999): C₁ = 1.15345
        assert!((restitution_series_c1() - 1.15345).abs() < 1e-5);
    }
}
