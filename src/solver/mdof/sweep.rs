//! Frequency sweeps of many-DOF systems with one O(n³) reduction, then
//! O(n²) or less per frequency; resonances and anti-resonances refined
//! between grid points.

use std::time::Duration;

use nalgebra::{DMatrix, DVector};

use super::Model;
use super::model::DampingKind;
use super::state::state_form;
use crate::solver::linalg::hessenberg::solve_shifted;
use crate::solver::linalg::tridiagonal;
use crate::solver::linalg::{self, C64};
use crate::solver::optimize::{bisect, brent};
use crate::solver::{Deadline, SolverResult};

/// How the sweep evaluates the response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical damping: X = Σᵣ φᵣ (φᵣᵀF) / (ωᵣ² − ω² + iω dᵣ), O(n) per
    /// output and frequency.
    ModalSuperposition,
    /// Non-classical damping of low rank r (a few dashpots): modal
    /// coordinates coupled only through C̃ = ΦᵀCΦ = ŨSŨᵀ, solved per
    /// frequency by the Woodbury identity in O(n r²).
    LowRankDamping,
    /// Non-classical damping with well-conditioned eigenvalues: the complex
    /// modes of the state matrix once, then X = Σₖ Rₖ F / (iω − λₖ), O(n)
    /// per output and frequency (one matrix product for the whole grid).
    StateEigen,
    /// Non-classical damping otherwise (defective or ill-conditioned
    /// eigenvectors): A = Q H Qᵀ once (Laub), then (iωI − H) z = Qᵀb by
    /// Hessenberg elimination, O(n²) per frequency.
    Hessenberg,
}

impl Method {
    /// Name reported to clients.
    pub fn name(self) -> &'static str {
        match self {
            Method::ModalSuperposition => "modal superposition",
            Method::LowRankDamping => "modal coordinates with low-rank damping",
            Method::StateEigen => "state-space eigendecomposition",
            Method::Hessenberg => "state-space Hessenberg reduction",
        }
    }
}

/// A reduced system that gives the displacement response at chosen DOFs.
pub enum Evaluator {
    /// X_o(ω) = Σₖ B_ok zₖ(ω): a real basis (outputs × columns) and
    /// complex coefficients, so a grid costs two real matrix products.
    Expansion {
        method: Method,
        basis: DMatrix<f64>,
        coefficients: Coefficients,
    },
    Hessenberg {
        h: DMatrix<f64>,
        /// Rows of Q for the outputs.
        q_out: DMatrix<f64>,
        /// Qᵀ b with b = [0; M⁻¹F].
        c: Vec<C64>,
    },
}

/// How the coefficients z(ω) of an expansion are found.
pub enum Coefficients {
    /// Each column on its own.
    Terms(Vec<Term>),
    /// Modal coordinates coupled by low-rank damping.
    LowRank(LowRank),
}

impl Coefficients {
    /// z(ω); `None` where the system is singular.
    pub fn at(&self, w: f64) -> Option<Vec<C64>> {
        match self {
            Coefficients::Terms(terms) => terms.iter().map(|t| t.at(w)).collect(),
            Coefficients::LowRank(l) => l.at(w),
        }
    }
}

/// (Λ − ω²I + iω ŨSŨᵀ) q = g in M-orthonormal modal coordinates, with
/// C = U diag(s) Uᵀ of rank r and Ũ = ΦᵀU.
pub struct LowRank {
    lambda: Vec<f64>,
    gain: Vec<C64>,
    u: DMatrix<f64>,
    s: Vec<f64>,
    /// diag(ΦᵀCΦ), for the peak windows.
    modal_damping: Vec<f64>,
}

/// |λⱼ − ω²| ≤ NEAR (|λⱼ| + ω²) counts as at resonance: that mode joins the
/// low-rank part instead of being divided by.
const NEAR: f64 = 1e-3;

impl LowRank {
    /// Woodbury with D = Λ − ω² kept away from zero: modes J at resonance get
    /// D_jj = ρⱼ and the difference moves into the update, so
    /// A = D' + V T Vᵀ with V = [Ũ, e_J], T = diag(iωs, dⱼ − ρⱼ), and
    /// q = D'⁻¹g − D'⁻¹V T (I + VᵀD'⁻¹V T)⁻¹ VᵀD'⁻¹g: O(n(r + |J|)²).
    fn at(&self, w: f64) -> Option<Vec<C64>> {
        let (n, r) = (self.lambda.len(), self.s.len());
        let w2 = w * w;
        let mut near = Vec::new();
        let inv_d: Vec<f64> = (0..n)
            .map(|j| {
                let d = self.lambda[j] - w2;
                let tau = NEAR * (self.lambda[j].abs() + w2);
                if d.abs() <= tau {
                    near.push(j);
                    1.0 / if tau > 0.0 { tau } else { 1.0 }
                } else {
                    1.0 / d
                }
            })
            .collect();
        let m = r + near.len();
        let mut t = Vec::with_capacity(m);
        t.extend(self.s.iter().map(|&s| C64::new(0.0, w * s)));
        t.extend(
            near.iter()
                .map(|&j| C64::new(self.lambda[j] - w2 - 1.0 / inv_d[j], 0.0)),
        );
        // column a of V at row i
        let v = |i: usize, a: usize| {
            if a < r {
                self.u[(i, a)]
            } else if near[a - r] == i {
                1.0
            } else {
                0.0
            }
        };
        let mut g = DMatrix::<C64>::identity(m, m);
        let mut rhs = DVector::<C64>::zeros(m);
        for a in 0..m {
            // only rows where V has entries: all for a < r, one for a ≥ r
            let rows = if a < r {
                0..n
            } else {
                near[a - r]..near[a - r] + 1
            };
            for i in rows {
                let via = v(i, a) * inv_d[i];
                rhs[a] += self.gain[i] * via;
                for b in 0..m {
                    let vib = v(i, b);
                    if vib != 0.0 {
                        g[(a, b)] += t[b] * (via * vib);
                    }
                }
            }
        }
        let z = g.lu().solve(&rhs)?;
        let tz: Vec<C64> = (0..m).map(|a| t[a] * z[a]).collect();
        let mut q: Vec<C64> = (0..n).map(|i| self.gain[i] * inv_d[i]).collect();
        for (i, qi) in q.iter_mut().enumerate() {
            let mut acc = C64::new(0.0, 0.0);
            for (a, tza) in tz.iter().enumerate().take(r) {
                acc += tza * self.u[(i, a)];
            }
            *qi -= acc * inv_d[i];
        }
        for (c, &j) in near.iter().enumerate() {
            q[j] -= tz[r + c] * inv_d[j];
        }
        q.iter()
            .all(|x| x.re.is_finite() && x.im.is_finite())
            .then_some(q)
    }
}

/// The coefficient zₖ(ω) of one basis column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Term {
    /// g / (λ − ω² + iωd): an undamped mode, λ = ωᵣ², with modal damping
    /// d = φᵣᵀCφᵣ and gain g = φᵣᵀF (5.6.5).
    Mode {
        lambda: f64,
        damping: f64,
        gain: C64,
    },
    /// ρ s / (iω − μ), ρ = 1 or i: a pole μ of the state matrix.
    Pole { mu: C64, s: C64, rho: C64 },
    /// A conjugate pair μ, μ̄ with a complex shape φ = φ_re + iφ_im:
    /// φ s/(iω − μ) + φ̄ s̃/(iω − μ̄) = φ_re (u + ũ) + φ_im · i(u − ũ);
    /// this is the first factor (`imaginary` false) or the second.
    Pair {
        mu: C64,
        s: C64,
        s_conj: C64,
        imaginary: bool,
    },
}

const ZERO: C64 = C64::new(0.0, 0.0);

/// num/den, `None` when only the denominator vanishes.
fn ratio(num: C64, den: C64) -> Option<C64> {
    if num == ZERO {
        Some(ZERO)
    } else if den == ZERO {
        None
    } else {
        Some(num / den)
    }
}

impl Term {
    /// zₖ(ω); `None` where the system is singular.
    pub fn at(&self, w: f64) -> Option<C64> {
        let iw = C64::new(0.0, w);
        match *self {
            Term::Mode {
                lambda,
                damping,
                gain,
            } => ratio(gain, C64::new(lambda - w * w, w * damping)),
            Term::Pole { mu, s, rho } => ratio(s, iw - mu).map(|z| z * rho),
            Term::Pair {
                mu,
                s,
                s_conj,
                imaginary,
            } => {
                let (u, v) = (ratio(s, iw - mu)?, ratio(s_conj, iw - mu.conj())?);
                Some(if imaginary {
                    C64::new(0.0, 1.0) * (u - v)
                } else {
                    u + v
                })
            }
        }
    }

    /// Where a peak of this term sits: (ωₙ, relative half-width 3ζ), for
    /// oscillatory modes only.
    fn peak_window(&self) -> Option<(f64, f64)> {
        match *self {
            Term::Mode {
                lambda,
                damping,
                gain,
            } if lambda > 0.0 && gain != ZERO => {
                let w = lambda.sqrt();
                Some((w, (1.5 * damping / w).max(1e-4)))
            }
            Term::Pair {
                mu,
                imaginary: false,
                ..
            } if mu.im > 0.0 => {
                let w = mu.norm();
                Some((w, (-3.0 * mu.re / w).max(1e-4)))
            }
            _ => None,
        }
    }
}

/// Relative size of off-diagonal ΦᵀCΦ under which damping counts as classical.
const CLASSICAL_TOLERANCE: f64 = 1e-9;

/// Reduces the model once for `force` and the `outputs` DOFs: modal
/// coordinates when they decouple (or nearly, [`Method::LowRankDamping`]);
/// otherwise complex modes, of the state form in modal coordinates when
/// M, K are a symmetric definite pair and C is symmetric, else of the
/// physical state matrix; the Hessenberg reduction when an eigenvalue is
/// ill-conditioned.
pub fn reduce(model: &Model, force: &DVector<C64>, outputs: &[usize]) -> SolverResult<Evaluator> {
    let symmetric_damping = || {
        model
            .damping
            .as_ref()
            .is_none_or(|c| linalg::asymmetry(c) <= 1e-12)
    };
    if let Some(modal) = modal_expansion(model, force, outputs)? {
        match modal {
            Modal::Reduced(e) => return Ok(e),
            Modal::Coupled(coupled) if symmetric_damping() => {
                if let Some(e) = modal_state_expansion(&coupled, outputs)? {
                    return Ok(e);
                }
                let (a, b) = state_and_input(model, force)?;
                return Ok(hessenberg(&a, &b, outputs));
            }
            Modal::Coupled(_) => {}
        }
    }
    let (a, b) = state_and_input(model, force)?;
    let found = if model.is_symmetric() && symmetric_damping() {
        symmetric_state_expansion(model, &a, force, outputs)?
    } else {
        general_state_expansion(&a, &b, outputs)?
    };
    Ok(found.unwrap_or_else(|| hessenberg(&a, &b, outputs)))
}

/// The state matrix A and input b = [0; M⁻¹F] (5.6.5).
fn state_and_input(
    model: &Model,
    force: &DVector<C64>,
) -> SolverResult<(DMatrix<f64>, DVector<C64>)> {
    let n = model.dofs();
    let sf = state_form(model)?;
    let mf = &sf.m_inv.map(|v| C64::new(v, 0.0)) * force;
    let b = DVector::from_fn(2 * n, |i, _| if i < n { ZERO } else { mf[i - n] });
    Ok((sf.a, b))
}

