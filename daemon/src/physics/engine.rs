//! The time-step loop: velocity Verlet over the sphere state, forces from the half Verlet list
//! (computed per pair in parallel, then gathered per sphere in a fixed order, so 1 and N threads
//! give the same bits), plane walls, gravity, and the stability guard.

use super::body::BodySet;
use super::boundary::{Periodicity, PlaneWall};
use super::contact::{ContactKinematics, TangentialLaw, contact_force};
use super::guard::GuardTrip;
use super::material::PairTable;
use super::neighbour::{CHUNK, VerletList};
use super::state::SphereState;
use crate::math::{Vec3, ZERO, add, is_finite, norm2, scale, sub};
use lsc_shared::scene::GuardSettings;
use rayon::prelude::*;

/// What the force pass of one pair leaves for its second sphere, in the incoming-ordered buffer.
#[derive(Debug, Clone, Copy, Default)]
struct PairOutput {
    /// Force on the first sphere, N (the second receives the opposite).
    force: Vec3,
    /// Torque on the second sphere about its centre, N m.
    torque: Vec3,
}

/// Writes to distinct elements of one slice from several threads at once.
struct DisjointWriter<'a, T> {
    ptr: *mut T,
    len: usize,
    _slice: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: the writer only performs writes to distinct indices (the contract of `write`), and
// values of T move between threads by value.
unsafe impl<T: Send> Send for DisjointWriter<'_, T> {}
unsafe impl<T: Send> Sync for DisjointWriter<'_, T> {}

impl<'a, T> DisjointWriter<'a, T> {
    fn new(slice: &'a mut [T]) -> Self {
        Self {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _slice: std::marker::PhantomData,
        }
    }

    /// Store `value` at `index`.
    ///
    /// # Safety
    /// No two calls during the writer's life may use the same index (the force pass writes slot
    /// `incoming_slot[k]` once for each pair k, and the slots are a permutation).
    #[inline(always)]
    unsafe fn write(&self, index: usize, value: T) {
        assert!(index < self.len);
        // SAFETY: in bounds (checked above) and not aliased (the caller's contract).
        unsafe { self.ptr.add(index).write(value) }
    }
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
            || (other.fraction == self.fraction
                && (other.sphere, other.partner) < (self.sphere, self.partner))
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
    /// Groups of kinematic spheres whose prescribed velocity can be changed while running (the
    /// shear cell's two walls), as sphere index ranges.
    pub kinematic_groups: Vec<std::ops::Range<usize>>,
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
    /// Bytes held by the state, the neighbour list, the pair buffers and the contact history.
    fn memory_bytes(&self) -> usize;
    /// Every touching contact of the last force evaluation, in a fixed order (pairs in list
    /// order, then sphere–plane contacts by sphere): for stress and fabric analysis.
    fn contacts(&self) -> Vec<ContactView>;
    /// The rigid bodies (empty for a scene of spheres).
    fn bodies(&self) -> &BodySet;
    /// The dynamic state, for checkpoints and settled states.
    fn snapshot(&self) -> EngineSnapshot;
    /// Continue from a snapshot of the same scene; errors say what does not match.
    fn restore(&mut self, snapshot: &EngineSnapshot) -> Result<(), String>;
    /// Index of the first subsphere of a body (the sphere count when there are none).
    fn member_start(&self) -> usize;
    /// Set the prescribed velocity (m/s) of kinematic group `group`; it takes effect at the next
    /// step. Errors say why (unknown group).
    fn set_group_velocity(&mut self, group: usize, velocity: Vec3) -> Result<(), String>;
}

