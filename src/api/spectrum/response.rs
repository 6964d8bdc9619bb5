//! `POST /v1/spectrum/response`: the response spectrum of a ground
//! acceleration record, as earthquake engineers use it: Sd, PSv = ωn Sd,
//! PSa = ωn² Sd and the absolute acceleration, over natural periods and
//! damping ratios.

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::{METHOD, PeriodGrid, record};
use crate::api::AppState;
use crate::api::domain::{self, UnderdampedRatio};
use crate::api::render::{
    self, Accept, ArrowStream, Column, Columnar, Curve, Figure, Panel, Table,
};
use crate::api::signal::SignalIn;
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::sdof::Sdof;
use crate::solver::{SolverResult, TAU, spectrum};

/// Most damping ratios of one request.
pub const MAX_DAMPING_RATIOS: usize = 20;

/// ζ when the request gives none.
const DEFAULT_DAMPING_RATIO: f64 = 0.05;

/// `POST /v1/spectrum/response` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ResponseSpectrumRequest {
    /// The ground acceleration [m/s²], linear between samples; the
    /// oscillators start at rest at its first sample, and it is 0 after its
    /// last.
    pub record: SignalIn,
    /// The oscillators' natural periods Tn = 2π/ωn.
    pub periods: PeriodGrid,
    /// ζ of each spectrum; default [0.05].
    #[schema(min_items = 1, max_items = 20)]
    pub damping_ratios: Option<Vec<UnderdampedRatio>>,
}

impl crate::http::json::Records for ResponseSpectrumRequest {
    const UFF: Option<crate::http::uff::Layout> = Some(crate::http::uff::Layout::Record {
        at: "/record",
        values: "values",
    });
}

/// The spectra of one damping ratio, over the periods: each the largest
/// magnitude at any time, during the record or after it.
#[derive(Debug, Serialize, ToSchema)]
pub struct DampedSpectrum {
    /// ζ (dimensionless).
    pub damping_ratio: f64,
    /// Sd = max |z|, z the motion relative to the ground [m].
    pub displacement: Vec<f64>,
    /// PSv = ωn Sd [m/s].
    pub pseudo_velocity: Vec<f64>,
    /// PSa = ωn² Sd [m/s²].
    pub pseudo_acceleration: Vec<f64>,
    /// Sv = max |ż| [m/s].
    pub velocity: Vec<f64>,
    /// Sa = max |ẍ|, the absolute acceleration [m/s²].
    pub absolute_acceleration: Vec<f64>,
}

/// The response spectrum.
#[derive(Debug, Serialize, ToSchema)]
pub struct ResponseSpectrum {
    pub method: String,
    /// Natural periods [s].
    pub period_s: Vec<f64>,
    /// 1/Tn [Hz].
    pub frequency_hz: Vec<f64>,
    /// max |a| of the record [m/s²] (the limit of Sa and PSa as Tn → 0).
    pub peak_ground_acceleration: f64,
    /// One per damping ratio, in the request's order.
    pub spectra: Vec<DampedSpectrum>,
    pub warnings: Vec<String>,
}

impl Columnar for ResponseSpectrum {
    fn take_columns(&mut self) -> Table {
        let mut columns = vec![
            Column::field("period_s", "s", std::mem::take(&mut self.period_s)),
            Column::field("frequency_hz", "Hz", std::mem::take(&mut self.frequency_hz)),
        ];
        for (i, s) in self.spectra.iter_mut().enumerate() {
            for (name, unit, v) in [
                ("displacement", "m", &mut s.displacement),
                ("pseudo_velocity", "m/s", &mut s.pseudo_velocity),
                ("pseudo_acceleration", "m/s²", &mut s.pseudo_acceleration),
                ("velocity", "m/s", &mut s.velocity),
                (
                    "absolute_acceleration",
                    "m/s²",
                    &mut s.absolute_acceleration,
                ),
            ] {
                columns.push(
                    Column::numbers(format!("{name}_spectrum{i}"), unit, std::mem::take(v))
                        .at(format!("/spectra/{i}/{name}")),
                );
            }
        }
        Table::new(columns)
    }
}

