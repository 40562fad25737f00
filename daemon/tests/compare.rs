//! `lscd compare` as a user runs it: the floor study's fields files square against jittered,
//! and the bad inputs it refuses with exit status 2 and the field named.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fields_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../recordings/floor/fields")
}

fn floor(name: &str) -> Vec<String> {
    [11, 2024, 7]
        .iter()
        .map(|s| format!("study-ar1-{name}-s{s}.fields.json.gz"))
        .collect()
}

/// `lscd compare ARGS` run in the fields directory (so the inputs are named relatively).
fn lscd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lscd"))
        .current_dir(fields_dir())
        .arg("compare")
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("start lscd: {e}"))
}

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lsc-compare-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir
}

fn refused(output: &Output, expected: &[&str]) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{e:?} not in {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn the_floors_compared_write_the_table_the_figures_and_the_provenance() {
    let out = scratch("floors");
    let (a, b) = (floor("square"), floor("jittered"));
    let out_arg = out.display().to_string();
    let mut args = vec!["--a-label", "square", "--a"];
    args.extend(a.iter().map(String::as_str));
    args.extend(["--b-label", "jittered", "--b"]);
    args.extend(b.iter().map(String::as_str));
    args.extend(["--wall-sphere-diameter", "0.00855", "--out", &out_arg]);
    let output = lscd(&args);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let n2 = stdout
        .lines()
        .find(|l| l.starts_with("| N2, whole band"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(n2.contains("**differ**"), "{n2}");
    for file in [
        "compare.md",
        "compare.json",
        "compare_velocity_x.svg",
        "compare_packing_fraction.svg",
        "compare_surface_height.svg",
        "compare_band.svg",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    // Spheres: no θx figure.
    assert!(!out.join("compare_theta_x.svg").exists());
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        md.contains("`study-ar1-square-s2024.fields.json.gz`"),
        "{md}"
    );
    assert!(
        md.contains("Command: `lscd compare --a-label square"),
        "{md}"
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("compare.json")).unwrap_or_default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(json["a"]["replicas"], 3);
    assert!(
        json["rows"].as_array().is_some_and(|r| r.len() == 20),
        "{}",
        json["rows"]
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_sides_are_refused_naming_what_is_wrong() {
    let out = scratch("bad");
    let out_arg = out.display().to_string();
    let (a, b) = (floor("square"), floor("jittered"));
    // An empty side.
    refused(&lscd(&["--a", "--b", &b[0], "--out", &out_arg]), &["--a"]);
    refused(
        &lscd(&["--a", &out_arg, "--b", &b[0], "--out", &out_arg]),
        &["--a: ", "no inputs found"],
    );
    // An unreadable file.
    refused(
        &lscd(&[
            "--a",
            &a[0],
            "--b",
            "no-such.fields.json",
            "--out",
            &out_arg,
        ]),
        &["no-such.fields.json", "no such file"],
    );
    let garbage = out.join("garbage.fields.json");
    std::fs::write(&garbage, "not json").unwrap_or_else(|e| panic!("{e}"));
    refused(
        &lscd(&[
            "--a",
            &a[0],
            "--b",
            &garbage.display().to_string(),
            "--out",
            &out_arg,
        ]),
        &["--b: ", "garbage.fields.json", "not a fields JSON file"],
    );
    // A side of two scenes.
    refused(
        &lscd(&["--a", &a[0], &b[0], "--b", &b[1], "--out", &out_arg]),
        &[
            "--a: scenes = study-ar1-square-s11, study-ar1-jittered-s11",
            "allowed one scene",
        ],
    );
    // Another grid: the same file with its y edges stretched.
    let mut value: serde_json::Value = {
        use std::io::Read as _;
        let mut text = String::new();
        let file = std::fs::File::open(fields_dir().join(&b[0])).unwrap_or_else(|e| panic!("{e}"));
        flate2::read::GzDecoder::new(file)
            .read_to_string(&mut text)
            .unwrap_or_else(|e| panic!("{e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"))
    };
    for e in value["grid"]["y_edges"]
        .as_array_mut()
        .into_iter()
        .flatten()
    {
        *e = serde_json::json!(e.as_f64().unwrap_or(0.0) * 1.1);
    }
    let stretched = out.join("stretched-s1.fields.json");
    std::fs::write(&stretched, value.to_string()).unwrap_or_else(|e| panic!("{e}"));
    refused(
        &lscd(&[
            "--a",
            &a[0],
            "--b",
            &stretched.display().to_string(),
            "--out",
            &out_arg,
        ]),
        &[
            "grid.y_edges: --a (A) has 51 edges",
            "--b (B) has 51 edges",
            "allowed the same grid",
        ],
    );
    // Labels.
    refused(
        &lscd(&[
            "--a",
            &a[0],
            "--b",
            &b[0],
            "--b-label",
            "A",
            "--out",
            &out_arg,
        ]),
        &[
            "--b-label = \"A\"",
            "allowed a label other than --a-label's",
        ],
    );
    let _ = std::fs::remove_dir_all(&out);
}
