//! The report's inputs: fields JSON files (`lscd run --fields-out`, format
//! [`FIELDS_FORMAT_VERSION`]) and MCAP recordings, found under directories or named one by one,
//! read into one [`RunResult`] each.
//!
//! A recording holds no batch means and only the recorded catalogue
//! ([`lsc_shared::fields::CATALOGUE`]): the normal stress differences per cell are formed from
//! the diagonal stresses, and the band averages the catalogue lacks (N1–N3, η, I, γ̇) are the
//! means over the band cells with the *mean* of the cells' standard errors as their error (an
//! upper bound, whatever the correlation between cells).

mod fields_json;
mod recording;
pub mod replicas;

use crate::error::CommandError;
use fields_json::read_fields_json;
use lsc_engine::analysis::average::RunInfo;
use lsc_shared::scene::Layout;
use recording::read_recording;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Cells with a packing fraction below this are near-empty surface cells, left out of the local
/// (per-cell) plots and averages, 1 (the analysis's default bulk threshold).
pub const MIN_BULK_PACKING_FRACTION: f64 = 0.3;

/// Where a run's numbers come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// A fields JSON file (with batch means).
    FieldsJson,
    /// The last fields frame of an MCAP recording (no batch means).
    Recording,
}

/// The grain of a run: spheres belong to both layout series.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Grain {
    /// Aspect ratio, 1 for spheres.
    pub aspect_ratio: f64,
    /// Subspheres per grain (1 for spheres).
    pub subspheres: usize,
    /// Subsphere layout; `None` for spheres (they count as either).
    pub layout: Option<Layout>,
}

impl Grain {
    /// True for single spheres (AR 1, one subsphere).
    pub fn is_sphere(&self) -> bool {
        self.layout.is_none()
    }

    /// True when the run belongs to the series of `layout` (spheres belong to both).
    pub fn in_series(&self, layout: Layout) -> bool {
        self.layout.is_none_or(|l| l == layout)
    }

    /// `AR 3 touching`, `AR 1 spheres`.
    pub fn label(&self) -> String {
        match self.layout {
            Some(l) => format!("AR {} {}", self.aspect_ratio, l.as_str()),
            None => format!("AR {} spheres", self.aspect_ratio),
        }
    }
}

/// Values and standard errors of one field or profile (NaN where undefined).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FieldValues {
    /// SI unit.
    pub unit: String,
    /// Values (cell `(iy, iz)` at `iz * ny + iy`).
    pub value: Vec<f64>,
    /// Standard errors, same layout.
    pub standard_error: Vec<f64>,
}

impl FieldValues {
    /// Value `k` (NaN outside).
    pub fn at(&self, k: usize) -> f64 {
        self.value.get(k).copied().unwrap_or(f64::NAN)
    }

    /// Standard error `k` (NaN outside).
    pub fn error_at(&self, k: usize) -> f64 {
        self.standard_error.get(k).copied().unwrap_or(f64::NAN)
    }
}

/// A headline scalar: value and standard error (NaN where undefined).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarValue {
    /// Value, SI.
    pub value: f64,
    /// Batch-means standard error, SI.
    pub standard_error: f64,
}

/// The batch means of the headline scalars, batch by batch (time order).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BatchMeans {
    /// Scalar names, the columns.
    pub names: Vec<String>,
    /// One row per complete batch.
    pub rows: Vec<Vec<f64>>,
}

impl BatchMeans {
    /// The series of scalar `name` over the batches, if recorded.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
                .collect(),
        )
    }
}

/// The integrated autocorrelation time of one headline scalar, from its fine series inside the
/// averaging window (fields JSON only: Sokal's automatic windowing with the Madras–Sokal error,
/// [`lsc_engine::analysis::average::integrated_autocorrelation_time`]).
#[derive(Debug, Clone, PartialEq)]
pub struct AutocorrelationTime {
    /// τ_int, s (NaN when not estimated).
    pub tau_int: f64,
    /// Its standard error, s (NaN when not estimated).
    pub tau_int_error: f64,
    /// Spacing of the series it was estimated from, s.
    pub series_time_step: f64,
    /// Effective number of independent samples in the window, N_eff = T/(2 τ_int).
    pub effective_samples: f64,
    /// Batch length this τ_int asks for (10 τ_int), s.
    pub batch_duration_needed: f64,
    /// Whether the run's batches are at least that long (None when not estimated).
    pub batches_long_enough: Option<bool>,
    /// Why it was not estimated (`series_too_short`, `too_few_points`, …; None when it was).
    pub not_estimated: Option<String>,
}

