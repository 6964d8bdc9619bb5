//! Frequency sweeps of many-DOF systems with one O(n³) reduction, then
//! O(n²) or less per frequency; resonances and anti-resonances refined
//! between grid points.
//!
//! [`reduce`] picks the method; each `method` string of an answer is one
//! module:
//!
//! | `method` | module |
//! | --- | --- |
//! | modal superposition | [`modal_superposition`] |
//! | modal coordinates with low-rank damping | [`low_rank_damping`] |
//! | state-space eigendecomposition | [`state_eigen`] |
//! | state-space Hessenberg reduction | [`hessenberg`](mod@hessenberg) |
//!
//! The reduced system ([`Evaluator`]) is then evaluated on the grid
//! ([`grid`]), one output at a time as partial fractions ([`fractions`]),
//! and searched for extrema ([`extrema`](mod@extrema)), which are marked
//! where the response is rounding noise ([`noise_floor`]). The coefficient
//! model shared by the methods is [`terms`]; every complex-mode expansion
//! is checked against the equation it solves before it is used
//! ([`verify`]), and one that fails gives way to [`hessenberg`](mod@hessenberg).
//! Every tolerance these use is a field of [`SweepParams`].

pub mod extrema;
pub mod fractions;
pub mod grid;
pub mod hessenberg;
pub mod low_rank_damping;
pub mod modal_superposition;
pub mod noise_floor;
pub mod params;
pub mod state_eigen;
pub mod terms;
#[cfg(test)]
mod tests;
pub mod verify;

use nalgebra::{DMatrix, DVector};

use super::Model;
use crate::solver::SolverResult;
use crate::solver::linalg::hessenberg::solve_shifted;
use crate::solver::linalg::{self, C64};

pub use extrema::{Extremum, extrema};
pub use fractions::{Fractions, OutputResponse};
pub use grid::{Polar, derivative, evaluate, polar};
pub use hessenberg::reduce_by_hessenberg;
pub use low_rank_damping::LowRank;
pub use params::SweepParams;
pub use terms::{Coefficients, Term};

use hessenberg::{hessenberg, state_and_input};
use modal_superposition::{Modal, modal_expansion};
use state_eigen::{
    general_state_expansion, modal_state_expansion, solves_modal_equation,
    symmetric_state_expansion,
};
use verify::Dynamic;

/// How the sweep evaluates the response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical damping: X = Σᵣ φᵣ (φᵣᵀF) / (ωᵣ² − ω² + iω dᵣ), O(n) per
    /// output and frequency.
    ModalSuperposition,
    /// Non-classical damping of low rank r (a few dashpots): modal
    /// coordinates coupled only through C̃ = ΦᵀCΦ = ŨSŨᵀ, solved per
    /// frequency by the Woodbury identity in O(n r²).
    LowRankDamping,
    /// Non-classical damping with well-conditioned eigenvalues: the complex
    /// modes of the state matrix once, then X = Σₖ Rₖ F / (iω − λₖ), O(n)
    /// per output and frequency (one matrix product for the whole grid).
    StateEigen,
    /// Non-classical damping otherwise (defective or ill-conditioned
    /// eigenvectors): A = Q H Qᵀ once (Laub), then (iωI − H) z = Qᵀb by
    /// Hessenberg elimination, O(n²) per frequency.
    Hessenberg,
}

impl Method {
    /// Name reported to clients.
    pub fn name(self) -> &'static str {
        match self {
            Method::ModalSuperposition => "modal superposition",
            Method::LowRankDamping => "modal coordinates with low-rank damping",
            Method::StateEigen => "state-space eigendecomposition",
            Method::Hessenberg => "state-space Hessenberg reduction",
        }
    }
}

/// A reduced system that gives the displacement response at chosen DOFs.
pub enum Evaluator {
    /// X_o(ω) = Σₖ B_ok zₖ(ω): a real basis (outputs × columns) and
    /// complex coefficients, so a grid costs two real matrix products.
    Expansion {
        method: Method,
        basis: DMatrix<f64>,
        coefficients: Coefficients,
    },
    Hessenberg {
        h: DMatrix<f64>,
        /// Rows of Q for the outputs.
        q_out: DMatrix<f64>,
        /// Qᵀ b with b = [0; M⁻¹F].
        c: Vec<C64>,
        /// Complex modes that passed the check in modal coordinates but not
        /// against the model itself: they locate the extrema, whose
        /// amplitudes this path then computes.
        search: Option<Box<Evaluator>>,
    },
}

