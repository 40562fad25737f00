//! The daemon with the real binary: control requests, recording, signals, faults, checkpoints.
//! The client here is written against the shared protocol only (independent of `lsc`), and the
//! recordings are read by the independent Python `mcap` package.

use lsc_shared::protocol::{Command, ControlRequest, ReplyCode, RunState, Stream};
use lsc_tests::{
    Daemon, client, early_walls_demo, lscd, python_mcap_report, scratch, stderr, unique_name,
};
use std::time::Duration;

fn request(name: &str, command: Command) -> ControlRequest {
    let _ = name;
    ControlRequest::new(7, command)
}

fn ask(name: &str, q: ControlRequest) -> lsc_shared::protocol::ControlReply {
    client::request(name, q).unwrap_or_else(|| panic!("no reply from {name}"))
}

/// The demo cell runs for ever here (until 100 s, several hours); tests stop it.
const LONG_DEMO: &[&str] = &["--preset", "demo", "--until", "100", "--threads", "1"];

/// A long demo daemon recording to `<scratch>/<tag>.mcap` with `extra` arguments: its scratch
/// directory, name, recording and handle.
fn recording_demo(
    tag: &str,
    extra: &[&str],
) -> (std::path::PathBuf, String, std::path::PathBuf, Daemon) {
    let dir = scratch(tag);
    let name = unique_name(tag);
    let rec = dir.join(format!("{tag}.mcap"));
    let rec_s = rec.to_string_lossy().into_owned();
    let mut args = LONG_DEMO.to_vec();
    args.extend(["--record", &rec_s]);
    args.extend_from_slice(extra);
    let d = Daemon::start(&dir, &name, &args);
    (dir, name, rec, d)
}

