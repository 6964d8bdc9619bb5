//! `POST /v1/random/response`: a stationary random input, given by its
//! one-sided PSD, through an SDOF system or a many-DOF model
//! ([`crate::solver::random`]).

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::common::{Count, FrequencyGrid, FrequencyOut, Limits, list_order};
use super::domain::{self, MagnitudeValue, PositiveFrequencyValue, SignedValue};
use super::load::LoadPoint;
use super::mdof::input::ModelInput;
use super::mdof::response::distribution;
use super::mdof::{checked_model, checked_outputs, mdof_pointer};
use super::render::{Accept, ArrowStream, Column, Columnar, Table};
use super::rules::Rule;
use super::sdof::input::SdofInput;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::mdof::Model;
use crate::solver::mdof::model::{Spring, assemble};
use crate::solver::mdof::transient::Distribution;
use crate::solver::random::{self, Interpolation, Psd};
use crate::solver::{TAU, grid, hz_to_rad_s};

/// Most breakpoints of an input PSD.
pub const MAX_PSD_POINTS: usize = 100_000;
/// Most quadrature nodes × DOFs² of one request.
pub const MAX_RANDOM_WORK: usize = 4_000_000_000;
/// Points of the answer's PSDs when the request gives no grid.
const DEFAULT_POINTS: usize = 200;

/// How the PSD runs between its breakpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PsdInterpolation {
    /// Straight on log-log axes (dB/octave slopes, as test specifications
    /// draw them); a segment with a 0 end is 0.
    #[default]
    LogLog,
    /// Straight on linear axes (a measured table).
    Linear,
}

/// A one-sided PSD: G(f) at increasing frequencies, 0 outside them.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PsdInput {
    /// Frequencies [Hz], strictly increasing (rule `order`).
    #[schema(min_items = 2, max_items = 100_000)]
    pub frequency_hz: Vec<PositiveFrequencyValue>,
    /// G at each frequency, one-sided, in the load's unit squared per Hz
    /// (N²/Hz for a force, (m/s²)²/Hz for a base acceleration); as many as
    /// `frequency_hz` (rule `sizes`).
    #[schema(min_items = 2, max_items = 100_000)]
    pub values: Vec<MagnitudeValue>,
    /// Default `log_log`.
    pub interpolation: Option<PsdInterpolation>,
}

impl PsdInput {
    fn check(&self, check: &mut Check, p: &str) -> Option<Psd> {
        let f = domain::values(&self.frequency_hz);
        let g = domain::values(&self.values);
        check.len(&format!("{p}/frequency_hz"), f.len(), 2, MAX_PSD_POINTS);
        if f.len() != g.len() {
            check.rule(
                Rule::Sizes,
                format!("{p}/values"),
                format!("has {} entries but `frequency_hz` has {}", g.len(), f.len()),
            );
        }
        list_order(check, &format!("{p}/frequency_hz"), &f);
        check.is_ok().then(|| Psd {
            frequency_hz: f,
            values: g,
            interpolation: match self.interpolation.unwrap_or_default() {
                PsdInterpolation::LogLog => Interpolation::LogLog,
                PsdInterpolation::Linear => Interpolation::Linear,
            },
        })
    }
}

crate::api::shapes::one_of! {
    /// One DOF (`system`) or many (`model`), under a PSD `psd` of a force or
    /// a base acceleration.
    pub enum RandomResponseRequest from RandomFields {
        fields {
            system: SdofInput,
            model: ModelInput,
            input: LoadPoint,
            psd: PsdInput,
            distribution: Vec<SignedValue>,
            outputs: Vec<Count>,
            frequencies: FrequencyGrid,
        }
        /// A single DOF.
        Sdof(SdofRandom) {
            /// The system (a force needs its stiffness).
            system: SdofInput,
            /// What the PSD is of; default `force`.
            input: Option<LoadPoint>,
            psd: PsdInput,
            /// Where the answer gives the response's PSDs; default 200
            /// frequencies log-spaced over the input's band.
            frequencies: Option<FrequencyGrid>,
        }
        /// Many DOFs.
        Mdof(MdofRandom) given(model) {
            model: ModelInput,
            /// What the PSD is of; default `force`.
            input: Option<LoadPoint>,
            psd: PsdInput,
            /// One factor per DOF: the force on DOF j is pⱼ f(t) (needed
            /// for a force); for a base acceleration each DOF's displacement
            /// per unit of the support's (default 1 on every DOF).
            #[schema(max_items = 2000)]
            distribution: Option<Vec<SignedValue>>,
            /// DOFs to report (0-based); default all.
            #[schema(value_type = Option<Vec<super::mdof::input::DenseDofIndexDoc>>, min_items = 1, max_items = 2000)]
            outputs: Option<Vec<Count>>,
            /// Where the answer gives the response's PSDs and cross-spectra;
            /// default 200 frequencies log-spaced over the input's band.
            frequencies: Option<FrequencyGrid>,
        }
    }
}

