//! FMU states (fmi2GetFMUstate and friends) and their serialised form.
//!
//! A snapshot holds everything that determines the future of a run: the
//! machine state, time, experiment, every variable value and the model's
//! internal state. Restoring it and stepping on gives bit-identical results.
//!
//! Serialised layout (little endian), versioned and size-checked so that a
//! truncated, foreign or stale blob is refused with a reason, never misread:
//! `b"RISEFMU\0"`, u32 format version, u32 GUID length + GUID bytes,
//! u8 machine state, f64 time, f64 start time, f64 tolerance (NaN: none),
//! f64 stop time (NaN: none), u32 n + n × f64 values, u32 m + m × f64 model state.
//!
//! A state is validated when it is deserialised and again when it is set
//! ([`Snapshot::validate`]): a blob patched to hold a negative mass, or a tolerance of 0, is
//! refused naming the variable, exactly as fmi2ExitInitializationMode would refuse it.

use crate::decl::Num;
use crate::instance::{Instance, MachineState};
use crate::model::{Experiment, Model, Values};

const MAGIC: &[u8; 8] = b"RISEFMU\0";
const FORMAT_VERSION: u32 = 1;

/// An FMU state, handed to the master behind an opaque pointer.
/// `repr(C)` with the tag first, so the tag check reads the same offset for every model.
#[derive(Clone)]
#[repr(C)]
pub struct Snapshot<M: Model> {
    /// Identifies snapshots of this model type (from its GUID), so a pointer
    /// from another of our FMUs is refused rather than misread.
    pub(crate) tag: u64,
    pub(crate) state: MachineState,
    time: f64,
    pub(crate) experiment: Experiment,
    pub(crate) values: Values,
    model: M,
}

/// A tag derived from the GUID (FNV-1a): cheap, stable and model-specific.
#[inline]
pub(crate) fn model_tag<M: Model>() -> u64 {
    M::info().tag()
}

impl<M: Model> Snapshot<M> {
    pub(crate) fn capture(inst: &Instance<M>) -> Self {
        Snapshot {
            tag: model_tag::<M>(),
            state: inst.state,
            time: inst.time,
            experiment: inst.experiment,
            values: inst.values.clone(),
            model: inst.model.clone(),
        }
    }

    pub(crate) fn apply(&self, inst: &mut Instance<M>) {
        inst.state = self.state;
        inst.time = self.time;
        inst.experiment = self.experiment;
        inst.values = self.values.clone();
        inst.model = self.model.clone();
        inst.dirty = true;
    }

