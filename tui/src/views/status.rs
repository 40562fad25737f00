//! The status line at the top (who, state, time, speed, ETA, wall velocity) and the details under
//! the profiles (energy, overlap, contacts, averaging window, headline averages with their
//! standard errors).

use crate::app::{App, SourceKind};
use crate::format;
use lsc_shared::protocol::RunState;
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

/// The top line, in short forms when `width` is too narrow for the long one.
pub fn header(app: &App, width: u16) -> Line<'static> {
    for level in 0..2 {
        let line = header_in(app, level);
        if line.width() <= usize::from(width) {
            return line;
        }
    }
    header_in(app, 2)
}

/// The top line at `level` of brevity: 0 long, 1 short forms, 2 also without the client's name
/// and the step rate.
fn header_in(app: &App, level: u8) -> Line<'static> {
    let short = level >= 1;
    let dot = || Span::raw(" · ");
    let mut spans = vec![Span::styled(
        if level >= 2 { "" } else { " lsc" },
        Style::default().add_modifier(Modifier::BOLD),
    )];
    match &app.kind {
        SourceKind::Live { daemon } => {
            spans.push(if level >= 2 { Span::raw(" ") } else { dot() });
            spans.push(Span::raw(daemon.clone()));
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
            spans.push(Span::raw(" replay · "));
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
    spans.push(Span::styled(state.name().to_string(), state_style(state)));
    spans.push(dot());
    let digits = if short { 3 } else { 4 };
    spans.push(Span::raw(format!(
        "t {}{}{} s",
        format::number(s.header.sim_time_s, digits),
        if short { "/" } else { " / " },
        format::number(s.end_time_s, digits)
    )));
    spans.push(dot());
    if level < 2 {
        let steps = if short { "st/s" } else { "steps/s" };
        spans.push(Span::raw(format!(
            "{} {steps}",
            format::rate(s.steps_per_second)
        )));
        spans.push(dot());
    }
    if !(short && app.is_replay()) {
        spans.push(Span::raw(format!("ETA {}", format::duration(s.eta_s))));
        spans.push(dot());
    }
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

/// Rows of the details: two, and a third for the error targets and the steady-state check
/// when the daemon reports either.
pub fn details_rows(app: &App) -> u16 {
    2 + u16::from(
        app.status
            .as_ref()
            .is_some_and(|s| targets_line(s).is_some()),
    )
}

/// The `--until-error` targets (current → target standard error, projected time) and the
/// steady-state verdict of the averaging window, if the daemon reports any.
pub fn targets_line(s: &lsc_shared::protocol::StatusFrame) -> Option<String> {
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
                format::number(t.current, 2),
                format::number(t.target, 2)
            )
        })
        .collect();
    match s.steady_state {
        1 => parts.push(format!(
            "window steady (drift {} SE)",
            format::number(s.steady_state_drift, 2)
        )),
        2 => parts.push(format!(
            "window NOT steady (drift {} SE): starts too early",
            format::number(s.steady_state_drift, 2)
        )),
        _ => {}
    }
    (!parts.is_empty()).then(|| format!(" {}", parts.join(" · ")))
}

/// The lines of details (see [`details_rows`]), in a short form when `width` is below 120
/// columns.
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
    let first = format!(
        " KE {} J · overlap max {} % R · {} contacts · {} grains{particles}{}",
        format::number(s.kinetic_energy_j, 2),
        format::number(100.0 * s.max_overlap_fraction, 2),
        s.contacts,
        s.grains,
        if s.recording != 0 && !app.is_replay() {
            " · recording"
        } else {
            ""
        }
    );
    if short {
        let e = |v: f64, err: f64| format::with_error(v, err, 3).replace(" ± ", "±");
        let second = format!(
            " band θx {} rad · φ {} · μ {} · avg {}–{} s",
            e(s.theta_x_band_rad, s.theta_x_band_error_rad),
            e(s.packing_fraction_band, s.packing_fraction_band_error),
            e(
                s.friction_coefficient_band,
                s.friction_coefficient_band_error
            ),
            format::number(s.averaging_from_s, 3),
            format::number(s.averaging_from_s + s.averaged_time_s, 3),
        );
        let mut lines = vec![Line::from(first), Line::from(second)];
        lines.extend(targets_line(&s).map(Line::from));
        return lines;
    }
    let second = format!(
        " avg {}–{} s ({} samples) · θx band {} rad · φ band {} · μ band {}",
        format::number(s.averaging_from_s, 3),
        format::number(s.averaging_from_s + s.averaged_time_s, 3),
        s.averaging_samples,
        format::with_error(s.theta_x_band_rad, s.theta_x_band_error_rad, 3),
        format::with_error(s.packing_fraction_band, s.packing_fraction_band_error, 3),
        format::with_error(
            s.friction_coefficient_band,
            s.friction_coefficient_band_error,
            3
        ),
    );
    let mut lines = vec![Line::from(first), Line::from(second)];
    lines.extend(targets_line(&s).map(Line::from));
    lines
}
