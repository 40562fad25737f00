//! The service step of `lscd run`: the run's settings resolved from the command line, then the
//! checkpoint resumed, then the defaults (recording segment, averaging window, checkpoint file
//! and interval, rates, VTK output), each checked against `lsc_shared::limits` once, here; the
//! result is the [`Runner`] and the [`ServeOptions`] the service runs.

use super::engine::Engine;
use super::resume::Resume;
use super::{RunArgs, bad_input};
use crate::args::{AverageFrom, ErrorGoals, seconds_above_zero};
use crate::error::CommandError;
use crate::service::recorder::RecordingInfo;
use crate::service::state_files::DEFAULT_FILE_MODE;
use crate::service::vtk_output::VtkOutput;
use crate::service::{
    Checkpoint, DEFAULT_FLUSH_EVERY, Inbox, RunFiles, Runner, ServeOptions, segment_path,
};
use lsc_engine::analysis::AveragingSettings;
use lsc_engine::analysis::RunningAverage;
use lsc_shared::format::number;
use lsc_shared::limits::{MAX_END_TIME_S, check_checkpoint_every};
use lsc_shared::scene::Scene;
use std::path::PathBuf;
use std::sync::mpsc::Sender;
use std::time::Duration;

/// What the service runs: the simulation thread's runner, the queue into it, how to serve.
pub(super) struct Service {
    /// The simulation thread's state.
    pub(super) runner: Runner,
    /// The sending end of the runner's inbox (control requests, signals, failures).
    pub(super) inbox: Sender<Inbox>,
    /// Threads, services, recording.
    pub(super) options: ServeOptions,
}

/// What the service step starts from: the arguments, the checkpoint resumed (if any), the
/// scene, the daemon name and the built engine.
pub(super) struct Launch<'a> {
    /// `lscd run`'s arguments.
    pub(super) args: &'a RunArgs,
    /// The checkpoint resumed (`None`: a new run).
    pub(super) resume: Option<&'a Resume>,
    /// The scene (with `--until` applied).
    pub(super) scene: Scene,
    /// Daemon name (checked).
    pub(super) name: String,
    /// The engine, in its starting state.
    pub(super) engine: Engine,
    /// Step at which the run ends.
    pub(super) end_step: u64,
}

