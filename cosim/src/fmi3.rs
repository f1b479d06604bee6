//! The FMI 3.0 C API: a `dlopen`ed function table and a safe [`Instance`] that presents the
//! FMU as FMI 2.0-shaped scalars ([`crate::flat`]), so that the master, the plan and the
//! Model Exchange stepper drive it as they drive an FMI 2.0 instance.
//!
//! With [`crate::fmi2`] and [`crate::os`] the only modules with `unsafe` code, under the
//! same rules as `fmi2`: the functions the model description says the binary has are
//! resolved at load time (the common ones, those of the interfaces it offers, the FMU-state
//! functions when `canGetAndSetFMUState` / `canSerializeFMUState` say so; a missing one is
//! an error naming it), a call of a function that was not resolved fails naming its flag,
//! every FFI call runs inside `os::in_call`, slice lengths are checked before pointers go
//! to C, every status is checked (values outside the enum included), after `fmi3Fatal` no
//! further call reaches the binary, and strings coming back are copied at once. The logger
//! callback (FMI 3.0's is not variadic) runs under `catch_unwind`.
//!
//! # Values
//!
//! The `get_*` / `set_*` methods take the synthetic value references of
//! [`crate::flat::Flat`]: one per array element. A call groups the elements by FMI 3.0
//! variable and makes one `fmi3Get<Type>` / `fmi3Set<Type>` per type with each variable
//! once and all its elements. A set that gives only some elements of an array fills the
//! others from what was last set (or the start values), since FMI 3.0 sets whole arrays.
//! Real is `Float64` or `Float32`, Integer any of `Int8` .. `UInt64` and `Enumeration`
//! (converted to and from `i32`, out-of-range values refused naming the variable).
//!
//! # Co-Simulation
//!
//! `fmi3InstantiateCoSimulation` with `eventModeUsed = false` and `earlyReturnAllowed =
//! false`: the FMU handles its events inside `fmi3DoStep`. A step that returns
//! `terminateSimulation = true` is reported as FMI 2.0's: `do_step` fails with
//! `Discard`, and [`Instance::get_boolean_status`] (`Terminated`) and
//! [`Instance::get_real_status`] (`LastSuccessfulTime`) then answer from the step's
//! outputs, so the master ends the run normally at `lastSuccessfulTime` on the path it takes
//! for FMI 2.0.

use std::any::Any;
use std::borrow::Cow;
use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_void};
use std::fmt;
use std::os::unix::ffi::OsStrExt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use fmi3_abi::functions::*;
pub use fmi3_abi::*;
use model_description::fmi3::{self as md3, VariableType};

use crate::error::Error;
use crate::flat::Flat;
use crate::fmi2::{
    CallTrace, EventInfo, FmiError, FmiErrorKind, LogRecord, LogSink, Status, StatusKind,
};
use crate::os;

/// What a binary's model description says it offers, which decides the functions resolved
/// (as [`crate::fmi2::Capabilities`] for FMI 2.0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Capabilities {
    /// `<CoSimulation>`: `fmi3InstantiateCoSimulation`, `fmi3DoStep`.
    pub co_simulation: bool,
    /// `<ModelExchange>`: `fmi3InstantiateModelExchange` and the Model Exchange functions.
    pub model_exchange: bool,
    /// `canGetAndSetFMUState`: `fmi3GetFMUState`, `fmi3SetFMUState`, `fmi3FreeFMUState`.
    pub get_and_set_fmu_state: bool,
    /// `canSerializeFMUState`: the three serialization functions.
    pub serialize_fmu_state: bool,
}

impl Capabilities {
    /// The capabilities of the binary `identifier` of `md`: the union over the interfaces
    /// that use this identifier.
    pub fn of(md: &md3::ModelDescription, identifier: &str) -> Capabilities {
        let mut c = Capabilities::default();
        if let Some(cs) = md
            .co_simulation
            .as_ref()
            .filter(|cs| cs.model_identifier == identifier)
        {
            c.co_simulation = true;
            c.get_and_set_fmu_state |= cs.can_get_and_set_fmu_state;
            c.serialize_fmu_state |= cs.can_serialize_fmu_state;
        }
        if let Some(me) = md
            .model_exchange
            .as_ref()
            .filter(|me| me.model_identifier == identifier)
        {
            c.model_exchange = true;
            c.get_and_set_fmu_state |= me.can_get_and_set_fmu_state;
            c.serialize_fmu_state |= me.can_serialize_fmu_state;
        }
        c
    }

    fn flag(group: &str) -> &'static str {
        match group {
            "co_simulation" => "<CoSimulation>",
            "model_exchange" => "<ModelExchange>",
            "get_and_set_fmu_state" => "canGetAndSetFMUState",
            "serialize_fmu_state" => "canSerializeFMUState",
            _ => "a capability flag",
        }
    }
}

macro_rules! fmi3_functions {
    (
        required { $( $field:ident = $symbol:literal : $ty:ty; )* }
        optional { $( $ofield:ident = $osymbol:literal : $oty:ty, if $need:ident; )* }
    ) => {
        /// The FMI 3.0 functions this binding calls, resolved from one shared library: the
        /// common ones every binary exports, and those of its [`Capabilities`] (`None` when
        /// the model description does not declare them). Calling any of these is `unsafe`.
        #[derive(Clone, Copy)]
        pub struct Fmi3Functions {
            $( #[doc = concat!("`", $symbol, "`")] pub $field: $ty, )*
            $( #[doc = concat!("`", $osymbol, "`")] pub $ofield: Option<$oty>, )*
        }

        /// The symbols this binding resolves, in resolution order.
        pub const SYMBOLS: &[&str] = &[$($symbol,)* $($osymbol,)*];

        /// The capability flag that brings `symbol`, if it is an optional function.
        fn flag_of(symbol: &str) -> Option<&'static str> {
            $( if symbol == $osymbol { return Some(Capabilities::flag(stringify!($need))); } )*
            None
        }

        impl Fmi3Functions {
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
            /// symbols of these names must have the FMI 3.0 signatures.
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
                    // dlsym, and the FMI 3.0 standard fixes the signature (caller's contract).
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
                Ok(Fmi3Functions { $($field,)* $($ofield,)* })
            }
        }

        impl fmt::Debug for Fmi3Functions {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.debug_struct("Fmi3Functions")
                    $( .field(stringify!($field), &(self.$field as *const c_void)) )*
                    $( .field(stringify!($ofield), &self.$ofield.map(|p| p as *const c_void)) )*
                    .finish()
            }
        }
    };
}