/// Everything needed to continue a run bit for bit: the dynamic state of spheres and bodies, the
/// neighbour list with its contact history, and the step counters. The scene supplies the rest.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EngineSnapshot {
    /// Snapshot layout version.
    pub format: u32,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time at step 0, s.
    pub start_time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Sphere centres, m.
    pub position: Vec<Vec3>,
    /// Sphere velocities, m/s (prescribed ones for kinematic spheres).
    pub velocity: Vec<Vec3>,
    /// Sphere angular velocities, rad/s.
    pub omega: Vec<Vec3>,
    /// Sphere forces of the last evaluation, N.
    pub force: Vec<Vec3>,
    /// Sphere torques of the last evaluation, N m.
    pub torque: Vec<Vec3>,
    /// Body centres of mass, m.
    pub body_position: Vec<Vec3>,
    /// Body velocities, m/s.
    pub body_velocity: Vec<Vec3>,
    /// Body orientations [w, x, y, z].
    pub body_orientation: Vec<[f64; 4]>,
    /// Body-frame angular momenta, kg m²/s.
    pub body_angular_momentum: Vec<Vec3>,
    /// Body forces of the last evaluation, N.
    pub body_force: Vec<Vec3>,
    /// Body torques of the last evaluation, N m.
    pub body_torque: Vec<Vec3>,
    /// Neighbour pairs, first sphere (row order).
    pub pair_first: Vec<u32>,
    /// Neighbour pairs, second sphere.
    pub pair_second: Vec<u32>,
    /// Stored tangential spring of each pair, N (empty without friction).
    pub pair_spring: Vec<Vec3>,
    /// Sphere centres at the last list build, m.
    pub position_at_build: Vec<Vec3>,
    /// List builds so far.
    pub list_builds: u64,
    /// Stored tangential springs of the sphere–plane contacts, N (empty without friction).
    pub plane_spring: Vec<Vec3>,
    /// Kinetic energy at the last step and at the last guard check, J.
    pub kinetic_energy: [f64; 2],
}

/// Current layout version of [`EngineSnapshot`].
pub const SNAPSHOT_FORMAT: u32 = 1;

/// One contact as the analysis sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactView {
    /// First sphere.
    pub sphere: usize,
    /// Second sphere, or `None` for a plane wall.
    pub partner: Option<usize>,
    /// Force on the first sphere from the partner, N.
    pub force: Vec3,
    /// Branch vector r_i − r_j (minimum image), m; for a plane, from the contact point on the
    /// plane to the sphere centre.
    pub branch: Vec3,
    /// Point of contact, m (midway through the overlap).
    pub point: Vec3,
}

/// The engine for tangential law `T`.
pub struct Engine<T: TangentialLaw> {
    state: SphereState,
    /// Rigid bodies; their subspheres are the spheres from `member_start` on.
    bodies: BodySet,
    member_start: usize,
    settings: EngineSettings,
    list: VerletList<T::History>,
    pair_output: Vec<PairOutput>,
    /// Springs of the sphere–plane contacts, `planes` per sphere (zero-sized without friction).
    plane_history: Vec<T::History>,
    /// Force on each sphere from each plane in the last evaluation, `planes` per sphere, N.
    plane_force: Vec<Vec3>,
    kinetic_partials: Vec<f64>,
    /// Per-chunk kinetic energies of the bodies (fixed summation order).
    body_partials: Vec<f64>,
    steps: u64,
    start_time: f64,
    kinetic_energy: f64,
    kinetic_energy_at_check: f64,
    contacts: usize,
    max_overlap: OverlapRecord,
}

impl<T: TangentialLaw> Engine<T> {
    /// Build the engine, list the neighbours and evaluate the initial forces. The subspheres of
    /// `bodies` must be the last spheres of `state`, body by body.
    pub fn new(
        state: SphereState,
        bodies: BodySet,
        settings: EngineSettings,
        start_time: f64,
    ) -> Self {
        let n = state.len();
        let member_start = bodies.first_sphere.first().copied().unwrap_or(n);
        let skin = settings.skin;
        let planes = settings.planes.len();
        let mut engine = Self {
            state,
            bodies,
            member_start,
            settings,
            list: VerletList::new(skin),
            pair_output: Vec::new(),
            plane_history: vec![T::History::default(); n * planes],
            plane_force: vec![ZERO; n * planes],
            kinetic_partials: vec![0.0; n.div_ceil(CHUNK)],
            body_partials: Vec::new(),
            steps: 0,
            start_time,
            kinetic_energy: 0.0,
            kinetic_energy_at_check: 0.0,
            contacts: 0,
            max_overlap: OverlapRecord::default(),
        };
        engine.rebuild();
        engine.pair_pass();
        engine.sphere_pass(0.0);
        engine.body_pass(0.0);
        engine.kinetic_energy_at_check = engine.kinetic_energy;
        engine
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.start_time + self.steps as f64 * self.settings.dt
    }

