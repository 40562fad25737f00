//! Stiff and extreme cases (`lscd verify stability`).
//!
//! Every case builds a scene the way a user's would be built and either runs it to a bounded end
//! (at most [`MAX_CASE_STEPS`] steps, so nothing can hang) or is stopped before or during the run.
//! The outcome of a case is one of
//! - `passed`: it ran to the end and its output passed the physical check the case states;
//! - `refused`: the builder refused the scene up front (the message names field, value and what
//!   is allowed);
//! - `caught`: the stability guard stopped the run (its diagnostic says what and where);
//! - `unphysical`: it ran to the end without a guard trip, but the output failed the check.
//!
//! Each case also states the outcome it is expected to have; the matrix (and the tests in
//! `daemon/tests/stability.rs`) compare the two. No number printed or serialised here is ever
//! NaN: non-finite figures are left out.

use super::collision::{Collision, glass};
use super::scenes::{lattice_bed_scene, multisphere_pile_scene};
use lsc_engine::math::{Vec3, dot, is_finite, norm, sub};
use lsc_engine::physics::timestep::hertz_max_overlap;
use lsc_engine::physics::{GuardTrip, PairCoefficients, Simulation};
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::{BuildOptions, BuiltScene, build};
use lsc_shared::scene::{Material, Scene, SceneError, SphereSpec, TimeSettings, TimeStep};
use serde::Serialize;
use std::fmt::Write as _;
use std::time::Instant;

/// No case takes more steps than this (the bound that rules out a hang).
pub const MAX_CASE_STEPS: u64 = 2_000_000;
/// Young's moduli of the modulus sweep, Pa: from a soft rubber to Chung & Ooi's aluminium oxide.
pub const YOUNGS_MODULI: [f64; 5] = [1e6, 1e7, 1e9, 7e10, 3.8e11];
/// Modulus the dt = auto scaling is compared against, Pa (the paper's).
pub const REFERENCE_MODULUS: f64 = 1e7;
/// Simulated time the projected run times are quoted for, s.
pub const PROJECTED_SIMULATED_TIME: f64 = 1.0;
/// Largest |E(t)/E₀ − 1| accepted over an elastic collision at dt = auto (t_c/50), where E is the
/// kinetic energy plus the Hertz elastic energy (2/5) ρ ξ^{5/2}.
pub const ELASTIC_ENERGY_BOUND: f64 = 2e-3;
/// Largest |e − 1| accepted for the restitution of an elastic collision at dt = auto.
pub const ELASTIC_RESTITUTION_BOUND: f64 = 1e-3;
/// Largest |e − 1| accepted for the elastic hard impact at a coarse but stable step (0.5× and
/// 1× the stability limit, a few steps per contact).
pub const COARSE_RESTITUTION_BOUND: f64 = 0.1;
/// The very large normal damping constant of the overdamped case, s.
pub const OVERDAMPED_NORMAL_DAMPING: f64 = 1e-2;

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Ran to the end; the stated physical check passed.
    Passed,
    /// The builder refused the scene up front.
    Refused,
    /// The stability guard stopped the run with a diagnostic.
    Caught,
    /// Ran to the end without a guard trip, but the output failed its check.
    Unphysical,
}

impl Outcome {
    /// The word the matrix prints.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Passed => "passed",
            Outcome::Refused => "refused",
            Outcome::Caught => "caught",
            Outcome::Unphysical => "unphysical",
        }
    }
}

/// A named figure of a case (finite values only), in the unit its name gives.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    /// What it is, with its unit.
    pub name: String,
    /// Its value.
    pub value: f64,
}

/// One row of the stability matrix.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityCase {
    /// What was run.
    pub name: String,
    /// The outcome the case is designed to have.
    pub expected: Outcome,
    /// The outcome it had.
    pub outcome: Outcome,
    /// The check and what it found (passed or failed), the builder's message (refused), the
    /// guard's diagnostic (caught), or why the case is pending.
    pub detail: String,
    /// Why the expected outcome is what it is, where that needs saying (known limits).
    pub note: Option<String>,
    /// Key figures of the run.
    pub figures: Vec<Figure>,
}

