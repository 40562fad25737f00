//! End to end: the real `lsc` in a real terminal (tmux at 80×24) attached to the real `lscd`.
//! Space pauses the run, which shows on the screen and in `lsc ctl N status`; `+` raises the wall
//! velocity; `?` opens the help; `q` detaches and leaves the daemon running; a killed daemon shows
//! as disconnected and the client reconnects to a new one of the same name.
//!
//! Needs tmux (`apt-get install tmux`, which `.ci/run` does) and the binaries built (`cargo test
//! --workspace`); on a machine without tmux each test says so and skips.

use lsc_tests::{Daemon, binary, scratch, unique_name};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// Whether tmux runs here; if not, say that the calling test skips.
fn tmux_available() -> bool {
    let ok = Command::new("tmux")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("skipped: this test needs tmux (apt-get install tmux; .ci/run installs it)");
    }
    ok
}

/// A tmux server of its own (socket named after the test) running one 80×24 session.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn start(socket: &str, command: &str) -> Tmux {
        let t = Tmux {
            socket: socket.to_string(),
        };
        let o = t.run(&[
            "new-session",
            "-d",
            "-s",
            "lsc",
            "-x",
            "80",
            "-y",
            "24",
            command,
        ]);
        assert!(
            o.status.success(),
            "tmux: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        t
    }

    fn run(&self, args: &[&str]) -> Output {
        Command::new("tmux")
            .args(["-L", &self.socket, "-f", "/dev/null"])
            .args(args)
            .env("TERM", "xterm-256color")
            .output()
            .expect("run tmux")
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.run(&["capture-pane", "-p", "-t", "lsc"]).stdout).into_owned()
    }

    fn keys(&self, keys: &str) {
        self.run(&["send-keys", "-t", "lsc", keys]);
    }

    fn alive(&self) -> bool {
        self.run(&["has-session", "-t", "lsc"]).status.success()
    }

    /// Wait until the screen satisfies `pred`; panics with the screen after `seconds`.
    fn wait_for(&self, what: &str, seconds: u64, pred: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + Duration::from_secs(seconds);
        loop {
            let s = self.screen();
            if pred(&s) {
                return s;
            }
            assert!(
                Instant::now() < deadline,
                "no {what} on the screen within {seconds} s:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        self.run(&["kill-server"]);
    }
}

fn ctl_json(name: &str, args: &[&str]) -> serde_json::Value {
    let o = Command::new(binary("lsc"))
        .args(["ctl", name])
        .args(args)
        .arg("--json")
        .output()
        .expect("run lsc ctl");
    assert!(
        o.status.success(),
        "lsc ctl {name} {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("lsc ctl JSON")
}

#[test]
#[cfg_attr(
    not(has_tmux),
    ignore = "needs tmux (apt-get install tmux; .ci/run installs it)"
)]
fn space_pauses_the_daemon_from_the_terminal_client_and_q_leaves_it_running() {
    if !tmux_available() {
        return;
    }
    let dir = scratch("lsc-tui-e2e");
    let name = unique_name("tui");
    let args = ["--preset", "demo", "--linger", "--threads", "1"];
    let mut daemon = Daemon::start(&dir, &name, &args);
    let lsc = binary("lsc");
    let tmux = Tmux::start(
        &format!("lsc-e2e-{}", std::process::id()),
        &format!("{} attach {name} --fps 10", lsc.display()),
    );
    let first = tmux.wait_for("status line", 20, |s| {
        s.lines()
            .next()
            .is_some_and(|l| l.contains(&name) && (l.contains("filling") || l.contains("running")))
    });
    assert!(first.contains("space pause"), "{first}");

    // Space pauses: on the screen and for lsc ctl.
    tmux.keys("Space");
    tmux.wait_for("paused state", 10, |s| {
        s.lines().next().is_some_and(|l| l.contains("paused"))
    });
    let status = ctl_json(&name, &["status"]);
    assert_eq!(status["state"], "paused", "{status}");

    // + raises the set wall velocity by one step (5 mm/s).
    let before = status["target_wall_velocity_m_s"]
        .as_f64()
        .expect("wall velocity");
    tmux.keys("+");
    tmux.wait_for("reply", 10, |s| s.contains("set wall-velocity: ok"));
    let after = ctl_json(&name, &["status"])["target_wall_velocity_m_s"]
        .as_f64()
        .unwrap_or(f64::NAN);
    assert!(
        (after - (before + 0.005)).abs() < 1e-9,
        "{before} → {after}"
    );

    // The help, closed by any key; space again resumes.
    tmux.keys("?");
    tmux.wait_for("help", 5, |s| s.contains("any key closes"));
    tmux.keys("x");
    tmux.wait_for("help closed", 5, |s| !s.contains("any key closes"));
    tmux.keys("Space");
    tmux.wait_for("resumed state", 10, |s| {
        s.lines()
            .next()
            .is_some_and(|l| l.contains("filling") || l.contains("running"))
    });

    // A killed daemon shows as disconnected; a new one of the name is picked up.
    daemon.signal("KILL");
    daemon.wait(10);
    tmux.wait_for("DISCONNECTED", 15, |s| s.contains("DISCONNECTED"));
    let _again = Daemon::start(&dir, &name, &args);
    tmux.wait_for("reconnection", 30, |s| {
        s.lines().next().is_some_and(|l| {
            !l.contains("DISCONNECTED") && (l.contains("filling") || l.contains("running"))
        })
    });

    // q detaches: the client exits, the daemon keeps running.
    tmux.keys("q");
    let deadline = Instant::now() + Duration::from_secs(5);
    while tmux.alive() {
        assert!(
            Instant::now() < deadline,
            "lsc did not quit:\n{}",
            tmux.screen()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = ctl_json(&name, &["status"]);
    assert!(
        status["state"] == "filling" || status["state"] == "running",
        "{status}"
    );
}

#[test]
#[cfg_attr(
    not(has_tmux),
    ignore = "needs tmux (apt-get install tmux; .ci/run installs it)"
)]
fn a_recording_of_the_real_daemon_replays_with_the_same_views() {
    if !tmux_available() {
        return;
    }
    let dir = scratch("lsc-tui-replay");
    let name = unique_name("rec");
    let recording = dir.join("run.mcap");
    let rec = recording.to_string_lossy().into_owned();
    // Past the settling (t ≈ 0.34 s) so that field averages are recorded, then the run ends.
    let mut daemon = Daemon::start(
        &dir,
        &name,
        &[
            "--preset",
            "demo",
            "--until",
            "0.4",
            "--threads",
            "1",
            "--record",
            &rec,
        ],
    );
    assert_eq!(daemon.wait(300), Some(0), "{}", daemon.log_text());
    let lsc = binary("lsc");
    let tmux = Tmux::start(
        &format!("lsc-e2e-replay-{}", std::process::id()),
        &format!("{} replay {rec} --speed 16", lsc.display()),
    );
    let screen = tmux.wait_for("replay status line", 20, |s| {
        s.lines()
            .next()
            .is_some_and(|l| l.contains("replay") && l.contains(&name))
    });
    assert!(screen.contains("space play"), "{screen}");
    // At the end: the last state, the field averages and the timeline.
    tmux.keys("End");
    let screen = tmux.wait_for("end of the recording", 10, |s| {
        s.contains("φ packing fraction") && s.contains('⏸') && s.contains('●')
    });
    // The last events of the run (the walls' start, or the step chosen for the shear just after).
    // (Events wrap: the walls' start may show only as its second line.)
    assert!(
        screen.contains("filling settled")
            || screen.contains("started at ∓")
            || screen.contains("time step for the shear phase"),
        "no event of the run:\n{screen}"
    );
    // Back to the start: no fields yet, the first status.
    tmux.keys("Home");
    tmux.wait_for("start of the recording", 10, |s| {
        s.contains("no field averages yet")
    });
    tmux.keys("q");
}

