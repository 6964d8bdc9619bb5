//! `POST /v1/identify/operational`: modes from response records alone
//! (operational modal analysis): covariance SSI with a stabilisation
//! diagram, or frequency-domain decomposition with EFDD damping.

use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::frf::DiagramPoleOut;
use super::frf_estimate::{MeasuredRecordDoc, PerBin, WindowInput};
use crate::api::AppState;
use crate::api::common::{ComplexVector, FrequencyOut, FrequencyUnit, Limits, PositiveFrequency};
use crate::api::domain::{
    self, BlockRows, FrequencyValue, ModeCount, ModelOrder, OverlapFraction, SegmentLength,
    SignedValue, TimeValue, UnitFraction,
};
use crate::api::render::{Accept, ArrowStream, Column, Columnar, Table};
use crate::api::rules::Rule;
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::uff::Layout;
use crate::http::validate::Check;
use crate::solver::identify::operational::{self, fdd, ssi};
use crate::solver::identify::stabilisation::{Choice, DiagramPole, default_order};
use crate::solver::identify::{frf_estimate, indicators};
use crate::solver::{Deadline, hz_to_rad_s};

/// Channels × block rows (the side of the block Toeplitz matrix whose SVD
/// is taken) at most.
pub const MAX_TOEPLITZ: usize = 600;
/// Channels² × samples × 2 × block rows (the correlations' products) may
/// reach this many times --max-samples (rule `cost`).
const CORRELATIONS_PER_LIMIT: usize = 2000;
/// Default block rows at least.
const BLOCK_ROWS: usize = 20;
/// Default MAC that bounds an EFDD bell.
const BELL_MAC: f64 = 0.8;

crate::api::common::tag!(SsiTag, "ssi");
crate::api::common::tag!(FddTag, "fdd");

crate::api::shapes::one_of! {
    /// How to identify, by `kind`.
    pub enum MethodInput as "OperationalMethod" from MethodFields {
        fields {
            kind: String,
            block_rows: BlockRows,
            max_order: ModelOrder,
            diagram: bool,
            segment: SegmentLength,
            overlap: OverlapFraction,
            window: WindowInput,
            bell_mac: UnitFraction,
            singular_values: bool,
        }
        /// Covariance-driven stochastic subspace identification: the
        /// output correlations R_k for lags 1 … 2i − 1 in a block Toeplitz
        /// matrix, its SVD, a state-space model at each even order 2 … n,
        /// and the modes as the poles that recur across orders (the
        /// stabilisation diagram: within 1 % in frequency and 5 % in
        /// damping of a pole of the order before).
        Ssi(SsiMethod) kind SsiTag {
            /// i, block rows (default max(20, ⌈n/channels⌉ + 1)); channels
            /// × i at most 600 (rule `cost`), the records longer than 2i
            /// samples (rule `domain`). The lags span 2i/f_s seconds:
            /// give a few periods of the lowest mode.
            block_rows: Option<BlockRows>,
            /// n, the largest model order (default 40, or 4 × `modes`; at
            /// most channels × (i − 1), rule `domain`), rounded down to
            /// even.
            max_order: Option<ModelOrder>,
            /// Also return the stabilisation diagram (default false).
            diagram: Option<bool>,
        }
        /// Frequency-domain decomposition: the outputs' cross-spectral
        /// density matrix per bin (Welch), its singular values s₁ ≥ s₂ ≥ …
        /// with the modes at the peaks of s₁ and the shapes its singular
        /// vector there; the damping by enhanced FDD: the bell of s₁ whose
        /// singular vectors have a MAC of at least `bell_mac` with the
        /// peak's, transformed back to a correlation function whose
        /// logarithmic decrement gives ζ and whose zero crossings give ωd.
        Fdd(FddMethod) kind FddTag {
            /// N, samples per segment (default the largest power of two at
            /// most a quarter of the records). The resolution f_s/N should
            /// be well under the modes' half-power bandwidths 2ζf.
            segment: Option<SegmentLength>,
            /// Part of a segment shared with the next (default 0.5).
            overlap: Option<OverlapFraction>,
            /// Default Hann.
            window: Option<WindowInput>,
            /// The MAC bounding each mode's bell (default 0.8).
            bell_mac: Option<UnitFraction>,
            /// Also return the singular values at every bin (default false).
            singular_values: Option<bool>,
        }
    }
}

