//! `lscd bench`: throughput of the engine on the scene of the LIGGGHTS anchor
//! (`../shared/anchors/liggghts/`): mobile spheres of the paper's material settled under gravity
//! in a 25 d_p × 25 d_p cell, periodic in x, with a floor and two side walls, dt = 2e-5 s.

use crate::physics::Simulation;
use crate::scene::{BuildOptions, build};
use crate::verify::PAPER_DIAMETER;
use lsc_shared::scene::{
    Arrangement, Domain, GenerateSpec, Material, PlaneSpec, Scene, SceneError, TimeSettings,
    TimeStep,
};
use serde::Serialize;
use std::time::Instant;

/// Spheres of the reference bed (the LIGGGHTS anchor's count).
pub const REFERENCE_SPHERES: usize = 4318;
/// Time step of the anchor, s.
pub const BENCH_DT: f64 = 2.0e-5;
/// Simulated settling time before measuring, s.
pub const SETTLE_TIME: f64 = 0.5;
/// The measured loop is timed in this many equal segments; the median segment gives the figure.
pub const SEGMENTS: u64 = 5;

/// Benchmark figures (`--json` prints this).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Mobile spheres.
    pub particles: usize,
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
    /// Touching pairs per mobile sphere at the end (each pair counted once).
    pub contacts_per_particle: f64,
    /// Neighbour-list builds during the measured loop.
    pub neighbour_rebuilds: u64,
    /// Bytes held per sphere: state arrays, neighbour list and contact history.
    pub bytes_per_sphere: f64,
    /// Wall seconds spent settling the bed first.
    pub settle_wall_seconds: f64,
}

/// The bench scene for `particles` mobile spheres: the 25 d × 25 d footprint of the anchor for
/// 4318 spheres, widened in x and y (as the anchor replicates it) for more.
pub fn bench_scene(particles: usize) -> Scene {
    let d = PAPER_DIAMETER;
    let scale = (particles as f64 / REFERENCE_SPHERES as f64)
        .max(1.0)
        .sqrt();
    let lx = (25.0 * scale).ceil() * d;
    let ly = (25.0 * scale).ceil() * d;
    let lz = 60.0 * d;
    Scene {
        name: "bench".into(),
        seed: 12345,
        material: Material::default(),
        materials: Default::default(),
        domain: Domain {
            min: [0.0; 3],
            max: [lx, ly, lz],
            periodic: [true, false, false],
            gravity: [0.0, 0.0, -9.81],
        },
        time: TimeSettings {
            dt: TimeStep::Fixed(BENCH_DT),
            until: 1.0,
            impact_speed: Some(0.5),
        },
        neighbour: Default::default(),
        guard: Default::default(),
        spheres: Vec::new(),
        generated: vec![GenerateSpec {
            count: particles,
            diameter: d,
            region_min: [0.0; 3],
            region_max: [lx, ly, lz],
            arrangement: Arrangement::Lattice,
            velocity: [0.0; 3],
            material: "default".into(),
        }],
        planes: vec![
            PlaneSpec {
                point: [0.0; 3],
                normal: [0.0, 0.0, 1.0],
                velocity: [0.0; 3],
                material: "default".into(),
            },
            PlaneSpec {
                point: [0.0; 3],
                normal: [0.0, 1.0, 0.0],
                velocity: [0.0; 3],
                material: "default".into(),
            },
            PlaneSpec {
                point: [0.0, ly, 0.0],
                normal: [0.0, -1.0, 0.0],
                velocity: [0.0; 3],
                material: "default".into(),
            },
        ],
        bodies: Vec::new(),
        fills: Vec::new(),
        cell: None,
    }
}

/// Settle the bed, then time `steps` steps.
pub fn run_bench(particles: usize, steps: u64) -> Result<BenchReport, SceneError> {
    let scene = bench_scene(particles);
    let mut sim = build(&scene, BuildOptions::default())?.simulation;
    let settle_start = Instant::now();
    let settle_steps = (SETTLE_TIME / BENCH_DT).round() as u64;
    for _ in 0..settle_steps {
        if let Err(trip) = sim.step() {
            return Err(SceneError::new(
                "bench",
                trip.to_string(),
                "a stable settling run",
            ));
        }
    }
    let settle_wall_seconds = settle_start.elapsed().as_secs_f64();
    let builds_before = sim.stats().neighbour_builds;
    let mobile = sim.state().mobile_count();
    let segment_steps = steps.div_ceil(SEGMENTS).max(1);
    let mut rates = Vec::new();
    let mut done = 0;
    let start = Instant::now();
    while done < steps {
        let n = segment_steps.min(steps - done);
        let t0 = Instant::now();
        for _ in 0..n {
            if let Err(trip) = sim.step() {
                return Err(SceneError::new(
                    "bench",
                    trip.to_string(),
                    "a stable measured run",
                ));
            }
        }
        rates.push(mobile as f64 * n as f64 / t0.elapsed().as_secs_f64());
        done += n;
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    rates.sort_by(f64::total_cmp);
    let stats = sim.stats();
    Ok(BenchReport {
        particles: mobile,
        threads: rayon::current_num_threads(),
        steps,
        wall_seconds,
        particle_steps_per_second: rates[rates.len() / 2],
        particle_steps_per_second_range: [rates[0], rates[rates.len() - 1]],
        contacts_per_particle: stats.contacts as f64 / mobile as f64,
        neighbour_rebuilds: stats.neighbour_builds - builds_before,
        bytes_per_sphere: bytes_per_sphere(sim.as_ref()),
        settle_wall_seconds,
    })
}

fn bytes_per_sphere(sim: &dyn Simulation) -> f64 {
    sim.memory_bytes() as f64 / sim.state().len() as f64
}