    /// Wrap into the box (spheres one by one, bodies by their centre so they stay whole) and
    /// rebuild the neighbour list.
    fn rebuild(&mut self) {
        let per = self.settings.periodicity;
        for p in self.state.position[..self.member_start].iter_mut() {
            per.wrap(p);
        }
        if !self.bodies.is_empty() {
            for x in self.bodies.position.iter_mut() {
                per.wrap(x);
            }
            self.place_members();
        }
        self.list.rebuild(&self.state, &per);
        self.pair_output
            .resize(self.list.len(), PairOutput::default());
    }

    /// Put the subspheres where their bodies are.
    fn place_members(&mut self) {
        let m = self.member_start;
        let st = &mut self.state;
        self.bodies.place_spheres(
            &mut st.position[m..],
            &mut st.velocity[m..],
            &mut st.omega[m..],
        );
    }

    /// Bodies after the sphere pass: sum their subsphere forces, kick by `h` (s), add their
    /// kinetic energy.
    fn body_pass(&mut self, h: f64) {
        if self.bodies.is_empty() {
            return;
        }
        let st = &self.state;
        self.kinetic_energy += self.bodies.gather_kick(
            h,
            self.settings.gravity,
            &st.position,
            &st.force,
            &st.torque,
            &mut self.body_partials,
        );
    }

