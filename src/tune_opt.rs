//! `rise-cosim tune --optimize SPEC.toml`: the RISE gains tuned by simulation over the
//! uncertain plants and disturbances of a sweep spec, with Proposition 1's certificate as an
//! optional constraint — the "optimization-based procedure for tuning of controller gains"
//! the paper leaves for future work.
//!
//! # The problem
//!
//! - **The runs.** The spec's scenario, `[set]`, `[grid]` and `[sample]` define the runs
//!   (design contract §7); a candidate's gains are added to `[set]` (replacing any the spec
//!   sets) and its runs are made by [`cosim::sweep`] on `jobs` workers. Every candidate runs
//!   the same draws (common random numbers: a draw depends only on the seed, the sample and
//!   the variable), so two candidates differ only by their gains.
//! - **The loop.** Any closed loop whose `controller` is a RiseController of n joints (its
//!   number of `K1[i]` variables): the paper's ClosedLoop.ssp (n = 3), Chain6Loop.ssp
//!   (n = 6), ArmLoop.ssp (n = 2). The certificate is that of the loop's plant when
//!   Proposition 1 covers it (PendulumPlant; a PendulumChain of n: the n-joint conditions of
//!   `certificate::joints`); for the TwoLinkArm (M depends on q) it cannot be evaluated: the
//!   report says so, `--q-box` is refused, and the tuning uses the TV(u) budget and the error
//!   metric only.
//! - **What is tuned.** α, K1, K2, K3, K_I, K_rho, diagonal: one value per gain shared by the
//!   n joints (the default), or one per joint (`per_joint`); α is one value either way.
//!   Each gain lies in bounds [lo, hi] ([`DEFAULT_BOUNDS`], overridden by the spec's
//!   `[tune.bounds]`, overridden by `--bound`); lo = hi fixes it. The search works on
//!   x ∈ [0, 1] per tuned value, logarithmic in the gain when lo > 0, linear when lo = 0.
//! - **Objective.** The 95th percentile over the runs of `max_abs_e_last5s` (max |q̃| over
//!   the last 5 s, worst joint), as `rise-cosim report` computes it.
//! - **Constraints.** (1) The p95 of `tv_u_per_s` (total variation of u per second over
//!   [10, 20] s) is at most `max_tv_ratio` (default 1) times that of the starting gains (the
//!   spec's: FMU start values, scenario, `[set]`). (2) With a box R (`--q-box`), every
//!   condition of Proposition 1 holds with k_g1, k_g2 over |q_i| ≤ R for **each run's own
//!   plant, disturbance and reference**, with the relative margin m of `rise-cosim tune`: at
//!   the constants inflated by 1 + m ([`certificate::tune::inflate`]). The plant
//!   bounds of each run are computed once (they do not depend on the gains); a candidate's
//!   check is then a few microseconds per run. (3) Every run ends `ok` with finite metrics.
//! - **Constraint handling: feasibility ranking** (Deb's rules), which a rank-based
//!   optimiser applies exactly: a feasible candidate's fitness is log10 of its objective; an
//!   infeasible one's is 1000 plus its violation (the relative TV excess plus, averaged over
//!   the runs, the sum over the failed conditions of ln(1 + (rhs − lhs)/max(|rhs|, 1))); a
//!   candidate with failed runs scores 2000 plus the fraction that failed. So every feasible
//!   candidate ranks above every infeasible one, feasible ones by objective, infeasible ones
//!   by violation. A point outside [0, 1] is evaluated at its projection and pays
//!   100·(distance)² on top.
//! - **The optimiser** is CMA-ES from the `cmaes` crate (seeded; default population
//!   4 + ⌊3 ln n⌋, initial step 0.15 in x), started at the starting gains (projected into
//!   the bounds), or at `initial` (e.g. the gains of the procedure (a)-(d), for a box
//!   constraint the paper's gains are far from). The budget counts every candidate run on
//!   the tuning draw, the start (and the initial point) included: f + λ·⌊(budget − f)/λ⌋
//!   evaluations, f = 1 or 2. The result is the best feasible candidate
//!   evaluated (not the distribution's mean), or, when none is feasible, the least
//!   violating, flagged as such.
//! - **Reproducibility.** `seed` (default: the spec's) is the draws' seed and the
//!   optimiser's; the validation draw uses seed + 2³² with `validation_samples` samples
//!   (default: the spec's). Runs are bit-for-bit deterministic, so the same command gives the
//!   same gains on any number of workers.
//!
//! # The report
//!
//! For the starting gains, the tuned gains and any gain sets given to compare: on the tuning
//! draw and on the validation draw, the median, p95 and maximum of each of the paper's five
//! metrics, and the certificate: per run, with that run's own plant, over the whole torus
//! and over the box the run stayed in (as `rise-cosim sweep --certificate`), over |q_i| ≤ R
//! with the margin when a box is asked for, and each run's certified box (the largest R for
//! which every condition holds, on the coarse grid); and the certified box of the nominal
//! plant (the spec without its samples, as `rise-cosim gains` gives it).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

use certificate::bounds::ClassBounds;
use certificate::cli::{LawSetting, settings};
use certificate::joints::{ChainProblem, GainsN, chain_settings};
use certificate::signals::signal_norms;
use certificate::tune::inflate;
use certificate::{
    Certificate, GridOptions, PlantBounds, Problem, Scalars, certified_box, evaluate,
};
use cosim::master::Options;
use cosim::sweep::spec::{SetEntry, SpecValue};
use cosim::sweep::{Baseline, Metric, Plan, Spec, Status};
use cosim::system::System;
use rayon::prelude::*;
use serde::Serialize;

use crate::report::{PAPER_METRICS, paper_sweep_metric};
use crate::sweep_certificate::{
    CERTIFICATE_METRICS, CertLoop, CertPlant, certificate_metric, controller_joints, settings_of,
};
use crate::sweep_report::quantile;

/// The tuned gains, by their controller variable names (arrays `NAME[1]..NAME[n]` but α).
pub const GAIN_NAMES: [&str; 6] = ["alpha", "K1", "K2", "K3", "K_I", "K_rho"];

/// The default bounds of each gain of [`GAIN_NAMES`]: wide enough to hold the paper's gains
/// and those of the procedure (a)-(d) with a global certificate (K_rho ≈ 1300 for Fig. 4).
pub const DEFAULT_BOUNDS: [(f64, f64); 6] = [
    (1.0, 50.0),
    (1.0, 1000.0),
    (0.1, 1000.0),
    (1.0, 2000.0),
    (1.0, 2000.0),
    (1.0, 3000.0),
];

/// The spec's own table for the tuner (the sweep ignores it).
pub const SPEC_SECTION: &str = "tune";

/// The keys of `[tune]`.
const SECTION_KEYS: [&str; 7] = [
    "per_joint",
    "margin",
    "budget",
    "q_box",
    "max_tv_ratio",
    "validation_samples",
    "bounds",
];

/// The default budget (candidate evaluations on the tuning draw, the start included).
pub const DEFAULT_BUDGET: usize = 120;

/// The default relative margin of the certificate constraint (as `rise-cosim tune`).
pub const DEFAULT_MARGIN: f64 = 0.1;

/// The optimiser's initial step in the normalised coordinates x ∈ [0, 1].
const INITIAL_STEP: f64 = 0.15;

/// The objective's metric and the constraint's.
const OBJECTIVE: &str = "max_abs_e_last5s";
const TV: &str = "tv_u_per_s";

/// The offset of the validation draw's seed.
pub const VALIDATION_SEED_OFFSET: u64 = 1 << 32;

/// Bounds of one gain, from a flag or the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundSetting {
    /// One of [`GAIN_NAMES`].
    pub name: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound (= `lo` fixes the gain).
    pub hi: f64,
    /// Where it was given, for messages.
    pub origin: String,
}

