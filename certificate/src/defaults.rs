//! The controller FMU's certificate defaults, computed here (where the plant is) and written
//! into `fmu-controller/src/cert_defaults.rs` by the `cert-defaults` binary, so the controller
//! links no plant code: the `cert_*` parameters' start values (Table I's plant and the paper's
//! disturbance, `k_g1`, `k_g2` over the whole torus on the default grid, exactly what
//! `rise-cosim gains` computes without settings), and the norms of the paper's reference (the
//! controller's default `ref_*`), which the controller would otherwise sample at every
//! initialisation.
//!
//! The file holds each number as Rust's shortest round-trip decimal (`{:?}`), so it parses back
//! to the same bits; `fmu-controller/tests/cert_defaults.rs` compares it with
//! [`rust_source`] of a fresh computation, character for character.
//!
//! The controllers of other sizes (n = 2, 6: `RiseController_n2`, `RiseController_n6`; n = 4,
//! 5: sizes of the FMI 3.0 RiseController with structural n) take
//! the constants of `PendulumChain_n<N>` with its defaults (Table I's pendulums, disturbances
//! and the paper's reference cycled over the joints: [`chain_controller_defaults`]), written
//! by `cert-defaults --chains` into `fmu-controller/src/cert_defaults_n.rs`
//! ([`chains_rust_source`]).

use crate::{
    CertConstants, Certificate, ClassBounds, GridOptions, PlantConstants, Problem, Reference,
    SignalNorms, Sinusoids,
};
use std::f64::consts::PI;

/// What the controller's generated defaults hold (for the controller of `N` joints).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerDefaults<const N: usize = 3> {
    /// The `cert_*` parameters' start values.
    pub cert: CertConstants<N>,
    /// The reference whose norms are precomputed (the paper's, the controller's default).
    pub reference: Sinusoids<N>,
    /// Its norms (`qd_dot_m`, `qd_1m`; the disturbance's bounds are those of `cert`).
    pub reference_norms: SignalNorms,
}

/// Table I, the paper's disturbance and reference, the whole torus, the default grid: the
/// certificate of [`Problem::default`].
pub fn controller_defaults() -> ControllerDefaults {
    let problem = Problem::default();
    let Reference::Sinusoid(reference) = problem.reference else {
        unreachable!("the default problem tracks the paper's sinusoidal reference")
    };
    let cert = Certificate::new(&problem);
    ControllerDefaults {
        cert: cert.cert_constants(),
        reference,
        reference_norms: cert.scalars.norms.clone(),
    }
}

/// The controller of `N` joints' defaults: `PendulumChain_n<N>` with its defaults
/// (`fmu_chain::ChainParams::table_one`, `ChainDisturbance::table_one`), its `k_g1`, `k_g2`
/// over the whole torus on the default grid (what `rise-cosim gains --plant
/// PendulumChain_n<N>` prints), and the paper's reference cycled over the joints (the
/// controller's default `ref_*` for any `N`).
pub fn chain_controller_defaults<const N: usize>() -> ControllerDefaults<N> {
    let chain = fmu_chain::ChainParams::table_one(N);
    let b = ClassBounds::new(&chain.prepare(), PI, GridOptions::default());
    let dist = fmu_chain::ChainDisturbance::table_one(N);
    let arr = |v: &[f64]| -> [f64; N] { std::array::from_fn(|i| v[i]) };
    let d = Sinusoids {
        amp: arr(&dist.amp),
        omega: arr(&dist.omega),
        phase: arr(&dist.phase),
    };
    let (d1, d2) = (d.one_norm_max(1), d.one_norm_max(2));
    let reference = Sinusoids::<N>::paper_reference_cycled();
    ControllerDefaults {
        cert: CertConstants {
            plant: PlantConstants {
                inertia: arr(&b.inertia),
                friction: arr(&b.friction),
                k_g1: b.k_g1,
                k_g2: b.k_g2,
            },
            d_dot_1m: d1,
            d_ddot_1m: d2,
        },
        reference,
        reference_norms: SignalNorms::with_disturbance_bounds(
            &Reference::Sinusoid(reference),
            d1,
            d2,
        ),
    }
}

/// The command that regenerates `fmu-controller/src/cert_defaults_n.rs`.
pub const REGENERATE_CHAINS: &str = "cargo run -p certificate --bin cert-defaults -- --chains > fmu-controller/src/cert_defaults_n.rs";

