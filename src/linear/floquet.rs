//! Floquet analysis of the linear periodic system about the trim (docs/model.md §5.4):
//! the characteristic multipliers and exponents of ẋ = A(ψ) x, ψ = Ωt, without the
//! azimuth average of Eq. 13.
//!
//! **The periodic system.** A [`PeriodicSystem`] is A(ψ) sampled at M equally spaced
//! azimuths ψ_i = iT/M of one period T, with a signed permutation S such that
//! A(ψ + T) = S A(ψ) Sᵀ. Two kinds are built here from the rotating-frame matrices of
//! [`linearize_rotating`] at N_ψ = M·N_b azimuths:
//! - [`PeriodicSystem::multiblade`]: A_nr(ψ_i) = 𝒯⁻¹A𝒯 − 𝒯⁻¹𝒯̇ at each azimuth
//!   of the first blade passage, T = 2π/N_b. Identical blades make A_nr periodic in T,
//!   except that one blade passage maps the differential collective q_d to −q_d (its
//!   basis (−1)^(k−1) does not turn with ψ): S = D, −1 on the q_d positions and rates.
//!   For N_b = 2 the components are q_0 = (η_1 + η_2)/2 and q_d = (η_1 − η_2)/2, a
//!   constant change of the rotating-frame blade coordinates (𝒯̇ = 0): the system is
//!   the rotating-frame one, T = π with S = D, and S² = I makes it the one-revolution
//!   system of a two-bladed rotor (m = 2, the extended period 2π);
//! - [`PeriodicSystem::rotating`]: A(ψ_i) itself, T = 2π/N_b, S the blade relabelling
//!   (blade k's states at ψ + T are blade k+1's at ψ); with the identity shift and
//!   T = 2π this is the one-revolution system of a two-bladed rotor.
//!
//! The configuration's feedback δu = K δx is closed at every azimuth, A + BK (K reads
//! only fuselage states, which the transform leaves alone), as in the averaged model.
//!
//! **Between the samples** A(ψ) is the trigonometric interpolant of the m·M samples of
//! the extended period mT (S^m = I; the samples of the later passages are S^k A_i S^kᵀ):
//! exact for any A(ψ) whose harmonics the samples resolve, spectrally accurate for a
//! smooth one. In the multiblade kind the constant part dominates and an isotropic
//! rotor in axial flight is exactly constant, so the interpolant is exact there.
//!
//! **Monodromy.** Φ(T) by K steps of the sixth-order Magnus integrator (three Gauss
//! points, three commutators; exact for a constant A), each step's exponential by
//! scaling and squaring with a Padé approximant (Higham 2005) of the balanced
//! matrix. K is at least M, ⌈f·T/[`MAGNUS_PHASE_PER_STEP`]⌉ (f a bound of the modes'
//! |λ|) and enough nodes for the frequency rule below. The monodromy is M = Sᵀ Φ(T):
//! its eigenvalues μ are the characteristic multipliers of one period, and
//! M^m = Φ(mT).
//!
//! **Exponents and the frequency rule.** A Floquet mode is x(t) = e^{λt} p(t) with
//! e^{λT} = μ and p(t + T) = S p(t): p is periodic over the extended period mT, and λ
//! is fixed only up to multiples of ω_T/m, ω_T = 2π/T (N_b·Ω in the multiblade kind;
//! m = 2 for even N_b there, where a differential-collective mode has μ = −e^{λT}).
//! The branch is the one whose p has its **dominant harmonic** at 0: p is sampled at
//! the m·K step nodes of the extended period (p(t + kT) = S^k p(t)), its harmonics c_h
//! (a discrete Fourier transform) are weighted state by state with the magnitude of
//! the left eigenvector (Σ_r |w_r|·|c_{h,r}|, invariant to the scaling of the states,
//! as the participation factors), and λ = ln μ / T + i·h*·ω_T/m for the harmonic h* of
//! largest weight (ties: the smaller |Im λ|). Conjugate multipliers get conjugate
//! exponents. A real multiplier has a real eigenvector, whose harmonics are symmetric
//! about the real exponent: it is that one when it dominates, else the mode's frequency
//! is locked to a harmonic of the period and the exponent is reported with Im λ > 0.
//!
//! Labels: [`carry_averaged_labels`] names each exponent after the averaged pole it
//! continues, by the left–right eigenvector correlation of §5.3 in the common
//! multiblade basis (the averaged model is the zeroth harmonic of the same system).
use std::f64::consts::TAU;

use faer::linalg::solvers::Solve;
use faer::{Mat, c64};

use super::LinearError;
use super::layout::{Frame, StateLayout};
use super::linearize::{
    LinearizationMethod, LinearizeError, LinearizeOptions, RotatingFrameLinearization,
    feedback_matrix, linearize_rotating,
};
use super::multiblade::multiblade_transform;
use super::pole_tracking::{CarriedLabel, LABEL_CORRELATION_THRESHOLD, assign, unique_labels};
use super::poles::{EigenAnalysis, Poles};
use crate::model::Helicopter;
use crate::trim::TrimSolution;

/// Errors of the Floquet analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FloquetError {
    #[error(transparent)]
    Linearize(#[from] LinearizeError),
    #[error(transparent)]
    Linear(#[from] LinearError),
    /// The samples do not make a periodic system.
    #[error("periodic system: {0}")]
    Samples(String),
}

/// Which stability model the poles come from (`[analysis] stability`): the averaged
/// constant-coefficient model (Eq. 13-14), the Floquet exponents of the periodic one,
/// or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stability {
    #[default]
    Averaged,
    Floquet,
    Both,
}

impl Stability {
    /// The name used in specs, flags and the `stability` column.
    pub fn as_str(self) -> &'static str {
        match self {
            Stability::Averaged => "averaged",
            Stability::Floquet => "floquet",
            Stability::Both => "both",
        }
    }

    /// Whether the averaged model's poles are reported.
    pub fn averaged(self) -> bool {
        matches!(self, Stability::Averaged | Stability::Both)
    }

    /// Whether the Floquet exponents are computed and reported.
    pub fn floquet(self) -> bool {
        matches!(self, Stability::Floquet | Stability::Both)
    }
}

