//! `lscd sweep`: a set of runs (the paper's AR series, say) carried out K at a time on this
//! machine, or as a Slurm job array, into one directory that keeps every run's results and lets
//! an interrupted sweep carry on where it stopped.
//!
//! # The sweep directory
//!
//! * `sweep.json`: the manifest ([`Manifest`]): the runs in order and the arguments every run
//!   gets; written once, and a later `lscd sweep` into the same directory must ask for the same
//!   runs (or none: it then carries on with the manifest's);
//! * `<run>/scene.toml`: the run's scene, written when the sweep is planned (a preset changed by
//!   a later version cannot change a half-done sweep);
//! * `<run>/recording.mcap` (and segments `recording.<k>.mcap` of resumed attempts),
//!   `<run>/fields.json` (`--fields-out`), `<run>/final.json` (`--final-state`),
//!   `<run>/checkpoint.json`, `<run>/run.log` (the daemon's output, appended per attempt),
//!   `<run>/settled.json` of a shear cell (`--settled-state`: the bed when the walls start, for
//!   `lscd export --lammps --start-from`), `<run>/failed.json` when a run failed.
//!
//! A run is **done** when its `final.json` says it reached its end and its `fields.json` is a
//! fields document of that run (and no `failed.json` came after them); done runs are never
//! started again, so their results are never overwritten. A run with a checkpoint and no end
//! (stopped, killed, or its sweep killed) resumes from it (bit for bit the uninterrupted
//! trajectory at the same thread count) without being asked; one without starts afresh, its
//! earlier recording kept beside the new one. A run whose `final.json` says it ended but whose
//! `fields.json` is missing (the disk was full) is *incomplete*, never done: it resumes from its
//! checkpoint too. Only a run with a `failed.json` (guard trip, bad input, a write that failed)
//! waits for `--retry-failed`.

mod attempt;
pub mod local;
mod run_args;
mod run_files;
pub mod slurm;
mod watch;

pub use run_files::{RunFailure, RunFiles, RunProgress};

use crate::error::CommandError;
use crate::service::state_files::{DEFAULT_FILE_MODE, write_atomically, write_json_atomically};
use lsc_engine::scene::presets;
use lsc_shared::protocol::{daemon_name_for_scene, validate_daemon_name};
use lsc_shared::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of `sweep.json`; other versions are refused.
pub const MANIFEST_VERSION: u32 = 1;
/// The manifest's file name in the sweep directory.
pub const MANIFEST_FILE: &str = "sweep.json";
/// Simulated seconds between checkpoints of a sweep's runs unless told otherwise: what an
/// interruption can cost.
pub const DEFAULT_CHECKPOINT_EVERY: f64 = 0.5;
/// Permission bits of the scenes a sweep writes (plain inputs anyone may read; the umask
/// applies).
const SCENE_FILE_MODE: u32 = 0o644;

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRun {
    /// Run name: its directory in the sweep and its daemon name (`lsc attach NAME`).
    pub name: String,
    /// Where the scene came from (`preset NAME` or a file path), for the reader.
    pub source: String,
}

/// `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_VERSION`].
    pub version: u32,
    /// The runs, in the order they are started.
    pub runs: Vec<SweepRun>,
    /// Extra `lscd run` arguments of every run's first attempt (a resumed attempt takes its
    /// settings from the checkpoint).
    pub run_args: Vec<String>,
    /// Simulated seconds between checkpoints.
    pub checkpoint_every: f64,
}

/// What the command line asks for: presets, scene files, or families expanded over aspect
/// ratios and layouts.
#[derive(Debug, Clone, Default)]
pub struct SweepRequest {
    /// Presets (`study-ar5-overlap`), scene files (`*.toml`) or, with `aspect_ratios`, preset
    /// families (`study`, `paper`).
    pub runs: Vec<String>,
    /// Aspect ratios a family is expanded over.
    pub aspect_ratios: Vec<f64>,
    /// Layouts a family is expanded over (`overlap`, `touching`).
    pub layouts: Vec<String>,
    /// Extra `lscd run` arguments.
    pub run_args: Vec<String>,
    /// Simulated seconds between checkpoints.
    pub checkpoint_every: f64,
    /// Independent fillings of every scene: replica k has seed `scene seed + k` and is named
    /// `NAME-s<seed>` (`None`: the scene once, under its own name and seed).
    pub replicas: Option<usize>,
    /// Explicit seeds of the replicas (named `NAME-s<seed>`), instead of `replicas`.
    pub seeds: Vec<u64>,
}

