//! The `rise-cosim` application: the paper's scenarios, the settings' precedence, the
//! report of a run's figures and its plots. The co-simulation engine is the [`cosim`]
//! crate; the binary (`main.rs`) is the command line over both.

#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod plot;
pub mod report;
pub mod scenarios;
pub mod settings;
pub mod sweep_certificate;
pub mod sweep_report;
pub mod sweep_setup;
pub mod tune_opt;
pub mod tune_plot;
