//! `lscd presets`: the presets compiled into the binary, with their sizes and projected wall
//! times.

use super::print_json;
use lsc_daemon::error::CommandError;
use lsc_engine::scene::presets;
use std::fmt;

/// One preset in the listing.
#[derive(serde::Serialize)]
struct PresetRow {
    /// Name as given to `--preset`.
    name: String,
    /// What it is.
    description: String,
    /// Grains (bodies, or mobile spheres).
    grains: usize,
    /// Mobile spheres (subspheres included).
    spheres: usize,
    /// Wall spheres of the shear cell.
    wall_spheres: usize,
    /// Time step of the filling, s.
    dt: f64,
    /// Time step of the shear phase, s.
    shear_dt: f64,
    /// Simulated end time, s.
    until: f64,
    /// Projected wall time of the whole run, s.
    estimated_wall_seconds: f64,
}

/// The listing: JSON as a list of rows, text as a table with a footnote on the estimate.
#[derive(serde::Serialize)]
#[serde(transparent)]
struct PresetTable(Vec<PresetRow>);

impl fmt::Display for PresetTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<22} {:>6} {:>8} {:>7} {:>11} {:>11} {:>8} {:>12}  description",
            "preset", "grains", "spheres", "walls", "dt (s)", "shear dt", "until", "est. wall"
        )?;
        for r in &self.0 {
            writeln!(
                f,
                "{:<22} {:>6} {:>8} {:>7} {:>11.3e} {:>11.3e} {:>8} {:>12}  {}",
                r.name,
                r.grains,
                r.spheres,
                r.wall_spheres,
                r.dt,
                r.shear_dt,
                r.until,
                lsc_shared::format::duration(r.estimated_wall_seconds),
                r.description
            )?;
        }
        writeln!(
            f,
            "\nestimated wall time = (mobile + wall spheres) x steps / {:.2e} sphere-steps/s (lscd bench --preset paper-ar5-overlap \
             on this machine, 2 threads); steps: settling at dt for at most the cell's settle_max_time, the rest at the shear dt",
            presets::ESTIMATED_SPHERE_STEPS_PER_SECOND
        )
    }
}

/// `lscd presets`.
pub fn presets(json: bool) -> Result<(), CommandError> {
    let table = PresetTable(
        presets::presets()
            .into_iter()
            .map(|p| {
                let summary = presets::summarize(&p.scene);
                PresetRow {
                    until: p.scene.time.until,
                    name: p.name,
                    description: p.description,
                    grains: summary.grains,
                    spheres: summary.spheres,
                    wall_spheres: summary.wall_spheres,
                    dt: summary.dt,
                    shear_dt: summary.shear_dt,
                    estimated_wall_seconds: summary.estimated_wall_seconds,
                }
            })
            .collect(),
    );
    if json {
        print_json(&table)
    } else {
        super::print_text(&table.to_string())
    }
}
