//! Harmonic-balance trim of the coupled model for steady level (or climbing)
//! flight (paper, "Mathematical Model"; docs/model.md §4). Unknowns: harmonics
//! 0…H of every modal coordinate of one reference blade (steady flight makes
//! the blades identical up to phase), a teetering rotor's odd teeter harmonics
//! (docs/model.md §3.9), the three main-rotor inflow states, the
//! four controls, pitch and roll attitude; the tail-rotor inflow is solved
//! inside every evaluation. Equations: Galerkin projections of the reference
//! blade's modal residual on 1, cos nψ, sin nψ over N_ψ azimuths, the steady
//! Pitt–Peters equations and the six azimuth-averaged force and moment
//! equilibrium equations. Solved by Newton's method with a finite-difference
//! Jacobian followed by Broyden updates, with backtracking so that the
//! residual never rises (a fresh Jacobian when it cannot fall or falls
//! slowly). Converged means a small scaled residual *and* a small step. A trim
//! may start from a nearby converged design ([`TrimStart`]: its unknowns and
//! Jacobian), which is how sweeps warm-start.

pub mod sensitivity;

use crate::ad::Scalar;
use crate::inflow::pitt_peters::{DiscFlow, inverse_l};
use crate::model::airframe::Loads;
use crate::model::frames::{BodyMotion, body_to_inertial};
use crate::model::{BladeContribution, Helicopter, MAX_MODES, ModelWorkspace};
use faer::Mat;
use faer::linalg::solvers::Solve;
use serde::Serialize;
use std::f64::consts::PI;

/// Knots to m/s.
pub const KNOT: f64 = 1852.0 / 3600.0;

/// Numerical settings of the trim (defaults documented with their reason).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimOptions {
    /// Highest harmonic H of the blade modal coordinates (4: the paper's
    /// dynamics are dominated by 1–4/rev; 4 → 6 changes controls < 0.1 %).
    pub harmonics: usize,
    /// Azimuth samples N_ψ per revolution for the Galerkin integrals (24
    /// resolves products of harmonics up to 4 without aliasing).
    pub azimuths: usize,
    /// Convergence, first condition: largest Newton update below this (rad,
    /// modal units).
    pub tolerance: f64,
    /// Convergence, second condition: largest entry of the scaled residual
    /// ([`TrimProblem::residual`]: modal rows per Ω²√m_b R, inflow rows in
    /// inflow-ratio units, forces per weight W, moments per W·R) below this.
    /// 1e-8: a modal force imbalance of 1e-8 of the blade's centrifugal scale,
    /// a force imbalance of 1e-8 W. Both conditions must hold.
    pub residual_tolerance: f64,
    pub max_iterations: usize,
}

impl Default for TrimOptions {
    fn default() -> Self {
        TrimOptions {
            harmonics: 4,
            azimuths: 24,
            tolerance: 1e-9,
            residual_tolerance: 1e-8,
            max_iterations: 60,
        }
    }
}

/// The flight condition to trim at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightCondition {
    pub speed_kt: f64,
    pub climb_rate_m_s: f64,
}

/// A trimmed periodic solution.
#[derive(Debug, Clone, PartialEq)]
pub struct TrimSolution {
    /// θ0, θ1c, θ1s, θ0_TR (rad).
    pub controls: [f64; 4],
    pub pitch: f64,
    pub roll: f64,
    /// Pitt–Peters ν₀, ν_s, ν_c.
    pub inflow: [f64; 3],
    /// Reference-blade modal harmonics: `harmonics[j]` = [a0, a1c, a1s, …, aHc, aHs].
    pub harmonics: Vec<Vec<f64>>,
    /// A teetering rotor's teeter angle β(ψ) (blade 1 up) in the same form; only
    /// its odd harmonics are unknowns (β(ψ + π) = −β(ψ)), the rest zero. Empty
    /// without a teetering hub.
    pub teeter: Vec<f64>,
    /// Body-axis velocity (u, v, w).
    pub velocity: [f64; 3],
    pub iterations: usize,
    pub evaluations: usize,
    pub residual_norm: f64,
    /// Newton/Broyden iterations: evaluations so far, residual, step.
    pub history: Vec<TrimIteration>,
    /// Main-rotor thrust (along the shaft) and total power (main + tail).
    pub thrust_n: f64,
    pub power_w: f64,
    pub options: TrimOptions,
    /// The solver's last Jacobian of the scaled residual (Broyden-updated or
    /// fresh): a warm start for a nearby design ([`TrimStart`]), not an
    /// accurate ∂R/∂y (take [`TrimProblem::jacobian`] for that).
    pub jacobian: Option<Mat<f64>>,
}

/// One iteration of the trim solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimIteration {
    /// Residual evaluations spent so far.
    pub evaluations: usize,
    /// Largest scaled residual after the iteration.
    pub residual: f64,
    /// Largest update of an unknown.
    pub step: f64,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrimError {
    #[error(
        "trim did not converge: {iterations} iterations, {evaluations} residual evaluations, final residual {residual:.3e}"
    )]
    NotConverged {
        iterations: usize,
        evaluations: usize,
        residual: f64,
    },
    #[error(
        "trim stalled: no step lowers the residual even with a fresh Jacobian ({iterations} iterations, {evaluations} residual evaluations, residual {residual:.3e})"
    )]
    Stalled {
        iterations: usize,
        evaluations: usize,
        residual: f64,
    },
    #[error("trim residual is not finite after {evaluations} evaluations (diverged)")]
    NotFinite { evaluations: usize },
    #[error(
        "the trimmed teeter reaches {amplitude_deg:.2}°, beyond the stop-free range ±{stop_deg}° (root.teeter_stop_deg): the model has no stop contact ({iterations} iterations, {evaluations} residual evaluations)"
    )]
    TeeterStop {
        amplitude_deg: f64,
        stop_deg: f64,
        iterations: usize,
        evaluations: usize,
    },
}

impl TrimError {
    /// (iterations, evaluations, final residual) of a trim that ran but did
    /// not converge.
    pub fn counters(&self) -> Option<(usize, usize, f64)> {
        match self {
            TrimError::NotConverged {
                iterations,
                evaluations,
                residual,
            }
            | TrimError::Stalled {
                iterations,
                evaluations,
                residual,
            } => Some((*iterations, *evaluations, *residual)),
            TrimError::NotFinite { .. } | TrimError::TeeterStop { .. } => None,
        }
    }
}

