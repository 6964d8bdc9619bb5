//! `POST /v1/design/suspension`: a base-excited isolation design (5.4.7).

use crate::api::Serialized;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::AppState;
use crate::api::common::{FrequencyOut, PositiveFrequency};
use crate::api::domain::{Magnification, Mass, PeakMagnification};
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::solver::design::suspension as isolation;

/// The second condition of a suspension design: at `frequency` and above,
/// M ≤ `max_magnification`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SuspensionLimit {
    pub frequency: PositiveFrequency,
    /// M₁ = X/Y allowed at that frequency and above.
    pub max_magnification: Magnification,
}

/// `POST /v1/design/suspension` request (5.4.7 Example 3).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SuspensionRequest {
    /// m [kg].
    pub mass: Mass,
    /// M_max = X/Y not to be exceeded at any frequency.
    pub max_magnification: PeakMagnification,
    pub limit: SuspensionLimit,
}

/// A base-excited isolation design meeting both conditions exactly.
#[derive(Debug, Serialize, ToSchema)]
pub struct SuspensionResponse {
    /// ζ, the least damping ratio meeting `max_magnification`.
    pub damping_ratio: f64,
    /// ωn, the largest natural frequency meeting `limit` with that ζ.
    pub natural_frequency: FrequencyOut,
    /// k = mωn² [N/m].
    pub stiffness: f64,
    /// c = 2ζ√(km) [N·s/m].
    pub damping: f64,
    /// max_ω M with the design (= max_magnification).
    pub peak_magnification: f64,
    /// Where the peak is.
    pub peak_frequency: FrequencyOut,
    /// M at the limit frequency (= limit.max_magnification).
    pub limit_magnification: f64,
}

fn suspension_of(req: SuspensionRequest) -> Result<SuspensionResponse, ApiError> {
    let m = req.mass.get();
    let mmax = req.max_magnification.get();
    let w1 = req.limit.frequency.rad_s();
    let m1 = req.limit.max_magnification.get();
    let d = isolation::design(m, mmax, w1, m1).map_err(|e| {
        ApiError::from_solver(e, |p| match p {
            "limit" => "/limit/max_magnification".into(),
            other => format!("/{other}"),
        })
    })?;
    Ok(SuspensionResponse {
        damping_ratio: d.damping_ratio,
        natural_frequency: FrequencyOut::from_rad_s(d.natural_frequency),
        stiffness: d.stiffness,
        damping: d.damping,
        peak_magnification: d.peak_magnification,
        peak_frequency: FrequencyOut::from_rad_s(
            d.natural_frequency * isolation::peak_ratio(d.damping_ratio),
        ),
        limit_magnification: d.limit_magnification,
    })
}

/// Designs a base-excited suspension for a peak and a limit.
///
/// The least damping meeting a peak magnification, then the softest-needed
/// spring meeting a limit at and above a frequency (notes 5.4.7 Example 3,
/// solved exactly).
#[utoipa::path(post, path = "/v1/design/suspension", tag = "design",
    request_body = SuspensionRequest,
    responses((status = 200, description = "The suspension", body = SuspensionResponse)))]
pub async fn suspension(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<SuspensionRequest>,
) -> Result<Serialized<SuspensionResponse>, ApiError> {
    app.compute_json(move |_, _| suspension_of(req)).await
}
