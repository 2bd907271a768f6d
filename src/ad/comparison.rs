//! Other crates' automatic differentiation behind [`Scalar`], for the
//! differentiation spike only (`--features ad-comparison`; benches/differentiation.rs):
//! num-dual's `Dual64`, `DualSVec64<N>` and `HyperDual64` (forward mode) and
//! echidna's `Reverse<f64>` (an Adept-style reverse tape). The wrapper
//! [`Other`] forwards every operation to the wrapped type.

use super::Scalar;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A scalar of another crate, wrapped so that it implements [`Scalar`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Other<T>(pub T);

macro_rules! forward_ops {
    ($t:ty $(, $gen:tt)*) => {
        impl<$(const $gen: usize)*> Add for Other<$t> {
            type Output = Self;
            #[inline]
            fn add(self, o: Self) -> Self {
                Other(self.0 + o.0)
            }
        }
        impl<$(const $gen: usize)*> Sub for Other<$t> {
            type Output = Self;
            #[inline]
            fn sub(self, o: Self) -> Self {
                Other(self.0 - o.0)
            }
        }
        impl<$(const $gen: usize)*> Mul for Other<$t> {
            type Output = Self;
            #[inline]
            fn mul(self, o: Self) -> Self {
                Other(self.0 * o.0)
            }
        }
        impl<$(const $gen: usize)*> Div for Other<$t> {
            type Output = Self;
            #[inline]
            fn div(self, o: Self) -> Self {
                Other(self.0 / o.0)
            }
        }
        impl<$(const $gen: usize)*> Neg for Other<$t> {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                Other(-self.0)
            }
        }
        impl<$(const $gen: usize)*> AddAssign for Other<$t> {
            #[inline]
            fn add_assign(&mut self, o: Self) {
                *self = *self + o;
            }
        }
        impl<$(const $gen: usize)*> SubAssign for Other<$t> {
            #[inline]
            fn sub_assign(&mut self, o: Self) {
                *self = *self - o;
            }
        }
        impl<$(const $gen: usize)*> MulAssign for Other<$t> {
            #[inline]
            fn mul_assign(&mut self, o: Self) {
                *self = *self * o;
            }
        }
        impl<$(const $gen: usize)*> Add<f64> for Other<$t> {
            type Output = Self;
            #[inline]
            fn add(self, k: f64) -> Self {
                Other(self.0 + k)
            }
        }
        impl<$(const $gen: usize)*> Sub<f64> for Other<$t> {
            type Output = Self;
            #[inline]
            fn sub(self, k: f64) -> Self {
                Other(self.0 - k)
            }
        }
        impl<$(const $gen: usize)*> Mul<f64> for Other<$t> {
            type Output = Self;
            #[inline]
            fn mul(self, k: f64) -> Self {
                Other(self.0 * k)
            }
        }
        impl<$(const $gen: usize)*> Div<f64> for Other<$t> {
            type Output = Self;
            #[inline]
            fn div(self, k: f64) -> Self {
                Other(self.0 / k)
            }
        }
    };
}

