//! Coarse-grained fields on the y–z grid (DESIGN §4, paper §IV–V).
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
//! Subspheres of a rigid multisphere body: each carries `m_b / Σ_s m_s` of its own volume and
//! mass, so a body with overlapping subspheres counts its true volume and mass once (the share
//! of a cell is then approximate where subspheres overlap, the totals exact); its shares move
//! with the body's centre-of-mass velocity (for the momentum and the kinetic stress); and the
//! branch of its contacts runs from the body's centre of mass to the contact point, so that
//! `Σ f ⊗ (X_a − X_b)` counts what the rigid body transmits internally and the momentum balance
//! holds as for spheres.
//!
//! Sign convention (DESIGN §4, MercuryDPM): compression positive, `σ_ab = Σ f_a r_b / V`, so a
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

use super::band::{fit_erf, surface_height};
use super::grid::{Grid, GridScratch};
use super::orientation::alignment_angle;
use crate::math::{Vec3, add, sub};
use crate::physics::{BodySet, ContactView, SphereState};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// Spheres per parallel task when computing volume shares.
const SPHERES_PER_TASK: usize = 256;
/// Contacts per parallel task when computing segment shares.
const CONTACTS_PER_TASK: usize = 1024;

/// Volume of a sphere of radius `r`, m³.
fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// Shares of a run of items (spheres or contacts), computed by one parallel task: `(cell,
/// share)` pairs item after item, `ends` holding (item, end of its shares).
#[derive(Debug, Default)]
struct ShareRun {
    shares: Vec<(u32, f64)>,
    ends: Vec<(usize, usize)>,
    /// Volume of the spheres (m³) or number of contacts of the run.
    total: f64,
    /// Part of `total` inside the grid.
    inside: f64,
}

/// One leg of a contact's stress path (see [`CoarseGrainer::contact_legs`]).
#[derive(Debug, Clone, Copy)]
struct ContactLeg {
    /// `f ⊗ (to − from)`, component (a, b) at 3a + b, N·m.
    tensor: [f64; 9],
    /// Start of the segment in y–z, m.
    from: [f64; 2],
    /// End of the segment in y–z, m.
    to: [f64; 2],
}

/// Which rigid body each sphere belongs to, for the mass, velocity and centre its shares use.
/// A subsphere carries `body mass / Σ subsphere masses` of its own volume and mass (so
/// overlapping subspheres are not counted twice and a body's shares sum to its true volume and
/// mass), moves with the body's centre-of-mass velocity (rotation is not a streaming velocity),
/// and its contacts reach to the body's centre of mass.
struct Particles<'a> {
    /// Spheres that can be indexed safely in every array used.
    spheres: usize,
    /// Bodies, when their description is consistent with the sphere state.
    bodies: Option<&'a BodySet>,
    /// Body of each sphere (`u32::MAX` for none).
    body_of: Vec<u32>,
    /// Volume and mass scale of each body's subspheres.
    body_scale: Vec<f64>,
}

impl<'a> Particles<'a> {
    fn new(state: &SphereState, bodies: &'a BodySet) -> Self {
        let spheres = state
            .len()
            .min(state.position.len())
            .min(state.radius.len())
            .min(state.velocity.len())
            .min(state.mass.len())
            .min(state.kinematic.len());
        let nb = bodies.len();
        let consistent = nb > 0
            && bodies.first_sphere.len() == nb + 1
            && bodies.first_sphere.windows(2).all(|w| w[0] <= w[1])
            && bodies.first_sphere[nb] <= spheres
            && [
                bodies.velocity.len(),
                bodies.mass.len(),
                bodies.orientation.len(),
            ]
            .iter()
            .all(|&len| len == nb);
        let mut body_of = Vec::new();
        let mut body_scale = Vec::new();
        if consistent {
            body_of = vec![u32::MAX; spheres];
            for b in 0..nb {
                let members = bodies.first_sphere[b]..bodies.first_sphere[b + 1];
                let member_mass: f64 = state.mass[members.clone()].iter().sum();
                body_scale.push(if member_mass > 0.0 {
                    bodies.mass[b] / member_mass
                } else {
                    1.0
                });
                for s in members {
                    body_of[s] = b as u32;
                }
            }
        }
        Self {
            spheres,
            bodies: consistent.then_some(bodies),
            body_of,
            body_scale,
        }
    }

    fn body(&self, i: usize) -> Option<usize> {
        match self.body_of.get(i) {
            Some(&b) if b != u32::MAX => Some(b as usize),
            _ => None,
        }
    }

    /// Scale of sphere i's volume and mass shares.
    fn volume_scale(&self, i: usize) -> f64 {
        self.body(i).map_or(1.0, |b| self.body_scale[b])
    }

    /// Velocity carried by sphere i's shares, m/s.
    fn velocity(&self, state: &SphereState, i: usize) -> Vec3 {
        match (self.body(i), self.bodies) {
            (Some(b), Some(set)) => set.velocity[b],
            _ => state.velocity[i],
        }
    }

    /// From sphere i's centre to its particle's centre (zero for a free sphere), m. Bodies are
    /// kept whole across periodic edges, so this is the short vector.
    fn arm(&self, state: &SphereState, i: usize) -> Vec3 {
        match (self.body(i), self.bodies) {
            (Some(b), Some(set)) => sub(set.position[b], state.position[i]),
            _ => [0.0; 3],
        }
    }
}

