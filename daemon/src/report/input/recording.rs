//! Reading an MCAP recording (its last fields frame and its scene) into a [`RunResult`].

use super::{FieldValues, Origin, RunResult, ScalarValue, SkippedRun, grain_of, run_name};
use crate::error::CommandError;
use lsc_engine::analysis::average::RunInfo;
use lsc_shared::fields::{CATALOGUE, Shape};
use lsc_shared::record::{
    METADATA_SCENE, RecordedItem, RecordingReader, TOPIC_FIELDS, decode_fields,
};
use lsc_shared::scene::Scene;
use std::collections::BTreeMap;
use std::path::Path;

/// Read the last fields frame of an MCAP recording and its scene, with the guarded reader
/// (`lsc_shared::record::RecordingReader`). A damaged recording is skipped with the damage as
/// its reason: its last frame readable may not be the run's last.
pub(super) fn read_recording(path: &Path) -> Result<Result<RunResult, SkippedRun>, CommandError> {
    let shown = path.display();
    let bytes = std::fs::read(path)
        .map_err(|e| CommandError::bad_input(format!("{shown}: cannot read it: {e}")))?;
    let mut reader = RecordingReader::new(&bytes)
        .map_err(|e| CommandError::bad_input(format!("{shown}: {e}")))?;
    let mut last = None;
    let mut undecodable = None;
    let mut scene_toml = None;
    for item in reader.by_ref() {
        let message = match item {
            RecordedItem::Message(m) => m,
            RecordedItem::Metadata(m) => {
                if m.name == METADATA_SCENE && scene_toml.is_none() {
                    scene_toml = Some(m.metadata.get("toml").cloned());
                }
                continue;
            }
        };
        if message.channel.topic != TOPIC_FIELDS {
            continue;
        }
        match decode_fields(&message.data) {
            Ok(frame) => last = Some(frame),
            Err(e) => {
                undecodable.get_or_insert(e.to_string());
            }
        }
    }
    let damage = reader.damage_report();
    let Some(frame) = last else {
        return Err(CommandError::bad_input(format!(
            "{shown}: no fields frames on {TOPIC_FIELDS}{}{} (allowed: a recording of a run with field averages)",
            undecodable
                .map(|e| format!(" that could be decoded (first error: {e})"))
                .unwrap_or_default(),
            damage
                .as_ref()
                .map(|d| format!("; {d}"))
                .unwrap_or_default()
        )));
    };
    let skip = |reason: String| {
        Ok(Err(SkippedRun {
            source: path.to_path_buf(),
            reason,
        }))
    };
    if let Some(damage) = damage {
        return skip(format!(
            "the recording is {damage}\n  its last fields frame readable may not be the run's last"
        ));
    }
    let scene = match scene_of_recording(scene_toml) {
        Ok(s) => s,
        Err(reason) => return skip(reason),
    };
    let info = RunInfo::of_scene(&scene);
    let grain = match grain_of(&info) {
        Ok(g) => g,
        Err(reason) => return skip(reason),
    };
    let to_f64 = |s: &[f32]| s.iter().map(|&v| f64::from(v)).collect::<Vec<f64>>();
    let (mut cells, mut y_profiles, mut z_profiles, mut scalars) = (
        BTreeMap::new(),
        BTreeMap::new(),
        BTreeMap::new(),
        BTreeMap::new(),
    );
    for entry in CATALOGUE {
        let Some(v) = frame.get(entry.name) else {
            continue;
        };
        let values = FieldValues {
            unit: entry.unit.to_string(),
            value: to_f64(v.value),
            standard_error: to_f64(v.error),
        };
        let name = entry.name.to_string();
        match entry.shape {
            Shape::Cells => {
                cells.insert(name, values);
            }
            Shape::AlongY => {
                y_profiles.insert(name, values);
            }
            Shape::AlongZ => {
                z_profiles.insert(name, values);
            }
            Shape::Scalar => {
                scalars.insert(
                    name,
                    ScalarValue {
                        value: values.at(0),
                        standard_error: values.error_at(0),
                    },
                );
            }
        }
    }
    let batches = frame.header.complete_batches;
    let averaged = frame.header.averaged_time_s;
    let mut result = RunResult {
        name: run_name(path),
        source: path.to_path_buf(),
        origin: Origin::Recording,
        scene: info.scene,
        grain,
        shear_velocity: info.shear_velocity,
        wall_sphere_diameter: info.wall_sphere_diameter,
        floor: info.floor,
        y_edges: to_f64(frame.y_edges()),
        z_edges: to_f64(frame.z_edges()),
        cells,
        y_profiles,
        z_profiles,
        scalars,
        complete_batches: batches,
        batch_duration: (batches > 0 && averaged.is_finite()).then(|| averaged / batches as f64),
        steady_state: "not recorded".to_string(),
        largest_drift: None,
        batch_means: None,
        replicas: Vec::new(),
        autocorrelation: BTreeMap::new(),
    };
    result.complete_derived();
    Ok(Ok(result))
}

/// The scene of a recording from the `toml` of its [`METADATA_SCENE`] record (`None`: no such
/// record; `Some(None)`: one without `toml`).
fn scene_of_recording(toml: Option<Option<String>>) -> Result<Scene, String> {
    let toml =
        toml.ok_or_else(|| format!("no {METADATA_SCENE} metadata: cannot tell the grain shape"))?;
    let toml = toml.ok_or_else(|| format!("metadata {METADATA_SCENE} has no `toml`"))?;
    Scene::from_toml(&toml).map_err(|e| format!("the recorded scene does not parse: {e}"))
}
