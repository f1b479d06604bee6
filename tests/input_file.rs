//! `rise-cosim simulate --input in.csv` on the Inputs test FMU (`tests/support/in_fmu.c`):
//! the values the FMU receives at each communication point, and the refusals, each naming
//! the column. (tests/python/test_input_fmpy.py compares the rows with fmpy's.)

#[path = "support/cli.rs"]
mod cli;
mod support;

use std::path::Path;

fn simulate(dir: &Path, csv: &str) -> std::process::Output {
    let fmu = support::inputs_fmu(dir);
    std::fs::write(dir.join("in.csv"), csv).unwrap();
    cli::rise_cosim(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--input",
            "in.csv",
            "--output",
            "out.csv",
            "--quiet",
        ],
        dir,
    )
}

#[test]
fn values_are_interpolated_held_and_switched_at_the_communication_points() {
    let dir = tempfile::tempdir().unwrap();
    let o = simulate(
        dir.path(),
        "time,u,Inputs.k,b\n0,0,1,false\n0.5,1,1,false\n0.5,3,4,true\n1,3,4,true\n",
    );
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (y, n, nb) = (col("Inputs.y"), col("Inputs.n"), col("Inputs.nb"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 11);
    // Row k is recorded after the step from t_{k-1}, over which the values at t_{k-1} were
    // held (the Initialization Mode value, before the discontinuity, at row 0).
    for (k, row) in rows.iter().enumerate() {
        let t_prev = if k == 0 { 0.0 } else { (k - 1) as f64 * 0.1 };
        let u = if t_prev < 0.5 - 1e-12 {
            t_prev / 0.5
        } else {
            3.0
        };
        assert!((row[y] - u).abs() < 1e-12, "row {k}: y = {} vs {u}", row[y]);
        let k_in = if t_prev < 0.5 - 1e-12 { 1.0 } else { 4.0 };
        assert_eq!(row[n], 2.0 * k_in, "row {k}");
        assert_eq!(row[nb], if k_in == 1.0 { 1.0 } else { 0.0 }, "row {k}");
    }
}

#[test]
fn refusals_name_the_column() {
    let dir = tempfile::tempdir().unwrap();
    let o = simulate(dir.path(), "time,u,kk\n0,1,2\n");
    assert_eq!(cli::code(&o), 3);
    let e = cli::stderr(&o);
    assert!(
        e.contains("in.csv:1") && e.contains("column `kk` names no input") && e.contains("`k`"),
        "{e}"
    );
    let o = simulate(dir.path(), "time,y\n0,1\n");
    assert!(
        cli::stderr(&o).contains("Inputs.y is not an input"),
        "{}",
        cli::stderr(&o)
    );
    let o = simulate(dir.path(), "t,u\n0,1\n");
    assert!(
        cli::stderr(&o).contains("the first column must be `time`"),
        "{}",
        cli::stderr(&o)
    );
    let o = simulate(dir.path(), "time,u\n0,1\n0.5,x\n");
    assert!(
        cli::stderr(&o).contains("in.csv:3")
            && cli::stderr(&o).contains("`x` is not a finite number"),
        "{}",
        cli::stderr(&o)
    );
    let o = simulate(dir.path(), "time,u\n1,1\n0.5,2\n");
    assert!(
        cli::stderr(&o).contains("before the time of the row above"),
        "{}",
        cli::stderr(&o)
    );
    assert_eq!(cli::code(&o), 3);
}

/// The master copies a recorded output from the exchange that just read it, rather than
/// reading it again, unless an input it depends on was set after that read. Three Inputs
/// FMUs in a row, `a.x -> b.u` and `b.y -> c.u`, with `y = u` (direct feedthrough) and
/// `x += u h`: with Jacobi (every get, then every set), `b.y` read by the exchange is the
/// value before `b.u` was set, so the row must read `b.y` again; with Gauss–Seidel the
/// exchange reads `b.y` after setting `b.u`. Either way `b.y` in a row equals `a.x` in it.
#[test]
fn a_recorded_output_is_read_after_the_inputs_it_depends_on() {
    let dir = tempfile::tempdir().unwrap();
    support::inputs_fmu(dir.path());
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="Row">
  <ssd:System name="Row">
    <ssd:Elements>
      <ssd:Component name="a" source="Inputs.fmu"/>
      <ssd:Component name="b" source="Inputs.fmu"/>
      <ssd:Component name="c" source="Inputs.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="x" endElement="b" endConnector="u"/>
      <ssd:Connection startElement="b" startConnector="y" endElement="c" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;
    std::fs::write(dir.path().join("row.ssd"), ssd).unwrap();
    std::fs::write(dir.path().join("in.csv"), "time,a.u\n0,1\n1,1\n").unwrap();
    for algorithm in ["gauss-seidel", "jacobi"] {
        let out = format!("{algorithm}.csv");
        let o = cli::rise_cosim(
            &[
                "simulate",
                "row.ssd",
                "--input",
                "in.csv",
                "--algorithm",
                algorithm,
                "--columns",
                "a.x,b.y,c.y",
                "--log-fmi-calls",
                "--output",
                &out,
                "--quiet",
            ],
            dir.path(),
        );
        assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
        let text = std::fs::read_to_string(dir.path().join(&out)).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 11, "{algorithm}");
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(
                row[2].to_bits(),
                row[1].to_bits(),
                "{algorithm} row {k}: b.y = a.x"
            );
        }
        assert!(rows[10][1] > 0.9, "{algorithm}: a.x grows: {:?}", rows[10]);
        // Gauss–Seidel: b.y comes from the exchange's own read, so per step b is read
        // once (for c.u); Jacobi reads it again for the row.
        let b_gets = cli::stderr(&o)
            .lines()
            .filter(|l| l.starts_with("[b] fmi2GetReal("))
            .count();
        let per_step = if algorithm == "jacobi" { 2 } else { 1 };
        assert!(
            b_gets >= 10 * per_step && b_gets <= 10 * per_step + 4,
            "{algorithm}: {b_gets} fmi2GetReal calls of b"
        );
    }
}

