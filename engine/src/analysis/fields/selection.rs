//! Which fields a coarse-grainer computes: the catalogue of [`Field`]s and sets of them that
//! pull in what each field needs.

use serde::Serialize;

/// A quantity a user can ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Field {
    /// Packing (solid volume) fraction φ, 1.
    PackingFraction,
    /// Mass density ρ = ρ_p φ, kg/m³.
    MassDensity,
    /// Mass-weighted mean velocity, m/s.
    Velocity,
    /// Strain rate γ̇ = ½ √((∂_y v_x)² + (∂_z v_x)²), 1/s.
    StrainRate,
    /// Kinetic stress ρ⟨v′v′⟩ (6 symmetric components), Pa.
    KineticStress,
    /// Contact stress Σ f ⊗ r / V (9 components), Pa.
    ContactStress,
    /// Total stress σ = kinetic + contact (9 components), Pa.
    Stress,
    /// τ = √(σ_xy² + σ_xz²), Pa.
    ShearStress,
    /// P = tr σ / 3, Pa.
    Pressure,
    /// μ = τ / P, 1.
    FrictionCoefficient,
    /// η = τ / γ̇, Pa·s.
    Viscosity,
    /// I = γ̇ d_p / √(P / ρ_p), 1.
    InertialNumber,
    /// N1 = σxx − σyy, N2 = σyy − σzz, N3 = σzz − σxx, Pa.
    NormalStressDifferences,
    /// θx per cell, its y profile and ⟨θx⟩, rad (rigid bodies only; NaN for spheres).
    AlignmentAngle,
    /// The shear band mask, band averages of the other selected fields, the band centre and
    /// width per height (erf fit), the surface height h(y) and its depression at the band.
    ShearBand,
}

impl Field {
    /// Every field, in output order.
    pub const ALL: [Field; 15] = [
        Field::PackingFraction,
        Field::MassDensity,
        Field::Velocity,
        Field::StrainRate,
        Field::KineticStress,
        Field::ContactStress,
        Field::Stress,
        Field::ShearStress,
        Field::Pressure,
        Field::FrictionCoefficient,
        Field::Viscosity,
        Field::InertialNumber,
        Field::NormalStressDifferences,
        Field::AlignmentAngle,
        Field::ShearBand,
    ];

    fn bit(self) -> u32 {
        1 << (self as u32)
    }

    /// The fields this one is computed from.
    pub fn requires(self) -> &'static [Field] {
        use Field::*;
        match self {
            PackingFraction | MassDensity | ContactStress | AlignmentAngle => &[],
            Velocity => &[MassDensity],
            StrainRate | KineticStress => &[Velocity],
            Stress => &[KineticStress, ContactStress],
            ShearStress | Pressure | NormalStressDifferences => &[Stress],
            FrictionCoefficient => &[ShearStress, Pressure],
            Viscosity => &[ShearStress, StrainRate],
            InertialNumber => &[StrainRate, Pressure],
            ShearBand => &[StrainRate, PackingFraction],
        }
    }
}

/// A set of [`Field`]s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FieldSelection {
    bits: u32,
}

impl FieldSelection {
    /// No field.
    pub const fn empty() -> Self {
        Self { bits: 0 }
    }

    /// Every field.
    pub fn all() -> Self {
        Field::ALL.into_iter().collect()
    }

    /// This selection plus `field`.
    pub fn with(self, field: Field) -> Self {
        Self {
            bits: self.bits | field.bit(),
        }
    }

    /// Whether `field` is in the selection.
    pub fn contains(self, field: Field) -> bool {
        self.bits & field.bit() != 0
    }

    /// The selection closed under [`Field::requires`]: what has to be computed.
    pub fn resolved(self) -> Self {
        let mut out = self;
        loop {
            let mut next = out;
            for f in out.fields() {
                for &r in f.requires() {
                    next = next.with(r);
                }
            }
            if next == out {
                return out;
            }
            out = next;
        }
    }

    /// The fields in the selection, in [`Field::ALL`] order.
    pub fn fields(self) -> impl Iterator<Item = Field> {
        Field::ALL.into_iter().filter(move |f| self.contains(*f))
    }
}

impl FromIterator<Field> for FieldSelection {
    fn from_iter<I: IntoIterator<Item = Field>>(iter: I) -> Self {
        iter.into_iter()
            .fold(FieldSelection::empty(), FieldSelection::with)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selection_pulls_in_what_a_field_needs() {
        let s = FieldSelection::empty()
            .with(Field::InertialNumber)
            .resolved();
        for f in [
            Field::InertialNumber,
            Field::StrainRate,
            Field::Velocity,
            Field::MassDensity,
            Field::Pressure,
            Field::Stress,
            Field::KineticStress,
            Field::ContactStress,
        ] {
            assert!(s.contains(f), "{f:?}");
        }
        assert!(!s.contains(Field::PackingFraction));
        assert!(!s.contains(Field::AlignmentAngle));
        let phi_only = FieldSelection::from_iter([Field::PackingFraction]).resolved();
        assert_eq!(
            phi_only.fields().collect::<Vec<_>>(),
            vec![Field::PackingFraction]
        );
        assert_eq!(FieldSelection::all().fields().count(), Field::ALL.len());
    }
}
