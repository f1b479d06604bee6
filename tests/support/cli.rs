//! Running the `rise-cosim` binary in the CLI tests: its output, exit code and streams.
//!
//! Include it with `#[path = "support/cli.rs"] mod cli;` (Cargo gives integration tests
//! the binary's path in `CARGO_BIN_EXE_rise-cosim`).
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs `rise-cosim ARGS` in `cwd` and waits for it.
pub fn rise_cosim<S: AsRef<str>>(args: &[S], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rise-cosim"))
        .args(args.iter().map(AsRef::as_ref))
        .current_dir(cwd)
        .output()
        .expect("run rise-cosim")
}

/// The exit code (a test fails if the process was killed by a signal).
pub fn code(o: &Output) -> i32 {
    o.status.code().expect("exited (not killed by a signal)")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
