//! The averaging window and what is judged from it: the steady-state check (with
//! `--average-from auto` the window restarts while its halves drift apart) and the error goals
//! of `--until-error`, which end the run once its standard errors are reached.

use super::Loop;
use crate::args::ErrorGoals;
use lsc_engine::analysis::{RunningAverage, SteadyState, SteadyVerdict};
use lsc_shared::protocol::{ErrorTarget, EventKind};

/// The running averages of a run and how their window is set.
pub(super) struct Averaging {
    /// Running averages (`None`: not needed by this run).
    pub(super) averages: Option<RunningAverage>,
    /// Start of the averaging window, s (`None`: when the walls start, or 0 without a cell).
    pub(super) from: Option<f64>,
    /// Sampling interval of the averages, steps.
    pub(super) sample_every: Option<u64>,
    /// Batch length of the standard errors, s (`None`: 1 s).
    pub(super) batch_duration: Option<f64>,
    /// `--average-from auto`: restart the window at a batch boundary while the steady-state
    /// check finds it drifting.
    pub(super) auto: bool,
}

/// Where the error goals and the steady-state check stand.
pub(super) struct Goals {
    /// End the run once these standard errors are reached (`--until-error`; empty: never).
    pub(super) until_error: ErrorGoals,
    /// Complete batches of the averages when the goals were last looked at.
    batches: u64,
    /// Where each goal stands, as published.
    pub(super) progress: Vec<ErrorTarget>,
    /// The steady-state check of the last averages: verdict code and largest drift (SE).
    pub(super) steady_state: (u32, f64),
}

impl Goals {
    /// Nothing judged yet.
    pub(super) fn new(until_error: ErrorGoals) -> Self {
        Self {
            until_error,
            batches: 0,
            progress: Vec::new(),
            steady_state: (0, f64::NAN),
        }
    }

    /// The averages went back or restarted: nothing judged of them yet.
    pub(super) fn forget(&mut self) {
        self.batches = 0;
        self.progress.clear();
        self.steady_state = (0, f64::NAN);
    }
}

/// The steady-state verdict as the status frame carries it: (0 unknown, 1 steady, 2 drifting;
/// largest drift in standard errors).
pub(super) fn steady_state_code(st: &SteadyState) -> (u32, f64) {
    let code = match st.verdict {
        SteadyVerdict::Unknown => 0,
        SteadyVerdict::Steady => 1,
        SteadyVerdict::Drifting => 2,
    };
    (code, st.largest_drift)
}

impl Loop {
    /// Open the averaging window afresh at simulated time `from`, s.
    pub(super) fn restart_averages(&mut self, from: f64) -> Result<(), String> {
        let w = &self.averaging;
        let a = lsc_engine::analysis::all_fields_average(
            &self.run.scene,
            self.run.sim.as_ref(),
            from,
            w.sample_every,
            w.batch_duration,
        )
        .map_err(|e| e.to_string())?;
        self.averaging.averages = Some(a);
        self.publisher.averages_restarted();
        Ok(())
    }

    /// With `--until-error`: after each complete batch of the averages, update where every goal
    /// stands and end the run (at this step) once all are reached. Batches close at fixed
    /// simulated times, so where the run ends does not depend on the wall clock.
    pub(super) fn check_error_goals(&mut self) {
        if (self.goals.until_error.0.is_empty() && !self.averaging.auto) || self.phase.finished {
            return;
        }
        let Some(a) = self.averaging.averages.as_ref() else {
            return;
        };
        let batches = a.complete_batches();
        if batches == self.goals.batches {
            return;
        }
        self.goals.batches = batches;
        let averages = a.averages();
        self.goals.steady_state = steady_state_code(&averages.steady_state);
        if self.averaging.auto && averages.steady_state.verdict == SteadyVerdict::Drifting {
            let t = self.run.sim.stats().time;
            let text = format!(
                "averaging window restarted at t = {t:.4} s: its halves drifted {:.2} standard errors apart (limit {}), so it started before steady state",
                averages.steady_state.largest_drift,
                lsc_engine::analysis::average::STEADY_STATE_LIMIT
            );
            match self.restart_averages(t) {
                Ok(()) => self.emit(EventKind::AveragingWindow, t, f64::NAN, text),
                Err(e) => self.emit_failure(e),
            }
            self.goals.batches = 0;
            return;
        }
        // Simulated seconds per wall second at the current pace.
        let pace = self.publisher.rate.rate() * self.run.sim.dt();
        self.goals.progress = self
            .goals
            .until_error
            .0
            .iter()
            .map(|goal| {
                let current = averages
                    .scalar(&goal.name)
                    .map_or(f64::NAN, |s| s.standard_error);
                // SE ∝ 1/√t: t_needed = t (SE / target)².
                let remaining =
                    averages.averaged_time * ((current / goal.target).powi(2) - 1.0).max(0.0);
                ErrorTarget {
                    catalogue_index: lsc_shared::fields::index_of(&goal.name).unwrap_or(0) as u32,
                    reserved: 0,
                    target: goal.target,
                    current,
                    projected_wall_s: if current <= goal.target {
                        0.0
                    } else if pace > 0.0 {
                        remaining / pace
                    } else {
                        f64::NAN
                    },
                }
            })
            .collect();
        let reached = self
            .goals
            .progress
            .iter()
            .all(|t| t.current.is_finite() && t.current <= t.target);
        if reached {
            let s = self.run.sim.stats();
            let text = self
                .goals
                .until_error
                .0
                .iter()
                .zip(&self.goals.progress)
                .map(|(g, t)| format!("{} ± {:.3e} (target {:.3e})", g.name, t.current, t.target))
                .collect::<Vec<_>>()
                .join(", ");
            self.emit(
                EventKind::EndTime,
                s.time,
                self.run.scene.time.until,
                format!(
                    "standard errors reached after {:.3} s of averaging ({batches} batches): {text}; the run ends at t = {:.6} s",
                    averages.averaged_time, s.time
                ),
            );
            self.run.scene.time.until = s.time;
            self.run.end_step = s.steps;
        }
    }
}
