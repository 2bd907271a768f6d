//! Sweep specs (docs/interface.md, "Sweep spec"): the TOML a user writes, read in
//! two stages — a raw serde record of what was written (unknown keys are
//! errors, with the closest valid key suggested), then a validated [`Spec`]
//! whose every error names the file, the key with its line and column, and
//! what is wrong.
use crate::blade::structure::StiffnessProperty;
use crate::config::locate;
use crate::config::{self, Configuration};
use crate::hq::HqMetric;
use crate::linear::floquet::{DEFAULT_FLOQUET_SAMPLES, Stability};
use crate::sensitivity::DesignParameter;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a spec a problem is: file, dotted key, line and column (the
/// configuration's location type; `from_set` is always `None` here).
pub type SpecLocation = config::Location;

/// Errors reading or validating a sweep spec.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpecError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{location}: {reason}")]
    Invalid {
        location: SpecLocation,
        reason: String,
    },
    /// A configuration named in `configurations` failed to load or validate.
    #[error("{location}: {source}")]
    Configuration {
        location: SpecLocation,
        #[source]
        source: Box<config::ConfigError>,
    },
}

impl SpecError {
    /// The key path the error is about, if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            SpecError::Invalid { location, .. } | SpecError::Configuration { location, .. } => {
                Some(&location.key)
            }
            _ => None,
        }
    }
    /// The 1-based (line, column) of the error, if known.
    pub fn line_column(&self) -> Option<(usize, usize)> {
        match self {
            SpecError::Invalid { location, .. } | SpecError::Configuration { location, .. } => {
                location.line_column
            }
            _ => None,
        }
    }
}

// ---------------------------------------------------------------- raw stage

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: String,
    configurations: Vec<String>,
    speeds_kt: Vec<f64>,
    #[serde(default)]
    design: RawDesign,
    #[serde(default)]
    analysis: AnalysisSettings,
    #[serde(default)]
    sensitivities: SensitivitySettings,
    #[serde(default)]
    hq: HqSettings,
}

fn one_list() -> Vec<f64> {
    vec![1.0]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    #[serde(default = "one_list")]
    gj_scale: Vec<f64>,
    #[serde(default = "one_list")]
    ei_flap_scale: Vec<f64>,
    #[serde(default = "one_list")]
    ei_lag_scale: Vec<f64>,
    #[serde(default)]
    station: Vec<RawStation>,
}

impl Default for RawDesign {
    fn default() -> Self {
        RawDesign {
            gj_scale: one_list(),
            ei_flap_scale: one_list(),
            ei_lag_scale: one_list(),
            station: Vec::new(),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStation {
    elements: Vec<usize>,
    #[serde(default = "one_list")]
    gj_scale: Vec<f64>,
    #[serde(default = "one_list")]
    ei_flap_scale: Vec<f64>,
    #[serde(default = "one_list")]
    ei_lag_scale: Vec<f64>,
}

// ---------------------------------------------------------- validated stage

/// `[analysis]`: numerical settings of every baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSettings {
    /// Number of blade modes kept, N_m (default 6).
    #[serde(default = "default_modes")]
    pub modes: usize,
    /// Harmonics of the harmonic-balance trim (default 4).
    #[serde(default = "default_harmonics")]
    pub harmonics: usize,
    /// Azimuths of the periodic linearization, N_ψ (default 8).
    #[serde(default = "default_azimuths")]
    pub azimuths: usize,
    /// Last step run for every baseline (default `sensitivities`): `modes`
    /// (blade modes only), `trim`, `poles` (linearization and poles), `hq` or
    /// `sensitivities` (the `[sensitivities]` section).
    #[serde(default)]
    pub through: Step,
    /// Start every baseline's trim from the converged trim of the nominal design of
    /// the same configuration and speed (its unknowns and a fresh Jacobian, mapped to
    /// the baseline's blade modes), not from the rigid-blade estimate (default true).
    #[serde(default = "default_warm_start")]
    pub warm_start: bool,
    /// Converged trims have a scaled residual below this (the `trim_residual`
    /// column's norm), besides a Newton step below 1e-9 (default 1e-8).
    #[serde(default = "default_trim_tolerance")]
    pub trim_tolerance: f64,
    /// How the linearization's Jacobians are formed: `exact` (dual numbers,
    /// the default) or `finite_difference` (central differences).
    #[serde(default)]
    pub linearization: crate::linear::linearize::LinearizationMethod,
    /// Which poles the `poles` table holds: `averaged` (default), `floquet` (the
    /// Floquet exponents of the periodic model) or `both` (docs/model.md §5.4).
    /// Left out of the serialized spec at its default, so that fingerprints of
    /// earlier datasets are unchanged.
    #[serde(default, skip_serializing_if = "is_averaged")]
    pub stability: Stability,
    /// Azimuth samples M per period (1/N_b rev) of the Floquet analysis (default
    /// [`DEFAULT_FLOQUET_SAMPLES`]): its linearization runs at M·N_b azimuths.
    #[serde(
        default = "default_floquet_samples",
        skip_serializing_if = "is_default_floquet_samples"
    )]
    pub floquet_samples: usize,
}

fn is_averaged(s: &Stability) -> bool {
    *s == Stability::Averaged
}
fn default_floquet_samples() -> usize {
    DEFAULT_FLOQUET_SAMPLES
}
fn is_default_floquet_samples(m: &usize) -> bool {
    *m == DEFAULT_FLOQUET_SAMPLES
}

fn default_warm_start() -> bool {
    true
}
fn default_trim_tolerance() -> f64 {
    crate::trim::TrimOptions::default().residual_tolerance
}

/// The steps of a baseline's analysis, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Step {
    Modes,
    Trim,
    Poles,
    Hq,
    /// Semi-analytical sensitivities and the requested comparators (default).
    #[default]
    Sensitivities,
}

fn default_modes() -> usize {
    6
}
fn default_harmonics() -> usize {
    4
}
fn default_azimuths() -> usize {
    8
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            modes: default_modes(),
            harmonics: default_harmonics(),
            azimuths: default_azimuths(),
            through: Step::default(),
            warm_start: default_warm_start(),
            trim_tolerance: default_trim_tolerance(),
            linearization: Default::default(),
            stability: Stability::default(),
            floquet_samples: default_floquet_samples(),
        }
    }
}

/// A blade design parameter that sensitivities are taken with respect to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SensitivityParameter {
    #[serde(rename = "GJ")]
    Gj,
    #[serde(rename = "EI_flap")]
    EiFlap,
    #[serde(rename = "EI_lag")]
    EiLag,
}

impl SensitivityParameter {
    /// The name used in the spec and in the `parameter` column.
    pub fn as_str(self) -> &'static str {
        match self {
            SensitivityParameter::Gj => "GJ",
            SensitivityParameter::EiFlap => "EI_flap",
            SensitivityParameter::EiLag => "EI_lag",
        }
    }
}

/// How a sensitivity is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensitivityMethod {
    /// The paper's semi-analytical derivatives (Eq. 10-12, 18, 26-29).
    SemiAnalytical,
    /// Finite difference keeping the baseline trim.
    FdNoRetrim,
    /// Finite difference re-trimming the perturbed design.
    FdRetrim,
    /// The derivative with the trim and the blade modes moving with the
    /// design (`sensitivity::total`): what `fd_retrim` approximates.
    Total,
}

