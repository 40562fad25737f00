//! Reading a checkpoint: that it is one (kind, format), what differs from the content as written
//! (checksum, scene digest), and every field against the range the run itself allows.

use super::digest::scene_edits;
use super::{
    CHECKPOINT_FORMAT, CHECKPOINT_KIND, Checkpoint, MAX_EVENTS, MAX_QUATERNION_NORM_ERROR,
    MAX_SEGMENT, ReadCheckpoint, UNCHECKED_CHECKPOINT_FORMAT,
};
use lsc_engine::physics::EngineSnapshot;
use lsc_shared::limits::{MAX_END_TIME_S, MAX_THREADS, check_checkpoint_every, check_stream_rate};
use std::path::Path;

impl Checkpoint {
    /// Read a checkpoint, check that it is one (kind, format), what differs from the content
    /// as written (checksum, scene digest) and every field ([`Checkpoint::validate`]). Errors
    /// start with the file's path and name the field, its value and what is allowed. An edited file is returned with
    /// its edits listed; the caller refuses it unless told to accept it.
    pub fn read(path: &Path) -> Result<ReadCheckpoint, String> {
        let at = |m: String| format!("{}: {m}", path.display());
        let text = std::fs::read_to_string(path).map_err(|e| at(format!("cannot read it: {e}")))?;
        let mut c: Checkpoint =
            serde_json::from_str(&text).map_err(|e| at(format!("not an lscd checkpoint: {e}")))?;
        if c.kind != CHECKPOINT_KIND {
            return Err(at(format!(
                "kind \"{}\": allowed \"{CHECKPOINT_KIND}\"",
                lsc_shared::format::clipped(&c.kind)
            )));
        }
        let mut edits = Vec::new();
        match c.format {
            CHECKPOINT_FORMAT => {
                let claimed = c.checksum.take();
                let actual = c.content_checksum().map_err(at)?;
                match claimed {
                    None => edits.push("checksum: missing (a format-2 checkpoint always carries one)".to_string()),
                    Some(claimed) if claimed != actual => edits.push(format!(
                        "checksum: the content's is {actual}, the file says {}: the file was edited or damaged",
                        lsc_shared::format::clipped(&claimed)
                    )),
                    Some(_) => {}
                }
                edits.extend(scene_edits(&c.scene_digest, &c.scene_toml));
            }
            UNCHECKED_CHECKPOINT_FORMAT => edits.push(format!(
                "format {UNCHECKED_CHECKPOINT_FORMAT} (written by lscd {}) has no checksum: nothing tells whether it was edited",
                lsc_shared::format::clipped(&c.version)
            )),
            other => {
                return Err(at(format!(
                    "format {other}: allowed {CHECKPOINT_FORMAT}, or {UNCHECKED_CHECKPOINT_FORMAT} with --accept-edited (written by lscd {})",
                    lsc_shared::format::clipped(&c.version)
                )));
            }
        }
        c.validate().map_err(at)?;
        Ok(ReadCheckpoint {
            checkpoint: c,
            edits,
        })
    }

