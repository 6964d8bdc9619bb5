//! `POST /v1/identify/frf-estimate`: FRFs, coherence and auto-spectra from
//! force and response records (Welch averaging, H1, H2 or Hv).

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::AppState;
use crate::api::common::{
    ComplexVector, FrequencyOut, FrequencyUnit, Limits, PositiveFrequency, QuantityInput,
};
use crate::api::domain::{OverlapFraction, SegmentLength, SignedValue, TimeValue, UnitFraction};
use crate::api::render::{Accept, ArrowStream, Column, Columnar, Table};
use crate::api::rules::Rule;
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::uff::Layout;
use crate::http::validate::Check;
use crate::solver::identify::frf_estimate::{self, Estimate, Estimator, Settings, Window};
use crate::solver::{Deadline, hz_to_rad_s};

/// Most force records (inputs) of one estimate.
pub const MAX_INPUTS: usize = 4;
/// Fewest samples per record.
const MIN_SAMPLES: usize = 8;
/// Records × samples may reach this many times --max-samples (rule `cost`).
const RECORD_VALUES_PER_LIMIT: usize = 8;
/// The averaged spectra (bins × (inputs² + inputs·outputs + outputs)
/// complex sums) may reach this many times --max-samples (rule `cost`).
const SPECTRA_PER_LIMIT: usize = 2;
/// Relative spread of the instants' steps above which they are not uniform.
const UNIFORM: f64 = 1e-6;

crate::api::common::tag!(RectangularTag, "rectangular");
crate::api::common::tag!(HannTag, "hann");
crate::api::common::tag!(FlatTopTag, "flat_top");
crate::api::common::tag!(ForceWindowTag, "force");
crate::api::common::tag!(ExponentialTag, "exponential");

crate::api::shapes::one_of! {
    /// A data window over each segment of N samples (n = 0 … N−1), by
    /// `kind`.
    pub enum WindowInput as "Window" from WindowFields {
        fields {
            kind: String,
            width: UnitFraction,
            end: UnitFraction,
        }
        /// wₙ = 1 (transients that fit in a segment, periodic signals).
        Rectangular(RectangularWindow) kind RectangularTag {}
        /// wₙ = ½ − ½ cos(2πn/N), periodic as in scipy (random signals).
        Hann(HannWindow) kind HannTag {}
        /// scipy's five-term flat top, periodic: amplitudes within 0.01 dB.
        FlatTop(FlatTopWindow) kind FlatTopTag {}
        /// Impact testing's force window: 1 for n < `width`·N, then 0.
        Force(ForceWindow) kind ForceWindowTag {
            /// The part of the segment kept (0, 1].
            width: UnitFraction,
        }
        /// Impact testing's exponential window wₙ = e^{−σn/f_s}, with
        /// w_{N−1} = `end`. It adds σ = f_s ln(1/end)/(N − 1) to every
        /// pole's decay rate −Re λ = ζωn (the answer's
        /// `window_decay_rate`): subtract it from the identified ζωn.
        Exponential(ExponentialWindow) kind ExponentialTag {
            /// w_{N−1}, in (0, 1].
            end: UnitFraction,
        }
    }
}

impl WindowInput {
    pub(super) fn window(&self) -> Window {
        match self {
            WindowInput::Rectangular(_) => Window::Rectangular,
            WindowInput::Hann(_) => Window::Hann,
            WindowInput::FlatTop(_) => Window::FlatTop,
            WindowInput::Force(w) => Window::Force {
                width: w.width.get(),
            },
            WindowInput::Exponential(w) => Window::Exponential { end: w.end.get() },
        }
    }
}

/// How the FRF is formed from the averaged spectra.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum EstimatorInput {
    /// G_yx / G_xx (several inputs: G_xx hᵢ = gᵢ through the inputs'
    /// cross-spectral matrix): unbiased by noise on the outputs.
    #[default]
    H1,
    /// G_yy / conj(G_yx): unbiased by noise on the input (one input).
    H2,
    /// The total-least-squares estimate between them, for equal noise on
    /// input and output (one input).
    Hv,
}

