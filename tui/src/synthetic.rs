//! A synthetic shear cell: status, field and event frames shaped like the daemon's (a shear band
//! that narrows and aligns as time goes on, a surface depression over it), for the render tests,
//! the replay tests' fixture recording and trying the views without a daemon. Not physics: only
//! plausible numbers in the daemon's layout (the shared [`FieldsLayout`] and catalogue). Only with
//! the dev-only feature `test-support`.

use lsc_shared::fields::{CATALOGUE, FieldsFrame, FieldsLayout, index_of};
use lsc_shared::protocol::{
    EventFrame, EventKind, FieldsHeader, FrameHeader, RunState, StatusFrame, Text,
};
use lsc_shared::record::{
    CHANNELS, LogLevel, TOPIC_EVENTS, TOPIC_FIELDS, TOPIC_STATUS, encode_event, encode_fields,
    encode_status,
};
use statrs::function::erf::erf;
use std::collections::BTreeMap;
use std::path::Path;

/// Width of the synthetic cell along y, m.
pub(crate) const WIDTH_M: f64 = 0.05;
/// Fill height, m.
pub(crate) const HEIGHT_M: f64 = 0.03;
/// Shear velocity, m/s.
pub const WALL_VELOCITY_M_S: f64 = 0.05;
/// Simulated end time, s.
pub(crate) const END_TIME_S: f64 = 10.0;
/// Simulated time at which the walls start (the filling has settled), s.
pub(crate) const WALLS_START_S: f64 = 1.0;
/// Wall clock at which the synthetic daemon started, s since the epoch (2025-12-06 05:46:40 UTC).
pub const STARTED_UNIX_S: f64 = 1_765_000_000.0;
/// Where the synthetic daemon records and checkpoints (long, as under a home directory).
pub const RECORDING_PATH: &str = "/home/researcher/.local/state/lsc/demo-20251206-054640.mcap";
/// Its checkpoint.
pub const CHECKPOINT_PATH: &str =
    "/home/researcher/.local/state/lsc/demo-20251206-054640.checkpoint.json";
/// Its log.
pub const LOG_PATH: &str = "/home/researcher/.local/state/lsc/demo-20251206-054640.log";

/// Band width at simulated time `t`, m (wide at first, narrowing to 8 mm).
pub(crate) fn band_width_m(t: f64) -> f64 {
    let s = ((t - WALLS_START_S) / (END_TIME_S - WALLS_START_S)).clamp(0.0, 1.0);
    0.02 - 0.012 * s
}

/// The status at simulated time `t`.
pub fn status(t: f64, seq: u64) -> StatusFrame {
    let running = t >= WALLS_START_S;
    let state = if t >= END_TIME_S {
        RunState::Finished
    } else if running {
        RunState::Running
    } else {
        RunState::Filling
    };
    let averaged = (t - 2.0).max(0.0);
    let err = |e: f64| {
        if averaged > 1.0 {
            e / averaged.sqrt()
        } else {
            f64::NAN
        }
    };
    StatusFrame {
        header: FrameHeader::new(seq, (t / 2e-5) as u64, t),
        state: state.code(),
        pid: std::process::id(),
        threads: 2,
        recording: 1,
        dt_s: 2e-5,
        end_time_s: END_TIME_S,
        // A little noise on the rate and a decay of the filling's energy, for the sparklines.
        steps_per_second: 8100.0 + 300.0 * (3.0 * t).sin(),
        eta_s: (END_TIME_S - t).max(0.0) * 2.0e-5_f64.recip() / 8100.0,
        kinetic_energy_j: 3.1e-6 * (1.0 + 4.0 * (-t).exp()),
        max_overlap_fraction: 0.008,
        contacts: 21_004,
        spheres: 3_600,
        grains: 600,
        wall_velocity_m_s: if running { WALL_VELOCITY_M_S } else { 0.0 },
        target_wall_velocity_m_s: WALL_VELOCITY_M_S,
        averaging_from_s: 2.0,
        averaged_time_s: averaged,
        averaging_samples: (averaged * 100.0) as u64,
        theta_x_band_rad: if averaged > 0.0 { 0.5 } else { f64::NAN },
        theta_x_band_error_rad: err(0.03),
        packing_fraction_band: if averaged > 0.0 { 0.57 } else { f64::NAN },
        packing_fraction_band_error: err(0.004),
        friction_coefficient_band: if averaged > 0.0 { 0.41 } else { f64::NAN },
        friction_coefficient_band_error: err(0.02),
        status_rate_hz: 10.0,
        fields_rate_hz: 1.0,
        particles_rate_hz: 1.0,
        record_particles_rate_hz: 0.0,
        record_fields_rate_hz: 0.0,
        checkpoint_every_s: 0.0,
        last_checkpoint_step: 0,
        events: 0,
        scene: Text::new("demo"),
        started_unix_s: STARTED_UNIX_S,
        rate_window_s: 30.0,
        cpu_cores: 1.9,
        memory_bytes: 212_000_000,
        process_threads: 23,
        recording_bytes: (400_000.0 * t) as u64,
        free_disk_bytes: 48_300_000_000,
        last_checkpoint_unix_s: STARTED_UNIX_S + 60.0,
        recording_path: Text::new(RECORDING_PATH),
        checkpoint_path: Text::new(CHECKPOINT_PATH),
        log_path: Text::new(LOG_PATH),
        ..StatusFrame::default()
    }
}

