//! The master algorithm on the project's closed loop (PendulumPlant ↔ RiseController):
//! bit-for-bit agreement with hand-written loops over `cosim::Fmu`, the Jacobi delay,
//! exact communication points, single-FMU systems, SSD/SSV parameter bindings, connection
//! checks and algebraic-loop detection.

#[path = "support/project_fmus.rs"]
mod project_fmus;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use cosim::fmi2::null_sink;
use cosim::master::{self, Algorithm, Experiment, Master, Options};
use cosim::results::Results;
use cosim::system::System;
use cosim::{Error, Fmu, Instance};
use rise_cosim::{scenarios, settings};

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

fn quiet() -> Options {
    Options {
        log_sink: null_sink(),
        ..Options::default()
    }
}

/// Runs a system in memory with its default columns.
fn run(
    system: &System,
    scenario: Option<&str>,
    sets: &[&str],
    stop: f64,
    step: f64,
    algorithm: Algorithm,
) -> Result<Results, Error> {
    let scenario = scenario.map(|s| scenarios::find(s).expect("a known scenario"));
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let bindings = settings::parameter_bindings(system, scenario, &[], &sets)?;
    let columns = system.default_columns();
    let options = Options {
        algorithm,
        ..quiet()
    };
    let m = Master::new(system, &columns, &options)?;
    let mut results = Results::new(m.columns().to_vec());
    let experiment = Experiment::new(0.0, stop, step)?;
    m.run(&experiment, &bindings, &mut results, &mut |_, _| {})?;
    Ok(results)
}

