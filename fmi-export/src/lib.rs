//! One FMI 2.0 Co-Simulation export layer, shared by every model crate of rise-fmu.
//!
//! A model crate declares each variable once ([`variables!`], [`model_vars!`]),
//! implements [`Model`] (its equations, in safe Rust) — or, for a continuous model, only
//! its right-hand side ([`ContinuousModel`]) — and calls [`export_fmi2!`]. This crate
//! supplies the rest, once for all models, as the Reference FMUs do in C:
//!
//! - [`decl`]: one declaration per variable: table rows, typed reading, checks, and
//!   [`State`] for FMU-state save/restore;
//! - [`continuous`], [`ode`]: stepping of continuous states (adaptive Dormand–Prince 5(4));
//! - [`table`]: the variable table and the generated modelDescription.xml
//!   (GUID derived from its content);
//! - [`instance`]: the standard's state machine, get/set dispatch over the
//!   table, logging with categories;
//! - [`resources`]: fmi2Instantiate's fmuResourceLocation URI (POSIX, Windows drive and UNC
//!   forms) as a path;
//! - [`snapshot`]: fmi2Get/SetFMUstate and versioned, size-checked serialisation;
//! - [`structural`]: FMI 3.0 structural parameters (`n`) over a model's declared sizes;
//! - [`ffi`]: the C ABI, where every entry point checks its pointers and
//!   catches panics, so nothing unwinds into the master;
//! - [`conformance`]: the layer's contract checked in process for any model, run by every
//!   model crate's tests;
//! - [`unload`]: the tables built at first use are freed when the binary is unloaded, so a
//!   host that loads and unloads the FMU in a loop loses no memory.
//!
//! There is no global mutable state: every instance owns all it uses, so any
//! number of instances run in one process, on several threads.

pub mod conformance;
pub mod continuous;
pub mod decl;
pub mod describe;
pub mod describe3;
pub mod ffi;
pub mod ffi3;
pub mod instance;
pub mod model;
pub mod resources;
pub mod snapshot;
pub mod structural;
pub mod table;
pub mod unload;

/// The adaptive Dormand–Prince 5(4) integrator, the workspace crate `ode` (shared with the
/// importer), under its old path so that `fmi_export::ode` keeps working.
pub use ode;

pub use continuous::{Continuous, ContinuousModel};
pub use decl::{Check, Num, State, VarGroup};
pub use instance::{EventInfo, Instance, LogSink, MachineState, Status, TIME_VR, Version, mask};
pub use model::{Experiment, Interface, Model, Values};
pub use snapshot::Snapshot;
pub use structural::{STRUCTURAL_VR, Structure, structural_description};
pub use table::{
    Causality, EnumDef, Initial, LOG_CATEGORIES, ModelInfo, TableBuilder, VarDef, VarType,
    Variability, continuous_states,
};
