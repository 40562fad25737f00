//! Coarse-grained fields on the y–z grid (paper §IV–V).
//!
//! A [`CoarseGrainer`] turns one state of the simulation into a [`Sample`]: the *primary*
//! quantities, which are plain sums over particles and contacts and therefore average
//! correctly over time. [`CoarseGrainer::derive`] turns (time-averaged) primary quantities into
//! the fields a user looks at. Only the requested fields, and what they need, are computed
//! ([`FieldSelection::resolved`]).
//!
//! # Primary quantities of one sample (cell c of volume V_c, sphere i of volume V_i, mass m_i)
//!
//! * packing fraction `φ_c = Σ_i V_ic / V_c`, with `V_ic` the exact volume of sphere i inside
//!   the cell (the cell spans the periodic x, so this is an exact y–z integral);
//! * mass density `ρ_c = Σ_i w_ic / V_c` with the mass share `w_ic = m_i V_ic / V_i`;
//! * momentum density `(ρv)_c = Σ_i w_ic v_i / V_c`;
//! * kinetic stress `σᵏ_c = Σ_i w_ic (v_i − u_c) ⊗ (v_i − u_c) / V_c`, the velocity
//!   fluctuations about the local mean `u_c = (ρv)_c / ρ_c` *of the same sample*;
//! * contact stress `σᶜ_c = Σ_contacts s_c f ⊗ r / V_c` with f the force on the first sphere
//!   from its partner and r = r_i − r_j the branch vector (minimum image; a periodic-x partner
//!   needs no y–z shift because r already is the short vector), and `s_c` the fraction of the
//!   segment from r_j to r_i, projected on the y–z plane, inside the cell (the path is taken as
//!   r_j → contact point → r_i, which for spheres is the same straight segment). A wall contact
//!   (a plane, or a kinematic sphere, which is not material) uses the segment from the contact
//!   point to the centre and r = centre − contact point.
//!
//! A rigid multisphere body is one particle: `V_ic` is the volume of the *union* of its
//! subspheres inside the cell, exact per cell (the union split into per-subsphere pieces by the
//! radical planes between neighbours, [`crate::analysis::piece`]), its mass share is
//! `m_b V_ic / V_b`; its shares move
//! with the body's centre-of-mass velocity (for the momentum and the kinetic stress); and the
//! branch of its contacts runs from the body's centre of mass to the contact point, so that
//! `Σ f ⊗ (X_a − X_b)` counts what the rigid body transmits internally and the momentum balance
//! holds as for spheres.
//!
//! Sign convention (as MercuryDPM): compression positive, `σ_ab = Σ f_a r_b / V`, so a
//! resting packing has σ_zz > 0 equal to the weight above per area and P > 0.
//!
//! # Derived fields (from the averaged primary quantities)
//!
//! * velocity `v = (ρv)/ρ` (mass-weighted over particles and samples);
//! * strain rate `γ̇ = ½ √((∂_y v_x)² + (∂_z v_x)²)`: the split-bottom convention, i.e. the norm
//!   `√(D_xy² + D_xz²)` of the shear part of the strain-rate tensor `D = ½(∇v + ∇vᵀ)` for a flow
//!   `v_x(y, z)`. Derivatives are central differences of the cell-centred v_x, one-sided where a
//!   neighbour is missing (grid edge or a cell without mass), NaN when both neighbours along an
//!   axis are missing; an axis with a single cell contributes 0. Periodic y wraps;
//! * stress `σ = σᵏ + σᶜ` (full 3 × 3, not symmetrised), shear stress `τ = √(σ_xy² + σ_xz²)`,
//!   pressure `P = tr σ / 3`, friction `μ = τ/P`, viscosity `η = τ/γ̇`, inertial number
//!   `I = γ̇ d_p / √(P/ρ_p)`, normal stress differences `N1 = σxx − σyy`, `N2 = σyy − σzz`,
//!   `N3 = σzz − σxx`;
//! * alignment θx per cell (mean over the rigid bodies whose centre of mass is in it; θx of the
//!   body's long axis, see [`alignment_angle`]), its profile θx(y) (averaged over x and z) and
//!   the global ⟨θx⟩; for a scene of spheres there are no bodies and these are NaN;
//! * shear band: cells with `γ̇ > 0.8 γ̇_max(z)` (the row maximum), among cells dense enough to
//!   be bulk, and the band averages of the other fields; per row the band centre and width
//!   from an erf fit of v_x(y); the surface height h(y) and the depth of its depression at the
//!   band.
//!
//! Values that are undefined (no mass in a cell, P ≤ 0, γ̇ = 0, …) are NaN, which JSON writes
//! as `null`.
//!
//! The work is split by responsibility: [`selection`] says which fields are computed,
//! [`sample`] turns one state into the primary sums, [`derive`] turns averaged sums into fields.

