//! The output folder as one Parquet dataset that checks itself, survives kills
//! and is shared by concurrent shards.
//!
//! Layout of `OUT/NAME/`:
//! - `TABLE/part-s{K}of{N}-r{RUN}-{CHUNK}.parquet`: one file per table per
//!   chunk of baselines, written as a hidden `.part-….parquet.tmp` (ignored
//!   by polars globs and pyarrow datasets) and renamed when complete;
//! - `_records/part-s{K}of{N}-r{RUN}-{CHUNK}.json`: the record of one chunk
//!   ([`ChunkRecord`]): the sweep's plan fingerprint, the chunk's baselines
//!   and, for every part it wrote, the table, file, row count, byte size,
//!   xxHash64 checksum and rows per baseline. A chunk is committed, and its
//!   baselines complete, exactly when its record exists;
//! - `manifest.json`: spec, version, plan fingerprint, station blocks,
//!   warnings, counts (written from the records);
//! - `.lock`: an advisory file lock held while a chunk is committed and while
//!   the folder is inspected, so inspection never sees a chunk half-committed;
//! - `.run-s{K}of{N}.lock`: held by the process running shard K/N for its
//!   whole run (pid, host and start time inside, for messages). A second run
//!   of the same shard, or of any shard sharing baselines with a running one
//!   (an unsharded run beside shards, `0/2` beside `0/4`), is refused, so no
//!   baseline is written twice; disjoint shards run side by side. The lock
//!   is the kernel's (`flock`): it ends with its process, so a killed run
//!   leaves no stale lock;
//! - `.overwrite-unfinished`: present only while `--overwrite` removes the
//!   previous results; a run that finds it (the overwrite was killed)
//!   finishes the removal first, so a kill at any moment leaves either the old
//!   dataset or one that `--resume` completes.
//!
//! Commit protocol of a chunk: every part is written under its temporary
//! name (its checksum computed from the bytes as they are written) and
//! synced, then the record; then, under the lock, the record is renamed into
//! place — the commit — and the parts after it. A kill before the record's
//! rename leaves only temporary files (removed by the next run); a kill
//! between the renames leaves a record whose parts are missing, which the
//! next `--resume` finds like any other damage. So every final part a run
//! finds is listed by a record, and one that is not was not written by this
//! dataset's runs.
//!
//! [`Dataset::survey`] checks every record and every part it lists (present,
//! byte size, checksum; with [`Depth::Rows`] also the rows per baseline read
//! back from the file) and finds the parts no record lists;
//! `rotorsweep run --resume` re-runs the baselines of damaged chunks and
//! `rotorsweep verify` reports everything ([`verify`]).
use super::plan::{Plan, Shard};
use super::table::{self, Rows, TableDef};
use arrow_array::{Array, Int64Array};
use parquet::arrow::ArrowWriter;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs::{self, File};
use std::hash::Hasher as _;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Errors of the dataset folder.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: io::Error,
    },
    #[error("{path}: {source}")]
    Parquet {
        path: String,
        #[source]
        source: parquet::errors::ParquetError,
    },
    #[error("{path}: {message}")]
    Corrupt { path: String, message: String },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> DatasetError + '_ {
    move |source| DatasetError::Io {
        path: path.display().to_string(),
        source,
    }
}

fn pq_err(path: &Path) -> impl FnOnce(parquet::errors::ParquetError) -> DatasetError + '_ {
    move |source| DatasetError::Parquet {
        path: path.display().to_string(),
        source,
    }
}

/// The folder of chunk records inside the dataset.
pub const RECORDS: &str = "_records";
/// Present while `--overwrite` removes the previous results.
pub const OVERWRITE_MARKER: &str = ".overwrite-unfinished";
/// `format` of a [`ChunkRecord`].
pub const RECORD_FORMAT: &str = "rotorsweep-chunk/1";
/// `format` of `manifest.json`.
pub const MANIFEST_FORMAT: &str = "rotorsweep-dataset/2";

/// The record of one committed chunk (`_records/STEM.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChunkRecord {
    /// [`RECORD_FORMAT`].
    pub format: String,
    /// The chunk's stem, `part-s{K}of{N}-r{RUN}-{CHUNK}`: its parts are
    /// `TABLE/STEM.parquet`, its record `_records/STEM.json`.
    pub chunk: String,
    /// The sweep's plan fingerprint (the manifest's `plan_fingerprint`).
    pub plan_fingerprint: String,
    /// The chunk's baselines (plan indices), ascending.
    pub baselines: Vec<usize>,
    /// How many of them are ok, and failed.
    pub ok: usize,
    pub failed: usize,
    /// One entry per table with rows in the chunk (`baselines` always).
    pub parts: Vec<PartRecord>,
}

/// One part file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartRecord {
    pub table: String,
    pub file: String,
    pub rows: u64,
    pub bytes: u64,
    /// xxHash64 (seed 0) of the file's bytes, 16 hex digits.
    pub checksum: String,
    /// Rows of each of the chunk's baselines, in the order of
    /// [`ChunkRecord::baselines`].
    pub rows_per_baseline: Vec<u32>,
}

/// The checksum of a part: xxHash64 with seed 0, as 16 hex digits.
pub fn checksum_hex(hash: u64) -> String {
    format!("{hash:016x}")
}

/// The xxHash64 checksum and byte count of a file, read in 1 MiB blocks.
pub fn file_checksum(path: &Path) -> io::Result<(String, u64)> {
    let mut file = File::open(path)?;
    let mut hasher = twox_hash::XxHash64::with_seed(0);
    let mut buffer = vec![0u8; 1 << 20];
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buffer)?;
        if n == 0 {
            break;
        }
        hasher.write(&buffer[..n]);
        bytes += n as u64;
    }
    Ok((checksum_hex(hasher.finish()), bytes))
}