impl BoundSetting {
    /// Parses `NAME=LO:HI` (`--bound K_rho=10:500`).
    pub fn parse(text: &str) -> Result<BoundSetting, String> {
        let bad = || {
            format!(
                "--bound `{text}`: expected NAME=LO:HI with NAME one of {} (e.g. K_rho=10:500)",
                GAIN_NAMES.join(", ")
            )
        };
        let (name, range) = text.split_once('=').ok_or_else(bad)?;
        let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
        let num = |s: &str| s.trim().parse::<f64>().map_err(|_| bad());
        let b = BoundSetting {
            name: name.trim().to_owned(),
            lo: num(lo)?,
            hi: num(hi)?,
            origin: format!("--bound {text}"),
        };
        b.check()?;
        Ok(b)
    }

    /// The checks every bound must pass.
    fn check(&self) -> Result<(), String> {
        let o = &self.origin;
        if !GAIN_NAMES.contains(&self.name.as_str()) {
            return Err(format!(
                "{o}: `{}` is not a tuned gain{}; the gains are {}",
                self.name,
                cosim::system::did_you_mean(&self.name, GAIN_NAMES.iter().copied()),
                GAIN_NAMES.join(", ")
            ));
        }
        if !(self.lo.is_finite() && self.hi.is_finite()) {
            return Err(format!("{o}: the bounds must be finite numbers"));
        }
        if self.lo < 0.0 {
            return Err(format!(
                "{o}: the lower bound {} is negative (the controller refuses negative gains)",
                self.lo
            ));
        }
        if self.name == "alpha" && self.lo <= 0.0 {
            return Err(format!(
                "{o}: alpha must stay positive, so its lower bound must be > 0, not {}",
                self.lo
            ));
        }
        if self.lo > self.hi {
            return Err(format!(
                "{o}: the lower bound {} is above the upper bound {} (lo = hi fixes a gain)",
                self.lo, self.hi
            ));
        }
        Ok(())
    }
}

/// What `rise-cosim tune --optimize` is asked; `None` means "the spec's `[tune]` value,
/// else the default".
#[derive(Debug, Clone, Default)]
pub struct Request {
    /// The sweep spec.
    pub spec: PathBuf,
    /// Candidate evaluations on the tuning draw, the start included.
    pub budget: Option<usize>,
    /// The seed of the draws and of the optimiser (default: the spec's `seed`).
    pub seed: Option<u64>,
    /// Constrain the certificate over |q_i| ≤ R.
    pub q_box: Option<f64>,
    /// The certificate constraint's relative margin.
    pub margin: Option<f64>,
    /// One value per joint (true) or shared; `None`: the spec's, else shared.
    pub per_joint: Option<bool>,
    /// Bounds overriding the spec's and the defaults.
    pub bounds: Vec<BoundSetting>,
    /// p95 TV(u) ≤ this × the starting gains' p95 TV(u).
    pub max_tv_ratio: Option<f64>,
    /// Samples of the validation draw.
    pub validation_samples: Option<u64>,
    /// Workers.
    pub jobs: usize,
    /// Other gain sets to report beside the start and the result: (name, gains).
    pub compare: Vec<(String, GainFile)>,
    /// Where the search starts (default: the starting gains); the TV(u) limit stays the
    /// starting gains'. It is evaluated as the second candidate.
    pub initial: Option<GainFile>,
}

/// A gain set read from a file (an .ssv of controller gains): `alpha` and `NAME[i]` values
/// over the controller FMU's defaults, sized when the loop's number of joints is known.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GainFile {
    /// The file, for messages.
    pub origin: String,
    /// (`alpha` or one of [`GAIN_NAMES`]' arrays, joint 1-based (`None` for α), value,
    /// where in the file).
    pub values: Vec<(String, Option<usize>, f64, String)>,
}

impl GainFile {
    /// The gains for a controller of `n` joints: the FMU's defaults with the file's values.
    pub fn gains(&self, n: usize) -> Result<GainsN, String> {
        let mut g = GainsN::defaults(n);
        for (name, joint, v, at) in &self.values {
            match (name.as_str(), joint) {
                ("alpha", None) => g.alpha = *v,
                (base, Some(i)) if (1..=n).contains(i) => match g.array_mut(base) {
                    Some(a) => a[i - 1] = *v,
                    None => return Err(format!("{}: `{name}` is not a gain ({at})", self.origin)),
                },
                _ => {
                    return Err(format!(
                        "{}: `{name}{}` is not a gain of a controller of {n} joints ({at})",
                        self.origin,
                        joint.map(|i| format!("[{i}]")).unwrap_or_default()
                    ));
                }
            }
        }
        Ok(g)
    }
}

/// The spec's `[tune]` table.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpecOptions {
    /// `per_joint`.
    pub per_joint: Option<bool>,
    /// `margin`.
    pub margin: Option<f64>,
    /// `budget`.
    pub budget: Option<usize>,
    /// `q_box`.
    pub q_box: Option<f64>,
    /// `max_tv_ratio`.
    pub max_tv_ratio: Option<f64>,
    /// `validation_samples`.
    pub validation_samples: Option<u64>,
    /// `[tune.bounds]`.
    pub bounds: Vec<BoundSetting>,
}

/// Reads the `[tune]` table of a spec's text (absent: all `None`).
pub fn spec_options(text: &str, file: &Path) -> Result<SpecOptions, String> {
    let table: toml::Table =
        toml::from_str(text).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut out = SpecOptions::default();
    let Some(section) = table.get(SPEC_SECTION) else {
        return Ok(out);
    };
    let line = text
        .lines()
        .position(|l| l.trim_start().starts_with("[tune"))
        .map(|i| i + 1);
    let at = match line {
        Some(l) => format!("{}:{l} [tune]", file.display()),
        None => format!("{} [tune]", file.display()),
    };
    let toml::Value::Table(t) = section else {
        return Err(format!("{at}: `tune` must be a table ([tune])"));
    };
    let number = |k: &str, v: &toml::Value| -> Result<f64, String> {
        match v {
            toml::Value::Float(x) if x.is_finite() => Ok(*x),
            toml::Value::Integer(i) => Ok(*i as f64),
            _ => Err(format!("{at}: `{k}` must be a finite number")),
        }
    };
    let count = |k: &str, v: &toml::Value, min: i64| -> Result<u64, String> {
        match v {
            toml::Value::Integer(i) if *i >= min => Ok(*i as u64),
            _ => Err(format!("{at}: `{k}` must be an integer ≥ {min}")),
        }
    };
    for (k, v) in t {
        match k.as_str() {
            "per_joint" => match v {
                toml::Value::Boolean(b) => out.per_joint = Some(*b),
                _ => return Err(format!("{at}: `per_joint` must be true or false")),
            },
            "margin" => out.margin = Some(number(k, v)?),
            "budget" => out.budget = Some(count(k, v, 2)? as usize),
            "q_box" => out.q_box = Some(number(k, v)?),
            "max_tv_ratio" => out.max_tv_ratio = Some(number(k, v)?),
            "validation_samples" => out.validation_samples = Some(count(k, v, 1)?),
            "bounds" => {
                let toml::Value::Table(b) = v else {
                    return Err(format!(
                        "{at}: `bounds` must be a table of NAME = [lo, hi] ([tune.bounds])"
                    ));
                };
                for (name, range) in b {
                    let origin = format!("{at} bounds.{name}");
                    let pair = match range {
                        toml::Value::Array(a) if a.len() == 2 => {
                            match (number(name, &a[0]), number(name, &a[1])) {
                                (Ok(lo), Ok(hi)) => Some((lo, hi)),
                                _ => None,
                            }
                        }
                        _ => None,
                    };
                    let Some((lo, hi)) = pair else {
                        return Err(format!(
                            "{origin}: a bound is written NAME = [lo, hi] with two finite numbers"
                        ));
                    };
                    let bound = BoundSetting {
                        name: name.clone(),
                        lo,
                        hi,
                        origin,
                    };
                    bound.check()?;
                    out.bounds.push(bound);
                }
            }
            other => {
                return Err(format!(
                    "{at}: unknown key `{other}`{}; its keys are {}",
                    cosim::system::did_you_mean(other, SECTION_KEYS.iter().copied()),
                    SECTION_KEYS.join(", ")
                ));
            }
        }
    }
    Ok(out)
}

