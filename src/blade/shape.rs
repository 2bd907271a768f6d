//! Shape functions of the 11-DOF blade element (docs/model.md §3.1) and the Gauss
//! rule used along the span: cubic Hermite polynomials for the bending
//! displacements v, w (nodal value and slope at both ends), quadratic Lagrange
//! polynomials for the elastic twist φ (both ends and mid-element); the H of
//! the paper's Eq. 19.
//!
//! Element DOF order: `[v1, v1', v2, v2', w1, w1', w2, w2', φ1, φmid, φ2]`.

use crate::ad::Scalar;

/// Number of degrees of freedom of one element.
pub const ELEMENT_DOFS: usize = 11;
/// Gauss points per element along the span.
pub const GAUSS_POINTS: usize = 5;

/// 5-point Gauss–Legendre abscissae on [0, 1].
pub const GAUSS_XI: [f64; GAUSS_POINTS] = [
    0.046_910_077_030_668_004,
    0.230_765_344_947_158_45,
    0.5,
    0.769_234_655_052_841_6,
    0.953_089_922_969_332,
];
/// Matching weights (sum 1).
pub const GAUSS_W: [f64; GAUSS_POINTS] = [
    0.118_463_442_528_094_54,
    0.239_314_335_249_683_23,
    0.284_444_444_444_444_45,
    0.239_314_335_249_683_23,
    0.118_463_442_528_094_54,
];

/// 3-point Gauss–Legendre rule on [0, 1] (exact to degree 5), for the
/// foreshortening integrals of quartic integrands.
pub const GAUSS3_XI: [f64; 3] = [0.112_701_665_379_258_31, 0.5, 0.887_298_334_620_741_7];
pub const GAUSS3_W: [f64; 3] = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];

/// Hermite functions at local coordinate ξ ∈ [0, 1] for an element of length
/// `l`: value, d/dx and d²/dx² of the four functions (v1, v1', v2, v2').
#[derive(Debug, Clone, Copy)]
pub struct Hermite {
    pub h: [f64; 4],
    pub dh: [f64; 4],
    pub ddh: [f64; 4],
}

impl Hermite {
    pub fn at(xi: f64, l: f64) -> Hermite {
        let x2 = xi * xi;
        let x3 = x2 * xi;
        Hermite {
            h: [
                1.0 - 3.0 * x2 + 2.0 * x3,
                l * (xi - 2.0 * x2 + x3),
                3.0 * x2 - 2.0 * x3,
                l * (-x2 + x3),
            ],
            dh: [
                (-6.0 * xi + 6.0 * x2) / l,
                1.0 - 4.0 * xi + 3.0 * x2,
                (6.0 * xi - 6.0 * x2) / l,
                -2.0 * xi + 3.0 * x2,
            ],
            ddh: [
                (-6.0 + 12.0 * xi) / (l * l),
                (-4.0 + 6.0 * xi) / l,
                (6.0 - 12.0 * xi) / (l * l),
                (-2.0 + 6.0 * xi) / l,
            ],
        }
    }
}

/// Quadratic Lagrange functions for φ (nodes at ξ = 0, ½, 1): value and d/dx.
#[derive(Debug, Clone, Copy)]
pub struct Quadratic {
    pub n: [f64; 3],
    pub dn: [f64; 3],
}

impl Quadratic {
    pub fn at(xi: f64, l: f64) -> Quadratic {
        Quadratic {
            n: [
                2.0 * xi * xi - 3.0 * xi + 1.0,
                4.0 * xi - 4.0 * xi * xi,
                2.0 * xi * xi - xi,
            ],
            dn: [
                (4.0 * xi - 3.0) / l,
                (4.0 - 8.0 * xi) / l,
                (4.0 * xi - 1.0) / l,
            ],
        }
    }
}

/// The section variables at one point of an element and their dependence on
/// the element DOFs: `s = (v, v', w, w', φ)` plus `v''`, `w''`, `φ'`.
#[derive(Debug, Clone, Copy)]
pub struct ElementShape {
    pub hermite: Hermite,
    pub quadratic: Quadratic,
}

impl ElementShape {
    pub fn at(xi: f64, l: f64) -> ElementShape {
        ElementShape {
            hermite: Hermite::at(xi, l),
            quadratic: Quadratic::at(xi, l),
        }
    }