#[test]
fn control_requests_are_answered_and_recorded() {
    let (dir, name, rec, mut d) = recording_demo("control", &["--average-from", "0"]);
    let s = client::wait_for(&name, 30, |s| s.header.step > 0);
    assert_eq!(s.scene.as_str(), "demo");
    assert_eq!(s.run_state(), RunState::Filling);

    // Live fields: the running averages on the y–z grid, with the window in the status.
    let s = client::wait_for(&name, 60, |s| s.averaging_samples >= 2);
    assert_eq!(s.averaging_from_s, 0.0);
    let fields = client::fields(&name).expect("a fields frame");
    let layout = fields.layout();
    assert!(layout.ny >= 10 && layout.nz >= 10, "{layout:?}");
    let phi = fields.get("packing_fraction").expect("φ");
    assert_eq!(phi.value.len(), layout.ny * layout.nz);
    let max = phi
        .value
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f32, f32::max);
    assert!(max > 0.1 && max < 0.9, "packing fraction peaks at {max}");
    assert!(fields.y_edges().windows(2).all(|w| w[1] > w[0]));

    // Malformed and out-of-range requests: answered with reasons; the run goes on.
    let r = ask(&name, request(&name, Command::Step).with_count(5));
    assert_eq!(
        r.reply_code(),
        ReplyCode::NotAllowed,
        "{}",
        r.message.as_str()
    );
    let r = ask(
        &name,
        request(&name, Command::SetWallVelocity).with_value(f64::NAN),
    );
    assert_eq!(r.reply_code(), ReplyCode::InvalidValue);
    assert!(
        r.message.as_str().contains("wall-velocity = NaN"),
        "{}",
        r.message.as_str()
    );
    let r = ask(
        &name,
        request(&name, Command::SetWallVelocity).with_value(50.0),
    );
    assert_eq!(r.reply_code(), ReplyCode::InvalidValue);
    let mut unknown = request(&name, Command::Pause);
    unknown.command = 99;
    let r = ask(&name, unknown);
    assert_eq!(r.reply_code(), ReplyCode::UnknownCommand);
    assert!(
        r.message.as_str().contains("command code 99"),
        "{}",
        r.message.as_str()
    );
    let mut other_version = request(&name, Command::Pause);
    other_version.version += 1;
    let r = ask(&name, other_version);
    assert_eq!(r.reply_code(), ReplyCode::VersionMismatch);
    assert!(
        r.message.as_str().contains("request of protocol version"),
        "{}",
        r.message.as_str()
    );
    // A wrong magic is not a version question (it once read "version 1 … speaks version 1").
    let mut wrong_magic = request(&name, Command::Pause);
    wrong_magic.magic = 0xdead_beef;
    let r = ask(&name, wrong_magic);
    assert_eq!(r.reply_code(), ReplyCode::BadMagic);
    assert!(
        r.message
            .as_str()
            .contains("not an LSC request: magic 0xdeadbeef"),
        "{}",
        r.message.as_str()
    );
    let r = ask(
        &name,
        request(&name, Command::SetPublishRate)
            .with_count(4)
            .with_value(1.0),
    );
    assert_eq!(r.reply_code(), ReplyCode::InvalidValue);
    let r = ask(&name, request(&name, Command::SetEndTime).with_value(-1.0));
    assert_eq!(r.reply_code(), ReplyCode::InvalidValue);
    // A rate so low it cannot be told from off: refused with the range (one rule with the
    // checkpoint loader).
    let r = ask(
        &name,
        request(&name, Command::SetPublishRate)
            .with_count(Stream::Fields as u64)
            .with_value(1e-30),
    );
    assert_eq!(r.reply_code(), ReplyCode::InvalidValue);
    assert!(
        r.message
            .as_str()
            .contains("publish-rate fields = 1e-30 Hz: allowed 0 (off) or 1e-3 to 100 Hz"),
        "{}",
        r.message.as_str()
    );
    // -0 is 0: set and echoed without its sign.
    let r = ask(
        &name,
        request(&name, Command::SetPublishRate)
            .with_count(Stream::Fields as u64)
            .with_value(-0.0),
    );
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    assert!(r.value == 0.0 && r.value.is_sign_positive(), "{}", r.value);
    assert!(!r.message.as_str().contains("-0"), "{}", r.message.as_str());
    let r = ask(
        &name,
        request(&name, Command::SetPublishRate)
            .with_count(Stream::Fields as u64)
            .with_value(1.0),
    );
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    // The averaging window cannot open in the past (the samples were not kept) nor after the
    // end time: refused with the reason, the window as it was.
    let before = client::wait_for(&name, 10, |s| s.header.sim_time_s > 0.0);
    for (from, needle) in [
        (0.0, "the window cannot open in the past"),
        (1e6, "up to the end time (100 s)"),
    ] {
        let r = ask(
            &name,
            request(&name, Command::SetAveragingFrom).with_value(from),
        );
        assert_eq!(r.reply_code(), ReplyCode::InvalidValue, "{from}");
        assert!(
            r.message.as_str().contains(needle),
            "{}",
            r.message.as_str()
        );
    }
    let after = client::wait_for(&name, 10, |s| s.header.seq > before.header.seq);
    assert_eq!(after.averaging_from_s, 0.0);
    let before = client::status(&name).map(|s| s.header.step).unwrap_or(0);
    std::thread::sleep(Duration::from_millis(300));
    let after = client::status(&name).map(|s| s.header.step).unwrap_or(0);
    assert!(after > before, "the run goes on: step {before} → {after}");

    // Pause, step, change the wall velocity, checkpoint, resume.
    let r = ask(&name, request(&name, Command::Pause));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    let paused = client::wait_for(&name, 10, |s| s.run_state() == RunState::Paused);
    std::thread::sleep(Duration::from_millis(200));
    let still = client::wait_for(&name, 10, |s| s.run_state() == RunState::Paused);
    assert_eq!(
        paused.header.step, still.header.step,
        "paused means no steps"
    );
    let r = ask(&name, request(&name, Command::Step).with_count(10));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    client::wait_for(&name, 10, |s| {
        s.header.step == still.header.step + 10 && s.run_state() == RunState::Paused
    });
    let r = ask(
        &name,
        request(&name, Command::SetWallVelocity).with_value(0.08),
    );
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    client::wait_for(&name, 10, |s| s.target_wall_velocity_m_s == 0.08);
    let r = ask(&name, request(&name, Command::Checkpoint));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    let checkpoint = dir.join(format!("{name}.checkpoint.json"));
    assert!(checkpoint.exists(), "{}", r.message.as_str());
    let r = ask(
        &name,
        request(&name, Command::SetPublishRate)
            .with_count(Stream::Fields as u64)
            .with_value(2.0),
    );
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    let r = ask(&name, request(&name, Command::Resume));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    client::wait_for(&name, 10, |s| s.header.step > still.header.step + 10);

    // The events are kept for late subscribers.
    let kinds: Vec<String> = client::events(&name)
        .iter()
        .map(|e| e.event_kind().name().to_string())
        .collect();
    for k in [
        "started",
        "paused",
        "stepped",
        "wall_velocity",
        "checkpoint",
        "resumed",
    ] {
        assert!(kinds.iter().any(|x| x == k), "{k} missing from {kinds:?}");
    }

    let r = ask(&name, request(&name, Command::Stop));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
    assert!(client::status(&name).is_none(), "services gone after stop");

    // Everything is in the recording, read by an independent reader.
    let report = python_mcap_report(&rec);
    assert!(report["summary"].as_bool().unwrap_or(false), "{report}");
    assert!(report["error"].is_null(), "{report}");
    for topic in ["/status", "/events", "/particles", "/fields"] {
        assert!(
            report["counts"][topic].as_u64().unwrap_or(0) > 0,
            "{topic}: {report}"
        );
    }
    let events: Vec<&str> = report["events"]
        .as_array()
        .map(|a| a.iter().filter_map(|e| e[0].as_str()).collect())
        .unwrap_or_default();
    for k in [
        "started",
        "paused",
        "stepped",
        "wall_velocity",
        "checkpoint",
        "resumed",
        "stopping",
    ] {
        assert!(
            events.contains(&k),
            "{k} missing from the recording: {events:?}"
        );
    }
    let metadata = report["metadata"].to_string();
    assert!(
        metadata.contains("lsc.scene") && metadata.contains("lsc.build"),
        "{metadata}"
    );
}

