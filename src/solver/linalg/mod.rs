//! Dense linear algebra behind small functions, so the library doing the
//! work can change in one place.
//!
//! Matrices are nalgebra's column-major `DMatrix`; decompositions run in faer
//! on zero-copy views of the same storage. nalgebra keeps what faer lacks
//! (the matrix exponential). Parallelism is chosen per call
//! ([`parallelism`]): sequential below [`PARALLEL_FROM`], where on 2 cores
//! it matched or beat 2 threads and concurrency comes from serving requests
//! side by side; 2 threads above it (the symmetric generalized problem at
//! n = 1000 ran 1.27× faster, benches/mdof.rs).

pub mod hessenberg;
pub mod lanczos;

use std::sync::Once;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatMut, MatRef, Par};
use nalgebra::{Complex, DMatrix};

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

fn failed(what: &str) -> SolverError {
    SolverError::InvalidInput {
        parameter: "model",
        message: format!("{what} did not converge"),
    }
}

/// Largest |aᵢⱼ − aⱼᵢ| relative to the largest |aᵢⱼ|: 0 for a symmetric matrix.
pub fn asymmetry(a: &DMatrix<f64>) -> f64 {
    let scale = a.amax();
    if scale == 0.0 {
        return 0.0;
    }
    let n = a.nrows();
    let mut worst = 0.0f64;
    for j in 0..n {
        for i in 0..j {
            worst = worst.max((a[(i, j)] - a[(j, i)]).abs());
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

/// Eigenvalues (ascending) and orthonormal eigenvectors of a symmetric
/// matrix: A = U diag(s) Uᵀ (faer's tridiagonal divide and conquer, lower
/// triangle).
///
/// The Householder tridiagonalisation always runs on one thread: it is
/// bound by memory traffic (one symmetric matrix-vector product per column),
/// and on 2 cores splitting it made the whole decomposition slower (n = 1000:
/// 147 ms with a parallel tridiagonalisation, 128 ms with a sequential one
/// and the divide and conquer and back-transformation on 2 threads).
pub fn sym_eigen(a: &DMatrix<f64>) -> SolverResult<(Vec<f64>, DMatrix<f64>)> {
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
/// (A = M^{-1/2} K M^{-1/2}). `None` when M is not positive definite.
pub fn sym_gen_eigen(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> SolverResult<Option<(Vec<f64>, DMatrix<f64>)>> {
    let n = k.nrows();
    if is_diagonal(m) {
        if m.diagonal().iter().any(|&d| d.is_nan() || d <= 0.0) {
            return Ok(None);
        }
        let s: Vec<f64> = m.diagonal().iter().map(|d| 1.0 / d.sqrt()).collect();
        let a = DMatrix::from_fn(n, n, |i, j| s[i] * k[(i, j)] * s[j]);
        let (vals, mut y) = sym_eigen(&a)?;
        for (i, si) in s.iter().enumerate() {
            for j in 0..n {
                y[(i, j)] *= si;
            }
        }
        return Ok(Some((vals, y)));
    }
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
    let (vals, mut y) = sym_eigen(&a)?;
    solve_upper_triangular_in_place(lv.transpose(), view_mut(&mut y), par);
    Ok(Some((vals, y)))
}

/// Eigenvalues and (unit) eigenvectors of a general real matrix,
/// A V = V diag(λ) (faer: Hessenberg–Schur, then back-substitution).
pub fn eigen(a: &DMatrix<f64>) -> SolverResult<(Vec<C64>, DMatrix<C64>)> {
    parallelism(0);
    let evd = faer::linalg::solvers::Eigen::new_from_real(view(a))
        .map_err(|_| failed("the eigensolver"))?;
    let s = evd.S().column_vector().iter().copied().collect();
    Ok((s, to_dmatrix(evd.U())))
}

/// Solves A X = B by LU with partial pivoting (real).
pub fn solve(a: &DMatrix<f64>, b: &DMatrix<f64>) -> SolverResult<DMatrix<f64>> {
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
    let mut out = DMatrix::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(
        view_mut(&mut out),
        faer::Accum::Replace,
        view(a),
        view(b),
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
mod tests {
    use super::*;

    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let b = DMatrix::from_fn(n, n, |_, _| rnd());
        &b * b.transpose() + DMatrix::identity(n, n) * n as f64 * 0.1
    }

    #[test]
    fn generalized_eigen_satisfies_the_residual_and_orthogonality() {
        for n in [1, 3, 20] {
            let (k, m) = (spd(n, 1), spd(n, 2));
            let (vals, x) = sym_gen_eigen(&k, &m).unwrap().unwrap();
            let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vals.clone()));
            let res = (&k * &x - &m * &x * &lam).norm() / (k.norm() * x.norm());
            assert!(res < 1e-12, "n={n} residual {res}");
            let orth = (x.transpose() * &m * &x - DMatrix::identity(n, n)).norm();
            assert!(orth < 1e-10, "n={n} XᵀMX − I = {orth}");
            assert!(vals.windows(2).all(|w| w[0] <= w[1]));
        }
    }

    #[test]
    fn diagonal_mass_path_agrees_with_the_cholesky_path() {
        let k = spd(6, 3);
        let m = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            1.0, 2.0, 3.0, 0.5, 4.0, 1.5,
        ]));
        let (a, _) = sym_gen_eigen(&k, &m).unwrap().unwrap();
        let mut full = m.clone();
        full[(0, 1)] = 1e-300; // not diagonal any more: the Cholesky path
        full[(1, 0)] = 1e-300;
        let (b, _) = sym_gen_eigen(&k, &full).unwrap().unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-12 * y.abs().max(1.0));
        }
        assert!(sym_gen_eigen(&k, &(-m)).unwrap().is_none());
    }

    #[test]
    fn general_eigen_reconstructs_the_matrix() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -2.0, -0.1, 1.0, 0.5, 0.0, -1.0]);
        let (vals, v) = eigen(&a).unwrap();
        let ac = a.map(|x| C64::new(x, 0.0));
        for (j, l) in vals.iter().enumerate() {
            let col = v.column(j);
            let r = (&ac * col - col * *l).norm();
            assert!(r < 1e-12, "λ={l} residual {r}");
        }
    }

    #[test]
    fn complex_solve_and_expm() {
        let a = DMatrix::from_row_slice(
            2,
            2,
            &[
                C64::new(2.0, 1.0),
                C64::new(0.0, -1.0),
                C64::new(1.0, 0.0),
                C64::new(3.0, 0.0),
            ],
        );
        let b = DMatrix::from_row_slice(2, 1, &[C64::new(1.0, 0.0), C64::new(0.0, 2.0)]);
        let x = solve_complex(&a, &b).unwrap();
        assert!((&a * &x - &b).norm() < 1e-14);
        // e^{[[0, t], [−t, 0]]} is a rotation
        let t: f64 = 0.7;
        let e = expm(&DMatrix::from_row_slice(2, 2, &[0.0, t, -t, 0.0]));
        assert!((e[(0, 0)] - t.cos()).abs() < 1e-14 && (e[(0, 1)] - t.sin()).abs() < 1e-14);
    }
}
