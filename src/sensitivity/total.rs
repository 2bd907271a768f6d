//! Total design sensitivities: the derivative a re-analysis of the changed
//! blade gives (`fd_retrim`), with the trim and the blade modes moving with
//! the stiffness (beyond the paper, whose Eq. 10-12 freeze both;
//! docs/total-sensitivities.md).
//!
//! ```text
//! dA/dp = ∂A/∂p|_(y, Φ)  +  (∂A/∂y)·dy/dp  +  (∂A/∂Φ)·dΦ/dp  +  Σ_j (∂A/∂c_j)·dc_j/dp
//! ```
//!
//! * **Frozen term**: the semi-analytical ∂A/∂p ([`SemiAnalytical`]).
//! * **Modes**: Nelson's method ([`crate::blade::mode_sensitivity`]) gives
//!   dω_j/dp (so dc_j/dp = 2ζ_s dω_j/dp of the modal damping) and dφ_j/dp.
//! * **Trim**: dy/dp = −R_y⁻¹(R_p + R_c dc/dp + R_Φ dΦ/dp) by the
//!   implicit-function theorem ([`crate::trim::sensitivity`]): R_y exact
//!   (dual numbers through the harmonic balance), R_p and R_c analytic, R_Φ
//!   dΦ/dp exact (the trim residual in duals on the moving modal basis).
//!   The power's derivative takes the same route: P_y dy/dp + P_Φ dΦ/dp.
//! * **Trim and shape terms of the linear model**: the change of the whole
//!   linearization (∂f/∂x, ∂f/∂ẋ, ∂f/∂u at every azimuth, multiblade
//!   transform, average, feedback) along each parameter's joint change
//!   (dy/dp, dΦ/dp), exact ([`super::direction`]: no step). Exact
//!   derivatives are linear in the direction, so a parameter whose change is
//!   a sum of others' (the uniform change, when all its elements are asked
//!   for) is that sum, and every other parameter has a direction of its own.
//! * **Damping term**: the frequencies enter the model only through the
//!   modal damping c_j = 2ζ_s ω_j; ∂A_rot/∂c_j = −(∂f/∂ẋ)⁻¹ D_j, multiblade
//!   transformed and averaged: N_m matrices per baseline.
//!
//! Every output is a bilinear form of ∂A, ∂B (a pole: wᴴ∂A v; a frequency
//! response: yᵀ∂A x + g·yᵀ∂B e_in), so per direction the outputs are formed
//! once and every parameter's total is the frozen value plus their
//! combination.
use super::direction::{ModelDirection, linear_model_derivatives};
use super::{
    BilinearOutput, DesignParameter, ParameterSensitivities, SemiAnalytical, StateSpaceDerivative,
    property_index,
};
use crate::blade::mode_sensitivity::ModeSensitivity;
use crate::independent::Independent;
use crate::linear::layout::StateLayout;
use crate::linear::linearize::LinearModel;
use crate::linear::multiblade::MultibladeTransform;
use crate::linear::{LinearError, PoleDerivativeKernel};
use crate::model::Helicopter;
use crate::trim::sensitivity::TrimEquations;
use crate::trim::{FlightCondition, TrimOptions, TrimSolution};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::time::Instant;

/// Settings of the total sensitivities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TotalOptions {
    /// Include the trim change (false: frozen trim).
    pub trim: bool,
    /// Include the change of the blade modes: the modal damping of the new
    /// frequencies and, with `mode_shapes`, the new shapes.
    pub modes: bool,
    /// Include the change of the mode shapes (with `modes`).
    pub mode_shapes: bool,
}

impl Default for TotalOptions {
    fn default() -> Self {
        TotalOptions {
            trim: true,
            modes: true,
            mode_shapes: true,
        }
    }
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TotalError {
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error("the trim Jacobian at the converged trim is singular or not finite")]
    SingularTrimJacobian,
}

/// Wall time of each phase, s.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TotalTimings {
    pub semi_analytical_setup: f64,
    /// Mode derivatives (Nelson) and the damping term's matrices.
    pub modes: f64,
    pub trim_jacobian: f64,
    /// R_Φ·dΦ/dp and P_Φ·dΦ/dp (the trim residual on the moving basis).
    pub shape_residuals: f64,
    pub trim_sensitivities: f64,
    /// The linear model's change along the parameters' joint changes.
    pub directions: f64,
}

