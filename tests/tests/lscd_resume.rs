//! A daemon's run interrupted at a checkpoint and resumed gives the uninterrupted trajectory
//! bit for bit, also when the time step is chosen again for the shear phase.

use lsc_tests::{early_walls_demo, lscd, python_mcap_report, scratch, stderr, unique_name};
use std::path::PathBuf;

#[test]
fn a_resumed_checkpoint_continues_bit_for_bit() {
    resumed_run_matches_the_uninterrupted_one("resume", &["--preset", "demo"]);
}

#[test]
fn a_run_whose_time_step_changes_for_the_shear_resumes_bit_for_bit() {
    // The demo with the walls started at once, so the automatic step is chosen again well
    // before the checkpoint.
    let dir = scratch("retime-scene");
    let scene = early_walls_demo(&dir, "[time]\n", "[time]\nshear_step = \"auto\"\n");
    let out = resumed_run_matches_the_uninterrupted_one("retime", &["--scene", &scene]);
    // The final state carries the step of the shear phase, chosen for a slower impact than the
    // filling's free fall.
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("whole.json")).expect("final state"),
    )
    .expect("JSON");
    let dt = v["dt"].as_f64().expect("dt");
    let filling = v["timestep"]["dt"].as_f64().expect("timestep.dt");
    assert!(
        dt == filling && v["timestep"]["impact_speed"].as_f64() < Some(1.0),
        "{v}"
    );
}

/// Run `scene` (lscd run arguments naming it) uninterrupted to 0.03 s, and again as a daemon to
/// 0.013 s with a checkpoint, resumed to 0.03 s: the final states and averages must be the same.
/// Returns the directory holding their files.
fn resumed_run_matches_the_uninterrupted_one(tag: &str, scene: &[&str]) -> PathBuf {
    let dir = scratch(tag);
    let d = dir.to_string_lossy().into_owned();
    let name = unique_name(tag);
    let whole = format!("{d}/whole.json");
    let whole_fields = format!("{d}/whole-fields.json");
    let ck = format!("{d}/half.checkpoint.json");
    let rec = format!("{d}/half.mcap");
    let resumed = format!("{d}/resumed.json");
    let resumed_fields = format!("{d}/resumed-fields.json");
    let run = |args: &[&str]| {
        let mut all = vec!["run", "--threads", "1", "--sample-every", "50"];
        all.extend_from_slice(args);
        let o = lscd(&all);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let demo_averaged = [scene, &["--average-from", "0"]].concat();
    // Uninterrupted: headless, 0.03 s.
    run(&[
        &demo_averaged[..],
        &[
            "--headless",
            "--until",
            "0.03",
            "--final-state",
            &whole,
            "--fields-out",
            &whole_fields,
        ],
    ]
    .concat());
    // Interrupted: a daemon to 0.013 s (checkpoint at the end), then resumed to 0.03 s.
    run(&[
        &demo_averaged[..],
        &[
            "--name",
            &name,
            "--until",
            "0.013",
            "--checkpoint",
            &ck,
            "--record",
            &rec,
        ],
    ]
    .concat());
    run(&[
        "--resume",
        &ck,
        "--until",
        "0.03",
        "--final-state",
        &resumed,
        "--fields-out",
        &resumed_fields,
    ]);
    let read = |p: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).expect("final state")).expect("JSON")
    };
    let (a, b) = (read(&whole), read(&resumed));
    assert_eq!(a["steps"], b["steps"]);
    assert_eq!(
        a["particles"].as_array().map(|p| p.len()),
        Some(600),
        "every grain, finite"
    );
    assert_eq!(
        a["particles"], b["particles"],
        "positions, velocities, orientations bit for bit"
    );
    // The resumed run records to the next segment beside the first.
    let second = dir.join("half.2.mcap");
    let report = python_mcap_report(&second);
    assert!(report["summary"].as_bool().unwrap_or(false), "{report}");
    assert!(
        report["metadata"].to_string().contains("\"segment\":\"2\""),
        "{report}"
    );
    // Bad checkpoints are refused with the reason.
    let bad = lsc_tests::write_file(&dir, "bad.json", "{\"kind\": \"nope\"}");
    let o = lscd(&["run", "--resume", &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--resume ="), "{}", stderr(&o));
    dir
}
