//! The FMI 2.0 C API: its types, a `dlopen`ed function table, and a safe [`Instance`].
//!
//! With [`crate::os`] the only module with `unsafe` code. Every FFI call into the FMU runs
//! inside [`crate::os::in_call`] (a few relaxed stores), so a crash names its call. Everything the FMU binary can do to us
//! passes through here, so the rules are strict: every function the model description
//! says the binary has is resolved at load time (the common functions, those of the
//! interfaces it offers, and the optional ones whose capability flag is true, see
//! [`Capabilities`]; a missing one is an error naming it, never a crash on first use), and
//! a call of a function it does not have fails naming the function and its flag; every wrapper checks slice lengths before handing pointers to C; every
//! status the FMU returns is checked, including values outside the enum; after an
//! `fmi2Fatal` no further call reaches any instance of that binary (the standard forbids
//! it); and strings coming back from C are copied before the next call can invalidate
//! them. Tests that need to make deliberately illegal calls use [`Instance::raw`] and
//! [`Instance::component`], which expose the bare table.

use std::any::Any;
use std::borrow::Cow;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::fmt;
use std::os::unix::ffi::OsStrExt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::ptr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::error::Error;
use crate::os;

pub use fmi2_abi::*;

unsafe extern "C" {
    /// The variadic logger, defined in `src/logger.c`.
    fn cosim_fmi2_logger(
        env: Fmi2ComponentEnvironment,
        instance_name: Fmi2String,
        status: Fmi2Status,
        category: Fmi2String,
        message: Fmi2String,
        ...
    );
}

