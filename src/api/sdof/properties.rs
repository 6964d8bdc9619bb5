//! `POST /v1/sdof/properties`: ωn, ζ, ωd, Q, δ and the regime (5.2–5.3).

use crate::api::Serialized;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::{SdofInput, System};
use super::*;
use crate::api::AppState;
use crate::api::common::FrequencyOut;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::sdof::{self as solver};

/// `POST /v1/sdof/properties` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PropertiesRequest {
    pub system: SdofInput,
}

/// The resonance peak of the force-excited magnification.
#[derive(Debug, Serialize, ToSchema)]
pub struct ForcePeak {
    /// ωmax = ωn√(1 − 2ζ²).
    pub frequency: FrequencyOut,
    /// Mmax = 1/(2ζ√(1 − ζ²)) (dimensionless).
    pub magnification: f64,
}

/// Properties of an SDOF system (5.3–5.4).
#[derive(Debug, Serialize, ToSchema)]
pub struct PropertiesResponse {
    /// Undamped natural frequency ωn = √(k/m).
    pub natural_frequency: FrequencyOut,
    /// Undamped natural period 2π/ωn [s].
    pub period_s: f64,
    /// ζ = c/(2√(km)) (dimensionless).
    pub damping_ratio: f64,
    pub regime: RegimeOut,
    /// ωd = ωn√(1 − ζ²) when ζ < 1, else null.
    pub damped_natural_frequency: Option<FrequencyOut>,
    /// Damped period 2π/ωd [s] when ζ < 1, else null.
    pub damped_period_s: Option<f64>,
    /// δ = 2πζ/√(1 − ζ²) while ζ < 1 (0 when undamped); null when ζ ≥ 1,
    /// where the motion does not oscillate (no decrement exists).
    pub log_decrement: Option<f64>,
    /// Q = 1/(2ζ); null when undamped, where it is unbounded.
    pub quality_factor: Option<f64>,
    /// Peak of the force magnification; null when ζ ≥ 1/√2 (the curve falls
    /// from r = 0, no interior maximum) or ζ = 0 (unbounded at r = 1).
    pub peak: Option<ForcePeak>,
    /// c_c = 2√(km) [N·s/m], when the stiffness is known.
    pub critical_damping: Option<f64>,
    /// m [kg] (in the modal form k/ωn², when the stiffness is known).
    pub mass: Option<f64>,
    /// k [N/m], when known.
    pub stiffness: Option<f64>,
    /// c [N·s/m] (in the modal form 2ζ√(km), when the stiffness is known).
    pub damping: Option<f64>,
}

fn properties_of(system: &System) -> Result<PropertiesResponse, ApiError> {
    let p = solver::properties(&system.sdof);
    let critical = match (system.mass, system.stiffness) {
        (Some(m), Some(k)) => Some(solver::critical_damping(m, k)?),
        _ => None,
    };
    Ok(PropertiesResponse {
        natural_frequency: FrequencyOut::from_rad_s(p.omega_n),
        period_s: p.period,
        damping_ratio: p.zeta,
        regime: p.regime.into(),
        damped_natural_frequency: p.omega_d.map(FrequencyOut::from_rad_s),
        damped_period_s: p.omega_d.map(|w| std::f64::consts::TAU / w),
        log_decrement: p.log_decrement,
        quality_factor: p.quality_factor,
        peak: p.peak.map(|(w, m)| ForcePeak {
            frequency: FrequencyOut::from_rad_s(w),
            magnification: m,
        }),
        critical_damping: critical,
        mass: system.mass,
        stiffness: system.stiffness,
        damping: system.damping,
    })
}

/// Natural frequency, damping ratio, regime, log decrement, Q and peak.
#[utoipa::path(post, path = "/v1/sdof/properties", tag = "sdof",
    request_body = PropertiesRequest,
    responses((status = 200, description = "Properties of the system", body = PropertiesResponse)))]
pub async fn properties(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<PropertiesRequest>,
) -> Result<Serialized<PropertiesResponse>, ApiError> {
    app.compute_json(move |_, _| {
        let mut check = Check::new();
        let system = req.system.check(&mut check, "/system");
        properties_of(&check.finish_with(system)?)
    })
    .await
}