/// `POST /v1/identify/operational` request.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OperationalRequest {
    /// Instants [s], uniform and shared by every record (rules `order`,
    /// `data`); or give `sample_rate`.
    #[schema(min_items = 8, max_items = 1_000_000)]
    pub time_s: Option<Vec<TimeValue>>,
    /// Samples per second of every record; or give `time_s`.
    pub sample_rate: Option<PositiveFrequency>,
    /// `outputs[i][sample]`: the responses to an unmeasured broadband
    /// excitation, all as long as each other (rule `sizes`), records ×
    /// samples at most 8 × --max-samples (rule `cost`). The shapes come in
    /// their units.
    #[schema(value_type = Vec<MeasuredRecordDoc>, min_items = 1, max_items = 2000)]
    pub outputs: Vec<Vec<SignedValue>>,
    /// Default `{"kind": "ssi"}`.
    pub method: Option<MethodInput>,
    /// The unit of `poles` and `range` (default hz).
    pub unit: Option<FrequencyUnit>,
    /// How many modes to report (SSI: the most stable; FDD: the most
    /// prominent peaks of s₁). By default every mode: SSI's groups seen at
    /// 3 orders or more and half as many as the best; FDD's peaks standing
    /// 10 times over their valleys (the 50 most prominent).
    pub modes: Option<ModeCount>,
    /// Or choose the modes by approximate natural frequencies in `unit`:
    /// for each, the mode within 10 % of it (SSI: seen at the most
    /// orders; FDD: the highest peak standing twice over its valleys);
    /// rule `data` when there is none, or two choose one mode; not with
    /// `modes` (rule `domain`).
    #[schema(min_items = 1, max_items = 50)]
    pub poles: Option<Vec<FrequencyValue>>,
    /// [lo, hi] in `unit`: the modes' frequencies lie in it.
    #[schema(min_items = 2, max_items = 2)]
    pub range: Option<Vec<FrequencyValue>>,
}

impl crate::http::json::Records for OperationalRequest {
    const UFF: Option<Layout> = Some(Layout::Records {
        inputs: None,
        outputs: "/outputs",
        quantity: None,
    });
}

/// The bell of s₁ EFDD read a mode's damping from.
#[derive(Debug, Serialize, ToSchema)]
pub struct BellOut {
    /// Its ends.
    pub lo: FrequencyOut,
    pub hi: FrequencyOut,
    /// The peak of s₁.
    pub peak: FrequencyOut,
    /// Extrema of its correlation function fitted for the decrement; 0
    /// when there were too few and the damping is the bell's half-power
    /// bandwidth (Δω/2ω at half of s₁'s peak).
    pub extrema: usize,
}

/// One identified mode.
#[derive(Debug, Serialize, ToSchema)]
pub struct OperationalMode {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
    /// The shape at the outputs, its largest component 1.
    pub shape: ComplexVector,
    /// Modal phase collinearity of `shape`, in [0, 1] (1 for a normal mode).
    pub mpc: f64,
    /// Mean phase deviation [°] of `shape` (0 for a normal mode).
    pub mpd_degrees: f64,
    /// Complexity of `shape` in [0, 1]: its part in quadrature with its
    /// principal direction over its part along it, RMS (0 for a normal
    /// mode, 1 for a travelling wave).
    pub complexity: f64,
    /// SSI: the model orders the pole was stable at (null for FDD).
    pub stable_orders: Option<usize>,
    /// FDD: the bell of s₁ (null for SSI).
    pub bell: Option<BellOut>,
}

