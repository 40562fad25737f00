//! The y–z coarse-graining grid: cells are prisms `[y0, y1) × [z0, z1)` spanning the whole
//! periodic length in x, so fields are averaged over x by construction.
//!
//! The grid distributes two kinds of particle data over its cells, both exactly:
//! a sphere's volume by [`sphere_block_overlap_volumes`] (the shares of one sphere inside the
//! grid sum to its volume to round-off), and a contact's branch segment by
//! [`segment_rectangle_overlap_fraction`] (the fractions sum to 1). Along a periodic y axis a
//! sphere or segment that sticks out of one side is wrapped onto the other side.

use super::overlap::{segment_rectangle_overlap_fraction, sphere_block_overlap_volumes};
use super::piece::{SpherePiece, SubspherePart, subsphere_block_overlap_volumes};
use lsc_shared::scene::Scene;
use serde::Serialize;
use std::fmt;

/// Default cell edge as a fraction of the particle diameter d_p.
pub(crate) const DEFAULT_CELL_SIZE_IN_DIAMETERS: f64 = 0.5;

/// Largest number of cells a grid may have (a guard against a mistyped cell size).
pub(crate) const MAX_CELLS: usize = 4_000_000;

/// Why a grid or an analysis could not be set up.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisError {
    /// The setting at fault, e.g. `grid.cell_size`.
    pub field: String,
    /// Its value.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl AnalysisError {
    pub(crate) fn new(
        field: impl Into<String>,
        value: impl fmt::Debug,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            value: format!("{value:?}"),
            allowed: allowed.into(),
        }
    }
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {}: allowed {}",
            self.field, self.value, self.allowed
        )
    }
}

impl std::error::Error for AnalysisError {}

/// What the user asks for: ranges and a target cell size. [`GridSpec::build`] turns it into a
/// [`Grid`] whose cells fill the ranges exactly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GridSpec {
    /// Length of every cell along x (the periodic length of the domain), m.
    pub x_length: f64,
    /// Lower and upper edge of the grid in y, m.
    pub y_range: [f64; 2],
    /// Lower and upper edge of the grid in z, m.
    pub z_range: [f64; 2],
    /// Largest wanted cell edge in (y, z), m; the edges used are the largest that divide the
    /// ranges into whole cells, so they are at most this.
    pub cell_size: [f64; 2],
    /// Whether y is periodic with period `y_range[1] − y_range[0]` (volumes and segments that
    /// stick out of one side are wrapped onto the other).
    pub y_periodic: bool,
}

impl GridSpec {
    /// The grid over the material region of a scene with square cells of `cell_size` m, or of
    /// [`DEFAULT_CELL_SIZE_IN_DIAMETERS`] × the largest particle diameter (volume-equivalent for
    /// bodies) when `None`. For a shear cell that is the space between its side walls,
    /// `|y| ≤ W/2`, and z from the centres of the floor spheres (z = −d_wall/2, so grains resting
    /// in the hollows between them are inside) to the top of the box; otherwise the whole box.
    /// y is periodic when the box is.
    pub fn for_scene(scene: &Scene, cell_size: Option<f64>) -> Self {
        let largest_diameter = scene
            .spheres
            .iter()
            .map(|s| s.diameter)
            .chain(scene.generated.iter().map(|g| g.diameter))
            .chain(scene.bodies.iter().map(|b| b.equivalent_diameter))
            .chain(scene.fills.iter().map(|f| f.equivalent_diameter))
            .fold(0.0, f64::max);
        let size = cell_size.unwrap_or(DEFAULT_CELL_SIZE_IN_DIAMETERS * largest_diameter);
        let d = &scene.domain;
        let (y_range, z_range) = match &scene.cell {
            Some(cell) => (
                [-0.5 * cell.width, 0.5 * cell.width],
                [
                    -0.5 * cell.wall_sphere_diameter,
                    d.max[2].max(cell.wall_height),
                ],
            ),
            None => ([d.min[1], d.max[1]], [d.min[2], d.max[2]]),
        };
        Self {
            x_length: d.max[0] - d.min[0],
            y_range,
            z_range,
            cell_size: [size, size],
            y_periodic: d.periodic[1] && scene.cell.is_none(),
        }
    }