/// One coordinate of the search: a gain (index into [`GAIN_NAMES`]) on one joint or on all.
#[derive(Debug, Clone, Serialize)]
pub struct Dimension {
    /// `K1` or `K1[2]`.
    pub name: String,
    /// Index into [`GAIN_NAMES`].
    #[serde(skip)]
    pub gain: usize,
    /// The joint (0-based), or `None` for every joint (and for α).
    #[serde(skip)]
    pub joint: Option<usize>,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Logarithmic scale (lo > 0).
    pub log: bool,
}

impl Dimension {
    fn value(&self, x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        if self.log {
            self.lo * (self.hi / self.lo).powf(x)
        } else {
            self.lo + (self.hi - self.lo) * x
        }
    }

    fn coordinate(&self, v: f64) -> f64 {
        let v = v.clamp(self.lo, self.hi);
        if self.log {
            (v / self.lo).ln() / (self.hi / self.lo).ln()
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }
}

/// The gain `k` of [`GAIN_NAMES`] on each joint.
fn gain_values(g: &GainsN, k: usize) -> Vec<f64> {
    match k {
        0 => vec![g.alpha; g.n()],
        _ => g.array(GAIN_NAMES[k]).expect("GAIN_NAMES' arrays").to_vec(),
    }
}

fn set_gain(g: &mut GainsN, k: usize, joint: Option<usize>, v: f64) {
    if k == 0 {
        g.alpha = v;
        return;
    }
    let arr = g.array_mut(GAIN_NAMES[k]).expect("GAIN_NAMES' arrays");
    match joint {
        Some(i) => arr[i] = v,
        None => arr.iter_mut().for_each(|x| *x = v),
    }
}

/// The gains as `controller.NAME[i]` settings.
pub fn gain_settings(g: &GainsN) -> Vec<(String, f64)> {
    let mut out = vec![("controller.alpha".to_owned(), g.alpha)];
    for (k, name) in GAIN_NAMES.iter().enumerate().skip(1) {
        for (i, v) in gain_values(g, k).iter().enumerate() {
            out.push((format!("controller.{name}[{}]", i + 1), *v));
        }
    }
    out
}

/// The names of the gains of a controller of `n` joints (`controller.alpha`,
/// `controller.K1[1]`, …), in [`gain_settings`]' order.
fn gain_parameters(n: usize) -> Vec<String> {
    gain_settings(&GainsN::defaults(n))
        .into_iter()
        .map(|(name, _)| name)
        .collect()
}

/// The gains as one JSON-friendly record.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[allow(non_snake_case)]
pub struct GainValues {
    /// α.
    pub alpha: f64,
    /// K1 per joint.
    pub K1: Vec<f64>,
    /// K2 per joint.
    pub K2: Vec<f64>,
    /// K3 per joint.
    pub K3: Vec<f64>,
    /// K_I per joint.
    pub K_I: Vec<f64>,
    /// K_rho per joint.
    pub K_rho: Vec<f64>,
}

impl From<&GainsN> for GainValues {
    fn from(g: &GainsN) -> Self {
        GainValues {
            alpha: g.alpha,
            K1: g.k1.clone(),
            K2: g.k2.clone(),
            K3: g.k3.clone(),
            K_I: g.k_i.clone(),
            K_rho: g.k_rho.clone(),
        }
    }
}

impl From<&GainValues> for GainsN {
    fn from(g: &GainValues) -> Self {
        GainsN {
            alpha: g.alpha,
            k1: g.K1.clone(),
            k2: g.K2.clone(),
            k3: g.K3.clone(),
            k_i: g.K_I.clone(),
            k_rho: g.K_rho.clone(),
        }
    }
}

/// One candidate evaluated on the tuning draw.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// 0 for the start, then in the optimiser's order.
    pub index: usize,
    /// Its gains (inside the bounds but for the start).
    pub gains: GainValues,
    /// p95 of max_abs_e_last5s over the ok runs \[rad\].
    pub p95_error: f64,
    /// p95 of tv_u_per_s over the ok runs \[N.m/s\].
    pub p95_tv: f64,
    /// Runs not ok, or with a non-finite objective or TV.
    pub failed_runs: usize,
    /// Their fraction.
    #[serde(skip)]
    failed_fraction: f64,
    /// The certificate's mean violation over the runs (0 without a box).
    #[serde(skip)]
    cert_violation: f64,
    /// Runs certified over the box with the margin (`None` without a box).
    pub certified_runs: Option<usize>,
    /// Every constraint holds.
    pub feasible: bool,
    /// The violation (0 when feasible).
    pub violation: f64,
    /// The fitness the optimiser ranked (see the module documentation).
    pub fitness: f64,
}

impl Candidate {
    /// Feasibility, violation and fitness against the TV(u) limit (see the module
    /// documentation: feasibility ranking).
    fn rank(&mut self, tv_limit: f64) {
        let tv_excess = (self.p95_tv / tv_limit - 1.0).max(0.0);
        self.violation = tv_excess + self.cert_violation;
        if self.failed_runs > 0 {
            self.feasible = false;
            self.violation = f64::INFINITY;
            self.fitness = 2000.0 + self.failed_fraction;
        } else if self.violation > 0.0 {
            self.feasible = false;
            self.fitness = 1000.0 + self.violation;
        } else {
            self.feasible = true;
            self.fitness = self.p95_error.max(1e-300).log10();
        }
    }
}

/// Median, p95 and maximum of one metric over the ok runs with a finite value.
#[derive(Debug, Clone, Serialize)]
pub struct MetricStats {
    /// The metric.
    pub name: String,
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

/// One gain set on one draw.
#[derive(Debug, Clone, Serialize)]
pub struct DrawReport {
    /// The draws' seed.
    pub seed: u64,
    /// Runs.
    pub runs: usize,
    /// Runs that ended ok.
    pub ok: usize,
    /// The paper's five metrics.
    pub metrics: Vec<MetricStats>,
    /// Runs certified over the whole torus (their own plant); `None` when Proposition 1
    /// does not cover the plant.
    pub cert_global: Option<usize>,
    /// Runs certified over the box they stayed in.
    pub cert_own_box: Option<usize>,
    /// Runs certified over |q_i| ≤ R with the margin (with a box only).
    pub cert_q_box: Option<usize>,
    /// Runs with some certified box.
    pub with_certified_box: Option<usize>,
    /// The smallest certified box over the runs that have one \[rad\] (π: global).
    pub min_certified_box: Option<f64>,
    /// Each run's max_abs_e_last5s (NaN for a run that did not end ok), in run order.
    pub errors: Vec<f64>,
}

impl DrawReport {
    /// The statistics of a metric.
    pub fn metric(&self, name: &str) -> Option<&MetricStats> {
        self.metrics.iter().find(|m| m.name == name)
    }
}

/// One gain set's report.
#[derive(Debug, Clone, Serialize)]
pub struct GainReport {
    /// `start`, `tuned` or a compared set's name.
    pub name: String,
    /// The gains.
    pub gains: GainValues,
    /// On the tuning draw.
    pub tuning: DrawReport,
    /// On the validation draw.
    pub validation: DrawReport,
    /// The certified box of the nominal plant (the spec without its samples) \[rad\];
    /// π: global; `None`: none.
    pub nominal_certified_box: Option<f64>,
}

/// What the tuner did and found.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// The spec.
    pub spec: PathBuf,
    /// The draws' and the optimiser's seed.
    pub seed: u64,
    /// The validation draw's seed.
    pub validation_seed: u64,
    /// Runs per candidate on the tuning draw.
    pub tuning_runs: u64,
    /// Runs on the validation draw.
    pub validation_runs: u64,
    /// One value per joint.
    pub per_joint: bool,
    /// The certificate box constraint R, if any.
    pub q_box: Option<f64>,
    /// Its relative margin.
    pub margin: f64,
    /// The TV(u) limit: p95 of tv_u_per_s \[N.m/s\].
    pub tv_limit: f64,
    /// The ratio to the start's p95 TV(u) it was made from.
    pub max_tv_ratio: f64,
    /// The budget asked.
    pub budget: usize,
    /// The controller's number of joints.
    #[serde(skip)]
    pub joints: usize,
    /// Why the certificate is not evaluated (a plant Proposition 1 does not cover), if so.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate_not_evaluated: Option<String>,
    /// The search coordinates.
    pub dimensions: Vec<Dimension>,
    /// Every candidate, in order (the start first).
    pub history: Vec<Candidate>,
    /// The chosen candidate's index in `history`.
    pub best: usize,
    /// Whether it satisfies every constraint.
    pub feasible: bool,
    /// Why the optimiser stopped.
    pub termination: Vec<String>,
    /// Notes (starting gains outside the bounds, …).
    pub notes: Vec<String>,
    /// The start, the result, then the compared sets.
    pub sets: Vec<GainReport>,
    /// Wall time of the search \[s\].
    pub search_seconds: f64,
    /// Wall time of everything \[s\].
    pub total_seconds: f64,
}

