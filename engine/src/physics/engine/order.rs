//! Memory order: the engine keeps its spheres, and its bodies with their subspheres, in the Morton
//! order of their neighbour cells, renumbered at every neighbour-list build, so the pair pass
//! reads its partners from nearby memory whatever order the scene listed them in.
//!
//! The order is invisible outside the engine: the state, bodies, contacts, step figures, guard
//! trips and snapshots it hands out are in scene order with scene ids. Snapshots also keep the
//! order itself, so a restored run continues with the very same memory layout and bits.

use super::{Engine, SceneView};
use crate::math::Vec3;
use crate::physics::body::BodySet;
use crate::physics::contact::TangentialLaw;
use crate::physics::neighbour::SearchGrid;
use crate::physics::state::SphereState;

/// Scenes with fewer spheres fit in the caches whatever their order: they stay in scene order
/// (no renumbering, no copies for the scene-order views).
pub const RENUMBER_MIN_SPHERES: usize = 1024;

/// Where each scene sphere and body sits in the engine's arrays. Empty vectors mean scene order.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct MemoryOrder {
    /// Scene id of the sphere in each slot.
    sphere_id: Vec<u32>,
    /// Slot of each scene sphere.
    sphere_slot: Vec<u32>,
    /// Scene id of the body in each body slot.
    body_id: Vec<u32>,
    /// Body slot of each scene body.
    body_slot: Vec<u32>,
}

impl MemoryOrder {
    /// True when the engine's arrays are in scene order.
    pub(super) fn is_scene_order(&self) -> bool {
        self.sphere_id.is_empty() && self.body_id.is_empty()
    }

    /// Scene id of the sphere in `slot`.
    #[inline]
    pub(super) fn sphere(&self, slot: usize) -> usize {
        self.sphere_id.get(slot).map_or(slot, |&s| s as usize)
    }

    /// Slot of scene sphere `id`.
    #[inline]
    pub(super) fn slot(&self, id: usize) -> usize {
        self.sphere_slot.get(id).map_or(id, |&s| s as usize)
    }

    /// Scene id of the body in body slot `slot`.
    #[inline]
    fn body(&self, slot: usize) -> usize {
        self.body_id.get(slot).map_or(slot, |&s| s as usize)
    }

    /// Body slot of scene body `id`.
    #[inline]
    fn body_slot(&self, id: usize) -> usize {
        self.body_slot.get(id).map_or(id, |&s| s as usize)
    }

    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        4 * (self.sphere_id.len()
            + self.sphere_slot.len()
            + self.body_id.len()
            + self.body_slot.len())
    }
}

/// Entries `order[k]` of `v`, in that order.
fn gather<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&k| v[k as usize]).collect()
}

/// Entries of `v` taken in blocks of `width` (one block per sphere), block `order[k]` at `k`.
fn gather_blocks<T: Copy>(v: &[T], width: usize, order: &[u32]) -> Vec<T> {
    if width == 0 {
        return Vec::new();
    }
    order
        .iter()
        .flat_map(|&k| {
            v[k as usize * width..(k as usize + 1) * width]
                .iter()
                .copied()
        })
        .collect()
}

/// The inverse of a permutation.
fn inverse(order: &[u32]) -> Vec<u32> {
    let mut out = vec![0u32; order.len()];
    for (k, &o) in order.iter().enumerate() {
        out[o as usize] = k as u32;
    }
    out
}

/// True when `order` is a permutation of `0..n`.
fn is_permutation(order: &[u32], n: usize) -> bool {
    let mut seen = vec![false; n];
    order.len() == n
        && order.iter().all(|&k| {
            let k = k as usize;
            k < n && !std::mem::replace(&mut seen[k], true)
        })
}

/// Every per-sphere array of `st`, entry `order[k]` at `k`.
fn gather_state(st: &SphereState, order: &[u32]) -> SphereState {
    SphereState {
        position: gather(&st.position, order),
        velocity: gather(&st.velocity, order),
        omega: gather(&st.omega, order),
        force: gather(&st.force, order),
        torque: gather(&st.torque, order),
        radius: gather(&st.radius, order),
        mass: gather(&st.mass, order),
        inv_mass: gather(&st.inv_mass, order),
        inv_inertia: gather(&st.inv_inertia, order),
        material: gather(&st.material, order),
        body: gather(&st.body, order),
        kinematic: gather(&st.kinematic, order),
    }
}