/// One row of the `trim` table (docs/interface.md).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrimRow {
    pub collective_deg: f64,
    pub lateral_cyclic_deg: f64,
    pub longitudinal_cyclic_deg: f64,
    pub tail_rotor_collective_deg: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
    pub lambda0: f64,
    pub lambda_s: f64,
    pub lambda_c: f64,
    pub thrust_n: f64,
    pub power_kw: f64,
    pub trim_iterations: usize,
    pub trim_evaluations: usize,
    pub trim_residual: f64,
}

impl TrimSolution {
    pub fn row(&self) -> TrimRow {
        TrimRow {
            collective_deg: self.controls[0].to_degrees(),
            lateral_cyclic_deg: self.controls[1].to_degrees(),
            longitudinal_cyclic_deg: self.controls[2].to_degrees(),
            tail_rotor_collective_deg: self.controls[3].to_degrees(),
            pitch_deg: self.pitch.to_degrees(),
            roll_deg: self.roll.to_degrees(),
            lambda0: self.inflow[0],
            lambda_s: self.inflow[1],
            lambda_c: self.inflow[2],
            thrust_n: self.thrust_n,
            power_kw: self.power_w / 1e3,
            trim_iterations: self.iterations,
            trim_evaluations: self.evaluations,
            trim_residual: self.residual_norm,
        }
    }

    /// The trim unknowns in the solver's order: the harmonics of every mode
    /// (a0, a1c, a1s, …), a teetering rotor's odd teeter harmonics (β1c, β1s,
    /// β3c, …), ν₀, ν_s, ν_c, the four controls, pitch, roll.
    pub fn unknowns(&self) -> Vec<f64> {
        let mut z: Vec<f64> = self.harmonics.iter().flatten().copied().collect();
        for n in odd_harmonics(self.teeter.len().saturating_sub(1) / 2) {
            z.extend_from_slice(&self.teeter[2 * n - 1..=2 * n]);
        }
        z.extend_from_slice(&self.inflow);
        z.extend_from_slice(&self.controls);
        z.push(self.pitch);
        z.push(self.roll);
        z
    }

    /// Modal coordinate j of the reference blade and its first two ψ-derivatives at ψ.
    pub fn modal(&self, j: usize, psi: f64) -> [f64; 3] {
        harmonic_series(&self.harmonics[j], psi)
    }

    /// The teeter angle β (blade 1 up) and its first two ψ-derivatives at ψ
    /// (zeros without a teetering hub).
    pub fn teeter_angle(&self, psi: f64) -> [f64; 3] {
        if self.teeter.is_empty() {
            [0.0; 3]
        } else {
            harmonic_series(&self.teeter, psi)
        }
    }
}

/// The odd harmonics 1, 3, … ≤ `highest`: a teeter angle's (β(ψ + π) = −β(ψ)).
pub(crate) fn odd_harmonics(highest: usize) -> impl Iterator<Item = usize> {
    (1..=highest).step_by(2)
}

/// η(ψ), dη/dψ, d²η/dψ² of a harmonic series [a0, a1c, a1s, …].
pub(crate) fn harmonic_series<S: Scalar>(a: &[S], psi: f64) -> [S; 3] {
    let mut out = [a[0], S::zero(), S::zero()];
    for n in 1..=(a.len() - 1) / 2 {
        let (s, c) = (n as f64 * psi).sin_cos();
        let (ac, as_) = (a[2 * n - 1], a[2 * n]);
        let nf = n as f64;
        out[0] += ac * c + as_ * s;
        out[1] += (-ac * s + as_ * c) * nf;
        out[2] += (ac * c + as_ * s) * (-nf * nf);
    }
    out
}

/// Index map of the trim unknowns.
#[derive(Debug, Clone, Copy)]
struct Unknowns {
    modes: usize,
    per_mode: usize,
    /// A teetering rotor's teeter unknowns: 2 per odd harmonic (0 without).
    teeter: usize,
}

impl Unknowns {
    fn of(heli: &Helicopter, options: &TrimOptions) -> Unknowns {
        Unknowns {
            modes: heli.layout.n_modes(),
            per_mode: 2 * options.harmonics + 1,
            // a teetering rotor's, and its time-averaged equivalent's on the gimbal
            // (whose trim is the rotor's, docs/model.md §3.9)
            teeter: if heli.layout.hub_dofs() > 0 {
                2 * odd_harmonics(options.harmonics).count()
            } else {
                0
            },
        }
    }
    fn len(&self) -> usize {
        self.modes * self.per_mode + self.teeter + 9
    }
    /// Index of the first teeter unknown.
    fn teeter(&self) -> usize {
        self.modes * self.per_mode
    }
    /// The teeter's full harmonic series [0, β1c, β1s, 0, 0, β3c, …] from `z`.
    fn teeter_series<S: Scalar>(&self, z: &[S]) -> Vec<S> {
        let mut a = vec![S::zero(); self.per_mode];
        for (i, n) in odd_harmonics((self.per_mode - 1) / 2).enumerate() {
            a[2 * n - 1] = z[self.teeter() + 2 * i];
            a[2 * n] = z[self.teeter() + 2 * i + 1];
        }
        a
    }
    fn inflow(&self) -> usize {
        self.modes * self.per_mode + self.teeter
    }
    fn controls(&self) -> usize {
        self.inflow() + 3
    }
    fn attitude(&self) -> usize {
        self.controls() + 4
    }
}

/// The trim equations R(y) = 0 of one helicopter at one flight condition.
pub struct TrimProblem<'a> {
    heli: &'a Helicopter,
    condition: FlightCondition,
    options: TrimOptions,
    unknowns: Unknowns,
}

/// What the reference blade's contribution reads at one trim azimuth.
pub(crate) struct TrimBladeInputs<'a, S> {
    pub psi: f64,
    pub pitch: S,
    pub roll: S,
    pub body: &'a BodyMotion<S>,
    pub inflow: [S; 3],
    pub controls: [S; 4],
    pub eta: &'a [S],
    pub eta_d: &'a [S],
    pub eta_dd: &'a [S],
    /// The reference blade's teeter rotation a_1 = β and its time derivatives.
    pub teeter: [S; 3],
}

/// Azimuth-averaged totals at a candidate trim (for reports).
pub(crate) struct Averages<S = f64> {
    aero_hub: Loads<S>,
    power: S,
}

/// The lanes of the trim Jacobian's dual evaluations of a contribution when
/// fewer than [`crate::model::jacobian::LANES`] split its local variables
/// more evenly: 3·N_m + 8 = 26 of a 6-mode blade are two chunks of 13
/// (each chunk costs its lanes + 1 numbers per operation: 28 against 40).
const CONTRIBUTION_LANES: usize = 13;

