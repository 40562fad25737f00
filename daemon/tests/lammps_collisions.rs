//! Two-sphere collisions of the paper's grains in the engine and in LAMMPS (`pair_style
//! granular` with our law mapped onto it, see docs/lammps.md): restitution and contact durations
//! agree within 0.5 % in every case; the oblique tangential results differ only by LAMMPS's
//! contact-point velocity arm. Runs only where `lmp` is installed (else reported ignored).

use lsc_daemon::crosscheck::arm::{VelocityArm, run_with_arm};
use lsc_daemon::crosscheck::collision::{Comparison, CrossCase, cases, relative_difference};

/// Steps per elastic Hertz contact time of the comparison.
const STEPS_PER_CONTACT: f64 = 2000.0;

/// Largest relative differences (normal: restitution and both durations; tangential: tangential
/// restitution and rebound spin) over `cases` at `steps_per_contact`, the table printed.
fn compare(cases: &[CrossCase], steps_per_contact: f64) -> (f64, f64) {
    let (mut normal, mut tangential): (f64, f64) = (0.0, 0.0);
    for &case in cases {
        let c = Comparison::run(case, steps_per_contact).expect("both codes run the collision");
        println!("{c}");
        normal = normal.max(c.worst_normal());
        if case.angle_degrees > 0.0 {
            let (e, l) = (&c.engine, &c.lammps);
            for (a, b) in [
                (e.tangential_ratio, l.tangential_ratio),
                (e.spin_times_radius, l.spin_times_radius),
            ] {
                tangential = tangential.max(relative_difference(a, b).abs());
            }
        }
    }
    (normal, tangential)
}

#[test]
#[cfg_attr(not(has_lmp), ignore = "lmp (Debian package lammps) not found")]
fn engine_and_lammps_agree_on_two_sphere_collisions() {
    let (normal, tangential) = compare(&cases(), STEPS_PER_CONTACT);
    assert!(normal < 5e-3, "restitution/duration differ by {normal:.2e}");
    // The contact-point arm (next test) moves the 30° results at 1 m/s by up to 0.9 %.
    assert!(
        tangential < 1.5e-2,
        "tangential results differ by {tangential:.2e}"
    );
}

/// Our law integrated with LAMMPS's full-radius contact-point velocity lands on LAMMPS's
/// tangential restitution and spin; with ours, on the engine's.
#[test]
#[cfg_attr(not(has_lmp), ignore = "lmp (Debian package lammps) not found")]
fn the_oblique_difference_is_lammpss_contact_point_velocity() {
    for wall_target in [false, true] {
        let case = CrossCase {
            speed: 1.0,
            angle_degrees: 30.0,
            wall_target,
        };
        let cmp = Comparison::run(case, STEPS_PER_CONTACT).expect("both codes run");
        let c = case.collision(STEPS_PER_CONTACT);
        let ours = run_with_arm(&c, VelocityArm::ContactPoint).expect("integrates");
        let full = run_with_arm(&c, VelocityArm::FullRadius).expect("integrates");
        let spin = |a: f64, b: f64| relative_difference(a, b).abs();
        println!(
            "{case}: spin engine {:.6e} ours-arm {:.6e} | LAMMPS {:.6e} full-radius {:.6e}; \
             e_t engine {:.6} ours-arm {:.6} | LAMMPS {:.6} full-radius {:.6}",
            cmp.engine.spin_times_radius,
            ours.spin_times_radius,
            cmp.lammps.spin_times_radius,
            full.spin_times_radius,
            cmp.engine.tangential_ratio,
            ours.tangential_ratio,
            cmp.lammps.tangential_ratio,
            full.tangential_ratio,
        );
        let gap = spin(cmp.engine.spin_times_radius, cmp.lammps.spin_times_radius);
        assert!(spin(ours.spin_times_radius, cmp.engine.spin_times_radius) < 0.05 * gap);
        assert!(spin(full.spin_times_radius, cmp.lammps.spin_times_radius) < 0.05 * gap);
        let gap = spin(cmp.engine.tangential_ratio, cmp.lammps.tangential_ratio);
        assert!(spin(ours.tangential_ratio, cmp.engine.tangential_ratio) < 0.05 * gap);
        assert!(spin(full.tangential_ratio, cmp.lammps.tangential_ratio) < 0.05 * gap);
    }
}

/// The comparison at half the step (4000 steps per contact time): the same agreement, so the
/// numbers above are converged. Slow (about a minute): run with `-- --ignored`.
#[test]
#[ignore = "convergence check at half the step, about a minute: run with -- --ignored"]
fn the_comparison_holds_at_half_the_step() {
    let (normal, tangential) = compare(&cases(), 2.0 * STEPS_PER_CONTACT);
    assert!(normal < 5e-3, "restitution/duration differ by {normal:.2e}");
    assert!(
        tangential < 1.5e-2,
        "tangential results differ by {tangential:.2e}"
    );
}

