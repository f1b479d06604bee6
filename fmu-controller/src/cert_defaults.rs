//! Defaults of the controller's certificate: the start values of the `cert_*` parameters (Table I's plant
//! and the paper's disturbance; k_g1, k_g2 over the whole torus) and the norms of the paper's reference
//! (the default `ref_*`), computed by the certificate crate (`certificate::defaults`).
//!
//! GENERATED, do not edit. Regenerate with
//!     cargo run -p certificate --bin cert-defaults > fmu-controller/src/cert_defaults.rs
//! `fmu-controller/tests/cert_defaults.rs` fails when this file differs from a fresh computation.

/// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
pub const M: [f64; 3] = [0.103125, 0.1359375, 0.16875];
/// `cert_D`: the diagonal of `D`, N m s/rad.
pub const D: [f64; 3] = [0.001, 0.001, 0.001];
/// `cert_k_g1`: `k_g1` of (7), N m/rad.
pub const K_G1: f64 = 72.68540070062512;
/// `cert_k_g2`: `k_g2` of (8), N m/rad².
pub const K_G2: f64 = 531.6802490636978;
/// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
pub const DIST_D1: f64 = 31.691373165856245;
/// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
pub const DIST_D2: f64 = 62.896987566115634;

/// The reference whose norms follow: `amp sin(omega t + phase)`.
pub const REFERENCE_AMP: [f64; 3] = [1.0, 0.5, 0.3];
pub const REFERENCE_OMEGA: [f64; 3] = [1.0, 2.0, 3.0];
pub const REFERENCE_PHASE: [f64; 3] = [0.0, 0.0, 0.0];
/// Its `‖q̇_d‖_M`.
pub const REFERENCE_QD_DOT_M: f64 = 1.676305461424021;
/// Its `‖q_d^(k)‖_1M`, k = 0..=4.
pub const REFERENCE_QD_1M: [f64; 5] = [1.428167622139746, 2.9, 5.061092060411393, 13.1, 31.887272212496555];