/// The suffix that marks a replica of a scene in a run's name: `-s<seed>`. The report merges
/// runs whose names differ only by it (`report::input::replicas`).
pub const REPLICA_SUFFIX: &str = "-s";

/// `NAME-s<seed>`: the name of the replica of scene `name` filled with `seed`.
pub fn replica_name(name: &str, seed: u64) -> String {
    format!("{name}{REPLICA_SUFFIX}{seed}")
}

/// `(scene name, seed)` of a replica's name `NAME-s<seed>` ([`replica_name`]); `None` for any
/// other name.
pub fn replica_of(name: &str) -> Option<(&str, u64)> {
    let (base, seed) = name.rsplit_once(REPLICA_SUFFIX)?;
    if base.is_empty() || seed.is_empty() || !seed.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((base, seed.parse().ok()?))
}

/// A planned sweep: its directory, manifest and scenes.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep directory.
    pub dir: PathBuf,
    /// The manifest.
    pub manifest: Manifest,
    /// The scenes, in manifest order.
    pub scenes: Vec<Scene>,
}

fn bad_input(message: impl Into<String>) -> CommandError {
    CommandError::bad_input(message)
}

impl SweepRequest {
    /// The runs asked for, as (name, source, scene), duplicates of the same scene left out
    /// (AR 1 is the same sphere in both layouts). Errors name the argument and what is allowed.
    pub fn plan(&self) -> Result<Vec<(String, String, Scene)>, CommandError> {
        let mut wanted: Vec<(String, String, Scene)> = Vec::new();
        let known = || {
            presets::presets()
                .into_iter()
                .map(|p| p.name)
                .collect::<Vec<_>>()
        };
        let preset = |name: &str| -> Result<(String, String, Scene), CommandError> {
            let p = presets::preset(name).map_err(|known| {
                bad_input(format!(
                    "sweep run = {name}: allowed a preset ({}), a scene file (*.toml), or a family with --ar",
                    known.join(", ")
                ))
            })?;
            Ok((p.name.clone(), format!("preset {}", p.name), p.scene))
        };
        if !self.aspect_ratios.is_empty() || !self.layouts.is_empty() {
            if self.aspect_ratios.is_empty() || self.layouts.is_empty() {
                return Err(bad_input(
                    "--ar and --layout: allowed both or neither (a family is expanded over both)",
                ));
            }
            for layout in &self.layouts {
                if !["overlap", "touching"].contains(&layout.as_str()) {
                    return Err(bad_input(format!(
                        "--layout = {layout}: allowed overlap, touching"
                    )));
                }
            }
            for family in &self.runs {
                let prefix = format!("{family}-ar");
                if !known().iter().any(|n| n.starts_with(&prefix)) {
                    return Err(bad_input(format!(
                        "sweep family = {family}: allowed a family of presets named FAMILY-arAR-LAYOUT (study, paper)"
                    )));
                }
                for ar in &self.aspect_ratios {
                    for layout in &self.layouts {
                        wanted.push(preset(&format!("{family}-ar{ar}-{layout}"))?);
                    }
                }
            }
        } else {
            for run in &self.runs {
                if run.ends_with(".toml") || Path::new(run).is_file() {
                    let path = PathBuf::from(run);
                    let scene = crate::run::load_scene(Some(&path), None)?;
                    let name = if scene.name.is_empty() {
                        path.file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default()
                    } else {
                        scene.name.clone()
                    };
                    let name = daemon_name_for_scene(&name);
                    let source = std::fs::canonicalize(&path)
                        .unwrap_or(path)
                        .display()
                        .to_string();
                    wanted.push((name, source, scene));
                } else {
                    wanted.push(preset(run)?);
                }
            }
        }
        if wanted.is_empty() {
            return Err(bad_input(
                "sweep runs = (none): allowed one or more presets, scene files, or a family with --ar and --layout",
            ));
        }
        let mut out: Vec<(String, String, Scene)> = Vec::new();
        for (name, source, scene) in self.with_replicas(wanted)? {
            validate_daemon_name(&name)
                .map_err(|e| bad_input(format!("sweep run name = {name}: {e}")))?;
            let same_scene = out.iter().find(|(_, _, s)| same_apart_from_name(s, &scene));
            if let Some((first, _, _)) = same_scene {
                if *first != name {
                    lsc_shared::note!("lscd sweep: {name} is the same scene as {first}: run once");
                }
                continue;
            }
            if out.iter().any(|(n, _, _)| *n == name) {
                return Err(bad_input(format!(
                    "sweep run name = {name}: two different scenes have this name; allowed unique scene names"
                )));
            }
            out.push((name, source, scene));
        }
        Ok(out)
    }
}

