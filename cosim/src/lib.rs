//! `cosim`: co-simulation of FMI 2.0 and FMI 3.0 FMUs (Co-Simulation and Model Exchange) and
//! SSP 1.0 and 2.0 systems.
//!
//! A library for any FMU, knowing nothing of a particular model, of a command line or of
//! plots. From the bottom up:
//!
//! - [`archive`] extracts a zip archive (`.fmu`, `.ssp`) into a private temporary
//!   folder, refusing entries that would escape it and archives that would fill the disk;
//! - [`fmi2`] is the FMI 2.0 C API: `dlopen`, the complete function table, the logger
//!   callback, and a safe [`Instance`](fmi2::Instance) wrapper;
//! - [`fmi3`] is the FMI 3.0 C API the same way; its [`Instance`](fmi3::Instance) presents
//!   the FMU as the FMI 2.0-shaped scalars of [`flat`] (one per array element, `q[1]`, ...),
//!   so that everything above drives both versions alike;
//! - [`fmu`] ties them together: [`Fmu::open`] checks the model description, loads the
//!   binary and instantiates it;
//! - [`ssp`] and [`system`] read SSP 1.0 and 2.0 (`.ssp`, `.ssd`, `.ssv`) into a [`System`]:
//!   components, checked connections, typed parameter bindings;
//! - [`isolate`] runs each FMU instance in a worker process of its own, so that an FMU's
//!   crash fails only the run it is in;
//! - [`master`] runs a system over fixed communication steps (Gauss–Seidel or Jacobi);
//! - [`os`] reports an FMU's crash (signal or `exit()` inside an FMI call) and writes out
//!   the results first ([`os::install_crash_handler`], opt-in);
//! - [`results`] is the CSV format of the results, written as the run goes and read back;
//! - [`sweep`] runs a system many times (grids, Monte Carlo draws) in parallel, into a
//!   table that can be resumed after a kill and merged across shards.
//!
//! `unsafe` code is confined to [`fmi2`], [`fmi3`] and [`os`] (crash handling around FMI calls, free
//! disk space, the worker's parent-death signal); every block states why it is sound.
//!
//! ```no_run
//! # fn main() -> Result<(), cosim::Error> {
//! let system = cosim::System::load("target/fmu/ClosedLoop.ssp")?;
//! let columns = system.columns(&["plant.q[1]".to_string()])?;
//! let master = cosim::master::Master::new(&system, &columns, &Default::default())?;
//! let mut results = cosim::results::Results::new(master.columns().to_vec());
//! let experiment = cosim::master::Experiment::new(0.0, 20.0, 1e-3)?;
//! master.run(&experiment, system.bindings(), &mut results, &mut |_, _| {})?;
//! println!("q1(20) = {:?}", results.column("plant.q[1]").and_then(|q| q.last().copied()));
//! # Ok(())
//! # }
//! ```

#![deny(unsafe_code)]
#![warn(missing_docs)]
#![warn(clippy::undocumented_unsafe_blocks)]

pub mod archive;
pub mod component;
mod error;
pub mod flat;
#[allow(unsafe_code)]
pub mod fmi2;
#[allow(unsafe_code)]
pub mod fmi3;
pub mod fmu;
pub mod input;
pub mod isolate;
pub mod master;
pub mod me;
pub mod order;
#[allow(unsafe_code)]
pub mod os;
mod plan;
pub mod results;
pub mod ssp;
pub mod sweep;
pub mod system;

pub use component::{Interface, InterfaceChoice};
pub use error::{EntryProblem, Error, ErrorKind};
pub use fmi2::{
    FmiError, FmiErrorKind, Instance, LogCollector, LogLine, LogRecord, LogSink, Status,
};
pub use fmu::Fmu;
pub use system::System;
