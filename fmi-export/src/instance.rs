//! One FMU instance: the FMI 2.0 Co-Simulation state machine, the variable
//! store and logging, in safe Rust. The C ABI in [`crate::ffi`] only converts
//! pointers into slices and calls these methods.

use crate::decl::Num;
use crate::model::{Experiment, Interface, Model, Values};
use crate::resources::resource_path;
use crate::snapshot::Snapshot;
use crate::table::{Access, LOG_CATEGORIES, SetPhase, VarType};
use std::path::{Path, PathBuf};

/// fmi2Status.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// The states of the FMI 2.0 Co-Simulation state machine (bit masks, so a
/// function's set of legal states is one `u32`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MachineState {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepFailed = 1 << 3,
    StepCanceled = 1 << 4,
    Terminated = 1 << 5,
    Error = 1 << 6,
    Fatal = 1 << 7,
    /// Model Exchange: Event Mode (also right after initialisation).
    EventMode = 1 << 8,
    /// Model Exchange: Continuous-Time Mode, where the master integrates.
    ContinuousTimeMode = 1 << 9,
    /// FMI 3.0 Configuration Mode: only structural parameters may be set.
    ConfigurationMode = 1 << 10,
}

impl MachineState {
    /// The state's byte in a serialised FMU state: the mask bit of the eight Co-Simulation
    /// states (so states saved before Model Exchange existed read the same), 3 and 5 for
    /// Event and Continuous-Time Mode (bytes no mask bit uses).
    pub(crate) fn code(self) -> u8 {
        match self {
            MachineState::EventMode => 3,
            MachineState::ContinuousTimeMode => 5,
            // Never saved (no FMU state in Configuration Mode), so never read back.
            MachineState::ConfigurationMode => 6,
            s => s as u32 as u8,
        }
    }

    pub(crate) fn from_code(code: u8) -> Option<Self> {
        use MachineState::*;
        [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
            Fatal,
            EventMode,
            ContinuousTimeMode,
        ]
        .into_iter()
        .find(|s| s.code() == code)
    }
}

/// Which calls are legal in which state: the standards' tables (FMI 2.0.4 sections 3.2.3
/// and 4.2.4, FMI 3.0 section 3.2 and 4.2), as the Reference FMUs and the Compliance Checker
/// read them. One table serves both versions and both interfaces: a state of the other
/// interface never occurs in an instance (Co-Simulation never enters Event Mode, Model
/// Exchange never Step Complete), so the union is exact for each.
pub mod mask {
    use super::MachineState::*;
    const ANY_ALIVE: u32 = Instantiated as u32
        | InitializationMode as u32
        | StepComplete as u32
        | StepFailed as u32
        | StepCanceled as u32
        | Terminated as u32
        | Error as u32
        | EventMode as u32
        | ContinuousTimeMode as u32;
    pub const SET_DEBUG_LOGGING: u32 = ANY_ALIVE | ConfigurationMode as u32;
    pub const FREE_INSTANCE: u32 = ANY_ALIVE | ConfigurationMode as u32;
    pub const RESET: u32 = ANY_ALIVE | ConfigurationMode as u32;
    pub const FMU_STATE: u32 = ANY_ALIVE;
    // FMI 3.0 structural parameters (fixed: no Reconfiguration Mode).
    pub const ENTER_CONFIGURATION_MODE: u32 = Instantiated as u32;
    pub const EXIT_CONFIGURATION_MODE: u32 = ConfigurationMode as u32;
    pub const SET_STRUCTURAL: u32 = Instantiated as u32 | ConfigurationMode as u32;
    pub const GET_STRUCTURAL: u32 = GET | Instantiated as u32 | ConfigurationMode as u32;
    pub const SETUP_EXPERIMENT: u32 = Instantiated as u32;
    pub const ENTER_INITIALIZATION_MODE: u32 = Instantiated as u32;
    pub const EXIT_INITIALIZATION_MODE: u32 = InitializationMode as u32;
    pub const TERMINATE: u32 =
        StepComplete as u32 | StepFailed as u32 | EventMode as u32 | ContinuousTimeMode as u32;
    pub const GET: u32 = InitializationMode as u32
        | StepComplete as u32
        | StepFailed as u32
        | StepCanceled as u32
        | Terminated as u32
        | Error as u32
        | EventMode as u32
        | ContinuousTimeMode as u32;
    pub const SET: u32 = Instantiated as u32
        | InitializationMode as u32
        | StepComplete as u32
        | EventMode as u32
        | ContinuousTimeMode as u32;
    // Model Exchange.
    pub const ENTER_EVENT_MODE: u32 = EventMode as u32 | ContinuousTimeMode as u32;
    pub const NEW_DISCRETE_STATES: u32 = EventMode as u32;
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = EventMode as u32;
    pub const COMPLETED_INTEGRATOR_STEP: u32 = ContinuousTimeMode as u32;
    pub const SET_TIME: u32 = EventMode as u32 | ContinuousTimeMode as u32;
    pub const SET_CONTINUOUS_STATES: u32 = ContinuousTimeMode as u32;
    pub const GET_CONTINUOUS: u32 = InitializationMode as u32
        | EventMode as u32
        | ContinuousTimeMode as u32
        | Terminated as u32
        | Error as u32;
    pub const SET_REAL_INPUT_DERIVATIVES: u32 = SET;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 = StepComplete as u32
        | StepFailed as u32
        | StepCanceled as u32
        | Terminated as u32
        | Error as u32;
    pub const GET_DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const DO_STEP: u32 = StepComplete as u32;
    /// Only legal while an asynchronous step is pending, which never happens here.
    pub const CANCEL_STEP: u32 = 0;
    pub const GET_STATUS: u32 = StepComplete as u32 | StepFailed as u32 | Terminated as u32;
}

