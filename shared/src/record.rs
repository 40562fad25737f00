//! What an MCAP recording of `lscd` holds, and how its messages are encoded and decoded: the
//! daemon writes with these encoders, `lsc replay` and the tests read with the decoders, so the
//! two cannot drift apart.
//!
//! Channels (all JSON, schemas `jsonschema`, embedded from `shared/schemas/recorded/`: the
//! official Foxglove schemas of `shared/schemas/foxglove/` with one added property `lsc`):
//! - [`TOPIC_STATUS`] `lsc.Status`: a [`StatusFrame`], `state` and `steady_state` by name;
//! - [`TOPIC_FIELDS`] `foxglove.Grid`: the cell fields and their errors as float32 grid fields
//!   (columns along y, rows along z), and under the extra key `lsc` the [`FieldsHeader`] and the
//!   rest of the live slice (edges, profiles, scalars) as base64 float32: together exactly the
//!   live frame (lossless; what replay reads), and it opens in Foxglove;
//! - [`TOPIC_PARTICLES`] `foxglove.PointCloud`: x, y, z, qw, qx, qy, qz as float32, with our
//!   [`ParticlesHeader`] under the extra key `lsc`;
//! - [`TOPIC_EVENTS`] `foxglove.Log`: the event text (guard trips and failures at level ERROR,
//!   other warnings at WARNING, the rest INFO: [`LogLevel`]), with kind, header, value and
//!   previous under `lsc`;
//! - [`TOPIC_GRAINS`] `foxglove.SceneUpdate`: the grains of each particles snapshot as
//!   entities of spheres (one per subsphere, coloured by θx: [`theta_x_colour`]), with the
//!   snapshot ([`GrainsSnapshot`]: centres, radii, velocities, axes, θx) under `lsc`.
//!
//! Numbers that are not finite (NaN, ±∞) are `null`.
//!
//! One clock ([`CLOCK_POLICY`]): the log time, the publish time and the `timestamp` of every
//! Foxglove message are the same wall-clock instant, nanoseconds since the Unix epoch, when the
//! daemon recorded the message; simulated time is in every payload (`header.sim_time_s`, under
//! `lsc` in the Foxglove messages). Metadata records: [`METADATA_SCENE`] (`name`, `toml`) and
//! [`METADATA_BUILD`] (`version`, `protocol`, `daemon`, `segment`, `resumed_from_step`).
//!
//! Recordings made before (Grid `timestamp` in simulated time, `state` as a code, `"inf"` for
//! infinite numbers) decode the same: replay orders by log time, which was always wall clock.

use crate::fields::{CATALOGUE, FieldsFrame, FieldsLayout, Shape};
use crate::nullable;
use crate::protocol::{
    EventFrame, EventKind, FLOATS_PER_GRAIN, FLOATS_PER_PARTICLE, FLOATS_PER_SPHERE, FieldsHeader,
    FrameHeader, GrainsHeader, ParticlesHeader, ProtocolError, RunState, StatusFrame, Text,
};
use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// Status channel.
pub const TOPIC_STATUS: &str = "/status";
/// Fields channel (a Foxglove grid, lossless).
pub const TOPIC_FIELDS: &str = "/fields";
/// Particles channel.
pub const TOPIC_PARTICLES: &str = "/particles";
/// Events channel.
pub const TOPIC_EVENTS: &str = "/events";
/// Grains channel: every recorded grain as its subspheres (a Foxglove scene).
pub const TOPIC_GRAINS: &str = "/grains";
/// Metadata record with the scene.
pub const METADATA_SCENE: &str = "lsc.scene";
/// Metadata record with the build and segment.
pub const METADATA_BUILD: &str = "lsc.build";
/// Frame id of Foxglove messages (the cell's coordinates, m).
pub const FRAME_ID: &str = "cell";

/// A channel of the recording: topic, schema name and JSON schema text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Channel {
    /// Topic.
    pub topic: &'static str,
    /// Schema name.
    pub schema: &'static str,
    /// JSON schema text.
    pub schema_json: &'static str,
}

/// Why every timestamp of a recording is wall clock, in one sentence for the docs and the MCAP
/// `lsc.build` metadata.
pub const CLOCK_POLICY: &str = "log time, publish time and every message timestamp are the wall \
clock (ns since the Unix epoch) when the message was recorded: it only moves forward, through \
pauses, rewinds and resumed segments, and it is what replay paces by; simulated time is in \
every payload (header.sim_time_s)";

