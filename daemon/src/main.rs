//! `lscd`: the LSC simulation daemon and its tools (run, verify, bench, shapes).
//!
//! Exit status: 0 ok; 2 bad input (the message names the field, the value and what is allowed);
//! 1 anything else (including a run stopped by the stability guard).

// Axis loops (`for a in 0..3`) index several 3-vectors at once; iterator forms read worse.
#![allow(clippy::needless_range_loop)]

use clap::{Parser, Subcommand};
use lsc_daemon::run::{FinalState, format_duration, progress_line, run_until};
use lsc_daemon::scene::{BuildOptions, build};
use lsc_daemon::{bench, shape, verify};
use lsc_shared::scene::Scene;
use std::path::PathBuf;
use std::process::ExitCode;

/// The scene run when none is given (also in the repository as daemon/scenes/example.toml).
const DEFAULT_SCENE: &str = include_str!("../scenes/example.toml");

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
    /// Run a scene headless to its end time (default: the embedded example scene).
    Run {
        /// Scene file (TOML, SI units; see README).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Simulated end time, s (overrides the scene's time.until).
        #[arg(long, allow_negative_numbers = true)]
        until: Option<f64>,
        /// Worker threads of the force computation (default: all cores).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
        threads: Option<u32>,
        /// Write positions, velocities and run statistics here when the run ends (JSON).
        #[arg(long)]
        final_state: Option<PathBuf>,
        /// Accept a user time step above the stability limit.
        #[arg(long)]
        force_dt: bool,
        /// Print the scene as TOML and exit.
        #[arg(long)]
        dump_scene: bool,
    },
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
        /// With --work-precision: also draw error against wall-clock time (log–log) to this SVG.
        #[arg(long, value_name = "FILE", requires = "work_precision")]
        svg: Option<PathBuf>,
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
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t as usize);
    }
    let pool = builder
        .build()
        .map_err(|e| other(format!("cannot start the worker threads: {e}")))?;
    Ok(pool.install(f))
}

fn load_scene(path: Option<&PathBuf>) -> Result<Scene, Failure> {
    match path {
        None => Scene::from_toml(DEFAULT_SCENE).map_err(|e| other(format!("embedded scene: {e}"))),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                bad_input(format!("--scene = {}: cannot read it: {e}", p.display()))
            })?;
            Scene::from_toml(&text).map_err(|e| bad_input(format!("scene {}: {e}", p.display())))
        }
    }
}

fn write_json(path: &PathBuf, value: &impl serde::Serialize) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| other(format!("cannot encode JSON: {e}")))?;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text + "\n")
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| other(format!("cannot write {}: {e}", path.display())))
}

fn cmd_run(
    scene_path: Option<PathBuf>,
    until: Option<f64>,
    threads: Option<u32>,
    final_state: Option<PathBuf>,
    force_dt: bool,
    dump_scene: bool,
) -> Result<(), Failure> {
    let mut scene = load_scene(scene_path.as_ref())?;
    if let Some(t) = until {
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad_input(format!(
                "--until = {t}: allowed a finite number of seconds >= 0"
            )));
        }
        scene.time.until = t;
    }
    if dump_scene {
        print!("{}", scene.to_toml());
        return Ok(());
    }
    with_threads(threads, || {
        run_scene(&scene, final_state.as_ref(), force_dt)
    })?
}

