//! Validation of a scene: every field range-checked once, so that the engine never sees a value it
//! cannot handle; errors name the field, the value and what is allowed.

use super::*;

fn vec_str(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", number(v[0]), number(v[1]), number(v[2]))
}

fn check_positive(field: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SceneError::new(field, number(v), "a finite number > 0"))
    }
}

fn check_finite3(field: &str, v: [f64; 3]) -> Result<(), SceneError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(SceneError::new(field, vec_str(v), "three finite numbers"))
    }
}

/// Largest speed a scene may give or prescribe, m/s: initial and wall velocities, the surface
/// speed of an initial spin, `time.impact_speed` (ten thousand times the paper's shear; a
/// rifle bullet).
pub const MAX_SPEED_M_S: f64 = 1.0e3;
/// Largest gravitational acceleration, m/s² (about a thousand g: a centrifuge).
pub const MAX_GRAVITY_M_S2: f64 = 1.0e4;
/// Young's modulus from a soft gel to beyond diamond, Pa.
pub const YOUNGS_MODULUS_RANGE: [f64; 2] = [1.0, 1.0e13];
/// Mass density from an aerogel to beyond osmium, kg/m³.
pub const DENSITY_RANGE: [f64; 2] = [0.1, 1.0e5];
/// Largest normal dissipative constant A_n, s (the paper's is 3e-4 s; 1e-2 s is overdamped).
pub const MAX_NORMAL_DAMPING_S: f64 = 1.0;
/// Sphere, body and wall-sphere diameters and the cell's dimensions, m (a tenth of a micron
/// to a kilometre).
pub const LENGTH_RANGE: [f64; 2] = [1.0e-7, 1.0e3];
/// Latest end time of a run, s (`time.until`, the cell's settling time; `lscd run --until` and
/// `lsc ctl set end-time` use the same).
pub const MAX_END_TIME_S: f64 = 1.0e6;

fn norm(v: [f64; 3]) -> f64 {
    v.iter().map(|c| c * c).sum::<f64>().sqrt()
}

/// `v` within `range` (a physical quantity in `unit`).
fn check_range(field: &str, v: f64, [lo, hi]: [f64; 2], unit: &str) -> Result<(), SceneError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(SceneError::new(
            field,
            number(v),
            format!("{} to {} {unit}", number(lo), number(hi)),
        ))
    }
}

/// A vector of finite components whose length is at most `max` (`what`, in `unit`).
fn check_magnitude(
    field: &str,
    v: [f64; 3],
    max: f64,
    what: &str,
    unit: &str,
) -> Result<(), SceneError> {
    check_finite3(field, v)?;
    if norm(v) <= max {
        Ok(())
    } else {
        Err(SceneError::new(
            field,
            vec_str(v),
            format!(
                "{what} of at most {} {unit} (this one's length is {:.4e})",
                number(max),
                norm(v)
            ),
        ))
    }
}

/// A velocity of at most [`MAX_SPEED_M_S`].
fn check_velocity(field: &str, v: [f64; 3]) -> Result<(), SceneError> {
    check_magnitude(field, v, MAX_SPEED_M_S, "a velocity", "m/s")
}

/// An angular velocity whose surface speed on a sphere of `diameter` (m) is at most
/// [`MAX_SPEED_M_S`].
fn check_spin(field: &str, omega: [f64; 3], diameter: f64) -> Result<(), SceneError> {
    check_finite3(field, omega)?;
    let max = MAX_SPEED_M_S / (0.5 * diameter);
    if norm(omega) <= max {
        return Ok(());
    }
    Err(SceneError::new(
        field,
        vec_str(omega),
        format!(
            "an angular velocity of at most {max:.4e} rad/s for this diameter (a surface speed |ω| d/2 of at most {} m/s; this one's |ω| is {:.4e})",
            number(MAX_SPEED_M_S),
            norm(omega)
        ),
    ))
}

