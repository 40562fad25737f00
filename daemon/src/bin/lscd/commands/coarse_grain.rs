//! `lscd coarse-grain --lammps DIR --fields-out FILE`: LAMMPS's dumps of a scene exported by
//! `lscd export --lammps` coarse-grained by our engine into the fields file `lscd run
//! --fields-out` writes, so `lscd report` reads both codes' runs alike.

use lsc_daemon::args::seconds_above_zero;
use lsc_daemon::crosscheck::dumps::{
    ATOMS_DUMP, CLOCK_FILE, CONTACTS_DUMP, DumpClock, coarse_grain_dumps,
};
use lsc_daemon::error::CommandError;
use lsc_daemon::run::load_scene;
use std::path::{Path, PathBuf};

/// Arguments of `lscd coarse-grain`.
#[derive(clap::Args)]
pub struct CoarseGrainArgs {
    /// The export directory (`lscd export --lammps SCENE DIR`) after LAMMPS ran there: its
    /// scene.toml, clock.json, atoms.dump and contacts.dump.
    #[arg(long, value_name = "DIR")]
    pub lammps: PathBuf,
    /// The fields file to write (as `lscd run --fields-out`).
    #[arg(long, value_name = "FILE")]
    pub fields_out: PathBuf,
    /// Start of the averaging window, s (default: the first dumped frame).
    #[arg(long, value_name = "SECONDS")]
    pub average_from: Option<f64>,
    /// Batch length of the batch-means errors, s.
    #[arg(long, default_value_t = 1.0, value_parser = seconds_above_zero)]
    pub batch_duration: f64,
}

fn read(dir: &Path, name: &str) -> Result<String, CommandError> {
    let path = dir.join(name);
    std::fs::read_to_string(&path).map_err(|e| {
        CommandError::bad_input(format!(
            "--lammps = {}: cannot read {name}: {e} (allowed: an export directory after `lmp -in in.scene` ran there)",
            dir.display()
        ))
    })
}

/// `lscd coarse-grain`.
pub fn coarse_grain(args: CoarseGrainArgs) -> Result<(), CommandError> {
    let dir = &args.lammps;
    let scene = load_scene(
        Some(&dir.join(lsc_daemon::crosscheck::export::SCENE_FILE)),
        None,
    )?;
    let clock: DumpClock = serde_json::from_str(&read(dir, CLOCK_FILE)?).map_err(|e| {
        CommandError::bad_input(format!("--lammps = {}: {CLOCK_FILE}: {e}", dir.display()))
    })?;
    let average_from = match args.average_from {
        Some(t) if !t.is_finite() => {
            return Err(CommandError::bad_input(format!(
                "--average-from = {t}: allowed a finite time, s"
            )));
        }
        Some(t) => t,
        None => clock.start_time,
    };
    let (atoms, contacts) = (read(dir, ATOMS_DUMP)?, read(dir, CONTACTS_DUMP)?);
    let fields = coarse_grain_dumps(
        &scene,
        &atoms,
        &contacts,
        clock,
        average_from,
        args.batch_duration,
    )
    .map_err(|e| CommandError::bad_input(format!("--lammps = {}: {e}", dir.display())))?;
    let json = fields
        .to_json()
        .map_err(|e| CommandError::failed(format!("cannot serialise the fields: {e}")))?;
    std::fs::write(&args.fields_out, json).map_err(|e| {
        CommandError::failed(format!("cannot write {}: {e}", args.fields_out.display()))
    })?;
    lsc_shared::console::print_out(&format!(
        "{}: {} samples, {} complete batches, from t = {average_from} s -> {}\n",
        scene.name,
        fields.samples,
        fields.complete_batches,
        args.fields_out.display()
    ))
    .map_err(CommandError::failed)
}
