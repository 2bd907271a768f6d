//! Design sensitivities of the linear model, its poles and its ADS-33 metrics
//! with respect to the torsion, flap and lag stiffness of every blade element
//! (paper Eq. 10-12, 16-18, 26-29; docs/model.md §6.3).
//!
//! **Semi-analytical** ([`SemiAnalytical`]). With trim and modes frozen, only
//! the blade structural loads depend on a stiffness p (Eq. 16), and for the
//! stiffness of element i only element i's load vector does (Eq. 18). So
//! Δ = ∂f/∂p is, in the rows of blade k's modal equations, Φ_iᵀ ∂p_Si/∂p with
//! ∂p_Si/∂p the sensitivity load vector (Eq. 26-29 and the EI analogues,
//! [`crate::blade::structure::structural_parts`]) at the trimmed deflection of
//! blade k; ∂Δ/∂x is Φ_iᵀ (∂²p_Si/∂p∂q) Φ_i in blade k's position columns
//! ([`crate::blade::structure::structural_tangent_parts`], analytic) and ∂Δ/∂u
//! the derivative of ∂p_Si/∂p in the control pitch θ_G, times
//! (1, cos ψ_k, sin ψ_k) for θ0, θ1c, θ1s. Since θ_G enters the strain energy
//! only through θ₁ = θ_G + φ and the element's φ shape functions sum to one,
//! ∂/∂θ_G = the sum of the Jacobian's φ columns: exact, no extra evaluation.
//! ∂(∂f/∂ẋ)/∂p = 0 (stiffness does not enter the mass matrix), so Eq. 10-11
//! reduce to ∂A/∂p = −(∂f/∂ẋ)⁻¹ ∂Δ/∂x, ∂B/∂p = −(∂f/∂ẋ)⁻¹ ∂Δ/∂u at each
//! azimuth, reusing the baseline's factorization of ∂f/∂ẋ. The multiblade
//! transform and the azimuth average (Eq. 13-14) are linear, so
//!
//! ```text
//! ∂A_nr/∂p = Σ_{ψ,k} G_{ψk} S_{ψk} R_{ψk},   ∂B_nr/∂p = Σ_{ψ,k} G_{ψk} s_{ψk} c_{ψk}ᵀ
//! G_{ψk} = −(1/N_ψ) 𝒯⁻¹(ψ) (∂f/∂ẋ)⁻¹(ψ) E_k     (n × N_m, once per baseline)
//! R_{ψk} = rows of 𝒯(ψ) for blade k's positions (N_m × multiblade positions)
//! S_{ψk} = Φ_iᵀ (∂²p_Si/∂p∂q) Φ_i,  s_{ψk} = Φ_iᵀ ∂²p_Si/∂p∂θ_G  (per parameter)
//! ```
//!
//! E_k selecting blade k's modal-equation rows, c_{ψk} = (1, cos ψ_k, sin ψ_k, 0);
//! the closed loop A + BK gives ∂A_cl = ∂A + ∂B K. No residual evaluation and
//! no factorization per parameter.
//!
//! **Outputs, not matrices.** A pole derivative dλ = wᴴ ∂A_cl v (left and
//! right eigenvectors) and a frequency-response derivative
//! ∂G = yᵀ ∂A_cl x + yᵀ ∂B e_in (Eq. 3, resolvent vectors x, y at the few
//! frequencies the metrics depend on) are bilinear forms in these sums, so
//! each is a fixed weight vector against the stacked element data (S, s) of a
//! parameter ([`SemiAnalytical`]): the weights are formed once per baseline,
//! and every output of every parameter is one matrix product; ∂A_nr/∂p
//! itself is never formed (it is available, [`SemiAnalytical::state_space_derivative`],
//! and a test checks the two paths agree). Metric derivatives then follow
//! from the ∂G samples (Eq. 3-6, [`crate::hq::HqSensitivityContext`]).
//!
//! **Parameters** ([`DesignParameter`]): element e (1-based) changes that
//! element's property; element 0 is the paper's spanwise-uniform change, a
//! constant increment of the property along the whole span whose size is
//! measured by its value at 75 % radius (paper: "+10 % GJ" = +0.1·GJ(0.75R)
//! everywhere). By the chain rule its derivative is the sum of the element
//! derivatives. Relative derivatives (`_rel`) are p·∂/∂p with p the element's
//! value, or the 75 %-radius value for element 0. A span of elements a…b
//! ([`DesignParameter::span`]) is the same relative change of the property on
//! each of them, p_e → p_e(1 + ε): a station multiplier's derivative, one
//! direction where its elements would be b − a + 1; its `_rel` derivative is
//! Σ_e p_e ∂/∂p_e, the sum of its elements' (p is the first element's value,
//! the others moving in proportion).
//!
//! **Comparators** ([`finite_difference`]): `fd_no_retrim` (same trim, same
//! modes, re-linearized with the perturbed stiffness) and `fd_retrim` (new
//! modes, new trim, new linearization), central differences with relative
//! steps.
pub mod adjoint;
pub mod direction;
pub mod finite_difference;
pub mod outputs;
pub mod total;

