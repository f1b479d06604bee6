//! The stability certificate of the paper's Proposition 1 and its gain tuning procedure.
//!
//! Given the plant (Table I or any other parameters), the RISE gains, the reference and the
//! disturbance, [`Certificate::new`] computes the constants of Properties 1-3 ([`bounds`]),
//! the signal norms and the bounds (48), (49) on `‖ḟ‖_1M`, `‖f̈‖_1M` ([`signals`]), and every
//! condition of Section III-B with both sides and its margin ([`evaluate`]). [`tune`]
//! automates the procedure (a)-(d).
//!
//! The conditions themselves, given the scalars, are the plant-free crate
//! [`certificate_conditions`] (re-exported here), which the controller FMU links; this crate
//! adds what needs the plant: its constants from its physics, the true maxima of `ḟ`, `f̈`, the
//! certified box, the report and the tuner's commands. The checks of the printed equations
//! are in that crate's documentation.

pub mod ad;
pub mod bounds;
pub mod cli;
pub mod defaults;
pub mod joints;
pub mod json;
pub mod signals;
pub mod tune;

pub use bounds::{ClassBounds, ClassPlant, Extremum, GridOptions, PlantBounds};
pub use certificate_conditions::{
    CertConstants, Condition, Evaluation, Gains, PlantConstants, Reference, Scalars, SignalNorms,
    Sinusoids, evaluate,
};
use fmu_plant::physics::{Disturbance, PlantParams};
use std::f64::consts::PI;

/// What [`Certificate::new`] is asked about.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    pub plant: PlantParams,
    pub disturbance: Disturbance,
    pub reference: Reference,
    pub gains: Gains,
    /// Half-width `R` of the box `|q_i| ≤ R` for `k_g1`, `k_g2` (π: the whole torus).
    pub q_box: f64,
    pub grid: GridOptions,
}

impl Default for Problem {
    /// Table I, the paper's disturbance and reference, Fig. 4's gains, the whole torus.
    fn default() -> Self {
        Problem {
            plant: PlantParams::default(),
            disturbance: Disturbance::default(),
            reference: Reference::Sinusoid(Sinusoids::paper_reference()),
            gains: Gains::default(),
            q_box: PI,
            grid: GridOptions::default(),
        }
    }
}

/// The full certificate: constants, bounds beside true maxima, conditions, verdict, and the
/// certified region.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    pub gains: Gains,
    pub plant: PlantBounds,
    pub scalars: Scalars,
    pub eval: Evaluation,
    /// `max_t ‖ḟ(t)‖_1`, `max_t ‖f̈(t)‖_1` sampled over a period (value, time); `None` when
    /// the frequencies have no common period.
    pub fdot_max: Option<(f64, f64)>,
    pub fddot_max: Option<(f64, f64)>,
    /// The largest `R` for which every condition holds with `k_g1`, `k_g2` over `|q_i| ≤ R`;
    /// `None` if none does.
    pub certified_box: Option<f64>,
    /// Smallest box a tracking trajectory can stay in: `max_i |amp_i|`.
    pub reference_extent: f64,
    /// `‖d^{(k)}‖_1M`, `k = 0..=2`, for the report (the conditions use `k = 1, 2`, in
    /// `scalars.norms`).
    pub d_1m: [f64; 3],
}

/// The caveat printed with every certified region.
pub const BOX_CAVEAT: &str = "bounds valid in a box certify only trajectories that stay in it: \
the Lyapunov argument uses k_g1, k_g2 along the actual q(t), so a certified box R < π says nothing \
about a trajectory that leaves |q_i| ≤ R (this certificate does not prove that they stay inside)";

