//! Damaged recordings under fuzzing: a recording of status, fields and grains (in chunks of
//! 8 kB, zstd, as `lscd run --record` writes them) with seeded random bit flips (anywhere, or
//! inside one chunk's compressed data) or cut short at a random byte, given to `lsc export`
//! and to the replay's reader (`Recording::from_bytes`, in a child process). Each case either
//! reads as the intact file does or names the damage: `lsc export` exits 4 (or 2 when nothing
//! could be read) with "byte N: …", the replay lists it in its problems or refuses the file.
//! None crashes, hangs (20 s), needs more than 1 GiB of address space or changes what is
//! exported or played without a word. The suite prints its counts (tried, refused cleanly,
//! crashed, hung, too much memory, silent).
//!
//! Seeded (`LSC_FUZZ_SEED`, default 0; `LSC_FUZZ_CASES`, default 60 per reader), so a failure
//! names its case and seed and replays exactly.

use lsc_engine::scene::Rng;
use lsc_shared::fields::FieldsLayout;
use lsc_shared::protocol::{EventFrame, FieldsHeader, FrameHeader, StatusFrame, Text};
use lsc_shared::record::{
    CHANNELS, GrainsSnapshot, LogLevel, RecordedGrain, RecordedSphere, TOPIC_EVENTS, TOPIC_FIELDS,
    TOPIC_GRAINS, TOPIC_STATUS, encode_event, encode_fields, encode_grains, encode_status,
};
use lsc_tests::{binary, scratch};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn env_or(key: &str, default: u64) -> u64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A small recording: 10 s of status at 10 Hz, fields and grains at 1 Hz, the events, the
/// scene and build metadata; chunks of 8 kB.
fn base_recording(path: &Path) {
    let file = std::fs::File::create(path).expect("create the recording");
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(8 << 10))
        .create(std::io::BufWriter::new(file))
        .expect("writer");
    let mut ids = BTreeMap::new();
    for c in CHANNELS {
        let schema = w
            .add_schema(c.schema, "jsonschema", c.schema_json.as_bytes())
            .expect("schema");
        let id = w
            .add_channel(schema, c.topic, "json", &BTreeMap::new())
            .expect("channel");
        ids.insert(c.topic, id);
    }
    w.write_metadata(&mcap::records::Metadata {
        name: lsc_shared::record::METADATA_BUILD.to_string(),
        metadata: BTreeMap::from([("daemon".to_string(), "fuzz".to_string())]),
    })
    .expect("metadata");
    let t0: u64 = 1_765_000_000_000_000_000;
    let mut seq = 0;
    let mut put = |w: &mut mcap::Writer<_>, topic: &str, t: f64, data: &[u8]| {
        seq += 1;
        let ns = t0 + (t * 1e9) as u64;
        let header = mcap::records::MessageHeader {
            channel_id: ids[topic],
            sequence: seq,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, data).expect("message");
    };
    for i in 0..=100u64 {
        let t = i as f64 / 10.0;
        let ns = t0 + (t * 1e9) as u64;
        let header = FrameHeader::new(i + 1, i * 500, t);
        if i % 25 == 0 {
            let event = EventFrame {
                header,
                text: Text::new(&format!("event at {t} s")),
                ..EventFrame::default()
            };
            put(
                &mut w,
                TOPIC_EVENTS,
                t,
                &encode_event(&event, LogLevel::Info, ns),
            );
        }
        let status = StatusFrame {
            header,
            kinetic_energy_j: t * 1e-6,
            ..StatusFrame::default()
        };
        put(&mut w, TOPIC_STATUS, t, &encode_status(&status));
        if i % 10 == 0 {
            let (fields, data) = fields(t, i / 10 + 1);
            put(&mut w, TOPIC_FIELDS, t, &encode_fields(&fields, &data, ns));
            put(
                &mut w,
                TOPIC_GRAINS,
                t,
                &encode_grains(&grains(t, i / 10 + 1), ns),
            );
        }
    }
    w.finish().expect("finish");
}

