//! The passes of one step: the pair pass (forces per listed pair), the sphere pass (gather, plane
//! walls, kick), the body pass (sum onto rigid bodies, kick) and the fused kick–drift.

use super::energy::contact_elastic_energy;
use super::{BalancePartial, ContactTally, Engine, PairOutput};
use crate::math::{LANES, Lanes, Real, Vec3, ZERO, add, dot, lane, lanes_of, norm2, scale, sub};
use crate::physics::boundary::PlaneWall;
use crate::physics::contact::{
    ContactForce, ContactKinematics, TangentialLaw, contact_force, contact_force_on,
};
use crate::physics::material::{PairCoefficients, PairTable};
use crate::physics::neighbour::CHUNK;
use crate::physics::parallel::{DisjointPieces, DisjointWriter};
use crate::physics::state::SphereState;
use rayon::prelude::*;

impl<T: TangentialLaw> Engine<T> {
    /// Bodies after the sphere pass: sum their subsphere forces, kick by `h` (s), add their
    /// kinetic energy.
    pub(super) fn body_pass(&mut self, h: f64) {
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
        if self.balance_due() {
            let g = self.settings.gravity;
            let b = &self.bodies;
            self.gravitational_energy -= (0..b.len())
                .map(|k| b.mass[k] * dot(g, b.position[k]))
                .sum::<f64>();
        }
    }

    /// Pass 1 of the force evaluation: every listed pair once, row by row in parallel over fixed
    /// chunks of spheres. The first sphere of each pair sums its row's forces directly into
    /// `force`/`torque`; what the second sphere needs is left in `pair_output` for pass 2.
    /// Touching pairs are evaluated [`LANES`] at a time ([`PairBatch`]), in list order, so every
    /// sum is added in the order of the list.
    pub(super) fn pair_pass(&mut self) {
        let balance = self.balance_due();
        let per = self.settings.periodicity;
        let list = &mut self.list;
        let row_start = &list.row_start[..];
        let second = &list.second[..];
        // Pair ranges of the sphere chunks (whole rows), as disjoint pieces of the history.
        let history = DisjointPieces::new(&mut list.history[..], &list.chunk_pair_bounds);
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
        let spheres = BatchInputs {
            velocity,
            omega,
            radius,
            material,
            table: &self.settings.pairs,
            incoming_slot: &list.incoming_slot[..],
            outputs: DisjointWriter::new(&mut self.pair_output[..]),
            touching: DisjointWriter::new(&mut self.pair_touching[..]),
            dt: self.settings.dt,
            balance,
        };
        let tally = force
            .par_chunks_mut(CHUNK)
            .zip(torque.par_chunks_mut(CHUNK))
            .zip(self.balance_partials.par_iter_mut())
            .enumerate()
            .map(|(c, ((force, torque), partial))| {
                let mut rows = ChunkRows {
                    first: c * CHUNK,
                    pair_base: row_start[c * CHUNK] as usize,
                    force,
                    torque,
                    // SAFETY: chunk c takes its own piece once.
                    history: unsafe { history.piece(c) },
                    tally: ContactTally::default(),
                    elastic: 0.0,
                };
                rows.force.fill(ZERO);
                rows.torque.fill(ZERO);
                let mut batch = PairBatch::default();
                for o in 0..rows.force.len() {
                    let i = rows.first + o;
                    let (pi, ri) = (position[i], radius[i]);
                    for k in row_start[i] as usize..row_start[i + 1] as usize {
                        let j = second[k] as usize;
                        let d = per.min_image(sub(pi, position[j]));
                        let r2 = norm2(d);
                        let rsum = ri + radius[j];
                        if r2 >= rsum * rsum {
                            // SAFETY: each pair writes its own slot once (a permutation).
                            unsafe { spheres.touching.write(spheres.incoming_slot[k] as usize, 0) };
                            // Most pairs apart stayed apart: read, and write only to end a contact.
                            let h = &mut rows.history[k - rows.pair_base];
                            if *h != T::History::default() {
                                *h = T::History::default();
                            }
                            continue;
                        }
                        if batch.push(k, i, j, d, r2) {
                            spheres.evaluate::<T>(&mut batch, &mut rows);
                        }
                    }
                }
                if batch.len > 0 {
                    spheres.evaluate::<T>(&mut batch, &mut rows);
                }
                partial.pair_elastic = rows.elastic;
                rows.tally
            })
            .reduce(ContactTally::default, ContactTally::merge);
        self.tally = tally;
    }

