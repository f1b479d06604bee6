//! `rise-cosim gains --plant MODEL`: the chain of 3 gets PendulumPlant's certificate (same
//! text after one line naming the mapping, same JSON, and its `plant.*` names map onto Table
//! I's), a chain of another length gets the class's constants and Proposition 1's conditions
//! for n joints with the controller's gains, the arm is refused with the
//! reason (its M depends on q), an unknown model or chain variable is refused by name, and the
//! default is still PendulumPlant.

#[path = "support/cli.rs"]
mod cli;
use cli::{code, rise_cosim, stderr, stdout};

fn gains(args: &[&str]) -> std::process::Output {
    let mut all = vec!["gains"];
    all.extend_from_slice(args);
    rise_cosim(&all, &std::env::temp_dir())
}

fn ok(args: &[&str]) -> String {
    let o = gains(args);
    assert_eq!(code(&o), 0, "gains {args:?}:\n{}", stderr(&o));
    stdout(&o)
}

#[test]
fn a_chain_of_three_has_the_plants_certificate() {
    let plant = ok(&[]);
    assert_eq!(
        ok(&["--plant", "PendulumPlant"]),
        plant,
        "the default is the plant"
    );
    let chain = ok(&["--plant", "PendulumChain_n3"]);
    let (first, rest) = chain.split_once('\n').unwrap();
    assert!(
        first.starts_with("PendulumChain_n3 is PendulumPlant"),
        "{first}"
    );
    assert_eq!(rest, plant);
    assert_eq!(
        ok(&["--plant", "PendulumChain_n3", "--json"]),
        ok(&["--json"])
    );
    // The chain's names for Table I's springs.
    assert_eq!(
        ok(&[
            "--plant",
            "PendulumChain_n3",
            "--json",
            "--set",
            "plant.k_s[2]=12",
            "--set",
            "plant.l_s1[2]=0.3",
            "--set",
            "controller.K1[1]=20",
        ]),
        ok(&[
            "--json",
            "--set",
            "plant.k_R=12",
            "--set",
            "plant.l_R2=0.3",
            "--set",
            "controller.K1[1]=20",
        ])
    );
}

#[test]
fn a_longer_chain_gets_the_n_joint_conditions_and_a_verdict() {
    let text = ok(&["--plant", "PendulumChain_n2", "--set", "plant.m[2]=0.3"]);
    assert!(
        text.starts_with("PendulumChain_n2: the paper's class with n = 2"),
        "{text}"
    );
    assert!(
        text.contains("k_g1 = n max|dg_i/dq_j|        = 2 x "),
        "{text}"
    );
    assert!(text.contains("sqrt(n) = 1.414214 in (48), (49)"), "{text}");
    assert!(text.contains("  (45) "), "{text}");
    assert!(text.contains("Verdict (Proposition 1): "), "{text}");
    assert!(text.contains("--set controller.cert_M[2]="), "{text}");
    assert!(
        !text.contains("until the controller has n joints"),
        "{text}"
    );
    let json = ok(&["--plant", "PendulumChain_n2", "--json"]);
    for key in [
        "\"plant\": \"PendulumChain_n2\"",
        "\"n\": 2",
        "\"conditions_evaluated\": true",
        "\"k_g1\": ",
        "\"k_g2\": ",
        "\"lambda_min_m\": 0.103125",
        "\"lambda_max_m\": 0.1359375",
        "\"holds\": false",
        "\"id\": \"45\"",
    ] {
        assert!(json.contains(key), "{key} in {json}");
    }
    // The controller's gains enter: K_I above k_g1 on both joints clears (45).
    let strong = ok(&[
        "--plant",
        "PendulumChain_n2",
        "--set",
        "controller.K_I[1]=2000",
        "--set",
        "controller.K_I[2]=2000",
    ]);
    assert!(strong.contains("  (45) ok "), "{strong}");
    // A controller index beyond n is refused by name.
    let o = gains(&["--plant", "PendulumChain_n2", "--set", "controller.K1[3]=5"]);
    assert_eq!(code(&o), 3);
    assert!(stderr(&o).contains("expected [1] .. [2]"), "{}", stderr(&o));
}

#[test]
fn the_arm_is_refused_with_the_reason() {
    let o = gains(&["--plant", "TwoLinkArm"]);
    assert_eq!(code(&o), 3);
    let err = stderr(&o);
    assert!(
        err.contains("Proposition 1 does not cover TwoLinkArm"),
        "{err}"
    );
    assert!(err.contains("M(q) depends on q"), "{err}");
    assert!(stdout(&o).is_empty());
}

#[test]
fn unknown_models_and_chain_variables_are_refused_by_name() {
    let o = gains(&["--plant", "PendulumChain_nX"]);
    assert_eq!(code(&o), 3);
    assert!(
        stderr(&o).contains("--plant PendulumChain_nX"),
        "{}",
        stderr(&o)
    );
    let o = gains(&["--plant", "PendulumChain_n6", "--set", "plant.k_L=3"]);
    assert_eq!(code(&o), 3);
    assert!(
        stderr(&o).contains("`k_L` is not a variable of PendulumChain_n6"),
        "{}",
        stderr(&o)
    );
    let o = gains(&["--plant", "PendulumChain_n6", "--set", "plant.x_s[2]=0.5"]);
    assert_eq!(code(&o), 3);
    assert!(stderr(&o).contains("x_s[2] = 0.5"), "{}", stderr(&o));
}
