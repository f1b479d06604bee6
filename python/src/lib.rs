//! `rise_fmu._native`: the co-simulation engine ([`cosim`]) and the paper's application
//! ([`rise_cosim`]: scenarios, the settings' precedence, the report's figures) for Python.
//!
//! The Python package `rise_fmu` (python/rise_fmu/__init__.py) is the public face: it
//! turns what these functions return into numpy arrays and pandas frames and documents the
//! API of the design contract §8. Everything that decides a number is Rust, and the same
//! Rust as the `rise-cosim` command line: the same loading, the same bindings in the same
//! order ([`rise_cosim::settings::parameter_bindings`]), the same master, the same metrics.
//!
//! The GIL is released while a system loads and runs ([`Python::detach`]); the run's row
//! sink takes it back every 50 ms to run Python's signal handlers, so Ctrl-C stops a long
//! run with `KeyboardInterrupt`.

#![deny(unsafe_code)]

use std::io;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes, PyDict, PyList, PyTuple};

use cosim::master::{Algorithm, Experiment, Master, Options};
use cosim::results::{Results, RowSink};
use cosim::{ErrorKind, LogRecord, Status};
use rise_cosim::{report, scenarios, settings};

mod sweep;

create_exception!(
    rise_fmu,
    Error,
    PyException,
    "The base class of every error rise_fmu raises. The message is the one the rise-cosim \
     command line prints after `rise-cosim: error: `; `exit_code` is the command line's exit \
     code for it (3: load or validation, 4: simulation)."
);
create_exception!(
    rise_fmu,
    LoadError,
    Error,
    "A file, archive, model description, binary or system that cannot be used: nothing was \
     simulated (the command line's exit code 3)."
);
create_exception!(
    rise_fmu,
    SettingError,
    LoadError,
    "A setting, column, scenario, algorithm or experiment that does not fit the system: an \
     unknown instance or variable (with suggestions), a value of the wrong type, a variable \
     that cannot be set, bad times. Nothing was simulated."
);
create_exception!(
    rise_fmu,
    SimulationError,
    Error,
    "An FMI call failed during initialisation or a step (fmi2Discard, fmi2Error, fmi2Fatal), \
     with the instance, the call, the time and the FMU's message (the command line's exit \
     code 4). `result` holds the rows recorded before the failure, as simulate() returns \
     them (None from a sweep)."
);

/// The Python exception for an error of the engine, carrying its command-line message.
pub(crate) fn engine_error(py: Python<'_>, e: &cosim::Error) -> PyErr {
    let message = e.to_string();
    let err = match e {
        cosim::Error::Setting { .. }
        | cosim::Error::UnknownVariable { .. }
        | cosim::Error::Experiment { .. } => SettingError::new_err(message),
        _ => match e.kind() {
            ErrorKind::Load => LoadError::new_err(message),
            ErrorKind::Simulation => SimulationError::new_err(message),
        },
    };
    let code = match e.kind() {
        ErrorKind::Load => 3,
        ErrorKind::Simulation => 4,
    };
    with_exit_code(py, err, code)
}

pub(crate) fn with_exit_code(py: Python<'_>, err: PyErr, code: u8) -> PyErr {
    // An attribute on a fresh exception object cannot fail to be set; if it did, the
    // error itself is still the one to raise.
    let _ = err.value(py).setattr("exit_code", code);
    err
}

pub(crate) fn setting_error(py: Python<'_>, message: String) -> PyErr {
    with_exit_code(py, SettingError::new_err(message), 3)
}

/// Collects the rows of a run in memory and, every 50 ms, runs Python's signal handlers
/// (taking the GIL for that moment); a pending KeyboardInterrupt ends the run.
struct InterruptibleSink {
    results: Results,
    rows: u64,
    next_check: Instant,
    interrupted: Option<PyErr>,
}

pub(crate) const SIGNAL_PERIOD: Duration = Duration::from_millis(50);

impl InterruptibleSink {
    fn new(results: Results) -> Self {
        InterruptibleSink {
            results,
            rows: 0,
            next_check: Instant::now() + SIGNAL_PERIOD,
            interrupted: None,
        }
    }

