//! One controller instance from fmi2Instantiate to fmi2ExitInitializationMode with its
//! defaults (Fig. 4's gains, the sinusoidal reference, the certificate at initialisation),
//! for measuring start-up with callgrind:
//!
//! ```text
//! cargo build --release -p fmu-controller --example startup
//! valgrind --tool=callgrind target/release/examples/startup
//! ```
//!
//! It prints the number of warnings logged, so the work cannot be optimised away.

use fmi_export::{Instance, LogSink, Status};
use fmu_controller::RiseController;
use std::sync::{Arc, Mutex};

#[derive(Clone, Default)]
struct Count(Arc<Mutex<usize>>);
impl LogSink for Count {
    fn log(&self, _: &str, status: Status, _: &str, _: &str) {
        if status == Status::Warning {
            *self.0.lock().unwrap() += 1;
        }
    }
}

fn main() {
    let log = Count::default();
    let mut c = Instance::<RiseController>::new("controller", Box::new(log.clone()), true);
    assert_eq!(c.enter_initialization_mode(), Status::Ok);
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    println!("warnings logged: {}", log.0.lock().unwrap());
}
