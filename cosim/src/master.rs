//! The co-simulation master: fixed communication steps over a [`System`], with
//! Gauss–Seidel (default) or Jacobi data flow.
//!
//! # Communication points
//!
//! `t_k = t_0 + k·h` for `k = 0 .. N−1`, computed as `t_0 + (k as f64) * h`, never by
//! adding `h` up (after 20 000 additions of 0.001 the sum is off by ~4e-13, and the time
//! column would no longer be `k·h`). The last point `t_N` is exactly the stop time. When
//! `stop − start` is a whole number of steps (to 1e-9 relative), `N` is that number;
//! otherwise `N = ceil((stop − start)/h)` and the last step is shorter. Each `fmi2DoStep`
//! gets `communicationStepSize = t_{k+1} − t_k` (not `h`): that difference is exact in
//! floating point (Sterbenz), so an FMU that computes `t + h` lands exactly on the next
//! communication point, and the master matches a loop that steps through an array of times
//! (the Python reference loop, fmpy) bit for bit.
//!
//! # Initialisation
//!
//! Instantiate every component; `fmi2SetupExperiment(start, stop)` (tolerance left
//! undefined: the FMU's own default applies); set parameter values in the order SSP
//! bindings, scenario settings, `--set` (a later value for the same variable replaces an
//! earlier one, so `--set` overrides the scenario, which overrides the SSD);
//! `fmi2EnterInitializationMode`; one exchange along the connections (in the order of the
//! chosen algorithm), so that every component leaves initialisation with its connected
//! inputs consistent; `fmi2ExitInitializationMode`; the exchange at `t_0`; row 0.
//!
//! # Gauss–Seidel data flow (default)
//!
//! At each communication point `t_k`, values flow along the connections in dependency
//! order: a connection leaves an output only after every input that output depends on
//! (ModelStructure/Outputs `dependencies`; an absent list means "all inputs") has received
//! its value at `t_k`. So outputs without direct feedthrough (the plant's `q`, `qdot`) go
//! first, and a controller with feedthrough is read after its inputs are set: the plant
//! receives `u_k = f(q_k)` computed from the measurement at the same instant. Then the row
//! is recorded and every component does `fmi2DoStep(t_k, t_{k+1} − t_k)` in system order.
//! For the closed loop this is exactly the reference loop of `tests/python/cosim_loop.py`:
//! plant q, qdot → controller; controller u → plant; record; both step. A cycle of
//! feedthrough dependencies (an algebraic loop) has no such order and is refused with
//! [`Error::AlgebraicLoop`], naming the variables around it.
//!
//! # Jacobi data flow (`Algorithm::Jacobi`)
//!
//! The classical scheme of libcosim's fixed-step algorithm: at each communication point
//! every connected output is read first, then every connected input is set, then the row
//! is recorded, then all components step. So at `t_{k+1}` the value a component receives
//! is what its source produced after its own step, *before* the source saw its new inputs:
//! the plant receives `u` computed from the controller's held inputs `q_k` (and its state
//! at `t_{k+1}`), not from `q_{k+1}` — a one-step delay around the loop. In the CSV,
//! `plant.u[i]` at row `k` is the torque the plant holds over `[t_k, t_{k+1}]`, while
//! `controller.u[i]` is the controller's output after its inputs were set at `t_k` (the
//! value the plant will receive only at the next point). At `t_0` the initial outputs are
//! passed across in the same way (as libcosim does), after an exchange in initialisation
//! mode. Algebraic loops are allowed (the delay breaks them); [`Master::algebraic_loop`]
//! reports one if present.
//!
//! # Failures
//!
//! An FMI call that returns fmi2Discard, fmi2Error or fmi2Fatal stops the run with an
//! [`Error::Simulation`] carrying the call, the instance, the time and the message the FMU
//! logged. The rows recorded before it have already been handed to the [`RowSink`], which
//! is finished (flushed) before the error is returned. `fmi2Pending` from `fmi2DoStep` (an
//! asynchronous step, which this master never enables) is a failure too, with that reason.
//!
//! # An FMU that ends the simulation
//!
//! When `fmi2DoStep` returns fmi2Discard and `fmi2GetBooleanStatus(fmi2Terminated)` is
//! true, the FMU has ended the simulation itself (FMI 2.0, section 4.2.3; the Reference FMU
//! `Stair` does so at t = 9 s). The run then ends normally, as in fmpy: the other
//! components finish the same step, one last row is recorded at the FMU's
//! `fmi2LastSuccessfulTime` (when it lies within the step; without it no row is added, and
//! the last row is the communication point the step started from), every instance is
//! terminated, and [`RunReport::ended_by`] names the instance and the time. That FMU is
//! in the standard's "stepFailed" state, where inputs may not be set, so the last row has
//! no exchange: it holds every output after the step and the inputs held over it. The
//! terminated status is asked only after fmi2Discard, as the standard and fmpy do: asking
//! after every fmi2OK would cost a call per FMU per step.
//!
//! # Cost
//!
//! Everything is resolved once in [`Master::new`]: value-reference arrays per connection
//! group (one group per source component, destination component, base type and dependency
//! level: one `fmi2Get*` and one `fmi2Set*` per group), value buffers, and per-component
//! record groups (one `fmi2GetReal` per component per row, written straight into the row
//! when its columns are contiguous). The step loop does no allocation (except inside
//! `fmi2GetBoolean`/`fmi2SetBoolean` wrappers when Boolean variables are connected or
//! recorded, and for the copies of recorded String variables), no string work and no
//! hashing.

