//! Proposition 1 for a chain of `n` joints: `PendulumChain_n<N>` with a RiseController of
//! `n` joints. The chain is in the paper's class (constant diagonal `M`, `g = ∂U/∂q`), so the
//! conditions of Section III-B apply with its constants ([`ClassBounds`]) and the
//! `n`-joint conditions of [`certificate_conditions`] (`√n` in (48), (49)). The sizes are
//! run-time values here (a chain's `n` is read from its settings or from a loaded system);
//! the conditions, written for a compile-time `N`, are dispatched over [`JOINTS`].
//!
//! At `n = 3` with Table I's values this is the paper's plant: the same constants bit for bit
//! (`tests/chain_bounds.rs`) and the same conditions, margins and verdict as
//! [`crate::Certificate`] (`tests/joints.rs`).

use std::f64::consts::PI;

use crate::bounds::{ClassBounds, GridOptions};
use crate::cli::LawSetting;
use crate::{
    CertConstants, Evaluation, Gains, PlantConstants, Reference, Scalars, SignalNorms, Sinusoids,
    evaluate,
};
use fmu_chain::{Chain, ChainDisturbance, ChainParams};

/// The numbers of joints the conditions are evaluated for (the chains the study runs,
/// n = 2..=10; the controller FMU has n = 2..=6).
pub const JOINTS: std::ops::RangeInclusive<usize> = 2..=10;

/// Runs `$body` with `$N` a `const usize` equal to `$n`, for `$n` in [`JOINTS`]; `None`
/// otherwise.
macro_rules! with_joints {
    ($n:expr, $N:ident => $body:expr) => {
        match $n {
            2 => Some({
                const $N: usize = 2;
                $body
            }),
            3 => Some({
                const $N: usize = 3;
                $body
            }),
            4 => Some({
                const $N: usize = 4;
                $body
            }),
            5 => Some({
                const $N: usize = 5;
                $body
            }),
            6 => Some({
                const $N: usize = 6;
                $body
            }),
            7 => Some({
                const $N: usize = 7;
                $body
            }),
            8 => Some({
                const $N: usize = 8;
                $body
            }),
            9 => Some({
                const $N: usize = 9;
                $body
            }),
            10 => Some({
                const $N: usize = 10;
                $body
            }),
            _ => None,
        }
    };
}

/// The names of the per-joint gain arrays, as the controller names them.
pub const GAIN_ARRAYS: [&str; 5] = ["K1", "K2", "K3", "K_I", "K_rho"];

/// The gains of `n` joints (α shared), sized at run time.
#[derive(Clone, Debug, PartialEq)]
pub struct GainsN {
    pub alpha: f64,
    pub k1: Vec<f64>,
    pub k2: Vec<f64>,
    pub k3: Vec<f64>,
    pub k_i: Vec<f64>,
    pub k_rho: Vec<f64>,
}

impl GainsN {
    /// The controller FMU's defaults for `n` joints (Fig. 4's gains on every joint).
    pub fn defaults(n: usize) -> Self {
        let g = Gains::<1>::default();
        GainsN {
            alpha: g.alpha,
            k1: vec![g.k1[0]; n],
            k2: vec![g.k2[0]; n],
            k3: vec![g.k3[0]; n],
            k_i: vec![g.k_i[0]; n],
            k_rho: vec![g.k_rho[0]; n],
        }
    }

    /// The number of joints.
    pub fn n(&self) -> usize {
        self.k1.len()
    }

    /// From the fixed-size gains.
    pub fn from_gains<const N: usize>(g: &Gains<N>) -> Self {
        GainsN {
            alpha: g.alpha,
            k1: g.k1.to_vec(),
            k2: g.k2.to_vec(),
            k3: g.k3.to_vec(),
            k_i: g.k_i.to_vec(),
            k_rho: g.k_rho.to_vec(),
        }
    }

    /// As fixed-size gains; `None` when `N` is not [`GainsN::n`].
    pub fn to_gains<const N: usize>(&self) -> Option<Gains<N>> {
        let a = |v: &[f64]| <[f64; N]>::try_from(v).ok();
        Some(Gains {
            alpha: self.alpha,
            k1: a(&self.k1)?,
            k2: a(&self.k2)?,
            k3: a(&self.k3)?,
            k_i: a(&self.k_i)?,
            k_rho: a(&self.k_rho)?,
        })
    }

