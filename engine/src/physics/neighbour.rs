//! Neighbour search: a linked-cell grid builds a half Verlet list (pairs i < j closer than
//! R_i + R_j + skin), stored row-wise (CSR) with its transpose, so forces can be gathered per
//! sphere in a fixed order — the same bits for any number of threads. The list is rebuilt once
//! a sphere has moved more than half the skin; per-contact history is carried over.

use super::boundary::Periodicity;
use super::state::SphereState;
use crate::math::{Vec3, norm2, sub};
use rayon::prelude::*;

/// Spheres per parallel work item. Fixed (not derived from the thread count) so that every
/// reduction is summed in the same order whatever the pool size.
pub(crate) const CHUNK: usize = 32;

/// Most cells a search grid over `items` points gets: a few per point (a dense bed has about one
/// point in two or three cells), so the grid's memory is bounded by the point count.
pub(crate) fn max_grid_cells(items: usize) -> usize {
    4 * items + 64
}

/// Cells per axis of a search grid over lengths `span` (m): as many as fit with edges of at least
/// `reach` (m), at least one, coarsened alike on every axis until there are at most `max_cells`.
/// Coarser cells only cost more candidate checks, never a missed pair.
pub(crate) fn grid_cells(span: Vec3, reach: f64, max_cells: usize) -> [usize; 3] {
    let fit = |length: f64, edge: f64| -> usize {
        let k = (length / edge).floor();
        if k.is_finite() && k >= 1.0 {
            k.min(u32::MAX as f64) as usize
        } else {
            1
        }
    };
    let mut edge = reach;
    loop {
        let cells = [fit(span[0], edge), fit(span[1], edge), fit(span[2], edge)];
        let total = cells.iter().fold(1f64, |t, &c| t * c as f64);
        if total <= max_cells as f64 || !edge.is_finite() {
            return cells;
        }
        edge *= (total / max_cells as f64).cbrt().max(1.01);
    }
}

/// Lower corner and lengths (m) the neighbour grid covers: the box along periodic axes, the
/// finite sphere centres' extent along the others (at least a hair, so a cell has a size).
fn grid_span(state: &SphereState, periodicity: &Periodicity) -> (Vec3, Vec3) {
    let mut lo = periodicity.lo;
    let mut span = periodicity.length;
    for a in 0..3 {
        if periodicity.periodic[a] {
            continue;
        }
        let (min, max) = state
            .position
            .iter()
            .map(|p| p[a])
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        if min <= max {
            lo[a] = min;
            span[a] = (max - min).max(f64::MIN_POSITIVE);
        }
    }
    (lo, span)
}

/// The linked-cell grid of a neighbour search: cells of at least the largest pair's reach
/// (2 R_max + skin), so every partner lies in the 27 cells around a sphere's own.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SearchGrid {
    /// Lower corner, m.
    pub lo: Vec3,
    /// Cell edges, m.
    pub cell_size: Vec3,
    /// Cells per axis.
    pub cells: [usize; 3],
    /// Periodic axes (cells wrap there; elsewhere points beyond the extent clamp to the edge).
    pub periodic: [bool; 3],
}

impl SearchGrid {
    /// The grid over `state` for a list with `skin` (m): it spans the box along periodic axes and
    /// the spheres' extent along the others (a small bed in a tall box gets no empty cells),
    /// with at most a few cells per sphere, so its memory follows the sphere count, not the box
    /// (a 1 m box with one 1 mm sphere had 1024³).
    pub fn new(state: &SphereState, periodicity: &Periodicity, skin: f64) -> Self {
        let max_radius = state.radius.iter().cloned().fold(0.0, f64::max);
        let reach = 2.0 * max_radius + skin;
        let (lo, span) = grid_span(state, periodicity);
        let cells = grid_cells(span, reach, max_grid_cells(state.len()));
        Self {
            lo,
            cell_size: [
                span[0] / cells[0] as f64,
                span[1] / cells[1] as f64,
                span[2] / cells[2] as f64,
            ],
            cells,
            periodic: periodicity.periodic,
        }
    }