    fn check_signals(&mut self) -> io::Result<()> {
        self.rows += 1;
        if !self.rows.is_multiple_of(64) {
            return Ok(());
        }
        let now = Instant::now();
        if now < self.next_check {
            return Ok(());
        }
        self.next_check = now + SIGNAL_PERIOD;
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => Ok(()),
            Err(e) => {
                self.interrupted = Some(e);
                Err(io::Error::new(
                    io::ErrorKind::Interrupted,
                    "interrupted by a Python signal handler",
                ))
            }
        }
    }
}

impl RowSink for InterruptibleSink {
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        self.check_signals()?;
        self.results
            .push(values[0], &values[1..])
            .map_err(io::Error::other)
    }

    fn row_with_strings(&mut self, values: &[f64], strings: &[String]) -> io::Result<()> {
        self.check_signals()?;
        self.results
            .push_with_strings(values[0], &values[1..], strings)
            .map_err(io::Error::other)
    }

    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// A log sink that keeps the FMUs' warnings as the command line prints them (one line
/// each, without the `rise-cosim: warning: ` prefix); debug messages are dropped and error
/// messages reach the user inside the error.
fn warning_sink(lines: Arc<Mutex<Vec<String>>>) -> cosim::LogSink {
    Arc::new(move |r: &LogRecord<'_>| {
        if r.status == Status::Warning {
            let line: String = r
                .message
                .chars()
                .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
                .collect();
            if let Ok(mut lines) = lines.lock() {
                lines.push(format!("[{}] {line}", r.instance_name));
            }
        }
    })
}

/// What a run gave: its rows (all of them, or those before a failure) and its messages.
struct Run {
    results: Option<Results>,
    warnings: Vec<String>,
    outcome: Result<(), RunFailure>,
}

enum RunFailure {
    Engine(cosim::Error),
    Interrupted(PyErr),
}

struct SimulateArgs {
    system: PathBuf,
    scenario: Option<&'static scenarios::Scenario>,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step: Option<f64>,
    set: Vec<String>,
    algorithm: Algorithm,
    columns: Option<Vec<String>>,
    interfaces: cosim::InterfaceChoice,
    tolerance: Option<f64>,
    input: Option<PathBuf>,
}

/// `rise-cosim simulate` without the CSV file: the same steps in the same order.
fn run_simulation(a: SimulateArgs) -> Run {
    let warnings = Arc::new(Mutex::new(Vec::new()));
    let mut results = None;
    let outcome = simulate_into(&a, &warnings, &mut results);
    let warnings = warnings.lock().map(|w| w.clone()).unwrap_or_default();
    Run {
        results,
        warnings,
        outcome,
    }
}

fn simulate_into(
    a: &SimulateArgs,
    warnings: &Arc<Mutex<Vec<String>>>,
    out: &mut Option<Results>,
) -> Result<(), RunFailure> {
    let engine = RunFailure::Engine;
    let system = settings::load_system(&a.system, &a.set).map_err(engine)?;
    let bindings =
        settings::parameter_bindings(&system, a.scenario, &[], &a.set).map_err(engine)?;
    let start = a
        .start_time
        .or(a.scenario.map(|s| s.start_time))
        .or(system.default_start_time())
        .unwrap_or(0.0);
    let stop = a
        .stop_time
        .or(a.scenario.map(|s| s.stop_time))
        .or(system.default_stop_time())
        .unwrap_or(1.0);
    let step = a
        .step
        .or(a.scenario.map(|s| s.step_size))
        .or(system.default_step_size())
        .unwrap_or(1e-3);
    let experiment = Experiment::new(start, stop, step).map_err(engine)?;
    let columns = match &a.columns {
        Some(names) => system.columns(names).map_err(|e| match e {
            cosim::Error::Setting { origin, message } => engine(cosim::Error::Setting {
                origin: format!("--columns {origin}"),
                message,
            }),
            e => engine(e),
        })?,
        None => system.default_columns(),
    };
    let options = Options {
        algorithm: a.algorithm,
        call_trace: None,
        fmu_logging: false,
        log_sink: warning_sink(warnings.clone()),
        interfaces: a.interfaces.clone(),
        tolerance: a.tolerance,
        input: match &a.input {
            Some(path) => Some(std::sync::Arc::new(
                cosim::input::InputTable::read(path, &system).map_err(engine)?,
            )),
            None => None,
        },
        ..Options::default()
    };
    let master = Master::new(&system, &columns, &options).map_err(engine)?;
    if let Some(cycle) = master.algebraic_loop()
        && let Ok(mut w) = warnings.lock()
    {
        w.push(format!(
            "note: algebraic loop {} is broken by the Jacobi one-step delay",
            cycle.join(" → ")
        ));
    }
    let results =
        Results::with_string_columns(master.columns().to_vec(), master.string_columns().to_vec());
    let mut sink = InterruptibleSink::new(results);
    let report = master.run(&experiment, &bindings, &mut sink, &mut |_, _| {});
    let interrupted = sink.interrupted.take();
    *out = Some(sink.results);
    if let Some(e) = interrupted {
        return Err(RunFailure::Interrupted(e));
    }
    let report = report.map_err(engine)?;
    if let Some(end) = &report.ended_by
        && let Ok(mut w) = warnings.lock()
    {
        w.push(format!(
            "note: instance `{}` ended the simulation at t = {} (fmi2DoStep from t = {} \
             returned fmi2Discard with fmi2Terminated = true); the run stops there, before \
             the stop time {}",
            end.instance,
            end.time,
            end.step_start,
            experiment.stop_time()
        ));
    }
    Ok(())
}

