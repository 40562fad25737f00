//! Work–precision report (`lscd verify work-precision`): how the error of each
//! observable falls as the time step shrinks, against the wall-clock time each step costs, and
//! the observed order of convergence.
//!
//! Sweeps:
//! - the elastic normal impact (Chung & Ooi test 1, glass), against the Hertz solution: e = 1,
//!   the contact time with the exact constant (see [`hertz_contact_time_exact`]) and the maximum
//!   overlap;
//! - the visco-elastic normal impact (the paper's material) and an oblique impact (the paper's
//!   material, 70° on a fixed sphere), against the same collision at dt = t_c /
//!   [`REFERENCE_STEPS_PER_CONTACT`] (no closed form holds there);
//! - a small dense packing of the paper's spheres sheared by a rough lid, against its own run at
//!   the finest step: packing fraction and mean stress of a control volume at a fixed simulated
//!   time.
//!
//! The step levels are dt = t_c / N with t_c the elastic Hertz contact time of the case (for the
//! packing: the builder's shortest contact time at the scene's impact speed). Errors are relative,
//! |x − x_ref| / |x_ref|. The order is the least-squares slope of ln(error) against ln(dt) over
//! the levels whose error is above round-off ([`ROUNDOFF_FLOOR`]).
//!
//! - falling AR = 5 grains (multisphere bodies): θx (the angle of the long axis to x) and the
//!   mean height at a fixed time, against the finest step.
//!
//! The statistical error of averages against averaging time is a report of its own
//! (`lscd verify statistics`, [`super::statistics`]).

use super::collision::{Collision, CollisionResult, glass};
use super::scenes::{lattice_bed_scene, multisphere_pile_scene};
use crate::plot::{LogLogLine, log_log_svg};
use crate::stats::log_log_slope;
use lsc_engine::analysis::overlap::{
    segment_rectangle_overlap_fraction, sphere_prism_overlap_volume,
};
use lsc_engine::physics::Simulation;
use lsc_engine::physics::timestep::hertz_max_overlap;
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::{Material, Scene, SphereSpec, TimeStep};
use serde::Serialize;
use statrs::function::gamma::gamma;
use std::fmt::Write as _;
use std::time::Instant;

/// Steps per contact time of the swept levels (dt = t_c / N, halving from level to level).
pub const LEVELS: [f64; 7] = [12.5, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0];
/// Steps per contact time of the fine-dt reference of the collisions without a closed form.
pub const REFERENCE_STEPS_PER_CONTACT: f64 = 25600.0;
/// Relative errors at or below this are round-off and left out of the order fit.
pub const ROUNDOFF_FLOOR: f64 = 1e-12;
/// Most repeats of one collision level when timing it.
const MAX_REPEATS: usize = 1000;
/// Fewest repeats of one collision level when timing it.
const MIN_REPEATS: usize = 5;
/// Levels (the finest ones) of the second, asymptotic order fit.
pub const FINE_FIT_LEVELS: usize = 4;

/// The constant of the exact elastic Hertz contact time t_c = C δ_max / v:
/// C = 2 ∫₀¹ dx / √(1 − x^{5/2}) = (4/5) B(2/5, 1/2) = 2.94328… (the 2.868 of the usual formula
/// is C (15/16)^{2/5} rounded to four digits, 1e-4 off: too coarse to measure convergence).
pub fn hertz_contact_time_constant() -> f64 {
    0.8 * gamma(0.4) * gamma(0.5) / gamma(0.9)
}

/// Exact elastic Hertz contact time, s, for effective mass (kg), radius (m), modulus (Pa) and
/// impact speed (m/s).
pub fn hertz_contact_time_exact(
    effective_mass: f64,
    effective_radius: f64,
    effective_youngs: f64,
    speed: f64,
) -> f64 {
    hertz_contact_time_constant()
        * hertz_max_overlap(effective_mass, effective_radius, effective_youngs, speed)
        / speed
}

/// Least-squares slope of ln(error) against ln(dt) over the points whose error is finite and
/// above [`ROUNDOFF_FLOOR`]; `None` with fewer than three such points. Returns the slope and the
/// number of points used.
pub fn observed_order(dts: &[f64], errors: &[f64]) -> Option<(f64, usize)> {
    let points: Vec<(f64, f64)> = dts
        .iter()
        .zip(errors)
        .filter(|(_, e)| **e > ROUNDOFF_FLOOR)
        .map(|(&dt, &e)| (dt, e))
        .collect();
    log_log_slope(&points, 3)
}

