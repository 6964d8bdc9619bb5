//! FRFs from measured time records (Welch averaging; Bendat & Piersol,
//! *Random Data*, ch. 9): the records are cut into segments of N samples
//! that overlap by L, each segment windowed and transformed
//! (Xₖ = Σₙ wₙ xₙ e^{−2πikn/N}, the sign under which the response to
//! e^{iωt} is H e^{iωt}), and the spectra averaged over the segments:
//! G_xx[i][j] = Σ conj(Xᵢ) Xⱼ (inputs × inputs), G_yx[i][j] = Σ conj(Xⱼ) Yᵢ
//! (outputs × inputs) and G_yy[i] = Σ |Yᵢ|².
//!
//! - H1: G_xx hᵢ = gᵢ for each output i, gᵢ = (G_yx[i][j])ⱼ and hᵢ its
//!   row of H (least squares with noise on the outputs; for several
//!   inputs through the inputs' cross-spectral matrix), G_yx/G_xx for one;
//! - H2 = G_yy / conj(G_yx) (noise on the input; one input);
//! - Hv = (G_yy − G_xx + √((G_xx − G_yy)² + 4|G_yx|²)) / (2 conj(G_yx))
//!   (total least squares, equal noise on both; one input);
//! - the (multiple) coherence γ²ᵢ = gᵢᴴ hᵢ / G_yyᵢ, which is
//!   |G_yx|² / (G_xx G_yy) for one input.
//!
//! The FRFs are ratios of these sums, so each channel may have its own
//! window (a force window on the hammer, an exponential one on the
//! responses). The auto-spectra are also returned as one-sided densities,
//! 2 Σ|X|² / (K f_s Σwₙ²) (DC and Nyquist not doubled), as
//! `scipy.signal.welch` scales them.

use nalgebra::DMatrix;
use rustfft::FftPlanner;

use crate::solver::linalg::C64;
use crate::solver::{Condition, Deadline, SolverError, SolverResult};

/// A data window over a segment of N samples, n = 0 … N−1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Window {
    /// wₙ = 1.
    Rectangular,
    /// wₙ = ½ − ½ cos(2πn/N) (periodic, as `scipy.signal.get_window`).
    Hann,
    /// wₙ = Σₖ (−1)ᵏ aₖ cos(2πkn/N) with `scipy.signal.windows.flattop`'s
    /// aₖ (periodic): amplitudes read off a bin within 0.01 dB.
    FlatTop,
    /// Impact testing's force window: 1 for n < `width` N, then 0 (the
    /// hammer's pulse kept, the noise after it removed).
    Force { width: f64 },
    /// Impact testing's exponential window wₙ = e^{−σ n/f_s}, with σ set so
    /// that w_{N−1} = `end`: it adds σ to the decay rate −Re λ of every pole
    /// of the windowed response ([`Window::decay_rate`]).
    Exponential { end: f64 },
}

/// `scipy.signal.windows.flattop`'s coefficients a₀ … a₄.
const FLAT_TOP: [f64; 5] = [
    0.215_578_95,
    0.416_631_58,
    0.277_263_158,
    0.083_578_947,
    0.006_947_368,
];

impl Window {
    /// w₀ … w_{N−1}.
    pub fn samples(self, n: usize) -> Vec<f64> {
        let phase = |i: usize| std::f64::consts::TAU * i as f64 / n as f64;
        (0..n)
            .map(|i| match self {
                Window::Rectangular => 1.0,
                Window::Hann => 0.5 - 0.5 * phase(i).cos(),
                Window::FlatTop => FLAT_TOP
                    .iter()
                    .enumerate()
                    .map(|(k, &a)| if k % 2 == 0 { a } else { -a } * (k as f64 * phase(i)).cos())
                    .sum(),
                Window::Force { width } => {
                    if (i as f64) < width * n as f64 {
                        1.0
                    } else {
                        0.0
                    }
                }
                Window::Exponential { end } => end.powf(i as f64 / (n.max(2) - 1) as f64),
            })
            .collect()
    }

