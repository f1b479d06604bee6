//! Sweeps: one system run many times over a full-factorial grid, Monte Carlo draws, or
//! both (design contract §7), in parallel, streamed to a table that survives a kill, can be
//! resumed, and can be cut into shards and merged.
//!
//! - [`Spec`] is the TOML spec ([`spec`]); [`Plan::new`] resolves every variable of it
//!   against the loaded [`System`] before any run, so a typo fails the whole sweep at once
//!   with the spec's line and a suggestion.
//! - Runs: grid points g = 0..G−1 in the order the `[grid]` keys are written, the last
//!   key fastest; samples s = 0..S−1; run id r = g·S + s. Sample s draws the same values at
//!   every grid point (common random numbers), each from a generator keyed by (seed, s,
//!   variable name) ([`draw`]), so nothing depends on the number of workers, the shard, the
//!   order of the runs or the machine.
//! - [`Plan::run`] runs the ids of a shard on a rayon pool of `jobs` workers. The system is
//!   loaded once (archives extracted, binaries dlopened, by the caller); each worker keeps
//!   its own [`Master`] and instances and reuses them from run to run ([`Master::reset`]:
//!   fmi2Reset, or a new instance if that fails), so start-up is paid once per worker.
//!   Only the columns the metrics need are recorded, in memory, per run; each finished run
//!   becomes one row, written whole and flushed at once ([`table`]), so a kill loses only
//!   the runs in flight. When every id of the shard has its row the table is rewritten in
//!   run order, so a sweep, a resumed sweep and a merge of shards give the same file.
//! - A run whose value an FMU refuses (when it is set, or when the FMU checks its
//!   parameters at initialisation) is `refused`; one whose FMU fails during the run is
//!   `failed`, with the error and its time; neither stops the sweep.
//! - Metrics are functions handed in ([`Metric`]); the spec's `[metrics]` expressions are
//!   [`Metric::expression`]s. The library knows no particular model.

pub mod draw;
pub mod metrics;
pub mod spec;
pub mod table;

use std::collections::BTreeSet;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use model_description::{BaseType, TypeKind, VariableKind};

use crate::error::Error;
use crate::fmi2::{FmiError, FmiErrorKind};
use crate::master::{Experiment, Master, Options};
use crate::results::{CsvWriter, Results, RowSink};
use crate::system::{Binding, System, Value, VarRef};

pub use metrics::Metric;
pub use spec::{Distribution, Spec};
pub use table::{MergeReport, merge, merge_with, read_table};

/// What a front end adds to the system's own SSP bindings before the spec's `[set]`:
/// settings (a named scenario's, say) and experiment defaults. The spec's `start_time`,
/// `stop_time` and `step` override these, which override the system's DefaultExperiment
/// (else 0 s, 1 s and 1 ms).
#[derive(Debug, Clone, Default)]
pub struct Baseline {
    /// Applied after the system's bindings and before `[set]`, in order.
    pub bindings: Vec<Binding>,
    /// Start time.
    pub start_time: Option<f64>,
    /// Stop time.
    pub stop_time: Option<f64>,
    /// Communication step.
    pub step: Option<f64>,
}

/// Which part of the runs to make: the ids r with r mod `count` = `index` (0-based; the
/// command line's `--shard K/N` is `index` K−1 of `count` N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: u64,
    /// At least 1.
    pub count: u64,
}

impl Shard {
    /// Parses `K/N` with 1 ≤ K ≤ N.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("`{text}` is not a shard K/N with 1 ≤ K ≤ N (e.g. 2/8)");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard {
            index: k - 1,
            count: n,
        })
    }

    /// Whether run `r` belongs to this shard.
    pub fn contains(&self, r: u64) -> bool {
        r % self.count == self.index
    }
}

/// The full results of chosen runs, written to `dir/run-<id>.csv` (every input and output,
/// as `simulate` writes them, plus the metrics' columns).
#[derive(Debug, Clone, Default)]
pub struct Traces {
    /// The folder (created if needed).
    pub dir: PathBuf,
    /// The run ids.
    pub runs: BTreeSet<u64>,
}

/// How [`Plan::run`] runs.
#[derive(Clone)]
pub struct RunOptions {
    /// Workers (threads), ≥ 1.
    pub jobs: usize,
    /// Only this shard's ids.
    pub shard: Option<Shard>,
    /// Keep the rows already in the output and run only the missing ids.
    pub resume: bool,
    /// Full results of some runs.
    pub traces: Option<Traces>,
    /// The master's options (the algorithm is the spec's).
    pub master: Options,
    /// A cancellation handle (a front end's SIGINT/SIGTERM handler sets it): once true, no
    /// new run starts and the runs in flight stop at their next communication point
    /// without a row ([`Master::set_stop_flag`]); the rows written stay, and
    /// [`Summary::stopped`] says so. `None`: the sweep runs to its end.
    pub stop: Option<Arc<AtomicBool>>,
}

