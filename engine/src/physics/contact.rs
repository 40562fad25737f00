//! The paper's visco-elastic Hertz–Mindlin contact law, as composable parts: the
//! normal law is always the visco-elastic Hertz force; the tangential law is chosen per scene
//! ([`Frictionless`] stores no history, [`MindlinCoulomb`] keeps an incremental spring per
//! contact). The force loop is generic over the tangential law, so a scene pays only for what it
//! uses (static dispatch, chosen once by a `match` when the engine is built).
//!
//! The law is written once over [`Real`]: `f64` for one contact (plane walls, tests), [`Lanes`]
//! for the pair kernel's several contacts at once. Branches are selects, so both give the same
//! bits.
//!
//! [`Lanes`]: crate::math::Lanes

use super::material::PairCoefficients;
use crate::math::{Real, Vec3, ZERO, add, cross, dot, norm2, scale, select3, sub};

/// Visco-elastic Hertz normal force magnitude, N: `max(0, ρ ξ^{3/2} + (3/2) A_n ρ √ξ ξ̇)` with
/// `ρ = (4/3) E* √R*`. Never attractive: the damping may cancel the elastic part, never exceed it.
#[inline(always)]
pub(crate) fn hertz_normal_force<R: Real>(
    coef: &PairCoefficients<R>,
    effective_radius: R,
    overlap: R,
    overlap_rate: R,
) -> R {
    let rho = R::splat(4.0 / 3.0) * coef.effective_youngs_modulus * effective_radius.sqrt();
    let sqrt_xi = overlap.sqrt();
    let f = rho * sqrt_xi * (overlap + R::splat(1.5) * coef.normal_damping * overlap_rate);
    f.max(R::splat(0.0))
}

/// A tangential contact law: what it stores per contact and how it turns the tangential relative
/// velocity into a force.
pub(crate) trait TangentialLaw: Copy + Send + Sync + 'static {
    /// Per-contact state carried from step to step (and through neighbour-list rebuilds).
    type History: Copy + Default + Send + Sync + PartialEq + std::fmt::Debug;
    /// False when the law never produces a tangential force (no torques, no spin integration).
    const ACTIVE: bool;
    /// Short name for the start-up log.
    const NAME: &'static str;

    /// Tangential force on sphere i, N, for contact `k` (its unit normal from j to i, overlap and
    /// R*) whose stored elastic force ([`Self::stored_force`]) is `elastic`, N, which it updates.
    /// `tangential_velocity` is the tangential part of the relative velocity of i's contact point
    /// to j's, m/s; `normal_force` the magnitude of the normal force, N; `dt` the step, s. Only
    /// called when [`Self::ACTIVE`].
    fn force<R: Real>(
        elastic: &mut [R; 3],
        coef: &PairCoefficients<R>,
        k: &ContactKinematics<R>,
        normal_force: R,
        tangential_velocity: [R; 3],
        dt: R,
    ) -> [R; 3];

    /// The elastic part of the stored history as a force (N), for the force law, diagnostics,
    /// tests and snapshots.
    fn stored_force(history: &Self::History) -> Vec3;

    /// The history from a stored force (the inverse of `stored_force`).
    fn history_from_force(force: Vec3) -> Self::History;
}

/// No tangential force (μ = 0): nothing stored, nothing computed.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Frictionless;

impl TangentialLaw for Frictionless {
    type History = ();
    const ACTIVE: bool = false;
    const NAME: &'static str = "frictionless";

    #[inline(always)]
    fn force<R: Real>(
        _: &mut [R; 3],
        _: &PairCoefficients<R>,
        _: &ContactKinematics<R>,
        _: R,
        _: [R; 3],
        _: R,
    ) -> [R; 3] {
        [R::splat(0.0); 3]
    }

    #[inline(always)]
    fn stored_force(_: &()) -> Vec3 {
        ZERO
    }

    #[inline(always)]
    fn history_from_force(_: Vec3) {}
}

