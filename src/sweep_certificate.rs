//! Proposition 1's certificate as a sweep metric group (`rise-cosim sweep --certificate`):
//! for each run, with that run's own plant, disturbance, reference and gains (read from the
//! FMUs at t = 0), whether every condition of Proposition 1 holds with k_g1, k_g2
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
    certificate_parameters()
        .into_iter()
        .map(|name| {
            let v = system.resolve(&name).ok()?;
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

/// The certificate group for a system whose variables are `names` (`instance.variable`), or
/// `None` if the system lacks one of the variables the certificate reads (it is the
/// closed loop's `plant` and `controller` only).
pub fn certificate_metric<'a>(names: impl IntoIterator<Item = &'a str>) -> Option<Metric> {
    let names: Vec<&str> = names.into_iter().collect();
    let params = certificate_parameters();
    let q: Vec<String> = (1..=3).map(|i| format!("plant.q[{i}]")).collect();
    if !params.iter().chain(&q).all(|p| names.contains(&p.as_str())) {
        return None;
    }
    let columns: Vec<String> = params.iter().chain(&q).cloned().collect();
    Some(Metric::group(
        CERTIFICATE_METRICS.iter().map(|s| s.to_string()).collect(),
        columns,
        move |results, out| certify(results, &params, &q, out),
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

fn certify(results: &Results, params: &[String], q: &[String], out: &mut [f64]) {
    let mut extent = 0.0f64;
    for name in q {
        for v in results.column(name).unwrap_or_default() {
            extent = if v.is_nan() {
                f64::NAN
            } else {
                extent.max(v.abs())
            };
        }
    }
    out[2] = extent;
    let Some(items) = params
        .iter()
        .map(|p| first_value(results, p).map(|v| format!("{p}={v}")))
        .collect::<Option<Vec<String>>>()
    else {
        return;
    };
    let items: Vec<&str> = items.iter().map(String::as_str).collect();
    let Ok(s) = settings(&items) else {
        return;
    };
    if s.law == LawSetting::SlidingMode || s.external_reference {
        return;
    }
    let p = &s.problem;
    let norms = signal_norms(&p.reference, &p.disturbance);
    let holds = |r: f64| {
        let bounds = PlantBounds::new(&p.plant, r, GridOptions::coarse());
        evaluate(&p.gains, &Scalars::new(&bounds.constants(), norms.clone())).holds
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
