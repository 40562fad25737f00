//! Every rule on synthetic results: one where the paper's claim holds and the rule agrees, one
//! where it does not and the rule disagrees, and one with too little data (replicas that
//! scatter more than the effect) where the rule is inconclusive.
//!
//! A synthetic result is three replicas (`NAME-s1`…`-s3`) of a 12 × 6 cell grid (cells of
//! 1 cm, d_p = 1 cm, so the bottom 2 d are the lowest two rows) whose band is the two middle
//! columns; each physical quantity is a knob, and replica k ∈ {−1, 0, 1} moves every knob by
//! k × noise × its scale.

use super::{Finding, evaluate};
use crate::report::input::replicas::group_replicas;
use crate::report::input::{FieldValues, Grain, Origin, RunResult, ScalarValue};
use crate::report::verdicts::Verdict;
use lsc_shared::scene::Layout;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::PathBuf;

const NY: usize = 12;
const NZ: usize = 6;
const CELL: f64 = 0.01;
const DENSITY: f64 = 850.0;

/// The physics of one synthetic result.
#[derive(Debug, Clone, Copy)]
struct Knobs {
    theta_band: f64,
    theta_out: f64,
    theta_mean: f64,
    phi_band: f64,
    phi_out: f64,
    depression: f64,
    n1: f64,
    n2: f64,
    /// N1 added in the bottom two rows (the floor's layering).
    floor_n1: f64,
    mu: f64,
    eta_exponent: f64,
    eta_amplitude: f64,
}

impl Default for Knobs {
    fn default() -> Self {
        Self {
            theta_band: 0.15 * PI,
            theta_out: 0.27 * PI,
            theta_mean: 0.6,
            phi_band: 0.58,
            phi_out: 0.6,
            depression: 0.0,
            n1: -10.0,
            n2: 10.0,
            floor_n1: 0.0,
            mu: 0.4,
            eta_exponent: -1.0,
            eta_amplitude: 10.0,
        }
    }
}

impl Knobs {
    /// Every knob moved by `shift` × its scale.
    fn shifted(self, shift: f64) -> Self {
        Self {
            theta_band: self.theta_band + 0.1 * shift,
            theta_out: self.theta_out - 0.1 * shift,
            theta_mean: self.theta_mean + 0.1 * shift,
            phi_band: self.phi_band + 0.01 * shift,
            phi_out: self.phi_out - 0.01 * shift,
            depression: self.depression + 0.001 * shift,
            n1: self.n1 + 10.0 * shift,
            n2: self.n2 + 10.0 * shift,
            floor_n1: self.floor_n1,
            mu: self.mu * (1.0 + 0.2 * shift).max(0.05),
            eta_exponent: self.eta_exponent + 0.5 * shift,
            eta_amplitude: self.eta_amplitude * (0.5 * shift).exp(),
        }
    }
}

fn field(unit: &str, f: impl Fn(usize, usize) -> f64) -> FieldValues {
    let value: Vec<f64> = (0..NZ)
        .flat_map(|iz| (0..NY).map(move |iy| (iy, iz)))
        .map(|(iy, iz)| f(iy, iz))
        .collect();
    FieldValues {
        unit: unit.to_string(),
        standard_error: value.iter().map(|v| 0.01 * v.abs().max(1e-3)).collect(),
        value,
    }
}

fn in_band(iy: usize) -> bool {
    iy == NY / 2 - 1 || iy == NY / 2
}

