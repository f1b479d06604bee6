//! FMI 2.0 Model Exchange import: the MeBall test FMU (`tests/support/me_ball.c`) run by
//! `rise-cosim simulate` and by the library, against its closed-form solution: the state
//! events (bounces) located to 1e-9 s, the time event, terminateSimulation ending the run
//! normally, the tolerance reaching the FMU, and `--interface`'s refusals.

#[path = "support/cli.rs"]
mod cli;
#[path = "support/project_fmus.rs"]
mod project_fmus;
mod support;

use std::path::Path;

use cosim::master::{Experiment, Master, Options};
use cosim::results::Results;
use cosim::{Interface, InterfaceChoice, System};

const G: f64 = 9.81;
const E: f64 = 0.7;
const T_KICK: f64 = 0.555;
const DV_KICK: f64 = 0.5;
const T_STOP: f64 = 2.345;

/// The ball's motion in closed form: bounce times, and (h, v) at any time before t_stop.
struct Exact {
    /// (start time, h, v) of each ballistic piece.
    pieces: Vec<(f64, f64, f64)>,
    bounces: Vec<f64>,
}

impl Exact {
    fn new() -> Exact {
        Exact::with(E, T_KICK, T_STOP)
    }

    /// With restitution `e` and the kick at `t_kick`, up to `t_end`.
    fn with(e: f64, t_kick: f64, t_end: f64) -> Exact {
        let (mut t, mut h, mut v) = (0.0_f64, 1.0_f64, 0.0_f64);
        let mut kicked = false;
        let mut pieces = vec![(t, h, v)];
        let mut bounces = Vec::new();
        loop {
            let s = (v + (v * v + 2.0 * G * h).sqrt()) / G;
            let t_floor = t + s;
            if !kicked && t_kick < t_floor {
                let d = t_kick - t;
                h += v * d - 0.5 * G * d * d;
                v += -G * d + DV_KICK;
                t = t_kick;
                kicked = true;
                pieces.push((t, h, v));
                continue;
            }
            if t_floor > t_end {
                break;
            }
            v = -e * (v - G * s);
            h = 0.0;
            t = t_floor;
            bounces.push(t);
            pieces.push((t, h, v));
        }
        Exact { pieces, bounces }
    }

    fn at(&self, time: f64) -> (f64, f64) {
        let &(t0, h, v) = self
            .pieces
            .iter()
            .rev()
            .find(|p| p.0 <= time)
            .expect("a piece");
        let d = time - t0;
        (h + v * d - 0.5 * G * d * d, v - G * d)
    }
}

