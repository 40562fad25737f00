//! lsc: the terminal client of the LSC daemon `lscd`.
//!
//! - [`ctl`]: `lsc list` and `lsc ctl N ...`, scriptable (plain text or JSON on stdout, errors on
//!   stderr, exit 0 ok / 2 rejected or bad input / 3 no such daemon or no answer);
//! - [`export`]: `lsc export REC.mcap --vtk DIR`, a recording as VTK files for ParaView;
//! - the interactive client: a [`source::Source`] (a live daemon over iceoryx2, or an MCAP
//!   recording) feeds [`app::App`], keys become [`input::Action`]s, [`views`] draw the state.
//!
//! Everything the client and the daemon must agree on (service names and settings, frames,
//! catalogue of fields, recording topics and decoders) comes from `lsc-shared`.

#![warn(missing_docs)]

pub mod app;
pub mod cli;
pub mod client;
pub mod ctl;
pub mod export;
pub mod failure;
pub mod format;
pub mod history;
pub mod input;
pub mod launch;
pub mod palette;
pub mod params;
pub mod run;
pub mod source;
pub mod synthetic;
pub mod views;
