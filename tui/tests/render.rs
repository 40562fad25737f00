//! Render tests: every view drawn into ratatui's TestBackend at 80×24 and 160×48, from a fake
//! source (synthetic frames applied to the app) and from a fixture recording replayed by the real
//! replay source. Each screen is compared with its snapshot in `tests/snapshots/` (rewrite them
//! with `LSC_UPDATE_SNAPSHOTS=1` after a deliberate change, and read the diff) and checked for
//! the content that matters.

mod common;

use common::{check_snapshot, draw};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use lsc_tui::app::{App, SourceKind};
use lsc_tui::input::{KEYS, Mode, action_for};
use lsc_tui::palette::Palette;
use lsc_tui::source::{Recording, ReplaySource, Source, SourceCommand, Update};
use lsc_tui::{synthetic, views};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::path::PathBuf;
use std::time::Duration;

const SIZES: [(u16, u16); 2] = [(80, 24), (160, 48)];

fn key(app: &mut App, code: KeyCode) {
    if let Some(a) = action_for(KeyEvent::new(code, KeyModifiers::NONE), app.mode) {
        app.update(a);
    }
}

fn live(palette: Palette, t: f64) -> App {
    let mut app = App::new(
        SourceKind::Live {
            daemon: "demo".into(),
        },
        palette,
    );
    app.apply(Update::Link {
        up: true,
        reason: "connected to daemon demo".into(),
    });
    // A history: statuses from the start to `t`.
    for i in 0..=(t * 10.0) as u64 {
        app.apply(Update::Status(Box::new(synthetic::status(
            i as f64 / 10.0,
            i + 1,
        ))));
    }
    app.apply(Update::Fields(Box::new(synthetic::fields(t, 1, 24, 12))));
    // Five minutes after the synthetic daemon started.
    app.now_unix_s = synthetic::STARTED_UNIX_S + 300.0;
    for e in synthetic::events()
        .into_iter()
        .filter(|e| e.header.sim_time_s <= t)
    {
        app.apply(Update::Event(e));
    }
    app
}

fn heat_rows(text: &str, glyph: char) -> usize {
    text.lines().filter(|l| l.contains(glyph)).count()
}

#[test]
fn live_screen_shows_status_heat_map_profiles_details_and_events() {
    for (w, h) in SIZES {
        let app = live(Palette::Indexed, 6.0);
        let text = draw(&app, w, h);
        check_snapshot(&format!("live-{w}x{h}"), &text);
        let first = text.lines().next().unwrap_or("");
        let long = w >= 100;
        let parts = if long {
            [
                "demo",
                "running",
                "t 6.000 / 10.00 s",
                "steps/s",
                "ETA",
                "wall 0.050 m/s",
            ]
        } else {
            ["demo", "running", "t 6.00/10.0 s", "st/s", "ETA", "V 0.050"]
        };
        for part in parts {
            assert!(first.contains(part), "{part} missing from {first:?}");
        }
        for part in [
            "φ packing fraction · y–z · window 2.00–6.00 s",
            "θx(y)",
            "surface h(y) · depression 4.0 mm",
            "KE 3.1e-6 J",
            "wall velocity 0.04 → 0.05 m/s",
            "space pause",
            "q detach",
        ] {
            assert!(text.contains(part), "{part:?} missing at {w}×{h}:\n{text}");
        }
        assert!(
            text.contains("θx band 0.500±0.015") || text.contains("θx 0.500±0.015"),
            "headline average missing at {w}×{h}:\n{text}"
        );
        // The band outline, and half-block cells of the map.
        assert!(
            heat_rows(&text, '┆') >= 4,
            "no band outline at {w}×{h}:\n{text}"
        );
        assert!(text.contains('▀'));
        assert!(text.lines().all(|l| l.chars().count() <= usize::from(w)));
    }
    // The large screen gives the map more rows.
    let small = heat_rows(&draw(&live(Palette::Indexed, 6.0), 80, 24), '▀');
    let large = heat_rows(&draw(&live(Palette::Indexed, 6.0), 160, 48), '▀');
    assert!(large > small + 5, "{small} {large}");
}

