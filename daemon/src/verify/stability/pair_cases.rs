//! The cases of one collision: Young's modulus, impact speed, elasticity, overdamping,
//! friction and the time step.

use super::pair::{
    PairRun, StepChoice, build_with_step, collision, collision_run_time, collision_scene,
    elastic_paper, pair_case, paper_radius,
};
use super::{
    COARSE_RESTITUTION_BOUND, ELASTIC_ENERGY_BOUND, ELASTIC_RESTITUTION_BOUND,
    OVERDAMPED_NORMAL_DAMPING, Outcome, PROJECTED_SIMULATED_TIME, REFERENCE_MODULUS, StabilityCase,
};
use crate::verify::collision::{Collision, glass};
use lsc_engine::physics::timestep::hertz_max_overlap;
use lsc_shared::scene::Material;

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