/// Modes identified from responses alone.
#[derive(Debug, Serialize, ToSchema)]
pub struct OperationalResponse {
    /// How the modes were found.
    pub method: String,
    /// By ascending frequency.
    pub modes: Vec<OperationalMode>,
    /// SSI with `diagram`: every pole of every even order 2 … n, by order
    /// then frequency.
    pub diagram: Option<Vec<DiagramPoleOut>>,
    /// FDD with `singular_values`: the bins' frequencies [Hz] …
    pub frequency_hz: Option<Vec<f64>>,
    /// … and `singular_values[k][bin]`, s₁ ≥ s₂ ≥ … of the cross-spectral
    /// density matrix [unit²/Hz].
    pub singular_values: Option<Vec<Vec<f64>>>,
    pub warnings: Vec<String>,
}

impl Columnar for OperationalResponse {
    /// FDD with `singular_values`: `frequency_hz` and `singular_value{k}`
    /// (no rows otherwise).
    fn take_columns(&mut self) -> Table {
        let Some(frequency) = self.frequency_hz.take() else {
            return Table::default();
        };
        let mut cols = vec![Column::field("frequency_hz", "Hz", frequency)];
        for (k, v) in self
            .singular_values
            .take()
            .unwrap_or_default()
            .into_iter()
            .enumerate()
        {
            cols.push(
                Column::numbers(format!("singular_value{k}"), "", v)
                    .at(format!("/singular_values/{k}")),
            );
        }
        Table::new(cols)
    }
}

/// The method's settings, checked against the records' sizes.
enum Method {
    Ssi(ssi::Settings, bool),
    Fdd(fdd::Settings, bool),
}

fn ssi_settings(
    check: &mut Check,
    m: &SsiMethod,
    choice: Choice,
    band: (f64, f64),
    (q, len): (usize, usize),
    limits: &Limits,
) -> ssi::Settings {
    let asked = m.max_order.map(|n| n.get() as usize);
    let order = asked.unwrap_or_else(|| default_order(&choice));
    let i = m.block_rows.map_or_else(
        || BLOCK_ROWS.max(order.div_ceil(q.max(1)) + 1),
        |i| i.get() as usize,
    );
    if q.saturating_mul(i) > MAX_TOEPLITZ {
        check.rule(
            Rule::Cost,
            "/method/block_rows",
            format!("channels × block rows is {}, over {MAX_TOEPLITZ}", q * i),
        );
    }
    let products = (q * q).saturating_mul(len).saturating_mul(2 * i);
    if products > CORRELATIONS_PER_LIMIT.saturating_mul(limits.max_samples) {
        check.rule(
            Rule::Cost,
            "/outputs",
            format!(
                "channels² × samples × 2 × block rows is {products}, over {CORRELATIONS_PER_LIMIT} × --max-samples ({})",
                limits.max_samples
            ),
        );
    }
    // an order over channels × (i − 1), or records of 2i samples or
    // fewer, are refused by ssi::identify before its work
    let max_order = asked.unwrap_or_else(|| order.min(q * (i - 1)));
    ssi::Settings {
        block_rows: i,
        max_order: (max_order & !1).max(2),
        choice,
        band,
    }
}

fn fdd_settings(
    check: &mut Check,
    m: &FddMethod,
    choice: Choice,
    band: (f64, f64),
    (q, len): (usize, usize),
    limits: &Limits,
) -> fdd::Settings {
    let per_bin = PerBin {
        sums: q * q,
        answer: q + 1,
    };
    let (segment, overlap) = super::frf_estimate::segmentation(
        check, "/method", m.segment, m.overlap, len, per_bin, limits,
    );
    let window = m
        .window
        .as_ref()
        .map_or(frf_estimate::Window::Hann, WindowInput::window);
    fdd::Settings {
        spectra: frf_estimate::Settings {
            segment,
            overlap,
            input_window: window,
            output_window: window,
            estimator: frf_estimate::Estimator::H1,
            detrend: true,
        },
        choice,
        band,
        bell_mac: m.bell_mac.map_or(BELL_MAC, |v| v.get()),
    }
}

