//! The paper's constants, written once: grain size, shear speed, run length, number of grains and
//! the 13 grain shapes. Presets, shapes, benchmarks and verification read them from here.

use lsc_shared::scene::{Layout, ShapeSpec};

/// Volume-equivalent diameter d_p of the paper's grains (and of its wall spheres), m.
pub const PAPER_DIAMETER: f64 = 8.55e-3;
/// Grains per paper run.
pub(crate) const PAPER_BODIES: usize = 4318;
/// Shear velocity V of the paper (the walls move at ∓V/2), m/s.
pub const PAPER_SHEAR_VELOCITY: f64 = 0.038;
/// Simulated length of a paper run, s.
pub(crate) const PAPER_DURATION: f64 = 100.0;

/// All 13 shapes of the paper: touching AR = 1…5 (n = AR; AR = 1 is the single sphere),
/// overlapping AR = 1.2, 1.4, 1.6, 1.8 with n = 2 and AR = 2, 3, 4, 5 with n = 3, 5, 7, 9.
///
/// For AR = 1.2…1.8 we use n = 2: two overlapping spheres reach any AR in (1, 2], it is the
/// fewest subspheres that can (n must exceed AR for overlap), and it is the natural extension
/// of the single sphere (AR = 1) towards the AR = 2 shapes.
pub fn paper_shapes() -> Vec<ShapeSpec> {
    let touching = (1..=5).map(|n| ShapeSpec {
        aspect_ratio: n as f64,
        layout: Layout::Touching,
        subspheres: n,
    });
    let overlapping = [
        (1.2, 2),
        (1.4, 2),
        (1.6, 2),
        (1.8, 2),
        (2.0, 3),
        (3.0, 5),
        (4.0, 7),
        (5.0, 9),
    ]
    .into_iter()
    .map(|(aspect_ratio, subspheres)| ShapeSpec {
        aspect_ratio,
        layout: Layout::Overlapping,
        subspheres,
    });
    touching.chain(overlapping).collect()
}

/// The paper's AR series of one subsphere layout, by rising AR: the single sphere (AR 1, in
/// both series) and then that layout's shapes.
pub(crate) fn paper_series(layout: Layout) -> Vec<ShapeSpec> {
    paper_shapes()
        .into_iter()
        .filter(|s| s.subspheres == 1 || s.layout == layout)
        .collect()
}

/// The short name of a layout in preset names: `overlap` or `touching`.
pub(crate) fn layout_suffix(layout: Layout) -> &'static str {
    match layout {
        Layout::Overlapping => "overlap",
        Layout::Touching => "touching",
    }
}

/// The paper's longest grain: aspect ratio 5 from 9 overlapping subspheres (d_s ≈ 0.54 d_p for
/// the volume of a d_p sphere), whose subsphere contacts are the smallest and stiffest.
pub fn aspect_ratio_five() -> ShapeSpec {
    ShapeSpec {
        aspect_ratio: 5.0,
        layout: Layout::Overlapping,
        subspheres: 9,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thirteen_shapes_and_two_series_of_the_paper() {
        assert_eq!(paper_shapes().len(), 13);
        let overlap = paper_series(Layout::Overlapping);
        let touching = paper_series(Layout::Touching);
        assert_eq!(overlap.len(), 9);
        assert_eq!(touching.len(), 5);
        for series in [&overlap, &touching] {
            assert_eq!(series[0].subspheres, 1);
            assert!(
                series
                    .windows(2)
                    .all(|w| w[0].aspect_ratio < w[1].aspect_ratio)
            );
        }
        assert_eq!(aspect_ratio_five(), *overlap.last().unwrap());
    }
}
