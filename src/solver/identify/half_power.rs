//! ωn and ζ from a measured amplitude–frequency curve (5.4.6).
//!
//! The half-power rule reads ω₁ < ωmax < ω₂ where X = Xmax/√2 and takes
//! ζ ≈ Δω/(2ωmax), ωn ≈ ωmax (small ζ). Exactly, ω₁,₂² =
//! ωn²(1 − 2ζ² ∓ 2ζ√(1 − ζ²)), so with q = (ω₂² − ω₁²)/(ω₂² + ω₁²) =
//! 2ζ√(1 − ζ²)/(1 − 2ζ²): ζ² = (1 − 1/√(1 + q²))/2 and
//! ωn² = (ω₁² + ω₂²)/(2(1 − 2ζ²)). A least-squares fit of
//! X = X_s/√((1 − r²)² + (2ζr)²), r = ω/ωn, stays accurate for ζ > 0.2.

use super::curve_fit;
use crate::solver::{Deadline, SolverError, SolverResult};

/// What the curve gives.
#[derive(Debug, Clone, PartialEq)]
pub struct HalfPower {
    /// (ωmax, Xmax), refined by a parabola through the three highest points.
    pub peak: (f64, f64),
    /// (ω₁, ω₂), interpolated linearly between samples; `None` when the
    /// curve does not fall to Xmax/√2 on both sides.
    pub band: Option<(f64, f64)>,
    /// (ωn, ζ) by the exact inversion of ω₁, ω₂.
    pub exact: Option<(f64, f64)>,
    /// (ωn, ζ, X_s, residual rms) of the least-squares fit.
    pub fit: (f64, f64, f64, f64),
}

fn invalid(message: impl Into<String>) -> SolverError {
    SolverError::invalid("amplitude", crate::solver::Condition::Data, message)
}

/// (ωn, ζ) from the two half-power frequencies, exactly (see the module).
pub fn invert(w1: f64, w2: f64) -> (f64, f64) {
    let (a, b) = (w1 * w1, w2 * w2);
    let q = (b - a) / (b + a);
    let z2 = 0.5 * q * q / ((1.0 + q * q).sqrt() * (1.0 + (1.0 + q * q).sqrt()));
    ((0.5 * (a + b) / (1.0 - 2.0 * z2)).sqrt(), z2.sqrt())
}

/// X_s/√((1 − r²)² + (2ζr)²) with its gradient in (ωn, ζ, X_s).
fn sdof_curve(p: &[f64], w: f64, g: &mut [f64]) -> f64 {
    let (wn, z, xs) = (p[0], p[1], p[2]);
    let r = w / wn;
    let one = (1.0 - r) * (1.0 + r);
    let d = one * one + (2.0 * z * r).powi(2);
    let inv = 1.0 / d.sqrt();
    let x = xs * inv;
    let dx_dd = -0.5 * x / d;
    let dd_dr = -4.0 * r * one + 8.0 * z * z * r;
    g[0] = dx_dd * dd_dr * (-r / wn);
    g[1] = dx_dd * 8.0 * z * r * r;
    g[2] = inv;
    x
}

