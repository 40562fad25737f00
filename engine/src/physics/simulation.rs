//! What the rest of the program sees of a running simulation: the [`Simulation`] trait, the
//! settings an engine is built with, the figures of a step and the contacts for analysis.

use super::body::BodySet;
use super::boundary::{Periodicity, PlaneWall};
use super::material::PairTable;
use super::state::SphereState;
use crate::math::Vec3;
use lsc_shared::scene::GuardSettings;
use std::fmt;

/// Largest overlap seen in a force pass (and where), for the guard and the status.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct OverlapRecord {
    /// Overlap / smaller radius.
    pub fraction: f64,
    /// Overlap, m.
    pub overlap: f64,
    /// Sphere index.
    pub sphere: usize,
    /// Partner sphere, or `None` for a plane wall.
    pub partner: Option<usize>,
}

impl OverlapRecord {
    /// The larger of two records; ties go to the lower sphere index so the result does not
    /// depend on how the work was split.
    pub fn max(self, other: Self) -> Self {
        if other.fraction > self.fraction
            || (other.fraction == self.fraction
                && (other.sphere, other.partner) < (self.sphere, self.partner))
        {
            other
        } else {
            self
        }
    }
}

/// Settings of an engine that do not change during a run.
#[derive(Debug, Clone)]
pub(crate) struct EngineSettings {
    /// Time step, s.
    pub dt: f64,
    /// Box and periodic axes.
    pub periodicity: Periodicity,
    /// Gravitational acceleration, m/s².
    pub gravity: Vec3,
    /// Flat walls.
    pub planes: Vec<PlaneWall>,
    /// Contact constants of every material pair.
    pub pairs: PairTable,
    /// Verlet skin, m.
    pub skin: f64,
    /// Guard thresholds.
    pub guard: GuardSettings,
    /// Kinetic energy below which the jump criterion is not applied, J.
    pub energy_floor: f64,
    /// Groups of kinematic spheres whose prescribed velocity can be changed while running (the
    /// shear cell's two walls), as sphere index ranges.
    pub kinematic_groups: Vec<std::ops::Range<usize>>,
}

/// Figures of the last step, for progress lines, status and benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StepStats {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Translational + rotational kinetic energy of the mobile spheres, J.
    pub kinetic_energy: f64,
    /// The guard's last energy balance: energy created beyond the walls' work as a fraction
    /// of the energy in motion and in the contacts (negative: dissipated; NaN: no balance yet).
    pub energy_created_fraction: f64,
    /// Touching pairs (sphere–sphere and sphere–plane).
    pub contacts: usize,
    /// Largest overlap of the last force pass.
    pub max_overlap: OverlapRecord,
    /// Largest relative normal speed of a touching pair (or sphere and plane) in the last force
    /// pass, m/s.
    pub max_normal_speed: f64,
    /// Largest `max_normal_speed` since the time step was last set, m/s: compared with the
    /// impact speed the step was chosen for.
    pub peak_normal_speed: f64,
    /// Neighbour-list builds so far.
    pub neighbour_builds: u64,
    /// Pairs in the Verlet list.
    pub listed_pairs: usize,
}

