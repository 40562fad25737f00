//! The claims on the structure of the band: orientation θx and packing φ.

use super::claims::{Claim, Claims, Measurement, scalar_only};
use super::estimates::{describe, paired_difference, scalar_estimate, sig};
use super::{
    PAPER_LARGE_ASPECT_RATIO, PAPER_THETA_BAND_AR5, PAPER_THETA_OUTSIDE_AR5, PAPER_VALUE_TOLERANCE,
};
use crate::report::input::RunResult;
use crate::report::verdicts::{Sign, near_zero_verdict, value_verdict};
use std::f64::consts::PI;

pub(super) fn orientation_claims(c: &mut Claims) {
    const BELOW: &str = "AR 5: θx inside the band is lower than outside (≈ 0.15π vs ≈ 0.27π)";
    c.sign_per_run(
        Claim {
            id: "theta_band_below_outside",
            statement: BELOW,
        },
        Some(PAPER_LARGE_ASPECT_RATIO),
        "rad",
        "θx_band − θx_outside (batch-wise difference); agrees if the 95 % interval is < 0",
        Sign::Negative,
        |r| paired_difference(r, "theta_x_band", "theta_x_outside_band"),
    );
    for (id, statement, name, paper) in [
        (
            "theta_band_value",
            "AR 5: θx inside the band ≈ 0.15π",
            "theta_x_band",
            PAPER_THETA_BAND_AR5,
        ),
        (
            "theta_outside_value",
            "AR 5: θx outside the band ≈ 0.27π",
            "theta_x_outside_band",
            PAPER_THETA_OUTSIDE_AR5,
        ),
    ] {
        let claim = Claim { id, statement };
        let runs = c.at_aspect_ratio(PAPER_LARGE_ASPECT_RATIO);
        let mut any = false;
        for run in runs {
            let Some((e, note)) = scalar_estimate(run, name) else {
                continue;
            };
            any = true;
            let method = format!(
                "{name} against the paper's {} rad ± {:.0} %: agrees if the 95 % interval meets that band and is no wider, disagrees if it misses it",
                sig(paper),
                100.0 * PAPER_VALUE_TOLERANCE
            );
            c.push(
                claim,
                Measurement {
                    subject: run.grain.label(),
                    method: method.to_string(),
                    measured: format!("{} = {:.3}π", describe(&e, "rad"), e.value / PI),
                    estimate: Some(e),
                    verdict: value_verdict(&e, paper, PAPER_VALUE_TOLERANCE),
                    note,
                },
            );
        }
        if !any {
            c.not_measured(claim, "a run of AR 5");
        }
    }
    c.trend(
        Claim {
            id: "theta_mean_falls_with_ar",
            statement: "⟨θx⟩ decreases with AR for both layouts",
        },
        "rad",
        Sign::Negative,
        &|r| scalar_only(r, "theta_x_mean"),
        "theta_x_mean",
    );
}

pub(super) fn packing_claims(c: &mut Claims) {
    c.sign_per_run(
        Claim {
            id: "phi_band_below_outside_spheres",
            statement: "AR 1: packing fraction in the band lower than outside (Reynolds dilatancy)",
        },
        Some(1.0),
        "",
        "φ_band − φ_outside (batch-wise difference); agrees if the 95 % interval is < 0",
        Sign::Negative,
        |r| paired_difference(r, "packing_fraction_band", "packing_fraction_outside_band"),
    );
    c.sign_per_run(Claim { id: "phi_band_above_outside_ar5", statement: "AR 5: packing fraction in the band higher than outside (compaction by alignment)" }, Some(PAPER_LARGE_ASPECT_RATIO), "", "φ_band − φ_outside (batch-wise difference); agrees if the 95 % interval is > 0", Sign::Positive, |r| paired_difference(r, "packing_fraction_band", "packing_fraction_outside_band"));
    c.sign_per_run(Claim { id: "surface_depression_ar5", statement: "AR 5: the surface is depressed at the shear band" }, Some(PAPER_LARGE_ASPECT_RATIO), "m", "surface_depression_band (outside height − height at the band); agrees if the 95 % interval is > 0", Sign::Positive, |r| scalar_estimate(r, "surface_depression_band"));
    const FLAT: &str = "AR 1: the surface of spheres stays flat (no depression at the band)";
    let spheres: Vec<&RunResult> = c.runs.iter().filter(|r| r.grain.is_sphere()).collect();
    let mut any = false;
    for run in spheres {
        let Some((e, inflation)) = scalar_estimate(run, "surface_depression_band") else {
            continue;
        };
        any = true;
        let (reference, reference_note) =
            match largest_ar_reference(c.runs, "surface_depression_band") {
                Some((v, label)) => (v, format!("reference depression of {label} = {} m", sig(v))),
                None => (
                    f64::NAN,
                    "no larger AR with a depression to compare with".to_string(),
                ),
            };
        let (verdict, why) = near_zero_verdict(&e, reference);
        c.push(Claim { id: "surface_flat_spheres", statement: FLAT }, Measurement { subject: run.grain.label(), method: "surface_depression_band ≈ 0: agrees if the 95 % interval contains 0 with a half-width ≤ 25 % of the reference (or lies within ±10 % of it)".to_string(), measured: describe(&e, "m"), estimate: Some(e), verdict, note: [reference_note, why, inflation]
                .into_iter()
                .filter(|s| !s.is_empty())
                .collect::<Vec<_>>()
                .join("; ") });
    }
    if !any {
        c.not_measured(
            Claim {
                id: "surface_flat_spheres",
                statement: FLAT,
            },
            "a run of spheres (AR 1)",
        );
    }
}

/// The magnitude of `name` at the largest AR among the non-sphere runs (the larger |value|
/// when both layouts have it), with the subject it came from.
pub(super) fn largest_ar_reference(runs: &[RunResult], name: &str) -> Option<(f64, String)> {
    let largest = runs
        .iter()
        .filter(|r| !r.grain.is_sphere() && r.scalar(name).is_some())
        .map(|r| r.grain.aspect_ratio)
        .fold(f64::NAN, f64::max);
    runs.iter()
        .filter(|r| (r.grain.aspect_ratio - largest).abs() < 1e-6 && !r.grain.is_sphere())
        .filter_map(|r| Some((r.scalar(name)?.value.abs(), r.grain.label())))
        .max_by(|a, b| a.0.total_cmp(&b.0))
}