impl Certificate {
    pub fn new(problem: &Problem) -> Self {
        let plant = PlantBounds::new(&problem.plant, problem.q_box, problem.grid);
        let dist = signals::disturbance_sinusoids(&problem.disturbance);
        let d_1m: [f64; 3] = std::array::from_fn(|k| dist.one_norm_max(k as u32));
        let norms = SignalNorms::with_disturbance_bounds(&problem.reference, d_1m[1], d_1m[2]);
        let scalars = Scalars::new(&plant.constants(), norms.clone());
        let eval = evaluate(&problem.gains, &scalars);
        let maxima =
            signals::f_true_maxima(&problem.plant, &problem.reference, &problem.disturbance);
        let reference_extent = problem.reference.extent();
        let certified_box = certified_box(problem, &norms, reference_extent);
        Certificate {
            gains: problem.gains,
            plant,
            scalars,
            eval,
            fdot_max: maxima.map(|m| m.0),
            fddot_max: maxima.map(|m| m.1),
            certified_box,
            reference_extent,
            d_1m,
        }
    }

    /// The plant's constants and the disturbance's bounds as the controller FMU's `cert_*`
    /// parameters take them (so its certificate evaluates this plant).
    pub fn cert_constants(&self) -> CertConstants {
        CertConstants {
            plant: self.plant.constants(),
            d_dot_1m: self.scalars.norms.d_dot_1m,
            d_ddot_1m: self.scalars.norms.d_ddot_1m,
        }
    }
}

impl Certificate {
    /// `α` of the certified gains.
    pub fn gains_alpha(&self) -> f64 {
        self.gains.alpha
    }
}

impl std::fmt::Display for Certificate {
    /// The human-readable report of `rise-cosim gains`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = &self.plant;
        let s = &self.scalars;
        let e = &self.eval;
        let q = |x: &[f64]| format!("({:.4}, {:.4}, {:.4})", x[0], x[1], x[2]);
        let idx = |v: &[usize]| {
            v.iter()
                .map(|i| (i + 1).to_string())
                .collect::<Vec<_>>()
                .join(",")
        };
        let boxname = if p.q_box >= PI {
            "the whole torus [-pi, pi]^3".to_string()
        } else {
            format!("|q_i| <= {:.6}", p.q_box)
        };
        writeln!(
            f,
            "Plant (Property 1): lambda_m{{M}} = {:.6}, lambda_M{{M}} = {:.6}, lambda_m{{D}} = {}, lambda_M{{D}} = {}",
            p.lambda_min_m, p.lambda_max_m, p.lambda_min_d, p.lambda_max_d
        )?;
        writeln!(f, "Property 2 over {boxname}:")?;
        writeln!(
            f,
            "  k_g1 = n max|dg_i/dq_j|        = 3 x {:.6} = {:.6}  (entry G[{}] at q = {})",
            p.g1.value,
            p.k_g1,
            idx(&p.g1.index),
            q(&p.g1.q)
        )?;
        writeln!(
            f,
            "  k_g2 = n^2 max|d2g_i/dq_j dq_k| = 9 x {:.6} = {:.6}  (entry [{}] at q = {})",
            p.g2.value,
            p.k_g2,
            idx(&p.g2.index),
            q(&p.g2.q)
        )?;
        writeln!(
            f,
            "Signals: ||qd'||_M = {:.6}; ||qd^(k)||_1M, k = 0..4: {:?}; ||d^(k)||_1M, k = 0..2: {:?}",
            s.norms.qd_dot_m,
            s.norms.qd_1m.map(|x| (x * 1e6).round() / 1e6),
            self.d_1m.map(|x| (x * 1e6).round() / 1e6)
        )?;
        let tm = |m: Option<(f64, f64)>| {
            m.map_or("n/a (no common period)".to_string(), |(t, v)| {
                format!("{v:.6} (at t = {t:.4} s)")
            })
        };
        writeln!(
            f,
            "||f'||_1M : bound (48) {:.6} (as printed {:.6}); true max over a period {}",
            e.fdot_bound,
            s.fdot_bound_as_printed(),
            tm(self.fdot_max)
        )?;
        writeln!(
            f,
            "||f''||_1M: bound (49) {:.6} (as printed {:.6}); true max over a period {}",
            e.fddot_bound,
            s.fddot_bound_as_printed(),
            tm(self.fddot_max)
        )?;
        writeln!(
            f,
            "Gains: alpha = {}, K1 = {:?}, K2 = {:?}, K3 = {:?}, K_I = {:?}, K_rho = {:?}",
            self.gains.alpha,
            self.gains.k1,
            self.gains.k2,
            self.gains.k3,
            self.gains.k_i,
            self.gains.k_rho
        )?;
        write_conditions(f, e)?;
        write!(
            f,
            "Smallest K_rho satisfying (42): {:.6} (with the bounds (48), (49))",
            e.k_rho_min
        )?;
        if let (Some(a), Some(b)) = (self.fdot_max, self.fddot_max) {
            write!(
                f,
                "; {:.6} with the true maxima",
                a.1 + b.1 / self.gains.alpha
            )?;
        }
        writeln!(f)?;
        match self.certified_box {
            Some(r) if r >= PI => writeln!(f, "Certified region: the whole torus (global)")?,
            Some(r) => writeln!(
                f,
                "Certified region: |q_i| <= {r:.4} rad (all conditions hold with k_g1, k_g2 over that box)"
            )?,
            None => writeln!(
                f,
                "Certified region: none (the conditions fail even in the smallest box {:.4} that holds the reference)",
                self.reference_extent
            )?,
        }
        writeln!(f, "Caveat: {BOX_CAVEAT}")
    }
}

