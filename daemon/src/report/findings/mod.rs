//! The paper's claims (§ "Results and discussions", figures 3–7) tested against the runs: each
//! with the measured value ± error, its 95 % interval and a [`Verdict`], plus the per-run list
//! and the batch-independence check behind the errors.
//!
//! Errors: for a result that merges K ≥ 2 replicas (independent fillings, see
//! [`crate::report::input::replicas`]) every quantity is read off each replica and its error is
//! the scatter between them, s/√K with ν = K − 1; a difference within a run (band − outside) is
//! formed replica by replica. For a single run a scalar has its batch-means SE from blocks of
//! batches at least 10 τ_int long (τ_int, the integrated autocorrelation time of its fine
//! series; ν = blocks − 1), which still understates the scatter between trajectories; a fit over its
//! cells has no error (the cells are not independent) and cannot decide. Differences and trends
//! across results use Welch–Satterthwaite ν. A result with no error at all or a drifting window
//! is not fit to judge: its rows are inconclusive and say why.

mod claims;
mod estimates;
pub mod readings;
mod rheology;
mod structure;
#[cfg(test)]
mod tests;

pub use claims::{comparability_note, distinct_count, series, unfit_reason};
pub use estimates::{
    CHECKED_QUANTITIES, band_viscosity_points, batch_check, describe, paired_difference,
    scalar_estimate, sig,
};
pub use structure::flat_surface_tolerance;

use super::verdicts::Verdict;
use crate::report::input::{RunResult, SkippedRun};
use crate::stats::Estimate;
use claims::Claims;
use lsc_shared::scene::Layout;
use rheology::{friction_claims, normal_stress_claims, viscosity_claims};
use serde::Serialize;
use std::f64::consts::PI;
use structure::{orientation_claims, packing_claims};

/// The aspect ratio of the paper's quantitative statements (θx in and outside the band, φ and
/// the surface depression).
pub const PAPER_LARGE_ASPECT_RATIO: f64 = 5.0;

/// θx inside the band for AR 5 in the paper, rad (≈ 0.15π).
pub const PAPER_THETA_BAND_AR5: f64 = 0.15 * PI;

/// θx outside the band for AR 5 in the paper, rad (≈ 0.27π).
pub const PAPER_THETA_OUTSIDE_AR5: f64 = 0.27 * PI;

/// Relative tolerance of a number read off the paper ("≈").
pub const PAPER_VALUE_TOLERANCE: f64 = 0.1;

/// Both layout series, in report order.
pub const LAYOUTS: [Layout; 2] = [Layout::Overlapping, Layout::Touching];

/// One claim tested on one subject (a run, a layout series or a pair of runs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// Short identifier of the claim, e.g. `n1_negative`.
    pub claim: &'static str,
    /// The paper's statement.
    pub statement: &'static str,
    /// What it is tested on, e.g. `AR 3 touching` or `touching series`.
    pub subject: String,
    /// How the number was formed and which rule gives the verdict.
    pub method: String,
    /// The measured value ± SE with its 95 % interval, as text.
    pub measured: String,
    /// The estimate behind the verdict (None when not measured or several are combined).
    pub estimate: Option<Estimate>,
    /// The verdict.
    pub verdict: Verdict,
    /// Anything the reader needs to weigh the verdict (error inflation, fallbacks).
    pub note: String,
}

/// How the batch-means error of one quantity of one run is formed: its integrated
/// autocorrelation time τ_int (from the run's fine series), the batch length that asks for
/// (10 τ_int) and the blocks of batches the error comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchCheck {
    /// Run name.
    pub run: String,
    /// Scalar name.
    pub quantity: String,
    /// Batch length, s.
    pub batch_duration: Option<f64>,
    /// Complete batches B.
    pub batches: u64,
    /// τ_int, s (None when not estimated or not in the input).
    pub tau_int: Option<f64>,
    /// Its standard error, s.
    pub tau_int_error: Option<f64>,
    /// Independent samples in the window, T / (2 τ_int).
    pub effective_samples: Option<f64>,
    /// Batch length τ_int asks for, 10 τ_int, s.
    pub batch_needed: Option<f64>,
    /// Batches merged per block (1 when the batches are long enough).
    pub merged: u64,
    /// Blocks behind the error.
    pub blocks: u64,
    /// What was done, or why there is no error.
    pub status: String,
}