    /// Σwₙ² over N samples.
    pub fn power(self, n: usize) -> f64 {
        self.samples(n).iter().map(|v| v * v).sum()
    }

    /// σ [1/s] that an exponential window over N samples at f_s adds to
    /// each pole's decay rate: σ = f_s ln(1/end) / (N − 1); 0 otherwise.
    pub fn decay_rate(self, n: usize, fs: f64) -> f64 {
        match self {
            Window::Exponential { end } => fs * (1.0 / end).ln() / (n.max(2) - 1) as f64,
            _ => 0.0,
        }
    }
}

/// How the FRF is estimated from the averaged spectra.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Estimator {
    #[default]
    H1,
    H2,
    Hv,
}

/// The segmentation and windows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// N, samples per segment.
    pub segment: usize,
    /// L < N, samples shared by consecutive segments.
    pub overlap: usize,
    /// The inputs' window.
    pub input_window: Window,
    /// The outputs' window.
    pub output_window: Window,
    pub estimator: Estimator,
    /// Subtract each segment's mean before windowing.
    pub detrend: bool,
}

impl Settings {
    /// K = ⌊(len − N)/(N − L)⌋ + 1 segments of a record of `len` samples
    /// (0 when N > len).
    pub fn segments(&self, len: usize) -> usize {
        if self.segment > len || self.overlap >= self.segment {
            return 0;
        }
        (len - self.segment) / (self.segment - self.overlap) + 1
    }
}

/// Spectra and FRFs at the bins kept.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// k f_s / N [Hz] of the bins kept.
    pub frequency_hz: Vec<f64>,
    /// `frf[input][output][bin]`.
    pub frf: Vec<Vec<Vec<C64>>>,
    /// `coherence[output][bin]`, in [0, 1].
    pub coherence: Vec<Vec<f64>>,
    /// One-sided densities [unit²/Hz], `input_psd[input][bin]`.
    pub input_psd: Vec<Vec<f64>>,
    pub output_psd: Vec<Vec<f64>>,
    /// K, the segments averaged.
    pub averages: usize,
    /// Bins left out: where the inputs' spectral matrix is singular (no
    /// input power, or inputs that move together), or an estimate
    /// divides by zero.
    pub dropped: usize,
}

/// Averaged raw sums per bin: G_xx (p × p, row-major), G_yx (q × p), G_yy (q).
struct Sums {
    p: usize,
    q: usize,
    xx: Vec<C64>,
    yx: Vec<C64>,
    yy: Vec<f64>,
}

/// A Cholesky pivot of the inputs' spectral matrix below this fraction of
/// the matrix's mean trace over the bins makes it singular (a bin with no
/// input power but rounding, such as DC of a detrended record).
const SINGULAR: f64 = 1e-12;

