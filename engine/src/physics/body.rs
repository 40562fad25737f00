//! Rigid multisphere bodies: the centre-of-mass state, the orientation as a unit quaternion and
//! the body-frame angular momentum of each body, and the placement of its subspheres.
//!
//! Rotation is integrated with the symplectic, time-reversible splitting of Dullweber, Leimkuhler
//! & McLachlan (J. Chem. Phys. 107, 5840, 1997): a half kick of the body-frame angular momentum by
//! the torque, then the free rotor as the exact rotations R_x(dt/2) R_y(dt/2) R_z(dt) R_y(dt/2)
//! R_x(dt/2) about the principal axes, then the second half kick. It keeps |π| exactly in free
//! flight and the energy without drift; translation is velocity Verlet as for spheres.

use crate::math::{Vec3, add, cross, scale, sub};
use crate::physics::parallel::DisjointPieces;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// Bodies per parallel work item (fixed, independent of the thread count).
pub(crate) const BODY_CHUNK: usize = 16;

/// State of all rigid bodies (structure of arrays, one entry per body).
#[derive(Debug, Clone, Default)]
pub struct BodySet {
    /// Centre of mass, m.
    pub position: Vec<Vec3>,
    /// Centre-of-mass velocity, m/s.
    pub velocity: Vec<Vec3>,
    /// Orientation: body frame → space frame, [w, x, y, z].
    pub orientation: Vec<[f64; 4]>,
    /// Angular momentum in the body (principal) frame, kg m²/s.
    pub angular_momentum: Vec<Vec3>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Principal moments of inertia (body x = long axis first), kg m².
    pub inertia: Vec<Vec3>,
    /// Total force of the last evaluation, N.
    pub force: Vec<Vec3>,
    /// Total torque about the centre of mass of the last evaluation, N m.
    pub torque: Vec<Vec3>,
    /// Subspheres of body b are spheres `first_sphere[b]..first_sphere[b + 1]` (contiguous).
    pub first_sphere: Vec<usize>,
    /// Subsphere centres in the body frame, m, per sphere (indexed like the sphere arrays minus
    /// `first_sphere[0]`).
    pub offsets: Vec<Vec3>,
    /// Sphere index bounds of the body chunks relative to the first subsphere (kept up to date
    /// by `push`, so the time-step loop does not recompute them).
    chunk_bounds: Vec<usize>,
}

/// The rotation of a [w, x, y, z] quaternion as nalgebra's unit quaternion.
#[inline]
pub(crate) fn unit_quaternion(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
}

#[inline]
fn to_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

#[inline]
fn rotate(q: &UnitQuaternion<f64>, v: Vec3) -> Vec3 {
    let r = q.transform_vector(&Vector3::new(v[0], v[1], v[2]));
    [r.x, r.y, r.z]
}

#[inline]
fn rotate_back(q: &UnitQuaternion<f64>, v: Vec3) -> Vec3 {
    let r = q.inverse_transform_vector(&Vector3::new(v[0], v[1], v[2]));
    [r.x, r.y, r.z]
}

/// Exact free rotation about body axis `axis` for time `h`: the body turns by φ = h π_a / I_a and
/// the body-frame angular momentum turns by −φ about the same axis. `q` is left unnormalised
/// (each factor is a unit quaternion to rounding): the caller normalises once per step.
#[inline]
fn rotate_about_principal_axis(
    q: &mut Quaternion<f64>,
    pi: &mut Vec3,
    inertia: Vec3,
    axis: usize,
    h: f64,
) {
    let phi = h * pi[axis] / inertia[axis];
    if phi == 0.0 {
        return;
    }
    // One sincos of the half angle serves both the quaternion and the momentum rotation.
    let (sh, ch) = small_angle_sin_cos(0.5 * phi);
    let (s, c) = (2.0 * sh * ch, ch * ch - sh * sh);
    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
    let (pa, pb) = (pi[a], pi[b]);
    pi[a] = c * pa + s * pb;
    pi[b] = -s * pa + c * pb;
    let mut v = [0.0; 3];
    v[axis] = sh;
    *q *= Quaternion::new(ch, v[0], v[1], v[2]);
}

