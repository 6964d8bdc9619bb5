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
pub mod optimize;
pub mod poly;
pub mod random;
pub mod response;
pub mod sdof;
pub mod signal;
pub mod spectrum;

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

/// `count` empty series, each with room for `len` values: one allocation
/// each (`vec![Vec::with_capacity(len); count]` clones its element, and a
/// clone does not keep the capacity, so all but one grow by doubling).
pub fn empty_series<T>(count: usize, len: usize) -> Vec<Vec<T>> {
    (0..count).map(|_| Vec::with_capacity(len)).collect()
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

/// |c| = √(re² + im²): directly where the squares can neither overflow
/// nor lose precision to underflow (both parts within 1e±150, or zero),
/// else by `hypot`, which scales; glibc's `hypot` took a tenth of a
/// 200-output sweep.
pub fn modulus(c: linalg::C64) -> f64 {
    const SAFE: std::ops::RangeInclusive<f64> = 1e-150..=1e150;
    let (a, b) = (c.re.abs(), c.im.abs());
    if (SAFE.contains(&a) || a == 0.0) && (SAFE.contains(&b) || b == 0.0) {
        (a * a + b * b).sqrt()
    } else {
        a.hypot(b)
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

#[cfg(test)]
mod tests {
    use super::*;
    use linalg::C64;

    #[test]
    fn modulus_is_hypot_within_an_ulp_and_never_overflows() {
        // a deterministic spread of magnitudes from 1e-300 to 1e300
        let mut x = 0.123_456_789_f64;
        for k in 0..20_000 {
            x = (x * 997.0 + 0.618_033_988_75).fract();
            let e = -300.0 + 600.0 * x;
            let (re, im) = (10f64.powf(e) * (x - 0.5), 10f64.powf(e * 0.9) * (0.3 - x));
            let (m, h) = (modulus(C64::new(re, im)), re.hypot(im));
            assert!(
                (m - h).abs() <= 2.0 * f64::EPSILON * h,
                "{k}: {re} {im}: {m} vs {h}"
            );
        }
        assert_eq!(modulus(C64::new(3e300, 4e300)), 5e300);
        assert_eq!(modulus(C64::new(3e-300, 4e-300)), 3e-300f64.hypot(4e-300));
        assert_eq!(modulus(C64::new(0.0, -2.0)), 2.0);
        assert_eq!(modulus(C64::new(f64::INFINITY, 1.0)), f64::INFINITY);
        assert!(modulus(C64::new(f64::NAN, 1.0)).is_nan());
    }

    #[test]
    fn empty_series_gives_every_series_its_room() {
        let series: Vec<Vec<f64>> = empty_series(5, 1000);
        assert_eq!(series.len(), 5);
        for (i, s) in series.iter().enumerate() {
            assert!(
                s.is_empty() && s.capacity() >= 1000,
                "series {i}: capacity {}",
                s.capacity()
            );
        }
    }
}
