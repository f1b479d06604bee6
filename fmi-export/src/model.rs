//! The contract between the export layer and a model crate.
//!
//! A model crate implements [`Model`] and nothing else of FMI: the layer owns the
//! state machine, the variable store, logging and FMU-state handling. Every
//! variable value (parameters, inputs, outputs) lives in one [`Values`] store
//! indexed by value reference, so the variable table that generates
//! modelDescription.xml is also what serves fmi2Get/fmi2Set: the two cannot
//! disagree. What a model keeps besides (continuous states, integrator memory)
//! is its own, and it hands it over as plain numbers for FMU-state snapshots.

use crate::decl::{Check, State};
use crate::table::ModelInfo;

/// The values of every variable, indexed by value reference (= table index).
///
/// Integers, enumerations and booleans are stored as `f64` too: every `i32` is
/// exactly representable, and one flat store keeps snapshots trivial.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(pub(crate) Vec<f64>);

impl Values {
    /// The value of variable `vr`.
    #[inline]
    pub fn get(&self, vr: usize) -> f64 {
        self.0[vr]
    }

    /// Set variable `vr`.
    #[inline]
    pub fn set(&mut self, vr: usize, value: f64) {
        self.0[vr] = value;
    }

    /// An Integer or Enumeration value.
    #[inline]
    pub fn int(&self, vr: usize) -> i32 {
        self.0[vr] as i32
    }

    /// Several values at once, e.g. the three components of `q`.
    #[inline]
    pub fn array<const N: usize>(&self, vrs: &[usize; N]) -> [f64; N] {
        vrs.map(|vr| self.0[vr])
    }

    /// Set several values at once.
    #[inline]
    pub fn set_array<const N: usize>(&mut self, vrs: &[usize; N], values: &[f64; N]) {
        for (vr, v) in vrs.iter().zip(values) {
            self.0[*vr] = *v;
        }
    }

    /// The number of variables.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when the model has no variables.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The start values of a model's table.
    pub fn from_start(info: &ModelInfo) -> Self {
        Values(info.variables.iter().map(|v| v.start_value()).collect())
    }
}

/// What fmi2SetupExperiment said.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub start_time: f64,
    /// The master's tolerance, if it defined one.
    pub tolerance: Option<f64>,
    pub stop_time: Option<f64>,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            start_time: 0.0,
            tolerance: None,
            stop_time: None,
        }
    }
}