    /// The array `K1`, `K2`, `K3`, `K_I` or `K_rho` ([`GAIN_ARRAYS`]).
    pub fn array(&self, name: &str) -> Option<&[f64]> {
        Some(match name {
            "K1" => &self.k1,
            "K2" => &self.k2,
            "K3" => &self.k3,
            "K_I" => &self.k_i,
            "K_rho" => &self.k_rho,
            _ => return None,
        })
    }

    /// The array `name`, mutably.
    pub fn array_mut(&mut self, name: &str) -> Option<&mut Vec<f64>> {
        Some(match name {
            "K1" => &mut self.k1,
            "K2" => &mut self.k2,
            "K3" => &mut self.k3,
            "K_I" => &mut self.k_i,
            "K_rho" => &mut self.k_rho,
            _ => return None,
        })
    }
}

/// The controller's sinusoidal reference for `n` joints (`on = false`: `q_d = 0`).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceN {
    pub on: bool,
    pub amp: Vec<f64>,
    pub omega: Vec<f64>,
    pub phase: Vec<f64>,
}

impl ReferenceN {
    /// The controller FMU's default for `n` joints: the paper's reference cycled.
    pub fn defaults(n: usize) -> Self {
        const AMP: [f64; 3] = [1.0, 0.5, 0.3];
        const OMEGA: [f64; 3] = [1.0, 2.0, 3.0];
        ReferenceN {
            on: true,
            amp: (0..n).map(|i| AMP[i % 3]).collect(),
            omega: (0..n).map(|i| OMEGA[i % 3]).collect(),
            phase: vec![0.0; n],
        }
    }

    /// The box `|q_i| ≤ max_t |q_d,i(t)|` the reference sweeps (0 when off).
    pub fn extent(&self) -> f64 {
        if !self.on {
            return 0.0;
        }
        self.amp.iter().map(|a| a.abs()).fold(0.0, f64::max)
    }

    fn fixed<const N: usize>(&self) -> Reference<N> {
        if !self.on {
            return Reference::Zero;
        }
        Reference::Sinusoid(Sinusoids {
            amp: std::array::from_fn(|i| self.amp[i]),
            omega: std::array::from_fn(|i| self.omega[i]),
            phase: std::array::from_fn(|i| self.phase[i]),
        })
    }
}

/// A chain's certificate problem read from `instance.variable=value` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainSettings {
    pub plant: ChainParams,
    pub disturbance: ChainDisturbance,
    pub gains: GainsN,
    pub reference: ReferenceN,
    pub law: LawSetting,
    /// `reference = external`: certified as stabilisation.
    pub external_reference: bool,
}

/// The chain's `plant.*` settings applied to its defaults (the rule of `fmu_chain::physics`);
/// the other items (the controller's) returned in order.
pub(crate) fn chain_plant_settings<'a>(
    n: usize,
    items: &[&'a str],
) -> Result<(ChainParams, ChainDisturbance, Vec<&'a str>), String> {
    let mut p = ChainParams::table_one(n);
    let mut d = ChainDisturbance::table_one(n);
    let mut rest = Vec::new();
    for item in items {
        let Some((lhs, value)) = item.split_once('=') else {
            rest.push(*item);
            continue;
        };
        let Some(var) = lhs.strip_prefix("plant.") else {
            rest.push(*item);
            continue;
        };
        let x = || {
            value
                .trim()
                .parse::<f64>()
                .map_err(|_| format!("`{item}`: `{value}` is not a number"))
        };
        let (mut p_probe, mut d_probe) = (p.clone(), d.clone());
        if p_probe.set_by_name(var, 0.0) {
            p.set_by_name(var, x()?);
        } else if d_probe.set_by_name(var, 0.0) {
            d.set_by_name(var, x()?);
        } else {
            // The chain's other variables (initial state, inputs, tolerance) do not enter the
            // certificate; anything else is not a variable of this chain.
            let index_ok = |i: &str| {
                i.strip_suffix(']')
                    .and_then(|i| i.parse::<usize>().ok())
                    .is_some_and(|i| (1..=n).contains(&i))
            };
            let other = var == "tolerance"
                || var.split_once('[').is_some_and(|(base, i)| {
                    matches!(base, "q0" | "qdot0" | "u" | "d_ext") && index_ok(i)
                });
            if !other {
                return Err(format!(
                    "`{item}`: `{var}` is not a variable of PendulumChain_n{n} (its parameters: m, m0, \
                     l, l0, D [1..{n}], k_s, l_s0, l_s1, l_s2, x_s [1..{}], g, dist_amp, dist_omega, \
                     dist_phase [1..{n}])",
                    n.saturating_sub(1)
                ));
            }
        }
    }
    p.validate()?;
    d.validate()?;
    Ok((p, d, rest))
}

