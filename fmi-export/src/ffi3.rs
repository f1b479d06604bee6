//! The FMI 3.0 C ABI: argument marshalling only, over the same [`Instance`] as FMI 2.0
//! (`crate::ffi`), with the FMI 3.0 function types of `fmi3-abi` checked against every
//! entry point that [`export_fmi3!`](crate::export_fmi3) generates. Arrays are one variable
//! each (the value reference of their first element); `time` is [`TIME_VR`].
#![allow(non_snake_case)]

use crate::ffi::{Handle, null_argument, slice, slice_mut, with};
use crate::instance::{EventInfo, Instance, LogSink, Status, Version, Want, mask};
use crate::model::{Interface, Model};
use crate::snapshot::model_tag;
use crate::unload::LiveInstance;
use std::ffi::{CStr, CString, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

pub use crate::instance::TIME_VR;
pub use fmi3_abi::*;

/// The importer's fmi3LogMessageCallback (not variadic: the message goes as it is).
struct C3Logger {
    callback: Fmi3LogMessageCallback,
    environment: Fmi3InstanceEnvironment,
}

// SAFETY: the environment pointer is the importer's opaque handle, only passed back to its
// own callback; FMI forbids concurrent calls on one instance.
unsafe impl Send for C3Logger {}

impl LogSink for C3Logger {
    fn log(&self, _instance_name: &str, status: Status, category: &str, message: &str) {
        let category = CString::new(category.replace('\0', " ")).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's callback with its own environment; both strings are valid
        // NUL-terminated C strings that outlive the call.
        unsafe {
            (self.callback)(
                self.environment,
                status as c_int,
                category.as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

/// # Safety
/// A non-null `s` is a NUL-terminated string.
unsafe fn string3<'a>(s: Fmi3String) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: non-null and NUL-terminated by the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}

pub fn get_version() -> *const std::ffi::c_char {
    c"3.0".as_ptr()
}

/// fmi3InstantiateModelExchange and fmi3InstantiateCoSimulation.
///
/// # Safety
/// Arguments as the FMI 3.0 standard defines them (any may be null).
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    function: &str,
    interface: Interface,
    instance_name: Fmi3String,
    token: Fmi3String,
    resource_path: Fmi3String,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    environment: Fmi3InstanceEnvironment,
    log: Option<Fmi3LogMessageCallback>,
) -> Fmi3Instance {
    let Some(callback) = log else {
        return std::ptr::null_mut();
    };
    let sink = C3Logger {
        callback,
        environment,
    };
    let Some(live) = LiveInstance::new() else {
        sink.log(
            "?",
            Status::Error,
            "logStatusError",
            &format!("{function}: this FMU's library is being unloaded"),
        );
        return std::ptr::null_mut();
    };
    let result = catch_unwind(AssertUnwindSafe(move || {
        // SAFETY: the strings are null or NUL-terminated (FMI contract).
        let (name, token, resources) = unsafe {
            (
                string3(instance_name),
                string3(token),
                string3(resource_path),
            )
        };
        let name = match name {
            Some(n) if !n.is_empty() => n,
            _ => {
                let text = format!("{function}: instanceName must be a non-empty string");
                sink.log("?", Status::Error, "logStatusError", &text);
                return None;
            }
        };
        let expected = M::info().guid();
        if token != Some(expected) {
            let text = format!(
                "{function}: instantiationToken {} does not match this binary's {expected}",
                token.unwrap_or("(null)")
            );
            sink.log(name, Status::Error, "logStatusError", &text);
            return None;
        }
        if event_mode_used {
            let text = format!(
                "{function}: eventModeUsed = true, but this FMU has no event mode in Co-Simulation (hasEventMode = false)"
            );
            sink.log(name, Status::Error, "logStatusError", &text);
            return None;
        }
        let mut instance = Instance::<M>::with_interface(
            name,
            Box::new(sink),
            logging_on,
            interface,
            Version::Fmi3,
        );
        instance.set_resource_path(resources);
        Some(Box::new(Handle {
            tag: model_tag::<M>(),
            instance,
            _live: live,
        }))
    }));
    match result {
        Ok(Some(handle)) => Box::into_raw(handle) as Fmi3Instance,
        _ => std::ptr::null_mut(),
    }
}

/// # Safety
/// `c` as in [`with`]; `categories` points to `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n: usize,
    categories: *const Fmi3String,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, "fmi3SetDebugLogging", |inst| {
            // SAFETY: categories points to n strings (FMI contract).
            let Ok(list) = slice(categories, n) else {
                return null_argument(inst, "fmi3SetDebugLogging", "categories");
            };
            let mut names = Vec::with_capacity(n);
            for &p in list {
                // SAFETY: each entry is null or a NUL-terminated string.
                match string3(p) {
                    Some(s) => names.push(s.to_string()),
                    None => return null_argument(inst, "fmi3SetDebugLogging", "categories[i]"),
                }
            }
            inst.set_debug_logging(logging_on, &names)
        })
    }
}

/// # Safety
/// `c` as in [`with`].
pub unsafe fn enter_initialization_mode<M: Model>(
    c: Fmi3Instance,
    tolerance_defined: Fmi3Boolean,
    tolerance: Fmi3Float64,
    start_time: Fmi3Float64,
    stop_time_defined: Fmi3Boolean,
    stop_time: Fmi3Float64,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, "fmi3EnterInitializationMode", |inst| {
            inst.trace(|| format!("fmi3EnterInitializationMode(toleranceDefined={tolerance_defined}, tolerance={tolerance}, startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time})"));
            let s = inst.setup_experiment(
                tolerance_defined.then_some(tolerance),
                start_time,
                stop_time_defined.then_some(stop_time),
            );
            if s != Status::Ok {
                return s;
            }
            inst.enter_initialization_mode()
        })
    }
}

