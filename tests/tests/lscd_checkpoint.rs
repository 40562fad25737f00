//! Checkpoints with the real binary: written for the owner only, self-checking (an edited or
//! damaged file is refused unless `--accept-edited`), every field checked on `--resume` with a
//! message naming it (exit status 2, never a panic).

use lsc_daemon::service::Checkpoint;
use lsc_tests::{lscd, scratch, stderr};
use serde_json::{Value, json};
use std::os::unix::fs::PermissionsExt;
use std::path::Path;

/// A headless demo run of 0.002 s (256 steps) that averages, records and checkpoints at its
/// end, in `dir`: the checkpoint's path.
fn demo_checkpoint(dir: &Path) -> String {
    let ck = dir.join("demo.checkpoint.json");
    let rec = dir.join("demo.mcap");
    let o = lscd(&[
        "run",
        "--preset",
        "demo",
        "--headless",
        "--threads",
        "1",
        "--until",
        "0.002",
        "--average-from",
        "0",
        "--sample-every",
        "10",
        "--batch-duration",
        "0.0003",
        "--checkpoint",
        &ck.to_string_lossy(),
        "--record",
        &rec.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in [&ck, &rec] {
        let mode = std::fs::metadata(file)
            .expect("written")
            .permissions()
            .mode()
            & 0o777;
        assert_eq!(mode, 0o600, "{} is for its owner only", file.display());
    }
    ck.to_string_lossy().into_owned()
}

/// `lscd run --resume CHECKPOINT` to 0.0025 s, headless, recording to a new file, with `extra`
/// arguments.
fn resume(checkpoint: &str, extra: &[&str]) -> std::process::Output {
    static RUNS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let record = format!("{checkpoint}.resumed-{n}.mcap");
    let mut args = vec![
        "run",
        "--resume",
        checkpoint,
        "--headless",
        "--threads",
        "1",
        "--until",
        "0.0025",
        "--record",
        &record,
    ];
    args.extend_from_slice(extra);
    lscd(&args)
}

/// The checkpoint at `from` with `edit` applied to its JSON, written to `to` sealed with a
/// matching checksum (what a careful forger or a bug would produce): only the field checks
/// stand between it and the run.
fn resealed(from: &str, to: &Path, edit: impl FnOnce(&mut Value)) -> String {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(from).expect("checkpoint")).expect("JSON");
    edit(&mut v);
    let c: Checkpoint = serde_json::from_value(v).expect("still a checkpoint's layout");
    c.write(to, 0o600).expect("written");
    to.to_string_lossy().into_owned()
}

#[test]
fn an_intact_checkpoint_resumes_and_an_edited_one_needs_accept_edited() {
    let dir = scratch("ck-edited");
    let ck = demo_checkpoint(&dir);
    let o = resume(&ck, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&ck).expect("checkpoint");
    // A value edited by hand (V 0.1 → 0.2 m/s: within range, so only the checksum tells).
    let edited_velocity = dir.join("velocity.json");
    assert!(text.contains("\"shear_velocity\":0.1"), "{text:.300}");
    std::fs::write(
        &edited_velocity,
        text.replace("\"shear_velocity\":0.1", "\"shear_velocity\":0.2"),
    )
    .expect("write");
    let edited_velocity = edited_velocity.to_string_lossy().into_owned();
    let o = resume(&edited_velocity, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("not as lscd wrote it")
            && err.contains("checksum: the content's is sha256:")
            && err.contains("--accept-edited"),
        "{err}"
    );
    let o = resume(&edited_velocity, &["--accept-edited"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--accept-edited:"), "{}", stderr(&o));
    // The step count zeroed (the issue's `snapshot.steps = 0`): refused as edited.
    let steps = dir.join("steps.json");
    let v: Value = serde_json::from_str(&text).expect("JSON");
    let n = v["snapshot"]["steps"].as_u64().expect("steps");
    std::fs::write(
        &steps,
        text.replace(&format!("\"steps\":{n},"), "\"steps\":0,"),
    )
    .expect("write");
    let o = resume(&steps.to_string_lossy(), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // The friction edited in the scene with a matching checksum: the scene digest names it,
    // and --accept-edited logs it.
    let friction = resealed(&ck, &dir.join("friction.json"), |v| {
        let scene = v["scene_toml"].as_str().expect("scene").to_string();
        v["scene_toml"] = json!(scene.replacen("friction = 0.3", "friction = 0.4", 1));
    });
    let o = resume(&friction, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("scene_toml: material.friction changed"),
        "{err}"
    );
    let o = resume(&friction, &["--accept-edited"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("--accept-edited") && err.contains("material.friction changed"),
        "{err}"
    );
    // A checkpoint of format 1 (before checksums) is taken only with --accept-edited.
    let old = dir.join("format1.json");
    let mut v: Value = serde_json::from_str(&text).expect("JSON");
    v["format"] = json!(1);
    if let Value::Object(m) = &mut v {
        m.remove("checksum");
        m.remove("scene_digest");
    }
    std::fs::write(&old, v.to_string()).expect("write");
    let old = old.to_string_lossy().into_owned();
    let o = resume(&old, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("format 1") && err.contains("no checksum"),
        "{err}"
    );
    let o = resume(&old, &["--accept-edited"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn crafted_checkpoints_are_refused_naming_the_field_never_panicking() {
    let dir = scratch("ck-crafted");
    let ck = demo_checkpoint(&dir);
    type Edit = fn(&mut Value);
    let cases: [(&str, Edit); 9] = [
        // Before: 1e-30 Hz was taken, and its period overflowed (a panic of the simulation).
        (
            "rates.fields_hz = 1e-30 Hz: allowed 0 (off) or 1e-3 to 100 Hz",
            |v| v["rates"]["fields_hz"] = json!(1e-30),
        ),
        // Before: an index panic in analysis/average.rs at the next batch.
        (
            "averages.batch_statistics.squared_deviations = 1 values: allowed 0 or",
            |v| v["averages"]["batch_statistics"]["squared_deviations"] = json!([0.0]),
        ),
        ("averages.total.sum = 2 values: allowed 0 or", |v| {
            v["averages"]["total"]["sum"] = json!([0.0, 0.0])
        }),
        ("snapshot.steps = 18446744073709551615", |v| {
            v["snapshot"]["steps"] = json!(u64::MAX)
        }),
        ("snapshot.start_time = 1e300 s", |v| {
            v["snapshot"]["start_time"] = json!(1e300)
        }),
        ("end_step = 18446744073709551615", |v| {
            v["end_step"] = json!(u64::MAX)
        }),
        ("schedule.started_at = 1000000000.0 s", |v| {
            v["schedule"]["started_at"] = json!(1e9)
        }),
        (
            "schedule.shear_velocity = 50.0 m/s: allowed a finite shear velocity within ±10 m/s",
            |v| v["schedule"]["shear_velocity"] = json!(50.0),
        ),
        ("threads = 0: allowed 1 to 1024", |v| {
            v["threads"] = json!(0)
        }),
    ];
    for (k, (message, edit)) in cases.into_iter().enumerate() {
        let crafted = resealed(&ck, &dir.join(format!("crafted-{k}.json")), edit);
        let o = resume(&crafted, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{message}: {err}");
        assert!(
            err.contains("--resume = ") && err.contains(message),
            "{message}\n  got: {err}"
        );
    }
}

/// A full disk, by a file-size limit (`ulimit -f`, SIGXFSZ ignored: writes past it fail as on a
/// full disk, without root): the end-time checkpoint and the recording fail, the run ends with
/// status 1 naming both, the previous checkpoint stays intact and no `*.tmp` is left behind.
#[test]
fn a_full_disk_fails_the_run_and_leaves_the_last_checkpoint_and_no_partial_file() {
    let dir = scratch("ck-full");
    let ck = demo_checkpoint(&dir);
    let before = std::fs::read(&ck).expect("checkpoint");
    let rec = dir.join("full.mcap");
    let o = std::process::Command::new("sh")
        .args([
            "-c",
            "ulimit -f 60; trap '' XFSZ; exec \"$0\" \"$@\"",
            &lsc_tests::binary("lscd").to_string_lossy(),
            "run",
            "--resume",
            &ck,
            "--headless",
            "--threads",
            "1",
            "--until",
            "0.004",
            "--checkpoint",
            &ck,
            "--record",
            &rec.to_string_lossy(),
        ])
        .output()
        .expect("sh");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("what it was to write is incomplete")
            && err.contains(&format!("cannot write {ck}"))
            && err.contains("recording"),
        "{err}"
    );
    let left: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "partial files left: {left:?}");
    assert!(
        std::fs::read(&ck).expect("checkpoint") == before,
        "the last checkpoint is kept"
    );
    let o = resume(&ck, &[]);
    assert!(o.status.success(), "it still resumes: {}", stderr(&o));
}
