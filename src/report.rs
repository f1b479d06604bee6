//! Summary metrics of closed-loop results, and the `rise-cosim report` table.
//!
//! A result file is the master's CSV (design contract §5): a header `time,instance.variable,...`
//! and one row per communication point. [`Table::read_csv`] reads it; [`metrics`] computes the
//! figures of one run; [`report`] reads several files, prints one row per file (the scenario
//! name is the file stem) and, on request, draws `<stem>.png` beside each CSV with
//! [`crate::plot::plot_scenario`].
//!
//! # Which columns are used
//!
//! The closed loop's components are named `plant` and `controller` (contract §3). For each joint
//! `i` (every index for which the tracking error can be formed, in increasing order):
//!
//! - the tracking error q̃_i is `controller.e[i]`. If that column is absent it is formed as
//!   `plant.q[i]` − q_d,i, with q_d,i taken from a `controller.q_d[i]` column when there is one
//!   (the external reference input), and otherwise from the reference that the scenario named by
//!   the file stem uses (contract §4: zero for `fig2-*` and `fig3-*`, the default sinusoid
//!   `ref_amp·sin(ref_omega·t)` for `fig4-tracking`). Any other file without `controller.e[i]`
//!   is refused: its reference is unknown;
//! - the torque u_i is `controller.u[i]` (required);
//! - the disturbance d_i is `plant.d[i]` (optional: without it the u + d figure is absent).
//!
//! # The figures
//!
//! Every figure is computed per joint; the table shows the worst joint (the maximum over
//! joints). Integrals over time use the trapezoidal rule on the communication points, so a
//! non-uniform grid is weighted correctly. With T the last time of the run:
//!
//! - **max |q̃|, last 5 s**: max over t ∈ [T − 5, T] of |q̃_i(t)| — the steady-state error;
//! - **RMS q̃**: sqrt(∫ q̃_i² dt / duration), over the whole run and over [T − 5, T];
//! - **max |u + d|, last 5 s**: how well the control cancels the disturbance. In stabilisation
//!   (q → 0, where the gravity and spring torques g(q) vanish for the contract's plant) a
//!   controller that compensates the disturbance exactly has u + d → 0; in tracking u + d also
//!   carries the torque that the motion needs, so it is not expected to vanish there;
//! - **TV(u) per second, [10, 20] s**: Σ |u_{k+1} − u_k| over consecutive points inside the
//!   window, divided by the window's duration. A smooth controller's torque varies at the rate of
//!   the disturbance (a few N.m/s); sliding-mode chattering switches ±K_rho every few steps
//!   and shows as thousands of N.m/s. A run that ends before 20 s uses [10, T]; a run that
//!   ends at or before 10 s has no such figure.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use cosim::results::Results;

/// Length of the final window of the steady-state figures, in seconds.
pub const FINAL_WINDOW: f64 = 5.0;

/// Window of the total-variation figure, in seconds.
pub const TV_WINDOW: (f64, f64) = (10.0, 20.0);

/// Slack on window boundaries, so that a communication point computed as k·h lands inside.
const TIME_SLACK: f64 = 1e-9;