/// The Hessenberg (Laub) reduction whatever the damping: no eigenvectors,
/// so no conditioning limit; O(N²) per frequency.
pub fn reduce_by_hessenberg(
    model: &Model,
    force: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Evaluator> {
    let (a, b) = state_and_input(model, force)?;
    Ok(hessenberg(&a, &b, outputs))
}

/// A = Q H Qᵀ once, with c = Qᵀb and the output rows of Q.
fn hessenberg(a: &DMatrix<f64>, b: &DVector<C64>, outputs: &[usize]) -> Evaluator {
    let dim = a.nrows();
    let hs = linalg::hessenberg::Hessenberg::new(a);
    let parts = DMatrix::from_fn(dim, 2, |i, k| if k == 0 { b[i].re } else { b[i].im });
    let qt_b = hs.q_transpose_times(&parts);
    let c = (0..dim)
        .map(|i| C64::new(qt_b[(i, 0)], qt_b[(i, 1)]))
        .collect();
    let pick = DMatrix::from_fn(
        dim,
        outputs.len(),
        |i, o| {
            if outputs[o] == i { 1.0 } else { 0.0 }
        },
    );
    let q_out = hs.q_transpose_times(&pick).transpose();
    Evaluator::Hessenberg { h: hs.h, q_out, c }
}

/// Largest eigenvalue condition number ‖w‖‖ψ‖/|wᵀψ| (or ‖V‖‖V⁻¹‖) for the
/// eigen-expansion paths; beyond it the Hessenberg path is taken. A
/// defective eigenvalue comes out of the eigensolver split by rounding into
/// two with κ ~ ε^(−1/2) ≈ 7·10⁷ (a free-free chain with dashpots only
/// between its masses: 6.7·10⁷ and 8.2·10⁷ in the physical state form;
/// the modal form splits that mode off first, [`modal_state_expansion`]),
/// so the limit sits well below
/// that; an accepted expansion is then accurate to about κε ≈ 2·10⁻¹⁰.
const EIGEN_CONDITION_LIMIT: f64 = 1e6;

/// Complex modes of symmetric M, C, K (5.6.5): right eigenvectors of A are
/// ψ = [φ; λφ] and left ones wᵀ = [φᵀ(λM + C), φᵀM], so
/// (iωI − A)⁻¹b = Σₖ ψₖ (φₖᵀF) / (aₖ (iω − λₖ)) with aₖ = wₖᵀψₖ =
/// 2λₖφₖᵀMφₖ + φₖᵀCφₖ: no inverse of the eigenvector matrix. `None` when
/// an eigenvalue is ill-conditioned (nearly defective).
fn symmetric_state_expansion(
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
    let mut modes = Vec::with_capacity(keep.len());
    for (j, &k) in keep.iter().enumerate() {
        let l = lambda[k];
        let p = phi.column(j);
        let mp = m_phi.column(j).into_owned();
        let cp = c_phi
            .as_ref()
            .map_or(DVector::zeros(n), |c| c.column(j).into_owned());
        let dot = |x: &DVector<C64>| -> C64 { p.iter().zip(x.iter()).map(|(a, b)| a * b).sum() };
        let ak = l * dot(&mp) * 2.0 + dot(&cp);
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
/// [`EIGEN_CONDITION_LIMIT`].
fn is_well_conditioned(lambda: C64, a: C64, w_norm: f64, phi_norm: f64) -> bool {
    let psi_norm = phi_norm * (1.0 + lambda.norm_sqr()).sqrt();
    let kappa = w_norm * psi_norm / a.norm();
    kappa.is_finite() && kappa <= EIGEN_CONDITION_LIMIT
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

/// Undamped eigenvalues below this fraction of the largest are rigid-body
/// modes: their coordinate is not scaled (√λ would be rounding noise).
const RIGID: f64 = 1e-10;

/// Complex modes of the state form in the undamped modes' coordinates
/// (Φ M-orthonormal, ΦᵀKΦ = Λ, D = ΦᵀCΦ, x = Φq).
///
/// A mode whose row of D is negligible off the diagonal
/// ([`CLASSICAL_TOLERANCE`]) is on its own, qᵣ = gᵣ/(λᵣ − ω² + iωdᵣᵣ)
/// ([`Term::Mode`]): above all the rigid-body mode of a free structure
/// whose dashpots sit between its masses, whose λ = 0 is a defective
/// eigenvalue of the state matrix (x = a + bt) that no eigen-expansion
/// can hold. The other m modes' eigenpairs of λ²q + λDq + Λq = 0 come
/// from [`tridiagonal_state_modes`] (O(m²) after one reduction, and
/// checked) when every λᵣ > 0, else or when its checks fail from
/// [`dense_state_modes`] (a dense eigensolver of the 2m × 2m state
/// matrix). As in [`symmetric_state_expansion`], with M = I and C = D:
/// a = 2λqᵀq + qᵀDq, w = [(λI + D)q; q], and φᵀF = qᵀg (g = ΦᵀF). `None`
/// when an eigenvalue is ill-conditioned.
fn modal_state_expansion(coupled: &Coupled, outputs: &[usize]) -> SolverResult<Option<Evaluator>> {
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
    let n = linked.len();
    if n == 0 {
        return Ok(Some(complex_mode_expansion(
            on_their_own,
            Vec::new(),
            outputs.len(),
        )));
    }
    let lambda_r: Vec<f64> = linked.iter().map(|&r| coupled.lambda[r]).collect();
    let d = DMatrix::from_fn(n, n, |i, j| coupled.d[(linked[i], linked[j])]);
    let top = coupled.lambda.iter().fold(0.0f64, |m, l| m.max(l.abs()));
    let found = match tridiagonal_state_modes(&lambda_r, &d, top) {
        Some(found) => Some(found),
        None => dense_state_modes(&lambda_r, &d, top)?,
    };
    let Some((lambda, q)) = found else {
        return Ok(None);
    };
    let dq = times(&d, &q);
    let phi_out = DMatrix::from_fn(outputs.len(), n, |o, r| {
        coupled.phi[(outputs[o], linked[r])]
    });
    let shapes = times(&phi_out, &q);
    let g: Vec<C64> = linked.iter().map(|&r| coupled.gain[r]).collect();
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
    Ok(Some(complex_mode_expansion(
        on_their_own,
        modes,
        outputs.len(),
    )))
}

/// The linked modes' eigenvalues in the closed upper half plane and their
/// q (columns), from the dense eigendecomposition of the state form: with
/// u = Sq, v = λq and sᵣ = √λᵣ (1 where λᵣ ≤ [`RIGID`] λₘₐₓ: rigid-body
/// and unstable modes),
///   λ [u; v] = [[0, S], [−ΛS⁻¹, −D]] [u; v]  (2m × 2m),
/// which for a positive definite K is [[0, Ω], [−Ω, −D]]: skew-symmetric
/// but for D, and its Schur iteration ran 10 % faster than the physical
/// A's (benches/mdof.rs), with no M⁻¹ to form. q is recovered from u and v
/// by least squares, qᵣ = (sᵣuᵣ + λ̄vᵣ)/(sᵣ² + |λ|²). `None` when the
/// eigenvalues are not in conjugate pairs.
fn dense_state_modes(
    lambda_r: &[f64],
    d: &DMatrix<f64>,
    top: f64,
) -> SolverResult<Option<(Vec<C64>, DMatrix<C64>)>> {
    let n = lambda_r.len();
    let scale: Vec<f64> = lambda_r
        .iter()
        .map(|&l| if l > RIGID * top { l.sqrt() } else { 1.0 })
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

/// Relative residual accepted from each pair of
/// [`tridiagonal_state_modes`].
const RESIDUAL_TOLERANCE: f64 = 1e-8;

/// Relative error accepted in the completeness sums of
/// [`tridiagonal_state_modes`].
const COMPLETENESS_TOLERANCE: f64 = 1e-9;

/// The linked modes as [`dense_state_modes`] gives them, through the
/// tridiagonal–diagonal form instead of a dense eigensolver, when every
/// λᵣ > [`RIGID`] λₘₐₓ. With S = diag(Λ^½, I), J = diag(I, −I), the
/// symmetric linearization of λ²q + λDq + Λq = 0,
///   [[Λ + λD, λI], [λI, −I]] [q; λq] = S (J + λB̃) S [q; λq] = 0,
///   B̃ = [[Λ^−½DΛ^−½, Λ^−½], [Λ^−½, 0]],
/// is reduced once, HᵀB̃H = T, HᵀJH = J₂ ([`tridiagonal::reduce`]); the
/// eigenvalues of J₂ + λT come from the Aberth iteration seeded with each
/// mode's own −dᵣᵣ/2 ± √(dᵣᵣ²/4 − λᵣ), O(N²) in all, the null vectors ψ
/// from inverse iteration, O(N) each, and q = [Λ^−½ 0] Hψ. Nothing from
/// that route is trusted unchecked: each pair must leave a residual
/// ‖λ²q + λDq + Λq‖∞ ≤ [`RESIDUAL_TOLERANCE`] (|λ|² + |λ|‖D‖∞ + λₘₐₓ)‖q‖∞,
/// and the set must
/// be complete, Σₖ qₖqₖᵀ/aₖ = 0 and Σₖ λₖqₖqₖᵀ/aₖ = I over all 2m
/// eigenvalues (aₖ = 2λₖqₖᵀqₖ + qₖᵀDqₖ: the blocks of Σψₖwₖᵀ/aₖ = I),
/// to [`COMPLETENESS_TOLERANCE`] of the terms' size; else `None`,
/// and the dense eigensolver runs.
fn tridiagonal_state_modes(
    lambda_r: &[f64],
    d: &DMatrix<f64>,
    top: f64,
) -> Option<(Vec<C64>, DMatrix<C64>)> {
    let m = lambda_r.len();
    if m == 0 || lambda_r.iter().any(|&l| l.is_nan() || l <= RIGID * top) {
        return None;
    }
    let s: Vec<f64> = lambda_r.iter().map(|l| l.sqrt()).collect();
    let mut b = DMatrix::zeros(2 * m, 2 * m);
    for j in 0..m {
        for i in j..m {
            b[(i, j)] = d[(i, j)] / (s[i] * s[j]);
        }
        b[(m + j, j)] = 1.0 / s[j];
    }
    let reduction = tridiagonal::reduce(b, m)?;
    let mut guesses = Vec::with_capacity(2 * m);
    for r in 0..m {
        let (half, disc) = (-0.5 * d[(r, r)], 0.25 * d[(r, r)].powi(2) - lambda_r[r]);
        // distinct seeds for repeated modes
        let nudge = 1.0 + 1e-9 * (r % 17) as f64;
        if disc < 0.0 {
            guesses.push(C64::new(half, (-disc).sqrt() * nudge));
        } else {
            guesses.push(C64::new((half - disc.sqrt()) * nudge, 0.0));
            guesses.push(C64::new((half + disc.sqrt()) * nudge, 0.0));
        }
    }
    let lambda = reduction.eigenvalues(&guesses)?;
    let (lambda, vectors) = reduction.eigenpairs(&lambda)?;
    let psi = DMatrix::from_fn(2 * m, lambda.len(), |i, k| vectors[k][i]);
    let mut hm = DMatrix::from_fn(m, 2 * m, |i, k| if i == k { 1.0 / s[i] } else { 0.0 });
    reduction.times_h(&mut hm);
    let q = times(&hm, &psi);
    state_modes_are_accurate(&lambda, &q, lambda_r, d).then_some((lambda, q))
}

/// The residual and completeness checks of [`tridiagonal_state_modes`].
fn state_modes_are_accurate(
    lambda: &[C64],
    q: &DMatrix<C64>,
    lambda_r: &[f64],
    d: &DMatrix<f64>,
) -> bool {
    let m = lambda_r.len();
    let dq = times(d, q);
    let d_norm = (0..m)
        .map(|i| d.row(i).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let top = lambda_r.iter().fold(0.0f64, |a, &l| a.max(l));
    let (mut y0, mut y1) = (q.clone(), q.clone());
    let mut size = 0.0;
    for (k, &l) in lambda.iter().enumerate() {
        let (qk, dqk) = (q.column(k), dq.column(k));
        let (mut q2, mut r2) = (0.0f64, 0.0f64);
        for i in 0..m {
            q2 = q2.max(qk[i].norm_sqr());
            r2 = r2.max((qk[i] * (l * l + lambda_r[i]) + dqk[i] * l).norm_sqr());
        }
        let scale = l.norm_sqr() + l.norm() * d_norm + top;
        let res = r2.sqrt();
        if res.is_nan() || res > RESIDUAL_TOLERANCE * scale * q2.sqrt() {
            return false;
        }
        let a = l * qk.dot(&qk) * 2.0 + qk.dot(&dqk);
        // a pair's term and its conjugate: twice the real part
        let weight = if l.im == 0.0 { 1.0 } else { 2.0 };
        let c = a.inv() * weight;
        y0.column_mut(k).iter_mut().for_each(|x| *x *= c);
        y1.column_mut(k).iter_mut().for_each(|x| *x *= c * l);
        size += weight * q2 / a.norm() * (1.0 + l.norm());
    }
    // Re(Q Yᵀ) = Q_re Y_reᵀ − Q_im Y_imᵀ
    let (qr, qi) = (q.map(|x| x.re), q.map(|x| x.im));
    let re_product = |y: &DMatrix<C64>| {
        linalg::matmul(&qr, &y.map(|x| x.re).transpose())
            - linalg::matmul(&qi, &y.map(|x| x.im).transpose())
    };
    let s0 = re_product(&y0);
    let s1 = re_product(&y1) - DMatrix::<f64>::identity(m, m);
    let tol = COMPLETENESS_TOLERANCE * size.max(1.0);
    s0.amax() <= tol && s1.amax() <= tol
}

/// The modes whose row of D has no off-diagonal entry above
/// [`CLASSICAL_TOLERANCE`] times D's largest entry, and the others.
fn decoupled_modes(d: &DMatrix<f64>) -> (Vec<usize>, Vec<usize>) {
    let n = d.nrows();
    let floor = CLASSICAL_TOLERANCE * linalg::amax(d.as_slice()).max(f64::MIN_POSITIVE);
    (0..n).partition(|&r| (0..n).all(|s| s == r || d[(r, s)].abs() <= floor))
}

/// M·Φ for a real M and complex Φ, as two real products.
fn times(m: &DMatrix<f64>, phi: &DMatrix<C64>) -> DMatrix<C64> {
    let re = linalg::matmul(m, &phi.map(|x| x.re));
    let im = linalg::matmul(m, &phi.map(|x| x.im));
    re.zip_map(&im, C64::new)
}

/// Any real A = V Λ V⁻¹ (non-symmetric models): X = V_out diag(1/(iω − λ))
/// V⁻¹b, the complex basis split into real columns V_re, V_im with
/// coefficients z and iz. `None` when ‖V‖‖V⁻¹‖ is too large.
fn general_state_expansion(
    a: &DMatrix<f64>,
    b: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Option<Evaluator>> {
    let dim = a.nrows();
    let (lambda, v) = linalg::eigen(a)?;
    let Ok(v_inv) = linalg::solve_complex(&v, &DMatrix::identity(dim, dim)) else {
        return Ok(None);
    };
    let cond = v.norm() * v_inv.norm();
    if !(cond.is_finite() && cond <= EIGEN_CONDITION_LIMIT) {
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

/// Modal coordinates when M, K are symmetric and M positive definite
/// (Φ M-orthonormal, gains g = ΦᵀF): superposition when ΦᵀCΦ is diagonal
/// (no damping, Rayleigh, modal, or proportional dashpots), the low-rank
/// coupling when C touches few DOFs; otherwise the coupled modal data
/// ([`Modal::Coupled`]). `None` when M, K are not a symmetric definite pair.
fn modal_expansion(
    model: &Model,
    force: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Option<Modal>> {
    if !model.is_symmetric() {
        return Ok(None);
    }
    let Some((lambda, phi)) = linalg::sym_gen_eigen(&model.stiffness, &model.mass)? else {
        return Ok(None);
    };
    let n = model.dofs();
    let gain: Vec<C64> = (0..n)
        .map(|r| {
            phi.column(r)
                .iter()
                .zip(force.iter())
                .map(|(p, f)| f * *p)
                .sum()
        })
        .collect();
    let basis = DMatrix::from_fn(outputs.len(), n, |o, r| phi[(outputs[o], r)]);
    let (method, coefficients) = match &model.damping {
        None => (
            Method::ModalSuperposition,
            modes(&lambda, vec![0.0; n], &gain),
        ),
        Some(c) => match low_rank(c, &phi) {
            Some((u, s)) => {
                let cm = |i: usize, j: usize| {
                    (0..s.len())
                        .map(|a| s[a] * u[(i, a)] * u[(j, a)])
                        .sum::<f64>()
                };
                let diag: Vec<f64> = (0..n).map(|i| cm(i, i)).collect();
                if off_diagonal_is_negligible(n, &diag, cm) {
                    (Method::ModalSuperposition, modes(&lambda, diag, &gain))
                } else {
                    let l = LowRank {
                        lambda,
                        gain,
                        u,
                        s,
                        modal_damping: diag,
                    };
                    (Method::LowRankDamping, Coefficients::LowRank(l))
                }
            }
            None => {
                let c_phi = linalg::matmul(c, &phi);
                let diag: Vec<f64> = (0..n)
                    .map(|r| phi.column(r).dot(&c_phi.column(r)))
                    .collect();
                if model.damping_kind == DampingKind::General {
                    let full = linalg::matmul(&phi.transpose(), &c_phi);
                    if !off_diagonal_is_negligible(n, &diag, |i, j| full[(i, j)]) {
                        return Ok(Some(Modal::Coupled(Coupled {
                            lambda,
                            phi,
                            gain,
                            d: full,
                        })));
                    }
                }
                (Method::ModalSuperposition, modes(&lambda, diag, &gain))
            }
        },
    };
    Ok(Some(Modal::Reduced(Evaluator::Expansion {
        method,
        basis,
        coefficients,
    })))
}

/// What the undamped modes give: the reduced system, or the modal data of
/// a damping that couples the modes.
enum Modal {
    Reduced(Evaluator),
    Coupled(Coupled),
}

/// Undamped eigenvalues ωᵣ², M-orthonormal shapes Φ, gains g = ΦᵀF and
/// D = ΦᵀCΦ with off-diagonal entries that matter.
struct Coupled {
    lambda: Vec<f64>,
    phi: DMatrix<f64>,
    gain: Vec<C64>,
    d: DMatrix<f64>,
}

/// One [`Term::Mode`] per mode.
fn modes(lambda: &[f64], damping: Vec<f64>, gain: &[C64]) -> Coefficients {
    Coefficients::Terms(
        (0..lambda.len())
            .map(|r| Term::Mode {
                lambda: lambda[r],
                damping: damping[r],
                gain: gain[r],
            })
            .collect(),
    )
}

/// Whether the largest off-diagonal |c̃ᵢⱼ| is below CLASSICAL_TOLERANCE
/// times the largest entry.
fn off_diagonal_is_negligible(n: usize, diag: &[f64], c: impl Fn(usize, usize) -> f64) -> bool {
    let mut off = 0.0f64;
    let mut scale = diag.iter().fold(0.0f64, |a, d| a.max(d.abs()));
    for j in 0..n {
        for i in 0..j {
            let v = c(i, j).abs();
            off = off.max(v);
            scale = scale.max(v);
        }
    }
    off <= CLASSICAL_TOLERANCE * scale.max(f64::MIN_POSITIVE)
}

/// C = U diag(s) Uᵀ from the DOFs C touches, when they are few (at most
/// n/8, or one): the eigen-decomposition of that block, eigenvalues below
/// 10⁻¹³ of the largest dropped; returns Ũ = ΦᵀU (n × r) and s.
fn low_rank(c: &DMatrix<f64>, phi: &DMatrix<f64>) -> Option<(DMatrix<f64>, Vec<f64>)> {
    let n = c.nrows();
    let touched: Vec<usize> = (0..n)
        .filter(|&i| c.row(i).iter().any(|&v| v != 0.0))
        .collect();
    if touched.is_empty() || touched.len() > (n / 8).max(1) {
        return None;
    }
    let block = DMatrix::from_fn(touched.len(), touched.len(), |a, b| {
        c[(touched[a], touched[b])]
    });
    let (sigma, w) = linalg::sym_eigen(&block).ok()?;
    let big = sigma.iter().fold(0.0f64, |a, s| a.max(s.abs()));
    let kept: Vec<usize> = (0..sigma.len())
        .filter(|&k| sigma[k].abs() > 1e-13 * big)
        .collect();
    let u = DMatrix::from_fn(n, kept.len(), |r, a| {
        touched
            .iter()
            .enumerate()
            .map(|(p, &i)| phi[(i, r)] * w[(p, kept[a])])
            .sum()
    });
    Some((u, kept.iter().map(|&k| sigma[k]).collect()))
}

impl Evaluator {
    /// Which method this is.
    pub fn method(&self) -> Method {
        match self {
            Evaluator::Expansion { method, .. } => *method,
            Evaluator::Hessenberg { .. } => Method::Hessenberg,
        }
    }

    /// Complex displacement amplitudes at the outputs, `None` where the
    /// system is singular (undamped, driven exactly at an excited mode).
    pub fn at(&self, omega: f64) -> Option<Vec<C64>> {
        let (b, z) = self.factors_at(omega)?;
        Some((0..b.nrows()).map(|o| row_times(b, o, &z)).collect())
    }

    /// The displacement amplitude at output `o` alone: O(columns) for an
    /// expansion (O(n r²) low-rank), one O(N²) solve for Hessenberg.
    pub fn at_output(&self, o: usize, omega: f64) -> Option<C64> {
        let (b, z) = self.factors_at(omega)?;
        Some(row_times(b, o, &z))
    }

    /// Output `o` alone, ready to be evaluated many times at ω ≤ `omega_max`
    /// (the resonance search).
    pub fn output(&self, o: usize, omega_max: f64) -> OutputResponse<'_> {
        let fractions = match self {
            Evaluator::Expansion {
                basis,
                coefficients: Coefficients::Terms(terms),
                ..
            } => Fractions::of(basis, terms, o, omega_max),
            _ => None,
        };
        OutputResponse {
            eval: self,
            output: o,
            fractions,
        }
    }

    /// The evaluator for the resonance search, when it is not this one: the
    /// low-rank path's complex modes (of the state form in modal
    /// coordinates, D = ŨSŨᵀ) once [`expansion_pays`] for these outputs,
    /// since Woodbury costs O(n r²) per output and frequency where the
    /// complex modes' partial fractions cost O(n); `None` otherwise, when
    /// the eigendecomposition (which cannot stop at the deadline) would not
    /// end before it, or when an eigenvalue is ill-conditioned.
    fn for_refinement(
        &self,
        outputs: usize,
        deadline: &Deadline,
    ) -> SolverResult<Option<Evaluator>> {
        let Evaluator::Expansion {
            basis,
            coefficients: Coefficients::LowRank(l),
            ..
        } = self
        else {
            return Ok(None);
        };
        let n = l.lambda.len();
        if !expansion_pays(n, l.s.len(), outputs)
            // twice the estimate, as a margin
            || !deadline.allows(Duration::from_secs_f64(
                2.0 * STATE_EIGEN_SECONDS_PER_N3 * (2 * n).pow(3) as f64,
            ))
        {
            return Ok(None);
        }
        let us = DMatrix::from_fn(l.u.nrows(), l.u.ncols(), |i, a| l.u[(i, a)] * l.s[a]);
        let coupled = Coupled {
            lambda: l.lambda.clone(),
            phi: basis.clone(),
            gain: l.gain.clone(),
            d: linalg::matmul(&us, &l.u.transpose()),
        };
        modal_state_expansion(&coupled, &(0..outputs).collect::<Vec<_>>())
    }

    /// X = B z(ω): the expansion's basis and coefficients, or the output
    /// rows of Q and (iωI − H)⁻¹Qᵀb.
    fn factors_at(&self, omega: f64) -> Option<(&DMatrix<f64>, Vec<C64>)> {
        match self {
            Evaluator::Expansion {
                basis,
                coefficients,
                ..
            } => Some((basis, coefficients.at(omega)?)),
            Evaluator::Hessenberg { h, q_out, c } => {
                Some((q_out, solve_shifted(h, &[C64::new(0.0, omega)], c).pop()??))
            }
        }
    }
}

/// Σₖ B_ok zₖ.
fn row_times(b: &DMatrix<f64>, o: usize, z: &[C64]) -> C64 {
    z.iter().enumerate().map(|(k, zk)| zk * b[(o, k)]).sum()
}

/// Seconds per N³ of the N × N state eigendecomposition on this machine
/// (N = 400: 62 ms, N = 600: 171 ms; benches/mdof.rs `general_eigen`).
const STATE_EIGEN_SECONDS_PER_N3: f64 = 1e-9;

/// Whether the resonance search over `outputs` DOFs of an n-DOF model
/// with damping of rank r costs more by Woodbury than by the complex
/// modes. Up to 2n extrema per output, ~15 evaluations each; one costs
/// ~12 ns · n(1 + r²) by Woodbury, ~0.27 ns · 2n as partial fractions,
/// after an eigendecomposition of [`STATE_EIGEN_SECONDS_PER_N3`] · (2n)³
/// (n = 200, this machine: 4.8 µs, 0.11 µs, 60 ms). Measured (n = 200, all outputs, 400-point
/// grid): Woodbury's search took 3.8 s (r = 1), 16.6 s (5) and 121 s
/// (25); on the complex modes, eigendecomposition included, 0.73 s
/// (r = 1, criterion).
fn expansion_pays(n: usize, r: usize, outputs: usize) -> bool {
    let (n, r) = (n as f64, r as f64);
    let evaluations = outputs as f64 * 2.0 * n * 15.0;
    let woodbury = evaluations * 12.0 * n * (1.0 + r * r);
    let eigen_ns = STATE_EIGEN_SECONDS_PER_N3 * 1e9 * (2.0 * n).powi(3);
    let modes = eigen_ns + evaluations * 0.27 * 2.0 * n;
    woodbury > modes
}

/// One output of an expansion of independent terms as partial fractions,
/// X_o(ω) = Σⱼ rⱼ / (αⱼ − γⱼω² + i(βⱼ + δⱼω)):
/// - a mode: r = B_or gᵣ over λᵣ − ω² + iωdᵣ (5.6.5);
/// - a pole: r = B_ok ρ s over iω − μ;
/// - a conjugate pair in columns k, k+1, B_ok(u + ũ) + B_o,k+1·i(u − ũ) with
///   u = s/(iω − μ), ũ = s̃/(iω − μ̄): the poles μ and μ̄ with residues
///   s(B_ok + iB_o,k+1) and s̃(B_ok − iB_o,k+1).
///
/// Each fraction costs one real reciprocal, r·d̄/|d|², four at a time in
/// AVX2 registers where the CPU has them, where [`Evaluator::at_output`]
/// takes a complex division per column (two per pair); the resonance
/// search evaluates single outputs thousands of times.
pub struct Fractions {
    blocks: Vec<FractionBlock>,
}

/// Lanes per block of [`Fractions`]: one AVX2 register of f64.
const LANES: usize = 4;

/// [`LANES`] fractions side by side; padding has r = 0 over d = 1.
#[derive(Clone, Copy)]
struct FractionBlock {
    alpha: [f64; LANES],
    gamma: [f64; LANES],
    beta: [f64; LANES],
    delta: [f64; LANES],
    r_re: [f64; LANES],
    r_im: [f64; LANES],
}

const PADDING: FractionBlock = FractionBlock {
    alpha: [1.0; LANES],
    gamma: [0.0; LANES],
    beta: [0.0; LANES],
    delta: [0.0; LANES],
    r_re: [0.0; LANES],
    r_im: [0.0; LANES],
};

/// Coefficients and residues up to this size keep |d|² and r·d̄ finite for
/// every ω up to the same bound.
const FRACTION_RANGE: f64 = 1e150;

/// |d|² below this counts as too near a pole for the fast path (subnormal
/// range, or an exact zero).
const FRACTION_FLOOR: f64 = 1e-280;

impl Fractions {
    /// Output `o` of `terms` with basis `b`, for ω ≤ `omega_max`; `None`
    /// when a coefficient is too large for the products to stay finite.
    fn of(b: &DMatrix<f64>, terms: &[Term], o: usize, omega_max: f64) -> Option<Fractions> {
        let w = omega_max.abs().max(1.0);
        let fits = |x: f64, scale: f64| x.abs() * scale <= FRACTION_RANGE;
        let mut blocks = Vec::new();
        let mut count = 0;
        let mut ok = true;
        let mut push = |alpha: f64, gamma: f64, beta: f64, delta: f64, r: C64| {
            if r == ZERO {
                return;
            }
            ok &= fits(alpha, 1.0)
                && fits(beta, 1.0)
                && fits(gamma, w * w)
                && fits(delta, w)
                && fits(r.re, 1.0)
                && fits(r.im, 1.0);
            let l = count % LANES;
            if l == 0 {
                blocks.push(PADDING);
            }
            let blk: &mut FractionBlock = blocks.last_mut().expect("pushed above");
            (blk.alpha[l], blk.gamma[l], blk.beta[l], blk.delta[l]) = (alpha, gamma, beta, delta);
            (blk.r_re[l], blk.r_im[l]) = (r.re, r.im);
            count += 1;
        };
        let i = C64::new(0.0, 1.0);
        let mut k = 0;
        while k < terms.len() {
            match terms[k] {
                Term::Mode {
                    lambda,
                    damping,
                    gain,
                } => push(lambda, 1.0, 0.0, damping, gain * b[(o, k)]),
                Term::Pole { mu, s, rho } => push(-mu.re, 0.0, -mu.im, 1.0, rho * s * b[(o, k)]),
                Term::Pair {
                    mu,
                    s,
                    s_conj,
                    imaginary: false,
                } if k + 1 < terms.len() => {
                    let (re, im) = (b[(o, k)], b[(o, k + 1)]);
                    push(-mu.re, 0.0, -mu.im, 1.0, s * (re + i * im));
                    push(-mu.re, 0.0, mu.im, 1.0, s_conj * (re - i * im));
                    k += 1;
                }
                Term::Pair { .. } => return None,
            }
            k += 1;
        }
        ok.then_some(Fractions { blocks })
    }

    /// X_o(ω); `None` when some |d|² is below [`FRACTION_FLOOR`] (then the
    /// caller divides exactly).
    pub fn at(&self, omega: f64) -> Option<C64> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { self.at_avx2(omega) };
        }
        self.sum(omega)
    }

    /// [`Fractions::sum`] in AVX2 registers (the compiler keeps the
    /// reciprocals scalar otherwise).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn at_avx2(&self, omega: f64) -> Option<C64> {
        use std::arch::x86_64::*;
        // SAFETY: each load reads one [f64; LANES] = 4 doubles of a block.
        let load = |x: &[f64; LANES]| unsafe { _mm256_loadu_pd(x.as_ptr()) };
        let (w, w2, one) = (
            _mm256_set1_pd(omega),
            _mm256_set1_pd(omega * omega),
            _mm256_set1_pd(1.0),
        );
        let (mut re, mut im) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let mut floor = _mm256_set1_pd(f64::INFINITY);
        for blk in &self.blocks {
            let a = _mm256_fnmadd_pd(load(&blk.gamma), w2, load(&blk.alpha));
            let b = _mm256_fmadd_pd(load(&blk.delta), w, load(&blk.beta));
            let q = _mm256_fmadd_pd(a, a, _mm256_mul_pd(b, b));
            floor = _mm256_min_pd(floor, q);
            let inv = _mm256_div_pd(one, q);
            let (r_re, r_im) = (load(&blk.r_re), load(&blk.r_im));
            let x_re = _mm256_fmadd_pd(r_re, a, _mm256_mul_pd(r_im, b));
            let x_im = _mm256_fmsub_pd(r_im, a, _mm256_mul_pd(r_re, b));
            re = _mm256_fmadd_pd(x_re, inv, re);
            im = _mm256_fmadd_pd(x_im, inv, im);
        }
        let lanes = |v: __m256d| {
            let mut out = [0.0; LANES];
            // SAFETY: stores 4 doubles into a [f64; 4].
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
            out
        };
        (lanes(floor).iter().all(|&q| q >= FRACTION_FLOOR))
            .then(|| C64::new(lanes(re).iter().sum(), lanes(im).iter().sum()))
    }

    /// Σ r·d̄/|d|² with d = α − γω² + i(β + δω), lane by lane.
    fn sum(&self, omega: f64) -> Option<C64> {
        let w2 = omega * omega;
        let (mut re, mut im, mut floor) = ([0.0; LANES], [0.0; LANES], [f64::INFINITY; LANES]);
        for blk in &self.blocks {
            for l in 0..LANES {
                let a = blk.alpha[l] - blk.gamma[l] * w2;
                let b = blk.beta[l] + blk.delta[l] * omega;
                let q = a * a + b * b;
                floor[l] = floor[l].min(q);
                re[l] += (blk.r_re[l] * a + blk.r_im[l] * b) / q;
                im[l] += (blk.r_im[l] * a - blk.r_re[l] * b) / q;
            }
        }
        (floor.iter().all(|&q| q >= FRACTION_FLOOR))
            .then(|| C64::new(re.iter().sum(), im.iter().sum()))
    }
}

/// One output's response, by partial fractions where the expansion has
/// independent terms, else by [`Evaluator::at_output`].
pub struct OutputResponse<'a> {
    eval: &'a Evaluator,
    output: usize,
    fractions: Option<Fractions>,
}

impl OutputResponse<'_> {
    /// X_o(ω); `None` where the system is singular.
    pub fn at(&self, omega: f64) -> Option<C64> {
        self.fractions
            .as_ref()
            .and_then(|f| f.at(omega))
            .or_else(|| self.eval.at_output(self.output, omega))
    }
}

/// Multiplies a displacement response by (iω)ᵖ: velocity (p = 1) or
/// acceleration (p = 2).
pub fn derivative(x: C64, omega: f64, p: i32) -> C64 {
    x * C64::new(0.0, omega).powi(p)
}

/// X = B·Z for a block of frequencies: the expansion's basis and
/// coefficients zₖ(ωⱼ), or the output rows of Q and
/// (iωⱼI − H)⁻¹Qᵀb (one O(N²) solve each); `None` where singular.
fn block_factors<'a>(
    eval: &'a Evaluator,
    chunk: &[f64],
) -> (&'a DMatrix<f64>, Vec<Option<Vec<C64>>>) {
    match eval {
        Evaluator::Expansion {
            basis,
            coefficients,
            ..
        } => (basis, chunk.iter().map(|&w| coefficients.at(w)).collect()),
        Evaluator::Hessenberg { h, q_out, c } => {
            let shifts: Vec<C64> = chunk.iter().map(|&w| C64::new(0.0, w)).collect();
            (q_out, solve_shifted(h, &shifts, c))
        }
    }
}

/// The responses `[output][frequency]` on a grid, as two real matrix
/// products per block of frequencies: X = B·(Z_re + iZ_im), with B the
/// expansion's basis and Z_kj = zₖ(ω_j), or B the output rows of Q and
/// Z_j = (iω_jI − H)⁻¹Qᵀb (Hessenberg, one O(N²) solve per frequency).
pub fn evaluate(
    eval: &Evaluator,
    omegas: &[f64],
    outputs: usize,
    p: i32,
    deadline: &Deadline,
) -> SolverResult<Vec<Vec<Option<C64>>>> {
    let mut out = vec![Vec::with_capacity(omegas.len()); outputs];
    const BLOCK: usize = 256;
    for chunk in omegas.chunks(BLOCK) {
        deadline.check()?;
        let (basis, columns) = block_factors(eval, chunk);
        let rows = basis.ncols();
        let mut z_re = DMatrix::<f64>::zeros(rows, chunk.len());
        let mut z_im = DMatrix::<f64>::zeros(rows, chunk.len());
        for (j, z) in columns.iter().enumerate() {
            for (k, c) in z.iter().flatten().enumerate() {
                (z_re[(k, j)], z_im[(k, j)]) = (c.re, c.im);
            }
        }
        let (x_re, x_im) = (linalg::matmul(basis, &z_re), linalg::matmul(basis, &z_im));
        for (j, &w) in chunk.iter().enumerate() {
            for (o, series) in out.iter_mut().enumerate() {
                let x = C64::new(x_re[(o, j)], x_im[(o, j)]);
                series.push(columns[j].is_some().then(|| derivative(x, w, p)));
            }
        }
    }
    Ok(out)
}

/// A located resonance or anti-resonance of one output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// Index into the outputs.
    pub output: usize,
    pub omega: f64,
    /// Amplitude there; `None` at an undamped resonance (infinite).
    pub amplitude: Option<f64>,
    /// The response here is rounding noise ([`NOISE`]), not a physical
    /// peak or notch.
    pub at_noise: bool,
}

/// |X| below this fraction of Σₖ|B_ok zₖ|, the terms it is summed from, is
/// rounding noise: cancellation leaves at most ~10⁷ ε of that sum (eigenvector
/// errors included, up to the condition limit) as signal.
pub const NOISE: f64 = 1e-9;

/// Resonances (interior maxima of |X|) and anti-resonances (interior
/// minima), each refined by Brent's method between the neighbouring
/// grid points; every oscillatory mode (or conjugate pole pair) is also a
/// candidate, searched within ωₙ(1 ± 3ζ), so a peak between coarse grid
/// points is found. For an undamped system the resonances are the natural
/// frequencies in the grid's range and the anti-resonances the sign changes
/// of the real response, found by bisection.
///
/// A window holding [`RESOLVED`] grid points or more is left to the grid
/// search, which finds that peak anyway. Each output is evaluated through
/// [`Evaluator::output`] (partial fractions where the terms are
/// independent); the low-rank path searches on its complex modes when they
/// pay ([`Evaluator::for_refinement`]). The deadline is checked per output
/// and per window. A grid extremum whose three grid points are all
/// rounding noise ([`NoiseFloor`]) is reported at its grid point, marked
/// and unrefined: refining noise finds more noise (how many there are:
/// docs/BENCHMARKS.md).
pub fn extrema(
    eval: &Evaluator,
    omegas: &[f64],
    responses: &[Vec<Option<C64>>],
    p: i32,
    deadline: &Deadline,
) -> SolverResult<(Vec<Extremum>, Vec<Extremum>)> {
    let refined = eval.for_refinement(responses.len(), deadline)?;
    search_extrema(
        eval,
        refined.as_ref().unwrap_or(eval),
        omegas,
        responses,
        p,
        deadline,
    )
}

/// [`extrema`] with the grid's evaluator `eval` (its rounding-noise floor)
/// and `search` for the peak windows and the refinement.
fn search_extrema(
    eval: &Evaluator,
    search: &Evaluator,
    omegas: &[f64],
    responses: &[Vec<Option<C64>>],
    p: i32,
    deadline: &Deadline,
) -> SolverResult<(Vec<Extremum>, Vec<Extremum>)> {
    let mut res = Vec::new();
    let mut anti = Vec::new();
    let mut sorted = omegas.to_vec();
    sorted.sort_by(f64::total_cmp);
    let points_within =
        |a: f64, b: f64| sorted.partition_point(|&w| w <= b) - sorted.partition_point(|&w| w < a);
    let (lo, hi) = omegas
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
            (a.min(w), b.max(w))
        });
    let floor = NoiseFloor::of(eval, omegas, responses, p, deadline)?;
    // grid extrema on rounding noise, reported where the grid has them
    let (mut noisy_res, mut noisy_anti) = (Vec::new(), Vec::new());
    for (o, series) in responses.iter().enumerate() {
        deadline.check()?;
        if let Some(poles) = undamped_poles(search, o) {
            for &w in poles.iter().filter(|&&w| w >= lo && w <= hi) {
                res.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude: None,
                    at_noise: false,
                });
            }
            undamped_zeros(search, omegas, o, p, &mut anti);
            continue;
        }
        let output = search.output(o, hi);
        let amp = |w: f64| output.at(w).map(|x| derivative(x, w, p).norm());
        // this output's peaks so far are res[first..]
        let first = res.len();
        let mut push_peak = |w: f64, amplitude: Option<f64>| {
            if !res[first..]
                .iter()
                .any(|e: &Extremum| (e.omega - w).abs() <= 1e-6 * w)
            {
                res.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude,
                    at_noise: false,
                });
            }
        };
        // the grid's own windows too (the low-rank path's undamped modes
        // with their modal damping): each set holds peaks the other misses
        let mut windows = peak_windows(search, o);
        if !std::ptr::eq(eval, search) {
            windows.extend(peak_windows(eval, o));
        }
        for (w, delta) in windows {
            if w < lo || w > hi {
                continue;
            }
            let (a, b) = ((w * (1.0 - delta)).max(lo), (w * (1.0 + delta)).min(hi));
            if points_within(w * (1.0 - delta), w * (1.0 + delta)) >= RESOLVED {
                continue;
            }
            deadline.check()?;
            let peak = brent(|x| amp(x).unwrap_or(0.0), a, b, true, EXTREMUM_TOLERANCE);
            let (Some(pa), Some(ea), Some(eb)) = (amp(peak), amp(a), amp(b)) else {
                continue;
            };
            if pa > ea * (1.0 + 1e-12) && pa > eb * (1.0 + 1e-12) {
                push_peak(peak, Some(pa));
            }
        }
        let a: Vec<Option<f64>> = series.iter().map(|x| x.map(|v| v.norm())).collect();
        for k in 1..a.len().saturating_sub(1) {
            let (Some(l), Some(m), Some(r)) = (a[k - 1], a[k], a[k + 1]) else {
                continue;
            };
            let (wl, wr) = (omegas[k - 1], omegas[k + 1]);
            if (m > l && m >= r) || (m < l && m <= r) {
                deadline.check()?;
            }
            let wm = omegas[k];
            if (k - 1..=k + 1).all(|j| floor.at_grid_point(o, j)) {
                // rounding noise: refining it finds more noise
                let e = Extremum {
                    output: o,
                    omega: wm,
                    amplitude: Some(m),
                    at_noise: true,
                };
                if m > l && m >= r {
                    noisy_res.push(e);
                } else if m < l && m <= r {
                    noisy_anti.push(e);
                }
            } else if m > l && m >= r {
                let w = brent(|w| amp(w).unwrap_or(0.0), wl, wr, true, EXTREMUM_TOLERANCE);
                push_peak(w, amp(w));
            } else if m < l && m <= r {
                let least = |w| amp(w).unwrap_or(f64::INFINITY);
                let w = brent(least, wl, wr, false, EXTREMUM_TOLERANCE);
                anti.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude: amp(w),
                    at_noise: false,
                });
            }
        }
    }
    for (e, peak) in res
        .iter_mut()
        .map(|e| (e, true))
        .chain(anti.iter_mut().map(|e| (e, false)))
    {
        e.at_noise = floor.covers(e, peak);
    }
    res.append(&mut noisy_res);
    anti.append(&mut noisy_anti);
    let key = |e: &Extremum| (e.output, e.omega);
    res.sort_by(|a, b| key(a).0.cmp(&key(b).0).then(a.omega.total_cmp(&b.omega)));
    anti.sort_by(|a, b| key(a).0.cmp(&key(b).0).then(a.omega.total_cmp(&b.omega)));
    Ok((res, anti))
}