/// One size's module of `fmu-controller/src/cert_defaults_n.rs`.
fn chain_module<const N: usize>(d: &ControllerDefaults<N>) -> String {
    let c = &d.cert;
    let n = &d.reference_norms;
    let lines = [
        format!("/// The controller of {N} joints: `PendulumChain_n{N}` with its defaults."),
        format!("pub mod n{N} {{"),
        "    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².".to_string(),
        format!("    pub const M: [f64; {N}] = {:?};", c.plant.inertia),
        "    /// `cert_D`: the diagonal of `D`, N m s/rad.".to_string(),
        format!("    pub const D: [f64; {N}] = {:?};", c.plant.friction),
        "    /// `cert_k_g1`: `k_g1` of (7), N m/rad.".to_string(),
        format!("    pub const K_G1: f64 = {:?};", c.plant.k_g1),
        "    /// `cert_k_g2`: `k_g2` of (8), N m/rad².".to_string(),
        format!("    pub const K_G2: f64 = {:?};", c.plant.k_g2),
        "    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.".to_string(),
        format!("    pub const DIST_D1: f64 = {:?};", c.d_dot_1m),
        "    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².".to_string(),
        format!("    pub const DIST_D2: f64 = {:?};", c.d_ddot_1m),
        "    /// The reference whose norms follow: `amp sin(omega t + phase)`.".to_string(),
        format!(
            "    pub const REFERENCE_AMP: [f64; {N}] = {:?};",
            d.reference.amp
        ),
        format!(
            "    pub const REFERENCE_OMEGA: [f64; {N}] = {:?};",
            d.reference.omega
        ),
        format!(
            "    pub const REFERENCE_PHASE: [f64; {N}] = {:?};",
            d.reference.phase
        ),
        "    /// Its `‖q̇_d‖_M`.".to_string(),
        format!("    pub const REFERENCE_QD_DOT_M: f64 = {:?};", n.qd_dot_m),
        "    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.".to_string(),
        format!("    pub const REFERENCE_QD_1M: [f64; 5] = {:?};", n.qd_1m),
        "}".to_string(),
    ];
    lines.join("\n") + "\n"
}

/// [`chain_controller_defaults`] as the module text of `cert_defaults_n.rs`, for N joints.
fn chain_module_source<const N: usize>() -> String {
    chain_module(&chain_controller_defaults::<N>())
}

/// `fmu-controller/src/cert_defaults_n.rs`, computed afresh: the defaults of the controllers
/// of n = 2 and n = 4..=10 joints, the FMI 3.0 RiseController's sizes besides n = 3 (whose
/// defaults are `cert_defaults.rs`'s); the FMI 2.0 archives of 2 and 6 joints use them too.
pub fn chains_rust_source() -> String {
    let modules = [
        chain_module_source::<2>(),
        chain_module_source::<4>(),
        chain_module_source::<5>(),
        chain_module_source::<6>(),
        chain_module_source::<7>(),
        chain_module_source::<8>(),
        chain_module_source::<9>(),
        chain_module_source::<10>(),
    ];
    format!(
        "//! Defaults of the certificate of the controllers of n = 2 and n = 4..=10 joints: the start\n\
//! values of the `cert_*` parameters (PendulumChain_n<N> with its defaults: Table I's pendulums\n\
//! and disturbances cycled; k_g1, k_g2 over the whole torus) and the norms of the default\n\
//! reference (the paper's, cycled), computed by the certificate crate\n\
//! (`certificate::defaults::chain_controller_defaults`).\n\
//!\n\
//! GENERATED, do not edit. Regenerate with\n\
//!     {REGENERATE_CHAINS}\n\
//! `fmu-controller/tests/cert_defaults.rs` fails when this file differs from a fresh computation.\n\
\n\
{}",
        modules.join("\n")
    )
}

/// The command that regenerates the file, as its header states it.
pub const REGENERATE: &str =
    "cargo run -p certificate --bin cert-defaults > fmu-controller/src/cert_defaults.rs";

/// `fmu-controller/src/cert_defaults.rs` for these defaults.
pub fn rust_source(d: &ControllerDefaults) -> String {
    let c = &d.cert;
    let n = &d.reference_norms;
    format!(
        "//! Defaults of the controller's certificate: the start values of the `cert_*` parameters \
(Table I's plant\n\
//! and the paper's disturbance; k_g1, k_g2 over the whole torus) and the norms of the \
paper's reference\n\
//! (the default `ref_*`), computed by the certificate crate (`certificate::defaults`).\n\
//!\n\
//! GENERATED, do not edit. Regenerate with\n\
//!     {REGENERATE}\n\
//! `fmu-controller/tests/cert_defaults.rs` fails when this file differs from a fresh computation.\n\
\n\
/// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².\n\
pub const M: [f64; 3] = {:?};\n\
/// `cert_D`: the diagonal of `D`, N m s/rad.\n\
pub const D: [f64; 3] = {:?};\n\
/// `cert_k_g1`: `k_g1` of (7), N m/rad.\n\
pub const K_G1: f64 = {:?};\n\
/// `cert_k_g2`: `k_g2` of (8), N m/rad².\n\
pub const K_G2: f64 = {:?};\n\
/// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.\n\
pub const DIST_D1: f64 = {:?};\n\
/// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².\n\
pub const DIST_D2: f64 = {:?};\n\
\n\
/// The reference whose norms follow: `amp sin(omega t + phase)`.\n\
pub const REFERENCE_AMP: [f64; 3] = {:?};\n\
pub const REFERENCE_OMEGA: [f64; 3] = {:?};\n\
pub const REFERENCE_PHASE: [f64; 3] = {:?};\n\
/// Its `‖q̇_d‖_M`.\n\
pub const REFERENCE_QD_DOT_M: f64 = {:?};\n\
/// Its `‖q_d^(k)‖_1M`, k = 0..=4.\n\
pub const REFERENCE_QD_1M: [f64; 5] = {:?};\n",
        c.plant.inertia,
        c.plant.friction,
        c.plant.k_g1,
        c.plant.k_g2,
        c.d_dot_1m,
        c.d_ddot_1m,
        d.reference.amp,
        d.reference.omega,
        d.reference.phase,
        n.qd_dot_m,
        n.qd_1m,
    )
}
