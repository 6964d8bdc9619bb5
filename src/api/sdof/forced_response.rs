//! `POST /v1/sdof/forced-response`: the harmonic steady state and the full solution (5.4).

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::{ExcitationInput, SdofInput};
use super::*;
use crate::api::AppState;
use crate::api::common::{FrequencyOut, TimeGrid};
use crate::api::domain::SignedValue;
use crate::api::render::{Accept, ArrowStream, Column, Columnar, Table};
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::sdof::forced::{self, Particular, SteadyState};

/// `POST /v1/sdof/forced-response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ForcedResponseRequest {
    pub system: SdofInput,
    pub excitation: ExcitationInput,
    /// Initial conditions; default at rest at the equilibrium C.
    pub initial: Option<Initial>,
    /// Equilibrium position C [m]; default 0.
    pub equilibrium: Option<SignedValue>,
    /// With a time grid the full solution is returned too.
    pub time: Option<TimeGrid>,
}

/// Schema of a phase in [−π, 0] [rad].
fn lagging_phase() -> utoipa::openapi::Object {
    utoipa::openapi::ObjectBuilder::new()
        .schema_type(utoipa::openapi::Type::Number)
        .minimum(Some(-std::f64::consts::PI))
        .maximum(Some(0.0))
        .description(Some(
            "φ ∈ [−π, 0] [rad] (−π exactly only undamped above resonance)",
        ))
        .build()
}

/// Steady state x = C + X₀ sin(ωt + φ) (5.4.3).
#[derive(Debug, Serialize, ToSchema)]
pub struct SteadyStateOut {
    /// X₀ = K·A·M [m].
    pub amplitude: f64,
    /// M(ω/ωn, ζ) (dimensionless).
    pub magnification: f64,
    #[schema(schema_with = lagging_phase)]
    pub phase_rad: f64,
    /// r = ω/ωn.
    pub frequency_ratio: f64,
    /// K: 1/k [m/N] (force), 1 (base), m₀/(m + m₀) (rotor).
    pub static_gain: f64,
}

impl From<SteadyState> for SteadyStateOut {
    fn from(s: SteadyState) -> Self {
        Self {
            amplitude: s.amplitude,
            magnification: s.magnification,
            phase_rad: s.phase,
            frequency_ratio: s.frequency_ratio,
            static_gain: s.static_gain,
        }
    }
}

/// Forced response: steady state, and with `time` the full solution.
#[derive(Debug, Serialize, ToSchema)]
pub struct ForcedResponseResponse {
    /// Null when an undamped system is driven exactly at its natural
    /// frequency: there is no steady state (see `resonant_growth_m_s`).
    pub steady_state: Option<SteadyStateOut>,
    /// At an undamped resonance, the rate c = K·A·ωn/2 [m/s] at which the
    /// amplitude grows: x_p = −c t cos ωn t (the full solution with `time`
    /// follows it). Null otherwise.
    pub resonant_growth_m_s: Option<f64>,
    /// ωn seen by the excitation (for a rotor: of mass plus rotor).
    pub natural_frequency: FrequencyOut,
    /// ζ seen by the excitation (dimensionless).
    pub damping_ratio: f64,
    pub regime: RegimeOut,
    /// Instants [s] (with `time`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_s: Option<Vec<f64>>,
    /// Full solution x(t) = C + x_p + x_h from the initial conditions [m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub displacement: Option<Vec<f64>>,
    /// ẋ(t) of the full solution [m/s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// ẍ(t) of the full solution [m/s²].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<Vec<f64>>,
    /// C + x_p [m]: C + X₀ sin(ωt + φ), or at an undamped resonance the
    /// growing C − c t cos ωn t.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady_displacement: Option<Vec<f64>>,
    /// x_h(t) = x − (C + x_p) [m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient_displacement: Option<Vec<f64>>,
}

impl Columnar for ForcedResponseResponse {
    /// The series of the full solution (no rows without `time`).
    fn take_columns(&mut self) -> Table {
        let col =
            |name, unit, v: &mut Option<Vec<f64>>| v.take().map(|v| Column::field(name, unit, v));
        Table::new(
            [
                col("time_s", "s", &mut self.time_s),
                col("displacement", "m", &mut self.displacement),
                col("velocity", "m/s", &mut self.velocity),
                col("acceleration", "m/s²", &mut self.acceleration),
                col("steady_displacement", "m", &mut self.steady_displacement),
                col(
                    "transient_displacement",
                    "m",
                    &mut self.transient_displacement,
                ),
            ]
            .into_iter()
            .flatten()
            .collect(),
        )
    }
}

