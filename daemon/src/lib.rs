//! lsc-daemon: the LSC simulation engine (DEM of spheres and multisphere grains with the paper's
//! visco-elastic Hertz–Mindlin contacts), its scenes, verification cases and benchmarks, used by
//! the `lscd` binary.

// Axis loops (`for a in 0..3`) index several 3-vectors at once; iterator forms read worse.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod args;
pub mod bench;
pub mod error;
pub mod launch;
pub mod math;
pub mod physics;
pub mod report;
pub mod scene;
pub mod service;
pub mod shape;
pub mod sweep;
pub mod verify;
