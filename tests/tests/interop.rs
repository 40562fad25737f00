//! Other tools against the real daemon: the Python client of `clients/python/` (ctypes classes
//! with the exact iceoryx2 type names, over Python iceoryx2 0.10) reads a live daemon's status
//! and pauses and resumes it; every message of a fresh recording passes the JSON schema embedded
//! in the file (Python `jsonschema`), `/grains` (a `foxglove.SceneUpdate`) too, and the one clock
//! policy; a guard trip is logged at ERROR.

use lsc_shared::protocol::layout::layouts;
use lsc_tests::{Daemon, client, python_with, scratch, unique_name, write_file};
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// `clients/python` of the repository.
fn clients() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../clients/python")
}

/// `python3` with `clients/python` importable and the packages the clients need (installed into
/// target/python-interop when the machine lacks them).
fn python() -> Command {
    static CACHE: OnceLock<Option<PathBuf>> = OnceLock::new();
    let mut c = python_with(
        &CACHE,
        "mcap, zstandard, jsonschema, iceoryx2",
        "python-interop",
        &["mcap", "zstandard", "jsonschema", "iceoryx2>=0.10,<0.11"],
    );
    let inherited = c
        .get_envs()
        .find(|(k, _)| *k == "PYTHONPATH")
        .and_then(|(_, v)| v.map(|v| v.to_os_string()));
    let mut path = clients().into_os_string();
    if let Some(p) = inherited {
        path.push(":");
        path.push(p);
    }
    // No __pycache__ in the source tree.
    c.env("PYTHONPATH", path)
        .env("PYTHONDONTWRITEBYTECODE", "1");
    c
}

/// Run a Python script with `args`; its standard output as JSON (panics with its error output
/// when it fails).
fn run_python(script: &str, args: &[&str]) -> Value {
    let o = python()
        .args(["-c", script])
        .args(args)
        .output()
        .expect("python3");
    assert!(
        o.status.success(),
        "python failed ({}): {}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "python printed no JSON ({e}): {}",
            String::from_utf8_lossy(&o.stdout)
        )
    })
}

#[test]
fn the_python_ctypes_classes_have_the_rust_layout() {
    let o = Command::new("python3")
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .arg(clients().join("lsc_client.py"))
        .arg("--layout")
        .output()
        .expect("python3");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let python: Value = serde_json::from_slice(&o.stdout).expect("layout JSON");
    let rust = layouts();
    assert_eq!(python.as_object().map(|m| m.len()), Some(rust.len()));
    for t in rust {
        let p = &python[t.name];
        let fields: Vec<(String, usize, usize)> = p["fields"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|f| {
                        let n = |i: usize| f[i].as_u64().unwrap_or(u64::MAX) as usize;
                        (f[0].as_str().unwrap_or("").to_string(), n(1), n(2))
                    })
                    .collect()
            })
            .unwrap_or_default();
        let expected: Vec<(String, usize, usize)> = t
            .fields
            .iter()
            .map(|(n, o, s)| (n.to_string(), *o, *s))
            .collect();
        assert_eq!(p["type_name"], t.type_name, "{}", t.name);
        assert_eq!(p["size"], t.size, "{}", t.name);
        assert_eq!(p["alignment"], t.alignment, "{}", t.name);
        assert_eq!(fields, expected, "{}", t.name);
    }
}

/// The Python client against a live daemon: the status, then pause and resume through control,
/// the rate of recorded particles raised, events seen; then stop.
const PAUSE_AND_RESUME: &str = r#"
import json, sys, time
import lsc_client
out = {}
with lsc_client.Daemon(sys.argv[1]) as d:
    s = d.status(timeout_s=30)
    out["scene"] = str(s.scene)
    out["first_state"] = s.state_name()
    r = d.control("set record-particles-rate", value=10.0)
    out["rate"] = [r.code_name(), r.value]
    time.sleep(1.0)
    g = d.grains(timeout_s=10)
    h = g["header"]
    out["grains"] = {
        "total": h.total, "stride": h.stride, "count": h.grain_count, "spheres": h.sphere_count,
        "per_grain": sorted({len(x["spheres"]) for x in g["grains"]}),
        "theta_x": [min(x["theta_x_rad"] for x in g["grains"]),
                    max(x["theta_x_rad"] for x in g["grains"])],
        "radius": [min(s[3] for x in g["grains"] for s in x["spheres"]),
                   max(s[3] for x in g["grains"] for s in x["spheres"])],
        "axis_norm": max(abs(sum(c * c for c in x["axis"]) - 1) for x in g["grains"]),
    }
    r = d.control("pause")
    out["pause"] = [r.code_name(), r.message_text(), lsc_client.RUN_STATES[r.state]]
    deadline = time.time() + 20
    while d.status().state_name() != "paused" and time.time() < deadline:
        time.sleep(0.05)
    paused = d.status()
    out["paused_state"] = paused.state_name()
    time.sleep(0.5)
    out["steps_while_paused"] = d.status().header.step - paused.header.step
    r = d.control("resume")
    out["resume"] = [r.code_name(), r.message_text(), lsc_client.RUN_STATES[r.state]]
    deadline = time.time() + 20
    while d.status().header.step <= paused.header.step and time.time() < deadline:
        time.sleep(0.05)
    out["resumed_state"] = d.status().state_name()
    out["stepped_after_resume"] = d.status().header.step > paused.header.step
    time.sleep(1.0)
    out["events"] = [e.kind_name() for e in d.events()]
    r = d.control("stop")
    out["stop"] = r.code_name()
