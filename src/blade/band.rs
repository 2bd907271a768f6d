//! Symmetric banded matrices and the lowest eigenpairs of a banded
//! generalized eigenproblem K φ = λ M φ (the blade's modes).
//!
//! A blade's finite-element matrices couple only DOFs that share an element,
//! so in the global DOF order they are banded with a half-bandwidth of one
//! element's DOF span (10). Their Cholesky factor keeps the band, and the
//! lowest few modes — the only ones kept — come from subspace iteration with
//! the shifted, factored K + σM (Bathe's method: block inverse iteration with
//! a Rayleigh–Ritz step each pass). The block of p vectors is stored by rows,
//! so every band operation passes over the band once for all of them; each
//! step is O(n·b·p) or O(n·p²) (the factorization O(n·b²)), so the modes
//! cost grows linearly with the number of elements.

use faer::{Mat, Side};

use crate::pseudo_random::Lcg;

/// A symmetric matrix stored by its lower band: `band[i * (b + 1) + k]` =
/// A[i, i − k] for k = 0…b.
#[derive(Debug, Clone)]
pub struct SymmetricBand {
    n: usize,
    b: usize,
    band: Vec<f64>,
}

impl SymmetricBand {
    /// The lower band of a dense symmetric matrix (entries beyond `b` from
    /// the diagonal are taken as zero).
    pub fn from_dense(a: &Mat<f64>, b: usize) -> SymmetricBand {
        let n = a.nrows();
        let b = b.min(n.saturating_sub(1));
        let mut band = vec![0.0; n * (b + 1)];
        for i in 0..n {
            for k in 0..=b.min(i) {
                band[i * (b + 1) + k] = a[(i, i - k)];
            }
        }
        SymmetricBand { n, b, band }
    }

    /// The n × n zero matrix with half-bandwidth b.
    pub fn zeros(n: usize, b: usize) -> SymmetricBand {
        let b = b.min(n.saturating_sub(1));
        SymmetricBand {
            n,
            b,
            band: vec![0.0; n * (b + 1)],
        }
    }

    /// Adds `v` to A[i, j] (and so to A[j, i]); |i − j| must be within the band.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        assert!(
            i - j <= self.b,
            "A[{i}, {j}] lies outside the band {}",
            self.b
        );
        self.band[i * (self.b + 1) + (i - j)] += v;
    }

    /// The dense matrix.
    pub fn to_dense(&self) -> Mat<f64> {
        Mat::from_fn(self.n, self.n, |i, j| self.get(i, j))
    }

    pub fn size(&self) -> usize {
        self.n
    }

    /// A[i, j] (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.b {
            0.0
        } else {
            self.band[i * (self.b + 1) + (i - j)]
        }
    }

    /// Y = A X for a block X of `p` vectors stored by rows (X[i, c] at
    /// `x[i * p + c]`), all vectors in one pass over the band.
    pub fn mul_block(&self, x: &[f64], p: usize, y: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            let row = &self.band[i * (b + 1)..(i + 1) * (b + 1)];
            let (before, rest) = y.split_at_mut(i * p);
            let yi = &mut rest[..p];
            let xi = &x[i * p..(i + 1) * p];
            for c in 0..p {
                yi[c] += row[0] * xi[c];
            }
            for k in 1..=b.min(i) {
                let j = i - k;
                let (xj, yj) = (&x[j * p..(j + 1) * p], &mut before[j * p..(j + 1) * p]);
                for c in 0..p {
                    yi[c] += row[k] * xj[c];
                    yj[c] += row[k] * xi[c];
                }
            }
        }
    }

    /// A + s·B (same size; the wider band).
    pub fn plus_scaled(&self, s: f64, other: &SymmetricBand) -> SymmetricBand {
        let b = self.b.max(other.b);
        let mut band = vec![0.0; self.n * (b + 1)];
        for i in 0..self.n {
            for k in 0..=b.min(i) {
                band[i * (b + 1) + k] = self.get(i, i - k) + s * other.get(i, i - k);
            }
        }
        SymmetricBand { n: self.n, b, band }
    }

    /// The banded Cholesky factor L (A = LLᵀ), or the first pivot that is
    /// not positive.
    pub fn cholesky(&self) -> Result<BandCholesky, usize> {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        let mut l = self.band.clone();
        for i in 0..n {
            for k in (0..=b.min(i)).rev() {
                // L[i, j] with j = i − k
                let j = i - k;
                let mut s = l[i * w + k];
                // Σ_p L[i, p] L[j, p] over p < j within both bands
                let p0 = i.saturating_sub(b);
                for p in p0..j {
                    s -= l[i * w + (i - p)] * l[j * w + (j - p)];
                }
                if k == 0 {
                    if s.is_nan() || s <= 0.0 {
                        return Err(i);
                    }
                    l[i * w] = s.sqrt();
                } else {
                    l[i * w + k] = s / l[j * w];
                }
            }
        }
        Ok(BandCholesky { n, b, l })
    }
}

