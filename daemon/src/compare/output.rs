//! What `lscd compare` writes: `compare.md` (the rows, the profiles, the provenance),
//! `compare.json` (the same, with the profiles bin by bin) and the SVG figures overlaying the
//! two sides with their replica errors.

use super::quantities::{HEIGHT_NAMES, ProfilePair, Row};
use super::{AGREE_BELOW_Z, Comparison, DIFFER_FROM_Z, Side};
use crate::error::CommandError;
use crate::plot::{LINE_COLOURS, Marker, Panel, PlotPoint, PlotSeries, panels_svg};
use crate::report::cell;
use crate::report::findings::sig;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A value in the unit the table shows: lengths in mm, the rest as they are.
fn shown(value: f64, unit: &str) -> String {
    if unit == "m" {
        sig(value * 1e3)
    } else {
        sig(value)
    }
}

/// The unit the table shows.
fn shown_unit(unit: &str) -> &str {
    match unit {
        "m" => "mm",
        "1" => "",
        other => other,
    }
}

fn side_cell(value: &Option<super::quantities::SideValue>, unit: &str) -> String {
    match value {
        None => "—".to_string(),
        Some(v) => match v.standard_error {
            Some(se) => format!(
                "{} ± {} (K = {})",
                shown(v.value, unit),
                shown(se, unit),
                v.replicas
            ),
            None => format!("{} (K = {})", shown(v.value, unit), v.replicas),
        },
    }
}

fn z_cell(row: &Row) -> String {
    match (row.z, row.difference, row.combined_error) {
        (Some(z), _, _) => format!("{z:.2}"),
        (None, Some(d), Some(_)) if d != 0.0 => "∞".to_string(),
        _ => "—".to_string(),
    }
}

/// The rows as a Markdown table (what the command prints).
pub fn rows_table(c: &Comparison) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| quantity | unit | {} (A) | {} (B) | A − B | combined SE | z | word | note |",
        cell(&c.a.label),
        cell(&c.b.label)
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for r in &c.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | **{}** | {} |",
            cell(&r.quantity),
            shown_unit(r.unit),
            side_cell(&r.a, r.unit),
            side_cell(&r.b, r.unit),
            r.difference.map_or("—".to_string(), |d| shown(d, r.unit)),
            r.combined_error
                .map_or("—".to_string(), |e| shown(e, r.unit)),
            z_cell(r),
            r.word.as_str(),
            cell(&r.note)
        );
    }
    s
}

fn profiles_table(c: &Comparison) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| profile | bins n | Σ z²/n | RMS z | max abs z | at (mm) | word | note |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for p in &c.profiles {
        let m = &p.summary;
        let number = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2}"));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} = {} | **{}** | {} |",
            cell(&p.quantity),
            m.bins,
            number(m.mean_square_z),
            number(m.rms_z),
            number(m.max_abs_z),
            p.abscissa,
            m.max_at.map_or("—".to_string(), |x| sig(x * 1e3)),
            m.word.as_str(),
            cell(&m.note)
        );
    }
    s
}

fn side_section(s: &mut String, name: &str, side: &Side) {
    let r = &side.result;
    let _ = writeln!(
        s,
        "- **{name}: {}** (`{}`): scene {}, {}, V = {} m/s, floor {}, d_p = {}, K = {} replica(s), {} complete batches (fewest); files:",
        cell(&side.label),
        side.flag,
        cell(&r.scene),
        r.grain.label(),
        r.shear_velocity.map_or("—".to_string(), sig),
        r.floor
            .map_or("not recorded".to_string(), |f| format!("{f:?}")),
        r.wall_sphere_diameter
            .map_or("not recorded".to_string(), |d| format!(
                "{} mm",
                sig(d * 1e3)
            )),
        side.replica_count(),
        r.complete_batches
    );
    for f in &side.files {
        let _ = writeln!(s, "  - `{}`", cell(&f.display().to_string()));
    }
}