/// One time-step level of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Level {
    /// N of dt = t_c / N.
    pub steps_per_contact: f64,
    /// Time step, s.
    pub dt: f64,
    /// Wall-clock seconds of the stepping loop of one run at this level (median over `repeats`).
    pub wall_seconds: f64,
    /// Runs timed for `wall_seconds`.
    pub repeats: u32,
    /// Set when the stability guard stopped this level (its values are then left out).
    pub stopped_by_guard: Option<String>,
}

/// One observable across the levels of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct ObservableSweep {
    /// Name and unit.
    pub name: String,
    /// The value the errors are measured against.
    pub reference: f64,
    /// Where the reference comes from (formula, or the fine-dt run).
    pub reference_source: String,
    /// Value at each level (`null` in JSON where a level did not run).
    pub values: Vec<f64>,
    /// Relative error at each level.
    pub errors: Vec<f64>,
    /// Observed order of convergence (least-squares slope), if at least three levels are above
    /// round-off.
    pub order: Option<f64>,
    /// Levels used in the order fit.
    pub fitted_levels: usize,
    /// Observed order over the finest [`FINE_FIT_LEVELS`] levels only (the asymptotic range).
    pub order_fine: Option<f64>,
}

impl ObservableSweep {
    fn new(
        name: &str,
        reference: f64,
        reference_source: String,
        values: Vec<f64>,
        dts: &[f64],
    ) -> Self {
        let errors: Vec<f64> = values
            .iter()
            .map(|v| {
                let e = if reference == 0.0 {
                    (v - reference).abs()
                } else {
                    ((v - reference) / reference).abs()
                };
                if e.is_finite() { e } else { f64::INFINITY }
            })
            .collect();
        let fit = observed_order(dts, &errors);
        let fine = |v: &[f64]| v[v.len().saturating_sub(FINE_FIT_LEVELS)..].to_vec();
        let fine_fit = observed_order(&fine(dts), &fine(&errors));
        Self {
            order_fine: fine_fit.map(|f| f.0),
            name: name.to_string(),
            reference,
            reference_source,
            values,
            order: fit.map(|f| f.0),
            fitted_levels: fit.map_or(0, |f| f.1),
            errors,
        }
    }
}

/// One work–precision sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    /// What was simulated.
    pub name: String,
    /// The contact time t_c the levels are fractions of, s.
    pub contact_time: f64,
    /// The levels, coarse to fine.
    pub levels: Vec<Level>,
    /// The observables.
    pub observables: Vec<ObservableSweep>,
    /// Remarks: what is not reported and why, how values are defined.
    pub notes: Vec<String>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct WorkPrecisionReport {
    /// The sweeps.
    pub sweeps: Vec<Sweep>,
    /// Observables of the issue that are not reported, with the reason.
    pub not_reported: Vec<String>,
}

/// What to sweep and how hard to time it.
#[derive(Debug, Clone)]
pub struct WorkPrecisionSettings {
    /// Steps per contact time of the levels; successive levels should halve dt.
    pub levels: Vec<f64>,
    /// Steps per contact time of the fine-dt reference.
    pub reference_steps_per_contact: f64,
    /// A collision level is repeated until its stepping loops add up to this many wall seconds
    /// (5 to 1000 repeats) and timed by the median, to time short runs reliably.
    pub min_wall_seconds: f64,
    /// The packing sweep; `None` leaves it out.
    pub packing: Option<PackingSettings>,
    /// The sweep of falling AR = 5 grains (θx); `None` leaves it out.
    pub grains: Option<GrainPileSettings>,
}

impl Default for WorkPrecisionSettings {
    fn default() -> Self {
        Self {
            levels: LEVELS.to_vec(),
            reference_steps_per_contact: REFERENCE_STEPS_PER_CONTACT,
            min_wall_seconds: 2e-2,
            packing: Some(PackingSettings::default()),
            grains: Some(GrainPileSettings::default()),
        }
    }
}

/// An observable of a collision: its name (with unit) and how to read it from a result.
struct CollisionObservable {
    name: &'static str,
    read: fn(&CollisionResult) -> f64,
    /// The analytic value and its source, where one exists.
    analytic: Option<(f64, String)>,
}

/// Run `c` once for its values, then repeat it until the loops add up to `min_wall` seconds
/// (at least [`MIN_REPEATS`] runs, at most [`MAX_REPEATS`]); the median loop time is the level's
/// run time (robust against the odd preempted run).
fn timed_run(c: &Collision, min_wall: f64) -> (CollisionResult, f64, u32) {
    let first = c.run();
    let mut times = vec![first.wall_seconds];
    let mut total = first.wall_seconds;
    while (total < min_wall || times.len() < MIN_REPEATS) && times.len() < MAX_REPEATS {
        let t = c.run().wall_seconds;
        total += t;
        times.push(t);
    }
    times.sort_by(f64::total_cmp);
    (first, times[times.len() / 2], times.len() as u32)
}

