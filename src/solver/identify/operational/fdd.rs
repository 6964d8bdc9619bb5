//! Frequency-domain decomposition (Brincker, Zhang & Andersen 2001,
//! "Modal identification of output-only systems using frequency domain
//! decomposition", Smart Mater. Struct. 10) and its enhanced damping
//! estimate (EFDD; Brincker, Ventura & Andersen 2001, IMAC XIX).
//!
//! The outputs' cross-spectral density matrix G(f) (q × q, Hermitian,
//! Welch-averaged) is decomposed at each bin as G = U S Uᴴ (its SVD, here
//! its eigendecomposition). Near a mode r, G ≈ s₁ u₁u₁ᴴ with u₁ ∝ φ_r: the
//! peaks of s₁(f) are the modes and u₁ there their shapes. EFDD keeps the
//! bell of s₁ around a peak where MAC(u₁(f), u₁(peak)) ≥ a threshold (the
//! mode's own single-DOF spectrum), zero elsewhere, and transforms it back
//! to time: its correlation function r(τ) ∝ e^{−ζωnτ} cos(ωdτ + θ). The
//! extrema of r between 0.9 and 0.1 of r(0), half a period apart, decay as
//! ln|r_m| = a − mδ/2 (fitted), ζ = δ/√(4π² + δ²); the zero crossings,
//! also half a period apart, give ωd, and ωn = ωd/√(1 − ζ²).
//!
//! The bell's edges cut the mode's spectrum off, which puts a ripple on
//! r(τ): ζ read off it is 10–20 % off when the bell spans only 3–5
//! half-power bandwidths. So ωn and ζ are then refined by least squares
//! of ln s₁ on the bell against the single-DOF spectrum
//! ln A + c ln(ω/ω₀) − ln((ωn² − ω²)² + (2ζωnω)²), whose slope c stands
//! for the measured quantity (0 displacement, 2 velocity, 4 acceleration)
//! and the excitation's colour; the fit sees only the bins it has.

use nalgebra::DMatrix;
use rustfft::FftPlanner;

use super::Mode;
use crate::solver::identify::frf_estimate::{self, cross_spectra};
use crate::solver::identify::indicators::{mac, unit_scaled};
use crate::solver::identify::line_fit;
use crate::solver::identify::stabilisation::{Choice, PICK_TOLERANCE};
use crate::solver::linalg::C64;
use crate::solver::{Condition, Deadline, SolverError, SolverResult};

/// A peak of s₁ standing this many times above the higher of the two
/// valleys that part it from higher peaks (its topographic prominence) is
/// a mode when the modes are not chosen.
pub const PROMINENCE: f64 = 10.0;
/// The most modes found without a choice (the most prominent peaks).
pub const MOST_MODES: usize = 50;
/// Peaks a choice of modes by count or frequency takes from stand at least
/// this many times above their valleys (the ripple of a Welch estimate
/// does not).
pub const PICKABLE: f64 = 2.0;
/// The part of r(0) the extrema used for the decrement lie within.
const DECAY_RANGE: (f64, f64) = (0.3, 0.9);

/// How to identify.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The segments and window of the spectral estimate (its input window
    /// is the records' window).
    pub spectra: frf_estimate::Settings,
    pub choice: Choice,
    /// [lo, hi] [rad/s] a mode's peak may lie in.
    pub band: (f64, f64),
    /// The MAC with the peak's vector that bounds the bell.
    pub bell_mac: f64,
}

/// The single-DOF bell of one mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bell {
    /// The bins' frequencies [Hz] at its ends and at the peak.
    pub lo_hz: f64,
    pub hi_hz: f64,
    pub peak_hz: f64,
    /// Extrema of the correlation function fitted for ζ; 0 when there were
    /// too few and ζ is the half-power bandwidth of the bell instead.
    pub extrema: usize,
}

/// The identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Fdd {
    pub modes: Vec<Mode>,
    /// k f_s / N [Hz], k = 0 … N/2.
    pub frequency_hz: Vec<f64>,
    /// `singular_values[k][bin]`, descending in k.
    pub singular_values: Vec<Vec<f64>>,
    /// K, the segments averaged.
    pub averages: usize,
}

