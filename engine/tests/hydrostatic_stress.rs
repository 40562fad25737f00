//! The vertical stress of a settled bed equals the weight above per area, for spheres and for
//! rigid rods.

mod analysis_support;

use analysis_support::*;
use lsc_engine::analysis::{
    AveragingSettings, CoarseGrainer, DeriveSettings, Field, FieldSelection, GridSpec,
    RunningAverage, SamplingOptions,
};
use lsc_engine::physics::Simulation;
use std::f64::consts::PI;
use std::time::Instant;

/// Footprint of the hydrostatic beds: 12 d × 12 d, periodic in x and y (no side walls, so no
/// wall friction carries weight: the row average of σ_zz must equal the weight above).
/// Side of the square footprint of the sphere bed (periodic in x and y).
const BED_WIDTH: f64 = 12.0 * D;
/// Side of the rod bed's footprint: narrower, so the bed is as deep with half the rods.
const ROD_BED_WIDTH: f64 = 8.0 * D;

/// A bed of `particles` (a `[[generate]]` or `[[fill]]` block without its region, which is the
/// footprint `width` × `width` up to `region_height`) on a floor, with time settings `time` (a
/// `[time]` table), settled for `settle_seconds`.
fn settled_bed(
    particles: &str,
    width: f64,
    region_height: f64,
    time: &str,
    settle_seconds: f64,
) -> Box<dyn Simulation> {
    let l = width;
    let text = format!(
        r#"
        seed = 7
        [domain]
        min = [0.0, 0.0, 0.0]
        max = [{l}, {l}, {top}]
        periodic = [true, true, false]
        gravity = [0.0, 0.0, -9.81]
        {time}
        {particles}
        region_min = [0.0, 0.0, 0.0]
        region_max = [{l}, {l}, {region_height}]
        [[plane]]
        point = [0.0, 0.0, 0.0]
        normal = [0.0, 0.0, 1.0]
        "#,
        top = 40.0 * D,
    );
    let mut sim = simulation(&scene(&text));
    let steps = (settle_seconds / sim.dt()).round() as u64;
    for _ in 0..steps {
        sim.step().unwrap_or_else(|e| panic!("settling: {e}"));
    }
    sim
}

