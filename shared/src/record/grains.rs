//! The `/grains` channel (`foxglove.SceneUpdate`): each grain as entities of spheres coloured by
//! θx, the [`GrainsSnapshot`] under `lsc`.

use super::FRAME_ID;
use super::codec::{DecodeError, floats_base64, floats_from_base64, timestamp};
use crate::protocol::{
    FLOATS_PER_GRAIN, FLOATS_PER_SPHERE, FrameHeader, GrainsHeader, ProtocolError,
};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// One subsphere of a recorded grain (float32, as recorded).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RecordedSphere {
    /// Centre, m.
    pub position: [f32; 3],
    /// Radius, m.
    pub radius: f32,
    /// Velocity of the centre (the rigid body's v + ω × arm for a subsphere), m/s.
    pub velocity: [f32; 3],
}

/// One grain of a `/grains` message: a rigid body with its subspheres, or a plain sphere.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RecordedGrain {
    /// Index of the body in the run (of the sphere, in a scene of spheres).
    pub id: u64,
    /// Long axis (body x) in the cell frame, unit vector; NaN for a plain sphere.
    pub axis: [f32; 3],
    /// θx, the angle of the axis to the flow direction x folded into [0, π/2], rad (the
    /// paper's θx, `lscd`'s `theta_x` fields); NaN for a plain sphere.
    pub theta_x_rad: f32,
    /// How many of the snapshot's spheres, following those of the grains before, are this
    /// grain's.
    pub sphere_count: u32,
}

/// The grains of one `/grains` message: recorded with the particles snapshot (same header,
/// same thinning), for Foxglove (a `foxglove.SceneUpdate`) and for `lsc export --vtk`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GrainsSnapshot {
    /// Header: the particles stream's, of the same snapshot.
    pub header: FrameHeader,
    /// Grains in the run.
    pub total: u64,
    /// Thinning: every `stride`-th grain is recorded.
    pub stride: u32,
    /// The grains recorded, in index order.
    pub grains: Vec<RecordedGrain>,
    /// Their subspheres, grain after grain (`sphere_count` each).
    pub spheres: Vec<RecordedSphere>,
}

impl GrainsSnapshot {
    /// The snapshot as a live grains frame (`lsc/N/grains`, laid out as [`GrainsHeader`] says;
    /// the ids are implied by the order and the stride, as in the particles frame).
    pub fn to_frame(&self) -> (GrainsHeader, Vec<f32>) {
        let header = GrainsHeader {
            header: self.header,
            total: self.total,
            grain_count: self.grains.len() as u32,
            sphere_count: self.spheres.len() as u32,
            stride: self.stride,
            floats_per_grain: FLOATS_PER_GRAIN as u32,
            floats_per_sphere: FLOATS_PER_SPHERE as u32,
            reserved: 0,
        };
        let mut data = Vec::with_capacity(header.slice_len());
        for g in &self.grains {
            data.extend_from_slice(&g.axis);
            data.push(g.theta_x_rad);
        }
        data.extend(self.grains.iter().map(|g| g.sphere_count as f32));
        for s in &self.spheres {
            data.extend_from_slice(&s.position);
            data.push(s.radius);
            data.extend_from_slice(&s.velocity);
        }
        (header, data)
    }

