//! Statistical error against run time (`lscd verify statistics`): how the batch-means standard
//! error of the headline averages (θx and φ in and out of the band, μ in the band) falls with the
//! averaging time in a sheared cell, compared with the 1/√t of independent batches.

use crate::stats::log_log_slope;
use lsc_engine::analysis::{
    AveragingSettings, CoarseGrainer, DeriveSettings, FieldAverages, FieldSelection, GridSpec,
    RunningAverage, SamplingOptions,
};
use lsc_engine::physics::Simulation;
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::Scene;
use serde::Serialize;

/// The headline averages followed.
pub const HEADLINES: [&str; 5] = [
    "theta_x_band",
    "theta_x_outside_band",
    "packing_fraction_band",
    "packing_fraction_outside_band",
    "friction_coefficient_band",
];

/// How the report is made.
#[derive(Debug, Clone)]
pub struct StatisticsSettings {
    /// The sheared scene (a cell).
    pub scene: Scene,
    /// Averaging starts this long after the walls start, s (the band forms meanwhile).
    pub warm_up: f64,
    /// Averaging lasts this long, s.
    pub averaging: f64,
    /// Length of one batch of the batch-means error, s.
    pub batch_duration: f64,
    /// Sample every this many steps.
    pub sample_every_steps: u64,
    /// The averages are read out this often, s of averaging.
    pub report_every: f64,
}

