//! The sweeps of many bodies run for a fixed simulated time at each level against a finer
//! reference: the sheared lattice bed (mean stress, packing) and the falling pile of AR-5 grains.

use super::{Level, ObservableSweep, Sweep};
use crate::verify::collision::Collision;
use crate::verify::scenes::{lattice_bed_scene, multisphere_pile_scene};
use lsc_engine::analysis::overlap::{
    segment_rectangle_overlap_fraction, sphere_prism_overlap_volume,
};
use lsc_engine::physics::Simulation;
use lsc_engine::scene::paper::PAPER_DIAMETER;
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::{Material, Scene, SphereSpec, TimeStep};
use std::time::Instant;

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
            .min(crate::verify::stability::MAX_CASE_STEPS * 4);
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
    for _ in 0..settle_steps.min(crate::verify::stability::MAX_CASE_STEPS) {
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
