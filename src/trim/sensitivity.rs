//! Trim sensitivities by the implicit-function theorem: at a converged
//! harmonic-balance trim R(y, p) = 0, dy/dp = −R_y⁻¹ R_p for every design
//! parameter p with one factorization of R_y.
//!
//! * R_y: central differences of the trim equations at the converged y
//!   (a fresh Jacobian; the solver's Broyden estimate is not accurate enough).
//!   The rotor power is differenced alongside, so dP/dp = P_y·dy/dp.
//! * R_p for a blade stiffness: only the reference blade's modal equations
//!   read the stiffness, through the structural loads Φᵀ p_S (Eq. 16-18);
//!   ∂p_S/∂p is the sensitivity load vector (Eq. 26-29 and the EI analogues,
//!   [`structural_parts`]), so R_p is its harmonic-balance projection
//!   (the Galerkin sums on 1, cos nψ, sin nψ of the trim) over the N_ψ trim
//!   azimuths at the trimmed deflection: analytic, no re-evaluation of the
//!   aerodynamics.
//! * R_c for the modal structural damping coefficients c_j = 2ζ_s ω_j: the
//!   modal equation j carries c_j η̇_j, whose projection on cos nψ and sin nψ
//!   is Ω n a_ns and −Ω n a_nc (exact at the trim's N_ψ ≥ 2H + 1).
use super::{
    FlightCondition, TrimBladeInputs, TrimOptions, TrimProblem, TrimSolution, harmonic_series,
};
use crate::ad::Scalar;
use crate::blade::shape::ELEMENT_DOFS;
use crate::blade::structure::{StiffnessProperty, structural_parts};
use crate::independent::Independent;
use crate::model::frames::BodyMotion;
use crate::model::{BladeContribution, Helicopter, ModeEntry, ModelWorkspace};
use faer::Mat;
use faer::linalg::solvers::{PartialPivLu, Solve};
use std::f64::consts::PI;

/// Relative central-difference step of the finite-difference trim Jacobian
/// (the comparator): h_c = STEP·max(|y_c|, 1e-2). Truncation O(h²), rounding
/// ≈ 1e-16/h ≈ 1e-9 of the residual scale; measured against the exact
/// Jacobian it leaves up to 1.6e-6 of a column's scale (UH-60 hover,
/// tests/trim_jacobian.rs).
pub const JACOBIAN_STEP: f64 = 1e-5;

/// Modal-basis changes per dual evaluation of [`TrimEquations::shape_derivatives`].
pub const SHAPE_LANES: usize = 8;

/// Weights of [`TrimEquations::shape_gradients`] per sweep.
pub const SHAPE_SEEDS: usize = 8;

/// What the reference blade's contribution reads at one trim azimuth
/// ([`TrimBladeInputs`]), as values of their own.
struct OwnedBladeInputs<S = f64> {
    psi: f64,
    body: BodyMotion<S>,
    inflow: [S; 3],
    controls: [S; 4],
    eta: Vec<S>,
    eta_d: Vec<S>,
    eta_dd: Vec<S>,
    teeter: [S; 3],
}

impl<S: Scalar> OwnedBladeInputs<S> {
    /// A copy of `input`.
    fn of(input: &TrimBladeInputs<'_, S>) -> Self {
        OwnedBladeInputs {
            psi: input.psi,
            body: *input.body,
            inflow: input.inflow,
            controls: input.controls,
            eta: input.eta.to_vec(),
            eta_d: input.eta_d.to_vec(),
            eta_dd: input.eta_dd.to_vec(),
            teeter: input.teeter,
        }
    }

    /// Every value through `f` (its values, or a lift to constants).
    fn map<T: Scalar>(&self, f: impl Fn(S) -> T + Copy) -> OwnedBladeInputs<T> {
        let b = &self.body;
        let all = |v: &[S]| v.iter().map(|&x| f(x)).collect();
        OwnedBladeInputs {
            psi: self.psi,
            body: BodyMotion {
                attitude: b.attitude.map(|r| r.map(f)),
                velocity: b.velocity.map(f),
                rates: b.rates.map(f),
                velocity_dot: b.velocity_dot.map(f),
                rates_dot: b.rates_dot.map(f),
            },
            inflow: self.inflow.map(f),
            controls: self.controls.map(f),
            eta: all(&self.eta),
            eta_d: all(&self.eta_d),
            eta_dd: all(&self.eta_dd),
            teeter: self.teeter.map(f),
        }
    }

