//! The lowest modes of large lumped models without a dense decomposition:
//! shift-invert thick-restart Lanczos on a sparse Cholesky factorization.

use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};
use nalgebra::DVector;

use super::modal::{self, Normalization};
use super::model::Spring;
use crate::solver::Condition;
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
    /// An upper bound of the largest eigenvalue of M⁻¹K (Gershgorin, M
    /// diagonal): maxᵢ Σⱼ |Kᵢⱼ| / mᵢ. A spring adds k to Kᵢᵢ, and between
    /// two DOFs also k to Kⱼⱼ and |Kᵢⱼ| = k to both rows.
    pub fn eigenvalue_bound(&self) -> f64 {
        let mut rows = vec![0.0; self.masses.len()];
        for s in self.springs {
            match s.j {
                Some(j) => {
                    rows[s.i] += 2.0 * s.stiffness;
                    rows[j] += 2.0 * s.stiffness;
                }
                None => rows[s.i] += s.stiffness,
            }
        }
        rows.iter()
            .zip(self.masses)
            .map(|(r, m)| r / m)
            .fold(0.0, f64::max)
    }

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
        SparseColMat::try_new_from_triplets(n, n, &t).map_err(|_| {
            SolverError::invalid(
                "springs",
                Condition::Domain,
                "the sparse stiffness matrix could not be built",
            )
        })
    }

    /// A shape scaled by `norm` with the sign rule ([`modal::scale_shape`]).
    pub fn normalize(&self, v: DVector<f64>, norm: Normalization) -> DVector<f64> {
        modal::scale_shape(v, |v| self.modal_mass(v), norm)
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

/// The lowest modes, and whether their count is confirmed by inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct LowestModes {
    /// Ascending eigenvalues, M-orthonormal shapes.
    pub modes: Vec<SparseMode>,
    /// Whether K − σM, σ just above the highest eigenvalue returned, has
    /// exactly that many negative pivots (Sylvester's law of inertia): no
    /// eigenvalue below it was missed. `false` when the factorization met a
    /// zero pivot and nothing could be concluded.
    pub count_confirmed: bool,
}

/// The `count` lowest modes of K φ = λ M φ with M = diag(m): thick-restart
/// Lanczos ([`lanczos::largest`]) on y ↦ S (K − σM)⁻¹ S y, S = M^{1/2},
/// whose eigenvalues μ = 1/(λ − σ) make the lowest λ the largest μ; then
/// φ = S⁻¹ y, λ = σ + 1/μ. The shift is σ = 0 when K is positive definite,
/// else a small negative σ (rigid-body modes make K singular). Shapes come
/// back M-orthonormal.
///
/// Lanczos from one start vector finds a second copy of a repeated
/// eigenvalue only through rounding, so the count is then checked by the
/// inertia of K − σM (a Sturm count); any eigenvalue missed below the
/// highest one is found by Lanczos again with the modes found so far
/// deflated, and the check repeated.
///
/// Cost before work: the factor's fill is known from the symbolic
/// factorization (AMD ordering) alone, and a model whose factor would hold
/// more than `max_factor_nonzeros` values is refused before any numeric
/// work (a spring graph can fill a factor quadratically in its DOFs).
pub fn lowest_modes(
    model: &Lumped<'_>,
    count: usize,
    max_factor_nonzeros: usize,
    deadline: &Deadline,
) -> SolverResult<LowestModes> {
    let _clean = crate::solver::linalg::avx::Clean;
    let n = model.masses.len();
    let count = count.min(n);
    deadline.check()?;
    let fill = factor_nonzeros(model)?;
    if fill > max_factor_nonzeros {
        return Err(SolverError::invalid(
            "springs",
            Condition::Cost,
            format!(
                "this spring graph fills the sparse factor with {fill} values, more than the {max_factor_nonzeros} the memory budget allows (--memory-budget-bytes)"
            ),
        ));
    }
    let (llt, shift, scale) = factor(model)?;
    deadline.check()?;
    let mut modes = lanczos_modes(model, &llt, shift, count, &[], deadline)?;
    let mut count_confirmed = false;
    for _ in 0..3 {
        let Some(top) = modes.get(count.saturating_sub(1)).map(|m| m.eigenvalue) else {
            break;
        };
        let sigma = top + 1e-9 * top.abs().max(1e-8 * scale);
        deadline.check()?;
        let Some(below) = eigenvalues_below(model, sigma)? else {
            break;
        };
        // copies of the highest eigenvalue beyond `count` are found too
        let have = modes.iter().filter(|m| m.eigenvalue < sigma).count();
        if below <= have {
            count_confirmed = true;
            break;
        }
        let more = lanczos_modes(model, &llt, shift, below - have, &modes, deadline)?;
        modes.extend(more);
        modes.sort_by(|a, b| a.eigenvalue.total_cmp(&b.eigenvalue));
    }
    modes.truncate(count);
    Ok(LowestModes {
        modes,
        count_confirmed,
    })
}