/// The CSV as (header, rows).
fn read(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("read the CSV");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// Checks a run's rows against the closed form: the bounce times the FMU recorded, h and v
/// at the communication points, and the end at t_stop.
fn check_rows(header: &[String], rows: &[Vec<f64>], event_tol: f64, state_tol: f64) {
    let exact = Exact::new();
    assert!(exact.bounces.len() >= 3, "{:?}", exact.bounces);
    let (time, h, v) = (0, column(header, "MeBall.h"), column(header, "MeBall.v"));
    let (tb, n) = (
        column(header, "MeBall.t_bounce"),
        column(header, "MeBall.bounces"),
    );
    let mut seen: Vec<f64> = Vec::new();
    for row in rows {
        if row[tb] != 0.0 && seen.last() != Some(&row[tb]) {
            seen.push(row[tb]);
        }
        let (he, ve) = exact.at(row[time]);
        assert!(
            (row[h] - he).abs() < state_tol && (row[v] - ve).abs() < state_tol,
            "t = {}: h = {} v = {}, exact {he} {ve}",
            row[time],
            row[h],
            row[v]
        );
    }
    assert_eq!(seen.len(), exact.bounces.len(), "{seen:?}");
    for (t, te) in seen.iter().zip(&exact.bounces) {
        assert!((t - te).abs() < event_tol, "bounce at {t}, exact {te}");
    }
    let last = rows.last().expect("rows");
    assert_eq!(
        last[time], T_STOP,
        "the run ends where the FMU terminated it"
    );
    assert_eq!(last[n] as usize, exact.bounces.len());
    // Communication points up to the end, then the row at t_stop.
    let before = &rows[rows.len() - 2];
    assert!((before[time] - 2.34).abs() < 1e-12, "{}", before[time]);
}

#[test]
fn me_ball_in_the_cli_events_located_and_ended_by_the_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = support::me_ball_fmu(dir.path());
    let out = dir.path().join("ball.csv");
    let o = cli::rise_cosim(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    let err = cli::stderr(&o);
    assert!(
        err.contains("`MeBall` ended the simulation at t = 2.345"),
        "{err}"
    );
    let (header, rows) = read(&out);
    // The DefaultExperiment: 0..3 s in 0.01 s steps, tolerance 1e-10 (passed to the FMU).
    assert_eq!(rows[1][0], 0.01);
    let tol = column(&header, "MeBall.tolerance_seen");
    assert_eq!(rows[0][tol], 1e-10);
    check_rows(&header, &rows, 1e-9, 1e-8);
}

#[test]
fn tolerance_option_reaches_the_fmu_and_the_integrator() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = support::me_ball_fmu(dir.path());
    let out = dir.path().join("ball.csv");
    let o = cli::rise_cosim(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
            "--tolerance",
            "1e-7",
            "--interface",
            "MeBall=me",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    let (header, rows) = read(&out);
    assert_eq!(rows[0][column(&header, "MeBall.tolerance_seen")], 1e-7);
    // Looser, and still located to its tolerance.
    check_rows(&header, &rows, 1e-6, 1e-5);
}

#[test]
fn the_library_runs_it_as_a_component() {
    let dir = tempfile::tempdir().unwrap();
    let system = System::load(support::me_ball_fmu(dir.path())).unwrap();
    let fmu = &system.components()[0].fmu;
    assert_eq!(fmu.interfaces(), vec![Interface::ModelExchange]);
    assert_eq!(fmu.default_interface(), Interface::ModelExchange);
    let columns = system.default_columns();
    let options = Options {
        log_sink: cosim::fmi2::null_sink(),
        ..Options::default()
    };
    let master = Master::new(&system, &columns, &options).unwrap();
    let mut results = Results::new(master.columns().to_vec());
    let experiment = Experiment::new(0.0, 3.0, 0.05).unwrap();
    let report = master
        .run(&experiment, system.bindings(), &mut results, &mut |_, _| {})
        .unwrap();
    let end = report.ended_by.expect("the FMU ended the run");
    assert_eq!((end.instance.as_str(), end.time), ("MeBall", T_STOP));
    let time = results.time();
    assert_eq!(*time.last().unwrap(), T_STOP);
    // Longer communication steps: the same events, located inside the steps.
    let exact = Exact::new();
    let tb = results.column("MeBall.t_bounce").unwrap();
    let mut seen: Vec<f64> = tb.iter().copied().filter(|t| *t != 0.0).collect();
    seen.dedup();
    assert_eq!(seen.len(), exact.bounces.len());
    for (t, te) in seen.iter().zip(&exact.bounces) {
        assert!((t - te).abs() < 1e-9, "{t} vs {te}");
    }
}

#[test]
fn interface_refusals_name_the_instance_and_the_interface() {
    let dir = tempfile::tempdir().unwrap();
    let ball = support::me_ball_fmu(dir.path());
    let fake = support::fake_fmu(dir.path());
    let run = |args: &[&str]| {
        let mut all = vec!["simulate"];
        all.extend_from_slice(args);
        all.extend(["--output", "x.csv", "--quiet", "--stop-time", "0.1"]);
        cli::rise_cosim(&all, dir.path())
    };
    // Co-Simulation asked of an ME-only FMU.
    let o = run(&[ball.to_str().unwrap(), "--interface", "MeBall=cs"]);
    assert_eq!(cli::code(&o), 3, "{}", cli::stderr(&o));
    assert!(
        cli::stderr(&o).contains("instance `MeBall`: ")
            && cli::stderr(&o).contains("does not offer Co-Simulation"),
        "{}",
        cli::stderr(&o)
    );
    // Model Exchange asked of a CS-only FMU by name: refused; for all: its default.
    let o = run(&[fake.to_str().unwrap(), "--interface", "Fake=me"]);
    assert_eq!(cli::code(&o), 3, "{}", cli::stderr(&o));
    assert!(
        cli::stderr(&o).contains("does not offer Model Exchange"),
        "{}",
        cli::stderr(&o)
    );
    let o = run(&[fake.to_str().unwrap(), "--interface", "me"]);
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    // A typo in the instance name.
    let o = run(&[ball.to_str().unwrap(), "--interface", "MeBal=me"]);
    assert_eq!(cli::code(&o), 3, "{}", cli::stderr(&o));
    assert!(
        cli::stderr(&o).contains("no component `MeBal`; did you mean `MeBall`?"),
        "{}",
        cli::stderr(&o)
    );
    let o = run(&[ball.to_str().unwrap(), "--interface", "fast"]);
    assert_eq!(cli::code(&o), 2, "{}", cli::stderr(&o));
    // Isolation serves Model Exchange too (the same rows: tests/isolate.rs).
    let o = run(&[ball.to_str().unwrap(), "--isolate"]);
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    // The library's choice refuses the same way.
    let system = System::load(&ball).unwrap();
    let mut choice = InterfaceChoice::default();
    choice.add("MeBall=cs").unwrap();
    let e = choice
        .resolve("MeBall", &system.components()[0].fmu)
        .unwrap_err();
    assert!(
        matches!(e, cosim::Error::InterfaceNotOffered { .. }),
        "{e:?}"
    );
}

#[test]
fn a_sweep_runs_the_model_exchange_component() {
    let dir = tempfile::tempdir().unwrap();
    support::me_ball_fmu(dir.path());
    std::fs::write(
        dir.path().join("spec.toml"),
        "system = \"MeBall.fmu\"\nstop_time = 1.0\nstep = 0.01\n\n[grid]\n\"MeBall.e\" = [0.5, 0.7]\n\n\
         [metrics]\nbounces = \"final(MeBall.bounces)\"\nlast_bounce = \"final(MeBall.t_bounce)\"\n",
    )
    .unwrap();
    let o = cli::rise_cosim(
        &[
            "sweep",
            "spec.toml",
            "--output",
            "runs.csv",
            "--quiet",
            "--tolerance",
            "1e-10",
        ],
        dir.path(),
    );
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("runs.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    let header: Vec<&str> = lines[0].split(',').collect();
    let last = header.iter().position(|h| *h == "last_bounce").unwrap();
    let status = header.iter().position(|h| *h == "status").unwrap();
    // Each run's last bounce before 1 s, against the closed form with its restitution.
    let values: Vec<f64> = lines[1..]
        .iter()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells[status], "ok", "{l}");
            cells[last].parse().unwrap()
        })
        .collect();
    for (v, e) in values.iter().zip([0.5, 0.7]) {
        let exact = *Exact::with(e, T_KICK, 1.0).bounces.last().unwrap();
        assert!((v - exact).abs() < 1e-9, "e = {e}: {v} vs {exact}");
    }
    assert!((values[0] - values[1]).abs() > 1e-3, "{values:?}");
}

