//! The client over a long run: each defect found watching a 19-hour run over SSH,
//! drawn at 80×24 (and 160×48) into ratatui's TestBackend from synthetic frames, with the new
//! views (history sparklines, process line, wrapped events, the scrolled log) in snapshots.

mod common;

use common::{check_snapshot, draw};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use lsc_shared::fields::FieldsFrame;
use lsc_shared::protocol::{ControlReply, EventKind, ReplyCode, RunState, Text};
use lsc_tui::app::{App, SourceKind};
use lsc_tui::input::{Mode, action_for};
use lsc_tui::palette::Palette;
use lsc_tui::source::{SourceCommand, Update};
use lsc_tui::synthetic;

const SIZES: [(u16, u16); 2] = [(80, 24), (160, 48)];

fn key(app: &mut App, code: KeyCode) -> Vec<SourceCommand> {
    match action_for(KeyEvent::new(code, KeyModifiers::NONE), app.mode) {
        Some(a) => app.update(a),
        None => Vec::new(),
    }
}

/// A client attached to the synthetic daemon at simulated time `t`, with the statuses from
/// the start (the history) and the events up to `t`.
fn live(t: f64) -> App {
    let mut app = App::new(
        SourceKind::Live {
            daemon: "demo".into(),
        },
        Palette::Indexed,
    );
    app.apply(Update::Link {
        up: true,
        reason: "connected to daemon demo".into(),
    });
    for i in 0..=(t * 10.0) as u64 {
        app.apply(Update::Status(Box::new(synthetic::status(
            i as f64 / 10.0,
            i + 1,
        ))));
    }
    app.apply(Update::Fields(Box::new(synthetic::fields(t, 1, 24, 12))));
    for e in synthetic::events()
        .into_iter()
        .filter(|e| e.header.sim_time_s <= t)
    {
        app.apply(Update::Event(e));
    }
    app.now_unix_s = synthetic::STARTED_UNIX_S + 300.0;
    app
}

#[test]
fn events_wrap_in_the_pane_and_the_whole_log_scrolls_with_full_paths() {
    for (w, h) in SIZES {
        let app = live(6.0);
        let text = draw(&app, w, h);
        // The checkpoint event's path is not cut at the pane's width.
        let joined: String = text.split_whitespace().collect();
        assert!(
            joined.contains(&synthetic::CHECKPOINT_PATH.replace(' ', "")),
            "path cut at {w}×{h}:\n{text}"
        );
        assert!(text.lines().all(|l| l.chars().count() <= usize::from(w)));
    }
    let mut app = live(6.0);
    for i in 0..40 {
        app.note(f64::NAN, format!("note {i}"), false);
    }
    key(&mut app, KeyCode::Char('L'));
    assert_eq!(app.mode, Mode::Log);
    let text = draw(&app, 80, 24);
    check_snapshot("log-80x24", &text);
    // Over the whole screen: one frame, no doubled corners, nothing beyond it.
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("┌ event log"), "{text}");
    assert!(
        lines[23].starts_with('└') && lines[23].ends_with('┘'),
        "{text}"
    );
    assert!(!text.contains("┌┌") && !text.contains("┐┐"), "{text}");
    for (i, l) in lines.iter().enumerate().take(23).skip(1) {
        assert!(
            l.starts_with('│') && l.chars().count() == 80 && l.ends_with('│'),
            "row {i}: {l:?}"
        );
    }
    // The files in full at the top.
    for path in [
        synthetic::LOG_PATH,
        synthetic::RECORDING_PATH,
        synthetic::CHECKPOINT_PATH,
    ] {
        assert!(text.contains(path), "{path} missing:\n{text}");
    }
    assert!(
        text.contains("note 39") && !text.contains("note 20 "),
        "{text}"
    );
    // PgUp scrolls back to older lines, End returns.
    key(&mut app, KeyCode::PageUp);
    let text = draw(&app, 80, 24);
    assert!(
        !text.contains("note 39") && text.contains("note 29"),
        "{text}"
    );
    assert!(text.contains("10 rows up"), "{text}");
    key(&mut app, KeyCode::End);
    assert!(draw(&app, 80, 24).contains("note 39"));
    key(&mut app, KeyCode::Char('x'));
    assert_eq!(app.mode, Mode::Normal);
}

