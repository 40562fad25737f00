//! Placement of generated spheres: random sequential addition or a jittered lattice, both from a
//! seeded generator so the same scene and seed give the same particles.

use crate::math::{Vec3, norm2, sub};
use crate::physics::SphereState;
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
const MAX_FAILED_TRIALS: usize = 20_000;

/// Centres for one generated block that overlap neither each other nor the spheres already in
/// `existing`. On failure returns how many could be placed.
pub fn place_spheres(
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
            count[ax] = ((len / a).floor() as usize).max(1);
            spacing[ax] = len / count[ax] as f64;
            start[ax] = spec.region_min[ax] + 0.5 * spacing[ax];
        } else {
            count[ax] = ((len - d) / a).floor() as usize + 1;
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
    let dom = &scene.domain;
    let max_r = existing.radius.iter().cloned().fold(r, f64::max);
    // Uniform hash grid over the domain with cells of at least two largest radii.
    let mut cells = [1usize; 3];
    let mut size = [0.0; 3];
    for a in 0..3 {
        let len = dom.max[a] - dom.min[a];
        cells[a] = ((len / (2.0 * max_r)).floor() as usize).clamp(1, 512);
        size[a] = len / cells[a] as f64;
    }
    let cell_of = |p: &Vec3| -> [i64; 3] {
        let mut c = [0i64; 3];
        for a in 0..3 {
            c[a] = (((p[a] - dom.min[a]) / size[a]).floor() as i64).clamp(0, cells[a] as i64 - 1);
        }
        c
    };
    let flat =
        |c: [i64; 3]| ((c[2] as usize * cells[1]) + c[1] as usize) * cells[0] + c[0] as usize;
    let mut grid: Vec<Vec<(Vec3, f64)>> = vec![Vec::new(); cells[0] * cells[1] * cells[2]];
    for i in 0..existing.len() {
        grid[flat(cell_of(&existing.position[i]))].push((existing.position[i], existing.radius[i]));
    }
    let min_image = |mut d: Vec3| {
        for a in 0..3 {
            if dom.periodic[a] {
                let l = dom.max[a] - dom.min[a];
                d[a] -= l * (d[a] / l).round();
            }
        }
        d
    };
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
        let c = cell_of(&p);
        let mut free = true;
        'scan: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let mut q = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let mut inside = true;
                    for a in 0..3 {
                        let m = cells[a] as i64;
                        if q[a] < 0 || q[a] >= m {
                            if dom.periodic[a] {
                                q[a] = q[a].rem_euclid(m);
                            } else {
                                inside = false;
                            }
                        }
                    }
                    if !inside {
                        continue;
                    }
                    for (o, ro) in &grid[flat(q)] {
                        let need = r + ro;
                        if norm2(min_image(sub(p, *o))) < need * need {
                            free = false;
                            break 'scan;
                        }
                    }
                }
            }
        }
        if free {
            grid[flat(c)].push((p, r));
            out.push(p);
            failed = 0;
        }
    }
    Ok(out)
}
