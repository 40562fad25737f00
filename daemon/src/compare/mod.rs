//! `lscd compare`: one cell from two sources (two codes, two builds, two settings) side by side,
//! every difference in units of the combined replica error.
//!
//! Each side is the replicas (`NAME-s<seed>`, [`crate::report::input::replicas`]) of one scene,
//! read by the report's reader ([`crate::report::input`]); every quantity is read off each
//! replica by the report's own readings ([`crate::report::findings::readings`]) and its error is
//! the scatter between them, s/√K. A difference A − B is judged by z = (A − B)/√(SE_A² + SE_B²):
//! [`Word::Agree`] for |z| < 2, [`Word::Differ`] for |z| ≥ 3, [`Word::Unclear`] between, and
//! [`Word::NotDecidable`] when a side has no error (one replica) or lacks the quantity. A profile
//! is summarised by Σ z_i²/n over its n bins with errors on both sides (judged by its root, read
//! like one z) and by its largest |z_i| and where.

mod output;
mod quantities;

pub use quantities::{Heights, ProfilePair, Row};

use crate::error::CommandError;
use crate::report::input::{self, RunResult, replicas};
use crate::stats::Estimate;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// |z| below which the sides agree.
pub const AGREE_BELOW_Z: f64 = 2.0;

/// |z| from which the sides differ.
pub const DIFFER_FROM_Z: f64 = 3.0;

/// What a row says about A − B.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Word {
    /// |z| < [`AGREE_BELOW_Z`].
    Agree,
    /// |z| ≥ [`DIFFER_FROM_Z`].
    Differ,
    /// In between.
    Unclear,
    /// A side has no error (one replica) or lacks the quantity.
    NotDecidable,
}

impl Word {
    /// The word for a (finite or infinite) z.
    pub fn of_z(z: f64) -> Self {
        if z.is_nan() {
            Self::NotDecidable
        } else if z.abs() < AGREE_BELOW_Z {
            Self::Agree
        } else if z.abs() >= DIFFER_FROM_Z {
            Self::Differ
        } else {
            Self::Unclear
        }
    }

    /// As the table writes it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Agree => "agree",
            Self::Differ => "differ",
            Self::Unclear => "unclear",
            Self::NotDecidable => "not decidable",
        }
    }
}

/// z of a difference over its combined error: 0 for no difference at no error, ±∞ for a
/// difference at no error, NaN when the error is unknown.
pub fn z_of(difference: f64, combined_error: f64) -> f64 {
    if !(difference.is_finite() && combined_error.is_finite()) {
        f64::NAN
    } else if combined_error > 0.0 {
        difference / combined_error
    } else if difference == 0.0 {
        0.0
    } else {
        difference.signum() * f64::INFINITY
    }
}

/// One side: its replicas of one scene, merged.
#[derive(Debug, Clone)]
pub struct Side {
    /// The label (`lscd`, `LAMMPS`, `square floor`).
    pub label: String,
    /// Which flag gave it (`--a`, `--b`).
    pub flag: &'static str,
    /// The scene: the merged replicas, or the single run.
    pub result: RunResult,
    /// The input files as the report names them.
    pub files: Vec<PathBuf>,
}

impl Side {
    /// Replicas K (1 for a single run).
    pub fn replica_count(&self) -> usize {
        self.result.replicas.len().max(1)
    }

    /// Mean ± s/√K of `statistic` over the replicas (ν = K − 1); with one replica its value
    /// with no error (NaN), batch means of one run being no error between fillings.
    pub fn estimate(&self, statistic: impl Fn(&RunResult) -> Option<f64>) -> Option<Estimate> {
        if self.result.replicas.len() >= 2 {
            return replicas::replica_estimate(&self.result, statistic);
        }
        statistic(&self.result)
            .filter(|v| v.is_finite())
            .map(|v| Estimate::new(v, f64::NAN, f64::NAN))
    }
}

/// What to compare: the two sides' inputs and labels.
#[derive(Debug, Clone)]
pub struct CompareRequest {
    /// Inputs of side A (directories or fields files, as `lscd report` takes them).
    pub a: Vec<PathBuf>,
    /// Label of side A.
    pub a_label: String,
    /// Inputs of side B.
    pub b: Vec<PathBuf>,
    /// Label of side B.
    pub b_label: String,
    /// d_p, m, for inputs that do not record it (None: the rows above the floor layers are not
    /// decidable for such inputs).
    pub wall_sphere_diameter: Option<f64>,
    /// The command line, for the provenance.
    pub command_line: String,
}

/// Longest label, characters.
pub const MAX_LABEL_CHARS: usize = 40;

fn check_label(flag: &str, label: &str) -> Result<(), CommandError> {
    if label.trim().is_empty() || label.chars().count() > MAX_LABEL_CHARS {
        return Err(CommandError::bad_input(format!(
            "{flag} = {}: allowed 1 to {MAX_LABEL_CHARS} characters, not all blank",
            lsc_shared::format::echoed(label)
        )));
    }
    Ok(())
}

