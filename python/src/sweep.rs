//! Sweeps for Python: `rise-cosim sweep`'s set-up (the spec, its scenario as the baseline,
//! the paper's five figures as default metrics) over [`cosim::sweep::Plan`], with the rows
//! handed back as typed columns instead of a file.
//!
//! A sweep on a Dask cluster calls [`sweep_run`] once per chunk of run ids, in the
//! worker's process: only the spec's text, its file name and the ids travel, and the
//! worker loads the system itself (its own bundled ClosedLoop.ssp when the spec names the
//! client's). Each run's row is the one `Plan::execute` writes for the command line's
//! table, parsed back here, so the frame has the table's cells and nothing else.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use model_description::VariableKind;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use cosim::master::Options;
use cosim::sweep::{Baseline, Metric, Plan, Shard, Spec, Workers, table};
use cosim::system::System;

use crate::{SIGNAL_PERIOD, engine_error, with_exit_code};

pyo3::create_exception!(
    rise_fmu,
    SpecError,
    crate::LoadError,
    "A sweep spec that cannot be used: a TOML error, an unknown key, variable, \
     distribution or metric (with suggestions), a value of the wrong type, an unknown \
     scenario. The message names the spec's file and line, as `rise-cosim sweep` does; for \
     a spec given as a dict, the file is `<dict>` in the current folder and the line is one \
     of the TOML text in the exception's `spec_toml` attribute."
);

/// The kind of a table column, which fixes its dtype in the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Int,
    Float,
    Bool,
    Str,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Int => "int",
            Kind::Float => "float",
            Kind::Bool => "bool",
            Kind::Str => "str",
        }
    }
}

fn spec_error(py: Python<'_>, e: &cosim::Error) -> PyErr {
    match e {
        cosim::Error::Sweep { .. } => with_exit_code(py, SpecError::new_err(e.to_string()), 3),
        e => engine_error(py, e),
    }
}

/// What `rise-cosim sweep` builds before its first run: the spec (with the system
/// replaced, for a worker that has its own copy of the bundled one), the loaded system, the
/// scenario's baseline and the metrics.
struct Setup {
    spec: Spec,
    system: System,
    baseline: Baseline,
    metrics: Vec<Metric>,
}

fn setup(text: &str, file: &Path, system_override: Option<&Path>) -> Result<Setup, SetupError> {
    // The same spec file as the CLI's `sweep`: its `[tune]` table (rise-cosim tune's) is
    // accepted and ignored here too.
    let mut spec = Spec::parse_with_extensions(text, file, &[rise_cosim::tune_opt::SPEC_SECTION])
        .map_err(SetupError::Engine)?;
    if let Some(path) = system_override {
        spec.system = path.to_path_buf();
    }
    // As the CLI's sweep: the scenario is looked up before the system is loaded.
    let loaded = rise_cosim::sweep_setup::load(&spec, file).map_err(|e| match e {
        rise_cosim::sweep_setup::SetupError::Scenario(message) => SetupError::Spec(message),
        rise_cosim::sweep_setup::SetupError::Engine(e) => SetupError::Engine(e),
    })?;
    let metrics = loaded.metrics(&spec);
    let rise_cosim::sweep_setup::SweepSystem {
        system, baseline, ..
    } = loaded;
    Ok(Setup {
        spec,
        system,
        baseline,
        metrics,
    })
}

enum SetupError {
    Engine(cosim::Error),
    Spec(String),
}

impl SetupError {
    fn into_py(self, py: Python<'_>) -> PyErr {
        match self {
            SetupError::Engine(e) => spec_error(py, &e),
            SetupError::Spec(m) => with_exit_code(py, SpecError::new_err(m), 3),
        }
    }
}

/// The columns of the table with their kinds: the fixed five, the variables by their
/// type in the system (enumerations by item name), the metrics as floats.
fn columns(plan: &Plan<'_>, system: &System) -> Vec<(String, Kind)> {
    let mut out = vec![
        ("run".to_owned(), Kind::Int),
        ("grid".to_owned(), Kind::Int),
        ("sample".to_owned(), Kind::Int),
        ("status".to_owned(), Kind::Str),
        ("error".to_owned(), Kind::Str),
    ];
    for name in plan.variables() {
        let kind = match system.resolve(name).map(|v| &system.variable(v).kind) {
            Ok(VariableKind::Real(_)) => Kind::Float,
            Ok(VariableKind::Integer(_)) => Kind::Int,
            Ok(VariableKind::Boolean(_)) => Kind::Bool,
            _ => Kind::Str,
        };
        out.push((name.clone(), kind));
    }
    out.extend(plan.metric_names().into_iter().map(|m| (m, Kind::Float)));
    out
}

