//! The time-step loop: velocity Verlet over the sphere state, forces from the half Verlet list
//! (computed per pair in parallel, then gathered per sphere in a fixed order, so 1 and N threads
//! give the same bits), plane walls, gravity, and the stability guard.
//!
//! `passes` holds the force and integration passes of a step, `guard` the stability guard (its
//! [`GuardTrip`] and the check), `order` the memory order (spheres renumbered in cell order,
//! invisible outside), `snapshot` the [`EngineSnapshot`] and the conversion to and from it.

mod energy;
mod guard;
mod order;
mod passes;
mod snapshot;

pub use order::RENUMBER_MIN_SPHERES;

use super::body::BodySet;
use super::contact::TangentialLaw;
use super::neighbour::{CHUNK, VerletList};
use super::simulation::{
    ContactView, EngineSettings, EngineSnapshot, GuardTrip, OverlapRecord, Simulation, StepStats,
};
use super::state::SphereState;
use crate::math::{Vec3, ZERO, is_finite, norm2, scale, sub};
use order::MemoryOrder;
use rayon::prelude::*;
use std::sync::OnceLock;

/// The state and bodies in scene order, made when asked for after a step in memory order.
#[derive(Debug)]
struct SceneView {
    state: SphereState,
    bodies: BodySet,
}

/// What the force pass of one pair leaves for its second sphere, in the incoming-ordered buffer.
#[derive(Debug, Clone, Copy, Default)]
struct PairOutput {
    /// Force on the first sphere, N (the second receives the opposite).
    force: Vec3,
    /// Torque on the second sphere about its centre, N m.
    torque: Vec3,
}

/// One sphere chunk's part of the energy balance, J.
#[derive(Debug, Clone, Copy, Default)]
struct BalancePartial {
    /// Elastic energy of the pairs in the chunk's rows (check steps).
    pair_elastic: f64,
    /// Gravitational energy of the chunk's grains and elastic energy of their plane contacts
    /// (check steps).
    potential: f64,
    /// Work done on the grains by the chunk's moving wall spheres and by moving planes on its
    /// spheres, this step.
    wall_work: f64,
}

/// The engine for tangential law `T`.
pub(crate) struct Engine<T: TangentialLaw> {
    state: SphereState,
    /// Rigid bodies; their subspheres are the spheres from `member_start` on.
    bodies: BodySet,
    member_start: usize,
    settings: EngineSettings,
    list: VerletList<T::History>,
    pair_output: Vec<PairOutput>,
    /// 1 where the pair of an incoming slot touched in the last pair pass, else 0 (its
    /// `pair_output` entry is then stale and read as zero): a pair that stays apart writes one
    /// byte, not 48.
    pair_touching: Vec<u8>,
    /// Springs of the sphere–plane contacts, `planes` per sphere (zero-sized without friction).
    plane_history: Vec<T::History>,
    /// Force on each sphere from each plane in the last evaluation, `planes` per sphere, N.
    plane_force: Vec<Vec3>,
    /// Which planes (bit p for the first 64) each sphere touched in the last evaluation, so the
    /// sphere pass reads a sphere's plane entries only to clear a contact that just ended.
    /// All bits set means "check them all" (after a restore).
    plane_touching: Vec<u64>,
    /// `n · q(t)` of each plane this step (see [`PlaneWall::offset`]), m.
    ///
    /// [`PlaneWall::offset`]: super::boundary::PlaneWall::offset
    plane_offset: Vec<f64>,
    kinetic_partials: Vec<f64>,
    /// Per-chunk kinetic energies of the bodies (fixed summation order).
    body_partials: Vec<f64>,
    /// Per sphere chunk, fixed summation order: the elastic energy of its rows' pairs (pair
    /// pass, check steps), and its gravitational plus plane-contact energy and the work the
    /// moving walls among its spheres did on the grains (sphere pass), J.
    balance_partials: Vec<BalancePartial>,
    /// The energy balance of the guard.
    balance: energy::EnergyBalance,
    /// Energies of the last check step (gravitational and elastic; the kinetic one is
    /// `kinetic_energy`), J.
    gravitational_energy: f64,
    elastic_energy: f64,
    /// Created / scale of the last balance (NaN: none yet).
    energy_created_fraction: f64,
    steps: u64,
    start_time: f64,
    kinetic_energy: f64,
    kinetic_energy_at_check: f64,
    /// Contacts of the last force evaluation.
    tally: ContactTally,
    /// Largest normal contact speed since the time step was last set, m/s.
    peak_normal_speed: f64,
    /// Where each scene sphere and body sits in the arrays above.
    order: MemoryOrder,
    /// `state` and `bodies` in scene order, when they are not (made on demand, reset each step).
    scene_view: OnceLock<SceneView>,
}

