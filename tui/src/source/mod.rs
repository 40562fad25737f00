//! Where the frames come from: a live daemon ([`LiveSource`], iceoryx2) or a recording
//! ([`ReplaySource`], MCAP). Both implement [`Source`] and produce the same [`Update`]s, so every
//! view works on both.
//!
//! A source runs on its own thread ([`spawn`]; iceoryx2 ports are not `Send`), takes
//! [`SourceCommand`]s from the client and forwards its updates into a tokio channel.

mod live;
mod replay;

pub use live::LiveSource;
pub use replay::{Recording, ReplaySource, SPEEDS};

use lsc_shared::fields::FieldsFrame;
use lsc_shared::protocol::{
    ControlReply, ControlRequest, EventFrame, ParticlesHeader, StatusFrame,
};
use std::sync::mpsc;
use std::time::Duration;
use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};

/// What a source reports.
#[derive(Debug, Clone, PartialEq)]
pub enum Update {
    /// The latest status (boxed: it is the largest update by far).
    Status(Box<StatusFrame>),
    /// Replay, after a jump: an earlier status, for the sparklines' history only (no events,
    /// no bell, not shown as the latest).
    History(Box<StatusFrame>),
    /// The latest field averages.
    Fields(Box<FieldsFrame>),
    /// The latest particle frame (its header; the views show counts only).
    Particles(ParticlesHeader),
    /// An event of the run.
    Event(EventFrame),
    /// The connection to the daemon came up (true) or was lost (false), with a reason.
    Link {
        /// Connected.
        up: bool,
        /// What happened, in words.
        reason: String,
    },
    /// The answer to a control request (or why there was none).
    Reply {
        /// The request.
        request: ControlRequest,
        /// The daemon's reply, or the failure.
        outcome: Result<ControlReply, String>,
    },
    /// Replay: the recording's timeline (once, at the start).
    Timeline(Timeline),
    /// Replay: where the player is.
    Position(Position),
    /// Replay: the player jumped; forget the frames held so far (the ones at the new position
    /// follow).
    Reset,
    /// Something the user should know that is not an event of the run.
    Note(String),
}

/// The timeline of a recording (times from its first message, s, wall clock of the run).
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    /// The recording's file name.
    pub file: String,
    /// Daemon and scene names (from the recording's metadata or status).
    pub daemon: String,
    /// Length, s.
    pub duration_s: f64,
    /// When each event happened, s, and whether it was a warning.
    pub events: Vec<(f64, bool)>,
}

/// Where a replay is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// Time from the start of the recording, s.
    pub at_s: f64,
    /// Playing (not paused).
    pub playing: bool,
    /// Playback speed (1 = the pace of the run).
    pub speed: f64,
}

/// What the client asks of a source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SourceCommand {
    /// Live: send a control request (the reply comes back as [`Update::Reply`]).
    Control(ControlRequest),
    /// Replay: play or pause.
    TogglePlay,
    /// Replay: jump by this many seconds.
    SeekBy(f64),
    /// Replay: jump to the start (false) or the end (true).
    SeekEnd(bool),
    /// Replay: jump to the next (true) or previous (false) event.
    SeekEvent(bool),
    /// Replay: the next faster (true) or slower (false) speed.
    Speed(bool),
}

/// A source of frames, driven by its thread.
pub trait Source {
    /// Wait up to `timeout` for new data and return what arrived.
    fn poll(&mut self, timeout: Duration) -> Vec<Update>;
    /// Carry out a command; its outcome is returned as updates.
    fn command(&mut self, command: SourceCommand) -> Vec<Update>;
}

/// The client's end of a source running on its thread.
pub struct SourceHandle {
    /// Updates from the source.
    pub updates: UnboundedReceiver<Update>,
    commands: mpsc::Sender<SourceCommand>,
}

impl SourceHandle {
    /// Pass a command to the source (ignored once the source ended).
    pub fn send(&self, command: SourceCommand) {
        let _ = self.commands.send(command);
    }

    /// A handle fed by the caller (tests, and sources run elsewhere).
    pub fn channel() -> (Self, UnboundedSender<Update>, mpsc::Receiver<SourceCommand>) {
        let (tx, rx) = unbounded_channel();
        let (ctx, crx) = mpsc::channel();
        (
            Self {
                updates: rx,
                commands: ctx,
            },
            tx,
            crx,
        )
    }
}

/// How long a source thread waits for data before looking at commands again.
const POLL_INTERVAL: Duration = Duration::from_millis(50);

/// Run the source made by `make` on a new thread (made there: its ports stay on that thread).
/// The thread ends when the handle is dropped. If `make` fails, its message arrives as a
/// [`Update::Note`] and the channel closes.
pub fn spawn<S, F>(make: F) -> SourceHandle
where
    S: Source,
    F: FnOnce() -> Result<S, String> + Send + 'static,
{
    let (handle, tx, commands) = SourceHandle::channel();
    std::thread::Builder::new()
        .name("lsc-source".into())
        .spawn(move || {
            let mut source = match make() {
                Ok(s) => s,
                Err(e) => {
                    let _ = tx.send(Update::Note(e));
                    return;
                }
            };
            loop {
                loop {
                    match commands.try_recv() {
                        Ok(c) => {
                            for u in source.command(c) {
                                if tx.send(u).is_err() {
                                    return;
                                }
                            }
                        }
                        Err(mpsc::TryRecvError::Empty) => break,
                        Err(mpsc::TryRecvError::Disconnected) => return,
                    }
                }
                for u in source.poll(POLL_INTERVAL) {
                    if tx.send(u).is_err() {
                        return;
                    }
                }
                if tx.is_closed() {
                    return;
                }
            }
        })
        .expect("start the source thread");
    handle
}