/// The statistics of one DOF's stationary response (zero mean, Gaussian
/// for a Gaussian input).
#[derive(Debug, Serialize, ToSchema)]
pub struct DofStatistics {
    pub dof: usize,
    /// σ_x [m] (relative to the support for a base acceleration).
    pub displacement_rms: f64,
    /// σ_ẋ [m/s].
    pub velocity_rms: f64,
    /// σ_ẍ [m/s²] (relative).
    pub acceleration_rms: f64,
    /// Base acceleration only: σ of the absolute acceleration [m/s²].
    pub absolute_acceleration_rms: Option<f64>,
    /// 3σ_x [m]: exceeded 0.27 % of the time by a Gaussian response.
    pub displacement_3sigma: f64,
    /// 3σ of the acceleration [m/s²] (absolute for a base acceleration).
    pub acceleration_3sigma: f64,
    /// ν₀⁺ = σ_ẋ/(2πσ_x): expected zero up-crossings per second [Hz].
    pub zero_crossing_rate_hz: f64,
    /// ν_p = σ_ẍ/(2πσ_ẋ): expected peaks (maxima) per second [Hz].
    pub peak_rate_hz: f64,
}

/// The displacement cross-spectrum S_jk = X_j G X_k* of two DOFs.
#[derive(Debug, Serialize, ToSchema)]
pub struct CrossSpectrum {
    /// [j, k], j < k.
    pub dofs: [usize; 2],
    /// Re S_jk [m²/Hz].
    pub re: Vec<f64>,
    /// Im S_jk [m²/Hz] (S_kj is the conjugate).
    pub im: Vec<f64>,
}

/// Miles' equation beside the exact integral (an SDOF under a base
/// acceleration).
#[derive(Debug, Serialize, ToSchema)]
pub struct MilesCheck {
    pub natural_frequency: FrequencyOut,
    /// Q = 1/(2ζ).
    pub q: f64,
    /// G(fn) [(m/s²)²/Hz].
    pub psd_at_natural_frequency: f64,
    /// √(π/2 · fn · Q · G(fn)) [m/s²].
    pub acceleration_rms: f64,
    /// The exact σ of the absolute acceleration (the answer's) over Miles'
    /// value, minus 1: under a white PSD it is √(1 + 4ζ²) − 1 (Miles leaves
    /// out the damper's force on the mass); a PSD that is not flat about fn
    /// adds its own difference.
    pub difference: f64,
}

/// The response.
#[derive(Debug, Serialize, ToSchema)]
pub struct RandomResponse {
    pub method: String,
    /// √∫G df, the input's RMS (N or m/s²).
    pub input_rms: f64,
    pub responses: Vec<DofStatistics>,
    /// The frequencies of the PSDs [Hz].
    pub frequency_hz: Vec<f64>,
    /// `displacement_psd[k][f]`, S_xx of DOF `responses[k].dof` [m²/Hz].
    pub displacement_psd: Vec<Vec<f64>>,
    /// `acceleration_psd[k][f]` [(m/s²)²/Hz] (absolute for a base
    /// acceleration).
    pub acceleration_psd: Vec<Vec<f64>>,
    /// Every pair of reported DOFs.
    pub cross_spectra: Vec<CrossSpectrum>,
    /// An SDOF under a base acceleration only.
    pub miles: Option<MilesCheck>,
}

impl Columnar for RandomResponse {
    /// `frequency_hz`, then per DOF j `displacement_psd_dof{j}`,
    /// `acceleration_psd_dof{j}`, and per pair `cross_re_dof{j}_dof{k}`,
    /// `cross_im_dof{j}_dof{k}`.
    fn take_columns(&mut self) -> Table {
        let mut cols = vec![Column::field(
            "frequency_hz",
            "Hz",
            std::mem::take(&mut self.frequency_hz),
        )];
        let dofs: Vec<usize> = self.responses.iter().map(|r| r.dof).collect();
        for (name, unit, series) in [
            ("displacement_psd", "m²/Hz", &mut self.displacement_psd),
            ("acceleration_psd", "(m/s²)²/Hz", &mut self.acceleration_psd),
        ] {
            for (k, (d, x)) in dofs.iter().zip(std::mem::take(series)).enumerate() {
                cols.push(
                    Column::numbers(format!("{name}_dof{d}"), unit, x).at(format!("/{name}/{k}")),
                );
            }
        }
        for (i, c) in self.cross_spectra.iter_mut().enumerate() {
            let [j, k] = c.dofs;
            for (part, v) in [("re", &mut c.re), ("im", &mut c.im)] {
                cols.push(
                    Column::numbers(
                        format!("cross_{part}_dof{j}_dof{k}"),
                        "m²/Hz",
                        std::mem::take(v),
                    )
                    .at(format!("/cross_spectra/{i}/{part}")),
                );
            }
        }
        Table::new(cols)
    }
}

