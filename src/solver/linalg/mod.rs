//! Dense linear algebra behind small functions, so the library doing the
//! work can change in one place.
//!
//! Matrices are nalgebra's column-major `DMatrix`; decompositions run in faer
//! on zero-copy views of the same storage. nalgebra keeps what faer lacks
//! (the matrix exponential). The dense symmetric eigenproblems from
//! n = [`lapack::LAPACK_FROM`] go to LAPACK instead when one is loaded
//! ([`lapack`]: OpenBLAS's is faster than faer there), with faer as the
//! fallback. Parallelism is chosen per call
//! ([`parallelism`]): sequential below [`PARALLEL_FROM`], where
//! concurrency comes from serving requests side by side; every core above
//! it (the measurements behind each threshold: docs/BENCHMARKS.md).

pub mod avx;
pub mod hessenberg;
pub mod jacobi;
pub mod lanczos;
pub mod lapack;
pub mod scratch;

use std::sync::Once;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatMut, MatRef, Par};
use nalgebra::{Complex, DMatrix};

use self::avx::Clean;
use super::{SolverError, SolverResult};

/// Size from which the dense symmetric decompositions use every core.
pub const PARALLEL_FROM: usize = 600;

/// faer's parallelism for an n × n decomposition. Also makes faer's global
/// default (which its high-level solvers read, and which is "all threads"
/// once its rayon feature is on) sequential, once per process.
pub fn parallelism(n: usize) -> Par {
    static SEQUENTIAL_DEFAULT: Once = Once::new();
    SEQUENTIAL_DEFAULT.call_once(|| faer::set_global_parallelism(Par::Seq));
    if n >= PARALLEL_FROM {
        Par::rayon(0)
    } else {
        Par::Seq
    }
}

/// Complex double.
pub type C64 = Complex<f64>;

/// Real eigenvalues (ascending) and eigenvectors as columns.
pub type Eigenpairs = (Vec<f64>, DMatrix<f64>);

/// A faer view of an nalgebra matrix (no copy).
pub fn view<T>(m: &DMatrix<T>) -> MatRef<'_, T> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// A mutable faer view of an nalgebra matrix (no copy).
pub fn view_mut<T>(m: &mut DMatrix<T>) -> MatMut<'_, T> {
    let (r, c) = m.shape();
    MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

/// Copies a faer matrix into an nalgebra one.
pub fn to_dmatrix<T: nalgebra::Scalar + Copy>(m: MatRef<'_, T>) -> DMatrix<T> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn failed(what: &'static str) -> SolverError {
    SolverError::NotConverged { what }
}

/// Largest |aᵢ| (0 for an empty slice): a plain fold, twice as fast as
/// nalgebra's generic `amax` on large matrices.
pub fn amax(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Largest |aᵢⱼ − aⱼᵢ| relative to the largest |aᵢⱼ|: 0 for a symmetric
/// matrix. Compared in 32 × 32 tiles, so that the transposed reads stay in
/// cache.
pub fn asymmetry(a: &DMatrix<f64>) -> f64 {
    const TILE: usize = 32;
    let (n, d) = (a.nrows(), a.as_slice());
    let scale = amax(d);
    if scale == 0.0 {
        return 0.0;
    }
    let mut worst = 0.0f64;
    for jb in (0..n).step_by(TILE) {
        for ib in (0..=jb).step_by(TILE) {
            for j in jb..(jb + TILE).min(n) {
                let column = &d[j * n..(j + 1) * n];
                for i in ib..(ib + TILE).min(j) {
                    worst = worst.max((column[i] - d[i * n + j]).abs());
                }
            }
        }
    }
    worst / scale
}

/// Whether `a` is diagonal.
pub fn is_diagonal(a: &DMatrix<f64>) -> bool {
    a.iter()
        .enumerate()
        .all(|(idx, &v)| v == 0.0 || idx % (a.nrows() + 1) == 0)
}

/// Order up to which [`sym_eigen`] takes [`jacobi::sym_eigen`].
pub const JACOBI_UP_TO: usize = 4;

/// Eigenvalues (ascending) and orthonormal eigenvectors of a symmetric
/// matrix, A = U diag(s) Uᵀ: [`jacobi::sym_eigen`] up to
/// [`JACOBI_UP_TO`], LAPACK's `dsyevd` where [`lapack::for_order`] has
/// one, else (or if it fails) [`faer_sym_eigen`].
pub fn sym_eigen(a: &DMatrix<f64>) -> SolverResult<(Vec<f64>, DMatrix<f64>)> {
    let _clean = Clean;
    if a.nrows() <= JACOBI_UP_TO {
        return jacobi::sym_eigen(a);
    }
    if let Some(found) = lapack::for_order(a.nrows()).and_then(|l| l.sym_eigen(a).ok()) {
        return Ok(found);
    }
    faer_sym_eigen(a)
}

/// [`sym_eigen`] by faer's tridiagonal divide and conquer (lower triangle).
///
/// The Householder tridiagonalisation always runs on one thread: it is
/// bound by memory traffic (one symmetric matrix-vector product per
/// column), and splitting it made the whole decomposition slower
/// (docs/BENCHMARKS.md, "Measurements behind the code").
pub fn faer_sym_eigen(a: &DMatrix<f64>) -> SolverResult<(Vec<f64>, DMatrix<f64>)> {
    let _clean = Clean;
    use faer::linalg::evd::{
        ComputeEigenvectors, SelfAdjointEvdParams, self_adjoint_evd, self_adjoint_evd_scratch,
    };
    let n = a.nrows();
    let par = parallelism(n);
    let mut params: SelfAdjointEvdParams = faer::Auto::<f64>::auto();
    params.tridiag.par_threshold = usize::MAX;
    let mut u = DMatrix::zeros(n, n);
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let scratch = self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, par, params.into());
    self_adjoint_evd(
        view(a),
        s.as_mut(),
        Some(view_mut(&mut u)),
        par,
        MemStack::new(&mut MemBuffer::new(scratch)),
        params.into(),
    )
    .map_err(|_| failed("the symmetric eigensolver"))?;
    Ok((s.column_vector().iter().copied().collect(), u))
}