/// Fields on a grid of 4 × 6 cells at time `t`: edges in order, every value finite.
fn fields(t: f64, seq: u64) -> (FieldsHeader, Vec<f32>) {
    let header = FieldsHeader {
        header: FrameHeader::new(seq, (t / 2e-5) as u64, t),
        ny: 4,
        nz: 6,
        samples: (t * 100.0) as u64,
        averaged_time_s: t,
        x_length_m: 0.02,
        ..FieldsHeader::default()
    };
    let layout = FieldsLayout::of(&header);
    let mut data: Vec<f32> = (0..layout.len())
        .map(|k| (k as f64 * 1e-3 + t) as f32)
        .collect();
    for (i, k) in layout.y_edges().enumerate() {
        data[k] = i as f32 * 0.005;
    }
    for (i, k) in layout.z_edges().enumerate() {
        data[k] = i as f32 * 0.004;
    }
    (header, data)
}

/// 12 rods of two spheres at time `t`.
fn grains(t: f64, seq: u64) -> GrainsSnapshot {
    let n = 12;
    GrainsSnapshot {
        header: FrameHeader::new(seq, (t / 2e-5) as u64, t),
        total: n,
        stride: 1,
        grains: (0..n)
            .map(|id| RecordedGrain {
                id,
                axis: [1.0, 0.0, 0.0],
                theta_x_rad: 0.1 * id as f32,
                sphere_count: 2,
            })
            .collect(),
        spheres: (0..2 * n)
            .map(|k| RecordedSphere {
                position: [0.001 * k as f32, 0.002 + t as f32 * 1e-3, 0.003],
                radius: 0.0005,
                velocity: [0.01, 0.0, 0.0],
            })
            .collect(),
    }
}

/// Offsets of the top-level chunk records and their data (after the chunk header).
fn chunk_data(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut at = 8;
    let mut out = Vec::new();
    while at + 9 <= bytes.len() {
        let word = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().expect("8 bytes"));
        let len = word(at + 1) as usize;
        if bytes[at] == 0x06 {
            let header = at + 9;
            let compression_len =
                u32::from_le_bytes(bytes[header + 28..header + 32].try_into().expect("4")) as usize;
            let data = header + 32 + compression_len + 8;
            out.push((data, at + 9 + len));
        }
        at += 9 + len;
    }
    out
}

/// A damaged copy of `base` and what was done to it.
fn mutate(rng: &mut Rng, base: &[u8]) -> (Vec<u8>, String) {
    let pick = |rng: &mut Rng, n: usize| (rng.next_u64() % n.max(1) as u64) as usize;
    let mut bytes = base.to_vec();
    match pick(rng, 3) {
        0 => {
            let cut = 8 + pick(rng, base.len() - 8);
            bytes.truncate(cut);
            (bytes, format!("cut at byte {cut} of {}", base.len()))
        }
        kind => {
            let chunks = chunk_data(base);
            let mut flips = Vec::new();
            for _ in 0..1 + pick(rng, 3) {
                let at = if kind == 1 {
                    pick(rng, bytes.len())
                } else {
                    let (a, b) = chunks[pick(rng, chunks.len())];
                    a + pick(rng, b - a)
                };
                let bit = pick(rng, 8);
                bytes[at] ^= 1 << bit;
                flips.push(format!("byte {at} bit {bit}"));
            }
            let place = if kind == 1 {
                "anywhere"
            } else {
                "in chunk data"
            };
            (bytes, format!("flipped {place}: {}", flips.join(", ")))
        }
    }
}

/// What became of one case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Outcome {
    /// Read as the intact file is (the flip changed nothing read), nothing said.
    Intact,
    RefusedCleanly,
    Crashed,
    Hung,
    TooMuchMemory,
    /// Damage said, but not where it is (no byte offset).
    Unnamed,
    /// Read differently from the intact file, and nothing said.
    Silent,
}

