//! Sets the cfg flags of the end-to-end tests that need something of the machine, so that where
//! it is missing they are reported as ignored (with the reason) rather than passed unrun, and
//! where it is present they run and fail if it does not work:
//! - `has_tmux`: tmux on PATH (tests/tests/lsc_tui.rs);
//! - `has_slurm`: Slurm's slurmctld, slurmd, sbatch, squeue and sinfo and munge's munged on
//!   PATH (or in /usr/sbin, /sbin), and building as root, which the one-node cluster of
//!   tests/slurm/cluster.sh needs (tests/tests/lscd_sweep.rs);
//! - `is_root`: building as root: a small tmpfs can be mounted (the full-disk sweep test);
//! - `has_second_user`: root and useradd, to add a second local user (tests/tests/lscd_bus.rs).
//!
//! The tests run as the user that builds them, on the machine that builds them.

use std::path::{Path, PathBuf};

fn main() {
    for flag in ["has_tmux", "has_slurm", "is_root", "has_second_user"] {
        println!("cargo::rustc-check-cfg=cfg({flag})");
    }
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=PATH");
    let mut dirs: Vec<PathBuf> = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect())
        .unwrap_or_default();
    // The daemons live in sbin, which a non-login shell may not have on PATH.
    dirs.extend(["/usr/sbin", "/sbin"].map(PathBuf::from));
    let found = |program: &str| dirs.iter().any(|d| is_executable(&d.join(program)));
    let root = effective_uid() == Some(0);
    let set = |flag: &str, on: bool| {
        if on {
            println!("cargo::rustc-cfg={flag}");
        }
    };
    set("has_tmux", found("tmux"));
    let slurm = ["slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "munged"];
    set("has_slurm", root && slurm.iter().all(|p| found(p)));
    set("is_root", root);
    set("has_second_user", root && found("useradd"));
}

fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// The effective uid of this process, from /proc/self/status (None where it cannot be read).
fn effective_uid() -> Option<u32> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("Uid:"))?;
    line.split_whitespace().nth(2)?.parse().ok()
}
