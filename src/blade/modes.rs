//! Rotating blade modes in vacuum (docs/model.md §3.2): the blade residual
//! (structure + inertia, the same code the coupled model uses) linearized
//! about the undeformed blade at the reference collective, K = ∂F/∂q and
//! M = ∂F/∂q̈ (assembled from element matrices, in band storage), and the
//! lowest pairs of the generalized symmetric eigenproblem K φ = ω² M φ. The
//! gyroscopic (Coriolis) matrix is left out, as usual for vacuum modes. Modes
//! are mass-normalised (φᵀMφ = 1) with their largest component positive, and
//! labelled flap / lag / torsion / mixed by the share of modal kinetic energy
//! in each kind of DOF. Φ_i of Eq. 17 is the restriction of `shape` to
//! element i's DOFs.

use super::BladeError;
use super::band::{BandEigenError, SymmetricBand, definite_pencil_eigen, lowest_eigenpairs};
use super::discretization::{Blade, DofKind};
use super::jet::{Jet, jmat_const, jmat_mul, rot_z};
use super::residual::{
    BladeState, ResidualWorkspace, Vacuum, blade_residual, undeformed_element_matrices,
};
use super::section::FrameMotion;
use super::shape::ELEMENT_DOFS;
use crate::config::Configuration;
use faer::Mat;

/// Relative residual ‖Kφ − ω²Mφ‖ / ‖(K + σM)φ‖ every kept mode is converged to.
pub const MODE_TOLERANCE: f64 = 1e-10;
use serde::Serialize;

/// A mode is labelled by one kind of DOF when that kind holds at least this
/// share of its kinetic energy.
pub const KIND_THRESHOLD: f64 = 0.7;

/// What a mode mostly is, from its participation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    Flap,
    Lag,
    Torsion,
    Mixed,
}

impl ModeKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ModeKind::Flap => "flap",
            ModeKind::Lag => "lag",
            ModeKind::Torsion => "torsion",
            ModeKind::Mixed => "mixed",
        }
    }
}

/// One mass-normalised rotating mode.
#[derive(Debug, Clone)]
pub struct BladeMode {
    pub frequency_rad_s: f64,
    /// ω / Ω at the rotor speed of the analysis.
    pub frequency_per_rev: f64,
    pub kind: ModeKind,
    /// Fractions of modal kinetic energy in flap, lag and torsion DOFs (sum 1).
    pub participation_flap: f64,
    pub participation_lag: f64,
    pub participation_torsion: f64,
    /// Mode shape over ALL global DOFs of the blade (constrained ones zero).
    pub shape: Vec<f64>,
}

/// The lowest modes at one rotor speed, sorted by frequency.
#[derive(Debug, Clone)]
pub struct BladeModes {
    pub rotor_speed_rad_s: f64,
    pub modes: Vec<BladeMode>,
}

#[derive(Debug, Clone, Copy)]
pub struct ModeOptions {
    /// Number of modes kept (N_m).
    pub modes: usize,
    /// Rotor speed as a fraction of the configuration's nominal Ω.
    pub rotor_speed_fraction: f64,
}

impl Default for ModeOptions {
    fn default() -> Self {
        ModeOptions {
            modes: 6,
            rotor_speed_fraction: 1.0,
        }
    }
}

/// Rotating natural modes of the configuration's blade.
pub fn rotating_modes(
    config: &Configuration,
    options: &ModeOptions,
) -> Result<BladeModes, BladeError> {
    let blade = Blade::from_config(config);
    let omega = config.rotor.omega_rad_s * options.rotor_speed_fraction;
    let theta = config.rotor.reference_collective_deg.to_radians();
    blade_modes(&blade, omega, theta, options.modes)
}

/// The blade frame of a hub at rest spinning at Ω: azimuth Ωτ, then precone.
pub fn spinning_frame(omega: f64, precone: f64) -> FrameMotion {
    let (s, c) = precone.sin_cos();
    let precone_m = jmat_const([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]);
    FrameMotion {
        origin: [Jet::ZERO; 3],
        rotation: jmat_mul(&rot_z(Jet::new(0.0, omega, 0.0)), &precone_m),
        gravity: [0.0; 3],
    }
}

