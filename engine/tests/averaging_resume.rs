//! A running average continued from its checkpoint state (through JSON, as on disk) gives the
//! same averages, batch means, fine series and autocorrelation times, bit for bit, as the
//! uninterrupted one.

use lsc_engine::analysis::{AveragingState, all_fields_average};
use lsc_engine::scene::{BuildOptions, build, presets};

#[test]
fn an_average_resumed_from_its_state_matches_the_uninterrupted_one_series_included() {
    let scene = presets::preset("demo")
        .unwrap_or_else(|known| panic!("demo not in {known:?}"))
        .scene;
    let mut sim = build(&scene, BuildOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .simulation;
    // A sample every step, batches of 3 steps, the series' blocks of 4 samples: the checkpoint
    // after 10 steps falls inside a block and inside a batch.
    let batch = 2.99 * sim.dt();
    let average = |sim: &dyn lsc_engine::physics::Simulation| {
        all_fields_average(&scene, sim, 0.0, Some(1), Some(batch)).unwrap_or_else(|e| panic!("{e}"))
    };
    let (mut straight, mut interrupted) = (average(sim.as_ref()), average(sim.as_ref()));
    for _ in 0..10 {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        assert!(straight.observe(sim.as_ref()) && interrupted.observe(sim.as_ref()));
    }
    let text = serde_json::to_string(&interrupted.state()).unwrap_or_else(|e| panic!("{e}"));
    let state: AveragingState = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    let mut resumed = average(sim.as_ref());
    resumed.restore(state).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..26 {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        assert!(straight.observe(sim.as_ref()) && resumed.observe(sim.as_ref()));
    }
    let (a, b) = (straight.averages(), resumed.averages());
    assert_eq!(a.autocorrelation.points, 9, "{:?}", a.autocorrelation);
    assert!(a.complete_batches >= 10);
    assert_eq!(
        a.to_json().unwrap_or_else(|e| panic!("{e}")),
        b.to_json().unwrap_or_else(|e| panic!("{e}"))
    );
    assert_eq!(
        serde_json::to_string(&straight.state()).ok(),
        serde_json::to_string(&resumed.state()).ok()
    );
}
