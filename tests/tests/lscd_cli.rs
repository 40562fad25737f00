//! End-to-end tests of the `lscd` command line: headless runs, final state, verification output
//! and the handling of bad input (exit status 2, a message naming field, value and range).

use lsc_tests::{lscd, lscd_within_memory, scratch, stderr, write_file};

const SPHERES: &str = r#"
name = "pair"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
[time]
until = 0.002
[[sphere]]
diameter = 0.01
position = [0.03, 0.05, 0.05]
velocity = [0.1, 0.0, 0.0]
[[sphere]]
diameter = 0.01
position = [0.0415, 0.05, 0.05]
"#;

#[test]
fn headless_run_writes_the_final_state_and_reports_progress() {
    let dir = scratch("run");
    let out = dir.join("final.json");
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        "../daemon/scenes/example.toml",
        "--until",
        "0.004",
        "--final-state",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    for needle in [
        "Hertz contact time",
        "Rayleigh time",
        "safety factor",
        "stage: tangential law",
        "done: t =",
    ] {
        assert!(err.contains(needle), "missing {needle:?} in\n{err}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    assert_eq!(v["particles"].as_array().unwrap().len(), 1200);
    let dt = v["dt"].as_f64().unwrap();
    let steps = v["steps"].as_u64().unwrap();
    assert!((v["time"].as_f64().unwrap() - steps as f64 * dt).abs() < 1e-12);
    assert!(v["time"].as_f64().unwrap() >= 0.004 - 1e-12);
    assert!(v["wall_seconds"].as_f64().unwrap() > 0.0);
    let p0 = &v["particles"][0];
    for key in [
        "id",
        "position",
        "velocity",
        "angular_velocity",
        "orientation",
    ] {
        assert!(p0.get(key).is_some(), "particle lacks {key}");
    }
}

#[test]
fn default_scene_can_be_dumped_and_read_back() {
    let o = lscd(&["run", "--dump-scene"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(lsc_shared_parse(&text), "{text}");
}

fn lsc_shared_parse(text: &str) -> bool {
    // The dumped scene must itself be a valid scene file.
    let dir = scratch("dump");
    let p = write_file(&dir, "dumped.toml", text);
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &p,
        "--until",
        "0",
        "--threads",
        "1",
    ]);
    o.status.success()
}

/// Each bad scene is rejected with exit status 2 and a message containing every needle.
#[test]
fn bad_scenes_are_rejected_with_field_value_and_range() {
    let dir = scratch("bad");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "malformed",
            "[domain\nmin = [0,0,0]".into(),
            vec!["scene", "line"],
        ),
        (
            "unknown key",
            SPHERES.replace("until = 0.002", "until = 0.002\nspeed = 3"),
            vec!["unknown field", "speed"],
        ),
        (
            "poisson",
            format!("{SPHERES}\n[material]\npoisson_ratio = 0.7\n"),
            vec!["material.poisson_ratio = 0.7", "(-1, 0.5)"],
        ),
        (
            "modulus",
            format!("{SPHERES}\n[material]\nyoungs_modulus = -5\n"),
            vec!["material.youngs_modulus = -5", "1 to 1e13 Pa"],
        ),
        (
            "diameter",
            SPHERES.replacen("diameter = 0.01", "diameter = 0", 1),
            vec!["sphere[0].diameter = 0", "1e-7 to 1e3 m"],
        ),
        (
            "overlap",
            SPHERES.replace("0.0415", "0.037"),
            vec![
                "sphere[0].position",
                "overlaps sphere[1]",
                "guard.max_overlap_fraction",
            ],
        ),
        (
            "unstable dt",
            SPHERES.replace("until = 0.002", "until = 0.002\ndt = 1e-3"),
            vec!["time.dt = 1e-3", "stability limit", "--force-dt"],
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
    let o = lscd(&["run", "--headless", "--scene", "/nonexistent/scene.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--scene = /nonexistent/scene.toml"));
    for (args, needle) in [
        (&["bench", "--settle", "-1"][..], "--settle = -1"),
        (&["bench", "--particles", "0"][..], "--particles = 0"),
        (&["bench", "--preset", "nope"][..], "--preset = nope"),
        (
            &[
                "verify",
                "time-step-policy",
                "--averaging",
                "1",
                "--batch-duration",
                "0.8",
            ][..],
            "--batch-duration = 0.8",
        ),
    ] {
        let o = lscd(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    let o = lscd(&["run", "--headless", "--until", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--until = -1"));
}

#[test]
fn forced_unstable_dt_is_caught_by_the_guard_and_writes_no_nan() {
    let dir = scratch("force");
    let p = write_file(
        &dir,
        "fast.toml",
        &SPHERES.replace("until = 0.002", "until = 0.05\ndt = 2e-3"),
    );
    let out = dir.join("final.json");
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &p,
        "--force-dt",
        "--final-state",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("stability guard"), "{err}");
    let text = std::fs::read_to_string(out).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["stopped_by_guard"].is_object(), "{text}");
}

#[test]
fn verify_json_lists_every_case_with_its_fields() {
    let o = lscd(&["verify", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cases = v.as_array().unwrap();
    assert!(cases.len() >= 20);
    for c in cases {
        for key in [
            "name",
            "quantity",
            "expected",
            "measured",
            "rel_error",
            "tolerance",
            "passed",
        ] {
            assert!(c.get(key).is_some(), "case lacks {key}: {c}");
        }
        assert_eq!(c["passed"], true, "{c}");
    }
}

#[test]
fn a_sphere_that_leaves_the_domain_halts_the_run() {
    // No floor: the sphere falls out of the bottom of the box within 0.2 s.
    let dir = scratch("left-domain");
    let scene = write_file(
        &dir,
        "fall.toml",
        r#"
name = "fall"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
gravity = [0.0, 0.0, -9.81]
[time]
until = 0.5
[[sphere]]
diameter = 0.01
position = [0.05, 0.05, 0.05]
"#,
    );
    let o = lscd(&["run", "--headless", "--scene", &scene]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("sphere 0 left the domain along z"), "{err}");
}

#[test]
fn a_headless_run_is_never_left_paused() {
    // `--paused` needs the control service to be resumed: refused with --headless (exit 2).
    let o = lscd(&["run", "--headless", "--paused", "--preset", "demo"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--paused"), "{}", stderr(&o));
    // A checkpoint taken while paused, resumed headless, runs to its end.
    let dir = scratch("headless-paused");
    let scene = write_file(&dir, "pair.toml", SPHERES);
    let ck = dir.join("ck.json");
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &scene,
        "--until",
        "0.001",
        "--checkpoint",
        ck.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    v["paused"] = serde_json::Value::Bool(true);
    // Sealed again with a matching checksum, as a daemon paused at the checkpoint writes it.
    let paused: lsc_daemon::service::Checkpoint = serde_json::from_value(v).unwrap();
    paused.write(&ck, 0o600).unwrap();
    let o = lscd(&[
        "run",
        "--headless",
        "--resume",
        ck.to_str().unwrap(),
        "--until",
        "0.002",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("continues at once"), "{err}");
    assert!(err.contains("done: t = 0.002"), "{err}");
}

#[test]
fn zero_tiny_and_endless_time_steps_are_refused_naming_time_dt() {
    let dir = scratch("tiny-dt");
    let cases = [
        // A user step of 1e-300 s: never-ending.
        (
            "[time]\nuntil = 0.002\n",
            "[time]\nuntil = 0.002\ndt = 1e-300\n",
            "at least 1e-12 s",
        ),
        // Every material constant in range, but spheres so small and stiff that the damped
        // contact's stability limit sets an automatic step below the shortest: the keys that
        // set it are named.
        (
            "[time]\n",
            "[material]\nyoungs_modulus = 1e13\ndensity = 0.1\n[time]\n",
            "the stability limit",
        ),
        // Too many steps for the run's length.
        ("until = 0.002", "until = 1e6", "at most 1e9 steps"),
    ];
    for (k, (from, to, needle)) in cases.into_iter().enumerate() {
        let mut text = SPHERES.replacen(from, to, 1);
        if k == 1 {
            text = text.replace("diameter = 0.01", "diameter = 1e-7");
            text = text.replace("0.0415, 0.05, 0.05", "0.05, 0.05, 0.05");
        }
        let scene = write_file(&dir, &format!("s{k}.toml"), &text);
        let o = lscd(&["run", "--headless", "--scene", &scene]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert!(
            err.contains("time.dt") && err.contains(needle),
            "case {k}: {err}"
        );
        if k == 1 {
            assert!(
                err.contains("set by normal_damping, youngs_modulus, density"),
                "{err}"
            );
        }
    }
}

/// Scene values that had no range (gravity, speeds, spins, material constants, sizes, times):
/// each far-out value is refused before the run, naming its key, the value and the range,
/// rather than ending in a guard trip or a time step blamed on other keys.
#[test]
fn far_out_scene_values_are_refused_naming_their_key() {
    let dir = scratch("scene-ranges");
    let plane = "[[plane]]\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nvelocity = [1e9, 0.0, 0.0]\n";
    let generate = "[[generate]]\ncount = 2\ndiameter = 0.01\nregion_min = [0.0, 0.0, 0.0]\n\
                    region_max = [0.1, 0.1, 0.03]\nvelocity = [0.0, 0.0, -1e300]\n";
    let rod = "[[body]]\nequivalent_diameter = 0.01\nposition = [0.07, 0.05, 0.05]\n\
               angular_velocity = [0.0, 1e7, 0.0]\n\
               [body.shape]\naspect_ratio = 3.0\nlayout = \"overlapping\"\nsubspheres = 5\n";
    let with = |from: &str, to: &str| SPHERES.replacen(from, to, 1);
    let cases: Vec<(String, &str, &str)> = vec![
        (
            with("[time]", "gravity = [0.0, 0.0, -1e300]\n[time]"),
            "domain.gravity = [0, 0, -1e300]",
            "an acceleration of at most 1e4 m/s²",
        ),
        (
            with(
                "velocity = [0.1, 0.0, 0.0]",
                "velocity = [0.1, 0.0, 0.0]\nangular_velocity = [1e300, 0.0, 0.0]",
            ),
            "sphere[0].angular_velocity = [1e300, 0, 0]",
            "surface speed",
        ),
        (
            with("velocity = [0.1, 0.0, 0.0]", "velocity = [1e9, 0.0, 0.0]"),
            "sphere[0].velocity = [1e9, 0, 0]",
            "a velocity of at most 1e3 m/s",
        ),
        (
            format!("{SPHERES}{generate}"),
            "generate[0].velocity",
            "m/s",
        ),
        (format!("{SPHERES}{plane}"), "plane[0].velocity", "m/s"),
        (
            format!("{SPHERES}{rod}"),
            "body[0].angular_velocity",
            "rad/s",
        ),
        (
            with("[time]", "[material]\nyoungs_modulus = 1e300\n[time]"),
            "material.youngs_modulus = 1e300",
            "1 to 1e13 Pa",
        ),
        (
            with("[time]", "[material]\nyoungs_modulus = 1e-300\n[time]"),
            "material.youngs_modulus = 1e-300",
            "1 to 1e13 Pa",
        ),
        (
            with("[time]", "[material]\ndensity = 1e300\n[time]"),
            "material.density = 1e300",
            "kg/m³",
        ),
        (
            with("[time]", "[material]\nnormal_damping = 1e12\n[time]"),
            "material.normal_damping = 1e12",
            "0 to 1 s",
        ),
        (
            with("until = 0.002", "until = 0.002\nimpact_speed = 1e300"),
            "time.impact_speed = 1e300",
            "m/s",
        ),
        (
            with("until = 0.002", "until = 1e300"),
            "time.until = 1e300",
            "0 to 1e6 s",
        ),
        (
            SPHERES.replacen(
                "diameter = 0.01\nposition = [0.0415",
                "diameter = 1e300\nposition = [0.0415",
                1,
            ),
            "sphere[1].diameter = 1e300",
            "1e-7 to 1e3 m",
        ),
    ];
    for (k, (text, key, range)) in cases.iter().enumerate() {
        let scene = write_file(&dir, &format!("s{k}.toml"), text);
        let o = lscd(&["run", "--headless", "--scene", &scene]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(err.contains(key) && err.contains(range), "{key}: {err}");
    }
}

/// Interval flags of `lscd run` out of their range (far too short for the time step, or far
/// too long to mean anything) are refused, naming the flag, the value in a short form and the
/// range: they once gave one batch and null errors, or echoed 300 digits.
#[test]
fn interval_flags_out_of_range_are_refused_with_short_numbers() {
    let dir = scratch("interval-flags");
    let d = dir.to_string_lossy().into_owned();
    let fields = format!("{d}/f.json");
    let vtk = format!("{d}/vtk");
    let base = ["run", "--headless", "--preset", "demo"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--batch-duration", "1e-300"],
            "--batch-duration = 1e-300 s: allowed 1.",
        ),
        (
            vec!["--batch-duration", "5e-324"],
            "--batch-duration = 5e-324 s",
        ),
        (
            vec!["--batch-duration", "1e300"],
            "--batch-duration = 1e300 s",
        ),
        (
            vec!["--batch-duration", "1e-9"],
            "(one sample: --sample-every 200 steps",
        ),
        (
            vec!["--checkpoint-every", "1e-300"],
            "--checkpoint-every = 1e-300 s: allowed 0 (off)",
        ),
        (
            vec!["--checkpoint-every", "1e300"],
            "--checkpoint-every = 1e300 s",
        ),
        (vec!["--until", "1e300"], "--until = 1e300"),
        (
            vec!["--until", "1e-300"],
            "time.until = 1e-300 s: allowed 0, or a run longer than one time step",
        ),
        (
            vec!["--sample-every", "1000000000"],
            "--sample-every = 1000000000: 1000000000 steps of dt",
        ),
        (vec!["--average-from", "1e300"], "--average-from"),
        (
            vec!["--fields-out", &fields, "--average-from", "20"],
            "--average-from = 20 s: allowed 0 to the end time (5e-3 s",
        ),
        (
            vec!["--sample-every", "18446744073709551615"],
            "--sample-every = 18446744073709551615",
        ),
        (
            vec!["--vtk-every", "1e-300", &vtk],
            "--vtk-every SECONDS = 1e-300 s: allowed one time step",
        ),
    ];
    for (extra, needle) in cases {
        let mut args = base.to_vec();
        if !extra.contains(&"--until") {
            args.extend(["--until", "0.005"]);
        }
        args.extend(&extra);
        let o = lscd(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(
            err.contains(needle),
            "{extra:?}: missing {needle:?} in {err}"
        );
        assert!(!err.contains("0000000000"), "{extra:?}: {err}");
    }
}

/// Scene files whose few lines imply gigabytes: each either runs or is refused
/// (exit 2, naming the field and the estimate) within 1 GiB of address space. Before, the 1 m box
/// used 3.9 GB (a 1024³ neighbour grid), the 100 m box and ±1e308 aborted, `count = 1e12` tried
/// 24 TB, 70 000 materials 196 GB and a scene with only a domain took 389 MB to refuse.
#[test]
fn small_scene_files_never_allocate_gigabytes() {
    let dir = scratch("memory-bound");
    let one_sphere = |lo: &str, hi: &str, extra: &str| {
        format!(
            "name = \"m\"\n[domain]\nmin = [{lo}, {lo}, {lo}]\nmax = [{hi}, {hi}, {hi}]\n\
             [time]\nuntil = 0.0005\n[[sphere]]\ndiameter = 0.001\nposition = [0.5, 0.5, 0.5]\n{extra}"
        )
    };
    let materials: String = (0..70_000).map(|i| format!("m{i} = {{}}\n")).collect();
    let rod = "[[body]]\nequivalent_diameter = 0.01\nposition = [5.0, 0.5, 0.5]\n\
               [body.shape]\naspect_ratio = 3.0\nlayout = \"overlapping\"\nsubspheres = 5\n";
    let generate = "[[generate]]\ncount = 1000000000000\ndiameter = 0.001\n\
                    region_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n";
    let demo = String::from_utf8(lscd(&["run", "--dump-scene"]).stdout).unwrap();
    // (scene, expected exit status, what the message must name)
    let cases: Vec<(String, i32, &str)> = vec![
        (one_sphere("0.0", "1.0", ""), 0, ""),
        (one_sphere("0.0", "100.0", ""), 0, ""),
        (one_sphere("-1e308", "1e308", ""), 2, "domain.max"),
        (one_sphere("0.0", "1.0", generate), 2, "GiB"),
        (
            one_sphere("0.0", "1.0", &format!("[materials]\n{materials}")),
            2,
            "at most 1023 named materials",
        ),
        (one_sphere("0.0", "1.0", rod), 2, "body[0].position"),
        (
            one_sphere("0.0", "1.0", "").replace("diameter = 0.001", "diameter = 5e-324"),
            2,
            "sphere[0].diameter = 5e-324: allowed 1e-7 to 1e3 m",
        ),
        (
            "name = \"m\"\n[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n".to_string(),
            2,
            "no mobile sphere",
        ),
        (
            demo.replace("width = 0.1197", "width = 1e12"),
            2,
            "cell.width = 1e12: allowed 1e-7 to 1e3 m",
        ),
        (
            demo.replace(
                "wall_sphere_diameter = 0.00855",
                "wall_sphere_diameter = 1e-6",
            ),
            2,
            "GiB",
        ),
    ];
    for (k, (scene, status, needle)) in cases.iter().enumerate() {
        let path = write_file(&dir, &format!("s{k}.toml"), scene);
        let o = lscd_within_memory(&dir, 1 << 30, &["run", "--headless", "--scene", &path]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(*status), "case {k}: {err}");
        assert!(err.contains(needle), "case {k}: {needle:?} not in {err}");
    }
    // The bound is a default that a flag raises: the estimate, not the limit, is the scene's.
    let path = write_file(&dir, "big.toml", &one_sphere("0.0", "1.0", generate));
    let o = lscd(&["run", "--headless", "--scene", &path, "--max-memory", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--max-memory"), "{}", stderr(&o));
}

/// Error messages echo what they were given in short: `friction = 1e300` was
/// echoed as 301 digits, `--until 1e300` too, and a long `--name` whole.
#[test]
fn huge_values_and_names_are_echoed_short() {
    let dir = scratch("echo-short");
    let scene = write_file(
        &dir,
        "s.toml",
        &SPHERES.replacen("[time]", "[material]\nfriction = 1e300\n[time]", 1),
    );
    let o = lscd(&["run", "--headless", "--scene", &scene]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("material.friction = 1e300: allowed"), "{err}");
    let scene = write_file(&dir, "t.toml", SPHERES);
    let o = lscd(&["run", "--headless", "--scene", &scene, "--until", "1e300"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--until = 1e300: allowed 0 to 1e6 seconds"),
        "{err}"
    );
    // (an argument is at most 128 kB on Linux)
    let name = "x".repeat(100_000);
    let o = lscd(&["run", "--headless", "--scene", &scene, "--name", &name]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.len() < 1000 && err.contains("(100000 bytes)"),
        "{}",
        err.len()
    );
}

#[test]
fn a_record_interval_beyond_the_rate_limits_is_refused() {
    // 1e30 s between recorded fields is a rate of 1e-30 Hz: below the lowest rate (1e-3 Hz).
    for (every, shown) in [("1e30", "1e30"), ("0.001", "0.001")] {
        let o = lscd(&[
            "run",
            "--headless",
            "--preset",
            "demo",
            "--until",
            "0.001",
            "--record-fields-every",
            every,
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!(
                "--record-fields-every = {shown}: allowed 0.01 to 1000 s"
            )),
            "{err}"
        );
    }
}

/// A stream that cannot be written (here `/dev/full`, a disk that is always full) costs its
/// lines, never the run or the command: no panic (exit status 101). The run ends as usual with
/// its log lost; a command whose output is lost fails (exit 1) and says so on stderr.
#[test]
fn an_unwritable_stdout_or_stderr_is_no_panic() {
    let dir = scratch("full-streams");
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let out = dir.join("final.json");
    let run = std::process::Command::new(lsc_tests::binary("lscd"))
        .args([
            "run",
            "--headless",
            "--preset",
            "demo",
            "--until",
            "0.004",
            "--name",
            &lsc_tests::unique_name("full"),
            "--final-state",
            out.to_str().unwrap(),
        ])
        .stdout(full())
        .stderr(full())
        .status()
        .unwrap();
    assert_eq!(run.code(), Some(0), "lscd run with its log on a full disk");
    assert!(out.exists());
    for (program, args) in [
        ("lscd", &["presets"][..]),
        ("lscd", &["run", "--preset", "demo", "--dump-scene"][..]),
        ("lsc", &["list", "--json"][..]),
    ] {
        let o = std::process::Command::new(lsc_tests::binary(program))
            .args(args)
            .stdout(full())
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(1),
            "{program} {args:?}: {}",
            stderr(&o)
        );
        assert!(
            stderr(&o).contains("cannot write standard output: No space left on device"),
            "{program} {args:?}: {}",
            stderr(&o)
        );
    }
}
