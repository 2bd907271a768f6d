//! Exact single-channel frequency response G(iω) = c(iωI − A)⁻¹b + d (paper Eq. 2) and its
//! parameter derivative (paper Eq. 3), behind the [`FrequencyResponse`] trait that the
//! ADS-33 metric code works on.
//!
//! Fast path: modal form A = VΛV⁻¹, G(iω) = d + Σ_k α_k β_k / (iω − λ_k) with α = cV,
//! β = V⁻¹b (eigenvectors once, O(n) per frequency). It is used only when the eigenvector
//! matrix (columns scaled to unit norm) has a 1-norm condition number below
//! [`ModalOptions::max_condition`] AND agrees with a direct LU solve at a few spot
//! frequencies; otherwise every frequency is a direct LU solve of (iωI − A)x = b.
//! Even on the modal path, a frequency whose modal sum is dominated by cancellation (round-off
//! estimate above [`ModalOptions::tolerance`]) is evaluated by the direct solve.
//!
//! Direct solves: D⁻¹AD = QHQᵀ (exact power-of-2 balancing D, then Householder reduction to
//! upper Hessenberg H, once per A), then per frequency an LU with partial pivoting of
//! iωI − H, O(n²) instead of a dense O(n³) LU of iωI − A; both are backward stable, so the
//! results agree with the dense LU to round-off (Laub, IEEE TAC 1981, for this use of the
//! Hessenberg form; the balancing as LAPACK's `gebal`).
//!
//! Sharing: the eigen-decomposition and the Hessenberg form belong to A, not to a channel.
//! [`ModalStateSpace`] holds them once for a model (optionally from an existing
//! `linear::EigenAnalysis`, V⁻¹ = Wᴴ from its left eigenvectors) and hands out
//! [`ChannelModel`]s that share them (`Arc`); each channel still makes its own modal spot
//! checks and round-off decisions, exactly as a stand-alone [`ChannelModel::new`].

use std::cell::RefCell;
use std::sync::Arc;

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatRef, c64};

use super::HqError;
use super::state_space::StateSpace;
use crate::linear::EigenAnalysis;

/// A scalar frequency response evaluated exactly at any ω > 0 [rad/s].
pub trait FrequencyResponse {
    /// G(iω).
    fn response(&self, omega: f64) -> c64;

    /// dG(iω)/dω. Default: 4th-order central difference (step 1e-4·ω); implementors with an
    /// exact slope override it (the state-space model does).
    fn response_slope(&self, omega: f64) -> c64 {
        let h = 1e-4 * omega.abs().max(1e-8);
        let g = |w: f64| self.response(w);
        (g(omega - 2.0 * h) - g(omega + 2.0 * h) + (g(omega + h) - g(omega - h)) * 8.0) / (12.0 * h)
    }

    /// G(iω) to a loose accuracy (~1e-6 relative suffices), used only to track the phase
    /// branch and bracket crossings on the grid. Default: [`Self::response`].
    fn response_coarse(&self, omega: f64) -> c64 {
        self.response(omega)
    }

    /// Frequencies [rad/s] near which the phase may change fast (e.g. |Im λ| of lightly
    /// damped poles); the phase tracker adds grid points there. Default: none.
    fn phase_hints(&self) -> Vec<f64> {
        Vec::new()
    }

    /// The finite poles and zeros of G and its pure delay, when known: the factored form
    /// that anchors the phase branch and finds the fragile poles and zeros
    /// ([`super::metrics`]). Default: None (then the branch is picked at the start frequency).
    fn factors(&self) -> Option<Factors> {
        None
    }
}

/// Finite poles and zeros of a scalar response G(s) = K Π(s − z)/Π(s − p)·e^(−τs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Factors {
    /// Poles p.
    pub poles: Vec<c64>,
    /// Finite zeros z.
    pub zeros: Vec<c64>,
    /// Pure time delay τ [s].
    pub delay: f64,
}

/// Roots of the ascending-power polynomial a_0 + a_1 s + … (eigenvalues of its companion
/// matrix; trailing zero coefficients dropped).
pub fn polynomial_roots(coeffs: &[f64]) -> Vec<c64> {
    let mut c = coeffs.to_vec();
    while c.last().is_some_and(|x| *x == 0.0) {
        c.pop();
    }
    let n = c.len().saturating_sub(1);
    if n == 0 {
        return Vec::new();
    }
    let lead = c[n];
    let m = Mat::<f64>::from_fn(n, n, |i, j| {
        if i == 0 {
            -c[n - 1 - j] / lead
        } else if j + 1 == i {
            1.0
        } else {
            0.0
        }
    });
    m.eigenvalues().unwrap_or_default()
}

/// A closure ω ↦ G(iω) as a [`FrequencyResponse`] (slope by central difference).
pub struct FnResponse<F: Fn(f64) -> c64>(pub F);

impl<F: Fn(f64) -> c64> FrequencyResponse for FnResponse<F> {
    fn response(&self, omega: f64) -> c64 {
        (self.0)(omega)
    }
}

/// G(s) = N(s)/D(s)·e^(−τs), polynomials in ascending powers of s; exact value and slope.
#[derive(Debug, Clone)]
pub struct RationalDelay {
    /// Numerator coefficients n_0 + n_1 s + …
    pub num: Vec<f64>,
    /// Denominator coefficients d_0 + d_1 s + …
    pub den: Vec<f64>,
    /// Pure time delay τ [s].
    pub delay: f64,
}

impl RationalDelay {
    /// Evaluates a polynomial and its s-derivative at s (Horner).
    fn poly(coeffs: &[f64], s: c64) -> (c64, c64) {
        let mut p = c64::new(0.0, 0.0);
        let mut dp = c64::new(0.0, 0.0);
        for &a in coeffs.iter().rev() {
            dp = dp * s + p;
            p = p * s + a;
        }
        (p, dp)
    }
    /// Product of two ascending-power polynomials.
    pub fn poly_mul(p: &[f64], q: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; p.len() + q.len() - 1];
        for (i, a) in p.iter().enumerate() {
            for (j, b) in q.iter().enumerate() {
                r[i + j] += a * b;
            }
        }
        r
    }
}

impl FrequencyResponse for RationalDelay {
    fn response(&self, omega: f64) -> c64 {
        let s = c64::new(0.0, omega);
        let (n, _) = Self::poly(&self.num, s);
        let (d, _) = Self::poly(&self.den, s);
        n / d * (-s * self.delay).exp()
    }
    /// dG/dω = i dG/ds, dG/ds = G (N'/N − D'/D − τ).
    fn response_slope(&self, omega: f64) -> c64 {
        let s = c64::new(0.0, omega);
        let (n, dn) = Self::poly(&self.num, s);
        let (d, dd) = Self::poly(&self.den, s);
        let e = (-s * self.delay).exp();
        let dg_ds = (dn * d - n * dd) / (d * d) * e - n / d * e * self.delay;
        c64::new(0.0, 1.0) * dg_ds
    }
    fn factors(&self) -> Option<Factors> {
        Some(Factors {
            poles: polynomial_roots(&self.den),
            zeros: polynomial_roots(&self.num),
            delay: self.delay,
        })
    }
}