use crate::blade::Blade;
use crate::blade::shape::ELEMENT_DOFS;
use crate::blade::structure::{StiffnessProperty, projected_tangent_parts, structural_parts};
use crate::linear::layout::StateLayout;
use crate::linear::linearize::LinearModel;
use crate::linear::multiblade::{blade_transform, state_transform_inverse};
use crate::model::Helicopter;
use crate::trim::{TrimSolution, periodic_state};
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, Par};

/// One design parameter: a stiffness property of one element (`element` ≥ 1,
/// 1-based from the root), of a span of elements `element`…`last` (the same
/// relative change on each), or of the whole blade (`element` = 0, uniform
/// increment, see the module header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DesignParameter {
    pub property: StiffnessProperty,
    pub element: usize,
    /// The span's last element (`element` itself for one element or 0).
    pub last: usize,
}

impl DesignParameter {
    pub fn new(property: StiffnessProperty, element: usize) -> Self {
        DesignParameter {
            property,
            element,
            last: element,
        }
    }

    /// The same relative change of `property` on elements `first`…`last`
    /// (1-based, `first` ≤ `last`; one element when equal).
    pub fn span(property: StiffnessProperty, first: usize, last: usize) -> Self {
        debug_assert!(1 <= first && first <= last);
        DesignParameter {
            property,
            element: first,
            last,
        }
    }

    /// Whether the parameter moves more than one element in proportion.
    pub fn is_span(&self) -> bool {
        self.last > self.element
    }

    /// The parameter's SI value p on `blade` (the reference of `_rel` values
    /// and of relative steps): element e's property (a span's first element),
    /// or for element 0 the property of the element containing 75 % radius.
    pub fn value(&self, blade: &Blade) -> f64 {
        let e = match self.element {
            0 => element_at(blade, 0.75 * blade.radius),
            e => e - 1,
        };
        self.property.value(&blade.elements[e])
    }

    /// ∂p_e/∂p for every element e (0-based) the parameter moves: 1 for the
    /// uniform change and one element, p_e/p on a span.
    pub fn weights(&self, blade: &Blade) -> Vec<(usize, f64)> {
        match self.element {
            0 => (0..blade.elements.len()).map(|e| (e, 1.0)).collect(),
            e if self.is_span() => {
                let p = self.value(blade);
                (e - 1..self.last)
                    .map(|i| (i, self.property.value(&blade.elements[i]) / p))
                    .collect()
            }
            e => vec![(e - 1, 1.0)],
        }
    }

    /// The blade with the parameter changed by Δp = `relative_step`·p.
    pub fn perturbed(&self, blade: &Blade, relative_step: f64) -> Blade {
        let dp = relative_step * self.value(blade);
        let mut out = blade.clone();
        for (e, w) in self.weights(blade) {
            let el = &mut out.elements[e];
            let v = match self.property {
                StiffnessProperty::Gj => &mut el.gj,
                StiffnessProperty::EiFlap => &mut el.ei_flap,
                StiffnessProperty::EiLag => &mut el.ei_lag,
            };
            *v += w * dp;
        }
        out
    }

    /// Whether the parameter exists on a blade of `n_elements` elements.
    pub fn is_valid(&self, n_elements: usize) -> bool {
        self.element <= n_elements && self.last <= n_elements && self.element <= self.last
    }
}

/// The element (0-based) containing radius x (the last one beyond the tip).
pub fn element_at(blade: &Blade, x: f64) -> usize {
    blade
        .elements
        .iter()
        .position(|e| x < e.x_start + e.length)
        .unwrap_or(blade.elements.len() - 1)
}

/// ∂A/∂p and ∂B/∂p of the averaged non-rotating model (closed loop).
#[derive(Debug, Clone)]
pub struct StateSpaceDerivative {
    pub d_a: Mat<f64>,
    pub d_b: Mat<f64>,
}

/// How ∂Δ/∂x (the Jacobian of the sensitivity load vector) is evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadJacobian {
    /// The analytic Jacobian ∂²p_Si/∂p∂q (default).
    Analytic,
    /// Central differences of element i's sensitivity load vector in each
    /// element DOF with this step (m or rad; the paper's "semi-analytical"
    /// variant, a finite difference of element i's loads only).
    CentralDifference { step: f64 },
}