/// What a binary's model description says it offers, which decides the functions that are
/// resolved (FMI 2.0 §2.1.1 and §2.2: the optional functions are those of the capability
/// flags). A function whose flag is false is not looked up at all, so a binary that leaves it
/// out loads; a function whose flag is true must be exported, and the first missing one is the
/// error. A call to a function that was not resolved fails with
/// [`FmiErrorKind::NotProvided`], naming it and its flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Capabilities {
    /// The binary serves `<CoSimulation>`: `fmi2DoStep`, `fmi2CancelStep`, `fmi2Get*Status`.
    pub co_simulation: bool,
    /// The binary serves `<ModelExchange>`: the ten Model Exchange functions.
    pub model_exchange: bool,
    /// `canGetAndSetFMUstate`: `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate`.
    pub get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`: `fmi2SerializedFMUstateSize`, `fmi2SerializeFMUstate`,
    /// `fmi2DeSerializeFMUstate`.
    pub serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`: `fmi2GetDirectionalDerivative`.
    pub directional_derivative: bool,
    /// `canInterpolateInputs` (Co-Simulation): `fmi2SetRealInputDerivatives`.
    pub interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder` > 0 (Co-Simulation): `fmi2GetRealOutputDerivatives`.
    pub output_derivatives: bool,
}

impl Capabilities {
    /// Every function of the common and Co-Simulation API, as the master required before
    /// the flags were read (34 symbols).
    pub const CO_SIMULATION_ALL: Capabilities = Capabilities {
        co_simulation: true,
        model_exchange: false,
        get_and_set_fmu_state: true,
        serialize_fmu_state: true,
        directional_derivative: true,
        interpolate_inputs: true,
        output_derivatives: true,
    };

    /// The capabilities of the binary `identifier` of `md`: the union of its `<CoSimulation>`
    /// and `<ModelExchange>` flags for the interfaces that use this identifier.
    pub fn of(md: &model_description::ModelDescription, identifier: &str) -> Capabilities {
        let mut c = Capabilities::default();
        if let Some(cs) = md
            .co_simulation
            .as_ref()
            .filter(|cs| cs.model_identifier == identifier)
        {
            c.co_simulation = true;
            c.get_and_set_fmu_state |= cs.can_get_and_set_fmu_state;
            c.serialize_fmu_state |= cs.can_serialize_fmu_state;
            c.directional_derivative |= cs.provides_directional_derivative;
            c.interpolate_inputs = cs.can_interpolate_inputs;
            c.output_derivatives = cs.max_output_derivative_order > 0;
        }
        if let Some(me) = md
            .model_exchange
            .as_ref()
            .filter(|me| me.model_identifier == identifier)
        {
            c.model_exchange = true;
            c.get_and_set_fmu_state |= me.can_get_and_set_fmu_state;
            c.serialize_fmu_state |= me.can_serialize_fmu_state;
            c.directional_derivative |= me.provides_directional_derivative;
        }
        c
    }

    /// The model-description attribute (or element) that makes a function of this group
    /// present, for messages.
    fn flag(group: &str) -> &'static str {
        match group {
            "co_simulation" => "<CoSimulation>",
            "model_exchange" => "<ModelExchange>",
            "get_and_set_fmu_state" => "canGetAndSetFMUstate",
            "serialize_fmu_state" => "canSerializeFMUstate",
            "directional_derivative" => "providesDirectionalDerivative",
            "interpolate_inputs" => "canInterpolateInputs",
            "output_derivatives" => "maxOutputDerivativeOrder",
            _ => "a capability flag",
        }
    }
}

macro_rules! fmi2_functions {
    (
        required { $( $(#[$doc:meta])* $field:ident = $symbol:literal : $ty:ty; )* }
        optional { $( $(#[$odoc:meta])* $ofield:ident = $osymbol:literal : $oty:ty, if $need:ident; )* }
    ) => {
        /// The functions of the FMI 2.0 API resolved from one shared library: the common
        /// functions every binary exports, and those of its [`Capabilities`] (`None` when
        /// the model description does not declare them). Calling any of these is `unsafe`:
        /// the caller must respect the FMI 2.0 calling sequence and pass valid pointers and
        /// lengths.
        #[derive(Clone, Copy)]
        pub struct Fmi2Functions {
            $( $(#[$doc])* pub $field: $ty, )*
            $( $(#[$odoc])* pub $ofield: Option<$oty>, )*
        }

        /// Every symbol of the FMI 2.0 API (44), in resolution order: the common functions,
        /// then those that depend on a capability.
        pub const SYMBOLS: &[&str] = &[$($symbol,)* $($osymbol,)*];

        /// The symbols a binary with these capabilities must export, in resolution order.
        pub fn required_symbols(caps: &Capabilities) -> Vec<&'static str> {
            #[allow(unused_mut)]
            let mut v = vec![$($symbol),*];
            $( if caps.$need { v.push($osymbol); } )*
            v
        }

        /// The capability flag that brings `symbol`, if it is an optional function.
        fn flag_of(symbol: &str) -> Option<&'static str> {
            $( if symbol == $osymbol { return Some(Capabilities::flag(stringify!($need))); } )*
            None
        }

        impl Fmi2Functions {
            /// The first symbol `caps` requires that was not resolved.
            pub fn first_missing(&self, caps: &Capabilities) -> Option<&'static str> {
                $( if caps.$need && self.$ofield.is_none() { return Some($osymbol); } )*
                None
            }

            /// Resolves the symbols `caps` requires (the first missing one is the error), and
            /// those of `lenient` that the binary has.
            ///
            /// # Safety
            /// `handle` must be a live handle returned by `dlopen`, and the library's
            /// symbols of these names must have the FMI 2.0 signatures.
            unsafe fn resolve(
                handle: *mut c_void,
                library: &Path,
                caps: &Capabilities,
                lenient: &Capabilities,
            ) -> Result<Self, Error> {
                let lookup = |name: &'static str, nul_terminated: &str| -> Result<*mut c_void, Error> {
                    // SAFETY: `handle` is live (caller's contract) and the name is
                    // NUL-terminated.
                    let address = unsafe { libc::dlsym(handle, nul_terminated.as_ptr().cast()) };
                    if address.is_null() {
                        Err(Error::MissingSymbol {
                            library: library.to_path_buf(),
                            symbol: name,
                        })
                    } else {
                        Ok(address)
                    }
                };
                $(
                    let address = lookup($symbol, concat!($symbol, "\0"))?;
                    // SAFETY: a non-null data pointer from dlsym is the function's address;
                    // function and data pointers have the same size on every platform with
                    // dlsym, and the FMI 2.0 standard fixes the signature (caller's contract).
                    let $field: $ty = unsafe { std::mem::transmute::<*mut c_void, $ty>(address) };
                )*
                $(
                    let $ofield: Option<$oty> = if caps.$need || lenient.$need {
                        match lookup($osymbol, concat!($osymbol, "\0")) {
                            // SAFETY: as for the required functions above.
                            Ok(address) => Some(unsafe { std::mem::transmute::<*mut c_void, $oty>(address) }),
                            Err(e) if caps.$need => return Err(e),
                            Err(_) => None,
                        }
                    } else {
                        None
                    };
                )*
                Ok(Fmi2Functions { $($field,)* $($ofield,)* })
            }
        }

        impl fmt::Debug for Fmi2Functions {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.debug_struct("Fmi2Functions")
                    $( .field(stringify!($field), &(self.$field as *const c_void)) )*
                    $( .field(stringify!($ofield), &self.$ofield.map(|p| p as *const c_void)) )*
                    .finish()
            }
        }
    };
}

fmi2_functions! {
    required {
        /// `const char* fmi2GetTypesPlatform(void)`
        get_types_platform = "fmi2GetTypesPlatform": functions::fmi2GetTypesPlatformTYPE;
        /// `const char* fmi2GetVersion(void)`
        get_version = "fmi2GetVersion": functions::fmi2GetVersionTYPE;
        /// `fmi2SetDebugLogging(c, loggingOn, nCategories, categories[])`
        set_debug_logging = "fmi2SetDebugLogging": functions::fmi2SetDebugLoggingTYPE;
        /// `fmi2Instantiate(instanceName, fmuType, guid, resourceLocation, functions, visible, loggingOn)`
        instantiate = "fmi2Instantiate": functions::fmi2InstantiateTYPE;
        /// `fmi2FreeInstance(c)`
        free_instance = "fmi2FreeInstance": functions::fmi2FreeInstanceTYPE;
        /// `fmi2SetupExperiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime)`
        setup_experiment = "fmi2SetupExperiment": functions::fmi2SetupExperimentTYPE;
        /// `fmi2EnterInitializationMode(c)`
        enter_initialization_mode = "fmi2EnterInitializationMode": functions::fmi2EnterInitializationModeTYPE;
        /// `fmi2ExitInitializationMode(c)`
        exit_initialization_mode = "fmi2ExitInitializationMode": functions::fmi2ExitInitializationModeTYPE;
        /// `fmi2Terminate(c)`
        terminate = "fmi2Terminate": functions::fmi2TerminateTYPE;
        /// `fmi2Reset(c)`
        reset = "fmi2Reset": functions::fmi2ResetTYPE;
        /// `fmi2GetReal(c, vr[], nvr, value[])`
        get_real = "fmi2GetReal": functions::fmi2GetRealTYPE;
        /// `fmi2GetInteger(c, vr[], nvr, value[])`
        get_integer = "fmi2GetInteger": functions::fmi2GetIntegerTYPE;
        /// `fmi2GetBoolean(c, vr[], nvr, value[])`
        get_boolean = "fmi2GetBoolean": functions::fmi2GetBooleanTYPE;
        /// `fmi2GetString(c, vr[], nvr, value[])`
        get_string = "fmi2GetString": functions::fmi2GetStringTYPE;
        /// `fmi2SetReal(c, vr[], nvr, value[])`
        set_real = "fmi2SetReal": functions::fmi2SetRealTYPE;
        /// `fmi2SetInteger(c, vr[], nvr, value[])`
        set_integer = "fmi2SetInteger": functions::fmi2SetIntegerTYPE;
        /// `fmi2SetBoolean(c, vr[], nvr, value[])`
        set_boolean = "fmi2SetBoolean": functions::fmi2SetBooleanTYPE;
        /// `fmi2SetString(c, vr[], nvr, value[])`
        set_string = "fmi2SetString": functions::fmi2SetStringTYPE;
    }
    optional {
        /// `fmi2GetFMUstate(c, &state)`
        get_fmu_state = "fmi2GetFMUstate": functions::fmi2GetFMUstateTYPE, if get_and_set_fmu_state;
        /// `fmi2SetFMUstate(c, state)`
        set_fmu_state = "fmi2SetFMUstate": functions::fmi2SetFMUstateTYPE, if get_and_set_fmu_state;
        /// `fmi2FreeFMUstate(c, &state)`
        free_fmu_state = "fmi2FreeFMUstate": functions::fmi2FreeFMUstateTYPE, if get_and_set_fmu_state;
        /// `fmi2SerializedFMUstateSize(c, state, &size)`
        serialized_fmu_state_size = "fmi2SerializedFMUstateSize": functions::fmi2SerializedFMUstateSizeTYPE, if serialize_fmu_state;
        /// `fmi2SerializeFMUstate(c, state, bytes[], size)`
        serialize_fmu_state = "fmi2SerializeFMUstate": functions::fmi2SerializeFMUstateTYPE, if serialize_fmu_state;
        /// `fmi2DeSerializeFMUstate(c, bytes[], size, &state)`
        deserialize_fmu_state = "fmi2DeSerializeFMUstate": functions::fmi2DeSerializeFMUstateTYPE, if serialize_fmu_state;
        /// `fmi2GetDirectionalDerivative(c, vUnknown_ref[], nUnknown, vKnown_ref[], nKnown, dvKnown[], dvUnknown[])`
        get_directional_derivative = "fmi2GetDirectionalDerivative": functions::fmi2GetDirectionalDerivativeTYPE, if directional_derivative;
        /// `fmi2SetRealInputDerivatives(c, vr[], nvr, order[], value[])`
        set_real_input_derivatives = "fmi2SetRealInputDerivatives": functions::fmi2SetRealInputDerivativesTYPE, if interpolate_inputs;
        /// `fmi2GetRealOutputDerivatives(c, vr[], nvr, order[], value[])`
        get_real_output_derivatives = "fmi2GetRealOutputDerivatives": functions::fmi2GetRealOutputDerivativesTYPE, if output_derivatives;
        /// `fmi2DoStep(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint)`
        do_step = "fmi2DoStep": functions::fmi2DoStepTYPE, if co_simulation;
        /// `fmi2CancelStep(c)`
        cancel_step = "fmi2CancelStep": functions::fmi2CancelStepTYPE, if co_simulation;
        /// `fmi2GetStatus(c, kind, &value)`
        get_status = "fmi2GetStatus": functions::fmi2GetStatusTYPE, if co_simulation;
        /// `fmi2GetRealStatus(c, kind, &value)`
        get_real_status = "fmi2GetRealStatus": functions::fmi2GetRealStatusTYPE, if co_simulation;
        /// `fmi2GetIntegerStatus(c, kind, &value)`
        get_integer_status = "fmi2GetIntegerStatus": functions::fmi2GetIntegerStatusTYPE, if co_simulation;
        /// `fmi2GetBooleanStatus(c, kind, &value)`
        get_boolean_status = "fmi2GetBooleanStatus": functions::fmi2GetBooleanStatusTYPE, if co_simulation;
        /// `fmi2GetStringStatus(c, kind, &value)`
        get_string_status = "fmi2GetStringStatus": functions::fmi2GetStringStatusTYPE, if co_simulation;
        /// `fmi2EnterEventMode(c)`
        enter_event_mode = "fmi2EnterEventMode": functions::fmi2EnterEventModeTYPE, if model_exchange;
        /// `fmi2NewDiscreteStates(c, &eventInfo)`
        new_discrete_states = "fmi2NewDiscreteStates": functions::fmi2NewDiscreteStatesTYPE, if model_exchange;
        /// `fmi2EnterContinuousTimeMode(c)`
        enter_continuous_time_mode = "fmi2EnterContinuousTimeMode": functions::fmi2EnterContinuousTimeModeTYPE, if model_exchange;
        /// `fmi2CompletedIntegratorStep(c, noSetFMUStatePriorToCurrentPoint, &enterEventMode, &terminateSimulation)`
        completed_integrator_step = "fmi2CompletedIntegratorStep": functions::fmi2CompletedIntegratorStepTYPE, if model_exchange;
        /// `fmi2SetTime(c, time)`
        set_time = "fmi2SetTime": functions::fmi2SetTimeTYPE, if model_exchange;
        /// `fmi2SetContinuousStates(c, x[], nx)`
        set_continuous_states = "fmi2SetContinuousStates": functions::fmi2SetContinuousStatesTYPE, if model_exchange;
        /// `fmi2GetEventIndicators(c, eventIndicators[], ni)`
        get_event_indicators = "fmi2GetEventIndicators": functions::fmi2GetEventIndicatorsTYPE, if model_exchange;
        /// `fmi2GetContinuousStates(c, x[], nx)`
        get_continuous_states = "fmi2GetContinuousStates": functions::fmi2GetContinuousStatesTYPE, if model_exchange;
        /// `fmi2GetDerivatives(c, derivatives[], nx)`
        get_derivatives = "fmi2GetDerivatives": functions::fmi2GetDerivativesTYPE, if model_exchange;
        /// `fmi2GetNominalsOfContinuousStates(c, x_nominal[], nx)`
        get_nominals_of_continuous_states = "fmi2GetNominalsOfContinuousStates": functions::fmi2GetNominalsOfContinuousStatesTYPE, if model_exchange;
    }
}

/// A status returned by an FMI function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// `fmi2OK`
    Ok,
    /// `fmi2Warning`
    Warning,
    /// `fmi2Discard`
    Discard,
    /// `fmi2Error`
    Error,
    /// `fmi2Fatal`
    Fatal,
    /// `fmi2Pending`
    Pending,
}

impl Status {
    /// Converts a C status; `None` for values outside the enum.
    pub fn from_raw(raw: Fmi2Status) -> Option<Status> {
        Some(match raw {
            FMI2_OK => Status::Ok,
            FMI2_WARNING => Status::Warning,
            FMI2_DISCARD => Status::Discard,
            FMI2_ERROR => Status::Error,
            FMI2_FATAL => Status::Fatal,
            FMI2_PENDING => Status::Pending,
            _ => return None,
        })
    }

    /// The C value.
    pub fn as_raw(self) -> Fmi2Status {
        match self {
            Status::Ok => FMI2_OK,
            Status::Warning => FMI2_WARNING,
            Status::Discard => FMI2_DISCARD,
            Status::Error => FMI2_ERROR,
            Status::Fatal => FMI2_FATAL,
            Status::Pending => FMI2_PENDING,
        }
    }

    /// The name used by the standard, e.g. `fmi2Error`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What `fmi2NewDiscreteStates` reports (`fmi2EventInfo`), with Rust types.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    /// Another `fmi2NewDiscreteStates` is needed.
    pub new_discrete_states_needed: bool,
    /// The FMU asks to end the simulation.
    pub terminate_simulation: bool,
    /// The nominal values of the continuous states changed.
    pub nominals_of_continuous_states_changed: bool,
    /// The continuous states changed.
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if any.
    pub next_event_time: Option<f64>,
}

impl EventInfo {
    fn from_raw(info: &Fmi2EventInfo) -> EventInfo {
        EventInfo {
            new_discrete_states_needed: info.new_discrete_states_needed != FMI2_FALSE,
            terminate_simulation: info.terminate_simulation != FMI2_FALSE,
            nominals_of_continuous_states_changed: info.nominals_of_continuous_states_changed
                != FMI2_FALSE,
            values_of_continuous_states_changed: info.values_of_continuous_states_changed
                != FMI2_FALSE,
            next_event_time: (info.next_event_time_defined != FMI2_FALSE)
                .then_some(info.next_event_time),
        }
    }
}

/// `fmi2StatusKind`: what `fmi2Get*Status` is asked about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StatusKind {
    /// `fmi2DoStepStatus`
    DoStepStatus,
    /// `fmi2PendingStatus`
    PendingStatus,
    /// `fmi2LastSuccessfulTime`
    LastSuccessfulTime,
    /// `fmi2Terminated`
    Terminated,
}

impl StatusKind {
    /// The C value.
    pub fn as_raw(self) -> Fmi2StatusKind {
        match self {
            StatusKind::DoStepStatus => 0,
            StatusKind::PendingStatus => 1,
            StatusKind::LastSuccessfulTime => 2,
            StatusKind::Terminated => 3,
        }
    }
}

/// Why an FMI call through [`Instance`] failed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FmiErrorKind {
    /// The FMU returned `fmi2Discard`, `fmi2Error` or `fmi2Fatal`; `message` is the last
    /// problem it logged during the call, if any.
    Status {
        /// The status returned.
        status: Status,
        /// The FMU's own explanation.
        message: Option<String>,
    },
    /// The FMU returned a value that is not an `fmi2Status`.
    UnknownStatus(c_int),
    /// An earlier call returned `fmi2Fatal`; the standard forbids any further call.
    AfterFatal,
    /// Two slices that must be equally long are not.
    LengthMismatch {
        /// Number of value references (or the other leading slice).
        expected: usize,
        /// Length of the slice that disagrees.
        actual: usize,
    },
    /// A string argument contains a NUL byte.
    InteriorNul {
        /// Its position in the argument slice.
        index: usize,
    },
    /// The FMU returned a NULL string or state pointer where it must return a value.
    NullPointer,
    /// The FMU state belongs to another instance.
    ForeignState,
    /// The worker process running the instance ([`crate::isolate`]) died during the call:
    /// the FMU crashed (a signal, `abort()`) or called `exit()`.
    WorkerDied {
        /// How the process ended, e.g. `was killed by signal 11 (SIGSEGV)`.
        cause: String,
        /// Calls sent to the worker together with this one (deferred `fmi2Set*`), any of
        /// which may have been running when it died.
        along: Option<&'static str>,
    },
    /// The function is optional and the model description does not declare it (its
    /// capability flag is false, or the interface that has it is not offered), so it was
    /// not loaded ([`Capabilities`]).
    NotProvided {
        /// The flag or element that would bring it, e.g. `canGetAndSetFMUstate`.
        flag: &'static str,
    },
    /// The worker process running the instance could not be reached, or answered with
    /// something that is not the protocol.
    Worker {
        /// What went wrong.
        message: String,
    },
    /// A value reference that names no variable of the type the call is for (the FMI 3.0
    /// binding's scalars, [`crate::flat`]).
    UnknownValueReference {
        /// The value reference.
        value_reference: u32,
    },
    /// A value does not fit the type it must be converted to (an FMI 3.0 `Int64` read as
    /// FMI 2.0's Integer, or an Integer set into an `UInt8`).
    OutOfRange {
        /// The variable.
        variable: String,
        /// The value.
        value: String,
        /// The type it does not fit.
        ty: &'static str,
    },
    /// A new value for an FMI 3.0 structural parameter that sizes arrays: the FMI 3.0 binding
    /// ([`crate::flat`]) sizes every array when the system is loaded (from the start values,
    /// or the values the system gives the structural parameters:
    /// [`crate::Fmu::set_structural`]), so only that value can be set during a run.
    StructuralParameter {
        /// The structural parameter.
        variable: String,
        /// The value asked for.
        value: i64,
        /// The value the arrays are sized by.
        start: i64,
    },
}

/// A failed FMI call: which instance, which function, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct FmiError {
    /// The instance name.
    pub instance: String,
    /// The C function, e.g. `fmi2DoStep`.
    pub function: &'static str,
    /// What went wrong.
    pub kind: FmiErrorKind,
}

impl FmiError {
    /// The status the FMU returned, when that is what failed.
    pub fn status(&self) -> Option<Status> {
        match self.kind {
            FmiErrorKind::Status { status, .. } => Some(status),
            _ => None,
        }
    }

    /// The message the FMU logged for this failure, if any.
    pub fn message(&self) -> Option<&str> {
        match &self.kind {
            FmiErrorKind::Status { message, .. } => message.as_deref(),
            _ => None,
        }
    }
}

impl fmt::Display for FmiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (instance, function) = (&self.instance, self.function);
        match &self.kind {
            FmiErrorKind::Status { status, message } => {
                // An FMI 3.0 call's status is named as FMI 3.0 names it.
                let status = if function.starts_with("fmi3") {
                    status.name().replacen("fmi2", "fmi3", 1)
                } else {
                    status.name().to_owned()
                };
                write!(f, "{function} of instance `{instance}` returned {status}")?;
                match message {
                    Some(m) => write!(f, ": {m}"),
                    None => Ok(()),
                }
            }
            FmiErrorKind::UnknownStatus(raw) => write!(
                f,
                "{function} of instance `{instance}` returned {raw}, which is not an fmi2Status"
            ),
            FmiErrorKind::AfterFatal => write!(
                f,
                "{function} not called on instance `{instance}`: an earlier call returned \
                 fmi2Fatal"
            ),
            FmiErrorKind::LengthMismatch { expected, actual } => write!(
                f,
                "{function} on instance `{instance}`: {expected} value references but {actual} \
                 values"
            ),
            FmiErrorKind::InteriorNul { index } => write!(
                f,
                "{function} on instance `{instance}`: string #{index} contains a NUL byte"
            ),
            FmiErrorKind::NullPointer => write!(
                f,
                "{function} of instance `{instance}` returned a NULL pointer"
            ),
            FmiErrorKind::ForeignState => write!(
                f,
                "{function} on instance `{instance}`: the FMU state belongs to another instance"
            ),
            FmiErrorKind::WorkerDied { cause, along } => {
                write!(f, "instance `{instance}` died in {function}")?;
                if let Some(other) = along {
                    write!(f, " (or in the {other} sent with it)")?;
                }
                write!(f, ": its worker process {cause}")
            }
            FmiErrorKind::Worker { message } => {
                write!(f, "{function} on instance `{instance}`: {message}")
            }
            FmiErrorKind::UnknownValueReference { value_reference } => write!(
                f,
                "{function} on instance `{instance}`: value reference {value_reference} names \
                 no variable of this type"
            ),
            FmiErrorKind::OutOfRange {
                variable,
                value,
                ty,
            } => write!(
                f,
                "{function} on instance `{instance}`: the value {value} of `{variable}` does not \
                 fit {ty}"
            ),
            FmiErrorKind::StructuralParameter {
                variable,
                value,
                start,
            } => write!(
                f,
                "{function} on instance `{instance}`: `{variable}` = {value} refused: `{variable}` \
                 is a structural parameter that sizes arrays, and this importer sizes them when \
                 it loads the system (from the start value or the value the system binds); \
                 `{variable}` stays {start} in this run"
            ),
            FmiErrorKind::NotProvided { flag } => write!(
                f,
                "{function} cannot be called on instance `{instance}`: the FMU does not \
                 provide it ({flag} is not declared in its modelDescription.xml)"
            ),
        }
    }
}

impl std::error::Error for FmiError {}

/// One message logged by an FMU.
#[derive(Debug, Clone, Copy)]
pub struct LogRecord<'a> {
    /// The instance name the FMU gave.
    pub instance_name: &'a str,
    /// The status of the message (an out-of-range value is reported as `Error`).
    pub status: Status,
    /// The category, e.g. `logStatusError`.
    pub category: &'a str,
    /// The formatted text.
    pub message: &'a str,
}

/// Where an instance's log messages go. Shared, because one sink can serve several
/// instances; `Send + Sync`, because an FMU may log from its own threads.
pub type LogSink = Arc<dyn Fn(&LogRecord<'_>) + Send + Sync>;

/// A sink that prints `[instance] category: message` on standard error.
pub fn stderr_sink() -> LogSink {
    Arc::new(|record: &LogRecord<'_>| {
        if record.status == Status::Ok {
            eprintln!(
                "[{}] {}: {}",
                record.instance_name, record.category, record.message
            );
        } else {
            eprintln!(
                "[{}] {} ({}): {}",
                record.instance_name, record.category, record.status, record.message
            );
        }
    })
}

/// Receives one line per FMI call when call tracing is on ([`Instance::set_call_trace`]):
/// `[instance] fmi2Xxx(arguments) -> status`, with the values read for `fmi2Get*`.
pub type CallTrace = Arc<dyn Fn(&str) + Send + Sync>;

/// A call trace that prints each line on standard error.
pub fn stderr_trace() -> CallTrace {
    Arc::new(|line: &str| eprintln!("{line}"))
}

/// A sink that drops everything.
pub fn null_sink() -> LogSink {
    Arc::new(|_: &LogRecord<'_>| {})
}

/// An owned log message, as kept by [`LogCollector`].
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// The instance name the FMU gave.
    pub instance_name: String,
    /// The status of the message.
    pub status: Status,
    /// The category.
    pub category: String,
    /// The formatted text.
    pub message: String,
}

/// Collects log messages in memory, for tests and for reporting after a failure.
#[derive(Debug, Clone, Default)]
pub struct LogCollector {
    lines: Arc<Mutex<Vec<LogLine>>>,
}

impl LogCollector {
    /// An empty collector.
    pub fn new() -> Self {
        Self::default()
    }

    /// A sink that appends to this collector.
    pub fn sink(&self) -> LogSink {
        let lines = Arc::clone(&self.lines);
        Arc::new(move |record: &LogRecord<'_>| {
            let line = LogLine {
                instance_name: record.instance_name.to_owned(),
                status: record.status,
                category: record.category.to_owned(),
                message: record.message.to_owned(),
            };
            match lines.lock() {
                Ok(mut guard) => guard.push(line),
                Err(poisoned) => poisoned.into_inner().push(line),
            }
        })
    }

    /// A copy of the messages so far.
    pub fn lines(&self) -> Vec<LogLine> {
        match self.lines.lock() {
            Ok(guard) => guard.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }
}

/// The plain, non-variadic receiver the C logger forwards to.
type SinkFn = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

/// What `componentEnvironment` points at. `#[repr(C)]` with the sink first, because
/// `logger.c` reads that first member to find its way back into Rust.
#[repr(C)]
struct LogContext {
    sink_fn: SinkFn,
    instance_name: String,
    sink: LogSink,
    has_problem: AtomicBool,
    problem: Mutex<Option<String>>,
}

