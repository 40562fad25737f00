//! `lsc export REC.mcap --vtk DIR`: a recording as VTK XML files for ParaView, one
//! `particles_NNNNNN.vtp` per `/grains` message and one `fields_NNNNNN.vtr` per `/fields`
//! message, with the collections `particles.pvd` and `fields.pvd` (what the files hold:
//! `lsc_shared::vtk`, which `lscd run --vtk-every` writes with too). The recording is read with
//! the guarded reader (`lsc_shared::record::RecordingReader`): a damaged one exports what can be
//! read and exits 4 naming the damage.

use lsc_shared::record::{
    RecordedItem, RecordingReader, TOPIC_FIELDS, TOPIC_GRAINS, decode_fields, decode_grains,
};
use lsc_shared::vtk::{FIELDS_COLLECTION, PARTICLES_COLLECTION, VtkSeries};
use lsc_tui::failure::Failure;
use std::path::Path;

/// `lsc export REC.mcap --vtk DIR`: export, say on stderr what the user should know, and on
/// stdout what was written and what to open in ParaView; exit 4 after the export when the
/// recording is damaged.
pub fn export(file: &Path, vtk: &Path) -> Result<(), Failure> {
    let summary = export_vtk(file, vtk)?;
    for note in &summary.notes {
        lsc_shared::note!("lsc: {note}");
    }
    // Only the collections written (one of the two may be empty, and then is not written).
    let written = [
        (summary.particles, PARTICLES_COLLECTION),
        (summary.fields, FIELDS_COLLECTION),
    ];
    let open: Vec<&str> = written
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(_, c)| *c)
        .collect();
    lsc_shared::console::print_out(&format!(
        "{} particle files (.vtp) and {} field files (.vtr) written to {}: open {} in ParaView\n",
        summary.particles,
        summary.fields,
        vtk.display(),
        open.join(" and ")
    ))
    .map_err(Failure::other)?;
    match summary.damage {
        Some(damage) => Err(Failure::damaged(format!(
            "REC = {}: {damage}\nwhat could be read was exported",
            file.display()
        ))),
        None => Ok(()),
    }
}

/// What an export wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportSummary {
    /// Particle files (`.vtp`) written.
    pub particles: usize,
    /// Field files (`.vtr`) written.
    pub fields: usize,
    /// What the user should know: messages that could not be decoded, a recording without
    /// `/grains`.
    pub notes: Vec<String>,
    /// The damage met ([`RecordingReader::damage_report`]), if any.
    pub damage: Option<String>,
}

/// Export the recording at `recording` into directory `dir` (created if missing). Errors name
/// the path and what is wrong with it: not readable, not an MCAP file (exit 2), nothing to
/// export (exit 2, or 4 with the damage named when damage hid it), the directory not creatable
/// or a file in it not writable (exit 2).
pub fn export_vtk(recording: &Path, dir: &Path) -> Result<ExportSummary, Failure> {
    let shown = recording.display();
    let bytes = std::fs::read(recording)
        .map_err(|e| Failure::rejected(format!("REC = {shown}: cannot read it: {e}")))?;
    let mut reader = RecordingReader::new(&bytes)
        .map_err(|e| Failure::rejected(format!("REC = {shown}: {e}")))?;
    let on_dir = |e: String| Failure::rejected(format!("--vtk = {}: {e}", dir.display()));
    let mut series =
        VtkSeries::create(dir).map_err(|e| on_dir(format!("cannot create the directory: {e}")))?;
    let mut summary = ExportSummary::default();
    let mut undecodable = 0usize;
    let mut first_error = None;
    let mut saw_grains = false;
    for item in reader.by_ref() {
        let RecordedItem::Message(m) = item else {
            continue;
        };
        let topic = m.channel.topic.as_str();
        let decoded = match topic {
            TOPIC_GRAINS => {
                saw_grains = true;
                decode_grains(&m.data).map(|grains| series.write_grains(&grains).map_err(on_dir))
            }
            TOPIC_FIELDS => {
                decode_fields(&m.data).map(|frame| series.write_fields(&frame).map_err(on_dir))
            }
            _ => continue,
        };
        match decoded {
            Ok(written) => written?,
            Err(e) => {
                undecodable += 1;
                first_error.get_or_insert_with(|| format!("{topic}: {e}"));
            }
        }
    }
    summary.damage = reader.damage_report();
    if let Some(e) = first_error {
        summary.notes.push(format!(
            "{shown}: {undecodable} messages could not be decoded and were left out (first: {e})"
        ));
    }
    if !saw_grains && summary.damage.is_none() {
        summary.notes.push(format!(
            "{shown}: no {TOPIC_GRAINS} channel (recorded by an lscd before it, or with no particle snapshots): no particle files"
        ));
    }
    summary.particles = series.particle_files();
    summary.fields = series.field_files();
    if summary.particles == 0 && summary.fields == 0 {
        return Err(match &summary.damage {
            Some(damage) => Failure::damaged(format!(
                "REC = {shown}: no {TOPIC_GRAINS} or {TOPIC_FIELDS} message could be read: {damage}"
            )),
            None => Failure::rejected(format!(
                "REC = {shown}: no {TOPIC_GRAINS} or {TOPIC_FIELDS} messages to export (is it a recording of `lscd run --record`?)"
            )),
        });
    }
    series.write_collections().map_err(on_dir)?;
    Ok(summary)
}