/// What a force pass counts over its contacts: how many, the largest overlap, and the largest
/// relative normal speed (approach or separation) of a touching pair.
#[derive(Debug, Clone, Copy, Default)]
struct ContactTally {
    contacts: usize,
    worst: OverlapRecord,
    /// m/s.
    normal_speed: f64,
}

impl ContactTally {
    /// Count one touching contact: overlap `fraction` of the smaller radius, `overlap` (m),
    /// its spheres, and the normal component of the relative velocity (m/s).
    #[inline(always)]
    fn count(
        &mut self,
        fraction: f64,
        overlap: f64,
        sphere: usize,
        partner: Option<usize>,
        normal_velocity: f64,
    ) {
        self.contacts += 1;
        if fraction > self.worst.fraction {
            self.worst = OverlapRecord {
                fraction,
                overlap,
                sphere,
                partner,
            };
        }
        self.normal_speed = self.normal_speed.max(normal_velocity.abs());
    }

    /// Both tallies in one (order-independent, so any split of the work gives the same result).
    fn merge(self, other: Self) -> Self {
        Self {
            contacts: self.contacts + other.contacts,
            worst: self.worst.max(other.worst),
            normal_speed: self.normal_speed.max(other.normal_speed),
        }
    }
}

impl<T: TangentialLaw> Engine<T> {
    /// The force on the first sphere of the pair in incoming slot `slot` in the last pair pass,
    /// N (zero when it did not touch).
    fn pair_force(&self, slot: usize) -> Vec3 {
        if self.pair_touching[slot] != 0 {
            self.pair_output[slot].force
        } else {
            ZERO
        }
    }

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
            pair_touching: Vec::new(),
            plane_history: vec![T::History::default(); n * planes],
            plane_force: vec![ZERO; n * planes],
            plane_touching: vec![0; if planes > 0 { n } else { 0 }],
            plane_offset: vec![0.0; planes],
            kinetic_partials: vec![0.0; n.div_ceil(CHUNK)],
            body_partials: Vec::new(),
            balance_partials: vec![BalancePartial::default(); n.div_ceil(CHUNK)],
            balance: Default::default(),
            gravitational_energy: 0.0,
            elastic_energy: 0.0,
            energy_created_fraction: f64::NAN,
            steps: 0,
            start_time,
            kinetic_energy: 0.0,
            kinetic_energy_at_check: 0.0,
            tally: ContactTally::default(),
            peak_normal_speed: 0.0,
            order: MemoryOrder::default(),
            scene_view: OnceLock::new(),
        };
        engine.rebuild();
        engine.pair_pass();
        engine.sphere_pass(0.0);
        engine.body_pass(0.0);
        engine.kinetic_energy_at_check = engine.kinetic_energy;
        // The energies at the start are the balance's first record (it cannot trip on it).
        let _ = engine.check_energy_balance(0, start_time);
        engine
    }

    /// Whether this step's passes take the energies of the balance: a check step of a guard
    /// with the balance on, in a scene whose gravity has no part along a periodic axis (there
    /// the gravitational energy has no level to measure from).
    fn balance_due(&self) -> bool {
        let s = &self.settings;
        s.guard.energy_creation > 0.0
            && self.steps.is_multiple_of(s.guard.check_interval as u64)
            && (0..3).all(|a| !s.periodicity.periodic[a] || s.gravity[a] == 0.0)
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.start_time + self.steps as f64 * self.settings.dt
    }

    /// Wrap into the box (spheres one by one, bodies by their centre so they stay whole), put
    /// them in cell order and rebuild the neighbour list.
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
        let renumbered = self.renumber();
        self.list.rebuild(&self.state, &per, renumbered.as_deref());
        self.pair_output
            .resize(self.list.len(), PairOutput::default());
        self.pair_touching.resize(self.list.len(), 0);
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
}