impl LogContext {
    #[inline(always)]
    fn clear_problem(&self) {
        // A load first: the swap is a locked read-modify-write, and this runs before
        // every call while a problem is rare.
        if self.has_problem.load(Ordering::Relaxed) {
            self.forget_problem();
        }
    }

    #[cold]
    #[inline(never)]
    fn forget_problem(&self) {
        if self.has_problem.swap(false, Ordering::Relaxed) {
            let _ = self.take_problem();
        }
    }

    fn record_problem(&self, message: &str) {
        if let Ok(mut p) = self.problem.lock() {
            *p = Some(message.to_owned());
            self.has_problem.store(true, Ordering::Relaxed);
        }
    }

    fn take_problem(&self) -> Option<String> {
        self.has_problem.store(false, Ordering::Relaxed);
        self.problem.lock().ok().and_then(|mut p| p.take())
    }
}

/// Copies a C string that may be NULL or not UTF-8.
///
/// # Safety
/// `p` is NULL or points at a NUL-terminated string valid for the returned lifetime.
unsafe fn c_text<'a>(p: *const c_char) -> Cow<'a, str> {
    if p.is_null() {
        Cow::Borrowed("")
    } else {
        // SAFETY: non-null and NUL-terminated (caller's contract).
        unsafe { CStr::from_ptr(p) }.to_string_lossy()
    }
}