/// Sine and cosine of `x` (rad). A body turns by well under 0.01 rad in a step, where the
/// Taylor series to x⁹ and x⁸ is exact to below 1e-27 relative (the next terms), under the
/// rounding of the result, at a fraction of the library call's cost; larger angles take the
/// library's.
#[inline]
fn small_angle_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() >= 1e-2 {
        return x.sin_cos();
    }
    // Reciprocal constants: eight divisions per call were 6.5 % of a rod bed's step.
    let x2 = x * x;
    let term = |k: f64| x2 * (1.0 / k);
    let sin = x * (1.0 - term(6.0) * (1.0 - term(20.0) * (1.0 - term(42.0) * (1.0 - term(72.0)))));
    let cos = 1.0 - x2 * 0.5 * (1.0 - term(12.0) * (1.0 - term(30.0) * (1.0 - term(56.0))));
    (sin, cos)
}

/// A body to append to a [`BodySet`]: its pose, motion, mass properties and subspheres.
#[derive(Debug, Clone, Copy)]
pub struct NewBody<'a> {
    /// Centre of mass, m.
    pub position: Vec3,
    /// Velocity of the centre of mass, m/s.
    pub velocity: Vec3,
    /// Orientation quaternion (w, x, y, z), body frame to space; normalised on push.
    pub orientation: [f64; 4],
    /// Angular velocity in the space frame, rad/s.
    pub angular_velocity_space: Vec3,
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia, kg m².
    pub inertia: Vec3,
    /// Index of its first subsphere in the sphere state.
    pub first_sphere: usize,
    /// Subsphere centres in the body frame, m.
    pub offsets: &'a [Vec3],
}

impl BodySet {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Append a body whose subspheres are the next `body.offsets.len()` spheres starting at
    /// `body.first_sphere` (the caller adds them to the sphere state).
    pub fn push(&mut self, body: NewBody<'_>) {
        let NewBody {
            position,
            velocity,
            orientation,
            angular_velocity_space,
            mass,
            inertia,
            first_sphere,
            offsets,
        } = body;
        let q = UnitQuaternion::new_normalize(Quaternion::new(
            orientation[0],
            orientation[1],
            orientation[2],
            orientation[3],
        ));
        let w_body = rotate_back(&q, angular_velocity_space);
        self.position.push(position);
        self.velocity.push(velocity);
        self.orientation.push(to_array(&q));
        self.angular_momentum.push([
            w_body[0] * inertia[0],
            w_body[1] * inertia[1],
            w_body[2] * inertia[2],
        ]);
        self.mass.push(mass);
        self.inertia.push(inertia);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        if self.first_sphere.is_empty() {
            self.first_sphere.push(first_sphere);
        }
        self.first_sphere.push(first_sphere + offsets.len());
        self.offsets.extend_from_slice(offsets);
        self.update_chunk_bounds();
    }

    fn update_chunk_bounds(&mut self) {
        let base = self.first_sphere[0];
        self.chunk_bounds = (0..self.len().div_ceil(BODY_CHUNK))
            .map(|c| self.first_sphere[c * BODY_CHUNK] - base)
            .chain(std::iter::once(self.first_sphere[self.len()] - base))
            .collect();
    }

    /// The same bodies in another order: body `k` of the result is body `order[k]` of this set,
    /// its subspheres moved with it (still contiguous, from the same first sphere on). The
    /// engine keeps bodies in memory order with this; `order` must be a permutation.
    pub(crate) fn permuted(&self, order: &[u32]) -> BodySet {
        debug_assert_eq!(order.len(), self.len());
        if self.is_empty() {
            return self.clone();
        }
        let pick = |v: &[Vec3]| -> Vec<Vec3> { order.iter().map(|&b| v[b as usize]).collect() };
        let base = self.first_sphere[0];
        let mut first_sphere = Vec::with_capacity(self.len() + 1);
        let mut offsets = Vec::with_capacity(self.offsets.len());
        first_sphere.push(base);
        for &b in order {
            let (lo, hi) = (
                self.first_sphere[b as usize],
                self.first_sphere[b as usize + 1],
            );
            offsets.extend_from_slice(&self.offsets[lo - base..hi - base]);
            first_sphere.push(base + offsets.len());
        }
        let mut out = BodySet {
            position: pick(&self.position),
            velocity: pick(&self.velocity),
            orientation: order
                .iter()
                .map(|&b| self.orientation[b as usize])
                .collect(),
            angular_momentum: pick(&self.angular_momentum),
            mass: order.iter().map(|&b| self.mass[b as usize]).collect(),
            inertia: pick(&self.inertia),
            force: pick(&self.force),
            torque: pick(&self.torque),
            first_sphere,
            offsets,
            chunk_bounds: Vec::new(),
        };
        out.update_chunk_bounds();
        out
    }