/// Tuning of the modal fast path.
#[derive(Debug, Clone, Copy)]
pub struct ModalOptions {
    /// Largest accepted 1-norm condition number of the unit-column eigenvector matrix.
    pub max_condition: f64,
    /// Relative accuracy demanded from a modal evaluation: each one carries the round-off
    /// estimate 16·ε·max(cond(V), n)·Σ_k|α_k β_k/(iω − λ_k)| / |G| (cancellation in the modal
    /// sum, e.g. at high frequency for a high relative degree); above this tolerance that
    /// frequency is evaluated by the direct LU solve instead. The spot checks against LU must
    /// agree to 10× this tolerance or the modal path is dropped entirely.
    pub tolerance: f64,
    /// Relative accuracy demanded from modal resolvent vectors x = (iωI − A)⁻¹b,
    /// y = (iωI − A)⁻ᵀcᵀ ([`ChannelModel::resolvent_matrices`], the inputs of the metric
    /// derivatives): the round-off estimate 16·ε·max(cond(V), n)·Σ_k|β_k/(iω − λ_k)|/‖x‖
    /// (and the same for y). Derivatives need fewer digits than the metrics themselves; a
    /// frequency above it is solved directly.
    pub sensitivity_tolerance: f64,
    /// Disable the modal path (always LU), e.g. for testing the fallback.
    pub force_direct: bool,
}

impl Default for ModalOptions {
    fn default() -> Self {
        ModalOptions {
            max_condition: 1e8,
            tolerance: 1e-11,
            sensitivity_tolerance: 1e-8,
            force_direct: false,
        }
    }
}

/// How [`ChannelModel`] evaluates G(iω).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResponseMethod {
    /// Modal form, O(n) per frequency.
    Modal,
    /// Direct solve per frequency: LU with partial pivoting of the shifted Hessenberg form
    /// iωI − H (A = QHQᵀ), O(n²).
    DirectLu,
}

/// D⁻¹AD = QHQᵀ: D diagonal (powers of 2, exact) balancing the rows and columns of A, H upper
/// Hessenberg and Q orthogonal (Householder reduction), for the direct solves:
/// (iωI − A)⁻¹ = DQ(iωI − H)⁻¹QᵀD⁻¹. Balancing first (as LAPACK's `gebal` before `gehrd`)
/// keeps the reduction's normwise round-off relative to the balanced matrix, so badly scaled
/// states (m/s next to mass-normalised modal coordinates) keep their small entries' accuracy.
#[derive(Debug)]
struct Hessenberg {
    n: usize,
    /// D.
    d: Vec<f64>,
    /// H, row-major (entries below the subdiagonal are zero).
    h: Vec<f64>,
    /// Q, column-major.
    q: Vec<f64>,
}

/// Parlett–Reinsch balancing (radix 2, 1-norms of the off-diagonal parts): scales the
/// column-major n×n `w` in place to D⁻¹WD and returns D.
fn balance(w: &mut [f64], n: usize) -> Vec<f64> {
    let mut d = vec![1.0; n];
    for _sweep in 0..100 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in (0..n).filter(|j| *j != i) {
                c += w[i * n + j].abs();
                r += w[j * n + i].abs();
            }
            if c == 0.0 || r == 0.0 || !(c + r).is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 && f < 1e150 {
                f *= 2.0;
                c *= 4.0;
            }
            while c >= r * 2.0 && f > 1e-150 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                d[i] *= f;
                for j in 0..n {
                    w[j * n + i] /= f; // row i
                }
                for x in &mut w[i * n..(i + 1) * n] {
                    *x *= f; // column i
                }
            }
        }
        if done {
            break;
        }
    }
    d
}

impl Hessenberg {
    fn new(a: MatRef<'_, f64>) -> Self {
        let n = a.nrows();
        // column-major working copy of A, balanced
        let mut w: Vec<f64> = (0..n * n).map(|k| a[(k % n, k / n)]).collect();
        let d = balance(&mut w, n);
        let mut q: Vec<f64> = (0..n * n)
            .map(|k| if k % n == k / n { 1.0 } else { 0.0 })
            .collect();
        let mut v = vec![0.0; n];
        let mut t = vec![0.0; n];
        for k in 0..n.saturating_sub(2) {
            // reflector P = I − τvvᵀ on rows/columns k+1..n taking w[k+1.., k] to (α, 0, …)
            let m = n - k - 1;
            let col = &w[k * n + k + 1..k * n + n];
            let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm == 0.0 {
                continue;
            }
            let alpha = if col[0] > 0.0 { -norm } else { norm };
            v[..m].copy_from_slice(col);
            v[0] -= alpha;
            let vv: f64 = v[..m].iter().map(|x| x * x).sum();
            if vv == 0.0 {
                continue;
            }
            let tau = 2.0 / vv;
            let v = &v[..m];
            // W ← P W (columns k+1..n; column k becomes (α, 0, …) exactly)
            for j in k + 1..n {
                let c = &mut w[j * n + k + 1..j * n + n];
                let s = tau * c.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
                c.iter_mut().zip(v).for_each(|(x, y)| *x -= s * y);
            }
            w[k * n + k + 1] = alpha;
            w[k * n + k + 2..k * n + n]
                .iter_mut()
                .for_each(|x| *x = 0.0);
            // W ← W P and Q ← Q P (all rows, columns k+1..n)
            for mat in [&mut w, &mut q] {
                t.iter_mut().for_each(|x| *x = 0.0);
                for (jj, vj) in v.iter().enumerate() {
                    let c = &mat[(k + 1 + jj) * n..(k + 2 + jj) * n];
                    t.iter_mut().zip(c).for_each(|(x, y)| *x += y * vj);
                }
                for (jj, vj) in v.iter().enumerate() {
                    let c = &mut mat[(k + 1 + jj) * n..(k + 2 + jj) * n];
                    let f = tau * vj;
                    c.iter_mut().zip(&t).for_each(|(x, y)| *x -= f * y);
                }
            }
        }
        let mut h = vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                h[i * n + j] = w[j * n + i];
            }
        }
        Hessenberg { n, d, h, q }
    }

    /// QᵀD⁻¹b for a real column b.
    fn input(&self, b: &[f64]) -> Vec<f64> {
        let scaled: Vec<f64> = b.iter().zip(&self.d).map(|(x, d)| x / d).collect();
        self.qt(&scaled)
    }

    /// QᵀDcᵀ for a real row c, so that c(iωI − A)⁻¹ = (QᵀDcᵀ)ᵀ(iωI − H)⁻¹QᵀD⁻¹.
    fn output(&self, c: &[f64]) -> Vec<f64> {
        let scaled: Vec<f64> = c.iter().zip(&self.d).map(|(x, d)| x * d).collect();
        self.qt(&scaled)
    }

    fn qt(&self, x: &[f64]) -> Vec<f64> {
        let n = self.n;
        (0..n)
            .map(|j| {
                self.q[j * n..(j + 1) * n]
                    .iter()
                    .zip(x)
                    .map(|(a, b)| a * b)
                    .sum()
            })
            .collect()
    }

    /// DQŷ (right) or D⁻¹Qẑ (left, `inverse_scaling`) for a complex vector.
    fn back(&self, y: &[c64], inverse_scaling: bool) -> Vec<c64> {
        let n = self.n;
        let mut x = vec![c64::new(0.0, 0.0); n];
        for (j, yj) in y.iter().enumerate() {
            for (xi, qij) in x.iter_mut().zip(&self.q[j * n..(j + 1) * n]) {
                *xi += yj * *qij;
            }
        }
        for (xi, d) in x.iter_mut().zip(&self.d) {
            *xi = if inverse_scaling { *xi / *d } else { *xi * *d };
        }
        x
    }

    /// Runs `f` on the LU with partial pivoting of iωI − H (rows k, k+1 are the only
    /// candidates at step k), factored in a per-thread scratch buffer. The factors are kept
    /// as separate real and imaginary parts so that the row operations vectorize.
    fn with_factor<R>(&self, omega: f64, f: impl FnOnce(&HessenbergLu<'_>) -> R) -> R {
        thread_local! {
            static SCRATCH: RefCell<LuScratch> = const { RefCell::new(LuScratch::new()) };
        }
        SCRATCH.with(|cell| {
            let mut guard = cell.borrow_mut();
            let LuScratch { re, im, swap, l } = &mut *guard;
            let n = self.n;
            // Only the upper Hessenberg band of (re, im) is written and ever read.
            re.resize(n * n, 0.0);
            im.resize(n * n, 0.0);
            swap.clear();
            swap.resize(n.saturating_sub(1), false);
            l.clear();
            l.resize(n.saturating_sub(1), c64::new(0.0, 0.0));
            for i in 0..n {
                let j0 = i.saturating_sub(1);
                let row = i * n + j0..(i + 1) * n;
                for (d, h) in re[row.clone()].iter_mut().zip(&self.h[row.clone()]) {
                    *d = -h;
                }
                im[row].iter_mut().for_each(|x| *x = 0.0);
                im[i * n + i] = omega;
            }
            let abs1 = |r: f64, i: f64| r.abs() + i.abs();
            for k in 0..n.saturating_sub(1) {
                let (kk, k1k) = (k * n + k, (k + 1) * n + k);
                if abs1(re[k1k], im[k1k]) > abs1(re[kk], im[kk]) {
                    for part in [&mut *re, &mut *im] {
                        let (upper, lower) = part.split_at_mut((k + 1) * n);
                        upper[kk..(k + 1) * n].swap_with_slice(&mut lower[k..n]);
                    }
                    swap[k] = true;
                }
                if re[k1k] == 0.0 && im[k1k] == 0.0 {
                    continue;
                }
                let lk = c64::new(re[k1k], im[k1k]) / c64::new(re[kk], im[kk]);
                l[k] = lk;
                re[k1k] = 0.0;
                im[k1k] = 0.0;
                // row k+1 −= l_k · row k (columns k+1..n)
                let (ur, lr) = re.split_at_mut((k + 1) * n);
                let (ui, li) = im.split_at_mut((k + 1) * n);
                let (yr, yi) = (&ur[kk + 1..(k + 1) * n], &ui[kk + 1..(k + 1) * n]);
                let (xr, xi) = (&mut lr[k + 1..n], &mut li[k + 1..n]);
                for (((xr, xi), yr), yi) in xr.iter_mut().zip(xi.iter_mut()).zip(yr).zip(yi) {
                    *xr -= lk.re * yr - lk.im * yi;
                    *xi -= lk.re * yi + lk.im * yr;
                }
            }
            f(&HessenbergLu { n, re, im, swap, l })
        })
    }
}

