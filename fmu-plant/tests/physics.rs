//! Integration tests of the plant's physics (`fmu_plant::physics`) and of its integrator
//! (`fmu_plant::ode`): derivatives against differences, energy conservation, observed
//! order of convergence, adaptive accuracy over the 20 s closed loops, determinism, and the
//! refusal of meaningless parameters.

mod common;

use common::{LAWS, Law, Method, controller, initial_state, max_angle_difference, run_loop};
use fmu_plant::ode::{self, DEFAULT_TOLERANCE, OdeStats, Tolerance};
use fmu_plant::physics::{Disturbance, PlantParams};

/// splitmix64: a tiny deterministic PRNG, so the random samples are the same on every run.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let unit = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// Random but valid parameters, so that a swapped index or length (invisible with Table I,
/// where all spring attachment distances are 0.40 m and all rods 0.75 m) shows up.
fn random_params(rng: &mut SplitMix64) -> PlantParams {
    let mut p = PlantParams::default();
    for i in 0..3 {
        p.m[i] = rng.uniform(0.05, 1.0);
        p.m0[i] = rng.uniform(0.0, 1.0);
        p.l[i] = rng.uniform(0.3, 1.2);
        p.l0[i] = rng.uniform(0.0, 1.2);
    }
    p.k_l = rng.uniform(0.0, 40.0);
    p.k_r = rng.uniform(0.0, 40.0);
    p.l_l0 = rng.uniform(0.3, 1.5);
    p.l_r0 = rng.uniform(0.3, 1.5);
    p.l_l1 = rng.uniform(0.1, 0.6);
    p.l_l2 = rng.uniform(0.1, 0.6);
    p.l_r2 = rng.uniform(0.1, 0.6);
    p.l_r3 = rng.uniform(0.1, 0.6);
    p.x_l = p.l_l1 + p.l_l2 + rng.uniform(0.1, 1.0);
    p.x_r = p.l_r2 + p.l_r3 + rng.uniform(0.1, 1.0);
    p.g = rng.uniform(0.0, 20.0);
    p.validate().expect("random parameters are valid");
    p
}

/// 1000 samples: the first 500 with Table I, the rest with random parameters; q anywhere in
/// [−2π, 2π]³ (several turns: the model is periodic but the code must not assume |θ| < π).
fn samples() -> Vec<(PlantParams, [f64; 3])> {
    let mut rng = SplitMix64(0x5EED_0001);
    (0..1000)
        .map(|k| {
            let p = if k < 500 {
                PlantParams::default()
            } else {
                random_params(&mut rng)
            };
            let tau = std::f64::consts::TAU;
            let q = [
                rng.uniform(-tau, tau),
                rng.uniform(-tau, tau),
                rng.uniform(-tau, tau),
            ];
            (p, q)
        })
        .collect()
}

/// Five-point central difference of `phi` along coordinate `j` with step `delta`:
/// `(−φ(+2δ) + 8φ(+δ) − 8φ(−δ) + φ(−2δ)) / 12δ`, truncation error `δ⁴/30 · |φ⁽⁵⁾|`.
fn five_point(phi: impl Fn(&[f64; 3]) -> f64, q: &[f64; 3], j: usize, delta: f64) -> f64 {
    let at = |s: f64| {
        let mut qq = *q;
        qq[j] += s * delta;
        phi(&qq)
    };
    (-at(2.0) + 8.0 * at(1.0) - 8.0 * at(-1.0) + at(-2.0)) / (12.0 * delta)
}

/// Step of the difference quotients: it balances the truncation error `δ⁴/30 · |φ⁽⁵⁾|`
/// (≈ 3e-14 · |φ⁽⁵⁾|) against the rounding error `≈ 1.5 · ε · |φ| / δ` (≈ 3e-13 · |φ|).
const DELTA: f64 = 1e-3;