/// Cholesky factor L (lower) of a symmetric positive definite matrix,
/// M = L Lᵀ; `None` when M is not positive definite.
pub fn cholesky(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let _clean = Clean;
    use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
    let n = m.nrows();
    let par = parallelism(n);
    let mut l = m.clone();
    let scratch = cholesky_in_place_scratch::<f64>(n, par, Default::default());
    cholesky_in_place(
        view_mut(&mut l),
        Default::default(),
        par,
        MemStack::new(&mut MemBuffer::new(scratch)),
        Default::default(),
    )
    .ok()?;
    for j in 1..n {
        for i in 0..j {
            l[(i, j)] = 0.0;
        }
    }
    Some(l)
}

/// Symmetric-definite generalized eigenproblem K x = λ M x by Cholesky
/// reduction: M = L Lᵀ, A = L⁻¹ K L⁻ᵀ = Y Λ Yᵀ, X = L⁻ᵀ Y, so that
/// XᵀMX = I and XᵀKX = Λ (ascending). A diagonal M is scaled directly
/// (A = M^{-1/2} K M^{-1/2}, then [`sym_eigen`]); a full one goes to
/// LAPACK's `dsygvd` where [`lapack::for_order`] has one, else (or if it
/// does not converge) to [`faer_sym_gen_eigen`]. `None` when M is not
/// positive definite.
pub fn sym_gen_eigen(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> SolverResult<Option<(Vec<f64>, DMatrix<f64>)>> {
    let _clean = Clean;
    if is_diagonal(m) {
        return scaled_by_diagonal_mass(k, m, sym_eigen);
    }
    if let Some(l) = lapack::for_order(k.nrows()) {
        match l.sym_gen_eigen(k, m) {
            Ok(found) => return Ok(Some(found)),
            Err(lapack::Failure::NotPositiveDefinite) => return Ok(None),
            Err(_) => {}
        }
    }
    faer_sym_gen_eigen(k, m)
}

/// [`sym_gen_eigen`] by faer alone: the Cholesky reduction with two
/// triangular solves, or the scaling of a diagonal M.
pub fn faer_sym_gen_eigen(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> SolverResult<Option<(Vec<f64>, DMatrix<f64>)>> {
    let _clean = Clean;
    if is_diagonal(m) {
        return scaled_by_diagonal_mass(k, m, faer_sym_eigen);
    }
    let n = k.nrows();
    let Some(l) = cholesky(m) else {
        return Ok(None);
    };
    let lv = view(&l);
    let par = parallelism(n);
    // W = L⁻¹ K, then A = L⁻¹ Wᵀ = L⁻¹ K L⁻ᵀ
    let mut w = k.clone();
    solve_lower_triangular_in_place(lv, view_mut(&mut w), par);
    let mut a = w.transpose();
    solve_lower_triangular_in_place(lv, view_mut(&mut a), par);
    let (vals, mut y) = faer_sym_eigen(&a)?;
    solve_upper_triangular_in_place(lv.transpose(), view_mut(&mut y), par);
    Ok(Some((vals, y)))
}

/// Diagonal M = S⁻²: A = S K S = Y Λ Yᵀ by `eig`, X = S Y.
fn scaled_by_diagonal_mass(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    eig: fn(&DMatrix<f64>) -> SolverResult<Eigenpairs>,
) -> SolverResult<Option<(Vec<f64>, DMatrix<f64>)>> {
    let n = k.nrows();
    if m.diagonal().iter().any(|&d| d.is_nan() || d <= 0.0) {
        return Ok(None);
    }
    let s: Vec<f64> = m.diagonal().iter().map(|d| 1.0 / d.sqrt()).collect();
    let a = DMatrix::from_fn(n, n, |i, j| s[i] * k[(i, j)] * s[j]);
    let (vals, mut y) = eig(&a)?;
    for (i, si) in s.iter().enumerate() {
        for j in 0..n {
            y[(i, j)] *= si;
        }
    }
    Ok(Some((vals, y)))
}

/// Eigenvalues and eigenvectors of a general real matrix,
/// A V = V diag(λ) (faer: Hessenberg–Schur, then back-substitution), with
/// the multishift QR's shift count and deflation window of
/// [`shift_count`]. A conjugate pair comes out as adjacent columns v, v̄.
pub fn eigen(a: &DMatrix<f64>) -> SolverResult<(Vec<C64>, DMatrix<C64>)> {
    let _clean = Clean;
    use faer::linalg::evd::{ComputeEigenvectors, EvdParams, evd_real, evd_scratch};
    parallelism(0);
    let n = a.nrows();
    let mut params: EvdParams = faer::Auto::<f64>::auto();
    if SHIFTS_TUNED.contains(&n) {
        params.schur.recommended_shift_count = shift_count;
        params.schur.recommended_deflation_window = deflation_window;
    }
    let (mut re, mut im) = (
        faer::diag::Diag::<f64>::zeros(n),
        faer::diag::Diag::<f64>::zeros(n),
    );
    let mut packed = DMatrix::<f64>::zeros(n, n);
    let scratch = evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        Par::Seq,
        params.into(),
    );
    evd_real(
        view(a),
        re.as_mut(),
        im.as_mut(),
        None,
        Some(view_mut(&mut packed)),
        Par::Seq,
        MemStack::new(&mut MemBuffer::new(scratch)),
        params.into(),
    )
    .map_err(|_| failed("the eigensolver"))?;
    let (re, im) = (re.column_vector(), im.column_vector());
    let mut lambda = vec![C64::new(0.0, 0.0); n];
    let mut v = DMatrix::<C64>::zeros(n, n);
    let mut k = 0;
    while k < n {
        lambda[k] = C64::new(re[k], im[k]);
        if im[k] == 0.0 || k + 1 == n {
            v.column_mut(k)
                .iter_mut()
                .zip(packed.column(k).iter())
                .for_each(|(x, &r)| *x = C64::new(r, 0.0));
            k += 1;
        } else {
            // a pair λ, λ̄ is packed as the columns (Re v, Im v)
            lambda[k + 1] = lambda[k].conj();
            for i in 0..n {
                let (r, s) = (packed[(i, k)], packed[(i, k + 1)]);
                v[(i, k)] = C64::new(r, s);
                v[(i, k + 1)] = C64::new(r, -s);
            }
            k += 2;
        }
    }
    Ok((lambda, v))
}

/// Orders for which [`eigen`] sets its own shift count: faer's defaults
/// elsewhere.
const SHIFTS_TUNED: std::ops::RangeInclusive<usize> = 150..=1000;

/// Shifts per multishift QR sweep: max(12, N/25) rounded down to even
/// from N = 150, faer's defaults below (the deflation window's own QR).
/// faer's default from 150 is 32 shifts, 64 from N = 590, with a window of
/// N/log₂N; why fewer: docs/BENCHMARKS.md, "Measurements behind the code".
extern "C" fn shift_count(n: usize, _active: usize) -> usize {
    match n {
        0..30 => 2,
        30..60 => 4,
        60..150 => 12,
        _ => ((n / 25) & !1).max(12),
    }
}

/// The aggressive-early-deflation window: twice [`shift_count`] from
/// N = 150, faer's defaults below.
extern "C" fn deflation_window(n: usize, active: usize) -> usize {
    match n {
        0..30 => 2,
        30..60 => 4,
        60..150 => 10,
        _ => 2 * shift_count(n, active),
    }
}

/// Solves A X = B by LU with partial pivoting (real).
pub fn solve(a: &DMatrix<f64>, b: &DMatrix<f64>) -> SolverResult<DMatrix<f64>> {
    let _clean = Clean;
    use faer::linalg::solvers::Solve;
    parallelism(0);
    let lu = view(a).partial_piv_lu();
    let x: Mat<f64> = lu.solve(view(b));
    let x = to_dmatrix(x.as_ref());
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(SolverError::Singular { what: "the matrix" })
    }
}

/// Solves A X = B by LU with partial pivoting (complex).
pub fn solve_complex(a: &DMatrix<C64>, b: &DMatrix<C64>) -> SolverResult<DMatrix<C64>> {
    let _clean = Clean;
    use faer::linalg::solvers::Solve;
    parallelism(0);
    let lu = view(a).partial_piv_lu();
    let x: Mat<C64> = lu.solve(view(b));
    let x = to_dmatrix(x.as_ref());
    if x.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
        Ok(x)
    } else {
        Err(SolverError::Singular {
            what: "the dynamic stiffness",
        })
    }
}

/// A·B (real), by faer's sequential matrix product.
pub fn matmul(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    product(view(a), view(b))
}

/// A·B of faer views (transposed or sub-matrices, without copies).
pub fn product(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> DMatrix<f64> {
    let _clean = Clean;
    let mut out = DMatrix::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(
        view_mut(&mut out),
        faer::Accum::Replace,
        a,
        b,
        1.0,
        Par::Seq,
    );
    out
}

/// e^{A} by nalgebra's scaling-and-squaring Padé approximant.
pub fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
    a.exp()
}

#[cfg(test)]
mod tests;
