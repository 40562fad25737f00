//! `lscd bench`: throughput of the engine on the scene of the LIGGGHTS anchor
//! (`lsc_engine::scene::anchors`): mobile spheres of the paper's material settled under gravity
//! in a 25 d_p × 25 d_p cell, periodic in x, with a floor and two side walls, dt = 2e-5 s.

use lsc_engine::physics::Simulation;
use lsc_engine::scene::anchors::{REFERENCE_SPHERES, bench_scene};
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::{BuildOptions, build, listed_spheres, shuffled_order};
use lsc_shared::scene::{Scene, SceneError};
use serde::Serialize;
use std::time::Instant;

/// The measured loop is timed in this many equal segments; the median segment gives the figure.
pub const SEGMENTS: u64 = 5;

/// Benchmark figures (`--json` prints this).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Mobile spheres (all subspheres of the bodies included).
    pub particles: usize,
    /// Multisphere bodies (0 for a bed of spheres).
    pub bodies: usize,
    /// Time step, s.
    pub dt: f64,
    /// Rayon threads.
    pub threads: usize,
    /// Measured steps.
    pub steps: u64,
    /// Wall seconds of the measured loop.
    pub wall_seconds: f64,
    /// Mobile spheres × steps / wall seconds: the median over the timed segments.
    pub particle_steps_per_second: f64,
    /// Slowest and fastest segment, particle-steps/s (the spread shows how quiet the machine was).
    pub particle_steps_per_second_range: [f64; 2],
    /// Body-steps per second (bodies × steps / s), when there are bodies.
    pub body_steps_per_second: Option<f64>,
    /// Projected wall time of the scene's whole run at the measured rate, s (presets).
    pub projected_wall_seconds: Option<f64>,
    /// Simulated end time of the run whose wall time is projected, s (not serialised).
    #[serde(skip)]
    pub projected_until: Option<f64>,
    /// With `--fields`: time spent coarse-graining every field at the default sampling interval
    /// (200 steps) over the time spent stepping.
    pub analysis_fraction: Option<f64>,
    /// With `--fields`: wall time of one coarse-grained sample, s (median over the samples),
    /// the figure to compare between builds, since the fraction also moves with the step's cost.
    #[serde(default)]
    pub analysis_seconds_per_sample: Option<f64>,
    /// Touching pairs per mobile sphere at the end (each pair counted once).
    pub contacts_per_particle: f64,
    /// Pairs in the neighbour list per mobile sphere at the end (each pair once): the pair
    /// pass checks them all, so their ratio to the contacts is its wasted work.
    #[serde(default)]
    pub listed_pairs_per_particle: f64,
    /// Neighbour-list builds during the measured loop.
    pub neighbour_rebuilds: u64,
    /// Bytes held per sphere: state arrays, neighbour list and contact history.
    pub bytes_per_sphere: f64,
    /// Wall seconds spent settling the bed first.
    pub settle_wall_seconds: f64,
}

/// A preset made ready for benchmarking: its filling inserted into a region 4 times the height
/// of the settled bed (instead of the preset's tall one), so that it settles in a short time.
pub fn preset_bench_scene(name: &str) -> Result<Scene, SceneError> {
    let preset = lsc_engine::scene::presets::preset(name).map_err(|known| {
        SceneError::new("--preset", name, format!("one of {}", known.join(", ")))
    })?;
    let mut scene = preset.scene;
    let area = (scene.domain.max[0] - scene.domain.min[0])
        * scene
            .cell
            .as_ref()
            .map_or(scene.domain.max[1] - scene.domain.min[1], |c| c.width);
    let volume = std::f64::consts::PI / 6.0 * PAPER_DIAMETER.powi(3);
    for f in &mut scene.fills {
        f.region_max[2] = f.region_min[2] + 4.0 * f.count as f64 * volume / (0.6 * area);
    }
    for g in &mut scene.generated {
        g.region_max[2] = g.region_min[2] + 4.0 * g.count as f64 * volume / (0.6 * area);
    }
    Ok(scene)
}

/// The settled bed of spheres of `sim` (built from `scene`) as a scene of explicit spheres in a
/// random (seeded) order, built with the same step; the tangential springs start afresh.
fn shuffled_bed(scene: &Scene, sim: &dyn Simulation) -> Result<Box<dyn Simulation>, SceneError> {
    if sim.body_count() > 0 || scene.cell.is_some() {
        return Err(SceneError::new(
            "--shuffled",
            "a scene with bodies or a cell",
            "a bed of spheres (the default bench scene)",
        ));
    }
    let order = shuffled_order(sim.sphere_count(), 0x5eed);
    let shuffled = listed_spheres(scene, sim.state(), &order, sim.dt());
    Ok(build(
        &shuffled,
        BuildOptions {
            force_dt: true,
            ..BuildOptions::default()
        },
    )?
    .simulation)
}

