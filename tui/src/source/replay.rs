//! The replay source: an MCAP recording of `lscd run --record`, decoded with the shared decoders
//! and played at the pace of the run (×0.25 … ×16), with seeking.
//!
//! The whole recording is decoded when it is opened (a 10-minute demo holds a few thousand status
//! frames and a few hundred field frames), so seeking is a binary search. A recording cut short
//! (the daemon was killed: no footer) is read up to its last complete chunk; a damaged one is
//! read around the damage, which is named (the guarded reader of `lsc_shared::record`).

use super::{Position, Source, SourceCommand, Timeline, Update};
use crate::history::HISTORY_POINTS;
use lsc_shared::fields::FieldsFrame;
use lsc_shared::protocol::{EventFrame, ParticlesHeader, StatusFrame};
use lsc_shared::record::{
    METADATA_BUILD, METADATA_SCENE, RecordedItem, RecordingReader, TOPIC_EVENTS, TOPIC_FIELDS,
    TOPIC_PARTICLES, TOPIC_STATUS, decode_event, decode_fields, decode_particles, decode_status,
};
use std::path::Path;
use std::time::{Duration, Instant};

/// Playback speeds, slowest first.
pub const SPEEDS: [f64; 7] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0];

/// Messages of one kind with their times (s from the start of the recording), in time order.
#[derive(Debug, Clone, Default)]
struct Track<T> {
    times: Vec<f64>,
    items: Vec<T>,
}

/// Wall time of a stretch in which the run did not step (paused, halted, finished and
/// lingering) that the replay keeps: the rest of the stretch is skipped, so the timeline and
/// the seek keys move through the run, not through the time it sat still.
pub const IDLE_KEPT_S: f64 = 2.0;

/// The replay's clock: wall time of the run from its first message, with the stretches in
/// which it did not step cut to [`IDLE_KEPT_S`] each.
#[derive(Debug, Clone, Default)]
struct PlayClock {
    t0: u64,
    /// Stretches (first and last log time, ns) of consecutive status frames of one step that
    /// last longer than [`IDLE_KEPT_S`].
    idle: Vec<(u64, u64)>,
}

impl PlayClock {
    /// The clock of a recording whose first message is at `t0` and whose status frames are
    /// `status` (log time, frame), in time order.
    fn new(t0: u64, status: &[(u64, StatusFrame)]) -> Self {
        let keep = (IDLE_KEPT_S * 1e9) as u64;
        let mut idle = Vec::new();
        let mut i = 0;
        while i < status.len() {
            let step = status[i].1.header.step;
            let mut j = i;
            while j + 1 < status.len() && status[j + 1].1.header.step == step {
                j += 1;
            }
            let (a, b) = (status[i].0, status[j].0);
            if b.saturating_sub(a) > keep {
                idle.push((a, b));
            }
            i = j + 1;
        }
        Self { t0, idle }
    }

    /// Seconds on the replay's clock of log time `t`.
    fn seconds(&self, t: u64) -> f64 {
        let keep = IDLE_KEPT_S * 1e9;
        let mut cut = 0.0;
        for &(a, b) in &self.idle {
            if t <= a {
                break;
            }
            let len = (b - a) as f64;
            if t >= b {
                cut += len - keep;
            } else {
                // Inside the stretch: squeezed into the part kept.
                let into = (t - a) as f64;
                cut += into - into * keep / len;
                break;
            }
        }
        (t.saturating_sub(self.t0) as f64 - cut) * 1e-9
    }
}

impl<T> Track<T> {
    fn sort(items: Vec<(u64, T)>, clock: &PlayClock) -> Self {
        let mut items = items;
        items.sort_by_key(|(t, _)| *t);
        let (times, items) = items
            .into_iter()
            .map(|(t, x)| (clock.seconds(t), x))
            .unzip();
        Self { times, items }
    }

    /// Number of items at or before `t`.
    fn count_until(&self, t: f64) -> usize {
        self.times.partition_point(|&x| x <= t)
    }

    fn latest_until(&self, t: f64) -> Option<&T> {
        self.count_until(t).checked_sub(1).map(|i| &self.items[i])
    }
}

/// A decoded recording.
#[derive(Debug, Clone)]
pub struct Recording {
    file: String,
    daemon: String,
    status: Track<StatusFrame>,
    fields: Track<FieldsFrame>,
    particles: Track<ParticlesHeader>,
    events: Track<EventFrame>,
    duration_s: f64,
    /// Problems met while reading (a truncated file, undecodable messages).
    pub problems: Vec<String>,
}

