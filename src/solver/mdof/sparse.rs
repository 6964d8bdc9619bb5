//! The lowest modes of large lumped models without a dense decomposition:
//! shift-invert thick-restart Lanczos on a sparse Cholesky factorization.

use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Side};
use nalgebra::DVector;

use super::model::Spring;
use crate::solver::linalg::{self, lanczos};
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

/// The `count` lowest modes of K φ = λ M φ with M = diag(m): thick-restart
/// Lanczos ([`lanczos::largest`]) on y ↦ S (K − σM)⁻¹ S y, S = M^{1/2},
/// whose eigenvalues μ = 1/(λ − σ) make the lowest λ the largest μ; then
/// φ = S⁻¹ y, λ = σ + 1/μ. The shift is σ = 0 when K is positive definite,
/// else a small negative σ (rigid-body modes make K singular). Shapes come
/// back M-orthonormal.
pub fn lowest_modes(
    model: &Lumped<'_>,
    count: usize,
    deadline: &Deadline,
) -> SolverResult<Vec<SparseMode>> {
    let n = model.masses.len();
    let count = count.min(n);
    deadline.check()?;
    let (llt, shift) = factor(model)?;
    deadline.check()?;
    let sqrt_m: Vec<f64> = model.masses.iter().map(|m| m.sqrt()).collect();
    let apply = |x: &[f64], y: &mut [f64]| {
        for ((yi, xi), si) in y.iter_mut().zip(x).zip(&sqrt_m) {
            *yi = si * xi;
        }
        llt.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(y, n, 1));
        for (yi, si) in y.iter_mut().zip(&sqrt_m) {
            *yi *= si;
        }
    };
    // a residual of 1e-10 gives Ritz values to ~1e-20/gap (symmetric)
    let (mu, vecs) = lanczos::largest(n, count, apply, 1e-10, deadline)?;
    let mut modes: Vec<SparseMode> = mu
        .iter()
        .enumerate()
        .map(|(j, &mu)| SparseMode {
            eigenvalue: 1.0 / mu + shift,
            shape: DVector::from_fn(n, |i, _| vecs[j * n + i] / sqrt_m[i]),
        })
        .collect();
    modes.sort_by(|a, b| a.eigenvalue.total_cmp(&b.eigenvalue));
    Ok(modes)
}

/// Sparse Cholesky of K − σM, with σ = 0 or, when K is singular, σ = −10⁻⁸
/// max k / min m.
fn factor(model: &Lumped<'_>) -> SolverResult<(Llt<usize, f64>, f64)> {
    let scale = model
        .springs
        .iter()
        .map(|s| s.stiffness)
        .fold(0.0, f64::max)
        / model.masses.iter().copied().fold(f64::INFINITY, f64::min);
    let mut shift = 0.0;
    linalg::parallelism(0);
    loop {
        let a = model.shifted_lower(shift)?;
        match a.sp_cholesky(Side::Lower) {
            Ok(l) => return Ok((l, shift)),
            Err(_) if shift == 0.0 => shift = -1e-8 * scale.max(f64::MIN_POSITIVE),
            Err(_) => {
                return Err(SolverError::InvalidInput {
                    parameter: "springs",
                    message: "the stiffness matrix is not positive semi-definite".into(),
                });
            }
        }
    }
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

    #[test]
    fn repeated_eigenvalues_of_two_identical_chains_are_all_found() {
        // two disconnected fixed-fixed chains: every eigenvalue is double
        let n = 300;
        let (mut m, mut s) = chain(n, true);
        let (m2, s2) = chain(n, true);
        m.extend(m2);
        s.extend(s2.into_iter().map(|x| Spring {
            i: x.i + n,
            j: x.j.map(|j| j + n),
            ..x
        }));
        let model = Lumped {
            masses: &m,
            springs: &s,
        };
        let modes = lowest_modes(&model, 5, &Deadline::none()).unwrap();
        let exact = |j: usize| {
            4.0 * (j as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64))
                .sin()
                .powi(2)
        };
        let want = [exact(1), exact(1), exact(2), exact(2), exact(3)];
        for (mode, w) in modes.iter().zip(want) {
            assert!(
                (mode.eigenvalue / w - 1.0).abs() < 1e-9,
                "{:?} vs {want:?}",
                modes.iter().map(|m| m.eigenvalue).collect::<Vec<_>>()
            );
        }
        for a in 0..5 {
            for b in 0..a {
                let dot: f64 = (0..2 * n)
                    .map(|i| m[i] * modes[a].shape[i] * modes[b].shape[i])
                    .sum();
                assert!(dot.abs() < 1e-9, "modes {a}, {b}: φᵀMφ = {dot}");
            }
        }
    }
}
