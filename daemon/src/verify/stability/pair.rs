//! The pair runs of the stability cases: a collision of two spheres built like a user's
//! scene (dt auto, fixed or forced), run to a bounded end, with the figures the cases judge.

use super::{MAX_CASE_STEPS, Outcome, StabilityCase};
use crate::verify::collision::Collision;
use lsc_engine::math::{Vec3, dot, is_finite, norm, sub};
use lsc_engine::physics::{GuardTrip, PairCoefficients, Simulation};
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::{BuildOptions, BuiltScene, build};
use lsc_shared::scene::{Material, Scene, SceneError, TimeStep};
use std::time::Instant;

/// How a case's time step is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepChoice {
    /// `time.dt = "auto"`.
    Auto,
    /// `factor` times the stability limit the builder reports for this scene; `force` is
    /// `--force-dt`.
    LimitMultiple {
        /// dt / stability limit.
        factor: f64,
        /// Accept a step above the limit.
        force: bool,
    },
}

/// Build `scene` with its time step set as `step` says.
pub fn build_with_step(scene: &Scene, step: StepChoice) -> Result<BuiltScene, SceneError> {
    match step {
        StepChoice::Auto => {
            let mut s = scene.clone();
            s.time.dt = TimeStep::Auto;
            build(&s, BuildOptions::default())
        }
        StepChoice::LimitMultiple { factor, force } => {
            let mut s = scene.clone();
            s.time.dt = TimeStep::Auto;
            let limit = build(&s, BuildOptions::default())?.timestep.stability_limit;
            s.time.dt = TimeStep::Fixed(factor * limit);
            build(
                &s,
                BuildOptions {
                    force_dt: force,
                    ..BuildOptions::default()
                },
            )
        }
    }
}

/// What a run of two spheres measured: sphere 0 is the target, sphere 1 the projectile.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairRun {
    /// Time step, s.
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall seconds of the stepping loop.
    pub wall_seconds: f64,
    /// The spheres touched at some step.
    pub touched: bool,
    /// They were apart again at the end.
    pub separated: bool,
    /// Largest overlap, m.
    pub max_overlap: f64,
    /// Largest overlap / smaller radius.
    pub max_overlap_fraction: f64,
    /// Overlap at the end, m (negative: a gap).
    pub final_overlap: f64,
    /// Approach speed along the initial line of centres, m/s (0 when they start at rest).
    pub approach_speed: f64,
    /// Separation speed along the final line of centres at the end, m/s.
    pub final_separation_speed: f64,
    /// Smallest normal component of the contact force on the projectile (positive = repulsive)
    /// over the steps in contact, N.
    pub min_normal_force: f64,
    /// Largest step-to-step decrease of the separation speed while in contact, m/s: a repulsive
    /// force can only increase it, so anything above round-off is a pull.
    pub largest_pull: f64,
    /// Largest |E(t)/E₀ − 1| with E the kinetic energy plus the elastic Hertz energy
    /// (2/5) ρ ξ^{5/2} (a conserved quantity only for an elastic, frictionless pair).
    pub max_energy_drift: f64,
    /// Largest energy created between two of the guard's balances, as a fraction of the energy
    /// in motion and in the contacts (NaN: no balance taken).
    pub max_energy_created: f64,
    /// Kinetic plus Hertz elastic energy at the start, J.
    pub initial_energy: f64,
    /// Kinetic energy at the end, J.
    pub final_kinetic_energy: f64,
    /// Tangential velocity of the projectile relative to the target at the start (along the
    /// initial in-plane tangent), m/s.
    pub initial_tangential_speed: f64,
    /// Tangential impulse on the projectile in the instantaneous contact frame, N s.
    pub tangential_impulse: f64,
    /// Rebound spin ω_z of the projectile times its radius, m/s.
    pub spin_times_radius: f64,
    /// Effective mass of the pair, kg.
    pub effective_mass: f64,
}

impl PairRun {
    /// Normal restitution: final separation speed / approach speed (∞ when they started at
    /// rest).
    pub fn restitution(&self) -> f64 {
        self.final_separation_speed / self.approach_speed
    }

    /// Tangential restitution from the impulse, 1 + J_t / (m* v_t).
    pub fn tangential_ratio(&self) -> f64 {
        1.0 + self.tangential_impulse / (self.effective_mass * self.initial_tangential_speed)
    }

    /// Steps per wall second.
    pub fn steps_per_second(&self) -> f64 {
        self.steps as f64 / self.wall_seconds.max(1e-9)
    }
}

