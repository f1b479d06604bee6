//! Proposition 1 for loops of n joints through the CLI: `sweep --certificate` on
//! Chain6Loop.ssp (PendulumChain_n6 + RiseController_n6) computes each run's certificate
//! from its own chain and gains, with finite columns, and on the nominal chain its verdict
//! is the one `gains --plant PendulumChain_n6` prints for the same settings; on ArmLoop.ssp
//! it is refused with the reason (the arm's M depends on q).

#[path = "support/project_fmus.rs"]
mod project_fmus;

#[path = "support/cli.rs"]
mod cli;
use cli::{code, rise_cosim, stderr, stdout};

use std::collections::HashMap;
use std::path::Path;

/// The gains of every joint but K_I[1]: strong enough for a global certificate of the
/// six pendulums' stabilisation when K_I[1] is too (k_g1 = 145.5 over the torus).
fn strong_gains() -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for i in 1..=6 {
        for (g, v) in [("K1", 100.0), ("K3", 100.0), ("K_rho", 300.0)] {
            out.push((format!("controller.{g}[{i}]"), v));
        }
        if i > 1 {
            out.push((format!("controller.K_I[{i}]"), 3000.0));
        }
    }
    out
}

/// Runs a sweep of Chain6Loop (scenario chain6-rise, 1 s) with `extra` spec lines; its rows
/// by run id, as column → text.
fn chain_sweep(dir: &Path, name: &str, extra: &str) -> Vec<HashMap<String, String>> {
    let mut text = format!(
        "system = {:?}\nscenario = \"chain6-rise\"\nstop_time = 1.0\nseed = 11\n{extra}\n[set]\n",
        project_fmus::system_path("Chain6Loop")
            .display()
            .to_string()
    );
    for (n, v) in strong_gains() {
        text.push_str(&format!("\"{n}\" = {v:?}\n"));
    }
    let spec = dir.join(format!("{name}.toml"));
    std::fs::write(&spec, text).expect("spec");
    let csv = dir.join(format!("{name}.csv"));
    let o = rise_cosim(
        &[
            "sweep",
            spec.to_str().unwrap(),
            "--certificate",
            "--output",
            csv.to_str().unwrap(),
        ],
        dir,
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let table = std::fs::read_to_string(&csv).expect("the table");
    let mut lines = table.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn value(row: &HashMap<String, String>, column: &str) -> f64 {
    row[column]
        .parse()
        .unwrap_or_else(|_| panic!("{column} = {}", row[column]))
}

#[test]
fn a_chain6_sweep_certifies_each_run_as_gains_does() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    // The nominal chain, K_I[1] below and above k_g1.
    let rows = chain_sweep(
        d,
        "nominal",
        "[grid]\n\"controller.K_I[1]\" = [30.0, 3000.0]\n",
    );
    assert_eq!(rows.len(), 2);
    for row in &rows {
        assert_eq!(row["status"], "ok");
        let k_i1 = value(row, "controller.K_I[1]");
        let mut args: Vec<String> = [
            "gains",
            "--plant",
            "PendulumChain_n6",
            "--scenario",
            "chain6-rise",
            "--json",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for (n, v) in strong_gains()
            .into_iter()
            .chain([("controller.K_I[1]".to_owned(), k_i1)])
        {
            args.extend(["--set".to_owned(), format!("{n}={v}")]);
        }
        let o = rise_cosim(&args, d);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let json = stdout(&o);
        // The verdict is the top-level key, on a line of its own.
        let holds = json.contains("\n  \"holds\": true,");
        assert!(holds || json.contains("\n  \"holds\": false,"), "{json}");
        assert_eq!(
            value(row, "cert_global"),
            f64::from(u8::from(holds)),
            "K_I[1] = {k_i1}: the sweep's verdict is gains' ({json})"
        );
        assert!(value(row, "q_extent").is_finite());
        assert!([0.0, 1.0].contains(&value(row, "cert_box")));
    }
    assert_eq!(
        value(&rows[0], "cert_global"),
        0.0,
        "(45) fails for K_I[1] = 30"
    );
    assert_eq!(value(&rows[1], "cert_global"), 1.0);

    // Uncertain chains: each run's own plant, finite columns.
    let rows = chain_sweep(
        d,
        "sampled",
        "samples = 2\n[sample]\n\"plant.m[1]\" = { scale = [0.8, 1.2] }\n\
         \"plant.k_s[3]\" = { scale = [0.8, 1.2] }\n",
    );
    assert_eq!(rows.len(), 2);
    for row in &rows {
        for c in ["cert_global", "cert_box", "q_extent"] {
            assert!(value(row, c).is_finite(), "{c} in {row:?}");
        }
    }
}

#[test]
fn the_arm_has_no_certificate_and_the_sweep_says_why() {
    let dir = tempfile::tempdir().expect("temp dir");
    let spec = dir.path().join("arm.toml");
    std::fs::write(
        &spec,
        format!(
            "system = {:?}\nscenario = \"arm-tracking\"\nstop_time = 0.1\n",
            project_fmus::system_path("ArmLoop").display().to_string()
        ),
    )
    .expect("spec");
    let o = rise_cosim(
        &[
            "sweep",
            spec.to_str().unwrap(),
            "--certificate",
            "--output",
            "arm.csv",
        ],
        dir.path(),
    );
    assert_eq!(code(&o), 3);
    let err = stderr(&o);
    assert!(
        err.contains("--certificate")
            && err.contains("Proposition 1 does not cover the TwoLinkArm"),
        "{err}"
    );
    assert!(err.contains("M(q) depends on q"), "{err}");
}
