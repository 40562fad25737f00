use super::*;
use std::f64::consts::PI;

fn spec(y_periodic: bool) -> GridSpec {
    GridSpec {
        x_length: 0.02,
        y_range: [0.0, 0.1],
        z_range: [-0.01, 0.05],
        cell_size: [0.012, 0.01],
        y_periodic,
    }
}

#[test]
fn cells_fill_the_ranges_and_are_no_larger_than_asked() {
    let g = spec(false).build().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(g.ny(), 9);
    assert_eq!(g.nz(), 6);
    assert_eq!(g.y_edges[9], 0.1);
    assert_eq!(g.z_edges[0], -0.01);
    assert!(g.y_edges.windows(2).all(|w| w[1] - w[0] <= 0.012));
    let total: f64 = (0..g.len()).map(|c| g.cell_volume(c)).sum();
    assert!((total - g.volume()).abs() <= 1e-15 * g.volume());
    assert_eq!(g.cell(g.index(4, 3)), (4, 3));
    // Exactly divisible ranges keep the size.
    let mut s = spec(false);
    s.cell_size = [0.025, 0.015];
    let g = s.build().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((g.ny(), g.nz()), (4, 4));
}

#[test]
fn bad_specs_are_rejected_with_the_field_named() {
    let mut s = spec(false);
    s.cell_size = [0.0, 0.01];
    assert_eq!(s.build().map_err(|e| e.field), Err("grid.cell_size".into()));
    let mut s = spec(false);
    s.y_range = [0.1, 0.1];
    assert_eq!(s.build().map_err(|e| e.field), Err("grid.y_range".into()));
    let mut s = spec(false);
    s.x_length = f64::NAN;
    assert_eq!(s.build().map_err(|e| e.field), Err("grid.x_length".into()));
    let mut s = spec(false);
    s.cell_size = [1e-9, 1e-9];
    assert_eq!(s.build().map_err(|e| e.field), Err("grid.cell_size".into()));
}

#[test]
fn locate_uses_half_open_cells_and_wraps_periodic_y() {
    let g = spec(true).build().unwrap_or_else(|e| panic!("{e}"));
    let h = g.y_edges[1];
    assert_eq!(g.locate(0.0, -0.01), Some(g.index(0, 0)));
    assert_eq!(g.locate(h, -0.01), Some(g.index(1, 0)));
    assert_eq!(g.locate(-0.5 * h, 0.0), Some(g.index(8, 1)));
    assert_eq!(g.locate(0.1 + 0.5 * h, 0.0), Some(g.index(0, 1)));
    assert_eq!(g.locate(0.0, 0.05), None);
    let open = spec(false).build().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(open.locate(-1e-6, 0.0), None);
    assert_eq!(open.locate(f64::NAN, 0.0), None);
}

#[test]
fn spheres_across_a_periodic_edge_keep_their_whole_volume() {
    let r = 0.004;
    let vol = 4.0 / 3.0 * PI * r * r * r;
    let mut scratch = GridScratch::default();
    for y in [-0.003, 0.0, 0.001, 0.0995, 0.1, 0.1021] {
        let g = spec(true).build().unwrap_or_else(|e| panic!("{e}"));
        let mut per_cell = vec![0.0; g.len()];
        let inside = g.sphere_shares(r, y, 0.02, &mut scratch, |c, v| per_cell[c] += v);
        let summed: f64 = per_cell.iter().sum();
        assert!(
            (inside - vol).abs() <= 1e-14 * vol,
            "y = {y}: {inside} vs {vol}"
        );
        assert!((summed - vol).abs() <= 1e-14 * vol);
        // Without periodicity only the part inside [0, 0.1] is kept.
        let open = spec(false).build().unwrap_or_else(|e| panic!("{e}"));
        let kept = open.sphere_shares(r, y, 0.02, &mut scratch, |_, _| {});
        let t = ((y.min(0.1 - y)) / r).clamp(-1.0, 1.0);
        let expected = vol - PI / 3.0 * (1.0 - t).powi(2) * (2.0 + t) * r * r * r;
        assert!(
            (kept - expected).abs() <= 1e-13 * vol,
            "y = {y}: {kept} vs {expected}"
        );
    }
}

#[test]
fn segments_across_a_periodic_edge_are_shared_along_their_length() {
    let g = spec(true).build().unwrap_or_else(|e| panic!("{e}"));
    let mut per_cell = vec![0.0; g.len()];
    // From y = 0.095 to y = 0.105 ≡ 0.005 at constant z: half in the last column, half in
    // the first.
    let inside = g.segment_shares([0.095, 0.001], [0.105, 0.001], |c, f| per_cell[c] += f);
    assert!((inside - 1.0).abs() <= 1e-14);
    let (last, first) = (g.index(8, 1), g.index(0, 1));
    assert!((per_cell[last] - 0.5).abs() <= 1e-12, "{}", per_cell[last]);
    assert!(
        (per_cell[first] - 0.5).abs() <= 1e-12,
        "{}",
        per_cell[first]
    );
    // A segment leaving the top of the grid keeps only its inside part.
    let kept = g.segment_shares([0.05, 0.04], [0.05, 0.06], |_, _| {});
    assert!((kept - 0.5).abs() <= 1e-12);
}

#[test]
fn segment_shares_are_the_clipped_fractions_bit_for_bit() {
    // Crossings made once per grid line against Liang–Barsky clipping cell by cell, for
    // segments of every direction (axis-parallel and points too), periodic or not.
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut compared = 0;
    for periodic in [false, true] {
        let g = spec(periodic).build().unwrap_or_else(|e| panic!("{e}"));
        for case in 0..4000 {
            let p = [unit() * 0.12 - 0.01, unit() * 0.07 - 0.015];
            let mut q = [p[0] + (unit() - 0.5) * 0.05, p[1] + (unit() - 0.5) * 0.05];
            match case % 8 {
                0 => q[0] = p[0],
                1 => q[1] = p[1],
                2 => q = p,
                // On a grid line.
                3 => q[0] = g.y_edges[3],
                _ => {}
            }
            let mut got = vec![0.0; g.len()];
            g.segment_shares(p, q, |c, f| got[c] += f);
            let mut want = vec![0.0; g.len()];
            for shift in g.y_images(p[0].min(q[0]), p[0].max(q[0])) {
                for iz in 0..g.nz() {
                    for iy in 0..g.ny() {
                        let f = segment_rectangle_overlap_fraction(
                            [p[0] + shift, p[1]],
                            [q[0] + shift, q[1]],
                            g.y_edges[iy],
                            g.y_edges[iy + 1],
                            g.z_edges[iz],
                            g.z_edges[iz + 1],
                        );
                        if f > 0.0 {
                            want[g.index(iy, iz)] += f;
                        }
                    }
                }
            }
            for (c, (a, b)) in got.iter().zip(&want).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "case {case}, cell {c}: {a} vs {b}"
                );
            }
            compared += 1;
        }
    }
    assert_eq!(compared, 8000);
}
