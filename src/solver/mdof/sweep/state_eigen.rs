//! `"state-space eigendecomposition"`: complex modes of the state matrix
//! once, then X = Σₖ Rₖ F / (iω − λₖ), O(n) per output and frequency:
//! from the physical state matrix (symmetric or general models), or from
//! the state form in modal coordinates (damping that couples the undamped
//! modes), its eigenpairs by a dense eigensolver. Every expansion is
//! checked against the equation it solves ([`Spectral::solves`]).

use nalgebra::{DMatrix, DVector};

use super::modal_superposition::Coupled;
use super::params::SweepParams;
use super::terms::Term;
use super::verify::{Alone, Dynamic, Spectral};
use super::{Coefficients, Evaluator, Method};
use crate::solver::SolverResult;
use crate::solver::linalg::{self, C64};
use crate::solver::mdof::Model;

/// Complex modes of symmetric M, C, K (5.6.5): right eigenvectors of A are
/// ψ = [φ; λφ] and left ones wᵀ = [φᵀ(λM + C), φᵀM], so
/// (iωI − A)⁻¹b = Σₖ ψₖ (φₖᵀF) / (aₖ (iω − λₖ)) with aₖ = wₖᵀψₖ =
/// 2λₖφₖᵀMφₖ + φₖᵀCφₖ: no inverse of the eigenvector matrix. `None` when
/// an eigenvalue is ill-conditioned (nearly defective) or the expansion
/// fails [`Spectral::solves`].
pub(super) fn symmetric_state_expansion(
    model: &Model,
    a: &DMatrix<f64>,
    force: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Option<Evaluator>> {
    let n = model.dofs();
    let (lambda, v) = linalg::eigen(a)?;
    let keep: Vec<usize> = (0..2 * n).filter(|&k| lambda[k].im >= 0.0).collect();
    let pairs = keep.iter().filter(|&&k| lambda[k].im > 0.0).count();
    if 2 * pairs + (keep.len() - pairs) != 2 * n {
        return Ok(None);
    }
    let phi = DMatrix::from_fn(n, keep.len(), |i, j| v[(i, keep[j])]);
    let (m_phi, c_phi) = (
        times(&model.mass, &phi),
        model.damping.as_ref().map(|c| times(c, &phi)),
    );
    let lambda: Vec<C64> = keep.iter().map(|&k| lambda[k]).collect();
    let c_phi = c_phi.unwrap_or_else(|| DMatrix::zeros(n, keep.len()));
    let a = pencil_normalizers(&lambda, &phi, &m_phi, &c_phi);
    let z = Dynamic::of(model);
    if !symmetric_spectral(&lambda, phi.clone(), &a).solves(&z, force) {
        return Ok(None);
    }
    let mut modes = Vec::with_capacity(keep.len());
    for (j, (&l, &ak)) in lambda.iter().zip(&a).enumerate() {
        let p = phi.column(j);
        let mp = m_phi.column(j).into_owned();
        let cp = c_phi.column(j).into_owned();
        let w_norm = ((&cp + &mp * l).norm_squared() + mp.norm_squared()).sqrt();
        if !is_well_conditioned(l, ak, w_norm, p.norm()) {
            return Ok(None);
        }
        let rotate = real_rotation(l, p.iter());
        modes.push(ComplexMode {
            lambda: l,
            shape: outputs.iter().map(|&o| p[o] * rotate).collect(),
            s: (p.transpose() * force)[0] / ak / rotate,
            s_conj: (p.map(|x| x.conj()).transpose() * force)[0] / ak.conj(),
        });
    }
    Ok(Some(complex_mode_expansion(
        Vec::new(),
        modes,
        outputs.len(),
    )))
}

/// For a real pole the residue φφᵀ/a is real: the unit factor that makes
/// the shape real (the conjugate phase of its largest entry); 1 for a pair.
fn real_rotation<'a>(lambda: C64, shape: impl Iterator<Item = &'a C64>) -> C64 {
    let one = C64::new(1.0, 0.0);
    if lambda.im != 0.0 {
        return one;
    }
    shape
        .copied()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))
        .map_or(one, |b| b.conj() / b.norm())
}

