//! The one reader of recordings (`lsc export`, `lsc replay`, `lscd report`): the MCAP records of
//! a file in memory, with every claim a record makes checked before it is trusted.
//!
//! - A record's length must fit in what is left of the file (or of its chunk).
//! - A chunk may claim at most [`max_chunk_bytes`] uncompressed bytes (the file's length times
//!   [`MAX_CHUNK_EXPANSION`], at most [`MAX_CHUNK_BYTES`]); it is decompressed as a stream, so
//!   memory follows the bytes really produced, never the claim, and must give exactly the size
//!   it claims with the CRC32 it claims. A message lies inside its chunk, so it is bounded too.
//! - The data section's CRC32 (in the data end record) covers what the chunks' CRCs do not:
//!   metadata, schemas, channels and the message indexes. The summary is not read, but its CRC32
//!   is checked, so that no flipped byte goes unnoticed.
//!
//! A damaged chunk whose framing is intact is skipped and reading goes on with the next record;
//! damage to the framing itself (a length past the end, a byte that is no record) ends the
//! reading there. Every place is a [`Damage`]: its byte offset, the record, what was expected
//! and how many bytes were lost. What was read is kept: the callers export or play it and say
//! what was skipped ([`RecordingReader::damage_report`]).

use mcap::records::{Metadata, Record, op};
use mcap::{Message, read::ChannelAccumulator};
use std::borrow::Cow;
use std::collections::VecDeque;
use std::io::Read;

/// A chunk may claim at most this many times the file's length as its uncompressed size (the
/// recorder's zstd chunks of JSON shrink 5–30×; a chunk of 4 MiB of zeros about 4000×, which
/// only a file shorter than 16 KiB could not hold).
pub const MAX_CHUNK_EXPANSION: u64 = 256;

/// A chunk may claim at most this many uncompressed bytes, whatever the file's length (the
/// recorder writes chunks of 4 MiB, and a single larger message, such as the grains of a large
/// cell, in a chunk of its own).
pub const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// The most uncompressed bytes a chunk of a file of `file_len` bytes may claim.
pub fn max_chunk_bytes(file_len: u64) -> u64 {
    file_len
        .saturating_mul(MAX_CHUNK_EXPANSION)
        .min(MAX_CHUNK_BYTES)
}

/// An opcode and a length open every MCAP record.
const RECORD_HEADER_BYTES: u64 = 1 + 8;

/// One place where a recording is damaged, and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Damage {
    /// Byte offset in the file of the record found damaged.
    pub offset: u64,
    /// The record ("chunk", "metadata", "data section", …).
    pub record: &'static str,
    /// What was found and what was expected.
    pub problem: String,
    /// Bytes of the file not read because of it (the record, or the rest of the file).
    pub skipped_bytes: u64,
    /// Reading ended here: the rest of the file was not read.
    pub rest_lost: bool,
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "byte {}: {}: {}", self.offset, self.record, self.problem)?;
        if self.rest_lost {
            write!(
                f,
                "; the rest of the file ({} bytes) is not read",
                self.skipped_bytes
            )
        } else if self.skipped_bytes > 0 {
            write!(f, "; its {} bytes are skipped", self.skipped_bytes)
        } else {
            Ok(())
        }
    }
}

/// What a recording yields, in file order.
#[derive(Debug)]
pub enum RecordedItem {
    /// A message with its channel.
    Message(Message<'static>),
    /// A metadata record (scene, build).
    Metadata(Metadata),
}

/// Why a file is not read at all.
#[derive(Debug, Clone, PartialEq)]
pub struct NotMcap;

impl std::fmt::Display for NotMcap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(
            "not an MCAP file (it does not start with the MCAP magic bytes); give a recording of `lscd run --record FILE.mcap`",
        )
    }
}

/// The guarded reader of a recording held in memory: an iterator of its messages and
/// metadata, with the damage met listed as it goes ([`Self::damage`]).
pub struct RecordingReader<'a> {
    bytes: &'a [u8],
    /// Offset of the next top-level record.
    pos: usize,
    channels: ChannelAccumulator<'static>,
    pending: VecDeque<RecordedItem>,
    damage: Vec<Damage>,
    /// Messages of a channel never defined (its definition was in a part lost).
    orphans: u64,
    done: bool,
}

