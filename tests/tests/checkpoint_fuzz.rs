//! The checkpoint loader under fuzzing: real checkpoints (a shear cell of rods with
//! running averages, and a box of spheres) with one of their JSON values (anywhere in the tree)
//! replaced by an extreme one — zero, negative, huge, `null`, the integer limits, strings, arrays cut short or
//! emptied — are resumed headless, with and without `--accept-edited`. Every resume either runs
//! (exit 0), is refused naming what is wrong (exit 2), or is stopped by the stability guard
//! (exit 1); none panics or aborts, none allocates beyond 1 GiB of address space, and without
//! `--accept-edited` none resumes at all. Before,
//! averages cut short panicked at resume and rates of 1e-30 Hz panicked the simulation thread.
//!
//! The mutations come from a seeded generator (`LSC_FUZZ_SEED`, default 0; `LSC_FUZZ_CASES`,
//! default 600 resumes, about 5 s), so a failure names the mutation and replays exactly.

use lsc_engine::scene::Rng;
use lsc_tests::{lscd, lscd_within_memory, scratch, stderr, write_file};
use serde_json::Value;

fn env_or(key: &str, default: u64) -> u64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Paths (object keys and array indices) of every value in `v`, containers included.
fn paths(v: &Value, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(prefix.clone());
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                prefix.push(k.clone());
                paths(child, prefix, out);
                prefix.pop();
            }
        }
        // Long arrays (positions of every sphere) are sampled: their first and last few items.
        Value::Array(a) => {
            let n = a.len();
            for i in (0..n.min(3)).chain(n.saturating_sub(2).max(3)..n) {
                prefix.push(i.to_string());
                paths(&a[i], prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[String]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match v {
        Value::Object(m) => m.get_mut(k).expect("path of the value"),
        Value::Array(a) => &mut a[k.parse::<usize>().expect("index")],
        _ => unreachable!("paths only go through containers"),
    })
}

/// A replacement for a value: an extreme of its kind or of another kind.
fn extreme(rng: &mut Rng, old: &Value) -> Value {
    let pick = |rng: &mut Rng, n: usize| (rng.next_u64() % n as u64) as usize;
    let numbers = [
        serde_json::json!(0),
        serde_json::json!(-1),
        serde_json::json!(1),
        serde_json::json!(1e-30),
        serde_json::json!(5e-324),
        serde_json::json!(1e300),
        serde_json::json!(-1e300),
        serde_json::json!(u64::MAX),
        serde_json::json!(i64::MIN),
        serde_json::json!(u32::MAX),
        serde_json::json!(2.5),
    ];
    match (old, pick(rng, 4)) {
        (Value::Array(a), 0) if !a.is_empty() => {
            // Cut short (the averages' arrays once panicked the resume).
            let keep = pick(rng, a.len());
            Value::Array(a[..keep].to_vec())
        }
        (Value::Array(a), 1) => {
            let mut longer = a.clone();
            longer.extend(a.iter().take(3).cloned());
            Value::Array(longer)
        }
        (Value::String(s), 0) => Value::String(s.chars().rev().collect()),
        (_, 2) => [
            Value::Null,
            Value::Bool(true),
            Value::String("x".into()),
            Value::Array(vec![]),
        ][pick(rng, 4)]
        .clone(),
        _ => numbers[pick(rng, numbers.len())].clone(),
    }
}

/// A checkpoint of `scene` written at the end of a short headless run.
fn seed_checkpoint(dir: &std::path::Path, tag: &str, scene: &str, until: &str) -> Value {
    let scene = write_file(dir, &format!("{tag}.toml"), scene);
    let ck = dir.join(format!("{tag}.checkpoint.json"));
    let o = lscd(&[
        "run",
        "--headless",
        "--scene",
        &scene,
        "--until",
        until,
        "--average-from",
        "0",
        "--checkpoint",
        ck.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(&ck).expect("checkpoint")).expect("JSON")
}

#[test]
fn mutated_checkpoints_are_resumed_or_refused_never_a_panic() {
    let dir = scratch("checkpoint-fuzz");
    let demo = String::from_utf8(lscd(&["run", "--dump-scene"]).stdout).unwrap();
    let cell = demo.replace("count = 600", "count = 30");
    let spheres = std::fs::read_to_string("../daemon/scenes/example.toml")
        .unwrap()
        .replace("count = 1200", "count = 60");
    let seeds = [
        seed_checkpoint(&dir, "cell", &cell, "0.02"),
        seed_checkpoint(&dir, "spheres", &spheres, "0.01"),
    ];
    let seed_paths: Vec<Vec<Vec<String>>> = seeds
        .iter()
        .map(|s| {
            let mut out = Vec::new();
            paths(s, &mut Vec::new(), &mut out);
            out.retain(|p| !p.is_empty());
            out
        })
        .collect();
    let mut rng = Rng::new(env_or("LSC_FUZZ_SEED", 0));
    let cases = env_or("LSC_FUZZ_CASES", 600);
    let mut outcomes = [0usize; 3];
    for case in 0..cases {
        let k = (case % 2) as usize;
        let mut v = seeds[k].clone();
        let path = &seed_paths[k][(rng.next_u64() % seed_paths[k].len() as u64) as usize];
        let target = at(&mut v, path);
        let new = extreme(&mut rng, target);
        // 0 for 0.0 is the same number: not an edit of the content.
        let edited = *target != new && !(new.is_number() && new.as_f64() == target.as_f64());
        let changed = [format!("{} = {}", path.join("."), new)];
        *target = new;
        let path = write_file(&dir, &format!("case{case}.json"), &v.to_string());
        let until = v["snapshot"]["time"].as_f64().unwrap_or(0.0) + 0.002;
        let until = format!("{until}");
        let mut args = vec!["run", "--headless", "--resume", &path, "--until", &until];
        if case % 3 != 0 {
            args.push("--accept-edited");
        }
        let o = lscd_within_memory(&dir, 1 << 30, &args);
        let err = stderr(&o);
        let code = o.status.code();
        assert!(
            matches!(code, Some(0..=2)) && !err.contains("panicked"),
            "case {case} ({}): exit {code:?}\n{}",
            changed.join(", "),
            err.lines().rev().take(12).collect::<Vec<_>>().join("\n")
        );
        outcomes[code.unwrap_or(1) as usize] += 1;
        // Without --accept-edited an edited checkpoint never resumes: it would silently be
        // another run.
        if case % 3 == 0 && edited {
            assert_eq!(
                code,
                Some(2),
                "case {case} ({}) resumed unnoticed",
                changed.join(", ")
            );
        }
        if code == Some(2) {
            assert!(
                err.contains("lscd: error: ") && err.contains(": allowed")
                    || err.contains("--resume"),
                "case {case} ({}): a refusal that names neither the checkpoint nor what is \
                 allowed:\n{err}",
                changed.join(", ")
            );
        }
    }
    eprintln!(
        "checkpoint cases: {} resumed, {} stopped by the guard, {} refused",
        outcomes[0], outcomes[1], outcomes[2]
    );
    assert!(outcomes[2] > 0, "no mutation was refused");
}

/// Write checkpoint `v` (a JSON value of one) as lscd would, its checksum and scene digest
/// computed again: an edit made consistently, which only the loader's own checks can catch.
fn rehashed(dir: &std::path::Path, name: &str, v: &Value) -> String {
    let mut c: lsc_daemon::service::Checkpoint =
        serde_json::from_value(v.clone()).expect("a checkpoint");
    c.scene_digest = lsc_daemon::service::checkpoint::scene_digest(&c.scene_toml);
    let path = dir.join(name);
    c.write(&path, 0o600).expect("write the checkpoint");
    path.to_string_lossy().into_owned()
}

#[test]
fn inconsistent_checkpoints_rehashed_are_refused_naming_the_field() {
    let dir = scratch("checkpoint-consistency");
    let demo = String::from_utf8(lscd(&["run", "--dump-scene"]).stdout).unwrap();
    let cell = demo.replace("count = 600", "count = 30");
    let seed = seed_checkpoint(&dir, "cell", &cell, "0.02");
    let until = "0.021".to_string();
    let resume = |path: &str| {
        let o = lscd_within_memory(
            &dir,
            1 << 30,
            &["run", "--headless", "--resume", path, "--until", &until],
        );
        (o.status.code(), stderr(&o))
    };
    // Crafted but consistent: resumes.
    let intact = rehashed(&dir, "intact.json", &seed);
    let (code, err) = resume(&intact);
    assert_eq!(code, Some(0), "the intact checkpoint rewritten: {err}");
    type Edit = fn(&mut Value);
    let cases: [(&str, Edit, &str); 4] = [
        (
            "a body moved without its subspheres",
            |v| {
                let x = v["snapshot"]["body_position"][0][0].as_f64().unwrap_or(0.0);
                v["snapshot"]["body_position"][0][0] = serde_json::json!(x + 1e-3);
            },
            "disagree with its subsphere",
        ),
        (
            "a body at 1e4 m/s",
            |v| v["snapshot"]["body_velocity"][3] = serde_json::json!([1e4, 0.0, 0.0]),
            "snapshot.body_velocity[3] = [10000.0, 0.0, 0.0] m/s: allowed at most",
        ),
        (
            "a body spinning at 1e9 rad/s",
            |v| v["snapshot"]["body_angular_momentum"][2] = serde_json::json!([0.0, 1e3, 0.0]),
            "snapshot.body_angular_momentum[2]",
        ),
        (
            "a recording outside the checkpoint's directory",
            |v| v["recording"] = serde_json::json!("../../../../elsewhere/evil.mcap"),
            "recording = \"../../../../elsewhere/evil.mcap\": allowed a file in the checkpoint's directory",
        ),
    ];
    for (what, edit, expected) in cases {
        let mut v = seed.clone();
        edit(&mut v);
        let path = rehashed(&dir, "edited.json", &v);
        let (code, err) = resume(&path);
        assert_eq!(code, Some(2), "{what}: {err}");
        assert!(
            err.contains(expected),
            "{what}: expected «{expected}» in\n{err}"
        );
    }
    assert!(
        !dir.join("../../../../elsewhere").exists(),
        "nothing written outside"
    );
}
