//! lsc-shared: what the LSC daemon (`lscd`) and its client (`lsc`) both need to agree on —
//! the scene description and its validation (SI units throughout), the live protocol over
//! iceoryx2, the catalogue of published averages and the encoding of MCAP recordings.
//!
//! Modules in dependency order, each importing only those before it (no circles):
//! - [`scene`]: the scene description; imports no other module of this crate;
//! - [`protocol`]: the wire (names, frame header, frames, services); imports no other module;
//! - [`fields`]: the catalogue of averages and the layout of the fields slice; imports
//!   [`protocol`] (the fields header, protocol errors);
//! - [`record`]: the MCAP encoding; imports [`protocol`] and [`fields`];
//! - [`format`]: text forms of quantities (durations) for both programs; imports nothing;
//! - [`limits`]: the allowed range of every control value and its message; imports
//!   [`protocol`] and [`format`];
//! - [`bus`]: where one user's iceoryx2 shared memory lives and how every process makes its
//!   node; imports nothing;
//! - `vtk` (feature `vtk`): grains and fields as VTK files for ParaView; imports [`fields`] and
//!   [`record`];
//! - [`nullable`]: the serde helper writing non-finite numbers as `null`; imports nothing;
//! - [`console`]: standard output and error written without panicking (the [`note!`] line);
//!   imports nothing.
//!
//! So `protocol ← fields ← record`, with `scene` beside them. Feature `wire` (on by default)
//! brings the wire: `protocol`, `record`, `limits`, `bus` and the fields frame; the engine
//! (`lsc-engine`) takes this crate without it, so no iceoryx2 reaches the physics.

// Axis loops (`for a in 0..3`) index several 3-vectors at once; iterator forms read worse.
#![allow(clippy::needless_range_loop)]

#[cfg(feature = "wire")]
pub mod bus;
pub mod console;
pub mod fields;
pub mod format;
#[cfg(feature = "wire")]
pub mod limits;
pub mod nullable;
#[cfg(feature = "wire")]
pub mod protocol;
#[cfg(feature = "wire")]
pub mod record;
pub mod scene;
#[cfg(feature = "vtk")]
pub mod vtk;