/// Run `program` with `args` within 1 GiB of address space and 20 s: exit code (None for a
/// signal), stdout, stderr, whether it was killed for taking too long.
fn run_bounded(
    program: &Path,
    args: &[&str],
    env: &[(&str, &str)],
) -> (Option<i32>, String, String, bool) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(program)
        .args(args)
        .envs(env.iter().copied())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start under sh");
    let started = Instant::now();
    let mut hung = false;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if started.elapsed() > Duration::from_secs(20) {
            hung = true;
            let _ = child.kill();
            break child.wait().expect("wait");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut out = String::new();
    let mut err = String::new();
    if let Some(mut s) = child.stdout.take() {
        let _ = s.read_to_string(&mut out);
    }
    if let Some(mut s) = child.stderr.take() {
        let _ = s.read_to_string(&mut err);
    }
    (status.code(), out, err, hung)
}

fn classify_crash(code: Option<i32>, err: &str, hung: bool) -> Option<Outcome> {
    if hung {
        Some(Outcome::Hung)
    } else if err.contains("memory allocation of") || err.contains("capacity overflow") {
        Some(Outcome::TooMuchMemory)
    } else if code.is_none() || err.contains("panicked") {
        Some(Outcome::Crashed)
    } else {
        None
    }
}

/// Every file under `dir` with its bytes, by name.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            out.insert(name, std::fs::read(e.path()).unwrap_or_default());
        }
    }
    out
}

/// Count the outcomes, print them, and fail naming every case that crashed, hung, took too
/// much memory or changed the output silently.
fn tally(reader: &str, seed: u64, outcomes: &[(Outcome, String)]) {
    let count = |o: Outcome| outcomes.iter().filter(|(x, _)| *x == o).count();
    eprintln!(
        "{reader}: {} tried, {} read intact, {} refused cleanly, {} damage not located, {} crashed, {} hung, {} too much memory, {} silent",
        outcomes.len(),
        count(Outcome::Intact),
        count(Outcome::RefusedCleanly),
        count(Outcome::Unnamed),
        count(Outcome::Crashed),
        count(Outcome::Hung),
        count(Outcome::TooMuchMemory),
        count(Outcome::Silent)
    );
    let bad: Vec<String> = outcomes
        .iter()
        .enumerate()
        .filter(|(_, (o, _))| *o > Outcome::RefusedCleanly)
        .map(|(i, (o, what))| format!("case {i} (LSC_FUZZ_SEED={seed}): {o:?}: {what}"))
        .collect();
    assert!(bad.is_empty(), "{reader}:\n{}", bad.join("\n"));
}

