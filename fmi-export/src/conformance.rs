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
    let vrs: Vec<u32> = i
        .model
        .table()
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
    if md.guid != info.guid() {
        return Err("the description does not carry the binary's GUID".into());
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
    restored_states_are_validated(&mut i, &log, &snap)?;
    model_exchange::<M>()?;
    fmi3_description::<M>()
}

/// Model Exchange through the same instance: the state machine (Event Mode after
/// initialisation, Continuous-Time Mode, no step), the continuous state vector is the state
/// variables' values in value-reference order, each derivative equals its derivative
/// variable (an output like the plant's `qdot`, or a `der(..)` local), a set state moves the
/// outputs, and an FMU state saved in Continuous-Time Mode continues bit for bit.
fn model_exchange<M: Model>() -> Result<(), String> {
    use crate::instance::{EventInfo, Version};
    use crate::model::Interface;
    let info = M::info();
    let n = info.n_states();
    let log = Log::default();
    let mut i = Instance::<M>::with_interface(
        "me",
        Box::new(log.clone()),
        false,
        Interface::ModelExchange,
        Version::Fmi2,
    );
    expect(
        "ME: fmi2SetupExperiment",
        i.setup_experiment(None, 0.0, None),
        Status::Ok,
    )?;
    expect(
        "ME: fmi2EnterInitializationMode",
        i.enter_initialization_mode(),
        Status::Ok,
    )?;
    expect(
        "ME: fmi2ExitInitializationMode",
        i.exit_initialization_mode(),
        Status::Ok,
    )?;
    if i.state() != MachineState::EventMode {
        return Err(format!(
            "ME: after initialisation the state is {:?}, not EventMode",
            i.state()
        ));
    }
    expect("ME: fmi2DoStep", i.do_step(0.0, 0.1), Status::Error)?;
    let mut event = EventInfo::default();
    expect(
        "ME: fmi2NewDiscreteStates",
        i.update_discrete_states(&mut event),
        Status::Ok,
    )?;
    if event.new_discrete_states_needed || event.terminate_simulation {
        return Err("ME: the event iteration does not converge at once".into());
    }
    expect(
        "ME: fmi2SetContinuousStates in Event Mode",
        i.set_continuous_states(&vec![0.0; n]),
        Status::Error,
    )?;
    expect(
        "ME: fmi2EnterContinuousTimeMode",
        i.enter_continuous_time_mode(),
        Status::Ok,
    )?;
    let state_vrs: Vec<u32> = info.states().iter().map(|&(x, _)| x as u32).collect();
    let der_vrs: Vec<u32> = info.states().iter().map(|&(_, d)| d as u32).collect();
    let mut x = vec![0.0; n];
    expect(
        "ME: fmi2GetContinuousStates",
        i.get_continuous_states(&mut x),
        Status::Ok,
    )?;
    let mut xv = vec![0.0; n];
    expect(
        "ME: fmi2GetReal of the states",
        i.get_real(&state_vrs, &mut xv),
        Status::Ok,
    )?;
    if x.iter()
        .map(|v| v.to_bits())
        .ne(xv.iter().map(|v| v.to_bits()))
    {
        return Err(format!(
            "ME: the continuous states {x:?} are not the state variables' values {xv:?} (their order must be the value references')"
        ));
    }
    let moved: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, v)| v + 0.01 * (k + 1) as f64)
        .collect();
    expect("ME: fmi2SetTime", i.set_time(0.25), Status::Ok)?;
    expect(
        "ME: fmi2SetContinuousStates",
        i.set_continuous_states(&moved),
        Status::Ok,
    )?;
    expect(
        "ME: fmi2GetReal of the states",
        i.get_real(&state_vrs, &mut xv),
        Status::Ok,
    )?;
    if moved != xv {
        return Err("ME: a set state does not show in the state variables".into());
    }
    let mut dx = vec![0.0; n];
    expect(
        "ME: fmi2GetDerivatives",
        i.get_derivatives(&mut dx),
        Status::Ok,
    )?;
    let mut dv = vec![0.0; n];
    expect(
        "ME: fmi2GetReal of the derivatives",
        i.get_real(&der_vrs, &mut dv),
        Status::Ok,
    )?;
    if dx
        .iter()
        .map(|v| v.to_bits())
        .ne(dv.iter().map(|v| v.to_bits()))
    {
        return Err(format!(
            "ME: the derivatives {dx:?} differ from the derivative variables {dv:?}"
        ));
    }
    let mut nominals = vec![0.0; n];
    expect("ME: nominals", i.get_nominals(&mut nominals), Status::Ok)?;
    expect(
        "ME: fmi2GetContinuousStates of the wrong size",
        i.get_continuous_states(&mut vec![0.0; n + 1]),
        Status::Error,
    )?;
    let snap = i.snapshot();
    let (mut cs, _) = instance::<M>();
    expect(
        "ME: a Continuous-Time Mode state set into a Co-Simulation instance",
        cs.restore(&snap),
        Status::Error,
    )?;
    let run = |i: &mut Instance<M>| -> Result<Vec<u64>, String> {
        let mut trace = Vec::new();
        for k in 1..=5 {
            let t = 0.25 + 0.01 * k as f64;
            let mut d = vec![0.0; n];
            expect("ME: derivatives", i.get_derivatives(&mut d), Status::Ok)?;
            let mut x = vec![0.0; n];
            expect("ME: states", i.get_continuous_states(&mut x), Status::Ok)?;
            let next: Vec<f64> = x.iter().zip(&d).map(|(x, d)| x + 0.01 * d).collect();
            expect("ME: set time", i.set_time(t), Status::Ok)?;
            expect("ME: set states", i.set_continuous_states(&next), Status::Ok)?;
            expect(
                "ME: completed step",
                i.completed_integrator_step(),
                Status::Ok,
            )?;
            trace.extend(next.iter().map(|v| v.to_bits()));
            trace.extend(outputs(i)?);
        }
        Ok(trace)
    };
    let a = run(&mut i)?;
    expect("ME: fmi2SetFMUstate", i.restore(&snap), Status::Ok)?;
    if run(&mut i)? != a {
        return Err(
            "ME: fmi2SetFMUstate in Continuous-Time Mode does not continue bit for bit".into(),
        );
    }
    let back = Snapshot::<M>::deserialize(&snap.serialize())?;
    expect("ME: deserialised state", i.restore(&back), Status::Ok)?;
    if run(&mut i)? != a {
        return Err("ME: a deserialised state does not continue bit for bit".into());
    }
    expect("ME: fmi2EnterEventMode", i.enter_event_mode(), Status::Ok)?;
    expect("ME: fmi2Terminate", i.terminate(), Status::Ok)
}