/// The baseline data every semi-analytical sensitivity reuses (module header).
///
/// The blade-k quantities S, s depend on blade k's azimuth ψ_k only (every
/// blade follows the same periodic trim), so the (ψ, k) pairs are grouped by
/// blade azimuth β: with N_ψ a multiple of N_b there are N_ψ distinct β, not
/// N_ψ·N_b. Per β the pairs' G ⊗ T_b rows are pre-summed:
/// H_c = Σ_{pairs at β} G_{ψk} T_b(ψ)[k, c] (n × N_m per β and component c),
/// so that per parameter ∂A_nr[:, (l, c)] = Σ_β (H_c S_β)[:, l] and
/// ∂B_nr = Σ_β Ĝ_β s_β w_βᵀ with Ĝ = Σ_{pairs at β} G_{ψk} = H_0 (the
/// collective row of T_b is 1) and w_β = (1, cos β, sin β, 0).
///
/// **Every output is bilinear in the element data.** A pole derivative
/// dλ = wᴴ ∂A_cl v and a frequency-response derivative
/// ∂G = yᵀ ∂A_cl x + g·yᵀ ∂B e_in (Eq. 3) are both of the form
/// d = aᵀ ∂A_cl b + g·aᵀ ∂B e_in, and by the sums above
///
/// ```text
/// d = Σ_β [ Σ_{j,l} M_β[j, l] S_β[j, l] + Σ_j m_β[j] s_β[j] ]
/// M_β[j, l] = Σ_c (aᵀH_c)[β j] b_(l, c)
/// m_β[j]    = (aᵀH_0)[β j] (w_β·K b + g w_β[in])
/// ```
///
/// with b_(l, c) the multiblade position (l, c) of b. So each output is one
/// weight vector (M, m) per baseline, and the derivatives of every output for
/// every parameter are one product of the stacked weights with the
/// parameters' stacked element data L_p = Σ_e (∂p_e/∂p)(S_β, s_β)_e
/// ([`Self::all_derivatives`]): per parameter and output a few hundred
/// multiply-adds, no n × n work.
pub struct SemiAnalytical {
    layout: StateLayout,
    n_elements: usize,
    /// Distinct blade azimuths β.
    n_beta: usize,
    /// [H_0 | … | H_{N_b−1}]: n × (N_b·n_beta·N_m), H_c in columns c·n_beta·N_m + β·N_m + j.
    propagators: Mat<f64>,
    /// cos β, sin β.
    trig: Vec<(f64, f64)>,
    /// L: column (property index)·N_E + element holds, for every β, S_β
    /// (N_m × N_m, row-major) then s_β (N_m).
    loads: Mat<f64>,
    /// Feedback K (controls × states).
    feedback: Mat<f64>,
    /// Property values per element (for `_rel`).
    blade: Blade,
}

/// Outputs whose weights are formed together in [`SemiAnalytical::all_derivatives`]
/// (small working matrices: fresh large allocations cost page faults).
const OUTPUT_CHUNK: usize = 16;

/// Position of property p in `StiffnessProperty::ALL`.
fn property_index(p: StiffnessProperty) -> usize {
    StiffnessProperty::ALL
        .iter()
        .position(|x| *x == p)
        .expect("property in ALL")
}

/// w_β[ctrl] = (1, cos β, sin β, 0): how a blade pitch change at blade
/// azimuth β enters the multiblade controls (θ0, θ1c, θ1s, θ0_TR).
fn control_weight(ctrl: usize, (cos_beta, sin_beta): (f64, f64)) -> f64 {
    match ctrl {
        0 => 1.0,
        1 => cos_beta,
        2 => sin_beta,
        _ => 0.0,
    }
}

/// One output d = aᵀ ∂A_cl b + g·aᵀ ∂B e_in (see [`SemiAnalytical`]): real
/// and imaginary parts of a and b (None: zero) and the direct input term.
#[derive(Clone, Copy)]
struct BilinearOutput<'a> {
    a_re: &'a [f64],
    /// Im a, negated when `conjugate_a` (a = conj(w) for a pole).
    a_im: Option<&'a [f64]>,
    conjugate_a: bool,
    b_re: &'a [f64],
    b_im: Option<&'a [f64]>,
    input: Option<(usize, f64)>,
}

impl SemiAnalytical {
    /// Prepares the sensitivities of the baseline `heli` trimmed at `sol` and
    /// linearized into `lin` (its kept factorizations of ∂f/∂ẋ are reused).
    pub fn new(heli: &Helicopter, sol: &TrimSolution, lin: &LinearModel) -> Self {
        Self::with_load_jacobian(heli, sol, lin, LoadJacobian::Analytic)
    }

