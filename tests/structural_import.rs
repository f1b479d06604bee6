//! Issue 19: rise-cosim runs the structural FMI 3.0 FMUs at the n a system gives them. The
//! SSP 2.0 systems fmi3/Chain6Loop.ssp and fmi3/ArmLoop.ssp (the structural PendulumChain and
//! RiseController with `n` bound in the SSP) give the FMI 2.0 systems' CSVs byte for byte;
//! `--set plant.n=4 --set controller.n=4` resizes the loop (4-element columns, 8 ME states)
//! and RISE stabilises it (in process and `--isolate` alike); a mismatch of n between the two
//! is refused naming the connection, a size the FMU does not have is the FMU's refusal naming
//! the instance and `n`; an FMU state taken at n = 6 restores bit for bit.

#[path = "support/cli.rs"]
mod cli;
#[path = "support/project_fmus.rs"]
mod project_fmus;

use std::path::Path;

use cli::{code, rise_cosim, stderr};
use rise_cosim::report::Table;

/// `rise-cosim simulate SYSTEM -o CSV ARGS`: the exit code, the CSV's bytes and stderr.
fn run(system: &Path, dir: &Path, name: &str, args: &[&str]) -> (i32, Vec<u8>, String) {
    let csv = dir.join(format!("{name}.csv"));
    let mut all = vec![
        "simulate".to_owned(),
        system.display().to_string(),
        "-q".to_owned(),
        "-o".to_owned(),
        csv.display().to_string(),
    ];
    all.extend(args.iter().map(|s| (*s).to_owned()));
    let o = rise_cosim(&all, dir);
    let bytes = std::fs::read(&csv).unwrap_or_default();
    (code(&o), bytes, stderr(&o))
}

fn ok(system: &Path, dir: &Path, name: &str, args: &[&str]) -> Vec<u8> {
    let (c, bytes, e) = run(system, dir, name, args);
    assert_eq!(c, 0, "{name}: {e}");
    bytes
}

fn header(csv: &[u8]) -> String {
    String::from_utf8_lossy(csv.split(|&b| b == b'\n').next().unwrap_or_default()).into_owned()
}

#[test]
fn the_fmi3_chain6_and_arm_loops_equal_the_fmi2_ones_bit_for_bit() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (system, settings) in [
        (
            "Chain6Loop",
            &["--scenario", "chain6-rise", "--stop-time", "2"][..],
        ),
        (
            "ArmLoop",
            &["--scenario", "arm-tracking", "--stop-time", "2"][..],
        ),
    ] {
        let fmi2 = ok(
            &project_fmus::system_path(system),
            dir.path(),
            &format!("{system}-2"),
            settings,
        );
        let fmi3 = ok(
            &project_fmus::system3_path(system),
            dir.path(),
            &format!("{system}-3"),
            settings,
        );
        assert!(fmi2.len() > 1000, "{system}: {}", header(&fmi2));
        assert!(
            fmi2 == fmi3,
            "{system}: the FMI 3.0 loop differs from the FMI 2.0 one\n{}\n{}",
            header(&fmi2),
            header(&fmi3)
        );
    }
}

