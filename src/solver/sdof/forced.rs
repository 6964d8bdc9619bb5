//! Harmonic forcing of an SDOF system: steady state and full solution
//! (5.4.1, 5.4.3, 5.5).

use super::Sdof;
use super::free::{Motion, propagate};
use crate::solver::deadline::CHECK_EVERY;
use crate::solver::linalg::C64;
use crate::solver::{Deadline, SolverError, SolverResult, all_finite, finite};

/// The three kinds of harmonic excitation of 5.4.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExcitationKind {
    /// External force F = F₀ sin ωt; K = 1/k.
    Force,
    /// Base motion y = Y₀ sin ωt; K = 1; right side K(y + (2ζ/ωn) ẏ).
    Base,
    /// Rotor with eccentric mass m₀ and crank Y₀; K = m₀/(m + m₀);
    /// right side −(K/ωn²) ÿ.
    Rotor,
}

/// A harmonic drive in standard form: kind, static gain K, amplitude A
/// (F₀, Y₀ or the eccentricity) and frequency ω [rad/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub kind: ExcitationKind,
    pub gain: f64,
    pub amplitude: f64,
    pub omega: f64,
}

/// Steady state x = C + X₀ sin(ωt + φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyState {
    pub amplitude: f64,
    pub magnification: f64,
    pub phase: f64,
    pub frequency_ratio: f64,
    pub static_gain: f64,
}

/// Magnification M and phase φ ∈ [−π, 0] at frequency ratio r (5.4.3, 5.5):
/// M e^{iφ} = N(r)/D(r), D = 1 − r² + 2iζr, N = 1 (force), 1 + 2iζr (base),
/// r² (rotor). The phase is atan2 of N·D̄ (ERRATA 7): base gives
/// atan2(−2ζr³, 1 − (1 − 4ζ²)r²). 1 − r² is formed as (1 − r)(1 + r).
pub fn transfer(kind: ExcitationKind, zeta: f64, r: f64) -> (f64, f64) {
    let re_d = (1.0 - r) * (1.0 + r);
    let im_d = 2.0 * zeta * r;
    let den = re_d.hypot(im_d);
    let (mag, re, im) = match kind {
        ExcitationKind::Force => (1.0 / den, re_d, -im_d),
        ExcitationKind::Base => (
            1.0f64.hypot(im_d) / den,
            re_d + im_d * im_d,
            -2.0 * zeta * r * r * r,
        ),
        ExcitationKind::Rotor => (r * r / den, r * r * re_d, -r * r * im_d),
    };
    // im ≤ 0, so the phase lies in [−π, 0]
    (mag, crate::solver::lag_phase(C64::new(re, im)))
}

/// Steady state of 5.4.3: X₀ = K·A·M(ω/ωn, ζ), φ from [`transfer`].
/// An undamped system at r = 1 has none ([`SolverError::Resonance`]).
pub fn steady_state(sys: &Sdof, drive: &Drive) -> SolverResult<SteadyState> {
    let r = drive.omega / sys.omega_n;
    let (m, phase) = transfer(drive.kind, sys.zeta, r);
    if m.is_infinite() {
        return Err(SolverError::Resonance {
            omega_rad_s: sys.omega_n,
        });
    }
    Ok(SteadyState {
        amplitude: finite("amplitude", drive.gain * drive.amplitude * m)?,
        magnification: finite("magnification", m)?,
        phase,
        frequency_ratio: finite("frequency_ratio", r)?,
        static_gain: drive.gain,
    })
}

/// The particular solution x_p of a harmonic drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Particular {
    /// The steady state X₀ sin(ωt + φ).
    Steady(SteadyState),
    /// An undamped system driven at ωn has no steady state: its particular
    /// solution grows, x_p = −c t cos ωn t with c = K·A·ωn/2 [m/s] (5.4.1 at
    /// ζ = 0, r = 1: ẍ_p + ωn² x_p = 2cωn sin ωn t = ωn² K A sin ωn t).
    Resonant { growth: f64 },
}

impl Particular {
    /// (x_p, ẋ_p, ẍ_p) at t.
    fn at(&self, omega: f64, t: f64) -> (f64, f64, f64) {
        match *self {
            Particular::Steady(ss) => {
                let (s, c) = (omega * t + ss.phase).sin_cos();
                let a = ss.amplitude;
                (a * s, a * omega * c, -a * omega * omega * s)
            }
            Particular::Resonant { growth: c } => {
                let (s, co) = (omega * t).sin_cos();
                (
                    -c * t * co,
                    -c * co + c * omega * t * s,
                    2.0 * c * omega * s + c * omega * omega * t * co,
                )
            }
        }
    }
}