impl ShareRun {
    /// Calls `apply(item, its shares)` in order.
    fn for_each(&self, mut apply: impl FnMut(usize, &[(u32, f64)])) {
        let mut from = 0;
        for &(item, to) in &self.ends {
            apply(item, &self.shares[from..to]);
            from = to;
        }
    }
}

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

/// What goes into a sample besides the selection.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SamplingOptions {
    /// Count kinematic spheres (walls made of spheres, driven spheres) as material: their volume
    /// enters φ (they carry no mass) and contacts with them use the full branch vector. Default
    /// false: they are boundaries, like planes.
    pub kinematic_as_material: bool,
}

/// The primary quantities of one state of the simulation (see the module documentation), plus
/// conservation diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Simulated time of the state, s.
    pub time: f64,
    /// Volume of the spheres that were coarse-grained, m³.
    pub solid_volume: f64,
    /// Part of it inside the grid, m³ (equal to `solid_volume` to round-off when the grid
    /// covers every sphere).
    pub solid_volume_in_grid: f64,
    /// Contacts coarse-grained.
    pub contacts: usize,
    /// Sum over those contacts of the fraction of their segment inside the grid (equal to
    /// `contacts` to round-off when the grid covers every contact).
    pub contact_weight_in_grid: f64,
    /// Bodies with an axis that entered θx.
    pub bodies: usize,
    /// Flat primary values (layout private to the coarse-grainer that made it).
    #[serde(skip)]
    pub(crate) values: Vec<f64>,
}

impl Sample {
    /// The flat primary values, for averaging.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

/// Constants the derived fields need.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DeriveSettings {
    /// Particle diameter d_p in the inertial number, m (volume-equivalent for multisphere bodies).
    pub particle_diameter: f64,
    /// Particle (material) density ρ_p in the inertial number, kg/m³.
    pub particle_density: f64,
    /// Band cells have γ̇ above this fraction of the row maximum γ̇_max(z) (paper: 0.8).
    pub band_strain_rate_fraction: f64,
    /// Cells with a packing fraction below this are not bulk: they neither set γ̇_max(z) nor join
    /// the band or the outside-band averages (keeps the dilute surface layer out), 1.
    pub bulk_min_packing_fraction: f64,
}

impl DeriveSettings {
    /// Default band settings (fraction 0.8, bulk φ ≥ 0.3) with d_p and ρ_p of the mobile
    /// particles: ρ_p = mass / volume of the mobile spheres, d_p the mean over particles of the
    /// diameter of free spheres and the volume-equivalent diameter `(6 m_b / (π ρ_p))^(1/3)` of
    /// rigid bodies. NaN when there is no mobile particle.
    pub fn for_particles(state: &SphereState, bodies: &BodySet) -> Self {
        let particles = Particles::new(state, bodies);
        let (mut mass, mut volume) = (0.0, 0.0);
        for i in 0..particles.spheres {
            if !state.kinematic[i] {
                mass += state.mass[i];
                volume += sphere_volume(state.radius[i]);
            }
        }
        let density = if volume > 0.0 {
            mass / volume
        } else {
            f64::NAN
        };
        let (mut count, mut diameters) = (0usize, 0.0);
        for i in 0..particles.spheres {
            if !state.kinematic[i] && particles.body(i).is_none() {
                count += 1;
                diameters += 2.0 * state.radius[i];
            }
        }
        if let Some(set) = particles.bodies {
            for &m in &set.mass {
                count += 1;
                diameters += (6.0 * m / (PI * density)).cbrt();
            }
        }
        Self {
            particle_diameter: if count > 0 {
                diameters / count as f64
            } else {
                f64::NAN
            },
            particle_density: density,
            band_strain_rate_fraction: 0.8,
            bulk_min_packing_fraction: 0.3,
        }
    }
}

/// One derived field over the grid cells (index `iz * ny + iy`) or over y (profiles).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedValues {
    /// Name, e.g. `stress_xz`.
    pub name: &'static str,
    /// SI unit, `1` for dimensionless.
    pub unit: &'static str,
    /// One value per cell (or per y cell for a profile).
    pub values: Vec<f64>,
}

/// One derived scalar (a headline number).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedScalar {
    /// Name, e.g. `friction_coefficient_band`.
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// Value.
    pub value: f64,
}

/// Derived fields of one set of primary values.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Derived {
    /// Fields over the cells.
    pub cell_fields: Vec<NamedValues>,
    /// Profiles over the y cells (one value per column).
    pub y_profiles: Vec<NamedValues>,
    /// Profiles over the z cells (one value per row).
    pub z_profiles: Vec<NamedValues>,
    /// Headline scalars.
    pub scalars: Vec<NamedScalar>,
}