/// A writer that hashes and counts what goes through it: the checksum of a
/// part is taken from the bytes as they are written, never re-read.
struct Hashing<W> {
    inner: W,
    hasher: twox_hash::XxHash64,
    bytes: u64,
    /// Time spent hashing (the integrity checks' cost, [`IntegrityTimes`]).
    hashing: Duration,
}

impl<W: Write> Write for Hashing<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        let t0 = Instant::now();
        self.hasher.write(&buf[..n]);
        self.hashing += t0.elapsed();
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// `(shard, run, chunk)` of a stem `part-s{K}of{N}-r{RUN}-{CHUNK}`.
pub fn parse_stem(stem: &str) -> Option<(Shard, u32, u32)> {
    let rest = stem.strip_prefix("part-s")?;
    let (k, rest) = rest.split_once("of")?;
    let (n, rest) = rest.split_once("-r")?;
    let (run, chunk) = rest.split_once('-')?;
    let shard = Shard {
        index: k.parse().ok()?,
        count: n.parse().ok()?,
    };
    if shard.count == 0 || shard.index >= shard.count || run.len() < 3 || chunk.len() < 5 {
        return None;
    }
    Some((shard, run.parse().ok()?, chunk.parse().ok()?))
}

/// The readable records of a folder (path, record) and its other files in
/// `_records/` (path, why it is not a record).
pub type Records = (Vec<(PathBuf, ChunkRecord)>, Vec<(PathBuf, String)>);

/// Seconds spent on the integrity checks of one run, to compare with its
/// wall time (`cargo bench --bench sweep`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IntegrityTimes {
    /// Hashing the parts as they were written.
    pub hashing_s: f64,
    /// Writing, syncing and renaming the chunk records.
    pub records_s: f64,
    /// Checking the folder before the run: every record, every part's size
    /// and checksum.
    pub survey_s: f64,
    /// Writing the manifest (from the records) before and after the run: not
    /// a check, and written before the records existed too (then from every
    /// part's footer); kept apart.
    pub manifest_s: f64,
}

impl IntegrityTimes {
    /// The checks: hashing, records and survey (not the manifest).
    pub fn total_s(&self) -> f64 {
        self.hashing_s + self.records_s + self.survey_s
    }
}

/// The dataset folder `OUT/NAME`.
#[derive(Debug)]
pub struct Dataset {
    root: PathBuf,
    lock: File,
}

/// How deep [`Dataset::survey`] looks at every part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Depth {
    /// Present, byte size and checksum as recorded.
    Checksums,
    /// Also the rows of every baseline, read back from the file.
    Rows,
}

/// One record found in `_records/`, with what is wrong with its chunk
/// (empty: every part as recorded).
#[derive(Debug, Clone)]
pub struct ChunkState {
    pub path: PathBuf,
    pub record: ChunkRecord,
    pub problems: Vec<String>,
}

/// What [`Dataset::survey`] found.
#[derive(Debug, Clone, Default)]
pub struct Survey {
    /// Every readable record, by name.
    pub chunks: Vec<ChunkState>,
    /// Files of `_records/` that are not a readable record of this layout
    /// (path, reason).
    pub bad_records: Vec<(PathBuf, String)>,
    /// Part files (`*.parquet` in a table folder) that no record lists.
    pub strays: Vec<PathBuf>,
    /// Baselines listed by more than one record: (baseline, the records).
    pub duplicates: Vec<(usize, Vec<PathBuf>)>,
    /// Whether an `--overwrite` did not finish.
    pub overwrite_unfinished: bool,
}

impl Survey {
    /// The chunks whose every part is as recorded.
    pub fn intact(&self) -> impl Iterator<Item = &ChunkRecord> {
        self.chunks
            .iter()
            .filter(|c| c.problems.is_empty())
            .map(|c| &c.record)
    }
}

/// Up to `n` items of a list, then `(and K more)`.
pub fn first_few<T: std::fmt::Display>(items: &[T], n: usize) -> String {
    let shown: Vec<String> = items.iter().take(n).map(|x| x.to_string()).collect();
    let mut text = shown.join(", ");
    if items.len() > n {
        text.push_str(&format!(" (and {} more)", items.len() - n));
    }
    text
}