    /// Check every field that does not need the scene against the range the run allows
    /// (control requests and the command line apply the same limits); the error names the
    /// field, its value and what is allowed. What needs the scene (array lengths, the time step
    /// of its materials, the averages' layout) is checked when it is restored.
    pub fn validate(&self) -> Result<(), String> {
        use lsc_shared::format::clipped;
        use lsc_shared::protocol::MAX_WALL_VELOCITY;
        let fail = |field: &str, value: String, allowed: String| {
            Err(format!("{field} = {value}: allowed {allowed}"))
        };
        lsc_shared::protocol::validate_daemon_name(&self.daemon).or_else(|_| {
            fail(
                "daemon",
                format!("\"{}\"", clipped(&self.daemon)),
                format!(
                    "a daemon name of 1 to {} letters, digits, '.', '_' or '-'",
                    lsc_shared::protocol::MAX_DAEMON_NAME
                ),
            )
        })?;
        let s = &self.snapshot;
        if !(s.dt.is_finite() && s.dt >= lsc_engine::scene::MIN_TIME_STEP) {
            return fail(
                "snapshot.dt",
                format!("{:?} s", s.dt),
                format!(
                    "a finite step of at least {:e} s",
                    lsc_engine::scene::MIN_TIME_STEP
                ),
            );
        }
        if !(self.until.is_finite() && self.until > 0.0 && self.until <= MAX_END_TIME_S) {
            return fail(
                "until",
                format!("{:?} s", self.until),
                format!("an end time above 0 and at most {MAX_END_TIME_S:e} s"),
            );
        }
        if !(s.start_time.is_finite() && s.start_time.abs() <= MAX_END_TIME_S) {
            return fail(
                "snapshot.start_time",
                format!("{:?} s", s.start_time),
                format!("a finite time within ±{MAX_END_TIME_S:e} s"),
            );
        }
        let expected_end = lsc_engine::physics::end_step(self.until, s.start_time, s.dt);
        if self.end_step.abs_diff(expected_end) > 1 {
            return fail(
                "end_step",
                self.end_step.to_string(),
                format!(
                    "the step of until = {} s from snapshot.start_time = {} s at dt = {:e} s: {expected_end} (±1)",
                    self.until, s.start_time, s.dt
                ),
            );
        }
        if s.steps > self.end_step {
            return fail(
                "snapshot.steps",
                s.steps.to_string(),
                format!("at most end_step = {}", self.end_step),
            );
        }
        let time = s.start_time + s.steps as f64 * s.dt;
        if !(time >= 0.0 && time <= self.until + s.dt) {
            return fail(
                "snapshot.start_time",
                format!("{:?} s", s.start_time),
                format!(
                    "a start time that puts the snapshot (start_time + steps × dt = {time:?} s) within 0 to until = {} s",
                    self.until
                ),
            );
        }
        if let Some(sch) = &self.schedule {
            let v = sch.shear_velocity;
            if !(v.is_finite() && v.abs() <= MAX_WALL_VELOCITY) {
                return fail(
                    "schedule.shear_velocity",
                    format!("{v:?} m/s"),
                    format!(
                        "a finite shear velocity within ±{MAX_WALL_VELOCITY} m/s (as lsc ctl set wall-velocity)"
                    ),
                );
            }
            if let Some(t) = sch.started_at
                && !(t.is_finite() && t >= 0.0 && t <= time)
            {
                return fail(
                    "schedule.started_at",
                    format!("{t:?} s"),
                    format!("null (still settling) or a time from 0 to the snapshot's {time:?} s"),
                );
            }
        }
        if let Some(t) = self.average_from
            && !(t.is_finite() && (0.0..=MAX_END_TIME_S).contains(&t))
        {
            return fail(
                "average_from",
                format!("{t:?} s"),
                format!("null or a time from 0 to {MAX_END_TIME_S:e} s"),
            );
        }
        if self.sample_every == Some(0) {
            return fail("sample_every", "0".into(), "null or at least 1 step".into());
        }
        if let Some(t) = self.batch_duration
            && !(t.is_finite() && t > 0.0)
        {
            return fail(
                "batch_duration",
                format!("{t:?} s"),
                "null or a finite number of seconds > 0".into(),
            );
        }
        check_checkpoint_every(self.checkpoint_every, s.dt).map_err(|allowed| {
            format!(
                "checkpoint_every = {:?} s: {allowed}",
                self.checkpoint_every
            )
        })?;
        let r = &self.rates;
        for (field, hz, status) in [
            ("rates.status_hz", r.status_hz, true),
            ("rates.fields_hz", r.fields_hz, false),
            ("rates.particles_hz", r.particles_hz, false),
            ("rates.record_particles_hz", r.record_particles_hz, false),
            ("rates.record_fields_hz", r.record_fields_hz, false),
        ] {
            check_stream_rate(hz, status)
                .map_err(|allowed| format!("{field} = {hz:?} Hz: {allowed}"))?;
        }
        if self.events > MAX_EVENTS {
            return fail(
                "events",
                self.events.to_string(),
                format!("at most {MAX_EVENTS}"),
            );
        }
        if !(1..=MAX_SEGMENT).contains(&self.segment) {
            return fail(
                "segment",
                self.segment.to_string(),
                format!("1 to {MAX_SEGMENT}"),
            );
        }
        if let Some(p) = &self.recording
            && p.as_os_str().is_empty()
        {
            return fail("recording", "\"\"".into(), "null or a file name".into());
        }
        if !(1..=MAX_THREADS).contains(&self.threads) {
            return fail(
                "threads",
                self.threads.to_string(),
                format!("1 to {MAX_THREADS} (as --threads)"),
            );
        }
        if let Some(ts) = &self.timestep {
            if ts.dt != s.dt {
                return fail(
                    "timestep.dt",
                    format!("{:?} s", ts.dt),
                    format!("the snapshot's step, snapshot.dt = {:?} s", s.dt),
                );
            }
            if !(ts.impact_speed.is_finite() && ts.impact_speed >= 0.0) {
                return fail(
                    "timestep.impact_speed",
                    format!("{:?} m/s", ts.impact_speed),
                    "a finite speed >= 0".into(),
                );
            }
        }
        self.until_error.check().map_err(|e| {
            format!(
                "until_error: {e}: allowed at most {} distinct headline averages with finite targets > 0",
                lsc_shared::protocol::MAX_ERROR_TARGETS
            )
        })?;
        check_snapshot_values(s)
    }
}

