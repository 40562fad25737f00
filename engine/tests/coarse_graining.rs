//! Coarse-graining of one state on the grid: exact volume shares (simple-cubic lattice, a
//! sphere split by cell corners), the packing fraction summing to the solid volume, and the
//! kinetic stress as the mass-weighted fluctuation about the local mean.

mod analysis_support;

use analysis_support::*;
use lsc_engine::analysis::overlap::sphere_prism_overlap_volume;
use lsc_engine::analysis::{Field, GridSpec};
use lsc_engine::physics::SphereState;
use std::f64::consts::PI;

#[test]
fn simple_cubic_lattice_has_pi_over_six_in_interior_cells() {
    // Touching spheres on a simple-cubic lattice of spacing d, 3 per x period.
    let (nx, n) = (3, 8);
    let mut spheres = Vec::new();
    for k in 0..nx {
        for j in 0..n {
            for l in 0..n {
                let c = |i: usize| (i as f64 + 0.5) * D;
                spheres.push(([c(k), c(j), c(l)], [0.0; 3], 0.5 * D));
            }
        }
    }
    let state = state_of(&spheres);
    let target = PI / 6.0;
    // Cells of d/2 aligned with the lattice (each a quarter of a unit cell), then cells of d
    // and of 0.7 d shifted by an arbitrary offset (interior cells only: the lattice ends at 0
    // and 8 d).
    for (size, offset, interior_margin) in [
        (0.5 * D, 0.0, 0.0),
        (D, 0.37 * D, D),
        (0.7 * D, 0.21 * D, D),
    ] {
        // A range of whole cells of `size` covering the lattice with a margin.
        let lo = offset - D;
        let hi = lo + ((n as f64 + 2.0) * D / size).ceil() * size;
        let g = grid(GridSpec {
            x_length: nx as f64 * D,
            y_range: [lo, hi],
            z_range: [lo, hi],
            cell_size: [size, size],
            y_periodic: false,
        });
        let d = derive_one(g.clone(), &[Field::PackingFraction], &state, &[]);
        let phi = field(&d, "packing_fraction");
        let mut checked = 0;
        for (c, &p) in phi.iter().enumerate() {
            let (iy, iz) = g.cell(c);
            let inside = |e: &[f64], i: usize| {
                e[i] >= interior_margin && e[i + 1] <= n as f64 * D - interior_margin
            };
            if inside(&g.y_edges, iy) && inside(&g.z_edges, iz) {
                // A cell of size d (any offset) or of d/2 aligned sees exactly π/6; a cell of
                // 0.7 d does not in general, so only the average over a d-periodic block is
                // exact there: check it separately below.
                if size != 0.7 * D {
                    assert!((p - target).abs() <= 1e-12, "size {size} cell {c}: {p}");
                    checked += 1;
                }
            }
        }
        if size == 0.7 * D {
            // 10 cells of 0.7 d span 7 d, a whole number of lattice periods, so the mean over a
            // 10 × 10 block inside the lattice is exactly π/6.
            let first = g.y_edges.iter().position(|&e| e >= 0.0).unwrap_or(0);
            assert!(g.y_edges[first + 10] <= n as f64 * D);
            let mut sum = 0.0;
            for iz in first..first + 10 {
                for iy in first..first + 10 {
                    sum += phi[g.index(iy, iz)];
                }
            }
            let mean = sum / 100.0;
            assert!((mean - target).abs() <= 1e-12, "0.7 d block mean {mean}");
            checked += 1;
        }
        assert!(checked > 0);
    }
}

#[test]
fn packing_fraction_times_cell_volume_sums_to_the_solid_volume() {
    // Random polydisperse spheres, some across the periodic y edge.
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (ly, lz) = (10.0 * D, 8.0 * D);
    let spheres: Vec<_> = (0..400)
        .map(|_| {
            let r = (0.3 + 0.4 * uniform()) * D;
            (
                [
                    uniform() * 5.0 * D,
                    uniform() * ly,
                    r + uniform() * (lz - 2.0 * r),
                ],
                [0.0; 3],
                r,
            )
        })
        .collect();
    let state = state_of(&spheres);
    let total: f64 = spheres.iter().map(|s| sphere_volume(s.2)).sum();
    for size in [0.5 * D, 0.31 * D, 1.7 * D] {
        let g = grid(GridSpec {
            x_length: 5.0 * D,
            y_range: [0.0, ly],
            z_range: [0.0, lz],
            cell_size: [size, size],
            y_periodic: true,
        });
        let s = sample(g.clone(), &[Field::PackingFraction], &state, &[]);
        let sum: f64 = s.values()[..g.len()]
            .iter()
            .enumerate()
            .map(|(c, phi)| phi * g.cell_volume(c))
            .sum();
        let rel = (sum - total).abs() / total;
        eprintln!(
            "cell {:.3} d: Σ φ V = {sum:e} m³ vs {total:e} m³, rel {rel:e}",
            size / D
        );
        assert!(rel <= 1e-13, "rel {rel}");
        assert!((s.solid_volume_in_grid - total).abs() <= 1e-13 * total);
        assert!((s.solid_volume - total).abs() <= 1e-13 * total);
    }
}

