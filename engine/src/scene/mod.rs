//! From a validated [`Scene`] to a running engine: materials to ids, generated spheres placed,
//! the time step chosen (or a user step checked against the stability limit), the tangential law
//! picked (no history when μ = 0), initial overlaps checked.

pub mod anchors;
mod bodies;
mod generate;
pub mod paper;
pub mod presets;
mod schedule;

pub use bodies::template;

pub use generate::{Rng, place_spheres};
pub use schedule::ShearSchedule;

use crate::math::{Vec3, norm};
use crate::physics::timestep::{hertz_contact_time, pair_stability_limit, rayleigh_time};
use crate::physics::{
    Engine, EngineSettings, Frictionless, MindlinCoulomb, PairTable, Periodicity, PlaneWall,
    Simulation, SphereInit, SphereState, TimeStepReport,
};
use lsc_shared::scene::{DEFAULT_MATERIAL, Material, Scene, SceneError, TimeStep};

/// Default settling threshold: mean kinetic energy per grain below this fraction of m g d_p.
pub const DEFAULT_SETTLE_FRACTION: f64 = 1e-4;

/// Choices made on the command line rather than in the scene.
#[derive(Debug, Clone, Copy)]
pub struct BuildOptions {
    /// Accept a user time step above the stability limit.
    pub force_dt: bool,
    /// Largest memory the scene's engine may be estimated to need, bytes (`--max-memory`);
    /// checked before anything is allocated.
    pub max_memory_bytes: f64,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            force_dt: false,
            max_memory_bytes: DEFAULT_MAX_MEMORY_GIB * GIB,
        }
    }
}

/// Bytes in a GiB.
pub const GIB: f64 = 1024.0 * 1024.0 * 1024.0;
/// Default of `--max-memory`, GiB: 8 GiB holds about 8 million spheres, 200 paper AR-5 cells.
pub const DEFAULT_MAX_MEMORY_GIB: f64 = 8.0;
/// Bytes per sphere the memory estimate assumes: the engine's state, contacts, neighbour list
/// and grid. Measured 570 B at the peak of building paper-ar5-overlap (41 000 spheres, max RSS)
/// and 708 B in `lscd bench` (`bytes/sphere`); the rest is margin for list growth and copies.
pub const ESTIMATED_BYTES_PER_SPHERE: f64 = 1024.0;

/// Spheres a scene will have once built (explicit, generated, the bodies' and fills'
/// subspheres, the cell's wall spheres), counted in f64 so that no count overflows.
pub fn estimated_sphere_count(scene: &Scene) -> f64 {
    let subspheres = |shape: &lsc_shared::scene::ShapeSpec| shape.subspheres.max(1) as f64;
    let walls = scene.cell.as_ref().map_or(0.0, |cell| {
        // The counts saturate at usize::MAX for absurd cells; their product is taken in f64.
        let c = bodies::CellWallCounts::of(cell);
        2.0 * c.along_x as f64 * (c.floor_rows as f64 + c.wall_rows as f64)
    });
    scene.spheres.len() as f64
        + scene.generated.iter().map(|g| g.count as f64).sum::<f64>()
        + scene
            .bodies
            .iter()
            .map(|b| subspheres(&b.shape))
            .sum::<f64>()
        + scene
            .fills
            .iter()
            .map(|f| f.count as f64 * subspheres(&f.shape))
            .sum::<f64>()
        + walls
}

/// Estimated memory of the built scene, bytes: [`ESTIMATED_BYTES_PER_SPHERE`] per sphere plus
/// the material pair table.
pub fn estimated_memory_bytes(scene: &Scene) -> f64 {
    let materials = 1.0 + scene.materials.len() as f64;
    estimated_sphere_count(scene) * ESTIMATED_BYTES_PER_SPHERE
        + materials * materials * std::mem::size_of::<crate::physics::PairCoefficients>() as f64
}

