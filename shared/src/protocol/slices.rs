//! User headers of the three slice streams, fields, particles and grains: what the `[f32]`
//! payload holds (how the fields slice is laid out is told by `fields::FieldsLayout`, next to
//! the catalogue).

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
    #[serde(with = "crate::nullable")]
    pub window_from_s: f64,
    /// Simulated time spanned by the samples, s.
    #[serde(with = "crate::nullable")]
    pub averaged_time_s: f64,
    /// Length of the periodic x extent averaged over, m.
    #[serde(with = "crate::nullable")]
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

/// Floats per grain in a grains frame (and the recording's `/grains` `lsc.grains` array): the
/// long axis x, y, z (a unit vector; NaN for a plain sphere) and θx (rad, NaN for a plain
/// sphere).
pub const FLOATS_PER_GRAIN: usize = 4;
/// Floats per subsphere in a grains frame (and the recording's `/grains` `lsc.spheres` array):
/// x, y, z (m), radius (m), vx, vy, vz (m/s, the rigid body's v + ω × arm).
pub const FLOATS_PER_SPHERE: usize = 7;

/// Header of a grains frame, the particles frame's grains with their subspheres (for clients
/// that draw rods): the slice holds `grain_count` × [`FLOATS_PER_GRAIN`] floats, then
/// `grain_count` sphere counts (whole numbers as floats: how many of the spheres, after those of
/// the grains before, are this grain's), then `sphere_count` × [`FLOATS_PER_SPHERE`] floats.
/// Grain k of a frame is grain k·`stride` of the run, as in the particles frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Default, Serialize, Deserialize)]
#[type_name("lsc::GrainsHeader")]
pub struct GrainsHeader {
    /// Header: the particles frame's of the same snapshot.
    pub header: FrameHeader,
    /// Grains in the run.
    pub total: u64,
    /// Grains in this frame (every `stride`-th).
    pub grain_count: u32,
    /// Subspheres in this frame.
    pub sphere_count: u32,
    /// Thinning: every this many grains is sent.
    pub stride: u32,
    /// [`FLOATS_PER_GRAIN`].
    pub floats_per_grain: u32,
    /// [`FLOATS_PER_SPHERE`].
    pub floats_per_sphere: u32,
    /// Zero.
    pub reserved: u32,
}

impl GrainsHeader {
    /// Floats of the slice this header announces.
    pub fn slice_len(&self) -> usize {
        let grains = self.grain_count as usize;
        grains * (FLOATS_PER_GRAIN + 1) + self.sphere_count as usize * FLOATS_PER_SPHERE
    }
}
