//! Proposition 1's certificate as a sweep metric group (`rise-cosim sweep --certificate`):
//! for each run, with that run's own plant, disturbance, reference and gains (read from the
//! FMUs at t = 0), whether every condition of Proposition 1 holds with k_g1, k_g2. The plant
//! is the paper's (PendulumPlant, three joints) or a PendulumChain of n pendulums with a
//! RiseController of n joints ([`CertLoop`]; n in `certificate::joints::JOINTS`); a loop
//! with another plant (the TwoLinkArm: its M depends on q) has no certificate, and
//! [`CertLoop::of`] says why.
//!
//! - `cert_global`: over the whole torus (|q_i| ≤ π);
//! - `cert_box`: over the run's own box |q_i| ≤ `q_extent`, the largest |q_i(t)| the run
//!   reached (a box certificate speaks only of trajectories that stay in it, and this one
//!   did);
//! - `q_extent`: that largest |q_i(t)| \[rad\].
//!
//! 1 for certified, 0 for not, NaN where Proposition 1 says nothing: the sliding-mode law
//! (a RISE result) or an external reference. The bounds k_g1, k_g2 come from
//! [`PlantBounds::new`] on the coarse grid ([`GridOptions::coarse`], what the controller FMU
//! uses at initialisation), about 15 ms each: the certificate roughly doubles the cost of a
//! 20 s run.

use std::f64::consts::PI;

use certificate::cli::{LawSetting, settings};
use certificate::joints::{ChainProblem, chain_settings};
use certificate::signals::signal_norms;
use certificate::{GridOptions, PlantBounds, Scalars, evaluate};
use cosim::results::Results;
use cosim::sweep::Metric;
use cosim::system::{Binding, System, Value};

/// The names of the group's figures.
pub const CERTIFICATE_METRICS: [&str; 3] = ["cert_global", "cert_box", "q_extent"];

/// The variables the certificate reads, by their base names (indices 1..3 where arrays).
const PLANT_ARRAYS: [&str; 8] = [
    "m",
    "m0",
    "l",
    "l0",
    "D",
    "dist_amp",
    "dist_omega",
    "dist_phase",
];
const PLANT_SCALARS: [&str; 11] = [
    "k_L", "k_R", "l_L0", "l_R0", "l_L1", "l_L2", "l_R2", "l_R3", "x_L", "x_R", "g",
];
const CONTROLLER_ARRAYS: [&str; 8] = [
    "K1",
    "K2",
    "K3",
    "K_I",
    "K_rho",
    "ref_amp",
    "ref_omega",
    "ref_phase",
];
const CONTROLLER_SCALARS: [&str; 3] = ["alpha", "law", "reference"];

/// The parameters the certificate reads (`instance.variable`): the plant's, the
/// disturbance's, the gains, the reference and the law.
pub fn certificate_parameters() -> Vec<String> {
    let mut params: Vec<String> = Vec::new();
    for (instance, arrays, scalars) in [
        ("plant", &PLANT_ARRAYS[..], &PLANT_SCALARS[..]),
        (
            "controller",
            &CONTROLLER_ARRAYS[..],
            &CONTROLLER_SCALARS[..],
        ),
    ] {
        for a in arrays {
            params.extend((1..=3).map(|i| format!("{instance}.{a}[{i}]")));
        }
        params.extend(scalars.iter().map(|s| format!("{instance}.{s}")));
    }
    params
}

/// The certificate's settings (`instance.variable=value`, as [`settings`] reads them) of a
/// run that applies `bindings` (in order, later ones winning) over the FMUs' start values,
/// without running it; `None` if the system lacks one of [`certificate_parameters`].
pub fn run_settings(system: &System, bindings: &[Binding]) -> Option<Vec<String>> {
    settings_of(system, bindings, &certificate_parameters())
}

