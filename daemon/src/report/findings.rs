//! The paper's claims (§ "Results and discussions", figures 3–7) tested against the runs: each
//! with the measured value ± error, its 95 % interval and a [`Verdict`], plus the per-run list
//! and the batch-independence check behind the errors.
//!
//! Errors: a scalar of a fields file has the batch-means SE with ν = B − 1; where the lag-1
//! autocorrelation r₁ of its batch means is positive the SE is first multiplied by
//! √((1 + r₁)/(1 − r₁)). A difference within one run (band − outside) is formed batch by batch
//! when the batch means are there (so the correlation of the two is accounted for), else from the
//! two SEs as if independent. Differences and trends across runs use Welch–Satterthwaite ν.

use super::input::{RunResult, SkippedRun, band_mean};
use super::verdicts::{Sign, Verdict, all_of, near_zero_verdict, sign_verdict, value_verdict};
use crate::stats::{
    Estimate, autocorrelation_inflation, batch_mean_estimate, difference, lag1_autocorrelation,
    linear_combination, ordinary_line_fit, weighted_line_fit,
};
use lsc_shared::scene::Layout;
use serde::Serialize;
use std::f64::consts::PI;

/// The aspect ratio of the paper's quantitative statements (θx in and outside the band, φ and
/// the surface depression).
pub const PAPER_LARGE_ASPECT_RATIO: f64 = 5.0;

/// θx inside the band for AR 5 in the paper, rad (≈ 0.15π).
pub const PAPER_THETA_BAND_AR5: f64 = 0.15 * PI;

/// θx outside the band for AR 5 in the paper, rad (≈ 0.27π).
pub const PAPER_THETA_OUTSIDE_AR5: f64 = 0.27 * PI;

/// Relative tolerance of a number read off the paper ("≈").
pub const PAPER_VALUE_TOLERANCE: f64 = 0.1;

/// Both layout series, in report order.
pub const LAYOUTS: [Layout; 2] = [Layout::Overlapping, Layout::Touching];

/// One claim tested on one subject (a run, a layout series or a pair of runs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// Short identifier of the claim, e.g. `n1_negative`.
    pub claim: &'static str,
    /// The paper's statement.
    pub statement: &'static str,
    /// What it is tested on, e.g. `AR 3 touching` or `touching series`.
    pub subject: String,
    /// How the number was formed and which rule gives the verdict.
    pub method: String,
    /// The measured value ± SE with its 95 % interval, as text.
    pub measured: String,
    /// The estimate behind the verdict (None when not measured or several are combined).
    pub estimate: Option<Estimate>,
    /// The verdict.
    pub verdict: Verdict,
    /// Anything the reader needs to weigh the verdict (error inflation, fallbacks).
    pub note: String,
}

/// The batch-independence check of one quantity of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchCheck {
    /// Run name.
    pub run: String,
    /// Scalar name.
    pub quantity: String,
    /// Batch length, s.
    pub batch_duration: Option<f64>,
    /// Complete batches B.
    pub batches: u64,
    /// Lag-1 autocorrelation of the batch means.
    pub r1: Option<f64>,
    /// |r₁| < 2/√B.
    pub independent: Option<bool>,
    /// Autocorrelation time, as text: `≈ x s` (−T_batch / ln r₁) or `< T_batch`.
    pub autocorrelation_time: String,
    /// Factor applied to the SE before the verdicts (1 when r₁ ≤ 0).
    pub error_inflation: f64,
    /// `ok`, `correlated`, `too few batches`, `not available (recording)`.
    pub status: String,
}

/// One run in the report's list.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRow {
    /// Run name.
    pub name: String,
    /// File read.
    pub source: String,
    /// Fields JSON or recording.
    pub origin: super::input::Origin,
    /// Scene name.
    pub scene: String,
    /// Aspect ratio.
    pub aspect_ratio: f64,
    /// `overlapping`, `touching` or `spheres` (both series).
    pub layout: String,
    /// Subspheres per grain.
    pub subspheres: usize,
    /// Shear velocity V, m/s.
    pub shear_velocity: Option<f64>,
    /// Complete batches B.
    pub complete_batches: u64,
    /// Batch length, s.
    pub batch_duration: Option<f64>,
    /// Steady-state verdict of the run.
    pub steady_state: String,
    /// Largest drift between the window's halves, standard errors.
    pub largest_drift: Option<f64>,
    /// [min, max] of the inertial number over the band cells.
    pub band_inertial_number: Option<[f64; 2]>,
    /// Band cells used for the local plots.
    pub band_cells: usize,
}