/// A recorded output that no exchange reads is read with the get of a transfer from its
/// component when no input it depends on is set after that get: `a.acc` (which depends on
/// no input) with `a.x` for `b.u`, one `fmi2GetReal` of a per step for both. Its values are
/// those of a system where `a` has no connection, so that its row makes its own get.
#[test]
fn a_recorded_output_no_exchange_reads_is_read_with_the_transfer() {
    let dir = tempfile::tempdir().unwrap();
    support::inputs_fmu(dir.path());
    let ssd = |connected: bool| {
        let connection = if connected {
            r#"<ssd:Connection startElement="a" startConnector="x" endElement="b" endConnector="u"/>"#
        } else {
            ""
        };
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="Pair">
  <ssd:System name="Pair">
    <ssd:Elements>
      <ssd:Component name="a" source="Inputs.fmu"/>
      <ssd:Component name="b" source="Inputs.fmu"/>
    </ssd:Elements>
    <ssd:Connections>{connection}</ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#
        )
    };
    std::fs::write(dir.path().join("pair.ssd"), ssd(true)).unwrap();
    std::fs::write(dir.path().join("apart.ssd"), ssd(false)).unwrap();
    std::fs::write(
        dir.path().join("in.csv"),
        "time,a.u,a.k,a.b\n0,1,2,1\n0.5,1,3,0\n1,1,3,0\n",
    )
    .unwrap();
    let mut tables = Vec::new();
    for (system, algorithm) in [
        ("pair.ssd", "gauss-seidel"),
        ("pair.ssd", "jacobi"),
        ("apart.ssd", "gauss-seidel"),
    ] {
        let out = format!("{system}-{algorithm}.csv");
        let o = cli::rise_cosim(
            &[
                "simulate",
                system,
                "--input",
                "in.csv",
                "--algorithm",
                algorithm,
                "--columns",
                "a.x,a.acc",
                "--log-fmi-calls",
                "--output",
                &out,
                "--quiet",
            ],
            dir.path(),
        );
        assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
        let a_gets: Vec<String> = cli::stderr(&o)
            .lines()
            .filter(|l| l.starts_with("[a] fmi2GetReal("))
            .map(str::to_owned)
            .collect();
        if system == "pair.ssd" {
            // One get per step (10 steps) and a few around initialisation, each of both.
            assert!(
                a_gets.len() >= 10 && a_gets.len() <= 14,
                "{algorithm}: {} gets of a: {a_gets:?}",
                a_gets.len()
            );
            assert!(
                a_gets.iter().all(|l| l.contains("vr=[2, 3]")),
                "{algorithm}: {a_gets:?}"
            );
        }
        let text = std::fs::read_to_string(dir.path().join(&out)).unwrap();
        assert_eq!(text.lines().count(), 12, "{system} {algorithm}:\n{text}");
        tables.push(text);
    }
    assert_eq!(
        tables[0].lines().nth(11),
        Some("1.0,1.0,30.0"),
        "{}",
        tables[0]
    );
    assert_eq!(
        tables[0], tables[2],
        "a's columns with and without the transfer"
    );
    assert_eq!(
        tables[1], tables[2],
        "Jacobi: a's columns with and without the transfer"
    );
}
