//! The simulation thread of the daemon: steps the engine, takes control requests between steps,
//! publishes and records at its rates, writes checkpoints, and pauses (instead of dying) when the
//! stability guard trips.
//!
//! Everything that changes the trajectory (wall velocity, steps, end time) happens between two
//! steps, so a run is the same whatever the clients did apart from those requests, and a resumed
//! checkpoint continues bit for bit (same thread count).
//!
//! The loop is here; each part owns its state in a file of its own: `publisher` (status,
//! fields, particles at their rates; `status` builds the frame), `events`, `checkpointer`
//! (with rewind), `goals` (the averaging window, steady state, `--until-error`), `retime`
//! (the shear phase's time step), `requests` (control) and `shutdown`.

mod checkpointer;
mod events;
mod goals;
mod outlets;
mod process;
mod progress;
mod publisher;
mod requests;
mod retime;
mod shutdown;
mod status;

use super::checkpoint::Rates;
use super::live::LivePorts;
use super::recorder::Record;
use checkpointer::Checkpointer;
use events::Events;
use goals::{Averaging, Goals};
use lsc_engine::analysis::RunningAverage;
use lsc_engine::physics::{GuardTrip, Simulation, TimeStepReport};
use lsc_engine::scene::ShearSchedule;
use lsc_shared::protocol::{Command, ControlReply, ControlRequest, EventKind, ReplyCode, RunState};
use lsc_shared::scene::Scene;
use outlets::Outlets;
pub use publisher::MAX_PUBLISHED_PARTICLES;
use publisher::Publisher;
use retime::Timing;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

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

/// Everything the simulation thread owns, as `lscd run` sets it up.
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

/// The run itself: the scene and engine, where it ends, and what it writes.
struct Run {
    scene: Scene,
    daemon: String,
    sim: Box<dyn Simulation>,
    schedule: Option<ShearSchedule>,
    wall_spheres: std::ops::Range<usize>,
    end_step: u64,
    vtk: Option<super::vtk_output::VtkOutput>,
    inbox: Receiver<Inbox>,
    rates: Rates,
    files: RunFiles,
    linger: bool,
    resumed_from_step: Option<u64>,
}

/// What the controls and the guard have made of the run: paused, stepping K steps, halted,
/// finished or stopping.
struct Phase {
    paused: bool,
    /// Steps still to take of a `step K` request (0: none).
    stepping: u64,
    halted: Option<GuardTrip>,
    finished: bool,
    /// Why the run stops (`None`: it does not).
    stopping: Option<String>,
}

impl Phase {
    fn is_stepping(&self) -> bool {
        self.stopping.is_none()
            && self.halted.is_none()
            && !self.finished
            && (!self.paused || self.stepping > 0)
    }
}

/// The simulation thread's loop and the parts it is made of.
struct Loop {
    run: Run,
    phase: Phase,
    out: Outlets,
    events: Events,
    publisher: Publisher,
    checkpoints: Checkpointer,
    averaging: Averaging,
    goals: Goals,
    timing: Timing,
    /// Coalesced checkpoint requests, the revision of the settings and the refusals not yet
    /// logged.
    floods: requests::Floods,
}

/// `v` formatted for messages: 4 significant digits.
fn num(v: f64) -> String {
    format!("{v:.4e}")
}

impl Runner {
    /// Run until stopped (or, unless lingering, the end time); the simulation thread's body.
    /// `live`: the publishers (`None`: headless).
    pub fn run(self, live: Option<LivePorts>) -> RunOutcome {
        Loop::new(self, live).main()
    }
}

impl Loop {
    fn new(r: Runner, live: Option<LivePorts>) -> Self {
        let stats = r.sim.stats();
        Loop {
            phase: Phase {
                paused: r.start_paused,
                stepping: 0,
                halted: None,
                finished: false,
                stopping: None,
            },
            out: Outlets {
                live,
                recorder: r.recorder,
            },
            events: Events::new(r.events_before),
            publisher: Publisher::new(stats.steps, stats.time),
            checkpoints: Checkpointer::new(r.checkpoint_every, stats.time, r.last_good_checkpoint),
            averaging: Averaging {
                averages: r.averages,
                from: r.average_from,
                sample_every: r.sample_every,
                batch_duration: r.batch_duration,
                auto: r.average_auto,
            },
            goals: Goals::new(r.until_error),
            timing: Timing {
                timestep: r.timestep,
                model: r.timestep_model,
                retime_at_start: r.retime_at_start,
                force_dt: r.force_dt,
                warned_normal_speed: 0.0,
            },
            floods: Default::default(),
            run: Run {
                scene: r.scene,
                daemon: r.daemon,
                sim: r.sim,
                schedule: r.schedule,
                wall_spheres: r.wall_spheres,
                end_step: r.end_step,
                vtk: r.vtk,
                inbox: r.inbox,
                rates: r.rates,
                files: r.files,
                linger: r.linger,
                resumed_from_step: r.resumed_from_step,
            },
        }
    }

