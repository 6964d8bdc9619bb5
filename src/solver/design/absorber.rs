//! Tuned vibration absorbers (5.6.4).

use crate::solver::SolverResult;
use crate::solver::linalg::C64;
use crate::solver::mdof::Model;
use crate::solver::mdof::modal::{Normalization, undamped};
use crate::solver::mdof::model::{Spring, assemble};

/// Mass, stiffness and dashpot of a primary system or an absorber.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillator {
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
}

/// Undamped absorber with its anti-resonance at ω (5.6.4): k₂/m₂ = ω².
pub fn antiresonance(absorber_mass: f64, omega: f64) -> Oscillator {
    Oscillator {
        mass: absorber_mass,
        stiffness: absorber_mass * omega * omega,
        damping: 0.0,
    }
}

/// Den Hartog's optimum damped absorber for a primary of natural frequency
/// ωp: with μ = m₂/m₁, tuning ω_a = ωp/(1 + μ) and ζ = √(3μ / (8(1 + μ)³));
/// k₂ = m₂ω_a², c₂ = 2ζm₂ω_a.
pub fn den_hartog(primary_mass: f64, absorber_mass: f64, omega_p: f64) -> Oscillator {
    let mu = absorber_mass / primary_mass;
    let wa = omega_p / (1.0 + mu);
    let zeta = (3.0 * mu / (8.0 * (1.0 + mu).powi(3))).sqrt();
    Oscillator {
        mass: absorber_mass,
        stiffness: absorber_mass * wa * wa,
        damping: 2.0 * zeta * absorber_mass * wa,
    }
}

/// The primary (DOF 0, on its spring to the ground) with the absorber
/// (DOF 1) attached to it.
pub fn combined(primary: Oscillator, absorber: Oscillator) -> Model {
    assemble(
        &[primary.mass, absorber.mass],
        &[
            Spring {
                i: 0,
                j: None,
                stiffness: primary.stiffness,
                damping: primary.damping,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: absorber.stiffness,
                damping: absorber.damping,
            },
        ],
    )
}

/// |X₁| k₁ / F of the primary alone at ω: 1/|1 − r² + 2iζr| (5.4.3).
pub fn primary_ratio(primary: Oscillator, omega: f64) -> f64 {
    let d = C64::new(
        primary.stiffness - omega * omega * primary.mass,
        omega * primary.damping,
    );
    primary.stiffness / d.norm()
}

/// |X₁| k₁ / F of the primary with the absorber at ω, from the 2×2
/// dynamic stiffness: X₁ = F (k₂ − ω²m₂ + iωc₂) / det D(ω).
pub fn combined_ratio(primary: Oscillator, absorber: Oscillator, omega: f64) -> f64 {
    let w2 = omega * omega;
    let a = C64::new(
        absorber.stiffness - w2 * absorber.mass,
        omega * absorber.damping,
    );
    let k2 = C64::new(absorber.stiffness, omega * absorber.damping);
    let d11 = C64::new(
        primary.stiffness - w2 * primary.mass,
        omega * primary.damping,
    ) + k2;
    let det = d11 * a - k2 * k2;
    primary.stiffness * (a / det).norm()
}

/// How an absorber is tuned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tuning {
    /// [`antiresonance`] at the target frequency.
    Antiresonance,
    /// [`den_hartog`] for the primary's own natural frequency.
    DenHartog,
}

/// An absorber designed for a primary, and what it does at the target ω.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    pub absorber: Oscillator,
    /// √(k₂/m₂) [rad/s].
    pub absorber_frequency: f64,
    /// Undamped natural frequencies of primary + absorber [rad/s], ascending.
    pub natural_frequencies: Vec<f64>,
    /// [`primary_ratio`] at ω; none when it is unbounded (an undamped
    /// primary driven at its natural frequency).
    pub ratio_before: Option<f64>,
    /// [`combined_ratio`] at ω.
    pub ratio_after: f64,
    /// Den Hartog's tuning targets ωp = √(k₁/m₁), not ω: set when the two
    /// differ by more than 5 %.
    pub detuned_from_target: Option<f64>,
}

