//! End-to-end tests of multisphere scenes and the shear cell with the real `lscd`: presets,
//! settled states reused for another shear speed, and bad shape / cell input.

use lsc_tests::{lscd, scratch, stderr, write_file};

/// A small cell: 6 d × 6 d, 60 AR-2 rods, walls start at t = 0.05 s at the latest.
const CELL: &str = r#"
name = "small-cell"
seed = 7
[domain]
min = [0.0, -0.04, -0.013]
max = [0.0513, 0.04, 0.12]
periodic = [true, false, false]
gravity = [0.0, 0.0, -9.81]
[time]
until = 0.08
impact_speed = 1.0
[cell]
length = 0.0513
width = 0.0513
wall_height = 0.06
wall_sphere_diameter = 0.00855
shear_velocity = 0.038
settle_max_time = 0.05
[[fill]]
count = 60
equivalent_diameter = 0.00855
region_min = [0.0, -0.025, 0.001]
region_max = [0.0513, 0.025, 0.06]
[fill.shape]
aspect_ratio = 2.0
layout = "overlapping"
subspheres = 3
"#;

#[test]
fn presets_are_listed_and_dump_as_valid_scenes() {
    let o = lscd(&["presets", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    for n in [
        "demo",
        "paper-ar1",
        "paper-ar1.2-overlap",
        "paper-ar5-overlap",
        "paper-ar5-touching",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    for p in v.as_array().unwrap() {
        assert!(p["dt"].as_f64().unwrap() > 0.0, "{p}");
        assert!(p["spheres"].as_u64().unwrap() >= p["grains"].as_u64().unwrap());
    }
    let ar5 = v
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "paper-ar5-overlap")
        .unwrap();
    assert_eq!(ar5["grains"], 4318);
    assert_eq!(ar5["spheres"], 4318 * 9);
    let o = lscd(&["run", "--preset", "paper-ar3-touching", "--dump-scene"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("[cell]") && text.contains("layout = \"touching\""),
        "{text}"
    );
    let o = lscd(&["run", "--preset", "paper-ar7"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--preset = paper-ar7: allowed one of demo"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_settled_filling_is_saved_and_reused_for_another_shear_speed() {
    let dir = scratch("settled");
    let scene = write_file(&dir, "cell.toml", CELL);
    let settled = dir.join("settled.json");
    let final1 = dir.join("final1.json");
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &scene,
        "--settled-state",
        settled.to_str().unwrap(),
        "--final-state",
        final1.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("rigid bodies: 60 multisphere bodies"), "{err}");
    assert!(
        err.contains("walls started") && err.contains("settled state written"),
        "{err}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&final1).unwrap()).unwrap();
    let particles = v["particles"].as_array().unwrap();
    assert_eq!(particles.len(), 60, "bodies only, no wall spheres");
    assert!(particles[0]["orientation"].is_array());

    // Same bed, twice the shear speed.
    let faster = write_file(
        &dir,
        "faster.toml",
        &CELL.replace("shear_velocity = 0.038", "shear_velocity = 0.076"),
    );
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &faster,
        "--start-from",
        settled.to_str().unwrap(),
        "--until",
        "0.07",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("started from the settled state"), "{err}");

    // A scene of another size cannot start from it.
    let other = write_file(
        &dir,
        "other.toml",
        &CELL.replace("count = 60", "count = 50"),
    );
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &other,
        "--start-from",
        settled.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--start-from"), "{}", stderr(&o));
}

#[test]
fn bad_shapes_and_cells_are_rejected_with_field_value_and_range() {
    let dir = scratch("badcell");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "aspect ratio below 1",
            CELL.replace("aspect_ratio = 2.0", "aspect_ratio = 0.5"),
            vec!["fill[0].shape.aspect_ratio = 0.5", "[1, 5]"],
        ),
        (
            "n incompatible with AR",
            CELL.replace("layout = \"overlapping\"", "layout = \"touching\""),
            vec!["fill[0].shape.subspheres = 3", "touching"],
        ),
        (
            "more bodies than fit",
            CELL.replace("count = 60", "count = 5000"),
            vec!["fill[0].count = 5000", "fit"],
        ),
        (
            "zero-size cell",
            CELL.replace("width = 0.0513", "width = 0.0"),
            vec!["cell.width = 0", "allowed 1e-7 to 1e3 m"],
        ),
        (
            "cell length not whole diameters",
            CELL.replace("length = 0.0513", "length = 0.05"),
            vec!["cell.length = 0.05", "whole number"],
        ),
    ];
    for (what, text, needles) in cases {
        let p = write_file(&dir, &format!("{}.toml", what.replace(' ', "_")), &text);
        let o = lscd(&["run", "--headless", "--scene", &p]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
        for n in needles {
            assert!(err.contains(n), "{what}: missing {n:?} in {err}");
        }
    }
}

#[test]
fn field_averages_are_written_with_errors() {
    let dir = scratch("fields");
    let scene = write_file(&dir, "cell.toml", CELL);
    let out = dir.join("fields.json");
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &scene,
        "--fields-out",
        out.to_str().unwrap(),
        "--average-from",
        "0.02",
        "--sample-every",
        "50",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!(v["samples"].as_u64().unwrap() > 10, "{}", v["samples"]);
    let names: Vec<&str> = v["cell_fields"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    for n in ["packing_fraction", "stress_zz", "theta_x", "shear_band"] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let phi = v["cell_fields"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == "packing_fraction")
        .unwrap();
    let max_phi = phi["value"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|x| x.as_f64())
        .fold(0.0, f64::max);
    assert!(max_phi > 0.2 && max_phi < 0.8, "{max_phi}");
    assert!(v["y_edges"].is_null() && v["grid"]["y_edges"].is_array());
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &scene,
        "--fields-out",
        out.to_str().unwrap(),
        "--sample-every",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// A small cell of the demo's rods whose walls start at once, for runs of a few thousand steps.
fn quick_cell(dir: &std::path::Path) -> String {
    let o = lscd(&["run", "--preset", "demo", "--dump-scene"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let toml = String::from_utf8_lossy(&o.stdout)
        .replace("count = 600", "count = 120")
        .replace("settle_max_time = 5.0", "settle_max_time = 0.004");
    assert!(toml.contains("count = 120") && toml.contains("settle_max_time = 0.004"));
    write_file(dir, "quick.toml", &toml)
}

#[test]
fn until_error_ends_a_run_when_its_errors_are_small_enough_and_until_bounds_it() {
    let dir = scratch("until-error");
    let scene = quick_cell(&dir);
    let d = dir.to_string_lossy().into_owned();
    let run = |extra: &[&str], tag: &str| {
        let (state, fields) = (format!("{d}/{tag}.json"), format!("{d}/{tag}-fields.json"));
        let mut args = vec![
            "run",
            "--headless",
            "--scene",
            &scene,
            "--batch-duration",
            "0.005",
            "--sample-every",
            "20",
            "--final-state",
            &state,
            "--fields-out",
            &fields,
            "--average-from",
            "auto",
        ];
        args.extend_from_slice(extra);
        let o = lscd(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let read = |p: &str| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(p).expect("written")).expect("JSON")
        };
        (read(&state), read(&fields), stderr(&o))
    };
    // Loose targets: reached after the first few batches, long before the end time.
    let (state, fields, log) = run(
        &[
            "--until",
            "1",
            "--until-error",
            "friction_coefficient_band=10,packing_fraction_band=10",
        ],
        "loose",
    );
    assert!(log.contains("standard errors reached"), "{log}");
    let t = state["time"].as_f64().expect("time");
    assert!(t < 0.1, "ended at {t} s");
    assert!(fields["complete_batches"].as_u64() >= Some(2), "{fields}");
    let verdict = fields["steady_state"]["verdict"]
        .as_str()
        .expect("a verdict");
    assert!(
        ["unknown", "steady", "drifting"].contains(&verdict),
        "{verdict}"
    );
    // A target out of reach: --until ends the run.
    let (state, _, log) = run(
        &[
            "--until",
            "0.03",
            "--until-error",
            "friction_coefficient_band=1e-12",
        ],
        "tight",
    );
    assert!(!log.contains("standard errors reached"), "{log}");
    assert!(state["time"].as_f64() >= Some(0.03), "{state}");
    // Bad targets are refused with the name, the value and what is allowed.
    for (value, needle) in [
        ("mu_band=0.005", "unknown average \"mu_band\""),
        ("theta_x_band=0", "theta_x_band = 0"),
        ("theta_x_band=-1", "theta_x_band = -1"),
    ] {
        let o = lscd(&["run", "--headless", "--until-error", value]);
        assert_eq!(o.status.code(), Some(2), "{value}");
        let err = stderr(&o);
        assert!(
            err.contains(&format!("--until-error = {value}")) && err.contains(needle),
            "{err}"
        );
        assert!(err.contains("friction_coefficient_band"), "{err}");
    }
}