    /// Pass 1 of the force evaluation: every listed pair once, row by row in parallel over fixed
    /// chunks of spheres. The first sphere of each pair sums its row's forces directly into
    /// `force`/`torque`; what the second sphere needs is left in `pair_output` for pass 2.
    fn pair_pass(&mut self) {
        let dt = self.settings.dt;
        let per = self.settings.periodicity;
        let table = &self.settings.pairs;
        let list = &mut self.list;
        let row_start = &list.row_start[..];
        let second = &list.second[..];
        // Pair ranges of the sphere chunks (whole rows), as disjoint slices of the history.
        let parts = super::body::split_by_bounds(&mut list.history[..], &list.chunk_pair_bounds);
        let incoming_slot = &list.incoming_slot[..];
        let outputs = DisjointWriter::new(&mut self.pair_output[..]);
        let SphereState {
            position,
            velocity,
            omega,
            force,
            torque,
            radius,
            material,
            ..
        } = &mut self.state;
        let (position, velocity, omega, radius, material) =
            (&*position, &*velocity, &*omega, &*radius, &*material);
        let (contacts, max_overlap) = force
            .par_chunks_mut(CHUNK)
            .zip(torque.par_chunks_mut(CHUNK))
            .zip(parts.into_par_iter())
            .enumerate()
            .map(|(c, ((force, torque), hist))| {
                let mut contacts = 0usize;
                let mut worst = OverlapRecord::default();
                let base = row_start[c * CHUNK] as usize;
                for o in 0..force.len() {
                    let i = c * CHUNK + o;
                    let (pi, ri, vi, wi, mi) =
                        (position[i], radius[i], velocity[i], omega[i], material[i]);
                    let mut fi = ZERO;
                    let mut ti = ZERO;
                    for k in row_start[i] as usize..row_start[i + 1] as usize {
                        let local = k - base;
                        let j = second[k] as usize;
                        let d = per.min_image(sub(pi, position[j]));
                        let r2 = norm2(d);
                        let rj = radius[j];
                        let rsum = ri + rj;
                        if r2 >= rsum * rsum {
                            // SAFETY: each pair writes its own slot once (a permutation).
                            unsafe {
                                outputs.write(incoming_slot[k] as usize, PairOutput::default())
                            };
                            hist[local] = T::History::default();
                            continue;
                        }
                        let r = r2.sqrt();
                        let overlap = rsum - r;
                        let half = 0.5 * overlap;
                        let kin = ContactKinematics {
                            normal: scale(d, 1.0 / r),
                            overlap,
                            effective_radius: ri * rj / rsum,
                            arm_i: ri - half,
                            arm_j: rj - half,
                            relative_velocity: sub(vi, velocity[j]),
                            omega_i: wi,
                            omega_j: omega[j],
                        };
                        let cf = contact_force::<T>(
                            &kin,
                            table.get(mi, material[j]),
                            &mut hist[local],
                            dt,
                        );
                        fi = add(fi, cf.force_on_i);
                        if T::ACTIVE {
                            ti = sub(ti, scale(cf.normal_cross_tangential, ri - half));
                        }
                        let output = PairOutput {
                            force: cf.force_on_i,
                            torque: if T::ACTIVE {
                                scale(cf.normal_cross_tangential, -(rj - half))
                            } else {
                                ZERO
                            },
                        };
                        // SAFETY: each pair writes its own slot once (a permutation).
                        unsafe { outputs.write(incoming_slot[k] as usize, output) };
                        contacts += 1;
                        let fraction = overlap / ri.min(rj);
                        if fraction > worst.fraction {
                            worst = OverlapRecord {
                                fraction,
                                overlap,
                                sphere: i,
                                partner: Some(j),
                            };
                        }
                    }
                    force[o] = fi;
                    torque[o] = ti;
                }
                (contacts, worst)
            })
            .reduce(
                || (0, OverlapRecord::default()),
                |a, b| (a.0 + b.0, a.1.max(b.1)),
            );
        self.contacts = contacts;
        self.max_overlap = max_overlap;
    }