impl Launch<'_> {
    /// Resolve and check every setting of the run; the error names the flag (or the
    /// checkpoint), the value and what is allowed.
    pub(super) fn service(self) -> Result<Service, CommandError> {
        let Launch {
            args,
            resume: resumed,
            scene,
            name,
            engine,
            end_step,
        } = self;
        let resume = resumed.map(|r| &r.checkpoint);
        let stats = engine.sim.stats();
        let dt = engine.sim.dt();
        if args.headless && resume.is_some_and(|c| c.paused) {
            tracing::info!(
                "the checkpoint was taken while paused; a headless run has no control to resume it, so it continues at once"
            );
        }
        // The recording: a resumed run writes the next segment beside the first unless told.
        let segment = resume.map(|c| c.segment + 1).unwrap_or(1);
        let record_path = match (&args.record, resume.and_then(|c| c.recording.clone())) {
            (Some(p), _) => Some(p.clone()),
            (None, Some(first)) => Some(segment_path(&first, segment)),
            (None, None) => None,
        };
        let window = Window::resolve(args, resume, &scene);
        window.check(args, dt, scene.time.until)?;
        let until_error = match (&args.until_error, resume) {
            (Some(g), _) => g.clone(),
            (None, Some(c)) => c.until_error.clone(),
            (None, None) => ErrorGoals::default(),
        };
        let needs_averages = !args.headless
            || record_path.is_some()
            || args.fields_out.is_some()
            || args.vtk_every.is_some()
            || !until_error.0.is_empty();
        let averages = if needs_averages {
            Some(window.averages(args, resumed, &scene, &engine)?)
        } else {
            None
        };
        let checkpoint_path = args.checkpoint.clone().unwrap_or_else(|| {
            let file = format!("{name}.checkpoint.json");
            match record_path.as_ref().and_then(|p| p.parent()) {
                Some(dir) if !dir.as_os_str().is_empty() => dir.join(file),
                _ => PathBuf::from(file),
            }
        });
        let checkpoint_every = args
            .checkpoint_every
            .or(resume.map(|c| c.checkpoint_every))
            .unwrap_or(0.0);
        check_checkpoint_every(checkpoint_every, dt).map_err(|allowed| {
            bad_input(format!(
                "--checkpoint-every = {} s: {allowed}",
                number(checkpoint_every)
            ))
        })?;
        let mut rates = resume.map(|c| c.rates).unwrap_or_default();
        if let Some(t) = args.record_fields_every {
            rates.record_fields_hz = 1.0 / t;
        }
        let vtk = match args.vtk_every.as_deref() {
            None => None,
            Some([seconds, dir]) => Some(vtk_output(seconds, dir, stats.time, dt)?),
            Some(other) => {
                return Err(bad_input(format!(
                    "--vtk-every = {}: allowed SECONDS DIR",
                    other.join(" ")
                )));
            }
        };
        let file_mode = args.file_mode.unwrap_or(DEFAULT_FILE_MODE);
        let resumed_from_step = resume.map(|_| stats.steps);
        let record = record_path.clone().map(|p| {
            (
                p,
                RecordingInfo {
                    daemon: name.clone(),
                    scene_name: scene.name.clone(),
                    scene_toml: scene.to_toml(),
                    segment,
                    resumed_from_step: resumed_from_step.unwrap_or(0),
                },
            )
        });
        let (inbox, inbox_rx) = std::sync::mpsc::channel::<Inbox>();
        let runner = Runner {
            daemon: name,
            force_dt: engine.force_dt,
            sim: engine.sim,
            schedule: engine.schedule,
            wall_spheres: engine.wall_spheres,
            timestep: engine.timestep,
            timestep_model: engine.timestep_model,
            retime_at_start: engine.from_settled,
            average_auto: window.auto,
            until_error,
            end_step,
            averages,
            average_from: window.from,
            sample_every: window.sample_every,
            batch_duration: window.batch_duration,
            vtk,
            recorder: None,
            inbox: inbox_rx,
            rates,
            checkpoint_every,
            files: RunFiles {
                checkpoint: checkpoint_path,
                checkpoint_at_end: args.checkpoint.is_some() || checkpoint_every > 0.0,
                fields_out: args.fields_out.clone(),
                final_state: args.final_state.clone(),
                settled_state: args.settled_state.clone(),
                recording: record_path.map(|p| (p, segment)),
                file_mode,
            },
            linger: args.linger,
            // A headless run has no control to resume it: a checkpoint taken while paused
            // continues.
            start_paused: args.paused || (resume.is_some_and(|c| c.paused) && !args.headless),
            events_before: resume.map(|c| c.events).unwrap_or(0),
            resumed_from_step,
            // A tripped state (a side file) is no place to rewind to.
            last_good_checkpoint: resumed
                .filter(|r| r.checkpoint.halted_by.is_none())
                .map(|r| r.path.clone()),
            scene,
        };
        let options = ServeOptions {
            threads: args.threads.map(|t| t as usize),
            services: !args.headless,
            record,
            flush_every: args
                .flush_every
                .map(Duration::from_secs_f64)
                .unwrap_or(DEFAULT_FLUSH_EVERY),
            file_mode,
        };
        Ok(Service {
            runner,
            inbox,
            options,
        })
    }
}

/// The averaging window: from the command line, else the checkpoint's, else the default.
struct Window {
    /// `--average-from auto`.
    auto: bool,
    /// Start of the window, s (`None`: when the walls start).
    from: Option<f64>,
    /// Sampling interval, steps.
    sample_every: Option<u64>,
    /// Batch length of the standard errors, s.
    batch_duration: Option<f64>,
}

impl Window {
    fn resolve(args: &RunArgs, resume: Option<&Checkpoint>, scene: &Scene) -> Self {
        let auto = match args.average_from {
            Some(a) => a == AverageFrom::Auto,
            None => resume.is_some_and(|c| c.average_auto),
        };
        let from = match (resume, args.average_from) {
            (_, Some(AverageFrom::At(t))) => Some(t),
            (_, Some(AverageFrom::Auto)) => None,
            (Some(c), None) => c.average_from,
            (None, None) if args.fields_out.is_some() => Some(0.8 * scene.time.until),
            (None, None) => None,
        };
        Self {
            auto,
            from,
            sample_every: args.sample_every.or(resume.and_then(|c| c.sample_every)),
            batch_duration: args
                .batch_duration
                .or(resume.and_then(|c| c.batch_duration)),
        }
    }