/// Half-bandwidth of the blade's matrices in the free-DOF order: the widest
/// span of one element's free DOFs (two DOFs are coupled only through an
/// element they share).
pub fn half_bandwidth(blade: &Blade) -> usize {
    let mut index = vec![usize::MAX; blade.dof_count()];
    for (i, &d) in blade.free.iter().enumerate() {
        index[d] = i;
    }
    (0..blade.elements.len())
        .map(|e| {
            let free: Vec<usize> = blade
                .element_dofs(e)
                .iter()
                .map(|&d| index[d])
                .filter(|&i| i != usize::MAX)
                .collect();
            let (lo, hi) = (free.iter().min(), free.iter().max());
            match (lo, hi) {
                (Some(lo), Some(hi)) => hi - lo,
                _ => 0,
            }
        })
        .max()
        .unwrap_or(0)
}

/// Linearized stiffness and mass matrices over the free DOFs at q = 0 (dense
/// copies of [`banded_matrices`]).
pub fn linearized_matrices(blade: &Blade, omega: f64, theta_control: f64) -> (Mat<f64>, Mat<f64>) {
    let (k, m) = banded_matrices(blade, omega, theta_control);
    (k.to_dense(), m.to_dense())
}

/// Linearized stiffness and mass matrices over the free DOFs at q = 0, in
/// band storage ([`half_bandwidth`] b): the element matrices of
/// [`undeformed_element_matrices`] (their symmetric parts: the conservative
/// system) assembled, plus the root springs.
pub fn banded_matrices(
    blade: &Blade,
    omega: f64,
    theta_control: f64,
) -> (SymmetricBand, SymmetricBand) {
    let nf = blade.free.len();
    let b = half_bandwidth(blade);
    let frame = spinning_frame(omega, blade.precone);
    let mut free_of = vec![None; blade.dof_count()];
    for (i, &d) in blade.free.iter().enumerate() {
        free_of[d] = Some(i);
    }
    let mut k = SymmetricBand::zeros(nf, b);
    let mut m = SymmetricBand::zeros(nf, b);
    let elements = undeformed_element_matrices(blade, theta_control, &frame);
    for (e, (ke, me)) in elements.iter().enumerate() {
        let dofs = blade.element_dofs(e);
        for i in 0..ELEMENT_DOFS {
            let Some(fi) = free_of[dofs[i]] else {
                continue;
            };
            for j in 0..ELEMENT_DOFS {
                let Some(fj) = free_of[dofs[j]] else {
                    continue;
                };
                // each unordered pair once (the band stores the lower half)
                if fj <= fi {
                    k.add(fi, fj, 0.5 * (ke[i][j] + ke[j][i]));
                    m.add(fi, fj, 0.5 * (me[i][j] + me[j][i]));
                }
            }
        }
    }
    // root springs (the blade's DOFs 1, 3 and 4: v′, w′ and φ at the root)
    let r = &blade.root;
    for (d, spring) in [
        (1, r.lag_spring),
        (3, r.flap_spring),
        (4, r.pitch_link.unwrap_or(0.0)),
    ] {
        if let Some(i) = free_of[d] {
            k.add(i, i, spring);
        }
    }
    (k, m)
}

/// The same matrices with one residual pair per free DOF and no band
/// assumption: the reference the assembled element matrices are tested against.
pub fn linearized_matrices_by_columns(
    blade: &Blade,
    omega: f64,
    theta_control: f64,
) -> (Mat<f64>, Mat<f64>) {
    let n = blade.dof_count();
    let free = &blade.free;
    let nf = free.len();
    let frame = spinning_frame(omega, blade.precone);
    let mut ws = ResidualWorkspace::new(blade);
    let zero = vec![0.0; n];
    let mut q = vec![0.0; n];
    let mut r_plus = vec![0.0; n];
    let mut r_minus = vec![0.0; n];
    let theta = Jet::constant(theta_control);
    let mut k = Mat::<f64>::zeros(nf, nf);
    let mut m = Mat::<f64>::zeros(nf, nf);
    let eval = |q: &[f64], qdd: &[f64], out: &mut Vec<f64>, ws: &mut ResidualWorkspace| {
        out.iter_mut().for_each(|x| *x = 0.0);
        blade_residual(
            blade,
            BladeState { q, qd: &zero, qdd },
            theta,
            &frame,
            &mut Vacuum,
            ws,
            out,
        );
    };
    // Steps: 1e-6 of the DOF's natural scale (m for displacements, rad for slopes and twist).
    let step = 1e-6;
    let mut at_rest = vec![0.0; n];
    eval(&zero, &zero, &mut at_rest, &mut ws);
    let mut qdd = vec![0.0; n];
    for j in 0..nf {
        q[free[j]] = step;
        eval(&q, &zero, &mut r_plus, &mut ws);
        q[free[j]] = -step;
        eval(&q, &zero, &mut r_minus, &mut ws);
        q[free[j]] = 0.0;
        for i in 0..nf {
            k[(i, j)] = (r_plus[free[i]] - r_minus[free[i]]) / (2.0 * step);
        }
        // the residual is linear in q̈: one-sided is exact
        qdd[free[j]] = 1.0;
        eval(&zero, &qdd, &mut r_plus, &mut ws);
        qdd[free[j]] = 0.0;
        for i in 0..nf {
            m[(i, j)] = r_plus[free[i]] - at_rest[free[i]];
        }
    }
    // symmetric parts (the conservative system; rounding makes them differ at 1e-10)
    let ks = Mat::from_fn(nf, nf, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]));
    let ms = Mat::from_fn(nf, nf, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    (ks, ms)
}