/// One run, whichever file it came from: what the figures and findings need.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Short name: the directory of a `<run>/fields.json`, else the file stem.
    pub name: String,
    /// The file read.
    pub source: PathBuf,
    /// Fields JSON or recording.
    pub origin: Origin,
    /// Scene name.
    pub scene: String,
    /// The grain shape.
    pub grain: Grain,
    /// Shear velocity V, m/s (None without a cell).
    pub shear_velocity: Option<f64>,
    /// The cell's wall sphere diameter d_p, m (None when the input does not say).
    pub wall_sphere_diameter: Option<f64>,
    /// How the cell's floor is built (None when the input does not say).
    pub floor: Option<lsc_shared::scene::Floor>,
    /// Cell edges along y, m.
    pub y_edges: Vec<f64>,
    /// Cell edges along z, m.
    pub z_edges: Vec<f64>,
    /// Cell fields by name.
    pub cells: BTreeMap<String, FieldValues>,
    /// y profiles by name.
    pub y_profiles: BTreeMap<String, FieldValues>,
    /// z profiles by name.
    pub z_profiles: BTreeMap<String, FieldValues>,
    /// Headline scalars by name.
    pub scalars: BTreeMap<String, ScalarValue>,
    /// Complete batches behind the errors, B.
    pub complete_batches: u64,
    /// Batch length, s (for a recording: averaged time / B, an upper bound).
    pub batch_duration: Option<f64>,
    /// Steady-state verdict of the run (`steady`, `drifting`, `unknown`, or `not recorded`).
    pub steady_state: String,
    /// Largest drift between the halves of the window, standard errors.
    pub largest_drift: Option<f64>,
    /// Batch means (fields JSON only).
    pub batch_means: Option<BatchMeans>,
    /// The replicas this result merges (independent fillings of one scene; see [`replicas`]):
    /// empty for a single run. With two or more, every value is the mean of the replicas' and
    /// every standard error the scatter between them, s/√K with ν = K − 1.
    pub replicas: Vec<RunResult>,
    /// Integrated autocorrelation times of the headline scalars by name (fields JSON with an
    /// `autocorrelation` section only; empty otherwise, and for merged replicas: see each
    /// replica's).
    pub autocorrelation: BTreeMap<String, AutocorrelationTime>,
}

impl RunResult {
    /// Cells along y.
    pub fn ny(&self) -> usize {
        self.y_edges.len().saturating_sub(1)
    }

    /// Cells along z.
    pub fn nz(&self) -> usize {
        self.z_edges.len().saturating_sub(1)
    }

    /// Centres of the y cells, m.
    pub fn y_centres(&self) -> Vec<f64> {
        lsc_engine::analysis::grid::cell_centres(&self.y_edges)
    }

    /// Centres of the z cells, m.
    pub fn z_centres(&self) -> Vec<f64> {
        lsc_engine::analysis::grid::cell_centres(&self.z_edges)
    }

    /// The cell field `name`.
    pub fn cell(&self, name: &str) -> Option<&FieldValues> {
        self.cells.get(name)
    }

    /// The scalar `name` when its value is finite.
    pub fn scalar(&self, name: &str) -> Option<ScalarValue> {
        self.scalars
            .get(name)
            .copied()
            .filter(|s| s.value.is_finite())
    }

    /// Indices of the band cells: `shear_band` = 1, a finite packing fraction of at least
    /// [`MIN_BULK_PACKING_FRACTION`].
    pub fn band_cells(&self) -> Vec<usize> {
        let (Some(band), Some(phi)) = (self.cell("shear_band"), self.cell("packing_fraction"))
        else {
            return Vec::new();
        };
        (0..self.ny() * self.nz())
            .filter(|&c| {
                band.at(c) >= 0.5 && phi.at(c).is_finite() && phi.at(c) >= MIN_BULK_PACKING_FRACTION
            })
            .collect()
    }

    /// Range [min, max] of the inertial number over the band cells (None without any).
    pub fn band_inertial_number_range(&self) -> Option<[f64; 2]> {
        let i = self.cell("inertial_number")?;
        let values: Vec<f64> = self
            .band_cells()
            .into_iter()
            .map(|c| i.at(c))
            .filter(|v| v.is_finite())
            .collect();
        if values.is_empty() {
            return None;
        }
        Some([
            values.iter().copied().fold(f64::INFINITY, f64::min),
            values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ])
    }

