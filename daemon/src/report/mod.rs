//! `lscd report`: the paper's figures 3–7 and a table of its claims, each tested against the
//! runs given (fields JSON of `lscd run --fields-out` or MCAP recordings).
//!
//! * [`input`]: finding and reading the inputs into one [`RunResult`] each;
//! * [`verdicts`]: the verdict rules, on the 95 % intervals of [`crate::stats`] (t intervals with
//!   the batches' degrees of freedom, Welch–Satterthwaite, fits, autocorrelation of batch means);
//! * [`findings`]: the claims and their verdicts, the per-run list, the batch checks;
//! * [`figures`]: the SVG figures.
//!
//! Runs are grouped by (layout, aspect ratio); a run of spheres belongs to both layout series,
//! a run of several grain shapes is skipped with a warning. [`build_report`] writes
//! `findings.md`, `findings.json` and the figures into the output directory.

pub mod figures;
pub mod findings;
pub mod input;
pub mod profiles;
pub mod verdicts;

pub use findings::{Findings, evaluate};
pub use input::RunResult;

use crate::error::CommandError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What [`build_report`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOutcome {
    /// The findings written.
    pub findings: Findings,
    /// Every file written (figures, findings.md, findings.json).
    pub written: Vec<PathBuf>,
    /// Warnings (skipped runs).
    pub warnings: Vec<String>,
}

/// Prepare `out` for writing: create it when missing; refuse a path that is a file or cannot
/// be created or written.
pub fn prepare_output_directory(out: &Path) -> Result<(), CommandError> {
    if out.exists() && !out.is_dir() {
        return Err(CommandError::bad_input(format!(
            "--out = {}: is a file (allowed: a directory, created if missing)",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| {
        CommandError::bad_input(format!(
            "--out = {}: cannot create the directory: {e} (allowed: a writable directory)",
            out.display()
        ))
    })?;
    let probe = out.join(".lscd-report-write-test");
    std::fs::write(&probe, b"").map_err(|e| {
        CommandError::bad_input(format!(
            "--out = {}: cannot write into it: {e} (allowed: a writable directory)",
            out.display()
        ))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Read the runs under `inputs` (directories, fields JSON files, recordings), test the claims,
/// and write the figures, `findings.md` and `findings.json` into `out`.
pub fn build_report(inputs: &[PathBuf], out: &Path) -> Result<ReportOutcome, CommandError> {
    let files = input::discover(inputs)?;
    prepare_output_directory(out)?;
    let mut runs = Vec::new();
    let mut skipped = Vec::new();
    for file in &files {
        match input::read_run(file)? {
            Ok(run) => runs.push(run),
            Err(skip) => skipped.push(skip),
        }
    }
    let mut warnings: Vec<String> = skipped
        .iter()
        .map(|s| format!("{}: skipped: {}", s.source.display(), s.reason))
        .collect();
    if runs.is_empty() {
        return Err(CommandError::bad_input(format!(
            "no usable runs among {} input file(s): {}",
            files.len(),
            warnings.join("; ")
        )));
    }
    let (mut runs, replica_warnings) = input::replicas::group_replicas(runs);
    warnings.extend(replica_warnings);
    runs.sort_by(|a, b| {
        (a.grain.layout.map(|l| l.as_str()), a.grain.aspect_ratio)
            .partial_cmp(&(b.grain.layout.map(|l| l.as_str()), b.grain.aspect_ratio))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut findings = evaluate(&runs, skipped);
    let mut written = figures::write_figures(&runs, out).map_err(CommandError::Failed)?;
    findings.figures = written
        .iter()
        .filter_map(|p| p.file_name().and_then(|n| n.to_str()).map(str::to_string))
        .collect();
    let markdown_path = out.join("findings.md");
    write_file(&markdown_path, &markdown(&findings))?;
    written.push(markdown_path);
    let json_path = out.join("findings.json");
    let json = serde_json::to_string_pretty(&findings)
        .map_err(|e| CommandError::failed(format!("cannot serialise the findings: {e}")))?;
    write_file(&json_path, &json)?;
    written.push(json_path);
    Ok(ReportOutcome {
        findings,
        written,
        warnings,
    })
}

fn write_file(path: &Path, text: &str) -> Result<(), CommandError> {
    std::fs::write(path, text)
        .map_err(|e| CommandError::failed(format!("{}: cannot write it: {e}", path.display())))
}

/// Text of a cell of a Markdown table: pipes escaped, `<`, `>` and `&` as HTML entities (a
/// name is never markup), control characters (newlines, escape sequences) as `\u{..}` so
/// they neither break the table nor reach a terminal that prints the file; empty as a dash.
pub(crate) fn cell(text: &str) -> String {
    if text.is_empty() {
        return "—".to_string();
    }
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '|' => out.push_str("\\|"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

/// The claims table alone (what `lscd report` prints).
pub fn claims_table(findings: &Findings) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| claim | paper | subject | measured (± SE, 95 % t interval) | verdict | method | note |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for f in &findings.findings {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | **{}** | {} | {} |",
            f.claim,
            cell(f.statement),
            cell(&f.subject),
            cell(&f.measured),
            f.verdict,
            cell(&f.method),
            cell(&f.note)
        );
    }
    s
}

/// `findings.md`: the runs, the batch checks, the claims and the figures.
pub fn markdown(findings: &Findings) -> String {
    use findings::sig;
    let mut s = String::new();
    let _ = writeln!(s, "# LSC report: the paper's claims against these runs\n");
    let _ = writeln!(
        s,
        "Verdicts use 95 % Student-t intervals. A result that merges K ≥ 2 replicas (independent fillings, runs named NAME-s<seed>) takes every error from the scatter between its replicas, ν = K − 1; \
         a single run has its batch-means error, ν = B − 1 for B complete batches, which understates the scatter between trajectories (see the replica table), and a fit over its cells has none. \
         Combinations of results use Welch–Satterthwaite ν. A result without any error, or whose window drifts, is not fit to judge: its rows are inconclusive and say why. \
         A sign claim **agrees** when the whole interval has the claimed sign, **disagrees** when the whole interval has the opposite sign, \
         else it is **inconclusive**; **not measured** means the inputs lack what the claim needs. \
         Band quantities are the band averages of the runs (cells with shear_band = 1 and φ ≥ {}).\n",
        input::MIN_BULK_PACKING_FRACTION
    );
    let _ = writeln!(s, "## Runs\n");
    let _ = writeln!(
        s,
        "| run | replicas | scene | AR | layout | subspheres | floor | V (m/s) | batches B | batch (s) | steady state | band I range | band cells | source |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &findings.runs {
        let steady = match r.largest_drift {
            Some(d) => format!("{} (largest drift {:.2} SE)", r.steady_state, d),
            None => r.steady_state.clone(),
        };
        let range = r.band_inertial_number.map_or("—".to_string(), |[a, b]| {
            format!("{} – {}", sig(a), sig(b))
        });
        let replicas = if r.replicas.is_empty() {
            "1".to_string()
        } else {
            format!("{} ({})", r.replicas.len(), r.replicas.join(", "))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&r.name),
            cell(&replicas),
            cell(&r.scene),
            r.aspect_ratio,
            r.layout,
            r.subspheres,
            r.floor.as_deref().unwrap_or("—"),
            r.shear_velocity.map_or("—".to_string(), sig),
            r.complete_batches,
            match (r.batch_duration, r.origin) {
                (None, _) => "—".to_string(),
                // A recording holds no batch length: averaged time / B bounds it from above.
                (Some(t), input::Origin::Recording) => format!("≤ {} (recording)", sig(t)),
                (Some(t), input::Origin::FieldsJson) => sig(t),
            },
            cell(&steady),
            range,
            r.band_cells,
            cell(&r.source)
        );
    }
    if !findings.skipped.is_empty() {
        let _ = writeln!(s, "\nSkipped:\n");
        for k in &findings.skipped {
            let _ = writeln!(
                s,
                "* {}: {}",
                cell(&k.source.display().to_string()),
                cell(&k.reason)
            );
        }
    }
    let _ = writeln!(s, "\n## Claims\n");
    s.push_str(&claims_table(findings));
    if !findings.replica_checks.is_empty() {
        let _ = writeln!(s, "\n## Replicas against batch means\n");
        let _ = writeln!(
            s,
            "For each result with replicas: the standard error of the replica mean from the scatter between the replicas (between, what the verdicts use) \
             and the one the runs' own batch-means errors give, √(Σ SEᵢ²)/K (within). A ratio above 1 is how far batch means of one run understate the error.\n"
        );
        let _ = writeln!(
            s,
            "| result | quantity | K | between | within | between / within |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for c in &findings.replica_checks {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                cell(&c.run),
                c.quantity,
                c.replicas,
                sig(c.between),
                sig(c.within),
                sig(c.ratio)
            );
        }
    }
    let _ = writeln!(s, "\n## Autocorrelation and batch length (single runs)\n");
    let _ = writeln!(
        s,
        "τ_int is the integrated autocorrelation time of each scalar's fine series inside the window (Sokal's automatic windowing, c = 5, error by Madras–Sokal); \
         batches shorter than 10 τ_int are merged into blocks that long before the batch-means error of a single run is formed (ν = blocks − 1), \
         and without a τ_int there is no error. Results with replicas take their errors from the replicas instead (table above).\n"
    );
    let _ = writeln!(
        s,
        "| run | quantity | batch (s) | B | τ_int (s) | N_eff | 10 τ_int (s) | batches per block | blocks | status |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    let opt = |v: Option<f64>| v.map_or("—".to_string(), sig);
    for c in &findings.batch_checks {
        let tau = match (c.tau_int, c.tau_int_error) {
            (Some(t), Some(e)) => format!("{} ± {}", sig(t), sig(e)),
            (Some(t), None) => sig(t),
            _ => "—".to_string(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&c.run),
            c.quantity,
            opt(c.batch_duration),
            c.batches,
            tau,
            opt(c.effective_samples),
            opt(c.batch_needed),
            c.merged,
            c.blocks,
            cell(&c.status)
        );
    }
    let _ = writeln!(s, "\n## Figures\n");
    let _ = writeln!(
        s,
        "Error bars are ±1 standard error. Local (per-cell) plots show the band cells binned along the abscissa \
         into {} groups of about equal count per run (mean ± standard error of the mean of the group); \
         colours mark the aspect ratio, markers the layout (● overlapping, ▲ touching, × spheres).\n",
        figures::LOCAL_BINS
    );
    for name in &findings.figures {
        let _ = writeln!(s, "* [{name}]({name})");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_engine::analysis::average::FIELDS_FORMAT_VERSION;
    use serde_json::json;

    /// A fields JSON of a 4 × 3 grid whose middle columns are the band, for AR `ar` with
    /// `layout`, with four batches of batch means.
    fn synthetic_fields(ar: f64, layout: &str, subspheres: usize, n1: f64) -> serde_json::Value {
        let (ny, nz) = (4usize, 3usize);
        let cells = ny * nz;
        let band: Vec<f64> = (0..cells)
            .map(|c| if matches!(c % ny, 1 | 2) { 1.0 } else { 0.0 })
            .collect();
        let field = |name: &str, unit: &str, f: &dyn Fn(usize) -> f64| {
            json!({"name": name, "unit": unit,
                   "value": (0..cells).map(f).collect::<Vec<f64>>(),
                   "standard_error": vec![0.01; cells]})
        };
        let p = |c: usize| 100.0 + 10.0 * (c / ny) as f64;
        let scalars = [
            ("theta_x_mean", 0.5 / ar),
            ("theta_x_band", 0.4 / ar),
            ("theta_x_outside_band", 0.6 / ar),
            ("packing_fraction_band", 0.58),
            ("packing_fraction_outside_band", 0.6),
            ("friction_coefficient_band", 0.3 + 0.05 * ar),
            ("n1_band", n1),
            ("n2_band", 2.0),
            ("n3_band", -n1 - 2.0),
            ("pressure_band", 110.0),
            ("surface_depression_band", 0.001),
        ];
        json!({
            "format_version": FIELDS_FORMAT_VERSION,
            "run": {"scene": format!("synthetic-ar{ar}"),
                    "shapes": [{"aspect_ratio": ar, "layout": layout, "subspheres": subspheres, "count": 100}],
                    "shear_velocity": 0.1, "end_time": 10.0},
            "grid": {"x_length": 0.01, "y_edges": [0.0, 0.01, 0.02, 0.03, 0.04],
                     "z_edges": [0.0, 0.01, 0.02, 0.03], "y_periodic": false},
            "cell_fields": [
                field("packing_fraction", "1", &|_| 0.6),
                field("shear_band", "1", &|c| band[c]),
                field("stress_xx", "Pa", &|c| p(c) + n1 / 2.0),
                field("stress_yy", "Pa", &|c| p(c) - n1 / 2.0),
                field("stress_zz", "Pa", &|c| p(c)),
                field("pressure", "Pa", &p),
                field("shear_stress", "Pa", &|c| 0.4 * p(c)),
                field("strain_rate", "1/s", &|c| 1.0 + c as f64),
                field("viscosity", "Pa s", &|c| 40.0 / (1.0 + c as f64)),
                field("inertial_number", "1", &|c| 0.01 * (1.0 + c as f64)),
                field("n1", "Pa", &|_| n1),
            ],
            "y_profiles": [{"name": "theta_x_profile", "unit": "rad",
                            "value": [0.6, 0.4, null, 0.6], "standard_error": [0.01, 0.01, null, 0.01]}],
            "z_profiles": [{"name": "band_centre", "unit": "m", "value": [0.02, 0.02, null],
                            "standard_error": [0.001, 0.001, null]},
                           {"name": "band_width", "unit": "m", "value": [0.01, 0.012, null],
                            "standard_error": [0.001, 0.001, null]}],
            "scalars": scalars.iter().map(|(n, v)| json!({"name": n, "unit": "1", "value": v, "standard_error": 0.001 * (1.0 + v.abs())})).collect::<Vec<_>>(),
            "settings": {"batch_duration": 0.5},
            "complete_batches": 4,
            "steady_state": {"verdict": "steady", "largest_drift": 1.2},
            "batches": {"names": scalars.iter().map(|s| s.0).collect::<Vec<_>>(),
                        "values": (0..4).map(|b| scalars.iter().map(|(_, v)| v + 0.001 * [1.0, -1.0, 0.5, -0.5][b]).collect::<Vec<f64>>()).collect::<Vec<_>>()}
        })
    }

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("lsc-report-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        dir
    }

    fn write_run(dir: &Path, run: &str, value: &serde_json::Value) {
        let run_dir = dir.join(run);
        std::fs::create_dir_all(&run_dir).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(run_dir.join("fields.json"), value.to_string())
            .unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn report_reads_synthetic_fields_json() {
        let dir = scratch("read");
        write_run(&dir, "ar3t", &synthetic_fields(3.0, "touching", 3, -5.0));
        let file = input::InputFile {
            path: dir.join("ar3t/fields.json"),
            explicit: true,
            shown: PathBuf::from("ar3t/fields.json"),
        };
        let run = input::read_run(&file)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|s| panic!("{}", s.reason));
        assert_eq!(run.name, "ar3t");
        assert_eq!(run.grain.aspect_ratio, 3.0);
        assert!(run.grain.in_series(lsc_shared::scene::Layout::Touching));
        assert!(!run.grain.in_series(lsc_shared::scene::Layout::Overlapping));
        assert_eq!((run.ny(), run.nz(), run.complete_batches), (4, 3, 4));
        assert_eq!(run.band_cells(), vec![1, 2, 5, 6, 9, 10]);
        // n2, n3 are derived from the diagonal stresses; the null of the profile is NaN.
        let n2 = run.cell("n2").unwrap_or_else(|| panic!("n2"));
        // σyy − σzz = (P − N1/2) − P = 2.5 Pa for N1 = −5 Pa.
        assert!((n2.at(0) - 2.5).abs() < 1e-12, "{}", n2.at(0));
        assert!(run.y_profiles["theta_x_profile"].at(2).is_nan());
        let theta = run
            .scalar("theta_x_band")
            .unwrap_or_else(|| panic!("theta"));
        assert!((theta.value - 0.4 / 3.0).abs() < 1e-12);
        let batches = run
            .batch_means
            .as_ref()
            .unwrap_or_else(|| panic!("batches"));
        assert_eq!(batches.column("n1_band").map(|c| c.len()), Some(4));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn report_writes_figures_and_findings_for_a_directory() {
        let dir = scratch("dir");
        let out = dir.join("out");
        write_run(&dir, "ar1", &synthetic_fields(1.0, "overlapping", 1, -0.1));
        write_run(&dir, "ar3t", &synthetic_fields(3.0, "touching", 3, -5.0));
        // A run of two grain shapes is skipped with a warning.
        let mut mixed = synthetic_fields(2.0, "touching", 2, -5.0);
        mixed["run"]["shapes"] = json!([
            {"aspect_ratio": 2.0, "layout": "touching", "subspheres": 2, "count": 10},
            {"aspect_ratio": 3.0, "layout": "touching", "subspheres": 3, "count": 10}
        ]);
        write_run(&dir, "mixed", &mixed);
        let outcome =
            build_report(std::slice::from_ref(&dir), &out).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            outcome
                .warnings
                .iter()
                .any(|w| w.contains("mixed") && w.contains("2 kinds of grain")),
            "{:?}",
            outcome.warnings
        );
        for name in [
            "fig3a_theta_x_profile.svg",
            "fig3b_theta_x_mean.svg",
            "fig4_packing.svg",
            "fig5_normal_stress.svg",
            "fig6a_tau_vs_p.svg",
            "fig6b_mu.svg",
            "fig7a_viscosity.svg",
            "fig7b_scaled_viscosity.svg",
            "fig4b_surface_height.svg",
            "fig5e_normal_stress_profiles.svg",
            "findings.md",
            "findings.json",
        ] {
            let path = out.join(name);
            let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            assert!(size > 100, "{name}: {size} bytes");
            assert!(size < 200_000, "{name}: {size} bytes");
            assert!(outcome.written.contains(&path), "{name} not listed");
        }
        assert_eq!(outcome.findings.runs.len(), 2);
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("findings.json")).unwrap_or_default(),
        )
        .unwrap_or_else(|e| panic!("findings.json: {e}"));
        assert_eq!(json["figures"].as_array().map(|a| a.len()), Some(10));
        assert!(json["findings"].as_array().is_some_and(|a| a.len() > 15));
        let md = std::fs::read_to_string(out.join("findings.md")).unwrap_or_default();
        assert!(
            md.contains("n1_negative") && md.contains("not measured"),
            "{md}"
        );
        // N1 < 0 with a tiny error: the AR-3 run agrees.
        let n1 = outcome
            .findings
            .findings
            .iter()
            .find(|f| f.claim == "n1_negative" && f.subject.starts_with("AR 3 touching"))
            .unwrap_or_else(|| panic!("n1 finding"));
        assert_eq!(n1.verdict, verdicts::Verdict::Agrees);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn report_refuses_impossible_fields_files_naming_the_entry() {
        let dir = scratch("impossible");
        type Damage = Box<dyn Fn(&mut serde_json::Value)>;
        let cases: Vec<(&str, Damage)> = vec![
            (
                "scalars[n1_band].standard_error = -1",
                Box::new(|v| v["scalars"][6]["standard_error"] = json!(-1.0)),
            ),
            (
                "aspect_ratio = 1e308",
                Box::new(|v| v["run"]["shapes"][0]["aspect_ratio"] = json!(1e308)),
            ),
            (
                "cell_fields[pressure].value has 1 entries: allowed 12",
                Box::new(|v| v["cell_fields"][5]["value"] = json!([100.0])),
            ),
            (
                "grid.y_edges = 5 values",
                Box::new(|v| v["grid"]["y_edges"] = json!([0.0, 0.02, 0.01, 0.03, 0.04])),
            ),
            (
                "complete_batches = 9223372036854775808",
                Box::new(|v| v["complete_batches"] = json!(9_223_372_036_854_775_808u64)),
            ),
        ];
        for (k, (expected, damage)) in cases.iter().enumerate() {
            let mut bad = synthetic_fields(3.0, "touching", 3, -5.0);
            damage(&mut bad);
            let run = format!("case{k}");
            write_run(&dir, &run, &bad);
            let err = build_report(&[dir.join(&run).join("fields.json")], &dir.join("out"))
                .expect_err(expected);
            assert_eq!(err.exit_status(), 2, "{err}");
            assert!(err.to_string().contains(expected), "{expected}: {err}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn report_escapes_names_in_its_tables() {
        let dir = scratch("escape");
        let mut odd = synthetic_fields(3.0, "touching", 3, -5.0);
        odd["run"]["scene"] = json!("evil\n| x |\u{1b}[2J<script>alert(1)</script>");
        write_run(&dir, "ar3t", &odd);
        let out = dir.join("out");
        build_report(std::slice::from_ref(&dir), &out).unwrap_or_else(|e| panic!("{e}"));
        let md = std::fs::read_to_string(out.join("findings.md")).unwrap_or_default();
        assert!(!md.contains('\u{1b}'), "a raw escape reached findings.md");
        assert!(!md.contains("<script>"), "raw markup in findings.md");
        assert!(
            md.contains("&lt;script&gt;") && md.contains("\\u{1b}"),
            "{md}"
        );
        let row = md
            .lines()
            .find(|l| l.starts_with("| ar3t |"))
            .unwrap_or_else(|| panic!("no run row in {md}"));
        assert!(row.contains("evil\\u{a}\\| x \\|"), "{row}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Numbers in `value`.
    fn count_numbers(value: &serde_json::Value) -> usize {
        match value {
            serde_json::Value::Number(_) => 1,
            serde_json::Value::Array(a) => a.iter().map(count_numbers).sum(),
            serde_json::Value::Object(o) => o.values().map(count_numbers).sum(),
            _ => 0,
        }
    }

    /// Replace the `k`-th number of `value` (document order) with `with`; false when there are
    /// fewer.
    fn replace_number(
        value: &mut serde_json::Value,
        k: &mut usize,
        with: &serde_json::Value,
    ) -> bool {
        match value {
            serde_json::Value::Number(_) if *k == 0 => {
                *value = with.clone();
                true
            }
            serde_json::Value::Number(_) => {
                *k -= 1;
                false
            }
            serde_json::Value::Array(a) => a.iter_mut().any(|v| replace_number(v, k, with)),
            serde_json::Value::Object(o) => o.values_mut().any(|v| replace_number(v, k, with)),
            _ => false,
        }
    }

    /// Seeded report-input fuzz: numbers of a fields file set to extremes, null, strings or
    /// negatives, keys dropped, the text cut short. Every case either reports (exit 0) or is
    /// refused as bad input (exit 2): no panic, no other failure. A failing case prints its
    /// seed.
    #[test]
    fn report_inputs_fuzzed_are_reported_or_refused_never_a_panic() {
        let dir = scratch("fuzz");
        let extremes = [
            json!(null),
            json!(-1.0),
            json!(0.0),
            json!(1e308),
            json!(-1e308),
            json!(5e-324),
            json!(9_223_372_036_854_775_807u64),
            json!("x"),
            json!([]),
        ];
        let (mut reported, mut refused) = (0, 0);
        for seed in 0u64..120 {
            // A small linear congruential generator: the seed replays the case.
            let mut state = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let mut next = |n: usize| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                ((state >> 33) as usize) % n.max(1)
            };
            let mut value = synthetic_fields(1.0 + next(5) as f64, "touching", 3, -5.0);
            let text = match seed % 4 {
                0 | 1 => {
                    for _ in 0..1 + next(6) {
                        let mut k = next(count_numbers(&value));
                        let with = extremes[next(extremes.len())].clone();
                        replace_number(&mut value, &mut k, &with);
                    }
                    value.to_string()
                }
                2 => {
                    let keys = [
                        "grid",
                        "cell_fields",
                        "scalars",
                        "run",
                        "batches",
                        "settings",
                    ];
                    if let Some(o) = value.as_object_mut() {
                        o.remove(keys[next(keys.len())]);
                    }
                    value.to_string()
                }
                _ => {
                    let text = value.to_string();
                    text[..next(text.len())].to_string()
                }
            };
            let run = format!("case{seed}");
            std::fs::create_dir_all(dir.join(&run)).unwrap_or_else(|e| panic!("{e}"));
            std::fs::write(dir.join(&run).join("fields.json"), &text)
                .unwrap_or_else(|e| panic!("{e}"));
            let result = std::panic::catch_unwind(|| {
                build_report(&[dir.join(&run).join("fields.json")], &dir.join("out"))
            });
            match result {
                Ok(Ok(_)) => reported += 1,
                Ok(Err(e)) => {
                    assert_eq!(e.exit_status(), 2, "seed {seed}: {e}");
                    refused += 1;
                }
                Err(_) => panic!("seed {seed}: the report panicked"),
            }
        }
        assert!(
            reported > 0 && refused > 0,
            "{reported} reported, {refused} refused"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn report_refuses_another_format_version() {
        let dir = scratch("version");
        let mut old = synthetic_fields(3.0, "touching", 3, -5.0);
        old["format_version"] = json!(1);
        write_run(&dir, "old", &old);
        let err = build_report(std::slice::from_ref(&dir), &dir.join("out"))
            .expect_err("version 1 refused");
        let message = err.to_string();
        assert_eq!(err.exit_status(), 2);
        assert!(
            message.contains("format_version = 1") && message.contains("old/fields.json"),
            "{message}"
        );
        let err = build_report(&[dir.join("missing")], &dir.join("out")).expect_err("missing");
        assert!(err.to_string().contains("missing"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn report_reads_the_demo_recording() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/demo.mcap");
        let file = input::InputFile {
            path,
            explicit: true,
            shown: PathBuf::from("demo.mcap"),
        };
        let run = input::read_run(&file)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|s| panic!("{}", s.reason));
        assert_eq!(run.origin, input::Origin::Recording);
        assert_eq!(run.grain.aspect_ratio, 3.0);
        assert_eq!(
            run.grain.layout,
            Some(lsc_shared::scene::Layout::Overlapping)
        );
        assert!(!run.band_cells().is_empty());
        // N1 per cell and its band mean are derived from the recorded diagonal stresses.
        let n1 = run.scalar("n1_band").unwrap_or_else(|| panic!("n1_band"));
        assert!(n1.value.is_finite() && n1.standard_error > 0.0, "{n1:?}");
        let check = findings::batch_check(&run, "n1_band");
        assert_eq!(check.status, "not available (recording)");
    }

    #[test]
    fn report_survives_nulls_and_empty_arrays() {
        let dir = scratch("odd");
        let mut odd = synthetic_fields(5.0, "overlapping", 9, -5.0);
        odd["grid"]["y_edges"] = json!([]);
        odd["grid"]["z_edges"] = json!([]);
        odd["cell_fields"] =
            json!([{"name": "packing_fraction", "unit": "1", "value": [], "standard_error": []}]);
        odd["scalars"] = json!([{"name": "n1_band", "unit": "Pa", "value": null, "standard_error": null},
                                {"name": "theta_x_band", "unit": "rad", "value": 0.5, "standard_error": null}]);
        odd["batches"] = json!({"names": ["theta_x_band"], "values": [[null], []]});
        odd["complete_batches"] = json!(1);
        odd["steady_state"] = json!(null);
        write_run(&dir, "odd", &odd);
        let outcome = build_report(std::slice::from_ref(&dir), &dir.join("out"))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(outcome.findings.runs.len(), 1);
        // θx is read off the profile, which this file lacks: not measured, not a panic or an
        // agreement.
        let theta = outcome
            .findings
            .findings
            .iter()
            .find(|f| f.claim == "theta_band_value")
            .unwrap_or_else(|| panic!("theta finding"));
        assert_eq!(theta.verdict, verdicts::Verdict::NotMeasured);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn report_refuses_bad_output_and_recordings_without_fields() {
        let dir = scratch("bad");
        write_run(&dir, "ar3t", &synthetic_fields(3.0, "touching", 3, -5.0));
        // --out is a file.
        let file = dir.join("taken");
        std::fs::write(&file, "x").unwrap_or_else(|e| panic!("{e}"));
        let err = build_report(&[dir.join("ar3t")], &file).expect_err("file as --out");
        assert!(
            err.to_string().contains("is a file") && err.exit_status() == 2,
            "{err}"
        );
        // An MCAP with a channel but no fields frame.
        // (in a subdirectory, so the directory itself holds only the fields run)
        std::fs::create_dir_all(dir.join("rec")).unwrap_or_else(|e| panic!("{e}"));
        let recording = dir.join("rec").join("empty.mcap");
        {
            let out = std::fs::File::create(&recording).unwrap_or_else(|e| panic!("{e}"));
            let mut writer =
                mcap::Writer::new(std::io::BufWriter::new(out)).unwrap_or_else(|e| panic!("{e}"));
            writer.finish().unwrap_or_else(|e| panic!("{e}"));
        }
        let err = build_report(&[recording], &dir.join("out")).expect_err("no fields frames");
        let message = err.to_string();
        assert!(
            message.contains("empty.mcap") && message.contains("no fields frames"),
            "{message}"
        );
        assert_eq!(err.exit_status(), 2);
        // A JSON in the directory that is no fields file is skipped, not refused.
        std::fs::write(dir.join("sweep.json"), "{\"runs\": []}").unwrap_or_else(|e| panic!("{e}"));
        let outcome = build_report(std::slice::from_ref(&dir), &dir.join("out"))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(outcome.findings.runs.len(), 1);
        assert!(
            outcome.warnings.iter().any(|w| w.contains("sweep.json")),
            "{:?}",
            outcome.warnings
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