/// `lscd export --lammps` of two tiny cells (spheres; AR-3 touching rods as rigid/small
/// molecules), fresh and from a later engine state, runs in LAMMPS through the settling and the
/// moving walls and loses no atom.
#[test]
#[cfg_attr(not(has_lmp), ignore = "lmp (Debian package lammps) not found")]
fn an_exported_tiny_cell_runs_in_lammps_without_losing_atoms() {
    use lsc_daemon::crosscheck::export::{DATA_FILE, INPUT_FILE, export};
    use lsc_daemon::crosscheck::lammps::{ScratchDir, last_thermo_value, run_lmp};
    use lsc_engine::scene::paper::PAPER_DIAMETER;
    use lsc_engine::scene::presets::{CellSceneSpec, cell_scene};
    use lsc_engine::scene::{BuildOptions, build};
    use lsc_shared::scene::{Layout, Material, ShapeSpec};
    for subspheres in [1, 3] {
        let shape = ShapeSpec {
            aspect_ratio: subspheres as f64,
            layout: Layout::Touching,
            subspheres,
        };
        let scene = cell_scene(CellSceneSpec {
            name: "tiny",
            shape,
            count: 24,
            cells_x: 6,
            cells_y: 6,
            fill_height: 4.0 * PAPER_DIAMETER,
            shear_velocity: 0.1,
            until: 1.0,
            material: Material::default(),
        });
        let fresh = export(&scene, None).expect("the tiny cell exports");
        assert_eq!(fresh.grains, 24);
        let mut sim = build(&scene, BuildOptions::default())
            .expect("the tiny cell builds")
            .simulation;
        for _ in 0..200 {
            sim.step().expect("the engine steps");
        }
        let later = export(&scene, Some(&sim.snapshot())).expect("a later state exports");
        assert!(later.input.contains("variable settle_steps index 0\n"));
        assert_ne!(later.data, fresh.data);
        for files in [fresh, later] {
            let dir = ScratchDir::new("lammps-export").expect("scratch directory");
            std::fs::write(dir.path().join(DATA_FILE), &files.data).expect("data file");
            std::fs::write(dir.path().join(INPUT_FILE), &files.input).expect("input");
            run_lmp(
                dir.path(),
                INPUT_FILE,
                &[("settle_steps", "200"), ("shear_steps", "200")],
            )
            .expect("LAMMPS runs the exported cell");
            let log = std::fs::read_to_string(dir.path().join("log.lammps")).expect("log");
            assert_eq!(
                last_thermo_value(&log, "Atoms"),
                Some(files.atoms as f64),
                "atoms lost ({subspheres} subspheres)"
            );
        }
    }
}

/// Our fields of `scene` after `settle_steps` engine steps (one sample at the exported state),
/// and LAMMPS's dumps of that exported state coarse-grained by our analysis after each of
/// `shear_steps` (`lscd export --lammps --start-from`, dumps every 50 steps), with the number of
/// samples each holds.
fn ours_and_lammps(
    scene: &lsc_shared::scene::Scene,
    settle_steps: usize,
    shear_steps: &[&str],
) -> (
    lsc_engine::analysis::FieldAverages,
    Vec<lsc_engine::analysis::FieldAverages>,
) {
    use lsc_daemon::crosscheck::dumps::{ATOMS_DUMP, CONTACTS_DUMP, coarse_grain_dumps};
    use lsc_daemon::crosscheck::export::{DATA_FILE, INPUT_FILE, export};
    use lsc_daemon::crosscheck::lammps::{ScratchDir, run_lmp};
    use lsc_engine::analysis::all_fields_average;
    use lsc_engine::scene::{BuildOptions, build};
    let mut sim = build(scene, BuildOptions::default())
        .expect("the cell builds")
        .simulation;
    for _ in 0..settle_steps {
        sim.step().expect("the engine steps");
    }
    let files = export(scene, Some(&sim.snapshot())).expect("the state exports");
    let t0 = files.clock.start_time;
    let mut ours =
        all_fields_average(scene, sim.as_ref(), t0, Some(1), Some(1.0)).expect("our averages");
    let sample = ours
        .grainer()
        .sample(t0, sim.state(), sim.bodies(), &sim.contacts());
    ours.add(sample);
    let theirs = shear_steps
        .iter()
        .map(|&steps| {
            let dir = ScratchDir::new("lammps-dumps").expect("scratch directory");
            std::fs::write(dir.path().join(DATA_FILE), &files.data).expect("data file");
            std::fs::write(dir.path().join(INPUT_FILE), &files.input).expect("input");
            run_lmp(
                dir.path(),
                INPUT_FILE,
                &[("shear_steps", steps), ("dump_every", "50")],
            )
            .expect("LAMMPS runs the exported cell");
            let read = |name: &str| std::fs::read_to_string(dir.path().join(name)).expect(name);
            coarse_grain_dumps(
                scene,
                &read(ATOMS_DUMP),
                &read(CONTACTS_DUMP),
                files.clock,
                t0,
                1.0,
            )
            .unwrap_or_else(|e| panic!("the dumps coarse-grain: {e}"))
        })
        .collect();
    (ours.averages(), theirs)
}

