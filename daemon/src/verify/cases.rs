//! Built-in verification cases (`lscd verify`): binary collisions integrated by the real engine
//! (built from scenes, as a user's would be) against analytic results — Hertz elastic impact,
//! visco-elastic restitution (series and Padé forms), Coulomb-impulse oblique impact — and
//! against the same collision integrated with ever smaller steps where no closed form holds.
//! Every expected value is computed here from its formula; nothing is pasted.

use super::collision::{
    Collision, glass, restitution_pade, restitution_series, scaled_impact_speed,
};
use lsc_engine::physics::TimeStepReport;
use lsc_engine::physics::timestep::{hertz_max_overlap, rayleigh_time};
use lsc_engine::scene::paper::{PAPER_DIAMETER, PAPER_SHEAR_VELOCITY};
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::{
    DEFAULT_STEPS_PER_CONTACT, Material, RESTITUTION_STEPS_PER_CONTACT, TimeStep,
};
use serde::Serialize;

/// One verification result.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    /// What was simulated.
    pub name: String,
    /// Which observable.
    pub quantity: String,
    /// Value from the formula or the converged reference.
    pub expected: f64,
    /// Value from the engine.
    pub measured: f64,
    /// |measured − expected| / |expected| (absolute error when expected is 0).
    pub rel_error: f64,
    /// Largest accepted `rel_error`.
    pub tolerance: f64,
    /// `rel_error <= tolerance`.
    pub passed: bool,
}

impl Case {
    fn new(
        name: impl Into<String>,
        quantity: impl Into<String>,
        expected: f64,
        measured: f64,
        tolerance: f64,
    ) -> Self {
        let rel_error = if expected == 0.0 {
            (measured - expected).abs()
        } else {
            ((measured - expected) / expected).abs()
        };
        Self {
            name: name.into(),
            quantity: quantity.into(),
            expected,
            measured,
            rel_error,
            tolerance,
            passed: rel_error.is_finite() && rel_error <= tolerance,
        }
    }
}

/// A table of informational values (a curve against a parameter).
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// What the table shows.
    pub title: String,
    /// Column headings.
    pub columns: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

/// Everything `lscd verify` reports.
#[derive(Debug, Clone, Serialize, Default)]
pub struct VerifyReport {
    /// Pass/fail cases.
    pub cases: Vec<Case>,
    /// Curves shown alongside.
    pub curves: Vec<Curve>,
}

impl VerifyReport {
    /// True when every case passed.
    pub fn all_passed(&self) -> bool {
        self.cases.iter().all(|c| c.passed)
    }
}

fn elastic_cases(report: &mut VerifyReport) {
    let paper_elastic = Material {
        friction: 0.0,
        normal_damping: 0.0,
        ..Material::default()
    };
    let setups = [
        (
            "elastic impact, two free glass spheres (Chung & Ooi test 1), 20 m/s",
            Collision {
                material: glass(),
                radius: 0.01,
                speed: 20.0,
                angle: 0.0,
                fixed_target: false,
                steps_per_contact: 2000.0,
            },
        ),
        (
            "elastic impact, paper sphere on a fixed sphere, 0.5 m/s",
            Collision {
                material: paper_elastic,
                radius: PAPER_DIAMETER / 2.0,
                speed: 0.5,
                angle: 0.0,
                fixed_target: true,
                steps_per_contact: 2000.0,
            },
        ),
    ];
    for (name, c) in setups {
        let res = c.run();
        let e_star = c.coefficients().effective_youngs_modulus;
        report.cases.push(Case::new(
            name,
            "contact time (overlap > 0), s; Hertz 2.868 (m*²/(R* E*² v))^(1/5)",
            c.hertz_contact_time(),
            res.overlap_time,
            5e-3,
        ));
        report.cases.push(Case::new(
            name,
            "maximum overlap, m; Hertz [15 m* v²/(16 E* √R*)]^(2/5)",
            hertz_max_overlap(c.effective_mass(), c.effective_radius(), e_star, c.speed),
            res.max_overlap,
            5e-3,
        ));
        report.cases.push(Case::new(
            name,
            "coefficient of restitution",
            1.0,
            res.restitution,
            1e-6,
        ));
    }
}