/// Bound for a difference against the analytic derivative: `|φ|` and `|φ⁽⁵⁾|` are below
/// about `S = Σ h_i + k_L (ℓ_L + l_L0)² + k_R (ℓ_R + l_R0)²`-sized quantities (each derivative of a
/// term `h cos θ` or of a spring energy brings at most a factor of order one for these
/// lengths), so the two terms above stay below `~1e-12 · S`; the bound allows 1e-10 · S,
/// a margin of about 100 for the constants hidden in "of order one" (measured worst: 4e-13 · S
/// for g, 5e-12 · S for G, whose differences are taken of g). A wrong sign, index or factor
/// anywhere gives an error of order `S`.
fn scale(p: &PlantParams) -> f64 {
    let h: f64 = p.h().iter().sum();
    let reach_l = p.x_l + p.l_l1 + p.l_l2;
    let reach_r = p.x_r + p.l_r2 + p.l_r3;
    1.0 + h + p.k_l * (reach_l + p.l_l0).powi(2) + p.k_r * (reach_r + p.l_r0).powi(2)
}

#[test]
fn gravity_matches_differences_of_the_potential() {
    let mut worst = 0.0f64;
    for (p, q) in samples() {
        let g = p.gravity(&q);
        for (j, &gj) in g.iter().enumerate() {
            let fd = five_point(|q| p.potential(q), &q, j, DELTA);
            let rel = (fd - gj).abs() / scale(&p);
            assert!(
                rel < 1e-10,
                "g[{j}] at q = {q:?}: analytic {gj} vs difference {fd}, {p:?}"
            );
            worst = worst.max(rel);
        }
    }
    eprintln!("gravity vs differences of U: worst error / scale = {worst:.2e}");
}

#[test]
fn jacobian_matches_differences_of_gravity() {
    let mut worst = 0.0f64;
    for (p, q) in samples() {
        let jac = p.gravity_jacobian(&q);
        for (i, row) in jac.iter().enumerate() {
            for (j, &gij) in row.iter().enumerate() {
                let fd = five_point(|q| p.gravity(q)[i], &q, j, DELTA);
                let rel = (fd - gij).abs() / scale(&p);
                assert!(
                    rel < 1e-10,
                    "G[{i}][{j}] at q = {q:?}: analytic {gij} vs difference {fd}"
                );
                worst = worst.max(rel);
            }
        }
    }
    eprintln!("G vs differences of g: worst error / scale = {worst:.2e}");
}

/// The potential written a second time from the geometry of Fig. 1 (points in the plane), not
/// from the paper's L11..L22: rod centres and point masses at heights `l_i/2 cos θ_i` and
/// `l_i0 cos θ_i`, spring ends at `base + r (sin θ, cos θ)`.
fn potential_from_geometry(p: &PlantParams, q: &[f64; 3]) -> f64 {
    let base = [0.0, p.x_l, p.x_l + p.x_r];
    let point = |i: usize, r: f64| [base[i] + r * q[i].sin(), r * q[i].cos()];
    let dist = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let mut u = 0.0;
    for i in 0..3 {
        u += p.m[i] * p.g * point(i, p.l[i] / 2.0)[1] + p.m0[i] * p.g * point(i, p.l0[i])[1];
    }
    let left = dist(point(0, p.l_l1), point(1, p.l_l2));
    let right = dist(point(1, p.l_r2), point(2, p.l_r3));
    u + 0.5 * p.k_l * (left - p.l_l0).powi(2) + 0.5 * p.k_r * (right - p.l_r0).powi(2)
}

#[test]
fn potential_matches_the_geometry_of_fig_1() {
    for (p, q) in samples() {
        let (a, b) = (p.potential(&q), potential_from_geometry(&p, &q));
        assert!(
            (a - b).abs() <= 1e-13 * scale(&p),
            "U at {q:?}: {a} vs geometry {b}"
        );
    }
}