impl Dataset {
    /// Opens (creating it if needed) the folder `root`.
    pub fn open(root: &Path) -> Result<Dataset, DatasetError> {
        if root.exists() && !root.is_dir() {
            return Err(DatasetError::Io {
                path: root.display().to_string(),
                source: io::Error::new(
                    io::ErrorKind::AlreadyExists,
                    "exists and is not a folder (the dataset is a folder)",
                ),
            });
        }
        fs::create_dir_all(root).map_err(io_err(root))?;
        let lock_path = root.join(".lock");
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(io_err(&lock_path))?;
        Ok(Dataset {
            root: root.to_path_buf(),
            lock,
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn manifest_path(&self) -> PathBuf {
        self.root.join("manifest.json")
    }

    /// Runs `f` holding the folder's exclusive lock.
    pub fn locked<T>(&self, f: impl FnOnce() -> T) -> Result<T, DatasetError> {
        let path = self.root.join(".lock");
        self.lock.lock().map_err(io_err(&path))?;
        let out = f();
        self.lock.unlock().map_err(io_err(&path))?;
        Ok(out)
    }

    fn table_dir(&self, table: &str) -> PathBuf {
        self.root.join(table)
    }

    fn records_dir(&self) -> PathBuf {
        self.root.join(RECORDS)
    }

    /// Whether an `--overwrite` of this folder was killed before it finished.
    pub fn overwrite_unfinished(&self) -> bool {
        self.root.join(OVERWRITE_MARKER).exists()
    }

    /// Starts an `--overwrite`: the marker, then every previous result
    /// removed ([`Self::remove_results`]); [`Self::end_overwrite`] once the
    /// new manifest is written (hold the lock).
    pub fn begin_overwrite(&self) -> Result<(), DatasetError> {
        self.write_atomic(
            OVERWRITE_MARKER,
            "an --overwrite is removing the previous results\n",
        )?;
        self.remove_results()
    }

    /// Removes the marker of [`Self::begin_overwrite`].
    pub fn end_overwrite(&self) -> Result<(), DatasetError> {
        let path = self.root.join(OVERWRITE_MARKER);
        match fs::remove_file(&path) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => Err(io_err(&path)(e)),
            _ => Ok(()),
        }
    }

    /// Removes every table folder of the registry, the records and the
    /// manifest (for `--overwrite`, and to finish an interrupted one).
    pub fn remove_results(&self) -> Result<(), DatasetError> {
        for name in table::REGISTRY.iter().map(|t| t.name).chain([RECORDS]) {
            let dir = self.root.join(name);
            match fs::remove_dir_all(&dir) {
                Ok(()) => {}
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(io_err(&dir)(e)),
            }
        }
        match fs::remove_file(self.manifest_path()) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => Err(io_err(&self.manifest_path())(e)),
            _ => Ok(()),
        }
    }

    /// The manifest: `Ok(None)` when absent, `Err(reason)` when unreadable.
    pub fn read_manifest(&self) -> Result<Option<serde_json::Value>, String> {
        read_manifest_at(&self.manifest_path())
    }

    /// Whether a live process holds the run lock of shard `tag`.
    fn run_is_live(&self, tag: &str) -> bool {
        let path = self.root.join(format!(".run-{tag}.lock"));
        let Ok(file) = File::options().read(true).write(true).open(&path) else {
            return false;
        };
        match file.try_lock() {
            Ok(()) => {
                let _ = file.unlock();
                false
            }
            Err(_) => true,
        }
    }

    /// Removes the temporary files (`.part-….tmp`) of shard `tag` and of
    /// every shard no live process runs: what killed commits left (hold the
    /// lock). Returns the number of files removed.
    pub fn remove_stale_temporaries(&self, tag: &str) -> Result<usize, DatasetError> {
        let mut removed = 0;
        let mut live: HashMap<String, bool> = HashMap::new();
        let dirs = table::REGISTRY
            .iter()
            .map(|t| self.table_dir(t.name))
            .chain([self.records_dir()]);
        for dir in dirs {
            let Ok(entries) = fs::read_dir(&dir) else {
                continue;
            };
            for e in entries {
                let e = e.map_err(io_err(&dir))?;
                let name = e.file_name().to_string_lossy().into_owned();
                let Some(stem) = name
                    .strip_prefix('.')
                    .and_then(|n| n.strip_suffix(".tmp"))
                    .and_then(|n| n.rsplit_once('.').map(|(s, _)| s))
                else {
                    continue;
                };
                let Some((shard, _, _)) = parse_stem(stem) else {
                    continue;
                };
                let other = shard.tag();
                let stale = other == tag
                    || !*live
                        .entry(other.clone())
                        .or_insert_with(|| self.run_is_live(&other));
                if stale {
                    fs::remove_file(e.path()).map_err(io_err(&e.path()))?;
                    removed += 1;
                }
            }
        }
        Ok(removed)
    }

    /// Every record of `_records/`, parsed (no part is opened), and the files
    /// there that are not readable records (with why).
    pub fn records(&self) -> Result<Records, DatasetError> {
        let dir = self.records_dir();
        let mut good = Vec::new();
        let mut bad = Vec::new();
        let entries = match fs::read_dir(&dir) {
            Ok(entries) => entries,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok((good, bad)),
            Err(e) => return Err(io_err(&dir)(e)),
        };
        let mut names = Vec::new();
        for e in entries {
            let e = e.map_err(io_err(&dir))?;
            let name = e.file_name().to_string_lossy().into_owned();
            if !name.starts_with('.') {
                names.push(name);
            }
        }
        names.sort();
        for name in names {
            let path = dir.join(&name);
            match read_record(&path, &name) {
                Ok(r) => good.push((path, r)),
                Err(reason) => bad.push((path, reason)),
            }
        }
        Ok((good, bad))
    }

    /// Checks every record and every part it lists, and finds the part files
    /// no record lists (hold the lock while a run may write).
    pub fn survey(&self, depth: Depth) -> Result<Survey, DatasetError> {
        let (records, bad_records) = self.records()?;
        let mut survey = Survey {
            bad_records,
            overwrite_unfinished: self.overwrite_unfinished(),
            ..Survey::default()
        };
        let mut listed: HashSet<PathBuf> = HashSet::new();
        let mut owners: BTreeMap<usize, Vec<PathBuf>> = BTreeMap::new();
        for (path, record) in records {
            let mut problems: Vec<String> = record_consistency(&record)
                .into_iter()
                .map(|p| format!("{}: {p}", path.display()))
                .collect();
            for part in &record.parts {
                let file = self.table_dir(&part.table).join(&part.file);
                listed.insert(file.clone());
                problems.extend(check_part(&file, part, &record, depth));
            }
            for &b in &record.baselines {
                owners.entry(b).or_default().push(path.clone());
            }
            survey.chunks.push(ChunkState {
                path,
                record,
                problems,
            });
        }
        survey.duplicates = owners.into_iter().filter(|(_, r)| r.len() > 1).collect();
        for t in table::REGISTRY {
            let dir = self.table_dir(t.name);
            let Ok(entries) = fs::read_dir(&dir) else {
                continue;
            };
            let mut strays = Vec::new();
            for e in entries {
                let e = e.map_err(io_err(&dir))?;
                let name = e.file_name().to_string_lossy().into_owned();
                if !name.starts_with('.')
                    && name.ends_with(".parquet")
                    && !listed.contains(&e.path())
                {
                    strays.push(e.path());
                }
            }
            strays.sort();
            survey.strays.extend(strays);
        }
        Ok(survey)
    }

    /// Removes a chunk's parts, then its record (hold the lock): a kill in
    /// between leaves a record whose parts are missing, found again.
    pub fn remove_chunk(&self, state: &ChunkState) -> Result<(), DatasetError> {
        for part in &state.record.parts {
            let path = self.table_dir(&part.table).join(&part.file);
            match fs::remove_file(&path) {
                Ok(()) => {}
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(io_err(&path)(e)),
            }
        }
        fs::remove_file(&state.path).map_err(io_err(&state.path))
    }

    /// The next free run number of shard `tag`, from the records' names.
    pub fn next_run(&self, tag: &str) -> Result<u32, DatasetError> {
        let (records, bad) = self.records()?;
        let mut next = 1;
        let names = records
            .iter()
            .map(|(p, _)| p)
            .chain(bad.iter().map(|(p, _)| p));
        for path in names {
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
            if let Some((shard, run, _)) = stem.as_deref().and_then(parse_stem)
                && shard.tag() == tag
            {
                next = next.max(run + 1);
            }
        }
        Ok(next)
    }

    /// Writes `text` to `name` in the folder atomically (temporary + rename).
    pub fn write_atomic(&self, name: &str, text: &str) -> Result<(), DatasetError> {
        let tmp = self.root.join(format!(".{name}.tmp{}", std::process::id()));
        fs::write(&tmp, text).map_err(io_err(&tmp))?;
        let path = self.root.join(name);
        fs::rename(&tmp, &path).map_err(io_err(&path))
    }
}

/// A manifest file: `Ok(None)` when absent, `Err(reason)` when unreadable.
fn read_manifest_at(path: &Path) -> Result<Option<serde_json::Value>, String> {
    let text = match fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read: {e}")),
    };
    match serde_json::from_str::<serde_json::Value>(&text) {
        Ok(v) if v.is_object() => Ok(Some(v)),
        Ok(_) => Err("not a JSON object".into()),
        Err(e) => Err(format!("not valid JSON ({e})")),
    }
}