/// Response to a harmonic force, base motion or rotating unbalance.
///
/// JSON, or (with `time`) its series as `text/csv`, an Arrow stream or an SVG plot.
#[utoipa::path(post, path = "/v1/sdof/forced-response", tag = "sdof",
    request_body = ForcedResponseRequest,
    responses((status = 200, description = "Steady state (and full solution)",
        content(
            (ForcedResponseResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn forced_response(
    State(app): State<AppState>,
    accept: Accept,
    ApiJson(req): ApiJson<ForcedResponseRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| {
            let mut check = Check::new();
            let system = req.system.check(&mut check, "/system");
            let (load, omega) = req.excitation.load();
            let excited = load.check(&mut check, ("/excitation", "/system"), system, omega);
            let c = req.equilibrium.map_or(0.0, SignedValue::get);
            let (x0, v0) = req.initial.unwrap_or_default().or(c);
            let times = req
                .time
                .as_ref()
                .map(|t| t.expand(&mut check, "/time", limits));
            let e = check.finish_with(excited)?;
            let sys = e.system.sdof;
            let err = |e| ApiError::from_solver(e, sdof_pointer);
            let particular = forced::particular(&sys, &e.drive).map_err(err)?;
            let (steady_state, resonant_growth_m_s) = match particular {
                Particular::Steady(ss) => (Some(ss.into()), None),
                Particular::Resonant { growth } => (None, Some(growth)),
            };
            let mut out = ForcedResponseResponse {
                steady_state,
                resonant_growth_m_s,
                natural_frequency: FrequencyOut::from_rad_s(sys.omega_n),
                damping_ratio: sys.zeta,
                regime: sys.regime().into(),
                time_s: None,
                displacement: None,
                velocity: None,
                acceleration: None,
                steady_displacement: None,
                transient_displacement: None,
            };
            if let Some(times) = times {
                let fm = forced::forced_response(&sys, &e.drive, x0, v0, c, &times, deadline)
                    .map_err(err)?;
                out.time_s = Some(times);
                out.displacement = Some(fm.total.displacement);
                out.velocity = Some(fm.total.velocity);
                out.acceleration = Some(fm.total.acceleration);
                out.steady_displacement = Some(fm.steady_displacement);
                out.transient_displacement = Some(fm.transient_displacement);
            }
            Ok(out)
        },
        Some(figure),
    )
    .await
}

/// The full solution with its steady and transient parts, ẋ and ẍ, against
/// time; without `time`, the answer's steady state X₀ sin(ωt + φ) about C
/// over two periods.
fn figure(r: &ForcedResponseResponse) -> crate::api::render::Figure {
    if let (None, Some(s)) = (&r.time_s, &r.steady_state) {
        let w = s.frequency_ratio * r.natural_frequency.rad_s;
        let t: Vec<f64> = crate::solver::grid::linspace(0.0, 2.0 * crate::solver::TAU / w, 401);
        let x: Vec<f64> = t
            .iter()
            .map(|t| s.amplitude * (w * t + s.phase_rad).sin())
            .collect();
        return crate::api::figures::time_figure(
            format!(
                "Steady state: X₀ = {:.6} m, φ = {:.4} rad",
                s.amplitude, s.phase_rad
            ),
            &t,
            vec![("x − C [m]", vec![("X₀ sin(ωt + φ)".into(), x.as_slice())])],
        );
    }
    let time = r.time_s.as_deref().unwrap_or_default();
    use crate::api::figures::named;
    crate::api::figures::time_figure(
        format!(
            "SDOF forced response: ωn = {:.4} Hz, ζ = {:.4}",
            r.natural_frequency.hz, r.damping_ratio
        ),
        time,
        vec![
            (
                "Displacement [m]",
                named(vec![
                    ("x", r.displacement.as_deref()),
                    ("steady", r.steady_displacement.as_deref()),
                    ("transient", r.transient_displacement.as_deref()),
                ]),
            ),
            ("Velocity [m/s]", named(vec![("ẋ", r.velocity.as_deref())])),
            (
                "Acceleration [m/s²]",
                named(vec![("ẍ", r.acceleration.as_deref())]),
            ),
        ],
    )
}