    /// Fill in what one source lacks and the other has: the cell fields N1–N3 from the
    /// diagonal stresses (error √(SE₁² + SE₂²), taking the two as uncorrelated) and the band
    /// averages of the cell fields the paper reports over the band, as band-cell means with the
    /// mean cell error (an upper bound of the error of the mean).
    fn complete_derived(&mut self) {
        for (name, a, b) in [
            ("n1", "stress_xx", "stress_yy"),
            ("n2", "stress_yy", "stress_zz"),
            ("n3", "stress_zz", "stress_xx"),
        ] {
            if self.cells.contains_key(name) {
                continue;
            }
            let (Some(fa), Some(fb)) = (self.cells.get(a), self.cells.get(b)) else {
                continue;
            };
            let n = fa.value.len().min(fb.value.len());
            let derived = FieldValues {
                unit: "Pa".to_string(),
                value: (0..n).map(|k| fa.at(k) - fb.at(k)).collect(),
                standard_error: (0..n)
                    .map(|k| fa.error_at(k).hypot(fb.error_at(k)))
                    .collect(),
            };
            self.cells.insert(name.to_string(), derived);
        }
        let band = self.band_cells();
        for field in [
            "n1",
            "n2",
            "n3",
            "viscosity",
            "inertial_number",
            "strain_rate",
            "shear_stress",
            "pressure",
            "friction_coefficient",
            "packing_fraction",
        ] {
            let scalar = format!("{field}_band");
            if self.scalar(&scalar).is_some() {
                continue;
            }
            let Some(f) = self.cells.get(field) else {
                continue;
            };
            if let Some(mean) = band_mean(f, &band) {
                self.scalars.insert(scalar, mean);
            }
        }
    }
}

/// Mean of a cell field over `cells` (finite values) with the mean of their standard errors.
pub fn band_mean(field: &FieldValues, cells: &[usize]) -> Option<ScalarValue> {
    let (mut sum, mut error_sum, mut n) = (0.0, 0.0, 0usize);
    for &c in cells {
        let v = field.at(c);
        if v.is_finite() {
            sum += v;
            error_sum += field.error_at(c);
            n += 1;
        }
    }
    (n > 0).then(|| ScalarValue {
        value: sum / n as f64,
        standard_error: error_sum / n as f64,
    })
}

/// A run that was read but is left out of the report, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkippedRun {
    /// The file.
    pub source: PathBuf,
    /// Why it is left out.
    pub reason: String,
}

/// One file to read, and whether it was named on the command line (strict) or found in a
/// directory (a JSON file there that is no fields file at all, e.g. a sweep's own summary, is
/// skipped with a warning rather than refused).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputFile {
    /// The file.
    pub path: PathBuf,
    /// Named explicitly rather than found in a directory.
    pub explicit: bool,
    /// How the report names it: relative to the directory it was found in, or as given on the
    /// command line when that is relative (never a path of the machine the report was made on).
    pub shown: PathBuf,
}

/// `path` as the report shows it: relative to `root` when under it, else as given when
/// relative, else its last two components (`run/fields.json`).
fn shown_path(path: &Path, root: Option<&Path>) -> PathBuf {
    if let Some(relative) = root.and_then(|r| path.strip_prefix(r).ok()) {
        return relative.to_path_buf();
    }
    if path.is_relative() {
        return path.to_path_buf();
    }
    let parts: Vec<_> = path.components().rev().take(2).collect();
    parts.into_iter().rev().collect()
}