fn parse_shard(py: Python<'_>, shard: Option<&str>) -> PyResult<Option<Shard>> {
    shard
        .map(Shard::parse)
        .transpose()
        .map_err(|m| with_exit_code(py, crate::SettingError::new_err(format!("shard: {m}")), 3))
}

/// The engine's options of a sweep's runs: the interfaces (`--interface` values) and the
/// tolerance (`--tolerance`), checked as `rise_fmu.simulate` checks them.
#[derive(Debug, Clone, PartialEq)]
struct RunSettings {
    interfaces: cosim::InterfaceChoice,
    tolerance: Option<f64>,
}

impl RunSettings {
    fn parse(py: Python<'_>, interface: &[String], tolerance: Option<f64>) -> PyResult<Self> {
        let mut interfaces = cosim::InterfaceChoice::default();
        for spec in interface {
            interfaces
                .add(spec)
                .map_err(|m| crate::setting_error(py, format!("interface {spec:?}: {m}")))?;
        }
        if let Some(t) = tolerance
            && !(t.is_finite() && t > 0.0)
        {
            return Err(crate::setting_error(
                py,
                format!("tolerance must be a positive number, not {t}"),
            ));
        }
        Ok(RunSettings {
            interfaces,
            tolerance,
        })
    }
}

/// Checks a spec against its system as `rise-cosim sweep` does before its first run, and
/// describes the sweep: `(system, runs, ids, columns)` with `system` the resolved system
/// path, `ids` those of `shard` ("K/N") in increasing order, `columns` `(name, kind)` pairs.
/// `interface` is checked against the system (an instance it names, the interfaces its
/// FMUs offer), as the first run would, and `tolerance` must be positive.
#[pyfunction]
#[pyo3(signature = (text, file, shard=None, interface=Vec::new(), tolerance=None))]
pub fn sweep_describe<'py>(
    py: Python<'py>,
    text: &str,
    file: PathBuf,
    shard: Option<&str>,
    interface: Vec<String>,
    tolerance: Option<f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    let shard = parse_shard(py, shard)?;
    let settings = RunSettings::parse(py, &interface, tolerance)?;
    let described = py.detach(|| -> Result<_, SetupError> {
        let s = setup(text, &file, None)?;
        s.system
            .interfaces(&settings.interfaces)
            .map_err(SetupError::Engine)?;
        let system_path = s.spec.system.clone();
        let plan =
            Plan::new(&s.system, s.spec, s.baseline, s.metrics).map_err(SetupError::Engine)?;
        Ok((
            system_path,
            plan.runs(),
            plan.ids(shard),
            columns(&plan, &s.system),
        ))
    });
    let (system, runs, ids, cols) = described.map_err(|e| e.into_py(py))?;
    let cols: Vec<(String, &str)> = cols.into_iter().map(|(n, k)| (n, k.name())).collect();
    PyTuple::new(
        py,
        [
            system.into_pyobject(py)?.into_any(),
            runs.into_pyobject(py)?.into_any(),
            PyList::new(py, ids)?.into_any(),
            PyList::new(py, cols)?.into_any(),
        ],
    )
}

/// One column's values, parsed from the table's cells.
enum Values {
    Int(Vec<i64>),
    Float(Vec<f64>),
    Bool(Vec<bool>),
    Str(Vec<String>),
}

impl Values {
    fn new(kind: Kind, n: usize) -> Values {
        match kind {
            Kind::Int => Values::Int(Vec::with_capacity(n)),
            Kind::Float => Values::Float(Vec::with_capacity(n)),
            Kind::Bool => Values::Bool(Vec::with_capacity(n)),
            Kind::Str => Values::Str(Vec::with_capacity(n)),
        }
    }

    /// Appends a cell; a cell that does not parse as its kind (a table the engine wrote,
    /// so it does not happen) is an error naming it.
    fn push(&mut self, cell: String, column: &str, run: &str) -> Result<(), String> {
        let bad = |cell: &str| format!("run {run}, column `{column}`: cannot read `{cell}`");
        match self {
            Values::Int(v) => v.push(cell.parse().map_err(|_| bad(&cell))?),
            Values::Float(v) => v.push(if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse().map_err(|_| bad(&cell))?
            }),
            Values::Bool(v) => v.push(match cell.as_str() {
                "true" => true,
                "false" => false,
                _ => return Err(bad(&cell)),
            }),
            Values::Str(v) => v.push(cell),
        }
        Ok(())
    }

    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        match self {
            Values::Int(v) => PyList::new(py, v),
            Values::Float(v) => PyList::new(py, v),
            Values::Bool(v) => PyList::new(py, v),
            Values::Str(v) => PyList::new(py, v),
        }
    }
}