/// Which standard's C API an instance serves (for the names in its messages).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

/// What fmi2NewDiscreteStates / fmi3UpdateDiscreteStates report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time: Option<f64>,
}

/// The value reference of FMI 3.0's independent variable `time`, outside the table's range
/// so that no variable's value reference moves.
pub const TIME_VR: u32 = 1_000_000_000;

/// Where log messages go: the master's logger callback, or a test's collector.
pub trait LogSink: Send {
    fn log(&self, instance_name: &str, status: Status, category: &str, message: &str);
}

/// An FMU instance of model `M`.
pub struct Instance<M: Model> {
    pub(crate) name: String,
    sink: Box<dyn LogSink>,
    logging_on: bool,
    /// Enabled categories, parallel to [`LOG_CATEGORIES`].
    categories: [bool; LOG_CATEGORIES.len()],
    pub(crate) state: MachineState,
    pub(crate) experiment: Experiment,
    pub(crate) time: f64,
    pub(crate) values: Values,
    pub(crate) model: M,
    /// Outputs are stale: inputs, parameters or the internal state changed.
    pub(crate) dirty: bool,
    /// The unzipped FMU's `resources` folder, from fmi2Instantiate's fmuResourceLocation.
    resource_dir: Option<PathBuf>,
    pub(crate) interface: Interface,
    pub(crate) version: Version,
    /// Reused buffers (no allocation in steady state): the derivatives, and an FMI 3.0
    /// set's element value references and values.
    dx: Vec<f64>,
    scratch_vrs: Vec<u32>,
    scratch_values: Vec<f64>,
}

/// The base type a get/set function serves.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Want {
    Real,
    /// FMI 2.0 Integer: Integer and Enumeration variables.
    Integer,
    Boolean,
    /// FMI 3.0 Int32: Integer variables only.
    Int32,
    /// FMI 3.0 Int64: Enumeration variables (FMI 3.0 accesses them as Int64).
    Int64,
}

impl Want {
    fn name(self, version: Version) -> &'static str {
        match (self, version) {
            (Want::Real, Version::Fmi2) => "Real",
            (Want::Real, Version::Fmi3) => "Float64",
            (Want::Integer, _) => "Integer",
            (Want::Boolean, _) => "Boolean",
            (Want::Int32, _) => "Int32",
            (Want::Int64, _) => "Int64 (Enumeration)",
        }
    }

    #[inline]
    fn accepts(self, access: Access) -> bool {
        match self {
            Want::Real => access.kind() == Access::REAL,
            Want::Integer => matches!(access.kind(), Access::INTEGER | Access::ENUMERATION),
            Want::Boolean => access.kind() == Access::BOOLEAN,
            Want::Int32 => access.kind() == Access::INTEGER,
            Want::Int64 => access.kind() == Access::ENUMERATION,
        }
    }
}

impl<M: Model> Instance<M> {
    /// An FMI 2.0 Co-Simulation instance.
    pub fn new(name: &str, sink: Box<dyn LogSink>, logging_on: bool) -> Self {
        Self::with_interface(
            name,
            sink,
            logging_on,
            Interface::CoSimulation,
            Version::Fmi2,
        )
    }

    /// An instance of either interface, for either version's C API.
    pub fn with_interface(
        name: &str,
        sink: Box<dyn LogSink>,
        logging_on: bool,
        interface: Interface,
        version: Version,
    ) -> Self {
        let model = M::new();
        let info = model.table();
        Instance {
            name: name.to_string(),
            sink,
            logging_on,
            categories: [true; LOG_CATEGORIES.len()],
            state: MachineState::Instantiated,
            experiment: Experiment::default(),
            time: 0.0,
            values: Values::from_start(info),
            model,
            dirty: true,
            resource_dir: None,
            interface,
            version,
            dx: vec![0.0; info.n_states()],
            scratch_vrs: Vec::new(),
            scratch_values: Vec::new(),
        }
    }

