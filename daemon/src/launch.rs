//! `lscd run`: read the scene (or a checkpoint), build the engine, and run it as a daemon (live
//! services, control, recording, checkpoints) or headless.

use crate::args::{
    AverageFrom, ErrorGoals, average_from, count_at_least_one, error_goals, file_mode,
    flush_interval, gib_above_zero, seconds_above_zero, seconds_at_least_zero,
};
use crate::error::CommandError;
use crate::service::checkpoint::ScheduleState;
use crate::service::state_files::{DEFAULT_FILE_MODE, SETTLED_STATE_KIND, SettledState};
use crate::service::vtk_output::VtkOutput;
use crate::service::{
    Checkpoint, DEFAULT_FLUSH_EVERY, Inbox, RecordingInfo, RunFiles, RunOutcome, Runner,
    ServeOptions, segment_path, serve,
};
use lsc_engine::physics::end_step;
use lsc_engine::scene::{BuildOptions, DEFAULT_MAX_MEMORY_GIB, GIB, build, presets};
use lsc_shared::protocol::{daemon_name_for_scene, validate_daemon_name};
use lsc_shared::scene::Scene;
use std::path::PathBuf;
use std::time::Duration;

/// The preset run when neither a scene nor a preset is given.
pub const DEFAULT_PRESET: &str = "demo";