impl<'a> RecordingReader<'a> {
    /// A reader of `bytes`, refused when they do not start with the MCAP magic.
    pub fn new(bytes: &'a [u8]) -> Result<Self, NotMcap> {
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(NotMcap);
        }
        Ok(Self {
            bytes,
            pos: mcap::MAGIC.len(),
            channels: ChannelAccumulator::default(),
            pending: VecDeque::new(),
            damage: Vec::new(),
            orphans: 0,
            done: false,
        })
    }

    /// The damage met so far (all of it once the iterator is exhausted).
    pub fn damage(&self) -> &[Damage] {
        &self.damage
    }

    /// One paragraph for the user when damage was met: how many bytes of the file were
    /// skipped and every place (the first ten), else `None`.
    pub fn damage_report(&self) -> Option<String> {
        if self.damage.is_empty() && self.orphans == 0 {
            return None;
        }
        let total = self.bytes.len() as u64;
        let skipped: u64 = self.damage.iter().map(|d| d.skipped_bytes).sum();
        let mut text = format!(
            "damaged: {skipped} of {total} bytes ({} %) skipped at {} place{}",
            crate::format::significant(100.0 * skipped as f64 / total.max(1) as f64, 2),
            self.damage.len(),
            if self.damage.len() == 1 { "" } else { "s" }
        );
        for d in self.damage.iter().take(10) {
            text.push_str(&format!("\n  {d}"));
        }
        if self.damage.len() > 10 {
            text.push_str(&format!("\n  … and {} more", self.damage.len() - 10));
        }
        if self.orphans > 0 {
            text.push_str(&format!(
                "\n  {} messages of channels defined in a skipped part are left out",
                self.orphans
            ));
        }
        Some(text)
    }

    fn note(&mut self, offset: usize, record: &'static str, problem: String, skipped: usize) {
        self.damage.push(Damage {
            offset: offset as u64,
            record,
            problem,
            skipped_bytes: skipped as u64,
            rest_lost: false,
        });
    }

    /// Damage after which nothing more is read.
    fn stop(&mut self, offset: usize, record: &'static str, problem: String) {
        self.damage.push(Damage {
            offset: offset as u64,
            record,
            problem,
            skipped_bytes: (self.bytes.len() - offset) as u64,
            rest_lost: true,
        });
        self.done = true;
    }

    /// Read the next top-level record into `pending` (or end the reading).
    fn step(&mut self) {
        let at = self.pos;
        let rest = self.bytes.len() - at;
        if rest == 0 {
            return self.stop(
                at,
                "end of file",
                "no data end record: the recording was cut short (its daemon was killed?)"
                    .to_string(),
            );
        }
        if (rest as u64) < RECORD_HEADER_BYTES {
            return self.stop(
                at,
                "record header",
                format!(
                    "{rest} bytes left, a record needs at least {RECORD_HEADER_BYTES}: the recording was cut short"
                ),
            );
        }
        let opcode = self.bytes[at];
        let kind = record_kind(opcode);
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&self.bytes[at + 1..at + 9]);
        let len = u64::from_le_bytes(len_bytes);
        let available = (rest as u64) - RECORD_HEADER_BYTES;
        let Some(kind) = kind else {
            return self.stop(
                at,
                "record",
                format!("opcode 0x{opcode:02x} is no MCAP record (expected 0x01–0x0f)"),
            );
        };
        if len > available {
            return self.stop(
                at,
                kind,
                format!(
                    "claims {len} bytes, {available} are left in the file (cut short, or its length is damaged)"
                ),
            );
        }
        let body_start = at + RECORD_HEADER_BYTES as usize;
        let end = body_start + len as usize;
        let body = &self.bytes[body_start..end];
        self.pos = end;
        match opcode {
            op::CHUNK => self.chunk(at, body),
            op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA => {
                if let Err(problem) = self.record(opcode, body) {
                    self.note(at, kind, problem, end - at);
                }
            }
            op::DATA_END => self.data_end(at, body),
            _ => {}
        }
    }

    /// A schema, channel, message or metadata record: accumulated or queued.
    fn record(&mut self, opcode: u8, body: &[u8]) -> Result<(), String> {
        match mcap::parse_record(opcode, body).map_err(|e| e.to_string())? {
            Record::Schema { header, data } => self
                .channels
                .add_schema(header, Cow::Owned(data.into_owned()))
                .map_err(|e| e.to_string()),
            Record::Channel(channel) => self
                .channels
                .add_channel(channel)
                .map_err(|e| e.to_string()),
            Record::Message { header, data } => {
                match self.channels.get(header.channel_id) {
                    Some(channel) => self.pending.push_back(RecordedItem::Message(Message {
                        channel,
                        sequence: header.sequence,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data: Cow::Owned(data.into_owned()),
                    })),
                    None => self.orphans += 1,
                }
                Ok(())
            }
            Record::Metadata(m) => {
                self.pending.push_back(RecordedItem::Metadata(m));
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// A chunk: its claimed size bounded, decompressed, its CRC checked, then its records. A
    /// damaged chunk is skipped whole.
    fn chunk(&mut self, at: usize, body: &[u8]) {
        let record_len = body.len() + RECORD_HEADER_BYTES as usize;
        let records = match self.unpack_chunk(body) {
            Ok(records) => records,
            Err(problem) => return self.note(at, "chunk", problem, record_len),
        };
        // The records inside: each must fit in what is left of the chunk.
        let queued = self.pending.len();
        let mut inner = 0usize;
        while inner < records.len() {
            let rest = records.len() - inner;
            let fail =
                |what: String| format!("at byte {inner} of its uncompressed records: {what}");
            if (rest as u64) < RECORD_HEADER_BYTES {
                self.pending.truncate(queued);
                let problem = fail(format!(
                    "{rest} bytes left, a record needs {RECORD_HEADER_BYTES}"
                ));
                return self.note(at, "chunk", problem, record_len);
            }
            let opcode = records[inner];
            let mut len_bytes = [0u8; 8];
            len_bytes.copy_from_slice(&records[inner + 1..inner + 9]);
            let len = u64::from_le_bytes(len_bytes);
            let available = rest as u64 - RECORD_HEADER_BYTES;
            if len > available {
                self.pending.truncate(queued);
                let problem = fail(format!(
                    "a record (opcode 0x{opcode:02x}) claims {len} bytes, {available} are left in the chunk"
                ));
                return self.note(at, "chunk", problem, record_len);
            }
            let start = inner + RECORD_HEADER_BYTES as usize;
            let end = start + len as usize;
            if matches!(
                opcode,
                op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA
            ) && let Err(e) = self.record(opcode, &records[start..end])
            {
                self.pending.truncate(queued);
                let kind = record_kind(opcode).unwrap_or("record");
                let problem = fail(format!("its {kind} record does not parse: {e}"));
                return self.note(at, "chunk", problem, record_len);
            }
            inner = end;
        }
    }

    /// The uncompressed records of a chunk, or what is wrong with it.
    fn unpack_chunk(&self, body: &'a [u8]) -> Result<Vec<u8>, String> {
        let (header, data) = match mcap::parse_record(op::CHUNK, body) {
            Ok(Record::Chunk { header, data }) => (header, data),
            Ok(_) => return Err("not a chunk".to_string()),
            Err(e) => return Err(format!("its header does not parse: {e}")),
        };
        let bound = max_chunk_bytes(self.bytes.len() as u64);
        let claimed = header.uncompressed_size;
        if claimed > bound {
            return Err(format!(
                "claims {claimed} uncompressed bytes, allowed at most {bound} ({MAX_CHUNK_EXPANSION} × the file's {} bytes, at most {MAX_CHUNK_BYTES})",
                self.bytes.len()
            ));
        }
        let records = match header.compression.as_str() {
            "" => data.into_owned(),
            "zstd" => {
                let mut out = Vec::new();
                // The window a frame may ask for: no larger than the chunk (at least zstd's
                // level-3 window, at most its default limit).
                let window_log =
                    (u64::BITS - claimed.saturating_sub(1).leading_zeros()).clamp(22, 27);
                zstd::stream::read::Decoder::with_buffer(&data[..])
                    .and_then(|mut d| {
                        d.window_log_max(window_log)?;
                        d.take(claimed + 1).read_to_end(&mut out)
                    })
                    .map_err(|e| format!("its zstd data does not decompress: {e}"))?;
                out
            }
            other => {
                return Err(format!(
                    "compression \"{}\": allowed zstd or none (what lscd writes)",
                    crate::format::clipped(other)
                ));
            }
        };
        if records.len() as u64 != claimed {
            return Err(format!(
                "decompresses to {}{} bytes, its header claims {claimed}",
                records.len(),
                if records.len() as u64 > claimed {
                    " or more"
                } else {
                    ""
                }
            ));
        }
        let calculated = crc32fast::hash(&records);
        let saved = header.uncompressed_crc;
        if saved != 0 && calculated != saved {
            return Err(format!(
                "CRC32 of its {claimed} uncompressed bytes is {calculated:08x}, expected {saved:08x} (as written)"
            ));
        }
        Ok(records)
    }

    /// The data end record: the data section's CRC32, then the summary's; nothing after it is
    /// read for messages.
    fn data_end(&mut self, at: usize, body: &[u8]) {
        self.done = true;
        let saved = match mcap::parse_record(op::DATA_END, body) {
            Ok(Record::DataEnd(d)) => d.data_section_crc,
            _ => {
                return self.note(
                    at,
                    "data end",
                    format!(
                        "{} bytes, expected 4 (the data section's CRC32)",
                        body.len()
                    ),
                    body.len() + RECORD_HEADER_BYTES as usize,
                );
            }
        };
        let calculated = crc32fast::hash(&self.bytes[..at]);
        if saved != 0 && saved != calculated && self.damage.is_empty() && self.orphans == 0 {
            self.note(
                at,
                "data section",
                format!(
                    "CRC32 of bytes 0–{at} is {calculated:08x}, expected {saved:08x}: damage outside the chunks (in a metadata, schema, channel or index record), not located"
                ),
                0,
            );
        }
        self.check_summary();
    }

    /// The summary's CRC32 (from its start to the footer's CRC field), when the file ends with
    /// a footer and the magic.
    fn check_summary(&mut self) {
        let footer_record = RECORD_HEADER_BYTES as usize + 20;
        let n = self.bytes.len();
        let magic = mcap::MAGIC.len();
        let Some(footer_at) = n.checked_sub(footer_record + magic) else {
            return;
        };
        if footer_at < self.pos || !self.bytes[n - magic..].eq(mcap::MAGIC) {
            return self.note(
                self.pos,
                "summary",
                "the file does not end with a footer and the MCAP magic".to_string(),
                0,
            );
        }
        let body = &self.bytes[footer_at + RECORD_HEADER_BYTES as usize..n - magic];
        let footer = match mcap::parse_record(op::FOOTER, body) {
            Ok(Record::Footer(f)) if self.bytes[footer_at] == op::FOOTER => f,
            _ => {
                return self.note(
                    footer_at,
                    "footer",
                    "not a footer record before the closing magic".to_string(),
                    0,
                );
            }
        };
        if footer.summary_crc == 0 {
            return;
        }
        let start = if footer.summary_start == 0 {
            self.pos
        } else {
            footer.summary_start as usize
        };
        let end = footer_at + RECORD_HEADER_BYTES as usize + 16;
        if start < self.pos || start > footer_at {
            return self.note(
                footer_at,
                "footer",
                format!(
                    "summary_start = {}: allowed {}–{footer_at} (after the data end)",
                    footer.summary_start, self.pos
                ),
                0,
            );
        }
        let calculated = crc32fast::hash(&self.bytes[start..end]);
        if calculated != footer.summary_crc {
            self.note(
                start,
                "summary",
                format!(
                    "CRC32 is {calculated:08x}, expected {:08x} (the summary is not used: what was read is intact)",
                    footer.summary_crc
                ),
                0,
            );
        }
    }
}

impl Iterator for RecordingReader<'_> {
    type Item = RecordedItem;

    fn next(&mut self) -> Option<RecordedItem> {
        loop {
            if let Some(item) = self.pending.pop_front() {
                return Some(item);
            }
            if self.done {
                return None;
            }
            self.step();
        }
    }
}

/// The name of the record of `opcode`, `None` when it is none of MCAP's.
fn record_kind(opcode: u8) -> Option<&'static str> {
    Some(match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => return None,
    })
}