/// Morton code of a cell (21 bits per axis, interleaved): nearby cells get nearby codes on
/// every axis, not only along x as in row order.
fn morton(c: [usize; 3]) -> u64 {
    fn spread(v: usize) -> u64 {
        let mut x = (v as u64) & 0x1f_ffff;
        x = (x | (x << 32)) & 0x1f00000000ffff;
        x = (x | (x << 16)) & 0x1f0000ff0000ff;
        x = (x | (x << 8)) & 0x100f00f00f00f00f;
        x = (x | (x << 4)) & 0x10c30c30c30c30c3;
        (x | (x << 2)) & 0x1249249249249249
    }
    spread(c[0]) | (spread(c[1]) << 1) | (spread(c[2]) << 2)
}

/// Slots `0..points.len()` sorted by the Morton code of their point's cell, ties by the point
/// itself (then the slot): the order depends on where things are, not on how the scene listed
/// them, so a scene listed in another order runs the very same arithmetic.
fn morton_order(grid: &SearchGrid, points: &[Vec3]) -> Vec<u32> {
    let mut keyed: Vec<(u64, [u64; 3], u32)> = points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let bits = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
            (morton(grid.cell(p)), bits, k as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, _, k)| k).collect()
}

impl<T: TangentialLaw> Engine<T> {
    /// Put the spheres (free ones, then bodies with their subspheres) in the Morton order of
    /// their cells. Returns, when anything moved, the previous slot of each sphere, for carrying
    /// the contact history into the new list.
    pub(super) fn renumber(&mut self) -> Option<Vec<u32>> {
        if self.state.len() < RENUMBER_MIN_SPHERES {
            return None;
        }
        let grid = SearchGrid::new(&self.state, &self.settings.periodicity, self.settings.skin);
        let free = morton_order(&grid, &self.state.position[..self.member_start]);
        let bodies = morton_order(&grid, &self.bodies.position);
        let unchanged = |o: &[u32]| o.iter().enumerate().all(|(k, &s)| k == s as usize);
        if unchanged(&free) && unchanged(&bodies) {
            return None;
        }
        Some(self.reorder(&free, &bodies))
    }

    /// Move every per-sphere and per-body array so that free slot `k` holds what free slot
    /// `free[k]` held and body slot `k` what body slot `bodies[k]` held (with its subspheres);
    /// returns the previous slot of each sphere.
    pub(super) fn reorder(&mut self, free: &[u32], bodies: &[u32]) -> Vec<u32> {
        let mut spheres = free.to_vec();
        let first = &self.bodies.first_sphere;
        for &b in bodies {
            spheres.extend(first[b as usize] as u32..first[b as usize + 1] as u32);
        }
        self.state = gather_state(&self.state, &spheres);
        self.bodies = self.bodies.permuted(bodies);
        let np = self.settings.planes.len();
        self.plane_history = gather_blocks(&self.plane_history, np, &spheres);
        self.plane_force = gather_blocks(&self.plane_force, np, &spheres);
        if np > 0 {
            self.plane_touching = gather(&self.plane_touching, &spheres);
        }
        let o = &self.order;
        let sphere_id: Vec<u32> = spheres
            .iter()
            .map(|&s| o.sphere(s as usize) as u32)
            .collect();
        let body_id: Vec<u32> = bodies.iter().map(|&b| o.body(b as usize) as u32).collect();
        let identity = |v: &[u32]| v.iter().enumerate().all(|(k, &s)| k == s as usize);
        self.order = if identity(&sphere_id) && identity(&body_id) {
            MemoryOrder::default()
        } else {
            MemoryOrder {
                sphere_slot: inverse(&sphere_id),
                sphere_id,
                body_slot: inverse(&body_id),
                body_id,
            }
        };
        self.scene_view.take();
        spheres
    }

    /// The scene ids of the free spheres and bodies in slot order, for snapshots (empty in
    /// scene order).
    pub(super) fn order_for_snapshot(&self) -> (Vec<u32>, Vec<u32>) {
        if self.order.is_scene_order() {
            return (Vec::new(), Vec::new());
        }
        let free = (0..self.member_start)
            .map(|k| self.order.sphere(k) as u32)
            .collect();
        let bodies = (0..self.bodies.len())
            .map(|k| self.order.body(k) as u32)
            .collect();
        (free, bodies)
    }