/// Numerical settings of the Floquet analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloquetOptions {
    /// Azimuth samples M of A(ψ) per period (1/N_b rev): the linearization runs at
    /// N_ψ = M·N_b azimuths and differences M of them.
    pub samples: usize,
    /// Magnus steps K per period (also the nodes of the mode shapes' harmonics; the
    /// monodromy takes at least ⌈[`MIN_HARMONIC_NODES`]/m⌉).
    pub steps: usize,
    /// How the rotating-frame Jacobians are formed (as the averaged model's).
    pub method: LinearizationMethod,
}

/// Samples per period by default: the BO-105 and UH-60 exponents are converged to
/// within 1e-3 rad/s there (docs/model.md §5.4).
pub const DEFAULT_FLOQUET_SAMPLES: usize = 5;

/// Magnus steps per sample: the interpolant varies little within a sample interval
/// (K = M and K = 2M give exponents within 1e-4 rad/s of each other on the shipped
/// models), so one step per sample.
pub const MAGNUS_STEPS_PER_SAMPLE: usize = 1;

/// The largest f·h of a Magnus step, f the frequency bound of the system and h the
/// step: the sixth-order steps then keep the characteristic multipliers of the shipped
/// models within 2.4e-7 of the converged integration of the same interpolant up to
/// 160 kt (docs/model.md §5.4; 7 steps, f·h ≈ 2, gave 6e-6 on the UH-60 at 140 kt).
pub const MAGNUS_PHASE_PER_STEP: f64 = 1.2;

/// Fewest nodes of the extended period mT (S^m = I) at which the periodic mode shapes
/// are sampled for their dominant harmonic (harmonics |h| ≤ 3 of ω_T/m; more when the
/// frequencies need them, [`PeriodicSystem::monodromy`]).
pub const MIN_HARMONIC_NODES: usize = 8;

impl FloquetOptions {
    /// M samples per period with [`MAGNUS_STEPS_PER_SAMPLE`] steps each.
    pub fn with_samples(samples: usize) -> Self {
        FloquetOptions {
            samples,
            steps: MAGNUS_STEPS_PER_SAMPLE * samples,
            method: LinearizationMethod::default(),
        }
    }
}

impl Default for FloquetOptions {
    fn default() -> Self {
        Self::with_samples(DEFAULT_FLOQUET_SAMPLES)
    }
}

/// A signed permutation S: (S x)_r = sign_r · x_{index_r}, so that
/// (S A Sᵀ)[r, c] = sign_r sign_c A[index_r, index_c].
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodShift {
    pub index: Vec<usize>,
    pub sign: Vec<f64>,
}

impl PeriodShift {
    /// S = I.
    pub fn identity(n: usize) -> Self {
        PeriodShift {
            index: (0..n).collect(),
            sign: vec![1.0; n],
        }
    }

    /// The multiblade shift D: −1 on the differential collective's positions and rates
    /// (even N_b) and on a teetering rotor's teeter angle and rate (blade 1's teeter
    /// is the next blade's with the sign turned), +1 elsewhere.
    pub fn differential(layout: &StateLayout) -> Self {
        let mut s = Self::identity(layout.n_states());
        s.flip_teeter(layout);
        if layout.has_differential() {
            let d = layout.n_blades() - 1;
            for j in 0..layout.n_modes() {
                s.sign[layout.multiblade_position(j, d)] = -1.0;
                s.sign[layout.multiblade_rate(j, d)] = -1.0;
            }
        }
        s
    }

    /// −1 on a teetering rotor's teeter angle and rate.
    fn flip_teeter(&mut self, layout: &StateLayout) {
        if layout.has_teeter() {
            self.sign[StateLayout::TEETER] = -1.0;
            self.sign[StateLayout::TEETER + 1] = -1.0;
        }
    }

    /// The rotating-frame shift: blade k's states at ψ + 2π/N_b are blade k+1's at ψ
    /// (a teetering rotor's teeter with its sign turned).
    pub fn blade_relabelling(layout: &StateLayout) -> Self {
        let (nb, nm) = (layout.n_blades(), layout.n_modes());
        let mut s = Self::identity(layout.n_states());
        s.flip_teeter(layout);
        for k in 0..nb {
            for j in 0..nm {
                s.index[layout.blade_position(k, j)] = layout.blade_position((k + 1) % nb, j);
                s.index[layout.blade_rate(k, j)] = layout.blade_rate((k + 1) % nb, j);
            }
        }
        s
    }

    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// S A Sᵀ.
    pub fn conjugate(&self, a: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(a.nrows(), a.ncols(), |r, c| {
            self.sign[r] * self.sign[c] * a[(self.index[r], self.index[c])]
        })
    }

    /// S X: row r of the result is sign_r times row index_r of X.
    pub fn apply(&self, x: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(x.nrows(), x.ncols(), |r, c| {
            self.sign[r] * x[(self.index[r], c)]
        })
    }

    /// Sᵀ Φ: row index_r of the result is sign_r times row r of Φ.
    pub fn transpose_times(&self, phi: &Mat<f64>) -> Mat<f64> {
        let mut out = Mat::zeros(phi.nrows(), phi.ncols());
        for c in 0..phi.ncols() {
            for r in 0..phi.nrows() {
                out[(self.index[r], c)] = self.sign[r] * phi[(r, c)];
            }
        }
        out
    }

    /// The smallest m ≥ 1 with S^m = I.
    pub fn order(&self) -> usize {
        let n = self.len();
        // S^m: (S^m x)_r = Π sign along r, σ(r), …  ·  x_{σ^m(r)}
        let mut index: Vec<usize> = (0..n).collect();
        let mut sign = vec![1.0; n];
        for m in 1..=2 * n.max(1) {
            for r in 0..n {
                sign[r] *= self.sign[index[r]];
                index[r] = self.index[index[r]];
            }
            if (0..n).all(|r| index[r] == r && sign[r] == 1.0) {
                return m;
            }
        }
        unreachable!("a signed permutation of n elements has order at most 2n")
    }

    fn check(&self, n: usize) -> Result<(), FloquetError> {
        let mut seen = vec![false; n];
        if self.len() != n || self.sign.len() != n {
            return Err(FloquetError::Samples(format!(
                "the period shift has {} entries for {n} states",
                self.len()
            )));
        }
        for (&i, &s) in self.index.iter().zip(&self.sign) {
            if i >= n || seen[i] || (s != 1.0 && s != -1.0) {
                return Err(FloquetError::Samples(
                    "the period shift is not a signed permutation".into(),
                ));
            }
            seen[i] = true;
        }
        Ok(())
    }
}