/// Reused storage of [`Hessenberg::with_factor`].
struct LuScratch {
    re: Vec<f64>,
    im: Vec<f64>,
    swap: Vec<bool>,
    l: Vec<c64>,
}

impl LuScratch {
    const fn new() -> Self {
        LuScratch {
            re: Vec::new(),
            im: Vec::new(),
            swap: Vec::new(),
            l: Vec::new(),
        }
    }
}

/// The factors of [`Hessenberg::with_factor`]: U in the upper triangle of (`re`, `im`)
/// (row-major), the row interchange and multiplier of each elimination step.
struct HessenbergLu<'s> {
    n: usize,
    re: &'s [f64],
    im: &'s [f64],
    swap: &'s [bool],
    l: &'s [c64],
}

impl HessenbergLu<'_> {
    /// U[i, i].
    fn pivot(&self, i: usize) -> c64 {
        c64::new(self.re[i * self.n + i], self.im[i * self.n + i])
    }

    /// Solves (iωI − H) y = r in place.
    fn solve(&self, r: &mut [c64]) {
        let n = self.n;
        for k in 0..n.saturating_sub(1) {
            if self.swap[k] {
                r.swap(k, k + 1);
            }
            let t = r[k];
            r[k + 1] -= self.l[k] * t;
        }
        // back substitution on split parts: s = r_i − Σ_{j>i} U[i, j] y_j
        let (mut yr, mut yi): (Vec<f64>, Vec<f64>) = r.iter().map(|z| (z.re, z.im)).unzip();
        for i in (0..n).rev() {
            let row = i * n + i + 1..(i + 1) * n;
            let (ur, ui) = (&self.re[row.clone()], &self.im[row]);
            let (mut sr, mut si) = (yr[i], yi[i]);
            for (((ur, ui), yr), yi) in ur.iter().zip(ui).zip(&yr[i + 1..]).zip(&yi[i + 1..]) {
                sr -= ur * yr - ui * yi;
                si -= ur * yi + ui * yr;
            }
            let y = c64::new(sr, si) / self.pivot(i);
            yr[i] = y.re;
            yi[i] = y.im;
        }
        for ((z, re), im) in r.iter_mut().zip(yr).zip(yi) {
            *z = c64::new(re, im);
        }
    }

    /// Solves (iωI − H)ᵀ z = r in place (plain transpose).
    fn solve_transpose(&self, r: &mut [c64]) {
        let n = self.n;
        // Uᵀ t = r, column-oriented: t_i = r_i / U[i, i], then r_j −= U[i, j] t_i (j > i)
        let (mut tr, mut ti): (Vec<f64>, Vec<f64>) = r.iter().map(|z| (z.re, z.im)).unzip();
        for i in 0..n {
            let t = c64::new(tr[i], ti[i]) / self.pivot(i);
            tr[i] = t.re;
            ti[i] = t.im;
            let row = i * n + i + 1..(i + 1) * n;
            let (ur, ui) = (&self.re[row.clone()], &self.im[row]);
            let (rr, ri) = (&mut tr[i + 1..], &mut ti[i + 1..]);
            for (((rr, ri), ur), ui) in rr.iter_mut().zip(ri.iter_mut()).zip(ur).zip(ui) {
                *rr -= ur * t.re - ui * t.im;
                *ri -= ur * t.im + ui * t.re;
            }
        }
        for ((z, re), im) in r.iter_mut().zip(tr).zip(ti) {
            *z = c64::new(re, im);
        }
        // then the transposed eliminations in reverse order
        for k in (0..n.saturating_sub(1)).rev() {
            let t = r[k + 1];
            r[k] -= self.l[k] * t;
            if self.swap[k] {
                r.swap(k, k + 1);
            }
        }
    }
}

/// Eigenvalues, unit-column right eigenvectors V and V⁻¹ of A.
#[derive(Debug)]
struct ModalBasis {
    lambda: Vec<c64>,
    v: Mat<c64>,
    v_inv: Mat<c64>,
}

