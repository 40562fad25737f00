//! Same scene, same seed, same thread count → same trajectory; and 1 vs 2 threads give the same
//! bits (fixed work chunks, fixed summation order), also for beds the engine renumbers into
//! cell order (at least `RENUMBER_MIN_SPHERES`), whose order must not show outside.

use lsc_engine::physics::{RENUMBER_MIN_SPHERES, Simulation, SphereState};
use lsc_engine::scene::anchors::{bench_scene, rods_scene};
use lsc_engine::scene::{BuildOptions, build, listed_spheres, shuffled_order};

/// A bed small enough to stay in scene order.
const SMALL: usize = 600;
/// A bed the engine keeps in cell order.
const RENUMBERED: usize = 2 * RENUMBER_MIN_SPHERES;

/// Positions, velocities and spins of a frictional bed of `spheres` after `steps` steps, as raw
/// bits, and the list builds.
fn trajectory_bits(threads: usize, steps: usize, spheres: usize) -> (Vec<u64>, u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let scene = bench_scene(spheres);
        let mut sim = build(&scene, BuildOptions::default()).unwrap().simulation;
        for _ in 0..steps {
            sim.step().unwrap();
        }
        (state_bits(sim.state(), None), sim.stats().neighbour_builds)
    })
}

/// Positions, velocities and spins as raw bits, sphere `order[k]` as the k-th (all in order
/// when `None`).
fn state_bits(st: &SphereState, order: Option<&[usize]>) -> Vec<u64> {
    let all: Vec<usize> = (0..st.len()).collect();
    let mut bits = Vec::new();
    for &i in order.unwrap_or(&all) {
        for a in 0..3 {
            bits.push(st.position[i][a].to_bits());
            bits.push(st.velocity[i][a].to_bits());
            bits.push(st.omega[i][a].to_bits());
        }
    }
    bits
}

fn differing(a: &[u64], b: &[u64]) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(x, y)| x != y).count()
}

#[test]
fn one_and_two_threads_give_bitwise_identical_trajectories() {
    // 3000 steps of a falling, colliding, frictional bed: many contacts and several list rebuilds
    // (so the carried tangential history is exercised too), in scene order and renumbered.
    for spheres in [SMALL, RENUMBERED] {
        let (one, builds) = trajectory_bits(1, 3000, spheres);
        let (two, _) = trajectory_bits(2, 3000, spheres);
        assert!(
            builds > 1,
            "the test must cross neighbour-list rebuilds ({builds})"
        );
        let n = differing(&one, &two);
        assert_eq!(
            n,
            0,
            "{spheres} spheres: {n} of {} values differ",
            one.len()
        );
    }
}

#[test]
fn the_same_run_twice_gives_the_same_bits() {
    for spheres in [SMALL, RENUMBERED] {
        assert_eq!(
            trajectory_bits(2, 500, spheres).0,
            trajectory_bits(2, 500, spheres).0
        );
    }
}

#[test]
fn a_bed_listed_in_another_order_runs_the_same_bits() {
    // The engine's memory order depends on where the spheres are, not on how the scene lists
    // them: the same bed listed in a random order gives every sphere the same trajectory.
    let scene = bench_scene(RENUMBERED);
    let start = build(&scene, BuildOptions::default()).unwrap().simulation;
    let (state, dt) = (start.state().clone(), start.dt());
    let in_order: Vec<usize> = (0..state.len()).collect();
    let shuffled = shuffled_order(state.len(), 7);
    let run = |order: &[usize]| {
        let listed = listed_spheres(&scene, &state, order, dt);
        let options = BuildOptions {
            force_dt: true,
            ..BuildOptions::default()
        };
        let mut sim = build(&listed, options).unwrap().simulation;
        for _ in 0..2000 {
            sim.step().unwrap();
        }
        assert!(sim.stats().neighbour_builds > 1);
        sim
    };
    let (a, b) = (run(&in_order), run(&shuffled));
    // Sphere k of the shuffled listing is sphere shuffled[k] of the ordered one.
    let mut back = vec![0; shuffled.len()];
    for (k, &i) in shuffled.iter().enumerate() {
        back[i] = k;
    }
    let n = differing(
        &state_bits(a.state(), None),
        &state_bits(b.state(), Some(&back)),
    );
    assert_eq!(n, 0, "{n} values differ between the two listings");
    assert_eq!(a.stats().contacts, b.stats().contacts);
    assert_eq!(
        a.stats().kinetic_energy.to_bits(),
        b.stats().kinetic_energy.to_bits()
    );
}

/// Run `scene` straight for `before + after` steps and, beside it, `before` steps, a snapshot
/// through JSON, a fresh engine restored from it and `after` more: the two must agree bit for
/// bit, across a list build (where the engine renumbers) after the restore.
fn restored_run_continues_bit_for_bit(
    scene: &lsc_shared::scene::Scene,
    before: usize,
    after: usize,
) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        let mut straight = build(scene, BuildOptions::default()).unwrap().simulation;
        let mut first = build(scene, BuildOptions::default()).unwrap().simulation;
        for _ in 0..before {
            straight.step().unwrap();
            first.step().unwrap();
        }
        // Through JSON, as a file on disk would be.
        let text = serde_json::to_string(&first.snapshot()).unwrap();
        let mut resumed = build(scene, BuildOptions::default()).unwrap().simulation;
        resumed
            .restore(&serde_json::from_str(&text).unwrap())
            .unwrap();
        let builds = straight.stats().neighbour_builds;
        for _ in 0..after {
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
        assert!(
            straight.stats().neighbour_builds > builds,
            "the continued run must cross list builds (renumbering)"
        );
        assert_eq!(straight.snapshot(), resumed.snapshot());
        same_bodies(&*straight, &*resumed);
    });
}

fn same_bodies(a: &dyn Simulation, b: &dyn Simulation) {
    let (a, b) = (a.bodies(), b.bodies());
    assert_eq!(a.len(), b.len());
    assert_eq!(a.first_sphere, b.first_sphere);
    assert_eq!(a.offsets, b.offsets);
    assert_eq!(a.orientation, b.orientation);
}

#[test]
fn a_run_restored_from_a_snapshot_continues_bit_for_bit() {
    restored_run_continues_bit_for_bit(&bench_scene(SMALL), 100, 2900);
    restored_run_continues_bit_for_bit(&bench_scene(RENUMBERED), 100, 2900);
}

#[test]
fn a_renumbered_bed_of_rods_restored_from_a_snapshot_continues_bit_for_bit() {
    let scene = rods_scene().unwrap();
    restored_run_continues_bit_for_bit(&scene, 50, 1500);
}