    /// Angular velocity of body b in the space frame, rad/s.
    pub fn angular_velocity(&self, b: usize) -> Vec3 {
        let q = unit_quaternion(self.orientation[b]);
        let pi = self.angular_momentum[b];
        let i = self.inertia[b];
        rotate(&q, [pi[0] / i[0], pi[1] / i[1], pi[2] / i[2]])
    }

    /// Body axis (the long axis, body x) in the space frame.
    pub fn axis(&self, b: usize) -> Vec3 {
        rotate(&unit_quaternion(self.orientation[b]), [1.0, 0.0, 0.0])
    }

    /// Kinetic energy of the bodies (translation + rotation), J, in a fixed summation order.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|b| {
                body_kinetic_energy(
                    self.mass[b],
                    self.velocity[b],
                    self.angular_momentum[b],
                    self.inertia[b],
                )
            })
            .sum()
    }

    /// Put every subsphere where its body is: r_s = x + R offset, v_s = v + ω × (r_s − x), ω_s = ω.
    /// `position`, `velocity`, `omega` are the sphere arrays from `first_sphere[0]` on.
    pub(crate) fn place_spheres(
        &self,
        position: &mut [Vec3],
        velocity: &mut [Vec3],
        omega: &mut [Vec3],
    ) {
        let base = self.first_sphere.first().copied().unwrap_or(0);
        let bounds = &self.chunk_bounds;
        let (position, velocity, omega) = (
            DisjointPieces::new(position, bounds),
            DisjointPieces::new(velocity, bounds),
            DisjointPieces::new(omega, bounds),
        );
        (0..bounds.len().saturating_sub(1))
            .into_par_iter()
            .for_each(|c| {
                // SAFETY: chunk c takes its own pieces once.
                let (x, v, w) = unsafe { (position.piece(c), velocity.piece(c), omega.piece(c)) };
                let lo = c * BODY_CHUNK;
                let hi = (lo + BODY_CHUNK).min(self.len());
                let chunk_base = self.first_sphere[lo];
                for b in lo..hi {
                    let q = unit_quaternion(self.orientation[b]);
                    let pi = self.angular_momentum[b];
                    let i = self.inertia[b];
                    let omega_space = rotate(&q, [pi[0] / i[0], pi[1] / i[1], pi[2] / i[2]]);
                    for s in self.first_sphere[b]..self.first_sphere[b + 1] {
                        let arm = rotate(&q, self.offsets[s - base]);
                        let k = s - chunk_base;
                        x[k] = add(self.position[b], arm);
                        v[k] = add(self.velocity[b], cross(omega_space, arm));
                        w[k] = omega_space;
                    }
                }
            });
    }
}