impl std::fmt::Debug for RunOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("jobs", &self.jobs)
            .field("shard", &self.shard)
            .field("resume", &self.resume)
            .field("traces", &self.traces)
            .field("stop", &self.stop)
            .finish_non_exhaustive()
    }
}

/// The status of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// It ran to its end (or an FMU ended it normally).
    Ok,
    /// A value was refused before the run started (when set, or at initialisation).
    Refused,
    /// An FMU failed during the run (or the run could not be made).
    Failed,
}

impl Status {
    /// As written in the table.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Refused => "refused",
            Status::Failed => "failed",
        }
    }
}

/// Counts while a sweep runs, for a progress line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Progress {
    /// Runs of the shard that have a row (those kept by a resume included).
    pub done: u64,
    /// Runs of the shard.
    pub total: u64,
    /// Rows kept from an earlier, interrupted sweep.
    pub resumed: u64,
    /// Runs made in this call, by status.
    pub ok: u64,
    /// Refused runs made in this call.
    pub refused: u64,
    /// Failed runs made in this call.
    pub failed: u64,
}

/// What [`Plan::run`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// The final counts.
    pub progress: Progress,
    /// Wall time of the runs.
    pub elapsed: Duration,
    /// Workers used.
    pub jobs: usize,
    /// The stop flag ([`RunOptions::stop`]) ended the sweep before every run of the shard
    /// had its row.
    pub stopped: bool,
}

/// A finished run: its id, status and row (one line, with its line break).
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// r.
    pub id: u64,
    /// Its status.
    pub status: Status,
    /// The table row.
    pub line: String,
}

#[derive(Debug)]
struct Axis {
    target: VarRef,
    values: Vec<Value>,
    cells: Vec<String>,
    origin: String,
}

#[derive(Debug)]
struct Sampled {
    target: VarRef,
    name: String,
    distribution: Distribution,
    nominal: f64,
    origin: String,
}

/// A spec resolved against a loaded system: every variable found, every value converted,
/// the experiment fixed. Nothing has run yet.
#[derive(Debug)]
pub struct Plan<'a> {
    system: &'a System,
    spec: Spec,
    experiment: Experiment,
    /// The system's bindings, the baseline's, then `[set]`.
    base: Vec<Binding>,
    grid: Vec<Axis>,
    set_cells: Vec<String>,
    sample: Vec<Sampled>,
    metrics: Vec<Metric>,
    record: Vec<VarRef>,
    /// For each metric group, the indices in `record` of its columns.
    metric_columns: Vec<Vec<usize>>,
    variables: Vec<String>,
}

fn spec_error(spec: &Spec, line: Option<usize>, message: String) -> Error {
    Error::Sweep {
        file: spec.file.clone(),
        line,
        message,
    }
}

/// The text of a value in the table: numbers with round-trip precision, enumerations by
/// item name, booleans as true/false.
fn value_cell(system: &System, target: VarRef, value: &Value) -> String {
    let var = system.variable(target);
    match (value, &var.kind) {
        (Value::Integer(i), VariableKind::Enumeration(e)) => {
            let model = system.components()[target.component].model();
            let item = model
                .simple_type(&e.declared_type)
                .and_then(|t| match &t.kind {
                    TypeKind::Enumeration(en) => en.items.iter().find(|it| it.value == *i),
                    _ => None,
                });
            match item {
                Some(it) => it.name.clone(),
                None => i.to_string(),
            }
        }
        (Value::Real(x), _) => {
            let mut s = String::new();
            table::push_number(*x, &mut s);
            s
        }
        (Value::Integer(i), _) => i.to_string(),
        (Value::Boolean(b), _) => b.to_string(),
        (Value::String(s), _) => s.clone(),
    }
}

impl<'a> Plan<'a> {
    /// Resolves `spec` against `system`: `[set]`, `[grid]` and `[sample]` variables must be
    /// settable, their values of the variable's type (enumeration items by name), sampled
    /// variables Real with a nominal value for `scale`; the metrics' columns must exist and
    /// be numeric; column names must be unique. `metrics` are the front end's (the spec's
    /// `[metrics]`, made with [`Metric::expression`], or defaults).
    pub fn new(
        system: &'a System,
        spec: Spec,
        baseline: Baseline,
        metrics: Vec<Metric>,
    ) -> Result<Plan<'a>, Error> {
        let origin = |section: &str, name: &str, line: usize| {
            format!("{}:{line} ([{section}] {name})", spec.file.display())
        };
        let resolve = |name: &str, section: &str, line: usize| -> Result<VarRef, Error> {
            let v = system
                .resolve(name)
                .map_err(|m| spec_error(&spec, Some(line), format!("[{section}] {m}")))?;
            system
                .check_settable(v)
                .map_err(|m| spec_error(&spec, Some(line), format!("[{section}] {m}")))?;
            Ok(v)
        };
        let convert = |v: VarRef, text: &str, section: &str, name: &str, line: usize| {
            system
                .parse_value(v, text)
                .map_err(|m| spec_error(&spec, Some(line), format!("[{section}] `{name}`: {m}")))
        };

