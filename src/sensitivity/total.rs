//! Total design sensitivities: the derivative a re-analysis of the changed
//! blade gives (`fd_retrim`), with the trim and the blade modes moving with
//! the stiffness (beyond the paper, whose Eq. 10-12 freeze
//! both).
//!
//! ```text
//! dA/dp = ∂A/∂p|_(y, Φ)  +  (∂A/∂y)·dy/dp  +  Σ_j (∂A/∂c_j)·dc_j/dp
//! ```
//!
//! * **Frozen term**: the semi-analytical ∂A/∂p ([`SemiAnalytical`]).
//! * **Trim term**: dy/dp = −R_y⁻¹(R_p + R_c dc/dp) by the implicit-function
//!   theorem ([`crate::trim::sensitivity`]). The trim changes of the
//!   parameters are weighted (unknown i by 1/s_i, s_i the linearization's
//!   perturbation step of the state it sets, so a unit means the same to the
//!   model for every unknown), and every independent parameter's normalised
//!   change is a direction of its own ([`parameter_directions`]); a
//!   parameter whose change lies in the span of the others' to within
//!   [`TotalOptions::rank_tolerance`] (1e-9, rounding: the uniform change is
//!   the sum of its elements') is their combination. The whole linearization
//!   (∂f/∂x, ∂f/∂u at every azimuth, multiblade transform, average,
//!   feedback) is differenced along each direction d_k,
//!   (A(y + εd_k) − A(y − εd_k))/2ε, and (∂A/∂y)·dy/dp = Σ_k (∂A/∂d_k) a_kp
//!   with a_kp the parameter's coordinates. Own directions, not an
//!   orthonormal basis of the span: a basis mixes the parameters, and the
//!   differencing errors along mixed directions then depend on which other
//!   parameters were asked for (measured at a design far from the nominal
//!   one: 3 % on body poles, 14 % on ∂D). A truncation would not pay either:
//!   the span's dimension is the number of independent parameters, and not
//!   even the best few directions reproduce the outputs
//!   (docs/total-sensitivities.md); a truncation bound of 1e-3 once merged
//!   two parameters with nearly parallel changes and different effects
//!   (GJ of elements 1 and 2 at that design: poles 2 %, ∂D 30 %).
//! * **Mode terms** (`fd_retrim` recomputes the modes; leaving them out is
//!   the largest part of the frozen derivative's error). Nelson's method
//!   ([`crate::blade::mode_sensitivity`]) gives dω_j/dp and dφ_j/dp of the
//!   finite-element eigenproblem. The frequencies enter only the modal
//!   structural damping c_j = 2ζ_s ω_j: in the trim (R_c) and in A
//!   (∂f/∂η̇_j gains dc_j in every blade's modal row j, so ∂A_rot/∂c_j =
//!   −(∂f/∂ẋ)⁻¹ D_j, multiblade transformed and averaged: N_m matrices per
//!   baseline, no re-evaluation). The shapes enter everywhere (projection,
//!   modal states); the shape changes of all parameters (relative to each
//!   mode's norm, stacked over the modes) get directions of their own as the
//!   trim changes do, and along each direction the trim residual is
//!   differenced centrally with a helicopter built on the moved basis (R_Φ,
//!   into dy/dp).
//! * **One basis for trim and shapes** ([`TotalOptions::joint`], the
//!   default). A parameter moves the trim and the shapes together, so the
//!   linearization is differenced along directions of the joint change
//!   (dy/dp, dΦ/dp) of every parameter, each part in units of its own
//!   validated step (weighted trim change / ε_y, relative shape change /
//!   ε_Φ): one step along a unit joint direction moves neither part by more
//!   than its step. One linearization pair per joint direction replaces a
//!   pair per trim direction and a pair per shape direction: 2 × 30 instead of
//!   2 × (25 + 30) linearizations for the 33 parameters of a 10-element
//!   BO-105. The joint rank is the number of independent parameters (the
//!   uniform change is a sum of element changes), so the cost grows with the
//!   element count.
//!
//! Steps (measured against `fd_retrim` in `tests/total_sensitivity.rs`):
//! central differences everywhere; ε_y = 1e-3 along a unit weighted trim
//! direction (one-sided differences leave up to 3 % at p95 on the UH-60 at
//! 120 kt, 2.4 % with the joint basis; a one-sided 1e-4 8.6 % at hover:
//! rounding of the inner differences), ε_Φ = 3e-5 along a unit relative
//! shape change (joint basis, p95 over the test matrix: 1e-5 2.0 %, 3e-5
//! 1.5 %, on the UH-60 at 120 kt; separate bases: 1e-4 leaves 4 % at p95 on
//! a 5-blade BO-105, 1e-5 0.5 %). With a direction per parameter (rather
//! than an orthonormal basis) the UH-60 at 120 kt gives 2.5 %, 1.7 %, 1.8 %
//! at 1e-5, 3e-5, 1e-4.
//!
//! Poles and ADS-33 metrics follow from these ∂A, ∂B as the semi-analytical
//! ones do: each output is wᴴ∂A v or yᵀ∂A x + g·yᵀ∂B e_in, so per direction
//! the outputs are formed once and every parameter's total is the frozen
//! value plus a product with the direction coefficients.
use super::{
    BilinearOutput, DesignParameter, ParameterSensitivities, SemiAnalytical, StateSpaceDerivative,
    property_index,
};
use crate::blade::mode_sensitivity::ModeSensitivity;
use crate::blade::{BladeMode, BladeModes, ModeKind};
use crate::independent::Independent;
use crate::linear::layout::StateLayout;
use crate::linear::linearize::{LinearModel, LinearizeError, LinearizeOptions, linearize};
use crate::linear::multiblade::MultibladeTransform;
use crate::linear::{LinearError, PoleDerivativeKernel};
use crate::model::aero::Airfoil;
use crate::model::{Helicopter, ModelError};
use crate::trim::sensitivity::TrimEquations;
use crate::trim::{FlightCondition, TrimOptions, TrimSolution};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::sync::Arc;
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
    /// A parameter whose normalised (weighted trim, or joint) change has no
    /// more than this left outside the span of the other parameters' is
    /// their combination rather than a direction of its own; the same bound
    /// truncates the shape basis of R_Φ (module header: rounding level).
    pub rank_tolerance: f64,
    /// Step ε along a unit (weighted) trim direction.
    pub direction_step: f64,
    /// Step along a unit mode-shape direction (a relative change of the
    /// shapes; the linearization is strongly curved along these, so the
    /// one-sided step is small: see the step study of the tests).
    pub shape_step: f64,
    /// Central differences along the trim directions (two linearizations
    /// each) instead of one-sided ones (one, the baseline's reused).
    pub central: bool,
    /// Central differences along the mode-shape directions (the default:
    /// one-sided ones need a step so small that they sit near rounding).
    pub central_shapes: bool,
    /// One basis for the trim and the mode-shape changes together (module
    /// header): every parameter moves the trim and the shapes at once, so
    /// one linearization pair along a joint direction replaces a pair along
    /// a trim direction and a pair along a shape direction. The
    /// linearizations then number 2 × the joint rank (≤ the number of
    /// independent parameters) instead of 2 × (trim rank + shape rank).
    pub joint: bool,
}

