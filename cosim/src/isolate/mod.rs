//! Isolation: each FMU instance in a worker process of its own, so that an FMU's crash
//! (a segfault, `abort()`, `exit()`) fails the run it is in, with the instance, the FMI
//! call and the signal named, and nothing else: the master, its CSV and the other runs of
//! a sweep go on.
//!
//! # How
//!
//! [`Options::isolate`](crate::master::Options::isolate) holds a [`WorkerCommand`]: the
//! program (and arguments) that calls [`worker_main`]. This library knows nothing of a
//! command line; a front end passes its own executable with a subcommand that calls
//! `worker_main` first thing (`rise-cosim __worker`). The master then makes each component
//! a [`Slave::Worker`] instead of a [`Slave::Local`]: it spawns the command with one end of
//! a Unix socket pair as the child's standard input (the child's standard output goes to
//! the master's standard error, so an FMU that prints cannot corrupt the protocol), and
//! the worker opens the FMU from the folder the master extracted
//! ([`Fmu::from_unpacked_dir`]), makes the [`Slave`] the master would make in process for
//! the component's interface (FMI 2.0 or 3.0, Co-Simulation, or Model Exchange behind the
//! worker's own [`MeStepper`]) and serves its calls until the master closes the socket. The
//! protocol is thus the version-neutral interface (its calls are named as FMI 2.0's, and so
//! is the call a worker died in).
//!
//! # Protocol ([`wire`])
//!
//! Length-prefixed binary frames. A request is a batch of calls run in order up to the
//! first failure; the reply carries the last call's status and values, or the failing
//! call's [`FmiError`](crate::fmi2::FmiError). `fmi2Set*` calls made by the master's
//! exchange return nothing the master needs at once, so they are deferred and travel with
//! the next call that returns something (a get or `fmi2DoStep`), and cost no round trip
//! of their own.
//!
//! The master registers, once, the value references it reads from an instance after
//! each step: its exchange's outputs and its recorded columns
//! ([`Slave::set_prefetch`]). The worker then reads them at the end of each successful
//! `fmi2DoStep` and of each batch of deferred sets sent between two steps
//! (`wire::op::PREFETCH`), and sends their values in a frame that follows the batch's
//! reply (so a crash in those gets is not taken for a crash in the call before). The
//! proxy serves the master's gets of them from that copy for as long as nothing else has
//! been sent or deferred: any call, a set included (an output may depend on an input
//! directly), makes it stale, and so does a failed step. A get that the copy cannot serve
//! goes to the worker; between two steps it carries a new prefetch. Before a row is
//! recorded, the master sends every worker its deferred sets (with the prefetch) before it
//! waits for any reply, and with the Jacobi algorithm it does the same with `fmi2DoStep`,
//! so the workers run them concurrently (the outcomes are still taken, and a failure
//! reported, in system order; Gauss–Seidel steps one instance after the other). A
//! Gauss–Seidel step of the closed loop thus costs four round trips (each FMU's `fmi2DoStep`, the
//! controller's `u` after its inputs are set, the plant's recorded columns after its input
//! is set), and a Jacobi step two waits, each for two round trips that overlap. Strings
//! are not prefetched. An FMU thus receives the calls it receives in process, in the same
//! order, except that the master's gets of listed values become one get of the whole list
//! per type at the end of a batch; a call trace shows the calls as the FMU receives them.
//! Should one of those gets fail, the FMU is not prefetched from again until fmi2Reset,
//! and the master's own get meets the failure as in process.
//!
//! A Model Exchange component is not prefetched from: a get there may finish a time event
//! left pending at the end of the step ([`crate::me`]), so it must come after the inputs the
//! master sets, as in process.
//!
//! The FMU's log messages and the call trace are sent as they happen, ahead of the
//! reply, and reach the master's [`LogSink`](crate::fmi2::LogSink) and
//! [`CallTrace`](crate::fmi2::CallTrace) in order, so warnings print as they do in
//! process; a message logged just before a crash arrives too.
//!
//! # Death
//!
//! When the socket closes during a call, the master reaps the child and the call fails
//! with [`FmiErrorKind::WorkerDied`](crate::fmi2::FmiErrorKind::WorkerDied), e.g.
//! "instance `x` died in fmi2DoStep: its worker process was killed by signal 11
//! (SIGSEGV)", which the master reports with the time like any failed call; every later
//! call on that instance fails the same way, and [`Master::reset`](crate::master::Master::reset)
//! replaces it with a new worker. The worker dies with the master: it exits at the end of
//! its standard input, and on Linux the kernel kills it when the thread that spawned it
//! ends (`PR_SET_PDEATHSIG`). It runs in a process group of its own, so a Ctrl-C at the
//! terminal reaches the master only, which then ends its workers in order.
//!
//! # Limits
//!
//! The master still loads each binary itself (to read nothing but what
//! [`System::load`](crate::System::load) needs); its initialisers run in both processes.
//! FMU states (`fmi2GetFMUstate`…) are not served: the master does not use them. Each
//! worker has its own copy of the library, so an `fmi2Fatal` poisons that instance only.

