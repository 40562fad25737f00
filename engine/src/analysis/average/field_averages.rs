//! What a running average reports: the averaged fields, profiles and scalars with their
//! standard errors, the run and grid they belong to, and the steady-state check.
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
//! * `autocorrelation` ([`AutocorrelationTimes`]): the integrated autocorrelation time of every
//!   scalar from its fine series inside the window (a point per block of samples, see
//!   `series.rs`): `estimator` (Sokal's automatic windowing, Madras–Sokal error: see
//!   `autocorrelation.rs`), `window_factor`, `min_points`, `max_window_fraction`,
//!   `series_time_step` (s), `samples_per_point`, `points`, `series_duration` (s),
//!   `batch_length_in_tau` (10), `batch_duration` (the run's, s), `batch_duration_needed` (s, the
//!   longest τ_int's), `limited_by`, `batches_long_enough`, and `scalars`: a list of `{name,
//!   tau_int (s), tau_int_error (s), window (points), undefined_points, effective_samples
//!   (T/(2 τ_int)), batch_duration_needed (s), batches_long_enough, not_estimated (null, or
//!   why: too_few_points, not_finite, no_spread, series_too_short)}`.
//!
//! Only the fields computed for the selection appear.

use super::series::AutocorrelationTimes;
use super::settings::AveragingSettings;
use super::steady_state::{
    STEADY_STATE_LIMIT, STEADY_STATE_MIN_BATCHES, SteadyState, SteadyVerdict,
};
use crate::analysis::fields::{DeriveSettings, Field, Sample};
use crate::analysis::grid::Grid;
use serde::Serialize;
use std::fmt;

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
    /// Diameter of the cell's wall spheres, the paper's grain diameter d_p, m (None without a
    /// cell): the unit of depth of the report's "above the bottom 2 d".
    #[serde(default)]
    pub wall_sphere_diameter: Option<f64>,
    /// How the cell's floor is built (`square`, `jittered`; None without a cell).
    #[serde(default)]
    pub floor: Option<lsc_shared::scene::Floor>,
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
            wall_sphere_diameter: scene.cell.as_ref().map(|c| c.wall_sphere_diameter),
            floor: scene.cell.as_ref().map(|c| c.floor),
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
    /// Integrated autocorrelation times of the headline scalars and the batch length they ask
    /// for.
    pub autocorrelation: AutocorrelationTimes,
}

impl FieldAverages {
    /// Pretty-printed JSON (keys in the module documentation; NaN as `null`).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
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