/// Every channel, in the order the daemon adds them.
pub const CHANNELS: [Channel; 5] = [
    Channel {
        topic: TOPIC_STATUS,
        schema: "lsc.Status",
        schema_json: include_str!("../schemas/recorded/lsc.Status.json"),
    },
    Channel {
        topic: TOPIC_FIELDS,
        schema: "foxglove.Grid",
        schema_json: include_str!("../schemas/recorded/foxglove.Grid.json"),
    },
    Channel {
        topic: TOPIC_PARTICLES,
        schema: "foxglove.PointCloud",
        schema_json: include_str!("../schemas/recorded/foxglove.PointCloud.json"),
    },
    Channel {
        topic: TOPIC_EVENTS,
        schema: "foxglove.Log",
        schema_json: include_str!("../schemas/recorded/foxglove.Log.json"),
    },
    Channel {
        topic: TOPIC_GRAINS,
        schema: "foxglove.SceneUpdate",
        schema_json: include_str!("../schemas/recorded/foxglove.SceneUpdate.json"),
    },
];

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

fn timestamp(wall_ns: u64) -> Value {
    json!({"sec": wall_ns / 1_000_000_000, "nsec": wall_ns % 1_000_000_000})
}

fn floats_base64(data: &[f32]) -> String {
    let mut bytes = Vec::with_capacity(4 * data.len());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    BASE64.encode(bytes)
}

fn floats_from_base64(text: &str) -> Result<Vec<f32>, DecodeError> {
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

/// Encode a status frame: its fields, with `state` and `steady_state` by name.
pub fn encode_status(frame: &StatusFrame) -> Vec<u8> {
    let mut value = serde_json::to_value(frame).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut value {
        m.insert("state".into(), json!(frame.run_state().name()));
        m.insert("steady_state".into(), json!(frame.steady_state_name()));
    }
    serde_json::to_vec(&value).unwrap_or_default()
}

/// Decode a status frame (checks the version). `state` and `steady_state` are read by name, or
/// as the codes that recordings made before held.
pub fn decode_status(bytes: &[u8]) -> Result<StatusFrame, DecodeError> {
    let mut value: Value = serde_json::from_slice(bytes)?;
    let bad = |field: &str, name: &str, allowed: String| {
        DecodeError::Json(<serde_json::Error as serde::de::Error>::custom(format!(
            "status {field} = {name:?}: allowed {allowed}"
        )))
    };
    if let Some(Value::String(name)) = value.get("state").cloned() {
        let state = RunState::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| bad("state", &name, RunState::ALL.map(RunState::name).join(", ")))?;
        value["state"] = json!(state.code());
    }
    if let Some(Value::String(name)) = value.get("steady_state").cloned() {
        let verdict = |code| StatusFrame {
            steady_state: code,
            ..StatusFrame::default()
        };
        let code = (0..3)
            .find(|&c| verdict(c).steady_state_name() == name)
            .ok_or_else(|| {
                let names: Vec<_> = (0..3).map(|c| verdict(c).steady_state_name()).collect();
                bad("steady_state", &name, names.join(", "))
            })?;
        value["steady_state"] = json!(code);
    }
    let frame: StatusFrame = serde_json::from_value(value)?;
    frame.header.check_recorded()?;
    Ok(frame)
}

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
/// columns along y, uniform cells of the first cell's size, stamped `wall_ns` ([`CLOCK_POLICY`]).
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

/// Encode particles as a `foxglove.PointCloud` stamped `wall_ns` ([`CLOCK_POLICY`]).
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

#[derive(Serialize, Deserialize)]
struct EventDetails {
    header: FrameHeader,
    kind: EventKind,
    #[serde(with = "nullable")]
    value: f64,
    #[serde(with = "nullable")]
    previous: f64,
}

#[derive(Deserialize)]
struct EventRecord {
    message: String,
    lsc: EventDetails,
}

/// How serious a recorded event is: its `foxglove.LogLevel` in `/events`, and the level the
/// daemon logs it at. The recording's, not the wire's: a live [`EventFrame`] has only its kind,
/// and a failure goes out live as a [`EventKind::Warning`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    /// Information (`foxglove.LogLevel` INFO = 2).
    Info,
    /// Needs the user's attention, nothing failed (WARNING = 3).
    Warning,
    /// Something failed: the guard stopped the run, or a file (checkpoint, recording, state
    /// file) could not be written, or a service could not be offered (ERROR = 4).
    Error,
}