/// Everything `findings.md` and `findings.json` hold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Findings {
    /// The runs compared.
    pub runs: Vec<RunRow>,
    /// Runs read but left out, and why.
    pub skipped: Vec<SkippedRun>,
    /// Batch independence of the quantities the claims use.
    pub batch_checks: Vec<BatchCheck>,
    /// The claims, subject by subject.
    pub findings: Vec<Finding>,
    /// File names of the figures written next to the findings.
    pub figures: Vec<String>,
}

/// Scalars whose batch independence is checked (the ones the claims use).
pub const CHECKED_QUANTITIES: [&str; 11] = [
    "theta_x_mean",
    "theta_x_band",
    "theta_x_outside_band",
    "packing_fraction_band",
    "packing_fraction_outside_band",
    "surface_depression_band",
    "n1_band",
    "n2_band",
    "n3_band",
    "friction_coefficient_band",
    "viscosity_band",
];

/// Degrees of freedom of a run's batch-means errors, B − 1 (NaN below two batches).
fn batch_dof(run: &RunResult) -> f64 {
    if run.complete_batches >= 2 {
        (run.complete_batches - 1) as f64
    } else {
        f64::NAN
    }
}

/// The batch check of `series` (batch means in time order) of `quantity` in `run`.
fn check_series(run: &RunResult, quantity: &str, series: Option<Vec<f64>>) -> BatchCheck {
    let mut check = BatchCheck {
        run: run.name.clone(),
        quantity: quantity.to_string(),
        batch_duration: run.batch_duration,
        batches: run.complete_batches,
        r1: None,
        independent: None,
        autocorrelation_time: "—".to_string(),
        error_inflation: 1.0,
        status: String::new(),
    };
    let Some(series) = series else {
        check.status = match run.origin {
            super::input::Origin::Recording => "not available (recording)".to_string(),
            super::input::Origin::FieldsJson => "no batch means of it".to_string(),
        };
        return check;
    };
    let finite = series.iter().filter(|v| v.is_finite()).count();
    check.batches = finite as u64;
    let Some(r1) = (finite >= 3)
        .then(|| lag1_autocorrelation(&series))
        .flatten()
    else {
        check.status = if finite < 3 {
            "too few batches".to_string()
        } else {
            "no spread in the batch means".to_string()
        };
        return check;
    };
    let independent = r1.abs() < 2.0 / (finite as f64).sqrt();
    check.r1 = Some(r1);
    check.independent = Some(independent);
    check.error_inflation = autocorrelation_inflation(r1);
    check.autocorrelation_time = match run.batch_duration {
        Some(t) if r1 > 0.0 && r1 < 1.0 => format!("≈ {} s", sig(-t / r1.ln())),
        Some(t) if r1 <= 0.0 => format!("< {} s", sig(t)),
        _ if r1 <= 0.0 => "< T_batch".to_string(),
        _ => "?".to_string(),
    };
    check.status = if independent {
        "ok".to_string()
    } else {
        "correlated".to_string()
    };
    check
}

/// The batch check of scalar `quantity` of `run`.
pub fn batch_check(run: &RunResult, quantity: &str) -> BatchCheck {
    let series = run.batch_means.as_ref().and_then(|b| b.column(quantity));
    check_series(run, quantity, series)
}

/// The note on an error inflated by `check`, or empty.
fn inflation_note(check: &BatchCheck) -> String {
    match check.r1 {
        Some(r1) if check.error_inflation > 1.0 => format!(
            "SE ×{:.2} for batch autocorrelation (r1 = {r1:.2})",
            check.error_inflation
        ),
        _ => String::new(),
    }
}

/// Scalar `name` of `run` as an estimate (SE inflated for autocorrelation) with its note.
pub fn scalar_estimate(run: &RunResult, name: &str) -> Option<(Estimate, String)> {
    let s = run.scalar(name)?;
    let check = batch_check(run, name);
    let estimate = Estimate::new(s.value, s.standard_error, batch_dof(run))
        .with_error_scaled(check.error_inflation);
    let mut note = inflation_note(&check);
    if !estimate.standard_error.is_finite() {
        note = "no standard error (fewer than 2 batches)".to_string();
    }
    Some((estimate, note))
}

