//! The controller for other numbers of joints (n = 2, 6), from the same declarations as the
//! n = 3 `RiseController` (whose own tests are fmu.rs, warning.rs, limits.rs, ...): the same
//! variable names for `N` joints, the export layer's conformance, the sampled-data law on
//! every joint, the certificate warning, and the defaults' rule.

use fmi_export::conformance::MemoryLog as Log;
use fmi_export::{Instance, Model, Status, Values};
use fmu_controller::{RiseControllerN2, RiseControllerN6, cert_defaults_n, n2, n6};

/// The per-joint variables, in the order of the table.
const PER_JOINT: &[&str] = &[
    "q",
    "qdot",
    "q_d",
    "qdot_d",
    "u",
    "e",
    "s",
    "z",
    "ref_amp",
    "ref_omega",
    "ref_phase",
    "K1",
    "K2",
    "K3",
    "K_I",
    "K_rho",
    "cert_M",
    "cert_D",
];
const SCALARS: &[&str] = &[
    "law",
    "reference",
    "alpha",
    "strict_certificate",
    "cert_k_g1",
    "cert_k_g2",
    "cert_dist_d1",
    "cert_dist_d2",
    "Ts",
];

fn names_of<M: Model>(id: &str, n: usize) {
    let info = M::info();
    let md = info.model_description();
    assert_eq!(md.validate(), Vec::<String>::new());
    let xml = info.model_description_xml();
    assert!(xml.contains(&format!("modelName=\"{id}\"")), "{id}");
    assert!(xml.contains(&format!("modelIdentifier=\"{id}\"")), "{id}");
    for base in PER_JOINT {
        for i in 1..=n {
            let name = format!("{base}[{i}]");
            assert!(info.vr(&name).is_some(), "{id}: no variable {name}");
        }
        let beyond = format!("{base}[{}]", n + 1);
        assert!(info.vr(&beyond).is_none(), "{id}: {beyond} declared");
    }
    for name in SCALARS {
        assert!(info.vr(name).is_some(), "{id}: no variable {name}");
    }
    assert_eq!(
        info.variables.len(),
        PER_JOINT.len() * n + SCALARS.len(),
        "{id}: variables other than the controller's"
    );
    // u[i] depends directly on joint i's inputs only.
    let u_last = info.vr(&format!("u[{n}]")).unwrap();
    let out = md
        .model_structure
        .outputs
        .iter()
        .find(|o| o.index as usize == u_last + 1)
        .unwrap();
    let mut deps = out.dependencies.clone().unwrap();
    deps.sort();
    let mut want: Vec<u32> = ["q", "qdot", "q_d", "qdot_d"]
        .iter()
        .map(|b| info.vr(&format!("{b}[{n}]")).unwrap() as u32 + 1)
        .collect();
    want.sort();
    assert_eq!(deps, want, "{id}: u[{n}]'s direct dependencies");
}

#[test]
fn two_and_six_joints_have_the_controllers_names() {
    names_of::<RiseControllerN2>("RiseController_n2", 2);
    names_of::<RiseControllerN6>("RiseController_n6", 6);
}

#[test]
fn two_and_six_joints_pass_the_layers_conformance() {
    fmi_export::conformance::check::<RiseControllerN2>().unwrap();
    fmi_export::conformance::check::<RiseControllerN6>().unwrap();
}

#[test]
fn the_defaults_follow_the_rule() {
    let v = Values::from_start(RiseControllerN6::info());
    let w = n6::vars();
    let r = n6::RefParams::read(&v, &w.reference);
    // Joint i takes the paper's joint ((i - 1) mod 3) + 1.
    assert_eq!(r.amp, [1.0, 0.5, 0.3, 1.0, 0.5, 0.3]);
    assert_eq!(r.omega, [1.0, 2.0, 3.0, 1.0, 2.0, 3.0]);
    let g = n6::GainParams::read(&v, &w.gains);
    assert_eq!((g.alpha, g.k1, g.k_rho), (10.0, [10.0; 6], [120.0; 6]));
    let c = n6::CertParams::read(&v, &w.cert);
    assert_eq!(c.m, cert_defaults_n::n6::M);
    assert_eq!(c.k_g1, cert_defaults_n::n6::K_G1);
    let v = Values::from_start(RiseControllerN2::info());
    let c = n2::CertParams::read(&v, &n2::vars().cert);
    assert_eq!(c.m, cert_defaults_n::n2::M);
    assert_eq!(c.dist_d2, cert_defaults_n::n2::DIST_D2);
}

use fmi_export::VarGroup;

