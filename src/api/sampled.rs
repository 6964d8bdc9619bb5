//! A sampled signal as sent (instants or a sample rate, and the samples),
//! shared by `/v1/signal/features` and `/v1/identify/free-decay`.

use crate::api::common::Limits;
use crate::api::domain::{self, PositiveFrequencyValue, SignedValue, TimeValue};
use crate::api::rules::Rule;
use crate::http::validate::Check;
use crate::solver::SolverError;
use crate::solver::signal::{self, Signal};

/// When a signal's samples were taken.
#[derive(Debug, Clone, Copy)]
pub enum Timing<'a> {
    /// At these instants [s].
    Times(&'a [TimeValue]),
    /// At this rate [Hz], from t = 0.
    Rate(PositiveFrequencyValue),
}

/// A sampled signal as sent: its timing, and samples under the key `key`
/// (`values` or `displacement`).
pub struct SampledIn<'a> {
    pub timing: Timing<'a>,
    pub samples: &'a [SignedValue],
    pub key: &'static str,
}

impl SampledIn<'_> {
    /// The uniform signal, and whether it had to be resampled; failures go
    /// to `check` under `pointer`.
    pub fn signal(
        &self,
        check: &mut Check,
        pointer: &str,
        limits: &Limits,
    ) -> Option<(Signal, bool)> {
        let key = self.key;
        let y = self.samples;
        check.len(
            &format!("{pointer}/{key}"),
            y.len(),
            signal::MIN_SAMPLES,
            limits.max_samples,
        );
        let y = domain::values(y);
        let out = match self.timing {
            Timing::Times(t) => {
                if t.len() != y.len() {
                    check.rule(
                        Rule::Sizes,
                        format!("{pointer}/time_s"),
                        format!("has {} entries but `{key}` has {}", t.len(), y.len()),
                    );
                }
                if !check.is_ok() {
                    return None;
                }
                match Signal::from_times(&domain::values(t), &y) {
                    Ok(s) => Some(s),
                    Err(SolverError::InvalidInput {
                        condition, message, ..
                    }) => {
                        check.rule(condition.into(), format!("{pointer}/time_s"), message);
                        None
                    }
                    Err(e) => {
                        check.fail(format!("{pointer}/time_s"), e.to_string());
                        None
                    }
                }
            }
            Timing::Rate(fs) => check.is_ok().then(|| {
                (
                    Signal {
                        t0: 0.0,
                        dt: 1.0 / fs.get(),
                        values: y,
                    },
                    false,
                )
            }),
        };
        out.filter(|_| check.is_ok())
    }
}