impl Derived {
    /// The cell field called `name`.
    pub fn cell_field(&self, name: &str) -> Option<&[f64]> {
        self.cell_fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| &f.values[..])
    }

    /// The y profile called `name`.
    pub fn y_profile(&self, name: &str) -> Option<&[f64]> {
        self.y_profiles
            .iter()
            .find(|f| f.name == name)
            .map(|f| &f.values[..])
    }

    /// The z profile called `name`.
    pub fn z_profile(&self, name: &str) -> Option<&[f64]> {
        self.z_profiles
            .iter()
            .find(|f| f.name == name)
            .map(|f| &f.values[..])
    }

    /// The scalar called `name`.
    pub fn scalar(&self, name: &str) -> Option<f64> {
        self.scalars
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.value)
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
    pub fn needs_contacts(&self) -> bool {
        self.layout.contact.is_some()
    }

    /// Whether samples use the bodies' axes (θx).
    pub fn needs_bodies(&self) -> bool {
        self.layout.orientation.is_some()
    }

    /// Length of a sample's flat value vector.
    pub fn sample_len(&self) -> usize {
        self.layout.len
    }

    /// Whether sphere `i` is a boundary rather than material.
    fn is_boundary(&self, state: &SphereState, i: usize) -> bool {
        state.kinematic.get(i).copied().unwrap_or(true) && !self.options.kinematic_as_material
    }

    /// Coarse-grain one state: spheres from `state`, the rigid bodies their subspheres belong to
    /// from `bodies` (empty for a scene of spheres), contacts from `contacts` (ignored unless a
    /// stress is selected). Time in s.
    pub fn sample(
        &self,
        time: f64,
        state: &SphereState,
        bodies: &BodySet,
        contacts: &[ContactView],
    ) -> Sample {
        let mut sample = Sample {
            time,
            solid_volume: 0.0,
            solid_volume_in_grid: 0.0,
            contacts: 0,
            contact_weight_in_grid: 0.0,
            bodies: 0,
            values: vec![0.0; self.layout.len],
        };
        let particles = Particles::new(state, bodies);
        self.sample_spheres(state, &particles, &mut sample);
        if self.needs_contacts() {
            self.sample_contacts(state, &particles, contacts, &mut sample);
        }
        if self.needs_bodies() {
            self.sample_bodies(&particles, &mut sample);
        }
        // Sums → densities.
        let per_cell = [
            (self.layout.volume, 1),
            (self.layout.mass, 1),
            (self.layout.momentum, 3),
            (self.layout.kinetic, 6),
            (self.layout.contact, 9),
        ];
        for (start, components) in per_cell {
            if let Some(s) = start {
                let block = &mut sample.values[s..s + components * self.layout.cells];
                for (chunk, volume) in block.chunks_exact_mut(components).zip(&self.cell_volume) {
                    chunk.iter_mut().for_each(|v| *v /= volume);
                }
            }
        }
        sample
    }

    /// Volume, mass, momentum and kinetic-stress sums of the material spheres. The exact shares
    /// (the expensive part) are computed in parallel over fixed runs of spheres and applied in
    /// sphere order, so the result does not depend on the number of threads.
    fn sample_spheres(&self, state: &SphereState, particles: &Particles, sample: &mut Sample) {
        let l = self.layout;
        if l.volume.is_none() && l.mass.is_none() {
            return;
        }
        let n = particles.spheres;
        let material: Vec<usize> = (0..n)
            .filter(|&i| !self.is_boundary(state, i) && sphere_volume(state.radius[i]) > 0.0)
            .collect();
        let grid = &self.grid;
        let runs: Vec<ShareRun> = material
            .par_chunks(SPHERES_PER_TASK)
            .map(|chunk| {
                let mut scratch = GridScratch::new();
                let mut run = ShareRun::default();
                for &i in chunk {
                    let (p, r) = (state.position[i], state.radius[i]);
                    let scale = particles.volume_scale(i);
                    run.total += scale * sphere_volume(r);
                    let shares = &mut run.shares;
                    let inside = grid.sphere_shares(r, p[1], p[2], &mut scratch, |c, v| {
                        shares.push((c as u32, scale * v));
                    });
                    run.inside += scale * inside;
                    run.ends.push((i, run.shares.len()));
                }
                run
            })
            .collect();
        let values = &mut sample.values;
        for run in &runs {
            sample.solid_volume += run.total;
            sample.solid_volume_in_grid += run.inside;
            run.for_each(|i, shares| {
                // Mass per (scaled) volume: the sphere's density.
                let density = state.mass[i] / sphere_volume(state.radius[i]);
                let v = particles.velocity(state, i);
                for &(c, vol) in shares {
                    let c = c as usize;
                    if let Some(s) = l.volume {
                        values[s + c] += vol;
                    }
                    let w = density * vol;
                    if let Some(s) = l.mass {
                        values[s + c] += w;
                    }
                    if let Some(s) = l.momentum {
                        for a in 0..3 {
                            values[s + 3 * c + a] += w * v[a];
                        }
                    }
                }
            });
        }
        let (Some(kin), Some(mass), Some(mom)) = (l.kinetic, l.mass, l.momentum) else {
            return;
        };
        // Second pass: fluctuations about this sample's local mean velocity.
        for run in &runs {
            run.for_each(|i, shares| {
                let density = state.mass[i] / sphere_volume(state.radius[i]);
                let v = particles.velocity(state, i);
                for &(c, vol) in shares {
                    let c = c as usize;
                    let m = values[mass + c];
                    if m.is_nan() || m <= 0.0 {
                        continue;
                    }
                    let mut dv = [0.0; 3];
                    for a in 0..3 {
                        dv[a] = v[a] - values[mom + 3 * c + a] / m;
                    }
                    let w = density * vol;
                    for (k, &(a, b)) in SYMMETRIC.iter().enumerate() {
                        values[kin + 6 * c + k] += w * dv[a] * dv[b];
                    }
                }
            });
        }
    }

    /// The legs of one contact: up to two (tensor `f ⊗ leg`, segment start, segment end in
    /// y–z), from the partner's particle centre to the contact point and from there to the
    /// sphere's particle centre (one leg for a boundary partner). For two free spheres the two
    /// legs lie on the line of centres and are merged into the one segment r_j → r_i carrying
    /// `f ⊗ (r_i − r_j)`; for subspheres of rigid
    /// bodies the centres are the bodies' centres of mass, so the stress includes what the body
    /// transmits internally. `None` for a contact between two boundaries or with bad indices.
    fn contact_legs(
        &self,
        state: &SphereState,
        particles: &Particles,
        c: &ContactView,
    ) -> Option<[Option<ContactLeg>; 2]> {
        let n = particles.spheres;
        let i = c.sphere;
        if i >= n {
            return None;
        }
        let pi = state.position[i];
        let point = c.point;
        let negated = [-c.force[0], -c.force[1], -c.force[2]];
        // (force on the material particle, its centre, the other centre if it is material too)
        let (force, centre, other): (Vec3, Vec3, Option<Vec3>) = match c.partner {
            None => (c.force, add(pi, particles.arm(state, i)), None),
            Some(j) if j < n => {
                // Partner's image next to sphere i.
                let pj = sub(pi, c.branch);
                let ci = add(pi, particles.arm(state, i));
                let cj = add(pj, particles.arm(state, j));
                match (self.is_boundary(state, i), self.is_boundary(state, j)) {
                    (false, false) => (c.force, ci, Some(cj)),
                    (false, true) => (c.force, ci, None),
                    (true, false) => (negated, cj, None),
                    (true, true) => return None,
                }
            }
            Some(_) => return None,
        };
        let leg = |from: Vec3, to: Vec3| {
            let arm = sub(to, from);
            let mut tensor = [0.0; 9];
            for a in 0..3 {
                for b in 0..3 {
                    tensor[3 * a + b] = force[a] * arm[b];
                }
            }
            tensor.iter().all(|t| t.is_finite()).then_some(ContactLeg {
                tensor,
                from: [from[1], from[2]],
                to: [to[1], to[2]],
            })
        };
        // Two free spheres: the contact point lies on the line of centres, so the two legs make
        // one straight segment; share it in one go (half the clipping work, same result).
        let collinear = matches!(c.partner, Some(j) if particles.body(i).is_none()
            && particles.body(j).is_none())
            && other.is_some();
        if collinear {
            return other.and_then(|o| leg(o, centre)).map(|l| [Some(l), None]);
        }
        let inner = leg(point, centre);
        let outer = other.and_then(|o| leg(o, point));
        if inner.is_none() || (other.is_some() && outer.is_none()) {
            return None;
        }
        Some([inner, outer])
    }

    /// Contact-stress sums: the segment shares in parallel over fixed runs of contacts, applied
    /// in contact order.
    fn sample_contacts(
        &self,
        state: &SphereState,
        particles: &Particles,
        contacts: &[ContactView],
        sample: &mut Sample,
    ) {
        let Some(start) = self.layout.contact else {
            return;
        };
        let grid = &self.grid;
        let runs: Vec<(Vec<[f64; 9]>, ShareRun)> = contacts
            .par_chunks(CONTACTS_PER_TASK)
            .map(|chunk| {
                let mut tensors = Vec::with_capacity(2 * chunk.len());
                let mut run = ShareRun::default();
                for c in chunk {
                    let Some(legs) = self.contact_legs(state, particles, c) else {
                        continue;
                    };
                    run.total += 1.0;
                    let mut length_in_grid = 0.0;
                    let mut length = 0.0;
                    for leg in legs.into_iter().flatten() {
                        let shares = &mut run.shares;
                        let inside = grid.segment_shares(leg.from, leg.to, |cell, f| {
                            shares.push((cell as u32, f));
                        });
                        let l = (leg.to[0] - leg.from[0]).hypot(leg.to[1] - leg.from[1]);
                        length += l;
                        length_in_grid += inside * l;
                        run.ends.push((tensors.len(), run.shares.len()));
                        tensors.push(leg.tensor);
                    }
                    // Fraction of the contact's y–z path inside the grid (1 for a path of zero
                    // projected length inside it).
                    run.inside += if length > 0.0 {
                        length_in_grid / length
                    } else {
                        1.0
                    };
                }
                (tensors, run)
            })
            .collect();
        let values = &mut sample.values;
        for (tensors, run) in &runs {
            sample.contacts += run.total as usize;
            sample.contact_weight_in_grid += run.inside;
            run.for_each(|k, shares| {
                let t = &tensors[k];
                for &(c, fraction) in shares {
                    let at = start + 9 * c as usize;
                    for (v, tk) in values[at..at + 9].iter_mut().zip(t) {
                        *v += fraction * tk;
                    }
                }
            });
        }
    }

    /// θx sums of the rigid bodies, per cell of their centre of mass and in total.
    fn sample_bodies(&self, particles: &Particles, sample: &mut Sample) {
        let Some(start) = self.layout.orientation else {
            return;
        };
        let cells = self.layout.cells;
        let Some(bodies) = particles.bodies else {
            return;
        };
        for b in 0..bodies.len() {
            let Some(theta) = alignment_angle(bodies.axis(b)) else {
                continue;
            };
            sample.bodies += 1;
            sample.values[start + 2 * cells] += theta;
            sample.values[start + 2 * cells + 1] += 1.0;
            let x = bodies.position[b];
            if let Some(c) = self.grid.locate(x[1], x[2]) {
                sample.values[start + c] += theta;
                sample.values[start + cells + c] += 1.0;
            }
        }
    }

    /// The derived fields of primary values `values` (one sample's, or a time average of
    /// samples of this coarse-grainer). Returns an empty result if `values` has the wrong length.
    pub fn derive(&self, values: &[f64], settings: &DeriveSettings) -> Derived {
        let mut out = Derived::default();
        let l = &self.layout;
        if values.len() != l.len {
            return out;
        }
        let sel = self.selection;
        let cells = l.cells;
        let component = |start: Option<usize>, n: usize, k: usize| l.component(values, start, n, k);
        let mut push = |name: &'static str, unit: &'static str, v: Vec<f64>| {
            out.cell_fields.push(NamedValues {
                name,
                unit,
                values: v,
            })
        };

        let phi = component(l.volume, 1, 0);
        if let Some(phi) = &phi {
            push("packing_fraction", "1", phi.clone());
        }
        let rho = component(l.mass, 1, 0);
        if let Some(rho) = &rho {
            push("mass_density", "kg/m^3", rho.clone());
        }
        let mut velocity: Option<[Vec<f64>; 3]> = None;
        if let (Some(rho), Some(_)) = (&rho, l.momentum) {
            let v = [0, 1, 2].map(|a| {
                let mom = component(l.momentum, 3, a).unwrap_or_default();
                rho.iter()
                    .zip(&mom)
                    .map(|(&m, &p)| if m > 0.0 { p / m } else { f64::NAN })
                    .collect::<Vec<f64>>()
            });
            for (a, name) in ["velocity_x", "velocity_y", "velocity_z"]
                .into_iter()
                .enumerate()
            {
                push(name, "m/s", v[a].clone());
            }
            velocity = Some(v);
        }
        let strain_rate = match (&velocity, sel.contains(Field::StrainRate)) {
            (Some(v), true) => {
                let g = strain_rate(&self.grid, &v[0]);
                push("strain_rate", "1/s", g.clone());
                Some(g)
            }
            _ => None,
        };
        let kinetic: Option<Vec<Vec<f64>>> = (0..6)
            .map(|k| component(l.kinetic, 6, k))
            .collect::<Option<_>>();
        if let Some(kin) = &kinetic {
            for (k, name) in KINETIC_NAMES.into_iter().enumerate() {
                push(name, "Pa", kin[k].clone());
            }
        }
        let contact: Option<Vec<Vec<f64>>> = (0..9)
            .map(|k| component(l.contact, 9, k))
            .collect::<Option<_>>();
        if let Some(con) = &contact {
            for (k, c) in con.iter().enumerate() {
                push(CONTACT_NAMES[k], "Pa", c.clone());
            }
        }
        // Total stress, component (a, b) at 3a + b.
        let stress: Option<Vec<Vec<f64>>> = match (&kinetic, &contact, sel.contains(Field::Stress))
        {
            (Some(kin), Some(con), true) => Some(
                (0..9)
                    .map(|k| {
                        let (a, b) = (k / 3, k % 3);
                        let s = SYMMETRIC
                            .iter()
                            .position(|&(p, q)| (p, q) == (a.min(b), a.max(b)))
                            .unwrap_or(0);
                        con[k].iter().zip(&kin[s]).map(|(c, k)| c + k).collect()
                    })
                    .collect(),
            ),
            _ => None,
        };
        if let Some(st) = &stress {
            for (k, s) in st.iter().enumerate() {
                push(STRESS_NAMES[k], "Pa", s.clone());
            }
        }
        let map = |f: &dyn Fn(usize) -> f64| (0..cells).map(f).collect::<Vec<f64>>();
        let mut shear = None;
        let mut pressure = None;
        if let Some(st) = &stress {
            let s = |a: usize, b: usize, c: usize| st[3 * a + b][c];
            if sel.contains(Field::ShearStress) {
                let t = map(&|c| s(0, 1, c).hypot(s(0, 2, c)));
                push("shear_stress", "Pa", t.clone());
                shear = Some(t);
            }
            if sel.contains(Field::Pressure) {
                let p = map(&|c| (s(0, 0, c) + s(1, 1, c) + s(2, 2, c)) / 3.0);
                push("pressure", "Pa", p.clone());
                pressure = Some(p);
            }
            if sel.contains(Field::NormalStressDifferences) {
                push("n1", "Pa", map(&|c| s(0, 0, c) - s(1, 1, c)));
                push("n2", "Pa", map(&|c| s(1, 1, c) - s(2, 2, c)));
                push("n3", "Pa", map(&|c| s(2, 2, c) - s(0, 0, c)));
            }
        }
        if let (Some(t), Some(p), true) =
            (&shear, &pressure, sel.contains(Field::FrictionCoefficient))
        {
            push(
                "friction_coefficient",
                "1",
                map(&|c| if p[c] > 0.0 { t[c] / p[c] } else { f64::NAN }),
            );
        }
        if let (Some(t), Some(g), true) = (&shear, &strain_rate, sel.contains(Field::Viscosity)) {
            push(
                "viscosity",
                "Pa s",
                map(&|c| if g[c] > 0.0 { t[c] / g[c] } else { f64::NAN }),
            );
        }
        if let (Some(p), Some(g), true) =
            (&pressure, &strain_rate, sel.contains(Field::InertialNumber))
        {
            let (d, rho_p) = (settings.particle_diameter, settings.particle_density);
            push(
                "inertial_number",
                "1",
                map(&|c| {
                    if p[c] > 0.0 {
                        g[c] * d / (p[c] / rho_p).sqrt()
                    } else {
                        f64::NAN
                    }
                }),
            );
        }
        if let Some(o) = l.orientation {
            let theta_sum = &values[o..o + cells];
            let count = &values[o + cells..o + 2 * cells];
            push(
                "theta_x",
                "rad",
                map(&|c| {
                    if count[c] > 0.0 {
                        theta_sum[c] / count[c]
                    } else {
                        f64::NAN
                    }
                }),
            );
            let (ny, nz) = (self.grid.ny(), self.grid.nz());
            let profile = (0..ny)
                .map(|iy| {
                    let (mut s, mut n) = (0.0, 0.0);
                    for iz in 0..nz {
                        let c = self.grid.index(iy, iz);
                        s += theta_sum[c];
                        n += count[c];
                    }
                    if n > 0.0 { s / n } else { f64::NAN }
                })
                .collect();
            out.y_profiles.push(NamedValues {
                name: "theta_x_profile",
                unit: "rad",
                values: profile,
            });
            let (total, n) = (values[o + 2 * cells], values[o + 2 * cells + 1]);
            out.scalars.push(NamedScalar {
                name: "theta_x_mean",
                unit: "rad",
                value: if n > 0.0 { total / n } else { f64::NAN },
            });
        }
        if let (Some(g), Some(phi), true) = (&strain_rate, &phi, sel.contains(Field::ShearBand)) {
            let band = band_mask(&self.grid, g, phi, settings);
            out.cell_fields.push(NamedValues {
                name: "shear_band",
                unit: "1",
                values: band.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect(),
            });
            let bulk: Vec<bool> = phi
                .iter()
                .map(|&f| f >= settings.bulk_min_packing_fraction)
                .collect();
            let mut band_scalars = Vec::new();
            for f in &out.cell_fields {
                if let Some(name) = band_average_name(f.name) {
                    band_scalars.push(NamedScalar {
                        name,
                        unit: f.unit,
                        value: masked_mean(&f.values, |c| band[c]),
                    });
                }
            }
            band_scalars.push(NamedScalar {
                name: "packing_fraction_outside_band",
                unit: "1",
                value: masked_mean(phi, |c| bulk[c] && !band[c]),
            });
            band_scalars.push(NamedScalar {
                name: "band_cell_fraction",
                unit: "1",
                value: {
                    let n_bulk = bulk.iter().filter(|b| **b).count();
                    let n_band = band.iter().filter(|b| **b).count();
                    if n_bulk > 0 {
                        n_band as f64 / n_bulk as f64
                    } else {
                        f64::NAN
                    }
                },
            });
            if let Some(o) = l.orientation {
                // Body-weighted θx inside and outside the band.
                let (theta_sum, count) = (&values[o..o + cells], &values[o + cells..o + 2 * cells]);
                let weighted = |inside: bool| {
                    let (mut s, mut n) = (0.0, 0.0);
                    for c in 0..cells {
                        if band[c] == inside && (inside || bulk[c]) {
                            s += theta_sum[c];
                            n += count[c];
                        }
                    }
                    if n > 0.0 { s / n } else { f64::NAN }
                };
                band_scalars.push(NamedScalar {
                    name: "theta_x_band",
                    unit: "rad",
                    value: weighted(true),
                });
                band_scalars.push(NamedScalar {
                    name: "theta_x_outside_band",
                    unit: "rad",
                    value: weighted(false),
                });
            }
            out.scalars.extend(band_scalars);
            if let Some(v) = &velocity {
                self.band_geometry(&mut out, &v[0], phi, &band, &bulk, settings);
            }
        }
        out
    }

    /// Band centre and width per row from erf fits of v_x(y) over the bulk cells, the surface
    /// height h(y) (where φ falls to half the mean bulk φ) and the depth of the surface
    /// depression at the band: the mean h of the columns whose top bulk cell is outside the band
    /// minus h at the band centre of the highest row with a fit.
    fn band_geometry(
        &self,
        out: &mut Derived,
        vx: &[f64],
        phi: &[f64],
        band: &[bool],
        bulk: &[bool],
        settings: &DeriveSettings,
    ) {
        let g = &self.grid;
        let (ny, nz) = (g.ny(), g.nz());
        let (yc, zc) = (g.y_centres(), g.z_centres());
        let mut centre = vec![f64::NAN; nz];
        let mut width = vec![f64::NAN; nz];
        for iz in 0..nz {
            let points: Vec<(f64, f64)> = (0..ny)
                .map(|iy| (iy, g.index(iy, iz)))
                .filter(|&(_, c)| bulk[c])
                .map(|(iy, c)| (yc[iy], vx[c]))
                .collect();
            if let Some(fit) = fit_erf(&points) {
                centre[iz] = fit.centre;
                width[iz] = fit.width;
            }
        }
        out.z_profiles.push(NamedValues {
            name: "band_centre",
            unit: "m",
            values: centre.clone(),
        });
        out.z_profiles.push(NamedValues {
            name: "band_width",
            unit: "m",
            values: width,
        });
        let bulk_phi = masked_mean(phi, |c| bulk[c]);
        let level = 0.5 * bulk_phi.max(settings.bulk_min_packing_fraction);
        let mut heights = vec![f64::NAN; ny];
        let mut outside = (0.0, 0usize);
        for (iy, h) in heights.iter_mut().enumerate() {
            let column: Vec<f64> = (0..nz).map(|iz| phi[g.index(iy, iz)]).collect();
            if let Some(top) = surface_height(&zc, &column, level) {
                *h = top;
                let top_bulk = (0..nz).rev().map(|iz| g.index(iy, iz)).find(|&c| bulk[c]);
                if top_bulk.is_some_and(|c| !band[c]) {
                    outside.0 += top;
                    outside.1 += 1;
                }
            }
        }
        // h at the band centre where the band meets the surface.
        let at_band = centre
            .iter()
            .rev()
            .find(|c| c.is_finite())
            .and_then(|&y| g.locate(y, zc[0]))
            .map(|cell| heights[g.cell(cell).0]);
        let depression = match at_band {
            Some(h) if outside.1 > 0 => outside.0 / outside.1 as f64 - h,
            _ => f64::NAN,
        };
        out.y_profiles.push(NamedValues {
            name: "surface_height",
            unit: "m",
            values: heights,
        });
        out.scalars.push(NamedScalar {
            name: "surface_depression_band",
            unit: "m",
            value: depression,
        });
    }
}