/// What every channel of one A shares: the Hessenberg form, the modal basis (when accepted
/// by the condition test), phase hints, options.
#[derive(Debug)]
struct SharedDecomposition {
    /// Eigenvalues of A (the channel's poles).
    lambda: Vec<c64>,
    hessenberg: Hessenberg,
    modal: Option<ModalBasis>,
    eigenvector_condition: f64,
    hints: Vec<f64>,
    options: ModalOptions,
}

impl SharedDecomposition {
    /// From eigenvalues and (possibly unnormalised) right eigenvectors; `v_inv` None: V⁻¹ by
    /// LU after normalising the columns of V, else the given inverse of the unit-column V.
    fn new(
        a: MatRef<'_, f64>,
        lambda: Vec<c64>,
        right: Mat<c64>,
        v_inv: Option<Mat<c64>>,
        options: &ModalOptions,
    ) -> Self {
        let n = a.nrows();
        // Phase hints: |Im λ| and |Im λ| ± |Re λ|, ±2|Re λ| (the band where a pole turns the phase).
        let mut hints = Vec::with_capacity(6 * n);
        for l in &lambda {
            let (wd, sig) = (l.im.abs(), l.re.abs());
            let wn = l.norm();
            for w in [wd, wd - sig, wd + sig, wd - 2.0 * sig, wd + 2.0 * sig, wn] {
                if w > 0.0 && w.is_finite() {
                    hints.push(w);
                }
            }
        }
        let mut shared = SharedDecomposition {
            lambda: lambda.clone(),
            hessenberg: Hessenberg::new(a),
            modal: None,
            eigenvector_condition: f64::INFINITY,
            hints,
            options: *options,
        };
        if options.force_direct {
            return shared;
        }
        let (v, v_inv) = match v_inv {
            Some(v_inv) => (right, v_inv),
            None => {
                let mut v = right;
                for k in 0..n {
                    let norm = v.col(k).norm_l2();
                    if norm > 0.0 {
                        for i in 0..n {
                            v[(i, k)] /= norm;
                        }
                    }
                }
                let v_inv = v.partial_piv_lu().inverse();
                (v, v_inv)
            }
        };
        let cond = col_norm_1(v.as_ref()) * col_norm_1(v_inv.as_ref());
        shared.eigenvector_condition = cond;
        if cond.is_finite() && cond <= options.max_condition {
            shared.modal = Some(ModalBasis { lambda, v, v_inv });
        }
        shared
    }
}

/// A [`StateSpace`] model with the decomposition of A that all its channels share: the
/// eigen-decomposition (modal fast path) and the Hessenberg form (direct solves), computed
/// once; [`Self::channel`] is then O(n²) plus a few spot-check solves. Build it from an
/// existing [`EigenAnalysis`] of A (e.g. the poles' `linear::Poles::eigen`) with
/// [`Self::from_eigen`] to skip the eigen-decomposition altogether.
#[derive(Debug, Clone)]
pub struct ModalStateSpace {
    model: StateSpace,
    shared: Arc<SharedDecomposition>,
}

impl ModalStateSpace {
    /// Decomposes A (eigenvalues and right eigenvectors, V⁻¹ by LU) — what
    /// [`ChannelModel::new`] does for one channel.
    pub fn new(model: StateSpace, options: &ModalOptions) -> Result<Self, HqError> {
        let n = model.n_states();
        let evd = model
            .a
            .eigen()
            .map_err(|e| HqError::Numerical(format!("eigen-decomposition of A failed: {e:?}")))?;
        let lambda: Vec<c64> = (0..n).map(|k| evd.S()[k]).collect();
        let right = evd.U().to_owned();
        let shared = SharedDecomposition::new(model.a.as_ref(), lambda, right, None, options);
        Ok(ModalStateSpace {
            model,
            shared: Arc::new(shared),
        })
    }

    /// Reuses an eigen-decomposition of A with left and right eigenvectors: V = the unit
    /// right eigenvectors, V⁻¹ = Wᴴ (rows w_kᴴ, scaled to w_kᴴv_k = 1). Checked in O(n²) on a
    /// probe vector r: AVr = VΛr to 1e-8·‖A‖_F‖V‖_F‖r‖ (else an input error: `eigen` is not
    /// of `model.a`), and WᴴVr = r to 16nε·cond(V)‖r‖ (else V⁻¹ is computed by LU, as in
    /// [`Self::new`]).
    pub fn from_eigen(
        model: StateSpace,
        eigen: &EigenAnalysis,
        options: &ModalOptions,
    ) -> Result<Self, HqError> {
        let n = model.n_states();
        if eigen.len() != n || eigen.right.nrows() != n || eigen.left.nrows() != n {
            return Err(HqError::Input {
                file: "<in memory>".into(),
                key: "eigen".into(),
                reason: format!(
                    "eigen-decomposition of a {}-state matrix for a {n}-state model",
                    eigen.len()
                ),
            });
        }
        let v = &eigen.right;
        let w_h = Mat::<c64>::from_fn(n, n, |k, j| eigen.left[(j, k)].conj());
        let probe: Vec<f64> = (0..n).map(|k| 1.0 + 0.5 * (1.7 * k as f64).sin()).collect();
        let vr = mat_vec(v.as_ref(), probe.iter().map(|x| c64::new(*x, 0.0)));
        let v_lr = mat_vec(
            v.as_ref(),
            probe.iter().zip(&eigen.values).map(|(x, l)| l * *x),
        );
        let r_norm = probe.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut residual = 0.0;
        for (i, target) in v_lr.iter().enumerate() {
            let avr: c64 = (0..n).map(|j| vr[j] * model.a[(i, j)]).sum();
            residual += (avr - target).norm_sqr();
        }
        let a_norm = model.a.norm_l2();
        let v_norm = v.norm_l2();
        let accepted = residual.sqrt() <= 1e-8 * a_norm * v_norm * r_norm; // false for NaN
        if !accepted {
            return Err(HqError::Input {
                file: "<in memory>".into(),
                key: "eigen".into(),
                reason: format!(
                    "not an eigen-decomposition of A: ‖AVr − VΛr‖ = {:.3e} for ‖A‖‖V‖‖r‖ = {:.3e}",
                    residual.sqrt(),
                    a_norm * v_norm * r_norm
                ),
            });
        }
        let back = mat_vec(w_h.as_ref(), vr.iter().copied());
        let inverse_error = back
            .iter()
            .zip(&probe)
            .map(|(x, r)| (x - r).norm_sqr())
            .sum::<f64>()
            .sqrt();
        let cond = col_norm_1(v.as_ref()) * col_norm_1(w_h.as_ref());
        let v_inv = (inverse_error <= 16.0 * n as f64 * f64::EPSILON * cond.max(1.0) * r_norm)
            .then_some(w_h);
        let shared = SharedDecomposition::new(
            model.a.as_ref(),
            eigen.values.clone(),
            eigen.right.clone(),
            v_inv,
            options,
        );
        Ok(ModalStateSpace {
            model,
            shared: Arc::new(shared),
        })
    }

    /// The model.
    pub fn model(&self) -> &StateSpace {
        &self.model
    }

    /// 1-norm condition number of the unit-column eigenvector matrix (∞ if not computed).
    pub fn eigenvector_condition(&self) -> f64 {
        self.shared.eigenvector_condition
    }