/// Sweep the levels of one collision; observables without an analytic value are measured
/// against the run at `settings.reference_steps_per_contact`.
fn collision_sweep(
    name: &str,
    base: Collision,
    observables: &[CollisionObservable],
    notes: Vec<String>,
    settings: &WorkPrecisionSettings,
) -> Sweep {
    let contact_time = base.hertz_contact_time();
    let mut levels = Vec::new();
    let mut results = Vec::new();
    for &n in &settings.levels {
        let c = Collision {
            steps_per_contact: n,
            ..base
        };
        let (result, wall, repeats) = timed_run(&c, settings.min_wall_seconds);
        levels.push(Level {
            steps_per_contact: n,
            dt: result.dt,
            wall_seconds: wall,
            repeats,
            stopped_by_guard: None,
        });
        results.push(result);
    }
    let needs_reference = observables.iter().any(|o| o.analytic.is_none());
    let reference = needs_reference.then(|| {
        Collision {
            steps_per_contact: settings.reference_steps_per_contact,
            ..base
        }
        .run()
    });
    let dts: Vec<f64> = levels.iter().map(|l| l.dt).collect();
    let observables = observables
        .iter()
        .map(|o| {
            let (value, source) = match (&o.analytic, &reference) {
                (Some((v, s)), _) => (*v, s.clone()),
                (None, Some(r)) => (
                    (o.read)(r),
                    format!(
                        "same collision at dt = t_c/{}",
                        settings.reference_steps_per_contact
                    ),
                ),
                (None, None) => (f64::NAN, "none".to_string()),
            };
            ObservableSweep::new(
                o.name,
                value,
                source,
                results.iter().map(o.read).collect(),
                &dts,
            )
        })
        .collect();
    Sweep {
        name: name.to_string(),
        contact_time,
        levels,
        observables,
        notes,
    }
}

/// The elastic normal impact: Chung & Ooi test 1 (glass, R = 10 mm, each sphere at 10 m/s),
/// against Hertz.
pub fn elastic_sweep(settings: &WorkPrecisionSettings) -> Sweep {
    let base = Collision {
        material: glass(),
        radius: 0.01,
        speed: 20.0,
        angle: 0.0,
        fixed_target: false,
        steps_per_contact: 50.0,
    };
    let e_star = base.coefficients().effective_youngs_modulus;
    let (m, r, v) = (base.effective_mass(), base.effective_radius(), base.speed);
    let observables = [
        CollisionObservable {
            name: "restitution",
            read: |r| r.restitution,
            analytic: Some((1.0, "1 (elastic)".into())),
        },
        CollisionObservable {
            name: "contact time (overlap > 0), s",
            read: |r| r.overlap_time,
            analytic: Some((
                hertz_contact_time_exact(m, r, e_star, v),
                format!(
                    "Hertz {:.5} δ_max/v (exact constant)",
                    hertz_contact_time_constant()
                ),
            )),
        },
        CollisionObservable {
            name: "max overlap, m",
            read: |r| r.max_overlap,
            analytic: Some((
                hertz_max_overlap(m, r, e_star, v),
                "Hertz [15 m* v²/(16 E* √R*)]^(2/5)".into(),
            )),
        },
    ];
    collision_sweep(
        "elastic normal impact: two free glass spheres (Chung & Ooi test 1), 20 m/s relative",
        base,
        &observables,
        vec!["rebound spin: not applicable (μ = 0 at normal incidence: no tangential force, ω' = 0 exactly)".into()],
        settings,
    )
}

/// The visco-elastic normal impact: two free spheres of the paper's material at 0.1 m/s.
pub fn viscoelastic_sweep(settings: &WorkPrecisionSettings) -> Sweep {
    let base = Collision {
        material: Material::default(),
        radius: PAPER_DIAMETER / 2.0,
        speed: 0.1,
        angle: 0.0,
        fixed_target: false,
        steps_per_contact: 50.0,
    };
    let observables = [
        CollisionObservable {
            name: "restitution",
            read: |r| r.restitution,
            analytic: None,
        },
        CollisionObservable {
            name: "contact time (overlap > 0), s",
            read: |r| r.overlap_time,
            analytic: None,
        },
        CollisionObservable {
            name: "max overlap, m",
            read: |r| r.max_overlap,
            analytic: None,
        },
    ];
    collision_sweep(
        "visco-elastic normal impact: two free paper-material spheres (A_n = 3e-4 s), 0.1 m/s",
        base,
        &observables,
        vec![
            "no closed form at v* ≈ 1 (the Padé form is a few % off): errors against the fine-dt run".into(),
            "rebound spin: not applicable (normal incidence: ω' = 0 exactly)".into(),
            "the damping force uses the half-step velocity of velocity Verlet, which makes the scheme first order for it".into(),
        ],
        settings,
    )
}