    /// The snapshot of a live grains frame, grain k with id k·stride; the error says how the
    /// frame disagrees with its header.
    pub fn from_frame(header: &GrainsHeader, data: &[f32]) -> Result<Self, DecodeError> {
        header.header.check_recorded()?;
        let bad = |what: String| Err(DecodeError::Malformed(format!("grains frame: {what}")));
        if (
            header.floats_per_grain as usize,
            header.floats_per_sphere as usize,
        ) != (FLOATS_PER_GRAIN, FLOATS_PER_SPHERE)
        {
            return bad(format!(
                "{} floats per grain and {} per sphere: allowed {FLOATS_PER_GRAIN} and {FLOATS_PER_SPHERE}",
                header.floats_per_grain, header.floats_per_sphere
            ));
        }
        if data.len() != header.slice_len() {
            return bad(format!(
                "{} floats for {} grains of {} spheres: allowed {}",
                data.len(),
                header.grain_count,
                header.sphere_count,
                header.slice_len()
            ));
        }
        let n = header.grain_count as usize;
        let (grains, rest) = data.split_at(n * FLOATS_PER_GRAIN);
        let (counts, spheres) = rest.split_at(n);
        let counted: f64 = counts.iter().map(|&c| f64::from(c)).sum();
        if counted != f64::from(header.sphere_count) || counts.iter().any(|c| c.fract() != 0.0) {
            return bad(format!(
                "sphere counts sum to {counted}: allowed whole numbers summing to {}",
                header.sphere_count
            ));
        }
        Ok(Self {
            header: header.header,
            total: header.total,
            stride: header.stride,
            grains: grains
                .chunks_exact(FLOATS_PER_GRAIN)
                .zip(counts)
                .enumerate()
                .map(|(k, (g, &count))| RecordedGrain {
                    id: (k * header.stride as usize) as u64,
                    axis: [g[0], g[1], g[2]],
                    theta_x_rad: g[3],
                    sphere_count: count as u32,
                })
                .collect(),
            spheres: spheres
                .chunks_exact(FLOATS_PER_SPHERE)
                .map(|s| RecordedSphere {
                    position: [s[0], s[1], s[2]],
                    radius: s[3],
                    velocity: [s[4], s[5], s[6]],
                })
                .collect(),
        })
    }

    /// Every grain with its subspheres.
    pub fn grains_with_spheres(&self) -> impl Iterator<Item = (&RecordedGrain, &[RecordedSphere])> {
        let mut from = 0;
        self.grains.iter().map(move |g| {
            let to = (from + g.sphere_count as usize).min(self.spheres.len());
            let spheres = &self.spheres[from.min(to)..to];
            from = to;
            (g, spheres)
        })
    }
}

/// Colour of a grain in `/grains` (RGBA, 0 to 1) by its θx (rad): the viridis colour map over
/// θx from 0 (aligned with the flow: dark violet #440154) through 45° (teal #21918c) to 90°
/// (across the flow: yellow #fde725), linear between its five stops; grey for a plain sphere
/// (θx NaN).
pub fn theta_x_colour(theta_x_rad: f32) -> [f32; 4] {
    const VIRIDIS: [[f32; 3]; 5] = [
        [
            0x44 as f32 / 255.0,
            0x01 as f32 / 255.0,
            0x54 as f32 / 255.0,
        ],
        [
            0x3b as f32 / 255.0,
            0x52 as f32 / 255.0,
            0x8b as f32 / 255.0,
        ],
        [
            0x21 as f32 / 255.0,
            0x91 as f32 / 255.0,
            0x8c as f32 / 255.0,
        ],
        [
            0x5e as f32 / 255.0,
            0xc9 as f32 / 255.0,
            0x62 as f32 / 255.0,
        ],
        [
            0xfd as f32 / 255.0,
            0xe7 as f32 / 255.0,
            0x25 as f32 / 255.0,
        ],
    ];
    if !theta_x_rad.is_finite() {
        return [0.7, 0.7, 0.7, 1.0];
    }
    let t = (theta_x_rad / std::f32::consts::FRAC_PI_2).clamp(0.0, 1.0) * 4.0;
    let k = (t.floor() as usize).min(3);
    let f = t - k as f32;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    [
        a[0] + f * (b[0] - a[0]),
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
        1.0,
    ]
}

#[derive(Serialize, Deserialize)]
struct GrainsExtension {
    header: FrameHeader,
    total: u64,
    stride: u32,
    ids: Vec<u64>,
    sphere_counts: Vec<u32>,
    grains: String,
    spheres: String,
}

#[derive(Deserialize)]
struct GrainsRecord {
    lsc: GrainsExtension,
}