/// fmi3Get{Float64,Int32,Int64,Boolean}.
///
/// # Safety
/// `c` as in [`with`]; `vrs` points to `nvr` references, `values` to `n` writable values.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get<M: Model, T>(
    c: Fmi3Instance,
    function: &'static str,
    want: Want,
    vrs: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut T,
    n: usize,
    from: impl Fn(f64) -> T,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, function, |inst| {
            // SAFETY: the arrays' lengths as the FMI contract gives them.
            let (Ok(vrs), Ok(out)) = (slice(vrs, nvr), slice_mut(values, n)) else {
                return null_argument(inst, function, "valueReferences or values");
            };
            inst.get3(function, want, vrs, n, |k, v| out[k] = from(v))
        })
    }
}

/// fmi3Set{Float64,Int32,Int64,Boolean}.
///
/// # Safety
/// `c` as in [`with`]; `vrs` points to `nvr` references, `values` to `n` values.
#[allow(clippy::too_many_arguments)]
pub unsafe fn set<M: Model, T: Copy>(
    c: Fmi3Instance,
    function: &'static str,
    want: Want,
    vrs: *const Fmi3ValueReference,
    nvr: usize,
    values: *const T,
    n: usize,
    to: impl Fn(T) -> f64,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, function, |inst| {
            // SAFETY: the arrays' lengths as the FMI contract gives them.
            let (Ok(vrs), Ok(values)) = (slice(vrs, nvr), slice(values, n)) else {
                return null_argument(inst, function, "valueReferences or values");
            };
            inst.set3(function, want, vrs, values, &to)
        })
    }
}

/// Get/set of a type the models of this layer have no variable of (Float32, Int8, ...,
/// String, Binary, Clock): fine for no references, else refused naming the first.
///
/// # Safety
/// `c` as in [`with`]; `vrs` points to `nvr` references.
pub unsafe fn no_such_type<M: Model>(
    c: Fmi3Instance,
    function: &'static str,
    type_name: &str,
    set: bool,
    vrs: *const Fmi3ValueReference,
    nvr: usize,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, function, |inst| {
            if !inst.allowed(function, if set { mask::SET } else { mask::GET }) {
                return Status::Error;
            }
            // SAFETY: vrs points to nvr references (FMI contract).
            match slice(vrs, nvr) {
                Err(()) => null_argument(inst, function, "valueReferences"),
                Ok([]) => Status::Ok,
                Ok([vr, ..]) => inst.error(&format!(
                    "{function}: value reference {vr} is not a {type_name} variable (the model has none)"
                )),
            }
        })
    }
}

/// fmi3DoStep.
///
/// # Safety
/// `c` as in [`with`]; the four out-arguments are null or valid for one write.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: Fmi3Instance,
    t: Fmi3Float64,
    h: Fmi3Float64,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut Fmi3Float64,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, "fmi3DoStep", |inst| {
            inst.trace(|| {
                format!("fmi3DoStep(currentCommunicationPoint={t}, communicationStepSize={h})")
            });
            if event_handling_needed.is_null()
                || terminate_simulation.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return null_argument(
                    inst,
                    "fmi3DoStep",
                    "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime",
                );
            }
            let status = inst.do_step(t, h);
            // SAFETY: each is non-null and valid for one write (FMI contract). Never an
            // event (hasEventMode = false), never the end, never early
            // (mightReturnEarlyFromDoStep = false); the time reached, or the start of a step
            // that failed.
            event_handling_needed.write(false);
            terminate_simulation.write(false);
            early_return.write(false);
            last_successful_time.write(inst.time());
            status
        })
    }
}

