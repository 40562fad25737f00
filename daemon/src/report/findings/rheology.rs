//! The claims on the rheology: normal stress differences, the friction coefficient and the
//! viscosity.

use super::LAYOUTS;
use super::claims::{
    Claim, Claims, Measurement, available, comparability_note, distinct_count, join_notes,
    scalar_only, series,
};
use super::estimates::{band_stress_ratio, band_viscosity_points, describe, scalar_estimate, sig};
use super::structure::largest_ar_reference;
use crate::report::input::RunResult;
use crate::report::verdicts::{Sign, Verdict, all_of, near_zero_verdict, sign_verdict};
use crate::stats::{
    Estimate, difference, linear_combination, ordinary_line_fit, weighted_line_fit,
};
use lsc_shared::scene::Layout;

pub(super) fn normal_stress_claims(c: &mut Claims) {
    c.sign_per_run(
        Claim {
            id: "n1_negative",
            statement: "N1 = σxx − σyy < 0 for all AR",
        },
        None,
        "Pa",
        "n1_band; agrees if the 95 % interval is < 0",
        Sign::Negative,
        |r| scalar_estimate(r, "n1_band"),
    );
    c.trend(
        Claim {
            id: "n1_magnitude_grows_with_ar",
            statement: "|N1| increases with AR",
        },
        "Pa",
        Sign::Negative,
        &|r| scalar_only(r, "n1_band"),
        "n1_band (N1 < 0, so a growing |N1| is a negative slope)",
    );
    c.sign_per_run(
        Claim {
            id: "n2_positive",
            statement: "N2 = σyy − σzz > 0 for all AR",
        },
        None,
        "Pa",
        "n2_band; agrees if the 95 % interval is > 0",
        Sign::Positive,
        |r| scalar_estimate(r, "n2_band"),
    );
    const N3: &str = "N3 = σzz − σxx goes from negative to positive as AR rises from 1 to 5";
    for layout in LAYOUTS {
        let points: Vec<(f64, Estimate, String)> = series(c.runs, layout)
            .into_iter()
            .filter_map(|r| {
                Some((
                    r.grain.aspect_ratio,
                    scalar_only(r, "n3_band")?,
                    r.grain.label(),
                ))
            })
            .collect();
        let subject = format!("{} series", layout.as_str());
        if distinct_count(points.iter().map(|p| p.0)) < 2 {
            let note = format!(
                "needs ≥ 2 aspect ratios in the {} series ({})",
                layout.as_str(),
                available(c.runs)
            );
            c.not_measured_in(
                Claim {
                    id: "n3_changes_sign",
                    statement: N3,
                },
                subject,
                note,
            );
            continue;
        }
        let (first, last) = (&points[0], &points[points.len() - 1]);
        let verdict = all_of(&[
            sign_verdict(&first.1, Sign::Negative),
            sign_verdict(&last.1, Sign::Positive),
        ]);
        c.push(
            Claim {
                id: "n3_changes_sign",
                statement: N3,
            },
            Measurement {
                subject,
                method:
                    "n3_band at the smallest AR < 0 and at the largest AR > 0 (both 95 % intervals)"
                        .to_string(),
                measured: format!(
                    "{}: {}; {}: {}",
                    first.2,
                    describe(&first.1, "Pa"),
                    last.2,
                    describe(&last.1, "Pa")
                ),
                estimate: None,
                verdict,
                note: String::new(),
            },
        );
    }
    const ZERO: &str = "AR 1: N1, N2, N3 all nearly zero for spheres";
    let spheres: Vec<&RunResult> = c.runs.iter().filter(|r| r.grain.is_sphere()).collect();
    if spheres.is_empty() {
        c.not_measured(
            Claim {
                id: "n_zero_for_spheres",
                statement: ZERO,
            },
            "a run of spheres (AR 1)",
        );
    }
    for run in spheres {
        for name in ["n1_band", "n2_band", "n3_band"] {
            let Some((e, inflation)) = scalar_estimate(run, name) else {
                continue;
            };
            let (reference, reference_note) = match largest_ar_reference(c.runs, name) {
                Some((v, label)) => (v, format!("reference |{name}| of {label} = {} Pa", sig(v))),
                None => match run.scalar("pressure_band") {
                    Some(p) => (
                        0.1 * p.value,
                        format!(
                            "no larger AR: reference 0.1 × pressure_band = {} Pa",
                            sig(0.1 * p.value)
                        ),
                    ),
                    None => (f64::NAN, "no reference".to_string()),
                },
            };
            let (verdict, why) = near_zero_verdict(&e, reference);
            let note = [reference_note, why, inflation]
                .into_iter()
                .filter(|s| !s.is_empty())
                .collect::<Vec<_>>()
                .join("; ");
            c.push(Claim { id: "n_zero_for_spheres", statement: ZERO }, Measurement { subject: format!("{} {name}", run.grain.label()), method: "≈ 0: agrees if the 95 % interval contains 0 with a half-width ≤ 25 % of the reference (or lies within ±10 % of it)".to_string(), measured: describe(&e, "Pa"), estimate: Some(e), verdict, note });
        }
    }
    c.trend(
        Claim {
            id: "sigma_xx_falls_with_ar",
            statement: "σxx at a given shear stress decreases with AR (alignment eases the flow)",
        },
        "1",
        Sign::Negative,
        &band_stress_ratio,
        "σxx/P over the band cells",
    );
}

