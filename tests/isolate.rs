//! `--isolate`: every FMU instance in a worker process of its own (`cosim::isolate`).
//!
//! - The closed loop gives the same CSV, bit for bit, in process and isolated.
//! - An FMU that segfaults, aborts or calls `exit(0)` in fmi2DoStep (`support/crash_fmu.c`,
//!   built here) fails `simulate` with exit 4 and a message naming the instance, the call,
//!   the time and how the worker died; the CSV keeps every row before the crash, and the
//!   warning the FMU logged just before it reaches stderr.
//! - In a sweep, only the runs whose FMU crashed are `failed` (with the signal), and the
//!   others are `ok`: the sweep goes on.

#[path = "support/project_fmus.rs"]
mod project_fmus;
mod support;

#[path = "support/cli.rs"]
mod cli;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use cli::{code, rise_cosim, stderr};
use cosim::results::Results;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `dir/crash.fmu`: the crashing C FMU, compiled and zipped.
fn crash_fmu(dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support");
    let library = dir.join("Crash.so");
    let status = Command::new("cc")
        .args([
            "-shared", "-fPIC", "-O1", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&library)
        .arg(root.join("crash_fmu.c"))
        .status()
        .expect("run the C compiler (cc)");
    assert!(status.success(), "cc failed to build crash_fmu.c");
    let files = vec![
        (
            "modelDescription.xml".to_owned(),
            fs::read(root.join("crash_fmu.xml")).expect("read crash_fmu.xml"),
        ),
        (
            "binaries/linux64/Crash.so".to_owned(),
            fs::read(&library).expect("read Crash.so"),
        ),
    ];
    let path = dir.join("crash.fmu");
    support::write_files_zip(&path, &files);
    path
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

#[test]
fn a_crash_in_fmi2_do_step_fails_the_run_with_its_instance_call_time_and_signal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fmu = crash_fmu(dir.path());
    for (mode, cause) in [
        (1, "was killed by signal 11 (SIGSEGV"),
        (2, "was killed by signal 6 (SIGABRT"),
        (3, "exited with status 0 during the call"),
    ] {
        let out = dir.path().join(format!("mode-{mode}.csv"));
        let set = format!("crash.crash_mode={mode}");
        let o = rise_cosim(
            &[
                "simulate",
                s(&fmu),
                "--stop-time",
                "1",
                "--step",
                "0.125",
                "--set",
                "crash.crash_time=0.5",
                "--set",
                &set,
                "--isolate",
                "-q",
                "-o",
                s(&out),
            ],
            dir.path(),
        );
        let e = stderr(&o);
        assert_eq!(code(&o), 4, "mode {mode}: {e}");
        assert!(
            e.contains("at t = 0.5")
                && e.contains("instance `crash` died in fmi2DoStep")
                && e.contains(cause),
            "mode {mode}: {e}"
        );
        // The warning logged just before the crash came through.
        assert!(e.contains("about to crash (mode"), "mode {mode}: {e}");
        // Every row before the crash is in the CSV, complete.
        let r = Results::read_csv(&out).expect("read the CSV");
        assert_eq!(r.time(), &[0.0, 0.125, 0.25, 0.375, 0.5], "mode {mode}");
        assert_eq!(
            r.column("crash.x").expect("x"),
            vec![0.0, 0.125, 0.25, 0.375, 0.5]
        );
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
    crash_fmu(dir.path());
    let spec = dir.path().join("spec.toml");
    fs::write(
        &spec,
        r#"system = "crash.fmu"
stop_time = 1.0
step = 0.125
[set]
"crash.crash_time" = 0.5
[grid]
"crash.crash_mode" = [0, 1, 2, 3, 0]
[metrics]
final_x = "final(crash.x)"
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
        Some("run,grid,sample,status,error,crash.crash_mode,crash.crash_time,final_x")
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
                        && row.contains("instance `crash` died in fmi2DoStep")
                        && row.contains(cause),
                    "{row}"
                );
            }
        }
    }
}
