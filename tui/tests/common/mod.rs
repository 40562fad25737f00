//! Helpers of the client's tests: a fake daemon serving the real services (made with the shared
//! builders, like `lscd`) from a thread of the test process, and a screen dump of a TestBackend.

#![allow(dead_code)]

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use lsc_shared::protocol::{
    Command, ControlReply, EventKind, FrameHeader, MAX_WALL_VELOCITY, ReplyCode, RunState,
    ServiceNames, Stream, Text, client_requirements, control_service, events_service,
    fields_service, notify_service, status_service,
};
use lsc_tui::synthetic;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// A daemon name unique to this test process and `tag`.
pub fn unique_name(tag: &str) -> String {
    format!("test-{}-{tag}", std::process::id())
}

/// A fake daemon: publishes a synthetic status every 20 ms, fields and events, and answers
/// pause / resume / set wall-velocity (refusing step while running, as the daemon does).
pub struct FakeDaemon {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    /// Requests received, by command code.
    pub requests: Arc<Mutex<Vec<u32>>>,
}

impl FakeDaemon {
    /// Start serving as `name`.
    pub fn start(name: &str) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let requests = Arc::new(Mutex::new(Vec::new()));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let thread = {
            let stop = stop.clone();
            let requests = requests.clone();
            let name = name.to_string();
            std::thread::spawn(move || {
                serve(&name, &stop, &requests, ready_tx).expect("fake daemon");
            })
        };
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .expect("fake daemon ready");
        Self {
            stop,
            thread: Some(thread),
            requests,
        }
    }

    /// Stop serving (the ports and services go away).
    pub fn stop(mut self) {
        self.halt();
    }

    fn halt(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for FakeDaemon {
    fn drop(&mut self) {
        self.halt();
    }
}

fn serve(
    name: &str,
    stop: &AtomicBool,
    requests: &Mutex<Vec<u32>>,
    ready: std::sync::mpsc::Sender<()>,
) -> Result<(), Box<dyn std::error::Error>> {
    let node = lsc_shared::bus::node(None, lsc_shared::bus::DEFAULT_NODE_TIMEOUT)?;
    let names = ServiceNames::new(name)?;
    let attrs = client_requirements()?;
    let sn = |s: &str| ServiceName::new(s);
    let status_pub = status_service(node.service_builder(&sn(&names.status)?))
        .open_or_create_with_attributes(&attrs)?
        .publisher_builder()
        .create()?;
    let fields_pub = fields_service(node.service_builder(&sn(&names.fields)?))
        .open_or_create_with_attributes(&attrs)?
        .publisher_builder()
        .initial_max_slice_len(4096)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()?;
    let events_pub = events_service(node.service_builder(&sn(&names.events)?))
        .open_or_create_with_attributes(&attrs)?
        .publisher_builder()
        .create()?;
    let notifier = notify_service(node.service_builder(&sn(&names.notify)?))
        .open_or_create_with_attributes(&attrs)?
        .notifier_builder()
        .create()?;
    let server = control_service(node.service_builder(&sn(&names.control)?))
        .open_or_create_with_attributes(&attrs)?
        .server_builder()
        .create()?;
    let mut state = RunState::Running;
    let mut wall = synthetic::WALL_VELOCITY_M_S;
    let mut seq = 0u64;
    let mut event_seq = 0u64;
    let mut t = 3.0;
    let publish_event = |kind: EventKind, text: &str, seq: &mut u64, t: f64| {
        *seq += 1;
        let _ = events_pub.send_copy(synthetic::event(*seq, t, kind, text));
        let _ = notifier.notify_with_custom_event_id(EventId::new(Stream::Events as usize));
    };
    publish_event(
        EventKind::Started,
        "run started: scene demo",
        &mut event_seq,
        t,
    );
    let _ = ready.send(());
    while !stop.load(Ordering::Relaxed) {
        seq += 1;
        if state == RunState::Running {
            t += 0.01;
        }
        let mut s = synthetic::status(t, seq);
        s.state = state.code();
        s.target_wall_velocity_m_s = wall;
        s.wall_velocity_m_s = wall;
        status_pub.update_connections()?;
        status_pub.send_copy(s)?;
        let _ = notifier.notify_with_custom_event_id(EventId::new(Stream::Status as usize));
        if seq % 25 == 1 {
            let f = synthetic::fields(t, seq / 25 + 1, 24, 12);
            fields_pub.update_connections()?;
            let sample = fields_pub.loan_slice_uninit(f.data.len())?;
            let mut sample = sample;
            *sample.user_header_mut() = f.header;
            let sample = sample.write_from_slice(&f.data);
            sample.send()?;
            let _ = notifier.notify_with_custom_event_id(EventId::new(Stream::Fields as usize));
        }
        events_pub.update_connections()?;
        while let Some(request) = server.receive()? {
            let r = *request.payload();
            requests.lock().map(|mut v| v.push(r.command)).ok();
            let (code, message) = match Command::from_code(r.command) {
                Some(Command::Pause) => {
                    state = RunState::Paused;
                    publish_event(EventKind::Paused, "paused", &mut event_seq, t);
                    (ReplyCode::Ok, "paused".to_string())
                }
                Some(Command::Resume) => {
                    state = RunState::Running;
                    publish_event(EventKind::Resumed, "resumed", &mut event_seq, t);
                    (ReplyCode::Ok, "resumed".to_string())
                }
                Some(Command::Step) if state != RunState::Paused => (
                    ReplyCode::NotAllowed,
                    "step: allowed only while paused".to_string(),
                ),
                Some(Command::SetWallVelocity) if r.value.abs() <= MAX_WALL_VELOCITY => {
                    let text = format!("wall velocity {wall} → {} m/s", r.value);
                    wall = r.value;
                    publish_event(EventKind::WallVelocity, &text, &mut event_seq, t);
                    (ReplyCode::Ok, text)
                }
                Some(_) => (ReplyCode::Ok, "done".to_string()),
                None => (ReplyCode::UnknownCommand, "unknown command".to_string()),
            };
            request.send_copy(ControlReply {
                header: FrameHeader::new(r.id, (t / 2e-5) as u64, t),
                code: code.code(),
                state: state.code(),
                value: if r.command == Command::SetWallVelocity.code() {
                    wall
                } else {
                    f64::NAN
                },
                message: Text::new(&message),
            })?;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(())
}

/// The text of a TestBackend's buffer, one line per row, trailing blanks removed.
pub fn screen(buffer: &ratatui::buffer::Buffer) -> String {
    let area = buffer.area;
    let mut out = String::new();
    for y in 0..area.height {
        let mut line = String::new();
        for x in 0..area.width {
            line.push_str(buffer[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The screen of `app` drawn at `w`×`h` by the real views into a TestBackend.
pub fn draw(app: &lsc_tui::app::App, w: u16, h: u16) -> String {
    let mut terminal =
        ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h)).expect("test terminal");
    terminal
        .draw(|f| lsc_tui::views::draw(f, app))
        .expect("draw");
    screen(terminal.backend().buffer())
}

/// `text` with every local clock time `HH:MM` written `hh:mm` (they depend on the time zone of
/// the machine running the test); replay positions such as `0:06` stay.
pub fn without_clock_times(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = c.clone();
    for i in 0..c.len().saturating_sub(4) {
        let digit = |k: usize| c[k].is_ascii_digit();
        let before = i == 0 || !digit(i - 1);
        let after = i + 5 >= c.len() || !digit(i + 5);
        if before
            && after
            && digit(i)
            && digit(i + 1)
            && c[i + 2] == ':'
            && digit(i + 3)
            && digit(i + 4)
        {
            out[i] = 'h';
            out[i + 1] = 'h';
            out[i + 3] = 'm';
            out[i + 4] = 'm';
        }
    }
    out.into_iter().collect()
}

/// Compare `text` (clock times masked) with its snapshot `tests/snapshots/NAME.txt`; rewrite
/// the snapshots with `LSC_UPDATE_SNAPSHOTS=1` after a deliberate change (and read the diff).
pub fn check_snapshot(name: &str, text: &str) {
    let text = without_clock_times(text);
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(format!("{name}.txt"));
    if std::env::var_os("LSC_UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(path.parent().expect("dir")).expect("snapshot dir");
        std::fs::write(&path, &text).expect("write snapshot");
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (create it with LSC_UPDATE_SNAPSHOTS=1)\n{text}",
            path.display()
        )
    });
    if expected != text {
        let diff: Vec<String> = expected
            .lines()
            .zip(text.lines())
            .enumerate()
            .filter(|(_, (a, b))| a != b)
            .map(|(i, (a, b))| format!("line {i}:\n  want {a:?}\n  got  {b:?}"))
            .collect();
        panic!(
            "{name} differs from its snapshot:\n{}\nscreen:\n{text}",
            diff.join("\n")
        );
    }
}
