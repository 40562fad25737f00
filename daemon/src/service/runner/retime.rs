//! The time step across the shear cell's phases: when the walls start (the filling settled) the
//! settled state is written and, with `dt = "auto"`, the step is chosen again for the shear
//! phase; contacts faster than the step was chosen for are warned about.

use super::{Loop, num};
use crate::service::state_files::{SETTLED_STATE_KIND, SettledState, write_json_atomically};
use lsc_engine::physics::TimeStepReport;
use lsc_engine::scene::TimeStepModel;
use lsc_shared::protocol::EventKind;

/// How the run's time step was chosen and may be chosen again.
pub(super) struct Timing {
    /// How the time step in force was chosen.
    pub(super) timestep: TimeStepReport,
    /// What the automatic step depends on, to choose it again when the walls start (`None`: the
    /// scene fixes dt, which then stays).
    pub(super) model: Option<TimeStepModel>,
    /// Choose the step of the shear phase before the first step (a run started from a settled
    /// state, whose walls move from the start).
    pub(super) retime_at_start: bool,
    /// Whether dt was forced past the limit (kept for checkpoints).
    pub(super) force_dt: bool,
    /// Largest contact normal speed already warned about, m/s (warned again only when twice
    /// as fast).
    pub(super) warned_normal_speed: f64,
}

impl Loop {
    /// The filling settled and the walls started: the event, the averaging window opened (when
    /// tied to the walls), the settled state written, the step chosen for the shear phase.
    pub(super) fn walls_started(&mut self) {
        let stats = self.run.sim.stats();
        let v = self
            .run
            .schedule
            .as_ref()
            .map(|s| s.shear_velocity)
            .unwrap_or(f64::NAN);
        self.emit(
            EventKind::WallsStarted,
            v,
            f64::NAN,
            format!(
                "filling settled at t = {:.4} s (kinetic energy {} J): walls started at ∓{} m/s",
                stats.time,
                num(stats.kinetic_energy),
                0.5 * v
            ),
        );
        if self.averaging.from.is_none()
            && self.averaging.averages.is_some()
            && let Err(e) = self.restart_averages(stats.time)
        {
            self.emit_failure(e);
        }
        if let Some(path) = self.run.files.settled_state.clone() {
            let settled = SettledState {
                kind: SETTLED_STATE_KIND.to_string(),
                scene: self.run.scene.name.clone(),
                time: stats.time,
                snapshot: self.run.sim.snapshot(),
            };
            match write_json_atomically(&path, &settled, self.run.files.file_mode) {
                Ok(()) => tracing::info!("settled state written to {}", path.display()),
                Err(e) => self.emit_failure(e),
            }
        }
        self.retime_for_shear();
    }

    /// With `dt = "auto"`: choose the step again when the walls start, for the largest normal
    /// contact speed of the settled bed and the shear velocity (see
    /// [`TimeStepModel::shear_phase`]); the end step follows so the end time stays.
    pub(super) fn retime_for_shear(&mut self) {
        let Some(model) = self.timing.model.as_ref() else {
            return;
        };
        let stats = self.run.sim.stats();
        let shear_velocity = self.run.schedule.as_ref().map_or(0.0, |s| s.shear_velocity);
        let old = self.timing.timestep;
        let (contact_speed, fastest_sphere) =
            lsc_engine::physics::bed_speeds(self.run.sim.as_ref());
        let measured = contact_speed.max(fastest_sphere);
        let new = model.shear_phase(measured, shear_velocity, &old);
        if new.dt <= old.dt {
            return;
        }
        // Walls started by the time limit: the bed may still be falling, keep the step.
        let settled = self
            .run
            .schedule
            .as_ref()
            .is_none_or(|s| self.timing.retime_at_start || s.is_settled(self.run.sim.as_ref()));
        if !settled {
            self.emit(
                EventKind::TimeStep,
                old.dt,
                old.dt,
                format!(
                    "the walls started by the time limit before the filling settled: the filling's step {} s stays",
                    num(old.dt)
                ),
            );
            return;
        }
        if let Err(e) = self.run.sim.set_dt(new.dt) {
            self.emit_failure(e);
            return;
        }
        // The engine's new step 0 (as `set_dt` computes it), so that a resumed run ends on the
        // same step.
        let start_time = stats.time - stats.steps as f64 * new.dt;
        self.run.end_step =
            lsc_engine::physics::end_step(self.run.scene.time.until, start_time, new.dt);
        self.timing.timestep = new;
        self.timing.warned_normal_speed = 0.0;
        let text = format!(
            "time step for the shear phase: dt {} → {} s, chosen for impacts at {:.4} m/s = {} × max(largest normal contact speed {:.4} m/s and grain speed {:.4} m/s of the settled bed, shear velocity {} m/s); {}",
            num(old.dt),
            num(new.dt),
            new.impact_speed,
            lsc_engine::physics::timestep::SHEAR_PHASE_SPEED_MARGIN,
            contact_speed,
            fastest_sphere,
            shear_velocity,
            new
        );
        self.emit(EventKind::TimeStep, new.dt, old.dt, text);
    }

    /// Warn when a contact was faster than the impact speed the step was chosen for (the guard
    /// still watches overlaps and energy); again only when twice as fast as last warned.
    pub(super) fn watch_normal_speed(&mut self) {
        let peak = self.run.sim.stats().peak_normal_speed;
        let assumed = self.timing.timestep.impact_speed;
        if peak > assumed && peak > 2.0 * self.timing.warned_normal_speed {
            self.timing.warned_normal_speed = peak;
            self.emit(
                EventKind::TimeStep,
                peak,
                assumed,
                format!(
                    "a contact's normal speed reached {peak:.4} m/s, above the {assumed:.4} m/s the time step {} s was chosen for (overlaps stay watched by the guard)",
                    num(self.timing.timestep.dt)
                ),
            );
        }
    }
}
