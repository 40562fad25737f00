//! A fine time series of the headline scalars inside the averaging window, for their integrated
//! autocorrelation times, in bounded memory.
//!
//! Deriving the scalars costs about as much as the sample itself (on the reduced study's sphere
//! cell, 50 × 81 cells, 2761 contacts: 15.3 ms against 13.4 ms; `engine/tests/analysis_cost.rs`),
//! so a point is not one sample but a *block* of [`SERIES_BLOCK_SAMPLES`] consecutive samples:
//! the scalars derived from the block's mean primary values, as a batch's are from its own (so a
//! point is a short batch, and its series has the correlations the batch means have). At the
//! default sampling (every 200 steps) a block is 4–11 ms of simulated time (dt 5e-6 to 1.4e-5
//! s): on the reduced study's sphere cell (7.7 ms blocks) the band's τ_int came out 11–36 ms
//! where estimated (`docs/daemon.md`). A block comparable to τ_int biases it up (conservative):
//! by about 20 % at τ_int = 1.5 blocks, 7 % at 5 blocks (for an exponential decay).
//!
//! When the series reaches [`SERIES_MAX_POINTS`] points it is halved: neighbouring points are
//! averaged pairwise and each later point spans twice as many blocks. Deterministic (the same
//! samples give the same bits), and the estimate survives it: τ_int in seconds does not depend
//! on the spacing as long as the spacing stays below τ_int, and a halved series keeps at least
//! half the cap.

use super::autocorrelation::{
    CannotEstimate, IntegratedAutocorrelation, MAX_WINDOW_FRACTION, MIN_POINTS, WINDOW_FACTOR,
    integrated_autocorrelation_time,
};
use super::statistics::PrimarySums;
use crate::analysis::grid::AnalysisError;
use serde::Serialize;

/// Samples per block, the finest point of the series.
pub const SERIES_BLOCK_SAMPLES: u64 = 4;

/// Points per scalar at which the series is halved (pair-averaged): at most this many rows of
/// ~17 scalars in memory and in a checkpoint (about 2.5 MB of JSON), and an estimate costing at
/// most N²/10 multiply-adds per scalar.
pub const SERIES_MAX_POINTS: usize = 8192;

/// Batches should be at least this many τ_int long: for an exponential decay the batch means
/// then understate the variance of the mean by about τ_int/b = 10 % (the error by 5 %).
pub const BATCH_LENGTH_IN_TAU: f64 = 10.0;

/// Name of the estimator, as written into the fields JSON.
pub const ESTIMATOR: &str = "Sokal automatic windowing (c = 5), Madras-Sokal standard error";

/// Most halvings a series may have undergone (far beyond any run: 2^40 blocks per point).
const MAX_HALVINGS: u32 = 40;

/// The fine series of the headline scalars and the block and point in progress.
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub(super) struct ScalarSeries {
    /// Primary sums of the block in progress.
    pub(super) block: PrimarySums,
    /// Blocks per point: 2^(halvings so far); 0 or 1 before the first halving.
    pub(super) blocks_per_point: u64,
    /// Sum of the finite scalar values of the blocks of the point in progress, and their count,
    /// scalar by scalar.
    pub(super) pending_sum: Vec<f64>,
    pub(super) pending_count: Vec<u64>,
    /// Blocks in the point in progress.
    pub(super) pending_blocks: u64,
    /// Complete points, one row of the scalars each, in time order (NaN: undefined in every
    /// block of the point).
    #[serde(with = "super::checkpoint::nullable_rows")]
    pub(super) points: Vec<Vec<f64>>,
    /// Samples in the complete points.
    pub(super) samples: u64,
    /// Time of the first sample and of the last sample of the complete points, s.
    pub(super) first_time: Option<f64>,
    pub(super) last_time: Option<f64>,
}

impl ScalarSeries {
    fn blocks_per_point(&self) -> u64 {
        self.blocks_per_point.max(1)
    }