/// `a − b` within one run: batch by batch when the batch means hold both (SE of the batch
/// differences, inflated for their autocorrelation), else the two SEs as if independent.
pub fn paired_difference(run: &RunResult, a: &str, b: &str) -> Option<(Estimate, String)> {
    let (sa, sb) = (run.scalar(a)?, run.scalar(b)?);
    let value = sa.value - sb.value;
    let columns = run
        .batch_means
        .as_ref()
        .and_then(|m| Some((m.column(a)?, m.column(b)?)));
    if let Some((ca, cb)) = columns {
        let series: Vec<f64> = ca.iter().zip(&cb).map(|(x, y)| x - y).collect();
        if let Some(e) = batch_mean_estimate(&series) {
            let check = check_series(run, &format!("{a} − {b}"), Some(series));
            let mut note = "SE of the batch-by-batch difference".to_string();
            let extra = inflation_note(&check);
            if !extra.is_empty() {
                note = format!("{note}; {extra}");
            }
            return Some((
                Estimate::new(value, e.standard_error * check.error_inflation, e.dof),
                note,
            ));
        }
    }
    let (ea, _) = scalar_estimate(run, a)?;
    let (eb, _) = scalar_estimate(run, b)?;
    Some((
        Estimate::new(value, ea.standard_error.hypot(eb.standard_error), ea.dof),
        "no batch means: SEs combined as if independent".to_string(),
    ))
}

/// Band mean of σxx/P over the band cells (cell error from the two relative errors as if
/// independent; the mean of the cell errors as the error of the mean), ν = B − 1.
pub fn band_stress_ratio(run: &RunResult) -> Option<Estimate> {
    let (sxx, p) = (run.cell("stress_xx")?, run.cell("pressure")?);
    let n = sxx.value.len().min(p.value.len());
    let ratio = super::input::FieldValues {
        unit: "1".to_string(),
        value: (0..n).map(|k| sxx.at(k) / p.at(k)).collect(),
        standard_error: (0..n)
            .map(|k| {
                let r = sxx.at(k) / p.at(k);
                r.abs() * (sxx.error_at(k) / sxx.at(k)).hypot(p.error_at(k) / p.at(k))
            })
            .collect(),
    };
    let mean = band_mean(&ratio, &run.band_cells())?;
    Some(Estimate::new(
        mean.value,
        mean.standard_error,
        batch_dof(run),
    ))
}

/// Positive (η, I) pairs of the band cells of `run`.
pub fn band_viscosity_points(run: &RunResult) -> Vec<(f64, f64)> {
    let (Some(eta), Some(i)) = (run.cell("viscosity"), run.cell("inertial_number")) else {
        return Vec::new();
    };
    run.band_cells()
        .into_iter()
        .map(|c| (i.at(c), eta.at(c)))
        .filter(|&(i, e)| i.is_finite() && e.is_finite() && i > 0.0 && e > 0.0)
        .collect()
}

/// A number with three significant digits, plain or in exponent form.
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "—".to_string();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// `value ± SE unit [low, high] ν = n`.
pub fn describe(e: &Estimate, unit: &str) -> String {
    let unit = if unit == "1" || unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    if !e.standard_error.is_finite() {
        return format!("{}{unit} (no error)", sig(e.value));
    }
    let [low, high] = e.interval_95();
    format!(
        "{} ± {}{unit} (95 %: [{}, {}], ν = {})",
        sig(e.value),
        sig(e.standard_error),
        sig(low),
        sig(high),
        if e.dof.is_finite() {
            format!("{:.1}", e.dof)
        } else {
            "∞".to_string()
        }
    )
}

/// The runs of the `layout` series (spheres included), by aspect ratio.
pub fn series(runs: &[RunResult], layout: Layout) -> Vec<&RunResult> {
    let mut out: Vec<&RunResult> = runs.iter().filter(|r| r.grain.in_series(layout)).collect();
    out.sort_by(|a, b| a.grain.aspect_ratio.total_cmp(&b.grain.aspect_ratio));
    out
}

/// `AR 1, 3 (touching)`: the aspect ratios of the inputs, for "not measured" notes.
fn available(runs: &[RunResult]) -> String {
    if runs.is_empty() {
        return "no runs".to_string();
    }
    let labels: Vec<String> = runs.iter().map(|r| r.grain.label()).collect();
    format!("inputs: {}", labels.join(", "))
}

/// A claim of the paper: its short identifier (e.g. `n1_negative`) and its statement.
#[derive(Debug, Clone, Copy)]
struct Claim {
    id: &'static str,
    statement: &'static str,
}