/// The oblique impact: a paper-material sphere at 0.1 m/s, 70° from the normal, on a fixed one
/// (gross sliding).
pub fn oblique_sweep(settings: &WorkPrecisionSettings) -> Sweep {
    let base = Collision {
        material: Material::default(),
        radius: PAPER_DIAMETER / 2.0,
        speed: 0.1,
        angle: 70f64.to_radians(),
        fixed_target: true,
        steps_per_contact: 50.0,
    };
    let observables = [
        CollisionObservable {
            name: "restitution (normal impulse)",
            read: |r| r.impulse_restitution,
            analytic: None,
        },
        CollisionObservable {
            name: "tangential restitution (impulse)",
            read: |r| r.impulse_tangential_ratio,
            analytic: None,
        },
        CollisionObservable {
            name: "rebound spin ω'R, m/s",
            read: |r| r.spin_times_radius,
            analytic: None,
        },
        CollisionObservable {
            name: "contact time (overlap > 0), s",
            read: |r| r.overlap_time,
            analytic: None,
        },
        CollisionObservable {
            name: "max overlap, m",
            read: |r| r.max_overlap,
            analytic: None,
        },
    ];
    collision_sweep(
        "oblique impact: paper-material sphere on a fixed one, 0.1 m/s at 70° (gross sliding)",
        base,
        &observables,
        vec!["the rigid-body sliding formulas hold only approximately with Mindlin compliance: errors against the fine-dt run".into()],
        settings,
    )
}

/// The dense sheared packing.
#[derive(Debug, Clone)]
pub struct PackingSettings {
    /// Mobile spheres of the paper's material (before the lid is taken from the top layer).
    pub spheres: usize,
    /// Width of the square cell (periodic in x and y), in diameters.
    pub footprint_diameters: f64,
    /// Speed of the lid along x, m/s.
    pub lid_speed: f64,
    /// Simulated shear time, s (rounded up to whole steps of the coarsest level).
    pub shear_time: f64,
    /// Simulated settling time before shearing, s.
    pub settle_time: f64,
    /// Impact speed that sets t_c (and dt = auto while settling), m/s.
    pub impact_speed: f64,
}

impl Default for PackingSettings {
    fn default() -> Self {
        Self {
            spheres: 250,
            footprint_diameters: 6.0,
            lid_speed: 0.1,
            shear_time: 0.04,
            settle_time: 0.4,
            impact_speed: 0.5,
        }
    }
}

/// The z-slab the packing is measured in, m (it spans the whole periodic x–y cell).
#[derive(Debug, Clone, Copy)]
struct ControlSlab {
    z0: f64,
    z1: f64,
    width: f64,
}

impl ControlSlab {
    fn volume(&self) -> f64 {
        self.width * self.width * (self.z1 - self.z0)
    }

    /// Volume fraction of spheres in the slab (exact sphere–slab intersections).
    fn packing_fraction(&self, sim: &dyn Simulation) -> f64 {
        let st = sim.state();
        let solid: f64 = (0..st.len())
            .map(|i| {
                let [_, y, z] = st.position[i];
                let r = st.radius[i];
                sphere_prism_overlap_volume(r, y, z, y - 2.0 * r, y + 2.0 * r, self.z0, self.z1)
            })
            .sum();
        solid / self.volume()
    }

    /// Mean contact stress σ = (1/V) Σ w_c f_c ⊗ l_c of the slab, Pa, compression positive: f_c
    /// the force on the first sphere, l_c the branch vector (centre to centre, or contact point
    /// to centre for a wall), w_c the fraction of the branch inside the slab.
    fn mean_stress(&self, sim: &dyn Simulation) -> [[f64; 3]; 3] {
        let st = sim.state();
        let (ylo, yhi) = (-2.0 * self.width, 3.0 * self.width);
        let mut sigma = [[0.0; 3]; 3];
        for c in sim.contacts() {
            let centre = st.position[c.sphere];
            let start = match c.partner {
                Some(_) => lsc_engine::math::sub(centre, c.branch),
                None => c.point,
            };
            let share = segment_rectangle_overlap_fraction(
                [start[1], start[2]],
                [centre[1], centre[2]],
                ylo,
                yhi,
                self.z0,
                self.z1,
            );
            if share > 0.0 {
                for (a, row) in sigma.iter_mut().enumerate() {
                    for (b, s) in row.iter_mut().enumerate() {
                        *s += share * c.force[a] * c.branch[b];
                    }
                }
            }
        }
        let v = self.volume();
        sigma.map(|row| row.map(|s| s / v))
    }
}