#[test]
fn damaged_recordings_export_what_can_be_read_and_name_the_damage() {
    let dir = scratch("mcap-fuzz-export");
    let base_path = dir.join("base.mcap");
    base_recording(&base_path);
    let base = std::fs::read(&base_path).expect("base");
    let lsc = binary("lsc");
    let export = |rec: &Path, out: &Path| {
        let (rec, out) = (rec.to_string_lossy(), out.to_string_lossy());
        run_bounded(&lsc, &["export", &rec, "--vtk", &out], &[])
    };
    let (code, _, err, _) = export(&base_path, &dir.join("base-vtk"));
    assert_eq!(code, Some(0), "the intact recording: {err}");
    let expected = tree(&dir.join("base-vtk"));
    let seed = env_or("LSC_FUZZ_SEED", 0);
    let mut rng = Rng::new(seed);
    let mut outcomes = Vec::new();
    for case in 0..env_or("LSC_FUZZ_CASES", 60) {
        let (bytes, what) = mutate(&mut rng, &base);
        let rec = dir.join(format!("case{case}.mcap"));
        std::fs::write(&rec, &bytes).expect("write case");
        let out = dir.join(format!("case{case}-vtk"));
        let (code, _, err, hung) = export(&rec, &out);
        let outcome = classify_crash(code, &err, hung).unwrap_or_else(|| match code {
            Some(0) if err.is_empty() && tree(&out) == expected => Outcome::Intact,
            Some(0) if err.is_empty() => Outcome::Silent,
            _ if err.contains("\n  byte ") || err.contains("not an MCAP file") => {
                Outcome::RefusedCleanly
            }
            // Said something, but not where the damage is.
            _ => Outcome::Unnamed,
        });
        let last = err.lines().last().unwrap_or_default().to_string();
        outcomes.push((outcome, format!("{what}: exit {code:?}: {last}")));
        let _ = std::fs::remove_dir_all(&out);
    }
    tally("lsc export", seed, &outcomes);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The child of the replay suite: decode `LSC_MCAP_FUZZ_CASE` as the replay does and print
/// what it got (without its problems) as a hash, and the problems.
#[test]
fn replay_reader_child() {
    let Ok(path) = std::env::var("LSC_MCAP_FUZZ_CASE") else {
        return;
    };
    let bytes = std::fs::read(&path).expect("case file");
    match lsc_tui::source::Recording::from_bytes("case.mcap", &bytes) {
        Ok(mut r) => {
            let problems = std::mem::take(&mut r.problems);
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            format!("{r:?}").hash(&mut h);
            println!("\nread {:016x} {}", h.finish(), problems.len());
            for p in problems {
                println!("\nproblem {p}");
            }
        }
        Err(e) => println!("\nrefused {e}"),
    }
}

#[test]
fn damaged_recordings_replay_what_can_be_read_and_name_the_damage() {
    let dir = scratch("mcap-fuzz-replay");
    let base_path = dir.join("base.mcap");
    base_recording(&base_path);
    let base = std::fs::read(&base_path).expect("base");
    let me: PathBuf = std::env::current_exe().expect("test binary");
    let decode = |rec: &Path| {
        let rec = rec.to_string_lossy().into_owned();
        run_bounded(
            &me,
            &[
                "--exact",
                "replay_reader_child",
                "--nocapture",
                "--test-threads",
                "1",
            ],
            &[("LSC_MCAP_FUZZ_CASE", &rec)],
        )
    };
    let (code, out, err, _) = decode(&base_path);
    let expected = out
        .lines()
        .find_map(|l| l.strip_prefix("read "))
        .map(str::to_string)
        .unwrap_or_else(|| panic!("the intact recording: exit {code:?}\n{out}\n{err}"));
    assert!(
        expected.ends_with(" 0"),
        "the intact recording has problems: {out}"
    );
    let seed = env_or("LSC_FUZZ_SEED", 0);
    let mut rng = Rng::new(seed ^ 0x5eed);
    let mut outcomes = Vec::new();
    for case in 0..env_or("LSC_FUZZ_CASES", 60) {
        let (bytes, what) = mutate(&mut rng, &base);
        let rec = dir.join(format!("case{case}.mcap"));
        std::fs::write(&rec, &bytes).expect("write case");
        let (code, out, err, hung) = decode(&rec);
        let said = |prefix: &str| {
            out.lines()
                .find(|l| l.starts_with(prefix))
                .map(str::to_string)
        };
        let outcome = classify_crash(code, &err, hung).unwrap_or_else(|| {
            // The damage report's places are indented lines "  byte N: record: …".
            let named = out.contains("\n  byte ") || out.contains("not an MCAP file");
            match (said("read "), said("problem "), said("refused ")) {
                (_, Some(_), _) | (_, _, Some(_)) if named => Outcome::RefusedCleanly,
                (_, Some(_), _) | (_, _, Some(_)) => Outcome::Unnamed,
                (Some(r), None, _) if r == expected => Outcome::Intact,
                (Some(_), None, _) => Outcome::Silent,
                _ => Outcome::Crashed,
            }
        });
        let detail = out.lines().last().unwrap_or_default().to_string();
        let _ = std::fs::remove_file(&rec);
        outcomes.push((outcome, format!("{what}: exit {code:?}: {detail}")));
    }
    tally("lsc replay", seed, &outcomes);
    let _ = std::fs::remove_dir_all(&dir);
}
