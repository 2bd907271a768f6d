//! The output folder as one Parquet dataset that survives kills and is shared
//! by concurrent shards.
//!
//! Layout of `OUT/NAME/`:
//! - `TABLE/part-s{K}of{N}-r{RUN}-{CHUNK}.parquet`: one file per table per
//!   chunk of baselines, written as a hidden `.part-….parquet.tmp` (ignored
//!   by polars globs and pyarrow datasets) and renamed when complete;
//! - `manifest.json`: spec, version, plan fingerprint, station blocks, counts;
//! - `.lock`: an advisory file lock held while parts are renamed and while
//!   the folder is inspected, so inspection never sees a chunk half-renamed;
//! - `.run-s{K}of{N}.lock`: held by the process running shard K/N for its
//!   whole run (pid, host and start time inside, for messages). A second run
//!   of the same shard, or of any shard sharing baselines with a running one
//!   (an unsharded run beside shards, `0/2` beside `0/4`), is refused, so no
//!   baseline is written twice; disjoint shards run side by side. The lock
//!   is the kernel's (`flock`): it ends with its process, so a killed run
//!   leaves no stale lock.
//!
//! Commit protocol of a chunk: every table's part is written and synced,
//! then, under the lock, renamed into place — `baselines` last. The
//! `baselines` part is the completion record: a baseline is complete iff it
//! has a row in a final `baselines` part. A final part of another table
//! whose `baselines` part is missing (a kill between two renames) is an
//! orphan and is removed by the next run before it reads the folder.
use super::plan::{Plan, Shard};
use super::table::{self, Rows, TableDef};
use arrow_array::{Array, StringArray};
use parquet::arrow::ArrowWriter;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use std::collections::HashMap;
use std::fs::{self, File};
use std::io;
use std::path::{Path, PathBuf};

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

/// The dataset folder `OUT/NAME`.
#[derive(Debug)]
pub struct Dataset {
    root: PathBuf,
    lock: File,
}

/// Rows of one final part file: (table, file name, rows).
#[derive(Debug, Clone)]
pub struct PartInfo {
    pub table: String,
    pub file: String,
    pub rows: u64,
}

/// What is already complete in the folder.
#[derive(Debug, Default, Clone)]
pub struct Completed {
    /// baseline_key → status.
    pub status: HashMap<String, String>,
}

impl Completed {
    pub fn ok(&self) -> usize {
        self.status.values().filter(|s| *s == "ok").count()
    }
    pub fn failed(&self) -> usize {
        self.status.len() - self.ok()
    }
}