/// `POST /v1/identify/frf-estimate` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrfEstimateRequest {
    /// Instants [s], uniform and shared by every record (rules `order`,
    /// `data`); or give `sample_rate`.
    #[schema(min_items = 8, max_items = 1_000_000)]
    pub time_s: Option<Vec<TimeValue>>,
    /// Samples per second of every record; or give `time_s`.
    pub sample_rate: Option<PositiveFrequency>,
    /// `inputs[j][sample]`: the forces [N], at most 4 records.
    #[schema(value_type = Vec<MeasuredRecordDoc>, min_items = 1, max_items = 4)]
    pub inputs: Vec<Vec<SignedValue>>,
    /// `outputs[i][sample]`: the responses, in the unit of `quantity`; all
    /// records as long as each other (rule `sizes`), records × samples
    /// at most 8 × --max-samples (rule `cost`).
    #[schema(value_type = Vec<MeasuredRecordDoc>, min_items = 1, max_items = 2000)]
    pub outputs: Vec<Vec<SignedValue>>,
    /// What `outputs` measure (default displacement: the FRFs are
    /// receptances; velocity: mobilities; acceleration: accelerances).
    pub quantity: Option<QuantityInput>,
    /// N, samples per segment (at most the records' length, rule
    /// `domain`); default the largest power of two at most a quarter of
    /// the records (7 averages at half overlap), at least 8. One segment
    /// per hit of an impact test: N = the samples of one hit and
    /// `overlap` 0, the hits one after the other.
    pub segment: Option<SegmentLength>,
    /// The part of a segment shared with the next, ⌊overlap·N⌋ samples;
    /// default 0.5.
    pub overlap: Option<OverlapFraction>,
    /// The outputs' window (and the inputs' without `input_window`);
    /// default Hann.
    pub window: Option<WindowInput>,
    /// The inputs' own window (a force window on a hammer's record).
    pub input_window: Option<WindowInput>,
    /// Default `h1`.
    pub estimator: Option<EstimatorInput>,
    /// Subtract each segment's mean before windowing (default false).
    pub detrend: Option<bool>,
}

impl crate::http::json::Records for FrfEstimateRequest {
    const UFF: Option<Layout> = Some(Layout::Records {
        inputs: Some("/inputs"),
        outputs: "/outputs",
        quantity: Some("quantity"),
    });
}

/// One record [N, or the unit of `quantity`] (at most --max-samples
/// samples).
#[derive(Deserialize, ToSchema)]
#[schema(as = MeasuredRecord, min_items = 8, max_items = 1_000_000)]
pub struct MeasuredRecordDoc(pub Vec<SignedValue>);

/// The FRFs of one input, in the shape `/v1/identify/frf` takes as `frf`.
#[derive(Debug, Serialize, ToSchema)]
pub struct EstimatedFrf {
    /// Always `hz`.
    pub unit: FrequencyUnit,
    /// k f_s / N [Hz] of the bins kept.
    pub frequency: Vec<f64>,
    pub quantity: QuantityInput,
    /// One FRF per output: response per newton, `{re, im}` under the
    /// service's e^{iωt} convention (the response to F e^{iωt} is H F e^{iωt}).
    pub responses: Vec<ComplexVector>,
}

/// FRFs, coherence and auto-spectra at the bins kept.
#[derive(Debug, Serialize, ToSchema)]
pub struct FrfEstimate {
    /// How the FRFs were formed.
    pub method: String,
    /// `h1`, `h2` or `hv`.
    pub estimator: EstimatorInput,
    /// The bins' frequencies [Hz] (0 to f_s/2, those left out missing).
    pub frequency_hz: Vec<f64>,
    /// One entry per input: its FRFs to every output.
    pub frf: Vec<EstimatedFrf>,
    /// `coherence[i][bin]`: the (multiple, for several inputs) coherence of
    /// output i, in [0, 1]; 0 where the output has no power.
    pub coherence: Vec<Vec<f64>>,
    /// `input_psd[j][bin]`: one-sided auto-spectral density [N²/Hz],
    /// 2 Σ|X|²/(K f_s Σwₙ²) as `scipy.signal.welch` scales it.
    pub input_psd: Vec<Vec<f64>>,
    /// `output_psd[i][bin]`, in the unit of `quantity` squared per Hz.
    pub output_psd: Vec<Vec<f64>>,
    /// K, the segments averaged.
    pub averages: usize,
    /// N.
    pub segment: usize,
    /// Samples shared by consecutive segments.
    pub overlap: usize,
    /// f_s / N.
    pub resolution: FrequencyOut,
    /// σ [1/s] that the outputs' exponential window adds to every pole's
    /// decay rate ζωn (0 for other windows).
    pub window_decay_rate: f64,
    pub warnings: Vec<String>,
}

