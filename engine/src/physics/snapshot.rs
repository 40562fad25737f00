//! Engine snapshots: the dynamic state a checkpoint or settled state needs to continue a run bit
//! for bit.

use crate::math::Vec3;

/// Everything needed to continue a run bit for bit: the dynamic state of spheres and bodies, the
/// neighbour list with its contact history, and the step counters. The scene supplies the rest.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EngineSnapshot {
    /// Snapshot layout version.
    pub format: u32,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time at step 0, s.
    pub start_time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Sphere centres, m.
    pub position: Vec<Vec3>,
    /// Sphere velocities, m/s (prescribed ones for kinematic spheres).
    pub velocity: Vec<Vec3>,
    /// Sphere angular velocities, rad/s.
    pub omega: Vec<Vec3>,
    /// Sphere forces of the last evaluation, N.
    pub force: Vec<Vec3>,
    /// Sphere torques of the last evaluation, N m.
    pub torque: Vec<Vec3>,
    /// Body centres of mass, m.
    pub body_position: Vec<Vec3>,
    /// Body velocities, m/s.
    pub body_velocity: Vec<Vec3>,
    /// Body orientations [w, x, y, z].
    pub body_orientation: Vec<[f64; 4]>,
    /// Body-frame angular momenta, kg m²/s.
    pub body_angular_momentum: Vec<Vec3>,
    /// Body forces of the last evaluation, N.
    pub body_force: Vec<Vec3>,
    /// Body torques of the last evaluation, N m.
    pub body_torque: Vec<Vec3>,
    /// The engine's memory order: the scene id of the free sphere in each slot (empty: scene
    /// order). The pairs below are in slots, so a restored run keeps the same layout and bits.
    #[serde(default)]
    pub free_sphere_order: Vec<u32>,
    /// The scene id of the body in each body slot (empty: scene order); subspheres follow their
    /// bodies.
    #[serde(default)]
    pub body_order: Vec<u32>,
    /// Neighbour pairs, first sphere slot (row order).
    pub pair_first: Vec<u32>,
    /// Neighbour pairs, second sphere slot.
    pub pair_second: Vec<u32>,
    /// Stored tangential spring of each pair, N (empty without friction).
    pub pair_spring: Vec<Vec3>,
    /// Sphere centres at the last list build, m.
    pub position_at_build: Vec<Vec3>,
    /// List builds so far.
    pub list_builds: u64,
    /// Stored tangential springs of the sphere–plane contacts, N (empty without friction).
    pub plane_spring: Vec<Vec3>,
    /// Kinetic energy at the last step and at the last guard check, J.
    pub kinetic_energy: [f64; 2],
}

/// Current layout version of [`EngineSnapshot`]: 2 added the memory order (format 1 is read as
/// scene order).
pub const SNAPSHOT_FORMAT: u32 = 2;
