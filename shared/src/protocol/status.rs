//! What the run is doing and the status frame published a few times a second.

use super::{FrameHeader, Text};
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;

/// What the run is doing (its name as `lsc list` prints it, the same in JSON).
#[repr(u32)]
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::VariantArray,
    strum::FromRepr,
    strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum RunState {
    /// Shear cell: the filling settles with the walls at rest.
    Filling,
    /// Stepping (walls moving in a shear cell).
    Running,
    /// Paused by a request; resumes on request.
    Paused,
    /// The stability guard stopped the run; it waits for a checkpoint or stop (see the events).
    Halted,
    /// Reached its end time; still serving until stopped.
    Finished,
    /// Shutting down (finishing the recording and the checkpoint).
    Stopping,
}

wire_codes!(RunState, "state");

impl fmt::Display for RunState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The daemon's status, published a few times a second (SI units).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("lsc::StatusFrame")]
pub struct StatusFrame {
    /// Header (step and simulated time of the status).
    pub header: FrameHeader,
    /// [`RunState`] code.
    pub state: u32,
    /// Process id of the daemon.
    pub pid: u32,
    /// Worker threads of the force computation.
    pub threads: u32,
    /// 1 while a recording is being written.
    pub recording: u32,
    /// Time step, s.
    #[serde(with = "crate::nullable")]
    pub dt_s: f64,
    /// End time of the run, s.
    #[serde(with = "crate::nullable")]
    pub end_time_s: f64,
    /// Steps per wall-clock second over the last status interval.
    #[serde(with = "crate::nullable")]
    pub steps_per_second: f64,
    /// Estimated wall-clock seconds to the end time (infinite when paused).
    #[serde(with = "crate::nullable")]
    pub eta_s: f64,
    /// Kinetic energy of the grains, J.
    #[serde(with = "crate::nullable")]
    pub kinetic_energy_j: f64,
    /// Largest overlap as a fraction of the smaller radius of the pair.
    #[serde(with = "crate::nullable")]
    pub max_overlap_fraction: f64,
    /// Contacts in the last step.
    pub contacts: u64,
    /// Spheres in the engine (grain members and walls).
    pub spheres: u64,
    /// Grains (rigid bodies, or mobile spheres in a scene of spheres).
    pub grains: u64,
    /// Shear velocity V of the cell (walls at ∓V/2 along x), m/s; NaN when the scene has none.
    #[serde(with = "crate::nullable")]
    pub wall_velocity_m_s: f64,
    /// Set shear velocity that applies once the filling has settled, m/s (NaN without a cell).
    #[serde(with = "crate::nullable")]
    pub target_wall_velocity_m_s: f64,
    /// Start of the averaging window, s.
    #[serde(with = "crate::nullable")]
    pub averaging_from_s: f64,
    /// Simulated time averaged so far, s.
    #[serde(with = "crate::nullable")]
    pub averaged_time_s: f64,
    /// Samples in the running averages.
    pub averaging_samples: u64,
    /// Headline average θx in the shear band, rad (NaN until defined).
    #[serde(with = "crate::nullable")]
    pub theta_x_band_rad: f64,
    /// Its batch-means standard error, rad (NaN until two batches).
    #[serde(with = "crate::nullable")]
    pub theta_x_band_error_rad: f64,
    /// Headline average packing fraction in the shear band.
    #[serde(with = "crate::nullable")]
    pub packing_fraction_band: f64,
    /// Its standard error.
    #[serde(with = "crate::nullable")]
    pub packing_fraction_band_error: f64,
    /// Headline average effective friction coefficient in the band.
    #[serde(with = "crate::nullable")]
    pub friction_coefficient_band: f64,
    /// Its standard error.
    #[serde(with = "crate::nullable")]
    pub friction_coefficient_band_error: f64,
    /// Status publications per second (wall clock).
    #[serde(with = "crate::nullable")]
    pub status_rate_hz: f64,
    /// Field publications per second (wall clock).
    #[serde(with = "crate::nullable")]
    pub fields_rate_hz: f64,
    /// Particle publications per second (wall clock).
    #[serde(with = "crate::nullable")]
    pub particles_rate_hz: f64,
    /// Particle snapshots recorded per second (wall clock; status and events are recorded as
    /// published).
    #[serde(with = "crate::nullable")]
    pub record_particles_rate_hz: f64,
    /// Field frames recorded per second (wall clock; 0 in recordings made before it existed).
    #[serde(with = "crate::nullable", default)]
    pub record_fields_rate_hz: f64,
    /// Simulated seconds between periodic checkpoints (0: none).
    #[serde(with = "crate::nullable")]
    pub checkpoint_every_s: f64,
    /// Step of the last checkpoint written (0: none yet).
    pub last_checkpoint_step: u64,
    /// Events published so far (the seq of the newest).
    pub events: u64,
    /// Name of the scene being run.
    pub scene: Text,
    /// Targets of `lscd run --until-error`: the first `error_target_count` entries.
    #[serde(default)]
    pub error_targets: [ErrorTarget; MAX_ERROR_TARGETS],
    /// Entries of `error_targets` in use.
    #[serde(default)]
    pub error_target_count: u32,
    /// Steady-state check of the averaging window: 0 not yet judged, 1 steady, 2 drifting (the
    /// window starts too early).
    #[serde(default)]
    pub steady_state: u32,
    /// Largest drift of a headline average between the halves of the window, standard errors.
    #[serde(with = "crate::nullable", default = "nan")]
    pub steady_state_drift: f64,
    /// Wall-clock time this run of the daemon started, s since the Unix epoch (NaN: unknown).
    #[serde(with = "crate::nullable", default = "nan")]
    pub started_unix_s: f64,
    /// Wall-clock window of `steps_per_second` and `eta_s`, s (they are averages over it).
    #[serde(with = "crate::nullable", default = "nan")]
    pub rate_window_s: f64,
    /// CPU the daemon process used over the last few seconds, in cores (1 = one core busy;
    /// NaN: not known on this system).
    #[serde(with = "crate::nullable", default = "nan")]
    pub cpu_cores: f64,
    /// Resident memory of the daemon process, bytes (0: not known).
    #[serde(default)]
    pub memory_bytes: u64,
    /// Operating-system threads of the daemon process (0: not known).
    #[serde(default)]
    pub process_threads: u32,
    /// Padding, zero.
    #[serde(default)]
    pub reserved_process: u32,
    /// Bytes of the recording written so far (0: not recording).
    #[serde(default)]
    pub recording_bytes: u64,
    /// Free space for an unprivileged user on the file system of the recording (or, without
    /// one, of the checkpoint), bytes (0: not known).
    #[serde(default)]
    pub free_disk_bytes: u64,
    /// Wall-clock time the last good checkpoint was written, s since the Unix epoch (NaN: none
    /// written by this run yet).
    #[serde(with = "crate::nullable", default = "nan")]
    pub last_checkpoint_unix_s: f64,
    /// Path of the recording (its first segment; empty: not recording).
    #[serde(default)]
    pub recording_path: Text,
    /// Path of the checkpoint the run writes.
    #[serde(default)]
    pub checkpoint_path: Text,
    /// Path of the daemon's log: its standard error when that is a file (empty otherwise).
    #[serde(default)]
    pub log_path: Text,
}

