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
//! The value reported includes the samples of the batch in progress; the error uses complete
//! batches only (NaN until two are complete). Everything returned is plain `serde::Serialize`
//! data for the daemon's publisher and recorder.
//!
//! # JSON form of [`FieldAverages`] ([`FieldAverages::to_json`])
//!
//! Undefined values (NaN) are written as `null`. Keys:
//!
//! * `format_version`: [`FIELDS_FORMAT_VERSION`] (files before it have no such key: version 1);
//! * `run` (written by `lscd run`, else `null`): `scene` (name), `shapes` (`aspect_ratio`,
//!   `layout`, `subspheres`, `count` per kind of grain; spheres as AR 1), `shear_velocity` (m/s,
//!   null without a cell), `end_time` (s);
//! * `grid`: `x_length` (m), `y_edges`, `z_edges` (cell edges, m), `y_periodic`;
//!   cell `(iy, iz)` of every cell field is element `iz * ny + iy` (rows of constant z);
//! * `requested`, `computed`: field names (`packing_fraction`, `stress`, `shear_band`, …);
//! * `settings` (`start_time`, `end_time` (null = open), `sample_every_steps`,
//!   `batch_duration`), `derive` (`particle_diameter`, `particle_density`,
//!   `band_strain_rate_fraction`, `bulk_min_packing_fraction`);
//! * `samples`, `complete_batches`, `first_sample_time`, `last_sample_time`, `averaged_time` (s);
//! * `last_sample`: conservation diagnostics of the last sample (`solid_volume`,
//!   `solid_volume_in_grid`, `contacts`, `contact_weight_in_grid`, `bodies`);
//! * `cell_fields`, `y_profiles`, `z_profiles`: lists of `{name, unit, value: [..],
//!   standard_error: [..]}`. Cell fields: `packing_fraction`, `mass_density`, `velocity_{x,y,z}`,
//!   `strain_rate`, `kinetic_stress_{xx,yy,zz,xy,xz,yz}`, `contact_stress_{ab}`, `stress_{ab}`
//!   (a, b ∈ x, y, z), `shear_stress`, `pressure`, `friction_coefficient`, `viscosity`,
//!   `inertial_number`, `n1`, `n2`, `n3`, `theta_x`, `shear_band` (1 in the band, else 0).
//!   y profiles: `theta_x_profile`, `surface_height`; z profiles: `band_centre`, `band_width`;
//! * `scalars`: list of `{name, unit, value, standard_error}`: `theta_x_mean`, the band averages
//!   `<field>_band` (of φ, γ̇, τ, P, μ, η, I, N1–N3), `packing_fraction_outside_band`,
//!   `band_cell_fraction`, `theta_x_band`, `theta_x_outside_band`, `surface_depression_band`.
//! * `batches`: `names` (the scalars' names) and `values` (one row per complete batch, in time
//!   order): the batch means behind the errors, for autocorrelation and drift checks.
//!
//! Only the fields computed for the selection appear.

use super::fields::{CoarseGrainer, DeriveSettings, Derived, Field, Sample};
use super::grid::{AnalysisError, Grid};
use crate::physics::Simulation;
use serde::Serialize;
use std::fmt;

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

/// A time-averaged field with its standard error, value by value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AveragedValues {
    /// Name, e.g. `packing_fraction`.
    pub name: &'static str,
    /// SI unit, `1` for dimensionless.
    pub unit: &'static str,
    /// Average per cell (index `iz * ny + iy`) or per y cell for a profile.
    pub value: Vec<f64>,
    /// Batch-means standard error of each value (NaN until two batches are complete).
    pub standard_error: Vec<f64>,
}

/// A time-averaged headline scalar with its standard error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AveragedScalar {
    /// Name, e.g. `theta_x_mean`.
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// Average.
    pub value: f64,
    /// Batch-means standard error (NaN until two batches are complete).
    pub standard_error: f64,
}