/// The trim's change per parameter (one column each).
#[derive(Debug, Clone)]
pub struct TrimSensitivities {
    /// dy/dp (trim unknowns × parameters), layout of [`TrimEquations`].
    pub d_unknowns: Mat<f64>,
    /// dP/dp of the total power, W per unit p.
    pub d_power: Vec<f64>,
    /// Index of θ0 (then θ1c, θ1s, θ0_TR), of ν₀ (then ν_s, ν_c) and of the
    /// pitch attitude (then roll) in `d_unknowns`.
    pub controls_index: usize,
    pub inflow_index: usize,
    pub attitude_index: usize,
}

/// The baseline data of the total sensitivities of a parameter set.
pub struct TotalSensitivity<'a> {
    heli: &'a Helicopter,
    eq: TrimEquations<'a>,
    y: Vec<f64>,
    options: TotalOptions,
    semi: SemiAnalytical,
    params: Vec<DesignParameter>,
    pub trim: TrimSensitivities,
    /// dc_j/dp (modes × parameters; zero without the mode term).
    pub d_damping: Mat<f64>,
    /// dΦ/dp: per parameter, per mode, over the blade's DOFs (empty without
    /// the shape term).
    d_shapes: Vec<Vec<Vec<f64>>>,
    /// The parameters with a direction of their own (indices into `params`)
    /// and every parameter's coordinates along them (own × parameters).
    own: Vec<usize>,
    coefficients: Mat<f64>,
    /// ∂A, ∂B along each own direction (the trim and shape terms).
    directions: Vec<StateSpaceDerivative>,
    /// ∂A_nr/∂c_j per mode (the damping term; empty when ζ_s = 0).
    damping: Vec<StateSpaceDerivative>,
    /// Dual evaluations of blade contributions the directions took.
    pub direction_evaluations: usize,
    pub timings: TotalTimings,
}

