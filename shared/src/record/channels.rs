//! The table of channels: topics, schema names and the JSON schemas embedded from
//! `shared/schemas/recorded/` (the official Foxglove schemas with one added property `lsc`).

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

/// Every channel, in the order the daemon adds them.
pub const CHANNELS: [Channel; 5] = [
    Channel {
        topic: TOPIC_STATUS,
        schema: "lsc.Status",
        schema_json: include_str!("../../schemas/recorded/lsc.Status.json"),
    },
    Channel {
        topic: TOPIC_FIELDS,
        schema: "foxglove.Grid",
        schema_json: include_str!("../../schemas/recorded/foxglove.Grid.json"),
    },
    Channel {
        topic: TOPIC_PARTICLES,
        schema: "foxglove.PointCloud",
        schema_json: include_str!("../../schemas/recorded/foxglove.PointCloud.json"),
    },
    Channel {
        topic: TOPIC_EVENTS,
        schema: "foxglove.Log",
        schema_json: include_str!("../../schemas/recorded/foxglove.Log.json"),
    },
    Channel {
        topic: TOPIC_GRAINS,
        schema: "foxglove.SceneUpdate",
        schema_json: include_str!("../../schemas/recorded/foxglove.SceneUpdate.json"),
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::FieldsLayout;
    use crate::protocol::{
        EventFrame, EventKind, FieldsHeader, ParticlesHeader, RunState, StatusFrame,
    };
    use crate::record::grains::tests::sample_grains;
    use crate::record::{
        LogLevel, encode_event, encode_fields, encode_grains, encode_particles, encode_status,
    };
    use serde_json::{Value, json};

    /// The official Foxglove schemas, as copied (see `shared/schemas/foxglove/LICENSE`).
    const OFFICIAL: [(&str, &str); 4] = [
        (
            "foxglove.Grid",
            include_str!("../../schemas/foxglove/Grid.json"),
        ),
        (
            "foxglove.PointCloud",
            include_str!("../../schemas/foxglove/PointCloud.json"),
        ),
        (
            "foxglove.Log",
            include_str!("../../schemas/foxglove/Log.json"),
        ),
        (
            "foxglove.SceneUpdate",
            include_str!("../../schemas/foxglove/SceneUpdate.json"),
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