use std::collections::HashMap;
use std::io;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use model_description::{BaseType, Causality};

use crate::error::Error;
use crate::fmi2::{self, FmiError, Instance, LogSink, Status, StatusKind};
use crate::results::RowSink;
use crate::system::{Binding, System, Value, VarRef};

/// How values flow at a communication point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// In dependency order, so feedthrough sees current values (the default).
    #[default]
    GaussSeidel,
    /// All outputs read, then all inputs set (one-step delay through feedthrough).
    Jacobi,
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Jacobi => "jacobi",
        })
    }
}

/// The experiment: start, stop and communication step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    start_time: f64,
    stop_time: f64,
    step_size: f64,
    steps: u64,
}

/// More steps than this is surely a typo in `--step` (it would run for hours).
const MAX_STEPS: f64 = 1e10;

impl Experiment {
    /// Checks the times (finite, `step > 0`, `stop > start`) and counts the steps.
    pub fn new(start_time: f64, stop_time: f64, step_size: f64) -> Result<Experiment, Error> {
        let fail = |message: String| Err(Error::Experiment { message });
        if !start_time.is_finite() || !stop_time.is_finite() || !step_size.is_finite() {
            return fail(format!(
                "start time {start_time}, stop time {stop_time} and step {step_size} must be \
                 finite"
            ));
        }
        if step_size <= 0.0 {
            return fail(format!("the step size must be positive, not {step_size}"));
        }
        if stop_time <= start_time {
            return fail(format!(
                "the stop time ({stop_time}) must be after the start time ({start_time})"
            ));
        }
        let ratio = (stop_time - start_time) / step_size;
        if ratio > MAX_STEPS {
            return fail(format!(
                "{ratio:e} steps of {step_size} s from {start_time} to {stop_time} are too many"
            ));
        }
        let whole = ratio.round();
        let n = if (ratio - whole).abs() <= 1e-9 * whole.max(1.0) {
            whole
        } else {
            ratio.ceil()
        };
        // `n` is a positive integer below 1e10: exact as u64.
        let steps = (n.max(1.0)) as u64;
        Ok(Experiment {
            start_time,
            stop_time,
            step_size,
            steps,
        })
    }

    /// `t_0`.
    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    /// `t_N`.
    pub fn stop_time(&self) -> f64 {
        self.stop_time
    }

    /// `h`.
    pub fn step_size(&self) -> f64 {
        self.step_size
    }

    /// `N`, the number of steps (the results have `N + 1` rows).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// True when the last step is shorter than `h`.
    pub fn last_step_is_shorter(&self) -> bool {
        self.time(self.steps) - self.time(self.steps - 1) < self.step_size * (1.0 - 1e-9)
    }

    /// `t_k = t_0 + k·h` for `k < N`, and exactly the stop time for `k = N`.
    pub fn time(&self, k: u64) -> f64 {
        if k >= self.steps {
            self.stop_time
        } else {
            self.start_time + k as f64 * self.step_size
        }
    }
}

/// Master settings besides the experiment.
#[derive(Clone)]
pub struct Options {
    /// The data-flow scheme.
    pub algorithm: Algorithm,
    /// Print every FMI call the master makes, with its arguments and values, on stderr.
    pub log_fmi_calls: bool,
    /// `loggingOn` for `fmi2Instantiate` (the FMU's own debug messages).
    pub fmu_logging: bool,
    /// Where the FMUs' log messages go.
    pub log_sink: LogSink,
}

impl std::fmt::Debug for Options {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Options")
            .field("algorithm", &self.algorithm)
            .field("log_fmi_calls", &self.log_fmi_calls)
            .field("fmu_logging", &self.fmu_logging)
            .finish_non_exhaustive()
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            algorithm: Algorithm::GaussSeidel,
            log_fmi_calls: false,
            fmu_logging: false,
            log_sink: fmi2::stderr_sink(),
        }
    }
}

/// What a finished run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Steps taken.
    pub steps: u64,
    /// Rows handed to the sink.
    pub rows: u64,
    /// Wall time of initialisation and stepping.
    pub elapsed: Duration,
    /// Set when an FMU ended the simulation itself before the stop time.
    pub ended_by: Option<EndedByFmu>,
}

