//! The MCAP recorder: the live streams as JSON channels (layout in `lsc_shared::record`), zstd
//! chunks, the scene and build as metadata, a summary with indexes so replay can seek. Every
//! message is stamped once, with the wall clock when it is written (`record::CLOCK_POLICY`).
//!
//! Durability: the open chunk is closed and flushed to the file every `flush_every` (default
//! 1 s), so after a SIGKILL every complete chunk is readable and at most the last flush interval
//! of data (plus what was still queued) is lost. A clean stop writes the summary and footer.

use lsc_shared::protocol::{
    EventFrame, FieldsHeader, PROTOCOL_VERSION, ParticlesHeader, StatusFrame,
};
use lsc_shared::record::{
    CHANNELS, CLOCK_POLICY, GrainsSnapshot, LogLevel, METADATA_BUILD, METADATA_SCENE, TOPIC_EVENTS,
    TOPIC_FIELDS, TOPIC_GRAINS, TOPIC_PARTICLES, TOPIC_STATUS, encode_event, encode_fields,
    encode_grains, encode_particles, encode_status,
};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Chunk size before compression, bytes (a chunk is also closed at every flush).
pub const CHUNK_BYTES: u64 = 4 << 20;
/// Default flush interval (the most data a SIGKILL can lose).
pub const DEFAULT_FLUSH_EVERY: Duration = Duration::from_secs(1);

/// `/grains` goes with the first particle snapshot and every this many after it: a grain's
/// subspheres as Foxglove spheres are about 1 MB of JSON for the demo's 600 rods (125 kB after
/// zstd), so with every snapshot (5 s) they would take about 90 MB an hour; one a minute, 7.5 MB.
pub const GRAINS_EVERY_SNAPSHOTS: u64 = 12;

/// A message for the recorder.
#[derive(Debug, Clone)]
pub enum Record {
    /// A status frame (boxed: the variants differ much in size).
    Status(Box<StatusFrame>),
    /// A fields frame.
    Fields(FieldsHeader, Vec<f32>),
    /// A particle snapshot (`/particles`) and, for every [`GRAINS_EVERY_SNAPSHOTS`]th, the same
    /// grains with their subspheres (`/grains`), written one after the other with one
    /// wall-clock stamp.
    Particles(ParticlesHeader, Vec<f32>, Option<Box<GrainsSnapshot>>),
    /// An event and the level it is recorded at (ERROR for a failure the wire calls a warning).
    Event(Box<EventFrame>, LogLevel),
}

/// What the recording says about itself.
#[derive(Debug, Clone)]
pub struct RecordingInfo {
    /// Daemon name.
    pub daemon: String,
    /// Scene name.
    pub scene_name: String,
    /// Scene as TOML.
    pub scene_toml: String,
    /// Segment number (1 for a fresh run).
    pub segment: u32,
    /// Step the segment starts at (0 for a fresh run).
    pub resumed_from_step: u64,
}

/// An open MCAP recording.
pub struct Recorder {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<&'static str, u16>,
    sequence: u32,
    messages: u64,
}

/// Wall-clock nanoseconds since the Unix epoch.
pub fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

impl Recorder {
    /// Create a new recording at `path` with permission bits `mode` (an existing file is never
    /// overwritten).
    pub fn create(path: &Path, info: &RecordingInfo, mode: u32) -> Result<Self, String> {
        use std::os::unix::fs::OpenOptionsExt;
        let file = File::options()
            .write(true)
            .create_new(true)
            .mode(mode)
            .open(path)
            .map_err(|e| {
                if e.kind() == std::io::ErrorKind::AlreadyExists {
                    format!(
                        "--record = {}: the file exists: allowed a new file (move it away or choose another name)",
                        path.display()
                    )
                } else {
                    format!("--record = {}: cannot create it: {e}", path.display())
                }
            })?;
        let fail = |e: mcap::McapError| format!("recording {}: {e}", path.display());
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .profile("")
            .library(format!("lscd {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(fail)?;
        let mut channels = BTreeMap::new();
        for c in CHANNELS {
            let schema = writer
                .add_schema(c.schema, "jsonschema", c.schema_json.as_bytes())
                .map_err(fail)?;
            let id = writer
                .add_channel(schema, c.topic, "json", &BTreeMap::new())
                .map_err(fail)?;
            channels.insert(c.topic, id);
        }
        let scene = BTreeMap::from([
            ("name".to_string(), info.scene_name.clone()),
            ("toml".to_string(), info.scene_toml.clone()),
        ]);
        writer
            .write_metadata(&mcap::records::Metadata {
                name: METADATA_SCENE.to_string(),
                metadata: scene,
            })
            .map_err(fail)?;
        let build = BTreeMap::from([
            ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("protocol".to_string(), PROTOCOL_VERSION.to_string()),
            ("daemon".to_string(), info.daemon.clone()),
            ("segment".to_string(), info.segment.to_string()),
            (
                "resumed_from_step".to_string(),
                info.resumed_from_step.to_string(),
            ),
            ("clock".to_string(), CLOCK_POLICY.to_string()),
        ]);
        writer
            .write_metadata(&mcap::records::Metadata {
                name: METADATA_BUILD.to_string(),
                metadata: build,
            })
            .map_err(fail)?;
        writer.flush().map_err(fail)?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            channels,
            sequence: 0,
            messages: 0,
        })
    }

    fn put(&mut self, topic: &str, bytes: &[u8], wall: u64) -> Result<(), String> {
        let channel_id = self.channels.get(topic).copied().unwrap_or(0);
        self.sequence = self.sequence.wrapping_add(1);
        self.messages += 1;
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: self.sequence,
                    log_time: wall,
                    publish_time: wall,
                },
                bytes,
            )
            .map_err(|e| format!("recording {}: {e}", self.path.display()))
    }

    /// Write one message stamped with the wall clock now.
    pub fn write(&mut self, record: &Record) -> Result<(), String> {
        let wall = wall_ns();
        match record {
            Record::Status(s) => self.put(TOPIC_STATUS, &encode_status(s), wall),
            Record::Fields(h, d) => self.put(TOPIC_FIELDS, &encode_fields(h, d, wall), wall),
            Record::Particles(h, d, grains) => {
                self.put(TOPIC_PARTICLES, &encode_particles(h, d, wall), wall)?;
                match grains {
                    Some(g) => self.put(TOPIC_GRAINS, &encode_grains(g, wall), wall),
                    None => Ok(()),
                }
            }
            Record::Event(e, level) => self.put(TOPIC_EVENTS, &encode_event(e, *level, wall), wall),
        }
    }

    /// Close the open chunk and push it to the file: a durable point.
    pub fn flush(&mut self) -> Result<(), String> {
        self.writer
            .flush()
            .map_err(|e| format!("recording {}: {e}", self.path.display()))
    }

    /// Write the summary (indexes, statistics) and footer; returns the messages written.
    pub fn finish(mut self) -> Result<u64, String> {
        self.writer
            .finish()
            .map_err(|e| format!("recording {}: {e}", self.path.display()))?;
        Ok(self.messages)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
