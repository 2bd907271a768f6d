//! `rotorsweep._native`: the rotorsweep library for Python. A call takes a sweep spec
//! as a Python dict (the keys of a TOML spec, docs/interface.md "Sweep spec"), writes
//! it as TOML, validates it with the library's own reader ([`Spec::parse`], so every
//! check and error message is the CLI's) and runs it with the sweep's in-memory entry
//! point ([`sweep::analyse_in_memory`]): the tables come back as Arrow IPC streams
//! (the record batches as they are, uncompressed), which the Python side reads with
//! polars. A Parquet file per table cost about 1 ms to write and read again, more
//! than the analysis itself for a call that stops at the hq step. The GIL is released while the analysis runs; `analyze_specs` runs
//! several specs on the rayon pool in parallel.
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rayon::prelude::*;
use rotorsweep::sweep::{self, Spec, StandardAnalysis};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, LazyLock, Mutex};

pyo3::create_exception!(
    _native,
    RotorsweepError,
    PyValueError,
    "A rotorsweep input or analysis error; the message is the library's (file, key, reason)."
);

/// One analysis (and its cache of nominal designs: pole references and trim warm
/// starts) for the life of the interpreter. Results do not depend on the cache. It
/// keeps the pipeline runs of the last [`RECENT_RUNS`] baselines: an optimizer asks
/// for a design's values, then for its gradient, and the second call reuses the
/// first one's trim, linearization and ADS-33 metrics
/// ([`StandardAnalysis::keeping_recent_runs`]).
static ANALYSIS: LazyLock<StandardAnalysis> =
    LazyLock::new(|| StandardAnalysis::keeping_recent_runs(RECENT_RUNS));

/// Baselines whose runs the binding keeps: the speeds of a few designs.
const RECENT_RUNS: usize = 8;

/// The worker pools of `analyze_specs` by thread count, kept for the life of the
/// interpreter. A pool's threads keep the total sensitivities' scratch (each
/// thread's replay buffers, `sensitivity::adjoint`) from one call to the next; a
/// fresh pool per call had every page of it faulted in again. The BO-105's
/// gradient of 15 station variables at 80 kt (`t_sensitivities_s`, calls after
/// the first): 128-163 ms a call on a fresh pool of two threads, 73-89 ms on a
/// kept one; one thread 133-165 against 104-124 ms.
static POOLS: LazyLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> =
    LazyLock::new(Default::default);

/// The kept pool of `threads` workers (made on first use).
fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, String> {
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&threads) {
        return Ok(Arc::clone(p));
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
    let p = Arc::new(p);
    pools.insert(threads, Arc::clone(&p));
    Ok(p)
}

/// The label of the generated spec text in error messages.
const SPEC_FILE: &str = "<rotorsweep.analyze spec>";

/// A Python value (dict, list, tuple, str, bool, int, float) as a TOML value;
/// `path` names it in errors.
fn to_toml(value: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract().map_err(|_| {
            RotorsweepError::new_err(format!("{path}: integer out of range"))
        })?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{path}: keys must be strings, got {}",
                    k.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            if v.is_none() {
                continue;
            }
            t.insert(key, to_toml(&v, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = value.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, v)| to_toml(v, &format!("{path}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // numpy scalars and other numbers
    if let Ok(x) = value.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "{path}: cannot be written in a spec: {}",
        value
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default()
    )))
}

/// The spec text of a Python dict.
fn spec_text(spec: &Bound<'_, PyAny>) -> PyResult<String> {
    match to_toml(spec, "")? {
        toml::Value::Table(t) => toml::to_string(&t).map_err(|e| {
            RotorsweepError::new_err(format!("{SPEC_FILE}: cannot be written as TOML: {e}"))
        }),
        _ => Err(PyTypeError::new_err("the spec must be a dict")),
    }
}

/// Validates spec text; relative configuration paths are looked up from `base_dir`
/// (default: the working directory).
fn parse(text: &str, base_dir: Option<&PathBuf>) -> PyResult<Spec> {
    let cwd = std::env::current_dir().ok();
    let base = base_dir.or(cwd.as_ref()).map(|p| p.as_path());
    Spec::parse(SPEC_FILE, text, base).map_err(|e| RotorsweepError::new_err(e.to_string()))
}

