//! `--isolate`: every FMU instance in a worker process of its own (`cosim::isolate`).
//!
//! - The closed loop gives the same CSV, bit for bit, in process and isolated.
//! - An FMU that segfaults, aborts or calls `exit(0)` in fmi2DoStep (`support/fake_fmu.c`,
//!   built here) fails `simulate` with exit 4 and a message naming the instance, the call,
//!   the time and how the worker died; the CSV keeps every row before the crash, and the
//!   warning the FMU logged just before it reaches stderr.
//! - In a sweep, only the runs whose FMU crashed are `failed` (with the signal), and the
//!   others are `ok`: the sweep goes on.
//! - The worker's prefetch (the values read after each step, sent with its reply): a get
//!   is served from it only while nothing was sent since (a set, a step, a fatal step, a
//!   reset make it stale), a worker driven call by call answers exactly as the instance
//!   in process, and a cached get costs no round trip.

#[path = "support/project_fmus.rs"]
mod project_fmus;
mod support;

#[path = "support/cli.rs"]
mod cli;

use std::fs;
use std::path::Path;

use std::sync::Arc;

use cli::{code, rise_cosim, stderr};
use cosim::fmi2::{FmiError, LogRecord, LogSink, Status};
use cosim::isolate::{Slave, WorkerCommand};
use cosim::results::Results;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

#[test]
fn the_closed_loop_isolated_is_bit_identical_to_in_process() {
    let ssp = project_fmus::ssp_path();
    let dir = tempfile::tempdir().expect("tempdir");
    for algorithm in ["gauss-seidel", "jacobi"] {
        let mut csvs = Vec::new();
        for isolate in [false, true] {
            let out = dir.path().join(format!("{algorithm}-{isolate}.csv"));
            let mut args = vec![
                "simulate",
                s(&ssp),
                "--scenario",
                "fig2-rise",
                "--stop-time",
                "0.5",
                "--algorithm",
                algorithm,
                "-q",
                "-o",
                s(&out),
            ];
            if isolate {
                args.push("--isolate");
            }
            let o = rise_cosim(&args, dir.path());
            assert_eq!(code(&o), 0, "{}", stderr(&o));
            csvs.push(fs::read(&out).expect("read the CSV"));
        }
        assert_eq!(
            Results::read_csv(dir.path().join(format!("{algorithm}-true.csv")))
                .expect("read")
                .time()
                .len(),
            501
        );
        assert!(csvs[0] == csvs[1], "{algorithm}: the isolated CSV differs");
    }
}

/// `simulate SYSTEM ARGS` in process and with `--isolate`: the two CSVs and stderrs, which
/// must succeed.
fn in_process_and_isolated(system: &Path, args: &[&str], dir: &Path, tag: &str) -> [Vec<u8>; 2] {
    [false, true].map(|isolate| {
        let out = dir.join(format!("{tag}-{isolate}.csv"));
        let mut all = vec!["simulate", s(system), "-q", "-o", s(&out)];
        all.extend_from_slice(args);
        if isolate {
            all.push("--isolate");
        }
        let o = rise_cosim(&all, dir);
        assert_eq!(code(&o), 0, "{tag} (isolate: {isolate}): {}", stderr(&o));
        fs::read(&out).expect("read the CSV")
    })
}