/// What one test of a claim found on one subject: the [`Finding`] but its claim.
struct Measurement {
    subject: String,
    method: String,
    measured: String,
    estimate: Option<Estimate>,
    verdict: Verdict,
    note: String,
}

/// Builder of the findings list.
struct Claims<'a> {
    runs: &'a [RunResult],
    out: Vec<Finding>,
}

impl<'a> Claims<'a> {
    fn push(&mut self, claim: Claim, measurement: Measurement) {
        let Measurement {
            subject,
            method,
            measured,
            estimate,
            verdict,
            note,
        } = measurement;
        self.out.push(Finding {
            claim: claim.id,
            statement: claim.statement,
            subject,
            method,
            measured,
            estimate,
            verdict,
            note,
        });
    }

    fn not_measured(&mut self, claim: Claim, needs: &str) {
        let note = format!("needs {needs} ({})", available(self.runs));
        self.not_measured_in(claim, "—".to_string(), note);
    }

    /// A claim that could not be measured for `subject` (a series or a run), and why.
    fn not_measured_in(&mut self, claim: Claim, subject: String, note: String) {
        self.push(
            claim,
            Measurement {
                subject,
                method: "—".to_string(),
                measured: "—".to_string(),
                estimate: None,
                verdict: Verdict::NotMeasured,
                note,
            },
        );
    }

    /// Runs of aspect ratio `ar` (spheres once, multisphere runs by layout).
    fn at_aspect_ratio(&self, ar: f64) -> Vec<&'a RunResult> {
        let runs: &'a [RunResult] = self.runs;
        runs.iter()
            .filter(|r| (r.grain.aspect_ratio - ar).abs() < 1e-6)
            .collect()
    }

    /// A sign claim on a within-run estimate for every run of aspect ratio `ar` (or every run
    /// when `ar` is None).
    fn sign_per_run(
        &mut self,
        claim: Claim,
        ar: Option<f64>,
        unit: &str,
        method: &str,
        sign: Sign,
        estimate_of: impl Fn(&RunResult) -> Option<(Estimate, String)>,
    ) {
        let all: &'a [RunResult] = self.runs;
        let runs: Vec<&'a RunResult> = match ar {
            Some(a) => self.at_aspect_ratio(a),
            None => all.iter().collect(),
        };
        let mut any = false;
        for run in runs {
            let Some((e, note)) = estimate_of(run) else {
                continue;
            };
            any = true;
            self.push(
                claim,
                Measurement {
                    subject: run.grain.label(),
                    method: method.to_string(),
                    measured: describe(&e, unit),
                    estimate: Some(e),
                    verdict: sign_verdict(&e, sign),
                    note,
                },
            );
        }
        if !any {
            let needs = match ar {
                Some(a) => format!("a run of AR {a} with this quantity"),
                None => "a run with this quantity".to_string(),
            };
            self.not_measured(claim, &needs);
        }
    }

    /// A trend claim: the sign of the weighted least-squares slope of scalar estimates against
    /// AR, per layout series.
    fn trend(
        &mut self,
        claim: Claim,
        unit: &str,
        sign: Sign,
        estimate_of: &dyn Fn(&RunResult) -> Option<Estimate>,
        what: &str,
    ) {
        for layout in LAYOUTS {
            let points: Vec<(f64, Estimate)> = series(self.runs, layout)
                .into_iter()
                .filter_map(|r| Some((r.grain.aspect_ratio, estimate_of(r)?)))
                .filter(|(_, e)| e.value.is_finite())
                .collect();
            let members: Vec<&RunResult> = series(self.runs, layout)
                .into_iter()
                .filter(|r| estimate_of(r).is_some_and(|e| e.value.is_finite()))
                .collect();
            let distinct = distinct_count(points.iter().map(|p| p.0));
            let subject = format!("{} series", layout.as_str());
            if distinct < 2 {
                let note = format!(
                    "needs ≥ 2 aspect ratios with {what} in the {} series ({})",
                    layout.as_str(),
                    available(self.runs)
                );
                self.not_measured_in(claim, subject, note);
                continue;
            }
            let ars: Vec<String> = points.iter().map(|p| p.0.to_string()).collect();
            let method = format!(
                "weighted least-squares slope of {what} against AR ({}), t interval with Welch ν",
                ars.join(", ")
            );
            match weighted_line_fit(&points) {
                Some(fit) => {
                    let scaled = if fit.reduced_chi_squared > 1.0 {
                        format!(
                            "SE scaled by √χ²_red = {:.2} (scatter beyond the errors)",
                            fit.reduced_chi_squared.sqrt()
                        )
                    } else {
                        String::new()
                    };
                    let note = join_notes(&[scaled, comparability_note(&members)]);
                    let slope_unit = if unit == "1" {
                        "per unit AR".to_string()
                    } else {
                        format!("{unit} per unit AR")
                    };
                    self.push(
                        claim,
                        Measurement {
                            subject,
                            method: method.to_string(),
                            measured: format!("slope {}", describe(&fit.slope, &slope_unit)),
                            estimate: Some(fit.slope),
                            verdict: sign_verdict(&fit.slope, sign),
                            note,
                        },
                    );
                }
                None => self.push(
                    claim,
                    Measurement {
                        subject,
                        method: method.to_string(),
                        measured: "—".to_string(),
                        estimate: None,
                        verdict: Verdict::Inconclusive,
                        note: "no usable standard errors for a weighted fit".to_string(),
                    },
                ),
            }
        }
    }
}