    /// As [`SemiAnalytical::new`] with a choice of ∂Δ/∂x evaluation.
    pub fn with_load_jacobian(
        heli: &Helicopter,
        sol: &TrimSolution,
        lin: &LinearModel,
        jacobian: LoadJacobian,
    ) -> Self {
        let lay = &heli.layout;
        let n = lay.n_states();
        let nb = lay.n_blades();
        let nm = lay.n_modes();
        let rot = &lin.rotating;
        let n_az = rot.azimuths.len();
        let n_el = heli.blade.elements.len();
        let two_pi = 2.0 * std::f64::consts::PI;
        // distinct blade azimuths
        let mut betas: Vec<f64> = Vec::new();
        let mut beta_of = vec![0usize; n_az * nb];
        for (a, &psi) in rot.azimuths.iter().enumerate() {
            for k in 0..nb {
                let b = heli.azimuth(psi, k).rem_euclid(two_pi);
                let found = betas.iter().position(|x| {
                    let d = (x - b).abs();
                    d < 1e-9 || (two_pi - d) < 1e-9
                });
                beta_of[a * nb + k] = found.unwrap_or_else(|| {
                    betas.push(b);
                    betas.len() - 1
                });
            }
        }
        let n_beta = betas.len();
        let width = n_beta * nm;
        let mut propagators = Mat::<f64>::zeros(n, nb * width);
        // blade-modal rows of the residual as right-hand sides
        let mut e = Mat::<f64>::zeros(n, nb * nm);
        for k in 0..nb {
            for j in 0..nm {
                e[(lay.blade_rate(k, j), k * nm + j)] = 1.0;
            }
        }
        let mut blade_state: Vec<Option<(Vec<f64>, f64)>> = vec![None; n_beta];
        let mut left = Mat::<f64>::zeros(n, nb * nm);
        let mut solved_at: Vec<Option<Mat<f64>>> = (0..n_az).map(|_| None).collect();
        for (a, &psi) in rot.azimuths.iter().enumerate() {
            // (∂f/∂ẋ)⁻¹ E: solved at the differenced azimuths; at a relabelled
            // one J_i = P J_r Pᵀ gives J_i⁻¹E[:, (k, j)] = P (J_r⁻¹E)[:, (k + s, j)]
            let solved = match rot.relabelled.get(a).and_then(|r| r.as_ref()) {
                Some((r, sigma)) if solved_at[*r].is_some() => {
                    let base = solved_at[*r].as_ref().expect("checked");
                    let col_of = |c: usize| {
                        let (k, j) = (c / nm, c % nm);
                        let shifted = lay.blade_rate(k, j);
                        // σ maps blade k's rate to blade (k + s)'s
                        let target = sigma[shifted] - lay.blade_rate(0, 0);
                        let (k2, j2) = (target / nm, target % nm);
                        debug_assert_eq!(j2, j);
                        k2 * nm + j2
                    };
                    Mat::from_fn(n, nb * nm, |row, c| base[(sigma[row], col_of(c))])
                }
                _ => rot.df_dxdot[a].solve(&e),
            };
            // G_{ψk} = −(1/N_ψ) 𝒯⁻¹ (∂f/∂ẋ)⁻¹ E_k, all blades at once
            let t_inv = state_transform_inverse(psi, heli.omega, lay);
            matmul(
                left.as_mut(),
                Accum::Replace,
                t_inv.as_ref(),
                solved.as_ref(),
                -1.0 / n_az as f64,
                Par::Seq,
            );
            if rot.relabelled.get(a).is_none_or(|r| r.is_none()) {
                solved_at[a] = Some(solved);
            }
            let t_b = blade_transform(psi, nb);
            let (x0, _, u0) = periodic_state(heli, sol, psi);
            for k in 0..nb {
                let beta = beta_of[a * nb + k];
                debug_assert_eq!(t_b[(k, 0)], 1.0, "collective row of T_b");
                for j in 0..nm {
                    let col = beta * nm + j;
                    let g = left.col_as_slice(k * nm + j);
                    for c in 0..nb {
                        let f = t_b[(k, c)];
                        let h = propagators.col_as_slice_mut(c * width + col);
                        h.iter_mut().zip(g).for_each(|(h, g)| *h += f * g);
                    }
                }
                if blade_state[beta].is_none() {
                    let psi_k = heli.azimuth(psi, k);
                    let (sn, cs) = psi_k.sin_cos();
                    let theta = u0[0] + u0[1] * cs + u0[2] * sn;
                    let eta: Vec<f64> = (0..nm).map(|j| x0[lay.blade_position(k, j)]).collect();
                    blade_state[beta] = Some((eta, theta));
                }
            }
        }
        // element restrictions of the mode shapes: phi_el[e][d][j]
        let phi_el: Vec<[Vec<f64>; ELEMENT_DOFS]> = (0..n_el)
            .map(|e| {
                let dofs = heli.blade.element_dofs(e);
                std::array::from_fn(|d| heli.modes.iter().map(|m| m[dofs[d]]).collect())
            })
            .collect();
        let stride = nm * nm + nm;
        let mut loads = Mat::<f64>::zeros(n_beta * stride, 3 * n_el);
        let mut data: [Vec<f64>; 3] = Default::default();
        for (beta, st) in blade_state.iter().enumerate() {
            let (eta, theta) = st.as_ref().expect("every blade azimuth visited");
            for (el, phi) in phi_el.iter().enumerate() {
                let q: [f64; ELEMENT_DOFS] =
                    std::array::from_fn(|d| phi[d].iter().zip(eta).map(|(p, x)| p * x).sum());
                let element = &heli.blade.elements[el];
                match jacobian {
                    LoadJacobian::Analytic => {
                        projected_tangent_parts(element, &q, *theta, phi, &mut data)
                    }
                    LoadJacobian::CentralDifference { step } => {
                        data = project_central_difference(element, &q, *theta, phi, step)
                    }
                }
                for (pi, d) in data.iter().enumerate() {
                    loads.col_as_slice_mut(pi * n_el + el)[beta * stride..(beta + 1) * stride]
                        .copy_from_slice(d);
                }
            }
        }
        SemiAnalytical {
            layout: lay.clone(),
            n_elements: n_el,
            n_beta,
            propagators,
            trig: betas.iter().map(|b| (b.cos(), b.sin())).collect(),
            loads,
            feedback: lin.feedback.clone(),
            blade: heli.blade.clone(),
        }
    }

