//! `POST /v1/sdof/sweep`: response curves, peaks and half-power points (5.4.3, 5.4.6).

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::input::{SdofInput, SweepExcitation};
use super::*;
use crate::api::AppState;
use crate::api::common::{FrequencyGrid, FrequencyOut, QuantityInput};
use crate::api::render::{self, Accept, Column, Curve, Figure, Marker, Panel, Table};
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::sdof::sweep::{self, Quantity};

/// `POST /v1/sdof/sweep` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    pub system: SdofInput,
    pub excitation: SweepExcitation,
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
    /// Phase of the quantity relative to the excitation [rad], lagging:
    /// φ + pπ/2 with φ ∈ [−π, 0] the displacement's, so in [−π, 0]
    /// (displacement), [−π/2, π/2] (velocity) or [0, π] (acceleration);
    /// −π above resonance when undamped, the limit as ζ → 0 (null as above).
    pub phase_rad: Vec<Option<f64>>,
    /// Exact interior maximum, null when undamped or when there is none.
    pub peak: Option<SweepPeak>,
    /// Exact half-power points, null unless both exist.
    pub half_power: Option<HalfPower>,
}

fn sweep_of(
    req: SweepRequest,
    limits: &crate::api::common::Limits,
    deadline: &crate::solver::Deadline,
) -> Result<SweepResponse, ApiError> {
    let mut check = Check::new();
    let system = req.system.check(&mut check, "/system");
    let excited =
        req.excitation
            .load()
            .check(&mut check, ("/excitation", "/system"), system, f64::NAN);
    let omegas = req.frequencies.expand(&mut check, "/frequencies", limits);
    let e = check.finish_with(excited)?;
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

impl render::Columnar for SweepResponse {
    fn take_columns(&mut self) -> Table {
        Table::new(vec![
            Column::field("frequency_hz", "Hz", std::mem::take(&mut self.frequency_hz)),
            Column::field(
                "frequency_rad_s",
                "rad/s",
                std::mem::take(&mut self.frequency_rad_s),
            ),
            Column::field(
                "frequency_ratio",
                "",
                std::mem::take(&mut self.frequency_ratio),
            ),
            Column::field_gaps("magnification", "", std::mem::take(&mut self.magnification)),
            Column::field_gaps(
                "amplitude",
                self.quantity.unit(),
                std::mem::take(&mut self.amplitude),
            ),
            Column::field_gaps("phase_rad", "rad", std::mem::take(&mut self.phase_rad)),
        ])
    }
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
                ..Default::default()
            },
            Panel {
                y_label: "Phase [rad]".into(),
                curves: vec![Curve {
                    name: "phase".into(),
                    points: pts(&s.phase_rad),
                }],
                markers: Vec::new(),
                log_y: false,
                ..Default::default()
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
    accept: Accept,
    ApiJson(req): ApiJson<SweepRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| sweep_of(req, limits, deadline),
        Some(sweep_figure),
    )
    .await
}