/// `v` as the shortest decimal that reads back as the same float32: JSON numbers are f64, and
/// an f32 widened to f64 prints with 17 digits (0.0012000000569… for 0.0012), which doubles the
/// size of a `/grains` message.
fn short(v: f32) -> f64 {
    v.to_string().parse().unwrap_or(f64::from(v))
}

/// Encode grains as a `foxglove.SceneUpdate` stamped `wall_ns` ([`CLOCK_POLICY`](super::CLOCK_POLICY)): a deletion
/// of every entity before (so a change of thinning leaves none behind), then one entity per
/// grain, id its index, with one `spheres` primitive per subsphere (size = diameter, colour
/// [`theta_x_colour`]) and θx in degrees as metadata; under `lsc` the snapshot itself (ids,
/// sphere counts, and base64 float32 axes, θx, subsphere centres, radii and velocities), which
/// is what [`decode_grains`] reads. Subspheres with a non-finite centre or radius are left out
/// of the entities (the schema wants numbers), not out of `lsc`.
pub fn encode_grains(snapshot: &GrainsSnapshot, wall_ns: u64) -> Vec<u8> {
    let stamp = timestamp(wall_ns);
    let entities: Vec<Value> = snapshot
        .grains_with_spheres()
        .map(|(grain, spheres)| {
            // Three decimals: a colour step of 1/1000 is not seen, and every sphere repeats it.
            let [r, g, b, a] =
                theta_x_colour(grain.theta_x_rad).map(|c| (f64::from(c) * 1e3).round() / 1e3);
            let primitives: Vec<Value> = spheres
                .iter()
                .filter(|s| s.position.iter().all(|v| v.is_finite()) && s.radius.is_finite())
                .map(|s| {
                    let d = short(2.0 * s.radius);
                    let [x, y, z] = s.position.map(short);
                    json!({
                        "pose": {
                            "position": {"x": x, "y": y, "z": z},
                            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                        },
                        "size": {"x": d, "y": d, "z": d},
                        "color": {"r": r, "g": g, "b": b, "a": a},
                    })
                })
                .collect();
            let metadata: Vec<Value> = if grain.theta_x_rad.is_finite() {
                vec![json!({
                    "key": "theta_x_deg",
                    "value": format!("{:.2}", grain.theta_x_rad.to_degrees()),
                })]
            } else {
                Vec::new()
            };
            json!({
                "timestamp": stamp,
                "frame_id": FRAME_ID,
                "id": grain.id.to_string(),
                "lifetime": {"sec": 0, "nsec": 0},
                "frame_locked": false,
                "metadata": metadata,
                "arrows": [], "cubes": [], "spheres": primitives, "cylinders": [],
                "lines": [], "triangles": [], "texts": [], "models": [],
            })
        })
        .collect();
    let grains: Vec<f32> = snapshot
        .grains
        .iter()
        .flat_map(|g| [g.axis[0], g.axis[1], g.axis[2], g.theta_x_rad])
        .collect();
    let spheres: Vec<f32> = snapshot
        .spheres
        .iter()
        .flat_map(|s| {
            let (p, v) = (s.position, s.velocity);
            [p[0], p[1], p[2], s.radius, v[0], v[1], v[2]]
        })
        .collect();
    serde_json::to_vec(&json!({
        // Type 1: ALL, every entity of the topic recorded before.
        "deletions": [{"timestamp": stamp, "type": 1, "id": ""}],
        "entities": entities,
        "lsc": GrainsExtension {
            header: snapshot.header,
            total: snapshot.total,
            stride: snapshot.stride,
            ids: snapshot.grains.iter().map(|g| g.id).collect(),
            sphere_counts: snapshot.grains.iter().map(|g| g.sphere_count).collect(),
            grains: floats_base64(&grains),
            spheres: floats_base64(&spheres),
        },
    }))
    .unwrap_or_default()
}