impl LogLevel {
    /// The level of an event of `kind` that reports no failure: a guard trip stops the run
    /// (ERROR), a warning needs the user's attention (WARNING), everything else is INFO.
    /// Failures reported as warnings are recorded at [`LogLevel::Error`] by their sender.
    pub fn of(kind: EventKind) -> Self {
        match kind {
            EventKind::GuardTripped => Self::Error,
            EventKind::Warning => Self::Warning,
            _ => Self::Info,
        }
    }

    /// The `foxglove.LogLevel` code.
    pub fn foxglove_code(self) -> u32 {
        match self {
            Self::Info => 2,
            Self::Warning => 3,
            Self::Error => 4,
        }
    }
}

/// Encode an event as a `foxglove.Log` at `level` stamped `wall_ns` ([`CLOCK_POLICY`]).
pub fn encode_event(event: &EventFrame, level: LogLevel, wall_ns: u64) -> Vec<u8> {
    let kind = event.event_kind();
    serde_json::to_vec(&json!({
        "timestamp": timestamp(wall_ns),
        "level": level.foxglove_code(),
        "message": event.text.as_str(),
        "name": format!("lscd.{}", kind.name()),
        "file": "",
        "line": 0,
        "lsc": EventDetails {
            header: event.header,
            kind,
            value: event.value,
            previous: event.previous,
        },
    }))
    .unwrap_or_default()
}

/// Decode an event.
pub fn decode_event(bytes: &[u8]) -> Result<EventFrame, DecodeError> {
    let r: EventRecord = serde_json::from_slice(bytes)?;
    r.lsc.header.check_recorded()?;
    Ok(EventFrame {
        header: r.lsc.header,
        kind: r.lsc.kind.code(),
        reserved: 0,
        value: r.lsc.value,
        previous: r.lsc.previous,
        text: Text::new(&r.message),
    })
}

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

/// Encode grains as a `foxglove.SceneUpdate` stamped `wall_ns` ([`CLOCK_POLICY`]): a deletion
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
mod tests {
    use super::*;

    #[test]
    fn status_round_trips_with_states_by_name_and_null_for_non_finite() {
        let mut s = StatusFrame {
            header: FrameHeader::new(3, 400, 0.25),
            kinetic_energy_j: 1.5e-6,
            state: RunState::Paused.code(),
            steady_state: 2,
            ..StatusFrame::default()
        };
        s.eta_s = f64::INFINITY;
        let encoded = encode_status(&s);
        let json: Value = serde_json::from_slice(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(json["state"], "paused");
        assert_eq!(json["steady_state"], "drifting");
        assert_eq!(
            json["eta_s"],
            Value::Null,
            "infinity is null, never \"inf\""
        );
        assert_eq!(json["wall_velocity_m_s"], Value::Null);
        let back = decode_status(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.header, s.header);
        assert_eq!(back.kinetic_energy_j, 1.5e-6);
        assert!(back.wall_velocity_m_s.is_nan());
        assert!(back.eta_s.is_nan(), "null reads back as NaN");
        assert_eq!(back.run_state(), RunState::Paused);
        assert_eq!(back.steady_state, 2);
    }

    #[test]
    fn status_recorded_before_with_codes_and_inf_still_decodes() {
        let mut old: Value =
            serde_json::from_slice(&encode_status(&StatusFrame::default())).unwrap_or_default();
        old["state"] = json!(RunState::Halted.code());
        old["steady_state"] = json!(1);
        old["eta_s"] = json!("inf");
        let bytes = serde_json::to_vec(&old).unwrap_or_default();
        let back = decode_status(&bytes).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.run_state(), RunState::Halted);
        assert_eq!(back.steady_state_name(), "steady");
        assert_eq!(back.eta_s, f64::INFINITY);
        old["state"] = json!("sleeping");
        let e = decode_status(&serde_json::to_vec(&old).unwrap_or_default())
            .expect_err("unknown state");
        assert!(
            e.to_string()
                .contains("state = \"sleeping\": allowed filling, running, paused"),
            "{e}"
        );
    }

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