    /// Add a sample at `time` with primary `values`; `scalars` derives the headline scalars of
    /// a block's mean primary values.
    pub(super) fn add(&mut self, time: f64, values: &[f64], scalars: impl Fn(&[f64]) -> Vec<f64>) {
        if self.block.samples == 0 && self.pending_blocks == 0 && self.first_time.is_none() {
            self.first_time = Some(time);
        }
        self.block.add(values);
        if self.block.samples < SERIES_BLOCK_SAMPLES {
            return;
        }
        let values = scalars(&self.block.mean());
        self.block.clear();
        if self.pending_sum.len() != values.len() {
            self.pending_sum = vec![0.0; values.len()];
            self.pending_count = vec![0; values.len()];
        }
        for (k, v) in values.into_iter().enumerate() {
            if v.is_finite() {
                self.pending_sum[k] += v;
                self.pending_count[k] += 1;
            }
        }
        self.pending_blocks += 1;
        if self.pending_blocks < self.blocks_per_point() {
            return;
        }
        let point = self
            .pending_sum
            .iter()
            .zip(&self.pending_count)
            .map(|(&s, &n)| if n > 0 { s / n as f64 } else { f64::NAN })
            .collect();
        self.points.push(point);
        self.samples += SERIES_BLOCK_SAMPLES * self.blocks_per_point();
        self.last_time = Some(time);
        self.pending_sum.iter_mut().for_each(|s| *s = 0.0);
        self.pending_count.iter_mut().for_each(|n| *n = 0);
        self.pending_blocks = 0;
        if self.points.len() >= SERIES_MAX_POINTS {
            self.halve();
        }
    }

    /// Average neighbouring points pairwise (the mean of the finite of the two) and double the
    /// blocks per point.
    fn halve(&mut self) {
        let mean = |a: f64, b: f64| match (a.is_finite(), b.is_finite()) {
            (true, true) => 0.5 * (a + b),
            (true, false) => a,
            (false, true) => b,
            (false, false) => f64::NAN,
        };
        self.points = self
            .points
            .chunks_exact(2)
            .map(|pair| {
                pair[0]
                    .iter()
                    .zip(&pair[1])
                    .map(|(&a, &b)| mean(a, b))
                    .collect()
            })
            .collect();
        self.blocks_per_point = 2 * self.blocks_per_point();
    }

    /// Spacing of the points, s: the mean sampling interval times the samples per point (NaN
    /// before two points).
    fn time_step(&self) -> f64 {
        match (self.first_time, self.last_time) {
            (Some(first), Some(last)) if self.points.len() >= 2 && self.samples >= 2 => {
                let per_point = (SERIES_BLOCK_SAMPLES * self.blocks_per_point()) as f64;
                (last - first) / (self.samples - 1) as f64 * per_point
            }
            _ => f64::NAN,
        }
    }