/// Analyses the curve X(ω) sampled at strictly increasing ω.
pub fn analyse(w: &[f64], x: &[f64], deadline: &Deadline) -> SolverResult<HalfPower> {
    let n = w.len();
    if n < 5 || x.len() != n {
        return Err(invalid("needs at least 5 points, as many as frequencies"));
    }
    let (k, &xk) = x
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| invalid("is empty"))?;
    if k == 0 || k == n - 1 || xk.is_nan() || xk <= 0.0 {
        return Err(invalid(
            "has its maximum at an end of the range: the resonance is not inside the measured band",
        ));
    }
    let peak = parabola_peak(w, x, k);
    let level = peak.1 / 2f64.sqrt();
    let lower = (0..k)
        .rev()
        .find(|&i| x[i] < level)
        .map(|i| cross(w, x, i, level));
    let upper = (k + 1..n)
        .find(|&i| x[i] < level)
        .map(|i| cross(w, x, i - 1, level));
    let band = lower.zip(upper);
    let exact = band.map(|(a, b)| invert(a, b));
    let seed = exact.unwrap_or_else(|| {
        // Xmax/X_s = 1/(2ζ√(1 − ζ²)) with X_s ≈ the lowest-frequency value
        let ratio = (peak.1 / x[0].max(f64::MIN_POSITIVE)).max(1.0 + 1e-9);
        (peak.0, (0.5 / ratio).min(0.6))
    });
    let xs_seed = peak.1 * 2.0 * seed.1 * (1.0 - seed.1 * seed.1).max(1e-6).sqrt();
    let f = curve_fit(w, x, &[seed.0, seed.1, xs_seed], &sdof_curve, deadline)?;
    let (wn, z, xs) = (f.params[0], f.params[1].abs(), f.params[2]);
    if !(wn > 0.0 && wn.is_finite() && z.is_finite() && xs.is_finite()) {
        return Err(invalid("could not be fitted by a single-DOF curve"));
    }
    Ok(HalfPower {
        peak,
        band,
        exact,
        fit: (wn, z, xs, f.residual_rms),
    })
}

/// The vertex of the parabola through the points k − 1, k, k + 1 (at
/// uneven spacing), kept inside [ω_{k−1}, ω_{k+1}].
fn parabola_peak(w: &[f64], x: &[f64], k: usize) -> (f64, f64) {
    let (w0, w1, w2) = (w[k - 1], w[k], w[k + 1]);
    let (x0, x1, x2) = (x[k - 1], x[k], x[k + 1]);
    let d01 = (x1 - x0) / (w1 - w0);
    let d12 = (x2 - x1) / (w2 - w1);
    let a = (d12 - d01) / (w2 - w0);
    if a.is_nan() || a >= 0.0 {
        return (w1, x1);
    }
    let b = d01 - a * (w0 + w1);
    let wv = (-b / (2.0 * a)).clamp(w0, w2);
    let xv = x1 + (wv - w1) * (d01 + a * (wv - w0));
    (wv, xv.max(x1))
}

/// Where the segment i..i+1 crosses `level`, linearly.
fn cross(w: &[f64], x: &[f64], i: usize, level: f64) -> f64 {
    let t = (level - x[i]) / (x[i + 1] - x[i]);
    w[i] + t.clamp(0.0, 1.0) * (w[i + 1] - w[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inversion_recovers_zeta_and_omega_n() {
        for z in [0.01f64, 0.1, 0.3] {
            let wn = 7.0;
            let base = 1.0 - 2.0 * z * z;
            let spread = 2.0 * z * (1.0 - z * z).sqrt();
            let (w1, w2) = (wn * (base - spread).sqrt(), wn * (base + spread).sqrt());
            let (gw, gz) = invert(w1, w2);
            assert!(
                (gw - wn).abs() < 1e-12 && (gz - z).abs() < 1e-12,
                "{z}: {gw} {gz}"
            );
        }
    }

    #[test]
    fn noise_free_curve_is_fitted_exactly() {
        let (wn, z, xs) = (10.0, 0.3, 0.02);
        let w: Vec<f64> = (1..400).map(|i| i as f64 * 0.05).collect();
        let x: Vec<f64> = w
            .iter()
            .map(|&w| {
                let mut g = [0.0; 3];
                sdof_curve(&[wn, z, xs], w, &mut g)
            })
            .collect();
        let h = analyse(&w, &x, &Deadline::none()).unwrap();
        assert!(
            (h.fit.0 - wn).abs() < 1e-9 && (h.fit.1 - z).abs() < 1e-9,
            "{h:?}"
        );
        let (ew, ez) = h.exact.unwrap();
        assert!(
            (ew / wn - 1.0).abs() < 1e-3 && (ez / z - 1.0).abs() < 1e-2,
            "{h:?}"
        );
    }
}