impl Material {
    /// Check every constant; `prefix` is the field path of this material in the scene.
    pub fn validate(&self, prefix: &str) -> Result<(), SceneError> {
        check_range(
            &format!("{prefix}.youngs_modulus"),
            self.youngs_modulus,
            YOUNGS_MODULUS_RANGE,
            "Pa",
        )?;
        let nu = self.poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(SceneError::new(
                format!("{prefix}.poisson_ratio"),
                number(nu),
                "a number in (-1, 0.5)",
            ));
        }
        let mu = self.friction;
        if !(mu.is_finite() && (0.0..=10.0).contains(&mu)) {
            return Err(SceneError::new(
                format!("{prefix}.friction"),
                number(mu),
                "a number in [0, 10]",
            ));
        }
        check_range(
            &format!("{prefix}.density"),
            self.density,
            DENSITY_RANGE,
            "kg/m³",
        )?;
        check_range(
            &format!("{prefix}.normal_damping"),
            self.normal_damping,
            [0.0, MAX_NORMAL_DAMPING_S],
            "s",
        )?;
        Ok(())
    }
}

impl Scene {
    fn check_material_name(&self, field: &str, name: &str) -> Result<(), SceneError> {
        if self.material_named(name).is_some() {
            Ok(())
        } else {
            let mut known: Vec<&str> = vec![DEFAULT_MATERIAL];
            known.extend(self.materials.keys().map(|k| k.as_str()));
            Err(SceneError::new(
                field,
                format!("\"{name}\""),
                format!("one of the defined materials: {}", known.join(", ")),
            ))
        }
    }

    fn check_inside_domain(&self, field: &str, p: [f64; 3]) -> Result<(), SceneError> {
        let d = &self.domain;
        if (0..3).all(|a| p[a] >= d.min[a] && p[a] <= d.max[a]) {
            Ok(())
        } else {
            Err(SceneError::new(
                field,
                vec_str(p),
                format!(
                    "a point inside the domain {} .. {}",
                    vec_str(d.min),
                    vec_str(d.max)
                ),
            ))
        }
    }

