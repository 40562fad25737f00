//! Publishing and recording at the run's rates: the status, the field averages and the particle
//! snapshots, each when its wall-clock period has passed; the progress line in the log and the
//! process sample every 2 s.

use super::Loop;
use super::process::{self, ProcessProbe, RateWindow};
use super::progress::progress_line;
use crate::service::frames::{fields_frame, grains_frame, particles_frame};
use crate::service::live::LivePorts;
use crate::service::recorder::{GRAINS_EVERY_SNAPSHOTS, Record};
use lsc_shared::protocol::{FrameHeader, StatusFrame};
use std::time::{Duration, Instant};

/// Most grains in one particles frame (thinned beyond).
pub const MAX_PUBLISHED_PARTICLES: usize = 20_000;

/// Longest period a rate may have, s (a century): beyond it a rate never comes due, and an
/// `Instant` plus a longer period may overflow (1e-19 Hz panicked the simulation thread).
const MAX_INTERVAL_S: f64 = 100.0 * 365.25 * 86_400.0;

/// The period of a rate of `hz`; `None` for 0 (off) and for rates so low that their period is
/// beyond [`MAX_INTERVAL_S`] (it would never come due anyway).
fn interval(hz: f64) -> Option<Duration> {
    if hz > 0.0 && 1.0 / hz <= MAX_INTERVAL_S {
        Duration::try_from_secs_f64(1.0 / hz).ok()
    } else {
        None
    }
}

/// When each output is next due, and the stepping rate the clock is looked at by.
struct Clock {
    status: Instant,
    fields: Instant,
    particles: Instant,
    record_particles: Instant,
    record_fields: Instant,
    progress: Instant,
    connections: Instant,
    rate_from: (Instant, u64),
    steps_per_second: f64,
    /// Steps between looks at the clock.
    stride: u64,
}

/// Where the run's start stands, for the progress line and the final rate.
pub(super) struct Start {
    /// Wall clock of the start of this process's run.
    pub(super) at: Instant,
    /// Step at the start.
    pub(super) steps: u64,
    /// Simulated time at the start, s.
    pub(super) time: f64,
    /// Wall clock of the start, s since the epoch.
    pub(super) unix_s: f64,
    /// Wall time spent not stepping (paused, halted, finished): left out of the final rate.
    pub(super) idle: Duration,
}

/// The publishing state of a run: the clocks of its rates, the frames' numbers and what was
/// last published or recorded.
pub(super) struct Publisher {
    clock: Clock,
    /// Numbers of the last status, fields and particles frames.
    status_seq: u64,
    fields_seq: u64,
    particles_seq: u64,
    /// Samples of the averages when they were last published and last recorded.
    fields_samples_published: u64,
    fields_samples_recorded: u64,
    /// Recorded particle snapshots left out because the recorder lagged.
    pub(super) dropped_particles: u64,
    /// Headline averages of the last fields publication: (value, standard error) of θx, φ and
    /// μ in the band, and the averaged time (s).
    pub(super) headline: ([(f64, f64); 3], f64),
    /// Steps per second over the last [`process::RATE_WINDOW`] of stepping (published, and the
    /// pace of the ETA and the error goals).
    pub(super) rate: RateWindow,
    /// CPU, memory, threads, recording size and free disk, sampled every 2 s.
    pub(super) probe: ProcessProbe,
    /// The daemon's log file, if its standard error is one.
    pub(super) log_path: String,
    /// While not stepping: the content of the last recorded status (without what changes by
    /// itself), so that only changes are recorded: an idle daemon's recording does not grow.
    last_recorded_status: Option<Vec<u8>>,
    /// Step of the last recorded particle snapshot (a paused run records it once).
    recorded_particles_step: Option<u64>,
    /// Particle snapshots recorded so far (`/grains` goes with every
    /// [`GRAINS_EVERY_SNAPSHOTS`]th, the first included).
    recorded_particle_snapshots: u64,
    /// The run's start.
    pub(super) start: Start,
}

