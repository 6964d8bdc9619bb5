//! The cyclic Jacobi method for small symmetric eigenproblems (Golub & Van
//! Loan, *Matrix Computations*, 4th ed., §8.5): a sequence of plane
//! rotations A ← JᵀAJ, each zeroing one off-diagonal pair, until the
//! off-diagonal part is below rounding. On two to four DOFs it does less
//! work than faer's tridiagonalisation and QR (docs/BENCHMARKS.md), and it
//! is at least as accurate (Demmel & Veselić, SIAM J. Matrix Anal. Appl.
//! 13, 1992).

use nalgebra::DMatrix;

use super::{Eigenpairs, failed};
use crate::solver::SolverResult;

/// Sweeps before giving up; convergence is quadratic, and a few-DOF matrix
/// takes a handful.
const MAX_SWEEPS: usize = 30;

/// Eigenvalues (ascending) and orthonormal eigenvectors of the symmetric
/// matrix whose lower triangle is `a`'s, A = V diag(λ) Vᵀ, by cyclic
/// (row-by-row) Jacobi sweeps until off(A) ≤ ε‖A‖_F. A non-finite entry,
/// or no convergence in [`MAX_SWEEPS`], is an error.
pub fn sym_eigen(a: &DMatrix<f64>) -> SolverResult<Eigenpairs> {
    let n = a.nrows();
    let mut s = DMatrix::from_fn(n, n, |i, j| a[(i.max(j), i.min(j))]);
    let norm = s.norm();
    if !norm.is_finite() {
        return Err(failed("the Jacobi eigensolver (a non-finite entry)"));
    }
    let mut v = DMatrix::identity(n, n);
    for _ in 0..MAX_SWEEPS {
        if off(&s) <= f64::EPSILON * norm {
            return Ok(ascending(&s, &v));
        }
        for p in 0..n {
            for q in p + 1..n {
                rotate(&mut s, &mut v, p, q);
            }
        }
    }
    Err(failed("the Jacobi eigensolver"))
}

/// off(A) = ‖A − diag(A)‖_F.
fn off(s: &DMatrix<f64>) -> f64 {
    let n = s.nrows();
    let mut sum = 0.0;
    for j in 0..n {
        for i in j + 1..n {
            sum += 2.0 * s[(i, j)] * s[(i, j)];
        }
    }
    sum.sqrt()
}

/// The rotation J(p, q, θ) that zeroes s_pq (GvL Algorithm 8.5.1): with
/// τ = (s_qq − s_pp)/(2 s_pq), t = tan θ the smaller root of
/// t² + 2τt − 1 = 0, c = 1/√(1 + t²), s = tc; then S ← JᵀSJ
/// (s_pp −= t s_pq, s_qq += t s_pq, s_pq = 0) and V ← VJ.
fn rotate(s: &mut DMatrix<f64>, v: &mut DMatrix<f64>, p: usize, q: usize) {
    let apq = s[(p, q)];
    if apq == 0.0 {
        return;
    }
    let tau = (s[(q, q)] - s[(p, p)]) / (2.0 * apq);
    let t = tau.signum() / (tau.abs() + tau.hypot(1.0));
    let c = 1.0 / t.hypot(1.0);
    let sn = t * c;
    let n = s.nrows();
    for k in 0..n {
        if k != p && k != q {
            let (kp, kq) = (s[(k, p)], s[(k, q)]);
            let (new_p, new_q) = (c * kp - sn * kq, sn * kp + c * kq);
            s[(k, p)] = new_p;
            s[(p, k)] = new_p;
            s[(k, q)] = new_q;
            s[(q, k)] = new_q;
        }
    }
    s[(p, p)] -= t * apq;
    s[(q, q)] += t * apq;
    s[(p, q)] = 0.0;
    s[(q, p)] = 0.0;
    for k in 0..n {
        let (kp, kq) = (v[(k, p)], v[(k, q)]);
        v[(k, p)] = c * kp - sn * kq;
        v[(k, q)] = sn * kp + c * kq;
    }
}