    /// Check the spec and lay out the cells.
    pub fn build(&self) -> Result<Grid, AnalysisError> {
        if !(self.x_length.is_finite() && self.x_length > 0.0) {
            return Err(AnalysisError::new(
                "grid.x_length",
                self.x_length,
                "a finite length > 0 (m)",
            ));
        }
        let y_edges = edges("grid.y_range", self.y_range, self.cell_size[0])?;
        let z_edges = edges("grid.z_range", self.z_range, self.cell_size[1])?;
        let cells = (y_edges.len() - 1).saturating_mul(z_edges.len() - 1);
        if cells > MAX_CELLS {
            return Err(AnalysisError::new(
                "grid.cell_size",
                self.cell_size,
                format!("a size giving at most {MAX_CELLS} cells (this gives {cells})"),
            ));
        }
        let cells_per_length = [cells_per_length(&y_edges), cells_per_length(&z_edges)];
        Ok(Grid {
            x_length: self.x_length,
            y_edges,
            z_edges,
            y_periodic: self.y_periodic,
            cells_per_length,
        })
    }
}

/// Edges of whole cells of at most `size` filling `range`; the last edge is `range[1]` exactly.
fn edges(field: &str, range: [f64; 2], size: f64) -> Result<Vec<f64>, AnalysisError> {
    let [lo, hi] = range;
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(AnalysisError::new(
            field,
            range,
            "finite [lower, upper] with upper > lower (m)",
        ));
    }
    if !(size.is_finite() && size > 0.0) {
        return Err(AnalysisError::new(
            "grid.cell_size",
            size,
            "a finite size > 0 (m)",
        ));
    }
    let wanted = ((hi - lo) / size * (1.0 - 1e-12)).ceil();
    if !(wanted >= 1.0 && wanted <= MAX_CELLS as f64) {
        return Err(AnalysisError::new(
            "grid.cell_size",
            size,
            format!("a size giving 1 to {MAX_CELLS} cells along {field}"),
        ));
    }
    let n = wanted as usize;
    let step = (hi - lo) / n as f64;
    let mut e: Vec<f64> = (0..n).map(|k| lo + k as f64 * step).collect();
    e.push(hi);
    Ok(e)
}

/// The laid-out grid. Cell `(iy, iz)` is `[y_edges[iy], y_edges[iy + 1]) × [z_edges[iz],
/// z_edges[iz + 1])` over the whole x length; fields store it at index `iz * ny + iy` (rows of
/// constant z, y fastest).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    /// Length of every cell along x, m.
    pub x_length: f64,
    /// Cell edges in y, m (`ny + 1` values, increasing).
    pub y_edges: Vec<f64>,
    /// Cell edges in z, m (`nz + 1` values, increasing).
    pub z_edges: Vec<f64>,
    /// Whether y wraps around (period `y_edges[ny] − y_edges[0]`).
    pub y_periodic: bool,
    /// Cells per metre along y and z on average, made with the edges: the first guess of
    /// which cell holds a coordinate (settled against the edges themselves, so edges changed
    /// later cost only time).
    #[serde(skip)]
    cells_per_length: [f64; 2],
}

/// Most caps a subsphere of a multisphere union gives up ([`Grid::subsphere_shares`]): one to
/// each neighbour along the body's axis.
pub(crate) const CAPS_PER_SUBSPHERE: usize = 2;

impl Grid {
    /// Cells along y.
    pub fn ny(&self) -> usize {
        self.y_edges.len() - 1
    }