/// The particular solution: the steady state, or at an undamped resonance
/// the growing solution of [`Particular::Resonant`].
pub fn particular(sys: &Sdof, drive: &Drive) -> SolverResult<Particular> {
    match steady_state(sys, drive) {
        Ok(ss) => Ok(Particular::Steady(ss)),
        Err(SolverError::Resonance { .. }) => Ok(Particular::Resonant {
            growth: finite("growth", 0.5 * drive.gain * drive.amplitude * sys.omega_n)?,
        }),
        Err(e) => Err(e),
    }
}

/// Full forced motion split into its parts (5.4.2): x = C + x_p + x_h.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedMotion {
    pub particular: Particular,
    /// Total motion (displacement, velocity, acceleration).
    pub total: Motion,
    /// C + x_p: C + X₀ sin(ωt + φ), or the resonant growth.
    pub steady_displacement: Vec<f64>,
    /// x_h(t): the free motion from x̃₀ = x₀ − C − x_p(0),
    /// ṽ₀ = v₀ − ẋ_p(0) (5.5).
    pub transient_displacement: Vec<f64>,
}

/// Full solution from x(0) = x₀, ẋ(0) = v₀ (5.5): the particular solution
/// (steady, or growing at an undamped resonance) plus the free response
/// that matches the initial conditions; ẍ = ẍ_p + ẍ_h.
pub fn forced_response(
    sys: &Sdof,
    drive: &Drive,
    x0: f64,
    v0: f64,
    equilibrium: f64,
    times: &[f64],
    deadline: &Deadline,
) -> SolverResult<ForcedMotion> {
    let p = particular(sys, drive)?;
    let w = drive.omega;
    let (xp0, vp0, _) = p.at(w, 0.0);
    let (xh0, vh0) = (x0 - equilibrium - xp0, v0 - vp0);
    let n = times.len();
    let mut total = Motion::with_capacity(n);
    let mut steady_displacement = Vec::with_capacity(n);
    let mut transient_displacement = Vec::with_capacity(n);
    let (wn, z) = (sys.omega_n, sys.zeta);
    for (i, &t) in times.iter().enumerate() {
        if i % CHECK_EVERY == 0 {
            deadline.check()?;
        }
        let (xp, vp, ap) = p.at(w, t);
        let (xh, vh) = propagate(sys, xh0, vh0, t);
        let ah = -2.0 * z * wn * vh - wn * wn * xh;
        total.displacement.push(equilibrium + xp + xh);
        total.velocity.push(vp + vh);
        total.acceleration.push(ap + ah);
        steady_displacement.push(equilibrium + xp);
        transient_displacement.push(xh);
    }
    total.check_finite()?;
    all_finite("transient_displacement", &transient_displacement)?;
    Ok(ForcedMotion {
        particular: p,
        total,
        steady_displacement,
        transient_displacement,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rhs(kind: ExcitationKind, sys: &Sdof, d: &Drive, t: f64) -> f64 {
        // ẍ = ωn² [K u(t) − x] − 2ζωn ẋ, with u the right side of 5.4.1
        let (w, a) = (d.omega, d.amplitude);
        let u = match kind {
            ExcitationKind::Force => a * (w * t).sin(),
            ExcitationKind::Base => {
                a * (w * t).sin() + 2.0 * sys.zeta / sys.omega_n * a * w * (w * t).cos()
            }
            ExcitationKind::Rotor => a * w * w / sys.omega_n.powi(2) * (w * t).sin(),
        };
        d.gain * u
    }

    fn rk4(sys: &Sdof, d: &Drive, x0: f64, v0: f64, t_end: f64, steps: usize) -> f64 {
        let f = |t: f64, x: f64, v: f64| {
            (
                v,
                sys.omega_n.powi(2) * (rhs(d.kind, sys, d, t) - x)
                    - 2.0 * sys.zeta * sys.omega_n * v,
            )
        };
        let h = t_end / steps as f64;
        let (mut x, mut v) = (x0, v0);
        for i in 0..steps {
            let t = i as f64 * h;
            let (k1x, k1v) = f(t, x, v);
            let (k2x, k2v) = f(t + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v);
            let (k3x, k3v) = f(t + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v);
            let (k4x, k4v) = f(t + h, x + h * k3x, v + h * k3v);
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        x
    }

    #[test]
    fn example_1_of_5_4_7() {
        // k = 10 kN/m, m = 2 Mg, c = 2 kN·s/m, F₀ = 500 N at 0.5 Hz
        let sys = Sdof::from_physical(2000.0, 1e4, 2000.0).unwrap();
        let d = Drive {
            kind: ExcitationKind::Force,
            gain: 1e-4,
            amplitude: 500.0,
            omega: PI,
        };
        let ss = steady_state(&sys, &d).unwrap();
        assert!((ss.amplitude - 0.0431).abs() < 5e-5, "{}", ss.amplitude);
        assert!(
            (ss.phase.to_degrees() + 147.0).abs() < 1.0,
            "{}",
            ss.phase.to_degrees()
        );
    }

    #[test]
    fn full_solution_matches_integration_for_every_kind() {
        for kind in [
            ExcitationKind::Force,
            ExcitationKind::Base,
            ExcitationKind::Rotor,
        ] {
            for zeta in [0.0, 0.1, 1.0, 2.0] {
                let sys = Sdof::new(2.0, zeta).unwrap();
                let d = Drive {
                    kind,
                    gain: 0.7,
                    amplitude: 1.3,
                    omega: 3.1,
                };
                let times = [0.0, 0.7, 2.9];
                let fm =
                    forced_response(&sys, &d, 0.2, -0.4, 0.05, &times, &Deadline::none()).unwrap();
                for (k, &t) in times.iter().enumerate() {
                    let want = 0.05 + rk4(&sys, &d, 0.2 - 0.05, -0.4, t, 100_000);
                    let got = fm.total.displacement[k];
                    assert!(
                        (got - want).abs() < 1e-9,
                        "{kind:?} ζ={zeta} t={t}: {got} vs {want}"
                    );
                    let sum = fm.steady_displacement[k] + fm.transient_displacement[k];
                    assert!((sum - got).abs() < 1e-14);
                }
                assert!((fm.total.velocity[0] + 0.4).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn phase_stays_in_the_lower_half_plane() {
        for kind in [
            ExcitationKind::Force,
            ExcitationKind::Base,
            ExcitationKind::Rotor,
        ] {
            for r in [0.0, 0.3, 0.999, 1.0, 1.5, 10.0] {
                for z in [0.0, 0.05, 0.5, 3.0] {
                    let (m, p) = transfer(kind, z, r);
                    assert!((-PI..=0.0).contains(&p), "{kind:?} r={r} ζ={z} φ={p}");
                    assert!(m >= 0.0);
                }
            }
        }
        // base: the combined formula of 5.4.3 equals atan2(2ζr) − atan2(2ζr, 1 − r²) (ERRATA 7)
        let (z, r) = (0.3, 1.7);
        let p = transfer(ExcitationKind::Base, z, r).1;
        let q = (2.0 * z * r).atan() - (2.0 * z * r).atan2(1.0 - r * r);
        assert!((p - q).abs() < 1e-14);
    }

    #[test]
    fn undamped_resonance_grows_as_integration_says() {
        let sys = Sdof::new(2.0, 0.0).unwrap();
        for kind in [
            ExcitationKind::Force,
            ExcitationKind::Base,
            ExcitationKind::Rotor,
        ] {
            let d = Drive {
                kind,
                gain: 0.7,
                amplitude: 1.3,
                omega: 2.0,
            };
            let times = [0.0, 0.7, 2.9, 9.5];
            let fm = forced_response(&sys, &d, 0.2, -0.4, 0.05, &times, &Deadline::none()).unwrap();
            assert_eq!(
                fm.particular,
                Particular::Resonant {
                    growth: 0.5 * 0.7 * 1.3 * 2.0
                }
            );
            for (k, &t) in times.iter().enumerate() {
                let want = 0.05 + rk4(&sys, &d, 0.2 - 0.05, -0.4, t, 200_000);
                let got = fm.total.displacement[k];
                assert!((got - want).abs() < 1e-8, "{kind:?} t={t}: {got} vs {want}");
            }
            assert!((fm.total.velocity[0] + 0.4).abs() < 1e-12);
        }
    }

    #[test]
    fn undamped_resonance_is_an_error() {
        let sys = Sdof::new(2.0, 0.0).unwrap();
        let d = Drive {
            kind: ExcitationKind::Force,
            gain: 1.0,
            amplitude: 1.0,
            omega: 2.0,
        };
        assert!(matches!(
            steady_state(&sys, &d),
            Err(SolverError::Resonance { .. })
        ));
    }
}
