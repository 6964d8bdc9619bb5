//! Random vibration: a stationary input of one-sided power spectral
//! density G(f) (a force spread over the DOFs, or a base acceleration)
//! through a linear model, in the frequency domain.
//!
//! With X(f) the displacement per unit input at the outputs (the FRF of
//! [`crate::solver::mdof::sweep::reduce`]), the response's cross-spectra
//! are S_jk(f) = X_j(f) G(f) X_k(f)*, its variances σ² = ∫ |X|² G df, and
//! velocity and acceleration follow by (2πf)² and (2πf)⁴ (for a base
//! acceleration, the absolute acceleration's FRF is −ω² X + r). The
//! integral is Gauss–Legendre on a grid graded towards every natural
//! frequency ([`quadrature_grid`]), so that peaks as narrow as ζ = 10⁻⁹
//! are resolved.

#[cfg(test)]
mod tests;

use crate::solver::linalg::C64;
use crate::solver::mdof::Model;
use crate::solver::mdof::modal::{Normalization, undamped};
use crate::solver::mdof::sweep::{Evaluator, reduce};
use crate::solver::mdof::transient::Distribution;
use crate::solver::{Condition, Deadline, SolverError, SolverResult, TAU};

/// How G is read between its breakpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight on log-log axes, G = G₀ (f/f₀)^s with s = ln(G₁/G₀)/ln(f₁/f₀)
    /// (a segment with a 0 end is 0).
    LogLog,
    /// Straight on linear axes.
    Linear,
}

/// A one-sided PSD [unit²/Hz] given at increasing frequencies f > 0 [Hz],
/// 0 outside them.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    pub frequency_hz: Vec<f64>,
    pub values: Vec<f64>,
    pub interpolation: Interpolation,
}

impl Psd {
    /// G(f).
    pub fn at(&self, f: f64) -> f64 {
        let x = &self.frequency_hz;
        let (lo, hi) = (x[0], x[x.len() - 1]);
        if !(lo..=hi).contains(&f) {
            return 0.0;
        }
        let j = x.partition_point(|&v| v <= f).clamp(1, x.len() - 1);
        let (f0, f1, g0, g1) = (x[j - 1], x[j], self.values[j - 1], self.values[j]);
        match self.interpolation {
            Interpolation::Linear => g0 + (g1 - g0) * (f - f0) / (f1 - f0),
            Interpolation::LogLog if g0 == 0.0 || g1 == 0.0 => 0.0,
            Interpolation::LogLog => g0 * (f / f0).powf((g1 / g0).ln() / (f1 / f0).ln()),
        }
    }

    /// ∫ G df over the band, each segment in closed form: (G₀ + G₁)(f₁ −
    /// f₀)/2 linear; G₀f₀((f₁/f₀)^{s+1} − 1)/(s + 1) log-log (G₀f₀ ln(f₁/f₀)
    /// at s = −1).
    pub fn mean_square(&self) -> f64 {
        let (x, g) = (&self.frequency_hz, &self.values);
        (1..x.len())
            .map(|j| {
                let (f0, f1, g0, g1) = (x[j - 1], x[j], g[j - 1], g[j]);
                match self.interpolation {
                    Interpolation::Linear => 0.5 * (g0 + g1) * (f1 - f0),
                    Interpolation::LogLog if g0 == 0.0 || g1 == 0.0 => 0.0,
                    Interpolation::LogLog => {
                        let r = f1 / f0;
                        let s1 = (g1 / g0).ln() / r.ln() + 1.0;
                        if s1.abs() < 1e-12 {
                            g0 * f0 * r.ln()
                        } else {
                            g0 * f0 * (r.powf(s1) - 1.0) / s1
                        }
                    }
                }
            })
            .sum()
    }
}

/// The variances of one output DOF's response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variances {
    /// of x [m²] (relative to the base for a base acceleration).
    pub displacement: f64,
    /// of ẋ [m²/s²].
    pub velocity: f64,
    /// of ẍ [m²/s⁴] (relative).
    pub acceleration: f64,
    /// of the absolute acceleration (base acceleration only).
    pub absolute_acceleration: Option<f64>,
}

/// The response: variances per output, and on the requested grid the
/// displacement cross-spectral matrix (outputs × outputs per frequency,
/// S_jk = X_j G X_k*) and the acceleration PSD per output (absolute for a
/// base acceleration).
#[derive(Debug, Clone, PartialEq)]
pub struct RandomResponse {
    pub variances: Vec<Variances>,
    /// `cross[f][j][k]` [m²/Hz].
    pub cross: Vec<Vec<Vec<C64>>>,
    /// `acceleration[j][f]` [(m/s²)²/Hz].
    pub acceleration: Vec<Vec<f64>>,
    /// The nodes of the quadrature.
    pub nodes: usize,
}

/// Nodes of 5-point Gauss–Legendre on [−1, 1] and their weights.
const GAUSS: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// Points of the grid per decade of |f − fᵣ|/fᵣ around each natural
/// frequency, and per decade of f over the band.
const PER_DECADE: usize = 20;
/// The grading's closest approach, |f − fᵣ|/fᵣ.
const CLOSEST: f64 = 1e-10;

