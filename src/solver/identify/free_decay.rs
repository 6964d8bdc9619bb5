//! ωn and ζ from a measured free decay (5.3.2, ERRATA 9).
//!
//! With the damped period T and the log decrement δ = ln(x(tₙ)/x(tₙ₊₁))
//! (peaks measured from the equilibrium), ζ = δ/√(4π² + δ²) and
//! ωn = √(4π² + δ²)/T. From a whole record the estimate is refined by a
//! least-squares fit of x(t) = C + A e^{−σt} cos(ωd t + φ), for which
//! ωn = √(σ² + ωd²), ζ = σ/ωn, T = 2π/ωd and δ = σT.

use super::{curve_fit, line_fit};
use crate::solver::signal::{Signal, period_samples};
use crate::solver::{Deadline, SolverError, SolverResult, TAU};

/// An identified decay.
#[derive(Debug, Clone, PartialEq)]
pub struct Decay {
    pub omega_n: f64,
    pub zeta: f64,
    pub damped_period: f64,
    pub log_decrement: f64,
    /// Peaks that entered the estimate.
    pub peaks_used: usize,
    /// Equilibrium C (from a signal).
    pub offset: Option<f64>,
    /// A and φ of the fit C + A e^{−σt} cos(ωd t + φ), t from the first
    /// sample (from a signal).
    pub amplitude: Option<f64>,
    pub phase: Option<f64>,
    /// √(mean squared residual) of the fit (from a signal).
    pub residual_rms: Option<f64>,
    /// δ from the peak regression alone (from a signal).
    pub peak_log_decrement: Option<f64>,
    /// The refined peaks (time, displacement) found in a signal.
    pub peaks: Vec<(f64, f64)>,
}

fn invalid(parameter: &'static str, message: impl Into<String>) -> SolverError {
    SolverError::invalid(parameter, crate::solver::Condition::Data, message)
}

/// ζ = δ/√(4π² + δ²), ωn = √(4π² + δ²)/T (5.3.2).
pub fn from_log_decrement(period: f64, delta: f64) -> Decay {
    let root = (TAU * TAU + delta * delta).sqrt();
    Decay {
        omega_n: root / period,
        zeta: delta / root,
        damped_period: period,
        log_decrement: delta,
        peaks_used: 0,
        offset: None,
        amplitude: None,
        phase: None,
        residual_rms: None,
        peak_log_decrement: None,
        peaks: Vec::new(),
    }
}

/// From successive peaks (tᵢ, xᵢ) measured from the equilibrium: T is the
/// slope of tᵢ against i and δ minus the slope of ln xᵢ against i, both by
/// least squares over every peak (with two peaks: T = t₁ − t₀,
/// δ = ln(x₀/x₁), the formulas of 5.3.2).
pub fn from_peaks(times: &[f64], values: &[f64]) -> SolverResult<Decay> {
    if times.len() < 2 {
        return Err(invalid("peaks", "needs at least two successive peaks"));
    }
    if let Some(i) = crate::solver::first_not_increasing(times) {
        return Err(invalid(
            "peaks",
            format!("peak {i} is not later than peak {}", i - 1),
        ));
    }
    if let Some(i) = values.iter().position(|&v| v.is_nan() || v <= 0.0) {
        return Err(invalid(
            "peaks",
            format!("peak {i} is not positive: peaks are measured from the equilibrium (ERRATA 9)"),
        ));
    }
    let index: Vec<f64> = (0..times.len()).map(|i| i as f64).collect();
    let (_, period) = line_fit(&index, times);
    let logs: Vec<f64> = values.iter().map(|v| v.ln()).collect();
    let (_, slope) = line_fit(&index, &logs);
    let mut d = from_log_decrement(period, -slope);
    d.peaks_used = times.len();
    Ok(d)
}

/// Robust noise level: 1.4826·MAD of the second differences, over √6.
fn noise_level(y: &[f64]) -> f64 {
    let mut d: Vec<f64> = y
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * *m / 6f64.sqrt()
}