/// A linear periodic system ẋ = A(ψ) x, ψ = Ωt, given by samples over one period
/// (module documentation).
#[derive(Debug, Clone)]
pub struct PeriodicSystem {
    /// Rotor speed Ω, rad/s.
    pub omega: f64,
    /// The period T in azimuth, rad.
    pub period: f64,
    /// A(iT/M), i = 0…M−1, 1/s.
    pub samples: Vec<Mat<f64>>,
    /// A(ψ + T) = S A(ψ) Sᵀ.
    pub shift: PeriodShift,
    /// The m·M samples of the extended period mT (S^m = I).
    extended: Vec<Mat<f64>>,
    /// Powers of two d_r, equal along the shift's cycles, that balance the mean sample:
    /// the step exponentials are taken of D⁻¹ Ω₄ D (the same matrix function, a
    /// smaller norm: fewer squarings).
    balance: Vec<f64>,
    /// An upper bound of the modes' |λ|, rad/s, when known (it sets the Magnus steps
    /// and the nodes of the harmonic rule; else the eigenvalues of the mean sample do).
    frequency_bound: Option<f64>,
}

impl PeriodicSystem {
    /// The system of `samples` (equally spaced from ψ = 0 over `period` rad) with
    /// period shift `shift`, rotor speed `omega` rad/s.
    pub fn new(
        omega: f64,
        period: f64,
        samples: Vec<Mat<f64>>,
        shift: PeriodShift,
    ) -> Result<Self, FloquetError> {
        if !(omega.is_finite() && omega > 0.0) {
            return Err(LinearError::InvalidRotorSpeed(omega).into());
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(FloquetError::Samples(format!(
                "the period must be positive, got {period} rad"
            )));
        }
        let Some(first) = samples.first() else {
            return Err(LinearError::NoAzimuths.into());
        };
        let n = first.nrows();
        for a in &samples {
            if a.nrows() != n || a.ncols() != n {
                return Err(LinearError::DimensionMismatch {
                    what: "periodic-system samples",
                    expected: format!("{n}×{n}"),
                    found: format!("{}×{}", a.nrows(), a.ncols()),
                }
                .into());
            }
            if !(0..n).all(|j| a.col_as_slice(j).iter().all(|x| x.is_finite())) {
                return Err(LinearError::NonFinite("periodic-system samples").into());
            }
        }
        shift.check(n)?;
        let m = shift.order();
        let mut extended = samples.clone();
        let mut last = samples.clone();
        for _ in 1..m {
            last = last.iter().map(|a| shift.conjugate(a)).collect();
            extended.extend(last.iter().cloned());
        }
        let balance = balancing(&samples, &shift);
        Ok(PeriodicSystem {
            omega,
            period,
            samples,
            shift,
            extended,
            balance,
            frequency_bound: None,
        })
    }

    /// The multiblade system (N_b ≥ 2; for N_b = 2 the rotating-frame one in the
    /// coordinates `0, d`) from a rotating-frame linearization at N_ψ = M·N_b azimuths:
    /// A_nr at the first M azimuths, feedback `feedback` (K, controls × states) closed.
    pub fn multiblade(
        rotating: &RotatingFrameLinearization,
        layout: &StateLayout,
        omega: f64,
        feedback: &Mat<f64>,
    ) -> Result<Self, FloquetError> {
        let nb = layout.n_blades();
        if nb < 2 {
            return Err(LinearError::TooFewBlades(nb).into());
        }
        let samples = first_passage(rotating, nb, feedback)?
            .into_iter()
            .map(|(i, closed)| {
                let (psi, b) = (rotating.azimuths[i], rotating.b[i].clone());
                Ok(multiblade_transform(&[closed], &[b], &[psi], omega, layout)?.a)
            })
            .collect::<Result<Vec<_>, LinearError>>()?;
        Self::new(
            omega,
            TAU / nb as f64,
            samples,
            PeriodShift::differential(layout),
        )
    }

    /// The rotating-frame system of one blade passage from a linearization at
    /// N_ψ = M·N_b azimuths: A + BK at the first M azimuths, the blade relabelling as
    /// the period shift.
    pub fn rotating(
        rotating: &RotatingFrameLinearization,
        layout: &StateLayout,
        omega: f64,
        feedback: &Mat<f64>,
    ) -> Result<Self, FloquetError> {
        let nb = layout.n_blades();
        let samples = first_passage(rotating, nb, feedback)?
            .into_iter()
            .map(|(_, closed)| closed)
            .collect();
        Self::new(
            omega,
            TAU / nb as f64,
            samples,
            PeriodShift::blade_relabelling(layout),
        )
    }

    /// The system with a known upper bound of its modes' |λ| (rad/s), which sets the
    /// Magnus steps and the nodes of the harmonic rule instead of the eigenvalues of the
    /// mean sample ([`Self::monodromy`]).
    pub fn with_frequency_bound(mut self, bound: f64) -> Self {
        self.frequency_bound = Some(bound);
        self
    }

    /// Number of states n.
    pub fn n_states(&self) -> usize {
        self.samples[0].nrows()
    }

    /// The period in time, T/Ω, s.
    pub fn period_s(&self) -> f64 {
        self.period / self.omega
    }

    /// A(ψ): the trigonometric interpolant of the extended samples.
    pub fn state_matrix(&self, psi: f64) -> Mat<f64> {
        let n = self.n_states();
        let weights = self.interpolation_weights(psi);
        let mut a = Mat::<f64>::zeros(n, n);
        for (w, s) in weights.iter().zip(&self.extended) {
            if *w == 0.0 {
                continue;
            }
            for j in 0..n {
                for (y, x) in a.col_as_slice_mut(j).iter_mut().zip(s.col_as_slice(j)) {
                    *y += w * x;
                }
            }
        }
        a
    }