impl<'a> TrimProblem<'a> {
    pub fn new(
        heli: &'a Helicopter,
        condition: FlightCondition,
        options: TrimOptions,
    ) -> TrimProblem<'a> {
        TrimProblem {
            heli,
            condition,
            options,
            unknowns: Unknowns::of(heli, &options),
        }
    }

    /// Number of unknowns (and of equations).
    pub fn len(&self) -> usize {
        self.unknowns.len()
    }

    /// Whether there are no unknowns (never: the attitudes and controls are).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Forward-difference Jacobian ∂R/∂y at `z` (`r0` = R(z)); counts its
    /// evaluations.
    pub fn jacobian(
        &self,
        z: &[f64],
        r0: &[f64],
        ws: &mut ModelWorkspace,
        evaluations: &mut usize,
    ) -> Mat<f64> {
        let n = self.len();
        let mut j = Mat::<f64>::zeros(n, n);
        let mut zp = z.to_vec();
        let mut rp = vec![0.0; n];
        for c in 0..n {
            let h = 1e-6 * z[c].abs().max(1e-2);
            zp[c] = z[c] + h;
            *evaluations += 1;
            self.evaluate(&zp, ws, &mut rp);
            zp[c] = z[c];
            for i in 0..n {
                j[(i, c)] = (rp[i] - r0[i]) / h;
            }
        }
        j
    }

    /// The exact Jacobian ∂R/∂y of [`Self::residual`] and the power gradient
    /// ∂P/∂y at `z` (docs/model.md §4): at each trim azimuth the reference
    /// blade's contribution is differentiated in dual numbers with respect to
    /// what it reads there (its modal coordinates and their ψ-derivatives,
    /// pitch, roll, the inflow and the three main-rotor controls: 3·N_m + 8
    /// variables, in the evener chunks of [`CONTRIBUTION_LANES`] or
    /// [`crate::model::jacobian::LANES`] lanes); then the
    /// residual is evaluated once per chunk of unknowns in duals with each
    /// azimuth's contribution replaced by that Jacobian applied to the
    /// chunk's lanes (the chain rule through the harmonic series, the body
    /// motion and the airframe, done by the residual's own arithmetic).
    /// Returns the Jacobian, the power gradient and the number of dual
    /// blade-contribution evaluations.
    pub fn exact_jacobian(&self, z: &[f64]) -> (Mat<f64>, Vec<f64>, usize) {
        use crate::ad::Dual;
        use crate::model::jacobian::{LANES, Lanes, contribution_outputs, unflatten};
        let uk = &self.unknowns;
        let (nm, n) = (uk.modes, uk.len());
        let n_out = contribution_outputs(nm);
        let teeter = uk.teeter > 0;
        let n_var = 3 * nm + 8 + if teeter { 3 } else { 0 };
        let n_psi = self.options.azimuths;
        // 1. each azimuth's contribution and its Jacobian in the local
        // variables, in as few lanes per evaluation as the chunks allow
        let mut values = vec![vec![0.0; n_out]; n_psi];
        let mut local = vec![vec![0.0; n_out * n_var]; n_psi];
        let cost = |lanes: usize| n_var.div_ceil(lanes) * (lanes + 1);
        let evaluations = if cost(CONTRIBUTION_LANES) < cost(LANES) {
            self.contribution_jacobians::<CONTRIBUTION_LANES>(z, n_var, &mut values, &mut local)
        } else {
            self.contribution_jacobians::<LANES>(z, n_var, &mut values, &mut local)
        };
        // 2. the residual in duals over chunks of unknowns, each contribution
        // its Jacobian applied to the lanes of what it reads
        let mut jac = Mat::<f64>::zeros(n, n);
        let mut power = vec![0.0; n];
        let mut r = vec![Lanes::<f64>::default(); n];
        for start in (0..n).step_by(LANES) {
            let end = (start + LANES).min(n);
            let zl: Vec<Lanes<f64>> = z
                .iter()
                .enumerate()
                .map(|(k, &v)| {
                    if (start..end).contains(&k) {
                        Dual::variable(v, k - start)
                    } else {
                        Dual::lift(v)
                    }
                })
                .collect();
            let avg = self.evaluate_with(&zl, &mut r, |i, input| {
                let read: Vec<&Lanes<f64>> = input
                    .eta
                    .iter()
                    .chain(input.eta_d)
                    .chain(input.eta_dd)
                    .chain([&input.pitch, &input.roll])
                    .chain(&input.inflow)
                    .chain(&input.controls[..3])
                    .chain(if teeter { &input.teeter[..] } else { &[] })
                    .collect();
                let mut out = vec![Lanes::<f64>::default(); n_out];
                for (o, slot) in out.iter_mut().enumerate() {
                    let row = &local[i][o * n_var..(o + 1) * n_var];
                    let mut eps = [0.0; LANES];
                    for (d, x) in row.iter().zip(&read) {
                        if *d != 0.0 {
                            for (e, xe) in eps.iter_mut().zip(x.eps()) {
                                *e += d * xe;
                            }
                        }
                    }
                    *slot = Dual::new(values[i][o], eps);
                }
                unflatten(&out, nm)
            });
            for c in start..end {
                for (row, ri) in r.iter().enumerate() {
                    jac[(row, c)] = ri.eps()[c - start];
                }
                power[c] = avg.power.eps()[c - start];
            }
        }
        (jac, power, evaluations)
    }

    /// Step 1 of [`Self::exact_jacobian`]: at each trim azimuth the reference
    /// blade's contribution (`values`) and its Jacobian in the `n_var` local
    /// variables it reads (`local`, row-major by output), in dual numbers of
    /// L lanes, ⌈n_var / L⌉ evaluations per azimuth. Each lane's arithmetic
    /// is its own, so the lane count changes no number. Returns the number
    /// of evaluations.
    fn contribution_jacobians<const L: usize>(
        &self,
        z: &[f64],
        n_var: usize,
        values: &mut [Vec<f64>],
        local: &mut [Vec<f64>],
    ) -> usize {
        use crate::ad::Dual;
        use crate::model::jacobian::{contribution_outputs, flatten};
        let h = self.heli;
        let uk = &self.unknowns;
        let (nm, np) = (uk.modes, uk.per_mode);
        let n_out = contribution_outputs(nm);
        let teeter = uk.teeter > 0;
        let teeter_series = teeter.then(|| uk.teeter_series(z));
        let om = h.omega;
        let n_psi = self.options.azimuths;
        // the local variables: (η, η̇, η̈, pitch, roll, ν₀, ν_s, ν_c, θ0, θ1c, θ1s)
        let mut ws: ModelWorkspace<Dual<L, f64>> = h.workspace();
        let mut flat = vec![Dual::<L, f64>::default(); n_out];
        let mut evaluations = 0;
        for i in 0..n_psi {
            let psi = 2.0 * PI * i as f64 / n_psi as f64;
            let mut vars = vec![0.0; n_var];
            for j in 0..nm {
                let s = harmonic_series(&z[j * np..(j + 1) * np], psi);
                vars[j] = s[0];
                vars[nm + j] = s[1] * om;
                vars[2 * nm + j] = s[2] * (om * om);
            }
            vars[3 * nm] = z[uk.attitude()];
            vars[3 * nm + 1] = z[uk.attitude() + 1];
            vars[3 * nm + 2..3 * nm + 5].copy_from_slice(&z[uk.inflow()..uk.inflow() + 3]);
            vars[3 * nm + 5..3 * nm + 8].copy_from_slice(&z[uk.controls()..uk.controls() + 3]);
            if let Some(a) = &teeter_series {
                let s = harmonic_series(a, psi);
                vars[3 * nm + 8] = s[0];
                vars[3 * nm + 9] = s[1] * om;
                vars[3 * nm + 10] = s[2] * (om * om);
            }
            for start in (0..n_var).step_by(L) {
                let end = (start + L).min(n_var);
                let v: Vec<Dual<L, f64>> = (0..n_var)
                    .map(|k| {
                        if (start..end).contains(&k) {
                            Dual::variable(vars[k], k - start)
                        } else {
                            Dual::lift(vars[k])
                        }
                    })
                    .collect();
                let (pitch, roll) = (v[3 * nm], v[3 * nm + 1]);
                let zero = [Dual::<L, f64>::zero(); 3];
                let body = BodyMotion {
                    attitude: body_to_inertial(roll, pitch, Dual::<L, f64>::zero()),
                    velocity: self.velocity(pitch, roll),
                    rates: zero,
                    velocity_dot: zero,
                    rates_dot: zero,
                };
                let controls = [
                    v[3 * nm + 5],
                    v[3 * nm + 6],
                    v[3 * nm + 7],
                    Dual::<L, f64>::constant(z[uk.controls() + 3]),
                ];
                let b = h.blade_contribution(
                    &body,
                    [v[3 * nm + 2], v[3 * nm + 3], v[3 * nm + 4]],
                    &controls,
                    psi,
                    &v[..nm],
                    &v[nm..2 * nm],
                    &v[2 * nm..3 * nm],
                    if teeter {
                        [v[3 * nm + 8], v[3 * nm + 9], v[3 * nm + 10]]
                    } else {
                        [Dual::<L, f64>::zero(); 3]
                    },
                    &mut ws,
                );
                evaluations += 1;
                flatten(&b, nm, &mut flat);
                for (o, d) in flat.iter().enumerate() {
                    values[i][o] = d.re();
                    for k in start..end {
                        local[i][o * n_var + k] = d.eps()[k - start];
                    }
                }
            }
        }
        evaluations
    }

    /// Moves a Jacobian taken for a blade with modal frequencies `omega_from`
    /// and damping coefficients `damping_from` to this problem's blade: the
    /// modal residual's linear terms ω_j² η_j + c_j η̇_j project on the
    /// harmonics as (cos nψ row) ω² a_nc + nΩ c a_ns, (sin nψ row)
    /// ω² a_ns − nΩ c a_nc, (constant row) ω² a_0, so their change is added
    /// exactly; what else the design change does is left to Broyden.
    pub fn modal_correction(&self, jac: &mut Mat<f64>, omega_from: &[f64], damping_from: &[f64]) {
        let h = self.heli;
        let uk = &self.unknowns;
        if omega_from.len() != uk.modes || damping_from.len() != uk.modes {
            return;
        }
        let scale = self.modal_scale();
        let np = uk.per_mode;
        for j in 0..uk.modes {
            let d_stiff = scale * (h.mode_frequencies_rad_s[j].powi(2) - omega_from[j].powi(2));
            let d_damp = scale * h.omega * (h.modal_damping[j] - damping_from[j]);
            let i0 = j * np;
            jac[(i0, i0)] += d_stiff;
            for n in 1..=self.options.harmonics {
                let (c, s) = (i0 + 2 * n - 1, i0 + 2 * n);
                let nf = n as f64;
                jac[(c, c)] += d_stiff;
                jac[(s, s)] += d_stiff;
                jac[(c, s)] += nf * d_damp;
                jac[(s, c)] -= nf * d_damp;
            }
        }
    }

    /// 1/(Ω²√m_b R): the modal rows' scale.
    pub fn modal_scale(&self) -> f64 {
        let h = self.heli;
        1.0 / (h.omega * h.omega * h.blade.mass().sqrt() * h.radius)
    }

    /// 1/(Ω² m_b R²): the teeter rows' scale (a teeter moment per the blade's
    /// centrifugal moment scale).
    pub fn teeter_scale(&self) -> f64 {
        let h = self.heli;
        1.0 / (h.omega * h.omega * h.blade.mass() * h.radius * h.radius)
    }

    /// The scaled residual R(y) into `r`: Galerkin projections of the
    /// reference blade's modal residual per Ω²√m_b R (m_b the blade mass), the
    /// steady Pitt–Peters equations (inflow-ratio units), the averaged forces
    /// per weight and moments per weight × radius.
    pub fn residual(&self, z: &[f64], ws: &mut ModelWorkspace, r: &mut [f64]) {
        self.evaluate(z, ws, r);
    }

    /// [`TrimProblem::residual`] and the total power (W) at `z`.
    pub fn residual_and_power(&self, z: &[f64], ws: &mut ModelWorkspace, r: &mut [f64]) -> f64 {
        self.evaluate(z, ws, r).power
    }

    fn velocity<S: Scalar>(&self, pitch: S, roll: S) -> [S; 3] {
        let v = self.condition.speed_kt * KNOT;
        let c0 = body_to_inertial(roll, pitch, S::zero());
        let w = [v, 0.0, -self.condition.climb_rate_m_s];
        std::array::from_fn(|j| c0[0][j] * w[0] + c0[1][j] * w[1] + c0[2][j] * w[2])
    }

    /// The scaled residual R(z) and the averages, in any scalar.
    fn evaluate<S: Scalar>(&self, z: &[S], ws: &mut ModelWorkspace<S>, r: &mut [S]) -> Averages<S> {
        let h = self.heli;
        self.evaluate_with(z, r, |_, input| {
            h.blade_contribution(
                input.body,
                input.inflow,
                &input.controls,
                input.psi,
                input.eta,
                input.eta_d,
                input.eta_dd,
                input.teeter,
                ws,
            )
        })
    }

    /// [`Self::evaluate`] with the reference blade's contribution at each
    /// trim azimuth given by `blade(i, inputs)` (the exact Jacobian passes a
    /// linearized contribution, the shape derivatives a contribution on a
    /// moving modal basis).
    pub(crate) fn evaluate_with<S: Scalar>(
        &self,
        z: &[S],
        r: &mut [S],
        mut blade: impl FnMut(usize, &TrimBladeInputs<'_, S>) -> BladeContribution<S>,
    ) -> Averages<S> {
        let h = self.heli;
        let uk = &self.unknowns;
        let nm = uk.modes;
        let np = uk.per_mode;
        let inflow = [z[uk.inflow()], z[uk.inflow() + 1], z[uk.inflow() + 2]];
        let controls = [
            z[uk.controls()],
            z[uk.controls() + 1],
            z[uk.controls() + 2],
            z[uk.controls() + 3],
        ];
        let (pitch, roll) = (z[uk.attitude()], z[uk.attitude() + 1]);
        let attitude = body_to_inertial(roll, pitch, S::zero());
        let velocity = self.velocity(pitch, roll);
        let zero = [S::zero(); 3];
        let body = BodyMotion {
            attitude,
            velocity,
            rates: zero,
            velocity_dot: zero,
            rates_dot: zero,
        };
        r.iter_mut().for_each(|x| *x = S::zero());
        let n_psi = self.options.azimuths;
        // the blades the hub loads sum over (a constant-coefficient equivalent's
        // weighted ones: its trim is the two-bladed rotor's, docs/model.md §5.5)
        let nb = h.layout.n_blades() as f64 * h.hub_load_weight;
        let om = h.omega;
        let (mut eta, mut eta_d, mut eta_dd) = (
            [S::zero(); MAX_MODES],
            [S::zero(); MAX_MODES],
            [S::zero(); MAX_MODES],
        );
        let mut on_body = Loads::default();
        let mut aero_hub = Loads::default();
        let mut torque = S::zero();
        let modal_scale = self.modal_scale();
        let teeter_series = (uk.teeter > 0).then(|| uk.teeter_series(z));
        for i in 0..n_psi {
            let psi = 2.0 * PI * i as f64 / n_psi as f64;
            for j in 0..nm {
                let s = harmonic_series(&z[j * np..(j + 1) * np], psi);
                eta[j] = s[0];
                eta_d[j] = s[1] * om;
                eta_dd[j] = s[2] * (om * om);
            }
            let teeter = match &teeter_series {
                Some(a) => {
                    let s = harmonic_series(a, psi);
                    [s[0], s[1] * om, s[2] * (om * om)]
                }
                None => [S::zero(); 3],
            };
            let b = blade(
                i,
                &TrimBladeInputs {
                    psi,
                    pitch,
                    roll,
                    body: &body,
                    inflow,
                    controls,
                    eta: &eta[..nm],
                    eta_d: &eta_d[..nm],
                    eta_dd: &eta_dd[..nm],
                    teeter,
                },
            );
            // the teeter rows: the odd harmonics of Q_1 + ½K_t β (the other
            // blade's share is the reference blade's half a revolution on)
            if let Some(hub) = &h.teeter {
                let q = (b.teeter + teeter[0] * (0.5 * hub.spring_nm_rad))
                    * (self.teeter_scale() / n_psi as f64);
                for (k, n) in odd_harmonics(self.options.harmonics).enumerate() {
                    let (s, c) = (n as f64 * psi).sin_cos();
                    r[uk.teeter() + 2 * k] += q * 2.0 * c;
                    r[uk.teeter() + 2 * k + 1] += q * 2.0 * s;
                }
            }
            for j in 0..nm {
                let q = b.modal[j] * modal_scale / n_psi as f64;
                r[j * np] += q;
                for n in 1..=self.options.harmonics {
                    let (s, c) = (n as f64 * psi).sin_cos();
                    r[j * np + 2 * n - 1] += q * 2.0 * c;
                    r[j * np + 2 * n] += q * 2.0 * s;
                }
            }
            // the hub loads of the rotor: N_b times the reference blade, averaged
            let w = nb / n_psi as f64;
            for k in 0..3 {
                on_body.force[k] += b.on_body.force[k] * w;
                on_body.moment[k] += b.on_body.moment[k] * w;
                aero_hub.force[k] += b.aero_hub.force[k] * w;
                aero_hub.moment[k] += b.aero_hub.moment[k] * w;
            }
            torque -= b.aero_hub.moment[2] * w;
        }
        let (airframe, tail_power) = h.airframe_loads(&attitude, velocity, zero, controls[3]);
        on_body.add(&airframe);
        // steady inflow: L⁻¹ν − {C_T, −C_L, −C_M}
        let forcing: [S; 3] = h.inflow_forcing(&aero_hub);
        let flow: DiscFlow<S> = h.disc_flow(velocity, zero);
        let li = inverse_l(flow, inflow[0]);
        let rhs = [forcing[0], -forcing[1], -forcing[2]];
        for k in 0..3 {
            r[uk.inflow() + k] =
                li[k][0] * inflow[0] + li[k][1] * inflow[1] + li[k][2] * inflow[2] - rhs[k];
        }
        // equilibrium, scaled by the weight and W·R so rows are comparable
        let weight = (h.config.fuselage.mass_kg + nb * h.blade.mass()) * h.gravity;
        for k in 0..3 {
            r[uk.controls() + k] = on_body.force[k] / weight;
            r[uk.controls() + 3 + k] = on_body.moment[k] / (weight * h.radius);
        }
        Averages {
            aero_hub,
            power: torque * om + tail_power,
        }
    }
}

