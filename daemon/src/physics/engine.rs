//! The time-step loop: velocity Verlet over the sphere state, forces from the half Verlet list
//! (computed per pair in parallel, then gathered per sphere in a fixed order, so 1 and N threads
//! give the same bits), plane walls, gravity, and the stability guard.

use super::boundary::{Periodicity, PlaneWall};
use super::contact::{ContactKinematics, TangentialLaw, contact_force};
use super::guard::GuardTrip;
use super::material::PairTable;
use super::neighbour::{CHUNK, VerletList};
use super::state::SphereState;
use crate::math::{Vec3, ZERO, add, add_assign, is_finite, norm2, scale, sub};
use lsc_shared::scene::GuardSettings;
use rayon::prelude::*;

/// Pairs per parallel work item of the force pass (fixed, see [`CHUNK`]).
const PAIR_CHUNK: usize = 1024;

/// What the force pass of one pair leaves for the gather pass.
#[derive(Debug, Clone, Copy, Default)]
struct PairOutput {
    /// Force on the first sphere, N.
    force: Vec3,
    /// e_n × F_t, N (zero without friction).
    normal_cross_tangential: Vec3,
    /// Half the overlap, m: the contact point lies R − ξ/2 from each centre.
    half_overlap: f64,
}

/// Largest overlap seen in a force pass (and where), for the guard and the status.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct OverlapRecord {
    /// Overlap / smaller radius.
    pub fraction: f64,
    /// Overlap, m.
    pub overlap: f64,
    /// Sphere index.
    pub sphere: usize,
    /// Partner sphere, or `None` for a plane wall.
    pub partner: Option<usize>,
}

impl OverlapRecord {
    /// The larger of two records; ties go to the lower sphere index so the result does not
    /// depend on how the work was split.
    fn max(self, other: Self) -> Self {
        if other.fraction > self.fraction
            || (other.fraction == self.fraction && (other.sphere, other.partner) < (self.sphere, self.partner))
        {
            other
        } else {
            self
        }
    }
}

/// Settings of an engine that do not change during a run.
#[derive(Debug, Clone)]
pub struct EngineSettings {
    /// Time step, s.
    pub dt: f64,
    /// Box and periodic axes.
    pub periodicity: Periodicity,
    /// Gravitational acceleration, m/s².
    pub gravity: Vec3,
    /// Flat walls.
    pub planes: Vec<PlaneWall>,
    /// Contact constants of every material pair.
    pub pairs: PairTable,
    /// Verlet skin, m.
    pub skin: f64,
    /// Guard thresholds.
    pub guard: GuardSettings,
    /// Kinetic energy below which the jump criterion is not applied, J.
    pub energy_floor: f64,
}

/// Figures of the last step, for progress lines, status and benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StepStats {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Translational + rotational kinetic energy of the mobile spheres, J.
    pub kinetic_energy: f64,
    /// Touching pairs (sphere–sphere and sphere–plane).
    pub contacts: usize,
    /// Largest overlap of the last force pass.
    pub max_overlap: OverlapRecord,
    /// Neighbour-list builds so far.
    pub neighbour_builds: u64,
    /// Pairs in the Verlet list.
    pub listed_pairs: usize,
}

/// A running simulation of spheres, whatever its contact law.
pub trait Simulation: Send {
    /// Advance one step; stops (and leaves the state as it is) when the guard trips.
    fn step(&mut self) -> Result<(), GuardTrip>;
    /// The sphere state.
    fn state(&self) -> &SphereState;
    /// Figures of the last step.
    fn stats(&self) -> StepStats;
    /// The time step, s.
    fn dt(&self) -> f64;
    /// The stages this scene runs (for the start-up log).
    fn stages(&self) -> Vec<String>;
    /// Bytes of per-contact tangential history held (0 without friction).
    fn history_bytes(&self) -> usize;
    /// Stored elastic tangential force of the listed pair (i, j), N, if it is listed.
    fn tangential_spring(&self, i: usize, j: usize) -> Option<Vec3>;
}

