//! Metrics of a run: functions of the run's recorded columns that give one number each.
//!
//! The library knows no particular model: a front end hands [`Metric`]s to the sweep (the
//! paper's five come from `rise-cosim`'s report code), and the spec's `[metrics]`
//! expressions are made into [`Metric`]s by [`Metric::expression`].
//!
//! # The expressions
//!
//! `function(instance.variable)` over the whole run, or `function(instance.variable, t0,
//! t1)` over the communication points with `t0 ≤ t ≤ t1` (to 1e-9 s, so that a point
//! computed as k·h lands inside). Integrals use the trapezoidal rule on the communication
//! points, so a shorter last step is weighted correctly:
//!
//! - `final`: the last value;
//! - `max_abs`: max |x| (NaN if any value is NaN);
//! - `rms`: sqrt(∫ x² dt / duration);
//! - `mean`: ∫ x dt / duration;
//! - `tv_per_s`: Σ |x_{k+1} − x_k| / duration, the total variation per second.
//!
//! A window with no point gives NaN; a window of one point gives that point's |x| (`rms`),
//! x (`mean`) and NaN (`tv_per_s`).

use std::sync::Arc;

use super::spec::{MetricEntry, MetricFunction};
use crate::results::Results;

/// The function of a metric group: the run's recorded columns (see [`Metric::columns`])
/// to one number per name, written into the slice (which holds NaN on entry). NaN for
/// "undefined".
pub type MetricFn = dyn Fn(&Results, &mut [f64]) + Send + Sync;

/// Named metrics computed together from the columns they read (one function may give
/// several figures, so that work they share is done once per run).
#[derive(Clone)]
pub struct Metric {
    /// Their columns in the sweep table.
    pub names: Vec<String>,
    /// The `instance.variable` columns they need; only these are recorded.
    pub columns: Vec<String>,
    /// The function.
    pub compute: Arc<MetricFn>,
}

impl std::fmt::Debug for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Metric")
            .field("names", &self.names)
            .field("columns", &self.columns)
            .finish_non_exhaustive()
    }
}

impl Metric {
    /// One metric from any function.
    pub fn new(
        name: impl Into<String>,
        columns: Vec<String>,
        compute: impl Fn(&Results) -> f64 + Send + Sync + 'static,
    ) -> Metric {
        Metric {
            names: vec![name.into()],
            columns,
            compute: Arc::new(move |r, out| out[0] = compute(r)),
        }
    }

    /// Several metrics from one function that fills one value per name.
    pub fn group(
        names: Vec<String>,
        columns: Vec<String>,
        compute: impl Fn(&Results, &mut [f64]) + Send + Sync + 'static,
    ) -> Metric {
        Metric {
            names,
            columns,
            compute: Arc::new(compute),
        }
    }

    /// The values for one run's results, one per name.
    pub fn values(&self, results: &Results) -> Vec<f64> {
        let mut out = vec![f64::NAN; self.names.len()];
        (self.compute)(results, &mut out);
        out
    }

    /// The metric of a `[metrics]` expression.
    pub fn expression(entry: &MetricEntry) -> Metric {
        let variable = entry.variable.clone();
        let (function, window) = (entry.function, entry.window);
        Metric::new(entry.name.clone(), vec![variable.clone()], move |r| {
            let (Some(x), time) = (r.column(&variable), r.time()) else {
                return f64::NAN;
            };
            let range = match window {
                Some((t0, t1)) => window_range(time, t0, t1),
                None => 0..time.len(),
            };
            evaluate(function, &time[range.clone()], &x[range])
        })
    }
}

/// Slack on window boundaries.
const TIME_SLACK: f64 = 1e-9;

/// The index range of the points with `t0 − slack ≤ t ≤ t1 + slack` (time sorted).
pub fn window_range(time: &[f64], t0: f64, t1: f64) -> std::ops::Range<usize> {
    let start = time.partition_point(|&t| t < t0 - TIME_SLACK);
    let end = time.partition_point(|&t| t <= t1 + TIME_SLACK);
    start..end.max(start)
}

/// One function over the points of a window.
pub fn evaluate(function: MetricFunction, time: &[f64], x: &[f64]) -> f64 {
    match function {
        MetricFunction::Final => x.last().copied().unwrap_or(f64::NAN),
        MetricFunction::MaxAbs => max_abs(x),
        MetricFunction::Rms => trapezoid_mean(time, x, |v| v * v).sqrt(),
        MetricFunction::Mean => trapezoid_mean(time, x, |v| v),
        MetricFunction::TvPerS => tv_per_s(time, x),
    }
}

/// max |x|, NaN if any value is NaN or there is none.
pub fn max_abs(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.iter().fold(0.0f64, |acc, v| {
        if acc.is_nan() || v.is_nan() {
            f64::NAN
        } else {
            acc.max(v.abs())
        }
    })
}

/// ∫ f(x) dt / duration by the trapezoidal rule; f(x) of a single point; the plain mean
/// of f(x) over points of zero duration.
fn trapezoid_mean(time: &[f64], x: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let n = x.len();
    match n {
        0 => f64::NAN,
        1 => f(x[0]),
        _ => {
            let duration = time[n - 1] - time[0];
            if duration <= 0.0 {
                return x.iter().map(|&v| f(v)).sum::<f64>() / n as f64;
            }
            let integral: f64 = (0..n - 1)
                .map(|k| 0.5 * (f(x[k]) + f(x[k + 1])) * (time[k + 1] - time[k]))
                .sum();
            integral / duration
        }
    }
}

/// Σ |x_{k+1} − x_k| / duration; NaN without two points of positive duration.
pub fn tv_per_s(time: &[f64], x: &[f64]) -> f64 {
    let n = x.len();
    if n < 2 || time[n - 1] <= time[0] {
        return f64::NAN;
    }
    let variation: f64 = x.windows(2).map(|p| (p[1] - p[0]).abs()).sum();
    variation / (time[n - 1] - time[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn functions_on_known_signals() {
        let time: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
        let ramp: Vec<f64> = time.iter().map(|t| 2.0 * t - 1.0).collect();
        assert_eq!(evaluate(MetricFunction::Final, &time, &ramp), 1.0);
        assert_eq!(evaluate(MetricFunction::MaxAbs, &time, &ramp), 1.0);
        assert!(evaluate(MetricFunction::Mean, &time, &ramp).abs() < 1e-12);
        // ∫ (2t − 1)² dt over [0, 1] = 1/3; the trapezoid adds h²/3·… ≈ 1e-6/3·4/4.
        let rms = evaluate(MetricFunction::Rms, &time, &ramp);
        assert!((rms * rms - 1.0 / 3.0).abs() < 1e-6, "{rms}");
        assert!((evaluate(MetricFunction::TvPerS, &time, &ramp) - 2.0).abs() < 1e-12);
        let w = window_range(&time, 0.25, 0.5);
        assert_eq!(w, 250..501);
        assert!(evaluate(MetricFunction::Final, &time[w.clone()], &ramp[w]) == 0.0);
        assert!(window_range(&time, 2.0, 3.0).is_empty());
        assert!(evaluate(MetricFunction::MaxAbs, &[], &[]).is_nan());
        assert!(max_abs(&[1.0, f64::NAN, 3.0]).is_nan());
    }
}