/// The settled bed turned into the shear scene: every sphere listed explicitly, those of the top
/// layer (centres within one diameter of the highest) fixed and moving along x at `lid_speed`,
/// forming a rough lid; the slab between one diameter above the floor and one below the lid's
/// lowest centre is the control volume.
fn shear_scene(
    bed: &Scene,
    sim: &dyn Simulation,
    settings: &PackingSettings,
) -> Result<(Scene, ControlSlab, usize), String> {
    let st = sim.state();
    let d = PAPER_DIAMETER;
    let top = st.position.iter().map(|p| p[2]).fold(f64::MIN, f64::max);
    let is_lid = |z: f64| z > top - d;
    let width = bed.domain.max[0] - bed.domain.min[0];
    let lid_bottom = st
        .position
        .iter()
        .map(|p| p[2])
        .filter(|&z| is_lid(z))
        .fold(f64::MAX, f64::min);
    let slab = ControlSlab {
        z0: d,
        z1: lid_bottom - d,
        width,
    };
    // Written so that NaN heights are refused too.
    if slab.z1.partial_cmp(&(slab.z0 + d)) != Some(std::cmp::Ordering::Greater) {
        return Err(format!(
            "the settled bed is too shallow for a control volume (lid at z = {lid_bottom:.4e} m)"
        ));
    }
    let wrap = |x: f64| x.rem_euclid(width).min(width * (1.0 - 1e-15));
    let mut lid = 0;
    let spheres = (0..st.len())
        .map(|i| {
            let p = st.position[i];
            let fixed = is_lid(p[2]);
            lid += usize::from(fixed);
            SphereSpec {
                diameter: 2.0 * st.radius[i],
                position: [wrap(p[0]), wrap(p[1]), p[2]],
                velocity: if fixed {
                    [settings.lid_speed, 0.0, 0.0]
                } else {
                    st.velocity[i]
                },
                angular_velocity: if fixed { [0.0; 3] } else { st.omega[i] },
                fixed,
                material: "default".into(),
            }
        })
        .collect();
    let mut scene = bed.clone();
    scene.name = "sheared packing".into();
    scene.generated.clear();
    scene.spheres = spheres;
    scene.domain.max[2] = scene.domain.max[2].max(top + d);
    scene.time.impact_speed = Some(settings.impact_speed);
    Ok((scene, slab, lid))
}

/// The runs of a sweep at a fixed simulated time: per level its timing and measured values, and
/// the reference's values.
struct FixedTimeRuns {
    /// Simulated time every run reached, s.
    time: f64,
    /// The levels, with run times (NaN values where the guard stopped a level).
    levels: Vec<Level>,
    /// Measured values per level.
    values: Vec<Vec<f64>>,
    /// Measured values of the reference run.
    reference: Vec<f64>,
}

impl FixedTimeRuns {
    /// One [`ObservableSweep`] per measured value, named by `names`.
    fn observables(&self, names: &[&str], source: &str) -> Vec<ObservableSweep> {
        let dts: Vec<f64> = self.levels.iter().map(|l| l.dt).collect();
        names
            .iter()
            .enumerate()
            .map(|(k, name)| {
                ObservableSweep::new(
                    name,
                    self.reference.get(k).copied().unwrap_or(f64::NAN),
                    source.to_string(),
                    self.values
                        .iter()
                        .map(|v| v.get(k).copied().unwrap_or(f64::NAN))
                        .collect(),
                    &dts,
                )
            })
            .collect()
    }
}

/// Run `scene` at dt = `contact_time` / N for every N of `levels` and for the reference, all to
/// the same simulated time (about `target_time`, s, rounded up to whole steps of the coarsest
/// level; the ratios of the levels must be powers of two), and `measure` each at the end.
fn fixed_time_sweep(
    scene: &Scene,
    contact_time: f64,
    target_time: f64,
    levels: &[f64],
    reference_steps_per_contact: f64,
    measure: &dyn Fn(&dyn Simulation) -> Vec<f64>,
) -> Result<FixedTimeRuns, String> {
    let coarsest = levels
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
        .min(reference_steps_per_contact);
    // Whole steps of the coarsest level; finer levels take an integer multiple of them, so
    // every run ends at the same simulated time.
    let coarse_steps = (target_time * coarsest / contact_time).ceil().max(1.0);
    let time = coarse_steps * contact_time / coarsest;
    let run_level = |n: f64| -> Result<(Vec<f64>, f64), String> {
        let mut s = scene.clone();
        s.time.dt = TimeStep::Fixed(contact_time / n);
        let mut sim = build(
            &s,
            BuildOptions {
                force_dt: true,
                ..BuildOptions::default()
            },
        )
        .map_err(|e| format!("scene refused at dt = t_c/{n}: {e}"))?
        .simulation;
        let steps = ((coarse_steps * n / coarsest).round() as u64)
            .min(super::stability::MAX_CASE_STEPS * 4);
        let start = Instant::now();
        for _ in 0..steps {
            sim.step().map_err(|trip| trip.to_string())?;
        }
        let wall = start.elapsed().as_secs_f64();
        Ok((measure(sim.as_ref()), wall))
    };
    let (reference, _) = run_level(reference_steps_per_contact).map_err(|e| {
        format!("the reference run at dt = t_c/{reference_steps_per_contact} failed: {e}")
    })?;
    let mut rows = Vec::new();
    let mut values = Vec::new();
    for &n in levels {
        let (v, wall, stopped) = match run_level(n) {
            Ok((v, wall)) => (v, wall, None),
            Err(e) => (Vec::new(), f64::NAN, Some(e)),
        };
        values.push(v);
        rows.push(Level {
            steps_per_contact: n,
            dt: contact_time / n,
            wall_seconds: wall,
            repeats: 1,
            stopped_by_guard: stopped,
        });
    }
    Ok(FixedTimeRuns {
        time,
        levels: rows,
        values,
        reference,
    })
}