mod derive;
mod sample;
mod selection;

pub use derive::{DeriveSettings, Derived, NamedScalar, NamedValues};
pub use sample::{Sample, SamplingOptions};
pub use selection::{Field, FieldSelection};

use super::grid::Grid;

/// Components of the symmetric kinetic stress, in storage order.
const SYMMETRIC: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// Where each primary quantity lives in a sample's flat value vector: the offset of a block of
/// `components` values per cell, interleaved (component k of cell c at `offset + components·c +
/// k`, so one share touches neighbouring memory), or of single values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Layout {
    cells: usize,
    volume: Option<usize>,
    mass: Option<usize>,
    /// 3 per cell: x, y, z.
    momentum: Option<usize>,
    /// 6 per cell in [`SYMMETRIC`] order.
    kinetic: Option<usize>,
    /// 9 per cell, component (a, b) at 3a + b.
    contact: Option<usize>,
    /// Two blocks of one value per cell (θx sum, body count), then the θx sum and body count of
    /// all bodies (inside the grid or not).
    orientation: Option<usize>,
    len: usize,
}

impl Layout {
    fn new(cells: usize, selection: FieldSelection) -> Self {
        let mut l = Layout {
            cells,
            ..Default::default()
        };
        let mut next = 0;
        let mut take = |wanted: bool, size: usize| {
            wanted.then(|| {
                let at = next;
                next += size;
                at
            })
        };
        l.volume = take(selection.contains(Field::PackingFraction), cells);
        l.mass = take(selection.contains(Field::MassDensity), cells);
        l.momentum = take(selection.contains(Field::Velocity), 3 * cells);
        l.kinetic = take(selection.contains(Field::KineticStress), 6 * cells);
        l.contact = take(selection.contains(Field::ContactStress), 9 * cells);
        l.orientation = take(selection.contains(Field::AlignmentAngle), 2 * cells + 2);
        l.len = next;
        l
    }

    /// Component `k` of `components` per cell of the quantity at `start`, gathered over cells.
    fn component(
        &self,
        values: &[f64],
        start: Option<usize>,
        components: usize,
        k: usize,
    ) -> Option<Vec<f64>> {
        start.map(|s| {
            (0..self.cells)
                .map(|c| values[s + components * c + k])
                .collect()
        })
    }
}

/// Coarse-grains states of the simulation onto a grid.
#[derive(Debug, Clone)]
pub struct CoarseGrainer {
    grid: Grid,
    requested: FieldSelection,
    selection: FieldSelection,
    layout: Layout,
    options: SamplingOptions,
    cell_volume: Vec<f64>,
}

impl CoarseGrainer {
    /// A coarse-grainer computing `requested` and what it needs.
    pub fn new(grid: Grid, requested: FieldSelection, options: SamplingOptions) -> Self {
        let selection = requested.resolved();
        let layout = Layout::new(grid.len(), selection);
        let cell_volume = (0..grid.len()).map(|c| grid.cell_volume(c)).collect();
        Self {
            grid,
            requested,
            selection,
            layout,
            options,
            cell_volume,
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The fields asked for.
    pub fn requested(&self) -> FieldSelection {
        self.requested
    }

    /// The fields computed (the request and what it needs).
    pub fn selection(&self) -> FieldSelection {
        self.selection
    }

    /// Whether samples need the contact list (so a caller can skip building it).
    pub(crate) fn needs_contacts(&self) -> bool {
        self.layout.contact.is_some()
    }

    /// Whether samples use the bodies' axes (θx).
    pub(crate) fn needs_bodies(&self) -> bool {
        self.layout.orientation.is_some()
    }

    /// Length of a sample's flat value vector.
    pub(crate) fn sample_len(&self) -> usize {
        self.layout.len
    }
}
