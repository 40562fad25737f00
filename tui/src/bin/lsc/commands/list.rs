//! `lsc list [--json]`: the running daemons of this user, one line (or JSON object) each: state,
//! simulated time of the end, percent done, steps per second, ETA, uptime, scene.

use super::{finite, progress};
use lsc_shared::format;
use lsc_tui::bus_client::{Client, DaemonInfo, LIST_STATUS_WAIT, nobody_running};
use lsc_tui::failure::Failure;
use serde_json::{Value, json};

/// `lsc list [--json]`: print the running daemons (with none, plain text says so on stderr).
pub fn list(json: bool) -> Result<(), Failure> {
    let text = list_output(json)?;
    if text.is_empty() && !json {
        lsc_shared::note!("lsc: {}", nobody_running());
    }
    lsc_shared::console::print_out(&text).map_err(Failure::other)
}

/// The running daemons as the text for stdout.
fn list_output(json: bool) -> Result<String, Failure> {
    let client = Client::new()?;
    let daemons = client.list(LIST_STATUS_WAIT)?;
    Ok(if json {
        let rows: Vec<Value> = daemons.iter().map(daemon_json).collect();
        format!("{}\n", Value::Array(rows))
    } else {
        list_text(&daemons)
    })
}

fn daemon_json(d: &DaemonInfo) -> Value {
    match &d.status {
        Some(s) => {
            let p = progress(s);
            json!({
                "name": d.name,
                "scene": s.scene.as_str(),
                "state": s.run_state().name(),
                "sim_time_s": finite(s.header.sim_time_s),
                "end_time_s": finite(s.end_time_s),
                "percent_done": finite(p.percent_done),
                "steps_per_second": finite(s.steps_per_second),
                "eta_s": finite(s.eta_s),
                "uptime_s": finite(p.uptime_s),
                "pid": s.pid,
            })
        }
        None => json!({"name": d.name, "state": null, "problem": d.problem}),
    }
}

/// The table of `lsc list`: name, state, simulated time of the end, percent done, steps per
/// second, ETA, uptime, scene.
pub fn list_text(daemons: &[DaemonInfo]) -> String {
    let mut out = String::new();
    if daemons.is_empty() {
        return out;
    }
    let w = daemons
        .iter()
        .map(|d| d.name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    out.push_str(&format!(
        "{:w$}  {:9}  {:>19}  {:>5}  {:>8}  {:>8}  {:>8}  SCENE\n",
        "NAME", "STATE", "SIM TIME", "DONE", "STEPS/S", "ETA", "UP"
    ));
    for d in daemons {
        match &d.status {
            Some(s) => {
                let p = progress(s);
                out.push_str(&format!(
                    "{:w$}  {:9}  {:>19}  {:>5}  {:>8}  {:>8}  {:>8}  {}\n",
                    d.name,
                    s.run_state().name(),
                    format!(
                        "{} / {} s",
                        format::significant(s.header.sim_time_s, 4),
                        format::significant(s.end_time_s, 4)
                    ),
                    if p.percent_done.is_finite() {
                        format!("{:.0} %", p.percent_done.floor())
                    } else {
                        "—".into()
                    },
                    format::rate(s.steps_per_second),
                    format::duration(s.eta_s),
                    format::duration(p.uptime_s),
                    s.scene.as_str()
                ));
            }
            None => out.push_str(&format!(
                "{:w$}  {:9}  {}\n",
                d.name,
                "?",
                d.problem.as_deref().unwrap_or("?")
            )),
        }
    }
    out
}
