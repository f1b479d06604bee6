//! Over which box `|q_i| ≤ R` do given values of `k_g1` and `k_g2` hold for the Table I plant?
//!
//! `cargo run --release -p certificate --example paper_box -- K_G1 K_G2` prints one JSON
//! object: for each target, the largest `R` (bisection, [`bounds::box_for_k_g1`] and
//! [`bounds::box_for_k_g2`]) with `k(R) ≤ target` — `null` when even `q = 0` exceeds it, `π`
//! when the whole torus stays below it — and the constants at `q = 0` and over the whole torus.
//! `scripts/reproduce.sh` calls it with the paper's `k_g1 = k_g2 = 10.57`.
use std::f64::consts::PI;

use certificate::{PlantBounds, Problem, bounds};

fn num(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite())
        .map_or_else(|| "null".to_string(), |v| format!("{v}"))
}

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| {
            a.parse().unwrap_or_else(|_| {
                eprintln!("paper_box: `{a}` is not a number (usage: paper_box K_G1 K_G2)");
                std::process::exit(2)
            })
        })
        .collect();
    let [k_g1, k_g2] = args[..] else {
        eprintln!("usage: paper_box K_G1 K_G2");
        std::process::exit(2);
    };
    let p = Problem::default();
    let at_zero = PlantBounds::new(&p.plant, 0.0, p.grid);
    let global = PlantBounds::new(&p.plant, PI, p.grid);
    let r1 = bounds::box_for_k_g1(&p.plant, k_g1, p.grid);
    let r2 = bounds::box_for_k_g2(&p.plant, k_g2, p.grid);
    println!(
        "{{\"k_g1_target\": {k_g1}, \"k_g1_box\": {}, \"k_g2_target\": {k_g2}, \"k_g2_box\": {}, \
         \"k_g1_at_zero\": {}, \"k_g2_at_zero\": {}, \"k_g1_global\": {}, \"k_g2_global\": {}}}",
        num(r1),
        num(r2),
        num(Some(at_zero.k_g1)),
        num(Some(at_zero.k_g2)),
        num(Some(global.k_g1)),
        num(Some(global.k_g2)),
    );
}