/// A model: its static description and its equations.
///
/// All methods are plain safe Rust. None may panic on any input (NaN
/// parameters included); a panic is still caught by the layer and reported
/// as fmi2Fatal, but it is a bug.
///
/// Internal state that is not a variable is the model's [`State`] (declare the struct with
/// [`state!`](crate::state)): it is saved in FMU states and restored generically.
pub trait Model: Clone + Send + State + 'static {
    /// The variable table and everything else modelDescription.xml says.
    /// Built once per load of the binary (by [`crate::model_vars!`], freed at unload:
    /// [`crate::unload`]); immutable meanwhile.
    fn info() -> &'static ModelInfo;

    /// A fresh model with its internal state at rest.
    fn new() -> Self;

    /// Cross-checks of parameters (and inputs) before they are used, after every variable
    /// passed its own declared [`Check`]. Called at fmi2ExitInitializationMode and before a
    /// value set in step mode is accepted. The message names the variable as
    /// modelDescription.xml does.
    fn validate(_values: &Values) -> Result<(), String> {
        Ok(())
    }

    /// Set the internal state from the parameters at the start time
    /// (e.g. `x = q0`). Idempotent: the layer may call it more than once
    /// in Initialization Mode to serve fmi2Get calls.
    fn initialize(&mut self, values: &Values, experiment: &Experiment);

    /// Compute the outputs at time `t` from the internal state and the
    /// current inputs. Idempotent: it commits nothing. The layer calls it
    /// lazily, after inputs changed and before outputs are read.
    fn calculate(&mut self, values: &mut Values, t: f64);

    /// Advance the internal state from `t` to `t + h` with the inputs held.
    /// The outputs in `values` are current (computed by [`Model::calculate`] at `t`
    /// from these inputs), so a model may commit them instead of recomputing.
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<(), String>;

    /// Warnings to log (status fmi2Warning, category `logStatusWarning`) when
    /// initialisation succeeds, e.g. gains outside a stability certificate.
    /// fmi2ExitInitializationMode still returns fmi2OK: a warning does not fail
    /// the call (a model that must refuse does so in [`Model::validate`]).
    fn warnings(&self, _values: &Values) -> Vec<String> {
        Vec::new()
    }

    /// Checks of the internal state ([`State`]) that an FMU state restored past
    /// initialisation carries (fmi2SetFMUstate, fmi2DeSerializeFMUstate), after its variable
    /// values passed [`validate`]: e.g. a continuous state must be finite. The message names
    /// the quantity.
    fn validate_state(&self) -> Result<(), String> {
        Ok(())
    }

    /// Called after the internal state was restored from a serialised FMU state, with the
    /// restored variable values: a model that keeps copies of parameters re-reads them here
    /// (what the values hold need not be part of its [`State`]).
    fn restored(&mut self, _values: &Values) {}

    // ----- Model Exchange: hooks with defaults, filled by `Continuous` for free ---------

    /// Model Exchange: the continuous state vector, `x.len()` = [`ModelInfo::n_states`], in
    /// the order of the state variables' value references ([`crate::table::continuous_states`]).
    fn continuous_states(&self, _x: &mut [f64]) {}

    /// Model Exchange: set the continuous state vector (fmi2SetContinuousStates).
    fn set_continuous_states(&mut self, _x: &[f64]) {}

    /// Model Exchange: `dx/dt` at `t` from the current state and the inputs in `values`.
    fn derivatives(&mut self, _values: &Values, _t: f64, _dx: &mut [f64]) {}

    /// Model Exchange: the outputs in Event and Continuous-Time Mode, from the state at `t`
    /// and the current inputs. By default [`Model::calculate`]; a sampled-data model whose
    /// outputs change only at its events overrides it to hold them.
    fn calculate_me(&mut self, values: &mut Values, t: f64) {
        self.calculate(values, t);
    }

    /// Model Exchange: the event update at `t` in Event Mode (fmi2NewDiscreteStates,
    /// fmi3UpdateDiscreteStates), with the inputs the master set: a sampled model samples
    /// here when `t` is one of its sample times. Returns the next time event, if any.
    fn update_discrete(&mut self, _values: &mut Values, _t: f64) -> Result<Option<f64>, String> {
        Ok(None)
    }

    // ----- FMI 3.0 structural parameters: defaults for a model of one size -------------

    /// The variable table of this instance: [`Model::info`] for a model of one size. A model
    /// with FMI 3.0 structural parameters ([`Model::structure`], [`crate::structural!`])
    /// returns the table of the size in use; [`Model::info`] is then the FMU's identity and
    /// FMI 3.0 layout (its value references are those of the default size).
    fn table(&self) -> &'static ModelInfo {
        Self::info()
    }

    /// [`Model::validate`] for the size in use (the default serves a model of one size).
    fn check(&self, values: &Values) -> Result<(), String> {
        Self::validate(values)
    }

    /// The FMI 3.0 structural parameters, or `None` for a model of one size.
    fn structure() -> Option<&'static crate::structural::Structure> {
        None
    }

    /// The size in use (the value of the structural parameter `n`); 0 for a model of one size.
    fn size(&self) -> usize {
        0
    }

    /// A fresh model of size `n`, if `n` is one of the declared sizes.
    fn with_size(_n: usize) -> Option<Self> {
        None
    }
}

/// Which of the standard's interfaces an instance serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

/// Every declared [`Check`] of the table, then the model's own [`Model::validate`].
pub fn validate<M: Model>(model: &M, values: &Values) -> Result<(), String> {
    validate_declared(model, values)?;
    model.check(values)
}

/// Every declared [`Check`] of the table: what a get in Initialization Mode runs before it
/// computes outputs (the model's cross-checks, such as a strict certificate, wait for
/// fmi2ExitInitializationMode).
pub fn validate_declared<M: Model>(model: &M, values: &Values) -> Result<(), String> {
    for (v, x) in model.table().variables.iter().zip(&values.0) {
        if v.check != Check::None {
            v.check.check(&v.name, *x)?;
        }
    }
    Ok(())
}