/// The fields at simulated time `t` on a grid of `ny` × `nz` cells.
pub fn fields(t: f64, seq: u64, ny: usize, nz: usize) -> FieldsFrame {
    let header = FieldsHeader {
        header: FrameHeader::new(seq, (t / 2e-5) as u64, t),
        ny: ny as u32,
        nz: nz as u32,
        samples: (t * 100.0) as u64,
        complete_batches: (t as u64).saturating_sub(2),
        window_from_s: 2.0,
        averaged_time_s: (t - 2.0).max(0.0),
        x_length_m: 0.02,
    };
    let layout = FieldsLayout::of(&header);
    let mut data = vec![f32::NAN; layout.len()];
    let dy = WIDTH_M / ny as f64;
    let dz = 1.2 * HEIGHT_M / nz as f64;
    for (i, k) in layout.y_edges().enumerate() {
        data[k] = (-WIDTH_M / 2.0 + i as f64 * dy) as f32;
    }
    for (i, k) in layout.z_edges().enumerate() {
        data[k] = (i as f64 * dz) as f32;
    }
    let w = band_width_m(t);
    let sheared = ((t - WALLS_START_S) / 2.0).clamp(0.0, 1.0);
    let depression = 0.004 * sheared;
    let centre = |z: f64| 0.002 * z / HEIGHT_M;
    let surface = |y: f64| HEIGHT_M - depression * (-(y / w).powi(2)).exp();
    let set = |data: &mut Vec<f32>, name: &str, f: &dyn Fn(usize) -> (f64, f64)| {
        let (v, e) = layout.entry(index_of(name).expect("catalogue entry"));
        for (c, (vi, ei)) in v.zip(e).enumerate() {
            let (value, error) = f(c);
            data[vi] = value as f32;
            data[ei] = error as f32;
        }
    };
    let cell = |c: usize| {
        let (iy, iz) = (c % ny, c / ny);
        let y = -WIDTH_M / 2.0 + (iy as f64 + 0.5) * dy;
        let z = (iz as f64 + 0.5) * dz;
        (y, z)
    };
    let inside = |y: f64, z: f64| z < surface(y);
    let in_band = |y: f64, z: f64| (y - centre(z)).abs() < w / 2.0;
    let nan = f64::NAN;
    let field = |f: &dyn Fn(f64, f64) -> f64, c: usize| -> (f64, f64) {
        let (y, z) = cell(c);
        if inside(y, z) {
            let v = f(y, z);
            (v, 0.01 * v.abs())
        } else {
            (nan, nan)
        }
    };
    let v = WALL_VELOCITY_M_S * sheared;
    let vx = move |y: f64, z: f64| 0.5 * v * erf((y - centre(z)) / (0.5 * w));
    let phi = move |y: f64, z: f64| if in_band(y, z) { 0.56 } else { 0.62 } - 0.02 * z / HEIGHT_M;
    let theta = move |y: f64, z: f64| {
        let aligned = 0.5 - 0.3 * sheared * (-((y - centre(z)) / w).powi(2)).exp();
        aligned * std::f64::consts::PI
    };
    let pressure = move |y: f64, z: f64| 2500.0 * 9.81 * 0.6 * (surface(y) - z).max(0.0);
    set(&mut data, "packing_fraction", &|c| field(&phi, c));
    set(&mut data, "theta_x", &|c| field(&theta, c));
    set(&mut data, "stress_xx", &|c| {
        field(&move |y, z| 0.8 * pressure(y, z), c)
    });
    set(&mut data, "stress_yy", &|c| {
        field(&move |y, z| 1.1 * pressure(y, z), c)
    });
    set(&mut data, "stress_zz", &|c| {
        field(&move |y, z| 1.1 * pressure(y, z), c)
    });
    set(&mut data, "pressure", &|c| field(&pressure, c));
    set(&mut data, "shear_stress", &|c| {
        field(&move |y, z| 0.4 * pressure(y, z), c)
    });
    set(&mut data, "friction_coefficient", &|c| {
        field(&|_, _| 0.4, c)
    });
    set(&mut data, "strain_rate", &|c| {
        field(
            &move |y, z| v / w * (-((y - centre(z)) / (0.5 * w)).powi(2)).exp(),
            c,
        )
    });
    set(&mut data, "velocity_x", &|c| field(&vx, c));
    set(&mut data, "viscosity", &|c| field(&|_, _| 50.0, c));
    set(&mut data, "inertial_number", &|c| field(&|_, _| 0.01, c));
    set(&mut data, "shear_band", &|c| {
        field(&move |y, z| if in_band(y, z) { 1.0 } else { 0.0 }, c)
    });
    let y_of = |i: usize| -WIDTH_M / 2.0 + (i as f64 + 0.5) * dy;
    let z_of = |i: usize| (i as f64 + 0.5) * dz;
    set(&mut data, "theta_x_profile", &|i| {
        (theta(y_of(i), 0.5 * HEIGHT_M), 0.01)
    });
    set(&mut data, "surface_height", &|i| (surface(y_of(i)), 1e-4));
    set(&mut data, "band_centre", &|i| {
        if z_of(i) < HEIGHT_M && sheared > 0.0 {
            (centre(z_of(i)), 1e-4)
        } else {
            (nan, nan)
        }
    });
    set(&mut data, "band_width", &|i| {
        if z_of(i) < HEIGHT_M && sheared > 0.0 {
            (w, 1e-4)
        } else {
            (nan, nan)
        }
    });
    for (name, value) in [
        ("theta_x_mean", 0.45),
        ("theta_x_band", 0.3),
        ("theta_x_outside_band", 0.5),
        ("packing_fraction_band", 0.56),
        ("packing_fraction_outside_band", 0.62),
        ("friction_coefficient_band", 0.41),
        ("shear_stress_band", 120.0),
        ("pressure_band", 300.0),
        ("surface_depression_band", depression),
    ] {
        set(&mut data, name, &|_| (value, 0.01 * value));
    }
    debug_assert_eq!(CATALOGUE.len(), 26);
    FieldsFrame::new(header, data).expect("synthetic frame matches its layout")
}

