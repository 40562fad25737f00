//! Carrying a sweep out on this machine: K runs at a time, each an `lscd run` daemon of its own
//! name (so `lsc attach NAME` shows it), with a progress line per run and for the whole sweep.
//!
//! SIGINT or SIGTERM to the sweep is passed on to its runs, which finish the step, close the
//! recording and write a checkpoint; running the same `lscd sweep` again carries on from there.
//! The runs die with the sweep however it ends (SIGKILL included: they are sent SIGTERM), so a
//! later sweep finds their names free and their checkpoints written. A run killed under a live
//! sweep is interrupted, not failed: the next sweep resumes it. A run whose daemon halts on a
//! guard trip (it would wait for an operator) is stopped and marked failed.

use super::attempt::{self, Unfinished};
use super::watch::StatusWatch;
use super::{RunFailure, RunProgress, Sweep};
use crate::error::CommandError;
use lsc_shared::format::duration;
use lsc_shared::protocol::{RunState, StatusFrame};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How a sweep is carried out here.
#[derive(Debug, Clone)]
pub struct LocalOptions {
    /// Runs at a time.
    pub jobs: usize,
    /// Worker threads per run.
    pub threads: usize,
    /// Wall time between progress reports.
    pub progress_every: Duration,
    /// Start failed runs again instead of skipping them.
    pub retry_failed: bool,
    /// The `lscd` executable the runs are started with.
    pub lscd: PathBuf,
}

/// How a sweep (or the part of it asked for) ended.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepOutcome {
    /// Runs done (now or before).
    pub done: usize,
    /// Runs failed.
    pub failed: usize,
    /// Runs left unfinished because the sweep was interrupted.
    pub interrupted: usize,
}

struct Running {
    run: usize,
    child: Child,
    started: Instant,
    /// Simulated time the attempt started from, s.
    from_time: f64,
    /// Set once the daemon was told to stop because it halted.
    halted: Option<String>,
    /// Where this attempt's output starts in `run.log`, bytes.
    log_start: u64,
}

/// Set by SIGINT/SIGTERM.
fn stop_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let set = flag.clone();
    std::thread::spawn(move || {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        rt.block_on(async move {
            use tokio::signal::unix::{SignalKind, signal};
            let (Ok(mut int), Ok(mut term)) = (
                signal(SignalKind::interrupt()),
                signal(SignalKind::terminate()),
            ) else {
                return;
            };
            loop {
                tokio::select! {
                    _ = int.recv() => {},
                    _ = term.recv() => {},
                }
                set.store(true, Ordering::SeqCst);
            }
        });
    });
    flag
}

fn terminate(child: &Child) {
    // SIGTERM: the daemon finishes its step, closes the recording and writes a checkpoint.
    // SAFETY: kill(2) with a pid we spawned and still hold (not yet reaped).
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
}