    /// Number of blade elements N_E.
    pub fn n_elements(&self) -> usize {
        self.n_elements
    }

    /// The baseline blade (parameter values for `_rel`).
    pub fn blade(&self) -> &Blade {
        &self.blade
    }

    /// L_p = Σ_e (∂p_e/∂p) L_e: the stacked element data of a parameter.
    fn parameter_loads(&self, param: &DesignParameter) -> Vec<f64> {
        let pi = property_index(param.property);
        let mut out = vec![0.0; self.loads.nrows()];
        for (e, w) in param.weights(&self.blade) {
            let col = self.loads.col_as_slice(pi * self.n_elements + e);
            out.iter_mut().zip(col).for_each(|(o, x)| *o += w * x);
        }
        out
    }

    /// ∂A_nr/∂p and ∂B_nr/∂p (closed loop) of one parameter, explicitly
    /// (n × n and n × controls). The derivatives of the poles and metrics do
    /// not form them ([`Self::all_derivatives`]); this is the direct form of
    /// the same sums, for tests, extrapolated models and users.
    pub fn state_space_derivative(&self, param: DesignParameter) -> StateSpaceDerivative {
        let lay = &self.layout;
        let n = lay.n_states();
        let nm = lay.n_modes();
        let nb = lay.n_blades();
        let m = lay.n_controls();
        let width = self.n_beta * nm;
        let stride = nm * nm + nm;
        let data = self.parameter_loads(&param);
        // stacked S_β (n_beta·N_m × N_m) and s_β w_βᵀ (n_beta·N_m × controls)
        let mut s_stack = Mat::<f64>::zeros(width, nm);
        let mut u_stack = Mat::<f64>::zeros(width, m);
        for beta in 0..self.n_beta {
            let d = &data[beta * stride..(beta + 1) * stride];
            for j in 0..nm {
                let row = beta * nm + j;
                for l in 0..nm {
                    s_stack[(row, l)] = d[j * nm + l];
                }
                for ctrl in 0..m {
                    u_stack[(row, ctrl)] = d[nm * nm + j] * control_weight(ctrl, self.trig[beta]);
                }
            }
        }
        let mut d_a = Mat::<f64>::zeros(n, n);
        for comp in 0..nb {
            let h_c = self.propagators.subcols(comp * width, width);
            let z = h_c * &s_stack;
            for l in 0..nm {
                d_a.col_mut(lay.multiblade_position(l, comp))
                    .copy_from(z.col(l));
            }
        }
        let d_b = self.propagators.subcols(0, width) * &u_stack;
        // closed loop: ∂(A + BK) = ∂A + ∂B K
        matmul(
            d_a.as_mut(),
            Accum::Add,
            d_b.as_ref(),
            self.feedback.as_ref(),
            1.0,
            Par::Seq,
        );
        StateSpaceDerivative { d_a, d_b }
    }