impl<'a> TotalSensitivity<'a> {
    /// The total sensitivities of `params` for the baseline `heli` trimmed at
    /// `sol` (flight `condition`, `trim_options`) and linearized into `lin`.
    /// The directions (independent) run as `run` chooses
    /// ([`InOrder`](crate::independent::InOrder): one after the other), with
    /// the same result however they run.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        heli: &'a Helicopter,
        condition: FlightCondition,
        trim_options: TrimOptions,
        sol: &TrimSolution,
        lin: &'a LinearModel,
        params: &[DesignParameter],
        options: TotalOptions,
        run: &impl Independent,
    ) -> Result<TotalSensitivity<'a>, TotalError> {
        let mut timings = TotalTimings::default();
        let lay = &heli.layout;
        let (nm, np) = (lay.n_modes(), params.len());
        let t = Instant::now();
        let semi = SemiAnalytical::new(heli, sol, lin);
        timings.semi_analytical_setup = t.elapsed().as_secs_f64();

        // the modes: dω_j/dp (→ dc_j/dp = 2ζ_s dω_j/dp) and dφ_j/dp by Nelson's method
        let t = Instant::now();
        let mut d_damping = Mat::<f64>::zeros(nm, np);
        let zeta = heli.config.blade.structural_damping_ratio;
        let shapes = options.modes && options.mode_shapes;
        let mut d_shapes: Vec<Vec<Vec<f64>>> = Vec::new();
        let mut damping = Vec::new();
        if options.modes {
            let theta_ref = heli.config.rotor.reference_collective_deg.to_radians();
            let ms = ModeSensitivity::new(
                &heli.blade,
                heli.omega,
                theta_ref,
                &heli.modes,
                &heli.mode_frequencies_rad_s,
            );
            for (k, p) in params.iter().enumerate() {
                let d = ms.derivative(property_index(p.property), &p.weights(&heli.blade));
                for j in 0..nm {
                    d_damping[(j, k)] = 2.0 * zeta * d.d_frequency[j];
                }
                if shapes {
                    d_shapes.push(d.d_shape);
                }
            }
            if zeta != 0.0 {
                damping = damping_state_derivatives(lay, lin)?
                    .into_iter()
                    .map(|d_a| StateSpaceDerivative {
                        d_a,
                        d_b: Mat::zeros(lay.n_states(), lay.n_controls()),
                    })
                    .collect();
            }
        }
        timings.modes = t.elapsed().as_secs_f64();

        // which parameters need a direction of their own: the uniform change is
        // the sum of its elements' when all of them are asked for
        let (own, coefficients) = own_directions(params, heli.blade.elements.len());

        // the trim
        let eq = TrimEquations::new(heli, condition, trim_options);
        let y = eq.unknowns(sol);
        let t = Instant::now();
        let jac = eq.jacobian(&y);
        timings.trim_jacobian = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut r_p = Mat::<f64>::zeros(eq.len(), np);
        let mut p_shape = vec![0.0; np];
        if shapes {
            let changes: Vec<Vec<Vec<f64>>> = own.iter().map(|&k| d_shapes[k].clone()).collect();
            let (r_own, p_own) = eq.shape_derivatives(&y, &changes);
            let r_all = &r_own * &coefficients;
            r_p += &r_all;
            for k in 0..np {
                p_shape[k] = (0..own.len())
                    .map(|d| coefficients[(d, k)] * p_own[d])
                    .sum();
            }
        }
        timings.shape_residuals = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r_el = eq.stiffness_derivatives(&y);
        let n_el = heli.blade.elements.len();
        for (k, p) in params.iter().enumerate() {
            let pi = property_index(p.property);
            let col = r_p.col_as_slice_mut(k);
            for (e, w) in p.weights(&heli.blade) {
                let src = r_el.col_as_slice(pi * n_el + e);
                col.iter_mut().zip(src).for_each(|(a, b)| *a += w * b);
            }
        }
        if options.modes {
            r_p += eq.damping_derivatives(&y) * &d_damping;
        }
        let d_unknowns = jac.sensitivities(&r_p);
        if !(0..np).all(|k| d_unknowns.col_as_slice(k).iter().all(|x| x.is_finite())) {
            return Err(TotalError::SingularTrimJacobian);
        }
        let mut d_power = jac.power_sensitivities(&d_unknowns);
        d_power.iter_mut().zip(&p_shape).for_each(|(d, p)| *d += p);
        timings.trim_sensitivities = t.elapsed().as_secs_f64();

        let mut total = TotalSensitivity {
            heli,
            trim: TrimSensitivities {
                d_unknowns,
                d_power,
                controls_index: eq.controls_index(),
                inflow_index: eq.inflow_index(),
                attitude_index: eq.attitude_index(),
            },
            eq,
            y,
            options,
            semi,
            params: params.to_vec(),
            d_damping,
            d_shapes,
            own,
            coefficients,
            directions: Vec::new(),
            damping,
            direction_evaluations: 0,
            timings,
        };
        if options.trim || shapes {
            let t = Instant::now();
            let dirs: Vec<ModelDirection> = (0..total.own.len())
                .map(|d| total.direction_of(total.own[d]))
                .collect();
            let results = run.map(dirs.len(), |d| {
                linear_model_derivatives(
                    heli,
                    &total.eq,
                    &total.y,
                    lin,
                    std::slice::from_ref(&dirs[d]),
                )
            });
            for r in results {
                total.directions.extend(r?);
            }
            total.direction_evaluations = dirs.len() * directional_evaluations(heli, lin);
            total.timings.directions = t.elapsed().as_secs_f64();
        }
        Ok(total)
    }

    /// The joint change (dy/dp, dΦ/dp) of parameter `k`, as far as the
    /// options include it.
    fn direction_of(&self, k: usize) -> ModelDirection {
        let nm = self.heli.layout.n_modes();
        let ndof = self.heli.blade.dof_count();
        ModelDirection {
            d_unknowns: if self.options.trim {
                self.trim.d_unknowns.col_as_slice(k).to_vec()
            } else {
                vec![0.0; self.y.len()]
            },
            d_shapes: if self.d_shapes.is_empty() {
                vec![vec![0.0; ndof]; nm]
            } else {
                self.d_shapes[k].clone()
            },
        }
    }

    /// The parameters, in the order of every per-parameter result.
    pub fn parameters(&self) -> &[DesignParameter] {
        &self.params
    }

    /// The frozen (semi-analytical) part.
    pub fn semi_analytical(&self) -> &SemiAnalytical {
        &self.semi
    }

    /// Number of parameters with a direction of their own.
    pub fn direction_count(&self) -> usize {
        self.own.len()
    }

    /// Every output's trim, shape and damping term (rows: Re, then Im; one
    /// column per parameter).
    fn term(&self, outputs: &[BilinearOutput<'_>]) -> Mat<f64> {
        let np = self.params.len();
        let mut out = Mat::<f64>::zeros(2 * outputs.len(), np);
        if !self.directions.is_empty() {
            out += direction_values(&self.directions, outputs) * &self.coefficients;
        }
        if !self.damping.is_empty() {
            out += direction_values(&self.damping, outputs) * &self.d_damping;
        }
        out
    }

    /// Total pole and metric derivatives of every parameter (order of
    /// [`Self::parameters`]); `kernel` and `contexts` from the baseline.
    pub fn derivatives(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        self.semi
            .derivatives_plus(&self.params, kernel, contexts, |outputs| {
                Some(self.term(outputs))
            })
    }

    /// [`Self::derivatives`] with the directions' term replaced by
    /// `term(per_direction, coefficients, count)`: `per_direction` holds every
    /// output (Re rows, then Im rows) along every own direction, then one
    /// per mode for the modal damping, `coefficients` each parameter's
    /// coordinates along them, `count` the number of own directions; the
    /// default term is their product. For studies of truncations of the
    /// directions (`tests/total_sensitivity.rs`: no subspace of a few
    /// directions reproduces the term).
    pub fn derivatives_with_direction_term(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
        term: impl FnOnce(&Mat<f64>, &Mat<f64>, usize) -> Mat<f64>,
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        self.semi
            .derivatives_plus(&self.params, kernel, contexts, |outputs| {
                let mut all = self.directions.clone();
                all.extend(self.damping.iter().cloned());
                let per_direction = direction_values(&all, outputs);
                let (nd, np) = (self.directions.len(), self.params.len());
                let coefficients = Mat::from_fn(nd + self.damping.len(), np, |r, k| {
                    if r < nd {
                        self.coefficients[(r, k)]
                    } else {
                        self.d_damping[(r - nd, k)]
                    }
                });
                Some(term(&per_direction, &coefficients, nd))
            })
    }

    /// Total ∂A, ∂B (closed loop) of parameter number `k` of [`Self::parameters`].
    pub fn state_space_derivative(&self, k: usize) -> StateSpaceDerivative {
        let mut d = self.semi.state_space_derivative(self.params[k]);
        for (dir, c) in self
            .directions
            .iter()
            .zip(self.coefficients.col_as_slice(k))
        {
            if *c != 0.0 {
                d.d_a += &dir.d_a * *c;
                d.d_b += &dir.d_b * *c;
            }
        }
        for (j, dir) in self.damping.iter().enumerate() {
            let c = self.d_damping[(j, k)];
            d.d_a += &dir.d_a * c;
        }
        d
    }
}