/// One run of the result `name` at `ar`/`layout` with knobs `k`.
fn run(name: &str, ar: f64, layout: Option<Layout>, k: Knobs) -> RunResult {
    let y_edges: Vec<f64> = (0..=NY)
        .map(|i| (i as f64 - NY as f64 / 2.0) * CELL)
        .collect();
    let z_edges: Vec<f64> = (0..=NZ).map(|i| i as f64 * CELL).collect();
    let y = |iy: usize| 0.5 * (y_edges[iy] + y_edges[iy + 1]);
    let pressure = |iz: usize| 100.0 + 20.0 * (NZ - 1 - iz) as f64;
    let n1 = |iz: usize| k.n1 + if iz < 2 { k.floor_n1 } else { 0.0 };
    let syy = |iz: usize| pressure(iz) + (k.n2 - n1(iz)) / 3.0;
    let inertial = |iy: usize, iz: usize| 0.001 * (1.0 + iz as f64) * (1.0 + 0.2 * iy as f64);
    let mut cells = BTreeMap::new();
    let phi = |iy: usize| if in_band(iy) { k.phi_band } else { k.phi_out };
    cells.insert("packing_fraction".into(), field("1", |iy, _| phi(iy)));
    let band = |iy: usize, _| if in_band(iy) { 1.0 } else { 0.0 };
    cells.insert("shear_band".into(), field("1", band));
    cells.insert("pressure".into(), field("Pa", |_, iz| pressure(iz)));
    cells.insert(
        "shear_stress".into(),
        field("Pa", |_, iz| k.mu * pressure(iz)),
    );
    cells.insert("friction_coefficient".into(), field("1", |_, _| k.mu));
    cells.insert("stress_yy".into(), field("Pa", |_, iz| syy(iz)));
    cells.insert("stress_xx".into(), field("Pa", |_, iz| syy(iz) + n1(iz)));
    cells.insert("stress_zz".into(), field("Pa", |_, iz| syy(iz) - k.n2));
    cells.insert("n1".into(), field("Pa", |_, iz| n1(iz)));
    cells.insert("n2".into(), field("Pa", |_, _| k.n2));
    cells.insert("n3".into(), field("Pa", |_, iz| -n1(iz) - k.n2));
    cells.insert("inertial_number".into(), field("1", inertial));
    cells.insert(
        "viscosity".into(),
        field("Pa s", |iy, iz| {
            k.eta_amplitude * inertial(iy, iz).powf(k.eta_exponent)
        }),
    );
    cells.insert(
        "strain_rate".into(),
        field("1/s", |iy, iz| {
            inertial(iy, iz) * (pressure(iz) / DENSITY).sqrt() / CELL
        }),
    );
    let theta = |iy: usize| {
        let d = y(iy).abs();
        if d <= 0.005 {
            k.theta_band
        } else if d >= 0.02 {
            k.theta_out
        } else {
            k.theta_band + (k.theta_out - k.theta_band) * (d - 0.005) / 0.015
        }
    };
    let profile = |values: Vec<f64>| FieldValues {
        unit: "rad".into(),
        standard_error: vec![0.005; values.len()],
        value: values,
    };
    let y_profiles = BTreeMap::from([(
        "theta_x_profile".to_string(),
        profile((0..NY).map(theta).collect()),
    )]);
    let z_profiles = BTreeMap::from([
        ("band_centre".to_string(), profile(vec![0.0; NZ])),
        ("band_width".to_string(), profile(vec![0.01; NZ])),
    ]);
    let scalar = |v: f64| ScalarValue {
        value: v,
        standard_error: 0.01 * v.abs().max(1e-3),
    };
    let scalars = BTreeMap::from([
        ("theta_x_mean".to_string(), scalar(k.theta_mean)),
        ("packing_fraction_band".to_string(), scalar(k.phi_band)),
        (
            "packing_fraction_outside_band".to_string(),
            scalar(k.phi_out),
        ),
        ("surface_depression_band".to_string(), scalar(k.depression)),
        ("friction_coefficient_band".to_string(), scalar(k.mu)),
    ]);
    RunResult {
        name: name.to_string(),
        source: PathBuf::from(format!("{name}/fields.json")),
        origin: Origin::FieldsJson,
        scene: name.to_string(),
        grain: Grain {
            aspect_ratio: ar,
            subspheres: if layout.is_some() { 3 } else { 1 },
            layout,
        },
        shear_velocity: Some(0.038),
        wall_sphere_diameter: Some(CELL),
        floor: None,
        y_edges,
        z_edges,
        cells,
        y_profiles,
        z_profiles,
        scalars,
        complete_batches: 6,
        batch_duration: Some(2.0),
        steady_state: "steady".into(),
        largest_drift: Some(1.0),
        batch_means: None,
        replicas: Vec::new(),
        autocorrelation: BTreeMap::new(),
    }
}

