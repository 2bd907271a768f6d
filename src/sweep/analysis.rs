//! The extension point of the sweep: a [`BaselineAnalysis`] turns one
//! baseline (a configuration with its speed and design applied) into rows of
//! the tables it declares, plus a [`BaselineRecord`] (status, trim counters,
//! timings) that the engine writes as the `baselines` row. The physics inside
//! one baseline stays sequential; the engine runs baselines in parallel.
use super::plan::Baseline;
use super::pole_references::PoleReferences;
use super::spec::{HqAxis, Spec, Step};
use super::table::{self, Cell, Rows, TableDef};
use crate::blade;
use crate::config::Configuration;
use std::time::Instant;

/// Outcome of a baseline (the `status` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// The trim did not converge (rows of steps before it are kept).
    TrimFailed,
    /// Any other failure: an error, a NaN in the results, a panic.
    Error,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::TrimFailed => "trim_failed",
            Status::Error => "error",
        }
    }
}

/// The `baselines` row of one baseline beyond its keys. Steps that did not
/// run leave their fields `None` (null in the table).
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineRecord {
    pub status: Status,
    pub message: Option<String>,
    pub trim_iterations: Option<i64>,
    pub trim_evaluations: Option<i64>,
    pub trim_residual: Option<f64>,
    pub t_modes_s: Option<f64>,
    pub t_trim_s: Option<f64>,
    pub t_linearize_s: Option<f64>,
    pub t_hq_s: Option<f64>,
    pub t_sensitivities_s: Option<f64>,
}

impl Default for BaselineRecord {
    fn default() -> Self {
        BaselineRecord {
            status: Status::Ok,
            message: None,
            trim_iterations: None,
            trim_evaluations: None,
            trim_residual: None,
            t_modes_s: None,
            t_trim_s: None,
            t_linearize_s: None,
            t_hq_s: None,
            t_sensitivities_s: None,
        }
    }
}

impl BaselineRecord {
    /// Appends this record as the `baselines` row of `baseline`.
    pub fn push_row(&self, baseline: usize, rows: &mut Rows) {
        let f = |x: Option<f64>| x.map_or(Cell::Null, Cell::F64);
        let i = |x: Option<i64>| x.map_or(Cell::Null, Cell::I64);
        rows.push(
            baseline,
            &[
                Cell::Str(self.status.as_str()),
                self.message.as_deref().map_or(Cell::Null, Cell::Str),
                i(self.trim_iterations),
                i(self.trim_evaluations),
                f(self.trim_residual),
                f(self.t_modes_s),
                f(self.t_trim_s),
                f(self.t_linearize_s),
                f(self.t_hq_s),
                f(self.t_sensitivities_s),
            ],
        );
    }
}

/// A failed baseline: its status and a message naming what went wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineFailure {
    pub status: Status,
    pub message: String,
}

impl BaselineFailure {
    pub fn error(message: impl std::fmt::Display) -> BaselineFailure {
        BaselineFailure {
            status: Status::Error,
            message: message.to_string(),
        }
    }
}

/// Everything one baseline's analysis needs, read-only.
pub struct BaselineJob<'a> {
    pub baseline: &'a Baseline,
    /// The nominal configuration with the baseline's speed and design applied.
    pub config: &'a Configuration,
    /// The validated spec (`analysis`, `sensitivities`, `hq` settings).
    pub spec: &'a Spec,
}

/// The rows one baseline produced, one [`Rows`] per table of
/// [`BaselineAnalysis::tables`], in that order.
#[derive(Debug, Clone)]
pub struct BaselineOutput {
    pub record: BaselineRecord,
    pub tables: Vec<Rows>,
}

