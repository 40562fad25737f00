//! Reading a fields JSON file (`lscd run --fields-out`) into a [`RunResult`].

use super::{
    AutocorrelationTime, BatchMeans, FieldValues, Origin, RunResult, ScalarValue, SkippedRun,
    grain_of, run_name,
};
use crate::error::CommandError;
use lsc_engine::analysis::average::{FIELDS_FORMAT_VERSION, RunInfo};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The fields JSON as written by `FieldAverages::to_json` (only what the report reads).
#[derive(Deserialize)]
pub(super) struct FieldsJson {
    run: Option<RunJson>,
    grid: GridJson,
    #[serde(default)]
    cell_fields: Vec<ValuesJson>,
    #[serde(default)]
    y_profiles: Vec<ValuesJson>,
    #[serde(default)]
    z_profiles: Vec<ValuesJson>,
    #[serde(default)]
    scalars: Vec<ScalarJson>,
    settings: Option<SettingsJson>,
    #[serde(default)]
    complete_batches: u64,
    steady_state: Option<SteadyJson>,
    batches: Option<BatchesJson>,
    autocorrelation: Option<AutocorrelationJson>,
}

#[derive(Deserialize)]
struct RunJson {
    scene: Option<String>,
    #[serde(default)]
    shapes: Vec<ShapeJson>,
    shear_velocity: Option<f64>,
    end_time: Option<f64>,
    wall_sphere_diameter: Option<f64>,
    floor: Option<lsc_shared::scene::Floor>,
}

#[derive(Deserialize)]
struct ShapeJson {
    aspect_ratio: Option<f64>,
    layout: Option<String>,
    subspheres: Option<usize>,
    count: Option<usize>,
}

#[derive(Deserialize)]
struct GridJson {
    #[serde(default)]
    y_edges: Vec<Option<f64>>,
    #[serde(default)]
    z_edges: Vec<Option<f64>>,
}

#[derive(Deserialize)]
struct ValuesJson {
    name: String,
    #[serde(default)]
    unit: String,
    #[serde(default)]
    value: Vec<Option<f64>>,
    #[serde(default)]
    standard_error: Vec<Option<f64>>,
}

#[derive(Deserialize)]
struct ScalarJson {
    name: String,
    value: Option<f64>,
    standard_error: Option<f64>,
}

#[derive(Deserialize)]
struct SettingsJson {
    batch_duration: Option<f64>,
}

#[derive(Deserialize)]
struct SteadyJson {
    verdict: Option<String>,
    largest_drift: Option<f64>,
}

#[derive(Deserialize)]
struct BatchesJson {
    #[serde(default)]
    names: Vec<String>,
    #[serde(default)]
    values: Vec<Vec<Option<f64>>>,
}

#[derive(Deserialize)]
struct AutocorrelationJson {
    series_time_step: Option<f64>,
    #[serde(default)]
    scalars: Vec<ScalarAutocorrelationJson>,
}

#[derive(Deserialize)]
struct ScalarAutocorrelationJson {
    name: String,
    tau_int: Option<f64>,
    tau_int_error: Option<f64>,
    effective_samples: Option<f64>,
    batch_duration_needed: Option<f64>,
    batches_long_enough: Option<bool>,
    not_estimated: Option<String>,
}

/// The `autocorrelation` section by scalar name (empty when the file has none).
fn autocorrelation_times(
    section: Option<AutocorrelationJson>,
) -> BTreeMap<String, AutocorrelationTime> {
    let Some(section) = section else {
        return BTreeMap::new();
    };
    let step = section.series_time_step.unwrap_or(f64::NAN);
    section
        .scalars
        .into_iter()
        .map(|s| {
            (
                s.name,
                AutocorrelationTime {
                    tau_int: s.tau_int.unwrap_or(f64::NAN),
                    tau_int_error: s.tau_int_error.unwrap_or(f64::NAN),
                    series_time_step: step,
                    effective_samples: s.effective_samples.unwrap_or(f64::NAN),
                    batch_duration_needed: s.batch_duration_needed.unwrap_or(f64::NAN),
                    batches_long_enough: s.batches_long_enough,
                    not_estimated: s.not_estimated,
                },
            )
        })
        .collect()
}

