//! The scalar the model's residual path is written over (docs/model.md §6.6):
//! one residual, instantiated for `f64` (the values every table holds), for
//! dual numbers (exact derivatives by forward mode, [`Dual`]) and for duals
//! recorded on a tape ([`Taped`]: adjoints by reverse sweeps, [`tape`]).
//!
//! [`Scalar`] is the small set of operations the physics uses: arithmetic
//! (also with plain `f64` constants, so a constant costs no derivative lanes),
//! `sin_cos`, `sqrt`, `atan2`, `asin`, `tan`, `powi`, `abs`, and comparisons
//! on the value ([`Scalar::value`]). A branch the physics takes on a value
//! (a table cell, reverse flow, a clamp) carries the derivative of the branch
//! taken: that is what `max_value`, `clamp_value` and the table look-ups do.
//! Where a function has no derivative at all — √ at 0 (the norm of a flow
//! that vanishes, e.g. a rotor's in-plane flow in hover), atan2 at the
//! origin — the derivative is taken as 0, the symmetric difference across
//! the kink (what a central difference gives there).
//! The `f64` implementation calls the standard library's own functions, so the
//! `f64` instantiation is the same arithmetic, operation for operation, as
//! the model written for `f64` alone (bit-identical results).

#[cfg(feature = "ad-comparison")]
pub mod comparison;
pub mod dual;
pub mod kept;
pub mod tape;

pub use dual::Dual;
pub use tape::{
    Adjoint, ComplexSecondOrderWork, LaneScratch, LaneWork, MAX_BLOCKS, Recorder, SecondOrderWork,
    Tape, Taped, with_lane_scratch,
};

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number the model can be evaluated in (module header).
pub trait Scalar:
    Copy
    + Debug
    + Default
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// Whether the type carries derivatives (`false` for `f64`): code that
    /// solves an equation inside one evaluation refines its solution in the
    /// derivative parts only when this is true (implicit-function theorem).
    const DERIVATIVES: bool;

    /// A constant (no derivative).
    fn constant(v: f64) -> Self;
    /// The value (the `f64` part).
    fn value(self) -> f64;

    fn sin_cos(self) -> (Self, Self);
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn sqrt(self) -> Self;
    /// atan2(self, x): the angle of the point (x, self).
    fn atan2(self, x: Self) -> Self;
    fn asin(self) -> Self;
    fn powi(self, n: i32) -> Self;
    /// |x|, with the derivative of the side the value is on.
    fn abs(self) -> Self;
    /// x · 180/π.
    fn to_degrees(self) -> Self;
    /// x · π/180.
    fn to_radians(self) -> Self;

    /// max(x, c) by value: x if its value is the larger (or c is NaN), else the constant c.
    fn max_value(self, c: f64) -> Self;
    /// x clamped to [lo, hi] by value: x inside, the constant bound outside.
    fn clamp_value(self, lo: f64, hi: f64) -> Self;
    /// k − x.
    fn sub_from(self, k: f64) -> Self;
    /// k / x.
    fn div_from(self, k: f64) -> Self;

    fn zero() -> Self {
        Self::constant(0.0)
    }
}

impl Scalar for f64 {
    const DERIVATIVES: bool = false;

    #[inline(always)]
    fn constant(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn value(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn sin(self) -> f64 {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> f64 {
        f64::cos(self)
    }
    #[inline(always)]
    fn tan(self) -> f64 {
        f64::tan(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn atan2(self, x: f64) -> f64 {
        f64::atan2(self, x)
    }
    #[inline(always)]
    fn asin(self) -> f64 {
        f64::asin(self)
    }
    #[inline(always)]
    fn powi(self, n: i32) -> f64 {
        f64::powi(self, n)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn to_degrees(self) -> f64 {
        f64::to_degrees(self)
    }
    #[inline(always)]
    fn to_radians(self) -> f64 {
        f64::to_radians(self)
    }
    #[inline(always)]
    fn max_value(self, c: f64) -> f64 {
        f64::max(self, c)
    }
    #[inline(always)]
    fn clamp_value(self, lo: f64, hi: f64) -> f64 {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn sub_from(self, k: f64) -> f64 {
        k - self
    }
    #[inline(always)]
    fn div_from(self, k: f64) -> f64 {
        k / self
    }
}

/// Lifts an array of values to constants of `S`.
pub fn constants<S: Scalar, const N: usize>(v: [f64; N]) -> [S; N] {
    v.map(S::constant)
}

/// The values of an array of scalars.
pub fn values<S: Scalar, const N: usize>(v: [S; N]) -> [f64; N] {
    v.map(S::value)
}