#[test]
fn a_model_exchange_component_beside_a_co_simulation_one_in_an_ssd() {
    // The ball's height drives the CS plant's extra torque d_ext[1]: one system, two
    // interfaces, the same master; the ball ends the run at t_stop.
    let dir = tempfile::tempdir().unwrap();
    support::me_ball_fmu(dir.path());
    std::fs::copy(
        project_fmus::fmu_path("PendulumPlant"),
        dir.path().join("PendulumPlant.fmu"),
    )
    .unwrap();
    let ssd = dir.path().join("mixed.ssd");
    std::fs::write(
        &ssd,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="Mixed"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="Mixed">
    <ssd:Elements>
      <ssd:Component name="ball" source="MeBall.fmu"/>
      <ssd:Component name="plant" source="PendulumPlant.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="ball" startConnector="h" endElement="plant" endConnector="d_ext[1]"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="3"/>
</ssd:SystemStructureDescription>
"#,
    )
    .unwrap();
    let system = System::load(&ssd).unwrap();
    let columns = system
        .columns(&[
            "ball.h".to_owned(),
            "plant.d_ext[1]".to_owned(),
            "plant.q[1]".to_owned(),
        ])
        .unwrap();
    let options = Options {
        log_sink: cosim::fmi2::null_sink(),
        ..Options::default()
    };
    let master = Master::new(&system, &columns, &options).unwrap();
    let mut results = Results::new(master.columns().to_vec());
    let experiment = Experiment::new(0.0, 3.0, 1e-3).unwrap();
    let report = master
        .run(&experiment, system.bindings(), &mut results, &mut |_, _| {})
        .unwrap();
    let end = report.ended_by.expect("the ball ended the run");
    assert_eq!((end.instance.as_str(), end.time), ("ball", T_STOP));
    let h = results.column("ball.h").unwrap();
    let d_ext = results.column("plant.d_ext[1]").unwrap();
    // Gauss–Seidel: the plant holds the ball's height at each communication point (the
    // last row, at t_stop, has no exchange: the FMU that ended is not set again).
    assert_eq!(h[..h.len() - 1], d_ext[..d_ext.len() - 1]);
    let exact = Exact::new();
    for (t, hv) in results.time().iter().zip(&h).step_by(97) {
        assert!((hv - exact.at(*t).0).abs() < 1e-8, "t = {t}");
    }
    assert!(
        results
            .column("plant.q[1]")
            .unwrap()
            .iter()
            .all(|q| q.is_finite())
    );
}

