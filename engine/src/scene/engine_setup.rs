//! The engine of a scene started: its settings (periodic box, neighbour skin, the guard's energy
//! floor), the tangential law picked (no history when μ = 0), and initial overlaps refused.

use crate::physics::{
    BodySet, Engine, EngineSettings, Frictionless, MindlinCoulomb, PairTable, Periodicity,
    PlaneWall, Simulation, SphereState,
};
use lsc_shared::scene::{Scene, SceneError};
use std::ops::Range;

/// What the engine's settings take from the building steps before them.
pub(crate) struct EngineInputs {
    /// The chosen time step, s.
    pub(crate) dt: f64,
    /// The impact speed the step was chosen for, m/s (it also sets the guard's energy floor).
    pub(crate) impact_speed: f64,
    /// The plane walls.
    pub(crate) planes: Vec<PlaneWall>,
    /// Pair coefficients of the materials by id.
    pub(crate) pairs: PairTable,
    /// Sphere ranges moved together by the schedule (the cell's walls).
    pub(crate) kinematic_groups: Vec<Range<usize>>,
}

/// The engine settings of `scene` for its spheres and bodies; refuses a periodic length shorter
/// than twice the reach of the largest sphere (diameter plus skin).
pub(crate) fn engine_settings(
    scene: &Scene,
    state: &SphereState,
    bodies: &BodySet,
    inputs: EngineInputs,
) -> Result<EngineSettings, SceneError> {
    let max_radius = state.radius.iter().cloned().fold(0.0, f64::max);
    let skin = scene.neighbour.skin_fraction * 2.0 * max_radius;
    let d = &scene.domain;
    let length = [
        d.max[0] - d.min[0],
        d.max[1] - d.min[1],
        d.max[2] - d.min[2],
    ];
    for a in 0..3 {
        let reach = 2.0 * max_radius + skin;
        if d.periodic[a] && length[a] < 2.0 * reach {
            return Err(SceneError::new(
                "domain.max",
                format!("{:?} (length {:.4e} m along axis {a})", d.max, length[a]),
                format!(
                    "periodic lengths of at least 2 (largest diameter + skin) = {:.4e} m",
                    2.0 * reach
                ),
            ));
        }
    }
    let member_start = bodies.first_sphere.first().copied().unwrap_or(state.len());
    let total_mass: f64 = state.mass[..member_start].iter().chain(&bodies.mass).sum();
    let max_mass = state.mass[..member_start]
        .iter()
        .chain(&bodies.mass)
        .cloned()
        .fold(0.0, f64::max);
    let speed = inputs.impact_speed;
    Ok(EngineSettings {
        dt: inputs.dt,
        periodicity: Periodicity {
            lo: d.min,
            length,
            periodic: d.periodic,
        },
        gravity: d.gravity,
        planes: inputs.planes,
        pairs: inputs.pairs,
        skin,
        guard: scene.guard,
        energy_floor: 0.5 * speed * speed * (1e-3 * total_mass + max_mass),
        kinematic_groups: inputs.kinematic_groups,
    })
}

/// The engine with the tangential law the pairs need: Mindlin–Coulomb when any pair has friction,
/// else frictionless (no tangential history).
pub(crate) fn start_engine(
    state: SphereState,
    bodies: BodySet,
    settings: EngineSettings,
) -> Box<dyn Simulation> {
    if settings.pairs.any_friction() {
        Box::new(Engine::<MindlinCoulomb>::new(state, bodies, settings, 0.0))
    } else {
        Box::new(Engine::<Frictionless>::new(state, bodies, settings, 0.0))
    }
}

/// Refuse initial overlaps beyond `guard.max_overlap_fraction` of the smaller radius, naming the
/// sphere (the first `explicit` are the scene's listed spheres).
pub(crate) fn check_initial_overlaps(
    scene: &Scene,
    simulation: &dyn Simulation,
    explicit: usize,
) -> Result<(), SceneError> {
    let worst = simulation.stats().max_overlap;
    if worst.fraction > scene.guard.max_overlap_fraction {
        let name = |i: usize| {
            if i < explicit {
                format!("sphere[{i}]")
            } else {
                format!("generated sphere {i}")
            }
        };
        let partner = match worst.partner {
            Some(j) => name(j),
            None => "a plane".to_string(),
        };
        return Err(SceneError::new(
            format!("{}.position", name(worst.sphere)),
            format!(
                "{:?} (overlaps {partner} by {:.2} % of the smaller radius)",
                simulation.state().position[worst.sphere],
                100.0 * worst.fraction
            ),
            format!(
                "initial overlaps up to guard.max_overlap_fraction = {} of the smaller radius",
                scene.guard.max_overlap_fraction
            ),
        ));
    }
    Ok(())
}
