//! lsc-daemon: `lscd`, the engine ([`lsc_engine`]) served as a daemon (the live services over
//! iceoryx2, control, MCAP recording, checkpoints) and the laboratory around it (verification
//! cases, benchmarks, sweeps, the study's report).

// Axis loops (`for a in 0..3`) index several 3-vectors at once; iterator forms read worse.
#![allow(clippy::needless_range_loop)]

pub mod args;
pub mod bench;
pub mod compare;
pub mod crosscheck;
pub mod error;
pub mod plot;
pub mod report;
pub mod run;
pub mod service;
pub mod stats;
pub mod sweep;
pub mod verify;