/// An event at simulated time `t`.
pub fn event(seq: u64, t: f64, kind: EventKind, text: &str) -> EventFrame {
    EventFrame {
        header: FrameHeader::new(seq, (t / 2e-5) as u64, t),
        kind: kind.code(),
        reserved: 0,
        value: f64::NAN,
        previous: f64::NAN,
        text: Text::new(text),
    }
}

/// The events of the synthetic run, with their simulated times.
pub fn events() -> Vec<EventFrame> {
    vec![
        event(1, 0.0, EventKind::Started, "run started: scene demo"),
        event(
            2,
            WALLS_START_S,
            EventKind::WallsStarted,
            "filling settled: walls at ∓0.025 m/s",
        ),
        event(
            3,
            2.0,
            EventKind::AveragingWindow,
            "averaging window opened at 2.0 s",
        ),
        event(
            4,
            5.0,
            EventKind::Checkpoint,
            &format!("checkpoint (on request) at step 250000, t = 5.000000 s: {CHECKPOINT_PATH}"),
        ),
        event(
            5,
            6.0,
            EventKind::WallVelocity,
            "wall velocity 0.04 → 0.05 m/s (walls at ∓0.025 m/s)",
        ),
        event(
            6,
            END_TIME_S,
            EventKind::Finished,
            "reached the end time 10 s",
        ),
    ]
}

/// Write a recording of the synthetic run with the shared encoders: `seconds` of wall clock
/// holding the whole run (status at 10 Hz, fields at 1 Hz, the events), wall clock = sim time.
pub fn write_recording(path: &Path, ny: usize, nz: usize) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .create(std::io::BufWriter::new(file))
        .map_err(|e| e.to_string())?;
    let mut ids = BTreeMap::new();
    for c in CHANNELS {
        let schema = w
            .add_schema(c.schema, "jsonschema", c.schema_json.as_bytes())
            .map_err(|e| e.to_string())?;
        let id = w
            .add_channel(schema, c.topic, "json", &BTreeMap::new())
            .map_err(|e| e.to_string())?;
        ids.insert(c.topic, id);
    }
    let t0: u64 = 1_765_000_000_000_000_000;
    let mut seq = 0u32;
    let mut put = |w: &mut mcap::Writer<_>, topic: &str, t: f64, data: &[u8]| {
        seq += 1;
        let ns = t0 + (t * 1e9) as u64;
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ids[topic],
                sequence: seq,
                log_time: ns,
                publish_time: ns,
            },
            data,
        )
        .map_err(|e| e.to_string())
    };
    let mut events = events().into_iter().peekable();
    let steps = (END_TIME_S * 10.0) as u64;
    for i in 0..=steps {
        let t = i as f64 / 10.0;
        while let Some(e) = events.next_if(|e| e.header.sim_time_s <= t) {
            let ns = t0 + (e.header.sim_time_s * 1e9) as u64;
            put(
                &mut w,
                TOPIC_EVENTS,
                e.header.sim_time_s,
                &encode_event(&e, LogLevel::of(e.event_kind()), ns),
            )?;
        }
        put(&mut w, TOPIC_STATUS, t, &encode_status(&status(t, i + 1)))?;
        if i % 10 == 0 {
            let f = fields(t, i / 10 + 1, ny, nz);
            let ns = t0 + (t * 1e9) as u64;
            put(
                &mut w,
                TOPIC_FIELDS,
                t,
                &encode_fields(&f.header, &f.data, ns),
            )?;
        }
    }
    let mut meta = BTreeMap::new();
    meta.insert("daemon".to_string(), "synthetic".to_string());
    w.write_metadata(&mcap::records::Metadata {
        name: lsc_shared::record::METADATA_BUILD.to_string(),
        metadata: meta,
    })
    .map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())?;
    Ok(())
}