/// A record file, checked against its name.
fn read_record(path: &Path, name: &str) -> Result<ChunkRecord, String> {
    let Some(stem) = name.strip_suffix(".json") else {
        return Err("not a chunk record (records are `part-s{K}of{N}-r{RUN}-{CHUNK}.json`)".into());
    };
    if parse_stem(stem).is_none() {
        return Err("not a chunk record (records are `part-s{K}of{N}-r{RUN}-{CHUNK}.json`)".into());
    }
    let text = fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let record: ChunkRecord =
        serde_json::from_str(&text).map_err(|e| format!("not a readable chunk record ({e})"))?;
    if record.format != RECORD_FORMAT {
        return Err(format!(
            "format `{}`, expected `{RECORD_FORMAT}`",
            record.format
        ));
    }
    if record.chunk != stem {
        return Err(format!(
            "records chunk `{}`, not `{stem}` (a copy of another chunk's record?)",
            record.chunk
        ));
    }
    Ok(record)
}

/// What is inconsistent inside a record itself.
fn record_consistency(r: &ChunkRecord) -> Vec<String> {
    let mut problems = Vec::new();
    let (shard, _, _) = parse_stem(&r.chunk).expect("checked by read_record");
    if r.baselines.windows(2).any(|w| w[0] >= w[1]) {
        problems.push("its baselines are not strictly ascending".into());
    }
    if let Some(b) = r.baselines.iter().find(|b| !shard.contains(**b)) {
        problems.push(format!(
            "holds baseline {b}, which is not in shard {}/{} (baseline i belongs to shard i mod N)",
            shard.index, shard.count
        ));
    }
    if r.ok + r.failed != r.baselines.len() {
        problems.push(format!(
            "counts {} ok and {} failed of {} baselines",
            r.ok,
            r.failed,
            r.baselines.len()
        ));
    }
    let mut tables = HashSet::new();
    for p in &r.parts {
        if !tables.insert(p.table.as_str()) {
            problems.push(format!("lists table `{}` twice", p.table));
        }
        if p.file != format!("{}.parquet", r.chunk) {
            problems.push(format!(
                "lists `{}/{}`, not a part of this chunk",
                p.table, p.file
            ));
        }
        if p.rows_per_baseline.len() != r.baselines.len()
            || p.rows_per_baseline.iter().map(|&n| n as u64).sum::<u64>() != p.rows
        {
            problems.push(format!(
                "its rows per baseline of `{}` do not add up to its {} rows",
                p.table, p.rows
            ));
        }
    }
    match r.parts.iter().find(|p| p.table == table::BASELINES.name) {
        None => problems.push("lists no `baselines` part".into()),
        Some(p) if p.rows_per_baseline.iter().any(|&n| n != 1) => {
            problems.push("its `baselines` part does not hold one row per baseline".into())
        }
        Some(_) => {}
    }
    problems
}