/// The packing sweep: settle, build the shear scene, run it for the same simulated time at every
/// level and at the reference, and compare packing fraction, mean pressure and shear stress.
pub fn packing_sweep(
    packing: &PackingSettings,
    levels: &[f64],
    reference_steps_per_contact: f64,
) -> Result<Sweep, String> {
    let bed = lattice_bed_scene(
        packing.spheres,
        packing.footprint_diameters,
        9.81,
        Some(packing.impact_speed),
    );
    let mut settled = build(&bed, BuildOptions::default())
        .map_err(|e| format!("bed scene refused: {e}"))?
        .simulation;
    let settle_steps = (packing.settle_time / settled.dt()).ceil() as u64;
    for _ in 0..settle_steps.min(super::stability::MAX_CASE_STEPS) {
        settled
            .step()
            .map_err(|trip| format!("settling stopped: {trip}"))?;
    }
    let (scene, slab, lid) = shear_scene(&bed, settled.as_ref(), packing)?;
    let contact_time = build(&scene, BuildOptions::default())
        .map_err(|e| format!("shear scene refused: {e}"))?
        .timestep
        .contact_time;
    let runs = fixed_time_sweep(
        &scene,
        contact_time,
        packing.shear_time,
        levels,
        reference_steps_per_contact,
        &|sim| {
            let sigma = slab.mean_stress(sim);
            vec![
                slab.packing_fraction(sim),
                (sigma[0][0] + sigma[1][1] + sigma[2][2]) / 3.0,
                0.5 * (sigma[0][2] + sigma[2][0]),
            ]
        },
    )?;
    let shear_time = runs.time;
    let source = format!("same packing at dt = t_c/{reference_steps_per_contact}");
    let names = [
        "packing fraction of the control volume",
        "mean pressure tr(σ)/3, Pa",
        "shear stress σ_xz, Pa",
    ];
    let observables = runs.observables(&names, &source);
    Ok(Sweep {
        name: format!(
            "dense packing: {} paper spheres settled under gravity, sheared for {shear_time:.4} s by a rough lid of {lid} \
             of them moving at {} m/s (cell {} d × {} d, periodic in x and y, floor plane)",
            packing.spheres, packing.lid_speed, packing.footprint_diameters, packing.footprint_diameters
        ),
        contact_time,
        levels: runs.levels,
        observables,
        notes: vec![
            format!(
                "control volume: z from {:.4e} m to {:.4e} m over the whole cell; values at t = {shear_time:.4} s \
                 after the lid starts; σ = (1/V) Σ w f ⊗ l (compression positive, w = share of the branch inside)",
                slab.z0, slab.z1
            ),
            tangential_limit_note(contact_time, packing.impact_speed),
            "θx: spheres have no axis; see the falling-grain sweep".into(),
            "a dense packing is chaotic: differences between steps grow with time, so the order measured here \
             depends on the shear time"
                .into(),
        ],
    })
}

/// What the tangential stability limit of two paper spheres at `impact_speed` (m/s) is, in units
/// of the contact time `contact_time` (s), next to the normal contact's limit.
fn tangential_limit_note(contact_time: f64, impact_speed: f64) -> String {
    let c = Collision {
        material: Material::default(),
        radius: PAPER_DIAMETER / 2.0,
        speed: impact_speed,
        angle: 0.0,
        fixed_target: false,
        steps_per_contact: 50.0,
    };
    let (m, r, coef) = (c.effective_mass(), c.effective_radius(), c.coefficients());
    let tangential =
        lsc_engine::physics::timestep::tangential_stability_limit(m, r, &coef, impact_speed);
    let normal = lsc_engine::physics::timestep::contact_stability_limit(m, r, &coef, impact_speed);
    format!(
        "stability limits at {impact_speed} m/s: normal contact t_c/{:.1}, sticking tangential contact t_c/{:.1} \
         (Mindlin spring + A_t damping on 2/7 m*, linear estimate; the builder checks the smaller): levels \
         coarser than the latter are outside it",
        contact_time / normal,
        contact_time / tangential
    )
}

