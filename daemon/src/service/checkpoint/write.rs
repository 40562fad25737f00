//! Writing a checkpoint: sealed with the SHA-256 of its content and written atomically
//! (temporary file + rename), so a crash or a full disk never leaves half a checkpoint.

use super::digest::sha256_hex;
use super::{CHECKSUM_PREFIX, Checkpoint};
use crate::service::state_files::write_atomically;
use std::path::Path;

impl Checkpoint {
    /// Write atomically to `path` with permission bits `mode`, sealed with its checksum.
    pub fn write(&self, path: &Path, mode: u32) -> Result<(), String> {
        let text = self.sealed_text(path)?;
        write_atomically(path, mode, |file| {
            use std::io::Write;
            file.write_all(text.as_bytes())?;
            file.write_all(b"\n")
        })
    }

    /// The JSON text of the checkpoint with its `checksum` member first: the SHA-256 of the text
    /// without it, which is the text itself after `{` (serialising one value is deterministic).
    pub fn sealed_text(&self, path: &Path) -> Result<String, String> {
        let text = self.unsealed_text(path)?;
        let checksum = sha256_hex(text.as_bytes());
        Ok(format!(
            "{{\"checksum\":\"{CHECKSUM_PREFIX}{checksum}\",{}",
            &text[1..]
        ))
    }

    /// The checksum of the content: `sha256:HEX` of the JSON of every member but `checksum`.
    pub fn content_checksum(&self) -> Result<String, String> {
        let text = self.unsealed_text(Path::new("checkpoint"))?;
        Ok(format!("{CHECKSUM_PREFIX}{}", sha256_hex(text.as_bytes())))
    }

    fn unsealed_text(&self, path: &Path) -> Result<String, String> {
        let encode = |c: &Checkpoint| {
            serde_json::to_string(c).map_err(|e| format!("cannot encode {}: {e}", path.display()))
        };
        if self.checksum.is_none() {
            return encode(self);
        }
        // Only the member of a read checkpoint is left out (rare: tests, re-sealing).
        let mut bare = self.clone();
        bare.checksum = None;
        encode(&bare)
    }
}
