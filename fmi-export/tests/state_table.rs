//! The standard's state table through the C ABI, in process: every component-taking
//! function of FMI 2.0 Co-Simulation × every state an instance can reach, one cell each on
//! a fresh toy instance (`support`), called through the `extern "C"` entry points that
//! `export_fmi2!` generates.
//!
//! - A call the table allows works: its status (fmi2OK; fmi2Discard with a logged reason for a
//!   status kind this FMU has no answer to; fmi2Error with a reason for the capabilities the
//!   layer declares false) and the state it leads to, as the standard says.
//! - A call the table forbids returns fmi2Error with one logged reason naming the function and
//!   the state, and changes nothing: the instance's FMU state and outputs are as before, and a
//!   run continued from there is bit for bit the run of an instance that never saw the call.
//! - In Fatal (after a panic in the model) every call returns fmi2Error and logs nothing.
//!
//! Every cell is also run with a wrong expectation, which must fail: no row passes vacuously.

mod support;

use fmi_export::ffi::{FMI2_DISCARD, FMI2_ERROR, FMI2_FALSE, FMI2_OK, Fmi2Status};
use support::{Args, CALLS, Call, Fmu, H, STATES, State, invoke, one_line, signal, status_is, vr};

/// The table of FMI 2.0.4 section 4.2.4 ("State Machine of Calling Sequence from Master to
/// Slave"), written out here independently of the export layer's masks: whether `call` may be
/// made in `state`.
fn allowed(call: Call, state: State) -> bool {
    use Call::*;
    use State as S;
    if state == S::Fatal {
        // Nothing but fmi2FreeInstance.
        return false;
    }
    match call {
        SetDebugLogging
        | Reset
        | GetFmuState
        | SetFmuState
        | FreeFmuState
        | SerializedFmuStateSize
        | SerializeFmuState
        | DeSerializeFmuState => true,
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

/// What one cell expects.
#[derive(Clone, Debug)]
enum Expect {
    /// Allowed: returns `status` (with one logged line containing `words`, or silently where
    /// there are none) and leaves the instance in `next`.
    Works {
        status: Fmi2Status,
        words: &'static [&'static str],
        next: State,
    },
    /// Forbidden: fmi2Error, one reason naming the function and the state, nothing changed.
    Refused,
    /// Fatal: fmi2Error, silence.
    Dead,
}

/// The cell of the table for `call` in `state`.
fn expected(call: Call, state: State) -> Expect {
    use Call::*;
    if state == State::Fatal {
        return Expect::Dead;
    }
    if !allowed(call, state) {
        return Expect::Refused;
    }
    let works = |status, words| Expect::Works {
        status,
        words,
        next: state,
    };
    match call {
        Reset => Expect::Works {
            status: FMI2_OK,
            words: &[],
            next: State::Instantiated,
        },
        EnterInitializationMode => Expect::Works {
            status: FMI2_OK,
            words: &[],
            next: State::InitializationMode,
        },
        ExitInitializationMode | DoStep => Expect::Works {
            status: FMI2_OK,
            words: &[],
            next: State::StepComplete,
        },
        Terminate => Expect::Works {
            status: FMI2_OK,
            words: &[],
            next: State::Terminated,
        },
        // modelDescription.xml declares these capabilities false.
        GetDirectionalDerivative | SetRealInputDerivatives | GetRealOutputDerivatives => {
            works(FMI2_ERROR, &["not supported"])
        }
        // fmi2DoStepStatus only answers after a step, and no Integer or String status kind
        // has an answer here (fmi2Discard is logged only with debug logging on).
        GetStatus if state == State::Terminated => works(FMI2_DISCARD, &[]),
        GetIntegerStatus | GetStringStatus => works(FMI2_DISCARD, &[]),
        _ => works(FMI2_OK, &[]),
    }
}

/// Runs one cell on a fresh instance in `state`; the first thing that differs from `expect`.
fn check(call: Call, state: State, expect: &Expect) -> Result<(), String> {
    let fmu = Fmu::new_in(state);
    let before = fmu.fingerprint();
    let mut args = Args::for_instance(&fmu);
    let mark = fmu.mark();
    let status = invoke(fmu.c, call, &mut args);
    let lines = fmu.since(mark);
    let after = fmu.fingerprint();
    let name = call.name();
    let result = match expect {
        Expect::Dead => status_is(status, FMI2_ERROR).and_then(|()| match &lines[..] {
            [] => Ok(()),
            _ => Err(format!("logged {lines:?} after fmi2Fatal")),
        }),
        Expect::Refused => status_is(status, FMI2_ERROR)
            .and_then(|()| {
                let words = format!("illegal call sequence: not allowed in state {state:?}");
                one_line(&lines, FMI2_ERROR, name, &[&words])
            })
            .and_then(|()| unchanged(&fmu, state, &before, &after)),
        Expect::Works {
            status: want,
            words,
            next,
        } => status_is(status, *want)
            .and_then(|()| match (words.is_empty(), &lines[..]) {
                (true, []) => Ok(()),
                (true, _) => Err(format!("logged {lines:?}")),
                (false, _) => one_line(&lines, *want, name, words),
            })
            .and_then(|()| {
                let now = after.as_ref().map(|a| a.state_code());
                if now == Some(next.code()) {
                    Ok(())
                } else {
                    Err(format!(
                        "left the instance in state code {now:?}, not {next:?}"
                    ))
                }
            })
            .and_then(|()| answered(call, &args, before.as_ref())),
    };
    if state != State::Fatal {
        args.free(&fmu);
    }
    result.map_err(|e| format!("{name} in {state:?}: {e}"))
}

/// A refused call changed nothing: the same FMU state and outputs, and (where the instance
/// can go on) the same run afterwards as an instance that never saw the call.
fn unchanged(
    fmu: &Fmu,
    state: State,
    before: &Option<support::Fingerprint>,
    after: &Option<support::Fingerprint>,
) -> Result<(), String> {
    if before != after {
        return Err("the refused call changed the FMU state or the outputs".into());
    }
    let continues = matches!(
        state,
        State::Instantiated | State::InitializationMode | State::StepComplete
    );
    if continues && fmu.finish() != Fmu::new_in(state).finish() {
        return Err("after the refused call the run differs from a clean one".into());
    }
    Ok(())
}

/// What the allowed calls that answer with a value wrote.
fn answered(call: Call, args: &Args, before: Option<&support::Fingerprint>) -> Result<(), String> {
    let ok = match call {
        Call::GetReal => Some(args.real.to_bits()) == before.and_then(|b| b.outputs),
        Call::GetRealStatus => args.real == args.time,
        Call::GetBooleanStatus => args.boolean == FMI2_FALSE,
        Call::GetStatus if before.is_some_and(|b| b.state_code() == State::StepComplete.code()) => {
            args.status == FMI2_OK
        }
        _ => true,
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "answered real = {}, boolean = {}, status = {}",
            args.real, args.boolean, args.status
        ))
    }
}

