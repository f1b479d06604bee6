//! The FMI 2.0 Co-Simulation API of our two FMUs, `PendulumPlant` and `RiseController`,
//! driven through the real shared libraries (`dlopen` of the built `.fmu` archives).
//!
//! - every call the standard's state table forbids answers fmi2Error with a log line naming
//!   the function, in every reachable state, and the refused calls leave the instance intact;
//! - bad arguments (NULL pointers, unknown or wrong-type value references, bad step sizes,
//!   a mismatched communication point, bad fmi2Instantiate arguments) are refused the same way;
//! - fmi2GetFMUstate / SetFMUstate and the serialised form restore a closed-loop run bit for bit,
//!   and broken or foreign serialised states are refused;
//! - several instances run in one process, on several threads, each as if alone;
//! - fmi2Reset gives a second run identical to the first, even after changed parameters;
//! - direct feedthrough behaves as declared, and bad parameters are refused at
//!   fmi2ExitInitializationMode with a message naming the variable.
//!
//! The reachable states are Instantiated, InitializationMode, StepComplete, Terminated and
//! Error. StepInProgress, StepFailed and StepCanceled cannot be reached: fmi2DoStep is
//! synchronous and a failed step goes to Error. The plant reaches Error through a failing
//! fmi2DoStep (u = f64::MAX makes the right-hand side overflow); the controller's step cannot
//! fail, so its Error state is reached by restoring a state saved in Error (a serialised
//! state whose machine-state byte is patched, see `controller_in_error_state`).

#[path = "support/project_fmus.rs"]
mod project_fmus;

use std::ffi::{CString, c_char};
use std::ptr;
use std::sync::Barrier;

use cosim::fmi2::{
    FMI2_CO_SIMULATION, FMI2_ERROR, FMI2_FALSE, FMI2_MODEL_EXCHANGE, FMI2_OK, FMI2_TRUE,
    Fmi2FmuState, Fmi2Status, InstantiateArgs,
};
use cosim::{Error, FmiError, Fmu, Instance, LogCollector, Status};

const H: f64 = 1e-3;

// ----- opening and instantiating ---------------------------------------------------------

fn plant_fmu() -> Fmu {
    Fmu::open(project_fmus::fmu_path("PendulumPlant")).expect("open PendulumPlant.fmu")
}

fn controller_fmu() -> Fmu {
    Fmu::open(project_fmus::fmu_path("RiseController")).expect("open RiseController.fmu")
}