/// The scatter between the replicas of one result against the errors the runs claim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplicaCheck {
    /// Result (scene) name.
    pub run: String,
    /// Scalar name.
    pub quantity: String,
    /// Replicas K.
    pub replicas: usize,
    /// SE of the replica mean from the scatter between replicas.
    pub between: f64,
    /// SE of the replica mean from the runs' own batch-means errors.
    pub within: f64,
    /// between / within.
    pub ratio: f64,
}

/// One run in the report's list.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRow {
    /// Run name.
    pub name: String,
    /// File read.
    pub source: String,
    /// Fields JSON or recording.
    pub origin: crate::report::input::Origin,
    /// Scene name.
    pub scene: String,
    /// Aspect ratio.
    pub aspect_ratio: f64,
    /// `overlapping`, `touching` or `spheres` (both series).
    pub layout: String,
    /// Subspheres per grain.
    pub subspheres: usize,
    /// Shear velocity V, m/s.
    pub shear_velocity: Option<f64>,
    /// Complete batches B.
    pub complete_batches: u64,
    /// Batch length, s.
    pub batch_duration: Option<f64>,
    /// Steady-state verdict of the run.
    pub steady_state: String,
    /// Largest drift between the window's halves, standard errors.
    pub largest_drift: Option<f64>,
    /// [min, max] of the inertial number over the band cells.
    pub band_inertial_number: Option<[f64; 2]>,
    /// Band cells used for the local plots.
    pub band_cells: usize,
    /// The replicas merged into this result (names), empty for a single run.
    pub replicas: Vec<String>,
    /// How the cell's floor is built, when the input says.
    pub floor: Option<String>,
}

/// Everything `findings.md` and `findings.json` hold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Findings {
    /// The runs compared.
    pub runs: Vec<RunRow>,
    /// Runs read but left out, and why.
    pub skipped: Vec<SkippedRun>,
    /// Batch independence of the quantities the claims use.
    pub batch_checks: Vec<BatchCheck>,
    /// Replica scatter against the batch errors, per result with replicas and quantity.
    pub replica_checks: Vec<ReplicaCheck>,
    /// The claims, subject by subject.
    pub findings: Vec<Finding>,
    /// File names of the figures written next to the findings.
    pub figures: Vec<String>,
}

/// The claims of the paper tested on `runs`.
pub fn evaluate(runs: &[RunResult], skipped: Vec<SkippedRun>) -> Findings {
    let mut c = Claims {
        runs,
        out: Vec::new(),
    };
    orientation_claims(&mut c);
    packing_claims(&mut c);
    normal_stress_claims(&mut c);
    friction_claims(&mut c);
    viscosity_claims(&mut c);
    let mut batch_checks = Vec::new();
    let mut replica_checks = Vec::new();
    for run in runs {
        let members: Vec<&RunResult> = if run.replicas.is_empty() {
            vec![run]
        } else {
            run.replicas.iter().collect()
        };
        for q in CHECKED_QUANTITIES {
            for member in &members {
                if member.scalar(q).is_some() {
                    batch_checks.push(batch_check(member, q));
                }
            }
            if let Some(scatter) = crate::report::input::replicas::replica_scatter(run, q) {
                replica_checks.push(ReplicaCheck {
                    run: run.name.clone(),
                    quantity: q.to_string(),
                    replicas: scatter.replicas,
                    between: scatter.between,
                    within: scatter.within,
                    ratio: scatter.ratio(),
                });
            }
        }
    }
    Findings {
        runs: runs
            .iter()
            .map(|r| RunRow {
                name: r.name.clone(),
                source: r.source.display().to_string(),
                origin: r.origin,
                scene: r.scene.clone(),
                aspect_ratio: r.grain.aspect_ratio,
                layout: r
                    .grain
                    .layout
                    .map_or("spheres".to_string(), |l| l.as_str().to_string()),
                subspheres: r.grain.subspheres,
                shear_velocity: r.shear_velocity,
                complete_batches: r.complete_batches,
                batch_duration: r.batch_duration,
                steady_state: r.steady_state.clone(),
                largest_drift: r.largest_drift,
                band_inertial_number: r.band_inertial_number_range(),
                band_cells: r.band_cells().len(),
                replicas: r.replicas.iter().map(|m| m.name.clone()).collect(),
                floor: r.floor.map(|f| format!("{f:?}").to_lowercase()),
            })
            .collect(),
        skipped,
        batch_checks,
        replica_checks,
        findings: c.out,
        figures: Vec::new(),
    }
}
