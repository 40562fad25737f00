//! Time averages of the coarse-grained fields with batch-means standard errors.
//!
//! A [`RunningAverage`] samples the simulation every K steps inside a window of simulated time
//! (the paper averages from 80 s to 100 s) and keeps
//!
//! * the running sum of every primary quantity, so the average of a field is the field derived
//!   from the averaged primary quantities (e.g. μ = ⟨τ⟩/⟨P⟩ per cell, v = ⟨ρv⟩/⟨ρ⟩), and
//! * for the error, consecutive *batches* of `batch_duration` seconds: when a batch is complete
//!   its derived fields are computed and folded into per-value running statistics (Welford), so
//!   memory does not grow with the run length. The standard error of a value is
//!   `s_B / √B` with `s_B` the standard deviation of its B batch values: valid when batches are
//!   longer than the correlation time, which a user checks by seeing the error settle as batches
//!   are added (and can cross-check by doubling `batch_duration`).
//!
//! * a finer time series of the headline scalars (one point per block of a few samples, halved
//!   when it grows long), for their integrated autocorrelation times τ_int by Sokal's automatic
//!   windowing and the batch length those ask for (≥ 10 τ_int).
//!
//! The value reported includes the samples of the batch in progress; the error uses complete
//! batches only (NaN until two are complete). Everything returned is plain `serde::Serialize`
//! data for the daemon's publisher and recorder.
//!
//! `settings` has the window and batch length, `statistics` the running sums and batch
//! statistics, `field_averages` what is reported ([`FieldAverages`], the fields JSON),
//! `steady_state` the drift check between the halves of the window, `series` the fine series of
//! the scalars, `autocorrelation` the estimator of τ_int, `checkpoint` the accumulated state a
//! checkpoint keeps.

mod autocorrelation;
mod checkpoint;
mod field_averages;
mod series;
mod settings;
mod statistics;
mod steady_state;

pub use autocorrelation::{
    CannotEstimate, IntegratedAutocorrelation, MAX_WINDOW_FRACTION, MIN_POINTS, WINDOW_FACTOR,
    integrated_autocorrelation_time,
};
pub use series::{
    AutocorrelationTimes, BATCH_LENGTH_IN_TAU, ESTIMATOR, SERIES_BLOCK_SAMPLES, SERIES_MAX_POINTS,
    ScalarAutocorrelation,
};

pub use checkpoint::AveragingState;
pub use field_averages::{
    AveragedScalar, AveragedValues, BatchSeries, FIELDS_FORMAT_VERSION, FieldAverages, RunInfo,
    ShapeCount,
};
pub use settings::AveragingSettings;
pub use steady_state::{HalfComparison, STEADY_STATE_LIMIT, SteadyState, SteadyVerdict};

use super::fields::{CoarseGrainer, DeriveSettings, Derived, Sample};
use super::grid::AnalysisError;
use crate::physics::Simulation;
use series::ScalarSeries;
use statistics::{PrimarySums, RunningStatistics, flatten};

/// Time averages of coarse-grained fields with batch-means errors.
#[derive(Debug, Clone)]
pub struct RunningAverage {
    grainer: CoarseGrainer,
    settings: AveragingSettings,
    derive: DeriveSettings,
    total: PrimarySums,
    batch: PrimarySums,
    /// Index of the batch in progress, counted from the first sample.
    batch_index: u64,
    batch_statistics: RunningStatistics,
    complete_batches: u64,
    first_sample_time: Option<f64>,
    last_sample_time: Option<f64>,
    last_sample: Option<Sample>,
    /// Names of the derived scalars, in the order of `scalar_batches` rows.
    scalar_names: Vec<&'static str>,
    /// Values of the derived scalars of each complete batch.
    scalar_batches: Vec<Vec<f64>>,
    /// The fine series of the derived scalars.
    series: ScalarSeries,
}

impl RunningAverage {
    /// Averages of what `grainer` computes, with `derive` for the derived fields.
    pub fn new(
        grainer: CoarseGrainer,
        settings: AveragingSettings,
        derive: DeriveSettings,
    ) -> Result<Self, AnalysisError> {
        settings.validate()?;
        Ok(Self {
            grainer,
            settings,
            derive,
            total: PrimarySums::default(),
            batch: PrimarySums::default(),
            batch_index: 0,
            batch_statistics: RunningStatistics::default(),
            complete_batches: 0,
            first_sample_time: None,
            last_sample_time: None,
            last_sample: None,
            scalar_names: Vec::new(),
            scalar_batches: Vec::new(),
            series: ScalarSeries::default(),
        })
    }

    /// The coarse-grainer.
    pub fn grainer(&self) -> &CoarseGrainer {
        &self.grainer
    }

    /// The sampling settings.
    pub fn settings(&self) -> &AveragingSettings {
        &self.settings
    }

    /// Whether a state after `step` steps at `time` s is due for a sample.
    pub(crate) fn is_due(&self, step: u64, time: f64) -> bool {
        step.is_multiple_of(self.settings.sample_every_steps)
            && time >= self.settings.start_time
            && time <= self.settings.end_time
    }

    /// Sample `sim` if it is due (call after every step); returns whether it sampled.
    pub fn observe(&mut self, sim: &dyn Simulation) -> bool {
        let stats = sim.stats();
        if !self.is_due(stats.steps, stats.time) {
            return false;
        }
        let contacts = if self.grainer.needs_contacts() {
            sim.contacts()
        } else {
            Vec::new()
        };
        let sample = self
            .grainer
            .sample(stats.time, sim.state(), sim.bodies(), &contacts);
        self.add(sample);
        true
    }