/// A result table: named columns of equal length, the first one `time`.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Table {
    /// Builds a table from column names and column data.
    ///
    /// The first column must be named `time` and be non-decreasing; every column must have the
    /// same length, and there must be at least one row. Names must be unique and not blank.
    pub fn new(names: Vec<String>, columns: Vec<Vec<f64>>) -> Result<Self, String> {
        if names.len() != columns.len() {
            return Err(format!(
                "{} column names for {} columns",
                names.len(),
                columns.len()
            ));
        }
        if names.first().map(String::as_str) != Some("time") {
            return Err(format!(
                "the first column must be `time`, not {:?}",
                names.first().map(String::as_str).unwrap_or("")
            ));
        }
        for (i, name) in names.iter().enumerate() {
            if name.trim().is_empty() {
                return Err(format!("column {} has no name", i + 1));
            }
            if names[..i].contains(name) {
                return Err(format!("column `{name}` appears twice"));
            }
        }
        let rows = columns[0].len();
        if rows == 0 {
            return Err("the table has no rows".to_string());
        }
        for (name, column) in names.iter().zip(&columns) {
            if column.len() != rows {
                return Err(format!(
                    "column `{name}` has {} values, `time` has {rows}",
                    column.len()
                ));
            }
        }
        let time = &columns[0];
        for (k, pair) in time.windows(2).enumerate() {
            if !(pair[0].is_finite() && pair[1] >= pair[0]) {
                return Err(format!(
                    "time is not finite and non-decreasing at data row {}: {} then {}",
                    k + 2,
                    pair[0],
                    pair[1]
                ));
            }
        }
        if !time[rows - 1].is_finite() {
            return Err(format!("time is not finite at data row {rows}"));
        }
        Ok(Table { names, columns })
    }

    /// Reads a CSV result file with [`Results::read_csv`], the reader of the master's own
    /// format; errors name the file, and the line where the text is at fault.
    pub fn read_csv(path: &Path) -> Result<Self, String> {
        let results = Results::read_csv(path).map_err(|e| e.to_string())?;
        Table::from_results(&results).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The numeric columns of results held in memory (the master's [`Results`]), `time`
    /// first, checked as [`Table::new`] checks them. String columns are left out: no
    /// metric reads text.
    pub fn from_results(results: &Results) -> Result<Self, String> {
        let numeric: Vec<usize> = (0..results.names().len())
            .filter(|&j| !results.is_string_column(j))
            .collect();
        let mut names = Vec::with_capacity(numeric.len() + 1);
        names.push("time".to_string());
        names.extend(numeric.iter().map(|&j| results.names()[j].clone()));
        let mut columns = vec![Vec::with_capacity(results.len()); names.len()];
        columns[0] = results.time().to_vec();
        for k in 0..results.len() {
            let row = results.row(k).unwrap_or_default();
            for (column, &j) in columns[1..].iter_mut().zip(&numeric) {
                column.push(row[j]);
            }
        }
        Table::new(names, columns)
    }

    /// The column names, `time` first.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The values of the column `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The communication points.
    pub fn time(&self) -> &[f64] {
        &self.columns[0]
    }

    /// The number of rows (communication points).
    pub fn len(&self) -> usize {
        self.columns[0].len()
    }

    /// Whether the table has no rows (never true for a table built by [`Table::new`]).
    pub fn is_empty(&self) -> bool {
        self.columns[0].is_empty()
    }
}

/// The figures of one closed-loop run; see the [module documentation](self) for definitions.
///
/// Per-joint vectors are indexed like [`ScenarioMetrics::joints`]; the methods without
/// `_per_joint` give the worst joint.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioMetrics {
    /// The scenario's name (the CSV file stem in [`report`]).
    pub name: String,
    /// The joint indices found, as in `controller.e[i]`, increasing.
    pub joints: Vec<u32>,
    /// How q̃ was obtained, e.g. `controller.e` or `plant.q - controller.q_d`.
    pub error_source: String,
    /// The first time of the run \[s\].
    pub start_time: f64,
    /// The last time of the run, T \[s\].
    pub stop_time: f64,
    /// max |q̃_i| over [T − 5, T] \[rad\].
    pub max_abs_error_final: Vec<f64>,
    /// RMS of q̃_i over the whole run \[rad\].
    pub rms_error: Vec<f64>,
    /// RMS of q̃_i over [T − 5, T] \[rad\].
    pub rms_error_final: Vec<f64>,
    /// max |u_i + d_i| over [T − 5, T] \[N.m\]; `None` without `plant.d` columns.
    pub max_abs_u_plus_d_final: Option<Vec<f64>>,
    /// Σ |u_{k+1} − u_k| / duration over [10, 20] s \[N.m/s\]; `None` if the run ends by 10 s.
    pub u_variation_per_second: Option<Vec<f64>>,
}

/// The worst joint: the largest value, NaN if any value is NaN.
fn worst(values: &[f64]) -> f64 {
    values
        .iter()
        .fold(f64::NEG_INFINITY, |acc, &v| worse(acc, v))
}

/// The keys of the five figures of a run (design contract §7), in the order of
/// [`ScenarioMetrics::paper_values`]: the columns of a sweep table and the keys of
/// `rise-cosim report --json`.
pub const PAPER_METRICS: [&str; 5] = [
    "max_abs_e_last5s",
    "rms_e",
    "rms_e_last5s",
    "max_abs_u_plus_d_last5s",
    "tv_u_per_s",
];