const KINETIC_NAMES: [&str; 6] = [
    "kinetic_stress_xx",
    "kinetic_stress_yy",
    "kinetic_stress_zz",
    "kinetic_stress_xy",
    "kinetic_stress_xz",
    "kinetic_stress_yz",
];

const CONTACT_NAMES: [&str; 9] = [
    "contact_stress_xx",
    "contact_stress_xy",
    "contact_stress_xz",
    "contact_stress_yx",
    "contact_stress_yy",
    "contact_stress_yz",
    "contact_stress_zx",
    "contact_stress_zy",
    "contact_stress_zz",
];

const STRESS_NAMES: [&str; 9] = [
    "stress_xx",
    "stress_xy",
    "stress_xz",
    "stress_yx",
    "stress_yy",
    "stress_yz",
    "stress_zx",
    "stress_zy",
    "stress_zz",
];

/// Name of the band average of a cell field, for the fields the paper reports over band cells.
fn band_average_name(field: &str) -> Option<&'static str> {
    Some(match field {
        "packing_fraction" => "packing_fraction_band",
        "shear_stress" => "shear_stress_band",
        "pressure" => "pressure_band",
        "friction_coefficient" => "friction_coefficient_band",
        "viscosity" => "viscosity_band",
        "inertial_number" => "inertial_number_band",
        "n1" => "n1_band",
        "n2" => "n2_band",
        "n3" => "n3_band",
        "strain_rate" => "strain_rate_band",
        _ => return None,
    })
}