/// Where a trim starts: the unknown vector and, optionally, a Jacobian of
/// the scaled residual to begin the quasi-Newton iteration with (e.g. the
/// converged solution of a nearby design).
#[derive(Debug, Clone)]
pub struct TrimStart {
    /// The unknowns in the trim's order (see [`TrimSolution::unknowns`]).
    pub unknowns: Vec<f64>,
    /// ∂R/∂y of the scaled residual; `None` = a fresh finite-difference one.
    pub jacobian: Option<Mat<f64>>,
    /// Rotating vacuum frequencies ω_j (rad/s) and modal damping
    /// coefficients c_j of the blade the Jacobian belongs to: the trim of a
    /// blade with other frequencies corrects the Jacobian's linear modal
    /// stiffness and damping terms exactly ([`TrimProblem::modal_correction`]).
    pub mode_frequencies_rad_s: Vec<f64>,
    pub modal_damping: Vec<f64>,
    /// That blade's mode shapes (finite-element DOFs), to pair its modal
    /// unknowns with another blade's modes when frequencies cross.
    pub mode_shapes: Vec<Vec<f64>>,
}

impl TrimStart {
    /// Starts from a converged solution of `heli` (its unknowns and its last
    /// Jacobian).
    pub fn from_solution(heli: &Helicopter, sol: &TrimSolution) -> TrimStart {
        TrimStart {
            unknowns: sol.unknowns(),
            jacobian: sol.jacobian.clone(),
            mode_frequencies_rad_s: heli.mode_frequencies_rad_s.clone(),
            modal_damping: heli.modal_damping.clone(),
            mode_shapes: heli.modes.clone(),
        }
    }

