//! `POST /v1/harmonic`: amplitudes of harmonic motion (5.1.4).

use crate::api::Serialized;
use axum::extract::State;
use serde::Serialize;
use utoipa::ToSchema;

use super::AppState;
use super::common::{FrequencyOut, PositiveFrequency};
use super::domain::MagnitudeValue;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::solver::harmonic::{KnownAmplitude, amplitudes};

crate::api::shapes::one_of! {
    /// Exactly one of the three amplitudes, and the frequency.
    pub enum HarmonicRequest from HarmonicFields {
        fields {
            displacement_amplitude: MagnitudeValue,
            velocity_amplitude: MagnitudeValue,
            acceleration_amplitude: MagnitudeValue,
            frequency: PositiveFrequency,
        }
        /// From a displacement amplitude.
        Displacement(FromDisplacement) given(displacement_amplitude) {
            /// ΔX [m].
            displacement_amplitude: MagnitudeValue,
            frequency: PositiveFrequency,
        }
        /// From a velocity amplitude.
        Velocity(FromVelocity) given(velocity_amplitude) {
            /// ΔV [m/s].
            velocity_amplitude: MagnitudeValue,
            frequency: PositiveFrequency,
        }
        /// From an acceleration amplitude.
        Acceleration(FromAcceleration) given(acceleration_amplitude) {
            /// ΔA [m/s²].
            acceleration_amplitude: MagnitudeValue,
            frequency: PositiveFrequency,
        }
    }
}

/// All three amplitudes of x = ΔX sin(ωt + φ).
#[derive(Debug, Serialize, ToSchema)]
pub struct HarmonicResponse {
    /// ΔX [m].
    pub displacement_amplitude: f64,
    /// ΔV = ωΔX [m/s].
    pub velocity_amplitude: f64,
    /// ΔA = ω²ΔX [m/s²].
    pub acceleration_amplitude: f64,
    pub frequency: FrequencyOut,
    /// T = 2π/ω [s].
    pub period_s: f64,
}

impl HarmonicRequest {
    /// The amplitude given and ω [rad/s].
    fn known(&self) -> (KnownAmplitude, f64) {
        match self {
            HarmonicRequest::Displacement(d) => (
                KnownAmplitude::Displacement(d.displacement_amplitude.get()),
                d.frequency.rad_s(),
            ),
            HarmonicRequest::Velocity(v) => (
                KnownAmplitude::Velocity(v.velocity_amplitude.get()),
                v.frequency.rad_s(),
            ),
            HarmonicRequest::Acceleration(a) => (
                KnownAmplitude::Acceleration(a.acceleration_amplitude.get()),
                a.frequency.rad_s(),
            ),
        }
    }
}

/// Displacement, velocity and acceleration amplitudes from any one of them.
#[utoipa::path(post, path = "/v1/harmonic", tag = "sdof",
    request_body = HarmonicRequest,
    responses((status = 200, description = "The three amplitudes", body = HarmonicResponse)))]
pub async fn harmonic(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<HarmonicRequest>,
) -> Result<Serialized<HarmonicResponse>, ApiError> {
    app.compute_json(move |_, _| {
        let (known, w) = req.known();
        let a = amplitudes(known, w);
        for v in [a.displacement, a.velocity, a.acceleration] {
            crate::solver::finite("amplitude", v)?;
        }
        Ok(HarmonicResponse {
            displacement_amplitude: a.displacement,
            velocity_amplitude: a.velocity,
            acceleration_amplitude: a.acceleration,
            frequency: FrequencyOut::from_rad_s(w),
            period_s: std::f64::consts::TAU / w,
        })
    })
    .await
}
