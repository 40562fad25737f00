//! Rigid multisphere grain templates (Rahim et al., "Alignment-induced depression and shear
//! thinning of anisotropic granular media").
//!
//! A shape is `n` equal subspheres of diameter `d_s` whose centres lie on the body x-axis,
//! equally spaced by `s` and centred about the origin. Its aspect ratio is
//! `AR = length / d_s` with `length = (n − 1)·s + d_s`. Every template is scaled so that its
//! exact union volume equals that of a sphere of the given equivalent diameter `d_p`
//! (`V = π d_p³ / 6`).
//!
//! Volume and inertia are those of the *union* of the subspheres, not the sum of spheres. The
//! union is a solid of revolution whose radius profile is `r(x) = max_k sqrt(R² − (x − c_k)²)`.
//! For equal spheres the dominating sphere switches at the midpoint between adjacent centres,
//! so the union is the disjoint union, over spheres, of each sphere clipped to its Voronoi slab
//! (end spheres unbounded on their outer side). Each clipped piece is a sphere cut by two
//! parallel planes, whose moments are closed-form polynomials of the cut heights; no quadrature
//! or iteration is involved, so the results are exact to round-off.

use std::f64::consts::PI;
use std::fmt;

use serde::Serialize;

/// Largest accepted subsphere count; guards against absurd allocations from bad input.
pub(crate) const MAX_SUBSPHERES: usize = 1000;

/// Smallest and largest accepted aspect ratio (the range studied in the paper).
const ASPECT_RATIO_RANGE: (f64, f64) = (1.0, 5.0);

pub use lsc_shared::scene::{Layout, ShapeSpec};

/// Invalid shape parameter: which field, the offending value and what would be accepted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShapeError {
    /// Name of the offending field, e.g. `"aspect_ratio"`.
    pub field: &'static str,
    /// The rejected value, as text.
    pub value: String,
    /// Human-readable description of the accepted values.
    pub allowed: String,
}

impl ShapeError {
    fn new(field: &'static str, value: impl Into<String>, allowed: impl Into<String>) -> Self {
        Self {
            field,
            value: value.into(),
            allowed: allowed.into(),
        }
    }
}

impl fmt::Display for ShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "shape.{} = {}: allowed {}",
            self.field, self.value, self.allowed
        )
    }
}

impl std::error::Error for ShapeError {}

/// A validated multisphere template scaled to a given volume, with exact union mass properties.
///
/// The body frame has its origin at the centre of mass (by symmetry) and its x-axis along the
/// line of centres, so the inertia tensor is diagonal: `diag(I_axial, I_transverse, I_transverse)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapeTemplate {
    /// End-to-end length divided by subsphere diameter, dimensionless.
    pub aspect_ratio: f64,
    /// Touching or overlapping arrangement.
    pub layout: Layout,
    /// Number of subspheres.
    pub subspheres: usize,
    /// Diameter of every subsphere, m.
    pub subsphere_diameter: f64,
    /// Centre-to-centre distance of adjacent subspheres, m (0 for a single sphere).
    pub spacing: f64,
    /// End-to-end length along the axis, `(n − 1)·spacing + subsphere_diameter`, m.
    pub length: f64,
    /// Exact volume of the union of the subspheres, m³.
    pub volume: f64,
    /// Principal moments of inertia per unit density `[axial, transverse, transverse]`, m⁵.
    pub unit_density_principal_moments: [f64; 3],
    /// Subsphere centres in the body frame, ordered along +x, m.
    pub offsets: Vec<[f64; 3]>,
}

