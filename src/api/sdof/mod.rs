//! `/v1/sdof/*`: properties, free and forced response, sweeps (5.2–5.5).

pub mod input;

use crate::api::Serialized;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use self::input::{ExcitationDoc, ExcitationInput, SdofDoc, SdofInput, SweepExcitationDoc, System};
use super::AppState;
use super::common::{
    FrequencyGrid, FrequencyGridDoc, FrequencyOut, QuantityInput, TimeGrid, TimeGridDoc,
};
use super::domain::SignedValue;
use super::render::{self, Curve, Figure, Marker, Panel, Table};
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::sdof::forced::{self, SteadyState};
use crate::solver::sdof::free::{self, Motion};
use crate::solver::sdof::sweep::{self, Quantity};
use crate::solver::sdof::{self as solver, Regime};

/// Damping regime.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RegimeOut {
    Undamped,
    Underdamped,
    CriticallyDamped,
    Overdamped,
}

impl From<Regime> for RegimeOut {
    fn from(r: Regime) -> Self {
        match r {
            Regime::Undamped => Self::Undamped,
            Regime::Underdamped => Self::Underdamped,
            Regime::CriticallyDamped => Self::CriticallyDamped,
            Regime::Overdamped => Self::Overdamped,
        }
    }
}

/// Maps a solver parameter name to its place in an SDOF request.
fn sdof_pointer(param: &str) -> String {
    match param {
        "frequency" => "/excitation/frequency".into(),
        other => format!("/system/{other}"),
    }
}

// ---------------------------------------------------------------- properties

/// `POST /v1/sdof/properties` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PropertiesRequest {
    #[schema(value_type = SdofDoc)]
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
    /// δ = 2πζ/√(1 − ζ²), underdamped only.
    pub log_decrement: Option<f64>,
    /// Q = 1/(2ζ), null when undamped.
    pub quality_factor: Option<f64>,
    /// Peak of the force magnification, null when ζ ≥ 1/√2 or ζ = 0.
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
        check.finish()?;
        properties_of(&system.ok_or_else(|| ApiError::internal("unchecked system"))?)
    })
    .await
}

// ------------------------------------------------------------- free response

/// Initial conditions x(0), ẋ(0).
#[derive(Debug, Clone, Copy, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// x(0) [m]; default 0 for a free response, C for a forced one.
    pub displacement: Option<SignedValue>,
    /// ẋ(0) [m/s]; default 0.
    pub velocity: Option<SignedValue>,
}

impl Initial {
    /// (x(0), ẋ(0)), x(0) defaulting to `default_x` and ẋ(0) to 0.
    fn or(&self, default_x: f64) -> (f64, f64) {
        let x = self.displacement.map_or(default_x, SignedValue::get);
        (x, self.velocity.map_or(0.0, SignedValue::get))
    }
}

/// `POST /v1/sdof/free-response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FreeResponseRequest {
    #[schema(value_type = SdofDoc)]
    pub system: SdofInput,
    pub initial: Initial,
    /// Equilibrium position C [m]; default 0.
    pub equilibrium: Option<SignedValue>,
    #[schema(value_type = TimeGridDoc)]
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
        check.finish()?;
        let system = system.ok_or_else(|| ApiError::internal("unchecked system"))?;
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

// ----------------------------------------------------------- forced response

/// `POST /v1/sdof/forced-response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ForcedResponseRequest {
    #[schema(value_type = SdofDoc)]
    pub system: SdofInput,
    #[schema(value_type = ExcitationDoc)]
    pub excitation: ExcitationInput,
    /// Initial conditions; default at rest at the equilibrium C.
    pub initial: Option<Initial>,
    /// Equilibrium position C [m]; default 0.
    pub equilibrium: Option<SignedValue>,
    /// With a time grid the full solution is returned too.
    #[schema(value_type = Option<TimeGridDoc>)]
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
    pub steady_state: SteadyStateOut,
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
    /// C + X₀ sin(ωt + φ) [m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady_displacement: Option<Vec<f64>>,
    /// x_h(t) = x − (C + x_p) [m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient_displacement: Option<Vec<f64>>,
}

/// Response to a harmonic force, base motion or rotating unbalance.
#[utoipa::path(post, path = "/v1/sdof/forced-response", tag = "sdof",
    request_body = ForcedResponseRequest,
    responses((status = 200, description = "Steady state (and full solution)", body = ForcedResponseResponse)))]