    /// (v, v', v'', w, w', w'', φ, φ') from element DOFs `q`.
    #[inline]
    pub fn interpolate<S: Scalar>(&self, q: &[S; ELEMENT_DOFS]) -> SectionValues<S> {
        let h = &self.hermite;
        let n = &self.quadratic;
        let dot4 = |a: &[f64; 4], off: usize| {
            q[off] * a[0] + q[off + 1] * a[1] + q[off + 2] * a[2] + q[off + 3] * a[3]
        };
        let dot3 = |a: &[f64; 3]| q[8] * a[0] + q[9] * a[1] + q[10] * a[2];
        SectionValues {
            v: dot4(&h.h, 0),
            vp: dot4(&h.dh, 0),
            vpp: dot4(&h.ddh, 0),
            w: dot4(&h.h, 4),
            wp: dot4(&h.dh, 4),
            wpp: dot4(&h.ddh, 4),
            phi: dot3(&n.n),
            phip: dot3(&n.dn),
        }
    }
}

/// Section displacement values and their spanwise derivatives.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SectionValues<S = f64> {
    pub v: S,
    pub vp: S,
    pub vpp: S,
    pub w: S,
    pub wp: S,
    pub wpp: S,
    pub phi: S,
    pub phip: S,
}

/// Weights W[p][q] = ∫_{ξ_p}^{1} L_q(ξ) dξ of the Lagrange basis L_q through the
/// Gauss nodes: the integral of a function sampled at the Gauss points from
/// point p to the element end (exact for polynomials of degree ≤ 4). Used for
/// the outboard integral of the axial load (the blade tension).
pub fn gauss_tail_weights() -> [[f64; GAUSS_POINTS]; GAUSS_POINTS] {
    let mut w = [[0.0; GAUSS_POINTS]; GAUSS_POINTS];
    for (p, row) in w.iter_mut().enumerate() {
        let a = GAUSS_XI[p];
        for (q, wpq) in row.iter_mut().enumerate() {
            // integrate L_q over [a, 1] with the 5-point rule mapped there (exact, degree 4)
            let mut s = 0.0;
            for k in 0..GAUSS_POINTS {
                let xi = a + (1.0 - a) * GAUSS_XI[k];
                s += GAUSS_W[k] * (1.0 - a) * lagrange(q, xi);
            }
            *wpq = s;
        }
    }
    w
}

fn lagrange(q: usize, xi: f64) -> f64 {
    let mut l = 1.0;
    for (k, &xk) in GAUSS_XI.iter().enumerate() {
        if k != q {
            l *= (xi - xk) / (GAUSS_XI[q] - xk);
        }
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_interpolates_nodal_values_and_slopes() {
        let l = 0.7;
        let a = Hermite::at(0.0, l);
        let b = Hermite::at(1.0, l);
        assert_eq!(a.h, [1.0, 0.0, 0.0, 0.0]);
        assert!((a.dh[1] - 1.0).abs() < 1e-15 && b.dh[3] == 1.0);
        assert!((b.h[2] - 1.0).abs() < 1e-15);
        // derivatives against central differences of the values
        let (xi, h) = (0.37, 1e-6);
        let (p, m, c) = (
            Hermite::at(xi + h, l),
            Hermite::at(xi - h, l),
            Hermite::at(xi, l),
        );
        for i in 0..4 {
            assert!(((p.h[i] - m.h[i]) / (2.0 * h * l) - c.dh[i]).abs() < 1e-8);
            assert!(((p.dh[i] - m.dh[i]) / (2.0 * h * l) - c.ddh[i]).abs() < 1e-6);
        }
    }

    #[test]
    fn tail_weights_integrate_polynomials_exactly() {
        let w = gauss_tail_weights();
        // f(ξ) = 3ξ⁴ − ξ + 2 ⇒ ∫_a^1 f = 3(1 − a⁵)/5 − (1 − a²)/2 + 2(1 − a)
        for p in 0..GAUSS_POINTS {
            let a = GAUSS_XI[p];
            let f: Vec<f64> = GAUSS_XI.iter().map(|x| 3.0 * x.powi(4) - x + 2.0).collect();
            let num: f64 = (0..GAUSS_POINTS).map(|q| w[p][q] * f[q]).sum();
            let exact = 3.0 * (1.0 - a.powi(5)) / 5.0 - (1.0 - a * a) / 2.0 + 2.0 * (1.0 - a);
            assert!((num - exact).abs() < 1e-13, "{num} vs {exact}");
        }
    }
}
