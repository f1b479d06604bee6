//! The controller FMU logs the stability certificate's violated conditions at
//! fmi2ExitInitializationMode (category logStatusWarning, status fmi2Warning), returns
//! fmi2OK and still runs; with `strict_certificate = true` it refuses them with fmi2Error.

use fmi_export::Model;
use fmi_export::{Instance, LogSink, Status};
use rise_controller::{RiseController, certificate_warnings, vars};
use std::sync::{Arc, Mutex};
use std::time::Instant;

#[derive(Clone, Default)]
struct Log(Arc<Mutex<Vec<(Status, String, String)>>>);
impl LogSink for Log {
    fn log(&self, _: &str, status: Status, category: &str, message: &str) {
        self.0
            .lock()
            .unwrap()
            .push((status, category.to_string(), message.to_string()));
    }
}

fn warnings_of(log: &Log) -> Vec<String> {
    log.0
        .lock()
        .unwrap()
        .iter()
        .filter(|(s, c, _)| *s == Status::Warning && c == "logStatusWarning")
        .map(|x| x.2.clone())
        .collect()
}

#[test]
fn a_gain_set_violating_42_is_named_in_the_log_and_the_fmu_still_runs() {
    let w = vars();
    let log = Log::default();
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), true);
    c.set_integer(&[w.modes.reference as u32], &[1]); // stabilisation
    // K_rho = 10 < ||f'|| + ||f''||/alpha ≈ 38 (the disturbance's derivatives).
    c.set_real(
        &[
            w.gains.k_rho[0] as u32,
            w.gains.k_rho[1] as u32,
            w.gains.k_rho[2] as u32,
        ],
        &[10.0; 3],
    );
    c.enter_initialization_mode();
    let t = Instant::now();
    // fmi2OK: OMSimulator, among others, fails on any other status from this call.
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    eprintln!(
        "first fmi2ExitInitializationMode with the certificate: {:?}",
        t.elapsed()
    );
    let warnings = warnings_of(&log);
    let w42 = warnings
        .iter()
        .find(|m| m.contains("condition (42)"))
        .unwrap_or_else(|| panic!("{warnings:?}"));
    assert!(
        w42.contains("margin = -") && w42.contains("stabilisation"),
        "{w42}"
    );
    // It runs on.
    assert_eq!(c.do_step(0.0, 1e-3), Status::Ok);
}

/// A controller (stabilisation) with gains tuned by the procedure (a)-(d) for the default
/// plant over the whole torus, so they satisfy the global certificate; in Initialization Mode.
fn certified_controller(log: &Log, strict: bool) -> Instance<RiseController> {
    let problem = rise_certificate::Problem {
        reference: rise_certificate::Reference::Zero,
        ..Default::default()
    };
    let cert = rise_certificate::Certificate::new(&problem);
    let req = rise_certificate::tune::TuneRequest {
        alpha: 10.0,
        k1: None,
        k3: None,
        margin: 0.1,
    };
    let g = rise_certificate::tune::tune(&req, &cert.scalars)
        .unwrap()
        .gains;
    let w = vars();
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), true);
    c.set_integer(&[w.modes.reference as u32], &[1]);
    c.set_boolean(&[w.strict.strict_certificate as u32], &[i32::from(strict)]);
    c.set_real(&[w.gains.alpha as u32], &[g.alpha]);
    for (vrs, x) in [
        (w.gains.k1, g.k1),
        (w.gains.k2, g.k2),
        (w.gains.k3, g.k3),
        (w.gains.k_i, g.k_i),
        (w.gains.k_rho, g.k_rho),
    ] {
        c.set_real(&vrs.map(|v| v as u32), &x);
    }
    c.enter_initialization_mode();
    c
}

#[test]
fn gains_that_satisfy_the_certificate_give_no_warning() {
    let log = Log::default();
    let mut c = certified_controller(&log, false);
    assert_eq!(
        c.exit_initialization_mode(),
        Status::Ok,
        "{:?}",
        warnings_of(&log)
    );
    assert!(warnings_of(&log).is_empty());
}

#[test]
fn the_papers_gains_fail_the_global_certificate_on_45_and_44() {
    // Fig. 4's defaults: K_I = 30 < k_g1 = 72.7 over the whole torus.
    let values = fmi_export::Values::from_start(RiseController::info());
    let w = certificate_warnings(&values);
    assert!(w.iter().any(|m| m.contains("condition (45)")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("condition (44)")), "{w:?}");
    assert!(w.iter().all(|m| m.contains("tracking")), "{w:?}");
}

/// The statuses and categories the log holds.
fn statuses(log: &Log) -> Vec<(Status, String)> {
    log.0
        .lock()
        .unwrap()
        .iter()
        .map(|(s, c, _)| (*s, c.clone()))
        .collect()
}

#[test]
fn the_default_controller_initialises_with_fmi2ok_and_logs_warnings() {
    let log = Log::default();
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), true);
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    let warnings = warnings_of(&log);
    assert!(
        warnings.iter().any(|m| m.contains("condition (45)")),
        "{warnings:?}"
    );
    assert!(
        warnings.iter().all(|m| m.contains("strict_certificate")),
        "each warning says how to make it an error: {warnings:?}"
    );
    // Nothing at status fmi2Error or in category logStatusError.
    assert!(
        statuses(&log)
            .iter()
            .all(|(s, c)| *s != Status::Error && c != "logStatusError"),
        "{:?}",
        statuses(&log)
    );
    assert_eq!(c.do_step(0.0, 1e-3), Status::Ok);
}

#[test]
fn strict_certificate_refuses_the_papers_gains_naming_the_conditions() {
    let w = vars();
    let log = Log::default();
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), true);
    assert_eq!(
        c.set_boolean(&[w.strict.strict_certificate as u32], &[1]),
        Status::Ok
    );
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), Status::Error);
    let last = log.0.lock().unwrap().last().cloned().unwrap();
    assert_eq!(last.0, Status::Error);
    assert!(last.2.contains("strict_certificate"), "{}", last.2);
    assert!(
        last.2.contains("condition (45)") && last.2.contains("condition (44)"),
        "{}",
        last.2
    );
    // Still in Initialization Mode: the master may correct and retry, here by turning
    // strictness off again.
    assert_eq!(
        c.set_boolean(&[w.strict.strict_certificate as u32], &[0]),
        Status::Ok
    );
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
}

#[test]
fn strict_certificate_accepts_certified_gains() {
    let log = Log::default();
    let mut c = certified_controller(&log, true);
    assert_eq!(c.exit_initialization_mode(), Status::Ok, "{:?}", log.0);
}