        let mut base = system.bindings().to_vec();
        base.extend(baseline.bindings.iter().cloned());
        let mut set_cells = Vec::new();
        for e in &spec.set {
            let target = resolve(&e.name, "set", e.line)?;
            let value = convert(target, &e.value.text(), "set", &e.name, e.line)?;
            set_cells.push(value_cell(system, target, &value));
            base.push(Binding {
                target,
                value,
                origin: origin("set", &e.name, e.line),
            });
        }
        let mut grid = Vec::new();
        for a in &spec.grid {
            let target = resolve(&a.name, "grid", a.line)?;
            let values = a
                .values
                .iter()
                .map(|x| convert(target, &x.text(), "grid", &a.name, a.line))
                .collect::<Result<Vec<_>, _>>()?;
            let cells = values
                .iter()
                .map(|v| value_cell(system, target, v))
                .collect();
            grid.push(Axis {
                target,
                values,
                cells,
                origin: origin("grid", &a.name, a.line),
            });
        }
        let mut sample = Vec::new();
        for e in &spec.sample {
            let target = resolve(&e.name, "sample", e.line)?;
            let var = system.variable(target);
            let VariableKind::Real(real) = &var.kind else {
                return Err(spec_error(
                    &spec,
                    Some(e.line),
                    format!(
                        "[sample] `{}` is {}; only Real variables can be sampled",
                        e.name,
                        var.kind.type_name()
                    ),
                ));
            };
            // The value the run would otherwise use: the last binding, else the start.
            let bound = base.iter().rev().find(|b| b.target == target);
            let nominal = match bound.map(|b| &b.value) {
                Some(Value::Real(x)) => Some(*x),
                _ => real.start,
            };
            let nominal = match (nominal, &e.distribution) {
                (Some(x), _) => x,
                (None, Distribution::Scale { .. }) => {
                    return Err(spec_error(
                        &spec,
                        Some(e.line),
                        format!(
                            "[sample] `{}` has no start value and is not set, so `scale` has \
                             no nominal value to scale; use uniform or normal",
                            e.name
                        ),
                    ));
                }
                (None, _) => f64::NAN,
            };
            sample.push(Sampled {
                target,
                name: e.name.clone(),
                distribution: e.distribution,
                nominal,
                origin: origin("sample", &e.name, e.line),
            });
        }

        // The recorded columns: those the metrics read, each once.
        let line_of_metric = |name: &str| {
            spec.metrics
                .iter()
                .flatten()
                .find(|e| e.name == name)
                .map(|e| e.line)
        };
        let mut record: Vec<VarRef> = Vec::new();
        let mut metric_columns: Vec<Vec<usize>> = Vec::with_capacity(metrics.len());
        for m in &metrics {
            let mut indices = Vec::with_capacity(m.columns.len());
            let first = m.names.first().map(String::as_str).unwrap_or("");
            let line = line_of_metric(first);
            for c in &m.columns {
                let v = system
                    .resolve(c)
                    .map_err(|msg| spec_error(&spec, line, format!("metric `{first}`: {msg}")))?;
                if system.variable(v).base_type() == BaseType::String {
                    return Err(spec_error(
                        &spec,
                        line,
                        format!("metric `{first}`: `{c}` is a String variable"),
                    ));
                }
                let at = match record.iter().position(|r| *r == v) {
                    Some(at) => at,
                    None => {
                        record.push(v);
                        record.len() - 1
                    }
                };
                indices.push(at);
            }
            metric_columns.push(indices);
        }

        let variables: Vec<String> = spec
            .grid
            .iter()
            .map(|a| a.name.clone())
            .chain(spec.set.iter().map(|e| e.name.clone()))
            .chain(spec.sample.iter().map(|e| e.name.clone()))
            .collect();
        let mut names: Vec<&str> = table::FIXED_COLUMNS.to_vec();
        names.extend(variables.iter().map(String::as_str));
        for name in metrics.iter().flat_map(|m| &m.names) {
            if name.contains('.') || name.trim().is_empty() {
                return Err(spec_error(
                    &spec,
                    line_of_metric(name),
                    format!(
                        "metric `{name}`: a metric's name must be non-empty and have no `.` \
                         (the table tells variables, instance.variable, from metrics by it)"
                    ),
                ));
            }
            if names.contains(&name.as_str()) {
                return Err(spec_error(
                    &spec,
                    line_of_metric(name),
                    format!("metric `{name}` has the name of another column of the table"),
                ));
            }
            names.push(name);
        }
        if spec.runs() == 0 || spec.runs() > 1 << 48 {
            return Err(spec_error(
                &spec,
                None,
                format!("{} runs is not a sweep that can be made", spec.runs()),
            ));
        }