/// Mean of the finite values of the cells where `keep` holds; NaN if there is none.
fn masked_mean(values: &[f64], keep: impl Fn(usize) -> bool) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (c, &v) in values.iter().enumerate() {
        if keep(c) && v.is_finite() {
            s += v;
            n += 1;
        }
    }
    if n > 0 { s / n as f64 } else { f64::NAN }
}

/// Band cells: bulk cells (φ ≥ the bulk minimum) whose γ̇ exceeds the band fraction of the
/// largest bulk γ̇ of their row (constant z).
fn band_mask(grid: &Grid, strain_rate: &[f64], phi: &[f64], s: &DeriveSettings) -> Vec<bool> {
    let (ny, nz) = (grid.ny(), grid.nz());
    let mut band = vec![false; grid.len()];
    let bulk = |c: usize| phi[c] >= s.bulk_min_packing_fraction && strain_rate[c].is_finite();
    for iz in 0..nz {
        let row = (0..ny).map(|iy| grid.index(iy, iz));
        let max = row
            .clone()
            .filter(|&c| bulk(c))
            .map(|c| strain_rate[c])
            .fold(0.0, f64::max);
        if max > 0.0 {
            for c in row {
                band[c] = bulk(c) && strain_rate[c] > s.band_strain_rate_fraction * max;
            }
        }
    }
    band
}