impl ScenarioMetrics {
    /// The five figures, worst joint, in the order of [`PAPER_METRICS`]: what the
    /// report's table, `report --json` and a sweep's default metrics all print. `None` where
    /// a figure is absent (no `plant.d` columns; a run that ends by 10 s).
    pub fn paper_values(&self) -> [Option<f64>; 5] {
        [
            Some(self.max_abs_error_final()),
            Some(self.rms_error()),
            Some(self.rms_error_final()),
            self.max_abs_u_plus_d_final(),
            self.u_variation_per_second(),
        ]
    }

    /// max |q̃| over the last 5 s, worst joint \[rad\].
    pub fn max_abs_error_final(&self) -> f64 {
        worst(&self.max_abs_error_final)
    }

    /// RMS q̃ over the whole run, worst joint \[rad\].
    pub fn rms_error(&self) -> f64 {
        worst(&self.rms_error)
    }

    /// RMS q̃ over the last 5 s, worst joint \[rad\].
    pub fn rms_error_final(&self) -> f64 {
        worst(&self.rms_error_final)
    }

    /// max |u + d| over the last 5 s, worst joint \[N.m\].
    pub fn max_abs_u_plus_d_final(&self) -> Option<f64> {
        self.max_abs_u_plus_d_final.as_deref().map(worst)
    }

    /// Total variation of u per second over [10, 20] s, worst joint \[N.m/s\].
    pub fn u_variation_per_second(&self) -> Option<f64> {
        self.u_variation_per_second.as_deref().map(worst)
    }
}

/// The signals of one run that the metrics and plots use, per joint.
#[derive(Debug, Clone)]
pub struct Signals {
    /// Joint indices, increasing.
    pub joints: Vec<u32>,
    /// How q̃ was obtained.
    pub error_source: String,
    /// q̃ per joint \[rad\].
    pub error: Vec<Vec<f64>>,
    /// u per joint \[N.m\].
    pub torque: Vec<Vec<f64>>,
    /// u + d per joint \[N.m\], if the table has `plant.d` columns for every joint.
    pub torque_plus_disturbance: Option<Vec<Vec<f64>>>,
}

/// The joint index of a column `prefix[i]`.
fn joint_index(name: &str, prefix: &str) -> Option<u32> {
    let inner = name
        .strip_prefix(prefix)?
        .strip_prefix('[')?
        .strip_suffix(']')?;
    if inner.starts_with('+') {
        return None;
    }
    inner.parse().ok()
}

/// The joints that have a column `prefix[i]`, increasing.
fn joints_of(table: &Table, prefix: &str) -> Vec<u32> {
    let mut joints: Vec<u32> = table
        .names()
        .iter()
        .filter_map(|n| joint_index(n, prefix))
        .collect();
    joints.sort_unstable();
    joints
}

/// The reference that a contract scenario uses, when a file has no `controller.e` columns.
fn scenario_reference(scenario: &str, joint: u32, t: f64) -> Option<f64> {
    match scenario {
        "fig2-rise" | "fig2-pid" | "fig3-smc" => Some(0.0),
        "fig4-tracking" => {
            // Contract §3 defaults: ref_amp = 1, 0.5, 0.3; ref_omega = 1, 2, 3; ref_phase = 0.
            let (amp, omega) = match joint {
                1 => (1.0, 1.0),
                2 => (0.5, 2.0),
                3 => (0.3, 3.0),
                _ => return None,
            };
            Some(amp * f64::sin(omega * t))
        }
        _ => None,
    }
}

