//! `lscd export --lammps SCENE DIR`: a shear-cell scene (a preset name or a scene file) as a
//! LAMMPS data file and input script with our contact law mapped onto `pair_style granular`
//! (docs/lammps.md), optionally from a settled bed so both codes shear the same packing.

use lsc_daemon::crosscheck::dumps::CLOCK_FILE;
use lsc_daemon::crosscheck::export::{DATA_FILE, INPUT_FILE, SCENE_FILE, export};
use lsc_daemon::error::CommandError;
use lsc_daemon::run::load_scene;
use lsc_daemon::service::state_files::{SETTLED_STATE_KIND, SettledState};
use std::path::PathBuf;

/// Arguments of `lscd export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// Write LAMMPS files (`pair_style granular`; the only format so far).
    #[arg(long, required = true)]
    pub lammps: bool,
    /// A preset name, or a scene file (a path ending in .toml).
    pub scene: String,
    /// Directory to write scene.data, in.scene, scene.toml and clock.json into (created if
    /// missing); LAMMPS writes its dumps there.
    pub dir: PathBuf,
    /// Start from this settled filling (`lscd run --settled-state`): the walls move from the
    /// first step.
    #[arg(long, value_name = "SETTLED_JSON")]
    pub start_from: Option<PathBuf>,
}

/// `lscd export`.
pub fn export_scene(args: ExportArgs) -> Result<(), CommandError> {
    let path = PathBuf::from(&args.scene);
    let scene = if args.scene.ends_with(".toml") || path.is_file() {
        load_scene(Some(&path), None)?
    } else {
        load_scene(None, Some(&args.scene))?
    };
    let settled = args.start_from.as_ref().map(read_settled).transpose()?;
    let files = export(&scene, settled.as_ref().map(|s| &s.snapshot))
        .map_err(|e| CommandError::bad_input(format!("export of {}: {e}", args.scene)))?;
    std::fs::create_dir_all(&args.dir)
        .map_err(|e| CommandError::failed(format!("cannot create {}: {e}", args.dir.display())))?;
    let clock = serde_json::to_string_pretty(&files.clock)
        .map_err(|e| CommandError::failed(format!("cannot serialise the clock: {e}")))?;
    let scene_text = scene.to_toml();
    for (name, text) in [
        (DATA_FILE, &files.data),
        (INPUT_FILE, &files.input),
        (SCENE_FILE, &scene_text),
        (CLOCK_FILE, &clock),
    ] {
        let target = args.dir.join(name);
        std::fs::write(&target, text)
            .map_err(|e| CommandError::failed(format!("cannot write {}: {e}", target.display())))?;
    }
    lsc_shared::console::print_out(&format!(
        "{}: {} atoms ({} grains), dt = {:.4e} s; run with: cd {} && lmp -in {INPUT_FILE}, then `lscd coarse-grain --lammps DIR --fields-out FILE`\n",
        scene.name,
        files.atoms,
        files.grains,
        files.dt,
        args.dir.display()
    ))
    .map_err(CommandError::failed)
}

fn read_settled(path: &PathBuf) -> Result<SettledState, CommandError> {
    let bad = |what: String| {
        CommandError::bad_input(format!("--start-from = {}: {what}", path.display()))
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let settled: SettledState =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a settled-state file: {e}")))?;
    if settled.kind != SETTLED_STATE_KIND {
        return Err(bad(format!(
            "kind \"{}\": allowed \"{SETTLED_STATE_KIND}\"",
            settled.kind
        )));
    }
    Ok(settled)
}