#[test]
fn set_n_resizes_the_loop_and_rise_stabilises_four_pendulums() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp = project_fmus::system3_path("Chain6Loop");
    let mut args = vec![
        "--set",
        "plant.n=4",
        "--set",
        "controller.n=4",
        "--set",
        "controller.reference=zero",
        "--set",
        "controller.law=RISE",
    ];
    let gains: Vec<String> = (1..=4)
        .map(|i| format!("controller.K_rho[{i}]=50"))
        .collect();
    for g in &gains {
        args.extend(["--set", g.as_str()]);
    }
    let csv = ok(&ssp, dir.path(), "n4", &args);
    let h = header(&csv);
    assert!(
        h.contains("plant.q[4]") && !h.contains("plant.q[5]") && h.contains("controller.u[4]"),
        "{h}"
    );
    let table = Table::read_csv(&dir.path().join("n4.csv")).expect("the CSV");
    let t = table.time();
    assert_eq!(t.last().copied(), Some(20.0));
    let mut worst: f64 = 0.0;
    for i in 1..=4 {
        let q = table.column(&format!("plant.q[{i}]")).expect("q");
        for (k, &tk) in t.iter().enumerate() {
            if tk >= 15.0 {
                worst = worst.max(q[k].abs());
            }
        }
    }
    eprintln!("n = 4: max |q| over the last 5 s = {worst:e} rad");
    assert!(worst < 1e-3, "n = 4: max |q| over the last 5 s = {worst}");
    // Model Exchange at n = 4: the plant's 2n = 8 states, integrated by the master.
    let me = ok(
        &ssp,
        dir.path(),
        "n4-me",
        &[
            "--set",
            "plant.n=4",
            "--set",
            "controller.n=4",
            "--interface",
            "plant=me",
            "--stop-time",
            "0.05",
        ],
    );
    let h = header(&me);
    assert!(
        h.contains("plant.qdot[4]") && !h.contains("plant.q[5]"),
        "{h}"
    );
    // In worker processes (`--isolate`): the workers size their FMUs the same way.
    let n4 = [
        "--set",
        "plant.n=4",
        "--set",
        "controller.n=4",
        "--stop-time",
        "0.2",
    ];
    let in_process = ok(&ssp, dir.path(), "n4-short", &n4);
    let isolated = ok(
        &ssp,
        dir.path(),
        "n4-isolated",
        &[&n4[..], &["--isolate"]].concat(),
    );
    assert!(in_process == isolated, "--isolate at n = 4 differs");
}

#[test]
fn a_mismatch_of_n_and_a_size_the_fmu_lacks_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp = project_fmus::system3_path("Chain6Loop");
    // The plant at 4, the controller at the SSP's 6.
    let (c, _, e) = run(&ssp, dir.path(), "mismatch", &["--set", "plant.n=4"]);
    assert_eq!(c, 3, "{e}");
    assert!(
        e.contains("plant.q → controller.q")
            && e.contains("`plant.q` has 4 element(s)")
            && e.contains("`controller.q` has 6"),
        "{e}"
    );
    // n = 11: the chain has sizes 2..=10, and says so.
    let (c, _, e) = run(
        &ssp,
        dir.path(),
        "n11",
        &["--set", "plant.n=11", "--set", "controller.n=6"],
    );
    assert_eq!(c, 3, "{e}");
    assert!(
        e.contains("instance `plant`")
            && e.contains("`n` = 11")
            && e.contains("not one of the declared sizes"),
        "{e}"
    );
    // Not a number.
    let (c, _, e) = run(&ssp, dir.path(), "nan", &["--set", "plant.n=six"]);
    assert_eq!(c, 3, "{e}");
    assert!(e.contains("`n` needs a non-negative integer"), "{e}");
}

