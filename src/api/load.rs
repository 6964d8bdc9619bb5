//! A load as a function of time (`/v1/sdof/response`): a sampled record,
//! a built-in shape, or a periodic load by its Fourier coefficients, and
//! its checks.

use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::common::{Limits, PositiveFrequency};
use crate::api::domain::{self, HarmonicOrder, PositiveTimeValue, SignedValue, TimeValue};
use crate::api::rules::Rule;
use crate::http::validate::Check;
use crate::solver::response::input::{Input, Shape};
use crate::solver::sdof::transient::Harmonic;

crate::api::common::tag!(RecordTag, "record");
crate::api::common::tag!(StepTag, "step");
crate::api::common::tag!(ImpulseTag, "impulse");
crate::api::common::tag!(RampTag, "ramp");
crate::api::common::tag!(RectangularTag, "rectangular");
crate::api::common::tag!(HalfSineTag, "half_sine");
crate::api::common::tag!(HaversineTag, "haversine");
crate::api::common::tag!(PeriodicTag, "periodic");

/// Where the load acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LoadPoint {
    /// A force [N] (on an SDOF's mass, which needs the stiffness in the
    /// modal form; on many DOFs as `distribution` spreads it).
    #[default]
    Force,
    /// An acceleration of the support [m/s²] (support motion; on many DOFs
    /// `distribution` is how far each DOF moves with the support).
    BaseAcceleration,
}

/// Most harmonics of a periodic load.
pub const MAX_HARMONICS: usize = 10_000;
/// Most harmonics × instants × series (DOFs reported) of a periodic
/// load's answer (each a complex exponential or product).
pub const MAX_PERIODIC_WORK: usize = 100_000_000;

/// One term aₙ cos nΩt + bₙ sin nΩt of a periodic load.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FourierTerm {
    /// n: the term's frequency is nΩ.
    pub harmonic: HarmonicOrder,
    /// aₙ, in the load's unit; default 0.
    pub cosine: Option<SignedValue>,
    /// bₙ, in the load's unit; default 0.
    pub sine: Option<SignedValue>,
}

crate::api::shapes::one_of! {
    /// The load's time history, by `kind`, in newtons for a force and m/s²
    /// for a base acceleration. A transient load is 0 outside its support,
    /// and the response starts at rest (or from `initial`) at its start:
    /// the record's first instant, t = 0 for the built-in shapes.
    pub enum LoadInput as "TimeLoad" from LoadFields {
        fields {
            kind: String,
            time_s: Vec<TimeValue>,
            sample_rate: PositiveFrequency,
            values: Vec<SignedValue>,
            amplitude: SignedValue,
            start_s: TimeValue,
            duration_s: PositiveTimeValue,
            slope: SignedValue,
            magnitude: SignedValue,
            fundamental: PositiveFrequency,
            mean: SignedValue,
            terms: Vec<FourierTerm>,
        }
        /// Samples, linear between them (exactly: a first-order hold), 0
        /// after the last; at `time_s` or at `sample_rate` from t = 0.
        Record(RecordLoad) kind RecordTag {
            /// Instants [s], strictly increasing (rule `order`); or give
            /// `sample_rate`.
            #[schema(min_items = 2, max_items = 1_000_000)]
            time_s: Option<Vec<TimeValue>>,
            /// Samples per second, from t = 0; or give `time_s`.
            sample_rate: Option<PositiveFrequency>,
            /// The load at each instant (as many as `time_s`; rule `sizes`).
            #[schema(min_items = 2, max_items = 1_000_000)]
            values: Vec<SignedValue>,
        }
        /// A step F·H(t − t₀).
        Step(StepLoad) kind StepTag {
            /// F.
            amplitude: SignedValue,
            /// t₀ [s]; default 0.
            start_s: Option<TimeValue>,
        }
        /// An impulse I·δ(t − t₀): the velocity jumps by I/m (a force's
        /// impulse I in N·s), or the support's velocity by I (a base
        /// acceleration's, in m/s).
        Impulse(ImpulseLoad) kind ImpulseTag {
            /// I.
            magnitude: SignedValue,
            /// t₀ [s]; default 0.
            start_s: Option<TimeValue>,
        }
        /// A ramp r·(t − t₀) from t₀ on.
        Ramp(RampLoad) kind RampTag {
            /// r, per second.
            slope: SignedValue,
            /// t₀ [s]; default 0.
            start_s: Option<TimeValue>,
        }
        /// F on [t₀, t₀ + T), 0 elsewhere.
        Rectangular(RectangularLoad) kind RectangularTag {
            /// F.
            amplitude: SignedValue,
            /// T [s].
            duration_s: PositiveTimeValue,
            /// t₀ [s]; default 0.
            start_s: Option<TimeValue>,
        }
        /// F sin(π(t − t₀)/T) on [t₀, t₀ + T], 0 elsewhere.
        HalfSine(HalfSineLoad) kind HalfSineTag {
            /// F, the peak.
            amplitude: SignedValue,
            /// T [s].
            duration_s: PositiveTimeValue,
            /// t₀ [s]; default 0.
            start_s: Option<TimeValue>,
        }
        /// F (1 − cos(2π(t − t₀)/T))/2 on [t₀, t₀ + T], 0 elsewhere.
        Haversine(HaversineLoad) kind HaversineTag {
            /// F, the peak.
            amplitude: SignedValue,
            /// T [s].
            duration_s: PositiveTimeValue,
            /// t₀ [s]; default 0.
            start_s: Option<TimeValue>,
        }
        /// mean + Σ aₙ cos nΩt + bₙ sin nΩt, forever: the answer is the
        /// steady state (no initial conditions), the sum of each term's
        /// harmonic answer (notes 5.4).
        Periodic(PeriodicLoad) kind PeriodicTag {
            /// Ω, the fundamental.
            fundamental: PositiveFrequency,
            /// The mean; default 0 (and 0 for a base acceleration, rule
            /// `load`: a mean acceleration carries the support away).
            mean: Option<SignedValue>,
            /// The terms, at most 10 000, harmonics distinct.
            #[schema(min_items = 1, max_items = 10_000)]
            terms: Vec<FourierTerm>,
        }
    }
}