/// The values of `params` (`instance.variable`) in a run that applies `bindings` over the
/// FMUs' start values, as `name=value` settings; `None` if the system lacks one.
pub fn settings_of(
    system: &System,
    bindings: &[Binding],
    params: &[String],
) -> Option<Vec<String>> {
    params
        .iter()
        .map(|name| {
            let v = system.resolve(name).ok()?;
            let text = match bindings.iter().rev().find(|b| b.target == v) {
                Some(b) => match &b.value {
                    Value::Real(x) => format!("{x}"),
                    Value::Integer(i) => i.to_string(),
                    Value::Boolean(b) => b.to_string(),
                    Value::String(s) => s.clone(),
                },
                None => system.variable(v).kind.start_text()?,
            };
            Some(format!("{name}={text}"))
        })
        .collect()
}

/// The plant of a loop Proposition 1 covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CertPlant {
    /// PendulumPlant (three joints): `certificate::Certificate`.
    Pendulum,
    /// A PendulumChain of n pendulums: `certificate::joints`.
    Chain(usize),
}

/// What the certificate reads from a closed loop (`plant` and `controller`).
#[derive(Debug, Clone, PartialEq)]
pub struct CertLoop {
    /// The plant.
    pub plant: CertPlant,
    /// The parameters it reads (`instance.variable`).
    pub params: Vec<String>,
    /// The plant's angles `plant.q[1]` .. `plant.q[n]`.
    pub q: Vec<String>,
}

/// The number of joints of a loop's controller: how many `controller.K1[i]` it has.
pub fn controller_joints<'a>(names: impl IntoIterator<Item = &'a str>) -> usize {
    names
        .into_iter()
        .filter(|n| {
            n.strip_prefix("controller.K1[")
                .and_then(|r| r.strip_suffix(']'))
                .is_some_and(|i| i.parse::<usize>().is_ok())
        })
        .count()
}

/// Why Proposition 1 does not cover the TwoLinkArm.
pub const ARM_REASON: &str = "Proposition 1 does not cover the TwoLinkArm: it is proved for a \
constant inertia matrix M and g(q) = dU/dq, and the arm's M(q) depends on q (M11, M12 contain \
cos q2) and its dynamics add the Coriolis forces C(q, qdot) qdot";

impl CertLoop {
    /// The certificate's view of a loop whose variables are `names`, or why there is none.
    pub fn of<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<CertLoop, String> {
        let names: Vec<&str> = names.into_iter().collect();
        let has = |n: &str| names.contains(&n);
        let q = |n: usize| (1..=n).map(|i| format!("plant.q[{i}]")).collect::<Vec<_>>();
        let params = certificate_parameters();
        let n = controller_joints(names.iter().copied());
        if params.iter().chain(&q(3)).all(|p| has(p)) {
            if n != 3 {
                return Err(format!(
                    "the plant (PendulumPlant) has 3 joints but the controller {n}"
                ));
            }
            return Ok(CertLoop {
                plant: CertPlant::Pendulum,
                params,
                q: q(3),
            });
        }
        if has("plant.lc[1]") && has("plant.I[1]") {
            return Err(ARM_REASON.to_owned());
        }
        if has("plant.k_s[1]") {
            let params = chain_parameters(n);
            let pendulums = (1..).take_while(|i| has(&format!("plant.m[{i}]"))).count();
            if pendulums != n {
                return Err(format!(
                    "the chain has {pendulums} pendulums but the controller {n} joints"
                ));
            }
            if !certificate::joints::JOINTS.contains(&n) {
                return Err(format!(
                    "Proposition 1's conditions are evaluated for chains of n = {}..={} joints, \
                     not {n}",
                    certificate::joints::JOINTS.start(),
                    certificate::joints::JOINTS.end()
                ));
            }
            if let Some(missing) = params.iter().chain(&q(n)).find(|p| !has(p)) {
                return Err(format!(
                    "the loop lacks `{missing}`, which the certificate reads"
                ));
            }
            return Ok(CertLoop {
                plant: CertPlant::Chain(n),
                params,
                q: q(n),
            });
        }
        Err(
            "it needs the closed loop of a plant Proposition 1 covers (PendulumPlant or a \
             PendulumChain, instance `plant`) and a RiseController (instance `controller`) with \
             their parameters"
                .to_owned(),
        )
    }

    /// The number of joints.
    pub fn joints(&self) -> usize {
        self.q.len()
    }

