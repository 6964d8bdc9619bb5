//! Models: dense matrices or lumped masses and springs, and damping.

use nalgebra::{DMatrix, DVector};

use crate::solver::linalg::{self, asymmetry};
use crate::solver::{SolverError, SolverResult};

/// Relative asymmetry below which a matrix counts as symmetric.
pub const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// A linear model M ẍ + C ẋ + K x = f.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub mass: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    /// `None` when undamped.
    pub damping: Option<DMatrix<f64>>,
    /// How C was built: classical damping keeps the undamped modes.
    pub damping_kind: DampingKind,
}

/// Origin of the damping matrix.
#[derive(Debug, Clone, PartialEq)]
pub enum DampingKind {
    None,
    /// C = αM + βK (classical).
    Rayleigh,
    /// C = MΦ diag(2ζᵢωᵢ) ΦᵀM (classical).
    Modal,
    /// Any other C (dashpots, a dense matrix); classical only if ΦᵀCΦ is
    /// diagonal.
    General,
}

/// A spring (and parallel dashpot) between DOFs `i` and `j`, or from `i` to
/// the ground when `j` is `None`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    pub i: usize,
    pub j: Option<usize>,
    pub stiffness: f64,
    pub damping: f64,
}

/// Assembles a lumped model (5.6.1): M = diag(m); each spring adds k to
/// K_ii, K_jj and −k to K_ij, K_ji (to the ground: k to K_ii only); each
/// dashpot likewise to C.
pub fn assemble(masses: &[f64], springs: &[Spring]) -> Model {
    let n = masses.len();
    let mass = DMatrix::from_diagonal(&DVector::from_column_slice(masses));
    let mut stiffness = DMatrix::zeros(n, n);
    let mut damping = DMatrix::zeros(n, n);
    for s in springs {
        for (mat, v) in [(&mut stiffness, s.stiffness), (&mut damping, s.damping)] {
            mat[(s.i, s.i)] += v;
            if let Some(j) = s.j {
                mat[(j, j)] += v;
                mat[(s.i, j)] -= v;
                mat[(j, s.i)] -= v;
            }
        }
    }
    let any_damping = springs.iter().any(|s| s.damping != 0.0);
    Model {
        mass,
        stiffness,
        damping: any_damping.then_some(damping),
        damping_kind: if any_damping {
            DampingKind::General
        } else {
            DampingKind::None
        },
    }
}

impl Model {
    /// A dense model; a zero damping matrix counts as undamped.
    pub fn dense(
        mass: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        damping: Option<DMatrix<f64>>,
    ) -> Self {
        let damping = damping.filter(|c| c.iter().any(|&v| v != 0.0));
        let kind = if damping.is_some() {
            DampingKind::General
        } else {
            DampingKind::None
        };
        Self {
            mass,
            stiffness,
            damping,
            damping_kind: kind,
        }
    }

    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.mass.nrows()
    }

    /// Whether M and K are both symmetric (to 1e-12 relative).
    pub fn is_symmetric(&self) -> bool {
        asymmetry(&self.mass) <= SYMMETRY_TOLERANCE
            && asymmetry(&self.stiffness) <= SYMMETRY_TOLERANCE
    }

    /// Adds Rayleigh damping C += αM + βK.
    pub fn add_rayleigh(&mut self, alpha: f64, beta: f64) {
        if alpha == 0.0 && beta == 0.0 {
            return;
        }
        let extra = &self.mass * alpha + &self.stiffness * beta;
        let was = self.damping_kind.clone();
        self.damping = Some(match self.damping.take() {
            Some(c) => c + extra,
            None => extra,
        });
        self.damping_kind = match was {
            DampingKind::None | DampingKind::Rayleigh => DampingKind::Rayleigh,
            _ => DampingKind::General,
        };
    }

    /// Adds modal damping: C += MΦ diag(2ζᵢωᵢ) ΦᵀM with the M-orthonormal
    /// undamped modes Φ (so that ΦᵀCΦ = diag(2ζᵢωᵢ)); `zetas` has one ratio
    /// for every mode or a single one for all. Needs a symmetric model with
    /// positive definite M.
    pub fn add_modal_damping(&mut self, zetas: &[f64]) -> SolverResult<()> {
        if !self.is_symmetric() {
            return Err(SolverError::invalid(
                "modal_damping",
                crate::solver::Condition::Domain,
                "modal damping needs symmetric mass and stiffness matrices",
            ));
        }
        let Some((vals, phi)) = linalg::sym_gen_eigen(&self.stiffness, &self.mass)? else {
            return Err(SolverError::invalid(
                "modal_damping",
                crate::solver::Condition::Domain,
                "modal damping needs a positive definite mass matrix",
            ));
        };
        let n = self.dofs();
        let d = DVector::from_fn(n, |i, _| {
            let z = if zetas.len() == 1 { zetas[0] } else { zetas[i] };
            2.0 * z * vals[i].max(0.0).sqrt()
        });
        let mphi = &self.mass * &phi;
        let extra = &mphi * DMatrix::from_diagonal(&d) * mphi.transpose();
        let was = self.damping_kind.clone();
        self.damping = Some(match self.damping.take() {
            Some(c) => c + extra,
            None => extra,
        });
        self.damping_kind = match was {
            DampingKind::None | DampingKind::Modal => DampingKind::Modal,
            _ => DampingKind::General,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lumped_chain_assembles_the_matrices_of_5_6_1() {
        // wall – k1 – m1 – k2 – m2 – k3 – wall
        let (k1, k2, k3) = (2.0, 1.0, 3.0);
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: k1,
                damping: 0.0,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: k2,
                damping: 0.5,
            },
            Spring {
                i: 1,
                j: None,
                stiffness: k3,
                damping: 0.0,
            },
        ];
        let m = assemble(&[1.0, 2.0], &springs);
        assert_eq!(
            m.stiffness,
            DMatrix::from_row_slice(2, 2, &[k1 + k2, -k2, -k2, k2 + k3])
        );
        assert_eq!(
            m.damping.unwrap(),
            DMatrix::from_row_slice(2, 2, &[0.5, -0.5, -0.5, 0.5])
        );
        assert_eq!(m.mass, DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]));
    }

    #[test]
    fn modal_damping_diagonalizes_with_the_requested_ratios() {
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: 1.0,
                damping: 0.0,
            },
            Spring {
                i: 1,
                j: Some(2),
                stiffness: 1.0,
                damping: 0.0,
            },
        ];
        let mut m = assemble(&[1.0, 2.0, 0.5], &springs);
        m.add_modal_damping(&[0.01, 0.02, 0.03]).unwrap();
        let (vals, phi) = linalg::sym_gen_eigen(&m.stiffness, &m.mass)
            .unwrap()
            .unwrap();
        let cm = phi.transpose() * m.damping.as_ref().unwrap() * &phi;
        for i in 0..3 {
            let want = 2.0 * [0.01, 0.02, 0.03][i] * vals[i].sqrt();
            assert!((cm[(i, i)] - want).abs() < 1e-12, "{cm}");
            for j in 0..3 {
                if i != j {
                    assert!(cm[(i, j)].abs() < 1e-12);
                }
            }
        }
        assert_eq!(m.damping_kind, DampingKind::Modal);
    }
}