impl BaselineOutput {
    pub fn new(tables: &[&'static TableDef]) -> BaselineOutput {
        BaselineOutput {
            record: BaselineRecord::default(),
            tables: tables.iter().map(|t| Rows::new(t)).collect(),
        }
    }

    /// The rows of `def` (which must be one of the analysis' tables).
    #[track_caller]
    pub fn rows(&mut self, def: &'static TableDef) -> &mut Rows {
        self.tables
            .iter_mut()
            .find(|r| r.def().name == def.name)
            .unwrap_or_else(|| panic!("table `{}` is not declared by the analysis", def.name))
    }
}

/// What runs for every baseline. Implementations are `Sync`: all mutable
/// state lives in the call.
pub trait BaselineAnalysis: Sync {
    /// The tables this analysis fills for `spec`, besides `baselines`
    /// (written by the engine from the record).
    fn tables(&self, spec: &super::spec::Spec) -> Vec<&'static TableDef>;

    /// Analyses one baseline: pushes rows into `out.tables` and fills
    /// `out.record` (timings, trim counters). An `Err` becomes the
    /// baseline's status and message; rows already pushed are kept (e.g. the
    /// modes of a baseline whose trim failed).
    fn analyse(
        &self,
        job: &BaselineJob<'_>,
        out: &mut BaselineOutput,
    ) -> Result<(), BaselineFailure>;
}

/// The analysis of every baseline, step by step up to `analysis.through`:
/// rotating blade modes (`modes`), harmonic-balance trim (`trim`),
/// linearization, multiblade transform and poles (`poles`), ADS-33 metrics
/// (`hq`). Each step's wall time goes into the `baselines` row.
///
/// Pole labels are carried from the nominal design of each configuration and
/// speed ([`PoleReferences`]), which the analysis computes on first use and
/// keeps (keyed by the nominal configuration and the analysis settings, so one
/// `StandardAnalysis` may serve several runs).
#[derive(Debug, Default)]
pub struct StandardAnalysis {
    references: PoleReferences,
}

impl StandardAnalysis {
    /// A standard analysis with an empty reference cache.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Blade-mode names by kind and order (`flap1`, `lag1`, `torsion1`, …): pole
/// labels use them instead of the frequency index, so a label keeps its
/// meaning when blade modes cross along a sweep.
pub fn blade_mode_names(modes: &blade::BladeModes) -> Vec<String> {
    let mut count = std::collections::HashMap::new();
    modes
        .modes
        .iter()
        .map(|m| {
            let c = count.entry(m.kind.as_str()).or_insert(0);
            *c += 1;
            format!("{}{}", m.kind.as_str(), c)
        })
        .collect()
}

/// Replaces `rotor.mode{j}` in a pole label by the blade mode's name.
pub(crate) fn physical_label(label: &str, names: &[String]) -> String {
    if let Some(rest) = label.strip_prefix("rotor.mode") {
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        if let Some(name) = digits
            .parse::<usize>()
            .ok()
            .and_then(|j| names.get(j.wrapping_sub(1)))
        {
            return format!("rotor.{name}{}", &rest[digits.len()..]);
        }
    }
    label.to_string()
}

/// ADS-33 flight regime of a speed: hover and low speed up to 45 kt.
pub fn regime_of(speed_kt: f64) -> &'static str {
    if speed_kt <= 45.0 {
        "hover_low_speed"
    } else {
        "forward_flight"
    }
}

impl BaselineAnalysis for StandardAnalysis {
    fn tables(&self, spec: &super::spec::Spec) -> Vec<&'static TableDef> {
        let mut tables = vec![
            &table::MODES,
            &table::TRIM,
            &table::POLES,
            &table::HQ,
            &table::POLE_SENSITIVITIES,
            &table::HQ_SENSITIVITIES,
        ];
        // only where it is asked for (an empty table is an empty folder)
        if spec.analysis.through == super::spec::Step::Sensitivities
            && !spec.sensitivities.extrapolation_steps.is_empty()
        {
            tables.push(&table::EXTRAPOLATED_POLES);
        }
        tables
    }

