//! `POST /v1/sdof/free-response`: free vibration from initial conditions (5.2.2, 5.3.1).

use crate::api::Serialized;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::SdofInput;
use super::*;
use crate::api::AppState;
use crate::api::common::{FrequencyOut, TimeGrid};
use crate::api::domain::SignedValue;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::sdof::free::{self, Motion};

/// `POST /v1/sdof/free-response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FreeResponseRequest {
    pub system: SdofInput,
    pub initial: Initial,
    /// Equilibrium position C [m]; default 0.
    pub equilibrium: Option<SignedValue>,
    pub time: TimeGrid,
}

/// Free response x(t) (5.2.2, 5.3.1).
#[derive(Debug, Serialize, ToSchema)]
pub struct FreeResponseResponse {
    pub regime: RegimeOut,
    /// Undamped natural frequency ωn.
    pub natural_frequency: FrequencyOut,
    /// Damping ratio ζ (dimensionless).
    pub damping_ratio: f64,
    /// ωd when ζ < 1, else null.
    pub damped_natural_frequency: Option<FrequencyOut>,
    /// Undamped only: X₀ in x = C + X₀ sin(ωn t + φ) [m].
    pub amplitude: Option<f64>,
    /// Undamped only: φ = atan2((x₀ − C)ωn, v₀) [rad].
    pub phase_rad: Option<f64>,
    /// Instants [s].
    pub time_s: Vec<f64>,
    /// x(t) [m].
    pub displacement: Vec<f64>,
    /// ẋ(t) [m/s].
    pub velocity: Vec<f64>,
    /// ẍ(t) [m/s²].
    pub acceleration: Vec<f64>,
}

/// Free vibration from initial conditions, in every damping regime.
#[utoipa::path(post, path = "/v1/sdof/free-response", tag = "sdof",
    request_body = FreeResponseRequest,
    responses((status = 200, description = "The motion on the time grid", body = FreeResponseResponse)))]
pub async fn free_response(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<FreeResponseRequest>,
) -> Result<Serialized<FreeResponseResponse>, ApiError> {
    app.compute_json(move |limits, deadline| {
        let mut check = Check::new();
        let system = req.system.check(&mut check, "/system");
        let c = req.equilibrium.map_or(0.0, SignedValue::get);
        let (x0, v0) = req.initial.or(0.0);
        let times = req.time.expand(&mut check, "/time", limits);
        let system = check.finish_with(system)?;
        let sys = system.sdof;
        let Motion {
            displacement,
            velocity,
            acceleration,
        } = free::free_response(&sys, x0, v0, c, &times, deadline)
            .map_err(|e| ApiError::from_solver(e, sdof_pointer))?;
        let (amplitude, phase) = if sys.zeta == 0.0 {
            let (a, p) = free::undamped_amplitude_phase(sys.omega_n, x0, v0, c);
            (Some(a), Some(p))
        } else {
            (None, None)
        };
        Ok(FreeResponseResponse {
            regime: sys.regime().into(),
            natural_frequency: FrequencyOut::from_rad_s(sys.omega_n),
            damping_ratio: sys.zeta,
            damped_natural_frequency: sys.damped_natural_frequency().map(FrequencyOut::from_rad_s),
            amplitude,
            phase_rad: phase,
            time_s: times,
            displacement,
            velocity,
            acceleration,
        })
    })
    .await
}
