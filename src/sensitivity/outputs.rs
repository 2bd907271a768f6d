//! What the sensitivities are taken of: the poles of the averaged model and,
//! per ADS-33 axis, the attitude-response metrics (docs/model.md §6.1), with the
//! per-baseline contexts that turn ∂A/∂p, ∂B/∂p into metric derivatives
//! (Eq. 3-6). The same evaluation serves the baseline, the finite-difference
//! comparators' perturbed models and the tests.
use crate::hq::{HqChannelEvaluation, HqSensitivityContext};
use crate::linear::Poles;
use crate::linear::linearize::LinearModel;
use crate::model::Helicopter;
use crate::pipeline::{hq_stage, poles_stage};

/// The hq stage's types, owned by [`crate::pipeline`]; re-exported here under their old
/// paths.
pub use crate::pipeline::{AxisEvaluation, HqSetup, OutputsError};

/// [`crate::pipeline::hq_stage`] under its old name.
pub use crate::pipeline::hq_stage as evaluate_axes;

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

/// The baseline evaluation of every axis (None for an axis whose metrics
/// could not be evaluated).
pub struct Evaluated {
    pub outputs: AnalysisOutputs,
    pub evaluations: Vec<Option<AxisEvaluation>>,
}

/// Poles and per-axis ADS-33 metrics of a linear model: the pipeline's
/// [`poles_stage`] and [`hq_stage`].
pub fn evaluate_outputs(
    heli: &Helicopter,
    lin: &LinearModel,
    setup: &HqSetup,
) -> Result<Evaluated, OutputsError> {
    let poles = poles_stage(heli, lin)?;
    let evaluations = hq_stage(lin, &poles.eigen, setup)?;
    let hq = evaluations
        .iter()
        .map(|e| e.as_ref().map(|e| hq_values(&e.evaluation)))
        .collect();
    Ok(Evaluated {
        outputs: AnalysisOutputs { poles, hq },
        evaluations,
    })
}

/// The values the comparators difference.
pub fn hq_values(e: &HqChannelEvaluation) -> HqValues {
    let m = &e.metrics;
    let ls = match m.least_squares_reading {
        crate::hq::LeastSquaresReading::FitAt2w180 => m.tau_p_ls_fit_at_2w180,
        crate::hq::LeastSquaresReading::HalfSlope => m.tau_p_ls_half_slope,
    };
    HqValues {
        omega_bw: m.omega_bw,
        omega_bw_phase: m.omega_bw_phase,
        omega_bw_gain: m.omega_bw_gain,
        omega_180: m.omega_180,
        tau_p: m.tau_p,
        tau_p_two_point: m.tau_p_two_point,
        tau_p_least_squares: ls,
        distance: e
            .assessments
            .first()
            .and_then(|(_, a)| a.as_ref().map(|a| a.level1.distance)),
    }
}

/// The sensitivity context of an axis evaluation (D against its Level 1 boundary).
pub fn hq_context(e: &AxisEvaluation) -> HqSensitivityContext {
    e.evaluation.sensitivity_context(0)
}
