//! Synthetic measurements with seeded noise, shared by the identification
//! tests (`identify.rs`) and the README's accuracy table (`accuracy.rs`).

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

/// Gaussian samples of standard deviation `sd`, reproducible from `seed`.
pub struct Noise {
    rng: StdRng,
    normal: Normal<f64>,
}

impl Noise {
    pub fn new(seed: u64, sd: f64) -> Self {
        Self {
            rng: StdRng::seed_from_u64(seed),
            normal: Normal::new(0.0, sd.max(0.0)).expect("a valid deviation"),
        }
    }

    pub fn sample(&mut self) -> f64 {
        self.normal.sample(&mut self.rng)
    }
}

/// A free decay x = C + e^{−ζωn t} cos(ωd t) (unit initial amplitude)
/// sampled at `fs` for `periods` undamped periods (or until the envelope is
/// 5% of the start), plus Gaussian noise of `noise` × the initial amplitude.
pub fn decay(wn: f64, zeta: f64, offset: f64, noise: f64, seed: u64) -> (f64, Vec<f64>) {
    let fs = 100.0;
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let duration = (3.0 / (zeta * wn)).min(60.0);
    let n = (duration * fs) as usize;
    let mut rng = Noise::new(seed, noise);
    let x = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            offset + (-zeta * wn * t).exp() * (wd * t).cos() + rng.sample()
        })
        .collect();
    (fs, x)
}

/// |X| k / F of an SDOF system at each ω, times (1 + noise·N(0, 1)).
pub fn amplitude_curve(
    wn: f64,
    zeta: f64,
    static_amplitude: f64,
    w: &[f64],
    noise: f64,
    seed: u64,
) -> Vec<f64> {
    let mut rng = Noise::new(seed, noise);
    w.iter()
        .map(|&w| {
            let r = w / wn;
            static_amplitude / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
                * (1.0 + rng.sample())
        })
        .collect()
}

/// A fixed–free chain of `n` unit masses and unit springs with Rayleigh
/// damping C = αM + βK: its natural frequencies and damping ratios
/// ζᵢ = α/(2ωᵢ) + βωᵢ/2, ascending.
pub fn chain_modes(n: usize, alpha: f64, beta: f64) -> Vec<(f64, f64)> {
    let k = chain_stiffness(n);
    let mut w: Vec<f64> = k.symmetric_eigenvalues().iter().map(|l| l.sqrt()).collect();
    w.sort_by(f64::total_cmp);
    w.into_iter()
        .map(|w| (w, alpha / (2.0 * w) + beta * w / 2.0))
        .collect()
}

fn chain_stiffness(n: usize) -> nalgebra::DMatrix<f64> {
    nalgebra::DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            if i + 1 == n { 1.0 } else { 2.0 }
        } else if i.abs_diff(j) == 1 {
            -1.0
        } else {
            0.0
        }
    })
}

/// Receptance FRFs X_o/F_0 of that chain, force at DOF 0, every DOF
/// measured: `(re, im)` per DOF, each point times (1 + `noise`·(n₁ + i n₂)/√2).
pub fn chain_frf(
    n: usize,
    alpha: f64,
    beta: f64,
    w: &[f64],
    noise: f64,
    seed: u64,
) -> Vec<(Vec<f64>, Vec<f64>)> {
    use nalgebra::{Complex, DMatrix, DVector};
    let k = chain_stiffness(n);
    let mut rng = Noise::new(seed, noise / 2f64.sqrt());
    let mut out = vec![(Vec::with_capacity(w.len()), Vec::with_capacity(w.len())); n];
    for &wk in w {
        let z = DMatrix::from_fn(n, n, |i, j| {
            let kij = k[(i, j)];
            let mij = if i == j { 1.0 } else { 0.0 };
            Complex::new(kij - wk * wk * mij, wk * (alpha * mij + beta * kij))
        });
        let f = DVector::from_fn(n, |i, _| Complex::new(if i == 0 { 1.0 } else { 0.0 }, 0.0));
        let x = z.lu().solve(&f).expect("a damped chain is never singular");
        for (o, xo) in x.iter().enumerate() {
            let e = Complex::new(1.0 + rng.sample(), rng.sample());
            let v = xo * e;
            out[o].0.push(v.re);
            out[o].1.push(v.im);
        }
    }
    out
}
