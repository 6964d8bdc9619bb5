//! Free response of a damped SDOF system in every regime (5.2.2, 5.3.1, 5.5).

use super::Sdof;
use crate::solver::deadline::CHECK_EVERY;
use crate::solver::{Deadline, SolverResult, all_finite};

/// e^{at}·c(t) and e^{at}·s(t) with a = −ζωn, q = ωn²(ζ² − 1), where
/// c = cos(ωd t), s = sin(ωd t)/ωd for q < 0; c = 1, s = t for q = 0;
/// c = cosh(ωd t), s = sinh(ωd t)/ωd for q > 0 (ωd = √|q|).
///
/// Every damped solution of 5.3.1 is x − C = x̃₀·E_c + (v₀ + ζωn x̃₀)·E_s:
/// this single form is continuous across ζ = 1 (s → t as ωd → 0, never a
/// division of two small numbers), and for ωd t ≥ 1 above critical damping
/// it is evaluated from the two real exponents e^{λ₁t}, e^{λ₂t}
/// (λ₁ = −ωn²/(ζωn + ωd), λ₂ = −(ζωn + ωd)) so nothing overflows.
fn basis(sys: &Sdof, t: f64) -> (f64, f64) {
    let a = -sys.zeta * sys.omega_n;
    let q = sys.discriminant();
    let wd = q.abs().sqrt();
    let x = wd * t;
    if q < 0.0 {
        let e = (a * t).exp();
        let s = if x == 0.0 { t } else { x.sin() / wd };
        (e * x.cos(), e * s)
    } else if q == 0.0 {
        let e = (a * t).exp();
        (e, e * t)
    } else if x.abs() < 1.0 {
        let e = (a * t).exp();
        let s = if x == 0.0 { t } else { x.sinh() / wd };
        (e * x.cosh(), e * s)
    } else {
        let l2 = -(sys.zeta * sys.omega_n + wd);
        let l1 = sys.omega_n * sys.omega_n / l2;
        let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
        (0.5 * (e1 + e2), 0.5 * (e1 - e2) / wd)
    }
}

/// Homogeneous motion from (x̃₀, v₀) about equilibrium: returns (x̃(t), v(t)).
///
/// With E_c, E_s from [`basis`], d/dt E_c = aE_c + qE_s and d/dt E_s = aE_s + E_c,
/// so v = x̃₀(aE_c + qE_s) + (v₀ − a x̃₀)(aE_s + E_c).
pub fn propagate(sys: &Sdof, x0: f64, v0: f64, t: f64) -> (f64, f64) {
    let a = -sys.zeta * sys.omega_n;
    let q = sys.discriminant();
    let (ec, es) = basis(sys, t);
    let b = v0 - a * x0;
    let x = x0 * ec + b * es;
    let v = x0 * (a * ec + q * es) + b * (a * es + ec);
    (x, v)
}

/// Time series of a motion: displacement, velocity, acceleration per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Motion {
    pub displacement: Vec<f64>,
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl Motion {
    /// Empty series with room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            displacement: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            acceleration: Vec::with_capacity(n),
        }
    }

    /// Checks every sample is finite.
    pub fn check_finite(&self) -> SolverResult<()> {
        all_finite("displacement", &self.displacement)?;
        all_finite("velocity", &self.velocity)?;
        all_finite("acceleration", &self.acceleration)
    }
}

/// Free response x(t) = C + x̃(t) from x(0) = x₀, ẋ(0) = v₀ (5.3.1), with
/// ẍ = −2ζωn ẋ − ωn²(x − C) from the equation of motion.
pub fn free_response(
    sys: &Sdof,
    x0: f64,
    v0: f64,
    equilibrium: f64,
    times: &[f64],
    deadline: &Deadline,
) -> SolverResult<Motion> {
    let mut m = Motion::with_capacity(times.len());
    let xt0 = x0 - equilibrium;
    for (i, &t) in times.iter().enumerate() {
        if i % CHECK_EVERY == 0 {
            deadline.check()?;
        }
        let (x, v) = propagate(sys, xt0, v0, t);
        m.displacement.push(equilibrium + x);
        m.velocity.push(v);
        m.acceleration
            .push(-2.0 * sys.zeta * sys.omega_n * v - sys.omega_n * sys.omega_n * x);
    }
    m.check_finite()?;
    Ok(m)
}