impl Default for TotalOptions {
    fn default() -> Self {
        TotalOptions {
            trim: true,
            modes: true,
            mode_shapes: true,
            rank_tolerance: 1e-9,
            direction_step: 1e-3,
            shape_step: 3e-5,
            central: true,
            central_shapes: true,
            joint: true,
        }
    }
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TotalError {
    #[error("linearization along a trim direction: {0}")]
    Linearize(#[from] LinearizeError),
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error("helicopter with a changed modal basis: {0}")]
    Model(#[from] ModelError),
    #[error("the trim Jacobian at the converged trim is singular or not finite")]
    SingularTrimJacobian,
}

/// Wall time of each phase, s.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TotalTimings {
    pub semi_analytical_setup: f64,
    pub trim_jacobian: f64,
    pub trim_sensitivities: f64,
    pub basis: f64,
    pub directions: f64,
    pub damping: f64,
    /// Mode derivatives and the residuals and linearizations along the
    /// mode-shape directions.
    pub mode_shapes: f64,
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
pub struct TotalSensitivity {
    semi: SemiAnalytical,
    params: Vec<DesignParameter>,
    pub trim: TrimSensitivities,
    /// dc_j/dp (modes × parameters; zero without the mode term).
    pub d_damping: Mat<f64>,
    /// ∂A, ∂B (closed loop) per direction: trim directions, then one per mode.
    directions: Vec<StateSpaceDerivative>,
    /// Coefficient of each direction per parameter (directions × parameters).
    coefficients: Mat<f64>,
    /// Number of trim directions linearized (joint basis: of joint
    /// trim-and-shape directions).
    pub rank: usize,
    /// Number of mode-shape directions the trim residual is differenced
    /// along (R_Φ; without the joint basis also the linearization), and the
    /// truncation of that basis.
    pub shape_rank: usize,
    pub shape_truncation: f64,
    /// Largest normalised change (weighted trim, or joint) of a parameter
    /// made a combination of the others' directions.
    pub truncation: f64,
    /// Linearizations made along the directions.
    pub linearizations: usize,
    pub timings: TotalTimings,
}

/// Weight 1/s_i of trim unknown i (module header): modal harmonics 1/1e-4,
/// inflow 1/1e-5, controls and attitudes 1/1e-4 (the steps of
/// `linear::linearize` for modal positions, inflow, controls and angles).
fn unknown_weight(eq: &TrimEquations<'_>, i: usize) -> f64 {
    let inflow = eq.inflow_index();
    if (inflow..inflow + 3).contains(&i) {
        1e5
    } else {
        1e4
    }
}

/// The total sensitivities up to the linearizations along the trim (joint)
/// directions. Those are independent of each other, so
/// [`TotalSensitivity::new`] runs them as its `run` chooses (in order,
/// or on the sweep's pool), and [`Self::finish`] assembles the same result
/// from them either way.
struct TotalPlan<'a> {
    heli: &'a Helicopter,
    condition: FlightCondition,
    trim_options: TrimOptions,
    lin: &'a LinearModel,
    linearize_options: LinearizeOptions,
    airfoil: &'a Arc<dyn Airfoil>,
    options: TotalOptions,
    semi: SemiAnalytical,
    params: Vec<DesignParameter>,
    trim: TrimSensitivities,
    d_damping: Mat<f64>,
    /// Directions done while planning (the separate shape basis) and their
    /// coefficient rows.
    directions: Vec<StateSpaceDerivative>,
    coefficient_rows: Vec<Vec<f64>>,
    /// The trim unknowns and their weights.
    y: Vec<f64>,
    weights: Vec<f64>,
    /// The directions to linearize along (unit vectors of the stacked
    /// weighted trim, or joint, changes) and each parameter's coordinates
    /// along them (one row per direction).
    basis: Vec<Vec<f64>>,
    direction_coefficients: Vec<Vec<f64>>,
    joint: bool,
    norms: Vec<f64>,
    rank: usize,
    truncation: f64,
    shape_rank: usize,
    shape_truncation: f64,
    linearizations: usize,
    timings: TotalTimings,
}

/// The helicopter on the modal basis moved by `eps` along the relative shape
/// change `u` (stacked over the modes; mode j scaled by its norm `norms[j]`).
fn moved_helicopter(
    heli: &Helicopter,
    airfoil: &Arc<dyn Airfoil>,
    norms: &[f64],
    u: &[f64],
    eps: f64,
) -> Result<Helicopter, ModelError> {
    let (nm, ndof) = (heli.layout.n_modes(), heli.blade.dof_count());
    let moved = BladeModes {
        rotor_speed_rad_s: heli.omega,
        modes: (0..nm)
            .map(|j| BladeMode {
                frequency_rad_s: heli.mode_frequencies_rad_s[j],
                frequency_per_rev: heli.mode_frequencies_rad_s[j] / heli.omega,
                kind: ModeKind::Mixed,
                participation_flap: 0.0,
                participation_lag: 0.0,
                participation_torsion: 0.0,
                shape: (0..ndof)
                    .map(|d| heli.modes[j][d] + eps * norms[j] * u[j * ndof + d])
                    .collect(),
            })
            .collect(),
    };
    Helicopter::with_modes(
        &heli.config,
        heli.blade.clone(),
        &moved,
        Box::new(airfoil.clone()),
    )
}

impl<'a> TotalPlan<'a> {
    /// Everything before the direction linearizations (module header): the
    /// frozen part, the mode derivatives, R_Φ along the shape basis, the trim
    /// Jacobian and dy/dp, and the basis of the directions.
    #[allow(clippy::too_many_arguments)]
    fn new(
        heli: &'a Helicopter,
        condition: FlightCondition,
        trim_options: TrimOptions,
        sol: &'a TrimSolution,
        lin: &'a LinearModel,
        linearize_options: LinearizeOptions,
        airfoil: &'a Arc<dyn Airfoil>,
        params: &[DesignParameter],
        options: TotalOptions,
        run: &impl Independent,
    ) -> Result<TotalPlan<'a>, TotalError> {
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
        let mut d_shapes: Vec<Vec<Vec<f64>>> = Vec::new();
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
                d_shapes.push(d.d_shape);
            }
        }
        timings.damping = t.elapsed().as_secs_f64();

        let eq = TrimEquations::new(heli, condition, trim_options);
        let y = eq.unknowns(sol);
        let mut directions = Vec::new();
        let mut coefficient_rows: Vec<Vec<f64>> = Vec::new();
        let (mut rank, mut truncation, mut linearizations) = (0, 0.0, 0);
        let (mut shape_rank, mut shape_truncation) = (0, 0.0);
        let shapes = options.modes && options.mode_shapes;
        let joint = options.joint && options.trim && shapes;
        let ndof = heli.blade.dof_count();
        let norms: Vec<f64> = heli
            .modes
            .iter()
            .map(|m| m.iter().map(|x| x * x).sum::<f64>().sqrt())
            .collect();
        let moved_helicopter =
            |u: &[f64], eps: f64| moved_helicopter(heli, airfoil, &norms, u, eps);
        // relative shape changes per parameter, stacked over the modes
        let shape_changes = Mat::from_fn(nm * ndof, np, |i, k| {
            if shapes {
                d_shapes[k][i / ndof][i % ndof] / norms[i / ndof]
            } else {
                0.0
            }
        });
        // mode-shape directions: the trim residual with the basis moved along
        // each (R_Φ) at the baseline trim and, unless the joint basis takes
        // them over, the linearization too (∂A/∂Φ)
        let mut r_shape = Mat::<f64>::zeros(eq.len(), np);
        // ∂P/∂Φ·dΦ/dp: the power at fixed unknowns changes with the basis too
        let mut p_shape = vec![0.0; np];
        if shapes {
            let t = Instant::now();
            let basis = parameter_directions(&shape_changes, params, options.rank_tolerance);
            shape_rank = basis.vectors.len();
            shape_truncation = basis.truncation;
            let mut r0 = vec![0.0; eq.len()];
            let power0 = eq.residual(&y, &mut r0);
            let eps = options.shape_step;
            let h = if options.central_shapes {
                2.0 * eps
            } else {
                eps
            };
            // per direction (independent): the trim residual and power with the
            // basis moved by +ε and by −ε (or the baseline's), and without the
            // joint basis the linearization differenced along it
            let along = run.map(basis.vectors.len(), |d| {
                let u = &basis.vectors[d];
                let moved_heli = moved_helicopter(u, eps)?;
                let mut r = vec![0.0; eq.len()];
                let power =
                    TrimEquations::new(&moved_heli, condition, trim_options).residual(&y, &mut r);
                let minus_heli = if options.central_shapes {
                    Some(moved_helicopter(u, -eps)?)
                } else {
                    None
                };
                let (r_minus, power_minus) = match &minus_heli {
                    Some(m) => {
                        let mut rm = vec![0.0; eq.len()];
                        let pm =
                            TrimEquations::new(m, condition, trim_options).residual(&y, &mut rm);
                        (rm, pm)
                    }
                    None => (r0.clone(), power0),
                };
                let derivative = if joint {
                    None
                } else {
                    let moved_lin = linearize(&moved_heli, sol, linearize_options)?;
                    let (minus_a, minus_b) = match &minus_heli {
                        Some(m) => {
                            let l = linearize(m, sol, linearize_options)?;
                            (l.a, l.b)
                        }
                        None => (lin.a.clone(), lin.b.clone()),
                    };
                    Some(StateSpaceDerivative {
                        d_a: (&moved_lin.a - &minus_a) * (1.0 / h),
                        d_b: (&moved_lin.b - &minus_b) * (1.0 / h),
                    })
                };
                Ok::<_, TotalError>((r, power, r_minus, power_minus, derivative))
            });
            for (coefficients, result) in basis.coefficients.iter().zip(along) {
                let (r, power, r_minus, power_minus, derivative) = result?;
                let coefficients = coefficients.clone();
                for (k, c) in coefficients.iter().enumerate() {
                    let col = r_shape.col_as_slice_mut(k);
                    for i in 0..r.len() {
                        col[i] += c * (r[i] - r_minus[i]) / h;
                    }
                    p_shape[k] += c * (power - power_minus) / h;
                }
                if let Some(d) = derivative {
                    linearizations += if options.central_shapes { 2 } else { 1 };
                    directions.push(d);
                    coefficient_rows.push(coefficients);
                }
            }
            timings.mode_shapes = t.elapsed().as_secs_f64();
        }

        // the trim
        let t = Instant::now();
        let jac = eq.jacobian(&y);
        timings.trim_jacobian = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r_el = eq.stiffness_derivatives(&y);
        let n_el = heli.blade.elements.len();
        let mut r_p = Mat::<f64>::zeros(eq.len(), np);
        for (k, p) in params.iter().enumerate() {
            let pi = property_index(p.property);
            let col = r_p.col_as_slice_mut(k);
            for (e, w) in p.weights(&heli.blade) {
                let src = r_el.col_as_slice(pi * n_el + e);
                col.iter_mut().zip(src).for_each(|(a, b)| *a += w * b);
            }
        }
        if options.modes {
            r_p += eq.damping_derivatives(&y) * &d_damping + &r_shape;
        }
        let d_unknowns = jac.sensitivities(&r_p);
        if !(0..np).all(|k| d_unknowns.col_as_slice(k).iter().all(|x| x.is_finite())) {
            return Err(TotalError::SingularTrimJacobian);
        }
        let mut d_power = jac.power_sensitivities(&d_unknowns);
        d_power.iter_mut().zip(&p_shape).for_each(|(d, p)| *d += p);
        timings.trim_sensitivities = t.elapsed().as_secs_f64();

        let m = eq.len();
        let weights: Vec<f64> = (0..m).map(|i| unknown_weight(&eq, i)).collect();
        let (mut basis, mut direction_coefficients) = (Vec::new(), Vec::new());
        if options.trim {
            let t = Instant::now();
            // In step units: a unit of the weighted trim change is one trim
            // step ε_y, a unit of the relative shape change one shape step
            // ε_Φ, so one step along any unit joint direction moves neither
            // part by more than the step validated for it alone.
            let (ey, es) = (options.direction_step, options.shape_step);
            let rows = if joint { m + nm * ndof } else { m };
            let changes = Mat::from_fn(rows, np, |i, k| {
                if i < m {
                    weights[i] * d_unknowns[(i, k)] / if joint { ey } else { 1.0 }
                } else {
                    shape_changes[(i - m, k)] / es
                }
            });
            let b = parameter_directions(&changes, params, options.rank_tolerance);
            truncation = b.truncation;
            rank = b.vectors.len();
            basis = b.vectors;
            direction_coefficients = b.coefficients;
            timings.basis = t.elapsed().as_secs_f64();
        }
        Ok(TotalPlan {
            heli,
            condition,
            trim_options,
            lin,
            linearize_options,
            airfoil,
            options,
            semi,
            params: params.to_vec(),
            trim: TrimSensitivities {
                d_unknowns,
                d_power,
                controls_index: eq.controls_index(),
                inflow_index: eq.inflow_index(),
                attitude_index: eq.attitude_index(),
            },
            d_damping,
            directions,
            coefficient_rows,
            y,
            weights,
            basis,
            direction_coefficients,
            joint,
            norms,
            rank,
            truncation,
            shape_rank,
            shape_truncation,
            linearizations,
            timings,
        })
    }

    /// The number of directions to linearize along.
    fn direction_count(&self) -> usize {
        self.basis.len()
    }

    /// ∂A, ∂B (closed loop) along direction `i`: the linearization differenced
    /// along it (central by default: two linearizations).
    fn direction(&self, i: usize) -> Result<StateSpaceDerivative, TotalError> {
        let u = &self.basis[i];
        let m = self.y.len();
        let (ey, es) = (self.options.direction_step, self.options.shape_step);
        // the change of the unknowns (and of the shapes, joint) one step along u
        let (eps, step) = if self.joint { (1.0, ey) } else { (ey, 1.0) };
        let d: Vec<f64> = (0..m).map(|k| step * u[k] / self.weights[k]).collect();
        let along = |s: f64| -> Result<LinearModel, TotalError> {
            let z: Vec<f64> = self.y.iter().zip(&d).map(|(a, b)| a + s * b).collect();
            if self.joint {
                let moved =
                    moved_helicopter(self.heli, self.airfoil, &self.norms, &u[m..], s * es)?;
                let sol =
                    TrimEquations::new(&moved, self.condition, self.trim_options).solution(&z);
                Ok(linearize(&moved, &sol, self.linearize_options)?)
            } else {
                let eq = TrimEquations::new(self.heli, self.condition, self.trim_options);
                Ok(linearize(
                    self.heli,
                    &eq.solution(&z),
                    self.linearize_options,
                )?)
            }
        };
        let plus = along(eps)?;
        let (minus_a, minus_b, h) = if self.options.central {
            let m = along(-eps)?;
            (m.a, m.b, 2.0 * eps)
        } else {
            (self.lin.a.clone(), self.lin.b.clone(), eps)
        };
        Ok(StateSpaceDerivative {
            d_a: (&plus.a - &minus_a) * (1.0 / h),
            d_b: (&plus.b - &minus_b) * (1.0 / h),
        })
    }

    /// The total sensitivities from the directions' ∂A, ∂B in the order of
    /// [`Self::direction`] (`directions_s`: the wall time they took).
    fn finish(
        mut self,
        along: Vec<StateSpaceDerivative>,
        directions_s: f64,
    ) -> Result<TotalSensitivity, TotalError> {
        assert_eq!(along.len(), self.basis.len(), "one ∂A, ∂B per direction");
        let np = self.params.len();
        for (row, dir) in self.direction_coefficients.iter().zip(along) {
            self.directions.push(dir);
            self.linearizations += if self.options.central { 2 } else { 1 };
            self.coefficient_rows.push(row.clone());
        }
        self.timings.directions = directions_s;
        let lay = &self.heli.layout;
        let n = lay.n_states();
        let zeta = self.heli.config.blade.structural_damping_ratio;
        if self.options.modes && zeta != 0.0 {
            let t = Instant::now();
            for (j, d_a) in damping_state_derivatives(lay, self.lin)?
                .into_iter()
                .enumerate()
            {
                self.directions.push(StateSpaceDerivative {
                    d_a,
                    d_b: Mat::zeros(n, lay.n_controls()),
                });
                self.coefficient_rows
                    .push((0..np).map(|k| self.d_damping[(j, k)]).collect());
            }
            self.timings.damping += t.elapsed().as_secs_f64();
        }
        let rows = &self.coefficient_rows;
        let coefficients = Mat::from_fn(rows.len(), np, |r, k| rows[r][k]);
        Ok(TotalSensitivity {
            semi: self.semi,
            params: self.params,
            trim: self.trim,
            d_damping: self.d_damping,
            directions: self.directions,
            coefficients,
            rank: self.rank,
            truncation: self.truncation,
            shape_rank: self.shape_rank,
            shape_truncation: self.shape_truncation,
            linearizations: self.linearizations,
            timings: self.timings,
        })
    }
}

