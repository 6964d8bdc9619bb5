//! `/v1/identify/*`: parameters from measurements (5.3.2, 5.4.6): one
//! file per endpoint, and the static test they share.

pub mod free_decay;
pub mod frf;
pub mod frf_estimate;
pub mod half_power;
pub mod operational;

use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::common::FrequencyUnit;
use crate::api::domain::{FrequencyValue, ModeCount, PositiveValue};
use crate::api::rules::Rule;
use crate::http::validate::Check;
use crate::solver::identify::stabilisation::Choice;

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

/// The modes asked for: `modes` (how many) or `poles` (approximate
/// frequencies in `unit`), not both (rule `domain`); every stable one
/// when neither is given.
pub fn choice(
    check: &mut Check,
    modes: Option<ModeCount>,
    poles: Option<&[FrequencyValue]>,
    unit: FrequencyUnit,
) -> Choice {
    match (poles, modes) {
        (Some(_), Some(_)) => {
            check.rule(Rule::Domain, "/poles", "give `modes` or `poles`, not both");
            Choice::Auto
        }
        (Some(p), None) => {
            check.len("/poles", p.len(), 1, ModeCount::MAX as usize);
            Choice::Near(p.iter().map(|f| unit.rad_s(f.get())).collect())
        }
        (None, Some(k)) => Choice::Count(k.get() as usize),
        (None, None) => Choice::Auto,
    }
}

/// `range` as [lo, hi] with lo < hi (rule `order`), in its own unit;
/// everything when absent.
pub fn range(check: &mut Check, range: Option<&[FrequencyValue]>) -> (f64, f64) {
    match range {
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
    }
}
