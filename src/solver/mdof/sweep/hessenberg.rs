//! `"state-space Hessenberg reduction"`: A = Q H Qᵀ once (Laub), then
//! (iωI − H) z = Qᵀb by Hessenberg elimination, O(N²) per frequency; the
//! exact path for any damping, taken when no eigen-expansion is accurate.

use nalgebra::{DMatrix, DVector};

use super::Evaluator;
use super::terms::ZERO;
use crate::solver::SolverResult;
use crate::solver::linalg::{self, C64};
use crate::solver::mdof::Model;
use crate::solver::mdof::state::state_form;

/// The state matrix A and input b = [0; M⁻¹F] (5.6.5).
pub(super) fn state_and_input(
    model: &Model,
    force: &DVector<C64>,
) -> SolverResult<(DMatrix<f64>, DVector<C64>)> {
    let n = model.dofs();
    let sf = state_form(model)?;
    let mf = &sf.m_inv.map(|v| C64::new(v, 0.0)) * force;
    let b = DVector::from_fn(2 * n, |i, _| if i < n { ZERO } else { mf[i - n] });
    Ok((sf.a, b))
}

/// The Hessenberg (Laub) reduction whatever the damping: no eigenvectors,
/// so no conditioning limit; O(N²) per frequency.
pub fn reduce_by_hessenberg(
    model: &Model,
    force: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Evaluator> {
    let (a, b) = state_and_input(model, force)?;
    Ok(hessenberg(&a, &b, outputs))
}

/// A = Q H Qᵀ once, with c = Qᵀb and the output rows of Q.
pub(super) fn hessenberg(a: &DMatrix<f64>, b: &DVector<C64>, outputs: &[usize]) -> Evaluator {
    let dim = a.nrows();
    let hs = linalg::hessenberg::Hessenberg::new(a);
    let parts = DMatrix::from_fn(dim, 2, |i, k| if k == 0 { b[i].re } else { b[i].im });
    let qt_b = hs.q_transpose_times(&parts);
    let c = (0..dim)
        .map(|i| C64::new(qt_b[(i, 0)], qt_b[(i, 1)]))
        .collect();
    let pick = DMatrix::from_fn(
        dim,
        outputs.len(),
        |i, o| {
            if outputs[o] == i { 1.0 } else { 0.0 }
        },
    );
    let q_out = hs.q_transpose_times(&pick).transpose();
    Evaluator::Hessenberg {
        h: hs.h,
        q_out,
        c,
        search: None,
    }
}