#[test]
fn the_profile_height_starts_inside_the_bed_and_follows_it() {
    let app = live(6.0);
    key(&mut live(6.0), KeyCode::Char('v'));
    let mut app = app;
    key(&mut app, KeyCode::Char('v'));
    let text = draw(&app, 80, 24);
    // The synthetic bed is 30 mm deep (26 mm over the band): half of it, not above it.
    let title = text
        .lines()
        .find(|l| l.contains("φ(y) at z ="))
        .unwrap_or_else(|| panic!("{text}"));
    let z: f64 = title
        .split("z = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{title}"));
    assert!((12.0..=17.0).contains(&z), "{z} mm: {title}");
    assert!(!text.contains("no values yet"), "{text}");
    // A deeper bed moves it up.
    let mut deeper = synthetic::fields(6.0, 2, 24, 12);
    let layout = deeper.layout();
    let h = lsc_shared::fields::index_of("surface_height").expect("entry");
    let (values, _) = layout.entry(h);
    let mut data = deeper.data.clone();
    for i in values {
        data[i] *= 1.3;
    }
    deeper = FieldsFrame::new(deeper.header, data).expect("frame");
    let before = app.profile_row();
    app.apply(Update::Fields(Box::new(deeper)));
    assert!(app.profile_row() > before, "{} {before}", app.profile_row());
    // ↑ moves it one cell from there.
    let auto = app.profile_row();
    key(&mut app, KeyCode::Up);
    assert_eq!(app.profile_row(), auto + 1);
}

/// The synthetic fields with a dilute surface row (φ = 0.05) of huge inertial numbers, as the
/// issue saw (I up to 5.6e18).
fn with_dilute_surface() -> FieldsFrame {
    let f = synthetic::fields(6.0, 2, 24, 12);
    let layout = f.layout();
    let (phi, _) = layout.entry(lsc_shared::fields::index_of("packing_fraction").expect("φ"));
    let (inertial, _) = layout.entry(lsc_shared::fields::index_of("inertial_number").expect("I"));
    let mut data = f.data.clone();
    let phi: Vec<usize> = phi.collect();
    let inertial: Vec<usize> = inertial.collect();
    // The top filled row of each column: the last cell with a value.
    for iy in 0..layout.ny {
        let top = (0..layout.nz)
            .rev()
            .find(|iz| data[phi[iz * layout.ny + iy]].is_finite())
            .expect("a filled cell");
        data[phi[top * layout.ny + iy]] = 0.05;
        data[inertial[top * layout.ny + iy]] = 5.6e18;
    }
    FieldsFrame::new(f.header, data).expect("frame")
}

#[test]
fn heat_map_scales_show_the_bulk_and_b_shows_every_cell() {
    let mut app = live(6.0);
    app.apply(Update::Fields(Box::new(with_dilute_surface())));
    // I is the 12th heat-map field: f from the first.
    for _ in 0..11 {
        key(&mut app, KeyCode::Char('f'));
    }
    let text = draw(&app, 80, 24);
    let scale = text.lines().nth(1).unwrap_or("");
    assert!(scale.contains("I inertial number"), "{text}");
    assert!(
        scale.contains("φ≥0.3 0.010") && !scale.contains("e18"),
        "{scale}"
    );
    key(&mut app, KeyCode::Char('b'));
    let text = draw(&app, 80, 24);
    let scale = text.lines().nth(1).unwrap_or("");
    assert!(
        scale.contains("all ") && scale.contains("5.60e18"),
        "{scale}"
    );
}

#[test]
fn the_header_keeps_its_shape_and_steps_per_second_at_80_columns() {
    let header = |sps: f64, eta: f64| {
        let mut app = live(6.0);
        let mut s = synthetic::status(6.0, 99);
        s.steps_per_second = sps;
        s.eta_s = eta;
        app.apply(Update::Status(Box::new(s)));
        draw(&app, 80, 24).lines().next().unwrap_or("").to_string()
    };
    let a = header(950.0, 5.0);
    let b = header(12_345.0, 6720.0);
    for h in [&a, &b] {
        assert!(h.contains("st/s") && h.contains("ETA"), "{h}");
    }
    // The pieces after the rate stay where they were.
    let at = |h: &str, what: &str| h.find(what).unwrap_or(usize::MAX);
    assert_eq!(at(&a, "ETA"), at(&b, "ETA"), "\n{a}\n{b}");
    assert_eq!(at(&a, " → "), at(&b, " → "), "\n{a}\n{b}");
    assert_eq!(a.chars().count(), b.chars().count(), "\n{a}\n{b}");
}