impl Publisher {
    /// Everything due at once, from step `steps` at simulated time `time`.
    pub(super) fn new(steps: u64, time: f64) -> Self {
        let now = Instant::now();
        Self {
            clock: Clock {
                status: now,
                fields: now,
                particles: now,
                record_particles: now,
                record_fields: now,
                progress: now,
                connections: now,
                rate_from: (now, steps),
                steps_per_second: 0.0,
                stride: 1,
            },
            status_seq: 0,
            fields_seq: 0,
            particles_seq: 0,
            fields_samples_published: 0,
            fields_samples_recorded: 0,
            dropped_particles: 0,
            headline: ([(f64::NAN, f64::NAN); 3], 0.0),
            rate: RateWindow::default(),
            probe: ProcessProbe::default(),
            log_path: process::log_path()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            last_recorded_status: None,
            recorded_particles_step: None,
            recorded_particle_snapshots: 0,
            start: Start {
                at: now,
                steps,
                time,
                unix_s: process::unix_now(),
                idle: Duration::ZERO,
            },
        }
    }

    /// Steps between looks at the clock (about every 5 ms of stepping).
    pub(super) fn stride(&self) -> u64 {
        self.clock.stride
    }

    /// The number of the next status frame.
    pub(super) fn next_status_seq(&mut self) -> u64 {
        self.status_seq += 1;
        self.status_seq
    }

    /// The averages restarted: their samples count from 0 again.
    pub(super) fn averages_restarted(&mut self) {
        self.fields_samples_published = 0;
        self.fields_samples_recorded = 0;
        // The headline was of the old window.
        self.headline = ([(f64::NAN, f64::NAN); 3], 0.0);
    }

    /// Steps went back (a rewind): the headline is gone and the rate starts afresh.
    pub(super) fn rewound_to(&mut self, steps: u64) {
        self.averages_restarted();
        self.clock.rate_from = (Instant::now(), steps);
        self.clock.steps_per_second = 0.0;
        self.rate.clear();
    }

    /// Whether to record `frame`: always while `stepping`; otherwise (paused, halted, finished
    /// and lingering) only when it says something new (a state, a setting, an event count), so
    /// the last one recorded is the status until the next change and the one at the stop.
    fn status_worth_recording(&mut self, frame: &StatusFrame, stepping: bool) -> bool {
        if stepping {
            self.last_recorded_status = None;
            return true;
        }
        // What changes by itself is left out of the comparison.
        let mut content = *frame;
        content.header.seq = 0;
        content.cpu_cores = f64::NAN;
        content.memory_bytes = 0;
        content.process_threads = 0;
        content.recording_bytes = 0;
        content.free_disk_bytes = 0;
        let content = lsc_shared::record::encode_status(&content);
        let due = self.last_recorded_status.as_ref() != Some(&content);
        if due {
            self.last_recorded_status = Some(content);
        }
        due
    }
}

/// Whether the period `step` of a clock has come at `now`; then the clock's next time is set.
fn due(next: &mut Instant, now: Instant, step: Duration) -> bool {
    let due = now >= *next;
    if due {
        *next = now + step;
    }
    due
}

