//! `/v1/identify/*`: parameters from measurements (5.3.2, 5.4.6).

use crate::api::Serialized;
use crate::api::rules::Rule;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::common::{FrequencyOut, FrequencyUnit, Limits};
use super::domain::{
    self, FrequencyValue, LogDecrementValue, MagnitudeValue, PositiveFrequencyValue,
    PositiveTimeValue, PositiveValue, SignedTimeValue, SignedValue, TimeValue,
};
use super::sampled::SampledIn;
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::http::validate::Check;
use crate::solver::identify::{self, free_decay, half_power};

/// A static test: deflection d under force F, so k = F/d.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StaticTest {
    /// F [N].
    pub force: PositiveValue,
    /// d [m].
    pub deflection: PositiveValue,
}

impl StaticTest {
    /// (F, d).
    fn values(&self) -> (f64, f64) {
        (self.force.get(), self.deflection.get())
    }
}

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

/// A decay as sent.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecaySignalIn {
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub time_s: Option<Vec<TimeValue>>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub sample_rate_hz: Option<PositiveFrequencyValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub displacement: Option<Vec<SignedValue>>,
}

/// `POST /v1/identify/free-decay` request as sent (see [`FreeDecayRequestDoc`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeDecayRequest {
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub period_s: Option<PositiveTimeValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub log_decrement: Option<LogDecrementValue>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub peaks: Option<Vec<PeakPoint>>,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    pub signal: Option<DecaySignalIn>,
    /// Absent or null: no static test (as its schema says).
    pub static_test: Option<StaticTest>,
}

/// T and δ read off a record.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ByLogDecrement {
    /// Damped period T [s].
    pub period_s: PositiveTimeValue,
    /// δ = ln(x(tₙ)/x(tₙ₊₁)).
    pub log_decrement: LogDecrementValue,
    pub static_test: Option<StaticTest>,
}

/// Successive peaks measured from the equilibrium (at least 2).
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ByPeaks {
    #[schema(min_items = 2, max_items = 1_000_000)]
    pub peaks: Vec<PeakPoint>,
    pub static_test: Option<StaticTest>,
}

/// Samples at given instants.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TimedDecay {
    /// Strictly increasing instants [s], as many as `displacement`.
    #[schema(min_items = 8, max_items = 1_000_000)]
    pub time_s: Vec<TimeValue>,
    /// x(t) [m].
    #[schema(min_items = 8, max_items = 1_000_000)]
    pub displacement: Vec<SignedValue>,
}

/// Samples at a fixed rate.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RatedDecay {
    /// fs [Hz].
    pub sample_rate_hz: PositiveFrequencyValue,
    /// x(t) [m].
    #[schema(min_items = 8, max_items = 1_000_000)]
    pub displacement: Vec<SignedValue>,
}

/// A measured decay: `{time_s, displacement}` or `{sample_rate_hz, displacement}`.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
pub enum DecaySignal {
    Timed(TimedDecay),
    Rated(RatedDecay),
}

/// A measured decay, possibly noisy and about a non-zero equilibrium.
#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BySignal {
    pub signal: DecaySignal,
    pub static_test: Option<StaticTest>,
}

/// `POST /v1/identify/free-decay` request: one of the three forms.
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = FreeDecayRequest)]
pub enum FreeDecayRequestDoc {
    LogDecrement(ByLogDecrement),
    Peaks(ByPeaks),
    Signal(BySignal),
}

