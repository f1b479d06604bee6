//! `rise-cosim`: run FMI 2.0 and 3.0 FMUs (Co-Simulation and Model Exchange) and SSP 1.0 and
//! 2.0 systems from the command line.
//!
//! Exit codes: 0 success; 2 usage errors (a command line that cannot be parsed, or a value
//! on it that no system could accept: `--step -1e-3`, `--stop-time` before the start time,
//! a sweep onto an existing table); 3 load and validation errors (missing or broken file,
//! bad XML, unknown instance, variable or scenario, a value the system refuses); 4
//! simulation failures (an FMI call returned fmi2Discard, fmi2Error or fmi2Fatal, an FMU
//! crashed or called exit() inside an FMI call, or the results could not be written during
//! the run); 130 / 143 a run stopped by SIGINT / SIGTERM. An FMU that ends the simulation
//! itself (fmi2Discard with fmi2Terminated = true) ends the run normally: exit 0, with a note.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand, ValueEnum};

use cosim::master::{Algorithm, Experiment, Master, Options};
use cosim::results::{CsvWriter, Shortest};
use cosim::system::System;
use cosim::{Error, ErrorKind};
use model_description::{Causality, ModelDescription, ScalarVariable, TypeKind, VariableKind};
use rise_cosim::scenarios::{self, SCENARIOS};
use rise_cosim::settings;

mod sweep_cmd;

/// `println!` that ends the program quietly when stdout is closed (`rise-cosim info X | head`)
/// instead of panicking on the broken pipe; any other write error is reported.
macro_rules! outln {
    () => { out!("\n") };
    ($($arg:tt)*) => { out!("{}\n", format_args!($($arg)*)) };
}

/// `print!` with the same handling of a closed stdout as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = write!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("rise-cosim: error: cannot write to stdout: {e}");
            std::process::exit(1);
        }
    }};
}

mod tune_cmd;

/// `--max-rows` by default: 10^7 rows (the paper's runs have 20 001).
const DEFAULT_MAX_ROWS: u64 = 10_000_000;

const ABOUT: &str =
    "Co-simulation master for FMI 2.0 and 3.0 FMUs (Co-Simulation, Model Exchange) and SSP systems";

const LONG_ABOUT: &str = "\
Co-simulation master for FMI 2.0 and 3.0 FMUs (Co-Simulation and Model Exchange) and SSP 1.0
and 2.0 systems.

A SYSTEM is an SSP archive (.ssp), a bare system structure description (.ssd, component
sources relative to it) or a single FMU (.fmu). A single FMU is a system of one component
whose instance name is the FMU's modelName (see `rise-cosim info FMU`).

Exit codes: 0 ok, 2 usage error (the command line cannot be parsed, or holds a value no
system could accept: --step -1e-3, --stop-time before the start time, a sweep onto an
existing table), 3 load or validation error (file, XML, unknown instance, variable or
scenario, a value the system refuses, a run over --max-rows or the free disk space), 4
simulation failure (an FMU returned fmi2Discard, fmi2Error or fmi2Fatal, crashed with a
signal or called exit() inside an FMI call, or the CSV could not be written; every complete
row computed before it is kept in the CSV, and stderr says how many), 130 / 143 `simulate`
stopped by SIGINT (Ctrl-C) / SIGTERM at a communication point: every instance terminated,
the complete rows kept (a second Ctrl-C ends at once); for `sweep`, no new run starts,
the runs in flight are abandoned and every finished row is kept (see `sweep --help`). An
FMU that ends the simulation
itself (fmi2Discard with fmi2Terminated = true, as the Reference FMU Stair does) ends the
run normally at its last successful time: exit 0, with a note on stderr.";