    /// Channel (input, output), sharing the decomposition (modal path subject to the
    /// channel's own spot checks, as in [`ChannelModel::new`]).
    pub fn channel(&self, input: usize, output: usize) -> Result<ChannelModel, HqError> {
        let model = &self.model;
        if input >= model.n_inputs() || output >= model.n_outputs() {
            return Err(HqError::Input {
                file: "<in memory>".into(),
                key: "input/output".into(),
                reason: format!(
                    "channel ({input}, {output}) out of range for {} inputs, {} outputs",
                    model.n_inputs(),
                    model.n_outputs()
                ),
            });
        }
        let n = model.n_states();
        let b_col: Vec<f64> = (0..n).map(|i| model.b[(i, input)]).collect();
        let c_row: Vec<f64> = (0..n).map(|j| model.c[(output, j)]).collect();
        let hess = &self.shared.hessenberg;
        let mut ch = ChannelModel {
            shared: self.shared.clone(),
            b_hess: hess.input(&b_col),
            c_hess: hess.output(&c_row),
            b_col,
            c_row,
            d: model.d[(output, input)],
            input,
            modal: None,
        };
        let Some(basis) = &self.shared.modal else {
            return Ok(ch);
        };
        let (v, v_inv) = (basis.v.as_ref(), basis.v_inv.as_ref());
        let alpha: Vec<c64> = (0..n)
            .map(|k| {
                let col = v.col(k);
                (0..n).map(|i| col[i] * ch.c_row[i]).sum()
            })
            .collect();
        let mut beta = vec![c64::new(0.0, 0.0); n];
        for (j, bj) in ch.b_col.iter().enumerate() {
            let col = v_inv.col(j);
            for (k, x) in beta.iter_mut().enumerate() {
                *x += col[k] * *bj;
            }
        }
        let options = &self.shared.options;
        let residue: Vec<c64> = alpha.iter().zip(&beta).map(|(a, b)| a * b).collect();
        let modal = ModalForm {
            alpha,
            beta,
            residue,
            err_factor: 16.0 * f64::EPSILON * self.shared.eigenvector_condition.max(n as f64),
            tolerance: options.tolerance,
        };
        // Spot check against the direct solve at frequencies spread over the modes.
        let mut spots: Vec<f64> = vec![0.1, 1.0, 10.0];
        spots.extend(basis.lambda.iter().map(|l| l.norm() * 1.1 + 1e-3).take(3));
        for w in spots {
            let Some(gm) = modal_response(&basis.lambda, &modal, ch.d, w, modal.tolerance) else {
                continue;
            };
            let gd = ch.direct_response(w);
            let err = (gm - gd).norm();
            if err.is_nan() || err > 10.0 * options.tolerance * gd.norm().max(1e-300) {
                return Ok(ch);
            }
        }
        ch.modal = Some(modal);
        Ok(ch)
    }
}

/// The channel's modal data: α = cV, β = V⁻¹b, the residues α_kβ_k and the round-off guard.
#[derive(Debug, Clone)]
struct ModalForm {
    /// α = cV.
    alpha: Vec<c64>,
    /// β = V⁻¹b.
    beta: Vec<c64>,
    /// α_k β_k.
    residue: Vec<c64>,
    /// 16·ε·max(cond(V), n): round-off factor of the modal sums.
    err_factor: f64,
    /// Accepted relative error.
    tolerance: f64,
}

/// One input–output channel of a [`StateSpace`] model, prepared for exact evaluation. Cheap to
/// clone: the decomposition of A is shared (see [`ModalStateSpace`]).
#[derive(Debug, Clone)]
pub struct ChannelModel {
    shared: Arc<SharedDecomposition>,
    b_col: Vec<f64>,
    c_row: Vec<f64>,
    /// QᵀD⁻¹b and QᵀDcᵀ in the Hessenberg coordinates.
    b_hess: Vec<f64>,
    c_hess: Vec<f64>,
    d: f64,
    input: usize,
    /// Some when the modal path is in use (then `shared.modal` is Some too).
    modal: Option<ModalForm>,
}

impl ChannelModel {
    /// G = c·x + d from a resolvent column x = (iωI − A)⁻¹b.
    pub fn output_of(&self, x: &[c64]) -> c64 {
        self.c_row
            .iter()
            .zip(x)
            .fold(c64::new(self.d, 0.0), |acc, (c, xi)| acc + xi * *c)
    }

    /// Prepares channel (input, output); computes the eigen-decomposition once (for several
    /// channels of one model, build a [`ModalStateSpace`] and take its channels instead).
    pub fn new(
        model: &StateSpace,
        input: usize,
        output: usize,
        options: &ModalOptions,
    ) -> Result<Self, HqError> {
        // `channel` checks the indices
        ModalStateSpace::new(model.clone(), options)?.channel(input, output)
    }

    /// Which evaluation path is in use.
    pub fn method(&self) -> ResponseMethod {
        if self.modal.is_some() {
            ResponseMethod::Modal
        } else {
            ResponseMethod::DirectLu
        }
    }

    /// 1-norm condition number of the unit-column eigenvector matrix (∞ if not computed).
    pub fn eigenvector_condition(&self) -> f64 {
        self.shared.eigenvector_condition
    }

    /// Number of states n.
    pub fn n_states(&self) -> usize {
        self.b_col.len()
    }

    /// Input index of the channel (column of B).
    pub fn input(&self) -> usize {
        self.input
    }

    /// Eigenvalues and the channel's modal data, when the modal path is in use.
    fn modal_parts(&self) -> Option<(&ModalBasis, &ModalForm)> {
        match (&self.shared.modal, &self.modal) {
            (Some(b), Some(m)) => Some((b, m)),
            _ => None,
        }
    }

    /// Direct evaluation: solve (iωI − A)x = b by LU with partial pivoting of the shifted
    /// Hessenberg form (x = DQy, (iωI − H)y = QᵀD⁻¹b), G = c·x + d.
    pub fn direct_response(&self, omega: f64) -> c64 {
        let mut y: Vec<c64> = self.b_hess.iter().map(|b| c64::new(*b, 0.0)).collect();
        self.shared
            .hessenberg
            .with_factor(omega, |lu| lu.solve(&mut y));
        y.iter().zip(&self.c_hess).map(|(y, c)| y * *c).sum::<c64>() + self.d
    }

    /// Hessenberg-coordinate resolvent vectors ŷ = (iωI − H)⁻¹QᵀD⁻¹b,
    /// ẑ = (iωI − H)⁻ᵀQᵀDcᵀ (x = DQŷ, y = D⁻¹Qẑ, and yᵀx = ẑᵀŷ).
    fn direct_hessenberg_vectors(&self, omega: f64) -> (Vec<c64>, Vec<c64>) {
        let mut x: Vec<c64> = self.b_hess.iter().map(|b| c64::new(*b, 0.0)).collect();
        let mut y: Vec<c64> = self.c_hess.iter().map(|c| c64::new(*c, 0.0)).collect();
        self.shared.hessenberg.with_factor(omega, |lu| {
            lu.solve(&mut x);
            lu.solve_transpose(&mut y);
        });
        (x, y)
    }

