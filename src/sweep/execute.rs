//! The executor: the baselines of one shard run on a rayon pool (workers pull
//! the next baseline from a shared counter, so work proceeds in plan order),
//! each baseline sequential inside except for the independent direction
//! linearizations of its `total` sensitivities, which go to the same pool (a
//! worker with no baseline left takes some over; `sweep::sensitivities`);
//! results go through a bounded channel to
//! one writer that commits them in chunks. A failing baseline (error, panic,
//! NaN) becomes a `baselines` row with its status and message, and the sweep
//! goes on.
use super::analysis::{
    BaselineAnalysis, BaselineFailure, BaselineJob, BaselineOutput, BaselineRecord, Status,
};
use super::dataset::{
    self, ChunkRecord, Dataset, DatasetError, Depth, IntegrityTimes, PartWriter, WriterSettings,
    first_few, shard_words,
};
use super::plan::{Baseline, Plan, Shard, baseline_configuration};
use super::spec::Spec;
use super::table::{self, Rows, TableDef};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Errors that stop a sweep (a failing baseline does not).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// The output folder cannot take this run (bad input: exit code 2).
    #[error("{folder}: {reason}")]
    Conflict { folder: String, reason: String },
    #[error("cannot start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
}

/// How a sweep runs.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Parent folder: the dataset is `out/NAME`.
    pub out: PathBuf,
    /// Worker threads; 0 = all cores.
    pub threads: usize,
    pub shard: Shard,
    /// Skip baselines already complete in the folder.
    pub resume: bool,
    /// Remove the folder's tables and manifest first (unsharded runs only).
    pub overwrite: bool,
    /// Baselines per part file (a chunk is committed when it has this many).
    pub chunk_baselines: usize,
    /// A chunk is also committed when it is this old, so a kill loses little.
    pub flush_seconds: f64,
    /// A chunk is also committed when its buffered rows hold this many bytes:
    /// the bound on the writer's memory (peak RSS of a nightly shard measured
    /// at about 85 MB + 3.4 × this: the rows, their Arrow copy and the
    /// Parquet encoder's pages).
    pub buffer_bytes: usize,
    pub writer: WriterSettings,
}

/// Default of `run --buffer-mib`: the writer's buffered rows are committed
/// before they hold more than this (MiB).
pub const DEFAULT_BUFFER_MIB: usize = 16;

impl RunOptions {
    /// Defaults of `rotorsweep run`: `out/`, all cores, whole plan.
    pub fn new(out: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            out: out.into(),
            threads: 0,
            shard: Shard::ALL,
            resume: false,
            overwrite: false,
            chunk_baselines: 1000,
            flush_seconds: 10.0,
            buffer_bytes: DEFAULT_BUFFER_MIB << 20,
            writer: WriterSettings::default(),
        }
    }
}

/// Progress reports from the writer (always on the calling thread).
pub trait Progress {
    /// `total` baselines will run in this process.
    fn start(&self, _total: u64) {}
    /// More baselines finished: `ok` of them ok, `failed` failed.
    fn advance(&self, _ok: u64, _failed: u64) {}
    fn finish(&self) {}
    /// Something the user should know about the folder (a damaged chunk
    /// re-run, a manifest rewritten), as it happens.
    fn warn(&self, _message: &str) {}
}

/// No progress output.
pub struct NoProgress;
impl Progress for NoProgress {}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub dataset: PathBuf,
    pub threads: usize,
    /// Baselines in the whole plan.
    pub planned: usize,
    /// Baselines of this shard.
    pub in_shard: usize,
    /// Of those, already complete before this run (resume).
    pub skipped: usize,
    pub ok: usize,
    pub failed: usize,
    pub wall_s: f64,
    /// The first failure of this run: (baseline_key, status, message).
    pub first_failure: Option<(String, &'static str, String)>,
    /// What the run found and repaired in the folder (also sent to
    /// [`Progress::warn`]).
    pub warnings: Vec<String>,
    /// Seconds spent on the dataset's integrity checks.
    pub integrity: IntegrityTimes,
}