fn col(r: &Results, name: &str) -> Vec<f64> {
    r.column(name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", r.names()))
}

fn max_abs_in(r: &Results, names: &[&str], from: f64) -> f64 {
    let t = r.time();
    names
        .iter()
        .flat_map(|n| {
            col(r, n)
                .into_iter()
                .zip(t.iter())
                .filter(move |(_, t)| **t >= from - 1e-12)
                .map(|(v, _)| v.abs())
        })
        .fold(0.0, f64::max)
}

const E: [&str; 3] = ["controller.e[1]", "controller.e[2]", "controller.e[3]"];

// ----- a hand-written loop over the two FMUs ----------------------------------------------

struct Side {
    fmu: Fmu,
    inst: Instance,
}

impl Side {
    fn new(path: &Path, name: &str) -> Side {
        let fmu = Fmu::open(path).expect("open FMU");
        let inst = fmu
            .instantiate(name, false, null_sink())
            .expect("instantiate");
        Side { fmu, inst }
    }
    fn vrs(&self, names: &[String]) -> Vec<u32> {
        names
            .iter()
            .map(|n| self.fmu.value_reference(n).expect("variable"))
            .collect()
    }
    /// Sets a Real, or an enumeration by item name.
    fn set(&mut self, name: &str, value: &str) {
        let v = self.fmu.variable(name).expect("variable").clone();
        match &v.kind {
            model_description::VariableKind::Enumeration(e) => {
                let t = self
                    .fmu
                    .model_description()
                    .simple_type(&e.declared_type)
                    .expect("type");
                let model_description::TypeKind::Enumeration(en) = &t.kind else {
                    panic!("not an enumeration type")
                };
                let item = en
                    .items
                    .iter()
                    .find(|i| i.name == value)
                    .expect("item")
                    .value;
                self.inst
                    .set_integer(&[v.value_reference], &[item])
                    .expect("set enum");
            }
            _ => {
                self.inst
                    .set_real(&[v.value_reference], &[value.parse().expect("number")])
                    .expect("set real");
            }
        }
    }
}

fn names(base: &[&str]) -> Vec<String> {
    base.iter()
        .flat_map(|b| (1..=3).map(move |i| format!("{b}[{i}]")))
        .collect()
}

/// Rows of plant q, qdot, d, u and controller u, e, s, z (24 values) at every point.
///
/// `jacobi = false` is the scheme of tests/python/cosim_loop.py exactly (no exchange in
/// initialisation mode; at each point plant q, qdot → controller, controller u → plant).
/// `jacobi = true`: one simultaneous exchange in initialisation mode and at every point
/// (all outputs read, then all inputs set).
fn hand_loop(settings: &[(&str, &str)], stop: f64, h: f64, jacobi: bool) -> Vec<Vec<f64>> {
    let dir = fmu_dir();
    let mut p = Side::new(&dir.join("PendulumPlant.fmu"), "plant");
    let mut c = Side::new(&dir.join("RiseController.fmu"), "controller");
    let n = (stop / h).round() as usize;
    let times: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
    p.inst
        .setup_experiment(None, 0.0, Some(stop))
        .expect("setup");
    c.inst
        .setup_experiment(None, 0.0, Some(stop))
        .expect("setup");
    for (name, value) in settings {
        c.set(name, value);
    }
    let p_meas = p.vrs(&names(&["q", "qdot"]));
    let p_d = p.vrs(&names(&["d"]));
    let p_u = p.vrs(&names(&["u"]));
    let c_meas = c.vrs(&names(&["q", "qdot"]));
    let c_u = c.vrs(&names(&["u"]));
    let c_out = c.vrs(&names(&["u", "e", "s", "z"]));
    let mut meas = [0.0; 6];
    let mut u = [0.0; 3];
    let mut d = [0.0; 3];
    let mut outs = [0.0; 12];
    let mut pu = [0.0; 3];
    // Jacobi: every connected output is read before any input is set.
    let jacobi_exchange = |p: &mut Side, c: &mut Side, meas: &mut [f64; 6], u: &mut [f64; 3]| {
        p.inst.get_real(&p_meas, meas).expect("get");
        c.inst.get_real(&c_u, u).expect("get");
        c.inst.set_real(&c_meas, meas).expect("set");
        p.inst.set_real(&p_u, u).expect("set");
    };
    p.inst.enter_initialization_mode().expect("enter");
    c.inst.enter_initialization_mode().expect("enter");
    if jacobi {
        jacobi_exchange(&mut p, &mut c, &mut meas, &mut u);
    }
    p.inst.exit_initialization_mode().expect("exit");
    c.inst.exit_initialization_mode().expect("exit");
    let mut rows = Vec::with_capacity(n + 1);
    for k in 0..=n {
        if k > 0 {
            let (t, t1) = (times[k - 1], times[k]);
            p.inst.do_step(t, t1 - t, true).expect("plant step");
            c.inst.do_step(t, t1 - t, true).expect("controller step");
        }
        if jacobi {
            jacobi_exchange(&mut p, &mut c, &mut meas, &mut u);
            c.inst.get_real(&c_out, &mut outs).expect("get");
            p.inst.get_real(&p_u, &mut pu).expect("get");
        } else {
            p.inst.get_real(&p_meas, &mut meas).expect("get");
            c.inst.set_real(&c_meas, &meas).expect("set");
            c.inst.get_real(&c_out, &mut outs).expect("get");
            p.inst.set_real(&p_u, &outs[..3]).expect("set");
            pu.copy_from_slice(&outs[..3]);
        }
        p.inst.get_real(&p_meas, &mut meas).expect("get");
        p.inst.get_real(&p_d, &mut d).expect("get");
        let mut row = Vec::with_capacity(24);
        row.extend_from_slice(&meas);
        row.extend_from_slice(&d);
        row.extend_from_slice(&pu);
        row.extend_from_slice(&outs);
        rows.push(row);
    }
    rows
}

fn master_rows(r: &Results) -> Vec<Vec<f64>> {
    let mut cols: Vec<String> = Vec::new();
    for n in ["q", "qdot", "d", "u"] {
        cols.extend((1..=3).map(|i| format!("plant.{n}[{i}]")));
    }
    for n in ["u", "e", "s", "z"] {
        cols.extend((1..=3).map(|i| format!("controller.{n}[{i}]")));
    }
    let data: Vec<Vec<f64>> = cols.iter().map(|c| col(r, c)).collect();
    (0..r.len())
        .map(|k| data.iter().map(|c| c[k]).collect())
        .collect()
}

fn assert_bitwise(a: &[Vec<f64>], b: &[Vec<f64>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: row counts");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        for (j, (u, v)) in x.iter().zip(y).enumerate() {
            assert!(
                u.to_bits() == v.to_bits(),
                "{what}: row {k}, value {j}: {u:e} vs {v:e}"
            );
        }
    }
}

