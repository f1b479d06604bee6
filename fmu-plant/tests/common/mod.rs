//! Helpers shared by the integration tests (`tests/physics.rs`) and the benchmark
//! (`benches/plant_step.rs`, which includes this file by path): the sampled-data closed loop
//! of design §3 and the controller laws that drive the plant in the scenarios.
// Each user takes what it needs.
#![allow(dead_code)]

use fmu_plant::ode::{self, OdeStats, Tolerance};
use fmu_plant::physics::{Disturbance, PlantParams};

/// State `[q, qdot]` from the paper's initial condition.
pub fn initial_state() -> [f64; 6] {
    [0.6, 0.4, -0.2, 0.0, 0.0, 0.0]
}

/// How one communication step is integrated.
#[derive(Clone, Copy)]
pub enum Method {
    Adaptive(Tolerance),
    /// Equal DOPRI5 substeps per communication step.
    Fixed(u32),
    /// Equal classical RK4 substeps per communication step (4 evaluations each): the
    /// benchmark's cost reference.
    Rk4(u32),
}

/// Classical fixed-step RK4 over `[t0, t1]` in `m` substeps.
pub fn rk4<const N: usize>(
    f: impl Fn(f64, &[f64; N]) -> [f64; N],
    t0: f64,
    t1: f64,
    x: &mut [f64; N],
    m: u32,
    stats: &mut OdeStats,
) {
    let h = (t1 - t0) / f64::from(m);
    for k in 0..m {
        let t = t0 + f64::from(k) * h;
        let k1 = f(t, x);
        let k2 = f(
            t + h / 2.0,
            &std::array::from_fn(|i| x[i] + h / 2.0 * k1[i]),
        );
        let k3 = f(
            t + h / 2.0,
            &std::array::from_fn(|i| x[i] + h / 2.0 * k2[i]),
        );
        let k4 = f(t + h, &std::array::from_fn(|i| x[i] + h * k3[i]));
        *x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        stats.rhs_evals += 4;
        stats.accepted += 1;
    }
}

/// Sampled-data loop as the FMU runs it (design §3): at each communication point `t_k` the
/// controller sees `(t_k, q, qdot)`, its torque is held over `[t_k, t_k + h]`, and the plant
/// ODE (with the disturbance in continuous time) is integrated across the step. Returns the
/// states at every communication point, including t = 0.
pub fn run_loop(
    p: &PlantParams,
    dist: &Disturbance,
    method: Method,
    mut controller: impl FnMut(f64, &[f64; 6]) -> [f64; 3],
    stop: f64,
    step: f64,
    stats: &mut OdeStats,
) -> Vec<[f64; 6]> {
    let n = (stop / step).round() as usize;
    let mut x = initial_state();
    let mut h_guess = 0.0;
    let mut out = Vec::with_capacity(n + 1);
    out.push(x);
    for k in 0..n {
        let (t0, t1) = (k as f64 * step, (k + 1) as f64 * step);
        let u = controller(t0, &x);
        let f = p.rhs(dist, u, [0.0; 3]);
        match method {
            Method::Adaptive(tol) => ode::integrate(f, t0, t1, &mut x, &mut h_guess, tol, stats),
            Method::Fixed(m) => ode::integrate_fixed(f, t0, t1, &mut x, m, stats),
            Method::Rk4(m) => {
                rk4(f, t0, t1, &mut x, m, stats);
                Ok(())
            }
        }
        .unwrap_or_else(|e| panic!("integration failed at t = {t0}: {e}"));
        out.push(x);
    }
    out
}

pub fn max_angle_difference(a: &[[f64; 6]], b: &[[f64; 6]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |i| (x[i] - y[i]).abs()))
        .fold(0.0, f64::max)
}

/// Controller laws used to drive the plant in these tests (the real controller FMU lives in
/// another crate; these follow design §3 so that the load on the integrator is the real one).
#[derive(Clone, Copy, Debug)]
pub enum Law {
    /// `u = −50 q − 10 qdot`, a plain stabilising PD.
    Pd,
    /// RISE with the sampled-data semantics of design §3; `tracking` = the Fig. 4 reference,
    /// else stabilisation; `k_rho` = 0 gives PID.
    Rise { tracking: bool, k_rho: f64 },
    /// Sliding mode, eq. (53), stabilisation: `u = −K1 s − Kρ sign(s)`.
    SlidingMode { k_rho: f64 },
}

pub fn controller(law: Law, step: f64) -> impl FnMut(f64, &[f64; 6]) -> [f64; 3] {
    let (alpha, k1, k2, k3, k_i) = (10.0, 10.0, 10.0, 25.0, 30.0);
    let (amp, omega) = ([1.0, 0.5, 0.3], [1.0, 2.0, 3.0]);
    let sign = |v: f64| {
        if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    let mut z = [0.0f64; 3];
    let mut first = true;
    move |t, x| {
        let tracking = matches!(law, Law::Rise { tracking: true, .. });
        let mut u = [0.0; 3];
        for i in 0..3 {
            let (qd, qd_dot) = if tracking {
                (
                    amp[i] * (omega[i] * t).sin(),
                    amp[i] * omega[i] * (omega[i] * t).cos(),
                )
            } else {
                (0.0, 0.0)
            };
            let e = x[i] - qd;
            let s = x[3 + i] - qd_dot + alpha * e;
            u[i] = match law {
                Law::Pd => -50.0 * x[i] - 10.0 * x[3 + i],
                Law::Rise { k_rho, .. } => {
                    if !first {
                        z[i] += step * (k_i * s + k3 * e + k_rho * sign(s));
                    }
                    -k1 * s - k2 * e - z[i]
                }
                Law::SlidingMode { k_rho } => -k1 * s - k_rho * sign(s),
            };
        }
        first = false;
        u
    }
}

/// The four scenarios of design §4 and the PD loop.
pub const LAWS: [Law; 5] = [
    Law::Pd,
    Law::Rise {
        tracking: false,
        k_rho: 50.0,
    },
    Law::Rise {
        tracking: false,
        k_rho: 0.0,
    },
    Law::SlidingMode { k_rho: 50.0 },
    Law::Rise {
        tracking: true,
        k_rho: 120.0,
    },
];
