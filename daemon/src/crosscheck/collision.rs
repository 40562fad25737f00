//! Two-sphere collisions of the paper's grains run by the engine and by LAMMPS from the same
//! scene ([`Collision::scene`]), measured by one [`Tracker`] from each code's trajectory:
//! restitution, tangential restitution, rebound spin, contact durations.

use super::lammps::{self, DataSphere, PairStyle, ScratchDir};
use crate::verify::collision::Collision;
use lsc_engine::math::{Vec3, dot, norm, scale, sub};
use lsc_engine::physics::timestep::hertz_contact_time;
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::{Material, TimeStep};
use std::f64::consts::PI;
use std::fmt;

/// One collision of the cross-check: the paper's grains, an impact speed, an angle, a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossCase {
    /// Relative impact speed, m/s.
    pub speed: f64,
    /// Angle of incidence from the normal, degrees.
    pub angle_degrees: f64,
    /// The target is a kinematic (wall) sphere instead of a free grain.
    pub wall_target: bool,
}

impl CrossCase {
    /// The collision at `steps_per_contact` steps per elastic Hertz contact time.
    pub fn collision(&self, steps_per_contact: f64) -> Collision {
        Collision {
            material: Material::default(),
            radius: PAPER_DIAMETER / 2.0,
            speed: self.speed,
            angle: self.angle_degrees.to_radians(),
            fixed_target: self.wall_target,
            steps_per_contact,
        }
    }
}

impl fmt::Display for CrossCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let target = if self.wall_target { "wall " } else { "grain" };
        write!(
            f,
            "{target} {:>4} m/s {:>2}°",
            self.speed, self.angle_degrees
        )
    }
}

/// The 18 cases: impact speeds 0.01, 0.1, 1 m/s; normal, 30° and 60° incidence; grain on grain
/// and grain on a wall sphere.
pub fn cases() -> Vec<CrossCase> {
    let mut all = Vec::new();
    for wall_target in [false, true] {
        for angle_degrees in [0.0, 30.0, 60.0] {
            for speed in [0.01, 0.1, 1.0] {
                all.push(CrossCase {
                    speed,
                    angle_degrees,
                    wall_target,
                });
            }
        }
    }
    all
}

/// One step of a two-sphere trajectory (index 0 the target, 1 the projectile).
#[derive(Debug, Clone, Copy, Default)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// Centres, m.
    pub position: [Vec3; 2],
    /// Velocities, m/s.
    pub velocity: [Vec3; 2],
    /// Angular velocities, rad/s.
    pub omega: [Vec3; 2],
    /// Contact forces, N.
    pub force: [Vec3; 2],
}

/// What a collision produced, measured the same way in both codes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measurement {
    /// Normal restitution −v_n'/v_n, each with the normal at the crossing of ξ = 0.
    pub restitution: f64,
    /// Tangential restitution v_t'/v_t of the centres (NaN at normal incidence).
    pub tangential_ratio: f64,
    /// Rebound spin of the projectile times its radius, m/s.
    pub spin_times_radius: f64,
    /// Duration of ξ > 0, s (both crossings interpolated linearly).
    pub overlap_time: f64,
    /// Duration of a non-zero force on the projectile, s (steps × dt).
    pub force_time: f64,
    /// Time step, s.
    pub dt: f64,
}

/// Follows a trajectory sample by sample and measures the collision once the spheres part.
#[derive(Debug, Clone)]
pub struct Tracker {
    radius: f64,
    dt: f64,
    previous: Option<Sample>,
    entry: Option<(f64, Vec3, Vec3)>,
    force_steps: u64,
    result: Option<Measurement>,
}

impl Tracker {
    /// A tracker for two spheres of radius `radius`, m, stepped by `dt`, s.
    pub fn new(radius: f64, dt: f64) -> Self {
        Self {
            radius,
            dt,
            previous: None,
            entry: None,
            force_steps: 0,
            result: None,
        }
    }