fn operational_of(
    req: OperationalRequest,
    limits: &Limits,
    deadline: &Deadline,
) -> Result<OperationalResponse, ApiError> {
    let mut check = Check::new();
    check.len("/outputs", req.outputs.len(), 1, limits.max_dofs);
    let len =
        super::frf_estimate::record_sizes(&mut check, &[("outputs", &req.outputs[..])], limits);
    let fs = super::frf_estimate::sample_rate(
        &mut check,
        req.time_s.as_deref(),
        req.sample_rate.as_ref(),
        len,
    );
    let unit = req.unit.unwrap_or(FrequencyUnit::Hz);
    let choice = super::choice(&mut check, req.modes, req.poles.as_deref(), unit);
    let (lo, hi) = super::range(&mut check, req.range.as_deref());
    let band = (unit.rad_s(lo).max(0.0), unit.rad_s(hi));
    let sizes = (req.outputs.len(), len);
    let method = match req.method.unwrap_or(MethodInput::Ssi(SsiMethod {
        kind: SsiTag::Tag,
        block_rows: None,
        max_order: None,
        diagram: None,
    })) {
        MethodInput::Ssi(m) => Method::Ssi(
            ssi_settings(&mut check, &m, choice, band, sizes, limits),
            m.diagram.unwrap_or(false),
        ),
        MethodInput::Fdd(m) => Method::Fdd(
            fdd_settings(&mut check, &m, choice, band, sizes, limits),
            m.singular_values.unwrap_or(false),
        ),
    };
    let fs = check.finish_with(fs)?;
    let y: Vec<Vec<f64>> = req.outputs.iter().map(|r| domain::values(r)).collect();
    let pointer = |p: &str| match p {
        "poles" => "/poles".to_string(),
        "segment" => "/method/segment".to_string(),
        "block_rows" | "max_order" => format!("/method/{p}"),
        _ => "/outputs".to_string(),
    };
    let asked = |choice: &Choice| choice.count();
    match method {
        Method::Ssi(s, with_diagram) => {
            let wanted = asked(&s.choice);
            let id = ssi::identify(&y, fs, &s, deadline)
                .map_err(|e| ApiError::from_solver(e, pointer))?;
            Ok(OperationalResponse {
                method: format!(
                    "covariance-driven SSI: {} block rows, orders 2 … {} (even)",
                    s.block_rows, s.max_order
                ),
                warnings: shortfall(id.modes.len(), wanted),
                modes: id.modes.into_iter().map(mode_out).collect(),
                diagram: with_diagram.then(|| id.diagram.iter().map(pole_out).collect()),
                frequency_hz: None,
                singular_values: None,
            })
        }
        Method::Fdd(s, with_values) => {
            let wanted = asked(&s.choice);
            let id = fdd::identify(&y, fs, &s, deadline)
                .map_err(|e| ApiError::from_solver(e, pointer))?;
            let method = format!(
                "FDD: {} segments of {} samples overlapping by {}, SVD per bin; damping by EFDD (bell MAC ≥ {})",
                id.averages, s.spectra.segment, s.spectra.overlap, s.bell_mac
            );
            Ok(OperationalResponse {
                method,
                warnings: shortfall(id.modes.len(), wanted),
                modes: id.modes.into_iter().map(mode_out).collect(),
                diagram: None,
                frequency_hz: with_values.then_some(id.frequency_hz),
                singular_values: with_values.then_some(id.singular_values),
            })
        }
    }
}

/// A warning when fewer modes were found than asked for.
fn shortfall(found: usize, wanted: Option<usize>) -> Vec<String> {
    match wanted {
        Some(k) if found < k => vec![format!(
            "only {found} modes were found of the {k} asked for"
        )],
        _ if found == 0 => vec![
            "no mode was found: no pole recurs (SSI) or no peak stands out (FDD) in the range"
                .to_string(),
        ],
        _ => Vec::new(),
    }
}