    /// The function's name in this instance's version: `f2` or `f3`.
    #[inline]
    pub(crate) fn fname(&self, f2: &'static str, f3: &'static str) -> &'static str {
        match self.version {
            Version::Fmi2 => f2,
            Version::Fmi3 => f3,
        }
    }

    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// Event or Continuous-Time Mode: the Model Exchange modes after initialisation.
    #[inline]
    fn in_me_mode(&self) -> bool {
        matches!(
            self.state,
            MachineState::EventMode | MachineState::ContinuousTimeMode
        )
    }

    /// Read fmi2Instantiate's `fmuResourceLocation` (see [`crate::resources`]): the folder
    /// is logged under `logEvents`; a URI that names no local folder is a warning (these
    /// FMUs need no resources, so the instance still works), a null or empty one is not.
    pub fn set_resource_location(&mut self, uri: Option<&str>) {
        self.resource_dir = None;
        match uri.filter(|u| !u.is_empty()) {
            None => self.log(
                Status::Ok,
                "logEvents",
                "fmi2Instantiate: no fmuResourceLocation given (null, empty or not UTF-8)",
            ),
            Some(uri) => match resource_path(uri) {
                Ok(path) => {
                    self.log(
                        Status::Ok,
                        "logEvents",
                        &format!(
                            "fmi2Instantiate: resources folder {} (fmuResourceLocation {uri})",
                            path.display()
                        ),
                    );
                    self.resource_dir = Some(path);
                }
                Err(reason) => self.log(
                    Status::Warning,
                    "logStatusWarning",
                    &format!("fmi2Instantiate: fmuResourceLocation {reason}; no resources folder"),
                ),
            },
        }
    }

    /// FMI 3.0's `resourcePath`: a path (not a URI) of the unzipped `resources` folder.
    pub fn set_resource_path(&mut self, path: Option<&str>) {
        self.resource_dir = path.filter(|p| !p.is_empty()).map(PathBuf::from);
        if let Some(dir) = &self.resource_dir {
            let text = format!("fmi3Instantiate: resources folder {}", dir.display());
            self.log(Status::Ok, "logEvents", &text);
        }
    }

    /// The unzipped FMU's `resources` folder, if fmi2Instantiate named one.
    pub fn resource_dir(&self) -> Option<&Path> {
        self.resource_dir.as_deref()
    }

    pub fn state(&self) -> MachineState {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    // ----- logging -------------------------------------------------------

    fn category_enabled(&self, category: &str) -> bool {
        LOG_CATEGORIES
            .iter()
            .position(|(c, _)| *c == category)
            .is_some_and(|i| self.categories[i])
    }

    /// Log under `category` if debug logging enables it. Warnings and errors are
    /// always reported unless the master switched their category off explicitly
    /// (loggingOn = false turns off debug messages, not problems): a refused call
    /// without a reason is what users hate most, and a run without its guarantee
    /// should say so.
    pub fn log(&self, status: Status, category: &str, message: &str) {
        let always = matches!(status, Status::Warning | Status::Error | Status::Fatal);
        if (always || self.logging_on) && self.category_enabled(category) {
            self.sink.log(&self.name, status, category, message);
        }
    }

    /// Log an error and return [`Status::Error`].
    pub fn error(&self, message: &str) -> Status {
        self.log(Status::Error, "logStatusError", message);
        Status::Error
    }

    /// Trace an FMI call; the text is only built when the category is on.
    pub fn trace(&self, text: impl FnOnce() -> String) {
        if self.logging_on && self.category_enabled("logFmiCall") {
            self.sink.log(&self.name, Status::Ok, "logFmiCall", &text());
        }
    }

    /// Check that `function` may be called now; log the reason if not.
    pub fn allowed(&self, function: &str, mask: u32) -> bool {
        if self.state as u32 & mask != 0 {
            return true;
        }
        self.error(&format!(
            "{function}: illegal call sequence: not allowed in state {:?}",
            self.state
        ));
        false
    }

    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[String]) -> Status {
        let f = self.fname("fmi2SetDebugLogging", "fmi3SetDebugLogging");
        if !self.allowed(f, mask::SET_DEBUG_LOGGING) {
            return Status::Error;
        }
        let mut enabled = [categories.is_empty(); LOG_CATEGORIES.len()];
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(name, _)| name == c) {
                Some(i) => enabled[i] = true,
                None => {
                    return self.error(&format!(
                        "{f}: unknown log category \"{c}\"; known: {}",
                        LOG_CATEGORIES
                            .iter()
                            .map(|c| c.0)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
            }
        }
        self.logging_on = logging_on;
        self.categories = enabled;
        Status::Ok
    }

    // ----- life cycle ----------------------------------------------------

    /// fmi2SetupExperiment; FMI 3.0 passes the same through fmi3EnterInitializationMode.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        let f = self.fname("fmi2SetupExperiment", "fmi3EnterInitializationMode");
        if !self.allowed(f, mask::SETUP_EXPERIMENT) {
            return Status::Error;
        }
        if !start_time.is_finite() {
            return self.error(&format!(
                "{f}: startTime = {} is not finite",
                Num(start_time)
            ));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return self.error(&format!("{f}: tolerance = {} must be positive", Num(tol)));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return self.error(&format!(
                "{f}: stopTime = {} must be finite and not before startTime = {}",
                Num(stop),
                Num(start_time)
            ));
        }
        self.experiment = Experiment {
            start_time,
            tolerance,
            stop_time,
        };
        self.time = start_time;
        self.dirty = true;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        let f = self.fname("fmi2EnterInitializationMode", "fmi3EnterInitializationMode");
        if !self.allowed(f, mask::ENTER_INITIALIZATION_MODE) {
            return Status::Error;
        }
        self.state = MachineState::InitializationMode;
        self.dirty = true;
        Status::Ok
    }

    /// Parameters are checked here; a refused set of parameters leaves the
    /// instance in Initialization Mode so the master can correct and retry.
    /// Co-Simulation goes on in Step Complete (FMI 3.0: Step Mode), Model Exchange in Event
    /// Mode.
    pub fn exit_initialization_mode(&mut self) -> Status {
        let f = self.fname("fmi2ExitInitializationMode", "fmi3ExitInitializationMode");
        if !self.allowed(f, mask::EXIT_INITIALIZATION_MODE) {
            return Status::Error;
        }
        if let Err(reason) = crate::model::validate(&self.model, &self.values) {
            return self.error(&format!("{f}: {reason}"));
        }
        self.model.initialize(&self.values, &self.experiment);
        self.model.calculate(&mut self.values, self.time);
        self.dirty = false;
        self.state = match self.interface {
            Interface::CoSimulation => MachineState::StepComplete,
            Interface::ModelExchange => MachineState::EventMode,
        };
        let warnings = self.model.warnings(&self.values);
        for w in &warnings {
            self.log(Status::Warning, "logStatusWarning", w);
        }
        self.log(
            Status::Ok,
            "logEvents",
            &format!("initialised at t = {}", Num(self.time)),
        );
        // fmi2OK even with warnings: they are in the log at status fmi2Warning. Several
        // importers (OMSimulator) treat any other status from this call as a failure, and
        // the standard lets a warning go to the logger with fmi2OK. A model that wants the
        // warning to stop the run refuses in `validate` instead.
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if !self.allowed(
            self.fname("fmi2Terminate", "fmi3Terminate"),
            mask::TERMINATE,
        ) {
            return Status::Error;
        }
        self.state = MachineState::Terminated;
        Status::Ok
    }

    /// Back to the state right after instantiation (logging settings kept).
    pub fn reset(&mut self) -> Status {
        if !self.allowed(self.fname("fmi2Reset", "fmi3Reset"), mask::RESET) {
            return Status::Error;
        }
        self.state = MachineState::Instantiated;
        self.experiment = Experiment::default();
        self.time = 0.0;
        self.model = M::new();
        self.values = Values::from_start(self.model.table());
        self.dirty = true;
        Status::Ok
    }

    // ----- values ----------------------------------------------------------

    /// Recompute outputs if inputs or state changed since they were last computed. In
    /// Initialization Mode the parameters' declared checks run first: an output computed
    /// from a NaN gain would blame whoever reads it, so the get is refused naming the
    /// parameter (the model's cross-checks run at fmi2ExitInitializationMode).
    fn refresh(&mut self, function: &str) -> Result<(), Status> {
        if self.dirty {
            if self.state == MachineState::InitializationMode {
                if let Err(reason) = crate::model::validate_declared(&self.model, &self.values) {
                    return Err(self.error(&format!(
                        "{function}: the values cannot be computed in Initialization Mode: {reason}"
                    )));
                }
                self.model.initialize(&self.values, &self.experiment);
            }
            if self.in_me_mode() {
                self.model.calculate_me(&mut self.values, self.time);
            } else {
                self.model.calculate(&mut self.values, self.time);
            }
            self.dirty = false;
        }
        Ok(())
    }

    /// Evaluate the right-hand side into the derivative variables (`der(qdot[1])`).
    fn refresh_derivatives(&mut self) {
        let mut dx = std::mem::take(&mut self.dx);
        dx.resize(self.model.table().n_states(), 0.0);
        self.model.derivatives(&self.values, self.time, &mut dx);
        for (&(_, d), &v) in self.model.table().states().iter().zip(&dx) {
            self.values.set(d, v);
        }
        self.dx = dx;
    }

    /// The variable's [`Access`] when `vr` exists and has the type `want`; else the
    /// logged refusal. One byte read on the hot path; the table's rows only for the message.
    #[inline]
    fn check_type(&self, function: &str, vr: u32, want: Want) -> Result<Access, Status> {
        let info = self.model.table();
        match info.access(vr) {
            Some(access) if want.accepts(access) => Ok(access),
            Some(_) => Err(self.error(&format!(
                "{function}: value reference {vr} ({}) is not a {} variable",
                info.variables[vr as usize].name,
                want.name(self.version)
            ))),
            None => Err(self.error(&format!(
                "{function}: unknown value reference {vr} (the model has {} variables)",
                info.variables.len()
            ))),
        }
    }

    fn get(
        &mut self,
        function: &str,
        want: Want,
        vrs: &[u32],
        mut put: impl FnMut(usize, f64),
    ) -> Status {
        if !self.allowed(function, mask::GET) {
            return Status::Error;
        }
        // Check every reference before writing anything (no allocation: this is the hot path).
        let mut derivatives = false;
        for &vr in vrs {
            match self.check_type(function, vr, want) {
                Ok(a) => derivatives |= a.is_derivative(),
                Err(s) => return s,
            }
        }
        if !vrs.is_empty()
            && let Err(s) = self.refresh(function)
        {
            return s;
        }
        if derivatives {
            self.refresh_derivatives();
        }
        for (k, &vr) in vrs.iter().enumerate() {
            put(k, self.values.get(vr as usize));
        }
        Status::Ok
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.get("fmi2GetReal", Want::Real, vrs, |k, v| out[k] = v)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get("fmi2GetInteger", Want::Integer, vrs, |k, v| {
            out[k] = v as i32
        })
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get("fmi2GetBoolean", Want::Boolean, vrs, |k, v| {
            out[k] = (v != 0.0) as i32
        })
    }

    /// No model of this layer has String variables.
    pub fn strings(&mut self, function: &str, vrs: &[u32], set: bool) -> Status {
        let m = if set { mask::SET } else { mask::GET };
        if !self.allowed(function, m) {
            return Status::Error;
        }
        match vrs.first() {
            None => Status::Ok,
            Some(vr) => self.error(&format!(
                "{function}: value reference {vr} is not a String variable (the model has none)"
            )),
        }
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set("fmi2SetReal", Want::Real, vrs, values, |x| x)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set("fmi2SetInteger", Want::Integer, vrs, values, f64::from)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set("fmi2SetBoolean", Want::Boolean, vrs, values, |b| {
            f64::from(u8::from(b != 0))
        })
    }

    /// Set values: all or nothing. Before initialisation values are stored as
    /// given and checked at fmi2ExitInitializationMode; between steps an
    /// input must be finite and a tunable parameter must pass the model's
    /// checks, or nothing is changed. In Continuous-Time Mode only inputs may change.
    fn set<T: Copy>(
        &mut self,
        function: &str,
        want: Want,
        vrs: &[u32],
        values: &[T],
        to_f64: impl Fn(T) -> f64,
    ) -> Status {
        if !self.allowed(function, mask::SET) {
            return Status::Error;
        }
        let phase = if matches!(
            self.state,
            MachineState::StepComplete | MachineState::EventMode | MachineState::ContinuousTimeMode
        ) {
            SetPhase::Step
        } else {
            SetPhase::BeforeInit
        };
        let info = self.model.table();
        let value_at = |k: usize| to_f64(values[k]);
        // The hot path (inputs between steps, anything before initialisation): every
        // reference exists, has the wanted type, may be set now, is no enumeration, and is
        // finite when stepping. Then write and return; else check one by one below.
        let fast = vrs.iter().zip(values).all(|(&vr, &x)| {
            info.access(vr).is_some_and(|a| {
                want.accepts(a)
                    && a.kind() != Access::ENUMERATION
                    && match phase {
                        SetPhase::BeforeInit => a.settable(phase),
                        SetPhase::Step => {
                            a.is_input() && a.settable(phase) && to_f64(x).is_finite()
                        }
                    }
            })
        });
        if fast {
            // Between steps only an input that an output depends on makes the outputs
            // stale (the plant's u feeds none of q, qdot, d: a later get need not
            // recompute them); before initialisation every value may change everything.
            // In Model Exchange every input may change the derivatives.
            let mut stale = phase == SetPhase::BeforeInit || self.in_me_mode();
            for (&vr, &x) in vrs.iter().zip(values) {
                self.values.set(vr as usize, to_f64(x));
                stale |= info.access(vr).is_some_and(|a| a.feeds_output());
            }
            self.dirty |= stale;
            return Status::Ok;
        }
        // First pass: check everything, change nothing (no allocation: this is the hot path).
        let mut only_inputs = true;
        for (k, &vr) in vrs.iter().enumerate() {
            let access = match self.check_type(function, vr, want) {
                Ok(a) => a,
                Err(s) => return s,
            };
            let value = value_at(k);
            let enumeration = access.kind() == Access::ENUMERATION;
            let continuous_mode_ok =
                self.state != MachineState::ContinuousTimeMode || access.is_input();
            if access.settable(phase)
                && !enumeration
                && continuous_mode_ok
                && (phase == SetPhase::BeforeInit || value.is_finite())
            {
                only_inputs &= access.is_input();
                continue;
            }
            // The slow path: something to refuse, or an enumeration's range to check.
            let var = &info.variables[vr as usize];
            if !access.settable(phase) || !continuous_mode_ok {
                return self.error(&format!(
                    "{function}: {} (causality {:?}, variability {:?}) cannot be set in state {:?}",
                    var.name, var.causality, var.variability, self.state
                ));
            }
            only_inputs &= access.is_input();
            if let VarType::Enumeration(type_name) = &var.ty {
                let items = info.enumeration(type_name).map_or(0, |e| e.items.len());
                if !(value >= 1.0 && value <= items as f64 && value.fract() == 0.0) {
                    return self.error(&format!(
                        "{function}: {} = {} is not an item of enumeration {type_name} (1..{items})",
                        var.name,
                        Num(value)
                    ));
                }
            }
            if phase == SetPhase::Step && !value.is_finite() {
                return self.error(&format!(
                    "{function}: {} = {} is not finite",
                    var.name,
                    Num(value)
                ));
            }
        }
        // A tunable parameter between steps must pass the model's checks as a whole.
        if phase == SetPhase::Step && !only_inputs {
            let mut candidate = self.values.clone();
            for (k, &vr) in vrs.iter().enumerate() {
                candidate.set(vr as usize, value_at(k));
            }
            if let Err(reason) = crate::model::validate(&self.model, &candidate) {
                return self.error(&format!("{function}: refused: {reason}"));
            }
            self.values = candidate;
        } else {
            for (k, &vr) in vrs.iter().enumerate() {
                self.values.set(vr as usize, value_at(k));
            }
        }
        self.dirty = true;
        Status::Ok
    }

    // ----- FMI 3.0 values: arrays are one variable each ----------------------------------

    /// The table's elements of FMI 3.0 variable `vr` (an array's first element's value
    /// reference, or a scalar's): `(first, len)`.
    fn span3(&self, function: &str, vr: u32) -> Result<(usize, usize), Status> {
        // The FMI 3.0 layout: the table of a model of one size; for a model with structural
        // parameters, the default size's, mapped onto the table of the size in use.
        let layout = M::info();
        match layout.variables.get(vr as usize) {
            Some(v) => match &v.array {
                Some(a) if a.index != 0 => Err(self.error(&format!(
                    "{function}: unknown value reference {vr} (FMI 3.0: the array {} has value reference {})",
                    a.base,
                    vr as usize - a.index
                ))),
                array => {
                    let table = self.model.table();
                    if std::ptr::eq(layout, table) {
                        return Ok((vr as usize, array.as_ref().map_or(1, |a| a.len)));
                    }
                    let k = layout.head_index(vr as usize).expect("a head of the layout");
                    let first = table.heads()[k];
                    let len = table.variables[first].array.as_ref().map_or(1, |a| a.len);
                    Ok((first, len))
                }
            },
            None if vr == TIME_VR => Ok((usize::MAX, 1)),
            None => match M::structure().and_then(|s| s.param_of(vr).map(|k| (s, k))) {
                Some((s, k)) => Err(self.error(&format!(
                    "{function}: value reference {vr} is the structural parameter {}, a UInt64 (fmi3GetUInt64, fmi3SetUInt64)",
                    s.params[k].name
                ))),
                None => Err(self.error(&format!("{function}: unknown value reference {vr}"))),
            },
        }
    }

    // ----- FMI 3.0 structural parameters ---------------------------------------------

    /// The number of continuous states of the size in use.
    pub fn n_states(&self) -> usize {
        self.model.table().n_states()
    }

    /// The size in use (the structural parameter `n`; 0 for a model of one size).
    pub fn size(&self) -> usize {
        self.model.size()
    }

    /// fmi3EnterConfigurationMode (from Instantiated; the structural parameters are fixed,
    /// so there is no Reconfiguration Mode).
    pub fn enter_configuration_mode(&mut self) -> Status {
        let f = "fmi3EnterConfigurationMode";
        if M::structure().is_none() {
            return self.error(&format!("{f}: the model has no structural parameters"));
        }
        if !self.allowed(f, mask::ENTER_CONFIGURATION_MODE) {
            return Status::Error;
        }
        self.state = MachineState::ConfigurationMode;
        Status::Ok
    }

    /// fmi3ExitConfigurationMode: back to Instantiated with the size set.
    pub fn exit_configuration_mode(&mut self) -> Status {
        let f = "fmi3ExitConfigurationMode";
        if M::structure().is_none() {
            return self.error(&format!("{f}: the model has no structural parameters"));
        }
        if !self.allowed(f, mask::EXIT_CONFIGURATION_MODE) {
            return Status::Error;
        }
        self.state = MachineState::Instantiated;
        let n = self.model.size();
        self.log(Status::Ok, "logEvents", &format!("{f}: n = {n}"));
        Status::Ok
    }

    /// fmi3GetUInt64 of the structural parameters.
    pub fn get_structural(&mut self, function: &str, vrs: &[u32], out: &mut [u64]) -> Status {
        let Some(s) = M::structure() else {
            return self.error(&format!("{function}: the model has no UInt64 variables"));
        };
        if !self.allowed(function, mask::GET_STRUCTURAL) {
            return Status::Error;
        }
        if vrs.len() != out.len() {
            return self.error(&format!(
                "{function}: the variables have {} values, but nValues = {}",
                vrs.len(),
                out.len()
            ));
        }
        let n = self.model.size();
        for (k, &vr) in vrs.iter().enumerate() {
            match s.param_of(vr) {
                Some(p) => out[k] = s.value(p, n),
                None => return self.not_structural(function, s, vr),
            }
        }
        Status::Ok
    }

    fn not_structural(&self, function: &str, s: &crate::structural::Structure, vr: u32) -> Status {
        let known: Vec<String> = (0..s.params.len())
            .map(|k| {
                format!(
                    "{} ({})",
                    s.params[k].name,
                    crate::structural::Structure::vr(k)
                )
            })
            .collect();
        self.error(&format!(
            "{function}: value reference {vr} is not a UInt64 variable (the UInt64 variables are the structural parameters {})",
            known.join(", ")
        ))
    }

    /// fmi3SetUInt64 of the structural parameters, in Instantiated or Configuration Mode:
    /// `n` must be a declared size and every other structural parameter its value for that
    /// `n` (they follow `n`). A new `n` switches the instance to the model of that size, every
    /// variable at its start value for it. All or nothing.
    pub fn set_structural(&mut self, function: &str, vrs: &[u32], values: &[u64]) -> Status {
        let Some(s) = M::structure() else {
            return self.error(&format!("{function}: the model has no UInt64 variables"));
        };
        if !self.allowed(function, mask::SET_STRUCTURAL) {
            self.log(
                Status::Error,
                "logStatusError",
                &format!(
                    "{function}: the structural parameter {} is set in Instantiated or Configuration Mode only (before fmi3EnterInitializationMode)",
                    s.params[0].name
                ),
            );
            return Status::Error;
        }
        if vrs.len() != values.len() {
            return self.error(&format!(
                "{function}: the variables have {} values, but nValues = {}",
                vrs.len(),
                values.len()
            ));
        }
        let mut n = self.model.size();
        for (&vr, &v) in vrs.iter().zip(values) {
            match s.param_of(vr) {
                Some(0) => {
                    if !usize::try_from(v).is_ok_and(|v| s.sizes.contains(&v)) {
                        return self.error(&format!(
                            "{function}: {} = {v} is not one of the declared sizes {}",
                            s.params[0].name,
                            s.sizes_text()
                        ));
                    }
                    n = v as usize;
                }
                Some(_) => {}
                None => return self.not_structural(function, s, vr),
            }
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            if let Some(p) = s.param_of(vr).filter(|&p| p > 0)
                && v != s.value(p, n)
            {
                return self.error(&format!(
                    "{function}: {} = {v}, but it is {} = {} (it follows {}: set {} only)",
                    s.params[p].name,
                    s.formula(p),
                    s.value(p, n),
                    s.params[0].name,
                    s.params[0].name
                ));
            }
        }
        if n != self.model.size() {
            self.model = M::with_size(n).expect("a declared size");
            self.values = Values::from_start(self.model.table());
            self.dirty = true;
            self.log(
                Status::Ok,
                "logEvents",
                &format!(
                    "{function}: {} = {n}: the arrays have their sizes for {} = {n}, every variable its start value",
                    s.params[0].name, s.params[0].name
                ),
            );
        }
        Status::Ok
    }

    /// fmi3Get{Float64,Int32,Int64,Boolean}: the variables' elements, one after the other.
    pub fn get3(
        &mut self,
        function: &str,
        want: Want,
        vrs: &[u32],
        n_values: usize,
        mut put: impl FnMut(usize, f64),
    ) -> Status {
        if !self.allowed(function, mask::GET) {
            return Status::Error;
        }
        let mut total = 0;
        for &vr in vrs {
            let (first, len) = match self.span3(function, vr) {
                Ok(s) => s,
                Err(s) => return s,
            };
            if first == usize::MAX && want != Want::Real {
                return self.error(&format!(
                    "{function}: value reference {vr} (time) is not a {} variable",
                    want.name(self.version)
                ));
            }
            total += len;
        }
        if total != n_values {
            return self.error(&format!(
                "{function}: the variables have {total} values, but nValues = {n_values}"
            ));
        }
        let mut k = 0;
        for &vr in vrs {
            let (first, len) = self.span3(function, vr).unwrap_or((0, 0));
            if first == usize::MAX {
                put(k, self.time);
                k += 1;
                continue;
            }
            let elements = self.model.table().elements(first, len);
            let status = self.get(function, want, elements, |i, v| put(k + i, v));
            if status != Status::Ok {
                return status;
            }
            k += len;
        }
        Status::Ok
    }

    /// fmi3Set{Float64,Int32,Int64,Boolean}: all or nothing, as the FMI 2.0 sets.
    pub fn set3<T: Copy>(
        &mut self,
        function: &str,
        want: Want,
        vrs: &[u32],
        values: &[T],
        to_f64: impl Fn(T) -> f64,
    ) -> Status {
        if !self.allowed(function, mask::SET) {
            return Status::Error;
        }
        let mut evrs = std::mem::take(&mut self.scratch_vrs);
        let mut evalues = std::mem::take(&mut self.scratch_values);
        evrs.clear();
        evalues.clear();
        let mut status = Status::Ok;
        for &vr in vrs {
            match self.span3(function, vr) {
                Ok((usize::MAX, _)) => {
                    status = self.error(&format!(
                        "{function}: time (value reference {vr}) is the independent variable and cannot be set"
                    ));
                    break;
                }
                Ok((first, len)) => evrs.extend_from_slice(self.model.table().elements(first, len)),
                Err(s) => {
                    status = s;
                    break;
                }
            }
        }
        if status == Status::Ok && evrs.len() != values.len() {
            status = self.error(&format!(
                "{function}: the variables have {} values, but nValues = {}",
                evrs.len(),
                values.len()
            ));
        }
        if status == Status::Ok {
            evalues.extend(values.iter().map(|&x| to_f64(x)));
            status = self.set(function, want, &evrs, &evalues, |x| x);
        }
        self.scratch_vrs = evrs;
        self.scratch_values = evalues;
        status
    }

    // ----- Model Exchange ------------------------------------------------------

    fn check_len(
        &self,
        function: &str,
        what: &str,
        n: usize,
        expected: usize,
    ) -> Result<(), Status> {
        if n == expected {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{function}: {what} = {n}, but the model has {expected}"
            )))
        }
    }

    /// In Initialization Mode the model's state follows the parameters set so far.
    fn prepare_me_read(&mut self, function: &str) -> Result<(), Status> {
        self.refresh(function)
    }

    pub fn enter_event_mode(&mut self) -> Status {
        let f = self.fname("fmi2EnterEventMode", "fmi3EnterEventMode");
        if self.interface == Interface::CoSimulation {
            return self.error(&format!(
                "{f}: this Co-Simulation instance has no Event Mode (hasEventMode = false)"
            ));
        }
        if !self.allowed(f, mask::ENTER_EVENT_MODE) {
            return Status::Error;
        }
        self.state = MachineState::EventMode;
        self.dirty = true;
        Status::Ok
    }

    /// The event update (fmi2NewDiscreteStates, fmi3UpdateDiscreteStates): the model's
    /// discrete update at the current time, with the inputs set.
    pub fn update_discrete_states(&mut self, info: &mut EventInfo) -> Status {
        let f = self.fname("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates");
        if !self.allowed(f, mask::NEW_DISCRETE_STATES) {
            return Status::Error;
        }
        *info = EventInfo::default();
        match self.model.update_discrete(&mut self.values, self.time) {
            Ok(next) => {
                self.dirty = true;
                info.next_event_time = next;
                Status::Ok
            }
            Err(reason) => {
                self.state = MachineState::Error;
                self.error(&format!("{f} at t = {}: {reason}", Num(self.time)))
            }
        }
    }

    pub fn enter_continuous_time_mode(&mut self) -> Status {
        let f = self.fname("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode");
        if !self.allowed(f, mask::ENTER_CONTINUOUS_TIME_MODE) {
            return Status::Error;
        }
        self.state = MachineState::ContinuousTimeMode;
        self.dirty = true;
        Status::Ok
    }

    /// fmi2CompletedIntegratorStep: never an event (no step events, no state events), never
    /// the end.
    pub fn completed_integrator_step(&mut self) -> Status {
        let f = self.fname("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep");
        if !self.allowed(f, mask::COMPLETED_INTEGRATOR_STEP) {
            return Status::Error;
        }
        Status::Ok
    }

    pub fn set_time(&mut self, t: f64) -> Status {
        let f = self.fname("fmi2SetTime", "fmi3SetTime");
        if !self.allowed(f, mask::SET_TIME) {
            return Status::Error;
        }
        if !t.is_finite() {
            return self.error(&format!("{f}: time = {} is not finite", Num(t)));
        }
        self.time = t;
        self.dirty = true;
        Status::Ok
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        let f = self.fname("fmi2SetContinuousStates", "fmi3SetContinuousStates");
        if !self.allowed(f, mask::SET_CONTINUOUS_STATES) {
            return Status::Error;
        }
        if let Err(s) = self.check_len(f, "nx", x.len(), self.model.table().n_states()) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.error(&format!("{f}: x[{}] = {} is not finite", i + 1, Num(x[i])));
        }
        self.model.set_continuous_states(x);
        self.dirty = true;
        Status::Ok
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        let f = self.fname("fmi2GetContinuousStates", "fmi3GetContinuousStates");
        if !self.allowed(f, mask::GET_CONTINUOUS) {
            return Status::Error;
        }
        if let Err(s) = self.check_len(f, "nx", x.len(), self.model.table().n_states()) {
            return s;
        }
        if let Err(s) = self.prepare_me_read(f) {
            return s;
        }
        self.model.continuous_states(x);
        Status::Ok
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        let f = self.fname("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives");
        if !self.allowed(f, mask::GET_CONTINUOUS) {
            return Status::Error;
        }
        if let Err(s) = self.check_len(f, "nx", dx.len(), self.model.table().n_states()) {
            return s;
        }
        if let Err(s) = self.prepare_me_read(f) {
            return s;
        }
        self.model.derivatives(&self.values, self.time, dx);
        Status::Ok
    }

    pub fn get_nominals(&mut self, nominals: &mut [f64]) -> Status {
        let f = self.fname(
            "fmi2GetNominalsOfContinuousStates",
            "fmi3GetNominalsOfContinuousStates",
        );
        if !self.allowed(f, mask::GET_CONTINUOUS) {
            return Status::Error;
        }
        if let Err(s) = self.check_len(f, "nx", nominals.len(), self.model.table().n_states()) {
            return s;
        }
        nominals.fill(1.0);
        Status::Ok
    }

    /// The models of this layer have no event indicators.
    pub fn get_event_indicators(&mut self, n: usize) -> Status {
        let f = self.fname("fmi2GetEventIndicators", "fmi3GetEventIndicators");
        if !self.allowed(f, mask::GET_CONTINUOUS) {
            return Status::Error;
        }
        match self.check_len(f, "ni", n, 0) {
            Ok(()) => Status::Ok,
            Err(s) => s,
        }
    }

    // ----- stepping ----------------------------------------------------------

    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        let f = self.fname("fmi2DoStep", "fmi3DoStep");
        if self.interface == Interface::ModelExchange {
            return self.error(&format!("{f}: this is a Model Exchange instance"));
        }
        if !self.allowed(f, mask::DO_STEP) {
            return Status::Error;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.error(&format!(
                "{f}: communicationStepSize = {} must be positive and finite",
                Num(h)
            ));
        }
        // Masters accumulate time in different ways; accept rounding-level
        // differences and continue from the master's time, refuse real gaps.
        let slack = 1e-9 * self.time.abs().max(1.0);
        if !t.is_finite() || !self.time.is_finite() || (t - self.time).abs() > slack {
            return self.error(&format!(
                "{f}: currentCommunicationPoint = {} but the FMU is at t = {}",
                Num(t),
                Num(self.time)
            ));
        }
        // Outputs are current when the model steps, so it may commit what it computed.
        if let Err(s) = self.refresh(f) {
            return s;
        }
        match self.model.do_step(&mut self.values, t, h) {
            Ok(()) => {
                self.time = t + h;
                self.dirty = true;
                Status::Ok
            }
            Err(reason) => {
                self.state = MachineState::Error;
                self.error(&format!(
                    "{f} from t = {} with h = {}: {reason}",
                    Num(t),
                    Num(h)
                ))
            }
        }
    }

    // ----- FMU state -------------------------------------------------------

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot::capture(self)
    }

    /// fmi2SetFMUstate: the state is checked as fmi2ExitInitializationMode checks
    /// parameters ([`Snapshot::validate`]); a refused state changes nothing.
    pub fn restore(&mut self, s: &Snapshot<M>) -> Status {
        let f = self.fname("fmi2SetFMUstate", "fmi3SetFMUState");
        if let Err(reason) = s.validate() {
            return self.error(&format!("{f}: the state is refused: {reason}"));
        }
        // A state of the other interface's modes cannot continue here.
        let me_mode = matches!(
            s.state,
            MachineState::EventMode | MachineState::ContinuousTimeMode
        );
        let cs_mode = matches!(
            s.state,
            MachineState::StepComplete | MachineState::StepFailed | MachineState::StepCanceled
        );
        let mismatch = match self.interface {
            Interface::CoSimulation => me_mode,
            Interface::ModelExchange => cs_mode,
        };
        if mismatch {
            return self.error(&format!(
                "{f}: the state was saved in {:?}, a mode of the other interface than this instance's ({:?})",
                s.state, self.interface
            ));
        }
        s.apply(self);
        Status::Ok
    }
}