fn viscoelastic_cases(report: &mut VerifyReport) {
    // Weak damping: v* ≤ 0.2 over 0.01–2 m/s, where the series and the Padé form hold.
    let weak = Material {
        friction: 0.0,
        normal_damping: 3e-6,
        ..Material::default()
    };
    let paper = Material {
        friction: 0.0,
        ..Material::default()
    };
    let speeds = [0.01, 0.03, 0.1, 0.3, 1.0, 2.0];
    let mut weak_rows = Vec::new();
    for &v in &speeds {
        let c = Collision {
            material: weak,
            radius: PAPER_DIAMETER / 2.0,
            speed: v,
            angle: 0.0,
            fixed_target: false,
            steps_per_contact: 2000.0,
        };
        let vs = scaled_impact_speed(&c);
        let e = c.run().restitution;
        let name = format!(
            "visco-elastic impact, A_n = {:e} s, v = {v} m/s (v* = {vs:.3})",
            weak.normal_damping
        );
        report.cases.push(Case::new(
            &name,
            "restitution vs series 1 − C1 v*² + C2 v*⁴",
            restitution_series(vs),
            e,
            1e-3,
        ));
        report.cases.push(Case::new(
            &name,
            "restitution vs Padé (Müller & Pöschel 2011)",
            restitution_pade(vs),
            e,
            1e-3,
        ));
        weak_rows.push(vec![v, vs, e, restitution_series(vs), restitution_pade(vs)]);
    }
    report.curves.push(Curve {
        title: format!(
            "restitution e(v), weak damping A_n = {:e} s",
            weak.normal_damping
        ),
        columns: vec![
            "v m/s".into(),
            "v*".into(),
            "e measured".into(),
            "series".into(),
            "Padé".into(),
        ],
        rows: weak_rows,
    });

    // The paper's material: v* ≈ 1, outside the series. Reference: the same collision with ever
    // smaller steps; the step of dt = auto must agree with the converged value.
    let mut rows = Vec::new();
    for &v in &speeds {
        let base = Collision {
            material: paper,
            radius: PAPER_DIAMETER / 2.0,
            speed: v,
            angle: 0.0,
            fixed_target: false,
            steps_per_contact: DEFAULT_STEPS_PER_CONTACT,
        };
        let levels: Vec<f64> = (0..5)
            .map(|k| {
                Collision {
                    steps_per_contact: base.steps_per_contact * 4f64.powi(k),
                    ..base
                }
                .run()
                .restitution
            })
            .collect();
        // Observed order from the three finest levels, then Richardson extrapolation to dt → 0.
        let (order, converged) = extrapolated(levels[2], levels[3], levels[4]);
        let vs = scaled_impact_speed(&base);
        let name = format!("visco-elastic impact, paper material, v = {v} m/s (v* = {vs:.3})");
        report.cases.push(Case::new(
            &name,
            "restitution at dt = t_c/12800 vs extrapolated dt → 0 (convergence)",
            converged,
            levels[4],
            1e-3,
        ));
        report.cases.push(Case::new(
            &name,
            format!(
                "restitution at dt = t_c/{} (dt = auto) vs extrapolated dt → 0",
                DEFAULT_STEPS_PER_CONTACT
            ),
            converged,
            levels[0],
            3e-2,
        ));
        rows.push(vec![
            v,
            vs,
            levels[0],
            levels[1],
            levels[2],
            levels[3],
            levels[4],
            converged,
            order,
            restitution_pade(vs),
        ]);
    }
    report.curves.push(Curve {
        title: "restitution e(v), paper material; columns: dt = t_c/50 · 4^-k, k = 0…4".into(),
        columns: vec![
            "v m/s".into(),
            "v*".into(),
            "t_c/50".into(),
            "t_c/200".into(),
            "t_c/800".into(),
            "t_c/3200".into(),
            "t_c/12800".into(),
            "dt → 0".into(),
            "order".into(),
            "Padé".into(),
        ],
        rows,
    });
}