/// The input files named by `paths`: a directory gives its `*/fields.json`, its `*.json`, `*.json.gz`
/// and `*.mcap` (in name order); a file is taken as it is. A missing path, or nothing found at
/// all, is bad input.
pub fn discover(paths: &[PathBuf]) -> Result<Vec<InputFile>, CommandError> {
    let mut files: Vec<InputFile> = Vec::new();
    let mut add = |path: PathBuf, explicit: bool, root: Option<&Path>| {
        if !files.iter().any(|f| f.path == path) {
            let shown = shown_path(&path, root);
            files.push(InputFile {
                path,
                explicit,
                shown,
            });
        }
    };
    for path in paths {
        if path.is_dir() {
            let entries = std::fs::read_dir(path).map_err(|e| {
                CommandError::bad_input(format!(
                    "{}: cannot list the directory: {e}",
                    path.display()
                ))
            })?;
            let mut found: Vec<PathBuf> = Vec::new();
            for entry in entries.flatten() {
                let p = entry.path();
                if p.is_dir() {
                    let nested = p.join("fields.json");
                    if nested.is_file() {
                        found.push(nested);
                    }
                } else if matches!(
                    p.extension().and_then(|e| e.to_str()),
                    Some("json") | Some("mcap")
                ) || is_gzip(&p)
                {
                    found.push(p);
                }
            }
            found.sort();
            for p in found {
                add(p, false, Some(path));
            }
        } else if path.is_file() {
            add(path.clone(), true, None);
        } else {
            return Err(CommandError::bad_input(format!(
                "{}: no such file or directory (allowed: a directory of runs, a fields JSON file or an MCAP recording)",
                path.display()
            )));
        }
    }
    if files.is_empty() {
        let shown: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        return Err(CommandError::bad_input(format!(
            "no inputs found in {}: allowed are <run>/fields.json, *.json and *.json.gz fields files in a directory, or *.mcap recordings",
            if shown.is_empty() {
                "(none given)".to_string()
            } else {
                shown.join(", ")
            }
        )));
    }
    Ok(files)
}

/// Read one input file: an MCAP recording by its extension, else a fields JSON. A run that can
/// be read but not placed in a series (no run description, several shapes), or a JSON file
/// found in a directory that is no fields file, is `Ok(Err(..))`.
pub fn read_run(file: &InputFile) -> Result<Result<RunResult, SkippedRun>, CommandError> {
    let read = if file.path.extension().and_then(|e| e.to_str()) == Some("mcap") {
        read_recording(&file.path)
    } else {
        read_fields_json(&file.path, file.explicit)
    }?;
    Ok(match read {
        Ok(mut run) => {
            run.source = file.shown.clone();
            Ok(run)
        }
        Err(mut skip) => {
            skip.source = file.shown.clone();
            Err(skip)
        }
    })
}

/// True for a gzipped fields file, `*.json.gz`.
fn is_gzip(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(".json.gz"))
}

/// The short name of a run read from `path`: the file name without `.gz`, `.json` and
/// `.fields` (`x-s7.fields.json.gz` is the replica `x-s7`), or the directory of a
/// `<run>/fields.json`.
fn run_name(path: &Path) -> String {
    let file = path.file_name().and_then(|s| s.to_str()).unwrap_or("run");
    let file = file.strip_suffix(".gz").unwrap_or(file);
    let stem = match file.rsplit_once('.') {
        Some((stem, _)) if !stem.is_empty() => stem,
        _ => file,
    };
    let stem = stem
        .strip_suffix(".fields")
        .filter(|s| !s.is_empty())
        .unwrap_or(stem)
        .to_string();
    if stem == "fields"
        && let Some(dir) = path
            .parent()
            .and_then(|p| p.file_name())
            .and_then(|n| n.to_str())
    {
        return dir.to_string();
    }
    stem
}

/// The grain of a run description, or why it has none usable.
fn grain_of(info: &RunInfo) -> Result<Grain, String> {
    let shapes: Vec<_> = info.shapes.iter().filter(|s| s.count > 0).collect();
    let [shape] = shapes.as_slice() else {
        return Err(format!(
            "{} kinds of grain (the report compares runs of one shape each)",
            shapes.len()
        ));
    };
    if !(shape.aspect_ratio.is_finite() && shape.aspect_ratio >= 1.0) {
        return Err(format!(
            "aspect_ratio = {} (allowed: a finite number ≥ 1)",
            shape.aspect_ratio
        ));
    }
    if shape.subspheres <= 1 && shape.aspect_ratio == 1.0 {
        return Ok(Grain {
            aspect_ratio: 1.0,
            subspheres: 1,
            layout: None,
        });
    }
    let layout = match shape.layout.as_str() {
        "overlapping" => Layout::Overlapping,
        "touching" => Layout::Touching,
        other => {
            return Err(format!(
                "layout = {other:?} (allowed: \"overlapping\", \"touching\")"
            ));
        }
    };
    Ok(Grain {
        aspect_ratio: shape.aspect_ratio,
        subspheres: shape.subspheres,
        layout: Some(layout),
    })
}
