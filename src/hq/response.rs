//! Exact single-channel frequency response G(iω) = c(iωI − A)⁻¹b + d (paper Eq. 2) and its
//! parameter derivative (paper Eq. 3), behind the [`FrequencyResponse`] trait that the
//! ADS-33 metric code works on.
//!
//! Fast path: modal form A = VΛV⁻¹, G(iω) = d + Σ_k α_k β_k / (iω − λ_k) with α = cV,
//! β = V⁻¹b (eigenvectors once, O(n) per frequency). It is used only when the eigenvector
//! matrix (columns scaled to unit norm) has a 1-norm condition number below
//! [`ModalOptions::max_condition`] AND agrees with a direct complex LU solve at a few spot
//! frequencies; otherwise every frequency is a dense complex LU solve of (iωI − A)x = b.
//! Even on the modal path, a frequency whose modal sum is dominated by cancellation (round-off
//! estimate above [`ModalOptions::tolerance`]) is evaluated by the direct solve.

use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, MatRef, c64};

use super::HqError;
use super::state_space::StateSpace;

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
    /// Disable the modal path (always LU), e.g. for testing the fallback.
    pub force_direct: bool,
}

impl Default for ModalOptions {
    fn default() -> Self {
        ModalOptions {
            max_condition: 1e8,
            tolerance: 1e-11,
            force_direct: false,
        }
    }
}

/// How [`ChannelModel`] evaluates G(iω).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResponseMethod {
    /// Modal form, O(n) per frequency.
    Modal,
    /// Dense complex LU per frequency.
    DirectLu,
}

#[derive(Debug, Clone)]
struct ModalForm {
    lambda: Vec<c64>,
    /// Unit-column right eigenvectors V.
    v: Mat<c64>,
    /// V⁻¹.
    v_inv: Mat<c64>,
    /// α = cV.
    alpha: Vec<c64>,
    /// β = V⁻¹b.
    beta: Vec<c64>,
    /// 16·ε·max(cond(V), n): round-off factor of the modal sums.
    err_factor: f64,
    /// Accepted relative error.
    tolerance: f64,
}

/// One input–output channel of a [`StateSpace`] model, prepared for exact evaluation.
#[derive(Debug, Clone)]
pub struct ChannelModel {
    a: Mat<f64>,
    b_col: Vec<f64>,
    c_row: Vec<f64>,
    d: f64,
    input: usize,
    modal: Option<ModalForm>,
    eigenvector_condition: f64,
    hints: Vec<f64>,
}

