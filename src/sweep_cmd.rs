//! `rise-cosim sweep SPEC.toml --output runs.csv` and `rise-cosim sweep merge`: the command
//! line over [`cosim::sweep`], with the paper's scenarios and default metrics.

use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::{Args, Subcommand};

use cosim::master::Options;
use cosim::sweep::{self, Plan, Progress, RunOptions, Shard, Spec, Traces};
use rise_cosim::sweep_setup::{SetupError, SweepSystem};

use crate::{Exit, Failure};

/// The help of `rise-cosim sweep`: the spec format, in full.
pub const SWEEP_HELP: &str = "\
Run one system many times: a full-factorial grid, Monte Carlo draws, or both, on --jobs
workers, into a table with one row per run (design contract §7). A documented example spec
is examples/robustness.toml.

The spec is a TOML file; paths in it are relative to its folder:

  system = \"../target/fmu/ClosedLoop.ssp\"   # required: .ssp, .ssd or .fmu
  scenario = \"fig4-tracking\"               # optional: settings and experiment as --scenario
  start_time = 0.0                         # optional overrides of the experiment
  stop_time = 20.0
  step = 1e-3
  algorithm = \"gauss-seidel\"               # or \"jacobi\"
  samples = 200                            # Monte Carlo draws per grid point (default 1)
  seed = 7                                 # default 0

  [set]                                    # fixed for every run, after the scenario
  \"controller.K_rho[1]\" = 120

  [grid]                                   # every combination; enumeration items by name
  \"controller.law\" = [\"RISE\", \"SlidingMode\"]
  \"controller.K_rho[2]\" = [0, 50, 120]

  [sample]                                 # each run draws each of these independently
  \"plant.m[1]\" = { uniform = [0.09, 0.11] }
  \"plant.k_L\" = { normal = [20.0, 1.0] }           # mean, standard deviation
  \"plant.dist_amp[1]\" = { scale = [0.8, 1.2] }     # the nominal value times U(0.8, 1.2)

  [metrics]                                # optional; default: the paper's five (below)
  final_q1 = \"final(plant.q[1])\"           # final, max_abs, rms, mean, tv_per_s
  peak_u1 = \"max_abs(controller.u[1], 0, 20)\"   # optional window t0, t1 in s

Runs: grid points g = 0..G-1 in the order the [grid] keys are written, the last key
fastest; samples s = 0..S-1; run id r = g*S + s. Sample s draws the same values at every
grid point (common random numbers); a draw depends only on (seed, s, variable name), so the
table does not depend on --jobs, shards, order or machine. The nominal value of `scale` is
what the run would otherwise use (FMU start, SSP binding, scenario, [set]).

Every variable is checked against the system before any run: a typo fails the sweep at
once, naming the spec's line. The table: run,grid,sample,status,error, then every grid, set
and sampled variable (the values set, round-trip precision), then the metrics. status is ok,
refused (a value an FMU refused before the run; its message in error) or failed (an FMU
error during the run, with its time); neither stops the sweep. Without [metrics], the
metrics are the paper's five, as `rise-cosim report --json` gives them, when the system has
controller.e[i] and controller.u[i]: max_abs_e_last5s, rms_e, rms_e_last5s,
max_abs_u_plus_d_last5s, tv_u_per_s.

Rows are written whole as runs finish, so a sweep killed at any moment (kill -9 included)
keeps every finished run; --resume runs only the missing ids. SIGINT (Ctrl-C) or SIGTERM
stops the sweep cleanly: no new run starts, the runs in flight are abandoned (no row),
every finished row is kept whole, and one line gives the count of rows kept and the
`rise-cosim sweep ... --resume` command that completes the table; a second Ctrl-C ends at
once. When every run of the shard has its row, the table is rewritten in run order: a
sweep, a resumed sweep and merged shards give the same file, bit for bit. An existing
table is never overwritten without --force (--resume completes it instead).