    /// The weights (M_β, m_β) of a chunk of outputs (struct docs) as a
    /// 2·len × (rows of L) matrix: Re in row r, Im in row len + r. The outputs
    /// run along the contiguous dimension, so every step below is a vector
    /// operation over the chunk.
    fn output_weights(&self, outputs: &[BilinearOutput<'_>]) -> Mat<f64> {
        let lay = &self.layout;
        let n = lay.n_states();
        let nm = lay.n_modes();
        let nb = lay.n_blades();
        let m = lay.n_controls();
        let width = self.n_beta * nm;
        let stride = nm * nm + nm;
        let len = outputs.len();
        // a and b (n × 2·len: Re | Im)
        let mut a = Mat::<f64>::zeros(n, 2 * len);
        let mut b = Mat::<f64>::zeros(n, 2 * len);
        for (r, o) in outputs.iter().enumerate() {
            a.col_as_slice_mut(r).copy_from_slice(o.a_re);
            b.col_as_slice_mut(r).copy_from_slice(o.b_re);
            if let Some(im) = o.a_im {
                let sign = if o.conjugate_a { -1.0 } else { 1.0 };
                a.col_as_slice_mut(len + r)
                    .iter_mut()
                    .zip(im)
                    .for_each(|(x, y)| *x = sign * y);
            }
            if let Some(im) = o.b_im {
                b.col_as_slice_mut(len + r).copy_from_slice(im);
            }
        }
        // aᵀ[H_0 … H_{N_b−1}] (2·len × N_b·width), b at the multiblade positions
        // (2·len × N_m·N_b) and (K b)ᵀ (2·len × controls)
        let ah = a.transpose() * &self.propagators;
        let mut b_pos = Mat::<f64>::zeros(2 * len, nm * nb);
        for l in 0..nm {
            for c in 0..nb {
                let i = lay.multiblade_position(l, c);
                let col = b_pos.col_as_slice_mut(l * nb + c);
                for (r, x) in col.iter_mut().enumerate() {
                    *x = b[(i, r)];
                }
            }
        }
        let kb = b.transpose() * self.feedback.transpose();
        let mut out = Mat::<f64>::zeros(2 * len, self.loads.nrows());
        let mut coupling = (vec![0.0; len], vec![0.0; len]);
        for (beta, &trig) in self.trig.iter().enumerate() {
            // w_β·K b + g w_β[in]
            coupling.0.iter_mut().for_each(|x| *x = 0.0);
            coupling.1.iter_mut().for_each(|x| *x = 0.0);
            for ctrl in 0..m {
                let wc = control_weight(ctrl, trig);
                if wc == 0.0 {
                    continue;
                }
                let (re, im) = kb.col_as_slice(ctrl).split_at(len);
                coupling
                    .0
                    .iter_mut()
                    .zip(re)
                    .for_each(|(x, y)| *x += wc * y);
                coupling
                    .1
                    .iter_mut()
                    .zip(im)
                    .for_each(|(x, y)| *x += wc * y);
            }
            for (r, o) in outputs.iter().enumerate() {
                if let Some((i, g)) = o.input {
                    coupling.0[r] += g * control_weight(i, trig);
                }
            }
            let base = beta * stride;
            for j in 0..nm {
                let col = beta * nm + j;
                // M_β[j, l] = Σ_c (aᵀH_c)[β j] b_(l, c)
                for l in 0..nm {
                    let (w_re, w_im) = out.col_as_slice_mut(base + j * nm + l).split_at_mut(len);
                    for c in 0..nb {
                        let (hr, hi) = ah.col_as_slice(c * width + col).split_at(len);
                        let (br, bi) = b_pos.col_as_slice(l * nb + c).split_at(len);
                        for r in 0..len {
                            w_re[r] += hr[r] * br[r] - hi[r] * bi[r];
                            w_im[r] += hr[r] * bi[r] + hi[r] * br[r];
                        }
                    }
                }
                // m_β[j] = (aᵀH_0)[β j] (w_β·K b + g w_β[in])  (Ĝ = H_0)
                let (hr, hi) = ah.col_as_slice(col).split_at(len);
                let dst = out.col_as_slice_mut(base + nm * nm + j);
                for r in 0..len {
                    let (cr, ci) = (coupling.0[r], coupling.1[r]);
                    dst[r] = hr[r] * cr - hi[r] * ci;
                    dst[len + r] = hr[r] * ci + hi[r] * cr;
                }
            }
        }
        out
    }
}

/// S and s of element `el` with ∂Δ/∂x by central differences of element
/// `el`'s sensitivity load vectors (step `step` in each element DOF), per
/// property: S (N_m × N_m, row-major) then s (N_m).
fn project_central_difference(
    element: &crate::blade::Element,
    q: &[f64; ELEMENT_DOFS],
    theta: f64,
    phi: &[Vec<f64>; ELEMENT_DOFS],
    step: f64,
) -> [Vec<f64>; 3] {
    let nm = phi[0].len();
    // columns along the element DOFs: K[:, b] = (p(q + h e_b) − p(q − h e_b)) / 2h
    let mut tangents = [[[0.0; ELEMENT_DOFS]; ELEMENT_DOFS]; 3];
    for b in 0..ELEMENT_DOFS {
        let (mut qp, mut qm) = (*q, *q);
        qp[b] += step;
        qm[b] -= step;
        let (pp, pm) = (
            structural_parts(element, &qp, theta),
            structural_parts(element, &qm, theta),
        );
        for (pi, prop) in StiffnessProperty::ALL.iter().enumerate() {
            let (a, c) = (pp.part(*prop), pm.part(*prop));
            for r in 0..ELEMENT_DOFS {
                tangents[pi][r][b] = (a[r] - c[r]) / (2.0 * step);
            }
        }
    }
    std::array::from_fn(|pi| {
        let k = &tangents[pi];
        let mut out = vec![0.0; nm * nm + nm];
        let (s, s_theta) = out.split_at_mut(nm * nm);
        for j in 0..nm {
            for l in 0..nm {
                s[j * nm + l] = (0..ELEMENT_DOFS)
                    .flat_map(|a| (0..ELEMENT_DOFS).map(move |b| (a, b)))
                    .map(|(a, b)| phi[a][j] * k[a][b] * phi[b][l])
                    .sum();
            }
            // θ_G enters only through θ₁ = θ_G + φ, and the element's φ shape
            // functions sum to one: ∂p/∂θ_G = K·1_φ (the φ DOFs 8, 9, 10), exactly.
            s_theta[j] = (0..ELEMENT_DOFS)
                .map(|a| phi[a][j] * (k[a][8] + k[a][9] + k[a][10]))
                .sum();
        }
        out
    })
}

/// The semi-analytical derivatives of one parameter: poles (order of the
/// baseline's poles) and the metrics of each axis.
#[derive(Debug, Clone)]
pub struct ParameterSensitivities {
    pub parameter: DesignParameter,
    /// p, the reference of the `_rel` values.
    pub value: f64,
    pub d_lambda: Vec<faer::c64>,
    pub hq: Vec<Option<crate::hq::HqMetricDerivatives>>,
    /// The derivatives of the bilinear forms asked for beside the poles and
    /// metrics ([`BilinearForm`]: a transmission zero of a switch margin), in
    /// their order; empty when none were.
    pub d_forms: Vec<faer::c64>,
}

/// An output given by its vectors, beside the poles and metrics: the complex
/// bilinear form d = aᵀ ∂A_cl b + g·aᵀ ∂B e_in of the model's change (no
/// conjugate on a). A transmission zero z of a channel (A, b, c) is one:
/// dz = yᵀ(∂A x + ∂b)/(yᵀx) with x = (zI − A)⁻¹b, y = (zI − A)⁻ᵀcᵀ, so
/// a = y/(yᵀx), b = x and ∂b = g ∂B e_in (`crate::hq::ZeroSensitivity`).
#[derive(Debug, Clone, PartialEq)]
pub struct BilinearForm {
    pub a_re: Vec<f64>,
    pub a_im: Vec<f64>,
    pub b_re: Vec<f64>,
    pub b_im: Vec<f64>,
    /// (input, g) of the ∂B term; None: no ∂B term.
    pub input: Option<(usize, f64)>,
}

impl BilinearForm {
    /// The form of complex vectors `a` and `b`.
    pub fn new(a: &[faer::c64], b: &[faer::c64], input: Option<(usize, f64)>) -> BilinearForm {
        BilinearForm {
            a_re: a.iter().map(|v| v.re).collect(),
            a_im: a.iter().map(|v| v.im).collect(),
            b_re: b.iter().map(|v| v.re).collect(),
            b_im: b.iter().map(|v| v.im).collect(),
            input,
        }
    }

