//! Norms of the reference and disturbance signals ([`certificate_conditions::signals`],
//! re-exported), and what needs the plant: `f(t)` of (16), its derivatives and their true
//! maxima.

pub use certificate_conditions::signals::*;
use fmu_plant::physics::{Disturbance, PlantParams};

/// The plant's disturbance `d = amp sin(ω t + φ)` (without `d_ext`) as sinusoids.
pub fn disturbance_sinusoids(d: &Disturbance) -> Sinusoids {
    Sinusoids {
        amp: d.amp,
        omega: d.omega,
        phase: d.phase,
    }
}

/// The signal norms of the reference and the plant's disturbance.
pub fn signal_norms(reference: &Reference, dist: &Disturbance) -> SignalNorms {
    SignalNorms::new(reference, &disturbance_sinusoids(dist))
}

/// `ḟ(t)` and `f̈(t)` of (16), `f = d − M q̈_d − D q̇_d − g(q_d)`, differentiated by hand:
/// `ḟ = ḋ − M q⃛_d − D q̈_d − G(q_d) q̇_d`,
/// `f̈ = d̈ − M q_d⁽⁴⁾ − D q⃛_d − G(q_d) q̈_d − (∂G/∂q · q̇_d) q̇_d`.
pub fn f_derivatives(
    p: &PlantParams,
    reference: &Reference,
    dist: &Disturbance,
    t: f64,
) -> ([f64; 3], [f64; 3]) {
    let r = reference.sinusoids();
    let d = disturbance_sinusoids(dist);
    let (j, dv) = (p.inertia(), p.d);
    let q = r.derivative(0, t);
    let v = r.derivative(1, t);
    let a = r.derivative(2, t);
    let jerk = r.derivative(3, t);
    let snap = r.derivative(4, t);
    let g = p.gravity_jacobian(&q);
    let tt = p.gravity_hessian(&q);
    let (d1, d2) = (d.derivative(1, t), d.derivative(2, t));
    let fdot = std::array::from_fn(|i| {
        let gv: f64 = (0..3).map(|k| g[i][k] * v[k]).sum();
        d1[i] - j[i] * jerk[i] - dv[i] * a[i] - gv
    });
    let fddot = std::array::from_fn(|i| {
        let ga: f64 = (0..3).map(|k| g[i][k] * a[k]).sum();
        let tvv: f64 = (0..3)
            .flat_map(|k| (0..3).map(move |l| (k, l)))
            .map(|(k, l)| tt[i][k][l] * v[k] * v[l])
            .sum();
        d2[i] - j[i] * snap[i] - dv[i] * jerk[i] - ga - tvv
    });
    (fdot, fddot)
}

/// `f(t)` of (16) itself (for the tests' difference quotients).
pub fn f_value(p: &PlantParams, reference: &Reference, dist: &Disturbance, t: f64) -> [f64; 3] {
    let r = reference.sinusoids();
    let (j, dv) = (p.inertia(), p.d);
    let q = r.derivative(0, t);
    let v = r.derivative(1, t);
    let a = r.derivative(2, t);
    let g = p.gravity(&q);
    let d = dist.eval(t);
    std::array::from_fn(|i| d[i] - j[i] * a[i] - dv[i] * v[i] - g[i])
}

/// The true `max_t ‖ḟ(t)‖_1` and `max_t ‖f̈(t)‖_1` over a common period of the reference and
/// the disturbance, with the times they occur. `None` when the frequencies are not
/// commensurate (no period to sample).
pub fn f_true_maxima(
    p: &PlantParams,
    reference: &Reference,
    dist: &Disturbance,
) -> Option<((f64, f64), (f64, f64))> {
    let mut freqs = reference.sinusoids().active();
    freqs.extend(disturbance_sinusoids(dist).active());
    let period = common_period(&freqs)?;
    if period == 0.0 {
        return Some(((0.0, 0.0), (0.0, 0.0)));
    }
    let w_max = freqs.iter().copied().fold(0.0, f64::max);
    let norm1 = |x: [f64; 3]| x.iter().map(|v| v.abs()).sum::<f64>();
    let fdot = sup_periodic(
        &|t| norm1(f_derivatives(p, reference, dist, t).0),
        period,
        w_max,
    );
    let fddot = sup_periodic(
        &|t| norm1(f_derivatives(p, reference, dist, t).1),
        period,
        w_max,
    );
    Some((fdot, fddot))
}