impl Loop {
    /// Publish (and record) whatever is due by the clock; `force` publishes the status now.
    pub(super) fn publish_due(&mut self, force: bool) {
        let now = Instant::now();
        self.measure_rate(now);
        let clock = &mut self.publisher.clock;
        if now >= clock.progress {
            clock.progress = now + Duration::from_secs(2);
            self.every_two_seconds(now);
        }
        if !self.out.any() {
            return;
        }
        let clock = &mut self.publisher.clock;
        if now >= clock.connections {
            // New subscribers get the history (last status and fields, recent events) soon.
            clock.connections = now + Duration::from_millis(250);
            if let Some(live) = self.out.live.as_mut() {
                live.update_connections();
            }
        }
        let rates = self.run.rates;
        let live_due = self.out.live.is_some()
            && interval(rates.fields_hz).is_some_and(|step| due(&mut clock.fields, now, step));
        let record_due = self.out.recording()
            && interval(rates.record_fields_hz)
                .is_some_and(|step| due(&mut clock.record_fields, now, step));
        if live_due || record_due {
            self.publish_fields(live_due, record_due);
        }
        if let Some(step) = interval(rates.particles_hz)
            && now >= self.publisher.clock.particles
            && self.out.live.is_some()
        {
            self.publisher.clock.particles = now + step;
            self.publish_particles();
        }
        let steps = self.run.sim.stats().steps;
        if let Some(step) = interval(rates.record_particles_hz)
            && now >= self.publisher.clock.record_particles
            && self.out.recording()
            && self.publisher.recorded_particles_step != Some(steps)
        {
            self.publisher.clock.record_particles = now + step;
            self.record_particles(steps);
        }
        if let Some(step) = interval(rates.status_hz)
            && (force || now >= self.publisher.clock.status)
        {
            self.publisher.clock.status = now + step;
            self.publish_status();
        }
    }

    /// Steps per second over the last status interval, and how often to look at the clock.
    fn measure_rate(&mut self, now: Instant) {
        let stepping = self.phase.is_stepping();
        let steps = self.run.sim.stats().steps;
        let p = &mut self.publisher;
        let (t0, n0) = p.clock.rate_from;
        let elapsed = now.duration_since(t0).as_secs_f64();
        if elapsed >= 0.5 {
            if stepping {
                p.rate.sample(now, steps);
            } else {
                p.rate.clear();
            }
            p.clock.steps_per_second = (steps.saturating_sub(n0)) as f64 / elapsed;
            p.clock.rate_from = (now, steps);
            // Look at the clock about every 5 ms of stepping: every step of a large scene, every
            // 64th of a small fast one.
            p.clock.stride = ((p.clock.steps_per_second / 200.0) as u64).clamp(1, 64);
        }
    }

    /// The refusals' summary, the process sample, dead clients cleaned up, the progress line.
    fn every_two_seconds(&mut self, now: Instant) {
        self.floods.summarise_refusals_due(false);
        self.sample_process();
        // Clean up after clients that died.
        if let Some(live) = self.out.live.as_mut() {
            live.cleanup_dead_nodes();
        }
        if self.phase.is_stepping() {
            let start = &self.publisher.start;
            let wall = now.duration_since(start.at).as_secs_f64();
            tracing::info!(
                "{}",
                progress_line(
                    &self.run.sim.stats(),
                    wall,
                    start.steps,
                    start.time,
                    self.run.scene.time.until
                )
            );
        }
    }

    /// Publish the status frame, and record it when worth it.
    fn publish_status(&mut self) {
        let frame = self.status();
        if let Some(live) = self.out.live.as_mut() {
            live.status(&frame);
        }
        let stepping = self.phase.is_stepping();
        if self.out.recording() && self.publisher.status_worth_recording(&frame, stepping) {
            self.out.record(Record::Status(Box::new(frame)));
        }
    }

    /// Publish the grains (and, for the clients that subscribe to them, their subspheres).
    fn publish_particles(&mut self) {
        self.publisher.particles_seq += 1;
        let (h, d) = self.particles();
        // The grains with their subspheres, in the particles frame's place, for the clients
        // that subscribe to them (built only then).
        let grains = self
            .out
            .live
            .as_ref()
            .is_some_and(LivePorts::wants_grains)
            .then(|| self.grains(h.header).to_frame());
        if let Some(live) = self.out.live.as_mut() {
            live.particles(&h, &d);
            if let Some((gh, gd)) = grains {
                live.grains(&gh, &gd);
            }
        }
    }