Exit 0 when every run of the shard has a row, whatever its status; 2 for a usage error
(an existing output without --resume or --force included); 3 for a spec or system that
cannot be used; 4 if the table cannot be written or an FMU crashed the process; 130 / 143
stopped by SIGINT / SIGTERM.";

/// `rise-cosim sweep`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// The spec (TOML; see above and examples/robustness.toml).
    #[arg(required = true, value_name = "SPEC.toml")]
    spec: Option<PathBuf>,
    /// The table to write (or, with --resume, to complete).
    #[arg(long, short, required = true, value_name = "runs.csv")]
    output: Option<PathBuf>,
    /// Workers (threads) [default: the number of cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// Run only the ids r with r mod N = K - 1 (a Slurm job array, a Kubernetes indexed
    /// Job); merge the shards' tables with `rise-cosim sweep merge`.
    #[arg(long, value_name = "K/N", value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// Keep the rows already in the output (a torn last line is dropped) and run only the
    /// missing ids.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Overwrite an existing output table (without it, and without --resume, a sweep
    /// refuses to write onto an existing file).
    #[arg(long)]
    force: bool,
    /// Write the full results (every input and output) of the runs --trace-runs names to
    /// DIR/run-<id>.csv, to look at an outlier (the runs this invocation makes: with
    /// --resume, not those already in the table).
    #[arg(long, value_name = "DIR", requires = "trace_runs")]
    traces: Option<PathBuf>,
    /// The run ids for --traces: comma-separated ids and ranges, e.g. 3,17,100-120.
    #[arg(long, value_name = "IDS", requires = "traces", value_parser = parse_ids)]
    trace_runs: Option<BTreeSet<u64>>,
    /// Print the FMUs' warnings (e.g. the controller's certificate warning, condensed to one
    /// line naming the violated conditions), each distinct one once; they are dropped by
    /// default. Errors are in each run's `error` field either way.
    #[arg(long)]
    fmu_warnings: bool,
    /// Add Proposition 1's certificate of each run, with that run's own plant,
    /// disturbance, reference and gains: cert_global (over the whole torus), cert_box (over
    /// the box |q_i| <= q_extent the run stayed in), q_extent; 1 certified, 0 not, NaN for
    /// the sliding-mode law, which Proposition 1 does not cover. About 30 ms per run.
    /// Needs the closed loop's plant and controller.
    #[arg(long)]
    certificate: bool,
    /// No progress line and no summary.
    #[arg(long, short)]
    quiet: bool,
    /// Run each FMU instance in a worker process of its own (for FMUs not written here):
    /// an FMU that crashes (segfault, abort, exit) fails only its run, recorded `failed`
    /// with the instance, the FMI call, the time and the signal, and the sweep goes on.
    /// Each step then costs socket round trips to the workers: the measured cost is in
    /// docs/benchmarks.md, section `--isolate`.
    #[arg(long)]
    isolate: bool,
    /// The FMI interface of the FMUs that offer both, as `simulate --interface`: `cs`,
    /// `me`, or INSTANCE=cs|me (repeatable) [default: Co-Simulation where offered]
    #[arg(long, value_name = "cs|me|INSTANCE=cs|me")]
    interface: Vec<String>,
    /// The tolerance passed to every FMU's fmi2SetupExperiment and to the Model Exchange
    /// integrator, as `simulate --tolerance` [default: each FMU's DefaultExperiment]
    #[arg(long, value_name = "TOL", value_parser = crate::positive)]
    tolerance: Option<f64>,
}