impl Recording {
    /// Read and decode `path`. Fails when it is not an MCAP file or holds no lsc status.
    pub fn open(path: &Path) -> Result<Self, String> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| format!("{shown}: cannot read it: {e}"))?;
        Self::from_bytes(&shown, &bytes)
    }

    /// Decode a recording held in memory (`file` names it in messages), with the guarded
    /// reader: damage is skipped and named in [`Self::problems`]; refused when it is not MCAP or
    /// no status could be read.
    pub fn from_bytes(file: &str, bytes: &[u8]) -> Result<Self, String> {
        let mut reader = RecordingReader::new(bytes).map_err(|e| format!("{file}: {e}"))?;
        let mut problems = Vec::new();
        let (mut status, mut fields, mut particles, mut events) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut undecodable = 0usize;
        let mut first_error = None;
        let (mut build_daemon, mut scene_name) = (None, None);
        for item in reader.by_ref() {
            let m = match item {
                RecordedItem::Message(m) => m,
                RecordedItem::Metadata(m) => {
                    if m.name == METADATA_BUILD {
                        build_daemon = build_daemon.or_else(|| m.metadata.get("daemon").cloned());
                    } else if m.name == METADATA_SCENE {
                        scene_name = scene_name.or_else(|| m.metadata.get("name").cloned());
                    }
                    continue;
                }
            };
            let t = m.log_time;
            let r = match m.channel.topic.as_str() {
                TOPIC_STATUS => decode_status(&m.data).map(|s| status.push((t, s))),
                TOPIC_FIELDS => decode_fields(&m.data).map(|f| fields.push((t, f))),
                TOPIC_PARTICLES => decode_particles(&m.data).map(|(h, _)| particles.push((t, h))),
                TOPIC_EVENTS => decode_event(&m.data).map(|e| events.push((t, e))),
                _ => Ok(()),
            };
            if let Err(e) = r {
                undecodable += 1;
                first_error.get_or_insert_with(|| format!("{} : {e}", m.channel.topic));
            }
        }
        if let Some(damage) = reader.damage_report() {
            problems.push(format!("{file}: {damage}"));
        }
        if let Some(e) = first_error {
            problems.push(format!(
                "{file}: {undecodable} messages could not be decoded (first: {e})"
            ));
        }
        if status.is_empty() {
            return Err(match problems.first() {
                Some(p) => format!("{file}: no lsc status could be read ({p})"),
                None => format!(
                    "{file}: no lsc status in the recording (is it from `lscd run --record`?)"
                ),
            });
        }
        let all = || {
            status
                .iter()
                .map(|(t, _)| *t)
                .chain(fields.iter().map(|(t, _)| *t))
                .chain(events.iter().map(|(t, _)| *t))
                .chain(particles.iter().map(|(t, _)| *t))
        };
        let t0 = all().min().unwrap_or(0);
        let t1 = all().max().unwrap_or(0);
        status.sort_by_key(|(t, _)| *t);
        let clock = PlayClock::new(t0, &status);
        let daemon = build_daemon
            .or(scene_name)
            .unwrap_or_else(|| status[0].1.scene.as_str().to_string());
        Ok(Self {
            file: file.to_string(),
            daemon,
            status: Track::sort(status, &clock),
            fields: Track::sort(fields, &clock),
            particles: Track::sort(particles, &clock),
            events: Track::sort(events, &clock),
            duration_s: clock.seconds(t1),
            problems,
        })
    }

    /// Length, s (wall clock of the run, stretches without steps cut to [`IDLE_KEPT_S`]).
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Counts of status, fields, particle and event messages.
    pub fn counts(&self) -> [usize; 4] {
        [
            self.status.items.len(),
            self.fields.items.len(),
            self.particles.items.len(),
            self.events.items.len(),
        ]
    }

    /// The timeline the views show.
    pub fn timeline(&self) -> Timeline {
        Timeline {
            file: self.file.clone(),
            daemon: self.daemon.clone(),
            duration_s: self.duration_s,
            events: self
                .events
                .times
                .iter()
                .zip(&self.events.items)
                .map(|(t, e)| (*t, e.event_kind().is_warning()))
                .collect(),
        }
    }
}

/// Plays a [`Recording`].
pub struct ReplaySource {
    recording: Recording,
    at_s: f64,
    playing: bool,
    speed: usize,
    last: Instant,
    started: bool,
}