/// The eigenvalue condition number ‖w‖‖ψ‖/|wᵀψ| (ψ = [φ; λφ]) is at most
/// [`eigen_condition`](SweepParams::eigen_condition).
fn is_well_conditioned(lambda: C64, a: C64, w_norm: f64, phi_norm: f64) -> bool {
    let psi_norm = phi_norm * (1.0 + lambda.norm_sqr()).sqrt();
    let kappa = w_norm * psi_norm / a.norm();
    kappa.is_finite() && kappa <= SweepParams::DEFAULT.eigen_condition
}

/// A complex mode's share of the response at the outputs, ψ s/(iω − λ)
/// with s = φᵀF/a, and for a pair its conjugate's s̃ = φ̄ᵀF/ā; the shape of
/// a real pole is real.
struct ComplexMode {
    lambda: C64,
    shape: Vec<C64>,
    s: C64,
    s_conj: C64,
}

/// The expansion over complex modes of Im λ ≥ 0, conjugate pairs summed in
/// real form: a real pole is one column, a pair two (φ_re, φ_im); after
/// the columns (output rows of φᵣ) and terms of the modes on their own.
fn complex_mode_expansion(
    on_their_own: Vec<(Vec<f64>, Term)>,
    modes: Vec<ComplexMode>,
    outputs: usize,
) -> Evaluator {
    let (mut basis, mut terms): (Vec<Vec<f64>>, Vec<Term>) = on_their_own.into_iter().unzip();
    for m in modes {
        if m.lambda.im == 0.0 {
            basis.push(m.shape.iter().map(|x| x.re).collect::<Vec<_>>());
            terms.push(Term::Pole {
                mu: m.lambda,
                s: m.s,
                rho: C64::new(1.0, 0.0),
            });
        } else {
            basis.push(m.shape.iter().map(|x| x.re).collect());
            basis.push(m.shape.iter().map(|x| x.im).collect());
            for imaginary in [false, true] {
                terms.push(Term::Pair {
                    mu: m.lambda,
                    s: m.s,
                    s_conj: m.s_conj,
                    imaginary,
                });
            }
        }
    }
    let basis = DMatrix::from_fn(outputs, basis.len(), |o, k| basis[k][o]);
    Evaluator::Expansion {
        method: Method::StateEigen,
        basis,
        coefficients: Coefficients::Terms(terms),
    }
}

