//! When and how often a running average samples, and the batch length of its error estimate.

use super::super::grid::AnalysisError;
use serde::Serialize;

/// When and how often to sample, and the batch length of the error estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AveragingSettings {
    /// Samples are taken from this simulated time on, s (paper: 80 s).
    pub start_time: f64,
    /// … and up to this time, s (paper: 100 s); `f64::INFINITY` averages until the run ends.
    pub end_time: f64,
    /// A sample every this many steps (at least 1), K.
    pub sample_every_steps: u64,
    /// Length of one batch of the batch-means error, s (longer than the correlation time of the
    /// fields; at least 10 batches in the window give a usable error).
    pub batch_duration: f64,
}

impl Default for AveragingSettings {
    /// From t = 0 on, a sample every 200 steps, batches of 1 s. At the paper's dt ≈ 2e-5 s that
    /// is a sample every 4 ms, 5000 samples in its 20 s window: far more than the independent
    /// ones (the flow decorrelates in about d_p/V ≈ 0.2 s), at about 2–4 % of the step time for
    /// every field (measured on the bench bed).
    fn default() -> Self {
        Self {
            start_time: 0.0,
            end_time: f64::INFINITY,
            sample_every_steps: 200,
            batch_duration: 1.0,
        }
    }
}

impl AveragingSettings {
    /// Check the settings.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if !self.start_time.is_finite() {
            return Err(AnalysisError::new(
                "average.start_time",
                self.start_time,
                "a finite time (s)",
            ));
        }
        if self.end_time.is_nan() || self.end_time <= self.start_time {
            return Err(AnalysisError::new(
                "average.end_time",
                self.end_time,
                "a time after start_time (s), or infinity",
            ));
        }
        if self.sample_every_steps == 0 {
            return Err(AnalysisError::new(
                "average.sample_every_steps",
                self.sample_every_steps,
                "at least 1",
            ));
        }
        if !(self.batch_duration.is_finite() && self.batch_duration > 0.0) {
            return Err(AnalysisError::new(
                "average.batch_duration",
                self.batch_duration,
                "a finite duration > 0 (s)",
            ));
        }
        Ok(())
    }
}
