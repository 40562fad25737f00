//! The header every frame starts with (magic, protocol version, sequence, step, time) and why a
//! frame cannot be read: how both sides refuse a peer of another release.

use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Version of the payload types and service settings; bumped on any change to them.
pub const PROTOCOL_VERSION: u32 = 2;
/// First word of every header: "LSC" and a zero byte, little-endian.
pub const MAGIC: u32 = u32::from_le_bytes(*b"LSC\0");

/// Why a frame cannot be read.
#[derive(Debug, Clone, PartialEq)]
pub enum ProtocolError {
    /// The first word is not [`MAGIC`].
    BadMagic(u32),
    /// Another protocol version.
    Version {
        /// The peer's version.
        theirs: u32,
    },
    /// The slice is shorter than its header says.
    Truncated {
        /// Floats needed.
        needed: usize,
        /// Floats present.
        present: usize,
    },
}

impl fmt::Display for ProtocolError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadMagic(m) => write!(f, "not an lsc frame (magic {m:#010x})"),
            Self::Version { theirs } => write!(
                f,
                "the daemon speaks protocol version {theirs}, this program version {PROTOCOL_VERSION}: use an lsc and lscd of the same release"
            ),
            Self::Truncated { needed, present } => write!(
                f,
                "frame truncated: {present} values where the header announces {needed}"
            ),
        }
    }
}

impl std::error::Error for ProtocolError {}

/// The header at the start of every frame: magic and version let a reader refuse another
/// release's frames ([`check`](Self::check)), the sequence number shows lost frames.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("lsc::FrameHeader")]
pub struct FrameHeader {
    /// [`MAGIC`].
    pub magic: u32,
    /// [`PROTOCOL_VERSION`].
    pub version: u32,
    /// Sequence number of this frame on its stream, from 1; a gap means frames were lost.
    pub seq: u64,
    /// Simulation step the frame describes.
    pub step: u64,
    /// Simulated time, s.
    #[serde(with = "crate::nullable")]
    pub sim_time_s: f64,
}

impl Default for FrameHeader {
    fn default() -> Self {
        Self::new(0, 0, 0.0)
    }
}

impl FrameHeader {
    /// A header of this protocol version.
    pub fn new(seq: u64, step: u64, sim_time_s: f64) -> Self {
        Self {
            magic: MAGIC,
            version: PROTOCOL_VERSION,
            seq,
            step,
            sim_time_s,
        }
    }

    /// Ok when the frame is of this protocol version.
    pub fn check(&self) -> Result<(), ProtocolError> {
        if self.magic != MAGIC {
            return Err(ProtocolError::BadMagic(self.magic));
        }
        if self.version != PROTOCOL_VERSION {
            return Err(ProtocolError::Version {
                theirs: self.version,
            });
        }
        Ok(())
    }

    /// Check a header read back from a recording: the magic, and a version no newer than this
    /// program's. Recorded frames are JSON whose later fields have defaults, so recordings of
    /// earlier versions stay readable (protocol 1 lacks the error targets and the steady state).
    pub fn check_recorded(&self) -> Result<(), ProtocolError> {
        if self.magic != MAGIC {
            return Err(ProtocolError::BadMagic(self.magic));
        }
        if !(1..=PROTOCOL_VERSION).contains(&self.version) {
            return Err(ProtocolError::Version {
                theirs: self.version,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_versions_are_checked() {
        let mut h = FrameHeader::new(1, 2, 3.0);
        assert_eq!(h.check(), Ok(()));
        h.version = PROTOCOL_VERSION + 1;
        let e = h.check().expect_err("other version");
        assert!(e.to_string().contains("protocol version"), "{e}");
        h.magic = 7;
        assert!(matches!(h.check(), Err(ProtocolError::BadMagic(7))));
    }
}
