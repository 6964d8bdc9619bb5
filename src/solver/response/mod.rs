//! Response of a linear system ẏ = A y + B u(t) to any input built of
//! pieces u(t_a + s) = c₀ + c₁ s + c_s sin Ωs + c_c cos Ωs ([`input`]),
//! exactly on each piece: a sampled record with linear interpolation
//! between samples (the first-order hold), steps, ramps, rectangular,
//! half-sine and haversine pulses, and impulses.
//!
//! Over a piece of length h, y(t_a + h) = Φ y(t_a) + G₁ c₀ + G_s c₁ +
//! G_sin c_s + G_cos c_c with Φ = e^{Ah} and G_w = ∫₀ʰ e^{A(h−σ)} B w(σ) dσ
//! for w = 1, σ, sin Ωσ, cos Ωσ. All come from one matrix exponential of the
//! input's generator appended to A (Van Loan 1978; `scipy.signal.lsim`'s
//! first-order hold is the w = 1, σ part), cached per distinct h.

pub mod input;
pub mod modal;

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector, DVectorView};

use self::input::{Coefficients, Input};
use crate::solver::deadline::CHECK_EVERY;
use crate::solver::linalg;
use crate::solver::{Condition, Deadline, SolverError, SolverResult};

/// ẏ = A y + B u: A is N × N, B is N × m.
#[derive(Debug, Clone)]
pub struct Plant {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
}

/// The states y and the inputs u(t⁺) at the requested instants, as
/// columns.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub states: DMatrix<f64>,
    pub inputs: DMatrix<f64>,
}

/// Matrix exponentials kept at most (distinct steps) before the cache is
/// emptied.
const CACHE: usize = 256;

/// Φ and the G_w of one step h.
struct Step {
    phi: DMatrix<f64>,
    /// G₁, G_σ, G_sin, G_cos (the last two empty when Ω = 0).
    g: [DMatrix<f64>; 4],
}

/// Φ, G₁, G_σ (and G_sin, G_cos when Ω ≠ 0) from e^{Mh}, with M the
/// generator of [y; W₁; W₂; W₃; W₄] (each Wᵢ m × m):
/// ẏ = A y + B W₁ + B W₃, Ẇ₁ = W₂, Ẇ₂ = 0, Ẇ₃ = Ω W₄, Ẇ₄ = −Ω W₃.
/// Started from W₁ = I (others 0), W₁ ≡ I: the block column gives G₁;
/// from W₂ = I, W₁ = σI: G_σ; from W₃ = I, W₃ = cos Ωσ I: G_cos; from
/// W₄ = I, W₃ = sin Ωσ I: G_sin.
fn discretize(plant: &Plant, h: f64, omega: f64) -> Step {
    let (n, m) = (plant.a.nrows(), plant.b.ncols());
    let blocks = if omega == 0.0 { 2 } else { 4 };
    let size = n + blocks * m;
    let mut generator = DMatrix::zeros(size, size);
    generator
        .view_mut((0, 0), (n, n))
        .copy_from(&(&plant.a * h));
    generator
        .view_mut((0, n), (n, m))
        .copy_from(&(&plant.b * h));
    for i in 0..m {
        generator[(n + i, n + m + i)] = h;
    }
    if blocks == 4 {
        generator
            .view_mut((0, n + 2 * m), (n, m))
            .copy_from(&(&plant.b * h));
        for i in 0..m {
            generator[(n + 2 * m + i, n + 3 * m + i)] = omega * h;
            generator[(n + 3 * m + i, n + 2 * m + i)] = -omega * h;
        }
    }
    let e = linalg::expm(&generator);
    let block = |j: usize| e.view((0, n + j * m), (n, m)).into_owned();
    let empty = || DMatrix::zeros(n, 0);
    Step {
        phi: e.view((0, 0), (n, n)).into_owned(),
        g: if blocks == 4 {
            [block(0), block(1), block(3), block(2)]
        } else {
            [block(0), block(1), empty(), empty()]
        },
    }
}