/// Modes of a discretized blade at rotor speed `omega` and control pitch `theta`.
pub fn blade_modes(
    blade: &Blade,
    omega: f64,
    theta: f64,
    count: usize,
) -> Result<BladeModes, BladeError> {
    let nf = blade.free.len();
    if count > nf {
        return Err(BladeError::TooManyModes {
            requested: count,
            available: nf,
        });
    }
    let (kb, mb) = banded_matrices(blade, omega, theta);
    let bw = half_bandwidth(blade);
    let trace = |a: &SymmetricBand| (0..nf).map(|i| a.get(i, i)).sum::<f64>();
    let stiffness_scale = (trace(&kb) / trace(&mb)).abs();
    let sigma = 1e-8 * stiffness_scale + 1e-12;
    let (values, vectors) = match lowest_eigenpairs(&kb, &mb, count, sigma, MODE_TOLERANCE) {
        Ok(pairs) => pairs,
        Err(BandEigenError::NotPositiveDefinite { sigma }) => {
            return Err(BladeError::Eigen(format!(
                "K + σM is not positive definite (σ = {sigma:.3e}): the blade has an unstable or unconstrained mode"
            )));
        }
        // many kept modes over a very wide spectrum (e.g. a beam with a lag
        // stiffness 10⁴ times its flap stiffness and 24 modes kept): the
        // subspace iteration stalls above its rounding floor, and the dense
        // eigen-solution of every DOF answers instead
        Err(_) => generalized_symmetric_eigen(&kb.to_dense(), &mb.to_dense())?,
    };
    let n = blade.dof_count();
    let mut modes = Vec::with_capacity(count);
    for j in 0..count {
        let lambda = values[j];
        // a rigid-body mode (hinged blade at rest) has ω² = 0 up to rounding
        let rounding = 1e-9 * stiffness_scale;
        if !lambda.is_finite() || lambda < -rounding {
            return Err(BladeError::Eigen(format!(
                "mode {} has ω² = {lambda:.4e} ≤ 0 (blade unstable or unconstrained)",
                j + 1
            )));
        }
        let mut phi: Vec<f64> = (0..nf).map(|i| vectors[(i, j)]).collect();
        let imax = (0..nf)
            .max_by(|&a, &b| phi[a].abs().total_cmp(&phi[b].abs()))
            .unwrap_or(0);
        if phi[imax] < 0.0 {
            phi.iter_mut().for_each(|x| *x = -*x);
        }
        // kinetic-energy shares by DOF kind: φ_kᵀ M_kk φ_k, normalised
        let mut share = [0.0; 3];
        for (a, &da) in blade.free.iter().enumerate() {
            for (b, &db) in blade
                .free
                .iter()
                .enumerate()
                .take((a + bw + 1).min(nf))
                .skip(a.saturating_sub(bw))
            {
                let ka = blade.dof_kind(da);
                if ka == blade.dof_kind(db) {
                    let idx = match ka {
                        DofKind::Flap => 0,
                        DofKind::Lag => 1,
                        DofKind::Torsion => 2,
                    };
                    share[idx] += phi[a] * mb.get(a, b) * phi[b];
                }
            }
        }
        let total: f64 = share.iter().map(|s| s.max(0.0)).sum();
        let share = share.map(|s| s.max(0.0) / total);
        let kind = if share[0] >= KIND_THRESHOLD {
            ModeKind::Flap
        } else if share[1] >= KIND_THRESHOLD {
            ModeKind::Lag
        } else if share[2] >= KIND_THRESHOLD {
            ModeKind::Torsion
        } else {
            ModeKind::Mixed
        };
        let mut shape = vec![0.0; n];
        for (a, &da) in blade.free.iter().enumerate() {
            shape[da] = phi[a];
        }
        let w = lambda.max(0.0).sqrt();
        modes.push(BladeMode {
            frequency_rad_s: w,
            frequency_per_rev: if omega > 0.0 {
                w / omega
            } else {
                f64::INFINITY
            },
            kind,
            participation_flap: share[0],
            participation_lag: share[1],
            participation_torsion: share[2],
            shape,
        });
    }
    Ok(BladeModes {
        rotor_speed_rad_s: omega,
        modes,
    })
}

