//! `rise-cosim tune --optimize` end to end, on small specs (4 plants, 11 s runs: the TV(u)
//! window [10, 20] s needs runs past 10 s) and small budgets: the optimiser improves on the
//! starting gains' objective on the validation draw; the constraints hold on the result (the
//! TV(u) limit; the certificate over the box when asked); the same seed gives the same gains
//! on 1 and 2 workers; the .ssv round-trips through `simulate` (the same CSV as the printed
//! --set lines); `sweep` accepts a spec with a [tune] table; bad bounds and bad specs are
//! refused with clear messages.

#[path = "support/project_fmus.rs"]
mod project_fmus;

#[path = "support/cli.rs"]
mod cli;
use cli::{code, rise_cosim, stderr, stdout};

use std::path::{Path, PathBuf};

use serde_json::Value;

fn ssp() -> PathBuf {
    project_fmus::ssp_path();
    project_fmus::fmu_dir().join("ClosedLoop.ssp")
}

/// A spec of 4 plants (first mass, first disturbance amplitude, a phase) over 11 s.
fn small_spec(dir: &Path, name: &str, scenario: &str, extra: &str) -> PathBuf {
    let text = format!(
        "system = {:?}\nscenario = \"{scenario}\"\nstop_time = 11.0\nsamples = 4\nseed = 3\n\
         {extra}\n[sample]\n\"plant.m[1]\" = {{ scale = [0.8, 1.2] }}\n\
         \"plant.dist_amp[1]\" = {{ scale = [0.5, 1.5] }}\n\
         \"plant.dist_phase[2]\" = {{ uniform = [0.0, 6.28] }}\n",
        ssp().display().to_string()
    );
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write spec");
    path
}

fn run_ok(args: &[&str], cwd: &Path) -> String {
    let o = rise_cosim(args, cwd);
    assert_eq!(code(&o), 0, "rise-cosim {args:?} failed:\n{}", stderr(&o));
    stdout(&o)
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}):\n{text}"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The report of the set named `name` (`start`, `tuned`, …).
fn set<'a>(o: &'a Value, name: &str) -> &'a Value {
    o["sets"]
        .as_array()
        .expect("sets")
        .iter()
        .find(|s| s["name"] == name)
        .unwrap_or_else(|| panic!("no set {name}"))
}

fn metric(draw: &Value, name: &str, stat: &str) -> f64 {
    let m = draw["metrics"]
        .as_array()
        .expect("metrics")
        .iter()
        .find(|m| m["name"] == name)
        .unwrap_or_else(|| panic!("no metric {name}"));
    num(&m[stat])
}

