//! Placement of generated spheres: random sequential addition or a jittered lattice, both from a
//! seeded generator so the same scene and seed give the same particles.

use crate::math::{Vec3, norm2, sub};
use crate::physics::SphereState;
use crate::physics::neighbour::{grid_cells, max_grid_cells};
use lsc_shared::scene::{Arrangement, GenerateSpec, Scene};

/// Seeded pseudo-random generator (xoshiro256**, seeded by SplitMix64): small, fast, and the same
/// numbers on every platform.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Self {
            s: [next(), next(), next(), next()],
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let r = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        r
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Spacing of the lattice arrangement in diameters.
const LATTICE_SPACING: f64 = 1.05;
/// Largest random displacement of a lattice site in diameters.
const LATTICE_JITTER: f64 = 0.02;
/// Consecutive failed random trials after which random sequential addition gives up.
pub(super) const MAX_FAILED_TRIALS: usize = 20_000;

/// Centres for one generated block that overlap neither each other nor the spheres already in
/// `existing`. On failure returns how many could be placed.
pub(crate) fn place_spheres(
    spec: &GenerateSpec,
    existing: &SphereState,
    scene: &Scene,
    rng: &mut Rng,
) -> Result<Vec<Vec3>, usize> {
    match spec.arrangement {
        Arrangement::Lattice => lattice(spec, scene, rng),
        Arrangement::Random => random(spec, existing, scene, rng),
    }
}

/// Most lattice sites along one axis: 2²¹, so that the sites of a box (2⁶³) fit a count.
const MAX_LATTICE_SITES_PER_AXIS: f64 = (1u64 << 21) as f64;

/// Whole lattice sites in `spacings` (floored), at most [`MAX_LATTICE_SITES_PER_AXIS`] (a
/// diameter of 5e-324 made the count overflow).
fn lattice_sites(spacings: f64) -> usize {
    let n = spacings.floor();
    if n.is_nan() || n < 0.0 {
        0
    } else {
        n.min(MAX_LATTICE_SITES_PER_AXIS) as usize
    }
}

fn lattice(spec: &GenerateSpec, scene: &Scene, rng: &mut Rng) -> Result<Vec<Vec3>, usize> {
    let d = spec.diameter;
    let a = LATTICE_SPACING * d;
    let mut count = [0usize; 3];
    let mut spacing = [a; 3];
    let mut start = [0.0; 3];
    for ax in 0..3 {
        let len = spec.region_max[ax] - spec.region_min[ax];
        let full = scene.domain.periodic[ax]
            && spec.region_min[ax] <= scene.domain.min[ax]
            && spec.region_max[ax] >= scene.domain.max[ax];
        if full {
            // The lattice closes on itself across the periodic boundary.
            count[ax] = lattice_sites(len / a).max(1);
            spacing[ax] = len / count[ax] as f64;
            start[ax] = spec.region_min[ax] + 0.5 * spacing[ax];
        } else {
            count[ax] = lattice_sites((len - d) / a + 1.0);
            start[ax] =
                spec.region_min[ax] + 0.5 * d + 0.5 * (len - d - (count[ax] - 1) as f64 * a);
        }
    }
    let available = count[0] * count[1] * count[2];
    if spec.count > available {
        return Err(available);
    }
    let mut out = Vec::with_capacity(spec.count);
    'fill: for k in 0..count[2] {
        for j in 0..count[1] {
            for i in 0..count[0] {
                if out.len() == spec.count {
                    break 'fill;
                }
                let idx = [i, j, k];
                let mut p = [0.0; 3];
                for ax in 0..3 {
                    p[ax] = start[ax]
                        + idx[ax] as f64 * spacing[ax]
                        + rng.range(-LATTICE_JITTER, LATTICE_JITTER) * d;
                }
                out.push(p);
            }
        }
    }
    Ok(out)
}