impl ShapeTemplate {
    /// Validates `spec` and builds the template whose union volume equals that of a sphere of
    /// diameter `equivalent_diameter` (m).
    pub fn new(spec: ShapeSpec, equivalent_diameter: f64) -> Result<Self, ShapeError> {
        if !(equivalent_diameter.is_finite() && equivalent_diameter > 0.0) {
            return Err(ShapeError::new(
                "equivalent_diameter",
                equivalent_diameter.to_string(),
                "a finite diameter > 0 m",
            ));
        }
        let spacing_ratio = validate(&spec)?;
        let n = spec.subspheres;

        // Dimensionless template with d_s = 1, then scale: volume ∝ d_s³, inertia ∝ d_s⁵.
        let unit = union_moments(n, spacing_ratio);
        let target_volume = PI * equivalent_diameter.powi(3) / 6.0;
        let d_s = (target_volume / unit.volume).cbrt();
        let spacing = spacing_ratio * d_s;
        let d5 = d_s.powi(5);
        let axial = unit.axial * d5;
        let transverse = unit.transverse * d5;

        Ok(Self {
            aspect_ratio: spec.aspect_ratio,
            layout: spec.layout,
            subspheres: n,
            subsphere_diameter: d_s,
            spacing,
            length: (n - 1) as f64 * spacing + d_s,
            volume: unit.volume * d_s.powi(3),
            unit_density_principal_moments: [axial, transverse, transverse],
            offsets: centres(n, spacing).map(|x| [x, 0.0, 0.0]).collect(),
        })
    }

    /// Mass for a material density `density` (kg/m³), kg.
    pub fn mass(&self, density: f64) -> f64 {
        density * self.volume
    }

    /// Principal moments of inertia `[axial, transverse, transverse]` about the centre of mass
    /// for a material density `density` (kg/m³), kg m².
    pub fn principal_moments(&self, density: f64) -> [f64; 3] {
        self.unit_density_principal_moments.map(|i| density * i)
    }

    /// The spec this template was built from.
    pub fn spec(&self) -> ShapeSpec {
        ShapeSpec {
            aspect_ratio: self.aspect_ratio,
            layout: self.layout,
            subspheres: self.subspheres,
        }
    }
}

/// Checks `spec` and returns the spacing in units of the subsphere diameter, `s / d_s`.
fn validate(spec: &ShapeSpec) -> Result<f64, ShapeError> {
    let ar = spec.aspect_ratio;
    let n = spec.subspheres;
    let (ar_min, ar_max) = ASPECT_RATIO_RANGE;
    if !(ar.is_finite() && (ar_min..=ar_max).contains(&ar)) {
        return Err(ShapeError::new(
            "aspect_ratio",
            ar.to_string(),
            format!("a finite number in [{ar_min}, {ar_max}]"),
        ));
    }
    if !(1..=MAX_SUBSPHERES).contains(&n) {
        return Err(ShapeError::new(
            "subspheres",
            n.to_string(),
            format!("an integer in [1, {MAX_SUBSPHERES}]"),
        ));
    }
    if ar == 1.0 && n != 1 {
        return Err(ShapeError::new(
            "subspheres",
            n.to_string(),
            "1 for aspect_ratio = 1 (a single sphere)",
        ));
    }
    match spec.layout {
        Layout::Touching => {
            if ar.fract() != 0.0 {
                return Err(ShapeError::new(
                    "aspect_ratio",
                    ar.to_string(),
                    "an integer in [1, 5] for layout touching",
                ));
            }
            if n as f64 != ar {
                return Err(ShapeError::new(
                    "subspheres",
                    n.to_string(),
                    format!("{ar} (equal to aspect_ratio) for layout touching"),
                ));
            }
            Ok(if n == 1 { 0.0 } else { 1.0 })
        }
        Layout::Overlapping => {
            if ar <= 1.0 {
                return Err(ShapeError::new(
                    "aspect_ratio",
                    ar.to_string(),
                    format!(
                        "> 1 and ≤ {ar_max} for layout overlapping (use touching for a single sphere)"
                    ),
                ));
            }
            if n < 2 {
                return Err(ShapeError::new(
                    "subspheres",
                    n.to_string(),
                    "≥ 2 for layout overlapping",
                ));
            }
            let spacing_ratio = (ar - 1.0) / (n - 1) as f64;
            if spacing_ratio >= 1.0 {
                return Err(ShapeError::new(
                    "subspheres",
                    n.to_string(),
                    format!(
                        "an integer > aspect_ratio ({ar}) for layout overlapping \
                         (spacing must be < subsphere diameter)"
                    ),
                ));
            }
            Ok(spacing_ratio)
        }
    }
}