/// Refuse a scene whose estimated memory is above `max_bytes`, before anything is allocated
/// (`count = 1e12` tried to allocate 24 TB; `cell.width = 1e12` billions of wall spheres).
pub fn check_memory(scene: &Scene, max_bytes: f64) -> Result<(), SceneError> {
    let bytes = estimated_memory_bytes(scene);
    if bytes <= max_bytes {
        return Ok(());
    }
    Err(SceneError::new(
        "scene",
        format!(
            "{:.3e} spheres, an estimated {:.3} GiB",
            estimated_sphere_count(scene),
            bytes / GIB
        ),
        format!(
            "a scene of at most {:.3} GiB ({:.0} B a sphere); raise the bound with --max-memory GIB",
            max_bytes / GIB,
            ESTIMATED_BYTES_PER_SPHERE
        ),
    ))
}

/// A scene made ready to run.
pub struct BuiltScene {
    /// The shear cell's wall schedule (settle, then shear), if the scene has a cell.
    pub schedule: Option<ShearSchedule>,
    /// Sphere indices of the cell's wall spheres (empty without a cell).
    pub wall_spheres: std::ops::Range<usize>,
    /// The engine.
    pub simulation: Box<dyn Simulation>,
    /// How the time step was chosen.
    pub timestep: TimeStepReport,
    /// What the step depends on, for choosing it again when the walls start; `None` unless the
    /// scene has a cell, `dt = "auto"` and `shear_step = "auto"`.
    pub timestep_model: Option<TimeStepModel>,
    /// Names of the materials by id.
    pub material_names: Vec<String>,
}

/// Material list with ids: the default one is id 0, then the named ones in key order.
fn material_table(scene: &Scene) -> (Vec<String>, Vec<Material>) {
    let mut names = vec![DEFAULT_MATERIAL.to_string()];
    let mut mats = vec![scene.material];
    for (k, m) in &scene.materials {
        names.push(k.clone());
        mats.push(*m);
    }
    (names, mats)
}

fn material_id(names: &[String], name: &str) -> u16 {
    names.iter().position(|n| n == name).unwrap_or(0) as u16
}

/// All spheres of the scene in output order: the explicit ones, then each generated block.
fn collect_spheres(
    rng: &mut Rng,
    scene: &Scene,
    names: &[String],
    mats: &[Material],
) -> Result<SphereState, SceneError> {
    let mut state = SphereState::default();
    for s in &scene.spheres {
        let m = material_id(names, &s.material);
        state.push(SphereInit {
            position: s.position,
            velocity: s.velocity,
            omega: s.angular_velocity,
            radius: 0.5 * s.diameter,
            density: mats[m as usize].density,
            material: m,
            kinematic: s.fixed,
        });
    }
    for (b, g) in scene.generated.iter().enumerate() {
        let m = material_id(names, &g.material);
        let centres = place_spheres(g, &state, scene, rng).map_err(|placed| {
            SceneError::new(
                format!("generate[{b}].count"),
                g.count,
                format!(
                    "at most {placed} spheres of diameter {} fit without overlap in that region",
                    g.diameter
                ),
            )
        })?;
        for c in centres {
            state.push(SphereInit {
                position: c,
                velocity: g.velocity,
                omega: [0.0; 3],
                radius: 0.5 * g.diameter,
                density: mats[m as usize].density,
                material: m,
                kinematic: false,
            });
        }
    }
    Ok(state)
}

/// The default impact speed: the largest of the initial and prescribed speeds and the free-fall
/// speed from the highest starting point down to the box floor (along gravity), m/s (`build`
/// raises it to the elastic release speed of initial overlaps).
fn default_impact_speed(scene: &Scene, state: &SphereState, planes: &[PlaneWall]) -> f64 {
    let mut v: f64 = 0.0;
    for i in 0..state.len() {
        v = v.max(norm(state.velocity[i]) + norm(state.omega[i]) * state.radius[i]);
    }
    for p in planes {
        v = v.max(norm(p.velocity));
    }
    let g = norm(scene.domain.gravity);
    if g > 0.0 {
        let down: Vec3 = scene.domain.gravity.map(|c| c / g);
        // Height above the lowest point of the box along gravity.
        let floor = (0..3)
            .map(|a| {
                if down[a] > 0.0 {
                    scene.domain.max[a] * down[a]
                } else {
                    scene.domain.min[a] * down[a]
                }
            })
            .sum::<f64>();
        let mut drop: f64 = 0.0;
        for i in 0..state.len() {
            if !state.kinematic[i] {
                let depth = crate::math::dot(state.position[i], down);
                drop = drop.max(floor - depth);
            }
        }
        v = v.max((2.0 * g * drop.max(0.0)).sqrt());
    }
    if v > 0.0 { v } else { 0.01 }
}

