//! `POST /v1/identify/half-power`: ωn and ζ from a resonance curve (5.4.6).

use crate::api::Serialized;
use crate::api::rules::Rule;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::StaticTest;
use crate::api::AppState;
use crate::api::common::{FrequencyOut, FrequencyUnit, Limits};
use crate::api::domain::{self, FrequencyValue, MagnitudeValue};
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::identify;
use crate::solver::identify::half_power as power;

/// A measured amplitude–frequency curve around one resonance.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AmplitudeCurve {
    pub unit: FrequencyUnit,
    /// Strictly increasing frequencies, in `unit`.
    #[schema(min_items = 5, max_items = 1_000_000)]
    pub frequency: Vec<FrequencyValue>,
    /// Amplitudes, as many as `frequency`.
    #[schema(min_items = 5, max_items = 1_000_000)]
    pub amplitude: Vec<MagnitudeValue>,
}

/// `POST /v1/identify/half-power` request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HalfPowerRequest {
    pub response: AmplitudeCurve,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub static_test: Option<StaticTest>,
}

impl crate::http::json::Records for HalfPowerRequest {}

/// A point of the curve.
#[derive(Debug, Serialize, ToSchema)]
pub struct CurvePoint {
    pub frequency: FrequencyOut,
    pub amplitude: f64,
}

/// ωn and ζ from a pair of half-power frequencies, exactly.
#[derive(Debug, Serialize, ToSchema)]
pub struct ExactInversion {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
}

/// The least-squares fit of X = X_s/√((1 − r²)² + (2ζr)²).
#[derive(Debug, Serialize, ToSchema)]
pub struct CurveFit {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
    /// X_s, the static (ω → 0) amplitude.
    pub static_amplitude: f64,
    pub residual_rms: f64,
}

/// The half-power analysis of a resonance curve (5.4.6).
#[derive(Debug, Serialize, ToSchema)]
pub struct HalfPowerResponse {
    /// ωmax and Xmax (refined between samples).
    pub peak: CurvePoint,
    /// ω₁ (null when the curve does not fall to Xmax/√2 below the peak).
    pub lower: Option<FrequencyOut>,
    /// ω₂ (null when it does not above).
    pub upper: Option<FrequencyOut>,
    /// Δω = ω₂ − ω₁.
    pub bandwidth: Option<FrequencyOut>,
    /// ζ ≈ Δω/(2ωmax), the half-power rule.
    pub damping_ratio: Option<f64>,
    /// ωn ≈ ωmax.
    pub natural_frequency: FrequencyOut,
    /// The exact inversion of ω₁, ω₂.
    pub exact: Option<ExactInversion>,
    pub fit: CurveFit,
    /// k = F/d (with a static test).
    pub stiffness: Option<f64>,
    /// m = k/ωn² from the fit (with a static test).
    pub mass: Option<f64>,
    /// c = 2ζ√(km) from the fit (with a static test).
    pub damping: Option<f64>,
    pub warnings: Vec<String>,
}

fn half_power_of(
    req: HalfPowerRequest,
    limits: &Limits,
    deadline: &crate::solver::Deadline,
) -> Result<HalfPowerResponse, ApiError> {
    let mut check = Check::new();
    let c = &req.response;
    let (frequency, amplitude) = (domain::values(&c.frequency), domain::values(&c.amplitude));
    let n = frequency.len();
    check.len("/response/frequency", n, 5, limits.max_frequencies);
    if amplitude.len() != n {
        check.rule(
            Rule::Sizes,
            "/response/amplitude",
            format!("has {} entries but `frequency` has {n}", amplitude.len()),
        );
    }
    if let Some(i) = crate::solver::first_not_increasing(&frequency) {
        check.rule(
            Rule::Order,
            format!("/response/frequency/{i}"),
            "frequencies must increase strictly",
        );
    }
    let static_test = req.static_test.map(|s| s.values());
    check.finish()?;
    let w: Vec<f64> = frequency.iter().map(|&f| c.unit.rad_s(f)).collect();
    let h = power::analyse(&w, &amplitude, deadline)
        .map_err(|e| ApiError::from_solver(e, |_| "/response/amplitude".into()))?;
    let (wn, z, xs, rms) = h.fit;
    let mut warnings = Vec::new();
    if h.band.is_none() {
        warnings.push("the curve does not fall to Xmax/√2 on both sides of the peak: no half-power band (ζ from the fit only)".into());
    }
    let physical = static_test.map(|(f, d)| identify::physical(wn, z, f, d));
    Ok(HalfPowerResponse {
        peak: CurvePoint {
            frequency: FrequencyOut::from_rad_s(h.peak.0),
            amplitude: h.peak.1,
        },
        lower: h.band.map(|b| FrequencyOut::from_rad_s(b.0)),
        upper: h.band.map(|b| FrequencyOut::from_rad_s(b.1)),
        bandwidth: h.band.map(|b| FrequencyOut::from_rad_s(b.1 - b.0)),
        damping_ratio: h.band.map(|b| (b.1 - b.0) / (2.0 * h.peak.0)),
        natural_frequency: FrequencyOut::from_rad_s(h.peak.0),
        exact: h.exact.map(|(w, z)| ExactInversion {
            natural_frequency: FrequencyOut::from_rad_s(w),
            damping_ratio: z,
        }),
        fit: CurveFit {
            natural_frequency: FrequencyOut::from_rad_s(wn),
            damping_ratio: z,
            static_amplitude: xs,
            residual_rms: rms,
        },
        stiffness: physical.map(|p| p.0),
        mass: physical.map(|p| p.1),
        damping: physical.map(|p| p.2),
        warnings,
    })
}

/// Natural frequency and damping from a measured resonance curve.
///
/// The half-power rule, its exact inversion, and a least-squares fit (notes
/// 5.4.6).
#[utoipa::path(post, path = "/v1/identify/half-power", tag = "identify",
    request_body(content(
        (HalfPowerRequest = "application/json"),
        (crate::api::render::ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"))),
    responses((status = 200, description = "The analysis", body = HalfPowerResponse)))]
pub async fn half_power(
    State(app): State<AppState>,
    ApiRecords(req): ApiRecords<HalfPowerRequest>,
) -> Result<Serialized<HalfPowerResponse>, ApiError> {
    app.compute_json(move |limits, deadline| half_power_of(req, limits, deadline))
        .await
}