/// Dual blade-contribution evaluations of one direction of the linear model:
/// per representative azimuth, per blade, one per chunk of its variables.
fn directional_evaluations(heli: &Helicopter, lin: &LinearModel) -> usize {
    let representative = lin
        .rotating
        .relabelled
        .iter()
        .filter(|r| r.is_none())
        .count();
    let vars = crate::model::jacobian::blade_variables(heli, 0).len();
    representative * heli.layout.n_blades() * vars.div_ceil(crate::model::jacobian::LANES)
}

/// The parameters with a direction of their own and every parameter's
/// coordinates along them (module header): a uniform change whose every
/// element is asked for is the sum of theirs (exactly: the derivatives are
/// linear in the direction), every other parameter its own direction.
fn own_directions(params: &[DesignParameter], n_elements: usize) -> (Vec<usize>, Mat<f64>) {
    let element_of = |p: DesignParameter, e: usize| {
        params
            .iter()
            .position(|q| q.property == p.property && q.element == e)
    };
    let mut own = Vec::new();
    let mut combination: Vec<Option<Vec<usize>>> = vec![None; params.len()];
    for (k, p) in params.iter().enumerate() {
        if p.element == 0 {
            let parts: Option<Vec<usize>> = (1..=n_elements).map(|e| element_of(*p, e)).collect();
            if let Some(parts) = parts {
                combination[k] = Some(parts);
                continue;
            }
        }
        own.push(k);
    }
    let mut coefficients = Mat::<f64>::zeros(own.len(), params.len());
    for (d, &k) in own.iter().enumerate() {
        coefficients[(d, k)] = 1.0;
    }
    for (k, parts) in combination.iter().enumerate() {
        if let Some(parts) = parts {
            for &e in parts {
                let d = own
                    .iter()
                    .position(|&o| o == e)
                    .expect("element parameters are own");
                coefficients[(d, k)] = 1.0;
            }
        }
    }
    (own, coefficients)
}