super::common::schema_as!(FreeDecayRequest, FreeDecayRequestDoc);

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
    let forms = [
        req.period_s.is_some() || req.log_decrement.is_some(),
        req.peaks.is_some(),
        req.signal.is_some(),
    ];
    if forms.iter().filter(|&&f| f).count() != 1 {
        check.fail(
            "",
            "give exactly one of: `period_s` with `log_decrement`, `peaks`, or `signal`",
        );
    }
    let static_test = req.static_test.map(|s| s.values());
    let map = |e| {
        ApiError::from_solver(e, |p| match p {
            "displacement" => "/signal/displacement".into(),
            other => format!("/{other}"),
        })
    };
    let (decay, method) = if let Some(signal) = &req.signal {
        let input = SampledIn {
            time_s: signal.time_s.as_deref(),
            sample_rate_hz: signal.sample_rate_hz,
            samples: signal.displacement.as_deref(),
            key: "displacement",
        };
        let parsed = input.signal(&mut check, "/signal", limits);
        check.finish()?;
        let (s, _) = parsed.ok_or_else(|| ApiError::field("/signal", "is not a valid signal"))?;
        (
            free_decay::from_signal(&s, deadline).map_err(map)?,
            DecayMethod::LeastSquares,
        )
    } else if let Some(peaks) = &req.peaks {
        check.len("/peaks", peaks.len(), 2, limits.max_samples);
        check.finish()?;
        let t: Vec<f64> = peaks.iter().map(|p| p.time_s.get()).collect();
        let x: Vec<f64> = peaks.iter().map(|p| p.displacement.get()).collect();
        (
            free_decay::from_peaks(&t, &x).map_err(map)?,
            DecayMethod::Peaks,
        )
    } else {
        let (Some(t), Some(d)) = (req.period_s, req.log_decrement) else {
            check.fail("", "`period_s` and `log_decrement` go together");
            return Err(check.finish().unwrap_err());
        };
        check.finish()?;
        (
            free_decay::from_log_decrement(t.get(), d.get()),
            DecayMethod::LogDecrement,
        )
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
#[utoipa::path(post, path = "/v1/identify/free-decay", tag = "identify",
    request_body = FreeDecayRequest,
    responses((status = 200, description = "The identified decay", body = FreeDecayResponse)))]
pub async fn free_decay(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<FreeDecayRequest>,
) -> Result<Serialized<FreeDecayResponse>, ApiError> {
    app.compute_json(move |limits, deadline| decay_of(req, limits, deadline))
        .await
}

/// A measured amplitude–frequency curve around one resonance.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AmplitudeCurve {
    pub unit: FrequencyUnit,
    /// Strictly increasing frequencies, in `unit`.
    #[schema(min_items = 5, max_items = 1_000_000)]
    pub frequency: Vec<FrequencyValue>,
    /// Amplitudes, as many as `frequency`.
    #[schema(min_items = 5, max_items = 1_000_000)]
    pub amplitude: Vec<MagnitudeValue>,
}

/// `POST /v1/identify/half-power` request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HalfPowerRequest {
    pub response: AmplitudeCurve,
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub static_test: Option<StaticTest>,
}

/// A point of the curve.
#[derive(Debug, Serialize, ToSchema)]
pub struct CurvePoint {
    pub frequency: FrequencyOut,
    pub amplitude: f64,
}

/// ωn and ζ from a pair of half-power frequencies, exactly.
#[derive(Debug, Serialize, ToSchema)]
pub struct ExactInversion {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
}

/// The least-squares fit of X = X_s/√((1 − r²)² + (2ζr)²).
#[derive(Debug, Serialize, ToSchema)]
pub struct CurveFit {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
    /// X_s, the static (ω → 0) amplitude.
    pub static_amplitude: f64,
    pub residual_rms: f64,
}

/// The half-power analysis of a resonance curve (5.4.6).
#[derive(Debug, Serialize, ToSchema)]
pub struct HalfPowerResponse {
    /// ωmax and Xmax (refined between samples).
    pub peak: CurvePoint,
    /// ω₁ (null when the curve does not fall to Xmax/√2 below the peak).
    pub lower: Option<FrequencyOut>,
    /// ω₂ (null when it does not above).
    pub upper: Option<FrequencyOut>,
    /// Δω = ω₂ − ω₁.
    pub bandwidth: Option<FrequencyOut>,
    /// ζ ≈ Δω/(2ωmax), the half-power rule.
    pub damping_ratio: Option<f64>,
    /// ωn ≈ ωmax.
    pub natural_frequency: FrequencyOut,
    /// The exact inversion of ω₁, ω₂.
    pub exact: Option<ExactInversion>,
    pub fit: CurveFit,
    /// k = F/d (with a static test).
    pub stiffness: Option<f64>,
    /// m = k/ωn² from the fit (with a static test).
    pub mass: Option<f64>,
    /// c = 2ζ√(km) from the fit (with a static test).
    pub damping: Option<f64>,
    pub warnings: Vec<String>,
}