/// Adaptive accuracy: at the default tolerance (1e-10) every 20 s closed loop at 1 ms stays
/// within 1e-12 rad of a reference with 16 fixed DOPRI5 substeps per communication step (whose
/// own error is ~16⁵ ≈ 1e6 times smaller than one DOPRI5 step over 1 ms), and each 1 ms step
/// takes one DOPRI5 step (7 evaluations). The contract asks for "far below 1e-8 rad"; the
/// measured error is ~5e-15 rad (rounding), the bound 1e-12 leaves room for another libm.
/// One DOPRI5 step over 1 ms is that accurate because `h ω ≈ 0.01` for this plant, so its
/// local error `~(h ω)⁶/720` is at the rounding level: the tolerance does not bind at 1 ms.
#[test]
fn adaptive_accuracy_over_20_s_closed_loops() {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    for law in LAWS {
        let mut stats = OdeStats::default();
        let tol = Tolerance::uniform(DEFAULT_TOLERANCE);
        let run = run_loop(
            &p,
            &dist,
            Method::Adaptive(tol),
            controller(law, 1e-3),
            20.0,
            1e-3,
            &mut stats,
        );
        let mut ref_stats = OdeStats::default();
        let reference = run_loop(
            &p,
            &dist,
            Method::Fixed(16),
            controller(law, 1e-3),
            20.0,
            1e-3,
            &mut ref_stats,
        );
        let err = max_angle_difference(&run, &reference);
        let per_step = stats.rhs_evals as f64 / 20_000.0;
        eprintln!(
            "{law:?}: max |Δq| = {err:.2e} rad, {per_step:.4} evaluations per step, {stats:?}"
        );
        assert!(err < 1e-12, "{law:?}: max |Δq| = {err:e}");
        assert!(
            per_step < 7.01,
            "{law:?}: {per_step} evaluations per 1 ms step"
        );
        // The loop must really move (not a trivially resting state): the pendulums swing.
        let swing = run.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
        assert!(swing > 0.1, "{law:?}: max |q1| = {swing}");
    }
}

/// Where the tolerance does bind: at a 10 ms communication step one DOPRI5 step per interval
/// no longer meets 1e-10, the integrator takes two or more, and the 20 s Fig. 4 loop still
/// stays within 1e-9 rad of the reference (160 fixed substeps per step); measured ≈ 4e-12.
#[test]
fn adaptive_accuracy_at_10_ms_communication_steps() {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    let law = Law::Rise {
        tracking: true,
        k_rho: 120.0,
    };
    let mut stats = OdeStats::default();
    let tol = Tolerance::uniform(DEFAULT_TOLERANCE);
    let run = run_loop(
        &p,
        &dist,
        Method::Adaptive(tol),
        controller(law, 1e-2),
        20.0,
        1e-2,
        &mut stats,
    );
    let reference = run_loop(
        &p,
        &dist,
        Method::Fixed(160),
        controller(law, 1e-2),
        20.0,
        1e-2,
        &mut OdeStats::default(),
    );
    let err = max_angle_difference(&run, &reference);
    eprintln!("10 ms: max |Δq| = {err:.2e} rad, {stats:?}");
    assert!(
        stats.accepted > 2000,
        "the tolerance should force more than one step per 10 ms: {stats:?}"
    );
    assert!(err < 1e-9, "max |Δq| = {err:e}");
}

/// The reference itself is converged: 16 and 32 substeps per 1 ms agree to far below the
/// 1e-9 rad asserted above.
#[test]
fn reference_solution_is_converged() {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    let law = Law::Rise {
        tracking: true,
        k_rho: 120.0,
    };
    let mut stats = OdeStats::default();
    let a = run_loop(
        &p,
        &dist,
        Method::Fixed(16),
        controller(law, 1e-3),
        20.0,
        1e-3,
        &mut stats,
    );
    let b = run_loop(
        &p,
        &dist,
        Method::Fixed(32),
        controller(law, 1e-3),
        20.0,
        1e-3,
        &mut stats,
    );
    let err = max_angle_difference(&a, &b);
    eprintln!("reference 16 vs 32 substeps: {err:.2e} rad");
    assert!(err < 1e-11, "{err:e}");
}