impl SweepRequest {
    /// Every planned scene as its replicas (`--replicas K` or `--seeds`), each with its own
    /// seed and the name `NAME-s<seed>`; the scenes themselves when neither is asked for.
    fn with_replicas(
        &self,
        planned: Vec<(String, String, Scene)>,
    ) -> Result<Vec<(String, String, Scene)>, CommandError> {
        let seeds_of = |scene: &Scene| -> Result<Option<Vec<u64>>, CommandError> {
            match (self.replicas, self.seeds.is_empty()) {
                (None, true) => Ok(None),
                (Some(0), _) => Err(bad_input(
                    "--replicas = 0: allowed 1 or more (independent fillings of each scene)",
                )),
                (Some(k), true) => (0..k as u64)
                    .map(|i| {
                        scene.seed.checked_add(i).ok_or_else(|| {
                            bad_input(format!(
                                "--replicas = {k}: scene seed {} + {i} overflows; allowed a smaller seed or fewer replicas",
                                scene.seed
                            ))
                        })
                    })
                    .collect::<Result<Vec<u64>, _>>()
                    .map(Some),
                (Some(k), false) if k != self.seeds.len() => Err(bad_input(format!(
                    "--replicas = {k} with --seeds {:?}: allowed one of them, or as many seeds as replicas",
                    self.seeds
                ))),
                (_, false) => {
                    let mut distinct = self.seeds.clone();
                    distinct.sort_unstable();
                    distinct.dedup();
                    if distinct.len() != self.seeds.len() {
                        return Err(bad_input(format!(
                            "--seeds = {:?}: a seed appears twice; allowed distinct seeds (each replica an independent filling)",
                            self.seeds
                        )));
                    }
                    Ok(Some(self.seeds.clone()))
                }
            }
        };
        let mut out = Vec::new();
        for (name, source, scene) in planned {
            match seeds_of(&scene)? {
                None => out.push((name, source, scene)),
                Some(seeds) => {
                    for seed in seeds {
                        let mut replica = scene.clone();
                        replica.seed = seed;
                        replica.name = replica_name(&name, seed);
                        out.push((
                            replica.name.clone(),
                            format!("{source}, seed {seed}"),
                            replica,
                        ));
                    }
                }
            }
        }
        Ok(out)
    }
}

fn same_apart_from_name(a: &Scene, b: &Scene) -> bool {
    let mut b = b.clone();
    b.name = a.name.clone();
    a.to_toml() == b.to_toml()
}