fn oblique_cases(report: &mut VerifyReport) {
    let material = Material::default();
    let speed = 0.1;
    let mut rows = Vec::new();
    for deg in (0..=85).step_by(5) {
        let theta = (deg as f64).to_radians();
        let c = Collision {
            material,
            radius: PAPER_DIAMETER / 2.0,
            speed,
            angle: theta,
            fixed_target: true,
            steps_per_contact: 1000.0,
        };
        let res = c.run();
        let e = res.impulse_restitution;
        let mu = material.friction;
        let sliding = theta.tan() > 3.5 * mu * (1.0 + e);
        let name =
            format!("oblique impact on a fixed sphere, paper material, {speed} m/s at {deg}°");
        if deg == 0 {
            report.cases.push(Case::new(
                &name,
                "rebound spin ω'R / V (normal incidence)",
                0.0,
                res.spin_times_radius / speed,
                1e-9,
            ));
        }
        if sliding && deg >= 60 {
            let cot = 1.0 / theta.tan();
            report.cases.push(Case::new(
                &name,
                "tangential restitution (impulse) vs gross sliding 1 − μ(1+e) cot θ",
                1.0 - mu * (1.0 + e) * cot,
                res.impulse_tangential_ratio,
                5e-3,
            ));
            report.cases.push(Case::new(
                &name,
                "rebound spin ω'R vs gross sliding (5/2) μ (1+e) V cos θ, m/s",
                2.5 * mu * (1.0 + e) * speed * theta.cos(),
                res.spin_times_radius,
                1e-2,
            ));
        }
        rows.push(vec![
            deg as f64,
            e,
            res.impulse_tangential_ratio,
            res.spin_times_radius / (speed * theta.sin().max(1e-300)),
            if sliding { 1.0 } else { 0.0 },
        ]);
    }
    report.curves.push(Curve {
        title: format!(
            "oblique impact on a fixed sphere, {speed} m/s: tangential restitution and ω'R/(V sin θ) \
             (rigid sticking limits 5/7 and 5/7); sliding = 1 where tan θ > 3.5 μ (1+e)"
        ),
        columns: vec!["angle °".into(), "e".into(), "v_t'/v_t".into(), "ω'R/(V sin θ)".into(), "sliding".into()],
        rows,
    });
}

fn paper_material_cases(report: &mut VerifyReport) {
    let material = Material::default();
    let base = Collision {
        material,
        radius: PAPER_DIAMETER / 2.0,
        speed: PAPER_SHEAR_VELOCITY,
        angle: 0.0,
        fixed_target: false,
        steps_per_contact: DEFAULT_STEPS_PER_CONTACT,
    };
    let name =
        format!("paper material (Table I), two free spheres at V_x = {PAPER_SHEAR_VELOCITY} m/s");
    let coarse = base.run();
    let fine = Collision {
        steps_per_contact: 12800.0,
        ..base
    }
    .run();
    report.cases.push(Case::new(
        &name,
        "contact time (force > 0), s, at dt = t_c/50 vs dt = t_c/12800",
        fine.force_time,
        coarse.force_time,
        2.5e-2,
    ));
    report.cases.push(Case::new(
        &name,
        "restitution at dt = t_c/50 vs dt = t_c/12800",
        fine.restitution,
        coarse.restitution,
        1e-2,
    ));
    // dt = auto of a scene of such spheres at this speed: the formula vs what the builder chose,
    // at the default steps per contact and at the accuracy rule for restitution.
    let tc = base.hertz_contact_time();
    let tr = rayleigh_time(
        base.radius,
        material.density,
        material.shear_modulus(),
        material.poisson_ratio,
    );
    for steps_per_contact in [DEFAULT_STEPS_PER_CONTACT, RESTITUTION_STEPS_PER_CONTACT] {
        let mut scene = base.scene();
        scene.time.dt = TimeStep::Auto;
        scene.time.steps_per_contact = steps_per_contact;
        let built = build(&scene, BuildOptions::default()).expect("valid scene");
        let expected =
            TimeStepReport::automatic_dt(tc, tr, built.timestep.stability_limit, steps_per_contact);
        report.cases.push(Case::new(
            &name,
            format!(
                "dt = auto with time.steps_per_contact = {steps_per_contact}, s: \
                 min(t_c/{steps_per_contact}, 0.2 t_R)"
            ),
            expected,
            built.timestep.dt,
            1e-12,
        ));
    }
}