pub async fn forced_response(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<ForcedResponseRequest>,
) -> Result<Serialized<ForcedResponseResponse>, ApiError> {
    app.compute_json(move |limits, deadline| {
        let mut check = Check::new();
        let system = req.system.check(&mut check, "/system");
        let excited = req
            .excitation
            .check(&mut check, "/excitation", "/system", system, false);
        let c = req.equilibrium.map_or(0.0, SignedValue::get);
        let (x0, v0) = req.initial.unwrap_or_default().or(c);
        let times = req
            .time
            .as_ref()
            .map(|t| t.expand(&mut check, "/time", limits));
        check.finish()?;
        let e = excited.ok_or_else(|| ApiError::internal("unchecked excitation"))?;
        let sys = e.system.sdof;
        let err = |e| ApiError::from_solver(e, sdof_pointer);
        let mut out = ForcedResponseResponse {
            steady_state: forced::steady_state(&sys, &e.drive).map_err(err)?.into(),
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
    })
    .await
}

// --------------------------------------------------------------------- sweep

/// `POST /v1/sdof/sweep` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    #[schema(value_type = SdofDoc)]
    pub system: SdofInput,
    #[schema(value_type = SweepExcitationDoc)]
    pub excitation: ExcitationInput,
    #[schema(value_type = FrequencyGridDoc)]
    pub frequencies: FrequencyGrid,
    /// Default `displacement`.
    pub quantity: Option<QuantityInput>,
}

/// The exact maximum of the swept curve.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepPeak {
    pub frequency: FrequencyOut,
    /// Amplitude of the swept quantity there [m, m/s or m/s²].
    pub amplitude: f64,
    /// Dimensionless rᵖ·M there.
    pub magnification: f64,
}

/// Half-power points (5.4.6): where the curve is its peak / √2.
#[derive(Debug, Serialize, ToSchema)]
pub struct HalfPower {
    pub lower: FrequencyOut,
    pub upper: FrequencyOut,
    /// upper − lower.
    pub bandwidth: FrequencyOut,
}

/// A frequency sweep of the steady state.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepResponse {
    pub quantity: QuantityInput,
    /// ωn seen by the excitation (for a rotor: of mass plus rotor).
    pub natural_frequency: FrequencyOut,
    /// ζ seen by the excitation (dimensionless).
    pub damping_ratio: f64,
    /// The grid's angular frequencies [rad/s].
    pub frequency_rad_s: Vec<f64>,
    /// The grid's frequencies [Hz].
    pub frequency_hz: Vec<f64>,
    /// r = ω/ωn.
    pub frequency_ratio: Vec<f64>,
    /// Dimensionless rᵖ·M(r, ζ) (p = 0, 1, 2 for displacement, velocity,
    /// acceleration): amplitude / (K·A·ωnᵖ); null where an undamped system
    /// is driven exactly at ωn.
    pub magnification: Vec<Option<f64>>,
    /// Amplitude of the quantity [m, m/s or m/s²] (null as above).
    pub amplitude: Vec<Option<f64>>,
    /// Phase of the quantity relative to the excitation, in (−π, π] [rad]
    /// (null as above).
    pub phase_rad: Vec<Option<f64>>,
    /// Exact interior maximum, null when undamped or when there is none.
    pub peak: Option<SweepPeak>,
    /// Exact half-power points, null unless both exist.
    pub half_power: Option<HalfPower>,
}