fn settings_of(name: &str) -> Vec<(&'static str, &'static str)> {
    scenarios::find(name)
        .expect("scenario")
        .settings
        .iter()
        .map(|s| {
            let (k, v) = s.split_once('=').expect("setting");
            (
                k.strip_prefix("controller.").expect("controller setting"),
                v,
            )
        })
        .collect()
}

#[test]
fn gauss_seidel_equals_the_reference_loop_bit_for_bit() {
    let system = System::load(ssp()).expect("load ClosedLoop.ssp");
    for scenario in ["fig2-rise", "fig3-smc", "fig4-tracking"] {
        let r = run(
            &system,
            Some(scenario),
            &[],
            3.0,
            1e-3,
            Algorithm::GaussSeidel,
        )
        .expect("master run");
        let reference = hand_loop(&settings_of(scenario), 3.0, 1e-3, false);
        assert_bitwise(&master_rows(&r), &reference, scenario);
        // Feedthrough in the same step: the plant holds exactly what the controller says.
        assert_eq!(col(&r, "plant.u[2]"), col(&r, "controller.u[2]"));
    }
}

#[test]
fn jacobi_equals_a_hand_written_jacobi_loop_and_lags_one_step() {
    let system = System::load(ssp()).expect("load ClosedLoop.ssp");
    let stop = 20.0;
    let jac = run(
        &system,
        Some("fig2-rise"),
        &[],
        stop,
        1e-3,
        Algorithm::Jacobi,
    )
    .expect("jacobi");
    let gs = run(
        &system,
        Some("fig2-rise"),
        &[],
        stop,
        1e-3,
        Algorithm::GaussSeidel,
    )
    .expect("gs");
    let reference = hand_loop(&settings_of("fig2-rise"), stop, 1e-3, true);
    assert_bitwise(&master_rows(&jac), &reference, "jacobi");

    // Row 0 is the same (initial outputs passed across before the first step); from row 1
    // on the plant in Jacobi holds the controller's output computed from the previous
    // sample, so the plant's input differs from the controller's current output.
    let (pu, cu) = (col(&jac, "plant.u[1]"), col(&jac, "controller.u[1]"));
    assert_eq!(pu[0].to_bits(), cu[0].to_bits());
    assert_eq!(pu[0].to_bits(), col(&gs, "plant.u[1]")[0].to_bits());
    let lagging = (1..pu.len()).filter(|&k| pu[k] != cu[k]).count();
    assert!(lagging > pu.len() * 9 / 10, "only {lagging} rows differ");

    // Quantified: the delay perturbs the trajectory by a small amount compared with the
    // initial error (0.6 rad), and stabilisation still holds.
    let mut dq: f64 = 0.0;
    for i in 1..=3 {
        let a = col(&jac, &format!("plant.q[{i}]"));
        let b = col(&gs, &format!("plant.q[{i}]"));
        dq = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(dq, f64::max);
    }
    let e_gs = max_abs_in(&gs, &E, 15.0);
    let e_jac = max_abs_in(&jac, &E, 15.0);
    eprintln!(
        "jacobi vs gauss-seidel, fig2-rise, 20 s: max|q_J - q_GS| = {dq:.3e} rad; \
         max|e| over [15, 20]: GS {e_gs:.3e}, Jacobi {e_jac:.3e}"
    );
    // The runs are deterministic to the bit, so the figures are pinned to 3 digits: the
    // one-step delay moves q by 5.29e-3 rad at most and the final error grows 2.4-fold.
    assert!((5.28e-3..5.29e-3).contains(&dq), "max|Δq| = {dq:e}");
    assert!((5.89e-5..5.90e-5).contains(&e_gs), "GS max|e| = {e_gs:e}");
    assert!(
        (1.43e-4..1.44e-4).contains(&e_jac),
        "Jacobi max|e| = {e_jac:e}"
    );
}