impl SensitivityMethod {
    /// The name used in the spec and in the `method` column.
    pub fn as_str(self) -> &'static str {
        match self {
            SensitivityMethod::SemiAnalytical => "semi_analytical",
            SensitivityMethod::FdNoRetrim => "fd_no_retrim",
            SensitivityMethod::FdRetrim => "fd_retrim",
            SensitivityMethod::Total => "total",
        }
    }
}

fn all_parameters() -> Vec<SensitivityParameter> {
    vec![
        SensitivityParameter::Gj,
        SensitivityParameter::EiFlap,
        SensitivityParameter::EiLag,
    ]
}
fn default_methods() -> Vec<SensitivityMethod> {
    vec![SensitivityMethod::SemiAnalytical]
}
fn default_steps() -> Vec<f64> {
    vec![1e-4]
}

/// `[sensitivities]`: which derivatives every baseline computes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySettings {
    /// Default: all of `GJ`, `EI_flap`, `EI_lag`.
    #[serde(default = "all_parameters")]
    pub parameters: Vec<SensitivityParameter>,
    /// Default: `["semi_analytical"]`.
    #[serde(default = "default_methods")]
    pub methods: Vec<SensitivityMethod>,
    /// Relative steps of the finite-difference methods (default `[1e-4]`).
    #[serde(default = "default_steps")]
    pub fd_steps: Vec<f64>,
    /// Elements of the analytical sensitivities (1-based; 0 = the
    /// spanwise-uniform change; `"a-b"` a span, the same relative change on
    /// elements a…b). Default: 0 and every element.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elements: Option<Vec<ElementEntry>>,
    /// Elements of the finite-difference comparators, the same forms
    /// (default `[0]`: each costs two re-analyses per step).
    #[serde(default = "default_fd_elements")]
    pub fd_elements: Vec<ElementEntry>,
    /// Relative changes Δ of the uniform change (element 0) of every
    /// parameter at which the poles are linearly extrapolated the paper's way,
    /// as the eigenvalues of A + (∂A/∂p)·Δ·p (Eq. 30-31; table
    /// `extrapolated_poles`). Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extrapolation_steps: Vec<f64>,
    /// The outputs whose derivatives are wanted (default: all): pole labels
    /// with `*` and `?` globs (`"rotor.lag1.*"`, `"body.*"`), `"hq"` or one
    /// axis (`"hq.pitch"`), `"trim"`, `"power"`. The total method's cost
    /// follows the request ([`OutputRequest`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Vec<String>>,
}

/// `[sensitivities] outputs` resolved: which derivatives a baseline forms
/// and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRequest {
    /// Pole-label globs (empty: no pole asked for).
    pub poles: Vec<String>,
    /// Axes whose metrics are asked for (None: every axis of `[hq]`).
    pub axes: Option<Vec<HqAxis>>,
    /// Axes of `axes` of which only some metrics are asked for
    /// (`"hq.pitch.distance"`), with those metrics; an axis asked for whole
    /// (`"hq.pitch"`, `"hq"`) is not here.
    pub metrics: Vec<(HqAxis, Vec<HqMetric>)>,
    pub trim: bool,
    pub power: bool,
}

impl OutputRequest {
    /// Everything.
    pub fn all() -> Self {
        OutputRequest {
            poles: vec!["*".into()],
            axes: None,
            metrics: Vec::new(),
            trim: true,
            power: true,
        }
    }

    /// The request of `[sensitivities] outputs` (None: everything); an
    /// entry that is neither a keyword nor a pole-label glob is an error
    /// naming it.
    pub fn parse(outputs: Option<&[String]>) -> Result<Self, (usize, String)> {
        let Some(list) = outputs else {
            return Ok(Self::all());
        };
        let mut r = OutputRequest {
            poles: Vec::new(),
            axes: Some(Vec::new()),
            metrics: Vec::new(),
            trim: false,
            power: false,
        };
        let mut whole: Vec<HqAxis> = Vec::new();
        let axis_of = |name: &str| match name {
            "pitch" => Some(HqAxis::Pitch),
            "roll" => Some(HqAxis::Roll),
            _ => None,
        };
        for (i, o) in list.iter().enumerate() {
            let mut parts = o.split('.');
            let hq = (parts.next(), parts.next(), parts.next(), parts.next());
            match o.as_str() {
                "hq" => r.axes = None,
                "trim" => r.trim = true,
                "power" => r.power = true,
                g if g.starts_with("hq") => {
                    // (axis, Some(metric) alone or None for the whole axis)
                    let (axis, metric) = match hq {
                        (Some("hq"), Some(a), None, None) => (axis_of(a), Some(None)),
                        (Some("hq"), Some(a), Some(m), None) => {
                            (axis_of(a), HqMetric::parse(m).map(Some))
                        }
                        _ => (None, None),
                    };
                    let (Some(axis), Some(metric)) = (axis, metric) else {
                        return Err((i, format!("{g:?}: {}", hq_outputs_help())));
                    };
                    if let Some(a) = &mut r.axes
                        && !a.contains(&axis)
                    {
                        a.push(axis);
                    }
                    match metric {
                        None => whole.push(axis),
                        Some(m) => match r.metrics.iter_mut().find(|(a, _)| *a == axis) {
                            Some((_, ms)) => ms.push(m),
                            None => r.metrics.push((axis, vec![m])),
                        },
                    }
                }
                g if g.starts_with("body")
                    || g.starts_with("rotor")
                    || g.starts_with("inflow")
                    || g.starts_with('*')
                    || g.starts_with('?') =>
                {
                    r.poles.push(g.to_string())
                }
                g => {
                    return Err((
                        i,
                        format!(
                            "{g:?} is not an output: pole labels (body.*, rotor.*, inflow.*, globs with * and ?), \"hq\", \"hq.pitch\", \"hq.roll\", \"hq.<axis>.<metric>\", \"trim\" or \"power\""
                        ),
                    ));
                }
            }
        }
        if r.axes.is_none() {
            r.metrics.clear();
        } else {
            r.metrics.retain(|(a, _)| !whole.contains(a));
        }
        Ok(r)
    }

    /// The metrics of `axis` asked for alone (None: the whole axis, or not
    /// asked for: see [`Self::wants_axis_named`]).
    pub fn metrics_of(&self, axis: &str) -> Option<&[HqMetric]> {
        self.metrics
            .iter()
            .find(|(a, _)| a.as_str() == axis)
            .map(|(_, m)| m.as_slice())
    }

    /// Whether `axis` is asked for whole (every metric, and its switch
    /// margins).
    pub fn wants_whole_axis(&self, axis: &str) -> bool {
        self.wants_axis_named(axis) && self.metrics_of(axis).is_none()
    }

    /// Whether the pole labelled `label` is asked for.
    pub fn wants_pole(&self, label: &str) -> bool {
        self.poles.iter().any(|g| glob_match(g, label))
    }

    /// Whether the metrics of `axis` are asked for.
    pub fn wants_axis(&self, axis: HqAxis) -> bool {
        self.axes.as_ref().is_none_or(|a| a.contains(&axis))
    }

