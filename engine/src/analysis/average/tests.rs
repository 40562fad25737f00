use super::*;
use crate::analysis::fields::{Field, FieldSelection, SamplingOptions};
use crate::analysis::grid::GridSpec;
use crate::physics::{BodySet, SphereInit, SphereState};

/// The demo cell averaged over 4 steps, a batch closing at every sample: the average and
/// its state (every array filled).
fn demo_average() -> (RunningAverage, AveragingState) {
    use crate::scene::{BuildOptions, build, presets};
    let scene = presets::preset("demo")
        .unwrap_or_else(|known| panic!("demo not in {known:?}"))
        .scene;
    let built = build(&scene, BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = built.simulation;
    let batch = 0.99 * sim.dt();
    let mut avg =
        crate::analysis::all_fields_average(&scene, sim.as_ref(), 0.0, Some(1), Some(batch))
            .unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..4 {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        assert!(avg.observe(sim.as_ref()));
    }
    let state = avg.state();
    assert!(state.complete_batches >= 2 && !state.batch_statistics.mean.is_empty());
    (avg, state)
}

#[test]
fn averages_cut_short_in_a_checkpoint_are_refused_naming_the_array() {
    let (avg, state) = demo_average();
    type Cut = fn(&mut AveragingState);
    let cuts: [(&str, Cut); 8] = [
        ("averages.total.sum", |s| s.total.sum.truncate(3)),
        ("averages.batch.sum", |s| {
            s.batch.sum.pop();
        }),
        ("averages.batch_statistics.squared_deviations", |s| {
            s.batch_statistics.squared_deviations.truncate(1)
        }),
        ("averages.batch_statistics.count", |s| {
            s.batch_statistics.count.truncate(2)
        }),
        ("averages.scalar_batches[0]", |s| {
            s.scalar_batches[0].truncate(1)
        }),
        ("averages.batch_statistics.mean[0]", |s| {
            s.batch_statistics.mean[0] = f64::NAN
        }),
        ("averages.series.points[0]", |s| {
            s.series.points[0].truncate(1)
        }),
        ("averages.series.blocks_per_point", |s| {
            s.series.blocks_per_point = 3
        }),
    ];
    for (field, cut) in cuts {
        let mut bad = state.clone();
        cut(&mut bad);
        let mut a = avg.clone();
        // Before: accepted, and the next batch or standard error indexed out of bounds.
        let e = a.restore(bad).map(|()| a.averages()).expect_err(field);
        assert_eq!(e.field, field, "{e}");
    }
    let mut a = avg.clone();
    a.restore(state).expect("the intact state is taken");
    assert!(
        a.averages()
            .scalars
            .iter()
            .any(|s| s.standard_error.is_finite())
    );
}

#[test]
fn the_steady_state_check_tells_a_drift_from_noise() {
    let names = ["theta_x_band", "friction_coefficient_band"];
    // Alternating noise of ±0.01 about constants: steady.
    let noise: Vec<Vec<f64>> = (0..12)
        .map(|b| {
            let e = if b % 2 == 0 { 0.01 } else { -0.01 };
            vec![0.5 + e, 0.3 - e]
        })
        .collect();
    let st = SteadyState::check(&names, &noise);
    assert_eq!(st.verdict, SteadyVerdict::Steady, "{st:?}");
    assert_eq!(st.batches_per_half, 6);
    assert!(st.largest_drift < 1e-9, "{st:?}");
    // μ still rising through the window: drifting.
    let drift: Vec<Vec<f64>> = (0..12)
        .map(|b| {
            vec![
                0.5,
                0.3 + 0.01 * b as f64 + if b % 2 == 0 { 0.002 } else { -0.002 },
            ]
        })
        .collect();
    let st = SteadyState::check(&names, &drift);
    assert_eq!(st.verdict, SteadyVerdict::Drifting, "{st:?}");
    // θx is constant (no spread, no verdict of its own); μ drifts.
    assert_eq!(st.averages.len(), 1);
    assert_eq!(st.averages[0].name, "friction_coefficient_band");
    assert!(st.averages[0].drift > STEADY_STATE_LIMIT);
    // Too few batches: no verdict.
    assert_eq!(
        SteadyState::check(&names, &noise[..3]).verdict,
        SteadyVerdict::Unknown
    );
}

fn one_sphere(vx: f64) -> SphereState {
    let mut s = SphereState::default();
    s.push(SphereInit {
        position: [0.0, 0.5, 0.5],
        velocity: [vx, 0.0, 0.0],
        omega: [0.0; 3],
        radius: 0.1,
        density: 1000.0,
        material: 0,
        kinematic: false,
    });
    s
}

#[test]
fn batch_means_error_of_known_batches() {
    let grid = GridSpec {
        x_length: 1.0,
        y_range: [0.0, 1.0],
        z_range: [0.0, 1.0],
        cell_size: [1.0, 1.0],
        y_periodic: false,
    }
    .build()
    .unwrap_or_else(|e| panic!("{e}"));
    let grainer = CoarseGrainer::new(
        grid,
        FieldSelection::from_iter([Field::Velocity]),
        SamplingOptions::default(),
    );
    let settings = AveragingSettings {
        start_time: 0.0,
        end_time: f64::INFINITY,
        sample_every_steps: 1,
        batch_duration: 0.5,
    };
    let derive = DeriveSettings::for_particles(&one_sphere(0.0), &BodySet::default());
    let mut avg = RunningAverage::new(grainer, settings, derive).unwrap_or_else(|e| panic!("{e}"));
    assert!(avg.averages().cell_fields.is_empty());
    // Batch k (5 samples, 0.1 s apart) has v_x = k + 1; the fourth stays in progress.
    for k in 0..4 {
        for s in 0..5 {
            let t = 0.5 * k as f64 + 0.1 * s as f64;
            let state = one_sphere(k as f64 + 1.0);
            let sample = avg.grainer.sample(t, &state, &BodySet::default(), &[]);
            avg.add(sample);
        }
    }
    let a = avg.averages();
    assert_eq!(a.samples, 20);
    assert_eq!(a.complete_batches, 3);
    let v = a
        .cell_field("velocity_x")
        .unwrap_or_else(|| panic!("no velocity"));
    assert!((v.value[0] - 2.5).abs() < 1e-12, "{}", v.value[0]);
    // Batch values 1, 2, 3: s = 1, error 1/√3.
    assert!((v.standard_error[0] - 1.0 / 3f64.sqrt()).abs() < 1e-12);
    let vy = a
        .cell_field("velocity_y")
        .unwrap_or_else(|| panic!("no velocity"));
    assert_eq!(vy.standard_error[0], 0.0);
    assert!((a.averaged_time - 1.9).abs() < 1e-12);
    // Samples going back in time are refused; reset forgets everything.
    let stale = avg
        .grainer
        .sample(0.0, &one_sphere(9.0), &BodySet::default(), &[]);
    avg.add(stale);
    assert_eq!(avg.samples(), 20);
    avg.reset();
    assert_eq!(avg.samples(), 0);
    assert!(avg.averages().cell_fields.is_empty());
}

#[test]
fn json_has_the_documented_keys_and_nulls_for_undefined_values() {
    let grid = GridSpec {
        x_length: 1.0,
        y_range: [0.0, 1.0],
        z_range: [0.0, 1.0],
        cell_size: [0.5, 0.5],
        y_periodic: false,
    }
    .build()
    .unwrap_or_else(|e| panic!("{e}"));
    let grainer = CoarseGrainer::new(grid, FieldSelection::all(), SamplingOptions::default());
    let state = one_sphere(0.1);
    let derive = DeriveSettings::for_particles(&state, &BodySet::default());
    let mut avg = RunningAverage::new(grainer, AveragingSettings::default(), derive)
        .unwrap_or_else(|e| panic!("{e}"));
    let sample = avg.grainer.sample(0.0, &state, &BodySet::default(), &[]);
    avg.add(sample);
    let a = avg.averages();
    let text = a.to_json().unwrap_or_else(|e| panic!("{e}"));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    for key in [
        "grid",
        "requested",
        "computed",
        "settings",
        "derive",
        "samples",
        "complete_batches",
        "first_sample_time",
        "last_sample_time",
        "averaged_time",
        "last_sample",
        "cell_fields",
        "y_profiles",
        "z_profiles",
        "scalars",
        "batches",
        "autocorrelation",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["grid"]["y_edges"].as_array().map(|e| e.len()), Some(3));
    let names: Vec<&str> = v["cell_fields"]
        .as_array()
        .map(|f| f.iter().filter_map(|f| f["name"].as_str()).collect())
        .unwrap_or_default();
    for name in ["packing_fraction", "stress_xz", "shear_band", "theta_x"] {
        assert!(names.contains(&name), "{name} not in {names:?}");
    }
    // θx without bodies and errors after one sample are undefined: null.
    let theta = a.scalar("theta_x_mean").unwrap_or_else(|| panic!("no θx"));
    assert!(theta.value.is_nan());
    let theta_json = v["scalars"]
        .as_array()
        .and_then(|s| s.iter().find(|s| s["name"] == "theta_x_mean"))
        .cloned()
        .unwrap_or_default();
    assert!(theta_json["value"].is_null() && theta_json["standard_error"].is_null());
    assert!(
        a.summary()
            .contains("after 0.000 s of averaging (1 samples")
    );
}

#[test]
fn settings_are_checked() {
    let ok = AveragingSettings::default();
    assert!(ok.validate().is_ok());
    for bad in [
        AveragingSettings {
            sample_every_steps: 0,
            ..ok
        },
        AveragingSettings {
            batch_duration: 0.0,
            ..ok
        },
        AveragingSettings {
            end_time: -1.0,
            ..ok
        },
        AveragingSettings {
            start_time: f64::NAN,
            ..ok
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
}

/// A series fed `samples` samples 0.01 s apart whose block scalars are `value(block)`.
fn fed_series(samples: u64, value: impl Fn(u64) -> f64) -> series::ScalarSeries {
    let mut s = series::ScalarSeries::default();
    for k in 0..samples {
        let block = k / SERIES_BLOCK_SAMPLES;
        s.add(0.01 * k as f64, &[1.0], |_| vec![value(block), f64::NAN]);
    }
    s
}

#[test]
fn the_series_halves_at_its_cap_by_pair_averages_and_continues_alike_after_a_checkpoint() {
    let per_cap = SERIES_BLOCK_SAMPLES * SERIES_MAX_POINTS as u64;
    // One block short of the cap: every block its own point; the last sample completes the cap
    // and halves the series.
    let before = fed_series(per_cap - SERIES_BLOCK_SAMPLES, |b| b as f64);
    assert_eq!(before.points.len(), SERIES_MAX_POINTS - 1);
    let s = fed_series(per_cap, |b| b as f64);
    assert_eq!(s.points.len(), SERIES_MAX_POINTS / 2);
    assert_eq!(s.blocks_per_point, 2);
    assert_eq!(s.points[0][0], 0.5);
    assert_eq!(s.points[10][0], 20.5);
    assert!(s.points[0][1].is_nan(), "undefined stays undefined");
    // A sample spacing of 0.01 s: 4 per block, 2 blocks per point.
    let a = s.autocorrelation(&["x", "y"], 1.0);
    assert!((a.series_time_step - 0.08).abs() < 1e-9, "{a:?}");
    assert_eq!(a.samples_per_point, 8);
    assert_eq!(
        a.scalars[1].not_estimated,
        Some(CannotEstimate::TooFewPoints)
    );
    assert_eq!(a.scalars[1].undefined_points, SERIES_MAX_POINTS / 2);
    // Through a checkpoint's JSON mid-block and mid-point, then on: the same bits as straight on.
    let value = |b: u64| ((b * 7919) % 113) as f64 * 0.1;
    let mut straight = fed_series(per_cap + 6, value);
    let text = serde_json::to_string(&straight).unwrap_or_else(|e| panic!("{e}"));
    let mut resumed: series::ScalarSeries =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(resumed.check(1, 2), Ok(()));
    for k in per_cap + 6..per_cap + 100 {
        let block = k / SERIES_BLOCK_SAMPLES;
        for s in [&mut straight, &mut resumed] {
            s.add(0.01 * k as f64, &[1.0], |_| vec![value(block), f64::NAN]);
        }
    }
    assert_eq!(
        serde_json::to_string(&straight).ok(),
        serde_json::to_string(&resumed).ok()
    );
}

#[test]
fn the_autocorrelation_of_an_ar1_series_comes_out_in_seconds_with_the_batch_rule() {
    // φ = 0.8 block values (τ_int = 4.5 blocks of 4 samples 0.01 s apart = 0.18 s), 4000
    // blocks: τ_int within 4 of its standard errors, batches of 1 s too short
    // (10 τ_int = 1.8 s), of 2 s long enough.
    let x = autocorrelation::tests::ar1(0.8, 4000, 11);
    let s = fed_series(4 * x.len() as u64, |b| x[b as usize]);
    let a = s.autocorrelation(&["x", "y"], 1.0);
    let tau = &a.scalars[0];
    assert!(
        (tau.tau_int - 0.18).abs() < 4.0 * tau.tau_int_error,
        "{tau:?}"
    );
    assert!((tau.batch_duration_needed - 10.0 * tau.tau_int).abs() < 1e-12);
    assert_eq!(tau.batches_long_enough, Some(false));
    assert_eq!(a.batches_long_enough, Some(false));
    assert_eq!(a.limited_by, Some("x"));
    assert!((tau.effective_samples - 0.5 * a.series_duration / tau.tau_int).abs() < 1e-6);
    let a = s.autocorrelation(&["x", "y"], 2.0);
    assert_eq!(a.scalars[0].batches_long_enough, Some(true));
    // Too short: 20 points.
    let short = fed_series(80, |b| x[b as usize]);
    let a = short.autocorrelation(&["x", "y"], 1.0);
    assert!(a.scalars[0].tau_int.is_nan());
    assert_eq!(
        a.scalars[0].not_estimated,
        Some(CannotEstimate::TooFewPoints)
    );
    assert_eq!(a.batches_long_enough, None);
}
