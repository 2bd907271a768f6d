//! ADS-33 handling-qualities metrics of a linear model and their sensitivities (paper Eq. 2-6):
//! exact single-channel frequency response, ω180 / phase and gain bandwidth / phase delay τp,
//! Level boundaries as data with the distance D from Level 1, and the derivatives of all of them
//! with respect to a design parameter from ∂A/∂p, ∂B/∂p (docs/model.md §6).
//!
//! Submodules: [`state_space`] (model + JSON reader), [`response`] (G(iω), Eq. 2-3),
//! [`metrics`] (bandwidth, τp), [`boundary`] (Level boundaries, D, Eq. 5-6),
//! [`sensitivity`] (metric derivatives), [`switch_margin`] (how far a design is from the
//! switches of its metrics, in design units).
//!
//! Entry points:
//! - [`evaluate_channel`]: one channel of a [`StateSpace`] (decomposes A itself).
//! - [`evaluate_state_space_file`]: `rotorsweep hq --state-space FILE`; decomposes A as the
//!   poles do, so it gives the sweep's numbers for the model `rotorsweep linearize` writes.
//! - Several channels of one model share one decomposition of A: build a [`ModalStateSpace`]
//!   once — from an existing `linear::EigenAnalysis` of A (e.g. `linear::Poles::eigen`, so the
//!   poles and ADS-33 use one eigen-decomposition) with [`ModalStateSpace::from_eigen`] or
//!   [`attitude_modal_model`] — and call [`evaluate_modal_channel`] per channel (channels are
//!   cheap views: O(n²) set-up and a few spot-check solves). [`evaluate_axes`] does this for
//!   the attitude axes of a helicopter's averaged model.
//! - The shipped boundary sets are parsed once per process
//!   ([`BoundarySet::shipped_cached`]); a user boundary file is read on every evaluation.
//!
//! Results of the shared path equal those of [`evaluate_channel`] to round-off: the modal
//! basis differs only in V⁻¹ = Wᴴ instead of an LU inverse of V, and the values every
//! metric is solved on come from the same direct solves (tests/hq_shared.rs; ω_BW, τp and D
//! of the shipped helicopters agree to ~1e-12 relative, the crossings' root tolerance).

pub mod boundary;
pub mod metrics;
pub mod response;
pub mod sensitivity;
pub mod state_space;
pub mod switch_margin;

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::linear::EigenAnalysis;

pub use boundary::{
    Axis, BoundaryDistance, BoundaryPoint, BoundarySet, ClosestFeature, DistanceScaling,
    LevelAssessment, LevelBoundary, assess_level,
};
pub use metrics::{
    ANCHOR_FACTOR, Anchor, BandwidthLimit, DEFAULT_BRANCH_ZETA, DEFAULT_FRAGILE_ZETA,
    DEFAULT_OMEGA_MIN_RAD_S, DEFAULT_SHORT_TERM_CUTOFF_RAD_S, FragileRoot, GAIN_SEARCH_FLOOR_RAD_S,
    HqMetrics, HqNote, HqOptions, LeastSquaresReading, PhaseFit, PhaseFitRule, Switch, anchor_of,
    anchor_phase, hq_metrics, short_term_phase,
};
pub use response::{
    ChannelModel, Factors, FnResponse, FrequencyResponse, MARKOV_ZERO_TOL, ModalOptions,
    ModalStateSpace, RationalDelay, ResponseMethod, zeros_by_qz, zeros_by_reduction,
};
pub use sensitivity::{
    HqMetric, HqMetricDerivatives, HqSensitivityContext, SensitivityPlan, hq_metric_derivatives,
    metric_derivatives_from_samples, metric_derivatives_with,
};
pub use state_space::{
    ResponseType, StateSpace, StateSpaceFile, parse_state_space_json, read_state_space_file,
};
pub use switch_margin::{
    DEFAULT_SWITCH_STEP, DesignStep, SwitchCandidate, SwitchMargin, SwitchMeasure, ZeroSensitivity,
    nearest_along, nearest_switch, switch_within,
};