/// Extracts q̃, u and u + d per joint from a result table (see the module documentation).
pub fn signals(table: &Table, scenario: &str) -> Result<Signals, String> {
    let time = table.time();
    let column = |name: &str| {
        table
            .column(name)
            .ok_or_else(|| format!("no column `{name}`"))
    };
    let mut joints = joints_of(table, "controller.e");
    let error_source;
    let error: Vec<Vec<f64>> = if !joints.is_empty() {
        error_source = "controller.e".to_string();
        joints
            .iter()
            .map(|i| column(&format!("controller.e[{i}]")).map(<[f64]>::to_vec))
            .collect::<Result<_, _>>()?
    } else {
        joints = joints_of(table, "plant.q");
        if joints.is_empty() {
            return Err(
                "no tracking error: neither `controller.e[i]` nor `plant.q[i]` columns".to_string(),
            );
        }
        let with_qd = joints
            .iter()
            .all(|i| table.column(&format!("controller.q_d[{i}]")).is_some());
        let mut error = Vec::with_capacity(joints.len());
        for &i in &joints {
            let q = column(&format!("plant.q[{i}]"))?;
            let e: Vec<f64> = if with_qd {
                let qd = column(&format!("controller.q_d[{i}]"))?;
                q.iter().zip(qd).map(|(q, qd)| q - qd).collect()
            } else {
                q.iter()
                    .zip(time)
                    .map(|(&q, &t)| scenario_reference(scenario, i, t).map(|r| q - r))
                    .collect::<Option<_>>()
                    .ok_or_else(|| {
                        format!(
                            "no `controller.e[{i}]` column, and the reference of `{scenario}` \
                             is unknown (not one of the contract's scenarios, and no \
                             `controller.q_d[{i}]` column)"
                        )
                    })?
            };
            error.push(e);
        }
        error_source = if with_qd {
            "plant.q - controller.q_d".to_string()
        } else {
            format!("plant.q - q_d of {scenario}")
        };
        error
    };
    let torque: Vec<Vec<f64>> = joints
        .iter()
        .map(|i| column(&format!("controller.u[{i}]")).map(<[f64]>::to_vec))
        .collect::<Result<_, _>>()?;
    let disturbance: Option<Vec<&[f64]>> = joints
        .iter()
        .map(|i| table.column(&format!("plant.d[{i}]")))
        .collect();
    let torque_plus_disturbance = disturbance.map(|d| {
        torque
            .iter()
            .zip(d)
            .map(|(u, d)| u.iter().zip(d).map(|(u, d)| u + d).collect())
            .collect()
    });
    Ok(Signals {
        joints,
        error_source,
        error,
        torque,
        torque_plus_disturbance,
    })
}

/// The index range of the points with `t0 − slack <= t <= t1 + slack` (time is sorted).
pub(crate) fn window(time: &[f64], t0: f64, t1: f64) -> std::ops::Range<usize> {
    let start = time.partition_point(|&t| t < t0 - TIME_SLACK);
    let end = time.partition_point(|&t| t <= t1 + TIME_SLACK);
    start..end.max(start)
}

/// max |x| over the points of a window (NaN if any is NaN; 0 for an empty window).
fn max_abs(x: &[f64]) -> f64 {
    x.iter()
        .fold(f64::NEG_INFINITY, |acc, v| worse(acc, v.abs()))
        .max(0.0)
}

/// One step of [`worst`]'s fold.
fn worse(acc: f64, v: f64) -> f64 {
    if acc.is_nan() || v.is_nan() {
        f64::NAN
    } else {
        acc.max(v)
    }
}

/// sqrt(∫ x² dt / duration) by the trapezoidal rule; |x| of the only point of a zero-length span.
fn rms(time: &[f64], x: &[f64]) -> f64 {
    match x.len() {
        0 => f64::NAN,
        1 => x[0].abs(),
        n => {
            let duration = time[n - 1] - time[0];
            if duration <= 0.0 {
                return (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            }
            let integral: f64 = (0..n - 1)
                .map(|k| 0.5 * (x[k] * x[k] + x[k + 1] * x[k + 1]) * (time[k + 1] - time[k]))
                .sum();
            (integral / duration).sqrt()
        }
    }
}

/// Σ |x_{k+1} − x_k| / duration; `None` if the span has no duration.
fn variation_per_second(time: &[f64], x: &[f64]) -> Option<f64> {
    let n = x.len();
    if n < 2 || time[n - 1] <= time[0] {
        return None;
    }
    let variation: f64 = x.windows(2).map(|p| (p[1] - p[0]).abs()).sum();
    Some(variation / (time[n - 1] - time[0]))
}

/// Computes the figures of one run from its result table.
///
/// `name` is the scenario's name: it labels the result and, for a table without
/// `controller.e` columns, selects the reference (see the module documentation).
pub fn metrics(table: &Table, name: &str) -> Result<ScenarioMetrics, String> {
    let signals = signals(table, name)?;
    Ok(metrics_of_signals(table.time(), &signals, name))
}

/// The figures from signals already extracted with [`signals`].
fn metrics_of_signals(time: &[f64], signals: &Signals, name: &str) -> ScenarioMetrics {
    let start_time = time[0];
    let stop_time = time[time.len() - 1];
    let last = window(time, stop_time - FINAL_WINDOW, stop_time);
    let tv_window = window(time, TV_WINDOW.0, TV_WINDOW.1.min(stop_time));
    let per_joint = |series: &[Vec<f64>], f: &dyn Fn(&[f64]) -> f64| -> Vec<f64> {
        series.iter().map(|x| f(x)).collect()
    };
    let u_variation_per_second = if stop_time > TV_WINDOW.0 + TIME_SLACK {
        signals
            .torque
            .iter()
            .map(|u| variation_per_second(&time[tv_window.clone()], &u[tv_window.clone()]))
            .collect()
    } else {
        None
    };
    ScenarioMetrics {
        name: name.to_string(),
        joints: signals.joints.clone(),
        error_source: signals.error_source.clone(),
        start_time,
        stop_time,
        max_abs_error_final: per_joint(&signals.error, &|e| max_abs(&e[last.clone()])),
        rms_error: per_joint(&signals.error, &|e| rms(time, e)),
        rms_error_final: per_joint(&signals.error, &|e| {
            rms(&time[last.clone()], &e[last.clone()])
        }),
        max_abs_u_plus_d_final: signals
            .torque_plus_disturbance
            .as_ref()
            .map(|ud| per_joint(ud, &|x| max_abs(&x[last.clone()]))),
        u_variation_per_second,
    }
}

/// `v` with 4 significant digits and a signed two-digit exponent, as in `3.037e-02`.
pub(crate) fn scientific(v: f64) -> String {
    let text = format!("{v:.3e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) => {
            let (sign, digits) = match exponent.strip_prefix('-') {
                Some(digits) => ('-', digits),
                None => ('+', exponent),
            };
            format!("{mantissa}e{sign}{digits:0>2}")
        }
        None => text,
    }
}