/// The response of a linear model to a stationary random input.
///
/// RMS displacement, velocity and acceleration, 3σ, zero-crossing and peak
/// rates, and the response's PSDs and cross-spectra from an input PSD;
/// Miles' equation beside the exact value for one DOF under a base
/// acceleration. JSON, or its spectra as CSV, an Arrow stream or an SVG plot.
#[utoipa::path(post, path = "/v1/random/response", tag = "random",
    request_body = RandomResponseRequest,
    responses((status = 200, description = "The statistics and spectra",
        content(
            (RandomResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn response(
    State(app): State<AppState>,
    accept: Accept,
    ApiJson(req): ApiJson<RandomResponseRequest>,
) -> Result<Response, ApiError> {
    app.compute_negotiated(
        &accept,
        move |limits, deadline| respond(req, limits, deadline),
        Some(figure),
    )
    .await
}

/// The model, the distribution and the outputs of either shape, checked.
struct Parsed {
    model: Model,
    distribution: Distribution,
    outputs: Vec<usize>,
    psd: Psd,
    grid_hz: Vec<f64>,
    /// ωn and ζ of a single DOF under a base acceleration.
    miles: Option<(f64, f64)>,
}

fn respond(
    req: RandomResponseRequest,
    limits: &Limits,
    deadline: &crate::solver::Deadline,
) -> Result<RandomResponse, ApiError> {
    let mut check = Check::new();
    let sdof = matches!(req, RandomResponseRequest::Sdof(_));
    let (psd, frequencies) = match &req {
        RandomResponseRequest::Sdof(r) => (&r.psd, &r.frequencies),
        RandomResponseRequest::Mdof(r) => (&r.psd, &r.frequencies),
    };
    let psd = psd.check(&mut check, "/psd");
    let grid_hz = match (frequencies, &psd) {
        (Some(g), _) => g
            .expand(&mut check, "/frequencies", limits)
            .into_iter()
            .map(|w| w / TAU)
            .collect(),
        (None, Some(p)) => {
            let (lo, hi) = (p.frequency_hz[0], p.frequency_hz[p.frequency_hz.len() - 1]);
            grid::logspace(lo, hi, DEFAULT_POINTS).unwrap_or_default()
        }
        (None, None) => Vec::new(),
    };
    let parsed = match &req {
        RandomResponseRequest::Sdof(r) => sdof_model(r, &mut check),
        RandomResponseRequest::Mdof(r) => mdof_model(r, &mut check, limits),
    };
    if let (Some((model, _, outputs, _)), Some(p)) = (&parsed, &psd) {
        let n = model.dofs();
        let decades = (p.frequency_hz[p.frequency_hz.len() - 1] / p.frequency_hz[0]).log10();
        let work = random::node_bound(p.frequency_hz.len(), decades, n)
            .saturating_mul(n.saturating_mul(n.max(outputs.len())));
        if work > MAX_RANDOM_WORK {
            check.rule(
                Rule::Cost,
                "/psd",
                format!(
                    "{n} DOFs over this band take about {work} operations, over {MAX_RANDOM_WORK}"
                ),
            );
        }
        let values = outputs
            .len()
            .saturating_mul(outputs.len() + 2)
            .saturating_mul(grid_hz.len());
        check.answer_size("/frequencies", values, limits.answer_budget());
    }
    let (psd, (model, distribution, outputs, miles)) = check.finish_with(psd.zip(parsed))?;
    let parsed = Parsed {
        model,
        distribution,
        outputs,
        psd,
        grid_hz,
        miles,
    };
    let r = random::response(
        &parsed.model,
        &parsed.distribution,
        &parsed.psd,
        &parsed.outputs,
        &parsed.grid_hz,
        deadline,
    )
    .map_err(|e| ApiError::from_solver(e, if sdof { sdof_pointer } else { mdof_pointer }))?;
    Ok(answer(parsed, r))
}

/// The model, where the load acts, the DOFs reported, and ωn and ζ of a
/// single DOF under a base acceleration (for Miles' equation).
type ModelParts = (Model, Distribution, Vec<usize>, Option<(f64, f64)>);

/// One DOF as a model of mass k/ωn² (1 without a stiffness, which only a
/// force needs), stiffness k and damping 2ζ√(km).
fn sdof_model(r: &SdofRandom, check: &mut Check) -> Option<ModelParts> {
    let system = r.system.check(check, "/system")?;
    let (w, z) = (system.sdof.omega_n, system.sdof.zeta);
    let point = r.input.unwrap_or_default();
    let k = match (point, system.stiffness) {
        (_, Some(k)) => k,
        (LoadPoint::BaseAcceleration, None) => w * w,
        (LoadPoint::Force, None) => {
            check.rule(
                Rule::Excitation,
                "/system/stiffness",
                "a force needs the stiffness to turn force into displacement (K = 1/k)",
            );
            return None;
        }
    };
    let m = k / (w * w);
    let mut model = assemble(
        &[m],
        &[Spring {
            i: 0,
            j: None,
            stiffness: k,
            damping: 2.0 * z * (k * m).sqrt(),
        }],
    );
    if z == 0.0 {
        model.damping = None;
    }
    let (distribution, miles) = match point {
        LoadPoint::Force => (Distribution::Force(vec![1.0]), None),
        LoadPoint::BaseAcceleration => (Distribution::Base(vec![1.0]), Some((w, z))),
    };
    Some((model, distribution, vec![0], miles))
}

fn mdof_model(r: &MdofRandom, check: &mut Check, limits: &Limits) -> Option<ModelParts> {
    let model = checked_model(&r.model, check, limits);
    let n = model.as_ref().map_or(0, Model::dofs);
    let distribution = distribution(
        check,
        r.input.unwrap_or_default(),
        r.distribution.as_ref(),
        n,
    );
    let outputs = checked_outputs(r.outputs.as_deref(), model.as_ref(), check, limits);
    Some((model?, distribution?, outputs, None))
}

fn answer(p: Parsed, r: random::RandomResponse) -> RandomResponse {
    let responses = p
        .outputs
        .iter()
        .zip(&r.variances)
        .map(|(&dof, v)| {
            let (sx, sv, sa) = (
                v.displacement.sqrt(),
                v.velocity.sqrt(),
                v.acceleration.sqrt(),
            );
            let abs = v.absolute_acceleration.map(f64::sqrt);
            DofStatistics {
                dof,
                displacement_rms: sx,
                velocity_rms: sv,
                acceleration_rms: sa,
                absolute_acceleration_rms: abs,
                displacement_3sigma: 3.0 * sx,
                acceleration_3sigma: 3.0 * abs.unwrap_or(sa),
                zero_crossing_rate_hz: ratio(sv, sx) / TAU,
                peak_rate_hz: ratio(sa, sv) / TAU,
            }
        })
        .collect::<Vec<_>>();
    let k = p.outputs.len();
    let displacement_psd = (0..k)
        .map(|j| r.cross.iter().map(|s| s[j][j].re).collect())
        .collect();
    let mut cross_spectra = Vec::new();
    for j in 0..k {
        for l in j + 1..k {
            cross_spectra.push(CrossSpectrum {
                dofs: [p.outputs[j], p.outputs[l]],
                re: r.cross.iter().map(|s| s[j][l].re).collect(),
                im: r.cross.iter().map(|s| s[j][l].im).collect(),
            });
        }
    }
    let miles = p.miles.map(|(w, z)| {
        let fn_hz = w / TAU;
        let g = p.psd.at(fn_hz);
        let m = random::miles(fn_hz, z, g);
        let exact = responses[0].absolute_acceleration_rms.unwrap_or(0.0);
        MilesCheck {
            natural_frequency: FrequencyOut::from_rad_s(hz_to_rad_s(fn_hz)),
            q: 0.5 / z,
            psd_at_natural_frequency: g,
            acceleration_rms: m,
            difference: if m > 0.0 { exact / m - 1.0 } else { 0.0 },
        }
    });
    RandomResponse {
        method: format!(
            "frequency domain: the FRF integrated against the PSD by Gauss–Legendre on {} nodes graded towards every natural frequency",
            r.nodes
        ),
        input_rms: p.psd.mean_square().sqrt(),
        responses,
        frequency_hz: p.grid_hz,
        displacement_psd,
        acceleration_psd: r.acceleration,
        cross_spectra,
        miles,
    }
}

/// The pointer of a solver parameter in the one-DOF shape: the model is
/// the system.
fn sdof_pointer(param: &str) -> String {
    match param {
        "frequency" => "/frequencies".into(),
        _ => "/system".into(),
    }
}

/// a/b, 0 when b is 0.
fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { 0.0 }
}

/// Each reported DOF's displacement and acceleration PSD.
fn figure(r: &RandomResponse) -> super::render::Figure {
    use super::figures::{by_dof, psd_figure};
    let dofs: Vec<usize> = r.responses.iter().map(|s| s.dof).collect();
    psd_figure(
        format!("Response PSD (input RMS {:.4})", r.input_rms),
        &r.frequency_hz,
        vec![
            (
                "Displacement PSD [m²/Hz]",
                by_dof(&dofs, &r.displacement_psd),
            ),
            (
                "Acceleration PSD [(m/s²)²/Hz]",
                by_dof(&dofs, &r.acceleration_psd),
            ),
        ],
    )
}