#[test]
fn tuning_improves_on_the_start_within_the_tv_limit_and_round_trips() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let spec = small_spec(d, "fig4.toml", "fig4-tracking", "");
    let spec = spec.to_str().expect("UTF-8");
    // 6 shared values: CMA-ES's population is 9, so budget 19 is the start + 2 generations.
    let args = [
        "tune",
        "--optimize",
        spec,
        "--budget",
        "19",
        "--validation-samples",
        "4",
        "--json",
        "--quiet",
        "--ssv",
        "tuned.ssv",
    ];
    let text = run_ok(&args, d);
    let o = json(&text);
    let history = o["history"].as_array().expect("history");
    assert_eq!(history.len(), 19);
    assert_eq!(o["feasible"], true);
    let (start, tuned) = (set(&o, "start"), set(&o, "tuned"));

    // The objective on the validation draw (another seed: other plants) improves.
    let (v0, v1) = (
        metric(&start["validation"], "max_abs_e_last5s", "p95"),
        metric(&tuned["validation"], "max_abs_e_last5s", "p95"),
    );
    assert!(v1 < v0, "validation p95 max|e|: tuned {v1} vs start {v0}");
    assert_ne!(
        start["validation"]["seed"], start["tuning"]["seed"],
        "the validation draw has its own seed"
    );
    // The TV(u) constraint holds on the result, and the limit is the start's p95 TV(u).
    let limit = num(&o["tv_limit"]);
    assert_eq!(limit, metric(&start["tuning"], "tv_u_per_s", "p95"));
    assert!(metric(&tuned["tuning"], "tv_u_per_s", "p95") <= limit);
    // Every candidate ranked feasible keeps the limit, and the result is the best of them.
    let best = o["best"].as_u64().expect("best") as usize;
    for c in history {
        if c["feasible"] == true {
            assert!(num(&c["p95_tv"]) <= limit, "{c}");
            assert!(num(&c["p95_error"]) >= num(&history[best]["p95_error"]));
        }
    }
    assert_eq!(
        num(&history[best]["p95_error"]),
        metric(&tuned["tuning"], "max_abs_e_last5s", "p95"),
        "the report's figure is the search's (same runs, same bits)"
    );
    // Without --q-box the certificate is reported anyway.
    for draw in ["tuning", "validation"] {
        assert!(tuned[draw]["cert_global"].is_u64());
        assert!(tuned[draw]["cert_q_box"].is_null());
    }

    // --seed fixes everything: one worker gives the same gains, bit for bit.
    let mut one = args.to_vec();
    one.extend(["--jobs", "1"]);
    one.retain(|a| *a != "--ssv" && *a != "tuned.ssv");
    let again = json(&run_ok(&one, d));
    assert_eq!(again["tuned"], o["tuned"]);
    assert_eq!(again["history"], o["history"]);

    // The .ssv round-trips through simulate: the same CSV as the printed --set lines.
    let ssp = ssp();
    let ssp = ssp.to_str().expect("UTF-8");
    let common = [
        "simulate",
        ssp,
        "--scenario",
        "fig4-tracking",
        "--stop-time",
        "11",
        "--quiet",
        "--no-fmu-warnings",
    ];
    let mut with_ssv = common.to_vec();
    with_ssv.extend([
        "--parameters",
        "controller=tuned.ssv",
        "--output",
        "ssv.csv",
    ]);
    run_ok(&with_ssv, d);
    let sets: Vec<String> = o["set"]
        .as_array()
        .expect("set")
        .iter()
        .map(|s| s.as_str().expect("text").to_owned())
        .collect();
    assert_eq!(sets.len(), 16);
    let mut with_set: Vec<&str> = common.to_vec();
    for s in &sets {
        with_set.extend(["--set", s.as_str()]);
    }
    with_set.extend(["--output", "set.csv"]);
    run_ok(&with_set, d);
    let (a, b) = (
        std::fs::read(d.join("ssv.csv")).expect("csv"),
        std::fs::read(d.join("set.csv")).expect("csv"),
    );
    assert!(a == b, "the .ssv and the --set lines give different runs");
    // And that run is not the start's: the gains did reach the controller.
    let mut plain = common.to_vec();
    plain.extend(["--output", "start.csv"]);
    run_ok(&plain, d);
    assert!(std::fs::read(d.join("start.csv")).expect("csv") != a);
}

#[test]
fn the_certificate_constraint_holds_on_the_result() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    // The paper's Fig. 2 gains are certified over |q_i| <= 0.57 rad on the nominal plant.
    let spec = small_spec(d, "fig2.toml", "fig2-rise", "");
    let text = run_ok(
        &[
            "tune",
            "--optimize",
            spec.to_str().expect("UTF-8"),
            "--budget",
            "28",
            "--q-box",
            "0.5",
            "--margin",
            "0.05",
            "--validation-samples",
            "4",
            "--json",
            "--quiet",
        ],
        d,
    );
    let o = json(&text);
    assert_eq!(o["q_box"], 0.5);
    let runs = o["tuning_runs"].as_u64().expect("runs");
    let history = o["history"].as_array().expect("history");
    assert_eq!(o["feasible"], true, "{text}");
    let tuned = set(&o, "tuned");
    assert_eq!(
        tuned["tuning"]["cert_q_box"].as_u64(),
        Some(runs),
        "every tuning run's plant certified over the box with the margin"
    );
    let best = &history[o["best"].as_u64().expect("best") as usize];
    assert_eq!(best["certified_runs"].as_u64(), Some(runs));
    // The constraint is active: candidates within the TV(u) limit were turned down for it.
    let limit = num(&o["tv_limit"]);
    assert!(
        history.iter().any(|c| num(&c["p95_tv"]) <= limit
            && c["certified_runs"].as_u64() < Some(runs)
            && c["feasible"] == false),
        "no candidate was refused by the certificate: the test does not test it"
    );
    // The tuned set's smallest certified box over the tuning runs covers the box.
    assert!(num(&tuned["tuning"]["min_certified_box"]) >= 0.5);
}

