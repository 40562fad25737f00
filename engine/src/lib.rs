//! lsc-engine: the LSC simulation engine as a library. DEM of spheres and multisphere grains with
//! the paper's visco-elastic Hertz–Mindlin contacts ([`physics`]), the split-bottom shear cell and
//! its presets ([`scene`]), the multisphere shapes with exact volumes and inertia ([`shape`]), and
//! the exact coarse-graining into fields, band and running averages ([`analysis`]).
//!
//! It has no bus, async runtime, recording, plotting or command line: `lscd` (crate `lsc-daemon`)
//! serves it over iceoryx2 and records it to MCAP; `examples/band_averages.rs` runs a scene with
//! the engine alone. Modules in dependency order: [`math`] ← [`shape`] ← [`physics`] ←
//! [`scene`] ← [`analysis`] (each imports only those before it, but `shape` and `physics` take the
//! paper's constants from [`scene::paper`]).

// Axis loops (`for a in 0..3`) index several 3-vectors at once; iterator forms read worse.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod math;
pub mod physics;
pub mod scene;
pub mod shape;
