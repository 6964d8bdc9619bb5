//! `POST /v1/design/absorber`: a tuned vibration absorber (5.6.4).

use crate::api::Serialized;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::AppState;
use crate::api::common::{FrequencyOut, PositiveFrequency};
use crate::api::domain::{MagnitudeValue, Mass, MassRatio, Stiffness};
use crate::http::json::ApiJson;
use crate::http::problem::ApiError;
use crate::solver::design::absorber::{self as tuned, Oscillator};

/// The primary system m₁, k₁, c₁.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PrimaryInput {
    /// m₁ [kg].
    pub mass: Mass,
    /// k₁ [N/m].
    pub stiffness: Stiffness,
    /// c₁ [N·s/m]; default 0.
    pub damping: Option<MagnitudeValue>,
}

/// How to tune the absorber.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Tuning {
    /// Undamped absorber with k₂/m₂ = ω² at the target (the default).
    #[default]
    Antiresonance,
    /// Den Hartog's optimum damped absorber for the primary's resonance.
    DenHartog,
}

crate::api::shapes::one_of! {
    /// `POST /v1/design/absorber` request: the absorber's mass as
    /// `absorber_mass` or as `mass_ratio` (not both).
    pub enum AbsorberRequest from AbsorberFields {
        fields {
            primary: PrimaryInput,
            target_frequency: PositiveFrequency,
            absorber_mass: Mass,
            mass_ratio: MassRatio,
            tuning: Tuning,
        }
        /// An absorber of given mass.
        ByMass(AbsorberByMass) given(absorber_mass) {
            primary: PrimaryInput,
            /// The excitation frequency to suppress.
            target_frequency: PositiveFrequency,
            /// m₂ [kg].
            absorber_mass: Mass,
            /// Default `antiresonance`.
            tuning: Option<Tuning>,
        }
        /// An absorber of given mass ratio (default μ = 0.05).
        ByRatio(AbsorberByRatio) {
            primary: PrimaryInput,
            /// The excitation frequency to suppress.
            target_frequency: PositiveFrequency,
            /// μ = m₂/m₁; default 0.05.
            mass_ratio: Option<MassRatio>,
            /// Default `antiresonance`.
            tuning: Option<Tuning>,
        }
    }
}

impl AbsorberRequest {
    /// The primary, the target ω [rad/s], the absorber mass m₂ [kg] and
    /// the tuning.
    fn parts(&self) -> (PrimaryInput, f64, f64, Tuning) {
        match self {
            AbsorberRequest::ByMass(r) => (
                r.primary,
                r.target_frequency.rad_s(),
                r.absorber_mass.get(),
                r.tuning.unwrap_or_default(),
            ),
            AbsorberRequest::ByRatio(r) => {
                let mu = r.mass_ratio.map_or(DEFAULT_MASS_RATIO, MassRatio::get);
                (
                    r.primary,
                    r.target_frequency.rad_s(),
                    mu * r.primary.mass.get(),
                    r.tuning.unwrap_or_default(),
                )
            }
        }
    }
}

/// μ of an absorber given neither its mass nor its mass ratio.
const DEFAULT_MASS_RATIO: f64 = 0.05;

/// The absorber m₂, k₂, c₂.
#[derive(Debug, Serialize, ToSchema)]
pub struct AbsorberOut {
    /// m₂ [kg].
    pub mass: f64,
    /// k₂ [N/m].
    pub stiffness: f64,
    /// c₂ [N·s/m].
    pub damping: f64,
}

/// A designed absorber and its effect.
#[derive(Debug, Serialize, ToSchema)]
pub struct AbsorberResponse {
    pub tuning: Tuning,
    pub absorber: AbsorberOut,
    /// μ = m₂/m₁.
    pub mass_ratio: f64,
    /// √(k₂/m₂).
    pub absorber_frequency: FrequencyOut,
    /// Undamped natural frequencies of primary plus absorber, ascending.
    pub natural_frequencies: Vec<FrequencyOut>,
    /// |X₁|k₁/F at the target frequency without the absorber; null when
    /// it is unbounded (`before_unbounded`).
    pub amplitude_ratio_before: Option<f64>,
    /// True when the primary alone is undamped and driven exactly at its
    /// natural frequency: its amplitude grows without bound (no steady
    /// state), so `amplitude_ratio_before` is null; the design is still
    /// valid (the textbook case of an absorber tuned to the resonance).
    pub before_unbounded: bool,
    /// |X₁|k₁/F at the target frequency with the absorber.
    pub amplitude_ratio_after: f64,
    pub warnings: Vec<String>,
}

fn absorber_of(req: AbsorberRequest) -> Result<AbsorberResponse, ApiError> {
    let (primary, w, m2, tuning) = req.parts();
    let m1 = primary.mass.get();
    let k1 = primary.stiffness.get();
    let c1 = primary.damping.map_or(0.0, MagnitudeValue::get);
    let primary = Oscillator {
        mass: m1,
        stiffness: k1,
        damping: c1,
    };
    let d = tuned::design(
        primary,
        m2,
        w,
        match tuning {
            Tuning::Antiresonance => tuned::Tuning::Antiresonance,
            Tuning::DenHartog => tuned::Tuning::DenHartog,
        },
    )?;
    let warnings = d
        .detuned_from_target
        .map(|wp| {
            format!(
                "Den Hartog's optimum is tuned to the primary's natural frequency {wp} rad/s, not to the target {w} rad/s"
            )
        })
        .into_iter()
        .collect();
    Ok(AbsorberResponse {
        tuning,
        absorber: AbsorberOut {
            mass: d.absorber.mass,
            stiffness: d.absorber.stiffness,
            damping: d.absorber.damping,
        },
        mass_ratio: m2 / m1,
        absorber_frequency: FrequencyOut::from_rad_s(d.absorber_frequency),
        natural_frequencies: d
            .natural_frequencies
            .into_iter()
            .map(FrequencyOut::from_rad_s)
            .collect(),
        amplitude_ratio_before: d.ratio_before,
        before_unbounded: d.ratio_before.is_none(),
        amplitude_ratio_after: d.ratio_after,
        warnings,
    })
}

/// Designs a tuned vibration absorber for a primary mass on a spring.
#[utoipa::path(post, path = "/v1/design/absorber", tag = "design",
    request_body = AbsorberRequest,
    responses((status = 200, description = "The absorber", body = AbsorberResponse)))]
pub async fn absorber(
    State(app): State<AppState>,
    ApiJson(req): ApiJson<AbsorberRequest>,
) -> Result<Serialized<AbsorberResponse>, ApiError> {
    app.compute_json(move |_, _| absorber_of(req)).await
}