impl StabilityCase {
    /// True when the outcome is the expected one.
    pub fn as_expected(&self) -> bool {
        self.outcome == self.expected
    }

    fn with_note(mut self, note: &str) -> Self {
        self.note = Some(note.to_string());
        self
    }

    fn figure(mut self, name: &str, value: f64) -> Self {
        if value.is_finite() {
            self.figures.push(Figure {
                name: name.to_string(),
                value,
            });
        }
        self
    }
}

/// The whole matrix.
#[derive(Debug, Clone, Serialize, Default)]
pub struct StabilityReport {
    /// One row per case.
    pub cases: Vec<StabilityCase>,
}

impl StabilityReport {
    /// True when every case had its expected outcome.
    pub fn all_as_expected(&self) -> bool {
        self.cases.iter().all(StabilityCase::as_expected)
    }
}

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
fn paper_radius() -> f64 {
    PAPER_DIAMETER / 2.0
}

/// The paper's material made elastic and frictionless (A_n = 0, μ = 0).
fn elastic_paper() -> Material {
    Material {
        friction: 0.0,
        normal_damping: 0.0,
        ..Material::default()
    }
}

/// A collision at dt = auto-style steps: `steps_per_contact` is irrelevant here (the case sets
/// the step), so it is left at the automatic value.
fn collision(material: Material, radius: f64, speed: f64, angle: f64, fixed: bool) -> Collision {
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
fn stopped_case(name: &str, expected: Outcome, outcome: Outcome, detail: String) -> StabilityCase {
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
fn pair_case(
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
fn collision_scene(c: &Collision) -> Scene {
    let mut scene = c.scene();
    scene.time.dt = TimeStep::Auto;
    scene
}

/// Simulated time long enough for one collision (40 Hertz contact times), s.
fn collision_run_time(c: &Collision) -> f64 {
    40.0 * c.hertz_contact_time()
}

/// An elastic, frictionless normal impact of two free paper-sized spheres at 0.5 m/s with
/// Young's modulus `youngs_modulus` (Pa), dt = auto. Passed when the restitution is 1 within
/// [`ELASTIC_RESTITUTION_BOUND`], the largest overlap matches Hertz within 1 %, and dt = auto
/// scales as E^{-2/5} (the Hertz contact time at fixed mass, radius and speed) against
/// [`REFERENCE_MODULUS`] to 1e-9. Also quotes the projected wall time of
/// [`PROJECTED_SIMULATED_TIME`] simulated seconds at the measured steps per second.
pub fn youngs_modulus_case(youngs_modulus: f64) -> StabilityCase {
    let material = Material {
        youngs_modulus,
        ..elastic_paper()
    };
    let c = collision(material, paper_radius(), 0.5, 0.0, false);
    let name = format!(
        "E = {youngs_modulus:.1e} Pa: elastic impact of two free paper spheres at 0.5 m/s, dt = auto"
    );
    let reference = collision(
        Material {
            youngs_modulus: REFERENCE_MODULUS,
            ..material
        },
        paper_radius(),
        0.5,
        0.0,
        false,
    );
    let reference_dt = build_with_step(&collision_scene(&reference), StepChoice::Auto)
        .map(|b| b.timestep.dt)
        .unwrap_or(f64::NAN);
    let hertz = hertz_max_overlap(
        c.effective_mass(),
        c.effective_radius(),
        c.coefficients().effective_youngs_modulus,
        c.speed,
    );
    let mut projected = (f64::NAN, f64::NAN);
    let case = pair_case(
        &name,
        Outcome::Passed,
        &collision_scene(&c),
        StepChoice::Auto,
        collision_run_time(&c),
        |run, built| {
            let e = run.restitution();
            let overlap_error = run.max_overlap / hertz - 1.0;
            let ratio = run.dt / reference_dt;
            let expected_ratio = (youngs_modulus / REFERENCE_MODULUS).powf(-0.4);
            let scaling_error = (ratio / expected_ratio - 1.0).abs();
            let steps = PROJECTED_SIMULATED_TIME / run.dt;
            let wall = steps / run.steps_per_second();
            projected = (steps, wall);
            let text = format!(
                "dt = {:.3e} s (t_c/{:.0}, t_c = {:.3e} s); dt/dt(E = {REFERENCE_MODULUS:.0e}) = {ratio:.6} vs \
                 (E/{REFERENCE_MODULUS:.0e})^(-2/5) = {expected_ratio:.6}; e = {e:.6}; δ_max = {:.4e} m \
                 ({:+.2e} vs Hertz); {PROJECTED_SIMULATED_TIME} s simulated = {steps:.3e} steps ≈ {:.3} s wall at \
                 the measured {:.3e} steps/s (2 spheres)",
                run.dt,
                built.timestep.contact_time / run.dt,
                built.timestep.contact_time,
                run.max_overlap,
                overlap_error,
                wall,
                run.steps_per_second(),
            );
            if !run.separated {
                Err(format!("the spheres did not separate; {text}"))
            } else if (e - 1.0).abs() > ELASTIC_RESTITUTION_BOUND {
                Err(format!(
                    "|e − 1| above {ELASTIC_RESTITUTION_BOUND:e}; {text}"
                ))
            } else if overlap_error.abs() > 1e-2 {
                Err(format!("δ_max off Hertz by more than 1 %; {text}"))
            } else if scaling_error.is_nan() || scaling_error > 1e-9 {
                Err(format!("dt = auto does not scale as E^(-2/5); {text}"))
            } else {
                Ok(text)
            }
        },
    );
    case.figure("projected steps for 1 s simulated", projected.0)
        .figure("projected wall s for 1 s simulated", projected.1)
}

/// Common check of a dissipative or elastic impact that should run: the pair separates, the
/// overlap stays below the guard limit, the restitution lies in [0, 1] (1 + `tolerance`) and the
/// kinetic energy does not grow.
fn sensible_impact(run: &PairRun, tolerance: f64) -> Result<String, String> {
    let e = run.restitution();
    let text = format!(
        "separated: {}; e = {e:.4}; δ_max = {:.2} % of R; KE after / before = {:.4}",
        run.separated,
        100.0 * run.max_overlap_fraction,
        run.final_kinetic_energy / run.initial_energy
    );
    if !run.separated {
        Err(format!("did not separate; {text}"))
    } else if !(0.0..=1.0 + tolerance).contains(&e) {
        Err(format!("restitution outside [0, 1]; {text}"))
    } else if run.final_kinetic_energy > run.initial_energy * (1.0 + tolerance) {
        Err(format!("kinetic energy grew; {text}"))
    } else {
        Ok(format!(
            "check: separates, 0 ≤ e ≤ 1, KE not increased; {text}"
        ))
    }
}

/// A normal impact of two free spheres of `material` (radius m) at `speed` m/s with dt = auto.
pub fn impact_speed_case(
    label: &str,
    material: Material,
    radius: f64,
    speed: f64,
    expected: Outcome,
) -> StabilityCase {
    let c = collision(material, radius, speed, 0.0, false);
    let name = format!("impact at {speed} m/s (relative), two free {label} spheres, dt = auto");
    pair_case(
        &name,
        expected,
        &collision_scene(&c),
        StepChoice::Auto,
        collision_run_time(&c),
        |run, _| sensible_impact(run, ELASTIC_RESTITUTION_BOUND),
    )
}

/// The impact-speed cases: the paper's material at 1 and 10 m/s (10 m/s overlaps it by about a
/// quarter of the radius, far beyond the guard's limit: caught) and Chung & Ooi's glass at
/// ±10 m/s (their test 1).
pub fn impact_speed_cases() -> Vec<StabilityCase> {
    vec![
        impact_speed_case(
            "paper-material",
            Material::default(),
            paper_radius(),
            1.0,
            Outcome::Passed,
        ),
        impact_speed_case(
            "paper-material",
            Material::default(),
            paper_radius(),
            10.0,
            Outcome::Caught,
        ),
        impact_speed_case(
            "glass (Chung & Ooi test 1, R = 10 mm, each at 10 m/s)",
            glass(),
            0.01,
            20.0,
            Outcome::Passed,
        ),
    ]
}

/// A_n = 0: an elastic, frictionless impact of two paper spheres at 0.5 m/s with dt = auto;
/// passed when kinetic plus Hertz elastic energy stays within [`ELASTIC_ENERGY_BOUND`] of its
/// initial value at every step and the restitution is 1 within [`ELASTIC_RESTITUTION_BOUND`].
pub fn elastic_energy_case() -> StabilityCase {
    let c = collision(elastic_paper(), paper_radius(), 0.5, 0.0, false);
    pair_case(
        "A_n = 0 (elastic, μ = 0): two free paper spheres at 0.5 m/s, dt = auto",
        Outcome::Passed,
        &collision_scene(&c),
        StepChoice::Auto,
        collision_run_time(&c),
        |run, _| {
            let e = run.restitution();
            let text = format!(
                "max |E(t)/E0 − 1| = {:.3e} (bound {ELASTIC_ENERGY_BOUND:e}, E = KE + (2/5) ρ ξ^(5/2)); \
                 e = {e:.8} (|e − 1| bound {ELASTIC_RESTITUTION_BOUND:e})",
                run.max_energy_drift
            );
            if run.separated
                && run.max_energy_drift <= ELASTIC_ENERGY_BOUND
                && (e - 1.0).abs() <= ELASTIC_RESTITUTION_BOUND
            {
                Ok(format!("check: energy conserved; {text}"))
            } else {
                Err(text)
            }
        },
    )
}

/// A_n = [`OVERDAMPED_NORMAL_DAMPING`]: a normal impact of two free paper spheres at 0.1 m/s,
/// μ = 0, dt = auto (the damping sets the stability limit), run for 0.3 s. Passed when the
/// normal force is never attractive, the separation speed never drops while in contact (no
/// pull), and at the end the pair has separated or is at rest / moving apart.
pub fn overdamped_case() -> StabilityCase {
    let material = Material {
        normal_damping: OVERDAMPED_NORMAL_DAMPING,
        friction: 0.0,
        ..Material::default()
    };
    let c = collision(material, paper_radius(), 0.1, 0.0, false);
    pair_case(
        &format!(
            "A_n = {OVERDAMPED_NORMAL_DAMPING:e} s (overdamped): two free paper spheres at 0.1 m/s, μ = 0, dt = auto"
        ),
        Outcome::Passed,
        &collision_scene(&c),
        StepChoice::Auto,
        0.3,
        |run, built| {
            let pull_tolerance = 1e-12 * run.approach_speed;
            let text = format!(
                "min normal force {:.3e} N; largest drop of the separation speed {:.2e} m/s; \
                 after {:.3} s: {}, separation speed {:.3e} m/s (e = {:.3e}), overlap {:.3e} m; dt = {:.3e} s \
                 (stability limit {:.3e} s, t_c/50 would be {:.3e} s)",
                run.min_normal_force,
                run.largest_pull,
                run.steps as f64 * run.dt,
                if run.separated {
                    "separated"
                } else {
                    "still touching"
                },
                run.final_separation_speed,
                run.restitution(),
                run.final_overlap,
                run.dt,
                built.timestep.stability_limit,
                built.timestep.contact_time / 50.0
            );
            if run.min_normal_force < 0.0 {
                Err(format!("attractive normal force; {text}"))
            } else if run.largest_pull > pull_tolerance {
                Err(format!("the spheres were pulled together; {text}"))
            } else if run.final_separation_speed < 0.0 {
                Err(format!("still approaching at the end; {text}"))
            } else {
                Ok(format!(
                    "check: force never attractive, no pull, separated or at rest; {text}"
                ))
            }
        },
    )
}

/// An oblique impact (45°, 0.1 m/s) of a paper sphere on a fixed one with friction `friction`,
/// dt = auto. μ = 0 passes when no tangential impulse and no spin arise; μ > 0 when the kinetic
/// energy does not grow and the tangential restitution lies in [−1, 1].
pub fn friction_case(friction: f64) -> StabilityCase {
    let material = Material {
        friction,
        ..Material::default()
    };
    let c = collision(material, paper_radius(), 0.1, 45f64.to_radians(), true);
    pair_case(
        &format!(
            "μ = {friction}: oblique impact (45°, 0.1 m/s) of a paper sphere on a fixed one, dt = auto"
        ),
        Outcome::Passed,
        &collision_scene(&c),
        StepChoice::Auto,
        collision_run_time(&c),
        move |run, _| {
            let et = run.tangential_ratio();
            let text = format!(
                "v_t'/v_t (impulse) = {et:.6}; ω'R = {:.4e} m/s; e = {:.4}; KE after / before = {:.4}",
                run.spin_times_radius,
                run.restitution(),
                run.final_kinetic_energy / run.initial_energy
            );
            let energy_ok = run.final_kinetic_energy <= run.initial_energy * (1.0 + 1e-9);
            if !run.separated || !energy_ok {
                Err(format!("did not separate or gained energy; {text}"))
            } else if friction == 0.0 {
                if (et - 1.0).abs() <= 1e-9 && run.spin_times_radius == 0.0 {
                    Ok(format!(
                        "check: no tangential impulse (|v_t'/v_t − 1| ≤ 1e-9), no spin, KE not increased; {text}"
                    ))
                } else {
                    Err(format!("tangential force without friction; {text}"))
                }
            } else if (-1.0..=1.0).contains(&et) {
                Ok(format!(
                    "check: KE not increased, −1 ≤ v_t'/v_t ≤ 1; {text}"
                ))
            } else {
                Err(format!("tangential restitution outside [−1, 1]; {text}"))
            }
        },
    )
}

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

/// The hard impact of the time-step cases: Chung & Ooi's glass spheres (test 1), elastic,
/// each at 10 m/s.
fn hard_impact() -> Collision {
    collision(glass(), 0.01, 20.0, 0.0, false)
}

/// The hard impact with dt = `factor` × the stability limit, forced or not.
pub fn time_step_case(factor: f64, force: bool, expected: Outcome) -> StabilityCase {
    let c = hard_impact();
    let name = format!(
        "dt = {factor} × stability limit{}: glass impact (Chung & Ooi test 1, each at 10 m/s)",
        if force { " with --force-dt" } else { "" }
    );
    let mut case = pair_case(
        &name,
        expected,
        &collision_scene(&c),
        StepChoice::LimitMultiple { factor, force },
        collision_run_time(&c),
        |run, built| {
            let text = format!(
                "e = {:.4}, δ_max = {:.2} % of R (Hertz {:.2} %), {} steps, t_c/dt = {:.2}, KE after / before = {:.3}",
                run.restitution(),
                100.0 * run.max_overlap_fraction,
                100.0
                    * hertz_max_overlap(
                        c.effective_mass(),
                        c.effective_radius(),
                        c.coefficients().effective_youngs_modulus,
                        c.speed
                    )
                    / c.radius,
                run.steps,
                built.timestep.contact_time / run.dt,
                run.final_kinetic_energy / run.initial_energy
            );
            let e = run.restitution();
            if run.separated && (e - 1.0).abs() <= COARSE_RESTITUTION_BOUND {
                Ok(format!(
                    "check: stable, separates, |e − 1| ≤ {COARSE_RESTITUTION_BOUND} (coarse but bounded); {text}"
                ))
            } else {
                Err(format!(
                    "separated: {}, |e − 1| = {:.3} above {COARSE_RESTITUTION_BOUND}: energy not conserved; {text}",
                    run.separated,
                    (e - 1.0).abs()
                ))
            }
        },
    );
    if case.outcome == Outcome::Refused && !case.detail.contains("time.dt") {
        case.outcome = Outcome::Unphysical;
        case.detail = format!("refused, but not for time.dt: {}", case.detail);
    }
    case
}

/// The time-step cases: 0.5× and 1× the limit run, 2× is refused unless forced; forced, 2× and
/// 10× the limit are expected to be stopped by the guard (2× by its energy balance).
pub fn time_step_cases() -> Vec<StabilityCase> {
    let limit_note = "the limit of this scene is the Rayleigh time (t_c/3.1), not the contact's \
                      integrator limit (about t_c/2): stable, but only a few steps per contact; \
                      dt = auto takes t_c/50";
    vec![
        time_step_case(0.5, false, Outcome::Passed).with_note(limit_note),
        time_step_case(1.0, false, Outcome::Passed).with_note(limit_note),
        time_step_case(2.0, false, Outcome::Refused),
        time_step_case(2.0, true, Outcome::Caught).with_note(
            "forced, 2x: the collision gains energy in its one or two steps of contact (e ≈ 1.93), \
             which neither the kinetic-energy test (10x, every 10 steps) nor the overlap test \
             (below 10 % of R) sees; the energy balance does (the energy rose by about 270 % of \
             what was in motion, limit 50 %); at 1x the balance finds about 11 %",
        ),
        time_step_case(10.0, true, Outcome::Caught),
    ]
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

/// Run the whole matrix.
pub fn run_matrix() -> StabilityReport {
    let mut cases: Vec<StabilityCase> = YOUNGS_MODULI
        .iter()
        .map(|&e| youngs_modulus_case(e))
        .collect();
    cases.extend(impact_speed_cases());
    cases.push(elastic_energy_case());
    cases.push(overdamped_case());
    cases.push(friction_case(0.0));
    cases.push(friction_case(1.0));
    cases.extend(initial_overlap_cases());
    cases.push(dense_packing_case(150));
    cases.extend(time_step_cases());
    cases.push(multisphere_case(16));
    StabilityReport { cases }
}

/// The matrix as text: one row per case (outcome, expected, name), the detail indented below.
pub fn format_matrix(report: &StabilityReport) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{:>3}  {:<10} {:<10} case", "#", "outcome", "expected");
    for (i, c) in report.cases.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:>3}  {:<10} {:<10} {}{}",
            i + 1,
            c.outcome.as_str(),
            c.expected.as_str(),
            c.name,
            if c.as_expected() {
                ""
            } else {
                "   <-- UNEXPECTED"
            }
        );
        let _ = writeln!(out, "{:>27}{}", "", c.detail);
        if let Some(note) = &c.note {
            let _ = writeln!(out, "{:>27}note: {note}", "");
        }
    }
    let count = |o: Outcome| report.cases.iter().filter(|c| c.outcome == o).count();
    let unexpected = report.cases.iter().filter(|c| !c.as_expected()).count();
    let _ = writeln!(
        out,
        "\n{} cases: {} passed, {} refused, {} caught, {} unphysical; {} not as expected",
        report.cases.len(),
        count(Outcome::Passed),
        count(Outcome::Refused),
        count(Outcome::Caught),
        count(Outcome::Unphysical),
        unexpected
    );
    out
}

impl std::fmt::Display for StabilityReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&format_matrix(self))
    }
}