    /// [`Self::wants_axis`] by the axis' name (`pitch`, `roll`).
    pub fn wants_axis_named(&self, axis: &str) -> bool {
        self.axes
            .as_ref()
            .is_none_or(|a| a.iter().any(|x| x.as_str() == axis))
    }
}

/// What an hq output may be (the error of one that is not).
fn hq_outputs_help() -> String {
    let metrics: Vec<&str> = HqMetric::ALL.iter().map(|m| m.name()).collect();
    format!(
        "an hq output is \"hq\", \"hq.pitch\", \"hq.roll\" or \"hq.<axis>.<metric>\" with a metric of {}",
        metrics.join(", ")
    )
}

/// Whether `text` matches `pattern`, `*` any run of characters, `?` one.
pub fn glob_match(pattern: &str, text: &str) -> bool {
    let (p, t): (Vec<char>, Vec<char>) = (pattern.chars().collect(), text.chars().collect());
    // the last `*` seen and the text position it was tried at
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < t.len() {
        if i < p.len() && (p[i] == '?' || p[i] == t[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

fn default_fd_elements() -> Vec<ElementEntry> {
    vec![ElementEntry::Element(0)]
}

/// An entry of `[sensitivities] elements` or `fd_elements`: one element
/// (1-based, 0 = the uniform change) or a span `"a-b"`, the same relative
/// change of the property on elements a…b (a station multiplier's
/// derivative: one direction of the total method for the whole span).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ElementEntry {
    Element(usize),
    Span(String),
}

impl ElementEntry {
    /// (first, last) elements; `None` if a span's text is not `"a-b"` with
    /// 1 ≤ a ≤ b.
    pub fn bounds(&self) -> Option<(usize, usize)> {
        match self {
            ElementEntry::Element(e) => Some((*e, *e)),
            ElementEntry::Span(text) => {
                let (a, b) = text.split_once('-')?;
                let (a, b) = (a.trim().parse().ok()?, b.trim().parse().ok()?);
                (1 <= a && a <= b).then_some((a, b))
            }
        }
    }

    /// The design parameter of `property` this entry names (validated bounds).
    pub fn parameter(&self, property: StiffnessProperty) -> DesignParameter {
        let (first, last) = self
            .bounds()
            .expect("sensitivity elements validated with the spec");
        if first == last {
            DesignParameter::new(property, first)
        } else {
            DesignParameter::span(property, first, last)
        }
    }
}

impl SensitivitySettings {
    /// The analytical methods' parameters of `property` for a blade of `n`
    /// elements (default: the uniform change and every element).
    pub fn analytical_parameters(
        &self,
        property: StiffnessProperty,
        n: usize,
    ) -> Vec<DesignParameter> {
        match &self.elements {
            Some(list) => list.iter().map(|e| e.parameter(property)).collect(),
            None => (0..=n).map(|e| DesignParameter::new(property, e)).collect(),
        }
    }
}

impl Default for SensitivitySettings {
    fn default() -> Self {
        SensitivitySettings {
            parameters: all_parameters(),
            methods: default_methods(),
            fd_steps: default_steps(),
            elements: None,
            fd_elements: default_fd_elements(),
            extrapolation_steps: Vec::new(),
            outputs: None,
        }
    }
}

/// A handling-qualities axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HqAxis {
    Pitch,
    Roll,
}

impl HqAxis {
    pub fn as_str(self) -> &'static str {
        match self {
            HqAxis::Pitch => "pitch",
            HqAxis::Roll => "roll",
        }
    }
}

/// ADS-33 boundary sets a spec may name in `hq.mte`.
/// ADS-33 boundary sets a spec may name in `hq.mte` (the shipped sets of
/// data/ads33; forward flight has `target_acquisition` only).
pub const MTE_NAMES: &[&str] = &[
    "target_acquisition",
    "all_other_uce1_attended",
    "all_other_divided_attention",
];

fn default_axes() -> Vec<HqAxis> {
    vec![HqAxis::Pitch, HqAxis::Roll]
}
fn default_mte() -> String {
    "target_acquisition".to_string()
}

/// `[hq]`: ADS-33 metrics computed for every baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HqSettings {
    /// Default: `["pitch", "roll"]`.
    #[serde(default = "default_axes")]
    pub axes: Vec<HqAxis>,
    /// Boundary set (default `target_acquisition`; see [`MTE_NAMES`]).
    #[serde(default = "default_mte")]
    pub mte: String,
    /// Lowest frequency of the phase tracking, rad/s (default 1.0); the
    /// branch is fixed by the phase anchor, so any value in (0, 1] gives the
    /// same metrics.
    #[serde(default = "default_omega_min")]
    pub omega_min_rad_s: f64,
    /// A user's Level-boundary file (the format of data/ads33/*.toml) replacing the
    /// shipped sets; a relative path is resolved next to the spec.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundaries: Option<String>,
}

fn default_omega_min() -> f64 {
    crate::hq::DEFAULT_OMEGA_MIN_RAD_S
}

impl Default for HqSettings {
    fn default() -> Self {
        HqSettings {
            axes: default_axes(),
            mte: default_mte(),
            omega_min_rad_s: default_omega_min(),
            boundaries: None,
        }
    }
}

/// A station-wise design block: scales applied to a set of elements, each
/// list a dimension of the design grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StationBlock {
    /// 1-based element indices, element 1 at the root.
    pub elements: Vec<usize>,
    pub gj_scale: Vec<f64>,
    pub ei_flap_scale: Vec<f64>,
    pub ei_lag_scale: Vec<f64>,
}

/// The design grid: the cartesian product of every list.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignGrid {
    pub gj_scale: Vec<f64>,
    pub ei_flap_scale: Vec<f64>,
    pub ei_lag_scale: Vec<f64>,
    pub stations: Vec<StationBlock>,
}

/// One configuration of the sweep: its name (the configuration's own `name`,
/// the `configuration` column), the entry as written in the spec (shipped
/// name or path) and the validated nominal configuration.
#[derive(Debug, Clone)]
pub struct SpecConfiguration {
    pub name: String,
    pub source: String,
    pub config: Configuration,
}

/// A file the results of a sweep depend on (a configuration, an airfoil
/// table), with a fingerprint of its content: `--resume` into a folder whose
/// inputs have changed since is refused, naming the file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// What the file is, e.g. `configuration bo105`, `airfoil of bo105`.
    pub role: String,
    /// The path as used, or `NAME (shipped)` for data embedded in the binary.
    pub file: String,
    /// 64-bit FNV-1a of the file's bytes, 16 hex digits.
    pub fingerprint: String,
}

/// A validated sweep spec.
#[derive(Debug, Clone)]
pub struct Spec {
    /// Output folder name.
    pub name: String,
    /// The file the spec was read from (for messages and the manifest).
    pub file: String,
    /// The spec's text as written (copied into the manifest).
    pub text: String,
    pub configurations: Vec<SpecConfiguration>,
    pub speeds_kt: Vec<f64>,
    pub design: DesignGrid,
    pub analysis: AnalysisSettings,
    pub sensitivities: SensitivitySettings,
    pub hq: HqSettings,
    /// Every input file, by content (configurations, then their airfoils,
    /// then a user's Level-boundary file).
    pub inputs: Vec<InputFile>,
    /// What is merely unusual in the spec and its configurations (computed
    /// as given): one located line each, printed by the CLI and kept in the
    /// manifest.
    pub warnings: Vec<String>,
}

