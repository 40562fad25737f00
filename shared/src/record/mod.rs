//! What an MCAP recording of `lscd` holds, and how its messages are encoded and decoded: the
//! daemon writes with these encoders, `lsc replay` and the tests read with the decoders, so the
//! two cannot drift apart.
//!
//! Channels (all JSON, schemas `jsonschema`, embedded from `shared/schemas/recorded/`: the
//! official Foxglove schemas of `shared/schemas/foxglove/` with one added property `lsc`):
//! - [`TOPIC_STATUS`] `lsc.Status`: a [`StatusFrame`](crate::protocol::StatusFrame), `state` and `steady_state` by name;
//! - [`TOPIC_FIELDS`] `foxglove.Grid`: the cell fields and their errors as float32 grid fields
//!   (columns along y, rows along z), and under the extra key `lsc` the [`FieldsHeader`](crate::protocol::FieldsHeader) and the
//!   rest of the live slice (edges, profiles, scalars) as base64 float32: together exactly the
//!   live frame (lossless; what replay reads), and it opens in Foxglove;
//! - [`TOPIC_PARTICLES`] `foxglove.PointCloud`: x, y, z, qw, qx, qy, qz as float32, with our
//!   [`ParticlesHeader`](crate::protocol::ParticlesHeader) under the extra key `lsc`;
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
//!
//! One module per payload, all re-exported here: `channels` (topics, schemas), `metadata`
//! (metadata records, the clock), `codec` (the decode error, base64), `status`, `fields`,
//! `particles`, `events` and `grains`; `reader`, the one reader of recordings, which checks what
//! every record claims (sizes, CRC32s) and names the damage it meets.

mod channels;
mod codec;
mod events;
mod fields;
mod grains;
mod metadata;
mod particles;
mod reader;
mod status;

pub use channels::{
    CHANNELS, Channel, FRAME_ID, TOPIC_EVENTS, TOPIC_FIELDS, TOPIC_GRAINS, TOPIC_PARTICLES,
    TOPIC_STATUS,
};
pub use codec::DecodeError;
pub use events::{LogLevel, decode_event, encode_event};
pub use fields::{decode_fields, encode_fields};
pub use grains::{
    GrainsSnapshot, RecordedGrain, RecordedSphere, decode_grains, encode_grains, theta_x_colour,
};
pub use metadata::{CLOCK_POLICY, METADATA_BUILD, METADATA_SCENE};
pub use particles::{decode_particles, encode_particles};
pub use reader::{
    Damage, MAX_CHUNK_BYTES, MAX_CHUNK_EXPANSION, NotMcap, RecordedItem, RecordingReader,
    max_chunk_bytes,
};
pub use status::{decode_status, encode_status};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::FieldsLayout;
    use crate::protocol::{
        EventFrame, EventKind, FLOATS_PER_PARTICLE, FieldsHeader, FrameHeader, ParticlesHeader,
        StatusFrame, Text,
    };
    use serde_json::{Value, json};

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
}