impl BodySet {
    /// First half of a step in one parallel pass: half kick by `h` (s), drift by `dt` (s) with the
    /// free-rotor splitting, and the subspheres placed where their bodies now are. `position`,
    /// `velocity`, `omega` are the sphere arrays from the first subsphere on.
    pub(crate) fn kick_drift_place(
        &mut self,
        h: f64,
        dt: f64,
        gravity: Vec3,
        position: &mut [Vec3],
        velocity: &mut [Vec3],
        omega: &mut [Vec3],
    ) {
        let bounds = &self.chunk_bounds;
        let (position, velocity, omega) = (
            DisjointPieces::new(position, bounds),
            DisjointPieces::new(velocity, bounds),
            DisjointPieces::new(omega, bounds),
        );
        let base = self.first_sphere.first().copied().unwrap_or(0);
        let (first, offsets) = (&self.first_sphere, &self.offsets);
        let half = 0.5 * dt;
        (
            self.position.par_chunks_mut(BODY_CHUNK),
            self.velocity.par_chunks_mut(BODY_CHUNK),
            self.orientation.par_chunks_mut(BODY_CHUNK),
            self.angular_momentum.par_chunks_mut(BODY_CHUNK),
            self.force.par_chunks(BODY_CHUNK),
            self.torque.par_chunks(BODY_CHUNK),
            self.mass.par_chunks(BODY_CHUNK),
            self.inertia.par_chunks(BODY_CHUNK),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (x, v, q, pi, f, t, m, inertia))| {
                // SAFETY: chunk c takes its own pieces once.
                let (sx, sv, sw) =
                    unsafe { (position.piece(c), velocity.piece(c), omega.piece(c)) };
                let chunk_base = first[c * BODY_CHUNK];
                for o in 0..x.len() {
                    let b = c * BODY_CHUNK + o;
                    let mut uq = unit_quaternion(q[o]);
                    // Half kick.
                    v[o] = add(v[o], scale(add(scale(f[o], 1.0 / m[o]), gravity), h));
                    pi[o] = add(pi[o], scale(rotate_back(&uq, t[o]), h));
                    // Drift.
                    x[o] = add(x[o], scale(v[o], dt));
                    let mut turned = uq.into_inner();
                    for (axis, step) in [(0, half), (1, half), (2, dt), (1, half), (0, half)] {
                        rotate_about_principal_axis(
                            &mut turned,
                            &mut pi[o],
                            inertia[o],
                            axis,
                            step,
                        );
                    }
                    uq = UnitQuaternion::new_normalize(turned);
                    q[o] = to_array(&uq);
                    // Subspheres.
                    let i = inertia[o];
                    let omega_space =
                        rotate(&uq, [pi[o][0] / i[0], pi[o][1] / i[1], pi[o][2] / i[2]]);
                    for s in first[b]..first[b + 1] {
                        let arm = rotate(&uq, offsets[s - base]);
                        let k = s - chunk_base;
                        sx[k] = add(x[o], arm);
                        sv[k] = add(v[o], cross(omega_space, arm));
                        sw[k] = omega_space;
                    }
                }
            });
    }

    /// Second half of a step in one parallel pass: sum the subsphere forces and torques, half
    /// kick by `h` (s); returns the bodies' kinetic energy, J, summed chunk by chunk in order.
    pub(crate) fn gather_kick(
        &mut self,
        h: f64,
        gravity: Vec3,
        sphere_position: &[Vec3],
        sphere_force: &[Vec3],
        sphere_torque: &[Vec3],
        partials: &mut Vec<f64>,
    ) -> f64 {
        partials.resize(self.len().div_ceil(BODY_CHUNK), 0.0);
        let first = &self.first_sphere;
        (
            self.position.par_chunks(BODY_CHUNK),
            self.velocity.par_chunks_mut(BODY_CHUNK),
            self.orientation.par_chunks(BODY_CHUNK),
            self.angular_momentum.par_chunks_mut(BODY_CHUNK),
            self.force.par_chunks_mut(BODY_CHUNK),
            self.torque.par_chunks_mut(BODY_CHUNK),
            self.mass.par_chunks(BODY_CHUNK),
            self.inertia.par_chunks(BODY_CHUNK),
            partials.par_iter_mut(),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (x, v, q, pi, force, torque, m, inertia, energy))| {
                let mut e = 0.0;
                for o in 0..x.len() {
                    let b = c * BODY_CHUNK + o;
                    let mut f = [0.0; 3];
                    let mut t = [0.0; 3];
                    for s in first[b]..first[b + 1] {
                        f = add(f, sphere_force[s]);
                        let arm = sub(sphere_position[s], x[o]);
                        t = add(t, add(sphere_torque[s], cross(arm, sphere_force[s])));
                    }
                    force[o] = f;
                    torque[o] = t;
                    if h != 0.0 {
                        v[o] = add(v[o], scale(add(scale(f, 1.0 / m[o]), gravity), h));
                        pi[o] = add(pi[o], scale(rotate_back(&unit_quaternion(q[o]), t), h));
                    }
                    e += body_kinetic_energy(m[o], v[o], pi[o], inertia[o]);
                }
                *energy = e;
            });
        partials.iter().sum()
    }
}