#[test]
fn fig2_rise_and_fig4_errors() {
    let system = System::load(ssp()).expect("load ClosedLoop.ssp");
    let r = run(
        &system,
        Some("fig2-rise"),
        &[],
        20.0,
        1e-3,
        Algorithm::GaussSeidel,
    )
    .expect("run");
    let e2 = max_abs_in(&r, &E, 15.0);
    let r4 = run(
        &system,
        Some("fig4-tracking"),
        &[],
        20.0,
        1e-3,
        Algorithm::GaussSeidel,
    )
    .expect("run");
    let e4 = max_abs_in(&r4, &E, 15.0);
    eprintln!("max|e| over [15, 20]: fig2-rise {e2:.3e} rad, fig4-tracking {e4:.3e} rad");
    assert!(e2 < 2e-4, "fig2-rise max|e| = {e2:e}");
    assert!(e4 < 2e-4, "fig4-tracking max|e| = {e4:e}");
    // The PID (K_rho = 0) leaves a visibly larger error than RISE.
    let rp = run(
        &system,
        Some("fig2-pid"),
        &[],
        20.0,
        1e-3,
        Algorithm::GaussSeidel,
    )
    .expect("run");
    let ep = max_abs_in(&rp, &E, 15.0);
    eprintln!("max|e| over [15, 20]: fig2-pid {ep:.3e} rad");
    assert!(ep > 2.0 * e2, "PID {ep:e} vs RISE {e2:e}");
}

#[test]
fn communication_points_are_k_times_h() {
    let system = System::load(ssp()).expect("load");
    let h = 1e-3;
    let r = run(&system, None, &[], 2.0, h, Algorithm::GaussSeidel).expect("run");
    assert_eq!(r.len(), 2001);
    for (k, t) in r.time().iter().enumerate() {
        assert_eq!(t.to_bits(), (k as f64 * h).to_bits(), "row {k}");
    }
    // Not a multiple: the last step is shorter and ends exactly at the stop time.
    let r = run(&system, None, &[], 0.0105, h, Algorithm::GaussSeidel).expect("run");
    assert_eq!(r.len(), 12);
    assert_eq!(r.time()[10].to_bits(), (10.0f64 * h).to_bits());
    assert_eq!(r.time()[11], 0.0105);
}

#[test]
fn a_single_fmu_is_a_system_named_after_its_model() {
    let plant = fmu_dir().join("PendulumPlant.fmu");
    let system = System::load(&plant).expect("load the plant alone");
    assert_eq!(system.components().len(), 1);
    assert_eq!(system.components()[0].name, "PendulumPlant");
    assert!(system.connections().is_empty());
    let r = run(
        &system,
        None,
        &["PendulumPlant.q0[1]=0.1", "PendulumPlant.u[1]=2"],
        0.5,
        1e-3,
        Algorithm::GaussSeidel,
    )
    .expect("run");
    assert_eq!(col(&r, "PendulumPlant.q[1]")[0], 0.1);
    assert!(col(&r, "PendulumPlant.u[1]").iter().all(|&u| u == 2.0));
    assert!(r.column_index("PendulumPlant.d[3]").is_some());
    // The FMU's own DefaultExperiment is the system's.
    assert_eq!(system.default_stop_time(), Some(20.0));
    assert_eq!(system.default_step_size(), Some(1e-3));
}

// ----- hand-made systems --------------------------------------------------------------------

const HEADER: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="Hand"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="Hand">"#;

const LOOP_CONNECTIONS: &str = r#"
      <ssd:Connection startElement="plant" startConnector="q[1]" endElement="controller" endConnector="q[1]"/>
      <ssd:Connection startElement="plant" startConnector="q[2]" endElement="controller" endConnector="q[2]"/>
      <ssd:Connection startElement="plant" startConnector="q[3]" endElement="controller" endConnector="q[3]"/>
      <ssd:Connection startElement="plant" startConnector="qdot[1]" endElement="controller" endConnector="qdot[1]"/>
      <ssd:Connection startElement="plant" startConnector="qdot[2]" endElement="controller" endConnector="qdot[2]"/>
      <ssd:Connection startElement="plant" startConnector="qdot[3]" endElement="controller" endConnector="qdot[3]"/>
      <ssd:Connection startElement="controller" startConnector="u[1]" endElement="plant" endConnector="u[1]"/>
      <ssd:Connection startElement="controller" startConnector="u[2]" endElement="plant" endConnector="u[2]"/>
      <ssd:Connection startElement="controller" startConnector="u[3]" endElement="plant" endConnector="u[3]"/>"#;

