//! Sweep specs (INTERFACE.md, "Sweep spec"): the TOML a user writes, read in
//! two stages — a raw serde record of what was written (unknown keys are
//! errors, with the closest valid key suggested), then a validated [`Spec`]
//! whose every error names the file, the key with its line and column, and
//! what is wrong.
use crate::config::locate;
use crate::config::{self, Configuration};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a spec a problem is: file, dotted key, line and column (the
/// configuration's location type; `from_override` is always false here).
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
    /// Elements of the semi-analytical sensitivities (1-based; 0 = the
    /// spanwise-uniform change). Default: 0 and every element.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elements: Option<Vec<usize>>,
    /// Elements of the finite-difference comparators (default `[0]`: each
    /// costs two re-analyses per step).
    #[serde(default = "default_fd_elements")]
    pub fd_elements: Vec<usize>,
    /// Relative changes Δ of the uniform change (element 0) of every
    /// parameter at which the poles are linearly extrapolated the paper's way,
    /// as the eigenvalues of A + (∂A/∂p)·Δ·p (Eq. 30-31; table
    /// `extrapolated_poles`). Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extrapolation_steps: Vec<f64>,
}

fn default_fd_elements() -> Vec<usize> {
    vec![0]
}

impl SensitivitySettings {
    /// The semi-analytical elements for a blade of `n` elements.
    pub fn semi_analytical_elements(&self, n: usize) -> Vec<usize> {
        self.elements.clone().unwrap_or_else(|| (0..=n).collect())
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
    /// Lowest frequency of the phase tracking, rad/s (default 1.0: the
    /// short-term attitude response, above the phugoid-type modes whose phase
    /// would otherwise set the branch of the unwrapped phase).
    #[serde(default = "default_omega_min")]
    pub omega_min_rad_s: f64,
}

fn default_omega_min() -> f64 {
    1.0
}

impl Default for HqSettings {
    fn default() -> Self {
        HqSettings {
            axes: default_axes(),
            mte: default_mte(),
            omega_min_rad_s: default_omega_min(),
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
}

impl Spec {
    /// Reads and validates a spec file. Relative configuration paths are
    /// looked up next to the spec first, then from the working directory.
    pub fn load(path: &Path) -> Result<Spec, SpecError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SpecError::Io {
            file: file.clone(),
            source,
        })?;
        Spec::parse(&file, &text, path.parent())
    }

    /// Parses and validates spec text labelled `file`.
    pub fn parse(file: &str, text: &str, base_dir: Option<&Path>) -> Result<Spec, SpecError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| deserialize_error(file, text, &e))?;
        let mut v = Validator { file, text };
        v.check(raw, base_dir)
    }
}

struct Validator<'a> {
    file: &'a str,
    text: &'a str,
}

impl Validator<'_> {
    fn location(&self, key: &str) -> SpecLocation {
        SpecLocation {
            file: self.file.to_string(),
            key: key.to_string(),
            line_column: locate::locate(self.text, key),
            from_override: false,
        }
    }

    fn invalid(&self, key: &str, reason: impl Into<String>) -> SpecError {
        SpecError::Invalid {
            location: self.location(key),
            reason: reason.into(),
        }
    }

    /// A non-empty list of distinct values, each satisfying `ok`.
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
            if values[..i].contains(&x) {
                return Err(self.invalid(
                    &format!("{key}[{i}]"),
                    format!("{x} is listed twice (every value must be distinct)"),
                ));
            }
        }
        Ok(())
    }

    fn scales(&self, key: &str, values: &[f64]) -> Result<(), SpecError> {
        self.values(key, values, |x| x > 0.0, "a positive scale (> 0)")
    }

    fn check(&mut self, raw: RawSpec, base_dir: Option<&Path>) -> Result<Spec, SpecError> {
        let name = raw.name.trim();
        if name.is_empty()
            || name == "."
            || name == ".."
            || name.contains(['/', '\\'])
            || name.starts_with(['.', '_'])
        {
            return Err(self.invalid(
                "name",
                format!(
                    "`{}` cannot be an output folder name (non-empty, no `/` or `\\`, not starting with `.` or `_`)",
                    raw.name
                ),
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
        for (i, c) in raw.configurations.iter().enumerate() {
            let key = format!("configurations[{i}]");
            if raw.configurations[..i].contains(c) {
                return Err(self.invalid(&key, format!("`{c}` is listed twice")));
            }
            let resolved = resolve_configuration(c, base_dir);
            let config = config::load(&resolved, &[]).map_err(|source| match source {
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
            configurations.push(SpecConfiguration {
                name: config.name.clone(),
                source: c.clone(),
                config,
            });
        }

        self.values(
            "speeds_kt",
            &raw.speeds_kt,
            |x| x >= 0.0,
            "a non-negative speed in knots",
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

        let s = &raw.sensitivities;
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
        }

        for (key, list) in [
            ("sensitivities.elements", s.elements.as_deref()),
            ("sensitivities.fd_elements", Some(s.fd_elements.as_slice())),
        ] {
            let Some(list) = list else { continue };
            if list.is_empty() {
                return Err(self.invalid(key, "must list at least one element (0 = uniform)"));
            }
            distinct(self, key, list)?;
            for (j, &e) in list.iter().enumerate() {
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

        let h = &raw.hq;
        distinct(self, "hq.axes", &h.axes)?;
        if !MTE_NAMES.contains(&h.mte.as_str()) {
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
        })
    }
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
    let line_column = e.span().map(|s| locate::line_column(text, s.start));
    let key = e
        .span()
        .map(|s| locate::key_at(text, s.start))
        .unwrap_or_default();
    let mut reason = message.clone();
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
            from_override: false,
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
            }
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

    #[test]
    fn unknown_values_suggest_the_closest() {
        let text = format!("{MINIMAL}[sensitivities]\nmethods = [\"fd_retrm\"]\n");
        let m = Spec::parse("t.toml", &text, None).unwrap_err().to_string();
        assert!(m.contains("did you mean `fd_retrim`"), "{m}");
    }
}