/// Receives every formatted FMU message. Never unwinds into C.
unsafe extern "C" fn log_sink(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the componentEnvironment we passed to fmi2Instantiate: a pointer
    // to a LogContext owned (through an Arc) by the Instance, which outlives every call
    // into the FMU; logger.c only calls us with that pointer.
    let context = unsafe { &*env.cast::<LogContext>() };
    // SAFETY: the FMU passes NULL or NUL-terminated strings valid during this call.
    let (instance_name, category, message) =
        unsafe { (c_text(instance_name), c_text(category), c_text(message)) };
    let status_value = Status::from_raw(status).unwrap_or(Status::Error);
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let is_problem = matches!(
            status_value,
            Status::Discard | Status::Error | Status::Fatal
        );
        if is_problem {
            context.record_problem(&message);
        }
        let name: &str = if instance_name.is_empty() {
            &context.instance_name
        } else {
            &instance_name
        };
        (context.sink)(&LogRecord {
            instance_name: name,
            status: status_value,
            category: &category,
            message: &message,
        });
    }));
}

/// A loaded FMU binary. Stays loaded while any [`Instance`] of it lives (they hold an
/// `Arc`), together with whatever `keep_alive` guards (the extraction folder).
pub struct Library {
    handle: *mut c_void,
    path: PathBuf,
    functions: Fmi2Functions,
    capabilities: Capabilities,
    fatal: AtomicBool,
    // Declared last: dropped after dlclose, so the folder outlives the mapping.
    _keep_alive: Option<Arc<dyn Any + Send + Sync>>,
}

// SAFETY: the handle and function pointers are plain addresses that may be used from any
// thread; FMI 2.0 allows different instances to be used on different threads, and the
// only mutable state here is an atomic.
unsafe impl Send for Library {}
// SAFETY: as above; `&Library` only exposes reads and the atomic flag.
unsafe impl Sync for Library {}

impl fmt::Debug for Library {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Library")
            .field("path", &self.path)
            .field("poisoned", &self.is_poisoned())
            .finish_non_exhaustive()
    }
}

