//! From a validated [`Scene`] to a running engine, in named steps: the memory estimate checked
//! (`memory`), materials to ids and the spheres collected (`spheres`), the cell's walls added
//! (`cell`), the bodies placed (`bodies`), the time step chosen (or a user step checked against
//! the stability limit) by [`crate::physics::timestep`] for what the scene gives it
//! (`time_step_inputs`), the engine started with the tangential law the pairs need and initial
//! overlaps checked (`engine_setup`).

pub mod anchors;
mod bodies;
mod cell;
mod engine_setup;
mod generate;
mod memory;
pub mod paper;
pub mod presets;
mod schedule;
mod spheres;
mod time_step_inputs;

pub(crate) use bodies::template;
pub use generate::Rng;
pub use memory::{DEFAULT_MAX_MEMORY_GIB, GIB, estimated_memory_bytes};
// The step's model and bound live with the rest of the time-step choice; a built scene hands
// them out, so they are named here too.
pub use crate::physics::timestep::{MIN_TIME_STEP, TimeStepModel};
pub use schedule::ShearSchedule;
pub use spheres::{listed_spheres, shuffled_order};

use crate::physics::timestep::check_step_count;
use crate::physics::{PairTable, Simulation, TimeStepReport};
use engine_setup::{EngineInputs, check_initial_overlaps, engine_settings, start_engine};
use lsc_shared::scene::{Scene, SceneError};
use memory::check_memory;
use spheres::{collect_spheres, material_id, material_table, plane_walls, require_mobile};
use time_step_inputs::{default_impact_speed, initial_release_speed, time_step_model};

/// Choices made on the command line rather than in the scene.
#[derive(Debug, Clone, Copy)]
pub struct BuildOptions {
    /// Accept a user time step above the stability limit.
    pub force_dt: bool,
    /// Largest memory the scene's engine may be estimated to need, bytes (`--max-memory`);
    /// checked before anything is allocated.
    pub max_memory_bytes: f64,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            force_dt: false,
            max_memory_bytes: DEFAULT_MAX_MEMORY_GIB * GIB,
        }
    }
}

/// A scene made ready to run.
pub struct BuiltScene {
    /// The shear cell's wall schedule (settle, then shear), if the scene has a cell.
    pub schedule: Option<ShearSchedule>,
    /// Sphere indices of the cell's wall spheres (empty without a cell).
    pub wall_spheres: std::ops::Range<usize>,
    /// The engine.
    pub simulation: Box<dyn Simulation>,
    /// How the time step was chosen.
    pub timestep: TimeStepReport,
    /// What the step depends on, for choosing it again when the walls start; `None` unless the
    /// scene has a cell, `dt = "auto"` and `shear_step = "auto"`.
    pub timestep_model: Option<TimeStepModel>,
    /// Names of the materials by id.
    pub material_names: Vec<String>,
}

/// Build the engine of a validated scene.
pub fn build(scene: &Scene, options: BuildOptions) -> Result<BuiltScene, SceneError> {
    let built = build_with_impact_speed(scene, options, scene.time.impact_speed)?;
    if scene.time.impact_speed.is_none() {
        // Overlapping spheres at the start fly apart at up to their elastic release speed: the
        // default impact speed (and with it dt and the guard's energy floor) must cover it.
        let release = initial_release_speed(scene, built.simulation.as_ref());
        if release > built.timestep.impact_speed {
            return build_with_impact_speed(scene, options, Some(release));
        }
    }
    Ok(built)
}

/// [`build`] with the impact speed given (or the default from the scene's motion when `None`).
fn build_with_impact_speed(
    scene: &Scene,
    options: BuildOptions,
    impact_speed: Option<f64>,
) -> Result<BuiltScene, SceneError> {
    scene.validate()?;
    check_memory(scene, options.max_memory_bytes)?;
    let (names, mats) = material_table(scene);
    let table = PairTable::new(&mats);
    let mut rng = Rng::new(scene.seed);
    let mut state = collect_spheres(&mut rng, scene, &names, &mats)?;
    let (wall_spheres, kinematic_groups) = cell::add_cell_walls(scene, &names, &mut state)?;
    let bodies = bodies::add_bodies(
        scene,
        &mats,
        &|n| material_id(&names, n),
        &mut state,
        &mut rng,
    )?;
    require_mobile(&state)?;
    let planes = plane_walls(scene, &names);

    let speed = impact_speed.unwrap_or_else(|| default_impact_speed(scene, &state, &planes));
    let model = time_step_model(scene, &state, &bodies, &planes, &mats, &table);
    let timestep = model.choose(scene.time.dt, speed, options.force_dt)?;
    check_step_count(scene.time.until, &timestep, options.force_dt)?;

    let inputs = EngineInputs {
        dt: timestep.dt,
        impact_speed: speed,
        planes,
        pairs: table,
        kinematic_groups,
    };
    let settings = engine_settings(scene, &state, &bodies, inputs)?;
    let simulation = start_engine(state, bodies, settings);
    check_initial_overlaps(scene, simulation.as_ref(), scene.spheres.len())?;
    let schedule = scene
        .cell
        .as_ref()
        .map(|cell| cell::shear_schedule(scene, cell, simulation.as_ref()));
    let keeps_model = timestep.automatic
        && scene.cell.is_some()
        && scene.time.shear_step == lsc_shared::scene::ShearStep::Auto;
    Ok(BuiltScene {
        schedule,
        wall_spheres,
        simulation,
        timestep,
        timestep_model: keeps_model.then_some(model),
        material_names: names,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::timestep::SHEAR_PHASE_SPEED_MARGIN;

    #[test]
    fn the_shear_phase_step_is_chosen_for_the_shear_and_never_shrinks() {
        let mut scene = presets::preset("demo").expect("demo preset").scene;
        let kept = build(&scene, BuildOptions::default()).expect("demo builds");
        assert!(
            kept.timestep_model.is_none(),
            "the filling's step is the default"
        );
        scene.time.shear_step = lsc_shared::scene::ShearStep::Auto;
        let built = build(&scene, BuildOptions::default()).expect("demo builds");
        let model = built
            .timestep_model
            .expect("shear_step = auto keeps its model");
        let filling = built.timestep;
        let v = scene.cell.as_ref().expect("a cell").shear_velocity;
        // A quiet settled bed: the shear velocity sets the speed.
        let shear = model.shear_phase(1e-3, v, &filling);
        assert_eq!(shear.impact_speed, SHEAR_PHASE_SPEED_MARGIN * v);
        assert!(shear.dt > filling.dt && shear.dt <= shear.stability_limit);
        assert_eq!(shear, model.automatic(shear.impact_speed));
        // A bed still moving fast: its speed counts, and the step never gets shorter.
        let busy = model.shear_phase(0.5, v, &filling);
        assert_eq!(
            busy.impact_speed,
            (SHEAR_PHASE_SPEED_MARGIN * 0.5).min(filling.impact_speed)
        );
        assert_eq!(model.shear_phase(10.0, v, &filling), filling);
        // A fixed step stays: no model.
        let mut fixed = scene.clone();
        fixed.time.dt = lsc_shared::scene::TimeStep::Fixed(filling.dt);
        let built = build(&fixed, BuildOptions::default()).expect("fixed dt builds");
        assert!(built.timestep_model.is_none());
    }
}
