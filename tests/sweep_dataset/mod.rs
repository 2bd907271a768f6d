//! Shared helpers of the sweep tests: temporary folders, running the real
//! binary, and reading a table folder back with the parquet crate.
#![allow(dead_code)]
use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rotorsweep")
}

/// A fresh temporary folder for one test, removed when the test passes
/// (kept for inspection when it fails).
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Unique per call: tests of one binary run in parallel threads of one
/// process, and two calls with one name must not share (and remove) a folder.
pub fn temp_dir(name: &str) -> TempDir {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("rotorsweep-{name}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    TempDir(d)
}

/// `rotorsweep ARGS` in `dir`.
pub fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Refused as bad input: exit code 2, one line, no panic, containing every
/// piece of `expect`.
pub fn assert_bad(o: &Output, expect: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for piece in expect {
        assert!(err.contains(piece), "`{piece}` missing from: {err}");
    }
}

/// The shipped BO-105 configuration's text.
pub fn bo105() -> String {
    rotorsweep::config::shipped_text("bo105")
        .unwrap()
        .to_string()
}

/// A table read back: column names and rows of cells rendered exactly
/// (floats by their bits), for comparisons between runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn column(&self, name: &str) -> usize {
        self.columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns))
    }

    /// Rows sorted, without the columns for which `drop` is true (timings).
    pub fn sorted_without(&self, drop: impl Fn(&str) -> bool) -> Vec<Vec<String>> {
        let keep: Vec<usize> = (0..self.columns.len())
            .filter(|&i| !drop(&self.columns[i]))
            .collect();
        let mut rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| keep.iter().map(|&i| r[i].clone()).collect())
            .collect();
        rows.sort();
        rows
    }

    /// Rows sorted, timing columns (`t_*_s`, different in every run) removed.
    pub fn content(&self) -> Vec<Vec<String>> {
        self.sorted_without(|c| c.starts_with("t_") && c.ends_with("_s"))
    }
}

/// Final part files of one table folder.
pub fn parts(table_dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = match std::fs::read_dir(table_dir) {
        Ok(r) => r
            .map(|e| e.unwrap().path())
            .filter(|p| {
                let n = p.file_name().unwrap().to_string_lossy();
                n.starts_with("part-") && n.ends_with(".parquet")
            })
            .collect(),
        Err(_) => vec![],
    };
    v.sort();
    v
}

/// Reads one Parquet file.
pub fn read_file(path: &Path) -> Table {
    let file = std::fs::File::open(path).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .build()
        .unwrap();
    let mut table = Table {
        columns: vec![],
        rows: vec![],
    };
    for batch in reader {
        let batch = batch.unwrap();
        table.columns = batch
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        for i in 0..batch.num_rows() {
            let row = batch
                .columns()
                .iter()
                .map(|c| {
                    if c.is_null(i) {
                        "null".to_string()
                    } else if let Some(a) = c.as_any().downcast_ref::<Float64Array>() {
                        format!("{:016x}", a.value(i).to_bits())
                    } else if let Some(a) = c.as_any().downcast_ref::<Int64Array>() {
                        a.value(i).to_string()
                    } else if let Some(a) = c.as_any().downcast_ref::<StringArray>() {
                        a.value(i).to_string()
                    } else if let Some(a) = c.as_any().downcast_ref::<BooleanArray>() {
                        a.value(i).to_string()
                    } else {
                        panic!("unexpected column type {:?}", c.data_type())
                    }
                })
                .collect();
            table.rows.push(row);
        }
    }
    table
}

/// Reads every final part of `root/table`.
pub fn read_table(root: &Path, table: &str) -> Table {
    let mut all = Table {
        columns: vec![],
        rows: vec![],
    };
    for p in parts(&root.join(table)) {
        let t = read_file(&p);
        if all.columns.is_empty() {
            all.columns = t.columns.clone();
        }
        assert_eq!(all.columns, t.columns, "{}", p.display());
        all.rows.extend(t.rows);
    }
    all
}

/// A spec of `configurations × speeds × gj × ei_flap` baselines, run through
/// the blade modes only (`through = "modes"`): these tests are about the
/// engine, and the modal analysis keeps 200-baseline runs to seconds.
pub fn spec_text(name: &str, speeds: usize, gj: usize, eif: usize) -> String {
    let list = |n: usize, step: f64| {
        (0..n)
            .map(|i| format!("{}", 0.5 + step * i as f64))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let speeds: Vec<String> = (0..speeds).map(|i| (20 * i).to_string()).collect();
    format!(
        "name = \"{name}\"\nconfigurations = [\"bo105\", \"uh60\"]\nspeeds_kt = [{}]\n\
         [design]\ngj_scale = [{}]\nei_flap_scale = [{}]\n[[design.station]]\nelements = [2, 3]\n\
         gj_scale = [0.9, 1.1]\n[analysis]\nmodes = 4\nthrough = \"modes\"\n",
        speeds.join(", "),
        list(gj, 0.125),
        list(eif, 0.25)
    )
}