/// Bounds of a plan checked before anything is expanded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most baselines a plan may have (`--max-baselines`).
    pub max_baselines: usize,
}

/// Default of `--max-baselines`: a plan of this many baselines takes about
/// 150 MB before anything runs (one key and its design values per baseline;
/// `run` of such a spec measured at a 148 MB peak before its first baseline).
pub const DEFAULT_MAX_BASELINES: usize = 1_000_000;

/// Most baselines any plan may have (the tables' row buffers number
/// baselines in 32 bits).
pub const MAX_BASELINES: usize = u32::MAX as usize;

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_baselines: DEFAULT_MAX_BASELINES,
        }
    }
}

/// Most values of `[sensitivities] fd_steps` and `extrapolation_steps`
/// (each value multiplies every baseline's rows).
pub const MAX_STEPS: usize = 64;

/// Smallest relative finite-difference step: below it the perturbed
/// stiffness differs from the nominal in its last few digits only, and the
/// difference of outputs computed to about 1e-12 relative is rounding.
pub const MIN_FD_STEP: f64 = 1e-10;

/// Trim azimuths N_ψ of every baseline (the trim's default).
pub const TRIM_AZIMUTHS: usize = 24;

/// Most azimuths of the periodic linearization a spec or `linearize` takes.
pub const MAX_LINEARIZATION_AZIMUTHS: usize = 360;

/// Flight speeds accepted, knots (as a configuration's `flight.speed_kt`).
pub const SPEED_KT: (f64, f64) = (0.0, 250.0);

/// Whether N_ψ trim azimuths resolve H harmonics. The harmonic-balance
/// residual (trim module) samples the blade equations at N_ψ azimuths and
/// projects them on 1, cos nψ, sin nψ for n ≤ H. The equations hold products
/// of up to four harmonic series of order H (the aerodynamic load ~ U²·α with
/// elastic velocities in U and elastic pitch in α, rotated by the elastic
/// slopes), so with the test harmonic the integrands reach order 5H, and a
/// sum over N_ψ equally spaced samples is exact only below order N_ψ:
/// N_ψ > 5H (24 azimuths: H ≤ 4). N_ψ ≤ 2H is singular outright: the
/// highest harmonics are not independent at the samples.
pub fn trim_resolution(harmonics: usize, azimuths: usize) -> Result<(), String> {
    if azimuths > 5 * harmonics {
        return Ok(());
    }
    let most = azimuths.saturating_sub(1) / 5;
    Err(format!(
        "{harmonics} harmonics cannot be resolved by {azimuths} trim azimuths: the harmonic-balance \
         integrands (products of up to four harmonic series times the test harmonic) alias unless \
         N_ψ > 5·H, so {azimuths} azimuths take H ≤ {most}{}",
        if azimuths <= 2 * harmonics {
            " (and N_ψ ≤ 2·H makes the trim equations singular)"
        } else {
            ""
        }
    ))
}

/// 64-bit FNV-1a of `bytes`, as 16 hex digits.
pub fn content_fingerprint(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl Spec {
    /// Reads and validates a spec file. Relative configuration paths are
    /// looked up next to the spec first, then from the working directory.
    pub fn load(path: &Path) -> Result<Spec, SpecError> {
        Spec::load_with(path, Limits::default())
    }

    /// [`Spec::load`] with other [`Limits`].
    pub fn load_with(path: &Path, limits: Limits) -> Result<Spec, SpecError> {
        let file = path.display().to_string();
        let text = config::read_text_limited(path, config::MAX_INPUT_BYTES).map_err(|source| {
            SpecError::Io {
                file: file.clone(),
                source,
            }
        })?;
        Spec::parse_with(&file, &text, path.parent(), limits)
    }

    /// Parses and validates spec text labelled `file`.
    pub fn parse(file: &str, text: &str, base_dir: Option<&Path>) -> Result<Spec, SpecError> {
        Spec::parse_with(file, text, base_dir, Limits::default())
    }

    /// [`Spec::parse`] with other [`Limits`].
    pub fn parse_with(
        file: &str,
        text: &str,
        base_dir: Option<&Path>,
        limits: Limits,
    ) -> Result<Spec, SpecError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| deserialize_error(file, text, &e))?;
        let mut v = Validator {
            file,
            text,
            limits,
            warnings: Vec::new(),
        };
        v.check(raw, base_dir)
    }

    /// The number of baselines (validated: at most [`Limits::max_baselines`]).
    pub fn baseline_count(&self) -> usize {
        grid_size(self.configurations.len(), &self.speeds_kt, &self.design).unwrap_or(usize::MAX)
    }
}

/// The lists of a design grid, outermost first, with their keys.
fn grid_lists<'a>(
    gj: &'a [f64],
    eif: &'a [f64],
    eil: &'a [f64],
    stations: impl Iterator<Item = [&'a [f64]; 3]>,
) -> Vec<(String, usize)> {
    let mut lists = vec![
        ("design.gj_scale".to_string(), gj.len()),
        ("design.ei_flap_scale".to_string(), eif.len()),
        ("design.ei_lag_scale".to_string(), eil.len()),
    ];
    for (b, s) in stations.enumerate() {
        for (name, list) in ["gj_scale", "ei_flap_scale", "ei_lag_scale"].iter().zip(s) {
            lists.push((format!("design.station[{b}].{name}"), list.len()));
        }
    }
    lists
}

/// Configurations × speeds × design points, `None` on overflow.
fn grid_size(configurations: usize, speeds: &[f64], d: &DesignGrid) -> Option<usize> {
    let lists = grid_lists(
        &d.gj_scale,
        &d.ei_flap_scale,
        &d.ei_lag_scale,
        d.stations
            .iter()
            .map(|s| [&s.gj_scale[..], &s.ei_flap_scale[..], &s.ei_lag_scale[..]]),
    );
    lists
        .iter()
        .try_fold(configurations.checked_mul(speeds.len())?, |n, (_, l)| {
            n.checked_mul(*l)
        })
}

impl Spec {}

struct Validator<'a> {
    file: &'a str,
    text: &'a str,
    limits: Limits,
    /// Located warnings collected on the way.
    warnings: Vec<String>,
}

