//! `rise-cosim tune`: the paper's procedure (a)-(d) (`certificate::cli::tune_command`),
//! or with `--optimize SPEC.toml` the gains tuned by simulation over a sweep spec's runs
//! (`rise_cosim::tune_opt`). The command line only; the engines are libraries.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;

use rise_cosim::tune_opt::{self, BoundSetting, Candidate, GainFile, Request};

use crate::{Exit, Failure, certificate_settings};

/// The long help of `rise-cosim tune`.
pub const TUNE_HELP: &str = "\
Tune the RISE gains.

Without --optimize: the paper's procedure (a)-(d) for the plant, reference and disturbance of
--scenario/--set, so that every condition of Proposition 1 holds with a relative margin;
prints the gains as --set arguments and, with --ssv, writes them as an SSP parameter set.

With --optimize SPEC.toml: the gains tuned by simulation over a sweep spec's runs (the
scenario, [set], [grid] and [sample] of `rise-cosim sweep --help`), by CMA-ES (crate
cmaes), every candidate on the same draws (common random numbers):
  objective    the 95th percentile over the runs of max_abs_e_last5s;
  constraints  p95 of tv_u_per_s <= --max-tv-ratio (default 1) x that of the starting gains
               (the spec's: FMU defaults, scenario, [set]); with --q-box R, every condition
               of Proposition 1 over |q_i| <= R for every run's own plant, disturbance and
               reference, with the relative --margin (default 0.1); every run ends ok.
               Handled by feasibility ranking: any feasible candidate ranks above any
               infeasible one, feasible ones by objective, infeasible ones by violation.
  tuned        alpha, K1, K2, K3, K_I, K_rho, shared by the n joints or --per-joint, each in
               bounds (defaults alpha 1..50, K1 1..1000, K2 0.1..1000, K3 1..2000,
               K_I 1..2000, K_rho 1..3000; log scale when lo > 0; lo = hi fixes a gain).
The loop is any system whose `controller` is a RiseController of n joints (n = its number of
K1[i]): ClosedLoop.ssp (n = 3), Chain6Loop.ssp (n = 6), ArmLoop.ssp (n = 2). Proposition 1
covers PendulumPlant and PendulumChain (the n-joint conditions); for the TwoLinkArm (its M
depends on q) the certificate is not evaluated: the report says so, --q-box is refused, and
the gains are tuned with the TV(u) budget and the error metric only.
The spec may hold a [tune] table (ignored by sweep) with the same settings, which the flags
override:
  [tune]
  per_joint = false
  budget = 120
  margin = 0.1
  q_box = 1.0
  max_tv_ratio = 1.0
  validation_samples = 32
  [tune.bounds]
  K_rho = [10, 500]
The report: the starting and the tuned gains (and any --compare sets) on the tuning draw and
on a validation draw (seed + 2^32): median/p95/max of the five metrics, the certificate per
run (global, over the box the run stayed in, over |q_i| <= R, each run's certified box) and
the nominal plant's certified box; the tuned gains as --set lines, as a [set] table for a
sweep spec and, with --ssv, as an .ssv for `simulate --parameters controller=FILE.ssv`.
--seed (default: the spec's seed) fixes the draws and the optimiser: the same command gives
the same gains. Progress (one line per candidate) goes to stderr unless --quiet.";

/// `rise-cosim tune`.
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// (a)-(d): `plant.x=value` / `controller.y=value` settings, as for simulate.
    #[arg(
        long = "set",
        value_name = "INSTANCE.VARIABLE=VALUE",
        conflicts_with = "optimize"
    )]
    set: Vec<String>,
    /// (a)-(d): start from one of the paper's scenarios' settings.
    #[arg(long, value_name = "NAME", conflicts_with = "optimize")]
    scenario: Option<String>,
    /// (a)-(d): take k_g1, k_g2 over |q_i| <= R. --optimize: require Proposition 1 over
    /// |q_i| <= R for every run's plant (PendulumPlant or a PendulumChain; refused for the
    /// arm, which Proposition 1 does not cover).
    #[arg(long, value_name = "R")]
    q_box: Option<f64>,
    /// (a)-(d): alpha [default: controller.alpha, 10].
    #[arg(long, conflicts_with = "optimize")]
    alpha: Option<f64>,
    /// (a)-(d): keep K1 (all joints) fixed.
    #[arg(long, conflicts_with = "optimize")]
    k1: Option<f64>,
    /// (a)-(d): keep K3 (all joints) fixed.
    #[arg(long, conflicts_with = "optimize")]
    k3: Option<f64>,
    /// Relative margin of the certificate's conditions [default: 0.1].
    #[arg(long)]
    margin: Option<f64>,
    /// Write the gains as an SSP parameter set (ssv:ParameterSet) here.
    #[arg(long, value_name = "FILE.ssv")]
    ssv: Option<PathBuf>,
    /// Tune by simulation over the runs of this sweep spec (see above).
    #[arg(long, value_name = "SPEC.toml")]
    optimize: Option<PathBuf>,
    /// --optimize: candidate evaluations, the start included [default: the spec's, else 120].
    #[arg(long, value_name = "N", requires = "optimize")]
    budget: Option<usize>,
    /// --optimize: the seed of the draws and of the optimiser [default: the spec's seed].
    #[arg(long, value_name = "S", requires = "optimize")]
    seed: Option<u64>,
    /// --optimize: one value per joint instead of one shared by the n joints.
    #[arg(long, requires = "optimize")]
    per_joint: bool,
    /// --optimize: bounds of one gain, NAME=LO:HI (NAME alpha, K1, K2, K3, K_I or K_rho;
    /// LO = HI fixes it). Repeatable; overrides the spec's [tune.bounds].
    #[arg(long = "bound", value_name = "NAME=LO:HI", requires = "optimize", value_parser = BoundSetting::parse)]
    bounds: Vec<BoundSetting>,
    /// --optimize: the p95 of TV(u) may be at most this times the starting gains' [default 1].
    #[arg(long, value_name = "F", requires = "optimize")]
    max_tv_ratio: Option<f64>,
    /// --optimize: samples of the validation draw [default: the spec's samples].
    #[arg(long, value_name = "N", requires = "optimize", value_parser = clap::value_parser!(u64).range(1..))]
    validation_samples: Option<u64>,
    /// --optimize: also report this gain set (an .ssv of controller gains, e.g. written by
    /// `tune --ssv`; gains it lacks keep the FMU's defaults): NAME=FILE.ssv. Repeatable.
    #[arg(long, value_name = "NAME=FILE.ssv", requires = "optimize")]
    compare: Vec<String>,
    /// --optimize: start the search at these gains (an .ssv as for --compare, e.g. the
    /// (a)-(d) gains of `tune --q-box R --ssv`) instead of the spec's; the TV(u) limit stays
    /// the spec's gains'.
    #[arg(long, value_name = "FILE.ssv", requires = "optimize")]
    initial: Option<String>,
    /// --optimize: write progress.png and errors.png into DIR.
    #[arg(long, value_name = "DIR", requires = "optimize")]
    plots: Option<PathBuf>,
    /// --optimize: workers [default: the number of cores].
    #[arg(long, value_name = "N", requires = "optimize", value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// --optimize: print one JSON object instead of the text report.
    #[arg(long, requires = "optimize")]
    json: bool,
    /// --optimize: no progress lines.
    #[arg(long, short, requires = "optimize")]
    quiet: bool,
}

