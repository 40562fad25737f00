//! `lscd verify [cases | stability | work-precision | statistics | time-step-policy]`: the
//! verification suite.
//! The flags of earlier versions (`--stability`, `--work-precision`, `--statistics`) still
//! work as aliases of the subcommands.

use super::{print_report, with_threads};
use lsc_daemon::args::{seconds_above_zero, seconds_at_least_zero};
use lsc_daemon::error::CommandError;
use lsc_daemon::verify::{cases, precision, stability, statistics, timestep_policy};
use lsc_engine::scene::presets;
use std::path::{Path, PathBuf};

/// Options of `lscd verify`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct VerifyArgs {
    #[command(subcommand)]
    mode: Option<Mode>,
    /// Print the report as JSON (the analytic cases: as a list).
    #[arg(long, global = true)]
    json: bool,
    /// Alias of `lscd verify stability`.
    #[arg(long, hide = true, conflicts_with_all = ["work_precision", "statistics"])]
    stability: bool,
    /// Alias of `lscd verify work-precision`.
    #[arg(long, hide = true, conflicts_with = "statistics")]
    work_precision: bool,
    /// Alias of `lscd verify statistics`.
    #[arg(long, hide = true)]
    statistics: bool,
    /// With the aliases --work-precision or --statistics: the SVG plot.
    #[arg(long, hide = true, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// With the alias --statistics: the preset to shear.
    #[arg(long, hide = true, requires = "statistics", default_value = "demo")]
    preset: String,
    /// With the alias --statistics: seconds of averaging.
    #[arg(long, hide = true, requires = "statistics", default_value_t = 3.0, value_parser = seconds_above_zero)]
    averaging: f64,
}