/// The banded Cholesky factor of a symmetric positive definite band matrix.
#[derive(Debug, Clone)]
pub struct BandCholesky {
    n: usize,
    b: usize,
    l: Vec<f64>,
}

impl BandCholesky {
    /// Solves LLᵀ X = R in place for a block of `p` right-hand sides stored
    /// by rows (as [`SymmetricBand::mul_block`]).
    pub fn solve_block_in_place(&self, x: &mut [f64], p: usize) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        for i in 0..n {
            let (before, rest) = x.split_at_mut(i * p);
            let xi = &mut rest[..p];
            for k in 1..=b.min(i) {
                let l = self.l[i * w + k];
                let xk = &before[(i - k) * p..(i - k + 1) * p];
                for c in 0..p {
                    xi[c] -= l * xk[c];
                }
            }
            let d = 1.0 / self.l[i * w];
            xi.iter_mut().for_each(|v| *v *= d);
        }
        for i in (0..n).rev() {
            let (head, after) = x.split_at_mut((i + 1) * p);
            let xi = &mut head[i * p..];
            for k in 1..=b.min(n - 1 - i) {
                let l = self.l[(i + k) * w + k];
                let xk = &after[(k - 1) * p..k * p];
                for c in 0..p {
                    xi[c] -= l * xk[c];
                }
            }
            let d = 1.0 / self.l[i * w];
            xi.iter_mut().for_each(|v| *v *= d);
        }
    }
}

/// The Rayleigh–Ritz projections (MQ)ᵀZ and QᵀMQ (p × p) of n × p blocks
/// stored by rows, in one pass over them.
fn block_projections(q: &[f64], mq: &[f64], z: &[f64], p: usize) -> (Mat<f64>, Mat<f64>) {
    let (mut g, mut b) = (vec![0.0; p * p], vec![0.0; p * p]);
    let rows = q
        .chunks_exact(p)
        .zip(mq.chunks_exact(p))
        .zip(z.chunks_exact(p));
    for ((qi, mqi), zi) in rows {
        for a in 0..p {
            let (mqa, qa) = (mqi[a], qi[a]);
            let (ga, ba) = (&mut g[a * p..(a + 1) * p], &mut b[a * p..(a + 1) * p]);
            for c in 0..p {
                ga[c] += mqa * zi[c];
                ba[c] += qa * mqi[c];
            }
        }
    }
    (
        Mat::from_fn(p, p, |a, c| g[a * p + c]),
        Mat::from_fn(p, p, |a, c| b[a * p + c]),
    )
}

/// Z = X C (n × q, by rows) of an n × p block X stored by rows and a p × q matrix C.
fn block_times(x: &[f64], p: usize, c: &[f64], q: usize, z: &mut [f64]) {
    for (xi, zi) in x.chunks_exact(p).zip(z.chunks_exact_mut(q)) {
        zi.iter_mut().for_each(|v| *v = 0.0);
        for (a, &xa) in xi.iter().enumerate() {
            let ca = &c[a * q..(a + 1) * q];
            for b in 0..q {
                zi[b] += xa * ca[b];
            }
        }
    }
}

