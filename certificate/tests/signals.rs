//! Signal norms (exact sups of sums of |sinusoids|), f's derivatives against differences, and
//! the bounds (48), (49) above the true maxima.

use certificate::signals::{
    common_period, disturbance_sinusoids, f_derivatives, f_true_maxima, f_value, signal_norms,
};
use certificate::{GridOptions, PlantBounds, Reference, Scalars, Sinusoids};
use fmu_plant::physics::{Disturbance, PlantParams};
use std::f64::consts::PI;

fn s(amp: [f64; 3], omega: [f64; 3], phase: [f64; 3]) -> Sinusoids {
    Sinusoids { amp, omega, phase }
}

#[test]
fn one_norm_maxima_are_the_true_sup_not_the_sum_of_amplitudes() {
    // One joint: a ω^k.
    let x = s([2.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.4, 0.0, 0.0]);
    for k in 0..5 {
        assert!((x.one_norm_max(k) - 2.0 * 3f64.powi(k as i32)).abs() < 1e-9);
    }
    // Same frequency, quadrature: |a sin| + |b cos| peaks at sqrt(a² + b²).
    let y = s([3.0, 4.0, 0.0], [2.0, 2.0, 0.0], [0.0, PI / 2.0, 0.0]);
    assert!(
        (y.one_norm_max(0) - 5.0).abs() < 1e-9,
        "{}",
        y.one_norm_max(0)
    );
    // Incommensurate: the sup is the sum (never attained).
    let z = s([1.0, 1.0, 0.0], [1.0, 2f64.sqrt(), 0.0], [0.0; 3]);
    assert!(common_period(&[1.0, 2f64.sqrt()]).is_none());
    assert_eq!(z.one_norm_max(0), 2.0);
    // The paper's disturbance: commensurate (2, 3, 1), period 2π, below the sum 6 + 4 + 8.
    assert!((common_period(&[2.0, 3.0, 1.0]).unwrap() - 2.0 * PI).abs() < 1e-12);
    let d = disturbance_sinusoids(&Disturbance::default());
    let sup = d.one_norm_max(0);
    assert!(sup < 18.0 && sup > 15.0, "{sup}");
    let sampled = (0..100_000)
        .map(|k| {
            d.derivative(0, k as f64 * 2.0 * PI / 1e5)
                .iter()
                .map(|v| v.abs())
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    assert!(sup >= sampled && sup - sampled < 1e-6, "{sup} vs {sampled}");
}

#[test]
fn f_derivatives_match_central_differences_of_f() {
    let p = PlantParams::default();
    let r = Reference::Sinusoid(Sinusoids::paper_reference());
    let d = Disturbance::default();
    for t in [0.0, 0.7, 2.3, 5.1] {
        let h = 1e-4;
        let (fd, fdd) = f_derivatives(&p, &r, &d, t);
        let (fp, f0, fm) = (
            f_value(&p, &r, &d, t + h),
            f_value(&p, &r, &d, t),
            f_value(&p, &r, &d, t - h),
        );
        for i in 0..3 {
            let d1 = (fp[i] - fm[i]) / (2.0 * h);
            let d2 = (fp[i] - 2.0 * f0[i] + fm[i]) / (h * h);
            assert!(
                (fd[i] - d1).abs() < 1e-5 * (1.0 + d1.abs()),
                "t {t} i {i}: {} vs {d1}",
                fd[i]
            );
            assert!(
                (fdd[i] - d2).abs() < 1e-3 * (1.0 + d2.abs()),
                "t {t} i {i}: {} vs {d2}",
                fdd[i]
            );
        }
    }
}

#[test]
fn bounds_48_49_lie_above_the_true_maxima() {
    let p = PlantParams::default();
    let d = Disturbance::default();
    let r = Reference::Sinusoid(Sinusoids::paper_reference());
    let norms = signal_norms(&r, &d);
    assert!(
        (norms.qd_1m[1] - 2.9).abs() < 1e-9,
        "cosines all peak at t = 0: 1 + 1 + 0.9"
    );
    let ((_, fdot), (_, fddot)) = f_true_maxima(&p, &r, &d).unwrap();
    // The reference's own box is enough for the bounds along q_d.
    for q_box in [r.extent(), PI] {
        let sc = Scalars::new(
            &PlantBounds::new(
                &p,
                q_box,
                GridOptions {
                    points: 21,
                    starts: 2,
                },
            )
            .constants(),
            norms.clone(),
        );
        assert!(
            sc.fdot_bound() >= fdot && sc.fddot_bound() >= fddot,
            "{} {fdot} {} {fddot}",
            sc.fdot_bound(),
            sc.fddot_bound()
        );
    }
    // Stabilisation: f = d − g(0) so the bounds are the disturbance's norms, attained.
    let z = signal_norms(&Reference::Zero, &d);
    let ((_, a), (_, b)) = f_true_maxima(&p, &Reference::Zero, &d).unwrap();
    assert!((a - z.d_dot_1m).abs() < 1e-9 && (b - z.d_ddot_1m).abs() < 1e-9);
}
