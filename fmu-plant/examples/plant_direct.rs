//! Runs the pendulum plant's pure model directly, without FMI, for comparison with the FMU
//! (tests/python/test_plant_fmpy.py runs `fmpy.simulate_fmu` on PendulumPlant.fmu and this
//! example on the same input, and compares the trajectories).
//!
//! ```text
//! cargo run --release -p fmu-plant --example plant_direct -- \
//!     --input INPUT.csv --step H --stop-time T [--tolerance TOL]
//! ```
//!
//! INPUT.csv has the header `time,u[1],u[2],u[3],d_ext[1],d_ext[2],d_ext[3]` and one row per
//! communication point `t_k = k·H` (k = 0, 1, ...): the inputs held over `[t_k, t_k+1]`. The
//! communication points and step sizes are computed as fmpy computes them (`t_k = k·H`,
//! `h_k = t_k+1 − t_k`), so that both runs take bit-identical steps.
//!
//! Prints CSV on stdout: `time,q[1..3],qdot[1..3],d[1..3]`, one row per communication point
//! including t = 0, every number in shortest round-trip form. Like an FMU output read after
//! fmi2DoStep and before the next inputs are set, `d` at t_k+1 is `d(t_k+1, d_ext_k)`, and at t = 0
//! it is `d(0, d_ext_0)`. Default parameters and disturbance (`PlantParams::default()`,
//! `Disturbance::default()`), q0 = (0.6, 0.4, −0.2), qdot0 = 0, as the FMU's start values.

use fmu_plant::Plant;
use fmu_plant::physics::{Disturbance, PlantParams};
use std::fmt::Write as _;
use std::process::ExitCode;

const Q0: [f64; 3] = [0.6, 0.4, -0.2];
const QDOT0: [f64; 3] = [0.0, 0.0, 0.0];

struct Args {
    input: String,
    step: f64,
    stop_time: f64,
    tolerance: f64,
}

fn usage() -> String {
    "usage: plant_direct --input INPUT.csv --step H --stop-time T [--tolerance TOL]".to_string()
}

fn parse_args() -> Result<Args, String> {
    let mut input = None;
    let mut step = None;
    let mut stop_time = None;
    let mut tolerance = 1e-10;
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || {
            args.next()
                .ok_or_else(|| format!("{flag} needs a value\n{}", usage()))
        };
        let number = |text: String| {
            text.parse::<f64>()
                .map_err(|e| format!("{flag}: '{text}' is not a number: {e}"))
        };
        match flag.as_str() {
            "--input" => input = Some(value()?),
            "--step" => step = Some(number(value()?)?),
            "--stop-time" => stop_time = Some(number(value()?)?),
            "--tolerance" => tolerance = number(value()?)?,
            "-h" | "--help" => return Err(usage()),
            other => return Err(format!("unknown argument '{other}'\n{}", usage())),
        }
    }
    let args = Args {
        input: input.ok_or_else(usage)?,
        step: step.ok_or_else(usage)?,
        stop_time: stop_time.ok_or_else(usage)?,
        tolerance,
    };
    if !(args.step > 0.0 && args.stop_time >= 0.0 && args.tolerance > 0.0) {
        return Err("--step and --tolerance must be positive, --stop-time non-negative".into());
    }
    Ok(args)
}

/// One row of the input file: the inputs held from `time` over the next step.
struct InputRow {
    time: f64,
    u: [f64; 3],
    d_ext: [f64; 3],
}

fn read_input(path: &str) -> Result<Vec<InputRow>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| format!("{path} is empty"))?;
    let expected = "time,u[1],u[2],u[3],d_ext[1],d_ext[2],d_ext[3]";
    if header.trim() != expected {
        return Err(format!(
            "{path}: header must be '{expected}', found '{header}'"
        ));
    }
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let values = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("{path} line {}: {e}", n + 2))?;
        if values.len() != 7 {
            return Err(format!("{path} line {}: expected 7 values", n + 2));
        }
        rows.push(InputRow {
            time: values[0],
            u: [values[1], values[2], values[3]],
            d_ext: [values[4], values[5], values[6]],
        });
    }
    Ok(rows)
}

fn push_row(out: &mut String, t: f64, q: [f64; 3], qdot: [f64; 3], d: [f64; 3]) {
    write!(out, "{t:e}").unwrap();
    for v in q.iter().chain(qdot.iter()).chain(d.iter()) {
        write!(out, ",{v:e}").unwrap();
    }
    out.push('\n');
}

fn run() -> Result<String, String> {
    let args = parse_args()?;
    let input = read_input(&args.input)?;
    // As fmpy: the last communication point is the last k·H not beyond the stop time.
    let n_steps = (args.stop_time / args.step + 1e-9).floor() as usize;
    if input.len() < n_steps + 1 {
        return Err(format!(
            "{}: {} rows, need one per communication point ({})",
            args.input,
            input.len(),
            n_steps + 1
        ));
    }

    let mut plant = Plant::new(
        PlantParams::default(),
        Disturbance::default(),
        Q0,
        QDOT0,
        args.tolerance,
    );
    let mut out = String::from("time,q[1],q[2],q[3],qdot[1],qdot[2],qdot[3],d[1],d[2],d[3]\n");
    push_row(
        &mut out,
        0.0,
        plant.q(),
        plant.qdot(),
        plant.d(0.0, &input[0].d_ext),
    );

    for (k, row) in input.iter().enumerate().take(n_steps) {
        let t = k as f64 * args.step;
        if row.time != t {
            return Err(format!(
                "{}: row {k} has time {:e}, the communication point is {t:e}",
                args.input, row.time
            ));
        }
        let t_next = (k + 1) as f64 * args.step;
        plant
            .step(t, t_next - t, &row.u, &row.d_ext)
            .map_err(|e| format!("step at t = {t}: {e}"))?;
        push_row(
            &mut out,
            t_next,
            plant.q(),
            plant.qdot(),
            plant.d(t_next, &row.d_ext),
        );
    }
    Ok(out)
}

fn main() -> ExitCode {
    match run() {
        Ok(csv) => {
            print!("{csv}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("plant_direct: {message}");
            ExitCode::FAILURE
        }
    }
}