#[derive(Parser, Debug)]
#[command(name = "rise-cosim", version, about = ABOUT, long_about = LONG_ABOUT)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum AlgorithmArg {
    /// Values flow in dependency order (ModelStructure feedthrough): a component with
    /// direct feedthrough sees its inputs' current values in the same step
    GaussSeidel,
    /// All outputs are read, then all inputs set (libcosim's scheme): one-step delay
    /// through feedthrough
    Jacobi,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Co-simulate a system with a fixed communication step and write a CSV.
    ///
    /// Communication points are t_k = t0 + k*h (never accumulated); the last point is
    /// exactly the stop time (if stop - start is not a multiple of h, the last step is
    /// shorter). The CSV has a header `time,instance.variable,...` and one row per
    /// communication point, t0 included; numbers are printed with full round-trip
    /// precision. Default columns: every input and output of every component (components
    /// in system order, variables in modelDescription order).
    ///
    /// Parameter values are applied before initialisation in this order, later ones
    /// overriding earlier ones: SSP parameter bindings, then --scenario, then --set.
    Simulate {
        /// The system: .ssp, .ssd or .fmu.
        system: PathBuf,
        /// Stop time in s [default: the scenario's, else the SSD's DefaultExperiment, else
        /// the first FMU's, else 1].
        #[arg(long, value_name = "T", allow_negative_numbers = true, value_parser = finite)]
        stop_time: Option<f64>,
        /// Communication step in s [default: the scenario's, else the first FMU's
        /// DefaultExperiment stepSize, else 1e-3].
        #[arg(long, value_name = "H", allow_negative_numbers = true, value_parser = positive)]
        step: Option<f64>,
        /// Start time in s [default: the scenario's, else the DefaultExperiment's, else 0].
        #[arg(long, value_name = "T0", allow_negative_numbers = true, value_parser = finite)]
        start_time: Option<f64>,
        /// Output CSV [default: SYSTEM's file stem + `.csv` in the current folder, or
        /// `<stem>-<scenario>.csv` with --scenario].
        #[arg(long, short, value_name = "OUT.csv")]
        output: Option<PathBuf>,
        /// Set a variable before initialisation: `instance.variable=value`. Values are
        /// numbers, true/false (Boolean), or item names (Enumeration, e.g.
        /// controller.law=SlidingMode). Repeatable; overrides the scenario and the SSD.
        #[arg(long = "set", value_name = "INSTANCE.VARIABLE=VALUE")]
        set: Vec<String>,
        /// Apply an SSP parameter set (`.ssv`, e.g. written by `rise-cosim tune --ssv`) to
        /// one instance: `instance=FILE.ssv`. Repeatable; overrides the scenario and the
        /// SSD, and is overridden by --set.
        #[arg(long = "parameters", value_name = "INSTANCE=FILE.ssv")]
        parameters: Vec<String>,
        /// Apply one of the paper's scenarios (see `rise-cosim scenarios`): its settings
        /// and its experiment (0..20 s, 1 ms), which --start-time/--stop-time/--step
        /// override.
        #[arg(long, value_name = "NAME")]
        scenario: Option<String>,
        /// Data flow at each communication point.
        #[arg(long, value_enum, default_value = "gauss-seidel")]
        algorithm: AlgorithmArg,
        /// Record only these columns (comma-separated instance.variable names, in this
        /// order) instead of every input and output.
        #[arg(long, value_name = "A,B,...", value_delimiter = ',')]
        columns: Option<Vec<String>>,
        /// Print every FMI call the master makes, with its values, on stderr.
        #[arg(long)]
        log_fmi_calls: bool,
        /// Instantiate the FMUs with loggingOn = true (their debug messages on stderr).
        #[arg(long)]
        fmu_logging: bool,
        /// Do not print the FMUs' warnings (messages at status fmi2Warning, e.g. the
        /// controller's "no stability guarantee for these gains"), which are printed on
        /// stderr by default, each distinct one once; the controller's certificate
        /// warnings as one short line naming the violated conditions and their margins
        /// (`rise-cosim gains` prints them in full).
        #[arg(long, conflicts_with = "full_warnings")]
        no_fmu_warnings: bool,
        /// Print the FMUs' warnings as they wrote them (the certificate's in full, one line
        /// per condition) instead of condensed.
        #[arg(long)]
        full_warnings: bool,
        /// No progress bar and no summary line.
        #[arg(long, short)]
        quiet: bool,
        /// Run each FMU instance in a worker process of its own (for FMUs not written
        /// here): an FMU that crashes (segfault, abort, exit) fails the run with exit 4
        /// and a message naming the instance, the FMI call, the time and the signal, and
        /// the rows before it stay in the CSV. Each step then costs socket round trips to
        /// the workers: the measured cost is in docs/benchmarks.md, section `--isolate`.
        #[arg(long)]
        isolate: bool,
        /// The FMI interface of the FMUs that offer both: `cs` (Co-Simulation) or `me`
        /// (Model Exchange: the master integrates the FMU with adaptive Dormand-Prince 5(4)
        /// and handles its time, state and step events), for every component or, as
        /// INSTANCE=cs|me, for one (repeatable; the per-instance form wins). [default:
        /// Co-Simulation where offered, Model Exchange for an FMU that offers only that]
        #[arg(long, value_name = "cs|me|INSTANCE=cs|me")]
        interface: Vec<String>,
        /// The tolerance passed to every FMU's fmi2SetupExperiment, and rtol = atol of the
        /// integrator of Model Exchange components [default: each FMU's
        /// DefaultExperiment tolerance; for Model Exchange without one, 1e-6]
        #[arg(long, value_name = "TOL", value_parser = positive)]
        tolerance: Option<f64>,
        /// Input time series (fmpy's and fmusim's convention): a CSV file with a `time`
        /// column, then one column per input (`instance.variable`, or `variable` for a
        /// single FMU). Continuous Real inputs are interpolated linearly, discrete Real,
        /// Integer and Boolean ones held; the values are set in Initialization Mode and
        /// before every step.
        #[arg(long, value_name = "in.csv")]
        input: Option<PathBuf>,
        /// Refuse a run of more rows (communication points) than this, before anything is
        /// written; 0: no limit. A run whose CSV would not fit in the free space of the
        /// output's folder is refused too.
        #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_ROWS)]
        max_rows: u64,
    },
    /// Describe an FMU (variables with causality, variability, type, unit, start and
    /// feedthrough; capabilities; default experiment) or a system (components,
    /// connections, parameter bindings, evaluation order, then each FMU).
    Info {
        /// A .fmu, .ssp or .ssd file.
        file: PathBuf,
    },
    /// List the scenarios (the paper's four, arm-tracking, chain6-rise), their systems and settings.
    Scenarios,
    /// Show the extraction cache (each archive is extracted once per content into it and
    /// reused by later runs): its folder, entries and size, and the archive each entry was
    /// extracted from (path, size, modification time). Set COSIM_CACHE_DIR to move it, or
    /// to the empty string to extract into temporary folders instead.
    Cache {
        /// Remove every cached extraction.
        #[arg(long)]
        clear: bool,
    },
    /// The stability certificate of the paper's Proposition 1 for the plant, gains,
    /// reference and disturbance (defaults: the FMUs' defaults): k_g1, k_g2 over a box,
    /// the bounds (48)-(49) beside the true maxima, every condition with its margin, the
    /// verdict, the smallest K_rho and the certified region; last, the controller's cert_*
    /// parameters for this plant as `--set controller.cert_...=value` lines, which make the
    /// controller FMU's own certificate check this plant when passed to simulate.
    Gains {
        /// `plant.x=value` / `controller.y=value`, as for simulate (repeatable).
        #[arg(long = "set", value_name = "INSTANCE.VARIABLE=VALUE")]
        set: Vec<String>,
        /// Start from one of the paper's scenarios' settings.
        #[arg(long, value_name = "NAME")]
        scenario: Option<String>,
        /// Take k_g1, k_g2 over |q_i| <= R instead of the whole torus.
        #[arg(long, value_name = "R")]
        q_box: Option<f64>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// The plant, by modelIdentifier: PendulumPlant (the paper's, the default),
        /// PendulumChain_n<N> (N pendulums: n = 3 is PendulumPlant's certificate; N = 2..=10
        /// the class's constants lambda{M}, k_g1, k_g2 and Proposition 1's conditions for N
        /// joints with the controller's gains `controller.K1[1..N]`, ...), or TwoLinkArm (not
        /// covered by Proposition 1: its M depends on q). `plant.*` settings use that
        /// model's variable names.
        #[arg(long, value_name = "MODEL", default_value = "PendulumPlant")]
        plant: String,
    },
    /// Tune gains: by the paper's procedure (a)-(d) so that every condition holds with a
    /// relative margin, or with --optimize SPEC.toml by simulation over a sweep spec's
    /// uncertain plants (CMA-ES); prints them as --set arguments, optionally writes an .ssv.
    #[command(long_about = tune_cmd::TUNE_HELP)]
    Tune(tune_cmd::TuneArgs),
    /// Print the summary table (max |e| over the last 5 s, RMS, max |u + d|, TV(u)) of
    /// result CSVs; each file's stem names its scenario.
    Report {
        /// Result CSV files written by `simulate`.
        #[arg(required = true)]
        csv: Vec<PathBuf>,
        /// Also draw `<stem>.png` beside each CSV.
        #[arg(long)]
        plots: bool,
        /// Print the five figures of one run as a JSON object (max_abs_e_last5s, rms_e,
        /// rms_e_last5s, max_abs_u_plus_d_last5s, tv_u_per_s), as a sweep's table has them.
        #[arg(long, conflicts_with = "plots")]
        json: bool,
    },
    /// Run a system many times (a grid, Monte Carlo draws, or both) from a TOML spec into
    /// a table of one row per run; `sweep merge` joins the tables of shards.
    #[command(long_about = sweep_cmd::SWEEP_HELP)]
    Sweep(sweep_cmd::SweepArgs),
}

