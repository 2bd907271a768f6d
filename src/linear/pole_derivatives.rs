//! Pole sensitivities from left and right eigenvectors, dλ = wᴴ(∂A/∂p)v / (wᴴv), the
//! derived dω, dζ, d(ω/Ω), and the linear extrapolation of Eq. 30-31 (docs/model.md §6.3).
//!
//! With wᴴv = 1 (see [`EigenAnalysis`]) the derivative of all n eigenvalues for one dense
//! real ∂A/∂p is one real n×n product X = (∂A/∂p)·V_packed, V_packed holding one real
//! column per real root and (Re v, Im v) per conjugate pair (the real packing: n columns
//! in all), followed by n dot products with the left vectors; the conjugate partner's
//! derivative is the conjugate. Cost ≈ n³ multiply-adds per parameter.
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, c64};

use super::LinearError;
use super::poles::EigenAnalysis;

/// Derivative of one pole with respect to one parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleDerivative {
    /// dλ/dp.
    pub d_lambda: c64,
    /// dω/dp, ω = |λ| (rad/s per unit p).
    pub d_omega_rad_s: f64,
    /// d(ω/Ω)/dp.
    pub d_omega_per_rev: f64,
    /// dζ/dp, ζ = −Re λ/|λ| (0 for a real root, λ = 0 included).
    pub d_zeta: f64,
}

/// dω = Re(λ̄ dλ)/|λ|, dζ = −dσ/|λ| + σ dω/|λ|² (σ = Re λ); for real λ these give
/// dω = sign(σ) dσ and dζ = 0 exactly (ζ = ∓1 is constant); at λ = 0, dω = |dλ| and
/// dζ = 0 (a real root's ζ is piecewise constant).
pub fn pole_derivative(lambda: c64, d_lambda: c64, omega_rotor: f64) -> PoleDerivative {
    let w = lambda.norm();
    let (d_omega, d_zeta) = if w > 0.0 {
        let d_omega = (lambda.conj() * d_lambda).re / w;
        let d_zeta = if lambda.im == 0.0 {
            0.0
        } else {
            -d_lambda.re / w + lambda.re * d_omega / (w * w)
        };
        (d_omega, d_zeta)
    } else {
        (d_lambda.norm(), 0.0)
    };
    PoleDerivative {
        d_lambda,
        d_omega_rad_s: d_omega,
        d_omega_per_rev: d_omega / omega_rotor,
        d_zeta,
    }
}

/// The left and right eigenvectors of one pole, real and imaginary parts.
#[derive(Clone, Copy, Debug)]
pub struct EigenvectorPair<'a> {
    /// Index of the pole.
    pub index: usize,
    pub w_re: &'a [f64],
    pub w_im: Option<&'a [f64]>,
    pub v_re: &'a [f64],
    pub v_im: Option<&'a [f64]>,
}

/// Precomputed eigenvector data for many dλ/dp evaluations against one baseline.
#[derive(Clone, Debug)]
pub struct PoleDerivativeKernel {
    n: usize,
    /// V_packed (n×n real).
    v: Mat<f64>,
    /// W_packed (n×n real), same packing, wᴴv = 1.
    w: Mat<f64>,
    /// Whether pole i is the first member of a conjugate pair (columns i, i+1).
    pair_first: Vec<bool>,
    /// Whether pole i is the second member (derivative = conj of pole i−1's).
    pair_second: Vec<bool>,
    /// Scratch X = dA V_packed.
    x: Mat<f64>,
}

impl PoleDerivativeKernel {
    /// Packs the normalised eigenvectors of `eigen` (pairs adjacent, Im λ > 0 first).
    pub fn new(eigen: &EigenAnalysis) -> Self {
        let n = eigen.len();
        let mut v = Mat::zeros(n, n);
        let mut w = Mat::zeros(n, n);
        let mut pair_first = vec![false; n];
        let mut pair_second = vec![false; n];
        let mut i = 0;
        while i < n {
            match eigen.conjugate[i] {
                Some(k) if k == i + 1 => {
                    pair_first[i] = true;
                    pair_second[i + 1] = true;
                    for r in 0..n {
                        v[(r, i)] = eigen.right[(r, i)].re;
                        v[(r, i + 1)] = eigen.right[(r, i)].im;
                        w[(r, i)] = eigen.left[(r, i)].re;
                        w[(r, i + 1)] = eigen.left[(r, i)].im;
                    }
                    i += 2;
                }
                _ => {
                    for r in 0..n {
                        v[(r, i)] = eigen.right[(r, i)].re;
                        w[(r, i)] = eigen.left[(r, i)].re;
                    }
                    i += 1;
                }
            }
        }
        Self {
            n,
            v,
            w,
            pair_first,
            pair_second,
            x: Mat::zeros(n, n),
        }
    }