    /// Cells along z.
    pub fn nz(&self) -> usize {
        self.z_edges.len() - 1
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.ny() * self.nz()
    }

    /// Always false: a built grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of cell `(iy, iz)`.
    #[inline]
    pub fn index(&self, iy: usize, iz: usize) -> usize {
        iz * self.ny() + iy
    }

    /// `(iy, iz)` of a flat index.
    #[inline]
    pub fn cell(&self, index: usize) -> (usize, usize) {
        (index % self.ny(), index / self.ny())
    }

    /// Volume of a cell, m³.
    #[inline]
    pub fn cell_volume(&self, index: usize) -> f64 {
        let (iy, iz) = self.cell(index);
        self.x_length
            * (self.y_edges[iy + 1] - self.y_edges[iy])
            * (self.z_edges[iz + 1] - self.z_edges[iz])
    }

    /// Centres of the cells along y, m.
    pub fn y_centres(&self) -> Vec<f64> {
        cell_centres(&self.y_edges)
    }

    /// Centres of the cells along z, m.
    pub fn z_centres(&self) -> Vec<f64> {
        cell_centres(&self.z_edges)
    }

    /// Period in y, m.
    pub(crate) fn y_period(&self) -> f64 {
        self.y_edges[self.ny()] - self.y_edges[0]
    }

    /// Total volume of the grid, m³.
    pub fn volume(&self) -> f64 {
        self.x_length * self.y_period() * (self.z_edges[self.nz()] - self.z_edges[0])
    }

    /// The cell containing the point (y, z) (half-open cells), after wrapping y if periodic;
    /// `None` outside the grid.
    pub(crate) fn locate(&self, y: f64, z: f64) -> Option<usize> {
        let y = if self.y_periodic {
            let lo = self.y_edges[0];
            let period = self.y_period();
            let w = lo + (y - lo).rem_euclid(period);
            // rem_euclid can round up to the period itself.
            if w >= self.y_edges[self.ny()] { lo } else { w }
        } else {
            y
        };
        let iy = slot(&self.y_edges, y, self.cells_per_length[0])?;
        let iz = slot(&self.z_edges, z, self.cells_per_length[1])?;
        Some(self.index(iy, iz))
    }

    /// The y shifts (0 and, along a periodic y, ± the period) under which the interval
    /// `[lo, hi]` meets the grid's y range.
    fn y_images(&self, lo: f64, hi: f64) -> impl Iterator<Item = f64> {
        let (y0, y1) = (self.y_edges[0], self.y_edges[self.ny()]);
        let period = self.y_period();
        let shifts = if self.y_periodic {
            [Some(0.0), Some(-period), Some(period)]
        } else {
            [Some(0.0), None, None]
        };
        shifts
            .into_iter()
            .flatten()
            .filter(move |s| hi + s >= y0 && lo + s <= y1)
    }

    /// Calls `share(cell, volume_m3)` for every cell the sphere of `radius` m at (y, z) overlaps,
    /// with the exact overlap volume; the shares of a sphere inside the grid sum to its volume to
    /// round-off. Returns the volume inside the grid, m³. `scratch` holds reusable buffers.
    pub(crate) fn sphere_shares(
        &self,
        radius: f64,
        centre_y: f64,
        centre_z: f64,
        scratch: &mut GridScratch,
        share: impl FnMut(usize, f64),
    ) -> f64 {
        if !(radius > 0.0 && centre_y.is_finite() && centre_z.is_finite()) {
            return 0.0;
        }
        let y = [centre_y - radius, centre_y + radius];
        let z = [centre_z - radius, centre_z + radius];
        self.block_shares(y, z, scratch, share, |shift, ys, zs, nodes, volumes| {
            sphere_block_overlap_volumes(radius, centre_y + shift, centre_z, ys, zs, nodes, volumes)
        })
    }