#[test]
fn sphere_split_by_cell_corners_gets_exact_shares() {
    let r = 0.5 * D;
    let h = 0.5 * D;
    let spec = GridSpec {
        x_length: 2.0 * D,
        y_range: [0.0, 4.0 * h],
        z_range: [0.0, 4.0 * h],
        cell_size: [h, h],
        y_periodic: false,
    };
    let g = grid(spec);
    let vol = sphere_volume(r);
    let share = |state: &SphereState, iy: usize, iz: usize| {
        let s = sample(g.clone(), &[Field::PackingFraction], state, &[]);
        let c = g.index(iy, iz);
        s.values()[c] * g.cell_volume(c)
    };
    // Centre on the grid node (2h, 2h) with radius h: the four cells meeting there each hold
    // exactly a quarter.
    let at_node = state_of(&[([0.3 * D, 2.0 * h, 2.0 * h], [0.0; 3], r)]);
    let corner_cells = [(1, 1), (2, 1), (1, 2), (2, 2)];
    let first = share(&at_node, 1, 1);
    for (iy, iz) in corner_cells {
        let v = share(&at_node, iy, iz);
        assert!((v - first).abs() <= 1e-15 * vol, "{v} vs {first}");
        assert!(
            (v - 0.25 * vol).abs() <= 1e-14 * vol,
            "{v} vs {}",
            0.25 * vol
        );
    }
    // Off-node: every cell's share equals the closed form for that cell, and they sum to V.
    let off = state_of(&[([0.0, 1.63 * h, 2.41 * h], [0.0; 3], r)]);
    let s = sample(g.clone(), &[Field::PackingFraction], &off, &[]);
    let mut sum = 0.0;
    for c in 0..g.len() {
        let (iy, iz) = g.cell(c);
        let v = s.values()[c] * g.cell_volume(c);
        let expected = sphere_prism_overlap_volume(
            r,
            1.63 * h,
            2.41 * h,
            g.y_edges[iy],
            g.y_edges[iy + 1],
            g.z_edges[iz],
            g.z_edges[iz + 1],
        );
        assert!(
            (v - expected).abs() <= 1e-14 * vol,
            "cell {c}: {v} vs {expected}"
        );
        sum += v;
    }
    assert!((sum - vol).abs() <= 1e-14 * vol);
    // Centre on a cell edge midway between nodes: halves on either side.
    let on_edge = state_of(&[([0.0, 2.0 * h, 2.5 * h], [0.0; 3], 0.5 * h)]);
    let left = share(&on_edge, 1, 2);
    let right = share(&on_edge, 2, 2);
    let half = 0.5 * sphere_volume(0.5 * h);
    assert!((left - half).abs() <= 1e-14 * half && (right - half).abs() <= 1e-14 * half);
}

#[test]
fn kinetic_stress_is_the_mass_weighted_fluctuation_about_the_local_mean() {
    // Two equal spheres in one cell moving at ±u (plus a common drift w): mean w, σᵏ_xx =
    // 2 m u² / V, no other component.
    let (u, w) = (0.3, 0.05);
    let r = 0.4 * D;
    let state = state_of(&[
        ([0.0, 1.0 * D, 1.0 * D], [w + u, 0.0, 0.0], r),
        ([0.0, 2.9 * D, 2.7 * D], [w - u, 0.0, 0.0], r),
    ]);
    let g = grid(GridSpec {
        x_length: 2.0 * D,
        y_range: [0.0, 4.0 * D],
        z_range: [0.0, 4.0 * D],
        cell_size: [4.0 * D, 4.0 * D],
        y_periodic: false,
    });
    let volume = g.cell_volume(0);
    let d = derive_one(g, &[Field::KineticStress], &state, &[]);
    let m = state.mass[0];
    let xx = field(&d, "kinetic_stress_xx")[0];
    assert!((xx - 2.0 * m * u * u / volume).abs() <= 1e-12 * xx, "{xx}");
    assert!((field(&d, "velocity_x")[0] - w).abs() <= 1e-14);
    for other in [
        "kinetic_stress_yy",
        "kinetic_stress_zz",
        "kinetic_stress_xy",
    ] {
        assert_eq!(field(&d, other)[0], 0.0, "{other}");
    }
}
