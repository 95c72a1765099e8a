//! Control design and the discrete-time controller of the paper's Section 3, in plain Rust.
//!
//! Everything that is expensive or can fail happens once, in [`Controller::new`]: linearization of
//! the design model ([`crate::linear`]), the CARE solve for the LQR gain ([`care`]), the fuzzy
//! scalings ([`fuzzy`]), the ZOH/Van Loan discretization and DARE solve of the steady-state Kalman
//! filter ([`kalman`]) and the exact discretization of the high-gain observer ([`hgo`]). The
//! per-sample path, [`Controller::update`], only multiplies fixed-size matrices: no allocation, no
//! locking, no failure. [`DesignReport`] collects every designed matrix so a CLI can dump it as JSON.

pub mod care;
pub mod controller;
pub mod fuzzy;
pub mod hgo;
pub mod kalman;
mod lyap;

pub use controller::{
    ControlOutput, Controller, ControllerConfig, DesignReport, Estimator, FuzzyConfig, GainSource,
    HgoConfig, KalmanConfig, Law, Measurement, PAPER_K, STATE_LEN,
};

/// Why a controller design was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    #[error("invalid weight: {0}")]
    InvalidWeight(String),
    #[error(
        "(A, B) is not stabilizable: the mode at {re:+.6} {im:+.6}i cannot be moved by the input"
    )]
    NotStabilizable { re: f64, im: f64 },
    #[error(
        "the Hamiltonian has eigenvalues on the imaginary axis (is a marginal mode of A unweighted by Q?)"
    )]
    ImaginaryAxisEigenvalues,
    #[error("{method} did not converge in {iterations} iterations")]
    NoConvergence {
        method: &'static str,
        iterations: usize,
    },
    #[error("the gain K = {0:?} does not stabilize the linear design model")]
    NotStabilizing([f64; 6]),
    #[error("numerical failure: {0}")]
    Numerical(String),
}
