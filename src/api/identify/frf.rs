//! `POST /v1/identify/frf`: several modes from measured FRFs.

use crate::api::rules::Rule;
use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::AppState;
use crate::api::common::{FrequencyOut, FrequencyUnit, Limits};
use crate::api::domain::{self, FrequencyValue, ModeCount, ModelOrder, SignedValue};
use crate::api::render::{Accept, ArrowStream, Column, Columnar, Table};
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::uff::Layout;
use crate::http::validate::Check;

/// One measured FRF `{re, im}`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ComplexSeries {
    #[schema(min_items = 1, max_items = 1_000_000)]
    pub re: Vec<SignedValue>,
    #[schema(min_items = 1, max_items = 1_000_000)]
    pub im: Vec<SignedValue>,
}

/// Measured FRFs: one per measured DOF, same excitation point.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrfData {
    pub unit: FrequencyUnit,
    /// Strictly increasing frequencies, in `unit`.
    #[schema(min_items = 1, max_items = 1_000_000)]
    pub frequency: Vec<FrequencyValue>,
    /// What the FRFs measure per unit force (default displacement:
    /// receptance; velocity: mobility; acceleration: accelerance).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub quantity: Option<crate::api::common::QuantityInput>,
    /// One FRF per measured DOF, each as long as `frequency`.
    #[schema(min_items = 1, max_items = 2000)]
    pub responses: Vec<ComplexSeries>,
}

/// How many times --max-samples numbers the refinement's design matrix may
/// hold ([`frf::refinement_size`]).
pub const REFINEMENT_SAMPLES: usize = 16;

/// `POST /v1/identify/frf` request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrfRequest {
    pub frf: FrfData,
    /// How many modes to report (the most stable ones).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub modes: Option<ModeCount>,
    /// Or choose the modes by hand (from the `diagram`), by approximate
    /// natural frequencies in `frf.unit`: for each, the mode within 10 % of
    /// it seen at the most orders (rule `data` when there is none, or two
    /// choose one mode); not with `modes` (rule `domain`).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false, min_items = 1, max_items = 50)]
    pub poles: Option<Vec<FrequencyValue>>,
    /// Largest model order of the stabilisation diagram (default 40, or
    /// 4 × modes).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub max_order: Option<ModelOrder>,
    /// [lo, hi] in `frf.unit`: only these frequencies are fitted.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false, min_items = 2, max_items = 2)]
    pub range: Option<Vec<FrequencyValue>>,
    /// Also return the fitted FRFs (default false).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub reconstruct: Option<bool>,
    /// Refine the chosen poles and residues together by nonlinear least
    /// squares on the FRFs (default true); false keeps the poles of the
    /// stabilisation diagram. Refining needs frequencies × 2 × (2 × model
    /// order + 2) ≤ 16 × --max-samples (rule `cost`).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub refine: Option<bool>,
    /// Also return the stabilisation diagram: every pole of every model
    /// order with its stability flags (default false).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub diagram: Option<bool>,
}

impl crate::http::json::Records for FrfRequest {
    const UFF: Option<Layout> = Some(Layout::Frf { at: "/frf" });
}

/// One pole of the stabilisation diagram.
#[derive(Debug, Serialize, ToSchema)]
pub struct DiagramPoleOut {
    /// The model order it was found at.
    pub order: usize,
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
    /// The order before has a pole within 1 % in frequency.
    pub frequency_stable: bool,
    /// … and within 5 % in damping: the poles `modes` are grouped from.
    pub stable: bool,
}

/// One identified mode.
#[derive(Debug, Serialize, ToSchema)]
pub struct FrfMode {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
    /// One standard deviation of `natural_frequency`, from the covariance
    /// of the refined fit (null when the poles were not refined).
    pub natural_frequency_sd: Option<FrequencyOut>,
    /// One standard deviation of `damping_ratio`, likewise.
    pub damping_ratio_sd: Option<f64>,
    /// Damped natural frequency ωd = Im λ.
    pub damped_natural_frequency: FrequencyOut,
    /// λ = −ζωn + iωd.
    pub pole: crate::api::common::ComplexNumber,
    /// The residues, one per response, scaled so the largest is 1.
    pub shape: crate::api::common::ComplexVector,
    /// The residues Rₒ of Rₒ/(iω − λ) + conj, in receptance units.
    pub residues: crate::api::common::ComplexVector,
    /// Model orders at which the pole was stable.
    pub stable_orders: usize,
    /// Modal phase collinearity of `shape`, in [0, 1]: 1 when every
    /// component has one phase (mod 180°), as in a normal mode
    /// (classical damping); lower for a complex mode or a noisy one.
    pub mpc: f64,
    /// Mean phase deviation [°] of `shape`'s components from its principal
    /// direction, weighted by their magnitudes: 0 for a normal mode.
    pub mpd_degrees: f64,
    /// Complexity of `shape`, in [0, 1]: the RMS of its part in quadrature
    /// with its principal direction over that of its part along it (0 for
    /// a normal mode, 1 for a travelling wave).
    pub complexity: f64,
}