impl Columnar for FrfEstimate {
    /// `frequency_hz`, per output i `coherence_output{i}` and
    /// `psd_output{i}`, per input j `psd_input{j}` and
    /// `re_frf{j}_output{i}`, `im_frf{j}_output{i}`.
    fn take_columns(&mut self) -> Table {
        let mut cols = vec![Column::field(
            "frequency_hz",
            "Hz",
            std::mem::take(&mut self.frequency_hz),
        )];
        for (i, c) in std::mem::take(&mut self.coherence).into_iter().enumerate() {
            cols.push(
                Column::numbers(format!("coherence_output{i}"), "", c)
                    .at(format!("/coherence/{i}")),
            );
        }
        for (i, c) in std::mem::take(&mut self.output_psd).into_iter().enumerate() {
            cols.push(
                Column::numbers(format!("psd_output{i}"), "", c).at(format!("/output_psd/{i}")),
            );
        }
        for (j, c) in std::mem::take(&mut self.input_psd).into_iter().enumerate() {
            cols.push(
                Column::numbers(format!("psd_input{j}"), "N²/Hz", c).at(format!("/input_psd/{j}")),
            );
        }
        for (j, frf) in self.frf.iter_mut().enumerate() {
            for (i, r) in std::mem::take(&mut frf.responses).into_iter().enumerate() {
                let at = |part: &str| format!("/frf/{j}/responses/{i}/{part}");
                cols.push(Column::numbers(format!("re_frf{j}_output{i}"), "", r.re).at(at("re")));
                cols.push(Column::numbers(format!("im_frf{j}_output{i}"), "", r.im).at(at("im")));
            }
        }
        Table::new(cols)
    }
}

