//! The `rise-cosim` binary end to end: results of the paper's scenario read back from the
//! CSV, exit codes (2 usage, 3 load/validation, 4 simulation), error messages that name
//! what is at fault, `info`, `scenarios`, `report`, and the CSV options.

#[path = "support/project_fmus.rs"]
mod project_fmus;

#[path = "support/cli.rs"]
mod cli;
use cli::{code, rise_cosim, stderr, stdout};
use std::path::{Path, PathBuf};

use std::sync::OnceLock;

use cosim::results::Results;

/// `target/fmu`, every archive rebuilt first if it is missing or stale.
fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        project_fmus::ssp_path();
        project_fmus::fmu_dir()
    })
}

fn ssp() -> PathBuf {
    fmu_dir().join("ClosedLoop.ssp")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

#[test]
fn fig2_rise_through_the_cli_meets_the_contract() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("fig2-rise.csv");
    let o = rise_cosim(
        &[
            "simulate",
            s(&ssp()),
            "--scenario",
            "fig2-rise",
            "--output",
            s(&out),
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let r = Results::read_csv(&out).expect("read the CSV back");
    assert_eq!(
        r.len(),
        20_001,
        "one row per communication point, t = 0 included"
    );
    for (k, t) in r.time().iter().enumerate() {
        assert_eq!(t.to_bits(), (k as f64 * 1e-3).to_bits(), "time of row {k}");
    }
    let mut max_e: f64 = 0.0;
    for i in 1..=3 {
        let e = r.column(&format!("controller.e[{i}]")).expect("e column");
        for (v, t) in e.iter().zip(r.time()) {
            if *t >= 15.0 {
                max_e = max_e.max(v.abs());
            }
        }
    }
    eprintln!("rise-cosim fig2-rise: max|e| over [15, 20] = {max_e:.3e} rad");
    assert!(max_e < 2e-4, "max|e| = {max_e:e}");
    // Default columns: every input and output, plant first (system order).
    let names = r.names();
    assert_eq!(names[0], "plant.u[1]");
    for n in [
        "plant.q[1]",
        "plant.d[3]",
        "controller.q_d[2]",
        "controller.z[3]",
    ] {
        assert!(names.iter().any(|c| c == n), "{n} missing");
    }
    assert_eq!(r.column("plant.q[1]").expect("q")[0], 0.6);
}

#[test]
fn usage_errors_exit_with_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp = ssp();
    let cases: [&[&str]; 9] = [
        &["simulate"],
        &["simulate", s(&ssp), "--no-such-flag"],
        &["simulate", s(&ssp), "--step", "0"],
        &["simulate", s(&ssp), "--step", "-1e-3"],
        &["simulate", s(&ssp), "--stop-time", "soon"],
        &["simulate", s(&ssp), "--algorithm", "newton"],
        // Values that parse but that no system could accept are usage errors too.
        &["simulate", s(&ssp), "--stop-time", "-5"],
        &[
            "simulate",
            s(&ssp),
            "--scenario",
            "fig2-rise",
            "--start-time",
            "30",
        ],
        &["frobnicate"],
    ];
    for args in cases {
        let o = rise_cosim(args, dir.path());
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
    }
    // The message names the flag at fault.
    let o = rise_cosim(&["simulate", s(&ssp), "--stop-time", "-5"], dir.path());
    let e = stderr(&o);
    assert!(
        e.contains("--stop-time: the stop time (-5.0) must be after the start time (0.0)"),
        "{e}"
    );
    assert!(
        std::fs::read_dir(dir.path())
            .expect("read dir")
            .next()
            .is_none(),
        "a usage error wrote a file"
    );
}

#[test]
fn an_unknown_variable_is_named_with_suggestions() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = rise_cosim(
        &["simulate", s(&ssp()), "--set", "controller.K_rh[1]=3"],
        dir.path(),
    );
    assert_eq!(code(&o), 3);
    let e = stderr(&o);
    assert!(e.starts_with("rise-cosim: error: "), "{e}");
    assert!(e.contains("`K_rh[1]`") && e.contains("`K_rho[1]`"), "{e}");
    let o = rise_cosim(
        &["simulate", s(&ssp()), "--set", "ctrl.alpha=3"],
        dir.path(),
    );
    assert_eq!(code(&o), 3);
    let e = stderr(&o);
    assert!(
        e.contains("`ctrl`") && e.contains("plant, controller"),
        "{e}"
    );
    let o = rise_cosim(
        &["simulate", s(&ssp()), "--set", "controller.law=Fuzzy"],
        dir.path(),
    );
    assert_eq!(code(&o), 3);
    assert!(stderr(&o).contains("SlidingMode"), "{}", stderr(&o));
}