#[test]
fn fmi3_and_model_exchange_components_isolated_are_bit_identical_to_in_process() {
    // The worker makes the component the master would (an FMI 3.0 instance, a Model
    // Exchange FMU behind its own integrator) and serves the same calls.
    let dir = tempfile::tempdir().expect("tempdir");
    let ssp3 = project_fmus::ssp3_path();
    let ssp2 = project_fmus::ssp_path();
    let short = ["--scenario", "fig2-rise", "--stop-time", "0.3"];
    let cases: [(&Path, Vec<&str>, &str); 4] = [
        (
            &ssp3,
            [&short[..], &["--algorithm", "jacobi"]].concat(),
            "fmi3-cs-jacobi",
        ),
        (
            &ssp3,
            [&short[..], &["--interface", "plant=me"]].concat(),
            "fmi3-plant-me",
        ),
        (
            &ssp2,
            [&short[..], &["--interface", "me"]].concat(),
            "fmi2-me-me",
        ),
        (
            &ssp3,
            [&short[..], &["--interface", "me", "--algorithm", "jacobi"]].concat(),
            "fmi3-me-me-jacobi",
        ),
    ];
    for (system, args, tag) in &cases {
        let [local, isolated] = in_process_and_isolated(system, args, dir.path(), tag);
        assert_eq!(
            Results::read_csv(dir.path().join(format!("{tag}-true.csv")))
                .expect("read")
                .time()
                .len(),
            301,
            "{tag}"
        );
        assert!(local == isolated, "{tag}: the isolated CSV differs");
    }
    // The bouncing balls (FMI 2.0 and 3.0 Model Exchange only): state events, a time event
    // and terminateSimulation, which ends the isolated run at the same row.
    let balls = [
        support::me_ball_fmu(dir.path()),
        support::me_ball3_fmu(dir.path()),
    ];
    for (ball, tag) in balls.iter().zip(["ball2", "ball3"]) {
        let args = ["--stop-time", "10", "--step", "0.01", "--tolerance", "1e-9"];
        let [local, isolated] = in_process_and_isolated(ball, &args, dir.path(), tag);
        let rows = Results::read_csv(dir.path().join(format!("{tag}-true.csv")))
            .expect("read")
            .time()
            .len();
        assert!(
            rows > 1 && rows < 1001,
            "{tag}: {rows} rows: the ball did not end the run"
        );
        assert!(local == isolated, "{tag}: the isolated CSV differs");
    }
}

