//! Proposition 1 for chains of n joints (`certificate::joints`): at n = 3 the n-joint path
//! (the chain's constants, the run-time sized gains, the dispatch to the conditions for
//! three joints) gives PendulumPlant's certificate: every condition's sides, margin and
//! verdict bit for bit, the same k_rho_min and certified box, for Table I and a varied
//! plant, over the torus and a box; controller settings are read for n joints and refused
//! by name beyond n.

use std::f64::consts::PI;

use certificate::joints::{ChainCertificate, ChainProblem, GainsN, chain_settings};
use certificate::{Certificate, GridOptions, Problem, cli::settings};

fn bits(x: f64) -> u64 {
    x.to_bits()
}

#[test]
fn a_chain_of_three_through_the_n_joint_path_is_the_plants_certificate() {
    // Plant settings by both models' names, and non-default gains on one joint.
    let cases: [(&[&str], &[&str]); 3] = [
        (&[], &[]),
        (
            &["plant.m[2]=0.25", "plant.k_L=12", "plant.l_R3=0.2"],
            &["plant.m[2]=0.25", "plant.k_s[1]=12", "plant.l_s2[2]=0.2"],
        ),
        (
            &[
                "controller.K_I[2]=300",
                "controller.K_rho[3]=2000",
                "controller.reference=zero",
            ],
            &[
                "controller.K_I[2]=300",
                "controller.K_rho[3]=2000",
                "controller.reference=zero",
            ],
        ),
    ];
    for (plant_items, chain_items) in cases {
        let plant = settings(plant_items).expect("plant settings");
        let chain = chain_settings(3, chain_items).expect("chain settings");
        let boxes: &[f64] = if plant_items.is_empty() {
            &[PI, 0.8]
        } else {
            &[PI]
        };
        for &r in boxes {
            let grid = GridOptions::coarse();
            let want = Certificate::new(&Problem {
                q_box: r,
                grid,
                ..plant.problem.clone()
            });
            let got = ChainCertificate::new(&chain, r, grid).expect("n = 3 is evaluated");
            assert_eq!(got.eval.conditions.len(), want.eval.conditions.len());
            for (g, w) in got.eval.conditions.iter().zip(&want.eval.conditions) {
                assert_eq!(g.id, w.id);
                assert_eq!(
                    (bits(g.lhs), bits(g.rhs), bits(g.margin), g.holds),
                    (bits(w.lhs), bits(w.rhs), bits(w.margin), w.holds),
                    "({}) for {plant_items:?}, R = {r}",
                    g.id
                );
            }
            assert_eq!(got.eval.holds, want.eval.holds);
            assert_eq!(bits(got.eval.k_rho_min), bits(want.eval.k_rho_min));
            assert_eq!(got.eval.q_eigenvalues, want.eval.q_eigenvalues);
            assert_eq!(got.certified_box, want.certified_box, "{plant_items:?}");
            assert_eq!(got.problem.d_1m, want.d_1m);
        }
    }
}

#[test]
fn controller_settings_are_read_for_n_joints() {
    let s = chain_settings(
        6,
        &[
            "controller.K_I[6]=300",
            "controller.alpha=4",
            "controller.ref_amp[5]=0.2",
            "controller.law=1",
            "controller.reference=2",
        ],
    )
    .expect("settings");
    assert_eq!(s.gains.k_i, [30.0, 30.0, 30.0, 30.0, 30.0, 300.0]);
    assert_eq!(s.gains.alpha, 4.0);
    assert_eq!(s.reference.amp, [1.0, 0.5, 0.3, 1.0, 0.2, 0.3]);
    assert_eq!(GainsN::defaults(6).n(), 6);
    let e = chain_settings(2, &["controller.K1[3]=1"]).unwrap_err();
    assert!(e.contains("expected [1] .. [2]"), "{e}");
    let e = chain_settings(2, &["controller.K1=1"]).unwrap_err();
    assert!(e.contains("needs an index [1..2]"), "{e}");
    let e = chain_settings(2, &["controller.cert_k_g1=1"]).unwrap_err();
    assert!(e.contains("what `gains` computes"), "{e}");
    // Strong gains certify the six pendulums' stabilisation; Fig. 4's do not ((45): K_I is
    // below k_g1).
    let mut items: Vec<String> = vec!["controller.reference=zero".into()];
    for i in 1..=6 {
        for (g, v) in [("K_I", 3000), ("K1", 100), ("K3", 100), ("K_rho", 300)] {
            items.push(format!("controller.{g}[{i}]={v}"));
        }
    }
    let items: Vec<&str> = items.iter().map(String::as_str).collect();
    let strong = ChainProblem::new(&chain_settings(6, &items).unwrap()).unwrap();
    assert!(strong.holds(&strong.settings.gains, PI, GridOptions::coarse()));
    let fig4 =
        ChainProblem::new(&chain_settings(6, &["controller.reference=zero"]).unwrap()).unwrap();
    let b = fig4.bounds(PI, GridOptions::coarse());
    let e = fig4.evaluate(&fig4.settings.gains, &b, None);
    assert!(!e.holds);
    assert!(e.violated().any(|c| c.id == "45"));
    // The margin inflates k_g1: (45) fails for K_I between k_g1 and 1.1 k_g1.
    let mut g = fig4.settings.gains.clone();
    g.k_i = vec![b.k_g1 * 1.05; 6];
    let c45 = |m| {
        fig4.evaluate(&g, &b, m)
            .conditions
            .into_iter()
            .find(|c| c.id == "45")
            .unwrap()
            .holds
    };
    assert!(c45(None) && !c45(Some(0.1)));
}
