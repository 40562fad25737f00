//! The daemon's progress line in the log.

use lsc_engine::physics::StepStats;

/// One progress line: simulated time, steps per second and the estimated time to `until`.
pub fn progress_line(
    stats: &StepStats,
    wall: f64,
    steps_at_start: u64,
    time_at_start: f64,
    until: f64,
) -> String {
    let steps = (stats.steps - steps_at_start) as f64;
    let rate = if wall > 0.0 { steps / wall } else { 0.0 };
    let sim_rate = (stats.time - time_at_start) / wall.max(1e-9);
    let eta = if sim_rate > 0.0 {
        (until - stats.time).max(0.0) / sim_rate
    } else {
        f64::INFINITY
    };
    format!(
        "t = {:.5} / {} s · step {} · {:.0} steps/s · ETA {} · KE {:.3e} J · {} contacts · max overlap {:.2} % R",
        stats.time,
        until,
        stats.steps,
        rate,
        lsc_shared::format::duration(eta),
        stats.kinetic_energy,
        stats.contacts,
        100.0 * stats.max_overlap.fraction
    )
}