/// Every number of the engine state finite, orientations unit quaternions, the energies >= 0.
fn check_snapshot_values(s: &EngineSnapshot) -> Result<(), String> {
    let vectors: [(&str, &[lsc_engine::math::Vec3]); 12] = [
        ("snapshot.position", &s.position),
        ("snapshot.velocity", &s.velocity),
        ("snapshot.omega", &s.omega),
        ("snapshot.force", &s.force),
        ("snapshot.torque", &s.torque),
        ("snapshot.body_position", &s.body_position),
        ("snapshot.body_velocity", &s.body_velocity),
        ("snapshot.body_angular_momentum", &s.body_angular_momentum),
        ("snapshot.body_force", &s.body_force),
        ("snapshot.body_torque", &s.body_torque),
        ("snapshot.pair_spring", &s.pair_spring),
        ("snapshot.position_at_build", &s.position_at_build),
    ];
    for (field, values) in vectors
        .into_iter()
        .chain([("snapshot.plane_spring", &s.plane_spring[..])])
    {
        if let Some(k) = values.iter().position(|v| !lsc_engine::math::is_finite(*v)) {
            return Err(format!(
                "{field}[{k}] = {:?}: allowed finite numbers",
                values[k]
            ));
        }
    }
    for (k, q) in s.body_orientation.iter().enumerate() {
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs().is_nan() || (norm - 1.0).abs() > MAX_QUATERNION_NORM_ERROR {
            return Err(format!(
                "snapshot.body_orientation[{k}] = {q:?} (norm {norm:?}): allowed a unit quaternion (norm within {MAX_QUATERNION_NORM_ERROR:e} of 1)"
            ));
        }
    }
    for (k, e) in s.kinetic_energy.iter().enumerate() {
        if !(e.is_finite() && *e >= 0.0) {
            return Err(format!(
                "snapshot.kinetic_energy[{k}] = {e:?} J: allowed a finite energy >= 0"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{Rates, ScheduleState, scene_digest};
    use super::*;
    use std::os::unix::fs::PermissionsExt;
    use std::path::PathBuf;

    /// A checkpoint of the demo cell after 3 steps, as the runner writes it.
    fn demo_checkpoint() -> Checkpoint {
        use lsc_engine::scene::{BuildOptions, build, presets};
        let scene = presets::preset("demo")
            .unwrap_or_else(|known| panic!("demo not in {known:?}"))
            .scene;
        let built = build(&scene, BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let mut sim = built.simulation;
        for _ in 0..3 {
            sim.step().unwrap_or_else(|e| panic!("{e}"));
        }
        let scene_toml = scene.to_toml();
        let snapshot = sim.snapshot();
        Checkpoint {
            kind: CHECKPOINT_KIND.to_string(),
            format: CHECKPOINT_FORMAT,
            version: env!("CARGO_PKG_VERSION").to_string(),
            daemon: "demo".to_string(),
            scene_digest: scene_digest(&scene_toml),
            scene_toml,
            force_dt: false,
            until: scene.time.until,
            end_step: lsc_engine::physics::end_step(scene.time.until, 0.0, snapshot.dt),
            paused: false,
            schedule: Some(ScheduleState {
                shear_velocity: 0.1,
                started_at: None,
            }),
            average_from: None,
            sample_every: None,
            batch_duration: None,
            averages: None,
            checkpoint_every: 0.0,
            rates: Rates::default(),
            events: 3,
            recording: None,
            segment: 1,
            threads: 1,
            timestep: Some(built.timestep),
            average_auto: false,
            until_error: crate::args::ErrorGoals::default(),
            snapshot,
            halted_by: None,
            checksum: None,
        }
    }

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("lsc-checkpoint-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch directory");
        dir
    }

    #[test]
    fn a_written_checkpoint_reads_back_intact_for_its_owner_only() {
        let dir = scratch("intact");
        let path = dir.join("demo.checkpoint.json");
        let c = demo_checkpoint();
        c.write(&path, crate::service::state_files::DEFAULT_FILE_MODE)
            .expect("written");
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let read = Checkpoint::read(&path).expect("read");
        assert!(read.edits.is_empty(), "{:?}", read.edits);
        assert_eq!(read.checkpoint.snapshot, c.snapshot);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_flipped_digit_or_an_edited_scene_is_found_and_named() {
        let dir = scratch("edited");
        let path = dir.join("demo.checkpoint.json");
        let c = demo_checkpoint();
        c.write(&path, 0o600).expect("written");
        let text = std::fs::read_to_string(&path).unwrap();
        // One digit of the step count: the content no longer matches its checksum.
        let steps = format!("\"steps\":{}", c.snapshot.steps);
        assert!(text.contains(&steps));
        std::fs::write(&path, text.replace(&steps, "\"steps\":4")).unwrap();
        let edits = Checkpoint::read(&path).expect("valid fields").edits;
        assert_eq!(edits.len(), 1, "{edits:?}");
        assert!(
            edits[0].starts_with("checksum: the content's is sha256:"),
            "{edits:?}"
        );
        // The friction edited in the scene, the checksum made to match: the scene digest says
        // which key changed.
        let mut edited = c.clone();
        edited.scene_toml = c.scene_toml.replacen("friction = 0.3", "friction = 0.4", 1);
        assert_ne!(
            edited.scene_toml, c.scene_toml,
            "the demo has a friction of 0.3"
        );
        edited.write(&path, 0o600).expect("written");
        let edits = Checkpoint::read(&path).expect("valid fields").edits;
        assert_eq!(edits.len(), 1, "{edits:?}");
        assert_eq!(edits[0], "scene_toml: material.friction changed (now 0.4)");
        // A format-1 checkpoint carries no checksum: read as possibly edited.
        let mut old = c.clone();
        old.format = UNCHECKED_CHECKPOINT_FORMAT;
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        let edits = Checkpoint::read(&path).expect("valid fields").edits;
        assert!(
            edits[0].contains("format 1") && edits[0].contains("no checksum"),
            "{edits:?}"
        );
        old.format = 7;
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        let e = Checkpoint::read(&path).expect_err("unknown format");
        assert!(e.contains("format 7: allowed 2"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn every_field_is_checked_naming_field_value_and_range() {
        type Edit = fn(&mut Checkpoint);
        let cases: Vec<(&str, Edit)> = vec![
            (
                "rates.fields_hz = 1e-30 Hz: allowed 0 (off) or 1e-3 to 100 Hz",
                |c| c.rates.fields_hz = 1e-30,
            ),
            ("rates.status_hz = 0.0 Hz", |c| c.rates.status_hz = 0.0),
            ("rates.record_particles_hz = 1000.0 Hz", |c| {
                c.rates.record_particles_hz = 1e3
            }),
            (
                "snapshot.steps = 18446744073709551615: allowed at most end_step",
                |c| c.snapshot.steps = u64::MAX,
            ),
            ("end_step = 18446744073709551615", |c| c.end_step = u64::MAX),
            ("end_step = 0", |c| c.end_step = 0),
            ("snapshot.start_time = 1e300 s", |c| {
                c.snapshot.start_time = 1e300
            }),
            ("snapshot.start_time = -5.0 s", |c| {
                c.snapshot.start_time = -5.0;
                c.end_step = lsc_engine::physics::end_step(c.until, -5.0, c.snapshot.dt);
            }),
            ("schedule.started_at = 50.0 s", |c| {
                c.schedule = Some(ScheduleState {
                    shear_velocity: 0.1,
                    started_at: Some(50.0),
                })
            }),
            (
                "schedule.shear_velocity = 50.0 m/s: allowed a finite shear velocity within ±10 m/s",
                |c| {
                    c.schedule = Some(ScheduleState {
                        shear_velocity: 50.0,
                        started_at: None,
                    })
                },
            ),
            ("until = inf s", |c| c.until = f64::INFINITY),
            (
                "checkpoint_every = 1e-9 s: allowed 0 (off) or 7.7962e-3 s",
                |c| c.checkpoint_every = 1e-9,
            ),
            ("threads = 0: allowed 1 to 1024", |c| c.threads = 0),
            ("events = 18446744073709551615", |c| c.events = u64::MAX),
            ("segment = 4294967295", |c| c.segment = u32::MAX),
            ("sample_every = 0", |c| c.sample_every = Some(0)),
            ("batch_duration = -1.0 s", |c| c.batch_duration = Some(-1.0)),
            ("average_from = NaN s", |c| c.average_from = Some(f64::NAN)),
            ("timestep.dt = 1.0 s", |c| {
                if let Some(t) = c.timestep.as_mut() {
                    t.dt = 1.0
                }
            }),
            ("until_error: unknown average \"mu\"", |c| {
                c.until_error.0.push(crate::args::ErrorGoal {
                    name: "mu".into(),
                    target: 0.1,
                })
            }),
            ("snapshot.dt = 0.0 s", |c| c.snapshot.dt = 0.0),
            ("snapshot.velocity[2] = [inf, 0.0, 0.0]", |c| {
                c.snapshot.velocity[2][0] = f64::INFINITY
            }),
            ("snapshot.kinetic_energy[1] = -1.0 J", |c| {
                c.snapshot.kinetic_energy[1] = -1.0
            }),
            ("daemon = \"no/slash\"", |c| c.daemon = "no/slash".into()),
        ];
        let good = demo_checkpoint();
        good.validate().expect("the checkpoint as written is valid");
        for (message, edit) in cases {
            let mut c = good.clone();
            edit(&mut c);
            let e = c.validate().expect_err(message);
            assert!(e.starts_with(message), "{message}\n  got: {e}");
        }
    }
}