impl fmt::Display for AveragedScalar {
    /// `name = value ± error unit`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {:.5e} ± {:.2e} {}",
            self.name, self.value, self.standard_error, self.unit
        )
    }
}

/// Version of the fields JSON ([`FieldAverages::to_json`]); readers refuse other versions.
pub const FIELDS_FORMAT_VERSION: u32 = 2;

/// What was run, written into the fields JSON so a report can tell its runs apart.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct RunInfo {
    /// Scene name.
    pub scene: String,
    /// Kinds of grain: shape and count.
    pub shapes: Vec<ShapeCount>,
    /// Shear velocity V of the cell, m/s (None without a cell).
    pub shear_velocity: Option<f64>,
    /// Simulated end time, s.
    pub end_time: f64,
}

/// Grains of one shape in a scene.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ShapeCount {
    /// Aspect ratio (1 for spheres).
    pub aspect_ratio: f64,
    /// Subsphere layout (`overlapping` or `touching`; spheres count as either).
    pub layout: String,
    /// Subspheres per grain.
    pub subspheres: usize,
    /// Grains.
    pub count: usize,
}

impl RunInfo {
    /// The run of `scene`: its generated spheres, fills and bodies grouped by shape.
    pub fn of_scene(scene: &lsc_shared::scene::Scene) -> Self {
        let mut shapes: Vec<ShapeCount> = Vec::new();
        let mut add =
            |aspect_ratio: f64, layout: &str, subspheres: usize, count: usize| match shapes
                .iter_mut()
                .find(|s| {
                    s.aspect_ratio == aspect_ratio
                        && s.layout == layout
                        && s.subspheres == subspheres
                }) {
                Some(s) => s.count += count,
                None => shapes.push(ShapeCount {
                    aspect_ratio,
                    layout: layout.to_string(),
                    subspheres,
                    count,
                }),
            };
        let free_spheres = scene.generated.iter().map(|g| g.count).sum::<usize>()
            + scene.spheres.iter().filter(|s| !s.fixed).count();
        if free_spheres > 0 {
            add(1.0, "overlapping", 1, free_spheres);
        }
        for f in &scene.fills {
            add(
                f.shape.aspect_ratio,
                f.shape.layout.as_str(),
                f.shape.subspheres,
                f.count,
            );
        }
        for b in &scene.bodies {
            add(
                b.shape.aspect_ratio,
                b.shape.layout.as_str(),
                b.shape.subspheres,
                1,
            );
        }
        Self {
            scene: scene.name.clone(),
            shapes,
            shear_velocity: scene.cell.as_ref().map(|c| c.shear_velocity),
            end_time: scene.time.until,
        }
    }
}

/// The batch means of the headline scalars, batch by batch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchSeries {
    /// Scalar names, the columns of `values`.
    pub names: Vec<&'static str>,
    /// One row per complete batch, in time order.
    pub values: Vec<Vec<f64>>,
}

/// Everything a publisher or recorder needs about the current averages.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FieldAverages {
    /// [`FIELDS_FORMAT_VERSION`].
    pub format_version: u32,
    /// What was run (set by the runner before writing; None elsewhere).
    pub run: Option<RunInfo>,
    /// The grid (cell edges in y and z, the x length).
    pub grid: Grid,
    /// Fields asked for.
    pub requested: Vec<Field>,
    /// Fields computed (the request and what it needs); all of them are reported.
    pub computed: Vec<Field>,
    /// Sampling settings.
    pub settings: AveragingSettings,
    /// Constants of the derived fields.
    pub derive: DeriveSettings,
    /// Samples averaged.
    pub samples: u64,
    /// Complete batches behind the errors.
    pub complete_batches: u64,
    /// Simulated time of the first and last sample, s (NaN before the first).
    pub first_sample_time: f64,
    /// See `first_sample_time`.
    pub last_sample_time: f64,
    /// Simulated time spanned by the samples, s.
    pub averaged_time: f64,
    /// Conservation diagnostics of the last sample.
    pub last_sample: Option<Sample>,
    /// Fields over the cells.
    pub cell_fields: Vec<AveragedValues>,
    /// Profiles over the y cells.
    pub y_profiles: Vec<AveragedValues>,
    /// Profiles over the z cells.
    pub z_profiles: Vec<AveragedValues>,
    /// Headline scalars.
    pub scalars: Vec<AveragedScalar>,
    /// Whether the window started in steady state (the two halves of its batches compared).
    pub steady_state: SteadyState,
    /// The batch means of the headline scalars.
    pub batches: BatchSeries,
}

