//! The energy balance of the stability guard: at each check the kinetic, gravitational and
//! elastic energy of the grains against the last check and the work the moving walls did in
//! between. Damping and friction only take energy out, so the balance may fall but never rise;
//! a rise beyond a fraction of the energy in motion and in the contacts is energy created from
//! nothing (a step too large for its contacts), which the kinetic-energy jump test does not see
//! when a single collision gains it.

use crate::math::norm2;
use crate::physics::contact::TangentialLaw;
use crate::physics::material::PairCoefficients;

/// Elastic energy stored in one contact, J: the Hertz potential (8/15) E* √R* ξ^{5/2} and, for a
/// law with a tangential spring, |F_t|² / (2 k_t) with k_t = 8 G* √(R* ξ) (the incremental
/// spring's stiffness now; the spring is not conservative when ξ changes under load, which the
/// tolerance allows for).
#[inline(always)]
pub(super) fn contact_elastic_energy<T: TangentialLaw>(
    coef: &PairCoefficients,
    effective_radius: f64,
    overlap: f64,
    history: &T::History,
) -> f64 {
    let contact_radius = (effective_radius * overlap).sqrt();
    let normal = (8.0 / 15.0) * coef.effective_youngs_modulus * contact_radius * overlap * overlap;
    if !T::ACTIVE {
        return normal;
    }
    let stiffness = 8.0 * coef.effective_shear_modulus * contact_radius;
    if stiffness > 0.0 {
        normal + 0.5 * norm2(T::stored_force(history)) / stiffness
    } else {
        normal
    }
}

/// The energies of one check, J.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Energies {
    /// Kinetic energy of the grains (translation and rotation).
    pub kinetic: f64,
    /// Gravitational energy of the grains, −Σ m g·x.
    pub gravitational: f64,
    /// Elastic energy stored in the contacts.
    pub elastic: f64,
}

impl Energies {
    /// Kinetic + gravitational + elastic, J.
    pub fn total(&self) -> f64 {
        self.kinetic + self.gravitational + self.elastic
    }

    /// The energy in motion and in the contacts (what a collision can gain in proportion to), J.
    pub fn active(&self) -> f64 {
        self.kinetic + self.elastic
    }
}

/// What the balance found between two checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Imbalance {
    /// Energy created: the rise of the total beyond the walls' work, J (negative: dissipated).
    pub created: f64,
    /// The active energy of the earlier check plus the walls' work, J: what there was to
    /// gain from.
    pub scale: f64,
    /// The walls' work on the grains between the checks, J.
    pub wall_work: f64,
    /// Step of the previous check.
    pub since_step: u64,
}

/// The running balance: the energies of the last check and the walls' work since.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct EnergyBalance {
    /// The last check's energies and step (`None`: none yet since the start or a restore).
    last: Option<(Energies, u64)>,
    /// Work done on the grains by moving walls since the last check, J.
    wall_work: f64,
}

impl EnergyBalance {
    /// Add the walls' work of one step, J.
    pub(crate) fn add_wall_work(&mut self, work: f64) {
        self.wall_work += work;
    }

    /// Start afresh (after a restore: the next check only records).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Record the energies `now` of check step `step`; the imbalance since the last check, if
    /// there was one.
    pub fn check(&mut self, now: Energies, step: u64) -> Option<Imbalance> {
        let last = self.last.replace((now, step));
        let wall_work = std::mem::take(&mut self.wall_work);
        let (before, since_step) = last?;
        Some(Imbalance {
            created: now.total() - before.total() - wall_work,
            scale: before.active() + wall_work.abs(),
            wall_work,
            since_step,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::contact::{Frictionless, MindlinCoulomb, hertz_normal_force};
    use lsc_shared::scene::Material;

    /// The Hertz potential is the integral of the elastic force: its derivative in ξ is the
    /// force (to the accuracy of a central difference).
    #[test]
    fn the_normal_energy_is_the_integral_of_the_hertz_force() {
        let m = Material::default();
        let coef = PairCoefficients::new(&m, &m);
        let (r, xi, h) = (1.5e-3, 2e-5, 1e-9);
        let energy = |x: f64| contact_elastic_energy::<Frictionless>(&coef, r, x, &());
        let derivative = (energy(xi + h) - energy(xi - h)) / (2.0 * h);
        let force = hertz_normal_force(&coef, r, xi, 0.0);
        assert!(
            (derivative / force - 1.0).abs() < 1e-6,
            "{derivative} vs {force}"
        );
        // A tangential spring adds F² / (2 k_t).
        let f: [f64; 3] = [1e-3, 0.0, 0.0];
        let k_t = 8.0 * coef.effective_shear_modulus * (r * xi).sqrt();
        let with_spring = contact_elastic_energy::<MindlinCoulomb>(&coef, r, xi, &f);
        assert!((with_spring - energy(xi) - 0.5e-6 / k_t).abs() < 1e-12 * with_spring);
    }

    #[test]
    fn the_balance_counts_wall_work_as_input_and_starts_afresh_after_a_reset() {
        let mut b = EnergyBalance::default();
        let e = |kinetic, gravitational, elastic| Energies {
            kinetic,
            gravitational,
            elastic,
        };
        assert_eq!(
            b.check(e(1.0, -5.0, 0.5), 10),
            None,
            "the first check records"
        );
        b.add_wall_work(0.25);
        b.add_wall_work(0.25);
        let i = b
            .check(e(1.2, -5.0, 0.7), 20)
            .unwrap_or_else(|| panic!("a balance"));
        assert!((i.created - (-0.1)).abs() < 1e-12, "{i:?}");
        assert!((i.scale - 2.0).abs() < 1e-12 && i.since_step == 10, "{i:?}");
        let i = b
            .check(e(3.0, -5.0, 0.7), 30)
            .unwrap_or_else(|| panic!("a balance"));
        assert!(
            (i.created - 1.8).abs() < 1e-12 && i.wall_work == 0.0,
            "{i:?}"
        );
        b.reset();
        assert_eq!(b.check(e(3.0, -5.0, 0.7), 40), None);
    }
}