impl Dataset {
    /// Opens (creating it if needed) the folder `root`.
    pub fn open(root: &Path) -> Result<Dataset, DatasetError> {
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

    /// Final part files of `table`, sorted by name.
    pub fn parts(&self, table: &str) -> Result<Vec<String>, DatasetError> {
        let dir = self.table_dir(table);
        let mut names = Vec::new();
        match fs::read_dir(&dir) {
            Ok(entries) => {
                for e in entries {
                    let e = e.map_err(io_err(&dir))?;
                    let name = e.file_name().to_string_lossy().into_owned();
                    if name.starts_with("part-") && name.ends_with(".parquet") {
                        names.push(name);
                    }
                }
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(io_err(&dir)(e)),
        }
        names.sort();
        Ok(names)
    }

    /// Removes orphan parts of every shard (hold the lock) and the
    /// temporary files of shard `tag` (no live process of this shard writes
    /// them: running the same shard twice at once is not supported).
    /// Returns the number of files removed.
    pub fn clean(&self, tables: &[&TableDef], tag: &str) -> Result<usize, DatasetError> {
        let complete: std::collections::HashSet<String> =
            self.parts(table::BASELINES.name)?.into_iter().collect();
        let mut removed = 0;
        let tmp_prefix = format!(".part-{tag}-");
        for t in tables.iter().chain([&&table::BASELINES]) {
            let dir = self.table_dir(t.name);
            let Ok(entries) = fs::read_dir(&dir) else {
                continue;
            };
            for e in entries {
                let e = e.map_err(io_err(&dir))?;
                let name = e.file_name().to_string_lossy().into_owned();
                let orphan = t.name != table::BASELINES.name
                    && name.starts_with("part-")
                    && name.ends_with(".parquet")
                    && !complete.contains(&name);
                let stale_tmp = name.starts_with(&tmp_prefix) && name.ends_with(".tmp");
                if orphan || stale_tmp {
                    fs::remove_file(e.path()).map_err(io_err(&e.path()))?;
                    removed += 1;
                }
            }
        }
        Ok(removed)
    }

    /// The baselines complete in the folder (hold the lock).
    pub fn completed(&self) -> Result<Completed, DatasetError> {
        let mut done = Completed::default();
        let dir = self.table_dir(table::BASELINES.name);
        for name in self.parts(table::BASELINES.name)? {
            let path = dir.join(&name);
            let file = File::open(&path).map_err(io_err(&path))?;
            let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(pq_err(&path))?;
            let mask =
                ProjectionMask::columns(builder.parquet_schema(), ["baseline_key", "status"]);
            let reader = builder
                .with_projection(mask)
                .build()
                .map_err(pq_err(&path))?;
            for batch in reader {
                let batch = batch.map_err(|e| DatasetError::Corrupt {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
                let column = |n: &str| {
                    batch
                        .column_by_name(n)
                        .and_then(|c| c.as_any().downcast_ref::<StringArray>())
                        .cloned()
                        .ok_or_else(|| DatasetError::Corrupt {
                            path: path.display().to_string(),
                            message: format!("no string column `{n}`"),
                        })
                };
                let (keys, status) = (column("baseline_key")?, column("status")?);
                for i in 0..keys.len() {
                    done.status
                        .insert(keys.value(i).to_string(), status.value(i).to_string());
                }
            }
        }
        Ok(done)
    }

    /// The row count of every final part of `tables` (from the footers).
    pub fn part_rows(&self, tables: &[&TableDef]) -> Result<Vec<PartInfo>, DatasetError> {
        let mut out = Vec::new();
        for t in tables {
            let dir = self.table_dir(t.name);
            for name in self.parts(t.name)? {
                let path = dir.join(&name);
                let file = File::open(&path).map_err(io_err(&path))?;
                let builder =
                    ParquetRecordBatchReaderBuilder::try_new(file).map_err(pq_err(&path))?;
                let rows = builder.metadata().file_metadata().num_rows().max(0) as u64;
                out.push(PartInfo {
                    table: t.name.to_string(),
                    file: name,
                    rows,
                });
            }
        }
        Ok(out)
    }

    /// The next free run number of shard `tag`.
    pub fn next_run(&self, tag: &str) -> Result<u32, DatasetError> {
        let prefix = format!("part-{tag}-r");
        let mut next = 1;
        for name in self.parts(table::BASELINES.name)? {
            if let Some(rest) = name.strip_prefix(&prefix)
                && let Some(run) = rest.split('-').next().and_then(|r| r.parse::<u32>().ok())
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

    /// Removes every table folder and the manifest (for `--overwrite`).
    pub fn remove_all(&self, tables: &[&TableDef]) -> Result<(), DatasetError> {
        for t in tables.iter().chain([&&table::BASELINES]) {
            let dir = self.table_dir(t.name);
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
            use std::io::Write;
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
fn shard_words(shard: Shard) -> String {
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
}

impl<'a> PartWriter<'a> {
    /// A writer for run `run` of `shard`; `tables` are the analysis' tables
    /// (without `baselines`).
    pub fn new(
        dataset: &'a Dataset,
        plan: &'a Plan,
        tables: &[&'static TableDef],
        shard: Shard,
        run: u32,
        settings: WriterSettings,
    ) -> Result<PartWriter<'a>, DatasetError> {
        let mut all: Vec<&'static TableDef> = tables.to_vec();
        all.push(&table::BASELINES);
        for t in &all {
            let dir = dataset.table_dir(t.name);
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
        })
    }

    /// The key of baseline `index` of the plan.
    pub fn baseline_key(&self, index: usize) -> &str {
        &self.plan.baselines[index].key
    }

    /// Writes one chunk: `rows[i]` holds the rows of `self.tables[i]`
    /// (`baselines` last, non-empty). Returns when the chunk is committed.
    pub fn commit(&mut self, rows: &mut [Rows]) -> Result<(), DatasetError> {
        assert_eq!(rows.len(), self.tables.len());
        self.chunk += 1;
        let name = format!("{}-{:05}.parquet", self.stem, self.chunk);
        let mut staged = Vec::new();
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
            let file = File::create(&tmp).map_err(io_err(&tmp))?;
            let mut writer = ArrowWriter::try_new(file, schema.clone(), Some(self.props.clone()))
                .map_err(pq_err(&tmp))?;
            writer.write(&batch).map_err(pq_err(&tmp))?;
            let file = writer.into_inner().map_err(pq_err(&tmp))?;
            file.sync_all().map_err(io_err(&tmp))?;
            staged.push((tmp, dir.join(&name)));
        }
        self.dataset.locked(|| {
            for (tmp, path) in &staged {
                fs::rename(tmp, path).map_err(io_err(path))?;
            }
            Ok(())
        })?
    }
}
