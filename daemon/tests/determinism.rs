//! Same scene, same seed, same thread count → same trajectory; and 1 vs 2 threads give the same
//! bits (fixed work chunks, fixed summation order).

use lsc_daemon::bench::bench_scene;
use lsc_daemon::scene::{BuildOptions, build};

/// Positions, velocities and spins of a frictional bed after `steps` steps, as raw bits.
fn trajectory_bits(threads: usize, steps: usize) -> (Vec<u64>, u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let scene = bench_scene(600);
        let mut sim = build(&scene, BuildOptions::default()).unwrap().simulation;
        for _ in 0..steps {
            sim.step().unwrap();
        }
        let st = sim.state();
        let mut bits = Vec::new();
        for i in 0..st.len() {
            for a in 0..3 {
                bits.push(st.position[i][a].to_bits());
                bits.push(st.velocity[i][a].to_bits());
                bits.push(st.omega[i][a].to_bits());
            }
        }
        (bits, sim.stats().neighbour_builds)
    })
}

#[test]
fn one_and_two_threads_give_bitwise_identical_trajectories() {
    // 3000 steps of a falling, colliding, frictional bed: many contacts and several list rebuilds
    // (so the carried tangential history is exercised too).
    let (one, builds) = trajectory_bits(1, 3000);
    let (two, _) = trajectory_bits(2, 3000);
    assert!(
        builds > 1,
        "the test must cross neighbour-list rebuilds ({builds})"
    );
    assert_eq!(one.len(), two.len());
    let differing = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} of {} values differ", one.len());
}

#[test]
fn the_same_run_twice_gives_the_same_bits() {
    assert_eq!(trajectory_bits(2, 500).0, trajectory_bits(2, 500).0);
}
