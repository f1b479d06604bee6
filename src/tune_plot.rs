//! The plots of `rise-cosim tune --optimize --plots DIR` (PNG, plotters, the font of
//! [`crate::plot`]):
//!
//! - `progress.png`: the optimiser's progress — each candidate's p95 of `max_abs_e_last5s`
//!   (feasible ones in colour, infeasible ones grey) with the best feasible so far as a
//!   line, and below each candidate's p95 of `tv_u_per_s` against the limit;
//! - `errors.png`: the distribution (empirical CDF) of `max_abs_e_last5s` over the
//!   validation draw's runs for each gain set (start, tuned, compared ones).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::tune_opt::Outcome;

const COLOURS: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];

fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        (1e-6, 1.0)
    } else if lo == hi {
        (lo / 2.0, hi * 2.0)
    } else {
        (lo / 1.5, hi * 1.5)
    }
}

fn sci(v: f64) -> String {
    crate::report::scientific(v)
}

/// Writes `progress.png` and `errors.png` into `dir` (created if needed); returns their
/// paths.
pub fn plot(outcome: &Outcome, dir: &Path) -> Result<Vec<std::path::PathBuf>, String> {
    crate::plot::ensure_font()?;
    std::fs::create_dir_all(dir).map_err(|e| format!("create {}: {e}", dir.display()))?;
    let progress = dir.join("progress.png");
    let errors = dir.join("errors.png");
    plot_progress(outcome, &progress)?;
    plot_errors(outcome, &errors)?;
    Ok(vec![progress, errors])
}

fn plot_progress(o: &Outcome, path: &Path) -> Result<(), String> {
    let fail = |e: String| format!("{}: cannot draw the plot: {e}", path.display());
    let root = BitMapBackend::new(path, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let body = root
        .titled(
            &format!(
                "{}: CMA-ES progress ({} candidates of {} runs)",
                o.spec.file_name().map_or_else(
                    || o.spec.display().to_string(),
                    |f| f.to_string_lossy().into_owned()
                ),
                o.history.len(),
                o.tuning_runs
            ),
            ("sans-serif", 28).into_font().style(FontStyle::Bold),
        )
        .map_err(|e| fail(e.to_string()))?;
    let (top, bottom) = body.split_vertically(520);
    let n = o.history.len() as f64;
    let e = |e: DrawingAreaErrorKind<_>| fail(e.to_string());

    let (lo, hi) = log_range(o.history.iter().map(|c| c.p95_error));
    let mut chart = ChartBuilder::on(&top)
        .caption(
            "p95 of max_abs_e_last5s [rad] (colour: feasible, grey: infeasible)",
            ("sans-serif", 22),
        )
        .margin(12)
        .margin_right(30)
        .x_label_area_size(45)
        .y_label_area_size(110)
        .build_cartesian_2d(-0.5..n - 0.5, (lo..hi).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("candidate")
        .y_desc("p95 max|e| last 5 s [rad]")
        .x_labels(12)
        .y_labels(6)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 17))
        .y_label_formatter(&|v| sci(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(o.history.iter().filter(|c| c.p95_error > 0.0).map(|c| {
            let colour = if c.feasible {
                COLOURS[0].filled()
            } else {
                RGBColor(170, 170, 170).filled()
            };
            Circle::new((c.index as f64, c.p95_error), 4, colour)
        }))
        .map_err(e)?;
    let mut best = f64::INFINITY;
    let mut line = Vec::new();
    for c in &o.history {
        if c.feasible && c.p95_error < best {
            best = c.p95_error;
        }
        if best.is_finite() {
            line.push((c.index as f64, best));
        }
    }
    chart
        .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))
        .map_err(e)?
        .label("best feasible so far")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 18))
        .draw()
        .map_err(e)?;

    let (lo, hi) = log_range(
        o.history
            .iter()
            .map(|c| c.p95_tv)
            .chain(std::iter::once(o.tv_limit)),
    );
    let mut chart = ChartBuilder::on(&bottom)
        .caption(
            "p95 of tv_u_per_s [N.m/s] and the limit (red)",
            ("sans-serif", 22),
        )
        .margin(12)
        .margin_right(30)
        .x_label_area_size(45)
        .y_label_area_size(110)
        .build_cartesian_2d(-0.5..n - 0.5, (lo..hi).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("candidate")
        .y_desc("p95 TV(u) [N.m/s]")
        .x_labels(12)
        .y_labels(6)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 17))
        .y_label_formatter(&|v| sci(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(o.history.iter().filter(|c| c.p95_tv > 0.0).map(|c| {
            let colour = if c.feasible {
                COLOURS[0].filled()
            } else {
                RGBColor(170, 170, 170).filled()
            };
            Circle::new((c.index as f64, c.p95_tv), 4, colour)
        }))
        .map_err(e)?;
    chart
        .draw_series(LineSeries::new(
            vec![(-0.5, o.tv_limit), (n - 0.5, o.tv_limit)],
            COLOURS[1].stroke_width(2),
        ))
        .map_err(e)?;
    root.present()
        .map_err(|err| format!("cannot write {}: {err}", path.display()))
}

fn plot_errors(o: &Outcome, path: &Path) -> Result<(), String> {
    let fail = |e: String| format!("{}: cannot draw the plot: {e}", path.display());
    let root = BitMapBackend::new(path, (1400, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let e = |e: DrawingAreaErrorKind<_>| fail(e.to_string());
    let (lo, hi) = log_range(
        o.sets
            .iter()
            .flat_map(|s| s.validation.errors.iter().copied()),
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "max_abs_e_last5s over the validation draw ({} runs, seed {}): empirical CDF",
                o.validation_runs, o.validation_seed
            ),
            ("sans-serif", 24),
        )
        .margin(14)
        .margin_right(30)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("max |e| over the last 5 s, worst joint [rad]")
        .y_desc("fraction of runs")
        .x_labels(6)
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 17))
        .x_label_formatter(&|v| sci(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for (k, set) in o.sets.iter().enumerate() {
        let mut v: Vec<f64> = set
            .validation
            .errors
            .iter()
            .copied()
            .filter(|x| x.is_finite() && *x > 0.0)
            .collect();
        v.sort_by(f64::total_cmp);
        let total = set.validation.errors.len().max(1) as f64;
        let mut points = Vec::new();
        for (i, x) in v.iter().enumerate() {
            points.push((*x, i as f64 / total));
            points.push((*x, (i + 1) as f64 / total));
        }
        let colour = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(3)))
            .map_err(e)?
            .label(format!(
                "{} (p95 {})",
                set.name,
                set.validation
                    .metric("max_abs_e_last5s")
                    .map_or_else(|| "-".to_owned(), |m| sci(m.p95))
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 18))
        .draw()
        .map_err(e)?;
    root.present()
        .map_err(|err| format!("cannot write {}: {err}", path.display()))
}
