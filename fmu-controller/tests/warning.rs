//! The controller FMU logs the stability certificate's violated conditions at
//! fmi2ExitInitializationMode (category logStatusWarning, status fmi2Warning), returns
//! fmi2OK and still runs; with `strict_certificate = true` it refuses them with fmi2Error.

use fmi_export::Model;
use fmi_export::{Instance, LogSink, Status};
use fmu_controller::{RiseController, certificate_warnings, vars};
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
    let problem = certificate::Problem {
        reference: certificate::Reference::Zero,
        ..Default::default()
    };
    let cert = certificate::Certificate::new(&problem);
    let req = certificate::tune::TuneRequest {
        alpha: 10.0,
        k1: None,
        k3: None,
        margin: 0.1,
    };
    let g = certificate::tune::tune(&req, &cert.scalars).unwrap().gains;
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

/// The ids of the conditions the controller's warnings name.
fn violated_ids(warnings: &[String]) -> Vec<String> {
    warnings
        .iter()
        .map(|m| {
            let at = m.find("condition (").expect("names a condition") + "condition (".len();
            m[at..].split(')').next().unwrap().to_string()
        })
        .collect()
}

#[test]
fn the_default_warnings_are_the_full_certificates_violations_for_table_i() {
    // The controller evaluates the conditions from its cert_* parameters only; with their
    // defaults it names exactly the conditions the certificate computed from the plant's
    // physics fails, tracking and stabilisation alike.
    let w = vars();
    for (reference_item, reference) in [
        (
            2,
            certificate::Reference::Sinusoid(certificate::Sinusoids::paper_reference()),
        ),
        (1, certificate::Reference::Zero),
    ] {
        let mut values = fmi_export::Values::from_start(RiseController::info());
        values.set(w.modes.reference, reference_item as f64);
        let from_params = violated_ids(&certificate_warnings(&values));
        let cert = certificate::Certificate::new(&certificate::Problem {
            reference,
            ..Default::default()
        });
        let expected: Vec<String> = cert.eval.violated().map(|c| c.id.to_string()).collect();
        assert!(!expected.is_empty());
        assert_eq!(from_params, expected, "reference item {reference_item}");
    }
}

#[test]
fn the_cert_parameters_are_the_plant_the_certificate_checks() {
    // (45) is K_I = 30 > k_g1: it fails with Table I's k_g1 = 72.7 and holds for a plant
    // whose k_g1 is 20; the message then says the plant is the parameters'.
    let w = vars();
    let log = Log::default();
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), true);
    assert_eq!(c.set_real(&[w.cert.k_g1 as u32], &[20.0]), Status::Ok);
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    let warnings = warnings_of(&log);
    assert!(!warnings.is_empty());
    assert!(
        warnings.iter().all(|m| !m.contains("condition (45)")
            && m.contains("plant of the cert_* parameters, k_g1 = 20.0000")),
        "{warnings:?}"
    );
}

#[test]
fn a_bad_cert_parameter_is_refused_by_name() {
    let w = vars();
    for (vr, bad, name) in [
        (w.cert.m[1], 0.0, "cert_M[2]"),
        (w.cert.d[0], -1e-3, "cert_D[1]"),
        (w.cert.k_g2, f64::NAN, "cert_k_g2"),
        (w.cert.dist_d1, f64::INFINITY, "cert_dist_d1"),
    ] {
        let log = Log::default();
        let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), true);
        assert_eq!(c.set_real(&[vr as u32], &[bad]), Status::Ok);
        c.enter_initialization_mode();
        assert_eq!(
            c.exit_initialization_mode(),
            Status::Error,
            "{name} = {bad}"
        );
        let last = log.0.lock().unwrap().last().cloned().unwrap();
        assert!(last.2.contains(name), "{name}: {}", last.2);
    }
}

#[test]
fn the_cert_parameters_are_fixed_during_a_run() {
    let w = vars();
    let mut c = Instance::<RiseController>::new("c", Box::new(Log::default()), true);
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    assert_eq!(c.do_step(0.0, 1e-3), Status::Ok);
    assert_eq!(c.set_real(&[w.cert.k_g1 as u32], &[1.0]), Status::Error);
}