/// The contract's sampled-data law on every joint of a controller of `N` joints, through the
/// export layer, with varying steps: z_k = z_(k-1) + h_(k-1) (K_I s + K3 e + K_rho sign s),
/// u = -K1 s - K2 e - z, each joint with its own gains.
fn law_on_every_joint<M: Model>(n: usize) {
    let info = M::info();
    let vr = |name: String| info.vr(&name).unwrap() as u32;
    let mut c = Instance::<M>::new("c", Box::new(Log::default()), false);
    c.set_integer(&[vr("reference".into())], &[1]); // zero
    // Joint i's gains differ, so a joint reading another's would show.
    for i in 1..=n {
        let x = i as f64;
        c.set_real(
            &[
                vr(format!("K1[{i}]")),
                vr(format!("K2[{i}]")),
                vr(format!("K3[{i}]")),
                vr(format!("K_I[{i}]")),
                vr(format!("K_rho[{i}]")),
            ],
            &[10.0 + x, 5.0 + 2.0 * x, 20.0 + x, 30.0 - x, 100.0 + 7.0 * x],
        );
    }
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), Status::Ok);
    let alpha = 10.0;
    let mut z = vec![0.0; n];
    let (mut h_prev, mut t) = (0.0, 0.0);
    for (k, h) in [1e-3, 2e-3, 5e-4].into_iter().enumerate() {
        let mut q = vec![0.0; n];
        let mut qdot = vec![0.0; n];
        for i in 0..n {
            q[i] = 0.3 - 0.05 * k as f64 + 0.01 * i as f64;
            qdot[i] = -0.2 + 0.01 * k as f64 - 0.03 * i as f64;
            c.set_real(
                &[vr(format!("q[{}]", i + 1)), vr(format!("qdot[{}]", i + 1))],
                &[q[i], qdot[i]],
            );
        }
        for i in 0..n {
            let x = (i + 1) as f64;
            let (k1, k2, k3, ki, krho) =
                (10.0 + x, 5.0 + 2.0 * x, 20.0 + x, 30.0 - x, 100.0 + 7.0 * x);
            let s = qdot[i] + alpha * q[i];
            z[i] += h_prev * (ki * s + k3 * q[i] + krho * s.signum());
            let u = -k1 * s - k2 * q[i] - z[i];
            let mut out = [0.0; 2];
            c.get_real(
                &[vr(format!("u[{}]", i + 1)), vr(format!("z[{}]", i + 1))],
                &mut out,
            );
            assert!((out[1] - z[i]).abs() < 1e-12, "z[{}] at sample {k}", i + 1);
            assert!((out[0] - u).abs() < 1e-12, "u[{}] at sample {k}", i + 1);
        }
        assert_eq!(c.do_step(t, h), Status::Ok);
        t += h;
        h_prev = h;
    }
}

#[test]
fn the_law_runs_on_every_joint() {
    law_on_every_joint::<RiseControllerN2>(2);
    law_on_every_joint::<RiseControllerN6>(6);
}

#[test]
fn the_certificate_warning_evaluates_n_joints() {
    // The paper's gains against the default PendulumChain_n6 (k_g1 = 145.5 over the whole
    // torus): K_I = 30 < k_g1, so (45) fails, and the message names the n = 6 plant.
    let v = Values::from_start(RiseControllerN6::info());
    let w = fmu_controller::certificate_warnings_n::<6>(&v);
    let w45 = w
        .iter()
        .find(|m| m.contains("condition (45)"))
        .unwrap_or_else(|| panic!("{w:?}"));
    assert!(
        w45.contains("default plant PendulumChain_n6") && w45.contains("k_g1 = 145.5213"),
        "{w45}"
    );
    // Sliding mode is not covered by Proposition 1: no warning.
    let mut v = Values::from_start(RiseControllerN2::info());
    let law = RiseControllerN2::info().vr("law").unwrap();
    v.set(law, 2.0);
    assert!(fmu_controller::certificate_warnings_n::<2>(&v).is_empty());
    // strict_certificate refuses the paper's gains for n = 2 as well.
    let log = Log::default();
    let mut c = Instance::<RiseControllerN2>::new("c", Box::new(log.clone()), false);
    let strict = RiseControllerN2::info().vr("strict_certificate").unwrap() as u32;
    c.set_boolean(&[strict], &[1]);
    c.enter_initialization_mode();
    assert_eq!(c.exit_initialization_mode(), Status::Error);
    let last = log.0.lock().unwrap().last().unwrap().clone();
    assert!(last.contains("strict_certificate = true"), "{last}");
}
