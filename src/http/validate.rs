//! Collects field errors while a request is checked, so that one 422 lists
//! every problem with its JSON pointer.

use super::problem::{ApiError, FieldError};
use crate::api::rules::Rule;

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

/// Longest JSON of one number in an answer, with its separator
/// (`-1.2345678901234567e-123,`).
pub const JSON_BYTES_PER_NUMBER: usize = 25;

/// The bytes an answer may take (--max-answer-bytes) and the bytes one of
/// its numbers takes in the representation negotiated.
#[derive(Debug, Clone, Copy)]
pub struct AnswerBudget {
    pub max_bytes: usize,
    pub number_bytes: usize,
}

/// Most field errors listed in one answer; the rest are counted.
pub const MAX_LISTED_ERRORS: usize = 100;

/// Accumulates [`FieldError`]s: the first [`MAX_LISTED_ERRORS`] of them,
/// and the count of all.
#[derive(Debug, Default)]
pub struct Check {
    errors: Vec<FieldError>,
    total: usize,
}

impl Check {
    pub fn new() -> Self {
        Self::default()
    }

    /// Records that the value at `pointer` breaks its schema.
    pub fn fail(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.push(pointer.into(), message.into(), None);
    }

    /// Records that the value at `pointer` breaks the cross-field `rule`.
    pub fn rule(&mut self, rule: Rule, pointer: impl Into<String>, message: impl Into<String>) {
        self.push(pointer.into(), message.into(), Some(rule));
    }

    fn push(&mut self, pointer: String, message: String, rule: Option<Rule>) {
        self.total += 1;
        if self.errors.len() < MAX_LISTED_ERRORS {
            self.errors.push(FieldError {
                pointer,
                message,
                rule,
            });
        }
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

    /// Cost before work: fails `pointer` when an answer of `numbers`
    /// numbers could be longer than the budget's bytes (at its bytes a
    /// number: [`JSON_BYTES_PER_NUMBER`] for text, 8 for Arrow).
    pub fn answer_size(&mut self, pointer: &str, numbers: usize, budget: AnswerBudget) {
        let bytes = numbers.saturating_mul(budget.number_bytes);
        if bytes > budget.max_bytes {
            self.rule(
                Rule::Cost,
                pointer,
                format!(
                    "asks for an answer of {numbers} numbers (up to {bytes} bytes at {} a number in the representation asked for), over the limit of {} bytes (--max-answer-bytes)",
                    budget.number_bytes, budget.max_bytes
                ),
            );
        }
    }

    /// Whether nothing has failed so far.
    pub fn is_ok(&self) -> bool {
        self.total == 0
    }

    /// The checked `value` when nothing failed, else a 422 listing the
    /// failures. A check that records no failure always yields its value;
    /// a `None` without a failure is a fault of the check (500).
    pub fn finish_with<T>(self, value: Option<T>) -> Result<T, ApiError> {
        self.finish()?;
        value.ok_or_else(|| ApiError::internal("a request check gave neither a value nor an error"))
    }

    /// `Ok(())` when nothing failed, else a 422 listing the failures.
    pub fn finish(self) -> Result<(), ApiError> {
        if self.total == 0 {
            Ok(())
        } else {
            Err(ApiError::invalid_of(self.errors, self.total))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_stops_at_its_cap_and_the_count_goes_on() {
        let mut check = Check::new();
        for i in 0..1000 {
            check.fail(format!("/x/{i}"), "bad");
        }
        let e = check.finish().unwrap_err();
        assert_eq!(e.problem.errors.len(), MAX_LISTED_ERRORS);
        assert_eq!(e.problem.errors[99].pointer, "/x/99");
        assert!(
            e.problem.detail.starts_with("1000 problems"),
            "{}",
            e.problem.detail
        );
        let doc = serde_json::to_value(crate::api::openapi()).unwrap();
        let published =
            &doc["components"]["schemas"]["Problem"]["properties"]["errors"]["maxItems"];
        assert_eq!(published.as_u64(), Some(MAX_LISTED_ERRORS as u64));
    }
}
