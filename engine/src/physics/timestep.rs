//! Time-step selection: the Hertz contact time at the largest expected impact speed,
//! the Rayleigh time of the smallest sphere, the linear stability limit of the integrator on the
//! stiffest contact, the automatic step chosen from them over a scene's kinds of contact
//! ([`TimeStepModel`], again for the shear phase), a user's fixed step checked against the limit,
//! and the refusal of steps that make a run too short or too long.

use super::boundary::PlaneWall;
use super::material::{PairCoefficients, PairTable};
use lsc_shared::scene::{DEFAULT_STEPS_PER_CONTACT, Material, SceneError, TimeStep};
use std::f64::consts::PI;

/// Fraction of the Rayleigh time that `dt = "auto"` never exceeds.
pub(crate) const RAYLEIGH_FRACTION: f64 = 0.2;

/// Elastic Hertz contact time, s: `2.868 (m*² / (R* E*² v))^{1/5}` for an impact at `speed` (m/s).
pub fn hertz_contact_time(
    effective_mass: f64,
    effective_radius: f64,
    effective_youngs: f64,
    speed: f64,
) -> f64 {
    2.868
        * (effective_mass.powi(2) / (effective_radius * effective_youngs.powi(2) * speed)).powf(0.2)
}

/// Elastic Hertz maximum overlap, m: `[15 m* v² / (16 E* √R*)]^{2/5}`.
pub fn hertz_max_overlap(
    effective_mass: f64,
    effective_radius: f64,
    effective_youngs: f64,
    speed: f64,
) -> f64 {
    (15.0 * effective_mass * speed * speed / (16.0 * effective_youngs * effective_radius.sqrt()))
        .powf(0.4)
}

/// Rayleigh time of a sphere, s: `π R √(ρ/G) / (0.1631 ν + 0.8766)`.
pub fn rayleigh_time(radius: f64, density: f64, shear_modulus: f64, poisson_ratio: f64) -> f64 {
    PI * radius * (density / shear_modulus).sqrt() / (0.1631 * poisson_ratio + 0.8766)
}

/// Linear stability limit of velocity Verlet (central differences) for the Hertz contact
/// linearised at its maximum overlap for an impact at `speed`, s: `(2/ω)(√(1+ζ²) − ζ)` with
/// `ω² = k/m*`, `k = (3/2) ρ √ξ_max` and damping ratio `ζ = A_n ω / 2` (the paper's damping is
/// `A_n` times the stiffness).
pub fn contact_stability_limit(
    effective_mass: f64,
    effective_radius: f64,
    coef: &PairCoefficients,
    speed: f64,
) -> f64 {
    let e = coef.effective_youngs_modulus;
    let xi = hertz_max_overlap(effective_mass, effective_radius, e, speed);
    let rho = 4.0 / 3.0 * e * effective_radius.sqrt();
    let k = 1.5 * rho * xi.sqrt();
    let omega = (k / effective_mass).sqrt();
    let zeta = coef.normal_damping * omega / 2.0;
    2.0 / omega * ((1.0 + zeta * zeta).sqrt() - zeta)
}

/// Linear stability limit of velocity Verlet for a sticking tangential contact, s: the Mindlin
/// spring k_t = 8 G* a and damping A_t a (a = √(R* ξ_max) at the Hertz overlap of an impact at
/// `speed`, m/s) acting on the (2/7) m* that the contact point of two rolling spheres presents
/// (translation plus rotation, I = (2/5) m R²): `(2/ω)(√(1+ζ²) − ζ)` with ω² = k_t / m_t and
/// ζ = A_t a / (2 m_t ω). For the paper's material it is about three times shorter than the
/// normal contact's limit.
pub fn tangential_stability_limit(
    effective_mass: f64,
    effective_radius: f64,
    coef: &PairCoefficients,
    speed: f64,
) -> f64 {
    let xi = hertz_max_overlap(
        effective_mass,
        effective_radius,
        coef.effective_youngs_modulus,
        speed,
    );
    let a = (effective_radius * xi).sqrt();
    let stiffness = 8.0 * coef.effective_shear_modulus * a;
    let mass = 2.0 / 7.0 * effective_mass;
    let omega = (stiffness / mass).sqrt();
    let zeta = coef.tangential_damping * a / (2.0 * mass * omega);
    2.0 / omega * ((1.0 + zeta * zeta).sqrt() - zeta)
}