    /// τ_int of every scalar (named `names`, the columns) and the batch length they ask for,
    /// against the run's `batch_duration` (s).
    pub(super) fn autocorrelation(
        &self,
        names: &[&'static str],
        batch_duration: f64,
    ) -> AutocorrelationTimes {
        let dt = self.time_step();
        let scalars: Vec<ScalarAutocorrelation> = names
            .iter()
            .enumerate()
            .map(|(k, &name)| {
                let column: Vec<f64> = self
                    .points
                    .iter()
                    .filter_map(|row| row.get(k).copied())
                    .filter(|v| v.is_finite())
                    .collect();
                let undefined_points = self.points.len() - column.len();
                let estimate = if dt.is_finite() && dt > 0.0 {
                    integrated_autocorrelation_time(&column)
                } else {
                    Err(CannotEstimate::TooFewPoints)
                };
                ScalarAutocorrelation::new(name, estimate, dt, undefined_points, batch_duration)
            })
            .collect();
        let limiting = scalars
            .iter()
            .filter(|s| s.tau_int.is_finite())
            .max_by(|a, b| a.tau_int.total_cmp(&b.tau_int));
        let needed = limiting.map_or(f64::NAN, |s| s.batch_duration_needed);
        AutocorrelationTimes {
            estimator: ESTIMATOR,
            window_factor: WINDOW_FACTOR,
            min_points: MIN_POINTS,
            max_window_fraction: MAX_WINDOW_FRACTION,
            series_time_step: dt,
            samples_per_point: SERIES_BLOCK_SAMPLES * self.blocks_per_point(),
            points: self.points.len(),
            series_duration: dt * self.points.len() as f64,
            batch_length_in_tau: BATCH_LENGTH_IN_TAU,
            batch_duration,
            batch_duration_needed: needed,
            limited_by: limiting.map(|s| s.name),
            batches_long_enough: limiting.map(|_| batch_duration >= needed),
            scalars,
        }
    }

    /// Check a checkpoint's series against this average's layout (`sample_len` primary values,
    /// `scalars` headline scalars), naming the first bad field.
    pub(super) fn check(&self, sample_len: usize, scalars: usize) -> Result<(), AnalysisError> {
        let bad = |what: &str, value: &dyn std::fmt::Debug, allowed: String| {
            Err(AnalysisError::new(
                format!("averages.series.{what}"),
                format!("{value:?}"),
                allowed,
            ))
        };
        let b = &self.block;
        if !(b.sum.is_empty() || b.sum.len() == sample_len) {
            return bad(
                "block.sum",
                &b.sum.len(),
                format!("0 or {sample_len} values (the grid and fields of this scene)"),
            );
        }
        if let Some(k) = b.sum.iter().position(|v| !v.is_finite()) {
            return bad(
                &format!("block.sum[{k}]"),
                &b.sum[k],
                "a finite number".into(),
            );
        }
        if b.samples >= SERIES_BLOCK_SAMPLES || (b.sum.is_empty() && b.samples != 0) {
            return bad(
                "block.samples",
                &b.samples,
                format!("below {SERIES_BLOCK_SAMPLES}, 0 when its sum is empty"),
            );
        }
        let per_point = self.blocks_per_point();
        if !per_point.is_power_of_two() || per_point > 1 << MAX_HALVINGS {
            return bad(
                "blocks_per_point",
                &self.blocks_per_point,
                format!("0 or a power of two up to 2^{MAX_HALVINGS}"),
            );
        }
        if self.pending_blocks >= per_point {
            return bad(
                "pending_blocks",
                &self.pending_blocks,
                format!("below blocks_per_point = {per_point}"),
            );
        }
        for (what, n) in [
            ("pending_sum", self.pending_sum.len()),
            ("pending_count", self.pending_count.len()),
        ] {
            if n != 0 && n != scalars {
                return bad(
                    what,
                    &n,
                    format!("0 or {scalars} values (the headline scalars)"),
                );
            }
        }
        if self.pending_sum.len() != self.pending_count.len() {
            return bad(
                "pending_count",
                &self.pending_count.len(),
                format!("as many as pending_sum ({})", self.pending_sum.len()),
            );
        }
        if let Some(k) = self.pending_sum.iter().position(|v| !v.is_finite()) {
            let v = self.pending_sum[k];
            return bad(&format!("pending_sum[{k}]"), &v, "a finite number".into());
        }
        if let Some(k) = self
            .pending_count
            .iter()
            .position(|&n| n > self.pending_blocks)
        {
            return bad(
                &format!("pending_count[{k}]"),
                &self.pending_count[k],
                format!("at most pending_blocks = {}", self.pending_blocks),
            );
        }
        if self.points.len() >= SERIES_MAX_POINTS {
            return bad(
                "points",
                &self.points.len(),
                format!("below {SERIES_MAX_POINTS} points"),
            );
        }
        if let Some(k) = self.points.iter().position(|r| r.len() != scalars) {
            return bad(
                &format!("points[{k}]"),
                &self.points[k].len(),
                format!("{scalars} values (the headline scalars)"),
            );
        }
        let most = (self.points.len() as u64).saturating_mul(SERIES_BLOCK_SAMPLES * per_point);
        if self.samples > most {
            return bad(
                "samples",
                &self.samples,
                format!("at most points × samples per point = {most}"),
            );
        }
        for (what, t) in [
            ("first_time", self.first_time),
            ("last_time", self.last_time),
        ] {
            if t.is_some_and(|t| !t.is_finite()) {
                return bad(what, &t, "null or a finite time (s)".into());
            }
        }
        if let (Some(first), Some(last)) = (self.first_time, self.last_time)
            && last < first
        {
            return bad(
                "last_time",
                &last,
                format!("at least first_time = {first} s"),
            );
        }
        Ok(())
    }
}

/// The integrated autocorrelation times of the headline scalars from their fine series, and the
/// batch length they ask for (`autocorrelation` in the fields JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AutocorrelationTimes {
    /// The estimator, [`ESTIMATOR`].
    pub estimator: &'static str,
    /// Its window factor c (M ≥ c τ_int).
    pub window_factor: f64,
    /// Fewest points for an estimate.
    pub min_points: usize,
    /// Largest window, as a fraction of the points.
    pub max_window_fraction: f64,
    /// Spacing Δt of the series, s (NaN before two points).
    pub series_time_step: f64,
    /// Samples averaged into one point (a block, times 2 per halving).
    pub samples_per_point: u64,
    /// Points in the series, N.
    pub points: usize,
    /// T = N Δt, s.
    pub series_duration: f64,
    /// The rule: batches of at least this many τ_int.
    pub batch_length_in_tau: f64,
    /// The run's batch length, s.
    pub batch_duration: f64,
    /// The batch length the longest τ_int asks for, [`BATCH_LENGTH_IN_TAU`] × τ_int, s (NaN
    /// when no scalar is estimated).
    pub batch_duration_needed: f64,
    /// The scalar of the longest τ_int.
    pub limited_by: Option<&'static str>,
    /// Whether the run's batches are at least `batch_duration_needed` long (None: no estimate).
    pub batches_long_enough: Option<bool>,
    /// Per scalar, in the order of `scalars`.
    pub scalars: Vec<ScalarAutocorrelation>,
}