#[derive(Subcommand, Debug)]
enum SweepCommand {
    /// Merge sweep tables (shards) into one, sorted by run id; refuses tables of different
    /// specs, torn rows, and a run whose rows differ.
    ///
    /// A merge that lacks runs (a shard left out, or one not finished) is refused, naming
    /// the missing run ids, unless --partial is given. A table does not record how many
    /// runs its sweep has: with --spec, the ids are checked against the spec's runs (grid
    /// points x samples); without it, only ids missing below the highest one present are
    /// found (a missing shard is found this way, runs missing after the highest id, as
    /// from a shard cut short, are not).
    /// Exit 0 when merged; 3 for missing runs (nothing written) or tables that cannot be
    /// merged.
    Merge {
        /// The tables.
        #[arg(required = true, value_name = "A.csv")]
        inputs: Vec<PathBuf>,
        /// The merged table.
        #[arg(long, short, value_name = "all.csv")]
        output: PathBuf,
        /// The sweep's spec: check that every one of its runs has a row.
        #[arg(long, value_name = "SPEC.toml")]
        spec: Option<PathBuf>,
        /// Write the merged table even when runs are missing (they are listed on stderr).
        #[arg(long)]
        partial: bool,
    },
}

/// `rise-cosim sweep merge`.
fn merge(
    inputs: &[PathBuf],
    output: &Path,
    spec: Option<&Path>,
    partial: bool,
    quiet: bool,
) -> Result<(), Failure> {
    let runs = spec
        .map(|p| Spec::load_with_extensions(p, &[rise_cosim::tune_opt::SPEC_SECTION]))
        .transpose()?
        .map(|s| s.runs());
    let report = sweep::merge_with(inputs, output, runs, partial)?;
    let tables = format!("{} tables", inputs.len());
    if !report.missing.is_empty() {
        let missing = format!(
            "missing run ids {} ({} of {}{})",
            cosim::sweep::table::format_ranges(&report.missing, 20),
            report.missing_count(),
            report.expected,
            if report.expected_known {
                ""
            } else {
                ", counting up to the highest id present; --spec SPEC.toml checks against the \
                 spec's runs"
            },
        );
        if !report.written {
            return Err(Failure::new(
                Exit::Load,
                format!(
                    "merge of {tables} into {}: {missing}; nothing written (merge every \
                     shard, finish an interrupted one with --resume, or add --partial to \
                     write the runs there are)",
                    output.display()
                ),
            ));
        }
        eprintln!(
            "rise-cosim: warning: merged table {}: {missing}",
            output.display()
        );
    }
    if !quiet {
        eprintln!(
            "rise-cosim: merged {tables}: {} runs{} -> {}",
            report.rows,
            if report.duplicates > 0 {
                format!(" ({} identical duplicates written once)", report.duplicates)
            } else {
                String::new()
            },
            output.display()
        );
    }
    Ok(())
}

/// Refuses to write a sweep onto an existing, non-empty table without `--resume` (complete
/// it) or `--force` (overwrite it): exit 2, naming the file.
fn refuse_to_overwrite(output: &Path, resume: bool, force: bool) -> Result<(), Failure> {
    if resume || force {
        return Ok(());
    }
    match std::fs::metadata(output) {
        Ok(m) if !m.is_file() || m.len() > 0 => Err(Failure::new(
            Exit::Usage,
            format!(
                "{} already exists: add --resume to complete that table (only its missing \
                 runs are made), or --force to overwrite it",
                output.display()
            ),
        )),
        _ => Ok(()),
    }
}

/// `text` as one word for a POSIX shell: as it is when it has no special character, else
/// in single quotes.
fn shell_word(text: &str) -> String {
    let plain = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./:=@%+,".contains(c));
    if plain {
        text.to_owned()
    } else {
        format!("'{}'", text.replace('\'', "'\\''"))
    }
}

/// The command that completes an interrupted sweep: the same spec, table, shard and the
/// options that change its rows, with --resume.
fn resume_command(
    spec: &Path,
    output: &Path,
    shard: Option<Shard>,
    certificate: bool,
    isolate: bool,
) -> String {
    let mut words = vec![
        "rise-cosim".to_owned(),
        "sweep".to_owned(),
        shell_word(&spec.to_string_lossy()),
        "--output".to_owned(),
        shell_word(&output.to_string_lossy()),
    ];
    if let Some(s) = shard {
        words.push(format!("--shard {}/{}", s.index + 1, s.count));
    }
    if certificate {
        words.push("--certificate".to_owned());
    }
    if isolate {
        words.push("--isolate".to_owned());
    }
    words.push("--resume".to_owned());
    words.join(" ")
}

