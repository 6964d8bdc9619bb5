//! Response and shock spectra: the extremes of single-DOF oscillators on a
//! base that moves with a sampled acceleration a(t), for many natural
//! frequencies ωn and damping ratios ζ < 1.
//!
//! Each oscillator's motion z = x − y relative to the base obeys z̈ +
//! 2ζωn ż + ωn² z = −a(t), and the mass's absolute acceleration is ẍ =
//! −2ζωn ż − ωn² z ([`crate::solver::sdof::transient`]). The record is
//! linear between its samples, and the state steps exactly by its
//! first-order hold ([`crate::solver::response::first_order_hold`]): for ẍ
//! this is the ramp-invariant digital filter of Smallwood (1981) that ISO
//! 18431-4 prescribes. The extremes are taken on the samples while the
//! record lasts (primary) and, in closed form ([`free_extremes`]), over the
//! free vibration after its last sample, where the record is 0 (residual).

#[cfg(test)]
mod tests;

use crate::solver::response::first_order_hold;
use crate::solver::sdof::Sdof;
use crate::solver::sdof::transient::{Support, plant};
use crate::solver::{Deadline, SolverError, SolverResult};

/// The largest and smallest value of a quantity over a stretch of time
/// (both include the rest the oscillator starts from: max ≥ 0 ≥ min).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    pub max: f64,
    pub min: f64,
}

impl Extremes {
    /// max(max, −min).
    pub fn abs_max(&self) -> f64 {
        self.max.max(-self.min)
    }
}

/// The extremes during the record and after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phases {
    pub primary: Extremes,
    pub residual: Extremes,
}

impl Phases {
    /// The largest magnitude at any time (the maximax).
    pub fn maximax(&self) -> f64 {
        self.primary.abs_max().max(self.residual.abs_max())
    }
}

/// One oscillator's extremes: z, ż and ẍ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OscillatorPeaks {
    /// z [m].
    pub displacement: Phases,
    /// ż [m/s].
    pub velocity: Phases,
    /// ẍ, absolute [m/s²].
    pub acceleration: Phases,
}

/// Oscillators stepped together, one per SIMD lane.
const LANES: usize = 4;

/// Oscillator × sample steps between two deadline checks.
const CHECK_STEPS: usize = 1 << 20;

/// An oscillator's set-up (its filter, from the exponential of a 4×4
/// generator whose squarings grow with log₂ ωn·dt) in oscillator × sample
/// steps: the worst case measured by `shock_spectrum_setup` in
/// `benches/sdof.rs` (ωn·dt ≈ 4×10¹⁶), with a margin.
pub const SETUP_STEPS: usize = 8_000;

/// The work of `oscillators` oscillators on `samples` samples, in steps:
/// oscillators × (samples + [`SETUP_STEPS`]), so that a short record on
/// many oscillators is counted by its set-ups.
pub fn work(oscillators: usize, samples: usize) -> usize {
    oscillators.saturating_mul(samples.saturating_add(SETUP_STEPS))
}

/// One lane's step: [z, ż]' = Φ [z, ż] + γ₀ a_k + γ₁ a_{k+1}, and ẍ = c·[z, ż].
#[derive(Debug, Clone, Copy, Default)]
struct Filter {
    phi: [f64; 4],
    g0: [f64; 2],
    g1: [f64; 2],
    c: [f64; 2],
}

impl Filter {
    /// The top 2 × 2 block of the base-acceleration plant's first-order
    /// hold (its support displacement does not feed back into z).
    fn new(o: &Sdof, dt: f64) -> Self {
        let [phi, g0, g1] = first_order_hold(&plant(o, Support::BaseAcceleration), dt);
        let (w, z) = (o.omega_n, o.zeta);
        Self {
            phi: [phi[(0, 0)], phi[(0, 1)], phi[(1, 0)], phi[(1, 1)]],
            g0: [g0[(0, 0)], g0[(1, 0)]],
            g1: [g1[(0, 0)], g1[(1, 0)]],
            c: [-w * w, -2.0 * z * w],
        }
    }
}

/// The extremes of every oscillator under the record `a` (m/s², sampled
/// every `dt` seconds, the oscillators at rest at its first sample); each
/// oscillator must have ζ < 1.
pub fn peaks(
    a: &[f64],
    dt: f64,
    oscillators: &[Sdof],
    deadline: &Deadline,
) -> SolverResult<Vec<OscillatorPeaks>> {
    if let Some(o) = oscillators.iter().find(|o| o.zeta >= 1.0) {
        return Err(SolverError::invalid(
            "damping_ratio",
            crate::solver::Condition::Domain,
            format!(
                "ζ = {} is not below 1: a spectrum's oscillators vibrate",
                o.zeta
            ),
        ));
    }
    let mut out = Vec::with_capacity(oscillators.len());
    let per_check = (CHECK_STEPS / work(LANES, a.len())).max(1);
    for (i, chunk) in oscillators.chunks(LANES).enumerate() {
        if i % per_check == 0 {
            deadline.check()?;
        }
        let mut filters = [Filter::default(); LANES];
        for (f, o) in filters.iter_mut().zip(chunk) {
            *f = Filter::new(o, dt);
        }
        let (primary, end) = march(a, &filters);
        for (l, o) in chunk.iter().enumerate() {
            // f64::max passes a NaN over: the final state shows it
            if !(end[l].iter().all(|x| x.is_finite()) && primary[l][2].abs_max().is_finite()) {
                return Err(SolverError::Overflow {
                    quantity: "spectrum",
                });
            }
            out.push(phases(o, primary[l], end[l]));
        }
    }
    Ok(out)
}

