//! Design sensitivities of the linear model, its poles and its ADS-33 metrics
//! with respect to the torsion, flap and lag stiffness of every blade element
//! (paper Eq. 10-12, 16-18, 26-29; DESIGN.md §6.2).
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
//! E_k selecting blade k's modal-equation rows, c_{ψk} = (1, cos ψ_k, sin ψ_k, 0).
//! Per parameter this is N_b small products (n × N_ψN_m)·(N_ψN_m × N_m) (the
//! pairs grouped by blade azimuth, see [`SemiAnalytical`]): no residual
//! evaluation, no factorization. The closed loop A + BK gives ∂A_cl = ∂A + ∂B K. Pole
//! derivatives follow from the left and right eigenvectors
//! ([`crate::linear::PoleDerivativeKernel`]), metric derivatives from Eq. 3-6
//! ([`crate::hq::HqSensitivityContext`]).
//!
//! **Parameters** ([`DesignParameter`]): element e (1-based) changes that
//! element's property; element 0 is the paper's spanwise-uniform change, a
//! constant increment of the property along the whole span whose size is
//! measured by its value at 75 % radius (paper: "+10 % GJ" = +0.1·GJ(0.75R)
//! everywhere). By the chain rule its derivative is the sum of the element
//! derivatives. Relative derivatives (`_rel`) are p·∂/∂p with p the element's
//! value, or the 75 %-radius value for element 0.
//!
//! **Comparators** ([`finite_difference`]): `fd_no_retrim` (same trim, same
//! modes, re-linearized with the perturbed stiffness) and `fd_retrim` (new
//! modes, new trim, new linearization), central differences with relative
//! steps.
pub mod finite_difference;
pub mod outputs;

use crate::blade::Blade;
use crate::blade::shape::ELEMENT_DOFS;
use crate::blade::structure::{StiffnessProperty, structural_parts, structural_tangent_parts};
use crate::linear::layout::StateLayout;
use crate::linear::linearize::LinearModel;
use crate::linear::multiblade::{blade_transform, state_transform_inverse};
use crate::model::Helicopter;
use crate::trim::{TrimSolution, periodic_state};
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, MatRef, Par};

/// One design parameter: a stiffness property of one element (`element` ≥ 1,
/// 1-based from the root) or of the whole blade (`element` = 0, uniform
/// increment, see the module header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DesignParameter {
    pub property: StiffnessProperty,
    pub element: usize,
}

impl DesignParameter {
    pub fn new(property: StiffnessProperty, element: usize) -> Self {
        DesignParameter { property, element }
    }

    /// The parameter's SI value p on `blade` (the reference of `_rel` values
    /// and of relative steps): element e's property, or for element 0 the
    /// property of the element containing 75 % radius.
    pub fn value(&self, blade: &Blade) -> f64 {
        let e = match self.element {
            0 => element_at(blade, 0.75 * blade.radius),
            e => e - 1,
        };
        self.property.value(&blade.elements[e])
    }