    /// Pass 2: per sphere, add the forces of the pairs where it is second (in list order) to its
    /// row sum, add the plane walls, then kick the velocity by `h` (s) and sum the kinetic
    /// energy of the chunk. `h = 0` only evaluates.
    pub(super) fn sphere_pass(&mut self, h: f64) {
        let dt = self.settings.dt;
        let balance = self.balance_due();
        let time = self.time();
        let g = self.settings.gravity;
        let planes = &self.settings.planes[..];
        let np = planes.len();
        self.plane_offset.resize(np, 0.0);
        for (offset, plane) in self.plane_offset.iter_mut().zip(planes) {
            *offset = plane.offset(time);
        }
        let plane_offset = &self.plane_offset[..];
        let table = &self.settings.pairs;
        let member_start = self.member_start;
        let pair_output = &self.pair_output[..];
        let pair_touching = &self.pair_touching[..];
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

        // One chunk of spheres with their plane contacts and their part of the balance.
        let chunk = |c: usize,
                     spheres: ChunkSpheres,
                     chunk_planes: ChunkPlanes<T::History>,
                     partial: &mut BalancePartial|
         -> (f64, ContactTally) {
            let ChunkSpheres {
                force,
                torque,
                velocity,
                omega,
            } = spheres;
            let ChunkPlanes {
                history: plane_history,
                force: plane_force,
                touching: plane_touching,
            } = chunk_planes;
            let mut energy = 0.0;
            let mut potential = 0.0;
            let mut wall_work = 0.0;
            let mut tally = ContactTally::default();
            for o in 0..force.len() {
                let i = c * CHUNK + o;
                let ri = radius[i];
                // The row sums of pass 1, minus the pairs where this sphere is second.
                let mut f = force[o];
                let mut t = torque[o];
                let slots = list.incoming_start[i] as usize..list.incoming_start[i + 1] as usize;
                for (p, &touched) in pair_output[slots.clone()].iter().zip(&pair_touching[slots]) {
                    // A pair apart adds +0 (its entry is stale), as its zero output did; by
                    // masking bits, not by a branch, whose outcome is a coin toss here.
                    let keep = (touched as u64).wrapping_neg();
                    f = sub(f, masked(p.force, keep));
                    if T::ACTIVE {
                        t = add(t, masked(p.torque, keep));
                    }
                }
                if np > 0 && !kinematic[i] {
                    let hist = &mut plane_history[o * np..(o + 1) * np];
                    let wall = &mut plane_force[o * np..(o + 1) * np];
                    let touched = plane_touching[o];
                    let mut touching = 0u64;
                    for (p, plane) in planes.iter().enumerate() {
                        let overlap = ri - (dot(position[i], plane.normal) - plane_offset[p]);
                        if overlap <= 0.0 {
                            // Most spheres touch no wall: only clear a contact that just ended
                            // (planes beyond the mask's 64 are checked by their entries).
                            let was = if p < 64 {
                                touched & (1 << p) != 0
                            } else {
                                wall[p] != ZERO || hist[p] != T::History::default()
                            };
                            if was {
                                hist[p] = T::History::default();
                                wall[p] = ZERO;
                            }
                            continue;
                        }
                        if p < 64 {
                            touching |= 1 << p;
                        }
                        let coef = table.get(material[i], plane.material);
                        let kin = plane_kinematics(plane, ri, overlap, velocity[o], omega[o]);
                        let cf = plane_contact::<T>(&kin, coef, &mut hist[p], dt);
                        if balance {
                            potential += contact_elastic_energy::<T>(coef, ri, overlap, &hist[p]);
                        }
                        // A moving plane's work on the sphere this step.
                        wall_work += dot(cf.force_on_i, plane.velocity) * dt;
                        wall[p] = cf.force_on_i;
                        f = add(f, cf.force_on_i);
                        if T::ACTIVE {
                            t = sub(t, scale(cf.normal_cross_tangential, ri - 0.5 * overlap));
                        }
                        tally.count(
                            overlap / ri,
                            overlap,
                            i,
                            None,
                            dot(sub(velocity[o], plane.velocity), plane.normal),
                        );
                    }
                    plane_touching[o] = touching;
                }
                force[o] = f;
                torque[o] = t;
                if kinematic[i] {
                    // A wall sphere at its prescribed velocity: the grains push it with f, so it
                    // does −f·v of work on them (h = 0 only evaluates: no step, no work).
                    if h > 0.0 {
                        wall_work -= dot(f, velocity[o]) * dt;
                    }
                } else if i < member_start {
                    velocity[o] = add(velocity[o], scale(add(scale(f, inv_mass[i]), g), h));
                    if T::ACTIVE {
                        omega[o] = add(omega[o], scale(t, h * inv_inertia[i]));
                    }
                    energy += 0.5 * mass[i] * norm2(velocity[o])
                        + 0.2 * mass[i] * ri * ri * norm2(omega[o]);
                    if balance {
                        potential -= mass[i] * dot(g, position[i]);
                    }
                }
            }
            partial.potential = potential;
            partial.wall_work = if h > 0.0 { wall_work } else { 0.0 };
            (energy, tally)
        };

        let spheres = (
            force.par_chunks_mut(CHUNK),
            torque.par_chunks_mut(CHUNK),
            velocity.par_chunks_mut(CHUNK),
            omega.par_chunks_mut(CHUNK),
            self.kinetic_partials.par_iter_mut(),
            self.balance_partials.par_iter_mut(),
        )
            .into_par_iter()
            .enumerate();
        let planes_tally = if np > 0 {
            spheres
                .zip(self.plane_history.par_chunks_mut(CHUNK * np))
                .zip(self.plane_force.par_chunks_mut(CHUNK * np))
                .zip(self.plane_touching.par_chunks_mut(CHUNK))
                .map(
                    |((((c, (force, torque, velocity, omega, e, b)), history), wall), touching)| {
                        let spheres = ChunkSpheres {
                            force,
                            torque,
                            velocity,
                            omega,
                        };
                        let planes = ChunkPlanes {
                            history,
                            force: wall,
                            touching,
                        };
                        let (energy, tally) = chunk(c, spheres, planes, b);
                        *e = energy;
                        tally
                    },
                )
                .reduce(ContactTally::default, ContactTally::merge)
        } else {
            spheres
                .map(|(c, (force, torque, velocity, omega, e, b))| {
                    let spheres = ChunkSpheres {
                        force,
                        torque,
                        velocity,
                        omega,
                    };
                    let (energy, tally) = chunk(c, spheres, ChunkPlanes::none(), b);
                    *e = energy;
                    tally
                })
                .reduce(ContactTally::default, ContactTally::merge)
        };
        self.tally = self.tally.merge(planes_tally);
        self.peak_normal_speed = self.peak_normal_speed.max(self.tally.normal_speed);
        // Fixed chunk order: the same sums for any thread count.
        self.kinetic_energy = self.kinetic_partials.iter().sum();
        self.balance
            .add_wall_work(self.balance_partials.iter().map(|p| p.wall_work).sum());
        if balance {
            let (elastic, potential) =
                self.balance_partials.iter().fold((0.0, 0.0), |(e, u), p| {
                    (e + p.pair_elastic, u + p.potential)
                });
            self.elastic_energy = elastic;
            self.gravitational_energy = potential;
        }
    }