    fn analyse(
        &self,
        job: &BaselineJob<'_>,
        out: &mut BaselineOutput,
    ) -> Result<(), BaselineFailure> {
        use crate::linear::linearize::{LinearizeOptions, linearize};
        use crate::linear::{Frame, Poles};
        use crate::model::Helicopter;
        use crate::trim::{FlightCondition, TrimOptions, trim};
        let settings = &job.spec.analysis;
        let cfg = job.config;
        let b = job.baseline.index;

        // blade modes
        let t0 = Instant::now();
        let blade_model = blade::Blade::from_config(cfg);
        let theta_ref = cfg.rotor.reference_collective_deg.to_radians();
        let result = blade::modes::blade_modes(
            &blade_model,
            cfg.rotor.omega_rad_s,
            theta_ref,
            settings.modes,
        );
        out.record.t_modes_s = Some(t0.elapsed().as_secs_f64());
        let modes = result.map_err(BaselineFailure::error)?;
        let rows = out.rows(&table::MODES);
        for (j, m) in modes.modes.iter().enumerate() {
            rows.push(
                b,
                &[
                    Cell::I64(j as i64 + 1),
                    Cell::F64(m.frequency_per_rev),
                    Cell::F64(m.frequency_rad_s),
                    Cell::Str(m.kind.as_str()),
                    Cell::F64(m.participation_flap),
                    Cell::F64(m.participation_lag),
                    Cell::F64(m.participation_torsion),
                ],
            );
        }
        if settings.through < Step::Trim {
            return Ok(());
        }

        // trim
        let t0 = Instant::now();
        let airfoil: std::sync::Arc<dyn crate::model::aero::Airfoil> = std::sync::Arc::new(
            crate::aero::airfoil::load_airfoil(&cfg.blade.airfoil, cfg.source_dir.as_deref())
                .map_err(BaselineFailure::error)?,
        );
        let heli = Helicopter::with_modes(cfg, blade_model, &modes, Box::new(airfoil.clone()))
            .map_err(BaselineFailure::error)?;
        let condition = FlightCondition {
            speed_kt: cfg.flight.speed_kt,
            climb_rate_m_s: cfg.flight.climb_rate_m_s,
        };
        let options = TrimOptions {
            harmonics: settings.harmonics,
            ..TrimOptions::default()
        };
        let options_trim = options;
        let trimmed = trim(&heli, condition, options);
        out.record.t_trim_s = Some(t0.elapsed().as_secs_f64());
        let sol = match trimmed {
            Ok(s) => s,
            Err(e) => {
                if let Some((iterations, evaluations, residual)) = e.counters() {
                    out.record.trim_iterations = Some(iterations as i64);
                    out.record.trim_evaluations = Some(evaluations as i64);
                    out.record.trim_residual = Some(residual);
                }
                return Err(BaselineFailure {
                    status: Status::TrimFailed,
                    message: e.to_string(),
                });
            }
        };
        out.record.trim_iterations = Some(sol.iterations as i64);
        out.record.trim_evaluations = Some(sol.evaluations as i64);
        out.record.trim_residual = Some(sol.residual_norm);
        let t = sol.row();
        out.rows(&table::TRIM).push(
            b,
            &[
                Cell::F64(t.collective_deg),
                Cell::F64(t.lateral_cyclic_deg),
                Cell::F64(t.longitudinal_cyclic_deg),
                Cell::F64(t.tail_rotor_collective_deg),
                Cell::F64(t.pitch_deg),
                Cell::F64(t.roll_deg),
                Cell::F64(t.lambda0),
                Cell::F64(t.lambda_s),
                Cell::F64(t.lambda_c),
                Cell::F64(t.thrust_n),
                Cell::F64(t.power_kw),
            ],
        );
        if settings.through < Step::Poles {
            return Ok(());
        }

        // linearization, multiblade transform, poles
        let t0 = Instant::now();
        let lin = linearize(
            &heli,
            &sol,
            LinearizeOptions {
                azimuths: settings.azimuths,
            },
        )
        .map_err(BaselineFailure::error)?;
        let poles = Poles::new(lin.a.as_ref(), &heli.layout, Frame::Multiblade, heli.omega)
            .map_err(BaselineFailure::error)?;
        out.record.t_linearize_s = Some(t0.elapsed().as_secs_f64());
        // labels carried from the nominal design by eigenvector correlation
        let labels = self.references.labels(cfg, settings, &modes, &poles);
        let rows = out.rows(&table::POLES);
        for (i, (p, label)) in poles.poles.iter().zip(&labels).enumerate() {
            rows.push(
                b,
                &[
                    Cell::I64(i as i64 + 1),
                    Cell::F64(p.lambda.re),
                    Cell::F64(p.lambda.im),
                    Cell::F64(p.omega_rad_s),
                    Cell::F64(p.omega_per_rev),
                    Cell::F64(p.zeta),
                    Cell::Str(label),
                ],
            );
        }
        if settings.through < Step::Hq {
            return Ok(());
        }

        // ADS-33: θ/θ1s and φ/(−θ1c) of the averaged model, bare airframe (rate response)
        let t0 = Instant::now();
        let hq = &job.spec.hq;
        let mut options = crate::hq::EvaluationOptions::default();
        options.metrics.omega_min = hq.omega_min_rad_s;
        let regime = regime_of(cfg.flight.speed_kt);
        let setup = crate::sensitivity::outputs::HqSetup {
            axes: hq
                .axes
                .iter()
                .map(|a| match a {
                    HqAxis::Pitch => crate::hq::Axis::Pitch,
                    HqAxis::Roll => crate::hq::Axis::Roll,
                })
                .collect(),
            regime: regime.to_string(),
            mte: hq.mte.clone(),
            options,
        };
        // one decomposition of A for both axes: the poles' eigen-analysis
        let evaluations = crate::sensitivity::outputs::evaluate_axes(&lin, &poles.eigen, &setup)
            .map_err(BaselineFailure::error)?;
        for (axis, e) in hq.axes.iter().zip(&evaluations) {
            let Some(e) = e else { continue };
            let Some(mut r) = e.evaluation.rows().into_iter().next() else {
                continue;
            };
            if !e.boundary_found {
                r.distance_level1 = None;
                r.level = None;
                r.status = format!("no {} boundary for {regime}", hq.mte);
            }
            let opt_f = |x: Option<f64>| x.map_or(Cell::Null, Cell::F64);
            out.rows(&table::HQ).push(
                b,
                &[
                    Cell::Str(axis.as_str()),
                    Cell::Str(&r.mte),
                    Cell::Str(regime),
                    opt_f(r.omega_bw_rad_s),
                    opt_f(r.omega_bw_phase_rad_s),
                    opt_f(r.omega_bw_gain_rad_s),
                    r.limited_by.as_deref().map_or(Cell::Null, Cell::Str),
                    opt_f(r.omega_180_rad_s),
                    opt_f(r.tau_p_s),
                    r.phase_fit.as_deref().map_or(Cell::Null, Cell::Str),
                    opt_f(r.distance_level1),
                    opt_f(r.level.map(|l| l as f64)),
                    Cell::Str(&r.status),
                ],
            );
        }
        out.record.t_hq_s = Some(t0.elapsed().as_secs_f64());
        if settings.through < Step::Sensitivities {
            return Ok(());
        }

        // sensitivities: semi-analytical for every property × element, and the comparators
        let t0 = Instant::now();
        let inputs = super::sensitivities::SensitivityInputs {
            heli: &heli,
            modes: &modes,
            sol: &sol,
            lin: &lin,
            poles: &poles,
            evaluations: &evaluations,
            labels: &labels,
            airfoil: airfoil.clone(),
            setup: &setup,
            trim_options: options_trim,
            linearize_options: LinearizeOptions {
                azimuths: settings.azimuths,
            },
        };
        let failures = super::sensitivities::push_sensitivity_rows(job, &inputs, out)?;
        out.record.t_sensitivities_s = Some(t0.elapsed().as_secs_f64());
        if !failures.is_empty() {
            out.record.message = Some(format!("comparators failed: {}", failures.join("; ")));
        }
        Ok(())
    }
}