/// A running simulation of spheres, whatever its contact law.
pub trait Simulation: Send {
    /// Advance one step; stops (and leaves the state as it is) when the guard trips.
    fn step(&mut self) -> Result<(), GuardTrip>;
    /// The sphere state, in scene order (a copy made on demand when the engine keeps its own
    /// arrays in another order: for figures that need every sphere, not for counts).
    fn state(&self) -> &SphereState;
    /// Number of spheres (mobile, kinematic and subspheres).
    fn sphere_count(&self) -> usize;
    /// Number of mobile (non-kinematic) spheres.
    fn mobile_count(&self) -> usize;
    /// Number of rigid bodies.
    fn body_count(&self) -> usize;
    /// Figures of the last step.
    fn stats(&self) -> StepStats;
    /// The time step, s.
    fn dt(&self) -> f64;
    /// Change the time step to `dt` (s) from the next step on; the simulated time stays
    /// continuous and the peak normal speed starts afresh. Errors say why a step is refused.
    fn set_dt(&mut self, dt: f64) -> Result<(), String>;
    /// The stages this scene runs (for the start-up log).
    fn stages(&self) -> Vec<String>;
    /// Bytes of per-contact tangential history held (0 without friction).
    fn history_bytes(&self) -> usize;
    /// Bytes held by the state, the neighbour list, the pair buffers and the contact history.
    fn memory_bytes(&self) -> usize;
    /// Every touching contact of the last force evaluation, in a fixed order (pairs in list
    /// order, then sphere–plane contacts by sphere): for stress and fabric analysis.
    fn contacts(&self) -> Vec<ContactView>;
    /// The rigid bodies (empty for a scene of spheres).
    fn bodies(&self) -> &BodySet;
    /// The dynamic state, for checkpoints and settled states.
    fn snapshot(&self) -> EngineSnapshot;
    /// Continue from a snapshot of the same scene; errors say what does not match.
    fn restore(&mut self, snapshot: &EngineSnapshot) -> Result<(), String>;
    /// Index of the first subsphere of a body (the sphere count when there are none).
    fn member_start(&self) -> usize;
    /// Set the prescribed velocity (m/s) of kinematic group `group`; it takes effect at the next
    /// step. Errors say why (unknown group).
    fn set_group_velocity(&mut self, group: usize, velocity: Vec3) -> Result<(), String>;
}

/// One contact as the analysis sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactView {
    /// First sphere.
    pub sphere: usize,
    /// Second sphere, or `None` for a plane wall.
    pub partner: Option<usize>,
    /// Force on the first sphere from the partner, N.
    pub force: Vec3,
    /// Branch vector r_i − r_j (minimum image), m; for a plane, from the contact point on the
    /// plane to the sphere centre.
    pub branch: Vec3,
    /// Point of contact, m (midway through the overlap).
    pub point: Vec3,
}

/// The step at which a run whose step 0 is at `start_time` (s) reaches `end_time` (s) with steps
/// of `dt` (s): whole steps, the last one ending at or just past it. Every end step of a run is
/// computed here, so an interrupted and resumed run ends on the same step as an uninterrupted one.
pub fn end_step(end_time: f64, start_time: f64, dt: f64) -> u64 {
    ((end_time - start_time) / dt - 1e-9).ceil().max(0.0) as u64
}

/// How fast a bed still moves, m/s: the largest relative normal speed of a touching pair in the
/// last force pass, and the largest speed of a mobile sphere (a filling whose walls started by
/// the time limit may still be falling). The shear phase's time step is chosen from the larger.
pub fn bed_speeds(sim: &dyn Simulation) -> (f64, f64) {
    let st = sim.state();
    let fastest_sphere = (0..st.len())
        .filter(|&i| !st.kinematic[i])
        .map(|i| crate::math::norm(st.velocity[i]))
        .fold(0.0, f64::max);
    (sim.stats().max_normal_speed, fastest_sphere)
}

