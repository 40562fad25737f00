//! Other tools against the real daemon: the Python client of `clients/python/` (ctypes classes
//! with the exact iceoryx2 type names, over Python iceoryx2 0.10) reads a live daemon's status
//! and pauses and resumes it; every message of a fresh recording passes the JSON schema embedded
//! in the file (Python `jsonschema`), `/grains` (a `foxglove.SceneUpdate`) too, and the one clock
//! policy; a guard trip is logged at ERROR; the client decodes every service by the document
//! (the fields by the names of its catalogue), tells a killed daemon by its pid; a lingering
//! daemon's recording stops growing.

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

/// The Python client against a live demo, reading the document's contract only: the notify ids,
/// the status, a bad magic, the fields slice cut by the document's fields catalogue (φ, θx and
/// the band mask by name, while paused so that the Rust client reads the same frame), the
/// particles, the grains (a new subscriber gets a fresh frame, never the one of an earlier
/// subscriber), the events; every count is printed for the report.
const EVERY_SERVICE: &str = r#"
import json, math, sys, time
import lsc_client
def finite(xs):
    return [x if math.isfinite(x) else None for x in xs]
def wait_state(d, state):
    deadline = time.time() + 30
    while d.status().state_name() != state and time.time() < deadline:
        time.sleep(0.05)
    return d.status()
out = {"decoded": {}}
with lsc_client.Daemon(sys.argv[1]) as d:
    out["notified"] = sorted(set(d.notifications(wait_s=2.0)))
    out["decoded"]["notify"] = len(out["notified"])
    s = d.status(timeout_s=30)
    out["status"] = [s.state_name(), lsc_client.STEADY_STATES[min(s.steady_state, 2)]]
    out["decoded"]["status"] = len(lsc_client.StatusFrame._fields_)
    r = d.control("pause", magic=0x1234)
    out["bad_magic"] = [r.code_name(), r.message_text(), r.header.seq]
    r = d.control("pause")
    out["decoded"]["control"] = 2
    wait_state(d, "paused")
    p = d.particles(timeout_s=10)
    out["particles"] = [p["header"].total, len(p["particles"])]
    out["decoded"]["particles"] = len(p["particles"])
    g = d.grains(timeout_s=10)
    out["decoded"]["grains"] = len(g["grains"])
    old_step = g["header"].header.step
    # Let go of the grains, step on, pause again: a new subscriber must get this step's grains.
    d._grains.delete()
    d._grains = None
    d.control("resume")
    deadline = time.time() + 30
    while d.status().header.step <= old_step and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.5)
    d.control("pause")
    paused = wait_state(d, "paused")
    time.sleep(1.5)
    g = d.grains(timeout_s=10)
    out["grains_steps"] = [old_step, g["header"].header.step, paused.header.step]
    # Paused for 1.5 s: the last fields frame is the paused run's, the one the Rust client reads
    # after this script.
    f = d.fields(timeout_s=10)
    h = f["header"]
    out["fields"] = {
        "seq": h.header.seq, "ny": h.ny, "nz": h.nz,
        "phi": finite(f["fields"]["packing_fraction"]["value"]),
        "theta_x": finite(f["fields"]["theta_x"]["value"]),
        "band": finite(f["fields"]["shear_band"]["value"]),
        "theta_x_band": finite(f["fields"]["theta_x_band"]["value"]),
        "units": [f["fields"][n]["unit"] for n in ("packing_fraction", "theta_x", "shear_band")],
    }
    out["decoded"]["fields"] = len(f["fields"])
    events = d.events()
    out["events"] = [e.kind_name() for e in events]
    out["decoded"]["events"] = len(events)
print(json.dumps(out))
"#;