fn vr(fmu: &Fmu, name: &str) -> u32 {
    fmu.value_reference(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn vr3(fmu: &Fmu, base: &str) -> [u32; 3] {
    std::array::from_fn(|i| vr(fmu, &format!("{base}[{}]", i + 1)))
}

fn start_value(fmu: &Fmu, name: &str) -> f64 {
    match &fmu.variable(name).expect("variable").kind {
        model_description::VariableKind::Real(r) => r.start.expect("a start value"),
        other => panic!("{name} is not Real: {other:?}"),
    }
}

fn instantiate(fmu: &Fmu, name: &str, log: &LogCollector) -> Instance {
    fmu.instantiate(name, false, log.sink())
        .unwrap_or_else(|e| panic!("instantiate {name}: {e}"))
}

fn initialise(instance: &mut Instance) {
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
}

fn get(instance: &Instance, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    instance
        .get_real(vrs, &mut out)
        .unwrap_or_else(|e| panic!("{e}"));
    out
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

// ----- checking refusals -----------------------------------------------------------------

/// `status` is fmi2Error and the FMU logged, since `before`, an error line naming `function`.
#[track_caller]
fn expect_refused(
    log: &LogCollector,
    before: usize,
    function: &str,
    status: Fmi2Status,
    context: &str,
) {
    let lines = log.lines();
    let new = &lines[before.min(lines.len())..];
    assert_eq!(
        status, FMI2_ERROR,
        "{context}: {function} returned {status}, expected fmi2Error (3); log: {new:?}"
    );
    assert!(
        new.iter().any(|l| l.status == Status::Error
            && l.category == "logStatusError"
            && names(&l.message, function)),
        "{context}: {function} was refused without an error log line naming it; new lines: {new:?}"
    );
}

/// Whether `message` names `function` as a whole word (`fmi2GetReal` is not named by
/// `fmi2GetRealStatus`).
fn names(message: &str, function: &str) -> bool {
    message.match_indices(function).any(|(at, _)| {
        !message[at + function.len()..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
    })
}

/// A safe-API call that must fail with fmi2Error and a logged reason naming `function` and
/// containing every word of `mentions`.
#[track_caller]
fn expect_error<T: std::fmt::Debug>(
    result: Result<T, FmiError>,
    function: &str,
    mentions: &[&str],
    context: &str,
) -> String {
    let error = result.expect_err(&format!("{context}: {function} must be refused"));
    assert_eq!(
        error.status(),
        Some(Status::Error),
        "{context}: {function}: expected fmi2Error, got {error}"
    );
    let message = error
        .message()
        .unwrap_or_else(|| panic!("{context}: {function} refused without a logged reason"))
        .to_owned();
    assert!(
        names(&message, function),
        "{context}: the reason {message:?} does not name {function}"
    );
    for word in mentions {
        assert!(
            message.contains(word),
            "{context}: the reason {message:?} does not mention {word:?}"
        );
    }
    message
}

// ----- the standard's state table ----------------------------------------------------------

/// Every FMI 2.0 Co-Simulation function that takes a component and whose legality depends on
/// the state (fmi2SetDebugLogging, fmi2Reset, fmi2FreeInstance and the FMU-state functions
/// are legal in every state an instance can be in).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Call {
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

const ALL_CALLS: [Call; 22] = {
    use Call::*;
    [
        SetupExperiment,
        EnterInitializationMode,
        ExitInitializationMode,
        Terminate,
        GetReal,
        GetInteger,
        GetBoolean,
        GetString,
        SetReal,
        SetInteger,
        SetBoolean,
        SetString,
        GetDirectionalDerivative,
        SetRealInputDerivatives,
        GetRealOutputDerivatives,
        DoStep,
        CancelStep,
        GetStatus,
        GetRealStatus,
        GetIntegerStatus,
        GetBooleanStatus,
        GetStringStatus,
    ]
};

impl Call {
    fn name(self) -> &'static str {
        use Call::*;
        match self {
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
        }
    }
}

/// The states of the Co-Simulation state machine an instance of ours can reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
}

/// The table of FMI 2.0.4 section 4.2.4 ("State Machine of Calling Sequence from Master to
/// Slave"), written out here independently of the export layer's masks: whether `call` may be
/// made in `state`.
fn allowed(call: Call, state: State) -> bool {
    use Call::*;
    use State as S;
    match call {
        SetupExperiment | EnterInitializationMode => state == S::Instantiated,
        ExitInitializationMode => state == S::InitializationMode,
        // Also StepFailed, which is unreachable here.
        Terminate => state == S::StepComplete,
        GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => {
            state != S::Instantiated
        }
        SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => matches!(
            state,
            S::Instantiated | S::InitializationMode | S::StepComplete
        ),
        GetRealOutputDerivatives => matches!(state, S::StepComplete | S::Terminated | S::Error),
        DoStep => state == S::StepComplete,
        // Only while an asynchronous step is in progress.
        CancelStep => false,
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
            matches!(state, S::StepComplete | S::Terminated)
        }
    }
}

/// Valid arguments for the calls of [`Call`], so that the state is the only thing wrong.
#[derive(Clone, Copy)]
struct Args {
    real_input: u32,
    real_output: u32,
    integer: Option<u32>,
    time: f64,
}

/// Makes `call` on `instance` through the raw function table with valid arguments.
fn raw_call(instance: &Instance, call: Call, args: Args) -> Fmi2Status {
    let f = instance.raw();
    let c = instance.component();
    let input = [args.real_input];
    let output = [args.real_output];
    let none: [u32; 0] = [];
    let mut real = [0.0f64];
    let real_in = [0.0f64];
    let mut int = [0i32];
    let mut boolean = [FMI2_FALSE];
    let mut string: [*const c_char; 0] = [];
    let order = [1i32];
    let mut status = FMI2_OK;
    let (int_vr, int_n) = match args.integer {
        Some(vr) => ([vr], 1),
        None => ([0], 0),
    };
    // Start values of the Integer (enumeration) parameter: the first item, 1.
    let int_in = [1i32];
    use Call::*;
    // SAFETY: every pointer points at a live local buffer holding at least the number of
    // elements passed with it; the component is live (owned by `instance`).
    unsafe {
        match call {
            SetupExperiment => (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            EnterInitializationMode => (f.enter_initialization_mode)(c),
            ExitInitializationMode => (f.exit_initialization_mode)(c),
            Terminate => (f.terminate)(c),
            GetReal => (f.get_real)(c, output.as_ptr(), 1, real.as_mut_ptr()),
            GetInteger => (f.get_integer)(c, int_vr.as_ptr(), int_n, int.as_mut_ptr()),
            GetBoolean => (f.get_boolean)(c, none.as_ptr(), 0, boolean.as_mut_ptr()),
            GetString => (f.get_string)(c, none.as_ptr(), 0, string.as_mut_ptr()),
            SetReal => (f.set_real)(c, input.as_ptr(), 1, real_in.as_ptr()),
            SetInteger => (f.set_integer)(c, int_vr.as_ptr(), int_n, int_in.as_ptr()),
            SetBoolean => (f.set_boolean)(c, none.as_ptr(), 0, boolean.as_ptr()),
            SetString => (f.set_string)(c, none.as_ptr(), 0, string.as_ptr()),
            GetDirectionalDerivative => (f.get_directional_derivative)(
                c,
                output.as_ptr(),
                1,
                input.as_ptr(),
                1,
                real_in.as_ptr(),
                real.as_mut_ptr(),
            ),
            SetRealInputDerivatives => (f.set_real_input_derivatives)(
                c,
                input.as_ptr(),
                1,
                order.as_ptr(),
                real_in.as_ptr(),
            ),
            GetRealOutputDerivatives => (f.get_real_output_derivatives)(
                c,
                output.as_ptr(),
                1,
                order.as_ptr(),
                real.as_mut_ptr(),
            ),
            DoStep => (f.do_step)(c, args.time, H, FMI2_TRUE),
            CancelStep => (f.cancel_step)(c),
            // fmi2DoStepStatus
            GetStatus => (f.get_status)(c, 0, &mut status),
            // fmi2LastSuccessfulTime
            GetRealStatus => (f.get_real_status)(c, 2, real.as_mut_ptr()),
            GetIntegerStatus => (f.get_integer_status)(c, 0, int.as_mut_ptr()),
            // fmi2Terminated
            GetBooleanStatus => (f.get_boolean_status)(c, 3, boolean.as_mut_ptr()),
            // fmi2PendingStatus
            GetStringStatus => {
                let mut s: *const c_char = ptr::null();
                (f.get_string_status)(c, 1, &mut s)
            }
        }
    }
}

/// Makes every call the table forbids in `state`; each must be refused with a log line.
/// Returns how many were made.
fn refuse_all_forbidden(
    instance: &Instance,
    log: &LogCollector,
    state: State,
    args: Args,
) -> usize {
    let mut count = 0;
    for call in ALL_CALLS {
        if allowed(call, state) {
            continue;
        }
        let before = log.lines().len();
        let status = raw_call(instance, call, args);
        let context = format!("{} in state {state:?}", instance.name());
        expect_refused(log, before, call.name(), status, &context);
        count += 1;
    }
    count
}

// ----- a scripted legal run of either FMU -----------------------------------------------------

/// What a scripted run needs to know about one FMU.
struct Subject {
    fmu: Fmu,
    /// Real inputs, driven by [`input_signal`].
    inputs: Vec<u32>,
    /// Real outputs, recorded.
    outputs: Vec<u32>,
    /// An Integer (enumeration) variable, if the model has one.
    integer: Option<u32>,
}

fn plant_subject() -> Subject {
    let fmu = plant_fmu();
    let inputs = [vr3(&fmu, "u"), vr3(&fmu, "d_ext")].concat();
    let outputs = [vr3(&fmu, "q"), vr3(&fmu, "qdot"), vr3(&fmu, "d")].concat();
    Subject {
        fmu,
        inputs,
        outputs,
        integer: None,
    }
}

fn controller_subject() -> Subject {
    let fmu = controller_fmu();
    let inputs = [
        vr3(&fmu, "q"),
        vr3(&fmu, "qdot"),
        vr3(&fmu, "q_d"),
        vr3(&fmu, "qdot_d"),
    ]
    .concat();
    let outputs = [
        vr3(&fmu, "u"),
        vr3(&fmu, "e"),
        vr3(&fmu, "s"),
        vr3(&fmu, "z"),
    ]
    .concat();
    let integer = Some(vr(&fmu, "law"));
    Subject {
        fmu,
        inputs,
        outputs,
        integer,
    }
}

/// A smooth, deterministic input signal: one sinusoid per input.
fn input_signal(t: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.4 * ((i as f64 + 1.0) * 1.7 * t + 0.3 * i as f64).sin())
        .collect()
}

const SCRIPT_STEPS: u64 = 200;

/// A complete legal run on a freshly instantiated (or reset) instance: set-up, initialisation,
/// 200 steps with driven inputs, termination. Returns every recorded output, as bits. With
/// `probe`, every call the table forbids is made (and must be refused) in each state on the way.
fn scripted_run(
    subject: &Subject,
    instance: &mut Instance,
    log: &LogCollector,
    probe: bool,
) -> Vec<u64> {
    let args = |time| Args {
        real_input: subject.inputs[0],
        real_output: subject.outputs[0],
        integer: subject.integer,
        time,
    };
    let mut probed = Vec::new();
    if probe {
        probed.push(refuse_all_forbidden(
            instance,
            log,
            State::Instantiated,
            args(0.0),
        ));
    }
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    if probe {
        probed.push(refuse_all_forbidden(
            instance,
            log,
            State::InitializationMode,
            args(0.0),
        ));
    }
    instance.exit_initialization_mode().unwrap();
    if probe {
        probed.push(refuse_all_forbidden(
            instance,
            log,
            State::StepComplete,
            args(0.0),
        ));
    }
    let mut record = Vec::new();
    for k in 0..SCRIPT_STEPS {
        let t = k as f64 * H;
        instance
            .set_real(&subject.inputs, &input_signal(t, subject.inputs.len()))
            .unwrap();
        record.extend(bits(&get(instance, &subject.outputs)));
        if probe && k == SCRIPT_STEPS / 2 {
            probed.push(refuse_all_forbidden(
                instance,
                log,
                State::StepComplete,
                args(t),
            ));
        }
        instance.do_step(t, H, true).unwrap();
    }
    record.extend(bits(&get(instance, &subject.outputs)));
    instance.terminate().unwrap();
    if probe {
        probed.push(refuse_all_forbidden(
            instance,
            log,
            State::Terminated,
            args(SCRIPT_STEPS as f64 * H),
        ));
        // Instantiated, InitializationMode, StepComplete (twice), Terminated.
        assert_eq!(probed, vec![15, 11, 4, 4, 11], "forbidden calls per state");
    }
    // Outputs stay readable after fmi2Terminate.
    record.extend(bits(&get(instance, &subject.outputs)));
    record
}

fn reference_run(subject: &Subject) -> Vec<u64> {
    let log = LogCollector::new();
    let mut instance = instantiate(&subject.fmu, "reference", &log);
    scripted_run(subject, &mut instance, &log, false)
}

fn every_forbidden_call_is_refused_and_harmless(subject: &Subject) {
    let reference = reference_run(subject);
    let log = LogCollector::new();
    let mut instance = instantiate(&subject.fmu, "probed", &log);
    let probed = scripted_run(subject, &mut instance, &log, true);
    assert!(
        probed == reference,
        "refused calls changed the run of {}",
        subject.fmu.model_identifier()
    );
    // And once more on the same instance after fmi2Reset.
    instance.reset().unwrap();
    let again = scripted_run(subject, &mut instance, &log, true);
    assert!(
        again == reference,
        "run after the probed run and fmi2Reset differs"
    );
    let refusals = log
        .lines()
        .iter()
        .filter(|l| l.status == Status::Error)
        .count();
    eprintln!(
        "{}: {refusals} forbidden calls refused, e.g. {:?}",
        subject.fmu.model_identifier(),
        log.lines()
            .iter()
            .find(|l| l.status == Status::Error)
            .map(|l| &l.message)
    );
}

#[test]
fn plant_refuses_every_forbidden_call_of_the_state_table() {
    every_forbidden_call_is_refused_and_harmless(&plant_subject());
}

#[test]
fn controller_refuses_every_forbidden_call_of_the_state_table() {
    every_forbidden_call_is_refused_and_harmless(&controller_subject());
}

/// In the Error state the forbidden calls are refused, the permitted ones (get values, get the
/// FMU state, set debug logging, reset) work, and after fmi2Reset a run equals a fresh one.
fn error_state_checks(subject: &Subject, instance: &mut Instance, log: &LogCollector, time: f64) {
    let args = Args {
        real_input: subject.inputs[0],
        real_output: subject.outputs[0],
        integer: subject.integer,
        time,
    };
    let refused = refuse_all_forbidden(instance, log, State::Error, args);
    assert_eq!(refused, 16, "forbidden calls in Error");
    // Permitted in Error.
    let values = get(instance, &subject.outputs);
    assert!(values.iter().all(|v| v.is_finite()), "{values:?}");
    let state = instance.get_fmu_state().expect("fmi2GetFMUstate in Error");
    instance.free_fmu_state(state).unwrap();
    instance.set_debug_logging(false, &[]).unwrap();
    instance.reset().expect("fmi2Reset from Error");
    let after = scripted_run(subject, instance, log, false);
    assert!(
        after == reference_run(subject),
        "run after fmi2Reset from Error differs from a fresh run"
    );
}

#[test]
fn plant_in_error_state_after_a_failing_step() {
    let subject = plant_subject();
    let log = LogCollector::new();
    let mut plant = instantiate(&subject.fmu, "plant", &log);
    initialise(&mut plant);
    for k in 0..10 {
        plant.do_step(k as f64 * H, H, true).unwrap();
    }
    let t = 10.0 * H;
    // A finite but enormous torque: the accelerations overflow and the integrator gives up.
    plant
        .set_real(&vr3(&subject.fmu, "u"), &[f64::MAX; 3])
        .unwrap();
    let before = log.lines().len();
    // SAFETY: a live component and plain values.
    let status = unsafe { (plant.raw().do_step)(plant.component(), t, H, FMI2_TRUE) };
    expect_refused(
        &log,
        before,
        "fmi2DoStep",
        status,
        "plant with u = f64::MAX",
    );
    error_state_checks(&subject, &mut plant, &log, t);
}

/// The controller's step cannot fail, so its Error state is reached by restoring a state that
/// was saved in Error: a serialised StepComplete state with its machine-state byte set to
/// Error (layout of `fmi-export/src/snapshot.rs`: magic, u32 version, u32 GUID length, GUID,
/// u8 machine state; code 64 = Error in `fmi-export/src/instance.rs`).
#[test]
fn controller_in_error_state() {
    let subject = controller_subject();
    let log = LogCollector::new();
    let mut controller = instantiate(&subject.fmu, "controller", &log);
    initialise(&mut controller);
    for k in 0..10 {
        controller.do_step(k as f64 * H, H, true).unwrap();
    }
    let state = controller.get_fmu_state().unwrap();
    let mut bytes = controller.serialize_fmu_state(&state).unwrap();
    controller.free_fmu_state(state).unwrap();
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let at = 16 + guid_len;
    assert_eq!(bytes[at], 1 << 2, "the saved state is StepComplete");
    bytes[at] = 1 << 6;
    let in_error = controller.deserialize_fmu_state(&bytes).unwrap();
    controller.set_fmu_state(&in_error).unwrap();
    controller.free_fmu_state(in_error).unwrap();
    error_state_checks(&subject, &mut controller, &log, 10.0 * H);
}

// ----- bad arguments ------------------------------------------------------------------------

/// Calls with bad arguments in step mode: each is refused with a log line naming the function,
/// and afterwards the instance runs exactly like one that never saw them.
fn bad_arguments_are_refused(subject: &Subject, fixed_parameter: Option<u32>) {
    let fmu = &subject.fmu;
    let log = LogCollector::new();
    let mut instance = instantiate(fmu, "target", &log);
    initialise(&mut instance);
    let f = *instance.raw();
    let c = instance.component();
    let input = subject.inputs[0];
    let output = subject.outputs[0];
    let unknown = 9_999_999u32;
    let mut value = [0.0f64; 2];
    let mut int = [0i32; 2];
    let context = fmu.model_identifier().to_owned();
    let check = |function: &str, status: Fmi2Status, before: usize, what: &str| {
        expect_refused(
            &log,
            before,
            function,
            status,
            &format!("{context}: {what}"),
        );
    };
    let mark = || log.lines().len();

    // SAFETY: the component is live; each pointer of every call in this block is either
    // deliberately NULL (the FMU must check it before use) or points at a live local buffer
    // holding at least the number of elements passed with it.
    unsafe {
        let b = mark();
        check(
            "fmi2GetReal",
            (f.get_real)(c, ptr::null(), 1, value.as_mut_ptr()),
            b,
            "vr = NULL",
        );
        let b = mark();
        check(
            "fmi2GetReal",
            (f.get_real)(c, [output].as_ptr(), 1, ptr::null_mut()),
            b,
            "value = NULL",
        );
        let b = mark();
        check(
            "fmi2SetReal",
            (f.set_real)(c, ptr::null(), 1, value.as_ptr()),
            b,
            "vr = NULL",
        );
        let b = mark();
        check(
            "fmi2SetReal",
            (f.set_real)(c, [input].as_ptr(), 1, ptr::null()),
            b,
            "value = NULL",
        );
        let b = mark();
        check(
            "fmi2GetInteger",
            (f.get_integer)(c, ptr::null(), 1, int.as_mut_ptr()),
            b,
            "vr = NULL",
        );
        let b = mark();
        check(
            "fmi2SetInteger",
            (f.set_integer)(c, ptr::null(), 1, int.as_ptr()),
            b,
            "vr = NULL",
        );
        let b = mark();
        check(
            "fmi2GetBoolean",
            (f.get_boolean)(c, ptr::null(), 1, int.as_mut_ptr()),
            b,
            "vr = NULL",
        );
        let b = mark();
        check(
            "fmi2SetBoolean",
            (f.set_boolean)(c, [input].as_ptr(), 1, ptr::null()),
            b,
            "value = NULL",
        );
        let b = mark();
        check(
            "fmi2GetString",
            (f.get_string)(c, [input].as_ptr(), 1, ptr::null_mut()),
            b,
            "value = NULL",
        );
        let b = mark();
        check(
            "fmi2SetString",
            (f.set_string)(c, ptr::null(), 1, ptr::null()),
            b,
            "vr = NULL",
        );

        // Unknown and wrong-type value references.
        let b = mark();
        check(
            "fmi2GetReal",
            (f.get_real)(c, [unknown].as_ptr(), 1, value.as_mut_ptr()),
            b,
            "unknown vr",
        );
        let b = mark();
        check(
            "fmi2SetReal",
            (f.set_real)(c, [unknown].as_ptr(), 1, value.as_ptr()),
            b,
            "unknown vr",
        );
        let b = mark();
        check(
            "fmi2GetInteger",
            (f.get_integer)(c, [output].as_ptr(), 1, int.as_mut_ptr()),
            b,
            "Integer get of a Real",
        );
        let b = mark();
        check(
            "fmi2SetInteger",
            (f.set_integer)(c, [input].as_ptr(), 1, int.as_ptr()),
            b,
            "Integer set of a Real",
        );
        let b = mark();
        check(
            "fmi2GetBoolean",
            (f.get_boolean)(c, [output].as_ptr(), 1, int.as_mut_ptr()),
            b,
            "Boolean get of a Real",
        );
        let b = mark();
        check(
            "fmi2SetBoolean",
            (f.set_boolean)(c, [input].as_ptr(), 1, int.as_ptr()),
            b,
            "Boolean set of a Real",
        );
        let b = mark();
        check(
            "fmi2GetString",
            (f.get_string)(c, [output].as_ptr(), 1, [ptr::null(); 1].as_mut_ptr()),
            b,
            "String get of a Real",
        );
        if let Some(integer) = subject.integer {
            let b = mark();
            check(
                "fmi2GetReal",
                (f.get_real)(c, [integer].as_ptr(), 1, value.as_mut_ptr()),
                b,
                "Real get of an Integer",
            );
            let b = mark();
            check(
                "fmi2SetReal",
                (f.set_real)(c, [integer].as_ptr(), 1, value.as_ptr()),
                b,
                "Real set of an Integer",
            );
        }

        // Setting what may not be set in step mode.
        let b = mark();
        check(
            "fmi2SetReal",
            (f.set_real)(c, [output].as_ptr(), 1, value.as_ptr()),
            b,
            "an output",
        );
        if let Some(fixed) = fixed_parameter {
            let b = mark();
            check(
                "fmi2SetReal",
                (f.set_real)(c, [fixed].as_ptr(), 1, [0.5].as_ptr()),
                b,
                "a fixed parameter in step mode",
            );
        }
        if let Some(integer) = subject.integer {
            let b = mark();
            check(
                "fmi2SetInteger",
                (f.set_integer)(c, [integer].as_ptr(), 1, [2].as_ptr()),
                b,
                "a fixed enumeration in step mode",
            );
        }
        let b = mark();
        check(
            "fmi2SetReal",
            (f.set_real)(c, [input].as_ptr(), 1, [f64::NAN].as_ptr()),
            b,
            "a NaN input",
        );

        // All or nothing: a valid input next to an unknown reference is not written either.
        let before_value = get(&instance, &[input])[0];
        let b = mark();
        check(
            "fmi2SetReal",
            (f.set_real)(c, [input, unknown].as_ptr(), 2, [7.0, 1.0].as_ptr()),
            b,
            "valid + unknown vr",
        );
        assert_eq!(
            get(&instance, &[input])[0].to_bits(),
            before_value.to_bits(),
            "a refused fmi2SetReal wrote a value"
        );

        // The FMU-state functions.
        let b = mark();
        check(
            "fmi2GetFMUstate",
            (f.get_fmu_state)(c, ptr::null_mut()),
            b,
            "FMUstate = NULL",
        );
        let b = mark();
        check(
            "fmi2SetFMUstate",
            (f.set_fmu_state)(c, ptr::null_mut()),
            b,
            "FMUstate = NULL",
        );
        let b = mark();
        check(
            "fmi2FreeFMUstate",
            (f.free_fmu_state)(c, ptr::null_mut()),
            b,
            "FMUstate = NULL",
        );
        let mut null_state: Fmi2FmuState = ptr::null_mut();
        assert_eq!(
            (f.free_fmu_state)(c, &mut null_state),
            FMI2_OK,
            "freeing *FMUstate = NULL is a no-op"
        );
        let mut size = 0usize;
        let b = mark();
        check(
            "fmi2SerializedFMUstateSize",
            (f.serialized_fmu_state_size)(c, ptr::null_mut(), &mut size),
            b,
            "FMUstate = NULL",
        );
        let mut state: Fmi2FmuState = ptr::null_mut();
        assert_eq!((f.get_fmu_state)(c, &mut state), FMI2_OK);
        let b = mark();
        check(
            "fmi2SerializedFMUstateSize",
            (f.serialized_fmu_state_size)(c, state, ptr::null_mut()),
            b,
            "size = NULL",
        );
        assert_eq!((f.serialized_fmu_state_size)(c, state, &mut size), FMI2_OK);
        let mut buffer = vec![0 as c_char; size];
        let b = mark();
        check(
            "fmi2SerializeFMUstate",
            (f.serialize_fmu_state)(c, ptr::null_mut(), buffer.as_mut_ptr(), size),
            b,
            "FMUstate = NULL",
        );
        let b = mark();
        check(
            "fmi2SerializeFMUstate",
            (f.serialize_fmu_state)(c, state, ptr::null_mut(), size),
            b,
            "serializedState = NULL",
        );
        let b = mark();
        check(
            "fmi2SerializeFMUstate",
            (f.serialize_fmu_state)(c, state, buffer.as_mut_ptr(), size - 1),
            b,
            "size one short",
        );
        assert_eq!(
            (f.serialize_fmu_state)(c, state, buffer.as_mut_ptr(), size),
            FMI2_OK
        );
        let b = mark();
        check(
            "fmi2DeSerializeFMUstate",
            (f.deserialize_fmu_state)(c, ptr::null(), size, &mut null_state),
            b,
            "serializedState = NULL",
        );
        let b = mark();
        check(
            "fmi2DeSerializeFMUstate",
            (f.deserialize_fmu_state)(c, buffer.as_ptr(), size, ptr::null_mut()),
            b,
            "FMUstate = NULL",
        );
        assert!(
            null_state.is_null(),
            "a refused fmi2DeSerializeFMUstate returned a state"
        );
        assert_eq!((f.free_fmu_state)(c, &mut state), FMI2_OK);
        assert!(state.is_null(), "fmi2FreeFMUstate sets *FMUstate to NULL");

        // fmi2SetDebugLogging.
        let b = mark();
        check(
            "fmi2SetDebugLogging",
            (f.set_debug_logging)(c, FMI2_TRUE, 1, ptr::null()),
            b,
            "categories = NULL",
        );
        let b = mark();
        check(
            "fmi2SetDebugLogging",
            (f.set_debug_logging)(c, FMI2_TRUE, 1, [ptr::null()].as_ptr()),
            b,
            "categories[0] = NULL",
        );
        let nonsense = CString::new("noSuchCategory").unwrap();
        let b = mark();
        check(
            "fmi2SetDebugLogging",
            (f.set_debug_logging)(c, FMI2_TRUE, 1, [nonsense.as_ptr()].as_ptr()),
            b,
            "unknown category",
        );

        // Status functions with value = NULL.
        let b = mark();
        check(
            "fmi2GetStatus",
            (f.get_status)(c, 0, ptr::null_mut()),
            b,
            "value = NULL",
        );
        let b = mark();
        check(
            "fmi2GetRealStatus",
            (f.get_real_status)(c, 2, ptr::null_mut()),
            b,
            "value = NULL",
        );

        // fmi2DoStep with bad times.
        for (t, h, what) in [
            (0.0, f64::NAN, "h = NaN"),
            (0.0, -H, "h < 0"),
            (0.0, 0.0, "h = 0"),
            (0.0, f64::INFINITY, "h = inf"),
            (0.5, H, "currentCommunicationPoint ahead of the FMU"),
            (-H, H, "currentCommunicationPoint behind the FMU"),
            (f64::NAN, H, "currentCommunicationPoint = NaN"),
        ] {
            let b = mark();
            check("fmi2DoStep", (f.do_step)(c, t, h, FMI2_TRUE), b, what);
        }
    }

    // Nothing of this touched the run: it continues exactly like a clean instance.
    let clean_log = LogCollector::new();
    let mut clean = instantiate(fmu, "clean", &clean_log);
    initialise(&mut clean);
    for k in 0..100 {
        let t = k as f64 * H;
        let u = input_signal(t, subject.inputs.len());
        for i in [&mut instance, &mut clean] {
            i.set_real(&subject.inputs, &u).unwrap();
            i.do_step(t, H, true).unwrap();
        }
        assert_eq!(
            bits(&get(&instance, &subject.outputs)),
            bits(&get(&clean, &subject.outputs)),
            "{context}: after the refused calls the run differs at step {k}"
        );
    }
    assert!(
        clean_log.lines().iter().all(|l| l.status != Status::Error),
        "the clean run logged errors: {:?}",
        clean_log.lines()
    );
}

#[test]
fn plant_refuses_bad_arguments() {
    let subject = plant_subject();
    let fixed = vr(&subject.fmu, "m[1]");
    bad_arguments_are_refused(&subject, Some(fixed));
}

#[test]
fn controller_refuses_bad_arguments() {
    let subject = controller_subject();
    bad_arguments_are_refused(&subject, None);
    // A tunable gain may change between steps, but not to a value the model refuses.
    let log = LogCollector::new();
    let mut controller = instantiate(&subject.fmu, "controller", &log);
    initialise(&mut controller);
    let alpha = vr(&subject.fmu, "alpha");
    let old = get(&controller, &[alpha]);
    expect_error(
        controller.set_real(&[alpha], &[-1.0]),
        "fmi2SetReal",
        &["alpha"],
        "alpha = -1 between steps",
    );
    assert_eq!(bits(&get(&controller, &[alpha])), bits(&old));
}

/// Setting outputs before initialisation is refused as well.
#[test]
fn outputs_cannot_be_set_before_initialisation() {
    for subject in [plant_subject(), controller_subject()] {
        let log = LogCollector::new();
        let mut instance = instantiate(&subject.fmu, "x", &log);
        expect_error(
            instance.set_real(&subject.outputs[..1], &[0.25]),
            "fmi2SetReal",
            &[],
            "an output in Instantiated",
        );
        instance.setup_experiment(None, 0.0, None).unwrap();
        instance.enter_initialization_mode().unwrap();
        expect_error(
            instance.set_real(&subject.outputs[..1], &[0.25]),
            "fmi2SetReal",
            &[],
            "an output in InitializationMode",
        );
        instance.exit_initialization_mode().unwrap();
    }
}

#[test]
fn instantiate_refuses_bad_arguments_and_free_instance_of_null_is_harmless() {
    for fmu in [plant_fmu(), controller_fmu()] {
        let guid = fmu.model_description().guid.clone();
        let resources = fmu.resource_uri().to_owned();
        let cases: [(&str, i32, &str, &str); 4] = [
            (
                "wrong GUID",
                FMI2_CO_SIMULATION,
                "wrong",
                "{00000000-0000-0000-0000-000000000000}",
            ),
            ("ModelExchange", FMI2_MODEL_EXCHANGE, "me", &guid),
            ("fmuType 7", 7, "seven", &guid),
            ("empty instance name", FMI2_CO_SIMULATION, "", &guid),
        ];
        for (what, fmu_type, name, guid) in cases {
            let log = LogCollector::new();
            let result = Instance::instantiate(
                fmu.library(),
                InstantiateArgs {
                    instance_name: name,
                    fmu_type,
                    guid,
                    resource_location: &resources,
                    visible: false,
                    logging_on: false,
                    log_sink: log.sink(),
                },
            );
            let error = result.expect_err(&format!("{what}: fmi2Instantiate must return NULL"));
            assert!(matches!(error, Error::Instantiate { .. }), "{error:?}");
            let lines = log.lines();
            assert!(
                lines
                    .iter()
                    .any(|l| l.status == Status::Error && l.message.contains("fmi2Instantiate")),
                "{what}: no error line naming fmi2Instantiate: {lines:?}"
            );
            eprintln!("{what}: {error}");
        }

        // NULL strings and NULL callbacks, through the raw function. The callbacks of a live
        // instance route any message into its collector.
        let log = LogCollector::new();
        let host = instantiate(&fmu, "host", &log);
        let f = host.raw();
        let name = CString::new("raw").unwrap();
        let c_guid = CString::new(guid.as_str()).unwrap();
        let c_resources = CString::new(resources.as_str()).unwrap();
        let callbacks = host.callbacks() as *const _;
        for (what, name_ptr, guid_ptr, callbacks_ptr, logs) in [
            (
                "instanceName = NULL",
                ptr::null(),
                c_guid.as_ptr(),
                callbacks,
                true,
            ),
            ("GUID = NULL", name.as_ptr(), ptr::null(), callbacks, true),
            (
                "functions = NULL",
                name.as_ptr(),
                c_guid.as_ptr(),
                ptr::null(),
                false,
            ),
        ] {
            let before = log.lines().len();
            // SAFETY: every non-null pointer is a live NUL-terminated string or the host
            // instance's callback table, which outlives the call.
            let component = unsafe {
                (f.instantiate)(
                    name_ptr,
                    FMI2_CO_SIMULATION,
                    guid_ptr,
                    c_resources.as_ptr(),
                    callbacks_ptr,
                    FMI2_FALSE,
                    FMI2_FALSE,
                )
            };
            assert!(
                component.is_null(),
                "{what}: fmi2Instantiate must return NULL"
            );
            if logs {
                let new = &log.lines()[before..];
                assert!(
                    new.iter().any(|l| l.status == Status::Error
                        && l.message.contains("fmi2Instantiate")),
                    "{what}: no error line naming fmi2Instantiate: {new:?}"
                );
            }
        }
        // SAFETY: fmi2FreeInstance(NULL) must be a no-op.
        unsafe { (f.free_instance)(ptr::null_mut()) };
        // The host is unaffected by all this.
        let mut host = host;
        initialise(&mut host);
        host.do_step(0.0, H, true).unwrap();
    }
}

/// Functions on a NULL component, and a component of the other FMU, answer fmi2Error
/// (nothing can be logged: there is no instance to log for).
#[test]
fn null_and_foreign_components_are_refused() {
    let plant_fmu = plant_fmu();
    let controller_fmu = controller_fmu();
    let log = LogCollector::new();
    let mut plant = instantiate(&plant_fmu, "plant", &log);
    let mut controller = instantiate(&controller_fmu, "controller", &log);
    initialise(&mut plant);
    initialise(&mut controller);
    let pf = *plant.raw();
    let cf = *controller.raw();
    let mut value = [0.0];
    // SAFETY: NULL components must be refused before use; a component of the other FMU is a
    // live allocation the callee must recognise as foreign (by its tag) before using it.
    unsafe {
        assert_eq!((pf.do_step)(ptr::null_mut(), 0.0, H, FMI2_TRUE), FMI2_ERROR);
        assert_eq!(
            (pf.get_real)(ptr::null_mut(), [0].as_ptr(), 1, value.as_mut_ptr()),
            FMI2_ERROR
        );
        assert_eq!((cf.reset)(ptr::null_mut()), FMI2_ERROR);
        assert_eq!((cf.terminate)(ptr::null_mut()), FMI2_ERROR);
        assert_eq!(
            (cf.do_step)(plant.component(), 0.0, H, FMI2_TRUE),
            FMI2_ERROR
        );
        assert_eq!(
            (pf.do_step)(controller.component(), 0.0, H, FMI2_TRUE),
            FMI2_ERROR
        );
    }
    plant.do_step(0.0, H, true).unwrap();
    controller.do_step(0.0, H, true).unwrap();
}

// ----- the closed loop ------------------------------------------------------------------------

/// Plant and controller in Gauss-Seidel order: plant q, qdot -> controller; controller u ->
/// plant; both step.
struct ClosedLoop {
    plant: Instance,
    controller: Instance,
    p_u: [u32; 3],
    p_y: [u32; 6],
    p_d: [u32; 3],
    c_y: [u32; 6],
    c_u: [u32; 3],
    c_z: [u32; 3],
}

/// One communication point of the loop: plant q, qdot, d and controller u, z, as bits.
type Sample = [u64; 15];

impl ClosedLoop {
    fn new(plant_fmu: &Fmu, controller_fmu: &Fmu, name: &str, log: &LogCollector) -> ClosedLoop {
        let mut plant = instantiate(plant_fmu, &format!("{name}.plant"), log);
        let mut controller = instantiate(controller_fmu, &format!("{name}.controller"), log);
        initialise(&mut plant);
        initialise(&mut controller);
        Self::from_instances(plant_fmu, controller_fmu, plant, controller)
    }

    fn from_instances(
        plant_fmu: &Fmu,
        controller_fmu: &Fmu,
        plant: Instance,
        controller: Instance,
    ) -> ClosedLoop {
        let y = |fmu: &Fmu| {
            let q = vr3(fmu, "q");
            let qdot = vr3(fmu, "qdot");
            [q[0], q[1], q[2], qdot[0], qdot[1], qdot[2]]
        };
        ClosedLoop {
            p_u: vr3(plant_fmu, "u"),
            p_y: y(plant_fmu),
            p_d: vr3(plant_fmu, "d"),
            c_y: y(controller_fmu),
            c_u: vr3(controller_fmu, "u"),
            c_z: vr3(controller_fmu, "z"),
            plant,
            controller,
        }
    }

    /// Exchanges the values at t_k and returns them.
    fn exchange(&mut self) -> Sample {
        let y = get(&self.plant, &self.p_y);
        self.controller.set_real(&self.c_y, &y).unwrap();
        let u = get(&self.controller, &self.c_u);
        self.plant.set_real(&self.p_u, &u).unwrap();
        let d = get(&self.plant, &self.p_d);
        let z = get(&self.controller, &self.c_z);
        let all = [y, d, u, z].concat();
        std::array::from_fn(|i| all[i].to_bits())
    }

    /// Exchanges at step `k` (t = k·h), then steps both; returns the exchanged values.
    fn step(&mut self, k: u64) -> Sample {
        let t = k as f64 * H;
        let sample = self.exchange();
        self.plant.do_step(t, H, true).unwrap();
        self.controller.do_step(t, H, true).unwrap();
        sample
    }

    /// Steps `n` times from step `from`, returning the sample before every step and the one
    /// after the last.
    fn run(&mut self, from: u64, n: u64) -> Vec<Sample> {
        let mut out: Vec<Sample> = (from..from + n).map(|k| self.step(k)).collect();
        out.push(self.exchange());
        out
    }
}

#[test]
fn fmu_state_and_serialised_state_restore_the_closed_loop_bit_for_bit() {
    let plant_fmu = plant_fmu();
    let controller_fmu = controller_fmu();
    let log = LogCollector::new();
    let mut a = ClosedLoop::new(&plant_fmu, &controller_fmu, "a", &log);
    a.run(0, 1000);
    let plant_state = a.plant.get_fmu_state().unwrap();
    let controller_state = a.controller.get_fmu_state().unwrap();
    let second = a.run(1000, 1000);
    assert_ne!(second[0], second[1000], "the loop does not move");

    // Back to t = 1 s in the same instances.
    a.plant.set_fmu_state(&plant_state).unwrap();
    a.controller.set_fmu_state(&controller_state).unwrap();
    let again = a.run(1000, 1000);
    let first_difference = second.iter().zip(&again).position(|(x, y)| x != y);
    assert_eq!(first_difference, None, "fmi2SetFMUstate: rerun differs");

    // Through the bytes, into fresh, initialised instances.
    let plant_bytes = a.plant.serialize_fmu_state(&plant_state).unwrap();
    let controller_bytes = a.controller.serialize_fmu_state(&controller_state).unwrap();
    let mut b = ClosedLoop::new(&plant_fmu, &controller_fmu, "b", &log);
    let p = b.plant.deserialize_fmu_state(&plant_bytes).unwrap();
    let c = b
        .controller
        .deserialize_fmu_state(&controller_bytes)
        .unwrap();
    b.plant.set_fmu_state(&p).unwrap();
    b.controller.set_fmu_state(&c).unwrap();
    let restored = b.run(1000, 1000);
    let first_difference = second.iter().zip(&restored).position(|(x, y)| x != y);
    assert_eq!(
        first_difference, None,
        "fmi2DeSerializeFMUstate into fresh instances: continuation differs"
    );
    // A state can be set again and again.
    b.plant.set_fmu_state(&p).unwrap();
    b.controller.set_fmu_state(&c).unwrap();
    assert!(b.run(1000, 1000) == second);

    // A serialised state round-trips to the same bytes.
    assert_eq!(b.plant.serialize_fmu_state(&p).unwrap(), plant_bytes);
    assert_eq!(
        b.controller.serialize_fmu_state(&c).unwrap(),
        controller_bytes
    );

    for (instance, state) in [(&mut a.plant, plant_state), (&mut b.plant, p)] {
        instance.free_fmu_state(state).unwrap();
    }
    for (instance, state) in [
        (&mut a.controller, controller_state),
        (&mut b.controller, c),
    ] {
        instance.free_fmu_state(state).unwrap();
    }
    assert!(
        log.lines().iter().all(|l| l.status != Status::Error),
        "{:?}",
        log.lines()
    );
}

fn corrupted_states_are_refused(fmu: &Fmu, model_state_len: usize) {
    let log = LogCollector::new();
    let mut instance = instantiate(fmu, "x", &log);
    initialise(&mut instance);
    for k in 0..20 {
        instance.do_step(k as f64 * H, H, true).unwrap();
    }
    let state = instance.get_fmu_state().unwrap();
    let bytes = instance.serialize_fmu_state(&state).unwrap();
    instance.free_fmu_state(state).unwrap();
    const F: &str = "fmi2DeSerializeFMUstate";
    let context = fmu.model_identifier();

    // Every truncation.
    for len in 0..bytes.len() {
        expect_error(
            instance.deserialize_fmu_state(&bytes[..len]),
            F,
            &[],
            &format!("{context}: truncated to {len} of {} bytes", bytes.len()),
        );
    }
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let state_at = 16 + guid_len;
    let values_at = state_at + 1 + 4 * 8;
    let n_values = u32::from_le_bytes(bytes[values_at..values_at + 4].try_into().unwrap());
    let model_at = values_at + 4 + 8 * n_values as usize;
    assert_eq!(
        bytes.len(),
        model_at + 4 + 8 * model_state_len,
        "serialised layout"
    );
    let patch = |at: usize, with: &[u8]| {
        let mut b = bytes.clone();
        b[at..at + with.len()].copy_from_slice(with);
        b
    };
    let mut trailing = bytes.clone();
    trailing.push(0);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("bad magic", patch(0, b"X"), "magic"),
        (
            "format version 99",
            patch(8, &99u32.to_le_bytes()),
            "version",
        ),
        ("another GUID", patch(16, &[bytes[16] ^ 1]), "GUID"),
        (
            "machine state 0xFF",
            patch(state_at, &[0xFF]),
            "machine state",
        ),
        (
            "one value too many",
            patch(values_at, &(n_values + 1).to_le_bytes()),
            "",
        ),
        (
            "one value too few",
            patch(values_at, &(n_values - 1).to_le_bytes()),
            "",
        ),
        (
            "huge model block",
            patch(model_at, &u32::MAX.to_le_bytes()),
            "",
        ),
        (
            "model block one short",
            patch(model_at, &(model_state_len as u32 - 1).to_le_bytes()),
            "",
        ),
        ("a trailing byte", trailing, "trailing"),
    ];
    for (what, data, word) in cases {
        let words: &[&str] = if word.is_empty() { &[] } else { &[word] };
        let message = expect_error(
            instance.deserialize_fmu_state(&data),
            F,
            words,
            &format!("{context}: {what}"),
        );
        eprintln!("{context}: {what}: {message}");
    }
    // The instance still works.
    instance.do_step(20.0 * H, H, true).unwrap();
}

