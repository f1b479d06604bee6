//! Each condition on a hand-checked case (computed on paper below), then perturbed to fail;
//! tune's output passes the certificate.

use certificate::tune::{TuneRequest, set_arguments, ssv, tune};
use certificate::{
    Certificate, Gains, GridOptions, Problem, Reference, Scalars, SignalNorms, evaluate,
};

/// J = 0.1, D = 0, k_g1 = 1, k_g2 = 2, every reference norm 1, ‖ḋ‖ = ‖d̈‖ = 1. By hand:
/// ḟ bound = 0.1 + √3 + 1, f̈ bound = 0.1 + √3 + 2 + 1.
fn scalars(friction: f64) -> Scalars {
    Scalars {
        inertia: [0.1; 3],
        friction: [friction; 3],
        lambda_min_m: 0.1,
        lambda_max_m: 0.1,
        lambda_min_d: friction,
        lambda_max_d: friction,
        k_g1: 1.0,
        k_g2: 2.0,
        norms: SignalNorms {
            qd_dot_m: 1.0,
            qd_1m: [1.0; 5],
            d_dot_1m: 1.0,
            d_ddot_1m: 1.0,
        },
    }
}

fn base() -> Gains {
    Gains {
        alpha: 1.0,
        k1: [5.0; 3],
        k2: [5.0; 3],
        k3: [1.0; 3],
        k_i: [20.0; 3],
        k_rho: [10.0; 3],
    }
}

fn get<'a>(e: &'a certificate::Evaluation, id: &str) -> &'a certificate::Condition {
    e.conditions.iter().find(|c| c.id == id).unwrap()
}

fn failing(g: &Gains, s: &Scalars) -> Vec<&'static str> {
    evaluate(g, s).violated().map(|c| c.id).collect()
}

