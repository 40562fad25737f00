//! The scene step of `lscd run`: the engine built from the scene (within the memory bound), the
//! settled filling of `--start-from` put into it, the end step, and the plan logged.

use super::{RunArgs, bad_input, other};
use crate::error::CommandError;
use crate::service::Checkpoint;
use crate::service::state_files::{SETTLED_STATE_KIND, SettledState};
use lsc_engine::physics::{Simulation, TimeStepReport, end_step};
use lsc_engine::scene::{
    BuildOptions, DEFAULT_MAX_MEMORY_GIB, GIB, ShearSchedule, TimeStepModel, build,
};
use lsc_shared::scene::Scene;
use std::path::Path;

/// The engine of a run and how its time step was chosen.
pub(super) struct Engine {
    /// The engine.
    pub(super) sim: Box<dyn Simulation>,
    /// The shear schedule of a cell.
    pub(super) schedule: Option<ShearSchedule>,
    /// How the time step in force was chosen.
    pub(super) timestep: TimeStepReport,
    /// What the automatic step depends on (`None`: the scene fixes dt).
    pub(super) timestep_model: Option<TimeStepModel>,
    /// Wall spheres of the cell (not grains).
    pub(super) wall_spheres: std::ops::Range<usize>,
    /// Whether dt may exceed the stability limit (`--force-dt`, or the checkpoint's).
    pub(super) force_dt: bool,
    /// Whether it starts from a settled filling (`--start-from`): the walls move at once.
    pub(super) from_settled: bool,
}

/// Build the engine of `scene` (`--force-dt` or the checkpoint's, `--max-memory`) and, with
/// `--start-from`, put the settled filling into it and start the walls.
pub(super) fn build_engine(
    args: &RunArgs,
    scene: &Scene,
    resume: Option<&Checkpoint>,
) -> Result<Engine, CommandError> {
    let start_from = args
        .start_from
        .as_deref()
        .map(|p| read_settled(p).map(|s| (p, s)))
        .transpose()?;
    let force_dt = args.force_dt || resume.is_some_and(|c| c.force_dt);
    let built = build(
        scene,
        BuildOptions {
            force_dt,
            max_memory_bytes: args.max_memory.unwrap_or(DEFAULT_MAX_MEMORY_GIB) * GIB,
        },
    )
    .map_err(|e| bad_input(format!("scene: {e}")))?;
    let mut engine = Engine {
        sim: built.simulation,
        schedule: built.schedule,
        timestep: built.timestep,
        timestep_model: built.timestep_model,
        wall_spheres: built.wall_spheres,
        force_dt,
        from_settled: start_from.is_some(),
    };
    if let Some((path, settled)) = &start_from {
        engine.start_from(path, settled)?;
    }
    Ok(engine)
}

impl Engine {
    /// Put a settled filling into the engine and start the walls at once.
    fn start_from(&mut self, path: &Path, settled: &SettledState) -> Result<(), CommandError> {
        let from = path.display();
        self.sim.restore(&settled.snapshot).map_err(|e| {
            bad_input(format!(
                "--start-from = {from}: {e} (made from scene \"{}\")",
                settled.scene
            ))
        })?;
        if let Some(s) = self.schedule.as_mut() {
            let v = s.shear_velocity;
            s.set_walls(self.sim.as_mut(), v).map_err(other)?;
            s.started_at = Some(self.sim.stats().time);
        }
        tracing::info!(
            "started from the settled state {from} at t = {:.4} s",
            self.sim.stats().time
        );
        Ok(())
    }

    /// The step the run ends at: whole steps from the run's start time, so a resumed run ends
    /// where the uninterrupted one would (the checkpoint keeps its end step unless `--until`
    /// changes it).
    pub(super) fn end_step(
        &self,
        scene: &Scene,
        until: Option<f64>,
        resume: Option<&Checkpoint>,
    ) -> u64 {
        let stats = self.sim.stats();
        let dt = self.sim.dt();
        let start_time = stats.time - stats.steps as f64 * dt;
        match (resume, until) {
            (Some(c), None) => c.end_step,
            (Some(c), Some(_)) => end_step(scene.time.until, c.snapshot.start_time, dt),
            (None, _) => end_step(scene.time.until, start_time, dt),
        }
    }

    /// Log what is about to run: the scene, the time step, the stages, the end and the shear
    /// cell's plan.
    pub(super) fn log_plan(&self, scene: &Scene, name: &str, end_step: u64, headless: bool) {
        let state = self.sim.state();
        tracing::info!(
            "scene \"{}\": {} spheres ({} mobile), daemon name \"{name}\"{}",
            scene.name,
            state.len(),
            state.mobile_count(),
            if headless { " (headless)" } else { "" }
        );
        tracing::info!("{}", self.timestep);
        for stage in self.sim.stages() {
            tracing::info!("stage: {stage}");
        }
        tracing::info!(
            "running to t = {} s ({} steps)",
            scene.time.until,
            end_step.saturating_sub(self.sim.stats().steps)
        );
        if let Some(s) = self.schedule.as_ref().filter(|s| s.started_at.is_none()) {
            tracing::info!(
                "shear cell: walls at rest until the mean kinetic energy per grain is below {:.3e} J \
                 (or t = {} s), then moving at ∓{:.4} m/s",
                s.settle_kinetic_energy,
                s.settle_max_time,
                0.5 * s.shear_velocity
            );
        }
    }
}

/// Read the settled filling of `--start-from`.
fn read_settled(path: &Path) -> Result<SettledState, CommandError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        bad_input(format!(
            "--start-from = {}: cannot read it: {e}",
            path.display()
        ))
    })?;
    let settled: SettledState = serde_json::from_str(&text).map_err(|e| {
        bad_input(format!(
            "--start-from = {}: not a settled-state file: {e}",
            path.display()
        ))
    })?;
    if settled.kind != SETTLED_STATE_KIND {
        return Err(bad_input(format!(
            "--start-from = {}: kind \"{}\": allowed \"{SETTLED_STATE_KIND}\"",
            path.display(),
            settled.kind
        )));
    }
    Ok(settled)
}