#[test]
fn colours_follow_the_values() {
    let app = live(Palette::Rgb, 6.0);
    let mut terminal = Terminal::new(TestBackend::new(80, 24)).expect("terminal");
    terminal.draw(|f| views::draw(f, &app)).expect("draw");
    let buf = terminal.backend().buffer();
    let mut colours = std::collections::BTreeSet::new();
    for y in 2..10 {
        for x in 8..78 {
            if buf[(x, y)].symbol() == "▀" {
                colours.insert(format!("{:?}", buf[(x, y)].fg));
            }
        }
    }
    assert!(colours.len() >= 3, "a flat map: {colours:?}");
}

#[test]
fn monochrome_uses_the_glyph_ramp() {
    for (w, h) in SIZES {
        let app = live(Palette::Mono, 6.0);
        let text = draw(&app, w, h);
        check_snapshot(&format!("mono-{w}x{h}"), &text);
        assert!(!text.contains('▀'), "colour cells in mono:\n{text}");
        assert!(text.contains('@') || text.contains('%'), "{text}");
        assert!(heat_rows(&text, '|') >= 3, "no band outline:\n{text}");
    }
}

#[test]
fn field_and_profile_keys_change_the_views() {
    let mut app = live(Palette::Indexed, 6.0);
    key(&mut app, KeyCode::Char('3'));
    let text = draw(&app, 80, 24);
    assert!(text.contains("σxx stress xx"), "{text}");
    assert!(text.contains("334 Pa"), "{text}");
    key(&mut app, KeyCode::Char('0'));
    key(&mut app, KeyCode::Char('v'));
    key(&mut app, KeyCode::Char('v'));
    let text = draw(&app, 80, 24);
    assert!(text.contains("v_x velocity x"), "{text}");
    assert!(text.contains("v_x(y) at z ="), "{text}");
    let before = text.clone();
    key(&mut app, KeyCode::Up);
    let text = draw(&app, 80, 24);
    assert_ne!(before, text, "↑ did not move the profile height");
}

#[test]
fn help_lists_every_key() {
    for (w, h) in SIZES {
        let mut app = live(Palette::Indexed, 6.0);
        key(&mut app, KeyCode::Char('?'));
        assert_eq!(app.mode, Mode::Help);
        let text = draw(&app, w, h);
        check_snapshot(&format!("help-{w}x{h}"), &text);
        for (k, _, _) in KEYS {
            assert!(
                text.contains(k),
                "{k} missing from the help at {w}×{h}:\n{text}"
            );
        }
        key(&mut app, KeyCode::Char('x'));
        assert_eq!(app.mode, Mode::Normal);
    }
}

#[test]
fn editor_shows_parameters_and_refuses_bad_input() {
    for (w, h) in SIZES {
        let mut app = live(Palette::Indexed, 6.0);
        key(&mut app, KeyCode::Char('e'));
        for _ in 0..4 {
            key(&mut app, KeyCode::Backspace);
        }
        for c in "abc".chars() {
            key(&mut app, KeyCode::Char(c));
        }
        key(&mut app, KeyCode::Enter);
        let text = draw(&app, w, h);
        check_snapshot(&format!("editor-{w}x{h}"), &text);
        for part in [
            "edit parameters",
            "wall velocity V (m/s)",
            "end time (s)",
            "fields rate (0: off) (Hz)",
            "not a number",
        ] {
            assert!(text.contains(part), "{part:?} missing at {w}×{h}:\n{text}");
        }
    }
}

#[test]
fn a_lost_daemon_shows_disconnected() {
    let mut app = live(Palette::Indexed, 6.0);
    app.apply(Update::Link {
        up: false,
        reason: "daemon demo went away".into(),
    });
    let text = draw(&app, 80, 24);
    check_snapshot("disconnected-80x24", &text);
    assert!(
        text.lines()
            .next()
            .unwrap_or("")
            .contains("DISCONNECTED daemon demo went away"),
        "{text}"
    );
    // The last frames stay on screen.
    assert!(text.contains("φ packing fraction"));
}

/// A path of its own for each call (tests run in parallel in one process).
fn scratch_path(tag: &str) -> PathBuf {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::env::temp_dir().join(format!("lsc-{tag}-{}-{n}.mcap", std::process::id()))
}

fn fixture() -> Recording {
    let path = scratch_path("render");
    synthetic::write_recording(&path, 24, 12).expect("fixture recording");
    let r = Recording::open(&path).expect("open fixture");
    let _ = std::fs::remove_file(&path);
    r
}