/// The modes of the records `y[channel][t]` sampled at `fs` Hz.
pub fn identify(y: &[Vec<f64>], fs: f64, s: &Settings, deadline: &Deadline) -> SolverResult<Fdd> {
    let q = y.len();
    let n = s.spectra.segment;
    let g = cross_spectra(y, fs, &s.spectra, deadline)?;
    let bins = n / 2 + 1;
    let mut values = vec![vec![0.0; bins]; q];
    let mut first = Vec::with_capacity(bins);
    for (b, block) in g.chunks(q * q).enumerate() {
        if b % 256 == 0 {
            deadline.check()?;
        }
        let (sv, u1) = decompose(block, q);
        for (k, v) in sv.into_iter().enumerate() {
            values[k][b] = v;
        }
        first.push(u1);
    }
    let hz = |b: usize| b as f64 * fs / n as f64;
    let rad = |b: usize| std::f64::consts::TAU * hz(b);
    let band: Vec<usize> = (1..bins)
        .filter(|&b| rad(b) >= s.band.0 && rad(b) <= s.band.1)
        .collect();
    let peaks = match (band.first(), band.last()) {
        (Some(&lo), Some(&hi)) => chosen(&values[0], lo, hi, &s.choice, &rad)?,
        _ => Vec::new(),
    };
    let (lo, hi) = (
        band.first().copied().unwrap_or(1),
        band.last().copied().unwrap_or(1),
    );
    let mut modes = Vec::with_capacity(peaks.len());
    for b0 in peaks {
        let (a, z) = bell(&first, b0, lo, hi, s.bell_mac);
        let fit = efdd(&values[0], a, z, n, fs);
        let (start_wn, start_zeta, extrema) =
            fit.unwrap_or_else(|| half_power(&values[0], b0, a, z, &rad));
        let (omega_n, zeta) =
            bell_fit(&values[0], b0, a, z, &rad, (start_wn, start_zeta), deadline)?
                .unwrap_or((start_wn, start_zeta));
        modes.push(Mode {
            omega_n,
            zeta,
            shape: unit_scaled(&first[b0]),
            stable_orders: None,
            bell: Some(Bell {
                lo_hz: hz(a),
                hi_hz: hz(z),
                peak_hz: hz(b0),
                extrema,
            }),
        });
    }
    Ok(Fdd {
        modes,
        frequency_hz: (0..bins).map(hz).collect(),
        singular_values: values,
        averages: s.spectra.segments(y.first().map_or(0, Vec::len)),
    })
}

/// The eigenvalues of the Hermitian q × q `block` (row-major), descending
/// (they are its singular values: G is positive semi-definite), and the
/// eigenvector of the largest.
fn decompose(block: &[C64], q: usize) -> (Vec<f64>, Vec<C64>) {
    let g = DMatrix::from_row_slice(q, q, block);
    let eig = g.symmetric_eigen();
    let mut order: Vec<usize> = (0..q).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let values = order.iter().map(|&k| eig.eigenvalues[k].max(0.0)).collect();
    let u1 = eig.eigenvectors.column(order[0]).iter().copied().collect();
    (values, u1)
}

/// s[b] over the higher of the lowest values between b and the nearest
/// higher value (or the band's end) on either side.
fn prominence(s: &[f64], b: usize, lo: usize, hi: usize) -> f64 {
    let side = |range: &mut dyn Iterator<Item = usize>| {
        let mut base = s[b];
        for k in range {
            if s[k] > s[b] {
                break;
            }
            base = base.min(s[k]);
        }
        base
    };
    let left = side(&mut (lo..b).rev());
    let right = side(&mut (b + 1..=hi));
    s[b] / left.max(right).max(f64::MIN_POSITIVE)
}

