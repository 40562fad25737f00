//! Run a preset's shear cell with the engine alone (no daemon, bus or recording) and print the
//! band averages of the exact coarse-graining (± batch-means standard errors of this one run).
//!
//! `cargo run --release -p lsc-engine --example band_averages -- [PRESET] [SHEAR_SECONDS]`
//! (default `study-ar1`, 1 s of shear after the filling settles; `lscd presets` lists
//! the presets). The averages start when the walls do.

use lsc_engine::analysis::all_fields_average;
use lsc_engine::scene::presets::preset;
use lsc_engine::scene::{BuildOptions, build};

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "study-ar1".to_string());
    let shear_seconds: f64 = match args.next() {
        Some(text) => text
            .parse()
            .ok()
            .filter(|s: &f64| s.is_finite() && *s > 0.0)
            .ok_or(format!(
                "SHEAR_SECONDS = {text}: allowed a number of seconds above 0"
            ))?,
        None => 1.0,
    };
    let scene = preset(&name)
        .map_err(|known| format!("preset {name:?}: allowed {}", known.join(", ")))?
        .scene;
    let built = build(&scene, BuildOptions::default()).map_err(|e| e.to_string())?;
    let mut sim = built.simulation;
    let mut schedule = built.schedule.ok_or("the preset has no shear cell")?;

    schedule.settle(sim.as_mut())?;
    let start = sim.stats().time;
    println!("{name}: filling settled, walls started at t = {start:.3} s");

    let mut averages =
        all_fields_average(&scene, sim.as_ref(), start, None, None).map_err(|e| e.to_string())?;
    let steps = (shear_seconds / sim.dt()).ceil() as u64;
    for _ in 0..steps {
        sim.step().map_err(|e| e.to_string())?;
        averages.observe(sim.as_ref());
    }
    let averages = averages.averages();
    println!("averages over t = {start:.3} … {:.3} s:", sim.stats().time);
    for name in [
        "packing_fraction_band",
        "packing_fraction_outside_band",
        "theta_x_band",
        "theta_x_outside_band",
        "shear_stress_band",
        "pressure_band",
        "friction_coefficient_band",
    ] {
        if let Some(s) = averages.scalar(name) {
            println!("  {s}");
        }
    }
    Ok(())
}
