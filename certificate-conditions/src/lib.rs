//! Proposition 1's conditions given the scalars: the plant's constants (the diagonals of `M`
//! and `D`, hence `λ{M}`, `λ{D}`, and `k_g1`, `k_g2`), the signal norms and the gains. No
//! plant code: the plant's constants come from `certificate`, which computes them from
//! the plant's physics, or, in the controller FMU, from its `cert_*` parameters. So the
//! controller links this crate only, and `certificate` re-exports it.
//!
//! # What we found checking the printed equations (see also `docs/paper-reproduction.md`)
//!
//! - **(48)** prints `λ_M{M} ‖q̈_d‖_1M`; differentiating (16) gives `ḟ = ḋ − M q⃛_d − D q̈_d −
//!   G(q_d) q̇_d`, so the inertia term is `λ_M{M} ‖q⃛_d‖_1M` (the `D` term with `q̈_d` is right).
//! - **(49)** prints `λ_M{D} ‖q̈_d‖_1M`; `f̈ = d̈ − M q_d⁽⁴⁾ − D q⃛_d − g̈(q_d)`, so it is
//!   `λ_M{D} ‖q⃛_d‖_1M`.
//! - **(54), (55)** print `√(n k_g1)`; the derivation gives `√n · k_g1`, as (9), (10) state.
//! - **(59)** prints `n² k_g2`; `k_g2` of (8) already carries the `n²` of (57), (58), so the
//!   bound is `k_g2 ‖q̇_d‖_1M` as (10) states.
//! - **(44)**: the cross terms of (40) enter `W` with a minus sign
//!   (`−k_g1‖s‖‖ṡ‖ − k̄_g2‖q̃‖‖ṡ‖ − α k̄_g2‖q̃‖‖s‖`), so in `W ≥ ½ xᵀQx`, `x = (‖s‖, ‖ṡ‖, ‖q̃‖)`,
//!   the off-diagonal entries of `Q` are `−k_g1`, `−α k̄_g2`, `−k̄_g2`, not `+`. For a 3×3 matrix
//!   the sign of all three off-diagonals cannot be flipped by a change of signs of `x`, so it
//!   matters: `det Q` has the term `2 Q12 Q13 Q23`, negative here. We check the derived `Q`
//!   (a Z-matrix, for which positive definiteness is also exactly what `xᵀQx > 0` on `x ≥ 0`
//!   needs), and report the eigenvalues of the printed one beside it.
//! - `‖M x‖_1 ≤ λ_M{M} ‖x‖_1` in (48), (49) holds because `M` and `D` are diagonal here (in
//!   general it needs the induced 1-norm).
//! - Property 2's `k_g1`, `k_g2` are global ("for all q"), but the paper's 10.57 is not the
//!   global maximum for Table I: see `certificate::bounds::box_for_k_g1` and the report.

pub mod signals;

pub use signals::{Reference, SignalNorms, Sinusoids};

/// The plant's constants of Properties 1 and 2 that the conditions need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantConstants<const N: usize = 3> {
    /// `J_i`: `M = diag J` (Property 1), kg m².
    pub inertia: [f64; N],
    /// `D_i`: `D = diag D_i`, N m s/rad.
    pub friction: [f64; N],
    /// `k_g1` of (7), N m/rad.
    pub k_g1: f64,
    /// `k_g2` of (8), N m/rad².
    pub k_g2: f64,
}

/// What the controller FMU's `cert_*` parameters hold: the plant's constants and the
/// disturbance's derivative bounds, everything of the plant that Proposition 1 needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CertConstants<const N: usize = 3> {
    pub plant: PlantConstants<N>,
    /// `‖ḋ‖_1M`, N m/s.
    pub d_dot_1m: f64,
    /// `‖d̈‖_1M`, N m/s².
    pub d_ddot_1m: f64,
}

impl<const N: usize> CertConstants<N> {
    /// The controller's variables and their values, in its table's order (`cert_M[1]`, …,
    /// `cert_dist_d2`): what `rise-cosim gains` prints as `--set controller.NAME=VALUE`.
    /// The controller's tests check that these are its declared parameters.
    pub fn settings(&self) -> Vec<(String, f64)> {
        let p = &self.plant;
        let mut out = Vec::with_capacity(2 * N + 4);
        for (name, x) in [("cert_M", &p.inertia), ("cert_D", &p.friction)] {
            out.extend((0..N).map(|i| (format!("{name}[{}]", i + 1), x[i])));
        }
        out.extend([
            ("cert_k_g1".to_string(), p.k_g1),
            ("cert_k_g2".to_string(), p.k_g2),
            ("cert_dist_d1".to_string(), self.d_dot_1m),
            ("cert_dist_d2".to_string(), self.d_ddot_1m),
        ]);
        out
    }
}

