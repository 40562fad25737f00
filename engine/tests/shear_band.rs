//! The shear band and the free surface of a synthetic shear profile (erf fit, band mask,
//! surface height and its depression).

mod analysis_support;

use analysis_support::*;
use lsc_engine::analysis::{Field, GridSpec};

#[test]
fn band_and_surface_of_a_synthetic_shear_profile() {
    // A simple-cubic lattice of touching spheres, 24 d wide and 8 layers deep (one layer less
    // within 2 d of the band centre: a depression of one diameter), moving along x with
    // v_x = A erf((y − y_c)/w): the erf fit must find y_c and w (widened a little by the
    // coarse-graining over spheres), the band mask must sit around y_c, h(y) must dip by d.
    let (amplitude, yc, w) = (0.019, 12.0 * D, 3.0 * D);
    let (ny, nz) = (24, 8);
    let mut spheres = Vec::new();
    for k in 0..2 {
        for j in 0..ny {
            let y = (j as f64 + 0.5) * D;
            let layers = if (y - yc).abs() < 2.0 * D { nz - 1 } else { nz };
            for l in 0..layers {
                let v = amplitude * statrs::function::erf::erf((y - yc) / w);
                spheres.push((
                    [(k as f64 + 0.5) * D, y, (l as f64 + 0.5) * D],
                    [v, 0.0, 0.0],
                    0.5 * D,
                ));
            }
        }
    }
    let state = state_of(&spheres);
    let g = grid(GridSpec {
        x_length: 2.0 * D,
        y_range: [0.0, ny as f64 * D],
        z_range: [0.0, (nz + 2) as f64 * D],
        cell_size: [0.5 * D, 0.5 * D],
        y_periodic: false,
    });
    let d = derive_one(g.clone(), &[Field::ShearBand], &state, &[]);
    let centre = d
        .z_profile("band_centre")
        .unwrap_or_else(|| panic!("no centre"));
    let width = d
        .z_profile("band_width")
        .unwrap_or_else(|| panic!("no width"));
    let zc = g.z_centres();
    for iz in 0..g.nz() {
        if zc[iz] < 6.0 * D {
            eprintln!(
                "z = {:.2} d: band centre {:.3} d, width {:.3} d",
                zc[iz] / D,
                centre[iz] / D,
                width[iz] / D
            );
            assert!(
                (centre[iz] - yc).abs() < 1e-6 * D,
                "row {iz}: {}",
                centre[iz]
            );
            assert!(
                (width[iz] / w - 1.0).abs() < 0.05,
                "row {iz}: {}",
                width[iz]
            );
        }
    }
    // Band cells: the mask of the densest rows spans the centre symmetrically.
    let band = field(&d, "shear_band");
    let row = g.nz() / 2 - 1;
    let in_band: Vec<f64> = (0..g.ny())
        .filter(|&iy| band[g.index(iy, row)] > 0.5)
        .map(|iy| g.y_centres()[iy])
        .collect();
    assert!(!in_band.is_empty());
    let mid = 0.5 * (in_band[0] + in_band[in_band.len() - 1]);
    assert!((mid - yc).abs() < 1e-9, "{in_band:?}");
    let h = d
        .y_profile("surface_height")
        .unwrap_or_else(|| panic!("no h(y)"));
    let yc_cells = g.y_centres();
    let far = h[1];
    let near = h[yc_cells.iter().position(|&y| y > yc).unwrap_or(0)];
    eprintln!(
        "surface: {:.3} d far from the band, {:.3} d at it",
        far / D,
        near / D
    );
    assert!(((far - near) / D - 1.0).abs() < 0.05);
    let depression = d.scalar("surface_depression_band").unwrap_or(f64::NAN);
    eprintln!("surface depression at the band: {:.3} d", depression / D);
    assert!(
        depression > 0.5 * D && depression < 1.05 * D,
        "{depression}"
    );
}