macro_rules! num_dual_scalar {
    ($t:ty $(, $gen:tt)*) => {
        forward_ops!($t $(, $gen)*);
        impl<$(const $gen: usize)*> Default for Other<$t> {
            fn default() -> Self {
                Other(<$t as num_traits::Zero>::zero())
            }
        }
        impl<$(const $gen: usize)*> Scalar for Other<$t> {
            const DERIVATIVES: bool = true;
            #[inline]
            fn constant(v: f64) -> Self {
                Other(<$t>::from(v))
            }
            #[inline]
            fn value(self) -> f64 {
                self.0.re
            }
            #[inline]
            fn sin_cos(self) -> (Self, Self) {
                let (s, c) = num_dual::DualNum::sin_cos(&self.0);
                (Other(s), Other(c))
            }
            #[inline]
            fn sin(self) -> Self {
                Other(num_dual::DualNum::sin(&self.0))
            }
            #[inline]
            fn cos(self) -> Self {
                Other(num_dual::DualNum::cos(&self.0))
            }
            #[inline]
            fn tan(self) -> Self {
                Other(num_dual::DualNum::tan(&self.0))
            }
            #[inline]
            fn sqrt(self) -> Self {
                Other(num_dual::DualNum::sqrt(&self.0))
            }
            #[inline]
            fn atan2(self, x: Self) -> Self {
                Other(num_dual::DualNum::atan2(&self.0, x.0))
            }
            #[inline]
            fn asin(self) -> Self {
                Other(num_dual::DualNum::asin(&self.0))
            }
            #[inline]
            fn powi(self, n: i32) -> Self {
                Other(num_dual::DualNum::powi(&self.0, n))
            }
            #[inline]
            fn abs(self) -> Self {
                if self.0.re < 0.0 { -self } else { self }
            }
            #[inline]
            fn to_degrees(self) -> Self {
                self * (180.0f64 / std::f64::consts::PI)
            }
            #[inline]
            fn to_radians(self) -> Self {
                self * (std::f64::consts::PI / 180.0f64)
            }
            #[inline]
            fn max_value(self, c: f64) -> Self {
                if self.0.re >= c { self } else { Self::constant(c) }
            }
            #[inline]
            fn clamp_value(self, lo: f64, hi: f64) -> Self {
                if self.0.re < lo {
                    Self::constant(lo)
                } else if self.0.re > hi {
                    Self::constant(hi)
                } else {
                    self
                }
            }
            #[inline]
            fn sub_from(self, k: f64) -> Self {
                Self::constant(k) - self
            }
            #[inline]
            fn div_from(self, k: f64) -> Self {
                Self::constant(k) / self
            }
        }
    };
}

num_dual_scalar!(num_dual::Dual64);
num_dual_scalar!(num_dual::HyperDual64);
num_dual_scalar!(num_dual::DualSVec64<N>, N);

type Reverse = echidna::Reverse<f64>;
forward_ops!(Reverse);

impl Default for Other<Reverse> {
    fn default() -> Self {
        Other(Reverse::constant(0.0))
    }
}

impl Scalar for Other<Reverse> {
    const DERIVATIVES: bool = true;
    #[inline]
    fn constant(v: f64) -> Self {
        Other(Reverse::constant(v))
    }
    #[inline]
    fn value(self) -> f64 {
        echidna::Scalar::value(&self.0)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = num_traits::Float::sin_cos(self.0);
        (Other(s), Other(c))
    }
    #[inline]
    fn sin(self) -> Self {
        Other(num_traits::Float::sin(self.0))
    }
    #[inline]
    fn cos(self) -> Self {
        Other(num_traits::Float::cos(self.0))
    }
    #[inline]
    fn tan(self) -> Self {
        Other(num_traits::Float::tan(self.0))
    }
    #[inline]
    fn sqrt(self) -> Self {
        Other(num_traits::Float::sqrt(self.0))
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        Other(num_traits::Float::atan2(self.0, x.0))
    }
    #[inline]
    fn asin(self) -> Self {
        Other(num_traits::Float::asin(self.0))
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        Other(num_traits::Float::powi(self.0, n))
    }
    #[inline]
    fn abs(self) -> Self {
        if self.value() < 0.0 { -self } else { self }
    }
    #[inline]
    fn to_degrees(self) -> Self {
        self * (180.0f64 / std::f64::consts::PI)
    }
    #[inline]
    fn to_radians(self) -> Self {
        self * (std::f64::consts::PI / 180.0f64)
    }
    #[inline]
    fn max_value(self, c: f64) -> Self {
        if self.value() >= c {
            self
        } else {
            Self::constant(c)
        }
    }
    #[inline]
    fn clamp_value(self, lo: f64, hi: f64) -> Self {
        let v = self.value();
        if v < lo {
            Self::constant(lo)
        } else if v > hi {
            Self::constant(hi)
        } else {
            self
        }
    }
    #[inline]
    fn sub_from(self, k: f64) -> Self {
        Self::constant(k) - self
    }
    #[inline]
    fn div_from(self, k: f64) -> Self {
        Self::constant(k) / self
    }
}
