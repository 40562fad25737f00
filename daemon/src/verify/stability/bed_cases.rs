//! The cases of many spheres or grains: initial overlaps, a dense packing and a multisphere
//! pile.

use super::pair::{StepChoice, build_with_step, collision, pair_case, paper_radius, stopped_case};
use super::{MAX_CASE_STEPS, Outcome, StabilityCase};
use crate::verify::scenes::{lattice_bed_scene, multisphere_pile_scene};
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_shared::scene::{Material, Scene, SphereSpec, TimeSettings};
use std::time::Instant;

/// Two free paper spheres at rest overlapping by `fraction_of_limit` times the guard's limit
/// (guard.max_overlap_fraction of the radius), no gravity, dt = auto. Derived from the
/// verification collision scene so that it stays a complete scene as the format grows.
pub fn initial_overlap_scene(fraction_of_limit: f64) -> Scene {
    let r = paper_radius();
    let mut scene = collision(Material::default(), r, 0.01, 0.0, false).scene();
    let overlap = fraction_of_limit * scene.guard.max_overlap_fraction * r;
    scene.name = "initial overlap".into();
    scene.time = TimeSettings::default();
    for (sphere, x) in scene.spheres.iter_mut().zip([0.0, 2.0 * r - overlap]) {
        *sphere = SphereSpec {
            diameter: 2.0 * r,
            position: [x, 0.0, 0.0],
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            fixed: false,
            material: "default".into(),
        };
    }
    scene
}

/// Relative speed, m/s, at which two spheres of `material` and `radius` (m) overlapping by
/// `overlap` (m) fly apart if all their elastic Hertz energy (2/5) ρ ξ^{5/2} turns into motion:
/// √(2 U / m*).
pub fn elastic_release_speed(material: &Material, radius: f64, overlap: f64) -> f64 {
    let c = collision(*material, radius, 0.01, 0.0, false);
    let rho = 4.0 / 3.0 * c.coefficients().effective_youngs_modulus * c.effective_radius().sqrt();
    let energy = 0.4 * rho * overlap.max(0.0).powf(2.5);
    (2.0 * energy / c.effective_mass()).sqrt()
}

/// Initial overlap at `fraction_of_limit` of the guard's limit: at or below it the spheres must
/// push apart with no more kinetic energy than the elastic energy stored, beyond it the builder
/// must refuse the scene naming the sphere, its overlap and the limit. With
/// `declare_release_speed` the scene sets `time.impact_speed` to the elastic release speed (see
/// [`elastic_release_speed`]), as a user who knows about the overlap would.
pub fn initial_overlap_case(
    fraction_of_limit: f64,
    declare_release_speed: bool,
    expected: Outcome,
) -> StabilityCase {
    let mut scene = initial_overlap_scene(fraction_of_limit);
    let overlap = fraction_of_limit * scene.guard.max_overlap_fraction * paper_radius();
    let release = elastic_release_speed(&scene.material, paper_radius(), overlap);
    if declare_release_speed {
        scene.time.impact_speed = Some(release);
    }
    let name = format!(
        "initial overlap {:.1} % of R ({fraction_of_limit} × guard.max_overlap_fraction), two paper spheres at rest, {}",
        100.0 * fraction_of_limit * scene.guard.max_overlap_fraction,
        if declare_release_speed {
            format!("time.impact_speed = release speed {release:.3} m/s")
        } else {
            "impact speed by default".to_string()
        }
    );
    let mut case = pair_case(&name, expected, &scene, StepChoice::Auto, 0.05, |run, _| {
        let text = format!(
            "separated at {:.4} m/s; KE after = {:.4e} J ≤ stored elastic energy {:.4e} J: {}",
            run.final_separation_speed,
            run.final_kinetic_energy,
            run.initial_energy,
            run.final_kinetic_energy <= run.initial_energy * (1.0 + 1e-9)
        );
        if run.separated
            && run.final_separation_speed > 0.0
            && run.final_kinetic_energy <= run.initial_energy * (1.0 + 1e-9)
        {
            Ok(format!("check: pushed apart, no energy gained; {text}"))
        } else {
            Err(text)
        }
    });
    if case.outcome == Outcome::Refused {
        let clear = case.detail.contains("].position")
            && case.detail.contains("guard.max_overlap_fraction");
        if !clear {
            case.outcome = Outcome::Unphysical;
            case.detail = format!(
                "refused, but the message does not name the sphere and the limit: {}",
                case.detail
            );
        }
    }
    case
}