/// Stops daemon `0` (started by `lsc demo`, not a child of the test) when dropped.
struct StopOnDrop(String);

impl Drop for StopOnDrop {
    fn drop(&mut self) {
        let _ = Command::new(binary("lsc"))
            .args(["ctl", &self.0, "stop"])
            .output();
    }
}

#[test]
#[cfg_attr(
    not(has_tmux),
    ignore = "needs tmux (apt-get install tmux; .ci/run installs it)"
)]
fn lsc_demo_starts_the_daemon_in_the_background_and_attaches() {
    if !tmux_available() {
        return;
    }
    let dir = scratch("lsc-tui-demo");
    let name = unique_name("demo");
    let _stop = StopOnDrop(name.clone());
    let lsc = binary("lsc");
    let tmux = Tmux::start(
        &format!("lsc-e2e-demo-{}", std::process::id()),
        &format!(
            "XDG_STATE_HOME={} {} demo --name {name}",
            dir.display(),
            lsc.display()
        ),
    );
    let screen = tmux.wait_for("attached demo", 60, |s| {
        s.lines()
            .next()
            .is_some_and(|l| l.contains(&name) && (l.contains("filling") || l.contains("running")))
    });
    assert!(screen.contains("connected to daemon"), "{screen}");
    // The start-up line wraps over more than the event pane's lines: L shows the whole log.
    tmux.keys("L");
    let screen = tmux.wait_for("the whole event log", 10, |s| {
        s.contains("started lscd (pid")
    });
    // Its log and recording are where it said, under $XDG_STATE_HOME/lsc.
    let files: Vec<String> = std::fs::read_dir(dir.join("lsc"))
        .expect("state dir")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect();
    let named = |ext: &str| {
        files
            .iter()
            .find(|f| f.starts_with(&name) && f.ends_with(ext))
            .cloned()
    };
    let log = named(".log").unwrap_or_else(|| panic!("no log in {files:?}"));
    let recording = named(".mcap").unwrap_or_else(|| panic!("no recording in {files:?}"));
    assert!(log.ends_with(".log"), "{log}");
    // The overlay names the log under the state directory in full.
    assert!(
        screen.contains(&format!("log: {}/lsc/{log}", dir.display())),
        "{screen}"
    );
    // Any key closes the log; q detaches; the daemon runs on.
    tmux.keys("Escape");
    tmux.wait_for("the log closed", 10, |s| !s.contains("started lscd (pid"));
    tmux.keys("q");
    let deadline = Instant::now() + Duration::from_secs(5);
    while tmux.alive() {
        assert!(
            Instant::now() < deadline,
            "lsc did not quit:\n{}",
            tmux.screen()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = ctl_json(&name, &["status"]);
    assert_eq!(status["daemon"], name.as_str(), "{status}");
    assert_eq!(status["recording"], 1, "{status}");
    // Stopped, it closes the recording, which replays.
    ctl_json(&name, &["stop"]);
    let path = dir.join("lsc").join(&recording);
    let deadline = Instant::now() + Duration::from_secs(30);
    let replay = loop {
        if let Ok(r) = lsc_tui::source::Recording::open(&path)
            && r.problems.is_empty()
        {
            break r;
        }
        assert!(Instant::now() < deadline, "{} not closed", path.display());
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(replay.counts()[0] > 0, "{:?}", replay.counts());
}
