//! The controller through the export layer (no C ABI): its generated
//! description, the sampled-data contract, and parameter checks.

use fmi_export::conformance::MemoryLog as Log;
use fmi_export::{Instance, Model, Status};
use fmu_controller::{RiseController, vars};

fn vr(v: &[usize]) -> Vec<u32> {
    v.iter().map(|&x| x as u32).collect()
}

#[test]
fn description_is_valid_and_declares_feedthrough() {
    let md = RiseController::info().model_description();
    assert_eq!(md.validate(), Vec::<String>::new());
    let w = vars();
    let u1 = md
        .model_structure
        .outputs
        .iter()
        .find(|o| o.index as usize == w.outputs.u[0] + 1)
        .unwrap();
    let deps = u1.dependencies.clone().unwrap();
    for input in [
        w.inputs.q[0],
        w.inputs.qdot[0],
        w.inputs.q_d[0],
        w.inputs.qdot_d[0],
    ] {
        assert!(deps.contains(&(input as u32 + 1)));
    }
    assert_eq!(deps.len(), 4, "decentralised: u[1] depends on joint 1 only");
    let xml = RiseController::info().model_description_xml();
    for s in [
        "name=\"RISE\"",
        "name=\"SlidingMode\"",
        "name=\"external\"",
        "unit=\"N.m\"",
    ] {
        assert!(xml.contains(s), "{s}");
    }
}

#[test]
fn backward_euler_through_the_fmu_with_varying_steps() {
    let w = vars();
    let mut c = Instance::<RiseController>::new("c", Box::new(Log::default()), false);
    c.set_integer(&[w.modes.reference as u32], &[1]); // zero
    c.enter_initialization_mode();
    // fmi2OK, although the paper's gains violate the global stability certificate: the
    // violations are logged at status fmi2Warning (tests/warning.rs).
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    let (alpha, k1, k2, k3, ki, krho) = (10.0, 10.0, 10.0, 25.0, 30.0, 120.0);
    let mut z = 0.0;
    let mut h_prev = 0.0;
    let mut t = 0.0;
    for (k, h) in [1e-3, 2e-3, 5e-4, 1e-3].into_iter().enumerate() {
        let q = 0.3 - 0.05 * k as f64;
        let qdot = -0.2 + 0.01 * k as f64;
        assert_eq!(
            c.set_real(&[w.inputs.q[0] as u32, w.inputs.qdot[0] as u32], &[q, qdot]),
            Status::Ok
        );
        let mut out = [0.0; 2];
        assert_eq!(
            c.get_real(&vr(&[w.outputs.u[0], w.outputs.z[0]]), &mut out),
            Status::Ok
        );
        let s = qdot + alpha * q;
        z += h_prev * (ki * s + k3 * q + krho * s.signum());
        let u = -k1 * s - k2 * q - z;
        assert!(
            (out[1] - z).abs() < 1e-12,
            "z at sample {k}: {} vs {z}",
            out[1]
        );
        assert!(
            (out[0] - u).abs() < 1e-12,
            "u at sample {k}: {} vs {u}",
            out[0]
        );
        assert_eq!(c.do_step(t, h), Status::Ok);
        t += h;
        h_prev = h;
    }
}

#[test]
fn gains_are_checked_and_tunable() {
    let w = vars();
    let log = Log::default();
    let mut c = Instance::<RiseController>::new("c", Box::new(log.clone()), false);
    c.set_real(&[w.gains.k_rho[1] as u32], &[-1.0]);
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), Status::Error);
    assert!(log.0.lock().unwrap().last().unwrap().contains("K_rho[2]"));
    c.set_real(&[w.gains.k_rho[1] as u32], &[50.0]);
    c.set_real(&[w.gains.alpha as u32], &[f64::NAN]);
    assert_eq!(c.exit_initialization_mode(), Status::Error);
    assert!(log.0.lock().unwrap().last().unwrap().contains("alpha"));
    c.set_real(&[w.gains.alpha as u32], &[10.0]);
    // Accepted with fmi2OK; the global certificate's violations are only logged (warning.rs).
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    // Tunable between steps, and a bad value is refused without effect.
    assert_eq!(c.set_real(&[w.gains.k1[0] as u32], &[20.0]), Status::Ok);
    assert_eq!(c.set_real(&[w.gains.k1[0] as u32], &[-20.0]), Status::Error);
    let mut k = [0.0];
    c.get_real(&[w.gains.k1[0] as u32], &mut k);
    assert_eq!(k[0], 20.0);
    // law and reference are fixed.
    assert_eq!(c.set_integer(&[w.modes.law as u32], &[2]), Status::Error);
}