    /// Right and left resolvent vectors at ω: x = (iωI − A)⁻¹b, y = (iωI − A)⁻ᵀcᵀ, so that
    /// G = cx + d, dG/dω = −i yᵀx and (Eq. 3) ∂G/∂p = yᵀ(∂A/∂p)x + yᵀ(∂B/∂p)_col.
    pub fn resolvent_vectors(&self, omega: f64) -> (Vec<c64>, Vec<c64>) {
        let n = self.n_states();
        match self.modal_parts() {
            Some((basis, m))
                if modal_response(&basis.lambda, m, self.d, omega, m.tolerance).is_some() =>
            {
                let s = c64::new(0.0, omega);
                let r: Vec<c64> = basis.lambda.iter().map(|l| (s - l).inv()).collect();
                let mut x = vec![c64::new(0.0, 0.0); n];
                let mut y = vec![c64::new(0.0, 0.0); n];
                for (k, rk) in r.iter().enumerate() {
                    let xb = m.beta[k] * rk;
                    let ya = m.alpha[k] * rk;
                    let vk = basis.v.col(k);
                    let wk = basis.v_inv.row(k);
                    for (i, (xi, yi)) in x.iter_mut().zip(y.iter_mut()).enumerate() {
                        *xi += vk[i] * xb;
                        *yi += wk[i] * ya;
                    }
                }
                (x, y)
            }
            _ => self.direct_vectors(omega),
        }
    }

    /// [`Self::resolvent_vectors`] at every ω of `omegas`, as Re x, Im x, Re y, Im y
    /// (n × K each, column j for omegas[j]). The direct solves' back-transforms x = DQŷ,
    /// y = D⁻¹Qẑ are done for all frequencies at once as one product with Q.
    pub fn resolvent_matrices(&self, omegas: &[f64]) -> [Mat<f64>; 4] {
        let n = self.n_states();
        let k = omegas.len();
        let mut out: [Mat<f64>; 4] = std::array::from_fn(|_| Mat::zeros(n, k));
        // modal vectors for every frequency at once, X = V(β ⊙ R), Y = V⁻ᵀ(α ⊙ R), kept where
        // their round-off estimate meets the sensitivity tolerance
        let mut direct: Vec<usize> = Vec::new();
        match self.modal_parts() {
            Some((basis, m)) => {
                let tol = self.shared.options.sensitivity_tolerance;
                // plain 2-norms (the values are far from overflow; only a bound is needed)
                let abs = |z: c64| (z.re * z.re + z.im * z.im).sqrt();
                let mut w_norm = vec![0.0; n];
                for i in 0..n {
                    for (q, wq) in w_norm.iter_mut().enumerate() {
                        let z = basis.v_inv[(q, i)];
                        *wq += z.re * z.re + z.im * z.im;
                    }
                }
                w_norm.iter_mut().for_each(|x| *x = x.sqrt());
                let mut cx = Mat::<c64>::zeros(n, k);
                let mut cy = Mat::<c64>::zeros(n, k);
                let mut bound = vec![(0.0, 0.0); k];
                for (j, &w) in omegas.iter().enumerate() {
                    let s = c64::new(0.0, w);
                    for q in 0..n {
                        let r = (s - basis.lambda[q]).inv();
                        cx[(q, j)] = m.beta[q] * r;
                        cy[(q, j)] = m.alpha[q] * r;
                        bound[j].0 += abs(cx[(q, j)]);
                        bound[j].1 += abs(cy[(q, j)]) * w_norm[q];
                    }
                }
                let x = &basis.v * &cx;
                let y = basis.v_inv.transpose() * &cy;
                for j in 0..k {
                    let norm =
                        |m: &Mat<c64>| (0..n).map(|i| abs(m[(i, j)]).powi(2)).sum::<f64>().sqrt();
                    let (nx, ny) = (norm(&x), norm(&y));
                    let ok = m.err_factor * bound[j].0 <= tol * nx
                        && m.err_factor * bound[j].1 <= tol * ny;
                    if !ok {
                        direct.push(j);
                        continue;
                    }
                    for i in 0..n {
                        out[0][(i, j)] = x[(i, j)].re;
                        out[1][(i, j)] = x[(i, j)].im;
                        out[2][(i, j)] = y[(i, j)].re;
                        out[3][(i, j)] = y[(i, j)].im;
                    }
                }
            }
            None => direct.extend(0..k),
        }
        if direct.is_empty() {
            return out;
        }
        // direct frequencies: Hessenberg-coordinate ŷ (columns 2c, 2c+1) and ẑ, then the
        // back-transforms x = DQŷ, y = D⁻¹Qẑ as one product with Q
        let mut hat_x = Mat::<f64>::zeros(n, 2 * direct.len());
        let mut hat_y = Mat::<f64>::zeros(n, 2 * direct.len());
        for (c, &j) in direct.iter().enumerate() {
            let (x, y) = self.direct_hessenberg_vectors(omegas[j]);
            for i in 0..n {
                hat_x[(i, 2 * c)] = x[i].re;
                hat_x[(i, 2 * c + 1)] = x[i].im;
                hat_y[(i, 2 * c)] = y[i].re;
                hat_y[(i, 2 * c + 1)] = y[i].im;
            }
        }
        let hess = &self.shared.hessenberg;
        let q = MatRef::from_column_major_slice(&hess.q, n, n);
        let qx = q * &hat_x;
        let qy = q * &hat_y;
        for (c, &j) in direct.iter().enumerate() {
            for i in 0..n {
                let d = hess.d[i];
                out[0][(i, j)] = qx[(i, 2 * c)] * d;
                out[1][(i, j)] = qx[(i, 2 * c + 1)] * d;
                out[2][(i, j)] = qy[(i, 2 * c)] / d;
                out[3][(i, j)] = qy[(i, 2 * c + 1)] / d;
            }
        }
        out
    }

    /// x, y of [`Self::resolvent_vectors`] by the direct solves.
    fn direct_vectors(&self, omega: f64) -> (Vec<c64>, Vec<c64>) {
        let (x, y) = self.direct_hessenberg_vectors(omega);
        let hess = &self.shared.hessenberg;
        (hess.back(&x, false), hess.back(&y, true))
    }

    /// −i yᵀx = dG/dω by the direct solves.
    fn direct_slope(&self, omega: f64) -> c64 {
        let (x, y) = self.direct_hessenberg_vectors(omega);
        c64::new(0.0, -1.0) * x.iter().zip(&y).map(|(a, b)| a * b).sum::<c64>()
    }

    /// ∂G(iω)/∂p by Eq. 3 for one parameter, C and D independent of p.
    pub fn response_derivative(
        &self,
        omega: f64,
        d_a: MatRef<'_, f64>,
        d_b: MatRef<'_, f64>,
    ) -> c64 {
        let (x, y) = self.resolvent_vectors(omega);
        let n = self.n_states();
        let mut acc = c64::new(0.0, 0.0);
        for (j, xj) in x.iter().enumerate() {
            let col = d_a.col(j);
            let mut t = c64::new(0.0, 0.0);
            for (i, yi) in y.iter().enumerate() {
                t += yi * col[i];
            }
            acc += t * xj;
        }
        for i in 0..n {
            acc += y[i] * d_b[(i, self.input)];
        }
        acc
    }
}

/// Modal G(iω), or None when its round-off estimate exceeds the tolerance.
fn modal_response(
    lambda: &[c64],
    m: &ModalForm,
    d: f64,
    omega: f64,
    tolerance: f64,
) -> Option<c64> {
    let mut g = c64::new(d, 0.0);
    let mut size = d.abs();
    for (r, l) in m.residue.iter().zip(lambda) {
        let t = div(*r, c64::new(-l.re, omega - l.im));
        g += t;
        size += abs(t);
    }
    (m.err_factor * size <= tolerance * g.norm()).then_some(g)
}