/// Errors of the handling-qualities module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HqError {
    /// A file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// File.
        file: String,
        /// OS message.
        reason: String,
    },
    /// A value in an input file (or in-memory input) is wrong.
    #[error("{file}: key `{key}`: {reason}")]
    Input {
        /// File (or `<in memory>`).
        file: String,
        /// Key path.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// No boundary for the requested (axis, regime, mte).
    #[error(
        "no Level boundary for axis {axis}, regime {regime}, mte {mte} (available: {available})"
    )]
    NoBoundary {
        /// Axis.
        axis: String,
        /// Regime.
        regime: String,
        /// MTE.
        mte: String,
        /// Available MTE names.
        available: String,
    },
    /// A numerical kernel failed.
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// One row of the `hq` table (docs/interface.md), plus `regime` and `status`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HqRow {
    /// `pitch` | `roll`.
    pub axis: String,
    /// Mission-task-element class (boundary set name).
    pub mte: String,
    /// Flight regime of the boundaries (extension).
    pub regime: String,
    /// ω_BW [rad/s].
    pub omega_bw_rad_s: Option<f64>,
    /// Phase bandwidth [rad/s].
    pub omega_bw_phase_rad_s: Option<f64>,
    /// Gain bandwidth [rad/s].
    pub omega_bw_gain_rad_s: Option<f64>,
    /// `phase` | `gain`.
    pub limited_by: Option<String>,
    /// ω180 [rad/s].
    pub omega_180_rad_s: Option<f64>,
    /// τp [s].
    pub tau_p_s: Option<f64>,
    /// `linear` | `least_squares`.
    pub phase_fit: Option<String>,
    /// Signed distance from the Level 1 boundary (+ inside), scaled units (see the boundary file).
    pub distance_level1: Option<f64>,
    /// Level 1, 2, 3.
    pub level: Option<i64>,
    /// Frequency where the phase branch is fixed [rad/s].
    pub phase_anchor_rad_s: f64,
    /// Lightly damped or RHP poles and zeros in [ω180, 2ω180], `; `-separated (empty: none).
    pub fragile_poles_zeros: String,
    /// Their number.
    pub n_fragile_poles_zeros: i64,
    /// Switches within their margin, `;`-separated (empty: none).
    pub near_switch: String,
    /// Signed first-order relative change of `switch_margin_parameter` of
    /// `switch_margin_element` that reaches the nearest switch ([`switch_margin`]); None
    /// without sensitivities or without a switch the parameters move.
    pub switch_margin_rel: Option<f64>,
    /// That switch (`near_switch` spelling).
    pub switch_margin_switch: Option<String>,
    /// `GJ` | `EI_flap` | `EI_lag`.
    pub switch_margin_parameter: Option<String>,
    /// Element (0: the uniform change of the whole blade).
    pub switch_margin_element: Option<i64>,
    /// Sensitivity method of the derivatives (`total`, else `semi_analytical`).
    pub switch_margin_method: Option<String>,
    /// Signed first-order relative change of the design scale `switch_margin_design` (one
    /// the sweep varies) that reaches the nearest switch along it.
    pub switch_margin_design_rel: Option<f64>,
    /// That scale's design column (`gj_scale`, `station2_ei_flap_scale`, …).
    pub switch_margin_design: Option<String>,
    /// False when a switch lies within the sweep's step (with [`Self::switch_margin`]), or,
    /// without sensitivities, when `near_switch` is not empty.
    pub smooth: bool,
    /// `ok`, or the notes (missing crossings, unverified boundaries) joined by `;`.
    pub status: String,
}

/// The JSON document of `rotorsweep hq --format json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HqRows {
    /// Rows.
    pub rows: Vec<HqRow>,
}

/// Options of a full evaluation.
#[derive(Debug, Clone, Default)]
pub struct EvaluationOptions {
    /// Metric options.
    pub metrics: HqOptions,
    /// Modal fast path options.
    pub modal: ModalOptions,
    /// A user boundary file replacing the shipped sets.
    pub boundary_file: Option<PathBuf>,
    /// Flight regime override (else the file's `regime`, else `hover_low_speed`).
    pub regime: Option<String>,
}

