//! The status line at the top (who, state, time, speed, ETA and when the run will be done, wall
//! velocity) and the details under the history (overlap, contacts, averaging window; the daemon
//! process: start, CPU, memory, threads, recording size, free disk, checkpoint age).

use crate::app::{App, SourceKind};
use crate::wall_clock;
use lsc_shared::format;
use lsc_shared::protocol::{RunState, StatusFrame};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};

fn state_style(state: RunState) -> Style {
    let s = Style::default().add_modifier(Modifier::BOLD);
    match state {
        RunState::Running => s.fg(Color::Green),
        RunState::Filling => s.fg(Color::Cyan),
        RunState::Paused => s.fg(Color::Yellow),
        RunState::Halted => s.fg(Color::Red),
        RunState::Finished | RunState::Stopping => s.fg(Color::Magenta),
    }
}

/// Levels of brevity of the top line (see [`header_in`]).
const HEADER_LEVELS: u8 = 5;

/// The top line, in short forms when `width` is too narrow for the long one. Its pieces have
/// fixed widths, so that it keeps its shape as the digits change; when even the shortest form is
/// too long (a long daemon name), it ends in `…` rather than being cut mid-word.
pub fn header(app: &App, width: u16) -> Line<'static> {
    for level in 0..HEADER_LEVELS {
        let line = header_in(app, level);
        if line.width() <= usize::from(width) {
            return line;
        }
    }
    let line = header_in(app, HEADER_LEVELS - 1);
    let text: String = line.spans.iter().map(|s| s.content.as_ref()).collect();
    let kept: String = text
        .chars()
        .take(usize::from(width).saturating_sub(1))
        .collect();
    Line::from(format!("{kept}…"))
}

/// The top line at `level` of brevity: 0 long, 1 short forms (without the client's name), 2
/// also without "done at", 3 also without the wall velocity, 4 also without the leading space.
/// Steps per second stay at every level.
fn header_in(app: &App, level: u8) -> Line<'static> {
    let short = level >= 1;
    let dot = || Span::raw(" · ");
    let mut spans = Vec::new();
    match level {
        0 => {
            spans.push(Span::styled(
                " lsc",
                Style::default().add_modifier(Modifier::BOLD),
            ));
            spans.push(dot());
        }
        1..=3 => spans.push(Span::raw(" ")),
        _ => {}
    }
    match &app.kind {
        SourceKind::Live { daemon } => {
            spans.push(Span::raw(daemon.clone()));
            if app.daemon_stopped && !app.connected {
                spans.push(dot());
                spans.push(Span::styled("stopped", state_style(RunState::Stopping)));
                spans.push(Span::raw(match level {
                    0 => " — the daemon has exited; its last frames stay (q quits)",
                    1 => " — the daemon exited; last frames shown (q quits)",
                    _ => " — exited (q quits)",
                }));
                return Line::from(spans);
            }
            if !app.connected {
                spans.push(dot());
                spans.push(Span::styled(
                    "DISCONNECTED",
                    Style::default()
                        .fg(Color::Red)
                        .add_modifier(Modifier::BOLD | Modifier::REVERSED),
                ));
                spans.push(Span::raw(format!(" {} — waiting for it", app.link)));
                return Line::from(spans);
            }
        }
        SourceKind::Replay { .. } => {
            spans.push(Span::raw("replay · "));
            let daemon = app.timeline.as_ref().map_or("", |t| t.daemon.as_str());
            spans.push(Span::raw(daemon.to_string()));
        }
    }
    let Some(s) = app.status else {
        spans.push(dot());
        spans.push(Span::raw("waiting for status…"));
        return Line::from(spans);
    };
    let state = s.run_state();
    spans.push(dot());
    spans.push(Span::styled(
        format!("{:<8}", state.name()),
        state_style(state),
    ));
    spans.push(dot());
    let digits = if short { 3 } else { 4 };
    let w = digits + 1;
    spans.push(Span::raw(format!(
        "t {:>w$}{}{:<w$} s",
        format::significant(s.header.sim_time_s, digits),
        if short { "/" } else { " / " },
        format::significant(s.end_time_s, digits)
    )));
    spans.push(dot());
    let steps = if short { "st/s" } else { "steps/s" };
    spans.push(Span::raw(format!(
        "{:>6} {steps}",
        format::rate(s.steps_per_second)
    )));
    // A run that is over has no time left to estimate.
    let over = matches!(state, RunState::Finished | RunState::Stopping);
    if !(over || short && app.is_replay()) {
        spans.push(dot());
        spans.push(Span::raw(format!("ETA {:>8}", format::duration(s.eta_s))));
        let running = matches!(state, RunState::Running | RunState::Filling);
        if level < 2 && !app.is_replay() {
            let done = if running && s.eta_s.is_finite() {
                wall_clock::clock_time(app.now_unix_s + s.eta_s, app.now_unix_s)
            } else {
                "--:--".to_string()
            };
            spans.push(Span::raw(if short {
                format!(" → {done}")
            } else {
                format!(" (done at {done})")
            }));
        }
    }
    if level < 3 {
        spans.push(dot());
        let wall = format::fixed(s.wall_velocity_m_s, 3);
        let target = format::fixed(s.target_wall_velocity_m_s, 3);
        let name = if short { "V" } else { "wall" };
        spans.push(Span::raw(
            if wall == target || !s.target_wall_velocity_m_s.is_finite() {
                format!("{name} {wall} m/s")
            } else {
                format!("{name} {wall} → {target} m/s")
            },
        ));
    }
    // Late: three status intervals (at least 3 s) without one.
    let interval = if s.status_rate_hz > 0.0 {
        1.0 / s.status_rate_hz
    } else {
        1.0
    };
    if !app.is_replay() && f64::from(app.status_age_s) >= (3.0 * interval).max(3.0) {
        spans.push(dot());
        spans.push(Span::styled(
            format!("no status for {} s", app.status_age_s),
            Style::default().fg(Color::Yellow),
        ));
    }
    Line::from(spans)
}

