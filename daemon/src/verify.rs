//! Built-in verification cases (`lscd verify`): binary collisions integrated by the real engine
//! (built from scenes, as a user's would be) against analytic results — Hertz elastic impact,
//! visco-elastic restitution (series and Padé forms), Coulomb-impulse oblique impact — and
//! against the same collision integrated with ever smaller steps where no closed form holds.
//! Every expected value is computed here from its formula; nothing is pasted.

use crate::math::{dot, norm, sub};
use crate::physics::timestep::{hertz_contact_time, hertz_max_overlap, rayleigh_time};
use crate::physics::{PairCoefficients, TimeStepReport};
use crate::scene::{BuildOptions, build};
use lsc_shared::scene::{Domain, Material, Scene, SphereSpec, TimeStep};
use serde::Serialize;
use std::f64::consts::PI;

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

/// Paper sphere diameter d_p, m.
pub const PAPER_DIAMETER: f64 = 8.55e-3;
/// Paper shear velocity V_x, m/s.
pub const PAPER_SHEAR_SPEED: f64 = 0.038;

/// A two-sphere collision to integrate.
#[derive(Debug, Clone, Copy)]
pub struct Collision {
    /// Material of both spheres.
    pub material: Material,
    /// Radius of both spheres, m.
    pub radius: f64,
    /// Relative approach speed, m/s.
    pub speed: f64,
    /// Angle of incidence from the normal, rad.
    pub angle: f64,
    /// The target sphere is kinematic (fixed) instead of free.
    pub fixed_target: bool,
    /// Steps per elastic Hertz contact time.
    pub steps_per_contact: f64,
}

/// What a collision produced.
#[derive(Debug, Clone, Copy, Default)]
pub struct CollisionResult {
    /// Duration of ξ > 0, s (crossings interpolated linearly).
    pub overlap_time: f64,
    /// Duration of a non-zero contact force, s.
    pub force_time: f64,
    /// Largest overlap, m.
    pub max_overlap: f64,
    /// Normal coefficient of restitution.
    pub restitution: f64,
    /// Tangential velocity after / before (of the centre, relative to the target).
    pub tangential_ratio: f64,
    /// Rebound spin of the projectile times its radius, m/s (positive = rolling sense).
    pub spin_times_radius: f64,
    /// Normal restitution from the normal impulse, J_n/(m* v_n) − 1 (the normal turns during an
    /// oblique contact on a sphere, so this is the definition the impulse theory uses).
    pub impulse_restitution: f64,
    /// Tangential restitution from the tangential impulse, 1 + J_t/(m v_t) (J_t opposes v_t).
    pub impulse_tangential_ratio: f64,
    /// Time step used, s.
    pub dt: f64,
    /// Wall seconds spent stepping.
    pub wall_seconds: f64,
}

impl Collision {
    /// Effective mass of the pair, kg.
    pub fn effective_mass(&self) -> f64 {
        let m = self.material.density * 4.0 / 3.0 * PI * self.radius.powi(3);
        if self.fixed_target { m } else { m / 2.0 }
    }

    /// Effective radius R*, m.
    pub fn effective_radius(&self) -> f64 {
        self.radius / 2.0
    }

    /// Contact constants of the pair.
    pub fn coefficients(&self) -> PairCoefficients {
        PairCoefficients::new(&self.material, &self.material)
    }

    /// Elastic Hertz contact time at this speed, s.
    pub fn hertz_contact_time(&self) -> f64 {
        hertz_contact_time(
            self.effective_mass(),
            self.effective_radius(),
            self.coefficients().effective_youngs_modulus,
            self.speed,
        )
    }