    /// Cardinal weights of the L extended samples at ψ (the periodic sinc: L odd,
    /// sin(Lu/2)/(L sin(u/2)); L even, sin(Lu/2)/(L tan(u/2)); u = θ − θ_j).
    fn interpolation_weights(&self, psi: f64) -> Vec<f64> {
        let l = self.extended.len();
        let span = self.period * (l / self.samples.len()) as f64;
        let theta = TAU * (psi / span).rem_euclid(1.0);
        let mut w = vec![0.0; l];
        for (j, wj) in w.iter_mut().enumerate() {
            let u = theta - TAU * j as f64 / l as f64;
            let half = 0.5 * u;
            let s = half.sin();
            if s.abs() < 1e-14 {
                *wj = 1.0; // θ on sample j (u ∈ (−2π, 2π), so u = 0)
                continue;
            }
            let num = (l as f64 * half).sin();
            *wj = if l % 2 == 1 {
                num / (l as f64 * s)
            } else {
                num * half.cos() / (l as f64 * s)
            };
        }
        w
    }

    /// Φ over one period by `steps` Magnus steps (module documentation), or more: at
    /// least ⌈f·T/[`MAGNUS_PHASE_PER_STEP`]⌉, f the frequency bound, for the accuracy
    /// of the integration, and ⌈L/m⌉ for the harmonic rule, L =
    /// max([`MIN_HARMONIC_NODES`], 2h + 3), h = ⌈f / (ω_T/m)⌉. f is the bound of
    /// [`Self::with_frequency_bound`], else the largest |λ̄| of the mean of the
    /// extended samples (the averaged model of the same samples).
    pub fn monodromy(&self, steps: usize) -> Monodromy {
        let n = self.n_states();
        let m = self.extended.len() / self.samples.len();
        let f = self.spectral_bound();
        let base = TAU / (self.period_s() * m as f64);
        let harmonics = (f / base).ceil() as usize + 1;
        let nodes_needed = MIN_HARMONIC_NODES.max(2 * harmonics + 1);
        let accuracy = (f * self.period_s() / MAGNUS_PHASE_PER_STEP).ceil() as usize;
        let steps = steps.max(nodes_needed.div_ceil(m)).max(accuracy).max(1);
        let h_psi = self.period / steps as f64;
        let h = h_psi / self.omega;
        let mut phi = Mat::<f64>::identity(n, n);
        let mut nodes = Vec::with_capacity(steps + 1);
        nodes.push(phi.clone());
        for k in 0..steps {
            let psi0 = k as f64 * h_psi;
            let omega6 = self.magnus_exponent(psi0, h_psi, h);
            phi = &self.exponential(&omega6) * &phi;
            nodes.push(phi.clone());
        }
        let matrix = self.shift.transpose_times(&phi);
        Monodromy {
            matrix,
            nodes,
            harmonics,
        }
    }

    /// The sixth-order Magnus exponent Ω of one step from ψ0 (step h_ψ in azimuth, h in
    /// time) with the three Gauss–Legendre points (Blanes, Casas & Ros 2000; Blanes,
    /// Casas, Oteo & Ros 2009, Phys. Rep. 470, §5): A_i = A(ψ0 + c_i h_ψ),
    /// c = ½ ∓ √15/10, ½; α1 = h A_2, α2 = (√15 h/3)(A_3 − A_1),
    /// α3 = (10h/3)(A_3 − 2A_2 + A_1), C1 = [α1, α2], C2 = −[α1, 2α3 + C1]/60,
    /// Ω = α1 + α3/12 + [−20α1 − α3 + C1, α2 + C2]/240. Exact for a constant A.
    fn magnus_exponent(&self, psi0: f64, h_psi: f64, h: f64) -> Mat<f64> {
        let r = 15f64.sqrt() / 10.0;
        let a1 = self.state_matrix(psi0 + (0.5 - r) * h_psi);
        let a2 = self.state_matrix(psi0 + 0.5 * h_psi);
        let a3 = self.state_matrix(psi0 + (0.5 + r) * h_psi);
        let alpha1 = faer::Scale(h) * &a2;
        let alpha2 = faer::Scale(15f64.sqrt() * h / 3.0) * (&a3 - &a1);
        let alpha3 = faer::Scale(10.0 * h / 3.0) * (&a3 - faer::Scale(2.0) * &a2 + &a1);
        let bracket = |x: &Mat<f64>, y: &Mat<f64>| x * y - y * x;
        let c1 = bracket(&alpha1, &alpha2);
        let c2 = faer::Scale(-1.0 / 60.0) * bracket(&alpha1, &(faer::Scale(2.0) * &alpha3 + &c1));
        let left = faer::Scale(-20.0) * &alpha1 - &alpha3 + &c1;
        let right = &alpha2 + &c2;
        &alpha1
            + faer::Scale(1.0 / 12.0) * &alpha3
            + faer::Scale(1.0 / 240.0) * bracket(&left, &right)
    }

    /// f of [`Self::monodromy`]: the frequency bound, or the largest |λ̄| of the mean
    /// of the extended samples.
    fn spectral_bound(&self) -> f64 {
        if let Some(b) = self.frequency_bound {
            return b;
        }
        let n = self.n_states();
        let mut mean = Mat::<f64>::zeros(n, n);
        for s in &self.extended {
            mean += s;
        }
        let mean = mean * faer::Scale(1.0 / self.extended.len() as f64);
        mean.eigenvalues()
            .map(|v| v.iter().map(|l| l.norm()).fold(0.0, f64::max))
            .unwrap_or(0.0)
    }

    /// e^X = D e^{D⁻¹XD} D⁻¹ with the system's balancing D.
    fn exponential(&self, x: &Mat<f64>) -> Mat<f64> {
        let d = &self.balance;
        let scaled = Mat::from_fn(x.nrows(), x.ncols(), |r, c| x[(r, c)] * d[c] / d[r]);
        let e = expm(&scaled);
        Mat::from_fn(x.nrows(), x.ncols(), |r, c| e[(r, c)] * d[r] / d[c])
    }

    /// The characteristic exponents of the system (module documentation) with `steps`
    /// Magnus steps, their eigenvectors in the system's coordinates at ψ = 0 and
    /// participation labels (`layout`, `frame`: the coordinates of the samples).
    pub fn exponents(
        &self,
        steps: usize,
        layout: &StateLayout,
        frame: Frame,
    ) -> Result<FloquetExponents, FloquetError> {
        let monodromy = self.monodromy(steps);
        FloquetExponents::new(self, &monodromy, layout, frame)
    }
}