/// What is wrong with one part file against its record (empty: nothing).
fn check_part(file: &Path, part: &PartRecord, record: &ChunkRecord, depth: Depth) -> Vec<String> {
    let shown = file.display();
    let len = match fs::metadata(file) {
        Ok(m) => m.len(),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return vec![format!(
                "{shown}: missing (its record lists {} rows)",
                part.rows
            )];
        }
        Err(e) => return vec![format!("{shown}: cannot read: {e}")],
    };
    if len != part.bytes {
        return vec![format!(
            "{shown}: {len} bytes, its record says {} (truncated, extended or replaced after it was written)",
            part.bytes
        )];
    }
    match file_checksum(file) {
        Err(e) => return vec![format!("{shown}: cannot read: {e}")],
        Ok((sum, _)) if sum != part.checksum => {
            return vec![format!(
                "{shown}: checksum {sum}, its record says {} (the file changed after it was written)",
                part.checksum
            )];
        }
        Ok(_) => {}
    }
    if depth == Depth::Rows {
        match rows_per_baseline(file) {
            Err(e) => return vec![format!("{shown}: unreadable: {e}")],
            Ok(found) => {
                let expected: HashMap<usize, u32> = record
                    .baselines
                    .iter()
                    .copied()
                    .zip(part.rows_per_baseline.iter().copied())
                    .filter(|(_, n)| *n > 0)
                    .collect();
                if found != expected {
                    let mut wrong: Vec<usize> = found
                        .keys()
                        .chain(expected.keys())
                        .copied()
                        .filter(|b| found.get(b) != expected.get(b))
                        .collect();
                    wrong.sort_unstable();
                    wrong.dedup();
                    return vec![format!(
                        "{shown}: rows per baseline differ from its record for baseline(s) {}",
                        first_few(&wrong, 5)
                    )];
                }
            }
        }
    }
    Vec::new()
}

/// Rows of every baseline of a part file, read back from its `baseline` column.
pub fn rows_per_baseline(path: &Path) -> Result<HashMap<usize, u32>, String> {
    let file = File::open(path).map_err(|e| e.to_string())?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| e.to_string())?;
    let mask = ProjectionMask::columns(builder.parquet_schema(), ["baseline"]);
    let reader = builder
        .with_projection(mask)
        .build()
        .map_err(|e| e.to_string())?;
    let mut counts = HashMap::new();
    for batch in reader {
        let batch = batch.map_err(|e| e.to_string())?;
        let column = batch
            .column_by_name("baseline")
            .and_then(|c| c.as_any().downcast_ref::<Int64Array>())
            .ok_or("no int64 column `baseline`")?;
        for i in 0..column.len() {
            let b = column.value(i);
            if b < 0 {
                return Err(format!("negative baseline {b}"));
            }
            *counts.entry(b as usize).or_insert(0) += 1;
        }
    }
    Ok(counts)
}

/// The whole-run lock of one shard (released when dropped).
#[derive(Debug)]
pub struct RunLock {
    _file: File,
}

/// Why a run cannot start in a folder: another live run would write the
/// same baselines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunConflict {
    pub reason: String,
}

/// `pid … on HOST since …` from a run lock's content.
fn holder(path: &Path) -> String {
    fs::read_to_string(path)
        .ok()
        .map(|t| t.trim().to_string())
        .filter(|t| !t.is_empty())
        .unwrap_or_else(|| "a process".into())
}

/// `K/N` of a run-lock file name `.run-s{K}of{N}.lock`.
fn run_lock_shard(name: &str) -> Option<Shard> {
    let tag = name.strip_prefix(".run-s")?.strip_suffix(".lock")?;
    let (k, n) = tag.split_once("of")?;
    Some(Shard {
        index: k.parse().ok()?,
        count: n.parse().ok()?,
    })
}

fn host_name() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "an unknown host".into())
}

impl Dataset {
    /// Takes the whole-run lock of `shard`: refused (with who holds it) when
    /// another live process runs this shard, or a shard sharing baselines of
    /// `plan` with it. Checked under the folder lock, so two processes
    /// starting at once cannot both pass.
    pub fn lock_run(
        &self,
        shard: Shard,
        plan: &Plan,
    ) -> Result<Result<RunLock, RunConflict>, DatasetError> {
        self.locked(|| -> Result<Result<RunLock, RunConflict>, DatasetError> {
            let name = format!(".run-{}.lock", shard.tag());
            let path = self.root.join(&name);
            let mut file = File::options()
                .create(true)
                .truncate(false)
                .read(true)
                .write(true)
                .open(&path)
                .map_err(io_err(&path))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    return Ok(Err(RunConflict {
                        reason: format!(
                            "another run of {} is writing into this folder ({}); running it twice at once would duplicate its baselines: wait for it to finish or stop it",
                            shard_words(shard),
                            holder(&path)
                        ),
                    }));
                }
                Err(fs::TryLockError::Error(e)) => return Err(io_err(&path)(e)),
            }
            for e in fs::read_dir(&self.root).map_err(io_err(&self.root))? {
                let e = e.map_err(io_err(&self.root))?;
                let other_name = e.file_name().to_string_lossy().into_owned();
                let Some(other) = run_lock_shard(&other_name) else {
                    continue;
                };
                if other == shard || other.count == 0 {
                    continue;
                }
                let shares = plan
                    .baselines
                    .iter()
                    .any(|b| shard.contains(b.index) && other.contains(b.index));
                if !shares {
                    continue;
                }
                let probe = File::options()
                    .read(true)
                    .write(true)
                    .open(e.path())
                    .map_err(io_err(&e.path()))?;
                match probe.try_lock() {
                    Ok(()) => probe.unlock().map_err(io_err(&e.path()))?,
                    Err(fs::TryLockError::WouldBlock) => {
                        return Ok(Err(RunConflict {
                            reason: format!(
                                "a run of {} is writing into this folder ({}) and shares baselines with {}; wait for it to finish, or run disjoint shards of one N",
                                shard_words(other),
                                holder(&e.path()),
                                shard_words(shard)
                            ),
                        }));
                    }
                    Err(fs::TryLockError::Error(err)) => return Err(io_err(&e.path())(err)),
                }
            }
            let since = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs());
            file.set_len(0).map_err(io_err(&path))?;
            writeln!(
                file,
                "pid {} on {} since unix time {since}",
                std::process::id(),
                host_name()
            )
            .map_err(io_err(&path))?;
            Ok(Ok(RunLock { _file: file }))
        })?
    }
}

