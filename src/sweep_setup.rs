//! The set-up that every front end of a sweep shares (`rise-cosim sweep`, `rise-cosim tune
//! --optimize` and the Python package's `rise_fmu.sweep`): the spec's scenario, looked up
//! before the system is loaded so that a misspelt name costs no extraction; the system; the
//! scenario's settings as the sweep's baseline; the names of every variable; and the default
//! metrics (the paper's, when the spec names none).

use std::fmt;
use std::path::Path;

use cosim::sweep::{Baseline, Metric, Spec};
use cosim::system::{System, VarRef};

use crate::report::paper_sweep_metric;
use crate::scenarios;

/// Why a sweep could not be set up.
#[derive(Debug)]
pub enum SetupError {
    /// The spec names an unknown scenario (the message names the spec file).
    Scenario(String),
    /// The system could not be loaded, or the scenario's settings do not fit it.
    Engine(cosim::Error),
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetupError::Scenario(message) => f.write_str(message),
            SetupError::Engine(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SetupError {}

/// The loaded system of a spec, with its baseline and its variables' names.
#[derive(Debug)]
pub struct SweepSystem {
    /// The spec's system, loaded.
    pub system: System,
    /// The spec's scenario's bindings and experiment (empty without a scenario).
    pub baseline: Baseline,
    /// `instance.variable` of every variable of every component, in the system's order.
    pub names: Vec<String>,
}

impl SweepSystem {
    /// The spec's `[metrics]`, or, when it has none, the paper's metric set if the system
    /// has the paper's variables (none otherwise).
    pub fn metrics(&self, spec: &Spec) -> Vec<Metric> {
        match &spec.metrics {
            Some(entries) => entries.iter().map(Metric::expression).collect(),
            None => paper_sweep_metric(self.names.iter().map(String::as_str))
                .into_iter()
                .collect(),
        }
    }
}

/// Loads the system of `spec` (read from `spec_file`, which errors name) with its
/// scenario's baseline.
pub fn load(spec: &Spec, spec_file: &Path) -> Result<SweepSystem, SetupError> {
    let scenario = spec
        .scenario
        .as_deref()
        .map(scenarios::find)
        .transpose()
        .map_err(|e| SetupError::Scenario(format!("{}: {e}", spec_file.display())))?;
    let system = System::load(&spec.system).map_err(SetupError::Engine)?;
    // A `[set]` of an FMI 3.0 structural parameter (`plant.n = 6`) sizes that component's
    // arrays for every run: the system is loaded again with it (a grid over one is refused
    // per run, since the columns would change).
    let sets: Vec<(String, String)> = spec
        .set
        .iter()
        .map(|e| {
            (
                format!("{}:{} [set]", spec_file.display(), e.line),
                format!("{}={}", e.name, e.value.text()),
            )
        })
        .collect();
    let structural = system
        .structural_settings(sets.iter().map(|(o, a)| (o.clone(), a.as_str())))
        .map_err(SetupError::Engine)?;
    let system = if structural.is_empty() {
        system
    } else {
        drop(system);
        System::load_with(&spec.system, &structural).map_err(SetupError::Engine)?
    };
    let baseline = match scenario {
        Some(s) => Baseline {
            bindings: s.bindings(&system).map_err(SetupError::Engine)?,
            start_time: Some(s.start_time),
            stop_time: Some(s.stop_time),
            step: Some(s.step_size),
        },
        None => Baseline::default(),
    };
    let names = system
        .components()
        .iter()
        .enumerate()
        .flat_map(|(ci, c)| (0..c.model().model_variables.len()).map(move |vi| (ci, vi)))
        .map(|(component, variable)| {
            system.variable_name(VarRef {
                component,
                variable,
            })
        })
        .collect();
    Ok(SweepSystem {
        system,
        baseline,
        names,
    })
}