/// A kind of contact partner for the time-step estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ContactKind {
    /// Sphere radius, m.
    radius: f64,
    /// Material id.
    material: u16,
    /// Prescribed motion (infinite mass).
    kinematic: bool,
    /// Mass the contact moves, kg: the sphere's, or a body's effective mass at its tip.
    mass: f64,
}

/// The distinct contact kinds of a scene: free and kinematic spheres, and each body's subspheres
/// with the body's effective mass at its tip.
fn contact_kinds(state: &SphereState, bodies: &crate::physics::BodySet) -> Vec<ContactKind> {
    let member_start = bodies.first_sphere.first().copied().unwrap_or(state.len());
    let mut kinds: Vec<ContactKind> = Vec::new();
    let mut add = |k: ContactKind| {
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    };
    for i in 0..member_start {
        add(ContactKind {
            radius: state.radius[i],
            material: state.material[i],
            kinematic: state.kinematic[i],
            mass: state.mass[i],
        });
    }
    for b in 0..bodies.len() {
        let s = bodies.first_sphere[b];
        add(ContactKind {
            radius: state.radius[s],
            material: state.material[s],
            kinematic: false,
            mass: bodies::tip_effective_mass(bodies, b),
        });
    }
    kinds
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

    /// The step for the shear phase of a run whose filling used `filling`: chosen again for
    /// [`shear_phase_impact_speed`] of the largest normal contact speed `measured` in the
    /// settled bed (m/s) and the shear velocity (m/s); never shorter than the filling's.
    pub fn shear_phase(
        &self,
        measured: f64,
        shear_velocity: f64,
        filling: &TimeStepReport,
    ) -> TimeStepReport {
        let speed = crate::physics::timestep::shear_phase_impact_speed(
            measured,
            shear_velocity,
            filling.impact_speed,
        );
        let report = self.automatic(speed);
        if report.dt > filling.dt {
            report
        } else {
            *filling
        }
    }

    /// Contact time, Rayleigh time and stability limit over every kind of contact, s.
    fn limits(&self, speed: f64) -> (f64, f64, f64) {
        timestep_limits(&self.kinds, &self.planes, &self.mats, &self.table, speed)
    }
}

/// Contact time, Rayleigh time and stability limit over every kind of contact in the scene.
fn timestep_limits(
    kinds: &[ContactKind],
    planes: &[PlaneWall],
    mats: &[Material],
    table: &PairTable,
    speed: f64,
) -> (f64, f64, f64) {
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
        for p in planes {
            consider(ka.mass, ka.radius, ka.material, p.material);
        }
    }
    (contact_time, rayleigh, limit.min(rayleigh))
}

/// Shortest time step a run accepts, s: below it the steps of any run are beyond counting (and
/// an automatic step this short says the materials are not physical).
pub const MIN_TIME_STEP: f64 = 1e-12;
/// Most steps a run may take unless `--force-dt`: about 70 times the paper's 100 s at its step
/// (1.5e7), weeks of wall time for a small scene.
pub const MAX_STEPS: f64 = 1e9;