impl RunSummary {
    pub fn baselines_per_s(&self) -> f64 {
        (self.ok + self.failed) as f64 / self.wall_s.max(1e-9)
    }
}

/// The rows of a few baselines of one worker on their way to the writer
/// (batched so that the channel and the allocator are not paid per baseline).
struct Batch {
    /// One [`Rows`] per analysis table, then `baselines`.
    rows: Vec<Rows>,
    ok: usize,
    failed: usize,
    /// The first failure in the batch: (plan index, status, message).
    first_failure: Option<(usize, &'static str, String)>,
}

impl Batch {
    fn new(tables: &[&'static TableDef]) -> Batch {
        let mut rows: Vec<Rows> = tables.iter().map(|t| Rows::new(t)).collect();
        rows.push(Rows::new(&table::BASELINES));
        Batch {
            rows,
            ok: 0,
            failed: 0,
            first_failure: None,
        }
    }

    /// Moves the rows of one finished baseline into the batch.
    fn add(&mut self, index: usize, out: &mut BaselineOutput) {
        for (dst, src) in self.rows.iter_mut().zip(out.tables.iter_mut()) {
            dst.append(src);
        }
        let last = self.rows.len() - 1;
        out.record.push_row(index, &mut self.rows[last]);
        if out.record.status == Status::Ok {
            self.ok += 1;
        } else {
            self.failed += 1;
            if self.first_failure.is_none() {
                self.first_failure = Some((
                    index,
                    out.record.status.as_str(),
                    out.record.message.clone().unwrap_or_default(),
                ));
            }
        }
    }

    fn baselines(&self) -> usize {
        self.ok + self.failed
    }
}

/// Baselines per batch, and the longest a batch waits.
const BATCH_BASELINES: usize = 32;
const BATCH_AGE: Duration = Duration::from_millis(50);

/// The order the workers take baselines in: one of each (configuration, speed)
/// in turn, so that the first baselines the workers take need different nominal
/// designs (pole references and warm starts, computed once per condition while
/// that condition's other baselines wait) and the workers compute those in
/// parallel instead of queueing behind one. Results do not depend on the order.
fn round_robin_by_condition(todo: Vec<&Baseline>) -> Vec<&Baseline> {
    let mut groups: Vec<((usize, u64), Vec<&Baseline>)> = Vec::new();
    for b in todo {
        let key = (b.configuration, b.speed_kt.to_bits());
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.push(b),
            None => groups.push((key, vec![b])),
        }
    }
    let longest = groups.iter().map(|(_, g)| g.len()).max().unwrap_or(0);
    (0..longest)
        .flat_map(|i| groups.iter().filter_map(move |(_, g)| g.get(i).copied()))
        .collect()
}

/// Runs `analysis` over the baselines of `options.shard` not yet complete in
/// `options.out/NAME`, writing the dataset.
pub fn run_sweep(
    spec: &Spec,
    plan: &Plan,
    analysis: &dyn BaselineAnalysis,
    options: &RunOptions,
    progress: &dyn Progress,
) -> Result<RunSummary, SweepError> {
    let started = Instant::now();
    let root = options.out.join(&spec.name);
    let folder = root.display().to_string();
    let dataset = Dataset::open(&root)?;
    let tables = analysis.tables(spec);
    let tag = options.shard.tag();
    let fingerprint = sweep_fingerprint(spec, plan, &tables);

    // The whole-run lock of this shard: no other live process writes its baselines.
    let _run_lock = dataset
        .lock_run(options.shard, plan)?
        .map_err(|c| SweepError::Conflict {
            folder: folder.clone(),
            reason: c.reason,
        })?;

    // Inspect, repair and prepare the folder under its lock.
    let conflict = |reason: String| SweepError::Conflict {
        folder: folder.clone(),
        reason,
    };
    let mut warnings: Vec<String> = Vec::new();
    let mut integrity = IntegrityTimes::default();
    let (done, run) = dataset.locked(|| -> Result<_, SweepError> {
        if options.overwrite {
            if options.shard.count > 1 {
                return Err(conflict(
                    "--overwrite cannot be combined with --shard (shards would remove each other's results)"
                        .into(),
                ));
            }
            dataset.begin_overwrite()?;
        } else if dataset.overwrite_unfinished() {
            warnings.push(format!(
                "{}: an --overwrite of this folder was stopped before it had removed the previous results; the removal is finished now",
                root.join(dataset::OVERWRITE_MARKER).display()
            ));
            dataset.begin_overwrite()?;
        }
        let mut write_new_manifest = !dataset.manifest_path().exists();
        match dataset.read_manifest() {
            Ok(None) => {}
            Ok(Some(manifest)) => {
                let format = manifest.get("format").and_then(|f| f.as_str());
                if format != Some(dataset::MANIFEST_FORMAT) {
                    return Err(conflict(format!(
                        "{}: format {}, not {}: written by another version of rotorsweep, without the records of its parts that a run checks; \
                         choose another --out or pass --overwrite",
                        dataset.manifest_path().display(),
                        format.map_or("missing".to_string(), |f| format!("`{f}`")),
                        dataset::MANIFEST_FORMAT
                    )));
                }
                if let Some(reason) = changed_input(&manifest, spec) {
                    return Err(conflict(reason));
                }
                let theirs = manifest.get("plan_fingerprint").and_then(|f| f.as_str());
                if theirs != Some(fingerprint.as_str()) {
                    return Err(conflict(different_sweep(&manifest, spec)));
                }
            }
            Err(reason) => {
                warnings.push(format!(
                    "{}: {reason}; written again from this spec (the chunk records carry the plan fingerprint, checked below)",
                    dataset.manifest_path().display()
                ));
                write_new_manifest = true;
            }
        }
        dataset.remove_stale_temporaries(&tag)?;
        let t0 = Instant::now();
        let survey = dataset.survey(Depth::Checksums)?;
        integrity.survey_s += t0.elapsed().as_secs_f64();
        refuse_what_was_not_written_here(&survey, &fingerprint).map_err(&conflict)?;

        let mut done = vec![false; plan.baselines.len()];
        let mut repair = Vec::new();
        let mut mine = 0;
        for c in &survey.chunks {
            if let Some(b) = c.record.baselines.iter().find(|b| **b >= done.len()) {
                return Err(conflict(format!(
                    "{}: holds baseline {b}, beyond this plan's {} (an edited record?); remove it and its chunk's parts, or pass --overwrite",
                    c.path.display(),
                    done.len()
                )));
            }
            let in_shard = c
                .record
                .baselines
                .iter()
                .filter(|b| options.shard.contains(**b))
                .count();
            mine += in_shard;
            if c.problems.is_empty() {
                for &b in &c.record.baselines {
                    done[b] = true;
                }
            } else if in_shard == c.record.baselines.len() {
                repair.push(c);
            } else if in_shard > 0 {
                return Err(conflict(format!(
                    "{}; its chunk ({}) also holds baselines of other shards, so {} cannot re-run it alone: an unsharded `--resume` re-runs it",
                    c.problems[0],
                    c.path.display(),
                    shard_words(options.shard)
                )));
            } else {
                warnings.push(format!(
                    "{}; a `--resume` of the shard that wrote it re-runs its baselines",
                    c.problems[0]
                ));
            }
        }
        // results of this slice, complete or not, need --resume (keep and
        // finish them; nothing to do when complete) or --overwrite
        let total = plan.shard(options.shard).count();
        if mine > 0 && !options.resume {
            let what = if options.shard.count > 1 { "shard" } else { "sweep" };
            return Err(conflict(if mine == total && repair.is_empty() {
                format!(
                    "already holds all {total} baselines of this {what} (complete); pass --resume to keep them \
                     (nothing left to run), or --overwrite to start again"
                )
            } else {
                format!(
                    "already holds {mine} of the {total} baselines of this {what}; pass --resume to finish it, \
                     or --overwrite to start again"
                )
            }));
        }
        for c in repair {
            warnings.push(format!(
                "{}; --resume runs the chunk's {} baseline(s) again",
                first_few(&c.problems, 3),
                c.record.baselines.len()
            ));
            dataset.remove_chunk(c)?;
        }
        if write_new_manifest || options.overwrite {
            let t0 = Instant::now();
            write_manifest(&dataset, spec, plan, &tables, &fingerprint)?;
            integrity.manifest_s += t0.elapsed().as_secs_f64();
        }
        dataset.end_overwrite()?;
        let run = dataset.next_run(&tag)?;
        Ok((done, run))
    })??;
    for w in &warnings {
        progress.warn(w);
    }

    let todo: Vec<&Baseline> = round_robin_by_condition(
        plan.shard(options.shard)
            .filter(|b| !done[b.index])
            .collect(),
    );
    let in_shard = plan.shard(options.shard).count();
    let threads = if options.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        options.threads
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("rotorsweep-worker-{i}"))
        .build()
        .map_err(|e| SweepError::Threads {
            threads,
            message: e.to_string(),
        })?;

