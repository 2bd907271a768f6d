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
use crate::linear::linearize::{LinearizeError, LinearizeOptions, linearize};
use crate::linear::{LinearError, Poles, match_poles};
use crate::model::aero::Airfoil;
use crate::model::{Helicopter, ModelError};
use crate::trim::{FlightCondition, TrimError, TrimOptions, TrimSolution, trim};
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
    #[error(transparent)]
    Linear(#[from] LinearError),
}

/// The outputs of the baseline with `param` changed by a relative step `h`.
pub fn perturbed_outputs(
    base: &Baseline<'_>,
    comparator: Comparator,
    param: DesignParameter,
    h: f64,
) -> Result<AnalysisOutputs, FdError> {
    let blade = param.perturbed(&base.heli.blade, h);
    let airfoil: Box<dyn Airfoil> = Box::new(base.airfoil.clone());
    let (heli, own_trim) = match comparator {
        Comparator::NoRetrim => (
            Helicopter::with_modes(base.config, blade, base.modes, airfoil)?,
            None,
        ),
        Comparator::Retrim => {
            let theta = base.config.rotor.reference_collective_deg.to_radians();
            let modes = aligned_modes(&blade, base.heli.omega, theta, base.modes)?;
            let heli = Helicopter::with_modes(base.config, blade, &modes, airfoil)?;
            let sol = trim(&heli, base.condition, base.trim_options)?;
            (heli, Some(sol))
        }
    };
    let sol = own_trim.as_ref().unwrap_or(base.trim);
    let lin = linearize(&heli, sol, base.linearize_options)?;
    Ok(evaluate_outputs(&heli, &lin, base.hq)?.outputs)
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

/// The handling-qualities values of one axis that are differenced.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HqValues {
    pub omega_bw: Option<f64>,
    pub omega_bw_phase: Option<f64>,
    pub omega_bw_gain: Option<f64>,
    pub omega_180: Option<f64>,
    /// τp of the branch the metrics use.
    pub tau_p: Option<f64>,
    pub tau_p_two_point: Option<f64>,
    /// τp of the least-squares branch (the reading in use).
    pub tau_p_least_squares: Option<f64>,
    pub distance: Option<f64>,
}

/// What one analysis gives the comparators: its poles and, per axis, its metrics.
pub struct AnalysisOutputs {
    pub poles: Poles,
    pub hq: Vec<Option<HqValues>>,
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
