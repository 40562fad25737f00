//! Fixed-size UTF-8 text, so that event and reply frames stay plain `#[repr(C)]` data in shared
//! memory.

use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Bytes of text in an [`EventFrame`](super::EventFrame) or [`ControlReply`](super::ControlReply).
pub const TEXT_BYTES: usize = 240;

/// UTF-8 text of at most [`TEXT_BYTES`] bytes in a fixed buffer (cut at a character boundary).
#[repr(C)]
#[derive(Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lsc::Text")]
pub struct Text {
    len: u32,
    bytes: [u8; TEXT_BYTES],
}

/// The fields of [`Text`] (name, offset, size in bytes), for the protocol's layout table.
pub const TEXT_FIELDS: [(&str, usize, usize); 2] = [
    (
        "len",
        std::mem::offset_of!(Text, len),
        std::mem::size_of::<u32>(),
    ),
    ("bytes", std::mem::offset_of!(Text, bytes), TEXT_BYTES),
];

impl Default for Text {
    fn default() -> Self {
        Self {
            len: 0,
            bytes: [0; TEXT_BYTES],
        }
    }
}

impl Text {
    /// `s`, cut to fit at a character boundary.
    pub fn new(s: &str) -> Self {
        let mut end = s.len().min(TEXT_BYTES);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        let mut t = Self::default();
        t.bytes[..end].copy_from_slice(&s.as_bytes()[..end]);
        t.len = end as u32;
        t
    }

    /// The text (empty if the bytes are not valid UTF-8).
    pub fn as_str(&self) -> &str {
        let n = (self.len as usize).min(TEXT_BYTES);
        std::str::from_utf8(&self.bytes[..n]).unwrap_or("")
    }
}

impl Serialize for Text {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Self::new(&String::deserialize(d)?))
    }
}

impl fmt::Debug for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_cut_at_a_character_boundary() {
        let long = "é".repeat(200);
        let t = Text::new(&long);
        assert!(t.as_str().len() <= TEXT_BYTES);
        assert!(long.starts_with(t.as_str()));
        assert_eq!(Text::new("paused").as_str(), "paused");
    }
}