/// The FRFs from `inputs[j][sample]` (forces) to `outputs[i][sample]`
/// (responses), sampled together at `fs` Hz.
pub fn estimate(
    inputs: &[Vec<f64>],
    outputs: &[Vec<f64>],
    fs: f64,
    settings: &Settings,
    deadline: &Deadline,
) -> SolverResult<Estimate> {
    let (p, q) = (inputs.len(), outputs.len());
    let len = inputs.first().map_or(0, Vec::len);
    let k = settings.segments(len);
    if p == 0 || q == 0 || k == 0 {
        return Err(SolverError::invalid(
            "segment",
            Condition::Domain,
            "no whole segment fits in the records",
        ));
    }
    if p > 1 && settings.estimator != Estimator::H1 {
        return Err(SolverError::invalid(
            "estimator",
            Condition::Domain,
            "H2 and Hv are for one input: use H1 with several",
        ));
    }
    let n = settings.segment;
    let sums = accumulate(inputs, outputs, settings, k, deadline)?;
    let (px, py) = (
        settings.input_window.power(n),
        settings.output_window.power(n),
    );
    let density = |power: f64, b: usize| density(n, k, fs, power, b);
    let mut out = Estimate {
        frequency_hz: Vec::new(),
        frf: vec![vec![Vec::new(); q]; p],
        coherence: vec![Vec::new(); q],
        input_psd: vec![Vec::new(); p],
        output_psd: vec![Vec::new(); q],
        averages: k,
        dropped: 0,
    };
    let scale = sums.mean_trace();
    for b in 0..=n / 2 {
        let Some((h, gamma)) = sums.at(b, settings.estimator, scale) else {
            out.dropped += 1;
            continue;
        };
        out.frequency_hz.push(b as f64 * fs / n as f64);
        for (j, row) in out.frf.iter_mut().enumerate() {
            for (i, series) in row.iter_mut().enumerate() {
                series.push(h[(i, j)]);
            }
        }
        for (i, g) in gamma.into_iter().enumerate() {
            out.coherence[i].push(g);
            out.output_psd[i].push(sums.yy[b * q + i] * density(py, b));
        }
        for j in 0..p {
            out.input_psd[j].push(sums.xx[b * p * p + j * p + j].re * density(px, b));
        }
    }
    Ok(out)
}

/// The factor from Σ|X|² over K segments of N samples to a one-sided
/// density at bin b: 2/(K f_s Σwₙ²), 1/(K f_s Σwₙ²) at DC and Nyquist.
fn density(n: usize, k: usize, fs: f64, power: f64, b: usize) -> f64 {
    let edge = b == 0 || (n.is_multiple_of(2) && b == n / 2);
    let one_sided = if edge { 1.0 } else { 2.0 };
    one_sided / (k as f64 * fs * power)
}

/// The one-sided cross-spectral density matrices of `records` at bins
/// 0 … N/2, G[b][i][j] = c_b Σ conj(Xᵢ) Xⱼ (row-major q × q per bin, c_b
/// the [`density`] factor), each record windowed by `settings.input_window`
/// (the outputs' settings are not used), and the segments averaged.
pub fn cross_spectra(
    records: &[Vec<f64>],
    fs: f64,
    settings: &Settings,
    deadline: &Deadline,
) -> SolverResult<Vec<C64>> {
    let len = records.first().map_or(0, Vec::len);
    let k = settings.segments(len);
    if records.is_empty() || k == 0 {
        return Err(SolverError::invalid(
            "segment",
            Condition::Domain,
            "no whole segment fits in the records",
        ));
    }
    let (n, q) = (settings.segment, records.len());
    let mut g = accumulate(records, &[], settings, k, deadline)?.xx;
    let power = settings.input_window.power(n);
    for (b, block) in g.chunks_mut(q * q).enumerate() {
        let c = density(n, k, fs, power, b);
        block.iter_mut().for_each(|v| *v *= c);
    }
    Ok(g)
}

/// Σ over the K segments of the windowed spectra's products, bins 0 … N/2.
fn accumulate(
    inputs: &[Vec<f64>],
    outputs: &[Vec<f64>],
    s: &Settings,
    k: usize,
    deadline: &Deadline,
) -> SolverResult<Sums> {
    let (p, q, n) = (inputs.len(), outputs.len(), s.segment);
    let bins = n / 2 + 1;
    let mut sums = Sums {
        p,
        q,
        xx: vec![C64::new(0.0, 0.0); bins * p * p],
        yx: vec![C64::new(0.0, 0.0); bins * q * p],
        yy: vec![0.0; bins * q],
    };
    let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
    let (wx, wy) = (s.input_window.samples(n), s.output_window.samples(n));
    let mut x = vec![C64::new(0.0, 0.0); p * n];
    let mut y = vec![C64::new(0.0, 0.0); n];
    for seg in 0..k {
        let start = seg * (n - s.overlap);
        for (j, record) in inputs.iter().enumerate() {
            deadline.check()?;
            let buf = &mut x[j * n..(j + 1) * n];
            windowed(&record[start..start + n], &wx, s.detrend, buf);
            fft.process(buf);
            for b in 0..bins {
                for i in 0..=j {
                    // G_xx[i][j] = Σ conj(Xᵢ) Xⱼ, Hermitian
                    let g = x[i * n + b].conj() * x[j * n + b];
                    sums.xx[b * p * p + i * p + j] += g;
                    if i != j {
                        sums.xx[b * p * p + j * p + i] += g.conj();
                    }
                }
            }
        }
        for (i, record) in outputs.iter().enumerate() {
            deadline.check()?;
            windowed(&record[start..start + n], &wy, s.detrend, &mut y);
            fft.process(&mut y);
            for b in 0..bins {
                sums.yy[b * q + i] += y[b].norm_sqr();
                for j in 0..p {
                    sums.yx[(b * q + i) * p + j] += x[j * n + b].conj() * y[b];
                }
            }
        }
    }
    Ok(sums)
}

