//! The split-bottom shear cell of a scene: its wall spheres added to the state (the domain must
//! be periodic along x with the cell's length) and the wall schedule of a run (settle, then
//! shear).

use super::ShearSchedule;
use super::bodies;
use super::spheres::material_id;
use crate::math::norm;
use crate::physics::{Simulation, SphereState};
use lsc_shared::scene::{CellSpec, Scene, SceneError};
use std::ops::Range;

/// Default settling threshold: mean kinetic energy per grain below this fraction of m g d_p.
pub(crate) const DEFAULT_SETTLE_FRACTION: f64 = 1e-4;

/// The cell's wall spheres, added to `state`: all of them, and the two kinematic groups (left and
/// right L) the engine moves. Nothing without a cell.
pub(crate) fn add_cell_walls(
    scene: &Scene,
    names: &[String],
    state: &mut SphereState,
) -> Result<(Range<usize>, Vec<Range<usize>>), SceneError> {
    let Some(cell) = &scene.cell else {
        return Ok((0..0, Vec::new()));
    };
    let d = &scene.domain;
    if !d.periodic[0] || ((d.max[0] - d.min[0]) / cell.length - 1.0).abs() > 1e-9 {
        return Err(SceneError::new(
            "domain",
            format!(
                "x from {} to {} m, periodic = {}",
                d.min[0], d.max[0], d.periodic[0]
            ),
            format!(
                "periodic along x with length cell.length = {} m",
                cell.length
            ),
        ));
    }
    let material = material_id(names, &cell.material);
    let (left, right) = bodies::add_cell_walls(cell, material, scene.seed, state);
    Ok((left.start..right.end, vec![left, right]))
}

/// The wall schedule of `cell` for the built `simulation`: its grains, and the settling
/// threshold (the cell's, or [`DEFAULT_SETTLE_FRACTION`] of m g d_wall per grain).
pub(crate) fn shear_schedule(
    scene: &Scene,
    cell: &CellSpec,
    simulation: &dyn Simulation,
) -> ShearSchedule {
    let bodies = simulation.bodies();
    let grains = if bodies.is_empty() {
        simulation.state().mobile_count()
    } else {
        bodies.len()
    };
    let grain_mass = if bodies.is_empty() {
        simulation
            .state()
            .mass
            .iter()
            .cloned()
            .find(|m| *m > 0.0)
            .unwrap_or(0.0)
    } else {
        bodies.mass[0]
    };
    ShearSchedule {
        walls: (0, 1),
        shear_velocity: cell.shear_velocity,
        settle_kinetic_energy: cell.settle_kinetic_energy.unwrap_or(
            DEFAULT_SETTLE_FRACTION
                * grain_mass
                * norm(scene.domain.gravity)
                * cell.wall_sphere_diameter,
        ),
        settle_max_time: cell.settle_max_time,
        grains,
        started_at: None,
    }
}