fn mode_out(m: operational::Mode) -> OperationalMode {
    let hz = |f: f64| FrequencyOut::from_rad_s(hz_to_rad_s(f));
    OperationalMode {
        natural_frequency: FrequencyOut::from_rad_s(m.omega_n),
        damping_ratio: m.zeta,
        mpc: indicators::modal_phase_collinearity(&m.shape),
        mpd_degrees: indicators::mean_phase_deviation(&m.shape).to_degrees(),
        complexity: indicators::complexity(&m.shape),
        shape: ComplexVector::collect(m.shape.iter().copied()),
        stable_orders: m.stable_orders,
        bell: m.bell.map(|b| BellOut {
            lo: hz(b.lo_hz),
            hi: hz(b.hi_hz),
            peak: hz(b.peak_hz),
            extrema: b.extrema,
        }),
    }
}

fn pole_out(p: &DiagramPole) -> DiagramPoleOut {
    DiagramPoleOut {
        order: p.order,
        natural_frequency: FrequencyOut::from_rad_s(p.omega_n),
        damping_ratio: p.zeta,
        frequency_stable: p.frequency_stable,
        stable: p.stable,
    }
}

/// Modes from response records alone (operational modal analysis).
///
/// Covariance-driven stochastic subspace identification with a
/// stabilisation diagram (`method.kind` `ssi`, the default), or
/// frequency-domain decomposition with enhanced-FDD damping (`fdd`). The
/// excitation is unmeasured and assumed broadband (white over the modes'
/// band). JSON, CSV or an Arrow stream (FDD's singular values as columns);
/// the records may come as an Arrow stream (columns `/outputs/0`, …).
#[utoipa::path(post, path = "/v1/identify/operational", tag = "identify",
    request_body(content(
        (OperationalRequest = "application/json"),
        (ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"),
        (crate::api::render::UffRecords = "text/x-uff"))),
    responses((status = 200, description = "The identified modes",
        content(
            (OperationalResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream"),
            (String = "image/svg+xml")))))]
pub async fn operational(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<OperationalRequest>,
) -> Result<Response, ApiError> {
    let job = move |limits: &Limits, deadline: &Deadline| operational_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, Some(figure)).await
}

/// SSI's stabilisation diagram (with `diagram`), FDD's singular values
/// with the modes' peaks marked (with `singular_values`), or the modes'
/// frequencies and damping ratios.
fn figure(r: &OperationalResponse) -> crate::api::render::Figure {
    use crate::api::figures;
    let hz: Vec<f64> = r.modes.iter().map(|m| m.natural_frequency.hz).collect();
    let panel = match (&r.diagram, &r.frequency_hz, &r.singular_values) {
        (Some(poles), _, _) => figures::stabilisation(poles, &hz),
        (None, Some(f), Some(values)) => {
            let named: Vec<(String, &[f64])> = values
                .iter()
                .enumerate()
                .map(|(k, v)| (format!("s{}", k + 1), &v[1.min(v.len())..]))
                .collect();
            // without the DC bin, which detrending empties
            let f = &f[1.min(f.len())..];
            let mut panel = figures::panel("Singular value [unit²/Hz]", f, &named);
            panel.log_y = crate::api::render::wants_log(named[0].1.iter().copied());
            panel.markers = r
                .modes
                .iter()
                .enumerate()
                .filter_map(|(k, m)| {
                    let peak = m.bell.as_ref()?.peak.hz;
                    let b = f.iter().position(|&x| x >= peak)?;
                    Some(crate::api::render::Marker {
                        label: format!("mode {k}"),
                        x: peak,
                        y: named[0].1[b],
                    })
                })
                .collect();
            panel
        }
        _ => figures::mode_map(
            &r.modes
                .iter()
                .map(|m| (m.natural_frequency.hz, m.damping_ratio))
                .collect::<Vec<_>>(),
        ),
    };
    crate::api::render::Figure {
        title: format!("{} modes from responses alone", r.modes.len()),
        x_label: "Frequency [Hz]".into(),
        log_x: false,
        panels: vec![panel],
    }
}