        let start = spec
            .start_time
            .or(baseline.start_time)
            .or(system.default_start_time())
            .unwrap_or(0.0);
        let stop = spec
            .stop_time
            .or(baseline.stop_time)
            .or(system.default_stop_time())
            .unwrap_or(1.0);
        let step = spec
            .step
            .or(baseline.step)
            .or(system.default_step_size())
            .unwrap_or(1e-3);
        let experiment = Experiment::new(start, stop, step)
            .map_err(|e| spec_error(&spec, None, e.to_string()))?;
        Ok(Plan {
            system,
            spec,
            experiment,
            base,
            grid,
            set_cells,
            sample,
            metrics,
            record,
            metric_columns,
            variables,
        })
    }

    /// The spec.
    pub fn spec(&self) -> &Spec {
        &self.spec
    }

    /// The experiment of every run.
    pub fn experiment(&self) -> &Experiment {
        &self.experiment
    }

    /// The number of runs, G·S.
    pub fn runs(&self) -> u64 {
        self.spec.runs()
    }

    /// The variable columns of the table: grid, set, then sampled variables.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }

    /// The metric columns.
    pub fn metric_names(&self) -> Vec<String> {
        self.metrics.iter().flat_map(|m| m.names.clone()).collect()
    }

    /// The table's header line.
    pub fn header(&self) -> String {
        table::header(&self.variables, &self.metric_names())
    }

    /// The recorded columns (`instance.variable`): what the metrics read.
    pub fn recorded(&self) -> Vec<String> {
        self.record
            .iter()
            .map(|&v| self.system.variable_name(v))
            .collect()
    }

    /// The bindings of run `r`, in the order they are applied: the system's, the
    /// baseline's, `[set]`, the grid point's values, the sample's draws. With them, the
    /// run can be made again by anyone (`Master::run`) to look at it closely.
    pub fn bindings(&self, r: u64) -> Vec<Binding> {
        let mut out = Vec::new();
        self.bindings_into(r, &mut out, &mut Vec::new());
        out
    }

    /// Fills `out` with the bindings of run `r` and `cells` with the table's variable cells.
    fn bindings_into(&self, r: u64, out: &mut Vec<Binding>, cells: &mut Vec<String>) {
        let (g, s) = self.spec.run_coordinates(r);
        // Every run has the same bindings and cells in the same places: each slot is
        // overwritten in place (its strings keep their memory), so a worker's steady state
        // allocates nothing here.
        let mut n = 0;
        let mut bind = |target: VarRef, value: &Value, origin: &str| {
            match out.get_mut(n) {
                Some(b) => {
                    b.target = target;
                    match (&mut b.value, value) {
                        (Value::Real(x), Value::Real(y)) => *x = *y,
                        (slot, v) => *slot = v.clone(),
                    }
                    b.origin.clear();
                    b.origin.push_str(origin);
                }
                None => out.push(Binding {
                    target,
                    value: value.clone(),
                    origin: origin.to_owned(),
                }),
            }
            n += 1;
        };
        for b in &self.base {
            bind(b.target, &b.value, &b.origin);
        }
        let mut k = 0;
        let mut cell = |text: &str, number: Option<f64>| {
            if cells.len() <= k {
                cells.push(String::new());
            }
            let c = &mut cells[k];
            c.clear();
            match number {
                Some(x) => table::push_number(x, c),
                None => c.push_str(text),
            }
            k += 1;
        };
        // Spec::grid_indices(g) without its vector: the last axis fastest.
        let mut stride: u64 = self.grid.iter().map(|a| a.values.len() as u64).product();
        for axis in &self.grid {
            let n = axis.values.len() as u64;
            stride /= n.max(1);
            let i = ((g / stride.max(1)) % n.max(1)) as usize;
            bind(axis.target, &axis.values[i], &axis.origin);
            cell(&axis.cells[i], None);
        }
        for c in &self.set_cells {
            cell(c, None);
        }
        for v in &self.sample {
            let x = draw::draw(self.spec.seed, s, &v.name, &v.distribution, v.nominal);
            bind(v.target, &Value::Real(x), &v.origin);
            cell("", Some(x));
        }
        out.truncate(n);
        cells.truncate(k);
    }

    /// The ids of a shard (all ids without one), increasing.
    pub fn ids(&self, shard: Option<Shard>) -> Vec<u64> {
        (0..self.runs())
            .filter(|&r| shard.is_none_or(|s| s.contains(r)))
            .collect()
    }

    /// Makes the runs `ids` on `jobs` workers and hands each finished run's row to
    /// `on_row`, in the order they finish, on the calling thread. `on_row` returning false
    /// stops the sweep after the runs in flight. (A copy of [`Plan::execute_with`]'s rows,
    /// on workers made for this call.)
    pub fn execute(
        &self,
        ids: &[u64],
        jobs: usize,
        options: &Options,
        traces: Option<&Traces>,
        on_row: &mut dyn FnMut(RunRow) -> bool,
    ) -> Result<(), Error> {
        self.execute_until(ids, jobs, options, traces, None, on_row)
    }

    /// [`Plan::execute`] with a stop flag ([`RunOptions::stop`]): checked before each run
    /// is started and handed to each worker's master, so that once it is true no run
    /// starts and the runs in flight end at their next communication point, without a row.
    pub fn execute_until(
        &self,
        ids: &[u64],
        jobs: usize,
        options: &Options,
        traces: Option<&Traces>,
        stop_flag: Option<&Arc<AtomicBool>>,
        on_row: &mut dyn FnMut(RunRow) -> bool,
    ) -> Result<(), Error> {
        if ids.is_empty() {
            return Ok(());
        }
        let mut workers = Workers::new(jobs.clamp(1, ids.len()))?;
        self.execute_with(&mut workers, ids, options, traces, stop_flag, &mut |row| {
            on_row(row.clone())
        })
    }

    /// Makes the runs `ids` on `workers` and hands each finished run's row to `on_row`, in
    /// the order they finish, on the calling thread. `on_row` returning false, or `stop`
    /// becoming true, stops the sweep after the runs in flight.
    ///
    /// The workers keep their masters (instances), metric states and buffers from run to
    /// run and from call to call: in the steady state a run allocates nothing, and the rows
    /// lent to `on_row` come back to the workers to be filled again. `workers` may serve
    /// several calls on plans of the same spec and system (a Dask worker's chunks); a plan of
    /// another header or system starts them afresh.
    pub fn execute_with(
        &self,
        workers: &mut Workers,
        ids: &[u64],
        options: &Options,
        traces: Option<&Traces>,
        stop: Option<&Arc<AtomicBool>>,
        on_row: &mut dyn FnMut(&RunRow) -> bool,
    ) -> Result<(), Error> {
        if ids.is_empty() {
            return Ok(());
        }
        let mut options = options.clone();
        options.algorithm = self.spec.algorithm;
        workers.prepare(self);
        let next = AtomicUsize::new(0);
        let halt = AtomicBool::new(false);
        let halted =
            || halt.load(Ordering::Relaxed) || stop.is_some_and(|s| s.load(Ordering::Relaxed));
        let jobs = workers.states.len().min(ids.len());
        // Bounded: the channel's slots are made once, not per row.
        let (tx, rx) = mpsc::sync_channel::<RunRow>(2 * jobs);
        // After an FMU crash on a worker, the crash handler's helper waits until every row
        // finished before it has been handed to `on_row` (written to the table).
        let handed = std::sync::Arc::new(Handed::default());
        let drain: std::sync::Arc<dyn crate::os::CrashDrain> = handed.clone();
        crate::os::register_drain(std::sync::Arc::downgrade(&drain));
        let handed = &*handed;
        let spare = &workers.spare;
        let (states, pool) = (&mut workers.states, &workers.pool);
        pool.in_place_scope(|scope| {
            for state in states.iter_mut().take(jobs) {
                let tx = tx.clone();
                let (next, options, halted) = (&next, &options, &halted);
                scope.spawn(move |_| {
                    let mut worker = Worker {
                        plan: self,
                        options,
                        traces,
                        state,
                        stop,
                    };
                    while !halted() {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&id) = ids.get(i) else { break };
                        let line = spare
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .pop()
                            .unwrap_or_default();
                        // None: the stop flag ended the run before its end.
                        let Some(row) = worker.run(id, line) else {
                            break;
                        };
                        handed.sent.fetch_add(1, Ordering::AcqRel);
                        if tx.send(row).is_err() {
                            break;
                        }
                    }
                });
            }
            drop(tx);
            for row in rx {
                if !halted() && !on_row(&row) {
                    halt.store(true, Ordering::Relaxed);
                }
                spare
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push(row.line);
                handed.one_handled();
            }
        });
        Ok(())
    }

    /// Runs the sweep (or one shard of it) into the table `output`, calling `progress`
    /// after each row. Without `resume` the table is written anew; with it, the rows
    /// already there are kept (a torn last line is dropped) and only the missing ids run.
    /// When every id of the shard has its row, the table is rewritten in run order.
    pub fn run(
        &self,
        output: &Path,
        options: &RunOptions,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<Summary, Error> {
        let started = Instant::now();
        let header = self.header();
        let ids = self.ids(options.shard);
        let io = |action: &'static str| {
            move |source| Error::Io {
                action,
                path: output.to_path_buf(),
                source,
            }
        };
        let mut done: BTreeSet<u64> = BTreeSet::new();
        // A table killed before its header was written whole holds a prefix of it: nothing
        // to keep.
        let header_only_prefix = File::open(output)
            .and_then(|f| {
                let mut start = Vec::new();
                f.take(header.len() as u64).read_to_end(&mut start)?;
                Ok(start)
            })
            .is_ok_and(|b| b.len() < header.len() && header.as_bytes().starts_with(&b));
        let mut file = if options.resume && output.exists() && !header_only_prefix {
            let existing = read_table(output)?;
            if existing.header != header {
                return Err(Error::Sweep {
                    file: output.to_path_buf(),
                    line: Some(1),
                    message: format!(
                        "cannot resume: the table's header is not the one {} gives (another \
                         spec, or a spec changed since):\n  table: {}\n  spec:  {}",
                        self.spec.file.display(),
                        existing.header.trim_end(),
                        header.trim_end()
                    ),
                });
            }
            for &id in existing.rows.keys() {
                if id >= self.runs() || options.shard.is_some_and(|s| !s.contains(id)) {
                    return Err(Error::Sweep {
                        file: output.to_path_buf(),
                        line: None,
                        message: format!(
                            "cannot resume: the table has run {id}, which is not among the {} \
                             runs of this {}",
                            ids.len(),
                            if options.shard.is_some() {
                                "shard"
                            } else {
                                "sweep"
                            }
                        ),
                    });
                }
                done.insert(id);
            }
            let file = OpenOptions::new()
                .write(true)
                .open(output)
                .map_err(io("open"))?;
            // Drop a torn last row, then append after the complete ones.
            file.set_len(existing.complete_len)
                .map_err(io("truncate"))?;
            let mut file = OpenOptions::new()
                .append(true)
                .open(output)
                .map_err(io("open"))?;
            file.flush().map_err(io("write"))?;
            file
        } else {
            if let Some(parent) = output.parent()
                && !parent.as_os_str().is_empty()
            {
                fs::create_dir_all(parent).map_err(io("create the folder of"))?;
            }
            let mut file = File::create(output).map_err(io("create"))?;
            file.write_all(header.as_bytes()).map_err(io("write"))?;
            file
        };
        if let Some(t) = &options.traces {
            fs::create_dir_all(&t.dir).map_err(|source| Error::Io {
                action: "create",
                path: t.dir.clone(),
                source,
            })?;
        }
        let pending: Vec<u64> = ids.iter().copied().filter(|r| !done.contains(r)).collect();
        let mut counts = Progress {
            done: done.len() as u64,
            total: ids.len() as u64,
            resumed: done.len() as u64,
            ..Progress::default()
        };
        progress(&counts);
        let mut write_error: Option<std::io::Error> = None;
        let jobs = options.jobs.clamp(1, pending.len().max(1));
        let mut workers = Workers::new(jobs)?;
        self.execute_with(
            &mut workers,
            &pending,
            &options.master,
            options.traces.as_ref(),
            options.stop.as_ref(),
            &mut |row| {
                // One write of the whole line: a kill leaves complete rows and at most
                // one torn line. The file is unbuffered, so the row is with the kernel.
                if let Err(e) = file.write_all(row.line.as_bytes()) {
                    write_error = Some(e);
                    return false;
                }
                counts.done += 1;
                match row.status {
                    Status::Ok => counts.ok += 1,
                    Status::Refused => counts.refused += 1,
                    Status::Failed => counts.failed += 1,
                }
                progress(&counts);
                true
            },
        )?;
        if let Some(e) = write_error {
            return Err(io("write")(e));
        }
        file.sync_data().map_err(io("write"))?;
        drop(file);
        if counts.done == counts.total {
            table::sort_file(output)?;
        }
        Ok(Summary {
            progress: counts,
            elapsed: started.elapsed(),
            jobs,
            stopped: counts.done != counts.total
                && options
                    .stop
                    .as_ref()
                    .is_some_and(|f| f.load(Ordering::Relaxed)),
        })
    }
}