type Tables = Vec<(&'static str, Vec<u8>)>;

fn run(spec: &Spec) -> Result<Tables, String> {
    let tables = sweep::analyse_in_memory(spec, &*ANALYSIS).map_err(|e| e.to_string())?;
    tables
        .iter()
        .map(|(name, batch)| ipc_stream(batch).map(|b| (*name, b)))
        .collect()
}

/// `batch` as the bytes of an Arrow IPC stream (schema, one batch, end).
fn ipc_stream(batch: &arrow_array::RecordBatch) -> Result<Vec<u8>, String> {
    let mut writer = arrow_ipc::writer::StreamWriter::try_new(Vec::new(), &batch.schema())
        .map_err(|e| e.to_string())?;
    writer.write(batch).map_err(|e| e.to_string())?;
    writer.into_inner().map_err(|e| e.to_string())
}

fn to_python<'py>(py: Python<'py>, tables: Tables) -> PyResult<Bound<'py, PyList>> {
    let items: Vec<Bound<'py, PyTuple>> = tables
        .into_iter()
        .map(|(name, bytes)| {
            PyTuple::new(
                py,
                [
                    PyString::new(py, name).into_any(),
                    PyBytes::new(py, &bytes).into_any(),
                ],
            )
        })
        .collect::<PyResult<_>>()?;
    PyList::new(py, items)
}

/// The TOML text of a spec dict (what `analyze_spec` validates and runs).
#[pyfunction]
fn spec_toml(spec: &Bound<'_, PyAny>) -> PyResult<String> {
    spec_text(spec)
}

/// Runs every baseline of a spec dict; returns `[(table, arrow_ipc_stream), …]`, the
/// analysis' tables then `baselines`.
#[pyfunction]
#[pyo3(signature = (spec, base_dir=None))]
fn analyze_spec<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    base_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let spec = parse(&spec_text(spec)?, base_dir.as_ref())?;
    let tables = py.detach(|| run(&spec)).map_err(RotorsweepError::new_err)?;
    to_python(py, tables)
}

/// Runs several spec dicts in parallel on the rayon pool (`threads` workers, 0 = all
/// cores); every spec is validated before any runs. Returns one list per spec.
#[pyfunction]
#[pyo3(signature = (specs, base_dir=None, threads=0))]
fn analyze_specs<'py>(
    py: Python<'py>,
    specs: Vec<Bound<'py, PyAny>>,
    base_dir: Option<PathBuf>,
    threads: usize,
) -> PyResult<Vec<Bound<'py, PyList>>> {
    let specs: Vec<Spec> = specs
        .iter()
        .map(|s| parse(&spec_text(s)?, base_dir.as_ref()))
        .collect::<PyResult<_>>()?;
    let results: Result<Vec<Tables>, String> = py.detach(|| {
        let all = || specs.par_iter().map(run).collect();
        if threads == 0 {
            all()
        } else {
            pool(threads)?.install(all)
        }
    });
    let results = results.map_err(RotorsweepError::new_err)?;
    results.into_iter().map(|t| to_python(py, t)).collect()
}

/// The linear model of every baseline of a spec dict: `[(a, b, states, controls)]`
/// with `a`, `b` row-major lists of floats.
#[pyfunction]
#[pyo3(signature = (spec, base_dir=None))]
#[allow(clippy::type_complexity)]
fn linear_model_spec(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    base_dir: Option<PathBuf>,
) -> PyResult<Vec<(Vec<f64>, Vec<f64>, Vec<String>, Vec<String>)>> {
    let spec = parse(&spec_text(spec)?, base_dir.as_ref())?;
    let models = py
        .detach(|| sweep::linear_model_in_memory(&spec, &ANALYSIS))
        .map_err(|e| RotorsweepError::new_err(e.to_string()))?;
    Ok(models
        .into_iter()
        .map(|m| (m.a, m.b, m.states, m.controls))
        .collect())
}

/// The names of the configurations shipped with rotorsweep.
#[pyfunction]
fn shipped_configurations() -> Vec<String> {
    rotorsweep::config::shipped_names()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// The number of blade elements of a configuration (shipped name or file path,
/// relative to the working directory), validated as `rotorsweep run` reads it:
/// the elements 1…N of `design.station` and `[sensitivities] elements`.
#[pyfunction]
fn blade_elements(py: Python<'_>, config: &str) -> PyResult<usize> {
    let c = py
        .detach(|| rotorsweep::config::load(config, &[]))
        .map_err(|e| RotorsweepError::new_err(e.to_string()))?;
    Ok(rotorsweep::config::element_count(&c))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RotorsweepError", m.py().get_type::<RotorsweepError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(spec_toml, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_spec, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_specs, m)?)?;
    m.add_function(wrap_pyfunction!(linear_model_spec, m)?)?;
    m.add_function(wrap_pyfunction!(shipped_configurations, m)?)?;
    m.add_function(wrap_pyfunction!(blade_elements, m)?)?;
    Ok(())
}