/// Reduces the model once for `force` and the `outputs` DOFs: modal
/// coordinates when they decouple (or nearly, [`Method::LowRankDamping`]);
/// otherwise complex modes, of the state form in modal coordinates when
/// M, K are a symmetric definite pair and C is symmetric, else of the
/// physical state matrix; the Hessenberg reduction when an eigenvalue is
/// ill-conditioned.
pub fn reduce(model: &Model, force: &DVector<C64>, outputs: &[usize]) -> SolverResult<Evaluator> {
    let symmetric_damping = || {
        model
            .damping
            .as_ref()
            .is_none_or(|c| linalg::asymmetry(c) <= SweepParams::DEFAULT.symmetric_damping)
    };
    if let Some(modal) = modal_expansion(model, force, outputs)? {
        match modal {
            Modal::Reduced(e) => return Ok(e),
            Modal::Coupled(coupled) if symmetric_damping() => {
                // checked in modal coordinates, then against the model
                // itself: Φ's own rounding shows there; modes that fail
                // still locate the extrema for the exact path
                let search = match modal_state_expansion(&coupled, outputs)? {
                    Some((e, spectral))
                        if solves_modal_equation(&coupled, &spectral)
                            && spectral
                                .mapped(&coupled.phi)
                                .solves(&Dynamic::of(model), force) =>
                    {
                        return Ok(e);
                    }
                    found => found.map(|(e, _)| Box::new(e)),
                };
                let (a, b) = state_and_input(model, force)?;
                let mut exact = hessenberg(&a, &b, outputs);
                if let Evaluator::Hessenberg { search: s, .. } = &mut exact {
                    *s = search;
                }
                return Ok(exact);
            }
            Modal::Coupled(_) => {}
        }
    }
    let (a, b) = state_and_input(model, force)?;
    let found = if model.is_symmetric() && symmetric_damping() {
        symmetric_state_expansion(model, &a, force, outputs)?
    } else {
        general_state_expansion(model, &a, &b, force, outputs)?
    };
    Ok(found.unwrap_or_else(|| hessenberg(&a, &b, outputs)))
}

impl Evaluator {
    /// Which method this is.
    pub fn method(&self) -> Method {
        match self {
            Evaluator::Expansion { method, .. } => *method,
            Evaluator::Hessenberg { .. } => Method::Hessenberg,
        }
    }

    /// Complex displacement amplitudes at the outputs, `None` where the
    /// system is singular (undamped, driven exactly at an excited mode).
    pub fn at(&self, omega: f64) -> Option<Vec<C64>> {
        let (b, z) = self.factors_at(omega)?;
        Some((0..b.nrows()).map(|o| row_times(b, o, &z)).collect())
    }

    /// The displacement amplitude at output `o` alone: O(columns) for an
    /// expansion (O(n r²) low-rank), one O(N²) solve for Hessenberg.
    pub fn at_output(&self, o: usize, omega: f64) -> Option<C64> {
        let (b, z) = self.factors_at(omega)?;
        Some(row_times(b, o, &z))
    }

    /// X = B z(ω): the expansion's basis and coefficients, or the output
    /// rows of Q and (iωI − H)⁻¹Qᵀb.
    fn factors_at(&self, omega: f64) -> Option<(&DMatrix<f64>, Vec<C64>)> {
        match self {
            Evaluator::Expansion {
                basis,
                coefficients,
                ..
            } => Some((basis, coefficients.at(omega)?)),
            Evaluator::Hessenberg { h, q_out, c, .. } => {
                Some((q_out, solve_shifted(h, &[C64::new(0.0, omega)], c).pop()??))
            }
        }
    }
}

/// Σₖ B_ok zₖ.
fn row_times(b: &DMatrix<f64>, o: usize, z: &[C64]) -> C64 {
    z.iter().enumerate().map(|(k, zk)| zk * b[(o, k)]).sum()
}