/// γ̇ = ½ √((∂_y v_x)² + (∂_z v_x)²) on the cell centres (see the module documentation for the
/// finite differences).
fn strain_rate(grid: &Grid, vx: &[f64]) -> Vec<f64> {
    let (ny, nz) = (grid.ny(), grid.nz());
    let yc = grid.y_centres();
    let zc = grid.z_centres();
    let period = grid.y_period();
    let mut out = vec![f64::NAN; grid.len()];
    for iz in 0..nz {
        for iy in 0..ny {
            let c = grid.index(iy, iz);
            if !vx[c].is_finite() {
                continue;
            }
            // Neighbours along y (wrapping if periodic) with their signed distance.
            let y_neighbour = |step: isize| -> Option<(f64, f64)> {
                let j = iy as isize + step;
                let (j, shift) = if j < 0 {
                    if !grid.y_periodic {
                        return None;
                    }
                    (j + ny as isize, -period)
                } else if j >= ny as isize {
                    if !grid.y_periodic {
                        return None;
                    }
                    (j - ny as isize, period)
                } else {
                    (j, 0.0)
                };
                let j = j as usize;
                let v = vx[grid.index(j, iz)];
                (v.is_finite() && j != iy).then(|| (yc[j] + shift - yc[iy], v))
            };
            let z_neighbour = |step: isize| -> Option<(f64, f64)> {
                let k = iz as isize + step;
                if k < 0 || k >= nz as isize {
                    return None;
                }
                let k = k as usize;
                let v = vx[grid.index(iy, k)];
                v.is_finite().then(|| (zc[k] - zc[iz], v))
            };
            let dy = if ny > 1 {
                derivative(vx[c], y_neighbour(-1), y_neighbour(1))
            } else {
                0.0
            };
            let dz = if nz > 1 {
                derivative(vx[c], z_neighbour(-1), z_neighbour(1))
            } else {
                0.0
            };
            out[c] = 0.5 * dy.hypot(dz);
        }
    }
    out
}

