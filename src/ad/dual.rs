//! Forward-mode dual numbers with N derivative lanes: x = a + Σ_i b_i ε_i
//! with ε_i ε_j = 0, so f(x) = f(a) + Σ_i f′(a) b_i ε_i carries the exact
//! directional derivative of every operation along N directions at once.
//! The parts are themselves scalars, so a dual of duals (`Dual<N, Dual<1>>`)
//! carries the mixed second derivatives a derivative of a Jacobian needs
//! (the change of the linearization along a direction).

use super::Scalar;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A value and its derivatives along N directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize, T = f64> {
    pub re: T,
    pub eps: [T; N],
}

impl<const N: usize, T: Scalar> Default for Dual<N, T> {
    #[inline]
    fn default() -> Self {
        Dual {
            re: T::default(),
            eps: [T::default(); N],
        }
    }
}

impl<const N: usize, T: Scalar> Dual<N, T> {
    /// A value with its derivatives.
    #[inline]
    pub fn new(re: T, eps: [T; N]) -> Self {
        Dual { re, eps }
    }

    /// The value.
    #[inline]
    pub fn re(&self) -> T {
        self.re
    }

    /// The derivatives along the N directions.
    #[inline]
    pub fn eps(&self) -> &[T; N] {
        &self.eps
    }

    /// The dual times a scalar of its parts' type (value and every lane).
    #[inline]
    pub fn scale_by(self, k: T) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e *= k;
        }
        Dual {
            re: self.re * k,
            eps,
        }
    }

    /// The value `re` moving along direction `lane` at unit rate.
    #[inline]
    pub fn variable(re: T, lane: usize) -> Self {
        let mut eps = [T::default(); N];
        eps[lane] = T::constant(1.0);
        Dual { re, eps }
    }

    /// A value with no derivative.
    #[inline]
    pub fn lift(re: T) -> Self {
        Dual {
            re,
            eps: [T::default(); N],
        }
    }

    /// The chain rule for a function with value `f` and derivative `df` at `re`.
    #[inline]
    fn chain(&self, f: T, df: T) -> Self {
        let mut eps = [T::default(); N];
        for i in 0..N {
            eps[i] = self.eps[i] * df;
        }
        Dual { re: f, eps }
    }
}

impl<const N: usize, T: Scalar> Add for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        let mut eps = self.eps;
        for i in 0..N {
            eps[i] += o.eps[i];
        }
        Dual {
            re: self.re + o.re,
            eps,
        }
    }
}

impl<const N: usize, T: Scalar> Sub for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        let mut eps = self.eps;
        for i in 0..N {
            eps[i] -= o.eps[i];
        }
        Dual {
            re: self.re - o.re,
            eps,
        }
    }
}

impl<const N: usize, T: Scalar> Mul for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut eps = [T::default(); N];
        for i in 0..N {
            eps[i] = self.re * o.eps[i] + self.eps[i] * o.re;
        }
        Dual {
            re: self.re * o.re,
            eps,
        }
    }
}

impl<const N: usize, T: Scalar> Div for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = o.re.div_from(1.0);
        let q = self.re / o.re;
        let mut eps = [T::default(); N];
        for i in 0..N {
            eps[i] = (self.eps[i] - q * o.eps[i]) * inv;
        }
        Dual { re: q, eps }
    }
}

impl<const N: usize, T: Scalar> Neg for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = -*e;
        }
        Dual { re: -self.re, eps }
    }
}

impl<const N: usize, T: Scalar> AddAssign for Dual<N, T> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const N: usize, T: Scalar> SubAssign for Dual<N, T> {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<const N: usize, T: Scalar> MulAssign for Dual<N, T> {
    #[inline]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const N: usize, T: Scalar> Add<f64> for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn add(self, k: f64) -> Self {
        Dual {
            re: self.re + k,
            eps: self.eps,
        }
    }
}

impl<const N: usize, T: Scalar> Sub<f64> for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn sub(self, k: f64) -> Self {
        Dual {
            re: self.re - k,
            eps: self.eps,
        }
    }
}

impl<const N: usize, T: Scalar> Mul<f64> for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = *e * k;
        }
        Dual {
            re: self.re * k,
            eps,
        }
    }
}

impl<const N: usize, T: Scalar> Div<f64> for Dual<N, T> {
    type Output = Self;
    #[inline]
    fn div(self, k: f64) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = *e / k;
        }
        Dual {
            re: self.re / k,
            eps,
        }
    }
}

impl<const N: usize, T: Scalar> Scalar for Dual<N, T> {
    const DERIVATIVES: bool = true;