/// Quality of the fit.
#[derive(Debug, Serialize, ToSchema)]
pub struct FrfFit {
    /// √(mean |H − Ĥ|²) over responses and frequencies, in the FRFs' own units.
    pub residual_rms: f64,
    /// The same over √(mean |H|²).
    pub relative_residual: f64,
    /// Largest model order of the stabilisation diagram.
    pub max_order: usize,
    /// Fitted FRFs at the fitted frequencies (with `reconstruct`).
    pub frequency: Option<Vec<f64>>,
    pub responses: Option<Vec<crate::api::common::ComplexVector>>,
}

/// Modes identified from FRFs.
#[derive(Debug, Serialize, ToSchema)]
pub struct FrfResponse {
    pub modes: Vec<FrfMode>,
    pub fit: FrfFit,
    /// With `diagram`: every pole of orders 2 … `fit.max_order`, by order
    /// then frequency.
    pub diagram: Option<Vec<DiagramPoleOut>>,
    pub warnings: Vec<String>,
}

fn frf_of(
    req: FrfRequest,
    limits: &Limits,
    deadline: &crate::solver::Deadline,
) -> Result<FrfResponse, ApiError> {
    use crate::solver::identify::{frf, indicators, measured};
    use crate::solver::linalg::C64;
    let mut check = Check::new();
    let d = &req.frf;
    let frequency = domain::values(&d.frequency);
    let nf = frequency.len();
    check.len("/frf/frequency", nf, 1, limits.max_frequencies);
    check.len("/frf/responses", d.responses.len(), 1, limits.max_dofs);
    if nf.saturating_mul(d.responses.len()) > limits.max_samples.max(limits.max_frequencies) {
        check.rule(
            Rule::Cost,
            "/frf/responses",
            "responses × frequencies exceeds the sample limit",
        );
    }
    if let Some(i) = crate::solver::first_not_increasing(&frequency) {
        check.rule(
            Rule::Order,
            format!("/frf/frequency/{i}"),
            "frequencies must increase strictly",
        );
    }
    for (o, r) in d.responses.iter().enumerate() {
        for (key, v) in [("re", &r.re), ("im", &r.im)] {
            if v.len() != nf {
                check.rule(
                    Rule::Sizes,
                    format!("/frf/responses/{o}/{key}"),
                    format!("has {} entries but `frequency` has {nf}", v.len()),
                );
            }
        }
    }
    let modes = req.modes.map(|k| k.get() as usize);
    let choice = super::choice(&mut check, req.modes, req.poles.as_deref(), d.unit);
    let settings = frf::Settings {
        choice,
        max_order: req.max_order.map(|p| p.get() as usize),
        refine: req.refine.unwrap_or(true),
    };
    let (lo, hi) = super::range(&mut check, req.range.as_deref());
    check.finish()?;
    let keep: Vec<usize> = (0..nf)
        .filter(|&k| frequency[k] >= lo && frequency[k] <= hi)
        .collect();
    let w: Vec<f64> = keep.iter().map(|&k| d.unit.rad_s(frequency[k])).collect();
    let h: Vec<Vec<C64>> = d
        .responses
        .iter()
        .map(|r| {
            keep.iter()
                .map(|&k| C64::new(r.re[k].get(), r.im[k].get()))
                .collect()
        })
        .collect();
    let quantity = d.quantity.unwrap_or_default().into();
    let usable = measured::usable(&w, quantity).len();
    if usable < frf::points_needed(2) {
        return Err(ApiError::rule(
            Rule::Data,
            "/frf/frequency",
            format!(
                "{usable} frequencies in range are too few: at least {} are needed",
                frf::points_needed(2)
            ),
        ));
    }
    // the refinement's design matrix, per output, at the order to be used
    if settings.refine
        && frf::refinement_size(usable, frf::order(&settings, usable))
            > REFINEMENT_SAMPLES * limits.max_samples
    {
        return Err(ApiError::rule(
            Rule::Cost,
            "/refine",
            format!(
                "{usable} frequencies × 2 × (2 × model order + 2) exceed {REFINEMENT_SAMPLES} × the sample limit: \
                 fit fewer frequencies (`range`), lower `max_order`, or set `refine` to false"
            ),
        ));
    }
    let pointer = |p: &str| match p {
        "frequency" => "/frf/frequency".to_string(),
        "poles" => "/poles".to_string(),
        _ => "/frf/responses".to_string(),
    };
    let id = measured::identify(&w, &h, quantity, &settings, deadline)
        .map_err(|e| ApiError::from_solver(e, pointer))?;
    let mut warnings = Vec::new();
    if let Some(k) = modes
        && id.modes.len() < k
    {
        warnings.push(format!(
            "only {} stable modes were found of the {k} asked for",
            id.modes.len()
        ));
    }
    let reconstruct = req.reconstruct.unwrap_or(false);
    let diagram = req.diagram.unwrap_or(false).then(|| {
        id.diagram
            .iter()
            .map(|p| DiagramPoleOut {
                order: p.order,
                natural_frequency: FrequencyOut::from_rad_s(p.omega_n),
                damping_ratio: p.zeta,
                frequency_stable: p.frequency_stable,
                stable: p.stable,
            })
            .collect()
    });
    Ok(FrfResponse {
        diagram,
        modes: id
            .modes
            .iter()
            .map(|m| FrfMode {
                natural_frequency: FrequencyOut::from_rad_s(m.mode.omega_n),
                damping_ratio: m.mode.zeta,
                natural_frequency_sd: m.mode.omega_n_sd.map(FrequencyOut::from_rad_s),
                damping_ratio_sd: m.mode.zeta_sd,
                damped_natural_frequency: FrequencyOut::from_rad_s(m.mode.pole.im),
                pole: crate::api::common::ComplexNumber {
                    re: m.mode.pole.re,
                    im: m.mode.pole.im,
                },
                shape: crate::api::common::ComplexVector::collect(m.shape.iter().copied()),
                residues: crate::api::common::ComplexVector::collect(
                    m.mode.residues.iter().copied(),
                ),
                stable_orders: m.mode.stable_orders,
                mpc: indicators::modal_phase_collinearity(m.shape.as_slice()),
                mpd_degrees: indicators::mean_phase_deviation(m.shape.as_slice()).to_degrees(),
                complexity: indicators::complexity(m.shape.as_slice()),
            })
            .collect(),
        fit: FrfFit {
            residual_rms: id.residual_rms,
            relative_residual: id.relative_residual,
            max_order: id.max_order,
            frequency: reconstruct.then(|| id.used.iter().map(|&k| frequency[keep[k]]).collect()),
            responses: reconstruct.then(|| {
                id.reconstructed
                    .iter()
                    .map(|fo| crate::api::common::ComplexVector::collect(fo.iter().copied()))
                    .collect()
            }),
        },
        warnings,
    })
}