/// Where each output's grid response is rounding noise: |X_o(ωⱼ)| <
/// [`NOISE`]·ωⱼᵖ Σₖ|B_ok zₖ(ωⱼ)|, the sums taken for the whole grid as one
/// matrix product |B|·|Z| per block of frequencies ([`block_factors`]: for
/// the Hessenberg path B is Q's output rows and Z the shifted solves, which
/// this pass repeats once, O(N²) per frequency).
struct NoiseFloor {
    /// The grid, ascending.
    sorted: Vec<f64>,
    /// NOISE·ωⱼᵖ Σₖ|B_ok zₖ(ωⱼ)| at the j-th frequency of `sorted`.
    floor: DMatrix<f64>,
    /// Whether |X_o(ωⱼ)| is below it.
    noise: DMatrix<bool>,
    /// The position in `sorted` of each grid point.
    rank: Vec<usize>,
}

impl NoiseFloor {
    fn of(
        eval: &Evaluator,
        omegas: &[f64],
        responses: &[Vec<Option<C64>>],
        p: i32,
        deadline: &Deadline,
    ) -> SolverResult<NoiseFloor> {
        let mut order: Vec<usize> = (0..omegas.len()).collect();
        order.sort_by(|&a, &b| omegas[a].total_cmp(&omegas[b]));
        let sorted: Vec<f64> = order.iter().map(|&j| omegas[j]).collect();
        let mut floor = DMatrix::<f64>::zeros(responses.len(), sorted.len());
        // in blocks of frequencies, as in `evaluate`, so that |Z| stays small
        const BLOCK: usize = 256;
        let mut b_abs = None;
        for start in (0..sorted.len()).step_by(BLOCK) {
            deadline.check()?;
            let block = &sorted[start..(start + BLOCK).min(sorted.len())];
            let (basis, columns) = block_factors(eval, block);
            let b_abs = b_abs.get_or_insert_with(|| basis.abs());
            let mut z_abs = DMatrix::<f64>::zeros(basis.ncols(), block.len());
            for (j, column) in columns.into_iter().enumerate() {
                match column {
                    Some(z) => z_abs
                        .column_mut(j)
                        .iter_mut()
                        .zip(&z)
                        .for_each(|(a, zk)| *a = zk.norm()),
                    None => z_abs.column_mut(j).fill(f64::NAN), // singular: not noise
                }
            }
            let sums = linalg::matmul(b_abs, &z_abs);
            for (j, &w) in block.iter().enumerate() {
                floor
                    .column_mut(start + j)
                    .copy_from(&(sums.column(j) * (NOISE * w.powi(p))));
            }
        }
        let noise = DMatrix::from_fn(responses.len(), sorted.len(), |o, j| {
            responses[o][order[j]].is_some_and(|x| x.norm() < floor[(o, j)])
        });
        let mut rank = vec![0; order.len()];
        for (position, &j) in order.iter().enumerate() {
            rank[j] = position;
        }
        Ok(NoiseFloor {
            sorted,
            floor,
            noise,
            rank,
        })
    }