#[test]
fn an_unknown_scenario_lists_the_four() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = rise_cosim(&["simulate", s(&ssp()), "--scenario", "fig9"], dir.path());
    assert_eq!(code(&o), 3);
    let e = stderr(&o);
    assert!(e.contains("`fig9`"), "{e}");
    for name in ["fig2-rise", "fig2-pid", "fig3-smc", "fig4-tracking"] {
        assert!(e.contains(name), "{name} not listed: {e}");
    }
}

#[test]
fn a_missing_or_wrong_file_is_a_load_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = rise_cosim(&["simulate", "no/such/system.ssp"], dir.path());
    assert_eq!(code(&o), 3);
    assert!(stderr(&o).contains("no/such/system.ssp"), "{}", stderr(&o));
    std::fs::write(dir.path().join("notes.txt"), "hello").expect("write");
    let o = rise_cosim(&["simulate", "notes.txt"], dir.path());
    assert_eq!(code(&o), 3);
    assert!(
        stderr(&o).contains("notes.txt: expected an FMU"),
        "{}",
        stderr(&o)
    );
    std::fs::write(dir.path().join("broken.ssp"), "not a zip").expect("write");
    let o = rise_cosim(&["simulate", "broken.ssp"], dir.path());
    assert_eq!(code(&o), 3);
    assert!(
        stderr(&o).contains("broken.ssp is not a zip archive"),
        "{}",
        stderr(&o)
    );
    std::fs::write(
        dir.path().join("bad.ssd"),
        "<ssd:SystemStructureDescription>\n<oops>",
    )
    .expect("write");
    let o = rise_cosim(&["simulate", "bad.ssd"], dir.path());
    assert_eq!(code(&o), 3);
    assert!(stderr(&o).contains("bad.ssd:"), "{}", stderr(&o));
}

#[test]
fn an_fmu_failure_exits_with_4_and_keeps_the_rows() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plant = fmu_dir().join("PendulumPlant.fmu");
    let out = dir.path().join("fail.csv");
    let o = rise_cosim(
        &[
            "simulate",
            s(&plant),
            "--stop-time",
            "1",
            "--set",
            "PendulumPlant.u[1]=1e8",
            "-o",
            s(&out),
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 4, "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("simulation failed at t = ")
            && e.contains("fmi2DoStep")
            && e.contains("PendulumPlant"),
        "{e}"
    );
    let r = Results::read_csv(&out).expect("the rows before the failure");
    // Deterministic: the integrator gives up in the step from t = 0.108 s (109 rows kept).
    assert_eq!(r.len(), 109, "{} rows", r.len());
    assert!(
        e.contains(&format!("the {} rows up to t = ", r.len())),
        "{e}"
    );
    // A parameter the FMU refuses at initialisation is a simulation failure too.
    let o = rise_cosim(
        &[
            "simulate",
            s(&plant),
            "--set",
            "PendulumPlant.m[2]=-1",
            "-o",
            s(&out),
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 4);
    assert!(stderr(&o).contains("m[2]"), "{}", stderr(&o));
}

/// A bad controller parameter is blamed on the controller and the parameter, though the
/// master reads the controller's outputs in Initialization Mode before its checks at
/// fmi2ExitInitializationMode (it was reported as the plant's "u[1] = NaN is not finite").
#[test]
fn a_bad_parameter_is_blamed_on_its_instance_before_initialisation_ends() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("bad.csv");
    for setting in ["controller.alpha=nan", "controller.K1[2]=-3"] {
        let o = rise_cosim(
            &[
                "simulate",
                s(&ssp()),
                "--stop-time",
                "0.01",
                "--set",
                setting,
                "-o",
                s(&out),
            ],
            dir.path(),
        );
        assert_eq!(code(&o), 4, "{}", stderr(&o));
        let e = stderr(&o);
        let name = setting["controller.".len()..].split('=').next().unwrap();
        assert!(
            e.contains("instance `controller`") && e.contains(&format!("{name} = ")),
            "{setting}: {e}"
        );
        assert!(!e.contains("instance `plant`"), "{setting}: {e}");
    }
}