fmi3_functions! {
    required {
        get_version = "fmi3GetVersion": fmi3GetVersionTYPE;
        set_debug_logging = "fmi3SetDebugLogging": fmi3SetDebugLoggingTYPE;
        free_instance = "fmi3FreeInstance": fmi3FreeInstanceTYPE;
        enter_initialization_mode = "fmi3EnterInitializationMode": fmi3EnterInitializationModeTYPE;
        exit_initialization_mode = "fmi3ExitInitializationMode": fmi3ExitInitializationModeTYPE;
        enter_event_mode = "fmi3EnterEventMode": fmi3EnterEventModeTYPE;
        terminate = "fmi3Terminate": fmi3TerminateTYPE;
        reset = "fmi3Reset": fmi3ResetTYPE;
        get_float32 = "fmi3GetFloat32": fmi3GetFloat32TYPE;
        get_float64 = "fmi3GetFloat64": fmi3GetFloat64TYPE;
        get_int8 = "fmi3GetInt8": fmi3GetInt8TYPE;
        get_uint8 = "fmi3GetUInt8": fmi3GetUInt8TYPE;
        get_int16 = "fmi3GetInt16": fmi3GetInt16TYPE;
        get_uint16 = "fmi3GetUInt16": fmi3GetUInt16TYPE;
        get_int32 = "fmi3GetInt32": fmi3GetInt32TYPE;
        get_uint32 = "fmi3GetUInt32": fmi3GetUInt32TYPE;
        get_int64 = "fmi3GetInt64": fmi3GetInt64TYPE;
        get_uint64 = "fmi3GetUInt64": fmi3GetUInt64TYPE;
        get_boolean = "fmi3GetBoolean": fmi3GetBooleanTYPE;
        get_string = "fmi3GetString": fmi3GetStringTYPE;
        get_binary = "fmi3GetBinary": fmi3GetBinaryTYPE;
        set_float32 = "fmi3SetFloat32": fmi3SetFloat32TYPE;
        set_float64 = "fmi3SetFloat64": fmi3SetFloat64TYPE;
        set_int8 = "fmi3SetInt8": fmi3SetInt8TYPE;
        set_uint8 = "fmi3SetUInt8": fmi3SetUInt8TYPE;
        set_int16 = "fmi3SetInt16": fmi3SetInt16TYPE;
        set_uint16 = "fmi3SetUInt16": fmi3SetUInt16TYPE;
        set_int32 = "fmi3SetInt32": fmi3SetInt32TYPE;
        set_uint32 = "fmi3SetUInt32": fmi3SetUInt32TYPE;
        set_int64 = "fmi3SetInt64": fmi3SetInt64TYPE;
        set_uint64 = "fmi3SetUInt64": fmi3SetUInt64TYPE;
        set_boolean = "fmi3SetBoolean": fmi3SetBooleanTYPE;
        set_string = "fmi3SetString": fmi3SetStringTYPE;
        set_binary = "fmi3SetBinary": fmi3SetBinaryTYPE;
    }
    optional {
        instantiate_co_simulation = "fmi3InstantiateCoSimulation": fmi3InstantiateCoSimulationTYPE, if co_simulation;
        do_step = "fmi3DoStep": fmi3DoStepTYPE, if co_simulation;
        instantiate_model_exchange = "fmi3InstantiateModelExchange": fmi3InstantiateModelExchangeTYPE, if model_exchange;
        update_discrete_states = "fmi3UpdateDiscreteStates": fmi3UpdateDiscreteStatesTYPE, if model_exchange;
        enter_continuous_time_mode = "fmi3EnterContinuousTimeMode": fmi3EnterContinuousTimeModeTYPE, if model_exchange;
        completed_integrator_step = "fmi3CompletedIntegratorStep": fmi3CompletedIntegratorStepTYPE, if model_exchange;
        set_time = "fmi3SetTime": fmi3SetTimeTYPE, if model_exchange;
        set_continuous_states = "fmi3SetContinuousStates": fmi3SetContinuousStatesTYPE, if model_exchange;
        get_continuous_state_derivatives = "fmi3GetContinuousStateDerivatives": fmi3GetContinuousStateDerivativesTYPE, if model_exchange;
        get_event_indicators = "fmi3GetEventIndicators": fmi3GetEventIndicatorsTYPE, if model_exchange;
        get_continuous_states = "fmi3GetContinuousStates": fmi3GetContinuousStatesTYPE, if model_exchange;
        get_fmu_state = "fmi3GetFMUState": fmi3GetFMUStateTYPE, if get_and_set_fmu_state;
        set_fmu_state = "fmi3SetFMUState": fmi3SetFMUStateTYPE, if get_and_set_fmu_state;
        free_fmu_state = "fmi3FreeFMUState": fmi3FreeFMUStateTYPE, if get_and_set_fmu_state;
        serialized_fmu_state_size = "fmi3SerializedFMUStateSize": fmi3SerializedFMUStateSizeTYPE, if serialize_fmu_state;
        serialize_fmu_state = "fmi3SerializeFMUState": fmi3SerializeFMUStateTYPE, if serialize_fmu_state;
        deserialize_fmu_state = "fmi3DeserializeFMUState": fmi3DeserializeFMUStateTYPE, if serialize_fmu_state;
    }
}

/// Returns and clears the last `dlerror()` text.
fn dlerror_text() -> String {
    // SAFETY: dlerror has no preconditions; glibc keeps its buffer per thread.
    let p = unsafe { libc::dlerror() };
    if p.is_null() {
        "unknown dlopen error".to_owned()
    } else {
        // SAFETY: dlerror returns a NUL-terminated string valid until the next dl* call on
        // this thread; it is copied at once.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// A loaded FMI 3.0 binary. Stays loaded while any [`Instance`] of it lives.
pub struct Library {
    handle: *mut c_void,
    path: PathBuf,
    functions: Fmi3Functions,
    capabilities: Capabilities,
    fatal: AtomicBool,
    // Declared last: dropped after dlclose, so the folder outlives the mapping.
    _keep_alive: Option<Arc<dyn Any + Send + Sync>>,
}

// SAFETY: the handle and function pointers are plain addresses usable from any thread;
// FMI 3.0 allows different instances on different threads; the only mutable state is an
// atomic.
unsafe impl Send for Library {}
// SAFETY: as above; `&Library` only exposes reads and the atomic flag.
unsafe impl Sync for Library {}

impl fmt::Debug for Library {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("fmi3::Library")
            .field("path", &self.path)
            .field("poisoned", &self.is_poisoned())
            .finish_non_exhaustive()
    }
}

impl Library {
    /// Loads a shared library (`RTLD_NOW | RTLD_LOCAL`) and resolves the FMI 3.0 functions
    /// `capabilities` says it has, and those of `lenient` that it has.
    pub fn load(
        path: &Path,
        capabilities: &Capabilities,
        lenient: &Capabilities,
        keep_alive: Option<Arc<dyn Any + Send + Sync>>,
    ) -> Result<Arc<Library>, Error> {
        let c_path = CString::new(path.as_os_str().as_bytes()).map_err(|_| Error::InteriorNul {
            what: "library path",
            value: path.display().to_string(),
        })?;
        // SAFETY: no preconditions; clears a stale error.
        unsafe { libc::dlerror() };
        // SAFETY: `c_path` is NUL-terminated; loading runs the library's initialisers, which
        // is inherent in running an FMU at all.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            return Err(Error::DlOpen {
                library: path.to_path_buf(),
                message: dlerror_text(),
            });
        }
        // SAFETY: `handle` was just returned by dlopen; the names are the FMI 3.0
        // standard's, which fixes their signatures.
        match unsafe { Fmi3Functions::resolve(handle, path, capabilities, lenient) } {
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
    pub fn functions(&self) -> &Fmi3Functions {
        &self.functions
    }

    /// What the binary was loaded for.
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

    /// `fmi3GetVersion()`, normally `"3.0"`.
    pub fn version(&self) -> String {
        // SAFETY: takes no arguments and may be called at any time; returns a static string
        // or NULL, copied at once.
        unsafe { c_text(self.functions.get_version)() }.into_owned()
    }

    /// True once any call into this library returned `fmi3Fatal`.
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

/// Copies a C string that may be NULL or not UTF-8.
///
/// # Safety
/// `p` is NULL or points at a NUL-terminated string valid for the returned lifetime.
unsafe fn c_text_ptr<'a>(p: *const c_char) -> Cow<'a, str> {
    if p.is_null() {
        Cow::Borrowed("")
    } else {
        // SAFETY: non-null and NUL-terminated (caller's contract).
        unsafe { CStr::from_ptr(p) }.to_string_lossy()
    }
}

/// Calls a `const char* f(void)` and copies the result.
///
/// # Safety
/// `f` must be such a function, callable at any time.
unsafe fn c_text<'a>(f: unsafe extern "C" fn() -> *const c_char) -> impl FnOnce() -> Cow<'a, str> {
    move || {
        // SAFETY: caller's contract.
        let p = unsafe { f() };
        // SAFETY: the result is NULL or a static NUL-terminated string.
        unsafe { c_text_ptr(p) }
    }
}

/// What `instanceEnvironment` points at.
struct LogContext {
    instance_name: String,
    sink: LogSink,
    has_problem: AtomicBool,
    problem: Mutex<Option<String>>,
}

impl LogContext {
    fn clear_problem(&self) {
        // A load first: the swap is a locked read-modify-write, and this runs before
        // every call while a problem is rare.
        if self.has_problem.load(Ordering::Relaxed)
            && self.has_problem.swap(false, Ordering::Relaxed)
        {
            let _ = self.take_problem();
        }
    }

    fn take_problem(&self) -> Option<String> {
        self.has_problem.store(false, Ordering::Relaxed);
        self.problem.lock().ok().and_then(|mut p| p.take())
    }
}

/// `fmi3LogMessageCallback`: receives every FMU message. Never unwinds into C.
unsafe extern "C" fn log_message(
    env: Fmi3InstanceEnvironment,
    status: Fmi3Status,
    category: Fmi3String,
    message: Fmi3String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the instanceEnvironment we passed to fmi3Instantiate*: a pointer to a
    // LogContext owned (through an Arc) by the Instance, which outlives every call into the
    // FMU.
    let context = unsafe { &*env.cast::<LogContext>() };
    // SAFETY: the FMU passes NULL or NUL-terminated strings valid during this call.
    let (category, message) = unsafe { (c_text_ptr(category), c_text_ptr(message)) };
    let status = Status::from_raw(status).unwrap_or(Status::Error);
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if matches!(status, Status::Discard | Status::Error | Status::Fatal)
            && let Ok(mut p) = context.problem.lock()
        {
            *p = Some(message.to_string());
            context.has_problem.store(true, Ordering::Relaxed);
        }
        (context.sink)(&LogRecord {
            instance_name: &context.instance_name,
            status,
            category: &category,
            message: &message,
        });
    }));
}