#[test]
fn truncated_and_corrupted_serialised_states_are_refused() {
    corrupted_states_are_refused(&plant_fmu(), 8);
    corrupted_states_are_refused(&controller_fmu(), 4);
}

/// Well-formed serialised states that no instance can have saved: the machine state Fatal
/// (fmi2GetFMUstate is not allowed there, and an instance restored into it is dead for good:
/// every later call, fmi2Reset included, answers fmi2Error without a reason), and a NaN time
/// (fmi2DoStep's communication-point check compares against it and lets any time through).
/// Both must be refused like any other corrupted state.
#[test]
fn serialised_states_no_instance_could_have_saved_are_refused() {
    let mut failures = Vec::new();
    for fmu in [plant_fmu(), controller_fmu()] {
        let log = LogCollector::new();
        let mut instance = instantiate(&fmu, "x", &log);
        initialise(&mut instance);
        instance.do_step(0.0, H, true).unwrap();
        let state = instance.get_fmu_state().unwrap();
        let bytes = instance.serialize_fmu_state(&state).unwrap();
        instance.free_fmu_state(state).unwrap();
        let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let state_at = 16 + guid_len;
        let mut fatal = bytes.clone();
        // MachineState::Fatal in fmi-export/src/instance.rs.
        fatal[state_at] = 1 << 7;
        let mut nan_time = bytes.clone();
        nan_time[state_at + 1..state_at + 9].copy_from_slice(&f64::NAN.to_le_bytes());
        for (what, data) in [("machine state Fatal", fatal), ("time NaN", nan_time)] {
            match instance.deserialize_fmu_state(&data) {
                Err(e) if e.status() == Some(Status::Error) && e.message().is_some() => {}
                Err(e) => failures.push(format!(
                    "{}: {what}: refused without a reason: {e}",
                    fmu.model_identifier()
                )),
                Ok(restored) => {
                    let set = instance.set_fmu_state(&restored);
                    let reset = instance.reset();
                    failures.push(format!(
                        "{}: {what}: fmi2DeSerializeFMUstate accepted it; fmi2SetFMUstate then \
                         gave {set:?}, fmi2Reset {reset:?}",
                        fmu.model_identifier()
                    ));
                    // An instance stuck in Fatal cannot even free the state: it leaks when
                    // `restored` goes out of scope (dropping an FmuState does not free it).
                    // Start the next case on a healthy instance.
                    instance = instantiate(&fmu, "x", &log);
                    initialise(&mut instance);
                    instance.do_step(0.0, H, true).unwrap();
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_plant_state_given_to_the_controller_is_refused() {
    let plant_fmu = plant_fmu();
    let controller_fmu = controller_fmu();
    let log = LogCollector::new();
    let mut lp = ClosedLoop::new(&plant_fmu, &controller_fmu, "loop", &log);
    lp.run(0, 10);
    let plant_state = lp.plant.get_fmu_state().unwrap();
    let plant_bytes = lp.plant.serialize_fmu_state(&plant_state).unwrap();
    let controller_state = lp.controller.get_fmu_state().unwrap();
    let controller_bytes = lp
        .controller
        .serialize_fmu_state(&controller_state)
        .unwrap();

    // The bytes.
    expect_error(
        lp.controller.deserialize_fmu_state(&plant_bytes),
        "fmi2DeSerializeFMUstate",
        &["GUID"],
        "plant bytes into the controller",
    );
    expect_error(
        lp.plant.deserialize_fmu_state(&controller_bytes),
        "fmi2DeSerializeFMUstate",
        &["GUID"],
        "controller bytes into the plant",
    );

    // The opaque pointer (the safe layer would refuse a foreign state itself: go raw).
    let c = &lp.controller;
    let before = log.lines().len();
    // SAFETY: a live component and a live FMU state of the other FMU, which the callee must
    // recognise as foreign before using it.
    let status = unsafe { (c.raw().set_fmu_state)(c.component(), plant_state.as_raw()) };
    expect_refused(
        &log,
        before,
        "fmi2SetFMUstate",
        status,
        "plant state pointer into the controller",
    );
    let mut size = 0usize;
    let before = log.lines().len();
    // SAFETY: as above; `size` is a live local.
    let status = unsafe {
        (c.raw().serialized_fmu_state_size)(c.component(), plant_state.as_raw(), &mut size)
    };
    expect_refused(
        &log,
        before,
        "fmi2SerializedFMUstateSize",
        status,
        "plant state pointer into the controller",
    );
    let p = &lp.plant;
    let before = log.lines().len();
    // SAFETY: as above, the other way round.
    let status = unsafe { (p.raw().set_fmu_state)(p.component(), controller_state.as_raw()) };
    expect_refused(
        &log,
        before,
        "fmi2SetFMUstate",
        status,
        "controller state pointer into the plant",
    );
    let mut foreign = controller_state.as_raw();
    let before = log.lines().len();
    // SAFETY: as above; the callee must not free a state it does not own.
    let status = unsafe { (p.raw().free_fmu_state)(p.component(), &mut foreign) };
    expect_refused(
        &log,
        before,
        "fmi2FreeFMUstate",
        status,
        "controller state freed by the plant",
    );

    // Both go on as before.
    lp.plant.free_fmu_state(plant_state).unwrap();
    lp.controller.free_fmu_state(controller_state).unwrap();
    lp.run(10, 10);
}

// ----- several instances --------------------------------------------------------------------

/// A plant with its own parameters, driven open loop by [`input_signal`].
fn plant_alone(
    fmu: &Fmu,
    instance: &mut Instance,
    mass: f64,
    q0: f64,
    steps: u64,
    barrier: Option<&Barrier>,
) -> Vec<u64> {
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance
        .set_real(&[vr(fmu, "m[1]"), vr(fmu, "q0[1]")], &[mass, q0])
        .unwrap();
    instance.exit_initialization_mode().unwrap();
    let u = vr3(fmu, "u");
    let y = [vr3(fmu, "q"), vr3(fmu, "qdot")].concat();
    let mut out = Vec::new();
    for k in 0..steps {
        let t = k as f64 * H;
        instance.set_real(&u, &input_signal(t, 3)).unwrap();
        if let Some(barrier) = barrier {
            barrier.wait();
        }
        instance.do_step(t, H, true).unwrap();
        out.extend(bits(&get(instance, &y)));
    }
    out
}

#[test]
fn two_plants_with_different_parameters_on_two_threads_match_each_alone() {
    let fmu = plant_fmu();
    let log = LogCollector::new();
    let configs = [(0.1, 0.5), (0.3, -0.3)];
    let steps = 2000;
    let alone: Vec<Vec<u64>> = configs
        .iter()
        .map(|&(m, q0)| {
            let mut p = instantiate(&fmu, "alone", &log);
            plant_alone(&fmu, &mut p, m, q0, steps, None)
        })
        .collect();
    assert_ne!(
        alone[0], alone[1],
        "the two parameter sets give the same run"
    );

    // Interleaved on one thread: step one, then the other.
    let mut a = instantiate(&fmu, "a", &log);
    let mut b = instantiate(&fmu, "b", &log);
    for (i, (m, q0)) in configs.iter().enumerate() {
        let instance = if i == 0 { &mut a } else { &mut b };
        instance.setup_experiment(None, 0.0, None).unwrap();
        instance.enter_initialization_mode().unwrap();
        instance
            .set_real(&[vr(&fmu, "m[1]"), vr(&fmu, "q0[1]")], &[*m, *q0])
            .unwrap();
        instance.exit_initialization_mode().unwrap();
    }
    let u = vr3(&fmu, "u");
    let y = [vr3(&fmu, "q"), vr3(&fmu, "qdot")].concat();
    let mut interleaved = [Vec::new(), Vec::new()];
    for k in 0..steps {
        let t = k as f64 * H;
        for (i, instance) in [&mut a, &mut b].into_iter().enumerate() {
            instance.set_real(&u, &input_signal(t, 3)).unwrap();
            instance.do_step(t, H, true).unwrap();
            interleaved[i].extend(bits(&get(instance, &y)));
        }
    }
    assert!(
        interleaved[0] == alone[0] && interleaved[1] == alone[1],
        "interleaved on one thread"
    );

    // At the same time on two threads, in lock step.
    let barrier = Barrier::new(2);
    let threaded: Vec<Vec<u64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = configs
            .iter()
            .enumerate()
            .map(|(i, &(m, q0))| {
                let mut instance = instantiate(&fmu, &format!("thread{i}"), &log);
                let (fmu, barrier) = (&fmu, &barrier);
                scope.spawn(move || plant_alone(fmu, &mut instance, m, q0, steps, Some(barrier)))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(
        threaded[0] == alone[0],
        "thread 0 differs from its run alone"
    );
    assert!(
        threaded[1] == alone[1],
        "thread 1 differs from its run alone"
    );
}

/// A closed loop whose controller has its own law and gains.
fn configured_loop(
    plant_fmu: &Fmu,
    controller_fmu: &Fmu,
    name: &str,
    log: &LogCollector,
    config: (i32, f64, f64),
) -> ClosedLoop {
    let (law, k_rho, alpha) = config;
    let mut plant = instantiate(plant_fmu, &format!("{name}.plant"), log);
    let mut controller = instantiate(controller_fmu, &format!("{name}.controller"), log);
    initialise(&mut plant);
    controller.setup_experiment(None, 0.0, None).unwrap();
    controller.enter_initialization_mode().unwrap();
    controller
        .set_integer(&[vr(controller_fmu, "law")], &[law])
        .unwrap();
    controller
        .set_real(&vr3(controller_fmu, "K_rho"), &[k_rho; 3])
        .unwrap();
    controller
        .set_real(&[vr(controller_fmu, "alpha")], &[alpha])
        .unwrap();
    controller.exit_initialization_mode().unwrap();
    ClosedLoop::from_instances(plant_fmu, controller_fmu, plant, controller)
}

#[test]
fn several_controllers_in_closed_loops_on_threads_match_each_alone() {
    let plant_fmu = plant_fmu();
    let controller_fmu = controller_fmu();
    let log = LogCollector::new();
    // RISE at the Fig. 4 gains, PID (K_rho = 0), sliding mode.
    let configs = [(1, 120.0, 10.0), (1, 0.0, 8.0), (2, 50.0, 10.0)];
    let steps = 1500;
    let alone: Vec<Vec<Sample>> = configs
        .iter()
        .map(|&config| {
            configured_loop(&plant_fmu, &controller_fmu, "alone", &log, config).run(0, steps)
        })
        .collect();
    assert!(
        alone[0] != alone[1] && alone[1] != alone[2],
        "the configurations give the same run"
    );

    let barrier = Barrier::new(configs.len());
    let threaded: Vec<Vec<Sample>> = std::thread::scope(|scope| {
        let handles: Vec<_> = configs
            .iter()
            .enumerate()
            .map(|(i, &config)| {
                let mut lp =
                    configured_loop(&plant_fmu, &controller_fmu, &format!("t{i}"), &log, config);
                let barrier = &barrier;
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for k in 0..steps {
                        barrier.wait();
                        out.push(lp.step(k));
                    }
                    out.push(lp.exchange());
                    out
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, (t, a)) in threaded.iter().zip(&alone).enumerate() {
        assert!(
            t == a,
            "closed loop {i} on its thread differs from its run alone"
        );
    }
}

// ----- fmi2Reset ------------------------------------------------------------------------------

#[test]
fn reset_then_a_second_run_repeats_the_first_even_after_changed_parameters() {
    let plant_fmu = plant_fmu();
    let controller_fmu = controller_fmu();
    let log = LogCollector::new();
    let mut lp = ClosedLoop::new(&plant_fmu, &controller_fmu, "loop", &log);
    let steps = 500;
    let first = lp.run(0, steps);
    lp.plant.terminate().unwrap();
    lp.controller.terminate().unwrap();

    // Reset from Terminated.
    let reinitialise = |lp: &mut ClosedLoop| {
        lp.plant.reset().unwrap();
        lp.controller.reset().unwrap();
        initialise(&mut lp.plant);
        initialise(&mut lp.controller);
    };
    reinitialise(&mut lp);
    assert!(
        lp.run(0, steps) == first,
        "second run after fmi2Reset differs"
    );

    // Reset from StepComplete, then a run with other parameters.
    for i in [&mut lp.plant, &mut lp.controller] {
        i.reset().unwrap();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
    }
    lp.plant
        .set_real(
            &[
                vr(&plant_fmu, "m[1]"),
                vr(&plant_fmu, "q0[1]"),
                vr(&plant_fmu, "dist_amp[2]"),
            ],
            &[0.15, 0.1, 1.0],
        )
        .unwrap();
    lp.controller
        .set_integer(&[vr(&controller_fmu, "law")], &[2])
        .unwrap();
    lp.controller
        .set_real(&vr3(&controller_fmu, "K_rho"), &[50.0; 3])
        .unwrap();
    lp.plant.exit_initialization_mode().unwrap();
    lp.controller.exit_initialization_mode().unwrap();
    let changed = lp.run(0, steps);
    assert!(
        changed != first,
        "the changed parameters made no difference"
    );

    // Reset restores the start values: read them back in Initialization Mode.
    for i in [&mut lp.plant, &mut lp.controller] {
        i.reset().unwrap();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
    }
    for name in ["m[1]", "q0[1]", "dist_amp[2]"] {
        let vr = vr(&plant_fmu, name);
        assert_eq!(
            get(&lp.plant, &[vr])[0].to_bits(),
            start_value(&plant_fmu, name).to_bits(),
            "plant {name} after fmi2Reset"
        );
    }
    for name in ["K_rho[1]", "K_rho[2]", "K_rho[3]"] {
        let vr = vr(&controller_fmu, name);
        assert_eq!(
            get(&lp.controller, &[vr])[0].to_bits(),
            start_value(&controller_fmu, name).to_bits(),
            "controller {name} after fmi2Reset"
        );
    }
    let mut law = [0];
    lp.controller
        .get_integer(&[vr(&controller_fmu, "law")], &mut law)
        .unwrap();
    assert_eq!(law, [1], "controller law after fmi2Reset");
    lp.plant.exit_initialization_mode().unwrap();
    lp.controller.exit_initialization_mode().unwrap();
    assert!(
        lp.run(0, steps) == first,
        "run after fmi2Reset from changed parameters differs from the first run"
    );

    // Reset from Initialization Mode with changed parameters, too.
    for i in [&mut lp.plant, &mut lp.controller] {
        i.reset().unwrap();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
    }
    lp.plant
        .set_real(&[vr(&plant_fmu, "m[2]")], &[0.9])
        .unwrap();
    lp.controller
        .set_real(&[vr(&controller_fmu, "alpha")], &[3.0])
        .unwrap();
    reinitialise(&mut lp);
    assert!(
        lp.run(0, steps) == first,
        "run after fmi2Reset from Initialization Mode differs"
    );
}

// ----- direct feedthrough ---------------------------------------------------------------------

#[test]
fn controller_output_follows_its_inputs_without_a_step() {
    let fmu = controller_fmu();
    let log = LogCollector::new();
    let mut controller = instantiate(&fmu, "controller", &log);
    controller.setup_experiment(None, 0.0, None).unwrap();
    controller.enter_initialization_mode().unwrap();
    // reference = zero: q_d = 0, so e = q.
    controller
        .set_integer(&[vr(&fmu, "reference")], &[1])
        .unwrap();
    controller.exit_initialization_mode().unwrap();
    let (q, qdot, u, z) = (
        vr3(&fmu, "q"),
        vr3(&fmu, "qdot"),
        vr3(&fmu, "u"),
        vr3(&fmu, "z"),
    );
    let par = |name: &str| get(&controller, &vr3(&fmu, name));
    let alpha = get(&controller, &[vr(&fmu, "alpha")])[0];
    let (k1, k2, k3, k_i, k_rho) = (par("K1"), par("K2"), par("K3"), par("K_I"), par("K_rho"));

    // At t_0, z_0 = 0: u = -K1 s - K2 e.
    let q_a = [0.1, -0.2, 0.3];
    let qdot_a = [0.5, 0.25, -1.0];
    controller.set_real(&q, &q_a).unwrap();
    controller.set_real(&qdot, &qdot_a).unwrap();
    let u_a = get(&controller, &u);
    for i in 0..3 {
        let s = qdot_a[i] + alpha * q_a[i];
        let expected = -k1[i] * s - k2[i] * q_a[i];
        assert!(
            (u_a[i] - expected).abs() <= 1e-12 * expected.abs().max(1.0),
            "u[{}] = {} at t0, expected {expected}",
            i + 1,
            u_a[i]
        );
    }
    // New inputs, still no step: a new u at once.
    let q_b = [-0.3, 0.05, 0.0];
    controller.set_real(&q, &q_b).unwrap();
    let u_b = get(&controller, &u);
    assert_ne!(u_b, u_a, "u did not follow q without a step");
    for i in 0..3 {
        let s = qdot_a[i] + alpha * q_b[i];
        let expected = -k1[i] * s - k2[i] * q_b[i];
        assert!(
            (u_b[i] - expected).abs() <= 1e-12 * expected.abs().max(1.0),
            "u[{}] = {} after new q, expected {expected}",
            i + 1,
            u_b[i]
        );
    }

    // After a step, new inputs move u and z at once (backward Euler on the current sample).
    controller.do_step(0.0, H, true).unwrap();
    let q_c = [0.2, 0.2, -0.1];
    let qdot_c = [0.0, -0.3, 0.4];
    controller.set_real(&q, &q_c).unwrap();
    controller.set_real(&qdot, &qdot_c).unwrap();
    let (u_c, z_c) = (get(&controller, &u), get(&controller, &z));
    for i in 0..3 {
        let s = qdot_c[i] + alpha * q_c[i];
        let z1 = H * (k_i[i] * s + k3[i] * q_c[i] + k_rho[i] * s.signum());
        let expected = -k1[i] * s - k2[i] * q_c[i] - z1;
        assert!(
            (z_c[i] - z1).abs() <= 1e-12 * z1.abs().max(1.0),
            "z[{}] = {}, expected {z1}",
            i + 1,
            z_c[i]
        );
        assert!(
            (u_c[i] - expected).abs() <= 1e-12 * expected.abs().max(1.0),
            "u[{}] = {} after a step, expected {expected}",
            i + 1,
            u_c[i]
        );
    }
}

#[test]
fn plant_d_follows_d_ext_without_a_step_but_q_waits_for_the_step() {
    let fmu = plant_fmu();
    let log = LogCollector::new();
    let mut plant = instantiate(&fmu, "plant", &log);
    let mut twin = instantiate(&fmu, "twin", &log);
    initialise(&mut plant);
    initialise(&mut twin);
    let (u, d_ext, d) = (vr3(&fmu, "u"), vr3(&fmu, "d_ext"), vr3(&fmu, "d"));
    let y = [vr3(&fmu, "q"), vr3(&fmu, "qdot")].concat();
    let par = |name: &str| get(&plant, &vr3(&fmu, name));
    let (amp, omega, phase) = (par("dist_amp"), par("dist_omega"), par("dist_phase"));

    // Advance a little so the sinusoid is not at its phase.
    for k in 0..7 {
        for p in [&mut plant, &mut twin] {
            p.do_step(k as f64 * H, H, true).unwrap();
        }
    }
    let t = 7.0 * H;
    let extra = [1.5, -2.0, 0.25];
    plant.set_real(&d_ext, &extra).unwrap();
    let d_now = get(&plant, &d);
    for i in 0..3 {
        let expected = amp[i] * (omega[i] * t + phase[i]).sin() + extra[i];
        assert!(
            (d_now[i] - expected).abs() <= 1e-9,
            "d[{}] = {}, expected {expected}",
            i + 1,
            d_now[i]
        );
    }
    assert_ne!(
        bits(&d_now),
        bits(&get(&twin, &d)),
        "d did not follow d_ext"
    );

    // u moves nothing until the step ...
    let y_before = get(&plant, &y);
    plant.set_real(&d_ext, &[0.0; 3]).unwrap();
    plant.set_real(&u, &[5.0, -5.0, 5.0]).unwrap();
    assert_eq!(
        bits(&get(&plant, &y)),
        bits(&y_before),
        "q or qdot changed with u before a step"
    );
    assert_eq!(bits(&get(&plant, &y)), bits(&get(&twin, &y)));
    // ... and then it does.
    plant.do_step(t, H, true).unwrap();
    twin.do_step(t, H, true).unwrap();
    let (moved, still) = (get(&plant, &y), get(&twin, &y));
    for i in 0..6 {
        assert_ne!(
            moved[i].to_bits(),
            still[i].to_bits(),
            "output {i} ignored u over the step"
        );
    }
}

// ----- bad parameters -----------------------------------------------------------------------

#[test]
fn bad_parameters_are_refused_at_exit_initialization_mode() {
    let plant_fmu = plant_fmu();
    let controller_fmu = controller_fmu();
    let cases: [(&Fmu, &str, f64); 10] = [
        (&plant_fmu, "m[2]", -1.0),
        (&plant_fmu, "l[1]", 0.0),
        (&plant_fmu, "l0[3]", f64::NAN),
        (&plant_fmu, "D[2]", f64::INFINITY),
        (&plant_fmu, "g", f64::NAN),
        (&plant_fmu, "q0[3]", f64::NEG_INFINITY),
        (&controller_fmu, "K_rho[1]", f64::NAN),
        (&controller_fmu, "K1[2]", -1.0),
        (&controller_fmu, "alpha", 0.0),
        (&controller_fmu, "ref_omega[3]", f64::INFINITY),
    ];
    for (fmu, name, bad) in cases {
        let context = format!("{} {name} = {bad}", fmu.model_identifier());
        let log = LogCollector::new();
        let mut instance = instantiate(fmu, "x", &log);
        instance.setup_experiment(None, 0.0, None).unwrap();
        instance.enter_initialization_mode().unwrap();
        let vr = vr(fmu, name);
        instance.set_real(&[vr], &[bad]).unwrap();
        let message = expect_error(
            instance.exit_initialization_mode(),
            "fmi2ExitInitializationMode",
            &[name],
            &context,
        );
        eprintln!("{context}: {message}");
        // Not initialised: no step is possible.
        expect_error(instance.do_step(0.0, H, true), "fmi2DoStep", &[], &context);
        // Corrected, the initialisation goes through and the instance runs.
        instance.set_real(&[vr], &[start_value(fmu, name)]).unwrap();
        instance
            .exit_initialization_mode()
            .unwrap_or_else(|e| panic!("{context}: after correcting: {e}"));
        instance.do_step(0.0, H, true).unwrap();
    }
}
