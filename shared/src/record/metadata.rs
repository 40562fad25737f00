//! The MCAP metadata records and the one clock of a recording.

/// Metadata record with the scene.
pub const METADATA_SCENE: &str = "lsc.scene";
/// Metadata record with the build and segment.
pub const METADATA_BUILD: &str = "lsc.build";

/// Why every timestamp of a recording is wall clock, in one sentence for the docs and the MCAP
/// `lsc.build` metadata.
pub const CLOCK_POLICY: &str = "log time, publish time and every message timestamp are the wall \
clock (ns since the Unix epoch) when the message was recorded: it only moves forward, through \
pauses, rewinds and resumed segments, and it is what replay paces by; simulated time is in \
every payload (header.sim_time_s)";