/// Complex modes of the state form in the undamped modes' coordinates
/// (Φ M-orthonormal, ΦᵀKΦ = Λ, D = ΦᵀCΦ, x = Φq).
///
/// A mode whose row of D is negligible off the diagonal
/// ([`classical`](SweepParams::classical)) is on its own, qᵣ = gᵣ/(λᵣ − ω² + iωdᵣᵣ)
/// ([`Term::Mode`]): above all the rigid-body mode of a free structure
/// whose dashpots sit between its masses, whose λ = 0 is a defective
/// eigenvalue of the state matrix (x = a + bt) that no eigen-expansion
/// can hold. The other m modes' eigenpairs of λ²q + λDq + Λq = 0 come
/// from [`dense_state_modes`] (a dense eigensolver of the 2m × 2m state
/// matrix). As in [`symmetric_state_expansion`], with M = I and C = D:
/// a = 2λqᵀq + qᵀDq, w = [(λI + D)q; q], and φᵀF = qᵀg (g = ΦᵀF). The
/// expansion comes unchecked, with its [`Spectral`] for the caller to check
/// ([`solves_modal_equation`], then against the model itself) or, where it
/// only locates extrema whose amplitudes an exact evaluator computes, not.
/// `None` when an eigenvalue is ill-conditioned or the eigenvalues are not
/// in conjugate pairs.
pub(super) fn modal_state_expansion(
    coupled: &Coupled,
    outputs: &[usize],
) -> SolverResult<Option<(Evaluator, Spectral)>> {
    let (alone, linked) = decoupled_modes(&coupled.d);
    let output_rows =
        |r: usize| -> Vec<f64> { outputs.iter().map(|&o| coupled.phi[(o, r)]).collect() };
    let on_their_own: Vec<(Vec<f64>, Term)> = alone
        .iter()
        .map(|&r| {
            let term = Term::Mode {
                lambda: coupled.lambda[r],
                damping: coupled.d[(r, r)],
                gain: coupled.gain[r],
            };
            (output_rows(r), term)
        })
        .collect();
    let all = coupled.lambda.len();
    let on_its_own = Alone {
        shapes: DMatrix::from_fn(
            all,
            alone.len(),
            |i, j| {
                if alone[j] == i { 1.0 } else { 0.0 }
            },
        ),
        lambda: alone.iter().map(|&r| coupled.lambda[r]).collect(),
        damping: alone.iter().map(|&r| coupled.d[(r, r)]).collect(),
    };
    let n = linked.len();
    if n == 0 {
        let spectral = symmetric_spectral(&[], DMatrix::zeros(all, 0), &[]);
        let e = complex_mode_expansion(on_their_own, Vec::new(), outputs.len());
        return Ok(Some((
            e,
            Spectral {
                alone: on_its_own,
                ..spectral
            },
        )));
    }
    let lambda_r: Vec<f64> = linked.iter().map(|&r| coupled.lambda[r]).collect();
    let d = DMatrix::from_fn(n, n, |i, j| coupled.d[(linked[i], linked[j])]);
    let top = coupled.lambda.iter().fold(0.0f64, |m, l| m.max(l.abs()));
    let g: Vec<C64> = linked.iter().map(|&r| coupled.gain[r]).collect();
    let spectral_of = |lambda: &[C64], q: &DMatrix<C64>| {
        let dq = times(&d, q);
        let a = pencil_normalizers(lambda, q, q, &dq);
        let embedded = DMatrix::from_fn(all, q.ncols(), |i, j| {
            linked
                .iter()
                .position(|&r| r == i)
                .map_or(C64::new(0.0, 0.0), |p| q[(p, j)])
        });
        let mut spectral = symmetric_spectral(lambda, embedded, &a);
        spectral.alone = on_its_own.clone();
        spectral
    };
    let found = dense_state_modes(&lambda_r, &d, top)?;
    let Some((lambda, q)) = found else {
        return Ok(None);
    };
    let spectral = spectral_of(&lambda, &q);
    let dq = times(&d, &q);
    let phi_out = DMatrix::from_fn(outputs.len(), n, |o, r| {
        coupled.phi[(outputs[o], linked[r])]
    });
    let shapes = times(&phi_out, &q);
    let mut modes = Vec::with_capacity(lambda.len());
    for (j, &l) in lambda.iter().enumerate() {
        let (qj, dqj) = (q.column(j), dq.column(j));
        let a = l * qj.dot(&qj) * 2.0 + qj.dot(&dqj);
        let w_norm = ((dqj + qj * l).norm_squared() + qj.norm_squared()).sqrt();
        if !is_well_conditioned(l, a, w_norm, qj.norm()) {
            return Ok(None);
        }
        let rotate = real_rotation(l, qj.iter());
        let gq: C64 = qj.iter().zip(&g).map(|(x, y)| x * y).sum();
        let gq_conj: C64 = qj.iter().zip(&g).map(|(x, y)| x.conj() * y).sum();
        modes.push(ComplexMode {
            lambda: l,
            shape: shapes.column(j).iter().map(|x| x * rotate).collect(),
            s: gq / a / rotate,
            s_conj: gq_conj / a.conj(),
        });
    }
    let e = complex_mode_expansion(on_their_own, modes, outputs.len());
    Ok(Some((e, spectral)))
}

