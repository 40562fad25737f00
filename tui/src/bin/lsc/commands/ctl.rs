//! `lsc ctl N ...`: a one-shot control request for scripts and SSH sessions. Plain text (or
//! JSON with `--json`) on stdout, errors on stderr; exit 0 ok, 2 when the daemon refused the
//! request or the input is bad, 3 when there is no such daemon or it did not answer in time.

use super::{finite, progress};
use crate::args::{CtlArgs, CtlCommand, SetCommand};
use lsc_shared::format;
use lsc_shared::limits::{RunNow, Setting};
use lsc_shared::protocol::{
    Command, ControlReply, ControlRequest, ReplyCode, RunState, StatusFrame,
};
use lsc_tui::bus_client::{Client, next_request_id};
use lsc_tui::failure::Failure;
use lsc_tui::params;
use lsc_tui::wall_clock;
use serde_json::{Value, json};
use std::time::Duration;

/// `lsc ctl N COMMAND`: print the reply (or the status); a refused request is a [`Failure`]
/// with exit 2 whose message carries the daemon's reason.
pub fn ctl(args: &CtlArgs) -> Result<(), Failure> {
    let text = ctl_output(args)?;
    lsc_shared::console::print_out(&text).map_err(Failure::other)
}

/// What `lsc ctl` prints on stdout on success.
fn ctl_output(args: &CtlArgs) -> Result<String, Failure> {
    if !(args.timeout.is_finite() && (0.1..=600.0).contains(&args.timeout)) {
        return Err(Failure::rejected(format!(
            "--timeout = {}: allowed a number of seconds from 0.1 to 600",
            args.timeout
        )));
    }
    let timeout = Duration::from_secs_f64(args.timeout);
    lsc_shared::protocol::validate_daemon_name(&args.name)
        .map_err(|e| Failure::rejected(e.to_string()))?;
    if args.command == CtlCommand::Status {
        let client = Client::with_timeout(timeout)?;
        let status = client.status(&args.name, timeout)?;
        return Ok(if args.json {
            format!("{}\n", status_json(&args.name, &status))
        } else {
            status_text(&args.name, &status)
        });
    }
    let request = request_of(&args.command)?;
    let client = Client::with_timeout(timeout)?;
    let reply = client.control(&args.name, request, timeout)?;
    let command = Command::from_code(request.command).map_or("?", Command::name);
    let text = if args.json {
        format!("{}\n", reply_json(&args.name, command, &reply))
    } else {
        reply_text(&reply)
    };
    match reply.reply_code() {
        ReplyCode::Ok => Ok(text),
        code => {
            let refusal = Failure::rejected(format!(
                "daemon {} refused `{command}`: {}: {}",
                args.name,
                code.name(),
                reply.message.as_str()
            ));
            // Under --json the reply also goes to stdout, as for an accepted request.
            Err(if args.json {
                refusal.with_stdout(text)
            } else {
                refusal
            })
        }
    }
}

/// The request of a command-line control command (values checked by [`params`]).
pub fn request_of(command: &CtlCommand) -> Result<ControlRequest, Failure> {
    let id = next_request_id();
    // The run is not known here: the daemon checks what depends on it (end time after now,
    // the checkpoint interval in time steps) with the same rule and words.
    let set = |setting: Setting, text: &str| -> Result<ControlRequest, Failure> {
        let p = params::find(setting);
        let v = p.parse(text, RunNow::UNKNOWN).map_err(Failure::rejected)?;
        Ok(p.request(id, v))
    };
    match command {
        CtlCommand::Status => Err(Failure::other("status is not a request")),
        CtlCommand::Pause => Ok(ControlRequest::new(id, Command::Pause)),
        CtlCommand::Resume => Ok(ControlRequest::new(id, Command::Resume)),
        CtlCommand::Checkpoint => Ok(ControlRequest::new(id, Command::Checkpoint)),
        CtlCommand::Rewind => Ok(ControlRequest::new(id, Command::Rewind)),
        CtlCommand::Stop => Ok(ControlRequest::new(id, Command::Stop)),
        CtlCommand::Step { count } => {
            let k = params::parse_step_count(count).map_err(Failure::rejected)?;
            Ok(ControlRequest::new(id, Command::Step).with_count(k))
        }
        CtlCommand::Set { what } => match what {
            SetCommand::WallVelocity { value } => set(Setting::WallVelocity, value),
            SetCommand::EndTime { value } => set(Setting::EndTime, value),
            SetCommand::AveragingFrom { value } => set(Setting::AveragingFrom, value),
            SetCommand::CheckpointEvery { value } => set(Setting::CheckpointEvery, value),
            SetCommand::RecordParticlesRate { value } => set(Setting::RecordParticlesRate, value),
            SetCommand::RecordFieldsRate { value } => set(Setting::RecordFieldsRate, value),
            SetCommand::PublishRate { stream, value } => {
                set(Setting::PublishRate(stream.stream()), value)
            }
        },
    }
}

