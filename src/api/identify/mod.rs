//! `/v1/identify/*`: parameters from measurements (5.3.2, 5.4.6): one
//! file per endpoint, and the static test they share.

pub mod free_decay;
pub mod frf;
pub mod frf_estimate;
pub mod half_power;

use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::domain::PositiveValue;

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
