//! Unit tests of the dense decompositions against their defining identities
//! (residuals, orthogonality, reconstruction), LAPACK against faer.

use super::*;

/// A symmetric positive definite matrix of n from a seed: B Bᵀ + 0.1 n I,
/// B's entries in (−½, ½).
pub(crate) fn spd(n: usize, seed: u64) -> DMatrix<f64> {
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
    let small = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -2.0, -0.1, 1.0, 0.5, 0.0, -1.0]);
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