/// Metrics of one channel and its Level assessments, one per MTE class.
#[derive(Debug, Clone)]
pub struct HqChannelEvaluation {
    /// Prepared channel (kept for the sensitivities).
    pub model: ChannelModel,
    /// Metrics.
    pub metrics: HqMetrics,
    /// Axis.
    pub axis: Axis,
    /// Regime.
    pub regime: String,
    /// (mte, assessment) — the assessment is None when ω_BW or τp is missing.
    pub assessments: Vec<(String, Option<LevelAssessment>)>,
    /// Whether the boundary set used is verified.
    pub boundaries_verified: bool,
}

impl HqChannelEvaluation {
    /// The `hq` table rows, one per MTE class.
    pub fn rows(&self) -> Vec<HqRow> {
        let m = &self.metrics;
        let mut notes: Vec<String> = m.notes.iter().map(|n| n.to_string()).collect();
        if !self.boundaries_verified {
            notes.push("boundaries_unverified".into());
        }
        let status = if notes.is_empty() {
            "ok".to_string()
        } else {
            notes.join(";")
        };
        self.assessments
            .iter()
            .map(|(mte, a)| HqRow {
                axis: self.axis.as_str().into(),
                mte: mte.clone(),
                regime: self.regime.clone(),
                omega_bw_rad_s: m.omega_bw,
                omega_bw_phase_rad_s: m.omega_bw_phase,
                omega_bw_gain_rad_s: m.omega_bw_gain,
                limited_by: m.limited_by.map(|l| match l {
                    BandwidthLimit::Phase => "phase".into(),
                    BandwidthLimit::Gain => "gain".into(),
                }),
                omega_180_rad_s: m.omega_180,
                tau_p_s: m.tau_p,
                phase_fit: m.phase_fit.map(|f| match f {
                    PhaseFit::Linear => "linear".into(),
                    PhaseFit::LeastSquares => "least_squares".into(),
                }),
                distance_level1: a.map(|a| a.level1.distance),
                level: a.and_then(|a| a.level.map(i64::from)),
                phase_anchor_rad_s: m.phase_anchor,
                fragile_poles_zeros: m
                    .fragile
                    .iter()
                    .map(|r| r.to_string())
                    .collect::<Vec<_>>()
                    .join("; "),
                n_fragile_poles_zeros: m.fragile.len() as i64,
                near_switch: m
                    .near_switch
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(";"),
                switch_margin_rel: None,
                switch_margin_switch: None,
                switch_margin_parameter: None,
                switch_margin_element: None,
                switch_margin_method: None,
                switch_margin_design_rel: None,
                switch_margin_design: None,
                smooth: m.smooth(),
                status: status.clone(),
            })
            .collect()
    }

    /// Reusable sensitivity context for MTE `index` (D derivative against its boundary).
    pub fn sensitivity_context(&self, index: usize) -> HqSensitivityContext {
        let d = self
            .assessments
            .get(index)
            .and_then(|(_, a)| a.as_ref().map(|a| a.level1));
        HqSensitivityContext::new(&self.model, &self.metrics, d.as_ref())
    }
}

/// Loads the boundary sets: the user file if given, else the shipped ones.
pub fn load_boundaries(options: &EvaluationOptions) -> Result<Vec<BoundarySet>, HqError> {
    boundary_sets(options).map(Cow::into_owned)
}

/// The boundary sets without copying the cached shipped ones.
fn boundary_sets(options: &EvaluationOptions) -> Result<Cow<'static, [BoundarySet]>, HqError> {
    match &options.boundary_file {
        Some(p) => Ok(Cow::Owned(vec![BoundarySet::from_path(p)?])),
        None => BoundarySet::shipped_cached().map(Cow::Borrowed),
    }
}

