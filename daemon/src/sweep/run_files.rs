//! The files of one run in a sweep directory, and where the run stands as they tell it: done
//! (outputs present and of this run), failed, incomplete, resumable or not started.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Bytes kept free for `failed.json` while an attempt runs: its reason and log tail, and the
/// temporary file of its atomic write, fit many times over.
pub const FAILURE_ROOM_BYTES: usize = 64 * 1024;

/// Files of one run in the sweep directory.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// `<dir>/<run>`.
    pub dir: PathBuf,
}

impl RunFiles {
    /// The files of run `name` in sweep directory `sweep_dir`.
    pub fn new(sweep_dir: &Path, name: &str) -> Self {
        Self {
            dir: sweep_dir.join(name),
        }
    }
    /// The scene the run was planned with.
    pub fn scene(&self) -> PathBuf {
        self.dir.join("scene.toml")
    }
    /// The first recording; resumed attempts add segments beside it.
    pub fn recording(&self) -> PathBuf {
        self.dir.join("recording.mcap")
    }
    /// The field averages at the end.
    pub fn fields(&self) -> PathBuf {
        self.dir.join("fields.json")
    }
    /// The final state and run report.
    pub fn final_state(&self) -> PathBuf {
        self.dir.join("final.json")
    }
    /// The settled filling of a shear cell, written when its walls start: another code (or
    /// another shear velocity, `lscd run --start-from`) can shear the same bed.
    pub fn settled(&self) -> PathBuf {
        self.dir.join("settled.json")
    }
    /// The checkpoint.
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join("checkpoint.json")
    }
    /// The daemon's output, all attempts.
    pub fn log(&self) -> PathBuf {
        self.dir.join("run.log")
    }
    /// Written when the run failed: why.
    pub fn failed(&self) -> PathBuf {
        self.dir.join("failed.json")
    }
    /// Room kept for `failed.json` while an attempt runs: a file of [`FAILURE_ROOM_BYTES`]
    /// that the sweep removes before it writes the failure.
    pub fn failure_room(&self) -> PathBuf {
        self.dir.join(".failure-room")
    }

    /// Keep [`FAILURE_ROOM_BYTES`] of the disk for `failed.json`, so that a run that fills the
    /// disk still gets its failure written (see [`Self::release_failure_room`]).
    pub fn keep_failure_room(&self) -> std::io::Result<()> {
        use std::io::Write;
        let mut file = std::fs::File::create(self.failure_room())?;
        file.write_all(&[b' '; FAILURE_ROOM_BYTES])?;
        file.sync_all()
    }

    /// Give the room kept by [`Self::keep_failure_room`] back (before `failed.json` is written,
    /// or once the attempt is over).
    pub fn release_failure_room(&self) {
        let _ = std::fs::remove_file(self.failure_room());
    }
}

/// Where a run stands, from its files.
#[derive(Debug, Clone, PartialEq)]
pub enum RunProgress {
    /// Reached its end; results complete.
    Done {
        /// Wall seconds of the last attempt's stepping.
        wall_seconds: f64,
    },
    /// Failed (guard trip, bad input): not retried unless asked.
    Failed {
        /// Why.
        reason: String,
    },
    /// Its `final.json` says it ended, but outputs are missing or unreadable: never done;
    /// resumes from its checkpoint (or starts afresh without one).
    Incomplete {
        /// The outputs missing or unreadable (file names).
        missing: Vec<String>,
        /// Simulated time of the checkpoint, s, if there is one.
        checkpoint_time: Option<f64>,
    },
    /// Interrupted with a checkpoint: resumes from it.
    Resumable {
        /// Simulated time of the checkpoint, s.
        time: f64,
    },
    /// Not started, or interrupted before its first checkpoint: starts afresh.
    Fresh,
}

/// Why a run failed, as written to `failed.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunFailure {
    /// Exit status of `lscd run` (None when it was killed by a signal).
    pub exit_status: Option<i32>,
    /// What went wrong: the daemon's last error line or the guard trip.
    pub reason: String,
    /// The last lines the attempt wrote to `run.log` (its stderr), for the whole story.
    #[serde(default)]
    pub log_tail: Vec<String>,
}