/// x/y as `c64`'s division computes it (inlined).
#[inline(always)]
fn div(x: c64, y: c64) -> c64 {
    let ns = y.re * y.re + y.im * y.im;
    c64::new(
        (x.re * y.re + x.im * y.im) / ns,
        (x.im * y.re - x.re * y.im) / ns,
    )
}

/// |z| without `hypot`'s overflow care (the round-off estimates only; values far from
/// 1e±150).
#[inline(always)]
fn abs(z: c64) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}

/// M·x for a complex matrix and vector.
fn mat_vec(m: MatRef<'_, c64>, x: impl Iterator<Item = c64>) -> Vec<c64> {
    let mut y = vec![c64::new(0.0, 0.0); m.nrows()];
    for (j, xj) in x.enumerate() {
        for (yi, mij) in y.iter_mut().zip(m.col(j).iter()) {
            *yi += mij * xj;
        }
    }
    y
}

/// Operator 1-norm (largest column sum of |entries|).
fn col_norm_1(m: MatRef<'_, c64>) -> f64 {
    (0..m.ncols())
        .map(|j| m.col(j).iter().map(|x| abs(*x)).sum::<f64>())
        .fold(0.0, f64::max)
}

impl FrequencyResponse for ChannelModel {
    fn response(&self, omega: f64) -> c64 {
        match self.modal_parts() {
            Some((basis, m)) => modal_response(&basis.lambda, m, self.d, omega, m.tolerance)
                .unwrap_or_else(|| self.direct_response(omega)),
            None => self.direct_response(omega),
        }
    }
    /// Exact: dG/dω = −i c(iωI − A)⁻²b (modal: −i Σ α_k β_k/(iω − λ_k)²).
    fn response_slope(&self, omega: f64) -> c64 {
        let mi = c64::new(0.0, -1.0);
        match self.modal_parts() {
            Some((basis, m)) => {
                let s = c64::new(0.0, omega);
                let mut acc = c64::new(0.0, 0.0);
                let mut size = 0.0;
                for (res, l) in m.residue.iter().zip(&basis.lambda) {
                    let r = (s - l).inv();
                    let t = res * r * r;
                    acc += t;
                    size += abs(t);
                }
                if m.err_factor * size <= m.tolerance * acc.norm() {
                    return mi * acc;
                }
                self.direct_slope(omega)
            }
            None => self.direct_slope(omega),
        }
    }
    /// Modal sum accepted to 1e-7 relative round-off estimate (direct solve beyond).
    fn response_coarse(&self, omega: f64) -> c64 {
        match self.modal_parts() {
            Some((basis, m)) => modal_response(&basis.lambda, m, self.d, omega, 1e-7)
                .unwrap_or_else(|| self.direct_response(omega)),
            None => self.direct_response(omega),
        }
    }
    fn phase_hints(&self) -> Vec<f64> {
        self.shared.hints.clone()
    }
    /// Poles: the eigenvalues of A. Zeros: [`ChannelModel::zeros`] (an ordinary eigenvalue
    /// problem of size n − r, r the relative degree; QZ of the system pencil only as a
    /// fallback).
    fn factors(&self) -> Option<Factors> {
        Some(Factors {
            poles: self.shared.lambda.clone(),
            zeros: self.zeros(),
            delay: 0.0,
        })
    }
}

impl ChannelModel {
    /// Finite transmission zeros of the channel: [`zeros_by_reduction`] on the balanced
    /// Hessenberg form (H, QᵀD⁻¹b, cDQ, d) of the channel (a similarity of the state, so the
    /// same zeros as (A, b, c, d)), or, only when that finds no relative degree ≤ n or a
    /// non-finite value, the QZ route [`zeros_by_qz`]. Either way the zeros with
    /// |z| ≥ 1e8·(1 + max|λ|) are dropped (numerically infinite).
    pub fn zeros(&self) -> Vec<c64> {
        let h = self.hessenberg_matrix();
        // Fallback: the QZ of the (n+1)-pencil, O(n³) with a large constant (right
        // eigenvectors included, see `zeros_by_qz`); used only when the reduction fails.
        let zeros = zeros_by_reduction(h.as_ref(), &self.b_hess, &self.c_hess, self.d)
            .or_else(|| zeros_by_qz(h.as_ref(), &self.b_hess, &self.c_hess, self.d))
            .unwrap_or_default();
        self.finite_zeros(zeros)
    }

    /// The zeros by the QZ of the system pencil only ([`zeros_by_qz`] on the same
    /// Hessenberg form, the same |z| filter as [`Self::zeros`]): the fallback, and an
    /// independent computation to test [`Self::zeros`] against.
    pub fn zeros_qz(&self) -> Vec<c64> {
        let h = self.hessenberg_matrix();
        let zeros = zeros_by_qz(h.as_ref(), &self.b_hess, &self.c_hess, self.d).unwrap_or_default();
        self.finite_zeros(zeros)
    }

    /// H = QᵀD⁻¹ADQ as a matrix.
    fn hessenberg_matrix(&self) -> Mat<f64> {
        let a = &self.shared.hessenberg;
        let n = a.n;
        Mat::<f64>::from_fn(n, n, |i, j| if j + 1 >= i { a.h[i * n + j] } else { 0.0 })
    }

    /// Drops the numerically infinite zeros, |z| ≥ 1e8·(1 + max|λ|), and non-finite values.
    fn finite_zeros(&self, zeros: Vec<c64>) -> Vec<c64> {
        let scale = 1e8
            * (1.0
                + self
                    .shared
                    .lambda
                    .iter()
                    .map(|l| l.norm())
                    .fold(0.0, f64::max));
        zeros
            .into_iter()
            .filter(|z| z.re.is_finite() && z.im.is_finite() && z.norm() < scale)
            .collect()
    }
}

/// Relative threshold of a vanishing Markov parameter in [`zeros_by_reduction`]:
/// |c A^(k−1) b| ≤ `MARKOV_ZERO_TOL`·‖c A^(k−1)‖₂‖b‖₂ counts as zero.
pub const MARKOV_ZERO_TOL: f64 = 1e-10;

