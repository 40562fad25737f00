//! The builder of the findings list: a claim tested per run, as a trend against AR per layout
//! series, or not measured (and why), with the notes on comparability.

use super::estimates::{describe, scalar_estimate, sig};
use super::{Finding, LAYOUTS};
use crate::report::input::RunResult;
use crate::report::verdicts::{Sign, Verdict, sign_verdict};
use crate::stats::{Estimate, weighted_line_fit};
use lsc_shared::scene::Layout;

/// The runs of the `layout` series (spheres included), by aspect ratio.
pub fn series(runs: &[RunResult], layout: Layout) -> Vec<&RunResult> {
    let mut out: Vec<&RunResult> = runs.iter().filter(|r| r.grain.in_series(layout)).collect();
    out.sort_by(|a, b| a.grain.aspect_ratio.total_cmp(&b.grain.aspect_ratio));
    out
}

/// `AR 1, 3 (touching)`: the aspect ratios of the inputs, for "not measured" notes.
pub(super) fn available(runs: &[RunResult]) -> String {
    if runs.is_empty() {
        return "no runs".to_string();
    }
    let labels: Vec<String> = runs.iter().map(|r| r.grain.label()).collect();
    format!("inputs: {}", labels.join(", "))
}

/// A claim of the paper: its short identifier (e.g. `n1_negative`) and its statement.
#[derive(Debug, Clone, Copy)]
pub(super) struct Claim {
    pub(super) id: &'static str,
    pub(super) statement: &'static str,
}

/// What one test of a claim found on one subject: the [`Finding`] but its claim.
pub(super) struct Measurement {
    pub(super) subject: String,
    pub(super) method: String,
    pub(super) measured: String,
    pub(super) estimate: Option<Estimate>,
    pub(super) verdict: Verdict,
    pub(super) note: String,
}

/// Builder of the findings list.
pub(super) struct Claims<'a> {
    pub(super) runs: &'a [RunResult],
    pub(super) out: Vec<Finding>,
}

impl<'a> Claims<'a> {
    pub(super) fn push(&mut self, claim: Claim, measurement: Measurement) {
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

    pub(super) fn not_measured(&mut self, claim: Claim, needs: &str) {
        let note = format!("needs {needs} ({})", available(self.runs));
        self.not_measured_in(claim, "—".to_string(), note);
    }

    /// A claim that could not be measured for `subject` (a series or a run), and why.
    pub(super) fn not_measured_in(&mut self, claim: Claim, subject: String, note: String) {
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
    pub(super) fn at_aspect_ratio(&self, ar: f64) -> Vec<&'a RunResult> {
        let runs: &'a [RunResult] = self.runs;
        runs.iter()
            .filter(|r| (r.grain.aspect_ratio - ar).abs() < 1e-6)
            .collect()
    }

    /// A sign claim on a within-run estimate for every run of aspect ratio `ar` (or every run
    /// when `ar` is None).
    pub(super) fn sign_per_run(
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
    pub(super) fn trend(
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
pub(super) fn join_notes(notes: &[String]) -> String {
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
pub(super) fn distinct_count(values: impl Iterator<Item = f64>) -> usize {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    v.len()
}

/// The scalar `name` of `run` as an estimate, without its note.
pub(super) fn scalar_only(run: &RunResult, name: &str) -> Option<Estimate> {
    scalar_estimate(run, name).map(|(e, _)| e)
}
