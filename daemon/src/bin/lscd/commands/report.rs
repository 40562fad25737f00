//! `lscd report DIR|FIELDS.json|REC.mcap … --out REPORT_DIR`: the paper's figures 3–7 as SVG
//! and its claims tested against the runs (findings.md, findings.json).

use lsc_daemon::error::CommandError;
use lsc_daemon::report;
use std::path::PathBuf;

/// Options of `lscd report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// Inputs: directories (every `<run>/fields.json`, `*.json`, `*.json.gz` and `*.mcap` in
    /// them), fields JSON files (`lscd run --fields-out`, gzipped or not) or MCAP recordings.
    #[arg(required = true, value_name = "DIR|FIELDS.json|REC.mcap")]
    inputs: Vec<PathBuf>,
    /// Directory of the report (created if missing).
    #[arg(long, value_name = "REPORT_DIR")]
    out: PathBuf,
}

/// `lscd report`.
pub fn report(args: ReportArgs) -> Result<(), CommandError> {
    let outcome = report::build_report(&args.inputs, &args.out)?;
    for warning in &outcome.warnings {
        lsc_shared::note!("lscd: warning: {warning}");
    }
    let mut text = report::claims_table(&outcome.findings);
    text.push_str("\nwritten:\n");
    for path in &outcome.written {
        text.push_str(&format!("  {}\n", path.display()));
    }
    super::print_text(&text)
}