#[test]
fn the_editor_checks_as_typed_with_the_daemon_s_words() {
    for (w, h) in SIZES {
        let mut app = live(6.0);
        key(&mut app, KeyCode::Char('e'));
        for _ in 0..8 {
            key(&mut app, KeyCode::Backspace);
        }
        for c in "10abc".chars() {
            key(&mut app, KeyCode::Char(c));
        }
        // Marked before Enter.
        let text = draw(&app, w, h);
        check_snapshot(&format!("editor-typing-{w}x{h}"), &text);
        assert!(
            text.contains("10abc▏ ✗") && text.contains("wall-velocity = \"10abc\": not a number"),
            "{text}"
        );
    }
    let mut app = live(6.0);
    key(&mut app, KeyCode::Char('e'));
    key(&mut app, KeyCode::Down);
    // End time: after now (6 s) and at most 1e6 s, as the daemon says it.
    let text = draw(&app, 80, 24);
    assert!(
        text.contains("allowed: a time after now (6 s) and at most 1e6 s"),
        "{text}"
    );
    for _ in 0..8 {
        key(&mut app, KeyCode::Backspace);
    }
    key(&mut app, KeyCode::Char('3'));
    assert!(
        app.editor
            .problem
            .as_deref()
            .is_some_and(|p| p.starts_with("end-time = 3 s: allowed a time after now (6 s)")),
        "{:?}",
        app.editor.problem
    );
    assert!(
        key(&mut app, KeyCode::Enter).is_empty(),
        "sent a refused value"
    );
    // Values in six digits, not sixteen.
    let mut s = synthetic::status(6.0, 100);
    s.end_time_s = 0.1 + 0.2;
    app.apply(Update::Status(Box::new(s)));
    key(&mut app, KeyCode::Up);
    let text = draw(&app, 80, 24);
    assert!(!text.contains("0.30000000000000004"), "{text}");
    // Rates: 0 (off) is allowed for fields, not for status.
    key(&mut app, KeyCode::Esc);
    key(&mut app, KeyCode::Char('e'));
    for _ in 0..4 {
        key(&mut app, KeyCode::Down);
    }
    for _ in 0..8 {
        key(&mut app, KeyCode::Backspace);
    }
    key(&mut app, KeyCode::Char('0'));
    assert!(app.editor.problem.is_some(), "status 0 Hz taken");
    key(&mut app, KeyCode::Down);
    for _ in 0..8 {
        key(&mut app, KeyCode::Backspace);
    }
    key(&mut app, KeyCode::Char('0'));
    assert_eq!(app.editor.problem, None);
    assert_eq!(key(&mut app, KeyCode::Enter).len(), 1);
}

#[test]
fn an_action_is_logged_once_and_refusals_are_logged() {
    let mut app = live(6.0);
    let lines = app.log.len();
    let c = key(&mut app, KeyCode::Char('c'));
    let [SourceCommand::Control(request)] = c[..] else {
        panic!("{c:?}")
    };
    app.apply(Update::Reply {
        request,
        outcome: Ok(ControlReply {
            code: ReplyCode::Ok.code(),
            message: Text::new("checkpoint (on request) at step 300000"),
            ..ControlReply::default()
        }),
    });
    // Not logged (the daemon's checkpoint event is), shown in the key line.
    assert_eq!(app.log.len(), lines);
    let text = draw(&app, 80, 24);
    assert!(
        text.lines()
            .last()
            .is_some_and(|l| l.contains("checkpoint: ok — checkpoint (on request)")),
        "{text}"
    );
    for _ in 0..lsc_tui::app::FLASH_TICKS {
        app.tick();
    }
    assert!(draw(&app, 80, 24).contains("space pause"));
    let c = key(&mut app, KeyCode::Char('s'));
    let [SourceCommand::Control(request)] = c[..] else {
        panic!("{c:?}")
    };
    app.apply(Update::Reply {
        request,
        outcome: Ok(ControlReply {
            code: ReplyCode::NotAllowed.code(),
            message: Text::new("step K is for a paused run"),
            ..ControlReply::default()
        }),
    });
    assert_eq!(app.log.len(), lines + 1);
}