    /// As [`Grid::sphere_shares`] for a subsphere's `part` of a multisphere union: its sphere
    /// less its caps (at most [`CAPS_PER_SUBSPHERE`]), in one block of cells. The shares are the
    /// part's volume inside the cells to 1e-12 of the sphere's volume and sum to its volume
    /// inside the grid to round-off.
    pub(crate) fn subsphere_shares(
        &self,
        part: &SubspherePart,
        scratch: &mut GridScratch,
        share: impl FnMut(usize, f64),
    ) -> f64 {
        let (radius, [centre_y, centre_z]) = (part.radius, part.centre);
        if !(radius > 0.0 && centre_y.is_finite() && centre_z.is_finite()) {
            return 0.0;
        }
        debug_assert!(
            part.caps.len() <= CAPS_PER_SUBSPHERE,
            "a subsphere gives up two caps"
        );
        let caps = &part.caps[..part.caps.len().min(CAPS_PER_SUBSPHERE)];
        let mut placed = [SpherePiece::default(); CAPS_PER_SUBSPHERE];
        let mut placed_extents = [[[0.0; 2]; 2]; CAPS_PER_SUBSPHERE];
        for ((slot, extents), cap) in placed.iter_mut().zip(&mut placed_extents).zip(caps) {
            *slot = *cap;
            *extents = [cap.extent(1), cap.extent(2)];
        }
        let y = [centre_y - radius, centre_y + radius];
        let z = [centre_z - radius, centre_z + radius];
        self.block_shares(y, z, scratch, share, |shift, ys, zs, nodes, volumes| {
            let (mut moved, mut moved_extents) = (placed, placed_extents);
            for (cap, extents) in moved.iter_mut().zip(&mut moved_extents) {
                cap.centre[1] += shift;
                extents[0] = [extents[0][0] + shift, extents[0][1] + shift];
            }
            let image = SubspherePart {
                centre: [centre_y + shift, centre_z],
                caps: &moved[..caps.len()],
                ..*part
            };
            subsphere_block_overlap_volumes(
                &image,
                &moved_extents[..caps.len()],
                ys,
                zs,
                nodes,
                volumes,
            )
        })
    }

    /// Shares of a solid occupying `y_extent` × `z_extent` (m): `block(y shift, y edges, z
    /// edges, nodes, volumes)` fills the volumes of the block of cells around each periodic
    /// image, which are passed to `share`. Returns their sum, m³.
    fn block_shares(
        &self,
        y_extent: [f64; 2],
        z_extent: [f64; 2],
        scratch: &mut GridScratch,
        mut share: impl FnMut(usize, f64),
        mut block: impl FnMut(f64, &[f64], &[f64], &mut Vec<f64>, &mut Vec<f64>),
    ) -> f64 {
        let mut inside = 0.0;
        let Some((iz0, iz1)) = span(
            &self.z_edges,
            self.cells_per_length[1],
            z_extent[0],
            z_extent[1],
        ) else {
            return inside;
        };
        for shift in self.y_images(y_extent[0], y_extent[1]) {
            let Some((iy0, iy1)) = span(
                &self.y_edges,
                self.cells_per_length[0],
                y_extent[0] + shift,
                y_extent[1] + shift,
            ) else {
                continue;
            };
            let GridScratch { nodes, volumes } = scratch;
            block(
                shift,
                &self.y_edges[iy0..=iy1 + 1],
                &self.z_edges[iz0..=iz1 + 1],
                nodes,
                volumes,
            );
            let width = iy1 + 1 - iy0;
            for (row, iz) in volumes.chunks_exact(width).zip(iz0..) {
                for (&v, iy) in row.iter().zip(iy0..) {
                    if v > 0.0 {
                        inside += v;
                        share(self.index(iy, iz), v);
                    }
                }
            }
        }
        inside
    }