/// Energy: with D = 0, u = 0 and no disturbance the total energy `T + U` is a constant of
/// motion. Released from q0 the inverted pendulums fall and swing through the bottom for 20 s
/// (|θ̇| up to ~10 rad/s); integrated at 1 ms communication steps at the default tolerance,
/// the energy drift stays below 1e-10 relative (the local error per step is ~1e-12, and
/// errors of an RK method in energy accumulate at most linearly over the 20 000 steps).
#[test]
fn energy_is_conserved_without_friction_and_input() {
    let p = PlantParams {
        d: [0.0; 3],
        ..PlantParams::default()
    };
    let energy =
        |x: &[f64; 6]| p.kinetic_energy(&[x[3], x[4], x[5]]) + p.potential(&[x[0], x[1], x[2]]);
    let quiet = Disturbance {
        amp: [0.0; 3],
        ..Disturbance::default()
    };
    let mut stats = OdeStats::default();
    let tol = Tolerance::uniform(DEFAULT_TOLERANCE);
    let run = run_loop(
        &p,
        &quiet,
        Method::Adaptive(tol),
        |_, _| [0.0; 3],
        20.0,
        1e-3,
        &mut stats,
    );
    let e0 = energy(&run[0]);
    let drift = run
        .iter()
        .map(|x| (energy(x) - e0).abs())
        .fold(0.0, f64::max)
        / e0.abs();
    let speed = run
        .iter()
        .flat_map(|x| x[3..].iter().map(|v| v.abs()).collect::<Vec<_>>())
        .fold(0.0, f64::max);
    eprintln!(
        "energy drift {drift:.2e} relative, E0 = {e0} J, max |qdot| = {speed:.2} rad/s, {stats:?}"
    );
    assert!(
        speed > 3.0,
        "the pendulums must really move: max |qdot| = {speed}"
    );
    assert!(drift < 1e-10, "relative energy drift {drift:e}");
}

/// Friction dissipates: with D > 0 and no input the energy never increases (beyond rounding).
#[test]
fn friction_dissipates_energy() {
    let p = PlantParams {
        d: [0.05, 0.08, 0.02],
        ..PlantParams::default()
    };
    let energy =
        |x: &[f64; 6]| p.kinetic_energy(&[x[3], x[4], x[5]]) + p.potential(&[x[0], x[1], x[2]]);
    let quiet = Disturbance {
        amp: [0.0; 3],
        ..Disturbance::default()
    };
    let mut stats = OdeStats::default();
    let run = run_loop(
        &p,
        &quiet,
        Method::Adaptive(Tolerance::default()),
        |_, _| [0.0; 3],
        5.0,
        1e-3,
        &mut stats,
    );
    for w in run.windows(2) {
        assert!(energy(&w[1]) <= energy(&w[0]) + 1e-11, "energy rose");
    }
    assert!(energy(run.last().unwrap()) < energy(&run[0]) - 1e-3);
}

/// Observed order of the fixed-step DOPRI5 on the plant: halving the step must divide the
/// error by ≈ 2⁵ = 32. The plant is driven by the disturbance and a continuous PD torque
/// `u = −50 q − 10 qdot` computed inside the right-hand side (smooth and bounded: free motion
/// of the inverted pendulums is sensitive enough that errors are amplified unevenly, which
/// blurs the order), 2 s from q0, steps 10 ms … 1.25 ms, against 20 000 steps. The observed order approaches 5
/// from above (the 6th-order error term still shows at 10 ms).
#[test]
fn observed_convergence_order_is_five() {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    let f = |t: f64, x: &[f64; 6]| {
        let u = [0, 1, 2].map(|i| -50.0 * x[i] - 10.0 * x[3 + i]);
        p.rhs(&dist, u, [0.0; 3])(t, x)
    };
    let solve = |n: u32| {
        let mut x = initial_state();
        let mut stats = OdeStats::default();
        ode::integrate_fixed(f, 0.0, 2.0, &mut x, n, &mut stats).unwrap();
        x
    };
    let reference = solve(20_000);
    let err = |n: u32| {
        let x = solve(n);
        (0..6)
            .map(|i| (x[i] - reference[i]).abs())
            .fold(0.0, f64::max)
    };
    let errors: Vec<(u32, f64)> = [200, 400, 800, 1600].iter().map(|&n| (n, err(n))).collect();
    for w in errors.windows(2) {
        let order = (w[0].1 / w[1].1).log2();
        eprintln!(
            "h = 2/{} → 2/{}: errors {:.2e} → {:.2e}, observed order {order:.2}",
            w[0].0, w[1].0, w[0].1, w[1].1
        );
        assert!(
            (4.8..5.8).contains(&order),
            "observed order {order} between n = {} and {}",
            w[0].0,
            w[1].0
        );
    }
}

