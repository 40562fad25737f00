//! The laboratory's statistics, shared by the verification suite and the report: estimates
//! with standard errors and degrees of freedom, Student-t intervals (statrs), Welch–
//! Satterthwaite combinations, batch means and their autocorrelation, the integrated
//! autocorrelation time of a series (the engine's estimator, re-exported) (`estimate`), and
//! least-squares lines, log–log slopes included (`fit`). The engine's running batch means are
//! `lsc_engine::analysis`'s; this is what is done with their results.

pub mod estimate;
pub mod fit;

pub use estimate::{
    CannotEstimate, Estimate, IntegratedAutocorrelation, batch_mean_estimate, difference,
    integrated_autocorrelation_time, linear_combination, student_t_975,
};
pub use fit::{LineFit, log_log_slope, ordinary_line_fit, weighted_line_fit};
