//! lsc-shared: what the LSC daemon (`lscd`) and its client (`lsc`) both need to agree on —
//! the scene description and its validation (SI units throughout).

pub mod scene;