impl TotalSensitivity {
    /// The total sensitivities of `params` for the baseline `heli` trimmed at
    /// `sol` (flight `condition`, `trim_options`) and linearized into `lin`
    /// with `linearize_options`. The independent loops (trim-Jacobian
    /// columns, mode-shape residuals, direction linearizations) run as `run`
    /// chooses ([`InOrder`](crate::independent::InOrder): one after the
    /// other), with the same result however they run: the plan (everything
    /// before the directions), the directions, then their assembly.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        heli: &Helicopter,
        condition: FlightCondition,
        trim_options: TrimOptions,
        sol: &TrimSolution,
        lin: &LinearModel,
        linearize_options: LinearizeOptions,
        airfoil: &Arc<dyn Airfoil>,
        params: &[DesignParameter],
        options: TotalOptions,
        run: &impl Independent,
    ) -> Result<TotalSensitivity, TotalError> {
        let plan = TotalPlan::new(
            heli,
            condition,
            trim_options,
            sol,
            lin,
            linearize_options,
            airfoil,
            params,
            options,
            run,
        )?;
        let t = Instant::now();
        let directions = run
            .map(plan.direction_count(), |i| plan.direction(i))
            .into_iter()
            .collect::<Result<Vec<_>, _>>()?;
        let elapsed = t.elapsed().as_secs_f64();
        plan.finish(directions, elapsed)
    }
    /// The parameters, in the order of every per-parameter result.
    pub fn parameters(&self) -> &[DesignParameter] {
        &self.params
    }

    /// The frozen (semi-analytical) part.
    pub fn semi_analytical(&self) -> &SemiAnalytical {
        &self.semi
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
                if self.directions.is_empty() {
                    return None;
                }
                let per_direction = direction_values(&self.directions, outputs);
                Some(&per_direction * &self.coefficients)
            })
    }

    /// [`Self::derivatives`] with the directions' term replaced by
    /// `term(per_direction, coefficients, rank)`: `per_direction` holds every
    /// output (Re rows, then Im rows) along every direction (the `rank`
    /// linearized ones first, then one per mode for the modal damping),
    /// `coefficients` each parameter's coordinates along them, and the
    /// default term is their product. For studies of truncations of the
    /// direction basis (`tests/total_sensitivity.rs`: no subspace of a few
    /// directions reproduces the term).
    pub fn derivatives_with_direction_term(
        &self,
        kernel: &PoleDerivativeKernel,
        contexts: &[Option<crate::hq::HqSensitivityContext>],
        term: impl FnOnce(&Mat<f64>, &Mat<f64>, usize) -> Mat<f64>,
    ) -> Result<Vec<ParameterSensitivities>, LinearError> {
        self.semi
            .derivatives_plus(&self.params, kernel, contexts, |outputs| {
                let per_direction = direction_values(&self.directions, outputs);
                Some(term(&per_direction, &self.coefficients, self.rank))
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
            d.d_a += &dir.d_a * *c;
            d.d_b += &dir.d_b * *c;
        }
        d
    }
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

/// The directions of the trim (joint) term: each independent parameter's
/// own change, normalised, so that a parameter's derivative never depends on
/// which other parameters are asked for (an orthonormal basis of their span
/// mixes them, and the differencing errors along mixed directions then show
/// in every parameter: 3 % on body poles and 14 % on ∂D at a design far from
/// the nominal one, `tests/total_sensitivity.rs`). Element parameters come
/// first, then the uniform ones; a parameter whose normalised change has no
/// more than `tolerance` left outside the span of those before it (the
/// uniform change when all its elements are asked for) is their combination
/// instead (least squares through the Gram–Schmidt factors). `coefficients`:
/// one row per direction, each parameter's coordinate along it.
struct ParameterDirections {
    vectors: Vec<Vec<f64>>,
    coefficients: Vec<Vec<f64>>,
    /// Largest normalised residual of a parameter made a combination.
    truncation: f64,
}

fn parameter_directions(
    m: &Mat<f64>,
    params: &[DesignParameter],
    tolerance: f64,
) -> ParameterDirections {
    let np = m.ncols();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    let mut order: Vec<usize> = (0..np).filter(|&k| params[k].element != 0).collect();
    order.extend((0..np).filter(|&k| params[k].element == 0));
    // q: orthonormal basis of the chosen normalised changes, in order
    let (mut chosen, mut q): (Vec<usize>, Vec<Vec<f64>>) = (Vec::new(), Vec::new());
    let mut combined = Vec::new();
    let mut truncation: f64 = 0.0;
    for &k in &order {
        let c = m.col_as_slice(k);
        let s = norm(c);
        if s == 0.0 {
            continue;
        }
        let mut r: Vec<f64> = c.iter().map(|x| x / s).collect();
        for _ in 0..2 {
            for v in &q {
                let d = dot(&r, v);
                r.iter_mut().zip(v).for_each(|(a, b)| *a -= d * b);
            }
        }
        let left = norm(&r);
        if left > tolerance && q.len() < m.nrows() {
            r.iter_mut().for_each(|x| *x /= left);
            q.push(r);
            chosen.push(k);
        } else {
            truncation = truncation.max(left);
            combined.push(k);
        }
    }
    let vectors: Vec<Vec<f64>> = chosen
        .iter()
        .map(|&k| {
            let c = m.col_as_slice(k);
            let s = norm(c);
            c.iter().map(|x| x / s).collect()
        })
        .collect();
    let r = vectors.len();
    let mut coefficients = vec![vec![0.0; np]; r];
    for (d, &k) in chosen.iter().enumerate() {
        coefficients[d][k] = norm(m.col_as_slice(k));
    }
    // col_k = Σ_d a_d vectors_d: with vectors = Q R (R_ij = q_i·vectors_j,
    // upper triangular), R a = Qᵀ col_k
    let upper: Vec<Vec<f64>> = if combined.is_empty() {
        Vec::new()
    } else {
        (0..r)
            .map(|i| (0..r).map(|j| dot(&q[i], &vectors[j])).collect())
            .collect()
    };
    for &k in &combined {
        let c = m.col_as_slice(k);
        let t: Vec<f64> = q.iter().map(|v| dot(v, c)).collect();
        let mut a = vec![0.0; r];
        for i in (0..r).rev() {
            let tail: f64 = (i + 1..r).map(|j| upper[i][j] * a[j]).sum();
            a[i] = (t[i] - tail) / upper[i][i];
        }
        for (d, ad) in a.into_iter().enumerate() {
            coefficients[d][k] = ad;
        }
    }
    ParameterDirections {
        vectors,
        coefficients,
        truncation,
    }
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