/// Centre positions along x of `n` subspheres spaced by `spacing`, centred about 0.
fn centres(n: usize, spacing: f64) -> impl Iterator<Item = f64> {
    let mid = (n - 1) as f64 / 2.0;
    (0..n).map(move |k| (k as f64 - mid) * spacing)
}

/// Mass properties per unit density of a solid of revolution about the x-axis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Moments {
    /// ∫ dV.
    volume: f64,
    /// ∫ x dV.
    first: f64,
    /// ∫ (y² + z²) dV, moment about the x-axis.
    axial: f64,
    /// ∫ (x² + z²) dV, moment about the y-axis through the origin.
    transverse: f64,
}

impl std::ops::AddAssign for Moments {
    fn add_assign(&mut self, o: Self) {
        self.volume += o.volume;
        self.first += o.first;
        self.axial += o.axial;
        self.transverse += o.transverse;
    }
}

/// Exact moments of the union of `n` unit-diameter spheres spaced by `spacing_ratio`
/// (`≤ 1`), each sphere clipped to its Voronoi slab.
fn union_moments(n: usize, spacing_ratio: f64) -> Moments {
    let r = 0.5;
    let half_gap = (spacing_ratio / 2.0).min(r);
    let mut total = Moments::default();
    for (k, c) in centres(n, spacing_ratio).enumerate() {
        let lo = if k == 0 { -r } else { -half_gap };
        let hi = if k + 1 == n { r } else { half_gap };
        total += sphere_slab(r, c, lo, hi);
    }
    total
}