/// `shard 2/4` or `the unsharded sweep`.
pub fn shard_words(shard: Shard) -> String {
    if shard.count > 1 {
        format!("shard {}/{}", shard.index, shard.count)
    } else {
        "the unsharded sweep".into()
    }
}

/// Settings of the part writer.
#[derive(Debug, Clone, Copy)]
pub struct WriterSettings {
    /// Rows per Parquet row group within a part.
    pub row_group_rows: usize,
    /// zstd level.
    pub zstd_level: i32,
}

impl Default for WriterSettings {
    fn default() -> Self {
        WriterSettings {
            row_group_rows: 65_536,
            zstd_level: 3,
        }
    }
}

/// The Parquet writer properties of every part file (also of the in-memory
/// tables of [`super::memory`]).
pub fn writer_properties(
    settings: WriterSettings,
) -> Result<WriterProperties, parquet::errors::ParquetError> {
    let level = ZstdLevel::try_new(settings.zstd_level)?;
    Ok(WriterProperties::builder()
        .set_compression(Compression::ZSTD(level))
        .set_max_row_group_row_count(Some(settings.row_group_rows.max(1)))
        .set_dictionary_enabled(false)
        .set_statistics_enabled(parquet::file::properties::EnabledStatistics::Chunk)
        .build())
}

/// Writes chunks of rows as committed part files of one shard run.
pub struct PartWriter<'a> {
    dataset: &'a Dataset,
    plan: &'a Plan,
    /// Tables in commit order, `baselines` last.
    tables: Vec<&'static TableDef>,
    schemas: Vec<std::sync::Arc<arrow_schema::Schema>>,
    props: WriterProperties,
    stem: String,
    chunk: u32,
    fingerprint: String,
    /// Time spent on hashing and on the records.
    pub integrity: IntegrityTimes,
}

impl<'a> PartWriter<'a> {
    /// A writer for run `run` of `shard`; `tables` are the analysis' tables
    /// (without `baselines`); `fingerprint` the plan fingerprint every
    /// record carries.
    pub fn new(
        dataset: &'a Dataset,
        plan: &'a Plan,
        tables: &[&'static TableDef],
        shard: Shard,
        run: u32,
        settings: WriterSettings,
        fingerprint: &str,
    ) -> Result<PartWriter<'a>, DatasetError> {
        let mut all: Vec<&'static TableDef> = tables.to_vec();
        all.push(&table::BASELINES);
        for dir in all
            .iter()
            .map(|t| dataset.table_dir(t.name))
            .chain([dataset.records_dir()])
        {
            fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        }
        let props = writer_properties(settings).map_err(pq_err(dataset.root()))?;
        Ok(PartWriter {
            dataset,
            plan,
            schemas: all.iter().map(|t| table::schema(t, plan)).collect(),
            tables: all,
            props,
            stem: format!("part-{}-r{run:03}", shard.tag()),
            chunk: 0,
            fingerprint: fingerprint.to_string(),
            integrity: IntegrityTimes::default(),
        })
    }

    /// The key of baseline `index` of the plan.
    pub fn baseline_key(&self, index: usize) -> &str {
        &self.plan.baselines[index].key
    }

    /// Writes one chunk: `rows[i]` holds the rows of `self.tables[i]`
    /// (`baselines` last, non-empty, one row per baseline), of which `ok`
    /// baselines are ok and `failed` failed. Returns when the chunk is
    /// committed.
    pub fn commit(
        &mut self,
        rows: &mut [Rows],
        ok: usize,
        failed: usize,
    ) -> Result<(), DatasetError> {
        assert_eq!(rows.len(), self.tables.len());
        self.chunk += 1;
        let stem = format!("{}-{:05}", self.stem, self.chunk);
        let name = format!("{stem}.parquet");
        let last = rows.len() - 1;
        rows[last].sort_by_baseline();
        let baselines: Vec<usize> = rows[last].baselines().iter().map(|&b| b as usize).collect();
        let position: HashMap<usize, usize> =
            baselines.iter().enumerate().map(|(i, &b)| (b, i)).collect();
        let mut staged = Vec::new();
        let mut parts = Vec::new();
        for ((t, r), schema) in self.tables.iter().zip(rows.iter_mut()).zip(&self.schemas) {
            if r.is_empty() {
                continue;
            }
            r.sort_by_baseline();
            let dir = self.dataset.table_dir(t.name);
            let tmp = dir.join(format!(".{name}.tmp"));
            let batch = table::record_batch(r, self.plan, schema.clone()).map_err(|e| {
                DatasetError::Corrupt {
                    path: tmp.display().to_string(),
                    message: e.to_string(),
                }
            })?;
            let mut rows_per_baseline = vec![0u32; baselines.len()];
            for b in r.baselines() {
                let i = position
                    .get(&(*b as usize))
                    .ok_or_else(|| DatasetError::Corrupt {
                        path: tmp.display().to_string(),
                        message: format!(
                            "a row of baseline {b}, which has no `baselines` row in the chunk"
                        ),
                    })?;
                rows_per_baseline[*i] += 1;
            }
            let file = File::create(&tmp).map_err(io_err(&tmp))?;
            let hashing = Hashing {
                inner: file,
                hasher: twox_hash::XxHash64::with_seed(0),
                bytes: 0,
                hashing: Duration::ZERO,
            };
            let mut writer =
                ArrowWriter::try_new(hashing, schema.clone(), Some(self.props.clone()))
                    .map_err(pq_err(&tmp))?;
            writer.write(&batch).map_err(pq_err(&tmp))?;
            let hashing = writer.into_inner().map_err(pq_err(&tmp))?;
            hashing.inner.sync_all().map_err(io_err(&tmp))?;
            self.integrity.hashing_s += hashing.hashing.as_secs_f64();
            parts.push(PartRecord {
                table: t.name.to_string(),
                file: name.clone(),
                rows: r.len() as u64,
                bytes: hashing.bytes,
                checksum: checksum_hex(hashing.hasher.finish()),
                rows_per_baseline,
            });
            staged.push((tmp, dir.join(&name)));
        }
        let t0 = Instant::now();
        let record = ChunkRecord {
            format: RECORD_FORMAT.into(),
            chunk: stem.clone(),
            plan_fingerprint: self.fingerprint.clone(),
            baselines,
            ok,
            failed,
            parts,
        };
        let records = self.dataset.records_dir();
        let record_tmp = records.join(format!(".{stem}.json.tmp"));
        let record_path = records.join(format!("{stem}.json"));
        let text = serde_json::to_string(&record).map_err(|e| DatasetError::Corrupt {
            path: record_tmp.display().to_string(),
            message: e.to_string(),
        })?;
        let mut file = File::create(&record_tmp).map_err(io_err(&record_tmp))?;
        file.write_all(text.as_bytes())
            .map_err(io_err(&record_tmp))?;
        file.sync_all().map_err(io_err(&record_tmp))?;
        let renamed = self.dataset.locked(|| {
            fs::rename(&record_tmp, &record_path).map_err(io_err(&record_path))?;
            for (tmp, path) in &staged {
                fs::rename(tmp, path).map_err(io_err(path))?;
            }
            Ok(())
        })?;
        self.integrity.records_s += t0.elapsed().as_secs_f64();
        renamed
    }
}

