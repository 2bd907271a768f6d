//! The finite-difference comparators of the semi-analytical sensitivities
//! (docs/model.md §6.4; the paper's Fig. 2 and 4, Tables 1-2):
//!
//! * `fd_no_retrim`: the baseline's trim and blade modes, the blade's stiffness
//!   changed, the model re-linearized — the same frozen-trim derivative the
//!   semi-analytical method computes, by differences;
//! * `fd_retrim`: new blade modes, new trim and new linearization for the
//!   changed blade — the total derivative the paper compares against.
//!
//! Both are central differences (p ± h·p, h the relative step), so their
//! truncation error is O(h²): they agree with the semi-analytical values over
//! a wide band of steps, between round-off (h ≲ 1e-6) and nonlinearity
//! (h ≳ 1e-2). Poles of the perturbed models are paired with the baseline's by
//! eigenvector correlation ([`crate::linear::match_poles`]), never by sort order.
use super::DesignParameter;
use super::outputs::{HqSetup, OutputsError, evaluate_outputs};
use crate::blade::modes::{BladeModes, blade_modes};
use crate::blade::{Blade, BladeError};
use crate::config::Configuration;
use crate::linear::floquet::{FloquetError, FloquetExponents, FloquetOptions};
use crate::linear::linearize::{LinearizeError, LinearizeOptions};
use crate::linear::{LinearError, Poles, match_poles};
use crate::model::aero::Airfoil;
use crate::model::{Helicopter, ModelError};
use crate::pipeline::{
    floquet_stage, linearize_stage, model_stage, reference_collective, trim_stage,
};
use crate::trim::{FlightCondition, TrimError, TrimOptions, TrimSolution};

/// The comparators' outputs, owned by [`super::outputs`]; re-exported here under their
/// old paths.
pub use super::outputs::{AnalysisOutputs, HqValues};
use faer::c64;
use std::sync::Arc;

