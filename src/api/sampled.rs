//! A sampled signal as sent (instants or a sample rate, and the samples),
//! shared by `/v1/signal/features` and `/v1/identify/free-decay`.

use crate::api::common::Limits;
use crate::api::domain::{self, PositiveFrequencyValue, SignedValue, TimeValue};
use crate::api::rules::Rule;
use crate::http::validate::Check;
use crate::solver::SolverError;
use crate::solver::signal::{self, Signal};

/// A sampled signal as sent: instants or a sample rate, and samples under
/// the key `key` (`values` or `displacement`).
pub struct SampledIn<'a> {
    pub time_s: Option<&'a [TimeValue]>,
    pub sample_rate_hz: Option<PositiveFrequencyValue>,
    pub samples: Option<&'a [SignedValue]>,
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
        let Some(y) = self.samples else {
            check.fail(pointer, format!("needs `{key}`"));
            return None;
        };
        check.len(
            &format!("{pointer}/{key}"),
            y.len(),
            signal::MIN_SAMPLES,
            limits.max_samples,
        );
        let y = domain::values(y);
        let out = match (self.time_s, self.sample_rate_hz) {
            (Some(t), None) => {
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
            (None, Some(fs)) => check.is_ok().then(|| {
                (
                    Signal {
                        t0: 0.0,
                        dt: 1.0 / fs.get(),
                        values: y,
                    },
                    false,
                )
            }),
            (Some(_), Some(_)) => {
                check.fail(pointer, "give `time_s` or `sample_rate_hz`, not both");
                None
            }
            (None, None) => {
                check.fail(pointer, "needs `time_s` or `sample_rate_hz`");
                None
            }
        };
        out.filter(|_| check.is_ok())
    }
}
