//! `lscd`: the LSC simulation daemon and its tools (run, verify, bench, shapes).
//!
//! Exit status: 0 ok; 2 bad input (the message names the field, the value and what is allowed);
//! 1 anything else (including a run stopped by the stability guard).

// Axis loops (`for a in 0..3`) index several 3-vectors at once; iterator forms read worse.
#![allow(clippy::needless_range_loop)]

use clap::{Parser, Subcommand};
use lsc_daemon::run::format_duration;
use lsc_daemon::scene::presets;
use lsc_daemon::{bench, shape, verify};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "lscd",
    version,
    about = "LSC simulation daemon: DEM of elongated grains in a linear split-bottom shear cell"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene as a daemon (live services, control, optional recording), or --headless.
    Run(Box<lsc_daemon::launch::RunArgs>),
    /// Run the built-in verification cases against analytic results.
    Verify {
        /// Print the cases as a JSON list (or the chosen report as JSON).
        #[arg(long)]
        json: bool,
        /// Run the stiff and extreme cases instead: one row per case, passed, refused, caught or
        /// pending, with the reason.
        #[arg(long, conflicts_with = "work_precision")]
        stability: bool,
        /// Report error against run time over a sweep of time steps instead, with the observed
        /// orders of convergence.
        #[arg(long)]
        work_precision: bool,
        /// With --work-precision: also draw error against wall-clock time (log–log) to this SVG;
        /// with --statistics: the standard errors against averaging time.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Report how the standard error of the headline averages falls with averaging time in a
        /// sheared cell (default: the demo preset; a few minutes), against 1/√t.
        #[arg(long, conflicts_with_all = ["stability", "work_precision"])]
        statistics: bool,
        /// With --statistics: the preset to shear.
        #[arg(long, requires = "statistics", default_value = "demo")]
        preset: String,
        /// With --statistics: seconds of averaging.
        #[arg(long, requires = "statistics", default_value_t = 3.0)]
        averaging: f64,
    },
    /// Measure throughput on a settled bed of spheres (the LIGGGHTS anchor scene).
    Bench {
        /// Print the figures as JSON.
        #[arg(long)]
        json: bool,
        /// Worker threads (default: all cores).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
        threads: Option<u32>,
        /// Mobile spheres (default 4318).
        #[arg(long, default_value_t = bench::REFERENCE_SPHERES)]
        particles: usize,
        /// Measured steps (default 20000, as the anchor).
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// Benchmark a preset's cell instead (filled, settled, then sheared), e.g. paper-ar5-overlap.
        #[arg(long, conflicts_with = "rods")]
        preset: Option<String>,
        /// Benchmark the LAMMPS anchor's bed of 4318 AR-3 rods of 5 overlapping spheres.
        #[arg(long)]
        rods: bool,
        /// Simulated settling time before timing, s (default 0.5 for spheres and rods, 0.3 for presets).
        #[arg(long, allow_negative_numbers = true)]
        settle: Option<f64>,
        /// Also coarse-grain every field at the default sampling interval and report its share
        /// of the step time.
        #[arg(long)]
        fields: bool,
        /// Measure the cost of the live services and the recording instead: a preset's sheared
        /// cell (default demo) run alternately headless and as a daemon at the default rates,
        /// from the same settled state, five times each; prints the throughput and CPU ratios.
        #[arg(long, conflicts_with_all = ["rods", "fields"])]
        daemon: bool,
    },
    /// List the presets compiled into the binary.
    Presets {
        /// Print as JSON.
        #[arg(long)]
        json: bool,
    },
    /// List the multisphere shapes of the paper.
    Shapes {
        /// Print as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// A failure with its exit status.
struct Failure {
    code: u8,
    message: String,
}

fn bad_input(message: impl Into<String>) -> Failure {
    Failure {
        code: 2,
        message: message.into(),
    }
}

fn other(message: impl Into<String>) -> Failure {
    Failure {
        code: 1,
        message: message.into(),
    }
}

/// Run `f` inside a rayon pool of `threads` workers (default: one per core). Running the time
/// loop on a pool thread lets parallel passes start without waking the caller each time.
fn with_threads<R: Send>(threads: Option<u32>, f: impl FnOnce() -> R + Send) -> Result<R, Failure> {
    let pool = lsc_daemon::run::thread_pool(threads.map(|t| t as usize)).map_err(other)?;
    Ok(pool.install(f))
}

fn cmd_statistics(
    json: bool,
    preset: &str,
    averaging: f64,
    svg: Option<PathBuf>,
) -> Result<(), Failure> {
    if !(averaging.is_finite() && averaging > 0.0) {
        return Err(bad_input(format!(
            "--averaging = {averaging}: allowed a finite number of seconds > 0"
        )));
    }
    let scene = presets::preset(preset)
        .map_err(|known| {
            bad_input(format!(
                "--preset = {preset}: allowed one of {}",
                known.join(", ")
            ))
        })?
        .scene;
    if scene.cell.is_none() {
        return Err(bad_input(format!(
            "--preset = {preset}: allowed a preset with a shear cell"
        )));
    }
    let settings = lsc_daemon::statistics::StatisticsSettings {
        scene,
        warm_up: 1.0,
        averaging,
        batch_duration: 0.25,
        sample_every_steps: 100,
        report_every: 0.25,
    };
    let report =
        with_threads(None, || lsc_daemon::statistics::run_statistics(&settings))?.map_err(other)?;
    if json {
        print_json(&report)?;
    } else {
        print!("{}", lsc_daemon::statistics::format_statistics(&report));
    }
    if let Some(path) = svg {
        let text = lsc_daemon::statistics::plot_statistics_svg(&report).map_err(other)?;
        std::fs::write(&path, text)
            .map_err(|e| other(format!("cannot write {}: {e}", path.display())))?;
        eprintln!("lscd: plot written to {}", path.display());
    }
    Ok(())
}

fn cmd_verify(
    json: bool,
    stability: bool,
    work_precision: bool,
    svg: Option<PathBuf>,
) -> Result<(), Failure> {
    if stability {
        let report = lsc_daemon::stability::run_matrix();
        if json {
            print_json(&report)?;
        } else {
            print!("{}", lsc_daemon::stability::format_matrix(&report));
        }
        return if report.all_as_expected() {
            Ok(())
        } else {
            Err(other("a stability case did not have its expected outcome"))
        };
    }
    if work_precision {
        use lsc_daemon::precision;
        let report = precision::run_work_precision(&precision::WorkPrecisionSettings::default());
        if json {
            print_json(&report)?;
        } else {
            print!("{}", precision::format_work_precision(&report));
        }
        if let Some(path) = svg {
            let text = precision::plot_svg(&report).map_err(other)?;
            std::fs::write(&path, text)
                .map_err(|e| other(format!("--svg = {}: cannot write it: {e}", path.display())))?;
            eprintln!("lscd: plot written to {}", path.display());
        }
        return Ok(());
    }
    let report = verify::run_all();
    if json {
        print_json(&report.cases)?;
    } else {
        print!("{}", verify::format_report(&report));
    }
    if report.all_passed() {
        Ok(())
    } else {
        Err(other("verification failed"))
    }
}

/// What `lscd bench` measures.
enum BenchTarget {
    Spheres(usize),
    Rods,
    Preset(String),
}

fn cmd_bench(
    json: bool,
    threads: Option<u32>,
    target: BenchTarget,
    steps: u64,
    settle: Option<f64>,
    fields: bool,
) -> Result<(), Failure> {
    if let BenchTarget::Spheres(0) = target {
        return Err(bad_input("--particles = 0: allowed an integer >= 1"));
    }
    if steps == 0 {
        return Err(bad_input("--steps = 0: allowed an integer >= 1"));
    }
    if let Some(t) = settle
        && !(t.is_finite() && t >= 0.0)
    {
        return Err(bad_input(format!(
            "--settle = {t}: allowed a finite number of seconds >= 0"
        )));
    }
    with_threads(threads, || {
        bench_in_pool(json, target, steps, settle, fields)
    })?
}

fn bench_in_pool(
    json: bool,
    target: BenchTarget,
    steps: u64,
    settle: Option<f64>,
    fields: bool,
) -> Result<(), Failure> {
    let (scene, settle, until) = match &target {
        BenchTarget::Spheres(n) => (
            bench::bench_scene(*n),
            settle.unwrap_or(bench::SETTLE_TIME),
            None,
        ),
        BenchTarget::Rods => (
            bench::rods_scene().map_err(|e| bad_input(e.to_string()))?,
            settle.unwrap_or(bench::SETTLE_TIME),
            None,
        ),
        BenchTarget::Preset(name) => {
            let scene = bench::preset_bench_scene(name).map_err(|e| bad_input(e.to_string()))?;
            let until = scene.time.until;
            (scene, settle.unwrap_or(0.3), Some(until))
        }
    };
    eprintln!(
        "lscd bench: scene \"{}\": settling for {settle} s, then timing {steps} steps on {} threads",
        scene.name,
        rayon::current_num_threads()
    );
    let r = bench::run_scene_bench(&scene, settle, steps, until, fields)
        .map_err(|e| bad_input(e.to_string()))?;
    if json {
        print_json(&r)?;
    } else {
        println!(
            "spheres {}  bodies {}  threads {}  steps {}  dt {:.3e} s  wall {:.3} s\n\
             sphere-steps/s {:.4e} (median of {} segments, range {:.3e} .. {:.3e})",
            r.particles,
            r.bodies,
            r.threads,
            r.steps,
            r.dt,
            r.wall_seconds,
            r.particle_steps_per_second,
            bench::SEGMENTS,
            r.particle_steps_per_second_range[0],
            r.particle_steps_per_second_range[1],
        );
        if let Some(b) = r.body_steps_per_second {
            println!("body-steps/s {b:.4e}");
        }
        if let Some(a) = r.analysis_fraction {
            println!(
                "coarse-graining every field every 200 steps: {:.1} % of the step time",
                100.0 * a
            );
        }
        if let Some(w) = r.projected_wall_seconds {
            println!(
                "projected wall time of the whole run ({} s simulated): {}",
                until.unwrap_or(0.0),
                format_duration(w)
            );
        }
        println!(
            "contacts/sphere {:.3}  neighbour rebuilds {}  bytes/sphere {:.0}  (settling took {:.1} s)",
            r.contacts_per_particle,
            r.neighbour_rebuilds,
            r.bytes_per_sphere,
            r.settle_wall_seconds
        );
    }
    Ok(())
}

fn cmd_presets(json: bool) -> Result<(), Failure> {
    let rows: Vec<serde_json::Value> = presets::presets()
        .into_iter()
        .map(|p| {
            let summary = presets::summarize(&p.scene);
            serde_json::json!({
                "name": p.name,
                "description": p.description,
                "grains": summary.grains,
                "spheres": summary.spheres,
                "wall_spheres": summary.wall_spheres,
                "dt": summary.dt,
                "until": p.scene.time.until,
                "estimated_wall_seconds": summary.estimated_wall_seconds,
            })
        })
        .collect();
    if json {
        print_json(&rows)?;
    } else {
        println!(
            "{:<22} {:>6} {:>8} {:>7} {:>11} {:>8} {:>12}  description",
            "preset", "grains", "spheres", "walls", "dt (s)", "until", "est. wall"
        );
        for r in &rows {
            println!(
                "{:<22} {:>6} {:>8} {:>7} {:>11.3e} {:>8} {:>12}  {}",
                r["name"].as_str().unwrap_or(""),
                r["grains"].as_u64().unwrap_or(0),
                r["spheres"].as_u64().unwrap_or(0),
                r["wall_spheres"].as_u64().unwrap_or(0),
                r["dt"].as_f64().unwrap_or(0.0),
                r["until"].as_f64().unwrap_or(0.0),
                format_duration(r["estimated_wall_seconds"].as_f64().unwrap_or(f64::NAN)),
                r["description"].as_str().unwrap_or("")
            );
        }
        println!(
            "\nestimated wall time = mobile spheres x steps / {:.2e} sphere-steps/s (lscd bench --preset paper-ar5-overlap \
             on this machine, 2 threads)",
            presets::ESTIMATED_SPHERE_STEPS_PER_SECOND
        );
    }
    Ok(())
}

fn cmd_shapes(json: bool) -> Result<(), Failure> {
    let shapes: Vec<shape::ShapeTemplate> = shape::paper_shapes()
        .into_iter()
        .map(|s| shape::ShapeTemplate::new(s, shape::PAPER_EQUIVALENT_DIAMETER))
        .collect::<Result<_, _>>()
        .map_err(|e| other(e.to_string()))?;
    if json {
        let rows: Vec<serde_json::Value> = shapes
            .iter()
            .map(|s| {
                serde_json::json!({
                    "aspect_ratio": s.aspect_ratio,
                    "layout": s.layout,
                    "subspheres": s.subspheres,
                    "subsphere_diameter": s.subsphere_diameter,
                    "spacing": s.spacing,
                    "length": s.length,
                    "volume": s.volume,
                    "principal_moments": s.principal_moments(lsc_shared::scene::Material::default().density),
                })
            })
            .collect();
        print_json(&rows)?;
    } else {
        println!(
            "{:>5} {:>12} {:>4} {:>14} {:>12} {:>11} {:>13}  principal moments (kg m², ρ = 850 kg/m³)",
            "AR", "layout", "n", "d_sub (m)", "spacing (m)", "length (m)", "volume (m³)"
        );
        for s in &shapes {
            let i = s.principal_moments(lsc_shared::scene::Material::default().density);
            println!(
                "{:>5} {:>12} {:>4} {:>14.6e} {:>12.6e} {:>11.6e} {:>13.6e}  [{:.4e}, {:.4e}, {:.4e}]",
                s.aspect_ratio,
                s.layout.as_str(),
                s.subspheres,
                s.subsphere_diameter,
                s.spacing,
                s.length,
                s.volume,
                i[0],
                i[1],
                i[2]
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // iceoryx2's own log: errors only (it warns that no config file exists, which is fine).
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let result = match cli.command {
        Command::Run(args) => {
            lsc_daemon::launch::init_logging();
            lsc_daemon::launch::run(*args)
                .map(|_| ())
                .map_err(|e| Failure {
                    code: e.code,
                    message: e.message,
                })
        }
        Command::Verify {
            json,
            stability,
            work_precision,
            svg,
            statistics,
            preset,
            averaging,
        } => {
            if statistics {
                cmd_statistics(json, &preset, averaging, svg)
            } else if svg.is_some() && !work_precision {
                Err(bad_input(
                    "--svg: allowed only with --work-precision or --statistics",
                ))
            } else {
                cmd_verify(json, stability, work_precision, svg)
            }
        }
        Command::Bench {
            json,
            threads,
            particles,
            steps,
            preset,
            rods,
            settle,
            fields,
            daemon,
        } => {
            if daemon {
                return exit_code(cmd_bench_daemon(json, threads, preset, steps, settle));
            }
            let target = match (preset, rods) {
                (Some(p), _) => BenchTarget::Preset(p),
                (None, true) => BenchTarget::Rods,
                (None, false) => BenchTarget::Spheres(particles),
            };
            cmd_bench(json, threads, target, steps, settle, fields)
        }
        Command::Presets { json } => cmd_presets(json),
        Command::Shapes { json } => cmd_shapes(json),
    };
    exit_code(result)
}

/// Print `value` as pretty JSON on standard output.
fn print_json(value: &impl serde::Serialize) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(|e| other(e.to_string()))?;
    println!("{text}");
    Ok(())
}

/// Print a failure and turn it into the exit status.
fn exit_code(result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("lscd: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// Alternating pairs of runs of `lscd bench --daemon`.
const REPEATS: usize = 5;

/// `lscd bench --daemon`.
fn cmd_bench_daemon(
    json: bool,
    threads: Option<u32>,
    preset: Option<String>,
    steps: u64,
    settle: Option<f64>,
) -> Result<(), Failure> {
    if steps == 0 {
        return Err(bad_input("--steps = 0: allowed an integer >= 1"));
    }
    let settle = settle.unwrap_or(0.3);
    if !(settle.is_finite() && settle >= 0.0) {
        return Err(bad_input(format!(
            "--settle = {settle}: allowed a finite number of seconds >= 0"
        )));
    }
    let preset = preset.unwrap_or_else(|| "demo".to_string());
    let r = lsc_daemon::overhead::daemon_overhead(&preset, settle, steps, REPEATS, threads)
        .map_err(|e| Failure {
            code: e.code,
            message: e.message,
        })?;
    if json {
        print_json(&r)?;
    } else {
        println!(
            "preset {} · {} steps per run · {} threads · {REPEATS} runs each, alternating",
            r.preset, r.steps, r.threads
        );
        println!(
            "headless (same averages):          {:>9.0} steps/s (runs: {:?})",
            r.headless_steps_per_second,
            r.headless_rates
                .iter()
                .map(|v| v.round())
                .collect::<Vec<_>>()
        );
        println!(
            "daemon (services + MCAP recording): {:>9.0} steps/s (runs: {:?})",
            r.daemon_steps_per_second,
            r.daemon_rates.iter().map(|v| v.round()).collect::<Vec<_>>()
        );
        println!(
            "throughput ratio {:.3} (target >= 0.97) · CPU per step ratio {:.3} (headless / daemon; \
             less sensitive to other load) · recording {:.1} KiB",
            r.throughput_ratio,
            r.cpu_ratio,
            r.recording_bytes as f64 / 1024.0
        );
    }
    Ok(())
}
