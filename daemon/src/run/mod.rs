//! `lscd run`: read the scene (or a checkpoint), build the engine, and run it as a daemon (live
//! services, control, recording, checkpoints) or headless.
//!
//! The arguments are checked once, at the edge, and flow one way: the command line (clap's
//! value parsers, `crate::args`) → the scene and its engine (`engine`, with `resume` for
//! `--resume`) → the run's settings checked against `lsc_shared::limits` (`settings`) → the
//! service ([`crate::service::serve`]). This is the command, not the service: the flags, their
//! defaults and their messages live here; `service` takes the settings already checked.

mod engine;
mod resume;
mod settings;

use crate::args::{
    AverageFrom, ErrorGoals, average_from, count_at_least_one, end_time, error_goals, file_mode,
    flush_interval, gib_above_zero, record_interval, seconds_above_zero, seconds_at_least_zero,
};
use crate::error::CommandError;
use crate::service::{RunOutcome, serve};
use lsc_engine::scene::presets;
use lsc_shared::protocol::{daemon_name_for_scene, validate_daemon_name};
use lsc_shared::scene::Scene;
use resume::Resume;
use settings::Launch;
use std::path::PathBuf;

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
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = record_interval)]
    pub record_fields_every: Option<f64>,
    /// Flush the recording every this many wall seconds (the most a SIGKILL can lose; default 1).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = flush_interval)]
    pub flush_every: Option<f64>,
    /// Simulated end time, s (overrides the scene's time.until; at most 1e6).
    #[arg(long, allow_negative_numbers = true, value_parser = end_time)]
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
    /// correlation time of the averages): at least one sampling interval (--sample-every time
    /// steps), at most 1e6 s.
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

/// `lscd run`; returns how the run ended (a guard trip is an error, exit status 1).
pub fn run(args: RunArgs) -> Result<RunOutcome, CommandError> {
    let resume = args
        .resume
        .as_deref()
        .map(|p| Resume::read(p, args.accept_edited, args.record.is_some()))
        .transpose()?;
    let checkpoint = resume.as_ref().map(|r| &r.checkpoint);
    let mut scene = match &resume {
        Some(r) => r.scene()?,
        None => load_scene(args.scene.as_ref(), args.preset.as_deref())?,
    };
    if let Some(t) = args.until {
        scene.time.until = t;
    }
    if args.dump_scene {
        lsc_shared::console::print_out(&scene.to_toml()).map_err(CommandError::failed)?;
        return Ok(RunOutcome::default());
    }
    let name = daemon_name(&args, checkpoint, &scene)?;
    let mut engine = engine::build_engine(&args, &scene, checkpoint)?;
    if let Some(r) = &resume {
        let threads = args.threads.map(|t| t as usize).unwrap_or_else(num_cpus);
        r.restore(&mut engine, threads)?;
    }
    let end_step = engine.end_step(&scene, args.until, checkpoint);
    engine.log_plan(&scene, &name, end_step, args.headless);
    let service = Launch {
        args: &args,
        resume: resume.as_ref(),
        scene,
        name,
        engine,
        end_step,
    }
    .service()?;
    let outcome = serve(service.runner, service.inbox, service.options)?;
    match &outcome.guard_trip {
        Some(trip) => Err(other(format!("run stopped: {trip}"))),
        None if !outcome.failed_writes.is_empty() => Err(other(format!(
            "the run ended, but what it was to write is incomplete: {}",
            outcome.failed_writes.join("; ")
        ))),
        None => Ok(outcome),
    }
}

/// The daemon name: `--name`, else the checkpoint's, else one made from the scene's name.
fn daemon_name(
    args: &RunArgs,
    resume: Option<&crate::service::Checkpoint>,
    scene: &Scene,
) -> Result<String, CommandError> {
    let name = match (&args.name, resume) {
        (Some(n), _) => n.clone(),
        (None, Some(c)) => c.daemon.clone(),
        (None, None) => daemon_name_for_scene(&scene.name),
    };
    validate_daemon_name(&name).map_err(|e| bad_input(format!("--name: {e}")))?;
    Ok(name)
}

fn num_cpus() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Start the log: `RUST_LOG`-style filter (default `info`), to standard error. A log that cannot
/// be written (stderr on a full disk) loses its lines, never the run: the subscriber's own
/// report of a failed write is off, as it is an `eprintln!`, which panics on that same stderr.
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
        .log_internal_errors(false)
        .try_init();
}