/// The FMI 3.0 description validates, declares one variable per array and both interfaces.
fn fmi3_description<M: Model>() -> Result<(), String> {
    let md = M::info().model_description_fmi3();
    let problems = md.validate();
    if !problems.is_empty() {
        return Err(format!("FMI 3.0 modelDescription.xml: {problems:?}"));
    }
    if md.model_exchange.is_none() || md.co_simulation.is_none() {
        return Err("FMI 3.0: both interfaces must be declared".into());
    }
    let back = model_description::fmi3::ModelDescription::from_xml(&md.to_xml())
        .map_err(|e| format!("FMI 3.0 modelDescription.xml does not read back: {e}"))?;
    if back != md {
        return Err("FMI 3.0 modelDescription.xml does not read back the same".into());
    }
    Ok(())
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

/// The FMI 3.0 structural parameters of a model declared with [`crate::structural!`]: its
/// description validates and reads back equal; at every declared size `n`, set in
/// Instantiated Mode and again in Configuration Mode, the per-`n` arrays take `n` elements
/// (another count is refused), the instance has its size's continuous states, and a step
/// works; a size not declared, a dependent parameter that disagrees with `n` and a set after
/// fmi3EnterInitializationMode are refused naming the reason; fmi3Reset returns to the
/// default size; an FMU state saved at another size (in memory and serialised) restores that
/// size and continues bit for bit.
pub fn check_structural<M: Model>() -> Result<(), String> {
    use crate::instance::{Version, Want};
    use crate::model::Interface;
    use crate::structural::Structure;
    let s = M::structure().ok_or("the model has no structural parameters")?;
    let md = crate::structural::structural_description::<M>();
    let problems = md.validate();
    if !problems.is_empty() {
        return Err(format!("the FMI 3.0 description: {problems:?}"));
    }
    let back = model_description::fmi3::ModelDescription::from_xml(&md.to_xml())
        .map_err(|e| format!("the FMI 3.0 description does not read back: {e}"))?;
    if back != md {
        return Err("the FMI 3.0 description reads back different".into());
    }
    // An array sized by n: the first Float64 variable whose Dimension is n's value reference.
    let n_vr = Structure::vr(0);
    let probe = md
        .model_variables
        .iter()
        .find(|v| v.dimensions == [model_description::fmi3::Dimension::Variable(n_vr)])
        .ok_or("no array is sized by n")?;
    let (probe_name, probe_vr) = (probe.name.clone(), probe.value_reference);
    let new = |log: &Log, interface| {
        Instance::<M>::with_interface(
            "structural",
            Box::new(log.clone()),
            false,
            interface,
            Version::Fmi3,
        )
    };
    let f = "fmi3SetUInt64";
    for &n in s.sizes {
        for configuration in [false, true] {
            let log = Log::default();
            let mut i = new(&log, Interface::CoSimulation);
            if configuration {
                expect(
                    "fmi3EnterConfigurationMode",
                    i.enter_configuration_mode(),
                    Status::Ok,
                )?;
                let mut x = vec![0.0; n];
                expect(
                    "fmi3GetFloat64 in Configuration Mode",
                    i.get3("fmi3GetFloat64", Want::Real, &[probe_vr], n, |k, v| {
                        x[k] = v
                    }),
                    Status::Error,
                )?;
            }
            expect(
                &format!("n = {n}"),
                i.set_structural(f, &[n_vr], &[n as u64]),
                Status::Ok,
            )?;
            if configuration {
                expect(
                    "fmi3ExitConfigurationMode",
                    i.exit_configuration_mode(),
                    Status::Ok,
                )?;
            }
            let mut got = [0u64; 1];
            expect(
                "fmi3GetUInt64(n)",
                i.get_structural("fmi3GetUInt64", &[n_vr], &mut got),
                Status::Ok,
            )?;
            if got[0] != n as u64 || i.size() != n {
                return Err(format!(
                    "n = {n} was set, but the instance has n = {}",
                    got[0]
                ));
            }
            for k in 1..s.params.len() {
                let (vr, want) = (Structure::vr(k), s.value(k, n));
                expect(
                    &format!("{} = {want} at n = {n}", s.params[k].name),
                    i.set_structural(f, &[vr], &[want]),
                    Status::Ok,
                )?;
                expect(
                    &format!("{} = {} at n = {n}", s.params[k].name, want + 1),
                    i.set_structural(f, &[vr], &[want + 1]),
                    Status::Error,
                )?;
                if !log.last().contains(s.params[k].name) {
                    return Err(format!(
                        "the refusal of {} does not name it: {}",
                        s.params[k].name,
                        log.last()
                    ));
                }
            }
            expect(
                "fmi3EnterInitializationMode",
                i.setup_experiment(None, 0.0, None),
                Status::Ok,
            )?;
            expect(
                "fmi3EnterInitializationMode",
                i.enter_initialization_mode(),
                Status::Ok,
            )?;
            expect(
                "n set in Initialization Mode",
                i.set_structural(f, &[n_vr], &[s.default as u64]),
                Status::Error,
            )?;
            expect(
                "fmi3ExitInitializationMode",
                i.exit_initialization_mode(),
                Status::Ok,
            )?;
            let mut x = vec![f64::NAN; n + 1];
            expect(
                &format!("fmi3GetFloat64({probe_name}) with nValues = {n}"),
                i.get3("fmi3GetFloat64", Want::Real, &[probe_vr], n, |k, v| {
                    x[k] = v
                }),
                Status::Ok,
            )?;
            if x[..n].iter().any(|v| v.is_nan()) {
                return Err(format!(
                    "{probe_name} at n = {n}: not every element was written"
                ));
            }
            expect(
                &format!("fmi3GetFloat64({probe_name}) with nValues = {}", n + 1),
                i.get3("fmi3GetFloat64", Want::Real, &[probe_vr], n + 1, |k, v| {
                    x[k] = v
                }),
                Status::Error,
            )?;
            if !log.last().contains("nValues") {
                return Err(format!(
                    "a wrong nValues is refused without naming it: {}",
                    log.last()
                ));
            }
            expect(
                &format!("fmi3DoStep at n = {n}"),
                i.do_step(0.0, 1e-3),
                Status::Ok,
            )?;
            expect("fmi3Reset", i.reset(), Status::Ok)?;
            if i.size() != s.default {
                return Err(format!(
                    "fmi3Reset left n = {}, not the default {}",
                    i.size(),
                    s.default
                ));
            }
        }
        let log = Log::default();
        let mut me = new(&log, Interface::ModelExchange);
        expect(
            "ME: n",
            me.set_structural(f, &[n_vr], &[n as u64]),
            Status::Ok,
        )?;
        expect(
            "ME: setup",
            me.setup_experiment(None, 0.0, None),
            Status::Ok,
        )?;
        expect("ME: init", me.enter_initialization_mode(), Status::Ok)?;
        expect("ME: exit init", me.exit_initialization_mode(), Status::Ok)?;
        let mut x = vec![0.0; me.n_states()];
        expect(
            &format!("ME: fmi3GetContinuousStates at n = {n}"),
            me.get_continuous_states(&mut x),
            Status::Ok,
        )?;
        let default_nx = M::info().n_states();
        if default_nx != x.len() {
            let mut y = vec![0.0; default_nx];
            expect(
                &format!("ME: the default size's nx at n = {n}"),
                me.get_continuous_states(&mut y),
                Status::Error,
            )?;
        }
    }
    // Refusals.
    let log = Log::default();
    let mut i = new(&log, Interface::CoSimulation);
    let bad = s.sizes.last().copied().unwrap_or(0) as u64 + 1;
    expect(
        &format!("n = {bad}"),
        i.set_structural(f, &[n_vr], &[bad]),
        Status::Error,
    )?;
    if !log.last().contains(&s.sizes_text()) {
        return Err(format!(
            "the refusal of n = {bad} does not name the sizes: {}",
            log.last()
        ));
    }
    expect("n = 0", i.set_structural(f, &[n_vr], &[0]), Status::Error)?;
    expect(
        "nValues = 2 for one reference",
        i.set_structural(f, &[n_vr], &[3, 3]),
        Status::Error,
    )?;
    // FMU state at another size.
    let big = *s.sizes.last().expect("a size");
    let mut a = new(&log, Interface::CoSimulation);
    expect(
        "n = max",
        a.set_structural(f, &[n_vr], &[big as u64]),
        Status::Ok,
    )?;
    expect("setup", a.setup_experiment(None, 0.0, None), Status::Ok)?;
    expect("init", a.enter_initialization_mode(), Status::Ok)?;
    expect("exit init", a.exit_initialization_mode(), Status::Ok)?;
    let h = 1e-3;
    steps(&mut a, 0.0, h, 3)?;
    let saved = a.snapshot();
    let bytes = saved.serialize();
    let cont = steps(&mut a, 3.0 * h, h, 3)?;
    for restored in [saved, Snapshot::<M>::deserialize(&bytes)?] {
        let mut b = new(&log, Interface::CoSimulation);
        expect(
            "fmi3SetFMUState at another size",
            b.restore(&restored),
            Status::Ok,
        )?;
        if b.size() != big {
            return Err(format!(
                "a state saved at n = {big} restored n = {}",
                b.size()
            ));
        }
        if steps(&mut b, 3.0 * h, h, 3)? != cont {
            return Err(format!(
                "the state saved at n = {big} does not continue bit for bit"
            ));
        }
    }
    Ok(())
}
