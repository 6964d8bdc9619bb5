//! Thick-restart Lanczos for the largest eigenvalues of a symmetric operator.
//!
//! Krylov–Schur form (Wu & Simon 2000; Stewart 2001): after m steps
//! A V_m = V_m H_m + β v_{m+1} e_mᵀ with VᵀV = I (full reorthogonalization,
//! classical Gram–Schmidt applied twice). H_m = S Θ Sᵀ gives Ritz pairs
//! (θᵢ, V_m sᵢ) with residual ‖A y − θ y‖ = |β s_{m,i}|. A restart keeps the
//! l best Ritz vectors, H_l = diag(θ) bordered by the couplings β s_{m,i},
//! and goes on from v_{m+1}. The basis is small (about 2k vectors) and the
//! orthogonalization is two matrix–vector products per step.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use nalgebra::{DMatrix, SymmetricEigen};

use crate::solver::{Deadline, SolverError, SolverResult};

/// The `count` largest eigenvalues (descending) of the symmetric n×n operator
/// `apply(x, y)`: y = A x, and their orthonormal eigenvectors (n × count,
/// column-major). Converged means ‖A y − θ y‖ ≤ `tol` |θ| for each pair.
pub fn largest(
    n: usize,
    count: usize,
    mut apply: impl FnMut(&[f64], &mut [f64]),
    tol: f64,
    deadline: &Deadline,
) -> SolverResult<(Vec<f64>, Vec<f64>)> {
    let count = count.min(n);
    if count == 0 {
        let _clean = super::avx::Clean;
        return Ok((Vec::new(), Vec::new()));
    }
    let m = n.min((2 * count + 1).max(count + 20));
    let keep = count + (m - count) / 2;
    // columns 0..m are the basis, column m the next Lanczos vector
    let mut v = vec![0.0; n * (m + 1)];
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    fill_random(&mut v[..n], &mut seed);
    normalize(&mut v[..n]);
    let mut h = DMatrix::<f64>::zeros(m, m);
    let mut start = 0;
    for _restart in 0..200 {
        let beta = extend(&mut v, &mut h, n, start, m, &mut apply, &mut seed, deadline)?;
        let eig = SymmetricEigen::new(symmetric_part(&h));
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let theta = |i: usize| eig.eigenvalues[order[i]];
        let coupling = |i: usize| beta * eig.eigenvectors[(m - 1, order[i])];
        let scale = theta(0).abs().max(f64::MIN_POSITIVE);
        let converged =
            (0..count).all(|i| coupling(i).abs() <= tol * theta(i).abs().max(scale * f64::EPSILON));
        if converged || m == n {
            let s = DMatrix::from_fn(m, count, |r, c| eig.eigenvectors[(r, order[c])]);
            let vecs = combine(&v, n, m, &s);
            return Ok(((0..count).map(theta).collect(), vecs));
        }
        // thick restart: V_l = V_m S_l, H_l = diag(θ) bordered by β s_m
        let s = DMatrix::from_fn(m, keep, |r, c| eig.eigenvectors[(r, order[c])]);
        let kept = combine(&v, n, m, &s);
        v.copy_within(m * n..(m + 1) * n, keep * n);
        v[..keep * n].copy_from_slice(&kept);
        h.fill(0.0);
        for i in 0..keep {
            h[(i, i)] = theta(i);
            h[(keep, i)] = coupling(i);
            h[(i, keep)] = coupling(i);
        }
        start = keep;
    }
    Err(SolverError::NotConverged {
        what: "the Lanczos iteration",
    })
}

/// Lanczos steps `start..m`: column j of H gets the Gram–Schmidt
/// coefficients of A v_j; returns β, the norm of the last residual (its
/// direction is left in column m of `v`).
#[allow(clippy::too_many_arguments)]
fn extend(
    v: &mut [f64],
    h: &mut DMatrix<f64>,
    n: usize,
    start: usize,
    m: usize,
    apply: &mut impl FnMut(&[f64], &mut [f64]),
    seed: &mut u64,
    deadline: &Deadline,
) -> SolverResult<f64> {
    let mut coef = vec![0.0; m];
    let mut beta = 0.0;
    for j in start..m {
        deadline.check()?;
        let (basis, rest) = v.split_at_mut((j + 1) * n);
        let w = &mut rest[..n];
        apply(&basis[j * n..], w);
        let norm_aw = norm(w);
        let c = &mut coef[..=j];
        orthogonalize(basis, n, j + 1, w, c);
        for (i, &ci) in c.iter().enumerate() {
            h[(i, j)] = ci;
            h[(j, i)] = ci;
        }
        beta = norm(w);
        if beta <= 1e-13 * norm_aw.max(f64::MIN_POSITIVE) || !beta.is_finite() {
            if !beta.is_finite() {
                return Err(SolverError::NotConverged {
                    what: "the Lanczos iteration (the shifted operator gave a non-finite vector)",
                });
            }
            // invariant subspace: carry on with a fresh orthogonal direction
            beta = 0.0;
            fill_random(w, seed);
            let mut scratch = vec![0.0; j + 1];
            orthogonalize(basis, n, j + 1, w, &mut scratch);
        }
        normalize(w);
        if j + 1 < m {
            h[(j + 1, j)] = beta;
            h[(j, j + 1)] = beta;
        }
    }
    Ok(beta)
}

