//! Defaults of the certificate of the controllers of n = 2 and n = 4..=10 joints: the start
//! values of the `cert_*` parameters (PendulumChain_n<N> with its defaults: Table I's pendulums
//! and disturbances cycled; k_g1, k_g2 over the whole torus) and the norms of the default
//! reference (the paper's, cycled), computed by the certificate crate
//! (`certificate::defaults::chain_controller_defaults`).
//!
//! GENERATED, do not edit. Regenerate with
//!     cargo run -p certificate --bin cert-defaults -- --chains > fmu-controller/src/cert_defaults_n.rs
//! `fmu-controller/tests/cert_defaults.rs` fails when this file differs from a fresh computation.

/// The controller of 2 joints: `PendulumChain_n2` with its defaults.
pub mod n2 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 2] = [0.103125, 0.1359375];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 2] = [0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 38.50751115725094;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 222.67118061514037;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 23.981541178507975;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 58.0836012642298;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 2] = [1.0, 0.5];
    pub const REFERENCE_OMEGA: [f64; 2] = [1.0, 2.0];
    pub const REFERENCE_PHASE: [f64; 2] = [0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 1.4142135623730951;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [1.299038105676658, 2.0, 2.7358151040642205, 5.0, 8.714750360607374];
}

/// The controller of 4 joints: `PendulumChain_n4` with its defaults.
pub mod n4 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 4] = [0.103125, 0.1359375, 0.16875, 0.103125];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 4] = [0.001, 0.001, 0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 97.01419364020052;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 956.7154817174066;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 43.66672944707307;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 85.09517723674702;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 4] = [1.0, 0.5, 0.3, 1.0];
    pub const REFERENCE_OMEGA: [f64; 4] = [1.0, 2.0, 3.0, 1.0];
    pub const REFERENCE_PHASE: [f64; 4] = [0.0, 0.0, 0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 1.9519221295943134;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [2.4024673385967357, 3.9, 5.647471921303595, 14.1, 32.41947506247626];
}

/// The controller of 5 joints: `PendulumChain_n5` with its defaults.
pub mod n5 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 5] = [0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 5] = [0.001, 0.001, 0.001, 0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 121.26774205025065;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 1494.867940183448;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 55.665781073507674;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 119.7006577195337;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 5] = [1.0, 0.5, 0.3, 1.0, 0.5];
    pub const REFERENCE_OMEGA: [f64; 5] = [1.0, 2.0, 3.0, 1.0, 2.0];
    pub const REFERENCE_PHASE: [f64; 5] = [0.0, 0.0, 0.0, 0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 2.1931712199461306;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [2.6725792588252553, 4.9, 7.579682639554109, 18.1, 39.726473890830704];
}

/// The controller of 6 joints: `PendulumChain_n6` with its defaults.
pub mod n6 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 6] = [0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375, 0.16875];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 6] = [0.001, 0.001, 0.001, 0.001, 0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 145.52129046030078;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 2152.609833864165;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 63.3827463317125;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 125.79397513223127;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 6] = [1.0, 0.5, 0.3, 1.0, 0.5, 0.3];
    pub const REFERENCE_OMEGA: [f64; 6] = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0];
    pub const REFERENCE_PHASE: [f64; 6] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 2.3706539182259396;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [2.8563352442794914, 5.800000000000001, 10.122184120822787, 26.200000000000003, 63.774544424993096];
}

/// The controller of 7 joints: `PendulumChain_n7` with its defaults.
pub mod n7 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 7] = [0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375, 0.16875, 0.103125];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 7] = [0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 169.7748388703509;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 2929.9411627595578;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 75.3549525948303;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 147.80680830018392;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 7] = [1.0, 0.5, 0.3, 1.0, 0.5, 0.3, 1.0];
    pub const REFERENCE_OMEGA: [f64; 7] = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0];
    pub const REFERENCE_PHASE: [f64; 7] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 2.5729360660537215;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [3.827774599267811, 6.800000000000001, 10.703377370176879, 27.200000000000003, 64.30602164667181];
}

/// The controller of 8 joints: `PendulumChain_n8` with its defaults.
pub mod n8 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 8] = [0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 8] = [0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 194.02838728040103;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 3826.8619268696266;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 87.35485230296804;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 182.59213933062534;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 8] = [1.0, 0.5, 0.3, 1.0, 0.5, 0.3, 1.0, 0.5];
    pub const REFERENCE_OMEGA: [f64; 8] = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0];
    pub const REFERENCE_PHASE: [f64; 8] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 2.760434748368452;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [4.087618909422968, 7.800000000000001, 12.614423590482707, 31.200000000000003, 71.56122818782089];
}

/// The controller of 9 joints: `PendulumChain_n9` with its defaults.
pub mod n9 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 9] = [0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375, 0.16875];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 9] = [0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 218.28193569045118;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 4843.372126194371;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 95.07411949756874;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 188.6909626983469;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 9] = [1.0, 0.5, 0.3, 1.0, 0.5, 0.3, 1.0, 0.5, 0.3];
    pub const REFERENCE_OMEGA: [f64; 9] = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0, 3.0];
    pub const REFERENCE_PHASE: [f64; 9] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 2.903446228191595;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [4.2845028664192375, 8.700000000000001, 15.183276181234179, 39.300000000000004, 95.66181663748965];
}

/// The controller of 10 joints: `PendulumChain_n10` with its defaults.
pub mod n10 {
    /// `cert_M`: the diagonal of `M = diag(J_i)`, kg m².
    pub const M: [f64; 10] = [0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375, 0.16875, 0.103125, 0.1359375, 0.16875, 0.103125];
    /// `cert_D`: the diagonal of `D`, N m s/rad.
    pub const D: [f64; 10] = [0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001];
    /// `cert_k_g1`: `k_g1` of (7), N m/rad.
    pub const K_G1: f64 = 242.5354841005013;
    /// `cert_k_g2`: `k_g2` of (8), N m/rad².
    pub const K_G2: f64 = 5979.471760733792;
    /// `cert_dist_d1`: `‖ḋ‖_1M`, N m/s.
    pub const DIST_D1: f64 = 107.04508897713939;
    /// `cert_dist_d2`: `‖d̈‖_1M`, N m/s².
    pub const DIST_D2: f64 = 210.63383254207548;
    /// The reference whose norms follow: `amp sin(omega t + phase)`.
    pub const REFERENCE_AMP: [f64; 10] = [1.0, 0.5, 0.3, 1.0, 0.5, 0.3, 1.0, 0.5, 0.3, 1.0];
    pub const REFERENCE_OMEGA: [f64; 10] = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0];
    pub const REFERENCE_PHASE: [f64; 10] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    /// Its `‖q̇_d‖_M`.
    pub const REFERENCE_QD_DOT_M: f64 = 3.0708305065568173;
    /// Its `‖q_d^(k)‖_1M`, k = 0..=4.
    pub const REFERENCE_QD_1M: [f64; 5] = [5.254838772052159, 9.700000000000001, 15.762724088141635, 40.300000000000004, 96.19305166880122];
}