#[test]
fn a_stopped_daemon_is_shown_as_stopped() {
    let mut app = live(6.0);
    app.apply(Update::Event(synthetic::event(
        7,
        6.0,
        EventKind::Stopping,
        "stop requested",
    )));
    let mut s = synthetic::status(6.0, 200);
    s.state = RunState::Stopping.code();
    app.apply(Update::Status(Box::new(s)));
    app.apply(Update::Link {
        up: false,
        reason: "daemon demo went away".into(),
    });
    let text = draw(&app, 80, 24);
    check_snapshot("stopped-80x24", &text);
    assert!(app.daemon_stopped);
    assert!(!text.contains("recording"), "{text}");
    assert!(
        !text.contains("space pause") && text.contains("q quit"),
        "{text}"
    );
    assert!(
        text.lines().next().is_some_and(|l| l.contains("stopped")),
        "{text}"
    );
    assert!(key(&mut app, KeyCode::Char(' ')).is_empty());
}

#[test]
fn the_bell_rings_for_a_finish_a_guard_trip_and_a_lost_recording_only() {
    let mut app = live(6.0);
    // Events of the history (before the first status) ring nothing.
    assert!(!app.take_bell());
    let mut s = synthetic::status(6.1, 300);
    s.events = 5;
    app.apply(Update::Status(Box::new(s)));
    app.apply(Update::Event(synthetic::event(
        6,
        6.1,
        EventKind::WallVelocity,
        "wall velocity 0.05 → 0.06 m/s",
    )));
    assert!(!app.take_bell());
    app.apply(Update::Event(synthetic::event(
        7,
        10.0,
        EventKind::Finished,
        "reached the end time",
    )));
    assert!(app.take_bell());
    assert!(!app.take_bell(), "rings once");
    let mut s = synthetic::status(6.2, 301);
    s.recording = 0;
    app.apply(Update::Status(Box::new(s)));
    assert!(app.take_bell());
    assert!(
        app.log
            .back()
            .is_some_and(|l| l.text.contains("stopped recording"))
    );
}

#[test]
fn history_sparklines_cover_the_whole_run() {
    for (w, h) in SIZES {
        let app = live(6.0);
        let text = draw(&app, w, h);
        check_snapshot(&format!("history-{w}x{h}"), &text);
        for part in [
            "KE 3.1e-6 J",
            "st/s",
            "0.500±0.015",
            "0.570±0.0020",
            "0.410±0.0100",
        ] {
            assert!(text.contains(part), "{part:?} missing at {w}×{h}:\n{text}");
        }
        // Sparkline bars.
        assert!(
            text.chars().filter(|c| ('▁'..='█').contains(c)).count() > 40,
            "{text}"
        );
        // The daemon process and its files.
        for part in [
            "CPU 1.9",
            "212 MB",
            "23 thr",
            "48.3 GB free",
            "ckpt 4 m 00 s ago",
        ] {
            assert!(text.contains(part), "{part:?} missing at {w}×{h}:\n{text}");
        }
        if w >= 120 {
            assert!(
                text.contains("started hh:mm (up 5 m 00 s)") || text.contains("(up 5 m 00 s)"),
                "{text}"
            );
        }
    }
    // The history is thinned, never cut: after many statuses the first is still in it.
    let mut app = live(0.0);
    for i in 1..5000u64 {
        app.apply(Update::Status(Box::new(synthetic::status(
            i as f64 * 0.002,
            i + 1,
        ))));
    }
    assert!(app.history.len() <= lsc_tui::history::HISTORY_POINTS);
    let ke = app.history.series(lsc_tui::history::Series::KineticEnergy);
    assert!((ke[0] - synthetic::status(0.0, 1).kinetic_energy_j).abs() < 1e-12);
}
