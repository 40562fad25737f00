//! What a running average has accumulated, for checkpoints, and continuing from it.

use super::RunningAverage;
use super::series::ScalarSeries;
use super::statistics::{PrimarySums, RunningStatistics, flatten};
use crate::analysis::grid::AnalysisError;
use serde::Serialize;

/// A length as a refusal prints it: `N values`.
struct ValueCount(usize);

impl std::fmt::Debug for ValueCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} values", self.0)
    }
}

/// What a [`RunningAverage`] has accumulated, for checkpoints: the window start, the sums and
/// the batch statistics (the grid and the rest of the settings come from the scene).
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct AveragingState {
    /// Start of the averaging window, s.
    pub start_time: f64,
    pub(super) total: PrimarySums,
    pub(super) batch: PrimarySums,
    pub(super) batch_index: u64,
    pub(super) batch_statistics: RunningStatistics,
    pub(super) complete_batches: u64,
    pub(super) first_sample_time: Option<f64>,
    pub(super) last_sample_time: Option<f64>,
    /// Values of the headline scalars batch by batch, for the steady-state check (absent in
    /// checkpoints of older versions: the check then starts afresh). A scalar undefined in a
    /// batch (no band found) is NaN, written `null`.
    #[serde(default, with = "nullable_rows")]
    pub(super) scalar_batches: Vec<Vec<f64>>,
    /// The fine series of the headline scalars behind their autocorrelation times (absent in
    /// checkpoints of older versions: it then starts afresh at the resume).
    #[serde(default)]
    pub(super) series: ScalarSeries,
}

/// Serde of rows of numbers that may be NaN (`null` in JSON, read back as NaN): without it a
/// checkpoint holding an undefined batch scalar was written but could not be read.
pub(super) mod nullable_rows {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    struct Value(#[serde(with = "lsc_shared::nullable")] f64);

    pub fn serialize<S: Serializer>(rows: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
        let rows: Vec<Vec<Value>> = rows
            .iter()
            .map(|r| r.iter().map(|&v| Value(v)).collect())
            .collect();
        rows.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        let rows = Vec::<Vec<Value>>::deserialize(d)?;
        Ok(rows
            .into_iter()
            .map(|r| r.into_iter().map(|v| v.0).collect())
            .collect())
    }
}

impl RunningAverage {
    /// The accumulated state, for a checkpoint.
    pub fn state(&self) -> AveragingState {
        AveragingState {
            start_time: self.settings.start_time,
            total: self.total.clone(),
            batch: self.batch.clone(),
            batch_index: self.batch_index,
            batch_statistics: self.batch_statistics.clone(),
            complete_batches: self.complete_batches,
            first_sample_time: self.first_sample_time,
            last_sample_time: self.last_sample_time,
            scalar_batches: self.scalar_batches.clone(),
            series: self.series.clone(),
        }
    }

