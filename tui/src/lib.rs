//! lsc: the terminal client of the LSC daemon `lscd`. The commands of the `lsc` binary
//! (`src/bin/lsc/commands/`: attach, demo, replay, list, ctl, export) are built on this library:
//!
//! - [`bus_client`]: the client end of a daemon's iceoryx2 services (find the daemons, read a
//!   status, a control round trip), with [`failure`] for how a command fails;
//! - the interactive client: a [`source::Source`] (a live daemon over iceoryx2, or an MCAP
//!   recording) feeds [`app::App`], keys become [`input::Action`]s, [`views`] draw the state,
//!   [`event_loop`] ties them together.
//!
//! Everything the client and the daemon must agree on (service names and settings, frames,
//! catalogue of fields, recording topics and decoders) comes from `lsc-shared`.

#![warn(missing_docs)]

pub mod app;
pub mod bus_client;
pub mod event_loop;
pub mod failure;
pub mod history;
pub mod input;
pub mod palette;
pub mod params;
pub mod source;
#[cfg(feature = "test-support")]
pub mod synthetic;
pub mod view_options;
pub mod views;
pub mod wall_clock;
