//! User headers of the two slice streams, fields and particles: what the `[f32]` payload holds
//! (how the fields slice is laid out is told by `fields::FieldsLayout`, next to the catalogue).

use super::FrameHeader;
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

/// Floats per published particle: x, y, z (m), then the orientation quaternion w, x, y, z.
pub const FLOATS_PER_PARTICLE: usize = 7;

/// Header of a fields frame: the slice holds `fields::FieldsLayout::len` floats.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Default, Serialize, Deserialize)]
#[type_name("lsc::FieldsHeader")]
pub struct FieldsHeader {
    /// Header (step and time of the last sample).
    pub header: FrameHeader,
    /// Grid cells along y.
    pub ny: u32,
    /// Grid cells along z.
    pub nz: u32,
    /// Samples averaged.
    pub samples: u64,
    /// Complete batches behind the standard errors.
    pub complete_batches: u64,
    /// Start of the averaging window, s.
    #[serde(with = "crate::protocol::nullable")]
    pub window_from_s: f64,
    /// Simulated time spanned by the samples, s.
    #[serde(with = "crate::protocol::nullable")]
    pub averaged_time_s: f64,
    /// Length of the periodic x extent averaged over, m.
    #[serde(with = "crate::protocol::nullable")]
    pub x_length_m: f64,
}

/// Header of a particles frame: `count` particles of [`FLOATS_PER_PARTICLE`] floats.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Default, Serialize, Deserialize)]
#[type_name("lsc::ParticlesHeader")]
pub struct ParticlesHeader {
    /// Header.
    pub header: FrameHeader,
    /// Grains in the run.
    pub total: u64,
    /// Grains in this frame (every `stride`-th).
    pub count: u64,
    /// Thinning: every this many grains is sent.
    pub stride: u32,
    /// [`FLOATS_PER_PARTICLE`].
    pub floats_per_particle: u32,
}
