//! The response on the whole grid, as two real matrix products per block
//! of frequencies.

use nalgebra::DMatrix;

use super::Evaluator;
use crate::solver::linalg::hessenberg::solve_shifted;
use crate::solver::linalg::{self, C64};
use crate::solver::{Deadline, SolverResult, lag_phase, modulus};

/// Multiplies a displacement response by (iω)ᵖ: velocity (p = 1) or
/// acceleration (p = 2).
pub fn derivative(x: C64, omega: f64, p: i32) -> C64 {
    x * C64::new(0.0, omega).powi(p)
}

/// X = B·Z for a block of frequencies: the expansion's basis and
/// coefficients zₖ(ωⱼ), or the output rows of Q and
/// (iωⱼI − H)⁻¹Qᵀb (one O(N²) solve each); `None` where singular.
pub(super) fn block_factors<'a>(
    eval: &'a Evaluator,
    chunk: &[f64],
) -> (&'a DMatrix<f64>, Vec<Option<Vec<C64>>>) {
    match eval {
        Evaluator::Expansion {
            basis,
            coefficients,
            ..
        } => (basis, chunk.iter().map(|&w| coefficients.at(w)).collect()),
        Evaluator::Hessenberg { h, q_out, c, .. } => {
            let shifts: Vec<C64> = chunk.iter().map(|&w| C64::new(0.0, w)).collect();
            (q_out, solve_shifted(h, &shifts, c))
        }
    }
}

/// The responses `[output][frequency]` on a grid, as two real matrix
/// products per block of frequencies: X = B·(Z_re + iZ_im), with B the
/// expansion's basis and Z_kj = zₖ(ω_j), or B the output rows of Q and
/// Z_j = (iω_jI − H)⁻¹Qᵀb (Hessenberg, one O(N²) solve per frequency).
pub fn evaluate(
    eval: &Evaluator,
    omegas: &[f64],
    outputs: usize,
    p: i32,
    deadline: &Deadline,
) -> SolverResult<Vec<Vec<Option<C64>>>> {
    let mut out = crate::solver::empty_series(outputs, omegas.len());
    const BLOCK: usize = 256;
    for chunk in omegas.chunks(BLOCK) {
        deadline.check()?;
        let (basis, columns) = block_factors(eval, chunk);
        let rows = basis.ncols();
        let mut z_re = DMatrix::<f64>::zeros(rows, chunk.len());
        let mut z_im = DMatrix::<f64>::zeros(rows, chunk.len());
        for (j, z) in columns.iter().enumerate() {
            for (k, c) in z.iter().flatten().enumerate() {
                (z_re[(k, j)], z_im[(k, j)]) = (c.re, c.im);
            }
        }
        let (x_re, x_im) = (linalg::matmul(basis, &z_re), linalg::matmul(basis, &z_im));
        for (j, &w) in chunk.iter().enumerate() {
            for (o, series) in out.iter_mut().enumerate() {
                let x = C64::new(x_re[(o, j)], x_im[(o, j)]);
                series.push(columns[j].is_some().then(|| derivative(x, w, p)));
            }
        }
    }
    Ok(out)
}

/// One output's response in polar form: |X| ([`modulus`]) and the lag
/// phase arg X ([`lag_phase`]); `None` where the system is singular.
#[derive(Debug, Clone, PartialEq)]
pub struct Polar {
    pub amplitude: Vec<Option<f64>>,
    pub phase: Vec<Option<f64>>,
}

/// Responses of at least this many values in all are put in polar form on
/// every CPU; below it, a thread's start costs more than it saves.
pub const POLAR_THREADS_FROM: usize = 16_384;

/// Every output's [`Polar`] form, output by output, on every CPU
/// ([`each_output`](super::extrema::each_output)) from
/// [`POLAR_THREADS_FROM`] values: the phases' atan2 is most of the time.
pub fn polar(responses: &[Vec<Option<C64>>]) -> SolverResult<Vec<Polar>> {
    let one = |series: &Vec<Option<C64>>| Polar {
        amplitude: series.iter().map(|x| x.map(modulus)).collect(),
        phase: series.iter().map(|x| x.map(lag_phase)).collect(),
    };
    let values: usize = responses.iter().map(Vec::len).sum();
    if values < POLAR_THREADS_FROM {
        return Ok(responses.iter().map(one).collect());
    }
    super::extrema::each_output(responses.len(), |o| Ok(one(&responses[o])))
}
