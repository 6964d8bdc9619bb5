//! `POST /v1/identify/free-decay`: ωn and ζ from a decay (5.3.2).

use crate::api::render::{Accept, ArrowStream, Column, Columnar, Table};
use axum::extract::State;
use axum::response::Response;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::StaticTest;
use crate::api::AppState;
use crate::api::common::{FrequencyOut, Limits};
use crate::api::domain::{
    LogDecrementValue, PositiveFrequencyValue, PositiveTimeValue, SignedTimeValue, SignedValue,
    TimeValue,
};
use crate::api::sampled::{SampledIn, Timing};
use crate::http::json::ApiRecords;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::identify;
use crate::solver::identify::free_decay as decay;

/// A peak measured from the equilibrium.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PeakPoint {
    /// t [s].
    pub time_s: SignedTimeValue,
    /// x(t) − equilibrium [m] (> 0).
    pub displacement: SignedValue,
}

/// A peak found in a record, from the equilibrium.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct PeakOut {
    /// t [s].
    pub time_s: f64,
    /// x(t) − equilibrium [m].
    pub displacement: f64,
}

crate::api::shapes::one_of! {
    /// A measured decay: `{time_s, displacement}` or `{sample_rate_hz, displacement}`.
    pub enum DecaySignalIn as "DecaySignal" from DecaySignalFields {
        fields {
            time_s: Vec<TimeValue>,
            sample_rate_hz: PositiveFrequencyValue,
            displacement: Vec<SignedValue>,
        }
        /// Samples at given instants.
        Timed(TimedDecay) {
            /// Strictly increasing instants [s], as many as `displacement`.
            #[schema(min_items = 8, max_items = 1_000_000)]
            time_s: Vec<TimeValue>,
            /// x(t) [m].
            #[schema(min_items = 8, max_items = 1_000_000)]
            displacement: Vec<SignedValue>,
        }
        /// Samples at a fixed rate.
        Rated(RatedDecay) given(sample_rate_hz) {
            /// fs [Hz].
            sample_rate_hz: PositiveFrequencyValue,
            /// x(t) [m].
            #[schema(min_items = 8, max_items = 1_000_000)]
            displacement: Vec<SignedValue>,
        }
    }
}

impl DecaySignalIn {
    /// The record with its samples under `displacement`.
    fn sampled(&self) -> SampledIn<'_> {
        let (timing, samples) = match self {
            DecaySignalIn::Timed(s) => (Timing::Times(&s.time_s), &s.displacement),
            DecaySignalIn::Rated(s) => (Timing::Rate(s.sample_rate_hz), &s.displacement),
        };
        SampledIn {
            timing,
            samples,
            key: "displacement",
        }
    }
}

crate::api::shapes::one_of! {
    /// `POST /v1/identify/free-decay` request: one of the three forms.
    pub enum FreeDecayRequest from FreeDecayFields {
        fields {
            period_s: PositiveTimeValue,
            log_decrement: LogDecrementValue,
            peaks: Vec<PeakPoint>,
            signal: DecaySignalIn,
            static_test: StaticTest,
        }
        /// T and δ read off a record.
        LogDecrement(ByLogDecrement) given(period_s, log_decrement) {
            /// Damped period T [s].
            period_s: PositiveTimeValue,
            /// δ = ln(x(tₙ)/x(tₙ₊₁)).
            log_decrement: LogDecrementValue,
            static_test: Option<StaticTest>,
        }
        /// Successive peaks measured from the equilibrium (at least 2).
        Peaks(ByPeaks) given(peaks) {
            #[schema(min_items = 2, max_items = 1_000_000)]
            peaks: Vec<PeakPoint>,
            static_test: Option<StaticTest>,
        }
        /// A measured decay, possibly noisy and about a non-zero equilibrium.
        Signal(BySignal) given(signal) {
            signal: DecaySignalIn,
            static_test: Option<StaticTest>,
        }
    }
}

impl crate::http::json::Records for FreeDecayRequest {
    const UFF: Option<crate::http::uff::Layout> = Some(crate::http::uff::Layout::Record {
        at: "/signal",
        values: "displacement",
    });
}

impl FreeDecayRequest {
    /// The static test, if any.
    fn static_test(&self) -> Option<StaticTest> {
        match self {
            FreeDecayRequest::LogDecrement(r) => r.static_test,
            FreeDecayRequest::Peaks(r) => r.static_test,
            FreeDecayRequest::Signal(r) => r.static_test,
        }
    }
}

/// How the estimate was made.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DecayMethod {
    /// The formulas of 5.3.2 from T and δ.
    LogDecrement,
    /// Regression over the given peaks.
    Peaks,
    /// Least-squares fit of C + A e^{−σt} cos(ωd t + φ) to the record,
    /// seeded by the peak regression.
    LeastSquares,
}

