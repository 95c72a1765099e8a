//! `flqg-controller`: the FlqgController FMU (FMI 2.0 Co-Simulation), the discrete-time LQR /
//! fuzzy LQR of the paper with its state estimators (Kalman filter, high-gain observer, both).
//!
//! [`model`] is the whole FMU, readable without knowing FMI: the table of variables (the contract
//! of `shared/spec/fmu-interface.md` plus every tuning constant as a parameter), the mapping of
//! parameters to a `dipc_model::control::ControllerConfig`, and the step, which calls the plain-
//! Rust controller. All design work happens at ExitInitializationMode; the step only runs the
//! allocation-free per-sample update. The last line hands the model to the `fmi2-export` kit,
//! which generates every FMI function of the `cdylib` (feature `fmi-exports`, on by default;
//! turn it off to link this rlib next to another model's); `cargo xtask fmu` packages it as
//! `target/fmu/FlqgController.fmu`.

pub mod model;

pub use model::{definition, FlqgController};

#[cfg(feature = "fmi-exports")]
fmi2_export::export_fmu!(model::FlqgController);
