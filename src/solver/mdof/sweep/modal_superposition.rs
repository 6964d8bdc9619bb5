//! `"modal superposition"`: classical damping in M-orthonormal modal
//! coordinates, X = Σᵣ φᵣ (φᵣᵀF) / (ωᵣ² − ω² + iω dᵣ), O(n) per output
//! and frequency (5.6.5); it also hands the coupled modal data to the
//! low-rank and state-form paths when the damping is not classical.

use nalgebra::{DMatrix, DVector};

use super::low_rank_damping::{LowRank, low_rank};
use super::params::SweepParams;
use super::terms::Term;
use super::{Coefficients, Evaluator, Method};
use crate::solver::SolverResult;
use crate::solver::linalg::{self, C64};
use crate::solver::mdof::Model;
use crate::solver::mdof::model::DampingKind;

/// Modal coordinates when M, K are symmetric and M positive definite
/// (Φ M-orthonormal, gains g = ΦᵀF): superposition when ΦᵀCΦ is diagonal
/// (no damping, Rayleigh, modal, or proportional dashpots), the low-rank
/// coupling when C touches few DOFs; otherwise the coupled modal data
/// ([`Modal::Coupled`]). `None` when M, K are not a symmetric definite pair.
pub(super) fn modal_expansion(
    model: &Model,
    force: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Option<Modal>> {
    if !model.is_symmetric() {
        return Ok(None);
    }
    let Some((lambda, phi)) = linalg::sym_gen_eigen(&model.stiffness, &model.mass)? else {
        return Ok(None);
    };
    let n = model.dofs();
    let gain: Vec<C64> = (0..n)
        .map(|r| {
            phi.column(r)
                .iter()
                .zip(force.iter())
                .map(|(p, f)| f * *p)
                .sum()
        })
        .collect();
    let basis = DMatrix::from_fn(outputs.len(), n, |o, r| phi[(outputs[o], r)]);
    let (method, coefficients) = match &model.damping {
        None => (
            Method::ModalSuperposition,
            modes(&lambda, vec![0.0; n], &gain),
        ),
        Some(c) => match low_rank(c, &phi) {
            Some((u, s)) => {
                let cm = |i: usize, j: usize| {
                    (0..s.len())
                        .map(|a| s[a] * u[(i, a)] * u[(j, a)])
                        .sum::<f64>()
                };
                let diag: Vec<f64> = (0..n).map(|i| cm(i, i)).collect();
                if off_diagonal_is_negligible(n, &diag, cm) {
                    (Method::ModalSuperposition, modes(&lambda, diag, &gain))
                } else {
                    let l = LowRank {
                        lambda,
                        gain,
                        u,
                        s,
                        modal_damping: diag,
                    };
                    (Method::LowRankDamping, Coefficients::LowRank(l))
                }
            }
            None => {
                let c_phi = linalg::matmul(c, &phi);
                let diag: Vec<f64> = (0..n)
                    .map(|r| phi.column(r).dot(&c_phi.column(r)))
                    .collect();
                if model.damping_kind == DampingKind::General {
                    let full = linalg::matmul(&phi.transpose(), &c_phi);
                    if !off_diagonal_is_negligible(n, &diag, |i, j| full[(i, j)]) {
                        return Ok(Some(Modal::Coupled(Coupled {
                            lambda,
                            phi,
                            gain,
                            d: full,
                        })));
                    }
                }
                (Method::ModalSuperposition, modes(&lambda, diag, &gain))
            }
        },
    };
    Ok(Some(Modal::Reduced(Evaluator::Expansion {
        method,
        basis,
        coefficients,
    })))
}

/// What the undamped modes give: the reduced system, or the modal data of
/// a damping that couples the modes.
pub(super) enum Modal {
    Reduced(Evaluator),
    Coupled(Coupled),
}

/// Undamped eigenvalues ωᵣ², M-orthonormal shapes Φ, gains g = ΦᵀF and
/// D = ΦᵀCΦ with off-diagonal entries that matter.
pub(super) struct Coupled {
    pub(super) lambda: Vec<f64>,
    pub(super) phi: DMatrix<f64>,
    pub(super) gain: Vec<C64>,
    pub(super) d: DMatrix<f64>,
}

/// One [`Term::Mode`] per mode.
fn modes(lambda: &[f64], damping: Vec<f64>, gain: &[C64]) -> Coefficients {
    Coefficients::Terms(
        (0..lambda.len())
            .map(|r| Term::Mode {
                lambda: lambda[r],
                damping: damping[r],
                gain: gain[r],
            })
            .collect(),
    )
}

/// Whether the largest off-diagonal |c̃ᵢⱼ| is below [`classical`](SweepParams::classical)
/// times the largest entry.
pub(crate) fn off_diagonal_is_negligible(
    n: usize,
    diag: &[f64],
    c: impl Fn(usize, usize) -> f64,
) -> bool {
    let mut off = 0.0f64;
    let mut scale = diag.iter().fold(0.0f64, |a, d| a.max(d.abs()));
    for j in 0..n {
        for i in 0..j {
            let v = c(i, j).abs();
            off = off.max(v);
            scale = scale.max(v);
        }
    }
    off <= SweepParams::DEFAULT.classical * scale.max(f64::MIN_POSITIVE)
}
