//! The verification suite (`lscd verify`): the engine checked against analytic results
//! (`cases`), error against run time over time-step sweeps (`precision`), stiff and extreme
//! cases (`stability`), the statistical error of a sheared cell's averages (`statistics`) and
//! the safety of the shear phase's time step (`timestep_policy`).
//! `collision` and `scenes` are the setups they share; [`crate::plot`] draws their SVGs.
//!
//! Dependencies run one way: cases, precision, stability and statistics use collision and
//! scenes; none of those uses them back.

pub mod cases;
pub mod collision;
pub mod precision;
pub mod scenes;
pub mod stability;
pub mod statistics;
pub mod timestep_policy;

pub use cases::{VerifyReport, format_report, run_all};