impl Outcome {
    /// The tuned gains.
    pub fn tuned(&self) -> GainsN {
        GainsN::from(&self.history[self.best].gains)
    }
}

/// The runs of one gain set: per run, status ok and the metric values by name.
struct Runs {
    names: Vec<String>,
    /// (ok, values), in run order.
    rows: Vec<(bool, Vec<f64>)>,
}

impl Runs {
    fn column(&self, name: &str) -> Vec<f64> {
        let j = self.names.iter().position(|n| n == name);
        self.rows
            .iter()
            .map(|(ok, v)| match (ok, j) {
                (true, Some(j)) => v[j],
                _ => f64::NAN,
            })
            .collect()
    }
}

fn p95(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    quantile(&v, 0.95)
}

fn stats(name: &str, values: &[f64]) -> MetricStats {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    MetricStats {
        name: name.to_owned(),
        median: quantile(&v, 0.5),
        p95: quantile(&v, 0.95),
        max: v.last().copied().unwrap_or(f64::NAN),
    }
}

/// A run's certificate problem: the paper's plant, or a chain of n.
enum CertProblem {
    Pendulum(Box<Problem>),
    Chain(Box<ChainProblem>),
}

/// The constants over the box |q_i| ≤ R of one run, inflated by the margin (the plant's) or
/// to be evaluated with it (a chain's).
enum Boxed {
    Pendulum(Scalars),
    Chain(ClassBounds),
}

/// Per run, what the certificate needs: its problem (None for the sliding-mode law, an
/// external reference, or a plant Proposition 1 does not cover) and, with a box, the
/// constants over it.
struct RunCertificate {
    problem: Option<CertProblem>,
    boxed: Option<Boxed>,
}

/// How far a failed condition is from holding: ln(1 + (rhs − lhs) / max(|rhs|, 1)). Zero at
/// the boundary and growing without saturating (a margin relative to the condition's own
/// size would be −1 for every failure of a condition with rhs = 0, such as λm{Q} > 0, and
/// would give the optimiser no direction).
fn condition_violation(c: &certificate::Condition) -> f64 {
    let gap = c.rhs - c.lhs;
    if !gap.is_finite() {
        return 10.0;
    }
    (gap.max(0.0) / c.rhs.abs().max(1.0)).ln_1p()
}

/// The tuner: a loaded system, the two draws, the bounds.
struct Tuner<'a> {
    system: &'a System,
    baseline: Baseline,
    tuning: Spec,
    validation: Spec,
    names: Vec<String>,
    jobs: usize,
    dims: Vec<Dimension>,
    /// The spec's gains: the first candidate, whose p95 TV(u) sets the limit.
    start: GainsN,
    /// What every candidate has where the search does not move it (fixed gains).
    base: GainsN,
    q_box: Option<f64>,
    margin: f64,
    /// The certificate's view of the loop, or why Proposition 1 does not cover it.
    cert: Result<CertLoop, String>,
}

impl<'a> Tuner<'a> {
    /// The spec with the gains in `[set]`.
    fn with_gains(spec: &Spec, gains: &GainsN) -> Spec {
        let mut s = spec.clone();
        let settings = gain_settings(gains);
        s.set
            .retain(|e| !settings.iter().any(|(n, _)| *n == e.name));
        s.set.extend(settings.into_iter().map(|(name, v)| SetEntry {
            name,
            value: SpecValue::Float(v),
            line: 0,
        }));
        s
    }