/// An FMU ended the simulation itself: `fmi2DoStep` returned `fmi2Discard` and
/// `fmi2GetBooleanStatus(fmi2Terminated)` said true (FMI 2.0, section 4.2.3), as the
/// Reference FMU `Stair` does. The run stopped there, normally.
#[derive(Debug, Clone, PartialEq)]
pub struct EndedByFmu {
    /// The instance that ended it.
    pub instance: String,
    /// The communication point the step started from.
    pub step_start: f64,
    /// The time of the last row: the FMU's `fmi2LastSuccessfulTime` when it reports one
    /// within the step, else `step_start` (no row is added then).
    pub time: f64,
}

/// Values of one base type moved from one component to another at one dependency level.
#[derive(Debug)]
struct Transfer {
    src: usize,
    dst: usize,
    kind: BaseType,
    src_vrs: Vec<u32>,
    dst_vrs: Vec<u32>,
    real: Vec<f64>,
    integer: Vec<i32>,
    boolean: Vec<bool>,
}

/// The recorded columns of one component.
#[derive(Debug)]
struct RecordGroup {
    component: usize,
    real_vrs: Vec<u32>,
    real_cols: Vec<usize>,
    /// First column when `real_cols` is a contiguous run (then values go straight there).
    real_start: Option<usize>,
    real_buf: Vec<f64>,
    int_vrs: Vec<u32>,
    int_cols: Vec<usize>,
    int_buf: Vec<i32>,
    bool_vrs: Vec<u32>,
    bool_cols: Vec<usize>,
    bool_buf: Vec<bool>,
    str_vrs: Vec<u32>,
    /// Indices into the master's `strings` (the String columns in column order).
    str_slots: Vec<usize>,
}

/// Which inputs of its own component each connection's start output depends on, and the
/// resulting order: `Ok(level per connection)` (0 = reads an output that depends on no
/// connected input), or `Err(cycle)` with the variables around an algebraic loop.
pub fn dependency_levels(system: &System) -> Result<Vec<usize>, Vec<String>> {
    let connections = system.connections();
    // deps[c] = the connections whose end feeds the input that connection c's start
    // output depends on.
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); connections.len()];
    let mut by_end: HashMap<VarRef, usize> = HashMap::new();
    for (i, c) in connections.iter().enumerate() {
        by_end.insert(c.end, i);
    }
    for (i, c) in connections.iter().enumerate() {
        for input in output_dependencies(system, c.start) {
            if let Some(&j) = by_end.get(&input) {
                preds[i].push(j);
            }
        }
    }
    // Kahn's algorithm with levels.
    let n = connections.len();
    let mut level = vec![0usize; n];
    let mut remaining: Vec<usize> = preds.iter().map(Vec::len).collect();
    let mut succs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, p) in preds.iter().enumerate() {
        for &j in p {
            succs[j].push(i);
        }
    }
    let mut ready: Vec<usize> = (0..n).filter(|&i| remaining[i] == 0).collect();
    let mut done = 0;
    while let Some(j) = ready.pop() {
        done += 1;
        for &i in &succs[j] {
            level[i] = level[i].max(level[j] + 1);
            remaining[i] -= 1;
            if remaining[i] == 0 {
                ready.push(i);
            }
        }
    }
    if done == n {
        return Ok(level);
    }
    // Walk predecessors among the unfinished connections until one repeats.
    let Some(start) = (0..n).find(|&i| remaining[i] > 0) else {
        return Ok(level);
    };
    let mut path = vec![start];
    let mut seen: HashMap<usize, usize> = HashMap::from([(start, 0)]);
    let mut at = start;
    let cycle = loop {
        let Some(&next) = preds[at].iter().find(|&&j| remaining[j] > 0) else {
            break path.clone();
        };
        if let Some(&pos) = seen.get(&next) {
            break path[pos..].to_vec();
        }
        seen.insert(next, path.len());
        path.push(next);
        at = next;
    };
    // `cycle` runs against the data flow (each entry feeds the previous one); name it
    // in flow order: start → end → (feedthrough) next start → ...
    let mut names = Vec::new();
    for &i in cycle.iter().rev() {
        let c = &connections[i];
        names.push(system.variable_name(c.start));
        names.push(system.variable_name(c.end));
    }
    if let Some(first) = names.first().cloned() {
        names.push(first);
    }
    Err(names)
}