fn replay_app(source: &mut ReplaySource, palette: Palette) -> App {
    let mut app = App::new(
        SourceKind::Replay {
            file: "fixture.mcap".into(),
        },
        palette,
    );
    for u in source.poll(Duration::ZERO) {
        app.apply(u);
    }
    app
}

#[test]
fn replay_of_a_fixture_recording_uses_the_same_views_with_a_timeline() {
    let recording = fixture();
    assert_eq!(recording.counts(), [101, 11, 0, 6]);
    assert!((recording.duration_s() - 10.0).abs() < 1e-6);
    for (w, h) in SIZES {
        let mut source = ReplaySource::new(recording.clone(), 1.0);
        let mut app = replay_app(&mut source, Palette::Indexed);
        for u in source.command(SourceCommand::SeekBy(6.0)) {
            app.apply(u);
        }
        for u in source.command(SourceCommand::TogglePlay) {
            app.apply(u);
        }
        let text = draw(&app, w, h);
        check_snapshot(&format!("replay-{w}x{h}"), &text);
        let first = text.lines().next().unwrap_or("");
        assert!(
            first.contains("replay · synthetic")
                && (first.contains("t 6.000 / 10.00 s") || first.contains("t 6.00/10.0 s")),
            "{first}"
        );
        let timeline = text
            .lines()
            .find(|l| l.contains("⏸ ×1"))
            .unwrap_or_else(|| panic!("no timeline:\n{text}"));
        assert!(
            timeline.contains("0:06 / 0:10") && timeline.contains('●') && timeline.contains('│'),
            "{timeline}"
        );
        assert!(text.contains("φ packing fraction"), "{text}");
        assert!(text.contains("wall velocity 0.04 → 0.05"), "{text}");
        assert!(
            !text.contains("reached the end time"),
            "a future event shown:\n{text}"
        );
        assert!(text.contains("space play"), "{text}");
    }
}

#[test]
fn replay_plays_seeks_and_changes_speed() {
    let mut source = ReplaySource::new(fixture(), 1.0);
    let mut app = replay_app(&mut source, Palette::Indexed);
    assert_eq!(app.status.map(|s| s.header.sim_time_s), Some(0.0));
    // Two seconds of playing at ×1 bring the status of t = 2 s and the events up to it.
    for u in source.advance(Duration::from_secs(2)) {
        app.apply(u);
    }
    assert!((app.status.map_or(0.0, |s| s.header.sim_time_s) - 2.0).abs() < 1e-9);
    assert_eq!(app.log.iter().filter(|l| !l.sim_time_s.is_nan()).count(), 3);
    // ×4, then 1 s of wall time is 4 s of the recording.
    for _ in 0..2 {
        source.command(SourceCommand::Speed(true));
    }
    for u in source.advance(Duration::from_secs(1)) {
        app.apply(u);
    }
    assert_eq!(app.position.map(|p| p.speed), Some(4.0));
    assert!((source.at_s() - 6.0).abs() < 1e-9, "{}", source.at_s());
    // Next event (t = 10 s), previous event, start, end.
    for u in source.command(SourceCommand::SeekEvent(true)) {
        app.apply(u);
    }
    assert!((source.at_s() - 10.0).abs() < 1e-9);
    assert!(
        app.log
            .back()
            .is_some_and(|l| l.text.contains("reached the end time"))
    );
    source.command(SourceCommand::SeekEvent(false));
    assert!((source.at_s() - 6.0).abs() < 1e-9, "{}", source.at_s());
    for u in source.command(SourceCommand::SeekEnd(false)) {
        app.apply(u);
    }
    assert_eq!(source.at_s(), 0.0);
    assert_eq!(app.log.iter().filter(|l| !l.sim_time_s.is_nan()).count(), 1);
    source.command(SourceCommand::SeekBy(-10.0));
    assert_eq!(source.at_s(), 0.0);
    source.command(SourceCommand::SeekEnd(true));
    assert!(
        source.advance(Duration::from_secs(1)).is_empty(),
        "plays past the end"
    );
}

