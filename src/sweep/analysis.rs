//! The extension point of the sweep: a [`BaselineAnalysis`] turns one
//! baseline (a configuration with its speed and design applied) into rows of
//! the tables it declares, plus a [`BaselineRecord`] (status, trim counters,
//! timings) that the engine writes as the `baselines` row. The physics inside
//! one baseline stays sequential; the engine runs baselines in parallel.
use super::plan::Baseline;
use super::spec::Spec;
use super::table::{self, Cell, Rows, TableDef};
use crate::blade::{self, ModeOptions};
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
    /// The tables this analysis fills, besides `baselines` (written by the
    /// engine from the record).
    fn tables(&self) -> Vec<&'static TableDef>;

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

/// The analysis of every baseline as far as the model exists today: the
/// rotating blade modes (`modes` table). Trim, linearization, poles, HQ and
/// sensitivities are added here as further steps, each writing its tables.
#[derive(Debug, Clone, Copy, Default)]
pub struct StandardAnalysis;

impl BaselineAnalysis for StandardAnalysis {
    fn tables(&self) -> Vec<&'static TableDef> {
        vec![&table::MODES]
    }

    fn analyse(
        &self,
        job: &BaselineJob<'_>,
        out: &mut BaselineOutput,
    ) -> Result<(), BaselineFailure> {
        let t0 = Instant::now();
        let options = ModeOptions {
            modes: job.spec.analysis.modes,
            rotor_speed_fraction: 1.0,
        };
        let result = blade::rotating_modes(job.config, &options);
        out.record.t_modes_s = Some(t0.elapsed().as_secs_f64());
        let modes = result.map_err(BaselineFailure::error)?;
        let rows = out.rows(&table::MODES);
        for (j, m) in modes.modes.iter().enumerate() {
            rows.push(
                job.baseline.index,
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
        Ok(())
    }
}