/// Derivative at a point of value `centre` from neighbours (signed distance, value): central
/// when both exist, one-sided when one does, NaN when none does.
fn derivative(centre: f64, below: Option<(f64, f64)>, above: Option<(f64, f64)>) -> f64 {
    match (below, above) {
        (Some((hb, vb)), Some((ha, va))) => (va - vb) / (ha - hb),
        (Some((hb, vb)), None) => (centre - vb) / -hb,
        (None, Some((ha, va))) => (va - centre) / ha,
        (None, None) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::grid::GridSpec;

    fn grid(ny: usize, nz: usize, y_periodic: bool) -> Grid {
        GridSpec {
            x_length: 1.0,
            y_range: [0.0, ny as f64 * 0.1],
            z_range: [0.0, nz as f64 * 0.1],
            cell_size: [0.1, 0.1],
            y_periodic,
        }
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
    }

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

    #[test]
    fn strain_rate_of_a_linear_shear_is_exact_and_handles_gaps() {
        // v_x = a y + b z on a 5 × 5 grid: γ̇ = ½ √(a² + b²) everywhere (central and one-sided
        // differences are exact for a linear field).
        let g = grid(5, 5, false);
        let (a, b) = (3.0, -4.0);
        let (yc, zc) = (g.y_centres(), g.z_centres());
        let mut vx: Vec<f64> = (0..g.len())
            .map(|c| {
                let (iy, iz) = g.cell(c);
                a * yc[iy] + b * zc[iz]
            })
            .collect();
        let rate = strain_rate(&g, &vx);
        for r in &rate {
            assert!((r - 2.5).abs() < 1e-12, "{r}");
        }
        // An empty cell (no mass) gets NaN and its neighbours switch to one-sided differences.
        let hole = g.index(2, 2);
        vx[hole] = f64::NAN;
        let rate = strain_rate(&g, &vx);
        assert!(rate[hole].is_nan());
        for (c, r) in rate.iter().enumerate() {
            if c != hole {
                assert!((r - 2.5).abs() < 1e-12, "cell {c}: {r}");
            }
        }
        // An isolated cell has no derivative.
        let g1 = grid(3, 1, false);
        let rate = strain_rate(&g1, &[f64::NAN, 1.0, f64::NAN]);
        assert!(rate[1].is_nan());
        // A single column: only ∂_z counts.
        let col = grid(1, 3, false);
        let rate = strain_rate(&col, &[0.0, 0.2, 0.4]);
        assert!(rate.iter().all(|r| (r - 1.0).abs() < 1e-12), "{rate:?}");
    }

    #[test]
    fn periodic_strain_rate_wraps_around() {
        // v_x = sin(2π y / L) sampled on a periodic grid: the central difference across the
        // periodic edge matches the interior formula.
        let g = grid(8, 1, true);
        let l = g.y_period();
        let yc = g.y_centres();
        let vx: Vec<f64> = yc.iter().map(|y| (2.0 * PI * y / l).sin()).collect();
        let rate = strain_rate(&g, &vx);
        let h = 0.1;
        for (iy, r) in rate.iter().enumerate() {
            let exact = 0.5
                * ((2.0 * PI * (yc[iy] + h) / l).sin() - (2.0 * PI * (yc[iy] - h) / l).sin()).abs()
                / (2.0 * h);
            assert!((r - exact).abs() < 1e-12, "{iy}: {r} vs {exact}");
        }
    }

    #[test]
    fn derived_stress_quantities_follow_their_definitions() {
        // One cell, contact stress only set by hand through a sample's values.
        let g = grid(1, 1, false);
        let grainer = CoarseGrainer::new(g, FieldSelection::all(), SamplingOptions::default());
        let l = grainer.layout;
        let mut values = vec![0.0; l.len];
        let sigma = [[5.0, 1.0, 2.0], [1.0, 4.0, 0.5], [2.0, 0.5, 3.0]];
        let contact = l.contact.unwrap_or(0);
        for a in 0..3 {
            for b in 0..3 {
                values[contact + 3 * a + b] = sigma[a][b];
            }
        }
        values[l.mass.unwrap_or(0)] = 500.0;
        values[l.volume.unwrap_or(0)] = 0.6;
        let settings = DeriveSettings {
            particle_diameter: 0.01,
            particle_density: 1000.0,
            band_strain_rate_fraction: 0.8,
            bulk_min_packing_fraction: 0.3,
        };
        let d = grainer.derive(&values, &settings);
        let get = |n: &str| d.cell_field(n).map(|v| v[0]).unwrap_or(f64::NAN);
        let tau = 5f64.sqrt();
        assert!((get("shear_stress") - tau).abs() < 1e-12);
        assert!((get("pressure") - 4.0).abs() < 1e-12);
        assert!((get("friction_coefficient") - tau / 4.0).abs() < 1e-12);
        assert_eq!(get("n1"), 1.0);
        assert_eq!(get("n2"), 1.0);
        assert_eq!(get("n3"), -2.0);
        assert_eq!(get("stress_xz"), 2.0);
        assert_eq!(get("packing_fraction"), 0.6);
        // No velocity gradient on one cell: γ̇ = 0, so η is undefined and I = 0.
        assert_eq!(get("strain_rate"), 0.0);
        assert!(get("viscosity").is_nan());
        assert_eq!(get("inertial_number"), 0.0);
        // Wrong length: nothing, no panic.
        assert!(
            grainer
                .derive(&values[1..], &settings)
                .cell_fields
                .is_empty()
        );
    }
}
