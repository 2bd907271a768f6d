//! What the sensitivities are taken of: the poles of the averaged model and,
//! per ADS-33 axis, the attitude-response metrics (docs/model.md §6.1), with the
//! per-baseline contexts that turn ∂A/∂p, ∂B/∂p into metric derivatives
//! (Eq. 3-6). The same evaluation serves the baseline, the finite-difference
//! comparators' perturbed models and the tests.
use super::finite_difference::{AnalysisOutputs, HqValues};
use crate::hq::{
    Axis, EvaluationOptions, HqChannelEvaluation, HqError, HqSensitivityContext, ResponseType,
    attitude_channel, attitude_modal_model, evaluate_modal_channel,
};
use crate::linear::linearize::LinearModel;
use crate::linear::{EigenAnalysis, Frame, LinearError, Poles};
use crate::model::Helicopter;

/// Which metrics to evaluate: axes, flight regime, MTE class and options.
#[derive(Debug, Clone)]
pub struct HqSetup {
    pub axes: Vec<Axis>,
    pub regime: String,
    pub mte: String,
    pub options: EvaluationOptions,
}

/// One axis evaluated: the metrics and, when the boundary set of the
/// requested MTE class exists for the regime, the Level assessment.
pub struct AxisEvaluation {
    pub evaluation: HqChannelEvaluation,
    /// False: no `mte` boundary for the regime; metrics only (no D, no Level).
    pub boundary_found: bool,
}

/// The baseline evaluation of every axis (None for an axis whose metrics
/// could not be evaluated).
pub struct Evaluated {
    pub outputs: AnalysisOutputs,
    pub evaluations: Vec<Option<AxisEvaluation>>,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputsError {
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error(transparent)]
    Hq(#[from] HqError),
}

/// ADS-33 metrics (rate response, bare airframe) of every axis of `setup`,
/// sharing the eigen-decomposition of A with the poles.
pub fn evaluate_axes(
    lin: &LinearModel,
    eigen: &EigenAnalysis,
    setup: &HqSetup,
) -> Result<Vec<Option<AxisEvaluation>>, OutputsError> {
    let ss = attitude_modal_model(&lin.a, &lin.b, eigen, &setup.options.modal)?;
    let mut out = Vec::new();
    for &axis in &setup.axes {
        let (input, output) = attitude_channel(axis);
        let eval = |mte: &str| {
            evaluate_modal_channel(
                &ss,
                input,
                output,
                ResponseType::Rate,
                axis,
                &setup.regime,
                Some(mte),
                &setup.options,
            )
        };
        out.push(match eval(&setup.mte) {
            Ok(e) => Some(AxisEvaluation {
                evaluation: e,
                boundary_found: true,
            }),
            Err(HqError::NoBoundary { .. }) => {
                // metrics without a Level: no boundary of this class for the regime
                eval("target_acquisition").ok().map(|mut e| {
                    e.assessments = vec![(setup.mte.clone(), None)];
                    AxisEvaluation {
                        evaluation: e,
                        boundary_found: false,
                    }
                })
            }
            Err(e) => return Err(e.into()),
        });
    }
    Ok(out)
}

/// Poles and per-axis ADS-33 metrics of a linear model.
pub fn evaluate_outputs(
    heli: &Helicopter,
    lin: &LinearModel,
    setup: &HqSetup,
) -> Result<Evaluated, OutputsError> {
    let poles = Poles::new(lin.a.as_ref(), &heli.layout, Frame::Multiblade, heli.omega)?;
    let evaluations = evaluate_axes(lin, &poles.eigen, setup)?;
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
