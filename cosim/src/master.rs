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
//! Instantiate every component (for the interface [`Options::interfaces`] picks:
//! Co-Simulation where offered; a Model Exchange component is stepped by
//! [`crate::me::MeStepper`], the same way from here); `fmi2SetupExperiment(start, stop)` with
//! the tolerance defined as fmpy defines it: [`Options::tolerance`] when given, else the
//! FMU's own `DefaultExperiment/@tolerance`, else undefined (the FMU's own default applies);
//! set parameter values in the order SSP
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
//! With [`Options::isolate`] every instance runs in a worker process ([`crate::isolate`]):
//! an FMU that crashes (a signal, `abort()`, `exit()`) then fails its call in the same way,
//! with [`fmi2::FmiErrorKind::WorkerDied`] naming the signal, and the rows so far are kept
//! as for any failure.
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
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::component::{Interface, InterfaceChoice};
use crate::error::Error;
use crate::fmi2::{self, CallTrace, FmiError, LogSink, Status, StatusKind};
use crate::input::{InputKind, InputTable};
use crate::isolate::{Slave, WorkerCommand};
pub use crate::order::dependency_levels;
use crate::plan::{self, Prefetch, RecordGroup, Transfer};
use crate::results::{RowSink, Shortest};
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
        let (t0, t1, h) = (
            Shortest(start_time),
            Shortest(stop_time),
            Shortest(step_size),
        );
        if !start_time.is_finite() || !stop_time.is_finite() || !step_size.is_finite() {
            return fail(format!(
                "start time {t0}, stop time {t1} and step {h} must be finite"
            ));
        }
        if step_size <= 0.0 {
            return fail(format!("the step size must be positive, not {h}"));
        }
        if stop_time <= start_time {
            return fail(format!(
                "the stop time ({t1}) must be after the start time ({t0})"
            ));
        }
        let ratio = (stop_time - start_time) / step_size;
        if !ratio.is_finite() || ratio > MAX_STEPS {
            return fail(format!(
                "{} steps of {h} s from {t0} to {t1} are too many (at most {MAX_STEPS:e})",
                Shortest(ratio)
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
    /// Where to trace every FMI call the master makes, with its arguments, status and
    /// values (e.g. [`fmi2::stderr_trace`]); `None`: no trace.
    pub call_trace: Option<CallTrace>,
    /// `loggingOn` for `fmi2Instantiate` (the FMU's own debug messages).
    pub fmu_logging: bool,
    /// Where the FMUs' log messages go.
    pub log_sink: LogSink,
    /// Run each instance in a worker process started with this command
    /// ([`crate::isolate`]), so that an FMU's crash fails the run instead of the process;
    /// `None`: in this process.
    pub isolate: Option<WorkerCommand>,
    /// The interface of each component (default: Co-Simulation where offered).
    pub interfaces: InterfaceChoice,
    /// The tolerance passed to every FMU's `fmi2SetupExperiment` (and the integrator's
    /// rtol = atol for Model Exchange components); `None`: each FMU's
    /// `DefaultExperiment/@tolerance`, if it has one.
    pub tolerance: Option<f64>,
    /// Time series for inputs ([`crate::input`]), set in Initialization Mode and before
    /// every step.
    pub input: Option<Arc<InputTable>>,
}

impl std::fmt::Debug for Options {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Options")
            .field("algorithm", &self.algorithm)
            .field("call_trace", &self.call_trace.is_some())
            .field("fmu_logging", &self.fmu_logging)
            .field("isolate", &self.isolate)
            .field("interfaces", &self.interfaces)
            .field("tolerance", &self.tolerance)
            .field(
                "input",
                &self.input.as_ref().map(|i| i.file().to_path_buf()),
            )
            .finish_non_exhaustive()
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            algorithm: Algorithm::GaussSeidel,
            call_trace: None,
            fmu_logging: false,
            log_sink: fmi2::stderr_sink(),
            isolate: None,
            interfaces: InterfaceChoice::default(),
            tolerance: None,
            input: None,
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

/// A master ready to run one experiment on instantiated components.
pub struct Master {
    instances: Vec<Slave>,
    /// Per component: the interface it runs.
    interfaces: Vec<Interface>,
    /// Per component: the tolerance of its `fmi2SetupExperiment`.
    tolerances: Vec<Option<f64>>,
    /// The input file's series, if any.
    input: Option<Arc<InputTable>>,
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
    /// `loggingOn`, the sink and the call trace of the instances, for those
    /// [`Master::reset`] makes anew.
    fmu_logging: bool,
    log_sink: LogSink,
    call_trace: Option<CallTrace>,
    isolate: Option<WorkerCommand>,
    algebraic_loop: Option<Vec<String>>,
    system_file: PathBuf,
    /// Per component, the value reference of each model variable (for bindings).
    value_references: Vec<Vec<u32>>,
    /// When set, the run stops at the next communication point ([`Master::set_stop_flag`]).
    stop: Option<Arc<AtomicBool>>,
    /// Per component, what its worker prefetches after each step.
    prefetch: Vec<Prefetch>,
    /// The instances run in worker processes ([`Options::isolate`]).
    workers: bool,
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
        let (levels, algebraic_loop) = match dependency_levels(system) {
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
        let mut transfers = plan::transfers(system, &levels);
        let (mut records, names, string_columns) = plan::records(system, columns);
        plan::share_transfers(
            system,
            columns,
            &mut records,
            &mut transfers,
            options.algorithm == Algorithm::Jacobi,
        );
        let mut row = vec![0.0; names.len() + 1];
        for &j in &string_columns {
            row[j + 1] = f64::NAN;
        }
        let prefetch = plan::prefetch(system.components().len(), &transfers, &records);
        let interfaces = system.interfaces(&options.interfaces)?;
        let tolerances = system
            .components()
            .iter()
            .map(|c| {
                options.tolerance.or_else(|| {
                    c.model()
                        .default_experiment
                        .as_ref()
                        .and_then(|d| d.tolerance)
                })
            })
            .collect();
        let mut instances = Vec::with_capacity(system.components().len());
        for ((c, p), interface) in system.components().iter().zip(&prefetch).zip(&interfaces) {
            let mut inst = Slave::instantiate_as(
                &c.fmu,
                *interface,
                &c.name,
                options.fmu_logging,
                options.log_sink.clone(),
                options.call_trace.clone(),
                options.isolate.as_ref(),
            )?;
            inst.set_prefetch(&p.reals, &p.integers, &p.booleans);
            instances.push(inst);
        }
        Ok(Master {
            instances,
            variable_steps: system
                .components()
                .iter()
                .zip(&interfaces)
                .map(|(c, interface)| match interface {
                    Interface::ModelExchange => true,
                    Interface::CoSimulation => c
                        .fmu
                        .co_simulation()
                        .is_some_and(|cs| cs.can_handle_variable_communication_step_size),
                })
                .collect(),
            interfaces,
            tolerances,
            input: options.input.clone(),
            transfers,
            records,
            row,
            columns: names,
            strings: vec![String::new(); string_columns.len()],
            string_columns,
            algorithm: options.algorithm,
            fmu_logging: options.fmu_logging,
            log_sink: options.log_sink.clone(),
            call_trace: options.call_trace.clone(),
            isolate: options.isolate.clone(),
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
            stop: None,
            prefetch,
            workers: options.isolate.is_some(),
        })
    }

    /// A cancellation handle: once `flag` is true, the run stops at the next communication
    /// point (one relaxed load per step), terminates every instance and returns
    /// [`Error::Stopped`], the rows up to that point handed to the sink. The flag knows
    /// nothing of signals; a front end sets it from its SIGINT/SIGTERM handler.
    pub fn set_stop_flag(&mut self, flag: Option<Arc<AtomicBool>>) {
        self.stop = flag;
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
            if inst.reset().is_err() {
                // The new instance is made first: should that fail, the old one stays.
                *inst = Slave::instantiate_as(
                    &component.fmu,
                    self.interfaces[i],
                    &component.name,
                    self.fmu_logging,
                    self.log_sink.clone(),
                    self.call_trace.clone(),
                    self.isolate.as_ref(),
                )?;
                if let Some(p) = self.prefetch.get(i) {
                    inst.set_prefetch(&p.reals, &p.integers, &p.booleans);
                }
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

    /// The standard's co-simulation algorithm (FMI 2.0, section 4.2.1) over the plan.
    fn run_inner(
        &mut self,
        experiment: &Experiment,
        bindings: &[Binding],
        sink: &mut dyn RowSink,
        progress: &mut dyn FnMut(u64, u64),
        rows: &mut u64,
    ) -> Result<(u64, Option<EndedByFmu>), Error> {
        self.check_step_sizes(experiment)?;
        self.initialize(experiment, bindings)?;
        self.record(experiment.start_time(), true, sink, rows)?;
        let n = experiment.steps();
        let mut t_next = experiment.time(0);
        for k in 0..n {
            // The same values as `experiment.time(k)` and `experiment.time(k + 1)`.
            let t = t_next;
            t_next = experiment.time(k + 1);
            if self
                .stop
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed))
            {
                progress(k, n);
                self.terminate_all(t)?;
                return Err(Error::Stopped { time: t });
            }
            self.apply_inputs(t, true).map_err(sim(Some(t)))?;
            if let Some(end) = self.step_all(t, t_next - t)? {
                // The FMU that ended is in "stepFailed": its inputs may not be set, but
                // its outputs may be read. So no exchange: the last row holds every
                // output after the step and the inputs held over it.
                if end.time > t {
                    self.record(end.time, false, sink, rows)?;
                }
                progress(k + 1, n);
                self.terminate_all(end.time)?;
                return Ok((k + 1, Some(end)));
            }
            self.exchange().map_err(sim(Some(t_next)))?;
            if self.workers {
                self.flush_workers().map_err(sim(Some(t_next)))?;
            }
            self.record(t_next, true, sink, rows)?;
            if k & 0xff == 0xff {
                progress(k + 1, n);
            }
        }
        progress(n, n);
        self.terminate_all(experiment.stop_time())?;
        Ok((n, None))
    }

    /// A shorter last step needs every FMU to accept variable step sizes.
    fn check_step_sizes(&self, experiment: &Experiment) -> Result<(), Error> {
        match self.variable_steps.iter().position(|ok| !ok) {
            Some(i) if experiment.last_step_is_shorter() => Err(Error::Experiment {
                message: format!(
                    "instance `{}` cannot handle a variable communication step size, but \
                     {} s from {} to {} is not a whole number of {} s steps",
                    self.instances[i].name(),
                    Shortest(experiment.stop_time() - experiment.start_time()),
                    Shortest(experiment.start_time()),
                    Shortest(experiment.stop_time()),
                    Shortest(experiment.step_size())
                ),
            }),
            _ => Ok(()),
        }
    }

    /// Set-up, parameters, one exchange in Initialization Mode so that every component
    /// leaves it with consistent inputs, then the exchange at the start time.
    fn initialize(&mut self, experiment: &Experiment, bindings: &[Binding]) -> Result<(), Error> {
        let (t0, stop) = (experiment.start_time(), experiment.stop_time());
        for (inst, tolerance) in self.instances.iter_mut().zip(&self.tolerances) {
            inst.setup_experiment(*tolerance, t0, Some(stop))
                .map_err(sim(None))?;
        }
        self.apply(bindings)?;
        for inst in &mut self.instances {
            inst.enter_initialization_mode().map_err(sim(None))?;
        }
        self.apply_inputs(t0, false).map_err(sim(None))?;
        self.exchange().map_err(sim(None))?;
        for inst in &mut self.instances {
            inst.exit_initialization_mode().map_err(sim(None))?;
        }
        self.exchange().map_err(sim(Some(t0)))
    }

    /// `fmi2DoStep` of every component from `t` over `h`, in system order; `Some` when an
    /// FMU ended the simulation (the earliest end when several did).
    fn step_all(&mut self, t: f64, h: f64) -> Result<Option<EndedByFmu>, Error> {
        if self.workers && self.algorithm == Algorithm::Jacobi {
            return self.step_all_concurrently(t, h);
        }
        let mut ended: Option<EndedByFmu> = None;
        for inst in &mut self.instances {
            if let Some(end) = step(inst, t, h).map_err(sim(Some(t)))?
                && ended.as_ref().is_none_or(|e| end.time < e.time)
            {
                ended = Some(end);
            }
        }
        Ok(ended)
    }

    /// [`Master::step_all`] for Jacobi with workers: every worker is sent its
    /// `fmi2DoStep` before any reply is awaited, so they step at the same time (the
    /// components' steps depend on nothing but their own inputs, set before). The
    /// outcomes are then taken in system order, and the first failure is reported, as
    /// in sequence; every reply is read even so, so that no worker is left with one
    /// pending.
    fn step_all_concurrently(&mut self, t: f64, h: f64) -> Result<Option<EndedByFmu>, Error> {
        for inst in &mut self.instances {
            if let Slave::Worker(w) = inst {
                w.start_do_step(t, h, true);
            }
        }
        let mut ended: Option<EndedByFmu> = None;
        let mut failure: Option<FmiError> = None;
        for inst in &mut self.instances {
            let outcome = match inst {
                Slave::Worker(w) => {
                    let status = w.finish_do_step();
                    if failure.is_some() {
                        continue;
                    }
                    status
                }
                // An instance in process steps in its turn, unless one before it failed.
                Slave::Local(_) | Slave::Fmi3(_) | Slave::Me(_) if failure.is_some() => continue,
                Slave::Local(i) => i.do_step(t, h, true),
                Slave::Fmi3(i) => i.do_step(t, h, true),
                Slave::Me(m) => m.do_step(t, h, true),
            };
            match step_outcome(inst, t, h, outcome) {
                Ok(Some(end)) if ended.as_ref().is_none_or(|e| end.time < e.time) => {
                    ended = Some(end);
                }
                Ok(_) => {}
                Err(e) => failure = Some(e),
            }
        }
        match failure {
            Some(e) => Err(sim(Some(t))(e)),
            None => Ok(ended),
        }
    }

    /// Sends every worker's deferred sets (with a prefetch of what is read next) before
    /// waiting for any of them, so that the workers run them at the same time; the first
    /// failure in system order is reported, after every reply is read.
    fn flush_workers(&mut self) -> Result<(), FmiError> {
        for inst in &mut self.instances {
            if let Slave::Worker(w) = inst {
                w.start_flush();
            }
        }
        let mut failure = None;
        for inst in &mut self.instances {
            if let Slave::Worker(w) = inst
                && let Err(e) = w.finish_flush()
            {
                failure.get_or_insert(e);
            }
        }
        failure.map_or(Ok(()), Err)
    }

    /// Sets the input file's values at `t` (fmpy's `Input.apply`): one call per column.
    #[inline]
    fn apply_inputs(&mut self, t: f64, after_event: bool) -> Result<(), FmiError> {
        // Tested before the clone: an Arc's clone and drop are two locked instructions,
        // at every step of a run without an input file.
        let Some(input) = &self.input else {
            return Ok(());
        };
        let input = Arc::clone(input);
        for (c, column) in input.columns().iter().enumerate() {
            let v = input.value(c, t, after_event);
            let inst = &mut self.instances[column.target.component];
            let vr = [column.value_reference];
            match column.kind {
                InputKind::Continuous | InputKind::DiscreteReal => inst.set_real(&vr, &[v]),
                InputKind::Integer => inst.set_integer(&vr, &[v as i32]),
                InputKind::Boolean => inst.set_boolean(&vr, &[v != 0.0]),
            }?;
        }
        Ok(())
    }

    fn terminate_all(&mut self, time: f64) -> Result<(), Error> {
        for inst in &mut self.instances {
            inst.terminate().map_err(sim(Some(time)))?;
        }
        Ok(())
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
            let result = match &b.value {
                Value::Real(x) => inst.set_real(&[vr], &[*x]),
                Value::Integer(x) => inst.set_integer(&[vr], &[*x]),
                Value::Boolean(x) => inst.set_boolean(&[vr], &[*x]),
                Value::String(s) => inst.set_string(&[vr], &[s.as_str()]),
            }
            // A worker defers sets: wait for this one, so a refusal names its setting.
            .and_then(|_| inst.flush());
            result.map_err(|e| match e.kind {
                // Not a refusal: the FMU crashed.
                fmi2::FmiErrorKind::WorkerDied { .. } => Error::Simulation {
                    time: None,
                    source: e,
                },
                _ => Error::Setting {
                    origin: b.origin.clone(),
                    message: format!("the FMU refused the value {}: {e}", b.value),
                },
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
                    t.get(&mut self.instances)?;
                    t.set(&mut self.instances)?;
                }
            }
            Algorithm::Jacobi => {
                for t in &mut self.transfers {
                    t.get(&mut self.instances)?;
                }
                for t in &self.transfers {
                    t.set(&mut self.instances)?;
                }
            }
        }
        Ok(())
    }

    /// Reads the recorded columns into the row and hands it to the sink; `after_exchange`:
    /// right after [`Master::exchange`], whose buffers then hold the values it read.
    fn record(
        &mut self,
        time: f64,
        after_exchange: bool,
        sink: &mut dyn RowSink,
        rows: &mut u64,
    ) -> Result<(), Error> {
        self.row[0] = time;
        for g in &mut self.records {
            g.read(
                &mut self.instances,
                &self.transfers,
                after_exchange,
                &mut self.row,
                &mut self.strings,
            )
            .map_err(sim(Some(time)))?;
        }
        let written = if self.string_columns.is_empty() {
            sink.row(&self.row)
        } else {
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
#[inline(always)]
fn step(inst: &mut Slave, t: f64, h: f64) -> Result<Option<EndedByFmu>, FmiError> {
    match inst.do_step(t, h, true) {
        // The usual outcome, without the call below.
        Ok(Status::Ok | Status::Warning) => Ok(None),
        outcome => step_outcome(inst, t, h, outcome),
    }
}

/// [`step`] after `fmi2DoStep` returned `outcome`.
fn step_outcome(
    inst: &mut Slave,
    t: f64,
    h: f64,
    outcome: Result<Status, FmiError>,
) -> Result<Option<EndedByFmu>, FmiError> {
    match outcome {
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