/// The response spectrum of a ground acceleration record.
///
/// Sd, PSv, PSa, Sv and Sa over natural periods, for each damping ratio,
/// exact for the record linear between samples (the ramp-invariant filter
/// of ISO 18431-4). JSON, CSV, an Arrow stream or an SVG plot; the record
/// may come as an Arrow stream.
#[utoipa::path(post, path = "/v1/spectrum/response", tag = "spectrum",
    request_body(content(
        (ResponseSpectrumRequest = "application/json"),
        (ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"),
        (crate::api::render::UffRecords = "text/x-uff"))),
    responses((status = 200, description = "The spectra",
        content(
            (ResponseSpectrum = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn response(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<ResponseSpectrumRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| {
            let mut check = Check::new();
            let periods = req.periods.expand(&mut check, "/periods", limits);
            let zetas = match &req.damping_ratios {
                Some(z) => {
                    check.len("/damping_ratios", z.len(), 1, MAX_DAMPING_RATIOS);
                    domain::values(z)
                }
                None => vec![DEFAULT_DAMPING_RATIO],
            };
            let count = periods.len().saturating_mul(zetas.len());
            let top = periods.first().map(|t| TAU / t);
            let parsed = record(&mut check, &req.record, count, top, limits);
            check.answer_size("/periods", count.saturating_mul(5), limits.answer_budget());
            let (signal, warnings) = check.finish_with(parsed)?;
            let oscillators = oscillators(&periods, &zetas)
                .map_err(|e| ApiError::from_solver(e, |_| "/periods".into()))?;
            let peaks = spectrum::peaks(&signal.values, signal.dt, &oscillators, deadline)
                .map_err(|e| ApiError::from_solver(e, |_| "/record".into()))?;
            let pga = signal.values.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            Ok(answer(&periods, &zetas, &peaks, pga, warnings))
        },
        Some(figure),
    )
    .await
}

/// The oscillators, damping ratio by damping ratio, period by period.
fn oscillators(periods: &[f64], zetas: &[f64]) -> SolverResult<Vec<Sdof>> {
    zetas
        .iter()
        .flat_map(|&z| periods.iter().map(move |&t| Sdof::new(TAU / t, z)))
        .collect()
}

fn answer(
    periods: &[f64],
    zetas: &[f64],
    peaks: &[spectrum::OscillatorPeaks],
    pga: f64,
    warnings: Vec<String>,
) -> ResponseSpectrum {
    let omegas: Vec<f64> = periods.iter().map(|t| TAU / t).collect();
    let spectra = zetas
        .iter()
        .zip(peaks.chunks(periods.len().max(1)))
        .map(|(&zeta, row)| {
            let sd: Vec<f64> = row.iter().map(|p| p.displacement.maximax()).collect();
            let scaled = |power: i32| {
                sd.iter()
                    .zip(&omegas)
                    .map(|(d, w)| d * w.powi(power))
                    .collect()
            };
            DampedSpectrum {
                damping_ratio: zeta,
                pseudo_velocity: scaled(1),
                pseudo_acceleration: scaled(2),
                velocity: row.iter().map(|p| p.velocity.maximax()).collect(),
                absolute_acceleration: row.iter().map(|p| p.acceleration.maximax()).collect(),
                displacement: sd,
            }
        })
        .collect();
    ResponseSpectrum {
        method: METHOD.into(),
        period_s: periods.to_vec(),
        frequency_hz: periods.iter().map(|t| 1.0 / t).collect(),
        peak_ground_acceleration: pga,
        spectra,
        warnings,
    }
}

/// PSa and Sd against the period, one curve per damping ratio.
fn figure(s: &ResponseSpectrum) -> Figure {
    let panel = |label: &str, pick: fn(&DampedSpectrum) -> &Vec<f64>| Panel {
        y_label: label.into(),
        curves: s
            .spectra
            .iter()
            .map(|d| Curve {
                name: format!("ζ = {}", d.damping_ratio),
                points: s
                    .period_s
                    .iter()
                    .copied()
                    .zip(pick(d).iter().copied())
                    .collect(),
            })
            .collect(),
        markers: Vec::new(),
        log_y: render::wants_log(s.spectra.iter().flat_map(|d| pick(d).iter().copied())),
        ..Default::default()
    };
    Figure {
        title: format!(
            "Response spectrum, peak ground acceleration {:.4} m/s²",
            s.peak_ground_acceleration
        ),
        x_label: "Natural period [s]".into(),
        log_x: render::wants_log(s.period_s.iter().copied()),
        panels: vec![
            panel("Pseudo-acceleration PSa [m/s²]", |d| {
                &d.pseudo_acceleration
            }),
            panel("Displacement Sd [m]", |d| &d.displacement),
        ],
    }
}