#[test]
fn a_spec_with_a_tune_table_is_a_sweep_spec() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let spec = small_spec(
        d,
        "t.toml",
        "fig2-rise",
        "[tune]\nbudget = 19\n[tune.bounds]\nK_rho = [10, 100]\n",
    );
    run_ok(
        &[
            "sweep",
            spec.to_str().expect("UTF-8"),
            "--output",
            "runs.csv",
            "--quiet",
        ],
        d,
    );
    let table = std::fs::read_to_string(d.join("runs.csv")).expect("table");
    assert_eq!(table.lines().count(), 5, "{table}");
}

#[test]
fn bad_bounds_and_specs_are_refused_with_clear_messages() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let good = small_spec(d, "good.toml", "fig4-tracking", "");
    let good = good.to_str().expect("UTF-8");
    let refused = |args: &[&str], exit: i32, words: &[&str]| {
        let o = rise_cosim(args, d);
        let e = stderr(&o);
        assert_eq!(code(&o), exit, "{args:?}: {e}");
        for w in words {
            assert!(e.contains(w), "{args:?}: `{w}` not in:\n{e}");
        }
    };
    // Flags (usage errors, exit 2).
    for (bound, words) in [
        ("K1=500:1", "above the upper bound"),
        ("K_rho=-1:10", "negative"),
        ("alpha=0:10", "alpha must stay positive"),
        ("K4=1:10", "not a tuned gain"),
        ("K1=1-10", "NAME=LO:HI"),
    ] {
        refused(&["tune", "--optimize", good, "--bound", bound], 2, &[words]);
    }
    refused(
        &["tune", "--scenario", "fig2-rise", "--budget", "10"],
        2,
        &["--optimize"],
    );
    refused(
        &["tune", "--optimize", good, "--scenario", "fig2-rise"],
        2,
        &["cannot be used with"],
    );
    // Settings that cannot work (exit 3), each naming what is wrong.
    refused(
        &["tune", "--optimize", good, "--budget", "5"],
        3,
        &["--budget 5", "at least"],
    );
    refused(
        &["tune", "--optimize", good, "--q-box=-1"],
        3,
        &["--q-box", "positive"],
    );
    for (name, extra, section, words) in [
        (
            "bounds.toml",
            "[tune.bounds]\nK2 = [50, 5]\n",
            "",
            vec!["bounds.toml", "[tune] bounds.K2", "above the upper bound"],
        ),
        (
            "key.toml",
            "[tune]\nbudjet = 30\n",
            "",
            vec!["key.toml", "unknown key `budjet`", "budget"],
        ),
        (
            "fixed.toml",
            "[tune.bounds]\nalpha = [10, 10]\nK1 = [10, 10]\nK2 = [10, 10]\nK3 = [25, 25]\nK_I = [30, 30]\nK_rho = [120, 120]\n",
            "",
            vec!["nothing to tune"],
        ),
        (
            "metrics.toml",
            "[metrics]\nfinal_q1 = \"final(plant.q[1])\"\n",
            "",
            vec!["metrics.toml", "[metrics] is not used"],
        ),
        (
            "short.toml",
            "",
            "stop_time = 8.0\n",
            vec!["short.toml", "must go past 10 s"],
        ),
        (
            "gridded.toml",
            "[grid]\n\"controller.K_rho[1]\" = [50, 120]\n",
            "",
            vec!["gridded.toml", "`controller.K_rho[1]` is a tuned gain"],
        ),
        (
            "typo.toml",
            "[set]\n\"controller.K_rhoo[1]\" = 50\n",
            "",
            vec!["typo.toml", "K_rhoo"],
        ),
    ] {
        let path = small_spec(d, name, "fig4-tracking", extra);
        if !section.is_empty() {
            let text = std::fs::read_to_string(&path).expect("spec");
            let text = text.replace("stop_time = 11.0\n", section);
            std::fs::write(&path, text).expect("spec");
        }
        refused(
            &["tune", "--optimize", path.to_str().expect("UTF-8")],
            3,
            &words,
        );
    }
    // Not the closed loop.
    let fmu = project_fmus::fmu_path("Dahlquist");
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        format!(
            "system = {:?}\nstop_time = 11.0\n",
            fmu.display().to_string()
        ),
    )
    .expect("spec");
    refused(
        &["tune", "--optimize", other.to_str().expect("UTF-8")],
        3,
        &["needs the closed loop"],
    );
}