    /// The reference blade's contribution at these inputs on the basis `modes`.
    fn contribution<P: ModeEntry<S>>(
        &self,
        heli: &Helicopter,
        modes: &[Vec<P>],
        ws: &mut ModelWorkspace<S>,
    ) -> BladeContribution<S> {
        heli.blade_contribution_in(
            modes,
            &self.body,
            self.inflow,
            &self.controls,
            self.psi,
            &self.eta,
            &self.eta_d,
            &self.eta_dd,
            self.teeter,
            ws,
        )
    }
}

/// The trim equations of one helicopter and flight condition as a function
/// of the unknown vector y (layout: per mode j the harmonics a0, a1c, a1s,
/// …, aHc, aHs; then ν₀, ν_s, ν_c; θ0, θ1c, θ1s, θ0_TR; pitch, roll).
pub struct TrimEquations<'a> {
    problem: TrimProblem<'a>,
}

/// R_y at a converged trim, factored, with the power gradient P_y.
pub struct TrimJacobian {
    pub jacobian: Mat<f64>,
    /// ∂P/∂y of the total power (W per unit unknown).
    pub power_gradient: Vec<f64>,
    lu: PartialPivLu<f64>,
    /// Residual evaluations spent (finite differences), or dual evaluations
    /// of the reference blade's contribution (exact).
    pub evaluations: usize,
}

impl<'a> TrimEquations<'a> {
    pub fn new(heli: &'a Helicopter, condition: FlightCondition, options: TrimOptions) -> Self {
        TrimEquations {
            problem: TrimProblem::new(heli, condition, options),
        }
    }