    /// The cell of point `p` (m), per axis.
    #[inline]
    pub fn cell(&self, p: &Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = ((p[a] - self.lo[a]) / self.cell_size[a]).floor();
            c[a] = if !f.is_finite() {
                0
            } else if self.periodic[a] {
                // Subspheres of a body wrapped by its centre may lie just outside the box.
                (f as i64).rem_euclid(self.cells[a] as i64) as usize
            } else {
                f.clamp(0.0, (self.cells[a] - 1) as f64) as usize
            };
        }
        c
    }
}

/// Half Verlet list with per-pair history `H`.
#[derive(Debug, Clone)]
pub(crate) struct VerletList<H> {
    /// Verlet skin, m.
    pub skin: f64,
    /// Pairs of sphere i are `row_start[i]..row_start[i+1]`.
    pub row_start: Vec<u32>,
    /// First sphere of each pair.
    pub first: Vec<u32>,
    /// Second sphere of each pair (ascending within a row).
    pub second: Vec<u32>,
    /// Per-pair contact history, aligned with `first`/`second`.
    pub history: Vec<H>,
    /// The pairs in which sphere j is the second partner have the slots
    /// `incoming_start[j]..incoming_start[j+1]` of the incoming-ordered buffer (pair order within).
    pub incoming_start: Vec<u32>,
    /// Slot of each pair in the incoming-ordered buffer (a permutation of the pair indices): the
    /// force pass writes what the second sphere needs there, so the gather reads it in sequence.
    pub incoming_slot: Vec<u32>,
    /// Pair index bounds of the sphere chunks of `CHUNK` rows (the force pass's work items),
    /// computed once per build.
    pub chunk_pair_bounds: Vec<usize>,
    /// Positions at the last build (for the displacement criterion), m.
    pub position_at_build: Vec<Vec3>,
    /// Number of builds so far.
    pub builds: u64,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
}

impl<H: Copy + Default + Send + Sync> VerletList<H> {
    /// An empty list with the given skin (m).
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            row_start: vec![0],
            first: Vec::new(),
            second: Vec::new(),
            history: Vec::new(),
            incoming_start: vec![0],
            incoming_slot: Vec::new(),
            chunk_pair_bounds: vec![0, 0],
            position_at_build: Vec::new(),
            builds: 0,
            cell_start: Vec::new(),
            cell_items: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    /// Number of listed pairs.
    pub fn len(&self) -> usize {
        self.first.len()
    }