/// The non-empty notes joined by "; ".
fn join_notes(notes: &[String]) -> String {
    notes
        .iter()
        .filter(|s| !s.is_empty())
        .cloned()
        .collect::<Vec<_>>()
        .join("; ")
}

/// A warning when runs compared with each other differ in shear velocity or in the cell's
/// width (the grid's y extent) by more than 1 %: their differences are then not only the
/// grain's. Empty when they agree.
pub fn comparability_note(runs: &[&RunResult]) -> String {
    let differs = |values: Vec<f64>| {
        let finite: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
        let low = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let high = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        finite.len() > 1 && high - low > 0.01 * high.abs()
    };
    let width = |r: &RunResult| match (r.y_edges.first(), r.y_edges.last()) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    let mut out = Vec::new();
    if differs(
        runs.iter()
            .map(|r| r.shear_velocity.unwrap_or(f64::NAN))
            .collect(),
    ) {
        out.push("the runs differ in shear velocity".to_string());
    }
    if differs(runs.iter().map(|r| width(r)).collect()) {
        let widths: Vec<String> = runs
            .iter()
            .map(|r| format!("{} {} m", r.name, sig(width(r))))
            .collect();
        out.push(format!(
            "the runs' cells differ in width ({})",
            widths.join(", ")
        ));
    }
    out.join("; ")
}

/// Number of distinct values (to 1e-6) in `values`.
fn distinct_count(values: impl Iterator<Item = f64>) -> usize {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    v.len()
}

/// The scalar `name` of `run` as an estimate, without its note.
fn scalar_only(run: &RunResult, name: &str) -> Option<Estimate> {
    scalar_estimate(run, name).map(|(e, _)| e)
}

/// The claims of the paper tested on `runs`.
pub fn evaluate(runs: &[RunResult], skipped: Vec<SkippedRun>) -> Findings {
    let mut c = Claims {
        runs,
        out: Vec::new(),
    };
    orientation_claims(&mut c);
    packing_claims(&mut c);
    normal_stress_claims(&mut c);
    friction_claims(&mut c);
    viscosity_claims(&mut c);
    let mut batch_checks = Vec::new();
    for run in runs {
        for q in CHECKED_QUANTITIES {
            if run.scalar(q).is_some() {
                batch_checks.push(batch_check(run, q));
            }
        }
    }
    Findings {
        runs: runs
            .iter()
            .map(|r| RunRow {
                name: r.name.clone(),
                source: r.source.display().to_string(),
                origin: r.origin,
                scene: r.scene.clone(),
                aspect_ratio: r.grain.aspect_ratio,
                layout: r
                    .grain
                    .layout
                    .map_or("spheres".to_string(), |l| l.as_str().to_string()),
                subspheres: r.grain.subspheres,
                shear_velocity: r.shear_velocity,
                complete_batches: r.complete_batches,
                batch_duration: r.batch_duration,
                steady_state: r.steady_state.clone(),
                largest_drift: r.largest_drift,
                band_inertial_number: r.band_inertial_number_range(),
                band_cells: r.band_cells().len(),
            })
            .collect(),
        skipped,
        batch_checks,
        findings: c.out,
        figures: Vec::new(),
    }
}

fn orientation_claims(c: &mut Claims) {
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

fn packing_claims(c: &mut Claims) {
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
fn largest_ar_reference(runs: &[RunResult], name: &str) -> Option<(f64, String)> {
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

fn normal_stress_claims(c: &mut Claims) {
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

fn friction_claims(c: &mut Claims) {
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

fn viscosity_claims(c: &mut Claims) {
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
