//! `POST /v1/sdof/free-response`: free vibration from initial conditions (5.2.2, 5.3.1).

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::SdofInput;
use super::*;
use crate::api::AppState;
use crate::api::common::{FrequencyOut, TimeGrid};
use crate::api::domain::SignedValue;
use crate::api::render::{Accept, ArrowStream, Column, Columnar, Table};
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

impl Columnar for FreeResponseResponse {
    fn take_columns(&mut self) -> Table {
        Table::new(vec![
            Column::field("time_s", "s", std::mem::take(&mut self.time_s)),
            Column::field("displacement", "m", std::mem::take(&mut self.displacement)),
            Column::field("velocity", "m/s", std::mem::take(&mut self.velocity)),
            Column::field(
                "acceleration",
                "m/s²",
                std::mem::take(&mut self.acceleration),
            ),
        ])
    }
}

/// Free vibration from initial conditions, in every damping regime.
///
/// JSON, or its series as `text/csv`, an Arrow stream or an SVG plot.
#[utoipa::path(post, path = "/v1/sdof/free-response", tag = "sdof",
    request_body = FreeResponseRequest,
    responses((status = 200, description = "The motion on the time grid",
        content(
            (FreeResponseResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn free_response(
    State(app): State<AppState>,
    accept: Accept,
    ApiJson(req): ApiJson<FreeResponseRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| {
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
                damped_natural_frequency: sys
                    .damped_natural_frequency()
                    .map(FrequencyOut::from_rad_s),
                amplitude,
                phase_rad: phase,
                time_s: times,
                displacement,
                velocity,
                acceleration,
            })
        },
        Some(figure),
    )
    .await
}

/// x, ẋ and ẍ against time.
fn figure(r: &FreeResponseResponse) -> crate::api::render::Figure {
    crate::api::figures::time_figure(
        format!(
            "SDOF free response: ωn = {:.4} Hz, ζ = {:.4}",
            r.natural_frequency.hz, r.damping_ratio
        ),
        &r.time_s,
        vec![
            (
                "Displacement [m]",
                vec![("x".into(), r.displacement.as_slice())],
            ),
            ("Velocity [m/s]", vec![("ẋ".into(), r.velocity.as_slice())]),
            (
                "Acceleration [m/s²]",
                vec![("ẍ".into(), r.acceleration.as_slice())],
            ),
        ],
    )
}
