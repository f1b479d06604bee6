//! Gains the controller cannot carry are refused where they are set (issue 12, finding 8):
//! NaN, ±inf and magnitudes beyond `GAIN_MAX` at fmi2ExitInitializationMode and between
//! steps, naming the parameter in short numbers, instead of the run failing later on the
//! plant's side with "u[1] = NaN is not finite". A restored FMU state is checked the same way.

use fmi_export::conformance::MemoryLog as Log;
use fmi_export::{Instance, MachineState, Snapshot, Status};
use fmu_controller::{GAIN_MAX, REFERENCE_MAX, RiseController, vars};

fn initialised(log: &Log) -> Instance<RiseController> {
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), false);
    assert_eq!(c.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(c.enter_initialization_mode(), Status::Ok);
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    c
}

#[test]
fn absurd_gains_are_refused_at_initialisation_naming_the_parameter() {
    let w = vars();
    let g = &w.gains;
    for (vr, value, words) in [
        (
            g.alpha,
            f64::NAN,
            "alpha = NaN must be finite and in (0, 1e100)",
        ),
        (g.alpha, f64::INFINITY, "alpha = inf must be finite"),
        (g.alpha, 1e308, "alpha = 1e308 must be in (0, 1e100)"),
        (g.alpha, 0.0, "alpha = 0 must be positive"),
        (g.k_rho[1], 1e308, "K_rho[2] = 1e308 must be in [0, 1e100]"),
        (
            g.k_rho[0],
            f64::NEG_INFINITY,
            "K_rho[1] = -inf must be finite",
        ),
        (g.k_rho[2], f64::NAN, "K_rho[3] = NaN must be finite"),
        (g.k1[0], 1e101, "K1[1] = 1e101 must be in [0, 1e100]"),
        (g.k2[2], -1e-300, "K2[3] = -1e-300 must be non-negative"),
        (g.k3[1], 2e100, "K3[2] = 2e100"),
        (g.k_i[0], f64::INFINITY, "K_I[1] = inf"),
        (
            w.reference.amp[0],
            1e60,
            "ref_amp[1] = 1e60 must be in [-1e50, 1e50]",
        ),
        (w.reference.omega[2], -1e300, "ref_omega[3] = -1e300"),
    ] {
        let log = Log::default();
        let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), false);
        assert_eq!(c.set_real(&[vr as u32], &[value]), Status::Ok);
        assert_eq!(c.enter_initialization_mode(), Status::Ok);
        assert_eq!(c.exit_initialization_mode(), Status::Error, "{words}");
        assert_eq!(c.state(), MachineState::InitializationMode);
        let last = log.last();
        assert!(last.contains(words), "{words}: {last}");
        assert!(last.len() < 120, "a short message: {last}");
    }
    // The bounds themselves are accepted (alpha's is open).
    let log = Log::default();
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), false);
    let at_max = [g.k1[0], g.k2[0], g.k3[0], g.k_i[0], g.k_rho[0]].map(|v| v as u32);
    assert_eq!(c.set_real(&at_max, &[GAIN_MAX; 5]), Status::Ok);
    assert_eq!(
        c.set_real(&[w.reference.amp[0] as u32], &[REFERENCE_MAX]),
        Status::Ok
    );
    assert_eq!(c.enter_initialization_mode(), Status::Ok);
    assert_eq!(c.exit_initialization_mode(), Status::Ok, "{}", log.last());
}

#[test]
fn an_absurd_gain_between_steps_is_refused_and_changes_nothing() {
    let w = vars();
    let log = Log::default();
    let mut c = initialised(&log);
    assert_eq!(c.do_step(0.0, 1e-3), Status::Ok);
    let before = c.snapshot().serialize();
    for (vr, value, name) in [
        (w.gains.k_rho[1], 1e308, "K_rho[2] = 1e308"),
        (w.gains.alpha, 1e200, "alpha = 1e200"),
    ] {
        assert_eq!(c.set_real(&[vr as u32], &[value]), Status::Error, "{name}");
        assert!(log.last().contains(name), "{name}: {}", log.last());
        assert_eq!(
            c.snapshot().serialize(),
            before,
            "{name} changed the instance"
        );
    }
    assert_eq!(c.do_step(1e-3, 1e-3), Status::Ok);
}

/// Offsets in the serialised layout of `fmi-export/src/snapshot.rs`.
fn values_offset(bytes: &[u8]) -> usize {
    16 + u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize + 1 + 32
}

#[test]
fn a_serialised_state_with_an_absurd_gain_or_memory_is_refused_by_name() {
    let w = vars();
    let log = Log::default();
    let mut c = initialised(&log);
    for k in 0..5 {
        assert_eq!(c.do_step(k as f64 * 1e-3, 1e-3), Status::Ok);
    }
    let bytes = c.snapshot().serialize();
    let values = values_offset(&bytes);
    let n = u32::from_le_bytes(bytes[values..values + 4].try_into().unwrap()) as usize;
    let model = values + 4 + 8 * n + 4;
    let patch = |at: usize, x: f64| {
        let mut b = bytes.clone();
        b[at..at + 8].copy_from_slice(&x.to_le_bytes());
        b
    };
    for (b, words) in [
        (
            patch(values + 4 + 8 * w.gains.k_rho[1], 1e308),
            "K_rho[2] = 1e308",
        ),
        (
            patch(values + 4 + 8 * w.gains.alpha, f64::NAN),
            "alpha = NaN",
        ),
        // The controller's memory: z[1..3], then h_prev.
        (patch(model + 8, f64::INFINITY), "z[2] = inf"),
        (patch(model + 24, -1e-3), "h_prev = -0.001"),
    ] {
        match Snapshot::<RiseController>::deserialize(&b) {
            Ok(_) => panic!("a state with {words} was accepted"),
            Err(e) => assert!(e.contains(words), "{words}: {e}"),
        }
    }
    let back = Snapshot::<RiseController>::deserialize(&bytes).expect("the unpatched state");
    assert_eq!(c.restore(&back), Status::Ok);
    assert_eq!(c.do_step(5e-3, 1e-3), Status::Ok);
}
