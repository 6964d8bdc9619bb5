//! Features of a sampled vibration signal (5.1.3): mean, RMS
//! σ = {(1/T)∫₀ᵀ y² dt}^{1/2} (over whole periods when periodic),
//! peak-to-peak, amplitude, period and frequency f = 1/T, and the dominant
//! spectral frequency.
//!
//! The period comes from the normalised autocorrelation
//! r(τ) = Σ xᵢxᵢ₊τ / √(Σ xᵢ² Σ xᵢ₊τ²) of the de-meaned signal, so it survives
//! noise and offsets; it is refined between samples and over as many
//! periods as the record holds. The dominant frequency is the largest peak
//! of the Hann-windowed spectrum (rustfft), interpolated between bins.

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

use super::{SolverError, SolverResult};

/// Smallest number of samples analysed.
pub const MIN_SAMPLES: usize = 8;
/// r(τ) at the period needed to call a signal periodic.
pub const PERIODIC_CORRELATION: f64 = 0.8;

/// A uniformly sampled signal: yᵢ at t₀ + i·dt.
#[derive(Debug, Clone)]
pub struct Signal {
    pub t0: f64,
    pub dt: f64,
    pub values: Vec<f64>,
}

impl Signal {
    /// From samples at arbitrary strictly increasing instants: resampled by
    /// linear interpolation onto a uniform grid of the same count and span
    /// (unchanged when the instants are uniform to 1e-9 of the step).
    pub fn from_times(times: &[f64], values: &[f64]) -> SolverResult<(Self, bool)> {
        let n = times.len();
        if n != values.len() || n < 2 {
            return Err(SolverError::invalid(
                "values",
                super::Condition::Sizes,
                "needs as many values as instants (at least 2)",
            ));
        }
        if let Some(i) = super::first_not_increasing(times) {
            return Err(SolverError::invalid(
                "time_s",
                super::Condition::Order,
                format!(
                    "must increase strictly: entry {i} does not exceed entry {}",
                    i - 1
                ),
            ));
        }
        let (t0, t1) = (times[0], times[n - 1]);
        let dt = (t1 - t0) / (n - 1) as f64;
        let uniform = (0..n).all(|i| (times[i] - (t0 + i as f64 * dt)).abs() <= 1e-9 * dt);
        if uniform {
            return Ok((
                Self {
                    t0,
                    dt,
                    values: values.to_vec(),
                },
                false,
            ));
        }
        let mut out = Vec::with_capacity(n);
        let mut j = 0;
        for i in 0..n {
            let t = (t0 + i as f64 * dt).min(t1);
            while j + 2 < n && times[j + 1] < t {
                j += 1;
            }
            let w = ((t - times[j]) / (times[j + 1] - times[j])).clamp(0.0, 1.0);
            out.push(values[j] + w * (values[j + 1] - values[j]));
        }
        Ok((
            Self {
                t0,
                dt,
                values: out,
            },
            true,
        ))
    }

    /// Duration (n − 1)·dt.
    pub fn duration(&self) -> f64 {
        (self.values.len() - 1) as f64 * self.dt
    }
}

/// ∫ y and ∫ y² over [0, len·dt] by the trapezoidal rule on the samples
/// (spectrally accurate over whole periods of a smooth periodic signal);
/// `len` may be fractional, the last part ending at a linearly
/// interpolated sample.
fn integrals(y: &[f64], dt: f64, len: f64) -> (f64, f64) {
    let whole = (len.floor() as usize).min(y.len() - 1);
    let (mut s1, mut s2) = (0.0, 0.0);
    let mut seg = |a: f64, b: f64, h: f64| {
        s1 += h * (a + b) / 2.0;
        s2 += h * (a * a + b * b) / 2.0;
    };
    for i in 0..whole {
        seg(y[i], y[i + 1], dt);
    }
    let frac = len - whole as f64;
    if frac > 0.0 && whole + 1 < y.len() {
        let end = y[whole] + frac * (y[whole + 1] - y[whole]);
        seg(y[whole], end, frac * dt);
    }
    (s1, s2)
}

fn fft(buf: &mut [Complex<f64>], inverse: bool) {
    let mut planner = FftPlanner::<f64>::new();
    let plan = if inverse {
        planner.plan_fft_inverse(buf.len())
    } else {
        planner.plan_fft_forward(buf.len())
    };
    plan.process(buf);
}

/// Σᵢ xᵢxᵢ₊τ for τ = 0..n−1 by FFT (zero-padded to avoid wrap-around).
fn autocorrelation(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let size = (2 * n).next_power_of_two();
    let mut buf: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
    buf.resize(size, Complex::new(0.0, 0.0));
    fft(&mut buf, false);
    for c in buf.iter_mut() {
        *c = Complex::new(c.norm_sqr(), 0.0);
    }
    fft(&mut buf, true);
    buf[..n].iter().map(|c| c.re / size as f64).collect()
}