/// `3,17,100-120` as a set of ids.
fn parse_ids(text: &str) -> Result<BTreeSet<u64>, String> {
    let mut out = BTreeSet::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || format!("`{part}` is not a run id or a range a-b");
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (
                    a.trim().parse().map_err(|_| bad())?,
                    b.trim().parse().map_err(|_| bad())?,
                );
                if a > b || b - a > 1_000_000 {
                    return Err(bad());
                }
                out.extend(a..=b);
            }
            None => {
                out.insert(part.parse().map_err(|_| bad())?);
            }
        }
    }
    Ok(out)
}

/// Runs `rise-cosim sweep`.
pub fn run(args: SweepArgs) -> Result<(), Failure> {
    if let Some(SweepCommand::Merge {
        inputs,
        output,
        spec,
        partial,
    }) = args.command
    {
        return merge(&inputs, &output, spec.as_deref(), partial, args.quiet);
    }
    let (Some(spec_path), Some(output)) = (args.spec, args.output) else {
        return Err(Failure::new(
            Exit::Usage,
            "sweep needs SPEC.toml and --output runs.csv (see `rise-cosim sweep --help`)",
        ));
    };
    refuse_to_overwrite(&output, args.resume, args.force)?;
    let traces = match (&args.traces, &args.trace_runs) {
        (Some(dir), Some(ids)) => Some(Traces {
            dir: dir.clone(),
            runs: ids.clone(),
        }),
        _ => None,
    };
    // SIGINT / SIGTERM: no new run starts, the runs in flight are abandoned, every finished
    // row stays; a second signal ends the process at once.
    let (stop_flag, stop_signal) = crate::install_signal_handlers();
    // A spec may also hold `rise-cosim tune --optimize`'s [tune] table.
    let spec = Spec::load_with_extensions(&spec_path, &[rise_cosim::tune_opt::SPEC_SECTION])?;
    let setup = rise_cosim::sweep_setup::load(&spec, &spec_path).map_err(|e| match e {
        SetupError::Scenario(message) => Failure::new(Exit::Load, message),
        SetupError::Engine(e) => Failure::from(e),
    })?;
    let mut metrics = setup.metrics(&spec);
    let SweepSystem {
        system,
        baseline,
        names,
    } = setup;
    if args.certificate {
        let certificate = rise_cosim::sweep_certificate::certificate_metric_or_reason(
            names.iter().map(String::as_str),
        )
        .map_err(|why| {
            Failure::new(
                Exit::Load,
                format!(
                    "--certificate: no certificate for {}: {why}",
                    spec.system.display()
                ),
            )
        })?;
        metrics.push(certificate);
    }
    let plan = Plan::new(&system, spec, baseline, metrics)?;
    let jobs = args.jobs.map(|j| j as usize).unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let warnings = args.fmu_warnings.then(|| {
        crate::FmuWarnings::new(
            false,
            "`rise-cosim gains --set ...` with the run's values (its row of the table)".to_owned(),
        )
    });
    let flush = || {
        if let Some(w) = &warnings {
            w.flush();
        }
    };
    let options = RunOptions {
        jobs,
        shard: args.shard,
        resume: args.resume,
        traces,
        master: Options {
            log_sink: match &warnings {
                Some(w) => crate::fmu_log_sink(false, Some(std::sync::Arc::clone(w))),
                None => cosim::fmi2::null_sink(),
            },
            isolate: if args.isolate {
                Some(crate::isolate_command()?)
            } else {
                None
            },
            interfaces: crate::interface_choice(&args.interface)?,
            tolerance: args.tolerance,
            ..Options::default()
        },
        stop: Some(std::sync::Arc::clone(&stop_flag)),
    };
    let mut line = ProgressLine::new(!args.quiet && std::io::stderr().is_terminal());
    let summary = plan
        .run(&output, &options, &mut |p| {
            flush();
            line.update(p)
        })
        .map_err(|e| match e {
            // The table (or a trace) cannot be written: exit 4, as for simulate.
            cosim::Error::Io { .. } | cosim::Error::WriteResults { .. } => {
                Failure::new(Exit::Simulation, e.to_string())
            }
            e => Failure::from(e),
        })?;
    line.clear();
    flush();
    let p = summary.progress;
    if summary.stopped {
        let sig = stop_signal.load(std::sync::atomic::Ordering::Relaxed);
        return Err(Failure {
            code: 128 + sig as u8,
            message: format!(
                "stopped by {}: {} of {} runs{} have their row in {} (every row whole; the \
                 runs in flight were abandoned); to finish the sweep: {}",
                crate::signal_name(sig),
                p.done,
                p.total,
                match options.shard {
                    Some(s) => format!(" of shard {}/{}", s.index + 1, s.count),
                    None => String::new(),
                },
                output.display(),
                resume_command(
                    &spec_path,
                    &output,
                    options.shard,
                    args.certificate,
                    args.isolate
                )
            ),
        });
    }
    if !args.quiet {
        eprintln!(
            "rise-cosim: sweep {}: {} of {} runs{} in {:.1} s on {} workers ({} ok, {} \
             refused, {} failed{}) -> {}",
            plan.spec().file.display(),
            p.done - p.resumed,
            p.total,
            match options.shard {
                Some(s) => format!(" of shard {}/{}", s.index + 1, s.count),
                None => String::new(),
            },
            summary.elapsed.as_secs_f64(),
            summary.jobs,
            p.ok,
            p.refused,
            p.failed,
            if p.resumed > 0 {
                format!("; {} kept from before", p.resumed)
            } else {
                String::new()
            },
            output.display()
        );
    }
    if p.done != p.total {
        return Err(Failure::new(
            Exit::Simulation,
            format!(
                "{} of {} runs have no row in {}",
                p.total - p.done,
                p.total,
                output.display()
            ),
        ));
    }
    Ok(())
}