#[test]
fn a_crash_in_fmi2_do_step_fails_the_run_with_its_instance_call_time_and_signal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fmu = support::fake_fmu(dir.path());
    // Jacobi sends the workers' fmi2DoStep before it waits for any: the same report.
    for (mode, cause, algorithm) in [
        (1, "was killed by signal 11 (SIGSEGV", "gauss-seidel"),
        (2, "was killed by signal 6 (SIGABRT", "gauss-seidel"),
        (3, "exited with status 0 during the call", "gauss-seidel"),
        (1, "was killed by signal 11 (SIGSEGV", "jacobi"),
        (3, "exited with status 0 during the call", "jacobi"),
    ] {
        let out = dir.path().join(format!("mode-{mode}-{algorithm}.csv"));
        let set = format!("Fake.crash_mode={mode}");
        let o = rise_cosim(
            &[
                "simulate",
                s(&fmu),
                "--stop-time",
                "1",
                "--step",
                "0.125",
                "--set",
                "Fake.crash_time=0.5",
                "--set",
                &set,
                "--algorithm",
                algorithm,
                "--isolate",
                "-q",
                "-o",
                s(&out),
            ],
            dir.path(),
        );
        let e = stderr(&o);
        assert_eq!(code(&o), 4, "mode {mode}, {algorithm}: {e}");
        assert!(
            e.contains("at t = 0.5")
                && e.contains("instance `Fake` died in fmi2DoStep")
                && e.contains(cause),
            "mode {mode}, {algorithm}: {e}"
        );
        // The warning logged just before the crash came through.
        assert!(
            e.contains("about to crash (mode"),
            "mode {mode}, {algorithm}: {e}"
        );
        // Every row before the crash is in the CSV, complete.
        let r = Results::read_csv(&out).expect("read the CSV");
        assert_eq!(
            r.time(),
            &[0.0, 0.125, 0.25, 0.375, 0.5],
            "mode {mode}, {algorithm}"
        );
        assert_eq!(
            r.column("Fake.x").expect("x"),
            vec![0.0, 0.125, 0.25, 0.375, 0.5]
        );
    }
    // A crash in the fmi2GetReal after a step that succeeded (here the worker's prefetch,
    // which follows the step's reply in a frame of its own): blamed on the get, at the time
    // of the row it was for, as in process.
    for algorithm in ["gauss-seidel", "jacobi"] {
        let out = dir.path().join(format!("get-{algorithm}.csv"));
        let o = rise_cosim(
            &[
                "simulate",
                s(&fmu),
                "--stop-time",
                "1",
                "--step",
                "0.125",
                "--set",
                "Fake.crash_time=0.5",
                "--set",
                "Fake.crash_mode=5",
                "--algorithm",
                algorithm,
                "--isolate",
                "-q",
                "-o",
                s(&out),
            ],
            dir.path(),
        );
        let e = stderr(&o);
        assert_eq!(code(&o), 4, "{algorithm}: {e}");
        assert!(
            e.contains("at t = 0.5")
                && e.contains("instance `Fake` died in fmi2GetReal: its worker process was killed by signal 11 (SIGSEGV"),
            "{algorithm}: {e}"
        );
        assert!(e.contains("about to crash (mode 5)"), "{algorithm}: {e}");
        let r = Results::read_csv(&out).expect("read the CSV");
        assert_eq!(r.time(), &[0.0, 0.125, 0.25, 0.375], "{algorithm}");
    }
    // Without a crash, the same FMU runs to the end isolated.
    let out = dir.path().join("none.csv");
    let o = rise_cosim(
        &[
            "simulate",
            s(&fmu),
            "--stop-time",
            "1",
            "--step",
            "0.125",
            "--isolate",
            "-o",
            s(&out),
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(Results::read_csv(&out).expect("read").time().len(), 9);
}

#[test]
fn a_sweep_records_the_crashed_runs_as_failed_and_goes_on() {
    let dir = tempfile::tempdir().expect("tempdir");
    support::fake_fmu(dir.path());
    let spec = dir.path().join("spec.toml");
    fs::write(
        &spec,
        r#"system = "Fake.fmu"
stop_time = 1.0
step = 0.125
[set]
"Fake.crash_time" = 0.5
[grid]
"Fake.crash_mode" = [0, 1, 2, 3, 0]
[metrics]
final_x = "final(Fake.x)"
"#,
    )
    .expect("write the spec");
    let out = dir.path().join("runs.csv");
    let o = rise_cosim(
        &[
            "sweep",
            s(&spec),
            "--output",
            s(&out),
            "--isolate",
            "--jobs",
            "2",
        ],
        dir.path(),
    );
    let e = stderr(&o);
    assert_eq!(code(&o), 0, "{e}");
    assert!(e.contains("(2 ok, 0 refused, 3 failed)"), "{e}");
    let text = fs::read_to_string(&out).expect("read the table");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("run,grid,sample,status,error,Fake.crash_mode,Fake.crash_time,final_x")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 5, "{text}");
    for (id, row) in rows.iter().enumerate() {
        assert!(row.starts_with(&format!("{id},{id},0,")), "{row}");
        let expected = match id {
            0 | 4 => None,
            1 => Some("signal 11 (SIGSEGV"),
            2 => Some("signal 6 (SIGABRT"),
            _ => Some("exited with status 0"),
        };
        match expected {
            None => {
                assert!(row.contains(",ok,,"), "{row}");
                assert!(row.ends_with(",1.0") || row.ends_with(",1"), "{row}");
            }
            Some(cause) => {
                assert!(row.contains(",failed,"), "{row}");
                assert!(
                    row.contains("at t = 0.5")
                        && row.contains("instance `Fake` died in fmi2DoStep")
                        && row.contains(cause),
                    "{row}"
                );
            }
        }
    }
}