/// `count` modes by Lanczos on P S (K − σM)⁻¹ S P, with P = I − Y Yᵀ
/// projecting out Y = S Φ of the modes already `found` (M-orthonormal Φ, so
/// Y is orthonormal).
fn lanczos_modes(
    model: &Lumped<'_>,
    llt: &Llt<usize, f64>,
    shift: f64,
    count: usize,
    found: &[SparseMode],
    deadline: &Deadline,
) -> SolverResult<Vec<SparseMode>> {
    let n = model.masses.len();
    let sqrt_m: Vec<f64> = model.masses.iter().map(|m| m.sqrt()).collect();
    let y: Vec<Vec<f64>> = found
        .iter()
        .map(|f| f.shape.iter().zip(&sqrt_m).map(|(p, s)| p * s).collect())
        .collect();
    let project = |x: &mut [f64]| {
        for yj in &y {
            let d: f64 = yj.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
            x.iter_mut().zip(yj).for_each(|(xi, yi)| *xi -= d * yi);
        }
    };
    let apply = |x: &[f64], out: &mut [f64]| {
        out.copy_from_slice(x);
        project(out);
        for (o, si) in out.iter_mut().zip(&sqrt_m) {
            *o *= si;
        }
        llt.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(out, n, 1));
        for (o, si) in out.iter_mut().zip(&sqrt_m) {
            *o *= si;
        }
        project(out);
    };
    // a residual of 1e-10 gives Ritz values to ~1e-20/gap (symmetric)
    let (mu, vecs) = lanczos::largest(n, count.min(n - found.len()), apply, 1e-10, deadline)?;
    let mut modes: Vec<SparseMode> = mu
        .iter()
        .enumerate()
        .filter(|&(_, &mu)| mu > 0.0)
        .map(|(j, &mu)| SparseMode {
            eigenvalue: 1.0 / mu + shift,
            shape: DVector::from_fn(n, |i, _| vecs[j * n + i] / sqrt_m[i]),
        })
        .collect();
    modes.sort_by(|a, b| a.eigenvalue.total_cmp(&b.eigenvalue));
    Ok(modes)
}

/// The number of eigenvalues of K φ = λ M φ below σ: the negative pivots of
/// K − σM = L D Lᵀ (sparse, fill-reducing order, no pivoting), by
/// Sylvester's law of inertia; `None` when σ and its nudges all meet a
/// zero pivot.
fn eigenvalues_below(model: &Lumped<'_>, sigma: f64) -> SolverResult<Option<usize>> {
    // a zero pivot at a "round" shift (K − σM with a zero diagonal) usually
    // goes with a nudge that crosses no eigenvalue
    for nudge in [0.0, 1e-13, -1e-13, 1e-11] {
        if let Some(count) =
            negative_pivots(model, sigma + nudge * sigma.abs().max(f64::MIN_POSITIVE))?
        {
            return Ok(Some(count));
        }
    }
    Ok(None)
}

/// Values of the Cholesky factor of K − σM (the same pattern for every
/// σ), from the symbolic factorization with the AMD ordering.
fn factor_nonzeros(model: &Lumped<'_>) -> SolverResult<usize> {
    use faer::sparse::linalg::cholesky::{SymmetricOrdering, factorize_symbolic_cholesky};
    let a = model.shifted_lower(0.0)?;
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        Default::default(),
    )
    .map_err(|_| {
        SolverError::invalid(
            "springs",
            Condition::Domain,
            "the sparse factorization could not be set up",
        )
    })?;
    Ok(symbolic.len_val())
}

/// The negative pivots of K − σM = L D Lᵀ; `None` at a zero pivot.
fn negative_pivots(model: &Lumped<'_>, sigma: f64) -> SolverResult<Option<usize>> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::SparseColMatRef;
    use faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef;
    use faer::sparse::linalg::cholesky::{
        SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
    };
    let a = model.shifted_lower(sigma)?;
    let built = |_| {
        SolverError::invalid(
            "springs",
            Condition::Domain,
            "the sparse factorization could not be set up",
        )
    };
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        Default::default(),
    )
    .map_err(built)?;
    let mut values = vec![0.0; symbolic.len_val()];
    let scratch = symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default());
    if symbolic
        .factorize_numeric_ldlt(
            &mut values,
            a.as_ref(),
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(scratch)),
            Default::default(),
        )
        .is_err()
    {
        return Ok(None);
    }
    let pivots: Vec<f64> = match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let l = SparseColMatRef::<usize, f64>::new(s.factor(), &values);
            (0..s.nrows())
                .map(|j| {
                    l.row_idx_of_col(j)
                        .zip(l.val_of_col(j))
                        .find(|&(i, _)| i == j)
                        .map_or(0.0, |(_, &d)| d)
                })
                .collect()
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let l = SupernodalLdltRef::<usize, f64>::new(s, &values);
            (0..s.n_supernodes())
                .flat_map(|k| {
                    let block = l.supernode(k).val();
                    (0..block.ncols()).map(move |j| block[(j, j)])
                })
                .collect()
        }
    };
    if pivots.iter().any(|&d| d == 0.0 || !d.is_finite()) {
        return Ok(None);
    }
    Ok(Some(pivots.iter().filter(|&&d| d < 0.0).count()))
}

/// Sparse Cholesky of K − σM, with σ = 0 or, when K is singular, σ = −10⁻⁸
/// max k / min m.
/// Also returns the scale max k / min m.
fn factor(model: &Lumped<'_>) -> SolverResult<(Llt<usize, f64>, f64, f64)> {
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
            Ok(l) => return Ok((l, shift, scale)),
            Err(_) if shift == 0.0 => shift = -1e-8 * scale.max(f64::MIN_POSITIVE),
            Err(_) => {
                return Err(SolverError::invalid(
                    "springs",
                    Condition::Domain,
                    "the stiffness matrix is not positive semi-definite",
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests;