/// Every output (rows: Re, then Im) along every direction (columns):
/// aᵀ∂A b + g·aᵀ∂B e_in.
fn direction_values(
    directions: &[StateSpaceDerivative],
    outputs: &[BilinearOutput<'_>],
) -> Mat<f64> {
    let count = outputs.len();
    let mut out = Mat::<f64>::zeros(2 * count, directions.len());
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    for (k, dir) in directions.iter().enumerate() {
        for (r, o) in outputs.iter().enumerate() {
            let n = o.b_re.len();
            let b_re = Mat::from_fn(n, 1, |i, _| o.b_re[i]);
            let ab_re = &dir.d_a * &b_re;
            let ab_im = o.b_im.map(|im| &dir.d_a * Mat::from_fn(n, 1, |i, _| im[i]));
            let sign = if o.conjugate_a { -1.0 } else { 1.0 };
            let (mut re, mut im) = (dot(o.a_re, ab_re.col_as_slice(0)), 0.0);
            if let Some(ab_im) = &ab_im {
                im += dot(o.a_re, ab_im.col_as_slice(0));
            }
            if let Some(a_im) = o.a_im {
                im += sign * dot(a_im, ab_re.col_as_slice(0));
                if let Some(ab_im) = &ab_im {
                    re -= sign * dot(a_im, ab_im.col_as_slice(0));
                }
            }
            if let Some((i, g)) = o.input {
                let col = dir.d_b.col_as_slice(i);
                re += g * dot(o.a_re, col);
                if let Some(a_im) = o.a_im {
                    im += g * sign * dot(a_im, col);
                }
            }
            out[(r, k)] = re;
            out[(count + r, k)] = im;
        }
    }
    out
}

/// ∂A_nr/∂c_j for every mode j: ∂A_rot/∂c_j = −(∂f/∂ẋ)⁻¹ D_j at each
/// azimuth (D_j: a one in every blade's modal-rate row and column of mode
/// j), then the multiblade transform and average (the kinematic term does
/// not depend on c).
fn damping_state_derivatives(
    lay: &StateLayout,
    lin: &LinearModel,
) -> Result<Vec<Mat<f64>>, LinearError> {
    let (n, nb, nm) = (lay.n_states(), lay.n_blades(), lay.n_modes());
    let rot = &lin.rotating;
    let mut e = Mat::<f64>::zeros(n, nb * nm);
    for k in 0..nb {
        for j in 0..nm {
            e[(lay.blade_rate(k, j), k * nm + j)] = 1.0;
        }
    }
    let solved: Vec<Mat<f64>> = rot.df_dxdot.iter().map(|lu| lu.solve(&e)).collect();
    let mut transform = MultibladeTransform::new(&rot.azimuths, lin.omega, lay)?;
    (0..nm)
        .map(|j| {
            let da_rot: Vec<Mat<f64>> = solved
                .iter()
                .map(|s| {
                    let mut m = Mat::<f64>::zeros(n, n);
                    for k in 0..nb {
                        m.col_mut(lay.blade_rate(k, j))
                            .copy_from(s.col(k * nm + j) * -1.0);
                    }
                    m
                })
                .collect();
            transform.state_sensitivity(&da_rot)
        })
        .collect()
}