/// A figure in the table: 3 significant digits, `-` when absent.
fn cell(value: Option<f64>) -> String {
    match value {
        Some(v) if v.is_finite() => scientific(v),
        Some(v) => v.to_string(),
        None => "-".to_string(),
    }
}

/// Formats metrics as the fixed-width text table that `rise-cosim report` prints.
///
/// One row per run; every figure is the worst joint, in the units of the header.
pub fn format_table(rows: &[ScenarioMetrics]) -> String {
    const HEADER: [[&str; 7]; 3] = [
        ["", "", "max|e|", "RMS e", "RMS e", "max|u+d|", "TV(u)/s"],
        [
            "scenario",
            "T",
            "last 5 s",
            "whole run",
            "last 5 s",
            "last 5 s",
            "10-20 s",
        ],
        ["", "[s]", "[rad]", "[rad]", "[rad]", "[N.m]", "[N.m/s]"],
    ];
    let body: Vec<[String; 7]> = rows
        .iter()
        .map(|m| {
            let [a, b, c, d, e] = m.paper_values().map(cell);
            [m.name.clone(), format!("{:.3}", m.stop_time), a, b, c, d, e]
        })
        .collect();
    let mut widths = [0usize; 7];
    for (c, width) in widths.iter_mut().enumerate() {
        *width = HEADER
            .iter()
            .map(|h| h[c].chars().count())
            .chain(body.iter().map(|r| r[c].chars().count()))
            .max()
            .unwrap_or(0);
    }
    let mut out = String::new();
    let line = |cells: &mut dyn Iterator<Item = &str>, out: &mut String| {
        let mut text = String::new();
        for (c, value) in cells.enumerate() {
            if c == 0 {
                let _ = write!(text, "{value:<w$}", w = widths[0]);
            } else {
                let _ = write!(text, "  {value:>w$}", w = widths[c]);
            }
        }
        out.push_str(text.trim_end());
        out.push('\n');
    };
    for h in &HEADER {
        line(&mut h.iter().copied(), &mut out);
    }
    let total: usize = widths.iter().sum::<usize>() + 2 * (widths.len() - 1);
    out.push_str(&"-".repeat(total));
    out.push('\n');
    for r in &body {
        line(&mut r.iter().map(String::as_str), &mut out);
    }
    out.push_str(
        "e = q - q_d (controller.e); each figure is the worst joint; last 5 s = [T-5, T];\n\
         TV(u)/s = sum |u(k+1) - u(k)| / duration over [10, 20] s (sliding-mode chattering).\n",
    );
    out
}

