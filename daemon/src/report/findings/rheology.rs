//! The claims on the rheology: normal stress differences (over the band above the bottom 2 d,
//! where the floor's layering does not set them), the friction coefficient (as the slope of
//! τ(P) and as the mean τ/P) and the viscosity.

use super::LAYOUTS;
use super::claims::{
    Claim, Claims, Measurement, Trend, available, distinct_count, join_notes, series, subject_of,
};
use super::estimates::{describe, sig};
use super::readings::{
    Reading, common_shear_stress, estimate_of, friction_mean_ratio, friction_slope,
    log_viscosity_at, log_viscosity_points, normal_stress, normal_stress_ratio,
    rate_independent_viscosity_slope, sigma_xx_at, stress_cells, viscosity_slope,
};
use super::structure::reading_only;
use crate::report::input::RunResult;
use crate::report::verdicts::{
    NEAR_ZERO_PRESSURE_FRACTION, Sign, all_of, saturation_verdict, sign_verdict,
    within_margin_verdict,
};
use crate::stats::{Estimate, difference, linear_combination};
use lsc_shared::scene::Layout;

/// The band the verdicts on N1–N3 use, and why.
const STRESS_BAND: &str = "over the band above the bottom 2 d (the layers below order against the floor, with N of ±100 Pa alternating layer by layer on every floor tried; the paper does not say how its floor is built)";

/// A sign claim on one normal stress difference, per run, with the whole band in the note.
fn normal_stress_sign(c: &mut Claims, claim: Claim, n: &'static str, sign: Sign) {
    let runs: &[RunResult] = c.runs;
    let mut any = false;
    for run in runs {
        let Some((e, note)) = estimate_of(run, |r| normal_stress(r, n, true)) else {
            continue;
        };
        any = true;
        let whole = estimate_of(run, |r| normal_stress(r, n, false))
            .map(|(w, _)| format!("whole band {}", describe(&w, "Pa")))
            .unwrap_or_default();
        let (_, which) = stress_cells(run, true);
        c.push(
            claim,
            Measurement {
                subject: subject_of(run),
                method: format!(
                    "{n} {STRESS_BAND}; agrees if the 95 % interval is {}",
                    if sign == Sign::Negative { "< 0" } else { "> 0" }
                ),
                measured: describe(&e, "Pa"),
                estimate: Some(e),
                verdict: sign_verdict(&e, sign),
                note: join_notes(&[format!("cells: {which}"), whole, note]),
                judged_on: vec![run.name.clone()],
            },
        );
    }
    if !any {
        c.not_measured(claim, "a run with the diagonal stresses");
    }
}

pub(super) fn normal_stress_claims(c: &mut Claims) {
    normal_stress_sign(
        c,
        Claim {
            id: "n1_negative",
            statement: "N1 = σxx − σyy < 0 for all AR",
        },
        "n1",
        Sign::Negative,
    );
    c.trend(Trend {
        claim: Claim {
            id: "n1_magnitude_grows_with_ar",
            statement: "|N1| increases with AR",
        },
        unit: "Pa",
        sign: Sign::Negative,
        estimate_of: &|r| reading_only(r, |x| normal_stress(x, "n1", true)),
        what: "N1 above the bottom 2 d (N1 < 0, so a growing |N1| falls)",
        subject_suffix: "",
    });
    normal_stress_sign(
        c,
        Claim {
            id: "n2_positive",
            statement: "N2 = σyy − σzz > 0 for all AR",
        },
        "n2",
        Sign::Positive,
    );
    let n3 = Claim {
        id: "n3_changes_sign",
        statement: "N3 = σzz − σxx goes from negative to positive as AR rises from 1 to 5",
    };
    for layout in LAYOUTS {
        let points: Vec<(&RunResult, Estimate)> = series(c.runs, layout)
            .into_iter()
            .filter_map(|r| Some((r, reading_only(r, |x| normal_stress(x, "n3", true))?)))
            .collect();
        let subject = format!("{} series", layout.as_str());
        if distinct_count(points.iter().map(|p| p.0.grain.aspect_ratio)) < 2 {
            let note = format!(
                "needs ≥ 2 aspect ratios in the {} series ({})",
                layout.as_str(),
                available(c.runs)
            );
            c.not_measured_in(n3, subject, note);
            continue;
        }
        let (first, last) = (&points[0], &points[points.len() - 1]);
        let verdict = all_of(&[
            sign_verdict(&first.1, Sign::Negative),
            sign_verdict(&last.1, Sign::Positive),
        ]);
        c.push(
            n3,
            Measurement {
                subject,
                method: format!(
                    "n3 {STRESS_BAND} at the smallest AR < 0 and at the largest AR > 0 (both 95 % intervals)"
                ),
                measured: format!(
                    "{}: {}; {}: {}",
                    first.0.grain.label(),
                    describe(&first.1, "Pa"),
                    last.0.grain.label(),
                    describe(&last.1, "Pa")
                ),
                estimate: None,
                verdict,
                note: String::new(),
                judged_on: vec![first.0.name.clone(), last.0.name.clone()],
            },
        );
    }
    let zero = Claim {
        id: "n_zero_for_spheres",
        statement: "AR 1: N1, N2, N3 all nearly zero for spheres",
    };
    let spheres: Vec<&RunResult> = c.runs.iter().filter(|r| r.grain.is_sphere()).collect();
    if spheres.is_empty() {
        c.not_measured(zero, "a run of spheres (AR 1)");
    }
    for run in spheres {
        for n in ["n1", "n2", "n3"] {
            let Some((e, note)) = estimate_of(run, |r| normal_stress_ratio(r, n, true)) else {
                continue;
            };
            let (verdict, why) = within_margin_verdict(&e, NEAR_ZERO_PRESSURE_FRACTION);
            let whole = estimate_of(run, |r| normal_stress_ratio(r, n, false))
                .map(|(w, _)| format!("whole band {n}/P = {}", describe(&w, "")))
                .unwrap_or_default();
            c.push(
                zero,
                Measurement {
                    subject: format!("{} {n}/P", subject_of(run)),
                    method: format!(
                        "{n}/P {STRESS_BAND}: ≈ 0 if the 95 % interval lies within ±{NEAR_ZERO_PRESSURE_FRACTION} (|N| below 5 % of the pressure), not ≈ 0 if it lies beyond"
                    ),
                    measured: describe(&e, ""),
                    estimate: Some(e),
                    verdict,
                    note: join_notes(&[why, whole, note]),
                    judged_on: vec![run.name.clone()],
                },
            );
        }
    }
    let sigma = Claim {
        id: "sigma_xx_falls_with_ar",
        statement: "σxx at a given shear stress decreases with AR (alignment eases the flow)",
    };
    for layout in LAYOUTS {
        let members = series(c.runs, layout);
        let Some(tau_ref) = common_shear_stress(&members) else {
            c.not_measured_in(
                sigma,
                format!("{} series", layout.as_str()),
                "needs band cells with τ".to_string(),
            );
            continue;
        };
        let what = format!(
            "σxx at τ = {} Pa (the median band τ of the series) from each run's line σxx(τ) over its band cells",
            sig(tau_ref)
        );
        c.trend_in(
            layout,
            &Trend {
                claim: sigma,
                unit: "Pa",
                sign: Sign::Negative,
                estimate_of: &|r| reading_only(r, |x| sigma_xx_at(x, tau_ref)),
                what: &what,
                subject_suffix: "",
            },
        );
    }
}

