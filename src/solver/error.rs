//! The solver's error type.

use thiserror::Error;

/// Why a computation could not produce a finite, meaningful answer.
///
/// `quantity`/`parameter` names are the solver's own vocabulary (for example
/// `"stiffness"`); the API layer maps them to JSON pointers into the request.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// An input, together with the others, breaks a condition of the
    /// computation.
    #[error("{parameter}: {message}")]
    InvalidInput {
        parameter: &'static str,
        condition: Condition,
        message: String,
    },
    /// An iterative method did not converge on this input.
    #[error("{what} did not converge")]
    NotConverged { what: &'static str },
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

/// Which kind of condition an input broke (the API words each as a rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Sizes that must agree do not (a list per DOF, parallel arrays).
    Sizes,
    /// Values that must increase do not.
    Order,
    /// The work asked for is over a budget (memory, operations).
    Cost,
    /// Measured data do not show what is asked of them.
    Data,
    /// An expression does not parse or is undefined where it is needed.
    Expression,
    /// Design requirements admit no design.
    Design,
    /// A system is over-constrained.
    Constraints,
    /// The inputs together leave the domain of a formula or method.
    Domain,
    /// An excitation the system cannot take (a rotor heavier than the
    /// machine, a force without a stiffness).
    Excitation,
}

impl SolverError {
    /// An [`SolverError::InvalidInput`].
    pub fn invalid(
        parameter: &'static str,
        condition: Condition,
        message: impl Into<String>,
    ) -> Self {
        Self::InvalidInput {
            parameter,
            condition,
            message: message.into(),
        }
    }
}

/// Result alias of the solver.
pub type SolverResult<T> = Result<T, SolverError>;