    /// Take up a snapshot's memory order (scene ids of the free spheres and bodies in slot order;
    /// empty means scene order); errors say what is not a permutation.
    pub(super) fn adopt_order(&mut self, free: &[u32], bodies: &[u32]) -> Result<(), String> {
        let (nf, nb) = (self.member_start, self.bodies.len());
        let scene_free: Vec<u32>;
        let scene_bodies: Vec<u32>;
        let (free, bodies) = if free.is_empty() && bodies.is_empty() {
            scene_free = (0..nf as u32).collect();
            scene_bodies = (0..nb as u32).collect();
            (&scene_free[..], &scene_bodies[..])
        } else {
            (free, bodies)
        };
        if !is_permutation(free, nf) {
            return Err(format!(
                "snapshot memory order of the free spheres is not a permutation of 0..{nf}"
            ));
        }
        if !is_permutation(bodies, nb) {
            return Err(format!(
                "snapshot memory order of the bodies is not a permutation of 0..{nb}"
            ));
        }
        let free: Vec<u32> = free
            .iter()
            .map(|&s| self.order.slot(s as usize) as u32)
            .collect();
        let bodies: Vec<u32> = bodies
            .iter()
            .map(|&b| self.order.body_slot(b as usize) as u32)
            .collect();
        self.reorder(&free, &bodies);
        Ok(())
    }

    /// Entries of a scene-ordered per-sphere array in slot order.
    pub(super) fn to_slots<V: Copy>(&self, scene: &[V]) -> Vec<V> {
        if self.order.is_scene_order() {
            return scene.to_vec();
        }
        gather(scene, &self.order.sphere_id)
    }

    /// Entries of a slot-ordered per-sphere array in scene order.
    pub(super) fn to_scene<V: Copy>(&self, slots: &[V]) -> Vec<V> {
        if self.order.is_scene_order() {
            return slots.to_vec();
        }
        gather(slots, &self.order.sphere_slot)
    }

    /// Entries of a scene-ordered per-body array in body-slot order.
    pub(super) fn bodies_to_slots<V: Copy>(&self, scene: &[V]) -> Vec<V> {
        if self.order.is_scene_order() {
            return scene.to_vec();
        }
        gather(scene, &self.order.body_id)
    }

    /// Entries of a body-slot-ordered per-body array in scene order.
    pub(super) fn bodies_to_scene<V: Copy>(&self, slots: &[V]) -> Vec<V> {
        if self.order.is_scene_order() {
            return slots.to_vec();
        }
        gather(slots, &self.order.body_slot)
    }

    /// Per-sphere-and-plane entries (`planes` per sphere) in scene order.
    pub(super) fn plane_entries_to_scene<V: Copy>(&self, slots: &[V]) -> Vec<V> {
        if self.order.is_scene_order() {
            return slots.to_vec();
        }
        gather_blocks(slots, self.settings.planes.len(), &self.order.sphere_slot)
    }

    /// Per-sphere-and-plane entries (`planes` per sphere) from scene order into slot order.
    pub(super) fn plane_entries_to_slots<V: Copy>(&self, scene: &[V]) -> Vec<V> {
        if self.order.is_scene_order() {
            return scene.to_vec();
        }
        gather_blocks(scene, self.settings.planes.len(), &self.order.sphere_id)
    }

    /// The state and bodies in scene order (the engine's own arrays when they are in scene order).
    pub(super) fn scene_view(&self) -> (&SphereState, &BodySet) {
        if self.order.is_scene_order() {
            return (&self.state, &self.bodies);
        }
        let view = self.scene_view.get_or_init(|| SceneView {
            state: gather_state(&self.state, &self.order.sphere_slot),
            bodies: self.bodies.permuted(&self.order.body_slot),
        });
        (&view.state, &view.bodies)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_codes_interleave_the_axes() {
        assert_eq!(morton([0, 0, 0]), 0);
        assert_eq!(morton([1, 0, 0]), 1);
        assert_eq!(morton([0, 1, 0]), 2);
        assert_eq!(morton([0, 0, 1]), 4);
        assert_eq!(morton([3, 3, 3]), 63);
        assert_eq!(morton([0x1f_ffff, 0, 0]), 0x1249249249249249);
    }

    #[test]
    fn permutations_are_checked_and_inverted() {
        assert!(is_permutation(&[2, 0, 1], 3));
        assert!(!is_permutation(&[2, 0, 0], 3));
        assert!(!is_permutation(&[0, 1, 3], 3));
        assert!(!is_permutation(&[0, 1], 3));
        assert_eq!(inverse(&[2, 0, 1]), vec![1, 2, 0]);
        assert_eq!(
            gather_blocks(&[1, 2, 3, 4, 5, 6], 2, &[2, 0, 1]),
            vec![5, 6, 1, 2, 3, 4]
        );
    }
}