    fn output(&self) -> BilinearOutput<'_> {
        BilinearOutput {
            a_re: &self.a_re,
            a_im: Some(&self.a_im),
            conjugate_a: false,
            b_re: &self.b_re,
            b_im: Some(&self.b_im),
            input: self.input,
        }
    }
}

impl SemiAnalytical {
    /// Pole and metric derivatives of every parameter in `params`; `kernel`
    /// and `contexts` (one per axis) come from the baseline.
    ///
    /// The outputs are the poles (one per conjugate pair) and ∂G at every
    /// plan frequency of every axis. Their weights against the element data
    /// are formed once per baseline ([`Self::output_weights`]); one product
    /// with the parameters' stacked element data then gives every output of
    /// every parameter.
    pub fn all_derivatives(
        &self,
        params: &[DesignParameter],
        kernel: &crate::linear::PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
    ) -> Result<Vec<ParameterSensitivities>, crate::linear::LinearError> {
        self.derivatives_plus(params, kernel, contexts, None, &[], |_| None)
    }

    /// [`Self::all_derivatives`] with the bilinear forms `forms` too
    /// ([`ParameterSensitivities::d_forms`]).
    pub fn derivatives_with_forms(
        &self,
        params: &[DesignParameter],
        kernel: &crate::linear::PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
        forms: &[BilinearForm],
    ) -> Result<Vec<ParameterSensitivities>, crate::linear::LinearError> {
        self.derivatives_plus(params, kernel, contexts, None, forms, |_| None)
    }