impl ChannelModel {
    /// Prepares channel (input, output); computes the eigen-decomposition once.
    pub fn new(
        model: &StateSpace,
        input: usize,
        output: usize,
        options: &ModalOptions,
    ) -> Result<Self, HqError> {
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
        let mut ch = ChannelModel {
            a: model.a.clone(),
            b_col,
            c_row,
            d: model.d[(output, input)],
            input,
            modal: None,
            eigenvector_condition: f64::INFINITY,
            hints: Vec::new(),
        };
        let evd = model
            .a
            .eigen()
            .map_err(|e| HqError::Numerical(format!("eigen-decomposition of A failed: {e:?}")))?;
        let lambda: Vec<c64> = (0..n).map(|k| evd.S()[k]).collect();
        // Phase hints: |Im λ| and |Im λ| ± |Re λ|, ±2|Re λ| (the band where a pole turns the phase).
        for l in &lambda {
            let (wd, sig) = (l.im.abs(), l.re.abs());
            let wn = l.norm();
            for w in [wd, wd - sig, wd + sig, wd - 2.0 * sig, wd + 2.0 * sig, wn] {
                if w > 0.0 && w.is_finite() {
                    ch.hints.push(w);
                }
            }
        }
        if options.force_direct {
            return Ok(ch);
        }
        let mut v = evd.U().to_owned();
        for k in 0..n {
            let norm = v.col(k).norm_l2();
            if norm > 0.0 {
                for i in 0..n {
                    v[(i, k)] /= norm;
                }
            }
        }
        let v_inv = v.partial_piv_lu().inverse();
        let cond = col_norm_1(v.as_ref()) * col_norm_1(v_inv.as_ref());
        ch.eigenvector_condition = cond;
        if !(cond.is_finite() && cond <= options.max_condition) {
            return Ok(ch);
        }
        let alpha: Vec<c64> = (0..n)
            .map(|k| (0..n).map(|i| v[(i, k)] * ch.c_row[i]).sum())
            .collect();
        let beta: Vec<c64> = (0..n)
            .map(|k| (0..n).map(|j| v_inv[(k, j)] * ch.b_col[j]).sum())
            .collect();
        let modal = ModalForm {
            lambda,
            v,
            v_inv,
            alpha,
            beta,
            err_factor: 16.0 * f64::EPSILON * cond.max(n as f64),
            tolerance: options.tolerance,
        };
        // Spot check against the direct solve at frequencies spread over the modes.
        let mut spots: Vec<f64> = vec![0.1, 1.0, 10.0];
        spots.extend(modal.lambda.iter().map(|l| l.norm() * 1.1 + 1e-3).take(3));
        for w in spots {
            let Some(gm) = modal_response(&modal, ch.d, w, modal.tolerance) else {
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
        self.eigenvector_condition
    }

    /// Number of states n.
    pub fn n_states(&self) -> usize {
        self.b_col.len()
    }

    /// Input index of the channel (column of B).
    pub fn input(&self) -> usize {
        self.input
    }

    /// Direct evaluation: solve (iωI − A)x = b by complex LU, G = c·x + d.
    pub fn direct_response(&self, omega: f64) -> c64 {
        let (x, _) = self.direct_solves(omega, false);
        dot_real(&self.c_row, x.as_ref()) + self.d
    }

    /// x = (iωI − A)⁻¹b and (if wanted) y = (iωI − A)⁻ᵀcᵀ by complex LU.
    fn direct_solves(&self, omega: f64, want_left: bool) -> (Mat<c64>, Option<Mat<c64>>) {
        let n = self.n_states();
        let m = Mat::<c64>::from_fn(n, n, |i, j| {
            let diag = if i == j { omega } else { 0.0 };
            c64::new(-self.a[(i, j)], diag)
        });
        let lu = m.partial_piv_lu();
        let x = lu.solve(Mat::<c64>::from_fn(n, 1, |i, _| {
            c64::new(self.b_col[i], 0.0)
        }));
        let y = want_left.then(|| {
            lu.solve_transpose(Mat::<c64>::from_fn(n, 1, |i, _| {
                c64::new(self.c_row[i], 0.0)
            }))
        });
        (x, y)
    }

    /// Right and left resolvent vectors at ω: x = (iωI − A)⁻¹b, y = (iωI − A)⁻ᵀcᵀ, so that
    /// G = cx + d, dG/dω = −i yᵀx and (Eq. 3) ∂G/∂p = yᵀ(∂A/∂p)x + yᵀ(∂B/∂p)_col.
    pub fn resolvent_vectors(&self, omega: f64) -> (Vec<c64>, Vec<c64>) {
        let n = self.n_states();
        match &self.modal {
            Some(m) if modal_response(m, self.d, omega, m.tolerance).is_some() => {
                let s = c64::new(0.0, omega);
                let r: Vec<c64> = m.lambda.iter().map(|l| (s - l).inv()).collect();
                let mut x = vec![c64::new(0.0, 0.0); n];
                let mut y = vec![c64::new(0.0, 0.0); n];
                for (k, rk) in r.iter().enumerate() {
                    let xb = m.beta[k] * rk;
                    let ya = m.alpha[k] * rk;
                    let vk = m.v.col(k);
                    let wk = m.v_inv.row(k);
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

    /// x, y of [`Self::resolvent_vectors`] by complex LU.
    fn direct_vectors(&self, omega: f64) -> (Vec<c64>, Vec<c64>) {
        let n = self.n_states();
        let (x, y) = self.direct_solves(omega, true);
        let y = y.expect("left solve requested");
        (
            (0..n).map(|i| x[(i, 0)]).collect(),
            (0..n).map(|i| y[(i, 0)]).collect(),
        )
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
fn modal_response(m: &ModalForm, d: f64, omega: f64, tolerance: f64) -> Option<c64> {
    let s = c64::new(0.0, omega);
    let mut g = c64::new(d, 0.0);
    let mut size = d.abs();
    for k in 0..m.lambda.len() {
        let t = m.alpha[k] * m.beta[k] / (s - m.lambda[k]);
        g += t;
        size += t.norm();
    }
    (m.err_factor * size <= tolerance * g.norm()).then_some(g)
}

fn dot_real(c: &[f64], x: MatRef<'_, c64>) -> c64 {
    c.iter().enumerate().map(|(i, ci)| x[(i, 0)] * *ci).sum()
}

/// Operator 1-norm (largest column sum of |entries|).
fn col_norm_1(m: MatRef<'_, c64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].norm()).sum::<f64>())
        .fold(0.0, f64::max)
}

impl FrequencyResponse for ChannelModel {
    fn response(&self, omega: f64) -> c64 {
        match &self.modal {
            Some(m) => modal_response(m, self.d, omega, m.tolerance)
                .unwrap_or_else(|| self.direct_response(omega)),
            None => self.direct_response(omega),
        }
    }
    /// Exact: dG/dω = −i c(iωI − A)⁻²b (modal: −i Σ α_k β_k/(iω − λ_k)²).
    fn response_slope(&self, omega: f64) -> c64 {
        let mi = c64::new(0.0, -1.0);
        match &self.modal {
            Some(m) => {
                let s = c64::new(0.0, omega);
                let mut acc = c64::new(0.0, 0.0);
                let mut size = 0.0;
                for k in 0..m.lambda.len() {
                    let r = (s - m.lambda[k]).inv();
                    let t = m.alpha[k] * m.beta[k] * r * r;
                    acc += t;
                    size += t.norm();
                }
                if m.err_factor * size <= m.tolerance * acc.norm() {
                    return mi * acc;
                }
                let (x, y) = self.direct_vectors(omega);
                mi * x.iter().zip(&y).map(|(a, b)| a * b).sum::<c64>()
            }
            None => {
                let (x, y) = self.direct_vectors(omega);
                mi * x.iter().zip(&y).map(|(a, b)| a * b).sum::<c64>()
            }
        }
    }
    /// Modal sum accepted to 1e-7 relative round-off estimate (direct solve beyond).
    fn response_coarse(&self, omega: f64) -> c64 {
        match &self.modal {
            Some(m) => modal_response(m, self.d, omega, 1e-7)
                .unwrap_or_else(|| self.direct_response(omega)),
            None => self.direct_response(omega),
        }
    }
    fn phase_hints(&self) -> Vec<f64> {
        self.hints.clone()
    }
}
