//! The run over time, for the sparklines: the statuses that moved the run on, thinned evenly so
//! that a long run fits in [`HISTORY_POINTS`] points. Fed by the app (live statuses) and sized
//! by the replay (the history it sends after a jump).

use lsc_shared::protocol::StatusFrame;

/// Points of history kept for the sparklines (one per status that moved the run on).
pub const HISTORY_POINTS: usize = 600;

/// What the history keeps of each status, in [`History::series`] order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, strum::VariantArray)]
pub enum Series {
    /// Kinetic energy, J.
    KineticEnergy,
    /// Steps per second.
    StepsPerSecond,
    /// θx in the band, rad.
    ThetaXBand,
    /// Its standard error, rad.
    ThetaXBandError,
    /// φ in the band.
    PackingFractionBand,
    /// Its standard error.
    PackingFractionBandError,
    /// μ in the band.
    FrictionBand,
    /// Its standard error.
    FrictionBandError,
}

/// The whole run at a glance, for the sparklines: points of the statuses that moved the run
/// on, thinned evenly (every other point dropped when full) so that the first and the last
/// status of a 19-hour run are both in it.
#[derive(Debug, Clone, Default)]
pub struct History {
    points: Vec<[f64; 8]>,
    /// Statuses per point.
    stride: u64,
    /// Statuses that moved the run on so far.
    seen: u64,
    /// Step of the last status taken.
    last_step: Option<u64>,
}

impl History {
    /// Add `s` unless the run has not moved since the last status taken (a rewind starts
    /// afresh).
    pub fn push(&mut self, s: &StatusFrame) {
        let step = s.header.step;
        match self.last_step {
            Some(last) if last == step => return,
            Some(last) if last > step => *self = Self::default(),
            _ => {}
        }
        self.last_step = Some(step);
        self.stride = self.stride.max(1);
        self.seen += 1;
        if !(self.seen - 1).is_multiple_of(self.stride) {
            return;
        }
        self.points.push([
            s.kinetic_energy_j,
            s.steps_per_second,
            s.theta_x_band_rad,
            s.theta_x_band_error_rad,
            s.packing_fraction_band,
            s.packing_fraction_band_error,
            s.friction_coefficient_band,
            s.friction_coefficient_band_error,
        ]);
        if self.points.len() >= HISTORY_POINTS {
            let kept: Vec<[f64; 8]> = self.points.iter().step_by(2).copied().collect();
            self.points = kept;
            self.stride *= 2;
        }
    }

    /// Points held.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True before the first point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// One quantity over the run, oldest first.
    pub fn series(&self, which: Series) -> Vec<f64> {
        self.points.iter().map(|p| p[which as usize]).collect()
    }
}