/// Determinism: two identical runs give bit-identical states (and identical work).
#[test]
fn identical_runs_are_bit_identical() {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    let law = Law::Rise {
        tracking: true,
        k_rho: 120.0,
    };
    let run = || {
        let mut stats = OdeStats::default();
        let out = run_loop(
            &p,
            &dist,
            Method::Adaptive(Tolerance::default()),
            controller(law, 1e-3),
            5.0,
            1e-3,
            &mut stats,
        );
        (out, stats)
    };
    let ((a, sa), (b, sb)) = (run(), run());
    assert_eq!(sa, sb);
    for (x, y) in a.iter().zip(&b) {
        for i in 0..6 {
            assert_eq!(x[i].to_bits(), y[i].to_bits());
        }
    }
}

/// The tolerance really controls the error when the integrator chooses its own steps: one
/// call over 2 s of the plant under the disturbance and a continuous PD torque (computed in
/// the right-hand side), against 20 000 fixed DOPRI5 steps. The error must fall with the
/// tolerance and stay within a small multiple of it (a few hundred steps, each within tol).
#[test]
fn tolerance_controls_the_error_of_long_steps() {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    let f = |t: f64, x: &[f64; 6]| {
        let u = [0, 1, 2].map(|i| -50.0 * x[i] - 10.0 * x[3 + i]);
        p.rhs(&dist, u, [0.0; 3])(t, x)
    };
    let mut reference = initial_state();
    ode::integrate_fixed(
        f,
        0.0,
        2.0,
        &mut reference,
        20_000,
        &mut OdeStats::default(),
    )
    .unwrap();
    let mut previous = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10, 1e-12] {
        let mut x = initial_state();
        let (mut h, mut stats) = (0.0, OdeStats::default());
        ode::integrate(
            f,
            0.0,
            2.0,
            &mut x,
            &mut h,
            Tolerance::uniform(tol),
            &mut stats,
        )
        .unwrap();
        let err = (0..6)
            .map(|i| (x[i] - reference[i]).abs())
            .fold(0.0, f64::max);
        eprintln!("tol {tol:.0e}: error {err:.2e}, {stats:?}");
        assert!(err < 10.0 * tol, "tol {tol:e}: error {err:e}");
        assert!(err < previous, "tol {tol:e}: error {err:e} did not fall");
        previous = err;
    }
}