/// Decode a `/grains` message (checks the version and that the arrays agree in length).
pub fn decode_grains(bytes: &[u8]) -> Result<GrainsSnapshot, DecodeError> {
    let r: GrainsRecord = serde_json::from_slice(bytes)?;
    let x = r.lsc;
    x.header.check_recorded()?;
    let grains = floats_from_base64(&x.grains)?;
    let spheres = floats_from_base64(&x.spheres)?;
    let n = x.ids.len();
    let sphere_total: usize = x.sphere_counts.iter().map(|&c| c as usize).sum();
    if x.sphere_counts.len() != n {
        return Err(DecodeError::Json(
            <serde_json::Error as serde::de::Error>::custom(format!(
                "grains lsc.sphere_counts has {} entries for {n} lsc.ids: allowed one per grain",
                x.sphere_counts.len()
            )),
        ));
    }
    for (needed, present) in [
        (FLOATS_PER_GRAIN * n, grains.len()),
        (FLOATS_PER_SPHERE * sphere_total, spheres.len()),
    ] {
        if present < needed {
            return Err(ProtocolError::Truncated { needed, present }.into());
        }
    }
    Ok(GrainsSnapshot {
        header: x.header,
        total: x.total,
        stride: x.stride,
        grains: (0..n)
            .map(|k| {
                let g = &grains[FLOATS_PER_GRAIN * k..];
                RecordedGrain {
                    id: x.ids[k],
                    axis: [g[0], g[1], g[2]],
                    theta_x_rad: g[3],
                    sphere_count: x.sphere_counts[k],
                }
            })
            .collect(),
        spheres: spheres
            .chunks_exact(FLOATS_PER_SPHERE)
            .take(sphere_total)
            .map(|s| RecordedSphere {
                position: [s[0], s[1], s[2]],
                radius: s[3],
                velocity: [s[4], s[5], s[6]],
            })
            .collect(),
    })
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// Two grains: a rod of two subspheres along x (θx 0) and a plain sphere.
    pub(in crate::record) fn sample_grains() -> GrainsSnapshot {
        let sphere = |x: f32, r: f32| RecordedSphere {
            position: [x, 0.5e-3, 2e-3],
            radius: r,
            velocity: [0.01, 0.0, -0.02],
        };
        GrainsSnapshot {
            header: FrameHeader::new(4, 120, 0.012),
            total: 6,
            stride: 3,
            grains: vec![
                RecordedGrain {
                    id: 0,
                    axis: [1.0, 0.0, 0.0],
                    theta_x_rad: 0.0,
                    sphere_count: 2,
                },
                RecordedGrain {
                    id: 3,
                    axis: [f32::NAN; 3],
                    theta_x_rad: f32::NAN,
                    sphere_count: 1,
                },
            ],
            spheres: vec![
                sphere(1e-3, 0.4e-3),
                sphere(1.8e-3, 0.4e-3),
                sphere(5e-3, 0.6e-3),
            ],
        }
    }

    /// The live grains frame carries the snapshot bit for bit (ids from the stride), and a frame
    /// whose parts disagree is refused naming what.
    #[test]
    fn grains_round_trip_through_the_live_frame() {
        let snapshot = sample_grains();
        let (header, data) = snapshot.to_frame();
        assert_eq!((header.grain_count, header.sphere_count), (2, 3));
        assert_eq!(data.len(), header.slice_len());
        assert_eq!(
            data.len(),
            2 * (FLOATS_PER_GRAIN + 1) + 3 * FLOATS_PER_SPHERE
        );
        let back = GrainsSnapshot::from_frame(&header, &data).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.header, snapshot.header);
        assert_eq!((back.total, back.stride), (6, 3));
        assert_eq!(back.spheres, snapshot.spheres);
        for (a, b) in back.grains.iter().zip(&snapshot.grains) {
            assert_eq!((a.id, a.sphere_count), (b.id, b.sphere_count));
            assert_eq!(a.theta_x_rad.to_bits(), b.theta_x_rad.to_bits());
            assert_eq!(a.axis.map(f32::to_bits), b.axis.map(f32::to_bits));
        }
        let short = GrainsSnapshot::from_frame(&header, &data[1..]);
        assert!(
            short
                .as_ref()
                .is_err_and(|e| e.to_string().contains("allowed 31")),
            "{short:?}"
        );
        let mut miscounted = data.clone();
        miscounted[2 * FLOATS_PER_GRAIN] = 3.0;
        let e = GrainsSnapshot::from_frame(&header, &miscounted).map(|_| ());
        assert!(
            e.as_ref()
                .is_err_and(|e| e.to_string().contains("summing to 3")),
            "{e:?}"
        );
    }

    #[test]
    fn grains_round_trip_as_entities_of_spheres_coloured_by_theta_x() {
        let snapshot = sample_grains();
        let encoded = encode_grains(&snapshot, 1_765_000_000_000_000_002);
        let back = decode_grains(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.header, snapshot.header);
        assert_eq!((back.total, back.stride), (6, 3));
        assert_eq!(back.spheres, snapshot.spheres);
        assert_eq!(back.grains[0], snapshot.grains[0]);
        assert!(back.grains[1].theta_x_rad.is_nan());
        let json: Value = serde_json::from_slice(&encoded).unwrap_or_default();
        assert_eq!(
            json["deletions"][0]["type"], 1,
            "every entity before deleted"
        );
        let entities = json["entities"].as_array().cloned().unwrap_or_default();
        assert_eq!(entities.len(), 2);
        assert_eq!(entities[1]["id"], "3");
        let rod = &entities[0];
        assert_eq!(rod["spheres"].as_array().map(Vec::len), Some(2));
        let size = rod["spheres"][1]["size"]["x"].as_f64().unwrap_or(f64::NAN);
        assert!((size - 0.8e-3).abs() < 1e-9, "size is the diameter: {size}");
        assert_eq!(rod["spheres"][1]["pose"]["position"]["x"], json!(1.8e-3));
        assert_eq!(
            rod["metadata"][0],
            json!({"key": "theta_x_deg", "value": "0.00"})
        );
        let colour = &rod["spheres"][0]["color"];
        assert_eq!(
            colour["r"],
            json!(0.267),
            "θx 0: viridis' first stop, #44 / 255"
        );
        assert_eq!(
            entities[1]["spheres"][0]["color"]["r"],
            json!(0.7),
            "grey sphere"
        );
        assert!(
            !String::from_utf8_lossy(&encoded).contains("0.0018000000"),
            "float32 written in its shortest form"
        );
        assert_eq!(
            entities[0]["timestamp"],
            json!({"sec": 1_765_000_000u64, "nsec": 2})
        );
    }

    #[test]
    fn grains_with_missing_floats_are_refused() {
        let mut json: Value =
            serde_json::from_slice(&encode_grains(&sample_grains(), 0)).unwrap_or_default();
        json["lsc"]["sphere_counts"] = json!([2, 5]);
        let e = decode_grains(&serde_json::to_vec(&json).unwrap_or_default())
            .expect_err("more spheres counted than recorded");
        assert!(e.to_string().contains("49"), "{e}");
    }

    #[test]
    fn theta_x_colours_run_through_viridis() {
        let close = |a: [f32; 4], b: [f32; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-6);
        let hex = |h: u32| {
            [
                (h >> 16) as f32 / 255.0,
                ((h >> 8) & 0xff) as f32 / 255.0,
                (h & 0xff) as f32 / 255.0,
            ]
        };
        let quarter = std::f32::consts::FRAC_PI_8;
        assert!(close(theta_x_colour(0.0), hex(0x440154)));
        assert!(close(theta_x_colour(2.0 * quarter), hex(0x21918c)));
        assert!(close(theta_x_colour(4.0 * quarter), hex(0xfde725)));
        assert!(close(theta_x_colour(9.0), hex(0xfde725)), "clamped");
        let between = theta_x_colour(0.5 * quarter);
        let (a, b) = (hex(0x440154), hex(0x3b528b));
        assert!(close(
            between,
            [
                0.5 * (a[0] + b[0]),
                0.5 * (a[1] + b[1]),
                0.5 * (a[2] + b[2])
            ]
        ));
        assert_eq!(theta_x_colour(f32::NAN), [0.7, 0.7, 0.7, 1.0]);
    }
}
