//! The layer's contract checked for any model, in process: each model crate's tests call
//! [`check`] (`fmi_export::conformance::check::<MyModel>().unwrap()`), so a new model is
//! held to the same state table, argument checks, declared parameter checks and FMU-state
//! round trips as every other, without writing them again.
//!
//! What is checked, each with the reason when it fails:
//! - the generated modelDescription.xml validates and its GUID is its content hash;
//! - the standard's state table: calls out of sequence return fmi2Error and change nothing;
//!   a fixed parameter cannot be set after initialisation; terminate and reset;
//! - a value reference outside the table is refused by name;
//! - every declared [`Check`](crate::Check): a NaN in that variable is refused at
//!   fmi2ExitInitializationMode with a message that names it;
//! - stepping with the default experiment's step: fmi2GetFMUstate / fmi2SetFMUstate and the
//!   serialised form both continue bit for bit, and a truncated blob is refused;
//! - a restored state is validated like parameters at initialisation: a NaN in any checked
//!   variable, or a tolerance of 0, is refused by name by fmi2SetFMUstate and
//!   fmi2DeSerializeFMUstate, and the instance is unchanged and steps on.

use crate::decl::Check;
use crate::instance::{Instance, LogSink, MachineState, Status};
use crate::model::Model;
use crate::snapshot::Snapshot;
use crate::table::{Causality, VarType, Variability};
use std::sync::{Arc, Mutex};

/// A log sink that keeps every message as `"category: message"`, for tests.
#[derive(Clone, Default)]
pub struct MemoryLog(pub Arc<Mutex<Vec<String>>>);

type Log = MemoryLog;

impl LogSink for MemoryLog {
    fn log(&self, _: &str, _: Status, category: &str, message: &str) {
        if let Ok(mut l) = self.0.lock() {
            l.push(format!("{category}: {message}"));
        }
    }
}

impl MemoryLog {
    /// The last message, or "".
    pub fn last(&self) -> String {
        self.0
            .lock()
            .map(|l| l.last().cloned().unwrap_or_default())
            .unwrap_or_default()
    }
}

fn expect(what: &str, got: Status, want: Status) -> Result<(), String> {
    if got == want {
        Ok(())
    } else {
        Err(format!("{what}: expected {want:?}, got {got:?}"))
    }
}

fn instance<M: Model>() -> (Instance<M>, Log) {
    let log = Log::default();
    (
        Instance::new("conformance", Box::new(log.clone()), false),
        log,
    )
}

/// All Real outputs, bit for bit.
fn outputs<M: Model>(i: &mut Instance<M>) -> Result<Vec<u64>, String> {
    let vrs: Vec<u32> = M::info()
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output && v.ty == VarType::Real)
        .map(|(vr, _)| vr as u32)
        .collect();
    let mut out = vec![0.0; vrs.len()];
    expect(
        "fmi2GetReal of the outputs",
        i.get_real(&vrs, &mut out),
        Status::Ok,
    )?;
    Ok(out.iter().map(|x| x.to_bits()).collect())
}

fn steps<M: Model>(i: &mut Instance<M>, t0: f64, h: f64, n: usize) -> Result<Vec<u64>, String> {
    let mut trace = Vec::new();
    for k in 0..n {
        let t = t0 + k as f64 * h;
        expect(
            &format!("fmi2DoStep at t = {t}"),
            i.do_step(t, h),
            Status::Ok,
        )?;
        trace.extend(outputs(i)?);
    }
    Ok(trace)
}

