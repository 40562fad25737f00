//! The guarded reader of recordings (`lsc_shared::record::RecordingReader`): an intact file
//! reads exactly as the `mcap` crate reads it, and each kind of damage — a chunk claiming a
//! huge size, a flipped byte under a chunk's CRC32, a file cut short, a record length past the
//! end, a damaged metadata record — is named (offset, record, what was expected) while what
//! lies around it is still read, with no allocation larger than the bound the reader states.

use lsc_shared::record::{Damage, RecordedItem, RecordingReader, max_chunk_bytes};
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts the largest single allocation (to hold the reader to its bound).
struct Largest;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Largest = Largest;

/// A recording of `n` messages of a few hundred bytes on one channel, in chunks of about
/// 1 kB, compressed with zstd or not, and a metadata record.
fn recording(n: u32, compressed: bool) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(compressed.then_some(mcap::Compression::Zstd))
        .chunk_size(Some(1024))
        .create(&mut out)
        .unwrap_or_else(|e| panic!("{e}"));
    let schema = w
        .add_schema("s", "jsonschema", b"{}")
        .unwrap_or_else(|e| panic!("{e}"));
    let channel = w
        .add_channel(schema, "/t", "json", &BTreeMap::new())
        .unwrap_or_else(|e| panic!("{e}"));
    w.write_metadata(&mcap::records::Metadata {
        name: "lsc.scene".into(),
        metadata: BTreeMap::from([("toml".to_string(), "x = 1".to_string())]),
    })
    .unwrap_or_else(|e| panic!("{e}"));
    for i in 0..n {
        let data = format!("{{\"i\": {i}, \"pad\": \"{}\"}}", "ab".repeat(100));
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i,
                log_time: u64::from(i),
                publish_time: u64::from(i),
            },
            data.as_bytes(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    }
    w.finish().unwrap_or_else(|e| panic!("{e}"));
    drop(w);
    out.into_inner()
}

/// The sequence numbers of the messages read, the metadata count and the damage.
fn read(bytes: &[u8]) -> (Vec<u32>, usize, Vec<Damage>) {
    let mut reader = RecordingReader::new(bytes).unwrap_or_else(|e| panic!("{e}"));
    let (mut seqs, mut metadata) = (Vec::new(), 0);
    for item in reader.by_ref() {
        match item {
            RecordedItem::Message(m) => seqs.push(m.sequence),
            RecordedItem::Metadata(_) => metadata += 1,
        }
    }
    (seqs, metadata, reader.damage().to_vec())
}

/// Offsets of the top-level records of `opcode`.
fn offsets(bytes: &[u8], opcode: u8) -> Vec<usize> {
    let mut at = 8;
    let mut out = Vec::new();
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap_or([0; 8])) as usize;
        if bytes[at] == opcode {
            out.push(at);
        }
        at += 9 + len;
    }
    out
}

#[test]
fn an_intact_recording_reads_as_the_mcap_crate_reads_it() {
    for compressed in [true, false] {
        let bytes = recording(50, compressed);
        let (seqs, metadata, damage) = read(&bytes);
        let theirs: Vec<u32> = mcap::MessageStream::new(&bytes)
            .unwrap_or_else(|e| panic!("{e}"))
            .map(|m| m.map(|m| m.sequence).unwrap_or(u32::MAX))
            .collect();
        assert_eq!(seqs, theirs);
        assert_eq!(seqs.len(), 50);
        assert_eq!(metadata, 1);
        assert!(damage.is_empty(), "{damage:?}");
    }
    let demo = std::fs::read("../recordings/demo.mcap").unwrap_or_else(|e| panic!("{e}"));
    let (seqs, metadata, damage) = read(&demo);
    assert!(damage.is_empty(), "{damage:?}");
    assert!(metadata >= 1);
    let theirs = mcap::MessageStream::new(&demo)
        .unwrap_or_else(|e| panic!("{e}"))
        .count();
    assert_eq!(seqs.len(), theirs);
}

#[test]
fn a_chunk_claiming_a_huge_size_is_skipped_without_allocating_it() {
    let mut bytes = recording(50, true);
    let chunks = offsets(&bytes, 0x06);
    assert!(chunks.len() > 3, "{} chunks", chunks.len());
    // The uncompressed size follows the record header and the two times.
    let size_at = chunks[2] + 9 + 16;
    bytes[size_at..size_at + 8].copy_from_slice(&(0x0d54_0000_0000_0000u64).to_le_bytes());
    LARGEST.store(0, Ordering::Relaxed);
    let (seqs, _, damage) = read(&bytes);
    let largest = LARGEST.load(Ordering::Relaxed) as u64;
    assert!(
        largest <= max_chunk_bytes(bytes.len() as u64),
        "allocated {largest} bytes"
    );
    assert_eq!(damage.len(), 1, "{damage:?}");
    let d = &damage[0];
    assert_eq!((d.offset, d.record), (chunks[2] as u64, "chunk"));
    assert!(
        d.problem.contains("uncompressed bytes, allowed at most"),
        "{d}"
    );
    assert!(!d.rest_lost && d.skipped_bytes > 0, "{d:?}");
    // The chunks before and after are read.
    let (all, _, _) = read(&recording(50, true));
    assert!(
        seqs.len() < all.len() && seqs.contains(&0) && seqs.contains(&49),
        "{seqs:?}"
    );
}

#[test]
fn a_flipped_byte_under_a_chunk_crc_is_named_and_its_chunk_skipped() {
    let mut bytes = recording(50, false);
    let chunks = offsets(&bytes, 0x06);
    // Inside the second chunk's message payload (the padding of "abab…").
    let target = chunks[2] + 9 + 200;
    bytes[target] ^= 0x01;
    let (seqs, _, damage) = read(&bytes);
    assert_eq!(damage.len(), 1, "{damage:?}");
    assert_eq!(damage[0].offset, chunks[2] as u64);
    assert!(damage[0].problem.contains("CRC32"), "{}", damage[0]);
    assert!(damage[0].problem.contains("expected"), "{}", damage[0]);
    assert!(seqs.contains(&0) && seqs.contains(&49), "{seqs:?}");
}

#[test]
fn a_file_cut_short_keeps_what_precedes_the_cut() {
    let bytes = recording(50, true);
    let chunks = offsets(&bytes, 0x06);
    let cut = &bytes[..chunks[3] + 40];
    let (seqs, _, damage) = read(cut);
    assert!(!seqs.is_empty(), "nothing read");
    let last = damage.last().unwrap_or_else(|| panic!("no damage named"));
    assert!(last.rest_lost, "{last:?}");
    assert_eq!(last.offset, chunks[3] as u64);
    assert!(last.problem.contains("are left in the file"), "{last}");
}

#[test]
fn a_damaged_record_outside_the_chunks_is_caught_by_the_data_section_crc() {
    let mut bytes = recording(5, true);
    let meta = offsets(&bytes, 0x0c)[0];
    // The value "x = 1" of the metadata: still parses, says something else.
    let at = meta
        + bytes[meta..]
            .windows(5)
            .position(|w| w == b"x = 1")
            .unwrap_or(0)
        + 4;
    bytes[at] = b'9';
    let (_, _, damage) = read(&bytes);
    assert!(
        damage
            .iter()
            .any(|d| d.record == "data section" && d.problem.contains("CRC32")),
        "{damage:?}"
    );
}