/// Folders of `root` that no table of rotorsweep has but that hold Parquet
/// files: readers that take every folder of a dataset as a table would read
/// them as one.
fn foreign_tables(root: &Path) -> Result<Vec<String>, DatasetError> {
    let mut problems = Vec::new();
    for e in fs::read_dir(root).map_err(io_err(root))? {
        let e = e.map_err(io_err(root))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.')
            || name == RECORDS
            || table::REGISTRY.iter().any(|t| t.name == name)
            || !e.path().is_dir()
        {
            continue;
        }
        let parquet = fs::read_dir(e.path())
            .map_err(io_err(&e.path()))?
            .filter_map(Result::ok)
            .filter(|f| f.file_name().to_string_lossy().ends_with(".parquet"))
            .count();
        if parquet > 0 {
            problems.push(format!(
                "{}: {parquet} Parquet file(s) in a folder that is no table of rotorsweep (a copy? readers that take every folder as a table read it as one)",
                e.path().display()
            ));
        }
    }
    problems.sort();
    Ok(problems)
}

/// What `rotorsweep verify` found in a dataset.
#[derive(Debug, Clone, Default)]
pub struct Verification {
    /// One line per problem, naming the file.
    pub problems: Vec<String>,
    pub baselines_planned: Option<usize>,
    pub baselines_complete: usize,
    /// Table name → (parts, rows) of the intact chunks.
    pub tables: BTreeMap<String, (usize, u64)>,
}

impl Verification {
    pub fn parts(&self) -> usize {
        self.tables.values().map(|(p, _)| p).sum()
    }
    pub fn rows(&self) -> u64 {
        self.tables.values().map(|(_, r)| r).sum()
    }
}