/// A reading of one run.
type ReadingOf = fn(&RunResult) -> Option<Reading>;

/// The two readings of μ: the slope of τ(P) over the band cells (the paper's Fig. 6a) and the
/// band mean of τ/P.
const FRICTION_READINGS: [(&str, ReadingOf); 2] = [
    ("μ = slope of τ(P) over the band cells", friction_slope),
    ("μ = band mean of τ/P", friction_mean_ratio),
];

pub(super) fn friction_claims(c: &mut Claims) {
    for (what, read) in FRICTION_READINGS {
        for layout in LAYOUTS {
            let suffix = format!(" ({what})");
            c.trend_in(
                layout,
                &Trend {
                    claim: Claim {
                        id: "mu_rises_with_ar",
                        statement: "μ increases with AR",
                    },
                    unit: "1",
                    sign: Sign::Positive,
                    estimate_of: &|r| reading_only(r, read),
                    what,
                    subject_suffix: &suffix,
                },
            );
        }
    }
    let saturates = Claim {
        id: "mu_saturates",
        statement: "μ nearly saturates at large AR",
    };
    for (what, read) in FRICTION_READINGS {
        for layout in LAYOUTS {
            let mut points: Vec<(&RunResult, Estimate)> = series(c.runs, layout)
                .into_iter()
                .filter_map(|r| Some((r, reading_only(r, read)?)))
                .collect();
            points.dedup_by(|a, b| (a.0.grain.aspect_ratio - b.0.grain.aspect_ratio).abs() < 1e-6);
            let subject = format!("{} series ({what})", layout.as_str());
            if points.len() < 3 {
                let note = format!(
                    "needs ≥ 3 aspect ratios in the {} series ({})",
                    layout.as_str(),
                    available(c.runs)
                );
                c.not_measured_in(saturates, subject, note);
                continue;
            }
            let n = points.len();
            let ar = |k: usize| points[k].0.grain.aspect_ratio;
            let step = |a: usize, b: usize| {
                linear_combination(&[
                    (1.0 / (ar(b) - ar(a)), points[b].1),
                    (-1.0 / (ar(b) - ar(a)), points[a].1),
                ])
            };
            let (first, last) = (step(0, 1), step(n - 2, n - 1));
            // first − last, the coefficients merged per result (they share none when n ≥ 4).
            let mut coefficients = vec![0.0; n];
            coefficients[1] += 1.0 / (ar(1) - ar(0));
            coefficients[0] -= 1.0 / (ar(1) - ar(0));
            coefficients[n - 1] -= 1.0 / (ar(n - 1) - ar(n - 2));
            coefficients[n - 2] += 1.0 / (ar(n - 1) - ar(n - 2));
            let terms: Vec<(f64, Estimate)> = coefficients
                .iter()
                .zip(&points)
                .map(|(k, p)| (*k, p.1))
                .collect();
            let slowing = linear_combination(&terms);
            c.push(
                saturates,
                Measurement {
                    subject,
                    method: "the last step of μ per unit AR smaller than the first while not falling: agrees if first − last > 0 and the last step is not < 0 (95 %, Welch ν); a last step < 0 is a maximum, not saturation".to_string(),
                    measured: format!(
                        "first step {} per AR, last step {} per AR; first − last {}",
                        sig(first.value),
                        sig(last.value),
                        describe(&slowing, "")
                    ),
                    estimate: Some(slowing),
                    verdict: saturation_verdict(&slowing, &last),
                    note: String::new(),
                    judged_on: points.iter().map(|p| p.0.name.clone()).collect(),
                },
            );
        }
    }
    let overlap = Claim {
        id: "mu_overlapping_above_touching",
        statement: "μ of overlapping subspheres > μ of touching ones at the same AR",
    };
    let mut any = false;
    for (what, read) in FRICTION_READINGS {
        for run in c
            .runs
            .iter()
            .filter(|r| r.grain.layout == Some(Layout::Overlapping))
        {
            let Some(other) = c.runs.iter().find(|r| {
                r.grain.layout == Some(Layout::Touching)
                    && (r.grain.aspect_ratio - run.grain.aspect_ratio).abs() < 1e-6
            }) else {
                continue;
            };
            let (Some(a), Some(b)) = (estimate_of(run, read), estimate_of(other, read)) else {
                continue;
            };
            any = true;
            let d = difference(a.0, b.0);
            c.push(
                overlap,
                Measurement {
                    subject: format!("AR {} ({what})", run.grain.aspect_ratio),
                    method: "μ(overlapping) − μ(touching), independent results, Welch ν; agrees if the 95 % interval is > 0".to_string(),
                    measured: describe(&d, ""),
                    estimate: Some(d),
                    verdict: sign_verdict(&d, Sign::Positive),
                    note: join_notes(&[
                        a.1,
                        super::claims::comparability_note(&[run, other]),
                    ]),
                    judged_on: vec![run.name.clone(), other.name.clone()],
                },
            );
        }
    }
    if !any {
        c.not_measured(
            overlap,
            "an overlapping and a touching run of the same AR > 1",
        );
    }
}

