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

use crate::{CertConstants, Certificate, Problem, Reference, SignalNorms, Sinusoids};

/// What the controller's generated defaults hold.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerDefaults {
    /// The `cert_*` parameters' start values.
    pub cert: CertConstants,
    /// The reference whose norms are precomputed (the paper's, the controller's default).
    pub reference: Sinusoids,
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