/// The peaks of s₁ in bins `lo` … `hi` that `choice` asks for, ascending:
/// by default every one at least [`PROMINENCE`] times its valleys (the
/// [`MOST_MODES`] most prominent of them); else
/// among those at least [`PICKABLE`] times, the k most prominent, or for
/// each frequency [rad/s] the highest peak within 10 % of it.
fn chosen(
    s: &[f64],
    lo: usize,
    hi: usize,
    choice: &Choice,
    rad: &dyn Fn(usize) -> f64,
) -> SolverResult<Vec<usize>> {
    let mut peaks: Vec<(usize, f64)> = (lo.max(1)..hi)
        .filter(|&b| s[b] > s[b - 1] && s[b] >= s[b + 1])
        .map(|b| (b, prominence(s, b, lo, hi)))
        .filter(|p| p.1 >= PICKABLE)
        .collect();
    let mut kept: Vec<usize> = match choice {
        Choice::Auto => {
            peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
            peaks
                .iter()
                .filter(|p| p.1 >= PROMINENCE)
                .take(MOST_MODES)
                .map(|p| p.0)
                .collect()
        }
        Choice::Count(k) => {
            peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
            peaks.iter().take(*k).map(|p| p.0).collect()
        }
        Choice::Near(picks) => {
            let mut out: Vec<usize> = Vec::new();
            for (i, &w) in picks.iter().enumerate() {
                let Some(&(b, _)) = peaks
                    .iter()
                    .filter(|p| (rad(p.0) - w).abs() <= PICK_TOLERANCE * w)
                    .max_by(|a, b| s[a.0].total_cmp(&s[b.0]))
                else {
                    return Err(SolverError::invalid(
                        "poles",
                        Condition::Data,
                        format!(
                            "pick {i}: no peak of the first singular value lies within 10 % of it"
                        ),
                    ));
                };
                if let Some(j) = out.iter().position(|&c| c == b) {
                    return Err(SolverError::invalid(
                        "poles",
                        Condition::Data,
                        format!("picks {j} and {i} choose the same peak"),
                    ));
                }
                out.push(b);
            }
            out
        }
    };
    kept.sort_unstable();
    Ok(kept)
}

/// The bins a … z around the peak b0 whose first singular vectors have a
/// MAC of at least `threshold` with the peak's, within lo … hi.
fn bell(first: &[Vec<C64>], b0: usize, lo: usize, hi: usize, threshold: f64) -> (usize, usize) {
    let like = |b: usize| mac(&first[b], &first[b0]) >= threshold;
    let mut a = b0;
    while a > lo && like(a - 1) {
        a -= 1;
    }
    let mut z = b0;
    while z < hi && like(z + 1) {
        z += 1;
    }
    (a, z)
}

/// EFDD on the bell s[a..=z] of a spectrum of N-sample segments: (ωn, ζ,
/// extrema used), or None with fewer than two extrema or crossings.
fn efdd(s: &[f64], a: usize, z: usize, n: usize, fs: f64) -> Option<(f64, f64, usize)> {
    let mut full = vec![C64::new(0.0, 0.0); n];
    for b in a..=z {
        full[b] = C64::new(s[b], 0.0);
        if b > 0 && b < n - b {
            full[n - b] = C64::new(s[b], 0.0);
        }
    }
    FftPlanner::<f64>::new()
        .plan_fft_inverse(n)
        .process(&mut full);
    let r: Vec<f64> = full[..n / 2].iter().map(|c| c.re).collect();
    if r.len() < 3 || r[0] <= 0.0 {
        return None;
    }
    // extrema of r, with their ordinals (r(0) is the 0th)
    let mut ordinals = Vec::new();
    let mut logs = Vec::new();
    let mut span = (usize::MAX, 0);
    let mut m = 0;
    for k in 1..r.len() - 1 {
        if (r[k] - r[k - 1]) * (r[k + 1] - r[k]) < 0.0 {
            m += 1;
            let v = r[k].abs() / r[0];
            if v < DECAY_RANGE.0 {
                break;
            }
            if v <= DECAY_RANGE.1 {
                ordinals.push(m as f64);
                logs.push(v.ln());
                span = (span.0.min(k), k);
            }
        }
    }
    if ordinals.len() < 2 {
        return None;
    }
    let (_, slope) = line_fit(&ordinals, &logs);
    let delta = -2.0 * slope;
    if delta <= 0.0 {
        return None;
    }
    let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    // zero crossings over the same span, interpolated
    let crossings: Vec<f64> = (span.0.saturating_sub(1)..span.1.min(r.len() - 1))
        .filter(|&k| r[k] * r[k + 1] < 0.0)
        .map(|k| k as f64 + r[k] / (r[k] - r[k + 1]))
        .collect();
    if crossings.len() < 2 {
        return None;
    }
    let index: Vec<f64> = (0..crossings.len()).map(|i| i as f64).collect();
    let (_, half_period) = line_fit(&index, &crossings);
    let fd = fs / (2.0 * half_period);
    let omega_n = std::f64::consts::TAU * fd / (1.0 - zeta * zeta).sqrt();
    Some((omega_n, zeta, ordinals.len()))
}