mod proxy;
mod server;
pub(crate) mod wire;

use std::ffi::OsString;
use std::path::PathBuf;

use crate::component::Interface;
use crate::error::Error;
use crate::fmi2::{CallTrace, FmiError, Instance, LogSink, Status, StatusKind};
use crate::fmu::{FmiVersion, Fmu};
use crate::me::MeStepper;

pub use proxy::WorkerInstance;

/// The program that serves one FMU instance: it must call [`worker_main`] and exit with
/// its code.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WorkerCommand {
    /// The executable.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<OsString>,
}

impl WorkerCommand {
    /// `program args…`.
    pub fn new(
        program: impl Into<PathBuf>,
        args: impl IntoIterator<Item = impl Into<OsString>>,
    ) -> WorkerCommand {
        WorkerCommand {
            program: program.into(),
            args: args.into_iter().map(Into::into).collect(),
        }
    }
}

/// Serves one FMU instance to the master on standard input (a Unix socket the master
/// made), until the master closes it. Returns the process's exit code: 0 after the master
/// closed the connection, 1 if the connection broke or carried something else (printed on
/// standard error). Call it before anything else in the worker process, and exit with it.
pub fn worker_main() -> i32 {
    crate::os::die_with_parent();
    server::serve()
}

/// A component the master drives, whatever runs it: the version-neutral instance interface
/// of the master and its plan (values in and out, a communication step, termination). The
/// methods are [`Instance`]'s; for a worker the `fmi2Set*` calls are deferred until the
/// next call that returns something, or [`Slave::flush`]; a Model Exchange FMU is stepped
/// by the master's own integrator ([`MeStepper`]). An FMI 3.0 binding is one more variant
/// ([`Slave::Fmi3`], Co-Simulation), and one more implementation of
/// [`crate::me::ModelExchange`] behind [`Slave::Me`] (Model Exchange): both present the
/// FMU's FMI 2.0-shaped scalars ([`crate::flat`]).
// One per component, made once and never moved in the loop: the size of the worker variant
// costs nothing, and boxing it would add an indirection to every call of an isolated run.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Slave {
    /// An FMI 2.0 Co-Simulation `fmi2Instantiate` in this process.
    Local(Instance),
    /// In a worker process ([`worker_main`]).
    Worker(WorkerInstance),
    /// An FMI 3.0 Co-Simulation `fmi3InstantiateCoSimulation` in this process.
    Fmi3(Box<crate::fmi3::Instance>),
    /// A Model Exchange FMU integrated by the master over each communication step.
    Me(Box<MeStepper>),
}