    /// [`Self::all_derivatives`] with an additive term per output and
    /// parameter: `extra(outputs)` returns None or a 2·outputs × parameters
    /// matrix (Re rows, then Im rows) added to the frozen values before the
    /// metric derivatives are formed (the total sensitivities' trim and mode
    /// terms, [`total`]). `poles`: which poles' derivatives to form (None:
    /// all; the others are NaN); `forms` are outputs after every axis'
    /// frequencies.
    fn derivatives_plus(
        &self,
        params: &[DesignParameter],
        kernel: &crate::linear::PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
        poles: Option<&[bool]>,
        forms: &[BilinearForm],
        extra: impl FnOnce(&[BilinearOutput<'_>]) -> Option<Mat<f64>>,
    ) -> Result<Vec<ParameterSensitivities>, crate::linear::LinearError> {
        let n = self.layout.n_states();
        if kernel.len() != n {
            return Err(crate::linear::LinearError::DimensionMismatch {
                what: "pole derivative kernel",
                expected: format!("{n} poles"),
                found: format!("{} poles", kernel.len()),
            });
        }
        let wanted = poles;
        let poles = requested_poles(kernel, wanted);
        let (mut outputs, axis_counts) = bilinear_outputs(&poles, contexts);
        // the forms last, after every axis' frequencies
        let forms_start = outputs.len();
        outputs.extend(forms.iter().map(BilinearForm::output));
        // L of every parameter (rows of L × n_params)
        let mut param_loads = Mat::<f64>::zeros(self.loads.nrows(), params.len());
        for (k, p) in params.iter().enumerate() {
            param_loads
                .col_as_slice_mut(k)
                .copy_from_slice(&self.parameter_loads(p));
        }
        // every output × every parameter, a chunk of outputs at a time:
        // rows 0..count Re, count..2·count Im
        let count = outputs.len();
        let mut values = Mat::<f64>::zeros(2 * count, params.len());
        for r0 in (0..count).step_by(OUTPUT_CHUNK) {
            let len = OUTPUT_CHUNK.min(count - r0);
            let weights = self.output_weights(&outputs[r0..r0 + len]);
            let d = &weights * &param_loads;
            values
                .as_mut()
                .subrows_mut(r0, len)
                .copy_from(d.subrows(0, len));
            values
                .as_mut()
                .subrows_mut(count + r0, len)
                .copy_from(d.subrows(len, len));
        }
        if let Some(e) = extra(&outputs) {
            values += e;
        }
        let value = |k: usize, r: usize| faer::c64::new(values[(r, k)], values[(count + r, k)]);
        let mut out = Vec::with_capacity(params.len());
        for (k, p) in params.iter().enumerate() {
            let mut d_lambda = vec![faer::c64::new(0.0, 0.0); n];
            for (r, pole) in poles.iter().enumerate() {
                d_lambda[pole.index] = value(k, r);
            }
            kernel.complete_conjugates(&mut d_lambda);
            if let Some(wanted) = wanted {
                for (d, w) in d_lambda.iter_mut().zip(wanted) {
                    if !w {
                        *d = faer::c64::new(f64::NAN, f64::NAN);
                    }
                }
            }
            let mut r = poles.len();
            let hq = contexts
                .iter()
                .zip(&axis_counts)
                .map(|(c, &len)| {
                    let c = c.as_ref()?;
                    let dg: Vec<faer::c64> = (r..r + len).map(|row| value(k, row)).collect();
                    r += len;
                    Some(c.derivatives_from_response(&dg))
                })
                .collect();
            out.push(ParameterSensitivities {
                parameter: *p,
                value: p.value(&self.blade),
                d_lambda,
                hq,
                d_forms: (forms_start..count).map(|row| value(k, row)).collect(),
            });
        }
        Ok(out)
    }
}

/// The representative poles (one per conjugate pair) of which a pole is
/// wanted (`wanted`: per pole; None: all).
fn requested_poles<'a>(
    kernel: &'a crate::linear::PoleDerivativeKernel,
    wanted: Option<&[bool]>,
) -> Vec<crate::linear::EigenvectorPair<'a>> {
    let mut poles = kernel.representatives();
    if let Some(w) = wanted {
        poles.retain(|p| {
            let pair = p.w_im.is_some();
            w.get(p.index).copied().unwrap_or(false)
                || (pair && w.get(p.index + 1).copied().unwrap_or(false))
        });
    }
    poles
}

/// Number of outputs the derivatives form (one per representative pole
/// asked for, `poles` as in [`requested_poles`], one per plan frequency of
/// each axis): what an adjoint route's cost follows.
pub fn output_count(
    kernel: &crate::linear::PoleDerivativeKernel,
    contexts: &[Option<crate::hq::HqSensitivityContext>],
    poles: Option<&[bool]>,
) -> usize {
    let poles = requested_poles(kernel, poles).len();
    let hq: usize = contexts
        .iter()
        .flatten()
        .map(|c| c.resolvent_vectors()[0].ncols())
        .sum();
    poles + hq
}

/// The outputs of [`SemiAnalytical::all_derivatives`] in their order:
/// representative poles (dλ = wᴴ ∂A v, a = conj(w)), then ∂G = yᵀ ∂A x +
/// g yᵀ ∂B e_in at every axis' plan frequencies (g the attitude model's input
/// sign); with the number of frequencies of each axis.
fn bilinear_outputs<'a>(
    poles: &[crate::linear::EigenvectorPair<'a>],
    contexts: &'a [Option<crate::hq::HqSensitivityContext>],
) -> (Vec<BilinearOutput<'a>>, Vec<usize>) {
    let mut outputs: Vec<BilinearOutput<'a>> = poles
        .iter()
        .map(|p| BilinearOutput {
            a_re: p.w_re,
            a_im: p.w_im,
            conjugate_a: true,
            b_re: p.v_re,
            b_im: p.v_im,
            input: None,
        })
        .collect();
    let mut axis_counts = Vec::with_capacity(contexts.len());
    for c in contexts {
        let Some(c) = c else {
            axis_counts.push(0);
            continue;
        };
        let [xr, xi, yr, yi] = c.resolvent_vectors();
        let g = crate::hq::attitude_input_sign(c.input());
        axis_counts.push(xr.ncols());
        outputs.extend((0..xr.ncols()).map(|k| BilinearOutput {
            a_re: yr.col_as_slice(k),
            a_im: Some(yi.col_as_slice(k)),
            conjugate_a: false,
            b_re: xr.col_as_slice(k),
            b_im: Some(xi.col_as_slice(k)),
            input: Some((c.input(), g)),
        }));
    }
    (outputs, axis_counts)
}
