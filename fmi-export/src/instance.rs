//! One FMU instance: the FMI 2.0 Co-Simulation state machine, the variable
//! store and logging, in safe Rust. The C ABI in [`crate::ffi`] only converts
//! pointers into slices and calls these methods.

use crate::decl::Num;
use crate::model::{Experiment, Model, Values};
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
}

impl MachineState {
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
        ]
        .into_iter()
        .find(|s| *s as u8 == code)
    }
}

/// Which calls are legal in which state: the standard's table (FMI 2.0.4,
/// section 4.2.4), as the Reference FMUs and the Compliance Checker read it.
pub mod mask {
    use super::MachineState::*;
    const ANY_ALIVE: u32 = Instantiated as u32
        | InitializationMode as u32
        | StepComplete as u32
        | StepFailed as u32
        | StepCanceled as u32
        | Terminated as u32
        | Error as u32;
    pub const SET_DEBUG_LOGGING: u32 = ANY_ALIVE;
    pub const FREE_INSTANCE: u32 = ANY_ALIVE;
    pub const RESET: u32 = ANY_ALIVE;
    pub const FMU_STATE: u32 = ANY_ALIVE;
    pub const SETUP_EXPERIMENT: u32 = Instantiated as u32;
    pub const ENTER_INITIALIZATION_MODE: u32 = Instantiated as u32;
    pub const EXIT_INITIALIZATION_MODE: u32 = InitializationMode as u32;
    pub const TERMINATE: u32 = StepComplete as u32 | StepFailed as u32;
    pub const GET: u32 = InitializationMode as u32
        | StepComplete as u32
        | StepFailed as u32
        | StepCanceled as u32
        | Terminated as u32
        | Error as u32;
    pub const SET: u32 = Instantiated as u32 | InitializationMode as u32 | StepComplete as u32;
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
}

/// The base type a get/set function serves.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Want {
    Real,
    Integer,
    Boolean,
}

impl Want {
    fn name(self) -> &'static str {
        match self {
            Want::Real => "Real",
            Want::Integer => "Integer",
            Want::Boolean => "Boolean",
        }
    }

    #[inline]
    fn accepts(self, access: Access) -> bool {
        match self {
            Want::Real => access.kind() == Access::REAL,
            Want::Integer => matches!(access.kind(), Access::INTEGER | Access::ENUMERATION),
            Want::Boolean => access.kind() == Access::BOOLEAN,
        }
    }
}

