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
pub const LANES: usize = 4;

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
pub struct Lanes(pub [f64; LANES]);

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
pub fn lane(v: [Lanes; 3], l: usize) -> Vec3 {
    [v[0].0[l], v[1].0[l], v[2].0[l]]
}

/// The vectors of [`LANES`] contacts as lanes (the inverse of [`lane`]).
#[inline(always)]
pub fn lanes_of(each: [Vec3; LANES]) -> [Lanes; 3] {
    std::array::from_fn(|a| Lanes(each.map(|v| v[a])))
}

/// `yes` where `mask` holds, else `no`, per component.
#[inline(always)]
pub fn select3<R: Real>(mask: R::Mask, yes: [R; 3], no: [R; 3]) -> [R; 3] {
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
pub fn norm2<R: Real>(a: [R; 3]) -> R {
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