    fn main(mut self) -> RunOutcome {
        self.announce_start();
        if self.timing.retime_at_start {
            self.retime_for_shear();
        }
        self.sample_process();
        self.publish_due(true);
        self.write_vtk_if_due();
        loop {
            self.drain_inbox();
            if self.phase.stopping.is_some() {
                break;
            }
            let go_on = if self.phase.is_stepping() {
                self.advance()
            } else {
                self.wait_idle()
            };
            if !go_on {
                break;
            }
        }
        self.shutdown()
    }

    /// One step (or the end time reached, or the guard's trip); false when the run is over.
    fn advance(&mut self) -> bool {
        if self.run.sim.stats().steps >= self.run.end_step {
            self.reach_end();
            return self.run.linger;
        }
        if let Err(trip) = self.run.sim.step() {
            self.halt(trip);
            // Headless: nobody can resume it.
            return self.out.live.is_some();
        }
        if let Some(a) = self.averaging.averages.as_mut() {
            a.observe(self.run.sim.as_ref());
        }
        self.write_vtk_if_due();
        if self.phase.stepping > 0 {
            self.phase.stepping -= 1;
            if self.phase.stepping == 0 {
                let s = self.run.sim.stats();
                let text = format!("stepped to step {}, t = {:.6} s; paused", s.steps, s.time);
                self.emit(EventKind::Stepped, s.steps as f64, f64::NAN, text);
                self.publish_due(true);
            }
        }
        // The schedule and checkpoints every 64 steps (by step count: deterministic), the
        // clock about every 5 ms of stepping (cheap but not free).
        let steps = self.run.sim.stats().steps;
        if steps.is_multiple_of(64) {
            self.every_few_steps();
        }
        if steps.is_multiple_of(self.publisher.stride()) {
            self.publish_due(false);
        }
        true
    }

    /// Not stepping: publish what is due and wait for a request; false when nobody can ever
    /// send one (headless and halted).
    fn wait_idle(&mut self) -> bool {
        let idle_from = Instant::now();
        self.publish_due(false);
        let received = self.run.inbox.recv_timeout(Duration::from_millis(50));
        self.publisher.start.idle += idle_from.elapsed();
        match received {
            Ok(msg) => self.handle(msg),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                if self.out.live.is_none() {
                    return false;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        true
    }

    fn state(&self) -> RunState {
        let p = &self.phase;
        if p.stopping.is_some() {
            RunState::Stopping
        } else if p.halted.is_some() {
            RunState::Halted
        } else if p.finished {
            RunState::Finished
        } else if p.paused && p.stepping == 0 {
            RunState::Paused
        } else if self
            .run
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
            match self.run.inbox.try_recv() {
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
                    self.floods.revision += 1;
                }
                let _ = reply_to.send(reply);
                // Show the effect at once.
                self.publish_due(true);
            }
            Inbox::Signal(name) => {
                self.checkpoints.on_exit = true;
                self.phase.stopping = Some(format!("{name} received"));
            }
            Inbox::Failure(text) => self.emit_failure(text),
        }
    }

    /// Every 64 steps: the shear schedule, the contact speeds, the error goals, the periodic
    /// checkpoint.
    fn every_few_steps(&mut self) {
        if let Some(s) = self.run.schedule.as_mut() {
            match s.update(self.run.sim.as_mut()) {
                Ok(true) => self.walls_started(),
                Ok(false) => {}
                Err(e) => self.emit_failure(e),
            }
        }
        self.watch_normal_speed();
        self.check_error_goals();
        self.checkpoint_if_due();
    }

    /// The VTK files of `--vtk-every`, when due (one comparison per step otherwise).
    fn write_vtk_if_due(&mut self) {
        let Some(vtk) = self.run.vtk.as_mut() else {
            return;
        };
        if !vtk.due(self.run.sim.stats().time) {
            return;
        }
        let averages = self.averaging.averages.as_ref().map(|a| a.averages());
        let written = vtk.write(
            self.run.sim.as_ref(),
            &self.run.wall_spheres,
            averages.as_ref(),
        );
        if let Err(e) = written {
            self.write_failed("VTK files", format!("--vtk-every: {e}"));
        }
    }

    fn halt(&mut self, trip: GuardTrip) {
        let text = if self.out.live.is_some() {
            format!(
                "{trip}; the run is halted: set wall-velocity or end-time and rewind to the last good checkpoint, or resume, checkpoint (to a side file) or stop it"
            )
        } else {
            format!("{trip}")
        };
        self.emit(EventKind::GuardTripped, f64::NAN, f64::NAN, text);
        self.phase.halted = Some(trip);
        self.floods.revision += 1;
        self.publish_due(true);
    }

    fn reach_end(&mut self) {
        self.phase.finished = true;
        let s = self.run.sim.stats();
        let text = format!(
            "reached the end time: step {}, t = {:.6} s",
            s.steps, s.time
        );
        self.emit(EventKind::Finished, s.time, f64::NAN, text);
        if self.run.files.checkpoint_at_end
            && let Err(e) = self.write_checkpoint("at the end time")
        {
            self.write_failed("checkpoint", e);
        }
        self.publish_due(true);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_shared::record::LogLevel;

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
}