/// What `lscd verify` checks.
#[derive(clap::Subcommand)]
enum Mode {
    /// Binary collisions against analytic results (the default).
    Cases,
    /// The stiff and extreme cases: one row per case, passed, refused, caught or unphysical,
    /// with the reason.
    Stability,
    /// Error against run time over a sweep of time steps, with the observed orders of
    /// convergence.
    WorkPrecision {
        /// Also draw error against wall-clock time (log–log) to this SVG.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
    /// How the standard error of the headline averages falls with averaging time in a sheared
    /// cell (a few minutes), against 1/√t.
    Statistics {
        /// The preset to shear.
        #[arg(long, default_value = "demo")]
        preset: String,
        /// Seconds of averaging.
        #[arg(long, default_value_t = 3.0, value_parser = seconds_above_zero)]
        averaging: f64,
        /// Also draw the standard errors against averaging time to this SVG.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
    /// Whether the longer step `dt = "auto"` takes when the walls start is safe: one settled
    /// bed sheared with the filling's step and with the shear phase's, φ, μ and θx in the band
    /// compared with their standard errors (several minutes).
    TimeStepPolicy {
        /// The preset to shear.
        #[arg(long, default_value = "demo")]
        preset: String,
        /// Seconds of shear before averaging.
        #[arg(long, default_value_t = 1.0, value_parser = seconds_at_least_zero)]
        warm_up: f64,
        /// Seconds of averaging of each run.
        #[arg(long, default_value_t = 3.0, value_parser = seconds_above_zero)]
        averaging: f64,
        /// Batch length of the standard errors, s (at least two batches in the averaging).
        #[arg(long, default_value_t = 0.25, value_parser = seconds_above_zero)]
        batch_duration: f64,
    },
}

impl VerifyArgs {
    /// The mode asked for, by subcommand or by the old flags.
    fn mode(self) -> Result<Mode, CommandError> {
        if let Some(mode) = self.mode {
            return Ok(mode);
        }
        Ok(if self.statistics {
            Mode::Statistics {
                preset: self.preset,
                averaging: self.averaging,
                svg: self.svg,
            }
        } else if self.work_precision {
            Mode::WorkPrecision { svg: self.svg }
        } else if self.svg.is_some() {
            return Err(CommandError::bad_input(
                "--svg: allowed only with --work-precision or --statistics",
            ));
        } else if self.stability {
            Mode::Stability
        } else {
            Mode::Cases
        })
    }
}

/// `lscd verify`.
pub fn verify(args: VerifyArgs) -> Result<(), CommandError> {
    let json = args.json;
    match args.mode()? {
        Mode::Cases => {
            let report = cases::run_all();
            if json {
                super::print_json(&report.cases)?;
            } else {
                super::print_text(&report.to_string())?;
            }
            if report.all_passed() {
                Ok(())
            } else {
                Err(CommandError::failed("verification failed"))
            }
        }
        Mode::Stability => {
            let report = stability::run_matrix();
            print_report(json, &report)?;
            if report.all_as_expected() {
                Ok(())
            } else {
                Err(CommandError::failed(
                    "a stability case did not have its expected outcome",
                ))
            }
        }
        Mode::WorkPrecision { svg } => {
            let report =
                precision::run_work_precision(&precision::WorkPrecisionSettings::default());
            print_report(json, &report)?;
            match svg {
                Some(path) => write_plot(&path, precision::plot_svg(&report)),
                None => Ok(()),
            }
        }
        Mode::TimeStepPolicy {
            preset,
            warm_up,
            averaging,
            batch_duration,
        } => {
            if batch_duration > 0.5 * averaging {
                return Err(CommandError::BadInput(format!(
                    "--batch-duration = {batch_duration}: at most half of --averaging ({averaging} s), so that two batches give a standard error"
                )));
            }
            let settings = timestep_policy::PolicySettings {
                scene: cell_preset(&preset)?,
                warm_up,
                averaging,
                batch_duration,
                sample_every_steps: 100,
            };
            let report = with_threads(None, || timestep_policy::run_policy_check(&settings))?
                .map_err(CommandError::Failed)?;
            print_report(json, &report)?;
            if report.passed() {
                Ok(())
            } else {
                Err(CommandError::failed(
                    "the shear phase's time step moved a band average by a standard error or more",
                ))
            }
        }
        Mode::Statistics {
            preset,
            averaging,
            svg,
        } => {
            let report = run_statistics(&preset, averaging)?;
            print_report(json, &report)?;
            match svg {
                Some(path) => write_plot(&path, statistics::plot_statistics_svg(&report)),
                None => Ok(()),
            }
        }
    }
}

/// Shear `preset` and measure how its standard errors fall over `averaging` seconds.
fn run_statistics(
    preset: &str,
    averaging: f64,
) -> Result<statistics::StatisticsReport, CommandError> {
    let scene = cell_preset(preset)?;
    let settings = statistics::StatisticsSettings {
        scene,
        warm_up: 1.0,
        averaging,
        batch_duration: 0.25,
        sample_every_steps: 100,
        report_every: 0.25,
    };
    with_threads(None, || statistics::run_statistics(&settings))?.map_err(CommandError::Failed)
}

/// The scene of `preset`, which must have a shear cell.
fn cell_preset(preset: &str) -> Result<lsc_shared::scene::Scene, CommandError> {
    let scene = presets::preset(preset)
        .map_err(|known| {
            CommandError::bad_input(format!(
                "--preset = {preset}: allowed one of {}",
                known.join(", ")
            ))
        })?
        .scene;
    if scene.cell.is_none() {
        return Err(CommandError::bad_input(format!(
            "--preset = {preset}: allowed a preset with a shear cell"
        )));
    }
    Ok(scene)
}

/// Write a drawn plot to `path`.
fn write_plot(path: &Path, svg: Result<String, String>) -> Result<(), CommandError> {
    let text = svg.map_err(CommandError::Failed)?;
    std::fs::write(path, text).map_err(|e| {
        CommandError::failed(format!("--svg = {}: cannot write it: {e}", path.display()))
    })?;
    lsc_shared::note!("lscd: plot written to {}", path.display());
    Ok(())
}