/// Incremental Mindlin no-slip spring `k_t = 8 G* √(R* ξ)` plus damping `A_t √(R* ξ) v_t`, the sum
/// capped at `μ |F_n|`. When capped, the stored elastic force is reset so that elastic plus
/// damping equals the capped force (the LAMMPS / LIGGGHTS / MercuryDPM convention). The stored
/// force is rotated into the current tangent plane each step with its length preserved.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct MindlinCoulomb;

impl TangentialLaw for MindlinCoulomb {
    /// The elastic tangential force on sphere i, N (it lies in the tangent plane).
    type History = Vec3;
    const ACTIVE: bool = true;
    const NAME: &'static str = "Mindlin spring + Coulomb cap";

    #[inline(always)]
    fn force<R: Real>(
        elastic: &mut [R; 3],
        coef: &PairCoefficients<R>,
        k: &ContactKinematics<R>,
        normal_force: R,
        tangential_velocity: [R; 3],
        dt: R,
    ) -> [R; 3] {
        let (normal, overlap, effective_radius) = (k.normal, k.overlap, k.effective_radius);
        let zero = R::splat(0.0);
        // Keep the spring in the tangent plane as the contact rotates, its length preserved
        // (a zero spring stays as it is; one along the normal is projected to zero).
        let stored = *elastic;
        let old2 = norm2(stored);
        let projected = sub(stored, scale(normal, dot(stored, normal)));
        let new2 = norm2(projected);
        let rescaled = scale(projected, (old2 / new2).sqrt());
        let rotated = select3(new2.gt(zero), rescaled, projected);
        let mut spring = select3(old2.gt(zero), rotated, stored);
        let contact_radius = (effective_radius * overlap).sqrt();
        let stiffness = R::splat(8.0) * coef.effective_shear_modulus * contact_radius;
        let damping = coef.tangential_damping * contact_radius;
        spring = sub(spring, scale(tangential_velocity, stiffness * dt));
        let damping_force = scale(tangential_velocity, -damping);
        let total = add(spring, damping_force);
        let cap = coef.friction * normal_force;
        let total2 = norm2(total);
        // Sliding (total² > cap² ≥ 0, so total² > 0): cap the force, reset the spring.
        let sliding = total2.gt(cap * cap);
        let capped = scale(total, cap / total2.sqrt());
        *elastic = select3(sliding, sub(capped, damping_force), spring);
        select3(sliding, capped, total)
    }

    #[inline(always)]
    fn stored_force(history: &Vec3) -> Vec3 {
        *history
    }

    #[inline(always)]
    fn history_from_force(force: Vec3) -> Vec3 {
        force
    }
}

/// Force on sphere i and the tangential part (for the torques) of one contact (or of each lane).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct ContactForce<R = f64> {
    /// Total contact force on i, N (j receives the opposite).
    pub force_on_i: [R; 3],
    /// `e_n × F_t`, N; the torque on a sphere is `−a · (e_n × F_t)` with `a` the distance from its
    /// centre to the contact point (the same sign for both partners).
    pub normal_cross_tangential: [R; 3],
}

/// Geometry and kinematics of one contact (or of each lane) as the force law needs them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ContactKinematics<R = f64> {
    /// Unit normal from j to i.
    pub normal: [R; 3],
    /// Overlap ξ > 0, m.
    pub overlap: R,
    /// R* = R_i R_j / (R_i + R_j) (R_i for a plane), m.
    pub effective_radius: R,
    /// Distance from i's centre to the contact point, m.
    pub arm_i: R,
    /// Distance from j's centre to the contact point (0 for a plane), m.
    pub arm_j: R,
    /// v_i − v_j of the centres, m/s.
    pub relative_velocity: [R; 3],
    /// Angular velocity of i, rad/s.
    pub omega_i: [R; 3],
    /// Angular velocity of j, rad/s (zero for a plane).
    pub omega_j: [R; 3],
}

/// Evaluate the full contact law for one touching pair, updating its history.
#[inline(always)]
pub(crate) fn contact_force<T: TangentialLaw>(
    k: &ContactKinematics,
    coef: &PairCoefficients,
    history: &mut T::History,
    dt: f64,
) -> ContactForce {
    let mut elastic = T::stored_force(history);
    let cf = contact_force_on::<T, f64>(k, coef, &mut elastic, dt);
    if T::ACTIVE {
        *history = T::history_from_force(elastic);
    }
    cf
}

