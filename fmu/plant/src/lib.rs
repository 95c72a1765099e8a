//! `dipc-plant`: the DipcPlant FMU (FMI 2.0 Co-Simulation), the nonlinear double inverted
//! pendulum on a cart.
//!
//! [`model`] is the whole model, readable without knowing FMI: the table of variables (names,
//! units, start values, descriptions) and the step, which calls the plain-Rust physics of
//! `dipc_model::plant`. The last line of this file hands the model to the `fmi2-export` kit, which
//! generates every FMI function of the `cdylib`. `cargo xtask fmu` packages the library as
//! `target/fmu/DipcPlant.fmu`; the `rlib` lets tests and tools use the model in-process (with
//! `default-features = false` they get it without the `fmi2*` symbols, so that several model
//! crates can be linked into one binary).

pub mod model;

pub use model::{definition, DipcPlant};

#[cfg(feature = "fmi-exports")]
fmi2_export::export_fmu!(model::DipcPlant);