/// Run every check on model `M`; the first failure is returned with its reason.
pub fn check<M: Model>() -> Result<(), String> {
    let info = M::info();
    let md = info.model_description();
    let problems = md.validate();
    if !problems.is_empty() {
        return Err(format!("modelDescription.xml: {problems:?}"));
    }
    if md.content_guid() != info.guid() {
        return Err("the GUID is not the description's content hash".into());
    }

    // The state table.
    let (mut i, log) = instance::<M>();
    expect(
        "fmi2DoStep before initialisation",
        i.do_step(0.0, 0.1),
        Status::Error,
    )?;
    expect(
        "fmi2ExitInitializationMode first",
        i.exit_initialization_mode(),
        Status::Error,
    )?;
    expect(
        "fmi2Terminate when instantiated",
        i.terminate(),
        Status::Error,
    )?;
    if i.state() != MachineState::Instantiated {
        return Err("a refused call changed the state".into());
    }
    expect(
        "fmi2SetupExperiment",
        i.setup_experiment(None, 0.0, None),
        Status::Ok,
    )?;
    expect(
        "fmi2EnterInitializationMode",
        i.enter_initialization_mode(),
        Status::Ok,
    )?;
    expect(
        "fmi2SetupExperiment in initialisation",
        i.setup_experiment(None, 0.0, None),
        Status::Error,
    )?;
    expect(
        "fmi2EnterInitializationMode twice",
        i.enter_initialization_mode(),
        Status::Error,
    )?;
    expect(
        "fmi2DoStep in initialisation",
        i.do_step(0.0, 0.1),
        Status::Error,
    )?;
    outputs(&mut i)?;
    expect(
        "fmi2ExitInitializationMode",
        i.exit_initialization_mode(),
        Status::Ok,
    )?;
    expect(
        "fmi2EnterInitializationMode after",
        i.enter_initialization_mode(),
        Status::Error,
    )?;
    if let Some(vr) = info.variables.iter().position(|v| {
        v.causality == Causality::Parameter
            && v.variability == Variability::Fixed
            && v.ty == VarType::Real
    }) {
        let name = &info.variables[vr].name;
        expect(
            &format!("fmi2SetReal of fixed {name} after initialisation"),
            i.set_real(&[vr as u32], &[1.0]),
            Status::Error,
        )?;
        if !log.last().contains(name.as_str()) {
            return Err(format!(
                "refusal of {name} does not name it: {}",
                log.last()
            ));
        }
    }
    let outside = info.variables.len() as u32;
    expect(
        "fmi2GetReal outside the table",
        i.get_real(&[outside], &mut [0.0]),
        Status::Error,
    )?;
    if !log.last().contains(&outside.to_string()) {
        return Err(format!(
            "refusal of vr {outside} does not name it: {}",
            log.last()
        ));
    }
    expect("fmi2Terminate", i.terminate(), Status::Ok)?;
    expect(
        "fmi2DoStep after terminate",
        i.do_step(0.0, 0.1),
        Status::Error,
    )?;
    expect("fmi2Reset", i.reset(), Status::Ok)?;
    if i.state() != MachineState::Instantiated {
        return Err("fmi2Reset did not return to Instantiated".into());
    }

    // Every declared check refuses a NaN by name.
    for (vr, v) in info.variables.iter().enumerate() {
        if v.check == Check::None || v.ty != VarType::Real {
            continue;
        }
        let (mut i, log) = instance::<M>();
        expect(
            &format!("fmi2SetReal {} = NaN before initialisation", v.name),
            i.set_real(&[vr as u32], &[f64::NAN]),
            Status::Ok,
        )?;
        expect(
            "fmi2EnterInitializationMode",
            i.enter_initialization_mode(),
            Status::Ok,
        )?;
        expect(
            &format!("fmi2ExitInitializationMode with {} = NaN", v.name),
            i.exit_initialization_mode(),
            Status::Error,
        )?;
        if !log.last().contains(v.name.as_str()) {
            return Err(format!(
                "refusal of {} = NaN does not name it: {}",
                v.name,
                log.last()
            ));
        }
    }

    // Stepping and FMU states.
    let h = info.default_experiment.map_or(1e-3, |(_, _, _, step)| step);
    let (mut i, log) = instance::<M>();
    i.setup_experiment(None, 0.0, None);
    i.enter_initialization_mode();
    expect(
        "fmi2ExitInitializationMode",
        i.exit_initialization_mode(),
        Status::Ok,
    )?;
    steps(&mut i, 0.0, h, 10)?;
    let snap = i.snapshot();
    let bytes = snap.serialize();
    let a = steps(&mut i, 10.0 * h, h, 10)?;
    i.restore(&snap);
    if steps(&mut i, 10.0 * h, h, 10)? != a {
        return Err("fmi2SetFMUstate does not continue bit for bit".into());
    }
    let back = Snapshot::<M>::deserialize(&bytes)?;
    i.restore(&back);
    if steps(&mut i, 10.0 * h, h, 10)? != a {
        return Err("a deserialised FMU state does not continue bit for bit".into());
    }
    if Snapshot::<M>::deserialize(&bytes[..bytes.len() - 8]).is_ok() {
        return Err("a truncated serialised FMU state was accepted".into());
    }
    restored_states_are_validated(&mut i, &log, &snap)
}

/// fmi2SetFMUstate and fmi2DeSerializeFMUstate refuse a state that fmi2ExitInitializationMode
/// would refuse: for every declared check, a NaN in that variable of a state saved after
/// initialisation is refused by name, in memory and serialised, and the instance is unchanged
/// and steps on; likewise a tolerance of 0 in the state's experiment.
fn restored_states_are_validated<M: Model>(
    i: &mut Instance<M>,
    log: &Log,
    snap: &Snapshot<M>,
) -> Result<(), String> {
    let info = M::info();
    if snap.state != MachineState::StepComplete {
        return Err(format!("a state saved after steps is in {:?}", snap.state));
    }
    let before = i.snapshot().serialize();
    let unchanged = |i: &Instance<M>, what: &str| -> Result<(), String> {
        if i.snapshot().serialize() == before {
            Ok(())
        } else {
            Err(format!("a refused {what} changed the instance"))
        }
    };
    let mut bad = Vec::new();
    for (vr, v) in info.variables.iter().enumerate() {
        if v.check != Check::None && v.ty == VarType::Real {
            let mut s = snap.clone();
            s.values.set(vr, f64::NAN);
            bad.push((v.name.clone(), s));
        }
    }
    let mut s = snap.clone();
    s.experiment.tolerance = Some(0.0);
    bad.push(("tolerance".to_string(), s));
    for (name, s) in &bad {
        let status = i.restore(s);
        expect(
            &format!("fmi2SetFMUstate of a state with {name} = NaN or 0"),
            status,
            Status::Error,
        )?;
        let last = log.last();
        if !last.contains(name.as_str()) {
            return Err(format!(
                "fmi2SetFMUstate's refusal of {name} does not name it: {last}"
            ));
        }
        unchanged(i, "fmi2SetFMUstate")?;
        match Snapshot::<M>::deserialize(&s.serialize()) {
            Ok(_) => {
                return Err(format!(
                    "fmi2DeSerializeFMUstate accepted a state with {name} = NaN or 0"
                ));
            }
            Err(reason) if !reason.contains(name.as_str()) => {
                return Err(format!(
                    "fmi2DeSerializeFMUstate's refusal of {name} does not name it: {reason}"
                ));
            }
            Err(_) => {}
        }
    }
    let h = info.default_experiment.map_or(1e-3, |(_, _, _, step)| step);
    let t = i.time();
    expect(
        "fmi2DoStep after refused states",
        i.do_step(t, h),
        Status::Ok,
    )?;
    Ok(())
}