/// Experimental modal analysis of measured FRFs.
///
/// Natural frequencies, damping ratios and shapes of several modes at once
/// (LSCF poles with a stabilisation diagram, LSFD residues).
///
/// JSON, or (with `reconstruct`) the fitted FRFs as `text/csv` or an
/// Arrow stream.
#[utoipa::path(post, path = "/v1/identify/frf", tag = "identify",
    request_body(content(
        (FrfRequest = "application/json"),
        (crate::api::render::ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"),
        (crate::api::render::UffRecords = "text/x-uff"))),
    responses((status = 200, description = "The identified modes",
        content(
            (FrfResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn frf(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<FrfRequest>,
) -> Result<Response, ApiError> {
    let job =
        move |limits: &Limits, deadline: &crate::solver::Deadline| frf_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, Some(figure)).await
}

impl Columnar for FrfResponse {
    /// With `reconstruct`: `frequency` (in the request's unit) and
    /// `re_response{j}`, `im_response{j}` per response (no rows without).
    fn take_columns(&mut self) -> Table {
        let Some(frequency) = self.fit.frequency.take() else {
            return Table::default();
        };
        let mut cols = vec![Column::numbers("frequency", "", frequency).at("/fit/frequency")];
        for (j, r) in self
            .fit
            .responses
            .take()
            .unwrap_or_default()
            .into_iter()
            .enumerate()
        {
            let re = Column::numbers(format!("re_response{j}"), "", r.re);
            let im = Column::numbers(format!("im_response{j}"), "", r.im);
            cols.push(re.at(format!("/fit/responses/{j}/re")));
            cols.push(im.at(format!("/fit/responses/{j}/im")));
        }
        Table::new(cols)
    }
}

/// The stabilisation diagram with the modes chosen (with `diagram`), or
/// the modes' frequencies and damping ratios.
fn figure(r: &FrfResponse) -> crate::api::render::Figure {
    let hz: Vec<f64> = r.modes.iter().map(|m| m.natural_frequency.hz).collect();
    let panel = match &r.diagram {
        Some(poles) => crate::api::figures::stabilisation(poles, &hz),
        None => crate::api::figures::mode_map(
            &r.modes
                .iter()
                .map(|m| (m.natural_frequency.hz, m.damping_ratio))
                .collect::<Vec<_>>(),
        ),
    };
    crate::api::render::Figure {
        title: format!("{} modes from FRFs (LSCF)", r.modes.len()),
        x_label: "Natural frequency [Hz]".into(),
        log_x: false,
        panels: vec![panel],
    }
}