/// The largest difference between two fields files in cell field `name` over the cells where
/// either holds a value, and how many such cells there are.
fn largest_difference(
    a: &lsc_engine::analysis::FieldAverages,
    b: &lsc_engine::analysis::FieldAverages,
    name: &str,
) -> (f64, usize) {
    let field = |f: &lsc_engine::analysis::FieldAverages| {
        f.cell_field(name)
            .unwrap_or_else(|| panic!("no {name}"))
            .value
            .clone()
    };
    let (a, b) = (field(a), field(b));
    assert_eq!(a.len(), b.len());
    let (mut worst, mut compared) = (0.0f64, 0);
    for (x, y) in a.iter().zip(&b) {
        if x.is_finite() || y.is_finite() {
            worst = worst.max((x - y).abs());
            compared += 1;
        }
    }
    (worst, compared)
}

/// LAMMPS's dumps of an exported sphere cell, coarse-grained by our engine
/// (`lscd coarse-grain`): at the exported state (LAMMPS's `run 0`) the packing fraction of
/// every cell is ours to 1e-9, and a sheared stretch averages into a fields file.
#[test]
#[cfg_attr(not(has_lmp), ignore = "lmp (Debian package lammps) not found")]
fn lammps_dumps_coarse_grain_into_our_fields() {
    use lsc_engine::scene::paper::PAPER_DIAMETER;
    use lsc_engine::scene::presets::{CellSceneSpec, cell_scene};
    use lsc_shared::scene::{Layout, Material, ShapeSpec};
    let scene = cell_scene(CellSceneSpec {
        name: "tiny",
        shape: ShapeSpec {
            aspect_ratio: 1.0,
            layout: Layout::Touching,
            subspheres: 1,
        },
        count: 60,
        cells_x: 6,
        cells_y: 6,
        fill_height: 6.0 * PAPER_DIAMETER,
        shear_velocity: 0.1,
        until: 1.0,
        material: Material::default(),
    });
    let (ours, theirs) = ours_and_lammps(&scene, 2000, &["0", "200"]);
    assert_eq!(theirs[0].samples, 1);
    assert_eq!(theirs[1].samples, 5);
    let (worst, _) = largest_difference(&ours, &theirs[0], "packing_fraction");
    assert!(worst < 1e-9, "packing fraction differs by {worst}");
}

/// LAMMPS's dumps of an exported cell of AR-3 touching rods (`fix rigid/small`): at the
/// exported state (`run 0`) the bodies posed from their atoms give our packing fraction,
/// alignment θx and streaming velocity of every cell to 1e-9, and a sheared stretch averages
/// (its bodies stay rods LAMMPS keeps rigid).
#[test]
#[cfg_attr(not(has_lmp), ignore = "lmp (Debian package lammps) not found")]
fn lammps_dumps_of_rods_pose_their_bodies() {
    use lsc_engine::scene::paper::PAPER_DIAMETER;
    use lsc_engine::scene::presets::{CellSceneSpec, cell_scene};
    use lsc_shared::scene::{Layout, Material, ShapeSpec};
    let scene = cell_scene(CellSceneSpec {
        name: "rods",
        shape: ShapeSpec {
            aspect_ratio: 3.0,
            layout: Layout::Touching,
            subspheres: 3,
        },
        count: 40,
        cells_x: 6,
        cells_y: 6,
        fill_height: 8.0 * PAPER_DIAMETER,
        shear_velocity: 0.1,
        until: 1.0,
        material: Material::default(),
    });
    // Long enough for rods to lie across the periodic boundary and turn.
    let (ours, theirs) = ours_and_lammps(&scene, 4000, &["0", "200"]);
    assert_eq!(theirs[0].samples, 1);
    assert_eq!(theirs[1].samples, 5);
    for name in ["packing_fraction", "theta_x", "velocity_x"] {
        let (worst, compared) = largest_difference(&ours, &theirs[0], name);
        assert!(compared > 0, "{name}: no cell holds a value");
        assert!(worst < 1e-9, "{name} differs by {worst}");
    }
}