/// `runs 120/1000 (12.0%), 3 failed, 1 refused, ETA 41 s` on stderr, redrawn at most
/// ten times a second, only on a terminal.
struct ProgressLine {
    enabled: bool,
    started: Instant,
    first_done: Option<u64>,
    last_draw: Option<Instant>,
}

impl ProgressLine {
    fn new(enabled: bool) -> Self {
        ProgressLine {
            enabled,
            started: Instant::now(),
            first_done: None,
            last_draw: None,
        }
    }

    fn update(&mut self, p: &Progress) {
        if !self.enabled {
            return;
        }
        let first = *self.first_done.get_or_insert(p.done);
        let now = Instant::now();
        if self
            .last_draw
            .is_some_and(|t| now.duration_since(t) < Duration::from_millis(100))
            && p.done != p.total
        {
            return;
        }
        self.last_draw = Some(now);
        let made = p.done - first;
        let elapsed = now.duration_since(self.started).as_secs_f64();
        let eta = if made > 0 {
            format!(
                "ETA {:.0} s",
                elapsed / made as f64 * (p.total - p.done) as f64
            )
        } else {
            "ETA -".to_owned()
        };
        eprint!(
            "\rruns {}/{} ({:.1}%), {} failed, {} refused, {eta}   ",
            p.done,
            p.total,
            100.0 * p.done as f64 / p.total.max(1) as f64,
            p.failed,
            p.refused
        );
    }

    fn clear(&mut self) {
        if self.last_draw.is_some() {
            eprint!("\r{}\r", " ".repeat(79));
        }
    }
}