    /// Whether output `o` is rounding noise at the grid's j-th point.
    fn at_grid_point(&self, o: usize, j: usize) -> bool {
        self.noise[(o, self.rank[j])]
    }

    /// Whether an extremum sits on noise: at both neighbouring grid points,
    /// and, for a peak (a notch is small by nature), with an amplitude below
    /// both neighbours' floors. An undamped resonance (infinite) never does.
    fn covers(&self, e: &Extremum, peak: bool) -> bool {
        let n = self.sorted.len();
        let Some(amplitude) = e.amplitude else {
            return false;
        };
        if n == 0 {
            return false;
        }
        let k = self.sorted.partition_point(|&w| w < e.omega);
        [k.saturating_sub(1), k.min(n - 1)]
            .iter()
            .all(|&j| self.noise[(e.output, j)] && (!peak || amplitude < self.floor[(e.output, j)]))
    }
}

/// Grid points within a peak window ωₙ(1 ± 3ζ) from which the grid alone
/// resolves the peak.
const RESOLVED: usize = 8;

/// The natural frequencies that output `o` resonates at when the expansion
/// is modal and undamped; `None` otherwise.
fn undamped_poles(eval: &Evaluator, o: usize) -> Option<Vec<f64>> {
    let Evaluator::Expansion {
        basis,
        coefficients: Coefficients::Terms(terms),
        ..
    } = eval
    else {
        return None;
    };
    let mut poles = Vec::new();
    for (k, t) in terms.iter().enumerate() {
        match *t {
            Term::Mode {
                lambda,
                damping: 0.0,
                gain,
            } => {
                if lambda > 0.0 && gain != ZERO && basis[(o, k)] != 0.0 {
                    poles.push(lambda.sqrt());
                }
            }
            _ => return None,
        }
    }
    Some(poles)
}

