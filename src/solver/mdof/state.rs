//! The first-order (state) form of 5.6.5: y = [x; ẋ], ẏ = A y + b(t),
//! A = [[0, I], [−M⁻¹K, −M⁻¹C]], b = [0; M⁻¹f].

use nalgebra::DMatrix;

use super::Model;
use crate::solver::linalg;
use crate::solver::{SolverError, SolverResult};

/// The state matrix A (2n × 2n) and M⁻¹ (n × n).
pub struct StateForm {
    pub a: DMatrix<f64>,
    pub m_inv: DMatrix<f64>,
}

/// Builds A from M⁻¹K and M⁻¹C (M must be invertible).
pub fn state_form(model: &Model) -> SolverResult<StateForm> {
    let n = model.dofs();
    let m_inv = linalg::solve(&model.mass, &DMatrix::identity(n, n)).map_err(|_| {
        SolverError::Singular {
            what: "the mass matrix",
        }
    })?;
    let mk = &m_inv * &model.stiffness;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    a.view_mut((n, 0), (n, n)).copy_from(&(-mk));
    if let Some(c) = &model.damping {
        a.view_mut((n, n), (n, n)).copy_from(&(-(&m_inv * c)));
    }
    Ok(StateForm { a, m_inv })
}
