//! `/v1/sdof/*`: properties, free and forced response, sweeps (5.2–5.5).

pub mod forced_response;
pub mod free_response;
pub mod input;
pub mod properties;
pub mod response;
pub mod sweep;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::domain::SignedValue;
use crate::solver::sdof::Regime;

/// Damping regime.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RegimeOut {
    Undamped,
    Underdamped,
    CriticallyDamped,
    Overdamped,
}

impl From<Regime> for RegimeOut {
    fn from(r: Regime) -> Self {
        match r {
            Regime::Undamped => Self::Undamped,
            Regime::Underdamped => Self::Underdamped,
            Regime::CriticallyDamped => Self::CriticallyDamped,
            Regime::Overdamped => Self::Overdamped,
        }
    }
}

/// Maps a solver parameter name to its place in an SDOF request.
fn sdof_pointer(param: &str) -> String {
    match param {
        "frequency" => "/excitation/frequency".into(),
        other => format!("/system/{other}"),
    }
}

/// Initial conditions x(0), ẋ(0).
#[derive(Debug, Clone, Copy, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// x(0) [m]; default 0 for a free response, C for a forced one.
    pub displacement: Option<SignedValue>,
    /// ẋ(0) [m/s]; default 0.
    pub velocity: Option<SignedValue>,
}

impl Initial {
    /// (x(0), ẋ(0)), x(0) defaulting to `default_x` and ẋ(0) to 0.
    fn or(&self, default_x: f64) -> (f64, f64) {
        let x = self.displacement.map_or(default_x, SignedValue::get);
        (x, self.velocity.map_or(0.0, SignedValue::get))
    }
}