    #[test]
    fn particles_and_events_round_trip() {
        let h = ParticlesHeader {
            header: FrameHeader::new(2, 5, 0.1),
            total: 4,
            count: 2,
            stride: 2,
            floats_per_particle: FLOATS_PER_PARTICLE as u32,
        };
        let data: Vec<f32> = (0..14).map(|i| i as f32).collect();
        let (back, floats) =
            decode_particles(&encode_particles(&h, &data, 7)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((back, floats), (h, data));
        let event = EventFrame {
            header: FrameHeader::new(9, 100, 2.0),
            kind: EventKind::WallVelocity.code(),
            reserved: 0,
            value: 0.05,
            previous: f64::NAN,
            text: Text::new("wall velocity 0.038 → 0.050 m/s"),
        };
        let encoded = encode_event(&event, LogLevel::Info, 1_765_000_000_000_000_001);
        let json: Value = serde_json::from_slice(&encoded).unwrap_or_default();
        assert_eq!(
            json["timestamp"],
            json!({"sec": 1_765_000_000u64, "nsec": 1})
        );
        assert_eq!(json["level"], 2);
        let back = decode_event(&encoded).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.header, event.header);
        assert_eq!(back.event_kind(), EventKind::WallVelocity);
        assert_eq!(back.text.as_str(), event.text.as_str());
        assert!(back.previous.is_nan());
    }

    #[test]
    fn another_version_is_refused() {
        let mut s = StatusFrame::default();
        s.header.version += 1;
        let e = decode_status(&encode_status(&s)).expect_err("other version");
        assert!(e.to_string().contains("protocol version"), "{e}");
    }

    #[test]
    fn every_message_is_stamped_with_the_wall_clock_given() {
        let wall = 1_765_000_123_250_000_000;
        let fields = FieldsHeader {
            header: FrameHeader::new(1, 10, 7.5),
            ny: 2,
            nz: 2,
            ..FieldsHeader::default()
        };
        let data = vec![0.0; FieldsLayout::of(&fields).len()];
        let particles = ParticlesHeader {
            header: FrameHeader::new(1, 10, 7.5),
            ..ParticlesHeader::default()
        };
        let event = EventFrame {
            header: FrameHeader::new(1, 10, 7.5),
            ..EventFrame::default()
        };
        for (bytes, frame_header) in [
            (encode_fields(&fields, &data, wall), "/lsc/header/header"),
            (encode_particles(&particles, &[], wall), "/lsc/header"),
            (encode_event(&event, LogLevel::Info, wall), "/lsc/header"),
        ] {
            let json: Value = serde_json::from_slice(&bytes).unwrap_or_default();
            assert_eq!(
                json["timestamp"],
                json!({"sec": 1_765_000_123u64, "nsec": 250_000_000u64}),
                "{json}"
            );
            let sim_time = json.pointer(&format!("{frame_header}/sim_time_s"));
            assert_eq!(sim_time, Some(&json!(7.5)), "sim time in the payload");
        }
    }

    #[test]
    fn guard_trips_are_errors_warnings_warnings_the_rest_information() {
        for kind in EventKind::ALL {
            let expected = match kind {
                EventKind::GuardTripped => 4,
                EventKind::Warning => 3,
                _ => 2,
            };
            assert_eq!(LogLevel::of(kind).foxglove_code(), expected, "{kind:?}");
        }
    }