/// The first-order hold of one step h: y_{k+1} = Φ y_k + Γ₀ u_k + Γ₁ u_{k+1}
/// for u linear between u_k and u_{k+1}, with Γ₀ = G₁ − G_σ/h and Γ₁ =
/// G_σ/h (the ramp-invariant discretization: `scipy.signal.cont2discrete`'s
/// `foh`).
pub fn first_order_hold(plant: &Plant, h: f64) -> [DMatrix<f64>; 3] {
    let Step { phi, g } = discretize(plant, h, 0.0);
    let [g1, gs, _, _] = g;
    let ramp = gs / h;
    [phi, g1 - &ramp, ramp]
}

/// The response from y(t₀) = y₀ at every instant of `outputs` (each ≥ t₀,
/// in any order): the walk visits the input's breakpoints and the outputs
/// in time order, one exact step between each two; an impulse p δ(t − t₁)
/// adds B p to the state at t₁ (the output at t₁ is the state after it).
pub fn respond(
    plant: &Plant,
    input: &Input,
    t0: f64,
    y0: &[f64],
    outputs: &[f64],
    deadline: &Deadline,
) -> SolverResult<Trajectory> {
    let (n, m) = (plant.a.nrows(), plant.b.ncols());
    sizes(n, m, y0.len(), input.channels())?;
    let mut dense = Dense {
        plant,
        cache: HashMap::new(),
        y: DVector::from_column_slice(y0),
        next: DVector::zeros(n),
        states: DMatrix::zeros(n, outputs.len()),
    };
    let inputs = walk(&mut dense, input, t0, outputs, deadline)?;
    Ok(Trajectory {
        states: dense.states,
        inputs,
    })
}

/// The sizes of a system of `n` states and `m` inputs against a request's
/// initial state and input channels.
fn sizes(n: usize, m: usize, y0: usize, channels: usize) -> SolverResult<()> {
    if y0 == n && channels == m {
        return Ok(());
    }
    Err(SolverError::invalid(
        "input",
        Condition::Sizes,
        format!("the system has {n} states and {m} inputs, the request {y0} and {channels}"),
    ))
}

/// A system that [`walk`] advances from piece to piece.
trait Stepper {
    /// Advances the state over h on a piece of coefficients `c`, whose
    /// sinusoid has angular frequency Ω (0: none on this piece).
    fn step(&mut self, h: f64, omega: f64, c: &Coefficients);
    /// y += B p (an impulse p δ(t − t₁) at the current instant).
    fn kick(&mut self, p: &[f64]);
    /// Keeps the current state as output `col`.
    fn store(&mut self, col: usize);
}

/// The walk of [`respond`]: visits the input's breakpoints and the
/// `outputs` in time order, one [`Stepper::step`] between each two, and
/// returns u(t⁺) at the outputs (m × outputs).
fn walk(
    system: &mut impl Stepper,
    input: &Input,
    t0: f64,
    outputs: &[f64],
    deadline: &Deadline,
) -> SolverResult<DMatrix<f64>> {
    let m = input.channels();
    if let Some(&early) = outputs.iter().find(|&&t| t < t0) {
        return Err(SolverError::invalid(
            "time",
            Condition::Order,
            format!("the instant {early} s is before the start of the response, {t0} s"),
        ));
    }
    let mut order: Vec<usize> = (0..outputs.len()).collect();
    order.sort_by(|&i, &j| outputs[i].total_cmp(&outputs[j]));
    let last = order.last().map_or(t0, |&i| outputs[i]);
    let mut breaks: Vec<f64> = input
        .breakpoints()
        .into_iter()
        .filter(|&b| b > t0 && b <= last)
        .collect();
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();

    let omega = input.omega();
    let impulse = input.impulse();
    let mut coeffs = Coefficients::zeros(m);
    let (mut cursor, mut value_cursor) = (0, 0);
    let mut t = t0;
    if let Some((at, p)) = impulse
        && at == t0
    {
        system.kick(p);
    }
    let mut inputs = DMatrix::zeros(m, outputs.len());
    let mut u = vec![0.0; m];
    let (mut next_break, mut next_out) = (0, 0);
    let mut steps = 0usize;
    while next_out < order.len() {
        let out_t = outputs[order[next_out]];
        let target = match breaks.get(next_break) {
            Some(&b) if b < out_t => b,
            _ => out_t,
        };
        if target > t {
            steps += 1;
            if steps.is_multiple_of(CHECK_EVERY) {
                deadline.check()?;
            }
            input.piece(t, &mut coeffs, &mut cursor);
            // the sinusoid's generator only where the piece has one: off a
            // pulse, a long step would turn it by a huge angle for nothing
            let om = if coeffs.sine.iter().chain(&coeffs.cosine).any(|&v| v != 0.0) {
                omega
            } else {
                0.0
            };
            system.step(target - t, om, &coeffs);
            t = target;
            if let Some((at, p)) = impulse
                && at == t
            {
                system.kick(p);
            }
        }
        if next_break < breaks.len() && breaks[next_break] <= t {
            next_break += 1;
            continue;
        }
        // every output at this instant
        while next_out < order.len() && outputs[order[next_out]] == t {
            let col = order[next_out];
            system.store(col);
            input.value_at(t, &mut u, &mut value_cursor);
            inputs.column_mut(col).copy_from_slice(&u);
            next_out += 1;
        }
    }
    Ok(inputs)
}