/// The extremum of each lobe of y about `level` (a lobe ends where y
/// crosses back past level ∓ h), refined by a least-squares parabola over
/// ±`half` samples: (time, value, is_max).
fn lobe_extrema(s: &Signal, level: f64, h: f64, half: usize) -> Vec<(f64, f64, bool)> {
    let y = &s.values;
    let mut out = Vec::new();
    let mut state = 0i8; // +1 in an upper lobe, −1 in a lower one
    let mut best = 0usize;
    let flush = |best: usize, is_max: bool, out: &mut Vec<(f64, f64, bool)>| {
        if let Some((t, v)) = refine(y, best, half) {
            out.push((s.t0 + t * s.dt, v, is_max));
        }
    };
    for (i, &v) in y.iter().enumerate() {
        let x = v - level;
        if x > h {
            if state != 1 {
                if state == -1 {
                    flush(best, false, &mut out);
                }
                state = 1;
                best = i;
            } else if v > y[best] {
                best = i;
            }
        } else if x < -h {
            if state != -1 {
                if state == 1 {
                    flush(best, true, &mut out);
                }
                state = -1;
                best = i;
            } else if v < y[best] {
                best = i;
            }
        }
    }
    // the last lobe may be cut short by the end of the record: dropped
    out
}

/// Vertex of the least-squares parabola through yᵢ, |i − c| ≤ half:
/// (fractional index, value); `None` at the record's ends.
fn refine(y: &[f64], c: usize, half: usize) -> Option<(f64, f64)> {
    if c < half || c + half >= y.len() || half == 0 {
        return None;
    }
    // y = a + b u + q u², u = i − c: normal equations with symmetric sums
    let (mut s0, mut s2, mut s4, mut t0, mut t1, mut t2) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..=2 * half {
        let u = k as f64 - half as f64;
        let v = y[c + k - half];
        s0 += 1.0;
        s2 += u * u;
        s4 += u * u * u * u;
        t0 += v;
        t1 += u * v;
        t2 += u * u * v;
    }
    let b = t1 / s2;
    let det = s0 * s4 - s2 * s2;
    let q = (s0 * t2 - s2 * t0) / det;
    let a = (s4 * t0 - s2 * t2) / det;
    if q == 0.0 {
        return Some((c as f64, a));
    }
    let u = (-b / (2.0 * q)).clamp(-(half as f64), half as f64);
    Some((c as f64 + u, a + b * u + q * u * u))
}

/// Least squares over the equilibrium C of ln|pₖ − C| = a − σtₖ for the
/// extrema pₖ (maxima and minima share one envelope): golden-section search
/// of C between the highest minimum and the lowest maximum. Returns
/// (C, σ, a).
fn envelope(peaks: &[(f64, f64, bool)]) -> (f64, f64, f64) {
    let hi = peaks
        .iter()
        .filter(|p| p.2)
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    let lo = peaks
        .iter()
        .filter(|p| !p.2)
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let fit = |c: f64| {
        let t: Vec<f64> = peaks.iter().map(|p| p.0).collect();
        let l: Vec<f64> = peaks.iter().map(|p| (p.1 - c).abs().ln()).collect();
        let (a, b) = line_fit(&t, &l);
        let ss: f64 = t.iter().zip(&l).map(|(t, l)| (l - a - b * t).powi(2)).sum();
        (ss, -b, a)
    };
    let (mut a, mut b) = (lo, hi);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (c1, c2) = (b - g * (b - a), a + g * (b - a));
        if fit(c1).0 <= fit(c2).0 {
            b = c2;
        } else {
            a = c1;
        }
        if b - a <= 1e-12 * (hi - lo) {
            break;
        }
    }
    let c = 0.5 * (a + b);
    let (_, sigma, a0) = fit(c);
    (c, sigma, a0)
}

/// Least-squares line through the peak times against their half-period
/// index (maxima and minima alternate every T/2): the damped period.
fn peak_period(peaks: &[(f64, f64, bool)], rough: f64) -> f64 {
    let t0 = peaks[0].0;
    let k: Vec<f64> = peaks
        .iter()
        .map(|p| ((p.0 - t0) / (0.5 * rough)).round())
        .collect();
    let t: Vec<f64> = peaks.iter().map(|p| p.0).collect();
    2.0 * line_fit(&k, &t).1
}