    let mut writer = PartWriter::new(
        &dataset,
        plan,
        &tables,
        options.shard,
        run,
        options.writer,
        &fingerprint,
    )?;
    let mut summary = RunSummary {
        dataset: root.clone(),
        threads,
        planned: plan.baselines.len(),
        in_shard,
        skipped: in_shard - todo.len(),
        ok: 0,
        failed: 0,
        wall_s: 0.0,
        first_failure: None,
        warnings,
        integrity,
    };
    progress.start(todo.len() as u64);

    let next = AtomicUsize::new(0);
    let abort = AtomicBool::new(false);
    let (tx, rx) = mpsc::sync_channel::<Batch>(2 * threads + 4);
    let write_result = std::thread::scope(|s| {
        let todo = &todo;
        let (next, abort, tables) = (&next, &abort, &tables);
        s.spawn(move || {
            pool.scope(|ps| {
                for _ in 0..threads {
                    let tx = tx.clone();
                    ps.spawn(move |_| {
                        // Per-worker buffers, reused from baseline to baseline.
                        let mut scratch = BaselineOutput::new(tables);
                        let mut batch = Batch::new(tables);
                        let mut batch_started = Instant::now();
                        while !abort.load(Ordering::Relaxed) {
                            let i = next.fetch_add(1, Ordering::Relaxed);
                            let Some(b) = todo.get(i) else { break };
                            analyse_baseline(spec, plan, analysis, b, &mut scratch);
                            if batch.baselines() == 0 {
                                batch_started = Instant::now();
                            }
                            batch.add(b.index, &mut scratch);
                            if batch.baselines() >= BATCH_BASELINES
                                || batch_started.elapsed() >= BATCH_AGE
                            {
                                let full = std::mem::replace(&mut batch, Batch::new(tables));
                                if tx.send(full).is_err() {
                                    return;
                                }
                            }
                        }
                        if batch.baselines() > 0 {
                            let _ = tx.send(batch);
                        }
                    });
                }
                drop(tx);
            });
        });
        let result = write_all(&rx, &mut writer, tables, options, progress, &mut summary);
        if result.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        drop(rx);
        result
    });
    progress.finish();
    summary.integrity.hashing_s += writer.integrity.hashing_s;
    summary.integrity.records_s += writer.integrity.records_s;
    write_result?;