/// The engine for tangential law `T`.
pub struct Engine<T: TangentialLaw> {
    state: SphereState,
    settings: EngineSettings,
    list: VerletList<T::History>,
    pair_output: Vec<PairOutput>,
    plane_history: Vec<T::History>,
    kinetic_partials: Vec<f64>,
    steps: u64,
    start_time: f64,
    kinetic_energy: f64,
    kinetic_energy_at_check: f64,
    contacts: usize,
    max_overlap: OverlapRecord,
}

impl<T: TangentialLaw> Engine<T> {
    /// Build the engine, list the neighbours and evaluate the initial forces.
    pub fn new(mut state: SphereState, settings: EngineSettings, start_time: f64) -> Self {
        let n = state.len();
        for p in state.position.iter_mut() {
            settings.periodicity.wrap(p);
        }
        let skin = settings.skin;
        let planes = settings.planes.len();
        let mut engine = Self {
            state,
            settings,
            list: VerletList::new(skin),
            pair_output: Vec::new(),
            plane_history: vec![T::History::default(); if T::ACTIVE { n * planes } else { 0 }],
            kinetic_partials: vec![0.0; n.div_ceil(CHUNK)],
            steps: 0,
            start_time,
            kinetic_energy: 0.0,
            kinetic_energy_at_check: 0.0,
            contacts: 0,
            max_overlap: OverlapRecord::default(),
        };
        engine.rebuild();
        engine.compute_forces();
        engine.kinetic_energy = engine.measure_kinetic_energy();
        engine.kinetic_energy_at_check = engine.kinetic_energy;
        engine
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.start_time + self.steps as f64 * self.settings.dt
    }

    fn rebuild(&mut self) {
        let per = self.settings.periodicity;
        for p in self.state.position.iter_mut() {
            per.wrap(p);
        }
        self.list.rebuild(&self.state, &per);
        self.pair_output.resize(self.list.len(), PairOutput::default());
    }

    /// Forces and torques on every sphere at the current positions and (half-step) velocities.
    fn compute_forces(&mut self) {
        let dt = self.settings.dt;
        let per = self.settings.periodicity;
        let table = &self.settings.pairs;
        let st = &self.state;
        let list = &mut self.list;

        // 1. Pair pass: every listed pair once, in parallel over fixed chunks of pairs.
        let (contacts, max_overlap) = self
            .pair_output
            .par_chunks_mut(PAIR_CHUNK)
            .zip(list.history.par_chunks_mut(PAIR_CHUNK))
            .zip(list.first.par_chunks(PAIR_CHUNK))
            .zip(list.second.par_chunks(PAIR_CHUNK))
            .map(|(((out, hist), first), second)| {
                let mut contacts = 0usize;
                let mut worst = OverlapRecord::default();
                for k in 0..out.len() {
                    let (i, j) = (first[k] as usize, second[k] as usize);
                    let d = per.min_image(sub(st.position[i], st.position[j]));
                    let r2 = norm2(d);
                    let (ri, rj) = (st.radius[i], st.radius[j]);
                    let rsum = ri + rj;
                    if r2 >= rsum * rsum {
                        out[k] = PairOutput::default();
                        hist[k] = T::History::default();
                        continue;
                    }
                    let r = r2.sqrt();
                    let overlap = rsum - r;
                    let normal = scale(d, 1.0 / r);
                    let half = 0.5 * overlap;
                    let kin = ContactKinematics {
                        normal,
                        overlap,
                        effective_radius: ri * rj / rsum,
                        arm_i: ri - half,
                        arm_j: rj - half,
                        relative_velocity: sub(st.velocity[i], st.velocity[j]),
                        omega_i: st.omega[i],
                        omega_j: st.omega[j],
                    };
                    let coef = table.get(st.material[i], st.material[j]);
                    let cf = contact_force::<T>(&kin, coef, &mut hist[k], dt);
                    out[k] = PairOutput {
                        force: cf.force_on_i,
                        normal_cross_tangential: cf.normal_cross_tangential,
                        half_overlap: half,
                    };
                    contacts += 1;
                    let rec = OverlapRecord {
                        fraction: overlap / ri.min(rj),
                        overlap,
                        sphere: i,
                        partner: Some(j),
                    };
                    worst = worst.max(rec);
                }
                (contacts, worst)
            })
            .reduce(
                || (0, OverlapRecord::default()),
                |a, b| (a.0 + b.0, a.1.max(b.1)),
            );

        // 2. Gather pass: each sphere sums its pairs in list order (rows, then incoming).
        let pair_output = &self.pair_output;
        let list = &self.list;
        let radius = &self.state.radius;
        self.state
            .force
            .par_chunks_mut(CHUNK)
            .zip(self.state.torque.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (force, torque))| {
                for (o, (f_out, t_out)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
                    let i = c * CHUNK + o;
                    let ri = radius[i];
                    let mut f = ZERO;
                    let mut t = ZERO;
                    for k in list.row_start[i] as usize..list.row_start[i + 1] as usize {
                        let p = &pair_output[k];
                        f = add(f, p.force);
                        if T::ACTIVE {
                            t = sub(t, scale(p.normal_cross_tangential, ri - p.half_overlap));
                        }
                    }
                    for &k in &list.incoming[list.incoming_start[i] as usize..list.incoming_start[i + 1] as usize] {
                        let p = &pair_output[k as usize];
                        f = sub(f, p.force);
                        if T::ACTIVE {
                            t = sub(t, scale(p.normal_cross_tangential, ri - p.half_overlap));
                        }
                    }
                    *f_out = f;
                    *t_out = t;
                }
            });