/// The scenario's settings (if any) followed by the --set ones, for `gains` and `tune`.
fn certificate_settings(scenario: Option<&str>, set: &[String]) -> Result<Vec<String>, Failure> {
    let mut items = Vec::new();
    if let Some(name) = scenario {
        let s = SCENARIOS.iter().find(|s| s.name == name).ok_or_else(|| {
            Failure::new(
                Exit::Load,
                format!("unknown scenario `{name}` (see `rise-cosim scenarios`)"),
            )
        })?;
        items.extend(s.settings.iter().map(|x| x.to_string()));
    }
    items.extend(set.iter().cloned());
    Ok(items)
}

/// A finite number (clap rejects anything else as a usage error, exit code 2).
fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("`{text}` is not a finite number")),
    }
}

/// A finite number > 0 (a step size).
fn positive(text: &str) -> Result<f64, String> {
    match finite(text)? {
        x if x > 0.0 => Ok(x),
        _ => Err(format!("`{text}` is not positive")),
    }
}

/// An error with its exit code.
struct Failure {
    code: u8,
    message: String,
}

/// The exit codes, as `--help` documents them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Exit {
    /// A bad command line: a value that no system could accept (a stop time before the
    /// start time, a step <= 0, a table that would be overwritten); nothing was done.
    Usage = 2,
    /// A file, setting or value that cannot be used; nothing was simulated.
    Load = 3,
    /// An FMU failed during the run (the rows before are kept), or the results could not be
    /// written.
    Simulation = 4,
}

impl From<ErrorKind> for Exit {
    fn from(kind: ErrorKind) -> Self {
        match kind {
            ErrorKind::Load => Exit::Load,
            ErrorKind::Simulation => Exit::Simulation,
        }
    }
}

impl Failure {
    fn new(exit: Exit, message: impl Into<String>) -> Self {
        Failure {
            code: exit as u8,
            message: message.into(),
        }
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::new(Exit::from(e.kind()), e.to_string())
    }
}

impl From<scenarios::UnknownScenario> for Failure {
    fn from(e: scenarios::UnknownScenario) -> Self {
        Failure::new(Exit::Load, e.to_string())
    }
}

/// The hidden subcommand that `--isolate` starts its worker processes with.
const WORKER_SUBCOMMAND: &str = "__worker";

/// `--isolate`'s worker command: this executable with the hidden subcommand.
fn isolate_command() -> Result<cosim::isolate::WorkerCommand, Failure> {
    let exe = std::env::current_exe().map_err(|e| {
        Failure::new(
            Exit::Load,
            format!("--isolate: cannot find this program's executable: {e}"),
        )
    })?;
    Ok(cosim::isolate::WorkerCommand::new(exe, [WORKER_SUBCOMMAND]))
}