/// Headline averages whose drift the steady-state check looks for.
pub const STEADY_STATE_AVERAGES: [&str; 5] = [
    "theta_x_band",
    "theta_x_outside_band",
    "packing_fraction_band",
    "packing_fraction_outside_band",
    "friction_coefficient_band",
];

/// A drift between the halves of the window larger than this many standard errors of the
/// difference counts as "not steady" (five averages at 3 SE: about 1 % false alarms).
pub const STEADY_STATE_LIMIT: f64 = 3.0;

/// Fewest complete batches for a verdict (two per half).
pub const STEADY_STATE_MIN_BATCHES: usize = 4;

/// The verdict of the steady-state check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SteadyVerdict {
    /// Fewer than [`STEADY_STATE_MIN_BATCHES`] batches.
    Unknown,
    /// No average drifted by more than [`STEADY_STATE_LIMIT`] standard errors.
    Steady,
    /// Some average did: the window starts too early.
    Drifting,
}

/// One average's two halves of the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HalfComparison {
    /// Name of the average.
    pub name: &'static str,
    /// Mean of the batch values of the first and of the second half.
    pub halves: [f64; 2],
    /// |second − first| over the standard error of the difference.
    pub drift: f64,
}

/// The steady-state check: the batches of the window split into an earlier and a later half,
/// each of [`STEADY_STATE_AVERAGES`] compared between them (a drift still going on when
/// averaging starts shows as a difference of the halves).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyState {
    /// The verdict.
    pub verdict: SteadyVerdict,
    /// Complete batches in each half (an odd one in the middle is left out).
    pub batches_per_half: usize,
    /// The largest drift, standard errors (NaN before a verdict).
    pub largest_drift: f64,
    /// Per average.
    pub averages: Vec<HalfComparison>,
}

impl SteadyState {
    /// Compare the halves of `batches` (values of `names`, batch by batch).
    fn check(names: &[&'static str], batches: &[Vec<f64>]) -> Self {
        let half = batches.len() / 2;
        let mut out = Self {
            verdict: SteadyVerdict::Unknown,
            batches_per_half: half,
            largest_drift: f64::NAN,
            averages: Vec::new(),
        };
        if batches.len() < STEADY_STATE_MIN_BATCHES {
            return out;
        }
        let (first, second) = (&batches[..half], &batches[batches.len() - half..]);
        for name in STEADY_STATE_AVERAGES {
            let Some(k) = names.iter().position(|n| *n == name) else {
                continue;
            };
            let mean_and_variance = |part: &[Vec<f64>]| {
                let x: Vec<f64> = part
                    .iter()
                    .map(|b| b[k])
                    .filter(|v| v.is_finite())
                    .collect();
                let n = x.len() as f64;
                let mean = x.iter().sum::<f64>() / n;
                let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
                (mean, var / n)
            };
            let ((m1, v1), (m2, v2)) = (mean_and_variance(first), mean_and_variance(second));
            let drift = (m2 - m1).abs() / (v1 + v2).sqrt();
            if !drift.is_finite() {
                continue;
            }
            out.largest_drift = if out.largest_drift.is_nan() {
                drift
            } else {
                out.largest_drift.max(drift)
            };
            out.averages.push(HalfComparison {
                name,
                halves: [m1, m2],
                drift,
            });
        }
        if !out.averages.is_empty() {
            out.verdict = if out.largest_drift > STEADY_STATE_LIMIT {
                SteadyVerdict::Drifting
            } else {
                SteadyVerdict::Steady
            };
        }
        out
    }
}

impl FieldAverages {
    /// Pretty-printed JSON (keys in the module documentation; NaN as `null`).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }

    /// Write [`FieldAverages::to_json`] to `path`.
    pub fn write_json(&self, path: &std::path::Path) -> std::io::Result<()> {
        let text = self.to_json().map_err(std::io::Error::other)?;
        std::fs::write(path, text)
    }

    /// One line per headline scalar, `name = value ± error unit`, then how much was averaged:
    /// what a user reads to judge convergence.
    pub fn summary(&self) -> String {
        // Undefined headline values (θx in a scene of spheres, say) are left out of the text.
        let mut out: String = self
            .scalars
            .iter()
            .filter(|s| s.value.is_finite())
            .map(|s| format!("{s}\n"))
            .collect();
        out.push_str(&format!(
            "after {:.3} s of averaging ({} samples, {} complete batches of {} s)",
            self.averaged_time, self.samples, self.complete_batches, self.settings.batch_duration
        ));
        let st = &self.steady_state;
        out.push_str(&match st.verdict {
            SteadyVerdict::Unknown => format!(
                "\nsteady state: not yet judged (fewer than {STEADY_STATE_MIN_BATCHES} batches)"
            ),
            verdict => format!(
                "\nsteady state: {} (largest drift between the halves of the window {:.2} standard errors, limit {STEADY_STATE_LIMIT})",
                if verdict == SteadyVerdict::Steady {
                    "steady"
                } else {
                    "drifting: the window starts too early"
                },
                st.largest_drift
            ),
        });
        out
    }

    /// The cell field called `name`.
    pub fn cell_field(&self, name: &str) -> Option<&AveragedValues> {
        self.cell_fields.iter().find(|f| f.name == name)
    }

    /// The y profile called `name`.
    pub fn y_profile(&self, name: &str) -> Option<&AveragedValues> {
        self.y_profiles.iter().find(|f| f.name == name)
    }

    /// The z profile called `name`.
    pub fn z_profile(&self, name: &str) -> Option<&AveragedValues> {
        self.z_profiles.iter().find(|f| f.name == name)
    }

    /// The scalar called `name`.
    pub fn scalar(&self, name: &str) -> Option<&AveragedScalar> {
        self.scalars.iter().find(|s| s.name == name)
    }
}

/// Welford running mean and squared deviations, value by value; non-finite values are skipped.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
struct RunningStatistics {
    count: Vec<u32>,
    mean: Vec<f64>,
    squared_deviations: Vec<f64>,
}

impl RunningStatistics {
    fn add(&mut self, values: &[f64]) {
        if self.mean.len() != values.len() {
            // First batch (the derived layout is fixed by the selection).
            *self = Self {
                count: vec![0; values.len()],
                mean: vec![0.0; values.len()],
                squared_deviations: vec![0.0; values.len()],
            };
        }
        for (k, &x) in values.iter().enumerate() {
            if !x.is_finite() {
                continue;
            }
            self.count[k] += 1;
            let delta = x - self.mean[k];
            self.mean[k] += delta / f64::from(self.count[k]);
            self.squared_deviations[k] += delta * (x - self.mean[k]);
        }
    }

