//! `lscd compare` on the floor study's fields files (three replicas of each floor) and on
//! copies of them with known changes.

use super::*;
use std::path::{Path, PathBuf};

/// The committed fields files of one floor (`square`, `jittered`), three seeds.
fn floor_files(floor: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/floor/fields");
    [11, 2024, 7]
        .iter()
        .map(|s| dir.join(format!("study-ar1-{floor}-s{s}.fields.json.gz")))
        .collect()
}

fn request(a: Vec<PathBuf>, b: Vec<PathBuf>) -> CompareRequest {
    CompareRequest {
        a,
        a_label: "A".into(),
        b,
        b_label: "B".into(),
        wall_sphere_diameter: Some(0.00855),
        command_line: "lscd compare".into(),
    }
}

fn gunzip(path: &Path) -> serde_json::Value {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{e}"));
    serde_json::from_reader(flate2::read::GzDecoder::new(file)).unwrap_or_else(|e| panic!("{e}"))
}

/// Copies of `files` as plain `*.fields.json` in a fresh directory `tag`, each changed by `edit`.
fn edited(tag: &str, files: &[PathBuf], edit: impl Fn(&mut serde_json::Value)) -> Vec<PathBuf> {
    let dir = std::env::temp_dir().join(format!("lsc-compare-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    files
        .iter()
        .map(|f| {
            let mut value = gunzip(f);
            edit(&mut value);
            let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("x.gz");
            let path = dir.join(name.trim_end_matches(".gz"));
            std::fs::write(&path, value.to_string()).unwrap_or_else(|e| panic!("{e}"));
            path
        })
        .collect()
}

/// Multiply every value of the entries of `section` named in `names` by `factor` (and their
/// errors by |factor|).
fn scale(value: &mut serde_json::Value, section: &str, names: &[&str], factor: f64) {
    let Some(list) = value[section].as_array_mut() else {
        panic!("no {section}")
    };
    for entry in list {
        let name = entry["name"].as_str().unwrap_or("").to_string();
        if !names.contains(&name.as_str()) {
            continue;
        }
        for (part, f) in [("value", factor), ("standard_error", factor.abs())] {
            match &mut entry[part] {
                serde_json::Value::Array(values) => {
                    for v in values.iter_mut() {
                        if let Some(x) = v.as_f64() {
                            *v = serde_json::json!(x * f);
                        }
                    }
                }
                v => {
                    if let Some(x) = v.as_f64() {
                        *v = serde_json::json!(x * f);
                    }
                }
            }
        }
    }
}

fn row<'a>(c: &'a Comparison, start: &str) -> &'a Row {
    c.rows
        .iter()
        .find(|r| r.quantity.starts_with(start))
        .unwrap_or_else(|| panic!("no row {start}"))
}

#[test]
fn a_scene_against_itself_agrees_in_every_row_with_z_zero() {
    let c = compare(&request(floor_files("square"), floor_files("square")))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((c.a.replica_count(), c.b.replica_count()), (3, 3));
    // Spheres: no θx rows; 20 rows with the band at three heights.
    assert_eq!(
        c.rows.len(),
        20,
        "{:?}",
        c.rows.iter().map(|r| &r.quantity).collect::<Vec<_>>()
    );
    assert!(c.rows.iter().all(|r| !r.quantity.starts_with("θx")));
    for r in &c.rows {
        assert_eq!((r.word, r.z), (Word::Agree, Some(0.0)), "{r:?}");
        assert!(r.combined_error.is_some_and(|e| e > 0.0), "{r:?}");
    }
    for p in &c.profiles {
        assert!(p.summary.bins > 0, "{p:?}");
        assert_eq!(
            (p.summary.word, p.summary.mean_square_z),
            (Word::Agree, Some(0.0)),
            "{}",
            p.quantity
        );
    }
}

