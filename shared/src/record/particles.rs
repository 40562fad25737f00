//! The `/particles` channel (`foxglove.PointCloud`): positions and orientations as float32,
//! the [`ParticlesHeader`] under `lsc`.

use super::FRAME_ID;
use super::codec::{DecodeError, floats_base64, floats_from_base64, timestamp};
use crate::protocol::{FLOATS_PER_PARTICLE, ParticlesHeader, ProtocolError};
use serde::Deserialize;
use serde_json::{Value, json};

/// Encode particles as a `foxglove.PointCloud` stamped `wall_ns` ([`CLOCK_POLICY`](super::CLOCK_POLICY)).
pub fn encode_particles(header: &ParticlesHeader, data: &[f32], wall_ns: u64) -> Vec<u8> {
    let names = ["x", "y", "z", "qw", "qx", "qy", "qz"];
    let fields: Vec<Value> = names
        .iter()
        .enumerate()
        .map(|(k, n)| json!({"name": n, "offset": 4 * k, "type": 7}))
        .collect();
    serde_json::to_vec(&json!({
        "timestamp": timestamp(wall_ns),
        "frame_id": FRAME_ID,
        "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "point_stride": 4 * FLOATS_PER_PARTICLE,
        "fields": fields,
        "data": floats_base64(data),
        "lsc": header,
    }))
    .unwrap_or_default()
}

#[derive(Deserialize)]
struct ParticlesRecord {
    data: String,
    lsc: ParticlesHeader,
}

/// Decode particles: the header and `count` × [`FLOATS_PER_PARTICLE`] floats.
pub fn decode_particles(bytes: &[u8]) -> Result<(ParticlesHeader, Vec<f32>), DecodeError> {
    let r: ParticlesRecord = serde_json::from_slice(bytes)?;
    r.lsc.header.check_recorded()?;
    let data = floats_from_base64(&r.data)?;
    let needed = r.lsc.count as usize * FLOATS_PER_PARTICLE;
    if data.len() < needed {
        return Err(ProtocolError::Truncated {
            needed,
            present: data.len(),
        }
        .into());
    }
    Ok((r.lsc, data))
}
