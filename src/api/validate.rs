//! Collects field errors while a request is checked, so that one 422 lists
//! every problem with its JSON pointer.

use super::problem::{ApiError, FieldError};

/// Largest magnitude of a physical input (mass, stiffness, force,
/// displacement…): 1e12 in SI units. Kept equal to the `maximum` of the
/// schemas (checked by a test).
pub const MAX_MAGNITUDE: f64 = 1e12;
/// Smallest strictly positive physical magnitude (mass, stiffness): 1e-15.
pub const MIN_MAGNITUDE: f64 = 1e-15;
/// Largest frequency, in Hz or rad/s.
pub const MAX_FREQUENCY: f64 = 1e9;
/// Smallest strictly positive frequency (a natural frequency), Hz or rad/s.
pub const MIN_FREQUENCY: f64 = 1e-9;
/// Largest time in a time grid [s].
pub const MAX_TIME: f64 = 1e9;
/// Largest damping ratio.
pub const MAX_DAMPING_RATIO: f64 = 1e3;

/// Accumulates [`FieldError`]s.
#[derive(Debug, Default)]
pub struct Check {
    errors: Vec<FieldError>,
}

impl Check {
    pub fn new() -> Self {
        Self::default()
    }

    /// Records that the value at `pointer` is invalid.
    pub fn fail(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.errors.push(FieldError {
            pointer: pointer.into(),
            message: message.into(),
        });
    }

    /// Checks lo ≤ v ≤ hi (the schema's minimum and maximum), returning v.
    pub fn range(&mut self, pointer: &str, v: f64, lo: f64, hi: f64) -> f64 {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.fail(
                pointer,
                format!("must be at least {lo:e} and at most {hi:e}"),
            );
        }
        v
    }

    /// A strictly positive physical magnitude in [MIN_MAGNITUDE, MAX_MAGNITUDE].
    pub fn positive(&mut self, pointer: &str, v: f64) -> f64 {
        self.range(pointer, v, MIN_MAGNITUDE, MAX_MAGNITUDE)
    }

    /// A physical magnitude in [0, MAX_MAGNITUDE].
    pub fn non_negative(&mut self, pointer: &str, v: f64) -> f64 {
        self.range(pointer, v, 0.0, MAX_MAGNITUDE)
    }

    /// A signed value with |v| ≤ MAX_MAGNITUDE.
    pub fn signed(&mut self, pointer: &str, v: f64) -> f64 {
        self.range(pointer, v, -MAX_MAGNITUDE, MAX_MAGNITUDE)
    }

    /// Checks that a list has between `lo` and `hi` entries.
    pub fn len(&mut self, pointer: &str, n: usize, lo: usize, hi: usize) {
        if n < lo {
            self.fail(pointer, format!("needs at least {lo} entries, got {n}"));
        } else if n > hi {
            self.fail(
                pointer,
                format!("has {n} entries, more than the limit of {hi}"),
            );
        }
    }

    /// Whether nothing has failed so far.
    pub fn is_ok(&self) -> bool {
        self.errors.is_empty()
    }

    /// `Ok(())` when nothing failed, else a 422 listing every failure.
    pub fn finish(self) -> Result<(), ApiError> {
        if self.errors.is_empty() {
            Ok(())
        } else {
            Err(ApiError::invalid(self.errors))
        }
    }
}