#[test]
fn a_truncated_recording_is_read_up_to_the_damage_and_garbage_is_refused() {
    let path = scratch_path("trunc");
    synthetic::write_recording(&path, 24, 12).expect("fixture");
    let bytes = std::fs::read(&path).expect("read");
    let _ = std::fs::remove_file(&path);
    let cut = &bytes[..bytes.len() * 2 / 3];
    match Recording::from_bytes("cut.mcap", cut) {
        Ok(r) => {
            assert!(r.counts()[0] > 0 && r.counts()[0] <= 101);
        }
        Err(e) => assert!(e.contains("cut.mcap"), "{e}"),
    }
    let e = Recording::from_bytes("junk.mcap", b"not an mcap file at all").expect_err("junk");
    assert!(e.contains("junk.mcap"), "{e}");
}

#[test]
fn a_silent_daemon_is_flagged_after_three_status_intervals() {
    let mut app = live(Palette::Indexed, 6.0);
    let header = |app: &App| draw(app, 160, 48).lines().next().unwrap_or("").to_string();
    for _ in 0..2 {
        app.tick();
    }
    assert!(!header(&app).contains("no status"), "{}", header(&app));
    app.tick();
    assert!(
        header(&app).contains("no status for 3 s"),
        "{}",
        header(&app)
    );
    // At 0.1 Hz a status every 10 s is on time.
    let mut slow = synthetic::status(6.0, 2);
    slow.status_rate_hz = 0.1;
    app.apply(Update::Status(Box::new(slow)));
    for _ in 0..29 {
        app.tick();
    }
    assert!(!header(&app).contains("no status"), "{}", header(&app));
    app.tick();
    assert!(
        header(&app).contains("no status for 30 s"),
        "{}",
        header(&app)
    );
}

#[test]
fn the_sample_recording_replays_with_every_view() {
    // recordings/demo.mcap, the offline demo: it must stay readable by this client.
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../recordings/demo.mcap");
    let recording = Recording::open(&path).unwrap_or_else(|e| panic!("{e}"));
    let [status, fields, _, events] = recording.counts();
    assert!(
        status > 100 && fields > 10 && events > 2,
        "{:?} {:?}",
        recording.counts(),
        recording.problems
    );
    assert!(recording.problems.is_empty(), "{:?}", recording.problems);
    let mut source = ReplaySource::new(recording, 16.0);
    let mut app = replay_app(&mut source, Palette::Indexed);
    for u in source.command(SourceCommand::SeekEnd(true)) {
        app.apply(u);
    }
    let text = draw(&app, 80, 24);
    for part in [
        "replay · demo",
        "t 10.0/10.0 s",
        "φ packing fraction",
        "surface h(y)",
        "┆",
        "⏸ ×16",
    ] {
        assert!(text.contains(part), "{part:?} missing:\n{text}");
    }
}

#[test]
fn the_whole_event_log_opens_over_the_views() {
    let mut app = live(Palette::Indexed, 10.0);
    for i in 0..30 {
        app.note(f64::NAN, format!("note {i}"), false);
    }
    key(&mut app, KeyCode::Char('L'));
    assert_eq!(app.mode, Mode::Log);
    let text = draw(&app, 80, 24);
    assert!(text.contains("event log · lines 20–37 of 37"), "{text}");
    assert!(
        text.contains("note 29") && text.contains("note 12"),
        "{text}"
    );
    assert!(!text.contains("note 11 "), "{text}");
    key(&mut app, KeyCode::Char(' '));
    assert_eq!(app.mode, Mode::Normal);
}

#[test]
fn tiny_terminals_do_not_break_the_views() {
    for (w, h) in [(1, 1), (20, 5), (40, 10), (79, 23), (300, 100)] {
        for mode in ['?', 'e', 'L', 'x'] {
            let mut app = live(Palette::Indexed, 6.0);
            key(&mut app, KeyCode::Char(mode));
            let text = draw(&app, w, h);
            assert_eq!(text.lines().count(), usize::from(h));
            let mut replay = ReplaySource::new(fixture(), 1.0);
            let app = replay_app(&mut replay, Palette::Mono);
            draw(&app, w, h);
        }
    }
}