fn half_power_of(
    req: HalfPowerRequest,
    limits: &Limits,
    deadline: &crate::solver::Deadline,
) -> Result<HalfPowerResponse, ApiError> {
    let mut check = Check::new();
    let c = &req.response;
    let (frequency, amplitude) = (domain::values(&c.frequency), domain::values(&c.amplitude));
    let n = frequency.len();
    check.len("/response/frequency", n, 5, limits.max_frequencies);
    if amplitude.len() != n {
        check.rule(
            Rule::Sizes,
            "/response/amplitude",
            format!("has {} entries but `frequency` has {n}", amplitude.len()),
        );
    }
    if let Some(i) = crate::solver::first_not_increasing(&frequency) {
        check.rule(
            Rule::Order,
            format!("/response/frequency/{i}"),
            "frequencies must increase strictly",
        );
    }
    let static_test = req.static_test.map(|s| s.values());
    check.finish()?;
    let w: Vec<f64> = frequency.iter().map(|&f| c.unit.rad_s(f)).collect();
    let h = half_power::analyse(&w, &amplitude, deadline)
        .map_err(|e| ApiError::from_solver(e, |_| "/response/amplitude".into()))?;
    let (wn, z, xs, rms) = h.fit;
    let mut warnings = Vec::new();
    if h.band.is_none() {
        warnings.push("the curve does not fall to Xmax/√2 on both sides of the peak: no half-power band (ζ from the fit only)".into());
    }
    let physical = static_test.map(|(f, d)| identify::physical(wn, z, f, d));
    Ok(HalfPowerResponse {
        peak: CurvePoint {
            frequency: FrequencyOut::from_rad_s(h.peak.0),
            amplitude: h.peak.1,
        },
        lower: h.band.map(|b| FrequencyOut::from_rad_s(b.0)),
        upper: h.band.map(|b| FrequencyOut::from_rad_s(b.1)),
        bandwidth: h.band.map(|b| FrequencyOut::from_rad_s(b.1 - b.0)),
        damping_ratio: h.band.map(|b| (b.1 - b.0) / (2.0 * h.peak.0)),
        natural_frequency: FrequencyOut::from_rad_s(h.peak.0),
        exact: h.exact.map(|(w, z)| ExactInversion {
            natural_frequency: FrequencyOut::from_rad_s(w),
            damping_ratio: z,
        }),
        fit: CurveFit {
            natural_frequency: FrequencyOut::from_rad_s(wn),
            damping_ratio: z,
            static_amplitude: xs,
            residual_rms: rms,
        },
        stiffness: physical.map(|p| p.0),
        mass: physical.map(|p| p.1),
        damping: physical.map(|p| p.2),
        warnings,
    })
}

/// Natural frequency and damping from a measured resonance curve.
///
/// The half-power rule, its exact inversion, and a least-squares fit (notes
/// 5.4.6).
#[utoipa::path(post, path = "/v1/identify/half-power", tag = "identify",
    request_body = HalfPowerRequest,
    responses((status = 200, description = "The analysis", body = HalfPowerResponse)))]
pub async fn half_power(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<HalfPowerRequest>,
) -> Result<Serialized<HalfPowerResponse>, ApiError> {
    app.compute_json(move |limits, deadline| half_power_of(req, limits, deadline))
        .await
}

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
    pub quantity: Option<super::common::QuantityInput>,
    /// One FRF per measured DOF, each as long as `frequency`.
    #[schema(min_items = 1, max_items = 2000)]
    pub responses: Vec<ComplexSeries>,
}