#[test]
fn a_python_client_decodes_every_service_by_the_document() {
    let dir = scratch("interop-every");
    let name = unique_name("interop-every");
    let mut d = Daemon::start(
        &dir,
        &name,
        &[
            "--preset",
            "demo",
            "--until",
            "100",
            "--threads",
            "1",
            "--average-from",
            "0",
        ],
    );
    client::wait_for(&name, 60, |s| s.averaging_samples >= 2);
    let out = run_python(EVERY_SERVICE, &[&name]);
    eprintln!("decoded: {}", out["decoded"]);
    for stream in ["status", "fields", "particles"] {
        assert!(
            out["notified"].to_string().contains(stream),
            "{stream} notified: {out}"
        );
    }
    assert_eq!(out["bad_magic"][0], "bad magic", "{out}");
    assert!(
        out["bad_magic"][1]
            .as_str()
            .is_some_and(|m| m.contains("not an LSC request")),
        "{out}"
    );
    // The Rust client reads the same (paused) frame: the Python one cut it by the names of the
    // document's table.
    let frame = client::fields(&name).expect("fields frame");
    let f = &out["fields"];
    assert_eq!(f["seq"], frame.header.header.seq, "{out}");
    assert_eq!(f["units"], serde_json::json!(["1", "rad", "1"]), "{out}");
    let as_json = |name: &str| -> Value {
        let values = frame
            .get(name)
            .map(|v| v.value.to_vec())
            .unwrap_or_default();
        Value::Array(
            values
                .iter()
                .map(|&x| {
                    if x.is_finite() {
                        serde_json::json!(f64::from(x))
                    } else {
                        Value::Null
                    }
                })
                .collect(),
        )
    };
    let cells = (frame.header.ny * frame.header.nz) as usize;
    for (python, rust) in [
        ("phi", "packing_fraction"),
        ("theta_x", "theta_x"),
        ("band", "shear_band"),
        ("theta_x_band", "theta_x_band"),
    ] {
        assert_eq!(f[python], as_json(rust), "{python} by name: {out}");
    }
    assert_eq!(f["phi"].as_array().map(Vec::len), Some(cells), "{out}");
    let band_values: Vec<f64> = f["band"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    assert!(
        band_values.len() == cells && band_values.iter().all(|&b| b == 0.0 || b == 1.0),
        "the band mask is 0 or 1 in every cell: {out}"
    );
    assert_eq!(out["particles"], serde_json::json!([600, 600]), "{out}");
    // The second subscriber's first grains are of the step it subscribed at, not the first's.
    let steps = &out["grains_steps"];
    assert!(steps[0].as_u64() < steps[2].as_u64(), "{out}");
    assert_eq!(
        steps[1], steps[2],
        "fresh grains for a new subscriber: {out}"
    );
    assert!(out["events"].to_string().contains("\"paused\""), "{out}");
    let stop = lsc_shared::protocol::ControlRequest::new(1, lsc_shared::protocol::Command::Stop);
    assert!(client::request(&name, stop).is_some(), "stop answered");
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
}

/// The document's way to tell that a daemon died: a daemon killed with SIGKILL announces
/// nothing on notify; the pid of its last status no longer runs.
const KILLED: &str = r#"
import json, os, signal, sys, time
import lsc_client
out = {}
with lsc_client.Daemon(sys.argv[1]) as d:
    s = d.status(timeout_s=30)
    out["alive_before"] = d.alive()
    d.notifications(wait_s=0.5)
    os.kill(s.pid, signal.SIGKILL)
    deadline = time.time() + 10
    while d.alive() and time.time() < deadline:
        time.sleep(0.05)
    out["alive_after"] = d.alive()
    # What was sent before the kill may still be queued: drain it, then listen.
    d.notifications(wait_s=0.5)
    out["notified_after"] = d.notifications(wait_s=2.0)
print(json.dumps(out))
"#;

#[test]
fn a_python_client_tells_a_killed_daemon_by_its_pid() {
    let dir = scratch("interop-killed");
    let name = unique_name("interop-killed");
    let mut d = Daemon::start(&dir, &name, &["--preset", "demo", "--threads", "1"]);
    let out = run_python(KILLED, &[&name]);
    assert_eq!(out["alive_before"], true, "{out}");
    assert_eq!(out["alive_after"], false, "{out}");
    // Nothing on notify after the kill (what was queued before it is drained first).
    assert_eq!(out["notified_after"], serde_json::json!([]), "{out}");
    assert_eq!(d.wait(10), None, "killed by a signal: no exit code");
}

/// A finished daemon that lingers records a status only when something changes: its recording
/// stops growing (it once grew by 8.6 kB every 10 s, a status a second), and what comes after
/// (the stop) is still recorded.
#[test]
fn a_finished_lingering_daemon_s_recording_stops_growing() {
    let dir = scratch("interop-linger");
    let name = unique_name("interop-linger");
    let rec = dir.join("linger.mcap");
    let rec_s = rec.to_string_lossy().into_owned();
    let mut d = Daemon::start(
        &dir,
        &name,
        &[
            "--preset",
            "demo",
            "--until",
            "0.05",
            "--linger",
            "--threads",
            "1",
            "--record",
            &rec_s,
        ],
    );
    client::wait_for(&name, 120, |s| {
        s.run_state() == lsc_shared::protocol::RunState::Finished
    });
    // What the end brings is recorded once: the last averages, the end checkpoint, and the
    // particles of the last step with the next snapshot due (every 5 s), flushed a second later.
    std::thread::sleep(std::time::Duration::from_secs(7));
    let size = || std::fs::metadata(&rec).map(|m| m.len()).unwrap_or(0);
    let before = size();
    std::thread::sleep(std::time::Duration::from_secs(6));
    let after = size();
    assert_eq!(
        after,
        before,
        "{} bytes recorded in 6 s of lingering",
        after.saturating_sub(before)
    );
    let r = client::request(
        &name,
        lsc_shared::protocol::ControlRequest::new(1, lsc_shared::protocol::Command::Stop),
    );
    assert!(r.is_some(), "stop answered");
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
    let report = run_python(VALIDATE, &[&rec_s]);
    assert_eq!(report["invalid"], Value::Array(vec![]), "{report}");
    let states = report["states"].to_string();
    assert!(
        states.ends_with("\"finished\",\"stopping\"]"),
        "the finished status, then the stop: {report}"
    );
}
