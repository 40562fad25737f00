//! The cost of the analysis against the step time on the bench bed and the paper cell (timing,
//! ignored by default: `cargo test -p lsc-engine --test analysis_cost -- --ignored --nocapture`).

mod analysis_support;

use analysis_support::*;
use lsc_engine::analysis::{
    AveragingSettings, CoarseGrainer, DeriveSettings, Field, FieldSelection, GridSpec,
    RunningAverage, SamplingOptions,
};
use lsc_engine::physics::Simulation;
use std::time::Instant;

/// Prints the cost of sampling `sim` for several field selections against its step time
/// (measured over `steps` steps first), at the default sampling interval.
fn print_analysis_cost(label: &str, sim: &mut dyn Simulation, grid_spec: GridSpec, steps: u64) {
    let t = Instant::now();
    for _ in 0..steps {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let step_seconds = t.elapsed().as_secs_f64() / steps as f64;
    let g = grid(grid_spec);
    eprintln!(
        "{label}: {} mobile spheres, {} contacts, grid {} × {} cells of {:.2} d, step {:.3} ms",
        sim.state().mobile_count(),
        sim.stats().contacts,
        g.ny(),
        g.nz(),
        (g.y_edges[1] - g.y_edges[0]) / D,
        1e3 * step_seconds
    );
    let repeats = 20;
    let t = Instant::now();
    for _ in 0..repeats {
        std::hint::black_box(sim.contacts());
    }
    let contacts_seconds = t.elapsed().as_secs_f64() / repeats as f64;
    eprintln!(
        "  engine contact list (Simulation::contacts): {:.3} ms",
        1e3 * contacts_seconds
    );
    let every = AveragingSettings::default().sample_every_steps;
    for (what, fields) in [
        (
            "packing fraction only",
            FieldSelection::from_iter([Field::PackingFraction]),
        ),
        (
            "velocity + strain rate",
            FieldSelection::from_iter([Field::StrainRate]),
        ),
        (
            "contact stress only",
            FieldSelection::from_iter([Field::ContactStress]),
        ),
        (
            "stress (all of it)",
            FieldSelection::from_iter([Field::Stress]),
        ),
        ("all fields", FieldSelection::all()),
    ] {
        let grainer = CoarseGrainer::new(g.clone(), fields, SamplingOptions::default());
        // Sample at every call (the simulation is not stepped; equal times are accepted).
        let settings = AveragingSettings {
            sample_every_steps: 1,
            ..AveragingSettings::default()
        };
        let derive = DeriveSettings::for_particles(sim.state(), sim.bodies());
        let mut average =
            RunningAverage::new(grainer, settings, derive).unwrap_or_else(|e| panic!("{e}"));
        let t = Instant::now();
        for _ in 0..repeats {
            assert!(average.observe(&*sim));
        }
        let observe_seconds = t.elapsed().as_secs_f64() / repeats as f64;
        let t = Instant::now();
        std::hint::black_box(average.averages());
        let averages_seconds = t.elapsed().as_secs_f64();
        eprintln!(
            "  {what:24}: one sample {:.3} ms = {:.2} steps -> {:.2} % of the step time at one \
             sample per {every} steps; averages() {:.2} ms",
            1e3 * observe_seconds,
            observe_seconds / step_seconds,
            100.0 * observe_seconds / step_seconds / every as f64,
            1e3 * averages_seconds,
        );
    }
}

#[test]
#[ignore = "timing on the 4318-grain bench bed and paper AR = 5 cell (minutes); run with --ignored --nocapture"]
fn analysis_cost_on_the_bench_bed_and_the_paper_cell() {
    let scene =
        lsc_engine::scene::anchors::bench_scene(lsc_engine::scene::anchors::REFERENCE_SPHERES);
    let mut sim = simulation(&scene);
    let settle = (lsc_engine::scene::anchors::BENCH_SETTLE_TIME / sim.dt()).round() as u64;
    for _ in 0..settle {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
    }
    print_analysis_cost(
        "bench bed of spheres (settled)",
        sim.as_mut(),
        GridSpec::for_scene(&scene, None),
        2000,
    );
    // The paper's AR = 5 cell right after filling (few contacts yet: the contact part is a lower
    // bound there).
    let preset = lsc_engine::scene::presets::preset("paper-ar5-overlap")
        .unwrap_or_else(|names| panic!("no preset paper-ar5-overlap among {names:?}"));
    let mut sim = simulation(&preset.scene);
    print_analysis_cost(
        "paper AR = 5 cell (just filled)",
        sim.as_mut(),
        GridSpec::for_scene(&preset.scene, None),
        200,
    );
}

/// The cost of deriving the headline scalars from one sample (what a per-sample time series of
/// them would cost) against the cost of the sample itself, on the reduced study's sphere cell
/// after 0.2 s of filling (the grains in contact).
#[test]
#[ignore = "timing on the study-ar1 cell (a minute); run with --ignored --nocapture"]
fn deriving_one_sample_against_making_it() {
    let preset = lsc_engine::scene::presets::preset("study-ar1-overlap")
        .unwrap_or_else(|names| panic!("no preset study-ar1-overlap among {names:?}"));
    let mut sim = simulation(&preset.scene);
    let steps = (0.2 / sim.dt()).round() as u64;
    for _ in 0..steps {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let g = grid(GridSpec::for_scene(&preset.scene, None));
    let grainer = CoarseGrainer::new(g.clone(), FieldSelection::all(), SamplingOptions::default());
    let derive = DeriveSettings::for_particles(sim.state(), sim.bodies());
    let repeats = 50;
    let t = Instant::now();
    let mut last = None;
    for _ in 0..repeats {
        let contacts = sim.contacts();
        last = Some(grainer.sample(sim.stats().time, sim.state(), sim.bodies(), &contacts));
    }
    let sample_seconds = t.elapsed().as_secs_f64() / repeats as f64;
    let sample = last.unwrap_or_else(|| panic!("no sample"));
    let t = Instant::now();
    for _ in 0..repeats {
        std::hint::black_box(grainer.derive(sample.values(), &derive));
    }
    let derive_seconds = t.elapsed().as_secs_f64() / repeats as f64;
    eprintln!(
        "study-ar1 cell: {} contacts, grid {} × {}: one sample (contacts + coarse-graining) {:.3} ms, \
         deriving its fields and scalars {:.3} ms = {:.0} % of the sample",
        sim.stats().contacts,
        g.ny(),
        g.nz(),
        1e3 * sample_seconds,
        1e3 * derive_seconds,
        100.0 * derive_seconds / sample_seconds
    );
}