/// The largest size both structural FMUs declare: a loop of ten pendulums runs (half a
/// second: the chain study of docs/euler-lagrange.md runs them to the end), with ten-element
/// columns, finite values and the controller's torques applied.
#[test]
fn ten_pendulums_run_with_the_controller_at_n_10() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp = project_fmus::system3_path("Chain6Loop");
    let mut args = vec![
        "--set".to_owned(),
        "plant.n=10".to_owned(),
        "--set".to_owned(),
        "controller.n=10".to_owned(),
        "--stop-time".to_owned(),
        "0.5".to_owned(),
    ];
    for v in ["controller.reference=zero", "controller.law=RISE"] {
        args.extend(["--set".to_owned(), v.to_owned()]);
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (c, csv, e) = run(&ssp, dir.path(), "n10", &refs);
    assert_eq!(c, 0, "{e}");
    // The certificate warning points to `gains` for the chain of ten, without the
    // structural settings (`gains` sizes the plant from `--plant`).
    assert!(
        e.contains("`rise-cosim gains --plant PendulumChain_n10 --set controller.reference=zero")
            && !e.contains("--set plant.n=")
            && !e.contains("--set controller.n="),
        "{e}"
    );
    let table = Table::read_csv(&dir.path().join("n10.csv")).expect("the CSV");
    for i in 1..=10 {
        let q = table
            .column(&format!("plant.q[{i}]"))
            .unwrap_or_else(|| panic!("plant.q[{i}] in {}", header(&csv)));
        let u = table
            .column(&format!("controller.u[{i}]"))
            .unwrap_or_else(|| panic!("controller.u[{i}] in {}", header(&csv)));
        assert_eq!(q.len(), 501);
        assert!(q.iter().chain(u).all(|x| x.is_finite()), "joint {i}");
        assert!(u.iter().any(|&x| x != 0.0), "joint {i}: no torque");
    }
    assert!(table.column("plant.q[11]").is_none());
}

#[test]
fn an_fmu_state_at_n_6_restores_bit_for_bit() {
    use cosim::fmi2::null_sink;
    let ssp = project_fmus::system3_path("Chain6Loop");
    let system = cosim::System::load(&ssp).expect("load");
    let plant = &system.components()[0];
    assert_eq!(plant.name, "plant");
    // n from the SSP's binding; n_s = n − 1, which sizes the spring arrays, read back from
    // the FMU (the importer knows no formula).
    assert_eq!(
        plant.fmu.structural_values(),
        [("n".to_owned(), 6), ("n_s".to_owned(), 5)]
    );
    let md = plant.fmu.model_description();
    assert!(md.variable("k_s[5]").is_some() && md.variable("k_s[6]").is_none());
    let q: Vec<u32> = (1..=6)
        .map(|i| {
            md.variable(&format!("q[{i}]"))
                .expect("q[i]")
                .value_reference
        })
        .collect();
    assert!(md.variable("q[7]").is_none());
    let mut inst = plant
        .fmu
        .instantiate3(cosim::Interface::CoSimulation, "plant", false, null_sink())
        .expect("instantiate");
    inst.setup_experiment(None, 0.0, None).expect("setup");
    inst.enter_initialization_mode().expect("enter");
    inst.exit_initialization_mode().expect("exit");
    let h = 1e-3;
    let mut t = 0.0;
    for _ in 0..50 {
        inst.do_step(t, h, true).expect("step");
        t += h;
    }
    let saved = inst.get_fmu_state().expect("get state");
    let (t_saved, mut first, mut again) = (t, vec![0.0; 6], vec![0.0; 6]);
    for _ in 0..50 {
        inst.do_step(t, h, true).expect("step");
        t += h;
    }
    inst.get_real(&q, &mut first).expect("q");
    inst.set_fmu_state(&saved).expect("set state");
    t = t_saved;
    for _ in 0..50 {
        inst.do_step(t, h, true).expect("step");
        t += h;
    }
    inst.get_real(&q, &mut again).expect("q");
    assert_eq!(first, again);
    assert!(
        first.iter().all(|x| x.is_finite() && *x != 0.0),
        "{first:?}"
    );
    // The same system loaded with n = 4 for both: the plant's scalars and its 2n = 8 states.
    let four = |instance: &str| cosim::system::StructuralValue {
        instance: instance.to_owned(),
        variable: "n".to_owned(),
        value: 4,
        origin: "test".to_owned(),
    };
    let system = cosim::System::load_with(&ssp, &[four("plant"), four("controller")])
        .expect("load with n = 4");
    let md = system.components()[0].fmu.model_description();
    assert_eq!(md.model_structure.derivatives.len(), 8);
    assert!(md.variable("q[4]").is_some() && md.variable("q[5]").is_none());
    assert!(
        system
            .bindings()
            .iter()
            .all(|b| system.variable(b.target).name != "n")
    );
}