/// Rows sent by the workers and handed to `on_row`, for the crash path: an FMU crash on a
/// worker ends the process, and the rows finished before it must reach the table first.
#[derive(Default)]
struct Handed {
    sent: std::sync::atomic::AtomicU64,
    handled: std::sync::Mutex<u64>,
    changed: std::sync::Condvar,
}

impl Handed {
    fn one_handled(&self) {
        *self.handled.lock().unwrap_or_else(|p| p.into_inner()) += 1;
        self.changed.notify_all();
    }
}

impl crate::os::CrashDrain for Handed {
    fn owner(&self) -> usize {
        crate::os::ANY_THREAD
    }

    fn drain(&self, wait: Duration) -> Option<String> {
        let deadline = Instant::now() + wait;
        let mut handled = self.handled.lock().unwrap_or_else(|p| p.into_inner());
        while *handled < self.sent.load(Ordering::Acquire) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            handled = self
                .changed
                .wait_timeout(handled, left)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        None
    }
}

/// Copies rows into a trace CSV and the metrics' columns into the metrics' sink.
struct Tee<'r> {
    csv: CsvWriter,
    metrics: &'r mut MetricSink,
    /// For each recorded column, its index in the trace row (time excluded).
    map: Vec<usize>,
    buffer: Vec<f64>,
}

