//! `lscd verify stability` and `work-precision` as tests: every stiff or extreme case must
//! have its expected outcome (passed, refused, caught or unphysical), and the time-step sweep of
//! the elastic impact must converge at second order.

use lsc_daemon::verify::precision::{
    GrainPileSettings, PackingSettings, WorkPrecisionReport, WorkPrecisionSettings, elastic_sweep,
    grain_pile_sweep, hertz_contact_time_constant, observed_order, packing_sweep, plot_svg,
};
use lsc_daemon::verify::stability::{
    self, Outcome, StabilityCase, YOUNGS_MODULI, dense_packing_case, elastic_energy_case,
    friction_case, initial_overlap_case, multisphere_case, overdamped_case, time_step_case,
};
use lsc_shared::scene::Material;

/// Assert the case had its expected outcome (and that it is the one this test expects).
fn check(case: StabilityCase, expected: Outcome) {
    assert_eq!(
        case.expected, expected,
        "{}: expectation changed",
        case.name
    );
    assert!(
        case.as_expected(),
        "{}: expected {}, got {}: {}",
        case.name,
        case.expected.as_str(),
        case.outcome.as_str(),
        case.detail
    );
    for f in &case.figures {
        assert!(
            f.value.is_finite(),
            "{}: figure {} not finite",
            case.name,
            f.name
        );
    }
}

#[test]
fn soft_rubber_modulus_runs_and_dt_scales() {
    check(stability::youngs_modulus_case(1e6), Outcome::Passed);
}

#[test]
fn paper_modulus_runs_and_dt_scales() {
    check(stability::youngs_modulus_case(1e7), Outcome::Passed);
}

#[test]
fn gigapascal_modulus_runs_and_dt_scales() {
    check(stability::youngs_modulus_case(1e9), Outcome::Passed);
}

#[test]
fn aluminium_modulus_runs_and_dt_scales() {
    check(stability::youngs_modulus_case(7e10), Outcome::Passed);
}

#[test]
fn aluminium_oxide_modulus_runs_and_dt_scales() {
    check(stability::youngs_modulus_case(3.8e11), Outcome::Passed);
}

#[test]
fn modulus_sweep_spans_one_megapascal_to_380_gigapascal() {
    assert_eq!(YOUNGS_MODULI.first(), Some(&1e6));
    assert_eq!(YOUNGS_MODULI.last(), Some(&3.8e11));
}

#[test]
fn paper_material_at_1_m_per_s_runs() {
    check(
        stability::impact_speed_case(
            "paper",
            Material::default(),
            8.55e-3 / 2.0,
            1.0,
            Outcome::Passed,
        ),
        Outcome::Passed,
    );
}

#[test]
fn paper_material_at_10_m_per_s_is_caught_by_the_overlap_guard() {
    let case = stability::impact_speed_case(
        "paper",
        Material::default(),
        8.55e-3 / 2.0,
        10.0,
        Outcome::Caught,
    );
    assert!(case.detail.contains("overlap"), "{}", case.detail);
    check(case, Outcome::Caught);
}

#[test]
fn glass_at_10_m_per_s_each_runs() {
    let cases = stability::impact_speed_cases();
    let glass = cases
        .into_iter()
        .find(|c| c.name.contains("glass"))
        .expect("a glass case");
    check(glass, Outcome::Passed);
}

#[test]
fn elastic_collision_conserves_energy() {
    check(elastic_energy_case(), Outcome::Passed);
}

#[test]
fn overdamped_collision_never_attracts_or_sticks() {
    check(overdamped_case(), Outcome::Passed);
}

#[test]
fn frictionless_oblique_impact_has_no_tangential_force() {
    check(friction_case(0.0), Outcome::Passed);
}

#[test]
fn friction_one_oblique_impact_runs() {
    check(friction_case(1.0), Outcome::Passed);
}

#[test]
fn initial_overlap_inside_the_limit_runs_with_the_default_impact_speed() {
    // The builder counts the elastic release speed in the default impact speed, so the stored
    // energy coming free is not mistaken for a blow-up.
    let case = initial_overlap_case(0.99, false, Outcome::Passed);
    assert!(case.detail.contains("no energy gained"), "{}", case.detail);
    check(case, Outcome::Passed);
}