impl Sweep {
    /// Plan `request` into `dir`: create the directory, write the manifest and scenes, or check
    /// that an existing sweep there is the same one. An empty request carries on with the
    /// manifest already in `dir`.
    pub fn prepare(dir: &Path, request: &SweepRequest) -> Result<Self, CommandError> {
        if dir.exists() && !dir.is_dir() {
            return Err(bad_input(format!(
                "--out = {}: it is a file; allowed a directory (created if missing)",
                dir.display()
            )));
        }
        let existing = Self::open(dir).ok();
        if request.runs.is_empty() {
            let sweep = existing.ok_or_else(|| {
                bad_input(format!(
                    "sweep runs = (none): {} holds no {MANIFEST_FILE}; allowed one or more presets, scene files, or a family with --ar and --layout",
                    dir.display()
                ))
            })?;
            sweep.check_run_args()?;
            return Ok(sweep);
        }
        let planned = request.plan()?;
        let manifest = Manifest {
            version: MANIFEST_VERSION,
            runs: planned
                .iter()
                .map(|(name, source, _)| SweepRun {
                    name: name.clone(),
                    source: source.clone(),
                })
                .collect(),
            run_args: request.run_args.clone(),
            checkpoint_every: request.checkpoint_every,
        };
        let scenes: Vec<Scene> = planned.into_iter().map(|(_, _, s)| s).collect();
        let planned = Self {
            dir: dir.to_path_buf(),
            manifest,
            scenes,
        };
        planned.check_run_args()?;
        let Self {
            manifest, scenes, ..
        } = planned;
        if let Some(old) = existing {
            let names = |m: &Manifest| m.runs.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
            if names(&old.manifest) != names(&manifest)
                || old.manifest.run_args != manifest.run_args
            {
                return Err(bad_input(format!(
                    "--out = {}: it holds another sweep (runs {}; run arguments {:?}); allowed the same runs and arguments to carry it on, or another directory",
                    dir.display(),
                    names(&old.manifest).join(", "),
                    old.manifest.run_args
                )));
            }
            for (run, (scene, old_scene)) in manifest
                .runs
                .iter()
                .zip(scenes.iter().zip(old.scenes.iter()))
            {
                if scene.to_toml() != old_scene.to_toml() {
                    return Err(bad_input(format!(
                        "sweep run = {}: its scene differs from {} planned earlier (a sweep never changes a run it has started); allowed the same scene, or another --out",
                        run.name,
                        RunFiles::new(dir, &run.name).scene().display()
                    )));
                }
            }
            return Ok(old);
        }
        let unwritable = |e: std::io::Error, path: &Path| {
            bad_input(format!(
                "--out = {}: cannot write {}: {e}; allowed a writable directory",
                dir.display(),
                path.display()
            ))
        };
        std::fs::create_dir_all(dir).map_err(|e| unwritable(e, dir))?;
        for (run, scene) in manifest.runs.iter().zip(&scenes) {
            let files = RunFiles::new(dir, &run.name);
            std::fs::create_dir_all(&files.dir).map_err(|e| unwritable(e, &files.dir))?;
            let mut scene = scene.clone();
            scene.name = run.name.clone();
            let path = files.scene();
            if !path.exists() {
                let text = scene.to_toml();
                write_atomically(&path, SCENE_FILE_MODE, |file| {
                    std::io::Write::write_all(file, text.as_bytes())
                })
                .map_err(|e| unwritable(std::io::Error::other(e), &path))?;
            }
        }
        let path = dir.join(MANIFEST_FILE);
        write_json_atomically(&path, &manifest, DEFAULT_FILE_MODE)
            .map_err(|e| unwritable(std::io::Error::other(e), &path))?;
        Self::open(dir)
    }