    /// The run's certificate settings (see [`run_settings`]).
    pub fn run_settings(&self, system: &System, bindings: &[Binding]) -> Option<Vec<String>> {
        settings_of(system, bindings, &self.params)
    }
}

/// The parameters the certificate reads from a chain of `n` with a controller of `n` joints.
pub fn chain_parameters(n: usize) -> Vec<String> {
    let mut params = Vec::new();
    for a in [
        "m",
        "m0",
        "l",
        "l0",
        "D",
        "dist_amp",
        "dist_omega",
        "dist_phase",
    ] {
        params.extend((1..=n).map(|i| format!("plant.{a}[{i}]")));
    }
    for a in ["k_s", "l_s0", "l_s1", "l_s2", "x_s"] {
        params.extend((1..n).map(|i| format!("plant.{a}[{i}]")));
    }
    params.push("plant.g".to_owned());
    for a in CONTROLLER_ARRAYS {
        params.extend((1..=n).map(|i| format!("controller.{a}[{i}]")));
    }
    params.extend(CONTROLLER_SCALARS.iter().map(|s| format!("controller.{s}")));
    params
}

/// The certificate group for a system whose variables are `names` (`instance.variable`), or
/// `None` if Proposition 1 does not cover it ([`CertLoop::of`] says why).
pub fn certificate_metric<'a>(names: impl IntoIterator<Item = &'a str>) -> Option<Metric> {
    certificate_metric_or_reason(names).ok()
}

/// As [`certificate_metric`], with the reason when there is none.
pub fn certificate_metric_or_reason<'a>(
    names: impl IntoIterator<Item = &'a str>,
) -> Result<Metric, String> {
    let cert = CertLoop::of(names)?;
    let columns: Vec<String> = cert.params.iter().chain(&cert.q).cloned().collect();
    Ok(Metric::group(
        CERTIFICATE_METRICS.iter().map(|s| s.to_string()).collect(),
        columns,
        move |results, out| certify(results, &cert, out),
    ))
}

/// The value of a recorded column at the first row, as a setting's text.
fn first_value(results: &Results, name: &str) -> Option<String> {
    let j = results.column_index(name)?;
    let v = *results.row(0)?.get(j)?;
    Some(if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    })
}

fn certify(results: &Results, cert: &CertLoop, out: &mut [f64]) {
    let mut extent = 0.0f64;
    for name in &cert.q {
        for v in results.column(name).unwrap_or_default() {
            extent = if v.is_nan() {
                f64::NAN
            } else {
                extent.max(v.abs())
            };
        }
    }
    out[2] = extent;
    let Some(items) = cert
        .params
        .iter()
        .map(|p| first_value(results, p).map(|v| format!("{p}={v}")))
        .collect::<Option<Vec<String>>>()
    else {
        return;
    };
    let items: Vec<&str> = items.iter().map(String::as_str).collect();
    let holds: Box<dyn Fn(f64) -> bool> = match cert.plant {
        CertPlant::Pendulum => {
            let Ok(s) = settings(&items) else {
                return;
            };
            if s.law == LawSetting::SlidingMode || s.external_reference {
                return;
            }
            let p = s.problem;
            let norms = signal_norms(&p.reference, &p.disturbance);
            Box::new(move |r: f64| {
                let bounds = PlantBounds::new(&p.plant, r, GridOptions::coarse());
                evaluate(&p.gains, &Scalars::new(&bounds.constants(), norms.clone())).holds
            })
        }
        CertPlant::Chain(n) => {
            let Ok(s) = chain_settings(n, &items) else {
                return;
            };
            if s.law == LawSetting::SlidingMode || s.external_reference {
                return;
            }
            let Ok(p) = ChainProblem::new(&s) else {
                return;
            };
            Box::new(move |r: f64| p.holds(&p.settings.gains, r, GridOptions::coarse()))
        }
    };
    let global = holds(PI);
    out[0] = f64::from(u8::from(global));
    out[1] = if global {
        // Bounds over a smaller box are smaller: certified over the torus is certified in it.
        1.0
    } else if extent.is_finite() {
        f64::from(u8::from(holds(extent.min(PI))))
    } else {
        0.0
    };
}