/// Amplitude and phase of undamped motion x = C + X₀ sin(ωn t + φ) (5.2.2):
/// X₀ = √((x₀ − C)² + v₀²/ωn²), φ = atan2((x₀ − C)ωn, v₀) (ERRATA 8).
pub fn undamped_amplitude_phase(omega_n: f64, x0: f64, v0: f64, equilibrium: f64) -> (f64, f64) {
    let d = x0 - equilibrium;
    ((d).hypot(v0 / omega_n), (d * omega_n).atan2(v0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: classical RK4 on ẍ = −2ζωn ẋ − ωn² x with a fine step.
    fn rk4(sys: &Sdof, x0: f64, v0: f64, t_end: f64, steps: usize) -> (f64, f64) {
        let f = |x: f64, v: f64| {
            (
                v,
                -2.0 * sys.zeta * sys.omega_n * v - sys.omega_n.powi(2) * x,
            )
        };
        let h = t_end / steps as f64;
        let (mut x, mut v) = (x0, v0);
        for _ in 0..steps {
            let (k1x, k1v) = f(x, v);
            let (k2x, k2v) = f(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
            let (k3x, k3v) = f(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
            let (k4x, k4v) = f(x + h * k3x, v + h * k3v);
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        (x, v)
    }

    #[test]
    fn every_regime_matches_numerical_integration() {
        for zeta in [0.0, 0.05, 0.7, 1.0, 1.0 + 1e-7, 1.3, 4.0, 50.0] {
            let sys = Sdof::new(3.0, zeta).unwrap();
            for t in [0.1, 1.0, 2.5] {
                let (x, v) = propagate(&sys, 0.4, -1.1, t);
                let (xr, vr) = rk4(&sys, 0.4, -1.1, t, 200_000);
                assert!(
                    (x - xr).abs() < 1e-9 && (v - vr).abs() < 1e-8,
                    "ζ={zeta} t={t}: x {x} vs {xr}, v {v} vs {vr}"
                );
            }
        }
    }

    #[test]
    fn matches_the_closed_forms_of_the_notes() {
        let (wn, x0, v0, c): (f64, f64, f64, f64) = (2.0, 0.3, 0.5, 0.1);
        let d = x0 - c;
        let t = 0.8;
        // critically damped (5.3.1)
        let crit = c + (d + (v0 + wn * d) * t) * (-wn * t).exp();
        let got = c + propagate(&Sdof::new(wn, 1.0).unwrap(), d, v0, t).0;
        assert!((got - crit).abs() < 1e-15, "{got} vs {crit}");
        // overdamped (5.3.1)
        let z = 2.0;
        let wd = wn * (z * z - 1.0f64).sqrt();
        let over = c
            + (-z * wn * t).exp()
                * ((v0 + (z * wn + wd) * d) / (2.0 * wd) * (wd * t).exp()
                    - (v0 + (z * wn - wd) * d) / (2.0 * wd) * (-wd * t).exp());
        let got = c + propagate(&Sdof::new(wn, z).unwrap(), d, v0, t).0;
        assert!((got - over).abs() < 1e-14, "{got} vs {over}");
        // underdamped (5.3.1)
        let z: f64 = 0.1;
        let wd = wn * (1.0 - z * z).sqrt();
        let under = c
            + (-z * wn * t).exp() * (d * (wd * t).cos() + (v0 + z * wn * d) / wd * (wd * t).sin());
        let got = c + propagate(&Sdof::new(wn, z).unwrap(), d, v0, t).0;
        assert!((got - under).abs() < 1e-15);
    }

    #[test]
    fn continuous_across_critical_damping() {
        let crit = Sdof::new(5.0, 1.0).unwrap();
        for zeta in [1.0 - 1e-12, 1.0 + 1e-12, 1.0 - 1e-6, 1.0 + 1e-6] {
            let near = Sdof::new(5.0, zeta).unwrap();
            for t in [0.01, 0.5, 3.0, 20.0] {
                let (a, va) = propagate(&crit, 1.0, 2.0, t);
                let (b, vb) = propagate(&near, 1.0, 2.0, t);
                let tol = if (zeta - 1.0).abs() < 1e-9 {
                    1e-9
                } else {
                    1e-4
                };
                assert!(
                    (a - b).abs() < tol && (va - vb).abs() < 10.0 * tol,
                    "ζ={zeta} t={t}"
                );
            }
        }
    }

    #[test]
    fn heavily_overdamped_does_not_overflow() {
        let sys = Sdof::new(1.0, 1e6).unwrap();
        let m = free_response(&sys, 1.0, 0.0, 0.0, &[0.0, 1e3, 1e6], &Deadline::none()).unwrap();
        // slow root λ₁ ≈ −1/(2ζ): x ≈ e^{−t/(2ζ)}
        assert!(
            (m.displacement[2] - (-0.5f64).exp()).abs() < 1e-6,
            "{:?}",
            m.displacement
        );
    }

    #[test]
    fn undamped_phase_in_all_four_quadrants() {
        let wn = 2.0;
        for (d, v) in [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0)] {
            let (amp, phi) = undamped_amplitude_phase(wn, d + 0.5, v, 0.5);
            // x(0) − C = X₀ sin φ, v(0) = X₀ ωn cos φ must reproduce the data.
            assert!((amp * phi.sin() - d).abs() < 1e-14, "d={d} v={v} φ={phi}");
            assert!(
                (amp * wn * phi.cos() - v).abs() < 1e-14,
                "d={d} v={v} φ={phi}"
            );
        }
    }

    #[test]
    fn acceleration_satisfies_the_equation_of_motion() {
        let sys = Sdof::new(4.0, 0.3).unwrap();
        let times: Vec<f64> = (0..50).map(|i| i as f64 * 0.05).collect();
        let m = free_response(&sys, 0.2, 0.0, 0.1, &times, &Deadline::none()).unwrap();
        // central difference of the velocity against the reported acceleration
        let h = 1e-6;
        for (i, &t) in times.iter().enumerate().skip(1) {
            let (_, vp) = propagate(&sys, 0.1, 0.0, t + h);
            let (_, vm) = propagate(&sys, 0.1, 0.0, t - h);
            let fd = (vp - vm) / (2.0 * h);
            assert!(
                (fd - m.acceleration[i]).abs() < 1e-6,
                "t={t}: {fd} vs {}",
                m.acceleration[i]
            );
        }
    }
}