    /// What a restored state must satisfy, the same checks as fmi2ExitInitializationMode
    /// (every declared [`Check`](crate::Check), then [`Model::validate`]) and
    /// [`Model::validate_state`], for a state past initialisation; the experiment's tolerance
    /// and stop time as fmi2SetupExperiment checks them, in every state. A state saved in
    /// Instantiated or Initialization Mode may hold values not checked yet: they are, at
    /// fmi2ExitInitializationMode, as in any run.
    pub fn validate(&self) -> Result<(), String> {
        let e = &self.experiment;
        if let Some(tol) = e.tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return Err(format!(
                "the experiment's tolerance = {} must be positive and finite",
                Num(tol)
            ));
        }
        if let Some(stop) = e.stop_time
            && !(stop.is_finite() && stop >= e.start_time)
        {
            return Err(format!(
                "the experiment's stopTime = {} must be finite and not before startTime = {}",
                Num(stop),
                Num(e.start_time)
            ));
        }
        if !matches!(
            self.state,
            MachineState::Instantiated | MachineState::InitializationMode
        ) {
            crate::model::validate(&self.model, &self.values)?;
            self.model.validate_state()?;
        }
        Ok(())
    }

    pub fn serialize(&self) -> Vec<u8> {
        let guid = M::info().guid().as_bytes();
        let mut model = Vec::new();
        self.model.save(&mut model);
        let mut out = Vec::with_capacity(64 + guid.len() + 8 * (self.values.len() + model.len()));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
        out.extend_from_slice(guid);
        out.push(self.state.code());
        let opt = |x: Option<f64>| x.unwrap_or(f64::NAN);
        for x in [
            self.time,
            self.experiment.start_time,
            opt(self.experiment.tolerance),
            opt(self.experiment.stop_time),
        ] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        for block in [&self.values.0, &model] {
            out.extend_from_slice(&(block.len() as u32).to_le_bytes());
            for x in block.iter() {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out
    }

    pub fn deserialize(bytes: &[u8]) -> Result<Self, String> {
        let mut r = Reader { bytes, pos: 0 };
        if r.take(8)? != MAGIC {
            return Err("not a serialised FMU state of rise-fmu (bad magic)".into());
        }
        let version = r.u32()?;
        if version != FORMAT_VERSION {
            return Err(format!(
                "serialised FMU state has format version {version}, this FMU reads version {FORMAT_VERSION}"
            ));
        }
        let guid_len = r.u32()? as usize;
        let guid = r.take(guid_len)?;
        if guid != M::info().guid().as_bytes() {
            return Err(format!(
                "serialised FMU state belongs to GUID {}, not to this FMU ({})",
                String::from_utf8_lossy(guid),
                M::info().guid()
            ));
        }
        // No instance can save a state in Fatal (fmi2GetFMUstate is refused there).
        let state = MachineState::from_code(r.take(1)?[0])
            .filter(|s| *s != MachineState::Fatal)
            .ok_or_else(|| "serialised FMU state has an invalid machine state".to_string())?;
        let time = r.f64()?;
        let start_time = r.f64()?;
        if !(time.is_finite() && start_time.is_finite()) {
            return Err(format!(
                "serialised FMU state has a non-finite time (t = {}, start = {})",
                Num(time),
                Num(start_time)
            ));
        }
        let some = |x: f64| (!x.is_nan()).then_some(x);
        let tolerance = some(r.f64()?);
        let stop_time = some(r.f64()?);
        let n = r.u32()? as usize;
        // A model of one size knows its count now; one with structural parameters once it has
        // read its size from the model state (below).
        let fixed = M::structure().is_none().then(|| M::info().variables.len());
        if let Some(expected) = fixed
            && n != expected
        {
            return Err(format!(
                "serialised FMU state has {n} variable values, the model has {expected}"
            ));
        }
        let values = Values(r.f64s(n)?);
        let m = r.u32()? as usize;
        let data = r.f64s(m)?;
        if r.pos != bytes.len() {
            return Err(format!(
                "serialised FMU state has {} trailing bytes",
                bytes.len() - r.pos
            ));
        }
        // A model with structural parameters reads its size first, so the lengths below are
        // those of the size the state was saved at.
        let mut model = M::new();
        let mut rest = data.as_slice();
        let loaded = model.load(&mut rest);
        let mut expected = Vec::new();
        model.save(&mut expected);
        if data.len() != expected.len() {
            return Err(format!(
                "serialised FMU state has {} numbers of model state, the model has {}",
                data.len(),
                expected.len()
            ));
        }
        loaded?;
        let expected = model.table().variables.len();
        if n != expected {
            return Err(format!(
                "serialised FMU state has {n} variable values, the model has {expected}"
            ));
        }
        let mut snap = Snapshot {
            tag: model_tag::<M>(),
            state,
            time,
            experiment: Experiment {
                start_time,
                tolerance,
                stop_time,
            },
            values,
            model,
        };
        snap.validate()
            .map_err(|reason| format!("the state is refused: {reason}"))?;
        snap.model.restored(&snap.values);
        Ok(snap)
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end {
            Some(end) => {
                let s = &self.bytes[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(format!(
                "serialised FMU state is truncated: {} bytes, needed more than {}",
                self.bytes.len(),
                self.pos
            )),
        }
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64s(&mut self, n: usize) -> Result<Vec<f64>, String> {
        let bytes = self.take(n.checked_mul(8).ok_or("size overflow")?)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }
}
