//! PendulumChain through the export layer: the layer's conformance checks for every size,
//! n = 3 with Table I against PendulumPlant (trajectory to 1e-13, and the physics bit for
//! bit), energy conservation for n = 2..6, parameter checks naming the variable.

use fmi_export::conformance::MemoryLog as Log;
use fmi_export::{Instance, Model, Status};
use fmu_chain::physics::{ChainParams, q0_table_one};
use fmu_chain::{
    PendulumChainN2, PendulumChainN3, PendulumChainN4, PendulumChainN5, PendulumChainN6,
};
use fmu_plant::PendulumPlant;
use fmu_plant::physics::PlantParams;

#[test]
fn every_size_passes_the_layers_conformance_checks() {
    fmi_export::conformance::check::<PendulumChainN2>().unwrap();
    fmi_export::conformance::check::<PendulumChainN3>().unwrap();
    fmi_export::conformance::check::<PendulumChainN4>().unwrap();
    fmi_export::conformance::check::<PendulumChainN5>().unwrap();
    fmi_export::conformance::check::<PendulumChainN6>().unwrap();
    fmi_export::conformance::check::<fmu_chain::PendulumChainN10>().unwrap();
    fmi_export::conformance::check::<fmu_chain::PendulumChain>().unwrap();
}

#[test]
fn the_structural_chain_passes_the_layers_structural_checks() {
    fmi_export::conformance::check_structural::<fmu_chain::PendulumChain>().unwrap();
    // Model Exchange: 2n continuous states at every size.
    for n in 2..=10u64 {
        let mut i = fmi_export::Instance::<fmu_chain::PendulumChain>::with_interface(
            "me",
            Box::new(Log::default()),
            false,
            fmi_export::Interface::ModelExchange,
            fmi_export::Version::Fmi3,
        );
        let vr = fmi_export::STRUCTURAL_VR;
        assert_eq!(i.set_structural("fmi3SetUInt64", &[vr], &[n]), Status::Ok);
        assert_eq!(i.n_states() as u64, 2 * n);
    }
}

fn vr<M: Model>(name: &str) -> u32 {
    M::info()
        .vr(name)
        .unwrap_or_else(|| panic!("{} has no {name}", M::info().model_identifier)) as u32
}

fn vrs<M: Model>(base: &str, n: usize) -> Vec<u32> {
    (1..=n).map(|i| vr::<M>(&format!("{base}[{i}]"))).collect()
}

/// An initialised instance with the `(name, value)` settings applied before initialisation.
fn start<M: Model>(settings: &[(String, f64)]) -> Instance<M> {
    let mut p = Instance::<M>::new("p", Box::new(Log::default()), false);
    for (name, x) in settings {
        assert_eq!(p.set_real(&[vr::<M>(name)], &[*x]), Status::Ok, "{name}");
    }
    p.enter_initialization_mode();
    assert_eq!(p.exit_initialization_mode(), Status::Ok);
    p
}

/// `(q, qdot, d, E)` at every communication point of `steps` steps of `h` with the input
/// `u(t, q, qdot)`; `n` joints.
#[allow(clippy::type_complexity)]
fn run<M: Model>(
    p: &mut Instance<M>,
    n: usize,
    steps: u32,
    h: f64,
    u: impl Fn(f64, &[f64], &[f64]) -> Vec<f64>,
) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>, f64)> {
    let (u_vr, q_vr, qdot_vr, d_vr) = (
        vrs::<M>("u", n),
        vrs::<M>("q", n),
        vrs::<M>("qdot", n),
        vrs::<M>("d", n),
    );
    let e_vr = [vr::<M>("E")];
    let read = |p: &mut Instance<M>| {
        let (mut q, mut qdot, mut d, mut e) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], [0.0]);
        p.get_real(&q_vr, &mut q);
        p.get_real(&qdot_vr, &mut qdot);
        p.get_real(&d_vr, &mut d);
        p.get_real(&e_vr, &mut e);
        (q, qdot, d, e[0])
    };
    let mut out = vec![read(p)];
    for k in 0..steps {
        let t = f64::from(k) * h;
        let (q, qdot) = (&out[out.len() - 1].0, &out[out.len() - 1].1);
        let input = u(t, q, qdot);
        assert_eq!(p.set_real(&u_vr, &input), Status::Ok);
        assert_eq!(p.do_step(t, h), Status::Ok, "step at t = {t}");
        out.push(read(p));
    }
    out
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The paper's set-up (disturbances on, q0 = (0.6, 0.4, −0.2)), 20 s of 1 ms steps, with
/// `u` applied to both.
fn compare_with_the_plant(u: impl Fn(f64, &[f64], &[f64]) -> Vec<f64> + Copy, d_ext: [f64; 3]) {
    let settings: Vec<(String, f64)> = (0..3)
        .map(|i| (format!("d_ext[{}]", i + 1), d_ext[i]))
        .collect();
    let mut plant = start::<PendulumPlant>(&settings);
    let mut chain = start::<PendulumChainN3>(&settings);
    let a = run(&mut plant, 3, 20_000, 1e-3, u);
    let b = run(&mut chain, 3, 20_000, 1e-3, u);
    let mut worst: f64 = 0.0;
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        let diff = max_diff(&x.0, &y.0)
            .max(max_diff(&x.1, &y.1))
            .max(max_diff(&x.2, &y.2))
            .max((x.3 - y.3).abs());
        assert!(diff <= 1e-13, "step {k}: chain - plant = {diff:e}");
        worst = worst.max(diff);
    }
    println!("largest |chain - plant| over 20 s: {worst:e}");
    // A meaningful run: the pendulums moved.
    assert!(a.iter().any(|x| x.0[0].abs() > 0.1) && a.iter().any(|x| x.1[2].abs() > 0.1));
}