    /// The scene of this collision: the target at the origin, the projectile on the +x side moving
    /// in the x–y plane at `angle` from −x, placed so that the line of centres is along x at the
    /// moment of first contact, 1 % of the radius (along x) before it.
    pub fn scene(&self) -> Scene {
        let r = self.radius;
        let dir = [-self.angle.cos(), self.angle.sin(), 0.0];
        let travel = 0.01 * r / self.angle.cos().max(1e-3);
        let start = [2.0 * r - travel * dir[0], -travel * dir[1], 0.0];
        let (v_projectile, v_target) = if self.fixed_target {
            (dir.map(|c| c * self.speed), [0.0; 3])
        } else {
            (
                dir.map(|c| c * 0.5 * self.speed),
                dir.map(|c| -c * 0.5 * self.speed),
            )
        };
        let l = 20.0 * r;
        Scene {
            name: "collision".to_string(),
            seed: 0,
            material: self.material,
            materials: Default::default(),
            domain: Domain {
                min: [-l; 3],
                max: [l; 3],
                periodic: [false; 3],
                gravity: [0.0; 3],
            },
            time: lsc_shared::scene::TimeSettings {
                dt: TimeStep::Fixed(self.hertz_contact_time() / self.steps_per_contact),
                until: 1.0,
                impact_speed: Some(self.speed),
            },
            neighbour: Default::default(),
            guard: Default::default(),
            spheres: vec![
                SphereSpec {
                    diameter: 2.0 * r,
                    position: [0.0; 3],
                    velocity: v_target,
                    angular_velocity: [0.0; 3],
                    fixed: self.fixed_target,
                    material: "default".into(),
                },
                SphereSpec {
                    diameter: 2.0 * r,
                    position: if self.fixed_target {
                        start
                    } else {
                        // Both move: the approach is shared, so start twice as far back.
                        [2.0 * r - 2.0 * travel * dir[0], -2.0 * travel * dir[1], 0.0]
                    },
                    velocity: v_projectile,
                    angular_velocity: [0.0; 3],
                    fixed: false,
                    material: "default".into(),
                },
            ],
            generated: Vec::new(),
            planes: Vec::new(),
            bodies: Vec::new(),
            fills: Vec::new(),
            cell: None,
        }
    }

    /// Integrate the collision with the engine and measure it.
    pub fn run(&self) -> CollisionResult {
        let scene = self.scene();
        let built =
            build(&scene, BuildOptions { force_dt: true }).expect("verification scene is valid");
        let mut sim = built.simulation;
        let dt = sim.dt();
        let r = self.radius;
        let start = std::time::Instant::now();
        let state = sim.state();
        let v0 = sub(state.velocity[1], state.velocity[0]);
        let n0 = [1.0, 0.0, 0.0];
        let vn0 = dot(v0, n0);
        let vt0 = v0[1];
        let mut prev_overlap = 2.0 * r - norm(sub(state.position[1], state.position[0]));
        let mut t_prev = 0.0;
        let (mut t_in, mut t_out) = (None, None);
        let mut force_steps = 0u64;
        let mut max_overlap: f64 = 0.0;
        let (mut impulse_n, mut impulse_t) = (0.0, 0.0);
        let max_steps = (40.0 * self.steps_per_contact) as u64 + 10_000;
        for _ in 0..max_steps {
            if sim.step().is_err() {
                break;
            }
            let st = sim.state();
            let t = sim.stats().time;
            let overlap = 2.0 * r - norm(sub(st.position[1], st.position[0]));
            if norm(st.force[1]) > 0.0 {
                force_steps += 1;
                // Impulse on the projectile in the instantaneous contact frame.
                let d = sub(st.position[1], st.position[0]);
                let n = d.map(|c| c / norm(d));
                impulse_n += dot(st.force[1], n) * dt;
                impulse_t += dot(st.force[1], [-n[1], n[0], 0.0]) * dt;
            }
            max_overlap = max_overlap.max(overlap);
            if prev_overlap <= 0.0 && overlap > 0.0 && t_in.is_none() {
                t_in = Some(t_prev + dt * (-prev_overlap) / (overlap - prev_overlap));
            }
            if prev_overlap > 0.0 && overlap <= 0.0 && t_in.is_some() {
                t_out = Some(t_prev + dt * prev_overlap / (prev_overlap - overlap));
                break;
            }
            prev_overlap = overlap;
            t_prev = t;
        }
        let st = sim.state();
        let v1 = sub(st.velocity[1], st.velocity[0]);
        let d = sub(st.position[1], st.position[0]);
        let n1 = d.map(|c| c / norm(d));
        let vn1 = dot(v1, n1);
        // Tangent of the final normal in the x–y plane.
        let t1 = [-n1[1], n1[0], 0.0];
        let vt1 = dot(v1, t1);
        // Spin about z: a projectile on the +x side sliding along +y rolls with ω_z > 0.
        let spin = st.omega[1][2] * r;
        CollisionResult {
            overlap_time: match (t_in, t_out) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            },
            force_time: force_steps as f64 * dt,
            max_overlap,
            restitution: -vn1 / vn0,
            tangential_ratio: if vt0 != 0.0 { vt1 / vt0 } else { vt1 },
            spin_times_radius: spin,
            impulse_restitution: impulse_n / (self.effective_mass() * -vn0) - 1.0,
            impulse_tangential_ratio: if vt0 != 0.0 {
                1.0 + impulse_t / (self.effective_mass() * vt0)
            } else {
                0.0
            },
            dt,
            wall_seconds: start.elapsed().as_secs_f64(),
        }
    }
}