/// Writes `dir/system.ssd` with the two FMUs copied beside it.
fn write_ssd(
    dir: &Path,
    plant_extra: &str,
    controller_extra: &str,
    connections: &str,
    tail: &str,
) -> PathBuf {
    for f in ["PendulumPlant.fmu", "RiseController.fmu"] {
        std::fs::copy(fmu_dir().join(f), dir.join(f)).expect("copy FMU");
    }
    let text = format!(
        r#"{HEADER}
    <ssd:Elements>
      <ssd:Component name="plant" source="PendulumPlant.fmu">{plant_extra}</ssd:Component>
      <ssd:Component name="controller" source="RiseController.fmu">{controller_extra}</ssd:Component>
    </ssd:Elements>
    <ssd:Connections>{connections}
    </ssd:Connections>{tail}
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="2"/>
</ssd:SystemStructureDescription>
"#
    );
    let path = dir.join("system.ssd");
    std::fs::write(&path, text).expect("write ssd");
    path
}

const SMC_SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="smc">
  <ssv:Parameters>
    <ssv:Parameter name="reference"><ssv:Enumeration value="zero"/></ssv:Parameter>
    <ssv:Parameter name="law"><ssv:Enumeration value="SlidingMode"/></ssv:Parameter>
    <ssv:Parameter name="K_rho[1]"><ssv:Real value="50"/></ssv:Parameter>
    <ssv:Parameter name="K_rho[2]"><ssv:Real value="50"/></ssv:Parameter>
    <ssv:Parameter name="K_rho[3]"><ssv:Real value="50"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

#[test]
fn an_ssv_parameter_set_and_inline_bindings_change_the_result() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("smc.ssv"), SMC_SSV).expect("write ssv");
    let controller = r#"
        <ssd:ParameterBindings><ssd:ParameterBinding source="smc.ssv"/></ssd:ParameterBindings>"#;
    // A system-level binding with a prefix: names become plant.q0[1].
    let system_binding = r#"
    <ssd:ParameterBindings>
      <ssd:ParameterBinding prefix="plant.">
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="start">
            <ssv:Parameters>
              <ssv:Parameter name="q0[1]"><ssv:Real value="0.3" unit="rad"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>"#;
    let path = write_ssd(dir.path(), "", controller, LOOP_CONNECTIONS, system_binding);
    let system = System::load(&path).expect("load the hand-made SSD");
    assert_eq!(system.bindings().len(), 6);
    let with_ssv = run(&system, None, &[], 1.0, 1e-3, Algorithm::GaussSeidel).expect("run");
    assert_eq!(col(&with_ssv, "plant.q[1]")[0], 0.3);

    // The same values through the scenario and --set on the packaged SSP: identical.
    let packaged = System::load(ssp()).expect("load");
    let same = run(
        &packaged,
        Some("fig3-smc"),
        &["plant.q0[1]=0.3"],
        1.0,
        1e-3,
        Algorithm::GaussSeidel,
    )
    .expect("run");
    assert_bitwise(&master_rows(&with_ssv), &master_rows(&same), "ssv vs --set");
    // And different from the packaged defaults (Fig. 4 settings, q0[1] = 0.6).
    let default = run(&packaged, None, &[], 1.0, 1e-3, Algorithm::GaussSeidel).expect("run");
    assert_ne!(col(&default, "plant.q[2]"), col(&with_ssv, "plant.q[2]"));

    // --set overrides the scenario, which overrides the SSD.
    let b = settings::parameter_bindings(
        &system,
        scenarios::find("fig2-pid").ok(),
        &[],
        &["controller.K_rho[2]=7".to_owned()],
    )
    .expect("bindings");
    let last = |name: &str| {
        b.iter()
            .rev()
            .find(|x| system.variable_name(x.target) == name)
            .map(|x| x.value.clone())
    };
    use cosim::system::Value;
    assert_eq!(last("controller.K_rho[1]"), Some(Value::Real(0.0)));
    assert_eq!(last("controller.K_rho[2]"), Some(Value::Real(7.0)));
    assert_eq!(last("controller.law"), Some(Value::Integer(1)));
}