print(json.dumps(out))
"#;

const VALIDATE: &str = r#"
import json, sys
import lsc_recording
print(json.dumps(lsc_recording.validate(sys.argv[1])))
"#;

#[test]
fn a_python_client_pauses_and_resumes_a_live_daemon_whose_recording_validates() {
    let dir = scratch("interop-live");
    let name = unique_name("interop");
    let rec = dir.join("live.mcap");
    let rec_s = rec.to_string_lossy().into_owned();
    let mut d = Daemon::recording_demo(&dir, &name, &rec);
    client::wait_for(&name, 60, |s| s.averaging_samples >= 2);
    let out = run_python(PAUSE_AND_RESUME, &[&name]);
    assert_eq!(out["scene"], "demo", "{out}");
    assert_eq!(out["rate"][0], "ok", "{out}");
    assert_eq!(out["rate"][1], 10.0, "{out}");
    // The live grains: the demo's 600 rods of 5 subspheres (radii under 1 cm), every one (the
    // particles frame's thinning keeps all 600), with unit axes and θx in [0, π/2].
    let grains = &out["grains"];
    assert_eq!(grains["total"], 600, "{out}");
    assert_eq!(grains["count"], 600, "{out}");
    assert_eq!(grains["stride"], 1, "{out}");
    assert_eq!(grains["spheres"], 3000, "{out}");
    assert_eq!(grains["per_grain"], serde_json::json!([5]), "{out}");
    let range = |key: &str| -> (f64, f64) {
        let v = |i: usize| grains[key][i].as_f64().unwrap_or(f64::NAN);
        (v(0), v(1))
    };
    let (lo, hi) = range("theta_x");
    assert!(
        lo >= 0.0 && hi <= std::f64::consts::FRAC_PI_2 + 1e-6,
        "{out}"
    );
    let (lo, hi) = range("radius");
    assert!(lo > 0.0 && hi < 0.01, "{out}");
    assert!(
        grains["axis_norm"].as_f64().is_some_and(|e| e < 1e-5),
        "{out}"
    );
    assert_eq!(out["pause"][0], "ok", "{out}");
    assert_eq!(out["pause"][2], "paused", "{out}");
    assert_eq!(out["paused_state"], "paused", "{out}");
    assert_eq!(out["steps_while_paused"], 0, "{out}");
    assert_eq!(out["resume"][0], "ok", "{out}");
    assert_eq!(out["stepped_after_resume"], true, "{out}");
    let events: Vec<&str> = out["events"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let at = |kind: &str| events.iter().position(|e| *e == kind);
    assert!(
        matches!((at("paused"), at("resumed")), (Some(p), Some(r)) if p < r),
        "{out}"
    );
    assert_eq!(out["stop"], "ok", "{out}");
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());

    let report = run_python(VALIDATE, &[&rec_s]);
    for topic in ["/status", "/fields", "/particles", "/grains", "/events"] {
        assert!(
            report["counts"][topic].as_u64().unwrap_or(0) > 0,
            "{topic} recorded: {report}"
        );
    }
    assert_eq!(report["invalid"], Value::Array(vec![]), "{report}");
    assert_eq!(report["clock"], Value::Array(vec![]), "{report}");
    let states = report["states"].to_string();
    assert!(states.contains("\"paused\""), "{report}");
    assert_eq!(
        report["levels"]["paused"],
        serde_json::json!([2]),
        "{report}"
    );
}

#[test]
fn a_guard_trip_is_recorded_at_level_error_and_validates() {
    let dir = scratch("interop-guard");
    let name = unique_name("interop-guard");
    let o = lsc_tests::lscd(&["run", "--preset", "demo", "--dump-scene"]);
    let scene = String::from_utf8_lossy(&o.stdout).replace("dt = \"auto\"", "dt = 3e-4");
    let p = write_file(&dir, "unstable.toml", &scene);
    let rec = dir.join("guard.mcap");
    let rec_s = rec.to_string_lossy().into_owned();
    let mut d = Daemon::start(
        &dir,
        &name,
        &[
            "--scene",
            &p,
            "--force-dt",
            "--threads",
            "1",
            "--record",
            &rec_s,
        ],
    );
    client::wait_for(&name, 60, |s| {
        s.run_state() == lsc_shared::protocol::RunState::Halted
    });
    // Read while the daemon is still writing: the stream reader stops at the open end.
    let partial = run_python(VALIDATE, &[&rec_s]);
    assert_eq!(partial["invalid"], Value::Array(vec![]), "{partial}");
    let r = client::request(
        &name,
        lsc_shared::protocol::ControlRequest::new(1, lsc_shared::protocol::Command::Stop),
    );
    assert!(r.is_some(), "stop answered");
    assert_eq!(d.wait(60), Some(1), "{}", d.log_text());
    let report = run_python(VALIDATE, &[&rec_s]);
    assert_eq!(report["invalid"], Value::Array(vec![]), "{report}");
    assert_eq!(report["clock"], Value::Array(vec![]), "{report}");
    assert_eq!(
        report["levels"]["guard_tripped"],
        serde_json::json!([4]),
        "{report}"
    );
    assert_eq!(
        report["levels"]["warning"],
        serde_json::json!([3]),
        "{report}"
    );
    assert!(
        report["states"].to_string().contains("\"halted\""),
        "{report}"
    );
}