/// Diagonal balancing of the mean sample (Parlett & Reinsch 1969, as in LAPACK's
/// gebal: powers of two, so the scaling is exact), made constant along the cycles of
/// the shift's permutation so that it commutes with S.
fn balancing(samples: &[Mat<f64>], shift: &PeriodShift) -> Vec<f64> {
    let n = samples[0].nrows();
    let mut a = Mat::<f64>::zeros(n, n);
    for s in samples {
        a += s;
    }
    let mut d = vec![1.0f64; n];
    for _ in 0..50 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += (a[(j, i)] * d[i] / d[j]).abs();
                    r += (a[(i, j)] * d[j] / d[i]).abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    // one exponent per cycle of the permutation (their rounded mean)
    let mut out = d.clone();
    let mut done = vec![false; n];
    for start in 0..n {
        if done[start] {
            continue;
        }
        let mut cycle = vec![start];
        let mut i = shift.index[start];
        while i != start {
            cycle.push(i);
            i = shift.index[i];
        }
        let mean = cycle.iter().map(|&k| d[k].log2()).sum::<f64>() / cycle.len() as f64;
        for &k in &cycle {
            out[k] = 2f64.powi(mean.round() as i32);
            done[k] = true;
        }
    }
    out
}

/// (i, A(ψ_i) + B(ψ_i) K) at the M = N_ψ/N_b azimuths of the first blade passage.
fn first_passage(
    rotating: &RotatingFrameLinearization,
    nb: usize,
    feedback: &Mat<f64>,
) -> Result<Vec<(usize, Mat<f64>)>, FloquetError> {
    let m = samples_per_period(rotating, nb)?;
    Ok((0..m)
        .map(|i| (i, &rotating.a[i] + &rotating.b[i] * feedback))
        .collect())
}

/// M = N_ψ / N_b of a rotating-frame linearization whose azimuths are 2πi/N_ψ.
fn samples_per_period(
    rotating: &RotatingFrameLinearization,
    nb: usize,
) -> Result<usize, FloquetError> {
    let n_psi = rotating.azimuths.len();
    if n_psi == 0 || !n_psi.is_multiple_of(nb) {
        return Err(FloquetError::Samples(format!(
            "{n_psi} linearization azimuths are not a multiple of the {nb} blades"
        )));
    }
    for (i, &psi) in rotating.azimuths.iter().enumerate() {
        let expected = TAU * i as f64 / n_psi as f64;
        if (psi - expected).abs() > 1e-9 {
            return Err(FloquetError::Samples(format!(
                "azimuth {i} is {psi} rad, not 2π·{i}/{n_psi}"
            )));
        }
    }
    Ok(n_psi / nb)
}

/// The solution operator over one period: Φ at the K + 1 step nodes ψ = jT/K and the
/// monodromy M = Sᵀ Φ(T).
#[derive(Debug, Clone)]
pub struct Monodromy {
    pub matrix: Mat<f64>,
    /// Φ(jT/K), j = 0…K (Φ(0) = I).
    pub nodes: Vec<Mat<f64>>,
    /// The harmonics |h| of ω_T/m the frequency rule considers (⌈f/(ω_T/m)⌉ + 1, f the
    /// frequency bound), all resolved by the nodes.
    pub harmonics: usize,
}

/// The characteristic exponents of a periodic system as [`Poles`] (λ, ω, ζ,
/// participation labels, eigenvectors of the monodromy at ψ = 0), with their
/// multipliers and the harmonic that fixed each branch.
#[derive(Debug, Clone)]
pub struct FloquetExponents {
    /// λ_i in the documented pole order, right eigenvectors v_i of M (unit norm), left
    /// w_i (w_iᴴv_i = 1).
    pub poles: Poles,
    /// μ_i = e^{λ_i T}, the eigenvalues of M, in the same order.
    pub multipliers: Vec<c64>,
    /// h_i, the dominant harmonic of the periodic mode shape in units of ω_T/m
    /// (S^m = I): λ_i = ln μ_i / T + i·h_i·ω_T/m.
    pub harmonics: Vec<i64>,
    /// The period T, s.
    pub period_s: f64,
    /// m of S^m = I: the frequencies are fixed up to multiples of ω_T/m.
    pub shift_order: usize,
}

impl FloquetExponents {
    /// ω_T/m, rad/s: two branches of an exponent differ by a multiple of it.
    pub fn branch_unit(&self) -> f64 {
        TAU / self.period_s / self.shift_order as f64
    }
}

/// One exponent (or conjugate pair: the member with Im ≥ 0) before sorting.
struct Unit {
    lambda: c64,
    mu: c64,
    harmonic: i64,
    right: Vec<c64>,
    left: Vec<c64>,
    pair: bool,
}

