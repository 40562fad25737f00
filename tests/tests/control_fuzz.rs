//! The control request decoder under fuzzing: a running daemon is sent raw
//! `ControlRequest` payloads — any magic, version, command code, value and count, with the
//! extreme values that once crashed it (`set publish-rate fields 1e-30` panicked the simulation
//! thread) — and must answer every one, keep running and, when stopped, write its checkpoint
//! and a complete recording.
//!
//! The requests come from a seeded generator (`LSC_FUZZ_SEED`, default 0; `LSC_FUZZ_REQUESTS`,
//! default 400), so a failure names the request that caused it and replays exactly.

use lsc_engine::scene::Rng;
use lsc_shared::protocol::{Command, ControlRequest, PROTOCOL_VERSION, RunState};
use lsc_tests::{Daemon, client, lscd, python_mcap_report, scratch, unique_name, write_file};

/// Values of `value` that have broken range checks: non-finite, subnormal, huge, negative zero,
/// just outside and inside the limits.
const VALUES: &[f64] = &[
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1e-30,
    1e-19,
    1e-3,
    0.5,
    1.0,
    10.0,
    10.000001,
    100.0,
    100.5,
    1e6,
    1e300,
    -1.0,
    -1e300,
];

/// Counts that have broken them: zero, one, the stream ids, the step limit and beyond, maxima.
const COUNTS: &[u64] = &[
    0,
    1,
    2,
    3,
    4,
    9_999_999,
    10_000_001,
    u32::MAX as u64,
    u64::MAX,
];

fn env_or(key: &str, default: u64) -> u64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One random request; `stop` (code 10) is left out: it would end the test's daemon.
fn random_request(rng: &mut Rng, id: u64) -> ControlRequest {
    let pick = |rng: &mut Rng, n: usize| (rng.next_u64() % n as u64) as usize;
    let mut command = pick(rng, 16) as u32;
    if command == Command::Stop as u32 {
        command = Command::Pause as u32;
    }
    let mut q = ControlRequest::new(id, Command::Pause);
    q.command = command;
    q.value = if pick(rng, 8) == 0 {
        f64::from_bits(rng.next_u64())
    } else {
        VALUES[pick(rng, VALUES.len())]
    };
    q.count = if pick(rng, 8) == 0 {
        rng.next_u64()
    } else {
        COUNTS[pick(rng, COUNTS.len())]
    };
    match pick(rng, 20) {
        0 => q.magic = rng.next_u64() as u32,
        1 => q.version = PROTOCOL_VERSION + 1 + pick(rng, 3) as u32,
        2 => q.reserved = rng.next_u64() as u32,
        _ => {}
    }
    q
}

#[test]
fn random_control_requests_are_all_answered_and_the_daemon_keeps_running() {
    let dir = scratch("control-fuzz");
    let name = unique_name("fuzz");
    // A small shear cell (40 rods), so wall velocity, averaging and the rates all mean something.
    let demo = String::from_utf8(lscd(&["run", "--dump-scene"]).stdout).unwrap();
    let scene = write_file(
        &dir,
        "cell.toml",
        &demo.replace("count = 600", "count = 40"),
    );
    let rec = dir.join("fuzz.mcap");
    let checkpoint = dir.join("fuzz.checkpoint.json");
    let mut d = Daemon::start(
        &dir,
        &name,
        &[
            "--scene",
            &scene,
            "--until",
            "1000",
            "--threads",
            "1",
            "--linger",
            "--record",
            rec.to_str().unwrap(),
            "--checkpoint",
            checkpoint.to_str().unwrap(),
        ],
    );
    let mut rng = Rng::new(env_or("LSC_FUZZ_SEED", 0));
    let requests = env_or("LSC_FUZZ_REQUESTS", 400);
    for id in 1..=requests {
        let q = random_request(&mut rng, id);
        let reply = client::request(&name, q);
        assert!(
            reply.is_some(),
            "request {id} {q:?} got no reply; daemon exited: {:?}\n{}",
            d.child.try_wait(),
            d.log_text()
        );
        let reply = reply.unwrap();
        assert_eq!(reply.header.seq, id, "reply to another request");
        // Values are echoed in short (1e300 was echoed as 301 digits).
        let message = reply.message.as_str();
        let longest_number = message
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest_number < 24, "request {id} {q:?}: {message}");
        // Every 25 requests: a daemon that died between two requests shows here.
        if id % 25 == 0 {
            assert!(
                matches!(d.child.try_wait(), Ok(None)),
                "daemon exited after request {id} {q:?}:\n{}",
                d.log_text()
            );
            let status = client::status(&name);
            assert!(status.is_some(), "no status after request {id} {q:?}");
        }
    }
    let status = client::status(&name).expect("the daemon still publishes its status");
    assert_ne!(status.run_state(), RunState::Stopping);
    let reply = client::request(&name, ControlRequest::new(0, Command::Stop)).expect("stop");
    assert_eq!(reply.header.seq, 0);
    let code = d.wait(120);
    let log = d.log_text();
    assert!(!log.contains("panicked"), "{log}");
    assert!(matches!(code, Some(0 | 1)), "exit {code:?}: {log}");
    let ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&checkpoint).expect("a checkpoint"))
            .expect("the checkpoint is JSON");
    assert_eq!(ck["kind"], "lsc checkpoint");
    let report = python_mcap_report(&rec);
    assert_eq!(report["error"], serde_json::Value::Null, "{report}");
    assert_eq!(
        report["summary"], true,
        "the recording is complete: {report}"
    );
}