/// The contact law over any [`Real`]: `elastic` is the stored tangential force
/// ([`TangentialLaw::stored_force`]), N, updated in place.
#[inline(always)]
pub(crate) fn contact_force_on<T: TangentialLaw, R: Real>(
    k: &ContactKinematics<R>,
    coef: &PairCoefficients<R>,
    elastic: &mut [R; 3],
    dt: f64,
) -> ContactForce<R> {
    let n = k.normal;
    let vn = dot(k.relative_velocity, n);
    // ξ = R_i + R_j − |r_i − r_j| ⇒ ξ̇ = −(v_i − v_j)·e_n.
    let normal_force = hertz_normal_force(coef, k.effective_radius, k.overlap, -vn);
    let mut force = scale(n, normal_force);
    let mut nxt = [R::splat(0.0); 3];
    if T::ACTIVE {
        // Velocity of i's material point at the contact relative to j's.
        let spin = add(scale(k.omega_i, k.arm_i), scale(k.omega_j, k.arm_j));
        let v_contact = sub(k.relative_velocity, cross(spin, n));
        let v_t = sub(v_contact, scale(n, dot(v_contact, n)));
        let ft = T::force(elastic, coef, k, normal_force, v_t, R::splat(dt));
        force = add(force, ft);
        nxt = cross(n, ft);
    }
    ContactForce {
        force_on_i: force,
        normal_cross_tangential: nxt,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{LANES, Lanes, lane, lanes_of, norm};
    use lsc_shared::scene::Material;

    fn coef() -> PairCoefficients {
        let m = Material::default();
        PairCoefficients::new(&m, &m)
    }

    fn kin(vrel: Vec3) -> ContactKinematics {
        ContactKinematics {
            normal: [0.0, 0.0, 1.0],
            overlap: 1e-5,
            effective_radius: 2e-3,
            arm_i: 4e-3,
            arm_j: 4e-3,
            relative_velocity: vrel,
            omega_i: ZERO,
            omega_j: ZERO,
        }
    }

    #[test]
    fn normal_force_is_never_attractive() {
        let c = coef();
        // Fast separation: the damping term outweighs the elastic one.
        assert_eq!(hertz_normal_force(&c, 2e-3, 1e-5, -10.0), 0.0);
        let rho = (4.0 / 3.0) * c.effective_youngs_modulus * (2e-3f64).sqrt();
        let elastic = rho * (1e-5f64).powf(1.5);
        assert!((hertz_normal_force(&c, 2e-3, 1e-5, 0.0) / elastic - 1.0).abs() < 1e-14);
    }

    #[test]
    fn sliding_contact_is_capped_and_spring_reset_to_cap_minus_damping() {
        let c = coef();
        let mut h = ZERO;
        let k = kin([1.0, 0.0, 0.0]); // strong tangential slip
        let f = contact_force::<MindlinCoulomb>(&k, &c, &mut h, 1e-5);
        let fn_ = f.force_on_i[2];
        let ft = [f.force_on_i[0], f.force_on_i[1], 0.0];
        assert!((norm(ft) / (c.friction * fn_) - 1.0).abs() < 1e-12);
        assert!(ft[0] < 0.0, "friction opposes the slip");
        // elastic + damping = capped total
        let damping = c.tangential_damping * (k.effective_radius * k.overlap).sqrt();
        assert!(((h[0] - damping * 1.0) - ft[0]).abs() < 1e-12 * ft[0].abs());
    }

    #[test]
    fn stored_spring_is_rotated_into_the_new_tangent_plane_with_length_kept() {
        let c = coef();
        let mut h: Vec3 = [1e-4, 0.0, 1e-5]; // has a normal component after the contact rotated
        let mut k = kin(ZERO);
        k.overlap = 1e-4; // large cap: no sliding
        let _ = contact_force::<MindlinCoulomb>(&k, &c, &mut h, 1e-5);
        assert!(h[2].abs() < 1e-20);
        assert!((norm(h) / (1e-8f64 + 1e-10).sqrt() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn frictionless_law_has_no_tangential_force() {
        let c = coef();
        let f = contact_force::<Frictionless>(&kin([1.0, 0.0, 0.0]), &c, &mut (), 1e-5);
        assert_eq!(f.force_on_i[0], 0.0);
        assert_eq!(f.normal_cross_tangential, ZERO);
    }

    /// The pair kernel's four lanes give, lane by lane, the very bits of the scalar law: sticking
    /// and sliding springs, a fresh contact, a spring along the normal, separating and
    /// approaching pairs, two materials.
    #[test]
    fn four_lanes_give_the_bits_of_four_scalar_contacts() {
        let soft = Material {
            youngs_modulus: 1e6,
            friction: 0.1,
            ..Material::default()
        };
        let coefs = [coef(), PairCoefficients::new(&soft, &Material::default())];
        let mut seed = 12345u64;
        let mut uniform = |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let (mut sliding, mut sticking) = (0, 0);
        for round in 0..500 {
            let mut kins = [kin(ZERO); LANES];
            let mut springs = [ZERO; LANES];
            let mut pair = [&coefs[0]; LANES];
            for l in 0..LANES {
                let n = [uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)];
                let n = scale(n, 1.0 / norm(n));
                let k = &mut kins[l];
                k.normal = n;
                k.overlap = uniform(1e-8, 1e-4);
                k.effective_radius = uniform(1e-3, 5e-3);
                k.arm_i = uniform(1e-3, 5e-3);
                k.arm_j = uniform(1e-3, 5e-3);
                k.relative_velocity = [0; 3].map(|_| uniform(-2.0, 2.0));
                k.omega_i = [0; 3].map(|_| uniform(-50.0, 50.0));
                k.omega_j = [0; 3].map(|_| uniform(-50.0, 50.0));
                let magnitude = [0.0, 1e-6, 1e-3, 1.0][(round + l) % 4];
                springs[l] = match (round + l) % 5 {
                    0 => ZERO,
                    1 => scale(n, magnitude),
                    _ => [0; 3].map(|_| uniform(-magnitude, magnitude)),
                };
                pair[l] = &coefs[(round + l) % 2];
            }
            let vector = |f: &dyn Fn(usize) -> Vec3| lanes_of(std::array::from_fn(f));
            let scalar = |f: &dyn Fn(usize) -> f64| Lanes(std::array::from_fn(f));
            let lanes = ContactKinematics {
                normal: vector(&|l| kins[l].normal),
                overlap: scalar(&|l| kins[l].overlap),
                effective_radius: scalar(&|l| kins[l].effective_radius),
                arm_i: scalar(&|l| kins[l].arm_i),
                arm_j: scalar(&|l| kins[l].arm_j),
                relative_velocity: vector(&|l| kins[l].relative_velocity),
                omega_i: vector(&|l| kins[l].omega_i),
                omega_j: vector(&|l| kins[l].omega_j),
            };
            let mut lane_springs = vector(&|l| springs[l]);
            let together = contact_force_on::<MindlinCoulomb, Lanes>(
                &lanes,
                &PairCoefficients::gather(pair),
                &mut lane_springs,
                1e-5,
            );
            for l in 0..LANES {
                let mut spring = springs[l];
                let alone = contact_force::<MindlinCoulomb>(&kins[l], pair[l], &mut spring, 1e-5);
                let bits = |v: Vec3| v.map(f64::to_bits);
                assert_eq!(bits(lane(together.force_on_i, l)), bits(alone.force_on_i));
                assert_eq!(
                    bits(lane(together.normal_cross_tangential, l)),
                    bits(alone.normal_cross_tangential)
                );
                assert_eq!(
                    bits(lane(lane_springs, l)),
                    bits(spring),
                    "round {round} lane {l}"
                );
                let normal_force = dot(alone.force_on_i, kins[l].normal);
                let tangential = sub(alone.force_on_i, scale(kins[l].normal, normal_force));
                if norm(tangential) > (1.0 - 1e-9) * pair[l].friction * normal_force {
                    sliding += 1;
                } else {
                    sticking += 1;
                }
            }
        }
        assert!(
            sliding > 100 && sticking > 100,
            "{sliding} sliding, {sticking} sticking"
        );
    }
}