impl Sweep {
    /// Carry out the runs `selection` (all when None) of the sweep, `options.jobs` at a time,
    /// skipping done runs and resuming interrupted ones.
    pub fn run_here(
        &self,
        options: &LocalOptions,
        selection: Option<&[usize]>,
    ) -> Result<SweepOutcome, CommandError> {
        let all: Vec<usize> = (0..self.manifest.runs.len()).collect();
        let selection = selection.unwrap_or(&all);
        let stop = stop_flag();
        let mut watch = StatusWatch::new();
        let mut outcome = SweepOutcome::default();
        let mut queue: Vec<usize> = Vec::new();
        for &k in selection {
            match self.files(k).progress() {
                RunProgress::Done { .. } => {
                    outcome.done += 1;
                    lsc_shared::note!("lscd sweep: {}: done before, kept", self.name(k));
                }
                RunProgress::Failed { reason } if !options.retry_failed => {
                    outcome.failed += 1;
                    lsc_shared::note!(
                        "lscd sweep: {}: failed before ({reason}); skipped (--retry-failed starts it again)",
                        self.name(k)
                    );
                }
                RunProgress::Failed { .. } => {
                    let _ = std::fs::remove_file(self.files(k).failed());
                    queue.push(k);
                }
                _ => queue.push(k),
            }
        }
        queue.reverse(); // pop() takes them in manifest order
        let mut running: Vec<Running> = Vec::new();
        // Measured wall time over the `lscd presets` estimate, from the runs of this sweep.
        let mut speed = EstimateCalibration::default();
        let started = Instant::now();
        let mut last_report = Instant::now() - options.progress_every;
        let mut told_to_stop = false;
        while !queue.is_empty() || !running.is_empty() {
            let stopping = stop.load(Ordering::SeqCst);
            while !stopping && running.len() < options.jobs.max(1) {
                let Some(k) = queue.pop() else { break };
                running.push(self.start(k, options)?);
            }
            // Reap finished runs.
            let mut i = 0;
            while i < running.len() {
                match running[i].child.try_wait() {
                    Ok(Some(status)) => {
                        let r = running.remove(i);
                        watch.forget(self.name(r.run));
                        self.finish(r, status, &mut outcome, &mut speed, stopping);
                    }
                    _ => i += 1,
                }
            }
            if stopping && !told_to_stop {
                told_to_stop = true;
                for r in &running {
                    terminate(&r.child);
                }
                queue.clear();
                lsc_shared::note!(
                    "lscd sweep: interrupted: the running runs write their checkpoints; run the same command again to carry on"
                );
            }
            // Halted daemons wait for an operator: stop them, the run has failed.
            for r in &mut running {
                if r.halted.is_none()
                    && let Some(s) = watch.status(self.name(r.run))
                    && RunState::from_code(s.state) == Some(RunState::Halted)
                {
                    r.halted = Some("halted by the stability guard (see run.log)".into());
                    terminate(&r.child);
                }
            }
            if last_report.elapsed() >= options.progress_every && !running.is_empty() {
                last_report = Instant::now();
                lsc_shared::console::print_err(
                    &self.progress_report(&running, &queue, &outcome, &mut watch, &speed, options),
                );
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        if stop.load(Ordering::SeqCst) {
            outcome.interrupted = selection.len() - outcome.done - outcome.failed;
        }
        lsc_shared::note!(
            "lscd sweep: {} done, {} failed, {} interrupted of {} in {}; results in {}",
            outcome.done,
            outcome.failed,
            outcome.interrupted,
            selection.len(),
            duration(started.elapsed().as_secs_f64()),
            self.dir.display()
        );
        Ok(outcome)
    }

    fn name(&self, k: usize) -> &str {
        &self.manifest.runs[k].name
    }

    fn start(&self, k: usize, options: &LocalOptions) -> Result<Running, CommandError> {
        let files = self.files(k);
        let from_time = match files.progress() {
            RunProgress::Resumable { time } => time,
            RunProgress::Incomplete {
                checkpoint_time, ..
            } => checkpoint_time.unwrap_or(0.0),
            _ => 0.0,
        };
        let args = self.run_arguments(k, options.threads);
        if let Err(e) = files.keep_failure_room() {
            lsc_shared::note!(
                "lscd sweep: {}: cannot keep room for failed.json ({}: {e}); if the disk fills, a failure may be told only here",
                self.name(k),
                files.failure_room().display()
            );
        }
        let log_start = attempt::log_length(&files.log());
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(files.log())
            .map_err(|e| {
                CommandError::failed(format!("cannot write {}: {e}", files.log().display()))
            })?;
        let err = log
            .try_clone()
            .map_err(|e| CommandError::failed(e.to_string()))?;
        let mut command = Command::new(&options.lscd);
        command
            .args(&args)
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(err);
        let child = attempt::spawn_owned(&mut command).map_err(|e| {
            CommandError::failed(format!("cannot start {}: {e}", options.lscd.display()))
        })?;
        lsc_shared::note!(
            "lscd sweep: {}: {} ({} thread{}; `lsc attach {}` to watch; log {})",
            self.name(k),
            if from_time > 0.0 {
                format!("resuming from t = {from_time:.3} s")
            } else {
                "starting".to_string()
            },
            options.threads,
            if options.threads == 1 { "" } else { "s" },
            self.name(k),
            files.log().display()
        );
        Ok(Running {
            run: k,
            child,
            started: Instant::now(),
            from_time,
            halted: None,
            log_start,
        })
    }

    fn finish(
        &self,
        r: Running,
        status: std::process::ExitStatus,
        outcome: &mut SweepOutcome,
        speed: &mut EstimateCalibration,
        stopping: bool,
    ) {
        let files = self.files(r.run);
        // The attempt is over: the room kept for its failure is free for failed.json.
        files.release_failure_room();
        let wall = r.started.elapsed().as_secs_f64();
        let lines = attempt::attempt_lines(&files.log(), r.log_start);
        let done = matches!(files.progress(), RunProgress::Done { .. });
        if done && status.success() && r.halted.is_none() {
            outcome.done += 1;
            let end = self.scenes[r.run].time.until;
            let fraction = ((end - r.from_time) / end).clamp(0.0, 1.0);
            speed.add(wall, self.estimated_wall_seconds(r.run) * fraction);
            lsc_shared::note!(
                "lscd sweep: {}: done in {} (fields {})",
                self.name(r.run),
                duration(wall),
                files.fields().display()
            );
            return;
        }
        let ending = match r.halted {
            Some(halted) => Unfinished::Failed(halted),
            None if stopping => {
                lsc_shared::note!(
                    "lscd sweep: {}: stopped ({status}); resumes from its checkpoint next time",
                    self.name(r.run)
                );
                return;
            }
            None => attempt::unfinished(&lines, status),
        };
        match ending {
            Unfinished::Interrupted(how) => {
                outcome.interrupted += 1;
                lsc_shared::note!(
                    "lscd sweep: {}: interrupted ({how}); {}",
                    self.name(r.run),
                    match files.checkpoint_time() {
                        Some(t) =>
                            format!("the next sweep resumes it from its checkpoint at t = {t:.3} s"),
                        None => "the next sweep starts it afresh (no checkpoint yet)".into(),
                    }
                );
            }
            Unfinished::NameTaken(reason) => {
                outcome.interrupted += 1;
                lsc_shared::note!(
                    "lscd sweep: {}: not started: {reason}; left as it was for a later sweep",
                    self.name(r.run)
                );
            }
            Unfinished::Failed(reason) => {
                outcome.failed += 1;
                let failure = RunFailure {
                    exit_status: status.code(),
                    reason: reason.clone(),
                    log_tail: attempt::tail(&lines),
                };
                lsc_shared::note!("lscd sweep: {}: failed: {reason}", self.name(r.run));
                if let Err(e) = crate::service::state_files::write_json_atomically(
                    &files.failed(),
                    &failure,
                    crate::service::state_files::DEFAULT_FILE_MODE,
                ) {
                    lsc_shared::note!(
                        "lscd sweep: {}: {e}: the failure is recorded only here; the run is not done, and the next sweep resumes it from its checkpoint",
                        self.name(r.run)
                    );
                    for line in &failure.log_tail {
                        lsc_shared::note!("  {line}");
                    }
                }
            }
        }
    }

    fn progress_report(
        &self,
        running: &[Running],
        queue: &[usize],
        outcome: &SweepOutcome,
        watch: &mut StatusWatch,
        speed: &EstimateCalibration,
        options: &LocalOptions,
    ) -> String {
        let mut lines = String::new();
        let mut remaining: Vec<f64> = Vec::new();
        for r in running {
            let name = self.name(r.run);
            let status = watch.status(name);
            let (line, left) = match status {
                Some(s) => run_line(name, &s),
                None => (
                    format!("  {name}: starting"),
                    self.estimated_wall_seconds(r.run) * speed.factor(),
                ),
            };
            lines.push_str(&line);
            lines.push('\n');
            remaining.push(left);
        }
        let queued: Vec<f64> = queue
            .iter()
            .rev()
            .map(|&k| self.estimated_wall_seconds(k) * speed.factor())
            .collect();
        let eta = schedule_span(&remaining, &queued, options.jobs.max(1));
        format!(
            "sweep: {} done · {} running · {} queued{} · ETA {}\n{lines}",
            outcome.done,
            running.len(),
            queue.len(),
            if outcome.failed > 0 {
                format!(" · {} failed", outcome.failed)
            } else {
                String::new()
            },
            duration(eta)
        )
    }
}

/// A run's progress line and its remaining wall seconds.
fn run_line(name: &str, s: &StatusFrame) -> (String, f64) {
    let (time, end) = (s.header.sim_time_s, s.end_time_s);
    let state = RunState::from_code(s.state).map_or("?", |st| st.name());
    let eta = if s.eta_s.is_finite() {
        s.eta_s
    } else {
        f64::NAN
    };
    (
        format!(
            "  {name}: {state} t = {time:.3} / {end} s ({:.0} %) · {:.0} steps/s · ETA {}",
            100.0 * time / end,
            s.steps_per_second,
            duration(eta)
        ),
        if eta.is_finite() { eta } else { 0.0 },
    )
}

/// Wall seconds until all work is done when `running` (remaining seconds each) occupy the first
/// slots of `jobs` and `queued` runs (in start order) take the earliest free slot.
pub fn schedule_span(running: &[f64], queued: &[f64], jobs: usize) -> f64 {
    let mut slots: Vec<f64> = running.to_vec();
    slots.resize(jobs.max(running.len()), 0.0);
    for &q in queued {
        let (i, _) = slots
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .expect("at least one slot");
        slots[i] += q;
    }
    slots.into_iter().fold(0.0, f64::max)
}

/// The ratio of measured to estimated wall time over the runs finished so far.
#[derive(Debug, Default)]
struct EstimateCalibration {
    measured: f64,
    estimated: f64,
}

impl EstimateCalibration {
    fn add(&mut self, measured: f64, estimated: f64) {
        if measured.is_finite() && estimated.is_finite() && estimated > 0.0 {
            self.measured += measured;
            self.estimated += estimated;
        }
    }

    /// Measured over estimated (1 before the first run is done).
    fn factor(&self) -> f64 {
        if self.estimated > 0.0 {
            self.measured / self.estimated
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_eta_fills_the_earliest_free_slot() {
        // Two slots busy for 10 s and 4 s; queued 5 s and 3 s: the 5 s run goes after the 4 s
        // one (done at 9 s), the 3 s one after that (12 s) or after the 10 s one (13 s): 12 s.
        assert_eq!(schedule_span(&[10.0, 4.0], &[5.0, 3.0], 2), 12.0);
        // Free slots first.
        assert_eq!(schedule_span(&[], &[5.0, 3.0, 2.0], 3), 5.0);
        assert_eq!(schedule_span(&[], &[5.0, 3.0, 2.0], 1), 10.0);
    }
}