/// The quadrature's intervals over [f_lo, f_hi]: the PSD's breakpoints, a
/// log grid over the band, and around each natural frequency fᵣ the points
/// fᵣ(1 ± 10^{k/20}·10⁻¹⁰): every interval near a resonance is narrower
/// than its distance from it, where the integrand is smooth.
pub fn quadrature_grid(psd: &Psd, natural_hz: &[f64]) -> Vec<f64> {
    let x = &psd.frequency_hz;
    let (lo, hi) = (x[0], x[x.len() - 1]);
    let mut grid = x.clone();
    let decades = (hi / lo).log10();
    let n = (decades * PER_DECADE as f64).ceil() as usize;
    grid.extend((1..n).map(|i| lo * (hi / lo).powf(i as f64 / n as f64)));
    let steps = (-(CLOSEST.log10()) as usize) * PER_DECADE;
    for &fr in natural_hz {
        if !(fr > 0.0 && fr.is_finite()) {
            continue;
        }
        grid.push(fr);
        for k in 0..=steps {
            let e = CLOSEST * 10f64.powf(k as f64 / PER_DECADE as f64);
            grid.extend([fr * (1.0 - e), fr * (1.0 + e)]);
        }
    }
    grid.retain(|&f| (lo..=hi).contains(&f));
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    grid
}

/// Nodes the quadrature takes for a PSD of `breakpoints` over `decades`
/// with `modes` natural frequencies (a bound, for the cost check).
pub fn node_bound(breakpoints: usize, decades: f64, modes: usize) -> usize {
    let per_mode = 2 * (-(CLOSEST.log10()) as usize * PER_DECADE + 1) + 1;
    let log = (decades.max(0.0) * PER_DECADE as f64).ceil() as usize;
    GAUSS.len() * (breakpoints + log + modes.saturating_mul(per_mode))
}

/// The response of `model` at `outputs` to the input PSD through
/// `distribution`, with cross-spectra on `grid_hz`. The model must be
/// damped (an undamped one answers a PSD with infinite variance).
pub fn response(
    model: &Model,
    distribution: &Distribution,
    psd: &Psd,
    outputs: &[usize],
    grid_hz: &[f64],
    deadline: &Deadline,
) -> SolverResult<RandomResponse> {
    if model.damping.is_none() {
        return Err(SolverError::invalid(
            "damping",
            Condition::Domain,
            "an undamped model answers a PSD with an infinite variance: give it damping",
        ));
    }
    let force = distribution.load_vector(model).ok_or_else(|| {
        SolverError::invalid(
            "input",
            Condition::Domain,
            "one PSD drives one distribution of the load",
        )
    })?;
    let base = match distribution {
        Distribution::Base(r) => Some(r.as_slice()),
        _ => None,
    };
    let force = force.map(|v| C64::new(v, 0.0));
    let frf = reduce(model, &force, outputs)?;
    let modes = undamped(model, None, Normalization::Mass)?;
    let natural: Vec<f64> = modes
        .modes
        .iter()
        .filter_map(|m| m.omega)
        .map(|w| w / TAU)
        .collect();
    let r_out: Option<Vec<f64>> = base.map(|r| outputs.iter().map(|&j| r[j]).collect());
    let grid = quadrature_grid(psd, &natural);
    let mut sums = vec![[0.0f64; 4]; outputs.len()];
    for (i, w) in grid.windows(2).enumerate() {
        if i % 256 == 0 {
            deadline.check()?;
        }
        let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
        for (node, weight) in GAUSS {
            let f = mid + half * node;
            let g = psd.at(f) * weight * half;
            if g == 0.0 {
                continue;
            }
            let x = at(&frf, f)?;
            let om2 = (TAU * f).powi(2);
            for (j, s) in sums.iter_mut().enumerate() {
                let p = x[j].norm_sqr() * g;
                s[0] += p;
                s[1] += p * om2;
                s[2] += p * om2 * om2;
                if let Some(r) = &r_out {
                    s[3] += (x[j] * (-om2) + r[j]).norm_sqr() * g;
                }
            }
        }
    }
    let variances = sums
        .iter()
        .map(|s| Variances {
            displacement: s[0],
            velocity: s[1],
            acceleration: s[2],
            absolute_acceleration: r_out.as_ref().map(|_| s[3]),
        })
        .collect();
    let mut cross = Vec::with_capacity(grid_hz.len());
    let mut acceleration = crate::solver::empty_series(outputs.len(), grid_hz.len());
    for &f in grid_hz {
        let g = psd.at(f);
        let x = at(&frf, f)?;
        let om2 = (TAU * f).powi(2);
        cross.push(
            x.iter()
                .map(|xj| x.iter().map(|xk| xj * xk.conj() * g).collect())
                .collect(),
        );
        for (j, a) in acceleration.iter_mut().enumerate() {
            let h = match &r_out {
                Some(r) => x[j] * (-om2) + r[j],
                None => x[j] * (-om2),
            };
            a.push(h.norm_sqr() * g);
        }
    }
    let out = RandomResponse {
        variances,
        cross,
        acceleration,
        nodes: grid.len().saturating_sub(1) * GAUSS.len(),
    };
    let finite = out.variances.iter().all(|v| {
        [v.displacement, v.velocity, v.acceleration]
            .into_iter()
            .chain(v.absolute_acceleration)
            .all(f64::is_finite)
    });
    if !finite {
        return Err(SolverError::Overflow {
            quantity: "variance",
        });
    }
    Ok(out)
}

/// Miles' equation: the RMS absolute acceleration of an oscillator of
/// natural frequency fn [Hz] and Q = 1/(2ζ) under a white base acceleration
/// of PSD G, √(π/2 · fn · Q · G). The exact white-noise value is this times
/// √(1 + 4ζ²) (Miles neglects the damper's force on the mass).
pub fn miles(fn_hz: f64, zeta: f64, g: f64) -> f64 {
    (std::f64::consts::FRAC_PI_2 * fn_hz * g / (2.0 * zeta)).sqrt()
}

/// The FRF at f [Hz]; a singular point (a mode without damping) is an
/// unbounded response.
fn at(frf: &Evaluator, f: f64) -> SolverResult<Vec<C64>> {
    frf.at(TAU * f).ok_or(SolverError::Resonance {
        omega_rad_s: TAU * f,
    })
}
