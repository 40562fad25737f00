//! Same scene, same seed, same thread count → same trajectory; and 1 vs 2 threads give the same
//! bits (fixed work chunks, fixed summation order).

use lsc_daemon::scene::anchors::bench_scene;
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

#[test]
fn a_run_restored_from_a_snapshot_continues_bit_for_bit() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        let scene = bench_scene(600);
        let mut straight = build(&scene, BuildOptions::default()).unwrap().simulation;
        let mut first = build(&scene, BuildOptions::default()).unwrap().simulation;
        for _ in 0..1500 {
            straight.step().unwrap();
            first.step().unwrap();
        }
        // Through JSON, as a file on disk would be.
        let text = serde_json::to_string(&first.snapshot()).unwrap();
        let mut resumed = build(&scene, BuildOptions::default()).unwrap().simulation;
        resumed
            .restore(&serde_json::from_str(&text).unwrap())
            .unwrap();
        for _ in 0..1500 {
            straight.step().unwrap();
            resumed.step().unwrap();
        }
        assert_eq!(straight.stats().steps, resumed.stats().steps);
        let (a, b) = (straight.state(), resumed.state());
        for i in 0..a.len() {
            for k in 0..3 {
                assert_eq!(
                    a.position[i][k].to_bits(),
                    b.position[i][k].to_bits(),
                    "sphere {i}"
                );
                assert_eq!(
                    a.velocity[i][k].to_bits(),
                    b.velocity[i][k].to_bits(),
                    "sphere {i}"
                );
                assert_eq!(
                    a.omega[i][k].to_bits(),
                    b.omega[i][k].to_bits(),
                    "sphere {i}"
                );
            }
        }
        assert_eq!(straight.snapshot(), resumed.snapshot());
    });
}
