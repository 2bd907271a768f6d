//! The extension point of the sweep: a [`BaselineAnalysis`] turns one
//! baseline (a configuration with its speed and design applied) into rows of
//! the tables it declares, plus a [`BaselineRecord`] (status, trim counters,
//! timings) that the engine writes as the `baselines` row. The physics inside
//! one baseline stays sequential; the engine runs baselines in parallel.
use super::fragility::AxisFragility;
use super::plan::Baseline;
use super::pole_references::PoleReferences;
use super::spec::{AnalysisSettings, HqAxis, Spec, Step};
use super::table::{self, Cell, Rows, TableDef};
use crate::blade;
use crate::config::Configuration;
use crate::linear::floquet::{FloquetOptions, Stability, carry_averaged_labels};
use crate::linear::linearize::LinearizeOptions;
use crate::pipeline::{
    AxisEvaluation, BaselinePipeline, BaselineRun, HqSetup, HqStageOptions, PipelineError,
    PipelineOptions, Stage, StageTimings,
};
use crate::trim::TrimOptions;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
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
    pub t_floquet_s: Option<f64>,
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
            t_floquet_s: None,
        }
    }
}

impl BaselineRecord {
    /// The step timings of a pipeline run (`t_trim_s` is the model and trim stages).
    pub fn set_timings(&mut self, t: &StageTimings) {
        self.t_modes_s = t.modes_s;
        self.t_trim_s = t.trim_s.map(|s| s + t.model_s.unwrap_or(0.0));
        self.t_linearize_s = t.linear_s;
        self.t_hq_s = t.hq_s;
        self.t_floquet_s = t.floquet_s;
    }

    /// The trim counters (of a converged trim, or of one that did not converge).
    pub fn set_trim_counters(&mut self, iterations: usize, evaluations: usize, residual: f64) {
        self.trim_iterations = Some(iterations as i64);
        self.trim_evaluations = Some(evaluations as i64);
        self.trim_residual = Some(residual);
    }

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
                f(self.t_floquet_s),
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
/// (`hq`) — the stages of [`crate::pipeline::BaselinePipeline`] — then the
/// sensitivities. Each step's wall time goes into the `baselines` row.
///
/// Pole labels are carried from the nominal design of each configuration and
/// speed ([`PoleReferences`]), which the analysis computes on first use and
/// keeps (keyed by the nominal configuration and the analysis settings, so one
/// `StandardAnalysis` may serve several runs).
///
/// An analysis made by [`StandardAnalysis::keeping_recent_runs`] also keeps the
/// pipeline runs of its last baselines ([`RecentRuns`]) and reuses one when the same
/// baseline comes again with the same settings.
#[derive(Debug, Default)]
pub struct StandardAnalysis {
    references: PoleReferences,
    recent: Option<RecentRuns>,
}

impl StandardAnalysis {
    /// A standard analysis with an empty reference cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// A standard analysis that keeps the pipeline runs (modes through the hq stage)
    /// of its last `capacity` baselines and reuses one, instead of running the
    /// pipeline again, when a baseline with the same configuration, design and
    /// pipeline options is analysed again. That is what an optimizer does: it asks
    /// for the values of a design (a spec through `hq`), then for the gradient of
    /// the same design (through `sensitivities`), and the second call's trim,
    /// linearization and ADS-33 metrics are the first one's. The tables are the
    /// same as without the store, the stage timings of a reused run included
    /// (they are those of the call that ran it). The Python binding uses it; a
    /// sweep, whose baselines are all different, does not.
    pub fn keeping_recent_runs(capacity: usize) -> Self {
        StandardAnalysis {
            references: PoleReferences::default(),
            recent: Some(RecentRuns::new(capacity)),
        }
    }

    /// How many baselines reused a kept run (0 without the store).
    pub fn runs_reused(&self) -> usize {
        self.recent
            .as_ref()
            .map_or(0, |r| r.reused.load(Ordering::Relaxed))
    }