/// The initial-overlap cases: just inside the guard's limit (passed, with the default impact
/// speed and with the release speed declared) and just beyond it (refused).
pub fn initial_overlap_cases() -> Vec<StabilityCase> {
    vec![
        initial_overlap_case(0.99, false, Outcome::Passed).with_note(
            "the default impact speed counts the elastic release speed of initial overlaps, so \
             dt and the guard's energy floor cover the stored energy coming free (before that \
             engine change the guard mistook it for a blow-up)",
        ),
        initial_overlap_case(0.99, true, Outcome::Passed),
        initial_overlap_case(1.01, false, Outcome::Refused),
    ]
}

/// A dense packing under 10 g: `spheres` paper spheres from a lattice settling onto a floor in
/// a 6 d × 6 d cell periodic in x and y, dt = auto, for 0.15 s. Passed when no sphere sinks
/// through the floor, overlaps stay below the guard's limit and the bed comes to rest (kinetic
/// energy at the end below 1 % of its peak).
pub fn dense_packing_case(spheres: usize) -> StabilityCase {
    let name = format!(
        "dense packing under 10 g: {spheres} paper spheres settling from a lattice, dt = auto, 0.15 s"
    );
    let scene = lattice_bed_scene(spheres, 6.0, 10.0 * 9.81, None);
    let mut built = match build_with_step(&scene, StepChoice::Auto) {
        Ok(b) => b,
        Err(e) => {
            return stopped_case(
                &name,
                Outcome::Passed,
                Outcome::Refused,
                format!("build refused: {e}"),
            );
        }
    };
    let sim = built.simulation.as_mut();
    let dt = sim.dt();
    let steps = ((0.15 / dt).ceil() as u64).min(MAX_CASE_STEPS);
    let (mut peak_energy, mut worst_overlap): (f64, f64) = (0.0, 0.0);
    let mut most_created = f64::NAN;
    let start = Instant::now();
    for _ in 0..steps {
        if let Err(trip) = sim.step() {
            return stopped_case(&name, Outcome::Passed, Outcome::Caught, trip.to_string())
                .figure("dt s", dt);
        }
        let stats = sim.stats();
        peak_energy = peak_energy.max(stats.kinetic_energy);
        worst_overlap = worst_overlap.max(stats.max_overlap.fraction);
        most_created = most_created.max(stats.energy_created_fraction);
    }
    let wall = start.elapsed().as_secs_f64();
    let st = sim.state();
    let lowest = (0..st.len())
        .filter(|&i| !st.kinematic[i])
        .map(|i| st.position[i][2] / st.radius[i])
        .fold(f64::INFINITY, f64::min);
    let final_energy = sim.stats().kinetic_energy;
    let text = format!(
        "lowest centre {lowest:.4} R above the floor; largest overlap {:.2} % of R (guard {:.0} %); \
         KE at the end {final_energy:.3e} J = {:.2e} of its peak {peak_energy:.3e} J; dt = {dt:.3e} s, {steps} steps in {wall:.2} s",
        100.0 * worst_overlap,
        100.0 * scene.guard.max_overlap_fraction,
        final_energy / peak_energy.max(f64::MIN_POSITIVE)
    );
    let ok = lowest > 1.0 - scene.guard.max_overlap_fraction
        && worst_overlap <= scene.guard.max_overlap_fraction
        && final_energy <= 1e-2 * peak_energy
        && final_energy.is_finite();
    let (outcome, detail) = if ok {
        (
            Outcome::Passed,
            format!(
                "check: no sphere through the floor, overlaps below the guard, bed at rest; {text}"
            ),
        )
    } else {
        (Outcome::Unphysical, text)
    };
    stopped_case(&name, Outcome::Passed, outcome, detail)
        .figure("dt s", dt)
        .figure("largest overlap / R", worst_overlap)
        .figure("final / peak kinetic energy", final_energy / peak_energy)
        .figure(
            "largest energy created / active energy (guard balance)",
            most_created,
        )
}