/// The accuracy rule for restitution (`time.steps_per_contact` =
/// [`RESTITUTION_STEPS_PER_CONTACT`]): one step for every impact, t_c/N of the fastest (two free
/// spheres at 2 m/s, the shortest contact); every slower or fixed-partner impact has a longer
/// contact, so more steps. Each against the same collision extrapolated to dt → 0 from
/// t_c/800, /3200, /12800 of its own contact time, within 0.3 %.
fn restitution_rule_cases(report: &mut VerifyReport) {
    let fastest = Collision {
        material: Material::default(),
        radius: PAPER_DIAMETER / 2.0,
        speed: 2.0,
        angle: 0.0,
        fixed_target: false,
        steps_per_contact: RESTITUTION_STEPS_PER_CONTACT,
    };
    let dt = fastest.hertz_contact_time() / RESTITUTION_STEPS_PER_CONTACT;
    let default_dt = fastest.hertz_contact_time() / DEFAULT_STEPS_PER_CONTACT;
    let mut rows = Vec::new();
    for fixed_target in [false, true] {
        for v in [0.01, 0.038, 0.1, 0.5, 1.0, 2.0] {
            let base = Collision {
                speed: v,
                fixed_target,
                ..fastest
            };
            let at = |steps_per_contact: f64| {
                Collision {
                    steps_per_contact,
                    ..base
                }
                .run()
                .restitution
            };
            let (_, converged) = extrapolated(at(800.0), at(3200.0), at(12800.0));
            let rule = at(base.hertz_contact_time() / dt);
            let default = at(base.hertz_contact_time() / default_dt);
            let partner = if fixed_target { "a fixed" } else { "a free" };
            report.cases.push(Case::new(
                format!("visco-elastic impact, paper material, on {partner} sphere at {v} m/s"),
                format!(
                    "restitution at dt = t_c(2 m/s)/{RESTITUTION_STEPS_PER_CONTACT} (the accuracy \
                     rule) vs extrapolated dt → 0"
                ),
                converged,
                rule,
                3e-3,
            ));
            rows.push(vec![
                if fixed_target { 1.0 } else { 0.0 },
                v,
                converged,
                default / converged - 1.0,
                rule / converged - 1.0,
            ]);
        }
    }
    report.curves.push(Curve {
        title: format!(
            "restitution error of the paper's material with one step for all impacts: \
             t_c(2 m/s)/{} (dt = auto at impact_speed 2 m/s) and t_c(2 m/s)/{RESTITUTION_STEPS_PER_CONTACT} \
             (steps_per_contact = {RESTITUTION_STEPS_PER_CONTACT})",
            DEFAULT_STEPS_PER_CONTACT
        ),
        columns: vec![
            "fixed".into(),
            "v m/s".into(),
            "e (dt → 0)".into(),
            "error default".into(),
            "error rule".into(),
        ],
        rows,
    });
}

/// Observed order and Richardson extrapolation to dt → 0 from one value at three steps, each 4
/// times shorter than the last: `(order, extrapolated value)`.
fn extrapolated(coarse: f64, middle: f64, fine: f64) -> (f64, f64) {
    let order = ((coarse - middle) / (middle - fine)).abs().ln() / 4f64.ln();
    (order, fine + (fine - middle) / (4f64.powf(order) - 1.0))
}

/// Run every verification case.
pub fn run_all() -> VerifyReport {
    let mut report = VerifyReport::default();
    elastic_cases(&mut report);
    viscoelastic_cases(&mut report);
    oblique_cases(&mut report);
    paper_material_cases(&mut report);
    restitution_rule_cases(&mut report);
    report
}

/// The report as a text table.
pub fn format_report(r: &VerifyReport) -> String {
    let mut out = String::new();
    for c in &r.curves {
        out.push_str(&format!("\n{}\n", c.title));
        out.push_str(
            &c.columns
                .iter()
                .map(|h| format!("{h:>14}"))
                .collect::<String>(),
        );
        out.push('\n');
        for row in &c.rows {
            out.push_str(&row.iter().map(|v| format!("{v:>14.6}")).collect::<String>());
            out.push('\n');
        }
    }
    out.push('\n');
    for c in &r.cases {
        out.push_str(&format!(
            "{} {}\n    {}: expected {:.6e}, measured {:.6e}, rel. error {:.2e} (tolerance {:.1e})\n",
            if c.passed { "PASS" } else { "FAIL" },
            c.name,
            c.quantity,
            c.expected,
            c.measured,
            c.rel_error,
            c.tolerance
        ));
    }
    let failed = r.cases.iter().filter(|c| !c.passed).count();
    out.push_str(&format!("\n{} cases, {} failed\n", r.cases.len(), failed));
    out
}

impl std::fmt::Display for VerifyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&format_report(self))
    }
}