    /// The run of a baseline through the linear stage by the steps of
    /// [`BaselineAnalysis::analyse`] (the same options and trim warm start): its
    /// linear model is the one whose eigenvalues are the baseline's `poles`.
    pub fn linear_run(&self, job: &BaselineJob<'_>) -> Result<BaselineRun, PipelineError> {
        let settings = &job.spec.analysis;
        let pipeline = BaselinePipeline::new(pipeline_options(job.spec));
        let mut run = BaselineRun::default();
        let start = if settings.warm_start {
            self.references.trim_start(job.config, settings)
        } else {
            None
        };
        pipeline.run_into_from(job.config, Stage::Linear, &mut run, start.as_deref())?;
        Ok(run)
    }
}

/// The pipeline runs of the last baselines of a [`StandardAnalysis`], newest last,
/// keyed by everything a run depends on: the configuration with its speed and design
/// (as its file would be written, and the folder its tables are read from), the
/// pipeline options, the trim warm start and the last stage.
pub struct RecentRuns {
    capacity: usize,
    runs: Mutex<VecDeque<(String, Arc<BaselineRun>)>>,
    reused: AtomicUsize,
}

impl std::fmt::Debug for RecentRuns {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.runs.lock().map(|r| r.len()).unwrap_or(0);
        f.debug_struct("RecentRuns")
            .field("capacity", &self.capacity)
            .field("kept", &n)
            .field("reused", &self.reused.load(Ordering::Relaxed))
            .finish()
    }
}

impl RecentRuns {
    fn new(capacity: usize) -> Self {
        RecentRuns {
            capacity,
            runs: Mutex::new(VecDeque::with_capacity(capacity)),
            reused: AtomicUsize::new(0),
        }
    }

    fn key(
        config: &Configuration,
        options: &PipelineOptions,
        settings: &AnalysisSettings,
        stage: Stage,
    ) -> String {
        format!(
            "{}|{:?}|{options:?}|warm_start={}|{stage:?}",
            serde_json::to_string(config).unwrap_or_default(),
            config.source_dir,
            settings.warm_start
        )
    }

    /// The kept run of `key` (counted as reused).
    fn get(&self, key: &str) -> Option<Arc<BaselineRun>> {
        let runs = self.runs.lock().unwrap_or_else(|e| e.into_inner());
        let run = runs.iter().find(|(k, _)| k == key).map(|(_, r)| r.clone());
        if run.is_some() {
            self.reused.fetch_add(1, Ordering::Relaxed);
        }
        run
    }

    /// Keeps `run` as the newest, dropping the oldest beyond the capacity.
    fn keep(&self, key: String, run: Arc<BaselineRun>) {
        if self.capacity == 0 {
            return;
        }
        let mut runs = self.runs.lock().unwrap_or_else(|e| e.into_inner());
        runs.retain(|(k, _)| *k != key);
        while runs.len() >= self.capacity {
            runs.pop_front();
        }
        runs.push_back((key, run));
    }
}

/// The pole-label helpers, owned by [`crate::linear::labels`]; re-exported here under
/// their old paths.
pub use crate::linear::labels::{blade_mode_names, physical_label};

/// [`crate::pipeline::regime_of`] under its old path.
pub use crate::pipeline::regime_of;

/// The pipeline options of `[analysis] modes, harmonics, azimuths` (the trim's other
/// options and the hq stage at their defaults).
pub fn analysis_options(settings: &AnalysisSettings) -> PipelineOptions {
    PipelineOptions {
        modes: settings.modes,
        trim: TrimOptions {
            harmonics: settings.harmonics,
            residual_tolerance: settings.trim_tolerance,
            ..TrimOptions::default()
        },
        linearize: LinearizeOptions {
            azimuths: settings.azimuths,
            method: settings.linearization,
        },
        hq: HqStageOptions::default(),
        stability: settings.stability,
        floquet: FloquetOptions {
            method: settings.linearization,
            ..FloquetOptions::with_samples(settings.floquet_samples)
        },
    }
}

/// The pipeline options of a spec: [`analysis_options`] and the `[hq]` settings.
pub fn pipeline_options(spec: &Spec) -> PipelineOptions {
    let hq = &spec.hq;
    let mut evaluation = crate::hq::EvaluationOptions::default();
    evaluation.metrics.omega_min = hq.omega_min_rad_s;
    evaluation.boundary_file = hq.boundaries.as_ref().map(std::path::PathBuf::from);
    PipelineOptions {
        hq: HqStageOptions {
            axes: hq
                .axes
                .iter()
                .map(|a| match a {
                    HqAxis::Pitch => crate::hq::Axis::Pitch,
                    HqAxis::Roll => crate::hq::Axis::Roll,
                })
                .collect(),
            mte: hq.mte.clone(),
            evaluation,
        },
        ..analysis_options(&spec.analysis)
    }
}