/// The AR = 5 case: `bodies` grains (see [`multisphere_pile_scene`]) falling and settling for
/// 0.3 s at dt = auto. Passed when no subsphere sinks through the floor, overlaps stay below the
/// guard's limit and the pile comes to rest (kinetic energy at the end below 1 % of its peak).
pub fn multisphere_case(bodies: usize) -> StabilityCase {
    let name = format!(
        "AR = 5 grains (9 overlapping subspheres): {bodies} bodies falling onto a floor, dt = auto, 0.3 s"
    );
    let scene = multisphere_pile_scene(bodies);
    let expected = Outcome::Passed;
    let mut built = match build_with_step(&scene, StepChoice::Auto) {
        Ok(b) => b,
        Err(e) => {
            return stopped_case(
                &name,
                expected,
                Outcome::Refused,
                format!("build refused: {e}"),
            );
        }
    };
    let timestep = built.timestep;
    let sim = built.simulation.as_mut();
    let dt = sim.dt();
    let steps = ((0.3 / dt).ceil() as u64).min(MAX_CASE_STEPS);
    let (mut peak_energy, mut worst_overlap): (f64, f64) = (0.0, 0.0);
    let mut most_created = f64::NAN;
    for _ in 0..steps {
        if let Err(trip) = sim.step() {
            return stopped_case(&name, expected, Outcome::Caught, trip.to_string())
                .figure("dt s", dt);
        }
        let stats = sim.stats();
        peak_energy = peak_energy.max(stats.kinetic_energy);
        worst_overlap = worst_overlap.max(stats.max_overlap.fraction);
        most_created = most_created.max(stats.energy_created_fraction);
    }
    let st = sim.state();
    let members = sim.member_start()..st.len();
    let subsphere_radius = members
        .clone()
        .map(|i| st.radius[i])
        .fold(f64::NAN, f64::min);
    let lowest = members
        .map(|i| st.position[i][2] / st.radius[i])
        .fold(f64::INFINITY, f64::min);
    let final_energy = sim.stats().kinetic_energy;
    let sphere = collision(
        Material::default(),
        paper_radius(),
        timestep.impact_speed,
        0.0,
        false,
    );
    let limit = scene.guard.max_overlap_fraction;
    let text = format!(
        "{} bodies of {} subspheres (d_s = {:.3} d_p); dt = {dt:.3e} s from the subsphere contacts \
         (t_c = {:.3e} s at {:.3} m/s; two free d_p spheres: {:.3e} s); lowest subsphere centre {lowest:.3} r_s above \
         the floor; largest overlap {:.2} % of r_s (guard {:.0} %); KE at the end = {:.2e} of its peak {peak_energy:.3e} J",
        sim.bodies().len(),
        sim.state().len() - sim.member_start(),
        2.0 * subsphere_radius / PAPER_DIAMETER,
        timestep.contact_time,
        timestep.impact_speed,
        sphere.hertz_contact_time(),
        100.0 * worst_overlap,
        100.0 * limit,
        final_energy / peak_energy.max(f64::MIN_POSITIVE)
    );
    let ok = sim.bodies().len() == bodies
        && lowest > 1.0 - limit
        && worst_overlap <= limit
        && final_energy.is_finite()
        && final_energy <= 1e-2 * peak_energy;
    let (outcome, detail) = if ok {
        (
            Outcome::Passed,
            format!(
                "check: nothing through the floor, overlaps below the guard, pile at rest; {text}"
            ),
        )
    } else {
        (Outcome::Unphysical, text)
    };
    stopped_case(&name, expected, outcome, detail)
        .figure("dt s", dt)
        .figure("largest overlap / r_s", worst_overlap)
        .figure("final / peak kinetic energy", final_energy / peak_energy)
        .figure(
            "largest energy created / active energy (guard balance)",
            most_created,
        )
}