/// A checked load.
#[derive(Debug, Clone, PartialEq)]
pub enum Load {
    /// From t₀ on, with the record's own instants if it has them.
    Transient {
        input: Input,
        start: f64,
        instants: Option<Vec<f64>>,
    },
    Periodic {
        omega: f64,
        mean: f64,
        harmonics: Vec<Harmonic>,
    },
}

impl LoadInput {
    /// The load of one channel (pointer `p`, e.g. "/load"); `base` when it
    /// is a base acceleration.
    pub fn check(&self, check: &mut Check, p: &str, limits: &Limits, base: bool) -> Option<Load> {
        let shaped = |shape: Shape, amplitude: SignedValue| Load::Transient {
            input: Input::Shaped {
                shape,
                amplitudes: vec![amplitude.get()],
            },
            start: 0.0,
            instants: None,
        };
        let start = |s: Option<TimeValue>| s.map_or(0.0, TimeValue::get);
        Some(match self {
            LoadInput::Record(r) => return record(r, check, p, limits),
            LoadInput::Step(s) => shaped(
                Shape::Step {
                    start: start(s.start_s),
                },
                s.amplitude,
            ),
            LoadInput::Impulse(s) => shaped(
                Shape::Impulse {
                    start: start(s.start_s),
                },
                s.magnitude,
            ),
            LoadInput::Ramp(s) => shaped(
                Shape::Ramp {
                    start: start(s.start_s),
                },
                s.slope,
            ),
            LoadInput::Rectangular(s) => shaped(
                Shape::Rectangular {
                    start: start(s.start_s),
                    duration: s.duration_s.get(),
                },
                s.amplitude,
            ),
            LoadInput::HalfSine(s) => shaped(
                Shape::HalfSine {
                    start: start(s.start_s),
                    duration: s.duration_s.get(),
                },
                s.amplitude,
            ),
            LoadInput::Haversine(s) => shaped(
                Shape::Haversine {
                    start: start(s.start_s),
                    duration: s.duration_s.get(),
                },
                s.amplitude,
            ),
            LoadInput::Periodic(s) => return periodic(s, check, p, base),
        })
    }
}