impl<T: TangentialLaw> Simulation for Engine<T> {
    fn step(&mut self) -> Result<(), GuardTrip> {
        self.scene_view.take();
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
        self.scene_view().0
    }

    fn sphere_count(&self) -> usize {
        self.state.len()
    }

    fn mobile_count(&self) -> usize {
        self.state.mobile_count()
    }

    fn body_count(&self) -> usize {
        self.bodies.len()
    }

    fn stats(&self) -> StepStats {
        StepStats {
            steps: self.steps,
            time: self.time(),
            kinetic_energy: self.kinetic_energy,
            energy_created_fraction: self.energy_created_fraction,
            contacts: self.tally.contacts,
            max_overlap: OverlapRecord {
                sphere: self.order.sphere(self.tally.worst.sphere),
                partner: self.tally.worst.partner.map(|j| self.order.sphere(j)),
                ..self.tally.worst
            },
            max_normal_speed: self.tally.normal_speed,
            peak_normal_speed: self.peak_normal_speed,
            neighbour_builds: self.list.builds,
            listed_pairs: self.list.len(),
        }
    }

    fn dt(&self) -> f64 {
        self.settings.dt
    }

    fn set_dt(&mut self, dt: f64) -> Result<(), String> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!("dt = {dt} s: allowed a finite step > 0 s"));
        }
        let time = self.time();
        self.settings.dt = dt;
        // Keep time = start_time + steps dt continuous across the change.
        self.start_time = time - self.steps as f64 * dt;
        self.peak_normal_speed = 0.0;
        Ok(())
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
        let balance = if s.guard.energy_creation == 0.0 {
            "no energy balance (guard.energy_creation = 0)".to_string()
        } else if (0..3).any(|a| s.periodicity.periodic[a] && s.gravity[a] != 0.0) {
            "no energy balance (gravity along a periodic axis)".to_string()
        } else {
            format!(
                "energy created beyond the walls' work > {} of the energy in motion and in the contacts",
                s.guard.energy_creation
            )
        };
        out.push(format!(
            "stability guard: overlap > {} R, kinetic energy jump > {}x and {balance} every {} steps, non-finite values",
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
            + bytes(&self.pair_touching)
            + bytes(&self.plane_force)
            + bytes(&self.plane_touching)
            + self.history_bytes()
            + self.order.bytes()
    }

    fn contacts(&self) -> Vec<ContactView> {
        let st = &self.state;
        let per = self.settings.periodicity;
        let mut out = Vec::with_capacity(self.tally.contacts);
        for k in 0..self.list.len() {
            let (i, j) = (self.list.first[k] as usize, self.list.second[k] as usize);
            let branch = per.min_image(sub(st.position[i], st.position[j]));
            let r = norm2(branch).sqrt();
            let overlap = st.radius[i] + st.radius[j] - r;
            if overlap <= 0.0 {
                continue;
            }
            out.push(ContactView {
                sphere: self.order.sphere(i),
                partner: Some(self.order.sphere(j)),
                force: self.pair_force(self.list.incoming_slot[k] as usize),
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
                    sphere: self.order.sphere(i),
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
        self.scene_view().1
    }

    fn snapshot(&self) -> EngineSnapshot {
        self.take_snapshot()
    }

    fn restore(&mut self, snapshot: &EngineSnapshot) -> Result<(), String> {
        self.scene_view.take();
        self.restore_snapshot(snapshot)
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
        self.scene_view.take();
        for id in range {
            let slot = self.order.slot(id);
            self.state.velocity[slot] = velocity;
        }
        Ok(())
    }
}
