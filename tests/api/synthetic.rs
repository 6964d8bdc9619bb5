//! Synthetic measurements with seeded noise, shared by the identification
//! tests and `examples/accuracy.rs` (the README's accuracy table).

#![allow(dead_code)]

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