/// Settle `scene` for `settle` simulated seconds (a cell's walls start when settled, as in a
/// run), then time `steps` steps in segments. `until`, if given, is the simulated end time whose
/// wall time is projected from the measured rate. `shuffled` (a bed of spheres only): before
/// timing, the settled bed is listed again sphere by sphere in a random order, so that the
/// figure does not depend on a scene listing its spheres in spatial order.
pub fn run_scene_bench(
    scene: &Scene,
    settle: f64,
    steps: u64,
    until: Option<f64>,
    with_fields: bool,
    shuffled: bool,
) -> Result<BenchReport, SceneError> {
    let built = build(scene, BuildOptions::default())?;
    let mut sim = built.simulation;
    let mut schedule = built.schedule;
    let settle_start = Instant::now();
    let settle_steps = (settle / sim.dt()).round() as u64;
    for k in 0..settle_steps {
        if let Err(trip) = sim.step() {
            return Err(SceneError::new(
                "bench",
                trip.to_string(),
                "a stable settling run",
            ));
        }
        if k % 64 == 0
            && let Some(s) = schedule.as_mut()
        {
            s.update(sim.as_mut())
                .map_err(|e| SceneError::new("bench", e, "walls that can start"))?;
        }
    }
    if let Some(s) = schedule.as_mut()
        && s.started_at.is_none()
    {
        // Benchmark the sheared state even if the bed has not quite come to rest.
        let v = s.shear_velocity;
        s.set_walls(sim.as_mut(), v)
            .map_err(|e| SceneError::new("bench", e, "walls that can start"))?;
    }
    if shuffled {
        sim = shuffled_bed(scene, sim.as_ref())?;
    }
    let settle_wall_seconds = settle_start.elapsed().as_secs_f64();
    let builds_before = sim.stats().neighbour_builds;
    let mobile = sim.state().mobile_count();
    let bodies = sim.bodies().len();
    let mut averages = if with_fields {
        let start_time = sim.stats().time;
        Some(
            lsc_engine::analysis::all_fields_average(scene, sim.as_ref(), start_time, None, None)
                .map_err(|e| {
                    SceneError::new("bench --fields", e, "an analysis grid for this scene")
                })?,
        )
    } else {
        None
    };
    let mut analysis_seconds = 0.0;
    let mut sample_seconds = Vec::new();
    let segment_steps = steps.div_ceil(SEGMENTS).max(1);
    let mut rates = Vec::new();
    let mut done = 0;
    let start = Instant::now();
    while done < steps {
        let n = segment_steps.min(steps - done);
        let t0 = Instant::now();
        let mut in_analysis = 0.0;
        for _ in 0..n {
            if let Err(trip) = sim.step() {
                return Err(SceneError::new(
                    "bench",
                    trip.to_string(),
                    "a stable measured run",
                ));
            }
            if let Some(a) = averages.as_mut() {
                let ta = Instant::now();
                let sampled = a.observe(sim.as_ref());
                let took = ta.elapsed().as_secs_f64();
                in_analysis += took;
                if sampled {
                    sample_seconds.push(took);
                }
            }
        }
        // The rate counts the steps' own time; the analysis is reported apart.
        rates.push(mobile as f64 * n as f64 / (t0.elapsed().as_secs_f64() - in_analysis));
        analysis_seconds += in_analysis;
        done += n;
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    let analysis_fraction =
        with_fields.then(|| analysis_seconds / (wall_seconds - analysis_seconds));
    rates.sort_by(f64::total_cmp);
    sample_seconds.sort_by(f64::total_cmp);
    let analysis_seconds_per_sample = sample_seconds.get(sample_seconds.len() / 2).copied();
    let stats = sim.stats();
    let median = rates[rates.len() / 2];
    let dt = sim.dt();
    Ok(BenchReport {
        particles: mobile,
        bodies,
        threads: rayon::current_num_threads(),
        steps,
        dt,
        wall_seconds,
        particle_steps_per_second: median,
        particle_steps_per_second_range: [rates[0], rates[rates.len() - 1]],
        body_steps_per_second: (bodies > 0).then(|| median * bodies as f64 / mobile as f64),
        projected_until: until,
        contacts_per_particle: stats.contacts as f64 / mobile as f64,
        listed_pairs_per_particle: stats.listed_pairs as f64 / mobile as f64,
        neighbour_rebuilds: stats.neighbour_builds - builds_before,
        bytes_per_sphere: bytes_per_sphere(sim.as_ref()),
        settle_wall_seconds,
        projected_wall_seconds: until.map(|t| t / dt * mobile as f64 / median),
        analysis_fraction,
        analysis_seconds_per_sample,
    })
}

fn bytes_per_sphere(sim: &dyn Simulation) -> f64 {
    sim.memory_bytes() as f64 / sim.state().len() as f64
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "spheres {}  bodies {}  threads {}  steps {}  dt {:.3e} s  wall {:.3} s\n\
             sphere-steps/s {:.4e} (median of {} segments, range {:.3e} .. {:.3e})",
            self.particles,
            self.bodies,
            self.threads,
            self.steps,
            self.dt,
            self.wall_seconds,
            self.particle_steps_per_second,
            SEGMENTS,
            self.particle_steps_per_second_range[0],
            self.particle_steps_per_second_range[1],
        )?;
        if let Some(b) = self.body_steps_per_second {
            writeln!(f, "body-steps/s {b:.4e}")?;
        }
        if let Some(a) = self.analysis_fraction {
            let per_sample = self
                .analysis_seconds_per_sample
                .map(|s| format!(" ({:.2} ms per sample, median)", 1e3 * s))
                .unwrap_or_default();
            writeln!(
                f,
                "coarse-graining every field every 200 steps: {:.1} % of the step time{per_sample}",
                100.0 * a
            )?;
        }
        if let Some(w) = self.projected_wall_seconds {
            writeln!(
                f,
                "projected wall time of the whole run ({} s simulated): {}",
                self.projected_until.unwrap_or(0.0),
                lsc_shared::format::duration(w)
            )?;
        }
        writeln!(
            f,
            "contacts/sphere {:.3}  listed pairs/sphere {:.3}  neighbour rebuilds {}  bytes/sphere {:.0}  (settling took {:.1} s)",
            self.contacts_per_particle,
            self.listed_pairs_per_particle,
            self.neighbour_rebuilds,
            self.bytes_per_sphere,
            self.settle_wall_seconds
        )
    }
}