/// An identified free decay.
#[derive(Debug, Serialize, ToSchema)]
pub struct FreeDecayResponse {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
    pub damped_period_s: f64,
    pub log_decrement: f64,
    pub peaks_used: usize,
    pub method: DecayMethod,
    /// The fitted equilibrium C (signal only).
    pub offset: Option<f64>,
    /// A of the fitted curve x(t) = C + A e^{−ζωn (t − t₀)} cos(ωd (t − t₀)
    /// + φ), t₀ the first instant, ωd = 2π/`damped_period_s` (signal only).
    pub amplitude: Option<f64>,
    /// φ of that curve [rad] (signal only).
    pub phase_rad: Option<f64>,
    /// RMS of the fit's residuals (signal only).
    pub residual_rms: Option<f64>,
    /// δ by regression over the detected peaks alone (signal only).
    pub peak_log_decrement: Option<f64>,
    /// The peaks detected and refined in the signal (maxima and minima,
    /// as measured).
    pub peaks: Vec<PeakOut>,
    /// k = F/d (with a static test).
    pub stiffness: Option<f64>,
    /// m = k/ωn² (with a static test).
    pub mass: Option<f64>,
    /// c = 2ζ√(km) (with a static test).
    pub damping: Option<f64>,
    pub warnings: Vec<String>,
}

fn decay_of(
    req: FreeDecayRequest,
    limits: &Limits,
    deadline: &crate::solver::Deadline,
) -> Result<FreeDecayResponse, ApiError> {
    let mut check = Check::new();
    let static_test = req.static_test().map(|s| s.values());
    let map = |e| {
        ApiError::from_solver(e, |p| match p {
            "displacement" => "/signal/displacement".into(),
            other => format!("/{other}"),
        })
    };
    let (decay, method) = match &req {
        FreeDecayRequest::Signal(r) => {
            let parsed = r.signal.sampled().signal(&mut check, "/signal", limits);
            check.finish()?;
            let (s, _) =
                parsed.ok_or_else(|| ApiError::field("/signal", "is not a valid signal"))?;
            (
                decay::from_signal(&s, deadline).map_err(map)?,
                DecayMethod::LeastSquares,
            )
        }
        FreeDecayRequest::Peaks(r) => {
            check.len("/peaks", r.peaks.len(), 2, limits.max_samples);
            check.finish()?;
            let t: Vec<f64> = r.peaks.iter().map(|p| p.time_s.get()).collect();
            let x: Vec<f64> = r.peaks.iter().map(|p| p.displacement.get()).collect();
            (decay::from_peaks(&t, &x).map_err(map)?, DecayMethod::Peaks)
        }
        FreeDecayRequest::LogDecrement(r) => (
            decay::from_log_decrement(r.period_s.get(), r.log_decrement.get()),
            DecayMethod::LogDecrement,
        ),
    };
    let physical = static_test.map(|(f, d)| identify::physical(decay.omega_n, decay.zeta, f, d));
    let mut warnings = Vec::new();
    if decay.zeta >= 1.0 {
        warnings.push(
            "ζ ≥ 1: a decay that oscillates cannot be critically or over-damped; check the data"
                .into(),
        );
    }
    Ok(FreeDecayResponse {
        natural_frequency: FrequencyOut::from_rad_s(decay.omega_n),
        damping_ratio: decay.zeta,
        damped_period_s: decay.damped_period,
        log_decrement: decay.log_decrement,
        peaks_used: decay.peaks_used,
        method,
        offset: decay.offset,
        amplitude: decay.amplitude,
        phase_rad: decay.phase,
        residual_rms: decay.residual_rms,
        peak_log_decrement: decay.peak_log_decrement,
        peaks: decay
            .peaks
            .iter()
            .map(|&(time_s, displacement)| PeakOut {
                time_s,
                displacement,
            })
            .collect(),
        stiffness: physical.map(|p| p.0),
        mass: physical.map(|p| p.1),
        damping: physical.map(|p| p.2),
        warnings,
    })
}

/// Natural frequency and damping ratio from a free decay.
///
/// From T and δ, measured peaks, or a whole (noisy, offset) record (notes
/// 5.3.2).
///
/// JSON, or its peaks as `text/csv` or an Arrow stream.
#[utoipa::path(post, path = "/v1/identify/free-decay", tag = "identify",
    request_body(content(
        (FreeDecayRequest = "application/json"),
        (crate::api::render::ArrowStream = "application/vnd.apache.arrow.stream"),
        (crate::api::render::CsvRecords = "text/csv"),
        (crate::api::render::UffRecords = "text/x-uff"))),
    responses((status = 200, description = "The identified decay",
        content(
            (FreeDecayResponse = "application/json"),
            (String = "text/csv"),
            (ArrowStream = "application/vnd.apache.arrow.stream")))))]
pub async fn free_decay(
    State(app): State<AppState>,
    accept: Accept,
    ApiRecords(req): ApiRecords<FreeDecayRequest>,
) -> Result<Response, ApiError> {
    let job =
        move |limits: &Limits, deadline: &crate::solver::Deadline| decay_of(req, limits, deadline);
    app.compute_negotiated(&accept, job, None).await
}

impl Columnar for FreeDecayResponse {
    /// One row per peak: `peak_time_s`, `peak_displacement` (a few
    /// objects: also left in the rest of the answer).
    fn take_columns(&mut self) -> Table {
        let (t, x) = self
            .peaks
            .iter()
            .map(|p| (p.time_s, p.displacement))
            .unzip();
        Table::new(vec![
            Column::numbers("peak_time_s", "s", t),
            Column::numbers("peak_displacement", "m", x),
        ])
    }
}
