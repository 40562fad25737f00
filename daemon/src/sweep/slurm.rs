//! A sweep as a Slurm job array: one array task per run, each `lscd sweep --out DIR --task K`,
//! which skips a done run, resumes an interrupted one from its checkpoint and otherwise starts
//! it, with as many threads as Slurm gave the task. Tasks are requeueable, and Slurm's warning
//! signal before the time limit makes the run write its checkpoint, so a requeued or resubmitted
//! task carries on where the last one stopped.

use super::Sweep;
use crate::error::CommandError;
use std::path::{Path, PathBuf};

/// The script's file name in the sweep directory.
pub const SCRIPT_FILE: &str = "sweep.sbatch";

/// What the job array asks Slurm for.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    /// Partition (`--partition`); the cluster's default when None.
    pub partition: Option<String>,
    /// Time limit per task (`--time`, Slurm's syntax, e.g. `12:00:00`); the partition's when None.
    pub time: Option<String>,
    /// CPUs per task (`--cpus-per-task`), the run's worker threads.
    pub cpus: usize,
}

/// Quote `s` for a POSIX shell.
fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Check a Slurm option value: printable, no spaces or quotes (it goes into `#SBATCH` lines).
fn check_value(flag: &str, value: &str) -> Result<(), CommandError> {
    if value.is_empty()
        || !value
            .chars()
            .all(|c| c.is_ascii_graphic() && !"'\"\\#".contains(c))
    {
        return Err(CommandError::bad_input(format!(
            "{flag} = {value:?}: allowed a Slurm value without spaces, quotes or #"
        )));
    }
    Ok(())
}

impl Sweep {
    /// The job-array script for this sweep, run by `lscd` at `lscd` (an absolute path that the
    /// compute nodes see).
    pub fn slurm_script(
        &self,
        options: &SlurmOptions,
        lscd: &Path,
    ) -> Result<String, CommandError> {
        if options.cpus == 0 {
            return Err(CommandError::bad_input(
                "--cpus = 0: allowed at least 1 CPU per task",
            ));
        }
        if let Some(p) = &options.partition {
            check_value("--partition", p)?;
        }
        if let Some(t) = &options.time {
            check_value("--time", t)?;
        }
        let dir = std::fs::canonicalize(&self.dir).unwrap_or_else(|_| self.dir.clone());
        let dir_text = dir.display().to_string();
        let job_name = format!(
            "lsc-sweep-{}",
            dir.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        );
        let mut s = String::new();
        s.push_str("#!/bin/bash\n");
        s.push_str(&format!(
            "# lscd sweep as a Slurm job array: one task per run of {dir_text}/sweep.json.\n\
             # Written by `lscd sweep --slurm`; submit with `sbatch {dir_text}/{SCRIPT_FILE}`.\n\
             # Runs (task: name):\n"
        ));
        for (k, run) in self.manifest.runs.iter().enumerate() {
            s.push_str(&format!("#   {k}: {}\n", run.name));
        }
        let job_name = job_name.replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "_");
        s.push_str(&format!("#SBATCH --job-name={job_name}\n"));
        s.push_str(&format!(
            "#SBATCH --array=0-{}\n",
            self.manifest.runs.len().saturating_sub(1)
        ));
        s.push_str("#SBATCH --ntasks=1\n");
        s.push_str(&format!("#SBATCH --cpus-per-task={}\n", options.cpus));
        if let Some(p) = &options.partition {
            s.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        if let Some(t) = &options.time {
            s.push_str(&format!("#SBATCH --time={t}\n"));
        }
        // Output beside the results; appended so a requeued task keeps the earlier output.
        s.push_str(&format!(
            "#SBATCH --output={}/slurm-%A_%a.out\n",
            shell_quote(&dir_text)
        ));
        s.push_str("#SBATCH --open-mode=append\n");
        s.push_str("#SBATCH --requeue\n");
        // SIGTERM to the batch shell (exec'd into lscd) 5 minutes before the time limit: the
        // run writes its checkpoint and the next attempt resumes from it.
        s.push_str("#SBATCH --signal=B:TERM@300\n");
        s.push_str("set -eu\n");
        s.push_str(&format!(
            "exec {} sweep --out {} --task \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\"\n",
            shell_quote(&lscd.display().to_string()),
            shell_quote(&dir_text),
            options.cpus
        ));
        Ok(s)
    }

    /// Write [`Sweep::slurm_script`] to `<dir>/sweep.sbatch` and return its path.
    pub fn write_slurm_script(
        &self,
        options: &SlurmOptions,
        lscd: &Path,
    ) -> Result<PathBuf, CommandError> {
        let text = self.slurm_script(options, lscd)?;
        let path = self.dir.join(SCRIPT_FILE);
        std::fs::write(&path, text).map_err(|e| {
            CommandError::bad_input(format!(
                "--out = {}: cannot write {}: {e}",
                self.dir.display(),
                path.display()
            ))
        })?;
        Ok(path)
    }
}

/// Submit `script` with `sbatch --parsable` and return the job id.
pub fn submit(script: &Path) -> Result<String, CommandError> {
    let output = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| {
            CommandError::failed(format!(
                "--submit: cannot run sbatch ({e}); is Slurm installed and SLURM_CONF set? The script is {}",
                script.display()
            ))
        })?;
    if !output.status.success() {
        return Err(CommandError::failed(format!(
            "--submit: sbatch {} failed ({}): {}",
            script.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    // `--parsable` prints `jobid[;cluster]`.
    Ok(text.trim().split(';').next().unwrap_or("").to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{DEFAULT_CHECKPOINT_EVERY, SweepRequest};

    #[test]
    fn the_script_has_one_task_per_run_and_resumes_by_task() {
        let dir = std::env::temp_dir().join(format!("lsc-slurm-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let request = SweepRequest {
            runs: vec!["study".into()],
            aspect_ratios: vec![1.0, 5.0],
            layouts: vec!["overlap".into(), "touching".into()],
            run_args: vec![],
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            ..SweepRequest::default()
        };
        let sweep = Sweep::prepare(&dir, &request).unwrap();
        let options = SlurmOptions {
            partition: Some("debug".into()),
            time: Some("02:00:00".into()),
            cpus: 4,
        };
        let script = sweep
            .slurm_script(&options, Path::new("/opt/lsc/lscd"))
            .unwrap();
        // AR 1 once, AR 5 in both layouts: three tasks.
        assert!(script.contains("#SBATCH --array=0-2\n"), "{script}");
        assert!(script.contains("#SBATCH --cpus-per-task=4\n"));
        assert!(script.contains("#SBATCH --partition=debug\n"));
        assert!(script.contains("#SBATCH --time=02:00:00\n"));
        assert!(script.contains("#SBATCH --requeue\n"));
        assert!(script.contains("exec /opt/lsc/lscd sweep --out "));
        assert!(script.contains("--task \"$SLURM_ARRAY_TASK_ID\""));
        let bad = SlurmOptions {
            partition: Some("a b".into()),
            ..options.clone()
        };
        let e = sweep.slurm_script(&bad, Path::new("/x")).unwrap_err();
        assert!(e.to_string().contains("--partition = \"a b\""), "{e}");
        let none = SlurmOptions { cpus: 0, ..options };
        assert!(sweep.slurm_script(&none, Path::new("/x")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