/// The diagonal gains and `α` of Proposition 1 (per joint, `N` joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<const N: usize = 3> {
    pub alpha: f64,
    pub k1: [f64; N],
    pub k2: [f64; N],
    pub k3: [f64; N],
    pub k_i: [f64; N],
    pub k_rho: [f64; N],
}

impl<const N: usize> Default for Gains<N> {
    /// Section IV's gains with `K_ρ = 120` (Fig. 4), the same for every joint, as the
    /// controller FMU's defaults (for any number of joints).
    fn default() -> Self {
        Gains {
            alpha: 10.0,
            k1: [10.0; N],
            k2: [10.0; N],
            k3: [25.0; N],
            k_i: [30.0; N],
            k_rho: [120.0; N],
        }
    }
}

fn min_of(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::INFINITY, f64::min)
}
fn max_of(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Everything the conditions need apart from the gains: the plant's constants and the signal
/// norms. Cheap to evaluate conditions on, so the FMU and the tuner build it once.
/// `M = diag(inertia)` and `D = diag(friction)`: the conditions use the diagonals themselves
/// (`λm{K̄1}`, `λm{K̄2}` of (22), (23) per joint) and their extremes, the `λ{M}`, `λ{D}`.
#[derive(Clone, Debug, PartialEq)]
pub struct Scalars<const N: usize = 3> {
    pub inertia: [f64; N],
    pub friction: [f64; N],
    pub lambda_min_m: f64,
    pub lambda_max_m: f64,
    pub lambda_min_d: f64,
    pub lambda_max_d: f64,
    pub k_g1: f64,
    pub k_g2: f64,
    pub norms: SignalNorms,
}

impl<const N: usize> Scalars<N> {
    /// `λ{M}`, `λ{D}` are the extreme diagonal entries (both matrices are diagonal).
    pub fn new(plant: &PlantConstants<N>, norms: SignalNorms) -> Self {
        Scalars {
            inertia: plant.inertia,
            friction: plant.friction,
            lambda_min_m: min_of(&plant.inertia),
            lambda_max_m: max_of(&plant.inertia),
            lambda_min_d: min_of(&plant.friction),
            lambda_max_d: max_of(&plant.friction),
            k_g1: plant.k_g1,
            k_g2: plant.k_g2,
            norms,
        }
    }

    /// (48), corrected (see the crate doc): `λ_M{M}‖q⃛_d‖ + λ_M{D}‖q̈_d‖ + √n k_g1‖q̇_d‖ + ‖ḋ‖`,
    /// all `‖·‖_1M`.
    pub fn fdot_bound(&self) -> f64 {
        let n = &self.norms;
        let sqrt_n = (N as f64).sqrt();
        self.lambda_max_m * n.qd_1m[3]
            + self.lambda_max_d * n.qd_1m[2]
            + sqrt_n * self.k_g1 * n.qd_1m[1]
            + n.d_dot_1m
    }

    /// (49), corrected: `λ_M{M}‖q_d⁽⁴⁾‖ + λ_M{D}‖q⃛_d‖ + √n k_g1‖q̈_d‖ + k_g2‖q̇_d‖² + ‖d̈‖`.
    pub fn fddot_bound(&self) -> f64 {
        let n = &self.norms;
        let sqrt_n = (N as f64).sqrt();
        self.lambda_max_m * n.qd_1m[4]
            + self.lambda_max_d * n.qd_1m[3]
            + sqrt_n * self.k_g1 * n.qd_1m[2]
            + self.k_g2 * n.qd_1m[1] * n.qd_1m[1]
            + n.d_ddot_1m
    }

    /// (48) exactly as printed (with `‖q̈_d‖` in the inertia term), for the report.
    pub fn fdot_bound_as_printed(&self) -> f64 {
        let n = &self.norms;
        let sqrt_n = (N as f64).sqrt();
        self.lambda_max_m * n.qd_1m[2]
            + self.lambda_max_d * n.qd_1m[2]
            + sqrt_n * self.k_g1 * n.qd_1m[1]
            + n.d_dot_1m
    }

    /// (49) exactly as printed (with `‖q̈_d‖` in the friction term), for the report.
    pub fn fddot_bound_as_printed(&self) -> f64 {
        let n = &self.norms;
        let sqrt_n = (N as f64).sqrt();
        self.lambda_max_m * n.qd_1m[4]
            + self.lambda_max_d * n.qd_1m[2]
            + sqrt_n * self.k_g1 * n.qd_1m[2]
            + self.k_g2 * n.qd_1m[1] * n.qd_1m[1]
            + n.d_ddot_1m
    }

    /// `k̄_g2 = α k_g1 + k_g2 ‖q̇_d‖_M`.
    pub fn k_g2_bar(&self, alpha: f64) -> f64 {
        alpha * self.k_g1 + self.k_g2 * self.norms.qd_dot_m
    }

    /// The smallest `λ_m{K_ρ}` that satisfies (42) (and so (39)), strictly: any larger value
    /// does: `‖ḟ‖_1M + ‖f̈‖_1M/α` with the bounds (48), (49).
    pub fn k_rho_min(&self, alpha: f64) -> f64 {
        self.fdot_bound() + self.fddot_bound() / alpha
    }
}

/// One condition of Section III-B: `lhs > rhs`.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// The paper's equation number, e.g. `"42"`.
    pub id: &'static str,
    /// The inequality in words.
    pub text: &'static str,
    pub lhs: f64,
    pub rhs: f64,
    /// `lhs − rhs`.
    pub margin: f64,
    pub holds: bool,
}