/// The linked modes' eigenvalues in the closed upper half plane and their
/// q (columns), from the dense eigendecomposition of the state form: with
/// u = Sq, v = λq and sᵣ = √λᵣ (1 where λᵣ ≤ [`rigid_mode`](SweepParams::rigid_mode) λₘₐₓ: rigid-body
/// and unstable modes),
///   λ [u; v] = [[0, S], [−ΛS⁻¹, −D]] [u; v]  (2m × 2m),
/// which for a positive definite K is [[0, Ω], [−Ω, −D]]: skew-symmetric
/// but for D, with no M⁻¹ to form. q is recovered from u and v
/// by least squares, qᵣ = (sᵣuᵣ + λ̄vᵣ)/(sᵣ² + |λ|²). `None` when the
/// eigenvalues are not in conjugate pairs.
pub(super) fn dense_state_modes(
    lambda_r: &[f64],
    d: &DMatrix<f64>,
    top: f64,
) -> SolverResult<Option<(Vec<C64>, DMatrix<C64>)>> {
    let n = lambda_r.len();
    let scale: Vec<f64> = lambda_r
        .iter()
        .map(|&l| {
            if l > SweepParams::DEFAULT.rigid_mode * top {
                l.sqrt()
            } else {
                1.0
            }
        })
        .collect();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for r in 0..n {
        a[(r, n + r)] = scale[r];
        a[(n + r, r)] = -lambda_r[r] / scale[r];
    }
    a.view_mut((n, n), (n, n)).copy_from(&(-d));
    let (lambda, z) = linalg::eigen(&a)?;
    let keep: Vec<usize> = (0..2 * n).filter(|&k| lambda[k].im >= 0.0).collect();
    let pairs = keep.iter().filter(|&&k| lambda[k].im > 0.0).count();
    if 2 * pairs + (keep.len() - pairs) != 2 * n {
        return Ok(None);
    }
    let q = DMatrix::from_fn(n, keep.len(), |r, j| {
        let (k, s) = (keep[j], scale[r]);
        (z[(r, k)] * s + z[(n + r, k)] * lambda[k].conj()) / (s * s + lambda[k].norm_sqr())
    });
    Ok(Some((keep.iter().map(|&k| lambda[k]).collect(), q)))
}

/// The modes whose row of D has no off-diagonal entry above
/// [`classical`](SweepParams::classical) times D's largest entry, and the others.
pub(super) fn decoupled_modes(d: &DMatrix<f64>) -> (Vec<usize>, Vec<usize>) {
    let n = d.nrows();
    let floor = SweepParams::DEFAULT.classical * linalg::amax(d.as_slice()).max(f64::MIN_POSITIVE);
    (0..n).partition(|&r| (0..n).all(|s| s == r || d[(r, s)].abs() <= floor))
}

/// M·Φ for a real M and complex Φ, as two real products.
pub(super) fn times(m: &DMatrix<f64>, phi: &DMatrix<C64>) -> DMatrix<C64> {
    let re = linalg::matmul(m, &phi.map(|x| x.re));
    let im = linalg::matmul(m, &phi.map(|x| x.im));
    re.zip_map(&im, C64::new)
}