    fn plan(&self, spec: Spec, metrics: Vec<Metric>) -> Result<Plan<'a>, String> {
        Plan::new(self.system, spec, self.baseline.clone(), metrics).map_err(|e| e.to_string())
    }

    fn paper_metric(&self) -> Metric {
        paper_sweep_metric(self.names.iter().map(String::as_str))
            .expect("checked in prepare: the closed loop has the paper's metrics")
    }

    /// Runs a gain set on a draw with `metrics`.
    fn run(&self, spec: &Spec, gains: &GainsN, metrics: Vec<Metric>) -> Result<Runs, String> {
        let plan = self.plan(Self::with_gains(spec, gains), metrics)?;
        let names = plan.metric_names();
        let offset = cosim::sweep::table::FIXED_COLUMNS.len() + plan.variables().len();
        let ids = plan.ids(None);
        let mut rows: Vec<(u64, bool, Vec<f64>)> = Vec::with_capacity(ids.len());
        let options = Options {
            log_sink: cosim::fmi2::null_sink(),
            ..Options::default()
        };
        plan.execute(&ids, self.jobs, &options, None, &mut |row| {
            let fields = cosim::sweep::table::split_fields(&row.line);
            let values = fields[offset..]
                .iter()
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            rows.push((row.id, row.status == Status::Ok, values));
            true
        })
        .map_err(|e| e.to_string())?;
        rows.sort_by_key(|r| r.0);
        Ok(Runs {
            names,
            rows: rows.into_iter().map(|(_, ok, v)| (ok, v)).collect(),
        })
    }

    /// A run's certificate problem from its settings; `None` for the sliding-mode law or an
    /// external reference.
    fn problem(cert: &CertLoop, items: &[String]) -> Result<Option<CertProblem>, String> {
        let items: Vec<&str> = items.iter().map(String::as_str).collect();
        Ok(match cert.plant {
            CertPlant::Pendulum => {
                let s = settings(&items)?;
                (s.law == LawSetting::Rise && !s.external_reference)
                    .then_some(CertProblem::Pendulum(Box::new(s.problem)))
            }
            CertPlant::Chain(n) => {
                let s = chain_settings(n, &items)?;
                if s.law == LawSetting::Rise && !s.external_reference {
                    Some(CertProblem::Chain(Box::new(ChainProblem::new(&s)?)))
                } else {
                    None
                }
            }
        })
    }

    /// The certificate's data of every run of a draw.
    fn certificates(&self, spec: &Spec) -> Result<Vec<RunCertificate>, String> {
        let plan = self.plan(spec.clone(), Vec::new())?;
        let Ok(cert) = &self.cert else {
            return Ok(plan
                .ids(None)
                .iter()
                .map(|_| RunCertificate {
                    problem: None,
                    boxed: None,
                })
                .collect());
        };
        let problems: Vec<Option<CertProblem>> = plan
            .ids(None)
            .iter()
            .map(|&r| {
                let items = cert
                    .run_settings(self.system, &plan.bindings(r))
                    .ok_or("the closed loop lacks a variable the certificate reads")?;
                Self::problem(cert, &items).map_err(|e| format!("run {r}: {e}"))
            })
            .collect::<Result<_, String>>()?;
        let (q_box, margin) = (self.q_box, self.margin);
        Ok(problems
            .into_par_iter()
            .map(|problem| {
                let boxed = match (&problem, q_box) {
                    (Some(CertProblem::Pendulum(p)), Some(r)) => {
                        let bounds = PlantBounds::new(&p.plant, r.min(PI), GridOptions::coarse());
                        let norms = signal_norms(&p.reference, &p.disturbance);
                        Some(Boxed::Pendulum(inflate(
                            &Scalars::new(&bounds.constants(), norms),
                            margin,
                        )))
                    }
                    (Some(CertProblem::Chain(p)), Some(r)) => {
                        Some(Boxed::Chain(p.bounds(r.min(PI), GridOptions::coarse())))
                    }
                    _ => None,
                };
                RunCertificate { problem, boxed }
            })
            .collect())
    }

    /// (runs certified over the box with the margin, mean violation) of a gain set.
    fn box_verdict(gains: &GainsN, certs: &[RunCertificate], margin: f64) -> (usize, f64) {
        let three = gains.to_gains::<3>();
        let mut certified = 0;
        let mut violation = 0.0;
        for c in certs {
            let e = match (&c.boxed, &c.problem) {
                (Some(Boxed::Pendulum(s)), _) => Some(evaluate(
                    &three.expect("the paper's plant has three joints"),
                    s,
                )),
                (Some(Boxed::Chain(b)), Some(CertProblem::Chain(p))) => {
                    Some(p.evaluate(gains, b, Some(margin)))
                }
                _ => None,
            };
            match e {
                Some(e) => {
                    if e.holds {
                        certified += 1;
                    } else {
                        violation += e
                            .conditions
                            .iter()
                            .filter(|c| !c.holds)
                            .map(condition_violation)
                            .sum::<f64>()
                            .max(1e-6);
                    }
                }
                // The sliding-mode law or an external reference: nothing to certify.
                None => violation += 1.0,
            }
        }
        (certified, violation / certs.len().max(1) as f64)
    }

    fn gains_of(&self, x: &[f64]) -> GainsN {
        let mut g = self.base.clone();
        for (d, &xi) in self.dims.iter().zip(x) {
            set_gain(&mut g, d.gain, d.joint, d.value(xi));
        }
        g
    }

    /// The full report of a gain set.
    fn report(
        &self,
        name: &str,
        gains: &GainsN,
        certs: [&[RunCertificate]; 2],
    ) -> Result<GainReport, String> {
        let mut draws = Vec::new();
        for (spec, certs) in [&self.tuning, &self.validation].into_iter().zip(certs) {
            let mut metrics = vec![self.paper_metric()];
            metrics.extend(certificate_metric(self.names.iter().map(String::as_str)));
            let runs = self.run(spec, gains, metrics)?;
            let covered = self.cert.is_ok();
            let count = |name: &str| {
                covered.then(|| runs.column(name).iter().filter(|&&v| v == 1.0).count())
            };
            let boxes: Vec<Option<f64>> = certs
                .par_iter()
                .map(|c| match c.problem.as_ref()? {
                    CertProblem::Pendulum(p) => {
                        let problem = Problem {
                            gains: gains.to_gains::<3>().expect("three joints"),
                            grid: GridOptions::coarse(),
                            ..(**p).clone()
                        };
                        let norms = signal_norms(&p.reference, &p.disturbance);
                        certified_box(&problem, &norms, p.reference.extent())
                    }
                    CertProblem::Chain(p) => p.certified_box(gains, GridOptions::coarse()),
                })
                .collect();
            draws.push(DrawReport {
                seed: spec.seed,
                runs: runs.rows.len(),
                ok: runs.rows.iter().filter(|r| r.0).count(),
                metrics: PAPER_METRICS
                    .iter()
                    .map(|m| stats(m, &runs.column(m)))
                    .collect(),
                cert_global: count(CERTIFICATE_METRICS[0]),
                cert_own_box: count(CERTIFICATE_METRICS[1]),
                cert_q_box: self
                    .q_box
                    .map(|_| Self::box_verdict(gains, certs, self.margin).0),
                with_certified_box: covered.then(|| boxes.iter().flatten().count()),
                min_certified_box: boxes.iter().flatten().copied().reduce(f64::min),
                errors: runs.column(OBJECTIVE),
            });
        }
        let validation = draws.pop().expect("two draws");
        let tuning = draws.pop().expect("two draws");
        Ok(GainReport {
            name: name.to_owned(),
            gains: GainValues::from(gains),
            tuning,
            validation,
            nominal_certified_box: self.nominal_box(gains)?,
        })
    }

    /// The certified box of the nominal plant (the spec without samples, grid point 0),
    /// with the default grid, as `rise-cosim gains`; `None` also when Proposition 1 does not
    /// cover the plant.
    fn nominal_box(&self, gains: &GainsN) -> Result<Option<f64>, String> {
        let Ok(cert) = &self.cert else {
            return Ok(None);
        };
        let mut spec = self.tuning.clone();
        spec.sample.clear();
        spec.samples = 1;
        let plan = self.plan(spec, Vec::new())?;
        let items = cert
            .run_settings(self.system, &plan.bindings(0))
            .ok_or("the closed loop lacks a variable the certificate reads")?;
        Ok(match Self::problem(cert, &items)? {
            None => None,
            Some(CertProblem::Pendulum(p)) => {
                Certificate::new(&Problem {
                    gains: gains.to_gains::<3>().expect("three joints"),
                    ..*p
                })
                .certified_box
            }
            Some(CertProblem::Chain(p)) => p.certified_box(gains, GridOptions::default()),
        })
    }
}