#[test]
fn hand_checked_case_passes_with_the_values_worked_out_by_hand() {
    let s = scalars(0.0);
    let e = evaluate(&base(), &s);
    let r3 = 3f64.sqrt();
    assert!(
        (e.fdot_bound - (1.1 + r3)).abs() < 1e-12 && (e.fddot_bound - (3.1 + r3)).abs() < 1e-12
    );
    // K̄1 = 5 − 0.1 = 4.9, K̄2 = 5 + 0.1 = 5.1.
    let expect = [
        ("37", 24.9, 0.1),
        ("38", 7.1 * 5.1, 1.0),
        ("39", 10.0, 1.1 + r3),
        ("41", 10.2, 1.0),
        ("42", 10.0, 4.2 + 2.0 * r3),
        ("45", 20.0, 1.0),
        ("46", 4.9, 0.1),
        ("47", 2.0, 0.0),
        ("50", 10.0, 0.8),
        ("51", 5.0, 0.2),
    ];
    for (id, lhs, rhs) in expect {
        let c = get(&e, id);
        assert!(
            (c.lhs - lhs).abs() < 1e-12 && (c.rhs - rhs).abs() < 1e-12,
            "({id}): {c:?}"
        );
        assert!(c.holds && (c.margin - (lhs - rhs)).abs() < 1e-12);
    }
    // k̄_g2 = α k_g1 + k_g2 ‖q̇_d‖ = 3; Q = [[38, −1, −3], [−1, 9.6, −3], [−3, −3, 2]], det 281.2.
    let q = [[38.0, -1.0, -3.0], [-1.0, 9.6, -3.0], [-3.0, -3.0, 2.0]];
    let worst = (0..9)
        .map(|k| (e.q[k / 3][k % 3] - q[k / 3][k % 3]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "{:?}", e.q);
    let det: f64 = e.q_eigenvalues.iter().product();
    assert!((det - 281.2).abs() < 1e-9, "{det}");
    // The printed signs give det 317.2 (= 281.2 + 4·1·3·3).
    let det_p: f64 = e.q_printed_eigenvalues.iter().product();
    assert!((det_p - 317.2).abs() < 1e-9, "{det_p}");
    assert!(e.holds);
    assert!((e.k_rho_min - (4.2 + 2.0 * r3)).abs() < 1e-12);
}

#[test]
fn each_condition_fails_on_a_hand_checked_perturbation() {
    let s = scalars(0.0);
    let with = |f: &dyn Fn(&mut Gains)| {
        let mut g = base();
        f(&mut g);
        g
    };
    // K_ρ = 5: 5 > 2.83 but 5 < 7.66.
    assert_eq!(failing(&with(&|g| g.k_rho = [5.0; 3]), &s), vec!["42"]);
    assert_eq!(
        failing(&with(&|g| g.k_rho = [2.0; 3]), &s),
        vec!["39", "42"]
    );
    // K_I = 0.5 < k_g1: Q11 < 0.
    assert_eq!(failing(&with(&|g| g.k_i = [0.5; 3]), &s), vec!["44", "45"]);
    // K3 = 0.1: Q33 = 0.2, Q22·Q33 = 1.92 < k̄² = 9.
    assert_eq!(failing(&with(&|g| g.k3 = [0.1; 3]), &s), vec!["44"]);
    assert_eq!(failing(&with(&|g| g.k3 = [0.0; 3]), &s), vec!["44", "47"]);
    // K1 = 0.15: K̄1 = 0.05 < 0.1 and 0.15 < 0.2.
    assert_eq!(
        failing(&with(&|g| g.k1 = [0.15; 3]), &s),
        vec!["44", "46", "51"]
    );
    // K2 = 0.35: K̄2 = 0.45, 2·0.45 < 1, 0.7 < 0.8, but (38) 2.45·0.45 > 1.
    assert_eq!(failing(&with(&|g| g.k2 = [0.35; 3]), &s), vec!["41", "50"]);
    // K1 = 0.1, K_I = 0.05: α K̄1 + K_I = 0.05 < 0.1.
    let f = failing(
        &with(&|g| {
            g.k1 = [0.1; 3];
            g.k_i = [0.05; 3];
        }),
        &s,
    );
    assert!(f.contains(&"37"), "{f:?}");
    // D = 1: K̄2 = 0.5 − 1 + 0.1 < 0.
    let f = failing(&with(&|g| g.k2 = [0.5; 3]), &scalars(1.0));
    assert!(f.contains(&"36") && f.contains(&"41"), "{f:?}");
}

#[test]
fn the_sign_of_q_off_diagonals_matters() {
    // K_I = 5.25: Q11 = 8.5; det (derived) = 8.5·10.2 − 106.4 < 0 < 8.5·10.2 − 70.4 (printed).
    let s = scalars(0.0);
    let e = evaluate(
        &Gains {
            k_i: [5.25; 3],
            ..base()
        },
        &s,
    );
    assert!(
        e.q_printed_eigenvalues[0] > 0.0,
        "{:?}",
        e.q_printed_eigenvalues
    );
    assert!(e.q_eigenvalues[0] < 0.0);
    assert!(!get(&e, "44").holds && !e.holds);
}

#[test]
fn tuned_gains_pass_the_certificate_with_their_margin() {
    let problem = Problem {
        reference: Reference::Zero,
        grid: GridOptions {
            points: 21,
            starts: 2,
        },
        ..Problem::default()
    };
    let cert = Certificate::new(&problem);
    assert!(!cert.eval.holds, "the paper's gains fail globally");
    for req in [
        TuneRequest {
            alpha: 10.0,
            k1: None,
            k3: None,
            margin: 0.1,
        },
        TuneRequest {
            alpha: 10.0,
            k1: Some(10.0),
            k3: None,
            margin: 0.1,
        },
        TuneRequest {
            alpha: 10.0,
            k1: None,
            k3: Some(25.0),
            margin: 0.2,
        },
        TuneRequest {
            alpha: 2.0,
            k1: Some(50.0),
            k3: Some(400.0),
            margin: 0.0,
        },
    ] {
        let t = tune(&req, &cert.scalars).unwrap_or_else(|e| panic!("{req:?}: {e}"));
        assert!(t.nominal.holds && t.inflated.holds, "{req:?}");
        if let Some(k1) = req.k1 {
            assert_eq!(t.gains.k1, [k1; 3]);
        }
        // The tuned gains through the full certificate, as `gains` would run it.
        let again = Certificate::new(&Problem {
            gains: t.gains,
            ..problem.clone()
        });
        assert!(
            again.eval.holds,
            "{req:?}: {:?}",
            again.eval.violated().collect::<Vec<_>>()
        );
        assert!(again.eval.k_rho_min * (1.0 + req.margin) <= t.gains.k_rho[0] * (1.0 + 1e-12));
        let args = set_arguments(&t.gains, "controller");
        assert_eq!(args.len(), 16);
        assert!(args[1].starts_with("controller.K1[1]="));
        let x = ssv(&t.gains, "tuned");
        assert!(x.contains("<ssv:Parameter name=\"K_rho[3]\"><ssv:Real value=\""));
    }
    // Impossible with these fixed gains: K1 too small for (51).
    let err = tune(
        &TuneRequest {
            alpha: 10.0,
            k1: Some(1.0),
            k3: None,
            margin: 0.1,
        },
        &cert.scalars,
    )
    .unwrap_err();
    assert!(err.contains("(51)"), "{err}");
}