/// Any real A = V Λ V⁻¹ (non-symmetric models): X = V_out diag(1/(iω − λ))
/// V⁻¹b, the complex basis split into real columns V_re, V_im with
/// coefficients z and iz. `None` when ‖V‖‖V⁻¹‖ is too large or the
/// expansion fails [`Spectral::solves`].
pub(super) fn general_state_expansion(
    model: &Model,
    a: &DMatrix<f64>,
    b: &DVector<C64>,
    force: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Option<Evaluator>> {
    let dim = a.nrows();
    let (lambda, v) = linalg::eigen(a)?;
    let Ok(v_inv) = linalg::solve_complex(&v, &DMatrix::identity(dim, dim)) else {
        return Ok(None);
    };
    let cond = v.norm() * v_inv.norm();
    if !(cond.is_finite() && cond <= SweepParams::DEFAULT.eigen_condition) {
        return Ok(None);
    }
    // ℓₖᵀF = (V⁻¹b)ₖ with b = [0; M⁻¹F]: ℓₖ = M⁻ᵀ (the lower half of row k of V⁻¹)
    let n = model.dofs();
    let mass_t = model.mass.transpose().map(|x| C64::new(x, 0.0));
    let Ok(lefts) = linalg::solve_complex(&mass_t, &v_inv.columns(n, n).transpose()) else {
        return Ok(None);
    };
    let spectral = Spectral {
        conj: vec![false; dim],
        alone: Alone::none(n),
        lambda: lambda.clone(),
        shapes: v.rows(0, n).into_owned(),
        lefts,
    };
    let z = Dynamic::of(model);
    if !spectral.solves(&z, force) {
        return Ok(None);
    }
    let g = &v_inv * b;
    let basis = DMatrix::from_fn(outputs.len(), 2 * dim, |o, k| {
        let x = v[(outputs[o], k / 2)];
        if k % 2 == 0 { x.re } else { x.im }
    });
    let terms = (0..2 * dim)
        .map(|k| Term::Pole {
            mu: lambda[k / 2],
            s: g[k / 2],
            rho: if k % 2 == 0 {
                C64::new(1.0, 0.0)
            } else {
                C64::new(0.0, 1.0)
            },
        })
        .collect();
    Ok(Some(Evaluator::Expansion {
        method: Method::StateEigen,
        basis,
        coefficients: Coefficients::Terms(terms),
    }))
}

/// aₖ = 2λₖφₖᵀMφₖ + φₖᵀCφₖ = wₖᵀψₖ for each mode, from the columns of Φ,
/// MΦ and CΦ.
fn pencil_normalizers(
    lambda: &[C64],
    phi: &DMatrix<C64>,
    m_phi: &DMatrix<C64>,
    c_phi: &DMatrix<C64>,
) -> Vec<C64> {
    lambda
        .iter()
        .enumerate()
        .map(|(k, &l)| {
            let p = phi.column(k);
            l * p.dot(&m_phi.column(k)) * 2.0 + p.dot(&c_phi.column(k))
        })
        .collect()
}

/// The expansion of a symmetric pencil's modes Φ (Im λ ≥ 0, pairs with
/// their conjugates) for any force: left vectors φₖ/aₖ.
fn symmetric_spectral(lambda: &[C64], phi: DMatrix<C64>, a: &[C64]) -> Spectral {
    let mut lefts = phi.clone();
    for (k, &ak) in a.iter().enumerate() {
        lefts.column_mut(k).iter_mut().for_each(|x| *x /= ak);
    }
    Spectral {
        conj: lambda.iter().map(|l| l.im > 0.0).collect(),
        alone: Alone::none(phi.nrows()),
        lambda: lambda.to_vec(),
        lefts,
        shapes: phi,
    }
}

/// Whether the modes of [`modal_state_expansion`] solve the whole modal
/// equation (Λ − ω²I + iωD)q = ΦᵀF ([`Spectral::solves`]), D's entries
/// that [`decoupled_modes`] neglected included.
pub(super) fn solves_modal_equation(coupled: &Coupled, spectral: &Spectral) -> bool {
    let all = coupled.lambda.len();
    let (k, id) = (
        DMatrix::from_diagonal(&DVector::from_column_slice(&coupled.lambda)),
        DMatrix::identity(all, all),
    );
    let z = Dynamic {
        k: &k,
        m: &id,
        c: Some(&coupled.d),
    };
    spectral.solves(&z, &DVector::from_column_slice(&coupled.gain))
}
