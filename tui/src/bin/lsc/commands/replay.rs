//! `lsc replay FILE.mcap [--speed S]`: a recording of `lscd run --record` with the views of a
//! live run, played at the pace of the run (×0.25 … ×16), with seeking.

use lsc_tui::app::{App, SourceKind};
use lsc_tui::event_loop;
use lsc_tui::failure::Failure;
use lsc_tui::palette::Palette;
use lsc_tui::source::{self, Recording, ReplaySource, SPEEDS};
use lsc_tui::view_options::ViewOptions;
use std::path::Path;

/// Replay the recording `file` from the start at `speed` until the user quits.
pub fn replay(file: &Path, speed: f64, view: &ViewOptions) -> Result<(), Failure> {
    if !SPEEDS.contains(&speed) {
        return Err(Failure::rejected(format!(
            "--speed = {speed}: allowed one of {}",
            SPEEDS.map(|s| s.to_string()).join(", ")
        )));
    }
    let recording = Recording::open(file).map_err(|e| Failure::rejected(format!("FILE = {e}")))?;
    let name = file.display().to_string();
    let app = App::new(
        SourceKind::Replay { file: name },
        Palette::detect(view.mono),
    );
    let handle = source::spawn(move || Ok(ReplaySource::new(recording, speed)));
    event_loop::interactive(app, handle, view)
        .map(|_| ())
        .map_err(Failure::other)
}