/// Three replicas of each (AR, layout, knobs), merged as the report merges them.
fn results(specs: &[(f64, Option<Layout>, Knobs)], noise: f64) -> Vec<RunResult> {
    let mut runs = Vec::new();
    for (ar, layout, knobs) in specs {
        let name = format!("ar{ar}-{}", layout.map_or("spheres", |l| l.as_str()));
        for (k, shift) in [-1.0, 0.0, 1.0].into_iter().enumerate() {
            runs.push(run(
                &format!("{name}-s{}", k + 1),
                *ar,
                *layout,
                knobs.shifted(shift * noise),
            ));
        }
    }
    let (merged, warnings) = group_replicas(runs);
    assert!(warnings.is_empty(), "{warnings:?}");
    merged
}

/// The findings of `claim` whose subject starts with `subject`.
fn rows<'a>(findings: &'a [Finding], claim: &str, subject: &str) -> Vec<&'a Finding> {
    findings
        .iter()
        .filter(|f| f.claim == claim && f.subject.starts_with(subject))
        .collect()
}

/// A scenario of one claim: the results' knobs and the verdict every matching row must have.
struct Case {
    claim: &'static str,
    subject: &'static str,
    specs: Vec<(f64, Option<Layout>, Knobs)>,
    noise: f64,
    expected: Verdict,
}

/// Small scatter between replicas (a decided case) and scatter far beyond the effect.
const QUIET: f64 = 0.01;
const NOISY: f64 = 5.0;

fn check(cases: Vec<Case>) {
    for case in cases {
        let findings = evaluate(&results(&case.specs, case.noise), Vec::new()).findings;
        let found = rows(&findings, case.claim, case.subject);
        assert!(
            !found.is_empty(),
            "{} / {}: no rows in {:#?}",
            case.claim,
            case.subject,
            findings
                .iter()
                .map(|f| (f.claim, &f.subject))
                .collect::<Vec<_>>()
        );
        for f in found {
            assert_eq!(
                f.verdict, case.expected,
                "{} / {} (noise {}): {} — {} — {}",
                case.claim, f.subject, case.noise, f.measured, f.method, f.note
            );
        }
    }
}

/// The three cases of a claim: the knobs where it holds, where it fails; the noisy case takes
/// the holding knobs with scatter beyond the effect.
fn three(
    claim: &'static str,
    subject: &'static str,
    holds: Vec<(f64, Option<Layout>, Knobs)>,
    fails: Vec<(f64, Option<Layout>, Knobs)>,
) -> Vec<Case> {
    vec![
        Case {
            claim,
            subject,
            specs: holds.clone(),
            noise: QUIET,
            expected: Verdict::Agrees,
        },
        Case {
            claim,
            subject,
            specs: fails,
            noise: QUIET,
            expected: Verdict::Disagrees,
        },
        Case {
            claim,
            subject,
            specs: holds,
            noise: NOISY,
            expected: Verdict::Inconclusive,
        },
    ]
}

const OVERLAP: Option<Layout> = Some(Layout::Overlapping);
const TOUCHING: Option<Layout> = Some(Layout::Touching);

/// (AR, layout, knobs) for AR 1, 3, 5 of the overlapping series with `set` applied per AR.
fn series(set: impl Fn(&mut Knobs, usize)) -> Vec<(f64, Option<Layout>, Knobs)> {
    [(1.0, None), (3.0, OVERLAP), (5.0, OVERLAP)]
        .into_iter()
        .enumerate()
        .map(|(i, (ar, layout))| {
            let mut k = Knobs::default();
            set(&mut k, i);
            (ar, layout, k)
        })
        .collect()
}