/// Solves K φ = λ M φ for symmetric K and symmetric positive definite M by
/// shift-and-invert: with A = K + σM = LLᵀ (σ > 0 chosen below), the largest
/// eigenvalues μ of L⁻¹ M L⁻ᵀ give λ = 1/μ − σ. The lowest modes, the ones we
/// keep, are then computed to relative accuracy even when the highest
/// element modes are 10¹² times stiffer. Eigenvalues ascending; eigenvectors
/// M-orthonormal. Fails if some λ < −σ (an unstable blade).
pub fn generalized_symmetric_eigen(
    k: &Mat<f64>,
    m: &Mat<f64>,
) -> Result<(Vec<f64>, Mat<f64>), BladeError> {
    let n = k.nrows();
    let trace = |a: &Mat<f64>| (0..n).map(|i| a[(i, i)]).sum::<f64>();
    let sigma = 1e-8 * (trace(k) / trace(m)).abs() + 1e-12;
    let shifted = Mat::from_fn(n, n, |i, j| k[(i, j)] + sigma * m[(i, j)]);
    // M q = μ (K + σM) q: μ = 1/(λ + σ) ascending, q (K + σM)-orthonormal
    let (mu, q) = definite_pencil_eigen(m, &shifted).map_err(|e| {
        BladeError::Eigen(format!(
            "K + σM is not positive definite (σ = {sigma:.3e}): the blade has an unstable or unconstrained mode ({e})"
        ))
    })?;
    // λ = 1/μ − σ descending: reverse, then M-normalise
    let mut values = Vec::with_capacity(n);
    let mut phi = Mat::<f64>::zeros(n, n);
    for (out, src) in (0..n).rev().enumerate() {
        values.push(1.0 / mu[src] - sigma);
        let mut norm = 0.0;
        for a in 0..n {
            for b in 0..n {
                norm += q[(a, src)] * m[(a, b)] * q[(b, src)];
            }
        }
        let scale = 1.0 / norm.sqrt();
        for i in 0..n {
            phi[(i, out)] = q[(i, src)] * scale;
        }
    }
    Ok((values, phi))
}

/// Modal assurance criterion |aᵀb|² / (aᵀa · bᵀb) of two mode shapes.
pub fn modal_assurance(a: &[f64], b: &[f64]) -> f64 {
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let ab = dot(a, b);
    ab * ab / (dot(a, a) * dot(b, b))
}

/// Follows modes from one analysis to the next (a rotor-speed or design step):
/// `branch[i]` is the index in `previous` of the mode that `current[i]`
/// continues, chosen by the largest modal assurance criterion with a greedy
/// one-to-one assignment (not by frequency order, so crossings and veerings
/// keep their identity); `None` when nothing correlates (MAC < 0.3).
pub fn track_modes(previous: &[BladeMode], current: &[BladeMode]) -> Vec<Option<usize>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, c) in current.iter().enumerate() {
        for (j, p) in previous.iter().enumerate() {
            pairs.push((modal_assurance(&c.shape, &p.shape), i, j));
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut branch = vec![None; current.len()];
    let mut taken = vec![false; previous.len()];
    for (mac, i, j) in pairs {
        if mac >= 0.3 && branch[i].is_none() && !taken[j] {
            branch[i] = Some(j);
            taken[j] = true;
        }
    }
    branch
}