fn nan() -> f64 {
    f64::NAN
}

/// Most targets `--until-error` takes.
pub const MAX_ERROR_TARGETS: usize = 4;

/// One target of `--until-error`: a headline average, the standard error it must reach, where it
/// stands and how long it is projected to take.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("lsc::ErrorTarget")]
pub struct ErrorTarget {
    /// Index of the average in the fields catalogue (`lsc_shared::fields::CATALOGUE`).
    pub catalogue_index: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// The standard error to reach, in the average's unit.
    #[serde(with = "crate::nullable")]
    pub target: f64,
    /// The current batch-means standard error (NaN before two batches).
    #[serde(with = "crate::nullable")]
    pub current: f64,
    /// Projected wall seconds until it is reached, from SE ∝ 1/√t fitted to the run so far (0
    /// when reached, NaN while unknown).
    #[serde(with = "crate::nullable")]
    pub projected_wall_s: f64,
}

impl Default for ErrorTarget {
    fn default() -> Self {
        Self {
            catalogue_index: 0,
            reserved: 0,
            target: f64::NAN,
            current: f64::NAN,
            projected_wall_s: f64::NAN,
        }
    }
}

impl Default for StatusFrame {
    fn default() -> Self {
        let nan = f64::NAN;
        Self {
            header: FrameHeader::default(),
            state: RunState::Filling.code(),
            pid: 0,
            threads: 0,
            recording: 0,
            dt_s: nan,
            end_time_s: nan,
            steps_per_second: 0.0,
            eta_s: f64::INFINITY,
            kinetic_energy_j: nan,
            max_overlap_fraction: nan,
            contacts: 0,
            spheres: 0,
            grains: 0,
            wall_velocity_m_s: nan,
            target_wall_velocity_m_s: nan,
            averaging_from_s: nan,
            averaged_time_s: 0.0,
            averaging_samples: 0,
            theta_x_band_rad: nan,
            theta_x_band_error_rad: nan,
            packing_fraction_band: nan,
            packing_fraction_band_error: nan,
            friction_coefficient_band: nan,
            friction_coefficient_band_error: nan,
            status_rate_hz: 0.0,
            fields_rate_hz: 0.0,
            particles_rate_hz: 0.0,
            record_particles_rate_hz: 0.0,
            record_fields_rate_hz: 0.0,
            checkpoint_every_s: 0.0,
            last_checkpoint_step: 0,
            events: 0,
            scene: Text::default(),
            error_targets: [ErrorTarget::default(); MAX_ERROR_TARGETS],
            error_target_count: 0,
            steady_state: 0,
            steady_state_drift: f64::NAN,
            started_unix_s: nan,
            rate_window_s: nan,
            cpu_cores: nan,
            memory_bytes: 0,
            process_threads: 0,
            reserved_process: 0,
            recording_bytes: 0,
            free_disk_bytes: 0,
            last_checkpoint_unix_s: nan,
            recording_path: Text::default(),
            checkpoint_path: Text::default(),
            log_path: Text::default(),
        }
    }
}

impl StatusFrame {
    /// The `--until-error` targets in use (the first `error_target_count`).
    pub fn error_targets_in_use(&self) -> &[ErrorTarget] {
        let count = (self.error_target_count as usize).min(self.error_targets.len());
        &self.error_targets[..count]
    }

    /// The steady-state verdict by name: `unknown`, `steady` or `drifting`.
    pub fn steady_state_name(&self) -> &'static str {
        match self.steady_state {
            1 => "steady",
            2 => "drifting",
            _ => "unknown",
        }
    }

    /// The run state (Halted for an unknown code, which a checked header rules out).
    pub fn run_state(&self) -> RunState {
        RunState::from_code(self.state).unwrap_or(RunState::Halted)
    }
}