/// The calls whose `Instance` methods take `&mut self` and the same arguments.
macro_rules! forward {
    ($( $(#[$doc:meta])* $name:ident ( $($arg:ident : $ty:ty),* ) -> $ret:ty; )*) => {
        $(
            $(#[$doc])*
            #[inline(always)]
            pub fn $name(&mut self $(, $arg: $ty)*) -> $ret {
                match self {
                    Slave::Local(i) => i.$name($($arg),*),
                    Slave::Worker(w) => w.$name($($arg),*),
                    Slave::Fmi3(i) => i.$name($($arg),*),
                    Slave::Me(m) => m.$name($($arg),*),
                }
            }
        )*
    };
}

impl Slave {
    /// Instantiates `fmu` as `name` with its default interface
    /// ([`Fmu::default_interface`]), as [`Slave::instantiate_as`].
    pub fn instantiate(
        fmu: &Fmu,
        name: &str,
        logging_on: bool,
        log_sink: LogSink,
        trace: Option<CallTrace>,
        isolate: Option<&WorkerCommand>,
    ) -> Result<Slave, Error> {
        Self::instantiate_as(
            fmu,
            fmu.default_interface(),
            name,
            logging_on,
            log_sink,
            trace,
            isolate,
        )
    }

    /// Instantiates `fmu` as `name` for `interface`, in this process or, with `isolate`, in
    /// a worker process started with that command, which makes the same [`Slave`] there
    /// (FMI 2.0 or 3.0, Co-Simulation or Model Exchange behind its [`MeStepper`]) and
    /// serves its calls ([`Slave::Worker`]). `trace` traces every call
    /// ([`Instance::set_call_trace`]).
    pub fn instantiate_as(
        fmu: &Fmu,
        interface: Interface,
        name: &str,
        logging_on: bool,
        log_sink: LogSink,
        trace: Option<CallTrace>,
        isolate: Option<&WorkerCommand>,
    ) -> Result<Slave, Error> {
        if let Some(command) = isolate {
            return Ok(Slave::Worker(WorkerInstance::spawn(
                command, fmu, interface, name, logging_on, log_sink, trace,
            )?));
        }
        let me = |inst: Box<dyn crate::me::ModelExchange>| {
            let md = fmu.model_description();
            let states = md.model_structure.derivatives.len();
            let indicators = md.number_of_event_indicators.unwrap_or(0) as usize;
            Slave::Me(Box::new(MeStepper::new(inst, states, indicators)))
        };
        if fmu.fmi_version() == FmiVersion::Fmi3 {
            let mut inst = fmu.instantiate3(interface, name, logging_on, log_sink)?;
            inst.set_call_trace(trace);
            return Ok(match interface {
                Interface::ModelExchange => me(Box::new(inst)),
                Interface::CoSimulation => Slave::Fmi3(Box::new(inst)),
            });
        }
        let mut inst = fmu.instantiate_as(interface, name, logging_on, log_sink)?;
        inst.set_call_trace(trace);
        Ok(match interface {
            Interface::ModelExchange => me(Box::new(inst)),
            Interface::CoSimulation => Slave::Local(inst),
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        match self {
            Slave::Local(i) => i.name(),
            Slave::Worker(w) => w.name(),
            Slave::Fmi3(i) => i.name(),
            Slave::Me(m) => m.name(),
        }
    }

    /// Sends the deferred calls of a worker and waits for their outcome (nothing to do in
    /// process).
    #[inline]
    pub fn flush(&mut self) -> Result<(), FmiError> {
        match self {
            Slave::Local(_) | Slave::Fmi3(_) | Slave::Me(_) => Ok(()),
            Slave::Worker(w) => w.flush(),
        }
    }

    /// The value references of each type the master reads after every `fmi2DoStep`, so
    /// that a worker sends their values with its reply
    /// ([`WorkerInstance::set_prefetch`]); nothing to do in process.
    pub fn set_prefetch(&mut self, reals: &[u32], integers: &[u32], booleans: &[u32]) {
        if let Slave::Worker(w) = self {
            w.set_prefetch(reals, integers, booleans);
        }
    }

    forward! {
        /// `fmi2SetupExperiment`; `None` means "not defined".
        setup_experiment(tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> Result<Status, FmiError>;
        /// `fmi2EnterInitializationMode`.
        enter_initialization_mode() -> Result<Status, FmiError>;
        /// `fmi2ExitInitializationMode`.
        exit_initialization_mode() -> Result<Status, FmiError>;
        /// `fmi2Terminate`.
        terminate() -> Result<Status, FmiError>;
        /// `fmi2Reset`.
        reset() -> Result<Status, FmiError>;
        /// `fmi2CancelStep`.
        cancel_step() -> Result<Status, FmiError>;
        /// `fmi2DoStep`.
        do_step(current_time: f64, step_size: f64, no_set_fmu_state_prior: bool) -> Result<Status, FmiError>;
        /// `fmi2SetReal`.
        set_real(vrs: &[u32], values: &[f64]) -> Result<Status, FmiError>;
        /// `fmi2SetInteger`.
        set_integer(vrs: &[u32], values: &[i32]) -> Result<Status, FmiError>;
        /// `fmi2SetBoolean`.
        set_boolean(vrs: &[u32], values: &[bool]) -> Result<Status, FmiError>;
        /// `fmi2GetReal` into `values`.
        get_real(vrs: &[u32], values: &mut [f64]) -> Result<Status, FmiError>;
        /// `fmi2GetInteger` into `values`.
        get_integer(vrs: &[u32], values: &mut [i32]) -> Result<Status, FmiError>;
        /// `fmi2GetBoolean` into `values`.
        get_boolean(vrs: &[u32], values: &mut [bool]) -> Result<Status, FmiError>;
        /// `fmi2GetString`.
        get_string(vrs: &[u32]) -> Result<Vec<String>, FmiError>;
        /// `fmi2GetBooleanStatus`.
        get_boolean_status(kind: StatusKind) -> Result<bool, FmiError>;
        /// `fmi2GetRealStatus`.
        get_real_status(kind: StatusKind) -> Result<f64, FmiError>;
    }

    /// `fmi2SetString`.
    #[inline]
    pub fn set_string<S: AsRef<str>>(
        &mut self,
        vrs: &[u32],
        values: &[S],
    ) -> Result<Status, FmiError> {
        match self {
            Slave::Local(i) => i.set_string(vrs, values),
            Slave::Worker(w) => w.set_string(vrs, values),
            Slave::Fmi3(i) => i.set_string(vrs, values),
            Slave::Me(m) => m.set_string(vrs, values),
        }
    }
}