        // 3. Plane walls, per sphere (only when the scene has any).
        let mut plane_contacts = 0;
        let mut plane_worst = OverlapRecord::default();
        if !self.settings.planes.is_empty() {
            let planes = &self.settings.planes;
            let time = self.start_time + self.steps as f64 * dt;
            let np = planes.len();
            let SphereState {
                position,
                velocity,
                omega,
                force,
                torque,
                radius,
                material,
                kinematic,
                ..
            } = &mut self.state;
            let (position, velocity, omega, radius, material, kinematic) =
                (&*position, &*velocity, &*omega, &*radius, &*material, &*kinematic);
            // Contacts of sphere i with every plane; `hist` holds its springs (empty without friction).
            let evaluate = |i: usize, hist: &mut [T::History]| -> (Vec3, Vec3, usize, OverlapRecord) {
                let mut f = ZERO;
                let mut t = ZERO;
                let mut count = 0;
                let mut worst = OverlapRecord::default();
                if kinematic[i] {
                    return (f, t, count, worst);
                }
                let ri = radius[i];
                for (p, plane) in planes.iter().enumerate() {
                    let overlap = ri - plane.distance(position[i], time);
                    if overlap <= 0.0 {
                        if T::ACTIVE {
                            hist[p] = T::History::default();
                        }
                        continue;
                    }
                    let kin = ContactKinematics {
                        normal: plane.normal,
                        overlap,
                        effective_radius: ri,
                        arm_i: ri - 0.5 * overlap,
                        arm_j: 0.0,
                        relative_velocity: sub(velocity[i], plane.velocity),
                        omega_i: omega[i],
                        omega_j: ZERO,
                    };
                    let coef = table.get(material[i], plane.material);
                    let mut unused = T::History::default();
                    let h = if T::ACTIVE { &mut hist[p] } else { &mut unused };
                    let cf = contact_force::<T>(&kin, coef, h, dt);
                    f = add(f, cf.force_on_i);
                    if T::ACTIVE {
                        t = sub(t, scale(cf.normal_cross_tangential, ri - 0.5 * overlap));
                    }
                    count += 1;
                    worst = worst.max(OverlapRecord {
                        fraction: overlap / ri,
                        overlap,
                        sphere: i,
                        partner: None,
                    });
                }
                (f, t, count, worst)
            };
            let apply = |c: usize, force: &mut [Vec3], torque: &mut [Vec3], hist: &mut [T::History]| {
                let mut count = 0;
                let mut worst = OverlapRecord::default();
                let stride = if T::ACTIVE { np } else { 0 };
                for o in 0..force.len() {
                    let (f, t, k, w) = evaluate(c * CHUNK + o, &mut hist[o * stride..(o + 1) * stride]);
                    add_assign(&mut force[o], f);
                    add_assign(&mut torque[o], t);
                    count += k;
                    worst = worst.max(w);
                }
                (count, worst)
            };
            let reduce = |a: (usize, OverlapRecord), b: (usize, OverlapRecord)| (a.0 + b.0, a.1.max(b.1));
            let forces = force.par_chunks_mut(CHUNK).zip(torque.par_chunks_mut(CHUNK)).enumerate();
            (plane_contacts, plane_worst) = if T::ACTIVE {
                forces
                    .zip(self.plane_history.par_chunks_mut(CHUNK * np))
                    .map(|((c, (f, t)), h)| apply(c, f, t, h))
                    .reduce(|| (0, OverlapRecord::default()), reduce)
            } else {
                forces
                    .map(|(c, (f, t))| apply(c, f, t, &mut []))
                    .reduce(|| (0, OverlapRecord::default()), reduce)
            };
        }
        self.contacts = contacts + plane_contacts;
        self.max_overlap = max_overlap.max(plane_worst);
    }

    /// Kinetic energy of the mobile spheres, J, summed chunk by chunk in a fixed order.
    fn measure_kinetic_energy(&mut self) -> f64 {
        let st = &self.state;
        self.kinetic_partials
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, partial)| {
                let lo = c * CHUNK;
                let hi = (lo + CHUNK).min(st.len());
                let mut e = 0.0;
                for i in lo..hi {
                    if !st.kinematic[i] {
                        e += 0.5 * st.mass[i] * norm2(st.velocity[i]);
                        e += 0.5 * norm2(st.omega[i]) / st.inv_inertia[i];
                    }
                }
                *partial = e;
            });
        self.kinetic_partials.iter().sum()
    }

    /// Half kick: v += h (F/m + g), ω += h τ/I for the mobile spheres.
    fn kick(&mut self, h: f64) {
        let g = self.settings.gravity;
        let spin = T::ACTIVE;
        let st = &mut self.state;
        (
            st.velocity.par_chunks_mut(CHUNK),
            st.omega.par_chunks_mut(CHUNK),
            st.force.par_chunks(CHUNK),
            st.torque.par_chunks(CHUNK),
            st.inv_mass.par_chunks(CHUNK),
            st.inv_inertia.par_chunks(CHUNK),
            st.kinematic.par_chunks(CHUNK),
        )
            .into_par_iter()
            .for_each(|(v, w, f, t, im, ii, kin)| {
                for k in 0..v.len() {
                    if kin[k] {
                        continue;
                    }
                    v[k] = add(v[k], scale(add(scale(f[k], im[k]), g), h));
                    if spin {
                        w[k] = add(w[k], scale(t[k], h * ii[k]));
                    }
                }
            });
    }

    /// Drift: x += dt v for every sphere (kinematic ones with their prescribed velocity).
    fn drift(&mut self) {
        let dt = self.settings.dt;
        let st = &mut self.state;
        st.position
            .par_chunks_mut(CHUNK)
            .zip(st.velocity.par_chunks(CHUNK))
            .for_each(|(x, v)| {
                for k in 0..x.len() {
                    x[k] = add(x[k], scale(v[k], dt));
                }
            });
    }

    fn check_guard(&mut self) -> Result<(), GuardTrip> {
        let g = self.settings.guard;
        let step = self.steps;
        let time = self.time();
        if !self.kinetic_energy.is_finite() {
            let st = &self.state;
            let mut spheres = Vec::new();
            let mut quantity = String::new();
            for i in 0..st.len() {
                let bad = [
                    ("position", st.position[i]),
                    ("velocity", st.velocity[i]),
                    ("angular velocity", st.omega[i]),
                    ("force", st.force[i]),
                ]
                .into_iter()
                .find(|(_, v)| !is_finite(*v));
                if let Some((what, _)) = bad {
                    if spheres.is_empty() {
                        quantity = what.to_string();
                    }
                    spheres.push(i);
                    if spheres.len() == 8 {
                        break;
                    }
                }
            }
            return Err(GuardTrip::NonFinite {
                step,
                time,
                spheres,
                quantity,
            });
        }
        if self.max_overlap.fraction > g.max_overlap_fraction || !self.max_overlap.fraction.is_finite() {
            let m = self.max_overlap;
            return Err(GuardTrip::Overlap {
                step,
                time,
                sphere: m.sphere,
                partner: m.partner,
                overlap: m.overlap,
                fraction: m.fraction,
                limit: g.max_overlap_fraction,
            });
        }
        if step % g.check_interval as u64 == 0 {
            let before = self.kinetic_energy_at_check;
            let after = self.kinetic_energy;
            self.kinetic_energy_at_check = after;
            if after > self.settings.energy_floor && after > g.kinetic_energy_jump * before {
                let st = &self.state;
                let (fastest_sphere, fastest_speed) = (0..st.len())
                    .filter(|&i| !st.kinematic[i])
                    .map(|i| (i, norm2(st.velocity[i]).sqrt()))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                return Err(GuardTrip::EnergyJump {
                    step,
                    time,
                    before,
                    after,
                    limit: g.kinetic_energy_jump,
                    fastest_sphere,
                    fastest_speed,
                });
            }
        }
        Ok(())
    }
}