pub(super) fn friction_claims(c: &mut Claims) {
    c.trend(
        Claim {
            id: "mu_rises_with_ar",
            statement: "μ increases with AR",
        },
        "1",
        Sign::Positive,
        &|r| scalar_only(r, "friction_coefficient_band"),
        "friction_coefficient_band",
    );
    const SATURATES: &str = "μ nearly saturates at large AR";
    for layout in LAYOUTS {
        let mut points: Vec<(f64, Estimate)> = series(c.runs, layout)
            .into_iter()
            .filter_map(|r| {
                Some((
                    r.grain.aspect_ratio,
                    scalar_only(r, "friction_coefficient_band")?,
                ))
            })
            .collect();
        points.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-6);
        let subject = format!("{} series", layout.as_str());
        if points.len() < 3 {
            let note = format!(
                "needs ≥ 3 aspect ratios in the {} series ({})",
                layout.as_str(),
                available(c.runs)
            );
            c.not_measured_in(
                Claim {
                    id: "mu_saturates",
                    statement: SATURATES,
                },
                subject,
                note,
            );
            continue;
        }
        let n = points.len();
        // (μ_n − μ_{n−1})/Δ_last − (μ_2 − μ_1)/Δ_first, the coefficients merged per run.
        let mut coefficients = vec![0.0; n];
        let last = points[n - 1].0 - points[n - 2].0;
        let first = points[1].0 - points[0].0;
        coefficients[n - 1] += 1.0 / last;
        coefficients[n - 2] -= 1.0 / last;
        coefficients[1] -= 1.0 / first;
        coefficients[0] += 1.0 / first;
        let terms: Vec<(f64, Estimate)> = coefficients
            .iter()
            .zip(&points)
            .map(|(k, p)| (*k, p.1))
            .collect();
        let contrast = linear_combination(&terms);
        c.push(Claim { id: "mu_saturates", statement: SATURATES }, Measurement { subject, method: "pairwise: slope between the two largest AR minus slope between the two smallest (Welch ν); agrees if the 95 % interval is < 0".to_string(), measured: format!("slope change {}", describe(&contrast, "per unit AR")), estimate: Some(contrast), verdict: sign_verdict(&contrast, Sign::Negative), note: String::new() });
    }
    const OVERLAP: &str = "μ of overlapping subspheres > μ of touching ones at the same AR";
    let mut any = false;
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
        let (Some(a), Some(b)) = (
            scalar_estimate(run, "friction_coefficient_band"),
            scalar_estimate(other, "friction_coefficient_band"),
        ) else {
            continue;
        };
        any = true;
        let d = difference(a.0, b.0);
        c.push(Claim { id: "mu_overlapping_above_touching", statement: OVERLAP }, Measurement { subject: format!("AR {}", run.grain.aspect_ratio), method: "μ_band(overlapping) − μ_band(touching), independent runs, Welch ν; agrees if the 95 % interval is > 0".to_string(), measured: describe(&d, ""), estimate: Some(d), verdict: sign_verdict(&d, Sign::Positive), note: join_notes(&[a.1, b.1, comparability_note(&[run, other])]) });
    }
    if !any {
        c.not_measured(
            Claim {
                id: "mu_overlapping_above_touching",
                statement: OVERLAP,
            },
            "an overlapping and a touching run of the same AR > 1",
        );
    }
}