fn run_scene(scene: &Scene, final_state: Option<&PathBuf>, force_dt: bool) -> Result<(), Failure> {
    let built =
        build(scene, BuildOptions { force_dt }).map_err(|e| bad_input(format!("scene: {e}")))?;
    let mut sim = built.simulation;
    let state = sim.state();
    eprintln!(
        "lscd: scene \"{}\": {} spheres ({} mobile), {} threads",
        scene.name,
        state.len(),
        state.mobile_count(),
        rayon::current_num_threads()
    );
    eprintln!("lscd: {}", built.timestep);
    for stage in sim.stages() {
        eprintln!("lscd: stage: {stage}");
    }
    let until = scene.time.until;
    let steps_needed = ((until - sim.stats().time) / sim.dt()).max(0.0).ceil();
    eprintln!("lscd: running to t = {until} s ({steps_needed} steps)");
    let (steps0, time0) = (sim.stats().steps, sim.stats().time);
    let report = run_until(sim.as_mut(), until, 2.0, &mut |stats, wall| {
        eprintln!("lscd: {}", progress_line(stats, wall, steps0, time0, until));
    });
    let stats = sim.stats();
    eprintln!(
        "lscd: done: t = {:.6} s, {} steps in {} ({:.0} steps/s), {} neighbour builds",
        report.time,
        report.steps,
        format_duration(report.wall_seconds),
        report.steps as f64 / report.wall_seconds.max(1e-9),
        stats.neighbour_builds
    );
    if let Some(path) = final_state {
        write_json(
            path,
            &FinalState::new(sim.as_ref(), &report, built.timestep),
        )?;
        eprintln!("lscd: final state written to {}", path.display());
    }
    match report.stopped_by_guard {
        Some(trip) => Err(other(format!("run stopped: {trip}"))),
        None => Ok(()),
    }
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
            println!(
                "{}",
                serde_json::to_string_pretty(&report).map_err(|e| other(e.to_string()))?
            );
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
            println!(
                "{}",
                serde_json::to_string_pretty(&report).map_err(|e| other(e.to_string()))?
            );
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
        println!(
            "{}",
            serde_json::to_string_pretty(&report.cases).map_err(|e| other(e.to_string()))?
        );
    } else {
        print!("{}", verify::format_report(&report));
    }
    if report.all_passed() {
        Ok(())
    } else {
        Err(other("verification failed"))
    }
}

fn cmd_bench(
    json: bool,
    threads: Option<u32>,
    particles: usize,
    steps: u64,
) -> Result<(), Failure> {
    if particles == 0 {
        return Err(bad_input("--particles = 0: allowed an integer >= 1"));
    }
    with_threads(threads, || bench_in_pool(json, particles, steps))?
}

fn bench_in_pool(json: bool, particles: usize, steps: u64) -> Result<(), Failure> {
    eprintln!(
        "lscd bench: settling {particles} spheres for {} s, then timing {steps} steps at dt = {} s on {} threads",
        bench::SETTLE_TIME,
        bench::BENCH_DT,
        rayon::current_num_threads()
    );
    let r = bench::run_bench(particles, steps).map_err(|e| bad_input(e.to_string()))?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&r).map_err(|e| other(e.to_string()))?
        );
    } else {
        println!(
            "particles {}  threads {}  steps {}  wall {:.3} s\nparticle-steps/s {:.4e} (median of {} segments, \
             range {:.3e} .. {:.3e})  contacts/particle {:.3}  neighbour rebuilds {}  bytes/sphere {:.0}  \
             (settling took {:.1} s)",
            r.particles,
            r.threads,
            r.steps,
            r.wall_seconds,
            r.particle_steps_per_second,
            bench::SEGMENTS,
            r.particle_steps_per_second_range[0],
            r.particle_steps_per_second_range[1],
            r.contacts_per_particle,
            r.neighbour_rebuilds,
            r.bytes_per_sphere,
            r.settle_wall_seconds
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
        println!(
            "{}",
            serde_json::to_string_pretty(&rows).map_err(|e| other(e.to_string()))?
        );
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
    let result = match cli.command {
        Command::Run {
            scene,
            until,
            threads,
            final_state,
            force_dt,
            dump_scene,
        } => cmd_run(scene, until, threads, final_state, force_dt, dump_scene),
        Command::Verify {
            json,
            stability,
            work_precision,
            svg,
        } => cmd_verify(json, stability, work_precision, svg),
        Command::Bench {
            json,
            threads,
            particles,
            steps,
        } => cmd_bench(json, threads, particles, steps),
        Command::Shapes { json } => cmd_shapes(json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("lscd: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