#[test]
fn degenerate_field_frames_are_drawn_without_panic() {
    use lsc_shared::fields::{FieldsFrame, FieldsLayout};
    use lsc_shared::protocol::{FieldsHeader, FrameHeader};
    for (ny, nz, fill) in [
        (0, 0, 0.0),
        (5, 0, 1.0),
        (0, 4, 1.0),
        (1, 1, f32::NAN),
        (6, 3, f32::NAN),
        (6, 3, 0.0),
    ] {
        let header = FieldsHeader {
            header: FrameHeader::new(1, 1, 1.0),
            ny,
            nz,
            ..FieldsHeader::default()
        };
        let data = vec![fill; FieldsLayout::of(&header).len()];
        let frame = FieldsFrame::new(header, data).expect("frame");
        let mut app = live(Palette::Indexed, 6.0);
        app.apply(Update::Fields(Box::new(frame)));
        for k in ['v', 'v', 'v', '0'] {
            key(&mut app, KeyCode::Char(k));
            key(&mut app, KeyCode::Up);
            draw(&app, 80, 24);
        }
    }
}

#[test]
fn a_seek_in_replay_keeps_the_history_up_to_there() {
    // The fixture has 101 statuses over 10 s. Seeking to 6 s must give the sparklines the
    // statuses from the start to 6 s, as if the replay had played there, not an empty history.
    let mut source = ReplaySource::new(fixture(), 1.0);
    let mut app = replay_app(&mut source, Palette::Indexed);
    for u in source.command(SourceCommand::SeekBy(6.0)) {
        app.apply(u);
    }
    let mut played_source = ReplaySource::new(fixture(), 1.0);
    let mut played = replay_app(&mut played_source, Palette::Indexed);
    for _ in 0..60 {
        for u in played_source.advance(Duration::from_millis(100)) {
            played.apply(u);
        }
    }
    assert!((played_source.at_s() - 6.0).abs() < 1e-6);
    // The statuses at 0, 0.1, …, 6 s; playing in steps of 0.1 s passes on only the latest
    // status of each step, so it may miss one or two.
    use lsc_tui::history::Series;
    let (sought, seen) = (
        app.history.series(Series::KineticEnergy),
        played.history.series(Series::KineticEnergy),
    );
    assert_eq!(sought.len(), 61, "points after the seek");
    assert!(seen.len() >= 58, "{} points played", seen.len());
    let mut rest = sought.iter();
    assert!(
        seen.iter().all(|v| rest.any(|w| w == v)),
        "the played history is not part of the sought one:\n{seen:?}\n{sought:?}"
    );
    // Back to the start: the history starts afresh.
    for u in source.command(SourceCommand::SeekBy(-100.0)) {
        app.apply(u);
    }
    assert!(app.history.len() <= 1, "{}", app.history.len());
}

/// The first line of a screen.
fn header_of(text: &str) -> &str {
    text.lines().next().unwrap_or("")
}

#[test]
fn a_stopped_daemon_with_a_long_name_keeps_the_whole_header() {
    for (w, h) in SIZES {
        let mut app = live(Palette::Indexed, 6.0);
        app.kind = SourceKind::Live {
            daemon: "demo-shear-run-2".into(),
        };
        app.apply(Update::Event(synthetic::event(
            7,
            6.0,
            lsc_shared::protocol::EventKind::Stopping,
            "stop requested",
        )));
        app.apply(Update::Link {
            up: false,
            reason: "daemon demo-shear-run-2 went away".into(),
        });
        let text = draw(&app, w, h);
        check_snapshot(&format!("stopped-long-name-{w}x{h}"), &text);
        let first = header_of(&text);
        assert!(
            first.contains("demo-shear-run-2 · stopped") && first.ends_with("(q quits)"),
            "header cut at {w}×{h}: {first:?}"
        );
    }
}

#[test]
fn band_values_units_and_sparkline_scales_are_labelled() {
    for (w, h) in SIZES {
        let app = live(Palette::Indexed, 6.0);
        let text = draw(&app, w, h);
        check_snapshot(&format!("labels-{w}x{h}"), &text);
        let wall = if w >= 100 {
            "wall 0.050 m/s"
        } else {
            "V 0.050 m/s"
        };
        assert!(header_of(&text).contains(wall), "{}", header_of(&text));
        for part in [
            "θx band 0.500±0.015",
            "φ band 0.570±0.0020",
            "μ band 0.410±0.0100",
            // The scales: kinetic energy decays from the filling, the band's values hold.
            "↓3.1e-6 ↑1.6e-5",
            "= 0.50",
        ] {
            assert!(text.contains(part), "{part:?} missing at {w}×{h}:\n{text}");
        }
        if h >= 40 {
            // The standard errors' sparklines, on a log scale with theirs.
            assert!(text.contains("SE ↓0.015 ↑0.027 log"), "{text}");
        }
    }
}