/// Moments of the part of a sphere (radius `r`, centre `(c, 0, 0)`) between the planes
/// `x = c + lo` and `x = c + hi`, with `−r ≤ lo ≤ hi ≤ r`.
///
/// With `u = x − c` the disc radius is `ρ² = r² − u²`, and
/// `dV = π ρ² du`, `d(∫x dV) = π ρ² (c + u) du`, `d I_axial = π ρ⁴/2 du`,
/// `d I_transverse = (π ρ⁴/4 + π ρ² (c + u)²) du`; all are polynomials in `u`.
fn sphere_slab(r: f64, c: f64, lo: f64, hi: f64) -> Moments {
    let r2 = r * r;
    // ∫_lo^hi u^k du
    let p = |k: i32| (hi.powi(k + 1) - lo.powi(k + 1)) / f64::from(k + 1);
    let (p0, p1, p2, p3, p4) = (p(0), p(1), p(2), p(3), p(4));
    // ∫ ρ² du, ∫ ρ² u du, ∫ ρ² u² du, ∫ ρ⁴ du
    let q0 = r2 * p0 - p2;
    let q1 = r2 * p1 - p3;
    let q2 = r2 * p2 - p4;
    let q4 = r2 * r2 * p0 - 2.0 * r2 * p2 + p4;
    let axial = PI / 2.0 * q4;
    // ∫ x² dV = π ∫ ρ² (c² + 2cu + u²) du
    let xx = PI * (c * c * q0 + 2.0 * c * q1 + q2);
    Moments {
        volume: PI * q0,
        first: PI * (c * q0 + q1),
        axial,
        transverse: axial / 2.0 + xx,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::paper::{PAPER_DIAMETER, paper_shapes};

    const DP: f64 = PAPER_DIAMETER;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    fn spec(aspect_ratio: f64, layout: Layout, subspheres: usize) -> ShapeSpec {
        ShapeSpec {
            aspect_ratio,
            layout,
            subspheres,
        }
    }

    fn build(s: ShapeSpec) -> ShapeTemplate {
        ShapeTemplate::new(s, DP).unwrap_or_else(|e| panic!("{s:?}: {e}"))
    }

    #[test]
    fn paper_shapes_have_equivalent_volume_and_geometry() {
        let shapes = paper_shapes();
        assert_eq!(shapes.len(), 13);
        let target = PI * DP.powi(3) / 6.0;
        for s in shapes {
            let t = build(s);
            assert!(rel(t.volume, target) < 1e-9, "{s:?}: {}", t.volume);
            assert!(rel(t.length / t.subsphere_diameter, s.aspect_ratio) < 1e-12);
            assert_eq!(t.offsets.len(), s.subspheres);
            let sum: f64 = t.offsets.iter().map(|o| o[0]).sum();
            assert!(sum.abs() < 1e-15, "{s:?} not centred");
            let span = t.offsets[s.subspheres - 1][0] - t.offsets[0][0];
            assert!((span + t.subsphere_diameter - t.length).abs() < 1e-15);
            if s.subspheres > 1 {
                assert!(t.spacing <= t.subsphere_diameter);
                assert!(rel(t.offsets[1][0] - t.offsets[0][0], t.spacing) < 1e-12);
            }
            let m = union_moments(s.subspheres, t.spacing / t.subsphere_diameter);
            assert!(m.first.abs() < 1e-15, "{s:?}: centre of mass off origin");
        }
    }

    #[test]
    fn two_sphere_union_matches_lens_formula() {
        for ar in [1.05, 1.2, 1.5, 1.8, 1.99] {
            let t = build(spec(ar, Layout::Overlapping, 2));
            let r = t.subsphere_diameter / 2.0;
            let s = t.spacing;
            let lens = PI * (4.0 * r + s) * (2.0 * r - s).powi(2) / 12.0;
            let analytic = 2.0 * 4.0 / 3.0 * PI * r.powi(3) - lens;
            assert!(rel(t.volume, analytic) < 1e-12, "AR {ar}");
        }
    }

    #[test]
    fn single_sphere_moments_are_two_fifths_m_r2() {
        let t = build(spec(1.0, Layout::Touching, 1));
        assert!(rel(t.subsphere_diameter, DP) < 1e-14);
        let density = 2500.0;
        let r = DP / 2.0;
        let expected = 0.4 * t.mass(density) * r * r;
        for i in t.principal_moments(density) {
            assert!(rel(i, expected) < 1e-12);
        }
    }

    #[test]
    fn touching_inertia_is_parallel_axis_sum() {
        let density = 1000.0;
        for n in 2..=5 {
            let t = build(spec(n as f64, Layout::Touching, n));
            let r = t.subsphere_diameter / 2.0;
            let m = density * 4.0 / 3.0 * PI * r.powi(3);
            assert!(rel(t.mass(density), n as f64 * m) < 1e-12);
            let axial = n as f64 * 0.4 * m * r * r;
            let transverse: f64 = t
                .offsets
                .iter()
                .map(|o| 0.4 * m * r * r + m * o[0] * o[0])
                .sum();
            let [ia, it1, it2] = t.principal_moments(density);
            assert!(rel(ia, axial) < 1e-12, "n {n}");
            assert!(rel(it1, transverse) < 1e-12, "n {n}");
            assert_eq!(it1, it2);
        }
    }

    /// Composite Simpson over a piece of the max-over-spheres radius profile.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, intervals: usize) -> f64 {
        let h = (b - a) / intervals as f64;
        let mut sum = f(a) + f(b);
        for i in 1..intervals {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * f(a + i as f64 * h);
        }
        sum * h / 3.0
    }

    /// Brute-force Simpson quadrature of the union profile (agrees to ~1e-14; checked at 1e-10).
    #[test]
    fn overlapping_inertia_matches_profile_quadrature() {
        const INTERVALS: usize = 200_000;
        let overlapping = paper_shapes()
            .into_iter()
            .filter(|s| s.layout == Layout::Overlapping)
            .chain([spec(2.5, Layout::Overlapping, 3)]);
        for s in overlapping {
            let t = build(s);
            let r = t.subsphere_diameter / 2.0;
            let centres: Vec<f64> = t.offsets.iter().map(|o| o[0]).collect();
            // Independent profile: radius of the union at x, brute-force max over all spheres.
            let rho2 = |x: f64| {
                centres
                    .iter()
                    .map(|c| (r * r - (x - c) * (x - c)).max(0.0))
                    .fold(0.0, f64::max)
            };
            // Pieces split where the profile has kinks: ends and midpoints of centres.
            let mut knots = vec![-t.length / 2.0];
            knots.extend(centres.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            knots.push(t.length / 2.0);
            let (mut vol, mut axial, mut transverse) = (0.0, 0.0, 0.0);
            for w in knots.windows(2) {
                let (a, b) = (w[0], w[1]);
                vol += simpson(|x| PI * rho2(x), a, b, INTERVALS);
                axial += simpson(|x| PI * rho2(x).powi(2) / 2.0, a, b, INTERVALS);
                transverse += simpson(
                    |x| PI * rho2(x).powi(2) / 4.0 + PI * rho2(x) * x * x,
                    a,
                    b,
                    INTERVALS,
                );
            }
            let [ia, it, _] = t.unit_density_principal_moments;
            assert!(rel(vol, t.volume) < 1e-10, "{s:?} volume");
            assert!(rel(axial, ia) < 1e-10, "{s:?} axial");
            assert!(rel(transverse, it) < 1e-10, "{s:?} transverse");
        }
    }

    #[test]
    fn invalid_specs_name_the_field() {
        use Layout::{Overlapping as O, Touching as T};
        let cases = [
            (spec(f64::NAN, O, 2), DP, "aspect_ratio"),
            (spec(f64::INFINITY, O, 2), DP, "aspect_ratio"),
            (spec(0.9, T, 1), DP, "aspect_ratio"),
            (spec(5.5, O, 9), DP, "aspect_ratio"),
            (spec(2.5, T, 2), DP, "aspect_ratio"),
            (spec(1.0, O, 1), DP, "aspect_ratio"),
            (spec(2.0, O, 0), DP, "subspheres"),
            (spec(2.0, O, MAX_SUBSPHERES + 1), DP, "subspheres"),
            (spec(1.0, T, 2), DP, "subspheres"),
            (spec(3.0, T, 2), DP, "subspheres"),
            (spec(1.5, O, 1), DP, "subspheres"),
            (spec(3.0, O, 3), DP, "subspheres"),
            (spec(3.0, O, 2), DP, "subspheres"),
            (spec(2.0, O, 3), 0.0, "equivalent_diameter"),
            (spec(2.0, O, 3), -1.0, "equivalent_diameter"),
            (spec(2.0, O, 3), f64::NAN, "equivalent_diameter"),
        ];
        for (s, d, field) in cases {
            let err = ShapeTemplate::new(s, d).expect_err(&format!("{s:?} accepted"));
            assert_eq!(err.field, field, "{s:?}: {err}");
            assert!(err.to_string().starts_with(&format!("shape.{field} = ")));
        }
        let err = ShapeTemplate::new(spec(3.0, T, 2), DP).unwrap_err();
        assert_eq!(
            err.to_string(),
            "shape.subspheres = 2: allowed 3 (equal to aspect_ratio) for layout touching"
        );
    }

    #[test]
    fn union_is_smaller_than_sphere_sum_when_overlapping() {
        let t = build(spec(2.0, Layout::Overlapping, 3));
        let r = t.subsphere_diameter / 2.0;
        assert!(t.volume < 3.0 * 4.0 / 3.0 * PI * r.powi(3));
        let [ia, it, _] = t.unit_density_principal_moments;
        assert!(it > ia, "rod must be harder to tumble than to spin");
    }
}