enum RunError {
    Setup(SetupError),
    Table(String),
    Interrupted(PyErr),
}

/// Runs the ids `ids` of a spec on `jobs` threads, with the GIL released, and returns the
/// table's columns as `[(name, kind, values)]`, rows in run order. `system` replaces the
/// spec's system (a worker's own copy of the bundled ClosedLoop.ssp); `interface` and
/// `tolerance` are `rise-cosim sweep`'s `--interface` and `--tolerance`. Ctrl-C (checked as
/// rows arrive, every 50 ms at most) stops it after the runs in flight.
#[pyfunction]
#[pyo3(signature = (text, file, ids, jobs, system=None, interface=Vec::new(), tolerance=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_run<'py>(
    py: Python<'py>,
    text: &str,
    file: PathBuf,
    ids: Vec<u64>,
    jobs: usize,
    system: Option<PathBuf>,
    interface: Vec<String>,
    tolerance: Option<f64>,
) -> PyResult<Bound<'py, PyList>> {
    let settings = RunSettings::parse(py, &interface, tolerance)?;
    let result = py.detach(|| -> Result<_, RunError> {
        let mut chunk = Chunk::take(text, &file, system.as_deref(), jobs.max(1), settings)?;
        let out = chunk.run(&ids);
        chunk.give_back();
        out
    });
    let (cols, values) = match result {
        Ok(x) => x,
        Err(RunError::Setup(e)) => return Err(e.into_py(py)),
        Err(RunError::Table(m)) => {
            return Err(with_exit_code(py, crate::Error::new_err(m), 3));
        }
        Err(RunError::Interrupted(e)) => return Err(e),
    };
    let out = PyList::empty(py);
    for ((name, kind), v) in cols.into_iter().zip(values) {
        out.append((name, kind.name(), v.into_py(py)?))?;
    }
    Ok(out)
}

/// A chunk's table: its columns with their kinds, and their values.
type Frame = (Vec<(String, Kind)>, Vec<Values>);

/// What identifies a chunk's set-up: the spec's text and file, the system that replaces its
/// own, the workers, the stamp of the system's archive (a rebuilt archive is loaded anew),
/// and the interfaces and tolerance (the workers' masters are made with them).
type ChunkKey = (
    String,
    PathBuf,
    Option<PathBuf>,
    usize,
    Option<(u64, u64, u64, i64, i64, i64, i64)>,
    RunSettings,
);

/// A sweep's set-up kept from one `sweep_run` call to the next in this process: the loaded
/// system, and the workers with their masters (FMU instances), metric states and buffers.
/// A Dask worker runs chunk after chunk of the same sweep, so each chunk runs on the path
/// of one long local sweep (`Plan::execute_with`): nothing is extracted, loaded or
/// instantiated again, and a run allocates nothing in the steady state. Concurrent calls
/// (a Dask worker with several threads) each take a set-up of their own.
struct Chunk {
    key: ChunkKey,
    setup: Box<Setup>,
    workers: Workers,
}

/// The set-ups not in use. At most [`KEPT_CHUNKS`], all of the last key used.
static CHUNKS: Mutex<Vec<Chunk>> = Mutex::new(Vec::new());
const KEPT_CHUNKS: usize = 8;

fn archive_stamp(path: &Path) -> Option<(u64, u64, u64, i64, i64, i64, i64)> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(path).ok()?;
    Some((
        m.dev(),
        m.ino(),
        m.size(),
        m.mtime(),
        m.mtime_nsec(),
        m.ctime(),
        m.ctime_nsec(),
    ))
}