    /// Standard error of the mean of value `k`.
    fn standard_error(&self, k: usize) -> f64 {
        match self.count.get(k) {
            Some(&n) if n >= 2 => {
                let n = f64::from(n);
                (self.squared_deviations[k] / (n - 1.0) / n).sqrt()
            }
            _ => f64::NAN,
        }
    }
}

/// All values of a [`Derived`] in one fixed order: cell fields, y profiles, z profiles,
/// scalars.
fn flatten(d: &Derived) -> Vec<f64> {
    let mut out = Vec::new();
    for f in d
        .cell_fields
        .iter()
        .chain(&d.y_profiles)
        .chain(&d.z_profiles)
    {
        out.extend_from_slice(&f.values);
    }
    out.extend(d.scalars.iter().map(|s| s.value));
    out
}

/// Sums of the primary quantities over some samples.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
struct PrimarySums {
    sum: Vec<f64>,
    samples: u64,
}

impl PrimarySums {
    fn add(&mut self, values: &[f64]) {
        if self.sum.len() != values.len() {
            self.sum = vec![0.0; values.len()];
            self.samples = 0;
        }
        for (s, v) in self.sum.iter_mut().zip(values) {
            *s += v;
        }
        self.samples += 1;
    }

    fn mean(&self) -> Vec<f64> {
        let n = self.samples.max(1) as f64;
        self.sum.iter().map(|s| s / n).collect()
    }

    fn clear(&mut self) {
        self.sum.iter_mut().for_each(|s| *s = 0.0);
        self.samples = 0;
    }
}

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
    total: PrimarySums,
    batch: PrimarySums,
    batch_index: u64,
    batch_statistics: RunningStatistics,
    complete_batches: u64,
    first_sample_time: Option<f64>,
    last_sample_time: Option<f64>,
    /// Values of the headline scalars batch by batch, for the steady-state check (absent in
    /// checkpoints of older versions: the check then starts afresh). A scalar undefined in a
    /// batch (no band found) is NaN, written `null`.
    #[serde(default, with = "nullable_rows")]
    scalar_batches: Vec<Vec<f64>>,
}