#[test]
fn initial_overlap_inside_the_limit_runs_with_the_release_speed_declared() {
    check(
        initial_overlap_case(0.99, true, Outcome::Passed),
        Outcome::Passed,
    );
}

#[test]
fn initial_overlap_beyond_the_limit_is_refused_with_field_value_and_limit() {
    let case = initial_overlap_case(1.01, false, Outcome::Refused);
    assert!(case.detail.contains("position"), "{}", case.detail);
    assert!(case.detail.contains("10.10 %"), "{}", case.detail);
    assert!(
        case.detail.contains("guard.max_overlap_fraction = 0.1"),
        "{}",
        case.detail
    );
    check(case, Outcome::Refused);
}

#[test]
fn dense_packing_under_ten_g_settles() {
    check(dense_packing_case(150), Outcome::Passed);
}

#[test]
fn half_the_stability_limit_runs() {
    check(time_step_case(0.5, false, Outcome::Passed), Outcome::Passed);
}

#[test]
fn the_stability_limit_itself_runs() {
    check(time_step_case(1.0, false, Outcome::Passed), Outcome::Passed);
}

#[test]
fn twice_the_stability_limit_is_refused_naming_time_dt() {
    let case = time_step_case(2.0, false, Outcome::Refused);
    assert!(case.detail.contains("time.dt"), "{}", case.detail);
    assert!(case.detail.contains("--force-dt"), "{}", case.detail);
    check(case, Outcome::Refused);
}

#[test]
fn twice_the_limit_forced_is_caught_by_the_energy_balance() {
    // The collision gains energy in one or two steps of contact (e ≈ 1.93): neither the
    // kinetic-energy jump (10x) nor the overlap (below 10 % of R) sees it; the balance does.
    let case = time_step_case(2.0, true, Outcome::Caught);
    assert!(
        case.detail.contains("energy created from nothing"),
        "{}",
        case.detail
    );
    check(case, Outcome::Caught);
    // At the limit itself the balance finds about a tenth created, well below its limit of
    // one half (so it does not trip on what runs today).
    let at_limit = time_step_case(1.0, false, Outcome::Passed);
    let created = at_limit
        .figures
        .iter()
        .find(|f| f.name.starts_with("largest energy created"))
        .map(|f| f.value);
    assert!(
        created.is_some_and(|c| (0.0..0.25).contains(&c)),
        "{created:?}: {}",
        at_limit.detail
    );
}

#[test]
fn ten_times_the_limit_forced_is_caught_by_the_guard() {
    let case = time_step_case(10.0, true, Outcome::Caught);
    assert!(case.detail.contains("stability guard"), "{}", case.detail);
    check(case, Outcome::Caught);
}

#[test]
fn pile_of_aspect_ratio_five_grains_settles() {
    check(multisphere_case(16), Outcome::Passed);
}

#[test]
fn tangential_limit_is_shorter_than_the_normal_one_for_the_paper_material() {
    let m = Material::default();
    let c = lsc_engine::physics::PairCoefficients::new(&m, &m);
    let r: f64 = 8.55e-3 / 2.0;
    let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (m_eff, r_eff) = (mass / 2.0, r / 2.0);
    let tangential =
        lsc_engine::physics::timestep::tangential_stability_limit(m_eff, r_eff, &c, 0.5);
    let normal = lsc_engine::physics::timestep::contact_stability_limit(m_eff, r_eff, &c, 0.5);
    assert!(
        tangential > 0.0 && tangential < normal / 2.0,
        "{tangential} vs {normal}"
    );
    // The builder checks the smaller of the two for a frictional pair.
    let pair = lsc_engine::physics::timestep::pair_stability_limit(m_eff, r_eff, &c, 0.5);
    assert_eq!(pair, tangential);
}

fn quick_settings() -> WorkPrecisionSettings {
    WorkPrecisionSettings {
        min_wall_seconds: 0.0,
        packing: None,
        grains: None,
        ..WorkPrecisionSettings::default()
    }
}

