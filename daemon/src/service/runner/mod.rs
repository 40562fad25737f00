//! The simulation thread of the daemon: steps the engine, takes control requests between steps,
//! publishes and records at its rates, writes checkpoints, and pauses (instead of dying) when the
//! stability guard trips.
//!
//! Everything that changes the trajectory (wall velocity, steps, end time) happens between two
//! steps, so a run is the same whatever the clients did apart from those requests, and a resumed
//! checkpoint continues bit for bit (same thread count).

mod process;
mod progress;
mod requests;

use super::checkpoint::{
    CHECKPOINT_FORMAT, CHECKPOINT_KIND, Checkpoint, Rates, ScheduleState, tripped_path,
};
use super::frames::{fields_frame, grains_frame, particles_frame};
use super::live::LivePorts;
use super::recorder::Record;
use super::state_files::{
    FinalState, RunReport, SETTLED_STATE_KIND, SettledState, write_atomically,
    write_json_atomically,
};
use lsc_engine::analysis::RunningAverage;
use lsc_engine::physics::{GuardTrip, Simulation, TimeStepReport};
use lsc_engine::scene::ShearSchedule;
use lsc_shared::protocol::{
    Command, ControlReply, ControlRequest, ErrorTarget, EventFrame, EventKind, FrameHeader,
    MAX_ERROR_TARGETS, ReplyCode, RunState, StatusFrame, Text,
};
use lsc_shared::record::LogLevel;
use lsc_shared::scene::Scene;
use progress::progress_line;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

/// Most grains in one particles frame (thinned beyond).
pub const MAX_PUBLISHED_PARTICLES: usize = 20_000;
/// What reaches the simulation thread.
pub enum Inbox {
    /// A control request and where its reply goes.
    Control(ControlRequest, tokio::sync::oneshot::Sender<ControlReply>),
    /// SIGINT or SIGTERM (named): stop as `stop` does.
    Signal(&'static str),
    /// A failure elsewhere in the daemon (the recording stopped, control requests cannot be
    /// served), to be published as a warning event and recorded and logged at ERROR.
    Failure(String),
}

/// Where the run writes its files.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// Checkpoint file (periodic, on request and at stop).
    pub checkpoint: PathBuf,
    /// Whether a checkpoint is also written when the run reaches its end time.
    pub checkpoint_at_end: bool,
    /// `--fields-out`.
    pub fields_out: Option<PathBuf>,
    /// `--final-state`.
    pub final_state: Option<PathBuf>,
    /// `--settled-state`.
    pub settled_state: Option<PathBuf>,
    /// The recording (first segment path as given) and this run's segment number.
    pub recording: Option<(PathBuf, u32)>,
    /// Permission bits of the checkpoints and state files (`--file-mode`; the recording's are
    /// set where it is created).
    pub file_mode: u32,
}

/// Everything the simulation thread owns.
pub struct Runner {
    /// The scene.
    pub scene: Scene,
    /// Daemon name.
    pub daemon: String,
    /// Whether dt was forced past the limit (kept for checkpoints).
    pub force_dt: bool,
    /// The engine.
    pub sim: Box<dyn Simulation>,
    /// The shear schedule of a cell.
    pub schedule: Option<ShearSchedule>,
    /// Wall spheres of the cell (not grains).
    pub wall_spheres: std::ops::Range<usize>,
    /// How the time step was chosen.
    pub timestep: TimeStepReport,
    /// What the automatic step depends on, to choose it again when the walls start (`None`: the
    /// scene fixes dt, which then stays).
    pub timestep_model: Option<lsc_engine::scene::TimeStepModel>,
    /// Choose the step of the shear phase before the first step (a run started from a settled
    /// state, whose walls move from the start).
    pub retime_at_start: bool,
    /// End the run once these standard errors are reached (`--until-error`; empty: never).
    pub until_error: crate::args::ErrorGoals,
    /// `--average-from auto`: restart the window at a batch boundary while the steady-state
    /// check finds it drifting.
    pub average_auto: bool,
    /// Step at which the run ends.
    pub end_step: u64,
    /// Running averages (`None`: not needed by this run).
    pub averages: Option<RunningAverage>,
    /// Start of the averaging window, s (`None`: when the walls start, or 0 without a cell).
    pub average_from: Option<f64>,
    /// Sampling interval of the averages, steps.
    pub sample_every: Option<u64>,
    /// Batch length of the standard errors, s (`None`: 1 s).
    pub batch_duration: Option<f64>,
    /// VTK files every so many simulated seconds (`--vtk-every`; `None`: none).
    pub vtk: Option<super::vtk_output::VtkOutput>,
    /// Queue to the recorder (`None`: not recording).
    pub recorder: Option<tokio::sync::mpsc::Sender<Record>>,
    /// Requests, signals and warnings.
    pub inbox: Receiver<Inbox>,
    /// Publish and record rates.
    pub rates: Rates,
    /// Simulated seconds between periodic checkpoints (0: none).
    pub checkpoint_every: f64,
    /// Files.
    pub files: RunFiles,
    /// Keep serving after the end time until stopped.
    pub linger: bool,
    /// Start paused.
    pub start_paused: bool,
    /// Events published before this run (numbering continues after a resume).
    pub events_before: u64,
    /// Step the run started (or resumed) at.
    pub resumed_from_step: Option<u64>,
    /// The last checkpoint of a good (not tripped) state, where `lsc ctl rewind` goes: the
    /// checkpoint resumed from, then each one written while not halted.
    pub last_good_checkpoint: Option<PathBuf>,
}

/// How the run ended.
#[derive(Debug, Default)]
pub struct RunOutcome {
    /// The guard's trip, if it stopped the run (headless) or was pending at stop.
    pub guard_trip: Option<GuardTrip>,
    /// Steps taken in this process.
    pub steps: u64,
    /// Wall seconds.
    pub wall_seconds: f64,
    /// Files the run was to write and could not (a full disk): each error, naming the file. The
    /// recording's failure is added by the daemon. Not empty: the run ends with status 1.
    pub failed_writes: Vec<String>,
}

struct Clock {
    status: Instant,
    fields: Instant,
    particles: Instant,
    record_particles: Instant,
    record_fields: Instant,
    progress: Instant,
    connections: Instant,
    rate_from: (Instant, u64),
    steps_per_second: f64,
    /// Steps between looks at the clock.
    stride: u64,
}