/// Refuse a time step that is not finite, below [`MIN_TIME_STEP`], longer than the run, or that
/// makes the run longer than [`MAX_STEPS`] steps (the last unless `force_dt`).
fn check_step_count(
    scene: &Scene,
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
        " (the automatic step of these materials and time.impact_speed: check youngs_modulus, \
         normal_damping, density)"
    } else {
        ""
    };
    if !(dt.is_finite() && dt >= MIN_TIME_STEP) {
        return Err(SceneError::new(
            "time.dt",
            value,
            format!("a finite step of at least {MIN_TIME_STEP:e} s{hint}"),
        ));
    }
    let until = scene.time.until;
    let until_text = lsc_shared::format::number(until);
    if until > 0.0 && dt >= until {
        return Err(SceneError::new(
            "time.dt",
            value,
            format!("a step shorter than the run (time.until = {until_text} s){hint}"),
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

/// A random (seeded) order of `n` items (Fisher–Yates).
pub fn shuffled_order(n: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = Rng::new(seed);
    for i in (1..order.len()).rev() {
        let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
        order.swap(i, j);
    }
    order
}

/// `scene` with its spheres replaced by the spheres of `state` listed explicitly, sphere
/// `order[k]` as the k-th, with a fixed step `dt` (s): the same bed as another listing (for the
/// shuffled bench and the test that the engine's memory order hides the listing). The spheres
/// take the material of the scene's first generated bed.
pub fn listed_spheres(scene: &Scene, state: &SphereState, order: &[usize], dt: f64) -> Scene {
    let material = scene
        .generated
        .first()
        .map_or_else(|| "default".to_string(), |g| g.material.clone());
    let mut listed = scene.clone();
    listed.generated.clear();
    listed.spheres = order
        .iter()
        .map(|&i| lsc_shared::scene::SphereSpec {
            diameter: 2.0 * state.radius[i],
            position: state.position[i],
            velocity: state.velocity[i],
            angular_velocity: state.omega[i],
            fixed: state.kinematic[i],
            material: material.clone(),
        })
        .collect();
    listed.time.dt = TimeStep::Fixed(dt);
    listed
}

/// Build the engine of a validated scene.
pub fn build(scene: &Scene, options: BuildOptions) -> Result<BuiltScene, SceneError> {
    let built = build_with_impact_speed(scene, options, scene.time.impact_speed)?;
    if scene.time.impact_speed.is_none() {
        // Overlapping spheres at the start fly apart at up to their elastic release speed: the
        // default impact speed (and with it dt and the guard's energy floor) must cover it.
        let release = initial_release_speed(scene, built.simulation.as_ref());
        if release > built.timestep.impact_speed {
            return build_with_impact_speed(scene, options, Some(release));
        }
    }
    Ok(built)
}

/// Relative speed, m/s, at which the most overlapping initial contact flies apart if its elastic
/// Hertz energy (2/5) ρ ξ^{5/2} all turns into motion: √(2 U / m*). Zero without overlaps.
fn initial_release_speed(scene: &Scene, sim: &dyn Simulation) -> f64 {
    let worst = sim.stats().max_overlap;
    if worst.overlap <= 0.0 {
        return 0.0;
    }
    let (_, mats) = material_table(scene);
    let st = sim.state();
    let bodies = sim.bodies();
    let member_start = sim.member_start();
    // The mass a sphere moves with: its own, its body's, or infinite for a kinematic one.
    let mass = |i: usize| {
        if st.kinematic[i] {
            f64::INFINITY
        } else if i >= member_start {
            let b = bodies.first_sphere.partition_point(|&f| f <= i) - 1;
            bodies.mass[b]
        } else {
            st.mass[i]
        }
    };
    let i = worst.sphere;
    let (m_eff, r_eff, other) = match worst.partner {
        Some(j) => {
            let (mi, mj) = (mass(i), mass(j));
            let m = if mj.is_infinite() {
                mi
            } else if mi.is_infinite() {
                mj
            } else {
                mi * mj / (mi + mj)
            };
            (
                m,
                st.radius[i] * st.radius[j] / (st.radius[i] + st.radius[j]),
                st.material[j],
            )
        }
        None => (mass(i), st.radius[i], st.material[i]),
    };
    let coef = crate::physics::PairCoefficients::new(
        &mats[st.material[i] as usize],
        &mats[other as usize],
    );
    let rho = 4.0 / 3.0 * coef.effective_youngs_modulus * r_eff.sqrt();
    let energy = 0.4 * rho * worst.overlap.powf(2.5);
    (2.0 * energy / m_eff).sqrt()
}

/// [`build`] with the impact speed given (or the default from the scene's motion when `None`).
fn build_with_impact_speed(
    scene: &Scene,
    options: BuildOptions,
    impact_speed: Option<f64>,
) -> Result<BuiltScene, SceneError> {
    scene.validate()?;
    check_memory(scene, options.max_memory_bytes)?;
    let (names, mats) = material_table(scene);
    let table = PairTable::new(&mats);
    let mut rng = Rng::new(scene.seed);
    let mut state = collect_spheres(&mut rng, scene, &names, &mats)?;
    let mut kinematic_groups = Vec::new();
    let mut wall_spheres = 0..0;
    if let Some(cell) = &scene.cell {
        let d = &scene.domain;
        if !d.periodic[0] || ((d.max[0] - d.min[0]) / cell.length - 1.0).abs() > 1e-9 {
            return Err(SceneError::new(
                "domain",
                format!(
                    "x from {} to {} m, periodic = {}",
                    d.min[0], d.max[0], d.periodic[0]
                ),
                format!(
                    "periodic along x with length cell.length = {} m",
                    cell.length
                ),
            ));
        }
        let (left, right) =
            bodies::add_cell_walls(cell, material_id(&names, &cell.material), &mut state);
        wall_spheres = left.start..right.end;
        kinematic_groups.push(left);
        kinematic_groups.push(right);
    }
    let bodies = bodies::add_bodies(
        scene,
        &mats,
        &|n| material_id(&names, n),
        &mut state,
        &mut rng,
    )?;
    if state.mobile_count() == 0 {
        return Err(SceneError::new(
            "sphere",
            "no mobile sphere",
            "at least one sphere with fixed = false",
        ));
    }
    let planes: Vec<PlaneWall> = scene
        .planes
        .iter()
        .map(|p| {
            let n = norm(p.normal);
            PlaneWall {
                point: p.point,
                normal: p.normal.map(|c| c / n),
                velocity: p.velocity,
                material: material_id(&names, &p.material),
            }
        })
        .collect();

    let speed = impact_speed.unwrap_or_else(|| default_impact_speed(scene, &state, &planes));
    let model = TimeStepModel {
        kinds: contact_kinds(&state, &bodies),
        planes: planes.clone(),
        mats: mats.clone(),
        table: table.clone(),
        steps_per_contact: scene.time.steps_per_contact,
    };
    let auto = model.automatic(speed);
    let timestep = match scene.time.dt {
        TimeStep::Auto => auto,
        TimeStep::Fixed(dt) => {
            let TimeStepReport {
                contact_time,
                rayleigh_time: rayleigh,
                stability_limit,
                ..
            } = auto;
            if dt > stability_limit && !options.force_dt {
                return Err(SceneError::new(
                    "time.dt",
                    format!("{dt:e} s"),
                    format!(
                        "at most the stability limit {stability_limit:.4e} s (contact time {contact_time:.4e} s at \
                         {speed:.3} m/s, Rayleigh time {rayleigh:.4e} s); use --force-dt to run anyway"
                    ),
                ));
            }
            TimeStepReport {
                dt,
                safety_factor: stability_limit / dt,
                automatic: false,
                ..auto
            }
        }
    };
    check_step_count(scene, &timestep, options.force_dt)?;
    let (dt, automatic) = (timestep.dt, timestep.automatic);

    let max_radius = state.radius.iter().cloned().fold(0.0, f64::max);
    let skin = scene.neighbour.skin_fraction * 2.0 * max_radius;
    let d = &scene.domain;
    let length = [
        d.max[0] - d.min[0],
        d.max[1] - d.min[1],
        d.max[2] - d.min[2],
    ];
    for a in 0..3 {
        let reach = 2.0 * max_radius + skin;
        if d.periodic[a] && length[a] < 2.0 * reach {
            return Err(SceneError::new(
                "domain.max",
                format!("{:?} (length {:.4e} m along axis {a})", d.max, length[a]),
                format!(
                    "periodic lengths of at least 2 (largest diameter + skin) = {:.4e} m",
                    2.0 * reach
                ),
            ));
        }
    }
    let member_start = bodies.first_sphere.first().copied().unwrap_or(state.len());
    let total_mass: f64 = state.mass[..member_start].iter().chain(&bodies.mass).sum();
    let max_mass = state.mass[..member_start]
        .iter()
        .chain(&bodies.mass)
        .cloned()
        .fold(0.0, f64::max);
    let settings = EngineSettings {
        dt,
        periodicity: Periodicity {
            lo: d.min,
            length,
            periodic: d.periodic,
        },
        gravity: d.gravity,
        planes,
        pairs: table.clone(),
        skin,
        guard: scene.guard,
        energy_floor: 0.5 * speed * speed * (1e-3 * total_mass + max_mass),
        kinematic_groups,
    };
    let explicit = scene.spheres.len();
    let simulation: Box<dyn Simulation> = if table.any_friction() {
        Box::new(Engine::<MindlinCoulomb>::new(state, bodies, settings, 0.0))
    } else {
        Box::new(Engine::<Frictionless>::new(state, bodies, settings, 0.0))
    };
    let worst = simulation.stats().max_overlap;
    if worst.fraction > scene.guard.max_overlap_fraction {
        let name = |i: usize| {
            if i < explicit {
                format!("sphere[{i}]")
            } else {
                format!("generated sphere {i}")
            }
        };
        let partner = match worst.partner {
            Some(j) => name(j),
            None => "a plane".to_string(),
        };
        return Err(SceneError::new(
            format!("{}.position", name(worst.sphere)),
            format!(
                "{:?} (overlaps {partner} by {:.2} % of the smaller radius)",
                simulation.state().position[worst.sphere],
                100.0 * worst.fraction
            ),
            format!(
                "initial overlaps up to guard.max_overlap_fraction = {} of the smaller radius",
                scene.guard.max_overlap_fraction
            ),
        ));
    }
    let schedule = scene.cell.as_ref().map(|cell| {
        let bodies = simulation.bodies();
        let grains = if bodies.is_empty() {
            simulation.state().mobile_count()
        } else {
            bodies.len()
        };
        let grain_mass = if bodies.is_empty() {
            simulation
                .state()
                .mass
                .iter()
                .cloned()
                .find(|m| *m > 0.0)
                .unwrap_or(0.0)
        } else {
            bodies.mass[0]
        };
        ShearSchedule {
            walls: (0, 1),
            shear_velocity: cell.shear_velocity,
            settle_kinetic_energy: cell.settle_kinetic_energy.unwrap_or(
                DEFAULT_SETTLE_FRACTION
                    * grain_mass
                    * norm(scene.domain.gravity)
                    * cell.wall_sphere_diameter,
            ),
            settle_max_time: cell.settle_max_time,
            grains,
            started_at: None,
        }
    });
    Ok(BuiltScene {
        schedule,
        wall_spheres,
        simulation,
        timestep,
        timestep_model: (automatic
            && scene.cell.is_some()
            && scene.time.shear_step == lsc_shared::scene::ShearStep::Auto)
            .then_some(model),
        material_names: names,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::timestep::SHEAR_PHASE_SPEED_MARGIN;

    #[test]
    fn the_shear_phase_step_is_chosen_for_the_shear_and_never_shrinks() {
        let mut scene = presets::preset("demo").expect("demo preset").scene;
        let kept = build(&scene, BuildOptions::default()).expect("demo builds");
        assert!(
            kept.timestep_model.is_none(),
            "the filling's step is the default"
        );
        scene.time.shear_step = lsc_shared::scene::ShearStep::Auto;
        let built = build(&scene, BuildOptions::default()).expect("demo builds");
        let model = built
            .timestep_model
            .expect("shear_step = auto keeps its model");
        let filling = built.timestep;
        let v = scene.cell.as_ref().expect("a cell").shear_velocity;
        // A quiet settled bed: the shear velocity sets the speed.
        let shear = model.shear_phase(1e-3, v, &filling);
        assert_eq!(shear.impact_speed, SHEAR_PHASE_SPEED_MARGIN * v);
        assert!(shear.dt > filling.dt && shear.dt <= shear.stability_limit);
        assert_eq!(shear, model.automatic(shear.impact_speed));
        // A bed still moving fast: its speed counts, and the step never gets shorter.
        let busy = model.shear_phase(0.5, v, &filling);
        assert_eq!(
            busy.impact_speed,
            (SHEAR_PHASE_SPEED_MARGIN * 0.5).min(filling.impact_speed)
        );
        assert_eq!(model.shear_phase(10.0, v, &filling), filling);
        // A fixed step stays: no model.
        let mut fixed = scene.clone();
        fixed.time.dt = lsc_shared::scene::TimeStep::Fixed(filling.dt);
        let built = build(&fixed, BuildOptions::default()).expect("fixed dt builds");
        assert!(built.timestep_model.is_none());
    }
}