#[test]
fn elastic_impact_converges_at_second_order_with_errors_falling_with_dt() {
    let sweep = elastic_sweep(&quick_settings());
    assert!(sweep.levels.len() >= 5);
    for w in sweep.levels.windows(2) {
        assert!(w[1].dt < w[0].dt, "levels must refine");
    }
    for o in &sweep.observables {
        let order = o.order.unwrap_or(f64::NAN);
        assert!(
            order >= 1.5,
            "{}: order {order}, errors {:?}",
            o.name,
            o.errors
        );
        for w in o.errors.windows(2) {
            assert!(
                w[1] < w[0],
                "{}: errors do not fall with dt: {:?}",
                o.name,
                o.errors
            );
        }
    }
}

#[test]
fn order_fit_recovers_a_known_power_and_skips_round_off() {
    let dts = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5];
    let errors: Vec<f64> = dts.iter().map(|d| 3.0 * d * d).collect();
    let (p, n) = observed_order(&dts, &errors).expect("fit");
    assert!((p - 2.0).abs() < 1e-12 && n == 5, "{p} {n}");
    let with_floor = [1e-4, 2.5e-5, 0.0, 1e-15, f64::NAN];
    assert!(observed_order(&dts, &with_floor).is_none());
}

#[test]
fn exact_hertz_constant_is_the_rounded_one_of_the_notes() {
    // Hertz: t_c = 2.94 δ_max / v.
    let c = hertz_contact_time_constant();
    assert!((c - 2.943).abs() < 1e-3, "{c}");
    // and 2.868 = C (15/16)^(2/5) to four digits.
    assert!((c * (15.0f64 / 16.0).powf(0.4) - 2.868).abs() < 5e-4);
}

#[test]
fn small_packing_sweep_gives_finite_compressive_stress_and_converges() {
    let packing = PackingSettings {
        spheres: 175,
        shear_time: 0.01,
        settle_time: 0.2,
        ..PackingSettings::default()
    };
    let sweep = packing_sweep(&packing, &[25.0, 50.0, 100.0], 800.0).expect("packing sweep");
    let phi = &sweep.observables[0];
    let pressure = &sweep.observables[1];
    assert!(
        phi.reference > 0.4 && phi.reference < 0.75,
        "φ = {}",
        phi.reference
    );
    assert!(
        pressure.reference > 0.0,
        "compression must be positive: {}",
        pressure.reference
    );
    for o in &sweep.observables {
        assert!(
            o.values.iter().all(|v| v.is_finite()),
            "{}: {:?}",
            o.name,
            o.values
        );
        assert!(o.errors[2] < o.errors[0], "{}: {:?}", o.name, o.errors);
    }
    assert!(sweep.notes.iter().any(|n| n.contains("θx")));
}

#[test]
fn small_falling_grain_sweep_gives_finite_alignment_angles() {
    // Long enough for the lowest grains to reach the floor.
    let settings = GrainPileSettings {
        bodies: 6,
        fall_time: 0.06,
    };
    let sweep = grain_pile_sweep(&settings, &[25.0, 50.0, 100.0], 400.0).expect("grain sweep");
    let theta = &sweep.observables[0];
    assert!(
        theta.reference > 0.0 && theta.reference <= std::f64::consts::FRAC_PI_2,
        "θx = {}",
        theta.reference
    );
    for o in &sweep.observables {
        assert!(
            o.values.iter().all(|v| v.is_finite()),
            "{}: {:?}",
            o.name,
            o.values
        );
        assert!(o.errors[2] < o.errors[0], "{}: {:?}", o.name, o.errors);
    }
}

#[test]
fn svg_plot_has_one_line_per_observable() {
    let report = WorkPrecisionReport {
        sweeps: vec![elastic_sweep(&quick_settings())],
        not_reported: Vec::new(),
    };
    let svg = plot_svg(&report).expect("plot");
    assert!(svg.starts_with("<svg"));
    assert!(
        svg.matches("<polyline").count() >= 3,
        "a line per elastic observable"
    );
    for o in &report.sweeps[0].observables {
        let escaped = o
            .name
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;");
        assert!(svg.contains(&escaped), "legend lacks {}", o.name);
    }
}