impl RunFiles {
    /// Where the run stands.
    pub fn progress(&self) -> RunProgress {
        let report = read_json(&self.final_state());
        let ended = report
            .as_ref()
            .is_some_and(|r| r["complete"].as_bool() == Some(true));
        let failure = std::fs::read_to_string(self.failed())
            .ok()
            .and_then(|text| serde_json::from_str::<RunFailure>(&text).ok());
        let fields_ok = self.fields_are_of_this_run();
        // A failure recorded before the outputs were written belongs to an earlier attempt
        // (a daemon that went on after its sweep gave up on it).
        let failed_after_the_end = failure.is_some() && !newer(&self.final_state(), &self.failed());
        if ended && fields_ok && !failed_after_the_end {
            let wall_seconds = report
                .as_ref()
                .and_then(|r| r["wall_seconds"].as_f64())
                .unwrap_or(f64::NAN);
            return RunProgress::Done { wall_seconds };
        }
        if let Some(f) = failure {
            return RunProgress::Failed { reason: f.reason };
        }
        let checkpoint_time = self.checkpoint_time();
        if ended {
            return RunProgress::Incomplete {
                missing: vec![file_name(&self.fields())],
                checkpoint_time,
            };
        }
        match checkpoint_time {
            Some(time) => RunProgress::Resumable { time },
            None => RunProgress::Fresh,
        }
    }

    /// Whether `fields.json` is a fields document of this run (the run's directory is named
    /// after its scene).
    fn fields_are_of_this_run(&self) -> bool {
        let name = self
            .dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        read_json(&self.fields()).is_some_and(|f| {
            f["format_version"].is_u64() && f["run"]["scene"].as_str() == name.as_deref()
        })
    }

    /// Simulated time of the checkpoint, s (None without a readable one).
    pub fn checkpoint_time(&self) -> Option<f64> {
        let c = read_json(&self.checkpoint())?;
        // The engine's clock: start time plus whole steps (see `Simulation::set_dt`).
        let s = &c["snapshot"];
        let number = |key: &str| s[key].as_f64().unwrap_or(f64::NAN);
        Some(number("start_time") + number("steps") * number("dt"))
    }

    /// A recording path that does not exist yet: the first recording, or (for a fresh start
    /// after an attempt that left no checkpoint) `recording-<k>.mcap`, keeping the old one.
    pub fn free_recording(&self) -> PathBuf {
        let first = self.recording();
        if !first.exists() {
            return first;
        }
        (2..)
            .map(|k| self.dir.join(format!("recording-{k}.mcap")))
            .find(|p| !p.exists())
            .expect("an unused file name")
    }
}

fn read_json(path: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// Whether `a` was modified after `b` (false when either cannot be read).
fn newer(a: &Path, b: &Path) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    matches!((modified(a), modified(b)), (Some(a), Some(b)) if a > b)
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(path: &Path, value: serde_json::Value) {
        std::fs::write(path, value.to_string()).unwrap();
        // Distinct modification times, whatever the file system's resolution.
        std::thread::sleep(std::time::Duration::from_millis(20));
    }

    #[test]
    fn a_run_is_done_only_with_its_outputs_and_no_later_failure() {
        let sweep = std::env::temp_dir().join(format!("lsc-run-files-{}", std::process::id()));
        let files = RunFiles::new(&sweep, "tiny");
        let _ = std::fs::remove_dir_all(&sweep);
        std::fs::create_dir_all(&files.dir).unwrap();
        assert_eq!(files.progress(), RunProgress::Fresh);
        let snapshot = serde_json::json!({"snapshot": {"start_time": 0.0, "steps": 4, "dt": 0.25}});
        write(&files.checkpoint(), snapshot);
        assert_eq!(files.progress(), RunProgress::Resumable { time: 1.0 });
        // An end without fields (the disk was full when they were written): never done.
        let ended = serde_json::json!({"complete": true, "wall_seconds": 2.0});
        write(&files.final_state(), ended.clone());
        assert_eq!(
            files.progress(),
            RunProgress::Incomplete {
                missing: vec!["fields.json".into()],
                checkpoint_time: Some(1.0)
            }
        );
        // Fields of another run are not this run's.
        write(
            &files.fields(),
            serde_json::json!({"format_version": 2, "run": {"scene": "other"}}),
        );
        assert!(matches!(files.progress(), RunProgress::Incomplete { .. }));
        // A failure recorded before the outputs (a daemon that went on after its sweep gave
        // up on it) is of an earlier attempt: the run is done.
        let failure = RunFailure {
            exit_status: Some(2),
            reason: "name taken".into(),
            log_tail: Vec::new(),
        };
        write(&files.failed(), serde_json::to_value(&failure).unwrap());
        write(
            &files.fields(),
            serde_json::json!({"format_version": 2, "run": {"scene": "tiny"}}),
        );
        write(&files.final_state(), ended);
        assert_eq!(files.progress(), RunProgress::Done { wall_seconds: 2.0 });
        // One recorded after them (the attempt's writes failed) stands.
        write(&files.failed(), serde_json::to_value(&failure).unwrap());
        assert!(matches!(files.progress(), RunProgress::Failed { .. }));
        let _ = std::fs::remove_dir_all(&sweep);
    }
}