    /// Starts from a converged solution of `heli` with a fresh
    /// finite-difference Jacobian at it (one residual evaluation per
    /// unknown): the start a sweep shares among the designs near a nominal
    /// one, where Broyden's last Jacobian would be too rough.
    pub fn at_solution(
        heli: &Helicopter,
        condition: FlightCondition,
        options: TrimOptions,
        sol: &TrimSolution,
    ) -> TrimStart {
        let problem = TrimProblem::new(heli, condition, options);
        let mut ws = heli.workspace();
        let z = sol.unknowns();
        let mut r = vec![0.0; z.len()];
        problem.residual(&z, &mut ws, &mut r);
        let mut evaluations = 0;
        let mut start = TrimStart::from_solution(heli, sol);
        start.jacobian = Some(problem.jacobian(&z, &r, &mut ws, &mut evaluations));
        start
    }

    /// This start expressed in the modes of `heli`: every mode of `heli` takes
    /// the unknowns (and Jacobian rows and columns) of the start's mode with
    /// the most similar shape (modal assurance criterion), sign-aligned, so a
    /// start survives modes that swap order between two designs. `None` when
    /// the mode counts or shape sizes differ.
    pub fn in_modes_of(&self, heli: &Helicopter, options: &TrimOptions) -> Option<TrimStart> {
        let nm = heli.modes.len();
        if self.mode_shapes.len() != nm
            || self.mode_frequencies_rad_s.len() != nm
            || self.modal_damping.len() != nm
            || heli
                .modes
                .iter()
                .zip(&self.mode_shapes)
                .any(|(a, b)| a.len() != b.len())
        {
            return None;
        }
        let np = 2 * options.harmonics + 1;
        let n = Unknowns::of(heli, options).len();
        if self.unknowns.len() != n {
            return None;
        }
        // greedy pairing by |MAC|, largest first
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut pairs = Vec::with_capacity(nm * nm);
        for (j, a) in heli.modes.iter().enumerate() {
            for (k, b) in self.mode_shapes.iter().enumerate() {
                let ab = dot(a, b);
                let mac = ab * ab / (dot(a, a) * dot(b, b));
                pairs.push((mac, j, k, ab.signum()));
            }
        }
        pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
        let (mut from, mut sign) = (vec![usize::MAX; nm], vec![1.0; nm]);
        let mut taken = vec![false; nm];
        for (_, j, k, sg) in pairs {
            if from[j] == usize::MAX && !taken[k] {
                from[j] = k;
                sign[j] = if sg == 0.0 { 1.0 } else { sg };
                taken[k] = true;
            }
        }
        // index map of the unknowns: (source index, sign)
        let map: Vec<(usize, f64)> = (0..n)
            .map(|i| {
                if i < nm * np {
                    let (j, h) = (i / np, i % np);
                    (from[j] * np + h, sign[j])
                } else {
                    (i, 1.0)
                }
            })
            .collect();
        let unknowns = map.iter().map(|&(i, s)| s * self.unknowns[i]).collect();
        let jacobian = self.jacobian.as_ref().and_then(|jac| {
            (jac.nrows() == n && jac.ncols() == n).then(|| {
                Mat::from_fn(n, n, |r, c| {
                    let ((ri, rs), (ci, cs)) = (map[r], map[c]);
                    rs * cs * jac[(ri, ci)]
                })
            })
        });
        Some(TrimStart {
            unknowns,
            jacobian,
            mode_frequencies_rad_s: from
                .iter()
                .map(|&k| self.mode_frequencies_rad_s[k])
                .collect(),
            modal_damping: from.iter().map(|&k| self.modal_damping[k]).collect(),
            mode_shapes: from
                .iter()
                .zip(&sign)
                .map(|(&k, &s)| self.mode_shapes[k].iter().map(|x| s * x).collect())
                .collect(),
        })
    }
}

