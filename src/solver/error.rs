//! The solver's error type.

use thiserror::Error;

/// Why a computation could not produce a finite, meaningful answer.
///
/// `quantity`/`parameter` names are the solver's own vocabulary (for example
/// `"stiffness"`); the API layer maps them to JSON pointers into the request.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// An input is outside the domain of the formula.
    #[error("{parameter}: {message}")]
    InvalidInput {
        parameter: &'static str,
        message: String,
    },
    /// A result is not representable as a finite f64 (for example 1e308²).
    #[error("the result overflows: {quantity} is not a finite number")]
    Overflow { quantity: &'static str },
    /// An undamped system driven exactly at its natural frequency has no
    /// steady state (the amplitude grows without bound).
    #[error(
        "undamped system driven at its natural frequency {omega_rad_s} rad/s has no steady state"
    )]
    Resonance { omega_rad_s: f64 },
    /// A matrix that must be invertible is singular.
    #[error("{what} is singular")]
    Singular { what: &'static str },
    /// The computation ran past its deadline and was abandoned.
    #[error("the computation exceeded its deadline")]
    DeadlineExceeded,
}

/// Result alias of the solver.
pub type SolverResult<T> = Result<T, SolverError>;