    /// Rebuild the list from scratch for the current positions (which must already be wrapped
    /// into the box along periodic axes), carrying the history of pairs listed before.
    /// `renumbered`, when the spheres were put in a new order since the last build, gives the
    /// old index of each sphere, so each pair finds its old history.
    pub(crate) fn rebuild(
        &mut self,
        state: &SphereState,
        periodicity: &Periodicity,
        renumbered: Option<&[u32]>,
    ) {
        let n = state.len();
        let grid = SearchGrid::new(state, periodicity, self.skin);
        let cells = grid.cells;
        let cell_index = |p: &Vec3| grid.cell(p);
        let ncells = cells[0] * cells[1] * cells[2];
        let flat = |c: [usize; 3]| (c[2] * cells[1] + c[1]) * cells[0] + c[0];
        // Counting sort of spheres into cells (ascending index within a cell).
        self.cell_of.clear();
        self.cell_of
            .extend(state.position.iter().map(|p| flat(cell_index(p)) as u32));
        self.cell_start.clear();
        self.cell_start.resize(ncells + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.cell_items[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }

        // Neighbouring cells of each cell, deduplicated (small periodic grids wrap onto themselves).
        let neighbour_cells = |c: [usize; 3]| -> ([u32; 27], usize) {
            let mut out = [0u32; 27];
            let mut count = 0;
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let d = [dx, dy, dz];
                        let mut q = [0usize; 3];
                        let mut valid = true;
                        for a in 0..3 {
                            let v = c[a] as i64 + d[a];
                            let m = cells[a] as i64;
                            if v < 0 || v >= m {
                                if periodicity.periodic[a] {
                                    q[a] = v.rem_euclid(m) as usize;
                                } else {
                                    valid = false;
                                }
                            } else {
                                q[a] = v as usize;
                            }
                        }
                        if valid {
                            let f = flat(q) as u32;
                            if !out[..count].contains(&f) {
                                out[count] = f;
                                count += 1;
                            }
                        }
                    }
                }
            }
            (out, count)
        };

        let cell_start = &self.cell_start;
        let cell_items = &self.cell_items;
        let skin = self.skin;
        // Rows, chunk by chunk in parallel; each chunk returns its row lengths and partners.
        let rows: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let lo = chunk * CHUNK;
                let hi = (lo + CHUNK).min(n);
                let mut counts = Vec::with_capacity(hi - lo);
                let mut partners = Vec::new();
                for i in lo..hi {
                    let start = partners.len();
                    let pi = state.position[i];
                    let ri = state.radius[i];
                    let (nc, count) = neighbour_cells(cell_index(&pi));
                    for &c in &nc[..count] {
                        for &j in &cell_items
                            [cell_start[c as usize] as usize..cell_start[c as usize + 1] as usize]
                        {
                            let j = j as usize;
                            if j <= i
                                || state.body[i] == state.body[j]
                                || (state.kinematic[i] && state.kinematic[j])
                            {
                                continue;
                            }
                            let cut = ri + state.radius[j] + skin;
                            if norm2(periodicity.min_image(sub(pi, state.position[j]))) < cut * cut
                            {
                                partners.push(j as u32);
                            }
                        }
                    }
                    partners[start..].sort_unstable();
                    counts.push((partners.len() - start) as u32);
                }
                (counts, partners)
            })
            .collect();

        let total: usize = rows.iter().map(|r| r.1.len()).sum();
        let mut first = Vec::with_capacity(total);
        let mut second = Vec::with_capacity(total);
        let mut i = 0u32;
        for (counts, partners) in &rows {
            let mut off = 0usize;
            for &c in counts {
                for &j in &partners[off..off + c as usize] {
                    first.push(i);
                    second.push(j);
                }
                off += c as usize;
                i += 1;
            }
        }

        // Carry history: look each new pair up in the old row of its first sphere.
        let old_row_start = std::mem::take(&mut self.row_start);
        let old_second = std::mem::take(&mut self.second);
        let old_history = std::mem::take(&mut self.history);
        let history: Vec<H> = if std::mem::size_of::<H>() == 0 || old_history.is_empty() {
            vec![H::default(); total]
        } else {
            first
                .par_iter()
                .zip(second.par_iter())
                .map(|(&i, &j)| {
                    let (i, j) = match renumbered {
                        Some(old) => {
                            let (a, b) = (old[i as usize], old[j as usize]);
                            (a.min(b), a.max(b))
                        }
                        None => (i, j),
                    };
                    let i = i as usize;
                    if i + 1 >= old_row_start.len() {
                        return H::default();
                    }
                    let (lo, hi) = (old_row_start[i] as usize, old_row_start[i + 1] as usize);
                    match old_second[lo..hi].binary_search(&j) {
                        Ok(k) => old_history[lo + k],
                        Err(_) => H::default(),
                    }
                })
                .collect()
        };

        let builds = self.builds + 1;
        self.restore(n, first, second, history, state.position.clone(), builds);
    }

    /// Set the list to given pairs (row-ordered, as a snapshot stored them) with their history
    /// and build positions, so a restored run continues with the very same list.
    pub fn restore(
        &mut self,
        n: usize,
        first: Vec<u32>,
        second: Vec<u32>,
        history: Vec<H>,
        position_at_build: Vec<Vec3>,
        builds: u64,
    ) {
        let (incoming_start, incoming_slot) = transpose(n, &second);
        self.row_start = start_offsets(n, &first);
        self.chunk_pair_bounds = (0..=n.div_ceil(CHUNK))
            .map(|c| self.row_start[(c * CHUNK).min(n)] as usize)
            .collect();
        self.first = first;
        self.second = second;
        self.history = history;
        self.incoming_start = incoming_start;
        self.incoming_slot = incoming_slot;
        self.position_at_build = position_at_build;
        self.builds = builds;
    }
}

