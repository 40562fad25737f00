//! The live client against a fake daemon serving the real services: `lsc list` / `lsc ctl`
//! (exit statuses and output), and the live source (frames, control replies, losing the daemon
//! and finding it again).

mod common;

use common::{FakeDaemon, unique_name};
use lsc_shared::protocol::{Command, ControlRequest, ReplyCode, RunState};
use lsc_tui::bus_client::Client;
use lsc_tui::source::{LiveSource, Source, SourceCommand, Update};
use std::process::Command as Process;
use std::time::{Duration, Instant};

fn lsc(args: &[&str]) -> (i32, String, String) {
    let out = Process::new(env!("CARGO_BIN_EXE_lsc"))
        .args(args)
        .output()
        .expect("run lsc");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn ctl_talks_to_a_daemon_and_exits_with_the_documented_statuses() {
    let name = unique_name("ctl");
    let daemon = FakeDaemon::start(&name);

    let (code, out, err) = lsc(&["ctl", &name, "status"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("state       running"), "{out}");
    assert!(out.contains(&format!("daemon      {name}")), "{out}");

    let (code, out, err) = lsc(&["list", "--json"]);
    assert_eq!(code, 0, "{err}");
    let list: serde_json::Value = serde_json::from_str(&out).expect("list JSON");
    let me = list
        .as_array()
        .and_then(|a| a.iter().find(|d| d["name"] == name.as_str()))
        .unwrap_or_else(|| panic!("{name} not in {out}"));
    assert_eq!(me["state"], "running");
    assert_eq!(me["scene"], "demo");

    let (code, out, err) = lsc(&["ctl", &name, "pause"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("ok: paused"), "{out}");
    let (code, out, _) = lsc(&["ctl", &name, "status", "--json"]);
    assert_eq!(code, 0);
    let status: serde_json::Value = serde_json::from_str(&out).expect("status JSON");
    assert_eq!(status["state"], "paused", "{out}");

    let (code, out, err) = lsc(&["ctl", &name, "set", "wall-velocity", "-0.02", "--json"]);
    assert_eq!(code, 0, "{err}");
    let reply: serde_json::Value = serde_json::from_str(&out).expect("reply JSON");
    assert_eq!(
        (reply["code"].as_str(), reply["value"].as_f64()),
        (Some("ok"), Some(-0.02))
    );

    // Refused by the daemon: exit 2 with its reason.
    lsc(&["ctl", &name, "resume"]);
    let (code, _, err) = lsc(&["ctl", &name, "step", "10"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("not allowed") && err.contains("only while paused"),
        "{err}"
    );

    // Bad input: exit 2 naming the argument, the value and what is allowed; nothing sent.
    let before = daemon.requests.lock().map(|r| r.len()).unwrap_or(0);
    let (code, _, err) = lsc(&["ctl", &name, "set", "wall-velocity", "fast"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("wall-velocity = \"fast\"") && err.contains("m/s"),
        "{err}"
    );
    let (code, _, err) = lsc(&["ctl", &name, "set", "publish-rate", "fields", "500"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("publish-rate fields = 500") && err.contains("100 Hz"),
        "{err}"
    );
    let (code, _, err) = lsc(&["ctl", &name, "step", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("step count"), "{err}");
    assert_eq!(daemon.requests.lock().map(|r| r.len()).unwrap_or(0), before);

    // No such daemon: exit 3.
    let (code, _, err) = lsc(&["ctl", &format!("{name}-nobody"), "pause"]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("no daemon named"), "{err}");
    let (code, _, err) = lsc(&["ctl", "bad/name", "pause"]);
    assert_eq!(code, 2, "{err}");
    daemon.stop();
    let (code, _, err) = lsc(&["ctl", &name, "status"]);
    assert_eq!(code, 3, "{err}");
}

fn poll_until(
    source: &mut LiveSource,
    within: Duration,
    mut done: impl FnMut(&Update) -> bool,
) -> Vec<Update> {
    let start = Instant::now();
    let mut seen = Vec::new();
    while start.elapsed() < within {
        let batch = source.poll(Duration::from_millis(20));
        let stop = batch.iter().any(&mut done);
        seen.extend(batch);
        if stop {
            return seen;
        }
    }
    let kinds: Vec<String> = seen
        .iter()
        .map(|u| format!("{u:?}").chars().take(40).collect())
        .collect();
    panic!(
        "not seen within {within:?}; got {} updates: {kinds:?}",
        seen.len()
    );
}

#[test]
fn live_source_follows_the_daemon_away_and_back() {
    let name = unique_name("live");
    let daemon = FakeDaemon::start(&name);
    let mut source = LiveSource::new(&name).expect("source");
    let mut seen = poll_until(&mut source, Duration::from_secs(5), |u| {
        matches!(u, Update::Fields(_))
    });
    assert!(
        seen.iter()
            .any(|u| matches!(u, Update::Link { up: true, .. }))
    );
    assert!(
        seen.iter()
            .any(|u| matches!(u, Update::Status(s) if s.run_state() == RunState::Running))
    );
    if !seen.iter().any(|u| matches!(u, Update::Event(_))) {
        seen = poll_until(&mut source, Duration::from_secs(5), |u| {
            matches!(u, Update::Event(_))
        });
    }
    assert!(
        seen.iter()
            .any(|u| matches!(u, Update::Event(e) if e.text.as_str().contains("started")))
    );

    let replies = source.command(SourceCommand::Control(ControlRequest::new(
        9,
        Command::Pause,
    )));
    match &replies[..] {
        [Update::Reply { outcome: Ok(r), .. }] => {
            assert_eq!(
                (r.reply_code(), r.message.as_str()),
                (ReplyCode::Ok, "paused")
            );
        }
        other => panic!("{other:?}"),
    }
    poll_until(
        &mut source,
        Duration::from_secs(5),
        |u| matches!(u, Update::Status(s) if s.run_state() == RunState::Paused),
    );

    daemon.stop();
    poll_until(&mut source, Duration::from_secs(5), |u| {
        matches!(u, Update::Link { up: false, .. })
    });
    let replies = source.command(SourceCommand::Control(ControlRequest::new(
        10,
        Command::Resume,
    )));
    assert!(
        matches!(&replies[..], [Update::Reply { outcome: Err(e), .. }] if e.contains("not connected"))
    );

    let _again = FakeDaemon::start(&name);
    poll_until(&mut source, Duration::from_secs(8), |u| {
        matches!(u, Update::Link { up: true, .. })
    });
    poll_until(&mut source, Duration::from_secs(5), |u| {
        matches!(u, Update::Status(_))
    });
}

#[test]
fn a_missing_daemon_is_reported_with_the_running_ones() {
    let client = Client::new().expect("client");
    let e = client
        .status(&unique_name("absent"), Duration::from_millis(200))
        .expect_err("absent");
    assert_eq!(e.exit, 3);
    assert!(e.message.contains("no daemon named"), "{e}");
}

#[test]
fn without_a_name_and_several_daemons_lsc_asks_for_one() {
    let (a, b) = (unique_name("one"), unique_name("two"));
    let _one = FakeDaemon::start(&a);
    let _two = FakeDaemon::start(&b);
    // Standard input is not a terminal here: no prompt, a clear refusal naming the daemons.
    let out = Process::new(env!("CARGO_BIN_EXE_lsc"))
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run lsc");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&a) && err.contains(&b) && err.contains("lsc attach NAME"),
        "{err}"
    );
}

#[test]
fn a_refusal_under_json_is_json_on_stdout_with_the_reason_on_stderr() {
    let name = unique_name("json");
    let _daemon = FakeDaemon::start(&name);
    let (code, out, err) = lsc(&["ctl", &name, "step", "3", "--json"]);
    assert_eq!(code, 2, "{err}");
    let reply: serde_json::Value =
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert_eq!(reply["code"], "not_allowed", "{out}");
    assert!(
        reply["message"]
            .as_str()
            .is_some_and(|m| m.contains("only while paused")),
        "{out}"
    );
    assert!(err.contains("refused `step`"), "{err}");
}