/// Why the guard stopped the run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GuardTrip {
    /// A position, velocity or angular velocity became NaN or infinite.
    NonFinite {
        /// Step number at which it was seen.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Up to 8 offending sphere indices.
        spheres: Vec<usize>,
        /// Which quantity of the first one.
        quantity: String,
    },
    /// Two spheres (or a sphere and a wall) overlap by more than allowed.
    Overlap {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Sphere index.
        sphere: usize,
        /// Partner: a sphere index, or `None` for a plane wall.
        partner: Option<usize>,
        /// Overlap, m.
        overlap: f64,
        /// Overlap / smaller radius.
        fraction: f64,
        /// Allowed fraction.
        limit: f64,
    },
    /// Kinetic energy grew by more than the allowed factor between two checks.
    EnergyJump {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Kinetic energy at the previous check, J.
        before: f64,
        /// Kinetic energy now, J.
        after: f64,
        /// Allowed growth factor.
        limit: f64,
        /// Sphere with the largest speed now.
        fastest_sphere: usize,
        /// Its speed, m/s.
        fastest_speed: f64,
    },
    /// The grains' kinetic + gravitational + elastic energy rose between two checks by more than
    /// the moving walls put in, beyond the allowed fraction of the energy in motion and in the
    /// contacts: energy created from nothing (damping and friction only take it out).
    EnergyCreated {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Step of the previous check.
        since_step: u64,
        /// Energy created: the rise beyond the walls' work, J.
        created: f64,
        /// The energy in motion and in the contacts at the previous check plus the walls'
        /// work, J.
        scale: f64,
        /// Work the walls did on the grains between the checks, J.
        wall_work: f64,
        /// Allowed fraction of `scale`.
        limit: f64,
    },
    /// A mobile sphere left the domain across a non-periodic side by more than its diameter:
    /// it escaped through a gap in the walls (or was flung out), and the run no longer holds
    /// the grains it was set up with.
    LeftDomain {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Sphere index.
        sphere: usize,
        /// Its centre, m.
        position: [f64; 3],
        /// The axis it left along (0 = x, 1 = y, 2 = z).
        axis: usize,
    },
}

impl fmt::Display for GuardTrip {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            GuardTrip::NonFinite {
                step,
                time,
                spheres,
                quantity,
            } => write!(
                f,
                "stability guard: non-finite {quantity} at step {step}, t = {time:.6e} s, spheres {spheres:?}"
            ),
            GuardTrip::Overlap {
                step,
                time,
                sphere,
                partner,
                overlap,
                fraction,
                limit,
            } => {
                let p = match partner {
                    Some(j) => format!("sphere {j}"),
                    None => "a plane wall".to_string(),
                };
                write!(
                    f,
                    "stability guard: overlap {overlap:.4e} m = {:.2} % of the smaller radius (limit {:.1} %) \
                     between sphere {sphere} and {p} at step {step}, t = {time:.6e} s; the time step is too \
                     large or the contacts too soft for this load",
                    100.0 * fraction,
                    100.0 * limit
                )
            }
            GuardTrip::EnergyJump {
                step,
                time,
                before,
                after,
                limit,
                fastest_sphere,
                fastest_speed,
            } => write!(
                f,
                "stability guard: kinetic energy jumped from {before:.4e} J to {after:.4e} J (more than {limit}x) \
                 at step {step}, t = {time:.6e} s; fastest sphere {fastest_sphere} at {fastest_speed:.4e} m/s"
            ),
            GuardTrip::EnergyCreated {
                step,
                time,
                since_step,
                created,
                scale,
                wall_work,
                limit,
            } => write!(
                f,
                "stability guard: {created:.4e} J of energy created from nothing between steps {since_step} and \
                 {step} (t = {time:.6e} s): the kinetic, gravitational and elastic energy rose by that much \
                 beyond the walls' work ({wall_work:.4e} J), {:.0} % of the energy in motion and in the contacts \
                 ({scale:.4e} J; limit {:.0} %); the time step is too large for these contacts",
                100.0 * created / scale.max(f64::MIN_POSITIVE),
                100.0 * limit
            ),
            GuardTrip::LeftDomain {
                step,
                time,
                sphere,
                position,
                axis,
            } => write!(
                f,
                "stability guard: sphere {sphere} left the domain along {} at step {step}, t = {time:.6e} s \
                 (centre [{:.4e}, {:.4e}, {:.4e}] m); a gap in the walls, or a grain flung out",
                ["x", "y", "z"][*axis],
                position[0],
                position[1],
                position[2]
            ),
        }
    }
}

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
pub(crate) const SNAPSHOT_FORMAT: u32 = 2;
