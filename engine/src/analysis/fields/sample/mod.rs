//! One state of the simulation coarse-grained into the primary sums of a [`Sample`]: exact
//! volume shares of spheres and branch-segment shares of contacts per cell, in parallel tasks
//! whose results are added in a fixed order.

use super::{CoarseGrainer, SYMMETRIC};
use crate::analysis::grid::{CAPS_PER_SUBSPHERE, GridScratch};
use crate::analysis::orientation::alignment_angle;
use crate::analysis::piece::{AxisCuts, SpherePiece, SubspherePart};
use crate::math::{Vec3, add, sub};
use crate::physics::{BodySet, ContactView, SphereState};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// Grains (spheres or bodies) per parallel task when computing volume shares.
const GRAINS_PER_TASK: usize = 128;
/// Contacts per parallel task when computing segment shares.
const CONTACTS_PER_TASK: usize = 1024;

/// Volume of a sphere of radius `r`, m³.
pub(super) fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// Shares of a run of items (grains or contact legs), computed by one parallel task: `(cell,
/// share)` pairs item after item, `ends` holding (item, end of its shares).
#[derive(Debug, Default)]
struct ShareRun {
    shares: Vec<(u32, f64)>,
    ends: Vec<(usize, usize)>,
    /// Volume of the grains (m³) or number of contacts of the run.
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

/// Which rigid body each sphere belongs to, for the volume, velocity and centre its shares use.
/// A body's shares are those of the exact union of its subspheres (see [`union_shares`]), carry
/// its mass in proportion, move with its centre-of-mass velocity (rotation is not a streaming
/// velocity), and its contacts reach to its centre of mass.
pub(super) struct Particles<'a> {
    /// Spheres that can be indexed safely in every array used.
    pub(super) spheres: usize,
    /// Bodies, when their description is consistent with the sphere state.
    pub(super) bodies: Option<&'a BodySet>,
    /// Body of each sphere (`u32::MAX` for none).
    body_of: Vec<u32>,
}

impl<'a> Particles<'a> {
    /// The particles of `state` and the bodies its subspheres belong to.
    pub(super) fn new(state: &SphereState, bodies: &'a BodySet) -> Self {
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
        if consistent {
            body_of = vec![u32::MAX; spheres];
            for b in 0..nb {
                for s in bodies.first_sphere[b]..bodies.first_sphere[b + 1] {
                    body_of[s] = b as u32;
                }
            }
        }
        Self {
            spheres,
            bodies: consistent.then_some(bodies),
            body_of,
        }
    }

    /// The body sphere `i` belongs to, if any.
    pub(super) fn body(&self, i: usize) -> Option<usize> {
        match self.body_of.get(i) {
            Some(&b) if b != u32::MAX => Some(b as usize),
            _ => None,
        }
    }

