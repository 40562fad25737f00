//! Replicas: runs of one scene filled with different seeds, merged into one [`RunResult`] whose
//! values are the replicas' means and whose standard errors are the scatter between them.
//!
//! Batch means of one run understate the scatter between trajectories (here about threefold):
//! the error a claim can trust comes from independent fillings. Replicas are recognised by name,
//! as `lscd sweep --replicas` and `--seeds` name them: `NAME-s<seed>` (a run directory or file
//! stem). Runs whose names differ only by that suffix are one scene's replicas when they also
//! agree in grain, shear velocity, floor and grid; otherwise they stay apart, with a warning.

use super::{FieldValues, Origin, RunResult, ScalarValue};
use crate::sweep::replica_of;
use std::collections::BTreeMap;

/// Why two runs cannot be replicas of one scene (None when they can).
fn mismatch(a: &RunResult, b: &RunResult) -> Option<String> {
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300);
    if a.grain != b.grain {
        return Some(format!("{} and {}", a.grain.label(), b.grain.label()));
    }
    match (a.shear_velocity, b.shear_velocity) {
        (Some(x), Some(y)) if !close(x, y) => {
            return Some(format!("shear velocity {x} and {y} m/s"));
        }
        (None, Some(_)) | (Some(_), None) => return Some("a cell and none".to_string()),
        _ => {}
    }
    if a.floor != b.floor {
        return Some(format!("floors {:?} and {:?}", a.floor, b.floor));
    }
    let same_edges = |x: &[f64], y: &[f64]| {
        x.len() == y.len() && x.iter().zip(y).all(|(p, q)| close(*p, *q) || p == q)
    };
    if !same_edges(&a.y_edges, &b.y_edges) || !same_edges(&a.z_edges, &b.z_edges) {
        return Some("different grids".to_string());
    }
    None
}

/// Mean, standard error s/√n and count of the finite values of `values`.
fn mean_and_scatter(values: impl Iterator<Item = f64>) -> (f64, f64, usize) {
    let finite: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    let n = finite.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    let mean = finite.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, f64::NAN, n);
    }
    let variance = finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, (variance / n as f64).sqrt(), n)
}

/// Per name, the replica mean and scatter of the fields every member has (same length).
fn merge_fields(
    members: &[RunResult],
    of: impl Fn(&RunResult) -> &BTreeMap<String, FieldValues>,
) -> BTreeMap<String, FieldValues> {
    let mut out = BTreeMap::new();
    for (name, first) in of(&members[0]) {
        let all: Option<Vec<&FieldValues>> = members
            .iter()
            .map(|m| {
                of(m)
                    .get(name)
                    .filter(|f| f.value.len() == first.value.len())
            })
            .collect();
        let Some(all) = all else { continue };
        let (mut value, mut standard_error) = (Vec::new(), Vec::new());
        for k in 0..first.value.len() {
            let (mean, se, _) = mean_and_scatter(all.iter().map(|f| f.at(k)));
            value.push(mean);
            standard_error.push(se);
        }
        out.insert(
            name.clone(),
            FieldValues {
                unit: first.unit.clone(),
                value,
                standard_error,
            },
        );
    }
    out
}