/// The fake FMU (`support/fake_fmu.c`) as `fake`, in process or in a worker that
/// prefetches x, fatal_trigger (Real 0, 2), n (Integer 0) and flag (Boolean 0).
fn fake_slave(fmu: &Path, isolate: bool) -> Slave {
    let system = cosim::System::from_fmu(fmu).expect("load the fake FMU");
    let quiet: LogSink = Arc::new(|_: &LogRecord<'_>| {});
    let command = WorkerCommand::new(env!("CARGO_BIN_EXE_rise-cosim"), ["__worker"]);
    let mut slave = Slave::instantiate(
        &system.components()[0].fmu,
        "fake",
        false,
        quiet,
        None,
        isolate.then_some(&command),
    )
    .expect("instantiate");
    slave.set_prefetch(&[0, 2], &[0], &[0]);
    slave
}

fn round_trips(slave: &Slave) -> u64 {
    match slave {
        Slave::Worker(w) => w.round_trips(),
        Slave::Local(_) | Slave::Fmi3(_) | Slave::Me(_) => 0,
    }
}

/// Each call's outcome, as text: values bit for bit, or the error.
fn reals(slave: &mut Slave, vrs: &[u32]) -> String {
    let mut v = vec![0.0; vrs.len()];
    match slave.get_real(vrs, &mut v) {
        Ok(st) => format!(
            "{st:?} {:?}",
            v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        ),
        Err(e) => format!("error: {e}"),
    }
}

fn integers(slave: &mut Slave, vrs: &[u32]) -> String {
    let mut v = vec![0; vrs.len()];
    match slave.get_integer(vrs, &mut v) {
        Ok(st) => format!("{st:?} {v:?}"),
        Err(e) => format!("error: {e}"),
    }
}

fn booleans(slave: &mut Slave, vrs: &[u32]) -> String {
    let mut v = vec![false; vrs.len()];
    match slave.get_boolean(vrs, &mut v) {
        Ok(st) => format!("{st:?} {v:?}"),
        Err(e) => format!("error: {e}"),
    }
}

fn status(r: Result<Status, FmiError>) -> String {
    match r {
        Ok(st) => format!("{st:?}"),
        Err(e) => format!("error: {e}"),
    }
}

/// Drives `slave` through steps, sets between a step and a get, a get outside the
/// prefetch list, a fatal step and a reset; returns every outcome and, after each,
/// the worker's round trips so far.
fn script(slave: &mut Slave) -> (Vec<String>, Vec<u64>) {
    let mut log = Vec::new();
    let mut trips = Vec::new();
    macro_rules! call {
        ($e:expr) => {{
            let outcome = $e;
            log.push(outcome);
            trips.push(round_trips(slave));
        }};
    }
    call!(status(slave.setup_experiment(None, 0.0, Some(10.0))));
    call!(status(slave.enter_initialization_mode()));
    call!(status(slave.exit_initialization_mode()));
    call!(reals(slave, &[0])); // 3: before any step: asked for
    call!(status(slave.do_step(0.0, 0.5, true))); // 4: the step, with the prefetch
    call!(reals(slave, &[0, 2])); // 5..=7: from the prefetch
    call!(integers(slave, &[0]));
    call!(booleans(slave, &[0]));
    // A set between the step and the get: the get sees the new value.
    call!(status(slave.set_real(&[2], &[5.0]))); // 8: deferred
    call!(reals(slave, &[2])); // 9: with the set and a new prefetch
    call!(reals(slave, &[0, 2])); // 10, 11: from that prefetch
    call!(integers(slave, &[0]));
    call!(reals(slave, &[1])); // 12: k is not prefetched: asked for
    call!(reals(slave, &[2, 0]));
    call!(status(slave.do_step(0.5, 0.5, true)));
    call!(reals(slave, &[0]));
    call!(integers(slave, &[0]));
    // The same value set again still goes to the FMU before the get.
    call!(status(slave.set_real(&[2], &[7.0])));
    call!(status(slave.set_real(&[2], &[5.0])));
    call!(reals(slave, &[2]));
    // A fatal step: nothing from before it is served.
    call!(status(slave.set_real(&[2], &[666.0])));
    call!(status(slave.do_step(1.0, 0.5, true)));
    call!(reals(slave, &[0]));
    call!(integers(slave, &[0]));
    (log, trips)
}

#[test]
fn the_prefetch_serves_only_values_read_since_the_last_call() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fmu = support::fake_fmu(dir.path());
    let (local, _) = script(&mut fake_slave(&fmu, false));
    let mut worker = fake_slave(&fmu, true);
    let (isolated, trips) = script(&mut worker);
    assert_eq!(
        local, isolated,
        "the worker answered otherwise than in process"
    );
    // The fresh value after the set, and the stale-free step after it.
    assert_eq!(local[9], format!("Ok {:?}", [5.0f64.to_bits()]));
    assert_eq!(local[16], "Ok [2]");
    assert!(local[22].starts_with("error: "), "{}", local[22]);
    // Round trips: the step's reply carried the values, the gets after it cost none; the
    // get after a set costs one (the set travels with it) and serves the next gets.
    let trip = |i: usize| trips[i] - trips[i - 1];
    assert_eq!(trip(3), 1, "{trips:?}");
    assert_eq!(trip(4), 1, "{trips:?}");
    assert_eq!((trip(5), trip(6), trip(7)), (0, 0, 0), "{trips:?}");
    assert_eq!(trip(8), 0, "{trips:?}");
    assert_eq!(trip(9), 1, "{trips:?}");
    assert_eq!((trip(10), trip(11)), (0, 0), "{trips:?}");
    assert_eq!(trip(12), 1, "{trips:?}");
    // fmi2Reset: the values read before it are not served after it.
    let reset_script = |slave: &mut Slave| {
        vec![
            status(slave.setup_experiment(None, 0.0, Some(10.0))),
            status(slave.enter_initialization_mode()),
            status(slave.exit_initialization_mode()),
            status(slave.do_step(0.0, 0.5, true)),
            reals(slave, &[0]),
            status(slave.reset()),
            reals(slave, &[0]),
        ]
    };
    let local = reset_script(&mut fake_slave(&fmu, false));
    assert_eq!(local, reset_script(&mut fake_slave(&fmu, true)));
    assert_eq!(local[4], format!("Ok {:?}", [0.5f64.to_bits()]));
    assert_eq!(local[6], format!("Ok {:?}", [0.0f64.to_bits()]));
}