#[test]
fn an_algebraic_loop_is_refused_by_gauss_seidel() {
    let dir = tempfile::tempdir().expect("tempdir");
    for f in ["PendulumPlant.fmu", "RiseController.fmu"] {
        std::fs::copy(fmu_dir().join(f), dir.path().join(f)).expect("copy");
    }
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="Loop">
  <ssd:System name="Loop">
    <ssd:Elements>
      <ssd:Component name="plant" source="PendulumPlant.fmu"/>
      <ssd:Component name="controller" source="RiseController.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="controller" startConnector="u[1]" endElement="plant" endConnector="d_ext[1]"/>
      <ssd:Connection startElement="plant" startConnector="d[1]" endElement="controller" endConnector="q[1]"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;
    std::fs::write(dir.path().join("loop.ssd"), ssd).expect("write");
    let o = rise_cosim(&["simulate", "loop.ssd", "--stop-time", "0.01"], dir.path());
    assert_eq!(code(&o), 3);
    let e = stderr(&o);
    assert!(
        e.contains("algebraic loop")
            && e.contains("controller.u[1] → plant.d_ext[1]")
            && e.contains("plant.d[1] → controller.q[1]"),
        "{e}"
    );
    let o = rise_cosim(&["info", "loop.ssd"], dir.path());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("Algebraic loop"), "{}", stdout(&o));
}

#[test]
fn info_shows_units_capabilities_and_the_system() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = rise_cosim(
        &["info", s(&fmu_dir().join("PendulumPlant.fmu"))],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "modelName: PendulumPlant",
        "canGetAndSetFMUstate: true",
        "canHandleVariableCommunicationStepSize: true",
        "N.m",
        "rad/s",
        "DefaultExperiment: startTime=0 stopTime=20",
        "d_ext[1]",
    ] {
        assert!(text.contains(needle), "`{needle}` missing:\n{text}");
    }
    let o = rise_cosim(
        &["info", s(&fmu_dir().join("RiseController.fmu"))],
        dir.path(),
    );
    let text = stdout(&o);
    assert!(
        text.contains("Enumeration Law (RISE|SlidingMode)"),
        "{text}"
    );
    assert!(text.contains("1 (RISE)"), "{text}");
    let o = rise_cosim(&["info", s(&ssp())], dir.path());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "System `ClosedLoop`",
        "plant.q[1] → controller.q[1]",
        "controller.u[3] → plant.u[3]",
        "Component `controller`",
        "1: controller.u[1] → plant.u[1]",
    ] {
        assert!(text.contains(needle), "`{needle}` missing:\n{text}");
    }
}

#[test]
fn scenarios_lists_the_four() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = rise_cosim(&["scenarios"], dir.path());
    assert_eq!(code(&o), 0);
    let text = stdout(&o);
    for needle in [
        "fig2-rise",
        "fig2-pid",
        "fig3-smc",
        "fig4-tracking",
        "controller.law=SlidingMode",
        "controller.reference=sinusoid",
        "controller.K_rho[3]=120",
    ] {
        assert!(text.contains(needle), "`{needle}` missing:\n{text}");
    }
}