/// One read-out of the averages.
#[derive(Debug, Clone, Serialize)]
pub struct StatisticsRow {
    /// Averaging time so far, s.
    pub averaged_time: f64,
    /// Complete batches so far.
    pub batches: u64,
    /// Value and standard error of each headline (in `HEADLINES` order); NaN where undefined.
    pub values: Vec<[f64; 2]>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct StatisticsReport {
    /// Scene name.
    pub scene: String,
    /// Headline names (columns).
    pub headlines: Vec<String>,
    /// Read-outs in time order.
    pub rows: Vec<StatisticsRow>,
    /// Least-squares slope of log(standard error) against log(averaging time) per headline,
    /// over the rows with at least 3 batches (−0.5 for independent batches); NaN if too few.
    pub slopes: Vec<f64>,
    /// Wall seconds of the run.
    pub wall_seconds: f64,
}

/// Run the scene: settle, shear, then average and read the errors out as the averaging grows.
pub fn run_statistics(settings: &StatisticsSettings) -> Result<StatisticsReport, String> {
    let start = std::time::Instant::now();
    let built = build(&settings.scene, BuildOptions::default()).map_err(|e| e.to_string())?;
    let mut sim = built.simulation;
    let mut schedule = built
        .schedule
        .ok_or("the statistics report needs a shear cell ([cell])")?;
    schedule.settle(sim.as_mut())?;
    let mut rows = Vec::new();
    let mut next_report = sim.stats().time + settings.warm_up + settings.report_every;
    shear_and_average(
        sim.as_mut(),
        &settings.scene,
        settings.warm_up,
        settings.averaging,
        settings.batch_duration,
        settings.sample_every_steps,
        &mut |average, time| {
            if time < next_report {
                return;
            }
            next_report += settings.report_every;
            let a = average.averages();
            let values = HEADLINES
                .iter()
                .map(|h| {
                    a.scalars
                        .iter()
                        .find(|s| s.name == *h)
                        .map_or([f64::NAN, f64::NAN], |s| [s.value, s.standard_error])
                })
                .collect();
            rows.push(StatisticsRow {
                averaged_time: a.averaged_time,
                batches: a.complete_batches,
                values,
            });
        },
    )?;
    let slopes = (0..HEADLINES.len())
        .map(|k| {
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.batches >= 3)
                .map(|r| (r.averaged_time, r.values[k][1]))
                .collect();
            log_log_slope(&points, 2).map_or(f64::NAN, |(slope, _)| slope)
        })
        .collect();
    Ok(StatisticsReport {
        scene: settings.scene.name.clone(),
        headlines: HEADLINES.iter().map(|h| h.to_string()).collect(),
        rows,
        slopes,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

/// Shear `sim` (a cell of `scene` whose walls move) for `warm_up` s, then average every field
/// for `averaging` s in batches of `batch_duration` s, sampling every `sample_every_steps`;
/// `readout` sees the running average and the simulated time (s) after every step of the
/// averaging. Returns the averages.
pub fn shear_and_average(
    sim: &mut dyn Simulation,
    scene: &Scene,
    warm_up: f64,
    averaging: f64,
    batch_duration: f64,
    sample_every_steps: u64,
    readout: &mut dyn FnMut(&RunningAverage, f64),
) -> Result<FieldAverages, String> {
    let averaging_start = sim.stats().time + warm_up;
    let grid = GridSpec::for_scene(scene, None)
        .build()
        .map_err(|e| e.to_string())?;
    let grainer = CoarseGrainer::new(grid, FieldSelection::all(), SamplingOptions::default());
    let derive = DeriveSettings::for_particles(sim.state(), sim.bodies());
    let mut average = RunningAverage::new(
        grainer,
        AveragingSettings {
            start_time: averaging_start,
            end_time: f64::INFINITY,
            sample_every_steps,
            batch_duration,
        },
        derive,
    )
    .map_err(|e| e.to_string())?;
    let end = averaging_start + averaging;
    while sim.stats().time < end {
        sim.step().map_err(|e| e.to_string())?;
        average.observe(sim);
        let time = sim.stats().time;
        if time >= averaging_start {
            readout(&average, time);
        }
    }
    Ok(average.averages())
}

/// Relative standard error (SE / |value|) against averaging time for every headline, with the
/// 1/√t line through the first point of the first headline for reference, as an SVG document.
pub fn plot_statistics_svg(r: &StatisticsReport) -> Result<String, String> {
    let mut lines: Vec<crate::plot::LogLogLine> = Vec::new();
    for (k, name) in r.headlines.iter().enumerate() {
        let points: Vec<(f64, f64)> = r
            .rows
            .iter()
            .map(|row| (row.averaged_time, row.values[k][1] / row.values[k][0].abs()))
            .filter(|(t, e)| t.is_finite() && *t > 0.0 && e.is_finite() && *e > 0.0)
            .collect();
        if !points.is_empty() {
            lines.push((name.clone(), k, points));
        }
    }
    if let Some(&(t0, e0)) = lines.first().and_then(|l| l.2.first()) {
        let t1 = r.rows.last().map_or(t0, |row| row.averaged_time);
        let reference = vec![(t0, e0), (t1, e0 * (t0 / t1).sqrt())];
        lines.push(("1/√t".to_string(), 2, reference));
    }
    crate::plot::log_log_svg(
        &format!(
            "standard error of the headline averages against averaging time ({})",
            r.scene
        ),
        "averaging time, s (log)",
        "standard error / |value| (log)",
        &lines,
    )
}

/// The report as a text table.
pub fn format_statistics(r: &StatisticsReport) -> String {
    let mut out = format!(
        "statistical error against averaging time, scene \"{}\" ({:.0} s wall)\n{:>9} {:>7}",
        r.scene, r.wall_seconds, "t_avg s", "batches"
    );
    for h in &r.headlines {
        out.push_str(&format!(" {h:>30}"));
    }
    out.push('\n');
    for row in &r.rows {
        out.push_str(&format!("{:>9.3} {:>7}", row.averaged_time, row.batches));
        for [v, e] in &row.values {
            out.push_str(&format!(" {:>30}", format!("{v:.4e} ± {e:.2e}")));
        }
        out.push('\n');
    }
    out.push_str(&format!("{:>17}", "slope of log SE"));
    for s in &r.slopes {
        out.push_str(&format!(" {:>30}", format!("{s:.2} (1/√t: -0.50)")));
    }
    out.push('\n');
    out
}

impl std::fmt::Display for StatisticsReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&format_statistics(self))
    }
}
