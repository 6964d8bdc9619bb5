//! Base-excited isolation design (5.4.7 Example 3, solved exactly; ERRATA 10).
//!
//! With M(r, ζ) = √(1 + (2ζr)²) / √((1 − r²)² + (2ζr)²) the base-excitation
//! magnification of 5.4.3/5.5, the design takes the least ζ whose peak
//! magnification is at most M_max, then the largest ωn for which
//! M(ω₁/ωn, ζ) ≤ M₁ at the limit frequency ω₁ and every frequency above it.

use crate::solver::optimize::bisect;
use crate::solver::sdof::forced::{ExcitationKind, transfer};
use crate::solver::{SolverError, SolverResult};

/// Frequency ratio of the peak of M(r, ζ): setting dM²/dr = 0 gives
/// 2ζ²r⁴ + r² − 1 = 0, so r² = (√(1 + 8ζ²) − 1)/(4ζ²) (→ 1 as ζ → 0).
pub fn peak_ratio(zeta: f64) -> f64 {
    let z2 = zeta * zeta;
    // (√(1 + 8ζ²) − 1)/(4ζ²) = 2/(√(1 + 8ζ²) + 1), free of cancellation
    (2.0 / ((1.0 + 8.0 * z2).sqrt() + 1.0)).sqrt()
}

/// The peak magnification max_r M(r, ζ) = M(peak_ratio(ζ), ζ).
pub fn peak_magnification(zeta: f64) -> f64 {
    transfer(ExcitationKind::Base, zeta, peak_ratio(zeta)).0
}

/// The least ζ with max_r M(r, ζ) ≤ M_max (M_max > 1): the peak falls
/// monotonically from ∞ (ζ → 0) to 1 (ζ → ∞), so bisection of
/// peak_magnification(ζ) − M_max finds it to full precision.
pub fn least_damping(max_magnification: f64) -> SolverResult<f64> {
    if max_magnification.is_nan() || max_magnification <= 1.0 {
        return Err(SolverError::invalid(
            "max_magnification",
            crate::solver::Condition::Design,
            "must exceed 1: a damped base-excited system always amplifies near resonance",
        ));
    }
    let f = |z: f64| peak_magnification(z) - max_magnification;
    let (mut lo, mut hi) = (1e-300, 1.0);
    while f(hi) > 0.0 {
        lo = hi;
        hi *= 10.0;
        if hi > 1e150 {
            return Err(SolverError::invalid(
                "max_magnification",
                crate::solver::Condition::Design,
                "is too close to 1 to be met by any finite damping",
            ));
        }
    }
    Ok(bisect(f, lo, hi).unwrap_or(hi))
}

/// The least frequency ratio r₁ = ω₁/ωn with M(r, ζ) ≤ M₁ for every r ≥ r₁.
/// M² = M₁² is the quadratic M₁²u² + (4ζ²(M₁² − 1) − 2M₁²)u + M₁² − 1 = 0
/// in u = r²; its larger root lies on the falling branch beyond the peak.
/// `None` when M₁ is at least the peak (no limit on ωn).
pub fn least_ratio(zeta: f64, limit: f64) -> Option<f64> {
    if limit >= peak_magnification(zeta) {
        return None;
    }
    let m2 = limit * limit;
    let (a, b, c) = (m2, 4.0 * zeta * zeta * (m2 - 1.0) - 2.0 * m2, m2 - 1.0);
    let disc = (b * b - 4.0 * a * c).max(0.0);
    // larger root without cancellation: q = −(b − √disc)/2 (b < 0 here)
    let q = -0.5 * (b - disc.sqrt());
    let u = if q != 0.0 { q / a } else { -b / (2.0 * a) };
    Some(u.sqrt())
}

/// The designed suspension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Suspension {
    pub damping_ratio: f64,
    pub natural_frequency: f64,
    pub stiffness: f64,
    pub damping: f64,
    /// Peak magnification reached with the design.
    pub peak_magnification: f64,
    /// M at the limit frequency.
    pub limit_magnification: f64,
}

/// The design for mass m: ζ = least_damping(M_max), ωn = ω₁/least_ratio(ζ, M₁),
/// k = mωn², c = 2ζ√(km).
pub fn design(
    mass: f64,
    max_magnification: f64,
    limit_omega: f64,
    limit: f64,
) -> SolverResult<Suspension> {
    let zeta = least_damping(max_magnification)?;
    let r1 = least_ratio(zeta, limit).ok_or_else(|| {
        SolverError::invalid(
            "limit",
            crate::solver::Condition::Design,
            format!(
            "a magnification of {limit} is never exceeded once ζ = {zeta} meets max_magnification: any natural frequency meets the limit"
            ),
        )
    })?;
    let wn = limit_omega / r1;
    let stiffness = mass * wn * wn;
    Ok(Suspension {
        damping_ratio: zeta,
        natural_frequency: wn,
        stiffness,
        damping: 2.0 * zeta * (stiffness * mass).sqrt(),
        peak_magnification: peak_magnification(zeta),
        limit_magnification: transfer(ExcitationKind::Base, zeta, r1).0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_ratio_maximises_the_magnification() {
        for z in [0.01, 0.1, 0.4, 2.0] {
            let r = peak_ratio(z);
            let m = |r: f64| transfer(ExcitationKind::Base, z, r).0;
            assert!(
                m(r) >= m(r * (1.0 + 1e-6)) && m(r) >= m(r * (1.0 - 1e-6)),
                "ζ = {z}"
            );
        }
    }

    #[test]
    fn notes_example_3_solved_exactly() {
        // 5.4.7 Example 3: M ≤ 1.75 everywhere, M < 0.5 at 15.45 rad/s;
        // the notes read ζ ≈ 0.4 and ωn ≈ 7.7 rad/s off a graph (ERRATA 10)
        let d = design(0.44 * 3000.0, 1.75, 15.45, 0.5).unwrap();
        assert!((d.peak_magnification - 1.75).abs() < 1e-12, "{d:?}");
        assert!((d.limit_magnification - 0.5).abs() < 1e-12, "{d:?}");
        assert!((d.damping_ratio - 0.4).abs() < 0.05, "{d:?}");
        assert!((d.natural_frequency - 7.7).abs() < 0.5, "{d:?}");
        // less damping would break the peak condition; a stiffer spring the limit
        assert!(peak_magnification(d.damping_ratio * 0.999) > 1.75);
        let stiffer = 15.45 / (d.natural_frequency * 1.001);
        assert!(transfer(ExcitationKind::Base, d.damping_ratio, stiffer).0 > 0.5);
    }
}