#[test]
fn a_finished_run_shows_no_time_left() {
    for (w, h) in SIZES {
        let mut app = live(Palette::Indexed, 10.0);
        app.apply(Update::Status(Box::new(synthetic::status(10.0, 200))));
        let first = draw(&app, w, h).lines().next().unwrap_or("").to_string();
        assert!(first.contains("finished"), "{first}");
        assert!(
            !first.contains("ETA") && !first.contains("--:--"),
            "an ETA for a finished run at {w}×{h}: {first}"
        );
    }
}

/// `app` with a viscosity spanning four and a half decades: 1.5 Pa s at the band's centre
/// rising tenfold every 2/9 of the half width towards the walls.
fn with_decades_of_viscosity(app: &mut App) {
    let Some(frame) = app.fields.as_mut() else {
        panic!("no fields")
    };
    let layout = frame.layout();
    let y: Vec<f64> = frame.y_edges().iter().map(|&e| f64::from(e)).collect();
    let half = (y[layout.ny] - y[0]) / 2.0;
    let index = lsc_shared::fields::index_of("viscosity").expect("viscosity");
    let (values, _) = layout.entry(index);
    for (c, k) in values.enumerate() {
        let iy = c % layout.ny;
        let yc = 0.5 * (y[iy] + y[iy + 1]);
        if frame.data[k].is_finite() {
            frame.data[k] = (1.5 * 10f64.powf(4.5 * yc.abs() / half)) as f32;
        }
    }
    app.field = lsc_tui::app::HEATMAP_FIELDS
        .iter()
        .position(|f| *f == "viscosity")
        .expect("viscosity is a heat-map field");
}

#[test]
fn fields_spanning_decades_get_a_log_colour_scale() {
    for (w, h) in SIZES {
        let mut app = live(Palette::Indexed, 6.0);
        with_decades_of_viscosity(&mut app);
        let mut terminal = Terminal::new(TestBackend::new(w, h)).expect("terminal");
        terminal.draw(|f| views::draw(f, &app)).expect("draw");
        let buf = terminal.backend().buffer();
        let text = common::screen(buf);
        check_snapshot(&format!("log-scale-{w}x{h}"), &text);
        let legend = text.lines().nth(1).unwrap_or("");
        assert!(legend.contains("η viscosity"), "{legend}");
        assert!(legend.contains("φ≥0.3 log "), "no log scale: {legend}");
        // Spread over the ramp: no colour holds most of the map (linearly, the lowest colour
        // holds about three cells in four).
        let mut count: std::collections::BTreeMap<String, usize> = Default::default();
        for y in 0..h {
            for x in 0..w {
                if buf[(x, y)].symbol() == "▀" {
                    *count.entry(format!("{:?}", buf[(x, y)].fg)).or_default() += 1;
                }
            }
        }
        let total: usize = count.values().sum();
        let most = count.values().copied().max().unwrap_or(0);
        assert!(
            total > 0 && most * 3 < total,
            "{most} of {total} cells in one colour at {w}×{h}: {count:?}"
        );
    }
}

#[test]
fn a_profile_height_above_the_bed_says_so() {
    for (w, h) in SIZES {
        let mut app = live(Palette::Indexed, 6.0);
        key(&mut app, KeyCode::Char('v'));
        for _ in 0..20 {
            key(&mut app, KeyCode::Up);
        }
        let text = draw(&app, w, h);
        check_snapshot(&format!("profile-above-{w}x{h}"), &text);
        assert!(text.contains("φ(y) at z ="), "{text}");
        assert!(
            text.contains("above the surface") && !text.contains("no values yet"),
            "at {w}×{h}:\n{text}"
        );
    }
}

#[test]
fn a_monochrome_map_keeps_rows_for_the_bed() {
    // One cell row per text row without colour: the map takes rows from the profiles.
    let text = draw(&live(Palette::Mono, 6.0), 80, 24);
    let rows = heat_rows(&text, '|');
    assert!(rows >= 6, "{rows} rows of map:\n{text}");
}
