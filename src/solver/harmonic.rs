//! Harmonic motion x = ΔX sin(ωt + φ) (notes 5.1.4).

/// Which amplitude of a harmonic motion is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KnownAmplitude {
    Displacement(f64),
    Velocity(f64),
    Acceleration(f64),
}

/// Displacement, velocity and acceleration amplitudes of a harmonic motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicAmplitudes {
    pub displacement: f64,
    pub velocity: f64,
    pub acceleration: f64,
}

/// ΔV = ω ΔX, ΔA = ω ΔV = ω² ΔX (5.1.4, ERRATA 8), from whichever one is known;
/// `omega` in rad/s must be > 0.
pub fn amplitudes(known: KnownAmplitude, omega: f64) -> HarmonicAmplitudes {
    let displacement = match known {
        KnownAmplitude::Displacement(x) => x,
        KnownAmplitude::Velocity(v) => v / omega,
        KnownAmplitude::Acceleration(a) => a / (omega * omega),
    };
    let (velocity, acceleration) = match known {
        KnownAmplitude::Acceleration(a) => (a / omega, a),
        KnownAmplitude::Velocity(v) => (v, v * omega),
        KnownAmplitude::Displacement(x) => (x * omega, x * omega * omega),
    };
    HarmonicAmplitudes {
        displacement,
        velocity,
        acceleration,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amplitudes_are_consistent_from_any_starting_point() {
        let w = 2.0 * std::f64::consts::PI * 3.0;
        let from_x = amplitudes(KnownAmplitude::Displacement(0.01), w);
        let from_v = amplitudes(KnownAmplitude::Velocity(from_x.velocity), w);
        let from_a = amplitudes(KnownAmplitude::Acceleration(from_x.acceleration), w);
        for other in [from_v, from_a] {
            assert!((other.displacement - 0.01).abs() < 1e-15);
            assert!((other.velocity - from_x.velocity).abs() < 1e-13);
            assert!((other.acceleration - from_x.acceleration).abs() < 1e-11);
        }
        // d/dt of ΔX sin(ωt) is ωΔX cos(ωt): compare with a finite difference.
        let x = |t: f64| 0.01 * (w * t).sin();
        let h = 1e-6;
        let v0 = (x(h) - x(-h)) / (2.0 * h);
        assert!((v0 - from_x.velocity).abs() < 1e-7);
    }
}