/// Returns and clears the last `dlerror()` text.
fn dlerror_text() -> String {
    // SAFETY: dlerror has no preconditions; glibc keeps its buffer per thread.
    let p = unsafe { libc::dlerror() };
    if p.is_null() {
        "unknown dlopen error".to_owned()
    } else {
        // SAFETY: dlerror returns a NUL-terminated string valid until the next dl* call
        // on this thread; it is copied at once.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

impl Library {
    /// [`Library::load_with`] for a binary that claims every function of the common and
    /// Co-Simulation API ([`Capabilities::CO_SIMULATION_ALL`]).
    pub fn load(
        path: &Path,
        keep_alive: Option<Arc<dyn Any + Send + Sync>>,
    ) -> Result<Arc<Library>, Error> {
        Self::load_with(path, &Capabilities::CO_SIMULATION_ALL, keep_alive)
    }

    /// Loads a shared library with `RTLD_NOW | RTLD_LOCAL` and resolves the FMI 2.0
    /// functions that `capabilities` says it has (the first missing one is the error).
    /// `RTLD_NOW` makes unresolved dependencies fail here rather than at the first call;
    /// `RTLD_LOCAL` keeps two FMUs' identical symbol names apart.
    pub fn load_with(
        path: &Path,
        capabilities: &Capabilities,
        keep_alive: Option<Arc<dyn Any + Send + Sync>>,
    ) -> Result<Arc<Library>, Error> {
        Self::load_lenient(path, capabilities, &Capabilities::default(), keep_alive)
    }

    /// [`Library::load_with`], also resolving the functions of `lenient` that the binary
    /// has (those of an interface that may be asked for later; [`Library::require`] then
    /// refuses the ones it lacks).
    pub fn load_lenient(
        path: &Path,
        capabilities: &Capabilities,
        lenient: &Capabilities,
        keep_alive: Option<Arc<dyn Any + Send + Sync>>,
    ) -> Result<Arc<Library>, Error> {
        let c_path = CString::new(path.as_os_str().as_bytes()).map_err(|_| Error::InteriorNul {
            what: "library path",
            value: path.display().to_string(),
        })?;
        // Clear any stale error so the text we report belongs to this dlopen.
        // SAFETY: no preconditions.
        unsafe { libc::dlerror() };
        // SAFETY: `c_path` is NUL-terminated. Loading runs the library's initialisers,
        // which is inherent in running an FMU at all.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            return Err(Error::DlOpen {
                library: path.to_path_buf(),
                message: dlerror_text(),
            });
        }
        // SAFETY: `handle` was just returned by dlopen; the symbol names are those of the
        // FMI 2.0 standard, which fixes their signatures.
        match unsafe { Fmi2Functions::resolve(handle, path, capabilities, lenient) } {
            Ok(functions) => Ok(Arc::new(Library {
                handle,
                path: path.to_path_buf(),
                functions,
                capabilities: *capabilities,
                fatal: AtomicBool::new(false),
                _keep_alive: keep_alive,
            })),
            Err(e) => {
                // SAFETY: `handle` is live and nothing from it is in use.
                unsafe { libc::dlclose(handle) };
                Err(e)
            }
        }
    }

    /// The resolved function table.
    pub fn functions(&self) -> &Fmi2Functions {
        &self.functions
    }

    /// What the binary was loaded for: which optional functions were resolved.
    pub fn capabilities(&self) -> &Capabilities {
        &self.capabilities
    }

    /// [`Error::MissingSymbol`] for the first function `caps` needs that the binary lacks.
    pub fn require(&self, caps: &Capabilities) -> Result<(), Error> {
        match self.functions.first_missing(caps) {
            None => Ok(()),
            Some(symbol) => Err(Error::MissingSymbol {
                library: self.path.clone(),
                symbol,
            }),
        }
    }

    /// The shared library's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `fmi2GetTypesPlatform()`, normally `"default"`.
    pub fn types_platform(&self) -> String {
        // SAFETY: takes no arguments and may be called at any time; returns a static
        // string or NULL, copied at once.
        unsafe { c_text((self.functions.get_types_platform)()) }.into_owned()
    }

    /// `fmi2GetVersion()`, normally `"2.0"`.
    pub fn version(&self) -> String {
        // SAFETY: as for `types_platform`.
        unsafe { c_text((self.functions.get_version)()) }.into_owned()
    }

    /// True once any call into this library returned `fmi2Fatal`.
    pub fn is_poisoned(&self) -> bool {
        self.fatal.load(Ordering::Relaxed)
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        // SAFETY: the handle is live and no Instance (each holds an Arc) remains.
        unsafe { libc::dlclose(self.handle) };
    }
}

/// Arguments of [`Instance::instantiate`].
#[derive(Clone)]
pub struct InstantiateArgs<'a> {
    /// The instance name, used in log messages.
    pub instance_name: &'a str,
    /// `fmi2CoSimulation` or `fmi2ModelExchange` (this layer only drives the former).
    pub fmu_type: Fmi2Type,
    /// The model description's `guid`.
    pub guid: &'a str,
    /// A `file://` URI of the extracted `resources` folder.
    pub resource_location: &'a str,
    /// Whether the FMU may show a window.
    pub visible: bool,
    /// Whether debug logging starts on.
    pub logging_on: bool,
    /// Where log messages go.
    pub log_sink: LogSink,
}

static NEXT_INSTANCE_ID: AtomicU64 = AtomicU64::new(1);

/// A saved FMU state from `fmi2GetFMUstate` or `fmi2DeSerializeFMUstate`. Only the
/// instance that made it can use or free it; free it with [`Instance::free_fmu_state`]
/// (a state that is merely dropped is leaked, since freeing needs the instance).
#[derive(Debug)]
pub struct FmuState {
    pointer: Fmi2FmuState,
    owner: u64,
}

impl FmuState {
    /// The raw pointer, for illegal-call tests.
    pub fn as_raw(&self) -> Fmi2FmuState {
        self.pointer
    }
}

/// One FMU instance (one `fmi2Instantiate`), freed with `fmi2FreeInstance` on drop.
///
/// Methods that report a status return `Ok` for `fmi2OK`, `fmi2Warning` and
/// `fmi2Pending`, and an [`FmiError`] carrying the FMU's last logged problem for
/// `fmi2Discard`, `fmi2Error`, `fmi2Fatal` and out-of-range values.
pub struct Instance {
    component: Fmi2Component,
    id: u64,
    name: String,
    library: Arc<Library>,
    // The FMU may keep pointers to these until fmi2FreeInstance; Drop frees the
    // component before the fields drop.
    callbacks: Box<Fmi2CallbackFunctions>,
    log: Arc<LogContext>,
    _strings: [CString; 3],
    trace: Option<CallTrace>,
    /// The communication point of the next call, for the crash report ([`crate::os`]):
    /// NaN before fmi2SetupExperiment, then the start time, then the end of the last step.
    time: f64,
}

// SAFETY: FMI 2.0 lets an instance be used from any thread as long as calls on it are not
// concurrent; `Instance` is not `Sync` (it holds raw pointers), so `&Instance` cannot be
// shared across threads, and every field it owns may move with it.
unsafe impl Send for Instance {}

impl fmt::Debug for Instance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("library", &self.library.path)
            .finish_non_exhaustive()
    }
}

fn c_string(what: &'static str, value: &str) -> Result<CString, Error> {
    CString::new(value).map_err(|_| Error::InteriorNul {
        what,
        value: value.to_owned(),
    })
}

fn c_bool(b: bool) -> Fmi2Boolean {
    if b { FMI2_TRUE } else { FMI2_FALSE }
}

impl Instance {
    /// Calls `fmi2Instantiate` with our logger (messages go to `args.log_sink`) and
    /// `calloc`/`free` as the memory callbacks.
    pub fn instantiate(
        library: &Arc<Library>,
        args: InstantiateArgs<'_>,
    ) -> Result<Instance, Error> {
        let name = c_string("instance name", args.instance_name)?;
        let guid = c_string("GUID", args.guid)?;
        let resources = c_string("resource location", args.resource_location)?;
        let log = Arc::new(LogContext {
            sink_fn: log_sink,
            instance_name: args.instance_name.to_owned(),
            sink: args.log_sink,
            has_problem: AtomicBool::new(false),
            problem: Mutex::new(None),
        });
        let callbacks = Box::new(Fmi2CallbackFunctions {
            logger: Some(cosim_fmi2_logger),
            allocate_memory: Some(libc::calloc),
            free_memory: Some(libc::free),
            step_finished: None,
            component_environment: Arc::as_ptr(&log).cast_mut().cast(),
        });
        if library.is_poisoned() {
            return Err(Error::Instantiate {
                library: library.path.clone(),
                instance: args.instance_name.to_owned(),
                message: Some("an earlier call into this FMU returned fmi2Fatal".to_owned()),
            });
        }
        // SAFETY: every pointer is valid and NUL-terminated where required, and
        // `callbacks`, `log` and the strings are moved into the Instance, which keeps
        // them alive until after fmi2FreeInstance.
        let component = os::in_call(
            args.instance_name,
            &"fmi2Instantiate",
            f64::NAN,
            || unsafe {
                (library.functions.instantiate)(
                    name.as_ptr(),
                    args.fmu_type,
                    guid.as_ptr(),
                    resources.as_ptr(),
                    &*callbacks,
                    c_bool(args.visible),
                    c_bool(args.logging_on),
                )
            },
        );
        if component.is_null() {
            return Err(Error::Instantiate {
                library: library.path.clone(),
                instance: args.instance_name.to_owned(),
                message: log.take_problem(),
            });
        }
        Ok(Instance {
            component,
            id: NEXT_INSTANCE_ID.fetch_add(1, Ordering::Relaxed),
            name: args.instance_name.to_owned(),
            library: Arc::clone(library),
            callbacks,
            log,
            _strings: [name, guid, resources],
            trace: None,
            time: f64::NAN,
        })
    }