/// The `rise-cosim report` command: the summary table of several result files.
///
/// Each CSV is one run, named by its file stem. With `plots`, `<stem>.png` is written beside
/// each CSV ([`crate::plot::plot_scenario`]), and the returned text ends with one
/// `plot: PATH` line per file. The font that plots need is checked before any file is read.
///
/// A sweep table (header `run,grid,sample,status,error,...`) gets the report of
/// [`crate::sweep_report`] instead: per grid point, the counts by status and each metric's
/// median, 95th percentile and maximum (and, with `plots`, one PNG per metric).
pub fn report(csv_paths: &[PathBuf], plots: bool) -> Result<String, String> {
    if csv_paths.is_empty() {
        return Err("report: no CSV files given".to_string());
    }
    let (sweeps, runs) = crate::sweep_report::partition(csv_paths);
    let mut out = String::new();
    for (i, path) in sweeps.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&crate::sweep_report::report(path, plots)?);
    }
    if !runs.is_empty() {
        if !out.is_empty() {
            out.push('\n');
        }
        out.push_str(&report_runs(&runs, plots)?);
    }
    Ok(out)
}

/// The summary table of result files of single runs.
fn report_runs(csv_paths: &[PathBuf], plots: bool) -> Result<String, String> {
    if plots {
        crate::plot::ensure_font()?;
    }
    let mut rows = Vec::with_capacity(csv_paths.len());
    let mut written = Vec::new();
    for path in csv_paths {
        let table = Table::read_csv(path)?;
        let name = scenario_name(path);
        let signals = signals(&table, &name).map_err(|e| format!("{}: {e}", path.display()))?;
        rows.push(metrics_of_signals(table.time(), &signals, &name));
        if plots {
            let png = path.with_extension("png");
            crate::plot::plot_signals(table.time(), &signals, &name, &png)?;
            written.push(png);
        }
    }
    let mut out = format_table(&rows);
    for png in written {
        let _ = writeln!(out, "plot: {}", png.display());
    }
    Ok(out)
}

/// The scenario name of a result file: its file stem.
fn scenario_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// The five figures as one JSON object keyed by [`PAPER_METRICS`], numbers with round-trip
/// precision (the digits a sweep table holds), `null` where a figure is absent or not finite.
pub fn paper_json(m: &ScenarioMetrics) -> String {
    let mut out = String::from("{");
    for (i, (key, value)) in PAPER_METRICS.iter().zip(m.paper_values()).enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let _ = write!(out, "\"{key}\": ");
        match value {
            Some(v) if v.is_finite() => cosim::results::format_f64(v, &mut out),
            _ => out.push_str("null"),
        }
    }
    out.push_str("}\n");
    out
}

/// `rise-cosim report --json RESULT.csv`: the five figures of one run.
pub fn report_json(csv: &Path) -> Result<String, String> {
    let table = Table::read_csv(csv)?;
    let m = metrics(&table, &scenario_name(csv)).map_err(|e| format!("{}: {e}", csv.display()))?;
    Ok(paper_json(&m))
}

/// The five figures as a sweep's metric group, for a system whose variables are `names`
/// (`instance.variable`): the joints i with both `controller.e[i]` and `controller.u[i]`,
/// and `plant.d[i]` when every such joint has it. `None` when the system has no such
/// joint (then a sweep has no default metrics). Each run's recorded columns go through the
/// very functions of [`metrics`], so a sweep's figures are the report's, bit for bit.
pub fn paper_sweep_metric<'a>(
    names: impl IntoIterator<Item = &'a str>,
) -> Option<cosim::sweep::Metric> {
    let names: Vec<&str> = names.into_iter().collect();
    let has = |n: &str| names.contains(&n);
    let mut joints: Vec<u32> = names
        .iter()
        .filter_map(|n| joint_index(n, "controller.e"))
        .filter(|i| has(&format!("controller.u[{i}]")))
        .collect();
    joints.sort_unstable();
    joints.dedup();
    if joints.is_empty() {
        return None;
    }
    let mut columns: Vec<String> = Vec::new();
    for i in &joints {
        columns.push(format!("controller.e[{i}]"));
        columns.push(format!("controller.u[{i}]"));
    }
    if joints.iter().all(|i| has(&format!("plant.d[{i}]"))) {
        columns.extend(joints.iter().map(|i| format!("plant.d[{i}]")));
    }
    let n = joints.len();
    let with_d = columns.len() == 3 * n;
    Some(cosim::sweep::Metric::streaming(
        PAPER_METRICS.iter().map(|k| k.to_string()).collect(),
        columns,
        move || Box::new(PaperStream::new(n, with_d)),
    ))
}