/// Stability limit of one kind of contact, s: the normal limit, and the tangential one when the
/// pair has friction.
pub fn pair_stability_limit(
    effective_mass: f64,
    effective_radius: f64,
    coef: &PairCoefficients,
    speed: f64,
) -> f64 {
    let normal = contact_stability_limit(effective_mass, effective_radius, coef, speed);
    if coef.friction > 0.0 {
        normal.min(tangential_stability_limit(
            effective_mass,
            effective_radius,
            coef,
            speed,
        ))
    } else {
        normal
    }
}

/// Margin of the shear phase's automatic step on the speeds it is chosen for: sheared demo and
/// paper cells see contact normal speeds up to about 2.2 V (grains tumbling at the free
/// surface), so 3 V leaves room without warnings in steady shear.
pub const SHEAR_PHASE_SPEED_MARGIN: f64 = 3.0;

/// The impact speed the automatic step of the shear phase is chosen for, m/s:
/// [`SHEAR_PHASE_SPEED_MARGIN`] times the larger of the speed `measured` in the settled bed
/// (its fastest contact or grain, [`super::bed_speeds`]) and the shear velocity V (the walls' speed
/// difference, the largest relative speed steady shear imposes on neighbours), and never more
/// than the `filling` phase's speed (the step never shrinks when the walls start).
pub(crate) fn shear_phase_impact_speed(measured: f64, shear_velocity: f64, filling: f64) -> f64 {
    (SHEAR_PHASE_SPEED_MARGIN * measured.max(shear_velocity.abs())).min(filling)
}

/// The time-step figures a run reports at start-up.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimeStepReport {
    /// Largest impact speed assumed, m/s.
    pub impact_speed: f64,
    /// Shortest elastic Hertz contact time among the scene's contact kinds at that speed, s.
    pub contact_time: f64,
    /// Rayleigh time of the smallest mobile sphere, s.
    pub rayleigh_time: f64,
    /// Stability limit: the smallest of the normal and (with friction) tangential contact
    /// stability limits and the Rayleigh time, s.
    pub stability_limit: f64,
    /// The step used, s.
    pub dt: f64,
    /// `stability_limit / dt`.
    pub safety_factor: f64,
    /// True when the step was chosen automatically.
    pub automatic: bool,
    /// Steps per contact time the automatic step aims for (`time.steps_per_contact`).
    #[serde(default = "default_steps_per_contact")]
    pub steps_per_contact: f64,
}

/// What a report written before `time.steps_per_contact` existed used.
fn default_steps_per_contact() -> f64 {
    DEFAULT_STEPS_PER_CONTACT
}

impl TimeStepReport {
    /// The automatic step for the given limits: `min(t_c / steps_per_contact, 0.2 t_R)`, never
    /// above the limit.
    pub fn automatic_dt(
        contact_time: f64,
        rayleigh_time: f64,
        stability_limit: f64,
        steps_per_contact: f64,
    ) -> f64 {
        (contact_time / steps_per_contact)
            .min(RAYLEIGH_FRACTION * rayleigh_time)
            .min(stability_limit)
    }
}

impl TimeStepReport {
    /// What set the automatic step, naming the scene keys it comes from: the contact time at the
    /// impact speed, the Rayleigh time of the smallest sphere or the stability limit of the
    /// stiffest contact (so a refusal points at the key to change).
    pub fn set_by(&self) -> String {
        let by_contact = self.contact_time / self.steps_per_contact;
        let by_rayleigh = RAYLEIGH_FRACTION * self.rayleigh_time;
        if self.dt == by_contact && by_contact <= by_rayleigh {
            format!(
                "is t_c/{} for impacts at {:.4e} m/s: set by time.impact_speed, or else the fastest velocity, angular_velocity or free fall along domain.gravity, and by youngs_modulus and density",
                self.steps_per_contact, self.impact_speed
            )
        } else if self.dt == by_rayleigh {
            format!(
                "is {RAYLEIGH_FRACTION} of the Rayleigh time {:.4e} s of the smallest sphere: set by its diameter, density and youngs_modulus",
                self.rayleigh_time
            )
        } else {
            format!(
                "is the stability limit {:.4e} s of the stiffest contact: set by normal_damping, youngs_modulus, density and the impact speed {:.4e} m/s",
                self.stability_limit, self.impact_speed
            )
        }
    }
}

impl std::fmt::Display for TimeStepReport {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "time step: Hertz contact time {:.4e} s at impact speed {:.4} m/s, Rayleigh time {:.4e} s, \
             stability limit {:.4e} s; dt = {:.4e} s ({}), safety factor {:.2}",
            self.contact_time,
            self.impact_speed,
            self.rayleigh_time,
            self.stability_limit,
            self.dt,
            if self.automatic {
                format!(
                    "auto: min(t_c/{}, {RAYLEIGH_FRACTION} t_R)",
                    self.steps_per_contact
                )
            } else {
                "user".to_string()
            },
            self.safety_factor
        )
    }
}