/// Rows of the details: two (the run, the daemon process and its files), and a third for the
/// error targets and the steady-state check when the daemon reports either.
pub fn details_rows(app: &App, _width: u16) -> u16 {
    2 + u16::from(
        app.status
            .as_ref()
            .is_some_and(|s| targets_line(s).is_some()),
    )
}

/// The `--until-error` targets (current → target standard error, projected time) and the
/// steady-state verdict of the averaging window, if the daemon reports any.
pub fn targets_line(s: &StatusFrame) -> Option<String> {
    let mut parts: Vec<String> = s
        .error_targets_in_use()
        .iter()
        .map(|t| {
            let label = lsc_shared::fields::CATALOGUE
                .get(t.catalogue_index as usize)
                .map_or("?", |e| e.label);
            let eta = if t.projected_wall_s == 0.0 {
                "reached".to_string()
            } else {
                format!("~{}", format::duration(t.projected_wall_s))
            };
            format!(
                "SE {label} {} → {} ({eta})",
                format::significant(t.current, 2),
                format::significant(t.target, 2)
            )
        })
        .collect();
    match s.steady_state {
        1 => parts.push(format!(
            "window steady (drift {} SE)",
            format::significant(s.steady_state_drift, 2)
        )),
        2 => parts.push(format!(
            "window NOT steady (drift {} SE): starts too early",
            format::significant(s.steady_state_drift, 2)
        )),
        _ => {}
    }
    (!parts.is_empty()).then(|| format!(" {}", parts.join(" · ")))
}

/// The daemon process and its files: start, CPU, memory, threads, recording size, free disk,
/// the last checkpoint's age at wall clock `now` (s since the epoch; `short`: the compact form
/// of 80 columns).
pub fn process_line(s: &StatusFrame, now: f64, short: bool) -> String {
    let mut parts = Vec::new();
    // At 80 columns the start and uptime are left to `lsc list` and `lsc ctl N status`.
    if s.started_unix_s.is_finite() && !short {
        parts.push(format!(
            "started {} (up {})",
            wall_clock::clock_time(s.started_unix_s, now),
            format::duration(now - s.started_unix_s)
        ));
    }
    if s.cpu_cores.is_finite() {
        parts.push(format!("CPU {:.1}", s.cpu_cores));
    }
    if s.memory_bytes > 0 {
        parts.push(format!(
            "{}{}",
            if short { "" } else { "memory " },
            format::bytes(s.memory_bytes)
        ));
    }
    if s.process_threads > 0 {
        parts.push(format!(
            "{} thr{}",
            s.process_threads,
            if short { "" } else { "eads" }
        ));
    }
    if s.recording != 0 && !s.recording_path.as_str().is_empty() {
        parts.push(format!("rec {}", format::bytes(s.recording_bytes)));
    }
    if s.free_disk_bytes > 0 {
        parts.push(format!("{} free", format::bytes(s.free_disk_bytes)));
    }
    parts.push(if s.last_checkpoint_unix_s.is_finite() {
        format!(
            "ckpt {} ago",
            format::duration((now - s.last_checkpoint_unix_s).max(0.0))
        )
    } else {
        "no ckpt yet".to_string()
    });
    format!(" {}", parts.join(" · "))
}

/// The lines of details (see [`details_rows`]): the run (energy, overlap, contacts, grains, the
/// averaging window; the band's averages are in the history's labels), then the daemon process
/// and its files; short forms below 120 columns.
pub fn details(app: &App, width: u16) -> Vec<Line<'static>> {
    let short = width < 120;
    let Some(s) = app.status else {
        return vec![Line::from(" no status yet")];
    };
    let particles = app
        .particles
        .map(|p| format!(" · {} of {} grains sent", p.count, p.total))
        .unwrap_or_default();
    let particles = if short { String::new() } else { particles };
    let first = if short {
        format!(
            " overlap {} % R · {} contacts · {} grains · {}{}",
            format::significant(100.0 * s.max_overlap_fraction, 2),
            s.contacts,
            s.grains,
            app.averaging_window(true),
            recording(app, &s)
        )
    } else {
        format!(
            " KE {} J · overlap max {} % R · {} contacts · {} grains{particles} · {} ({} samples){}",
            format::significant(s.kinetic_energy_j, 2),
            format::significant(100.0 * s.max_overlap_fraction, 2),
            s.contacts,
            s.grains,
            app.averaging_window(false),
            s.averaging_samples,
            recording(app, &s)
        )
    };
    let mut lines = vec![Line::from(first)];
    lines.push(Line::from(if app.is_replay() {
        format!(
            " scene {} · {} spheres · dt {} s · {} threads",
            s.scene.as_str(),
            s.spheres,
            format::significant(s.dt_s, 3),
            s.threads
        )
    } else {
        process_line(&s, app.now_unix_s, short)
    }));
    lines.extend(targets_line(&s).map(Line::from));
    lines
}

/// " · recording" while the daemon records and runs (not in a replay, not once it stopped).
fn recording(app: &App, s: &StatusFrame) -> &'static str {
    if s.recording != 0 && !app.is_replay() && !app.daemon_stopped {
        " · recording"
    } else {
        ""
    }
}
