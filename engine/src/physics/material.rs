//! Derived contact constants of every pair of materials, computed once per scene so
//! the force loop only looks them up.

use crate::math::{LANES, Lanes};
use lsc_shared::scene::Material;

/// Constants of the visco-elastic Hertz–Mindlin law for one pair of materials (`R = f64`), or
/// for the pairs of several contacts evaluated at once (`R =` [`Lanes`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCoefficients<R = f64> {
    /// Effective Young's modulus E* = ((1−ν_i²)/E_i + (1−ν_j²)/E_j)⁻¹, Pa.
    pub effective_youngs_modulus: R,
    /// Effective shear modulus G* = ((2−ν_i)/G_i + (2−ν_j)/G_j)⁻¹, Pa.
    pub effective_shear_modulus: R,
    /// Sliding friction μ of the pair (mean of the two materials').
    pub friction: R,
    /// Normal dissipative constant A_n of the pair (mean of the two), s.
    pub normal_damping: R,
    /// Tangential dissipative constant A_t = 2 A_n E* (Parteli & Pöschel), Pa·s.
    pub tangential_damping: R,
}

impl PairCoefficients<Lanes> {
    /// The constants of [`LANES`] contacts, one per lane.
    #[inline(always)]
    pub(crate) fn gather(each: [&PairCoefficients; LANES]) -> Self {
        Self {
            effective_youngs_modulus: Lanes(each.map(|c| c.effective_youngs_modulus)),
            effective_shear_modulus: Lanes(each.map(|c| c.effective_shear_modulus)),
            friction: Lanes(each.map(|c| c.friction)),
            normal_damping: Lanes(each.map(|c| c.normal_damping)),
            tangential_damping: Lanes(each.map(|c| c.tangential_damping)),
        }
    }
}

impl PairCoefficients {
    /// Combine two materials into the constants of their contact.
    pub fn new(a: &Material, b: &Material) -> Self {
        let e_star = 1.0
            / ((1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus
                + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus);
        let g_star = 1.0
            / ((2.0 - a.poisson_ratio) / a.shear_modulus()
                + (2.0 - b.poisson_ratio) / b.shear_modulus());
        let normal_damping = 0.5 * (a.normal_damping + b.normal_damping);
        Self {
            effective_youngs_modulus: e_star,
            effective_shear_modulus: g_star,
            friction: 0.5 * (a.friction + b.friction),
            normal_damping,
            tangential_damping: 2.0 * normal_damping * e_star,
        }
    }
}

/// Symmetric table of [`PairCoefficients`] indexed by material ids.
#[derive(Debug, Clone)]
pub(crate) struct PairTable {
    count: usize,
    table: Vec<PairCoefficients>,
}

impl PairTable {
    /// Build the table for `materials` (index = material id).
    pub fn new(materials: &[Material]) -> Self {
        let count = materials.len();
        let mut table = Vec::with_capacity(count * count);
        for a in materials {
            for b in materials {
                table.push(PairCoefficients::new(a, b));
            }
        }
        Self { count, table }
    }

    /// Constants of the contact between materials `i` and `j`.
    #[inline(always)]
    pub fn get(&self, i: u16, j: u16) -> &PairCoefficients {
        &self.table[i as usize * self.count + j as usize]
    }

    /// Whether any pair has friction (else no tangential stage is needed).
    pub(crate) fn any_friction(&self) -> bool {
        self.table.iter().any(|c| c.friction > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_materials_reduce_to_the_papers_closed_forms() {
        let m = Material::default();
        let c = PairCoefficients::new(&m, &m);
        let e_star = m.youngs_modulus / (2.0 * (1.0 - m.poisson_ratio.powi(2)));
        let g_star = m.shear_modulus() / (2.0 * (2.0 - m.poisson_ratio));
        assert!((c.effective_youngs_modulus / e_star - 1.0).abs() < 1e-14);
        assert!((c.effective_shear_modulus / g_star - 1.0).abs() < 1e-14);
        assert!((c.tangential_damping / (2.0 * m.normal_damping * e_star) - 1.0).abs() < 1e-14);
    }
}