    /// Pass 2: per sphere, add the forces of the pairs where it is second (in list order) to its
    /// row sum, add the plane walls, then kick the velocity by `h` (s) and sum the kinetic
    /// energy of the chunk. `h = 0` only evaluates.
    fn sphere_pass(&mut self, h: f64) {
        let dt = self.settings.dt;
        let time = self.time();
        let g = self.settings.gravity;
        let planes = &self.settings.planes[..];
        let np = planes.len();
        let table = &self.settings.pairs;
        let member_start = self.member_start;
        let pair_output = &self.pair_output[..];
        let list = &self.list;
        let SphereState {
            position,
            velocity,
            omega,
            force,
            torque,
            radius,
            mass,
            inv_mass,
            inv_inertia,
            material,
            kinematic,
            ..
        } = &mut self.state;
        let (position, radius, mass, inv_mass, inv_inertia, material, kinematic) = (
            &*position,
            &*radius,
            &*mass,
            &*inv_mass,
            &*inv_inertia,
            &*material,
            &*kinematic,
        );

        // One chunk of spheres; `plane_history` holds their plane springs (empty without friction).
        let chunk = |c: usize,
                     force: &mut [Vec3],
                     torque: &mut [Vec3],
                     velocity: &mut [Vec3],
                     omega: &mut [Vec3],
                     plane_history: &mut [T::History],
                     plane_force: &mut [Vec3]|
         -> (f64, usize, OverlapRecord) {
            let mut energy = 0.0;
            let mut contacts = 0;
            let mut worst = OverlapRecord::default();
            for o in 0..force.len() {
                let i = c * CHUNK + o;
                let ri = radius[i];
                // The row sums of pass 1, minus the pairs where this sphere is second.
                let mut f = force[o];
                let mut t = torque[o];
                let slots = list.incoming_start[i] as usize..list.incoming_start[i + 1] as usize;
                for p in &pair_output[slots] {
                    f = sub(f, p.force);
                    if T::ACTIVE {
                        t = add(t, p.torque);
                    }
                }
                if np > 0 && !kinematic[i] {
                    let hist = &mut plane_history[o * np..(o + 1) * np];
                    let wall = &mut plane_force[o * np..(o + 1) * np];
                    for (p, plane) in planes.iter().enumerate() {
                        let overlap = ri - plane.distance(position[i], time);
                        if overlap <= 0.0 {
                            // Most spheres touch no wall: only write what has to change.
                            if wall[p] != ZERO || hist[p] != T::History::default() {
                                hist[p] = T::History::default();
                                wall[p] = ZERO;
                            }
                            continue;
                        }
                        let kin = ContactKinematics {
                            normal: plane.normal,
                            overlap,
                            effective_radius: ri,
                            arm_i: ri - 0.5 * overlap,
                            arm_j: 0.0,
                            relative_velocity: sub(velocity[o], plane.velocity),
                            omega_i: omega[o],
                            omega_j: ZERO,
                        };
                        let coef = table.get(material[i], plane.material);
                        let cf = contact_force::<T>(&kin, coef, &mut hist[p], dt);
                        wall[p] = cf.force_on_i;
                        f = add(f, cf.force_on_i);
                        if T::ACTIVE {
                            t = sub(t, scale(cf.normal_cross_tangential, ri - 0.5 * overlap));
                        }
                        contacts += 1;
                        if overlap / ri > worst.fraction {
                            worst = OverlapRecord {
                                fraction: overlap / ri,
                                overlap,
                                sphere: i,
                                partner: None,
                            };
                        }
                    }
                }
                force[o] = f;
                torque[o] = t;
                if !kinematic[i] && i < member_start {
                    velocity[o] = add(velocity[o], scale(add(scale(f, inv_mass[i]), g), h));
                    if T::ACTIVE {
                        omega[o] = add(omega[o], scale(t, h * inv_inertia[i]));
                    }
                    energy += 0.5 * mass[i] * norm2(velocity[o])
                        + 0.2 * mass[i] * ri * ri * norm2(omega[o]);
                }
            }
            (energy, contacts, worst)
        };

        let spheres = (
            force.par_chunks_mut(CHUNK),
            torque.par_chunks_mut(CHUNK),
            velocity.par_chunks_mut(CHUNK),
            omega.par_chunks_mut(CHUNK),
            self.kinetic_partials.par_iter_mut(),
        )
            .into_par_iter()
            .enumerate();
        let reduce =
            |a: (usize, OverlapRecord), b: (usize, OverlapRecord)| (a.0 + b.0, a.1.max(b.1));
        let (plane_contacts, plane_worst) = if np > 0 {
            spheres
                .zip(self.plane_history.par_chunks_mut(CHUNK * np))
                .zip(self.plane_force.par_chunks_mut(CHUNK * np))
                .map(|(((c, (f, t, v, w, e)), hist), wall)| {
                    let (energy, k, worst) = chunk(c, f, t, v, w, hist, wall);
                    *e = energy;
                    (k, worst)
                })
                .reduce(|| (0, OverlapRecord::default()), reduce)
        } else {
            spheres
                .map(|(c, (f, t, v, w, e))| {
                    let (energy, k, worst) = chunk(c, f, t, v, w, &mut [], &mut []);
                    *e = energy;
                    (k, worst)
                })
                .reduce(|| (0, OverlapRecord::default()), reduce)
        };
        self.contacts += plane_contacts;
        self.max_overlap = self.max_overlap.max(plane_worst);
        // Fixed chunk order: the same sum for any thread count.
        self.kinetic_energy = self.kinetic_partials.iter().sum();
    }