struct Loop {
    r: Runner,
    /// Coalesced checkpoint requests and the refusals not yet logged.
    floods: requests::Floods,
    /// Changes made by control requests (and guard trips) so far: a checkpoint request is
    /// coalesced with the last one only while this has not moved.
    revision: u64,
    /// Files the run could not write and has not written since (e.g. the disk is full): what
    /// (`checkpoint`, `final state`, `field averages`) → the error. Left at the end, the run
    /// ends with status 1.
    failed_writes: std::collections::BTreeMap<&'static str, String>,
    live: Option<LivePorts>,
    paused: bool,
    stepping: u64,
    halted: Option<GuardTrip>,
    finished: bool,
    stopping: Option<String>,
    checkpoint_on_exit: bool,
    next_checkpoint_time: f64,
    last_checkpoint_step: u64,
    seq: [u64; 4],
    clock: Clock,
    started: Instant,
    steps_at_start: u64,
    time_at_start: f64,
    fields_samples_published: u64,
    fields_samples_recorded: u64,
    dropped_particles: u64,
    /// Largest contact normal speed already warned about, m/s (warned again only when twice
    /// as fast).
    warned_normal_speed: f64,
    /// Complete batches of the averages when the error goals were last looked at.
    goal_batches: u64,
    /// Where each `--until-error` goal stands, as published.
    error_progress: Vec<ErrorTarget>,
    /// The steady-state check of the last averages: verdict code and largest drift (SE).
    steady_state: (u32, f64),
    /// Headline averages of the last fields publication: (value, standard error) of θx, φ and
    /// μ in the band, and the averaged time (s).
    headline: ([(f64, f64); 3], f64),
    /// Steps per second over the last [`process::RATE_WINDOW`] of stepping (published, and the
    /// pace of the ETA and the error goals).
    rate: process::RateWindow,
    /// CPU, memory, threads, recording size and free disk, sampled every 2 s.
    probe: process::ProcessProbe,
    /// Wall clock of the start, s since the epoch.
    started_unix_s: f64,
    /// Wall clock of the last good checkpoint written by this run, s since the epoch.
    last_checkpoint_unix_s: f64,
    /// The daemon's log file, if its standard error is one.
    log_path: String,
    /// Wall time spent not stepping (paused, halted, finished): left out of the final rate.
    idle: Duration,
    /// While not stepping: when a status was last recorded and its content (without what
    /// changes by itself), so that only changes are recorded, and the rest at most once a
    /// second.
    last_recorded_status: Option<(Instant, Vec<u8>)>,
    /// Step of the last recorded particle snapshot (a paused run records it once).
    recorded_particles_step: Option<u64>,
    /// Particle snapshots recorded so far (`/grains` goes with every
    /// [`super::recorder::GRAINS_EVERY_SNAPSHOTS`]th, the first included).
    recorded_particle_snapshots: u64,
}

/// Longest wall time between two recorded status frames of a run that is not stepping (paused,
/// halted or finished and lingering): a changed status is recorded at once.
pub const IDLE_STATUS_RECORD_INTERVAL: Duration = Duration::from_secs(1);

/// Longest period a rate may have, s (a century): beyond it a rate never comes due, and an
/// `Instant` plus a longer period may overflow (1e-19 Hz panicked the simulation thread).
const MAX_INTERVAL_S: f64 = 100.0 * 365.25 * 86_400.0;

/// The period of a rate of `hz`; `None` for 0 (off) and for rates so low that their period is
/// beyond [`MAX_INTERVAL_S`] (it would never come due anyway).
fn interval(hz: f64) -> Option<Duration> {
    if hz > 0.0 && 1.0 / hz <= MAX_INTERVAL_S {
        Duration::try_from_secs_f64(1.0 / hz).ok()
    } else {
        None
    }
}

/// The steady-state verdict as the status frame carries it: (0 unknown, 1 steady, 2 drifting;
/// largest drift in standard errors).
fn steady_state_code(st: &lsc_engine::analysis::SteadyState) -> (u32, f64) {
    use lsc_engine::analysis::SteadyVerdict;
    let code = match st.verdict {
        SteadyVerdict::Unknown => 0,
        SteadyVerdict::Steady => 1,
        SteadyVerdict::Drifting => 2,
    };
    (code, st.largest_drift)
}

/// `v` formatted for messages: 4 significant digits.
fn num(v: f64) -> String {
    format!("{v:.4e}")
}

impl Runner {
    /// Run until stopped (or, unless lingering, the end time); the simulation thread's body.
    /// `live`: the publishers (`None`: headless).
    pub fn run(self, live: Option<LivePorts>) -> RunOutcome {
        let now = Instant::now();
        let stats = self.sim.stats();
        let next_checkpoint_time = if self.checkpoint_every > 0.0 {
            stats.time + self.checkpoint_every
        } else {
            f64::INFINITY
        };
        let paused = self.start_paused;
        let l = Loop {
            floods: Default::default(),
            revision: 0,
            failed_writes: Default::default(),
            live,
            paused,
            stepping: 0,
            halted: None,
            finished: false,
            stopping: None,
            checkpoint_on_exit: false,
            warned_normal_speed: 0.0,
            goal_batches: 0,
            error_progress: Vec::new(),
            steady_state: (0, f64::NAN),
            next_checkpoint_time,
            last_checkpoint_step: 0,
            seq: [0, 0, 0, self.events_before],
            clock: Clock {
                status: now,
                fields: now,
                particles: now,
                record_particles: now,
                record_fields: now,
                progress: now,
                connections: now,
                rate_from: (now, stats.steps),
                steps_per_second: 0.0,
                stride: 1,
            },
            started: now,
            steps_at_start: stats.steps,
            time_at_start: stats.time,
            fields_samples_published: 0,
            fields_samples_recorded: 0,
            dropped_particles: 0,
            headline: ([(f64::NAN, f64::NAN); 3], 0.0),
            rate: Default::default(),
            probe: Default::default(),
            started_unix_s: process::unix_now(),
            last_checkpoint_unix_s: f64::NAN,
            log_path: process::log_path()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            idle: Duration::ZERO,
            last_recorded_status: None,
            recorded_particles_step: None,
            recorded_particle_snapshots: 0,
            r: self,
        };
        l.main()
    }
}