#[test]
fn a_name_is_taken_once_and_two_daemons_run_side_by_side() {
    let dir = scratch("names");
    let a = unique_name("a");
    let b = unique_name("b");
    let _da = Daemon::start(&dir, &a, LONG_DEMO);
    let _db = Daemon::start(&dir, &b, LONG_DEMO);
    let mut args = vec!["run", "--name", a.as_str()];
    args.extend(LONG_DEMO);
    let o = lscd(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("a daemon named \"{a}\" is already running")),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("(pid "), "{}", stderr(&o));
    let sa = client::wait_for(&a, 10, |s| s.header.step > 0);
    let sb = client::wait_for(&b, 10, |s| s.header.step > 0);
    assert_ne!(sa.pid, sb.pid);
    let o = lscd(&["run", "--name", "bad/name", "--until", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--name: daemon name = \"bad/name\""),
        "{}",
        stderr(&o)
    );
}

#[test]
fn sigterm_closes_the_recording_and_writes_a_checkpoint() {
    let (dir, name, rec, mut d) = recording_demo("sigterm", &[]);
    client::wait_for(&name, 30, |s| s.header.step > 100);
    d.signal("TERM");
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
    assert!(dir.join(format!("{name}.checkpoint.json")).exists());
    let report = python_mcap_report(&rec);
    assert!(report["summary"].as_bool().unwrap_or(false), "{report}");
    let events = report["events"].to_string();
    assert!(events.contains("SIGTERM received"), "{events}");
    // A recording is never overwritten.
    let rec_s = rec.to_string_lossy().into_owned();
    let mut again = vec!["run", "--name", name.as_str(), "--record", rec_s.as_str()];
    again.extend(LONG_DEMO);
    let o = lscd(&again);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("the file exists"), "{}", stderr(&o));
}