impl Validator<'_> {
    fn location(&self, key: &str) -> SpecLocation {
        SpecLocation {
            file: self.file.to_string(),
            key: key.to_string(),
            line_column: locate::locate(self.text, key),
            from_set: None,
        }
    }

    fn invalid(&self, key: &str, reason: impl Into<String>) -> SpecError {
        SpecError::Invalid {
            location: self.location(key),
            reason: reason.into(),
        }
    }

    /// A non-empty list of distinct values, each satisfying `ok` (the
    /// repeats found by sorting: a list may be long).
    fn values(
        &self,
        key: &str,
        values: &[f64],
        ok: impl Fn(f64) -> bool,
        what: &str,
    ) -> Result<(), SpecError> {
        if values.is_empty() {
            return Err(self.invalid(key, "must list at least one value"));
        }
        for (i, &x) in values.iter().enumerate() {
            if !x.is_finite() || !ok(x) {
                return Err(self.invalid(&format!("{key}[{i}]"), format!("{x} is not {what}")));
            }
        }
        if let Some(i) = first_repeat(values) {
            return Err(self.invalid(
                &format!("{key}[{i}]"),
                format!(
                    "{} is listed twice (every value must be distinct)",
                    values[i]
                ),
            ));
        }
        Ok(())
    }

    fn warn(&mut self, key: &str, reason: impl std::fmt::Display) {
        let location = self.location(key);
        self.warnings.push(format!("{location}: {reason}"));
    }

    fn scales(&self, key: &str, values: &[f64]) -> Result<(), SpecError> {
        self.values(key, values, |x| x > 0.0, "a positive scale (> 0)")
    }

    fn check(&mut self, mut raw: RawSpec, base_dir: Option<&Path>) -> Result<Spec, SpecError> {
        let name = raw.name.trim();
        if let Some(reason) = config::safe_name_problem(name) {
            return Err(self.invalid(
                "name",
                format!("cannot be the output folder name: {reason}"),
            ));
        }
        if name.starts_with('_') {
            return Err(self.invalid(
                "name",
                format!("`{name}` cannot be the output folder name: it starts with `_` (folders readers skip)"),
            ));
        }

        if raw.configurations.is_empty() {
            return Err(self.invalid(
                "configurations",
                format!(
                    "must list at least one configuration (shipped: {})",
                    config::shipped_names().join(", ")
                ),
            ));
        }
        let mut configurations: Vec<SpecConfiguration> = Vec::new();
        let mut inputs: Vec<InputFile> = Vec::new();
        for (i, c) in raw.configurations.iter().enumerate() {
            let key = format!("configurations[{i}]");
            if raw.configurations[..i].contains(c) {
                return Err(self.invalid(&key, format!("`{c}` is listed twice")));
            }
            let resolved = resolve_configuration(c, base_dir);
            let (config, config_warnings) =
                config::load_with_warnings(&resolved, &[]).map_err(|source| match source {
                    config::ConfigError::Unknown { .. } => {
                        let mut reason = format!(
                            "unknown configuration `{c}`: not a shipped name ({}) and no such file",
                            config::shipped_names().join(", ")
                        );
                        if let Some(s) = config::closest(c, config::shipped_names()) {
                            reason.push_str(&format!("; did you mean `{s}`?"));
                        }
                        self.invalid(&key, reason)
                    }
                    source => SpecError::Configuration {
                        location: self.location(&key),
                        source: Box::new(source),
                    },
                })?;
            if let Some(other) = configurations.iter().position(|o| o.name == config.name) {
                return Err(self.invalid(
                    &key,
                    format!(
                        "configuration name `{}` is already used by configurations[{other}]; names label the rows and must be distinct",
                        config.name
                    ),
                ));
            }
            self.warnings.extend(
                config_warnings
                    .iter()
                    .map(|w| format!("{w} (configurations[{i}])")),
            );
            inputs.extend(configuration_inputs(c, &resolved, &config));
            configurations.push(SpecConfiguration {
                name: config.name.clone(),
                source: c.clone(),
                config,
            });
        }

        let (lo, hi) = SPEED_KT;
        self.values(
            "speeds_kt",
            &raw.speeds_kt,
            |x| (lo..=hi).contains(&x),
            &format!("a flight speed in [{lo}, {hi}] kt (non-negative, as a configuration's flight.speed_kt)"),
        )?;

        let d = &raw.design;
        self.scales("design.gj_scale", &d.gj_scale)?;
        self.scales("design.ei_flap_scale", &d.ei_flap_scale)?;
        self.scales("design.ei_lag_scale", &d.ei_lag_scale)?;
        let mut stations = Vec::new();
        for (b, s) in d.station.iter().enumerate() {
            let p = |f: &str| format!("design.station[{b}].{f}");
            if s.elements.is_empty() {
                return Err(self.invalid(&p("elements"), "must list at least one element"));
            }
            for (j, &e) in s.elements.iter().enumerate() {
                let key = format!("design.station[{b}].elements[{j}]");
                for c in &configurations {
                    let n = config::element_count(&c.config);
                    if e == 0 || e > n {
                        return Err(self.invalid(
                            &key,
                            format!(
                                "element {e} is outside the blade of `{}` (elements are 1…{n}, 1 at the root)",
                                c.name
                            ),
                        ));
                    }
                }
                if s.elements[..j].contains(&e) {
                    return Err(self.invalid(&key, format!("element {e} is listed twice")));
                }
            }
            self.scales(&p("gj_scale"), &s.gj_scale)?;
            self.scales(&p("ei_flap_scale"), &s.ei_flap_scale)?;
            self.scales(&p("ei_lag_scale"), &s.ei_lag_scale)?;
            stations.push(StationBlock {
                elements: s.elements.clone(),
                gj_scale: s.gj_scale.clone(),
                ei_flap_scale: s.ei_flap_scale.clone(),
                ei_lag_scale: s.ei_lag_scale.clone(),
            });
        }

        self.plan_size(configurations.len(), &raw.speeds_kt, d)?;
        self.stiffness_magnitudes(&configurations, d)?;

        let a = &raw.analysis;
        for (key, n) in [
            ("analysis.modes", a.modes),
            ("analysis.harmonics", a.harmonics),
            ("analysis.azimuths", a.azimuths),
        ] {
            if n == 0 {
                return Err(self.invalid(key, "must be at least 1"));
            }
        }
        for c in &configurations {
            let most = max_modes(&c.config);
            if a.modes > most {
                return Err(self.invalid(
                    "analysis.modes",
                    format!(
                        "{} blade modes requested, but `{}` takes at most {most} (the coupled model keeps at most {MAX_MODES}; its blade has {} free degrees of freedom)",
                        a.modes,
                        c.name,
                        free_dofs(&c.config)
                    ),
                ));
            }
        }
        trim_resolution(a.harmonics, TRIM_AZIMUTHS).map_err(|reason| {
            self.invalid(
                "analysis.harmonics",
                format!("{reason} (every baseline's trim uses {TRIM_AZIMUTHS})"),
            )
        })?;
        if !(a.trim_tolerance.is_finite() && a.trim_tolerance > 0.0 && a.trim_tolerance <= 1e-4) {
            return Err(self.invalid(
                "analysis.trim_tolerance",
                format!(
                    "must lie in (0, 1e-4] (a scaled residual: forces per weight, modal forces per Ω²√m_b·R), got {}",
                    a.trim_tolerance
                ),
            ));
        }
        if a.azimuths > MAX_LINEARIZATION_AZIMUTHS {
            return Err(self.invalid(
                "analysis.azimuths",
                format!(
                    "at most {MAX_LINEARIZATION_AZIMUTHS} linearization azimuths (one per degree), got {}",
                    a.azimuths
                ),
            ));
        }

        if a.floquet_samples == 0 {
            return Err(self.invalid("analysis.floquet_samples", "must be at least 1"));
        }
        for c in &configurations {
            let nb = c.config.rotor.blades;
            if a.floquet_samples * nb > MAX_LINEARIZATION_AZIMUTHS {
                return Err(self.invalid(
                    "analysis.floquet_samples",
                    format!(
                        "{} samples per blade passage make {} linearization azimuths for the {nb} blades of `{}`; at most {MAX_LINEARIZATION_AZIMUTHS} (one per degree)",
                        a.floquet_samples,
                        a.floquet_samples * nb,
                        c.name
                    ),
                ));
            }
        }
        if a.stability == Stability::Floquet && !raw.sensitivities.extrapolation_steps.is_empty() {
            return Err(self.invalid(
                "sensitivities.extrapolation_steps",
                "extrapolates the averaged model's poles, which analysis.stability = \"floquet\" does not report (use \"both\")",
            ));
        }

        let s = &raw.sensitivities;
        if let Some(list) = &s.outputs {
            if list.is_empty() {
                return Err(self.invalid(
                    "sensitivities.outputs",
                    "must name at least one output (leave the key out for all)",
                ));
            }
            distinct(self, "sensitivities.outputs", list)?;
            OutputRequest::parse(Some(list))
                .map_err(|(i, e)| self.invalid(&format!("sensitivities.outputs[{i}]"), e))?;
        }
        distinct(self, "sensitivities.parameters", &s.parameters)?;
        distinct(self, "sensitivities.methods", &s.methods)?;
        let uses_fd = s.methods.iter().any(|m| {
            matches!(
                m,
                SensitivityMethod::FdNoRetrim | SensitivityMethod::FdRetrim
            )
        });
        if uses_fd || !s.fd_steps.is_empty() {
            self.values(
                "sensitivities.fd_steps",
                &s.fd_steps,
                |x| x > 0.0 && x < 1.0,
                "a relative step in (0, 1)",
            )?;
            self.at_most(MAX_STEPS, "sensitivities.fd_steps", s.fd_steps.len())?;
            for (i, &h) in s.fd_steps.iter().enumerate() {
                if h < MIN_FD_STEP {
                    return Err(self.invalid(
                        &format!("sensitivities.fd_steps[{i}]"),
                        format!(
                            "{h:e} is below {MIN_FD_STEP:e}: the perturbed stiffness p·(1 ± {h:e}) differs from p in its last digits only, and the difference of outputs computed to about 1e-12 relative is rounding, not a derivative"
                        ),
                    ));
                }
            }
            let tolerance = raw.analysis.trim_tolerance;
            if s.methods.contains(&SensitivityMethod::FdRetrim)
                && let Some((i, h)) = s
                    .fd_steps
                    .iter()
                    .enumerate()
                    .find(|(_, h)| tolerance / **h > 1e-3)
            {
                let h = *h;
                self.warn(
                    &format!("sensitivities.fd_steps[{i}]"),
                    format!(
                        "fd_retrim at step {h:e} with trim_tolerance {tolerance:e}: the differences carry the re-trims' residual noise, of order tolerance/step = {:.1e} relative; computed as given",
                        tolerance / h
                    ),
                );
            }
        }

        if !s.extrapolation_steps.is_empty() {
            if !s.methods.contains(&SensitivityMethod::SemiAnalytical)
                && !s.methods.contains(&SensitivityMethod::Total)
            {
                return Err(self.invalid(
                    "sensitivities.extrapolation_steps",
                    "needs the semi_analytical or total method in sensitivities.methods",
                ));
            }
            self.values(
                "sensitivities.extrapolation_steps",
                &s.extrapolation_steps,
                |x| x != 0.0 && x.abs() < 1.0,
                "a nonzero relative change in (−1, 1)",
            )?;
            self.at_most(
                MAX_STEPS,
                "sensitivities.extrapolation_steps",
                s.extrapolation_steps.len(),
            )?;
        }

        for (key, list) in [
            ("sensitivities.elements", s.elements.as_deref()),
            ("sensitivities.fd_elements", Some(s.fd_elements.as_slice())),
        ] {
            let Some(list) = list else { continue };
            if list.is_empty() {
                return Err(self.invalid(key, "must list at least one element (0 = uniform)"));
            }
            for (j, entry) in list.iter().enumerate() {
                let Some((first, e)) = entry.bounds() else {
                    let text = match entry {
                        ElementEntry::Span(t) => format!("{t:?}"),
                        ElementEntry::Element(e) => e.to_string(),
                    };
                    return Err(self.invalid(
                        &format!("{key}[{j}]"),
                        format!(
                            "{text} is neither an element (an integer, 0 = the uniform change) nor a span \"a-b\" with 1 ≤ a ≤ b"
                        ),
                    ));
                };
                // (3 and "3-3" are one entry)
                if list[..j].iter().any(|o| o.bounds() == Some((first, e))) {
                    return Err(self.invalid(&format!("{key}[{j}]"), "listed twice"));
                }
                for c in &configurations {
                    let n = config::element_count(&c.config);
                    if e > n {
                        return Err(self.invalid(
                            &format!("{key}[{j}]"),
                            format!(
                                "element {e} is outside the blade of `{}` (elements are 1…{n}, 1 at the root; 0 = the uniform change)",
                                c.name
                            ),
                        ));
                    }
                }
            }
        }

        if let Some(b) = raw.hq.boundaries.clone() {
            let mut path = PathBuf::from(&b);
            if path.is_relative()
                && let Some(dir) = base_dir
            {
                path = dir.join(path);
            }
            let set = crate::hq::BoundarySet::from_path(&path)
                .map_err(|e| self.invalid("hq.boundaries", e.to_string()))?;
            inputs.push(InputFile {
                role: "Level-boundary file".into(),
                file: path.display().to_string(),
                fingerprint: std::fs::read(&path)
                    .map(|b| content_fingerprint(&b))
                    .unwrap_or_else(|e| format!("unreadable: {e}")),
            });
            let mut names: Vec<String> = set
                .boundaries
                .iter()
                .filter(|l| l.level == 1)
                .map(|l| l.mte.clone())
                .collect();
            names.sort();
            names.dedup();
            if !names.contains(&raw.hq.mte) {
                return Err(self.invalid(
                    "hq.mte",
                    format!(
                        "`{}` has no boundary in {} ({})",
                        raw.hq.mte,
                        path.display(),
                        if names.is_empty() {
                            "it has no Level 1 boundary at all, so no class".to_string()
                        } else {
                            format!("classes there: {}", names.join(", "))
                        }
                    ),
                ));
            }
            raw.hq.boundaries = Some(path.display().to_string());
        }
        let h = &raw.hq;
        distinct(self, "hq.axes", &h.axes)?;
        if h.boundaries.is_none() && !MTE_NAMES.contains(&h.mte.as_str()) {
            let mut reason = format!(
                "unknown boundary set `{}`; one of {}",
                h.mte,
                MTE_NAMES.join(", ")
            );
            if let Some(s) = config::closest(&h.mte, MTE_NAMES.iter().copied()) {
                reason.push_str(&format!("; did you mean `{s}`?"));
            }
            return Err(self.invalid("hq.mte", reason));
        }
        if !(h.omega_min_rad_s.is_finite() && h.omega_min_rad_s > 0.0 && h.omega_min_rad_s < 100.0)
        {
            return Err(self.invalid(
                "hq.omega_min_rad_s",
                format!("must lie in (0, 100) rad/s, got {}", h.omega_min_rad_s),
            ));
        }

        Ok(Spec {
            name: name.to_string(),
            file: self.file.to_string(),
            text: self.text.to_string(),
            configurations,
            speeds_kt: raw.speeds_kt,
            design: DesignGrid {
                gj_scale: raw.design.gj_scale,
                ei_flap_scale: raw.design.ei_flap_scale,
                ei_lag_scale: raw.design.ei_lag_scale,
                stations,
            },
            analysis: raw.analysis,
            sensitivities: raw.sensitivities,
            hq: raw.hq,
            inputs,
            warnings: std::mem::take(&mut self.warnings),
        })
    }

    /// At most `most` values in the list `key`.
    fn at_most(&self, most: usize, key: &str, n: usize) -> Result<(), SpecError> {
        if n > most {
            return Err(self.invalid(
                key,
                format!("lists {n} values; at most {most} (each multiplies every baseline's rows)"),
            ));
        }
        Ok(())
    }

    /// The plan's size, counted with overflow checks before anything is
    /// expanded, against [`Limits::max_baselines`]; the error names the
    /// longest list.
    fn plan_size(
        &self,
        configurations: usize,
        speeds: &[f64],
        d: &RawDesign,
    ) -> Result<(), SpecError> {
        let lists = grid_lists(
            &d.gj_scale,
            &d.ei_flap_scale,
            &d.ei_lag_scale,
            d.station
                .iter()
                .map(|s| [&s.gj_scale[..], &s.ei_flap_scale[..], &s.ei_lag_scale[..]]),
        );
        let points = lists.iter().try_fold(1usize, |n, (_, l)| n.checked_mul(*l));
        let total = points.and_then(|p| p.checked_mul(configurations)?.checked_mul(speeds.len()));
        let most = self.limits.max_baselines.min(MAX_BASELINES);
        if total.is_some_and(|t| t <= most) {
            return Ok(());
        }
        let (key, _) = lists
            .iter()
            .cloned()
            .chain([("speeds_kt".to_string(), speeds.len())])
            .max_by_key(|(_, n)| *n)
            .expect("lists are never empty");
        let count = |x: Option<usize>| x.map_or("more than 2^64".to_string(), |n| n.to_string());
        Err(self.invalid(
            &key,
            format!(
                "the plan has {} baselines = {configurations} configuration(s) × {} speed(s) × {} design point(s), more than the limit of {most}{}; shorten the longest list (this one) or split the sweep",
                count(total),
                speeds.len(),
                count(points),
                if most < MAX_BASELINES {
                    format!(" (`--max-baselines` raises it, up to {MAX_BASELINES})")
                } else {
                    String::new()
                }
            ),
        ))
    }

    /// Every element's stiffness at the extremes of the design grid against
    /// the configuration bounds: outside [`config::STIFFNESS_RATIO_COMPUTABLE`]
    /// an error, outside [`config::STIFFNESS_RATIO`] a warning (the first
    /// one), naming the scale that takes an element outside.
    fn stiffness_magnitudes(
        &mut self,
        configurations: &[SpecConfiguration],
        d: &RawDesign,
    ) -> Result<(), SpecError> {
        let names = ["GJ", "EI_flap", "EI_lag"];
        let keys = ["gj_scale", "ei_flap_scale", "ei_lag_scale"];
        let extremes = |v: &[f64]| -> [(usize, f64); 2] {
            let mut lo_i = 0;
            let mut hi_i = 0;
            for (i, x) in v.iter().enumerate() {
                if *x < v[lo_i] {
                    lo_i = i;
                }
                if *x > v[hi_i] {
                    hi_i = i;
                }
            }
            [(lo_i, v[lo_i]), (hi_i, v[hi_i])]
        };
        let mut warned = false;
        for c in configurations {
            for (e, (ratios, reference)) in config::element_stiffness_ratios(&c.config)
                .iter()
                .enumerate()
            {
                for p in 0..3 {
                    let uniform = [&d.gj_scale, &d.ei_flap_scale, &d.ei_lag_scale][p];
                    let blocks: Vec<(usize, &Vec<f64>)> = d
                        .station
                        .iter()
                        .enumerate()
                        .filter(|(_, s)| s.elements.contains(&(e + 1)))
                        .map(|(b, s)| (b, [&s.gj_scale, &s.ei_flap_scale, &s.ei_lag_scale][p]))
                        .collect();
                    for end in 0..2 {
                        for (range, error) in [
                            (config::STIFFNESS_RATIO_COMPUTABLE, true),
                            (config::STIFFNESS_RATIO, false),
                        ] {
                            let (lo, hi) = range;
                            let (ui, us) = extremes(uniform)[end];
                            let mut scale = us;
                            let mut key = format!("design.{}[{ui}]", keys[p]);
                            let mut culprit_alone = !(lo..=hi).contains(&(ratios[p] * us));
                            for (b, list) in &blocks {
                                let (bi, bs) = extremes(list)[end];
                                scale *= bs;
                                if !culprit_alone && !(lo..=hi).contains(&(ratios[p] * scale)) {
                                    key = format!("design.station[{b}].{}[{bi}]", keys[p]);
                                    culprit_alone = true;
                                }
                            }
                            let ratio = ratios[p] * scale;
                            if (lo..=hi).contains(&ratio) || (!error && warned) {
                                continue;
                            }
                            let what = format!(
                                "takes element {} of `{}` to {} = {:.4e} N·m² = {:.3e}·m·Ω²·R⁴ (m·Ω²·R⁴ = {:.4e} N·m²)",
                                e + 1,
                                c.name,
                                names[p],
                                ratio * reference,
                                ratio,
                                reference
                            );
                            if error {
                                return Err(self.invalid(
                                    &key,
                                    format!(
                                        "{what}, outside [{lo:e}, {hi:e}]·m·Ω²·R⁴, the range the model is measured to compute (beyond it a blade is rigid, or a string, to every digit; helicopter blades lie within about 1e-4 to 0.1)"
                                    ),
                                ));
                            }
                            warned = true;
                            self.warn(
                                &key,
                                format!(
                                    "{what}, outside [{lo:e}, {hi}]·m·Ω²·R⁴ where helicopter blades lie (about 1e-4 to 0.1; a wind-turbine blade reaches 100); computed as given"
                                ),
                            );
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// Most blade modes the coupled model keeps.
pub const MAX_MODES: usize = crate::model::MAX_MODES;

/// Free degrees of freedom of a configuration's blade (the finite elements
/// less the root constraints).
pub fn free_dofs(c: &Configuration) -> usize {
    crate::blade::Blade::from_config(c).free.len()
}

/// Most blade modes a configuration takes: [`MAX_MODES`], or fewer when its
/// blade has fewer free degrees of freedom.
pub fn max_modes(c: &Configuration) -> usize {
    MAX_MODES.min(free_dofs(c))
}

/// The input files of one configuration: the configuration itself and its
/// airfoil table (both already read once by validation).
fn configuration_inputs(entry: &str, resolved: &str, c: &Configuration) -> Vec<InputFile> {
    let mut out = Vec::new();
    let read = |path: &Path| {
        std::fs::read(path)
            .map(|b| content_fingerprint(&b))
            .unwrap_or_else(|e| format!("unreadable: {e}"))
    };
    match config::shipped_text(entry) {
        Some(text) => out.push(InputFile {
            role: format!("configuration {}", c.name),
            file: format!("{entry} (shipped)"),
            fingerprint: content_fingerprint(text.as_bytes()),
        }),
        None => out.push(InputFile {
            role: format!("configuration {}", c.name),
            file: resolved.to_string(),
            fingerprint: read(Path::new(resolved)),
        }),
    }
    let airfoil = &c.blade.airfoil;
    match crate::aero::airfoil::shipped_c81_text(airfoil) {
        Some(text) => out.push(InputFile {
            role: format!("airfoil of {}", c.name),
            file: format!("{airfoil} (shipped)"),
            fingerprint: content_fingerprint(text.as_bytes()),
        }),
        None => {
            let path = Path::new(airfoil);
            let path = match &c.source_dir {
                Some(base) if path.is_relative() => base.join(path),
                _ => path.to_path_buf(),
            };
            out.push(InputFile {
                role: format!("airfoil of {}", c.name),
                file: path.display().to_string(),
                fingerprint: read(&path),
            });
        }
    }
    out
}

/// The index of the first value equal to an earlier one (by bits, as the
/// keys are built), found by sorting: O(n log n) for any length.
fn first_repeat(values: &[f64]) -> Option<usize> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    order
        .windows(2)
        .filter(|w| values[w[0]] == values[w[1]])
        .map(|w| w[1])
        .min()
}

/// A non-empty list without repeats.
fn distinct<T: PartialEq + fmt::Debug>(
    v: &Validator<'_>,
    key: &str,
    items: &[T],
) -> Result<(), SpecError> {
    if items.is_empty() {
        return Err(v.invalid(key, "must list at least one value"));
    }
    for i in 0..items.len() {
        if items[..i].contains(&items[i]) {
            return Err(v.invalid(&format!("{key}[{i}]"), "listed twice"));
        }
    }
    Ok(())
}

/// A shipped name stays a name; a relative path is looked up next to the
/// spec first.
fn resolve_configuration(name: &str, base_dir: Option<&Path>) -> String {
    if config::shipped_text(name).is_some() {
        return name.to_string();
    }
    let path = PathBuf::from(name);
    if path.is_relative()
        && let Some(dir) = base_dir
    {
        let beside = dir.join(&path);
        if beside.exists() {
            return beside.display().to_string();
        }
    }
    name.to_string()
}

/// Turns a serde/TOML error into a located error, suggesting the closest
/// valid key or value for unknown ones.
fn deserialize_error(file: &str, text: &str, e: &toml::de::Error) -> SpecError {
    let message = e.message().to_string();
    let at = e
        .span()
        .map(|s| locate::syntax_error_position(text, s.start, &message));
    let line_column = at.map(|p| locate::line_column(text, p));
    let mut key = at.map(|p| locate::key_at(text, p)).unwrap_or_default();
    let mut reason = message.clone();
    if let Some(missing) = locate::missing_field(&message) {
        key = locate::missing_key(text, e.span().map_or(0, |s| s.start), missing);
        reason = format!("missing key `{missing}`");
    }
    for (prefix, what) in [("unknown field `", "key"), ("unknown variant `", "value")] {
        if let Some(rest) = message.strip_prefix(prefix) {
            let unknown = rest.split('`').next().unwrap_or("");
            let expected: Vec<&str> = rest.split('`').skip(2).step_by(2).collect();
            reason = format!("unknown {what} `{unknown}`");
            match config::closest(unknown, expected.iter().copied()) {
                Some(s) => reason.push_str(&format!("; did you mean `{s}`?")),
                None if !expected.is_empty() => {
                    reason.push_str(&format!("; valid {what}s here: {}", expected.join(", ")))
                }
                None => {}
            }
        }
    }
    SpecError::Invalid {
        location: SpecLocation {
            file: file.to_string(),
            key,
            line_column,
            from_set: None,
        },
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, 40]\n";

    #[test]
    fn defaults_are_the_documented_ones() {
        let s = Spec::parse("t.toml", MINIMAL, None).unwrap();
        assert_eq!(s.design.gj_scale, vec![1.0]);
        assert_eq!(
            s.analysis,
            AnalysisSettings {
                modes: 6,
                harmonics: 4,
                azimuths: 8,
                through: Step::Sensitivities,
                warm_start: true,
                trim_tolerance: 1e-8,
                linearization: crate::linear::linearize::LinearizationMethod::Exact,
                stability: Stability::Averaged,
                floquet_samples: 5,
            }
        );
        // the defaults are left out of the serialized spec (fingerprints unchanged)
        let json = serde_json::to_string(&s.analysis).unwrap();
        assert!(
            !json.contains("stability") && !json.contains("floquet"),
            "{json}"
        );
        assert_eq!(
            s.sensitivities.methods,
            vec![SensitivityMethod::SemiAnalytical]
        );
        assert_eq!(s.sensitivities.fd_steps, vec![1e-4]);
        assert_eq!(s.hq.axes, vec![HqAxis::Pitch, HqAxis::Roll]);
        assert_eq!(s.hq.mte, "target_acquisition");
        assert_eq!(s.speeds_kt, vec![0.0, 40.0]);
    }

    #[test]
    fn unknown_keys_suggest_the_closest() {
        let text = format!("{MINIMAL}[design]\ngj_scal = [1.0]\n");
        let e = Spec::parse("t.toml", &text, None).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("did you mean `gj_scale`"), "{m}");
        assert_eq!(e.line_column(), Some((5, 1)), "{m}");
    }

    /// The trim-resolution rule against the quadrature it stands for: the
    /// mean over N equally spaced azimuths of a product of five cosines
    /// (four harmonic series of order ≤ H and the test harmonic) is, by
    /// cos a·cos b = ½[cos(a+b) + cos(a−b)], 1/32 × the sign choices
    /// ±n₁±…±n₅ that vanish exactly (the integral) or modulo N (the sum).
    #[test]
    fn trim_resolution_is_exact_quadrature_of_five_harmonic_products() {
        let exact_for = |h: i64, n: i64| {
            let orders: Vec<[i64; 5]> = (0..(h + 1).pow(5))
                .map(|mut c| {
                    std::array::from_fn(|_| {
                        let d = c % (h + 1);
                        c /= h + 1;
                        d
                    })
                })
                .collect();
            orders.iter().all(|o| {
                let (mut integral, mut sum) = (0, 0);
                for signs in 0..32 {
                    let total: i64 = (0..5)
                        .map(|k| if signs >> k & 1 == 1 { -o[k] } else { o[k] })
                        .sum();
                    integral += (total == 0) as i32;
                    sum += (total.rem_euclid(n) == 0) as i32;
                }
                integral == sum
            })
        };
        for h in 1..=5usize {
            for n in (2 * h + 1)..=(6 * h + 2) {
                assert_eq!(
                    trim_resolution(h, n).is_ok(),
                    exact_for(h as i64, n as i64),
                    "H = {h}, N = {n}"
                );
            }
            assert!(trim_resolution(h, 2 * h).unwrap_err().contains("singular"));
        }
        assert!(trim_resolution(4, TRIM_AZIMUTHS).is_ok());
        assert!(trim_resolution(5, TRIM_AZIMUTHS).is_err());
    }

    #[test]
    fn unknown_values_suggest_the_closest() {
        let text = format!("{MINIMAL}[sensitivities]\nmethods = [\"fd_retrm\"]\n");
        let m = Spec::parse("t.toml", &text, None).unwrap_err().to_string();
        assert!(m.contains("did you mean `fd_retrim`"), "{m}");
    }
}
