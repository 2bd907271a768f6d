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
//!   On the adjoint route an output may take the trim by its adjoint
//!   instead, λ = −R_y⁻ᵀ ∇_y s: λᵀR_p, with λᵀR_Φ by reverse passes of the
//!   trim residual (`TrimEquations::shape_gradients`), dy/dp not made.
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
use super::adjoint::{AdjointPasses, Functional, FunctionalLanes, PassPlan};
use super::direction::{DIRECTION_LANES, ModelDirection, linear_model_derivatives};
use super::{
    BilinearForm, BilinearOutput, DesignParameter, ParameterSensitivities, SemiAnalytical,
    StateSpaceDerivative, property_index,
};
use crate::blade::mode_sensitivity::ModeSensitivity;
use crate::hq::{HqMetric, HqSensitivityContext};
use crate::independent::Independent;
use crate::linear::layout::StateLayout;
use crate::linear::linearize::LinearModel;
use crate::linear::multiblade::MultibladeTransform;
use crate::linear::{LinearError, PoleDerivativeKernel};
use crate::model::Helicopter;
use crate::trim::sensitivity::{SHAPE_LANES, SHAPE_SEEDS, TrimEquations, TrimJacobian};
use crate::trim::{FlightCondition, TrimOptions, TrimSolution};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::sync::OnceLock;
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
    /// How the trim and shape term is computed.
    pub method: TotalMethod,
    /// On the adjoint route, how an output's trim adjoint meets the shape
    /// term of the trim (docs/total-sensitivities.md, "The trim by its
    /// adjoint"): `Forward`, through dy/dp of every parameter (R_Φ dΦ/dp
    /// in dual numbers, cost ∝ parameters); `Adjoint`, through λᵀR_Φ by
    /// reverse passes of the trim residual (cost ∝ outputs); `Auto`, the
    /// cheaper ([`shape_by_adjoint`]). Equal to rounding.
    pub trim_method: TotalMethod,
}

impl Default for TotalOptions {
    fn default() -> Self {
        TotalOptions {
            trim: true,
            modes: true,
            mode_shapes: true,
            method: TotalMethod::Auto,
            trim_method: TotalMethod::Auto,
        }
    }
}

/// The route of the trim and shape term (docs/total-sensitivities.md, "Two
/// exact routes"): both exact, equal to rounding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TotalMethod {
    /// One exact direction of the linear model per parameter
    /// ([`super::direction`]): cost ∝ parameters.
    Forward,
    /// One adjoint pass per output ([`super::adjoint`]): cost ∝ outputs.
    Adjoint,
    /// The cheaper of the two for the outputs asked for ([`choose_method`]).
    #[default]
    Auto,
}

/// Cost of one adjoint pass (one output) over that of one forward
/// direction of the same model: the bench's `pass / direction` line
/// (`cargo bench --bench total_sensitivity`, BO-105 at 80 kt: 1.06 at 10
/// elements, median of 3 runs, and 1.14 at 40; docs/total-sensitivities.md,
/// "Two exact routes"). Both grow alike with the blade's size, so the ratio
/// holds across models.
pub const PASS_PER_DIRECTION: f64 = 1.1;

/// The metric functionals of one axis asked for alone: its plan
/// frequencies' rows among the outputs and an orthonormal basis Q (2K × r)
/// of the span of its metrics' coefficient columns
/// (`HqSensitivityContext::metric_functionals`). Every metric in the span
/// is exact from the r functionals Qᵀ(Re ∂G, Im ∂G): a metric c = Q Qᵀ c.
struct AxisFunctionals {
    start: usize,
    basis: Mat<f64>,
}

impl AxisFunctionals {
    /// The axis' plan frequencies' rows among the outputs.
    fn rows(&self) -> std::ops::Range<usize> {
        self.start..self.start + self.basis.nrows() / 2
    }
}

/// The rows of `count` outputs that no axis' functionals carry: one pass
/// each on the adjoint route.
fn rows_alone(count: usize, functionals: &[AxisFunctionals]) -> Vec<usize> {
    (0..count)
        .filter(|&r| !functionals.iter().any(|f| f.rows().contains(&r)))
        .collect()
}