/// Arguments of [`Instance::instantiate`].
#[derive(Clone)]
pub struct InstantiateArgs<'a> {
    /// The instance name.
    pub instance_name: &'a str,
    /// Co-Simulation or Model Exchange.
    pub interface: crate::component::Interface,
    /// The model description's `instantiationToken`.
    pub instantiation_token: &'a str,
    /// The absolute path of the extracted `resources` folder, with a trailing `/` (FMI 3.0
    /// passes a path, not a URI).
    pub resource_path: &'a str,
    /// Whether debug logging starts on.
    pub logging_on: bool,
    /// Where log messages go.
    pub log_sink: LogSink,
    /// The FMU's scalars.
    pub flat: Arc<Flat>,
}

static NEXT_INSTANCE_ID: AtomicU64 = AtomicU64::new(1);

/// A saved FMU state from `fmi3GetFMUState` or `fmi3DeserializeFMUState`; only the instance
/// that made it can use or free it.
#[derive(Debug)]
pub struct FmuState {
    pointer: Fmi3FmuState,
    owner: u64,
}

/// The last values set of each array variable, by FMI 3.0 value reference, so that a set
/// of some elements can send the whole array.
#[derive(Debug, Default)]
struct Shadow {
    reals: HashMap<u32, Vec<f64>>,
    integers: HashMap<u32, Vec<i64>>,
    booleans: HashMap<u32, Vec<bool>>,
    strings: HashMap<u32, Vec<String>>,
}

/// One FMI 3.0 instance (`fmi3InstantiateCoSimulation` or `fmi3InstantiateModelExchange`),
/// freed with `fmi3FreeInstance` on drop. Its methods are [`crate::fmi2::Instance`]'s,
/// over the scalars of [`crate::flat`].
pub struct Instance {
    instance: Fmi3Instance,
    id: u64,
    name: String,
    library: Arc<Library>,
    flat: Arc<Flat>,
    log: Arc<LogContext>,
    _strings: [CString; 3],
    trace: Option<CallTrace>,
    time: f64,
    experiment: (Option<f64>, f64, Option<f64>),
    /// The outcome of the last `fmi3DoStep`: `(terminateSimulation, lastSuccessfulTime)`.
    last_step: Option<(bool, f64)>,
    shadow: Shadow,
    /// The groupings of the value-reference lists seen so far ([`Instance::groups`]).
    plans: Vec<(Family, Vec<u32>, Arc<Groups>)>,
}

// SAFETY: FMI 3.0 lets an instance be used from any thread as long as calls on it are not
// concurrent; `Instance` is not `Sync` (raw pointers), and every field may move with it.
unsafe impl Send for Instance {}

impl fmt::Debug for Instance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("fmi3::Instance")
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

/// The FMI 3.0 type family a synthetic scalar is read and written with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Family {
    Real,
    Integer,
    Boolean,
    String,
}

fn family(ty: VariableType) -> Option<Family> {
    Some(match ty {
        VariableType::Float32 | VariableType::Float64 => Family::Real,
        VariableType::Boolean => Family::Boolean,
        VariableType::String => Family::String,
        VariableType::Binary | VariableType::Clock => return None,
        _ => Family::Integer,
    })
}

/// The elements a call touches, grouped by FMI 3.0 variable and type: `vrs[k]` of type
/// `types[k]` has `counts[k]` elements, at `offsets[k]` in the call's value buffer;
/// `picks[i]` is where requested scalar `i` is in that buffer.
#[derive(Debug, Default)]
struct Groups {
    vrs: Vec<u32>,
    types: Vec<VariableType>,
    counts: Vec<usize>,
    offsets: Vec<usize>,
    total: usize,
    picks: Vec<usize>,
    /// Per type, in first-use order: the variables of that type and the range of each in
    /// the buffer (one `fmi3Get<T>` / `fmi3Set<T>` each).
    by_type: Vec<TypeGroup>,
}

/// A type, its variables, and the buffer range of each.
type TypeGroup = (VariableType, Vec<u32>, Vec<(usize, usize)>);

impl Groups {
    /// Fills `by_type` from the per-variable lists.
    fn finish(mut self) -> Groups {
        for k in 0..self.vrs.len() {
            let (ty, vr, range) = (
                self.types[k],
                self.vrs[k],
                (self.offsets[k], self.counts[k]),
            );
            match self.by_type.iter_mut().find(|t| t.0 == ty) {
                Some(t) => {
                    t.1.push(vr);
                    t.2.push(range);
                }
                None => self.by_type.push((ty, vec![vr], vec![range])),
            }
        }
        self
    }
}

/// How many groupings an instance keeps: the master's calls repeat the same few value
/// reference lists every step, so each is grouped once.
const PLAN_CACHE: usize = 64;

impl Instance {
    /// `fmi3InstantiateCoSimulation` (`eventModeUsed` and `earlyReturnAllowed` false, no
    /// intermediate update) or `fmi3InstantiateModelExchange`, not visible, with our logger.
    pub fn instantiate(
        library: &Arc<Library>,
        args: InstantiateArgs<'_>,
    ) -> Result<Instance, Error> {
        let name = c_string("instance name", args.instance_name)?;
        let token = c_string("instantiation token", args.instantiation_token)?;
        let resources = c_string("resource path", args.resource_path)?;
        let log = Arc::new(LogContext {
            instance_name: args.instance_name.to_owned(),
            sink: args.log_sink,
            has_problem: AtomicBool::new(false),
            problem: Mutex::new(None),
        });
        let fail = |message: Option<String>| Error::Instantiate {
            library: library.path.clone(),
            instance: args.instance_name.to_owned(),
            message,
        };
        if library.is_poisoned() {
            return Err(fail(Some(
                "an earlier call into this FMU returned fmi3Fatal".to_owned(),
            )));
        }
        let env: Fmi3InstanceEnvironment = Arc::as_ptr(&log).cast_mut().cast();
        let logger: Option<Fmi3LogMessageCallback> = Some(log_message);
        let instance = match args.interface {
            crate::component::Interface::CoSimulation => {
                let Some(f) = library.functions.instantiate_co_simulation else {
                    return Err(Error::MissingSymbol {
                        library: library.path.clone(),
                        symbol: "fmi3InstantiateCoSimulation",
                    });
                };
                // SAFETY: every pointer is valid and NUL-terminated where required; no
                // required intermediate variables (NULL, 0); `log` and the strings move
                // into the Instance, which keeps them alive until after fmi3FreeInstance.
                os::in_call(
                    args.instance_name,
                    &"fmi3InstantiateCoSimulation",
                    f64::NAN,
                    || unsafe {
                        f(
                            name.as_ptr(),
                            token.as_ptr(),
                            resources.as_ptr(),
                            false,
                            args.logging_on,
                            false,
                            false,
                            std::ptr::null(),
                            0,
                            env,
                            logger,
                            None,
                        )
                    },
                )
            }
            crate::component::Interface::ModelExchange => {
                let Some(f) = library.functions.instantiate_model_exchange else {
                    return Err(Error::MissingSymbol {
                        library: library.path.clone(),
                        symbol: "fmi3InstantiateModelExchange",
                    });
                };
                // SAFETY: as for Co-Simulation above.
                os::in_call(
                    args.instance_name,
                    &"fmi3InstantiateModelExchange",
                    f64::NAN,
                    || unsafe {
                        f(
                            name.as_ptr(),
                            token.as_ptr(),
                            resources.as_ptr(),
                            false,
                            args.logging_on,
                            env,
                            logger,
                        )
                    },
                )
            }
        };
        if instance.is_null() {
            return Err(fail(log.take_problem()));
        }
        let mut made = Instance {
            instance,
            id: NEXT_INSTANCE_ID.fetch_add(1, Ordering::Relaxed),
            name: args.instance_name.to_owned(),
            library: Arc::clone(library),
            flat: args.flat,
            log,
            _strings: [name, token, resources],
            trace: None,
            time: f64::NAN,
            experiment: (None, 0.0, None),
            last_step: None,
            shadow: Shadow::default(),
            plans: Vec::new(),
        };
        made.apply_structural().map_err(Error::Fmi)?;
        Ok(made)
    }

