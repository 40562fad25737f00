//! The `/fields` channel (`foxglove.Grid`): the cell fields and their errors as a grid, the rest
//! of the live slice under `lsc`, lossless.

use super::FRAME_ID;
use super::codec::{DecodeError, floats_base64, floats_from_base64, timestamp};
use crate::fields::{CATALOGUE, FieldsFrame, FieldsLayout, Shape};
use crate::protocol::{FieldsHeader, ProtocolError};
use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;
use serde::{Deserialize, Serialize};
use serde_json::json;

#[derive(Serialize, Deserialize)]
struct FieldsExtension {
    header: FieldsHeader,
    rest: String,
}

#[derive(Deserialize)]
struct FieldsRecord {
    data: String,
    lsc: FieldsExtension,
}

/// Catalogue indices of the cell fields (the grid's fields) and of the rest.
fn split_catalogue() -> (Vec<usize>, Vec<usize>) {
    (0..CATALOGUE.len()).partition(|&i| CATALOGUE[i].shape == Shape::Cells)
}

/// Encode a fields frame as a `foxglove.Grid` with the `lsc` extension (lossless): rows along z,
/// columns along y, uniform cells of the first cell's size, stamped `wall_ns` ([`CLOCK_POLICY`](super::CLOCK_POLICY)).
pub fn encode_fields(header: &FieldsHeader, data: &[f32], wall_ns: u64) -> Vec<u8> {
    let layout = FieldsLayout::of(header);
    let (cells, others) = split_catalogue();
    let value = |i: usize| data.get(i).copied().unwrap_or(f32::NAN);
    let mut fields = Vec::new();
    for (k, &i) in cells.iter().enumerate() {
        let name = CATALOGUE[i].name;
        fields.push(json!({"name": name, "offset": 8 * k, "type": 7}));
        fields.push(json!({"name": format!("{name}_error"), "offset": 8 * k + 4, "type": 7}));
    }
    let cell_stride = 8 * cells.len();
    let mut bytes = Vec::with_capacity(cell_stride * layout.ny * layout.nz);
    for c in 0..layout.ny * layout.nz {
        for &i in &cells {
            let (v, e) = layout.entry(i);
            bytes.extend_from_slice(&value(v.start + c).to_le_bytes());
            bytes.extend_from_slice(&value(e.start + c).to_le_bytes());
        }
    }
    let mut rest: Vec<f32> = layout
        .y_edges()
        .chain(layout.z_edges())
        .map(value)
        .collect();
    for &i in &others {
        let (v, e) = layout.entry(i);
        rest.extend(v.chain(e).map(value));
    }
    let first = |r: std::ops::Range<usize>| (value(r.start), value(r.start + 1) - value(r.start));
    let (y0, dy) = first(layout.y_edges());
    let (z0, dz) = first(layout.z_edges());
    serde_json::to_vec(&json!({
        "timestamp": timestamp(wall_ns),
        "frame_id": FRAME_ID,
        // The grid's x axis (columns) is the cell's y, its y axis (rows) the cell's z: a 120°
        // rotation about (1, 1, 1), which takes x to y and y to z.
        "pose": {"position": {"x": 0.0, "y": y0, "z": z0},
                 "orientation": {"x": 0.5, "y": 0.5, "z": 0.5, "w": 0.5}},
        "column_count": layout.ny,
        "cell_size": {"x": dy, "y": dz},
        "row_stride": cell_stride * layout.ny,
        "cell_stride": cell_stride,
        "fields": fields,
        "data": BASE64.encode(bytes),
        "lsc": FieldsExtension { header: *header, rest: floats_base64(&rest) },
    }))
    .unwrap_or_default()
}

/// Decode a fields frame (checks the version and the lengths).
pub fn decode_fields(bytes: &[u8]) -> Result<FieldsFrame, DecodeError> {
    let r: FieldsRecord = serde_json::from_slice(bytes)?;
    let header = r.lsc.header;
    header.header.check_recorded()?;
    let layout = FieldsLayout::of(&header);
    let (cells, others) = split_catalogue();
    let grid = floats_from_base64(&r.data)?;
    let rest = floats_from_base64(&r.lsc.rest)?;
    let n = layout.ny * layout.nz;
    let rest_needed: usize = layout.ny
        + layout.nz
        + 2
        + others
            .iter()
            .map(|&i| 2 * layout.values_of(CATALOGUE[i].shape))
            .sum::<usize>();
    for (needed, present) in [(2 * cells.len() * n, grid.len()), (rest_needed, rest.len())] {
        if present < needed {
            return Err(ProtocolError::Truncated { needed, present }.into());
        }
    }
    let mut data = vec![f32::NAN; layout.len()];
    for c in 0..n {
        for (k, &i) in cells.iter().enumerate() {
            let (v, e) = layout.entry(i);
            data[v.start + c] = grid[2 * (c * cells.len() + k)];
            data[e.start + c] = grid[2 * (c * cells.len() + k) + 1];
        }
    }
    let mut from = rest.iter().copied();
    let mut fill = |r: std::ops::Range<usize>| {
        for slot in &mut data[r] {
            *slot = from.next().unwrap_or(f32::NAN);
        }
    };
    fill(layout.y_edges());
    fill(layout.z_edges());
    for &i in &others {
        let (v, e) = layout.entry(i);
        fill(v);
        fill(e);
    }
    Ok(FieldsFrame::recorded(header, data)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::FrameHeader;
    use serde_json::Value;

    #[test]
    fn fields_round_trip_bit_for_bit() {
        let header = FieldsHeader {
            header: FrameHeader::new(1, 10, 0.5),
            ny: 3,
            nz: 2,
            window_from_s: f64::NAN,
            ..FieldsHeader::default()
        };
        let n = FieldsLayout::of(&header).len();
        let data: Vec<f32> = (0..n).map(|i| i as f32 * 0.5 - 3.0).collect();
        let encoded = encode_fields(&header, &data, 1_765_000_000_500_000_000);
        let frame = decode_fields(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(frame.data, data);
        assert!(frame.header.window_from_s.is_nan());
        let grid: Value = serde_json::from_slice(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(grid["column_count"], 3);
        let bytes = BASE64
            .decode(grid["data"].as_str().unwrap_or(""))
            .unwrap_or_default();
        assert_eq!(
            bytes.len(),
            grid["row_stride"].as_u64().unwrap_or(0) as usize * 2
        );
    }
}