/// Trims `heli` at `condition`, starting from the rigid-blade, uniform-inflow
/// estimate (a cold start).
pub fn trim(
    heli: &Helicopter,
    condition: FlightCondition,
    options: TrimOptions,
) -> Result<TrimSolution, TrimError> {
    trim_from(heli, condition, options, None)
}

/// Trims `heli` at `condition` from `start` (or cold when `None`).
///
/// Newton's method with a finite-difference Jacobian, then Broyden updates.
/// Every step is accepted only if it lowers the 2-norm of the scaled residual
/// ([`TrimProblem::residual`]); otherwise it is halved (backtracking), and
/// when that fails with a Broyden Jacobian a fresh one is taken at the current
/// point. A fresh Jacobian is also taken when the residual falls too slowly
/// (linear convergence). Converged means both: the largest scaled residual
/// below `options.residual_tolerance` and the Newton update below
/// `options.tolerance`. A fresh Jacobian that cannot lower the residual ends
/// the trim as [`TrimError::Stalled`].
pub fn trim_from(
    heli: &Helicopter,
    condition: FlightCondition,
    options: TrimOptions,
    start: Option<&TrimStart>,
) -> Result<TrimSolution, TrimError> {
    let problem = TrimProblem::new(heli, condition, options);
    let n = problem.unknowns.len();
    let mapped = start.and_then(|s| s.in_modes_of(heli, &options));
    let start = mapped.as_ref();
    let mut ws = heli.workspace();
    let mut evaluations = 0;
    let mut z = match start {
        Some(s) if s.unknowns.len() == n => s.unknowns.clone(),
        _ => initial_guess(heli, &problem),
    };
    let mut r = vec![0.0; n];
    evaluations += 1;
    problem.residual(&z, &mut ws, &mut r);
    if !r.iter().all(|x| x.is_finite()) {
        return Err(TrimError::NotFinite { evaluations });
    }
    let mut jac = match start.and_then(|s| s.jacobian.as_ref().map(|j| (s, j))) {
        Some((s, j)) if j.nrows() == n && j.ncols() == n => {
            let mut j = j.clone();
            problem.modal_correction(&mut j, &s.mode_frequencies_rad_s, &s.modal_damping);
            j
        }
        _ => problem.jacobian(&z, &r, &mut ws, &mut evaluations),
    };
    let mut fresh = start.is_none_or(|s| s.jacobian.is_none());
    let mut iterations = 0;
    let mut history = Vec::new();
    let mut last_norm = max_norm(&r);
    let mut r_new = vec![0.0; n];
    let mut z_new = vec![0.0; n];
    while iterations < options.max_iterations {
        iterations += 1;
        let dz = newton_step(&jac, &r);
        if !dz.iter().all(|x| x.is_finite()) {
            if fresh {
                break;
            }
            jac = problem.jacobian(&z, &r, &mut ws, &mut evaluations);
            fresh = true;
            continue;
        }
        // limit control and attitude steps to 0.1 rad far from the solution
        // (modal coordinates are mass-normalised and may legitimately move more)
        let angles = problem.unknowns.controls();
        let biggest_angle = dz[angles..].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let limit = if biggest_angle > 0.1 {
            0.1 / biggest_angle
        } else {
            1.0
        };
        let biggest = dz.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        if last_norm <= options.residual_tolerance && biggest <= options.tolerance {
            let mut sol = solution(
                &problem,
                &z,
                iterations - 1,
                evaluations,
                last_norm,
                &mut ws,
            );
            sol.history = history;
            sol.jacobian = Some(jac);
            return within_stops(heli, sol);
        }
        // backtracking on the 2-norm of the scaled residual: never accept a rise
        let norm2 = two_norm(&r);
        let mut alpha = limit;
        let mut accepted = false;
        for _ in 0..MAX_BACKTRACKS {
            for i in 0..n {
                z_new[i] = z[i] + alpha * dz[i];
            }
            evaluations += 1;
            problem.residual(&z_new, &mut ws, &mut r_new);
            if r_new.iter().all(|x| x.is_finite())
                && two_norm(&r_new) <= (1.0 - 1e-4 * alpha) * norm2
            {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            if fresh {
                // even the exact-derivative direction cannot lower the residual
                return Err(TrimError::Stalled {
                    iterations,
                    evaluations,
                    residual: last_norm,
                });
            }
            jac = problem.jacobian(&z, &r, &mut ws, &mut evaluations);
            fresh = true;
            continue;
        }
        let step = alpha * biggest;
        let new_norm = max_norm(&r_new);
        history.push(TrimIteration {
            evaluations,
            residual: new_norm,
            step,
        });
        // Broyden update J += (Δr − JΔz)Δzᵀ / (ΔzᵀΔz)
        broyden_update(&mut jac, &z, &z_new, &r, &r_new);
        let slow = new_norm > 0.25 * last_norm;
        std::mem::swap(&mut z, &mut z_new);
        std::mem::swap(&mut r, &mut r_new);
        last_norm = new_norm;
        if last_norm <= options.residual_tolerance && step <= options.tolerance {
            let mut sol = solution(&problem, &z, iterations, evaluations, last_norm, &mut ws);
            sol.history = history;
            sol.jacobian = Some(jac);
            return within_stops(heli, sol);
        }
        // slow (linear) convergence: Broyden's Jacobian is stale, refresh it
        fresh = false;
        if slow && iterations % 3 == 0 {
            jac = problem.jacobian(&z, &r, &mut ws, &mut evaluations);
            fresh = true;
        }
    }
    Err(TrimError::NotConverged {
        iterations,
        evaluations,
        residual: last_norm,
    })
}

/// Halvings of a rejected step before the Jacobian is refreshed.
const MAX_BACKTRACKS: usize = 6;

/// Largest absolute entry: the reported trim residual.
fn max_norm(r: &[f64]) -> f64 {
    r.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

fn two_norm(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The Newton update −J⁻¹r.
fn newton_step(jac: &Mat<f64>, r: &[f64]) -> Vec<f64> {
    let n = r.len();
    let rhs = Mat::from_fn(n, 1, |i, _| -r[i]);
    let dz = jac.partial_piv_lu().solve(&rhs);
    (0..n).map(|i| dz[(i, 0)]).collect()
}

/// Broyden's ("good") rank-one update of `jac` for the step z → z_new.
fn broyden_update(jac: &mut Mat<f64>, z: &[f64], z_new: &[f64], r: &[f64], r_new: &[f64]) {
    let n = z.len();
    let dzv: Vec<f64> = z_new.iter().zip(z).map(|(a, b)| a - b).collect();
    let dzz: f64 = dzv.iter().map(|x| x * x).sum();
    if dzz > 0.0 {
        for i in 0..n {
            let jdz: f64 = (0..n).map(|c| jac[(i, c)] * dzv[c]).sum();
            let u = (r_new[i] - r[i] - jdz) / dzz;
            for c in 0..n {
                jac[(i, c)] += u * dzv[c];
            }
        }
    }
}

fn solution(
    p: &TrimProblem,
    z: &[f64],
    iterations: usize,
    evaluations: usize,
    residual_norm: f64,
    ws: &mut ModelWorkspace,
) -> TrimSolution {
    let uk = &p.unknowns;
    let mut r = vec![0.0; uk.len()];
    let avg = p.evaluate(z, ws, &mut r);
    let (pitch, roll) = (z[uk.attitude()], z[uk.attitude() + 1]);
    TrimSolution {
        controls: [
            z[uk.controls()],
            z[uk.controls() + 1],
            z[uk.controls() + 2],
            z[uk.controls() + 3],
        ],
        pitch,
        roll,
        inflow: [z[uk.inflow()], z[uk.inflow() + 1], z[uk.inflow() + 2]],
        harmonics: (0..uk.modes)
            .map(|j| z[j * uk.per_mode..(j + 1) * uk.per_mode].to_vec())
            .collect(),
        teeter: if uk.teeter > 0 {
            uk.teeter_series(z)
        } else {
            Vec::new()
        },
        velocity: p.velocity(pitch, roll),
        iterations,
        evaluations,
        residual_norm,
        history: Vec::new(),
        thrust_n: avg.aero_hub.force[2],
        power_w: avg.power,
        options: p.options,
        jacobian: None,
    }
}

/// A converged trim, or its refusal when a teetering rotor's teeter leaves the
/// stop-free range `root.teeter_stop_deg` (largest |β(ψ)| over 360 azimuths).
fn within_stops(heli: &Helicopter, sol: TrimSolution) -> Result<TrimSolution, TrimError> {
    let Some(stop) = heli.config.root.teeter_stop_deg else {
        return Ok(sol);
    };
    let amplitude = (0..360)
        .map(|i| sol.teeter_angle((i as f64).to_radians())[0].abs())
        .fold(0.0, f64::max)
        .to_degrees();
    if amplitude > stop {
        return Err(TrimError::TeeterStop {
            amplitude_deg: amplitude,
            stop_deg: stop,
            iterations: sol.iterations,
            evaluations: sol.evaluations,
        });
    }
    Ok(sol)
}

/// Rigid-blade, uniform-inflow estimate: momentum inflow for the weight,
/// θ_0.75 = 6C_T/(σa) + 3λ/2, cyclic and attitudes zero, tail-rotor pitch for
/// the induced + profile torque; blade deflections zero.
fn initial_guess(h: &Helicopter, p: &TrimProblem) -> Vec<f64> {
    let c = &h.config;
    let uk = &p.unknowns;
    let mut z = vec![0.0; uk.len()];
    let nb = c.rotor.blades as f64;
    let weight = (c.fuselage.mass_kg + nb * h.blade.mass()) * h.gravity;
    let tip = h.omega * h.radius;
    let area = PI * h.radius * h.radius;
    let ct = weight / (h.density * area * tip * tip);
    let mu = p.condition.speed_kt * KNOT / tip;
    let flow = DiscFlow { mu, lambda_c: 0.0 };
    let nu = crate::inflow::pitt_peters::steady_inflow([ct, 0.0, 0.0], flow);
    let chord =
        c.blade.station.iter().map(|s| s.chord_m).sum::<f64>() / c.blade.station.len() as f64;
    let sigma = nb * chord / (PI * h.radius);
    let a = 5.7;
    let twist_075 = {
        let st = &c.blade.station;
        crate::model::airframe::interpolate(
            &st.iter().map(|s| s.r).collect::<Vec<_>>(),
            &st.iter().map(|s| s.twist_deg).collect::<Vec<_>>(),
            0.75,
        )
        .to_radians()
    };
    z[uk.inflow()] = nu[0];
    z[uk.inflow() + 2] = nu[2];
    z[uk.controls()] =
        6.0 * ct / (sigma * a) * (1.0 + 1.5 * mu * mu) + 1.5 * (nu[0] + 0.0) - twist_075;
    // torque ≈ thrust·induced + profile; tail-rotor thrust balances it
    let cq = ct * nu[0] + sigma * 0.01 / 8.0 * (1.0 + 4.65 * mu * mu);
    let torque = cq * h.density * area * tip * tip * h.radius;
    let arm = (c.tail_rotor.position_m[0] - c.rotor.hub_position_m[0])
        .abs()
        .max(1.0);
    let t_tr = torque / arm;
    let tr = &c.tail_rotor;
    let tip_tr = tr.omega_rad_s * tr.radius_m;
    let ct_tr = t_tr / (h.density * PI * tr.radius_m * tr.radius_m * tip_tr * tip_tr);
    let m = &h.tail_rotor;
    let lam_tr = (ct_tr / 2.0).sqrt();
    z[uk.controls() + 3] = 6.0 * ct_tr / (m.solidity * m.lift_slope) + 1.5 * lam_tr;
    z
}

/// The trimmed periodic state of the whole model when blade 1 is at ψ:
/// (x, ẋ, u). Blade k takes the reference blade's motion at its own azimuth;
/// the fuselage and inflow are steady.
pub fn periodic_state(
    heli: &Helicopter,
    sol: &TrimSolution,
    psi: f64,
) -> (Vec<f64>, Vec<f64>, [f64; 4]) {
    let lay = &heli.layout;
    let mut x = vec![0.0; lay.n_states()];
    let mut xdot = vec![0.0; lay.n_states()];
    x[0..3].copy_from_slice(&sol.velocity);
    x[6] = sol.roll;
    x[7] = sol.pitch;
    x[9..12].copy_from_slice(&sol.inflow);
    let om = heli.omega;
    for k in 0..lay.n_blades() {
        let psi_k = heli.azimuth(psi, k);
        for j in 0..lay.n_modes() {
            let s = sol.modal(j, psi_k);
            x[lay.blade_position(k, j)] = s[0];
            x[lay.blade_rate(k, j)] = om * s[1];
            xdot[lay.blade_position(k, j)] = om * s[1];
            xdot[lay.blade_rate(k, j)] = om * om * s[2];
        }
    }
    if !sol.teeter.is_empty() {
        set_hub_states(heli, &sol.teeter, psi, &mut x, &mut xdot);
    }
    (x, xdot, sol.controls)
}

/// The hub's states of the periodic state (blade 1 at ψ) from the teeter's
/// harmonic series `teeter` (β1c, β1s, … of [`TrimSolution::teeter`]): a
/// teetering rotor's β, β̇ and β̈; a constant-coefficient equivalent's gimbal the
/// steady tilt that gives the reference blade the teeter's 1/rev, β1c cos ψ +
/// β1s sin ψ = γ_x sin ψ − γ_y cos ψ (its higher harmonics are periodic terms the
/// average drops, docs/model.md §3.9).
pub(crate) fn set_hub_states<S: Scalar>(
    heli: &Helicopter,
    teeter: &[S],
    psi: f64,
    x: &mut [S],
    xdot: &mut [S],
) {
    let lay = &heli.layout;
    let om = heli.omega;
    match lay.hub() {
        crate::model::HubStates::None => {}
        crate::model::HubStates::Teeter => {
            let t = crate::model::StateLayout::TEETER;
            let s = harmonic_series(teeter, psi);
            x[t] = s[0];
            x[t + 1] = s[1] * om;
            xdot[t] = s[1] * om;
            xdot[t + 1] = s[2] * (om * om);
        }
        crate::model::HubStates::Gimbal => {
            x[lay.hub_position(0)] = teeter[2];
            x[lay.hub_position(1)] = -teeter[1];
        }
    }
}
