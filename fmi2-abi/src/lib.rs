//! The C types of the FMI 2.0 API, as `fmi2TypesPlatform.h` and `fmi2FunctionTypes.h`
//! declare them for the default platform. One definition serves both sides of the ABI:
//! the export layer (`fmi-export`, what our FMUs implement) and the master (`rise-cosim`,
//! what it calls through dlopen), so the two can never disagree on a layout.

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: the FMU's opaque instance pointer.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the master's opaque pointer, handed back to the callbacks.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque saved state.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean` (an `int`: `fmi2True` = 1, `fmi2False` = 0).
pub type Fmi2Boolean = c_int;
/// `fmi2Char`.
pub type Fmi2Char = c_char;
/// `fmi2String`.
pub type Fmi2String = *const Fmi2Char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;
/// `fmi2Status`, kept as an `int` because an FMU may return any value.
pub type Fmi2Status = c_int;
/// `fmi2Type`.
pub type Fmi2Type = c_int;
/// `fmi2StatusKind`.
pub type Fmi2StatusKind = c_int;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;
/// `fmi2OK`.
pub const FMI2_OK: Fmi2Status = 0;
/// `fmi2Warning`.
pub const FMI2_WARNING: Fmi2Status = 1;
/// `fmi2Discard`.
pub const FMI2_DISCARD: Fmi2Status = 2;
/// `fmi2Error`.
pub const FMI2_ERROR: Fmi2Status = 3;
/// `fmi2Fatal`.
pub const FMI2_FATAL: Fmi2Status = 4;
/// `fmi2Pending`.
pub const FMI2_PENDING: Fmi2Status = 5;
/// `fmi2ModelExchange`.
pub const FMI2_MODEL_EXCHANGE: Fmi2Type = 0;
/// `fmi2CoSimulation`.
pub const FMI2_CO_SIMULATION: Fmi2Type = 1;

/// `fmi2CallbackLogger`: C-variadic, the message is a printf format.
pub type Fmi2CallbackLogger = unsafe extern "C" fn(
    Fmi2ComponentEnvironment,
    Fmi2String,
    Fmi2Status,
    Fmi2String,
    Fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`.
pub type Fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type Fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`.
pub type Fmi2StepFinished = unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2Status);

/// `fmi2CallbackFunctions`, laid out as in `fmi2FunctionTypes.h`.
#[repr(C)]
#[derive(Debug)]
pub struct Fmi2CallbackFunctions {
    /// Message callback.
    pub logger: Option<Fmi2CallbackLogger>,
    /// `calloc`-like allocator.
    pub allocate_memory: Option<Fmi2CallbackAllocateMemory>,
    /// `free`-like deallocator.
    pub free_memory: Option<Fmi2CallbackFreeMemory>,
    /// Completion callback of an asynchronous `fmi2DoStep`; NULL: we never ask for one.
    pub step_finished: Option<Fmi2StepFinished>,
    /// Handed back to `logger` and `step_finished`.
    pub component_environment: Fmi2ComponentEnvironment,
}

// The layouts fmi2FunctionTypes.h gives on every 64-bit platform FMI 2.0 names (linux64,
// win64, darwin64): `int` is 32 bits, pointers and `size_t` 64 (LP64 and LLP64 agree; no
// `long` appears in the API).
const _: () = {
    assert!(size_of::<Fmi2Boolean>() == 4 && size_of::<Fmi2Status>() == 4);
    assert!(size_of::<Fmi2ValueReference>() == 4);
    assert!(size_of::<Fmi2CallbackFunctions>() == 5 * size_of::<*const c_void>());
};