fn main() -> ExitCode {
    // An `--isolate` worker serves one FMU instance and does nothing else.
    if std::env::args_os()
        .nth(1)
        .is_some_and(|a| a == WORKER_SUBCOMMAND)
    {
        return ExitCode::from(u8::try_from(cosim::isolate::worker_main()).unwrap_or(1));
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate {
            system,
            stop_time,
            step,
            start_time,
            output,
            set,
            parameters,
            scenario,
            algorithm,
            columns,
            log_fmi_calls,
            fmu_logging,
            no_fmu_warnings,
            full_warnings,
            quiet,
            isolate,
            interface,
            tolerance,
            input,
            max_rows,
        } => simulate(SimulateArgs {
            system,
            stop_time,
            step,
            start_time,
            output,
            set,
            parameters,
            scenario,
            algorithm,
            columns,
            log_fmi_calls,
            fmu_logging,
            no_fmu_warnings,
            full_warnings,
            quiet,
            isolate,
            interface,
            tolerance,
            input,
            max_rows,
        }),
        Command::Info { file } => info(&file).map_err(Failure::from),
        Command::Cache { clear } => cache(clear),
        Command::Scenarios => {
            print_scenarios();
            Ok(())
        }
        Command::Gains {
            set,
            scenario,
            q_box,
            json,
            plant,
        } => certificate_settings(scenario.as_deref(), &set).and_then(|items| {
            let items: Vec<&str> = items.iter().map(String::as_str).collect();
            plant
                .parse::<certificate::cli::PlantChoice>()
                .and_then(|plant| certificate::cli::gains_for(plant, &items, q_box, json))
                .map(|text| out!("{text}"))
                .map_err(|message| Failure::new(Exit::Load, message))
        }),
        Command::Tune(args) => tune_cmd::run(args),
        Command::Report {
            csv, json: true, ..
        } => match csv.as_slice() {
            [one] => rise_cosim::report::report_json(one)
                .map(|text| out!("{text}"))
                .map_err(|message| Failure::new(Exit::Load, message)),
            _ => Err(Failure::new(
                Exit::Load,
                "report --json takes one result CSV (the figures of one run)",
            )),
        },
        Command::Report { csv, plots, .. } => match rise_cosim::report::report(&csv, plots) {
            Ok(table) => {
                out!("{table}");
                Ok(())
            }
            Err(message) => Err(Failure::new(Exit::Load, message)),
        },
        // sweep_cmd::run installs the signal and crash handlers: an FMU crash ends the
        // sweep with exit 4 and a message naming the run, SIGINT/SIGTERM with 130/143; the
        // table keeps every finished run either way (`--resume` makes the rest).
        Command::Sweep(args) => sweep_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("rise-cosim: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// The `--interface` values, in order.
fn interface_choice(values: &[String]) -> Result<cosim::InterfaceChoice, Failure> {
    let mut choice = cosim::InterfaceChoice::default();
    for v in values {
        choice.add(v).map_err(|message| Failure {
            code: 2,
            message: format!("--interface {v}: {message}"),
        })?;
    }
    Ok(choice)
}

struct SimulateArgs {
    system: PathBuf,
    stop_time: Option<f64>,
    step: Option<f64>,
    start_time: Option<f64>,
    output: Option<PathBuf>,
    set: Vec<String>,
    parameters: Vec<String>,
    scenario: Option<String>,
    algorithm: AlgorithmArg,
    columns: Option<Vec<String>>,
    log_fmi_calls: bool,
    fmu_logging: bool,
    no_fmu_warnings: bool,
    full_warnings: bool,
    quiet: bool,
    isolate: bool,
    interface: Vec<String>,
    tolerance: Option<f64>,
    input: Option<PathBuf>,
    max_rows: u64,
}

/// The plant's name for `gains --plant`: its modelIdentifier, but the FMI 3.0
/// `PendulumChain` (structural `n`) as the chain of the `n` it runs at (`PendulumChain_n<n>`).
fn gains_plant_name(fmu: &cosim::fmu::Fmu) -> String {
    let id = fmu.model_identifier();
    if id != "PendulumChain" {
        return id.to_owned();
    }
    // Its flat `n` starts at the value it runs at (the one set, else the FMU's start).
    let n = match fmu.variable("n").map(|v| &v.kind) {
        Ok(model_description::VariableKind::Integer(v)) => v.start.filter(|&n| n > 0),
        _ => None,
    };
    n.map_or_else(|| id.to_owned(), |n| format!("PendulumChain_n{n}"))
}

/// `rise-cosim gains` with the scenario and the plant's and controller's --set values of a
/// run, quoted for a shell: where a certificate warning's details are. `plant` is the
/// modelIdentifier of the system's `plant` component: a plant `gains --plant` knows besides
/// PendulumPlant (a chain, the arm) is named with `--plant`, and the scenario only where
/// `gains` evaluates its settings (PendulumPlant, a chain of n = 2..=10; for the arm `gains`
/// says why Proposition 1 does not cover it).
fn gains_command(scenario: Option<&str>, set: &[String], plant: Option<&str>) -> String {
    let mut words = vec!["rise-cosim gains".to_owned()];
    // The plants `gains` evaluates a scenario for.
    let chain = plant
        .and_then(|p| p.strip_prefix("PendulumChain_n"))
        .and_then(|n| n.parse::<usize>().ok());
    let evaluated = match (plant, chain) {
        (Some("TwoLinkArm"), _) => false,
        (_, Some(n)) => certificate::joints::JOINTS.contains(&n),
        _ => true,
    };
    if let Some(p) = plant.filter(|p| *p == "TwoLinkArm" || chain.is_some()) {
        words.push(format!("--plant {p}"));
    }
    if let Some(s) = scenario.filter(|_| evaluated) {
        words.push(format!("--scenario {s}"));
    }
    for item in set {
        // Structural parameters size the FMUs; `gains` takes the size from `--plant`.
        let structural = ["plant.n=", "plant.n_s=", "controller.n="]
            .iter()
            .any(|p| item.starts_with(p));
        if !structural && (item.starts_with("plant.") || item.starts_with("controller.")) {
            let plain = item
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.=+,:".contains(c));
            words.push(if plain {
                format!("--set {item}")
            } else {
                format!("--set '{}'", item.replace('\'', "'\\''"))
            });
        }
    }
    format!("`{}`", words.join(" "))
}

/// SIGINT and SIGTERM set the returned flag (the master stops at the next communication
/// point) and record which signal it was; a second one ends the process at once. SIGXFSZ
/// (a file size limit) is caught, so that a write past it fails with EFBIG and is reported
/// like a full disk instead of killing the process. FMU crashes are reported (exit 4).
fn install_signal_handlers() -> (Arc<AtomicBool>, Arc<AtomicUsize>) {
    use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
    let stop = Arc::new(AtomicBool::new(false));
    let which = Arc::new(AtomicUsize::new(0));
    for sig in [SIGINT, SIGTERM] {
        let installed =
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&stop))
                .and_then(|_| {
                    signal_hook::flag::register_usize(sig, Arc::clone(&which), sig as usize)
                })
                .and_then(|_| signal_hook::flag::register(sig, Arc::clone(&stop)));
        if let Err(e) = installed {
            eprintln!("rise-cosim: warning: cannot handle signal {sig}: {e}");
        }
    }
    if let Err(e) = signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false))) {
        eprintln!("rise-cosim: warning: cannot handle SIGXFSZ: {e}");
    }
    if let Err(e) = cosim::os::install_crash_handler("rise-cosim") {
        eprintln!("rise-cosim: warning: FMU crashes will not be reported: {e}");
    }
    (stop, which)
}