/// Transmission zeros of the SISO system (A, b, c, d) from an ordinary eigenvalue problem
/// (eigenvalues only) of size n − r:
/// * d ≠ 0: the eigenvalues of A − b d⁻¹ c (n zeros);
/// * d = 0: r is the relative degree, the first k with |c A^(k−1) b| above
///   [`MARKOV_ZERO_TOL`]·‖c A^(k−1)‖‖b‖. With g = c A^r / (c A^(r−1) b), the feedback
///   A − bg keeps the output identically zero on K = ker [c; cA; …; cA^(r−1)]
///   (c A^(k−1)(A − bg) = c A^k for k < r, and c A^(r−1)(A − bg) = 0), so K is invariant
///   and the zeros are the eigenvalues of Zᵀ(A − bg)Z, Z an orthonormal basis of K: the
///   last n − r columns of the Householder QR of [c; …; cA^(r−1)]ᵀ.
///
/// None when no relative degree r ≤ n is found (G ≡ 0 to the threshold) or an eigenvalue
/// is not finite; the caller then falls back to [`zeros_by_qz`]. Cost: O(r n²) plus one
/// real eigenvalue problem of size n − r.
pub fn zeros_by_reduction(a: MatRef<'_, f64>, b: &[f64], c: &[f64], d: f64) -> Option<Vec<c64>> {
    let n = a.nrows();
    if a.ncols() != n || b.len() != n || c.len() != n {
        return None;
    }
    let eig = |m: Mat<f64>| -> Option<Vec<c64>> {
        let z = real_eigenvalues(m)?;
        z.iter()
            .all(|z| z.re.is_finite() && z.im.is_finite())
            .then_some(z)
    };
    if d != 0.0 {
        return eig(Mat::from_fn(n, n, |i, j| a[(i, j)] - b[i] * c[j] / d));
    }
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
    // row · A
    let times_a = |row: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|j| (0..n).map(|i| row[i] * a[(i, j)]).sum())
            .collect()
    };
    let b_norm = norm(b);
    // rows c A^(k−1), k = 1..r
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut row = c.to_vec();
    let mut markov = None;
    for _ in 0..n {
        let m = dot(&row, b);
        let next = times_a(&row);
        rows.push(row);
        if m.abs() > MARKOV_ZERO_TOL * norm(rows.last()?) * b_norm {
            markov = Some((m, next));
            break;
        }
        row = next;
    }
    let (m, c_ar) = markov?;
    let r = rows.len();
    if !m.is_finite() {
        return None;
    }
    // X = A − b g, g = c A^r / m
    let mut x = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)] - b[i] * c_ar[j] / m);
    // Householder QR of W = [c; …; cA^(r−1)]ᵀ (n × r): P = H_1⋯H_r, W = P [R; 0], so the
    // last n − r columns of P span K; Pᵀ X P = H_r⋯H_1 X H_1⋯H_r.
    let mut w = Mat::<f64>::from_fn(n, r, |i, k| rows[k][i]);
    for k in 0..r {
        let col: Vec<f64> = (k..n).map(|i| w[(i, k)]).collect();
        let nrm = norm(&col);
        if nrm == 0.0 || !nrm.is_finite() {
            return None;
        }
        let alpha = if col[0] > 0.0 { -nrm } else { nrm };
        let mut v = col;
        v[0] -= alpha;
        let tau = 2.0 / dot(&v, &v);
        // H = I − τ v vᵀ on indices k..n
        for j in k..r {
            let s = tau * (k..n).map(|i| v[i - k] * w[(i, j)]).sum::<f64>();
            for i in k..n {
                w[(i, j)] -= s * v[i - k];
            }
        }
        // X ← H X (rows k..n)
        for j in 0..n {
            let s = tau * (k..n).map(|i| v[i - k] * x[(i, j)]).sum::<f64>();
            for i in k..n {
                x[(i, j)] -= s * v[i - k];
            }
        }
        // X ← X H (columns k..n)
        for i in 0..n {
            let s = tau * (k..n).map(|j| x[(i, j)] * v[j - k]).sum::<f64>();
            for j in k..n {
                x[(i, j)] -= s * v[j - k];
            }
        }
    }
    eig(Mat::from_fn(n - r, n - r, |i, j| x[(r + i, r + j)]))
}

/// Eigenvalues of a real square matrix (no eigenvectors): Parlett–Reinsch balancing (as
/// [`balance`], exact powers of 2), then faer's Hessenberg reduction and Francis QR, run
/// sequentially (this is called from inside the sweep's worker threads).
fn real_eigenvalues(m: Mat<f64>) -> Option<Vec<c64>> {
    use faer::linalg::evd::{self, ComputeEigenvectors};
    let n = m.nrows();
    if n == 0 {
        return Some(Vec::new());
    }
    // column-major copy, balanced in place
    let mut w: Vec<f64> = (0..n * n).map(|k| m[(k % n, k / n)]).collect();
    balance(&mut w, n);
    let wm = MatRef::from_column_major_slice(&w, n, n);
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let par = faer::Par::Seq;
    let req = evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::No,
        par,
        Default::default(),
    );
    let mut buf = faer::dyn_stack::MemBuffer::new(req);
    let stack = faer::dyn_stack::MemStack::new(&mut buf);
    evd::evd_real(
        wm,
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        None,
        par,
        stack,
        Default::default(),
    )
    .ok()?;
    Some((0..n).map(|k| c64::new(s_re[k], s_im[k])).collect())
}

/// Finite generalized eigenvalues of the system pencil ([[A, b], [c, d]], diag(I, 0)) by
/// faer's QZ, those with |β| > 1e-12·|α| (the others are the pencil's infinite
/// eigenvalues); None when the QZ fails. O((n+1)³) with a large constant: faer's
/// values-only path returned other values on these pencils, so the right eigenvectors are
/// computed too. The fallback of [`ChannelModel::zeros`] and an independent reference for
/// [`zeros_by_reduction`].
pub fn zeros_by_qz(a: MatRef<'_, f64>, b: &[f64], c: &[f64], d: f64) -> Option<Vec<c64>> {
    use faer::linalg::evd::ComputeEigenvectors;
    use faer::linalg::gevd;
    let n = a.nrows();
    let m = n + 1;
    let mut p = Mat::<f64>::from_fn(m, m, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => b[i],
        (false, true) => c[j],
        (false, false) => d,
    });
    let mut e = Mat::<f64>::from_fn(m, m, |i, j| if i == j && i < n { 1.0 } else { 0.0 });
    // QZ (α = s_re + i s_im, β)
    let mut s_re = faer::diag::Diag::<f64>::zeros(m);
    let mut s_im = faer::diag::Diag::<f64>::zeros(m);
    let mut beta = faer::diag::Diag::<f64>::zeros(m);
    let par = faer::Par::Seq;
    let mut u_right = Mat::<f64>::zeros(m, m);
    let req = gevd::gevd_scratch::<f64>(
        m,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        par,
        Default::default(),
    );
    let mut buf = faer::dyn_stack::MemBuffer::new(req);
    let stack = faer::dyn_stack::MemStack::new(&mut buf);
    gevd::gevd_real(
        p.as_mut(),
        e.as_mut(),
        s_re.as_mut(),
        s_im.as_mut(),
        beta.as_mut(),
        None,
        Some(u_right.as_mut()),
        par,
        stack,
        Default::default(),
    )
    .ok()?;
    // (α, β) per eigenvalue; a complex pair is stored as faer's `GeneralizedEigen` reads
    // it: α = s_re[k] ± i s_im[k] from its first entry k (the second entry's s_re, s_im are
    // not its value), β per entry
    let mut alpha = Vec::with_capacity(m);
    let mut k = 0;
    while k < m {
        if s_im[k] == 0.0 || k + 1 == m {
            alpha.push(c64::new(s_re[k], s_im[k]));
            k += 1;
        } else {
            alpha.push(c64::new(s_re[k], s_im[k]));
            alpha.push(c64::new(s_re[k], -s_im[k]));
            k += 2;
        }
    }
    Some(
        alpha
            .iter()
            .zip(beta.column_vector().iter())
            .filter(|(al, be)| be.abs() > 1e-12 * al.norm())
            .map(|(al, be)| al / *be)
            .filter(|z| z.re.is_finite() && z.im.is_finite())
            .collect(),
    )
}
