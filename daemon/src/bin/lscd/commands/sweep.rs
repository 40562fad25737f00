//! `lscd sweep`: a set of runs into one directory, K at a time here or as a Slurm job array;
//! an interrupted sweep carries on where it stopped (see `lsc_daemon::sweep`).

use lsc_daemon::args::{count_at_least_one, seconds_above_zero};
use lsc_daemon::error::CommandError;
use lsc_daemon::sweep::local::LocalOptions;
use lsc_daemon::sweep::slurm::{self, SlurmOptions};
use lsc_daemon::sweep::{DEFAULT_CHECKPOINT_EVERY, Sweep, SweepRequest};
use std::path::PathBuf;
use std::time::Duration;

/// Options of `lscd sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Presets (`study-ar5-overlap`), scene files (`*.toml`), or with --ar and --layout preset
    /// families (`study`, `paper`) expanded to FAMILY-arAR-LAYOUT. None: carry on with the
    /// sweep already in --out.
    runs: Vec<String>,
    /// Aspect ratios to expand the families over, e.g. `1,2,3,5`.
    #[arg(long, value_delimiter = ',', value_parser = aspect_ratio)]
    ar: Vec<f64>,
    /// Subsphere layouts to expand the families over: `overlap`, `touching` (comma separated).
    #[arg(long, value_delimiter = ',')]
    layout: Vec<String>,
    /// Independent fillings of every run: replica k has the scene's seed + k and is named
    /// `NAME-s<seed>` (the report takes its errors from the scatter between replicas).
    #[arg(long, value_parser = count_at_least_one::<usize>)]
    replicas: Option<usize>,
    /// Seeds of the replicas (comma separated, distinct), named `NAME-s<seed>`: instead of
    /// --replicas, or as many as it says.
    #[arg(long, value_delimiter = ',')]
    seeds: Vec<u64>,
    /// The sweep directory (results of every run; created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Runs at a time on this machine.
    #[arg(long, default_value_t = 1, value_parser = count_at_least_one::<usize>)]
    jobs: usize,
    /// Worker threads per run (default: the cores divided among the jobs).
    #[arg(long, value_parser = count_at_least_one::<usize>)]
    threads: Option<usize>,
    /// Simulated seconds between the runs' checkpoints (what an interruption can cost).
    #[arg(long, default_value_t = DEFAULT_CHECKPOINT_EVERY, value_parser = seconds_above_zero)]
    checkpoint_every: f64,
    /// Wall seconds between progress reports.
    #[arg(long, default_value_t = 30.0, value_parser = seconds_above_zero)]
    progress_every: f64,
    /// Start runs that failed before again (default: report and skip them).
    #[arg(long)]
    retry_failed: bool,
    /// Print where each run of the sweep in --out stands, and exit.
    #[arg(long, conflicts_with_all = ["slurm", "task"])]
    status: bool,
    /// Write a Slurm job-array script `<out>/sweep.sbatch` (one task per run) instead of
    /// running here.
    #[arg(long)]
    slurm: bool,
    /// Slurm partition of the job array.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// Slurm time limit per task, e.g. `12:00:00`.
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// CPUs per Slurm task (the run's threads).
    #[arg(long, requires = "slurm", default_value_t = 2, value_parser = count_at_least_one::<usize>)]
    cpus: usize,
    /// Submit the script with sbatch.
    #[arg(long, requires = "slurm")]
    submit: bool,
    /// Carry out only run K of the sweep (0-based; what a Slurm array task does).
    #[arg(long, conflicts_with = "slurm")]
    task: Option<usize>,
    /// Extra arguments of every run's first attempt, after `--` (e.g. `-- --average-from auto`);
    /// checked with `lscd run`'s parser before any run starts. What the sweep sets itself
    /// (--scene, --name, --resume, --record, --checkpoint, --fields-out, --final-state,
    /// --settled-state, --threads, --checkpoint-every; --linger, --paused, --dump-scene) is
    /// refused.
    #[arg(last = true)]
    run_args: Vec<String>,
}

fn aspect_ratio(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 1.0 => Ok(v),
        _ => Err("allowed aspect ratios >= 1 (e.g. 1,2,3,5)".into()),
    }
}

/// `lscd sweep`.
pub fn sweep(args: SweepArgs) -> Result<(), CommandError> {
    let request = SweepRequest {
        runs: args.runs,
        aspect_ratios: args.ar,
        layouts: args.layout,
        run_args: args.run_args,
        checkpoint_every: args.checkpoint_every,
        replicas: args.replicas,
        seeds: args.seeds,
    };
    if args.status {
        return super::print_text(&Sweep::open(&args.out)?.status_table());
    }
    let sweep = Sweep::prepare(&args.out, &request)?;
    let lscd = std::env::current_exe()
        .map_err(|e| CommandError::failed(format!("cannot find the lscd executable: {e}")))?;
    if args.slurm {
        let options = SlurmOptions {
            partition: args.partition,
            time: args.time,
            cpus: args.cpus,
        };
        let script = sweep.write_slurm_script(&options, &lscd)?;
        super::print_text(&format!(
            "{} runs as a Slurm job array: {}\n",
            sweep.manifest.runs.len(),
            script.display()
        ))?;
        if args.submit {
            let job = slurm::submit(&script)?;
            super::print_text(&format!(
                "submitted job array {job}; follow it with `squeue -j {job}` and `lscd sweep --out {} --status`\n",
                args.out.display()
            ))?;
        } else {
            super::print_text(&format!("submit it with `sbatch {}`\n", script.display()))?;
        }
        return Ok(());
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let options = LocalOptions {
        jobs: args.jobs,
        threads: args.threads.unwrap_or((cores / args.jobs).max(1)),
        progress_every: Duration::from_secs_f64(args.progress_every),
        retry_failed: args.retry_failed,
        lscd,
    };
    let selection = match args.task {
        Some(k) if k >= sweep.manifest.runs.len() => {
            return Err(CommandError::bad_input(format!(
                "--task = {k}: allowed 0 to {} (the sweep has {} runs)",
                sweep.manifest.runs.len().saturating_sub(1),
                sweep.manifest.runs.len()
            )));
        }
        Some(k) => Some(vec![k]),
        None => None,
    };
    let outcome = sweep.run_here(&options, selection.as_deref())?;
    if outcome.failed > 0 {
        return Err(CommandError::failed(format!(
            "{} runs failed (see failed.json and run.log in their directories)",
            outcome.failed
        )));
    }
    if outcome.interrupted > 0 {
        return Err(CommandError::failed(format!(
            "interrupted with {} runs unfinished; run the same command again to carry on",
            outcome.interrupted
        )));
    }
    Ok(())
}