    /// Number of unknowns (= equations).
    pub fn len(&self) -> usize {
        self.problem.unknowns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Unknowns per blade mode (2H + 1).
    pub fn per_mode(&self) -> usize {
        self.problem.unknowns.per_mode
    }

    /// Index of ν₀ (then ν_s, ν_c).
    pub fn inflow_index(&self) -> usize {
        self.problem.unknowns.inflow()
    }

    /// Index of θ0 (then θ1c, θ1s, θ0_TR).
    pub fn controls_index(&self) -> usize {
        self.problem.unknowns.controls()
    }

    /// Index of the pitch attitude (then roll).
    pub fn attitude_index(&self) -> usize {
        self.problem.unknowns.attitude()
    }

    /// The unknown vector of a trim solution.
    pub fn unknowns(&self, sol: &TrimSolution) -> Vec<f64> {
        let y = sol.unknowns();
        assert_eq!(y.len(), self.len(), "a trim of this problem's layout");
        y
    }

    /// The trimmed periodic state (x, ẋ, u) of the whole model when blade 1
    /// is at ψ, from the unknowns y in any scalar (with y = [`Self::unknowns`]
    /// in f64 it is [`crate::trim::periodic_state`], bit for bit).
    pub fn periodic_state_of<S: Scalar>(&self, y: &[S], psi: f64) -> (Vec<S>, Vec<S>, [S; 4]) {
        let heli = self.problem.heli;
        let uk = &self.problem.unknowns;
        let lay = &heli.layout;
        let mut x = vec![S::zero(); lay.n_states()];
        let mut xdot = vec![S::zero(); lay.n_states()];
        let (pitch, roll) = (y[uk.attitude()], y[uk.attitude() + 1]);
        x[0..3].copy_from_slice(&self.problem.velocity(pitch, roll));
        x[6] = roll;
        x[7] = pitch;
        x[9..12].copy_from_slice(&y[uk.inflow()..uk.inflow() + 3]);
        let om = heli.omega;
        let np = uk.per_mode;
        for k in 0..lay.n_blades() {
            let psi_k = heli.azimuth(psi, k);
            for j in 0..lay.n_modes() {
                let s = harmonic_series(&y[j * np..(j + 1) * np], psi_k);
                x[lay.blade_position(k, j)] = s[0];
                x[lay.blade_rate(k, j)] = s[1] * om;
                xdot[lay.blade_position(k, j)] = s[1] * om;
                xdot[lay.blade_rate(k, j)] = s[2] * (om * om);
            }
        }
        if uk.teeter > 0 {
            crate::trim::set_hub_states(heli, &uk.teeter_series(y), psi, &mut x, &mut xdot);
        }
        let c = uk.controls();
        (x, xdot, [y[c], y[c + 1], y[c + 2], y[c + 3]])
    }

    /// The trim residual's and the power's derivatives along modal-basis
    /// changes (R_Φ·dΦ, P_Φ·dΦ at fixed unknowns y), exact: the residual in
    /// dual numbers on the basis Φ + Σ_l ε_l dΦ_l, [`SHAPE_LANES`] changes at
    /// a time. `changes[l][j]` is the change of mode j's shape (over the
    /// blade's DOFs). Returns one column of ∂R per change and the power's.
    pub fn shape_derivatives(&self, y: &[f64], changes: &[Vec<Vec<f64>>]) -> (Mat<f64>, Vec<f64>) {
        use crate::ad::Dual;
        const L: usize = SHAPE_LANES;
        let heli = self.problem.heli;
        let n = self.len();
        let mut r_phi = Mat::<f64>::zeros(n, changes.len());
        let mut p_phi = vec![0.0; changes.len()];
        let yl: Vec<Dual<L>> = y.iter().map(|v| Dual::lift(*v)).collect();
        let mut r = vec![Dual::<L>::default(); n];
        let mut ws = heli.workspace::<Dual<L>>();
        for (chunk_index, chunk) in changes.chunks(L).enumerate() {
            let shapes: Vec<&[Vec<f64>]> = chunk.iter().map(|c| c.as_slice()).collect();
            let basis: Vec<Vec<Dual<L>>> = heli.moving_basis(&shapes);
            let avg = self.problem.evaluate_with(&yl, &mut r, |_, input| {
                heli.blade_contribution_in(
                    &basis,
                    input.body,
                    input.inflow,
                    &input.controls,
                    input.psi,
                    input.eta,
                    input.eta_d,
                    input.eta_dd,
                    input.teeter,
                    &mut ws,
                )
            });
            for l in 0..chunk.len() {
                let c = chunk_index * L + l;
                for (row, ri) in r.iter().enumerate() {
                    r_phi[(row, c)] = ri.eps()[l];
                }
                p_phi[c] = avg.power.eps()[l];
            }
        }
        (r_phi, p_phi)
    }

    /// λ_gᵀ R_Φ for each of the `weights` λ_g on the trim residual's rows:
    /// the gradient of λ_gᵀR with respect to the modal basis at y (mode by
    /// mode over the blade's DOFs, flattened), an output's shape term of
    /// the trim adjoint (docs/total-sensitivities.md, "The trim by its
    /// adjoint"). At fixed y the residual reads the basis only through the
    /// reference blade's contribution b_i at each trim azimuth, so one small
    /// recording of the harmonic balance's accumulation, the b_i its inputs,
    /// gives their seeds ∂(λ_gᵀR)/∂b_i, and per azimuth one recording of the
    /// contribution on the taped basis, swept with them, its share. The
    /// same numbers as λ_gᵀ([`Self::shape_derivatives`]) column by column,
    /// to rounding, at a cost set by the weights, not by the changes. The
    /// azimuths' recordings and sweeps (independent) run as `run` chooses,
    /// their shares summed in the azimuths' order: the same numbers however
    /// they run.
    pub fn shape_gradients(
        &self,
        y: &[f64],
        weights: &[Vec<f64>],
        run: &impl crate::independent::Independent,
    ) -> Vec<Vec<f64>> {
        use crate::ad::{Dual, SecondOrderWork, Tape, Taped, kept};
        use crate::model::jacobian::{contribution_outputs, flatten, unflatten};
        const G: usize = SHAPE_SEEDS;
        let heli = self.problem.heli;
        let nm = self.problem.unknowns.modes;
        let outputs = contribution_outputs(nm);
        let n_shapes: usize = heli.modes.iter().map(Vec::len).sum();
        let mut gradients = vec![vec![0.0; n_shapes]; weights.len()];
        if weights.is_empty() {
            return gradients;
        }
        // the accumulation, y constant, each azimuth's contribution an input
        // the tapes and the scratch kept per thread (`ad::kept`)
        let mut accumulation = kept::take::<Tape<0>>();
        let mut azimuths: Vec<OwnedBladeInputs> = Vec::new();
        let mut ws = heli.workspace::<f64>();
        let rows = accumulation.record(|rec| {
            let z: Vec<Taped<0>> = y.iter().map(|&v| Taped::constant(v)).collect();
            let mut r = vec![Taped::<0>::zero(); self.len()];
            self.problem.evaluate_with(&z, &mut r, |_, input| {
                let a = OwnedBladeInputs::of(input).map(Scalar::value);
                let b = a.contribution(heli, &heli.modes, &mut ws);
                azimuths.push(a);
                let mut flat = vec![0.0; outputs];
                flatten(&b, nm, &mut flat);
                let inputs: Vec<Taped<0>> = flat
                    .iter()
                    .map(|&v| rec.variable(Dual::new(v, [])))
                    .collect();
                unflatten(&inputs, nm)
            });
            r
        });
        let mut work = kept::take::<SecondOrderWork<0, G>>();
        let groups: Vec<&[Vec<f64>]> = weights.chunks(G).collect();
        // ∂(λ_gᵀR)/∂b_i: per group, per seed, the azimuths' outputs in turn
        let contribution_seeds: Vec<Vec<Vec<f64>>> = groups
            .iter()
            .map(|group| {
                let seeds: Vec<(Taped<0>, [f64; G])> = rows
                    .iter()
                    .enumerate()
                    .map(|(row, &v)| {
                        (
                            v,
                            std::array::from_fn(|g| group.get(g).map_or(0.0, |w| w[row])),
                        )
                    })
                    .collect();
                accumulation.gradients(&seeds, &mut work);
                (0..group.len())
                    .map(|g| work.input_adjoints(g).to_vec())
                    .collect()
            })
            .collect();
        kept::keep(accumulation);
        kept::keep(work);
        // each azimuth's contribution on the taped basis, swept with its
        // seeds: its share of every weight's gradient
        let shares = run.map(azimuths.len(), |i| {
            let a = &azimuths[i];
            let mut tape = kept::take::<Tape<0>>();
            let mut work = kept::take::<SecondOrderWork<0, G>>();
            let mut tws = heli.workspace::<Taped<0>>();
            let mut share = vec![Vec::new(); weights.len()];
            let flat = tape.record(|rec| {
                let basis: Vec<Vec<Taped<0>>> = heli
                    .modes
                    .iter()
                    .map(|phi| {
                        phi.iter()
                            .map(|&v| rec.variable(Dual::new(v, [])))
                            .collect()
                    })
                    .collect();
                let b = a.map(Taped::constant).contribution(heli, &basis, &mut tws);
                let mut flat = vec![Taped::<0>::zero(); outputs];
                flatten(&b, nm, &mut flat);
                flat
            });
            for (k, group) in groups.iter().enumerate() {
                let seeds: Vec<(Taped<0>, [f64; G])> = flat
                    .iter()
                    .enumerate()
                    .map(|(o, &v)| {
                        let s = &contribution_seeds[k];
                        (
                            v,
                            std::array::from_fn(|g| s.get(g).map_or(0.0, |s| s[i * outputs + o])),
                        )
                    })
                    .collect();
                tape.gradients(&seeds, &mut work);
                for g in 0..group.len() {
                    share[k * G + g] = work.input_adjoints(g).to_vec();
                }
            }
            kept::keep(tape);
            kept::keep(work);
            share
        });
        for share in shares {
            for (out, s) in gradients.iter_mut().zip(share) {
                out.iter_mut().zip(&s).for_each(|(o, a)| *o += a);
            }
        }
        gradients
    }

    /// R(y) into `r`; returns the total power at y.
    pub fn residual(&self, y: &[f64], r: &mut [f64]) -> f64 {
        let mut ws = self.problem.heli.workspace();
        self.problem.residual_and_power(y, &mut ws, r)
    }

    /// The periodic solution described by y (velocity, thrust and power
    /// evaluated there; iteration counts zero).
    pub fn solution(&self, y: &[f64]) -> TrimSolution {
        let mut ws = self.problem.heli.workspace();
        let mut r = vec![0.0; self.len()];
        let norm = {
            self.problem.residual(y, &mut ws, &mut r);
            r.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
        };
        super::solution(&self.problem, y, 0, 0, norm, &mut ws)
    }

    /// R_y and P_y at y, exact (dual numbers, [`TrimProblem::exact_jacobian`]), factored.
    pub fn jacobian(&self, y: &[f64]) -> TrimJacobian {
        let (jac, power_gradient, evaluations) = self.problem.exact_jacobian(y);
        let lu = jac.partial_piv_lu();
        TrimJacobian {
            jacobian: jac,
            power_gradient,
            lu,
            evaluations,
        }
    }

    /// R_y and P_y by central differences at y, factored, with the relative
    /// step `step` (h_c = step·max(|y_c|, 1e-2); [`JACOBIAN_STEP`] the former
    /// default), the columns (independent) run by `run`: the comparator of
    /// [`Self::jacobian`].
    pub fn jacobian_finite_difference(
        &self,
        y: &[f64],
        step: f64,
        run: &impl Independent,
    ) -> TrimJacobian {
        let n = self.len();
        let columns = run.map(n, |c| {
            let mut ws = self.problem.heli.workspace();
            let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
            let mut z = y.to_vec();
            let h = step * y[c].abs().max(1e-2);
            z[c] = y[c] + h;
            let pp = self.problem.residual_and_power(&z, &mut ws, &mut rp);
            z[c] = y[c] - h;
            let pm = self.problem.residual_and_power(&z, &mut ws, &mut rm);
            let column: Vec<f64> = (0..n).map(|i| (rp[i] - rm[i]) / (2.0 * h)).collect();
            (column, (pp - pm) / (2.0 * h))
        });
        let jac = Mat::<f64>::from_fn(n, n, |i, c| columns[c].0[i]);
        let power_gradient: Vec<f64> = columns.iter().map(|c| c.1).collect();
        let lu = jac.partial_piv_lu();
        TrimJacobian {
            jacobian: jac,
            power_gradient,
            lu,
            evaluations: 2 * n,
        }
    }

    /// ∂R/∂p_e of every element stiffness: column (property index in
    /// `StiffnessProperty::ALL`)·N_E + element (0-based), the harmonic-balance
    /// projection of Φ_eᵀ ∂p_Se/∂p_e at the deflection and pitch of y.
    pub fn stiffness_derivatives(&self, y: &[f64]) -> Mat<f64> {
        let heli = self.problem.heli;
        let uk = &self.problem.unknowns;
        let (nm, np) = (uk.modes, uk.per_mode);
        let n_el = heli.blade.elements.len();
        let n_psi = self.problem.options.azimuths;
        let harmonics = self.problem.options.harmonics;
        let c0 = uk.controls();
        // the modal rows of R are scaled (TrimProblem::residual)
        let scale = self.problem.modal_scale();
        let phi_el: Vec<[Vec<f64>; ELEMENT_DOFS]> = (0..n_el)
            .map(|e| {
                let dofs = heli.blade.element_dofs(e);
                std::array::from_fn(|d| heli.modes.iter().map(|m| m[dofs[d]]).collect())
            })
            .collect();
        let mut out = Mat::<f64>::zeros(uk.len(), 3 * n_el);
        let mut eta = vec![0.0; nm];
        for i in 0..n_psi {
            let psi = 2.0 * PI * i as f64 / n_psi as f64;
            for (j, e) in eta.iter_mut().enumerate() {
                *e = harmonic_series(&y[j * np..(j + 1) * np], psi)[0];
            }
            let (s, c) = psi.sin_cos();
            let theta = y[c0] + y[c0 + 1] * c + y[c0 + 2] * s;
            for (el, phi) in phi_el.iter().enumerate() {
                let q: [f64; ELEMENT_DOFS] =
                    std::array::from_fn(|d| phi[d].iter().zip(&eta).map(|(p, x)| p * x).sum());
                let parts = structural_parts(&heli.blade.elements[el], &q, theta);
                for (pi, prop) in StiffnessProperty::ALL.iter().enumerate() {
                    let part = parts.part(*prop);
                    let col = out.col_as_slice_mut(pi * n_el + el);
                    for j in 0..nm {
                        let modal: f64 =
                            scale * (0..ELEMENT_DOFS).map(|d| phi[d][j] * part[d]).sum::<f64>();
                        project(&mut col[j * np..(j + 1) * np], modal, psi, n_psi, harmonics);
                    }
                }
            }
        }
        out
    }

    /// ∂R/∂c_j of the modal damping coefficients c_j (column j).
    pub fn damping_derivatives(&self, y: &[f64]) -> Mat<f64> {
        let uk = &self.problem.unknowns;
        let (nm, np) = (uk.modes, uk.per_mode);
        let om = self.problem.heli.omega;
        // the modal rows of R are scaled (TrimProblem::residual)
        let om = om * self.problem.modal_scale();
        let mut out = Mat::<f64>::zeros(uk.len(), nm);
        for j in 0..nm {
            let a = &y[j * np..(j + 1) * np];
            for n in 1..=self.problem.options.harmonics {
                let nf = n as f64;
                // η̇ = Ω Σ n (−a_nc sin nψ + a_ns cos nψ)
                out[(j * np + 2 * n - 1, j)] = om * nf * a[2 * n];
                out[(j * np + 2 * n, j)] = -om * nf * a[2 * n - 1];
            }
        }
        out
    }
}

/// Adds the harmonic-balance projection of a modal load sample at ψ to the
/// rows of one mode (mean, 2·mean·cos nψ, 2·mean·sin nψ), as the trim residual does.
fn project(rows: &mut [f64], q: f64, psi: f64, n_psi: usize, harmonics: usize) {
    let q = q / n_psi as f64;
    rows[0] += q;
    for n in 1..=harmonics {
        let (s, c) = (n as f64 * psi).sin_cos();
        rows[2 * n - 1] += 2.0 * q * c;
        rows[2 * n] += 2.0 * q * s;
    }
}

impl TrimJacobian {
    /// dy/dp = −R_y⁻¹ R_p for every column of `r_p`.
    pub fn sensitivities(&self, r_p: &Mat<f64>) -> Mat<f64> {
        self.lu.solve(r_p) * -1.0
    }

    /// λ = −R_y⁻ᵀ g for every column g of `gradients` (∇_y of an output):
    /// the trim adjoints, λᵀ R_p = g · dy/dp for every R_p.
    pub fn adjoints(&self, gradients: &Mat<f64>) -> Mat<f64> {
        self.lu.solve_transpose(gradients) * -1.0
    }

    /// dP/dp = P_y·dy/dp for every column of `d_unknowns` (the power does not
    /// read the stiffness directly: the structural loads are internal to the blade).
    pub fn power_sensitivities(&self, d_unknowns: &Mat<f64>) -> Vec<f64> {
        (0..d_unknowns.ncols())
            .map(|k| {
                d_unknowns
                    .col_as_slice(k)
                    .iter()
                    .zip(&self.power_gradient)
                    .map(|(a, b)| a * b)
                    .sum()
            })
            .collect()
    }
}