/// Tunes the gains (see the module documentation). `progress` sees each candidate as it is
/// evaluated. Errors are messages naming the spec, the flag or the gain at fault.
pub fn optimize(
    req: &Request,
    progress: &mut dyn FnMut(&Candidate, usize),
) -> Result<Outcome, String> {
    let started = Instant::now();
    let text = std::fs::read_to_string(&req.spec)
        .map_err(|e| format!("read {}: {e}", req.spec.display()))?;
    let mut spec = Spec::parse_with_extensions(&text, &req.spec, &[SPEC_SECTION])
        .map_err(|e| e.to_string())?;
    let opts = spec_options(&text, &req.spec)?;
    let file = req.spec.display().to_string();
    if spec.metrics.is_some() {
        return Err(format!(
            "{file}: [metrics] is not used by tune --optimize (its objective and constraint are \
             the paper's {OBJECTIVE} and {TV}); remove the table"
        ));
    }
    for name in spec
        .grid
        .iter()
        .map(|a| (&a.name, "grid", a.line))
        .chain(spec.sample.iter().map(|e| (&e.name, "sample", e.line)))
    {
        let (n, section, line) = name;
        let base = n.split('[').next().unwrap_or(n);
        if GAIN_NAMES.iter().any(|g| base == format!("controller.{g}")) {
            return Err(format!(
                "{file}:{line}: [{section}] `{n}` is a tuned gain; tune --optimize sets the \
                 gains itself (to hold one at a value, give it bounds lo = hi, e.g. \
                 --bound {g}=10:10)",
                g = base.trim_start_matches("controller.")
            ));
        }
    }
    let crate::sweep_setup::SweepSystem {
        system,
        baseline,
        names,
    } = crate::sweep_setup::load(&spec, &req.spec).map_err(|e| e.to_string())?;
    let joints = controller_joints(names.iter().map(String::as_str));
    if paper_sweep_metric(names.iter().map(String::as_str)).is_none()
        || joints == 0
        || gain_parameters(joints)
            .iter()
            .any(|g| !names.iter().any(|n| n == g))
    {
        return Err(format!(
            "{}: tune --optimize needs the closed loop of a plant and a RiseController of n \
             joints (instances `plant` and `controller`: its gains alpha, K1[i] .. K_rho[i], its \
             e[i] and u[i]), as target/fmu/ClosedLoop.ssp, ArmLoop.ssp or Chain6Loop.ssp",
            spec.system.display()
        ));
    }
    let cert = CertLoop::of(names.iter().map(String::as_str)).and_then(|c| {
        if c.joints() == joints {
            Ok(c)
        } else {
            Err(format!(
                "the plant has {} joints but the controller {joints}",
                c.joints()
            ))
        }
    });

    // The settings: flags over the spec's [tune] over the defaults.
    let seed = req.seed.unwrap_or(spec.seed);
    spec.seed = seed;
    let budget = req.budget.or(opts.budget).unwrap_or(DEFAULT_BUDGET);
    let margin = req.margin.or(opts.margin).unwrap_or(DEFAULT_MARGIN);
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(format!("the margin {margin} must be a non-negative number"));
    }
    let q_box = req.q_box.or(opts.q_box);
    if let Some(r) = q_box
        && !(r.is_finite() && r > 0.0)
    {
        return Err(format!("--q-box {r}: must be a positive number of radians"));
    }
    if let (Some(r), Err(why)) = (q_box, &cert) {
        return Err(format!(
            "--q-box {r} (or the spec's q_box): the certificate constraint cannot be evaluated \
             for {}: {why}. Tune without it (the TV(u) budget and the error metric only)",
            spec.system.display()
        ));
    }
    let max_tv_ratio = req.max_tv_ratio.or(opts.max_tv_ratio).unwrap_or(1.0);
    if !(max_tv_ratio.is_finite() && max_tv_ratio > 0.0) {
        return Err(format!(
            "--max-tv-ratio {max_tv_ratio}: must be a positive number"
        ));
    }
    let per_joint = req.per_joint.or(opts.per_joint).unwrap_or(false);
    let mut bounds = DEFAULT_BOUNDS;
    for b in opts.bounds.iter().chain(&req.bounds) {
        let k = GAIN_NAMES
            .iter()
            .position(|g| *g == b.name)
            .expect("checked when parsed");
        bounds[k] = (b.lo, b.hi);
    }
    let mut validation = spec.clone();
    validation.seed = seed.wrapping_add(VALIDATION_SEED_OFFSET);
    if let Some(n) = req.validation_samples.or(opts.validation_samples) {
        validation.samples = n;
    }

    let mut tuner = Tuner {
        system: &system,
        baseline,
        tuning: spec,
        validation,
        names,
        jobs: req.jobs.max(1),
        dims: Vec::new(),
        start: GainsN::defaults(joints),
        base: GainsN::defaults(joints),
        q_box,
        margin,
        cert,
    };
    let plan = tuner.plan(tuner.tuning.clone(), vec![tuner.paper_metric()])?;
    if plan.experiment().stop_time() <= 10.0 + 1e-9 {
        return Err(format!(
            "{file}: the runs stop at t = {} s, but the TV(u) constraint ({TV}) is taken over \
             [10, 20] s: the runs must go past 10 s",
            plan.experiment().stop_time()
        ));
    }
    // The starting gains: what the spec's runs use.
    let items = settings_of(&system, &plan.bindings(0), &gain_parameters(joints))
        .ok_or("the closed loop lacks one of the controller's gains")?;
    tuner.start = start_gains(joints, &items)?;
    let initial = req.initial.as_ref().map(|f| f.gains(joints)).transpose()?;
    tuner.base = initial.clone().unwrap_or_else(|| tuner.start.clone());
    drop(plan);

    let mut notes = Vec::new();
    if let Err(why) = &tuner.cert {
        notes.push(format!(
            "the certificate is not evaluated for this loop: {why}; the gains are tuned with the \
             TV(u) budget and the error metric only (no stability guarantee)"
        ));
    }
    let mut dims = Vec::new();
    let mut x0 = Vec::new();
    for (k, name) in GAIN_NAMES.iter().enumerate() {
        let (lo, hi) = bounds[k];
        let start = gain_values(initial.as_ref().unwrap_or(&tuner.start), k);
        if lo == hi {
            // Fixed: every candidate has it at that value (the start keeps its own).
            set_gain(&mut tuner.base, k, None, lo);
            if start.iter().any(|&v| v != lo) {
                notes.push(format!("{name} is fixed at {lo} (bounds lo = hi)"));
            }
            continue;
        }
        let coordinates: Vec<Option<usize>> = if per_joint && k > 0 {
            (0..joints).map(Some).collect()
        } else {
            vec![None]
        };
        for joint in coordinates {
            let d = Dimension {
                name: match joint {
                    Some(i) => format!("{name}[{}]", i + 1),
                    None => (*name).to_owned(),
                },
                gain: k,
                joint,
                lo,
                hi,
                log: lo > 0.0,
            };
            let v = match joint {
                Some(i) => start[i],
                None if d.log => {
                    (start.iter().map(|v| v.max(lo).ln()).sum::<f64>() / joints as f64).exp()
                }
                None => start.iter().sum::<f64>() / joints as f64,
            };
            if start.iter().any(|&s| s < lo || s > hi) {
                notes.push(format!(
                    "the starting {} = {v} lies outside its bounds [{lo}, {hi}]; the search \
                     starts from the nearest bound",
                    d.name
                ));
            }
            x0.push(d.coordinate(v));
            dims.push(d);
        }
    }
    if dims.is_empty() {
        return Err("nothing to tune: every gain is fixed by its bounds (lo = hi)".to_owned());
    }
    tuner.dims = dims;
    let n = tuner.dims.len();
    let lambda = 4 + (3.0 * (n as f64).ln()).floor() as usize;
    let fixed = 1 + usize::from(req.initial.is_some());
    if budget < fixed + lambda {
        return Err(format!(
            "--budget {budget}: the optimiser needs at least one generation of {lambda} \
             candidates besides the start{} ({} in all) for {n} tuned values",
            if fixed > 1 {
                " and the initial point"
            } else {
                ""
            },
            fixed + lambda
        ));
    }
    let generations = (budget - fixed) / lambda;

    // The certificate's data of each run (the plant bounds do not depend on the gains).
    let tuning_certs = tuner.certificates(&tuner.tuning)?;
    let validation_certs = tuner.certificates(&tuner.validation)?;

    // The start: evaluation 0, which sets the TV(u) limit.
    let search_started = Instant::now();
    let evaluate_gains = |gains: &GainsN| -> Result<Candidate, String> {
        let runs = tuner.run(&tuner.tuning, gains, vec![tuner.paper_metric()])?;
        let (err, tv) = (runs.column(OBJECTIVE), runs.column(TV));
        let failed = err
            .iter()
            .zip(&tv)
            .filter(|(e, t)| !(e.is_finite() && t.is_finite()))
            .count();
        let (certified, cert_violation) = match q_box {
            Some(_) => {
                let (c, v) = Tuner::box_verdict(gains, &tuning_certs, margin);
                (Some(c), v)
            }
            None => (None, 0.0),
        };
        Ok(Candidate {
            index: 0,
            gains: GainValues::from(gains),
            p95_error: p95(&err),
            p95_tv: p95(&tv),
            failed_runs: failed,
            failed_fraction: failed as f64 / err.len().max(1) as f64,
            certified_runs: certified,
            cert_violation,
            feasible: false,
            violation: f64::INFINITY,
            fitness: f64::INFINITY,
        })
    };
    let mut first = evaluate_gains(&tuner.start)?;
    if first.failed_runs > 0 || !first.p95_tv.is_finite() {
        return Err(format!(
            "{file}: {} of the starting gains' {} runs fail or give no {OBJECTIVE}/{TV}, so \
             there is no TV(u) limit to keep (look at them with rise-cosim sweep)",
            first.failed_runs,
            tuner.tuning.runs()
        ));
    }
    let tv_limit = first.p95_tv * max_tv_ratio;
    first.rank(tv_limit);
    let total = fixed + generations * lambda;
    progress(&first, total);
    let mut history = vec![first];
    if req.initial.is_some() {
        let mut c = evaluate_gains(&tuner.gains_of(&x0))?;
        c.index = 1;
        c.rank(tv_limit);
        progress(&c, total);
        history.push(c);
    }

    let mut error: Option<String> = None;
    let termination = {
        let mut objective = |x: &cmaes::DVector<f64>| -> f64 {
            if error.is_some() {
                return f64::NAN;
            }
            let xs: Vec<f64> = x.iter().copied().collect();
            let distance: f64 = xs.iter().map(|v| (v - v.clamp(0.0, 1.0)).powi(2)).sum();
            let gains = tuner.gains_of(&xs);
            match evaluate_gains(&gains) {
                Ok(mut c) => {
                    c.index = history.len();
                    c.rank(tv_limit);
                    let fitness = c.fitness + 100.0 * distance;
                    progress(&c, total);
                    history.push(c);
                    fitness
                }
                Err(e) => {
                    error = Some(e);
                    f64::NAN
                }
            }
        };
        let mut state = cmaes::CMAESOptions::new(x0.clone(), INITIAL_STEP)
            .mode(cmaes::Mode::Minimize)
            .seed(seed)
            .population_size(lambda)
            .max_generations(generations)
            .max_function_evals(generations * lambda)
            .build(&mut objective)
            .map_err(|e| format!("the optimiser refused its options: {e:?}"))?;
        loop {
            if let Some(data) = state.next() {
                break data
                    .reasons
                    .iter()
                    .map(|r| format!("{r:?}"))
                    .collect::<Vec<_>>();
            }
        }
    };
    if let Some(e) = error {
        return Err(e);
    }
    let search_seconds = search_started.elapsed().as_secs_f64();

    // The result: the best feasible candidate, else the least violating.
    let best = history
        .iter()
        .filter(|c| c.feasible)
        .min_by(|a, b| a.p95_error.total_cmp(&b.p95_error))
        .or_else(|| {
            history
                .iter()
                .min_by(|a, b| a.violation.total_cmp(&b.violation))
        })
        .map(|c| c.index)
        .unwrap_or(0);
    let feasible = history[best].feasible;
    if !feasible {
        notes.push(
            "no candidate met every constraint: the result is the least violating one".to_owned(),
        );
    }
    let tuned = GainsN::from(&history[best].gains);
    for d in &tuner.dims {
        let v = gain_values(&tuned, d.gain)[d.joint.unwrap_or(0)];
        for (edge, b) in [("lower", d.lo), ("upper", d.hi)] {
            if (v - b).abs() <= 1e-9 * b.abs().max(1.0) {
                notes.push(format!(
                    "the tuned {} = {v} is at its {edge} bound: wider bounds may do better",
                    d.name
                ));
            }
        }
    }

    let certs = [&tuning_certs[..], &validation_certs[..]];
    let mut sets = vec![
        tuner.report("start", &tuner.start, certs)?,
        tuner.report("tuned", &tuned, certs)?,
    ];
    for (name, gains) in &req.compare {
        sets.push(tuner.report(name, &gains.gains(joints)?, certs)?);
    }
    Ok(Outcome {
        spec: req.spec.clone(),
        seed,
        validation_seed: tuner.validation.seed,
        tuning_runs: tuner.tuning.runs(),
        validation_runs: tuner.validation.runs(),
        per_joint,
        q_box,
        margin,
        joints,
        certificate_not_evaluated: tuner.cert.as_ref().err().cloned(),
        tv_limit,
        max_tv_ratio,
        budget,
        dimensions: tuner.dims.clone(),
        history,
        best,
        feasible,
        termination,
        notes,
        sets,
        search_seconds,
        total_seconds: started.elapsed().as_secs_f64(),
    })
}