/// Overlap, unit normal from sphere 0 to sphere 1, and separation speed of the pair.
fn pair_geometry(sim: &dyn Simulation) -> (f64, Vec3, f64) {
    let st = sim.state();
    let d = sub(st.position[1], st.position[0]);
    let dist = norm(d);
    let n = if dist > 0.0 {
        d.map(|c| c / dist)
    } else {
        [1.0, 0.0, 0.0]
    };
    let overlap = st.radius[0] + st.radius[1] - dist;
    let v_sep = dot(sub(st.velocity[1], st.velocity[0]), n);
    (overlap, n, v_sep)
}

/// Step a two-sphere simulation until the pair has touched and come apart again, or `max_steps`
/// (capped at [`MAX_CASE_STEPS`]) have been taken, then on in free flight to the guard's next
/// check (every `check_interval` steps: a run goes on after a collision, and the guard's energy
/// balance sees what the collision gained there); `coef` and `effective_radius` (m) give the
/// Hertz elastic energy. Returns the guard's diagnostic if it stops the run.
pub fn run_pair(
    sim: &mut dyn Simulation,
    coef: &PairCoefficients,
    effective_radius: f64,
    max_steps: u64,
    check_interval: u64,
) -> Result<PairRun, GuardTrip> {
    let rho = 4.0 / 3.0 * coef.effective_youngs_modulus * effective_radius.sqrt();
    let elastic_energy = |overlap: f64| 0.4 * rho * overlap.max(0.0).powf(2.5);
    let st = sim.state();
    let mass = |i: usize| {
        if st.kinematic[i] {
            f64::INFINITY
        } else {
            st.mass[i]
        }
    };
    let (m0, m1) = (mass(0), mass(1));
    let effective_mass = if m0.is_infinite() {
        m1
    } else {
        m0 * m1 / (m0 + m1)
    };
    let smaller_radius = st.radius[0].min(st.radius[1]);
    let projectile_radius = st.radius[1];
    let (overlap0, n0, v_sep0) = pair_geometry(sim);
    let tangent0 = [-n0[1], n0[0], 0.0];
    let v_rel0 = sub(st.velocity[1], st.velocity[0]);
    let initial_energy = sim.stats().kinetic_energy + elastic_energy(overlap0);
    let dt = sim.dt();
    let mut run = PairRun {
        dt,
        approach_speed: (-v_sep0).max(0.0),
        initial_energy,
        initial_tangential_speed: dot(v_rel0, tangent0),
        effective_mass,
        min_normal_force: f64::INFINITY,
        touched: overlap0 > 0.0,
        max_overlap: overlap0.max(0.0),
        max_overlap_fraction: overlap0.max(0.0) / smaller_radius,
        max_energy_created: f64::NAN,
        ..PairRun::default()
    };
    let mut prev_v_sep = v_sep0;
    let mut prev_in_contact = overlap0 > 0.0;
    let start = Instant::now();
    let bound = max_steps.min(MAX_CASE_STEPS);
    while run.steps < bound {
        let stepped = sim.step();
        run.steps += 1;
        stepped?;
        let (overlap, n, v_sep) = pair_geometry(sim);
        let force = sim.state().force[1];
        let in_contact = overlap > 0.0;
        if in_contact {
            run.touched = true;
            run.min_normal_force = run.min_normal_force.min(dot(force, n));
            run.tangential_impulse += dot(force, [-n[1], n[0], 0.0]) * dt;
            run.max_overlap = run.max_overlap.max(overlap);
            run.max_overlap_fraction = run.max_overlap / smaller_radius;
        }
        if in_contact || prev_in_contact {
            run.largest_pull = run.largest_pull.max(prev_v_sep - v_sep);
        }
        let energy = sim.stats().kinetic_energy + elastic_energy(overlap);
        let created = sim.stats().energy_created_fraction;
        if created.is_finite() {
            run.max_energy_created = run.max_energy_created.max(created);
        }
        if initial_energy > 0.0 {
            run.max_energy_drift = run
                .max_energy_drift
                .max((energy / initial_energy - 1.0).abs());
        }
        prev_v_sep = v_sep;
        prev_in_contact = in_contact;
        if run.touched && !in_contact {
            run.separated = true;
            break;
        }
    }
    if run.separated {
        // Not counted in `steps` (the steps to separation).
        while !sim.stats().steps.is_multiple_of(check_interval.max(1)) {
            sim.step()?;
        }
        run.max_energy_created = run
            .max_energy_created
            .max(sim.stats().energy_created_fraction);
    }
    run.wall_seconds = start.elapsed().as_secs_f64();
    let (overlap, _, v_sep) = pair_geometry(sim);
    run.final_overlap = overlap;
    run.final_separation_speed = v_sep;
    run.final_kinetic_energy = sim.stats().kinetic_energy;
    run.spin_times_radius = sim.state().omega[1][2] * projectile_radius;
    if !run.min_normal_force.is_finite() {
        run.min_normal_force = 0.0;
    }
    Ok(run)
}