/// The inputs of `output`'s component that `output` depends on directly
/// (ModelStructure/Outputs; no `dependencies` attribute, or an output missing from the
/// list, means all inputs: the safe assumption).
fn output_dependencies(system: &System, output: VarRef) -> Vec<VarRef> {
    let model = system.components()[output.component].model();
    let inputs = || {
        model
            .model_variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Input)
            .map(|(i, _)| VarRef {
                component: output.component,
                variable: i,
            })
            .collect::<Vec<_>>()
    };
    let index = output.variable + 1;
    match model
        .model_structure
        .outputs
        .iter()
        .find(|u| usize::try_from(u.index).ok() == Some(index))
    {
        Some(unknown) => match &unknown.dependencies {
            None => inputs(),
            Some(list) => list
                .iter()
                .filter_map(|&d| {
                    let i = usize::try_from(d).ok()?.checked_sub(1)?;
                    let v = model.model_variables.get(i)?;
                    (v.causality == Causality::Input).then_some(VarRef {
                        component: output.component,
                        variable: i,
                    })
                })
                .collect(),
        },
        None => inputs(),
    }
}

/// A master ready to run one experiment on instantiated components.
pub struct Master {
    instances: Vec<Instance>,
    /// Per component: the model permits variable step sizes.
    variable_steps: Vec<bool>,
    transfers: Vec<Transfer>,
    records: Vec<RecordGroup>,
    columns: Vec<String>,
    row: Vec<f64>,
    /// Indices (into `columns`) of the String columns, and their values in the current row.
    string_columns: Vec<usize>,
    strings: Vec<String>,
    algorithm: Algorithm,
    log_calls: bool,
    /// `loggingOn` and the sink of the instances, for those [`Master::reset`] makes anew.
    fmu_logging: bool,
    log_sink: LogSink,
    algebraic_loop: Option<Vec<String>>,
    system_file: PathBuf,
    /// Per component, the value reference of each model variable (for bindings).
    value_references: Vec<Vec<u32>>,
}

impl std::fmt::Debug for Master {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Master")
            .field("instances", &self.instances.len())
            .field("transfers", &self.transfers.len())
            .field("columns", &self.columns.len())
            .field("algorithm", &self.algorithm)
            .finish_non_exhaustive()
    }
}

fn sim(time: Option<f64>) -> impl Fn(FmiError) -> Error {
    move |source| Error::Simulation { time, source }
}

impl Master {
    /// Orders the connections, precomputes every value-reference array and buffer, and
    /// instantiates the components. `columns` are the recorded variables (see
    /// [`System::default_columns`]).
    pub fn new(system: &System, columns: &[VarRef], options: &Options) -> Result<Master, Error> {
        let levels = match dependency_levels(system) {
            Ok(levels) => (levels, None),
            Err(cycle) => match options.algorithm {
                Algorithm::GaussSeidel => {
                    return Err(Error::AlgebraicLoop {
                        file: system.file().to_path_buf(),
                        cycle,
                    });
                }
                Algorithm::Jacobi => (vec![0; system.connections().len()], Some(cycle)),
            },
        };
        let (levels, algebraic_loop) = levels;
        // Group connections by (level, source, destination, base type), in that order.
        let mut keyed: Vec<(usize, usize, usize, BaseType, usize)> = system
            .connections()
            .iter()
            .enumerate()
            .map(|(i, c)| {
                (
                    levels[i],
                    c.start.component,
                    c.end.component,
                    system.variable(c.start).base_type(),
                    i,
                )
            })
            .collect();
        keyed.sort();
        let mut transfers: Vec<Transfer> = Vec::new();
        let mut last_key = None;
        for (level, src, dst, kind, i) in keyed {
            let c = &system.connections()[i];
            if last_key != Some((level, src, dst, kind)) {
                transfers.push(Transfer {
                    src,
                    dst,
                    kind,
                    src_vrs: Vec::new(),
                    dst_vrs: Vec::new(),
                    real: Vec::new(),
                    integer: Vec::new(),
                    boolean: Vec::new(),
                });
                last_key = Some((level, src, dst, kind));
            }
            if let Some(t) = transfers.last_mut() {
                t.src_vrs.push(system.variable(c.start).value_reference);
                t.dst_vrs.push(system.variable(c.end).value_reference);
            }
        }
        for t in &mut transfers {
            let n = t.src_vrs.len();
            match t.kind {
                BaseType::Real => t.real = vec![0.0; n],
                BaseType::Integer => t.integer = vec![0; n],
                BaseType::Boolean => t.boolean = vec![false; n],
                BaseType::String => {}
            }
        }

        let mut records: Vec<RecordGroup> = (0..system.components().len())
            .map(|component| RecordGroup {
                component,
                real_vrs: Vec::new(),
                real_cols: Vec::new(),
                real_start: None,
                real_buf: Vec::new(),
                int_vrs: Vec::new(),
                int_cols: Vec::new(),
                int_buf: Vec::new(),
                bool_vrs: Vec::new(),
                bool_cols: Vec::new(),
                bool_buf: Vec::new(),
                str_vrs: Vec::new(),
                str_slots: Vec::new(),
            })
            .collect();
        let mut names = Vec::with_capacity(columns.len());
        let mut string_columns = Vec::new();
        for (j, &v) in columns.iter().enumerate() {
            let var = system.variable(v);
            let g = &mut records[v.component];
            let col = j + 1;
            match var.base_type() {
                BaseType::Real => {
                    g.real_vrs.push(var.value_reference);
                    g.real_cols.push(col);
                }
                BaseType::Integer => {
                    g.int_vrs.push(var.value_reference);
                    g.int_cols.push(col);
                }
                BaseType::Boolean => {
                    g.bool_vrs.push(var.value_reference);
                    g.bool_cols.push(col);
                }
                BaseType::String => {
                    g.str_vrs.push(var.value_reference);
                    g.str_slots.push(string_columns.len());
                    string_columns.push(j);
                }
            }
            names.push(system.variable_name(v));
        }
        for g in &mut records {
            let contiguous = g.real_cols.windows(2).all(|w| w[1] == w[0] + 1);
            g.real_start = (contiguous && !g.real_cols.is_empty()).then(|| g.real_cols[0]);
            g.real_buf = vec![0.0; g.real_vrs.len()];
            g.int_buf = vec![0; g.int_vrs.len()];
            g.bool_buf = vec![false; g.bool_vrs.len()];
        }
        records.retain(|g| {
            !(g.real_vrs.is_empty()
                && g.int_vrs.is_empty()
                && g.bool_vrs.is_empty()
                && g.str_vrs.is_empty())
        });

        let mut instances = Vec::with_capacity(system.components().len());
        for c in system.components() {
            instances.push(c.fmu.instantiate(
                &c.name,
                options.fmu_logging,
                options.log_sink.clone(),
            )?);
        }
        Ok(Master {
            instances,
            variable_steps: system
                .components()
                .iter()
                .map(|c| {
                    c.fmu
                        .co_simulation()
                        .can_handle_variable_communication_step_size
                })
                .collect(),
            transfers,
            records,
            row: vec![0.0; names.len() + 1],
            columns: names,
            strings: vec![String::new(); string_columns.len()],
            string_columns,
            algorithm: options.algorithm,
            log_calls: options.log_fmi_calls,
            fmu_logging: options.fmu_logging,
            log_sink: options.log_sink.clone(),
            algebraic_loop,
            system_file: system.file().to_path_buf(),
            value_references: system
                .components()
                .iter()
                .map(|c| {
                    c.model()
                        .model_variables
                        .iter()
                        .map(|v| v.value_reference)
                        .collect()
                })
                .collect(),
        })
    }