    #[test]
    fn a_failure_reported_as_a_warning_is_recorded_at_error() {
        let event = EventFrame {
            kind: EventKind::Warning.code(),
            text: Text::new("checkpoint x.json: cannot write it: No space left on device"),
            ..EventFrame::default()
        };
        let json: Value =
            serde_json::from_slice(&encode_event(&event, LogLevel::Error, 0)).unwrap_or_default();
        assert_eq!(json["level"], 4);
        assert_eq!(json["lsc"]["kind"], "warning", "the kind stays the wire's");
        let back = decode_event(&encode_event(&event, LogLevel::Error, 0))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.event_kind(), EventKind::Warning);
    }

    /// Two grains: a rod of two subspheres along x (θx 0) and a plain sphere.
    fn sample_grains() -> GrainsSnapshot {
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

    /// The official Foxglove schemas, as copied (see `shared/schemas/foxglove/LICENSE`).
    const OFFICIAL: [(&str, &str); 4] = [
        (
            "foxglove.Grid",
            include_str!("../schemas/foxglove/Grid.json"),
        ),
        (
            "foxglove.PointCloud",
            include_str!("../schemas/foxglove/PointCloud.json"),
        ),
        ("foxglove.Log", include_str!("../schemas/foxglove/Log.json")),
        (
            "foxglove.SceneUpdate",
            include_str!("../schemas/foxglove/SceneUpdate.json"),
        ),
    ];

    fn parsed(text: &str) -> Value {
        serde_json::from_str(text).unwrap_or_else(|e| panic!("schema: {e}"))
    }

    #[test]
    fn embedded_foxglove_schemas_are_the_official_ones_plus_the_lsc_property() {
        for (name, official) in OFFICIAL {
            let channel = CHANNELS
                .iter()
                .find(|c| c.schema == name)
                .unwrap_or_else(|| panic!("no channel of {name}"));
            let mut embedded = parsed(channel.schema_json);
            let extension = embedded["properties"]
                .as_object_mut()
                .and_then(|p| p.remove("lsc"))
                .unwrap_or_else(|| panic!("{name}: no lsc property"));
            assert_eq!(
                embedded,
                parsed(official),
                "{name} differs from the official"
            );
            assert_eq!(extension["additionalProperties"], false, "{name}");
        }
    }

    /// The property names of `schema` (an object schema) and of its `required`, sorted.
    fn properties_and_required(schema: &Value) -> (Vec<String>, Vec<String>) {
        let mut properties: Vec<String> = schema["properties"]
            .as_object()
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default();
        let mut required: Vec<String> = schema["required"]
            .as_array()
            .map(|r| {
                r.iter()
                    .filter_map(|v| v.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default();
        properties.sort();
        required.sort();
        (properties, required)
    }

    fn keys(value: &Value) -> Vec<String> {
        let mut keys: Vec<String> = value
            .as_object()
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default();
        keys.sort();
        keys
    }

    /// Every key the encoders write has a schema, and every schema property is written and
    /// required: a field added to a frame fails here until its schema is written.
    #[test]
    fn schemas_name_exactly_the_keys_written() {
        let status = parsed(CHANNELS[0].schema_json);
        let written: Value =
            serde_json::from_slice(&encode_status(&StatusFrame::default())).unwrap_or_default();
        let (properties, required) = properties_and_required(&status);
        assert_eq!(properties, keys(&written), "lsc.Status properties");
        assert_eq!(required, properties, "lsc.Status required");
        assert_eq!(
            properties_and_required(&status["properties"]["header"]).0,
            keys(&written["header"])
        );
        assert_eq!(
            properties_and_required(&status["properties"]["error_targets"]["items"]).0,
            keys(&written["error_targets"][0])
        );
        let fields = FieldsHeader::default();
        let data = vec![0.0; FieldsLayout::of(&fields).len()];
        let particles = ParticlesHeader::default();
        let written = [
            encode_fields(&fields, &data, 0),
            encode_particles(&particles, &[], 0),
            encode_event(&EventFrame::default(), LogLevel::Info, 0),
            encode_grains(&sample_grains(), 0),
        ];
        for (channel, bytes) in CHANNELS[1..].iter().zip(written) {
            let schema = parsed(channel.schema_json);
            let json: Value = serde_json::from_slice(&bytes).unwrap_or_default();
            let extension = &schema["properties"]["lsc"];
            let (properties, required) = properties_and_required(extension);
            assert_eq!(properties, keys(&json["lsc"]), "{} lsc", channel.schema);
            assert_eq!(required, properties, "{} lsc required", channel.schema);
            let (foxglove, _) = properties_and_required(&schema);
            for key in keys(&json) {
                assert!(
                    foxglove.contains(&key),
                    "{}: {key} has no schema",
                    channel.schema
                );
            }
        }
        let fields_header =
            &parsed(CHANNELS[1].schema_json)["properties"]["lsc"]["properties"]["header"];
        let written: Value = serde_json::to_value(fields).unwrap_or_default();
        assert_eq!(properties_and_required(fields_header).0, keys(&written));
    }

    #[test]
    fn state_and_kind_enums_list_every_name() {
        let status = parsed(CHANNELS[0].schema_json);
        assert_eq!(
            status["properties"]["state"]["enum"],
            json!(RunState::ALL.map(RunState::name))
        );
        let log = parsed(CHANNELS[3].schema_json);
        assert_eq!(
            log["properties"]["lsc"]["properties"]["kind"]["enum"],
            json!(EventKind::ALL.map(EventKind::name))
        );
    }
}