/// Settings for a chain of `n` and a controller of `n` joints, applied in order (later ones
/// win) to the defaults: the chain's (Table I cycled), the controller FMU's (Fig. 4's gains,
/// the paper's reference cycled). The controller's names are its FMU's: `alpha`, `K1[i]`
/// … `K_rho[i]`, `ref_amp[i]`, `ref_omega[i]`, `ref_phase[i]` (`i` = 1..=n), `reference`,
/// `law`.
pub fn chain_settings(n: usize, items: &[&str]) -> Result<ChainSettings, String> {
    let (plant, disturbance, rest) = chain_plant_settings(n, items)?;
    let mut s = ChainSettings {
        plant,
        disturbance,
        gains: GainsN::defaults(n),
        reference: ReferenceN::defaults(n),
        law: LawSetting::Rise,
        external_reference: false,
    };
    for item in rest {
        let (lhs, value) = item
            .split_once('=')
            .ok_or_else(|| format!("`{item}`: expected instance.variable=value"))?;
        let Some(var) = lhs.strip_prefix("controller.") else {
            return Err(format!(
                "`{item}`: `{lhs}` does not enter the certificate (instances: plant, controller)"
            ));
        };
        let num = || {
            value
                .trim()
                .parse::<f64>()
                .map_err(|_| format!("`{item}`: `{value}` is not a number"))
        };
        let (base, index) = match var.split_once('[') {
            Some((base, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|x| x.parse::<usize>().ok())
                    .filter(|i| (1..=n).contains(i))
                    .ok_or_else(|| {
                        format!("`{item}`: bad index in `{var}` (expected [1] .. [{n}])")
                    })?;
                (base, Some(i - 1))
            }
            None => (var, None),
        };
        let element = |v: &mut Vec<f64>, x: f64| -> Result<(), String> {
            let i = index.ok_or_else(|| format!("`{item}`: `{base}` needs an index [1..{n}]"))?;
            v[i] = x;
            Ok(())
        };
        match base {
            "alpha" if index.is_none() => s.gains.alpha = num()?,
            "K1" | "K2" | "K3" | "K_I" | "K_rho" => {
                let x = num()?;
                let v = s.gains.array_mut(base).expect("a gain array's name");
                element(v, x)?;
            }
            "ref_amp" => element(&mut s.reference.amp, num()?)?,
            "ref_omega" => element(&mut s.reference.omega, num()?)?,
            "ref_phase" => element(&mut s.reference.phase, num()?)?,
            "reference" => match value.trim() {
                "zero" | "1" => s.reference.on = false,
                "sinusoid" | "2" => s.reference.on = true,
                "external" | "3" => {
                    s.reference.on = false;
                    s.external_reference = true;
                }
                other => {
                    return Err(format!(
                        "`{item}`: reference is zero, sinusoid or external, not `{other}`"
                    ));
                }
            },
            "law" => {
                s.law = match value.trim() {
                    "RISE" | "1" => LawSetting::Rise,
                    "SlidingMode" | "2" => LawSetting::SlidingMode,
                    other => {
                        return Err(format!(
                            "`{item}`: law is RISE or SlidingMode, not `{other}`"
                        ));
                    }
                }
            }
            name if name.starts_with("cert_") => {
                return Err(format!(
                    "`{item}`: `{lhs}` is what `gains` computes from the plant (set plant.* to \
                     describe another plant; `gains` prints the controller.cert_* values for it)"
                ));
            }
            _ => {
                return Err(format!(
                    "`{item}`: `{lhs}` does not enter the certificate (instances: plant, controller)"
                ));
            }
        }
    }
    Ok(s)
}