/// The same figures over stored columns, as [`paper_sweep_metric`] computed them before it
/// streamed: the reference the streaming computation is checked against.
pub fn paper_sweep_metric_stored<'a>(
    names: impl IntoIterator<Item = &'a str>,
) -> Option<cosim::sweep::Metric> {
    let streaming = paper_sweep_metric(names)?;
    Some(cosim::sweep::Metric::group(
        streaming.names.clone(),
        streaming.columns.clone(),
        |results, out| {
            let Ok(table) = Table::from_results(results) else {
                return;
            };
            let Ok(m) = metrics(&table, "sweep") else {
                return;
            };
            for (o, v) in out.iter_mut().zip(m.paper_values()) {
                *o = v.unwrap_or(f64::NAN);
            }
        },
    ))
}

/// The running trapezoid sum behind [`rms`]: the same expressions in the same order, so the
/// result is the stored computation's, bit for bit.
#[derive(Debug, Clone, Copy)]
struct RunningRms {
    n: usize,
    first_time: f64,
    first_abs: f64,
    last_time: f64,
    last_square: f64,
    integral: f64,
    plain: f64,
}

impl RunningRms {
    fn new() -> Self {
        RunningRms {
            n: 0,
            first_time: f64::NAN,
            first_abs: f64::NAN,
            last_time: f64::NAN,
            last_square: f64::NAN,
            integral: cosim::sweep::metrics::sum_start(),
            plain: cosim::sweep::metrics::sum_start(),
        }
    }

    fn push(&mut self, t: f64, x: f64) {
        let square = x * x;
        if self.n == 0 {
            self.first_time = t;
            self.first_abs = x.abs();
        } else {
            self.integral += 0.5 * (self.last_square + square) * (t - self.last_time);
        }
        self.plain += square;
        self.n += 1;
        self.last_time = t;
        self.last_square = square;
    }

    fn value(&self) -> f64 {
        match self.n {
            0 => f64::NAN,
            1 => self.first_abs,
            n => {
                let duration = self.last_time - self.first_time;
                if duration <= 0.0 {
                    (self.plain / n as f64).sqrt()
                } else {
                    (self.integral / duration).sqrt()
                }
            }
        }
    }
}

/// The running sum behind [`variation_per_second`].
#[derive(Debug, Clone, Copy)]
struct RunningVariation {
    n: usize,
    first_time: f64,
    last_time: f64,
    last: f64,
    sum: f64,
}

impl RunningVariation {
    fn new() -> Self {
        RunningVariation {
            n: 0,
            first_time: f64::NAN,
            last_time: f64::NAN,
            last: f64::NAN,
            sum: cosim::sweep::metrics::sum_start(),
        }
    }

    fn push(&mut self, t: f64, x: f64) {
        if self.n == 0 {
            self.first_time = t;
        } else {
            self.sum += (x - self.last).abs();
        }
        self.n += 1;
        self.last_time = t;
        self.last = x;
    }

    fn value(&self) -> Option<f64> {
        if self.n < 2 || self.last_time <= self.first_time {
            return None;
        }
        Some(self.sum / (self.last_time - self.first_time))
    }
}

/// The five figures of [`paper_sweep_metric`] computed on the fly, in one pass: running
/// sums for the whole-run RMS and the total variation in [10, 20] s, and the points of the
/// trailing [`FINAL_WINDOW`] (the last 5 s are known only at the end) in one flat buffer
/// whose memory is kept from run to run. The columns are `controller.e[i]`,
/// `controller.u[i]` per joint, then `plant.d[i]` per joint when `with_d`. The values are
/// those of [`metrics`] over the stored columns, bit for bit (`tests/report.rs` checks it on
/// real runs).
#[derive(Debug, Clone)]
pub struct PaperStream {
    joints: usize,
    with_d: bool,
    /// Points so far, and whether time has been finite and non-decreasing ([`Table::new`]).
    n: usize,
    valid: bool,
    last_time: f64,
    rms: Vec<RunningRms>,
    tv: Vec<RunningVariation>,
    /// The trailing window, one record per point from record `first` on: its time, e per
    /// joint, then u + d per joint when `with_d`.
    window: Vec<f64>,
    first: usize,
    /// One column of the window, gathered at the end.
    column: Vec<f64>,
    times: Vec<f64>,
}