/// The largest `R ∈ [extent, π]` for which every condition holds with `k_g1(R)`, `k_g2(R)`
/// (bisection to 1e-4 rad: the constants grow with `R`, so the conditions only get harder).
/// A box smaller than the reference's own extent cannot hold a trajectory that tracks it.
pub fn certified_box(problem: &Problem, norms: &SignalNorms, extent: f64) -> Option<f64> {
    let holds = |r: f64| {
        let pb = PlantBounds::new(&problem.plant, r, problem.grid);
        evaluate(
            &problem.gains,
            &Scalars::new(&pb.constants(), norms.clone()),
        )
        .holds
    };
    largest_box(extent.min(PI), holds)
}

/// The largest half-width `r` in `[lo0, π]` for which `holds(r)`, by bisection to 1e-4
/// rad (`holds` assumed monotone: a box inside a certified one is certified); `None` when
/// not even `lo0` holds. Shared by the three-joint and the n-joint certificates.
pub(crate) fn largest_box(lo0: f64, holds: impl Fn(f64) -> bool) -> Option<f64> {
    if !holds(lo0) {
        return None;
    }
    if holds(PI) {
        return Some(PI);
    }
    let (mut lo, mut hi) = (lo0, PI);
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if holds(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// The conditions of an evaluation, `Q`'s eigenvalues and the verdict, one line each: the
/// part of the `gains` report the three-joint and the n-joint certificates share.
pub(crate) fn write_conditions(
    f: &mut std::fmt::Formatter<'_>,
    e: &certificate_conditions::Evaluation,
) -> std::fmt::Result {
    writeln!(f, "Conditions (lhs > rhs):")?;
    for c in &e.conditions {
        writeln!(
            f,
            "  ({:>2}) {:<4} lhs = {:>14.6}  rhs = {:>14.6}  margin = {:>14.6}  {}",
            c.id,
            if c.holds { "ok" } else { "FAIL" },
            c.lhs,
            c.rhs,
            c.margin,
            c.text
        )?;
    }
    writeln!(
        f,
        "Q (44) with derived signs: eigenvalues {:?}; as printed (+ signs): {:?}",
        e.q_eigenvalues, e.q_printed_eigenvalues
    )?;
    writeln!(
        f,
        "Verdict (Proposition 1): {}",
        if e.holds {
            "all conditions hold"
        } else {
            "conditions VIOLATED"
        }
    )?;
    Ok(())
}