impl Condition {
    fn new(id: &'static str, text: &'static str, lhs: f64, rhs: f64) -> Self {
        let margin = lhs - rhs;
        Condition {
            id,
            text,
            lhs,
            rhs,
            margin,
            holds: margin > 0.0 && margin.is_finite(),
        }
    }

    /// `margin / |rhs|` (or `margin / |lhs|` when `rhs = 0`): how far the condition holds
    /// relative to its own size.
    pub fn relative_margin(&self) -> f64 {
        let scale = if self.rhs != 0.0 {
            self.rhs.abs()
        } else {
            self.lhs.abs()
        };
        if scale == 0.0 {
            0.0
        } else {
            self.margin / scale
        }
    }
}

/// The conditions for one gain set.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    pub conditions: Vec<Condition>,
    /// `Q` of (44) with the derived (negative) off-diagonal signs.
    pub q: [[f64; 3]; 3],
    /// Its eigenvalues, ascending.
    pub q_eigenvalues: [f64; 3],
    /// The eigenvalues of `Q` as printed (positive off-diagonals), for comparison.
    pub q_printed_eigenvalues: [f64; 3],
    /// Proposition 1's verdict: every condition holds.
    pub holds: bool,
    pub k_rho_min: f64,
    pub fdot_bound: f64,
    pub fddot_bound: f64,
}

impl Evaluation {
    /// The conditions that fail.
    pub fn violated(&self) -> impl Iterator<Item = &Condition> {
        self.conditions.iter().filter(|c| !c.holds)
    }
}

fn eigenvalues(m: [[f64; 3]; 3]) -> [f64; 3] {
    let a = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    let e = nalgebra::SymmetricEigen::new(a).eigenvalues;
    let mut v = [e[0], e[1], e[2]];
    v.sort_by(f64::total_cmp);
    v
}