/// The name of a stop signal, for the message.
fn signal_name(sig: usize) -> &'static str {
    match sig as i32 {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// Refuses a run of more than `max_rows` rows (0: no limit) or whose CSV would not fit in
/// the free space of `output`'s folder, with the estimate; nothing is written.
fn check_size(
    experiment: &Experiment,
    master: &Master,
    output: &Path,
    max_rows: u64,
) -> Result<(), Failure> {
    let rows = experiment.steps().saturating_add(1);
    let strings = master.string_columns().len() as u64;
    let numbers = master.columns().len() as u64 - strings + 1;
    // Round-trip numbers are ~18 characters (up to 24), plus the comma.
    let per_row = numbers * 20 + strings * 32;
    let bytes = rows as f64 * per_row as f64;
    let what = || {
        format!(
            "{rows} rows ({} steps of {} s from {} to {} s) of {} columns, about {:.2e} bytes",
            experiment.steps(),
            Shortest(experiment.step_size()),
            Shortest(experiment.start_time()),
            Shortest(experiment.stop_time()),
            numbers + strings,
            bytes
        )
    };
    if max_rows > 0 && rows > max_rows {
        return Err(Failure::new(
            Exit::Load,
            format!(
                "the run would write {}, more than --max-rows {max_rows} allows; use a \
                 larger --step or a shorter run, or raise the limit (--max-rows 0: none)",
                what()
            ),
        ));
    }
    let folder = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if let Ok(free) = cosim::os::available_space(folder)
        && bytes > free as f64
    {
        return Err(Failure::new(
            Exit::Load,
            format!(
                "the run would write {}, but only {:.2e} bytes are free in {}",
                what(),
                free as f64,
                folder.display()
            ),
        ));
    }
    Ok(())
}

fn simulate(a: SimulateArgs) -> Result<(), Failure> {
    // Look the scenario up before loading anything: an unknown name is a usage mistake
    // that should not wait for two FMUs to be extracted.
    let scenario = a.scenario.as_deref().map(scenarios::find).transpose()?;
    let (stop_flag, stop_signal) = install_signal_handlers();
    let system = settings::load_system(&a.system, &a.set)?;
    let bindings = settings::parameter_bindings(&system, scenario, &a.parameters, &a.set)?;
    let start = a
        .start_time
        .or(scenario.map(|s| s.start_time))
        .or(system.default_start_time())
        .unwrap_or(0.0);
    let stop = a
        .stop_time
        .or(scenario.map(|s| s.stop_time))
        .or(system.default_stop_time())
        .unwrap_or(1.0);
    let step = a
        .step
        .or(scenario.map(|s| s.step_size))
        .or(system.default_step_size())
        .unwrap_or(1e-3);
    // A bad experiment from the command line is a usage error (exit 2), as clap's own
    // refusals of a value (`--step -1e-3`) are; from the SSD or the FMU, a load error (3).
    let experiment = Experiment::new(start, stop, step).map_err(|e| {
        let flags: Vec<&str> = [
            (a.start_time.is_some(), "--start-time"),
            (a.stop_time.is_some(), "--stop-time"),
            (a.step.is_some(), "--step"),
        ]
        .into_iter()
        .filter_map(|(given, flag)| given.then_some(flag))
        .collect();
        if flags.is_empty() {
            Failure::from(e)
        } else {
            Failure::new(Exit::Usage, format!("{}: {e}", flags.join(", ")))
        }
    })?;
    let columns = match &a.columns {
        Some(names) => system.columns(names).map_err(|e| match e {
            Error::Setting { origin, message } => Error::Setting {
                origin: format!("--columns {origin}"),
                message,
            },
            e => e,
        })?,
        None => system.default_columns(),
    };
    let warnings = (!a.no_fmu_warnings).then(|| {
        FmuWarnings::new(
            a.full_warnings,
            gains_command(
                a.scenario.as_deref(),
                &a.set,
                system
                    .components()
                    .iter()
                    .find(|c| c.name == "plant")
                    .map(|c| gains_plant_name(&c.fmu))
                    .as_deref(),
            ),
        )
    });
    let options = Options {
        algorithm: match a.algorithm {
            AlgorithmArg::GaussSeidel => Algorithm::GaussSeidel,
            AlgorithmArg::Jacobi => Algorithm::Jacobi,
        },
        call_trace: a.log_fmi_calls.then(cosim::fmi2::stderr_trace),
        fmu_logging: a.fmu_logging,
        log_sink: fmu_log_sink(a.fmu_logging, warnings.clone()),
        isolate: if a.isolate {
            Some(isolate_command()?)
        } else {
            None
        },
        interfaces: interface_choice(&a.interface)?,
        tolerance: a.tolerance,
        input: match &a.input {
            Some(path) => Some(Arc::new(cosim::input::InputTable::read(path, &system)?)),
            None => None,
        },
    };
    let mut master = Master::new(&system, &columns, &options)?;
    master.set_stop_flag(Some(Arc::clone(&stop_flag)));
    if let Some(cycle) = master.algebraic_loop() {
        eprintln!(
            "rise-cosim: note: algebraic loop {} is broken by the Jacobi one-step delay",
            cycle.join(" → ")
        );
    }
    let output = a
        .output
        .unwrap_or_else(|| default_output(&a.system, a.scenario.as_deref()));
    check_size(&experiment, &master, &output, a.max_rows)?;
    let mut sink =
        CsvWriter::create_with_strings(&output, master.columns(), master.string_columns())?;
    let show_progress = !a.quiet && !a.log_fmi_calls && std::io::stderr().is_terminal();
    let mut bar = Progress::new(show_progress, experiment);
    let flush = || {
        if let Some(w) = &warnings {
            w.flush();
        }
    };
    let result = master.run(&experiment, &bindings, &mut sink, &mut |k, n| {
        flush();
        bar.update(k, n)
    });
    bar.clear();
    flush();
    match result {
        Ok(report) => {
            if let Some(end) = &report.ended_by {
                let fmi3 = system.components().iter().any(|c| {
                    c.name == end.instance && c.fmu.fmi_version() == cosim::fmu::FmiVersion::Fmi3
                });
                let from = Shortest(end.step_start);
                let how = if fmi3 {
                    format!("its step from t = {from} returned terminateSimulation = true")
                } else {
                    format!(
                        "fmi2DoStep from t = {from} returned fmi2Discard with fmi2Terminated = true"
                    )
                };
                eprintln!(
                    "rise-cosim: note: instance `{}` ended the simulation at t = {} ({how}); \
                     the run stops there, before the stop time {}",
                    end.instance,
                    Shortest(end.time),
                    Shortest(experiment.stop_time())
                );
            }
            if !a.quiet {
                let last = report
                    .ended_by
                    .as_ref()
                    .map_or(experiment.stop_time(), |e| e.time);
                eprintln!(
                    "rise-cosim: {} steps of {} s from {} to {} s ({}) in {:.3} s; {} rows \
                     written to {}",
                    report.steps,
                    Shortest(experiment.step_size()),
                    Shortest(experiment.start_time()),
                    Shortest(last),
                    options.algorithm,
                    report.elapsed.as_secs_f64(),
                    report.rows,
                    output.display()
                );
            }
            Ok(())
        }
        Err(Error::Stopped { time }) => {
            let sig = stop_signal.load(Ordering::Relaxed);
            Err(Failure {
                code: 128 + sig as u8,
                message: format!(
                    "stopped by {} at t = {}: every instance was terminated; {}",
                    signal_name(sig),
                    Shortest(time),
                    sink.summary()
                ),
            })
        }
        Err(e) => {
            let mut f = Failure::from(e);
            f.message
                .push_str(&format!("\nrise-cosim: {}", sink.summary()));
            Err(f)
        }
    }
}

/// Where the FMUs' messages go: problems (fmi2Discard, fmi2Error, fmi2Fatal) always;
/// warnings to `warnings` (none: dropped), so that a run without its guarantee says so
/// without being asked; debug messages (fmi2OK) only with `debug` (--fmu-logging).
fn fmu_log_sink(debug: bool, warnings: Option<Arc<FmuWarnings>>) -> cosim::LogSink {
    use cosim::{LogRecord, Status};
    std::sync::Arc::new(move |r: &LogRecord<'_>| match r.status {
        Status::Ok | Status::Pending => {
            if debug {
                eprintln!("[{}] {}: {}", r.instance_name, r.category, r.message);
            }
        }
        Status::Warning => {
            if let Some(w) = &warnings {
                w.warn(r.instance_name, r.message);
            }
        }
        _ => eprintln!(
            "[{}] {} ({}): {}",
            r.instance_name, r.category, r.status, r.message
        ),
    })
}

/// The FMUs' warnings on stderr, as `rise-cosim: warning: [instance] ...` lines: each
/// distinct message once per process. The controller's certificate warnings (one ~330
/// characters long message per violated condition of Proposition 1) are condensed into one
/// line per instance naming the conditions and their margins and pointing to `rise-cosim
/// gains`, which prints them in full; `full` prints every message as the FMU wrote it.
/// Certificate lines wait for [`FmuWarnings::flush`] (the next communication point, or the
/// end of the run), so that the conditions of one check share a line.
struct FmuWarnings {
    full: bool,
    /// Where the details are, e.g. "`rise-cosim gains --scenario fig2-rise`".
    details: String,
    pending: AtomicBool,
    state: std::sync::Mutex<WarningState>,
}

