//! Physics and control math of the double inverted pendulum on a cart (DIPC), in plain Rust.
//!
//! This crate knows nothing of FMI: it is what a physicist or a control engineer reads. The plant
//! FMU wraps [`plant`], the controller FMU wraps [`control`]; benchmarks and the runner's in-process
//! reference loop call both directly.
//!
//! - [`plant`]: parameters, Eq. (9) of the paper with the corrected C matrix (ERRATA 4), RK4, energy.
//! - [`linear`]: the linearization about upright (analytic A, B and a numerical Jacobian).
//! - [`control`]: LQR via a CARE solver, the fuzzy LQR, the Kalman filter, the high-gain observer.

pub mod control;
pub mod linear;
pub mod plant;
#[cfg(test)]
mod test_rng;
