//! The status frame: the run's state, pace, settings, averages and files, as published and
//! recorded.

use super::Loop;
use super::process;
use lsc_shared::protocol::{
    ErrorTarget, FrameHeader, MAX_ERROR_TARGETS, RunState, StatusFrame, Text,
};

impl Loop {
    /// The status frame now, numbered next.
    pub(super) fn status(&mut self) -> StatusFrame {
        let seq = self.publisher.next_status_seq();
        let s = self.run.sim.stats();
        let state = self.state();
        let sps = self.publisher.rate.rate();
        let remaining = self.run.end_step.saturating_sub(s.steps) as f64;
        let eta = if matches!(state, RunState::Running | RunState::Filling) && sps > 0.0 {
            remaining / sps
        } else if remaining == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        let grains = match &self.run.schedule {
            Some(sch) => sch.grains,
            None if self.run.sim.body_count() > 0 => self.run.sim.body_count(),
            None => self.run.sim.mobile_count(),
        };
        let (wall, target) = match &self.run.schedule {
            Some(sch) if sch.started_at.is_some() => (sch.shear_velocity, sch.shear_velocity),
            Some(sch) => (0.0, sch.shear_velocity),
            None => (f64::NAN, f64::NAN),
        };
        let mut error_targets = [ErrorTarget::default(); MAX_ERROR_TARGETS];
        for (slot, t) in error_targets.iter_mut().zip(&self.goals.progress) {
            *slot = *t;
        }
        let mut frame = StatusFrame {
            error_targets,
            error_target_count: self.goals.progress.len().min(MAX_ERROR_TARGETS) as u32,
            steady_state: self.goals.steady_state.0,
            steady_state_drift: self.goals.steady_state.1,
            header: FrameHeader::new(seq, s.steps, s.time),
            state: state.code(),
            pid: std::process::id(),
            threads: rayon::current_num_threads() as u32,
            recording: self.out.recording() as u32,
            dt_s: self.run.sim.dt(),
            end_time_s: self.run.scene.time.until,
            steps_per_second: if matches!(state, RunState::Running | RunState::Filling) {
                sps
            } else {
                0.0
            },
            eta_s: eta,
            kinetic_energy_j: s.kinetic_energy,
            max_overlap_fraction: s.max_overlap.fraction,
            contacts: s.contacts as u64,
            spheres: self.run.sim.sphere_count() as u64,
            grains: grains as u64,
            wall_velocity_m_s: wall,
            target_wall_velocity_m_s: target,
            status_rate_hz: self.run.rates.status_hz,
            fields_rate_hz: self.run.rates.fields_hz,
            particles_rate_hz: self.run.rates.particles_hz,
            record_particles_rate_hz: if self.out.recording() {
                self.run.rates.record_particles_hz
            } else {
                0.0
            },
            record_fields_rate_hz: if self.out.recording() {
                self.run.rates.record_fields_hz
            } else {
                0.0
            },
            checkpoint_every_s: self.checkpoints.every,
            last_checkpoint_step: self.checkpoints.last_step,
            events: self.events.count,
            scene: Text::new(&self.run.scene.name),
            started_unix_s: self.publisher.start.unix_s,
            rate_window_s: process::RATE_WINDOW.as_secs_f64(),
            cpu_cores: self.publisher.probe.cpu_cores,
            memory_bytes: self.publisher.probe.memory_bytes,
            process_threads: self.publisher.probe.threads,
            recording_bytes: if self.out.recording() {
                self.publisher.probe.recording_bytes
            } else {
                0
            },
            free_disk_bytes: self.publisher.probe.free_disk_bytes,
            last_checkpoint_unix_s: self.checkpoints.last_unix_s,
            recording_path: Text::new(
                &self
                    .run
                    .files
                    .recording
                    .as_ref()
                    .map(|(p, _)| p.display().to_string())
                    .unwrap_or_default(),
            ),
            checkpoint_path: Text::new(&self.run.files.checkpoint.display().to_string()),
            log_path: Text::new(&self.publisher.log_path),
            ..StatusFrame::default()
        };
        if let Some(a) = &self.averaging.averages {
            // With the window tied to the walls' start, it is not open before they move.
            let waiting_for_walls = self.averaging.from.is_none()
                && self
                    .run
                    .schedule
                    .as_ref()
                    .is_some_and(|sch| sch.started_at.is_none());
            frame.averaging_from_s = if waiting_for_walls {
                f64::NAN
            } else {
                a.settings().start_time
            };
            frame.averaging_samples = a.samples();
        }
        let ([theta, phi, mu], averaged) = self.publisher.headline;
        frame.averaged_time_s = averaged;
        (frame.theta_x_band_rad, frame.theta_x_band_error_rad) = theta;
        (
            frame.packing_fraction_band,
            frame.packing_fraction_band_error,
        ) = phi;
        (
            frame.friction_coefficient_band,
            frame.friction_coefficient_band_error,
        ) = mu;
        frame
    }
}