impl<M: Model> Instance<M> {
    pub fn new(name: &str, sink: Box<dyn LogSink>, logging_on: bool) -> Self {
        let info = M::info();
        Instance {
            name: name.to_string(),
            sink,
            logging_on,
            categories: [true; LOG_CATEGORIES.len()],
            state: MachineState::Instantiated,
            experiment: Experiment::default(),
            time: 0.0,
            values: Values::from_start(info),
            model: M::new(),
            dirty: true,
            resource_dir: None,
        }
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
        if !self.allowed("fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING) {
            return Status::Error;
        }
        let mut enabled = [categories.is_empty(); LOG_CATEGORIES.len()];
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(name, _)| name == c) {
                Some(i) => enabled[i] = true,
                None => {
                    return self.error(&format!(
                        "fmi2SetDebugLogging: unknown log category \"{c}\"; known: {}",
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

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        if !self.allowed("fmi2SetupExperiment", mask::SETUP_EXPERIMENT) {
            return Status::Error;
        }
        if !start_time.is_finite() {
            return self.error(&format!(
                "fmi2SetupExperiment: startTime = {} is not finite",
                Num(start_time)
            ));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return self.error(&format!(
                "fmi2SetupExperiment: tolerance = {} must be positive",
                Num(tol)
            ));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return self.error(&format!(
                "fmi2SetupExperiment: stopTime = {} must be finite and not before startTime = {}",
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
        if !self.allowed(
            "fmi2EnterInitializationMode",
            mask::ENTER_INITIALIZATION_MODE,
        ) {
            return Status::Error;
        }
        self.state = MachineState::InitializationMode;
        self.dirty = true;
        Status::Ok
    }

    /// Parameters are checked here; a refused set of parameters leaves the
    /// instance in Initialization Mode so the master can correct and retry.
    pub fn exit_initialization_mode(&mut self) -> Status {
        if !self.allowed("fmi2ExitInitializationMode", mask::EXIT_INITIALIZATION_MODE) {
            return Status::Error;
        }
        if let Err(reason) = crate::model::validate::<M>(&self.values) {
            return self.error(&format!("fmi2ExitInitializationMode: {reason}"));
        }
        self.model.initialize(&self.values, &self.experiment);
        self.model.calculate(&mut self.values, self.time);
        self.dirty = false;
        self.state = MachineState::StepComplete;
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
        if !self.allowed("fmi2Terminate", mask::TERMINATE) {
            return Status::Error;
        }
        self.state = MachineState::Terminated;
        Status::Ok
    }

    /// Back to the state right after fmi2Instantiate (logging settings kept).
    pub fn reset(&mut self) -> Status {
        if !self.allowed("fmi2Reset", mask::RESET) {
            return Status::Error;
        }
        self.state = MachineState::Instantiated;
        self.experiment = Experiment::default();
        self.time = 0.0;
        self.values = Values::from_start(M::info());
        self.model = M::new();
        self.dirty = true;
        Status::Ok
    }

    // ----- values ----------------------------------------------------------

    /// Recompute outputs if inputs or state changed since they were last computed.
    fn refresh(&mut self) {
        if self.dirty {
            if self.state == MachineState::InitializationMode {
                self.model.initialize(&self.values, &self.experiment);
            }
            self.model.calculate(&mut self.values, self.time);
            self.dirty = false;
        }
    }

    /// The variable's [`Access`] when `vr` exists and has the type `want`; else the
    /// logged refusal. One byte read on the hot path; the table's rows only for the message.
    #[inline]
    fn check_type(&self, function: &str, vr: u32, want: Want) -> Result<Access, Status> {
        let info = M::info();
        match info.access(vr) {
            Some(access) if want.accepts(access) => Ok(access),
            Some(_) => Err(self.error(&format!(
                "{function}: value reference {vr} ({}) is not a {} variable",
                info.variables[vr as usize].name,
                want.name()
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
        for &vr in vrs {
            if let Err(s) = self.check_type(function, vr, want) {
                return s;
            }
        }
        if !vrs.is_empty() {
            self.refresh();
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
    /// checks, or nothing is changed.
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
        let phase = if self.state == MachineState::StepComplete {
            SetPhase::Step
        } else {
            SetPhase::BeforeInit
        };
        let info = M::info();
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
            let mut stale = phase == SetPhase::BeforeInit;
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
            if access.settable(phase)
                && !enumeration
                && (phase == SetPhase::BeforeInit || value.is_finite())
            {
                only_inputs &= access.is_input();
                continue;
            }
            // The slow path: something to refuse, or an enumeration's range to check.
            let var = &info.variables[vr as usize];
            if !access.settable(phase) {
                return self.error(&format!(
                    "{function}: {} (causality {:?}, variability {:?}) cannot be set in state {:?}",
                    var.name, var.causality, var.variability, self.state
                ));
            }
            only_inputs &= access.is_input();
            if let VarType::Enumeration(type_name) = &var.ty {
                let items = info.enumeration(type_name).map_or(0, |e| e.items.len());
                if !(1..=items as i32).contains(&(value as i32)) {
                    return self.error(&format!(
                        "{function}: {} = {value} is not an item of enumeration {type_name} (1..{items})",
                        var.name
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
            if let Err(reason) = crate::model::validate::<M>(&candidate) {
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

    // ----- stepping ----------------------------------------------------------

    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        if !self.allowed("fmi2DoStep", mask::DO_STEP) {
            return Status::Error;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.error(&format!(
                "fmi2DoStep: communicationStepSize = {} must be positive and finite",
                Num(h)
            ));
        }
        // Masters accumulate time in different ways; accept rounding-level
        // differences and continue from the master's time, refuse real gaps.
        let slack = 1e-9 * self.time.abs().max(1.0);
        if !t.is_finite() || !self.time.is_finite() || (t - self.time).abs() > slack {
            return self.error(&format!(
                "fmi2DoStep: currentCommunicationPoint = {} but the FMU is at t = {}",
                Num(t),
                Num(self.time)
            ));
        }
        // Outputs are current when the model steps, so it may commit what it computed.
        self.refresh();
        match self.model.do_step(&mut self.values, t, h) {
            Ok(()) => {
                self.time = t + h;
                self.dirty = true;
                Status::Ok
            }
            Err(reason) => {
                self.state = MachineState::Error;
                self.error(&format!(
                    "fmi2DoStep from t = {} with h = {}: {reason}",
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
        if let Err(reason) = s.validate() {
            return self.error(&format!("fmi2SetFMUstate: the state is refused: {reason}"));
        }
        s.apply(self);
        Status::Ok
    }
}