/// The attitude-response model of a helicopter's averaged linear model
/// ẋ = Ax + Bu (states of `linear::StateLayout`, controls θ0, θ1c, θ1s,
/// θ0_TR): outputs are all states; the lateral-cyclic column is negated so
/// that a positive input rolls right, as a pilot's right stick does
/// (θ1c > 0 raises the pitch over the tail and rolls the helicopter left).
pub fn attitude_model(a: &faer::Mat<f64>, b: &faer::Mat<f64>) -> Result<StateSpace, HqError> {
    let n = a.nrows();
    let mut inputs = b.clone();
    for c in 0..b.ncols() {
        let sign = attitude_input_sign(c);
        for i in 0..n {
            inputs[(i, c)] *= sign;
        }
    }
    StateSpace::new(
        a.clone(),
        inputs,
        faer::Mat::identity(n, n),
        faer::Mat::zeros(n, b.ncols()),
    )
}

/// Sign of control column `c` in [`attitude_model`]: −1 for the lateral
/// cyclic (a positive input rolls right), +1 otherwise. Derivatives of B
/// map to the attitude model with the same sign.
pub fn attitude_input_sign(c: usize) -> f64 {
    if c == 1 { -1.0 } else { 1.0 }
}

/// [`attitude_model`] with the decomposition of A taken from `eigen` (an
/// [`EigenAnalysis`] of `a`, e.g. the poles'), shared by all its channels.
pub fn attitude_modal_model(
    a: &faer::Mat<f64>,
    b: &faer::Mat<f64>,
    eigen: &EigenAnalysis,
    options: &ModalOptions,
) -> Result<ModalStateSpace, HqError> {
    ModalStateSpace::from_eigen(attitude_model(a, b)?, eigen, options)
}

/// (input, output) of an axis in [`attitude_model`]: pitch θ/θ1s, roll φ/(−θ1c).
pub fn attitude_channel(axis: Axis) -> (usize, usize) {
    match axis {
        Axis::Pitch => (2, 7),
        Axis::Roll => (1, 6),
    }
}

/// Metrics and Level assessment of channel (input, output) of `model`; `mte` None = every
/// MTE class available for (axis, regime). Decomposes A for this one channel; for several
/// channels of one model see [`evaluate_modal_channel`].
#[allow(clippy::too_many_arguments)]
pub fn evaluate_channel(
    model: &StateSpace,
    input: usize,
    output: usize,
    response: ResponseType,
    axis: Axis,
    regime: &str,
    mte: Option<&str>,
    options: &EvaluationOptions,
) -> Result<HqChannelEvaluation, HqError> {
    let sets = boundary_sets(options)?;
    let channel = ChannelModel::new(model, input, output, &options.modal)?;
    evaluate_prepared(channel, &sets, response, axis, regime, mte, options)
}

/// [`evaluate_channel`] on a channel of a model whose decomposition is already made (the
/// modal options are those `model` was built with; `options.modal` is not used).
#[allow(clippy::too_many_arguments)]
pub fn evaluate_modal_channel(
    model: &ModalStateSpace,
    input: usize,
    output: usize,
    response: ResponseType,
    axis: Axis,
    regime: &str,
    mte: Option<&str>,
    options: &EvaluationOptions,
) -> Result<HqChannelEvaluation, HqError> {
    let sets = boundary_sets(options)?;
    let channel = model.channel(input, output)?;
    evaluate_prepared(channel, &sets, response, axis, regime, mte, options)
}

/// ADS-33 evaluation of the attitude `axes` ([`attitude_channel`]) of a helicopter's averaged
/// linear model (A, B) whose eigen-decomposition `eigen` (of `a`, e.g. `linear::Poles::eigen`)
/// is reused: one shared decomposition, one evaluation per axis, in the order given. The
/// first error (e.g. no boundary for an axis) is returned; to handle errors per axis, build
/// [`attitude_modal_model`] and call [`evaluate_modal_channel`] per axis.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_axes(
    eigen: &EigenAnalysis,
    a: &faer::Mat<f64>,
    b: &faer::Mat<f64>,
    axes: &[Axis],
    response: ResponseType,
    regime: &str,
    mte: Option<&str>,
    options: &EvaluationOptions,
) -> Result<Vec<HqChannelEvaluation>, HqError> {
    let model = attitude_modal_model(a, b, eigen, &options.modal)?;
    axes.iter()
        .map(|&axis| {
            let (input, output) = attitude_channel(axis);
            evaluate_modal_channel(&model, input, output, response, axis, regime, mte, options)
        })
        .collect()
}

