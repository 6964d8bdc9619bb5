//! Single degree of freedom: (1/ωn²)ẍ + (2ζ/ωn)ẋ + x = C + K·F(t)
//! (notes 5.2–5.5).

pub mod forced;
pub mod free;
pub mod rotor;
pub mod sweep;
pub mod transient;

use super::{SolverError, SolverResult, TAU, finite};

/// Tolerance on |ζ − 1| under which a system counts as critically damped.
pub const CRITICAL_TOLERANCE: f64 = 1e-9;

/// A linear SDOF system in standard form: natural frequency ωn [rad/s] and
/// damping ratio ζ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sdof {
    pub omega_n: f64,
    pub zeta: f64,
}

/// Damping regime of 5.3.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    Undamped,
    Underdamped,
    CriticallyDamped,
    Overdamped,
}

impl Sdof {
    /// From the standard-form parameters, checked finite and in range. A
    /// subnormal ζ (below 2.2e-308, where 1/(2ζ) is not representable) is
    /// taken as 0.
    pub fn new(omega_n: f64, zeta: f64) -> SolverResult<Self> {
        let zeta = if zeta < f64::MIN_POSITIVE { 0.0 } else { zeta };
        if !(omega_n.is_finite() && omega_n > 0.0) {
            return Err(SolverError::invalid(
                "natural_frequency",
                crate::solver::Condition::Domain,
                "must be a finite number greater than 0",
            ));
        }
        if !(zeta.is_finite() && zeta >= 0.0) {
            return Err(SolverError::invalid(
                "damping_ratio",
                crate::solver::Condition::Domain,
                "must be a finite number of at least 0",
            ));
        }
        Ok(Self { omega_n, zeta })
    }

    /// From mass m, stiffness k and dashpot c (5.3.1):
    /// ωn = √(k/m), ζ = c / (2√(km)).
    pub fn from_physical(mass: f64, stiffness: f64, damping: f64) -> SolverResult<Self> {
        let omega_n = finite("natural_frequency", (stiffness / mass).sqrt())?;
        let zeta = finite(
            "damping_ratio",
            damping / (2.0 * stiffness.sqrt() * mass.sqrt()),
        )?;
        Self::new(omega_n, zeta)
    }

    /// The mass and dashpot that a stiffness k gives this system (5.3.1
    /// inverted): m = k/ωn², c = 2ζ√(km).
    pub fn physical(&self, stiffness: f64) -> (f64, f64) {
        let mass = stiffness / (self.omega_n * self.omega_n);
        (mass, 2.0 * self.zeta * stiffness.sqrt() * mass.sqrt())
    }

    /// Regime by ζ: 0 undamped, |ζ − 1| ≤ 1e-9 critical, else under/over.
    pub fn regime(&self) -> Regime {
        if self.zeta == 0.0 {
            Regime::Undamped
        } else if (self.zeta - 1.0).abs() <= CRITICAL_TOLERANCE {
            Regime::CriticallyDamped
        } else if self.zeta < 1.0 {
            Regime::Underdamped
        } else {
            Regime::Overdamped
        }
    }

    /// Signed q = ωn²(ζ² − 1), written (ζ − 1)(ζ + 1) so that it stays
    /// accurate near ζ = 1. The characteristic roots are −ζωn ± √q (5.5).
    pub fn discriminant(&self) -> f64 {
        self.omega_n * self.omega_n * ((self.zeta - 1.0) * (self.zeta + 1.0))
    }

    /// ωd = ωn √(1 − ζ²) for ζ < 1 (the frequency of the decaying
    /// oscillation, 5.3.1); `None` at and above critical damping.
    pub fn damped_natural_frequency(&self) -> Option<f64> {
        match self.regime() {
            Regime::Undamped | Regime::Underdamped => Some((-self.discriminant()).sqrt()),
            _ => None,
        }
    }
}

/// Summary properties of an SDOF system.
#[derive(Debug, Clone, PartialEq)]
pub struct Properties {
    pub omega_n: f64,
    /// Undamped natural period 2π/ωn [s].
    pub period: f64,
    pub zeta: f64,
    pub regime: Regime,
    pub omega_d: Option<f64>,
    /// δ = 2πζ/√(1 − ζ²) (5.3.2) while ζ < 1 (0 undamped); none at ζ ≥ 1,
    /// where the motion does not oscillate.
    pub log_decrement: Option<f64>,
    /// Q = 1/(2ζ), damped systems only (unbounded when undamped).
    pub quality_factor: Option<f64>,
    /// Peak of the force-excited magnification (5.4.6): ωmax = ωn√(1 − 2ζ²),
    /// Mmax = 1/(2ζ√(1 − ζ²)), for 0 < ζ < 1/√2.
    pub peak: Option<(f64, f64)>,
}

