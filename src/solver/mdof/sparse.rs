//! The lowest modes of large lumped models without a dense decomposition:
//! shift-invert Lanczos on a sparse Cholesky factorization.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::SolveCore;
use faer::matrix_free::LinOp;
use faer::matrix_free::eigen::{
    PartialEigenParams, partial_self_adjoint_eigen, partial_self_adjoint_eigen_scratch,
};
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, MatMut, MatRef, Par, Side};
use nalgebra::DVector;

use super::model::Spring;
use crate::solver::{Deadline, SolverError, SolverResult};

/// One mode: λ = ω² and its M-orthonormal shape.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseMode {
    pub eigenvalue: f64,
    pub shape: DVector<f64>,
}

/// The lumped model in sparse form: diag(m) and K from the springs.
pub struct Lumped<'a> {
    pub masses: &'a [f64],
    pub springs: &'a [Spring],
}

impl Lumped<'_> {
    /// K − σM as a sparse matrix (lower triangle only, for Cholesky).
    fn shifted_lower(&self, shift: f64) -> SolverResult<SparseColMat<usize, f64>> {
        let n = self.masses.len();
        let mut t: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(n + 2 * self.springs.len());
        for (i, &m) in self.masses.iter().enumerate() {
            t.push(Triplet {
                row: i,
                col: i,
                val: -shift * m,
            });
        }
        for s in self.springs {
            t.push(Triplet {
                row: s.i,
                col: s.i,
                val: s.stiffness,
            });
            if let Some(j) = s.j {
                t.push(Triplet {
                    row: j,
                    col: j,
                    val: s.stiffness,
                });
                let (lo, hi) = (s.i.min(j), s.i.max(j));
                t.push(Triplet {
                    row: hi,
                    col: lo,
                    val: -s.stiffness,
                });
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).map_err(|_| SolverError::InvalidInput {
            parameter: "springs",
            message: "the sparse stiffness matrix could not be built".into(),
        })
    }

    /// φᵀMφ = Σ mᵢφᵢ².
    pub fn modal_mass(&self, phi: &DVector<f64>) -> f64 {
        self.masses
            .iter()
            .zip(phi.iter())
            .map(|(m, p)| m * p * p)
            .sum()
    }

    /// φᵀKφ = Σ k(φᵢ − φⱼ)² over the springs (kφᵢ² to the ground).
    pub fn modal_stiffness(&self, phi: &DVector<f64>) -> f64 {
        self.springs
            .iter()
            .map(|s| {
                let d = phi[s.i] - s.j.map_or(0.0, |j| phi[j]);
                s.stiffness * d * d
            })
            .sum()
    }

    /// ‖Kφ − λMφ‖ / (‖Kφ‖ + |λ|‖Mφ‖): the relative residual of a mode.
    pub fn residual(&self, lambda: f64, phi: &DVector<f64>) -> f64 {
        let n = self.masses.len();
        let mut kphi = vec![0.0; n];
        for s in self.springs {
            match s.j {
                None => kphi[s.i] += s.stiffness * phi[s.i],
                Some(j) => {
                    let d = s.stiffness * (phi[s.i] - phi[j]);
                    kphi[s.i] += d;
                    kphi[j] -= d;
                }
            }
        }
        let (mut r, mut a, mut b) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let mphi = self.masses[i] * phi[i];
            r += (kphi[i] - lambda * mphi).powi(2);
            a += kphi[i] * kphi[i];
            b += mphi * mphi;
        }
        r.sqrt() / (a.sqrt() + lambda.abs() * b.sqrt()).max(f64::MIN_POSITIVE)
    }
}

/// The operator y ↦ S (K − σM)⁻¹ S y, S = M^{1/2}: symmetric, with
/// eigenvalues μ = 1/(λ − σ), so the lowest λ are its largest μ.
#[derive(Debug)]
struct ShiftInvert {
    llt: Llt<usize, f64>,
    sqrt_m: Vec<f64>,
}

impl LinOp<f64> for ShiftInvert {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.sqrt_m.len()
    }
    fn ncols(&self) -> usize {
        self.sqrt_m.len()
    }
    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _stack: &mut MemStack) {
        let mut out = out;
        for j in 0..rhs.ncols() {
            for i in 0..rhs.nrows() {
                out[(i, j)] = self.sqrt_m[i] * rhs[(i, j)];
            }
        }
        self.llt.solve_in_place_with_conj(Conj::No, out.as_mut());
        for j in 0..out.ncols() {
            for i in 0..out.nrows() {
                out[(i, j)] *= self.sqrt_m[i];
            }
        }
    }
    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        self.apply(out, rhs, par, stack);
    }
}