    /// Record a particle snapshot at step `steps` (with its grains every
    /// [`GRAINS_EVERY_SNAPSHOTS`]th); dropped when the recorder lags.
    fn record_particles(&mut self, steps: u64) {
        // A run that does not step records its grains once, not every period.
        self.publisher.recorded_particles_step = Some(steps);
        let (h, d) = self.particles();
        let grains = self
            .publisher
            .recorded_particle_snapshots
            .is_multiple_of(GRAINS_EVERY_SNAPSHOTS)
            .then(|| Box::new(self.grains(h.header)));
        self.publisher.recorded_particle_snapshots += 1;
        // Snapshots may be thinned when the recorder lags; averages and events never are.
        if !self.out.try_record(Record::Particles(h, d, grains)) {
            self.publisher.dropped_particles += 1;
        }
    }

    /// Sample the process (CPU, memory, threads) and the files (recording size, free disk).
    pub(super) fn sample_process(&mut self) {
        let recording = self.run.files.recording.as_ref().map(|(p, _)| p.as_path());
        self.publisher
            .probe
            .sample(recording, &self.run.files.checkpoint);
    }

    /// The grains now, thinned, numbered with the particles stream's last seq.
    fn particles(&self) -> (lsc_shared::protocol::ParticlesHeader, Vec<f32>) {
        let s = self.run.sim.stats();
        particles_frame(
            self.run.sim.as_ref(),
            &self.run.wall_spheres,
            MAX_PUBLISHED_PARTICLES,
            FrameHeader::new(self.publisher.particles_seq, s.steps, s.time),
        )
    }

    /// The grains of the particles snapshot with `header` (the same grains) with their
    /// subspheres, for the recording's `/grains`; built only when a snapshot is recorded.
    fn grains(&self, header: FrameHeader) -> lsc_shared::record::GrainsSnapshot {
        grains_frame(
            self.run.sim.as_ref(),
            &self.run.wall_spheres,
            MAX_PUBLISHED_PARTICLES,
            header,
        )
    }

    /// Publish (`live`) and record (`record`) the current averages, where they have new samples
    /// since the last time (late subscribers get the last frame from the history).
    pub(super) fn publish_fields(&mut self, live: bool, record: bool) {
        let Some(a) = &self.averaging.averages else {
            return;
        };
        let p = &mut self.publisher;
        let samples = a.samples();
        let live = live && samples != p.fields_samples_published;
        let record = record && samples != p.fields_samples_recorded;
        if samples == 0 || !(live || record) {
            return;
        }
        if live {
            p.fields_samples_published = samples;
        }
        if record {
            p.fields_samples_recorded = samples;
        }
        p.fields_seq += 1;
        let s = self.run.sim.stats();
        let averages = a.averages();
        let scalar = |name: &str| {
            averages
                .scalar(name)
                .map(|v| (v.value, v.standard_error))
                .unwrap_or((f64::NAN, f64::NAN))
        };
        p.headline = (
            [
                scalar("theta_x_band"),
                scalar("packing_fraction_band"),
                scalar("friction_coefficient_band"),
            ],
            averages.averaged_time,
        );
        self.goals.steady_state = super::goals::steady_state_code(&averages.steady_state);
        let (h, d) = fields_frame(&averages, FrameHeader::new(p.fields_seq, s.steps, s.time));
        if live && let Some(ports) = self.out.live.as_mut() {
            ports.fields(&h, &d);
        }
        if record {
            self.out.record(Record::Fields(h, d));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_of_any_size_give_a_period_or_none_without_panicking() {
        assert_eq!(interval(10.0), Some(Duration::from_millis(100)));
        assert_eq!(interval(0.0), None);
        assert_eq!(interval(-1.0), None);
        assert_eq!(interval(f64::NAN), None);
        // A period beyond what a Duration holds: never due.
        assert_eq!(interval(1e-30), None);
        // Found by the control fuzz suite: a period that fits a Duration but not an Instant.
        assert_eq!(interval(1e-19), None);
        assert!(interval(1e-9).is_some());
        assert_eq!(interval(1e-12), None);
    }
}