/// fmi3UpdateDiscreteStates.
///
/// # Safety
/// `c` as in [`with`]; the six out-arguments are null or valid for one write.
pub unsafe fn update_discrete_states<M: Model>(
    c: Fmi3Instance,
    needs_update: *mut Fmi3Boolean,
    terminate: *mut Fmi3Boolean,
    nominals_changed: *mut Fmi3Boolean,
    values_changed: *mut Fmi3Boolean,
    next_defined: *mut Fmi3Boolean,
    next_time: *mut Fmi3Float64,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, "fmi3UpdateDiscreteStates", |inst| {
            if needs_update.is_null()
                || terminate.is_null()
                || nominals_changed.is_null()
                || values_changed.is_null()
                || next_defined.is_null()
                || next_time.is_null()
            {
                return null_argument(inst, "fmi3UpdateDiscreteStates", "an out-argument");
            }
            let mut info = EventInfo::default();
            let status = inst.update_discrete_states(&mut info);
            // SAFETY: each is non-null and valid for one write (FMI contract).
            needs_update.write(info.new_discrete_states_needed);
            terminate.write(info.terminate_simulation);
            nominals_changed.write(info.nominals_of_continuous_states_changed);
            values_changed.write(info.values_of_continuous_states_changed);
            next_defined.write(info.next_event_time.is_some());
            next_time.write(info.next_event_time.unwrap_or(0.0));
            status
        })
    }
}

/// fmi3CompletedIntegratorStep.
///
/// # Safety
/// `c` as in [`with`]; the two flags are null or valid for one write.
pub unsafe fn completed_integrator_step<M: Model>(
    c: Fmi3Instance,
    enter_event_mode: *mut Fmi3Boolean,
    terminate: *mut Fmi3Boolean,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, "fmi3CompletedIntegratorStep", |inst| {
            if enter_event_mode.is_null() || terminate.is_null() {
                return null_argument(
                    inst,
                    "fmi3CompletedIntegratorStep",
                    "enterEventMode or terminateSimulation",
                );
            }
            let status = inst.completed_integrator_step();
            // SAFETY: both non-null and valid for one write (FMI contract).
            enter_event_mode.write(false);
            terminate.write(false);
            status
        })
    }
}

/// fmi3GetNumberOfContinuousStates / fmi3GetNumberOfEventIndicators.
///
/// # Safety
/// `c` as in [`with`]; `n` is null or valid for one write.
pub unsafe fn get_number<M: Model>(
    c: Fmi3Instance,
    function: &'static str,
    n: *mut usize,
    states: bool,
) -> Fmi3Status {
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, function, |inst| {
            if n.is_null() {
                return null_argument(inst, function, "the count");
            }
            // SAFETY: non-null and valid for one write (FMI contract).
            n.write(if states { inst.n_states() } else { 0 });
            Status::Ok
        })
    }
}

/// fmi3GetUInt64: the structural parameters ([`crate::structural`]); a model without them
/// has no UInt64 variable.
///
/// # Safety
/// `c` as in [`with`]; `vrs` points to `nvr` references, `values` to `n` writable values.
pub unsafe fn get_uint64<M: Model>(
    c: Fmi3Instance,
    vrs: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3UInt64,
    n: usize,
) -> Fmi3Status {
    if M::structure().is_none() {
        // SAFETY: the caller's contract, passed on.
        return unsafe { no_such_type::<M>(c, "fmi3GetUInt64", "UInt64", false, vrs, nvr) };
    }
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, "fmi3GetUInt64", |inst| {
            // SAFETY: the arrays' lengths as the FMI contract gives them.
            let (Ok(vrs), Ok(out)) = (slice(vrs, nvr), slice_mut(values, n)) else {
                return null_argument(inst, "fmi3GetUInt64", "valueReferences or values");
            };
            inst.get_structural("fmi3GetUInt64", vrs, out)
        })
    }
}

/// fmi3SetUInt64: the structural parameters ([`crate::structural`]).
///
/// # Safety
/// `c` as in [`with`]; `vrs` points to `nvr` references, `values` to `n` values.
pub unsafe fn set_uint64<M: Model>(
    c: Fmi3Instance,
    vrs: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3UInt64,
    n: usize,
) -> Fmi3Status {
    if M::structure().is_none() {
        // SAFETY: the caller's contract, passed on.
        return unsafe { no_such_type::<M>(c, "fmi3SetUInt64", "UInt64", true, vrs, nvr) };
    }
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, "fmi3SetUInt64", |inst| {
            // SAFETY: the arrays' lengths as the FMI contract gives them.
            let (Ok(vrs), Ok(values)) = (slice(vrs, nvr), slice(values, n)) else {
                return null_argument(inst, "fmi3SetUInt64", "valueReferences or values");
            };
            inst.trace(|| format!("fmi3SetUInt64(vr={vrs:?}, values={values:?})"));
            inst.set_structural("fmi3SetUInt64", vrs, values)
        })
    }
}