/// The next block of the subspace iteration, Z y = A⁻¹M φ ≈ ν φ, rescaled by
/// μ = 1/ν so that it stays M-orthonormal to the accuracy of the Ritz pairs.
fn next_block(z: &[f64], y: &[f64], mu: &[f64], p: usize, q: &mut [f64]) {
    block_times(z, p, y, p, q);
    for row in q.chunks_exact_mut(p) {
        for (v, &mu_c) in row.iter_mut().zip(mu) {
            *v *= mu_c;
        }
    }
}

/// Failure of [`lowest_eigenpairs`].
#[derive(Debug, Clone, PartialEq)]
pub enum BandEigenError {
    /// K + σM is not positive definite (an unstable or unconstrained system).
    NotPositiveDefinite { sigma: f64 },
    /// The iteration did not reach the tolerance (`residual`: the worst
    /// kept pair's residual over its tolerance).
    NotConverged { iterations: usize, residual: f64 },
    /// The small Rayleigh–Ritz problem failed.
    RayleighRitz(String),
}

/// The `count` lowest eigenpairs of K φ = λ M φ (K symmetric, M symmetric
/// positive definite, both banded) by subspace iteration with the shift σ
/// (K + σM must be positive definite): eigenvalues ascending, eigenvectors
/// M-orthonormal (n × count), each converged to a residual
/// ‖Kφ − λMφ‖ below `tolerance` times (λ_count + σ)‖Mφ‖ (the scale of the
/// highest kept mode) or, where rounding does not allow that, below its
/// rounding floor (see the loop).
pub fn lowest_eigenpairs(
    k: &SymmetricBand,
    m: &SymmetricBand,
    count: usize,
    sigma: f64,
    tolerance: f64,
) -> Result<(Vec<f64>, Mat<f64>), BandEigenError> {
    let n = k.size();
    let count = count.min(n);
    // block size: the kept modes plus guards that set the convergence rate
    let p = (2 * count).max(count + 8).min(n);
    let a = k.plus_scaled(sigma, m);
    let chol = a
        .cholesky()
        .map_err(|_| BandEigenError::NotPositiveDefinite { sigma })?;
    // start: M's diagonal over A's diagonal picks the DOFs of low modes; a
    // deterministic pseudo-random fill keeps the block independent
    let mut x = Mat::<f64>::zeros(n, p);
    let mut rng = Lcg(0x9E37_79B9_7F4A_7C15);
    for c in 0..p {
        for i in 0..n {
            let noise = rng.centered();
            let ratio = m.get(i, i) / a.get(i, i).max(f64::MIN_POSITIVE);
            x[(i, c)] = ratio * (1.0 + 0.5 * noise) * if (i + c) % 2 == 0 { 1.0 } else { -1.0 };
        }
    }
    // ‖A‖∞ (largest absolute row sum)
    let a_norm = (0..n)
        .map(|i| {
            (i.saturating_sub(a.b)..(i + a.b + 1).min(n))
                .map(|j| a.get(i, j).abs())
                .sum::<f64>()
        })
        .fold(0.0_f64, f64::max);
    // the blocks are stored by rows (vector c of row i at i·p + c), so that
    // every band operation runs over the whole block at once; the start is
    // orthonormalised once, the Ritz vectors keep the block independent after
    let start = x.qr().compute_thin_Q();
    let mut q: Vec<f64> = (0..n * p).map(|k| start[(k / p, k % p)]).collect();
    let (mut mq, mut z) = (vec![0.0; n * p], vec![0.0; n * p]);
    // the kept Ritz vectors φ (n × count, by rows), Mφ and Aφ
    let (mut phi_now, mut m_phi, mut a_phi) = (
        vec![0.0; n * count],
        vec![0.0; n * count],
        vec![0.0; n * count],
    );
    let max_iterations = 200;
    let mut worst = f64::INFINITY;
    let mut previous_mu: Vec<f64> = Vec::with_capacity(count);
    for _ in 0..max_iterations {
        // Z = A⁻¹ M Q and Rayleigh–Ritz of the inverse operator:
        // (MQ)ᵀ Z y = ν Qᵀ M Q y with ν = 1/(λ + σ), so the lowest λ (the
        // largest ν) keep their relative accuracy however stiff the highest
        // element modes are
        m.mul_block(&q, p, &mut mq);
        z.copy_from_slice(&mq);
        chol.solve_block_in_place(&mut z, p);
        let (gr, br) = block_projections(&q, &mq, &z, p);
        let gr = Mat::from_fn(p, p, |i, j| 0.5 * (gr[(i, j)] + gr[(j, i)]));
        let br = Mat::from_fn(p, p, |i, j| 0.5 * (br[(i, j)] + br[(j, i)]));
        let (nu, ritz) = definite_pencil_eigen(&gr, &br).map_err(BandEigenError::RayleighRitz)?;
        // largest ν first: Ritz vectors φ = Q y (by rows of y)
        let order: Vec<usize> = (0..p).rev().collect();
        let mu: Vec<f64> = order.iter().map(|&k| 1.0 / nu[k]).collect();
        let y: Vec<f64> = (0..p * p).map(|k| ritz[(k / p, order[k % p])]).collect();
        // the Ritz values converge as the square of the vectors: while a kept
        // one still moves by more than 1e-9, no vector can be converged, and
        // the residuals (a pass over the block) wait
        let settled = previous_mu.len() == count
            && mu
                .iter()
                .zip(&previous_mu)
                .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs());
        previous_mu.clear();
        previous_mu.extend_from_slice(&mu[..count]);
        if !settled {
            next_block(&z, &y, &mu, p, &mut q);
            continue;
        }
        // residuals of the kept pairs on the scale of the highest kept one,
        // ‖Aφ − μMφ‖ / (μ_top ‖Mφ‖), each against the larger of the
        // tolerance and its rounding floor 64ε·max(‖A‖‖φ‖ / (μ_top ‖Mφ‖),
        // μ/μ₀) (a low mode of a fine mesh, or a high kept mode far above the
        // lowest, cannot be resolved below it); Mφ = (MQ) y
        let y_kept: Vec<f64> = (0..p * count)
            .map(|k| y[(k / count) * p + k % count])
            .collect();
        block_times(&q, p, &y_kept, count, &mut phi_now);
        block_times(&mq, p, &y_kept, count, &mut m_phi);
        a.mul_block(&phi_now, count, &mut a_phi);
        worst = 0.0;
        let mu_top = mu[count - 1].abs();
        for (c, &mu_c) in mu.iter().enumerate().take(count) {
            let (mut r2, mut m2, mut x2) = (0.0, 0.0, 0.0);
            for i in 0..n {
                let k = i * count + c;
                r2 += (a_phi[k] - mu_c * m_phi[k]).powi(2);
                m2 += m_phi[k] * m_phi[k];
                x2 += phi_now[k] * phi_now[k];
            }
            let scale = mu_top * m2.sqrt();
            // rounding: of Aφ, and of the inverse operator's Ritz pairs
            // (accurate to ε relative to the largest ν = 1/μ₀)
            let floor = 64.0 * f64::EPSILON * (a_norm * x2.sqrt() / scale).max(mu_c / mu[0].abs());
            worst = worst.max(r2.sqrt() / scale / floor.max(tolerance));
        }
        if worst <= 1.0 {
            let values = mu.iter().take(count).map(|v| v - sigma).collect();
            let vectors = Mat::from_fn(n, count, |i, j| phi_now[i * count + j]);
            return Ok((values, vectors));
        }
        next_block(&z, &y, &mu, p, &mut q);
    }
    Err(BandEigenError::NotConverged {
        iterations: max_iterations,
        residual: worst,
    })
}