#[test]
fn a_time_event_at_a_communication_point_is_seen_in_its_row() {
    // t_kick = 0.5 is the 4th communication point of 0.125 s steps: the step that ends there
    // leaves the event pending; the row's gets run the event iteration, so the row at 0.5
    // holds the kicked velocity (and the following step starts from it).
    let dir = tempfile::tempdir().unwrap();
    let fmu = support::me_ball_fmu(dir.path());
    let out = dir.path().join("ball.csv");
    let o = cli::rise_cosim(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--output",
            out.to_str().unwrap(),
            "--step",
            "0.125",
            "--set",
            "MeBall.t_kick=0.5",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    let (header, rows) = read(&out);
    let (v, h) = (column(&header, "MeBall.v"), column(&header, "MeBall.h"));
    let exact = Exact::with(E, 0.5, T_STOP);
    let row = rows.iter().find(|r| r[0] == 0.5).expect("a row at 0.5");
    let (he, ve) = exact.at(0.5);
    assert!(
        (row[v] - ve).abs() < 1e-8,
        "v(0.5) = {} vs kicked {ve}",
        row[v]
    );
    assert!((row[h] - he).abs() < 1e-8);
    for r in &rows[..rows.len() - 1] {
        let (he, ve) = exact.at(r[0]);
        assert!(
            (r[h] - he).abs() < 1e-8 && (r[v] - ve).abs() < 1e-8,
            "t = {}",
            r[0]
        );
    }
}

#[test]
fn an_input_reaches_the_model_exchange_component() {
    // `a` (a continuous Real input) adds to the acceleration: a = 4 from the input file
    // makes the ball fall with g − 4, and the bounces move accordingly (closed form).
    let dir = tempfile::tempdir().unwrap();
    let fmu = support::me_ball_fmu(dir.path());
    std::fs::write(dir.path().join("in.csv"), "time,a\n0,4\n").unwrap();
    let o = cli::rise_cosim(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--input",
            "in.csv",
            "--set",
            "MeBall.t_kick=10",
            "--stop-time",
            "1.5",
            "--output",
            "out.csv",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    let (header, rows) = read(&dir.path().join("out.csv"));
    let tb = column(&header, "MeBall.t_bounce");
    let mut seen: Vec<f64> = rows.iter().map(|r| r[tb]).filter(|t| *t != 0.0).collect();
    seen.dedup();
    let t1 = (2.0 / (G - 4.0)).sqrt();
    let expected = [t1, t1 * (1.0 + 2.0 * E)];
    assert_eq!(seen.len(), 2, "{seen:?}");
    for (t, te) in seen.iter().zip(expected) {
        assert!((t - te).abs() < 1e-9, "{t} vs {te}");
    }
}