    /// Number of poles.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the kernel is empty.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// dλ_i/dp for all poles, for one dense real ∂A/∂p, written into `out` (length n).
    pub fn eigenvalue_derivatives_into(
        &mut self,
        da: MatRef<'_, f64>,
        out: &mut [c64],
    ) -> Result<(), LinearError> {
        let n = self.n;
        if da.nrows() != n || da.ncols() != n {
            return Err(LinearError::DimensionMismatch {
                what: "∂A/∂p",
                expected: format!("{n}×{n}"),
                found: format!("{}×{}", da.nrows(), da.ncols()),
            });
        }
        if out.len() != n {
            return Err(LinearError::DimensionMismatch {
                what: "pole derivative output",
                expected: format!("{n} entries"),
                found: format!("{} entries", out.len()),
            });
        }
        matmul(
            self.x.as_mut(),
            Accum::Replace,
            da,
            self.v.as_ref(),
            1.0,
            Par::Seq,
        );
        self.diagonal_into(out);
        Ok(())
    }

    /// wᴴ X v of every pole from the scratch X = (∂A/∂p) V_packed.
    fn diagonal_into(&self, out: &mut [c64]) {
        let n = self.n;
        for i in 0..n {
            if self.pair_second[i] {
                out[i] = out[i - 1].conj();
                continue;
            }
            let wr = self.w.col_as_slice(i);
            let xr = self.x.col_as_slice(i);
            if self.pair_first[i] {
                let wi = self.w.col_as_slice(i + 1);
                let xi = self.x.col_as_slice(i + 1);
                let (mut re, mut im) = (0.0, 0.0);
                for r in 0..n {
                    // (w_re − i w_im)(x_re + i x_im)
                    re += wr[r] * xr[r] + wi[r] * xi[r];
                    im += wr[r] * xi[r] - wi[r] * xr[r];
                }
                out[i] = c64::new(re, im);
            } else {
                let re: f64 = wr.iter().zip(xr).map(|(a, b)| a * b).sum();
                out[i] = c64::new(re, 0.0);
            }
        }
    }

    /// The poles whose derivative is formed: every real pole and the first
    /// of each conjugate pair (the second's is its conjugate, see
    /// [`Self::complete_conjugates`]), with w (wᴴv = 1) and v as real and
    /// imaginary parts (None for a real pole).
    pub fn representatives(&self) -> Vec<EigenvectorPair<'_>> {
        (0..self.n)
            .filter(|&i| !self.pair_second[i])
            .map(|i| {
                let pair = self.pair_first[i];
                EigenvectorPair {
                    index: i,
                    w_re: self.w.col_as_slice(i),
                    w_im: pair.then(|| self.w.col_as_slice(i + 1)),
                    v_re: self.v.col_as_slice(i),
                    v_im: pair.then(|| self.v.col_as_slice(i + 1)),
                }
            })
            .collect()
    }

    /// Sets the derivative of the second pole of every conjugate pair to the
    /// conjugate of the first's.
    pub fn complete_conjugates(&self, d_lambda: &mut [c64]) {
        for i in 1..self.n.min(d_lambda.len()) {
            if self.pair_second[i] {
                d_lambda[i] = d_lambda[i - 1].conj();
            }
        }
    }

    /// dλ/dp for one ∂A/∂p (allocating convenience form).
    pub fn eigenvalue_derivatives(&mut self, da: MatRef<'_, f64>) -> Result<Vec<c64>, LinearError> {
        let mut out = vec![c64::new(0.0, 0.0); self.n];
        self.eigenvalue_derivatives_into(da, &mut out)?;
        Ok(out)
    }

    /// Batched form: row k of the result holds dλ_i/dp_k for parameter k (n_params × n).
    pub fn eigenvalue_derivatives_batch(
        &mut self,
        das: &[MatRef<'_, f64>],
    ) -> Result<Mat<c64>, LinearError> {
        let mut out = Mat::<c64>::zeros(das.len(), self.n);
        let mut row = vec![c64::new(0.0, 0.0); self.n];
        for (k, da) in das.iter().enumerate() {
            self.eigenvalue_derivatives_into(*da, &mut row)?;
            for (i, x) in row.iter().enumerate() {
                out[(k, i)] = *x;
            }
        }
        Ok(out)
    }

    /// dλ, dω, dζ, d(ω/Ω) of all poles for one ∂A/∂p.
    pub fn pole_derivatives(
        &mut self,
        eigen: &EigenAnalysis,
        da: MatRef<'_, f64>,
        omega_rotor: f64,
    ) -> Result<Vec<PoleDerivative>, LinearError> {
        let d = self.eigenvalue_derivatives(da)?;
        Ok(eigen
            .values
            .iter()
            .zip(d)
            .map(|(l, dl)| pole_derivative(*l, dl, omega_rotor))
            .collect())
    }
}

/// First-order extrapolation λ(p + Δp) ≈ λ + (dλ/dp) Δp.
pub fn extrapolate_eigenvalues(values: &[c64], d_lambda: &[c64], dp: f64) -> Vec<c64> {
    values
        .iter()
        .zip(d_lambda)
        .map(|(l, d)| *l + *d * dp)
        .collect()
}

/// Eq. 30-31: the linearly extrapolated state matrix A(p) + (∂A/∂p) Δp (trim and mode
/// changes neglected); its eigenvalues are the paper's "linearly extrapolated eigenvalues".
pub fn extrapolate_state_matrix(a: MatRef<'_, f64>, da: MatRef<'_, f64>, dp: f64) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] + dp * da[(i, j)])
}