/// (ωₙ, relative half-width) of every oscillatory term output `o` sees.
fn peak_windows(eval: &Evaluator, o: usize) -> Vec<(f64, f64)> {
    let Evaluator::Expansion {
        basis,
        coefficients,
        ..
    } = eval
    else {
        return Vec::new();
    };
    let terms = match coefficients {
        Coefficients::Terms(terms) => terms,
        Coefficients::LowRank(l) => {
            // the undamped modes, with their modal damping as the width
            return (0..l.lambda.len())
                .filter(|&r| basis[(o, r)] != 0.0)
                .filter_map(|r| {
                    Term::Mode {
                        lambda: l.lambda[r],
                        damping: l.modal_damping[r],
                        gain: l.gain[r],
                    }
                    .peak_window()
                })
                .collect();
        }
    };
    terms
        .iter()
        .enumerate()
        .filter_map(|(k, t)| {
            let seen = basis[(o, k)] != 0.0
                || (matches!(t, Term::Pair { .. }) && basis[(o, k + 1)] != 0.0);
            t.peak_window().filter(|_| seen)
        })
        .collect()
}

/// Undamped anti-resonances of output `o`: X is real, so (iω)ᵖX is real
/// (p even) or imaginary (p odd); its zeros are sign changes away from the
/// poles of any output, found by bisection.
fn undamped_zeros(eval: &Evaluator, omegas: &[f64], o: usize, p: i32, anti: &mut Vec<Extremum>) {
    let Evaluator::Expansion {
        coefficients: Coefficients::Terms(terms),
        ..
    } = eval
    else {
        return;
    };
    let poles: Vec<f64> = terms
        .iter()
        .filter_map(|t| match *t {
            Term::Mode { lambda, gain, .. } if lambda > 0.0 && gain != ZERO => Some(lambda.sqrt()),
            _ => None,
        })
        .collect();
    let (lo, hi) = omegas
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
            (a.min(w), b.max(w))
        });
    let signed = |w: f64| {
        eval.at_output(o, w).map_or(f64::NAN, |x| {
            let d = derivative(x, w, p);
            if p % 2 == 1 { d.im } else { d.re }
        })
    };
    for k in 1..omegas.len() {
        let (a, b) = (omegas[k - 1].min(omegas[k]), omegas[k - 1].max(omegas[k]));
        // split the interval at the poles, stepping just off each one
        let mut knots = vec![a];
        for &w in poles.iter().filter(|&&w| w >= a && w <= b) {
            knots.push(w * (1.0 - 1e-12));
            knots.push(w * (1.0 + 1e-12));
        }
        knots.push(b);
        knots.retain(|&w| w >= a && w <= b);
        knots.sort_by(f64::total_cmp);
        for pair in knots.windows(2) {
            if poles.iter().any(|&w| w >= pair[0] && w <= pair[1]) {
                continue; // straddles a pole: the sign flips through infinity
            }
            if let Some(w) = bisect(signed, pair[0], pair[1])
                && w > lo
                && w < hi
                && !anti
                    .iter()
                    .any(|e: &Extremum| e.output == o && (e.omega - w).abs() <= 1e-12 * w)
            {
                anti.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude: eval.at_output(o, w).map(|x| derivative(x, w, p).norm()),
                    at_noise: false,
                });
            }
        }
    }
}