fn state_name(code: u32) -> &'static str {
    RunState::from_code(code).map_or("unknown", RunState::name)
}

fn reply_text(reply: &ControlReply) -> String {
    let mut s = format!("ok: {}", reply.message.as_str());
    s.push_str(&format!(" (state {}", state_name(reply.state)));
    if reply.value.is_finite() {
        s.push_str(&format!(", value {}", reply.value));
    }
    s.push_str(")\n");
    s
}

fn reply_json(name: &str, command: &str, reply: &ControlReply) -> Value {
    let code = serde_json::to_value(reply.reply_code()).unwrap_or(Value::Null);
    json!({
        "daemon": name,
        "command": command,
        "code": code,
        "state": state_name(reply.state),
        "value": finite(reply.value),
        "message": reply.message.as_str(),
        "step": reply.header.step,
        "sim_time_s": finite(reply.header.sim_time_s),
    })
}

/// A status as one JSON object: the frame's fields (NaN as null), with `state` by name and the
/// daemon's name added.
pub fn status_json(name: &str, s: &StatusFrame) -> Value {
    let mut v = serde_json::to_value(s).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut v {
        m.insert("daemon".into(), json!(name));
        m.insert("state".into(), json!(s.run_state().name()));
        let targets: Vec<Value> = s
            .error_targets_in_use()
            .iter()
            .map(|t| {
                let name = lsc_shared::fields::CATALOGUE
                    .get(t.catalogue_index as usize)
                    .map_or("?", |e| e.name);
                let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
                json!({
                    "name": name,
                    "target": finite(t.target),
                    "current": finite(t.current),
                    "projected_wall_s": finite(t.projected_wall_s),
                })
            })
            .collect();
        m.insert("until_error".into(), Value::Array(targets));
        m.remove("error_targets");
        m.remove("error_target_count");
        m.insert("steady_state".into(), json!(s.steady_state_name()));
        m.remove("reserved_process");
        let p = progress(s);
        m.insert("percent_done".into(), finite(p.percent_done));
        m.insert("uptime_s".into(), finite(p.uptime_s));
        m.insert("checkpoint_age_s".into(), finite(p.checkpoint_age_s));
        m.insert("done_at_unix_s".into(), finite(p.done_at_unix_s));
    }
    v
}