/// Vertex of the parabola through (−1, a), (0, b), (1, c): offset and value.
fn parabola(a: f64, b: f64, c: f64) -> (f64, f64) {
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return (0.0, b);
    }
    let d = (0.5 * (a - c) / den).clamp(-0.5, 0.5);
    (d, b - 0.25 * (a - c) * d)
}

/// The period in samples and r at it, from the normalised autocorrelation
/// of the de-meaned `x`: past r's first zero, the earliest local maximum
/// within 0.9 of the highest (the fundamental, not a multiple), refined by a
/// parabola and then re-measured at the largest multiple m·τ the first half
/// of the record holds (τ = τ_m/m). `None` without a maximum.
pub fn period_samples(x: &[f64]) -> Option<(f64, f64)> {
    let n = x.len();
    let acf = autocorrelation(x);
    // energies of the overlapping parts, for r(τ) over the overlap
    let mut head = vec![0.0; n + 1];
    for i in 0..n {
        head[i + 1] = head[i] + x[i] * x[i];
    }
    let total = head[n];
    if total == 0.0 {
        return None;
    }
    let r = |tau: usize| {
        let e = (head[n - tau] * (total - head[tau])).sqrt();
        // FFT rounding can put r a few ulps past ±1
        if e > 0.0 {
            (acf[tau] / e).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    };
    let max_lag = n / 2;
    let first_zero = (1..max_lag).find(|&t| r(t) <= 0.0)?;
    let peaks: Vec<(usize, f64)> = (first_zero.max(1)..max_lag)
        .filter(|&t| r(t) >= r(t - 1) && r(t) > r(t + 1))
        .map(|t| (t, r(t)))
        .collect();
    let best = peaks.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let &(t1, _) = peaks.iter().find(|p| p.1 >= 0.9 * best)?;
    // the vertex of three correlations ≤ 1 may overshoot 1; r itself cannot
    let refine = |t: usize| {
        let (d, v) = parabola(r(t - 1), r(t), r(t + 1));
        (t as f64 + d, v.min(1.0))
    };
    let (tau1, r1) = refine(t1);
    // the largest multiple whose peak lies in the first half of the record
    let m = ((max_lag as f64 - 1.0) / tau1).floor().max(1.0) as usize;
    if m > 1 {
        let centre = (m as f64 * tau1).round() as usize;
        let half = ((tau1 / 4.0).round() as usize).max(1);
        let lo = centre.saturating_sub(half).max(1);
        let hi = (centre + half).min(max_lag - 1);
        if let Some(t) = (lo..=hi).max_by(|&a, &b| r(a).total_cmp(&r(b)))
            && t > lo
            && t < hi
        {
            let (tau_m, _) = refine(t);
            return Some((tau_m / m as f64, r1));
        }
    }
    Some((tau1, r1))
}

/// The frequency [Hz] of the largest peak of |FFT(w·(x − x̄))| (Hann window
/// w, zero-padded to twice the length), interpolated between bins by a
/// parabola through the log magnitudes (exact for a Gaussian peak, and
/// near-exact for the Hann window's). `None` for a constant signal.
pub fn dominant_frequency(x: &[f64], dt: f64) -> Option<f64> {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let size = (2 * n).next_power_of_two();
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let w = 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (n - 1) as f64).cos();
            Complex::new(w * (v - mean), 0.0)
        })
        .collect();
    buf.resize(size, Complex::new(0.0, 0.0));
    fft(&mut buf, false);
    let mag: Vec<f64> = buf[..=size / 2].iter().map(|c| c.norm()).collect();
    let (k, &peak) = mag
        .iter()
        .enumerate()
        .skip(1)
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    if peak.is_nan() || peak <= 0.0 {
        return None;
    }
    let offset = if k + 1 < mag.len() && mag[k - 1] > 0.0 && mag[k + 1] > 0.0 {
        parabola(mag[k - 1].ln(), peak.ln(), mag[k + 1].ln()).0
    } else {
        0.0
    };
    Some((k as f64 + offset) / (size as f64 * dt))
}

/// The features of 5.1.3.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    pub mean: f64,
    pub rms: f64,
    pub min: f64,
    pub max: f64,
    /// T [s] when periodic.
    pub period: Option<f64>,
    /// r(T), the autocorrelation at the period (1 for a perfect repeat).
    pub correlation: f64,
    /// Dominant spectral frequency [Hz].
    pub dominant_frequency: Option<f64>,
    /// Whole periods the mean and RMS were taken over (0: the whole record).
    pub periods_averaged: usize,
}