/// Relative precision of a located extremum: near an optimum |X| is flat
/// to second order, so ω is only resolved to about √ε of the function.
const EXTREMUM_TOLERANCE: f64 = 1e-9;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::mdof::forced::{complex_force, steady_state};
    use crate::solver::mdof::model::{Spring, assemble};

    fn chain(n: usize, c: f64, c_first_only: bool) -> Model {
        let mut springs = vec![Spring {
            i: 0,
            j: None,
            stiffness: 1.0,
            damping: c,
        }];
        for i in 0..n - 1 {
            let d = if c_first_only { 0.0 } else { c };
            springs.push(Spring {
                i,
                j: Some(i + 1),
                stiffness: 1.0 + 0.1 * i as f64,
                damping: d,
            });
        }
        let masses: Vec<f64> = (0..n).map(|i| 1.0 + 0.2 * i as f64).collect();
        assemble(&masses, &springs)
    }

    /// 5.6.4's undamped chain: wall – k – m – k – m – k – wall, k = m = 1.
    fn two_equal_masses() -> Model {
        let spring = |i, j| Spring {
            i,
            j,
            stiffness: 1.0,
            damping: 0.0,
        };
        assemble(
            &[1.0, 1.0],
            &[spring(0, None), spring(0, Some(1)), spring(1, None)],
        )
    }

    fn check_against_direct(model: &Model, expect: Method) {
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let e = reduce(model, &f, &outputs).unwrap();
        assert_eq!(e.method(), expect);
        for w in [0.05, 0.7, 1.31, 2.9] {
            let direct = steady_state(model, &f, w).unwrap();
            let got = e.at(w).unwrap();
            for o in 0..n {
                assert!(
                    (got[o] - direct[o]).norm() <= 1e-10 * direct[o].norm().max(1e-3),
                    "{expect:?} ω={w} dof {o}: {} vs {}",
                    got[o],
                    direct[o]
                );
            }
        }
    }

    #[test]
    fn every_method_agrees_with_pointwise_solves() {
        let mut rayleigh = chain(6, 0.0, false);
        rayleigh.add_rayleigh(0.02, 0.01);
        check_against_direct(&rayleigh, Method::ModalSuperposition);
        let mut modal = chain(5, 0.0, false);
        modal.add_modal_damping(&[0.02]).unwrap();
        check_against_direct(&modal, Method::ModalSuperposition);
        check_against_direct(&chain(7, 0.08, true), Method::LowRankDamping);
        check_against_direct(&chain(6, 0.08, false), Method::StateEigen);
        check_against_direct(&chain(4, 0.0, false), Method::ModalSuperposition);
    }

    #[test]
    fn low_rank_damping_is_exact_at_and_near_the_undamped_frequencies() {
        // one dashpot at mass 1 and one between masses 3 and 4 (rank 2);
        // Λ − ω² vanishes at each ωᵣ, where the Woodbury split must hold
        let mut model = chain(24, 0.0, false);
        for (i, j, c) in [
            (0, 0, 0.3),
            (3, 3, 0.1),
            (4, 4, 0.1),
            (3, 4, -0.1),
            (4, 3, -0.1),
        ] {
            model.damping.get_or_insert_with(|| DMatrix::zeros(24, 24))[(i, j)] += c;
        }
        model.damping_kind = DampingKind::General;
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.4; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let e = reduce(&model, &f, &outputs).unwrap();
        assert_eq!(e.method(), Method::LowRankDamping);
        let (lambda, _) = linalg::sym_gen_eigen(&model.stiffness, &model.mass)
            .unwrap()
            .unwrap();
        let mut omegas = vec![0.0, 1e-3];
        for l in lambda {
            let w = l.sqrt();
            omegas.extend([w, w * (1.0 + 1e-9), w * (1.0 - 5e-4), w * (1.0 + 2e-3)]);
        }
        for w in omegas {
            let direct = steady_state(&model, &f, w).unwrap();
            let got = e.at(w).unwrap();
            for o in 0..n {
                assert!(
                    (got[o] - direct[o]).norm() <= 1e-9 * direct.norm(),
                    "ω={w} dof {o}: {} vs {}",
                    got[o],
                    direct[o]
                );
            }
        }
    }

    #[test]
    fn state_expansion_handles_overdamped_and_non_symmetric_models() {
        // a heavy dashpot on mass 1: real (overdamped) poles beside pairs
        let heavy = chain(5, 30.0, false);
        let (lambda, _) = linalg::eigen(&state_form(&heavy).unwrap().a).unwrap();
        assert!(lambda.iter().any(|l| l.im == 0.0), "{lambda:?}");
        check_against_direct(&heavy, Method::StateEigen);
        // a follower-force-like non-symmetric K: the V⁻¹ expansion
        let mut skew = chain(4, 0.1, false);
        skew.stiffness[(0, 1)] += 0.2;
        assert!(!skew.is_symmetric());
        check_against_direct(&skew, Method::StateEigen);
    }

    /// The same expansion built from the physical state matrix A (with M
    /// and C) and from the state form in modal coordinates.
    fn both_state_expansions(model: &Model, f: &DVector<C64>, outputs: &[usize]) -> [Evaluator; 2] {
        let Some(Modal::Coupled(coupled)) = modal_expansion(model, f, outputs).unwrap() else {
            panic!("the damping should couple the modes");
        };
        let modal = modal_state_expansion(&coupled, outputs)
            .unwrap()
            .expect("modal form");
        let (a, _) = state_and_input(model, f).unwrap();
        let physical = symmetric_state_expansion(model, &a, f, outputs)
            .unwrap()
            .expect("physical form");
        [modal, physical]
    }

    #[test]
    fn modal_and_physical_state_forms_agree_with_direct_solves() {
        // light and heavy dashpots everywhere, and a free-free chain held
        // by a dashpot alone (a rigid-body mode: λᵣ = 0, unscaled in the
        // modal form; the state matrix's eigenvalue 0 is simple)
        let mut free = chain(5, 0.3, false);
        free.stiffness[(0, 0)] -= 1.0;
        let (rigid, _) = linalg::sym_gen_eigen(&free.stiffness, &free.mass)
            .unwrap()
            .unwrap();
        assert!(rigid[0].abs() < 1e-12, "{rigid:?}");
        for model in [chain(6, 0.08, false), chain(5, 30.0, false), free] {
            let n = model.dofs();
            let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
            let outputs: Vec<usize> = (0..n).collect();
            for (which, e) in both_state_expansions(&model, &f, &outputs)
                .into_iter()
                .enumerate()
            {
                assert_eq!(e.method(), Method::StateEigen);
                agrees_with_direct_solves(&model, &f, &e, &format!("form {which}, n = {n}"));
            }
        }
    }

    #[test]
    fn a_rigid_body_mode_without_damping_is_on_its_own() {
        // free-free, dashpots only between the masses: λ = 0 is a double,
        // defective eigenvalue of the state matrix (x = a + bt), which the
        // eigensolver splits into ±7·10⁻⁹ with κ ≈ 7·10⁷; the rigid-body
        // mode's row of D = ΦᵀCΦ is zero, so it is split off exactly
        let mut free = chain(5, 0.3, false);
        free.stiffness[(0, 0)] -= 1.0;
        free.damping.as_mut().unwrap()[(0, 0)] -= 0.3;
        let n = free.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let Some(Modal::Coupled(coupled)) = modal_expansion(&free, &f, &outputs).unwrap() else {
            panic!("the damping should couple the modes");
        };
        assert_eq!(
            decoupled_modes(&coupled.d).0,
            vec![0],
            "only the rigid-body mode is alone"
        );
        // the physical state form holds the defective eigenvalue and declines
        let (a, _) = state_and_input(&free, &f).unwrap();
        assert!(
            symmetric_state_expansion(&free, &a, &f, &outputs)
                .unwrap()
                .is_none()
        );
        let e = reduce(&free, &f, &outputs).unwrap();
        assert_eq!(e.method(), Method::StateEigen);
        let Evaluator::Expansion {
            coefficients: Coefficients::Terms(terms),
            ..
        } = &e
        else {
            panic!("an expansion");
        };
        assert!(
            matches!(terms[0], Term::Mode { lambda, .. } if lambda.abs() < 1e-12),
            "{:?}",
            terms[0]
        );
        agrees_with_direct_solves(&free, &f, &e, "rigid mode on its own");
        let hessenberg = reduce_by_hessenberg(&free, &f, &outputs).unwrap();
        agrees_with_direct_solves(&free, &f, &hessenberg, "Hessenberg");
        // and the extrema are those of the Hessenberg reduction, which
        // needs no eigenvectors
        let omegas: Vec<f64> = (1..120).map(|i| i as f64 * 0.025).collect();
        let found = |e: &Evaluator| {
            let grid = evaluate(e, &omegas, n, 0, &Deadline::none()).unwrap();
            extrema(e, &omegas, &grid, 0, &Deadline::none()).unwrap()
        };
        let ((res, anti), (res_h, anti_h)) = (found(&e), found(&hessenberg));
        for (ours, theirs, what) in [
            (&res, &res_h, "resonances"),
            (&anti, &anti_h, "anti-resonances"),
        ] {
            assert!(!ours.is_empty(), "{what}: none found");
            assert_eq!(ours.len(), theirs.len(), "{what}: {ours:?} vs {theirs:?}");
            for (x, y) in ours.iter().zip(theirs.iter()) {
                assert_eq!(x.output, y.output, "{what}: {x:?} vs {y:?}");
                assert!(
                    (x.omega - y.omega).abs() <= 1e-6 * y.omega,
                    "{what}: {x:?} vs {y:?}"
                );
            }
        }
    }

    #[test]
    fn the_low_rank_resonance_search_takes_the_complex_modes_when_they_pay() {
        assert!(
            !expansion_pays(200, 1, 1),
            "one output: Woodbury is cheaper"
        );
        assert!(expansion_pays(200, 1, 200) && expansion_pays(200, 25, 3));
        // a 40-mass chain with a dashpot on its first mass: low rank
        let model = chain(40, 0.2, true);
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let e = reduce(&model, &f, &outputs).unwrap();
        assert_eq!(e.method(), Method::LowRankDamping);
        let search = e
            .for_refinement(n, &Deadline::none())
            .unwrap()
            .expect("the complex modes pay for 40 outputs");
        assert_eq!(search.method(), Method::StateEigen);
        agrees_with_direct_solves(&model, &f, &search, "the low-rank model's complex modes");
        let passed = Deadline::after(Duration::ZERO);
        assert!(
            e.for_refinement(n, &passed).unwrap().is_none(),
            "no eigendecomposition that cannot end before the deadline"
        );
        // every extremum found is a local extremum of the direct solve, and
        // the search by Woodbury alone finds no strong one it lacks
        let omegas: Vec<f64> = (1..150).map(|i| i as f64 * 0.02).collect();
        let grid = evaluate(&e, &omegas, n, 0, &Deadline::none()).unwrap();
        let (res, anti) = extrema(&e, &omegas, &grid, 0, &Deadline::none()).unwrap();
        let (res_w, anti_w) = search_extrema(&e, &e, &omegas, &grid, 0, &Deadline::none()).unwrap();
        let direct = |x: &Extremum, w: f64| steady_state(&model, &f, w).unwrap()[x.output].norm();
        let largest: Vec<f64> = grid
            .iter()
            .map(|s| s.iter().flatten().map(|x| x.norm()).fold(0.0, f64::max))
            .collect();
        for (found, by_woodbury, peak) in [(&res, &res_w, true), (&anti, &anti_w, false)] {
            let strong =
                |x: &&Extremum| !x.at_noise && x.amplitude.unwrap() > 1e-6 * largest[x.output];
            assert!(found.iter().filter(strong).count() > n, "{found:?}");
            for x in found.iter().filter(strong) {
                let (at, left, right) = (
                    direct(x, x.omega),
                    direct(x, x.omega * (1.0 - 1e-6)),
                    direct(x, x.omega * (1.0 + 1e-6)),
                );
                let extremal = if peak {
                    at >= left.max(right) * (1.0 - 1e-12)
                } else {
                    at <= left.min(right) * (1.0 + 1e-12)
                };
                assert!(
                    extremal,
                    "{x:?}: |X| = {left:e}, {at:e}, {right:e} by direct solves"
                );
            }
            for y in by_woodbury.iter().filter(strong) {
                assert!(
                    found.iter().any(
                        |x| x.output == y.output && (x.omega - y.omega).abs() <= 1e-6 * y.omega
                    ),
                    "{y:?} found by Woodbury alone"
                );
            }
        }
    }

    #[test]
    fn decoupled_modes_are_the_rows_of_d_without_off_diagonal_entries() {
        let d = DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0, 0.0, 0.0, 1e-12, //
                0.0, 2.0, 0.5, 0.0, //
                0.0, 0.5, 3.0, 0.0, //
                1e-12, 0.0, 0.0, 0.0,
            ],
        );
        assert_eq!(decoupled_modes(&d), (vec![0, 3], vec![1, 2]));
        assert_eq!(
            decoupled_modes(&DMatrix::identity(2, 2)),
            (vec![0, 1], vec![])
        );
    }

    /// Every output of `e` (all DOFs) within 10⁻¹⁰ of the largest |X| of a
    /// direct complex solve, at four frequencies.
    fn agrees_with_direct_solves(model: &Model, f: &DVector<C64>, e: &Evaluator, what: &str) {
        for w in [0.05, 0.7, 1.31, 2.9] {
            let direct = steady_state(model, f, w).unwrap();
            let got = e.at(w).unwrap();
            let scale = direct.iter().fold(0.0f64, |m, x| m.max(x.norm()));
            for (o, (g, d)) in got.iter().zip(direct.iter()).enumerate() {
                assert!(
                    (g - d).norm() <= 1e-10 * scale,
                    "{what}, ω = {w}, dof {o}: {g} vs {d}"
                );
            }
        }
    }

    /// The modal data of a model whose damping couples its modes, with
    /// the linked modes' λᵣ and D.
    fn linked_modes(model: &Model) -> (Vec<f64>, DMatrix<f64>, f64) {
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let Some(Modal::Coupled(c)) = modal_expansion(model, &f, &outputs).unwrap() else {
            panic!("the damping should couple the modes");
        };
        let linked = decoupled_modes(&c.d).1;
        let lambda: Vec<f64> = linked.iter().map(|&r| c.lambda[r]).collect();
        let d = DMatrix::from_fn(linked.len(), linked.len(), |i, j| {
            c.d[(linked[i], linked[j])]
        });
        let top = c.lambda.iter().fold(0.0f64, |m, l| m.max(l.abs()));
        (lambda, d, top)
    }

    /// Every eigenvalue of `a` has one in `b` within tol·|λ| and back.
    fn same_spectrum(a: &[C64], b: &[C64], tol: f64) -> Result<(), String> {
        for (x, y, name) in [(a, b, "first"), (b, a, "second")] {
            for l in x {
                let near = y
                    .iter()
                    .map(|m| (m - l).norm())
                    .fold(f64::INFINITY, f64::min);
                if near > tol * l.norm() {
                    return Err(format!("{l} of the {name} set is {near:e} from the other"));
                }
            }
        }
        Ok(())
    }

    #[test]
    fn the_tridiagonal_route_finds_the_dense_eigensolver_s_modes() {
        for model in [
            chain(6, 0.08, false),
            chain(40, 0.05, false),
            chain(25, 0.5, false),
            chain(8, 3.0, false),
        ] {
            let n = model.dofs();
            let (lambda_r, d, top) = linked_modes(&model);
            let (tri, q) = tridiagonal_state_modes(&lambda_r, &d, top)
                .unwrap_or_else(|| panic!("n = {n}: the tridiagonal route declined"));
            let (dense, _) = dense_state_modes(&lambda_r, &d, top).unwrap().unwrap();
            assert_eq!(tri.len(), dense.len(), "n = {n}");
            same_spectrum(&tri, &dense, 1e-10).unwrap_or_else(|e| panic!("n = {n}: {e}"));
            // each pair solves λ²q + λDq + Λq = 0 (the check it passed, redone)
            let dq = times(&d, &q);
            for (k, &l) in tri.iter().enumerate() {
                let qk = q.column(k);
                let scale = qk.iter().fold(0.0f64, |m, x| m.max(x.norm()));
                for i in 0..lambda_r.len() {
                    let r = qk[i] * (l * l + lambda_r[i]) + dq[(i, k)] * l;
                    assert!(
                        r.norm() <= 1e-9 * scale * (1.0 + l.norm_sqr()),
                        "n = {n}, λ = {l}"
                    );
                }
            }
            check_against_direct(&model, Method::StateEigen);
        }
    }

    #[test]
    fn the_tridiagonal_route_s_checks_catch_a_missing_or_wrong_mode() {
        let (lambda_r, d, top) = linked_modes(&chain(12, 0.1, false));
        let (lambda, q) = tridiagonal_state_modes(&lambda_r, &d, top).expect("accepted");
        assert!(state_modes_are_accurate(&lambda, &q, &lambda_r, &d));
        // one mode left out: complete no more
        let k = lambda.len() / 2;
        let fewer: Vec<C64> = (0..lambda.len())
            .filter(|&j| j != k)
            .map(|j| lambda[j])
            .collect();
        let q_fewer = q.clone().remove_column(k);
        assert!(!state_modes_are_accurate(&fewer, &q_fewer, &lambda_r, &d));
        // one mode's eigenvalue moved by 10⁻⁶: its residual shows it
        let mut moved = lambda.clone();
        moved[k] *= 1.0 + 1e-6;
        assert!(!state_modes_are_accurate(&moved, &q, &lambda_r, &d));
    }

    #[test]
    fn twin_chains_with_double_eigenvalues_take_the_tridiagonal_route() {
        // two identical, unconnected damped chains: every eigenvalue is
        // double and semisimple (one eigenvector per chain), which inverse
        // iteration alone cannot split; the cluster's space is taken whole
        let one = chain(5, 0.1, false);
        let n = 2 * one.dofs();
        let mut twin = one.clone();
        let grow = |m: &DMatrix<f64>| {
            let h = m.nrows();
            DMatrix::from_fn(2 * h, 2 * h, |i, j| {
                if i / h == j / h {
                    m[(i % h, j % h)]
                } else {
                    0.0
                }
            })
        };
        twin.mass = grow(&one.mass);
        twin.stiffness = grow(&one.stiffness);
        twin.damping = one.damping.as_ref().map(grow);
        assert_eq!(twin.dofs(), n);
        let (lambda_r, d, top) = linked_modes(&twin);
        let (tri, _) = tridiagonal_state_modes(&lambda_r, &d, top)
            .expect("the double eigenvalues are taken as clusters");
        let (dense, _) = dense_state_modes(&lambda_r, &d, top).unwrap().unwrap();
        same_spectrum(&tri, &dense, 1e-9).unwrap();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let e = reduce(&twin, &f, &outputs).unwrap();
        assert_eq!(e.method(), Method::StateEigen);
        agrees_with_direct_solves(&twin, &f, &e, "twin chains");
    }

    #[test]
    fn a_linked_rigid_body_mode_leaves_the_tridiagonal_route_to_the_dense_one() {
        // free-free with a dashpot to the ground: the rigid-body mode is
        // damped, so linked, and λ = 0 has no Λ^−½
        let mut free = chain(6, 0.3, false);
        free.stiffness[(0, 0)] -= 1.0;
        let (lambda_r, d, top) = linked_modes(&free);
        assert!(lambda_r.iter().any(|l| l.abs() <= RIGID * top));
        assert!(tridiagonal_state_modes(&lambda_r, &d, top).is_none());
        check_against_direct(&free, Method::StateEigen);
    }

    #[test]
    fn an_indefinite_symmetric_mass_takes_the_physical_state_form() {
        // no modal coordinates without a definite M: the physical A, with
        // the symmetric left eigenvectors, still gives the exact response
        let mut model = chain(4, 0.2, false);
        model.mass[(3, 3)] = -0.5;
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
        let outputs: Vec<usize> = (0..n).collect();
        assert!(modal_expansion(&model, &f, &outputs).unwrap().is_none());
        check_against_direct(&model, Method::StateEigen);
    }

    #[test]
    fn non_classical_peaks_are_found_on_a_coarse_grid() {
        // a dashpot on mass 1 only, then on every spring: each mode's peak
        // lies off the coarse grid
        for (model, method) in [
            (chain(3, 0.05, true), Method::LowRankDamping),
            (chain(3, 0.02, false), Method::StateEigen),
        ] {
            coarse_grid_peaks(&model, method);
        }
    }

    fn coarse_grid_peaks(model: &Model, method: Method) {
        let f = complex_force(&[1.0, 0.0, 0.0], &[0.0; 3]);
        let e = reduce(model, &f, &[0, 2]).unwrap();
        assert_eq!(e.method(), method);
        let coarse = [0.2, 0.9, 1.6, 2.3, 3.0];
        let r = evaluate(&e, &coarse, 2, 0, &Deadline::none()).unwrap();
        let (res, _) = extrema(&e, &coarse, &r, 0, &Deadline::none()).unwrap();
        // the truth: maxima of |X| on a fine grid of direct solves
        for o in [0, 2] {
            let fine: Vec<f64> = (0..28_000).map(|i| 0.2 + i as f64 * 1e-4).collect();
            let amp: Vec<f64> = fine
                .iter()
                .map(|&w| steady_state(model, &f, w).unwrap()[o].norm())
                .collect();
            let peaks: Vec<f64> = (1..fine.len() - 1)
                .filter(|&k| amp[k] > amp[k - 1] && amp[k] >= amp[k + 1])
                .map(|k| fine[k])
                .collect();
            let out = if o == 0 { 0 } else { 1 };
            let found: Vec<f64> = res
                .iter()
                .filter(|x| x.output == out)
                .map(|x| x.omega)
                .collect();
            assert_eq!(
                found.len(),
                peaks.len(),
                "dof {o}: {found:?} vs fine grid {peaks:?}"
            );
            for (a, b) in found.iter().zip(&peaks) {
                assert!((a - b).abs() < 2e-4, "dof {o}: {found:?} vs {peaks:?}");
            }
        }
    }

    #[test]
    fn defective_state_matrix_falls_back_to_hessenberg() {
        // two identical critically damped oscillators, one coupled by a
        // dashpot: the state matrix has a defective eigenvalue
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: 4.0,
                damping: 4.0,
            },
            Spring {
                i: 1,
                j: None,
                stiffness: 4.0,
                damping: 4.0,
            },
        ];
        let mut model = assemble(&[1.0, 1.0], &springs);
        model.damping_kind = crate::solver::mdof::model::DampingKind::General;
        let f = complex_force(&[1.0, 0.5], &[0.0, 0.0]);
        let e = reduce(&model, &f, &[0, 1]).unwrap();
        // classical here (C = K), so the modal path is taken; break it
        assert_eq!(e.method(), Method::ModalSuperposition);
        let mut skew = model.clone();
        skew.damping.as_mut().unwrap()[(0, 0)] = 4.0;
        skew.stiffness[(0, 1)] = 1e-9;
        skew.stiffness[(1, 0)] = 1e-9;
        let e = reduce(&skew, &f, &[0, 1]).unwrap();
        for w in [0.3, 2.0, 5.0] {
            let direct = steady_state(&skew, &f, w).unwrap();
            let got = e.at(w).unwrap();
            for o in 0..2 {
                assert!(
                    (got[o] - direct[o]).norm() <= 1e-7 * direct[o].norm(),
                    "{:?} ω={w}",
                    e.method()
                );
            }
        }
    }

    #[test]
    fn hessenberg_grid_agrees_with_pointwise_solves() {
        // dashpots on every spring, forced through the Hessenberg path; a
        // grid longer than one block and not a multiple of the lane count
        let model = chain(9, 0.07, false);
        let n = model.dofs();
        let f = complex_force(&vec![1.0; n], &vec![0.2; n]);
        let outputs = [0, 4, 8];
        let e = reduce_by_hessenberg(&model, &f, &outputs).unwrap();
        assert_eq!(e.method(), Method::Hessenberg);
        let omegas: Vec<f64> = (0..301).map(|k| 0.01 * k as f64).collect();
        let grid = evaluate(&e, &omegas, outputs.len(), 1, &Deadline::none()).unwrap();
        for (j, &w) in omegas.iter().enumerate() {
            let direct = steady_state(&model, &f, w).unwrap();
            for (o, &dof) in outputs.iter().enumerate() {
                let want = derivative(direct[dof], w, 1);
                let got = grid[o][j].unwrap();
                assert!(
                    (got - want).norm() <= 1e-11 * direct.norm().max(1e-300) * w.max(1.0),
                    "ω={w} dof {dof}: {got} vs {want}"
                );
                let one = e.at_output(o, w).unwrap();
                assert!((one - direct[dof]).norm() <= 1e-11 * direct.norm(), "ω={w}");
            }
        }
    }

    #[test]
    fn extrema_stop_at_the_deadline() {
        let model = chain(6, 0.05, false);
        let f = complex_force(&[1.0; 6], &[0.0; 6]);
        let e = reduce(&model, &f, &[0, 5]).unwrap();
        let omegas: Vec<f64> = (1..200).map(|k| 0.01 * k as f64).collect();
        let r = evaluate(&e, &omegas, 2, 0, &Deadline::none()).unwrap();
        let past = Deadline::after(std::time::Duration::ZERO);
        assert!(matches!(
            extrema(&e, &omegas, &r, 0, &past),
            Err(crate::solver::SolverError::DeadlineExceeded)
        ));
    }

    #[test]
    fn partial_fractions_agree_with_the_expansion() {
        let mut rayleigh = chain(6, 0.0, false);
        rayleigh.add_rayleigh(0.02, 0.01);
        let mut skew = chain(4, 0.1, false);
        skew.stiffness[(0, 1)] += 0.2;
        // pairs, overdamped real poles, a non-symmetric K, modes
        for (model, method) in [
            (chain(6, 0.08, false), Method::StateEigen),
            (chain(5, 30.0, false), Method::StateEigen),
            (skew, Method::StateEigen),
            (rayleigh, Method::ModalSuperposition),
        ] {
            let n = model.dofs();
            let f = complex_force(&vec![1.0; n], &vec![0.3; n]);
            let outputs: Vec<usize> = (0..n).collect();
            let e = reduce(&model, &f, &outputs).unwrap();
            assert_eq!(e.method(), method);
            for o in 0..n {
                let out = e.output(o, 5.0);
                let fr = out.fractions.as_ref().expect("independent terms");
                for j in 0..500 {
                    let w = j as f64 * 0.01;
                    let exact = e.at_output(o, w).unwrap();
                    // the dispatched path (AVX2 here) and the portable one
                    for fast in [fr.at(w).unwrap(), fr.sum(w).unwrap()] {
                        assert!(
                            (fast - exact).norm() <= 1e-13 * exact.norm().max(1e-300),
                            "{method:?} dof {o} ω={w}: {fast} vs {exact}"
                        );
                    }
                }
            }
            // and the per-output evaluator against a direct complex solve
            for w in [0.05, 0.7, 1.31, 2.9] {
                let direct = steady_state(&model, &f, w).unwrap();
                for o in 0..n {
                    let got = e.output(o, 5.0).at(w).unwrap();
                    assert!(
                        (got - direct[o]).norm() <= 1e-10 * direct[o].norm().max(1e-3),
                        "{method:?} dof {o} ω={w}: {got} vs {}",
                        direct[o]
                    );
                }
            }
        }
    }

    #[test]
    fn partial_fractions_leave_singular_and_huge_cases_to_exact_division() {
        // undamped: at ω = 1 (a natural frequency of 5.6.4's chain) the
        // fast path declines and the exact one reports the singularity
        let model = two_equal_masses();
        let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
        let e = reduce(&model, &f, &[0, 1]).unwrap();
        let out = e.output(0, 2.0);
        assert!(out.fractions.as_ref().unwrap().at(1.0).is_none());
        assert!(out.at(1.0).is_none());
        let w = 0.5;
        assert!((out.at(w).unwrap() - e.at_output(0, w).unwrap()).norm() <= 1e-15);
        // a frequency bound so large that |d|² could overflow: no fast path
        assert!(e.output(0, 1e200).fractions.is_none());
        // low-rank and Hessenberg evaluators have no fast path
        let low = reduce(
            &chain(7, 0.08, true),
            &complex_force(&[1.0; 7], &[0.0; 7]),
            &[2],
        )
        .unwrap();
        assert_eq!(low.method(), Method::LowRankDamping);
        assert!(low.output(0, 5.0).fractions.is_none());
    }

    #[test]
    fn batched_and_pointwise_evaluation_agree() {
        for model in [chain(6, 0.1, true), {
            let mut m = chain(5, 0.0, false);
            m.add_rayleigh(0.01, 0.02);
            m
        }] {
            let n = model.dofs();
            let f = complex_force(&vec![1.0; n], &vec![0.2; n]);
            let outputs: Vec<usize> = (0..n).rev().collect();
            let e = reduce(&model, &f, &outputs).unwrap();
            let omegas: Vec<f64> = (0..700).map(|i| 0.01 + i as f64 * 0.005).collect();
            let batch = evaluate(&e, &omegas, n, 1, &Deadline::none()).unwrap();
            for (j, &w) in omegas.iter().enumerate().step_by(37) {
                let x = e.at(w).unwrap();
                for o in 0..n {
                    let want = derivative(x[o], w, 1);
                    assert!((batch[o][j].unwrap() - want).norm() <= 1e-12 * want.norm().max(1e-12));
                }
            }
        }
    }

    #[test]
    fn undamped_extrema_are_exact() {
        // 5.6.4: equal two-mass chain, force on mass 1: poles at 1, √3, zero at √2
        let model = two_equal_masses();
        let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
        let e = reduce(&model, &f, &[0, 1]).unwrap();
        let omegas: Vec<f64> = (0..=100).map(|i| 0.5 + i as f64 * 0.015).collect();
        let r = evaluate(&e, &omegas, 2, 0, &Deadline::none()).unwrap();
        let (res, anti) = extrema(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
        let mass1: Vec<f64> = res
            .iter()
            .filter(|x| x.output == 0)
            .map(|x| x.omega)
            .collect();
        assert_eq!(mass1.len(), 2);
        assert!((mass1[0] - 1.0).abs() < 1e-14 && (mass1[1] - 3f64.sqrt()).abs() < 1e-14);
        let zeros: Vec<f64> = anti
            .iter()
            .filter(|x| x.output == 0)
            .map(|x| x.omega)
            .collect();
        assert_eq!(zeros.len(), 1, "{anti:?}");
        assert!((zeros[0] - 2f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn classical_peaks_are_found_on_a_coarse_grid() {
        let mut model = two_equal_masses();
        model.add_rayleigh(0.0, 0.02);
        let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
        let e = reduce(&model, &f, &[0]).unwrap();
        let coarse = [0.5, 1.0, 1.5, 2.0];
        let r = evaluate(&e, &coarse, 1, 0, &Deadline::none()).unwrap();
        let (res, _) = extrema(&e, &coarse, &r, 0, &Deadline::none()).unwrap();
        assert_eq!(res.len(), 2, "{res:?}");
        // the damped peaks sit just below ωᵣ = 1, √3
        assert!(
            (res[0].omega - 1.0).abs() < 1e-3 && (res[1].omega - 3f64.sqrt()).abs() < 1e-2,
            "{res:?}"
        );
        for x in &res {
            for dw in [-1e-6, 1e-6] {
                assert!(
                    e.at(x.omega + dw).unwrap()[0].norm() <= x.amplitude.unwrap() * (1.0 + 1e-12)
                );
            }
        }
    }

    #[test]
    fn damped_peaks_are_refined_between_grid_points() {
        let mut model = chain(3, 0.0, false);
        model.add_rayleigh(0.0, 0.02);
        let f = complex_force(&[1.0, 0.0, 0.0], &[0.0; 3]);
        let e = reduce(&model, &f, &[0]).unwrap();
        let omegas: Vec<f64> = (0..60).map(|i| 0.1 + i as f64 * 0.05).collect();
        let r = evaluate(&e, &omegas, 1, 0, &Deadline::none()).unwrap();
        let (res, _) = extrema(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
        assert!(!res.is_empty());
        for x in &res {
            // a maximum: no nearby frequency gives more
            let a = x.amplitude.unwrap();
            for dw in [-1e-6, 1e-6] {
                assert!(e.at(x.omega + dw).unwrap()[0].norm() <= a * (1.0 + 1e-12));
            }
        }
    }

    /// A damped chain of n unit masses driven at DOF 0: the response decays
    /// along it, so that the far end's is far below the near end's.
    fn lossy_chain(n: usize, c: f64) -> Model {
        let mut springs: Vec<Spring> = (0..n - 1)
            .map(|i| Spring {
                i,
                j: Some(i + 1),
                stiffness: 1.0,
                damping: c * (1.0 + (i % 3) as f64),
            })
            .collect();
        springs.push(Spring {
            i: 0,
            j: None,
            stiffness: 1.0,
            damping: 0.0,
        });
        assemble(&vec![1.0; n], &springs)
    }

    /// Every extremum of every output against a direct complex solve at its
    /// frequency: those not marked `at_noise` match it to 1e-8; the marked
    /// ones are where the true response is tiny (below 1e-6 of ‖X‖), and
    /// where the expansion's value is not to be trusted.
    fn extrema_against_direct_solves(model: &Model, expect: Method) -> usize {
        let n = model.dofs();
        let mut f = vec![0.0; n];
        f[0] = 1.0;
        let force = complex_force(&f, &vec![0.0; n]);
        let outputs: Vec<usize> = (0..n).collect();
        let e = if expect == Method::Hessenberg {
            reduce_by_hessenberg(model, &force, &outputs).unwrap()
        } else {
            reduce(model, &force, &outputs).unwrap()
        };
        assert_eq!(e.method(), expect);
        let omegas: Vec<f64> = (0..300).map(|i| 0.02 + i as f64 * 0.007).collect();
        let r = evaluate(&e, &omegas, n, 0, &Deadline::none()).unwrap();
        let (res, anti) = extrema(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
        // a grid extremum with noise at its three points is reported at
        // its grid point, marked; every other one is refined off the grid
        let floor = NoiseFloor::of(&e, &omegas, &r, 0, &Deadline::none()).unwrap();
        for x in res.iter().chain(&anti) {
            let k = omegas.partition_point(|&w| w < x.omega);
            let all_noise = k > 0
                && k + 1 < omegas.len()
                && (k - 1..=k + 1).all(|j| floor.at_grid_point(x.output, j));
            if omegas[k.min(omegas.len() - 1)] == x.omega {
                assert!(all_noise && x.at_noise, "{x:?} on a grid point");
            }
        }
        let mut noisy = 0;
        for x in res.iter().chain(&anti) {
            let d = steady_state(model, &force, x.omega).unwrap();
            let (direct, amp) = (d[x.output].norm(), x.amplitude.unwrap());
            if x.at_noise {
                noisy += 1;
                assert!(
                    direct < 1e-6 * d.norm(),
                    "{x:?}: marked as noise, but the direct solve gives {direct:e} of ‖X‖ = {:e}",
                    d.norm()
                );
            } else {
                assert!(
                    (amp - direct).abs() <= 1e-8 * direct,
                    "{x:?}: not marked as noise, but the direct solve gives {direct:e}"
                );
            }
        }
        noisy
    }

    #[test]
    fn extrema_on_rounding_noise_are_marked() {
        // dashpots beside every spring (state eigen, then Hessenberg), and
        // Rayleigh damping (modal superposition): DOFs far from the drive
        // respond at ~1e-16
        let state = lossy_chain(60, 0.1);
        assert!(extrema_against_direct_solves(&state, Method::StateEigen) > 0);
        // the same model through the Hessenberg reduction: B = Q's output
        // rows, Z the shifted solves
        assert!(extrema_against_direct_solves(&state, Method::Hessenberg) > 0);
        let mut rayleigh = lossy_chain(60, 0.0);
        rayleigh.add_rayleigh(0.0, 0.2);
        assert!(extrema_against_direct_solves(&rayleigh, Method::ModalSuperposition) > 0);
        // a short chain has none
        assert_eq!(
            extrema_against_direct_solves(&lossy_chain(5, 0.1), Method::StateEigen),
            0
        );
    }
}
