//! Where a sweep's response is rounding noise: the cancellation bound
//! |X| < [`noise`](SweepParams::noise) · Σₖ|B_ok zₖ| on the grid, and the extrema that sit on it.

use nalgebra::DMatrix;

use super::Evaluator;
use super::extrema::Extremum;
use super::grid::block_factors;
use super::params::SweepParams;
use crate::solver::linalg::{self, C64};
use crate::solver::{Deadline, SolverResult, modulus};

/// Where each output's grid response is rounding noise: |X_o(ωⱼ)| <
/// [`noise`](SweepParams::noise)·ωⱼᵖ Σₖ|B_ok zₖ(ωⱼ)|, the sums taken for the whole grid as one
/// matrix product |B|·|Z| per block of frequencies ([`block_factors`]: for
/// the Hessenberg path B is Q's output rows and Z the shifted solves, which
/// this pass repeats once, O(N²) per frequency).
pub(super) struct NoiseFloor {
    /// The grid, ascending.
    sorted: Vec<f64>,
    /// `noise`·ωⱼᵖ Σₖ|B_ok zₖ(ωⱼ)| at the j-th frequency of `sorted`.
    floor: DMatrix<f64>,
    /// Whether |X_o(ωⱼ)| is below it.
    noise: DMatrix<bool>,
    /// The position in `sorted` of each grid point.
    rank: Vec<usize>,
}

impl NoiseFloor {
    pub(super) fn of(
        eval: &Evaluator,
        omegas: &[f64],
        responses: &[Vec<Option<C64>>],
        p: i32,
        deadline: &Deadline,
    ) -> SolverResult<NoiseFloor> {
        let mut order: Vec<usize> = (0..omegas.len()).collect();
        order.sort_by(|&a, &b| omegas[a].total_cmp(&omegas[b]));
        let sorted: Vec<f64> = order.iter().map(|&j| omegas[j]).collect();
        let mut floor = DMatrix::<f64>::zeros(responses.len(), sorted.len());
        // in blocks of frequencies, as in `evaluate`, so that |Z| stays small
        const BLOCK: usize = 256;
        let mut b_abs = None;
        for start in (0..sorted.len()).step_by(BLOCK) {
            deadline.check()?;
            let block = &sorted[start..(start + BLOCK).min(sorted.len())];
            let (basis, columns) = block_factors(eval, block);
            let b_abs = b_abs.get_or_insert_with(|| basis.abs());
            let mut z_abs = DMatrix::<f64>::zeros(basis.ncols(), block.len());
            for (j, column) in columns.into_iter().enumerate() {
                match column {
                    Some(z) => z_abs
                        .column_mut(j)
                        .iter_mut()
                        .zip(&z)
                        .for_each(|(a, &zk)| *a = modulus(zk)),
                    None => z_abs.column_mut(j).fill(f64::NAN), // singular: not noise
                }
            }
            let sums = linalg::matmul(b_abs, &z_abs);
            for (j, &w) in block.iter().enumerate() {
                floor
                    .column_mut(start + j)
                    .copy_from(&(sums.column(j) * (SweepParams::DEFAULT.noise * w.powi(p))));
            }
        }
        let noise = DMatrix::from_fn(responses.len(), sorted.len(), |o, j| {
            responses[o][order[j]].is_some_and(|x| modulus(x) < floor[(o, j)])
        });
        let mut rank = vec![0; order.len()];
        for (position, &j) in order.iter().enumerate() {
            rank[j] = position;
        }
        Ok(NoiseFloor {
            sorted,
            floor,
            noise,
            rank,
        })
    }

    /// Whether output `o` is rounding noise at the grid's j-th point.
    pub(super) fn at_grid_point(&self, o: usize, j: usize) -> bool {
        self.noise[(o, self.rank[j])]
    }

    /// Whether an extremum sits on noise: at both neighbouring grid points,
    /// and, for a peak (a notch is small by nature), with an amplitude below
    /// both neighbours' floors. An undamped resonance (infinite) never does.
    pub(super) fn covers(&self, e: &Extremum, peak: bool) -> bool {
        let n = self.sorted.len();
        let Some(amplitude) = e.amplitude else {
            return false;
        };
        if n == 0 {
            return false;
        }
        let k = self.sorted.partition_point(|&w| w < e.omega);
        [k.saturating_sub(1), k.min(n - 1)]
            .iter()
            .all(|&j| self.noise[(e.output, j)] && (!peak || amplitude < self.floor[(e.output, j)]))
    }
}