    /// First half kick and drift, fused: v += h (F/m + g), ω += h τ/I, x += dt v; returns the
    /// squared largest displacement since the last neighbour-list build, m².
    pub(super) fn kick_drift(&mut self) -> f64 {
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
}

/// Touching pairs of one chunk waiting to be evaluated together, at most [`LANES`].
#[derive(Debug, Default)]
struct PairBatch {
    /// Pairs in the batch.
    len: usize,
    /// List index of each pair.
    pair: [usize; LANES],
    /// First and second sphere of each pair.
    first: [usize; LANES],
    second: [usize; LANES],
    /// Minimum-image separation r_i − r_j, per component, m.
    separation: [[f64; LANES]; 3],
    /// Its square, m².
    distance2: [f64; LANES],
}

impl PairBatch {
    /// Add a touching pair; true when the batch is full.
    #[inline(always)]
    fn push(&mut self, pair: usize, first: usize, second: usize, d: Vec3, r2: f64) -> bool {
        let l = self.len;
        self.pair[l] = pair;
        self.first[l] = first;
        self.second[l] = second;
        for a in 0..3 {
            self.separation[a][l] = d[a];
        }
        self.distance2[l] = r2;
        self.len += 1;
        self.len == LANES
    }
}

/// What the pair kernel reads of every sphere, and where it leaves the second spheres' parts.
struct BatchInputs<'a> {
    velocity: &'a [Vec3],
    omega: &'a [Vec3],
    radius: &'a [f64],
    material: &'a [u16],
    table: &'a PairTable,
    incoming_slot: &'a [u32],
    outputs: DisjointWriter<'a, PairOutput>,
    /// The touching flags of the incoming slots (see `Engine::pair_touching`).
    touching: DisjointWriter<'a, u8>,
    /// Time step, s.
    dt: f64,
    /// Whether this step sums the elastic energy (an energy-balance check).
    balance: bool,
}