pub(super) fn numbers(values: &[Option<f64>]) -> Vec<f64> {
    values.iter().map(|v| v.unwrap_or(f64::NAN)).collect()
}

fn named_values(list: Vec<ValuesJson>) -> BTreeMap<String, FieldValues> {
    list.into_iter()
        .map(|v| {
            (
                v.name,
                FieldValues {
                    unit: v.unit,
                    value: numbers(&v.value),
                    standard_error: numbers(&v.standard_error),
                },
            )
        })
        .collect()
}

/// Most complete batches a fields file may claim (a billion: far beyond any run).
pub const MAX_COMPLETE_BATCHES: u64 = 1_000_000_000;

/// Largest aspect ratio the report takes (a rod of a hundred subspheres).
pub const MAX_ASPECT_RATIO: f64 = 100.0;

/// Refuse what no run can have written: a grid whose edges are not finite and increasing,
/// fields or profiles whose length is not the grid's, negative standard errors, more batches
/// than [`MAX_COMPLETE_BATCHES`]. The error names the entry, the value and what is allowed.
fn check_consistent(file: &FieldsJson, shown: &str) -> Result<(), CommandError> {
    let bad = |what: String| Err(CommandError::bad_input(format!("{shown}: {what}")));
    for (name, edges) in [
        ("grid.y_edges", &file.grid.y_edges),
        ("grid.z_edges", &file.grid.z_edges),
    ] {
        let values = numbers(edges);
        let increasing = values.windows(2).all(|w| w[1] > w[0]);
        if !values.is_empty()
            && (values.len() < 2 || !values.iter().all(|v| v.is_finite()) || !increasing)
        {
            return bad(format!(
                "{name} = {} values: allowed two or more finite, strictly increasing edges (m)",
                values.len()
            ));
        }
    }
    let ny = file.grid.y_edges.len().saturating_sub(1);
    let nz = file.grid.z_edges.len().saturating_sub(1);
    for (section, list, expected) in [
        ("cell_fields", &file.cell_fields, ny * nz),
        ("y_profiles", &file.y_profiles, ny),
        ("z_profiles", &file.z_profiles, nz),
    ] {
        for v in list {
            for (part, values) in [("value", &v.value), ("standard_error", &v.standard_error)] {
                if !values.is_empty() && values.len() != expected && expected > 0 {
                    return bad(format!(
                        "{section}[{}].{part} has {} entries: allowed {expected} (the grid's {ny} × {nz} cells)",
                        v.name,
                        values.len()
                    ));
                }
            }
            if let Some(e) = v.standard_error.iter().flatten().find(|e| **e < 0.0) {
                return bad(format!(
                    "{section}[{}].standard_error = {}: allowed ≥ 0 or null",
                    v.name,
                    lsc_shared::format::number(*e)
                ));
            }
        }
    }
    for s in &file.scalars {
        if let Some(e) = s.standard_error.filter(|e| *e < 0.0) {
            return bad(format!(
                "scalars[{}].standard_error = {}: allowed ≥ 0 or null",
                s.name,
                lsc_shared::format::number(e)
            ));
        }
    }
    if file.complete_batches > MAX_COMPLETE_BATCHES {
        return bad(format!(
            "complete_batches = {}: allowed 0 to {MAX_COMPLETE_BATCHES}",
            file.complete_batches
        ));
    }
    if let Some(shape) = file.run.as_ref().and_then(|r| {
        r.shapes.iter().find(|s| {
            s.aspect_ratio
                .is_some_and(|a| !(1.0..=MAX_ASPECT_RATIO).contains(&a))
        })
    }) {
        return bad(format!(
            "run.shapes aspect_ratio = {}: allowed 1 to {MAX_ASPECT_RATIO}",
            lsc_shared::format::number(shape.aspect_ratio.unwrap_or(f64::NAN))
        ));
    }
    Ok(())
}