    /// Calls `share(cell, fraction)` for every cell crossed by the segment from `p` to `q`
    /// (points `[y, z]`, m), with the fraction of the segment inside it; the fractions of a
    /// segment inside the grid sum to 1 to round-off. Returns the fraction inside the grid.
    pub(crate) fn segment_shares(
        &self,
        p: [f64; 2],
        q: [f64; 2],
        mut share: impl FnMut(usize, f64),
    ) -> f64 {
        let mut inside = 0.0;
        let (zlo, zhi) = (p[1].min(q[1]), p[1].max(q[1]));
        let Some((iz0, iz1)) = span(&self.z_edges, self.cells_per_length[1], zlo, zhi) else {
            return inside;
        };
        let (ylo, yhi) = (p[0].min(q[0]), p[0].max(q[0]));
        for shift in self.y_images(ylo, yhi) {
            let Some((iy0, iy1)) = span(
                &self.y_edges,
                self.cells_per_length[0],
                ylo + shift,
                yhi + shift,
            ) else {
                continue;
            };
            let (ps, qs) = ([p[0] + shift, p[1]], [q[0] + shift, q[1]]);
            let along_y = Crossings::new(ps[0], qs[0], &self.y_edges[iy0..=iy1 + 1]);
            let along_z = Crossings::new(ps[1], qs[1], &self.z_edges[iz0..=iz1 + 1]);
            if let (Some(cy), Some(cz)) = (along_y, along_z) {
                // Each grid line's crossing made once: the same fractions as clipping the
                // segment to every cell.
                for (kz, iz) in (iz0..=iz1).enumerate() {
                    let Some(range_z) = cz.range(kz) else {
                        continue;
                    };
                    for (ky, iy) in (iy0..=iy1).enumerate() {
                        let Some(range_y) = cy.range(ky) else {
                            continue;
                        };
                        let f = clipped_fraction(range_y, range_z);
                        if f > 0.0 {
                            inside += f;
                            share(self.index(iy, iz), f);
                        }
                    }
                }
                continue;
            }
            for iz in iz0..=iz1 {
                for iy in iy0..=iy1 {
                    let f = segment_rectangle_overlap_fraction(
                        ps,
                        qs,
                        self.y_edges[iy],
                        self.y_edges[iy + 1],
                        self.z_edges[iz],
                        self.z_edges[iz + 1],
                    );
                    if f > 0.0 {
                        inside += f;
                        share(self.index(iy, iz), f);
                    }
                }
            }
        }
        inside
    }
}

/// Most edges along one axis whose crossings [`Crossings`] keeps (a segment spanning more
/// cells is clipped cell by cell, to the same fractions).
const CROSSED_EDGES: usize = 8;

/// Where a segment meets the edges of a run of cells along one axis, as Liang–Barsky clipping
/// finds it: the parameter `(edge − start) / (end − start)` of each edge, or, for a segment
/// parallel to the edges, where it runs.
#[derive(Debug, Clone, Copy)]
struct Crossings {
    /// Parameters at the edges (forward), or the segment's constant coordinate (parallel).
    at: [f64; CROSSED_EDGES],
    edges: [f64; CROSSED_EDGES],
    count: usize,
    /// Sign of `end − start`: 1, −1 or 0 (parallel).
    direction: i8,
}

impl Crossings {
    /// The crossings of the segment `start → end` with `edges`, or `None` when they are more
    /// than [`CROSSED_EDGES`] or a coordinate is beyond ±4e307 (where the clipping rescales).
    fn new(start: f64, end: f64, edges: &[f64]) -> Option<Self> {
        const HUGE: f64 = 4.0e307;
        let fits = edges.len() <= CROSSED_EDGES
            && [start, end]
                .iter()
                .all(|v| v.is_finite() && v.abs() <= HUGE)
            && edges.iter().all(|v| v.is_finite() && v.abs() <= HUGE);
        if !fits {
            return None;
        }
        let d = end - start;
        let mut crossings = Self {
            at: [start; CROSSED_EDGES],
            edges: [0.0; CROSSED_EDGES],
            count: edges.len(),
            direction: if d > 0.0 {
                1
            } else if d < 0.0 {
                -1
            } else {
                0
            },
        };
        for (k, &e) in edges.iter().enumerate() {
            crossings.edges[k] = e;
            if d != 0.0 {
                crossings.at[k] = (e - start) / d;
            }
        }
        Some(crossings)
    }