    /// ∂p_e/∂p for every element e (0-based) the parameter moves.
    pub fn weights(&self, blade: &Blade) -> Vec<(usize, f64)> {
        match self.element {
            0 => (0..blade.elements.len()).map(|e| (e, 1.0)).collect(),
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
        self.element <= n_elements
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

/// The per-property blade-k quantities of one element at one azimuth:
/// S = Φ_iᵀ ∂²p_Si/∂p∂q Φ_i (row-major N_m × N_m) and s = Φ_iᵀ ∂²p_Si/∂p∂θ_G.
#[derive(Debug, Clone)]
struct ProjectedElement {
    s: [Vec<f64>; 3],
    s_theta: [Vec<f64>; 3],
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
/// Ĝ = Σ_{pairs at β} G_{ψk}, so that per parameter
/// ∂A_nr[:, (l, c)] = Σ_β (H_c S_β)[:, l] and ∂B_nr = Σ_β Ĝ_β s_β w_βᵀ with
/// w_β = (1, cos β, sin β, 0).
pub struct SemiAnalytical {
    layout: StateLayout,
    n_elements: usize,
    /// Distinct blade azimuths β.
    n_beta: usize,
    /// H_c for every component c: n × (n_beta·N_m).
    h: Vec<Mat<f64>>,
    /// Ĝ: n × (n_beta·N_m).
    g_sum: Mat<f64>,
    /// cos β, sin β.
    trig: Vec<(f64, f64)>,
    /// projected[β][element].
    projected: Vec<Vec<ProjectedElement>>,
    /// Feedback K (controls × states).
    feedback: Mat<f64>,
    /// Property values per element (for `_rel`).
    blade: Blade,
    // scratch: stacked S_β (n_beta·N_m × N_m) and s_β w_βᵀ (n_beta·N_m × 4)
    s_stack: Mat<f64>,
    u_stack: Mat<f64>,
    z: Mat<f64>,
    /// U of the factored form (n × (N_bN_m + 4)).
    factor: Mat<f64>,
}

/// Position of property p in `StiffnessProperty::ALL`.
fn property_index(p: StiffnessProperty) -> usize {
    StiffnessProperty::ALL
        .iter()
        .position(|x| *x == p)
        .expect("property in ALL")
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
        let mut h: Vec<Mat<f64>> = (0..nb).map(|_| Mat::zeros(n, n_beta * nm)).collect();
        let mut g_sum = Mat::<f64>::zeros(n, n_beta * nm);
        // blade-modal rows of the residual as right-hand sides
        let mut e = Mat::<f64>::zeros(n, nb * nm);
        for k in 0..nb {
            for j in 0..nm {
                e[(lay.blade_rate(k, j), k * nm + j)] = 1.0;
            }
        }
        let mut blade_state: Vec<Option<(Vec<f64>, f64)>> = vec![None; n_beta];
        for (a, &psi) in rot.azimuths.iter().enumerate() {
            // G_{ψk} = −(1/N_ψ) 𝒯⁻¹ (∂f/∂ẋ)⁻¹ E_k, all blades at once
            let solved = rot.df_dxdot[a].solve(&e);
            let t_inv = state_transform_inverse(psi, heli.omega, lay);
            let left = &t_inv * &solved * (-1.0 / n_az as f64);
            let t_b = blade_transform(psi, nb);
            let (x0, _, u0) = periodic_state(heli, sol, psi);
            for k in 0..nb {
                let beta = beta_of[a * nb + k];
                for j in 0..nm {
                    let col = beta * nm + j;
                    for i in 0..n {
                        let gij = left[(i, k * nm + j)];
                        g_sum[(i, col)] += gij;
                        for (c, hc) in h.iter_mut().enumerate() {
                            hc[(i, col)] += gij * t_b[(k, c)];
                        }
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
        let projected = blade_state
            .iter()
            .map(|st| {
                let (eta, theta) = st.as_ref().expect("every blade azimuth visited");
                (0..n_el)
                    .map(|el| {
                        let q: [f64; ELEMENT_DOFS] = std::array::from_fn(|d| {
                            phi_el[el][d].iter().zip(eta).map(|(p, x)| p * x).sum()
                        });
                        project_element(heli, el, &q, *theta, &phi_el[el], jacobian)
                    })
                    .collect()
            })
            .collect();
        SemiAnalytical {
            layout: lay.clone(),
            n_elements: n_el,
            n_beta,
            h,
            g_sum,
            trig: betas.iter().map(|b| (b.cos(), b.sin())).collect(),
            projected,
            feedback: lin.feedback.clone(),
            blade: heli.blade.clone(),
            s_stack: Mat::zeros(n_beta * nm, nm),
            u_stack: Mat::zeros(n_beta * nm, lay.n_controls()),
            z: Mat::zeros(n, nm),
            factor: Mat::zeros(n, lay.n_rotor_positions() + lay.n_controls()),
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

    /// ∂A_nr/∂p and ∂B_nr/∂p (closed loop) of one parameter.
    pub fn state_space_derivative(&mut self, param: DesignParameter) -> StateSpaceDerivative {
        let lay = self.layout.clone();
        let n = lay.n_states();
        let np = lay.n_rotor_positions();
        let m = lay.n_controls();
        let p0 = StateLayout::ROTOR_OFFSET;
        let u = self.factored_derivative(param);
        let mut d_a = Mat::<f64>::zeros(n, n);
        d_a.as_mut().subcols_mut(p0, np).copy_from(u.subcols(0, np));
        let d_b = u.subcols(np, m).to_owned();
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

    /// The factored form ∂A_cl/∂p = U Z with U = [∂A_nr/∂p restricted to
    /// the multiblade-position columns | ∂B_nr/∂p] (n × (N_bN_m + 4)) and the
    /// constant Z = [E_Pᵀ; K] ([`Self::factor_z`]); the closed-loop term
    /// ∂B K is the last block. Per parameter only U is computed.
    pub fn factored_derivative(&mut self, param: DesignParameter) -> MatRef<'_, f64> {
        let lay = &self.layout;
        let nm = lay.n_modes();
        let nb = lay.n_blades();
        let np = lay.n_rotor_positions();
        let p0 = StateLayout::ROTOR_OFFSET;
        let pi = property_index(param.property);
        let weights = param.weights(&self.blade);
        self.s_stack.fill(0.0);
        self.u_stack.fill(0.0);
        for beta in 0..self.n_beta {
            let (c, sn) = self.trig[beta];
            for &(e, w) in &weights {
                let pe = &self.projected[beta][e];
                for j in 0..nm {
                    let row = beta * nm + j;
                    for l in 0..nm {
                        self.s_stack[(row, l)] += w * pe.s[pi][j * nm + l];
                    }
                    let st = w * pe.s_theta[pi][j];
                    self.u_stack[(row, 0)] += st;
                    self.u_stack[(row, 1)] += st * c;
                    self.u_stack[(row, 2)] += st * sn;
                }
            }
        }
        for comp in 0..nb {
            matmul(
                self.z.as_mut(),
                Accum::Replace,
                self.h[comp].as_ref(),
                self.s_stack.as_ref(),
                1.0,
                Par::Seq,
            );
            for l in 0..nm {
                let col = lay.multiblade_position(l, comp) - p0;
                self.factor.col_mut(col).copy_from(self.z.col(l));
            }
        }
        matmul(
            self.factor.as_mut().subcols_mut(np, lay.n_controls()),
            Accum::Replace,
            self.g_sum.as_ref(),
            self.u_stack.as_ref(),
            1.0,
            Par::Seq,
        );
        self.factor.as_ref()
    }

    /// Z of the factored form: rows 0..N_bN_m select the multiblade
    /// positions, the last rows are the feedback gain K.
    pub fn factor_z(&self) -> Mat<f64> {
        let lay = &self.layout;
        let n = lay.n_states();
        let np = lay.n_rotor_positions();
        let m = lay.n_controls();
        let mut z = Mat::<f64>::zeros(np + m, n);
        for i in 0..np {
            z[(i, StateLayout::ROTOR_OFFSET + i)] = 1.0;
        }
        z.as_mut()
            .subrows_mut(np, m)
            .copy_from(self.feedback.as_ref());
        z
    }
}

/// S and s of element `el` at element DOFs `q` and control pitch `theta`.
fn project_element(
    heli: &Helicopter,
    el: usize,
    q: &[f64; ELEMENT_DOFS],
    theta: f64,
    phi: &[Vec<f64>; ELEMENT_DOFS],
    jacobian: LoadJacobian,
) -> ProjectedElement {
    let element = &heli.blade.elements[el];
    let nm = heli.modes.len();
    let tangents = match jacobian {
        LoadJacobian::Analytic => structural_tangent_parts(element, q, theta),
        LoadJacobian::CentralDifference { step } => {
            // columns along the element DOFs: K[:, b] = (p(q + h e_b) − p(q − h e_b)) / 2h
            let mut k = [[[0.0; ELEMENT_DOFS]; ELEMENT_DOFS]; 3];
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
                        k[pi][r][b] = (a[r] - c[r]) / (2.0 * step);
                    }
                }
            }
            k
        }
    };
    let mut s: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; nm * nm]);
    let mut s_theta: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; nm]);
    for pi in 0..StiffnessProperty::ALL.len() {
        let k = &tangents[pi];
        // K Φ (11 × N_m), then Φᵀ (K Φ)
        let mut kphi = [[0.0; 32]; ELEMENT_DOFS];
        for a in 0..ELEMENT_DOFS {
            for b in 0..ELEMENT_DOFS {
                let kab = k[a][b];
                if kab != 0.0 {
                    for l in 0..nm {
                        kphi[a][l] += kab * phi[b][l];
                    }
                }
            }
        }
        for j in 0..nm {
            for l in 0..nm {
                s[pi][j * nm + l] = (0..ELEMENT_DOFS).map(|a| phi[a][j] * kphi[a][l]).sum();
            }
        }
        // θ_G enters only through θ₁ = θ_G + φ, and the element's φ shape
        // functions sum to one: ∂p/∂θ_G = K·1_φ (the φ DOFs 8, 9, 10), exactly.
        for j in 0..nm {
            s_theta[pi][j] = (0..ELEMENT_DOFS)
                .map(|a| phi[a][j] * (k[a][8] + k[a][9] + k[a][10]))
                .sum();
        }
    }
    ProjectedElement { s, s_theta }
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
}

impl SemiAnalytical {
    /// Pole and metric derivatives of every parameter in `params`; `kernel`
    /// and `contexts` (one per axis) come from the baseline.
    pub fn all_derivatives(
        &mut self,
        params: &[DesignParameter],
        kernel: &mut crate::linear::PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
    ) -> Result<Vec<ParameterSensitivities>, crate::linear::LinearError> {
        let n = self.layout.n_states();
        let np = self.layout.n_rotor_positions();
        // Z-products once per baseline: Z V for the poles, Z x for each axis
        let z = self.factor_z();
        let zv = &z * kernel.packed_right();
        let zx: Vec<Option<(Mat<f64>, Mat<f64>)>> = contexts
            .iter()
            .map(|c| {
                c.as_ref().map(|c| {
                    let (xr, xi) = c.resolvent_columns();
                    (&z * xr, &z * xi)
                })
            })
            .collect();
        let mut out = Vec::with_capacity(params.len());
        let mut d_lambda = vec![faer::c64::new(0.0, 0.0); n];
        let mut d_b_input = vec![0.0; n];
        for &p in params {
            let value = p.value(&self.blade);
            let u = self.factored_derivative(p);
            kernel.eigenvalue_derivatives_factored(u, zv.as_ref(), &mut d_lambda)?;
            let hq = contexts
                .iter()
                .zip(&zx)
                .map(|(c, zx)| match (c, zx) {
                    (Some(c), Some((zxr, zxi))) => {
                        // the attitude model's input column of ∂B
                        let input = c.input();
                        let sign = crate::hq::attitude_input_sign(input);
                        for (i, d) in d_b_input.iter_mut().enumerate() {
                            *d = sign * u[(i, np + input)];
                        }
                        Some(c.derivatives_factored(u, zxr.as_ref(), zxi.as_ref(), &d_b_input))
                    }
                    _ => None,
                })
                .collect();
            out.push(ParameterSensitivities {
                parameter: p,
                value,
                d_lambda: d_lambda.clone(),
                hq,
            });
        }
        Ok(out)
    }
}
