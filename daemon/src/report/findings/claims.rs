//! The builder of the findings list: a claim tested per run, as a trend against AR per layout
//! series, or not measured (and why), with the notes on comparability.

use super::estimates::{describe, scalar_estimate, sig};
use super::{Finding, LAYOUTS};
use crate::report::input::RunResult;
use crate::report::verdicts::{Sign, Verdict, monotone_verdict, sign_verdict};
use crate::stats::{Estimate, difference};
use lsc_shared::scene::Layout;

/// The runs of the `layout` series (spheres included), by aspect ratio.
pub fn series(runs: &[RunResult], layout: Layout) -> Vec<&RunResult> {
    let mut out: Vec<&RunResult> = runs.iter().filter(|r| r.grain.in_series(layout)).collect();
    out.sort_by(|a, b| a.grain.aspect_ratio.total_cmp(&b.grain.aspect_ratio));
    out
}

/// The subject of a claim tested on one result: its grain and name, `AR 3 touching
/// (study-ar3-touching)`.
pub(super) fn subject_of(run: &RunResult) -> String {
    format!("{} ({})", run.grain.label(), run.name)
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

/// What one test of a claim found on one subject: the [`Finding`] but its claim, and the runs
/// its verdict rests on (a run unfit to judge turns an agree or disagree into inconclusive).
pub(super) struct Measurement {
    pub(super) subject: String,
    pub(super) method: String,
    pub(super) measured: String,
    pub(super) estimate: Option<Estimate>,
    pub(super) verdict: Verdict,
    pub(super) note: String,
    pub(super) judged_on: Vec<String>,
}

/// Why `run` cannot feed an agree or disagree verdict (None when it can): no error at all
/// (one run with fewer than two complete batches), or a window that is not steady.
pub fn unfit_reason(run: &RunResult) -> Option<String> {
    if run.replicas.len() < 2 && run.complete_batches < 2 {
        return Some(format!(
            "{}: {} complete batches and no replicas, so no error to judge by",
            run.name, run.complete_batches
        ));
    }
    if run.steady_state.starts_with("drifting") {
        return Some(format!("{}: not steady ({})", run.name, run.steady_state));
    }
    None
}

/// A trend claim against AR ([`Claims::trend`]): the claim, the unit and claimed sign of the
/// change, the estimate per result, what it is (for the method) and what follows
/// `<layout> series` in the subject.
#[derive(Clone, Copy)]
pub(super) struct Trend<'f> {
    pub(super) claim: Claim,
    pub(super) unit: &'f str,
    pub(super) sign: Sign,
    pub(super) estimate_of: &'f dyn Fn(&RunResult) -> Option<Estimate>,
    pub(super) what: &'f str,
    pub(super) subject_suffix: &'f str,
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
            mut verdict,
            mut note,
            judged_on,
        } = measurement;
        let unfit: Vec<String> = judged_on
            .iter()
            .filter_map(|name| self.runs.iter().find(|r| r.name == *name))
            .filter_map(unfit_reason)
            .collect();
        if !unfit.is_empty() && matches!(verdict, Verdict::Agrees | Verdict::Disagrees) {
            note = join_notes(&[
                format!(
                    "not fit to judge ({}): would be {verdict}",
                    unfit.join("; ")
                ),
                note,
            ]);
            verdict = Verdict::Inconclusive;
        }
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
                judged_on: Vec::new(),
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
                    subject: subject_of(run),
                    method: method.to_string(),
                    measured: describe(&e, unit),
                    estimate: Some(e),
                    verdict: sign_verdict(&e, sign),
                    note,
                    judged_on: vec![run.name.clone()],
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

    /// A monotone trend claim against AR in each layout series, by contrasts: the endpoint
    /// contrast (largest AR − smallest) and the steps between neighbouring ARs (independent
    /// results, Welch ν); see [`monotone_verdict`].
    pub(super) fn trend(&mut self, trend: Trend) {
        for layout in LAYOUTS {
            self.trend_in(layout, &trend);
        }
    }

    /// [`Self::trend`] in the `layout` series alone.
    pub(super) fn trend_in(&mut self, layout: Layout, trend: &Trend) {
        let Trend {
            claim,
            unit,
            sign,
            estimate_of,
            what,
            subject_suffix,
        } = *trend;
        {
            let members: Vec<(&RunResult, Estimate)> = series(self.runs, layout)
                .into_iter()
                .filter_map(|r| Some((r, estimate_of(r)?)))
                .filter(|(_, e)| e.value.is_finite())
                .collect();
            let subject = format!("{} series{subject_suffix}", layout.as_str());
            if distinct_count(members.iter().map(|m| m.0.grain.aspect_ratio)) < 2 {
                let note = format!(
                    "needs ≥ 2 aspect ratios with {what} in the {} series ({})",
                    layout.as_str(),
                    available(self.runs)
                );
                self.not_measured_in(claim, subject, note);
                return;
            }
            let (first, last) = (&members[0], &members[members.len() - 1]);
            let endpoint = difference(last.1, first.1);
            let steps: Vec<Estimate> = members
                .windows(2)
                .map(|w| difference(w[1].1, w[0].1))
                .collect();
            let ars: Vec<String> = members
                .iter()
                .map(|m| m.0.grain.aspect_ratio.to_string())
                .collect();
            let direction = match sign {
                Sign::Negative => "falls",
                Sign::Positive => "rises",
            };
            let method = format!(
                "{what} at AR {}: {direction} if the endpoint contrast (AR {} − AR {}) has that sign at 95 % and no step between neighbouring ARs the opposite one (Welch ν)",
                ars.join(", "),
                last.0.grain.aspect_ratio,
                first.0.grain.aspect_ratio
            );
            let step_text: Vec<String> = steps.iter().map(|s| sig(s.value)).collect();
            let unit_text = if unit == "1" { "" } else { unit };
            let judged_on = members.iter().map(|m| m.0.name.clone()).collect();
            let members_only: Vec<&RunResult> = members.iter().map(|m| m.0).collect();
            self.push(
                claim,
                Measurement {
                    subject,
                    method,
                    measured: format!(
                        "endpoint {}; steps {}",
                        describe(&endpoint, unit_text),
                        step_text.join(", ")
                    ),
                    estimate: Some(endpoint),
                    verdict: monotone_verdict(&endpoint, &steps, sign),
                    note: comparability_note(&members_only),
                    judged_on,
                },
            );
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
pub fn distinct_count(values: impl Iterator<Item = f64>) -> usize {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    v.len()
}

/// The scalar `name` of `run` as an estimate, without its note.
pub(super) fn scalar_only(run: &RunResult, name: &str) -> Option<Estimate> {
    scalar_estimate(run, name).map(|(e, _)| e)
}