/// The last pipeline stage of a step (`sensitivities` builds on the hq stage).
pub fn last_stage(step: Step) -> Stage {
    match step {
        Step::Modes => Stage::Modes,
        Step::Trim => Stage::Trim,
        Step::Poles => Stage::Linear,
        Step::Hq | Step::Sensitivities => Stage::Hq,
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
        if spec.analysis.through == super::spec::Step::Sensitivities
            && spec
                .sensitivities
                .methods
                .contains(&super::spec::SensitivityMethod::Total)
        {
            tables.push(&table::TRIM_SENSITIVITIES);
        }
        tables
    }

    fn analyse(
        &self,
        job: &BaselineJob<'_>,
        out: &mut BaselineOutput,
    ) -> Result<(), BaselineFailure> {
        let settings = &job.spec.analysis;
        let (cfg, b) = (job.config, job.baseline.index);
        let pipeline = BaselinePipeline::new(pipeline_options(job.spec));
        let stage = last_stage(settings.through);
        let recent = self
            .recent
            .as_ref()
            .map(|r| (r, RecentRuns::key(cfg, &pipeline.options, settings, stage)));
        let (run, result) = match recent.as_ref().and_then(|(r, key)| r.get(key)) {
            Some(run) => (run, Ok(())),
            None => {
                let mut run = BaselineRun::default();
                // the nominal design's converged trim, shared by every design of this
                // configuration and speed (the same start whatever the thread or shard)
                let start = if settings.warm_start && settings.through >= Step::Trim {
                    self.references.trim_start(cfg, settings)
                } else {
                    None
                };
                let result = pipeline.run_into_from(cfg, stage, &mut run, start.as_deref());
                let run = Arc::new(run);
                if let (Some((r, key)), Ok(())) = (recent, &result) {
                    r.keep(key, run.clone());
                }
                (run, result)
            }
        };
        // rows of every stage that completed, also when a later one failed
        out.record.set_timings(&run.timings);
        if let Some(m) = &run.modes {
            push_modes(b, &m.modes, out);
        }
        if let Some(sol) = &run.trim {
            out.record
                .set_trim_counters(sol.iterations, sol.evaluations, sol.residual_norm);
            push_trim(b, sol, out);
        }
        let mut labels = Vec::new();
        let mut floquet_labels = Vec::new();
        if let (Some(m), Some(l)) = (&run.modes, &run.linear) {
            // carried from the nominal design by eigenvector correlation
            labels = self.references.labels(cfg, settings, &m.modes, &l.poles);
            if settings.stability.averaged() {
                push_poles(b, &l.poles, &labels, Stability::Averaged, out);
            }
            if let Some(f) = &run.floquet {
                // each exponent named after the averaged pole it continues
                floquet_labels = floquet_labels_of(&f.exponents.poles, &l.poles, &labels, &m.modes);
                push_poles(
                    b,
                    &f.exponents.poles,
                    &floquet_labels,
                    Stability::Floquet,
                    out,
                );
            }
        }
        // the hq rows once their switch margins are known (after the sensitivities)
        let push_hq_rows = |fragility: &[AxisFragility], out: &mut BaselineOutput| {
            if let Some((setup, evaluations)) = &run.hq {
                let model = linear_model_name(cfg);
                push_hq(b, &job.spec.hq, setup, evaluations, fragility, model, out);
            }
        };
        if let Err(e) = result {
            push_hq_rows(&[], out);
            return Err(failure(e, &mut out.record));
        }
        if settings.through < Step::Sensitivities {
            push_hq_rows(&[], out);
            return Ok(());
        }

        // sensitivities: semi-analytical for every property × element, and the comparators
        let t0 = Instant::now();
        let inputs = super::sensitivities::SensitivityInputs::of_run(
            &run,
            &labels,
            &floquet_labels,
            &pipeline.options,
        )
        .expect("the pipeline ran through the hq stage");
        let outcome = super::sensitivities::push_sensitivity_rows(job, &inputs, out);
        push_hq_rows(outcome.as_ref().map_or(&[], |o| &o.fragility), out);
        let failures = outcome?.failures;
        out.record.t_sensitivities_s = Some(t0.elapsed().as_secs_f64());
        if !failures.is_empty() {
            out.record.message = Some(format!("comparators failed: {}", failures.join("; ")));
        }
        Ok(())
    }
}