    /// Take the next sample; true once the collision is over.
    pub fn push(&mut self, s: &Sample) -> bool {
        if self.result.is_some() {
            return true;
        }
        let overlap = |s: &Sample| 2.0 * self.radius - norm(sub(s.position[1], s.position[0]));
        let relative = |s: &Sample| sub(s.velocity[1], s.velocity[0]);
        if self.entry.is_some() && norm(s.force[1]) > 0.0 {
            self.force_steps += 1;
        }
        if let Some(p) = self.previous {
            let (before, now) = (overlap(&p), overlap(s));
            // Normal (target → projectile) at the crossing of ξ = 0 between p and s.
            let crossing = |f: f64| {
                let d0 = sub(p.position[1], p.position[0]);
                let d1 = sub(s.position[1], s.position[0]);
                let d = [0, 1, 2].map(|a| d0[a] + f * (d1[a] - d0[a]));
                (p.time + f * (s.time - p.time), scale(d, 1.0 / norm(d)))
            };
            if self.entry.is_none() && before <= 0.0 && now > 0.0 {
                let (t, n) = crossing(-before / (now - before));
                self.entry = Some((t, n, relative(&p)));
                if norm(s.force[1]) > 0.0 {
                    self.force_steps += 1;
                }
            } else if let Some((t_in, n_in, v_in)) = self.entry
                && before > 0.0
                && now <= 0.0
            {
                let (t_out, n_out) = crossing(before / (before - now));
                let v_out = relative(s);
                let tangent = |n: Vec3| [-n[1], n[0], 0.0];
                let vt_in = dot(v_in, tangent(n_in));
                self.result = Some(Measurement {
                    restitution: -dot(v_out, n_out) / dot(v_in, n_in),
                    tangential_ratio: if vt_in.abs() > 1e-12 * norm(v_in) {
                        dot(v_out, tangent(n_out)) / vt_in
                    } else {
                        f64::NAN
                    },
                    spin_times_radius: s.omega[1][2] * self.radius,
                    overlap_time: t_out - t_in,
                    force_time: self.force_steps as f64 * self.dt,
                    dt: self.dt,
                });
            }
        }
        self.previous = Some(*s);
        self.result.is_some()
    }

    /// The measurement, once the spheres have parted.
    pub fn result(&self) -> Option<Measurement> {
        self.result
    }
}

/// Time until first contact, s, and the normal approach speed then, m/s, of two spheres of radius
/// `r` moving in straight lines from the scene's start.
fn approach(r: f64, d0: Vec3, v: Vec3) -> Option<(f64, f64)> {
    // |d0 + v t| = 2r: |v|² t² + 2 (d0·v) t + |d0|² − 4r² = 0, the smaller root.
    let (a, b, c) = (dot(v, v), 2.0 * dot(d0, v), dot(d0, d0) - 4.0 * r * r);
    let disc = b * b - 4.0 * a * c;
    if a <= 0.0 || disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / (2.0 * a);
    let d = [0, 1, 2].map(|k| d0[k] + v[k] * t);
    Some((t.max(0.0), -dot(v, d) / norm(d)))
}

/// Mass of one sphere of the collision, kg.
fn grain_mass(c: &Collision) -> f64 {
    c.material.density * 4.0 / 3.0 * PI * c.radius.powi(3)
}

/// Integrate the collision with the engine and measure it.
pub fn run_engine(c: &Collision) -> Result<Measurement, String> {
    let scene = c.scene();
    let built = build(
        &scene,
        BuildOptions {
            force_dt: true,
            ..BuildOptions::default()
        },
    )
    .map_err(|e| format!("collision scene: {e}"))?;
    let mut sim = built.simulation;
    let mut tracker = Tracker::new(c.radius, sim.dt());
    let sample = |sim: &dyn lsc_engine::physics::Simulation| {
        let st = sim.state();
        Sample {
            time: sim.stats().time,
            position: [st.position[0], st.position[1]],
            velocity: [st.velocity[0], st.velocity[1]],
            omega: [st.omega[0], st.omega[1]],
            force: [st.force[0], st.force[1]],
        }
    };
    tracker.push(&sample(sim.as_ref()));
    let max_steps = (200.0 * c.steps_per_contact) as u64;
    for _ in 0..max_steps {
        sim.step().map_err(|e| format!("engine guard: {e:?}"))?;
        if tracker.push(&sample(sim.as_ref())) {
            break;
        }
    }
    tracker
        .result()
        .ok_or_else(|| "engine: the spheres never parted".to_string())
}