fn random(
    spec: &GenerateSpec,
    existing: &SphereState,
    scene: &Scene,
    rng: &mut Rng,
) -> Result<Vec<Vec3>, usize> {
    let r = 0.5 * spec.diameter;
    let max_r = existing.radius.iter().cloned().fold(r, f64::max);
    let mut grid = InsertionGrid::new(scene, 2.0 * max_r, existing.len() + spec.count);
    for i in 0..existing.len() {
        grid.insert(existing.position[i], existing.radius[i]);
    }
    let mut out = Vec::with_capacity(spec.count);
    let mut failed = 0usize;
    while out.len() < spec.count {
        if failed == MAX_FAILED_TRIALS {
            return Err(out.len());
        }
        failed += 1;
        let mut p = [0.0; 3];
        for a in 0..3 {
            p[a] = rng.range(spec.region_min[a] + r, spec.region_max[a] - r);
        }
        if !grid.overlaps(p, r) {
            grid.insert(p, r);
            out.push(p);
            failed = 0;
        }
    }
    Ok(out)
}

/// Hash grid of sphere centres for overlap checks during insertion (generated spheres and filled
/// bodies alike).
pub(super) struct InsertionGrid {
    lo: Vec3,
    size: Vec3,
    cells: [usize; 3],
    periodic: [bool; 3],
    length: Vec3,
    items: Vec<Vec<(Vec3, f64)>>,
}

impl InsertionGrid {
    /// A grid over the domain for about `items` centres (its cell count follows them: a
    /// domain-only scene allocated 256³ empty cells, 389 MB).
    pub(super) fn new(scene: &Scene, reach: f64, items: usize) -> Self {
        let d = &scene.domain;
        let mut size = [0.0; 3];
        let mut length = [0.0; 3];
        for a in 0..3 {
            length[a] = d.max[a] - d.min[a];
        }
        let cells = grid_cells(length, reach, max_grid_cells(items));
        for a in 0..3 {
            size[a] = length[a] / cells[a] as f64;
        }
        Self {
            lo: d.min,
            size,
            cells,
            periodic: d.periodic,
            length,
            items: vec![Vec::new(); cells[0] * cells[1] * cells[2]],
        }
    }

    fn cell(&self, p: Vec3) -> [i64; 3] {
        let mut c = [0i64; 3];
        for a in 0..3 {
            let f = ((p[a] - self.lo[a]) / self.size[a]).floor() as i64;
            c[a] = if self.periodic[a] {
                f.rem_euclid(self.cells[a] as i64)
            } else {
                f.clamp(0, self.cells[a] as i64 - 1)
            };
        }
        c
    }

    fn flat(&self, c: [i64; 3]) -> usize {
        (c[2] as usize * self.cells[1] + c[1] as usize) * self.cells[0] + c[0] as usize
    }

    /// Add a sphere of radius `r` at `p`.
    pub(super) fn insert(&mut self, p: Vec3, r: f64) {
        let k = self.flat(self.cell(p));
        self.items[k].push((p, r));
    }

    /// Whether a sphere of radius `r` at `p` overlaps one inserted before (periodic images too).
    pub(super) fn overlaps(&self, p: Vec3, r: f64) -> bool {
        let c = self.cell(p);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let mut q = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let mut inside = true;
                    for a in 0..3 {
                        let m = self.cells[a] as i64;
                        if q[a] < 0 || q[a] >= m {
                            if self.periodic[a] {
                                q[a] = q[a].rem_euclid(m);
                            } else {
                                inside = false;
                            }
                        }
                    }
                    if !inside {
                        continue;
                    }
                    for (o, ro) in &self.items[self.flat(q)] {
                        let mut d = sub(p, *o);
                        for a in 0..3 {
                            if self.periodic[a] {
                                d[a] -= self.length[a] * (d[a] / self.length[a]).round();
                            }
                        }
                        if norm2(d) < (r + ro) * (r + ro) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}
