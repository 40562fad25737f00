//! The run's events: numbered, published, recorded and logged at the level of their kind; and
//! the failures among them (a file that could not be written is remembered until it is).

use super::Loop;
use super::outlets::Outlets;
use crate::service::recorder::Record;
use lsc_engine::physics::StepStats;
use lsc_shared::protocol::{EventFrame, EventKind, FrameHeader, Text};
use lsc_shared::record::LogLevel;
use std::collections::BTreeMap;

/// The events published so far and the writes that failed.
pub(super) struct Events {
    /// Events published, this run's and those before a resume (the last event's number).
    pub(super) count: u64,
    /// Files the run could not write and has not written since (e.g. the disk is full): what
    /// (`checkpoint`, `final state`, `field averages`) → the error. Left at the end, the run
    /// ends with status 1.
    pub(super) failed_writes: BTreeMap<&'static str, String>,
}

impl Events {
    /// No event yet in this process; numbering continues after the `before` of a resumed run.
    pub(super) fn new(before: u64) -> Self {
        Self {
            count: before,
            failed_writes: BTreeMap::new(),
        }
    }

    /// Publish, record and log an event at `level`, numbered next, at the step and time of
    /// `stats`.
    pub(super) fn emit(&mut self, out: &mut Outlets, stats: &StepStats, event: Event) {
        let Event {
            level,
            kind,
            value,
            previous,
            text,
        } = event;
        self.count += 1;
        let frame = EventFrame {
            header: FrameHeader::new(self.count, stats.steps, stats.time),
            kind: kind.code(),
            reserved: 0,
            value,
            previous,
            text: Text::new(&text),
        };
        // Structured: journald / log collectors can filter on the event kind and times.
        macro_rules! log_event {
            ($log:ident) => {
                tracing::$log!(
                    event = kind.name(),
                    seq = self.count,
                    step = stats.steps,
                    sim_time_s = stats.time,
                    "{text}"
                )
            };
        }
        match level {
            LogLevel::Error => log_event!(error),
            LogLevel::Warning => log_event!(warn),
            LogLevel::Info => log_event!(info),
        }
        if let Some(live) = out.live.as_mut() {
            live.event(&frame);
        }
        // Events are never dropped: wait for room in the recorder's queue.
        out.record(Record::Event(Box::new(frame), level));
    }
}

/// One event to emit: its log level, kind, the values it carries and its text.
pub(super) struct Event {
    /// Level in the log and the recording.
    pub(super) level: LogLevel,
    /// Kind on the wire.
    pub(super) kind: EventKind,
    /// The value the event is about (NaN: none).
    pub(super) value: f64,
    /// The value before (NaN: none).
    pub(super) previous: f64,
    /// What happened, in words.
    pub(super) text: String,
}

impl Loop {
    /// Publish, record and log an event at the level of its kind ([`LogLevel::of`]).
    pub(super) fn emit(&mut self, kind: EventKind, value: f64, previous: f64, text: String) {
        let level = LogLevel::of(kind);
        self.emit_event(Event {
            level,
            kind,
            value,
            previous,
            text,
        });
    }

    /// Report a failure (a write, a service, a step of the run that could not be done): on the
    /// wire a warning event (the wire has no failure kind), in the recording's `/events` and the
    /// daemon's log at ERROR.
    pub(super) fn emit_failure(&mut self, text: String) {
        self.emit_event(Event {
            level: LogLevel::Error,
            kind: EventKind::Warning,
            value: f64::NAN,
            previous: f64::NAN,
            text,
        });
    }

    /// A file could not be written: a failure (a warning event, recorded and logged at ERROR),
    /// remembered until written again.
    pub(super) fn write_failed(&mut self, what: &'static str, error: String) {
        self.events.failed_writes.insert(what, error.clone());
        self.emit_failure(error);
    }

    fn emit_event(&mut self, event: Event) {
        let stats = self.run.sim.stats();
        self.events.emit(&mut self.out, &stats, event);
    }

    /// The first events of a run: started (or resumed), a forced time step beyond the
    /// stability limit, started paused.
    pub(super) fn announce_start(&mut self) {
        let stats = self.run.sim.stats();
        let text = match self.run.resumed_from_step {
            Some(step) => format!(
                "resumed \"{}\" from its checkpoint at step {step}, t = {:.6} s",
                self.run.scene.name, stats.time
            ),
            None => format!(
                "started \"{}\": {} spheres, dt = {} s, until {} s",
                self.run.scene.name,
                self.run.sim.sphere_count(),
                super::num(self.run.sim.dt()),
                self.run.scene.time.until
            ),
        };
        self.emit(EventKind::Started, f64::NAN, f64::NAN, text);
        let ts = self.timing.timestep;
        if ts.dt > ts.stability_limit {
            self.emit(
                EventKind::Warning,
                ts.dt,
                ts.stability_limit,
                format!(
                    "forced time step {} s is {:.2}x the stability limit {} s: a collision can gain energy in its one or two steps of contact without the guard seeing it (its energy test looks every 10 steps, its overlap test at 10 % of R)",
                    super::num(ts.dt),
                    ts.dt / ts.stability_limit,
                    super::num(ts.stability_limit)
                ),
            );
        }
        if self.phase.paused {
            self.emit(
                EventKind::Paused,
                f64::NAN,
                f64::NAN,
                "started paused".into(),
            );
        }
    }
}