    /// Traces every later call on this instance (`None` stops tracing). The trace costs a
    /// branch per call when off; the text is only built when it is on.
    pub fn set_call_trace(&mut self, trace: Option<CallTrace>) {
        self.trace = trace;
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The library this instance came from.
    pub fn library(&self) -> &Arc<Library> {
        &self.library
    }

    /// The raw function table, for calls the safe API will not make (illegal-call tests).
    pub fn raw(&self) -> &Fmi2Functions {
        &self.library.functions
    }

    /// The raw `fmi2Component`, to pass to [`Instance::raw`] functions.
    pub fn component(&self) -> Fmi2Component {
        self.component
    }

    /// The callback table handed to the FMU, for tests that inspect it.
    pub fn callbacks(&self) -> &Fmi2CallbackFunctions {
        &self.callbacks
    }

    fn error(&self, function: &'static str, kind: FmiErrorKind) -> FmiError {
        FmiError {
            instance: self.name.clone(),
            function,
            kind,
        }
    }

    /// An optional function, or [`FmiErrorKind::NotProvided`] when the model description
    /// does not declare it ([`Capabilities`]).
    fn provided<T>(&self, function: &'static str, f: Option<T>) -> Result<T, FmiError> {
        f.ok_or_else(|| {
            self.error(
                function,
                FmiErrorKind::NotProvided {
                    flag: flag_of(function).unwrap_or("a capability flag"),
                },
            )
        })
    }

    /// Refuses calls after fmi2Fatal and forgets problems logged by earlier calls.
    #[inline(always)]
    fn ready(&self, function: &'static str) -> Result<(), FmiError> {
        if self.library.is_poisoned() {
            return Err(self.cold_error(function, FmiErrorKind::AfterFatal));
        }
        self.log.clear_problem();
        Ok(())
    }

    /// [`Instance::error`] on a path the calls rarely take, kept out of their code.
    #[cold]
    #[inline(never)]
    fn cold_error(&self, function: &'static str, kind: FmiErrorKind) -> FmiError {
        self.error(function, kind)
    }

    /// [`Instance::check`], and one trace line `[instance] function(args) -> status` when
    /// tracing is on (`args` is only evaluated then).
    #[inline(always)]
    fn traced(
        &self,
        function: &'static str,
        raw: Fmi2Status,
        args: impl Fn() -> String,
    ) -> Result<Status, FmiError> {
        self.traced_out(function, raw, args, String::new)
    }

    /// [`Instance::traced`] for calls that return values: the line ends with `: values`.
    #[inline(always)]
    fn traced_out(
        &self,
        function: &'static str,
        raw: Fmi2Status,
        args: impl Fn() -> String,
        out: impl Fn() -> String,
    ) -> Result<Status, FmiError> {
        if self.trace.is_some() {
            self.trace_call(function, raw, &args, &out);
        }
        self.check(function, raw)
    }

    /// The trace line of [`Instance::traced_out`], out of the calls' way.
    #[cold]
    #[inline(never)]
    fn trace_call(
        &self,
        function: &'static str,
        raw: Fmi2Status,
        args: &dyn Fn() -> String,
        out: &dyn Fn() -> String,
    ) {
        if let Some(trace) = &self.trace {
            let status = Status::from_raw(raw).map_or_else(|| raw.to_string(), |s| s.to_string());
            let out = out();
            let sep = if out.is_empty() { "" } else { ": " };
            trace(&format!(
                "[{}] {function}({}) -> {status}{sep}{out}",
                self.name,
                args()
            ));
        }
    }

    #[inline]
    fn check(&self, function: &'static str, raw: Fmi2Status) -> Result<Status, FmiError> {
        // fmi2OK, the usual answer, without the match below (once per call in the loop).
        if raw == FMI2_OK {
            return Ok(Status::Ok);
        }
        self.check_other(function, raw)
    }

    /// [`Instance::check`] of any status but fmi2OK.
    #[cold]
    #[inline(never)]
    fn check_other(&self, function: &'static str, raw: Fmi2Status) -> Result<Status, FmiError> {
        match Status::from_raw(raw) {
            Some(s @ (Status::Ok | Status::Warning | Status::Pending)) => Ok(s),
            Some(status) => {
                if status == Status::Fatal {
                    self.library.fatal.store(true, Ordering::Relaxed);
                }
                Err(self.error(
                    function,
                    FmiErrorKind::Status {
                        status,
                        message: self.log.take_problem(),
                    },
                ))
            }
            None => Err(self.error(function, FmiErrorKind::UnknownStatus(raw))),
        }
    }

    fn same_len(
        &self,
        function: &'static str,
        expected: usize,
        actual: usize,
    ) -> Result<(), FmiError> {
        if expected == actual {
            Ok(())
        } else {
            Err(self.cold_error(function, FmiErrorKind::LengthMismatch { expected, actual }))
        }
    }

    fn own_state(&self, function: &'static str, state: &FmuState) -> Result<(), FmiError> {
        if state.owner == self.id {
            Ok(())
        } else {
            Err(self.error(function, FmiErrorKind::ForeignState))
        }
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: &[&str],
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetDebugLogging";
        self.ready(F)?;
        let owned = categories
            .iter()
            .enumerate()
            .map(|(index, c)| {
                CString::new(*c).map_err(|_| self.error(F, FmiErrorKind::InteriorNul { index }))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `pointers` holds `len` valid strings that outlive the call.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().set_debug_logging)(
                self.component,
                c_bool(logging_on),
                pointers.len(),
                pointers.as_ptr(),
            )
        });
        self.traced(F, raw, || {
            format!("loggingOn={logging_on}, categories={categories:?}")
        })
    }