pub(super) fn viscosity_claims(c: &mut Claims) {
    const FALLS: &str = "η(I) decreases with I for all AR (shear thinning)";
    let mut any = false;
    for run in c.runs {
        let points: Vec<(f64, f64)> = band_viscosity_points(run)
            .into_iter()
            .map(|(i, e)| (i.ln(), e.ln()))
            .collect();
        let Some((fit, _)) = ordinary_line_fit(&points, 0.0) else {
            continue;
        };
        any = true;
        c.push(Claim { id: "eta_falls_with_i", statement: FALLS }, Measurement { subject: run.grain.label(), method: "ordinary least-squares slope of ln η against ln I over the band cells (ν = cells − 2, cells taken as independent); agrees if the 95 % interval is < 0".to_string(), measured: format!("d ln η / d ln I = {}", describe(&fit.slope, "")), estimate: Some(fit.slope), verdict: sign_verdict(&fit.slope, Sign::Negative), note: format!("{} band cells", fit.points) });
    }
    if !any {
        c.not_measured(
            Claim {
                id: "eta_falls_with_i",
                statement: FALLS,
            },
            "a run with ≥ 3 band cells of positive η and I",
        );
    }
    const RISES: &str = "at a given I, η increases with AR";
    for layout in LAYOUTS {
        let fits: Vec<(&RunResult, Vec<(f64, f64)>)> = series(c.runs, layout)
            .into_iter()
            .map(|r| {
                let p: Vec<(f64, f64)> = band_viscosity_points(r)
                    .into_iter()
                    .map(|(i, e)| (i.ln(), e.ln()))
                    .collect();
                (r, p)
            })
            .filter(|(_, p)| p.len() >= 3)
            .collect();
        let subject = format!("{} series", layout.as_str());
        if distinct_count(fits.iter().map(|f| f.0.grain.aspect_ratio)) < 2 {
            let note = format!(
                "needs ≥ 2 aspect ratios with band cells in the {} series ({})",
                layout.as_str(),
                available(c.runs)
            );
            c.not_measured_in(
                Claim {
                    id: "eta_rises_with_ar",
                    statement: RISES,
                },
                subject,
                note,
            );
            continue;
        }
        let low = fits
            .iter()
            .map(|f| f.1.iter().map(|p| p.0).fold(f64::INFINITY, f64::min))
            .fold(f64::NEG_INFINITY, f64::max);
        let high = fits
            .iter()
            .map(|f| f.1.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max))
            .fold(f64::INFINITY, f64::min);
        let (reference, note) = if low <= high {
            (
                0.5 * (low + high),
                "I_ref inside the common I range of the runs".to_string(),
            )
        } else {
            let mut all: Vec<f64> = fits.iter().flat_map(|f| f.1.iter().map(|p| p.0)).collect();
            all.sort_by(f64::total_cmp);
            (
                all[all.len() / 2],
                "the runs' I ranges do not overlap: I_ref is the median, some fits extrapolate"
                    .to_string(),
            )
        };
        let points: Vec<(f64, Estimate)> = fits
            .iter()
            .filter_map(|(r, p)| Some((r.grain.aspect_ratio, ordinary_line_fit(p, reference)?.1)))
            .collect();
        let Some(fit) = weighted_line_fit(&points) else {
            c.push(
                Claim {
                    id: "eta_rises_with_ar",
                    statement: RISES,
                },
                Measurement {
                    subject,
                    method: "—".to_string(),
                    measured: "—".into(),
                    estimate: None,
                    verdict: Verdict::Inconclusive,
                    note: "no usable errors".into(),
                },
            );
            continue;
        };
        c.push(Claim { id: "eta_rises_with_ar", statement: RISES }, Measurement { subject, method: format!(
                "ln η at I_ref = {} from each run's ln η–ln I fit, weighted least-squares slope against AR (Welch ν); agrees if the 95 % interval is > 0",
                sig(reference.exp())
            ), measured: format!("d ln η / d AR = {}", describe(&fit.slope, "")), estimate: Some(fit.slope), verdict: sign_verdict(&fit.slope, Sign::Positive), note: join_notes(&[
                note,
                comparability_note(&fits.iter().map(|f| f.0).collect::<Vec<_>>()),
            ]) });
    }
}