/// The records' sample rate [Hz]: `sample_rate`, or uniform `time_s`
/// (rule `data`).
pub(super) fn sample_rate(
    check: &mut Check,
    time_s: Option<&[TimeValue]>,
    rate: Option<&PositiveFrequency>,
    samples: usize,
) -> Option<f64> {
    let t = crate::api::load::instants(check, "", time_s, rate, samples)?;
    if !check.is_ok() || t.len() < 2 {
        return None;
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if let Some(i) = (1..t.len()).find(|&i| ((t[i] - t[i - 1]) - dt).abs() > UNIFORM * dt) {
        check.rule(
            Rule::Data,
            format!("/time_s/{i}"),
            "spectral estimation needs uniform sampling: this step differs from the mean step (resample the records first, or give `sample_rate`)",
        );
        return None;
    }
    Some(1.0 / dt)
}

/// The lengths of the records `lists` (named by their keys), which must
/// all be as long as the first (rule `sizes`), of 8 to --max-samples
/// samples, with records × samples at most 8 × --max-samples (rule
/// `cost`); their common length.
pub(super) fn record_sizes(
    check: &mut Check,
    lists: &[(&str, &[Vec<SignedValue>])],
    limits: &Limits,
) -> usize {
    let (first, len) = lists
        .iter()
        .find_map(|(key, list)| list.first().map(|r| (*key, r.len())))
        .unwrap_or(("", 0));
    if !first.is_empty() {
        check.len(&format!("/{first}/0"), len, MIN_SAMPLES, limits.max_samples);
    }
    let mut records = 0usize;
    for (key, list) in lists {
        records += list.len();
        for (k, r) in list.iter().enumerate() {
            if r.len() != len {
                check.rule(
                    Rule::Sizes,
                    format!("/{key}/{k}"),
                    format!("has {} samples, /{first}/0 {len}", r.len()),
                );
            }
        }
    }
    let total = len.saturating_mul(records);
    if total > RECORD_VALUES_PER_LIMIT.saturating_mul(limits.max_samples) {
        let last = lists.last().map_or("", |l| l.0);
        check.rule(
            Rule::Cost,
            format!("/{last}"),
            format!(
                "records × samples is {total}, over {RECORD_VALUES_PER_LIMIT} × --max-samples ({})",
                limits.max_samples
            ),
        );
    }
    len
}

/// The spectral sums and answer numbers per bin of a spectral estimate.
pub(super) struct PerBin {
    /// Complex sums accumulated (rule `cost`).
    pub sums: usize,
    /// Numbers in the answer.
    pub answer: usize,
}

/// N and L from `segment`, `overlap` and the records' length (rules
/// `domain`, `data`, `cost`): N by default the largest power of two at
/// most a quarter of the records, at least 8; L = ⌊overlap·N⌋, overlap by
/// default ½.
pub(super) fn segmentation(
    check: &mut Check,
    at: &str,
    segment: Option<SegmentLength>,
    overlap: Option<OverlapFraction>,
    len: usize,
    per_bin: PerBin,
    limits: &Limits,
) -> (usize, usize) {
    let n = segment.map_or_else(
        || 1 << (len / 4).max(MIN_SAMPLES).ilog2(),
        |s| s.get() as usize,
    );
    let overlap = overlap.map_or(0.5, |o| o.get());
    let l = ((overlap * n as f64).floor() as usize).min(n - 1);
    if n > len && check.is_ok() {
        check.rule(
            Rule::Domain,
            format!("{at}/segment"),
            format!("a segment of {n} samples is longer than the records ({len})"),
        );
    }
    let bins = n / 2 + 1;
    let spectra = bins.saturating_mul(per_bin.sums);
    if spectra > SPECTRA_PER_LIMIT.saturating_mul(limits.max_samples) {
        check.rule(
            Rule::Cost,
            format!("{at}/segment"),
            format!(
                "{bins} bins × {} is {spectra} spectral sums, over {SPECTRA_PER_LIMIT} × --max-samples ({}): use shorter segments or fewer records",
                per_bin.sums, limits.max_samples
            ),
        );
    }
    check.answer_size(
        &format!("{at}/segment"),
        bins.saturating_mul(per_bin.answer),
        limits.answer_budget(),
    );
    (n, l)
}

fn estimate_of(
    req: FrfEstimateRequest,
    limits: &Limits,
    deadline: &Deadline,
) -> Result<FrfEstimate, ApiError> {
    let mut check = Check::new();
    check.len("/inputs", req.inputs.len(), 1, MAX_INPUTS);
    check.len("/outputs", req.outputs.len(), 1, limits.max_dofs);
    let lists = [("inputs", &req.inputs[..]), ("outputs", &req.outputs[..])];
    let len = record_sizes(&mut check, &lists, limits);
    let fs = sample_rate(
        &mut check,
        req.time_s.as_deref(),
        req.sample_rate.as_ref(),
        len,
    );
    let (p, q) = (req.inputs.len(), req.outputs.len());
    let per_bin = PerBin {
        sums: p * p + p * q + q,
        answer: 2 * p * q + p + 2 * q + 1,
    };
    let (n, overlap) = segmentation(
        &mut check,
        "",
        req.segment,
        req.overlap,
        len,
        per_bin,
        limits,
    );
    let estimator = req.estimator.unwrap_or_default();
    if req.inputs.len() > 1 && estimator != EstimatorInput::H1 {
        check.rule(
            Rule::Domain,
            "/estimator",
            "H2 and Hv are for one input: use h1 with several",
        );
    }
    let fs = check.finish_with(fs)?;
    let output_window = req
        .window
        .as_ref()
        .map_or(Window::Hann, WindowInput::window);
    let settings = Settings {
        segment: n,
        overlap,
        input_window: req
            .input_window
            .as_ref()
            .map_or(output_window, WindowInput::window),
        output_window,
        estimator: match estimator {
            EstimatorInput::H1 => Estimator::H1,
            EstimatorInput::H2 => Estimator::H2,
            EstimatorInput::Hv => Estimator::Hv,
        },
        detrend: req.detrend.unwrap_or(false),
    };
    let averages = settings.segments(len);
    if averages < req.inputs.len() {
        return Err(ApiError::rule(
            Rule::Data,
            "/segment",
            format!(
                "{averages} segments cannot separate {} inputs: at least as many segments as inputs are needed (shorter segments, more overlap or longer records)",
                req.inputs.len()
            ),
        ));
    }
    let records = |list: &[Vec<SignedValue>]| -> Vec<Vec<f64>> {
        list.iter().map(|r| crate::api::domain::values(r)).collect()
    };
    let e = frf_estimate::estimate(
        &records(&req.inputs),
        &records(&req.outputs),
        fs,
        &settings,
        deadline,
    )
    .map_err(|e| ApiError::from_solver(e, |p| format!("/{p}")))?;
    if e.frequency_hz.is_empty() {
        return Err(ApiError::rule(
            Rule::Data,
            "/inputs",
            "the inputs have no power at any frequency (or move together): no FRF can be formed",
        ));
    }
    let decay = settings.output_window.decay_rate(n, fs);
    Ok(answer(e, &req, estimator, &settings, fs, decay))
}

fn answer(
    e: Estimate,
    req: &FrfEstimateRequest,
    estimator: EstimatorInput,
    settings: &Settings,
    fs: f64,
    decay: f64,
) -> FrfEstimate {
    let mut warnings = Vec::new();
    if e.averages == 1 && req.inputs.len() == 1 {
        warnings.push(
            "one segment: the coherence of a single average is 1 by construction and says nothing of the noise"
                .to_string(),
        );
    }
    if e.dropped > 0 {
        warnings.push(format!(
            "{} bins are left out: there the inputs have no power (or move together) or the estimator divides by zero",
            e.dropped
        ));
    }
    if decay > 0.0 {
        warnings.push(format!(
            "the exponential window adds {decay} 1/s to every pole's decay rate: subtract it from ζωn of the modes identified from these FRFs"
        ));
    }
    let quantity = req.quantity.unwrap_or_default();
    let frf = e
        .frf
        .into_iter()
        .map(|per_output| EstimatedFrf {
            unit: FrequencyUnit::Hz,
            frequency: e.frequency_hz.clone(),
            quantity,
            responses: per_output
                .into_iter()
                .map(|h| ComplexVector::collect(h.into_iter()))
                .collect(),
        })
        .collect();
    FrfEstimate {
        method: format!(
            "Welch: {} segments of {} samples overlapping by {}, FFT per segment, spectra averaged",
            e.averages, settings.segment, settings.overlap
        ),
        estimator,
        frequency_hz: e.frequency_hz,
        frf,
        coherence: e.coherence,
        input_psd: e.input_psd,
        output_psd: e.output_psd,
        averages: e.averages,
        segment: settings.segment,
        overlap: settings.overlap,
        resolution: FrequencyOut::from_rad_s(hz_to_rad_s(fs / settings.segment as f64)),
        window_decay_rate: decay,
        warnings,
    }
}

/// FRFs from measured force and response records.
///
/// Welch-averaged spectra of windowed, overlapping segments; the FRFs by
/// H1 (through the inputs' cross-spectral matrix for several inputs), H2
/// or Hv, the coherence of each output, and one-sided auto-spectral
/// densities. Each `frf` entry can be posted as `frf` to
/// `/v1/identify/frf`. JSON, CSV or an Arrow stream; the records may come
/// as an Arrow stream (columns `/inputs/0`, `/outputs/0`, …).
#[utoipa::path(post, path = "/v1/identify/frf-estimate", tag = "identify",
    request_body(content(
        (FrfEstimateRequest = "application/json"),
        (ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"),
        (crate::api::render::UffRecords = "text/x-uff"))),
    responses((status = 200, description = "The estimated FRFs",
        content(
            (FrfEstimate = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream")))))]
pub async fn frf_estimate(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<FrfEstimateRequest>,
) -> Result<Response, ApiError> {
    let job = move |limits: &Limits, deadline: &Deadline| estimate_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, None).await
}