/// From a sampled decay (possibly noisy, about a non-zero equilibrium):
/// the rough period from the autocorrelation; the extremum of every lobe
/// (hysteresis of 4× the noise level, so noise makes no peaks), refined by a
/// local least-squares parabola; C, σ and T from a regression over all
/// extrema standing 6× clear of the noise; then the Levenberg–Marquardt fit
/// of C + e^{−σt}(a cos ωd t + b sin ωd t) to every sample, seeded by them.
pub fn from_signal(s: &Signal, deadline: &Deadline) -> SolverResult<Decay> {
    let y = &s.values;
    let n = y.len();
    let mean = y.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = y.iter().map(|v| v - mean).collect();
    let not_oscillating = || {
        invalid(
            "displacement",
            "the signal does not oscillate: no repeating period was found",
        )
    };
    let (tau, r) = period_samples(&centred).ok_or_else(not_oscillating)?;
    if r < 0.5 || tau < 4.0 {
        return Err(not_oscillating());
    }
    let noise = noise_level(y);
    let half = ((tau / 12.0).round() as usize).max(1);
    let mut level = mean;
    let mut peaks = Vec::new();
    let mut fitted = (mean, 0.0, 0.0);
    for _ in 0..3 {
        let all = lobe_extrema(s, level, 4.0 * noise, half);
        peaks = all
            .into_iter()
            .filter(|p| (p.1 - level).abs() > 6.0 * noise)
            .collect::<Vec<_>>();
        if peaks.iter().filter(|p| p.2).count() < 1
            || peaks.iter().filter(|p| !p.2).count() < 1
            || peaks.len() < 3
        {
            return Err(invalid(
                "displacement",
                format!(
                    "too few peaks stand clear of the noise ({} found; at least 3 alternating extrema are needed)",
                    peaks.len()
                ),
            ));
        }
        fitted = envelope(&peaks);
        level = fitted.0;
    }
    let (c, sigma_seed, _) = fitted;
    let period_seed = peak_period(&peaks, tau * s.dt);
    let wd_seed = TAU / period_seed;
    let peak_delta = sigma_seed * period_seed;
    // linear least squares for a, b with σ, ωd fixed: the last seed
    let t: Vec<f64> = (0..n).map(|i| i as f64 * s.dt).collect();
    let (a_seed, b_seed) = amplitudes(&t, y, c, sigma_seed, wd_seed);
    let model = |p: &[f64], t: f64, g: &mut [f64]| {
        let (c, a, b, sg, wd) = (p[0], p[1], p[2], p[3], p[4]);
        let e = (-sg * t).exp();
        let (sn, cs) = (wd * t).sin_cos();
        let osc = a * cs + b * sn;
        g[0] = 1.0;
        g[1] = e * cs;
        g[2] = e * sn;
        g[3] = -t * e * osc;
        g[4] = e * t * (-a * sn + b * cs);
        c + e * osc
    };
    let fit = curve_fit(
        &t,
        y,
        &[c, a_seed, b_seed, sigma_seed, wd_seed],
        &model,
        deadline,
    )?;
    let p = &fit.params;
    let (sigma, wd) = (p[3], p[4].abs());
    if !(sigma.is_finite() && wd > 0.0 && sigma >= 0.0) {
        return Err(invalid(
            "displacement",
            "the decay could not be fitted: it does not look like a damped oscillation",
        ));
    }
    let omega_n = sigma.hypot(wd);
    let period = TAU / wd;
    // a cos ωt + b sin ωt = A cos(ωt + φ), A = √(a² + b²), φ = atan2(−b, a),
    // with ω = |ωd| (b changes sign with ωd)
    let (a, b) = (p[1], if p[4] < 0.0 { -p[2] } else { p[2] });
    Ok(Decay {
        omega_n,
        zeta: sigma / omega_n,
        damped_period: period,
        log_decrement: sigma * period,
        peaks_used: peaks.len(),
        offset: Some(p[0]),
        amplitude: Some(a.hypot(b)),
        phase: Some((-b).atan2(a)),
        residual_rms: Some(fit.residual_rms),
        peak_log_decrement: Some(peak_delta),
        peaks: peaks.iter().map(|p| (p.0, p.1)).collect(),
    })
}

