//! Issue 19: RISE for n joints through rise-cosim. The scenario arm-tracking on ArmLoop.ssp
//! (TwoLinkArm + RiseController_n2) tracks the arm's reference to below 1e-3 rad (max |e|
//! over the last 5 s, the report's metric), chain6-rise on Chain6Loop.ssp (PendulumChain_n6 +
//! RiseController_n6) stabilises the six pendulums, both systems connect every joint as
//! ClosedLoop.ssp does, and `rise-cosim scenarios` names each scenario's system.

#[path = "support/cli.rs"]
mod cli;
#[path = "support/project_fmus.rs"]
mod project_fmus;

use cli::{code, rise_cosim, stderr, stdout};
use rise_cosim::report::{Table, metrics};

/// `rise-cosim simulate SYSTEM --scenario NAME` into a temporary CSV, read back.
fn simulate(system: &str, scenario: &str) -> Table {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp = project_fmus::system_path(system);
    let csv = dir.path().join(format!("{scenario}.csv"));
    let o = rise_cosim(
        &[
            "simulate",
            ssp.to_str().unwrap(),
            "--scenario",
            scenario,
            "--output",
            csv.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{scenario}:\n{}", stderr(&o));
    Table::read_csv(&csv).expect("the CSV")
}

#[test]
fn arm_tracking_tracks_the_arms_reference_below_1e_3_rad() {
    let table = simulate("ArmLoop", "arm-tracking");
    let m = metrics(&table, "arm-tracking").expect("metrics");
    assert_eq!(m.joints, [1, 2]);
    assert_eq!(m.error_source, "controller.e");
    let worst = m.max_abs_error_final();
    eprintln!("arm-tracking: max |e| over the last 5 s = {worst:e} rad");
    assert!(
        worst < 1e-3,
        "arm-tracking: max |e| over the last 5 s = {worst}"
    );
    // The reference is the controller's default for two joints, (sin t, 0.5 sin 2t): e is
    // q - q_d with q_d computed here.
    let t = table.time();
    let (q1, q2) = (
        table.column("plant.q[1]").unwrap(),
        table.column("plant.q[2]").unwrap(),
    );
    let (e1, e2) = (
        table.column("controller.e[1]").unwrap(),
        table.column("controller.e[2]").unwrap(),
    );
    for k in (0..t.len()).step_by(997) {
        assert!(
            (e1[k] - (q1[k] - t[k].sin())).abs() < 1e-14,
            "e[1] at {}",
            t[k]
        );
        assert!(
            (e2[k] - (q2[k] - 0.5 * (2.0 * t[k]).sin())).abs() < 1e-14,
            "e[2] at {}",
            t[k]
        );
    }
    // It starts off the reference (q0 = 0.6, 0.4): the error is the controller's doing.
    assert_eq!((q1[0], q2[0]), (0.6, 0.4));
    assert_eq!(t.last().copied(), Some(20.0));
}

#[test]
fn chain6_rise_stabilises_six_pendulums() {
    let table = simulate("Chain6Loop", "chain6-rise");
    let m = metrics(&table, "chain6-rise").expect("metrics");
    assert_eq!(m.joints, [1, 2, 3, 4, 5, 6]);
    let worst = m.max_abs_error_final();
    eprintln!("chain6-rise: max |q| over the last 5 s = {worst:e} rad");
    assert!(
        worst < CHAIN6_BOUND,
        "chain6-rise: max |q| over the last 5 s = {worst}"
    );
    let q1 = table.column("plant.q[1]").unwrap();
    assert_eq!(q1[0], 0.6, "the chain starts at Table I's q0, cycled");
}

/// chain6-rise reaches 5.88e-5 rad (measured; the paper's three pendulums under fig2-rise
/// reach 5.90e-5): RISE holds six pendulums as well as three, within 1e-4 rad.
const CHAIN6_BOUND: f64 = 1e-4;

#[test]
fn scenarios_names_the_systems() {
    let o = rise_cosim(&["scenarios"], &std::env::temp_dir());
    assert_eq!(code(&o), 0);
    let text = stdout(&o);
    for (name, system) in [
        ("fig4-tracking", "ClosedLoop.ssp"),
        ("arm-tracking", "ArmLoop.ssp"),
        ("chain6-rise", "Chain6Loop.ssp"),
    ] {
        let block = text
            .split("\n\n")
            .find(|b| b.starts_with(name))
            .unwrap_or_else(|| panic!("no {name} in:\n{text}"));
        assert!(
            block.contains(&format!("    system: {system}\n")),
            "{block}"
        );
    }
}

#[test]
fn the_systems_connect_every_joint() {
    for (system, plant, controller, n) in [
        ("ArmLoop", "TwoLinkArm", "RiseController_n2", 2),
        ("Chain6Loop", "PendulumChain_n6", "RiseController_n6", 6),
    ] {
        let path = project_fmus::system_path(system);
        let file = std::fs::File::open(&path).expect("the SSP");
        let mut zip = zip::ZipArchive::new(file).expect("a zip");
        let mut ssd = String::new();
        std::io::Read::read_to_string(
            &mut zip.by_name("SystemStructure.ssd").expect("its SSD"),
            &mut ssd,
        )
        .unwrap();
        assert!(
            ssd.contains(&format!("source=\"resources/{plant}.fmu\"")),
            "{system}"
        );
        assert!(
            ssd.contains(&format!("source=\"resources/{controller}.fmu\"")),
            "{system}"
        );
        for i in 1..=n {
            for (from, fv, to, tv) in [
                ("plant", "q", "controller", "q"),
                ("plant", "qdot", "controller", "qdot"),
                ("controller", "u", "plant", "u"),
            ] {
                let c = format!(
                    "<ssd:Connection startElement=\"{from}\" startConnector=\"{fv}[{i}]\" endElement=\"{to}\" endConnector=\"{tv}[{i}]\"/>"
                );
                assert!(ssd.contains(&c), "{system}: no {c}");
            }
        }
        assert_eq!(ssd.matches("<ssd:Connection ").count(), 3 * n, "{system}");
        assert!(zip.by_name(&format!("resources/{controller}.fmu")).is_ok());
    }
}