/// `POST /v1/identify/frf` request.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrfRequest {
    pub frf: FrfData,
    /// How many modes to report (the most stable ones).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false, value_type = Option<u64>, minimum = 1, maximum = 50)]
    pub modes: Option<super::common::Count>,
    /// Largest model order of the stabilisation diagram (default 40, or
    /// 4 × modes).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false, value_type = Option<u64>, minimum = 2, maximum = 200)]
    pub max_order: Option<super::common::Count>,
    /// [lo, hi] in `frf.unit`: only these frequencies are fitted.
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false, min_items = 2, max_items = 2)]
    pub range: Option<Vec<FrequencyValue>>,
    /// Also return the fitted FRFs (default false).
    #[serde(default, deserialize_with = "crate::api::common::non_null")]
    #[schema(nullable = false)]
    pub reconstruct: Option<bool>,
}

/// One identified mode.
#[derive(Debug, Serialize, ToSchema)]
pub struct FrfMode {
    pub natural_frequency: FrequencyOut,
    pub damping_ratio: f64,
    /// Damped natural frequency ωd = Im λ.
    pub damped_natural_frequency: FrequencyOut,
    /// λ = −ζωn + iωd.
    pub pole: super::common::ComplexNumber,
    /// The residues, one per response, scaled so the largest is 1.
    pub shape: super::common::ComplexVector,
    /// The residues Rₒ of Rₒ/(iω − λ) + conj, in receptance units.
    pub residues: super::common::ComplexVector,
    /// Model orders at which the pole was stable.
    pub stable_orders: usize,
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
    pub responses: Option<Vec<super::common::ComplexVector>>,
}

/// Modes identified from FRFs.
#[derive(Debug, Serialize, ToSchema)]
pub struct FrfResponse {
    pub modes: Vec<FrfMode>,
    pub fit: FrfFit,
    pub warnings: Vec<String>,
}

fn frf_of(
    req: FrfRequest,
    limits: &Limits,
    deadline: &crate::solver::Deadline,
) -> Result<FrfResponse, ApiError> {
    use crate::solver::identify::{frf, measured};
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
    let modes = req.modes.map(|c| c.0);
    if let Some(k) = modes {
        check.len("/modes", k, 1, 50);
    }
    let max_order = req.max_order.map(|c| c.0);
    if let Some(p) = max_order {
        check.len("/max_order", p, 2, 200);
    }
    let (lo, hi) = match req.range.as_deref() {
        None => (f64::NEG_INFINITY, f64::INFINITY),
        Some(&[lo, hi]) if lo < hi => (lo.get(), hi.get()),
        Some(&[_, _]) => {
            check.rule(Rule::Order, "/range", "must be [lo, hi] with lo < hi");
            (0.0, 0.0)
        }
        Some(_) => {
            check.fail("/range", "must be [lo, hi]");
            (0.0, 0.0)
        }
    };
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
    let pointer = |p: &str| match p {
        "frequency" => "/frf/frequency".to_string(),
        _ => "/frf/responses".to_string(),
    };
    let id = measured::identify(&w, &h, quantity, modes, max_order, deadline)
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
    Ok(FrfResponse {
        modes: id
            .modes
            .iter()
            .map(|m| FrfMode {
                natural_frequency: FrequencyOut::from_rad_s(m.mode.omega_n),
                damping_ratio: m.mode.zeta,
                damped_natural_frequency: FrequencyOut::from_rad_s(m.mode.pole.im),
                pole: super::common::ComplexNumber {
                    re: m.mode.pole.re,
                    im: m.mode.pole.im,
                },
                shape: super::common::ComplexVector::collect(m.shape.iter().copied()),
                residues: super::common::ComplexVector::collect(m.mode.residues.iter().copied()),
                stable_orders: m.mode.stable_orders,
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
                    .map(|fo| super::common::ComplexVector::collect(fo.iter().copied()))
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
#[utoipa::path(post, path = "/v1/identify/frf", tag = "identify",
    request_body = FrfRequest,
    responses((status = 200, description = "The identified modes", body = FrfResponse)))]
pub async fn frf(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<FrfRequest>,
) -> Result<Serialized<FrfResponse>, ApiError> {
    app.compute_json(move |limits, deadline| frf_of(req, limits, deadline))
        .await
}