#[test]
fn stresses_scaled_by_a_fifth_move_the_stress_rows_by_a_fifth_and_leave_friction_alone() {
    let stresses = [
        "stress_xx",
        "stress_xy",
        "stress_xz",
        "stress_yx",
        "stress_yy",
        "stress_yz",
        "stress_zx",
        "stress_zy",
        "stress_zz",
        "shear_stress",
        "pressure",
        "n1",
        "n2",
        "n3",
    ];
    let scalars = [
        "shear_stress_band",
        "pressure_band",
        "n1_band",
        "n2_band",
        "n3_band",
    ];
    let b = edited("stress", &floor_files("square"), |v| {
        scale(v, "cell_fields", &stresses, 1.2);
        scale(v, "scalars", &scalars, 1.2);
    });
    let c = compare(&request(floor_files("square"), b)).unwrap_or_else(|e| panic!("{e}"));
    for start in ["τ", "P", "N1", "N2", "N3"] {
        for r in c.rows.iter().filter(|r| r.quantity.starts_with(start)) {
            let (a, b) = (
                r.a.as_ref().map_or(f64::NAN, |s| s.value),
                r.b.as_ref().map_or(f64::NAN, |s| s.value),
            );
            assert!((b - 1.2 * a).abs() <= 1e-9 * a.abs(), "{r:?}");
            let se =
                r.a.as_ref()
                    .and_then(|s| s.standard_error)
                    .unwrap_or(f64::NAN);
            let z = -0.2 * a / (se * (1.0f64 + 1.44).sqrt());
            assert!(
                (r.z.unwrap_or(f64::NAN) - z).abs() < 1e-9 * z.abs(),
                "{r:?}"
            );
        }
    }
    // τ/P, its slope, φ, h and the band do not change.
    for r in c
        .rows
        .iter()
        .filter(|r| !["τ", "P", "N"].iter().any(|s| r.quantity.starts_with(s)))
    {
        assert_eq!((r.word, r.z), (Word::Agree, Some(0.0)), "{r:?}");
    }
    assert!(
        row(&c, "P, band").z.is_some_and(|z| z < -2.0),
        "{:?}",
        row(&c, "P")
    );
}

#[test]
fn a_shifted_packing_fraction_and_faster_grains_differ_where_they_were_changed_only() {
    let b = edited("shift", &floor_files("square"), |v| {
        scale(v, "cell_fields", &["velocity_x"], 1.2);
        for s in v["scalars"].as_array_mut().into_iter().flatten() {
            if s["name"] == "packing_fraction_band" {
                let x = s["value"].as_f64().unwrap_or(f64::NAN);
                s["value"] = serde_json::json!(x + 0.03);
            }
        }
    });
    let c = compare(&request(floor_files("square"), b)).unwrap_or_else(|e| panic!("{e}"));
    for r in &c.rows {
        if r.quantity == "φ, band" || r.quantity == "φ, band − outside" {
            assert_eq!(r.word, Word::Differ, "{r:?}");
            assert!((r.difference.unwrap_or(0.0) + 0.03).abs() < 1e-12, "{r:?}");
        } else {
            assert_eq!((r.word, r.z), (Word::Agree, Some(0.0)), "{r:?}");
        }
    }
    for p in &c.profiles {
        let expected = if p.quantity.starts_with("v_x") {
            Word::Differ
        } else {
            Word::Agree
        };
        assert_eq!(p.summary.word, expected, "{}: {:?}", p.quantity, p.summary);
    }
}

#[test]
fn one_replica_decides_nothing_and_says_why() {
    let c = compare(&request(
        floor_files("square")[..1].to_vec(),
        floor_files("jittered"),
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.a.replica_count(), 1);
    for r in &c.rows {
        assert_eq!(r.word, Word::NotDecidable, "{r:?}");
        assert!(r.note.contains("A has 1 replica"), "{r:?}");
        assert!(
            r.a.as_ref().is_some_and(|a| a.standard_error.is_none()),
            "{r:?}"
        );
    }
    for p in &c.profiles {
        assert_eq!(
            (p.summary.word, p.summary.bins),
            (Word::NotDecidable, 0),
            "{}",
            p.quantity
        );
    }
}

#[test]
fn the_floors_differ_in_the_whole_band_normal_stresses() {
    let c = compare(&request(floor_files("square"), floor_files("jittered")))
        .unwrap_or_else(|e| panic!("{e}"));
    // recordings/floor/README.md: N2 −15.5 ± 6.6 against +21.9 ± 1.2 Pa, N3 +32.9 ± 15.7
    // against −14.9 ± 2.0 Pa.
    let n2 = row(&c, "N2, whole band");
    assert_eq!(n2.word, Word::Differ, "{n2:?}");
    assert!(
        (n2.a.as_ref().map_or(0.0, |a| a.value) + 15.5).abs() < 0.05,
        "{n2:?}"
    );
    assert_eq!(row(&c, "N3, whole band").word, Word::Differ);
    assert_eq!(row(&c, "N1, whole band").word, Word::Agree);
    assert_eq!(row(&c, "μ, slope").word, Word::Agree);
}
