//! `lscd verify`'s cases as tests: every case must pass its stated tolerance.

use lsc_daemon::verify::{format_report, run_all};

#[test]
fn every_verification_case_passes() {
    let report = run_all();
    let failed: Vec<String> = report
        .cases
        .iter()
        .filter(|c| !c.passed)
        .map(|c| {
            format!(
                "{} / {}: expected {}, measured {}, rel {}",
                c.name, c.quantity, c.expected, c.measured, c.rel_error
            )
        })
        .collect();
    assert!(
        failed.is_empty(),
        "failed cases:\n{}\n\nfull report:\n{}",
        failed.join("\n"),
        format_report(&report)
    );
    // The suite covers what the engine issue lists.
    for needle in [
        "elastic impact",
        "visco-elastic impact",
        "oblique impact",
        "paper material (Table I)",
    ] {
        assert!(
            report.cases.iter().any(|c| c.name.contains(needle)),
            "missing {needle}"
        );
    }
}