/// A kind of contact partner for the time-step estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ContactKind {
    /// Sphere radius, m.
    pub(crate) radius: f64,
    /// Material id.
    pub(crate) material: u16,
    /// Prescribed motion (infinite mass).
    pub(crate) kinematic: bool,
    /// Mass the contact moves, kg: the sphere's, or a body's effective mass at its tip.
    pub(crate) mass: f64,
}

/// What the time step of a scene depends on: its kinds of contact, planes and materials. Kept
/// by a run whose `dt = "auto"`, to choose the step again for the shear phase.
#[derive(Debug, Clone)]
pub struct TimeStepModel {
    kinds: Vec<ContactKind>,
    planes: Vec<PlaneWall>,
    mats: Vec<Material>,
    table: PairTable,
    /// `time.steps_per_contact` of the scene.
    steps_per_contact: f64,
}

impl TimeStepModel {
    /// The model of a scene with these distinct contact `kinds`, `planes` and materials (`mats`
    /// by id, `table` their pair coefficients), aiming at `steps_per_contact` steps per contact.
    pub(crate) fn new(
        kinds: Vec<ContactKind>,
        planes: Vec<PlaneWall>,
        mats: Vec<Material>,
        table: PairTable,
        steps_per_contact: f64,
    ) -> Self {
        Self {
            kinds,
            planes,
            mats,
            table,
            steps_per_contact,
        }
    }

    /// The automatic step and its limits for impacts at `speed` (m/s).
    pub fn automatic(&self, speed: f64) -> TimeStepReport {
        let (contact_time, rayleigh, stability_limit) = self.limits(speed);
        let dt = TimeStepReport::automatic_dt(
            contact_time,
            rayleigh,
            stability_limit,
            self.steps_per_contact,
        );
        TimeStepReport {
            impact_speed: speed,
            contact_time,
            rayleigh_time: rayleigh,
            stability_limit,
            dt,
            safety_factor: stability_limit / dt,
            automatic: true,
            steps_per_contact: self.steps_per_contact,
        }
    }

    /// The step a scene's `time.dt` asks for at impacts at `speed` (m/s): the automatic one, or
    /// the fixed one with the limits, refused above the stability limit unless `force_dt`.
    pub(crate) fn choose(
        &self,
        dt: TimeStep,
        speed: f64,
        force_dt: bool,
    ) -> Result<TimeStepReport, SceneError> {
        let auto = self.automatic(speed);
        let TimeStep::Fixed(dt) = dt else {
            return Ok(auto);
        };
        let TimeStepReport {
            contact_time,
            rayleigh_time: rayleigh,
            stability_limit,
            ..
        } = auto;
        if dt > stability_limit && !force_dt {
            return Err(SceneError::new(
                "time.dt",
                format!("{dt:e} s"),
                format!(
                    "at most the stability limit {stability_limit:.4e} s (contact time {contact_time:.4e} s at \
                     {speed:.3} m/s, Rayleigh time {rayleigh:.4e} s); use --force-dt to run anyway"
                ),
            ));
        }
        Ok(TimeStepReport {
            dt,
            safety_factor: stability_limit / dt,
            automatic: false,
            ..auto
        })
    }

    /// The step for the shear phase of a run whose filling used `filling`: chosen again for
    /// [`shear_phase_impact_speed`] of the largest normal contact speed `measured` in the
    /// settled bed (m/s) and the shear velocity (m/s); never shorter than the filling's.
    pub fn shear_phase(
        &self,
        measured: f64,
        shear_velocity: f64,
        filling: &TimeStepReport,
    ) -> TimeStepReport {
        let speed = shear_phase_impact_speed(measured, shear_velocity, filling.impact_speed);
        let report = self.automatic(speed);
        if report.dt > filling.dt {
            report
        } else {
            *filling
        }
    }

