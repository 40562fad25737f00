//! `lscd compare --a FILES… --b FILES… --out DIR`: one cell from two sources (two codes, two
//! builds, two settings) side by side, every difference in units of the combined replica error.

use lsc_daemon::compare::{self, CompareRequest};
use lsc_daemon::error::CommandError;
use std::path::PathBuf;

/// Options of `lscd compare`.
#[derive(clap::Args)]
#[command(
    after_help = "Each side is the replicas (NAME-s<seed>) of one scene: fields files (*.json, *.json.gz) or directories of them, as `lscd report` takes them; errors are the scatter between the replicas, s/sqrt(K). Rows: agree |z| < 2, differ |z| >= 3, unclear between, not decidable when a side has one replica. Example:\n  lscd compare --a-label square --a floor/fields/study-ar1-square-s*.fields.json.gz \\\n               --b-label jittered --b floor/fields/study-ar1-jittered-s*.fields.json.gz --out cmp"
)]
pub struct CompareArgs {
    /// Side A: fields files (`lscd run --fields-out`, `lscd coarse-grain`; `*.json` or
    /// `*.json.gz`) or directories of them, the replicas of one scene.
    #[arg(long, required = true, num_args = 1.., value_name = "FIELDS|DIR")]
    a: Vec<PathBuf>,
    /// Side B, as side A.
    #[arg(long, required = true, num_args = 1.., value_name = "FIELDS|DIR")]
    b: Vec<PathBuf>,
    /// Name of side A in the table and the figures.
    #[arg(long, default_value = "A", value_name = "LABEL")]
    a_label: String,
    /// Name of side B.
    #[arg(long, default_value = "B", value_name = "LABEL")]
    b_label: String,
    /// Wall sphere diameter d_p, m, for inputs that do not record it (the rows of N above
    /// 2 d_p need it).
    #[arg(long, value_name = "METRES")]
    wall_sphere_diameter: Option<f64>,
    /// Directory of the comparison (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// The command line as given, the program named `lscd`, arguments with blanks quoted.
fn command_line() -> String {
    let mut words = vec!["lscd".to_string()];
    for arg in std::env::args().skip(1) {
        if arg.is_empty() || arg.contains(char::is_whitespace) {
            words.push(format!("'{arg}'"));
        } else {
            words.push(arg);
        }
    }
    words.join(" ")
}

/// `lscd compare`.
pub fn compare(args: CompareArgs) -> Result<(), CommandError> {
    let request = CompareRequest {
        a: args.a,
        a_label: args.a_label,
        b: args.b,
        b_label: args.b_label,
        wall_sphere_diameter: args.wall_sphere_diameter,
        command_line: command_line(),
    };
    let (comparison, written) = compare::build_comparison(&request, &args.out)?;
    let mut text = compare::rows_table(&comparison);
    text.push_str("\nwritten:\n");
    for path in &written {
        text.push_str(&format!("  {}\n", path.display()));
    }
    super::print_text(&text)
}