/// A chain's certificate problem, prepared: the chain, the signal norms (which do not depend
/// on the gains or the box) and the settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainProblem {
    pub chain: Chain,
    pub settings: ChainSettings,
    pub norms: SignalNorms,
    /// `‖d^{(k)}‖_1M`, `k = 0..=2`.
    pub d_1m: [f64; 3],
}

impl ChainProblem {
    /// Prepares the problem; an error for an `n` outside [`JOINTS`].
    pub fn new(settings: &ChainSettings) -> Result<Self, String> {
        let n = settings.plant.n();
        let (r, d) = (&settings.reference, &settings.disturbance);
        let lens = [
            settings.gains.n(),
            r.amp.len(),
            r.omega.len(),
            r.phase.len(),
            d.amp.len(),
            d.omega.len(),
            d.phase.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(format!(
                "a chain of {n} needs {n} values of every per-joint gain, reference and \
                 disturbance parameter"
            ));
        }
        let (norms, d_1m) = with_joints!(n, N => {
            let dist = Sinusoids::<N> {
                amp: std::array::from_fn(|i| d.amp[i]),
                omega: std::array::from_fn(|i| d.omega[i]),
                phase: std::array::from_fn(|i| d.phase[i]),
            };
            let d_1m: [f64; 3] = std::array::from_fn(|k| dist.one_norm_max(k as u32));
            let reference = r.fixed::<N>();
            (
                SignalNorms::with_disturbance_bounds(&reference, d_1m[1], d_1m[2]),
                d_1m,
            )
        })
        .ok_or_else(|| {
            format!(
                "Proposition 1's conditions are evaluated for chains of n = {}..={} joints, not {n}",
                JOINTS.start(),
                JOINTS.end()
            )
        })?;
        Ok(ChainProblem {
            chain: settings.plant.clone().prepare(),
            settings: settings.clone(),
            norms,
            d_1m,
        })
    }

    /// The number of joints.
    pub fn n(&self) -> usize {
        self.chain.n()
    }

    /// The chain's constants over `|q_i| ≤ r`.
    pub fn bounds(&self, r: f64, grid: GridOptions) -> ClassBounds {
        ClassBounds::new(&self.chain, r, grid)
    }

    /// Every condition for `gains` with the constants `b`, the constants (`k_g1`, `k_g2`
    /// and every signal norm) inflated by `1 + margin` when a margin is given (as
    /// [`crate::tune::inflate`]).
    pub fn evaluate(&self, gains: &GainsN, b: &ClassBounds, margin: Option<f64>) -> Evaluation {
        let n = self.n();
        with_joints!(n, N => {
            let plant = PlantConstants::<N> {
                inertia: std::array::from_fn(|i| b.inertia[i]),
                friction: std::array::from_fn(|i| b.friction[i]),
                k_g1: b.k_g1,
                k_g2: b.k_g2,
            };
            let mut s = Scalars::new(&plant, self.norms.clone());
            if let Some(m) = margin {
                s = crate::tune::inflate(&s, m);
            }
            let g = gains
                .to_gains::<N>()
                .expect("the gains have the chain's number of joints");
            evaluate(&g, &s)
        })
        .expect("n was checked by ChainProblem::new")
    }

    /// Whether every condition holds for `gains` with `k_g1`, `k_g2` over `|q_i| ≤ r`.
    pub fn holds(&self, gains: &GainsN, r: f64, grid: GridOptions) -> bool {
        self.evaluate(gains, &self.bounds(r, grid), None).holds
    }

    /// The largest `R ∈ [extent, π]` for which every condition holds over `|q_i| ≤ R`, as
    /// [`crate::certified_box`] (bisection to 1e-4 rad).
    pub fn certified_box(&self, gains: &GainsN, grid: GridOptions) -> Option<f64> {
        crate::largest_box(self.settings.reference.extent().min(PI), |r| {
            self.holds(gains, r, grid)
        })
    }