/// Everything a re-analysis of a changed blade starts from.
pub struct Baseline<'a> {
    pub config: &'a Configuration,
    pub heli: &'a Helicopter,
    pub modes: &'a BladeModes,
    pub trim: &'a TrimSolution,
    pub poles: &'a Poles,
    pub airfoil: Arc<dyn Airfoil>,
    pub condition: FlightCondition,
    pub trim_options: TrimOptions,
    pub linearize_options: LinearizeOptions,
    pub hq: &'a HqSetup,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FdError {
    #[error("perturbed blade modes: {0}")]
    Modes(#[from] BladeError),
    #[error("perturbed model: {0}")]
    Model(#[from] ModelError),
    #[error("perturbed trim: {0}")]
    Trim(#[from] TrimError),
    #[error("perturbed linearization: {0}")]
    Linearize(#[from] LinearizeError),
    #[error("perturbed outputs: {0}")]
    Outputs(#[from] OutputsError),
    #[error("perturbed Floquet analysis: {0}")]
    Floquet(#[from] FloquetError),
    #[error(transparent)]
    Linear(#[from] LinearError),
}

/// The outputs of the baseline with `param` changed by a relative step `h`: the
/// pipeline's stages ([`crate::pipeline`]) on the changed blade — model, (trim,) linear
/// and hq — with the baseline's modes and trim (`fd_no_retrim`) or with the changed
/// blade's own modes and trim (`fd_retrim`).
pub fn perturbed_outputs(
    base: &Baseline<'_>,
    comparator: Comparator,
    param: DesignParameter,
    h: f64,
) -> Result<AnalysisOutputs, FdError> {
    perturbed_design(base, comparator, param, h)?.outputs(base)
}

/// The changed blade's model and, for `fd_retrim`, its own modes and trim: what every
/// output of a comparator is re-analysed from.
pub struct PerturbedDesign {
    pub heli: Helicopter,
    /// The changed blade's trim (`fd_retrim`); `None`: the baseline's (`fd_no_retrim`).
    pub trim: Option<TrimSolution>,
}

/// The perturbed design of `param` changed by the relative step `h`.
pub fn perturbed_design(
    base: &Baseline<'_>,
    comparator: Comparator,
    param: DesignParameter,
    h: f64,
) -> Result<PerturbedDesign, FdError> {
    let blade = param.perturbed(&base.heli.blade, h);
    Ok(match comparator {
        Comparator::NoRetrim => PerturbedDesign {
            heli: model_stage(base.config, blade, base.modes, &base.airfoil)?,
            trim: None,
        },
        Comparator::Retrim => {
            let theta = reference_collective(base.config);
            let modes = aligned_modes(&blade, base.heli.omega, theta, base.modes)?;
            let heli = model_stage(base.config, blade, &modes, &base.airfoil)?;
            let sol = trim_stage(&heli, base.condition, base.trim_options)?;
            PerturbedDesign {
                heli,
                trim: Some(sol),
            }
        }
    })
}

impl PerturbedDesign {
    fn trim<'a>(&'a self, base: &'a Baseline<'_>) -> &'a TrimSolution {
        self.trim.as_ref().unwrap_or(base.trim)
    }

    /// The averaged model's poles and ADS-33 metrics.
    pub fn outputs(&self, base: &Baseline<'_>) -> Result<AnalysisOutputs, FdError> {
        let lin = linearize_stage(&self.heli, self.trim(base), base.linearize_options)?;
        Ok(evaluate_outputs(&self.heli, &lin, base.hq)?.outputs)
    }

    /// The Floquet exponents (docs/model.md §5.4).
    pub fn floquet(
        &self,
        base: &Baseline<'_>,
        options: FloquetOptions,
    ) -> Result<FloquetExponents, FdError> {
        Ok(floquet_stage(&self.heli, self.trim(base), options)?.exponents)
    }
}

/// The comparator's central differences of the averaged outputs ([`fd_derivatives`])
/// and, with `floquet` = (the baseline's exponents, options), of the Floquet exponents,
/// from the same two perturbed designs (one re-trim each for both).
pub fn fd_derivatives_with_floquet(
    base: &Baseline<'_>,
    comparator: Comparator,
    param: DesignParameter,
    h: f64,
    floquet: Option<(&FloquetExponents, FloquetOptions)>,
) -> Result<(FdDerivatives, Option<Vec<c64>>), FdError> {
    let plus = perturbed_design(base, comparator, param, h)?;
    let minus = perturbed_design(base, comparator, param, -h)?;
    let dp = absolute_step(param, &base.heli.blade, h);
    let averaged = central_difference(base.poles, &plus.outputs(base)?, &minus.outputs(base)?, dp)?;
    let exponents = match floquet {
        None => None,
        Some((baseline, options)) => Some(floquet_central_difference(
            baseline,
            &plus.floquet(base, options)?,
            &minus.floquet(base, options)?,
            dp,
        )?),
    };
    Ok((averaged, exponents))
}

/// dλ/dp of every baseline Floquet exponent, (λ₊ − λ₋)/(2Δp) with the perturbed
/// exponents paired by eigenvector correlation ([`match_poles`]); the difference is
/// taken modulo the branch unit ω_T/m of the exponents' frequencies, so that a branch
/// chosen differently on the two sides cannot enter it.
pub fn floquet_central_difference(
    baseline: &FloquetExponents,
    plus: &FloquetExponents,
    minus: &FloquetExponents,
    dp: f64,
) -> Result<Vec<c64>, LinearError> {
    let pp = match_poles(&baseline.poles, &plus.poles)?;
    let pm = match_poles(&baseline.poles, &minus.poles)?;
    let unit = baseline.branch_unit();
    Ok((0..baseline.poles.len())
        .map(|i| {
            let mut d = plus.poles.poles[pp[i]].lambda - minus.poles.poles[pm[i]].lambda;
            d.im -= unit * (d.im / unit).round();
            d / (2.0 * dp)
        })
        .collect())
}

/// The comparator's central-difference derivatives of `param` at relative step `h`.
pub fn fd_derivatives(
    base: &Baseline<'_>,
    comparator: Comparator,
    param: DesignParameter,
    h: f64,
) -> Result<FdDerivatives, FdError> {
    let plus = perturbed_outputs(base, comparator, param, h)?;
    let minus = perturbed_outputs(base, comparator, param, -h)?;
    let dp = absolute_step(param, &base.heli.blade, h);
    Ok(central_difference(base.poles, &plus, &minus, dp)?)
}

/// How a comparator re-analyses the changed blade.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparator {
    NoRetrim,
    Retrim,
}

impl Comparator {
    pub fn name(self) -> &'static str {
        match self {
            Comparator::NoRetrim => "fd_no_retrim",
            Comparator::Retrim => "fd_retrim",
        }
    }
}

/// Central-difference derivatives against the baseline.
#[derive(Debug, Clone)]
pub struct FdDerivatives {
    /// dλ/dp per baseline pole (order of the baseline's poles).
    pub d_lambda: Vec<c64>,
    /// Per axis: derivatives of each value (None where a value is missing on either side).
    pub hq: Vec<Option<HqValues>>,
}

/// The blade modes of a changed blade, signed like the baseline's (a mode shape
/// is defined up to its sign; flipping one would flip multiblade coordinates
/// and break the eigenvector pairing of the perturbed poles).
pub fn aligned_modes(
    blade: &Blade,
    omega: f64,
    theta_reference: f64,
    baseline: &BladeModes,
) -> Result<BladeModes, BladeError> {
    let mut m = blade_modes(blade, omega, theta_reference, baseline.modes.len())?;
    for (new, old) in m.modes.iter_mut().zip(&baseline.modes) {
        let dot: f64 = new.shape.iter().zip(&old.shape).map(|(a, b)| a * b).sum();
        if dot < 0.0 {
            new.shape.iter_mut().for_each(|x| *x = -*x);
        }
    }
    Ok(m)
}

/// The absolute step Δp of a relative step on `blade`.
pub fn absolute_step(param: DesignParameter, blade: &Blade, relative_step: f64) -> f64 {
    relative_step * param.value(blade)
}

/// (out(+) − out(−)) / (2Δp), poles paired with the baseline's.
pub fn central_difference(
    baseline: &Poles,
    plus: &AnalysisOutputs,
    minus: &AnalysisOutputs,
    dp: f64,
) -> Result<FdDerivatives, crate::linear::LinearError> {
    let pp = match_poles(baseline, &plus.poles)?;
    let pm = match_poles(baseline, &minus.poles)?;
    let d_lambda = (0..baseline.len())
        .map(|i| (plus.poles.poles[pp[i]].lambda - minus.poles.poles[pm[i]].lambda) / (2.0 * dp))
        .collect();
    let diff = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some((a - b) / (2.0 * dp)),
        _ => None,
    };
    let hq = plus
        .hq
        .iter()
        .zip(&minus.hq)
        .map(|(p, m)| match (p, m) {
            (Some(p), Some(m)) => Some(HqValues {
                omega_bw: diff(p.omega_bw, m.omega_bw),
                omega_bw_phase: diff(p.omega_bw_phase, m.omega_bw_phase),
                omega_bw_gain: diff(p.omega_bw_gain, m.omega_bw_gain),
                omega_180: diff(p.omega_180, m.omega_180),
                tau_p: diff(p.tau_p, m.tau_p),
                tau_p_two_point: diff(p.tau_p_two_point, m.tau_p_two_point),
                tau_p_least_squares: diff(p.tau_p_least_squares, m.tau_p_least_squares),
                distance: diff(p.distance, m.distance),
            }),
            _ => None,
        })
        .collect();
    Ok(FdDerivatives { d_lambda, hq })
}