    /// The recorded column names (`instance.variable`), without `time`.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The indices (into [`Master::columns`]) of the String columns: their values reach
    /// the sink through [`RowSink::row_with_strings`], and NaN holds their place in the row.
    pub fn string_columns(&self) -> &[usize] {
        &self.string_columns
    }

    /// With [`Algorithm::Jacobi`], the variables around an algebraic loop, if the system
    /// has one (Jacobi runs it with a one-step delay).
    pub fn algebraic_loop(&self) -> Option<&[String]> {
        self.algebraic_loop.as_deref()
    }

    /// Runs the experiment: initialisation, then `N` steps, one row per communication
    /// point to `sink`. `bindings` are applied in order (later values override earlier
    /// ones). `progress(k, N)` is called every few hundred steps and at the end.
    pub fn run(
        mut self,
        experiment: &Experiment,
        bindings: &[Binding],
        sink: &mut dyn RowSink,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<RunReport, Error> {
        self.run_again(experiment, bindings, sink, progress)
    }

    /// [`Master::run`] without giving the master up, so that one set of instances serves
    /// many runs (a sweep): call [`Master::reset`] between two runs. The first run of a
    /// new master needs no reset.
    pub fn run_again(
        &mut self,
        experiment: &Experiment,
        bindings: &[Binding],
        sink: &mut dyn RowSink,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<RunReport, Error> {
        let started = Instant::now();
        let mut rows = 0u64;
        let outcome = self.run_inner(experiment, bindings, sink, progress, &mut rows);
        let finished = sink.finish().map_err(|e| self.sink_error(e));
        let (steps, ended_by) = outcome?;
        finished?;
        Ok(RunReport {
            steps,
            rows,
            elapsed: started.elapsed(),
            ended_by,
        })
    }

    /// Makes the instances ready for another run: `fmi2Reset` on each (FMI 2.0: back to
    /// the state after instantiation, every variable at its start value). An instance that
    /// refuses the reset (an FMU in a state it cannot leave, e.g. after fmi2Fatal or an
    /// incomplete fmi2Reset) is freed and instantiated anew from `system`, which must be the
    /// system this master was made from. The binaries stay loaded either way.
    pub fn reset(&mut self, system: &System) -> Result<(), Error> {
        for (i, component) in system.components().iter().enumerate() {
            let Some(inst) = self.instances.get_mut(i) else {
                break;
            };
            if self.log_calls {
                eprintln!("[{}] fmi2Reset()", inst.name());
            }
            if inst.reset().is_err() {
                if self.log_calls {
                    eprintln!("[{}] fmi2FreeInstance(); fmi2Instantiate()", inst.name());
                }
                // The new instance is made first: should that fail, the old one stays.
                *inst = component.fmu.instantiate(
                    &component.name,
                    self.fmu_logging,
                    self.log_sink.clone(),
                )?;
            }
        }
        Ok(())
    }

    fn sink_error(&self, source: io::Error) -> Error {
        Error::WriteResults {
            system: self.system_file.clone(),
            source,
        }
    }

    fn run_inner(
        &mut self,
        experiment: &Experiment,
        bindings: &[Binding],
        sink: &mut dyn RowSink,
        progress: &mut dyn FnMut(u64, u64),
        rows: &mut u64,
    ) -> Result<(u64, Option<EndedByFmu>), Error> {
        if experiment.last_step_is_shorter()
            && let Some(i) = self.variable_steps.iter().position(|ok| !ok)
        {
            return Err(Error::Experiment {
                message: format!(
                    "instance `{}` cannot handle a variable communication step size, but \
                     {} s from {} to {} is not a whole number of {} s steps",
                    self.instances[i].name(),
                    experiment.stop_time() - experiment.start_time(),
                    experiment.start_time(),
                    experiment.stop_time(),
                    experiment.step_size()
                ),
            });
        }
        let (t0, stop) = (experiment.start_time(), experiment.stop_time());
        for inst in &mut self.instances {
            if self.log_calls {
                eprintln!(
                    "[{}] fmi2SetupExperiment(toleranceDefined=false, startTime={t0}, \
                     stopTimeDefined=true, stopTime={stop})",
                    inst.name()
                );
            }
            inst.setup_experiment(None, t0, Some(stop))
                .map_err(sim(None))?;
        }
        self.apply(bindings)?;
        for i in 0..self.instances.len() {
            self.log_simple(i, "fmi2EnterInitializationMode");
            self.instances[i]
                .enter_initialization_mode()
                .map_err(sim(None))?;
        }
        self.exchange().map_err(sim(None))?;
        for i in 0..self.instances.len() {
            self.log_simple(i, "fmi2ExitInitializationMode");
            self.instances[i]
                .exit_initialization_mode()
                .map_err(sim(None))?;
        }
        self.exchange().map_err(sim(Some(t0)))?;
        self.record(t0, sink, rows)?;

        let n = experiment.steps();
        for k in 0..n {
            let t = experiment.time(k);
            let h = experiment.time(k + 1) - t;
            let mut ended: Option<EndedByFmu> = None;
            for inst in &mut self.instances {
                if self.log_calls {
                    eprintln!(
                        "[{}] fmi2DoStep(currentCommunicationPoint={t}, \
                         communicationStepSize={h}, noSetFMUStatePriorToCurrentPoint=true)",
                        inst.name()
                    );
                }
                if let Some(end) = step(inst, t, h).map_err(sim(Some(t)))? {
                    // The earliest end wins when several FMUs end in the same step.
                    if ended.as_ref().is_none_or(|e| end.time < e.time) {
                        ended = Some(end);
                    }
                }
            }
            if let Some(end) = ended {
                // The FMU that ended is in "stepFailed": its inputs may not be set, but
                // its outputs may be read. So no exchange: the last row holds every
                // output after the step and the inputs held over it.
                if end.time > t {
                    self.record(end.time, sink, rows)?;
                }
                progress(k + 1, n);
                self.terminate_all(end.time)?;
                return Ok((k + 1, Some(end)));
            }
            let t_next = experiment.time(k + 1);
            self.exchange().map_err(sim(Some(t_next)))?;
            self.record(t_next, sink, rows)?;
            if k & 0xff == 0xff {
                progress(k + 1, n);
            }
        }
        progress(n, n);
        self.terminate_all(stop)?;
        Ok((n, None))
    }

    fn terminate_all(&mut self, time: f64) -> Result<(), Error> {
        for i in 0..self.instances.len() {
            self.log_simple(i, "fmi2Terminate");
            self.instances[i].terminate().map_err(sim(Some(time)))?;
        }
        Ok(())
    }

    fn log_simple(&self, i: usize, function: &str) {
        if self.log_calls {
            eprintln!("[{}] {function}()", self.instances[i].name());
        }
    }

    /// Sets the bindings, one call per variable (so an FMU's refusal names the setting),
    /// each variable once with its last value.
    fn apply(&mut self, bindings: &[Binding]) -> Result<(), Error> {
        let mut last: HashMap<VarRef, usize> = HashMap::new();
        for (i, b) in bindings.iter().enumerate() {
            last.insert(b.target, i);
        }
        for (i, b) in bindings.iter().enumerate() {
            if last.get(&b.target) != Some(&i) {
                continue;
            }
            let vr = self.vr_of(b);
            let Some(inst) = self.instances.get_mut(b.target.component) else {
                continue;
            };
            if self.log_calls {
                eprintln!("[{}] fmi2Set*(vr=[{vr}], value=[{}])", inst.name(), b.value);
            }
            let result = match &b.value {
                Value::Real(x) => inst.set_real(&[vr], &[*x]),
                Value::Integer(x) => inst.set_integer(&[vr], &[*x]),
                Value::Boolean(x) => inst.set_boolean(&[vr], &[*x]),
                Value::String(s) => inst.set_string(&[vr], &[s.as_str()]),
            };
            result.map_err(|e| Error::Setting {
                origin: b.origin.clone(),
                message: format!("the FMU refused the value {}: {e}", b.value),
            })?;
        }
        Ok(())
    }

    fn vr_of(&self, b: &Binding) -> u32 {
        self.value_references[b.target.component][b.target.variable]
    }

    /// One exchange along every connection, in the order of the algorithm.
    fn exchange(&mut self) -> Result<(), FmiError> {
        match self.algorithm {
            Algorithm::GaussSeidel => {
                for t in &mut self.transfers {
                    get(&self.instances[t.src], t, self.log_calls)?;
                    set(&mut self.instances[t.dst], t, self.log_calls)?;
                }
            }
            Algorithm::Jacobi => {
                for t in &mut self.transfers {
                    get(&self.instances[t.src], t, self.log_calls)?;
                }
                for t in &mut self.transfers {
                    set(&mut self.instances[t.dst], t, self.log_calls)?;
                }
            }
        }
        Ok(())
    }

    /// Reads the recorded columns into the row and hands it to the sink.
    fn record(&mut self, time: f64, sink: &mut dyn RowSink, rows: &mut u64) -> Result<(), Error> {
        self.row[0] = time;
        for g in &mut self.records {
            let inst = &self.instances[g.component];
            if !g.real_vrs.is_empty() {
                match g.real_start {
                    Some(s) => {
                        let end = s + g.real_vrs.len();
                        inst.get_real(&g.real_vrs, &mut self.row[s..end])
                            .map_err(sim(Some(time)))?;
                    }
                    None => {
                        inst.get_real(&g.real_vrs, &mut g.real_buf)
                            .map_err(sim(Some(time)))?;
                        for (&c, &v) in g.real_cols.iter().zip(&g.real_buf) {
                            self.row[c] = v;
                        }
                    }
                }
            }
            if !g.int_vrs.is_empty() {
                inst.get_integer(&g.int_vrs, &mut g.int_buf)
                    .map_err(sim(Some(time)))?;
                for (&c, &v) in g.int_cols.iter().zip(&g.int_buf) {
                    self.row[c] = f64::from(v);
                }
            }
            if !g.bool_vrs.is_empty() {
                inst.get_boolean(&g.bool_vrs, &mut g.bool_buf)
                    .map_err(sim(Some(time)))?;
                for (&c, &v) in g.bool_cols.iter().zip(&g.bool_buf) {
                    self.row[c] = if v { 1.0 } else { 0.0 };
                }
            }
            if !g.str_vrs.is_empty() {
                let values = inst.get_string(&g.str_vrs).map_err(sim(Some(time)))?;
                for (&slot, v) in g.str_slots.iter().zip(values) {
                    self.strings[slot] = v;
                }
            }
        }
        if self.log_calls {
            eprintln!("[master] record t={time}: {:?}", &self.row[1..]);
        }
        let written = if self.string_columns.is_empty() {
            sink.row(&self.row)
        } else {
            for &j in &self.string_columns {
                self.row[j + 1] = f64::NAN;
            }
            sink.row_with_strings(&self.row, &self.strings)
        };
        written.map_err(|e| self.sink_error(e))?;
        *rows += 1;
        Ok(())
    }
}

/// One `fmi2DoStep`. `Ok(Some(..))` when the FMU ended the simulation itself (fmi2Discard
/// and fmi2Terminated = true); fmi2Discard without it stays a failure, and fmi2Pending (an
/// asynchronous step, which this master never asks for) is refused with its reason after
/// fmi2CancelStep.
fn step(inst: &mut Instance, t: f64, h: f64) -> Result<Option<EndedByFmu>, FmiError> {
    match inst.do_step(t, h, true) {
        Ok(Status::Pending) => {
            let _ = inst.cancel_step();
            Err(FmiError {
                instance: inst.name().to_owned(),
                function: "fmi2DoStep",
                kind: fmi2::FmiErrorKind::Status {
                    status: Status::Pending,
                    message: Some(
                        "the FMU started an asynchronous step, but this master calls fmi2DoStep \
                         synchronously (no stepFinished callback) and cannot wait for it; \
                         fmi2CancelStep was called"
                            .to_owned(),
                    ),
                },
            })
        }
        Ok(_) => Ok(None),
        Err(e) if e.status() == Some(Status::Discard) => {
            if inst.get_boolean_status(StatusKind::Terminated) != Ok(true) {
                return Err(e);
            }
            let time = match inst.get_real_status(StatusKind::LastSuccessfulTime) {
                Ok(x) if x.is_finite() && x > t && x <= t + h => x,
                _ => t,
            };
            Ok(Some(EndedByFmu {
                instance: inst.name().to_owned(),
                step_start: t,
                time,
            }))
        }
        Err(e) => Err(e),
    }
}

fn get(inst: &Instance, t: &mut Transfer, log: bool) -> Result<(), FmiError> {
    match t.kind {
        BaseType::Real => {
            inst.get_real(&t.src_vrs, &mut t.real)?;
            if log {
                eprintln!(
                    "[{}] fmi2GetReal(vr={:?}) -> {:?}",
                    inst.name(),
                    t.src_vrs,
                    t.real
                );
            }
        }
        BaseType::Integer => {
            inst.get_integer(&t.src_vrs, &mut t.integer)?;
            if log {
                eprintln!(
                    "[{}] fmi2GetInteger(vr={:?}) -> {:?}",
                    inst.name(),
                    t.src_vrs,
                    t.integer
                );
            }
        }
        BaseType::Boolean => {
            inst.get_boolean(&t.src_vrs, &mut t.boolean)?;
            if log {
                eprintln!(
                    "[{}] fmi2GetBoolean(vr={:?}) -> {:?}",
                    inst.name(),
                    t.src_vrs,
                    t.boolean
                );
            }
        }
        BaseType::String => {}
    }
    Ok(())
}

fn set(inst: &mut Instance, t: &Transfer, log: bool) -> Result<(), FmiError> {
    match t.kind {
        BaseType::Real => {
            if log {
                eprintln!(
                    "[{}] fmi2SetReal(vr={:?}, {:?})",
                    inst.name(),
                    t.dst_vrs,
                    t.real
                );
            }
            inst.set_real(&t.dst_vrs, &t.real)?;
        }
        BaseType::Integer => {
            if log {
                eprintln!(
                    "[{}] fmi2SetInteger(vr={:?}, {:?})",
                    inst.name(),
                    t.dst_vrs,
                    t.integer
                );
            }
            inst.set_integer(&t.dst_vrs, &t.integer)?;
        }
        BaseType::Boolean => {
            if log {
                eprintln!(
                    "[{}] fmi2SetBoolean(vr={:?}, {:?})",
                    inst.name(),
                    t.dst_vrs,
                    t.boolean
                );
            }
            inst.set_boolean(&t.dst_vrs, &t.boolean)?;
        }
        BaseType::String => {}
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn communication_points_are_exact() {
        let e = Experiment::new(0.0, 20.0, 1e-3).expect("valid");
        assert_eq!(e.steps(), 20_000);
        assert!(!e.last_step_is_shorter());
        for k in [0u64, 1, 3, 999, 12_345, 19_999] {
            assert_eq!(e.time(k).to_bits(), (k as f64 * 1e-3).to_bits());
        }
        assert_eq!(e.time(20_000), 20.0);
        // Not a whole number of steps: the last one is shorter and ends on the stop time.
        let e = Experiment::new(0.0, 1.0, 0.3).expect("valid");
        assert_eq!(e.steps(), 4);
        assert!(e.last_step_is_shorter());
        assert_eq!(e.time(3).to_bits(), (3.0f64 * 0.3).to_bits());
        assert_eq!(e.time(4), 1.0);
        // 0.1 s in steps of 0.1/3 is three steps despite rounding.
        assert_eq!(
            Experiment::new(0.0, 0.1, 0.1 / 3.0).expect("valid").steps(),
            3
        );
        // A step longer than the experiment: one short step.
        assert_eq!(Experiment::new(1.0, 1.5, 2.0).expect("valid").steps(), 1);
    }

    #[test]
    fn bad_experiments_are_refused() {
        assert!(Experiment::new(0.0, 1.0, 0.0).is_err());
        assert!(Experiment::new(0.0, 1.0, -1e-3).is_err());
        assert!(Experiment::new(1.0, 1.0, 1e-3).is_err());
        assert!(Experiment::new(0.0, f64::NAN, 1e-3).is_err());
        assert!(Experiment::new(0.0, 1e6, 1e-9).is_err());
    }
}