impl FloquetExponents {
    /// The exponents of `system` from its `monodromy` (module documentation).
    pub fn new(
        system: &PeriodicSystem,
        monodromy: &Monodromy,
        layout: &StateLayout,
        frame: Frame,
    ) -> Result<Self, FloquetError> {
        let n = system.n_states();
        if layout.n_states() != n {
            return Err(LinearError::DimensionMismatch {
                what: "Floquet state layout",
                expected: format!("{n} states"),
                found: format!("{} states", layout.n_states()),
            }
            .into());
        }
        let eig = EigenAnalysis::new(monodromy.matrix.as_ref())?;
        let period_s = system.period_s();
        let omega_t = TAU / period_s;
        let steps = monodromy.nodes.len() - 1;
        // p(t_j) = e^{−ρ t_j} Φ(t_j) v at the nodes of one period (without the factor),
        // extended over the m periods of S^m = I by p(t + T) = S p(t)
        // the right eigenvectors packed into one real matrix: a real one in its column,
        // a pair (Im μ > 0 first, adjacent) as (Re v, Im v) in its two columns
        let packed = Mat::from_fn(n, n, |r, c| match eig.conjugate[c] {
            Some(j) if j < c => eig.right[(r, j)].im,
            _ => eig.right[(r, c)].re,
        });
        let mut at_nodes: Vec<Mat<f64>> = monodromy.nodes[..steps]
            .iter()
            .map(|phi| phi * &packed)
            .collect();
        let m = system.shift.order();
        for k in 1..m {
            let previous = &at_nodes[(k - 1) * steps..k * steps];
            let next: Vec<Mat<f64>> = previous.iter().map(|x| system.shift.apply(x)).collect();
            at_nodes.extend(next);
        }
        let nodes = HarmonicNodes {
            states: &at_nodes,
            steps,
            period_s,
            base: omega_t / m as f64,
        };
        let count = (m * steps) as i64;
        let reach = monodromy.harmonics as i64;
        let candidates: Vec<i64> =
            ((-(count - 1) / 2).max(-reach)..=(count / 2).min(reach)).collect();
        // the DFT rows of the candidates, e^{−2πi·hl/L}/L
        let twiddles = Mat::<c64>::from_fn(candidates.len(), count as usize, |a, l| {
            let k = (candidates[a] * l as i64).rem_euclid(count);
            c64::cis(-TAU * k as f64 / count as f64) / count as f64
        });
        let mut units = Vec::with_capacity(n);
        for i in 0..n {
            let mu = eig.values[i];
            if mu.im < 0.0 && eig.conjugate[i].is_some() {
                continue; // its partner with Im > 0 carries the pair
            }
            let rho = c64::new(mu.norm().ln(), mu.arg()) / period_s;
            let weights: Vec<f64> = (0..n).map(|k| eig.left[(k, i)].norm()).collect();
            let pair = eig.conjugate[i].is_some();
            let scores = nodes.scores((i, pair), rho, &weights, &twiddles);
            // the dominant harmonic; ties (within rounding) to the lower |Im λ|
            let im = |h: i64| rho.im + h as f64 * nodes.base;
            let best = (0..candidates.len())
                .fold(None::<usize>, |acc, c| match acc {
                    None => Some(c),
                    Some(b) => {
                        let (sb, sc) = (scores[b], scores[c]);
                        let tie = (sc - sb).abs() <= 1e-9 * sb.max(sc);
                        if (!tie && sc > sb)
                            || (tie
                                && im(candidates[c]).abs()
                                    < im(candidates[b]).abs() - 1e-9 * nodes.base)
                        {
                            Some(c)
                        } else {
                            acc
                        }
                    }
                })
                .expect("at least one harmonic");
            let harmonic = candidates[best];
            let mut lambda = c64::new(rho.re, im(harmonic));
            if !pair {
                // a real multiplier with a real eigenvector: its harmonics are symmetric
                // about the real exponent, which it is when that one dominates; else the
                // frequency is locked to a harmonic of the period, reported with Im ≥ 0
                lambda.im = if lambda.im.abs() <= 1e-9 * nodes.base {
                    0.0
                } else {
                    lambda.im.abs()
                };
            }
            units.push(Unit {
                lambda,
                mu,
                harmonic,
                right: (0..n).map(|k| eig.right[(k, i)]).collect(),
                left: (0..n).map(|k| eig.left[(k, i)]).collect(),
                pair,
            });
        }
        // the documented pole order: ω, then Re λ, then |Im λ|; a pair Im > 0 first
        units.sort_by(|x, y| {
            x.lambda
                .norm()
                .total_cmp(&y.lambda.norm())
                .then(x.lambda.re.total_cmp(&y.lambda.re))
                .then(x.lambda.im.abs().total_cmp(&y.lambda.im.abs()))
        });
        let mut values = Vec::with_capacity(n);
        let mut multipliers = Vec::with_capacity(n);
        let mut harmonics = Vec::with_capacity(n);
        let mut right = Mat::<c64>::zeros(n, n);
        let mut left = Mat::<c64>::zeros(n, n);
        let mut conjugate = Vec::with_capacity(n);
        let mut condition = Vec::with_capacity(n);
        for u in &units {
            let i = values.len();
            let members: &[bool] = if u.pair { &[false, true] } else { &[false] };
            for &conj in members {
                let c = |z: c64| if conj { z.conj() } else { z };
                let j = values.len();
                for k in 0..n {
                    right[(k, j)] = c(u.right[k]);
                    left[(k, j)] = c(u.left[k]);
                }
                values.push(c(u.lambda));
                multipliers.push(c(u.mu));
                harmonics.push(if conj { -u.harmonic } else { u.harmonic });
                let wv: c64 = u.left.iter().zip(&u.right).map(|(a, b)| a.conj() * b).sum();
                let norms = u.left.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt()
                    * u.right.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
                condition.push(norms / wv.norm());
                conjugate.push(if u.pair {
                    Some(if conj { i } else { i + 1 })
                } else {
                    None
                });
            }
        }
        let eigen = EigenAnalysis {
            values,
            right,
            left,
            conjugate,
            condition,
        };
        Ok(FloquetExponents {
            poles: Poles::from_eigen(eigen, layout, frame, system.omega),
            multipliers,
            harmonics,
            period_s,
            shift_order: m,
        })
    }
}

/// The extended-period samples of Φ(t)V (V packed: a pair's Re v, Im v in adjacent
/// columns) at the L = mK nodes t_l = lT/K, l = kK + j (k < m the period, j < K the
/// step), and the harmonic unit ω_T/m.
struct HarmonicNodes<'a> {
    states: &'a [Mat<f64>],
    steps: usize,
    period_s: f64,
    base: f64,
}

impl HarmonicNodes<'_> {
    /// Σ_r |w_r| |c_{h,r}| of eigenvector i (the first of a pair when `pair`) for every
    /// h of the candidates whose DFT rows are `twiddles`:
    /// c_h = (1/L) Σ_l e^{−2πi·hl/L} p(t_l) (a DFT: (ω_T/m)·t_l = 2πl/L), with
    /// p(t_j + kT) = S^k p(t_j) = e^{−ρ t_j} S^k Φ(t_j) v (the stored samples are
    /// S^k Φ(t_j) v).
    fn scores(
        &self,
        (i, pair): (usize, bool),
        rho: c64,
        weights: &[f64],
        twiddles: &Mat<c64>,
    ) -> Vec<f64> {
        let n = weights.len();
        let phase: Vec<c64> = (0..self.states.len())
            .map(|l| (-rho * (self.period_s * (l % self.steps) as f64 / self.steps as f64)).exp())
            .collect();
        let p = Mat::<c64>::from_fn(self.states.len(), n, |l, r| {
            let x = &self.states[l];
            let im = if pair { x[(r, i + 1)] } else { 0.0 };
            phase[l] * c64::new(x[(r, i)], im)
        });
        let c = twiddles * &p;
        (0..c.nrows())
            .map(|h| (0..n).map(|r| c[(h, r)].norm() * weights[r]).sum())
            .collect()
    }
}