/// A wrong expectation for the cell: the opposite of the right one.
fn wrong(expect: &Expect, state: State) -> Expect {
    match expect {
        Expect::Works { .. } => Expect::Refused,
        Expect::Refused | Expect::Dead => Expect::Works {
            status: FMI2_OK,
            words: &[],
            next: state,
        },
    }
}

#[test]
fn the_table_counts_the_forbidden_calls_of_the_standard() {
    let forbidden: Vec<usize> = STATES
        .iter()
        .map(|&s| CALLS.iter().filter(|&&c| !allowed(c, s)).count())
        .collect();
    // Instantiated, InitializationMode, StepComplete, Terminated, Error, Fatal.
    assert_eq!(forbidden, [15, 11, 4, 11, 16, 30]);
}

#[test]
fn every_call_in_every_reachable_state_as_the_standard_says() {
    let mut failures = Vec::new();
    for state in STATES {
        for call in CALLS {
            if let Err(e) = check(call, state, &expected(call, state)) {
                failures.push(e);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_cell_fails_with_a_wrong_expectation() {
    let vacuous: Vec<String> = STATES
        .iter()
        .flat_map(|&state| CALLS.iter().map(move |&call| (call, state)))
        .filter(|&(call, state)| check(call, state, &wrong(&expected(call, state), state)).is_ok())
        .map(|(call, state)| format!("{} in {state:?}", call.name()))
        .collect();
    assert!(vacuous.is_empty(), "cells that cannot fail: {vacuous:?}");
}

/// Makes every call the table forbids in the instance's `state`; each must be refused with a
/// reason. The refusals accumulate on one instance over a whole run.
fn refuse_all_forbidden(fmu: &Fmu, state: State) -> usize {
    let forbidden: Vec<Call> = CALLS.into_iter().filter(|&c| !allowed(c, state)).collect();
    for &call in &forbidden {
        let mut args = Args::for_instance(fmu);
        let mark = fmu.mark();
        let status = invoke(fmu.c, call, &mut args);
        let refused = status_is(status, FMI2_ERROR)
            .and_then(|()| one_line(&fmu.since(mark), FMI2_ERROR, call.name(), &[]));
        args.free(fmu);
        if let Err(e) = refused {
            panic!("{} in {state:?}: {e}", call.name());
        }
    }
    forbidden.len()
}

/// A whole legal run (set-up, initialisation, 200 steps with the input driven, termination),
/// optionally probing every forbidden call in each state on the way: y before every step and
/// after termination, as bits.
fn scripted_run(fmu: &Fmu, probe: bool) -> Vec<u64> {
    let probe = |state| probe.then(|| refuse_all_forbidden(fmu, state));
    let mut probed = vec![probe(State::Instantiated)];
    support::ok("setup", fmu.setup_experiment());
    let mut args = Args::for_instance(fmu);
    support::ok(
        "enter",
        invoke(fmu.c, Call::EnterInitializationMode, &mut args),
    );
    probed.push(probe(State::InitializationMode));
    support::ok(
        "exit",
        invoke(fmu.c, Call::ExitInitializationMode, &mut args),
    );
    args.free(fmu);
    let mut record = Vec::new();
    for k in 0..200 {
        let t = k as f64 * H;
        support::ok("set u", fmu.set_real(&[vr("u")], &[signal(t)]));
        record.push(fmu.output().expect("y").to_bits());
        if k % 100 == 0 {
            probed.push(probe(State::StepComplete));
        }
        support::ok("step", fmu.do_step(t, H));
    }
    let mut args = Args::for_instance(fmu);
    support::ok("terminate", invoke(fmu.c, Call::Terminate, &mut args));
    args.free(fmu);
    probed.push(probe(State::Terminated));
    record.push(fmu.output().expect("y after fmi2Terminate").to_bits());
    if probed[0].is_some() {
        let counts: Vec<usize> = probed.into_iter().flatten().collect();
        assert_eq!(counts, [15, 11, 4, 4, 11], "forbidden calls per state");
    }
    record
}

#[test]
fn a_run_probed_with_every_forbidden_call_equals_a_clean_run_also_after_reset() {
    let clean = scripted_run(&Fmu::new(), false);
    let fmu = Fmu::new();
    assert!(
        scripted_run(&fmu, true) == clean,
        "refused calls changed the run"
    );
    let mut args = Args::for_instance(&fmu);
    support::ok("reset", invoke(fmu.c, Call::Reset, &mut args));
    args.free(&fmu);
    assert!(
        scripted_run(&fmu, true) == clean,
        "the probed run after fmi2Reset differs"
    );
}

#[test]
fn reset_from_every_live_state_gives_a_fresh_run() {
    let fresh = Fmu::new().finish();
    for state in STATES.into_iter().filter(|&s| s != State::Fatal) {
        let fmu = Fmu::new_in(state);
        let mut args = Args::for_instance(&fmu);
        support::ok("reset", invoke(fmu.c, Call::Reset, &mut args));
        args.free(&fmu);
        assert!(fmu.finish() == fresh, "run after fmi2Reset from {state:?}");
    }
}