/// Dimensionless impact speed v* = β^{1/2} v^{1/10} with β = (3/2) A_n (ρ/m*)^{2/5}.
pub fn scaled_impact_speed(c: &Collision) -> f64 {
    let coef = c.coefficients();
    let rho = 4.0 / 3.0 * coef.effective_youngs_modulus * c.effective_radius().sqrt();
    let beta = 1.5 * coef.normal_damping * (rho / c.effective_mass()).powf(0.4);
    beta.sqrt() * c.speed.powf(0.1)
}

/// C₁ = √π Γ(3/5) / (2^{1/5} 5^{2/5} Γ(21/10)) of the restitution series (Ramírez et al. 1999).
pub fn restitution_series_c1() -> f64 {
    PI.sqrt() * gamma(0.6) / (2f64.powf(0.2) * 5f64.powf(0.4) * gamma(2.1))
}

/// Restitution series to second order: ε = 1 − C₁ v*² + C₂ v*⁴, C₂ = (3/5) C₁².
pub fn restitution_series(v_star: f64) -> f64 {
    let c1 = restitution_series_c1();
    let c2 = 0.6 * c1 * c1;
    1.0 - c1 * v_star.powi(2) + c2 * v_star.powi(4)
}

/// Padé approximant of the restitution (Müller & Pöschel 2011), valid across v*.
pub fn restitution_pade(v_star: f64) -> f64 {
    let a = 0.501086;
    let v = v_star;
    (1.0 + a * v)
        / (1.0
            + a * v
            + restitution_series_c1() * v * v
            + 0.577977 * v.powi(3)
            + 0.532178 * v.powi(4))
}

/// Γ(x) for x > 0 by the Lanczos approximation (g = 7, 9 terms; relative error ~1e-15).
pub fn gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return PI / ((PI * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    (2.0 * PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

/// Chung & Ooi (2011) test 1: glass spheres (E 48 GPa, ν 0.2, ρ 2800 kg/m³, R 10 mm).
pub fn glass() -> Material {
    Material {
        youngs_modulus: 48e9,
        poisson_ratio: 0.2,
        friction: 0.0,
        density: 2800.0,
        normal_damping: 0.0,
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
            steps_per_contact: crate::physics::timestep::STEPS_PER_CONTACT,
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
        let (a, b, c) = (levels[2], levels[3], levels[4]);
        let order = ((a - b) / (b - c)).abs().ln() / 4f64.ln();
        let converged = c + (c - b) / (4f64.powf(order) - 1.0);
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
                crate::physics::timestep::STEPS_PER_CONTACT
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
        speed: PAPER_SHEAR_SPEED,
        angle: 0.0,
        fixed_target: false,
        steps_per_contact: crate::physics::timestep::STEPS_PER_CONTACT,
    };
    let name =
        format!("paper material (Table I), two free spheres at V_x = {PAPER_SHEAR_SPEED} m/s");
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
    // dt = auto of a scene of such spheres at this speed: the formula vs what the builder chose.
    let mut scene = base.scene();
    scene.time.dt = TimeStep::Auto;
    let built = build(&scene, BuildOptions::default()).expect("valid scene");
    let tc = base.hertz_contact_time();
    let tr = rayleigh_time(
        base.radius,
        material.density,
        material.shear_modulus(),
        material.poisson_ratio,
    );
    let expected = TimeStepReport::automatic_dt(tc, tr, built.timestep.stability_limit);
    report.cases.push(Case::new(
        &name,
        "dt = auto, s: min(t_c/50, 0.2 t_R)",
        expected,
        built.timestep.dt,
        1e-12,
    ));
}

/// Run every verification case.
pub fn run_all() -> VerifyReport {
    let mut report = VerifyReport::default();
    elastic_cases(&mut report);
    viscoelastic_cases(&mut report);
    oblique_cases(&mut report);
    paper_material_cases(&mut report);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_and_series_constant_match_the_reference_values() {
        assert!((gamma(0.5) - PI.sqrt()).abs() < 1e-14);
        assert!((gamma(5.0) - 24.0).abs() < 1e-12);
        // references.md: C₁ = 1.15345
        assert!((restitution_series_c1() - 1.15345).abs() < 1e-5);
    }
}
