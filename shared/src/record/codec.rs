//! What every payload's codec shares: the decode error, the Foxglove timestamp and float32
//! arrays as base64.

use crate::protocol::ProtocolError;
use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;
use serde_json::{Value, json};

/// Why a recorded message cannot be decoded.
#[derive(Debug)]
pub enum DecodeError {
    /// Not the JSON expected.
    Json(serde_json::Error),
    /// Bad base64 data.
    Base64(String),
    /// A frame of another protocol version, or truncated.
    Protocol(ProtocolError),
    /// A frame whose parts disagree with each other (what, and what is allowed).
    Malformed(String),
}

impl std::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Json(e) => write!(f, "not a recorded lsc message: {e}"),
            Self::Base64(e) => write!(f, "bad base64 data: {e}"),
            Self::Protocol(e) => write!(f, "{e}"),
            Self::Malformed(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for DecodeError {}

impl From<serde_json::Error> for DecodeError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e)
    }
}

impl From<ProtocolError> for DecodeError {
    fn from(e: ProtocolError) -> Self {
        Self::Protocol(e)
    }
}

/// A Foxglove `timestamp` of `wall_ns` (ns since the Unix epoch).
pub(super) fn timestamp(wall_ns: u64) -> Value {
    json!({"sec": wall_ns / 1_000_000_000, "nsec": wall_ns % 1_000_000_000})
}

/// `data` as base64 of its little-endian float32 bytes.
pub(super) fn floats_base64(data: &[f32]) -> String {
    let mut bytes = Vec::with_capacity(4 * data.len());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    BASE64.encode(bytes)
}

/// The float32 array of base64 `text` (little-endian), refused if not whole floats.
pub(super) fn floats_from_base64(text: &str) -> Result<Vec<f32>, DecodeError> {
    let bytes = BASE64
        .decode(text)
        .map_err(|e| DecodeError::Base64(e.to_string()))?;
    if bytes.len() % 4 != 0 {
        return Err(DecodeError::Base64(format!(
            "{} bytes is not a whole number of float32",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}