/// Boundary look-up first (a missing one costs no metrics), then metrics and assessments.
fn evaluate_prepared(
    channel: ChannelModel,
    sets: &[BoundarySet],
    response: ResponseType,
    axis: Axis,
    regime: &str,
    mte: Option<&str>,
    options: &EvaluationOptions,
) -> Result<HqChannelEvaluation, HqError> {
    let available: Vec<String> = {
        let mut v: Vec<String> = sets
            .iter()
            .flat_map(|s| s.mte_names(axis, regime))
            .collect();
        v.sort();
        v.dedup();
        v
    };
    let wanted: Vec<String> = match mte {
        Some(name) => vec![name.to_string()],
        None => available.clone(),
    };
    if wanted.is_empty() {
        return Err(HqError::NoBoundary {
            axis: axis.as_str().into(),
            regime: regime.into(),
            mte: "<any>".into(),
            available: format!(
                "none: the boundary set(s) have no {} boundary for {regime}",
                axis.as_str()
            ),
        });
    }
    let mut found = Vec::with_capacity(wanted.len());
    for name in wanted {
        let hit = sets
            .iter()
            .find_map(|s| s.find(axis, regime, &name).map(|f| (s, f)));
        let Some((set, (l1, l2))) = hit else {
            return Err(HqError::NoBoundary {
                axis: axis.as_str().into(),
                regime: regime.into(),
                mte: name,
                available: if available.is_empty() {
                    format!(
                        "none: the boundary set(s) have no {} boundary for {regime}",
                        axis.as_str()
                    )
                } else {
                    available.join(", ")
                },
            });
        };
        found.push((name, set, l1, l2));
    }
    let metrics = hq_metrics(&channel, response, &options.metrics);
    let mut assessments = Vec::with_capacity(found.len());
    let mut verified = true;
    for (name, set, l1, l2) in found {
        verified &= set.verified;
        let a = match (metrics.omega_bw, metrics.tau_p) {
            (Some(w), Some(t)) => Some(assess_level(w, t, l1, l2, set.distance_scaling)),
            _ => None,
        };
        assessments.push((name, a));
    }
    Ok(HqChannelEvaluation {
        model: channel,
        metrics,
        axis,
        regime: regime.to_string(),
        assessments,
        boundaries_verified: verified,
    })
}

/// `rotorsweep hq --state-space FILE`: reads the state-space JSON of docs/interface.md and
/// returns the `hq` rows (one per MTE class when `mte` is None). A is decomposed as the poles
/// decompose it ([`EigenAnalysis`]), so the result equals the sweep's for the same model.
pub fn evaluate_state_space_file(
    path: &Path,
    axis: Axis,
    mte: Option<&str>,
    options: &EvaluationOptions,
) -> Result<Vec<HqRow>, HqError> {
    let file = read_state_space_file(path)?;
    let regime = options
        .regime
        .clone()
        .or(file.regime.clone())
        .unwrap_or_else(|| "hover_low_speed".into());
    // the decomposition the poles use (left and right eigenvectors, V⁻¹ = Wᴴ), so that a
    // model written by `rotorsweep linearize` gives the sweep's `hq` row bit for bit
    let eigen = EigenAnalysis::new(file.model.a.as_ref())
        .map_err(|e| HqError::Numerical(format!("eigen-decomposition of A failed: {e}")))?;
    let model = ModalStateSpace::from_eigen(file.model, &eigen, &options.modal)?;
    let eval = evaluate_modal_channel(
        &model,
        file.input,
        file.output,
        file.response,
        axis,
        &regime,
        mte,
        options,
    )?;
    Ok(eval.rows())
}