/// (a, b) minimising Σ (C + e^{−σt}(a cos ωt + b sin ωt) − y)².
fn amplitudes(t: &[f64], y: &[f64], c: f64, sigma: f64, w: f64) -> (f64, f64) {
    let (mut pp, mut pq, mut qq, mut py, mut qy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&t, &y) in t.iter().zip(y) {
        let e = (-sigma * t).exp();
        let (sn, cs) = (w * t).sin_cos();
        let (p, q) = (e * cs, e * sn);
        pp += p * p;
        pq += p * q;
        qq += q * q;
        py += p * (y - c);
        qy += q * (y - c);
    }
    let det = pp * qq - pq * pq;
    if det == 0.0 {
        return (0.0, 0.0);
    }
    ((qq * py - pq * qy) / det, (pp * qy - pq * py) / det)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_decrement_formulas_of_5_3_2() {
        // ζ = 0.05 ⇒ δ = 2πζ/√(1 − ζ²); T = 2π/ωd
        let (wn, z) = (10.0f64, 0.05f64);
        let wd = wn * (1.0 - z * z).sqrt();
        let delta = TAU * z / (1.0 - z * z).sqrt();
        let d = from_log_decrement(TAU / wd, delta);
        assert!(
            (d.zeta - z).abs() < 1e-15 && (d.omega_n - wn).abs() < 1e-13,
            "{d:?}"
        );
        // five exact peaks of e^{−ζωn t} at t = kT
        let times: Vec<f64> = (0..5).map(|k| k as f64 * TAU / wd).collect();
        let peaks: Vec<f64> = times.iter().map(|t| 0.3 * (-z * wn * t).exp()).collect();
        let d = from_peaks(&times, &peaks).unwrap();
        assert!(
            (d.zeta - z).abs() < 1e-14 && (d.omega_n - wn).abs() < 1e-12,
            "{d:?}"
        );
        assert!(from_peaks(&times, &[1.0, -0.5, 0.2, 0.1, 0.05]).is_err());
    }

    #[test]
    fn noise_free_signal_about_an_offset_is_fitted_exactly() {
        let (wn, z, c) = (10.0f64, 0.02f64, 0.3);
        let wd = wn * (1.0 - z * z).sqrt();
        let dt = 0.01;
        let values: Vec<f64> = (0..1500)
            .map(|i| {
                let t = i as f64 * dt;
                c + (-z * wn * t).exp() * (wd * t + 0.4).cos()
            })
            .collect();
        let d = from_signal(
            &Signal {
                t0: 0.0,
                dt,
                values,
            },
            &Deadline::none(),
        )
        .unwrap();
        assert!((d.zeta / z - 1.0).abs() < 1e-8, "{d:?}");
        assert!((d.omega_n / wn - 1.0).abs() < 1e-10, "{d:?}");
        assert!((d.offset.unwrap() - c).abs() < 1e-10, "{d:?}");
        assert!((d.amplitude.unwrap() - 1.0).abs() < 1e-9, "{d:?}");
        assert!((d.phase.unwrap() - 0.4).abs() < 1e-9, "{d:?}");
        // the peak regression alone is close too
        assert!(
            (d.peak_log_decrement.unwrap() / d.log_decrement - 1.0).abs() < 0.01,
            "{d:?}"
        );
    }

    #[test]
    fn a_ramp_does_not_oscillate() {
        let values: Vec<f64> = (0..500).map(|i| i as f64).collect();
        assert!(
            from_signal(
                &Signal {
                    t0: 0.0,
                    dt: 0.01,
                    values
                },
                &Deadline::none()
            )
            .is_err()
        );
    }
}
