//! The sweeps of one collision: elastic and viscoelastic normal impacts and an oblique one,
//! their observables against the reference level.

use super::{
    Level, MAX_REPEATS, MIN_REPEATS, ObservableSweep, Sweep, WorkPrecisionSettings,
    hertz_contact_time_constant, hertz_contact_time_exact,
};
use crate::verify::collision::{Collision, CollisionResult, glass};
use lsc_engine::physics::timestep::hertz_max_overlap;
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_shared::scene::Material;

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