/// Most bytes a gzipped fields file may inflate to (1 GiB: a 200 × 200 grid of every field is
/// well under 100 MB), so that a damaged or hostile archive cannot fill the memory.
pub const MAX_INFLATED_BYTES: u64 = 1 << 30;

/// The text of `path`, inflated when its name ends in `.gz` (`*.fields.json.gz`).
fn read_text(path: &Path) -> Result<String, String> {
    if !super::is_gzip(path) {
        return std::fs::read_to_string(path).map_err(|e| e.to_string());
    }
    use std::io::Read as _;
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut text = String::new();
    flate2::read::GzDecoder::new(file)
        .take(MAX_INFLATED_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| format!("not a gzipped text file: {e}"))?;
    if text.len() as u64 > MAX_INFLATED_BYTES {
        return Err(format!(
            "inflates to more than {MAX_INFLATED_BYTES} bytes (allowed: at most that)"
        ));
    }
    Ok(text)
}

/// Read a fields JSON file (format version [`FIELDS_FORMAT_VERSION`] only).
pub(super) fn read_fields_json(
    path: &Path,
    explicit: bool,
) -> Result<Result<RunResult, SkippedRun>, CommandError> {
    let shown = path.display();
    let text = read_text(path)
        .map_err(|e| CommandError::bad_input(format!("{shown}: cannot read it: {e}")))?;
    let document: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CommandError::bad_input(format!("{shown}: not a fields JSON file: {e}")))?;
    if !explicit && document.get("format_version").is_none() && document.get("grid").is_none() {
        return Ok(Err(SkippedRun {
            source: path.to_path_buf(),
            reason: "not a fields file (no format_version, no grid)".to_string(),
        }));
    }
    match document.get("format_version") {
        Some(serde_json::Value::Number(n))
            if n.as_u64() == Some(u64::from(FIELDS_FORMAT_VERSION)) => {}
        Some(other) => {
            return Err(CommandError::bad_input(format!(
                "{shown}: format_version = {other} (allowed: {FIELDS_FORMAT_VERSION}, the fields JSON of this lscd)"
            )));
        }
        None => {
            return Err(CommandError::bad_input(format!(
                "{shown}: format_version missing (a version-1 file; allowed: {FIELDS_FORMAT_VERSION}, re-run with this lscd)"
            )));
        }
    }
    let file: FieldsJson = serde_json::from_value(document).map_err(|e| {
        CommandError::bad_input(format!(
            "{shown}: not a fields JSON file of version {FIELDS_FORMAT_VERSION}: {e}"
        ))
    })?;
    check_consistent(&file, &shown.to_string())?;
    let skip = |reason: String| {
        Ok(Err(SkippedRun {
            source: path.to_path_buf(),
            reason,
        }))
    };
    let Some(run) = file.run else {
        return skip("no `run` description (scene, shapes): cannot tell its aspect ratio".into());
    };
    let info = RunInfo {
        scene: run.scene.unwrap_or_else(|| "?".to_string()),
        shapes: run
            .shapes
            .into_iter()
            .map(|s| lsc_engine::analysis::average::ShapeCount {
                aspect_ratio: s.aspect_ratio.unwrap_or(f64::NAN),
                layout: s.layout.unwrap_or_default(),
                subspheres: s.subspheres.unwrap_or(1),
                count: s.count.unwrap_or(0),
            })
            .collect(),
        shear_velocity: run.shear_velocity,
        end_time: run.end_time.unwrap_or(f64::NAN),
        wall_sphere_diameter: run.wall_sphere_diameter,
        floor: run.floor,
    };
    let grain = match grain_of(&info) {
        Ok(g) => g,
        Err(reason) => return skip(reason),
    };
    let scalars = file
        .scalars
        .into_iter()
        .map(|s| {
            (
                s.name,
                ScalarValue {
                    value: s.value.unwrap_or(f64::NAN),
                    standard_error: s.standard_error.unwrap_or(f64::NAN),
                },
            )
        })
        .collect();
    let steady = file.steady_state;
    let mut result = RunResult {
        name: run_name(path),
        source: path.to_path_buf(),
        origin: Origin::FieldsJson,
        scene: info.scene,
        grain,
        shear_velocity: info.shear_velocity,
        wall_sphere_diameter: info
            .wall_sphere_diameter
            .filter(|d| d.is_finite() && *d > 0.0),
        floor: info.floor,
        y_edges: numbers(&file.grid.y_edges),
        z_edges: numbers(&file.grid.z_edges),
        cells: named_values(file.cell_fields),
        y_profiles: named_values(file.y_profiles),
        z_profiles: named_values(file.z_profiles),
        scalars,
        complete_batches: file.complete_batches,
        batch_duration: file.settings.and_then(|s| s.batch_duration),
        steady_state: steady
            .as_ref()
            .and_then(|s| s.verdict.clone())
            .unwrap_or_else(|| "not recorded".to_string()),
        largest_drift: steady.and_then(|s| s.largest_drift),
        batch_means: file.batches.map(|b| BatchMeans {
            names: b.names,
            rows: b.values.iter().map(|r| numbers(r)).collect(),
        }),
        replicas: Vec::new(),
        autocorrelation: autocorrelation_times(file.autocorrelation),
    };
    result.complete_derived();
    Ok(Ok(result))
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_engine::scene::{BuildOptions, build, presets};

    /// The fields JSON of the demo averaged over `steps` steps (a sample every step), with its
    /// run description, as `lscd run --fields-out` writes it.
    fn demo_fields_json(steps: usize) -> serde_json::Value {
        let scene = presets::preset("demo")
            .unwrap_or_else(|known| panic!("demo not in {known:?}"))
            .scene;
        let mut sim = build(&scene, BuildOptions::default())
            .unwrap_or_else(|e| panic!("{e}"))
            .simulation;
        let mut average = lsc_engine::analysis::all_fields_average(
            &scene,
            sim.as_ref(),
            0.0,
            Some(1),
            Some(3.0 * sim.dt()),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        for _ in 0..steps {
            sim.step().unwrap_or_else(|e| panic!("{e}"));
            average.observe(sim.as_ref());
        }
        let mut fields = average.averages();
        fields.run = Some(RunInfo::of_scene(&scene));
        let text = fields.to_json().unwrap_or_else(|e| panic!("{e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"))
    }

    fn read(dir: &str, value: &serde_json::Value) -> RunResult {
        let dir =
            std::env::temp_dir().join(format!("lsc-fields-json-{dir}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        let path = dir.join("fields.json");
        std::fs::write(&path, value.to_string()).unwrap_or_else(|e| panic!("{e}"));
        let run = read_fields_json(&path, true)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|s| panic!("skipped: {}", s.reason));
        let _ = std::fs::remove_dir_all(&dir);
        run
    }

    #[test]
    fn the_engines_autocorrelation_section_is_read_into_the_run() {
        // 8 points of 4 samples: too few for an estimate, every scalar says why.
        let json = demo_fields_json(32);
        let run = read("short", &json);
        let mu = run
            .autocorrelation
            .get("friction_coefficient_band")
            .unwrap_or_else(|| panic!("{:?}", run.autocorrelation.keys()));
        assert!(mu.tau_int.is_nan() && mu.batches_long_enough.is_none());
        assert_eq!(mu.not_estimated.as_deref(), Some("too_few_points"));
        assert!(mu.series_time_step > 0.0, "{mu:?}");
        assert_eq!(
            run.autocorrelation.len(),
            json["scalars"].as_array().map_or(0, |s| s.len())
        );
        // A section with an estimate, as the engine writes one.
        let mut edited = json.clone();
        edited["autocorrelation"]["scalars"][0] = serde_json::json!({
            "name": "theta_x_mean", "tau_int": 0.05, "tau_int_error": 0.004,
            "window": 30, "undefined_points": 0, "effective_samples": 40.0,
            "batch_duration_needed": 0.5, "batches_long_enough": false, "not_estimated": null
        });
        let run = read("estimated", &edited);
        let theta = &run.autocorrelation["theta_x_mean"];
        assert_eq!((theta.tau_int, theta.tau_int_error), (0.05, 0.004));
        assert_eq!(theta.batches_long_enough, Some(false));
        assert_eq!(theta.not_estimated, None);
        // Files without the section (written before it) still read, with none.
        let mut older = json;
        older.as_object_mut().map(|o| o.remove("autocorrelation"));
        assert!(read("older", &older).autocorrelation.is_empty());
    }

    #[test]
    fn gzipped_fields_files_in_a_directory_read_as_replicas_of_one_scene() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/floor/fields");
        let files = crate::report::input::discover(&[dir]).unwrap_or_else(|e| panic!("{e}"));
        let names: Vec<String> = files
            .iter()
            .map(|f| f.shown.display().to_string())
            .collect();
        assert_eq!(names.len(), 6, "{names:?}");
        assert_eq!(names[0], "study-ar1-jittered-s11.fields.json.gz");
        let runs: Vec<RunResult> = files
            .iter()
            .map(|f| {
                crate::report::input::read_run(f)
                    .unwrap_or_else(|e| panic!("{e}"))
                    .unwrap_or_else(|s| panic!("skipped: {}", s.reason))
            })
            .collect();
        assert_eq!(runs[0].name, "study-ar1-jittered-s11");
        let (scenes, warnings) = crate::report::input::replicas::group_replicas(runs);
        assert!(warnings.is_empty(), "{warnings:?}");
        let grouped: Vec<(&str, usize)> = scenes
            .iter()
            .map(|s| (s.name.as_str(), s.replicas.len()))
            .collect();
        assert_eq!(
            grouped,
            [("study-ar1-jittered", 3), ("study-ar1-square", 3)]
        );
        // The same bytes unzipped read alike.
        let plain =
            std::env::temp_dir().join(format!("lsc-plain-{}.fields.json", std::process::id()));
        let mut text = String::new();
        use std::io::Read as _;
        flate2::read::GzDecoder::new(
            std::fs::File::open(&files[0].path).unwrap_or_else(|e| panic!("{e}")),
        )
        .read_to_string(&mut text)
        .unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(&plain, text).unwrap_or_else(|e| panic!("{e}"));
        let read = read_fields_json(&plain, true)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|s| panic!("skipped: {}", s.reason));
        let _ = std::fs::remove_file(&plain);
        // (NaN cells: compared bit by bit.)
        let bits = |r: &RunResult| -> Vec<(String, Vec<u64>)> {
            r.cells
                .iter()
                .map(|(k, f)| (k.clone(), f.value.iter().map(|v| v.to_bits()).collect()))
                .collect()
        };
        assert_eq!(bits(&read), bits(&scenes[0].replicas[0]));
        // A file that is no gzip is refused by name.
        let bad =
            std::env::temp_dir().join(format!("lsc-bad-{}.fields.json.gz", std::process::id()));
        std::fs::write(&bad, "{}").unwrap_or_else(|e| panic!("{e}"));
        let err = read_fields_json(&bad, true)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        let _ = std::fs::remove_file(&bad);
        assert!(
            err.contains("cannot read it: not a gzipped text file"),
            "{err}"
        );
    }
}