/// w ← (I − V Vᵀ)² w over the first `k` columns of `basis`; `c` gets the
/// summed coefficients Vᵀ w.
fn orthogonalize(basis: &[f64], n: usize, k: usize, w: &mut [f64], c: &mut [f64]) {
    let vk = MatRef::from_column_major_slice(&basis[..k * n], n, k);
    c.fill(0.0);
    let mut pass = vec![0.0; k];
    for _ in 0..2 {
        {
            let wr = MatRef::from_column_major_slice(&*w, n, 1);
            let p = MatMut::from_column_major_slice_mut(&mut pass, k, 1);
            matmul(p, Accum::Replace, vk.transpose(), wr, 1.0, Par::Seq);
        }
        let p = MatRef::from_column_major_slice(&pass, k, 1);
        let wm = MatMut::from_column_major_slice_mut(w, n, 1);
        matmul(wm, Accum::Add, vk, p, -1.0, Par::Seq);
        for (ci, pi) in c.iter_mut().zip(&pass) {
            *ci += pi;
        }
    }
}

/// V_m S (n × cols, column-major).
fn combine(v: &[f64], n: usize, m: usize, s: &DMatrix<f64>) -> Vec<f64> {
    let cols = s.ncols();
    let mut out = vec![0.0; n * cols];
    let vm = MatRef::from_column_major_slice(&v[..m * n], n, m);
    let sm = MatRef::from_column_major_slice(s.as_slice(), m, cols);
    let om = MatMut::from_column_major_slice_mut(&mut out, n, cols);
    matmul(om, Accum::Replace, vm, sm, 1.0, Par::Seq);
    out
}

fn symmetric_part(h: &DMatrix<f64>) -> DMatrix<f64> {
    (h + h.transpose()) * 0.5
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

fn normalize(x: &mut [f64]) {
    let s = norm(x);
    if s > 0.0 {
        x.iter_mut().for_each(|a| *a /= s);
    }
}

/// Entries in [0.5, 1.5): a start vector with a component along every mode.
fn fill_random(x: &mut [f64], seed: &mut u64) {
    for a in x {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *a = 0.5 + ((*seed >> 11) as f64 / (1u64 << 53) as f64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = Q diag(d) Qᵀ applied without forming it (Q a product of
    /// Householder reflections), so the eigenpairs are known exactly.
    fn reflected(d: Vec<f64>) -> (impl FnMut(&[f64], &mut [f64]), Vec<f64>) {
        let n = d.len();
        let mut u: Vec<f64> = (0..n).map(|i| ((i * 7 + 3) % 11) as f64 - 5.0).collect();
        normalize(&mut u);
        let reflect = {
            let u = u.clone();
            move |x: &mut [f64]| {
                let p: f64 = u.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
                x.iter_mut()
                    .zip(&u)
                    .for_each(|(xi, ui)| *xi -= 2.0 * p * ui);
            }
        };
        let dd = d.clone();
        let op = move |x: &[f64], y: &mut [f64]| {
            y.copy_from_slice(x);
            reflect(y);
            y.iter_mut().zip(&dd).for_each(|(yi, di)| *yi *= di);
            reflect(y);
        };
        (op, u)
    }

    #[test]
    fn finds_the_largest_of_a_known_spectrum() {
        // μ_j = 1/j² as for shift-invert on a chain: clustered tail
        let n = 3000;
        let d: Vec<f64> = (0..n).map(|j| 1.0 / ((j + 1) as f64).powi(2)).collect();
        let (mut op, _) = reflected(d.clone());
        let (vals, vecs) = largest(n, 10, &mut op, 1e-12, &Deadline::none()).unwrap();
        let mut y = vec![0.0; n];
        for (i, &t) in vals.iter().enumerate() {
            assert!((t / d[i] - 1.0).abs() < 1e-12, "θ{i} = {t} vs {}", d[i]);
            let x = &vecs[i * n..(i + 1) * n];
            op(x, &mut y);
            let r = y
                .iter()
                .zip(x)
                .map(|(a, b)| (a - t * b).powi(2))
                .sum::<f64>();
            assert!(r.sqrt() <= 1e-11 * t, "residual of pair {i}: {}", r.sqrt());
            for j in 0..i {
                let xj = &vecs[j * n..(j + 1) * n];
                let dot: f64 = x.iter().zip(xj).map(|(a, b)| a * b).sum();
                assert!(dot.abs() < 1e-12, "pairs {i} and {j} not orthogonal: {dot}");
            }
        }
    }

    #[test]
    fn small_and_repeated_spectra() {
        // whole space (m = n) and a double eigenvalue at the top
        for d in [vec![3.0, 1.0, 2.0], vec![5.0, 5.0, 1.0, 0.5, 0.25, 0.1]] {
            let n = d.len();
            let (mut op, _) = reflected(d.clone());
            let (vals, _) = largest(n, 2, &mut op, 1e-12, &Deadline::none()).unwrap();
            let mut sorted = d.clone();
            sorted.sort_by(|a, b| b.total_cmp(a));
            for (t, e) in vals.iter().zip(&sorted) {
                assert!((t - e).abs() < 1e-12 * e, "{vals:?} vs {sorted:?}");
            }
        }
    }
}