    /// Sets the structural parameters the flat view was sized by ([`Flat::structural`]),
    /// one call each in the order given, in Instantiated Mode (FMI 3.0: before
    /// initialisation), so that the FMU's arrays have the view's sizes. The FMU checks the
    /// values: a size it does not have is its error (with its logged reason), naming the
    /// variable. Nothing to do for a view at the start values.
    fn apply_structural(&mut self) -> Result<(), FmiError> {
        let flat = Arc::clone(&self.flat);
        for &(vr, value) in &flat.structural {
            self.set_integer(&[vr], &[value])?;
        }
        Ok(())
    }

    /// Traces every later call on this instance (`None` stops tracing).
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

    /// The scalars this instance presents.
    pub fn flat(&self) -> &Arc<Flat> {
        &self.flat
    }

    fn raw(&self) -> &Fmi3Functions {
        &self.library.functions
    }

    fn error(&self, function: &'static str, kind: FmiErrorKind) -> FmiError {
        FmiError {
            instance: self.name.clone(),
            function,
            kind,
        }
    }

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

    fn ready(&self, function: &'static str) -> Result<(), FmiError> {
        if self.library.is_poisoned() {
            return Err(self.error(function, FmiErrorKind::AfterFatal));
        }
        self.log.clear_problem();
        Ok(())
    }

    fn traced(
        &self,
        function: &'static str,
        raw: Fmi3Status,
        args: impl FnOnce() -> String,
        out: impl FnOnce() -> String,
    ) -> Result<Status, FmiError> {
        if let Some(trace) = &self.trace {
            let status = Status::from_raw(raw)
                .filter(|s| *s != Status::Pending)
                .map_or_else(|| raw.to_string(), |s| s.name().replacen("fmi2", "fmi3", 1));
            let out = out();
            let sep = if out.is_empty() { "" } else { ": " };
            trace(&format!(
                "[{}] {function}({}) -> {status}{sep}{out}",
                self.name,
                args()
            ));
        }
        self.check(function, raw)
    }

    #[inline]
    fn check(&self, function: &'static str, raw: Fmi3Status) -> Result<Status, FmiError> {
        // fmi3OK, the usual answer, without the match below (once per call in the loop).
        if raw == FMI3_OK {
            return Ok(Status::Ok);
        }
        self.check_other(function, raw)
    }

    /// [`Instance::check`] of any status but fmi3OK.
    #[cold]
    #[inline(never)]
    fn check_other(&self, function: &'static str, raw: Fmi3Status) -> Result<Status, FmiError> {
        match Status::from_raw(raw) {
            Some(s @ (Status::Ok | Status::Warning)) => Ok(s),
            Some(Status::Pending) | None => {
                Err(self.error(function, FmiErrorKind::UnknownStatus(raw)))
            }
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
        }
    }

    fn simple(
        &mut self,
        function: &'static &'static str,
        f: unsafe extern "C" fn(Fmi3Instance) -> Fmi3Status,
    ) -> Result<Status, FmiError> {
        let name: &'static str = function;
        self.ready(name)?;
        // SAFETY: `f` is one of the table's `(fmi3Instance) -> fmi3Status` functions and the
        // instance is live.
        let raw = os::in_call(&self.name, function, self.time, || unsafe {
            f(self.instance)
        });
        self.traced(name, raw, String::new, String::new)
    }