    /// Check the window against the run's time step `dt` and end time `until` (s): a batch holds
    /// at least one sample (`--sample-every` steps) and lasts at most [`MAX_END_TIME_S`], and the
    /// window given on the command line opens no later than the end. The error names the flag
    /// (or the checkpoint's field), the value and the range.
    fn check(&self, args: &RunArgs, dt: f64, until: f64) -> Result<(), CommandError> {
        let defaults = AveragingSettings::default();
        let sample_every = self.sample_every.unwrap_or(defaults.sample_every_steps);
        let batch = self.batch_duration.unwrap_or(defaults.batch_duration);
        let interval = sample_every as f64 * dt;
        let sampling = format!("{sample_every} steps of dt = {dt:.4e} s");
        if interval > MAX_END_TIME_S {
            let flag = if args.sample_every.is_some() {
                "--sample-every"
            } else {
                "the checkpoint's sample_every"
            };
            return Err(bad_input(format!(
                "{flag} = {sample_every}: {sampling} is {} s; allowed at most {} s between samples",
                number(interval),
                number(MAX_END_TIME_S)
            )));
        }
        if batch < interval && args.batch_duration.is_none() && args.sample_every.is_some() {
            return Err(bad_input(format!(
                "--sample-every = {sample_every}: {sampling} is {} s between samples; allowed at most the batch length ({} s, --batch-duration), so that a batch holds a sample",
                number(interval),
                number(batch)
            )));
        }
        if !(interval..=MAX_END_TIME_S).contains(&batch) {
            let flag = match (args.batch_duration, self.batch_duration) {
                (Some(_), _) => "--batch-duration",
                (None, Some(_)) => "the checkpoint's batch_duration",
                (None, None) => "--batch-duration (default)",
            };
            return Err(bad_input(format!(
                "{flag} = {} s: allowed {interval:.4e} s (one sample: --sample-every {sampling}) to {} s",
                number(batch),
                number(MAX_END_TIME_S)
            )));
        }
        if let Some(AverageFrom::At(t)) = args.average_from
            && t > until
        {
            return Err(bad_input(format!(
                "--average-from = {} s: allowed 0 to the end time ({} s: --until or the scene's time.until), or auto; a window opening later averages nothing",
                number(t),
                number(until)
            )));
        }
        Ok(())
    }

    /// The running averages over this window; a resumed run continues its own (unless
    /// `--average-from` moves the window).
    fn averages(
        &self,
        args: &RunArgs,
        resume: Option<&Resume>,
        scene: &Scene,
        engine: &Engine,
    ) -> Result<RunningAverage, CommandError> {
        let time = engine.sim.stats().time;
        let walls_pending = engine
            .schedule
            .as_ref()
            .is_some_and(|s| s.started_at.is_none());
        let start = match self.from {
            Some(t) => t.max(time),
            // Until the walls start nothing is averaged (restarted then).
            None if walls_pending => f64::MAX,
            None => time,
        };
        let mut a = lsc_engine::analysis::all_fields_average(
            scene,
            engine.sim.as_ref(),
            start,
            self.sample_every,
            self.batch_duration,
        )
        .map_err(|e| {
            bad_input(format!(
                "--fields-out / --sample-every / --average-from: {e}"
            ))
        })?;
        if let Some(r) = resume
            && let Some(state) = r.checkpoint.averages.clone()
            && args.average_from.is_none()
        {
            a.restore(state).map_err(|e| r.refused(e))?;
        }
        Ok(a)
    }
}

/// The output of `--vtk-every SECONDS DIR` from simulated time `start_s`: SECONDS a time from
/// one time step (`dt`, s) to [`MAX_END_TIME_S`], DIR a directory that can be made and written
/// in.
fn vtk_output(seconds: &str, dir: &str, start_s: f64, dt: f64) -> Result<VtkOutput, CommandError> {
    let every = seconds_above_zero(seconds)
        .map_err(|allowed| bad_input(format!("--vtk-every SECONDS = {seconds}: {allowed}")))?;
    if !(dt..=MAX_END_TIME_S).contains(&every) {
        return Err(bad_input(format!(
            "--vtk-every SECONDS = {} s: allowed one time step ({dt:.4e} s) to {} s",
            number(every),
            number(MAX_END_TIME_S)
        )));
    }
    VtkOutput::open(std::path::Path::new(dir), every, start_s)
        .map_err(|e| bad_input(format!("--vtk-every DIR = {dir}: {e}")))
}
