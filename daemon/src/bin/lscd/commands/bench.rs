//! `lscd bench`: engine throughput on the anchor scenes or a preset, or (`--daemon`) the cost
//! of the live services and the recording.

use super::{print_report, with_threads};
use lsc_daemon::args::{count_at_least_one, seconds_at_least_zero};
use lsc_daemon::bench::{self, overhead};
use lsc_daemon::error::CommandError;
use lsc_engine::scene::anchors;

/// Settling time of the scaling beds, s (short: the largest bed has 431 800 spheres).
const SCALING_SETTLE_TIME: f64 = 0.1;
/// Alternating pairs of runs of `lscd bench --daemon`.
const OVERHEAD_REPEATS: usize = 5;
/// Settling time of a preset before timing, s (the filling is inserted low, see
/// `bench::preset_bench_scene`).
const PRESET_SETTLE_TIME: f64 = 0.3;

/// Options of `lscd bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Mobile spheres (default 4318).
    #[arg(long, default_value_t = anchors::REFERENCE_SPHERES, value_parser = count_at_least_one::<usize>)]
    particles: usize,
    /// Measured steps (default 20000, as the anchor).
    #[arg(long, default_value_t = 20_000, value_parser = count_at_least_one::<u64>)]
    steps: u64,
    /// Benchmark a preset's cell instead (filled, settled, then sheared), e.g. paper-ar5-overlap.
    #[arg(long, conflicts_with = "rods")]
    preset: Option<String>,
    /// Benchmark the LAMMPS anchor's bed of 4318 AR-3 rods of 5 overlapping spheres.
    #[arg(long)]
    rods: bool,
    /// Simulated settling time before timing, s (default 0.5 for spheres and rods, 0.3 for presets).
    #[arg(long, allow_negative_numbers = true, value_parser = seconds_at_least_zero)]
    settle: Option<f64>,
    /// Also coarse-grain every field at the default sampling interval and report its share
    /// of the step time.
    #[arg(long)]
    fields: bool,
    /// Before timing, list the settled bed of spheres again in a random order (the figure must
    /// not depend on the order in which a scene lists its spheres).
    #[arg(long, conflicts_with_all = ["rods", "preset", "daemon"])]
    shuffled: bool,
    /// Turn the guard's energy balance off (guard.energy_creation = 0), to measure its cost
    /// against the same benchmark with it.
    #[arg(long, conflicts_with_all = ["daemon", "scaling"])]
    no_energy_balance: bool,
    /// Cost per sphere-step and bytes per sphere on beds of 4318, 43 180 and 431 800 spheres
    /// (settled --settle s, default 0.1; timed --steps × 4318 / N steps each).
    #[arg(long, conflicts_with_all = ["rods", "preset", "daemon", "fields", "shuffled"])]
    scaling: bool,
    /// Measure the cost of the live services and the recording instead: a preset's sheared
    /// cell (default demo) run alternately headless and as a daemon at the default rates,
    /// from the same settled state, five times each; prints the throughput and CPU ratios.
    #[arg(long, conflicts_with_all = ["rods", "fields"])]
    daemon: bool,
}

/// `lscd bench`.
pub fn bench(args: BenchArgs) -> Result<(), CommandError> {
    if args.daemon {
        let preset = args.preset.as_deref().unwrap_or("demo");
        let settle = args.settle.unwrap_or(PRESET_SETTLE_TIME);
        let report =
            overhead::daemon_overhead(preset, settle, args.steps, OVERHEAD_REPEATS, args.threads)?;
        return print_report(args.json, &report);
    }
    if args.scaling {
        let settle = args.settle.unwrap_or(SCALING_SETTLE_TIME);
        let report = with_threads(args.threads, || bench::run_scaling(settle, args.steps))?
            .map_err(|e| CommandError::bad_input(e.to_string()))?;
        return print_report(args.json, &report);
    }
    with_threads(args.threads, || bench_in_pool(&args))?
}

/// The throughput benchmark, inside the worker pool.
fn bench_in_pool(args: &BenchArgs) -> Result<(), CommandError> {
    let bad = |e: lsc_shared::scene::SceneError| CommandError::bad_input(e.to_string());
    let (mut scene, settle, until) = match (&args.preset, args.rods) {
        (Some(name), _) => {
            let scene = bench::preset_bench_scene(name).map_err(bad)?;
            let until = scene.time.until;
            (
                scene,
                args.settle.unwrap_or(PRESET_SETTLE_TIME),
                Some(until),
            )
        }
        (None, true) => (
            anchors::rods_scene().map_err(bad)?,
            args.settle
                .unwrap_or(lsc_engine::scene::anchors::BENCH_SETTLE_TIME),
            None,
        ),
        (None, false) => (
            anchors::bench_scene(args.particles),
            args.settle
                .unwrap_or(lsc_engine::scene::anchors::BENCH_SETTLE_TIME),
            None,
        ),
    };
    if args.no_energy_balance {
        scene.guard.energy_creation = 0.0;
    }
    lsc_shared::note!(
        "lscd bench: scene \"{}\": settling for {settle} s, then timing {} steps on {} threads",
        scene.name,
        args.steps,
        rayon::current_num_threads()
    );
    let report = bench::run_scene_bench(
        &scene,
        settle,
        args.steps,
        until,
        args.fields,
        args.shuffled,
    )
    .map_err(bad)?;
    print_report(args.json, &report)
}