    /// The grains whose volume is shared out: every body (with its first subsphere material)
    /// and every material sphere that belongs to none.
    fn grains(&self, material: impl Fn(usize) -> bool) -> Vec<Grain> {
        let mut grains: Vec<Grain> = (0..self.spheres)
            .filter(|&i| self.body(i).is_none() && material(i))
            .map(Grain::Sphere)
            .collect();
        if let Some(set) = self.bodies {
            grains.extend(
                (0..set.len())
                    .filter(|&b| {
                        let members = set.first_sphere[b]..set.first_sphere[b + 1];
                        !members.is_empty() && material(members.start)
                    })
                    .map(Grain::Body),
            );
        }
        grains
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

/// One grain of the volume sums.
#[derive(Debug, Clone, Copy)]
enum Grain {
    /// A sphere that belongs to no body (its index in the state).
    Sphere(usize),
    /// A rigid body (its index in the body set).
    Body(usize),
}

/// Reusable buffers of [`union_shares`].
#[derive(Debug, Default)]
pub(super) struct UnionScratch {
    grid: GridScratch,
    /// Per grid cell: where the body being shared keeps its entry for the cell (`u32::MAX`
    /// for none yet); reset after each body.
    slot: Vec<u32>,
}

/// Appends to `shares` the exact volumes (m³) of the union of the subspheres `members` inside
/// the grid's cells, one entry per cell, and returns the union's volume (m³). The subspheres of
/// a body lie on a line in order; the union is each sphere minus the caps beyond the radical
/// planes with its neighbours (the midplanes for equal radii), so it is the sum of each
/// sphere's part, the sphere in closed form less its caps ([`Grid::subsphere_shares`]).
/// Touching or separate neighbours give no caps. A cell's entry adds the parts' shares there in
/// the order of the subspheres.
fn union_shares(
    grid: &crate::analysis::grid::Grid,
    state: &SphereState,
    members: std::ops::Range<usize>,
    scratch: &mut UnionScratch,
    shares: &mut Vec<(u32, f64)>,
) -> f64 {
    let from = shares.len();
    let UnionScratch { grid: cells, slot } = scratch;
    if slot.len() < grid.len() {
        slot.resize(grid.len(), u32::MAX);
    }
    let mut add = |c: usize, v: f64| match slot[c] {
        u32::MAX => {
            slot[c] = shares.len() as u32;
            shares.push((c as u32, v));
        }
        k => shares[k as usize].1 += v,
    };
    let mut volume = 0.0;
    // The closed form's preparation for the caps, made once per body (all lie along its axis).
    let mut cuts: Option<AxisCuts> = None;
    // The cap the next sphere gives up to this one (from their radical plane).
    let mut from_previous: Option<SpherePiece> = None;
    for i in members.clone() {
        let (p, r) = (state.position[i], state.radius[i]);
        let mut caps = [SpherePiece::default(); CAPS_PER_SUBSPHERE];
        let mut count = 0;
        if let Some(cap) = from_previous.take() {
            caps[0] = cap;
            count = 1;
        }
        if i + 1 < members.end
            && let Some((axis, plane, d)) = radical_plane(state, i)
        {
            let (cj, rj) = (state.position[i + 1], state.radius[i + 1]);
            from_previous = SpherePiece::new(cj, rj, axis, [-rj, plane - d]);
            if let Some(cap) = SpherePiece::new(p, r, axis, [plane, r]) {
                caps[count] = cap;
                count += 1;
            }
            cuts.get_or_insert_with(|| AxisCuts::new(axis));
        }
        volume += sphere_volume(r) - caps[..count].iter().map(|c| c.volume()).sum::<f64>();
        let part = SubspherePart {
            radius: r,
            centre: [p[1], p[2]],
            caps: &caps[..count],
            cuts: cuts.as_ref(),
        };
        grid.subsphere_shares(&part, cells, &mut add);
    }
    // One entry per cell: the union's volume there (each part's share is at least 0).
    let mut kept = from;
    for k in from..shares.len() {
        let entry = shares[k];
        slot[entry.0 as usize] = u32::MAX;
        if entry.1 > 0.0 {
            shares[kept] = entry;
            kept += 1;
        }
    }
    shares.truncate(kept);
    volume
}

/// The radical plane of subspheres `k` and `k + 1` when they overlap: the unit axis from `k`
/// to `k + 1`, the plane's offset from `k` along it (the midplane for equal radii) and the
/// centres' distance, m. Touching neighbours (to round-off of their distance) share no volume:
/// `None`.
fn radical_plane(state: &SphereState, k: usize) -> Option<(Vec3, f64, f64)> {
    let (ci, cj) = (state.position[k], state.position[k + 1]);
    let (ri, rj) = (state.radius[k], state.radius[k + 1]);
    let gap = sub(cj, ci);
    let d = (gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2]).sqrt();
    if !(d > 0.0 && d < (ri + rj) * (1.0 - 1e-12)) {
        return None;
    }
    let plane = (d * d + ri * ri - rj * rj) / (2.0 * d);
    Some((gap.map(|g| g / d), plane, d))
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
    /// Volume of the grains that were coarse-grained (a body's is its subspheres' union), m³.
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

impl CoarseGrainer {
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

    /// Volume, mass, momentum and kinetic-stress sums of the material grains. The exact shares
    /// (the expensive part) are computed in parallel over fixed runs of grains and applied in
    /// grain order, so the result does not depend on the number of threads.
    fn sample_spheres(&self, state: &SphereState, particles: &Particles, sample: &mut Sample) {
        let l = self.layout;
        if l.volume.is_none() && l.mass.is_none() {
            return;
        }
        let grains = particles
            .grains(|i| !self.is_boundary(state, i) && sphere_volume(state.radius[i]) > 0.0);
        let grid = &self.grid;
        // Per run: (density kg/m³, velocity m/s) of each grain, and the grains' shares.
        let runs: Vec<(Vec<(f64, Vec3)>, ShareRun)> = grains
            .par_chunks(GRAINS_PER_TASK)
            .map(|chunk| {
                let mut scratch = UnionScratch::default();
                let mut carried = Vec::with_capacity(chunk.len());
                let mut run = ShareRun::default();
                for &grain in chunk {
                    let from = run.shares.len();
                    let (volume, mass, velocity) = match (grain, particles.bodies) {
                        (Grain::Body(b), Some(set)) => {
                            let members = set.first_sphere[b]..set.first_sphere[b + 1];
                            let volume =
                                union_shares(grid, state, members, &mut scratch, &mut run.shares);
                            (volume, set.mass[b], set.velocity[b])
                        }
                        // Bodies are listed only when their set is consistent.
                        (Grain::Body(_), None) => continue,
                        (Grain::Sphere(i), _) => {
                            let (p, r) = (state.position[i], state.radius[i]);
                            let shares = &mut run.shares;
                            grid.sphere_shares(r, p[1], p[2], &mut scratch.grid, |c, v| {
                                shares.push((c as u32, v));
                            });
                            (sphere_volume(r), state.mass[i], state.velocity[i])
                        }
                    };
                    run.total += volume;
                    run.inside += run.shares[from..].iter().map(|s| s.1).sum::<f64>();
                    let density = if volume > 0.0 { mass / volume } else { 0.0 };
                    run.ends.push((carried.len(), run.shares.len()));
                    carried.push((density, velocity));
                }
                (carried, run)
            })
            .collect();
        let values = &mut sample.values;
        for (carried, run) in &runs {
            sample.solid_volume += run.total;
            sample.solid_volume_in_grid += run.inside;
            run.for_each(|k, shares| {
                let (density, v) = carried[k];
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
        for (carried, run) in &runs {
            run.for_each(|k, shares| {
                let (density, v) = carried[k];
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
                        // Grain-sized legs cannot overflow the squares; hypot only if they do.
                        let (dy, dz) = (leg.to[0] - leg.from[0], leg.to[1] - leg.from[1]);
                        let l = match (dy * dy + dz * dz).sqrt() {
                            l if l.is_finite() => l,
                            _ => dy.hypot(dz),
                        };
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
}

#[cfg(test)]
mod union_tests;