impl Chunk {
    /// A kept set-up of this key, or a new one.
    fn take(
        text: &str,
        file: &Path,
        system: Option<&Path>,
        jobs: usize,
        settings: RunSettings,
    ) -> Result<Chunk, RunError> {
        let spec = Spec::parse_with_extensions(text, file, &[rise_cosim::tune_opt::SPEC_SECTION])
            .map_err(|e| RunError::Setup(SetupError::Engine(e)))?;
        let system_path = system.map_or(spec.system.clone(), Path::to_path_buf);
        let key: ChunkKey = (
            text.to_owned(),
            file.to_path_buf(),
            system.map(Path::to_path_buf),
            jobs,
            archive_stamp(&system_path),
            settings,
        );
        {
            let mut kept = CHUNKS.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(i) = kept.iter().position(|c| c.key == key) {
                return Ok(kept.swap_remove(i));
            }
        }
        let setup = Box::new(setup(text, file, system).map_err(RunError::Setup)?);
        let workers = Workers::new(jobs).map_err(|e| RunError::Setup(SetupError::Engine(e)))?;
        Ok(Chunk {
            key,
            setup,
            workers,
        })
    }

    /// Keeps the set-up for the next call (dropping those of other keys).
    fn give_back(self) {
        let mut kept = CHUNKS.lock().unwrap_or_else(|p| p.into_inner());
        kept.retain(|c| c.key == self.key);
        if kept.len() < KEPT_CHUNKS {
            kept.push(self);
        }
    }

    fn run(&mut self, ids: &[u64]) -> Result<Frame, RunError> {
        let s = &*self.setup;
        let plan = Plan::new(
            &s.system,
            s.spec.clone(),
            s.baseline.clone(),
            s.metrics.clone(),
        )
        .map_err(|e| RunError::Setup(SetupError::Engine(e)))?;
        let runs = plan.runs();
        if let Some(&bad) = ids.iter().find(|&&r| r >= runs) {
            return Err(RunError::Table(format!(
                "run {bad} is not one of the {runs} runs of the sweep"
            )));
        }
        let cols = columns(&plan, &s.system);
        let settings = &self.key.5;
        let options = Options {
            log_sink: cosim::fmi2::null_sink(),
            interfaces: settings.interfaces.clone(),
            tolerance: settings.tolerance,
            ..Options::default()
        };
        let mut rows: Vec<(u64, String)> = Vec::with_capacity(ids.len());
        let mut interrupted = None;
        let mut next_check = Instant::now() + SIGNAL_PERIOD;
        plan.execute_with(&mut self.workers, ids, &options, None, None, &mut |row| {
            rows.push((row.id, row.line.clone()));
            let now = Instant::now();
            if now >= next_check {
                next_check = now + SIGNAL_PERIOD;
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    interrupted = Some(e);
                    return false;
                }
            }
            true
        })
        .map_err(|e| RunError::Setup(SetupError::Engine(e)))?;
        if let Some(e) = interrupted {
            return Err(RunError::Interrupted(e));
        }
        rows.sort_by_key(|(id, _)| *id);
        let mut values: Vec<Values> = cols
            .iter()
            .map(|(_, k)| Values::new(*k, rows.len()))
            .collect();
        for (id, line) in rows {
            let cells = table::split_fields(&line);
            if cells.len() != cols.len() {
                return Err(RunError::Table(format!(
                    "run {id}: {} cells for {} columns",
                    cells.len(),
                    cols.len()
                )));
            }
            for ((cell, (name, _)), v) in cells.into_iter().zip(&cols).zip(&mut values) {
                v.push(cell, name, &id.to_string())
                    .map_err(RunError::Table)?;
            }
        }
        Ok((cols, values))
    }
}

/// A dict of the TOML's structure as TOML text (keys in the dict's order, which is the
/// order of the grid's axes).
#[pyfunction]
pub fn spec_toml(spec: &Bound<'_, PyDict>) -> PyResult<String> {
    let table = to_table(spec, "")?;
    toml::to_string(&table).map_err(|e| PyTypeError::new_err(format!("spec: {e}")))
}

fn to_table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("spec{path}: the key {k} is not a string"))
        })?;
        let here = format!("{path}[{key:?}]");
        t.insert(key, to_value(&v, &here)?);
    }
    Ok(t)
}

fn to_value(v: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(to_table(d, path)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            out.push(to_value(&item?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    if let Ok(p) = v.extract::<PathBuf>() {
        return Ok(toml::Value::String(p.to_string_lossy().into_owned()));
    }
    // numpy scalars and other numbers: exact integers first, then floats.
    if v.hasattr("__index__")? {
        return Ok(toml::Value::Integer(
            v.call_method0("__index__")?.extract()?,
        ));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "spec{path}: {} is not a TOML value (str, int, float, bool, list, dict)",
        v.repr()?
    )))
}
