//! The digests of a checkpoint: the SHA-256 of its content (its `checksum`) and a digest of
//! every key of its scene (`scene_digest`), which names what an edit changed.

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// Hex SHA-256 of `bytes`.
pub(super) fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Hex digits kept of each scene key's SHA-256 (64 bits: an accidental match is out of reach).
const SCENE_DIGEST_HEX: usize = 16;

/// A digest of every key of a scene's TOML: dotted key (`material.friction`, `body[2].position`)
/// → the first [`SCENE_DIGEST_HEX`] hex digits of the SHA-256 of its value. Text that is not
/// TOML gives one key, `(scene_toml)`, of the whole text.
pub fn scene_digest(scene_toml: &str) -> BTreeMap<String, String> {
    scene_leaves(scene_toml)
        .into_iter()
        .map(|(key, text)| {
            (
                key,
                sha256_hex(text.as_bytes())[..SCENE_DIGEST_HEX].to_string(),
            )
        })
        .collect()
}

/// Every leaf of a scene's TOML by dotted key, as JSON text (what [`scene_digest`] hashes).
fn scene_leaves(scene_toml: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    match scene_toml.parse::<toml::Table>() {
        Ok(table) => flatten_toml("", &toml::Value::Table(table), &mut out),
        Err(_) => {
            out.insert("(scene_toml)".to_string(), scene_toml.to_string());
        }
    }
    out
}

fn flatten_toml(key: &str, value: &toml::Value, out: &mut BTreeMap<String, String>) {
    let join = |k: &str| {
        if key.is_empty() {
            k.to_string()
        } else {
            format!("{key}.{k}")
        }
    };
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                flatten_toml(&join(k), v, out);
            }
        }
        toml::Value::Array(items) if items.iter().any(toml::Value::is_table) => {
            for (k, v) in items.iter().enumerate() {
                flatten_toml(&format!("{key}[{k}]"), v, out);
            }
        }
        leaf => {
            let text = serde_json::to_string(leaf).unwrap_or_else(|_| leaf.to_string());
            out.insert(key.to_string(), text);
        }
    }
}

/// What differs between the scene digest written (`written`) and the scene now in the file
/// (`scene_toml`): one line per key changed or added (with its value now) or removed.
pub(super) fn scene_edits(written: &BTreeMap<String, String>, scene_toml: &str) -> Vec<String> {
    let leaves = scene_leaves(scene_toml);
    let now = scene_digest(scene_toml);
    let mut edits = Vec::new();
    for (key, digest) in &now {
        let value = lsc_shared::format::clipped(&leaves[key]);
        match written.get(key) {
            Some(d) if d == digest => {}
            Some(_) => edits.push(format!("scene_toml: {key} changed (now {value})")),
            None => edits.push(format!("scene_toml: {key} added (= {value})")),
        }
    }
    for key in written.keys().filter(|k| !now.contains_key(*k)) {
        edits.push(format!("scene_toml: {key} removed"));
    }
    edits
}