/// Takes the cached value of `key`, computing it on a miss; the cache is
/// emptied when it holds [`CACHE`] entries.
fn cached<V>(cache: &mut HashMap<(u64, u64), V>, key: (u64, u64), make: impl FnOnce() -> V) -> &V {
    if cache.len() >= CACHE && !cache.contains_key(&key) {
        cache.clear();
    }
    cache.entry(key).or_insert_with(make)
}

/// The dense state y of a [`Plant`], stepped by Φ y + Σ G_w c_w.
struct Dense<'a> {
    plant: &'a Plant,
    cache: HashMap<(u64, u64), Step>,
    y: DVector<f64>,
    /// Scratch for the next state.
    next: DVector<f64>,
    states: DMatrix<f64>,
}

impl Stepper for Dense<'_> {
    fn step(&mut self, h: f64, omega: f64, c: &Coefficients) {
        let plant = self.plant;
        let step = cached(&mut self.cache, (step_key(h), omega.to_bits()), || {
            discretize(plant, h, omega)
        });
        advance(step, &self.y, c, &mut self.next);
        std::mem::swap(&mut self.y, &mut self.next);
    }

    fn kick(&mut self, p: &[f64]) {
        let p = DVectorView::from_slice(p, p.len());
        self.y.gemv(1.0, &self.plant.b, &p, 1.0);
    }

    fn store(&mut self, col: usize) {
        self.states.set_column(col, &self.y);
    }
}

/// Low mantissa bits of a step that [`step_key`] drops: steps within 2⁻⁴⁰
/// of each other (relative) share one exponential.
const KEY_DROPS: u32 = 12;

/// The cache key of a step h: h with its last 12 mantissa bits cleared.
/// A record's steps t_{k+1} − t_k differ in their last bits, the rounding
/// of the instants (a record of 10⁶ samples at 10 kHz had thousands of
/// distinct ones, each an exponential); the step that first fills a key
/// serves the others, which differ from it by less than their instants'
/// own rounding.
fn step_key(h: f64) -> u64 {
    h.to_bits() & !((1u64 << KEY_DROPS) - 1)
}

/// next = Φ y + G₁ c₀ + G_σ c₁ (+ G_sin c_s + G_cos c_c), without
/// allocating.
fn advance(step: &Step, y: &DVector<f64>, c: &Coefficients, next: &mut DVector<f64>) {
    next.gemv(1.0, &step.phi, y, 0.0);
    let parts = [&c.constant, &c.slope, &c.sine, &c.cosine];
    for (g, part) in step.g.iter().zip(parts) {
        if g.ncols() == 0 || part.iter().all(|&v| v == 0.0) {
            continue;
        }
        next.gemv(1.0, g, &DVectorView::from_slice(part, part.len()), 1.0);
    }
}

/// The largest and smallest sample of a series and their instants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub max: f64,
    pub max_at: f64,
    pub min: f64,
    pub min_at: f64,
}

/// The extreme samples of `series` on `times` (the first instant of a
/// tie); `None` for no samples.
pub fn peak(times: &[f64], series: &[f64]) -> Option<Peak> {
    let mut it = times.iter().zip(series);
    let (&t, &v) = it.next()?;
    let mut p = Peak {
        max: v,
        max_at: t,
        min: v,
        min_at: t,
    };
    for (&t, &v) in it {
        if v > p.max {
            (p.max, p.max_at) = (v, t);
        }
        if v < p.min {
            (p.min, p.min_at) = (v, t);
        }
    }
    Some(p)
}

#[cfg(test)]
mod tests;
