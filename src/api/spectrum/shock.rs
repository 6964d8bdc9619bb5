//! `POST /v1/spectrum/shock`: the shock response spectrum of an acceleration
//! record (ISO 18431-4), on natural frequencies at one Q.

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{METHOD, record};
use crate::api::AppState;
use crate::api::common::FrequencyGrid;
use crate::api::domain::QualityFactor;
use crate::api::render::{
    self, Accept, ArrowStream, Column, Columnar, Curve, Figure, Panel, Table,
};
use crate::api::rules::Rule;
use crate::api::signal::SignalIn;
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::sdof::Sdof;
use crate::solver::{rad_s_to_hz, spectrum};

/// Q when the request gives none (ζ = 0.05).
const DEFAULT_Q: f64 = 10.0;

/// `POST /v1/spectrum/shock` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ShockSpectrumRequest {
    /// The acceleration of the base [m/s²] (a spectrum in g needs a record
    /// in g), linear between samples; the oscillators start at rest at its
    /// first sample, and it is 0 after its last.
    pub record: SignalIn,
    /// The oscillators' natural frequencies (a log range is usual).
    pub frequencies: FrequencyGrid,
    /// Q = 1/(2ζ) of every oscillator; default 10.
    pub q: Option<QualityFactor>,
}

impl crate::http::json::Records for ShockSpectrumRequest {
    const UFF: Option<crate::http::uff::Layout> = Some(crate::http::uff::Layout::Record {
        at: "/record",
        values: "values",
    });
}

/// The shock response spectrum: for each natural frequency the extremes of
/// the oscillator's absolute acceleration ẍ, during the record (primary)
/// and after it (residual); negative extremes as magnitudes.
#[derive(Debug, Serialize, ToSchema)]
pub struct ShockSpectrum {
    pub method: String,
    /// Q (dimensionless).
    pub q: f64,
    /// ζ = 1/(2Q) (dimensionless).
    pub damping_ratio: f64,
    /// Natural frequencies [Hz].
    pub frequency_hz: Vec<f64>,
    /// Natural frequencies [rad/s].
    pub frequency_rad_s: Vec<f64>,
    /// max |ẍ| at any time [m/s²].
    pub maximax: Vec<f64>,
    /// max ẍ during the record [m/s²].
    pub primary_positive: Vec<f64>,
    /// −min ẍ during the record [m/s²].
    pub primary_negative: Vec<f64>,
    /// max ẍ after the record [m/s²].
    pub residual_positive: Vec<f64>,
    /// −min ẍ after the record [m/s²].
    pub residual_negative: Vec<f64>,
    /// ωn max |z|, z the motion relative to the base [m/s].
    pub pseudo_velocity: Vec<f64>,
    /// max |z| [m].
    pub relative_displacement: Vec<f64>,
    pub warnings: Vec<String>,
}

impl Columnar for ShockSpectrum {
    fn take_columns(&mut self) -> Table {
        let take =
            |name: &str, unit, v: &mut Vec<f64>| Column::field(name, unit, std::mem::take(v));
        Table::new(vec![
            take("frequency_hz", "Hz", &mut self.frequency_hz),
            take("frequency_rad_s", "rad/s", &mut self.frequency_rad_s),
            take("maximax", "m/s²", &mut self.maximax),
            take("primary_positive", "m/s²", &mut self.primary_positive),
            take("primary_negative", "m/s²", &mut self.primary_negative),
            take("residual_positive", "m/s²", &mut self.residual_positive),
            take("residual_negative", "m/s²", &mut self.residual_negative),
            take("pseudo_velocity", "m/s", &mut self.pseudo_velocity),
            take(
                "relative_displacement",
                "m",
                &mut self.relative_displacement,
            ),
        ])
    }
}