/// Where each of `n` keys' entries start in a list grouped by key (a counting sort's offsets):
/// `keys` are sphere indices, the result has `n + 1` entries.
fn start_offsets(n: usize, keys: &[u32]) -> Vec<u32> {
    let mut start = vec![0u32; n + 1];
    for &k in keys {
        start[k as usize + 1] += 1;
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
    start
}

/// The incoming order of a pair list: where each sphere's pairs as second partner start, and the
/// slot of each pair (pairs of one second sphere in ascending pair order).
fn transpose(n: usize, second: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let incoming_start = start_offsets(n, second);
    let mut incoming_slot = vec![0u32; second.len()];
    let mut fill = incoming_start.clone();
    for (k, &j) in second.iter().enumerate() {
        incoming_slot[k] = fill[j as usize];
        fill[j as usize] += 1;
    }
    (incoming_start, incoming_slot)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::state::SphereInit;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn grid_cells_are_at_least_the_reach_and_bounded_in_number() {
        // A dense box: one cell per reach.
        assert_eq!(grid_cells([1.0, 2.0, 3.0], 0.1, 1 << 20), [10, 20, 30]);
        // A 1 m box of reach 2.5 mm with one sphere: 400³ cells once, now at most 68.
        let cells = grid_cells([1.0; 3], 0.0025, max_grid_cells(1));
        let total: usize = cells.iter().product();
        assert!(total <= max_grid_cells(1), "{cells:?}");
        assert!(cells.iter().all(|&c| 1.0 / c as f64 >= 0.0025), "{cells:?}");
        // Degenerate spans and an infinite box get one cell, never a panic.
        assert_eq!(
            grid_cells([0.0, f64::INFINITY, 1e-300], 0.1, 100),
            [1, 1, 1]
        );
    }

    #[test]
    fn list_matches_brute_force_with_periodic_images() {
        let per = Periodicity {
            lo: [0.0; 3],
            length: [1.0, 0.7, 2.0],
            periodic: [true, true, false],
        };
        let mut s = SphereState::default();
        let mut seed = 7;
        for _ in 0..600 {
            let p = [lcg(&mut seed), 0.7 * lcg(&mut seed), 2.0 * lcg(&mut seed)];
            s.push(SphereInit {
                position: p,
                velocity: [0.0; 3],
                omega: [0.0; 3],
                radius: 0.02 + 0.02 * lcg(&mut seed),
                density: 1.0,
                material: 0,
                kinematic: false,
            });
        }
        let mut list = VerletList::<()>::new(0.01);
        list.rebuild(&s, &per, None);
        let mut brute = Vec::new();
        for i in 0..s.len() {
            for j in i + 1..s.len() {
                let cut = s.radius[i] + s.radius[j] + 0.01;
                if norm2(per.min_image(sub(s.position[i], s.position[j]))) < cut * cut {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        let got: Vec<(u32, u32)> = list
            .first
            .iter()
            .cloned()
            .zip(list.second.iter().cloned())
            .collect();
        assert_eq!(got, brute);
        assert!(!got.is_empty());
    }

    #[test]
    fn history_survives_a_rebuild_and_new_pairs_start_empty() {
        let per = Periodicity {
            lo: [0.0; 3],
            length: [1.0, 1.0, 1.0],
            periodic: [true, false, false],
        };
        let mut s = SphereState::default();
        for k in 0..20 {
            s.push(SphereInit {
                position: [0.05 * k as f64, 0.5, 0.5],
                velocity: [0.0; 3],
                omega: [0.0; 3],
                radius: 0.026,
                density: 1.0,
                material: 0,
                kinematic: false,
            });
        }
        let mut list = VerletList::<[f64; 3]>::new(0.01);
        list.rebuild(&s, &per, None);
        for k in 0..list.len() {
            list.history[k] = [list.first[k] as f64, list.second[k] as f64, 1.0];
        }
        // A new sphere joins the neighbourhood of sphere 0; the old pairs keep their springs.
        s.push(SphereInit {
            position: [0.0, 0.55, 0.5],
            velocity: [0.0; 3],
            omega: [0.0; 3],
            radius: 0.026,
            density: 1.0,
            material: 0,
            kinematic: false,
        });
        list.rebuild(&s, &per, None);
        let mut carried = 0;
        for k in 0..list.len() {
            let (i, j) = (list.first[k], list.second[k]);
            if j == 20 {
                assert_eq!(list.history[k], [0.0; 3]);
            } else {
                assert_eq!(list.history[k], [i as f64, j as f64, 1.0]);
                carried += 1;
            }
        }
        assert!(carried >= 19, "{carried}");
        // The periodic pair (0, 19) across x = 0 / x = 1 is listed.
        assert!(
            list.first
                .iter()
                .zip(&list.second)
                .any(|(&i, &j)| i == 0 && j == 19)
        );
    }
}
