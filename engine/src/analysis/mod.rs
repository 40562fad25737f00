//! Analysis of the simulated state: exact coarse-graining on a y–z grid.
//!
//! * [`grid`]: the grid of prisms over the periodic x and the exact sharing of sphere volumes
//!   and contact branch segments among its cells ([`overlap`] has the geometry, [`piece`] the
//!   pieces of multisphere unions);
//! * [`fields`]: what one state gives (φ, ρ, momentum, kinetic and contact stress) and what is
//!   derived from it (v, γ̇, σ, τ, P, μ, η, I, N1–N3, θx, the shear band);
//! * [`band`]: erf fit of the flow profile (band centre and width) and the surface height;
//! * [`average`]: time averages over a window with batch-means standard errors;
//! * [`orientation`]: θx of a body axis.
//!
//! Typical use: build a [`Grid`] from a [`GridSpec`], a [`CoarseGrainer`] for the fields wanted,
//! wrap it in a [`RunningAverage`], call [`RunningAverage::observe`] after every step and
//! [`RunningAverage::averages`] whenever the current values ± errors are wanted.

pub mod average;
pub(crate) mod ball_cut;
pub mod band;
pub mod fields;
pub mod grid;
pub mod orientation;
pub mod overlap;
pub(crate) mod piece;

pub use average::{
    AveragedScalar, AveragedValues, AveragingSettings, AveragingState, FieldAverages,
    RunningAverage, SteadyState, SteadyVerdict,
};
pub use fields::{
    CoarseGrainer, DeriveSettings, Derived, Field, FieldSelection, NamedScalar, NamedValues,
    Sample, SamplingOptions,
};
pub use grid::{AnalysisError, Grid, GridSpec};
pub use orientation::alignment_angle;

/// The running averages of every field on the scene's default grid, sampled every
/// `sample_every_steps` steps from `start_time` (s) on, in batches of `batch_duration` s (default
/// 1 s) — what `lscd run --fields-out` and `lscd bench --fields` use.
pub fn all_fields_average(
    scene: &lsc_shared::scene::Scene,
    sim: &dyn crate::physics::Simulation,
    start_time: f64,
    sample_every_steps: Option<u64>,
    batch_duration: Option<f64>,
) -> Result<RunningAverage, AnalysisError> {
    let defaults = AveragingSettings::default();
    let settings = AveragingSettings {
        start_time,
        end_time: f64::INFINITY,
        sample_every_steps: sample_every_steps.unwrap_or(defaults.sample_every_steps),
        batch_duration: batch_duration.unwrap_or(defaults.batch_duration),
    };
    let grid = GridSpec::for_scene(scene, None).build()?;
    let grainer = CoarseGrainer::new(grid, FieldSelection::all(), SamplingOptions::default());
    let derive = DeriveSettings::for_particles(sim.state(), sim.bodies());
    RunningAverage::new(grainer, settings, derive)
}
