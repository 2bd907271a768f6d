//! What the sensitivities are taken of: the poles of the averaged model and,
//! per ADS-33 axis, the attitude-response metrics (DESIGN.md §6.1), with the
//! per-baseline contexts that turn ∂A/∂p, ∂B/∂p into metric derivatives
//! (Eq. 3-6). The same evaluation serves the baseline, the finite-difference
//! comparators' perturbed models and the tests.
use super::finite_difference::{AnalysisOutputs, HqValues};
use crate::hq::{
    Axis, EvaluationOptions, HqChannelEvaluation, HqError, HqSensitivityContext, ResponseType,
    attitude_channel, attitude_model, evaluate_channel,
};
use crate::linear::linearize::LinearModel;
use crate::linear::{Frame, LinearError, Poles};
use crate::model::Helicopter;
use faer::Mat;

/// Which metrics to evaluate: axes, flight regime, MTE class and options.
#[derive(Debug, Clone)]
pub struct HqSetup {
    pub axes: Vec<Axis>,
    pub regime: String,
    pub mte: String,
    pub options: EvaluationOptions,
}

/// The baseline evaluation of every axis (None for an axis whose metrics or
/// Level boundary could not be evaluated).
pub struct Evaluated {
    pub outputs: AnalysisOutputs,
    pub evaluations: Vec<Option<HqChannelEvaluation>>,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputsError {
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error(transparent)]
    Hq(#[from] HqError),
}

/// Poles and per-axis ADS-33 metrics (rate response, bare airframe) of a linear model.
pub fn evaluate_outputs(
    heli: &Helicopter,
    lin: &LinearModel,
    setup: &HqSetup,
) -> Result<Evaluated, OutputsError> {
    let poles = Poles::new(lin.a.as_ref(), &heli.layout, Frame::Multiblade, heli.omega)?;
    let ss = attitude_model(&lin.a, &lin.b)?;
    let mut evaluations = Vec::new();
    for &axis in &setup.axes {
        let (input, output) = attitude_channel(axis);
        let eval = evaluate_channel(
            &ss,
            input,
            output,
            ResponseType::Rate,
            axis,
            &setup.regime,
            Some(&setup.mte),
            &setup.options,
        );
        evaluations.push(match eval {
            Ok(e) => Some(e),
            Err(HqError::NoBoundary { .. }) => None,
            Err(e) => return Err(e.into()),
        });
    }
    let hq = evaluations
        .iter()
        .map(|e| e.as_ref().map(hq_values))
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
pub fn hq_context(e: &HqChannelEvaluation) -> HqSensitivityContext {
    e.sensitivity_context(0)
}

/// ∂B of the attitude model from ∂B of the helicopter model: the lateral
/// cyclic column is negated as in [`attitude_model`].
pub fn attitude_input_derivative(d_b: &Mat<f64>) -> Mat<f64> {
    let mut out = d_b.clone();
    for i in 0..out.nrows() {
        out[(i, 1)] = -out[(i, 1)];
    }
    out
}