    /// Keeps the experiment for [`Instance::enter_initialization_mode`]
    /// (`fmi3EnterInitializationMode` takes it); no call.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Status, FmiError> {
        self.experiment = (tolerance, start_time, stop_time);
        self.time = start_time;
        Ok(Status::Ok)
    }

    /// `fmi3EnterInitializationMode` with the experiment of
    /// [`Instance::setup_experiment`].
    pub fn enter_initialization_mode(&mut self) -> Result<Status, FmiError> {
        const F: &str = "fmi3EnterInitializationMode";
        self.ready(F)?;
        let (tolerance, start, stop) = self.experiment;
        let f = self.raw().enter_initialization_mode;
        // SAFETY: plain values on a live instance.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.instance,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        });
        self.traced(
            F,
            raw,
            || {
                format!(
                    "toleranceDefined={}, tolerance={}, startTime={start}, stopTimeDefined={}, stopTime={}",
                    tolerance.is_some(),
                    tolerance.unwrap_or(0.0),
                    stop.is_some(),
                    stop.unwrap_or(0.0)
                )
            },
            String::new,
        )
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().exit_initialization_mode;
        self.simple(&"fmi3ExitInitializationMode", f)
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().terminate;
        self.simple(&"fmi3Terminate", f)
    }

    /// `fmi3Reset` (the set values are forgotten: the start values hold again).
    pub fn reset(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().reset;
        let status = self.simple(&"fmi3Reset", f)?;
        self.shadow = Shadow::default();
        self.last_step = None;
        // fmi3Reset returns the structural parameters to their start values too.
        self.apply_structural()?;
        Ok(status)
    }

    /// FMI 3.0 has no `fmi2CancelStep`: always [`FmiErrorKind::NotProvided`].
    pub fn cancel_step(&mut self) -> Result<Status, FmiError> {
        Err(self.error(
            "fmi2CancelStep",
            FmiErrorKind::NotProvided {
                flag: "an FMI 2.0 function (FMI 3.0 has none such)",
            },
        ))
    }

    /// `fmi3DoStep`. `terminateSimulation = true` is reported as `Discard`, with
    /// [`Instance::get_boolean_status`] and [`Instance::get_real_status`] answering from the
    /// step; an early return (which `earlyReturnAllowed = false` forbids) is `Discard` too.
    pub fn do_step(
        &mut self,
        current_time: f64,
        step_size: f64,
        no_set_fmu_state_prior: bool,
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi3DoStep";
        self.ready(F)?;
        let f = self.provided(F, self.raw().do_step)?;
        self.last_step = None;
        let (mut event, mut terminate, mut early) = (false, false, false);
        let mut last = current_time;
        // SAFETY: plain values and valid out-parameters on a live instance.
        let raw = os::in_call(&self.name, &F, current_time, || unsafe {
            f(
                self.instance,
                current_time,
                step_size,
                no_set_fmu_state_prior,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        });
        let status = self.traced(
            F,
            raw,
            || {
                format!(
                    "currentCommunicationPoint={current_time}, communicationStepSize={step_size}, \
                     noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior}"
                )
            },
            || {
                format!(
                    "eventHandlingNeeded={event}, terminateSimulation={terminate}, \
                     earlyReturn={early}, lastSuccessfulTime={last}"
                )
            },
        )?;
        if terminate || early {
            self.last_step = Some((terminate, last));
            self.time = last;
            return Err(self.error(
                F,
                FmiErrorKind::Status {
                    status: Status::Discard,
                    message: Some(if terminate {
                        format!("the FMU ended the simulation at t = {last}")
                    } else {
                        format!("the FMU returned early at t = {last}, which was not allowed")
                    }),
                },
            ));
        }
        self.time = current_time + step_size;
        Ok(status)
    }

    /// `Terminated` after a step: whether the last `fmi3DoStep` said
    /// `terminateSimulation`. Other kinds are not in FMI 3.0.
    pub fn get_boolean_status(&mut self, kind: StatusKind) -> Result<bool, FmiError> {
        match (kind, self.last_step) {
            (StatusKind::Terminated, Some((terminated, _))) => Ok(terminated),
            (StatusKind::Terminated, None) => Ok(false),
            _ => Err(self.status_not_provided("fmi2GetBooleanStatus")),
        }
    }

    /// `LastSuccessfulTime` after a step that ended early or terminated: its
    /// `lastSuccessfulTime`.
    pub fn get_real_status(&mut self, kind: StatusKind) -> Result<f64, FmiError> {
        match (kind, self.last_step) {
            (StatusKind::LastSuccessfulTime, Some((_, t))) => Ok(t),
            _ => Err(self.status_not_provided("fmi2GetRealStatus")),
        }
    }

    fn status_not_provided(&self, function: &'static str) -> FmiError {
        self.error(
            function,
            FmiErrorKind::NotProvided {
                flag: "an FMI 2.0 function (FMI 3.0's fmi3DoStep returns the status)",
            },
        )
    }

    // ----- Model Exchange ---------------------------------------------------------------

    /// `fmi3EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Result<Status, FmiError> {
        let f = self.raw().enter_event_mode;
        self.simple(&"fmi3EnterEventMode", f)
    }

    /// `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result<Status, FmiError> {
        let f = self.provided(
            "fmi3EnterContinuousTimeMode",
            self.raw().enter_continuous_time_mode,
        )?;
        self.simple(&"fmi3EnterContinuousTimeMode", f)
    }

    /// `fmi3UpdateDiscreteStates`: one step of the event iteration, reported as FMI 2.0's
    /// event info.
    pub fn update_discrete_states(&mut self) -> Result<EventInfo, FmiError> {
        const F: &str = "fmi3UpdateDiscreteStates";
        self.ready(F)?;
        let f = self.provided(F, self.raw().update_discrete_states)?;
        let (mut needed, mut terminate, mut nominals, mut values, mut defined) =
            (false, false, false, false, false);
        let mut next = 0.0;
        // SAFETY: valid out-parameters on a live instance.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.instance,
                &mut needed,
                &mut terminate,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next,
            )
        });
        self.traced(F, raw, String::new, || {
            format!(
                "discreteStatesNeedUpdate={needed}, terminateSimulation={terminate}, \
                 nominalsOfContinuousStatesChanged={nominals}, \
                 valuesOfContinuousStatesChanged={values}, nextEventTimeDefined={defined}, \
                 nextEventTime={next}"
            )
        })?;
        Ok(EventInfo {
            new_discrete_states_needed: needed,
            terminate_simulation: terminate,
            nominals_of_continuous_states_changed: nominals,
            values_of_continuous_states_changed: values,
            next_event_time: defined.then_some(next),
        })
    }

    /// `fmi3CompletedIntegratorStep`: `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(
        &mut self,
        no_set_fmu_state_prior: bool,
    ) -> Result<(bool, bool), FmiError> {
        const F: &str = "fmi3CompletedIntegratorStep";
        self.ready(F)?;
        let f = self.provided(F, self.raw().completed_integrator_step)?;
        let (mut enter, mut terminate) = (false, false);
        // SAFETY: valid out-parameters on a live instance.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.instance,
                no_set_fmu_state_prior,
                &mut enter,
                &mut terminate,
            )
        });
        self.traced(
            F,
            raw,
            || format!("noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior}"),
            || format!("enterEventMode={enter}, terminateSimulation={terminate}"),
        )?;
        Ok((enter, terminate))
    }

    /// `fmi3SetTime`.
    pub fn set_time(&mut self, time: f64) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetTime";
        self.ready(F)?;
        let f = self.provided(F, self.raw().set_time)?;
        self.time = time;
        // SAFETY: a plain value on a live instance.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.instance, time)
        });
        self.traced(F, raw, || format!("time={time}"), String::new)
    }

    /// `fmi3SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetContinuousStates";
        self.ready(F)?;
        let f = self.provided(F, self.raw().set_continuous_states)?;
        // SAFETY: `x` holds `x.len()` elements.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.instance, x.as_ptr(), x.len())
        });
        self.traced(F, raw, || format!("x={x:?}"), String::new)
    }

    fn get_array(
        &self,
        function: &'static &'static str,
        f: Option<unsafe extern "C" fn(Fmi3Instance, *mut f64, usize) -> Fmi3Status>,
        values: &mut [f64],
    ) -> Result<Status, FmiError> {
        let name: &'static str = function;
        self.ready(name)?;
        let f = self.provided(name, f)?;
        // SAFETY: `values` holds `values.len()` writable elements.
        let raw = os::in_call(&self.name, function, self.time, || unsafe {
            f(self.instance, values.as_mut_ptr(), values.len())
        });
        self.traced(
            name,
            raw,
            || format!("n={}", values.len()),
            || format!("{values:?}"),
        )
    }

    /// `fmi3GetContinuousStates` into `x`.
    pub fn get_continuous_states(&self, x: &mut [f64]) -> Result<Status, FmiError> {
        self.get_array(
            &"fmi3GetContinuousStates",
            self.raw().get_continuous_states,
            x,
        )
    }

    /// `fmi3GetContinuousStateDerivatives` into `dx`.
    pub fn get_derivatives(&self, dx: &mut [f64]) -> Result<Status, FmiError> {
        self.get_array(
            &"fmi3GetContinuousStateDerivatives",
            self.raw().get_continuous_state_derivatives,
            dx,
        )
    }

    /// `fmi3GetEventIndicators` into `z`.
    pub fn get_event_indicators(&self, z: &mut [f64]) -> Result<Status, FmiError> {
        self.get_array(
            &"fmi3GetEventIndicators",
            self.raw().get_event_indicators,
            z,
        )
    }

    // ----- Values -----------------------------------------------------------------------

    /// Groups the scalars `vrs` of `fam` by FMI 3.0 variable; an unknown value reference or
    /// one of another family is an error of `function`.
    fn groups(
        &mut self,
        function: &'static str,
        fam: Family,
        vrs: &[u32],
    ) -> Result<Arc<Groups>, FmiError> {
        if let Some((_, _, g)) = self
            .plans
            .iter()
            .find(|(f, v, _)| *f == fam && v.as_slice() == vrs)
        {
            return Ok(Arc::clone(g));
        }
        let g = Arc::new(self.group(function, fam, vrs)?);
        if self.plans.len() < PLAN_CACHE {
            self.plans.push((fam, vrs.to_vec(), Arc::clone(&g)));
        }
        Ok(g)
    }

    /// [`Instance::groups`] without the cache.
    fn group(&self, function: &'static str, fam: Family, vrs: &[u32]) -> Result<Groups, FmiError> {
        let mut g = Groups::default();
        for &vr in vrs {
            let e = self
                .flat
                .element(vr)
                .filter(|e| family(e.ty) == Some(fam))
                .ok_or_else(|| {
                    self.error(
                        function,
                        FmiErrorKind::UnknownValueReference {
                            value_reference: vr,
                        },
                    )
                })?;
            let k = match g.vrs.iter().position(|&v| v == e.value_reference) {
                Some(k) => k,
                None => {
                    g.vrs.push(e.value_reference);
                    g.types.push(e.ty);
                    g.counts.push(e.count);
                    g.offsets.push(g.total);
                    g.total += e.count;
                    g.vrs.len() - 1
                }
            };
            g.picks.push(g.offsets[k] + e.index);
        }
        Ok(g.finish())
    }

    /// One `fmi3Get<T>` of `vrs` (whole variables) into `out` (their elements, in order).
    fn get_raw<T: Copy + fmt::Debug>(
        &self,
        function: &'static &'static str,
        f: unsafe extern "C" fn(Fmi3Instance, *const u32, usize, *mut T, usize) -> Fmi3Status,
        vrs: &[u32],
        out: &mut [T],
    ) -> Result<Status, FmiError> {
        let name: &'static str = function;
        // SAFETY: `vrs` holds `vrs.len()` value references and `out` `out.len()` writable
        // elements, the number of elements of those variables.
        let raw = os::in_call(&self.name, function, self.time, || unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        });
        self.traced(name, raw, || format!("vr={vrs:?}"), || format!("{out:?}"))
    }

    /// One `fmi3Set<T>` of `vrs` (whole variables) from `values` (their elements).
    fn set_raw<T: Copy + fmt::Debug>(
        &self,
        function: &'static &'static str,
        f: unsafe extern "C" fn(Fmi3Instance, *const u32, usize, *const T, usize) -> Fmi3Status,
        vrs: &[u32],
        values: &[T],
    ) -> Result<Status, FmiError> {
        let name: &'static str = function;
        // SAFETY: both buffers hold the lengths passed.
        let raw = os::in_call(&self.name, function, self.time, || unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        });
        self.traced(
            name,
            raw,
            || format!("vr={vrs:?}, values={values:?}"),
            String::new,
        )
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
            Err(self.error(function, FmiErrorKind::LengthMismatch { expected, actual }))
        }
    }

    /// A structural parameter may be set only to the value the arrays of the flat view are
    /// sized by ([`crate::flat::flatten_sized`]; its start value unless the system gave it
    /// one).
    fn structural_unchanged(
        &self,
        function: &'static str,
        vrs: &[u32],
        values: &[i32],
    ) -> Result<(), FmiError> {
        for (&vr, &value) in vrs.iter().zip(values) {
            let Some(e) = self.flat.element(vr) else {
                continue;
            };
            let Some(v) = self.flat.fmi3.variable_by_vr(e.value_reference) else {
                continue;
            };
            if v.causality != md3::Causality::StructuralParameter {
                continue;
            }
            let start = v
                .kind
                .integer_start()
                .and_then(|s| s.first().copied())
                .and_then(|s| i64::try_from(s).ok());
            if start != Some(i64::from(value)) {
                return Err(self.error(
                    function,
                    FmiErrorKind::StructuralParameter {
                        variable: v.name.clone(),
                        value: i64::from(value),
                        start: start.unwrap_or_default(),
                    },
                ));
            }
        }
        Ok(())
    }

    fn out_of_range(
        &self,
        function: &'static str,
        vr: u32,
        value: String,
        ty: &'static str,
    ) -> FmiError {
        self.error(
            function,
            FmiErrorKind::OutOfRange {
                variable: self.flat.variable_name(vr).to_owned(),
                value,
                ty,
            },
        )
    }

    /// The Real scalars `vrs` into `values` (`Float64` and `Float32` variables).
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<Status, FmiError> {
        const F: &str = "fmi3GetFloat64";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let g = self.groups(F, Family::Real, vrs)?;
        let mut buffer = vec![0.0f64; g.total];
        let mut status = Status::Ok;
        for (ty, tvrs, ranges) in &g.by_type {
            let (ty, tvrs, ranges) = (*ty, tvrs.as_slice(), ranges.as_slice());
            let n: usize = ranges.iter().map(|r| r.1).sum();
            if ty == VariableType::Float64 {
                let mut out = vec![0.0f64; n];
                status = self.get_raw(&"fmi3GetFloat64", self.raw().get_float64, tvrs, &mut out)?;
                scatter(ranges, &out, &mut buffer, |x| x);
            } else {
                let mut out = vec![0.0f32; n];
                status = self.get_raw(&"fmi3GetFloat32", self.raw().get_float32, tvrs, &mut out)?;
                scatter(ranges, &out, &mut buffer, f64::from);
            }
        }
        for (v, &p) in values.iter_mut().zip(&g.picks) {
            *v = buffer[p];
        }
        Ok(status)
    }

    /// The Integer scalars `vrs` into `values` (`Int8` .. `UInt64`, `Enumeration`).
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<Status, FmiError> {
        const F: &str = "fmi3GetInt32";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let g = self.groups(F, Family::Integer, vrs)?;
        let buffer = self.get_integers(&g)?;
        for ((v, &p), &vr) in values.iter_mut().zip(&g.picks).zip(vrs) {
            let x = buffer[p];
            *v = i32::try_from(x).map_err(|_| {
                let e = self.flat.elements[vr as usize];
                self.out_of_range(
                    F,
                    e.value_reference,
                    x.to_string(),
                    "an FMI 2.0 Integer (i32)",
                )
            })?;
        }
        Ok(Status::Ok)
    }

    /// The whole variables of `g` (integers), widened to `i128`.
    fn get_integers(&self, g: &Groups) -> Result<Vec<i128>, FmiError> {
        let mut buffer = vec![0i128; g.total];
        macro_rules! each {
            ($ty:expr, $t:ty, $field:ident, $name:literal, $tvrs:expr, $ranges:expr, $n:expr) => {{
                let mut out = vec![<$t>::default(); $n];
                self.get_raw(&$name, self.raw().$field, $tvrs, &mut out)?;
                scatter($ranges, &out, &mut buffer, i128::from);
            }};
        }
        for (ty, tvrs, ranges) in &g.by_type {
            let (ty, tvrs, ranges) = (*ty, tvrs.as_slice(), ranges.as_slice());
            let n: usize = ranges.iter().map(|r| r.1).sum();
            match ty {
                VariableType::Int8 => each!(ty, i8, get_int8, "fmi3GetInt8", &tvrs, &ranges, n),
                VariableType::UInt8 => each!(ty, u8, get_uint8, "fmi3GetUInt8", &tvrs, &ranges, n),
                VariableType::Int16 => each!(ty, i16, get_int16, "fmi3GetInt16", &tvrs, &ranges, n),
                VariableType::UInt16 => {
                    each!(ty, u16, get_uint16, "fmi3GetUInt16", &tvrs, &ranges, n)
                }
                VariableType::Int32 => each!(ty, i32, get_int32, "fmi3GetInt32", &tvrs, &ranges, n),
                VariableType::UInt32 => {
                    each!(ty, u32, get_uint32, "fmi3GetUInt32", &tvrs, &ranges, n)
                }
                VariableType::Int64 | VariableType::Enumeration => {
                    each!(ty, i64, get_int64, "fmi3GetInt64", &tvrs, &ranges, n)
                }
                VariableType::UInt64 => {
                    each!(ty, u64, get_uint64, "fmi3GetUInt64", &tvrs, &ranges, n)
                }
                _ => {}
            }
        }
        Ok(buffer)
    }

    /// The Boolean scalars `vrs` into `values`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<Status, FmiError> {
        const F: &str = "fmi3GetBoolean";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let g = self.groups(F, Family::Boolean, vrs)?;
        let mut buffer = vec![false; g.total];
        let status = self.get_raw(
            &"fmi3GetBoolean",
            self.raw().get_boolean,
            &g.vrs,
            &mut buffer,
        )?;
        for (v, &p) in values.iter_mut().zip(&g.picks) {
            *v = buffer[p];
        }
        Ok(status)
    }

    /// The String scalars `vrs`, copied.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, FmiError> {
        const F: &str = "fmi3GetString";
        self.ready(F)?;
        let g = self.groups(F, Family::String, vrs)?;
        let texts = self.get_strings(&g)?;
        Ok(g.picks.iter().map(|&p| texts[p].clone()).collect())
    }

    fn get_strings(&self, g: &Groups) -> Result<Vec<String>, FmiError> {
        const F: &str = "fmi3GetString";
        let mut pointers: Vec<Fmi3String> = vec![std::ptr::null(); g.total];
        let f = self.raw().get_string;
        // SAFETY: `g.vrs` holds its length of value references and `pointers` `g.total`
        // writable elements, the number of elements of those variables.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.instance,
                g.vrs.as_ptr(),
                g.vrs.len(),
                pointers.as_mut_ptr(),
                pointers.len(),
            )
        });
        self.check(F, raw)?;
        if pointers.iter().any(|p| p.is_null()) {
            return Err(self.error(F, FmiErrorKind::NullPointer));
        }
        // SAFETY: each pointer is a NUL-terminated string valid until the next call on this
        // instance; they are copied before any.
        let texts: Vec<String> = pointers
            .iter()
            .map(|&p| unsafe { c_text_ptr(p) }.into_owned())
            .collect();
        if let Some(trace) = &self.trace {
            trace(&format!(
                "[{}] {F}(vr={:?}) -> fmi3OK: {texts:?}",
                self.name, g.vrs
            ));
        }
        Ok(texts)
    }

    /// The whole arrays of `g`, with the elements `vrs` replaced by `values`, from the last
    /// values set (or the start values, or the FMU when it has none): what a set sends.
    fn merged<T: Clone>(
        g: &Groups,
        shadow: &HashMap<u32, Vec<T>>,
        start: impl Fn(u32, usize) -> Option<Vec<T>>,
        values: &[T],
        fill: T,
    ) -> (Vec<T>, Vec<bool>) {
        let mut buffer = vec![fill; g.total];
        let mut known = vec![false; g.total];
        for k in 0..g.vrs.len() {
            let (o, n) = (g.offsets[k], g.counts[k]);
            if n == 1 {
                continue;
            }
            let last = shadow
                .get(&g.vrs[k])
                .cloned()
                .or_else(|| start(g.vrs[k], n));
            if let Some(last) = last {
                buffer[o..o + n].clone_from_slice(&last[..n]);
                known[o..o + n].iter_mut().for_each(|b| *b = true);
            }
        }
        for (v, &p) in values.iter().zip(&g.picks) {
            buffer[p] = v.clone();
            known[p] = true;
        }
        (buffer, known)
    }

    /// After a set of `g` succeeded: its arrays' values, for the next set of some elements.
    fn remember<T: Clone>(g: &Groups, shadow: &mut HashMap<u32, Vec<T>>, buffer: &[T]) {
        for k in 0..g.vrs.len() {
            let (o, n) = (g.offsets[k], g.counts[k]);
            if n > 1 {
                shadow.insert(g.vrs[k], buffer[o..o + n].to_vec());
            }
        }
    }

    /// Sets the Real scalars `vrs` to `values`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetFloat64";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let g = self.groups(F, Family::Real, vrs)?;
        let flat = Arc::clone(&self.flat);
        let start = |vr: u32, n: usize| -> Option<Vec<f64>> {
            match &flat.fmi3.variable_by_vr(vr)?.kind {
                md3::VariableKind::Float64(f) => md3::expand_start(&f.start, n),
                md3::VariableKind::Float32(f) => {
                    md3::expand_start(&f.start, n).map(|v| v.into_iter().map(f64::from).collect())
                }
                _ => None,
            }
        };
        let (buffer, known) = Self::merged(&g, &self.shadow.reals, start, values, 0.0);
        let buffer = match self.complete(&known, |this| {
            let mut all = vec![0.0; g.total];
            this.get_real_whole(&g, &mut all)?;
            Ok(all)
        })? {
            Some(all) => fill_unknown(&buffer, &known, &all),
            None => buffer,
        };
        let mut status = Status::Ok;
        for (ty, tvrs, ranges) in &g.by_type {
            let (ty, tvrs, ranges) = (*ty, tvrs.as_slice(), ranges.as_slice());
            if ty == VariableType::Float64 {
                let v = gather(ranges, &buffer, |x| x);
                status = self.set_raw(&"fmi3SetFloat64", self.raw().set_float64, tvrs, &v)?;
            } else {
                let v = gather(ranges, &buffer, |x| x as f32);
                status = self.set_raw(&"fmi3SetFloat32", self.raw().set_float32, tvrs, &v)?;
            }
        }
        Self::remember(&g, &mut self.shadow.reals, &buffer);
        Ok(status)
    }

    /// Reads the whole Real variables of `g` (for a set that lacks some elements).
    fn get_real_whole(&self, g: &Groups, all: &mut [f64]) -> Result<(), FmiError> {
        for (ty, tvrs, ranges) in &g.by_type {
            let (ty, tvrs, ranges) = (*ty, tvrs.as_slice(), ranges.as_slice());
            let n: usize = ranges.iter().map(|r| r.1).sum();
            if ty == VariableType::Float64 {
                let mut out = vec![0.0f64; n];
                self.get_raw(&"fmi3GetFloat64", self.raw().get_float64, tvrs, &mut out)?;
                scatter(ranges, &out, all, |x| x);
            } else {
                let mut out = vec![0.0f32; n];
                self.get_raw(&"fmi3GetFloat32", self.raw().get_float32, tvrs, &mut out)?;
                scatter(ranges, &out, all, f64::from);
            }
        }
        Ok(())
    }

    /// When some elements of `g` are unknown (no value set, no start), `fetch` reads the
    /// whole variables from the FMU.
    fn complete<T>(
        &self,
        known: &[bool],
        fetch: impl FnOnce(&Self) -> Result<Vec<T>, FmiError>,
    ) -> Result<Option<Vec<T>>, FmiError> {
        if known.iter().all(|&k| k) {
            Ok(None)
        } else {
            fetch(self).map(Some)
        }
    }

    /// Sets the Integer scalars `vrs` to `values`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetInt32";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        self.structural_unchanged(F, vrs, values)?;
        let g = self.groups(F, Family::Integer, vrs)?;
        let flat = Arc::clone(&self.flat);
        let start = |vr: u32, n: usize| -> Option<Vec<i64>> {
            let v = flat.fmi3.variable_by_vr(vr)?;
            let wide: Vec<i128> = match &v.kind {
                md3::VariableKind::Enumeration(e) => e.start.iter().map(|&x| x.into()).collect(),
                kind => kind.integer_start()?,
            };
            md3::expand_start(&wide, n)?
                .into_iter()
                .map(|x| i64::try_from(x).ok())
                .collect()
        };
        let wide: Vec<i64> = values.iter().map(|&x| i64::from(x)).collect();
        let (buffer, known) = Self::merged(&g, &self.shadow.integers, start, &wide, 0);
        let buffer = match self.complete(&known, |this| {
            let all = this.get_integers(&g)?;
            Ok(all
                .into_iter()
                .map(|x| i64::try_from(x).unwrap_or_default())
                .collect())
        })? {
            Some(all) => fill_unknown(&buffer, &known, &all),
            None => buffer,
        };
        let mut status = Status::Ok;
        macro_rules! each {
            ($t:ty, $field:ident, $name:literal, $tvrs:expr, $ranges:expr) => {{
                let mut v: Vec<$t> = Vec::with_capacity(buffer.len());
                for (k, &(o, n)) in $ranges.iter().enumerate() {
                    for &x in &buffer[o..o + n] {
                        v.push(<$t>::try_from(x).map_err(|_| {
                            self.out_of_range(F, $tvrs[k], x.to_string(), stringify!($t))
                        })?);
                    }
                }
                status = self.set_raw(&$name, self.raw().$field, $tvrs, &v)?;
            }};
        }
        for (ty, tvrs, ranges) in &g.by_type {
            let (ty, tvrs, ranges) = (*ty, tvrs.as_slice(), ranges.as_slice());
            match ty {
                VariableType::Int8 => each!(i8, set_int8, "fmi3SetInt8", &tvrs, &ranges),
                VariableType::UInt8 => each!(u8, set_uint8, "fmi3SetUInt8", &tvrs, &ranges),
                VariableType::Int16 => each!(i16, set_int16, "fmi3SetInt16", &tvrs, &ranges),
                VariableType::UInt16 => each!(u16, set_uint16, "fmi3SetUInt16", &tvrs, &ranges),
                VariableType::Int32 => each!(i32, set_int32, "fmi3SetInt32", &tvrs, &ranges),
                VariableType::UInt32 => each!(u32, set_uint32, "fmi3SetUInt32", &tvrs, &ranges),
                VariableType::Int64 | VariableType::Enumeration => {
                    each!(i64, set_int64, "fmi3SetInt64", &tvrs, &ranges)
                }
                VariableType::UInt64 => each!(u64, set_uint64, "fmi3SetUInt64", &tvrs, &ranges),
                _ => {}
            }
        }
        Self::remember(&g, &mut self.shadow.integers, &buffer);
        Ok(status)
    }

    /// Sets the Boolean scalars `vrs` to `values`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetBoolean";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let g = self.groups(F, Family::Boolean, vrs)?;
        let flat = Arc::clone(&self.flat);
        let start = |vr: u32, n: usize| -> Option<Vec<bool>> {
            match &flat.fmi3.variable_by_vr(vr)?.kind {
                md3::VariableKind::Boolean(b) => md3::expand_start(&b.start, n),
                _ => None,
            }
        };
        let (buffer, known) = Self::merged(&g, &self.shadow.booleans, start, values, false);
        let buffer = match self.complete(&known, |this| {
            let mut all = vec![false; g.total];
            this.get_raw(&"fmi3GetBoolean", this.raw().get_boolean, &g.vrs, &mut all)?;
            Ok(all)
        })? {
            Some(all) => fill_unknown(&buffer, &known, &all),
            None => buffer,
        };
        let status = self.set_raw(&"fmi3SetBoolean", self.raw().set_boolean, &g.vrs, &buffer)?;
        Self::remember(&g, &mut self.shadow.booleans, &buffer);
        Ok(status)
    }

    /// Sets the String scalars `vrs` to `values`.
    pub fn set_string<S: AsRef<str>>(
        &mut self,
        vrs: &[u32],
        values: &[S],
    ) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetString";
        self.ready(F)?;
        self.same_len(F, vrs.len(), values.len())?;
        let g = self.groups(F, Family::String, vrs)?;
        let flat = Arc::clone(&self.flat);
        let start = |vr: u32, n: usize| -> Option<Vec<String>> {
            match &flat.fmi3.variable_by_vr(vr)?.kind {
                md3::VariableKind::String(s) => md3::expand_start(&s.start, n),
                _ => None,
            }
        };
        let owned: Vec<String> = values.iter().map(|s| s.as_ref().to_owned()).collect();
        let (buffer, known) = Self::merged(&g, &self.shadow.strings, start, &owned, String::new());
        let buffer = match self.complete(&known, |this| this.get_strings(&g))? {
            Some(all) => fill_unknown(&buffer, &known, &all),
            None => buffer,
        };
        let c = buffer
            .iter()
            .enumerate()
            .map(|(index, s)| {
                CString::new(s.as_str())
                    .map_err(|_| self.error(F, FmiErrorKind::InteriorNul { index }))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<Fmi3String> = c.iter().map(|s| s.as_ptr()).collect();
        let status = self.set_raw(&"fmi3SetString", self.raw().set_string, &g.vrs, &pointers)?;
        Self::remember(&g, &mut self.shadow.strings, &buffer);
        Ok(status)
    }

    /// `fmi3GetBinary` of the FMI 3.0 variables `vrs` (value references of the FMU itself,
    /// one value per element), copied.
    pub fn get_binary(&mut self, vrs: &[u32], n_values: usize) -> Result<Vec<Vec<u8>>, FmiError> {
        const F: &str = "fmi3GetBinary";
        self.ready(F)?;
        let mut sizes = vec![0usize; n_values];
        let mut pointers: Vec<Fmi3Binary> = vec![std::ptr::null(); n_values];
        let f = self.raw().get_binary;
        // SAFETY: `vrs` holds its length, `sizes` and `pointers` `n_values` writable
        // elements each.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_mut_ptr(),
                pointers.as_mut_ptr(),
                n_values,
            )
        });
        self.traced(
            F,
            raw,
            || format!("vr={vrs:?}"),
            || format!("sizes={sizes:?}"),
        )?;
        pointers
            .iter()
            .zip(&sizes)
            .map(|(&p, &n)| {
                if n == 0 {
                    Ok(Vec::new())
                } else if p.is_null() {
                    Err(self.error(F, FmiErrorKind::NullPointer))
                } else {
                    // SAFETY: the FMU returned `n` readable bytes at `p`, valid until the
                    // next call on this instance; copied now.
                    Ok(unsafe { std::slice::from_raw_parts(p, n) }.to_vec())
                }
            })
            .collect()
    }

    /// `fmi3SetBinary` of the FMI 3.0 variables `vrs` (one value per element).
    pub fn set_binary(&mut self, vrs: &[u32], values: &[&[u8]]) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetBinary";
        self.ready(F)?;
        let sizes: Vec<usize> = values.iter().map(|v| v.len()).collect();
        let pointers: Vec<Fmi3Binary> = values.iter().map(|v| v.as_ptr()).collect();
        let f = self.raw().set_binary;
        // SAFETY: the arrays hold `values.len()` elements, each pointer `sizes[i]` bytes
        // that outlive the call.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_ptr(),
                pointers.as_ptr(),
                values.len(),
            )
        });
        self.traced(
            F,
            raw,
            || format!("vr={vrs:?}, sizes={sizes:?}"),
            String::new,
        )
    }

    // ----- FMU state ---------------------------------------------------------------------

    fn own_state(&self, function: &'static str, state: &FmuState) -> Result<(), FmiError> {
        if state.owner == self.id {
            Ok(())
        } else {
            Err(self.error(function, FmiErrorKind::ForeignState))
        }
    }

    /// `fmi3GetFMUState` (a new state).
    pub fn get_fmu_state(&mut self) -> Result<FmuState, FmiError> {
        const F: &str = "fmi3GetFMUState";
        self.ready(F)?;
        let f = self.provided(F, self.raw().get_fmu_state)?;
        let mut pointer: Fmi3FmuState = std::ptr::null_mut();
        // SAFETY: a valid out-parameter holding NULL (asks for a new state).
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.instance, &mut pointer)
        });
        self.traced(F, raw, String::new, String::new)?;
        if pointer.is_null() {
            return Err(self.error(F, FmiErrorKind::NullPointer));
        }
        Ok(FmuState {
            pointer,
            owner: self.id,
        })
    }

    /// `fmi3SetFMUState`.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> Result<Status, FmiError> {
        const F: &str = "fmi3SetFMUState";
        self.ready(F)?;
        self.own_state(F, state)?;
        let f = self.provided(F, self.raw().set_fmu_state)?;
        // SAFETY: a state this instance made and has not freed.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.instance, state.pointer)
        });
        self.traced(F, raw, String::new, String::new)
    }

    /// `fmi3FreeFMUState`.
    pub fn free_fmu_state(&mut self, state: FmuState) -> Result<Status, FmiError> {
        const F: &str = "fmi3FreeFMUState";
        self.ready(F)?;
        self.own_state(F, &state)?;
        let f = self.provided(F, self.raw().free_fmu_state)?;
        let mut pointer = state.pointer;
        // SAFETY: a state this instance made, freed once (it is consumed).
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.instance, &mut pointer)
        });
        self.traced(F, raw, String::new, String::new)
    }

    /// `fmi3SerializedFMUStateSize` and `fmi3SerializeFMUState`.
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> Result<Vec<u8>, FmiError> {
        const F: &str = "fmi3SerializeFMUState";
        self.ready(F)?;
        self.own_state(F, state)?;
        let size_f = self.provided(
            "fmi3SerializedFMUStateSize",
            self.raw().serialized_fmu_state_size,
        )?;
        let f = self.provided(F, self.raw().serialize_fmu_state)?;
        let mut size = 0usize;
        // SAFETY: a live state and a valid out-parameter.
        let raw = os::in_call(
            &self.name,
            &"fmi3SerializedFMUStateSize",
            self.time,
            || unsafe { size_f(self.instance, state.pointer, &mut size) },
        );
        self.traced("fmi3SerializedFMUStateSize", raw, String::new, || {
            size.to_string()
        })?;
        let mut bytes = vec![0u8; size];
        // SAFETY: `bytes` holds `size` writable bytes.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.instance, state.pointer, bytes.as_mut_ptr(), size)
        });
        self.traced(F, raw, String::new, String::new)?;
        Ok(bytes)
    }

    /// `fmi3DeserializeFMUState` (a new state).
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState, FmiError> {
        const F: &str = "fmi3DeserializeFMUState";
        self.ready(F)?;
        let f = self.provided(F, self.raw().deserialize_fmu_state)?;
        let mut pointer: Fmi3FmuState = std::ptr::null_mut();
        // SAFETY: `bytes` holds its length; a valid out-parameter.
        let raw = os::in_call(&self.name, &F, self.time, || unsafe {
            f(self.instance, bytes.as_ptr(), bytes.len(), &mut pointer)
        });
        self.traced(F, raw, || format!("size={}", bytes.len()), String::new)?;
        if pointer.is_null() {
            return Err(self.error(F, FmiErrorKind::NullPointer));
        }
        Ok(FmuState {
            pointer,
            owner: self.id,
        })
    }
}

