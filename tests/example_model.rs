//! The example model (fmu-dahlquist) in rise-cosim: `simulate` of target/fmu/Dahlquist.fmu
//! (built by scripts/build-fmus.sh) follows the analytic solution x0 exp(-k t).

#[path = "support/project_fmus.rs"]
mod project_fmus;
use std::path::PathBuf;
use std::process::Command;

fn fmu() -> PathBuf {
    project_fmus::fmu_path("Dahlquist")
}

#[test]
fn rise_cosim_runs_the_example_model_to_its_analytic_solution() {
    let out = tempfile::tempdir().unwrap();
    let csv = out.path().join("d.csv");
    let (k, x0) = (3.0, -2.5);
    let run = Command::new(env!("CARGO_BIN_EXE_rise-cosim"))
        .arg("simulate")
        .arg(fmu())
        .args(["--stop-time", "10", "--step", "0.01"])
        .args(["--set", &format!("Dahlquist.k={k}")])
        .args(["--set", &format!("Dahlquist.x0={x0}")])
        .arg("--output")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,Dahlquist.x"));
    let mut rows = 0;
    for line in lines {
        let (t, x) = line.split_once(',').unwrap();
        let (t, x): (f64, f64) = (t.parse().unwrap(), x.parse().unwrap());
        let exact = x0 * (-k * t).exp();
        assert!(
            (x - exact).abs() <= 1e-10 * x0.abs(),
            "t = {t}: {x} vs {exact}"
        );
        rows += 1;
    }
    assert_eq!(
        rows, 1001,
        "one row per communication point, t = 0 included"
    );
}