/// The starting gains from `controller.NAME=value` settings (every one of [`gain_settings`]'
/// names for `n` joints).
fn start_gains(n: usize, items: &[String]) -> Result<GainsN, String> {
    let mut g = GainsN::defaults(n);
    for item in items {
        let (name, value) = item.split_once('=').unwrap_or((item, ""));
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("`{item}`: `{value}` is not a number"))?;
        let var = name.trim_start_matches("controller.");
        match var.split_once('[') {
            None => g.alpha = v,
            Some((base, i)) => {
                let i: usize = i
                    .trim_end_matches(']')
                    .parse()
                    .map_err(|_| format!("`{item}`: bad index"))?;
                let k = GAIN_NAMES
                    .iter()
                    .position(|n| *n == base)
                    .ok_or_else(|| format!("`{item}`: not a gain"))?;
                set_gain(&mut g, k, Some(i - 1), v);
            }
        }
    }
    Ok(g)
}

/// The gains as `--set controller.NAME=value` arguments, one a line.
pub fn set_lines(g: &GainsN) -> Vec<String> {
    gain_settings(g)
        .into_iter()
        .map(|(n, v)| format!("--set {n}={v}"))
        .collect()
}

/// The gains as a sweep spec's `[set]` table.
pub fn spec_set_table(g: &GainsN) -> String {
    let mut out = String::from("[set]\n");
    for (n, v) in gain_settings(g) {
        out.push_str(&format!("\"{n}\" = {v:?}\n"));
    }
    out
}

fn sci(v: f64) -> String {
    if v.is_finite() {
        crate::report::scientific(v)
    } else {
        "-".to_owned()
    }
}

fn box_text(b: Option<f64>) -> String {
    match b {
        Some(r) if r >= PI => "global".to_owned(),
        Some(r) => format!("{r:.3} rad"),
        None => "none".to_owned(),
    }
}

fn gains_text(g: &GainValues) -> String {
    let a = |v: &[f64]| {
        if v.iter().all(|x| *x == v[0]) {
            format!("{:.4}", v[0])
        } else {
            let each: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
            format!("({})", each.join(", "))
        }
    };
    format!(
        "alpha = {:.4}, K1 = {}, K2 = {}, K3 = {}, K_I = {}, K_rho = {}",
        g.alpha,
        a(&g.K1),
        a(&g.K2),
        a(&g.K3),
        a(&g.K_I),
        a(&g.K_rho)
    )
}