/// Kinetic energy of one body, J: ½ m v² + Σ_k π_k² / (2 I_k) (body-frame angular momentum π).
#[inline]
fn body_kinetic_energy(mass: f64, velocity: Vec3, pi: Vec3, inertia: Vec3) -> f64 {
    0.5 * mass * crate::math::norm2(velocity)
        + 0.5
            * (pi[0] * pi[0] / inertia[0] + pi[1] * pi[1] / inertia[1] + pi[2] * pi[2] / inertia[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::norm;

    #[test]
    fn small_angle_sin_cos_matches_the_library_to_rounding() {
        for k in -400i32..=400 {
            // Angles from 1e-2 down to 1e-10 rad, both signs, and the switch-over itself.
            let x = (k as f64).signum() * 10f64.powf(-2.0 - 8.0 * (k.abs() as f64) / 400.0);
            let (s, c) = small_angle_sin_cos(x);
            let (ls, lc) = x.sin_cos();
            assert!(
                (s - ls).abs() <= 2.0 * f64::EPSILON * ls.abs(),
                "sin {x}: {s} {ls}"
            );
            assert!((c - lc).abs() <= 2.0 * f64::EPSILON, "cos {x}: {c} {lc}");
        }
        assert_eq!(small_angle_sin_cos(0.5), 0.5f64.sin_cos());
    }

    fn rod() -> BodySet {
        let mut b = BodySet::default();
        let offsets = [[-0.01, 0.0, 0.0], [0.0, 0.0, 0.0], [0.01, 0.0, 0.0]];
        b.push(NewBody {
            position: [0.0; 3],
            velocity: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
            angular_velocity_space: [3.0, 20.0, -7.0],
            mass: 1.0,
            inertia: [1e-5, 4e-5, 4.5e-5],
            first_sphere: 0,
            offsets: &offsets,
        });
        b
    }

    /// One velocity-Verlet step of free bodies (no force, no torque) through the engine's passes.
    fn free_step(b: &mut BodySet, dt: f64) {
        let n = b.offsets.len();
        let (mut x, mut v, mut w) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
        b.kick_drift_place(0.5 * dt, dt, [0.0; 3], &mut x, &mut v, &mut w);
        let zero = vec![[0.0; 3]; n];
        b.gather_kick(0.5 * dt, [0.0; 3], &x, &zero, &zero, &mut Vec::new());
    }

    fn space_angular_momentum(b: &BodySet) -> Vec3 {
        rotate(&unit_quaternion(b.orientation[0]), b.angular_momentum[0])
    }

    /// A torque-free asymmetric top: the splitting keeps |L| exactly and its direction and the
    /// energy to round-off over 1e5 steps.
    #[test]
    fn free_rotor_conserves_angular_momentum_and_energy() {
        let mut b = rod();
        let l0 = space_angular_momentum(&b);
        let e0 = b.kinetic_energy();
        let dt = 1e-4;
        let mut worst_energy: f64 = 0.0;
        for _ in 0..100_000 {
            free_step(&mut b, dt);
            worst_energy = worst_energy.max((b.kinetic_energy() / e0 - 1.0).abs());
        }
        let l1 = space_angular_momentum(&b);
        assert!(norm(sub(l1, l0)) / norm(l0) < 1e-10, "{l0:?} {l1:?}");
        // Splitting error is bounded (no drift); 1e-3 relative at ω dt ≈ 0.05.
        assert!(worst_energy < 1e-3, "{worst_energy}");
    }

    #[test]
    fn spin_about_the_long_axis_keeps_the_axis_fixed() {
        let mut b = BodySet::default();
        b.push(NewBody {
            position: [0.0; 3],
            velocity: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
            angular_velocity_space: [50.0, 0.0, 0.0],
            mass: 1.0,
            inertia: [1e-5, 4e-5, 4e-5],
            first_sphere: 0,
            offsets: &[[0.0; 3]],
        });
        for _ in 0..10_000 {
            free_step(&mut b, 1e-4);
        }
        let axis = b.axis(0);
        assert!(
            (axis[0] - 1.0).abs() < 1e-12 && axis[1].abs() < 1e-12 && axis[2].abs() < 1e-12,
            "{axis:?}"
        );
        let w = b.angular_velocity(0);
        assert!((w[0] - 50.0).abs() < 1e-9, "{w:?}");
    }

    #[test]
    fn subspheres_follow_the_body() {
        let b = rod();
        let mut x = vec![[0.0; 3]; 3];
        let mut v = vec![[0.0; 3]; 3];
        let mut w = vec![[0.0; 3]; 3];
        b.place_spheres(&mut x, &mut v, &mut w);
        assert_eq!(x[2], [0.01, 0.0, 0.0]);
        // v = ω × r for the end sphere.
        let omega = b.angular_velocity(0);
        let expect = cross(omega, [0.01, 0.0, 0.0]);
        assert!(norm(sub(v[2], expect)) < 1e-15);
    }
}