    let t0 = Instant::now();
    dataset.locked(|| write_manifest(&dataset, spec, plan, &tables, &fingerprint))??;
    summary.integrity.manifest_s += t0.elapsed().as_secs_f64();
    summary.wall_s = started.elapsed().as_secs_f64();
    Ok(summary)
}

/// Runs one baseline into `out` (cleared first), turning errors, panics and
/// non-finite results into a failed record.
pub(crate) fn analyse_baseline(
    spec: &Spec,
    plan: &Plan,
    analysis: &dyn BaselineAnalysis,
    b: &Baseline,
    out: &mut BaselineOutput,
) {
    out.tables.iter_mut().for_each(Rows::clear);
    out.record = BaselineRecord::default();
    let config = baseline_configuration(&spec.configurations[b.configuration].config, plan, b);
    let job = BaselineJob {
        baseline: b,
        config: &config,
        spec,
    };
    let result = catch_unwind(AssertUnwindSafe(|| analysis.analyse(&job, out)));
    let failure = match result {
        Ok(Ok(())) => None,
        Ok(Err(f)) => Some(f),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            out.tables.iter_mut().for_each(Rows::clear);
            Some(BaselineFailure::error(format!(
                "internal error (panic): {what}"
            )))
        }
    };
    let non_finite = out.tables.iter().find_map(|r| {
        r.first_non_finite().map(|(c, x)| {
            BaselineFailure::error(format!("non-finite value {x} in {}.{c}", r.def().name))
        })
    });
    if non_finite.is_some() {
        out.tables.iter_mut().for_each(Rows::clear);
    }
    if let Some(f) = failure.or(non_finite) {
        out.record.status = f.status;
        out.record.message = Some(f.message);
    }
    if out.record.status == Status::Ok {
        out.record.message = None;
    }
}