#[derive(Default)]
struct WarningState {
    seen: std::collections::HashSet<(String, String)>,
    /// (instance, condition, margin) of certificate warnings not printed yet.
    certificate: Vec<(String, String, f64)>,
}

/// Condition `(44)` and its margin in a certificate warning of the controller FMU
/// (`Stability certificate (Proposition 1; ...): condition (44) ... margin = -5800.201679. ...`).
fn certificate_condition(message: &str) -> Option<(String, f64)> {
    let rest = message.strip_prefix("Stability certificate (Proposition 1")?;
    let at = rest.find("): condition (")? + "): condition (".len();
    let id = &rest[at..at + rest[at..].find(')')?];
    let margin = rest[at..].split("margin = ").nth(1)?;
    let number: String = margin
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '-' | '+' | '.' | 'e' | 'E'))
        .collect();
    let margin: f64 = number.trim_end_matches('.').parse().ok()?;
    Some((format!("({id})"), margin))
}

/// A margin with three significant digits, as the condensed line shows it.
fn short_margin(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() || a == 0.0 {
        format!("{x}")
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.2e}")
    }
}

impl FmuWarnings {
    fn new(full: bool, details: String) -> Arc<FmuWarnings> {
        Arc::new(FmuWarnings {
            full,
            details,
            pending: AtomicBool::new(false),
            state: std::sync::Mutex::new(WarningState::default()),
        })
    }

    fn warn(&self, instance: &str, message: &str) {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if !state.seen.insert((instance.to_owned(), message.to_owned())) {
            return;
        }
        if !self.full
            && let Some((condition, margin)) = certificate_condition(message)
        {
            state
                .certificate
                .push((instance.to_owned(), condition, margin));
            self.pending.store(true, Ordering::Release);
            return;
        }
        let line: String = message
            .chars()
            .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
            .collect();
        eprintln!("rise-cosim: warning: [{instance}] {line}");
    }

    /// Prints the certificate warnings gathered since the last flush, one line per instance
    /// (a new line when a condition comes again, from another run). Cheap when there are none.
    fn flush(&self) {
        if !self.pending.swap(false, Ordering::AcqRel) {
            return;
        }
        let pending = {
            let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
            std::mem::take(&mut state.certificate)
        };
        let mut lines: Vec<(String, Vec<(String, f64)>)> = Vec::new();
        for (instance, condition, margin) in pending {
            match lines
                .iter_mut()
                .rev()
                .find(|(i, _)| *i == instance)
                .filter(|(_, c)| !c.iter().any(|(id, _)| *id == condition))
            {
                Some((_, conditions)) => conditions.push((condition, margin)),
                None => lines.push((instance, vec![(condition, margin)])),
            }
        }
        for (instance, conditions) in lines {
            let (ids, margins): (Vec<String>, Vec<String>) = conditions
                .iter()
                .map(|(id, m)| (id.clone(), short_margin(*m)))
                .unzip();
            let plural = if ids.len() == 1 { "" } else { "s" };
            eprintln!(
                "rise-cosim: warning: [{instance}] the gains violate Proposition 1's \
                 condition{plural} {} (margin{plural} {}): no guarantee of global asymptotic \
                 tracking; {} for the details",
                ids.join(", "),
                margins.join(", "),
                self.details
            );
        }
    }
}

fn default_output(system: &Path, scenario: Option<&str>) -> PathBuf {
    let stem = system
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "results".to_owned());
    match scenario {
        Some(s) => PathBuf::from(format!("{stem}-{s}.csv")),
        None => PathBuf::from(format!("{stem}.csv")),
    }
}

/// A progress bar on stderr, drawn only when stderr is a terminal and the run has taken
/// more than a second (short runs should not flicker).
struct Progress {
    enabled: bool,
    started: Instant,
    last_draw: Option<Instant>,
    experiment: Experiment,
}

impl Progress {
    fn new(enabled: bool, experiment: Experiment) -> Self {
        Progress {
            enabled,
            started: Instant::now(),
            last_draw: None,
            experiment,
        }
    }

    fn update(&mut self, k: u64, n: u64) {
        if !self.enabled || n == 0 {
            return;
        }
        let now = Instant::now();
        if now.duration_since(self.started) < Duration::from_secs(1) {
            return;
        }
        if self
            .last_draw
            .is_some_and(|t| now.duration_since(t) < Duration::from_millis(100))
        {
            return;
        }
        self.last_draw = Some(now);
        let fraction = k as f64 / n as f64;
        const WIDTH: usize = 40;
        let filled = ((fraction * WIDTH as f64) as usize).min(WIDTH);
        let elapsed = now.duration_since(self.started).as_secs_f64();
        let remaining = if fraction > 0.0 {
            elapsed * (1.0 - fraction) / fraction
        } else {
            0.0
        };
        eprint!(
            "\r[{}{}] {:5.1}%  t = {} / {} s  ETA {:.0} s ",
            "#".repeat(filled),
            " ".repeat(WIDTH - filled),
            100.0 * fraction,
            Shortest(millis(self.experiment.time(k))),
            Shortest(self.experiment.stop_time()),
            remaining
        );
    }

    fn clear(&mut self) {
        if self.last_draw.is_some() {
            eprint!("\r{}\r", " ".repeat(80));
        }
    }
}

/// `t` rounded to the millisecond (for the progress bar; huge times as they are).
fn millis(t: f64) -> f64 {
    if t.abs() < 1e12 {
        (t * 1e3).round() / 1e3
    } else {
        t
    }
}

fn print_scenarios() {
    outln!(
        "The paper's experiments (design contract §4) and design §10's; use with --scenario NAME \
         on the system named (target/fmu/)."
    );
    outln!("Settings are applied after SSP bindings and before --set.\n");
    for s in &SCENARIOS {
        outln!(
            "{}  (t = {} .. {} s, step {} s)",
            s.name,
            s.start_time,
            s.stop_time,
            s.step_size
        );
        outln!("    {}", s.description);
        outln!("    system: {}", s.system);
        for setting in s.settings {
            outln!("    {setting}");
        }
        outln!();
    }
}

// ----- info -------------------------------------------------------------------------------