    #[inline]
    fn constant(v: f64) -> Self {
        Dual::lift(T::constant(v))
    }
    #[inline]
    fn value(self) -> f64 {
        self.re.value()
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline]
    fn sin(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c)
    }
    #[inline]
    fn cos(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s)
    }
    #[inline]
    fn tan(self) -> Self {
        let t = self.re.tan();
        self.chain(t, t * t + 1.0)
    }
    /// At 0 (a norm at the origin, e.g. the in-plane flow of a rotor in
    /// hover) the derivative is taken as 0: the kink's symmetric difference.
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        if r.value() == 0.0 {
            return self.chain(r, T::zero());
        }
        self.chain(r, (r * 2.0).div_from(1.0))
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        // d atan2(y, x) = (x dy − y dx) / (x² + y²)
        let (y, xr) = (self.re, x.re);
        let r2 = xr * xr + y * y;
        // at the origin the angle has no derivative: taken as 0 (module header)
        let inv = if r2.value() == 0.0 {
            T::zero()
        } else {
            r2.div_from(1.0)
        };
        let (gy, gx) = (xr * inv, -(y * inv));
        let mut eps = [T::default(); N];
        for i in 0..N {
            eps[i] = self.eps[i] * gy + x.eps[i] * gx;
        }
        Dual {
            re: y.atan2(xr),
            eps,
        }
    }
    #[inline]
    fn asin(self) -> Self {
        let d = (self.re * self.re).sub_from(1.0).sqrt().div_from(1.0);
        self.chain(self.re.asin(), d)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        let d = if n == 0 {
            T::zero()
        } else {
            self.re.powi(n - 1) * n as f64
        };
        self.chain(self.re.powi(n), d)
    }
    #[inline]
    fn abs(self) -> Self {
        if self.re.value() < 0.0 {
            -self
        } else {
            Dual {
                re: self.re.abs(),
                eps: self.eps,
            }
        }
    }
    #[inline]
    fn to_degrees(self) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = *e * (180.0f64 / std::f64::consts::PI);
        }
        Dual {
            re: self.re.to_degrees(),
            eps,
        }
    }
    #[inline]
    fn to_radians(self) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = *e * (std::f64::consts::PI / 180.0f64);
        }
        Dual {
            re: self.re.to_radians(),
            eps,
        }
    }
    #[inline]
    fn max_value(self, c: f64) -> Self {
        let v = self.re.value();
        if v >= c || c.is_nan() {
            self
        } else {
            Self::constant(c)
        }
    }
    #[inline]
    fn clamp_value(self, lo: f64, hi: f64) -> Self {
        let v = self.re.value();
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
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = -*e;
        }
        Dual {
            re: self.re.sub_from(k),
            eps,
        }
    }
    #[inline]
    fn div_from(self, k: f64) -> Self {
        // d(k/x) = −(k/x)·dx/x
        let q = self.re.div_from(k);
        let d = -(q / self.re);
        self.chain(q, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x(v: f64) -> Dual<2> {
        Dual {
            re: v,
            eps: [1.0, 0.5],
        }
    }

    /// Every operation's derivative against a central difference of the f64 function.
    #[test]
    fn derivatives_match_central_differences() {
        type F = fn(Dual<2>) -> Dual<2>;
        type G = fn(f64) -> f64;
        let cases: Vec<(&str, F, G, f64)> = vec![
            ("sin", |a| a.sin(), f64::sin, 0.7),
            ("cos", |a| a.cos(), f64::cos, 0.7),
            ("tan", |a| a.tan(), f64::tan, 0.4),
            ("sqrt", |a| a.sqrt(), f64::sqrt, 1.7),
            ("asin", |a| a.asin(), f64::asin, 0.3),
            ("powi3", |a| a.powi(3), |a| a.powi(3), -1.3),
            ("abs", |a| a.abs(), f64::abs, -0.8),
            ("recip", |a| a.div_from(2.5), |a| 2.5 / a, 0.9),
            ("rsub", |a| a.sub_from(2.5), |a| 2.5 - a, 0.9),
            ("deg", |a| a.to_degrees(), f64::to_degrees, 0.9),
            (
                "quot",
                |a| (a * a + 1.0) / (a - 3.0),
                |a| (a * a + 1.0) / (a - 3.0),
                0.6,
            ),
            (
                "atan2",
                |a| (a * 2.0).atan2(a.sub_from(1.0)),
                |a| (2.0 * a).atan2(1.0 - a),
                0.8,
            ),
        ];
        for (name, f, g, at) in cases {
            let d = f(x(at));
            let h = 1e-6;
            let fd = (g(at + h) - g(at - h)) / (2.0 * h);
            assert_eq!(d.re, g(at), "{name}: value");
            assert!(
                (d.eps[0] - fd).abs() < 1e-7 * fd.abs().max(1.0),
                "{name}: {} vs {fd}",
                d.eps[0]
            );
            assert!(
                (d.eps[1] - 0.5 * fd).abs() < 1e-7 * fd.abs().max(1.0),
                "{name}: lane 2"
            );
        }
    }

    /// A dual of duals gives the second derivative: d²/dx² sin(x²) = 2cos(x²) − 4x² sin(x²).
    #[test]
    fn nested_duals_give_second_derivatives() {
        let a = 0.9_f64;
        let inner = Dual::<1> { re: a, eps: [1.0] };
        let xx = Dual::<1, Dual<1>> {
            re: inner,
            eps: [Dual::<1> {
                re: 1.0,
                eps: [0.0],
            }],
        };
        let y = (xx * xx).sin();
        let exact = 2.0 * (a * a).cos() - 4.0 * a * a * (a * a).sin();
        assert!((y.eps[0].eps[0] - exact).abs() < 1e-14);
        assert!((y.re.eps[0] - 2.0 * a * (a * a).cos()).abs() < 1e-14);
    }
}
