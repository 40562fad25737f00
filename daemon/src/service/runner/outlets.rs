//! Where the frames of a run go: the live ports (none when headless) and the recorder's queue
//! (none when not recording, or once the recorder has gone).

use crate::service::live::LivePorts;
use crate::service::recorder::Record;
use tokio::sync::mpsc::Sender;

/// The live ports and the recorder's queue of a run.
pub(super) struct Outlets {
    /// The publishers (`None`: headless).
    pub(super) live: Option<LivePorts>,
    /// Queue to the recorder (`None`: not recording, or the recorder stopped).
    pub(super) recorder: Option<Sender<Record>>,
}

impl Outlets {
    /// Whether anything is published or recorded.
    pub(super) fn any(&self) -> bool {
        self.live.is_some() || self.recorder.is_some()
    }

    /// Whether the run is recording.
    pub(super) fn recording(&self) -> bool {
        self.recorder.is_some()
    }

    /// Record `record`, waiting for room in the queue (events, status and averages are never
    /// dropped); a recorder that has gone is forgotten.
    pub(super) fn record(&mut self, record: Record) {
        if let Some(rec) = &self.recorder
            && rec.blocking_send(record).is_err()
        {
            self.recorder = None;
        }
    }

    /// Record `record` if the queue has room; false when it was dropped (particle snapshots
    /// are thinned when the recorder lags).
    pub(super) fn try_record(&mut self, record: Record) -> bool {
        match &self.recorder {
            Some(rec) => rec.try_send(record).is_ok(),
            None => true,
        }
    }
}