/// `compare.md`.
fn markdown(c: &Comparison, figures: &[String]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# LSC compare: {} (A) against {} (B)\n",
        cell(&c.a.label),
        cell(&c.b.label)
    );
    let _ = writeln!(
        s,
        "Each side is the replicas of one scene (independent fillings named NAME-s<seed>); every value is the mean over its K replicas and its error the scatter between them, s/√K (ν = K − 1), \
         each quantity read off each replica as `lscd report` reads it (band cells: shear_band = 1 and φ ≥ {}; N above 2 d_p: band cells whose centre is at least 2 d_p above the floor). \
         z = (A − B)/√(SE_A² + SE_B²): **agree** for |z| < {AGREE_BELOW_Z}, **differ** for |z| ≥ {DIFFER_FROM_Z}, **unclear** between, **not decidable** when a side has no error (one replica: batch means of one run are no error between fillings) or lacks the quantity. \
         With K = 3 a side's error has ν = 2: read a lone |z| near 3 with care.\n",
        crate::report::input::MIN_BULK_PACKING_FRACTION
    );
    let _ = writeln!(s, "## Inputs\n");
    side_section(&mut s, "A", &c.a);
    side_section(&mut s, "B", &c.b);
    let _ = writeln!(s, "\nCommand: `{}`\n", c.command_line.replace('`', "'"));
    let _ = writeln!(s, "## Quantities\n");
    match &c.heights {
        Some(h) => {
            let _ = writeln!(
                s,
                "Heights: of the z rows where both sides have a band fit, the lowest, the highest and the one nearest halfway: {}.\n",
                HEIGHT_NAMES
                    .iter()
                    .zip(h.z)
                    .map(|(n, z)| format!("{n} z = {} mm", sig(z * 1e3)))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        None => {
            let _ = writeln!(
                s,
                "Heights: no z row has a band fit on both sides; the band and v_x(y) rows at three heights are left out.\n"
            );
        }
    }
    s.push_str(&rows_table(c));
    let _ = writeln!(s, "\n## Profiles\n");
    let _ = writeln!(
        s,
        "Bin by bin z_i = (A_i − B_i)/√(SE_A,i² + SE_B,i²) over the n bins with a value and an error on both sides; Σ z²/n is read through its root, RMS z, with the same thresholds as one z (a summary, not a test: neighbouring bins are correlated). \
         v_x(y) and φ(y) use bulk cells only (φ ≥ {}); φ(y) is the mean over the bulk cells of each column.\n",
        crate::report::input::MIN_BULK_PACKING_FRACTION
    );
    s.push_str(&profiles_table(c));
    let _ = writeln!(s, "\n## Figures\n");
    for f in figures {
        let _ = writeln!(s, "- [{f}]({f})");
    }
    s
}

/// `compare.json`.
#[derive(Serialize)]
struct ComparisonJson<'a> {
    a: SideJson<'a>,
    b: SideJson<'a>,
    heights: &'a Option<super::Heights>,
    rows: &'a [Row],
    profiles: &'a [ProfilePair],
    figures: &'a [String],
    command_line: &'a str,
}

#[derive(Serialize)]
struct SideJson<'a> {
    label: &'a str,
    flag: &'a str,
    scene: &'a str,
    replicas: usize,
    files: &'a [PathBuf],
}

fn side_json(side: &Side) -> SideJson<'_> {
    SideJson {
        label: &side.label,
        flag: side.flag,
        scene: &side.result.scene,
        replicas: side.replica_count(),
        files: &side.files,
    }
}

/// A panel of `profiles` (both sides, with their errors).
fn panel(c: &Comparison, profile: &ProfilePair, y_label: &str) -> Panel {
    let series = |side: &Side, values: &[Option<crate::stats::Estimate>], k: usize| PlotSeries {
        label: format!("{} (K = {})", side.label, side.replica_count()),
        colour: LINE_COLOURS[if k == 0 { 0 } else { 3 }],
        marker: if k == 0 {
            Marker::Circle
        } else {
            Marker::Triangle
        },
        points: profile
            .x
            .iter()
            .zip(values)
            .filter_map(|(&x, e)| {
                e.map(|e| PlotPoint {
                    x,
                    y: e.value,
                    y_error: e.standard_error,
                })
            })
            .collect(),
        connect: true,
    };
    Panel {
        title: format!(
            "{}: {} RMS z = {}",
            profile.quantity,
            profile.summary.word.as_str(),
            profile
                .summary
                .rms_z
                .map_or("—".to_string(), |z| format!("{z:.2}"))
        ),
        x_label: format!("{} (m)", profile.abscissa),
        y_label: y_label.to_string(),
        series: vec![series(&c.a, &profile.a, 0), series(&c.b, &profile.b, 1)],
        ..Panel::default()
    }
}

fn find<'a>(c: &'a Comparison, start: &str) -> Vec<&'a ProfilePair> {
    c.profiles
        .iter()
        .filter(|p| p.quantity.starts_with(start))
        .collect()
}

/// Write the figures, `compare.md` and `compare.json` into `out`; the files written.
pub fn write(c: &Comparison, out: &Path) -> Result<Vec<PathBuf>, CommandError> {
    let size = (900, 600);
    let figures: Vec<(&str, &str, &str, usize)> = vec![
        ("compare_velocity_x.svg", "v_x(y)", "v_x (m/s)", 3),
        ("compare_packing_fraction.svg", "φ(y)", "φ", 1),
        ("compare_theta_x.svg", "θx(y)", "θx (rad)", 1),
        ("compare_surface_height.svg", "h(y)", "h (m)", 1),
        ("compare_band.svg", "band ", "band centre, width (m)", 2),
    ];
    let mut names = Vec::new();
    let mut written = Vec::new();
    for (file, start, y_label, columns) in figures {
        let panels: Vec<Panel> = find(c, start)
            .into_iter()
            .map(|p| panel(c, p, y_label))
            .collect();
        if panels.is_empty() {
            continue;
        }
        let svg = panels_svg(&panels, columns, size).map_err(CommandError::Failed)?;
        let path = out.join(file);
        write_file(&path, &svg)?;
        names.push(file.to_string());
        written.push(path);
    }
    let path = out.join("compare.md");
    write_file(&path, &markdown(c, &names))?;
    written.push(path);
    let json = ComparisonJson {
        a: side_json(&c.a),
        b: side_json(&c.b),
        heights: &c.heights,
        rows: &c.rows,
        profiles: &c.profiles,
        figures: &names,
        command_line: &c.command_line,
    };
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| CommandError::failed(format!("cannot serialise the comparison: {e}")))?;
    let path = out.join("compare.json");
    write_file(&path, &text)?;
    written.push(path);
    Ok(written)
}

fn write_file(path: &Path, text: &str) -> Result<(), CommandError> {
    std::fs::write(path, text)
        .map_err(|e| CommandError::failed(format!("{}: cannot write it: {e}", path.display())))
}