/// Options of `lscd run`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RunArgs {
    /// Scene file (TOML, SI units; see README).
    #[arg(long, conflicts_with_all = ["preset", "resume"])]
    pub scene: Option<PathBuf>,
    /// A preset compiled into the binary (`lscd presets` lists them; default: demo).
    #[arg(long, conflicts_with = "resume")]
    pub preset: Option<String>,
    /// Continue the run saved in this checkpoint (scene, state, schedule, settings); with the same
    /// thread count the trajectory is bit for bit the uninterrupted one.
    #[arg(long, value_name = "CHECKPOINT", conflicts_with = "start_from")]
    pub resume: Option<PathBuf>,
    /// Resume a checkpoint although its checksum or scene digest says it was edited (or it is of
    /// format 1, which has none); what differs in the scene is logged. Every field is still
    /// checked against the range the run allows.
    #[arg(long, requires = "resume")]
    pub accept_edited: bool,
    /// Permission bits of the checkpoints, the recording and the state files the run writes,
    /// octal (default 0600: the owner only; the umask still applies), e.g. 0640 or 0644 to share
    /// them.
    #[arg(long, value_name = "MODE", value_parser = file_mode)]
    pub file_mode: Option<u32>,
    /// Daemon name (default: from the scene name); services are lsc/NAME/*.
    #[arg(long)]
    pub name: Option<String>,
    /// Record the streams to this MCAP file (never overwritten; a resumed run records to a new
    /// segment file `<stem>.<k>.mcap` beside the first unless given).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// No live services or control (a batch run); the guard then ends the run with status 1.
    #[arg(long)]
    pub headless: bool,
    /// Keep serving after the end time until stopped (`lsc ctl NAME stop`, SIGTERM).
    #[arg(long)]
    pub linger: bool,
    /// Start paused (resume with `lsc ctl NAME resume`; not with --headless, which has no
    /// control to resume it).
    #[arg(long, conflicts_with = "headless")]
    pub paused: bool,
    /// Checkpoint file (default: NAME.checkpoint.json beside the recording, or here).
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Write a checkpoint every this many simulated seconds (default: none).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = seconds_at_least_zero)]
    pub checkpoint_every: Option<f64>,
    /// Record the field averages every this many wall seconds (default 5; live they are published
    /// every second).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = seconds_above_zero)]
    pub record_fields_every: Option<f64>,
    /// Flush the recording every this many wall seconds (the most a SIGKILL can lose; default 1).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = flush_interval)]
    pub flush_every: Option<f64>,
    /// Simulated end time, s (overrides the scene's time.until).
    #[arg(long, allow_negative_numbers = true, value_parser = seconds_at_least_zero)]
    pub until: Option<f64>,
    /// Worker threads of the force computation (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=lsc_shared::limits::MAX_THREADS as i64))]
    pub threads: Option<u32>,
    /// Write positions, velocities and run statistics here when the run ends (JSON).
    #[arg(long)]
    pub final_state: Option<PathBuf>,
    /// Accept a user time step above the stability limit.
    #[arg(long)]
    pub force_dt: bool,
    /// Refuse a scene estimated to need more memory than this, GiB (default 8; the estimate is
    /// printed with the refusal), before anything is allocated.
    #[arg(long, value_name = "GIB", value_parser = gib_above_zero)]
    pub max_memory: Option<f64>,
    /// Print the scene as TOML and exit.
    #[arg(long)]
    pub dump_scene: bool,
    /// Write the running averages of the coarse-grained fields here when the run ends (JSON;
    /// keys documented in the README).
    #[arg(long)]
    pub fields_out: Option<PathBuf>,
    /// Start of the averaging window, s (default: 80 % of the end time with --fields-out, as the
    /// paper's 80–100 s; otherwise when the walls start, so a live view shows the band forming).
    /// `auto`: when the walls start, restarted at a batch boundary while the steady-state check
    /// finds the window's halves drifting apart.
    #[arg(long, allow_negative_numbers = true, value_parser = average_from)]
    pub average_from: Option<AverageFrom>,
    /// Batch length of the batch-means standard errors, s (default 1; longer than the
    /// correlation time of the averages).
    #[arg(long, value_name = "SECONDS", value_parser = seconds_above_zero)]
    pub batch_duration: Option<f64>,
    /// End the run once the batch-means standard errors of these headline averages are at or
    /// below the targets (`--until` stays the upper bound), e.g.
    /// `friction_coefficient_band=0.005,theta_x_band=0.01`.
    #[arg(long, value_name = "NAME=SE[,NAME=SE…]", value_parser = error_goals)]
    pub until_error: Option<ErrorGoals>,
    /// Sample the fields every this many steps (default 200).
    #[arg(long, value_parser = count_at_least_one::<u64>)]
    pub sample_every: Option<u64>,
    /// Write VTK files for ParaView into DIR at the start and every SECONDS of simulated time:
    /// every grain as particles_NNNNNN.vtp (a point per subsphere with radius, body_id,
    /// velocity, theta_x, axis), the running averages as fields_NNNNNN.vtr, and the collections
    /// particles.pvd and fields.pvd; a series already in DIR goes on (a resumed run).
    #[arg(long, num_args = 2, value_names = ["SECONDS", "DIR"])]
    pub vtk_every: Option<Vec<String>>,
    /// Shear cell: write the settled filling here when the walls start (JSON).
    #[arg(long)]
    pub settled_state: Option<PathBuf>,
    /// Shear cell: start from a settled filling written by --settled-state (same scene; the
    /// shear velocity may differ) and start the walls at once.
    #[arg(long)]
    pub start_from: Option<PathBuf>,
}

fn bad_input(message: impl Into<String>) -> CommandError {
    CommandError::bad_input(message)
}

fn other(message: impl Into<String>) -> CommandError {
    CommandError::failed(message)
}

/// Read a scene file or a preset.
pub fn load_scene(path: Option<&PathBuf>, preset: Option<&str>) -> Result<Scene, CommandError> {
    match path {
        None => {
            let name = preset.unwrap_or(DEFAULT_PRESET);
            presets::preset(name).map(|p| p.scene).map_err(|known| {
                bad_input(format!(
                    "--preset = {name}: allowed one of {}",
                    known.join(", ")
                ))
            })
        }
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                bad_input(format!("--scene = {}: cannot read it: {e}", p.display()))
            })?;
            Scene::from_toml(&text).map_err(|e| bad_input(format!("scene {}: {e}", p.display())))
        }
    }
}

