//! `/v1/signal/features` (5.1.3).

use crate::api::Serialized;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::common::{FrequencyOut, Limits};
use super::domain::{PositiveFrequencyValue, SignedValue, TimeValue};
use super::sampled::{SampledIn, Timing};
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::hz_to_rad_s;
use crate::solver::signal;

crate::api::shapes::one_of! {
    /// A sampled signal: `{time_s, values}` or `{sample_rate_hz, values}`.
    pub enum SignalIn as "SampledSignal" from SignalFields {
        fields {
            time_s: Vec<TimeValue>,
            sample_rate_hz: PositiveFrequencyValue,
            values: Vec<SignedValue>,
        }
        /// Samples at given instants (resampled uniformly when they are not).
        Timed(TimedValues) {
            /// Strictly increasing instants [s], as many as `values`.
            #[schema(min_items = 8, max_items = 1_000_000)]
            time_s: Vec<TimeValue>,
            /// The samples.
            #[schema(min_items = 8, max_items = 1_000_000)]
            values: Vec<SignedValue>,
        }
        /// Samples at a fixed rate, from t = 0.
        Rated(RatedValues) given(sample_rate_hz) {
            /// fs [Hz].
            sample_rate_hz: PositiveFrequencyValue,
            /// The samples.
            #[schema(min_items = 8, max_items = 1_000_000)]
            values: Vec<SignedValue>,
        }
    }
}

impl SignalIn {
    /// The signal with its samples under `values`.
    pub fn sampled(&self) -> SampledIn<'_> {
        let (timing, samples) = match self {
            SignalIn::Timed(s) => (Timing::Times(&s.time_s), &s.values),
            SignalIn::Rated(s) => (Timing::Rate(s.sample_rate_hz), &s.values),
        };
        SampledIn {
            timing,
            samples,
            key: "values",
        }
    }
}

/// `POST /v1/signal/features` request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FeaturesRequest {
    pub signal: SignalIn,
}

impl crate::http::json::Records for FeaturesRequest {
    const UFF: Option<crate::http::uff::Layout> = Some(crate::http::uff::Layout::Record {
        at: "/signal",
        values: "values",
    });
}

/// Features of a signal (5.1.3).
#[derive(Debug, Serialize, ToSchema)]
pub struct FeaturesResponse {
    /// Mean (over whole periods when periodic).
    pub mean: f64,
    /// σ = {(1/T)∫y² dt}^{1/2} (over whole periods when periodic).
    pub rms: f64,
    /// max − min.
    pub peak_to_peak: f64,
    /// Half the peak-to-peak amplitude.
    pub amplitude: f64,
    pub min: f64,
    pub max: f64,
    /// Whether the signal repeats: autocorrelation at the period ≥ 0.8.
    pub periodic: bool,
    /// T [s] (null when not periodic).
    pub period_s: Option<f64>,
    /// 1/T (null when not periodic).
    pub frequency: Option<FrequencyOut>,
    /// Largest spectral peak, interpolated between bins (null for a constant).
    pub dominant_frequency: Option<FrequencyOut>,
    /// Normalised autocorrelation at the period found, in [−1, 1] (1: a
    /// perfect repeat).
    pub correlation: f64,
    /// Whole periods averaged for mean and RMS (0: the whole record).
    pub periods_averaged: usize,
    pub warnings: Vec<String>,
}

fn features_of(req: FeaturesRequest, limits: &Limits) -> Result<FeaturesResponse, ApiError> {
    let mut check = Check::new();
    let parsed = req.signal.sampled().signal(&mut check, "/signal", limits);
    check.finish()?;
    let Some((s, resampled)) = parsed else {
        return Err(ApiError::field("/signal", "is not a valid signal"));
    };
    let f =
        signal::features(&s).map_err(|e| ApiError::from_solver(e, |p| format!("/signal/{p}")))?;
    let mut warnings = Vec::new();
    if resampled {
        warnings.push("the instants are not uniform: the signal was resampled linearly".into());
    }
    if f.period.is_none() && f.max > f.min {
        warnings.push(format!(
            "no repeat found (autocorrelation {:.3} < {}): mean and RMS are over the whole record",
            f.correlation,
            signal::PERIODIC_CORRELATION
        ));
    }
    Ok(FeaturesResponse {
        mean: f.mean,
        rms: f.rms,
        peak_to_peak: f.max - f.min,
        amplitude: 0.5 * (f.max - f.min),
        min: f.min,
        max: f.max,
        periodic: f.period.is_some(),
        period_s: f.period,
        frequency: f
            .period
            .map(|t| FrequencyOut::from_rad_s(hz_to_rad_s(1.0 / t))),
        dominant_frequency: f
            .dominant_frequency
            .map(|h| FrequencyOut::from_rad_s(hz_to_rad_s(h))),
        correlation: f.correlation,
        periods_averaged: f.periods_averaged,
        warnings,
    })
}

/// Mean, RMS, peak-to-peak, period and dominant frequency of a signal.
///
/// Of a measured signal (notes 5.1.3).
#[utoipa::path(post, path = "/v1/signal/features", tag = "identify",
    request_body(content(
        (FeaturesRequest = "application/json"),
        (crate::api::render::ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"),
        (crate::api::render::UffRecords = "text/x-uff"))),
    responses((status = 200, description = "The features", body = FeaturesResponse)))]
pub async fn features(
    State(app): State<AppState>,
    ApiRecords(req): ApiRecords<FeaturesRequest>,
) -> Result<Serialized<FeaturesResponse>, ApiError> {
    app.compute_json(move |limits, _| features_of(req, limits))
        .await
}