fn record(r: &RecordLoad, check: &mut Check, p: &str, limits: &Limits) -> Option<Load> {
    check.len(
        &format!("{p}/values"),
        r.values.len(),
        2,
        limits.max_samples,
    );
    let values = domain::values(&r.values);
    let times = instants(
        check,
        p,
        r.time_s.as_deref(),
        r.sample_rate.as_ref(),
        values.len(),
    )?;
    if !check.is_ok() {
        return None;
    }
    Some(Load::Transient {
        start: times[0],
        instants: Some(times.clone()),
        input: Input::Sampled {
            times,
            values: vec![values],
        },
    })
}

/// The instants of a record of `samples` values at `p`: its `time_s` (as
/// many, strictly increasing: rules `sizes`, `order`) or its
/// `sample_rate` from t = 0; exactly one of them (rule `load`).
pub fn instants(
    check: &mut Check,
    p: &str,
    time_s: Option<&[TimeValue]>,
    sample_rate: Option<&PositiveFrequency>,
    samples: usize,
) -> Option<Vec<f64>> {
    match (time_s, sample_rate) {
        (Some(t), None) => {
            if t.len() != samples {
                check.rule(
                    Rule::Sizes,
                    format!("{p}/time_s"),
                    format!("has {} entries but `values` has {samples}", t.len()),
                );
            }
            let t = domain::values(t);
            if let Some(i) = crate::solver::first_not_increasing(&t) {
                check.rule(
                    Rule::Order,
                    format!("{p}/time_s/{i}"),
                    format!("must be greater than the instant before it ({})", t[i - 1]),
                );
            }
            Some(t)
        }
        (None, Some(rate)) => {
            let dt = std::f64::consts::TAU / rate.rad_s();
            Some((0..samples).map(|i| i as f64 * dt).collect())
        }
        _ => {
            check.rule(
                Rule::Load,
                p,
                "give exactly one of `time_s` and `sample_rate`",
            );
            None
        }
    }
}

/// The request pointer of a solver parameter that belongs to the load or
/// its instants; `None` for the others (the system's or model's).
pub fn load_pointer(param: &str) -> Option<String> {
    Some(
        match param {
            "frequency" => "/load/fundamental",
            "mean" => "/load/mean",
            "time" => "/time",
            "input" => "/load",
            _ => return None,
        }
        .into(),
    )
}

/// What a periodic load's answer allows: no `/initial` (the answer is the
/// steady state) and at most [`MAX_PERIODIC_WORK`] terms × instants ×
/// series (rule `cost`).
pub fn periodic_rules(
    check: &mut Check,
    load: Option<&Load>,
    initial: bool,
    instants: usize,
    series: usize,
) {
    let Some(Load::Periodic { harmonics, .. }) = load else {
        return;
    };
    if initial {
        check.rule(
            Rule::Load,
            "/initial",
            "a periodic load's answer is its steady state: no initial conditions",
        );
    }
    let work = harmonics
        .len()
        .saturating_mul(instants)
        .saturating_mul(series);
    if work > MAX_PERIODIC_WORK {
        check.rule(
            Rule::Cost,
            "/load/terms",
            format!(
                "{} terms on {instants} instants for {series} series is {work} evaluations, over {MAX_PERIODIC_WORK}",
                harmonics.len()
            ),
        );
    }
}

fn periodic(s: &PeriodicLoad, check: &mut Check, p: &str, base: bool) -> Option<Load> {
    check.len(&format!("{p}/terms"), s.terms.len(), 1, MAX_HARMONICS);
    let mean = s.mean.map_or(0.0, SignedValue::get);
    if base && mean != 0.0 {
        check.rule(
            Rule::Load,
            format!("{p}/mean"),
            "a base acceleration with a mean carries the support away: no steady state",
        );
    }
    let mut seen = std::collections::HashSet::new();
    let mut harmonics = Vec::with_capacity(s.terms.len());
    for (i, term) in s.terms.iter().enumerate() {
        let order = term.harmonic.get();
        if !seen.insert(order) {
            check.rule(
                Rule::Load,
                format!("{p}/terms/{i}/harmonic"),
                format!("harmonic {order} is given twice"),
            );
        }
        harmonics.push(Harmonic {
            order,
            cosine: term.cosine.map_or(0.0, SignedValue::get),
            sine: term.sine.map_or(0.0, SignedValue::get),
        });
    }
    check.is_ok().then(|| Load::Periodic {
        omega: s.fundamental.rad_s(),
        mean,
        harmonics,
    })
}