fn read_settled(path: &PathBuf) -> Result<SettledState, CommandError> {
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

/// `lscd run`; returns how the run ended (a guard trip is an error, exit status 1).
pub fn run(args: RunArgs) -> Result<RunOutcome, CommandError> {
    let resume = match &args.resume {
        Some(p) => Some(read_checkpoint(p, args.accept_edited)?),
        None => None,
    };
    let mut scene = match &resume {
        Some(c) => {
            let scene = Scene::from_toml(&c.scene_toml)
                .map_err(|e| bad_input(format!("--resume: the checkpoint's scene: {e}")))?;
            check_checkpoint_against_scene(c, &scene).map_err(|e| {
                let from = args.resume.as_ref().map(|p| p.display().to_string());
                bad_input(format!("--resume = {}: {e}", from.unwrap_or_default()))
            })?;
            scene
        }
        None => load_scene(args.scene.as_ref(), args.preset.as_deref())?,
    };
    if let Some(t) = args.until {
        scene.time.until = t;
    }
    if args.dump_scene {
        print!("{}", scene.to_toml());
        return Ok(RunOutcome::default());
    }
    let checkpoint_every = args.checkpoint_every;
    let flush_every = args
        .flush_every
        .map(Duration::from_secs_f64)
        .unwrap_or(DEFAULT_FLUSH_EVERY);
    let name = match (&args.name, &resume) {
        (Some(n), _) => n.clone(),
        (None, Some(c)) => c.daemon.clone(),
        (None, None) => daemon_name_for_scene(&scene.name),
    };
    validate_daemon_name(&name).map_err(|e| bad_input(format!("--name: {e}")))?;
    let start_from = args.start_from.as_ref().map(read_settled).transpose()?;
    let force_dt = args.force_dt || resume.as_ref().is_some_and(|c| c.force_dt);

    let built = build(
        &scene,
        BuildOptions {
            force_dt,
            max_memory_bytes: args.max_memory.unwrap_or(DEFAULT_MAX_MEMORY_GIB) * GIB,
        },
    )
    .map_err(|e| bad_input(format!("scene: {e}")))?;
    let mut sim = built.simulation;
    let mut schedule = built.schedule;
    let mut timestep = built.timestep;
    if let Some(settled) = &start_from {
        let from = args
            .start_from
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        sim.restore(&settled.snapshot).map_err(|e| {
            bad_input(format!(
                "--start-from = {from}: {e} (made from scene \"{}\")",
                settled.scene
            ))
        })?;
        if let Some(s) = schedule.as_mut() {
            let v = s.shear_velocity;
            s.set_walls(sim.as_mut(), v).map_err(other)?;
            s.started_at = Some(sim.stats().time);
        }
        tracing::info!(
            "started from the settled state {from} at t = {:.4} s",
            sim.stats().time
        );
    }
    if let Some(c) = &resume {
        let from = args
            .resume
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        if let Some(ts) = resumed_timestep(c, built.timestep_model.as_ref(), &timestep)
            .map_err(|e| bad_input(format!("--resume = {from}: {e}")))?
        {
            sim.set_dt(ts.dt).map_err(other)?;
            timestep = ts;
        }
        sim.restore(&c.snapshot)
            .map_err(|e| bad_input(format!("--resume = {from}: snapshot: {e}")))?;
        if let (
            Some(s),
            Some(ScheduleState {
                shear_velocity,
                started_at,
            }),
        ) = (schedule.as_mut(), c.schedule)
        {
            s.shear_velocity = shear_velocity;
            s.started_at = started_at;
            if started_at.is_some() {
                s.set_walls(sim.as_mut(), shear_velocity).map_err(other)?;
            }
        }
        if c.threads != args.threads.map(|t| t as usize).unwrap_or_else(num_cpus) {
            tracing::warn!(
                "the checkpoint was written with {} threads: the continuation is bit for bit only with --threads {}",
                c.threads,
                c.threads
            );
        }
    }
    let stats = sim.stats();
    let dt = sim.dt();
    // Whole steps from the run's start time, so a resumed run ends where the uninterrupted one
    // would (the checkpoint keeps its end step unless --until changes it).
    let start_time = stats.time - stats.steps as f64 * dt;
    let end_step = match (&resume, args.until) {
        (Some(c), None) => c.end_step,
        (Some(c), Some(_)) => end_step(scene.time.until, c.snapshot.start_time, dt),
        (None, _) => end_step(scene.time.until, start_time, dt),
    };
    let state = sim.state();
    tracing::info!(
        "scene \"{}\": {} spheres ({} mobile), daemon name \"{name}\"{}",
        scene.name,
        state.len(),
        state.mobile_count(),
        if args.headless { " (headless)" } else { "" }
    );
    tracing::info!("{timestep}");
    for stage in sim.stages() {
        tracing::info!("stage: {stage}");
    }
    tracing::info!(
        "running to t = {} s ({} steps)",
        scene.time.until,
        end_step.saturating_sub(stats.steps)
    );
    if let Some(s) = schedule.as_ref().filter(|s| s.started_at.is_none()) {
        tracing::info!(
            "shear cell: walls at rest until the mean kinetic energy per grain is below {:.3e} J \
             (or t = {} s), then moving at ∓{:.4} m/s",
            s.settle_kinetic_energy,
            s.settle_max_time,
            0.5 * s.shear_velocity
        );
    }

    let services = !args.headless;
    if args.headless && resume.as_ref().is_some_and(|c| c.paused) {
        tracing::info!(
            "the checkpoint was taken while paused; a headless run has no control to resume it, so it continues at once"
        );
    }
    // The recording: a resumed run writes the next segment beside the first unless told.
    let segment = resume.as_ref().map(|c| c.segment + 1).unwrap_or(1);
    let record_path = match (
        &args.record,
        resume.as_ref().and_then(|c| c.recording.clone()),
    ) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(first)) => Some(segment_path(&first, segment)),
        (None, None) => None,
    };
    let recording = record_path.clone().map(|p| (p, segment));
    let average_auto = match args.average_from {
        Some(a) => a == AverageFrom::Auto,
        None => resume.as_ref().is_some_and(|c| c.average_auto),
    };
    let average_from = match (&resume, args.average_from) {
        (_, Some(AverageFrom::At(t))) => Some(t),
        (_, Some(AverageFrom::Auto)) => None,
        (Some(c), None) => c.average_from,
        (None, None) if args.fields_out.is_some() => Some(0.8 * scene.time.until),
        (None, None) => None,
    };
    let sample_every = args
        .sample_every
        .or(resume.as_ref().and_then(|c| c.sample_every));
    let batch_duration = args
        .batch_duration
        .or(resume.as_ref().and_then(|c| c.batch_duration));
    let until_error = match (&args.until_error, &resume) {
        (Some(g), _) => g.clone(),
        (None, Some(c)) => c.until_error.clone(),
        (None, None) => ErrorGoals::default(),
    };
    let needs_averages = services
        || record_path.is_some()
        || args.fields_out.is_some()
        || args.vtk_every.is_some()
        || !until_error.0.is_empty();
    let averages = if needs_averages {
        let walls_pending = schedule.as_ref().is_some_and(|s| s.started_at.is_none());
        let start = match average_from {
            Some(t) => t.max(stats.time),
            // Until the walls start nothing is averaged (restarted then).
            None if walls_pending => f64::MAX,
            None => stats.time,
        };
        let mut a = lsc_engine::analysis::all_fields_average(
            &scene,
            sim.as_ref(),
            start,
            sample_every,
            batch_duration,
        )
        .map_err(|e| {
            bad_input(format!(
                "--fields-out / --sample-every / --average-from: {e}"
            ))
        })?;
        // A resumed run continues its averages (unless --average-from moves the window).
        if let Some(state) = resume.as_ref().and_then(|c| c.averages.clone())
            && args.average_from.is_none()
        {
            a.restore(state).map_err(|e| {
                let from = args.resume.as_ref().map(|p| p.display().to_string());
                bad_input(format!("--resume = {}: {e}", from.unwrap_or_default()))
            })?;
        }
        Some(a)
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
    let checkpoint_every = checkpoint_every
        .or(resume.as_ref().map(|c| c.checkpoint_every))
        .unwrap_or(0.0);
    lsc_shared::limits::check_checkpoint_every(checkpoint_every, dt).map_err(|allowed| {
        bad_input(format!(
            "--checkpoint-every = {checkpoint_every}: {allowed}"
        ))
    })?;
    let mut rates = resume.as_ref().map(|c| c.rates).unwrap_or_default();
    if let Some(t) = args.record_fields_every {
        lsc_shared::limits::check_stream_rate(1.0 / t, false).map_err(|_| {
            bad_input(format!(
                "--record-fields-every = {t:?}: allowed {} to {} s",
                1.0 / lsc_shared::protocol::MAX_RATE_HZ,
                1.0 / lsc_shared::protocol::MIN_RATE_HZ
            ))
        })?;
        rates.record_fields_hz = 1.0 / t;
    }
    let vtk = match args.vtk_every.as_deref() {
        None => None,
        Some([seconds, dir]) => Some(vtk_output(seconds, dir, stats.time)?),
        Some(other) => {
            return Err(bad_input(format!(
                "--vtk-every = {}: allowed SECONDS DIR",
                other.join(" ")
            )));
        }
    };
    let file_mode = args.file_mode.unwrap_or(DEFAULT_FILE_MODE);
    let (inbox_tx, inbox_rx) = std::sync::mpsc::channel::<Inbox>();
    let runner = Runner {
        daemon: name.clone(),
        force_dt,
        sim,
        schedule,
        wall_spheres: built.wall_spheres,
        timestep,
        timestep_model: built.timestep_model,
        retime_at_start: start_from.is_some(),
        average_auto,
        until_error,
        end_step,
        averages,
        average_from,
        sample_every,
        batch_duration,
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
            recording: recording.clone(),
            file_mode,
        },
        linger: args.linger,
        // A headless run has no control to resume it: a checkpoint taken while paused continues.
        start_paused: args.paused || (resume.as_ref().is_some_and(|c| c.paused) && !args.headless),
        events_before: resume.as_ref().map(|c| c.events).unwrap_or(0),
        resumed_from_step: resume.as_ref().map(|_| stats.steps),
        // A tripped state (a side file) is no place to rewind to.
        last_good_checkpoint: args
            .resume
            .clone()
            .filter(|_| resume.as_ref().is_some_and(|c| c.halted_by.is_none())),
        scene: scene.clone(),
    };
    let record = record_path.map(|p| {
        (
            p,
            RecordingInfo {
                daemon: name.clone(),
                scene_name: scene.name.clone(),
                scene_toml: scene.to_toml(),
                segment,
                resumed_from_step: resume.as_ref().map(|_| stats.steps).unwrap_or(0),
            },
        )
    });
    let outcome = serve(
        runner,
        inbox_tx,
        ServeOptions {
            threads: args.threads.map(|t| t as usize),
            services,
            record,
            flush_every,
            file_mode,
        },
    )?;
    match &outcome.guard_trip {
        Some(trip) => Err(other(format!("run stopped: {trip}"))),
        None if !outcome.failed_writes.is_empty() => Err(other(format!(
            "the run ended, but what it was to write is incomplete: {}",
            outcome.failed_writes.join("; ")
        ))),
        None => Ok(outcome),
    }
}