    /// Add a sample made by this average's coarse-grainer (ignored otherwise, or when its time
    /// is not finite or goes back in time).
    pub fn add(&mut self, sample: Sample) {
        if sample.values().len() != self.grainer.sample_len() || !sample.time.is_finite() {
            return;
        }
        if self.last_sample_time.is_some_and(|t| sample.time < t) {
            return;
        }
        let first = *self.first_sample_time.get_or_insert(sample.time);
        // Batch of this sample, by time since the first sample (a hair of tolerance so that
        // samples falling exactly on a boundary start the next batch despite rounding).
        let index = ((sample.time - first) / self.settings.batch_duration + 1e-9).floor();
        let index = if index.is_finite() && index >= 0.0 {
            index as u64
        } else {
            0
        };
        if index != self.batch_index {
            self.close_batch();
            self.batch_index = index;
        }
        self.total.add(sample.values());
        self.batch.add(sample.values());
        let (grainer, derive) = (&self.grainer, &self.derive);
        self.series.add(sample.time, sample.values(), |mean| {
            let scalars = grainer.derive(mean, derive).scalars;
            scalars.into_iter().map(|s| s.value).collect()
        });
        self.last_sample_time = Some(sample.time);
        self.last_sample = Some(Sample {
            values: Vec::new(),
            ..sample
        });
    }

    /// Fold the batch in progress into the error statistics.
    fn close_batch(&mut self) {
        if self.batch.samples == 0 {
            return;
        }
        let derived = self.grainer.derive(&self.batch.mean(), &self.derive);
        self.batch_statistics.add(&flatten(&derived));
        self.scalar_names = derived.scalars.iter().map(|s| s.name).collect();
        self.scalar_batches
            .push(derived.scalars.iter().map(|s| s.value).collect());
        self.complete_batches += 1;
        self.batch.clear();
    }

    /// Forget every sample (e.g. after the user changed the flow), keeping the settings.
    pub fn reset(&mut self) {
        self.total = PrimarySums::default();
        self.batch = PrimarySums::default();
        self.batch_index = 0;
        self.batch_statistics = RunningStatistics::default();
        self.complete_batches = 0;
        self.first_sample_time = None;
        self.last_sample_time = None;
        self.last_sample = None;
        self.scalar_batches.clear();
        self.series = ScalarSeries::default();
    }

    /// Batches complete so far (the errors use these).
    pub fn complete_batches(&self) -> u64 {
        self.complete_batches
    }

    /// Samples averaged so far.
    pub fn samples(&self) -> u64 {
        self.total.samples
    }

    /// The current averages with their standard errors.
    pub fn averages(&self) -> FieldAverages {
        let derived = if self.total.samples > 0 {
            self.grainer.derive(&self.total.mean(), &self.derive)
        } else {
            Derived::default()
        };
        let stats = &self.batch_statistics;
        let mut k = 0;
        let mut with_errors = |f: &super::fields::NamedValues| {
            let standard_error = (0..f.values.len())
                .map(|i| stats.standard_error(k + i))
                .collect();
            k += f.values.len();
            AveragedValues {
                name: f.name,
                unit: f.unit,
                value: f.values.clone(),
                standard_error,
            }
        };
        let cell_fields: Vec<AveragedValues> =
            derived.cell_fields.iter().map(&mut with_errors).collect();
        let y_profiles: Vec<AveragedValues> =
            derived.y_profiles.iter().map(&mut with_errors).collect();
        let z_profiles: Vec<AveragedValues> =
            derived.z_profiles.iter().map(&mut with_errors).collect();
        let scalars = derived
            .scalars
            .iter()
            .map(|s| {
                let e = stats.standard_error(k);
                k += 1;
                AveragedScalar {
                    name: s.name,
                    unit: s.unit,
                    value: s.value,
                    standard_error: e,
                }
            })
            .collect();
        let scalar_names: Vec<&'static str> = derived.scalars.iter().map(|s| s.name).collect();
        let autocorrelation = self
            .series
            .autocorrelation(&scalar_names, self.settings.batch_duration);
        let first = self.first_sample_time.unwrap_or(f64::NAN);
        let last = self.last_sample_time.unwrap_or(f64::NAN);
        FieldAverages {
            format_version: FIELDS_FORMAT_VERSION,
            run: None,
            grid: self.grainer.grid().clone(),
            requested: self.grainer.requested().fields().collect(),
            computed: self.grainer.selection().fields().collect(),
            settings: self.settings,
            derive: self.derive,
            samples: self.total.samples,
            complete_batches: self.complete_batches,
            first_sample_time: first,
            last_sample_time: last,
            averaged_time: if self.total.samples > 0 {
                last - first
            } else {
                0.0
            },
            last_sample: self.last_sample.clone(),
            cell_fields,
            y_profiles,
            z_profiles,
            scalars,
            steady_state: SteadyState::check(&self.scalar_names, &self.scalar_batches),
            batches: BatchSeries {
                names: self.scalar_names.clone(),
                values: self.scalar_batches.clone(),
            },
            autocorrelation,
        }
    }
}

#[cfg(test)]
mod tests;
