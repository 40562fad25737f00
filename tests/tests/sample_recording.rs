//! The committed sample `recordings/demo.mcap`: of today's format (a `/grains` channel), small,
//! and `lsc export` of it writes every file its message tells the user to open; an export of a
//! recording without `/grains` names only the collection it wrote.

use lsc_shared::fields::FieldsLayout;
use lsc_shared::protocol::{FieldsHeader, FrameHeader};
use lsc_shared::record::{TOPIC_FIELDS, TOPIC_GRAINS, encode_fields};
use lsc_tests::{binary, scratch};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Largest size the sample may have, bytes (it is committed to the repository).
const MAX_SAMPLE_BYTES: u64 = 2_000_000;

fn sample() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../recordings/demo.mcap")
}

/// Messages per topic of the recording at `path`.
fn topics(path: &Path) -> BTreeMap<String, usize> {
    let bytes = std::fs::read(path).expect("recording");
    let mut counts = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        *counts.entry(m.channel.topic.clone()).or_insert(0) += 1;
    }
    counts
}

/// `lsc export REC --vtk DIR`; its stdout, after checking that every collection it tells the
/// user to open ("open A and B in ParaView") is in DIR.
fn export_and_check_named_files(recording: &Path, dir: &Path) -> String {
    let o = Command::new(binary("lsc"))
        .arg("export")
        .arg(recording)
        .arg("--vtk")
        .arg(dir)
        .output()
        .expect("lsc export");
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let named = stdout
        .split_once(": open ")
        .and_then(|(_, rest)| rest.split_once(" in ParaView"))
        .map(|(files, _)| files.split(" and ").map(str::to_string).collect::<Vec<_>>())
        .unwrap_or_else(|| panic!("no \"open … in ParaView\" in {stdout:?}"));
    for file in &named {
        assert!(
            dir.join(file).is_file(),
            "the message names {file}, which was not written: {stdout}"
        );
    }
    stdout
}

#[test]
fn the_sample_recording_is_of_today_s_format_small_and_exports_what_it_says() {
    let path = sample();
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    assert!(
        size > 0 && size < MAX_SAMPLE_BYTES,
        "recordings/demo.mcap is {size} bytes: allowed under {MAX_SAMPLE_BYTES}"
    );
    let counts = topics(&path);
    assert!(
        counts.get(TOPIC_GRAINS).is_some_and(|&n| n > 0),
        "recordings/demo.mcap has no {TOPIC_GRAINS}: record it again (recordings/README.md): {counts:?}"
    );
    let dir = scratch("sample-export");
    let stdout = export_and_check_named_files(&path, &dir);
    assert!(
        stdout.contains("particles.pvd") && stdout.contains("fields.pvd"),
        "{stdout}"
    );
}

#[test]
fn an_export_without_grains_names_only_the_collection_it_wrote() {
    let dir = scratch("export-no-grains");
    let path = dir.join("fields-only.mcap");
    let header = FieldsHeader {
        header: FrameHeader::new(1, 100, 0.5),
        ny: 2,
        nz: 2,
        samples: 3,
        x_length_m: 0.1,
        ..FieldsHeader::default()
    };
    let layout = FieldsLayout::of(&header);
    let mut data = vec![0.5f32; layout.len()];
    data[layout.y_edges()].copy_from_slice(&[0.0, 0.05, 0.1]);
    data[layout.z_edges()].copy_from_slice(&[0.0, 0.05, 0.1]);
    {
        let file = std::fs::File::create(&path).expect("recording");
        let mut w = mcap::Writer::new(std::io::BufWriter::new(file)).expect("mcap writer");
        let channel = w
            .add_channel(0, TOPIC_FIELDS, "json", &BTreeMap::new())
            .expect("channel");
        let message = encode_fields(&header, &data, 1);
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: 1,
                log_time: 1,
                publish_time: 1,
            },
            &message,
        )
        .expect("message");
        w.finish().expect("finish");
    }
    let stdout = export_and_check_named_files(&path, &dir.join("vtk"));
    assert!(
        stdout.contains("0 particle files") && !stdout.contains("particles.pvd"),
        "{stdout}"
    );
}