/// Averages σ_zz over 50 samples (2500 steps) of a settled bed and compares its row averages with
/// the weight above per area; returns the worst relative error over rows more than 2 d above
/// the floor and below the highest particle centre, after printing the profile.
fn hydrostatic_error(
    mut sim: Box<dyn Simulation>,
    width: f64,
    label: &str,
    min_rows: usize,
) -> f64 {
    let state = sim.state();
    let bodies = sim.bodies();
    let mobile_mass: f64 = (0..state.len())
        .filter(|&i| !state.kinematic[i])
        .map(|i| state.mass[i])
        .sum::<f64>();
    let body_mass: f64 = bodies.mass.iter().sum();
    let member_mass: f64 = if bodies.is_empty() {
        0.0
    } else {
        state.mass[bodies.first_sphere[0]..].iter().sum()
    };
    let total_mass = mobile_mass - member_mass + body_mass;
    let g_acc = 9.81;
    let kinetic = sim.stats().kinetic_energy;
    // Particle centres: spheres, or the bodies' centres of mass.
    let centres: Vec<(f64, f64)> = if bodies.is_empty() {
        (0..state.len())
            .map(|i| (state.position[i][2], state.mass[i]))
            .collect()
    } else {
        (0..bodies.len())
            .map(|b| (bodies.position[b][2], bodies.mass[b]))
            .collect()
    };
    let top = centres.iter().map(|c| c.0).fold(f64::MIN, f64::max);
    eprintln!(
        "{label}: kinetic energy {kinetic:.3e} J (m g d = {:.3e} J); highest centre {:.2} d",
        total_mass * g_acc * D,
        top / D
    );
    assert!(
        kinetic < 1e-4 * total_mass * g_acc * D,
        "{label}: not settled"
    );

    let l = width;
    let spec = GridSpec {
        x_length: l,
        y_range: [0.0, l],
        z_range: [0.0, top + 3.0 * D],
        cell_size: [0.5 * D, 0.5 * D],
        y_periodic: true,
    };
    let fields = FieldSelection::from_iter([Field::Stress, Field::PackingFraction]);
    let grainer = CoarseGrainer::new(grid(spec), fields, SamplingOptions::default());
    let settings = AveragingSettings {
        start_time: 0.0,
        end_time: f64::INFINITY,
        sample_every_steps: 50,
        batch_duration: 0.01,
    };
    let derive = DeriveSettings::for_particles(state, bodies);
    let mut average =
        RunningAverage::new(grainer, settings, derive).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..2500 {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        average.observe(sim.as_ref());
    }
    let a = average.averages();
    assert_eq!(a.samples, 50);
    let g = &a.grid;
    let (ny, nz) = (g.ny(), g.nz());
    let area = l * l;
    let szz = a
        .cell_field("stress_zz")
        .unwrap_or_else(|| panic!("no stress"));
    let phi = a
        .cell_field("packing_fraction")
        .unwrap_or_else(|| panic!("no φ"));
    // Weight above height z per area, centre based: what momentum balance gives exactly for
    // branch paths between particle centres in a static packing. For spheres also volume based
    // (each sphere's mass times the fraction of its volume above z, a spherical cap), the
    // physical "weight of the material above".
    let state = sim.state();
    let spheres_only = sim.bodies().is_empty();
    let weight_above = |z: f64| -> (f64, f64) {
        let (mut by_volume, mut by_centre) = (0.0, 0.0);
        if spheres_only {
            for i in 0..state.len() {
                let (zi, r, m) = (state.position[i][2], state.radius[i], state.mass[i]);
                let t = ((z - zi) / r).clamp(-1.0, 1.0);
                let cap = PI / 3.0 * (1.0 - t).powi(2) * (2.0 + t) / (4.0 * PI / 3.0);
                by_volume += m * g_acc * cap;
            }
        }
        let bodies = sim.bodies();
        let centres = if spheres_only {
            (0..state.len())
                .map(|i| (state.position[i][2], state.mass[i]))
                .collect::<Vec<_>>()
        } else {
            (0..bodies.len())
                .map(|b| (bodies.position[b][2], bodies.mass[b]))
                .collect()
        };
        for (zi, m) in centres {
            if zi > z {
                by_centre += m * g_acc;
            }
        }
        (by_volume / area, by_centre / area)
    };
    let mut worst: f64 = 0.0;
    let mut worst_centre: f64 = 0.0;
    let mut rows = 0;
    eprintln!("  z/d     φ      σzz (Pa)   W_vol/A (Pa)  err     W_centre/A  err   ±(batch se)");
    for iz in 0..nz {
        let (z0, z1) = (g.z_edges[iz], g.z_edges[iz + 1]);
        let row: Vec<usize> = (0..ny).map(|iy| g.index(iy, iz)).collect();
        let mean = |v: &[f64]| row.iter().map(|&c| v[c]).sum::<f64>() / ny as f64;
        let sigma = mean(&szz.value);
        let se = (row
            .iter()
            .map(|&c| szz.standard_error[c].powi(2))
            .sum::<f64>())
        .sqrt()
            / ny as f64;
        // Row averages of the weight profiles (midpoint rule, 32 points).
        let (mut wv, mut wc) = (0.0, 0.0);
        for k in 0..32 {
            let (v, c) = weight_above(z0 + (k as f64 + 0.5) / 32.0 * (z1 - z0));
            wv += v / 32.0;
            wc += c / 32.0;
        }
        let (ev, ec) = (sigma / wv - 1.0, sigma / wc - 1.0);
        let away = z0 >= 2.0 * D && z1 <= top - 2.0 * D;
        eprintln!(
            "{:6.2} {:6.3} {:10.3} {:10.3} {:+7.2}% {:10.3} {:+7.2}% {:8.3}{}",
            0.5 * (z0 + z1) / D,
            mean(&phi.value),
            sigma,
            wv,
            100.0 * ev,
            wc,
            100.0 * ec,
            se,
            if away { "  *" } else { "" }
        );
        if away {
            rows += 1;
            worst = worst.max(if spheres_only { ev.abs() } else { ec.abs() });
            worst_centre = worst_centre.max(ec.abs());
        }
    }
    eprintln!(
        "{label}: rows 2 d away from floor and surface (*): {rows}, worst |σzz/W − 1| = {:.2} % \
         ({}), {:.2} % (centre based)",
        100.0 * worst,
        if spheres_only {
            "volume based"
        } else {
            "centre based"
        },
        100.0 * worst_centre
    );
    assert!(rows >= min_rows, "{label}: bed too shallow: {rows} rows");
    worst
}

#[test]
fn settled_bed_of_spheres_has_hydrostatic_vertical_stress() {
    let start = Instant::now();
    let sim = settled_bed(
        &format!(
            r#"[[generate]]
            count = 2500
            diameter = {D}
            arrangement = "lattice""#
        ),
        BED_WIDTH,
        40.0 * D,
        "[time]\ndt = 2.0e-5\nimpact_speed = 0.5",
        0.8,
    );
    eprintln!(
        "settled 2500 spheres for 0.8 s in {:.1} s wall",
        start.elapsed().as_secs_f64()
    );
    let worst = hydrostatic_error(sim, BED_WIDTH, "spheres", 15);
    assert!(worst <= 0.03, "hydrostatic error {worst}");
}

#[test]
fn settled_bed_of_rods_has_hydrostatic_vertical_stress() {
    // AR = 3 rods of 5 overlapping subspheres: the stress of rigid bodies (contact legs to the
    // centres of mass) must balance their weight as for spheres, within 1 %.
    let start = Instant::now();
    let sim = settled_bed(
        &format!(
            r#"[[fill]]
            count = 540
            shape = {{ aspect_ratio = 3.0, layout = "overlapping", subspheres = 5 }}
            equivalent_diameter = {D}"#
        ),
        ROD_BED_WIDTH,
        25.0 * D,
        "[time]\ndt = \"auto\"",
        1.0,
    );
    eprintln!(
        "settled 540 rods for 1.0 s in {:.1} s wall",
        start.elapsed().as_secs_f64()
    );
    let worst = hydrostatic_error(sim, ROD_BED_WIDTH, "rods", 5);
    assert!(worst <= 0.01, "hydrostatic error {worst}");
}
