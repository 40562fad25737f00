//! The end of a run: the checkpoint at stop, the field averages and final state written, the
//! summary logged, the last event and status published, the recording let go.

use super::{Loop, RunOutcome};
use crate::service::state_files::{FinalState, RunReport, write_atomically, write_json_atomically};
use lsc_engine::physics::GuardTrip;
use lsc_shared::protocol::EventKind;

impl Loop {
    /// End the run: the checkpoint at stop, the files written at the end, the last events and
    /// status; returns how the run ended.
    pub(super) fn shutdown(mut self) -> RunOutcome {
        let reason = self
            .phase
            .stopping
            .clone()
            .unwrap_or_else(|| "run complete".to_string());
        let finite_state = !matches!(self.phase.halted, Some(GuardTrip::NonFinite { .. }));
        if self.checkpoints.on_exit
            && finite_state
            && let Err(e) = self.write_checkpoint("at stop")
        {
            self.write_failed("checkpoint", e);
        }
        self.floods.summarise_refusals_due(true);
        let stats = self.run.sim.stats();
        let wall = self.publisher.start.at.elapsed().as_secs_f64();
        let stepping = (wall - self.publisher.start.idle.as_secs_f64()).max(0.0);
        let steps = stats.steps.saturating_sub(self.publisher.start.steps);
        if let Some(vtk) = &self.run.vtk {
            tracing::info!(
                "VTK files: {} particle snapshots in {} (particles.pvd, fields.pvd)",
                vtk.particle_files(),
                vtk.dir().display()
            );
        }
        tracing::info!(
            "done: t = {:.6} s, {} steps in {} of stepping ({:.0} steps/s; {} in all, paused or finished the rest), {} neighbour builds",
            stats.time,
            steps,
            lsc_shared::format::duration(stepping),
            steps as f64 / stepping.max(1e-9),
            lsc_shared::format::duration(wall),
            stats.neighbour_builds
        );
        self.write_fields_out();
        self.write_final_state(wall);
        if self.publisher.dropped_particles > 0 {
            tracing::warn!(
                "{} recorded particle snapshots were left out because the recorder lagged",
                self.publisher.dropped_particles
            );
        }
        self.phase.stopping = Some(reason.clone());
        self.emit(EventKind::Stopping, f64::NAN, f64::NAN, reason);
        self.publish_fields(true, true);
        self.publish_due(true);
        // Dropping the queue lets the recorder write its summary and close the file.
        self.out.recorder = None;
        RunOutcome {
            guard_trip: self.phase.halted.clone(),
            steps,
            wall_seconds: wall,
            failed_writes: self.events.failed_writes.into_values().collect(),
        }
    }

    /// `--fields-out`: the running averages as JSON, and their summary in the log.
    fn write_fields_out(&mut self) {
        let (Some(path), Some(a)) = (self.run.files.fields_out.clone(), &self.averaging.averages)
        else {
            return;
        };
        let mut fields = a.averages();
        fields.run = Some(lsc_engine::analysis::average::RunInfo::of_scene(
            &self.run.scene,
        ));
        let written = fields
            .to_json()
            .map_err(|e| format!("cannot encode {}: {e}", path.display()))
            .and_then(|text| {
                write_atomically(&path, self.run.files.file_mode, |file| {
                    std::io::Write::write_all(file, text.as_bytes())
                })
            });
        match written {
            Ok(()) => {
                tracing::info!("{}", fields.summary().replace('\n', "\n  "));
                tracing::info!("field averages written to {}", path.display());
            }
            Err(e) => self.write_failed("field averages", e),
        }
    }

    /// `--final-state`: positions, velocities and the run's statistics after `wall` seconds.
    fn write_final_state(&mut self, wall: f64) {
        let Some(path) = self.run.files.final_state.clone() else {
            return;
        };
        let stats = self.run.sim.stats();
        let report = RunReport {
            time: stats.time,
            steps: stats.steps,
            dt: self.run.sim.dt(),
            wall_seconds: wall,
            stopped_by_guard: self.phase.halted.clone(),
            // Ended, and every output it promised written: a run whose fields, checkpoint or
            // recording failed (a full disk) is not complete, whatever its clock says.
            complete: self.phase.finished
                && self.events.failed_writes.is_empty()
                && (self.run.files.recording.is_none() || self.out.recording()),
        };
        let fs = FinalState::new(
            self.run.sim.as_ref(),
            &report,
            self.timing.timestep,
            self.run.wall_spheres.clone(),
        );
        match write_json_atomically(&path, &fs, self.run.files.file_mode) {
            Ok(()) => tracing::info!("final state written to {}", path.display()),
            Err(e) => self.write_failed("final state", e),
        }
    }
}