/// Designs an absorber of mass m₂ for `primary`, to act at ω (notes 5.6.4):
/// the tuning's absorber, the combined system's natural frequencies (the
/// roots of det(K − ω²M) = 0 of the 2-DOF model) and the primary's
/// amplitude ratio before and after.
pub fn design(
    primary: Oscillator,
    absorber_mass: f64,
    omega: f64,
    tuning: Tuning,
) -> SolverResult<Design> {
    let wp = (primary.stiffness / primary.mass).sqrt();
    let (absorber, detuned_from_target) = match tuning {
        Tuning::Antiresonance => (antiresonance(absorber_mass, omega), None),
        Tuning::DenHartog => (
            den_hartog(primary.mass, absorber_mass, wp),
            ((omega / wp - 1.0).abs() > 0.05).then_some(wp),
        ),
    };
    let model = combined(primary, absorber);
    let modes = undamped(&model, None, Normalization::Mass)?;
    Ok(Design {
        absorber,
        absorber_frequency: (absorber.stiffness / absorber.mass).sqrt(),
        natural_frequencies: modes.modes.iter().filter_map(|m| m.omega).collect(),
        ratio_before: Some(primary_ratio(primary, omega)).filter(|r| r.is_finite()),
        ratio_after: combined_ratio(primary, absorber, omega),
        detuned_from_target,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::mdof::forced::{complex_force, steady_state};

    #[test]
    fn antiresonance_absorber_stops_the_primary() {
        let primary = Oscillator {
            mass: 10.0,
            stiffness: 1000.0,
            damping: 5.0,
        };
        let w = 9.0;
        let ab = antiresonance(1.0, w);
        assert!(combined_ratio(primary, ab, w) < 1e-12);
        // against the assembled 2-DOF model
        let x = steady_state(
            &combined(primary, ab),
            &complex_force(&[1.0, 0.0], &[0.0, 0.0]),
            w,
        )
        .unwrap();
        assert!(x[0].norm() < 1e-14);
        assert!((x[1].norm() - 1.0 / ab.stiffness).abs() < 1e-12); // the absorber spring carries F
    }

    #[test]
    fn den_hartog_tuning_levels_the_fixed_points() {
        // Every curve |X₁|k₁/F of the tuned system passes through two fixed
        // points P, Q whatever c₂; the tuning f = 1/(1 + μ) makes both
        // √(1 + 2/μ) high. They are the roots in r² of
        // r⁴ − 2r²(1 + f² + μf²)/(2 + μ) + 2f²/(2 + μ) = 0.
        let primary = Oscillator {
            mass: 1.0,
            stiffness: 1.0,
            damping: 0.0,
        };
        let mu: f64 = 0.1;
        let opt = den_hartog(1.0, mu, 1.0);
        let f = 1.0 / (1.0 + mu);
        let b = 2.0 * (1.0 + f * f + mu * f * f) / (2.0 + mu);
        let c = 2.0 * f * f / (2.0 + mu);
        let disc = (b * b / 4.0 - c).sqrt();
        let height = (1.0 + 2.0 / mu).sqrt();
        for r2 in [b / 2.0 - disc, b / 2.0 + disc] {
            for c2 in [0.0, 0.01, opt.damping, 1.0, 1e3] {
                let ab = Oscillator { damping: c2, ..opt };
                let h = combined_ratio(primary, ab, r2.sqrt());
                assert!(
                    (h / height - 1.0).abs() < 1e-9,
                    "r²={r2} c₂={c2}: {h} vs {height}"
                );
            }
        }
        // with ζ_opt the peaks sit at (about) that height
        let peak = (1..20000)
            .map(|i| combined_ratio(primary, opt, i as f64 * 1e-4))
            .fold(0.0, f64::max);
        assert!((peak / height - 1.0).abs() < 0.03, "{peak} vs {height}");
        // and the 2-DOF model agrees with the closed form
        let w = 0.93;
        let x = steady_state(
            &combined(primary, opt),
            &complex_force(&[1.0, 0.0], &[0.0, 0.0]),
            w,
        )
        .unwrap();
        assert!((x[0].norm() - combined_ratio(primary, opt, w)).abs() < 1e-12);
    }

    #[test]
    fn design_gives_the_two_frequencies_of_the_closed_form() {
        // primary m₁ = 100, k₁ = 40 000 (ωp = 20 rad/s), μ = 0.05 tuned at ωp:
        // the combined system's ω² are the roots of
        // ω⁴ − ωp²(2 + μ)ω² + ωp⁴ = 0 (k₂/m₂ = ωp², notes 5.6.4)
        let primary = Oscillator {
            mass: 100.0,
            stiffness: 40_000.0,
            damping: 0.0,
        };
        let d = design(primary, 5.0, 20.0, Tuning::Antiresonance).unwrap();
        let (wp2, mu) = (400.0f64, 0.05);
        let b = wp2 * (2.0 + mu);
        let disc = (b * b - 4.0 * wp2 * wp2).sqrt();
        let exact = [((b - disc) / 2.0).sqrt(), ((b + disc) / 2.0).sqrt()];
        for (w, e) in d.natural_frequencies.iter().zip(exact) {
            assert!((w - e).abs() < 1e-10 * e, "{w} vs {e}");
        }
        assert!((d.absorber_frequency - 20.0).abs() < 1e-12);
        assert!(d.ratio_after < 1e-12 && d.detuned_from_target.is_none());
        // Den Hartog's tuning at another target says which frequency it used
        let d = design(primary, 5.0, 25.0, Tuning::DenHartog).unwrap();
        assert_eq!(d.detuned_from_target, Some(20.0));
    }
}