/// bufₙ = wₙ (xₙ − x̄) (x̄ = 0 without `detrend`).
fn windowed(x: &[f64], w: &[f64], detrend: bool, buf: &mut [C64]) {
    let mean = if detrend {
        x.iter().sum::<f64>() / x.len() as f64
    } else {
        0.0
    };
    for ((b, &v), &w) in buf.iter_mut().zip(x).zip(w) {
        *b = C64::new(w * (v - mean), 0.0);
    }
}

impl Sums {
    /// The mean over the bins of tr G_xx.
    fn mean_trace(&self) -> f64 {
        let p = self.p;
        let bins = self.yy.len() / self.q;
        let total: f64 = (0..bins)
            .flat_map(|b| (0..p).map(move |j| b * p * p + j * p + j))
            .map(|k| self.xx[k].re)
            .sum();
        total / bins as f64
    }

    /// H (q × p) and the coherence per output at bin `b`; `None` where
    /// G_xx is singular (a pivot under [`SINGULAR`] × `scale`) or the
    /// estimator divides by zero.
    fn at(&self, b: usize, estimator: Estimator, scale: f64) -> Option<(DMatrix<C64>, Vec<f64>)> {
        let (p, q) = (self.p, self.q);
        let gxx = DMatrix::from_row_slice(p, p, &self.xx[b * p * p..(b + 1) * p * p]);
        let gyx = DMatrix::from_row_slice(q, p, &self.yx[b * q * p..(b + 1) * q * p]);
        let yy = &self.yy[b * q..(b + 1) * q];
        let chol = gxx.clone().cholesky()?;
        let l = chol.l_dirty();
        if (0..p).any(|j| l[(j, j)].re.powi(2) <= SINGULAR * scale) {
            return None;
        }
        // G_xx hᵢ = gᵢ: the rows of H1 from the columns of G_yxᵀ
        let h1 = chol.solve(&gyx.transpose()).transpose();
        let gamma: Vec<f64> = (0..q)
            .map(|i| {
                let explained: C64 = (0..p).map(|j| h1[(i, j)] * gyx[(i, j)].conj()).sum();
                if yy[i] > 0.0 {
                    (explained.re / yy[i]).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect();
        let h = match estimator {
            Estimator::H1 => h1,
            Estimator::H2 => DMatrix::from_fn(q, 1, |i, _| yy[i] / gyx[(i, 0)].conj()),
            Estimator::Hv => {
                let gx = gxx[(0, 0)].re;
                DMatrix::from_fn(q, 1, |i, _| {
                    let g = gyx[(i, 0)];
                    let root = ((gx - yy[i]).powi(2) + 4.0 * g.norm_sqr()).sqrt();
                    (yy[i] - gx + root) / (2.0 * g.conj())
                })
            }
        };
        h.iter()
            .all(|v| v.re.is_finite() && v.im.is_finite())
            .then_some((h, gamma))
    }
}

#[cfg(test)]
mod tests;
