//! `POST /v1/harmonic`: amplitudes of harmonic motion (5.1.4).

use crate::api::Serialized;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::common::{FrequencyOut, PositiveFrequency, PositiveFrequencyDoc};
use super::domain::MagnitudeValue;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::harmonic::{KnownAmplitude, amplitudes};

/// Request as sent: one amplitude and a frequency (see [`HarmonicDoc`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicRequest {
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub displacement_amplitude: Option<MagnitudeValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub velocity_amplitude: Option<MagnitudeValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub acceleration_amplitude: Option<MagnitudeValue>,
    pub frequency: PositiveFrequency,
}

super::common::schema_as!(HarmonicRequest, HarmonicDoc);

/// From a displacement amplitude.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromDisplacement {
    /// ΔX [m].
    pub displacement_amplitude: MagnitudeValue,
    #[schema(value_type = PositiveFrequencyDoc)]
    pub frequency: PositiveFrequency,
}

/// From a velocity amplitude.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromVelocity {
    /// ΔV [m/s].
    pub velocity_amplitude: MagnitudeValue,
    #[schema(value_type = PositiveFrequencyDoc)]
    pub frequency: PositiveFrequency,
}

/// From an acceleration amplitude.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromAcceleration {
    /// ΔA [m/s²].
    pub acceleration_amplitude: MagnitudeValue,
    #[schema(value_type = PositiveFrequencyDoc)]
    pub frequency: PositiveFrequency,
}

/// Exactly one of the three amplitudes, and the frequency.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = HarmonicRequest)]
pub enum HarmonicDoc {
    Displacement(FromDisplacement),
    Velocity(FromVelocity),
    Acceleration(FromAcceleration),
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

fn known(req: &HarmonicRequest, check: &mut Check) -> Option<KnownAmplitude> {
    let given = [
        (
            "displacement_amplitude",
            req.displacement_amplitude,
            KnownAmplitude::Displacement as fn(f64) -> KnownAmplitude,
        ),
        (
            "velocity_amplitude",
            req.velocity_amplitude,
            KnownAmplitude::Velocity,
        ),
        (
            "acceleration_amplitude",
            req.acceleration_amplitude,
            KnownAmplitude::Acceleration,
        ),
    ];
    let present: Vec<_> = given.iter().filter(|g| g.1.is_some()).collect();
    match present.as_slice() {
        [(_, Some(v), make)] => Some(make(v.get())),
        [] => {
            check.fail(
                "",
                "give one of displacement_amplitude, velocity_amplitude or acceleration_amplitude",
            );
            None
        }
        _ => {
            check.fail(format!("/{}", present[1].0), "give only one amplitude");
            None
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
        let mut check = Check::new();
        let k = known(&req, &mut check);
        let w = req.frequency.rad_s(&mut check, "/frequency");
        let a = amplitudes(check.finish_with(k)?, w);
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