#[test]
fn columns_default_output_and_short_last_step() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plant = dir.path().join("PendulumPlant.fmu");
    std::fs::copy(fmu_dir().join("PendulumPlant.fmu"), &plant).expect("copy");
    // No --output: <stem>.csv in the current folder.
    let o = rise_cosim(
        &[
            "simulate",
            "PendulumPlant.fmu",
            "--stop-time",
            "0.0105",
            "--step",
            "0.001",
            "--columns",
            "PendulumPlant.q[2],PendulumPlant.u[1]",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let r = Results::read_csv(dir.path().join("PendulumPlant.csv")).expect("default output");
    assert_eq!(r.names(), ["PendulumPlant.q[2]", "PendulumPlant.u[1]"]);
    assert_eq!(r.len(), 12);
    assert_eq!(r.time()[11], 0.0105, "the last point is the stop time");
    assert_eq!(r.time()[10].to_bits(), (10.0f64 * 0.001).to_bits());
    let o = rise_cosim(
        &[
            "simulate",
            "PendulumPlant.fmu",
            "--columns",
            "PendulumPlant.qq",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 3);
    assert!(
        stderr(&o).contains("--columns PendulumPlant.qq"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn log_fmi_calls_traces_the_calls() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = rise_cosim(
        &[
            "simulate",
            s(&ssp()),
            "--stop-time",
            "0.002",
            "--log-fmi-calls",
            "-o",
            "trace.csv",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let e = stderr(&o);
    for needle in [
        "[plant] fmi2SetupExperiment",
        "[controller] fmi2EnterInitializationMode()",
        "[plant] fmi2DoStep(currentCommunicationPoint=0.001",
        "[controller] fmi2SetReal(",
        "[plant] fmi2Terminate() -> fmi2OK",
        "[controller] fmi2ExitInitializationMode() -> fmi2OK",
        "[plant] fmi2GetReal(vr=[",
    ] {
        assert!(e.contains(needle), "`{needle}` missing:\n{e}");
    }
}

#[test]
fn jacobi_and_report_run_from_the_cli() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("fig2-rise.csv");
    let o = rise_cosim(
        &[
            "simulate",
            s(&ssp()),
            "--scenario",
            "fig2-rise",
            "--stop-time",
            "12",
            "--algorithm",
            "jacobi",
            "-o",
            s(&out),
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("(jacobi)"), "{}", stderr(&o));
    let o = rise_cosim(&["report", s(&out)], dir.path());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stdout(&o).contains("fig2-rise"), "{}", stdout(&o));
}

#[test]
fn parameters_file_is_applied_after_the_scenario_and_before_set() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssv = dir.path().join("gains.ssv");
    std::fs::write(
        &ssv,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="gains">
  <ssv:Parameters>
    <ssv:Parameter name="K_rho[1]"><ssv:Real value="7"/></ssv:Parameter>
    <ssv:Parameter name="K_rho[2]"><ssv:Real value="8"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#,
    )
    .unwrap();
    let csv = dir.path().join("out.csv");
    let spec = format!("controller={}", s(&ssv));
    let o = rise_cosim(
        &[
            "simulate",
            s(&ssp()),
            "--scenario",
            "fig2-rise",
            "--parameters",
            &spec,
            "--set",
            "controller.K_rho[2]=9",
            "--stop-time",
            "0.01",
            "--columns",
            "controller.z[1],controller.z[2],controller.z[3]",
            "-o",
            s(&csv),
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // Read the gains back through the log of FMI calls would be indirect; instead check
    // the effect on z after one step: z_1 = h (K_I s + K3 e + K_rho sign s), so the runs
    // with different K_rho differ exactly by h * dK_rho * sign(s).
    let with = Results::read_csv(&csv).expect("csv");
    let o = rise_cosim(
        &[
            "simulate",
            s(&ssp()),
            "--scenario",
            "fig2-rise",
            "--stop-time",
            "0.01",
            "--columns",
            "controller.z[1],controller.z[2],controller.z[3]",
            "-o",
            s(&dir.path().join("base.csv")),
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let base = Results::read_csv(dir.path().join("base.csv")).expect("csv");
    let z = |r: &Results, i: usize| r.column(&format!("controller.z[{i}]")).expect("z")[1];
    let h = 1e-3;
    // q0 = (0.6, 0.4, -0.2), qdot0 = 0: s(0) has the sign of q0, same in both runs at t_1.
    assert!(
        (z(&with, 1) - z(&base, 1) - h * (7.0 - 50.0)).abs() < 1e-12,
        "K_rho[1] from the .ssv"
    );
    assert!(
        (z(&with, 2) - z(&base, 2) - h * (9.0 - 50.0)).abs() < 1e-12,
        "--set wins over the .ssv"
    );
    assert_eq!(z(&with, 3), z(&base, 3), "joint 3 untouched");

    let o = rise_cosim(
        &[
            "simulate",
            s(&ssp()),
            "--parameters",
            &format!("plant={}", s(&ssv)),
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 3);
    assert!(stderr(&o).contains("K_rho[1]"), "{}", stderr(&o));
}

/// The SSP's components, stored in it by fmu-pack, are read in place: a run with an empty
/// cache writes no `.fmu` file into it, and `rise-cosim cache` names each component's
/// folder as coming from inside the SSP (not "no longer there"). A second run finds them
/// all again and gives the same CSV.
#[test]
fn an_ssps_components_are_read_in_place_not_copied_into_the_cache() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_rise-cosim"))
            .args(args)
            .env("COSIM_CACHE_DIR", &cache)
            .current_dir(dir.path())
            .output()
            .expect("run rise-cosim")
    };
    let ssp = ssp();
    let sim = |out: &str| {
        let o = run(&["simulate", s(&ssp), "--stop-time", "0.5", "-q", "-o", out]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
    };
    sim("first.csv");
    fn archives_in(dir: &Path, found: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                archives_in(&p, found);
            } else if p.extension().is_some_and(|x| x == "fmu" || x == "ssp") {
                found.push(p);
            }
        }
    }
    let mut found = Vec::new();
    archives_in(&cache, &mut found);
    assert!(
        found.is_empty(),
        "archives copied into the cache: {found:?}"
    );
    let shown = stdout(&run(&["cache"]));
    for component in ["PendulumPlant.fmu", "RiseController.fmu"] {
        let from = format!("ClosedLoop.ssp/resources/{component} (extracted ");
        assert!(shown.contains(&from), "{from} in:\n{shown}");
    }
    assert!(!shown.contains("no longer there"), "{shown}");
    sim("second.csv");
    assert_eq!(
        std::fs::read(dir.path().join("first.csv")).unwrap(),
        std::fs::read(dir.path().join("second.csv")).unwrap()
    );
}