/// The replicas `members` (two or more, checked alike) merged under the scene name `base`.
fn merge(base: &str, members: Vec<RunResult>) -> RunResult {
    let first = &members[0];
    let mut scalars = BTreeMap::new();
    for name in first.scalars.keys() {
        let (value, standard_error, n) = mean_and_scatter(
            members
                .iter()
                .map(|m| m.scalar(name).map_or(f64::NAN, |s| s.value)),
        );
        if n == members.len() {
            scalars.insert(
                name.clone(),
                ScalarValue {
                    value,
                    standard_error,
                },
            );
        }
    }
    let drifting: Vec<&str> = members
        .iter()
        .filter(|m| m.steady_state.starts_with("drifting"))
        .map(|m| m.name.as_str())
        .collect();
    let steady_state = if !drifting.is_empty() {
        format!("drifting ({})", drifting.join(", "))
    } else if members.iter().all(|m| m.steady_state == "steady") {
        "steady".to_string()
    } else {
        first.steady_state.clone()
    };
    RunResult {
        name: base.to_string(),
        source: match first.source.parent().and_then(|p| p.parent()) {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => std::path::PathBuf::from("."),
        },
        origin: if members.iter().all(|m| m.origin == Origin::FieldsJson) {
            Origin::FieldsJson
        } else {
            Origin::Recording
        },
        scene: base.to_string(),
        grain: first.grain,
        shear_velocity: first.shear_velocity,
        wall_sphere_diameter: first.wall_sphere_diameter,
        floor: first.floor,
        y_edges: first.y_edges.clone(),
        z_edges: first.z_edges.clone(),
        cells: merge_fields(&members, |m| &m.cells),
        y_profiles: merge_fields(&members, |m| &m.y_profiles),
        z_profiles: merge_fields(&members, |m| &m.z_profiles),
        scalars,
        complete_batches: members
            .iter()
            .map(|m| m.complete_batches)
            .min()
            .unwrap_or(0),
        batch_duration: first.batch_duration,
        steady_state,
        largest_drift: members
            .iter()
            .filter_map(|m| m.largest_drift)
            .reduce(f64::max),
        batch_means: None,
        // Each replica keeps its own τ_int (in `replicas`); a mean of them would hide the longest.
        autocorrelation: BTreeMap::new(),
        replicas: members,
    }
}

/// The runs with the replicas of each scene merged into one result (in the order of their
/// first replica), and a warning for every set of like-named runs that cannot be replicas.
pub fn group_replicas(runs: Vec<RunResult>) -> (Vec<RunResult>, Vec<String>) {
    let mut groups: Vec<(String, Vec<RunResult>)> = Vec::new();
    let mut warnings = Vec::new();
    for run in runs {
        let Some((base, _)) = replica_of(&run.name) else {
            groups.push((run.name.clone(), vec![run]));
            continue;
        };
        let base = base.to_string();
        let same_scene = |(b, members): &&mut (String, Vec<RunResult>)| {
            *b == base && replica_of(&members[0].name).is_some()
        };
        match groups.iter_mut().find(same_scene) {
            Some((_, members)) => match mismatch(&members[0], &run) {
                None => members.push(run),
                Some(why) => {
                    warnings.push(format!(
                        "{} and {}: named as replicas of {base} but differ ({why}): reported apart",
                        members[0].name, run.name
                    ));
                    groups.push((run.name.clone(), vec![run]));
                }
            },
            None => groups.push((base, vec![run])),
        }
    }
    let merged = groups
        .into_iter()
        .map(|(base, mut members)| {
            if members.len() == 1 {
                members.remove(0)
            } else {
                merge(&base, members)
            }
        })
        .collect();
    (merged, warnings)
}

/// The scatter between a result's replicas against the errors its runs claim for themselves.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReplicaScatter {
    /// Replicas K.
    pub replicas: usize,
    /// Standard error of the replica mean from the scatter between replicas, s/√K.
    pub between: f64,
    /// Standard error of the replica mean the runs' own (batch-means) errors give,
    /// √(Σ SEᵢ²)/K.
    pub within: f64,
}

impl ReplicaScatter {
    /// between / within: how far the batch means of one run understate the error (1 when
    /// they are right).
    pub fn ratio(&self) -> f64 {
        self.between / self.within
    }
}

/// The scatter of scalar `name` between the replicas of `run` (None for a single run or when a
/// replica lacks it).
pub fn replica_scatter(run: &RunResult, name: &str) -> Option<ReplicaScatter> {
    if run.replicas.len() < 2 {
        return None;
    }
    let values: Option<Vec<ScalarValue>> = run.replicas.iter().map(|r| r.scalar(name)).collect();
    let values = values?;
    let k = values.len() as f64;
    let (_, between, _) = mean_and_scatter(values.iter().map(|v| v.value));
    let within = values
        .iter()
        .map(|v| v.standard_error.powi(2))
        .sum::<f64>()
        .sqrt()
        / k;
    Some(ReplicaScatter {
        replicas: values.len(),
        between,
        within,
    })
}