/// The gains of an .ssv of controller parameters (over the FMU's defaults once the loop's
/// number of joints is known).
fn gains_from_ssv(flag: &str, file: &str) -> Result<GainFile, Failure> {
    let bad = |m: String| Failure::new(Exit::Load, format!("{flag} {file}: {m}"));
    let path = PathBuf::from(file);
    let params = cosim::ssp::read_ssv(&path, &path).map_err(|e| bad(e.to_string()))?;
    let mut values = Vec::new();
    for p in &params {
        let value = match &p.value {
            cosim::ssp::ParameterValue::Real { value, .. } => *value,
            cosim::ssp::ParameterValue::Integer(i) => f64::from(*i),
            _ => {
                return Err(bad(format!(
                    "parameter `{}` is not a number ({}:{})",
                    p.name,
                    p.file.display(),
                    p.line
                )));
            }
        };
        let at = format!("{}:{}", p.file.display(), p.line);
        let (base, joint) = match p.name.split_once('[') {
            Some((base, i)) => match i.strip_suffix(']').and_then(|i| i.parse::<usize>().ok()) {
                Some(i) if i >= 1 && base != "alpha" => (base, Some(i)),
                _ => {
                    return Err(bad(format!(
                        "parameter `{}`: bad index (expected NAME[1], NAME[2], ...) ({at})",
                        p.name
                    )));
                }
            },
            None if p.name == "alpha" => ("alpha", None),
            None => {
                return Err(bad(format!(
                    "parameter `{}` needs an index [i] (only alpha is one value) ({at})",
                    p.name
                )));
            }
        };
        if !tune_opt::GAIN_NAMES.contains(&base) {
            return Err(bad(format!(
                "parameter `{}` is not one of the gains {} ({}:{})",
                p.name,
                tune_opt::GAIN_NAMES.join(", "),
                p.file.display(),
                p.line
            )));
        }
        values.push((base.to_owned(), joint, value, at));
    }
    Ok(GainFile {
        origin: format!("{flag} {file}"),
        values,
    })
}