    /// The sweep in `dir` (its manifest and planned scenes).
    pub fn open(dir: &Path) -> Result<Self, CommandError> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| bad_input(format!("--out = {}: no sweep there ({e})", dir.display())))?;
        let manifest: Manifest = serde_json::from_str(&text)
            .map_err(|e| bad_input(format!("{}: not a sweep manifest: {e}", path.display())))?;
        if manifest.version != MANIFEST_VERSION {
            return Err(bad_input(format!(
                "{}: version = {}: allowed {MANIFEST_VERSION}",
                path.display(),
                manifest.version
            )));
        }
        let mut scenes = Vec::new();
        for run in &manifest.runs {
            let scene_path = RunFiles::new(dir, &run.name).scene();
            scenes.push(crate::run::load_scene(Some(&scene_path), None)?);
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest,
            scenes,
        })
    }

    /// The files of run `k`.
    pub fn files(&self, k: usize) -> RunFiles {
        RunFiles::new(&self.dir, &self.manifest.runs[k].name)
    }

    /// `lscd run` arguments of run `k`'s next attempt with `threads` worker threads: a resume
    /// from its checkpoint, or a fresh start with the sweep's run arguments.
    pub fn run_arguments(&self, k: usize, threads: usize) -> Vec<String> {
        let resumes = match self.files(k).progress() {
            RunProgress::Resumable { .. } => true,
            RunProgress::Incomplete {
                checkpoint_time, ..
            } => checkpoint_time.is_some(),
            _ => false,
        };
        let mut args: Vec<String> = vec!["run".into()];
        args.extend(self.attempt_arguments(k, threads, resumes));
        args
    }

    /// The `lscd run` options (after `run`) of an attempt at run `k`: resuming from its
    /// checkpoint, or a fresh start with the sweep's run arguments.
    fn attempt_arguments(&self, k: usize, threads: usize, resumes: bool) -> Vec<String> {
        let files = self.files(k);
        let name = &self.manifest.runs[k].name;
        let path = |p: PathBuf| p.display().to_string();
        let mut args: Vec<String> = Vec::new();
        if resumes {
            args.extend(["--resume".into(), path(files.checkpoint())]);
        } else {
            args.extend(["--scene".into(), path(files.scene())]);
            args.extend(["--record".into(), path(files.free_recording())]);
            args.extend([
                "--checkpoint-every".into(),
                self.manifest.checkpoint_every.to_string(),
            ]);
        }
        args.extend(["--name".into(), name.clone()]);
        args.extend(["--checkpoint".into(), path(files.checkpoint())]);
        args.extend(["--fields-out".into(), path(files.fields())]);
        args.extend(["--final-state".into(), path(files.final_state())]);
        if self.scenes[k].cell.is_some() {
            args.extend(["--settled-state".into(), path(files.settled())]);
        }
        args.extend(["--threads".into(), threads.to_string()]);
        if !resumes {
            args.extend(self.manifest.run_args.iter().cloned());
        }
        args
    }

    /// Check the sweep's run arguments once, before any run starts, with the parser of
    /// `lscd run` (exit status 2 naming the argument, the value and what is allowed).
    fn check_run_args(&self) -> Result<(), CommandError> {
        if self.manifest.runs.is_empty() {
            return Ok(());
        }
        run_args::check_run_args(
            &self.manifest.run_args,
            &self.attempt_arguments(0, 1, false),
        )
    }

    /// Projected wall seconds of run `k` from scratch (the `lscd presets` estimate).
    pub fn estimated_wall_seconds(&self, k: usize) -> f64 {
        presets::summarize(&self.scenes[k]).estimated_wall_seconds
    }

    /// One line per run: name, where it stands, source.
    pub fn status_table(&self) -> String {
        let width = self
            .manifest
            .runs
            .iter()
            .map(|r| r.name.len())
            .max()
            .unwrap_or(0);
        let mut out = String::new();
        for (k, run) in self.manifest.runs.iter().enumerate() {
            let state = match self.files(k).progress() {
                RunProgress::Done { wall_seconds } => format!(
                    "done ({} of stepping)",
                    lsc_shared::format::duration(wall_seconds)
                ),
                RunProgress::Failed { reason } => format!("failed: {reason}"),
                RunProgress::Incomplete {
                    missing,
                    checkpoint_time,
                } => format!(
                    "incomplete: final.json says it ended, but {} is missing or unreadable (a write failed: see run.log); {}",
                    missing.join(", "),
                    match checkpoint_time {
                        Some(t) => format!("resumes from its checkpoint at t = {t:.3} s"),
                        None => "starts afresh".into(),
                    }
                ),
                RunProgress::Resumable { time } => {
                    format!("interrupted at t = {time:.3} s (resumes from its checkpoint)")
                }
                RunProgress::Fresh => "not started".into(),
            };
            out.push_str(&format!("{:width$}  {state}\n", run.name));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(runs: &[&str], ar: &[f64], layouts: &[&str]) -> SweepRequest {
        SweepRequest {
            runs: runs.iter().map(|s| s.to_string()).collect(),
            aspect_ratios: ar.to_vec(),
            layouts: layouts.iter().map(|s| s.to_string()).collect(),
            run_args: Vec::new(),
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            replicas: None,
            seeds: Vec::new(),
        }
    }

    #[test]
    fn a_family_expands_over_ar_and_layout_and_the_sphere_runs_once() {
        let plan = request(&["study"], &[1.0, 2.0, 5.0], &["overlap", "touching"])
            .plan()
            .unwrap();
        let names: Vec<&str> = plan.iter().map(|(n, _, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "study-ar1",
                "study-ar2-overlap",
                "study-ar2-touching",
                "study-ar5-overlap",
                "study-ar5-touching"
            ]
        );
    }

    #[test]
    fn replicas_are_independent_fillings_named_by_their_seed() {
        let mut r = request(&["study-ar1", "study-ar3-touching"], &[], &[]);
        r.replicas = Some(3);
        let plan = r.plan().unwrap();
        let seed = presets::preset("study-ar1").unwrap().scene.seed;
        let names: Vec<String> = plan.iter().map(|(n, _, _)| n.clone()).collect();
        assert_eq!(names.len(), 6);
        assert_eq!(names[0], format!("study-ar1-s{seed}"));
        assert_eq!(names[2], format!("study-ar1-s{}", seed + 2));
        assert!(names[3].starts_with("study-ar3-touching-s"));
        let seeds: Vec<u64> = plan[..3].iter().map(|(_, _, s)| s.seed).collect();
        assert_eq!(seeds, [seed, seed + 1, seed + 2]);
        // Explicit seeds, in the order given.
        let mut r = request(&["study-ar1"], &[], &[]);
        r.seeds = vec![2024, 7, 11];
        let plan = r.plan().unwrap();
        let names: Vec<&str> = plan.iter().map(|(n, _, _)| n.as_str()).collect();
        assert_eq!(names, ["study-ar1-s2024", "study-ar1-s7", "study-ar1-s11"]);
        assert_eq!(plan[1].2.seed, 7);
        // Refused: no replica, a repeated seed, a count that contradicts the seeds.
        let mut r = request(&["study-ar1"], &[], &[]);
        r.replicas = Some(0);
        assert!(r.plan().unwrap_err().to_string().contains("--replicas = 0"));
        let mut r = request(&["study-ar1"], &[], &[]);
        r.seeds = vec![7, 7];
        assert!(r.plan().unwrap_err().to_string().contains("appears twice"));
        let mut r = request(&["study-ar1"], &[], &[]);
        r.seeds = vec![1, 2];
        r.replicas = Some(3);
        assert!(r.plan().unwrap_err().to_string().contains("--replicas = 3"));
    }

    #[test]
    fn replica_names_carry_the_seed() {
        assert_eq!(replica_name("study-ar1", 2024), "study-ar1-s2024");
        assert_eq!(replica_of("study-ar1-s2024"), Some(("study-ar1", 2024)));
        assert_eq!(
            replica_of("paper-ar5-touching-s7"),
            Some(("paper-ar5-touching", 7))
        );
        assert_eq!(replica_of("study-ar1"), None);
        assert_eq!(replica_of("study-ar1-s"), None);
        assert_eq!(replica_of("-s7"), None);
        assert_eq!(replica_of("run-sx7"), None);
    }

    #[test]
    fn the_sphere_presets_keep_their_old_names_as_aliases() {
        for old in [
            "study-ar1-overlap",
            "study-ar1-touching",
            "paper-ar1-overlap",
        ] {
            let p = presets::preset(old).unwrap();
            assert!(p.name.ends_with("-ar1"), "{old} -> {}", p.name);
        }
        assert!(presets::preset("study-ar2-touching").is_ok());
        assert!(
            presets::presets()
                .iter()
                .all(|p| !p.name.ends_with("-ar1-overlap") && !p.name.ends_with("-ar1-touching"))
        );
    }

    #[test]
    fn bad_requests_name_the_value_and_what_is_allowed() {
        let message = |r: SweepRequest| r.plan().unwrap_err().to_string();
        assert!(message(request(&[], &[], &[])).contains("sweep runs = (none)"));
        assert!(message(request(&["nosuch"], &[], &[])).contains("sweep run = nosuch"));
        assert!(
            message(request(&["study"], &[1.0], &["sideways"])).contains("--layout = sideways")
        );
        assert!(message(request(&["study"], &[7.0], &["overlap"])).contains("study-ar7-overlap"));
        assert!(message(request(&["study"], &[1.0], &[])).contains("--ar and --layout"));
        assert!(matches!(
            request(&["nosuch"], &[], &[]).plan(),
            Err(CommandError::BadInput(_))
        ));
    }

    #[test]
    fn a_sweep_directory_refuses_another_sweep_and_keeps_its_scenes() {
        let dir = std::env::temp_dir().join(format!("lsc-sweep-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let first = request(&["study-ar1", "study-ar2-touching"], &[], &[]);
        let sweep = Sweep::prepare(&dir, &first).unwrap();
        assert_eq!(sweep.manifest.runs.len(), 2);
        assert_eq!(sweep.files(1).progress(), RunProgress::Fresh);
        // The same request again carries it on; no request at all too.
        assert_eq!(
            Sweep::prepare(&dir, &first).unwrap().manifest,
            sweep.manifest
        );
        let carried = Sweep::prepare(&dir, &request(&[], &[], &[])).unwrap();
        assert_eq!(carried.manifest, sweep.manifest);
        // Another set of runs is refused.
        let other = Sweep::prepare(&dir, &request(&["study-ar3-overlap"], &[], &[]));
        assert!(
            other
                .unwrap_err()
                .to_string()
                .contains("holds another sweep")
        );
        // A fresh attempt never reuses a recording name.
        std::fs::write(sweep.files(0).recording(), b"old").unwrap();
        assert_eq!(
            sweep.files(0).free_recording(),
            sweep.files(0).dir.join("recording-2.mcap")
        );
        let args = sweep.run_arguments(0, 2);
        assert!(
            args.windows(2)
                .any(|w| w[0] == "--record" && w[1].ends_with("recording-2.mcap"))
        );
        // A file where the directory should be is refused.
        let file = dir.join("plain-file");
        std::fs::write(&file, b"x").unwrap();
        let refused = Sweep::prepare(&file, &first).unwrap_err().to_string();
        assert!(refused.contains("it is a file"), "{refused}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
