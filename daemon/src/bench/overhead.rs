//! `lscd bench --daemon`: the cost of the live services and the recording. The same sheared
//! cell is run from the same settled state for the same steps, alternately headless (with the
//! same running averages) and as a daemon publishing at the default rates and recording to MCAP;
//! the throughput ratio of the medians is the overhead figure (target: at least 97 %).

use crate::error::CommandError;
use crate::run::{RunArgs, load_scene};
use crate::service::state_files::{SETTLED_STATE_KIND, SettledState, write_json_atomically};
use lsc_engine::scene::{BuildOptions, build};
use serde::Serialize;
use std::path::PathBuf;

/// Figures of `lscd bench --daemon` (`--json` prints this).
#[derive(Debug, Clone, Serialize)]
pub struct OverheadReport {
    /// Preset benchmarked.
    pub preset: String,
    /// Steps per run.
    pub steps: u64,
    /// Worker threads.
    pub threads: usize,
    /// Steps per second of each headless run.
    pub headless_rates: Vec<f64>,
    /// Steps per second of each daemon run (services at default rates + recording).
    pub daemon_rates: Vec<f64>,
    /// Median steps per second headless.
    pub headless_steps_per_second: f64,
    /// Median steps per second as a daemon.
    pub daemon_steps_per_second: f64,
    /// Daemon throughput over headless throughput (medians).
    pub throughput_ratio: f64,
    /// Process CPU seconds per step, headless, per run (from /proc/self/stat; 10 ms ticks):
    /// less sensitive than wall time to other load on the machine.
    pub headless_cpu_per_step: Vec<f64>,
    /// The same for the daemon runs (the recorder and control threads included).
    pub daemon_cpu_per_step: Vec<f64>,
    /// Headless CPU per step over daemon CPU per step (medians): the overhead in CPU terms.
    pub cpu_ratio: f64,
    /// Size of the last recording, bytes.
    pub recording_bytes: u64,
}

/// CPU seconds (user + system) this process has used, from /proc/self/stat (Linux; NaN elsewhere).
fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name (which is in parentheses and may hold spaces).
    let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else {
        return f64::NAN;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the whole line: 12 and 13 after the name.
    let ticks = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        f64::NAN
    } else {
        s[s.len() / 2]
    }
}

/// Settle `preset` for `settle` simulated seconds (walls started then), then time `repeats`
/// alternating headless and daemon runs of `steps` steps each from that state.
pub fn daemon_overhead(
    preset: &str,
    settle: f64,
    steps: u64,
    repeats: usize,
    threads: Option<u32>,
) -> Result<OverheadReport, CommandError> {
    let fail = CommandError::Failed;
    let scene = load_scene(None, Some(preset))?;
    let dir = std::env::temp_dir().join(format!("lscd-bench-daemon-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
    let built = build(&scene, BuildOptions::default())
        .map_err(|e| CommandError::bad_input(format!("scene: {e}")))?;
    let mut sim = built.simulation;
    let mut schedule = built.schedule;
    let dt = sim.dt();
    let settle_steps = (settle / dt).round() as u64;
    for k in 0..settle_steps {
        sim.step().map_err(|t| fail(t.to_string()))?;
        if k % 64 == 0
            && let Some(s) = schedule.as_mut()
        {
            s.update(sim.as_mut()).map_err(fail)?;
        }
    }
    let settled = SettledState {
        kind: SETTLED_STATE_KIND.to_string(),
        scene: scene.name.clone(),
        time: sim.stats().time,
        snapshot: sim.snapshot(),
    };
    let settled_path = dir.join("settled.json");
    write_json_atomically(
        &settled_path,
        &settled,
        crate::service::state_files::DEFAULT_FILE_MODE,
    )
    .map_err(fail)?;
    // Whole steps from the run's start: until lands a quarter step before the last one.
    let until = (settle_steps + steps) as f64 * dt - 0.25 * dt;
    let base = RunArgs {
        preset: Some(preset.to_string()),
        start_from: Some(settled_path),
        until: Some(until),
        threads,
        average_from: Some(crate::args::AverageFrom::At(0.0)),
        checkpoint: Some(dir.join("checkpoint.json")),
        ..RunArgs::default()
    };
    let mut headless = Vec::new();
    let mut daemon = Vec::new();
    let mut headless_cpu = Vec::new();
    let mut daemon_cpu = Vec::new();
    let mut recording_bytes = 0;
    for r in 0..repeats {
        let cpu0 = process_cpu_seconds();
        let outcome = crate::run::run(RunArgs {
            headless: true,
            fields_out: Some(dir.join("fields.json")),
            ..base.clone()
        })?;
        headless.push(outcome.steps as f64 / outcome.wall_seconds);
        headless_cpu.push((process_cpu_seconds() - cpu0) / outcome.steps as f64);
        let record: PathBuf = dir.join(format!("run{r}.mcap"));
        let _ = std::fs::remove_file(&record);
        let cpu0 = process_cpu_seconds();
        let outcome = crate::run::run(RunArgs {
            name: Some(format!("bench-{}", std::process::id())),
            record: Some(record.clone()),
            ..base.clone()
        })?;
        daemon.push(outcome.steps as f64 / outcome.wall_seconds);
        daemon_cpu.push((process_cpu_seconds() - cpu0) / outcome.steps as f64);
        recording_bytes = std::fs::metadata(&record).map(|m| m.len()).unwrap_or(0);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let h = median(&headless);
    let d = median(&daemon);
    Ok(OverheadReport {
        preset: preset.to_string(),
        steps,
        threads: threads.map(|t| t as usize).unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        }),
        headless_rates: headless,
        daemon_rates: daemon,
        headless_steps_per_second: h,
        daemon_steps_per_second: d,
        throughput_ratio: d / h,
        cpu_ratio: median(&headless_cpu) / median(&daemon_cpu),
        headless_cpu_per_step: headless_cpu,
        daemon_cpu_per_step: daemon_cpu,
        recording_bytes,
    })
}

impl std::fmt::Display for OverheadReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let rounded = |v: &[f64]| v.iter().map(|x| x.round()).collect::<Vec<_>>();
        writeln!(
            f,
            "preset {} · {} steps per run · {} threads · {} runs each, alternating",
            self.preset,
            self.steps,
            self.threads,
            self.headless_rates.len()
        )?;
        writeln!(
            f,
            "headless (same averages):          {:>9.0} steps/s (runs: {:?})",
            self.headless_steps_per_second,
            rounded(&self.headless_rates)
        )?;
        writeln!(
            f,
            "daemon (services + MCAP recording): {:>9.0} steps/s (runs: {:?})",
            self.daemon_steps_per_second,
            rounded(&self.daemon_rates)
        )?;
        writeln!(
            f,
            "throughput ratio {:.3} (target >= 0.97) · CPU per step ratio {:.3} (headless / daemon; \
             less sensitive to other load) · recording {:.1} KiB",
            self.throughput_ratio,
            self.cpu_ratio,
            self.recording_bytes as f64 / 1024.0
        )
    }
}