    /// `fmi2SetupExperiment`; `None` means "not defined".
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetupExperiment";
        self.ready(F)?;
        self.time = start_time;
        // SAFETY: plain values on a live component.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().setup_experiment)(
                self.component,
                c_bool(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                c_bool(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        });
        self.traced(F, raw, || {
            format!(
                "toleranceDefined={}, tolerance={}, startTime={start_time}, stopTimeDefined={}, stopTime={}",
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                stop_time.is_some(),
                stop_time.unwrap_or(0.0)
            )
        })
    }

    fn simple_call(
        &mut self,
        name: &'static &'static str,
        f: unsafe extern "C" fn(Fmi2Component) -> Fmi2Status,
    ) -> Result<Status, FmiError> {
        let function: &'static str = name;
        self.ready(function)?;
        // SAFETY: `f` is one of the table's `(fmi2Component) -> fmi2Status` functions and
        // the component is live.
        let raw = os::in_call(&self.name, name, self.time, || unsafe { f(self.component) });
        self.traced(function, raw, String::new)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().enter_initialization_mode;
        self.simple_call(&"fmi2EnterInitializationMode", f)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().exit_initialization_mode;
        self.simple_call(&"fmi2ExitInitializationMode", f)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().terminate;
        self.simple_call(&"fmi2Terminate", f)
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().reset;
        self.simple_call(&"fmi2Reset", f)
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&mut self) -> Result<Status, FmiError> {
        let f = self.provided("fmi2CancelStep", self.raw().cancel_step)?;
        self.simple_call(&"fmi2CancelStep", f)
    }

    /// `fmi2DoStep` from `current_time` over `step_size`.
    pub fn do_step(
        &mut self,
        current_time: f64,
        step_size: f64,
        no_set_fmu_state_prior: bool,
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2DoStep";
        self.ready(F)?;
        let f = self.provided(F, self.raw().do_step)?;
        // SAFETY: plain values on a live component.
        let raw = os::in_call(&self.name, &F, current_time, || unsafe {
            f(
                self.component,
                current_time,
                step_size,
                c_bool(no_set_fmu_state_prior),
            )
        });
        let status = self.traced(F, raw, || {
            format!(
                "currentCommunicationPoint={current_time}, communicationStepSize={step_size}, \
                 noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior}"
            )
        })?;
        self.time = current_time + step_size;
        Ok(status)
    }

    /// `fmi2EnterEventMode` (Model Exchange).
    pub fn enter_event_mode(&mut self) -> Result<Status, FmiError> {
        let f = self.provided("fmi2EnterEventMode", self.raw().enter_event_mode)?;
        self.simple_call(&"fmi2EnterEventMode", f)
    }

    /// `fmi2EnterContinuousTimeMode` (Model Exchange).
    pub fn enter_continuous_time_mode(&mut self) -> Result<Status, FmiError> {
        let f = self.provided(
            "fmi2EnterContinuousTimeMode",
            self.raw().enter_continuous_time_mode,
        )?;
        self.simple_call(&"fmi2EnterContinuousTimeMode", f)
    }

    /// `fmi2NewDiscreteStates` (Model Exchange): one step of the event iteration.
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, FmiError> {
        const F: &str = "fmi2NewDiscreteStates";
        self.ready(F)?;
        let f = self.provided(F, self.raw().new_discrete_states)?;
        let mut info = Fmi2EventInfo::default();
        // SAFETY: `info` is a valid, writable fmi2EventInfo.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, &mut info)
        });
        self.traced_out(F, raw, String::new, || format!("{info:?}"))?;
        Ok(EventInfo::from_raw(&info))
    }

    /// `fmi2CompletedIntegratorStep` (Model Exchange): `(enterEventMode,
    /// terminateSimulation)`.
    pub fn completed_integrator_step(
        &mut self,
        no_set_fmu_state_prior: bool,
    ) -> Result<(bool, bool), FmiError> {
        const F: &str = "fmi2CompletedIntegratorStep";
        self.ready(F)?;
        let f = self.provided(F, self.raw().completed_integrator_step)?;
        let (mut enter, mut terminate) = (FMI2_FALSE, FMI2_FALSE);
        // SAFETY: valid out-parameters.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.component,
                c_bool(no_set_fmu_state_prior),
                &mut enter,
                &mut terminate,
            )
        });
        self.traced_out(
            F,
            raw,
            || format!("noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior}"),
            || format!("enterEventMode={enter}, terminateSimulation={terminate}"),
        )?;
        Ok((enter != FMI2_FALSE, terminate != FMI2_FALSE))
    }

    /// `fmi2SetTime` (Model Exchange).
    pub fn set_time(&mut self, time: f64) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetTime";
        self.ready(F)?;
        let f = self.provided(F, self.raw().set_time)?;
        self.time = time;
        // SAFETY: a plain value on a live component.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, time)
        });
        self.traced(F, raw, || format!("time={time}"))
    }

    /// `fmi2SetContinuousStates` (Model Exchange).
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetContinuousStates";
        self.ready(F)?;
        let f = self.provided(F, self.raw().set_continuous_states)?;
        // SAFETY: `x` holds `x.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, x.as_ptr(), x.len())
        });
        self.traced(F, raw, || format!("x={x:?}"))
    }

    /// One of the Model Exchange calls that fill an array of Reals.
    fn get_reals(
        &self,
        function: &'static &'static str,
        f: Option<unsafe extern "C" fn(Fmi2Component, *mut Fmi2Real, usize) -> Fmi2Status>,
        values: &mut [f64],
    ) -> Result<Status, FmiError> {
        let name: &'static str = function;
        self.ready(name)?;
        let f = self.provided(name, f)?;
        // SAFETY: `values` holds `values.len()` writable elements.
        let raw = os::in_call(&self.name, function, self.time, || unsafe {
            f(self.component, values.as_mut_ptr(), values.len())
        });
        self.traced_out(
            name,
            raw,
            || format!("n={}", values.len()),
            || format!("{values:?}"),
        )
    }

    /// `fmi2GetContinuousStates` (Model Exchange) into `x`.
    pub fn get_continuous_states(&self, x: &mut [f64]) -> Result<Status, FmiError> {
        self.get_reals(
            &"fmi2GetContinuousStates",
            self.raw().get_continuous_states,
            x,
        )
    }

    /// `fmi2GetDerivatives` (Model Exchange) into `dx`.
    pub fn get_derivatives(&self, dx: &mut [f64]) -> Result<Status, FmiError> {
        self.get_reals(&"fmi2GetDerivatives", self.raw().get_derivatives, dx)
    }

    /// `fmi2GetEventIndicators` (Model Exchange) into `z`.
    pub fn get_event_indicators(&self, z: &mut [f64]) -> Result<Status, FmiError> {
        self.get_reals(
            &"fmi2GetEventIndicators",
            self.raw().get_event_indicators,
            z,
        )
    }

    /// `fmi2GetNominalsOfContinuousStates` (Model Exchange) into `nominals`.
    pub fn get_nominals_of_continuous_states(
        &self,
        nominals: &mut [f64],
    ) -> Result<Status, FmiError> {
        self.get_reals(
            &"fmi2GetNominalsOfContinuousStates",
            self.raw().get_nominals_of_continuous_states,
            nominals,
        )
    }

    /// `fmi2GetReal` of `vrs` into `values` (equal lengths).
    pub fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> Result<Status, FmiError> {
        const F: &str = "fmi2GetReal";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        });
        self.traced_out(F, raw, || format!("vr={vrs:?}"), || format!("{values:?}"))
    }

    /// `fmi2GetInteger` of `vrs` into `values` (equal lengths).
    pub fn get_integer(&self, vrs: &[u32], values: &mut [i32]) -> Result<Status, FmiError> {
        const F: &str = "fmi2GetInteger";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().get_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        });
        self.traced_out(F, raw, || format!("vr={vrs:?}"), || format!("{values:?}"))
    }

    /// `fmi2GetBoolean` of `vrs` into `values` (equal lengths).
    pub fn get_boolean(&self, vrs: &[u32], values: &mut [bool]) -> Result<Status, FmiError> {
        const F: &str = "fmi2GetBoolean";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let mut ints = vec![FMI2_FALSE; vrs.len()];
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().get_boolean)(self.component, vrs.as_ptr(), vrs.len(), ints.as_mut_ptr())
        });
        let status = self.traced_out(F, raw, || format!("vr={vrs:?}"), || format!("{ints:?}"))?;
        for (v, i) in values.iter_mut().zip(&ints) {
            *v = *i != FMI2_FALSE;
        }
        Ok(status)
    }

    /// `fmi2GetString` of `vrs`; the strings are copied before any further call.
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>, FmiError> {
        const F: &str = "fmi2GetString";
        self.ready(F)?;
        let mut pointers: Vec<Fmi2String> = vec![ptr::null(); vrs.len()];
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().get_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_mut_ptr(),
            )
        });
        self.traced(F, raw, || format!("vr={vrs:?}"))?;
        pointers
            .iter()
            .map(|&p| {
                if p.is_null() {
                    Err(self.error(F, FmiErrorKind::NullPointer))
                } else {
                    // SAFETY: non-null strings returned by fmi2GetString are valid until
                    // the next call on this instance; copied at once.
                    Ok(unsafe { c_text(p) }.into_owned())
                }
            })
            .collect()
    }

    /// `fmi2SetReal` of `vrs` to `values` (equal lengths).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetReal";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        });
        self.traced(F, raw, || format!("vr={vrs:?}, value={values:?}"))
    }

    /// `fmi2SetInteger` of `vrs` to `values` (equal lengths).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetInteger";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        });
        self.traced(F, raw, || format!("vr={vrs:?}, value={values:?}"))
    }

    /// `fmi2SetBoolean` of `vrs` to `values` (equal lengths).
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetBoolean";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let ints: Vec<Fmi2Boolean> = values.iter().map(|&b| c_bool(b)).collect();
        // SAFETY: both buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().set_boolean)(self.component, vrs.as_ptr(), vrs.len(), ints.as_ptr())
        });
        self.traced(F, raw, || format!("vr={vrs:?}, value={values:?}"))
    }

    /// `fmi2SetString` of `vrs` to `values` (equal lengths, no NUL bytes).
    pub fn set_string<S: AsRef<str>>(
        &mut self,
        vrs: &[u32],
        values: &[S],
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetString";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let owned = values
            .iter()
            .enumerate()
            .map(|(index, s)| {
                CString::new(s.as_ref())
                    .map_err(|_| self.error(F, FmiErrorKind::InteriorNul { index }))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both buffers hold `vrs.len()` elements; the strings outlive the call.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            (self.raw().set_string)(self.component, vrs.as_ptr(), vrs.len(), pointers.as_ptr())
        });
        self.traced(F, raw, || {
            let v: Vec<&str> = values.iter().map(AsRef::as_ref).collect();
            format!("vr={vrs:?}, value={v:?}")
        })
    }

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_fmu_state(&mut self) -> Result<FmuState, FmiError> {
        const F: &str = "fmi2GetFMUstate";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_fmu_state)?;
        let mut pointer: Fmi2FmuState = ptr::null_mut();
        // SAFETY: `pointer` is a valid out-parameter holding NULL, which asks for a new
        // state.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, &mut pointer)
        });
        self.traced(F, raw, String::new)?;
        if pointer.is_null() {
            return Err(self.error(F, FmiErrorKind::NullPointer));
        }
        Ok(FmuState {
            pointer,
            owner: self.id,
        })
    }

    /// `fmi2SetFMUstate`.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetFMUstate";
        self.ready(F)?;
        let f = self.provided(F, self.raw().set_fmu_state)?;
        self.own_state(F, state)?;
        // SAFETY: the state was made by this instance and not freed (it is consumed by
        // free_fmu_state).
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, state.pointer)
        });
        self.traced(F, raw, String::new)
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_fmu_state(&mut self, state: FmuState) -> Result<Status, FmiError> {
        const F: &str = "fmi2FreeFMUstate";
        self.ready(F)?;
        let f = self.provided(F, self.raw().free_fmu_state)?;
        self.own_state(F, &state)?;
        let mut pointer = state.pointer;
        // SAFETY: the state was made by this instance and is freed exactly once (it is
        // consumed here).
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, &mut pointer)
        });
        self.traced(F, raw, String::new)
    }

    /// `fmi2SerializedFMUstateSize` then `fmi2SerializeFMUstate`.
    pub fn serialize_fmu_state(&self, state: &FmuState) -> Result<Vec<u8>, FmiError> {
        self.ready("fmi2SerializedFMUstateSize")?;
        self.own_state("fmi2SerializeFMUstate", state)?;
        let size_of_state = self.provided(
            "fmi2SerializedFMUstateSize",
            self.raw().serialized_fmu_state_size,
        )?;
        let serialize = self.provided("fmi2SerializeFMUstate", self.raw().serialize_fmu_state)?;
        let mut size: usize = 0;
        // SAFETY: live component and state, valid out-parameter.
        let raw = os::in_call(
            &self.name,
            &"fmi2SerializedFMUstateSize",
            self.time,
            || unsafe { size_of_state(self.component, state.pointer, &mut size) },
        );
        self.check("fmi2SerializedFMUstateSize", raw)?;
        let mut bytes = vec![0u8; size];
        self.ready("fmi2SerializeFMUstate")?;
        // SAFETY: `bytes` has exactly `size` bytes, the size the FMU asked for.
        let raw = os::in_call(&self.name, &"fmi2SerializeFMUstate", self.time, || unsafe {
            serialize(
                self.component,
                state.pointer,
                bytes.as_mut_ptr().cast(),
                size,
            )
        });
        self.check("fmi2SerializeFMUstate", raw)?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate` into a new state.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState, FmiError> {
        const F: &str = "fmi2DeSerializeFMUstate";
        self.ready(F)?;
        let f = self.provided(F, self.raw().deserialize_fmu_state)?;
        let mut pointer: Fmi2FmuState = ptr::null_mut();
        // SAFETY: `bytes` is valid for its length; `pointer` holds NULL, which asks for a
        // new state.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.component,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut pointer,
            )
        });
        self.traced(F, raw, || format!("size={}", bytes.len()))?;
        if pointer.is_null() {
            return Err(self.error(F, FmiErrorKind::NullPointer));
        }
        Ok(FmuState {
            pointer,
            owner: self.id,
        })
    }

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J · dv_known`.
    pub fn get_directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2GetDirectionalDerivative";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_directional_derivative)?;
        self.same_len(F, knowns.len(), dv_known.len())?;
        self.same_len(F, unknowns.len(), dv_unknown.len())?;
        // SAFETY: each buffer holds the number of elements passed with it.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.component,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        });
        self.check(F, raw)
    }

    /// `fmi2SetRealInputDerivatives` (all three slices equally long).
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2SetRealInputDerivatives";
        self.ready(F)?;
        let f = self.provided(F, self.raw().set_real_input_derivatives)?;
        self.same_len(F, vrs.len(), orders.len())?;
        self.same_len(F, vrs.len(), values.len())?;
        // SAFETY: all buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        });
        self.check(F, raw)
    }

    /// `fmi2GetRealOutputDerivatives` (all three slices equally long).
    pub fn get_real_output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_real_output_derivatives)?;
        self.same_len(F, vrs.len(), orders.len())?;
        self.same_len(F, vrs.len(), values.len())?;
        // SAFETY: all buffers hold `vrs.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_mut_ptr(),
            )
        });
        self.check(F, raw)
    }

    /// `fmi2GetStatus`: the status asked about (the call's own status is checked).
    pub fn get_status(&self, kind: StatusKind) -> Result<Status, FmiError> {
        const F: &str = "fmi2GetStatus";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_status)?;
        let mut value: Fmi2Status = FMI2_OK;
        // SAFETY: valid out-parameter.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, kind.as_raw(), &mut value)
        });
        self.traced(F, raw, || format!("{kind:?}"))?;
        Status::from_raw(value).ok_or_else(|| self.error(F, FmiErrorKind::UnknownStatus(value)))
    }

    /// `fmi2GetRealStatus` (e.g. `LastSuccessfulTime`).
    pub fn get_real_status(&self, kind: StatusKind) -> Result<f64, FmiError> {
        const F: &str = "fmi2GetRealStatus";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_real_status)?;
        let mut value: Fmi2Real = 0.0;
        // SAFETY: valid out-parameter.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, kind.as_raw(), &mut value)
        });
        self.traced_out(F, raw, || format!("{kind:?}"), || value.to_string())?;
        Ok(value)
    }

    /// `fmi2GetIntegerStatus`.
    pub fn get_integer_status(&self, kind: StatusKind) -> Result<i32, FmiError> {
        const F: &str = "fmi2GetIntegerStatus";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_integer_status)?;
        let mut value: Fmi2Integer = 0;
        // SAFETY: valid out-parameter.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, kind.as_raw(), &mut value)
        });
        self.traced_out(F, raw, || format!("{kind:?}"), || value.to_string())?;
        Ok(value)
    }

    /// `fmi2GetBooleanStatus` (e.g. `Terminated`).
    pub fn get_boolean_status(&self, kind: StatusKind) -> Result<bool, FmiError> {
        const F: &str = "fmi2GetBooleanStatus";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_boolean_status)?;
        let mut value: Fmi2Boolean = FMI2_FALSE;
        // SAFETY: valid out-parameter.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, kind.as_raw(), &mut value)
        });
        self.traced_out(F, raw, || format!("{kind:?}"), || value.to_string())?;
        Ok(value != FMI2_FALSE)
    }

    /// `fmi2GetStringStatus` (e.g. `PendingStatus`); copied at once.
    pub fn get_string_status(&self, kind: StatusKind) -> Result<String, FmiError> {
        const F: &str = "fmi2GetStringStatus";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_string_status)?;
        let mut value: Fmi2String = ptr::null();
        // SAFETY: valid out-parameter.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.component, kind.as_raw(), &mut value)
        });
        self.traced(F, raw, || format!("{kind:?}"))?;
        if value.is_null() {
            return Err(self.error(F, FmiErrorKind::NullPointer));
        }
        // SAFETY: a non-null string from the FMU, valid until its next call; copied now.
        Ok(unsafe { c_text(value) }.into_owned())
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // After fmi2Fatal the standard allows no further call, not even this one: leak.
        if !self.library.is_poisoned() {
            // SAFETY: the component is live and freed exactly once; the callbacks, log
            // context and strings it may reference are still alive (fields drop later).
            os::in_call(&self.name, &"fmi2FreeInstance", self.time, || unsafe {
                (self.library.functions.free_instance)(self.component)
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symbol_table_lists_every_function() {
        assert_eq!(SYMBOLS.len(), 44);
        assert_eq!(
            required_symbols(&Capabilities::CO_SIMULATION_ALL),
            SYMBOLS[..34].to_vec()
        );
        let common = required_symbols(&Capabilities::default());
        assert_eq!(common.len(), 18);
        let me = Capabilities {
            model_exchange: true,
            ..Capabilities::default()
        };
        assert_eq!(required_symbols(&me)[18..], functions::SYMBOLS_ME[..]);
        assert_eq!(flag_of("fmi2GetFMUstate"), Some("canGetAndSetFMUstate"));
        assert_eq!(flag_of("fmi2DoStep"), Some("<CoSimulation>"));
        assert_eq!(flag_of("fmi2GetReal"), None);
        assert_eq!(SYMBOLS[0], "fmi2GetTypesPlatform");
        assert!(SYMBOLS.contains(&"fmi2DoStep"));
        assert!(SYMBOLS.contains(&"fmi2GetStringStatus"));
    }

    #[test]
    fn statuses_round_trip() {
        for raw in 0..6 {
            assert_eq!(Status::from_raw(raw).map(Status::as_raw), Some(raw));
        }
        assert_eq!(Status::from_raw(6), None);
        assert_eq!(Status::from_raw(-1), None);
    }
}