/// Names each Floquet exponent after the averaged pole it continues: the one-to-one
/// assignment (Hungarian, [`assign`]) on the left–right correlation
/// c_ab = min(1, |(w_aᴴv_b)(w_bᴴv_a)|) of the two models' eigenvectors (same layout and
/// frame); below [`LABEL_CORRELATION_THRESHOLD`] an exponent keeps `own[b]` (its
/// participation label); then the labels are made unique ([`unique_labels`]). `labels`
/// are the averaged poles' (e.g. carried from a sweep's reference).
#[track_caller]
pub fn carry_averaged_labels(
    floquet: &Poles,
    averaged: &Poles,
    labels: &[String],
    own: &[String],
) -> Vec<CarriedLabel> {
    let n = floquet.len();
    assert!(
        averaged.len() == n && labels.len() == n && own.len() == n,
        "one averaged pole, label and own label per exponent"
    );
    let (fa, fb) = (&averaged.eigen, &floquet.eigen);
    // (w_aᴴ v_b), (w_bᴴ v_a) and (v_aᴴ v_b) for every pair, as matrix products
    let wa_vb = fa.left.adjoint() * &fb.right;
    let wb_va = fb.left.adjoint() * &fa.right;
    let va_vb = fa.right.adjoint() * &fb.right;
    let score = Mat::from_fn(n, n, |a, b| (wa_vb[(a, b)] * wb_va[(b, a)]).norm().min(1.0));
    let mac = Mat::from_fn(n, n, |a, b| va_vb[(a, b)].norm_sqr());
    let assignment = assign(score.as_ref(), &fa.values, &fb.values);
    let mut assigned = vec![0usize; n];
    for (a, &b) in assignment.iter().enumerate() {
        assigned[b] = a;
    }
    let correlation: Vec<f64> = (0..n).map(|b| score[(assigned[b], b)]).collect();
    let raw: Vec<String> = (0..n)
        .map(|b| {
            if correlation[b] >= LABEL_CORRELATION_THRESHOLD {
                labels[assigned[b]].clone()
            } else {
                own[b].clone()
            }
        })
        .collect();
    unique_labels(&raw, &fb.values, &fb.conjugate, Some(&correlation))
        .into_iter()
        .enumerate()
        .map(|(b, label)| CarriedLabel {
            label,
            reference: (correlation[b] >= LABEL_CORRELATION_THRESHOLD).then_some(assigned[b]),
            assigned: assigned[b],
            correlation: correlation[b],
            mac: mac[(assigned[b], b)],
        })
        .collect()
}

/// The Floquet analysis of one trimmed model: the rotating-frame linearization at
/// M·N_b azimuths, the multiblade periodic system, its monodromy and exponents.
pub struct FloquetAnalysis {
    pub rotating: RotatingFrameLinearization,
    pub system: PeriodicSystem,
    pub monodromy: Monodromy,
    pub exponents: FloquetExponents,
}

/// Linearizes `heli` about `sol` at M·N_b azimuths and computes the Floquet exponents
/// of the multiblade periodic system with the configuration's feedback closed.
pub fn floquet_analysis(
    heli: &Helicopter,
    sol: &TrimSolution,
    options: FloquetOptions,
) -> Result<FloquetAnalysis, FloquetError> {
    let nb = heli.layout.n_blades();
    let rotating = linearize_rotating(
        heli,
        sol,
        LinearizeOptions {
            azimuths: options.samples * nb,
            method: options.method,
        },
    )?;
    let system =
        PeriodicSystem::multiblade(&rotating, &heli.layout, heli.omega, &feedback_matrix(heli))?
            .with_frequency_bound(frequency_bound(heli));
    let monodromy = system.monodromy(options.steps);
    let exponents = FloquetExponents::new(&system, &monodromy, &heli.layout, Frame::Multiblade)?;
    Ok(FloquetAnalysis {
        rotating,
        system,
        monodromy,
        exponents,
    })
}

/// An upper bound of |λ| of the coupled model's modes in multiblade coordinates:
/// 1.25 (ω_max + ⌊N_b/2⌋Ω), ω_max the highest rotating blade frequency in vacuum (a
/// cyclic mode of harmonic n whirls at its rotating frequency ± nΩ; the air shifts and
/// damps them by far less than the margin; body and inflow modes are slower).
pub fn frequency_bound(heli: &Helicopter) -> f64 {
    let highest = heli
        .mode_frequencies_rad_s
        .iter()
        .copied()
        .fold(0.0, f64::max);
    1.25 * (highest + (heli.layout.n_blades() / 2) as f64 * heli.omega)
}

