//! Small fixed-size vector helpers on `[R; 3]` used by the hot loops (the state is stored as
//! arrays of `[f64; 3]`; nalgebra types are used where matrices and quaternions are needed).
//!
//! The helpers are generic over [`Real`]: `f64` for one contact, [`Lanes`] for [`LANES`]
//! contacts at once (the pair kernel), so the contact law is written once for both. Every
//! operation of a lane is the IEEE operation of `f64`, so a lane gives the very bits the scalar
//! code gives.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A 3-vector (m, m/s, N, … as the name of the variable says).
pub type Vec3 = [f64; 3];

/// The zero vector.
pub const ZERO: Vec3 = [0.0; 3];

/// Number of contacts the pair kernel evaluates at once (four `f64` fill one AVX2 register).
pub(crate) const LANES: usize = 4;

/// A number type of the contact law: `f64`, or [`Lanes`] of several contacts.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The result of a comparison (`bool` for `f64`, one per lane for [`Lanes`]).
    type Mask: Copy;
    /// The constant `x` (in every lane).
    fn splat(x: f64) -> Self;
    /// Square root (IEEE, correctly rounded).
    fn sqrt(self) -> Self;
    /// `f64::max` (a NaN operand gives the other).
    fn max(self, other: Self) -> Self;
    /// `f64::min` (a NaN operand gives the other).
    fn min(self, other: Self) -> Self;
    /// `self > other`.
    fn gt(self, other: Self) -> Self::Mask;
    /// `yes` where `mask` holds, else `no`.
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn select(mask: bool, yes: Self, no: Self) -> Self {
        if mask { yes } else { no }
    }
}

/// [`LANES`] independent `f64` values, operated on lane by lane (the compiler keeps them in one
/// vector register).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Lanes(pub [f64; LANES]);

impl Lanes {
    #[inline(always)]
    fn map2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(std::array::from_fn(|l| f(self.0[l], other.0[l])))
    }
}

macro_rules! lanes_operator {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Lanes {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                self.map2(other, |a, b| a $op b)
            }
        }
    };
}
lanes_operator!(Add, add, +);
lanes_operator!(Sub, sub, -);
lanes_operator!(Mul, mul, *);
lanes_operator!(Div, div, /);

impl Neg for Lanes {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(self.0.map(|a| -a))
    }
}