/// The paper's sphere radius, m.
pub(super) fn paper_radius() -> f64 {
    PAPER_DIAMETER / 2.0
}

/// The paper's material made elastic and frictionless (A_n = 0, μ = 0).
pub(super) fn elastic_paper() -> Material {
    Material {
        friction: 0.0,
        normal_damping: 0.0,
        ..Material::default()
    }
}

/// A collision at dt = auto-style steps: `steps_per_contact` is irrelevant here (the case sets
/// the step), so it is left at the automatic value.
pub(super) fn collision(
    material: Material,
    radius: f64,
    speed: f64,
    angle: f64,
    fixed: bool,
) -> Collision {
    Collision {
        material,
        radius,
        speed,
        angle,
        fixed_target: fixed,
        steps_per_contact: lsc_shared::scene::DEFAULT_STEPS_PER_CONTACT,
    }
}

/// A case that could not be run to a check: refused by the builder or caught by the guard.
pub(super) fn stopped_case(
    name: &str,
    expected: Outcome,
    outcome: Outcome,
    detail: String,
) -> StabilityCase {
    StabilityCase {
        name: name.to_string(),
        expected,
        outcome,
        detail,
        note: None,
        figures: Vec::new(),
    }
}

/// Run a two-sphere scene built with `step` for at most `run_time` simulated seconds and judge
/// the run with `check` (Ok: what passed; Err: what failed).
pub(super) fn pair_case(
    name: &str,
    expected: Outcome,
    scene: &Scene,
    step: StepChoice,
    run_time: f64,
    check: impl FnOnce(&PairRun, &BuiltScene) -> Result<String, String>,
) -> StabilityCase {
    let built = match build_with_step(scene, step) {
        Ok(b) => b,
        Err(e) => {
            return stopped_case(
                name,
                expected,
                Outcome::Refused,
                format!("build refused: {e}"),
            );
        }
    };
    let mut built = built;
    let mats = scene.material;
    let coef = PairCoefficients::new(&mats, &mats);
    let r = [
        scene.spheres[0].diameter / 2.0,
        scene.spheres[1].diameter / 2.0,
    ];
    let effective_radius = r[0] * r[1] / (r[0] + r[1]);
    let dt = built.simulation.dt();
    let max_steps = (run_time / dt).ceil().min(MAX_CASE_STEPS as f64) as u64;
    let result = run_pair(
        built.simulation.as_mut(),
        &coef,
        effective_radius,
        max_steps,
        u64::from(scene.guard.check_interval),
    );
    let case = match result {
        Err(trip) => {
            stopped_case(name, expected, Outcome::Caught, trip.to_string()).figure("dt s", dt)
        }
        Ok(run) => {
            let all_finite = run.final_separation_speed.is_finite()
                && run.final_kinetic_energy.is_finite()
                && run.spin_times_radius.is_finite()
                && is_finite([run.max_overlap, run.min_normal_force, run.max_energy_drift]);
            let verdict = if !all_finite {
                Err("non-finite output without a guard trip".to_string())
            } else {
                check(&run, &built)
            };
            let (outcome, detail) = match verdict {
                Ok(d) => (Outcome::Passed, d),
                Err(d) => (Outcome::Unphysical, d),
            };
            stopped_case(name, expected, outcome, detail)
                .figure("dt s", run.dt)
                .figure("steps", run.steps as f64)
                .figure("max overlap / R", run.max_overlap_fraction)
                .figure("restitution", run.restitution())
                .figure(
                    "largest energy created / active energy (guard balance)",
                    run.max_energy_created,
                )
                .figure("steps per wall second", run.steps_per_second())
        }
    };
    case.figure("stability limit s", built.timestep.stability_limit)
}

/// A collision scene with `dt = auto`.
pub(super) fn collision_scene(c: &Collision) -> Scene {
    let mut scene = c.scene();
    scene.time.dt = TimeStep::Auto;
    scene
}

/// Simulated time long enough for one collision (40 Hertz contact times), s.
pub(super) fn collision_run_time(c: &Collision) -> f64 {
    40.0 * c.hertz_contact_time()
}
