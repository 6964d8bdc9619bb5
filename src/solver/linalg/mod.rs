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

pub mod hessenberg;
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
/// cache (n = 1000: 2.4 ms, against 4 ms row by row with nalgebra's `amax`).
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

/// Eigenvalues (ascending) and orthonormal eigenvectors of a symmetric
/// matrix, A = U diag(s) Uᵀ: LAPACK's `dsyevd` where [`lapack::for_order`]
/// has one, else (or if it fails) [`faer_sym_eigen`].
pub fn sym_eigen(a: &DMatrix<f64>) -> SolverResult<(Vec<f64>, DMatrix<f64>)> {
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
/// (A = M^{-1/2} K M^{-1/2}, then [`sym_eigen`]); a full one goes to
/// LAPACK's `dsygvd` where [`lapack::for_order`] has one, else (or if it
/// does not converge) to [`faer_sym_gen_eigen`]. `None` when M is not
/// positive definite.
pub fn sym_gen_eigen(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> SolverResult<Option<(Vec<f64>, DMatrix<f64>)>> {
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
            let (res, orth) = residual_and_orthogonality(&k, &m, &vals, &x);
            assert!(res < 1e-12, "n={n} residual {res}");
            assert!(orth < 1e-10, "n={n} XᵀMX − I = {orth}");
            assert!(vals.windows(2).all(|w| w[0] <= w[1]));
        }
    }

    /// The server calls LAPACK from several workers at once.
    #[test]
    fn lapack_calls_from_several_threads_agree() {
        let Some(l) = lapack::get() else {
            return; // `lapack_agrees_with_faer` says why
        };
        let n = lapack::LAPACK_FROM;
        let (k, m) = (spd(n, 8), spd(n, 9));
        let (alone, _) = l.sym_gen_eigen(&k, &m).unwrap();
        let together: Vec<Vec<f64>> = std::thread::scope(|s| {
            let calls: Vec<_> = (0..4)
                .map(|_| s.spawn(|| l.sym_gen_eigen(&k, &m).unwrap().0))
                .collect();
            calls.into_iter().map(|c| c.join().unwrap()).collect()
        });
        let top = alone[n - 1].abs();
        for vals in together {
            for (a, b) in vals.iter().zip(&alone) {
                assert!((a - b).abs() <= 1e-12 * top, "{a} vs {b} alone");
            }
        }
    }

    #[test]
    fn asymmetry_finds_one_perturbed_entry_in_any_tile() {
        let n = 70; // tiles of 32: 0..32, 32..64, 64..70
        let a = spd(n, 6);
        assert_eq!(asymmetry(&a), 0.0);
        for (i, j) in [(0, 1), (5, 66), (40, 33), (69, 68), (64, 2)] {
            let mut b = a.clone();
            b[(i, j)] += 1e-3;
            let expect = 1e-3 / amax(b.as_slice());
            let got = asymmetry(&b);
            assert!(
                (got - expect).abs() <= 1e-12 * expect,
                "({i}, {j}): {got} vs {expect}"
            );
        }
        assert_eq!(asymmetry(&DMatrix::zeros(3, 3)), 0.0);
    }

    /// ‖KX − MXΛ‖ / (‖K‖‖X‖) and ‖XᵀMX − I‖.
    fn residual_and_orthogonality(
        k: &DMatrix<f64>,
        m: &DMatrix<f64>,
        vals: &[f64],
        x: &DMatrix<f64>,
    ) -> (f64, f64) {
        let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(vals));
        let res = (k * x - m * x * &lam).norm() / (k.norm() * x.norm());
        let orth = (x.transpose() * m * x - DMatrix::identity(k.nrows(), k.nrows())).norm();
        (res, orth)
    }

    /// LAPACK, where one is loaded, against faer on the same problems.
    /// `VIBRATION_REQUIRE_LAPACK=1` (set by scripts/test, which installs
    /// OpenBLAS) makes a missing library a failure, not a skipped check.
    #[test]
    fn lapack_agrees_with_faer() {
        let Some(l) = lapack::get() else {
            assert!(
                std::env::var_os("VIBRATION_REQUIRE_LAPACK").is_none(),
                "VIBRATION_REQUIRE_LAPACK is set, but no LAPACK was loaded"
            );
            eprintln!("no LAPACK loaded: the faer path alone is tested");
            return;
        };
        let n = lapack::LAPACK_FROM + 21;
        let (k, m) = (spd(n, 4), spd(n, 5));
        let (lv, lx) = l.sym_gen_eigen(&k, &m).unwrap();
        let (fv, fx) = faer_sym_gen_eigen(&k, &m).unwrap().unwrap();
        for (name, vals, x) in [("dsygvd", &lv, &lx), ("faer", &fv, &fx)] {
            let (res, orth) = residual_and_orthogonality(&k, &m, vals, x);
            assert!(
                res < 1e-12 && orth < 1e-10,
                "{name}: residual {res}, XᵀMX − I {orth}"
            );
        }
        let top = fv[n - 1].abs();
        for (j, (a, b)) in lv.iter().zip(&fv).enumerate() {
            assert!((a - b).abs() <= 1e-12 * top, "λ{j}: dsygvd {a}, faer {b}");
        }
        // the service's path at this size is LAPACK's, and says "not
        // positive definite" the same way as faer's Cholesky
        assert_eq!(sym_gen_eigen(&k, &m).unwrap().unwrap().0, lv);
        let not_pd = -&m;
        assert_eq!(
            l.sym_gen_eigen(&k, &not_pd).unwrap_err(),
            lapack::Failure::NotPositiveDefinite
        );
        assert!(sym_gen_eigen(&k, &not_pd).unwrap().is_none());
        assert!(faer_sym_gen_eigen(&k, &not_pd).unwrap().is_none());
        // dsyevd: A = U diag(s) Uᵀ against faer
        let (ls, lu) = l.sym_eigen(&k).unwrap();
        let (fs, _) = faer_sym_eigen(&k).unwrap();
        let id = DMatrix::identity(n, n);
        let (res, orth) = residual_and_orthogonality(&k, &id, &ls, &lu);
        assert!(
            res < 1e-12 && orth < 1e-10,
            "dsyevd: residual {res}, UᵀU − I {orth}"
        );
        for (j, (a, b)) in ls.iter().zip(&fs).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * fs[n - 1].abs(),
                "s{j}: dsyevd {a}, faer {b}"
            );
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
        let small =
            DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -2.0, -0.1, 1.0, 0.5, 0.0, -1.0]);
        // 160 and 400 take the tuned shift count
        let mut state: u64 = 11;
        let mut random = |n: usize| {
            DMatrix::from_fn(n, n, |_, _| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
        };
        for a in [small, random(160), random(400)] {
            let n = a.nrows();
            let (vals, v) = eigen(&a).unwrap();
            let ac = a.map(|x| C64::new(x, 0.0));
            let residual = (&ac * &v
                - &v * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vals.clone())))
            .column_iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max);
            let scale = a.norm();
            assert!(
                residual < 1e-12 * scale,
                "n = {n}: max ‖Av − λv‖ = {residual:e}, ‖A‖ = {scale}"
            );
            // a different method: faer's own driver with its default shifts
            let reference = faer::linalg::solvers::Eigen::new_from_real(view(&a)).unwrap();
            let theirs: Vec<C64> = reference.S().column_vector().iter().copied().collect();
            let nearest = |x: &C64, list: &[C64]| {
                list.iter()
                    .map(|y| (x - y).norm())
                    .fold(f64::INFINITY, f64::min)
            };
            let worst = vals
                .iter()
                .map(|x| nearest(x, &theirs))
                .chain(theirs.iter().map(|y| nearest(y, &vals)))
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-10 * scale,
                "n = {n}: eigenvalues differ from faer's by {worst:e}"
            );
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