/// e^A by scaling and squaring with the diagonal Padé approximant of degree 3, 5, 7, 9
/// or 13 chosen from ‖A‖₁ (Higham 2005, "The scaling and squaring method for the
/// matrix exponential revisited", Algorithm 2.3: backward error below the unit
/// roundoff).
pub fn expm(a: &Mat<f64>) -> Mat<f64> {
    const THETA: [(usize, f64); 4] = [
        (3, 1.495585217958292e-2),
        (5, 2.539_398_330_063_23e-1),
        (7, 9.504178996162932e-1),
        (9, 2.097847961257068e0),
    ];
    const THETA_13: f64 = 5.371920351148152;
    let n = a.nrows();
    let norm = one_norm(a);
    let eye = Mat::<f64>::identity(n, n);
    for (m, theta) in THETA {
        if norm <= theta {
            let b = pade_coefficients(m);
            let a2 = a * a;
            let mut powers = vec![eye.clone(), a2.clone()];
            for _ in 2..=m / 2 {
                let next = powers.last().expect("powers") * &a2;
                powers.push(next);
            }
            let mut u = Mat::<f64>::zeros(n, n);
            let mut v = Mat::<f64>::zeros(n, n);
            for (k, p) in powers.iter().enumerate() {
                u += faer::Scale(b[2 * k + 1]) * p;
                v += faer::Scale(b[2 * k]) * p;
            }
            let u = a * &u;
            return pade_quotient(&u, &v);
        }
    }
    let s = if norm > THETA_13 {
        (norm / THETA_13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let a = a * faer::Scale(0.5f64.powi(s));
    let b = pade_coefficients(13);
    let a2 = &a * &a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let sc = |k: usize, m: &Mat<f64>| faer::Scale(b[k]) * m;
    let inner_u = &a6 * &(sc(13, &a6) + sc(11, &a4) + sc(9, &a2));
    let u = &a * &(inner_u + sc(7, &a6) + sc(5, &a4) + sc(3, &a2) + sc(1, &eye));
    let inner_v = &a6 * &(sc(12, &a6) + sc(10, &a4) + sc(8, &a2));
    let v = inner_v + sc(6, &a6) + sc(4, &a4) + sc(2, &a2) + sc(0, &eye);
    let mut r = pade_quotient(&u, &v);
    for _ in 0..s {
        r = &r * &r;
    }
    r
}

/// (V − U)⁻¹(V + U).
fn pade_quotient(u: &Mat<f64>, v: &Mat<f64>) -> Mat<f64> {
    let p = v + u;
    let q = v - u;
    q.partial_piv_lu().solve(&p)
}

fn one_norm(a: &Mat<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| a.col_as_slice(j).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// b_k of the [m/m] Padé approximant of e^x: (2m − k)! m! / ((2m)! k! (m − k)!).
fn pade_coefficients(m: usize) -> Vec<f64> {
    let mut b = vec![1.0; m + 1];
    for k in 1..=m {
        b[k] = b[k - 1] * (m + 1 - k) as f64 / (k as f64 * (2 * m + 1 - k) as f64);
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random(n: usize, seed: u64, scale: f64) -> Mat<f64> {
        let mut rng = crate::pseudo_random::Lcg(seed);
        Mat::from_fn(n, n, |_, _| scale * rng.uniform())
    }

    /// Reference: e^A = V e^Λ V⁻¹ from the eigen-decomposition, for norms that take each
    /// Padé degree and the scaled-and-squared branch; and e^A e^{−A} = I.
    #[test]
    fn matrix_exponential_against_the_eigen_decomposition() {
        for (seed, scale) in [(1, 1e-3), (2, 0.02), (3, 0.1), (4, 0.3), (5, 1.0), (6, 8.0)] {
            let a = random(7, seed, scale);
            let e = expm(&a);
            let eig = EigenAnalysis::new(a.as_ref()).unwrap();
            // V e^Λ Wᴴ (W the left eigenvectors with WᴴV = I)
            let reference = Mat::from_fn(7, 7, |r, c| {
                (0..7)
                    .map(|i| eig.right[(r, i)] * eig.values[i].exp() * eig.left[(c, i)].conj())
                    .sum::<c64>()
                    .re
            });
            let err = (&e - &reference).norm_max() / reference.norm_max();
            assert!(err < 1e-12, "scale {scale}: {err}");
            // e^A e^{−A} = I to the rounding of the product's terms
            let inverse = expm(&(faer::Scale(-1.0) * &a));
            let back = &e * &inverse;
            let bound = 1e-13 * 7.0 * e.norm_max() * inverse.norm_max();
            let off = (back - Mat::<f64>::identity(7, 7)).norm_max();
            assert!(off < bound.max(1e-14), "scale {scale}: {off} vs {bound}");
        }
        // a nilpotent matrix: e^N = I + N + N²/2 exactly
        let mut nil = Mat::<f64>::zeros(3, 3);
        nil[(0, 1)] = 4.0;
        nil[(1, 2)] = 3.0;
        let e = expm(&nil);
        assert!((e[(0, 2)] - 6.0).abs() < 1e-13 && (e[(0, 1)] - 4.0).abs() < 1e-13);
    }

    #[test]
    fn pade_coefficients_are_highams() {
        // Higham (2005), Table 2.1 / Algorithm 2.3: b for m = 3 and 13 (scaled to b_m = 1)
        let b3 = pade_coefficients(3);
        for (x, y) in b3.iter().zip([120.0, 60.0, 12.0, 1.0]) {
            assert!((x * 120.0 - y).abs() < 1e-9);
        }
        let b13 = pade_coefficients(13);
        assert!((b13[1] * 64764752532480000.0 - 32382376266240000.0).abs() < 1e3);
        assert!((b13[13] * 64764752532480000.0 - 1.0).abs() < 1e-3);
    }

    /// Trigonometric interpolation reproduces a trigonometric polynomial it resolves, at
    /// any ψ, for odd and even sample counts, and a twisted (anti-periodic) entry.
    #[test]
    fn interpolant_is_exact_for_resolved_harmonics() {
        let period = 0.7;
        let f = |psi: f64, anti: bool| {
            let th = TAU * psi / period;
            if anti {
                // anti-periodic in T: half-integer harmonics of 2π/T
                (0.5 * th).cos() * 2.0 - (1.5 * th).sin()
            } else {
                1.0 + 0.3 * th.cos() - 0.2 * (2.0 * th).sin()
            }
        };
        for m in [5, 6, 7, 8] {
            let samples: Vec<Mat<f64>> = (0..m)
                .map(|i| {
                    let psi = period * i as f64 / m as f64;
                    Mat::from_fn(2, 2, |r, c| match (r, c) {
                        (0, 0) => f(psi, false),
                        (0, 1) | (1, 0) => f(psi, true),
                        _ => 2.0,
                    })
                })
                .collect();
            let shift = PeriodShift {
                index: vec![0, 1],
                sign: vec![1.0, -1.0],
            };
            let sys = PeriodicSystem::new(1.0, period, samples, shift).unwrap();
            for psi in [0.0, 0.123, 0.5, 0.69, 1.3, -0.4] {
                let a = sys.state_matrix(psi);
                assert!((a[(0, 0)] - f(psi, false)).abs() < 1e-12, "m={m} ψ={psi}");
                assert!((a[(0, 1)] - f(psi, true)).abs() < 1e-12, "m={m} ψ={psi}");
                assert!((a[(1, 1)] - 2.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn shift_orders() {
        let l = StateLayout::new(4, 2).unwrap();
        assert_eq!(PeriodShift::differential(&l).order(), 2);
        assert_eq!(PeriodShift::blade_relabelling(&l).order(), 4);
        let l3 = StateLayout::new(3, 2).unwrap();
        assert_eq!(PeriodShift::differential(&l3).order(), 1);
        assert_eq!(PeriodShift::blade_relabelling(&l3).order(), 3);
    }
}