#[test]
fn n3_with_table_one_is_the_plant_open_loop() {
    compare_with_the_plant(|_, _, _| vec![0.0; 3], [0.0; 3]);
}

#[test]
fn n3_with_table_one_is_the_plant_under_feedback_and_d_ext() {
    // A state feedback that makes the trajectory sensitive to every bit, as the plant's digest.
    compare_with_the_plant(
        |t, q, qdot| {
            (0..3)
                .map(|i| -10.0 * (qdot[i] + 10.0 * q[i]) + (3.0 * t).sin())
                .collect()
        },
        [0.1, -0.2, 0.05],
    );
}

#[test]
fn n3_physics_is_the_plants_bit_for_bit() {
    let varied = PlantParams {
        m: [0.15, 0.25, 0.12],
        l_l1: 0.3,
        l_r3: 0.2,
        x_r: 1.3,
        k_l: 12.0,
        ..PlantParams::default()
    };
    for p in [PlantParams::default(), varied] {
        let c = ChainParams::from_plant(&p).prepare();
        assert_eq!(c.params().to_plant().as_ref(), Some(&p));
        for q in [
            [0.0; 3],
            [0.3, -1.1, 2.0],
            [-1.5, 1.5, -1.5],
            [2.9, 0.2, -0.7],
        ] {
            assert_eq!(c.potential(&q).to_bits(), p.potential(&q).to_bits());
            assert_eq!(c.gravity(&q), p.gravity(&q).to_vec());
            let g = p.gravity_jacobian(&q);
            assert_eq!(c.gravity_jacobian(&q), g.map(|r| r.to_vec()).to_vec());
            let t = p.gravity_hessian(&q);
            let mut flat = vec![0.0; 27];
            c.gravity_hessian_into(&q, &mut flat);
            for i in 0..3 {
                for j in 0..3 {
                    for k in 0..3 {
                        assert_eq!(flat[(i * 3 + j) * 3 + k].to_bits(), t[i][j][k].to_bits());
                    }
                }
            }
            let qdot = [0.7, -0.2, 1.3];
            assert_eq!(c.energy(&q, &qdot).to_bits(), p.energy(&q, &qdot).to_bits());
        }
    }
}

#[test]
fn default_rule_for_other_sizes() {
    let p = PlantParams::default();
    assert_eq!(
        ChainParams::table_one(3),
        ChainParams::from_plant(&p),
        "n = 3 is Table I"
    );
    let c = ChainParams::table_one(6);
    assert_eq!(c.m, vec![0.1, 0.2, 0.3, 0.1, 0.2, 0.3]);
    assert_eq!(c.k_s.len(), 5);
    assert_eq!(c.l_s1, vec![p.l_l1, p.l_r2, p.l_l1, p.l_r2, p.l_l1]);
    assert_eq!(q0_table_one(2), vec![0.6, 0.4]);
    assert_eq!(c.validate(), Ok(()));
    // The FMU's start values are that rule.
    let info = PendulumChainN6::info();
    let start = |name: &str| {
        info.variables[info.vr(name).unwrap()]
            .start
            .expect("a start value")
    };
    assert_eq!(start("m[4]"), 0.1);
    assert_eq!(start("m0[6]"), 0.8);
    assert_eq!(start("q0[5]"), 0.4);
    assert_eq!(start("dist_amp[6]"), 8.0);
    assert_eq!(start("dist_phase[5]"), 0.1);
    assert_eq!(start("k_s[5]"), 20.0);
}