/// Every bad value is refused with the variable's FMU name at the start of the message.
#[test]
fn validate_names_every_bad_parameter() {
    type Setter = fn(&mut PlantParams, f64);
    // (name, setter, values that must be refused, a value that must be accepted)
    let cases: Vec<(&str, Setter, Vec<f64>, f64)> = vec![
        ("m[1]", |p, v| p.m[0] = v, vec![-0.1, 0.0], 0.5),
        ("m[2]", |p, v| p.m[1] = v, vec![-0.1, 0.0], 0.5),
        ("m[3]", |p, v| p.m[2] = v, vec![-0.1, 0.0], 0.5),
        ("m0[1]", |p, v| p.m0[0] = v, vec![-0.1], 0.0),
        ("m0[2]", |p, v| p.m0[1] = v, vec![-0.1], 0.0),
        ("m0[3]", |p, v| p.m0[2] = v, vec![-0.1], 0.0),
        ("l[1]", |p, v| p.l[0] = v, vec![-1.0, 0.0], 0.1),
        ("l[2]", |p, v| p.l[1] = v, vec![-1.0, 0.0], 0.1),
        ("l[3]", |p, v| p.l[2] = v, vec![-1.0, 0.0], 0.1),
        ("l0[1]", |p, v| p.l0[0] = v, vec![-0.2], 0.0),
        ("l0[2]", |p, v| p.l0[1] = v, vec![-0.2], 0.0),
        ("l0[3]", |p, v| p.l0[2] = v, vec![-0.2], 0.0),
        ("D[1]", |p, v| p.d[0] = v, vec![-1e-3], 0.0),
        ("D[2]", |p, v| p.d[1] = v, vec![-1e-3], 0.0),
        ("D[3]", |p, v| p.d[2] = v, vec![-1e-3], 0.0),
        ("k_L", |p, v| p.k_l = v, vec![-20.0], 0.0),
        ("k_R", |p, v| p.k_r = v, vec![-20.0], 0.0),
        ("l_L0", |p, v| p.l_l0 = v, vec![-1.0, 0.0], 0.5),
        ("l_R0", |p, v| p.l_r0 = v, vec![-1.0, 0.0], 0.5),
        ("l_L1", |p, v| p.l_l1 = v, vec![-0.4], 0.0),
        ("l_L2", |p, v| p.l_l2 = v, vec![-0.4], 0.0),
        ("l_R2", |p, v| p.l_r2 = v, vec![-0.4], 0.0),
        ("l_R3", |p, v| p.l_r3 = v, vec![-0.4], 0.0),
        ("x_L", |p, v| p.x_l = v, vec![-1.0, 0.0, 0.5, 0.8], 0.9),
        ("x_R", |p, v| p.x_r = v, vec![-1.0, 0.0, 0.5, 0.8], 0.9),
        ("g", |p, v| p.g = v, vec![-9.81], 0.0),
    ];
    for (name, set, bad, good) in cases {
        let non_finite = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for v in bad.into_iter().chain(non_finite) {
            let mut p = PlantParams::default();
            set(&mut p, v);
            let msg = p
                .validate()
                .expect_err(&format!("{name} = {v} must be refused"));
            assert!(
                msg.starts_with(&format!("{name} = ")),
                "{name} = {v}: message {msg:?}"
            );
        }
        let mut p = PlantParams::default();
        set(&mut p, good);
        assert_eq!(p.validate(), Ok(()), "{name} = {good} must be accepted");
    }
}

#[test]
fn disturbance_validate_names_every_bad_value() {
    type Setter = fn(&mut Disturbance, f64);
    let cases: [(&str, Setter); 9] = [
        ("dist_amp[1]", |d, v| d.amp[0] = v),
        ("dist_amp[2]", |d, v| d.amp[1] = v),
        ("dist_amp[3]", |d, v| d.amp[2] = v),
        ("dist_omega[1]", |d, v| d.omega[0] = v),
        ("dist_omega[2]", |d, v| d.omega[1] = v),
        ("dist_omega[3]", |d, v| d.omega[2] = v),
        ("dist_phase[1]", |d, v| d.phase[0] = v),
        ("dist_phase[2]", |d, v| d.phase[1] = v),
        ("dist_phase[3]", |d, v| d.phase[2] = v),
    ];
    for (name, set) in cases {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut d = Disturbance::default();
            set(&mut d, v);
            let msg = d.validate().expect_err(name);
            assert!(msg.starts_with(&format!("{name} = ")), "{msg}");
        }
        let mut d = Disturbance::default();
        set(&mut d, -3.0);
        assert_eq!(d.validate(), Ok(()), "{name} = -3 is meaningful");
    }
}