    /// The controller's `cert_*` parameters for this chain with the constants `b`.
    pub fn cert_settings(&self, b: &ClassBounds) -> Vec<(String, f64)> {
        let n = self.n();
        with_joints!(n, N => CertConstants::<N> {
            plant: PlantConstants {
                inertia: std::array::from_fn(|i| b.inertia[i]),
                friction: std::array::from_fn(|i| b.friction[i]),
                k_g1: b.k_g1,
                k_g2: b.k_g2,
            },
            d_dot_1m: self.norms.d_dot_1m,
            d_ddot_1m: self.norms.d_ddot_1m,
        }
        .settings())
        .expect("n was checked by ChainProblem::new")
    }
}

/// The certificate of a chain (`rise-cosim gains --plant PendulumChain_n<N>`).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainCertificate {
    pub problem: ChainProblem,
    pub bounds: ClassBounds,
    pub eval: Evaluation,
    /// See [`crate::Certificate::certified_box`].
    pub certified_box: Option<f64>,
}

impl ChainCertificate {
    /// The certificate over `|q_i| ≤ q_box`.
    pub fn new(settings: &ChainSettings, q_box: f64, grid: GridOptions) -> Result<Self, String> {
        let problem = ChainProblem::new(settings)?;
        let bounds = problem.bounds(q_box, grid);
        let eval = problem.evaluate(&settings.gains, &bounds, None);
        let certified_box = problem.certified_box(&settings.gains, grid);
        Ok(ChainCertificate {
            problem,
            bounds,
            eval,
            certified_box,
        })
    }
}

impl std::fmt::Display for ChainCertificate {
    /// The report of `rise-cosim gains --plant PendulumChain_n<N>` (as the plant's, without
    /// the true maxima of `ḟ`, `f̈`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.problem.n();
        let s = &self.problem.norms;
        let e = &self.eval;
        let g = &self.problem.settings.gains;
        writeln!(
            f,
            "PendulumChain_n{n}: the paper's class with n = {n} (constant diagonal M, g = dU/dq), \
             so Properties 1 and 2 hold with these constants and Proposition 1's conditions are \
             those of n = {n} joints (sqrt(n) = {:.6} in (48), (49)):",
            (n as f64).sqrt()
        )?;
        writeln!(f, "{}", self.bounds)?;
        writeln!(
            f,
            "Signals: ||qd'||_M = {:.6}; ||qd^(k)||_1M, k = 0..4: {:?}; ||d^(k)||_1M, k = 0..2: {:?}",
            s.qd_dot_m,
            s.qd_1m.map(|x| (x * 1e6).round() / 1e6),
            self.problem.d_1m.map(|x| (x * 1e6).round() / 1e6)
        )?;
        writeln!(
            f,
            "||f'||_1M : bound (48) {:.6}; ||f''||_1M: bound (49) {:.6}",
            e.fdot_bound, e.fddot_bound
        )?;
        writeln!(
            f,
            "Gains: alpha = {}, K1 = {:?}, K2 = {:?}, K3 = {:?}, K_I = {:?}, K_rho = {:?}",
            g.alpha, g.k1, g.k2, g.k3, g.k_i, g.k_rho
        )?;
        crate::write_conditions(f, e)?;
        writeln!(
            f,
            "Smallest K_rho satisfying (42): {:.6} (with the bounds (48), (49))",
            e.k_rho_min
        )?;
        match self.certified_box {
            Some(r) if r >= PI => writeln!(f, "Certified region: the whole torus (global)")?,
            Some(r) => writeln!(
                f,
                "Certified region: |q_i| <= {r:.4} rad (all conditions hold with k_g1, k_g2 over that box)"
            )?,
            None => writeln!(
                f,
                "Certified region: none (the conditions fail even in the smallest box {:.4} that holds the reference)",
                self.problem.settings.reference.extent()
            )?,
        }
        writeln!(f, "Caveat: {}", crate::BOX_CAVEAT)?;
        let over = if self.bounds.q_box >= PI {
            "the whole torus".to_string()
        } else {
            format!("|q_i| <= {}", self.bounds.q_box)
        };
        writeln!(
            f,
            "The controller's certificate parameters for this chain and disturbance (k_g1, k_g2 \
             over {over}); pass them to simulate (RiseController_n{n}) so the controller checks \
             its gains against this chain:"
        )?;
        for (name, x) in self.problem.cert_settings(&self.bounds) {
            writeln!(f, "  --set controller.{name}={x}")?;
        }
        Ok(())
    }
}