impl Tee<'_> {
    fn metrics_row(&mut self, values: &[f64]) -> std::io::Result<()> {
        self.buffer.clear();
        self.buffer.push(values[0]);
        self.buffer.extend(self.map.iter().map(|&j| values[j + 1]));
        self.metrics.row(&self.buffer)
    }
}

impl RowSink for Tee<'_> {
    fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        self.csv.row(values)?;
        self.metrics_row(values)
    }
    fn row_with_strings(&mut self, values: &[f64], strings: &[String]) -> std::io::Result<()> {
        self.csv.row_with_strings(values, strings)?;
        self.metrics_row(values)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.csv.finish()
    }
}

/// The metrics' side of a run, fed the recorded row (time, then the plan's recorded
/// columns) at every communication point: each streaming group's state gets its columns as
/// they come; the columns are stored only if some group computes over stored columns.
struct MetricSink {
    /// Per group of the plan: its state, for a streaming group.
    states: Vec<Option<Box<dyn metrics::MetricState>>>,
    /// Per group, the indices of its columns in the recorded row (time excluded), or
    /// `None` when they are the whole row in order (the row is passed as it is).
    columns: Vec<Option<Vec<usize>>>,
    /// The stored columns, when a group needs them.
    stored: Option<Results>,
    buffer: Vec<f64>,
}