/// The human-readable report.
pub fn format_text(o: &Outcome) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "tune --optimize {}: CMA-ES over {} values ({}), {} candidates of {} runs each \
         (budget {}), seed {}; validation: {} runs, seed {}",
        o.spec.display(),
        o.dimensions.len(),
        if o.per_joint {
            "per joint"
        } else {
            "shared by the joints"
        },
        o.history.len(),
        o.tuning_runs,
        o.budget,
        o.seed,
        o.validation_runs,
        o.validation_seed
    );
    let _ = writeln!(
        s,
        "objective: p95 of {OBJECTIVE}; constraints: p95 of {TV} <= {} ({} x the start's){}; \
         feasibility ranking",
        sci(o.tv_limit),
        o.max_tv_ratio,
        match o.q_box {
            Some(r) => format!(
                ", Proposition 1 over |q_i| <= {r} rad for every run's plant with margin {}",
                o.margin
            ),
            None => String::new(),
        }
    );
    for d in &o.dimensions {
        let _ = writeln!(
            s,
            "  {:<9} in [{}, {}] ({})",
            d.name,
            d.lo,
            d.hi,
            if d.log { "log" } else { "linear" }
        );
    }
    let _ = writeln!(
        s,
        "stopped: {} after {:.1} s; the result is candidate {} ({})",
        o.termination.join(", "),
        o.search_seconds,
        o.best,
        if o.feasible {
            "feasible"
        } else {
            "NOT feasible"
        }
    );
    for n in &o.notes {
        let _ = writeln!(s, "note: {n}");
    }
    let _ = writeln!(s);
    for set in &o.sets {
        let _ = writeln!(s, "{:<8} {}", set.name, gains_text(&set.gains));
    }
    for (title, draw) in [("tuning draw", 0), ("validation draw", 1)] {
        let _ = writeln!(s);
        let first = if draw == 0 {
            &o.sets[0].tuning
        } else {
            &o.sets[0].validation
        };
        let _ = writeln!(
            s,
            "{title} (seed {}, {} runs): p95 / max over the runs",
            first.seed, first.runs
        );
        let _ = write!(s, "{:<10}{:>4}", "gains", "ok");
        for m in PAPER_METRICS {
            let _ = write!(s, " {:>23}", m);
        }
        let _ = writeln!(s);
        for set in &o.sets {
            let d = if draw == 0 {
                &set.tuning
            } else {
                &set.validation
            };
            let _ = write!(s, "{:<10}{:>4}", set.name, d.ok);
            for m in &d.metrics {
                let _ = write!(s, " {:>11} {:>11}", sci(m.p95), sci(m.max));
            }
            let _ = writeln!(s);
        }
        if o.certificate_not_evaluated.is_some() {
            let _ = writeln!(
                s,
                "certificate: not evaluated (Proposition 1 does not cover this loop: see the note)"
            );
            continue;
        }
        let _ = writeln!(
            s,
            "certificate (runs of {}): global / own box{} / some box; smallest certified box",
            first.runs,
            match o.q_box {
                Some(r) => format!(" / |q_i| <= {r} with margin {}", o.margin),
                None => String::new(),
            }
        );
        for set in &o.sets {
            let d = if draw == 0 {
                &set.tuning
            } else {
                &set.validation
            };
            let count = |c: Option<usize>| c.unwrap_or_default();
            let _ = writeln!(
                s,
                "  {:<8} {:>3} / {:>3}{} / {:>3}; {}",
                set.name,
                count(d.cert_global),
                count(d.cert_own_box),
                d.cert_q_box
                    .map(|c| format!(" / {c:>3}"))
                    .unwrap_or_default(),
                count(d.with_certified_box),
                box_text(d.min_certified_box)
            );
        }
    }
    let _ = writeln!(s);
    if o.certificate_not_evaluated.is_some() {
        let _ = writeln!(
            s,
            "certified box of the nominal plant: not evaluated (see the note)"
        );
    } else {
        let _ = writeln!(s, "certified box of the nominal plant (rise-cosim gains):");
        for set in &o.sets {
            let _ = writeln!(
                s,
                "  {:<8} {}",
                set.name,
                box_text(set.nominal_certified_box)
            );
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "the tuned gains, for simulate:");
    let _ = writeln!(s, "  {}", set_lines(&o.tuned()).join(" "));
    let _ = writeln!(s, "and for a sweep spec:");
    for line in spec_set_table(&o.tuned()).lines() {
        let _ = writeln!(s, "  {line}");
    }
    s
}

/// The outcome as one JSON object (the [`Outcome`]'s fields; NaN and infinities as null).
pub fn to_json(o: &Outcome) -> String {
    let mut v = serde_json::to_value(o).unwrap_or(serde_json::Value::Null);
    if let serde_json::Value::Object(map) = &mut v {
        map.insert(
            "tuned".to_owned(),
            serde_json::to_value(GainValues::from(&o.tuned())).unwrap_or_default(),
        );
        map.insert(
            "set".to_owned(),
            serde_json::Value::Array(
                gain_settings(&o.tuned())
                    .into_iter()
                    .map(|(n, x)| serde_json::Value::String(format!("{n}={x}")))
                    .collect(),
            ),
        );
    }
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dimensions_map_both_ways() {
        for (lo, hi) in [(1.0, 1000.0), (0.0, 50.0)] {
            let d = Dimension {
                name: "K1".into(),
                gain: 1,
                joint: None,
                lo,
                hi,
                log: lo > 0.0,
            };
            assert_eq!(d.value(0.0), lo);
            assert!((d.value(1.0) - hi).abs() < 1e-9 * hi);
            assert_eq!(d.value(-3.0), lo, "projected into the bounds");
            for v in [lo, 7.5, 31.0, hi] {
                assert!(
                    (d.value(d.coordinate(v)) - v).abs() < 1e-9 * v.max(1.0),
                    "{v}"
                );
            }
        }
    }

    #[test]
    fn bounds_are_checked() {
        assert!(BoundSetting::parse("K1=1:500").is_ok());
        assert!(
            BoundSetting::parse("K1=5:5").is_ok(),
            "lo = hi fixes a gain"
        );
        for (text, words) in [
            ("K1=500:1", "above the upper bound"),
            ("K1=-1:5", "negative"),
            ("alpha=0:5", "alpha must stay positive"),
            ("Kx=1:5", "not a tuned gain"),
            ("K1=1..5", "expected NAME=LO:HI"),
            ("K1=nan:5", "finite"),
        ] {
            let e = BoundSetting::parse(text).expect_err(text);
            assert!(e.contains(words), "{text}: {e}");
        }
    }

    #[test]
    fn spec_section_is_read_and_checked() {
        let f = Path::new("x.toml");
        let o = spec_options(
            "system = \"a.ssp\"\n[tune]\nper_joint = true\nbudget = 40\n[tune.bounds]\nK_rho = [10, 500]\n",
            f,
        )
        .unwrap();
        assert_eq!(o.per_joint, Some(true));
        assert_eq!(o.budget, Some(40));
        assert_eq!(o.bounds[0].name, "K_rho");
        assert_eq!((o.bounds[0].lo, o.bounds[0].hi), (10.0, 500.0));
        let e = spec_options("[tune]\nbudjet = 3\n", f).unwrap_err();
        assert!(e.contains("x.toml:1 [tune]") && e.contains("budget"), "{e}");
        let e = spec_options("[tune.bounds]\nK1 = [9, 2]\n", f).unwrap_err();
        assert!(e.contains("above the upper bound"), "{e}");
    }

    #[test]
    fn gains_become_settings() {
        let g = GainsN::defaults(3);
        let s = gain_settings(&g);
        assert_eq!(s.len(), 16);
        assert_eq!(s[0], ("controller.alpha".to_owned(), g.alpha));
        assert_eq!(s[15], ("controller.K_rho[3]".to_owned(), g.k_rho[2]));
        let mut h = g.clone();
        set_gain(&mut h, 5, Some(1), 7.0);
        assert_eq!(h.k_rho, [g.k_rho[0], 7.0, g.k_rho[2]]);
        // Two joints: 1 + 5 x 2 settings; a shared value sets both.
        let mut two = GainsN::defaults(2);
        assert_eq!(gain_settings(&two).len(), 11);
        set_gain(&mut two, 1, None, 4.0);
        assert_eq!(two.k1, [4.0, 4.0]);
        assert_eq!(gain_parameters(2)[10], "controller.K_rho[2]");
        assert_eq!(
            start_gains(2, &["controller.K3[2]=7".to_owned()])
                .unwrap()
                .k3,
            [25.0, 7.0]
        );
    }
}