/// The columns of the dump the LAMMPS run writes.
const DUMP_COLUMNS: [&str; 13] = [
    "id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "fx", "fy", "fz",
];

/// The LAMMPS input of the collision: the law per type pair (type 1 grains, type 2 the wall
/// sphere, frozen so that LAMMPS takes m_eff = m), the approach run without output, then every
/// step dumped until well after the spheres part.
pub fn lammps_input(c: &Collision) -> Result<(String, String), String> {
    let scene = c.scene();
    let TimeStep::Fixed(dt) = scene.time.dt else {
        return Err("collision scene without a fixed step".into());
    };
    let spheres: Vec<DataSphere> = scene
        .spheres
        .iter()
        .map(|s| DataSphere {
            kind: if s.fixed { 2 } else { 1 },
            molecule: 0,
            diameter: s.diameter,
            density: c.material.density,
            position: s.position,
            velocity: s.velocity,
            omega: s.angular_velocity,
        })
        .collect();
    let data = lammps::data_file(
        "two-sphere collision",
        &spheres,
        2,
        scene.domain.min,
        scene.domain.max,
    );
    let d0 = sub(spheres[1].position, spheres[0].position);
    let v0 = sub(spheres[1].velocity, spheres[0].velocity);
    let (t_contact, v_normal) = approach(c.radius, d0, v0).ok_or("the spheres never meet")?;
    let coef = c.coefficients();
    let contact = hertz_contact_time(
        c.effective_mass(),
        c.effective_radius(),
        coef.effective_youngs_modulus,
        v_normal,
    );
    let quiet = ((t_contact / dt) as u64).saturating_sub(10);
    let dumped = ((t_contact + 3.0 * contact) / dt) as u64 + 20 - quiet;
    let m = grain_mass(c);
    let grains = PairStyle::new(&coef, m / 2.0);
    let wall = PairStyle::new(&coef, m);
    let freeze = if c.fixed_target {
        "fix wall walls freeze\n"
    } else {
        ""
    };
    let input = format!(
        "# Two-sphere collision of the paper's grains, our law in pair_style granular.\n\
         units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton off\n\
         comm_modify vel yes\nread_data collision.data\n\
         group mobile type 1\ngroup walls type 2\n\
         neighbor {skin:e} bin\nneigh_modify delay 0 every 1 check yes\n\
         pair_style granular\n{}\n{}\n{}\n\
         timestep {dt:.17e}\nfix integrate mobile nve/sphere\n{freeze}\
         thermo_modify lost error\nrun {quiet}\n\
         dump trajectory all custom 1 trajectory.dump {}\n\
         dump_modify trajectory sort id format float %.17g\nrun {dumped}\n",
        grains.pair_coeff(1, 1),
        wall.pair_coeff(1, 2),
        wall.pair_coeff(2, 2),
        DUMP_COLUMNS[..].join(" "),
        skin = c.radius,
    );
    Ok((data, input))
}

/// Run the collision in LAMMPS and measure it from the dump.
pub fn run_lammps(c: &Collision) -> Result<Measurement, String> {
    let (data, input) = lammps_input(c)?;
    let scratch = ScratchDir::new("lammps-collision").map_err(|e| e.to_string())?;
    let dir = scratch.path();
    std::fs::write(dir.join("collision.data"), data).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("in.collision"), input).map_err(|e| e.to_string())?;
    lammps::run_lmp(dir, "in.collision", &[])?;
    let text = std::fs::read_to_string(dir.join("trajectory.dump")).map_err(|e| e.to_string())?;
    let TimeStep::Fixed(dt) = c.scene().time.dt else {
        return Err("collision scene without a fixed step".into());
    };
    let mut tracker = Tracker::new(c.radius, dt);
    let vector = |row: &[f64], at: usize| [row[at], row[at + 1], row[at + 2]];
    for frame in lammps::parse_dump(&text, &DUMP_COLUMNS)? {
        let [a, b] = frame.rows.as_slice() else {
            return Err(format!("dump frame of {} atoms", frame.rows.len()));
        };
        let sample = Sample {
            time: frame.step as f64 * dt,
            position: [vector(a, 1), vector(b, 1)],
            velocity: [vector(a, 4), vector(b, 4)],
            omega: [vector(a, 7), vector(b, 7)],
            force: [vector(a, 10), vector(b, 10)],
        };
        if tracker.push(&sample) {
            break;
        }
    }
    tracker
        .result()
        .ok_or_else(|| "LAMMPS: the spheres never parted within the run".to_string())
}