impl Loop {
    fn main(mut self) -> RunOutcome {
        let stats = self.r.sim.stats();
        let text = match self.r.resumed_from_step {
            Some(step) => format!(
                "resumed \"{}\" from its checkpoint at step {step}, t = {:.6} s",
                self.r.scene.name, stats.time
            ),
            None => format!(
                "started \"{}\": {} spheres, dt = {} s, until {} s",
                self.r.scene.name,
                self.r.sim.sphere_count(),
                num(self.r.sim.dt()),
                self.r.scene.time.until
            ),
        };
        self.emit(EventKind::Started, f64::NAN, f64::NAN, text);
        let ts = self.r.timestep;
        if ts.dt > ts.stability_limit {
            self.emit(
                EventKind::Warning,
                ts.dt,
                ts.stability_limit,
                format!(
                    "forced time step {} s is {:.2}x the stability limit {} s: a collision can gain energy in its one or two steps of contact without the guard seeing it (its energy test looks every 10 steps, its overlap test at 10 % of R)",
                    num(ts.dt),
                    ts.dt / ts.stability_limit,
                    num(ts.stability_limit)
                ),
            );
        }
        if self.paused {
            self.emit(
                EventKind::Paused,
                f64::NAN,
                f64::NAN,
                "started paused".into(),
            );
        }
        if self.r.retime_at_start {
            self.retime_for_shear();
        }
        self.sample_process();
        self.publish_due(true);
        self.write_vtk_if_due();
        loop {
            self.drain_inbox();
            if self.stopping.is_some() {
                break;
            }
            if self.is_stepping() {
                if self.r.sim.stats().steps >= self.r.end_step {
                    self.reach_end();
                    if !self.r.linger {
                        break;
                    }
                    continue;
                }
                if let Err(trip) = self.r.sim.step() {
                    self.halt(trip);
                    if self.live.is_none() {
                        break;
                    }
                    continue;
                }
                if let Some(a) = self.r.averages.as_mut() {
                    a.observe(self.r.sim.as_ref());
                }
                self.write_vtk_if_due();
                if self.stepping > 0 {
                    self.stepping -= 1;
                    if self.stepping == 0 {
                        let s = self.r.sim.stats();
                        self.emit(
                            EventKind::Stepped,
                            s.steps as f64,
                            f64::NAN,
                            format!("stepped to step {}, t = {:.6} s; paused", s.steps, s.time),
                        );
                        self.publish_due(true);
                    }
                }
                // The schedule and checkpoints every 64 steps (by step count: deterministic), the
                // clock about every 5 ms of stepping (cheap but not free).
                let steps = self.r.sim.stats().steps;
                if steps.is_multiple_of(64) {
                    self.every_few_steps();
                }
                if steps.is_multiple_of(self.clock.stride) {
                    self.publish_due(false);
                }
            } else {
                let idle_from = Instant::now();
                self.publish_due(false);
                let received = self.r.inbox.recv_timeout(Duration::from_millis(50));
                self.idle += idle_from.elapsed();
                match received {
                    Ok(msg) => self.handle(msg),
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => {
                        if self.live.is_none() {
                            // Headless and paused (a guard trip): nobody can resume it.
                            break;
                        }
                        std::thread::sleep(Duration::from_millis(50));
                    }
                }
            }
        }
        self.shutdown()
    }

    fn is_stepping(&self) -> bool {
        self.stopping.is_none()
            && self.halted.is_none()
            && !self.finished
            && (!self.paused || self.stepping > 0)
    }

    fn state(&self) -> RunState {
        if self.stopping.is_some() {
            RunState::Stopping
        } else if self.halted.is_some() {
            RunState::Halted
        } else if self.finished {
            RunState::Finished
        } else if self.paused && self.stepping == 0 {
            RunState::Paused
        } else if self
            .r
            .schedule
            .as_ref()
            .is_some_and(|s| s.started_at.is_none())
        {
            RunState::Filling
        } else {
            RunState::Running
        }
    }

    fn drain_inbox(&mut self) {
        loop {
            match self.r.inbox.try_recv() {
                Ok(msg) => self.handle(msg),
                Err(TryRecvError::Empty) | Err(TryRecvError::Disconnected) => return,
            }
        }
    }

    fn handle(&mut self, msg: Inbox) {
        match msg {
            Inbox::Control(request, reply_to) => {
                let reply = self.answer(&request);
                let code = reply.reply_code();
                let command = Command::from_code(request.command);
                if code != ReplyCode::Ok {
                    // A flood of refusals must not flood the log.
                    self.floods.refused(format!(
                        "request {} refused: {}",
                        command
                            .map(|c| c.name().to_string())
                            .unwrap_or_else(|| format!("code {}", request.command)),
                        reply.message.as_str()
                    ));
                } else if command != Some(Command::Checkpoint) {
                    self.revision += 1;
                }
                let _ = reply_to.send(reply);
                // Show the effect at once.
                self.publish_due(true);
            }
            Inbox::Signal(name) => {
                self.checkpoint_on_exit = true;
                self.stopping = Some(format!("{name} received"));
            }
            Inbox::Failure(text) => self.emit_failure(text),
        }
    }

    fn restart_averages(&mut self, from: f64) -> Result<(), String> {
        let a = lsc_engine::analysis::all_fields_average(
            &self.r.scene,
            self.r.sim.as_ref(),
            from,
            self.r.sample_every,
            self.r.batch_duration,
        )
        .map_err(|e| e.to_string())?;
        self.r.averages = Some(a);
        self.fields_samples_published = 0;
        self.fields_samples_recorded = 0;
        Ok(())
    }

    fn every_few_steps(&mut self) {
        if let Some(s) = self.r.schedule.as_mut() {
            match s.update(self.r.sim.as_mut()) {
                Ok(true) => self.walls_started(),
                Ok(false) => {}
                Err(e) => self.emit_failure(e),
            }
        }
        self.watch_normal_speed();
        self.check_error_goals();
        let t = self.r.sim.stats().time;
        if t >= self.next_checkpoint_time {
            self.next_checkpoint_time = t + self.r.checkpoint_every;
            if let Err(e) = self.write_checkpoint("periodic") {
                self.write_failed("checkpoint", e);
            }
        }
    }

    fn walls_started(&mut self) {
        let stats = self.r.sim.stats();
        let v = self
            .r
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
        if self.r.average_from.is_none()
            && self.r.averages.is_some()
            && let Err(e) = self.restart_averages(stats.time)
        {
            self.emit_failure(e);
        }
        if let Some(path) = self.r.files.settled_state.clone() {
            let settled = SettledState {
                kind: SETTLED_STATE_KIND.to_string(),
                scene: self.r.scene.name.clone(),
                time: stats.time,
                snapshot: self.r.sim.snapshot(),
            };
            match write_json_atomically(&path, &settled, self.r.files.file_mode) {
                Ok(()) => tracing::info!("settled state written to {}", path.display()),
                Err(e) => self.emit_failure(e),
            }
        }
        self.retime_for_shear();
    }