#[test]
fn bad_parameter_sets_name_file_line_and_variable() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ssv = SMC_SSV.replace("SlidingMode", "Sliding");
    std::fs::write(dir.path().join("smc.ssv"), ssv).expect("write ssv");
    let controller = r#"<ssd:ParameterBindings><ssd:ParameterBinding source="smc.ssv"/></ssd:ParameterBindings>"#;
    let path = write_ssd(dir.path(), "", controller, LOOP_CONNECTIONS, "");
    let text = System::load(&path).expect_err("bad item").to_string();
    assert!(
        text.contains("smc.ssv:5") && text.contains("Sliding") && text.contains("SlidingMode"),
        "{text}"
    );
    let ssv = SMC_SSV.replace("K_rho[3]", "K_roh[3]");
    std::fs::write(dir.path().join("smc.ssv"), ssv).expect("write ssv");
    let text = System::load(&path).expect_err("unknown").to_string();
    assert!(
        text.contains("smc.ssv:8") && text.contains("`K_roh[3]`") && text.contains("`K_rho[3]`"),
        "{text}"
    );
    // Units are compared, not converted: K_rho is in N.m/s.
    let ssv = SMC_SSV.replace(
        r#"<ssv:Real value="50"/>"#,
        r#"<ssv:Real value="50" unit="N.m"/>"#,
    );
    std::fs::write(dir.path().join("smc.ssv"), ssv).expect("write ssv");
    let text = System::load(&path).expect_err("unit").to_string();
    assert!(
        text.contains("smc.ssv:6") && text.contains("N.m/s") && text.contains("given in N.m"),
        "{text}"
    );
    let ssv = SMC_SSV.replace(
        r#"<ssv:Real value="50"/>"#,
        r#"<ssv:Real value="50" unit="N.m/s"/>"#,
    );
    std::fs::write(dir.path().join("smc.ssv"), ssv).expect("write ssv");
    System::load(&path).expect("the right unit is accepted");
    std::fs::remove_file(dir.path().join("smc.ssv")).expect("remove");
    let text = System::load(&path).expect_err("missing").to_string();
    assert!(text.contains("smc.ssv does not exist"), "{text}");
}

#[test]
fn an_algebraic_loop_is_detected_and_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let connections = r#"
      <ssd:Connection startElement="controller" startConnector="u[1]" endElement="plant" endConnector="d_ext[1]"/>
      <ssd:Connection startElement="plant" startConnector="d[1]" endElement="controller" endConnector="q[1]"/>"#;
    let path = write_ssd(dir.path(), "", "", connections, "");
    let system = System::load(&path).expect("loads: the loop is a property of the data flow");
    let e = Master::new(&system, &system.default_columns(), &quiet()).expect_err("loop");
    let Error::AlgebraicLoop { cycle, .. } = &e else {
        panic!("not an algebraic-loop error: {e}")
    };
    for v in [
        "controller.u[1]",
        "plant.d_ext[1]",
        "plant.d[1]",
        "controller.q[1]",
    ] {
        assert!(cycle.iter().any(|c| c == v), "{v} missing from {cycle:?}");
    }
    assert_eq!(cycle.first(), cycle.last());
    let text = e.to_string();
    assert!(
        text.contains("system.ssd") && text.contains("algebraic loop"),
        "{text}"
    );
    // Jacobi runs it: the delay breaks the loop.
    let jac = Options {
        algorithm: Algorithm::Jacobi,
        ..quiet()
    };
    let m = Master::new(&system, &system.default_columns(), &jac).expect("jacobi accepts it");
    assert!(m.algebraic_loop().is_some());
    let mut r = Results::new(m.columns().to_vec());
    m.run(
        &Experiment::new(0.0, 0.005, 1e-3).expect("experiment"),
        &[],
        &mut r,
        &mut |_, _| {},
    )
    .expect("jacobi run");
    assert_eq!(r.len(), 6);
    // The same two links with u going to the plant's `u` (which no plant output depends
    // on directly) have an order: plant.d[1] → controller.q[1] first, then the
    // controller's u, which depends on q[1].
    let ok = r#"
      <ssd:Connection startElement="controller" startConnector="u[1]" endElement="plant" endConnector="u[1]"/>
      <ssd:Connection startElement="plant" startConnector="d[1]" endElement="controller" endConnector="q[1]"/>"#;
    let path = write_ssd(dir.path(), "", "", ok, "");
    let system = System::load(&path).expect("load");
    assert_eq!(master::dependency_levels(&system), Ok(vec![1, 0]));
}