/// Copies `out` (the elements of the variables at `ranges`, in order) into `buffer`.
fn scatter<S: Copy, D>(
    ranges: &[(usize, usize)],
    out: &[S],
    buffer: &mut [D],
    conv: impl Fn(S) -> D,
) {
    let mut i = 0;
    for &(o, n) in ranges {
        for j in 0..n {
            buffer[o + j] = conv(out[i]);
            i += 1;
        }
    }
}

/// The elements of the variables at `ranges` of `buffer`, in order.
fn gather<S: Copy, D>(ranges: &[(usize, usize)], buffer: &[S], conv: impl Fn(S) -> D) -> Vec<D> {
    let mut v = Vec::with_capacity(buffer.len());
    for &(o, n) in ranges {
        v.extend(buffer[o..o + n].iter().map(|&x| conv(x)));
    }
    v
}

/// `buffer` with the elements not `known` taken from `all`.
fn fill_unknown<T: Clone>(buffer: &[T], known: &[bool], all: &[T]) -> Vec<T> {
    buffer
        .iter()
        .zip(known)
        .zip(all)
        .map(|((b, &k), a)| if k { b.clone() } else { a.clone() })
        .collect()
}

impl Drop for Instance {
    fn drop(&mut self) {
        // After fmi3Fatal the standard allows no further call, not even this one: leak.
        if !self.library.is_poisoned() {
            let f = self.library.functions.free_instance;
            // SAFETY: the instance is live and freed exactly once; the log context and
            // strings it may reference are still alive (fields drop later).
            os::in_call(&self.name, &"fmi3FreeInstance", self.time, || unsafe {
                f(self.instance)
            });
        }
    }
}