/// Steps every lane through the record: the extremes of z, ż, ẍ on the
/// samples, and each lane's final [z, ż]. The lanes' coefficients are laid
/// out by coefficient, so that one step is the same arithmetic on
/// [f64; LANES] arrays, which the compiler vectorizes.
#[allow(clippy::needless_range_loop)]
fn march(a: &[f64], f: &[Filter; LANES]) -> ([[Extremes; 3]; LANES], [[f64; 2]; LANES]) {
    let lanes = |pick: fn(&Filter) -> f64| -> [f64; LANES] { std::array::from_fn(|l| pick(&f[l])) };
    let (p00, p01, p10, p11) = (
        lanes(|f| f.phi[0]),
        lanes(|f| f.phi[1]),
        lanes(|f| f.phi[2]),
        lanes(|f| f.phi[3]),
    );
    let (g0z, g0v, g1z, g1v) = (
        lanes(|f| f.g0[0]),
        lanes(|f| f.g0[1]),
        lanes(|f| f.g1[0]),
        lanes(|f| f.g1[1]),
    );
    let (cz, cv) = (lanes(|f| f.c[0]), lanes(|f| f.c[1]));
    let (mut z, mut v) = ([0.0; LANES], [0.0; LANES]);
    let (mut hi, mut lo) = ([[0.0f64; LANES]; 3], [[0.0f64; LANES]; 3]);
    for w in a.windows(2) {
        let (u0, u1) = (w[0], w[1]);
        for l in 0..LANES {
            let nz = p00[l] * z[l] + p01[l] * v[l] + g0z[l] * u0 + g1z[l] * u1;
            let nv = p10[l] * z[l] + p11[l] * v[l] + g0v[l] * u0 + g1v[l] * u1;
            let acc = cz[l] * nz + cv[l] * nv;
            (z[l], v[l]) = (nz, nv);
            hi[0][l] = hi[0][l].max(nz);
            lo[0][l] = lo[0][l].min(nz);
            hi[1][l] = hi[1][l].max(nv);
            lo[1][l] = lo[1][l].min(nv);
            hi[2][l] = hi[2][l].max(acc);
            lo[2][l] = lo[2][l].min(acc);
        }
    }
    let primary = std::array::from_fn(|l| {
        std::array::from_fn(|q| Extremes {
            max: hi[q][l],
            min: lo[q][l],
        })
    });
    let end = std::array::from_fn(|l| [z[l], v[l]]);
    (primary, end)
}

/// The primary extremes with the residual ones of the free vibration from
/// the final state [z, ż] (the record 0 after it): z̈ = −ωn² z − 2ζωn ż
/// gives each quantity's value and slope at the end.
fn phases(o: &Sdof, primary: [Extremes; 3], [z, v]: [f64; 2]) -> OscillatorPeaks {
    let (w, zeta) = (o.omega_n, o.zeta);
    let (sigma, wd) = (zeta * w, w * (1.0 - zeta * zeta).sqrt());
    let rel = -w * w * z - 2.0 * sigma * v;
    let acc = rel;
    let jerk = -w * w * v - 2.0 * sigma * rel;
    let phase = |p: Extremes, y: f64, dy: f64| Phases {
        primary: p,
        residual: free_extremes(y, dy, sigma, wd),
    };
    OscillatorPeaks {
        displacement: phase(primary[0], z, v),
        velocity: phase(primary[1], v, rel),
        acceleration: phase(primary[2], acc, jerk),
    }
}

/// The supremum and infimum over t ≥ 0 of y(t) = e^{−σt}(P cos ωd t + Q sin
/// ωd t) with y(0) = y₀, y′(0) = y₁ (P = y₀, Q = (y₁ + σy₀)/ωd), and of its
/// limit 0. Written y = R e^{−σt} cos(ωd t − φ), its stationary points are
/// ωd t_k − φ = kπ − β with β = atan(σ/ωd), where y = (−1)ᵏ R cos β
/// e^{−σt_k}, alternating and shrinking: the first two at t ≥ 0 are the
/// largest of each sign.
pub fn free_extremes(y0: f64, y1: f64, sigma: f64, wd: f64) -> Extremes {
    let (p, q) = (y0, (y1 + sigma * y0) / wd);
    let r = p.hypot(q);
    let mut e = Extremes {
        max: y0.max(0.0),
        min: y0.min(0.0),
    };
    if r == 0.0 {
        return e;
    }
    let (phi, beta) = (q.atan2(p), sigma.atan2(wd));
    let pi = std::f64::consts::PI;
    let k0 = ((beta - phi) / pi).ceil();
    for k in [k0, k0 + 1.0] {
        let t = ((phi - beta + k * pi) / wd).max(0.0);
        let y = r * (wd * t - phi).cos() * (-sigma * t).exp();
        e.max = e.max.max(y);
        e.min = e.min.min(y);
    }
    e
}