#[test]
fn connections_are_checked_against_the_fmus() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases = [
        (
            r#"<ssd:Connection startElement="plant" startConnector="u[1]" endElement="controller" endConnector="q[1]"/>"#,
            "must start at an output",
        ),
        (
            r#"<ssd:Connection startElement="plant" startConnector="q[1]" endElement="controller" endConnector="e[1]"/>"#,
            "must end at an input",
        ),
        (
            r#"<ssd:Connection startElement="plant" startConnector="qq[1]" endElement="controller" endConnector="q[1]"/>"#,
            "has no variable `qq[1]`; did you mean `q0[1]`, `q[1]`",
        ),
        (
            r#"<ssd:Connection startElement="plnat" startConnector="q[1]" endElement="controller" endConnector="q[1]"/>"#,
            "no instance `plnat`; did you mean `plant`",
        ),
        (
            r#"<ssd:Connection startConnector="q[1]" endElement="controller" endConnector="q[1]"/>"#,
            "connector of the system itself",
        ),
        (
            r#"<ssd:Connection startElement="plant" startConnector="q[1]" endElement="controller" endConnector="q[1]"/>
      <ssd:Connection startElement="plant" startConnector="q[2]" endElement="controller" endConnector="q[1]"/>"#,
            "already driven by the connection on line",
        ),
    ];
    for (connection, expected) in cases {
        let path = write_ssd(dir.path(), "", "", &format!("\n      {connection}"), "");
        let text = System::load(&path).expect_err(expected).to_string();
        assert!(
            text.contains("system.ssd:") && text.contains(expected),
            "expected `{expected}` in: {text}"
        );
    }
    // A declared connector whose kind contradicts the FMU.
    let plant = r#"<ssd:Connectors><ssd:Connector name="q[1]" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>"#;
    let path = write_ssd(dir.path(), plant, "", LOOP_CONNECTIONS, "");
    let text = System::load(&path).expect_err("kind").to_string();
    assert!(
        text.contains("kind=\"input\"") && text.contains("\"output\""),
        "{text}"
    );
    // A nested system is refused clearly.
    let nested = LOOP_CONNECTIONS.to_owned();
    let path = write_ssd(dir.path(), "", "", &nested, "");
    let text = std::fs::read_to_string(&path).expect("read").replace(
        "</ssd:Elements>",
        r#"<ssd:System name="inner"/></ssd:Elements>"#,
    );
    std::fs::write(&path, text).expect("write");
    let text = System::load(&path).expect_err("nested").to_string();
    assert!(text.contains("nested system `inner`"), "{text}");
}

#[test]
fn settings_resolve_enumerations_and_suggest_names() {
    let system = System::load(ssp()).expect("load");
    let b = system
        .setting("--set", "controller.law=SlidingMode")
        .expect("enum by item name");
    assert_eq!(b.value, cosim::system::Value::Integer(2));
    let text = system
        .setting("--set", "controller.law=Fuzzy")
        .expect_err("bad item")
        .to_string();
    assert!(
        text.contains("RISE (1)") && text.contains("SlidingMode (2)"),
        "{text}"
    );
    let text = system
        .setting("--set x", "controler.alpha=1")
        .expect_err("bad instance")
        .to_string();
    assert!(
        text.contains("`controler`") && text.contains("`controller`"),
        "{text}"
    );
    let text = system
        .setting("--set x", "controller.K_rho=1")
        .expect_err("array name")
        .to_string();
    assert!(text.contains("`K_rho[1]`"), "{text}");
    let text = system
        .setting("--set x", "controller.u[1]=1")
        .expect_err("output")
        .to_string();
    assert!(text.contains("cannot be set"), "{text}");
    let text = system
        .setting("--set x", "plant.m[1]=heavy")
        .expect_err("not a number")
        .to_string();
    assert!(text.contains("not a number"), "{text}");
}

