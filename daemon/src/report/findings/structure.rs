//! The claims on the structure of the band: orientation θx (read off the z-averaged profile
//! θx(y), as the paper's Fig. 3a) and packing φ and the surface.

use super::claims::{Claim, Claims, Measurement, Trend, join_notes, scalar_only, subject_of};
use super::estimates::{describe, paired_difference, scalar_estimate, sig};
use super::readings::{Reading, ThetaProfile, estimate_of, theta_profile};
use super::{
    PAPER_LARGE_ASPECT_RATIO, PAPER_THETA_BAND_AR5, PAPER_THETA_OUTSIDE_AR5, PAPER_VALUE_TOLERANCE,
};
use crate::report::input::RunResult;
use crate::report::verdicts::{Sign, sign_verdict, value_verdict, within_margin_verdict};
use crate::stats::Estimate;
use std::f64::consts::PI;

/// How θx is read off the profile, for the method column.
const THETA_READING: &str = "θx(y), the z-averaged profile: in the band its minimum within W/2 of the band centre, outside the mean of the plateau ≥ 2 W from the centre and 2 cells from the walls (W the erf width at the surface)";

/// θx in the band minus outside, read off one run's profile.
fn theta_contrast(run: &RunResult) -> Option<Reading> {
    let ThetaProfile { band, outside } = theta_profile(run)?;
    let error = band
        .own_error
        .zip(outside.own_error)
        .map(|(a, b)| a.hypot(b));
    Some(Reading {
        value: band.value - outside.value,
        own_error: error,
    })
}

pub(super) fn orientation_claims(c: &mut Claims) {
    let below = Claim {
        id: "theta_band_below_outside",
        statement: "AR 5: θx inside the band is lower than outside (≈ 0.15π vs ≈ 0.27π)",
    };
    let runs = c.at_aspect_ratio(PAPER_LARGE_ASPECT_RATIO);
    let mut any = false;
    for run in &runs {
        let Some((e, note)) = estimate_of(run, theta_contrast) else {
            continue;
        };
        any = true;
        c.push(
            below,
            Measurement {
                subject: subject_of(run),
                method: format!(
                    "θx_band − θx_outside from {THETA_READING}; agrees if the 95 % interval is < 0"
                ),
                measured: describe(&e, "rad"),
                estimate: Some(e),
                verdict: sign_verdict(&e, Sign::Negative),
                note,
                judged_on: vec![run.name.clone()],
            },
        );
    }
    if !any {
        c.not_measured(below, "a run of AR 5 with the θx(y) profile and a band fit");
    }
    for (id, statement, inside, paper) in [
        (
            "theta_band_value",
            "AR 5: θx inside the band ≈ 0.15π",
            true,
            PAPER_THETA_BAND_AR5,
        ),
        (
            "theta_outside_value",
            "AR 5: θx outside the band ≈ 0.27π",
            false,
            PAPER_THETA_OUTSIDE_AR5,
        ),
    ] {
        let claim = Claim { id, statement };
        let mut any = false;
        for run in &runs {
            let read =
                |r: &RunResult| theta_profile(r).map(|p| if inside { p.band } else { p.outside });
            let Some((e, note)) = estimate_of(run, read) else {
                continue;
            };
            any = true;
            let method = format!(
                "{} from {THETA_READING}, against the paper's {} rad ± {:.0} %: agrees if the 95 % interval meets that band and is no wider, disagrees if it misses it",
                if inside {
                    "θx in the band"
                } else {
                    "θx outside"
                },
                sig(paper),
                100.0 * PAPER_VALUE_TOLERANCE
            );
            c.push(
                claim,
                Measurement {
                    subject: subject_of(run),
                    method,
                    measured: format!("{} = {:.3}π", describe(&e, "rad"), e.value / PI),
                    estimate: Some(e),
                    verdict: value_verdict(&e, paper, PAPER_VALUE_TOLERANCE),
                    note,
                    judged_on: vec![run.name.clone()],
                },
            );
        }
        if !any {
            c.not_measured(claim, "a run of AR 5 with the θx(y) profile and a band fit");
        }
    }
    c.trend(Trend {
        claim: Claim {
            id: "theta_mean_falls_with_ar",
            statement: "⟨θx⟩ decreases with AR for both layouts",
        },
        unit: "rad",
        sign: Sign::Negative,
        estimate_of: &|r| scalar_only(r, "theta_x_mean"),
        what: "theta_x_mean",
        subject_suffix: "",
    });
}

/// The tolerance of "the surface stays flat", m: one cell of the grid in z (the surface height
/// is read to no better), so never finer than the grid.
pub fn flat_surface_tolerance(run: &RunResult) -> f64 {
    match (run.z_edges.first(), run.z_edges.get(1)) {
        (Some(a), Some(b)) => (b - a).abs(),
        _ => f64::NAN,
    }
}

pub(super) fn packing_claims(c: &mut Claims) {
    c.sign_per_run(
        Claim {
            id: "phi_band_below_outside_spheres",
            statement: "AR 1: packing fraction in the band lower than outside (Reynolds dilatancy)",
        },
        Some(1.0),
        "",
        "φ_band − φ_outside (replica by replica, or batch by batch for one run); agrees if the 95 % interval is < 0",
        Sign::Negative,
        |r| paired_difference(r, "packing_fraction_band", "packing_fraction_outside_band"),
    );
    c.sign_per_run(
        Claim {
            id: "phi_band_above_outside_ar5",
            statement: "AR 5: packing fraction in the band higher than outside (compaction by alignment)",
        },
        Some(PAPER_LARGE_ASPECT_RATIO),
        "",
        "φ_band − φ_outside (replica by replica, or batch by batch for one run); agrees if the 95 % interval is > 0",
        Sign::Positive,
        |r| paired_difference(r, "packing_fraction_band", "packing_fraction_outside_band"),
    );
    c.sign_per_run(
        Claim {
            id: "surface_depression_ar5",
            statement: "AR 5: the surface is depressed at the shear band",
        },
        Some(PAPER_LARGE_ASPECT_RATIO),
        "m",
        "surface_depression_band (outside height − height at the band); agrees if the 95 % interval is > 0",
        Sign::Positive,
        |r| scalar_estimate(r, "surface_depression_band"),
    );
    let flat = Claim {
        id: "surface_flat_spheres",
        statement: "AR 1: the surface of spheres stays flat (no depression at the band)",
    };
    let spheres: Vec<&RunResult> = c.runs.iter().filter(|r| r.grain.is_sphere()).collect();
    let mut any = false;
    for run in spheres {
        let Some((e, error_note)) = scalar_estimate(run, "surface_depression_band") else {
            continue;
        };
        any = true;
        let tolerance = flat_surface_tolerance(run);
        let (verdict, why) = within_margin_verdict(&e, tolerance);
        c.push(
            flat,
            Measurement {
                subject: subject_of(run),
                method: format!(
                    "surface_depression_band within ± one grid cell in z ({} m, the resolution of the surface height): agrees if the 95 % interval lies inside, disagrees if it lies beyond",
                    sig(tolerance)
                ),
                measured: describe(&e, "m"),
                estimate: Some(e),
                verdict,
                note: join_notes(&[why, error_note]),
                judged_on: vec![run.name.clone()],
            },
        );
    }
    if !any {
        c.not_measured(flat, "a run of spheres (AR 1)");
    }
}

/// The estimate a per-run reading gives, without its note.
pub(super) fn reading_only(
    run: &RunResult,
    read: impl Fn(&RunResult) -> Option<Reading>,
) -> Option<Estimate> {
    estimate_of(run, read).map(|(e, _)| e)
}
