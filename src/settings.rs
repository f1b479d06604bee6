//! The parameter values of a run and their precedence, as the command line states them.
//!
//! Later values win: the system's SSP bindings (the baseline), then the scenario's
//! settings, then each `--parameters instance=FILE.ssv`, then each `--set
//! instance.variable=value`. A user who picks a scenario and also says `--set` means the
//! scenario "except for" that value; a file named on the command line is more specific than
//! a scenario, and a single `--set` more specific still.

use std::path::Path;

use cosim::Error;
use cosim::system::{Binding, System};

use crate::scenarios::Scenario;

/// The bindings of a run in the order they are applied (see the module documentation).
pub fn parameter_bindings(
    system: &System,
    scenario: Option<&Scenario>,
    files: &[String],
    sets: &[String],
) -> Result<Vec<Binding>, Error> {
    let mut bindings = system.bindings().to_vec();
    if let Some(s) = scenario {
        bindings.extend(s.bindings(system)?);
    }
    for f in files {
        bindings.extend(system.parameter_file(&format!("--parameters {f}"), f)?);
    }
    for s in sets {
        bindings.push(system.setting(&format!("--set {s}"), s)?);
    }
    Ok(bindings)
}

/// Loads the system of a run: a `--set` of an FMI 3.0 structural parameter (`plant.n=6`)
/// sizes that component's arrays before anything else resolves against them, so the system
/// is loaded again with those values ([`System::load_with`]) when there are any.
pub fn load_system(path: &Path, sets: &[String]) -> Result<System, Error> {
    let system = System::load(path)?;
    let structural =
        system.structural_settings(sets.iter().map(|s| (format!("--set {s}"), s.as_str())))?;
    if structural.is_empty() {
        return Ok(system);
    }
    drop(system);
    System::load_with(path, &structural)
}