/// Read one side: every input a fields file (or recording) of one scene's replicas.
fn read_side(
    flag: &'static str,
    label: &str,
    paths: &[PathBuf],
    wall_sphere_diameter: Option<f64>,
) -> Result<Side, CommandError> {
    let prefixed = |e: CommandError| CommandError::bad_input(format!("{flag}: {e}"));
    if paths.is_empty() {
        return Err(CommandError::bad_input(format!(
            "{flag}: no inputs (allowed: one or more fields files or directories of them)"
        )));
    }
    let files = input::discover(paths).map_err(prefixed)?;
    let mut runs = Vec::new();
    for file in &files {
        match input::read_run(file).map_err(prefixed)? {
            Ok(mut run) => {
                if run.wall_sphere_diameter.is_none() {
                    run.wall_sphere_diameter = wall_sphere_diameter;
                }
                runs.push(run);
            }
            Err(skip) => {
                return Err(CommandError::bad_input(format!(
                    "{flag}: {}: cannot be compared: {}",
                    skip.source.display(),
                    skip.reason
                )));
            }
        }
    }
    let (mut scenes, warnings) = replicas::group_replicas(runs);
    if scenes.len() != 1 {
        let names: Vec<&str> = scenes.iter().map(|s| s.name.as_str()).collect();
        let why = if warnings.is_empty() {
            String::new()
        } else {
            format!(" ({})", warnings.join("; "))
        };
        return Err(CommandError::bad_input(format!(
            "{flag}: scenes = {}{why}: allowed one scene per side (its replicas named NAME-s<seed>, of one grain, shear velocity, floor and grid)",
            names.join(", ")
        )));
    }
    Ok(Side {
        label: label.to_string(),
        flag,
        result: scenes.remove(0),
        files: files.into_iter().map(|f| f.shown).collect(),
    })
}

/// Refuse two sides whose cells differ: another grid, or another wall sphere diameter where
/// both record one.
fn check_same_cell(a: &Side, b: &Side) -> Result<(), CommandError> {
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300);
    let describe = |s: &Side, edges: &[f64]| {
        format!(
            "{} ({}) has {} edges, {} … {} m",
            s.flag,
            s.label,
            edges.len(),
            lsc_shared::format::number(edges.first().copied().unwrap_or(f64::NAN)),
            lsc_shared::format::number(edges.last().copied().unwrap_or(f64::NAN)),
        )
    };
    for (field, ea, eb) in [
        ("grid.y_edges", &a.result.y_edges, &b.result.y_edges),
        ("grid.z_edges", &a.result.z_edges, &b.result.z_edges),
    ] {
        let same = ea.len() == eb.len() && ea.iter().zip(eb.iter()).all(|(p, q)| close(*p, *q));
        if !same {
            return Err(CommandError::bad_input(format!(
                "{field}: {}, {}: allowed the same grid on both sides (coarse-grain both on one grid)",
                describe(a, ea),
                describe(b, eb)
            )));
        }
    }
    if let (Some(da), Some(db)) = (a.result.wall_sphere_diameter, b.result.wall_sphere_diameter)
        && !close(da, db)
    {
        return Err(CommandError::bad_input(format!(
            "run.wall_sphere_diameter: {} ({}) has {} m, {} ({}) has {} m: allowed the same cell on both sides",
            a.flag,
            a.label,
            lsc_shared::format::number(da),
            b.flag,
            b.label,
            lsc_shared::format::number(db)
        )));
    }
    Ok(())
}

/// The comparison: both sides, the rows and the profiles.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Side A.
    pub a: Side,
    /// Side B.
    pub b: Side,
    /// The three heights of the height rows and v_x(y) profiles (None without a band fit).
    pub heights: Option<Heights>,
    /// One row per scalar quantity.
    pub rows: Vec<Row>,
    /// One per profile.
    pub profiles: Vec<ProfilePair>,
    /// The command line.
    pub command_line: String,
}

/// Read both sides, check that they are one cell, and compare them.
pub fn compare(request: &CompareRequest) -> Result<Comparison, CommandError> {
    check_label("--a-label", &request.a_label)?;
    check_label("--b-label", &request.b_label)?;
    if request.a_label == request.b_label {
        return Err(CommandError::bad_input(format!(
            "--b-label = {}: allowed a label other than --a-label's",
            lsc_shared::format::echoed(&request.b_label)
        )));
    }
    if let Some(d) = request.wall_sphere_diameter
        && !(d.is_finite() && d > 0.0)
    {
        return Err(CommandError::bad_input(format!(
            "--wall-sphere-diameter = {}: allowed a finite length > 0 (m)",
            lsc_shared::format::number(d)
        )));
    }
    let a = read_side(
        "--a",
        &request.a_label,
        &request.a,
        request.wall_sphere_diameter,
    )?;
    let b = read_side(
        "--b",
        &request.b_label,
        &request.b,
        request.wall_sphere_diameter,
    )?;
    check_same_cell(&a, &b)?;
    let heights = quantities::heights(&a, &b);
    let rows = quantities::rows(&a, &b, heights.as_ref());
    let profiles = quantities::profiles(&a, &b, heights.as_ref());
    Ok(Comparison {
        a,
        b,
        heights,
        rows,
        profiles,
        command_line: request.command_line.clone(),
    })
}

/// Compare, and write `compare.md`, `compare.json` and the figures into `out`; the files
/// written.
pub fn build_comparison(
    request: &CompareRequest,
    out: &Path,
) -> Result<(Comparison, Vec<PathBuf>), CommandError> {
    let comparison = compare(request)?;
    crate::report::prepare_output_directory(out)?;
    let written = output::write(&comparison, out)?;
    Ok((comparison, written))
}

/// The rows table alone, as `lscd compare` prints it.
pub fn rows_table(comparison: &Comparison) -> String {
    output::rows_table(comparison)
}

#[cfg(test)]
mod tests;