/// One chunk's rows as the pair kernel fills them.
struct ChunkRows<'a, H> {
    /// Index of the chunk's first sphere.
    first: usize,
    /// List index of the chunk's first pair.
    pair_base: usize,
    /// Row sums of the force (N) and torque (N m) on the chunk's spheres.
    force: &'a mut [Vec3],
    torque: &'a mut [Vec3],
    /// The chunk's pairs' contact history.
    history: &'a mut [H],
    tally: ContactTally,
    /// Elastic energy of the chunk's touching pairs, J (check steps).
    elastic: f64,
}

impl BatchInputs<'_> {
    /// Evaluate the batch's pairs at once (lanes beyond its length repeat its first pair and are
    /// discarded), then add each pair's part to its row in list order and empty the batch.
    #[inline(always)]
    fn evaluate<T: TangentialLaw>(&self, b: &mut PairBatch, rows: &mut ChunkRows<T::History>) {
        let n = b.len;
        for l in n..LANES {
            b.pair[l] = b.pair[0];
            b.first[l] = b.first[0];
            b.second[l] = b.second[0];
            for a in 0..3 {
                b.separation[a][l] = b.separation[a][0];
            }
            b.distance2[l] = b.distance2[0];
        }
        b.len = 0;
        let (i, j) = (b.first, b.second);
        let vector = |v: &[Vec3], at: [usize; LANES]| lanes_of(at.map(|k| v[k]));
        let ri = Lanes(i.map(|k| self.radius[k]));
        let rj = Lanes(j.map(|k| self.radius[k]));
        let d = b.separation.map(Lanes);
        let rsum = ri + rj;
        let r = Lanes(b.distance2).sqrt();
        let overlap = rsum - r;
        let half = Lanes::splat(0.5) * overlap;
        let normal = scale(d, Lanes::splat(1.0) / r);
        let relative_velocity = sub(vector(self.velocity, i), vector(self.velocity, j));
        let (omega_i, omega_j) = if T::ACTIVE {
            (vector(self.omega, i), vector(self.omega, j))
        } else {
            ([Lanes::splat(0.0); 3], [Lanes::splat(0.0); 3])
        };
        let kin = ContactKinematics {
            normal,
            overlap,
            effective_radius: ri * rj / rsum,
            arm_i: ri - half,
            arm_j: rj - half,
            relative_velocity,
            omega_i,
            omega_j,
        };
        let coefs: [&PairCoefficients; LANES] =
            std::array::from_fn(|l| self.table.get(self.material[i[l]], self.material[j[l]]));
        let local = b.pair.map(|k| k - rows.pair_base);
        let mut elastic = if T::ACTIVE {
            lanes_of(local.map(|h| T::stored_force(&rows.history[h])))
        } else {
            [Lanes::splat(0.0); 3]
        };
        let cf = contact_force_on::<T, Lanes>(
            &kin,
            &PairCoefficients::gather(coefs),
            &mut elastic,
            self.dt,
        );
        let fraction = overlap / ri.min(rj);
        let normal_speed = dot(relative_velocity, normal);
        for l in 0..n {
            let o = i[l] - rows.first;
            let force = lane(cf.force_on_i, l);
            rows.force[o] = add(rows.force[o], force);
            let mut output = PairOutput {
                force,
                torque: ZERO,
            };
            if T::ACTIVE {
                let nxt = lane(cf.normal_cross_tangential, l);
                rows.torque[o] = sub(rows.torque[o], scale(nxt, kin.arm_i.0[l]));
                output.torque = scale(nxt, -kin.arm_j.0[l]);
                rows.history[local[l]] = T::history_from_force(lane(elastic, l));
            }
            if self.balance {
                rows.elastic += contact_elastic_energy::<T>(
                    coefs[l],
                    kin.effective_radius.0[l],
                    overlap.0[l],
                    &rows.history[local[l]],
                );
            }
            let slot = self.incoming_slot[b.pair[l]] as usize;
            // SAFETY: each pair writes its own slot once (a permutation).
            unsafe {
                self.outputs.write(slot, output);
                self.touching.write(slot, 1);
            }
            rows.tally.count(
                fraction.0[l],
                overlap.0[l],
                i[l],
                Some(j[l]),
                normal_speed.0[l],
            );
        }
    }
}