/// Every axis' functionals as terms over its frequencies' rows: the j-th
/// of an axis is Σ_i Q_ij Re s_i + Q_(K+i)j Im s_i.
fn functional_terms(functionals: &[AxisFunctionals]) -> Vec<Functional> {
    functionals
        .iter()
        .flat_map(|f| {
            let k = f.basis.nrows() / 2;
            (0..f.basis.ncols()).map(move |j| {
                (0..k)
                    .map(|i| (f.start + i, f.basis[(i, j)], f.basis[(k + i, j)]))
                    .collect()
            })
        })
        .collect()
}

/// An orthonormal basis of the columns of `c` (modified Gram–Schmidt; a
/// column within 1e-10 of its own norm of the span of the earlier ones adds
/// nothing, so that a metric of small coefficients is kept as exactly as a
/// large one).
fn orthonormal_basis(c: &Mat<f64>) -> Mat<f64> {
    let mut q: Vec<Vec<f64>> = Vec::new();
    for j in 0..c.ncols() {
        let mut v = c.col_as_slice(j).to_vec();
        let own = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for b in &q {
            let d: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
            v.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-10 * own {
            v.iter_mut().for_each(|x| *x /= norm);
            q.push(v);
        }
    }
    Mat::from_fn(c.nrows(), q.len(), |r, j| q[j][r])
}

/// The cheaper route for `outputs` outputs and `directions` own
/// directions: adjoint when the passes cost less than the directions.
pub fn choose_method(outputs: usize, directions: usize) -> TotalMethod {
    choose_for_passes(outputs as f64, directions)
}

/// [`choose_method`] for a cost of `passes` passes of one output (a
/// functional counting its lanes, `FunctionalLanes::passes`).
fn choose_for_passes(passes: f64, directions: usize) -> TotalMethod {
    if passes * PASS_PER_DIRECTION < directions as f64 {
        TotalMethod::Adjoint
    } else {
        TotalMethod::Forward
    }
}

/// The trim's shape term by its adjoint, λᵀR_Φ, costs one recording of
/// the reference blade per trim azimuth and one sweep of it per
/// [`SHAPE_SEEDS`] trim adjoints; by the forward duals, R_Φ dΦ/dp, one
/// evaluation of the trim residual per [`SHAPE_LANES`] own directions.
/// Measured (BO-105, 80 kt, `tests/total_sensitivity.rs`
/// `trim_shape_gradients_equal_forward_shape_derivatives` timed): at 10
/// elements 30 directions 12.9 ms, the adjoint of 1-8 outputs 16-17 ms and
/// 64 outputs 48 ms; at 40 elements 120 directions 188-196 ms, 1-8 outputs
/// 80-102 ms, 16 outputs 115-146 ms, 64 outputs 278-353 ms. In evaluations
/// of the forward duals: a recording about 4, a sweep about 2.5.
const SHAPE_RECORDING_COST: f64 = 4.0;
const SHAPE_SWEEP_COST: f64 = 2.5;

/// Whether the trim's shape term of `adjoints` trim adjoints is cheaper by
/// reverse passes than by the forward duals of `directions` own directions.
pub fn shape_by_adjoint(adjoints: usize, directions: usize) -> bool {
    let reverse = SHAPE_RECORDING_COST + SHAPE_SWEEP_COST * adjoints.div_ceil(SHAPE_SEEDS) as f64;
    reverse < directions.div_ceil(SHAPE_LANES) as f64
}

/// How an adjoint gradient's ∇_y s meets the trim's change
/// ([`TotalSensitivity::adjoint_term`]).
enum TrimTerm<'t> {
    /// The trim frozen: no term.
    Frozen,
    /// ∇_y s · dy/dp, from dy/dp of every parameter.
    Sensitivities(&'t Mat<f64>),
    /// λᵀ R_p (the stiffness's and the damping's) with λ = −R_y⁻ᵀ ∇_y s,
    /// one column per gradient, and each gradient's ∇_Φ s + λᵀR_Φ.
    Adjoint {
        lambda: Mat<f64>,
        shapes: Vec<Vec<f64>>,
    },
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
    /// The linear model's change along the parameters' joint changes
    /// (forward route).
    pub directions: f64,
    /// The residual's recordings, the functionals' plan, the outputs'
    /// passes and λᵀR_Φ (adjoint route).
    pub adjoint: f64,
    /// λᵀR_Φ of the outputs' trim adjoints (adjoint route, the trim's
    /// shape term by reverse passes: no `shape_residuals` then). Part of
    /// `adjoint`.
    pub shape_adjoint: f64,
    /// The residual's recordings (adjoint route). Part of `adjoint`.
    pub recording: f64,
    /// The functionals' plan: resolvent products, W and its factors
    /// (adjoint route). Part of `adjoint`.
    pub functional_plan: f64,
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
    /// R_y and P_y, factored.
    jacobian: TrimJacobian,
    /// ∂R/∂p of the stiffness (parameters by element and property) and
    /// ∂R/∂c of the modal damping (with the modes).
    stiffness_residuals: Mat<f64>,
    damping_residuals: Option<Mat<f64>>,
    /// R_p without the shape term: the stiffness's and the damping's.
    explicit_residuals: Mat<f64>,
    /// dy/dp and dP/dp (made when first needed: the adjoint route may
    /// take the trim by its adjoint instead, [`Self::adjoint_term`]) and
    /// the time of their shape residuals and of the rest.
    trim: OnceLock<(TrimSensitivities, f64, f64)>,
    /// dc_j/dp (modes × parameters; zero without the mode term).
    pub d_damping: Mat<f64>,
    /// dΦ/dp: per parameter, per mode, over the blade's DOFs (empty without
    /// the shape term).
    d_shapes: Vec<Vec<Vec<f64>>>,
    /// The parameters with a direction of their own (indices into `params`)
    /// and every parameter's coordinates along them (own × parameters).
    own: Vec<usize>,
    coefficients: Mat<f64>,
    lin: &'a LinearModel,
    /// ∂A, ∂B along each own direction (the trim and shape terms; forward
    /// route, computed when first needed) and the time they took.
    directions: OnceLock<Result<(Vec<StateSpaceDerivative>, f64), LinearError>>,
    /// The residual's recordings (adjoint route, made when first needed)
    /// and the time they took.
    passes: OnceLock<Result<(AdjointPasses, f64), LinearError>>,
    /// The adjoint route's plan (what it would cost is counted from it).
    plan: OnceLock<Result<PassPlan, LinearError>>,
    /// The route the first [`Self::derivatives`] took.
    route: OnceLock<TotalMethod>,
    /// Time in the adjoint passes so far, s.
    pass_time: std::sync::Mutex<f64>,
    /// Time in the trim's shape term by its adjoint so far, s.
    shape_adjoint_time: std::sync::Mutex<f64>,
    functional_plan_time: std::sync::Mutex<f64>,
    /// ∂A_nr/∂c_j per mode (the damping term; empty when ζ_s = 0).
    damping: Vec<StateSpaceDerivative>,
    /// Dual evaluations of blade contributions the directions take.
    pub direction_evaluations: usize,
    timings: TotalTimings,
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
            let derivatives = run.map(params.len(), |k| {
                let p = &params[k];
                ms.derivative(property_index(p.property), &p.weights(&heli.blade))
            });
            for (k, d) in derivatives.into_iter().enumerate() {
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
        let r_el = eq.stiffness_derivatives(&y);
        let r_damping = options.modes.then(|| eq.damping_derivatives(&y));
        let rest =
            Self::explicit_residuals(heli, params, &r_el, r_damping.as_ref(), &d_damping, None);
        // R_y singular: every solve would say so (the shape term's included)
        let d_rest = jac.sensitivities(&rest);
        if !(0..np).all(|k| d_rest.col_as_slice(k).iter().all(|x| x.is_finite())) {
            return Err(TotalError::SingularTrimJacobian);
        }
        timings.trim_sensitivities = t.elapsed().as_secs_f64();

        let own_count = own.len();
        let total = TotalSensitivity {
            heli,
            jacobian: jac,
            stiffness_residuals: r_el,
            damping_residuals: r_damping,
            explicit_residuals: rest,
            trim: OnceLock::new(),
            eq,
            y,
            options,
            semi,
            params: params.to_vec(),
            d_damping,
            d_shapes,
            own,
            coefficients,
            lin,
            directions: OnceLock::new(),
            passes: OnceLock::new(),
            plan: OnceLock::new(),
            route: OnceLock::new(),
            pass_time: std::sync::Mutex::new(0.0),
            shape_adjoint_time: std::sync::Mutex::new(0.0),
            functional_plan_time: std::sync::Mutex::new(0.0),
            damping,
            direction_evaluations: own_count.div_ceil(DIRECTION_LANES)
                * directional_evaluations(heli, lin),
            timings,
        };
        if options.method == TotalMethod::Forward {
            total.forward_directions(run)?;
        }
        Ok(total)
    }

    /// Whether the linear model has a trim and shape term at all.
    fn moves(&self) -> bool {
        self.options.trim || (self.options.modes && self.options.mode_shapes)
    }

    /// ∂A, ∂B along each own direction (forward route), computed on first use.
    fn forward_directions(
        &self,
        run: &impl Independent,
    ) -> Result<&[StateSpaceDerivative], LinearError> {
        let r = self.directions.get_or_init(|| {
            if !self.moves() {
                return Ok((Vec::new(), 0.0));
            }
            let t = Instant::now();
            let dirs: Vec<ModelDirection> = (0..self.own.len())
                .map(|d| self.direction_of(self.own[d]))
                .collect();
            // DIRECTION_LANES directions per evaluation, the groups independent
            let groups: Vec<&[ModelDirection]> = dirs.chunks(DIRECTION_LANES).collect();
            let results = run.map(groups.len(), |g| {
                linear_model_derivatives(self.heli, &self.eq, &self.y, self.lin, groups[g])
            });
            let mut out = Vec::with_capacity(dirs.len());
            for r in results {
                out.extend(r?);
            }
            Ok((out, t.elapsed().as_secs_f64()))
        });
        match r {
            Ok((d, _)) => Ok(d),
            Err(e) => Err(e.clone()),
        }
    }

    /// The adjoint route's plan, made on first use.
    fn pass_plan(&self) -> Result<&PassPlan, LinearError> {
        match self.plan.get_or_init(|| PassPlan::new(self.heli, self.lin)) {
            Ok(p) => Ok(p),
            Err(e) => Err(e.clone()),
        }
    }

    /// The residual's recordings (adjoint route), made on first use, the
    /// azimuths run as `run` chooses.
    fn adjoint_passes(&self, run: &impl Independent) -> Result<&AdjointPasses, LinearError> {
        let r = self.passes.get_or_init(|| {
            let t = Instant::now();
            let p = AdjointPasses::record(self.heli, &self.eq, &self.y, self.pass_plan()?, run);
            Ok((p, t.elapsed().as_secs_f64()))
        });
        match r {
            Ok((p, _)) => Ok(p),
            Err(e) => Err(e.clone()),
        }
    }

    /// Wall time of each phase so far, s.
    pub fn timings(&self) -> TotalTimings {
        let mut t = self.timings;
        if let Some((_, shape, solve)) = self.trim.get() {
            t.shape_residuals = *shape;
            t.trim_sensitivities += *solve;
        }
        if let Some(Ok((_, s))) = self.directions.get() {
            t.directions = *s;
        }
        if let Some(Ok((_, s))) = self.passes.get() {
            t.adjoint += *s;
            t.recording = *s;
        }
        t.functional_plan = *self
            .functional_plan_time
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        t.adjoint += *self.pass_time.lock().unwrap_or_else(|e| e.into_inner());
        t.shape_adjoint = *self
            .shape_adjoint_time
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        t
    }

    /// The route the derivatives took (None before [`Self::derivatives`]).
    pub fn route(&self) -> Option<TotalMethod> {
        self.route.get().copied()
    }

    /// dy/dp and dP/dp of every parameter (one column each), made on first
    /// use: R_p = R_Φ dΦ/dp (the trim residual in duals on the moving
    /// basis) + the stiffness's + the damping's, dy/dp = −R_y⁻¹ R_p.
    pub fn trim_sensitivities(&self) -> &TrimSensitivities {
        &self
            .trim
            .get_or_init(|| {
                let np = self.params.len();
                let t = Instant::now();
                let mut shape = None;
                let mut p_shape = vec![0.0; np];
                if !self.d_shapes.is_empty() {
                    let changes: Vec<Vec<Vec<f64>>> =
                        self.own.iter().map(|&k| self.d_shapes[k].clone()).collect();
                    let (r_own, p_own) = self.eq.shape_derivatives(&self.y, &changes);
                    shape = Some(&r_own * &self.coefficients);
                    for (k, p) in p_shape.iter_mut().enumerate() {
                        *p = (0..self.own.len())
                            .map(|d| self.coefficients[(d, k)] * p_own[d])
                            .sum();
                    }
                }
                let t_shape = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let r_p = Self::explicit_residuals(
                    self.heli,
                    &self.params,
                    &self.stiffness_residuals,
                    self.damping_residuals.as_ref(),
                    &self.d_damping,
                    shape,
                );
                let d_unknowns = self.jacobian.sensitivities(&r_p);
                let mut d_power = self.jacobian.power_sensitivities(&d_unknowns);
                d_power.iter_mut().zip(&p_shape).for_each(|(d, p)| *d += p);
                let trim = TrimSensitivities {
                    d_unknowns,
                    d_power,
                    controls_index: self.eq.controls_index(),
                    inflow_index: self.eq.inflow_index(),
                    attitude_index: self.eq.attitude_index(),
                };
                (trim, t_shape, t.elapsed().as_secs_f64())
            })
            .0
    }

    /// R_p of `params` but its shape term, added to `shape` (R_Φ dΦ/dp)
    /// when given: the stiffness's ∂R/∂p summed over each parameter's
    /// elements, then the damping's ∂R/∂c · dc/dp.
    fn explicit_residuals(
        heli: &Helicopter,
        params: &[DesignParameter],
        r_el: &Mat<f64>,
        r_damping: Option<&Mat<f64>>,
        d_damping: &Mat<f64>,
        shape: Option<Mat<f64>>,
    ) -> Mat<f64> {
        let n_el = heli.blade.elements.len();
        let mut r_p = shape.unwrap_or_else(|| Mat::zeros(r_el.nrows(), params.len()));
        for (k, p) in params.iter().enumerate() {
            let pi = property_index(p.property);
            let col = r_p.col_as_slice_mut(k);
            for (e, w) in p.weights(&heli.blade) {
                let src = r_el.col_as_slice(pi * n_el + e);
                col.iter_mut().zip(src).for_each(|(a, b)| *a += w * b);
            }
        }
        if let Some(r_c) = r_damping {
            r_p += r_c * d_damping;
        }
        r_p
    }

    /// The joint change (dy/dp, dΦ/dp) of parameter `k`, as far as the
    /// options include it.
    fn direction_of(&self, k: usize) -> ModelDirection {
        let nm = self.heli.layout.n_modes();
        let ndof = self.heli.blade.dof_count();
        ModelDirection {
            d_unknowns: if self.options.trim {
                self.trim_sensitivities()
                    .d_unknowns
                    .col_as_slice(k)
                    .to_vec()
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
    /// column per parameter), by the options' route ([`TotalMethod::Auto`]:
    /// the cheaper, the functionals' cost counted from their lanes).
    fn term(
        &self,
        outputs: &[BilinearOutput<'_>],
        functionals: &[AxisFunctionals],
        run: &impl Independent,
    ) -> Result<Mat<f64>, LinearError> {
        let np = self.params.len();
        let mut out = Mat::<f64>::zeros(2 * outputs.len(), np);
        let terms = functional_terms(functionals);
        let alone = rows_alone(outputs.len(), functionals).len();
        let t = Instant::now();
        let lanes = match self.options.method {
            TotalMethod::Forward => None,
            _ if terms.is_empty() || !self.moves() => None,
            // the outputs alone (poles, zeros) cost more than the directions: the
            // functionals' lanes (their factorization, 15-25 ms at 10 elements)
            // cannot make the adjoint route the cheaper
            TotalMethod::Auto
                if choose_for_passes(alone as f64, self.own.len()) == TotalMethod::Forward =>
            {
                None
            }
            _ => Some(
                self.pass_plan()?
                    .functional_lanes(self.lin, outputs, &terms, run),
            ),
        };
        let plan = t.elapsed().as_secs_f64();
        *self.pass_time.lock().unwrap_or_else(|e| e.into_inner()) += plan;
        *self
            .functional_plan_time
            .lock()
            .unwrap_or_else(|e| e.into_inner()) += plan;
        let route = match self.options.method {
            TotalMethod::Auto => {
                let cost = alone as f64
                    + lanes
                        .as_ref()
                        .map_or(terms.len() as f64, FunctionalLanes::passes);
                choose_for_passes(cost, self.own.len())
            }
            m => m,
        };
        let _ = self.route.set(route);
        if self.moves() {
            match route {
                TotalMethod::Adjoint => {
                    let lanes = lanes.unwrap_or_else(FunctionalLanes::none);
                    out += self.adjoint_term(outputs, functionals, &lanes, run)?
                }
                _ => {
                    let d = self.forward_directions(run)?;
                    out += direction_values(d, outputs) * &self.coefficients;
                }
            }
        }
        if !self.damping.is_empty() {
            out += direction_values(&self.damping, outputs) * &self.d_damping;
        }
        Ok(out)
    }

    /// The trim and shape term of every output by adjoint passes (module
    /// header of [`super::adjoint`]): ∇_y s·dy/dp + ∇_Φ s·dΦ/dp; the
    /// frequencies of an axis in `functionals` by its r functionals instead
    /// (their `lanes`), their values t mapped to the frequencies as Q t
    /// (exact for every metric of the axis' span, [`AxisFunctionals`]).
    fn adjoint_term(
        &self,
        outputs: &[BilinearOutput<'_>],
        functionals: &[AxisFunctionals],
        lanes: &FunctionalLanes,
        run: &impl Independent,
    ) -> Result<Mat<f64>, LinearError> {
        let passes = self.adjoint_passes(run)?;
        let t = Instant::now();
        let alone = rows_alone(outputs.len(), functionals);
        let alone_outputs: Vec<BilinearOutput<'_>> = alone.iter().map(|&r| outputs[r]).collect();
        let gradients = passes.gradients(self.lin, &alone_outputs, run);
        let functional_gradients = passes.functional_gradients(lanes, run);
        let (count, np) = (outputs.len(), self.params.len());
        let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
        let shapes = self.options.modes && self.options.mode_shapes && !self.d_shapes.is_empty();
        let flat_shapes: Vec<Vec<f64>> = if shapes {
            self.d_shapes.iter().map(|d| d.concat()).collect()
        } else {
            Vec::new()
        };
        // every gradient (∇_y s, ∇_Φ s): the functionals', then each output
        // alone's real and imaginary part
        let mut grads: Vec<(&[f64], &[f64])> = functional_gradients
            .iter()
            .map(|g| (&g.unknowns[..], &g.shapes[..]))
            .collect();
        for g in &gradients {
            grads.push((&g.re_unknowns, &g.re_shapes));
            grads.push((&g.im_unknowns, &g.im_shapes));
        }
        let trim = self.trim_term(&grads, shapes, run);
        // gradient i along parameter k's (dy/dp, dΦ/dp)
        let along = |i: usize, k: usize| {
            let (unknowns, mut shapes_gradient) = grads[i];
            let mut t = 0.0;
            match &trim {
                TrimTerm::Frozen => {}
                TrimTerm::Sensitivities(d) => t += dot(unknowns, d.col_as_slice(k)),
                TrimTerm::Adjoint { lambda, shapes } => {
                    t += dot(
                        lambda.col_as_slice(i),
                        self.explicit_residuals.col_as_slice(k),
                    );
                    shapes_gradient = &shapes[i];
                }
            }
            if shapes {
                t += dot(shapes_gradient, &flat_shapes[k]);
            }
            t
        };
        let mut out = Mat::<f64>::zeros(2 * count, np);
        // the functionals' values, then Q t on their axes' frequencies
        let mut j = 0;
        for f in functionals {
            let kf = f.basis.nrows() / 2;
            for c in 0..f.basis.ncols() {
                for k in 0..np {
                    let t = along(j, k);
                    for i in 0..kf {
                        out[(f.start + i, k)] += f.basis[(i, c)] * t;
                        out[(count + f.start + i, k)] += f.basis[(kf + i, c)] * t;
                    }
                }
                j += 1;
            }
        }
        for (a, &r) in alone.iter().enumerate() {
            let i = functional_gradients.len() + 2 * a;
            for k in 0..np {
                out[(r, k)] = along(i, k);
                out[(count + r, k)] = along(i + 1, k);
            }
        }
        *self.pass_time.lock().unwrap_or_else(|e| e.into_inner()) += t.elapsed().as_secs_f64();
        Ok(out)
    }

    /// How the gradients `grads` (∇_y s, ∇_Φ s) meet the trim's change
    /// (docs/total-sensitivities.md, "The trim by its adjoint"): by their
    /// trim adjoints λ = −R_y⁻ᵀ ∇_y s, or, with dy/dp already made, the
    /// forward duals cheaper ([`shape_by_adjoint`]) or no shape term,
    /// through dy/dp.
    fn trim_term(
        &self,
        grads: &[(&[f64], &[f64])],
        shapes: bool,
        run: &impl Independent,
    ) -> TrimTerm<'_> {
        if !self.options.trim {
            return TrimTerm::Frozen;
        }
        let adjoints = grads.iter().filter(|g| !g.0.is_empty()).count();
        let by_adjoint = shapes
            && self.trim.get().is_none()
            && match self.options.trim_method {
                TotalMethod::Forward => false,
                TotalMethod::Adjoint => true,
                TotalMethod::Auto => shape_by_adjoint(adjoints, self.own.len()),
            };
        if !by_adjoint {
            return TrimTerm::Sensitivities(&self.trim_sensitivities().d_unknowns);
        }
        let t = Instant::now();
        let ny = self.y.len();
        // λ = −R_y⁻ᵀ ∇_y s (a gradient without parts, a real output's
        // imaginary one, is zero)
        let g_y = Mat::from_fn(ny, grads.len(), |r, i| {
            grads[i].0.get(r).copied().unwrap_or(0.0)
        });
        let lambda = self.jacobian.adjoints(&g_y);
        let weights: Vec<Vec<f64>> = (0..grads.len())
            .filter(|&i| !grads[i].0.is_empty())
            .map(|i| lambda.col_as_slice(i).to_vec())
            .collect();
        let mut shape = self.eq.shape_gradients(&self.y, &weights, run).into_iter();
        let shapes = grads
            .iter()
            .map(|(unknowns, shapes_gradient)| {
                let mut g = shapes_gradient.to_vec();
                if !unknowns.is_empty() {
                    let h = shape.next().expect("one shape gradient per trim adjoint");
                    g.resize(h.len(), 0.0);
                    g.iter_mut().zip(&h).for_each(|(a, b)| *a += b);
                }
                g
            })
            .collect();
        *self
            .shape_adjoint_time
            .lock()
            .unwrap_or_else(|e| e.into_inner()) += t.elapsed().as_secs_f64();
        TrimTerm::Adjoint { lambda, shapes }
    }

    /// Total pole and metric derivatives of every parameter (order of
    /// [`Self::parameters`]); `kernel` and `contexts` from the baseline.
    /// The trim and shape term by the options' route ([`TotalMethod::Auto`]:
    /// the cheaper for these outputs), its work one item after the other.
    pub fn derivatives(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        self.derivatives_on(kernel, contexts, &crate::independent::InOrder)
    }

    /// [`Self::derivatives`] with its independent work run as `run` chooses
    /// (the same numbers however it runs).
    pub fn derivatives_on(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
        run: &impl Independent,
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        self.derivatives_requested(kernel, contexts, None, run)
    }

    /// The derivatives of the metrics of `contexts` (the axes given) alone,
    /// every pole's NaN: what an optimizer on HQ metrics asks for.
    pub fn hq_derivatives(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
        run: &impl Independent,
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        let none = vec![false; kernel.len()];
        self.derivatives_requested(kernel, contexts, Some(&none), run)
    }

    /// [`Self::derivatives_on`] for the poles `poles` asks for (per pole;
    /// None: all; the others' derivatives NaN) and the axes of `contexts`
    /// (None: not asked for): the adjoint route's cost follows the request.
    pub fn derivatives_requested(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<HqSensitivityContext>],
        poles: Option<&[bool]>,
        run: &impl Independent,
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        let all = vec![None; contexts.len()];
        self.derivatives_of_metrics(kernel, contexts, &all, poles, run)
    }

    /// [`Self::derivatives_requested`] with some axes' metrics asked for
    /// alone (`metrics[a]`: Some(list) for axis a; None: every metric): the
    /// other metrics of such an axis are None, and on the adjoint route its
    /// trim and shape term costs one functional per independent metric
    /// (module header of [`super::adjoint`]) instead of one pass per plan
    /// frequency.
    pub fn derivatives_of_metrics(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<HqSensitivityContext>],
        metrics: &[Option<Vec<HqMetric>>],
        poles: Option<&[bool]>,
        run: &impl Independent,
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        self.derivatives_with_forms(kernel, contexts, metrics, poles, &[], run)
    }

    /// [`Self::derivatives_of_metrics`] with the bilinear forms `forms` too
    /// ([`ParameterSensitivities::d_forms`]: the transmission zeros of the
    /// switch margins). On the adjoint route each form is one pass, as a pole
    /// is, so a switch margin no longer needs ∂A and ∂B of every parameter.
    pub fn derivatives_with_forms(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<HqSensitivityContext>],
        metrics: &[Option<Vec<HqMetric>>],
        poles: Option<&[bool]>,
        forms: &[BilinearForm],
        run: &impl Independent,
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        // the axes' rows among the outputs: the asked poles first, then every
        // axis' plan frequencies in order (`bilinear_outputs`)
        let mut start = super::output_count(kernel, &[], poles);
        let mut functionals = Vec::new();
        for (c, m) in contexts.iter().zip(metrics) {
            let Some(c) = c else { continue };
            let k = c.resolvent_vectors()[0].ncols();
            // an axis' every derivative (None) by the functionals of all its
            // fields: exact for each (module header of `super::adjoint`)
            let columns = match m {
                Some(m) => c.metric_functionals(m),
                None => c.every_field_functionals(),
            };
            functionals.push(AxisFunctionals {
                start,
                basis: orthonormal_basis(&columns),
            });
            start += k;
        }
        let mut failure = None;
        let mut out = self.semi.derivatives_plus(
            &self.params,
            kernel,
            contexts,
            poles,
            forms,
            |outputs| match self.term(outputs, &functionals, run) {
                Ok(t) => Some(t),
                Err(e) => {
                    failure = Some(e);
                    None
                }
            },
        )?;
        if let Some(e) = failure {
            return Err(e);
        }
        for s in &mut out {
            for (d, m) in s.hq.iter_mut().zip(metrics) {
                if let (Some(d), Some(m)) = (d, m) {
                    d.keep_only(m);
                }
            }
        }
        Ok(out)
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
            .derivatives_plus(&self.params, kernel, contexts, None, &[], |outputs| {
                let mut all = self
                    .forward_directions(&crate::independent::InOrder)
                    .ok()?
                    .to_vec();
                all.extend(self.damping.iter().cloned());
                let per_direction = direction_values(&all, outputs);
                let (nd, np) = (self.own.len(), self.params.len());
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

    /// Total ∂A, ∂B (closed loop) of the first `count` parameters: the
    /// forward route's directions, computed (on `run`) if they were not.
    pub fn state_space_derivatives(
        &self,
        count: usize,
        run: &impl Independent,
    ) -> Result<Vec<StateSpaceDerivative>, LinearError> {
        self.forward_directions(run)?;
        (0..count).map(|k| self.state_space_derivative(k)).collect()
    }

    /// Total ∂A, ∂B (closed loop) of parameter number `k` of
    /// [`Self::parameters`]: from the forward route's directions when they
    /// were computed, else from parameter k's own direction alone (the
    /// adjoint route forms no ∂A; the same numbers to rounding).
    pub fn state_space_derivative(&self, k: usize) -> Result<StateSpaceDerivative, LinearError> {
        let mut d = self.semi.state_space_derivative(self.params[k]);
        match self.directions.get() {
            Some(Ok((directions, _))) => {
                for (dir, c) in directions.iter().zip(self.coefficients.col_as_slice(k)) {
                    if *c != 0.0 {
                        d.d_a += &dir.d_a * *c;
                        d.d_b += &dir.d_b * *c;
                    }
                }
            }
            Some(Err(e)) => return Err(e.clone()),
            None if self.moves() => {
                let own = linear_model_derivatives(
                    self.heli,
                    &self.eq,
                    &self.y,
                    self.lin,
                    &[self.direction_of(k)],
                )?;
                d.d_a += &own[0].d_a;
                d.d_b += &own[0].d_b;
            }
            None => {}
        }
        for (j, dir) in self.damping.iter().enumerate() {
            let c = self.d_damping[(j, k)];
            d.d_a += &dir.d_a * c;
        }
        Ok(d)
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
            .position(|q| q.property == p.property && q.element == e && !q.is_span())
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
