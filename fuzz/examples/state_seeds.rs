//! Writes the seed corpus of the `fmu_state` target: a serialised FMU state of each
//! project FMU after initialisation and a few steps, as fmi2SerializeFMUstate gives it.
//!
//! `cargo run --manifest-path fuzz/Cargo.toml --example state_seeds -- fuzz/corpus/fmu_state`
//! (a plain build, without the fuzzing flags). The states carry the FMU's GUID, so they are
//! written again whenever a model's interface changes.

use std::path::PathBuf;

use fmi_export::{Instance, LogSink, Model, Snapshot, Status};
use fmu_controller::RiseController;
use fmu_plant::PendulumPlant;

struct Quiet;

impl LogSink for Quiet {
    fn log(&self, _: &str, _: Status, _: &str, _: &str) {}
}

fn state<M: Model>(steps: u32) -> Vec<u8> {
    let mut i = Instance::<M>::new("seed", Box::new(Quiet), false);
    let ok = |s: Status, what: &str| assert!(s == Status::Ok || s == Status::Warning, "{what}");
    ok(i.setup_experiment(None, 0.0, None), "fmi2SetupExperiment");
    ok(i.enter_initialization_mode(), "fmi2EnterInitializationMode");
    ok(i.exit_initialization_mode(), "fmi2ExitInitializationMode");
    let h = 1e-3;
    for k in 0..steps {
        ok(i.do_step(f64::from(k) * h, h), "fmi2DoStep");
    }
    let bytes = i.snapshot().serialize();
    Snapshot::<M>::deserialize(&bytes).expect("the state reads back");
    bytes
}

fn main() {
    let dir = PathBuf::from(std::env::args().nth(1).expect("usage: state_seeds DIR"));
    std::fs::create_dir_all(&dir).expect("create the corpus folder");
    for (name, bytes) in [
        ("PendulumPlant-initial.state", state::<PendulumPlant>(0)),
        ("PendulumPlant-10-steps.state", state::<PendulumPlant>(10)),
        ("RiseController-initial.state", state::<RiseController>(0)),
        ("RiseController-10-steps.state", state::<RiseController>(10)),
    ] {
        std::fs::write(dir.join(name), &bytes).expect("write a seed");
        println!("{} ({} bytes)", dir.join(name).display(), bytes.len());
    }
}