pub(super) fn viscosity_claims(c: &mut Claims) {
    let falls = Claim {
        id: "eta_falls_with_i",
        statement: "η(I) decreases with I for all AR (shear thinning)",
    };
    let mut any = false;
    let runs: &[RunResult] = c.runs;
    for run in runs {
        let Some((e, note)) = estimate_of(run, viscosity_slope) else {
            continue;
        };
        any = true;
        let construction = estimate_of(run, rate_independent_viscosity_slope)
            .map(|(r, _)| {
                format!(
                    "a rate-independent μ gives {} on the same cells (η = μ d √(ρP)/I): d ln μ / d ln I = {}",
                    sig(r.value),
                    sig(e.value - r.value)
                )
            })
            .unwrap_or_default();
        c.push(
            falls,
            Measurement {
                subject: subject_of(run),
                method: "slope of ln η against ln I over the band cells, per run; agrees if the 95 % interval is < 0, disagrees if > 0 (a μ that rises faster than I)".to_string(),
                measured: format!("d ln η / d ln I = {}", describe(&e, "")),
                estimate: Some(e),
                verdict: sign_verdict(&e, Sign::Negative),
                note: join_notes(&[construction, note]),
                judged_on: vec![run.name.clone()],
            },
        );
    }
    if !any {
        c.not_measured(falls, "a run with ≥ 3 band cells of positive η and I");
    }
    let rises = Claim {
        id: "eta_rises_with_ar",
        statement: "at a given I, η increases with AR",
    };
    for layout in LAYOUTS {
        let members: Vec<&RunResult> = series(c.runs, layout)
            .into_iter()
            .filter(|r| log_viscosity_points(r).len() >= 3)
            .collect();
        let subject = format!("{} series", layout.as_str());
        if distinct_count(members.iter().map(|r| r.grain.aspect_ratio)) < 2 {
            let note = format!(
                "needs ≥ 2 aspect ratios with band cells in the {} series ({})",
                layout.as_str(),
                available(c.runs)
            );
            c.not_measured_in(rises, subject, note);
            continue;
        }
        let mut all: Vec<f64> = members
            .iter()
            .flat_map(|r| log_viscosity_points(r).into_iter().map(|p| p.0))
            .collect();
        all.sort_by(f64::total_cmp);
        let reference = all[all.len() / 2];
        let what = format!(
            "ln η at I = {} (the median band I of the series) from each run's ln η–ln I line",
            sig(reference.exp())
        );
        c.trend_in(
            layout,
            &Trend {
                claim: rises,
                unit: "1",
                sign: Sign::Positive,
                estimate_of: &|r| reading_only(r, |x| log_viscosity_at(x, reference)),
                what: &what,
                subject_suffix: "",
            },
        );
    }
}