    /// Range-check every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.material.validate("material")?;
        for (name, m) in &self.materials {
            if name == DEFAULT_MATERIAL {
                return Err(SceneError::new(
                    "materials",
                    format!("\"{name}\""),
                    "names other than \"default\" (that one is [material])",
                ));
            }
            m.validate(&format!("materials.{name}"))?;
        }
        let d = &self.domain;
        check_finite3("domain.min", d.min)?;
        check_finite3("domain.max", d.max)?;
        check_magnitude(
            "domain.gravity",
            d.gravity,
            MAX_GRAVITY_M_S2,
            "an acceleration",
            "m/s²",
        )?;
        for a in 0..3 {
            if d.max[a] <= d.min[a] {
                return Err(SceneError::new(
                    "domain.max",
                    vec_str(d.max),
                    format!(
                        "every component larger than domain.min = {}",
                        vec_str(d.min)
                    ),
                ));
            }
            if !(d.max[a] - d.min[a]).is_finite() {
                return Err(SceneError::new(
                    "domain.max",
                    vec_str(d.max),
                    format!(
                        "a box of finite edge lengths from domain.min = {}",
                        vec_str(d.min)
                    ),
                ));
            }
        }
        if self.materials.len() > MAX_NAMED_MATERIALS {
            return Err(SceneError::new(
                "materials",
                format!("{} materials", self.materials.len()),
                format!("at most {MAX_NAMED_MATERIALS} named materials besides the default"),
            ));
        }
        match self.time.dt {
            TimeStep::Auto => {}
            TimeStep::Fixed(dt) => check_positive("time.dt", dt)?,
        }
        check_range("time.until", self.time.until, [0.0, MAX_END_TIME_S], "s")?;
        if let Some(v) = self.time.impact_speed {
            check_positive("time.impact_speed", v)?;
            check_range("time.impact_speed", v, [0.0, MAX_SPEED_M_S], "m/s")?;
        }
        let n = self.time.steps_per_contact;
        let [lo, hi] = STEPS_PER_CONTACT_RANGE;
        if !(n.is_finite() && (lo..=hi).contains(&n)) {
            return Err(SceneError::new(
                "time.steps_per_contact",
                number(n),
                format!("a number of steps per Hertz contact time from {lo} to {hi}"),
            ));
        }
        let s = self.neighbour.skin_fraction;
        if !(s.is_finite() && s > 0.0 && s <= 2.0) {
            return Err(SceneError::new(
                "neighbour.skin_fraction",
                number(s),
                "a number in (0, 2]",
            ));
        }
        let g = &self.guard;
        if !(g.max_overlap_fraction.is_finite()
            && g.max_overlap_fraction > 0.0
            && g.max_overlap_fraction <= 0.5)
        {
            return Err(SceneError::new(
                "guard.max_overlap_fraction",
                number(g.max_overlap_fraction),
                "a number in (0, 0.5]",
            ));
        }
        if !(g.kinetic_energy_jump.is_finite() && g.kinetic_energy_jump > 1.0) {
            return Err(SceneError::new(
                "guard.kinetic_energy_jump",
                number(g.kinetic_energy_jump),
                "a finite number > 1",
            ));
        }
        if g.check_interval == 0 {
            return Err(SceneError::new(
                "guard.check_interval",
                0,
                "an integer >= 1",
            ));
        }
        if !(g.energy_creation.is_finite() && g.energy_creation >= 0.0) {
            return Err(SceneError::new(
                "guard.energy_creation",
                number(g.energy_creation),
                "a finite number >= 0 (0: no energy balance)",
            ));
        }
        for (i, sp) in self.spheres.iter().enumerate() {
            let f = |k: &str| format!("sphere[{i}].{k}");
            check_range(&f("diameter"), sp.diameter, LENGTH_RANGE, "m")?;
            check_finite3(&f("position"), sp.position)?;
            check_velocity(&f("velocity"), sp.velocity)?;
            check_spin(&f("angular_velocity"), sp.angular_velocity, sp.diameter)?;
            self.check_material_name(&f("material"), &sp.material)?;
            self.check_inside_domain(&f("position"), sp.position)?;
        }
        for (i, block) in self.generated.iter().enumerate() {
            let f = |k: &str| format!("generate[{i}].{k}");
            check_range(&f("diameter"), block.diameter, LENGTH_RANGE, "m")?;
            check_finite3(&f("region_min"), block.region_min)?;
            check_finite3(&f("region_max"), block.region_max)?;
            check_velocity(&f("velocity"), block.velocity)?;
            self.check_material_name(&f("material"), &block.material)?;
            for a in 0..3 {
                if block.region_max[a] - block.region_min[a] < block.diameter {
                    return Err(SceneError::new(
                        f("region_max"),
                        vec_str(block.region_max),
                        format!(
                            "at least one diameter ({}) beyond region_min = {} on every axis",
                            block.diameter,
                            vec_str(block.region_min)
                        ),
                    ));
                }
                if block.region_min[a] < d.min[a] || block.region_max[a] > d.max[a] {
                    return Err(SceneError::new(
                        f("region_min"),
                        format!(
                            "{} .. {}",
                            vec_str(block.region_min),
                            vec_str(block.region_max)
                        ),
                        format!(
                            "a region inside the domain {} .. {}",
                            vec_str(d.min),
                            vec_str(d.max)
                        ),
                    ));
                }
            }
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let f = |k: &str| format!("body[{i}].{k}");
            check_range(
                &f("equivalent_diameter"),
                b.equivalent_diameter,
                LENGTH_RANGE,
                "m",
            )?;
            check_finite3(&f("position"), b.position)?;
            check_velocity(&f("velocity"), b.velocity)?;
            check_spin(
                &f("angular_velocity"),
                b.angular_velocity,
                b.equivalent_diameter,
            )?;
            let q2: f64 = b.orientation.iter().map(|c| c * c).sum();
            if !(q2.is_finite() && q2 > 0.0) {
                return Err(SceneError::new(
                    f("orientation"),
                    format!("{:?}", b.orientation),
                    "a non-zero quaternion [w, x, y, z]",
                ));
            }
            self.check_material_name(&f("material"), &b.material)?;
            self.check_inside_domain(&f("position"), b.position)?;
        }
        for (i, fill) in self.fills.iter().enumerate() {
            let f = |k: &str| format!("fill[{i}].{k}");
            check_range(
                &f("equivalent_diameter"),
                fill.equivalent_diameter,
                LENGTH_RANGE,
                "m",
            )?;
            check_finite3(&f("region_min"), fill.region_min)?;
            check_finite3(&f("region_max"), fill.region_max)?;
            for a in 0..3 {
                if fill.region_max[a] <= fill.region_min[a] {
                    return Err(SceneError::new(
                        f("region_max"),
                        vec_str(fill.region_max),
                        format!(
                            "every component larger than region_min = {}",
                            vec_str(fill.region_min)
                        ),
                    ));
                }
            }
            self.check_inside_domain(&f("region_min"), fill.region_min)?;
            self.check_inside_domain(&f("region_max"), fill.region_max)?;
            self.check_material_name(&f("material"), &fill.material)?;
        }
        if let Some(c) = &self.cell {
            check_range("cell.length", c.length, LENGTH_RANGE, "m")?;
            check_range("cell.width", c.width, LENGTH_RANGE, "m")?;
            check_range("cell.wall_height", c.wall_height, LENGTH_RANGE, "m")?;
            check_range(
                "cell.wall_sphere_diameter",
                c.wall_sphere_diameter,
                LENGTH_RANGE,
                "m",
            )?;
            let v = c.shear_velocity;
            if !(v.is_finite() && v.abs() <= 10.0) {
                return Err(SceneError::new(
                    "cell.shear_velocity",
                    number(v),
                    "a number of m/s in [-10, 10]",
                ));
            }
            if let Some(e) = c.settle_kinetic_energy {
                check_positive("cell.settle_kinetic_energy", e)?;
            }
            check_range(
                "cell.settle_max_time",
                c.settle_max_time,
                [0.0, MAX_END_TIME_S],
                "s",
            )?;
            self.check_material_name("cell.material", &c.material)?;
            let cells_x = c.length / c.wall_sphere_diameter;
            if (cells_x - cells_x.round()).abs() > 1e-6 || cells_x.round() < 3.0 {
                return Err(SceneError::new(
                    "cell.length",
                    number(c.length),
                    format!(
                        "a whole number (>= 3) of wall sphere diameters ({} m)",
                        c.wall_sphere_diameter
                    ),
                ));
            }
            if c.width < 2.0 * c.wall_sphere_diameter {
                return Err(SceneError::new(
                    "cell.width",
                    number(c.width),
                    format!(
                        "at least two wall sphere diameters ({} m)",
                        2.0 * c.wall_sphere_diameter
                    ),
                ));
            }
        }
        for (i, p) in self.planes.iter().enumerate() {
            let f = |k: &str| format!("plane[{i}].{k}");
            check_finite3(&f("point"), p.point)?;
            check_finite3(&f("normal"), p.normal)?;
            check_velocity(&f("velocity"), p.velocity)?;
            let n2: f64 = p.normal.iter().map(|c| c * c).sum();
            if n2 <= 0.0 {
                return Err(SceneError::new(
                    f("normal"),
                    vec_str(p.normal),
                    "a non-zero vector",
                ));
            }
            self.check_material_name(&f("material"), &p.material)?;
        }
        Ok(())
    }
}