fn info(file: &Path) -> Result<(), Error> {
    let is_fmu = file
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("fmu"));
    if is_fmu {
        let md = cosim::fmu::read_model_description(file)?;
        out!("{}", describe_fmu(&md, file, ""));
        return Ok(());
    }
    let system = System::load(file)?;
    outln!("System `{}` ({})", system.name(), file.display());
    outln!(
        "  DefaultExperiment: startTime={} stopTime={}",
        opt(system.default_start_time()),
        opt(system.default_stop_time())
    );
    outln!("  Components ({}):", system.components().len());
    let name_width = system
        .components()
        .iter()
        .map(|c| c.name.chars().count())
        .max()
        .unwrap_or(0);
    let model_width = system
        .components()
        .iter()
        .map(|c| c.model().model_name.chars().count())
        .max()
        .unwrap_or(0);
    for c in system.components() {
        outln!(
            "    {:name_width$}  {:model_width$}  {}",
            c.name,
            c.model().model_name,
            c.source.display()
        );
    }
    outln!("  Connections ({}):", system.connections().len());
    for c in system.connections() {
        outln!(
            "    {} → {}",
            system.variable_name(c.start),
            system.variable_name(c.end)
        );
    }
    outln!("  Parameter bindings ({}):", system.bindings().len());
    for b in system.bindings() {
        outln!(
            "    {} = {}  ({})",
            system.variable_name(b.target),
            b.value,
            b.origin
        );
    }
    match cosim::master::dependency_levels(&system) {
        Ok(levels) => {
            outln!("  Gauss–Seidel order (level: connection):");
            let mut order: Vec<(usize, usize)> = levels
                .iter()
                .copied()
                .enumerate()
                .map(|(i, l)| (l, i))
                .collect();
            order.sort();
            for (level, i) in order {
                let c = &system.connections()[i];
                outln!(
                    "    {level}: {} → {}",
                    system.variable_name(c.start),
                    system.variable_name(c.end)
                );
            }
        }
        Err(cycle) => outln!(
            "  Algebraic loop (only --algorithm jacobi can run it): {}",
            cycle.join(" → ")
        ),
    }
    for c in system.components() {
        outln!();
        outln!("Component `{}`:", c.name);
        out!("{}", describe_fmu(c.model(), &c.source, "  "));
    }
    Ok(())
}

fn cache(clear: bool) -> Result<(), Failure> {
    let Some(dir) = cosim::archive::default_cache_dir() else {
        outln!(
            "no extraction cache: COSIM_CACHE_DIR is empty, or neither XDG_CACHE_HOME nor HOME is set"
        );
        return Ok(());
    };
    let io = |e: std::io::Error| Failure::new(Exit::Load, format!("{}: {e}", dir.display()));
    if clear {
        let n = cosim::archive::clear_cache(&dir).map_err(io)?;
        outln!("removed {n} folders from {}", dir.display());
        return Ok(());
    }
    let entries = cosim::archive::cache_entries(&dir).map_err(io)?;
    let total: u64 = entries.iter().map(|(_, n)| n).sum();
    outln!(
        "{}: {} extracted archives, {:.1} MB",
        dir.display(),
        entries.len(),
        total as f64 / 1e6
    );
    for (path, size) in &entries {
        outln!("  {}  {:.1} MB", path.display(), *size as f64 / 1e6);
        match cosim::archive::source::read_cache_source(path) {
            Some(s) => {
                let mut about = Vec::new();
                if let Some(n) = s.size {
                    about.push(format!("{n} bytes"));
                }
                if let Some(t) = s.modified {
                    about.push(format!("modified {}", utc(t)));
                }
                if let Some(t) = s.extracted {
                    about.push(format!("extracted {}", utc(t)));
                }
                // An archive read inside another (an SSP's component) is there while that
                // one is.
                let gone = if s.archive.exists()
                    || cosim::archive::source::split_at_file(&s.archive).is_some()
                {
                    ""
                } else {
                    " (no longer there)"
                };
                outln!(
                    "    from {}{gone}{}",
                    s.archive.display(),
                    if about.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", about.join(", "))
                    }
                );
            }
            None => outln!("    from an unknown archive (extracted before origins were recorded)"),
        }
    }
    Ok(())
}

/// Seconds since the Unix epoch as `YYYY-MM-DD HH:MM:SS UTC` (the proleptic Gregorian
/// calendar, Howard Hinnant's days-to-civil algorithm).
fn utc(seconds: u64) -> String {
    let days = (seconds / 86_400) as i64;
    let rest = seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    )
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_owned(), |v| v.to_string())
}

fn unit_of(md: &ModelDescription, v: &ScalarVariable) -> String {
    match &v.kind {
        VariableKind::Real(r) => r
            .unit
            .clone()
            .or_else(|| {
                let t = md.simple_type(r.declared_type.as_deref()?)?;
                match &t.kind {
                    TypeKind::Real(rt) => rt.unit.clone(),
                    _ => None,
                }
            })
            .unwrap_or_default(),
        _ => String::new(),
    }
}

fn start_of(md: &ModelDescription, v: &ScalarVariable) -> String {
    let text = v.kind.start_text().unwrap_or_default();
    if let VariableKind::Enumeration(e) = &v.kind
        && let (Some(start), Some(t)) = (e.start, md.simple_type(&e.declared_type))
        && let TypeKind::Enumeration(en) = &t.kind
        && let Some(item) = en.items.iter().find(|i| i.value == start)
    {
        return format!("{start} ({})", item.name);
    }
    text
}

fn type_of(md: &ModelDescription, v: &ScalarVariable) -> String {
    match &v.kind {
        VariableKind::Enumeration(e) => {
            let items = md
                .simple_type(&e.declared_type)
                .and_then(|t| match &t.kind {
                    TypeKind::Enumeration(en) => Some(
                        en.items
                            .iter()
                            .map(|i| i.name.as_str())
                            .collect::<Vec<_>>()
                            .join("|"),
                    ),
                    _ => None,
                });
            match items {
                Some(items) => format!("Enumeration {} ({items})", e.declared_type),
                None => format!("Enumeration {}", e.declared_type),
            }
        }
        k => k.type_name().to_owned(),
    }
}

fn feedthrough_of(md: &ModelDescription, index: usize) -> String {
    let listed = md
        .model_structure
        .outputs
        .iter()
        .any(|u| usize::try_from(u.index).ok() == Some(index + 1));
    if !listed {
        return String::new();
    }
    match cosim::order::declared_dependencies(md, index) {
        None => "all inputs".to_owned(),
        Some(d) if d.is_empty() => "none".to_owned(),
        Some(d) => d
            .iter()
            .map(|&i| md.model_variables[i].name.clone())
            .collect::<Vec<_>>()
            .join(" "),
    }
}