    /// Contact time, Rayleigh time and stability limit over every kind of contact, s.
    fn limits(&self, speed: f64) -> (f64, f64, f64) {
        let (kinds, mats, table) = (&self.kinds, &self.mats, &self.table);
        let mut contact_time = f64::INFINITY;
        let mut limit = f64::INFINITY;
        let mut rayleigh = f64::INFINITY;
        let mut consider = |m_eff: f64, r_eff: f64, mi: u16, mj: u16| {
            let c = table.get(mi, mj);
            contact_time = contact_time.min(hertz_contact_time(
                m_eff,
                r_eff,
                c.effective_youngs_modulus,
                speed,
            ));
            limit = limit.min(pair_stability_limit(m_eff, r_eff, c, speed));
        };
        for (a, ka) in kinds.iter().enumerate() {
            if ka.kinematic {
                continue;
            }
            let m = &mats[ka.material as usize];
            rayleigh = rayleigh.min(rayleigh_time(
                ka.radius,
                m.density,
                m.shear_modulus(),
                m.poisson_ratio,
            ));
            for kb in kinds[a..]
                .iter()
                .chain(kinds[..a].iter().filter(|k| k.kinematic))
            {
                let m_eff = if kb.kinematic {
                    ka.mass
                } else {
                    ka.mass * kb.mass / (ka.mass + kb.mass)
                };
                consider(
                    m_eff,
                    ka.radius * kb.radius / (ka.radius + kb.radius),
                    ka.material,
                    kb.material,
                );
            }
            for p in &self.planes {
                consider(ka.mass, ka.radius, ka.material, p.material);
            }
        }
        (contact_time, rayleigh, limit.min(rayleigh))
    }
}

/// Shortest time step a run accepts, s: below it the steps of any run are beyond counting (and
/// an automatic step this short says the materials are not physical).
pub const MIN_TIME_STEP: f64 = 1e-12;
/// Most steps a run may take unless `--force-dt`: about 70 times the paper's 100 s at its step
/// (1.5e7), weeks of wall time for a small scene.
pub(crate) const MAX_STEPS: f64 = 1e9;

/// Refuse a time step that is not finite, below [`MIN_TIME_STEP`], longer than the run (`until`,
/// s: the scene's `time.until`), or that makes the run longer than [`MAX_STEPS`] steps (the last
/// unless `force_dt`).
pub(crate) fn check_step_count(
    until: f64,
    timestep: &TimeStepReport,
    force_dt: bool,
) -> Result<(), SceneError> {
    let dt = timestep.dt;
    let value = if timestep.automatic {
        format!("auto = {dt:e} s")
    } else {
        format!("{dt:e} s")
    };
    let hint = if timestep.automatic {
        format!(" (the automatic step {})", timestep.set_by())
    } else {
        String::new()
    };
    if !(dt.is_finite() && dt >= MIN_TIME_STEP) {
        return Err(SceneError::new(
            "time.dt",
            value,
            format!("a finite step of at least {MIN_TIME_STEP:e} s{hint}"),
        ));
    }
    let until_text = lsc_shared::format::number(until);
    if until > 0.0 && dt >= until {
        // The run is shorter than one step: its end time is what to change.
        return Err(SceneError::new(
            "time.until",
            format!("{until_text} s"),
            format!("0, or a run longer than one time step (dt = {value}{hint})"),
        ));
    }
    let steps = until / dt;
    if steps > MAX_STEPS && !force_dt {
        return Err(SceneError::new(
            "time.dt",
            value,
            format!(
                "a step that keeps the run to at most {MAX_STEPS:e} steps (time.until = {until_text} s needs \
                 {steps:.3e}){hint}; use --force-dt to run anyway"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_shared::scene::Material;

    /// Paper material (Table I), two free spheres: t_c = 1.07 ms at 0.038 m/s, 0.64 ms at
    /// 0.5 m/s; t_R = 0.218 ms (quoted to 2–3 digits, so 1 % tolerance).
    #[test]
    fn paper_material_times_match_the_reference_notes() {
        let m = Material::default();
        let c = PairCoefficients::new(&m, &m);
        let r: f64 = crate::scene::paper::PAPER_DIAMETER / 2.0;
        let mass = m.density * 4.0 / 3.0 * PI * r.powi(3);
        let tc = |v| hertz_contact_time(mass / 2.0, r / 2.0, c.effective_youngs_modulus, v);
        let v = crate::scene::paper::PAPER_SHEAR_VELOCITY;
        assert!((tc(v) / 1.07e-3 - 1.0).abs() < 0.01, "{}", tc(v));
        assert!((tc(0.5) / 0.64e-3 - 1.0).abs() < 0.01, "{}", tc(0.5));
        let tr = rayleigh_time(r, m.density, m.shear_modulus(), m.poisson_ratio);
        assert!((tr / 0.218e-3 - 1.0).abs() < 0.01, "{tr}");
    }

    #[test]
    fn contact_time_is_consistent_with_max_overlap() {
        // t_c = 2.94 δ_max / v (Hertz)
        let (m, r, e, v) = (1e-3, 1e-3, 1e8, 0.3);
        let ratio = hertz_contact_time(m, r, e, v) / (2.94 * hertz_max_overlap(m, r, e, v) / v);
        assert!((ratio - 1.0).abs() < 2e-3, "{ratio}");
    }
}