#[test]
fn a_worker_that_dies_in_a_step_serves_nothing_from_before_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fmu = support::fake_fmu(dir.path());
    let mut worker = fake_slave(&fmu, true);
    worker
        .setup_experiment(None, 0.0, Some(10.0))
        .expect("setup");
    // crash_time (Real 4) = 0.5, crash_mode (Integer 2) = 1: a segfault from t = 0.5.
    worker.set_real(&[4], &[0.5]).expect("set");
    worker.set_integer(&[2], &[1]).expect("set");
    worker.enter_initialization_mode().expect("enter");
    worker.exit_initialization_mode().expect("exit");
    worker.do_step(0.0, 0.5, true).expect("the first step");
    assert_eq!(
        reals(&mut worker, &[0]),
        format!("Ok {:?}", [0.5f64.to_bits()])
    );
    let e = worker.do_step(0.5, 0.5, true).expect_err("the crash");
    assert!(
        e.to_string()
            .starts_with("instance `fake` died in fmi2DoStep: its worker process was killed by signal 11 (SIGSEGV"),
        "{e}"
    );
    let after = reals(&mut worker, &[0]);
    assert!(
        after.starts_with(
            "error: instance `fake` died in fmi2GetReal: its worker process was killed by signal 11"
        ),
        "{after}"
    );
}