/// A status in human lines.
pub fn status_text(name: &str, s: &StatusFrame) -> String {
    let n = format::significant;
    let mut lines = vec![
        format!(
            "daemon      {name} (pid {}, scene {})",
            s.pid,
            s.scene.as_str()
        ),
        format!("state       {}", s.run_state().name()),
        format!(
            "sim time    {} s of {} s (step {}, dt {} s)",
            n(s.header.sim_time_s, 5),
            n(s.end_time_s, 5),
            s.header.step,
            n(s.dt_s, 3)
        ),
        format!(
            "speed       {} steps/s over the last {} s of stepping, ETA {} (done at {}), {} threads",
            format::rate(s.steps_per_second),
            n(s.rate_window_s, 2),
            format::duration(s.eta_s),
            wall_clock::clock_time(progress(s).done_at_unix_s, wall_clock::unix_now()),
            s.threads
        ),
        format!(
            "process     started {} (up {}), CPU {} cores, memory {}, {} threads",
            wall_clock::clock_time(s.started_unix_s, wall_clock::unix_now()),
            format::duration(progress(s).uptime_s),
            n(s.cpu_cores, 2),
            format::bytes(s.memory_bytes),
            s.process_threads
        ),
        format!(
            "wall        {} m/s (set {} m/s)",
            format::fixed(s.wall_velocity_m_s, 4),
            format::fixed(s.target_wall_velocity_m_s, 4)
        ),
        format!(
            "grains      {} ({} spheres), {} contacts",
            s.grains, s.spheres, s.contacts
        ),
        format!(
            "energy      {} J kinetic, largest overlap {} % of the smaller radius",
            n(s.kinetic_energy_j, 3),
            n(100.0 * s.max_overlap_fraction, 2)
        ),
        format!(
            "averaging   from {} s, {} s averaged, {} samples",
            n(s.averaging_from_s, 4),
            n(s.averaged_time_s, 4),
            s.averaging_samples
        ),
        format!(
            "θx band     {} rad",
            format::with_error(s.theta_x_band_rad, s.theta_x_band_error_rad, 3)
        ),
        format!(
            "φ band      {}",
            format::with_error(s.packing_fraction_band, s.packing_fraction_band_error, 3)
        ),
        format!(
            "μ band      {}",
            format::with_error(
                s.friction_coefficient_band,
                s.friction_coefficient_band_error,
                3
            )
        ),
        format!(
            "steady      {}",
            match s.steady_state {
                1 => format!(
                    "yes: the halves of the window agree within {} standard errors",
                    n(s.steady_state_drift, 2)
                ),
                2 => format!(
                    "no: the halves of the window drift {} standard errors apart (it starts too early)",
                    n(s.steady_state_drift, 2)
                ),
                _ => "not yet judged (fewer than 4 batches)".to_string(),
            }
        ),
        format!(
            "rates       status {} Hz, fields {} Hz, particles {} Hz, recorded fields {} Hz, particles {} Hz",
            n(s.status_rate_hz, 2),
            n(s.fields_rate_hz, 2),
            n(s.particles_rate_hz, 2),
            n(s.record_fields_rate_hz, 2),
            n(s.record_particles_rate_hz, 2)
        ),
        format!(
            "checkpoint  every {} s (0: none), last at step {} ({})",
            n(s.checkpoint_every_s, 3),
            s.last_checkpoint_step,
            if s.last_checkpoint_unix_s.is_finite() {
                format!("{} ago", format::duration(progress(s).checkpoint_age_s))
            } else {
                "none written by this run yet".to_string()
            }
        ),
        format!(
            "recording   {}, {} events, {} free on its disk",
            if s.recording != 0 {
                format!("on, {}", format::bytes(s.recording_bytes))
            } else {
                "off".to_string()
            },
            s.events,
            format::bytes(s.free_disk_bytes)
        ),
    ];
    for (what, path) in [
        ("log file   ", s.log_path.as_str()),
        ("recording  ", s.recording_path.as_str()),
        ("checkpoint ", s.checkpoint_path.as_str()),
    ] {
        if !path.is_empty() {
            lines.push(format!("{what} {path}"));
        }
    }
    for t in s.error_targets_in_use() {
        let name = lsc_shared::fields::CATALOGUE
            .get(t.catalogue_index as usize)
            .map_or("?", |e| e.name);
        lines.push(format!(
            "until SE    {name}: {} now, target {}, {}",
            n(t.current, 3),
            n(t.target, 3),
            if t.projected_wall_s == 0.0 {
                "reached".to_string()
            } else {
                format!("projected in {}", format::duration(t.projected_wall_s))
            }
        ));
    }
    lines.push(String::new());
    lines.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_shared::protocol::FrameHeader;

    #[test]
    fn status_prints_state_by_name_in_text_and_json() {
        let s = StatusFrame {
            header: FrameHeader::new(1, 100, 1.5),
            state: RunState::Paused.code(),
            scene: lsc_shared::protocol::Text::new("demo"),
            ..StatusFrame::default()
        };
        let mut s = s;
        s.recording_path = lsc_shared::protocol::Text::new(
            "/home/researcher/.local/state/lsc/demo-20261217-045100.mcap",
        );
        s.checkpoint_path = lsc_shared::protocol::Text::new("/tmp/demo.checkpoint.json");
        let text = status_text("demo", &s);
        assert!(text.contains("state       paused"), "{text}");
        // Paths in full (the issue: they never appeared).
        assert!(
            text.contains(
                "recording   /home/researcher/.local/state/lsc/demo-20261217-045100.mcap"
            ),
            "{text}"
        );
        assert!(
            text.contains("checkpoint  /tmp/demo.checkpoint.json"),
            "{text}"
        );
        let v = status_json("demo", &s);
        assert_eq!(v["state"], "paused");
        assert_eq!(v["daemon"], "demo");
        assert_eq!(v["header"]["sim_time_s"], 1.5);
        assert!(v["kinetic_energy_j"].is_null());
        assert_eq!(v["checkpoint_path"], "/tmp/demo.checkpoint.json");
        assert!(v.get("memory_bytes").is_some() && v.get("reserved_process").is_none());
    }

    #[test]
    fn bad_values_are_refused_before_sending() {
        let e = request_of(&CtlCommand::Set {
            what: SetCommand::WallVelocity {
                value: "fast".into(),
            },
        })
        .expect_err("not a number");
        assert_eq!(e.exit, lsc_tui::failure::EXIT_REJECTED);
        assert!(e.message.contains("wall-velocity = \"fast\""), "{e}");
        let r = request_of(&CtlCommand::Step { count: "20".into() }).expect("step");
        assert_eq!((r.command, r.count), (Command::Step.code(), 20));
        let r = request_of(&CtlCommand::Rewind).expect("rewind");
        assert_eq!(r.command, Command::Rewind.code());
        // The daemon's rules (the issue: fields 0 refused here, status 0.1 passed).
        let rate = |stream, value: &str| {
            request_of(&CtlCommand::Set {
                what: SetCommand::PublishRate {
                    stream,
                    value: value.into(),
                },
            })
        };
        let r = rate(crate::args::RateStream::Fields, "0").expect("fields off");
        assert_eq!((r.value, r.count), (0.0, 2));
        let e = rate(crate::args::RateStream::Status, "0.1").expect_err("status 0.1");
        assert_eq!(
            e.message,
            "publish-rate status = 0.1 Hz: allowed 0.2 to 100 Hz (never off)"
        );
    }
}
