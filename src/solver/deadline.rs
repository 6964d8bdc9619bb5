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

    /// Whether work expected to take `estimate` from now would end before
    /// the deadline: for a step that cannot check it (a dense
    /// decomposition), taken only when it would.
    pub fn allows(&self, estimate: Duration) -> bool {
        self.at.is_none_or(|at| {
            Instant::now()
                .checked_add(estimate)
                .is_some_and(|end| end < at)
        })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allows_what_ends_before_the_deadline() {
        let d = Deadline::after(Duration::from_secs(60));
        assert!(d.allows(Duration::from_secs(1)));
        assert!(!d.allows(Duration::from_secs(120)));
        assert!(Deadline::none().allows(Duration::from_secs(1_000_000)));
    }
}