#[test]
fn after_sigkill_the_recording_reads_and_the_name_is_free_again() {
    let (dir, name, rec, mut d) = recording_demo("sigkill", &["--flush-every", "0.5"]);
    client::wait_for(&name, 30, |s| s.header.step > 0);
    std::thread::sleep(Duration::from_secs(3));
    let last_seen = client::status(&name).map(|s| s.header.step).unwrap_or(0);
    d.signal("KILL");
    d.wait(10);
    let report = python_mcap_report(&rec);
    assert!(
        !report["summary"].as_bool().unwrap_or(true),
        "no summary after SIGKILL"
    );
    let statuses = report["counts"]["/status"].as_u64().unwrap_or(0);
    // 10 status frames per second, flushed every 0.5 s: at most about a second is lost.
    assert!(statuses >= 8, "{report}");
    let last_recorded = report["last_status_step"].as_u64().unwrap_or(0);
    assert!(
        last_recorded > 0 && last_recorded <= last_seen + 100_000,
        "{report}"
    );
    // A new daemon of that name starts (stale resources are cleaned).
    let _again = Daemon::start(&dir, &name, LONG_DEMO);
    client::wait_for(&name, 30, |s| s.header.step > 0);
}

/// Not a test: the client process `clients_that_attach_detach_or_die_do_not_disturb_the_run`
/// starts (this test binary re-run with LSC_TEST_ATTACH set) and SIGKILLs.
#[test]
#[ignore = "helper process of another test"]
fn attached_client_process() {
    if let (Ok(name), Ok(node)) = (
        std::env::var("LSC_TEST_ATTACH"),
        std::env::var("LSC_TEST_NODE"),
    ) {
        client::attach_and_hold(&name, &node);
    }
}