/// Properties of 5.3–5.4 for `sys`.
pub fn properties(sys: &Sdof) -> Properties {
    let Sdof { omega_n, zeta } = *sys;
    let regime = sys.regime();
    let oscillates = matches!(regime, Regime::Undamped | Regime::Underdamped);
    let log_decrement = oscillates.then(|| TAU * zeta / ((1.0 - zeta) * (1.0 + zeta)).sqrt());
    let quality_factor = (zeta > 0.0).then(|| 1.0 / (2.0 * zeta));
    let peak = (zeta > 0.0 && zeta < std::f64::consts::FRAC_1_SQRT_2).then(|| {
        (
            omega_n * (1.0 - 2.0 * zeta * zeta).sqrt(),
            1.0 / (2.0 * zeta * ((1.0 - zeta) * (1.0 + zeta)).sqrt()),
        )
    });
    Properties {
        omega_n,
        period: TAU / omega_n,
        zeta,
        regime,
        omega_d: sys.damped_natural_frequency(),
        log_decrement,
        quality_factor,
        peak,
    }
}

/// Critical damping c_c = 2√(km) [N·s/m] (5.3.1: ζ = c/c_c).
pub fn critical_damping(mass: f64, stiffness: f64) -> SolverResult<f64> {
    finite("critical_damping", 2.0 * stiffness.sqrt() * mass.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn physical_parameters_map_to_standard_form() {
        // 5.4.7 Example 1: k = 10 kN/m, m = 2 Mg, c = 2 kN·s/m.
        let s = Sdof::from_physical(2000.0, 10_000.0, 2000.0).unwrap();
        assert!((s.omega_n - 5f64.sqrt()).abs() < 1e-12);
        assert!((s.zeta - 2000.0 / (2.0 * (2e7f64).sqrt())).abs() < 1e-12);
        assert!((s.omega_n - 2.236).abs() < 1e-3 && (s.zeta - 0.224).abs() < 1e-3);
    }

    #[test]
    fn regimes_follow_the_damping_ratio() {
        let r = |z| Sdof::new(2.0, z).unwrap().regime();
        assert_eq!(r(0.0), Regime::Undamped);
        assert_eq!(r(0.5), Regime::Underdamped);
        assert_eq!(r(1.0 + 1e-12), Regime::CriticallyDamped);
        assert_eq!(r(1.0 - 1e-12), Regime::CriticallyDamped);
        assert_eq!(r(1.5), Regime::Overdamped);
    }

    #[test]
    fn log_decrement_inverts_to_the_damping_ratio() {
        // 5.3.2: ζ = δ/√(4π² + δ²).
        for z in [0.01, 0.1, 0.5, 0.9] {
            let p = properties(&Sdof::new(3.0, z).unwrap());
            let d = p.log_decrement.unwrap();
            assert!((d / (TAU * TAU + d * d).sqrt() - z).abs() < 1e-14);
            // and the damped period T = 2π/ωd gives ωn = √(4π² + δ²)/T
            let t = TAU / p.omega_d.unwrap();
            assert!(((TAU * TAU + d * d).sqrt() / t - 3.0).abs() < 1e-13);
        }
    }

    #[test]
    fn peak_is_the_maximum_of_the_force_magnification() {
        let z = 0.2;
        let p = properties(&Sdof::new(1.0, z).unwrap());
        let (w, m) = p.peak.unwrap();
        let mag = |r: f64| 1.0 / ((1.0 - r * r).powi(2) + (2.0 * z * r).powi(2)).sqrt();
        let best = (0..200_000)
            .map(|i| i as f64 * 1e-5)
            .fold(0.0f64, |a, r| a.max(mag(r)));
        assert!((m - best).abs() < 1e-8, "{m} vs {best}");
        assert!((mag(w) - m).abs() < 1e-12);
        assert!(properties(&Sdof::new(1.0, 0.71).unwrap()).peak.is_none());
    }
}