impl Real for Lanes {
    type Mask = [bool; LANES];
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Self([x; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.map2(other, f64::max)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        self.map2(other, f64::min)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> [bool; LANES] {
        std::array::from_fn(|l| self.0[l] > other.0[l])
    }
    #[inline(always)]
    fn select(mask: [bool; LANES], yes: Self, no: Self) -> Self {
        Self(std::array::from_fn(|l| {
            if mask[l] { yes.0[l] } else { no.0[l] }
        }))
    }
}

/// The vector of every lane: `lane(v, l)` is lane `l` of each component.
#[inline(always)]
pub(crate) fn lane(v: [Lanes; 3], l: usize) -> Vec3 {
    [v[0].0[l], v[1].0[l], v[2].0[l]]
}

/// The vectors of [`LANES`] contacts as lanes (the inverse of [`lane`]).
#[inline(always)]
pub(crate) fn lanes_of(each: [Vec3; LANES]) -> [Lanes; 3] {
    std::array::from_fn(|a| Lanes(each.map(|v| v[a])))
}

/// `yes` where `mask` holds, else `no`, per component.
#[inline(always)]
pub(crate) fn select3<R: Real>(mask: R::Mask, yes: [R; 3], no: [R; 3]) -> [R; 3] {
    [
        R::select(mask, yes[0], no[0]),
        R::select(mask, yes[1], no[1]),
        R::select(mask, yes[2], no[2]),
    ]
}

/// a + b
#[inline(always)]
pub fn add<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a − b
#[inline(always)]
pub fn sub<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// s · a
#[inline(always)]
pub fn scale<R: Real>(a: [R; 3], s: R) -> [R; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a · b
#[inline(always)]
pub fn dot<R: Real>(a: [R; 3], b: [R; 3]) -> R {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a × b
#[inline(always)]
pub fn cross<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// |a|²
#[inline(always)]
pub(crate) fn norm2<R: Real>(a: [R; 3]) -> R {
    dot(a, a)
}

/// |a|
#[inline(always)]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// True when every component is finite.
#[inline(always)]
pub fn is_finite(a: Vec3) -> bool {
    a[0].is_finite() && a[1].is_finite() && a[2].is_finite()
}

/// `atan2(y, x)` (rad, in [−π, π]) within 2 ulp of the library's, at about half its cost: the
/// closed-form volumes of the coarse-graining take several angles per grid node, and the
/// library's atan2 was most of their time. Cephes' reduction (to |t| ≤ 0.66 by
/// `t − π/2 ↦ −1/t` and `(t − 1)/(t + 1)`, done on y and x with one division) and its
/// rational approximation of atan on that range (relative error 2e-16). Zeros, infinities and
/// NaN go to the library for its exact conventions.
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    if y == 0.0 || x == 0.0 || !(y.is_finite() && x.is_finite()) {
        return y.atan2(x);
    }
    /// tan(3π/8).
    const T3P8: f64 = 2.414_213_562_373_095;
    /// π/2 − FRAC_PI_2 in double: the bits the constant lacks.
    const MOREBITS: f64 = 6.123_233_995_736_766e-17;
    const P: [f64; 5] = [
        -8.750_608_600_031_904e-1,
        -1.615_753_718_733_365e1,
        -7.500_855_792_314_705e1,
        -1.228_866_684_490_136_2e2,
        -6.485_021_904_942_025e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306_4e1,
        1.650_270_098_316_988_6e2,
        4.328_810_604_912_903e2,
        4.853_903_996_359_137e2,
        1.945_506_571_482_614e2,
    ];
    let (ay, ax) = (y.abs(), x.abs());
    // atan(ay / ax) = base + atan(t), |t| ≤ 0.66. The range is chosen by selects and the one
    // division made after them: the angles of the closed forms fall in every range at random,
    // and a mispredicted branch cost more than the arithmetic (10.4 against 14.6 ns a call in
    // a loop over random arguments, the same bits).
    let steep = ay > T3P8 * ax;
    let flat = ay <= 0.66 * ax;
    let numerator = if steep {
        -ax
    } else if flat {
        ay
    } else {
        ay - ax
    };
    let denominator = if steep {
        ay
    } else if flat {
        ax
    } else {
        ay + ax
    };
    let base = if steep {
        FRAC_PI_2
    } else if flat {
        0.0
    } else {
        FRAC_PI_4
    };
    let extra = if steep {
        MOREBITS
    } else if flat {
        0.0
    } else {
        0.5 * MOREBITS
    };
    let t = numerator / denominator;
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    let first = base + (t * (z * p / q) + t + extra);
    // Into the quadrant of (x, y): the sign of y by its bit, not a branch.
    let angle = if x < 0.0 { PI - first } else { first };
    f64::from_bits(angle.to_bits() ^ (y.to_bits() & SIGN_BIT))
}

/// The sign bit of an f64.
const SIGN_BIT: u64 = 1 << 63;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_is_within_two_ulp_of_the_library() {
        // Log-uniform magnitudes over 1e-30..1e30 in all four quadrants, and the edges of the
        // reduction's ranges.
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut unit = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst: f64 = 0.0;
        let mut check = |y: f64, x: f64| {
            let (got, want) = (atan2(y, x), y.atan2(x));
            let ulp = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
            worst = worst.max((got - want).abs() / ulp);
        };
        for _ in 0..2_000_000 {
            let magnitude = |u: f64| 10f64.powf(60.0 * u - 30.0);
            let (y, x) = (magnitude(unit()), magnitude(unit()));
            let (sy, sx) = (unit() < 0.5, unit() < 0.5);
            check(if sy { -y } else { y }, if sx { -x } else { x });
            // Ratios near the ends of the three ranges, and near 1.
            let r = [0.66, 2.414_213_562_373_095, 1.0][(unit() * 3.0) as usize % 3];
            let ratio = r * (1.0 + 1e-6 * (2.0 * unit() - 1.0));
            check(ratio * x, if sx { -x } else { x });
        }
        for (y, x) in [
            (0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
        ] {
            assert_eq!(atan2(y, x).to_bits(), y.atan2(x).to_bits(), "({y}, {x})");
        }
        assert!(atan2(f64::NAN, 1.0).is_nan());
        assert!(worst <= 2.0, "worst {worst} ulp");
        eprintln!("atan2: worst {worst:.2} ulp of the library's");
    }
}
