//! End-to-end tests of `lscd sweep`: runs K at a time into one directory, an interrupted sweep
//! carried on from its checkpoints, runs that die with a killed sweep, a killed run resumed, bad
//! run arguments refused up front, a full disk, and a job array on a real one-node Slurm cluster
//! (`tests/slurm/cluster.sh`).
//!
//! Where the machine cannot hold a test (tests/build.rs decides when it is built) the test is
//! ignored with the reason, never passed unrun: the Slurm test needs Slurm, munge and root
//! (`has_slurm`), the full-disk test root to mount a small tmpfs (`is_root`). Where they are
//! present, a cluster that does not start or a mount that fails is a failure.

use lsc_tests::{SmallDisk, binary, children_of, lscd, process_alive, scratch, stderr};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The scene of `preset` renamed `name` (daemon names must be unique to this test process:
/// daemons share /dev/shm with other tests), written into `dir`.
fn scene_file(dir: &Path, preset: &str, name: &str) -> String {
    let o = lscd(&["run", "--preset", preset, "--dump-scene"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The first line that names the scene (a preset may be an alias of another name).
    let text: String = String::from_utf8_lossy(&o.stdout)
        .lines()
        .scan(false, |renamed, line| {
            let out = if !*renamed && line.starts_with("name = ") {
                *renamed = true;
                format!("name = \"{name}\"")
            } else {
                line.to_string()
            };
            Some(out + "\n")
        })
        .collect();
    assert!(text.contains(&format!("name = \"{name}\"")), "{text}");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| {
        panic!("{}: {e}", path.display());
    }))
    .unwrap()
}

#[test]
fn a_sweep_runs_its_runs_resumes_when_interrupted_and_never_reruns_a_done_one() {
    let dir = scratch("sweep");
    let out = dir.join("out");
    let tag = std::process::id();
    let a = scene_file(&dir, "demo", &format!("s{tag}-a"));
    let b = scene_file(&dir, "study-ar1-overlap", &format!("s{tag}-b"));
    let out_s = out.to_str().unwrap();
    // Start the sweep and stop it (SIGTERM) once the first run has written a checkpoint.
    let mut sweep = Command::new(binary("lscd"))
        .args([
            "sweep",
            &a,
            &b,
            "--out",
            out_s,
            "--jobs",
            "1",
            "--threads",
            "1",
        ])
        .args(["--checkpoint-every", "0.01", "--progress-every", "1"])
        .args(["--", "--until", "0.06"])
        .stderr(std::fs::File::create(dir.join("first.log")).unwrap())
        .spawn()
        .unwrap();
    let first = out.join(format!("s{tag}-a"));
    let deadline = Instant::now() + Duration::from_secs(120);
    while !first.join("checkpoint.json").exists() {
        assert!(Instant::now() < deadline, "no checkpoint within 120 s");
        std::thread::sleep(Duration::from_millis(50));
    }
    let pid = sweep.id().to_string();
    Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    let status = sweep.wait().unwrap();
    let log = std::fs::read_to_string(dir.join("first.log")).unwrap();
    assert_eq!(status.code(), Some(1), "{log}");
    assert!(log.contains("interrupted"), "{log}");
    let listed = lscd(&["sweep", "--out", out_s, "--status"]);
    let table = String::from_utf8_lossy(&listed.stdout).into_owned();
    assert!(table.contains("interrupted at t ="), "{table}");
    assert!(table.contains("not started"), "{table}");

    // Carry on: the first run resumes from its checkpoint (a second recording segment), the
    // second starts; both end with their results.
    let o = lscd(&["sweep", "--out", out_s, "--jobs", "2", "--threads", "1"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("resuming from t ="), "{err}");
    assert!(err.contains("2 done, 0 failed"), "{err}");
    for run in [format!("s{tag}-a"), format!("s{tag}-b")] {
        let files = out.join(&run);
        let fin = json(&files.join("final.json"));
        assert_eq!(fin["complete"], true, "{run}");
        assert!(fin["time"].as_f64().unwrap() >= 0.06 - 1e-9, "{run}");
        let fields = json(&files.join("fields.json"));
        assert_eq!(fields["format_version"], 2);
        assert_eq!(fields["run"]["scene"], run.as_str());
        assert!(files.join("recording.mcap").exists(), "{run}");
    }
    assert!(
        first.join("recording.2.mcap").exists(),
        "the resumed segment"
    );
    // The resumed run ends where an uninterrupted one would: whole steps to the same end.
    let fin = json(&first.join("final.json"));
    let steps = fin["steps"].as_u64().unwrap();
    let dt = fin["dt"].as_f64().unwrap();
    assert_eq!(steps, lsc_engine::physics::end_step(0.06, 0.0, dt));

    // Again: nothing is rerun, nothing overwritten.
    let before = std::fs::metadata(first.join("fields.json"))
        .unwrap()
        .modified()
        .unwrap();
    let o = lscd(&["sweep", &a, &b, "--out", out_s, "--", "--until", "0.06"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("done before, kept").count(), 2, "{err}");
    let after = std::fs::metadata(first.join("fields.json"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after);

    // The report reads the sweep directory: figures and findings of both runs.
    let report = dir.join("report");
    let o = lscd(&["report", out_s, "--out", report.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in [
        "findings.md",
        "findings.json",
        "fig4_packing.svg",
        "fig6b_mu.svg",
    ] {
        assert!(report.join(file).exists(), "{file} missing");
    }
    let findings = json(&report.join("findings.json"));
    assert_eq!(
        findings["runs"].as_array().map(Vec::len),
        Some(2),
        "{findings}"
    );
    // A fields file of another format version is refused, naming it.
    let old = dir.join("old-fields.json");
    let text = std::fs::read_to_string(first.join("fields.json"))
        .unwrap()
        .replacen("\"format_version\": 2", "\"format_version\": 1", 1);
    std::fs::write(&old, text).unwrap();
    let o = lscd(&[
        "report",
        old.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("format_version"), "{}", stderr(&o));

    // Another sweep into the same directory is refused.
    let o = lscd(&["sweep", &a, "--out", out_s]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("holds another sweep"), "{}", stderr(&o));
}

#[test]
fn bad_sweep_input_exits_2_naming_the_value() {
    let dir = scratch("sweep-bad");
    let file = dir.join("plain");
    std::fs::write(&file, "x").unwrap();
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["sweep", "--out", out_s], "sweep runs = (none)"),
        (
            vec!["sweep", "nosuch", "--out", out_s],
            "sweep run = nosuch",
        ),
        (
            vec!["sweep", "study", "--ar", "1,2", "--out", out_s],
            "--ar and --layout",
        ),
        (
            vec![
                "sweep", "study", "--ar", "0.5", "--layout", "overlap", "--out", out_s,
            ],
            "--ar = 0.5",
        ),
        (
            vec![
                "sweep", "study", "--ar", "2", "--layout", "upside", "--out", out_s,
            ],
            "--layout = upside",
        ),
        (
            vec!["sweep", "demo", "--out", file.to_str().unwrap()],
            "it is a file",
        ),
        (
            vec!["sweep", "demo", "--out", out_s, "--jobs", "0"],
            "--jobs = 0",
        ),
    ];
    for (args, needle) in cases {
        let o = lscd(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    // A task outside the sweep.
    let o = lscd(&["sweep", "demo", "--out", out_s, "--task", "3"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--task = 3: allowed 0 to 0"),
        "{}",
        stderr(&o)
    );
}

/// A one-node Slurm cluster in a directory of its own, stopped when dropped.
struct Cluster {
    dir: PathBuf,
    conf: String,
}

impl Cluster {
    fn script() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("slurm/cluster.sh")
    }

    /// Start one, or say why not.
    fn start(dir: &Path) -> Result<Self, String> {
        let available = Command::new(Self::script()).arg("available").output();
        match available {
            Ok(o) if o.status.success() => {}
            Ok(o) => return Err(String::from_utf8_lossy(&o.stderr).trim().to_string()),
            Err(e) => return Err(format!("cannot run cluster.sh: {e}")),
        }
        let uid = Command::new("id")
            .arg("-u")
            .output()
            .map_err(|e| e.to_string())?;
        if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
            return Err("the one-node cluster runs as root, and this test does not".into());
        }
        let o = Command::new(Self::script())
            .arg("start")
            .arg(dir)
            .output()
            .map_err(|e| e.to_string())?;
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        let conf = stdout
            .lines()
            .last()
            .and_then(|l| l.strip_prefix("export SLURM_CONF="))
            .map(str::to_string);
        let cluster = Self {
            dir: dir.to_path_buf(),
            conf: conf.clone().unwrap_or_default(),
        };
        if !o.status.success() || conf.is_none() {
            // Stopped by the drop.
            panic!(
                "cluster.sh start failed although Slurm is installed:\n{}\n{}",
                stdout,
                String::from_utf8_lossy(&o.stderr)
            );
        }
        Ok(cluster)
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(Self::script())
            .arg("stop")
            .arg(&self.dir)
            .output();
    }
}

#[test]
#[cfg_attr(
    not(has_slurm),
    ignore = "needs Slurm (slurmctld, slurmd, sbatch, squeue, sinfo), munged and root when built; .ci/run installs them"
)]
fn a_sweep_runs_as_a_job_array_on_a_real_slurm_cluster() {
    let dir = scratch("sweep-slurm");
    // Built where Slurm is installed: a cluster that cannot start is a failure, not a skip.
    let cluster = Cluster::start(&dir.join("cluster"))
        .unwrap_or_else(|why| panic!("the one-node Slurm cluster did not start: {why}"));
    let tag = std::process::id();
    let runs = [
        scene_file(&dir, "demo", &format!("j{tag}-a")),
        scene_file(&dir, "study-ar1-overlap", &format!("j{tag}-b")),
        scene_file(&dir, "study-ar2-touching", &format!("j{tag}-c")),
    ];
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let mut args = vec!["sweep"];
    args.extend(runs.iter().map(String::as_str));
    args.extend(["--out", out_s, "--slurm", "--cpus", "1", "--submit"]);
    args.extend(["--", "--until", "0.03"]);
    let o = Command::new(binary("lscd"))
        .args(&args)
        .env("SLURM_CONF", &cluster.conf)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{text}{}", stderr(&o));
    let script = std::fs::read_to_string(out.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-2"), "{script}");
    let job = text
        .split("submitted job array ")
        .nth(1)
        .and_then(|t| t.split(';').next())
        .map(|t| t.trim().to_string())
        .expect("a job id");
    // Every task writes its results (poll the files: a task is RUNNING before it writes).
    let deadline = Instant::now() + Duration::from_secs(600);
    loop {
        let done = (0..3)
            .filter(|&k| {
                let run = out.join(format!("j{tag}-{}", ['a', 'b', 'c'][k]));
                run.join("fields.json").exists()
                    && run.join("final.json").exists()
                    && std::fs::read_to_string(run.join("final.json"))
                        .is_ok_and(|t| t.contains("\"complete\":true"))
            })
            .count();
        if done == 3 {
            break;
        }
        if Instant::now() > deadline {
            let queue = Command::new("squeue")
                .args(["-j", &job])
                .env("SLURM_CONF", &cluster.conf)
                .output()
                .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
                .unwrap_or_default();
            let outputs: String = std::fs::read_dir(&out)
                .unwrap()
                .filter_map(|e| e.ok())
                .filter(|e| e.file_name().to_string_lossy().starts_with("slurm-"))
                .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
                .collect();
            panic!("{done} of 3 tasks done after 600 s; squeue:\n{queue}\noutputs:\n{outputs}");
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    let listed = lscd(&["sweep", "--out", out_s, "--status"]);
    let table = String::from_utf8_lossy(&listed.stdout).into_owned();
    assert_eq!(table.matches(" done (").count(), 3, "{table}");
    // Each task runs with the CPUs Slurm gave it.
    assert!(
        script.contains("--threads \"${SLURM_CPUS_PER_TASK:-1}\""),
        "{script}"
    );
    drop(cluster);
}

/// A sweep of one run `name` (the demo scene renamed) into `out`, checkpointing every 0.01 s
/// of simulated time until `until`, its stderr in `log`.
fn start_sweep(scene: &str, out: &Path, until: &str, log: &Path) -> std::process::Child {
    Command::new(binary("lscd"))
        .args(["sweep", scene, "--out", out.to_str().unwrap()])
        .args(["--threads", "1", "--checkpoint-every", "0.01"])
        .args(["--progress-every", "1", "--", "--until", until])
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .unwrap()
}

/// Wait (up to 120 s) until `path` exists.
fn wait_for_file(path: &Path) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while !path.exists() {
        assert!(
            Instant::now() < deadline,
            "{} not written within 120 s",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The one `lscd run` child of the sweep `sweep`.
fn the_run_of(sweep: u32) -> u32 {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let [child] = children_of(sweep)[..] {
            return child;
        }
        assert!(Instant::now() < deadline, "the sweep started no run");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn status_table(out: &Path) -> String {
    let listed = lscd(&["sweep", "--out", out.to_str().unwrap(), "--status"]);
    assert!(listed.status.success(), "{}", stderr(&listed));
    String::from_utf8_lossy(&listed.stdout).into_owned()
}

/// Carry the sweep in `out` on to its end (extra `args`), asserting it resumed the run.
fn carry_on(out: &Path, args: &[&str]) -> String {
    let mut all = vec!["sweep", "--out", out.to_str().unwrap(), "--threads", "1"];
    all.extend(args);
    let o = lscd(&all);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("resuming from t ="), "{err}");
    assert!(err.contains("1 done, 0 failed, 0 interrupted"), "{err}");
    err
}

fn assert_done(run: &Path, until: f64) {
    let fin = json(&run.join("final.json"));
    assert_eq!(fin["complete"], true, "{fin}");
    assert!(fin["time"].as_f64().unwrap() >= until - 1e-9, "{fin}");
    let fields = json(&run.join("fields.json"));
    assert_eq!(fields["format_version"], 2);
    assert!(!run.join("failed.json").exists());
}

#[test]
fn killing_the_sweep_kills_its_run_and_a_rerun_completes_it() {
    let dir = scratch("sweep-kill9");
    let out = dir.join("out");
    let name = format!("k{}", std::process::id());
    let scene = scene_file(&dir, "demo", &name);
    let mut sweep = start_sweep(&scene, &out, "0.15", &dir.join("first.log"));
    let run = out.join(&name);
    wait_for_file(&run.join("checkpoint.json"));
    let child = the_run_of(sweep.id());
    sweep.kill().unwrap(); // SIGKILL: the sweep has no chance to stop its run itself
    sweep.wait().unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    while process_alive(child) {
        assert!(
            Instant::now() < deadline,
            "the run (pid {child}) outlived its killed sweep by 5 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let table = status_table(&out);
    assert!(table.contains("interrupted at t ="), "{table}");
    // The rerun finds the name free and the run interrupted, not failed: it resumes it.
    carry_on(&out, &[]);
    assert_done(&run, 0.15);
    assert!(status_table(&out).contains(" done ("));
}

#[test]
fn a_run_killed_under_a_live_sweep_is_interrupted_and_resumes_without_retry_failed() {
    let dir = scratch("sweep-killrun");
    let out = dir.join("out");
    let name = format!("r{}", std::process::id());
    let scene = scene_file(&dir, "demo", &name);
    let log = dir.join("first.log");
    let mut sweep = start_sweep(&scene, &out, "0.15", &log);
    let run = out.join(&name);
    wait_for_file(&run.join("checkpoint.json"));
    let child = the_run_of(sweep.id());
    Command::new("kill")
        .args(["-KILL", &child.to_string()])
        .status()
        .unwrap();
    let status = sweep.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(1), "{text}");
    assert!(text.contains("interrupted (killed by signal 9)"), "{text}");
    assert!(text.contains("0 done, 0 failed, 1 interrupted"), "{text}");
    assert!(!run.join("failed.json").exists(), "{text}");
    let table = status_table(&out);
    assert!(table.contains("interrupted at t ="), "{table}");
    carry_on(&out, &[]);
    assert_done(&run, 0.15);
}

#[test]
fn bad_run_arguments_are_refused_before_any_run_starts() {
    let dir = scratch("sweep-runargs");
    let scene = scene_file(&dir, "demo", &format!("a{}", std::process::id()));
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["--until", "nan"],
            &["--until = nan", "allowed 0 to 1e6 seconds"],
        ),
        (
            &["--resume", "/etc/passwd"],
            &["--resume = /etc/passwd", "the sweep sets it itself"],
        ),
        (
            &["--name", "../../x"],
            &["--name = ../../x", "the sweep sets it itself"],
        ),
        (
            &["--record", "elsewhere.mcap"],
            &["--record = elsewhere.mcap", "the sweep sets it itself"],
        ),
        (&["--no-such-option"], &["--no-such-option"]),
    ];
    for (run_args, needles) in cases {
        let mut args = vec!["sweep", scene.as_str(), "--out", out_s, "--"];
        args.extend(run_args);
        let o = lscd(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{run_args:?}: {err}");
        for needle in needles {
            assert!(err.contains(needle), "{run_args:?}: {err}");
        }
        assert!(!err.contains("lscd sweep: "), "a run started: {err}");
        assert!(!out.join("sweep.json").exists(), "{run_args:?}");
    }
    // What only the run can find out is kept in failed.json: the reason and the log's end.
    let o = lscd(&[
        "sweep",
        scene.as_str(),
        "--out",
        out_s,
        "--",
        "--vtk-every",
        "0",
        "vtk",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let failed = json(
        &out.join(format!("a{}", std::process::id()))
            .join("failed.json"),
    );
    let reason = failed["reason"].as_str().unwrap();
    assert!(reason.contains("--vtk-every SECONDS = 0"), "{failed}");
    assert!(
        !failed["log_tail"].as_array().unwrap().is_empty(),
        "{failed}"
    );
}

/// The disk fills while the run goes on: its errors are named, it is never called done (not
/// even with a `final.json` that says it ended), its last good checkpoint is kept, and once
/// there is room again the sweep resumes it from that checkpoint to the end. Needs to mount a
/// small tmpfs (root); fails saying why where it cannot.
#[test]
#[cfg_attr(not(is_root), ignore = "needs root to mount a small tmpfs")]
fn a_full_disk_never_makes_a_run_done_and_the_rerun_completes_it() {
    let dir = scratch("sweep-diskfull");
    let disk = SmallDisk::mount(&dir.join("disk"), 64 << 20)
        .unwrap_or_else(|why| panic!("cannot mount a small tmpfs although root: {why}"));
    let out = disk.dir.join("out");
    let name = format!("d{}", std::process::id());
    let scene = scene_file(&dir, "demo", &name);
    let log = dir.join("first.log");
    let mut sweep = start_sweep(&scene, &out, "0.15", &log);
    let run = out.join(&name);
    wait_for_file(&run.join("checkpoint.json"));
    let filler = disk.fill("filler");
    let status = sweep.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(1), "{text}");
    assert!(text.contains(&format!("{name}: failed")), "{text}");
    // The failure is in failed.json (the sweep kept room for it) with its reason, and the
    // status says failed, not interrupted.
    let failed = json(&run.join("failed.json"));
    assert!(
        failed["reason"]
            .as_str()
            .is_some_and(|r| r.contains("No space left on device")),
        "{failed}"
    );
    // The daemon failed on its own terms (exit 1), not by a panic (101) of a log it could not write.
    assert_eq!(failed["exit_status"], 1, "{failed}");
    assert!(!run.join(".failure-room").exists());
    let table = status_table(&out);
    assert!(table.contains(&format!("{name}  failed: ")), "{table}");
    assert!(table.contains("No space left on device"), "{table}");
    // No final.json that says the run ended complete without its outputs.
    let said_complete = std::fs::read_to_string(run.join("final.json"))
        .is_ok_and(|t| t.contains("\"complete\":true"));
    assert!(
        !said_complete || run.join("fields.json").exists(),
        "final.json says complete without fields.json"
    );
    assert!(
        json(&run.join("checkpoint.json"))["snapshot"].is_object(),
        "the last good checkpoint"
    );
    // Room again: the run resumes from its checkpoint and ends.
    std::fs::remove_file(filler).unwrap();
    carry_on(&out, &["--retry-failed"]);
    assert_done(&run, 0.15);
    assert!(status_table(&out).contains(" done ("));
}