/// The writer loop: collects batches into chunks and commits them;
/// returns when every worker is done.
fn write_all(
    rx: &mpsc::Receiver<Batch>,
    writer: &mut PartWriter<'_>,
    tables: &[&'static TableDef],
    options: &RunOptions,
    progress: &dyn Progress,
    summary: &mut RunSummary,
) -> Result<(), DatasetError> {
    let mut chunk = Batch::new(tables);
    let baselines = tables.len();
    let mut chunk_started = Instant::now();
    let max_age = Duration::from_secs_f64(options.flush_seconds.max(0.0));
    let max_rows = 4 * options.writer.row_group_rows.max(1);
    // bytes buffered over all tables, counted once per batch as it arrives
    let mut buffered = 0;
    for mut batch in rx.iter() {
        for (dst, src) in chunk.rows.iter_mut().zip(batch.rows.iter_mut()) {
            buffered += src.heap_bytes();
            dst.append(src);
        }
        summary.ok += batch.ok;
        summary.failed += batch.failed;
        chunk.ok += batch.ok;
        chunk.failed += batch.failed;
        if summary.first_failure.is_none()
            && let Some((index, status, message)) = batch.first_failure
        {
            summary.first_failure = Some((writer.baseline_key(index).to_string(), status, message));
        }
        progress.advance(batch.ok as u64, batch.failed as u64);
        let full = chunk.rows[baselines].len() >= options.chunk_baselines.max(1)
            || chunk.rows.iter().any(|r| r.len() >= max_rows)
            || chunk_started.elapsed() >= max_age
            || buffered >= options.buffer_bytes.max(1);
        if full {
            writer.commit(&mut chunk.rows, chunk.ok, chunk.failed)?;
            chunk.rows.iter_mut().for_each(Rows::clear);
            (chunk.ok, chunk.failed) = (0, 0);
            buffered = 0;
            chunk_started = Instant::now();
        }
    }
    if !chunk.rows[baselines].is_empty() {
        writer.commit(&mut chunk.rows, chunk.ok, chunk.failed)?;
    }
    Ok(())
}

/// What must agree for two runs to share a folder: the plan, the analysis
/// settings, every configuration's content and the tables written.
fn sweep_fingerprint(spec: &Spec, plan: &Plan, tables: &[&'static TableDef]) -> String {
    let mut extra = vec![
        serde_json::to_string(&spec.analysis).unwrap_or_default(),
        serde_json::to_string(&spec.sensitivities).unwrap_or_default(),
        serde_json::to_string(&spec.hq).unwrap_or_default(),
    ];
    // a user boundary file's content, not only its path
    if let Some(b) = &spec.hq.boundaries {
        extra.push(std::fs::read_to_string(b).unwrap_or_default());
    }
    extra.extend(
        spec.configurations
            .iter()
            .map(|c| serde_json::to_string(&c.config).unwrap_or_default()),
    );
    extra.extend(tables.iter().map(|t| t.name.to_string()));
    plan.fingerprint(&extra.iter().map(String::as_str).collect::<Vec<_>>())
}

/// The first input file of the folder's manifest whose content differs from
/// the spec's (a configuration or airfoil edited under an existing dataset),
/// as a reason; `None` when all agree or the manifest records none.
fn changed_input(manifest: &serde_json::Value, spec: &Spec) -> Option<String> {
    let recorded: Vec<super::spec::InputFile> =
        serde_json::from_value(manifest.get("inputs")?.clone()).ok()?;
    for old in &recorded {
        let Some(new) = spec.inputs.iter().find(|i| i.role == old.role) else {
            continue;
        };
        if new.fingerprint != old.fingerprint {
            return Some(format!(
                "the {} `{}` has changed since this folder's results were written (content fingerprint {} then, {} now); \
                 resuming would mix both in one dataset: restore the file, choose another --out, or pass --overwrite",
                old.role, new.file, old.fingerprint, new.fingerprint,
            ));
        }
    }
    None
}

/// The spec's sections as the manifest records them (`spec`).
fn spec_sections(spec: &Spec) -> serde_json::Value {
    use serde_json::json;
    json!({
        "configurations": spec.configurations.iter().map(|c| json!({"name": c.name, "source": c.source})).collect::<Vec<_>>(),
        "speeds_kt": spec.speeds_kt,
        "design": spec.design,
        "analysis": spec.analysis,
        "sensitivities": spec.sensitivities,
        "hq": spec.hq,
    })
}

/// Why a folder whose manifest has another plan fingerprint is refused,
/// naming the spec section that differs when one does.
fn different_sweep(manifest: &serde_json::Value, spec: &Spec) -> String {
    let ours = spec_sections(spec);
    let theirs = manifest.get("spec");
    let differing = ours
        .as_object()
        .into_iter()
        .flatten()
        .find_map(|(key, mine)| {
            let other = theirs.and_then(|t| t.get(key));
            (other != Some(mine)).then(|| {
                let short = |v: Option<&serde_json::Value>| {
                    let text = v.map_or("nothing".to_string(), |v| v.to_string());
                    crate::config::excerpt(&text, 160)
                };
                format!(
                    "`{key}` is {} there and {} in this spec",
                    short(other),
                    short(Some(mine))
                )
            })
        });
    let what = differing.unwrap_or_else(|| {
        "its plan fingerprint differs (the configurations' content, a boundary file or the tables written)".into()
    });
    format!(
        "holds the results of a different sweep under the same name: {what}; \
         choose another --out or pass --overwrite"
    )
}

/// Refuses what the folder holds that this sweep's runs did not write: part
/// files no record lists, unreadable records, records of another plan,
/// baselines recorded twice. Each reason names the files.
fn refuse_what_was_not_written_here(
    survey: &dataset::Survey,
    fingerprint: &str,
) -> Result<(), String> {
    // an unreadable record first: the parts it listed are strays because of it
    if let Some((path, reason)) = survey.bad_records.first() {
        return Err(format!(
            "{}: {reason}; `rotorsweep verify` lists every problem of the folder: remove the file (and the parts of its chunk), or pass --overwrite",
            path.display()
        ));
    }
    if !survey.strays.is_empty() {
        let names: Vec<String> = survey
            .strays
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        return Err(format!(
            "{} not written by this dataset's runs (no chunk record lists {}; a copy, or a part of another dataset): \
             remove or move {}, or pass --overwrite",
            first_few(&names, 4),
            if names.len() == 1 { "it" } else { "them" },
            if names.len() == 1 { "it" } else { "them" },
        ));
    }
    if let Some(c) = survey
        .chunks
        .iter()
        .find(|c| c.record.plan_fingerprint != fingerprint)
    {
        return Err(format!(
            "holds the results of a different sweep under the same name: {} has plan fingerprint {}, this spec {fingerprint}; \
             choose another --out or pass --overwrite",
            c.path.display(),
            c.record.plan_fingerprint
        ));
    }
    if let Some((b, records)) = survey.duplicates.first() {
        let names: Vec<String> = records.iter().map(|p| p.display().to_string()).collect();
        return Err(format!(
            "baseline {b} is recorded by {} chunks ({}): a copied record? Remove the copy, or pass --overwrite",
            names.len(),
            names.join(", ")
        ));
    }
    Ok(())
}

/// Writes `manifest.json`: the spec, the version, the plan, the schemas, the
/// spec's warnings and the counts of the intact chunk records in the folder
/// (hold the lock).
pub fn write_manifest(
    dataset: &Dataset,
    spec: &Spec,
    plan: &Plan,
    tables: &[&'static TableDef],
    fingerprint: &str,
) -> Result<(), DatasetError> {
    use serde_json::json;
    let (records, _) = dataset.records()?;
    let records: Vec<&ChunkRecord> = records
        .iter()
        .map(|(_, r)| r)
        .filter(|r| r.plan_fingerprint == fingerprint)
        .collect();
    let mut all: Vec<&'static TableDef> = tables.to_vec();
    all.push(&table::BASELINES);
    let keys = table::key_fields(plan);
    let mut table_docs = serde_json::Map::new();
    for t in &all {
        let columns: Vec<_> = keys
            .iter()
            .map(|(n, ty, unit, d)| json!({"name": n, "type": ty.name(), "unit": unit, "description": d, "nullable": false}))
            .chain(t.columns.iter().map(|c| {
                json!({"name": c.name, "type": c.ty.name(), "unit": c.unit, "description": c.description, "nullable": c.nullable})
            }))
            .collect();
        let mine: Vec<_> = records
            .iter()
            .flat_map(|r| r.parts.iter())
            .filter(|p| p.table == t.name)
            .collect();
        table_docs.insert(
            t.name.to_string(),
            json!({
                "one_row_per": t.one_row_per,
                "parts": mine.len(),
                "rows": mine.iter().map(|p| p.rows).sum::<u64>(),
                "columns": columns,
            }),
        );
    }
    let stations: Vec<_> = plan
        .station_elements
        .iter()
        .enumerate()
        .map(|(b, e)| {
            json!({
                "block": b + 1,
                "elements": e,
                "columns": [format!("station{}_gj_scale", b + 1), format!("station{}_ei_flap_scale", b + 1), format!("station{}_ei_lag_scale", b + 1)],
            })
        })
        .collect();
    let complete: usize = records.iter().map(|r| r.baselines.len()).sum();
    let ok: usize = records.iter().map(|r| r.ok).sum();
    let manifest = json!({
        "format": dataset::MANIFEST_FORMAT,
        "rotorsweep_version": env!("CARGO_PKG_VERSION"),
        "name": spec.name,
        "spec_file": spec.file,
        "spec_text": spec.text,
        "spec": spec_sections(spec),
        "plan_fingerprint": fingerprint,
        "inputs": spec.inputs,
        "warnings": spec.warnings,
        "station_blocks": stations,
        "counts": {
            "baselines_planned": plan.baselines.len(),
            "baselines_complete": complete,
            "baselines_ok": ok,
            "baselines_failed": complete - ok,
        },
        "tables": table_docs,
    });
    let text = serde_json::to_string_pretty(&manifest).unwrap_or_default();
    dataset.write_atomic("manifest.json", &text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::analysis::StandardAnalysis;

    const BASE: &str = "name = \"t\"\nconfigurations = [\"bo105\"]\nspeeds_kt = [0, 40]\n\
        [design]\ngj_scale = [0.9, 1.1]\n[analysis]\nmodes = 6\n";

    fn fingerprint_of(text: &str, dir: Option<&std::path::Path>) -> String {
        let spec = Spec::parse("t.toml", text, dir).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let plan = Plan::new(&spec);
        sweep_fingerprint(&spec, &plan, &StandardAnalysis::new().tables(&spec))
    }

    /// Two runs share a folder only with equal fingerprints: every setting
    /// that changes a number must change it, and nothing else may. The list
    /// is every key of a spec (docs/interface.md), each changed once.
    #[test]
    fn every_setting_that_changes_a_result_changes_the_fingerprint() {
        let base = fingerprint_of(BASE, None);
        let changed = [
            BASE.replace("speeds_kt = [0, 40]", "speeds_kt = [0, 41]"),
            BASE.replace("gj_scale = [0.9, 1.1]", "gj_scale = [0.9, 1.2]"),
            BASE.replace("gj_scale = [0.9, 1.1]", "gj_scale = [1.1, 0.9]"),
            BASE.replace(
                "gj_scale = [0.9, 1.1]\n",
                "gj_scale = [0.9, 1.1]\nei_flap_scale = [1.1]\n",
            ),
            BASE.replace(
                "gj_scale = [0.9, 1.1]\n",
                "gj_scale = [0.9, 1.1]\nei_lag_scale = [1.1]\n",
            ),
            BASE.replace(
                "configurations = [\"bo105\"]",
                "configurations = [\"uh60\"]",
            ),
            BASE.replace("modes = 6", "modes = 5"),
            format!("{BASE}harmonics = 3\n"),
            format!("{BASE}azimuths = 9\n"),
            format!("{BASE}warm_start = false\n"),
            format!("{BASE}trim_tolerance = 1e-9\n"),
            format!("{BASE}through = \"hq\"\n"),
            format!("{BASE}[sensitivities]\nparameters = [\"GJ\"]\n"),
            format!("{BASE}[sensitivities]\nmethods = [\"total\"]\n"),
            format!("{BASE}[sensitivities]\nfd_steps = [2e-4]\n"),
            format!("{BASE}[sensitivities]\nelements = [0, 1]\n"),
            format!("{BASE}[sensitivities]\nfd_elements = [0, 1]\n"),
            format!("{BASE}[sensitivities]\nextrapolation_steps = [0.1]\n"),
            format!("{BASE}[hq]\naxes = [\"pitch\"]\n"),
            format!("{BASE}[hq]\nmte = \"all_other_uce1_attended\"\n"),
            format!("{BASE}[hq]\nomega_min_rad_s = 0.5\n"),
            format!("{BASE}[[design.station]]\nelements = [2]\n"),
        ];
        let mut seen = vec![base.clone()];
        for text in &changed {
            let f = fingerprint_of(text, None);
            assert!(
                !seen.contains(&f),
                "unchanged or repeated fingerprint for\n{text}"
            );
            seen.push(f);
        }
        // what changes no number: comments, blank lines, key order, number spelling
        let same = [
            format!("# a comment\n{BASE}"),
            BASE.replace("\n[design]", "\n\n[design]"),
            BASE.replace("gj_scale = [0.9, 1.1]", "gj_scale = [0.90, 1.10]"),
            BASE.replace(
                "configurations = [\"bo105\"]\nspeeds_kt = [0, 40]",
                "speeds_kt = [0.0, 40.0]\nconfigurations = [\"bo105\"]",
            ),
            format!("{BASE}harmonics = 4\n"),
        ];
        for text in &same {
            assert_eq!(fingerprint_of(text, None), base, "{text}");
        }
    }

    #[test]
    fn a_configuration_or_boundary_file_s_content_changes_the_fingerprint() {
        let dir =
            std::env::temp_dir().join(format!("rotorsweep-fingerprint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bo105 = crate::config::shipped_text("bo105").unwrap();
        std::fs::write(
            dir.join("heli.toml"),
            bo105.replace("name = \"bo105\"", "name = \"heli\""),
        )
        .unwrap();
        let boundaries = include_str!("../../data/ads33/hover_low_speed.toml");
        std::fs::write(dir.join("b.toml"), boundaries).unwrap();
        let text = "name = \"t\"\nconfigurations = [\"heli.toml\"]\nspeeds_kt = [0]\n[hq]\nboundaries = \"b.toml\"\n";
        let base = fingerprint_of(text, Some(&dir));
        // one configuration value
        std::fs::write(
            dir.join("heli.toml"),
            bo105
                .replace("name = \"bo105\"", "name = \"heli\"")
                .replace("mass_kg = 2100.0", "mass_kg = 2101.0"),
        )
        .unwrap();
        let config_changed = fingerprint_of(text, Some(&dir));
        assert_ne!(config_changed, base);
        // one boundary point
        let moved = boundaries.replacen("tau_p = 0.12", "tau_p = 0.125", 1);
        assert_ne!(
            moved, boundaries,
            "the shipped file has a point at tau_p = 0.12"
        );
        std::fs::write(dir.join("b.toml"), moved).unwrap();
        let boundary_changed = fingerprint_of(text, Some(&dir));
        assert_ne!(boundary_changed, config_changed);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