fn one(
    ar: f64,
    layout: Option<Layout>,
    set: impl Fn(&mut Knobs),
) -> Vec<(f64, Option<Layout>, Knobs)> {
    let mut k = Knobs::default();
    set(&mut k);
    vec![(ar, layout, k)]
}

#[test]
fn orientation_rules_agree_disagree_and_cannot_decide() {
    let mut cases = three(
        "theta_band_below_outside",
        "AR 5",
        one(5.0, OVERLAP, |_| {}),
        one(5.0, OVERLAP, |k| (k.theta_band, k.theta_out) = (0.9, 0.5)),
    );
    cases.extend(three(
        "theta_band_value",
        "AR 5",
        one(5.0, OVERLAP, |_| {}),
        one(5.0, OVERLAP, |k| k.theta_band = 0.3 * PI),
    ));
    cases.extend(three(
        "theta_outside_value",
        "AR 5",
        one(5.0, OVERLAP, |_| {}),
        one(5.0, OVERLAP, |k| k.theta_out = 0.45 * PI),
    ));
    let means = [0.9, 0.8, 0.7];
    cases.extend(three(
        "theta_mean_falls_with_ar",
        "overlapping series",
        series(|k, i| k.theta_mean = means[i]),
        series(|k, i| k.theta_mean = means[2 - i]),
    ));
    check(cases);
}

#[test]
fn packing_rules_agree_disagree_and_cannot_decide() {
    let mut cases = three(
        "phi_band_below_outside_spheres",
        "AR 1",
        one(1.0, None, |_| {}),
        one(1.0, None, |k| (k.phi_band, k.phi_out) = (0.62, 0.6)),
    );
    cases.extend(three(
        "phi_band_above_outside_ar5",
        "AR 5",
        one(5.0, OVERLAP, |k| (k.phi_band, k.phi_out) = (0.62, 0.6)),
        one(5.0, OVERLAP, |_| {}),
    ));
    cases.extend(three(
        "surface_depression_ar5",
        "AR 5",
        one(5.0, OVERLAP, |k| k.depression = 0.004),
        one(5.0, OVERLAP, |k| k.depression = -0.004),
    ));
    // Flat within one grid cell (1 cm here): 0 agrees, 5 cm does not.
    cases.extend(three(
        "surface_flat_spheres",
        "AR 1",
        one(1.0, None, |_| {}),
        one(1.0, None, |k| k.depression = 0.05),
    ));
    check(cases);
}

#[test]
fn normal_stress_rules_agree_disagree_and_cannot_decide() {
    // The floor's layers carry N1 = +200 Pa: the verdict on the band above them still agrees.
    let mut cases = three(
        "n1_negative",
        "AR 3",
        one(3.0, OVERLAP, |k| k.floor_n1 = 200.0),
        one(3.0, OVERLAP, |k| k.n1 = 10.0),
    );
    let n1 = [-5.0, -10.0, -20.0];
    cases.extend(three(
        "n1_magnitude_grows_with_ar",
        "overlapping series",
        series(|k, i| k.n1 = n1[i]),
        series(|k, i| k.n1 = n1[2 - i]),
    ));
    cases.extend(three(
        "n2_positive",
        "AR 3",
        one(3.0, OVERLAP, |_| {}),
        one(3.0, OVERLAP, |k| k.n2 = -10.0),
    ));
    // N3 = −(N1 + N2): −5 Pa at AR 1, +15 Pa at AR 5 (or the reverse).
    let (n1, n2) = ([-5.0, -10.0, -20.0], [10.0, 8.0, 5.0]);
    cases.extend(three(
        "n3_changes_sign",
        "overlapping series",
        series(|k, i| (k.n1, k.n2) = (n1[i], n2[i])),
        series(|k, i| (k.n1, k.n2) = (n1[2 - i], n2[2 - i])),
    ));
    cases.extend(three(
        "n_zero_for_spheres",
        "AR 1",
        one(1.0, None, |k| (k.n1, k.n2) = (0.5, 0.5)),
        one(1.0, None, |k| (k.n1, k.n2) = (-40.0, -40.0)),
    ));
    let mu = [0.3, 0.4, 0.5];
    cases.extend(three(
        "sigma_xx_falls_with_ar",
        "overlapping series",
        series(|k, i| k.mu = mu[i]),
        series(|k, i| k.mu = mu[2 - i]),
    ));
    check(cases);
}