/// Steps per contact time of the falling-grain reference run.
pub const GRAIN_REFERENCE_STEPS_PER_CONTACT: f64 = 1600.0;

/// The falling-grain sweep.
#[derive(Debug, Clone)]
pub struct GrainPileSettings {
    /// AR = 5 grains dropped (see [`multisphere_pile_scene`]).
    pub bodies: usize,
    /// Simulated time, s (rounded up to whole steps of the coarsest level).
    pub fall_time: f64,
}

impl Default for GrainPileSettings {
    fn default() -> Self {
        Self {
            bodies: 8,
            fall_time: 0.1,
        }
    }
}

/// θx against dt: AR = 5 grains (9 overlapping subspheres) filled at random above a floor fall,
/// hit it and each other; the mean θx (angle of the long axis to x, folded into [0, π/2]) and
/// the mean centre height at a fixed time, against the same run at the finest step.
pub fn grain_pile_sweep(
    settings: &GrainPileSettings,
    levels: &[f64],
    reference_steps_per_contact: f64,
) -> Result<Sweep, String> {
    use lsc_engine::analysis::orientation::alignment_angle;
    let scene = multisphere_pile_scene(settings.bodies);
    let contact_time = build(&scene, BuildOptions::default())
        .map_err(|e| format!("grain scene refused: {e}"))?
        .timestep
        .contact_time;
    let runs = fixed_time_sweep(
        &scene,
        contact_time,
        settings.fall_time,
        levels,
        reference_steps_per_contact,
        &|sim| {
            let b = sim.bodies();
            let angles: Vec<f64> = (0..b.len())
                .filter_map(|i| alignment_angle(b.axis(i)))
                .collect();
            let count = angles.len().max(1) as f64;
            let height = b.position.iter().map(|p| p[2]).sum::<f64>() / b.len().max(1) as f64;
            vec![angles.iter().sum::<f64>() / count, height]
        },
    )?;
    let source = format!("same grains at dt = t_c/{reference_steps_per_contact}");
    let observables = runs.observables(&["mean θx, rad", "mean centre height, m"], &source);
    Ok(Sweep {
        name: format!(
            "falling grains: {} AR = 5 grains (9 overlapping subspheres, paper material) dropped onto a floor, \
             {:.4} s (cell 6 d × 6 d, periodic in x and y)",
            settings.bodies, runs.time
        ),
        contact_time,
        levels: runs.levels,
        observables,
        notes: vec![
            "t_c is the builder's shortest contact time (subsphere contacts at its impact speed)".into(),
            "θx of a falling pile, not of a sheared packing; collisions between grains make the runs diverge, \
             so the order depends on the time"
                .into(),
        ],
    })
}

/// Run every sweep.
pub fn run_work_precision(settings: &WorkPrecisionSettings) -> WorkPrecisionReport {
    // Two spheres gain nothing from parallel passes: time them on one worker thread, where the
    // run time is the integration's rather than the thread pool's.
    let collisions = || {
        vec![
            elastic_sweep(settings),
            viscoelastic_sweep(settings),
            oblique_sweep(settings),
        ]
    };
    let mut sweeps = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool.install(collisions),
        Err(_) => collisions(),
    };
    let mut not_reported = vec![
        "θx in a sheared packing: the sheared packing is of spheres; θx is measured on falling AR = 5 grains"
            .to_string(),
        "statistical error of averages against averaging time: see `lscd verify statistics`"
            .to_string(),
    ];
    if let Some(p) = &settings.packing {
        // Levels at least 8x coarser than the reference, so that its own error stays small.
        let levels: Vec<f64> = settings
            .levels
            .iter()
            .cloned()
            .filter(|n| 8.0 * n <= PACKING_REFERENCE_STEPS_PER_CONTACT)
            .collect();
        match packing_sweep(p, &levels, PACKING_REFERENCE_STEPS_PER_CONTACT) {
            Ok(s) => sweeps.push(s),
            Err(e) => not_reported.push(format!("dense packing sweep: {e}")),
        }
    }
    if let Some(g) = &settings.grains {
        let levels: Vec<f64> = settings
            .levels
            .iter()
            .cloned()
            .filter(|n| 8.0 * n <= GRAIN_REFERENCE_STEPS_PER_CONTACT)
            .collect();
        match grain_pile_sweep(g, &levels, GRAIN_REFERENCE_STEPS_PER_CONTACT) {
            Ok(s) => sweeps.push(s),
            Err(e) => not_reported.push(format!("falling-grain sweep: {e}")),
        }
    }
    WorkPrecisionReport {
        sweeps,
        not_reported,
    }
}