#[test]
fn an_fmu_failure_keeps_the_rows_before_it() {
    let system = System::load(fmu_dir().join("PendulumPlant.fmu")).expect("load");
    let bindings = vec![
        system
            .setting("--set", "PendulumPlant.u[1]=1e8")
            .expect("setting"),
    ];
    let m = Master::new(&system, &system.default_columns(), &quiet()).expect("master");
    let mut r = Results::new(m.columns().to_vec());
    let e = m
        .run(
            &Experiment::new(0.0, 1.0, 1e-3).expect("experiment"),
            &bindings,
            &mut r,
            &mut |_, _| {},
        )
        .expect_err("the plant's integrator gives up");
    let Error::Simulation {
        time: Some(t),
        source,
    } = &e
    else {
        panic!("not a simulation error: {e}")
    };
    assert_eq!(source.function, "fmi2DoStep");
    assert!(source.message().is_some_and(|m| !m.is_empty()), "{e}");
    // Deterministic: u = 1e8 N.m spins the pendulum up until the integrator gives up in the
    // step from t = 0.108 s.
    assert_eq!(*t, 0.108, "failed at {t}");
    // Every row up to the failing point is kept.
    assert_eq!(r.time().last().copied(), Some(*t));
    assert_eq!(r.len() as f64, (t / 1e-3).round() + 1.0);
}

#[test]
fn an_ssp_must_hold_its_system_and_keep_sources_inside() {
    use std::io::Write;
    let dir = tempfile::tempdir().expect("tempdir");
    let write_ssp = |name: &str, entries: &[(&str, &[u8])]| {
        let path = dir.path().join(name);
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).expect("create"));
        for (entry, data) in entries {
            zip.start_file(*entry, zip::write::SimpleFileOptions::default())
                .expect("entry");
            zip.write_all(data).expect("write");
        }
        zip.finish().expect("finish");
        path
    };
    let plant = std::fs::read(fmu_dir().join("PendulumPlant.fmu")).expect("read FMU");
    let empty = write_ssp("empty.ssp", &[("resources/PendulumPlant.fmu", &plant)]);
    let text = System::load(&empty).expect_err("no SSD").to_string();
    assert!(
        text.contains("empty.ssp") && text.contains("no SystemStructure.ssd"),
        "{text}"
    );
    let ssd = |source: &str| {
        format!(
            r#"{HEADER}
    <ssd:Elements><ssd:Component name="plant" source="{source}"/></ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#
        )
    };
    for source in ["../PendulumPlant.fmu", "/tmp/PendulumPlant.fmu"] {
        let text_ssd = ssd(source);
        let path = write_ssp(
            "escape.ssp",
            &[
                ("SystemStructure.ssd", text_ssd.as_bytes()),
                ("resources/PendulumPlant.fmu", &plant),
            ],
        );
        let text = System::load(&path).expect_err("escapes").to_string();
        assert!(
            text.contains("escape.ssp/SystemStructure.ssd:7")
                && text.contains("outside the archive"),
            "{text}"
        );
    }
    let good_ssd = ssd("resources/PendulumPlant.fmu");
    let good = write_ssp(
        "good.ssp",
        &[
            ("SystemStructure.ssd", good_ssd.as_bytes()),
            ("resources/PendulumPlant.fmu", &plant),
        ],
    );
    let system = System::load(&good).expect("a one-component SSP");
    assert_eq!(system.components()[0].name, "plant");
    assert_eq!(
        system.components()[0].source,
        good.join("resources/PendulumPlant.fmu")
    );
}