/// All eigenpairs of a dense definite pencil A q = ν B q (A symmetric, B
/// symmetric positive definite), by B = LLᵀ and the symmetric eigenproblem of
/// L⁻¹AL⁻ᵀ: ν ascending, q B-orthonormal. The Rayleigh–Ritz step here and the
/// dense modes of every DOF ([`super::modes::generalized_symmetric_eigen`])
/// both use it.
pub fn definite_pencil_eigen(a: &Mat<f64>, b: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), String> {
    let p = a.nrows();
    let llt = b
        .llt(Side::Lower)
        .map_err(|e| format!("B is not positive definite ({e:?})"))?;
    let l = llt.L().to_owned();
    // C = L⁻¹ A L⁻ᵀ
    let lower_solve = |rhs: &Mat<f64>| -> Mat<f64> {
        let mut x = rhs.clone();
        for c in 0..x.ncols() {
            for i in 0..p {
                let mut s = x[(i, c)];
                for k in 0..i {
                    s -= l[(i, k)] * x[(k, c)];
                }
                x[(i, c)] = s / l[(i, i)];
            }
        }
        x
    };
    let t = lower_solve(a);
    let c = lower_solve(&t.transpose().to_owned());
    let c = Mat::from_fn(p, p, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| format!("{e:?}"))?;
    // q = L⁻ᵀ u
    let mut mu = Vec::with_capacity(p);
    let mut q = Mat::<f64>::zeros(p, p);
    for (out, src) in (0..p).enumerate() {
        mu.push(evd.S()[src]);
        let mut v: Vec<f64> = (0..p).map(|i| evd.U()[(i, src)]).collect();
        for i in (0..p).rev() {
            let mut s = v[i];
            for k in i + 1..p {
                s -= l[(k, i)] * v[k];
            }
            v[i] = s / l[(i, i)];
        }
        for i in 0..p {
            q[(i, out)] = v[i];
        }
    }
    Ok((mu, q))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed-free string of n masses: K tridiagonal (2, −1), M = I; its
    /// eigenvalues are 4 sin²((2j−1)π/(2(2n+1))) in closed form.
    #[test]
    fn lowest_eigenpairs_of_a_spring_chain_match_the_closed_form() {
        let n = 120;
        let k = Mat::from_fn(n, n, |i, j| {
            if i == j {
                if i == n - 1 { 1.0 } else { 2.0 }
            } else if i.abs_diff(j) == 1 {
                -1.0
            } else {
                0.0
            }
        });
        let m = Mat::<f64>::identity(n, n);
        let (kb, mb) = (
            SymmetricBand::from_dense(&k, 1),
            SymmetricBand::from_dense(&m, 0),
        );
        let (values, vectors) = lowest_eigenpairs(&kb, &mb, 5, 1e-6, 1e-12).unwrap();
        for (j, v) in values.iter().enumerate() {
            let exact = 4.0
                * (((2 * j + 1) as f64) * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64))
                    .sin()
                    .powi(2);
            assert!(
                (v - exact).abs() < 1e-12 * exact.max(1e-3),
                "{j}: {v} vs {exact}"
            );
            let norm: f64 = (0..n).map(|i| vectors[(i, j)].powi(2)).sum();
            assert!((norm - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn band_cholesky_solves_a_block_like_the_dense_matrix() {
        let n = 30;
        let b = 3;
        let a = Mat::from_fn(n, n, |i, j| {
            let d = i.abs_diff(j);
            if d == 0 {
                10.0 + i as f64
            } else if d <= b {
                1.0 / (1.0 + d as f64 + (i + j) as f64 * 0.1)
            } else {
                0.0
            }
        });
        let band = SymmetricBand::from_dense(&a, b);
        let chol = band.cholesky().unwrap();
        // a block of three right-hand sides stored by rows
        let p = 3;
        let rhs: Vec<f64> = (0..n * p)
            .map(|k| ((k / p) as f64 * 0.7 + (k % p) as f64).sin())
            .collect();
        let mut x = rhs.clone();
        chol.solve_block_in_place(&mut x, p);
        let mut ax = vec![0.0; n * p];
        band.mul_block(&x, p, &mut ax);
        for k in 0..n * p {
            let (i, c) = (k / p, k % p);
            let dense: f64 = (0..n).map(|j| a[(i, j)] * x[j * p + c]).sum();
            assert!((ax[k] - rhs[k]).abs() < 1e-13 && (dense - rhs[k]).abs() < 1e-13);
        }
    }
}