/// Mean, RMS, extremes, period and dominant frequency of `s`.
pub fn features(s: &Signal) -> SolverResult<Features> {
    let y = &s.values;
    if y.len() < MIN_SAMPLES {
        return Err(SolverError::invalid(
            "values",
            super::Condition::Data,
            format!("needs at least {MIN_SAMPLES} samples"),
        ));
    }
    let min = y.iter().copied().fold(f64::INFINITY, f64::min);
    let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mean0 = y.iter().sum::<f64>() / y.len() as f64;
    let centred: Vec<f64> = y.iter().map(|v| v - mean0).collect();
    let (period, correlation) = match period_samples(&centred) {
        Some((tau, r)) if r >= PERIODIC_CORRELATION && max > min => (Some(tau * s.dt), r),
        Some((_, r)) => (None, r),
        None => (None, 0.0),
    };
    let span = s.duration();
    let (len, periods) = match period {
        Some(t) if span >= t => {
            let k = (span / t).floor();
            (k * t / s.dt, k as usize)
        }
        _ => ((y.len() - 1) as f64, 0),
    };
    let (s1, s2) = integrals(y, s.dt, len);
    let width = len * s.dt;
    Ok(Features {
        mean: s1 / width,
        rms: (s2 / width).max(0.0).sqrt(),
        min,
        max,
        period,
        correlation,
        dominant_frequency: dominant_frequency(y, s.dt),
        periods_averaged: periods,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampled(f: impl Fn(f64) -> f64, dt: f64, n: usize) -> Signal {
        Signal {
            t0: 0.0,
            dt,
            values: (0..n).map(|i| f(i as f64 * dt)).collect(),
        }
    }

    #[test]
    fn correlation_is_never_above_one() {
        // the parabola through three correlations ≤ 1 can peak above 1:
        // r(T) of pure sines over a range of periods stays in [−1, 1]
        for k in 0..200 {
            let f0 = 0.5 + 0.0173 * k as f64;
            let s = sampled(|t| (std::f64::consts::TAU * f0 * t).sin(), 0.01, 2000);
            let f = features(&s).unwrap();
            assert!(f.correlation <= 1.0, "f = {f0}: {f:?}");
            assert!(f.correlation > 0.99, "f = {f0}: {f:?}");
        }
    }

    #[test]
    fn sine_with_offset() {
        // y = 0.3 + 2 sin(2π·1.7 t): mean 0.3, RMS √(0.09 + 2), T = 1/1.7
        let s = sampled(
            |t| 0.3 + 2.0 * (std::f64::consts::TAU * 1.7 * t).sin(),
            0.01,
            1234,
        );
        let f = features(&s).unwrap();
        let t = f.period.unwrap();
        assert!((t * 1.7 - 1.0).abs() < 1e-4, "{f:?}");
        assert!((f.mean - 0.3).abs() < 1e-3, "{f:?}");
        assert!((f.rms - (0.09f64 + 2.0).sqrt()).abs() < 1e-4, "{f:?}");
        assert!(
            (f.dominant_frequency.unwrap() / 1.7 - 1.0).abs() < 1e-3,
            "{f:?}"
        );
    }

    #[test]
    fn fundamental_not_the_strongest_harmonic() {
        // a 1 Hz fundamental under a stronger 3 Hz harmonic: period 1 s,
        // dominant frequency 3 Hz
        let tau = std::f64::consts::TAU;
        let s = sampled(
            |t| 0.5 * (tau * t).sin() + 1.5 * (3.0 * tau * t).cos(),
            0.005,
            2000,
        );
        let f = features(&s).unwrap();
        assert!((f.period.unwrap() - 1.0).abs() < 1e-4, "{f:?}");
        assert!((f.dominant_frequency.unwrap() - 3.0).abs() < 3e-3, "{f:?}");
    }

    #[test]
    fn constant_and_resampled_signals() {
        let s = sampled(|_| 4.0, 0.1, 50);
        let f = features(&s).unwrap();
        assert!(f.period.is_none() && f.dominant_frequency.is_none());
        assert!(
            (f.mean - 4.0).abs() < 1e-14 && (f.rms - 4.0).abs() < 1e-14,
            "{f:?}"
        );
        let times: Vec<f64> = (0..200).map(|i| (i as f64 * 0.05).powf(1.1)).collect();
        let values: Vec<f64> = times.iter().map(|t| 3.0 * t).collect();
        let (u, resampled) = Signal::from_times(&times, &values).unwrap();
        assert!(resampled);
        // linear data stays linear under linear interpolation
        for (i, v) in u.values.iter().enumerate() {
            assert!((v - 3.0 * (u.t0 + i as f64 * u.dt)).abs() < 1e-9);
        }
    }
}
