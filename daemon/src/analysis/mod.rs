//! Analysis of the simulated state (DESIGN §4): exact coarse-graining on a y–z grid.
//!
//! * [`grid`]: the grid of prisms over the periodic x and the exact sharing of sphere volumes
//!   and contact branch segments among its cells ([`overlap`] has the geometry);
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
pub mod band;
pub mod fields;
pub mod grid;
pub mod orientation;
pub mod overlap;

pub use average::{
    AveragedScalar, AveragedValues, AveragingSettings, FieldAverages, RunningAverage,
};
pub use fields::{
    CoarseGrainer, DeriveSettings, Derived, Field, FieldSelection, NamedScalar, NamedValues,
    Sample, SamplingOptions,
};
pub use grid::{AnalysisError, DEFAULT_CELL_SIZE_IN_DIAMETERS, Grid, GridScratch, GridSpec};
pub use orientation::{FLOW_DIRECTION, alignment_angle};