/// Steps per contact time of the packing's reference run (fewer than the collisions': it is a
/// few hundred spheres).
pub const PACKING_REFERENCE_STEPS_PER_CONTACT: f64 = 3200.0;

/// A number for a table: scientific, or "n/a" when not finite.
fn cell(v: f64, width: usize) -> String {
    if v.is_finite() {
        format!("{v:>width$.3e}")
    } else {
        format!("{:>width$}", "n/a")
    }
}

/// The report as text tables: per sweep, the references, then one row per level with dt, the
/// wall-clock time and the relative error of each observable, then the observed orders.
pub fn format_work_precision(report: &WorkPrecisionReport) -> String {
    let mut out = String::new();
    for s in &report.sweeps {
        let _ = writeln!(out, "\n== {} ==", s.name);
        let _ = writeln!(out, "t_c = {:.4e} s; references:", s.contact_time);
        for (k, o) in s.observables.iter().enumerate() {
            let _ = writeln!(
                out,
                "  [{}] {} = {:.6e} ({})",
                k + 1,
                o.name,
                o.reference,
                o.reference_source
            );
        }
        let _ = write!(out, "{:>9} {:>11} {:>11}", "dt", "dt s", "wall s");
        for k in 0..s.observables.len() {
            let _ = write!(out, " {:>11}", format!("err [{}]", k + 1));
        }
        out.push('\n');
        for (i, l) in s.levels.iter().enumerate() {
            let _ = write!(
                out,
                "{:>9} {} {}",
                format!("t_c/{}", l.steps_per_contact),
                cell(l.dt, 11),
                cell(l.wall_seconds, 11)
            );
            for o in &s.observables {
                let _ = write!(out, " {}", cell(o.errors[i], 11));
            }
            if let Some(g) = &l.stopped_by_guard {
                let _ = write!(out, "  (stopped: {g})");
            }
            out.push('\n');
        }
        let _ = write!(out, "{:>9} {:>11} {:>11}", "order", "", "");
        for o in &s.observables {
            match o.order {
                Some(p) => {
                    let _ = write!(out, " {:>11}", format!("{p:.2} ({})", o.fitted_levels));
                }
                None => {
                    let _ = write!(out, " {:>11}", "n/a");
                }
            }
        }
        out.push('\n');
        let _ = write!(
            out,
            "{:>9} {:>11} {:>11}",
            format!("finest {FINE_FIT_LEVELS}"),
            "",
            ""
        );
        for o in &s.observables {
            let text = o
                .order_fine
                .map_or("n/a".to_string(), |p| format!("{p:.2}"));
            let _ = write!(out, " {text:>11}");
        }
        out.push('\n');
        for n in &s.notes {
            let _ = writeln!(out, "  note: {n}");
        }
    }
    let _ = writeln!(
        out,
        "\nerrors are relative to the reference; order = least-squares slope of ln(error) against ln(dt) over \
         the levels (count in brackets) with error above {ROUNDOFF_FLOOR:e}; \"finest {FINE_FIT_LEVELS}\": the same over \
         the {FINE_FIT_LEVELS} finest levels only"
    );
    for n in &report.not_reported {
        let _ = writeln!(out, "not reported: {n}");
    }
    out
}

/// Draw error against wall-clock time (log–log), one line per observable of every sweep, as an
/// SVG document.
pub fn plot_svg(report: &WorkPrecisionReport) -> Result<String, String> {
    // The marker tells the sweep, the colour the line.
    let mut lines: Vec<LogLogLine> = Vec::new();
    for (sweep_index, s) in report.sweeps.iter().enumerate() {
        let short = s.name.split(':').next().unwrap_or(&s.name);
        for o in &s.observables {
            let points: Vec<(f64, f64)> = s
                .levels
                .iter()
                .zip(&o.errors)
                .map(|(l, e)| (l.wall_seconds, *e))
                .filter(|(w, e)| w.is_finite() && *w > 0.0 && e.is_finite() && *e > 0.0)
                .collect();
            if !points.is_empty() {
                lines.push((format!("{short}: {}", o.name), sweep_index, points));
            }
        }
    }
    log_log_svg(
        "work–precision: relative error against wall-clock time of one run",
        "wall-clock time of one run, s (log)",
        "relative error (log)",
        &lines,
    )
}

impl std::fmt::Display for WorkPrecisionReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&format_work_precision(self))
    }
}
