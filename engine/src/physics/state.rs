//! Structure-of-arrays state of all spheres (f64). Mobile and kinematic spheres share the arrays;
//! kinematic ones (walls, fixed or driven spheres) have no mass and move with their prescribed
//! velocity, acting as infinitely massive contact partners.

use crate::math::Vec3;

/// Per-sphere state, one entry per sphere in scene order.
#[derive(Debug, Clone, Default)]
pub struct SphereState {
    /// Centres, m.
    pub position: Vec<Vec3>,
    /// Velocities of the centres, m/s.
    pub velocity: Vec<Vec3>,
    /// Angular velocities, rad/s.
    pub omega: Vec<Vec3>,
    /// Contact forces of the last evaluation, N.
    pub force: Vec<Vec3>,
    /// Contact torques about the centres of the last evaluation, N·m.
    pub torque: Vec<Vec3>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Masses, kg (0 for kinematic spheres).
    pub mass: Vec<f64>,
    /// 1/m, 1/kg (0 for kinematic spheres).
    pub inv_mass: Vec<f64>,
    /// 1/I with I = (2/5) m R², 1/(kg m²) (0 for kinematic spheres).
    pub inv_inertia: Vec<f64>,
    /// Material index into the scene's material list.
    pub material: Vec<u16>,
    /// Rigid body the sphere belongs to; spheres of one body never interact.
    pub body: Vec<u32>,
    /// True for kinematic spheres (prescribed motion, infinite mass).
    pub kinematic: Vec<bool>,
}

/// What is needed to add one sphere.
#[derive(Debug, Clone, Copy)]
pub struct SphereInit {
    /// Centre, m.
    pub position: Vec3,
    /// Velocity (prescribed velocity if kinematic), m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub omega: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Density, kg/m³ (ignored for kinematic spheres).
    pub density: f64,
    /// Material index.
    pub material: u16,
    /// Prescribed motion (infinitely massive).
    pub kinematic: bool,
}

impl SphereState {
    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no spheres.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Append a sphere as its own body; returns its index.
    pub fn push(&mut self, s: SphereInit) -> usize {
        let i = self.len();
        let (mass, inv_mass, inv_inertia) = if s.kinematic {
            (0.0, 0.0, 0.0)
        } else {
            let m = s.density * 4.0 / 3.0 * std::f64::consts::PI * s.radius.powi(3);
            (m, 1.0 / m, 1.0 / (0.4 * m * s.radius * s.radius))
        };
        self.position.push(s.position);
        self.velocity.push(s.velocity);
        self.omega.push(s.omega);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.radius.push(s.radius);
        self.mass.push(mass);
        self.inv_mass.push(inv_mass);
        self.inv_inertia.push(inv_inertia);
        self.material.push(s.material);
        self.body.push(i as u32);
        self.kinematic.push(s.kinematic);
        i
    }

    /// Number of mobile (non-kinematic) spheres.
    pub fn mobile_count(&self) -> usize {
        self.kinematic.iter().filter(|k| !**k).count()
    }
}