/// Mean ± s/√K (ν = K − 1) of `statistic` over the replicas of `run`, when it has two or more
/// and the statistic is finite for at least two of them; `None` otherwise.
pub fn replica_estimate(
    run: &RunResult,
    statistic: impl Fn(&RunResult) -> Option<f64>,
) -> Option<crate::stats::Estimate> {
    if run.replicas.len() < 2 {
        return None;
    }
    let (mean, se, n) = mean_and_scatter(
        run.replicas
            .iter()
            .map(|r| statistic(r).unwrap_or(f64::NAN)),
    );
    (n >= 2).then(|| crate::stats::Estimate::new(mean, se, (n - 1) as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::input::{Grain, Origin};
    use std::path::PathBuf;

    fn run(name: &str, v: f64, se: f64) -> RunResult {
        RunResult {
            name: name.to_string(),
            source: PathBuf::from(format!("sweep/{name}/fields.json")),
            origin: Origin::FieldsJson,
            scene: name.to_string(),
            grain: Grain {
                aspect_ratio: 1.0,
                subspheres: 1,
                layout: None,
            },
            shear_velocity: Some(0.1),
            wall_sphere_diameter: Some(0.00855),
            floor: None,
            y_edges: vec![0.0, 1.0],
            z_edges: vec![0.0, 1.0],
            cells: BTreeMap::from([(
                "pressure".to_string(),
                FieldValues {
                    unit: "Pa".into(),
                    value: vec![v],
                    standard_error: vec![se],
                },
            )]),
            y_profiles: BTreeMap::new(),
            z_profiles: BTreeMap::new(),
            scalars: BTreeMap::from([(
                "n1_band".to_string(),
                ScalarValue {
                    value: v,
                    standard_error: se,
                },
            )]),
            complete_batches: 6,
            batch_duration: Some(1.0),
            steady_state: "steady".into(),
            largest_drift: Some(1.0),
            batch_means: None,
            replicas: Vec::new(),
            autocorrelation: BTreeMap::new(),
        }
    }

    #[test]
    fn replicas_merge_into_their_mean_with_the_scatter_as_error() {
        let runs = vec![
            run("a-s1", 1.0, 0.1),
            run("b", 5.0, 0.1),
            run("a-s2", 2.0, 0.1),
            run("a-s3", 3.0, 0.1),
        ];
        let (merged, warnings) = group_replicas(runs);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(merged.len(), 2);
        let a = &merged[0];
        assert_eq!((a.name.as_str(), a.replicas.len()), ("a", 3));
        let n1 = a.scalar("n1_band").unwrap();
        // Mean 2, s = 1, SE = 1/√3.
        assert!((n1.value - 2.0).abs() < 1e-12);
        assert!((n1.standard_error - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!((a.cells["pressure"].error_at(0) - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        let scatter = replica_scatter(a, "n1_band").unwrap();
        // Within: √(3 × 0.01)/3 = 0.0577; between 0.577: ten times the batch errors.
        assert!((scatter.ratio() - 10.0).abs() < 1e-9, "{scatter:?}");
        let e = replica_estimate(a, |r| r.scalar("n1_band").map(|s| s.value * 2.0)).unwrap();
        assert!((e.value - 4.0).abs() < 1e-12 && e.dof == 2.0);
        assert!(replica_scatter(&merged[1], "n1_band").is_none());
        assert!(replica_estimate(&merged[1], |_| Some(1.0)).is_none());
    }

    #[test]
    fn like_named_runs_of_different_cells_stay_apart() {
        let mut other = run("a-s2", 2.0, 0.1);
        other.shear_velocity = Some(0.038);
        let (merged, warnings) = group_replicas(vec![run("a-s1", 1.0, 0.1), other]);
        assert_eq!(merged.len(), 2);
        assert!(warnings[0].contains("shear velocity"), "{warnings:?}");
    }
}