impl MetricSink {
    fn new(plan: &Plan<'_>) -> MetricSink {
        let states: Vec<_> = plan.metrics.iter().map(Metric::state).collect();
        let stored = states
            .iter()
            .any(Option::is_none)
            .then(|| Results::new(plan.recorded()));
        let width = plan.record.len();
        let columns = plan
            .metric_columns
            .iter()
            .map(|c| {
                (c.len() != width || c.iter().enumerate().any(|(i, &j)| i != j)).then(|| c.clone())
            })
            .collect();
        MetricSink {
            states,
            columns,
            stored,
            buffer: Vec::new(),
        }
    }

    fn start(&mut self) {
        for s in self.states.iter_mut().flatten() {
            s.start();
        }
        if let Some(r) = &mut self.stored {
            r.clear();
        }
    }

    /// Appends each group's figures (empty cells unless `ok`) to the table row.
    fn finish_into(&mut self, plan: &Plan<'_>, ok: bool, line: &mut String) {
        for (i, m) in plan.metrics.iter().enumerate() {
            if !ok {
                line.extend(std::iter::repeat_n(',', m.names.len()));
                continue;
            }
            self.buffer.clear();
            self.buffer.resize(m.names.len(), f64::NAN);
            match (&mut self.states[i], &self.stored) {
                (Some(state), _) => state.finish(&mut self.buffer),
                (None, Some(stored)) => m.compute_stored(stored, &mut self.buffer),
                (None, None) => {}
            }
            for &x in &self.buffer {
                line.push(',');
                table::push_number(x, line);
            }
        }
    }
}

impl RowSink for MetricSink {
    fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        let (&time, rest) = values
            .split_first()
            .ok_or_else(|| std::io::Error::other("a row without its time"))?;
        for (state, columns) in self.states.iter_mut().zip(&self.columns) {
            match (state, columns) {
                (Some(state), Some(columns)) => {
                    self.buffer.clear();
                    self.buffer.extend(columns.iter().map(|&j| rest[j]));
                    state.point(time, &self.buffer);
                }
                (Some(state), None) => state.point(time, rest),
                (None, _) => {}
            }
        }
        if let Some(r) = &mut self.stored {
            r.push(time, rest).map_err(std::io::Error::other)?;
        }
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Sweep workers kept from call to call of [`Plan::execute_with`]: a thread pool, and for
/// each thread its master (with the FMU instances), metric states and buffers.
pub struct Workers {
    pool: rayon::ThreadPool,
    states: Vec<WorkerState>,
    /// Row buffers lent to `on_row` and given back.
    spare: std::sync::Mutex<Vec<String>>,
    /// What the states were made for: the system's address and the plan's header and
    /// recorded columns.
    made_for: Option<(usize, String, Vec<VarRef>)>,
}

impl std::fmt::Debug for Workers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workers")
            .field("jobs", &self.states.len())
            .finish_non_exhaustive()
    }
}

impl Workers {
    /// `jobs` workers (at least 1), with no master yet.
    pub fn new(jobs: usize) -> Result<Workers, Error> {
        let jobs = jobs.max(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .thread_name(|i| format!("sweep-{i}"))
            .build()
            .map_err(|e| Error::Sweep {
                file: PathBuf::new(),
                line: None,
                message: format!("cannot start workers: {e}"),
            })?;
        Ok(Workers {
            pool,
            states: (0..jobs).map(|_| WorkerState::default()).collect(),
            spare: std::sync::Mutex::new(Vec::new()),
            made_for: None,
        })
    }

    /// The number of workers.
    pub fn jobs(&self) -> usize {
        self.states.len()
    }

    /// Makes the states fit `plan`: kept if they were made for the same system and plan,
    /// else started afresh.
    fn prepare(&mut self, plan: &Plan<'_>) {
        let key = (
            std::ptr::from_ref(plan.system) as usize,
            plan.header(),
            plan.record.clone(),
        );
        if self.made_for.as_ref() != Some(&key) {
            for s in &mut self.states {
                *s = WorkerState::default();
            }
            self.made_for = Some(key);
        }
    }
}

/// What one worker keeps from run to run.
#[derive(Default)]
struct WorkerState {
    master: Option<Master>,
    /// The master has run since it was made or reset.
    used: bool,
    metrics: Option<MetricSink>,
    bindings: Vec<Binding>,
    cells: Vec<String>,
}

/// One worker during a call: the plan, and its state.
struct Worker<'p, 'a, 's> {
    plan: &'p Plan<'a>,
    options: &'p Options,
    traces: Option<&'p Traces>,
    state: &'s mut WorkerState,
    /// The sweep's stop flag, handed to every master the worker uses.
    stop: Option<&'p Arc<AtomicBool>>,
}