/// The output of `--vtk-every SECONDS DIR` from simulated time `start_s`: SECONDS a time above
/// 0, DIR a directory that can be made and written in.
fn vtk_output(seconds: &str, dir: &str, start_s: f64) -> Result<VtkOutput, CommandError> {
    let every = seconds_above_zero(seconds)
        .map_err(|allowed| bad_input(format!("--vtk-every SECONDS = {seconds}: {allowed}")))?;
    VtkOutput::open(std::path::Path::new(dir), every, start_s)
        .map_err(|e| bad_input(format!("--vtk-every DIR = {dir}: {e}")))
}

/// Read the checkpoint of `--resume` ([`Checkpoint::read`]): an edited or damaged one (or one
/// of format 1, without checksum) is refused unless `accept_edited`, which logs what differs.
fn read_checkpoint(
    path: &std::path::Path,
    accept_edited: bool,
) -> Result<Checkpoint, CommandError> {
    let read = Checkpoint::read(path).map_err(|e| bad_input(format!("--resume = {e}")))?;
    if !read.edits.is_empty() {
        if !accept_edited {
            return Err(bad_input(format!(
                "--resume = {}: the checkpoint is not as lscd wrote it:\n  {}\nallowed: an intact checkpoint; resume it anyway with --accept-edited (every field is still checked)",
                path.display(),
                read.edits.join("\n  ")
            )));
        }
        for edit in &read.edits {
            tracing::warn!("--accept-edited: {}: {edit}", path.display());
        }
    }
    let c = read.checkpoint;
    if let Some(trip) = &c.halted_by {
        tracing::warn!(
            "{} was written while the stability guard had halted the run ({}); it continues from that state",
            path.display(),
            lsc_shared::format::clipped(trip)
        );
    }
    Ok(c)
}