/// Checks a dataset folder without changing it: the manifest, every record,
/// every part it lists (present, size, checksum, rows per baseline read
/// back), parts no record lists, baselines recorded twice or not at all,
/// and the manifest's counts against the records. Errors only when `root`
/// is not a dataset folder at all.
pub fn verify(root: &Path) -> Result<Verification, DatasetError> {
    let not_dataset = |why: &str| DatasetError::Io {
        path: root.display().to_string(),
        source: io::Error::new(io::ErrorKind::NotFound, why.to_string()),
    };
    if !root.is_dir() {
        return Err(not_dataset("not a folder"));
    }
    let manifest_path = root.join("manifest.json");
    if !manifest_path.exists() && !root.join(RECORDS).is_dir() {
        return Err(not_dataset(
            "not a rotorsweep dataset (no manifest.json and no _records/)",
        ));
    }
    // read-only: no lock is taken (verify a dataset no run is writing)
    let lock = File::open(root).map_err(io_err(root))?;
    let dataset = Dataset {
        root: root.to_path_buf(),
        lock,
    };
    let mut v = Verification::default();
    let shown = manifest_path.display();
    let manifest = match dataset.read_manifest() {
        Ok(Some(m)) => Some(m),
        Ok(None) => {
            v.problems.push(format!("{shown}: missing"));
            None
        }
        Err(reason) => {
            v.problems.push(format!("{shown}: {reason}"));
            None
        }
    };
    let fingerprint = manifest
        .as_ref()
        .and_then(|m| m.get("plan_fingerprint"))
        .and_then(|f| f.as_str())
        .map(str::to_string);
    if let Some(m) = &manifest {
        match m.get("format").and_then(|f| f.as_str()) {
            Some(MANIFEST_FORMAT) => {}
            Some(other) => v.problems.push(format!(
                "{shown}: format `{other}`, not `{MANIFEST_FORMAT}` (written by another version of rotorsweep, without records of its parts: run the spec again to verify it)"
            )),
            None => v.problems.push(format!("{shown}: no `format`")),
        }
        if fingerprint.is_none() {
            v.problems.push(format!("{shown}: no `plan_fingerprint`"));
        }
        v.baselines_planned = m
            .pointer("/counts/baselines_planned")
            .and_then(|c| c.as_u64())
            .map(|c| c as usize);
        if v.baselines_planned.is_none() {
            v.problems
                .push(format!("{shown}: no `counts.baselines_planned`"));
        }
    }
    let survey = dataset.survey(Depth::Rows)?;
    if survey.overwrite_unfinished {
        v.problems.push(format!(
            "{}: an --overwrite of this folder did not finish (the previous results are partly removed): run the spec again",
            root.join(OVERWRITE_MARKER).display()
        ));
    }
    for (path, reason) in &survey.bad_records {
        v.problems.push(format!("{}: {reason}", path.display()));
    }
    let mut complete = HashSet::new();
    // what the records say was written (damaged chunks included), to compare
    // with the manifest, which was written from them
    let (mut recorded, mut ok, mut failed) = (0, 0, 0);
    let mut recorded_tables: BTreeMap<String, (usize, u64)> = BTreeMap::new();
    for c in &survey.chunks {
        let r = &c.record;
        if let Some(f) = &fingerprint
            && &r.plan_fingerprint != f
        {
            v.problems.push(format!(
                "{}: written by a different sweep (plan fingerprint {}, the manifest's {f})",
                c.path.display(),
                r.plan_fingerprint
            ));
            continue;
        }
        if let Some(n) = v.baselines_planned
            && let Some(b) = r.baselines.iter().find(|b| **b >= n)
        {
            v.problems.push(format!(
                "{}: holds baseline {b}, beyond the plan's {n}",
                c.path.display()
            ));
        }
        for p in &c.problems {
            v.problems.push(if p.starts_with(&*root.to_string_lossy()) {
                p.clone()
            } else {
                format!("{}: {p}", c.path.display())
            });
        }
        recorded += r.baselines.len();
        ok += r.ok;
        failed += r.failed;
        for p in &r.parts {
            let e = recorded_tables.entry(p.table.clone()).or_default();
            e.0 += 1;
            e.1 += p.rows;
        }
        if c.problems.is_empty() {
            complete.extend(r.baselines.iter().copied());
            for p in &r.parts {
                let e = v.tables.entry(p.table.clone()).or_default();
                e.0 += 1;
                e.1 += p.rows;
            }
        }
    }
    for path in &survey.strays {
        v.problems.push(format!(
            "{}: no record lists it (not written by this dataset's runs: a copy, or a part of another dataset)",
            path.display()
        ));
    }
    v.problems.extend(foreign_tables(root)?);
    for (b, records) in &survey.duplicates {
        let names: Vec<String> = records.iter().map(|p| p.display().to_string()).collect();
        v.problems.push(format!(
            "baseline {b} is recorded by {} chunks: {}",
            records.len(),
            names.join(", ")
        ));
    }
    v.baselines_complete = complete.len();
    if let Some(n) = v.baselines_planned {
        let missing: Vec<usize> = (0..n).filter(|b| !complete.contains(b)).collect();
        if !missing.is_empty() {
            v.problems.push(format!(
                "{}: {} of the {n} baselines are not complete: {} (a run was stopped or a part is damaged: `rotorsweep run SPEC --resume` finishes it)",
                root.display(),
                missing.len(),
                first_few(&missing, 8)
            ));
        }
    }
    if let Some(m) = &manifest {
        let count = |k: &str| m.pointer(&format!("/counts/{k}")).and_then(|c| c.as_u64());
        for (key, have) in [
            ("baselines_complete", recorded),
            ("baselines_ok", ok),
            ("baselines_failed", failed),
        ] {
            if count(key) != Some(have as u64) {
                v.problems.push(format!(
                    "{shown}: counts.{key} = {}, the records hold {have} (run `rotorsweep run SPEC --resume` to write the manifest again)",
                    count(key).map_or("none".into(), |c| c.to_string())
                ));
            }
        }
        if let Some(tables) = m.get("tables").and_then(|t| t.as_object()) {
            for (name, doc) in tables {
                let (parts, rows) = recorded_tables.get(name).copied().unwrap_or((0, 0));
                let said = (
                    doc.get("parts").and_then(|p| p.as_u64()),
                    doc.get("rows").and_then(|r| r.as_u64()),
                );
                if said != (Some(parts as u64), Some(rows)) {
                    v.problems.push(format!(
                        "{shown}: table `{name}` has {} rows in {} parts, the records {rows} in {parts}",
                        said.1.map_or("no".into(), |r| r.to_string()),
                        said.0.map_or("no".into(), |p| p.to_string()),
                    ));
                }
            }
        }
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_parse_and_reject_what_the_writer_never_writes() {
        let (s, run, chunk) = parse_stem("part-s2of16-r003-00042").unwrap();
        assert_eq!(
            (s, run, chunk),
            (
                Shard {
                    index: 2,
                    count: 16
                },
                3,
                42
            )
        );
        for bad in [
            "part-s2of2-r001-00001",
            "part-s0of0-r001-00001",
            "part-s0of1-r1-00001",
            "part-s0of1-r001-1",
            "part-s0of1-r001",
            "copy-s0of1-r001-00001",
        ] {
            assert!(parse_stem(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn the_streamed_checksum_is_the_file_checksum() {
        // the writer hashes what passes through it; the check re-reads the file:
        // two computations that must agree, for several block boundaries
        let dir = std::env::temp_dir().join(format!("rotorsweep-checksum-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f");
        let data: Vec<u8> = (0..3_000_000u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect();
        let mut w = Hashing {
            inner: File::create(&path).unwrap(),
            hasher: twox_hash::XxHash64::with_seed(0),
            bytes: 0,
            hashing: Duration::ZERO,
        };
        for piece in data.chunks(777_777) {
            w.write_all(piece).unwrap();
        }
        let streamed = (checksum_hex(w.hasher.finish()), w.bytes);
        drop(w.inner);
        assert_eq!(file_checksum(&path).unwrap(), streamed);
        assert_eq!(
            streamed.0,
            checksum_hex(twox_hash::XxHash64::oneshot(0, &data))
        );
        // xxHash64 of the empty input with seed 0 (the reference value of the algorithm)
        assert_eq!(
            checksum_hex(twox_hash::XxHash64::oneshot(0, b"")),
            "ef46db3751d8e999"
        );
        let _ = fs::remove_dir_all(&dir);
    }
}