/// (ωn, ζ) by least squares of ln s on the bins a … z against
/// ln A + c ln(ω/ω₀) − ln((ωn² − ω²)² + (2ζωnω)²) (ω₀ the peak's), from
/// `start`; None when the fit fails or leaves the bell or 0 < ζ < 1.
fn bell_fit(
    s: &[f64],
    b0: usize,
    a: usize,
    z: usize,
    rad: &dyn Fn(usize) -> f64,
    start: (f64, f64),
    deadline: &Deadline,
) -> SolverResult<Option<(f64, f64)>> {
    let bins: Vec<usize> = (a..=z).filter(|&b| s[b] > 0.0 && rad(b) > 0.0).collect();
    if bins.len() < 5 {
        return Ok(None);
    }
    let w0 = rad(b0);
    let x: Vec<f64> = bins.iter().map(|&b| rad(b)).collect();
    let y: Vec<f64> = bins.iter().map(|&b| s[b].ln()).collect();
    let denominator =
        |wn: f64, zeta: f64, w: f64| (wn * wn - w * w).powi(2) + (2.0 * zeta * wn * w).powi(2);
    let (wn, zeta) = start;
    let seed = [s[b0].ln() + denominator(wn, zeta, w0).ln(), 0.0, wn, zeta];
    let model = |p: &[f64], w: f64, g: &mut [f64]| {
        let (wn, zeta) = (p[2], p[3]);
        let d = denominator(wn, zeta, w);
        let dd_wn = 4.0 * wn * (wn * wn - w * w) + 8.0 * zeta * zeta * wn * w * w;
        let dd_zeta = 8.0 * zeta * wn * wn * w * w;
        g[0] = 1.0;
        g[1] = (w / w0).ln();
        g[2] = -dd_wn / d;
        g[3] = -dd_zeta / d;
        p[0] + p[1] * (w / w0).ln() - d.ln()
    };
    let fit = crate::solver::identify::curve_fit(&x, &y, &seed, &model, deadline)?;
    let (wn, zeta) = (fit.params[2], fit.params[3].abs());
    let inside = wn >= x[0] && wn <= x[x.len() - 1];
    Ok((fit.converged && zeta > 0.0 && zeta < 1.0 && inside).then_some((wn, zeta)))
}

/// (ωn, ζ, 0) from the peak b0 and the half-power points of s inside the
/// bell a … z (its ends when s does not fall to half there), linearly
/// interpolated: ζ = (ω₂ − ω₁)/(2ω₀).
fn half_power(
    s: &[f64],
    b0: usize,
    a: usize,
    z: usize,
    rad: &dyn Fn(usize) -> f64,
) -> (f64, f64, usize) {
    let half = 0.5 * s[b0];
    let cross = |from: usize, to: usize| {
        let w = rad(from) + (rad(to) - rad(from)) * (s[from] - half) / (s[from] - s[to]);
        if w.is_finite() { w } else { rad(to) }
    };
    let w1 = (a..b0)
        .rev()
        .find(|&k| s[k] <= half)
        .map_or(rad(a), |k| cross(k + 1, k));
    let w2 = (b0 + 1..=z)
        .find(|&k| s[k] <= half)
        .map_or(rad(z), |k| cross(k - 1, k));
    let w0 = rad(b0);
    (w0, (w2 - w1) / (2.0 * w0), 0)
}

#[cfg(test)]
mod tests;