/// The shock response spectrum of an acceleration record.
///
/// The oscillators' absolute acceleration by the ramp-invariant digital
/// filter of ISO 18431-4 (exact for the record linear between samples),
/// maximax, positive and negative, primary and residual. JSON, CSV, an
/// Arrow stream or an SVG plot; the record may come as an Arrow stream.
#[utoipa::path(post, path = "/v1/spectrum/shock", tag = "spectrum",
    request_body(content(
        (ShockSpectrumRequest = "application/json"),
        (ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"),
        (crate::api::render::UffRecords = "text/x-uff"))),
    responses((status = 200, description = "The spectrum",
        content(
            (ShockSpectrum = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn shock(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<ShockSpectrumRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| {
            let mut check = Check::new();
            let omegas = req.frequencies.expand(&mut check, "/frequencies", limits);
            if omegas.first() == Some(&0.0) {
                let first = match req.frequencies {
                    FrequencyGrid::List(_) => "/frequencies/values/0",
                    _ => "/frequencies/start",
                };
                check.rule(
                    Rule::Domain,
                    first,
                    "a natural frequency must be greater than 0",
                );
            }
            let q = req.q.map_or(DEFAULT_Q, |q| q.get());
            let zeta = 0.5 / q;
            let parsed = record(
                &mut check,
                &req.record,
                omegas.len(),
                omegas.last().copied(),
                limits,
            );
            check.answer_size(
                "/frequencies",
                omegas.len().saturating_mul(9),
                limits.answer_budget(),
            );
            let (signal, warnings) = check.finish_with(parsed)?;
            let oscillators = oscillators(&omegas, zeta)
                .map_err(|e| ApiError::from_solver(e, |_| "/q".into()))?;
            let peaks = spectrum::peaks(&signal.values, signal.dt, &oscillators, deadline)
                .map_err(|e| ApiError::from_solver(e, |_| "/record".into()))?;
            Ok(answer(q, zeta, &omegas, &peaks, warnings))
        },
        Some(figure),
    )
    .await
}

/// One oscillator per natural frequency, all of damping ratio ζ.
fn oscillators(omegas: &[f64], zeta: f64) -> crate::solver::SolverResult<Vec<Sdof>> {
    omegas.iter().map(|&w| Sdof::new(w, zeta)).collect()
}

fn answer(
    q: f64,
    zeta: f64,
    omegas: &[f64],
    peaks: &[spectrum::OscillatorPeaks],
    warnings: Vec<String>,
) -> ShockSpectrum {
    let acc = |f: fn(&spectrum::Phases) -> f64| peaks.iter().map(|p| f(&p.acceleration)).collect();
    let z: Vec<f64> = peaks.iter().map(|p| p.displacement.maximax()).collect();
    ShockSpectrum {
        method: METHOD.into(),
        q,
        damping_ratio: zeta,
        frequency_hz: omegas.iter().map(|&w| rad_s_to_hz(w)).collect(),
        frequency_rad_s: omegas.to_vec(),
        maximax: acc(|p| p.maximax()),
        primary_positive: acc(|p| p.primary.max),
        primary_negative: acc(|p| 0.0 - p.primary.min),
        residual_positive: acc(|p| p.residual.max),
        residual_negative: acc(|p| 0.0 - p.residual.min),
        pseudo_velocity: z.iter().zip(omegas).map(|(z, w)| z * w).collect(),
        relative_displacement: z,
        warnings,
    }
}

/// The four signed spectra and the maximax on log-log axes.
fn figure(s: &ShockSpectrum) -> Figure {
    let curve = |name: &str, y: &[f64]| Curve {
        name: name.into(),
        points: s
            .frequency_hz
            .iter()
            .copied()
            .zip(y.iter().copied())
            .collect(),
    };
    Figure {
        title: format!("Shock response spectrum, Q = {}", s.q),
        x_label: "Natural frequency [Hz]".into(),
        log_x: render::wants_log(s.frequency_hz.iter().copied()),
        panels: vec![Panel {
            y_label: "Absolute acceleration [m/s²]".into(),
            curves: vec![
                curve("maximax", &s.maximax),
                curve("primary +", &s.primary_positive),
                curve("primary −", &s.primary_negative),
                curve("residual +", &s.residual_positive),
                curve("residual −", &s.residual_negative),
            ],
            markers: Vec::new(),
            log_y: render::wants_log(s.maximax.iter().copied()),
            ..Default::default()
        }],
    }
}