impl Worker<'_, '_, '_> {
    /// A master ready for a run: the worker's own, reset if it has run.
    fn ready_master<'m>(
        state: &'m mut WorkerState,
        plan: &Plan<'_>,
        options: &Options,
        stop: Option<&Arc<AtomicBool>>,
    ) -> Result<&'m mut Master, Error> {
        let system = plan.system;
        if state.used
            && let Some(m) = state.master.as_mut()
        {
            if let Err(e) = m.reset(system) {
                state.master = None;
                return Err(e);
            }
            state.used = false;
        }
        if state.master.is_none() {
            state.master = Some(Master::new(system, &plan.record, options)?);
            state.used = false;
        }
        match state.master.as_mut() {
            Some(m) => {
                // Kept masters serve calls with other flags (a Dask worker's chunks).
                m.set_stop_flag(stop.cloned());
                Ok(m)
            }
            None => unreachable!("made above"),
        }
    }

    /// The row of run `id`; `None` when the stop flag ended it before its end.
    fn run(&mut self, id: u64, mut line: String) -> Option<RunRow> {
        // A crash report (crate::os) names the run this thread is making.
        crate::os::set_run(Some(id));
        let plan = self.plan;
        let state = &mut *self.state;
        let mut bindings = std::mem::take(&mut state.bindings);
        let mut cells = std::mem::take(&mut state.cells);
        plan.bindings_into(id, &mut bindings, &mut cells);
        let mut sink = state
            .metrics
            .take()
            .unwrap_or_else(|| MetricSink::new(plan));
        sink.start();
        let outcome = if self.traces.is_some_and(|t| t.runs.contains(&id)) {
            self.traced_run(id, &bindings, &mut sink)
        } else {
            let state = &mut *self.state;
            let r = match Self::ready_master(state, plan, self.options, self.stop) {
                Ok(master) => master
                    .run_again(&plan.experiment, &bindings, &mut sink, &mut |_, _| {})
                    .map(|_| ()),
                Err(e) => Err(e),
            };
            if state.master.is_some() {
                state.used = true;
            }
            r
        };
        let (status, error) = match outcome {
            Ok(()) => (Status::Ok, None),
            Err(Error::Stopped { .. }) => {
                let state = &mut *self.state;
                state.metrics = Some(sink);
                state.bindings = bindings;
                state.cells = cells;
                return None;
            }
            Err(e) => {
                let status = match &e {
                    // An FMU that crashed at initialisation did not refuse anything.
                    Error::Simulation {
                        time: None,
                        source:
                            FmiError {
                                kind: FmiErrorKind::WorkerDied { .. },
                                ..
                            },
                    } => Status::Failed,
                    Error::Setting { .. } | Error::Simulation { time: None, .. } => Status::Refused,
                    _ => Status::Failed,
                };
                let text: String = e
                    .to_string()
                    .chars()
                    .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
                    .collect();
                (status, Some(text))
            }
        };
        let (g, s) = plan.spec.run_coordinates(id);
        line.clear();
        {
            use std::fmt::Write as _;
            let _ = write!(line, "{id},{g},{s},{},", status.as_str());
        }
        table::push_field(error.as_deref().unwrap_or(""), &mut line);
        for c in &cells {
            line.push(',');
            table::push_field(c, &mut line);
        }
        sink.finish_into(plan, status == Status::Ok, &mut line);
        line.push('\n');
        let state = &mut *self.state;
        state.metrics = Some(sink);
        state.bindings = bindings;
        state.cells = cells;
        Some(RunRow { id, status, line })
    }

    /// A run on a master of its own that records every input and output into
    /// `dir/run-<id>.csv` besides feeding the metrics.
    fn traced_run(
        &mut self,
        id: u64,
        bindings: &[Binding],
        sink: &mut MetricSink,
    ) -> Result<(), Error> {
        let plan = self.plan;
        let Some(traces) = self.traces else {
            return Ok(());
        };
        let mut columns = plan.system.default_columns();
        for v in &plan.record {
            if !columns.contains(v) {
                columns.push(*v);
            }
        }
        let map = plan
            .record
            .iter()
            .map(|v| columns.iter().position(|c| c == v).unwrap_or(0))
            .collect();
        let mut master = Master::new(plan.system, &columns, self.options)?;
        master.set_stop_flag(self.stop.cloned());
        let path = traces.dir.join(format!("run-{id}.csv"));
        let csv = CsvWriter::create_with_strings(&path, master.columns(), master.string_columns())?;
        let mut tee = Tee {
            csv,
            metrics: sink,
            map,
            buffer: Vec::new(),
        };
        let outcome = master.run(&plan.experiment, bindings, &mut tee, &mut |_, _| {});
        drop(tee);
        outcome.map(|_| ())
    }
}