/// The diagonal of `s` ascending, with `v`'s columns in the same order.
fn ascending(s: &DMatrix<f64>, v: &DMatrix<f64>) -> Eigenpairs {
    let n = s.nrows();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| s[(i, i)].total_cmp(&s[(j, j)]));
    let values = order.iter().map(|&i| s[(i, i)]).collect();
    let vectors = DMatrix::from_fn(n, n, |r, c| v[(r, order[c])]);
    (values, vectors)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::linalg::faer_sym_eigen;

    /// A symmetric indefinite matrix of n from a seed: an SPD one shifted
    /// by its mean eigenvalue.
    fn random(n: usize, seed: u64) -> DMatrix<f64> {
        let spd = crate::solver::linalg::tests::spd(n, seed);
        let mean = spd.trace() / n as f64;
        spd - DMatrix::identity(n, n) * mean
    }

    /// ‖AV − VΛ‖_F / max(‖A‖_F, 1) and ‖VᵀV − I‖_F.
    fn residual(a: &DMatrix<f64>, (l, v): &Eigenpairs) -> (f64, f64) {
        let n = a.nrows();
        let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(l));
        let res = (a * v - v * lam).norm() / a.norm().max(1.0);
        let orth = (v.transpose() * v - DMatrix::identity(n, n)).norm();
        (res, orth)
    }

    /// Against faer's tridiagonal QR and the identities, on random,
    /// positive definite, graded (entries over 12 decades), repeated
    /// (I + 11ᵀ: n − 1 ones and n + 1), rank-one, diagonal and zero
    /// matrices of 1 to 8 DOFs (it is used up to `JACOBI_UP_TO`).
    #[test]
    fn agrees_with_faer_and_its_identities() {
        for n in 1..=8 {
            let r = random(n, 7 + n as u64);
            let spd = &r * &r + DMatrix::identity(n, n) * 0.1;
            let graded = DMatrix::from_fn(n, n, |i, j| {
                spd[(i, j)] * 10f64.powi(-(12 * (i + j) as i32) / (2 * n as i32))
            });
            let ones = DMatrix::from_element(n, n, 1.0);
            let repeated = DMatrix::identity(n, n) + &ones;
            let diagonal = DMatrix::from_fn(n, n, |i, j| if i == j { (n - i) as f64 } else { 0.0 });
            let cases = [
                ("random", r),
                ("spd", spd),
                ("graded", graded),
                ("repeated", repeated),
                ("rank one", ones),
                ("diagonal", diagonal),
                ("zero", DMatrix::zeros(n, n)),
            ];
            for (what, a) in cases {
                let ours = sym_eigen(&a).unwrap();
                let (res, orth) = residual(&a, &ours);
                assert!(
                    res < 1e-14 && orth < 1e-14,
                    "n={n} {what}: residual {res}, VᵀV − I {orth}"
                );
                assert!(
                    ours.0.windows(2).all(|w| w[0] <= w[1]),
                    "n={n} {what}: {:?}",
                    ours.0
                );
                let (theirs, _) = faer_sym_eigen(&a).unwrap();
                let scale = a.norm().max(f64::MIN_POSITIVE);
                for (j, (x, y)) in ours.0.iter().zip(&theirs).enumerate() {
                    assert!(
                        (x - y).abs() <= 1e-14 * scale,
                        "n={n} {what} λ{j}: {x} vs faer {y}"
                    );
                }
            }
        }
    }

    /// [[a, b], [b, c]]: λ = (a + c)/2 ∓ √(((a − c)/2)² + b²), and only the
    /// lower triangle is read.
    #[test]
    fn two_by_two_is_its_closed_form() {
        for (a, b, c) in [
            (2.0, 1.0, 2.0),
            (1.0, -3.0, 5.0),
            (1e-8, 1.0, -1e8),
            (4.0, 0.0, 1.0),
        ] {
            let m = DMatrix::from_row_slice(2, 2, &[a, 99.0, b, c]);
            let (l, v) = sym_eigen(&m).unwrap();
            let (mid, half) = ((a + c) / 2.0, ((a - c) / 2.0).hypot(b));
            let scale = a.abs().max(b.abs()).max(c.abs());
            assert!(
                (l[0] - (mid - half)).abs() <= 4.0 * f64::EPSILON * scale,
                "{l:?}"
            );
            assert!(
                (l[1] - (mid + half)).abs() <= 4.0 * f64::EPSILON * scale,
                "{l:?}"
            );
            let sym = DMatrix::from_row_slice(2, 2, &[a, b, b, c]);
            let (res, orth) = residual(&sym, &(l, v));
            assert!(res < 1e-15 && orth < 1e-15, "({a}, {b}, {c}): {res} {orth}");
        }
    }

    #[test]
    fn a_non_finite_entry_is_an_error() {
        for bad in [f64::NAN, f64::INFINITY] {
            let mut a = random(4, 3);
            a[(3, 1)] = bad;
            assert!(sym_eigen(&a).is_err(), "{bad}");
        }
        assert_eq!(
            sym_eigen(&DMatrix::zeros(0, 0)).unwrap().0,
            Vec::<f64>::new()
        );
    }
}