/// Relative difference a/b − 1 (NaN when either is NaN).
pub fn relative_difference(a: f64, b: f64) -> f64 {
    a / b - 1.0
}

/// One case measured in both codes.
#[derive(Debug, Clone, Copy)]
pub struct Comparison {
    /// The case.
    pub case: CrossCase,
    /// Steps per elastic Hertz contact time.
    pub steps_per_contact: f64,
    /// The engine's measurement.
    pub engine: Measurement,
    /// LAMMPS's measurement.
    pub lammps: Measurement,
}

impl Comparison {
    /// Run `case` in both codes at `steps_per_contact`.
    pub fn run(case: CrossCase, steps_per_contact: f64) -> Result<Self, String> {
        let c = case.collision(steps_per_contact);
        Ok(Self {
            case,
            steps_per_contact,
            engine: run_engine(&c)?,
            lammps: run_lammps(&c)?,
        })
    }

    /// The largest relative difference of restitution and both contact durations.
    pub fn worst_normal(&self) -> f64 {
        let (e, l) = (&self.engine, &self.lammps);
        [
            relative_difference(e.restitution, l.restitution),
            relative_difference(e.overlap_time, l.overlap_time),
            relative_difference(e.force_time, l.force_time),
        ]
        .into_iter()
        .map(f64::abs)
        .fold(0.0, f64::max)
    }
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (e, l) = (&self.engine, &self.lammps);
        let rel = |a: f64, b: f64| 100.0 * relative_difference(a, b);
        write!(
            f,
            "{} | e {:.5} {:.5} {:+.3}% | t_xi {:.4e} {:.4e} {:+.3}% | t_F {:.4e} {:.4e} {:+.3}%",
            self.case,
            e.restitution,
            l.restitution,
            rel(e.restitution, l.restitution),
            e.overlap_time,
            l.overlap_time,
            rel(e.overlap_time, l.overlap_time),
            e.force_time,
            l.force_time,
            rel(e.force_time, l.force_time),
        )?;
        if self.case.angle_degrees > 0.0 {
            write!(
                f,
                " | e_t {:.5} {:.5} {:+.3}% | wR {:.5e} {:.5e} {:+.3}%",
                e.tangential_ratio,
                l.tangential_ratio,
                rel(e.tangential_ratio, l.tangential_ratio),
                e.spin_times_radius,
                l.spin_times_radius,
                rel(e.spin_times_radius, l.spin_times_radius),
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_approach_of_the_scene_meets_at_its_planned_contact() {
        let c = CrossCase {
            speed: 0.1,
            angle_degrees: 30.0,
            wall_target: true,
        }
        .collision(2000.0);
        let scene = c.scene();
        let d0 = sub(scene.spheres[1].position, scene.spheres[0].position);
        let v = sub(scene.spheres[1].velocity, scene.spheres[0].velocity);
        let (t, vn) = approach(c.radius, d0, v).expect("they meet");
        // The scene starts 1 % of the radius (along x) before a contact along x.
        assert!((t * 0.1 * 30f64.to_radians().cos() / (0.01 * c.radius) - 1.0).abs() < 1e-9);
        assert!((vn / (0.1 * 30f64.to_radians().cos()) - 1.0).abs() < 1e-9);
        assert_eq!(cases().len(), 18);
    }
}
