//! Cost of one plant communication step: `cargo bench -p fmu-plant --bench plant_step`.
//!
//! Runs the 20 s closed loop of the Fig. 4 scenario (RISE tracking, K_rho = 120, disturbances
//! on, sampled-data semantics of design §3) at a 1 ms communication step with the plant
//! integrated by DOPRI5 at several tolerances (the default first) and by classical RK4 with 10
//! and with 1 substep, and prints, per communication step, the right-hand-side evaluations
//! and the wall time, and the global error max |Δq| over the run against a reference (16
//! fixed DOPRI5 substeps per step). A second table shows where the tolerance starts to
//! matter: larger communication steps, where one DOPRI5 step no longer covers the interval.
//!
//! Plain `std::time`, no benchmark framework: each configuration is run until at least
//! `MIN_TIME` has passed and the fastest repetition is reported (the minimum is the least
//! disturbed by other load on the machine).

#[path = "../tests/common/mod.rs"]
mod common;

use common::{Law, Method, controller, max_angle_difference, run_loop};
use fmu_plant::ode::{DEFAULT_TOLERANCE, OdeStats, Tolerance};
use fmu_plant::physics::{Disturbance, PlantParams};
use std::hint::black_box;
use std::time::{Duration, Instant};

const STOP: f64 = 20.0;
const MIN_TIME: Duration = Duration::from_millis(400);
const LAW: Law = Law::Rise {
    tracking: true,
    k_rho: 120.0,
};

struct Row {
    evals_per_step: f64,
    rejected: u64,
    ns_per_step: f64,
    error: f64,
}

fn measure(method: Method, step: f64, reference: &[[f64; 6]]) -> Row {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    let steps = (STOP / step).round();
    let mut stats = OdeStats::default();
    let out = run_loop(
        &p,
        &dist,
        method,
        controller(LAW, step),
        STOP,
        step,
        &mut stats,
    );
    let error = max_angle_difference(&out, reference);
    let mut best = Duration::MAX;
    let start = Instant::now();
    while start.elapsed() < MIN_TIME || best == Duration::MAX {
        let t = Instant::now();
        let mut s = OdeStats::default();
        black_box(run_loop(
            black_box(&p),
            &dist,
            method,
            controller(LAW, step),
            STOP,
            step,
            &mut s,
        ));
        best = best.min(t.elapsed());
    }
    Row {
        evals_per_step: stats.rhs_evals as f64 / steps,
        rejected: stats.rejected,
        ns_per_step: best.as_nanos() as f64 / steps,
        error,
    }
}

fn reference(step: f64) -> Vec<[f64; 6]> {
    let (p, dist) = (PlantParams::default(), Disturbance::default());
    // Substeps of at most 1/16 ms.
    let m = ((step / 1e-3) * 16.0).ceil() as u32;
    run_loop(
        &p,
        &dist,
        Method::Fixed(m),
        controller(LAW, step),
        STOP,
        step,
        &mut OdeStats::default(),
    )
}

fn main() {
    // `cargo bench` passes `--bench`. `cargo test --all-targets` runs this binary too, without
    // it (and unoptimised): there, only check that the loop runs and stop.
    if !std::env::args().any(|a| a == "--bench") {
        let (p, dist) = (PlantParams::default(), Disturbance::default());
        let mut stats = OdeStats::default();
        let method = Method::Adaptive(Tolerance::default());
        let out = run_loop(
            &p,
            &dist,
            method,
            controller(LAW, 1e-3),
            0.1,
            1e-3,
            &mut stats,
        );
        assert_eq!(out.len(), 101);
        println!("plant_step smoke run (use `cargo bench` to measure): {stats:?}");
        return;
    }
    println!("plant_step: 20 s closed loop (fig4-tracking), communication step 1 ms, 20 000 steps");
    println!("reference: 16 fixed DOPRI5 substeps per step; error = max |Δq| over the run\n");
    let reference_1ms = reference(1e-3);
    println!(
        "{:<28} {:>11} {:>9} {:>10} {:>12}",
        "method", "evals/step", "rejected", "ns/step", "error [rad]"
    );
    let methods: [(String, Method); 6] = [
        (
            format!("DOPRI5 tol {DEFAULT_TOLERANCE:.0e} (default)"),
            Method::Adaptive(Tolerance::default()),
        ),
        (
            "DOPRI5 tol 1e-6".into(),
            Method::Adaptive(Tolerance::uniform(1e-6)),
        ),
        (
            "DOPRI5 tol 1e-13".into(),
            Method::Adaptive(Tolerance::uniform(1e-13)),
        ),
        ("DOPRI5 fixed, 1 step".into(), Method::Fixed(1)),
        ("RK4 x 10 substeps".into(), Method::Rk4(10)),
        ("RK4 x 1 substep".into(), Method::Rk4(1)),
    ];
    for (name, method) in methods {
        let r = measure(method, 1e-3, &reference_1ms);
        println!(
            "{name:<28} {:>11.3} {:>9} {:>10.0} {:>12.2e}",
            r.evals_per_step, r.rejected, r.ns_per_step, r.error
        );
    }

    println!("\nlarger communication steps (same loop; the controller samples at that step):");
    println!(
        "{:<10} {:<10} {:>11} {:>9} {:>10} {:>12}",
        "step", "tolerance", "evals/step", "rejected", "ns/step", "error [rad]"
    );
    for step in [5e-3, 1e-2] {
        let reference = reference(step);
        for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
            let r = measure(Method::Adaptive(Tolerance::uniform(tol)), step, &reference);
            println!(
                "{:<10} {:<10} {:>11.3} {:>9} {:>10.0} {:>12.2e}",
                format!("{} ms", step * 1e3),
                format!("{tol:.0e}"),
                r.evals_per_step,
                r.rejected,
                r.ns_per_step,
                r.error
            );
        }
    }
}