    /// For the cell between edges `k` and `k + 1`: the parameters where the segment enters and
    /// leaves its slab (unbounded for a parallel segment inside it), or `None` when the cell
    /// is empty or a parallel segment runs outside it (half-open: `lo ≤ coordinate < hi`).
    fn range(&self, k: usize) -> Option<(f64, f64)> {
        if k + 1 >= self.count {
            return None;
        }
        let (lo, hi) = (self.edges[k], self.edges[k + 1]);
        if hi <= lo {
            return None;
        }
        match self.direction {
            0 => {
                let start = self.at[0];
                (lo <= start && start < hi).then_some((f64::NEG_INFINITY, f64::INFINITY))
            }
            1 => Some((self.at[k], self.at[k + 1])),
            _ => Some((self.at[k + 1], self.at[k])),
        }
    }
}

/// Fraction of a segment (parameter 0 → 1) inside the cell where its y and z slabs are entered
/// and left at `(enter, exit)` each: the Liang–Barsky result.
fn clipped_fraction(y: (f64, f64), z: (f64, f64)) -> f64 {
    let mut t_in = 0.0_f64;
    let mut t_out = 1.0_f64;
    for (enter, exit) in [y, z] {
        t_in = t_in.max(enter);
        t_out = t_out.min(exit);
        if t_out <= t_in {
            return 0.0;
        }
    }
    (t_out - t_in).clamp(0.0, 1.0)
}

/// Reusable buffers for [`Grid::sphere_shares`].
#[derive(Debug, Clone, Default)]
pub(crate) struct GridScratch {
    nodes: Vec<f64>,
    volumes: Vec<f64>,
}

/// Cells per unit length of edges `e` on average (for the uniform first guess of [`slot`]).
fn cells_per_length(e: &[f64]) -> f64 {
    let n = e.len() - 1;
    n as f64 / (e[n] - e[0])
}

/// Index of the half-open cell `[e[k], e[k + 1])` containing `v`, or `None` outside;
/// `per_length` is the edges' [`cells_per_length`] (the uniform first guess).
fn slot(e: &[f64], v: f64, per_length: f64) -> Option<usize> {
    let n = e.len() - 1;
    if !(v >= e[0] && v < e[n]) {
        return None;
    }
    let mut k = ((v - e[0]) * per_length) as usize;
    k = k.min(n - 1);
    // The uniform guess can be off by one at an edge; settle it against the stored edges.
    while k > 0 && e[k] > v {
        k -= 1;
    }
    while k + 1 < n && e[k + 1] <= v {
        k += 1;
    }
    Some(k)
}

/// First and last cell (inclusive) of edges `e` (with their [`cells_per_length`]) meeting the
/// closed interval `[lo, hi]`, or `None` when it misses the grid. Cells touching the interval
/// only at an edge may be included; they receive zero shares.
fn span(e: &[f64], per_length: f64, lo: f64, hi: f64) -> Option<(usize, usize)> {
    let n = e.len() - 1;
    let meets = hi >= e[0] && lo <= e[n] && lo <= hi;
    if !meets {
        return None;
    }
    let first = slot(e, lo.max(e[0]), per_length).unwrap_or(0);
    let last = slot(e, hi, per_length).unwrap_or(n - 1);
    Some((first, last.max(first)))
}

/// Midpoints of consecutive cell edges (same unit as the edges).
pub fn cell_centres(edges: &[f64]) -> Vec<f64> {
    edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
}

#[cfg(test)]
mod tests;