/// The rows as `(columns, data, rows, text)`: `columns` every name, `time` first; `data` a
/// bytearray of native-endian f64, column after column, of the numeric columns in the order
/// of `columns`; `text` the String columns' values by name.
fn raw_results<'py>(py: Python<'py>, results: &Results) -> PyResult<Bound<'py, PyTuple>> {
    let n = results.len();
    let names = results.names();
    let mut columns = Vec::with_capacity(names.len() + 1);
    columns.push("time".to_owned());
    columns.extend(names.iter().cloned());
    let numeric: Vec<usize> = (0..names.len())
        .filter(|&j| !results.is_string_column(j))
        .collect();
    let width = numeric.len() + 1;
    let data = PyByteArray::new_with(py, width * n * 8, |buf| {
        let mut cells = buf.chunks_exact_mut(8);
        for &t in results.time() {
            if let Some(cell) = cells.next() {
                cell.copy_from_slice(&t.to_ne_bytes());
            }
        }
        for &j in &numeric {
            for k in 0..n {
                let x = results.row(k).map_or(f64::NAN, |r| r[j]);
                if let Some(cell) = cells.next() {
                    cell.copy_from_slice(&x.to_ne_bytes());
                }
            }
        }
        Ok(())
    })?;
    let text = PyDict::new(py);
    for (j, name) in names.iter().enumerate() {
        if results.is_string_column(j) {
            let values = results.strings(name).unwrap_or_default();
            text.set_item(name, PyList::new(py, values)?)?;
        }
    }
    PyTuple::new(
        py,
        [
            PyList::new(py, columns)?.into_any(),
            data.into_any(),
            n.into_pyobject(py)?.into_any(),
            text.into_any(),
        ],
    )
}

fn parse_algorithm(py: Python<'_>, text: &str) -> PyResult<Algorithm> {
    match text {
        "gauss-seidel" => Ok(Algorithm::GaussSeidel),
        "jacobi" => Ok(Algorithm::Jacobi),
        other => Err(setting_error(
            py,
            format!("algorithm must be \"gauss-seidel\" or \"jacobi\", not {other:?}"),
        )),
    }
}

fn find_scenario(
    py: Python<'_>,
    name: Option<&str>,
) -> PyResult<Option<&'static scenarios::Scenario>> {
    name.map(scenarios::find)
        .transpose()
        .map_err(|e| setting_error(py, e.to_string()))
}

