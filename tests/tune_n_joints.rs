//! `rise-cosim tune --optimize` on a loop of n joints: on ArmLoop.ssp (TwoLinkArm +
//! RiseController_n2) it tunes two joints' gains, gives the same gains twice, improves the
//! objective over its start on the tuning draw within the TV(u) budget, prints the
//! validation draw, and says that the certificate is not evaluated (Proposition 1 does not
//! cover the arm), refusing --q-box with the reason; on ClosedLoop.ssp the JSON keeps its
//! three-joint form.

#[path = "support/project_fmus.rs"]
mod project_fmus;

#[path = "support/cli.rs"]
mod cli;
use cli::{code, rise_cosim, stderr, stdout};

use std::path::{Path, PathBuf};

use serde_json::Value;

/// 4 uncertain arms over 11 s (the TV(u) window [10, 20] s needs runs past 10 s).
fn arm_spec(dir: &Path) -> PathBuf {
    let text = format!(
        "system = {:?}\nscenario = \"arm-tracking\"\nstop_time = 11.0\nsamples = 4\nseed = 7\n\
         [tune]\nvalidation_samples = 4\n\
         [sample]\n\"plant.m[2]\" = {{ scale = [0.8, 1.2] }}\n\
         \"plant.I[1]\" = {{ scale = [0.8, 1.2] }}\n\
         \"plant.dist_amp[1]\" = {{ scale = [0.5, 1.5] }}\n\
         \"plant.dist_phase[2]\" = {{ uniform = [0.0, 6.28] }}\n",
        project_fmus::system_path("ArmLoop").display().to_string()
    );
    let path = dir.join("arm.toml");
    std::fs::write(&path, text).expect("write spec");
    path
}

fn run_ok(args: &[&str], cwd: &Path) -> String {
    let o = rise_cosim(args, cwd);
    assert_eq!(code(&o), 0, "rise-cosim {args:?} failed:\n{}", stderr(&o));
    stdout(&o)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn the_arms_gains_are_tuned_deterministically_without_a_certificate() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let spec = arm_spec(d);
    let spec = spec.to_str().expect("UTF-8");
    // Three tuned values (alpha, K2, K3 fixed): CMA-ES's population is 7, so budget 8 is the
    // start and one generation.
    let common = [
        "tune",
        "--optimize",
        spec,
        "--budget",
        "8",
        "--bound",
        "alpha=10:10",
        "--bound",
        "K2=10:10",
        "--bound",
        "K3=25:25",
        "--quiet",
        "--jobs",
        "2",
    ];
    let mut first = common.to_vec();
    first.extend(["--json", "--ssv", "a.ssv"]);
    let json: Value = serde_json::from_str(&run_ok(&first, d)).expect("JSON");
    let mut second = common.to_vec();
    second.extend(["--ssv", "b.ssv"]);
    let text = run_ok(&second, d);

    // The same gains twice.
    let (a, b) = (
        std::fs::read(d.join("a.ssv")).expect("a.ssv"),
        std::fs::read(d.join("b.ssv")).expect("b.ssv"),
    );
    assert_eq!(a, b, "the same command gives the same gains");
    let a = String::from_utf8(a).expect("UTF-8");
    assert!(a.contains("name=\"K_rho[2]\"") && !a.contains("[3]"), "{a}");

    // Two joints: every gain array has two values.
    let tuned = &json["tuned"];
    for g in ["K1", "K2", "K3", "K_I", "K_rho"] {
        assert_eq!(tuned[g].as_array().map(Vec::len), Some(2), "{g}: {tuned}");
    }
    // The result improves on the start on the tuning draw and keeps the TV(u) budget.
    let history = json["history"].as_array().expect("history");
    assert_eq!(history.len(), 8);
    let best = &history[json["best"].as_u64().expect("best") as usize];
    assert_eq!(best["feasible"], true);
    assert!(
        num(&best["p95_error"]) < num(&history[0]["p95_error"]),
        "best {best} vs start {}",
        history[0]
    );
    assert!(num(&best["p95_tv"]) <= num(&json["tv_limit"]));
    // The certificate is not evaluated, and the output says why.
    let why = json["certificate_not_evaluated"]
        .as_str()
        .expect("a reason");
    assert!(why.contains("M(q) depends on q"), "{why}");
    let tuned_set = json["sets"]
        .as_array()
        .expect("sets")
        .iter()
        .find(|s| s["name"] == "tuned")
        .expect("the tuned set");
    assert!(tuned_set["tuning"]["cert_global"].is_null());
    assert!(
        text.contains("validation draw (seed 4294967303, 4 runs)"),
        "{text}"
    );
    assert!(
        text.contains("certificate: not evaluated (Proposition 1 does not cover this loop"),
        "{text}"
    );
    assert!(
        text.contains("note: the certificate is not evaluated"),
        "{text}"
    );
    assert!(text.contains("--set controller.K_rho[2]="), "{text}");

    // The certificate constraint cannot be asked for the arm.
    let o = rise_cosim(&["tune", "--optimize", spec, "--q-box", "1", "--quiet"], d);
    assert_eq!(code(&o), 3, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the certificate constraint cannot be evaluated")
            && stderr(&o).contains("M(q) depends on q"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_three_joint_loop_keeps_its_form() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let text = format!(
        "system = {:?}\nscenario = \"fig4-tracking\"\nstop_time = 11.0\nsamples = 2\nseed = 3\n\
         [tune]\nvalidation_samples = 2\n\
         [sample]\n\"plant.m[1]\" = {{ scale = [0.8, 1.2] }}\n",
        project_fmus::system_path("ClosedLoop")
            .display()
            .to_string()
    );
    std::fs::write(d.join("fig4.toml"), text).expect("spec");
    // One tuned value (K_rho, per joint: three), the others fixed: population 7, budget 8.
    let mut args = vec![
        "tune",
        "--optimize",
        "fig4.toml",
        "--budget",
        "8",
        "--per-joint",
    ];
    for b in [
        "alpha=10:10",
        "K1=10:10",
        "K2=10:10",
        "K3=25:25",
        "K_I=30:30",
    ] {
        args.extend(["--bound", b]);
    }
    args.extend(["--q-box", "1", "--quiet", "--json"]);
    let json: Value = serde_json::from_str(&run_ok(&args, d)).expect("JSON");
    assert!(json.get("certificate_not_evaluated").is_none(), "{json}");
    let names: Vec<&str> = json["dimensions"]
        .as_array()
        .expect("dimensions")
        .iter()
        .map(|d| d["name"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["K_rho[1]", "K_rho[2]", "K_rho[3]"]);
    assert_eq!(json["tuned"]["K_rho"].as_array().map(Vec::len), Some(3));
    for set in json["sets"].as_array().expect("sets") {
        for draw in ["tuning", "validation"] {
            for key in [
                "cert_global",
                "cert_own_box",
                "cert_q_box",
                "with_certified_box",
            ] {
                assert!(set[draw][key].is_u64(), "{draw} {key}: {}", set[draw]);
            }
        }
    }
    let history = json["history"].as_array().expect("history");
    assert!(history.iter().all(|c| c["certified_runs"].is_u64()));
}
