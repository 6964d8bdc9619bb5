//! The response of decoupled modes q̈ᵣ + dᵣ q̇ᵣ + λᵣ qᵣ = gᵣ(t), with
//! g = P u(t) (P: modes × channels), each mode stepped exactly by its own
//! 2 × 2 discretization ([`discretize`] of the mode alone): O(modes ×
//! channels) per step where the state form costs O(states²).

use std::collections::HashMap;

use nalgebra::DMatrix;

use super::input::{Coefficients, Input};
use super::{Plant, Step, Stepper, Trajectory, cached, discretize, sizes, step_key, walk};
use crate::solver::{Deadline, SolverResult};

/// Decoupled modes: q̈ᵣ + dᵣ q̇ᵣ + λᵣ qᵣ = Σⱼ Pᵣⱼ uⱼ(t).
#[derive(Debug, Clone)]
pub struct Modes {
    /// λᵣ = ωᵣ² [rad²/s²].
    pub lambda: Vec<f64>,
    /// dᵣ = 2ζᵣωᵣ [1/s].
    pub damping: Vec<f64>,
    /// P, modes × channels.
    pub participation: DMatrix<f64>,
}

/// One mode's step: Φ (row-major 2 × 2) and the G_w (2 × 1 each; zero
/// when the step has no sinusoid).
#[derive(Clone, Copy)]
struct ModeStep {
    phi: [f64; 4],
    g: [[f64; 2]; 4],
}

impl ModeStep {
    fn of(step: &Step) -> Self {
        let col = |g: &DMatrix<f64>| {
            if g.ncols() == 0 {
                [0.0; 2]
            } else {
                [g[(0, 0)], g[(1, 0)]]
            }
        };
        let p = &step.phi;
        Self {
            phi: [p[(0, 0)], p[(0, 1)], p[(1, 0)], p[(1, 1)]],
            g: [
                col(&step.g[0]),
                col(&step.g[1]),
                col(&step.g[2]),
                col(&step.g[3]),
            ],
        }
    }
}

/// The modal state, stepped mode by mode.
struct Stepped<'a> {
    modes: &'a Modes,
    cache: HashMap<(u64, u64), Vec<ModeStep>>,
    /// [qᵣ, q̇ᵣ] per mode.
    q: Vec<[f64; 2]>,
    /// Scratch: each mode's coefficients (P c_w) of the four parts.
    force: [Vec<f64>; 4],
    states: DMatrix<f64>,
}

impl Stepper for Stepped<'_> {
    fn step(&mut self, h: f64, omega: f64, c: &Coefficients) {
        let modes = self.modes;
        let parts = [&c.constant, &c.slope, &c.sine, &c.cosine];
        let mut used = [false; 4];
        for (w, part) in parts.iter().enumerate() {
            used[w] = part.iter().any(|&v| v != 0.0);
            if used[w] {
                project(&modes.participation, part, &mut self.force[w]);
            }
        }
        let steps = cached(&mut self.cache, (step_key(h), omega.to_bits()), || {
            (0..modes.lambda.len())
                .map(|r| ModeStep::of(&discretize(&mode_plant(modes, r), h, omega)))
                .collect()
        });
        for (r, (q, s)) in self.q.iter_mut().zip(steps).enumerate() {
            let [x, v] = *q;
            let mut next = [s.phi[0] * x + s.phi[1] * v, s.phi[2] * x + s.phi[3] * v];
            for w in (0..4).filter(|&w| used[w]) {
                let f = self.force[w][r];
                next[0] += s.g[w][0] * f;
                next[1] += s.g[w][1] * f;
            }
            *q = next;
        }
    }

    fn kick(&mut self, p: &[f64]) {
        let mut g = vec![0.0; self.q.len()];
        project(&self.modes.participation, p, &mut g);
        for (q, g) in self.q.iter_mut().zip(g) {
            q[1] += g;
        }
    }

    fn store(&mut self, col: usize) {
        let n = self.q.len();
        for (r, q) in self.q.iter().enumerate() {
            self.states[(r, col)] = q[0];
            self.states[(n + r, col)] = q[1];
        }
    }
}

/// out = P c.
fn project(p: &DMatrix<f64>, c: &[f64], out: &mut [f64]) {
    for (r, o) in out.iter_mut().enumerate() {
        *o = c.iter().enumerate().map(|(j, cj)| p[(r, j)] * cj).sum();
    }
}

/// Mode r alone: ẏ = [[0, 1], [−λᵣ, −dᵣ]] y + [0; 1] g.
fn mode_plant(modes: &Modes, r: usize) -> Plant {
    Plant {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -modes.lambda[r], -modes.damping[r]]),
        b: DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
    }
}

/// [`super::respond`] for decoupled modes from q(t₀), q̇(t₀) = `q0`
/// (q then q̇, 2 × modes): the states are [q; q̇] at the outputs.
pub fn respond_modal(
    modes: &Modes,
    input: &Input,
    t0: f64,
    q0: &[f64],
    outputs: &[f64],
    deadline: &Deadline,
) -> SolverResult<Trajectory> {
    let n = modes.lambda.len();
    let m = modes.participation.ncols();
    sizes(2 * n, m, q0.len(), input.channels())?;
    let mut stepped = Stepped {
        modes,
        cache: HashMap::new(),
        q: (0..n).map(|r| [q0[r], q0[n + r]]).collect(),
        force: std::array::from_fn(|_| vec![0.0; n]),
        states: DMatrix::zeros(2 * n, outputs.len()),
    };
    let inputs = walk(&mut stepped, input, t0, outputs, deadline)?;
    Ok(Trajectory {
        states: stepped.states,
        inputs,
    })
}