impl<T: TangentialLaw> Simulation for Engine<T> {
    fn step(&mut self) -> Result<(), GuardTrip> {
        let dt = self.settings.dt;
        self.kick(0.5 * dt);
        self.drift();
        self.steps += 1;
        let half_skin = 0.5 * self.settings.skin;
        if self.list.max_displacement2(&self.state.position, &self.settings.periodicity) > half_skin * half_skin {
            self.rebuild();
        }
        self.compute_forces();
        self.kick(0.5 * dt);
        self.kinetic_energy = self.measure_kinetic_energy();
        self.check_guard()
    }

    fn state(&self) -> &SphereState {
        &self.state
    }

    fn stats(&self) -> StepStats {
        StepStats {
            steps: self.steps,
            time: self.time(),
            kinetic_energy: self.kinetic_energy,
            contacts: self.contacts,
            max_overlap: self.max_overlap,
            neighbour_builds: self.list.builds,
            listed_pairs: self.list.len(),
        }
    }

    fn dt(&self) -> f64 {
        self.settings.dt
    }

    fn stages(&self) -> Vec<String> {
        let s = &self.settings;
        let mut out = vec![format!(
            "neighbour search: linked cells + half Verlet list, skin {:.3e} m",
            s.skin
        )];
        let damped = (0..self.state.len()).any(|i| {
            let m = self.state.material[i];
            s.pairs.get(m, m).normal_damping > 0.0
        });
        out.push(format!(
            "normal law: {} Hertz",
            if damped { "visco-elastic" } else { "elastic" }
        ));
        out.push(format!(
            "tangential law: {}{}",
            T::NAME,
            if T::ACTIVE {
                " (history per contact, sphere spin integrated)"
            } else {
                " (no history, no spin update)"
            }
        ));
        if !s.planes.is_empty() {
            out.push(format!("plane walls: {}", s.planes.len()));
        }
        let kinematic = self.state.kinematic.iter().filter(|k| **k).count();
        if kinematic > 0 {
            out.push(format!("kinematic spheres: {kinematic}"));
        }
        if s.gravity != ZERO {
            out.push(format!("gravity: {:?} m/s²", s.gravity));
        }
        let axes: Vec<&str> = ["x", "y", "z"]
            .iter()
            .zip(s.periodicity.periodic)
            .filter(|(_, p)| *p)
            .map(|(a, _)| *a)
            .collect();
        if !axes.is_empty() {
            out.push(format!("periodic axes: {}", axes.join(", ")));
        }
        out.push(format!(
            "stability guard: overlap > {} R, kinetic energy jump > {}x every {} steps, non-finite values",
            s.guard.max_overlap_fraction, s.guard.kinetic_energy_jump, s.guard.check_interval
        ));
        out
    }

    fn history_bytes(&self) -> usize {
        (self.list.history.len() + self.plane_history.len()) * std::mem::size_of::<T::History>()
    }

    fn tangential_spring(&self, i: usize, j: usize) -> Option<Vec3> {
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        let (lo, hi) = (self.list.row_start[i] as usize, self.list.row_start[i + 1] as usize);
        let k = self.list.second[lo..hi].binary_search(&(j as u32)).ok()?;
        Some(T::stored_force(&self.list.history[lo + k]))
    }
}