/// Runs a system as `rise-cosim simulate` does and returns `(raw, warnings)`, `raw` as
/// [`raw_results`] gives it. A failure raises the error with the rows before it in the
/// exception's `raw` attribute. Used by `rise_fmu.simulate`.
#[pyfunction]
#[pyo3(signature = (system, scenario, start_time, stop_time, step, set, algorithm, columns, interface = Vec::new(), tolerance = None, input = None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    system: PathBuf,
    scenario: Option<String>,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step: Option<f64>,
    set: Vec<String>,
    algorithm: &str,
    columns: Option<Vec<String>>,
    interface: Vec<String>,
    tolerance: Option<f64>,
    input: Option<PathBuf>,
) -> PyResult<Bound<'py, PyTuple>> {
    // Look the scenario up before loading anything, as the command line does.
    let scenario = find_scenario(py, scenario.as_deref())?;
    let algorithm = parse_algorithm(py, algorithm)?;
    let mut interfaces = cosim::InterfaceChoice::default();
    for spec in &interface {
        interfaces
            .add(spec)
            .map_err(|m| setting_error(py, format!("interface {spec:?}: {m}")))?;
    }
    if let Some(t) = tolerance
        && !(t.is_finite() && t > 0.0)
    {
        return Err(setting_error(
            py,
            format!("tolerance must be a positive number, not {t}"),
        ));
    }
    let args = SimulateArgs {
        system,
        scenario,
        start_time,
        stop_time,
        step,
        set,
        algorithm,
        columns,
        interfaces,
        tolerance,
        input,
    };
    let run = py.detach(move || run_simulation(args));
    let warnings = PyList::new(py, &run.warnings)?;
    let raw = match &run.results {
        Some(r) => Some(raw_results(py, r)?),
        None => None,
    };
    match run.outcome {
        Ok(()) => PyTuple::new(
            py,
            [
                raw.map_or_else(|| py.None().into_bound(py), Bound::into_any),
                warnings.into_any(),
            ],
        ),
        Err(RunFailure::Interrupted(e)) => Err(e),
        Err(RunFailure::Engine(e)) => {
            let err = engine_error(py, &e);
            let value = err.value(py);
            value.setattr("raw", raw)?;
            value.setattr("warnings", warnings)?;
            Err(err)
        }
    }
}

/// The five figures of one run (design contract §7) by the function `rise-cosim report
/// --json` uses, as a list of `(key, value or None)`. `names` are the numeric columns,
/// `time` first; `data` their values column after column (native-endian f64); `scenario`
/// the name whose reference is used when the result has no `controller.e[i]` columns.
#[pyfunction]
fn report_values<'py>(
    py: Python<'py>,
    names: Vec<String>,
    data: &Bound<'py, PyBytes>,
    rows: usize,
    scenario: &str,
) -> PyResult<Vec<(String, Option<f64>)>> {
    let bytes = data.as_bytes();
    if bytes.len() != names.len() * rows * 8 {
        return Err(with_exit_code(
            py,
            Error::new_err(format!(
                "{} bytes for {} columns of {rows} rows",
                bytes.len(),
                names.len()
            )),
            3,
        ));
    }
    let values: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| {
            let mut b = [0u8; 8];
            b.copy_from_slice(c);
            f64::from_ne_bytes(b)
        })
        .collect();
    let columns: Vec<Vec<f64>> = if rows == 0 {
        vec![Vec::new(); names.len()]
    } else {
        values.chunks_exact(rows).map(<[f64]>::to_vec).collect()
    };
    let fail = |m: String| with_exit_code(py, Error::new_err(m), 3);
    let table = report::Table::new(names, columns).map_err(fail)?;
    let m = py
        .detach(|| report::metrics(&table, scenario))
        .map_err(fail)?;
    Ok(report::PAPER_METRICS
        .iter()
        .zip(m.paper_values())
        .map(|(k, v)| (k.to_string(), v.filter(|x| x.is_finite())))
        .collect())
}

/// The scenarios: `(name, description, settings, start, stop, step, system)` (`system`: the
/// file name of the system it is written for, `ClosedLoop.ssp`, `ArmLoop.ssp`, ...).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn scenario_table() -> Vec<(String, String, Vec<String>, f64, f64, f64, String)> {
    scenarios::SCENARIOS
        .iter()
        .map(|s| {
            (
                s.name.to_owned(),
                s.description.to_owned(),
                s.settings.iter().map(|x| x.to_string()).collect(),
                s.start_time,
                s.stop_time,
                s.step_size,
                s.system.to_owned(),
            )
        })
        .collect()
}

/// The Rust half of `rise_fmu`; use the `rise_fmu` package, not this module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("LoadError", py.get_type::<LoadError>())?;
    m.add("SettingError", py.get_type::<SettingError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("SpecError", py.get_type::<sweep::SpecError>())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(report_values, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_table, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_describe, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::spec_toml, m)?)?;
    Ok(())
}
