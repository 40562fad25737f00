//! `lscd run --vtk-every SECONDS DIR`: VTK files of the run as it goes, for ParaView — every
//! grain (not thinned) as `particles_NNNNNN.vtp` and, where the run averages fields, the running
//! averages as `fields_NNNNNN.vtr`, at the start and then every SECONDS of simulated time, with
//! the collections rewritten after each (the files are those of `lsc export --vtk`:
//! `lsc_shared::vtk`).
//!
//! Written on the simulation thread between steps, at the first step at or after each multiple
//! of SECONDS (by simulated time: the same scene writes the same files at the same steps). A
//! file that cannot be written is an ERROR event and leaves the run incomplete (exit status 1);
//! the run goes on.

use super::frames::{fields_frame, grains_frame};
use lsc_engine::analysis::FieldAverages;
use lsc_engine::physics::Simulation;
use lsc_shared::fields::FieldsFrame;
use lsc_shared::protocol::FrameHeader;
use lsc_shared::vtk::VtkSeries;
use std::path::Path;

/// The VTK output of a run.
#[derive(Debug)]
pub struct VtkOutput {
    series: VtkSeries,
    /// Simulated seconds between files.
    every_s: f64,
    /// Simulated time of the next files, s.
    next_time_s: f64,
    /// Snapshots written so far by this run (numbers the frame headers).
    written: u64,
}

impl VtkOutput {
    /// Files every `every_s` simulated seconds into `dir` (created if missing), the first at
    /// `start_s`; a series already in `dir` goes on from there (what it lists from `start_s` on
    /// is superseded). The error says what is wrong with `dir`.
    pub fn open(dir: &Path, every_s: f64, start_s: f64) -> Result<Self, String> {
        let series = VtkSeries::resume(dir, start_s)
            .map_err(|e| format!("cannot write in the directory: {e}"))?;
        Ok(Self {
            series,
            every_s,
            next_time_s: start_s,
            written: 0,
        })
    }

    /// Whether files are due at simulated time `time_s`.
    pub fn due(&self, time_s: f64) -> bool {
        time_s >= self.next_time_s
    }

    /// Write the files of the state of `sim` now (every grain; the fields of `averages`, if
    /// any and sampled at least once) and the collections; the next files are due at the next multiple of the interval.
    /// The error names the file that could not be written.
    pub fn write(
        &mut self,
        sim: &dyn Simulation,
        wall_spheres: &std::ops::Range<usize>,
        averages: Option<&FieldAverages>,
    ) -> Result<(), String> {
        let stats = sim.stats();
        self.next_time_s = ((stats.time / self.every_s).floor() + 1.0) * self.every_s;
        self.written += 1;
        let header = FrameHeader::new(self.written, stats.steps, stats.time);
        self.series
            .write_grains(&grains_frame(sim, wall_spheres, usize::MAX, header))?;
        if let Some(averages) = averages.filter(|a| a.samples > 0) {
            let (h, data) = fields_frame(averages, header);
            let frame = FieldsFrame::new(h, data).map_err(|e| e.to_string())?;
            self.series.write_fields(&frame)?;
        }
        self.series.write_collections()
    }

    /// The run went back to simulated time `time_s` (a rewind): files from then on are
    /// superseded, the next are due at once.
    pub fn rewound_to(&mut self, time_s: f64) {
        self.series.truncate_from(time_s);
        self.next_time_s = time_s;
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        self.series.dir()
    }

    /// Particle files in the collection.
    pub fn particle_files(&self) -> usize {
        self.series.particle_files()
    }
}