#[test]
fn clients_that_attach_detach_or_die_do_not_disturb_the_run() {
    let dir = scratch("clients");
    let name = unique_name("clients");
    let _d = Daemon::start(&dir, &name, LONG_DEMO);
    // 20 attach/detach cycles.
    for _ in 0..20 {
        assert!(client::status(&name).is_some());
        let r = ask(&name, request(&name, Command::Resume));
        assert_eq!(r.reply_code(), ReplyCode::Ok);
    }
    // A client process SIGKILLed while attached.
    let node = format!("{name}-client");
    let mut child = std::process::Command::new(std::env::current_exe().expect("test exe"))
        .args([
            "--exact",
            "attached_client_process",
            "--ignored",
            "--nocapture",
        ])
        .env("LSC_TEST_ATTACH", &name)
        .env("LSC_TEST_NODE", &node)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("client process");
    let mut out = std::io::BufReader::new(child.stdout.take().expect("stdout"));
    let mut line = String::new();
    while !line.contains("attached") {
        line.clear();
        let n = std::io::BufRead::read_line(&mut out, &mut line).expect("client output");
        assert!(n > 0, "the client process ended before attaching");
    }
    assert_eq!(client::nodes_named(&node), 1);
    let _ = child.kill();
    let _ = child.wait();
    // The daemon goes on and cleans up after the dead client (it looks every 2 s).
    let s0 = client::wait_for(&name, 10, |s| s.header.step > 0);
    client::wait_for(&name, 10, |s| s.header.step > s0.header.step);
    let r = ask(&name, request(&name, Command::Pause));
    assert_eq!(r.reply_code(), ReplyCode::Ok);
    let deadline = std::time::Instant::now() + Duration::from_secs(15);
    while client::nodes_named(&node) > 0 {
        assert!(
            std::time::Instant::now() < deadline,
            "the dead client's node was not cleaned up"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The reproduction: `set wall-velocity 10` on a settled bed trips the guard. While
/// halted the wall velocity, end time and pause are taken; a checkpoint goes to a side file and
/// the last good one stays; `rewind` goes back to it with the new settings, and the run goes on
/// (and ends with status 0: nothing tripped is pending).
#[test]
fn a_guard_trip_from_the_wall_velocity_is_undone_by_rewind() {
    let dir = scratch("rewind");
    let name = unique_name("rewind");
    let scene = early_walls_demo(&dir, "[time]\n", "[time]\n");
    let mut d = Daemon::start(
        &dir,
        &name,
        &["--scene", &scene, "--until", "100", "--threads", "1"],
    );
    // A bed on the floor, walls moving.
    client::wait_for(&name, 120, |s| {
        s.contacts > 1000 && s.wall_velocity_m_s > 0.0
    });
    let r = ask(&name, request(&name, Command::Checkpoint));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    let good_step = r.value as u64;
    let ck = dir.join(format!("{name}.checkpoint.json"));
    let good = std::fs::read(&ck).expect("the good checkpoint");
    let r = ask(
        &name,
        request(&name, Command::SetWallVelocity).with_value(10.0),
    );
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    client::wait_for(&name, 60, |s| s.run_state() == RunState::Halted);
    for q in [
        request(&name, Command::SetWallVelocity).with_value(0.1),
        request(&name, Command::SetEndTime).with_value(50.0),
        request(&name, Command::Pause),
    ] {
        let r = ask(&name, q);
        assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
        assert_eq!(r.state, RunState::Halted.code());
    }
    // The tripped state goes to the side file; the good checkpoint is untouched.
    let r = ask(&name, request(&name, Command::Checkpoint));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    let tripped = dir.join(format!("{name}.tripped.checkpoint.json"));
    assert!(
        r.message.as_str().contains("tripped") && tripped.exists(),
        "{}",
        r.message.as_str()
    );
    assert!(
        std::fs::read(&ck).expect("checkpoint") == good,
        "the good checkpoint is kept"
    );
    let r = ask(&name, request(&name, Command::Rewind));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    assert_eq!(r.value as u64, good_step);
    assert_eq!(
        r.state,
        RunState::Paused.code(),
        "paused while halted: paused after"
    );
    let s = client::wait_for(&name, 10, |s| s.run_state() == RunState::Paused);
    assert_eq!(s.header.step, good_step);
    assert_eq!((s.wall_velocity_m_s, s.end_time_s), (0.1, 50.0));
    let r = ask(&name, request(&name, Command::Resume));
    assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
    let s = client::wait_for(&name, 60, |s| {
        s.header.step > good_step + 300 || s.run_state() == RunState::Halted
    });
    assert_eq!(s.run_state(), RunState::Running, "no trip at 0.1 m/s");
    let r = ask(&name, request(&name, Command::Stop));
    assert_eq!(r.reply_code(), ReplyCode::Ok);
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
}

/// A rewound run continues bit for bit: 500 steps straight, and 200 steps, a checkpoint, 300
/// steps, rewind, 300 steps, end in the same state.
#[test]
fn a_rewound_run_continues_bit_for_bit() {
    let dir = scratch("rewind-bits");
    let final_state = |tag: &str, steps: &[(Command, u64)]| -> serde_json::Value {
        let name = unique_name(tag);
        let out = dir.join(format!("{tag}.json"));
        let out_s = out.to_string_lossy().into_owned();
        let mut args = LONG_DEMO.to_vec();
        args.extend(["--paused", "--final-state", &out_s]);
        let mut d = Daemon::start(&dir, &name, &args);
        for &(command, count) in steps {
            let r = ask(&name, request(&name, command).with_count(count));
            assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
            if command == Command::Step {
                let target = r.header.step + count;
                client::wait_for(&name, 60, |s| {
                    s.header.step == target && s.run_state() == RunState::Paused
                });
            }
        }
        let r = ask(&name, request(&name, Command::Stop));
        assert_eq!(r.reply_code(), ReplyCode::Ok);
        assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
        serde_json::from_str(&std::fs::read_to_string(&out).expect("final state")).expect("JSON")
    };
    let straight = final_state("straight", &[(Command::Step, 500)]);
    let rewound = final_state(
        "rewound",
        &[
            (Command::Step, 200),
            (Command::Checkpoint, 0),
            (Command::Step, 300),
            (Command::Rewind, 0),
            (Command::Step, 300),
        ],
    );
    assert_eq!(straight["steps"], 500);
    assert_eq!(rewound["steps"], 500);
    assert_eq!(
        straight["particles"].as_array().map(|p| p.len()),
        Some(600),
        "every grain, finite"
    );
    assert_eq!(
        straight["particles"], rewound["particles"],
        "positions, velocities, orientations bit for bit"
    );
}

/// Floods: 40 checkpoint requests in a row write one or two checkpoints (the rest are answered
/// with the one just written), and 40 refused requests log one WARN line and a summary.
#[test]
fn floods_of_checkpoint_and_refused_requests_are_coalesced() {
    let dir = scratch("flood");
    let name = unique_name("flood");
    let mut d = Daemon::start(&dir, &name, LONG_DEMO);
    let started = std::time::Instant::now();
    let mut steps = Vec::new();
    for _ in 0..40 {
        let r = ask(&name, request(&name, Command::Checkpoint));
        assert_eq!(r.reply_code(), ReplyCode::Ok, "{}", r.message.as_str());
        assert!(
            r.message.as_str().contains(".checkpoint.json"),
            "{}",
            r.message.as_str()
        );
        steps.push(r.value as u64);
    }
    let seconds = started.elapsed().as_secs();
    for _ in 0..40 {
        let r = ask(&name, request(&name, Command::Step).with_count(1));
        assert_eq!(
            r.reply_code(),
            ReplyCode::NotAllowed,
            "{}",
            r.message.as_str()
        );
    }
    let r = ask(&name, request(&name, Command::Stop));
    assert_eq!(r.reply_code(), ReplyCode::Ok);
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
    let log = d.log_text();
    let written = log.matches("checkpoint (on request)").count();
    assert!(
        written >= 1 && written as u64 <= 2 + seconds,
        "{written} checkpoints written for 40 requests in {seconds} s"
    );
    steps.dedup();
    assert_eq!(
        steps.len(),
        written,
        "each reply names the checkpoint written: {steps:?}"
    );
    assert_eq!(log.matches("request step refused").count(), 1, "{log}");
    assert!(
        log.contains("39 more requests refused in the last"),
        "{log}"
    );
}

#[test]
fn the_guard_halts_the_daemon_which_keeps_serving() {
    let dir = scratch("guard");
    let name = unique_name("guard");
    let o = lscd(&["run", "--preset", "demo", "--dump-scene"]);
    let scene = String::from_utf8_lossy(&o.stdout).replace("dt = \"auto\"", "dt = 3e-4");
    let p = lsc_tests::write_file(&dir, "unstable.toml", &scene);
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
    let halted = client::wait_for(&name, 60, |s| s.run_state() == RunState::Halted);
    let events = client::events(&name);
    assert!(
        events
            .iter()
            .any(|e| e.text.as_str().contains("forced time step")),
        "a forced dt above the limit is warned about"
    );
    let guard: Vec<String> = events
        .iter()
        .filter(|e| e.event_kind() == lsc_shared::protocol::EventKind::GuardTripped)
        .map(|e| e.text.as_str().to_string())
        .collect();
    assert_eq!(guard.len(), 1, "{guard:?}");
    assert!(
        guard[0].contains("stability guard") && guard[0].contains("halted"),
        "{guard:?}"
    );
    // It waits for the user: no steps, requests answered.
    std::thread::sleep(Duration::from_millis(300));
    let still = client::wait_for(&name, 10, |s| s.run_state() == RunState::Halted);
    assert_eq!(still.header.step, halted.header.step);
    let r = ask(&name, request(&name, Command::Step).with_count(1));
    assert_eq!(
        r.reply_code(),
        ReplyCode::NotAllowed,
        "{}",
        r.message.as_str()
    );
    // No good checkpoint was written before the trip: the checkpoint's reply does not promise
    // one to rewind to, and rewind says there is none.
    let r = ask(&name, request(&name, Command::Checkpoint));
    let text = r.message.as_str().to_string();
    assert!(!text.contains("rewind goes back to it"), "{text}");
    assert!(text.contains("no good checkpoint was written"), "{text}");
    let r = ask(&name, request(&name, Command::Rewind));
    assert_eq!(r.reply_code(), ReplyCode::Failed, "{}", r.message.as_str());
    assert!(
        r.message.as_str().contains("no good checkpoint"),
        "{}",
        r.message.as_str()
    );
    let r = ask(&name, request(&name, Command::Stop));
    assert_eq!(r.reply_code(), ReplyCode::Ok);
    assert_eq!(
        d.wait(60),
        Some(1),
        "a run stopped by the guard exits 1: {}",
        d.log_text()
    );
    let report = python_mcap_report(&rec);
    assert!(report["summary"].as_bool().unwrap_or(false), "{report}");
    assert!(
        report["events"].to_string().contains("guard_tripped"),
        "{report}"
    );
}

/// The user story with the real `lsc`: list the daemon, pause it, change the wall
/// velocity, checkpoint, stop; everything is in the recording read by an independent reader.
#[test]
fn lsc_lists_pauses_steers_checkpoints_and_stops_a_daemon() {
    let (_dir, name, rec, mut d) = recording_demo("lsc-ctl", &[]);
    let lsc = |args: &[&str]| {
        std::process::Command::new(lsc_tests::binary("lsc"))
            .args(args)
            .output()
            .expect("run lsc")
    };
    let text = |o: &std::process::Output| String::from_utf8_lossy(&o.stdout).into_owned();
    let o = lsc(&["list", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let listed: serde_json::Value = serde_json::from_slice(&o.stdout).expect("list JSON");
    let mine = listed
        .as_array()
        .and_then(|a| a.iter().find(|d| d["name"] == name.as_str()).cloned())
        .unwrap_or_else(|| panic!("{name} not listed: {listed}"));
    assert_eq!(mine["scene"], "demo", "{mine}");
    let o = lsc(&["ctl", &name, "pause"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = lsc(&["ctl", &name, "status", "--json"]);
    let status: serde_json::Value = serde_json::from_slice(&o.stdout).expect("status JSON");
    assert_eq!(status["state"], "paused", "{}", text(&o));
    let o = lsc(&["ctl", &name, "set", "wall-velocity", "0.05"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = lsc(&["ctl", &name, "set", "wall-velocity", "NaN"]);
    assert_eq!(o.status.code(), Some(2), "rejected: {}", stderr(&o));
    let o = lsc(&["ctl", &name, "step", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = lsc(&["ctl", &name, "checkpoint"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = lsc(&["ctl", &name, "rewind"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        text(&o).contains("rewound to the last good checkpoint"),
        "{}",
        text(&o)
    );
    let o = lsc(&["ctl", &format!("{name}-absent"), "status"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let o = lsc(&["ctl", &name, "stop"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());
    let report = python_mcap_report(&rec);
    assert!(report["summary"].as_bool().unwrap_or(false), "{report}");
    let events = report["events"].to_string();
    for k in [
        "\"paused\"",
        "\"wall_velocity\"",
        "\"checkpoint\"",
        "\"stopping\"",
    ] {
        assert!(events.contains(k), "{k} missing: {events}");
    }
}