fn sweep_of(
    req: SweepRequest,
    limits: &super::common::Limits,
    deadline: &crate::solver::Deadline,
) -> Result<SweepResponse, ApiError> {
    let mut check = Check::new();
    let system = req.system.check(&mut check, "/system");
    let excited = req
        .excitation
        .check(&mut check, "/excitation", "/system", system, true);
    let omegas = req.frequencies.expand(&mut check, "/frequencies", limits);
    check.finish()?;
    let e = excited.ok_or_else(|| ApiError::internal("unchecked excitation"))?;
    let (sys, drive) = (e.system.sdof, e.drive);
    let quantity = req.quantity.unwrap_or_default();
    let q: Quantity = quantity.into();
    let scale = drive.gain * drive.amplitude;
    let c = sweep::curves(&sys, drive.kind, scale, q, &omegas, deadline)
        .map_err(|e| ApiError::from_solver(e, sdof_pointer))?;
    let unit = scale * sys.omega_n.powi(q.power());
    let peak = sweep::peak(&sys, drive.kind, q).map(|p| SweepPeak {
        frequency: FrequencyOut::from_rad_s(p.omega),
        amplitude: unit * p.magnification,
        magnification: p.magnification,
    });
    let half_power = sweep::half_power(&sys, drive.kind, q).map(|(lo, hi)| HalfPower {
        lower: FrequencyOut::from_rad_s(lo),
        upper: FrequencyOut::from_rad_s(hi),
        bandwidth: FrequencyOut::from_rad_s(hi - lo),
    });
    Ok(SweepResponse {
        quantity,
        natural_frequency: FrequencyOut::from_rad_s(sys.omega_n),
        damping_ratio: sys.zeta,
        frequency_hz: omegas
            .iter()
            .map(|&w| crate::solver::rad_s_to_hz(w))
            .collect(),
        frequency_rad_s: omegas,
        frequency_ratio: c.frequency_ratio,
        magnification: c.magnification,
        amplitude: c.amplitude,
        phase_rad: c.phase,
        peak,
        half_power,
    })
}

fn sweep_table(s: &SweepResponse) -> Table {
    let col = |name: &str, v: &[f64]| (name.to_owned(), v.iter().map(|&x| Some(x)).collect());
    let opt = |name: &str, v: &[Option<f64>]| (name.to_owned(), v.to_vec());
    Table::new(vec![
        col("frequency_hz", &s.frequency_hz),
        col("frequency_rad_s", &s.frequency_rad_s),
        col("frequency_ratio", &s.frequency_ratio),
        opt("magnification", &s.magnification),
        opt("amplitude", &s.amplitude),
        opt("phase_rad", &s.phase_rad),
    ])
}

fn sweep_figure(s: &SweepResponse) -> Figure {
    let pts = |y: &[Option<f64>]| {
        s.frequency_hz
            .iter()
            .zip(y)
            .filter_map(|(&x, y)| y.map(|y| (x, y)))
            .collect()
    };
    let markers = s
        .peak
        .iter()
        .filter(|p| {
            let (lo, hi) = (s.frequency_hz.first(), s.frequency_hz.last());
            matches!((lo, hi), (Some(&a), Some(&b)) if p.frequency.hz >= a.min(b) && p.frequency.hz <= a.max(b))
        })
        .map(|p| Marker {
            label: format!("peak {:.4} Hz, M = {:.4}", p.frequency.hz, p.magnification),
            x: p.frequency.hz,
            y: p.magnification,
        })
        .collect();
    let name = match s.quantity {
        QuantityInput::Displacement => "Magnification M",
        QuantityInput::Velocity => "r·M",
        QuantityInput::Acceleration => "r²·M",
    };
    Figure {
        title: format!(
            "SDOF sweep: ωn = {:.4} Hz, ζ = {:.4}",
            s.natural_frequency.hz, s.damping_ratio
        ),
        x_label: "Frequency [Hz]".into(),
        log_x: render::wants_log(s.frequency_hz.iter().copied()),
        panels: vec![
            Panel {
                y_label: format!("{name} [-]"),
                curves: vec![Curve {
                    name: name.into(),
                    points: pts(&s.magnification),
                }],
                markers,
                log_y: render::wants_log(s.magnification.iter().flatten().copied()),
            },
            Panel {
                y_label: "Phase [rad]".into(),
                curves: vec![Curve {
                    name: "phase".into(),
                    points: pts(&s.phase_rad),
                }],
                markers: Vec::new(),
                log_y: false,
            },
        ],
    }
}

/// SDOF steady-state response over a frequency grid.
///
/// With exact peak and half-power points; JSON, or `Accept: image/svg+xml` /
/// `text/csv`.
#[utoipa::path(post, path = "/v1/sdof/sweep", tag = "sdof",
    request_body = SweepRequest,
    responses((status = 200, description = "The swept curves",
        content(
            (SweepResponse = "application/json"),
            (String = "image/svg+xml"),
            (String = "text/csv")))))]
pub async fn sweep(
    State(app): State<AppState>,
    headers: HeaderMap,
    ApiJson(req): ApiJson<SweepRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &headers,
        move |limits, deadline| sweep_of(req, limits, deadline),
        sweep_table,
        sweep_figure,
    )
    .await
}