/// fmi3EnterConfigurationMode (`enter`) and fmi3ExitConfigurationMode.
///
/// # Safety
/// `c` as in [`with`].
pub unsafe fn configuration_mode<M: Model>(c: Fmi3Instance, enter: bool) -> Fmi3Status {
    let f = if enter {
        "fmi3EnterConfigurationMode"
    } else {
        "fmi3ExitConfigurationMode"
    };
    if M::structure().is_none() {
        // SAFETY: c is a live instance (caller's contract).
        return unsafe {
            crate::ffi::unsupported::<M>(
                c,
                f,
                mask::RESET,
                "the model has no structural parameters",
            )
        };
    }
    // SAFETY: c is a live instance (caller's contract).
    unsafe {
        with::<M>(c, f, |inst| {
            if enter {
                inst.enter_configuration_mode()
            } else {
                inst.exit_configuration_mode()
            }
        })
    }
}

/// Generates the FMI 3.0 C entry points of model `M` (common, Model Exchange and
/// Co-Simulation functions; every one checked against `fmi3-abi`'s function types).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        /// The FMI 3.0 C entry points of this FMU (generated by `fmi_export::export_fmi3!`).
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi3_entry_points {
            use super::*;
            use $crate::ffi3::*;
            use $crate::ffi3::functions as f3;
            use $crate::instance::Want;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
                get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: Fmi3Instance,
                on: Fmi3Boolean,
                n: usize,
                categories: *const Fmi3String,
            ) -> Fmi3Status {
                unsafe { set_debug_logging::<M>(c, on, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: Fmi3String,
                token: Fmi3String,
                resources: Fmi3String,
                _visible: Fmi3Boolean,
                logging_on: Fmi3Boolean,
                env: Fmi3InstanceEnvironment,
                log: Option<Fmi3LogMessageCallback>,
            ) -> Fmi3Instance {
                unsafe {
                    instantiate::<M>(
                        "fmi3InstantiateModelExchange",
                        $crate::Interface::ModelExchange,
                        name, token, resources, logging_on, false, env, log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: Fmi3String,
                token: Fmi3String,
                resources: Fmi3String,
                _visible: Fmi3Boolean,
                logging_on: Fmi3Boolean,
                event_mode_used: Fmi3Boolean,
                _early_return_allowed: Fmi3Boolean,
                _required: *const Fmi3ValueReference,
                _n_required: usize,
                env: Fmi3InstanceEnvironment,
                log: Option<Fmi3LogMessageCallback>,
                _intermediate: Option<Fmi3IntermediateUpdateCallback>,
            ) -> Fmi3Instance {
                unsafe {
                    instantiate::<M>(
                        "fmi3InstantiateCoSimulation",
                        $crate::Interface::CoSimulation,
                        name, token, resources, logging_on, event_mode_used, env, log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: Fmi3String,
                _token: Fmi3String,
                _resources: Fmi3String,
                _visible: Fmi3Boolean,
                _logging_on: Fmi3Boolean,
                env: Fmi3InstanceEnvironment,
                log: Option<Fmi3LogMessageCallback>,
                _clock: Option<Fmi3ClockUpdateCallback>,
                _lock: Option<Fmi3LockPreemptionCallback>,
                _unlock: Option<Fmi3UnlockPreemptionCallback>,
            ) -> Fmi3Instance {
                // Scheduled Execution is not offered (no <ScheduledExecution>).
                if let Some(log) = log {
                    let _ = name;
                    // SAFETY: the importer's callback with its own environment.
                    unsafe {
                        log(
                            env,
                            3,
                            c"logStatusError".as_ptr(),
                            c"fmi3InstantiateScheduledExecution: this FMU offers Model Exchange and Co-Simulation, not Scheduled Execution".as_ptr(),
                        )
                    }
                }
                ::std::ptr::null_mut()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
                unsafe { $crate::ffi::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: Fmi3Instance,
                tol_defined: Fmi3Boolean,
                tol: Fmi3Float64,
                start: Fmi3Float64,
                stop_defined: Fmi3Boolean,
                stop: Fmi3Float64,
            ) -> Fmi3Status {
                unsafe { enter_initialization_mode::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
                unsafe { $crate::ffi::with::<M>(c, "fmi3ExitInitializationMode", |i| i.exit_initialization_mode()) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: Fmi3Instance) -> Fmi3Status {
                unsafe { $crate::ffi::with::<M>(c, "fmi3EnterEventMode", |i| i.enter_event_mode()) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
                unsafe { $crate::ffi::with::<M>(c, "fmi3Terminate", |i| i.terminate()) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
                unsafe { $crate::ffi::with::<M>(c, "fmi3Reset", |i| i.reset()) }
            }

            $crate::__fmi3_values!(fmi3GetFloat64, fmi3SetFloat64, Fmi3Float64, Want::Real, |v| v, |x| x);
            $crate::__fmi3_values!(fmi3GetInt32, fmi3SetInt32, Fmi3Int32, Want::Int32, |v| v as i32, |x| f64::from(x));
            $crate::__fmi3_values!(fmi3GetInt64, fmi3SetInt64, Fmi3Int64, Want::Int64, |v| v as i64, |x| x as f64);
            $crate::__fmi3_values!(fmi3GetBoolean, fmi3SetBoolean, Fmi3Boolean, Want::Boolean, |v| v != 0.0, |x| f64::from(u8::from(x)));
            $crate::__fmi3_no_values!(fmi3GetFloat32, fmi3SetFloat32, Fmi3Float32, "Float32");
            $crate::__fmi3_no_values!(fmi3GetInt8, fmi3SetInt8, Fmi3Int8, "Int8");
            $crate::__fmi3_no_values!(fmi3GetUInt8, fmi3SetUInt8, Fmi3UInt8, "UInt8");
            $crate::__fmi3_no_values!(fmi3GetInt16, fmi3SetInt16, Fmi3Int16, "Int16");
            $crate::__fmi3_no_values!(fmi3GetUInt16, fmi3SetUInt16, Fmi3UInt16, "UInt16");
            $crate::__fmi3_no_values!(fmi3GetUInt32, fmi3SetUInt32, Fmi3UInt32, "UInt32");
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(
                c: Fmi3Instance,
                vrs: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut Fmi3UInt64,
                n: usize,
            ) -> Fmi3Status {
                unsafe { get_uint64::<M>(c, vrs, nvr, values, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(
                c: Fmi3Instance,
                vrs: *const Fmi3ValueReference,
                nvr: usize,
                values: *const Fmi3UInt64,
                n: usize,
            ) -> Fmi3Status {
                unsafe { set_uint64::<M>(c, vrs, nvr, values, n) }
            }
            $crate::__fmi3_no_values!(fmi3GetString, fmi3SetString, Fmi3String, "String");

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: Fmi3Instance,
                vrs: *const Fmi3ValueReference,
                nvr: usize,
                _sizes: *mut usize,
                _values: *mut Fmi3Binary,
                _n: usize,
            ) -> Fmi3Status {
                unsafe { no_such_type::<M>(c, "fmi3GetBinary", "Binary", false, vrs, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: Fmi3Instance,
                vrs: *const Fmi3ValueReference,
                nvr: usize,
                _sizes: *const usize,
                _values: *const Fmi3Binary,
                _n: usize,
            ) -> Fmi3Status {
                unsafe { no_such_type::<M>(c, "fmi3SetBinary", "Binary", true, vrs, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                c: Fmi3Instance,
                vrs: *const Fmi3ValueReference,
                nvr: usize,
                _values: *mut Fmi3Clock,
            ) -> Fmi3Status {
                unsafe { no_such_type::<M>(c, "fmi3GetClock", "Clock", false, vrs, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                c: Fmi3Instance,
                vrs: *const Fmi3ValueReference,
                nvr: usize,
                _values: *const Fmi3Clock,
            ) -> Fmi3Status {
                unsafe { no_such_type::<M>(c, "fmi3SetClock", "Clock", true, vrs, nvr) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: Fmi3Instance,
                _vr: Fmi3ValueReference,
                _n: *mut usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3GetNumberOfVariableDependencies", $crate::mask::GET, "providesPerElementDependencies = false; the dependencies are in modelDescription.xml") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: Fmi3Instance,
                _dependent: Fmi3ValueReference,
                _e: *mut usize,
                _i: *mut Fmi3ValueReference,
                _ei: *mut usize,
                _k: *mut Fmi3DependencyKind,
                _n: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3GetVariableDependencies", $crate::mask::GET, "providesPerElementDependencies = false; the dependencies are in modelDescription.xml") }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, s: *mut Fmi3FmuState) -> Fmi3Status {
                unsafe { $crate::ffi::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, s: Fmi3FmuState) -> Fmi3Status {
                unsafe { $crate::ffi::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, s: *mut Fmi3FmuState) -> Fmi3Status {
                unsafe { $crate::ffi::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: Fmi3Instance,
                s: Fmi3FmuState,
                size: *mut usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: Fmi3Instance,
                s: Fmi3FmuState,
                bytes: *mut Fmi3Byte,
                size: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::serialize_fmu_state::<M>(c, s, bytes.cast(), size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: Fmi3Instance,
                bytes: *const Fmi3Byte,
                size: usize,
                s: *mut Fmi3FmuState,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::deserialize_fmu_state::<M>(c, bytes.cast(), size, s) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: Fmi3Instance,
                _u: *const Fmi3ValueReference,
                _nu: usize,
                _k: *const Fmi3ValueReference,
                _nk: usize,
                _seed: *const Fmi3Float64,
                _ns: usize,
                _sens: *mut Fmi3Float64,
                _nsens: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3GetDirectionalDerivative", $crate::mask::GET, "providesDirectionalDerivatives = false") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: Fmi3Instance,
                _u: *const Fmi3ValueReference,
                _nu: usize,
                _k: *const Fmi3ValueReference,
                _nk: usize,
                _seed: *const Fmi3Float64,
                _ns: usize,
                _sens: *mut Fmi3Float64,
                _nsens: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3GetAdjointDerivative", $crate::mask::GET, "providesAdjointDerivatives = false") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: Fmi3Instance) -> Fmi3Status {
                unsafe { configuration_mode::<M>(c, true) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: Fmi3Instance) -> Fmi3Status {
                unsafe { configuration_mode::<M>(c, false) }
            }
            $crate::__fmi3_no_clocks!(fmi3GetIntervalDecimal(*mut Fmi3Float64, *mut Fmi3IntervalQualifier));
            $crate::__fmi3_no_clocks!(fmi3GetIntervalFraction(*mut Fmi3UInt64, *mut Fmi3UInt64, *mut Fmi3IntervalQualifier));
            $crate::__fmi3_no_clocks!(fmi3GetShiftDecimal(*mut Fmi3Float64));
            $crate::__fmi3_no_clocks!(fmi3GetShiftFraction(*mut Fmi3UInt64, *mut Fmi3UInt64));
            $crate::__fmi3_no_clocks!(fmi3SetIntervalDecimal(*const Fmi3Float64));
            $crate::__fmi3_no_clocks!(fmi3SetIntervalFraction(*const Fmi3UInt64, *const Fmi3UInt64));
            $crate::__fmi3_no_clocks!(fmi3SetShiftDecimal(*const Fmi3Float64));
            $crate::__fmi3_no_clocks!(fmi3SetShiftFraction(*const Fmi3UInt64, *const Fmi3UInt64));
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: Fmi3Instance) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3EvaluateDiscreteStates", $crate::mask::GET, "providesEvaluateDiscreteStates = false") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: Fmi3Instance,
                needs: *mut Fmi3Boolean,
                terminate: *mut Fmi3Boolean,
                nominals: *mut Fmi3Boolean,
                values: *mut Fmi3Boolean,
                next_defined: *mut Fmi3Boolean,
                next: *mut Fmi3Float64,
            ) -> Fmi3Status {
                unsafe { update_discrete_states::<M>(c, needs, terminate, nominals, values, next_defined, next) }
            }

            // ----- Model Exchange -----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: Fmi3Instance) -> Fmi3Status {
                unsafe { $crate::ffi::with::<M>(c, "fmi3EnterContinuousTimeMode", |i| i.enter_continuous_time_mode()) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: Fmi3Instance,
                _no_prior: Fmi3Boolean,
                enter: *mut Fmi3Boolean,
                terminate: *mut Fmi3Boolean,
            ) -> Fmi3Status {
                unsafe { completed_integrator_step::<M>(c, enter, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: Fmi3Instance, t: Fmi3Float64) -> Fmi3Status {
                unsafe { $crate::ffi::with::<M>(c, "fmi3SetTime", |i| i.set_time(t)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: Fmi3Instance,
                x: *const Fmi3Float64,
                nx: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::set_continuous_states::<M>(c, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: Fmi3Instance,
                dx: *mut Fmi3Float64,
                nx: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::get_state_array::<M>(c, "fmi3GetContinuousStateDerivatives", dx, nx, |i, dx| i.get_derivatives(dx)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: Fmi3Instance,
                z: *mut Fmi3Float64,
                ni: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::get_state_array::<M>(c, "fmi3GetEventIndicators", z, ni, |i, z| i.get_event_indicators(z.len())) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: Fmi3Instance,
                x: *mut Fmi3Float64,
                nx: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::get_state_array::<M>(c, "fmi3GetContinuousStates", x, nx, |i, x| i.get_continuous_states(x)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: Fmi3Instance,
                x: *mut Fmi3Float64,
                nx: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::get_state_array::<M>(c, "fmi3GetNominalsOfContinuousStates", x, nx, |i, x| i.get_nominals(x)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: Fmi3Instance, n: *mut usize) -> Fmi3Status {
                unsafe { get_number::<M>(c, "fmi3GetNumberOfEventIndicators", n, false) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: Fmi3Instance, n: *mut usize) -> Fmi3Status {
                unsafe { get_number::<M>(c, "fmi3GetNumberOfContinuousStates", n, true) }
            }

            // ----- Co-Simulation -----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3EnterStepMode", $crate::mask::GET, "hasEventMode = false: fmi3ExitInitializationMode enters Step Mode") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: Fmi3Instance,
                _vrs: *const Fmi3ValueReference,
                _nvr: usize,
                _orders: *const Fmi3Int32,
                _values: *mut Fmi3Float64,
                _n: usize,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3GetOutputDerivatives", $crate::mask::GET, "maxOutputDerivativeOrder = 0") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: Fmi3Instance,
                t: Fmi3Float64,
                h: Fmi3Float64,
                _no_prior: Fmi3Boolean,
                event: *mut Fmi3Boolean,
                terminate: *mut Fmi3Boolean,
                early: *mut Fmi3Boolean,
                last: *mut Fmi3Float64,
            ) -> Fmi3Status {
                unsafe { do_step::<M>(c, t, h, event, terminate, early, last) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                c: Fmi3Instance,
                _clock: Fmi3ValueReference,
                _t: Fmi3Float64,
            ) -> Fmi3Status {
                unsafe { $crate::ffi::unsupported::<M>(c, "fmi3ActivateModelPartition", 0, "Scheduled Execution is not offered") }
            }

            // Every entry point has exactly the standard's type (fmi3-abi): a signature that
            // drifts fails to compile.
            const _: f3::fmi3GetVersionTYPE = fmi3GetVersion;
            const _: f3::fmi3SetDebugLoggingTYPE = fmi3SetDebugLogging;
            const _: f3::fmi3InstantiateModelExchangeTYPE = fmi3InstantiateModelExchange;
            const _: f3::fmi3InstantiateCoSimulationTYPE = fmi3InstantiateCoSimulation;
            const _: f3::fmi3InstantiateScheduledExecutionTYPE = fmi3InstantiateScheduledExecution;
            const _: f3::fmi3FreeInstanceTYPE = fmi3FreeInstance;
            const _: f3::fmi3EnterInitializationModeTYPE = fmi3EnterInitializationMode;
            const _: f3::fmi3ExitInitializationModeTYPE = fmi3ExitInitializationMode;
            const _: f3::fmi3EnterEventModeTYPE = fmi3EnterEventMode;
            const _: f3::fmi3TerminateTYPE = fmi3Terminate;
            const _: f3::fmi3ResetTYPE = fmi3Reset;
            const _: f3::fmi3GetFloat32TYPE = fmi3GetFloat32;
            const _: f3::fmi3GetFloat64TYPE = fmi3GetFloat64;
            const _: f3::fmi3GetInt8TYPE = fmi3GetInt8;
            const _: f3::fmi3GetUInt8TYPE = fmi3GetUInt8;
            const _: f3::fmi3GetInt16TYPE = fmi3GetInt16;
            const _: f3::fmi3GetUInt16TYPE = fmi3GetUInt16;
            const _: f3::fmi3GetInt32TYPE = fmi3GetInt32;
            const _: f3::fmi3GetUInt32TYPE = fmi3GetUInt32;
            const _: f3::fmi3GetInt64TYPE = fmi3GetInt64;
            const _: f3::fmi3GetUInt64TYPE = fmi3GetUInt64;
            const _: f3::fmi3GetBooleanTYPE = fmi3GetBoolean;
            const _: f3::fmi3GetStringTYPE = fmi3GetString;
            const _: f3::fmi3GetBinaryTYPE = fmi3GetBinary;
            const _: f3::fmi3GetClockTYPE = fmi3GetClock;
            const _: f3::fmi3SetFloat32TYPE = fmi3SetFloat32;
            const _: f3::fmi3SetFloat64TYPE = fmi3SetFloat64;
            const _: f3::fmi3SetInt8TYPE = fmi3SetInt8;
            const _: f3::fmi3SetUInt8TYPE = fmi3SetUInt8;
            const _: f3::fmi3SetInt16TYPE = fmi3SetInt16;
            const _: f3::fmi3SetUInt16TYPE = fmi3SetUInt16;
            const _: f3::fmi3SetInt32TYPE = fmi3SetInt32;
            const _: f3::fmi3SetUInt32TYPE = fmi3SetUInt32;
            const _: f3::fmi3SetInt64TYPE = fmi3SetInt64;
            const _: f3::fmi3SetUInt64TYPE = fmi3SetUInt64;
            const _: f3::fmi3SetBooleanTYPE = fmi3SetBoolean;
            const _: f3::fmi3SetStringTYPE = fmi3SetString;
            const _: f3::fmi3SetBinaryTYPE = fmi3SetBinary;
            const _: f3::fmi3SetClockTYPE = fmi3SetClock;
            const _: f3::fmi3GetNumberOfVariableDependenciesTYPE = fmi3GetNumberOfVariableDependencies;
            const _: f3::fmi3GetVariableDependenciesTYPE = fmi3GetVariableDependencies;
            const _: f3::fmi3GetFMUStateTYPE = fmi3GetFMUState;
            const _: f3::fmi3SetFMUStateTYPE = fmi3SetFMUState;
            const _: f3::fmi3FreeFMUStateTYPE = fmi3FreeFMUState;
            const _: f3::fmi3SerializedFMUStateSizeTYPE = fmi3SerializedFMUStateSize;
            const _: f3::fmi3SerializeFMUStateTYPE = fmi3SerializeFMUState;
            const _: f3::fmi3DeserializeFMUStateTYPE = fmi3DeserializeFMUState;
            const _: f3::fmi3GetDirectionalDerivativeTYPE = fmi3GetDirectionalDerivative;
            const _: f3::fmi3GetAdjointDerivativeTYPE = fmi3GetAdjointDerivative;
            const _: f3::fmi3EnterConfigurationModeTYPE = fmi3EnterConfigurationMode;
            const _: f3::fmi3ExitConfigurationModeTYPE = fmi3ExitConfigurationMode;
            const _: f3::fmi3GetIntervalDecimalTYPE = fmi3GetIntervalDecimal;
            const _: f3::fmi3GetIntervalFractionTYPE = fmi3GetIntervalFraction;
            const _: f3::fmi3GetShiftDecimalTYPE = fmi3GetShiftDecimal;
            const _: f3::fmi3GetShiftFractionTYPE = fmi3GetShiftFraction;
            const _: f3::fmi3SetIntervalDecimalTYPE = fmi3SetIntervalDecimal;
            const _: f3::fmi3SetIntervalFractionTYPE = fmi3SetIntervalFraction;
            const _: f3::fmi3SetShiftDecimalTYPE = fmi3SetShiftDecimal;
            const _: f3::fmi3SetShiftFractionTYPE = fmi3SetShiftFraction;
            const _: f3::fmi3EvaluateDiscreteStatesTYPE = fmi3EvaluateDiscreteStates;
            const _: f3::fmi3UpdateDiscreteStatesTYPE = fmi3UpdateDiscreteStates;
            const _: f3::fmi3EnterContinuousTimeModeTYPE = fmi3EnterContinuousTimeMode;
            const _: f3::fmi3CompletedIntegratorStepTYPE = fmi3CompletedIntegratorStep;
            const _: f3::fmi3SetTimeTYPE = fmi3SetTime;
            const _: f3::fmi3SetContinuousStatesTYPE = fmi3SetContinuousStates;
            const _: f3::fmi3GetContinuousStateDerivativesTYPE = fmi3GetContinuousStateDerivatives;
            const _: f3::fmi3GetEventIndicatorsTYPE = fmi3GetEventIndicators;
            const _: f3::fmi3GetContinuousStatesTYPE = fmi3GetContinuousStates;
            const _: f3::fmi3GetNominalsOfContinuousStatesTYPE = fmi3GetNominalsOfContinuousStates;
            const _: f3::fmi3GetNumberOfEventIndicatorsTYPE = fmi3GetNumberOfEventIndicators;
            const _: f3::fmi3GetNumberOfContinuousStatesTYPE = fmi3GetNumberOfContinuousStates;
            const _: f3::fmi3EnterStepModeTYPE = fmi3EnterStepMode;
            const _: f3::fmi3GetOutputDerivativesTYPE = fmi3GetOutputDerivatives;
            const _: f3::fmi3DoStepTYPE = fmi3DoStep;
            const _: f3::fmi3ActivateModelPartitionTYPE = fmi3ActivateModelPartition;
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_values {
    ($get:ident, $set:ident, $t:ty, $want:expr, |$v:ident| $from:expr, |$x:ident| $to:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vrs: *const Fmi3ValueReference,
            nvr: usize,
            values: *mut $t,
            n: usize,
        ) -> Fmi3Status {
            unsafe { get::<M, $t>(c, stringify!($get), $want, vrs, nvr, values, n, |$v| $from) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vrs: *const Fmi3ValueReference,
            nvr: usize,
            values: *const $t,
            n: usize,
        ) -> Fmi3Status {
            unsafe {
                set::<M, $t>(c, stringify!($set), $want, vrs, nvr, values, n, |$x: $t| {
                    $to
                })
            }
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_values {
    ($get:ident, $set:ident, $t:ty, $name:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vrs: *const Fmi3ValueReference,
            nvr: usize,
            _values: *mut $t,
            _n: usize,
        ) -> Fmi3Status {
            unsafe { no_such_type::<M>(c, stringify!($get), $name, false, vrs, nvr) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vrs: *const Fmi3ValueReference,
            nvr: usize,
            _values: *const $t,
            _n: usize,
        ) -> Fmi3Status {
            unsafe { no_such_type::<M>(c, stringify!($set), $name, true, vrs, nvr) }
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_clocks {
    ($f:ident($($arg:ty),*)) => {
        #[unsafe(no_mangle)]
        #[allow(unused_variables)]
        pub unsafe extern "C" fn $f(
            c: Fmi3Instance,
            vrs: *const Fmi3ValueReference,
            nvr: usize,
            $(_: $arg),*
        ) -> Fmi3Status {
            unsafe { no_such_type::<M>(c, stringify!($f), "Clock", false, vrs, nvr) }
        }
    };
}
