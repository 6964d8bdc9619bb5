//! Rotating unbalance (5.4.1): a mass m₀ on a crank of length Y₀ turning at
//! ω inside a machine of mass m (without the rotor) on a spring k and a
//! dashpot c. The whole machine, m + m₀, vibrates:
//! (m + m₀)ẍ + cẋ + kx = m₀Y₀ω² sin ωt, so in standard form the drive is
//! K·Y₀ω²/ωn² with the gain K = m₀/(m + m₀).

use super::Sdof;
use crate::solver::{Condition, SolverError, SolverResult};

/// The standard form the unbalance sees and its gain K, from the machine's
/// physical parameters: ωn = √(k/(m + m₀)), ζ = c/(2√(k(m + m₀))),
/// K = m₀/(m + m₀).
pub fn on_physical(
    mass: f64,
    stiffness: f64,
    damping: f64,
    rotor_mass: f64,
) -> SolverResult<(Sdof, f64)> {
    let total = mass + rotor_mass;
    Ok((
        Sdof::from_physical(total, stiffness, damping)?,
        rotor_mass / total,
    ))
}

/// The gain K = m₀ωn²/k when ωn and ζ are given for the whole machine
/// (modal form), whose mass is then m + m₀ = k/ωn²; a rotor heavier than
/// that is refused.
pub fn on_modal(sdof: &Sdof, stiffness: f64, rotor_mass: f64) -> SolverResult<f64> {
    let (total, _) = sdof.physical(stiffness);
    if rotor_mass > total {
        return Err(SolverError::invalid(
            "rotor_mass",
            Condition::Excitation,
            format!("exceeds the machine's total mass k/ωn² = {total} kg"),
        ));
    }
    Ok(rotor_mass / total)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both forms of one machine (m = 9, m₀ = 1, k = 1000, c = 20) give
    /// the same standard form and the same gain 1/10.
    #[test]
    fn the_physical_and_modal_forms_agree() {
        let (sdof, gain) = on_physical(9.0, 1000.0, 20.0, 1.0).unwrap();
        assert!((sdof.omega_n - 10.0).abs() < 1e-12);
        assert!((sdof.zeta - 20.0 / (2.0 * (1000.0_f64 * 10.0).sqrt())).abs() < 1e-12);
        assert!((gain - 0.1).abs() < 1e-15);
        assert!((on_modal(&sdof, 1000.0, 1.0).unwrap() - 0.1).abs() < 1e-12);
        let too_heavy = on_modal(&sdof, 1000.0, 11.0).unwrap_err();
        assert!(too_heavy.to_string().contains("10 kg"), "{too_heavy}");
    }
}
