//! Numerical core of the service: pure functions over plain numbers.
//!
//! Nothing here knows about HTTP or JSON. Every public function documents the
//! formula it evaluates and the section of the course notes
//! (`shared/theory/vibrations-chapter5.txt`, with `ERRATA.md`) it comes from.

pub mod deadline;
pub mod design;
pub mod dof;
pub mod energy;
pub mod error;
pub mod grid;
pub mod harmonic;
pub mod identify;
pub mod linalg;
pub mod mdof;
pub mod poly;
pub mod sdof;
pub mod signal;

pub use deadline::Deadline;
pub use error::{Condition, SolverError, SolverResult};

/// 2π.
pub const TAU: f64 = std::f64::consts::TAU;

/// Converts an angular frequency ω [rad/s] to a cyclic frequency f = ω/2π [Hz].
pub fn rad_s_to_hz(omega: f64) -> f64 {
    omega / TAU
}

/// Converts a cyclic frequency f [Hz] to an angular frequency ω = 2πf [rad/s].
pub fn hz_to_rad_s(f: f64) -> f64 {
    f * TAU
}

/// Converts a rotation speed n [rpm] to an angular frequency ω = 2πn/60
/// [rad/s].
pub fn rpm_to_rad_s(n: f64) -> f64 {
    n * TAU / 60.0
}

/// Returns `Ok(value)` when `value` is finite, else [`SolverError::Overflow`]
/// naming `quantity`.
pub fn finite(quantity: &'static str, value: f64) -> SolverResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SolverError::Overflow { quantity })
    }
}

/// Checks that every value of a series is finite (see [`finite`]).
pub fn all_finite(quantity: &'static str, values: &[f64]) -> SolverResult<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SolverError::Overflow { quantity })
    }
}

/// The phase φ = arg c of a complex amplitude (x = Re(c e^{iωt})), in
/// [−π, π): a lag is negative, and a negative real amplitude (an undamped
/// system above resonance) lags by half a period, −π, the limit of light
/// damping (ERRATA 7: one lagging convention for every endpoint).
pub fn lag_phase(c: linalg::C64) -> f64 {
    let a = c.im.atan2(c.re);
    if a >= std::f64::consts::PI {
        -std::f64::consts::PI
    } else {
        // + 0.0 turns a −0.0 phase into 0.0
        a + 0.0
    }
}

/// The first index i ≥ 1 where v[i] does not exceed v[i − 1] (NaN
/// included), or `None` when `v` increases strictly.
pub fn first_not_increasing(v: &[f64]) -> Option<usize> {
    (1..v.len()).find(|&i| v[i].partial_cmp(&v[i - 1]) != Some(std::cmp::Ordering::Greater))
}

/// The power p of ω for a swept quantity (displacement 0, velocity 1,
/// acceleration 2).
pub fn sweep_quantity_power(q: sdof::sweep::Quantity) -> i32 {
    q.power()
}