impl PaperStream {
    /// For `joints` joints, with or without the `plant.d` columns.
    pub fn new(joints: usize, with_d: bool) -> Self {
        let mut s = PaperStream {
            joints,
            with_d,
            n: 0,
            valid: true,
            last_time: f64::NAN,
            rms: Vec::with_capacity(joints),
            tv: Vec::with_capacity(joints),
            window: Vec::new(),
            first: 0,
            column: Vec::new(),
            times: Vec::new(),
        };
        cosim::sweep::metrics::MetricState::start(&mut s);
        s
    }

    /// Values per window record.
    fn stride(&self) -> usize {
        1 + if self.with_d { 2 } else { 1 } * self.joints
    }

    /// Drops the points before the trailing window of a run whose last time is `t`: those
    /// cannot be in the window of any later last time either (T − 5 − slack only grows).
    /// The records left are moved to the front once the dropped ones are the larger part.
    fn prune(&mut self, t: f64) {
        let from = t - FINAL_WINDOW - TIME_SLACK;
        let stride = self.stride();
        while self
            .window
            .get(self.first * stride)
            .is_some_and(|&t0| t0 < from)
        {
            self.first += 1;
        }
        if self.first * stride * 2 > self.window.len() && self.first > 64 {
            self.window.drain(..self.first * stride);
            self.first = 0;
        }
    }

    /// Column `c` of the window's records into [`PaperStream::column`].
    fn gather(&mut self, c: usize) {
        let stride = self.stride();
        self.column.clear();
        self.column.extend(
            self.window[self.first * stride..]
                .chunks_exact(stride)
                .map(|r| r[c]),
        );
    }
}

impl cosim::sweep::metrics::MetricState for PaperStream {
    fn start(&mut self) {
        self.n = 0;
        self.valid = true;
        self.last_time = f64::NAN;
        self.rms.clear();
        self.rms.resize(self.joints, RunningRms::new());
        self.tv.clear();
        self.tv.resize(self.joints, RunningVariation::new());
        self.window.clear();
        self.first = 0;
    }

    fn point(&mut self, t: f64, values: &[f64]) {
        if !self.valid {
            return;
        }
        if self.n > 0 && !(self.last_time.is_finite() && t >= self.last_time) {
            self.valid = false;
            return;
        }
        self.n += 1;
        self.last_time = t;
        let in_tv = t >= TV_WINDOW.0 - TIME_SLACK && t <= TV_WINDOW.1 + TIME_SLACK;
        let n = self.joints;
        let (eu, d) = values.split_at(2 * n);
        self.window.push(t);
        for ((pair, rms), tv) in eu.chunks_exact(2).zip(&mut self.rms).zip(&mut self.tv) {
            let (e, u) = (pair[0], pair[1]);
            rms.push(t, e);
            if in_tv {
                tv.push(t, u);
            }
            self.window.push(e);
        }
        if self.with_d {
            for (pair, &d) in eu.chunks_exact(2).zip(d) {
                self.window.push(pair[1] + d);
            }
        }
        self.prune(t);
    }

    fn finish(&mut self, out: &mut [f64]) {
        if !self.valid || self.n == 0 || !self.last_time.is_finite() {
            return;
        }
        let stop_time = self.last_time;
        self.prune(stop_time);
        self.gather(0);
        std::mem::swap(&mut self.times, &mut self.column);
        let (mut max_e, mut rms_e, mut rms_last, mut max_ud) = (
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        let mut tv = Some(f64::NEG_INFINITY);
        for j in 0..self.joints {
            self.gather(1 + j);
            let e: &[f64] = &self.column;
            max_e = worse(max_e, max_abs(e));
            rms_e = worse(rms_e, self.rms[j].value());
            rms_last = worse(rms_last, rms(&self.times, e));
            if self.with_d {
                self.gather(1 + self.joints + j);
                max_ud = worse(max_ud, max_abs(&self.column));
            }
            tv = match (tv, self.tv[j].value()) {
                (Some(acc), Some(v)) => Some(worse(acc, v)),
                _ => None,
            };
        }
        let tv = if stop_time > TV_WINDOW.0 + TIME_SLACK {
            tv
        } else {
            None
        };
        let figures = [
            Some(max_e),
            Some(rms_e),
            Some(rms_last),
            self.with_d.then_some(max_ud),
            tv,
        ];
        for (o, v) in out.iter_mut().zip(figures) {
            *o = v.unwrap_or(f64::NAN);
        }
    }
}