/// The baseline's status and message for a failed stage (a trim that did not converge
/// keeps its counters).
fn failure(e: PipelineError, record: &mut BaselineRecord) -> BaselineFailure {
    match e {
        PipelineError::Trim(e) => {
            if let Some((iterations, evaluations, residual)) = e.counters() {
                record.set_trim_counters(iterations, evaluations, residual);
            }
            BaselineFailure {
                status: Status::TrimFailed,
                message: e.to_string(),
            }
        }
        e => BaselineFailure::error(e),
    }
}

/// The `modes` rows of a baseline.
fn push_modes(b: usize, modes: &blade::BladeModes, out: &mut BaselineOutput) {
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
}

/// The `trim` row of a baseline.
fn push_trim(b: usize, sol: &crate::trim::TrimSolution, out: &mut BaselineOutput) {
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
}

/// The labels of the Floquet exponents: the averaged pole's each continues
/// ([`carry_averaged_labels`]), else its own participation label with the blade modes'
/// names.
pub fn floquet_labels_of(
    floquet: &crate::linear::Poles,
    averaged: &crate::linear::Poles,
    averaged_labels: &[String],
    modes: &blade::BladeModes,
) -> Vec<String> {
    let names = blade_mode_names(modes);
    let own: Vec<String> = floquet
        .poles
        .iter()
        .map(|p| physical_label(&p.label, &names))
        .collect();
    if floquet.len() != averaged.len() {
        // a two-bladed rotor: the averaged model is the three-bladed equivalent's, whose
        // states are not the exponents' (docs/model.md §5.5); the participation labels
        let e = &floquet.eigen;
        return crate::linear::unique_labels(&own, &e.values, &e.conjugate, None);
    }
    carry_averaged_labels(floquet, averaged, averaged_labels, &own)
        .into_iter()
        .map(|c| c.label)
        .collect()
}

/// The `poles` rows of a baseline for one stability model.
fn push_poles(
    b: usize,
    poles: &crate::linear::Poles,
    labels: &[String],
    stability: Stability,
    out: &mut BaselineOutput,
) {
    let rows = out.rows(&table::POLES);
    for (i, (p, label)) in poles.poles.iter().zip(labels).enumerate() {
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
                Cell::Str(stability.as_str()),
            ],
        );
    }
}

/// The `hq` rows of a baseline: one per axis with metrics; without D and Level where
/// the regime has no boundary of the spec's class; the switch margin and `smooth` of
/// `fragility` where the sensitivities gave them (else `smooth` = `near_switch` empty).
/// The `linear_model` of a configuration's `hq` rows: `time_averaged` for a two-bladed
/// rotor (the averaged model of its constant-coefficient equivalent), else `averaged`.
pub fn linear_model_name(cfg: &crate::config::Configuration) -> &'static str {
    if cfg.rotor.blades == 2 {
        "time_averaged"
    } else {
        "averaged"
    }
}

fn push_hq(
    b: usize,
    hq: &super::spec::HqSettings,
    setup: &HqSetup,
    evaluations: &[Option<AxisEvaluation>],
    fragility: &[AxisFragility],
    linear_model: &str,
    out: &mut BaselineOutput,
) {
    let regime = setup.regime.as_str();
    for (a, (axis, e)) in hq.axes.iter().zip(evaluations).enumerate() {
        let Some(e) = e else { continue };
        let Some(mut r) = e.evaluation.rows().into_iter().next() else {
            continue;
        };
        if let Some(f) = fragility.get(a) {
            f.apply(&mut r);
        }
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
                Cell::F64(r.phase_anchor_rad_s),
                Cell::Str(&r.fragile_poles_zeros),
                Cell::I64(r.n_fragile_poles_zeros),
                Cell::Str(&r.near_switch),
                opt_f(r.switch_margin_rel),
                r.switch_margin_switch
                    .as_deref()
                    .map_or(Cell::Null, Cell::Str),
                r.switch_margin_parameter
                    .as_deref()
                    .map_or(Cell::Null, Cell::Str),
                r.switch_margin_element.map_or(Cell::Null, Cell::I64),
                r.switch_margin_method
                    .as_deref()
                    .map_or(Cell::Null, Cell::Str),
                opt_f(r.switch_margin_design_rel),
                r.switch_margin_design
                    .as_deref()
                    .map_or(Cell::Null, Cell::Str),
                Cell::Bool(r.smooth),
                Cell::Str(&r.status),
                Cell::Str(linear_model),
            ],
        );
    }
}