/// The checks of a checkpoint that need its scene: the end time is the scene's, and the shear
/// schedule is there exactly when the scene has a cell.
fn check_checkpoint_against_scene(c: &Checkpoint, scene: &Scene) -> Result<(), String> {
    if c.until != scene.time.until {
        return Err(format!(
            "until = {:?} s: allowed the end time of its scene_toml, time.until = {:?} s",
            c.until, scene.time.until
        ));
    }
    match (&c.schedule, scene.cell.is_some()) {
        (Some(_), false) => {
            Err("schedule = {…}: allowed null (its scene_toml has no shear cell)".to_string())
        }
        (None, true) => Err(
            "schedule = null: allowed the shear schedule (its scene_toml has a shear cell)"
                .to_string(),
        ),
        _ => Ok(()),
    }
}

/// The time step a resumed run continues with: the checkpoint's, when the scene's is automatic
/// and the checkpoint's is the one the scene's model gives for its impact speed (the shear
/// phase's); `None` to keep the scene's own. Errors say why the checkpoint's step is refused.
fn resumed_timestep(
    checkpoint: &Checkpoint,
    model: Option<&lsc_engine::scene::TimeStepModel>,
    built: &lsc_engine::physics::TimeStepReport,
) -> Result<Option<lsc_engine::physics::TimeStepReport>, String> {
    let (Some(ts), Some(model)) = (checkpoint.timestep, model) else {
        return Ok(None);
    };
    if ts.dt == built.dt {
        return Ok(None);
    }
    let expected = model.automatic(ts.impact_speed);
    if expected.dt == ts.dt && ts.dt == checkpoint.snapshot.dt {
        Ok(Some(expected))
    } else {
        Err(format!(
            "time step {} s for impacts at {} m/s: allowed the scene's automatic step for that speed, {} s",
            ts.dt, ts.impact_speed, expected.dt
        ))
    }
}

fn num_cpus() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Start the log: `RUST_LOG`-style filter (default `info`), to standard error.
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    use std::io::IsTerminal;
    let colour = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(colour)
        .try_init();
}
