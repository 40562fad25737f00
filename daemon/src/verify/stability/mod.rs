//! Stiff and extreme cases (`lscd verify stability`).
//!
//! Every case builds a scene the way a user's would be built and either runs it to a bounded end
//! (at most [`MAX_CASE_STEPS`] steps, so nothing can hang) or is stopped before or during the run.
//! The outcome of a case is one of
//! - `passed`: it ran to the end and its output passed the physical check the case states;
//! - `refused`: the builder refused the scene up front (the message names field, value and what
//!   is allowed);
//! - `caught`: the stability guard stopped the run (its diagnostic says what and where);
//! - `unphysical`: it ran to the end without a guard trip, but the output failed the check.
//!
//! Each case also states the outcome it is expected to have; the matrix (and the tests in
//! `daemon/tests/stability.rs`) compare the two. No number printed or serialised here is ever
//! NaN: non-finite figures are left out.

mod bed_cases;
mod pair;
mod pair_cases;

pub use bed_cases::{
    dense_packing_case, elastic_release_speed, initial_overlap_case, initial_overlap_cases,
    initial_overlap_scene, multisphere_case,
};
pub use pair::{PairRun, StepChoice, build_with_step, run_pair};
pub use pair_cases::{
    elastic_energy_case, friction_case, impact_speed_case, impact_speed_cases, overdamped_case,
    time_step_case, time_step_cases, youngs_modulus_case,
};

use serde::Serialize;
use std::fmt::Write as _;

/// No case takes more steps than this (the bound that rules out a hang).
pub const MAX_CASE_STEPS: u64 = 2_000_000;
/// Young's moduli of the modulus sweep, Pa: from a soft rubber to Chung & Ooi's aluminium oxide.
pub const YOUNGS_MODULI: [f64; 5] = [1e6, 1e7, 1e9, 7e10, 3.8e11];
/// Modulus the dt = auto scaling is compared against, Pa (the paper's).
pub const REFERENCE_MODULUS: f64 = 1e7;
/// Simulated time the projected run times are quoted for, s.
pub const PROJECTED_SIMULATED_TIME: f64 = 1.0;
/// Largest |E(t)/E₀ − 1| accepted over an elastic collision at dt = auto (t_c/50), where E is the
/// kinetic energy plus the Hertz elastic energy (2/5) ρ ξ^{5/2}.
pub const ELASTIC_ENERGY_BOUND: f64 = 2e-3;
/// Largest |e − 1| accepted for the restitution of an elastic collision at dt = auto.
pub const ELASTIC_RESTITUTION_BOUND: f64 = 1e-3;
/// Largest |e − 1| accepted for the elastic hard impact at a coarse but stable step (0.5× and
/// 1× the stability limit, a few steps per contact).
pub const COARSE_RESTITUTION_BOUND: f64 = 0.1;
/// The very large normal damping constant of the overdamped case, s.
pub const OVERDAMPED_NORMAL_DAMPING: f64 = 1e-2;

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Ran to the end; the stated physical check passed.
    Passed,
    /// The builder refused the scene up front.
    Refused,
    /// The stability guard stopped the run with a diagnostic.
    Caught,
    /// Ran to the end without a guard trip, but the output failed its check.
    Unphysical,
}

impl Outcome {
    /// The word the matrix prints.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Passed => "passed",
            Outcome::Refused => "refused",
            Outcome::Caught => "caught",
            Outcome::Unphysical => "unphysical",
        }
    }
}

/// A named figure of a case (finite values only), in the unit its name gives.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    /// What it is, with its unit.
    pub name: String,
    /// Its value.
    pub value: f64,
}

/// One row of the stability matrix.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityCase {
    /// What was run.
    pub name: String,
    /// The outcome the case is designed to have.
    pub expected: Outcome,
    /// The outcome it had.
    pub outcome: Outcome,
    /// The check and what it found (passed or failed), the builder's message (refused), the
    /// guard's diagnostic (caught), or why the case is pending.
    pub detail: String,
    /// Why the expected outcome is what it is, where that needs saying (known limits).
    pub note: Option<String>,
    /// Key figures of the run.
    pub figures: Vec<Figure>,
}

impl StabilityCase {
    /// True when the outcome is the expected one.
    pub fn as_expected(&self) -> bool {
        self.outcome == self.expected
    }

    fn with_note(mut self, note: &str) -> Self {
        self.note = Some(note.to_string());
        self
    }

    fn figure(mut self, name: &str, value: f64) -> Self {
        if value.is_finite() {
            self.figures.push(Figure {
                name: name.to_string(),
                value,
            });
        }
        self
    }
}

/// The whole matrix.
#[derive(Debug, Clone, Serialize, Default)]
pub struct StabilityReport {
    /// One row per case.
    pub cases: Vec<StabilityCase>,
}

impl StabilityReport {
    /// True when every case had its expected outcome.
    pub fn all_as_expected(&self) -> bool {
        self.cases.iter().all(StabilityCase::as_expected)
    }
}

/// Run the whole matrix.
pub fn run_matrix() -> StabilityReport {
    let mut cases: Vec<StabilityCase> = YOUNGS_MODULI
        .iter()
        .map(|&e| youngs_modulus_case(e))
        .collect();
    cases.extend(impact_speed_cases());
    cases.push(elastic_energy_case());
    cases.push(overdamped_case());
    cases.push(friction_case(0.0));
    cases.push(friction_case(1.0));
    cases.extend(initial_overlap_cases());
    cases.push(dense_packing_case(150));
    cases.extend(time_step_cases());
    cases.push(multisphere_case(16));
    StabilityReport { cases }
}

/// The matrix as text: one row per case (outcome, expected, name), the detail indented below.
pub fn format_matrix(report: &StabilityReport) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{:>3}  {:<10} {:<10} case", "#", "outcome", "expected");
    for (i, c) in report.cases.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:>3}  {:<10} {:<10} {}{}",
            i + 1,
            c.outcome.as_str(),
            c.expected.as_str(),
            c.name,
            if c.as_expected() {
                ""
            } else {
                "   <-- UNEXPECTED"
            }
        );
        let _ = writeln!(out, "{:>27}{}", "", c.detail);
        if let Some(note) = &c.note {
            let _ = writeln!(out, "{:>27}note: {note}", "");
        }
    }
    let count = |o: Outcome| report.cases.iter().filter(|c| c.outcome == o).count();
    let unexpected = report.cases.iter().filter(|c| !c.as_expected()).count();
    let _ = writeln!(
        out,
        "\n{} cases: {} passed, {} refused, {} caught, {} unphysical; {} not as expected",
        report.cases.len(),
        count(Outcome::Passed),
        count(Outcome::Refused),
        count(Outcome::Caught),
        count(Outcome::Unphysical),
        unexpected
    );
    out
}

impl std::fmt::Display for StabilityReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&format_matrix(self))
    }
}