#[test]
fn every_parameter_of_the_table_is_a_chain_parameter_by_name() {
    // The FMU's parameter names and ChainParams::set_by_name agree (the certificate uses it).
    let info = PendulumChainN6::info();
    let mut seen = 0;
    for v in &info.variables {
        let base = v.name.split('[').next().unwrap();
        // Inputs, outputs and Model Exchange's derivatives (der(qdot[i])) are no parameters.
        if v.causality != fmi_export::Causality::Parameter
            || matches!(base, "q0" | "qdot0")
            || base.starts_with("dist_")
            || base == "tolerance"
        {
            continue;
        }
        let mut c = ChainParams::table_one(6);
        assert!(c.set_by_name(&v.name, 0.123), "{}", v.name);
        assert_ne!(c, ChainParams::table_one(6), "{}", v.name);
        seen += 1;
    }
    assert_eq!(seen, 5 * 6 + 5 * 5 + 1);
    let mut c = ChainParams::table_one(6);
    assert!(!c.set_by_name("k_s[6]", 1.0) && !c.set_by_name("m[7]", 1.0));
    assert!(!c.set_by_name("m[0]", 1.0) && !c.set_by_name("k_L", 1.0));
}

/// E over 10 s (1000 steps of 10 ms, tolerance 1e-12) with u = 0, no disturbance, friction
/// `d` on every joint.
fn energy<M: Model>(n: usize, d: f64) -> Vec<f64> {
    let mut s: Vec<(String, f64)> = vec![("tolerance".into(), 1e-12)];
    for i in 1..=n {
        s.push((format!("D[{i}]"), d));
        s.push((format!("dist_amp[{i}]"), 0.0));
    }
    let mut p = start::<M>(&s);
    run(&mut p, n, 1000, 1e-2, |_, _, _| vec![0.0; n])
        .into_iter()
        .map(|x| x.3)
        .collect()
}

fn conserved<M: Model>(n: usize) {
    let e = energy::<M>(n, 0.0);
    let drift = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max);
    println!("n = {n}: E = {}, drift {drift:e}", e[0]);
    assert!(drift <= 1e-8 * e[0].abs(), "n = {n}: drift {drift:e}");
    let lossy = energy::<M>(n, 0.05);
    let loss = lossy[0] - lossy[lossy.len() - 1];
    assert!(
        loss > 1e-3 * lossy[0].abs(),
        "n = {n}: E fell by {loss:e} only"
    );
    for w in lossy.windows(2) {
        assert!(w[1] <= w[0] + 1e-9, "n = {n}: E rose with friction: {w:?}");
    }
}

#[test]
fn energy_is_conserved_without_friction_for_n_2_to_6() {
    conserved::<PendulumChainN2>(2);
    conserved::<PendulumChainN3>(3);
    conserved::<PendulumChainN4>(4);
    conserved::<PendulumChainN5>(5);
    conserved::<PendulumChainN6>(6);
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    for (name, value, expect) in [
        ("m[6]", -1.0, "m[6]"),
        ("l[2]", 0.0, "l[2]"),
        ("D[5]", f64::NAN, "D[5]"),
        ("k_s[4]", -1.0, "k_s[4]"),
        ("x_s[3]", 0.5, "x_s[3]"),
        ("l_s0[5]", 0.0, "l_s0[5]"),
        ("g", f64::INFINITY, "g"),
        ("dist_omega[6]", f64::NAN, "dist_omega[6]"),
    ] {
        let log = Log::default();
        let mut p = Instance::<PendulumChainN6>::new("p", Box::new(log.clone()), false);
        assert_eq!(
            p.set_real(&[vr::<PendulumChainN6>(name)], &[value]),
            Status::Ok
        );
        p.enter_initialization_mode();
        assert_eq!(p.exit_initialization_mode(), Status::Error, "{name}");
        let last = log.last();
        assert!(last.contains(expect), "{name}: {last}");
    }
}

#[test]
fn descriptions_declare_feedthrough_of_d_only() {
    let md = PendulumChainN6::info().model_description();
    assert_eq!(md.validate(), Vec::<String>::new());
    assert_eq!(
        md.co_simulation.as_ref().unwrap().model_identifier,
        "PendulumChain_n6"
    );
    for o in &md.model_structure.outputs {
        let name = &PendulumChainN6::info().variables[o.index as usize - 1].name;
        let deps = o.dependencies.clone().unwrap();
        assert_eq!(deps.len(), usize::from(name.starts_with("d[")), "{name}");
    }
}