/// Sizes of `lscd bench --scaling`: the anchor's bed and 10 and 100 times as many spheres.
pub const SCALING_SIZES: [usize; 3] = [
    REFERENCE_SPHERES,
    10 * REFERENCE_SPHERES,
    100 * REFERENCE_SPHERES,
];

/// How far the cost per sphere-step may spread over the sizes (±15 %).
pub const SCALING_TOLERANCE: f64 = 0.15;

/// One size of the scaling benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct ScalingRow {
    /// Mobile spheres.
    pub spheres: usize,
    /// Timed steps (fewer for larger beds: the same number of sphere-steps).
    pub steps: u64,
    /// Median throughput, sphere-steps/s.
    pub sphere_steps_per_second: f64,
    /// Wall time per sphere-step, ns.
    pub nanoseconds_per_sphere_step: f64,
    /// Bytes held per sphere.
    pub bytes_per_sphere: f64,
    /// Contacts per sphere.
    pub contacts_per_sphere: f64,
}

/// `lscd bench --scaling`: cost per sphere-step and memory per sphere at each of
/// [`SCALING_SIZES`].
#[derive(Debug, Clone, Serialize)]
pub struct ScalingReport {
    /// Threads.
    pub threads: usize,
    /// Simulated settling time of each bed, s.
    pub settle: f64,
    /// One row per size.
    pub rows: Vec<ScalingRow>,
    /// Largest over smallest cost per sphere-step, minus 1.
    pub spread: f64,
}

/// Settle a bench bed of each size for `settle` s and time `reference_steps` × 4318 / n steps.
pub fn run_scaling(settle: f64, reference_steps: u64) -> Result<ScalingReport, SceneError> {
    let mut rows = Vec::new();
    for n in SCALING_SIZES {
        let steps = (reference_steps * REFERENCE_SPHERES as u64)
            .div_ceil(n as u64)
            .max(SEGMENTS);
        let r = run_scene_bench(&bench_scene(n), settle, steps, None, false, false)?;
        rows.push(ScalingRow {
            spheres: r.particles,
            steps,
            sphere_steps_per_second: r.particle_steps_per_second,
            nanoseconds_per_sphere_step: 1e9 / r.particle_steps_per_second,
            bytes_per_sphere: r.bytes_per_sphere,
            contacts_per_sphere: r.contacts_per_particle,
        });
    }
    let cost = |r: &ScalingRow| r.nanoseconds_per_sphere_step;
    let lo = rows.iter().map(cost).fold(f64::INFINITY, f64::min);
    let hi = rows.iter().map(cost).fold(0.0, f64::max);
    Ok(ScalingReport {
        threads: rayon::current_num_threads(),
        settle,
        rows,
        spread: hi / lo - 1.0,
    })
}

impl std::fmt::Display for ScalingReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "scaling on {} threads (beds settled {} s): cost per sphere-step and memory per sphere",
            self.threads, self.settle
        )?;
        writeln!(
            f,
            "{:>9} {:>7} {:>16} {:>12} {:>13} {:>16}",
            "spheres", "steps", "sphere-steps/s", "ns/sph-step", "bytes/sphere", "contacts/sphere"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{:>9} {:>7} {:>16.4e} {:>12.1} {:>13.0} {:>16.3}",
                r.spheres,
                r.steps,
                r.sphere_steps_per_second,
                r.nanoseconds_per_sphere_step,
                r.bytes_per_sphere,
                r.contacts_per_sphere
            )?;
        }
        writeln!(
            f,
            "spread of the cost: {:+.1} % (target within ±{:.0} %): {}",
            100.0 * self.spread,
            100.0 * SCALING_TOLERANCE,
            if self.spread <= 2.0 * SCALING_TOLERANCE {
                "within"
            } else {
                "OUTSIDE"
            }
        )
    }
}