/// The `count` lowest modes of K φ = λ M φ with M = diag(m). The shift is
/// σ = 0 when K is positive definite, else a small negative σ (rigid-body
/// modes make K singular). Shapes come back M-orthonormal.
pub fn lowest_modes(
    model: &Lumped<'_>,
    count: usize,
    deadline: &Deadline,
) -> SolverResult<Vec<SparseMode>> {
    let n = model.masses.len();
    let count = count.min(n);
    deadline.check()?;
    let scale = model
        .springs
        .iter()
        .map(|s| s.stiffness)
        .fold(0.0, f64::max)
        / model.masses.iter().copied().fold(f64::INFINITY, f64::min);
    let mut shift = 0.0;
    let llt = loop {
        let a = model.shifted_lower(shift)?;
        match a.sp_cholesky(Side::Lower) {
            Ok(l) => break l,
            Err(_) if shift == 0.0 => shift = -1e-8 * scale.max(f64::MIN_POSITIVE),
            Err(_) => {
                return Err(SolverError::InvalidInput {
                    parameter: "springs",
                    message: "the stiffness matrix is not positive semi-definite".into(),
                });
            }
        }
    };
    deadline.check()?;
    let op = ShiftInvert {
        llt,
        sqrt_m: model.masses.iter().map(|m| m.sqrt()).collect(),
    };
    let mut vecs = Mat::<f64>::zeros(n, count);
    let mut vals = vec![0.0; count];
    // a start vector with a component along every mode
    let mut v0 = faer::Col::<f64>::zeros(n);
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    for i in 0..n {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        v0[i] = 0.5 + ((seed >> 11) as f64 / (1u64 << 53) as f64);
    }
    let norm = v0.norm_l2();
    v0 /= norm;
    let params = PartialEigenParams::default();
    let mut mem = MemBuffer::new(partial_self_adjoint_eigen_scratch(
        &op,
        count,
        Par::Seq,
        params,
    ));
    let info = partial_self_adjoint_eigen(
        vecs.as_mut(),
        &mut vals,
        &op,
        v0.as_ref(),
        // a residual of 1e-10 gives Ritz values to ~1e-20/gap (symmetric)
        1e-10,
        Par::Seq,
        MemStack::new(&mut mem),
        params,
    );
    if info.n_converged_eigen < count {
        return Err(SolverError::InvalidInput {
            parameter: "modes",
            message: format!("only {} of {count} modes converged", info.n_converged_eigen),
        });
    }
    let mut modes: Vec<SparseMode> = (0..count)
        .map(|j| {
            let mu = vals[j];
            let shape = DVector::from_fn(n, |i, _| vecs[(i, j)] / op.sqrt_m[i]);
            SparseMode {
                eigenvalue: 1.0 / mu + shift,
                shape,
            }
        })
        .collect();
    modes.sort_by(|a, b| a.eigenvalue.total_cmp(&b.eigenvalue));
    Ok(modes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(n: usize, grounded: bool) -> (Vec<f64>, Vec<Spring>) {
        let masses = vec![1.0; n];
        let mut springs: Vec<Spring> = (0..n - 1)
            .map(|i| Spring {
                i,
                j: Some(i + 1),
                stiffness: 1.0,
                damping: 0.0,
            })
            .collect();
        if grounded {
            springs.push(Spring {
                i: 0,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            });
            springs.push(Spring {
                i: n - 1,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            });
        }
        (masses, springs)
    }

    #[test]
    fn fixed_fixed_chain_matches_the_closed_form() {
        // n equal masses, n + 1 equal springs: λ_j = 4 sin²(jπ / (2(n + 1)))
        let n = 2000;
        let (m, s) = chain(n, true);
        let model = Lumped {
            masses: &m,
            springs: &s,
        };
        let modes = lowest_modes(&model, 6, &Deadline::none()).unwrap();
        for (j, mode) in modes.iter().enumerate() {
            let exact = 4.0
                * ((j + 1) as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64))
                    .sin()
                    .powi(2);
            assert!(
                (mode.eigenvalue / exact - 1.0).abs() < 1e-9,
                "mode {j}: {} vs {exact}",
                mode.eigenvalue
            );
            assert!((model.modal_mass(&mode.shape) - 1.0).abs() < 1e-10);
            assert!(model.residual(mode.eigenvalue, &mode.shape) < 1e-8);
        }
    }

    #[test]
    fn free_free_chain_finds_the_rigid_mode() {
        // λ_j = 4 sin²(jπ / (2n)), j = 0 … (rigid body at 0)
        let n = 500;
        let (m, s) = chain(n, false);
        let model = Lumped {
            masses: &m,
            springs: &s,
        };
        let modes = lowest_modes(&model, 3, &Deadline::none()).unwrap();
        assert!(modes[0].eigenvalue.abs() < 1e-9, "{}", modes[0].eigenvalue);
        for (j, mode) in modes.iter().enumerate().skip(1) {
            let exact = 4.0
                * (j as f64 * std::f64::consts::PI / (2.0 * n as f64))
                    .sin()
                    .powi(2);
            assert!(
                (mode.eigenvalue / exact - 1.0).abs() < 1e-7,
                "mode {j}: {} vs {exact}",
                mode.eigenvalue
            );
        }
    }
}