/// Runs `rise-cosim tune`.
pub fn run(a: TuneArgs) -> Result<(), Failure> {
    let Some(spec) = a.optimize else {
        // clap lets a flag that requires --optimize through when a flag that conflicts with
        // --optimize (--scenario, --set, ...) is given, so check here.
        let only = [
            ("--budget", a.budget.is_some()),
            ("--seed", a.seed.is_some()),
            ("--per-joint", a.per_joint),
            ("--bound", !a.bounds.is_empty()),
            ("--max-tv-ratio", a.max_tv_ratio.is_some()),
            ("--validation-samples", a.validation_samples.is_some()),
            ("--compare", !a.compare.is_empty()),
            ("--initial", a.initial.is_some()),
            ("--plots", a.plots.is_some()),
            ("--jobs", a.jobs.is_some()),
            ("--json", a.json),
            ("--quiet", a.quiet),
        ];
        if let Some((flag, _)) = only.iter().find(|(_, given)| *given) {
            return Err(Failure {
                code: 2,
                message: format!(
                    "{flag} belongs to tune --optimize SPEC.toml (the procedure (a)-(d) has no \
                     such option; see `rise-cosim tune --help`)"
                ),
            });
        }
        let items = certificate_settings(a.scenario.as_deref(), &a.set)?;
        let items: Vec<&str> = items.iter().map(String::as_str).collect();
        let (text, xml) = certificate::cli::tune_command(
            &items,
            a.q_box,
            a.alpha,
            a.k1,
            a.k3,
            a.margin.unwrap_or(tune_opt::DEFAULT_MARGIN),
        )
        .map_err(|message| Failure::new(Exit::Load, message))?;
        out!("{text}");
        if let Some(path) = a.ssv {
            std::fs::write(&path, xml)
                .map_err(|e| Failure::new(Exit::Load, format!("write {}: {e}", path.display())))?;
            outln!("wrote {}", path.display());
        }
        return Ok(());
    };
    let compare = a
        .compare
        .iter()
        .map(|c| match c.split_once('=') {
            Some((name, file)) => Ok((name.to_owned(), gains_from_ssv("--compare", file)?)),
            None => Err(Failure::new(
                Exit::Load,
                format!("--compare {c}: expected NAME=FILE.ssv"),
            )),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let initial = a
        .initial
        .as_deref()
        .map(|f| gains_from_ssv("--initial", f))
        .transpose()?;
    let req = Request {
        initial,
        spec,
        budget: a.budget,
        seed: a.seed,
        q_box: a.q_box,
        margin: a.margin,
        per_joint: a.per_joint.then_some(true),
        bounds: a.bounds,
        max_tv_ratio: a.max_tv_ratio,
        validation_samples: a.validation_samples,
        jobs: a.jobs.map(|j| j as usize).unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        }),
        compare,
    };
    let quiet = a.quiet;
    let terminal = std::io::stderr().is_terminal();
    let mut best = f64::INFINITY;
    let mut progress = |c: &Candidate, total: usize| {
        if c.feasible {
            best = best.min(c.p95_error);
        }
        if quiet {
            return;
        }
        let line = format!(
            "candidate {:>4}/{total}: p95 max|e| {:.3e}, p95 TV(u) {:.3e}{}{} -> {}; best \
             feasible {:.3e}",
            c.index,
            c.p95_error,
            c.p95_tv,
            match c.certified_runs {
                Some(n) => format!(", certified {n}"),
                None => String::new(),
            },
            if c.failed_runs > 0 {
                format!(", {} runs failed", c.failed_runs)
            } else {
                String::new()
            },
            if c.feasible { "feasible" } else { "infeasible" },
            best
        );
        if terminal {
            eprint!("\r{line}   ");
        } else {
            eprintln!("{line}");
        }
    };
    let outcome = tune_opt::optimize(&req, &mut progress);
    if terminal && !quiet {
        eprintln!();
    }
    let outcome = outcome.map_err(|m| Failure::new(Exit::Load, m))?;
    let tuned = outcome.tuned();
    if a.json {
        out!("{}", tune_opt::to_json(&outcome));
    } else {
        out!("{}", tune_opt::format_text(&outcome));
    }
    if let Some(path) = &a.ssv {
        std::fs::write(path, certificate::tune::ssv_n(&tuned, "tuned-optimized"))
            .map_err(|e| Failure::new(Exit::Load, format!("write {}: {e}", path.display())))?;
        if !a.json {
            outln!("wrote {}", path.display());
        }
    }
    if let Some(dir) = &a.plots {
        let written =
            rise_cosim::tune_plot::plot(&outcome, dir).map_err(|m| Failure::new(Exit::Load, m))?;
        if !a.json {
            for p in written {
                outln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}