    /// With `dt = "auto"`: choose the step again when the walls start, for the largest normal
    /// contact speed of the settled bed and the shear velocity (see
    /// [`lsc_engine::scene::TimeStepModel::shear_phase`]); the end step follows so the end time stays.
    fn retime_for_shear(&mut self) {
        let Some(model) = self.r.timestep_model.as_ref() else {
            return;
        };
        let stats = self.r.sim.stats();
        let shear_velocity = self.r.schedule.as_ref().map_or(0.0, |s| s.shear_velocity);
        let old = self.r.timestep;
        let (contact_speed, fastest_sphere) = lsc_engine::physics::bed_speeds(self.r.sim.as_ref());
        let measured = contact_speed.max(fastest_sphere);
        let new = model.shear_phase(measured, shear_velocity, &old);
        if new.dt <= old.dt {
            return;
        }
        // Walls started by the time limit: the bed may still be falling, keep the step.
        let settled = self
            .r
            .schedule
            .as_ref()
            .is_none_or(|s| self.r.retime_at_start || s.is_settled(self.r.sim.as_ref()));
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
        if let Err(e) = self.r.sim.set_dt(new.dt) {
            self.emit_failure(e);
            return;
        }
        // The engine's new step 0 (as `set_dt` computes it), so that a resumed run ends on the
        // same step.
        let start_time = stats.time - stats.steps as f64 * new.dt;
        self.r.end_step =
            lsc_engine::physics::end_step(self.r.scene.time.until, start_time, new.dt);
        self.r.timestep = new;
        self.warned_normal_speed = 0.0;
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

    /// With `--until-error`: after each complete batch of the averages, update where every goal
    /// stands and end the run (at this step) once all are reached. Batches close at fixed
    /// simulated times, so where the run ends does not depend on the wall clock.
    fn check_error_goals(&mut self) {
        if (self.r.until_error.0.is_empty() && !self.r.average_auto) || self.finished {
            return;
        }
        let Some(a) = self.r.averages.as_ref() else {
            return;
        };
        let batches = a.complete_batches();
        if batches == self.goal_batches {
            return;
        }
        self.goal_batches = batches;
        let averages = a.averages();
        self.steady_state = steady_state_code(&averages.steady_state);
        if self.r.average_auto
            && averages.steady_state.verdict == lsc_engine::analysis::SteadyVerdict::Drifting
        {
            let t = self.r.sim.stats().time;
            let text = format!(
                "averaging window restarted at t = {t:.4} s: its halves drifted {:.2} standard errors apart (limit {}), so it started before steady state",
                averages.steady_state.largest_drift,
                lsc_engine::analysis::average::STEADY_STATE_LIMIT
            );
            match self.restart_averages(t) {
                Ok(()) => self.emit(EventKind::AveragingWindow, t, f64::NAN, text),
                Err(e) => self.emit_failure(e),
            }
            self.goal_batches = 0;
            return;
        }
        // Simulated seconds per wall second at the current pace.
        let pace = self.rate.rate() * self.r.sim.dt();
        self.error_progress = self
            .r
            .until_error
            .0
            .iter()
            .map(|goal| {
                let current = averages
                    .scalar(&goal.name)
                    .map_or(f64::NAN, |s| s.standard_error);
                // SE ∝ 1/√t: t_needed = t (SE / target)².
                let remaining =
                    averages.averaged_time * ((current / goal.target).powi(2) - 1.0).max(0.0);
                ErrorTarget {
                    catalogue_index: lsc_shared::fields::index_of(&goal.name).unwrap_or(0) as u32,
                    reserved: 0,
                    target: goal.target,
                    current,
                    projected_wall_s: if current <= goal.target {
                        0.0
                    } else if pace > 0.0 {
                        remaining / pace
                    } else {
                        f64::NAN
                    },
                }
            })
            .collect();
        let reached = self
            .error_progress
            .iter()
            .all(|t| t.current.is_finite() && t.current <= t.target);
        if reached {
            let s = self.r.sim.stats();
            let text = self
                .r
                .until_error
                .0
                .iter()
                .zip(&self.error_progress)
                .map(|(g, t)| format!("{} ± {:.3e} (target {:.3e})", g.name, t.current, t.target))
                .collect::<Vec<_>>()
                .join(", ");
            self.emit(
                EventKind::EndTime,
                s.time,
                self.r.scene.time.until,
                format!(
                    "standard errors reached after {:.3} s of averaging ({batches} batches): {text}; the run ends at t = {:.6} s",
                    averages.averaged_time, s.time
                ),
            );
            self.r.scene.time.until = s.time;
            self.r.end_step = s.steps;
        }
    }

    /// Warn when a contact was faster than the impact speed the step was chosen for (the guard
    /// still watches overlaps and energy); again only when twice as fast as last warned.
    fn watch_normal_speed(&mut self) {
        let peak = self.r.sim.stats().peak_normal_speed;
        let assumed = self.r.timestep.impact_speed;
        if peak > assumed && peak > 2.0 * self.warned_normal_speed {
            self.warned_normal_speed = peak;
            self.emit(
                EventKind::TimeStep,
                peak,
                assumed,
                format!(
                    "a contact's normal speed reached {peak:.4} m/s, above the {assumed:.4} m/s the time step {} s was chosen for (overlaps stay watched by the guard)",
                    num(self.r.timestep.dt)
                ),
            );
        }
    }

    fn halt(&mut self, trip: GuardTrip) {
        let text = if self.live.is_some() {
            format!(
                "{trip}; the run is halted: set wall-velocity or end-time and rewind to the last good checkpoint, or resume, checkpoint (to a side file) or stop it"
            )
        } else {
            format!("{trip}")
        };
        self.emit(EventKind::GuardTripped, f64::NAN, f64::NAN, text);
        self.halted = Some(trip);
        self.revision += 1;
        self.publish_due(true);
    }

    fn reach_end(&mut self) {
        self.finished = true;
        let s = self.r.sim.stats();
        let text = format!(
            "reached the end time: step {}, t = {:.6} s",
            s.steps, s.time
        );
        self.emit(EventKind::Finished, s.time, f64::NAN, text);
        if self.r.files.checkpoint_at_end
            && let Err(e) = self.write_checkpoint("at the end time")
        {
            self.write_failed("checkpoint", e);
        }
        self.publish_due(true);
    }

    fn checkpoint(&self) -> Checkpoint {
        let scene_toml = self.r.scene.to_toml();
        Checkpoint {
            kind: CHECKPOINT_KIND.to_string(),
            format: CHECKPOINT_FORMAT,
            version: env!("CARGO_PKG_VERSION").to_string(),
            daemon: self.r.daemon.clone(),
            scene_toml: scene_toml.clone(),
            force_dt: self.r.force_dt,
            until: self.r.scene.time.until,
            end_step: self.r.end_step,
            schedule: self.r.schedule.as_ref().map(|s| ScheduleState {
                shear_velocity: s.shear_velocity,
                started_at: s.started_at,
            }),
            average_from: self.r.average_from,
            sample_every: self.r.sample_every,
            batch_duration: self.r.batch_duration,
            averages: self.r.averages.as_ref().map(|a| a.state()),
            checkpoint_every: self.r.checkpoint_every,
            rates: self.r.rates,
            events: self.seq[3] + 1,
            recording: self.r.files.recording.as_ref().map(|(p, _)| p.clone()),
            segment: self
                .r
                .files
                .recording
                .as_ref()
                .map(|(_, s)| *s)
                .unwrap_or(1),
            threads: rayon::current_num_threads(),
            paused: self.paused,
            timestep: Some(self.r.timestep),
            until_error: self.r.until_error.clone(),
            average_auto: self.r.average_auto,
            snapshot: self.r.sim.snapshot(),
            halted_by: self.halted.as_ref().map(|t| t.to_string()),
            scene_digest: super::checkpoint::scene_digest(&scene_toml),
            checksum: None,
        }
    }

    /// Write a checkpoint. While the guard has halted the run the state is not a good one: it
    /// goes to the side file ([`tripped_path`]) and the last good checkpoint stays as it was.
    fn write_checkpoint(&mut self, why: &str) -> Result<String, String> {
        let good = self.r.files.checkpoint.clone();
        let path = if self.halted.is_some() {
            tripped_path(&good)
        } else {
            good.clone()
        };
        let c = self.checkpoint();
        c.write(&path, self.r.files.file_mode)?;
        self.failed_writes.remove("checkpoint");
        let s = self.r.sim.stats();
        let text = if self.halted.is_some() {
            format!(
                "checkpoint ({why}) of the tripped state at step {}, t = {:.6} s: {} (the last good checkpoint {} is kept; lsc ctl rewind goes back to it)",
                s.steps,
                s.time,
                path.display(),
                self.r
                    .last_good_checkpoint
                    .as_ref()
                    .map_or_else(|| good.display().to_string(), |p| p.display().to_string())
            )
        } else {
            self.last_checkpoint_step = s.steps;
            self.last_checkpoint_unix_s = process::unix_now();
            self.r.last_good_checkpoint = Some(path.clone());
            format!(
                "checkpoint ({why}) at step {}, t = {:.6} s: {}",
                s.steps,
                s.time,
                path.display()
            )
        };
        self.emit(
            EventKind::Checkpoint,
            s.steps as f64,
            f64::NAN,
            text.clone(),
        );
        Ok(text)
    }

    /// A file could not be written: a failure (a warning event, recorded and logged at ERROR),
    /// remembered until written again.
    /// The VTK files of `--vtk-every`, when due (one comparison per step otherwise).
    fn write_vtk_if_due(&mut self) {
        let Some(vtk) = self.r.vtk.as_mut() else {
            return;
        };
        if !vtk.due(self.r.sim.stats().time) {
            return;
        }
        let averages = self.r.averages.as_ref().map(|a| a.averages());
        let written = vtk.write(self.r.sim.as_ref(), &self.r.wall_spheres, averages.as_ref());
        if let Err(e) = written {
            self.write_failed("VTK files", format!("--vtk-every: {e}"));
        }
    }

    fn write_failed(&mut self, what: &'static str, error: String) {
        self.failed_writes.insert(what, error.clone());
        self.emit_failure(error);
    }

    /// Go back to the last good checkpoint: its engine state, time step, schedule start and
    /// averages; the settings in force now (wall velocity, end time, rates, pause) stay, so a
    /// wall velocity set while halted applies from the rewound step. The run is no longer
    /// halted. Returns what was done; an error leaves the run as it was.
    fn rewind(&mut self) -> Result<String, String> {
        let Some(path) = self.r.last_good_checkpoint.clone() else {
            return Err(format!(
                "this run has no good checkpoint to go back to yet (none written to {} before the trip); stop it, or resume from the tripped state",
                self.r.files.checkpoint.display()
            ));
        };
        let read = Checkpoint::read(&path).map_err(|e| format!("rewind: {e}"))?;
        if !read.edits.is_empty() {
            return Err(format!(
                "rewind: {} is not as this run wrote it: {}",
                path.display(),
                read.edits.join("; ")
            ));
        }
        let c = read.checkpoint;
        // The same scene (the end time aside, which `set end-time` may have moved).
        let mut scene = Scene::from_toml(&c.scene_toml)
            .map_err(|e| format!("rewind: {}: its scene: {e}", path.display()))?;
        scene.time.until = self.r.scene.time.until;
        if scene.to_toml() != self.r.scene.to_toml() {
            return Err(format!(
                "rewind: {} holds another scene than this run's (\"{}\")",
                path.display(),
                lsc_shared::format::clipped(&scene.name)
            ));
        }
        // The averages first, on a copy: a refusal leaves the run as it was.
        let averages = match (self.r.averages.as_ref(), c.averages) {
            (None, _) => None,
            (Some(a), state) => {
                let mut a = a.clone();
                match state {
                    Some(state) => a.restore(state).map_err(|e| format!("rewind: {e}"))?,
                    None => a.reset(),
                }
                Some(a)
            }
        };
        let old_dt = self.r.sim.dt();
        if c.snapshot.dt != old_dt {
            self.r.sim.set_dt(c.snapshot.dt)?;
        }
        if let Err(e) = self.r.sim.restore(&c.snapshot) {
            let _ = self.r.sim.set_dt(old_dt);
            return Err(format!("rewind: {}: snapshot: {e}", path.display()));
        }
        if let Some(ts) = c.timestep {
            self.r.timestep = ts;
        }
        let mut wall_velocity = f64::NAN;
        if let (Some(s), Some(state)) = (self.r.schedule.as_mut(), c.schedule) {
            s.started_at = state.started_at;
            wall_velocity = s.shear_velocity;
            if s.started_at.is_some() {
                // The velocity in force (perhaps set while halted) from the rewound step on.
                let v = s.shear_velocity;
                s.set_walls(self.r.sim.as_mut(), v)?;
            }
        }
        let stats = self.r.sim.stats();
        let dt = self.r.sim.dt();
        self.r.end_step = if self.r.scene.time.until == c.until {
            c.end_step
        } else {
            lsc_engine::physics::end_step(self.r.scene.time.until, c.snapshot.start_time, dt)
        };
        self.r.average_from = c.average_from;
        self.r.averages = averages;
        self.fields_samples_published = 0;
        self.fields_samples_recorded = 0;
        self.goal_batches = 0;
        self.error_progress.clear();
        self.steady_state = (0, f64::NAN);
        self.headline = ([(f64::NAN, f64::NAN); 3], 0.0);
        self.warned_normal_speed = 0.0;
        self.halted = None;
        self.finished = false;
        self.stepping = 0;
        self.last_checkpoint_step = stats.steps;
        self.next_checkpoint_time = if self.r.checkpoint_every > 0.0 {
            stats.time + self.r.checkpoint_every
        } else {
            f64::INFINITY
        };
        if let Some(vtk) = self.r.vtk.as_mut() {
            vtk.rewound_to(stats.time);
        }
        // Steps went back: the rate starts afresh.
        self.clock.rate_from = (Instant::now(), stats.steps);
        self.clock.steps_per_second = 0.0;
        self.rate.clear();
        Ok(format!(
            "rewound to the last good checkpoint {} at step {}, t = {:.6} s, dt = {} s; wall velocity {} m/s, end time {} s; {}",
            path.display(),
            stats.steps,
            stats.time,
            num(dt),
            lsc_shared::format::number(wall_velocity),
            lsc_shared::format::number(self.r.scene.time.until),
            if self.paused {
                "paused (resume to continue)"
            } else {
                "running"
            }
        ))
    }

    /// Publish, record and log an event at the level of its kind ([`LogLevel::of`]).
    fn emit(&mut self, kind: EventKind, value: f64, previous: f64, text: String) {
        self.emit_at(LogLevel::of(kind), kind, value, previous, text);
    }

    /// Report a failure (a write, a service, a step of the run that could not be done): on the
    /// wire a warning event (the wire has no failure kind), in the recording's `/events` and the
    /// daemon's log at ERROR.
    fn emit_failure(&mut self, text: String) {
        self.emit_at(
            LogLevel::Error,
            EventKind::Warning,
            f64::NAN,
            f64::NAN,
            text,
        );
    }

    fn emit_at(
        &mut self,
        level: LogLevel,
        kind: EventKind,
        value: f64,
        previous: f64,
        text: String,
    ) {
        self.seq[3] += 1;
        let s = self.r.sim.stats();
        let frame = EventFrame {
            header: FrameHeader::new(self.seq[3], s.steps, s.time),
            kind: kind.code(),
            reserved: 0,
            value,
            previous,
            text: Text::new(&text),
        };
        // Structured: journald / log collectors can filter on the event kind and times.
        macro_rules! log_event {
            ($log:ident) => {
                tracing::$log!(
                    event = kind.name(),
                    seq = self.seq[3],
                    step = s.steps,
                    sim_time_s = s.time,
                    "{text}"
                )
            };
        }
        match level {
            LogLevel::Error => log_event!(error),
            LogLevel::Warning => log_event!(warn),
            LogLevel::Info => log_event!(info),
        }
        if let Some(live) = self.live.as_mut() {
            live.event(&frame);
        }
        // Events are never dropped: wait for room in the recorder's queue.
        if let Some(rec) = &self.r.recorder
            && rec
                .blocking_send(Record::Event(Box::new(frame), level))
                .is_err()
        {
            self.r.recorder = None;
        }
    }

    fn status(&mut self) -> StatusFrame {
        self.seq[0] += 1;
        let s = self.r.sim.stats();
        let state = self.state();
        let sps = self.rate.rate();
        let remaining = self.r.end_step.saturating_sub(s.steps) as f64;
        let eta = if matches!(state, RunState::Running | RunState::Filling) && sps > 0.0 {
            remaining / sps
        } else if remaining == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        let grains = match &self.r.schedule {
            Some(sch) => sch.grains,
            None if self.r.sim.body_count() > 0 => self.r.sim.body_count(),
            None => self.r.sim.mobile_count(),
        };
        let (wall, target) = match &self.r.schedule {
            Some(sch) if sch.started_at.is_some() => (sch.shear_velocity, sch.shear_velocity),
            Some(sch) => (0.0, sch.shear_velocity),
            None => (f64::NAN, f64::NAN),
        };
        let mut error_targets = [ErrorTarget::default(); MAX_ERROR_TARGETS];
        for (slot, t) in error_targets.iter_mut().zip(&self.error_progress) {
            *slot = *t;
        }
        let mut frame = StatusFrame {
            error_targets,
            error_target_count: self.error_progress.len().min(MAX_ERROR_TARGETS) as u32,
            steady_state: self.steady_state.0,
            steady_state_drift: self.steady_state.1,
            header: FrameHeader::new(self.seq[0], s.steps, s.time),
            state: state.code(),
            pid: std::process::id(),
            threads: rayon::current_num_threads() as u32,
            recording: self.r.recorder.is_some() as u32,
            dt_s: self.r.sim.dt(),
            end_time_s: self.r.scene.time.until,
            steps_per_second: if matches!(state, RunState::Running | RunState::Filling) {
                sps
            } else {
                0.0
            },
            eta_s: eta,
            kinetic_energy_j: s.kinetic_energy,
            max_overlap_fraction: s.max_overlap.fraction,
            contacts: s.contacts as u64,
            spheres: self.r.sim.sphere_count() as u64,
            grains: grains as u64,
            wall_velocity_m_s: wall,
            target_wall_velocity_m_s: target,
            status_rate_hz: self.r.rates.status_hz,
            fields_rate_hz: self.r.rates.fields_hz,
            particles_rate_hz: self.r.rates.particles_hz,
            record_particles_rate_hz: if self.r.recorder.is_some() {
                self.r.rates.record_particles_hz
            } else {
                0.0
            },
            record_fields_rate_hz: if self.r.recorder.is_some() {
                self.r.rates.record_fields_hz
            } else {
                0.0
            },
            checkpoint_every_s: self.r.checkpoint_every,
            last_checkpoint_step: self.last_checkpoint_step,
            events: self.seq[3],
            scene: Text::new(&self.r.scene.name),
            started_unix_s: self.started_unix_s,
            rate_window_s: process::RATE_WINDOW.as_secs_f64(),
            cpu_cores: self.probe.cpu_cores,
            memory_bytes: self.probe.memory_bytes,
            process_threads: self.probe.threads,
            recording_bytes: if self.r.recorder.is_some() {
                self.probe.recording_bytes
            } else {
                0
            },
            free_disk_bytes: self.probe.free_disk_bytes,
            last_checkpoint_unix_s: self.last_checkpoint_unix_s,
            recording_path: Text::new(
                &self
                    .r
                    .files
                    .recording
                    .as_ref()
                    .map(|(p, _)| p.display().to_string())
                    .unwrap_or_default(),
            ),
            checkpoint_path: Text::new(&self.r.files.checkpoint.display().to_string()),
            log_path: Text::new(&self.log_path),
            ..StatusFrame::default()
        };
        if let Some(a) = &self.r.averages {
            // With the window tied to the walls' start, it is not open before they move.
            let waiting_for_walls = self.r.average_from.is_none()
                && self
                    .r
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
        let ([theta, phi, mu], averaged) = self.headline;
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

    /// Publish (and record) whatever is due by the clock; `force` publishes the status now.
    fn publish_due(&mut self, force: bool) {
        let now = Instant::now();
        let services = self.live.is_some() || self.r.recorder.is_some();
        // Steps per second over the last status interval.
        let (t0, n0) = self.clock.rate_from;
        let elapsed = now.duration_since(t0).as_secs_f64();
        let steps = self.r.sim.stats().steps;
        if elapsed >= 0.5 {
            if self.is_stepping() {
                self.rate.sample(now, steps);
            } else {
                self.rate.clear();
            }
            self.clock.steps_per_second = (steps.saturating_sub(n0)) as f64 / elapsed;
            self.clock.rate_from = (now, steps);
            // Look at the clock about every 5 ms of stepping: every step of a large scene, every
            // 64th of a small fast one.
            self.clock.stride = ((self.clock.steps_per_second / 200.0) as u64).clamp(1, 64);
        }
        if now >= self.clock.progress {
            self.clock.progress = now + Duration::from_secs(2);
            self.floods.summarise_refusals_due(false);
            self.sample_process();
            // Clean up after clients that died.
            if let Some(live) = self.live.as_mut() {
                live.cleanup_dead_nodes();
            }
            if self.is_stepping() {
                let wall = now.duration_since(self.started).as_secs_f64();
                tracing::info!(
                    "{}",
                    progress_line(
                        &self.r.sim.stats(),
                        wall,
                        self.steps_at_start,
                        self.time_at_start,
                        self.r.scene.time.until
                    )
                );
            }
        }
        if !services {
            return;
        }
        if now >= self.clock.connections {
            // New subscribers get the history (last status and fields, recent events) soon.
            self.clock.connections = now + Duration::from_millis(250);
            if let Some(live) = self.live.as_mut() {
                live.update_connections();
            }
        }
        let live_due = self.live.is_some()
            && interval(self.r.rates.fields_hz).is_some_and(|step| {
                let due = now >= self.clock.fields;
                if due {
                    self.clock.fields = now + step;
                }
                due
            });
        let record_due = self.r.recorder.is_some()
            && interval(self.r.rates.record_fields_hz).is_some_and(|step| {
                let due = now >= self.clock.record_fields;
                if due {
                    self.clock.record_fields = now + step;
                }
                due
            });
        if live_due || record_due {
            self.publish_fields(live_due, record_due);
        }
        if let Some(step) = interval(self.r.rates.particles_hz)
            && now >= self.clock.particles
            && self.live.is_some()
        {
            self.clock.particles = now + step;
            self.seq[2] += 1;
            let (h, d) = self.particles();
            // The grains with their subspheres, in the particles frame's place, for the clients
            // that subscribe to them (built only then).
            let grains = self
                .live
                .as_ref()
                .is_some_and(LivePorts::wants_grains)
                .then(|| self.grains(h.header).to_frame());
            if let Some(live) = self.live.as_mut() {
                live.particles(&h, &d);
                if let Some((gh, gd)) = grains {
                    live.grains(&gh, &gd);
                }
            }
        }
        if let Some(step) = interval(self.r.rates.record_particles_hz)
            && now >= self.clock.record_particles
            && self.r.recorder.is_some()
            && self.recorded_particles_step != Some(steps)
        {
            self.clock.record_particles = now + step;
            // A run that does not step records its grains once, not every period.
            self.recorded_particles_step = Some(steps);
            let (h, d) = self.particles();
            let grains = self
                .recorded_particle_snapshots
                .is_multiple_of(super::recorder::GRAINS_EVERY_SNAPSHOTS)
                .then(|| Box::new(self.grains(h.header)));
            self.recorded_particle_snapshots += 1;
            // Snapshots may be thinned when the recorder lags; averages and events never are.
            if let Some(rec) = &self.r.recorder
                && rec.try_send(Record::Particles(h, d, grains)).is_err()
            {
                self.dropped_particles += 1;
            }
        }
        if let Some(step) = interval(self.r.rates.status_hz)
            && (force || now >= self.clock.status)
        {
            self.clock.status = now + step;
            let frame = self.status();
            if let Some(live) = self.live.as_mut() {
                live.status(&frame);
            }
            if self.r.recorder.is_some()
                && self.status_worth_recording(&frame, now)
                && let Some(rec) = &self.r.recorder
                && rec.blocking_send(Record::Status(Box::new(frame))).is_err()
            {
                self.r.recorder = None;
            }
        }
    }

    /// Whether to record `frame`: always while stepping; otherwise (paused, halted, finished)
    /// when it says something new, or a second after the last one recorded.
    fn status_worth_recording(&mut self, frame: &StatusFrame, now: Instant) -> bool {
        if self.is_stepping() {
            self.last_recorded_status = None;
            return true;
        }
        // What changes by itself is left out of the comparison.
        let mut content = *frame;
        content.header.seq = 0;
        content.cpu_cores = f64::NAN;
        content.memory_bytes = 0;
        content.process_threads = 0;
        content.recording_bytes = 0;
        content.free_disk_bytes = 0;
        let content = lsc_shared::record::encode_status(&content);
        let due = match &self.last_recorded_status {
            None => true,
            Some((at, last)) => {
                *last != content || now.duration_since(*at) >= IDLE_STATUS_RECORD_INTERVAL
            }
        };
        if due {
            self.last_recorded_status = Some((now, content));
        }
        due
    }

    /// Sample the process (CPU, memory, threads) and the files (recording size, free disk).
    fn sample_process(&mut self) {
        let recording = self.r.files.recording.as_ref().map(|(p, _)| p.as_path());
        self.probe.sample(recording, &self.r.files.checkpoint);
    }

    /// The grains now, thinned, numbered with the particles stream's last seq.
    fn particles(&self) -> (lsc_shared::protocol::ParticlesHeader, Vec<f32>) {
        let s = self.r.sim.stats();
        particles_frame(
            self.r.sim.as_ref(),
            &self.r.wall_spheres,
            MAX_PUBLISHED_PARTICLES,
            FrameHeader::new(self.seq[2], s.steps, s.time),
        )
    }

    /// The grains of the particles snapshot with `header` (the same grains) with their
    /// subspheres, for the recording's `/grains`; built only when a snapshot is recorded.
    fn grains(&self, header: FrameHeader) -> lsc_shared::record::GrainsSnapshot {
        grains_frame(
            self.r.sim.as_ref(),
            &self.r.wall_spheres,
            MAX_PUBLISHED_PARTICLES,
            header,
        )
    }

    /// Publish (`live`) and record (`record`) the current averages, where they have new samples
    /// since the last time (late subscribers get the last frame from the history).
    fn publish_fields(&mut self, live: bool, record: bool) {
        let Some(a) = &self.r.averages else {
            return;
        };
        let samples = a.samples();
        let live = live && samples != self.fields_samples_published;
        let record = record && samples != self.fields_samples_recorded;
        if samples == 0 || !(live || record) {
            return;
        }
        if live {
            self.fields_samples_published = samples;
        }
        if record {
            self.fields_samples_recorded = samples;
        }
        self.seq[1] += 1;
        let s = self.r.sim.stats();
        let averages = a.averages();
        let scalar = |name: &str| {
            averages
                .scalar(name)
                .map(|v| (v.value, v.standard_error))
                .unwrap_or((f64::NAN, f64::NAN))
        };
        self.headline = (
            [
                scalar("theta_x_band"),
                scalar("packing_fraction_band"),
                scalar("friction_coefficient_band"),
            ],
            averages.averaged_time,
        );
        self.steady_state = steady_state_code(&averages.steady_state);
        let (h, d) = fields_frame(&averages, FrameHeader::new(self.seq[1], s.steps, s.time));
        if live && let Some(ports) = self.live.as_mut() {
            ports.fields(&h, &d);
        }
        if record
            && let Some(rec) = &self.r.recorder
            && rec.blocking_send(Record::Fields(h, d)).is_err()
        {
            self.r.recorder = None;
        }
    }

    fn shutdown(mut self) -> RunOutcome {
        let reason = self
            .stopping
            .clone()
            .unwrap_or_else(|| "run complete".to_string());
        let finite_state = !matches!(self.halted, Some(GuardTrip::NonFinite { .. }));
        if self.checkpoint_on_exit
            && finite_state
            && let Err(e) = self.write_checkpoint("at stop")
        {
            self.write_failed("checkpoint", e);
        }
        self.floods.summarise_refusals_due(true);
        let stats = self.r.sim.stats();
        let wall = self.started.elapsed().as_secs_f64();
        let stepping = (wall - self.idle.as_secs_f64()).max(0.0);
        let steps = stats.steps.saturating_sub(self.steps_at_start);
        if let Some(vtk) = &self.r.vtk {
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
        if let (Some(path), Some(a)) = (self.r.files.fields_out.clone(), &self.r.averages) {
            let mut fields = a.averages();
            fields.run = Some(lsc_engine::analysis::average::RunInfo::of_scene(
                &self.r.scene,
            ));
            let written = fields
                .to_json()
                .map_err(|e| format!("cannot encode {}: {e}", path.display()))
                .and_then(|text| {
                    write_atomically(&path, self.r.files.file_mode, |file| {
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
        if let Some(path) = self.r.files.final_state.clone() {
            let report = RunReport {
                time: stats.time,
                steps: stats.steps,
                dt: self.r.sim.dt(),
                wall_seconds: wall,
                stopped_by_guard: self.halted.clone(),
                complete: self.finished,
            };
            let fs = FinalState::new(
                self.r.sim.as_ref(),
                &report,
                self.r.timestep,
                self.r.wall_spheres.clone(),
            );
            match write_json_atomically(&path, &fs, self.r.files.file_mode) {
                Ok(()) => tracing::info!("final state written to {}", path.display()),
                Err(e) => self.write_failed("final state", e),
            }
        }
        if self.dropped_particles > 0 {
            tracing::warn!(
                "{} recorded particle snapshots were left out because the recorder lagged",
                self.dropped_particles
            );
        }
        self.stopping = Some(reason.clone());
        self.emit(EventKind::Stopping, f64::NAN, f64::NAN, reason);
        self.publish_fields(true, true);
        self.publish_due(true);
        // Dropping the queue lets the recorder write its summary and close the file.
        self.r.recorder = None;
        RunOutcome {
            guard_trip: self.halted.clone(),
            steps,
            wall_seconds: wall,
            failed_writes: self.failed_writes.into_values().collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A headless run of the demo scene for two steps whose checkpoint at the end time cannot
    /// be written (its directory does not exist), recording into a queue the test reads.
    #[test]
    fn a_failed_checkpoint_is_recorded_at_error_and_the_end_at_info() {
        let scene = lsc_engine::scene::presets::preset("demo")
            .unwrap_or_else(|known| panic!("demo not in {known:?}"))
            .scene;
        let built = lsc_engine::scene::build(&scene, lsc_engine::scene::BuildOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let (_inbox_tx, inbox) = std::sync::mpsc::channel();
        let (recorder, mut recorded) = tokio::sync::mpsc::channel(4096);
        let checkpoint = std::env::temp_dir()
            .join(format!("lsc-no-such-dir-{}", std::process::id()))
            .join("run.checkpoint.json");
        let runner = Runner {
            scene: scene.clone(),
            daemon: "failure-test".into(),
            force_dt: false,
            sim: built.simulation,
            schedule: built.schedule,
            wall_spheres: built.wall_spheres,
            timestep: built.timestep,
            timestep_model: None,
            retime_at_start: false,
            until_error: Default::default(),
            average_auto: false,
            end_step: 2,
            averages: None,
            average_from: None,
            sample_every: None,
            batch_duration: None,
            vtk: None,
            recorder: Some(recorder),
            inbox,
            rates: Rates::default(),
            checkpoint_every: 0.0,
            files: RunFiles {
                checkpoint: checkpoint.clone(),
                checkpoint_at_end: true,
                fields_out: None,
                final_state: None,
                settled_state: None,
                recording: None,
                file_mode: 0o644,
            },
            linger: false,
            start_paused: false,
            events_before: 0,
            resumed_from_step: None,
            last_good_checkpoint: None,
        };
        let outcome = runner.run(None);
        assert_eq!(
            outcome.failed_writes.len(),
            1,
            "{:?}",
            outcome.failed_writes
        );
        let mut levels = Vec::new();
        while let Ok(record) = recorded.try_recv() {
            if let Record::Event(e, level) = record {
                levels.push((e.event_kind(), level, e.text.as_str().to_string()));
            }
        }
        let failure = levels
            .iter()
            .find(|(_, _, text)| text.contains(&checkpoint.display().to_string()))
            .unwrap_or_else(|| panic!("no event names the checkpoint: {levels:?}"));
        assert_eq!(
            (failure.0, failure.1),
            (EventKind::Warning, LogLevel::Error),
            "a failed write is a warning on the wire, an error in the recording: {levels:?}"
        );
        let finished = levels
            .iter()
            .find(|(kind, _, _)| *kind == EventKind::Finished)
            .unwrap_or_else(|| panic!("no finished event: {levels:?}"));
        assert_eq!(finished.1, LogLevel::Info);
    }

    #[test]
    fn rates_of_any_size_give_a_period_or_none_without_panicking() {
        assert_eq!(interval(10.0), Some(Duration::from_millis(100)));
        assert_eq!(interval(0.0), None);
        assert_eq!(interval(-1.0), None);
        assert_eq!(interval(f64::NAN), None);
        // A period beyond what a Duration holds: never due.
        assert_eq!(interval(1e-30), None);
        // Found by the control fuzz suite: a period that fits a Duration but not an Instant.
        assert_eq!(interval(1e-19), None);
        assert!(interval(1e-9).is_some());
        assert_eq!(interval(1e-12), None);
    }
}
