//! Analysis of the simulated state (DESIGN §4): exact coarse-graining on a y–z grid.

pub mod overlap;