/// Serde of rows of numbers that may be NaN (`null` in JSON, read back as NaN): without it a
/// checkpoint holding an undefined batch scalar was written but could not be read.
mod nullable_rows {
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
    pub fn is_due(&self, step: u64, time: f64) -> bool {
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
        Ok(())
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
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::fields::{FieldSelection, SamplingOptions};
    use crate::analysis::grid::GridSpec;
    use crate::physics::{BodySet, SphereInit, SphereState};

    /// The demo cell averaged over 4 steps, a batch closing at every sample: the average and
    /// its state (every array filled).
    fn demo_average() -> (RunningAverage, AveragingState) {
        use crate::scene::{BuildOptions, build, presets};
        let scene = presets::preset("demo")
            .unwrap_or_else(|known| panic!("demo not in {known:?}"))
            .scene;
        let built = build(&scene, BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let mut sim = built.simulation;
        let batch = 0.99 * sim.dt();
        let mut avg =
            crate::analysis::all_fields_average(&scene, sim.as_ref(), 0.0, Some(1), Some(batch))
                .unwrap_or_else(|e| panic!("{e}"));
        for _ in 0..4 {
            sim.step().unwrap_or_else(|e| panic!("{e}"));
            assert!(avg.observe(sim.as_ref()));
        }
        let state = avg.state();
        assert!(state.complete_batches >= 2 && !state.batch_statistics.mean.is_empty());
        (avg, state)
    }

    #[test]
    fn averages_cut_short_in_a_checkpoint_are_refused_naming_the_array() {
        let (avg, state) = demo_average();
        type Cut = fn(&mut AveragingState);
        let cuts: [(&str, Cut); 6] = [
            ("averages.total.sum", |s| s.total.sum.truncate(3)),
            ("averages.batch.sum", |s| {
                s.batch.sum.pop();
            }),
            ("averages.batch_statistics.squared_deviations", |s| {
                s.batch_statistics.squared_deviations.truncate(1)
            }),
            ("averages.batch_statistics.count", |s| {
                s.batch_statistics.count.truncate(2)
            }),
            ("averages.scalar_batches[0]", |s| {
                s.scalar_batches[0].truncate(1)
            }),
            ("averages.batch_statistics.mean[0]", |s| {
                s.batch_statistics.mean[0] = f64::NAN
            }),
        ];
        for (field, cut) in cuts {
            let mut bad = state.clone();
            cut(&mut bad);
            let mut a = avg.clone();
            // Before: accepted, and the next batch or standard error indexed out of bounds.
            let e = a.restore(bad).map(|()| a.averages()).expect_err(field);
            assert_eq!(e.field, field, "{e}");
        }
        let mut a = avg.clone();
        a.restore(state).expect("the intact state is taken");
        assert!(
            a.averages()
                .scalars
                .iter()
                .any(|s| s.standard_error.is_finite())
        );
    }

    #[test]
    fn the_steady_state_check_tells_a_drift_from_noise() {
        let names = ["theta_x_band", "friction_coefficient_band"];
        // Alternating noise of ±0.01 about constants: steady.
        let noise: Vec<Vec<f64>> = (0..12)
            .map(|b| {
                let e = if b % 2 == 0 { 0.01 } else { -0.01 };
                vec![0.5 + e, 0.3 - e]
            })
            .collect();
        let st = SteadyState::check(&names, &noise);
        assert_eq!(st.verdict, SteadyVerdict::Steady, "{st:?}");
        assert_eq!(st.batches_per_half, 6);
        assert!(st.largest_drift < 1e-9, "{st:?}");
        // μ still rising through the window: drifting.
        let drift: Vec<Vec<f64>> = (0..12)
            .map(|b| {
                vec![
                    0.5,
                    0.3 + 0.01 * b as f64 + if b % 2 == 0 { 0.002 } else { -0.002 },
                ]
            })
            .collect();
        let st = SteadyState::check(&names, &drift);
        assert_eq!(st.verdict, SteadyVerdict::Drifting, "{st:?}");
        // θx is constant (no spread, no verdict of its own); μ drifts.
        assert_eq!(st.averages.len(), 1);
        assert_eq!(st.averages[0].name, "friction_coefficient_band");
        assert!(st.averages[0].drift > STEADY_STATE_LIMIT);
        // Too few batches: no verdict.
        assert_eq!(
            SteadyState::check(&names, &noise[..3]).verdict,
            SteadyVerdict::Unknown
        );
    }

    fn one_sphere(vx: f64) -> SphereState {
        let mut s = SphereState::default();
        s.push(SphereInit {
            position: [0.0, 0.5, 0.5],
            velocity: [vx, 0.0, 0.0],
            omega: [0.0; 3],
            radius: 0.1,
            density: 1000.0,
            material: 0,
            kinematic: false,
        });
        s
    }

    #[test]
    fn batch_means_error_of_known_batches() {
        let grid = GridSpec {
            x_length: 1.0,
            y_range: [0.0, 1.0],
            z_range: [0.0, 1.0],
            cell_size: [1.0, 1.0],
            y_periodic: false,
        }
        .build()
        .unwrap_or_else(|e| panic!("{e}"));
        let grainer = CoarseGrainer::new(
            grid,
            FieldSelection::from_iter([Field::Velocity]),
            SamplingOptions::default(),
        );
        let settings = AveragingSettings {
            start_time: 0.0,
            end_time: f64::INFINITY,
            sample_every_steps: 1,
            batch_duration: 0.5,
        };
        let derive = DeriveSettings::for_particles(&one_sphere(0.0), &BodySet::default());
        let mut avg =
            RunningAverage::new(grainer, settings, derive).unwrap_or_else(|e| panic!("{e}"));
        assert!(avg.averages().cell_fields.is_empty());
        // Batch k (5 samples, 0.1 s apart) has v_x = k + 1; the fourth stays in progress.
        for k in 0..4 {
            for s in 0..5 {
                let t = 0.5 * k as f64 + 0.1 * s as f64;
                let state = one_sphere(k as f64 + 1.0);
                let sample = avg.grainer.sample(t, &state, &BodySet::default(), &[]);
                avg.add(sample);
            }
        }
        let a = avg.averages();
        assert_eq!(a.samples, 20);
        assert_eq!(a.complete_batches, 3);
        let v = a
            .cell_field("velocity_x")
            .unwrap_or_else(|| panic!("no velocity"));
        assert!((v.value[0] - 2.5).abs() < 1e-12, "{}", v.value[0]);
        // Batch values 1, 2, 3: s = 1, error 1/√3.
        assert!((v.standard_error[0] - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        let vy = a
            .cell_field("velocity_y")
            .unwrap_or_else(|| panic!("no velocity"));
        assert_eq!(vy.standard_error[0], 0.0);
        assert!((a.averaged_time - 1.9).abs() < 1e-12);
        // Samples going back in time are refused; reset forgets everything.
        let stale = avg
            .grainer
            .sample(0.0, &one_sphere(9.0), &BodySet::default(), &[]);
        avg.add(stale);
        assert_eq!(avg.samples(), 20);
        avg.reset();
        assert_eq!(avg.samples(), 0);
        assert!(avg.averages().cell_fields.is_empty());
    }

    #[test]
    fn json_has_the_documented_keys_and_nulls_for_undefined_values() {
        let grid = GridSpec {
            x_length: 1.0,
            y_range: [0.0, 1.0],
            z_range: [0.0, 1.0],
            cell_size: [0.5, 0.5],
            y_periodic: false,
        }
        .build()
        .unwrap_or_else(|e| panic!("{e}"));
        let grainer = CoarseGrainer::new(grid, FieldSelection::all(), SamplingOptions::default());
        let state = one_sphere(0.1);
        let derive = DeriveSettings::for_particles(&state, &BodySet::default());
        let mut avg = RunningAverage::new(grainer, AveragingSettings::default(), derive)
            .unwrap_or_else(|e| panic!("{e}"));
        let sample = avg.grainer.sample(0.0, &state, &BodySet::default(), &[]);
        avg.add(sample);
        let a = avg.averages();
        let text = a.to_json().unwrap_or_else(|e| panic!("{e}"));
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
        for key in [
            "grid",
            "requested",
            "computed",
            "settings",
            "derive",
            "samples",
            "complete_batches",
            "first_sample_time",
            "last_sample_time",
            "averaged_time",
            "last_sample",
            "cell_fields",
            "y_profiles",
            "z_profiles",
            "scalars",
        ] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        assert_eq!(v["grid"]["y_edges"].as_array().map(|e| e.len()), Some(3));
        let names: Vec<&str> = v["cell_fields"]
            .as_array()
            .map(|f| f.iter().filter_map(|f| f["name"].as_str()).collect())
            .unwrap_or_default();
        for name in ["packing_fraction", "stress_xz", "shear_band", "theta_x"] {
            assert!(names.contains(&name), "{name} not in {names:?}");
        }
        // θx without bodies and errors after one sample are undefined: null.
        let theta = a.scalar("theta_x_mean").unwrap_or_else(|| panic!("no θx"));
        assert!(theta.value.is_nan());
        let theta_json = v["scalars"]
            .as_array()
            .and_then(|s| s.iter().find(|s| s["name"] == "theta_x_mean"))
            .cloned()
            .unwrap_or_default();
        assert!(theta_json["value"].is_null() && theta_json["standard_error"].is_null());
        assert!(
            a.summary()
                .contains("after 0.000 s of averaging (1 samples")
        );
    }

    #[test]
    fn settings_are_checked() {
        let ok = AveragingSettings::default();
        assert!(ok.validate().is_ok());
        for bad in [
            AveragingSettings {
                sample_every_steps: 0,
                ..ok
            },
            AveragingSettings {
                batch_duration: 0.0,
                ..ok
            },
            AveragingSettings {
                end_time: -1.0,
                ..ok
            },
            AveragingSettings {
                start_time: f64::NAN,
                ..ok
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