    /// Continue from a checkpoint's state (made by an average of the same grid and fields).
    /// Every array must have this average's layout and every number be finite, so that a
    /// checkpoint cut short or edited is refused here, naming the field, instead of an index
    /// panic at the next batch.
    pub fn restore(&mut self, state: AveragingState) -> Result<(), AnalysisError> {
        let len = self.grainer.sample_len();
        // The layout of the derived values and scalars (fixed by the selection).
        let derived = self.grainer.derive(&vec![0.0; len], &self.derive);
        let derived_len = flatten(&derived).len();
        let scalar_names: Vec<&'static str> = derived.scalars.iter().map(|s| s.name).collect();
        let layout = |what: &str, n: usize, want: usize, of: &str| {
            if n != 0 && n != want {
                Err(AnalysisError::new(
                    format!("averages.{what}"),
                    ValueCount(n),
                    format!("0 or {want} values ({of} of this scene)"),
                ))
            } else {
                Ok(())
            }
        };
        let finite = |what: &str, values: &[f64]| match values.iter().position(|v| !v.is_finite()) {
            Some(k) => Err(AnalysisError::new(
                format!("averages.{what}[{k}]"),
                values[k],
                "a finite number",
            )),
            None => Ok(()),
        };
        if !state.start_time.is_finite() {
            return Err(AnalysisError::new(
                "averages.start_time",
                state.start_time,
                "a finite time (s)",
            ));
        }
        for (what, sums) in [("total", &state.total), ("batch", &state.batch)] {
            layout(
                &format!("{what}.sum"),
                sums.sum.len(),
                len,
                "the grid and fields",
            )?;
            finite(&format!("{what}.sum"), &sums.sum)?;
            if sums.sum.is_empty() && sums.samples != 0 {
                return Err(AnalysisError::new(
                    format!("averages.{what}.samples"),
                    sums.samples,
                    "0 when its sum is empty",
                ));
            }
        }
        if state.batch.samples > state.total.samples {
            return Err(AnalysisError::new(
                "averages.batch.samples",
                state.batch.samples,
                format!("at most averages.total.samples = {}", state.total.samples),
            ));
        }
        let stats = &state.batch_statistics;
        for (what, n) in [
            ("count", stats.count.len()),
            ("mean", stats.mean.len()),
            ("squared_deviations", stats.squared_deviations.len()),
        ] {
            layout(
                &format!("batch_statistics.{what}"),
                n,
                derived_len,
                "the derived fields",
            )?;
            if n != stats.mean.len() {
                return Err(AnalysisError::new(
                    format!("averages.batch_statistics.{what}"),
                    ValueCount(n),
                    format!("as many as batch_statistics.mean ({})", stats.mean.len()),
                ));
            }
        }
        finite("batch_statistics.mean", &stats.mean)?;
        finite(
            "batch_statistics.squared_deviations",
            &stats.squared_deviations,
        )?;
        if let Some(k) = stats
            .count
            .iter()
            .position(|&c| u64::from(c) > state.complete_batches)
        {
            return Err(AnalysisError::new(
                format!("averages.batch_statistics.count[{k}]"),
                stats.count[k],
                format!("at most complete_batches = {}", state.complete_batches),
            ));
        }
        if state.scalar_batches.len() as u64 > state.complete_batches {
            return Err(AnalysisError::new(
                "averages.scalar_batches",
                ValueCount(state.scalar_batches.len()),
                format!("at most complete_batches = {}", state.complete_batches),
            ));
        }
        for (k, row) in state.scalar_batches.iter().enumerate() {
            if row.len() != scalar_names.len() {
                return Err(AnalysisError::new(
                    format!("averages.scalar_batches[{k}]"),
                    ValueCount(row.len()),
                    format!("{} values (the headline scalars)", scalar_names.len()),
                ));
            }
        }
        for (what, t) in [
            ("first_sample_time", state.first_sample_time),
            ("last_sample_time", state.last_sample_time),
        ] {
            if t.is_some_and(|t| !t.is_finite()) {
                return Err(AnalysisError::new(
                    format!("averages.{what}"),
                    t,
                    "null or a finite time (s)",
                ));
            }
        }
        if let (Some(first), Some(last)) = (state.first_sample_time, state.last_sample_time)
            && last < first
        {
            return Err(AnalysisError::new(
                "averages.last_sample_time",
                last,
                format!("at least first_sample_time = {first} s"),
            ));
        }
        state.series.check(len, scalar_names.len())?;
        self.settings.start_time = state.start_time;
        self.total = state.total;
        self.batch = state.batch;
        self.batch_index = state.batch_index;
        self.batch_statistics = state.batch_statistics;
        self.complete_batches = state.complete_batches;
        self.first_sample_time = state.first_sample_time;
        self.last_sample_time = state.last_sample_time;
        self.last_sample = None;
        self.scalar_batches = state.scalar_batches;
        self.scalar_names = scalar_names;
        self.series = state.series;
        Ok(())
    }
}
