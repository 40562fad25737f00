//! lsc-shared: what the LSC daemon (`lscd`) and its client (`lsc`) both need to agree on —
//! the scene description and its validation (SI units throughout), the live protocol over
//! iceoryx2, the catalogue of published averages and the encoding of MCAP recordings.

// Axis loops (`for a in 0..3`) index several 3-vectors at once; iterator forms read worse.
#![allow(clippy::needless_range_loop)]

pub mod fields;
pub mod format;
pub mod protocol;
pub mod record;
pub mod scene;