/// Every condition (36)-(39), (41), (42), (44)-(47), (50), (51) for `gains`.
///
/// `M`, `D` and the gains are diagonal, so `λ_m{K̄1} = min_i (K1_i + D_i − α J_i)` and
/// `λ_m{K̄2} = min_i (K2_i − α D_i + α² J_i)` are computed exactly from (22), (23); (50) and
/// (51) are the paper's bounds of the same quantities through `λ{M}`, `λ{D}`, checked as
/// printed (they imply (41), (46)).
pub fn evaluate<const N: usize>(gains: &Gains<N>, s: &Scalars<N>) -> Evaluation {
    let a = gains.alpha;
    let (j, dv) = (&s.inertia, &s.friction);
    let k1b = (0..N)
        .map(|i| gains.k1[i] + dv[i] - a * j[i])
        .fold(f64::INFINITY, f64::min);
    let k2b = (0..N)
        .map(|i| gains.k2[i] - a * dv[i] + a * a * j[i])
        .fold(f64::INFINITY, f64::min);
    let (ki_m, k3_m, k3_mx) = (min_of(&gains.k_i), min_of(&gains.k3), max_of(&gains.k3));
    let (krho_m, k1_m, k2_m) = (min_of(&gains.k_rho), min_of(&gains.k1), min_of(&gains.k2));
    let (fd, fdd) = (s.fdot_bound(), s.fddot_bound());
    let kbar = s.k_g2_bar(a);
    let q11 = 2.0 * a * (ki_m - s.k_g1);
    let q22 = 2.0 * (k1b - a * s.lambda_max_m);
    let q33 = 2.0 * a * a * k3_m;
    let q = [
        [q11, -s.k_g1, -a * kbar],
        [-s.k_g1, q22, -kbar],
        [-a * kbar, -kbar, q33],
    ];
    let printed = [
        [q11, s.k_g1, a * kbar],
        [s.k_g1, q22, kbar],
        [a * kbar, kbar, q33],
    ];
    let q_eigenvalues = eigenvalues(q);
    let conditions = vec![
        Condition::new(
            "36",
            "λm{K̄2} > 0 (R of (36) needs a positive diagonal)",
            k2b,
            0.0,
        ),
        Condition::new(
            "37",
            "α λm{K̄1} + λm{K_I} > α² λM{M}",
            a * k1b + ki_m,
            a * a * s.lambda_max_m,
        ),
        Condition::new(
            "38",
            "α(α λm{K̄2} + 2 λm{K3}) λm{K̄2} > λM{K3}²",
            a * (a * k2b + 2.0 * k3_m) * k2b,
            k3_mx * k3_mx,
        ),
        Condition::new("39", "λm{K_ρ} > ‖ḟ‖_1M", krho_m, fd),
        Condition::new("41", "2α λm{K̄2} > λM{K3}", 2.0 * a * k2b, k3_mx),
        Condition::new(
            "42",
            "α λm{K_ρ} > α‖ḟ‖_1M + ‖f̈‖_1M",
            a * krho_m,
            a * fd + fdd,
        ),
        Condition::new(
            "44",
            "λm{Q} > 0 (Q with the derived signs −k_g1, −αk̄_g2, −k̄_g2)",
            q_eigenvalues[0],
            0.0,
        ),
        Condition::new(
            "45",
            "λm{K_I} > k_g1 (Q11 = 2α(λm{K_I} − k_g1) > 0)",
            ki_m,
            s.k_g1,
        ),
        Condition::new("46", "λm{K̄1} > α λM{M} (Q22 > 0)", k1b, a * s.lambda_max_m),
        Condition::new("47", "Q33 = 2α² λm{K3} > 0", q33, 0.0),
        Condition::new(
            "50",
            "2α λm{K2} > 2α²(λM{D} − α λm{M}) + λM{K3}",
            2.0 * a * k2_m,
            2.0 * a * a * (s.lambda_max_d - a * s.lambda_min_m) + k3_mx,
        ),
        Condition::new(
            "51",
            "λm{K1} + λm{D} > 2α λM{M} (Q22 > 0 from K1)",
            k1_m + s.lambda_min_d,
            2.0 * a * s.lambda_max_m,
        ),
    ];
    let holds = a > 0.0 && conditions.iter().all(|c| c.holds);
    Evaluation {
        conditions,
        q,
        q_eigenvalues,
        q_printed_eigenvalues: eigenvalues(printed),
        holds,
        k_rho_min: s.k_rho_min(a),
        fdot_bound: fd,
        fddot_bound: fdd,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn norms() -> SignalNorms {
        SignalNorms {
            qd_dot_m: 1.5,
            qd_1m: [1.0, 2.0, 3.0, 4.0, 5.0],
            d_dot_1m: 6.0,
            d_ddot_1m: 7.0,
        }
    }

    #[test]
    fn the_bounds_carry_sqrt_n_and_the_extremes_of_n_joints() {
        let plant = PlantConstants {
            inertia: [0.1, 0.3, 0.2, 0.1, 0.1, 0.1],
            friction: [0.01, 0.0, 0.02, 0.01, 0.01, 0.01],
            k_g1: 8.0,
            k_g2: 9.0,
        };
        let s = Scalars::new(&plant, norms());
        assert_eq!((s.lambda_min_m, s.lambda_max_m), (0.1, 0.3));
        assert_eq!((s.lambda_min_d, s.lambda_max_d), (0.0, 0.02));
        // (48): λM{M}‖q⃛_d‖ + λM{D}‖q̈_d‖ + √6 k_g1‖q̇_d‖ + ‖ḋ‖.
        let want = 0.3 * 4.0 + 0.02 * 3.0 + 6f64.sqrt() * 8.0 * 2.0 + 6.0;
        assert_eq!(s.fdot_bound(), want);
        // The settings name every joint.
        let c = CertConstants {
            plant,
            d_dot_1m: 1.0,
            d_ddot_1m: 2.0,
        };
        let names: Vec<String> = c.settings().into_iter().map(|(n, _)| n).collect();
        assert_eq!(names.len(), 16);
        assert_eq!(names[5], "cert_M[6]");
        assert_eq!(names[11], "cert_D[6]");
    }

    #[test]
    fn the_weakest_joint_decides_for_two_joints() {
        let plant = PlantConstants {
            inertia: [0.1, 0.1],
            friction: [0.0, 0.0],
            k_g1: 5.0,
            k_g2: 1.0,
        };
        let s = Scalars::new(&plant, norms());
        let strong = Gains::<2> {
            k_i: [100.0; 2],
            ..Gains::default()
        };
        assert!(
            evaluate(&strong, &s)
                .conditions
                .iter()
                .any(|c| c.id == "45" && c.holds)
        );
        // One joint's K_I below k_g1 violates (45).
        let weak = Gains {
            k_i: [100.0, 4.0],
            ..strong
        };
        let c45 = evaluate(&weak, &s)
            .conditions
            .into_iter()
            .find(|c| c.id == "45")
            .unwrap();
        assert!(!c45.holds && c45.lhs == 4.0, "{c45:?}");
    }
}
