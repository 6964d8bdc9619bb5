//! `/v1/spectrum/*`: the shock response spectrum and the response spectrum
//! of a base acceleration record ([`crate::solver::spectrum`]), and what
//! they share: the record, the oscillators' count and cost, the warnings on
//! the sample rate.

pub mod response;
pub mod shock;

use crate::api::common::{Count, Limits, Spacing, list_order, range_order};
use crate::api::domain::{self, PositiveTimeValue};
use crate::api::rules::Rule;
use crate::api::signal::SignalIn;
use crate::http::validate::Check;
use crate::solver::signal::Signal;
use crate::solver::{grid, rad_s_to_hz, spectrum};

/// Most oscillator × sample steps of one spectrum ([`spectrum::work`]).
pub const MAX_SPECTRUM_WORK: usize = 2_000_000_000;

/// Samples per period of the highest natural frequency that ISO 18431-4
/// asks for.
const SAMPLES_PER_PERIOD: f64 = 10.0;

const METHOD: &str = "exact for the record linear between samples (the ramp-invariant filter of Smallwood, ISO 18431-4): extremes on the samples during the record, in closed form after it";

crate::api::shapes::one_of! {
    /// Natural periods: a range `{start, end, points, spacing?}` or a list
    /// `{values}`, in seconds.
    pub enum PeriodGrid from PeriodGridFields {
        fields {
            start: PositiveTimeValue,
            end: PositiveTimeValue,
            points: Count,
            spacing: Spacing,
            values: Vec<PositiveTimeValue>,
        }
        /// `points` periods from `start` to `end`, both included.
        Range(PeriodRange) {
            /// The first period [s].
            start: PositiveTimeValue,
            /// The last period [s]: above `start`, or equal to it with one
            /// point (rule `order`).
            end: PositiveTimeValue,
            /// Number of periods (limit: --max-frequencies, default 1 000 000).
            #[schema(value_type = usize, minimum = 1, maximum = 1_000_000)]
            points: Count,
            /// `linear` (the default) or `log`: T_i = start·(end/start)^{i/(points−1)}.
            spacing: Option<Spacing>,
        }
        /// An explicit list of periods.
        List(PeriodList) given(values) {
            /// Periods [s], strictly increasing (rule `order`).
            #[schema(min_items = 1, max_items = 1_000_000)]
            values: Vec<PositiveTimeValue>,
        }
    }
}

impl PeriodGrid {
    /// The periods [s], increasing; a count within 1..=--max-frequencies.
    pub fn expand(&self, check: &mut Check, pointer: &str, limits: &Limits) -> Vec<f64> {
        match self {
            PeriodGrid::List(list) => {
                check.len(
                    &format!("{pointer}/values"),
                    list.values.len(),
                    1,
                    limits.max_frequencies,
                );
                let values = domain::values(&list.values);
                list_order(check, &format!("{pointer}/values"), &values);
                values
            }
            PeriodGrid::Range(r) => {
                let n = r.points.0;
                check.len(&format!("{pointer}/points"), n, 1, limits.max_frequencies);
                let (a, b) = (r.start.get(), r.end.get());
                range_order(check, pointer, (a, b), n);
                if !check.is_ok() {
                    return Vec::new();
                }
                match r.spacing.unwrap_or_default() {
                    Spacing::Linear => grid::linspace(a, b, n),
                    Spacing::Log => grid::logspace(a, b, n).unwrap_or_default(),
                }
            }
        }
    }
}

/// The record as a uniform signal (with the warning of a resampling), and
/// the checks of `oscillators` oscillators on it: the cost rule, and the
/// warnings on a highest natural frequency `top` [rad/s] sampled too coarsely.
pub fn record(
    check: &mut Check,
    record: &SignalIn,
    oscillators: usize,
    top: Option<f64>,
    limits: &Limits,
) -> Option<(Signal, Vec<String>)> {
    let (signal, resampled) = record.sampled().signal(check, "/record", limits)?;
    let work = spectrum::work(oscillators, signal.values.len());
    if work > MAX_SPECTRUM_WORK {
        check.rule(
            Rule::Cost,
            "/record/values",
            format!(
                "{oscillators} oscillators on {} samples is {work} steps (each oscillator's \
                 set-up counts as {} samples), over {MAX_SPECTRUM_WORK}",
                signal.values.len(),
                spectrum::SETUP_STEPS
            ),
        );
    }
    let mut warnings = Vec::new();
    if resampled {
        warnings.push("the instants are not uniform: the record was resampled linearly".into());
    }
    if let Some(top) = top {
        warnings.extend(sampling_warning(rad_s_to_hz(top), 1.0 / signal.dt));
    }
    Some((signal, warnings))
}

/// The warning for a highest natural frequency f [Hz] under fewer than 10
/// samples a period at fs [Hz]: a sinusoid's largest sample can fall short
/// of its peak by 1 − cos(πf/fs).
fn sampling_warning(f: f64, fs: f64) -> Option<String> {
    let per = fs / f;
    // six significant digits
    let (f, nyquist) = (significant(f), significant(fs / 2.0));
    if per >= SAMPLES_PER_PERIOD {
        None
    } else if per <= 2.0 {
        Some(format!(
            "natural frequencies up to {f} Hz exceed the Nyquist frequency {nyquist} Hz of the record: there the spectrum describes the record's linear interpolation, not the measured motion"
        ))
    } else {
        Some(format!(
            "{per:.2} samples per period at the highest natural frequency ({f} Hz), under the {SAMPLES_PER_PERIOD} ISO 18431-4 asks for: extremes taken on the samples may read up to {:.2} % low there",
            100.0 * (1.0 - (std::f64::consts::PI / per).cos())
        ))
    }
}

/// x rounded to six significant digits.
fn significant(x: f64) -> f64 {
    format!("{x:.5e}").parse().unwrap_or(x)
}