/// An FMI 2.0 capability flag of an imported FMI 3.0 description in FMI 3.0's name and
/// sense; `None` for the flags FMI 3.0 does not have.
fn fmi3_flag(name: &str, value: bool) -> Option<(&'static str, bool)> {
    Some(match name {
        "needsExecutionTool" => ("needsExecutionTool", value),
        "canHandleVariableCommunicationStepSize" => {
            ("canHandleVariableCommunicationStepSize", value)
        }
        "canBeInstantiatedOnlyOncePerProcess" => ("canBeInstantiatedOnlyOncePerProcess", value),
        "canGetAndSetFMUstate" => ("canGetAndSetFMUState", value),
        "canSerializeFMUstate" => ("canSerializeFMUState", value),
        "completedIntegratorStepNotNeeded" => ("needsCompletedIntegratorStep", !value),
        _ => return None,
    })
}

fn describe_fmu(md: &ModelDescription, file: &Path, indent: &str) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(out, "{indent}FMU {}", file.display());
    let _ = writeln!(out, "{indent}  modelName: {}", md.model_name);
    // An FMI 3.0 description comes as rise-cosim imports it (cosim::flat): one scalar per
    // array element; only the flags FMI 3.0 has are shown, in its spelling.
    let v3 = md.fmi_version.trim().starts_with("3.");
    let _ = writeln!(out, "{indent}  fmiVersion: {}", md.fmi_version);
    if v3 {
        let _ = writeln!(out, "{indent}  instantiationToken: {}", md.guid);
        let _ = writeln!(
            out,
            "{indent}  (FMI 3.0, as imported: one variable per array element, q[1], q[2], ...)"
        );
    } else {
        let _ = writeln!(out, "{indent}  guid: {}", md.guid);
    }
    if let Some(d) = &md.description {
        let _ = writeln!(out, "{indent}  description: {d}");
    }
    if let Some(g) = &md.generation_tool {
        let _ = writeln!(out, "{indent}  generationTool: {g}");
    }
    match &md.co_simulation {
        Some(cs) => {
            let _ = writeln!(
                out,
                "{indent}  CoSimulation: modelIdentifier={}",
                cs.model_identifier
            );
            let flags = [
                ("needsExecutionTool", cs.needs_execution_tool),
                (
                    "canHandleVariableCommunicationStepSize",
                    cs.can_handle_variable_communication_step_size,
                ),
                ("canInterpolateInputs", cs.can_interpolate_inputs),
                ("canRunAsynchronuously", cs.can_run_asynchronuously),
                (
                    "canBeInstantiatedOnlyOncePerProcess",
                    cs.can_be_instantiated_only_once_per_process,
                ),
                (
                    "canNotUseMemoryManagementFunctions",
                    cs.can_not_use_memory_management_functions,
                ),
                ("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state),
                ("canSerializeFMUstate", cs.can_serialize_fmu_state),
                (
                    "providesDirectionalDerivative",
                    cs.provides_directional_derivative,
                ),
            ];
            for (name, value) in flags {
                match (v3, fmi3_flag(name, value)) {
                    (false, _) => {
                        let _ = writeln!(out, "{indent}    {name}: {value}");
                    }
                    (true, Some((name, value))) => {
                        let _ = writeln!(out, "{indent}    {name}: {value}");
                    }
                    (true, None) => {}
                }
            }
            if !v3 {
                let _ = writeln!(
                    out,
                    "{indent}    maxOutputDerivativeOrder: {}",
                    cs.max_output_derivative_order
                );
            }
        }
        None => {
            let _ = writeln!(out, "{indent}  (no CoSimulation)");
        }
    }
    if let Some(me) = &md.model_exchange {
        let _ = writeln!(
            out,
            "{indent}  ModelExchange: modelIdentifier={} (run with --interface me, or by \
             default when it is the only interface)",
            me.model_identifier
        );
        let flags = [
            ("needsExecutionTool", me.needs_execution_tool),
            (
                "completedIntegratorStepNotNeeded",
                me.completed_integrator_step_not_needed,
            ),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                me.can_be_instantiated_only_once_per_process,
            ),
            (
                "canNotUseMemoryManagementFunctions",
                me.can_not_use_memory_management_functions,
            ),
            ("canGetAndSetFMUstate", me.can_get_and_set_fmu_state),
            ("canSerializeFMUstate", me.can_serialize_fmu_state),
            (
                "providesDirectionalDerivative",
                me.provides_directional_derivative,
            ),
        ];
        for (name, value) in flags {
            match (v3, fmi3_flag(name, value)) {
                (false, _) => {
                    let _ = writeln!(out, "{indent}    {name}: {value}");
                }
                (true, Some((name, value))) => {
                    let _ = writeln!(out, "{indent}    {name}: {value}");
                }
                (true, None) => {}
            }
        }
        let _ = writeln!(
            out,
            "{indent}    numberOfEventIndicators: {}",
            md.number_of_event_indicators.unwrap_or(0)
        );
    }
    if let Some(d) = &md.default_experiment {
        let _ = writeln!(
            out,
            "{indent}  DefaultExperiment: startTime={} stopTime={} tolerance={} stepSize={}",
            opt(d.start_time),
            opt(d.stop_time),
            opt(d.tolerance),
            opt(d.step_size)
        );
    } else {
        let _ = writeln!(out, "{indent}  DefaultExperiment: none");
    }
    let header = [
        "name",
        "causality",
        "variability",
        "type",
        "unit",
        "start",
        "depends on (outputs)",
    ];
    let mut rows: Vec<[String; 7]> = Vec::new();
    for (i, v) in md.model_variables.iter().enumerate() {
        rows.push([
            v.name.clone(),
            v.causality.to_string(),
            v.variability.to_string(),
            type_of(md, v),
            unit_of(md, v),
            start_of(md, v),
            if v.causality == Causality::Output {
                feedthrough_of(md, i)
            } else {
                String::new()
            },
        ]);
    }
    let mut widths = header.map(str::len);
    for r in &rows {
        for (w, c) in widths.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let _ = writeln!(out, "{indent}  Variables ({}):", rows.len());
    let line = |cells: &[&str]| {
        let mut s = format!("{indent}    ");
        for (j, c) in cells.iter().enumerate() {
            if j + 1 == cells.len() {
                s.push_str(c);
            } else {
                s.push_str(c);
                s.push_str(&" ".repeat(widths[j] - c.chars().count() + 2));
            }
        }
        s.trim_end().to_owned()
    };
    let _ = writeln!(out, "{}", line(&header));
    for r in &rows {
        let cells: Vec<&str> = r.iter().map(String::as_str).collect();
        let _ = writeln!(out, "{}", line(&cells));
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_dates() {
        assert_eq!(super::utc(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(super::utc(951_782_400), "2000-02-29 00:00:00 UTC");
        assert_eq!(super::utc(1_798_761_599), "2026-12-31 23:59:59 UTC");
        assert_eq!(super::utc(4_107_546_123), "2100-03-01 01:02:03 UTC");
    }
}