/// One chunk's slices of the sphere state the force pass updates: force (N), torque (N m),
/// velocity (m/s) and angular velocity (rad/s).
struct ChunkSpheres<'a> {
    force: &'a mut [Vec3],
    torque: &'a mut [Vec3],
    velocity: &'a mut [Vec3],
    omega: &'a mut [Vec3],
}

/// One chunk's plane contacts, plane by plane for each sphere: the springs `H` (empty without
/// friction), the forces on the walls (N) and a mask per sphere of the planes it touched.
struct ChunkPlanes<'a, H> {
    history: &'a mut [H],
    force: &'a mut [Vec3],
    touching: &'a mut [u64],
}

impl<H> ChunkPlanes<'_, H> {
    /// No planes.
    fn none() -> Self {
        Self {
            history: &mut [],
            force: &mut [],
            touching: &mut [],
        }
    }
}

/// The contact of a sphere of radius `ri` (m) with a plane it overlaps by `overlap` (m), at its
/// velocity (m/s) and spin (rad/s), as the force law takes it.
#[inline(always)]
fn plane_kinematics(
    plane: &PlaneWall,
    ri: f64,
    overlap: f64,
    velocity: Vec3,
    omega: Vec3,
) -> ContactKinematics {
    ContactKinematics {
        normal: plane.normal,
        overlap,
        effective_radius: ri,
        arm_i: ri - 0.5 * overlap,
        arm_j: 0.0,
        relative_velocity: sub(velocity, plane.velocity),
        omega_i: omega,
        omega_j: ZERO,
    }
}

/// The force of a sphere's contact `kin` with a plane ([`plane_kinematics`]). Kept out of line:
/// few spheres touch a wall, and inlined, its √R* was computed for every sphere.
#[inline(never)]
fn plane_contact<T: TangentialLaw>(
    kin: &ContactKinematics,
    coef: &PairCoefficients,
    history: &mut T::History,
    dt: f64,
) -> ContactForce {
    contact_force::<T>(kin, coef, history, dt)
}

/// `v` where `keep` is all ones, +0 where it is zero (bit masks, no branch).
#[inline(always)]
fn masked(v: Vec3, keep: u64) -> Vec3 {
    v.map(|x| f64::from_bits(x.to_bits() & keep))
}