#[test]
fn friction_rules_agree_disagree_and_cannot_decide() {
    let mu = [0.3, 0.4, 0.45];
    let mut cases = three(
        "mu_rises_with_ar",
        "overlapping series",
        series(|k, i| k.mu = mu[i]),
        series(|k, i| k.mu = mu[2 - i]),
    );
    let saturating = |mu: [f64; 4]| {
        [(1.0, None), (2.0, OVERLAP), (3.0, OVERLAP), (5.0, OVERLAP)]
            .into_iter()
            .zip(mu)
            .map(|((ar, layout), m)| {
                (
                    ar,
                    layout,
                    Knobs {
                        mu: m,
                        ..Knobs::default()
                    },
                )
            })
            .collect::<Vec<_>>()
    };
    // First step 0.1 per AR, last 0.01 per AR; or a maximum (the last step falls).
    cases.extend(three(
        "mu_saturates",
        "overlapping series",
        saturating([0.3, 0.4, 0.45, 0.47]),
        saturating([0.3, 0.4, 0.45, 0.35]),
    ));
    let pair = |overlapping: f64, touching: f64| {
        vec![
            (
                3.0,
                OVERLAP,
                Knobs {
                    mu: overlapping,
                    ..Knobs::default()
                },
            ),
            (
                3.0,
                TOUCHING,
                Knobs {
                    mu: touching,
                    ..Knobs::default()
                },
            ),
        ]
    };
    cases.extend(three(
        "mu_overlapping_above_touching",
        "AR 3",
        pair(0.45, 0.4),
        pair(0.4, 0.45),
    ));
    check(cases);
}

#[test]
fn viscosity_rules_agree_disagree_and_cannot_decide() {
    let mut cases = three(
        "eta_falls_with_i",
        "AR 3",
        one(3.0, OVERLAP, |k| k.eta_exponent = -1.5),
        one(3.0, OVERLAP, |k| k.eta_exponent = 0.5),
    );
    let amplitude = [10.0, 20.0, 40.0];
    cases.extend(three(
        "eta_rises_with_ar",
        "overlapping series",
        series(|k, i| k.eta_amplitude = amplitude[i]),
        series(|k, i| k.eta_amplitude = amplitude[2 - i]),
    ));
    check(cases);
}

#[test]
fn a_run_without_errors_or_steady_state_cannot_agree_or_disagree() {
    // One run, no complete batches: θx in the band is measured but not judged.
    let mut single = run("solo", 5.0, OVERLAP, Knobs::default());
    single.complete_batches = 0;
    let findings = evaluate(&[single.clone()], Vec::new()).findings;
    let theta = rows(&findings, "theta_band_value", "AR 5");
    assert_eq!(theta[0].verdict, Verdict::Inconclusive, "{}", theta[0].note);
    assert!(
        theta[0].note.contains("not fit to judge"),
        "{}",
        theta[0].note
    );
    // Drifting: the same.
    single.complete_batches = 6;
    single.steady_state = "drifting".into();
    let findings = evaluate(&[single], Vec::new()).findings;
    let theta = rows(&findings, "theta_band_value", "AR 5");
    assert_eq!(theta[0].verdict, Verdict::Inconclusive, "{}", theta[0].note);
    assert!(theta[0].note.contains("not steady"), "{}", theta[0].note);
}