impl ReplaySource {
    /// A player at the start of `recording`, playing at `speed` (one of [`SPEEDS`]; the nearest
    /// is taken).
    pub fn new(recording: Recording, speed: f64) -> Self {
        let speed = SPEEDS
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - speed).abs().total_cmp(&(b.1 - speed).abs()))
            .map_or(2, |(i, _)| i);
        Self {
            recording,
            at_s: 0.0,
            playing: true,
            speed,
            last: Instant::now(),
            started: false,
        }
    }

    fn position(&self) -> Update {
        Update::Position(Position {
            at_s: self.at_s,
            playing: self.playing,
            speed: SPEEDS[self.speed],
        })
    }

    /// Everything between `from` (exclusive) and `to` (inclusive): the latest status, fields
    /// and particles, every event.
    fn between(&self, from: f64, to: f64, out: &mut Vec<Update>) {
        let r = &self.recording;
        let newer = |times: &[f64]| {
            let i = times.partition_point(|&x| x <= to);
            (i > 0 && times[i - 1] > from).then(|| i - 1)
        };
        if let Some(i) = newer(&r.status.times) {
            out.push(Update::Status(Box::new(r.status.items[i])));
        }
        if let Some(i) = newer(&r.fields.times) {
            out.push(Update::Fields(Box::new(r.fields.items[i].clone())));
        }
        if let Some(i) = newer(&r.particles.times) {
            out.push(Update::Particles(r.particles.items[i]));
        }
        let a = r.events.times.partition_point(|&x| x <= from);
        let b = r.events.count_until(to);
        for e in &r.events.items[a.min(b)..b] {
            out.push(Update::Event(*e));
        }
    }

    /// Jump to `t` (clamped to the recording): forget, then the state at `t`.
    fn seek(&mut self, t: f64) -> Vec<Update> {
        self.at_s = t.clamp(0.0, self.recording.duration_s);
        self.last = Instant::now();
        let mut out = vec![Update::Reset];
        let r = &self.recording;
        // The sparklines' history up to `t`: at most [`HISTORY_POINTS`] statuses spread evenly
        // over the run so far (the history thins itself out the same way as it grows).
        let before = r.status.count_until(self.at_s);
        let stride = before.div_ceil(HISTORY_POINTS).max(1);
        for s in r.status.items[..before].iter().step_by(stride) {
            out.push(Update::History(Box::new(*s)));
        }
        // Before the first status (an event may come first): the first status.
        if let Some(s) = r.status.latest_until(self.at_s).or(r.status.items.first()) {
            out.push(Update::Status(Box::new(*s)));
        }
        if let Some(f) = r.fields.latest_until(self.at_s) {
            out.push(Update::Fields(Box::new(f.clone())));
        }
        if let Some(p) = r.particles.latest_until(self.at_s) {
            out.push(Update::Particles(*p));
        }
        for e in &r.events.items[..r.events.count_until(self.at_s)] {
            out.push(Update::Event(*e));
        }
        out.push(self.position());
        out
    }

    /// Advance the clock by `elapsed` of wall time and return what became due.
    pub fn advance(&mut self, elapsed: Duration) -> Vec<Update> {
        let mut out = Vec::new();
        if !self.playing {
            return out;
        }
        let from = self.at_s;
        let to = (from + elapsed.as_secs_f64() * SPEEDS[self.speed]).min(self.recording.duration_s);
        self.at_s = to;
        if to >= self.recording.duration_s {
            self.playing = false;
        }
        self.between(from, to, &mut out);
        out.push(self.position());
        out
    }

    /// Where the player is, s from the start.
    pub fn at_s(&self) -> f64 {
        self.at_s
    }
}

impl Source for ReplaySource {
    fn poll(&mut self, timeout: Duration) -> Vec<Update> {
        if !self.started {
            self.started = true;
            let mut out = vec![Update::Timeline(self.recording.timeline())];
            out.extend(self.recording.problems.iter().cloned().map(Update::Note));
            out.extend(self.seek(0.0));
            return out;
        }
        std::thread::sleep(timeout);
        let elapsed = self.last.elapsed();
        self.last = Instant::now();
        self.advance(elapsed)
    }

    fn command(&mut self, command: SourceCommand) -> Vec<Update> {
        let end = self.recording.duration_s;
        match command {
            SourceCommand::Control(_) => Vec::new(),
            SourceCommand::TogglePlay => {
                if !self.playing && self.at_s >= end {
                    let mut out = self.seek(0.0);
                    self.playing = true;
                    out.push(self.position());
                    return out;
                }
                self.playing = !self.playing;
                self.last = Instant::now();
                vec![self.position()]
            }
            SourceCommand::SeekBy(dt) => self.seek(self.at_s + dt),
            SourceCommand::SeekEnd(to_end) => {
                if to_end {
                    self.playing = false;
                }
                self.seek(if to_end { end } else { 0.0 })
            }
            SourceCommand::SeekEvent(forward) => {
                let times = &self.recording.events.times;
                let target = if forward {
                    times.iter().copied().find(|&t| t > self.at_s + 1e-6)
                } else {
                    times.iter().rev().copied().find(|&t| t < self.at_s - 0.5)
                };
                match target {
                    Some(t) => self.seek(t),
                    None if forward => vec![Update::Note("no later event".into())],
                    None => self.seek(0.0),
                }
            }
            SourceCommand::Speed(faster) => {
                self.speed = if faster {
                    (self.speed + 1).min(SPEEDS.len() - 1)
                } else {
                    self.speed.saturating_sub(1)
                };
                vec![self.position()]
            }
        }
    }
}