impl AutocorrelationTimes {
    /// The entry of scalar `name`.
    pub fn scalar(&self, name: &str) -> Option<&ScalarAutocorrelation> {
        self.scalars.iter().find(|s| s.name == name)
    }
}

/// τ_int of one headline scalar.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScalarAutocorrelation {
    /// The scalar's name.
    pub name: &'static str,
    /// Integrated autocorrelation time τ_int, s (NaN when not estimated).
    pub tau_int: f64,
    /// Its Madras–Sokal standard error, s.
    pub tau_int_error: f64,
    /// The window M, points (None when not estimated).
    pub window: Option<usize>,
    /// Points of the series where the scalar was undefined (left out, the gaps closed up).
    pub undefined_points: usize,
    /// Effective number of independent samples of the series, N_eff = T/(2 τ_int).
    pub effective_samples: f64,
    /// Batch length this τ_int asks for, [`BATCH_LENGTH_IN_TAU`] × τ_int, s.
    pub batch_duration_needed: f64,
    /// Whether the run's batches are at least that long (None when not estimated).
    pub batches_long_enough: Option<bool>,
    /// Why there is no estimate (None when there is one).
    pub not_estimated: Option<CannotEstimate>,
}

impl ScalarAutocorrelation {
    fn new(
        name: &'static str,
        estimate: Result<IntegratedAutocorrelation, CannotEstimate>,
        dt: f64,
        undefined_points: usize,
        batch_duration: f64,
    ) -> Self {
        match estimate {
            Ok(e) => {
                let tau = e.tau_steps * dt;
                let needed = BATCH_LENGTH_IN_TAU * tau;
                Self {
                    name,
                    tau_int: tau,
                    tau_int_error: e.standard_error_steps * dt,
                    window: Some(e.window),
                    undefined_points,
                    effective_samples: e.effective_samples(),
                    batch_duration_needed: needed,
                    batches_long_enough: Some(batch_duration >= needed),
                    not_estimated: None,
                }
            }
            Err(reason) => Self {
                name,
                tau_int: f64::NAN,
                tau_int_error: f64::NAN,
                window: None,
                undefined_points,
                effective_samples: f64::NAN,
                batch_duration_needed: f64::NAN,
                batches_long_enough: None,
                not_estimated: Some(reason),
            },
        }
    }
}
