//! Cooperative cancellation for long computations.

use std::time::{Duration, Instant};

use super::{SolverError, SolverResult};

/// A point in time after which a computation gives up.
///
/// Long loops call [`Deadline::check`] every few thousand iterations so that a
/// request past the service's compute deadline frees its worker instead of
/// running on after the client has been answered.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    at: Option<Instant>,
}

impl Deadline {
    /// A deadline `after` from now.
    pub fn after(after: Duration) -> Self {
        Self {
            at: Instant::now().checked_add(after),
        }
    }

    /// No deadline at all (benchmarks, tests).
    pub fn none() -> Self {
        Self { at: None }
    }

    /// `Err(DeadlineExceeded)` once the deadline has passed.
    pub fn check(&self) -> SolverResult<()> {
        match self.at {
            Some(at) if Instant::now() >= at => Err(SolverError::DeadlineExceeded),
            _ => Ok(()),
        }
    }
}

/// Iterations between two deadline checks in tight loops.
pub const CHECK_EVERY: usize = 4096;