    /// First half kick and drift, fused: v += h (F/m + g), ω += h τ/I, x += dt v; returns the
    /// squared largest displacement since the last neighbour-list build, m².
    fn kick_drift(&mut self) -> f64 {
        let dt = self.settings.dt;
        let h = 0.5 * dt;
        let g = self.settings.gravity;
        let member_start = self.member_start;
        let st = &mut self.state;
        (
            st.position.par_chunks_mut(CHUNK),
            st.velocity.par_chunks_mut(CHUNK),
            st.omega.par_chunks_mut(CHUNK),
            st.force.par_chunks(CHUNK),
            st.torque.par_chunks(CHUNK),
            st.inv_mass.par_chunks(CHUNK),
            st.inv_inertia.par_chunks(CHUNK),
            st.kinematic.par_chunks(CHUNK),
            self.list.position_at_build.par_chunks(CHUNK),
        )
            .into_par_iter()
            .enumerate()
            .map(|(c, (x, v, w, f, t, im, ii, kin, x0))| {
                let mut worst: f64 = 0.0;
                // Subspheres of bodies move with their bodies (see `step`).
                let len = x.len().min(member_start.saturating_sub(c * CHUNK));
                for k in 0..len {
                    if !kin[k] {
                        v[k] = add(v[k], scale(add(scale(f[k], im[k]), g), h));
                        if T::ACTIVE {
                            w[k] = add(w[k], scale(t[k], h * ii[k]));
                        }
                    }
                    x[k] = add(x[k], scale(v[k], dt));
                    worst = worst.max(norm2(sub(x[k], x0[k])));
                }
                worst
            })
            .reduce(|| 0.0, f64::max)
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
        if self.max_overlap.fraction > g.max_overlap_fraction
            || !self.max_overlap.fraction.is_finite()
        {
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
        if step.is_multiple_of(g.check_interval as u64) {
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
        let mut displacement2 = self.kick_drift();
        if !self.bodies.is_empty() {
            let m = self.member_start;
            let st = &mut self.state;
            self.bodies.kick_drift_place(
                0.5 * dt,
                dt,
                self.settings.gravity,
                &mut st.position[m..],
                &mut st.velocity[m..],
                &mut st.omega[m..],
            );
            let moved = self.state.position[m..]
                .par_chunks(CHUNK)
                .zip(self.list.position_at_build[m..].par_chunks(CHUNK))
                .map(|(x, x0)| {
                    x.iter()
                        .zip(x0)
                        .map(|(a, b)| norm2(sub(*a, *b)))
                        .fold(0.0, f64::max)
                })
                .reduce(|| 0.0, f64::max);
            displacement2 = displacement2.max(moved);
        }
        self.steps += 1;
        let half_skin = 0.5 * self.settings.skin;
        if displacement2 > half_skin * half_skin {
            self.rebuild();
        }
        self.pair_pass();
        self.sphere_pass(0.5 * dt);
        self.body_pass(0.5 * dt);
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
        if self.bodies.is_empty() {
            out.push("rigid bodies: none (no quaternion update)".to_string());
        } else {
            out.push(format!(
                "rigid bodies: {} multisphere bodies of {} subspheres (quaternions, DLM splitting)",
                self.bodies.len(),
                self.state.len() - self.member_start
            ));
        }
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

    fn memory_bytes(&self) -> usize {
        fn bytes<T>(v: &[T]) -> usize {
            std::mem::size_of_val(v)
        }
        let s = &self.state;
        let l = &self.list;
        bytes(&s.position)
            + bytes(&s.velocity)
            + bytes(&s.omega)
            + bytes(&s.force)
            + bytes(&s.torque)
            + bytes(&s.radius)
            + bytes(&s.mass)
            + bytes(&s.inv_mass)
            + bytes(&s.inv_inertia)
            + bytes(&s.material)
            + bytes(&s.body)
            + bytes(&s.kinematic)
            + bytes(&l.row_start)
            + bytes(&l.first)
            + bytes(&l.second)
            + bytes(&l.incoming_start)
            + bytes(&l.incoming_slot)
            + bytes(&l.position_at_build)
            + bytes(&self.pair_output)
            + bytes(&self.plane_force)
            + self.history_bytes()
    }

    fn contacts(&self) -> Vec<ContactView> {
        let st = &self.state;
        let per = self.settings.periodicity;
        let mut out = Vec::with_capacity(self.contacts);
        for k in 0..self.list.len() {
            let (i, j) = (self.list.first[k] as usize, self.list.second[k] as usize);
            let branch = per.min_image(sub(st.position[i], st.position[j]));
            let r = norm2(branch).sqrt();
            let overlap = st.radius[i] + st.radius[j] - r;
            if overlap <= 0.0 {
                continue;
            }
            out.push(ContactView {
                sphere: i,
                partner: Some(j),
                force: self.pair_output[self.list.incoming_slot[k] as usize].force,
                branch,
                point: sub(
                    st.position[i],
                    scale(branch, (st.radius[i] - 0.5 * overlap) / r),
                ),
            });
        }
        let time = self.time();
        for i in 0..st.len() {
            if st.kinematic[i] {
                continue;
            }
            for (pi, plane) in self.settings.planes.iter().enumerate() {
                let dist = plane.distance(st.position[i], time);
                let overlap = st.radius[i] - dist;
                if overlap <= 0.0 {
                    continue;
                }
                let branch = scale(plane.normal, dist);
                out.push(ContactView {
                    sphere: i,
                    partner: None,
                    force: self.plane_force[i * self.settings.planes.len() + pi],
                    branch,
                    point: sub(st.position[i], branch),
                });
            }
        }
        out
    }

    fn bodies(&self) -> &BodySet {
        &self.bodies
    }

    fn snapshot(&self) -> EngineSnapshot {
        let st = &self.state;
        let b = &self.bodies;
        EngineSnapshot {
            format: SNAPSHOT_FORMAT,
            steps: self.steps,
            start_time: self.start_time,
            dt: self.settings.dt,
            position: st.position.clone(),
            velocity: st.velocity.clone(),
            omega: st.omega.clone(),
            force: st.force.clone(),
            torque: st.torque.clone(),
            body_position: b.position.clone(),
            body_velocity: b.velocity.clone(),
            body_orientation: b.orientation.clone(),
            body_angular_momentum: b.angular_momentum.clone(),
            body_force: b.force.clone(),
            body_torque: b.torque.clone(),
            pair_first: self.list.first.clone(),
            pair_second: self.list.second.clone(),
            pair_spring: if T::ACTIVE {
                self.list.history.iter().map(T::stored_force).collect()
            } else {
                Vec::new()
            },
            position_at_build: self.list.position_at_build.clone(),
            list_builds: self.list.builds,
            plane_spring: if T::ACTIVE {
                self.plane_history.iter().map(T::stored_force).collect()
            } else {
                Vec::new()
            },
            kinetic_energy: [self.kinetic_energy, self.kinetic_energy_at_check],
        }
    }

    fn restore(&mut self, s: &EngineSnapshot) -> Result<(), String> {
        let n = self.state.len();
        let nb = self.bodies.len();
        let pairs = s.pair_first.len();
        let checks = [
            ("format", s.format as usize, SNAPSHOT_FORMAT as usize),
            ("spheres", s.position.len(), n),
            ("sphere velocities", s.velocity.len(), n),
            ("sphere spins", s.omega.len(), n),
            ("sphere forces", s.force.len(), n),
            ("sphere torques", s.torque.len(), n),
            ("build positions", s.position_at_build.len(), n),
            ("bodies", s.body_position.len(), nb),
            ("body velocities", s.body_velocity.len(), nb),
            ("body orientations", s.body_orientation.len(), nb),
            ("body angular momenta", s.body_angular_momentum.len(), nb),
            ("body forces", s.body_force.len(), nb),
            ("body torques", s.body_torque.len(), nb),
            ("pair partners", s.pair_second.len(), pairs),
            (
                "pair springs",
                s.pair_spring.len(),
                if T::ACTIVE { pairs } else { 0 },
            ),
            (
                "plane springs",
                s.plane_spring.len(),
                if T::ACTIVE {
                    self.plane_history.len()
                } else {
                    0
                },
            ),
        ];
        for (what, got, want) in checks {
            if got != want {
                return Err(format!(
                    "snapshot has {got} {what}, this scene needs {want}"
                ));
            }
        }
        if s.dt != self.settings.dt {
            return Err(format!(
                "snapshot dt = {} s, this scene runs with dt = {} s",
                s.dt, self.settings.dt
            ));
        }
        let mut previous = (0u32, 0u32);
        for (k, (&i, &j)) in s.pair_first.iter().zip(&s.pair_second).enumerate() {
            if i as usize >= n || j as usize >= n || j <= i || (k > 0 && (i, j) <= previous) {
                return Err(format!(
                    "snapshot pair {k} ({i}, {j}) is not a valid row-ordered pair"
                ));
            }
            previous = (i, j);
        }
        let finite = |v: &[Vec3]| v.iter().all(|x| is_finite(*x));
        if !(finite(&s.position)
            && finite(&s.velocity)
            && finite(&s.omega)
            && finite(&s.body_position))
        {
            return Err("snapshot holds non-finite positions or velocities".into());
        }
        let st = &mut self.state;
        st.position.clone_from(&s.position);
        st.velocity.clone_from(&s.velocity);
        st.omega.clone_from(&s.omega);
        st.force.clone_from(&s.force);
        st.torque.clone_from(&s.torque);
        let b = &mut self.bodies;
        b.position.clone_from(&s.body_position);
        b.velocity.clone_from(&s.body_velocity);
        b.orientation.clone_from(&s.body_orientation);
        b.angular_momentum.clone_from(&s.body_angular_momentum);
        b.force.clone_from(&s.body_force);
        b.torque.clone_from(&s.body_torque);
        let history: Vec<T::History> = if T::ACTIVE {
            s.pair_spring
                .iter()
                .map(|f| T::history_from_force(*f))
                .collect()
        } else {
            vec![T::History::default(); pairs]
        };
        self.list.restore(
            n,
            s.pair_first.clone(),
            s.pair_second.clone(),
            history,
            s.position_at_build.clone(),
            s.list_builds,
        );
        self.pair_output = vec![PairOutput::default(); pairs];
        if T::ACTIVE {
            for (h, f) in self.plane_history.iter_mut().zip(&s.plane_spring) {
                *h = T::history_from_force(*f);
            }
        }
        self.steps = s.steps;
        self.start_time = s.start_time;
        self.kinetic_energy = s.kinetic_energy[0];
        self.kinetic_energy_at_check = s.kinetic_energy[1];
        Ok(())
    }

    fn member_start(&self) -> usize {
        self.member_start
    }

    fn set_group_velocity(&mut self, group: usize, velocity: Vec3) -> Result<(), String> {
        let range = self
            .settings
            .kinematic_groups
            .get(group)
            .cloned()
            .ok_or_else(|| {
                format!(
                    "kinematic group {group} does not exist ({} groups)",
                    self.settings.kinematic_groups.len()
                )
            })?;
        if !is_finite(velocity) {
            return Err(format!("velocity {velocity:?} is not finite"));
        }
        for v in &mut self.state.velocity[range] {
            *v = velocity;
        }
        Ok(())
    }

    fn tangential_spring(&self, i: usize, j: usize) -> Option<Vec3> {
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        let (lo, hi) = (
            self.list.row_start[i] as usize,
            self.list.row_start[i + 1] as usize,
        );
        let k = self.list.second[lo..hi].binary_search(&(j as u32)).ok()?;
        Some(T::stored_force(&self.list.history[lo + k]))
    }
}
