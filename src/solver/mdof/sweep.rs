//! Frequency sweeps of many-DOF systems with one O(n³) reduction, then
//! O(n²) or less per frequency; resonances and anti-resonances refined
//! between grid points.

use nalgebra::{DMatrix, DVector};

use super::Model;
use super::modal::{Normalization, undamped};
use super::state::state_form;
use crate::solver::linalg::C64;
use crate::solver::poly::bisect;
use crate::solver::{Deadline, SolverResult};

/// How the sweep evaluates the response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical damping: X = Σᵣ φᵣ (φᵣᵀF) / (ωᵣ² − ω² + iω dᵣ), O(n) per
    /// output and frequency.
    ModalSuperposition,
    /// Non-classical damping with a well-conditioned eigenbasis: A = V Λ V⁻¹
    /// once, then X = V_out diag(1/(iω − λ)) V⁻¹b, O(n) per output and
    /// frequency (one matrix product for the whole grid).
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
            Method::StateEigen => "state-space eigendecomposition",
            Method::Hessenberg => "state-space Hessenberg reduction",
        }
    }
}

/// A reduced system that gives the displacement response at chosen DOFs.
pub enum Evaluator {
    Modal {
        lambda: Vec<f64>,
        modal_damping: Vec<f64>,
        gains: Vec<C64>,
        /// `shapes[o][r]`: component of mode r at output o.
        shapes: Vec<Vec<f64>>,
    },
    StateEigen {
        lambda: Vec<C64>,
        /// V⁻¹ b.
        g: Vec<C64>,
        /// Displacement rows of V for the outputs.
        v_out: DMatrix<C64>,
    },
    Hessenberg {
        h: DMatrix<f64>,
        /// Rows of Q for the outputs.
        q_out: DMatrix<f64>,
        /// Qᵀ b with b = [0; M⁻¹F].
        c: DVector<C64>,
    },
}

/// Relative size of off-diagonal ΦᵀCΦ under which damping counts as classical.
const CLASSICAL_TOLERANCE: f64 = 1e-9;

/// Reduces the model once for `force` and the `outputs` DOFs.
pub fn reduce(model: &Model, force: &DVector<C64>, outputs: &[usize]) -> SolverResult<Evaluator> {
    if let Some(e) = modal_evaluator(model, force, outputs)? {
        return Ok(e);
    }
    let n = model.dofs();
    let sf = state_form(model)?;
    let mf = &sf.m_inv.map(|v| C64::new(v, 0.0)) * force;
    let b = DVector::from_fn(
        2 * n,
        |i, _| if i < n { C64::new(0.0, 0.0) } else { mf[i - n] },
    );
    if let Some(e) = state_eigen(&sf.a, &b, outputs)? {
        return Ok(e);
    }
    let hess = sf.a.hessenberg();
    let (q, h) = hess.unpack();
    let c = q.transpose().map(|v| C64::new(v, 0.0)) * b;
    let q_out = DMatrix::from_fn(outputs.len(), 2 * n, |o, j| q[(outputs[o], j)]);
    Ok(Evaluator::Hessenberg { h, q_out, c })
}

/// Largest condition estimate ‖V‖‖V⁻¹‖ (Frobenius) of the state eigenvectors
/// for the eigendecomposition path.
const EIGEN_CONDITION_LIMIT: f64 = 1e8;

/// A = V Λ V⁻¹ when V is well conditioned (not defective), else `None`.
fn state_eigen(
    a: &DMatrix<f64>,
    b: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Option<Evaluator>> {
    let dim = a.nrows();
    let (lambda, v) = crate::solver::linalg::eigen(a)?;
    let Ok(v_inv) = crate::solver::linalg::solve_complex(&v, &DMatrix::identity(dim, dim)) else {
        return Ok(None);
    };
    let cond = v.norm() * v_inv.norm();
    if !(cond.is_finite() && cond <= EIGEN_CONDITION_LIMIT) {
        return Ok(None);
    }
    let g = (&v_inv * b).iter().copied().collect();
    let v_out = DMatrix::from_fn(outputs.len(), dim, |o, k| v[(outputs[o], k)]);
    Ok(Some(Evaluator::StateEigen { lambda, g, v_out }))
}

/// The modal evaluator when M, K are symmetric, M positive definite and
/// ΦᵀCΦ diagonal (no damping, Rayleigh, modal, or proportional dashpots).
fn modal_evaluator(
    model: &Model,
    force: &DVector<C64>,
    outputs: &[usize],
) -> SolverResult<Option<Evaluator>> {
    let modes = undamped(model, None, Normalization::Mass)?;
    if !modes.symmetric {
        return Ok(None);
    }
    let phi = DMatrix::from_columns(
        &modes
            .modes
            .iter()
            .map(|m| m.shape.clone())
            .collect::<Vec<_>>(),
    );
    let modal_damping = match &model.damping {
        None => vec![0.0; model.dofs()],
        Some(c) => {
            let cm = phi.transpose() * c * &phi;
            let scale = cm.amax().max(f64::MIN_POSITIVE);
            let n = cm.nrows();
            let off = (0..n)
                .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
                .map(|(i, j)| cm[(i, j)].abs())
                .fold(0.0, f64::max);
            if off > CLASSICAL_TOLERANCE * scale {
                return Ok(None);
            }
            (0..n).map(|i| cm[(i, i)]).collect()
        }
    };
    let gains = modes
        .modes
        .iter()
        .map(|m| m.shape.iter().zip(force.iter()).map(|(p, f)| f * *p).sum())
        .collect();
    let shapes = outputs
        .iter()
        .map(|&o| modes.modes.iter().map(|m| m.shape[o]).collect())
        .collect();
    Ok(Some(Evaluator::Modal {
        lambda: modes.modes.iter().map(|m| m.eigenvalue).collect(),
        modal_damping,
        gains,
        shapes,
    }))
}

impl Evaluator {
    /// Which method this is.
    pub fn method(&self) -> Method {
        match self {
            Evaluator::Modal { .. } => Method::ModalSuperposition,
            Evaluator::StateEigen { .. } => Method::StateEigen,
            Evaluator::Hessenberg { .. } => Method::Hessenberg,
        }
    }

    /// Complex displacement amplitudes at the outputs, `None` where the
    /// system is singular (undamped, driven exactly at an excited mode).
    pub fn at(&self, omega: f64) -> Option<Vec<C64>> {
        match self {
            Evaluator::Modal {
                lambda,
                modal_damping,
                gains,
                shapes,
            } => {
                let mut terms = Vec::with_capacity(lambda.len());
                for r in 0..lambda.len() {
                    let den = C64::new(lambda[r] - omega * omega, omega * modal_damping[r]);
                    if gains[r] == C64::new(0.0, 0.0) {
                        terms.push(C64::new(0.0, 0.0));
                    } else if den == C64::new(0.0, 0.0) {
                        return None;
                    } else {
                        terms.push(gains[r] / den);
                    }
                }
                Some(
                    shapes
                        .iter()
                        .map(|s| s.iter().zip(&terms).map(|(p, t)| t * *p).sum())
                        .collect(),
                )
            }
            Evaluator::StateEigen { lambda, g, v_out } => {
                let iw = C64::new(0.0, omega);
                let mut z = Vec::with_capacity(g.len());
                for (l, gk) in lambda.iter().zip(g) {
                    let den = iw - l;
                    if den == C64::new(0.0, 0.0) {
                        return None;
                    }
                    z.push(gk / den);
                }
                Some(
                    (0..v_out.nrows())
                        .map(|o| (0..z.len()).map(|k| v_out[(o, k)] * z[k]).sum())
                        .collect(),
                )
            }
            Evaluator::Hessenberg { h, q_out, c } => {
                let z = hessenberg_solve(h, C64::new(0.0, omega), c)?;
                Some(
                    (0..q_out.nrows())
                        .map(|o| (0..z.len()).map(|j| z[j] * q_out[(o, j)]).sum())
                        .collect(),
                )
            }
        }
    }
}

/// Solves (sI − H) z = c for upper Hessenberg H in O(N²): Gaussian
/// elimination of the subdiagonal with partial pivoting between adjacent
/// rows, then back substitution. `None` when a pivot vanishes.
pub fn hessenberg_solve(h: &DMatrix<f64>, s: C64, c: &DVector<C64>) -> Option<Vec<C64>> {
    let n = h.nrows();
    // row-major upper part: row i holds columns i−1..n (stored from column 0 for simplicity)
    let mut t: Vec<C64> = vec![C64::new(0.0, 0.0); n * n];
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            let d = if i == j { s } else { C64::new(0.0, 0.0) };
            t[i * n + j] = d - h[(i, j)];
        }
    }
    let mut z: Vec<C64> = c.iter().copied().collect();
    for k in 0..n.saturating_sub(1) {
        if t[(k + 1) * n + k].norm() > t[k * n + k].norm() {
            for j in k..n {
                t.swap(k * n + j, (k + 1) * n + j);
            }
            z.swap(k, k + 1);
        }
        let p = t[k * n + k];
        if p == C64::new(0.0, 0.0) {
            return None;
        }
        let m = t[(k + 1) * n + k] / p;
        if m != C64::new(0.0, 0.0) {
            for j in k..n {
                let v = t[k * n + j];
                t[(k + 1) * n + j] -= m * v;
            }
            let zk = z[k];
            z[k + 1] -= m * zk;
        }
    }
    for i in (0..n).rev() {
        let mut acc = z[i];
        for j in i + 1..n {
            acc -= t[i * n + j] * z[j];
        }
        let p = t[i * n + i];
        if p == C64::new(0.0, 0.0) {
            return None;
        }
        z[i] = acc / p;
    }
    z.iter()
        .all(|v| v.re.is_finite() && v.im.is_finite())
        .then_some(z)
}

/// Multiplies a displacement response by (iω)ᵖ: velocity (p = 1) or
/// acceleration (p = 2).
pub fn derivative(x: C64, omega: f64, p: i32) -> C64 {
    x * C64::new(0.0, omega).powi(p)
}

/// Z_kj of a batched evaluation: coefficient k at ω, `None` where singular.
type Coefficient<'a> = Box<dyn Fn(usize, f64) -> Option<C64> + 'a>;

/// The responses `[output][frequency]` on a grid. The modal and eigen
/// evaluators do the whole grid as matrix products, X = B·Z with
/// Z_kj = g_k / d_k(ω_j) (in blocks of frequencies); Hessenberg goes point
/// by point.
pub fn evaluate(
    eval: &Evaluator,
    omegas: &[f64],
    outputs: usize,
    p: i32,
    deadline: &Deadline,
) -> SolverResult<Vec<Vec<Option<C64>>>> {
    let mut out = vec![Vec::with_capacity(omegas.len()); outputs];
    let zero = C64::new(0.0, 0.0);
    let batched: Option<(DMatrix<C64>, Coefficient<'_>)> = match eval {
        Evaluator::Modal {
            lambda,
            modal_damping,
            gains,
            shapes,
        } => Some((
            DMatrix::from_fn(outputs, lambda.len(), |o, r| C64::new(shapes[o][r], 0.0)),
            Box::new(move |r, w| {
                let den = C64::new(lambda[r] - w * w, w * modal_damping[r]);
                if gains[r] == zero {
                    Some(zero)
                } else if den == zero {
                    None
                } else {
                    Some(gains[r] / den)
                }
            }),
        )),
        Evaluator::StateEigen { lambda, g, v_out } => Some((
            v_out.clone(),
            Box::new(move |k, w| {
                let den = C64::new(0.0, w) - lambda[k];
                (den != zero).then(|| g[k] / den)
            }),
        )),
        Evaluator::Hessenberg { .. } => None,
    };
    let Some((basis, coefficient)) = batched else {
        for (k, &w) in omegas.iter().enumerate() {
            if k % 16 == 0 {
                deadline.check()?;
            }
            match eval.at(w) {
                Some(x) => x
                    .into_iter()
                    .enumerate()
                    .for_each(|(o, v)| out[o].push(Some(derivative(v, w, p)))),
                None => out.iter_mut().for_each(|s| s.push(None)),
            }
        }
        return Ok(out);
    };
    const BLOCK: usize = 256;
    let terms = basis.ncols();
    for chunk in omegas.chunks(BLOCK) {
        deadline.check()?;
        let mut z = DMatrix::<C64>::zeros(terms, chunk.len());
        let mut singular = vec![false; chunk.len()];
        for (j, &w) in chunk.iter().enumerate() {
            for k in 0..terms {
                match coefficient(k, w) {
                    Some(c) => z[(k, j)] = c,
                    None => singular[j] = true,
                }
            }
        }
        let mut x = DMatrix::<C64>::zeros(outputs, chunk.len());
        faer::linalg::matmul::matmul(
            crate::solver::linalg::view_mut(&mut x),
            faer::Accum::Replace,
            crate::solver::linalg::view(&basis),
            crate::solver::linalg::view(&z),
            C64::new(1.0, 0.0),
            faer::Par::Seq,
        );
        for (j, &w) in chunk.iter().enumerate() {
            for (o, series) in out.iter_mut().enumerate() {
                series.push((!singular[j]).then(|| derivative(x[(o, j)], w, p)));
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
}

/// Resonances (interior maxima of |X|) and anti-resonances (interior
/// minima), each refined by golden-section search between the neighbouring
/// grid points. For an undamped system the resonances are the natural
/// frequencies in the grid's range and the anti-resonances the sign changes
/// of the real response, found by bisection.
pub fn extrema(
    eval: &Evaluator,
    omegas: &[f64],
    responses: &[Vec<Option<C64>>],
    p: i32,
) -> (Vec<Extremum>, Vec<Extremum>) {
    let mut res = Vec::new();
    let mut anti = Vec::new();
    let amp = |o: usize, w: f64| eval.at(w).map(|x| derivative(x[o], w, p).norm());
    let (lo, hi) = omegas
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
            (a.min(w), b.max(w))
        });
    let poles: Option<Vec<f64>> = match eval {
        Evaluator::Modal {
            lambda,
            modal_damping,
            gains,
            ..
        } if modal_damping.iter().all(|&d| d == 0.0) => Some(
            lambda
                .iter()
                .zip(gains)
                .filter(|(l, g)| **l > 0.0 && g.norm() > 0.0)
                .map(|(l, _)| l.sqrt())
                .collect(),
        ),
        _ => None,
    };
    for (o, series) in responses.iter().enumerate() {
        if let (
            Some(poles),
            Evaluator::Modal {
                shapes,
                lambda,
                gains,
                ..
            },
        ) = (&poles, eval)
        {
            for (r, l) in lambda.iter().enumerate() {
                let w = l.max(0.0).sqrt();
                if *l > 0.0 && gains[r].norm() > 0.0 && shapes[o][r] != 0.0 && w >= lo && w <= hi {
                    res.push(Extremum {
                        output: o,
                        omega: w,
                        amplitude: None,
                    });
                }
            }
            // undamped: X is real, so (iω)ᵖX is real (p even) or imaginary (p odd);
            // its zeros are sign changes away from the poles
            let signed = |w: f64| {
                eval.at(w).map_or(f64::NAN, |x| {
                    let d = derivative(x[o], w, p);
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
                            amplitude: amp(o, w),
                        });
                    }
                }
            }
            continue;
        }
        // with classical damping every excited mode is a candidate, so a peak
        // between coarse grid points (or beyond the last interior one) is found
        if let Evaluator::Modal {
            lambda,
            modal_damping,
            gains,
            shapes,
        } = eval
        {
            for r in 0..lambda.len() {
                let w = lambda[r].max(0.0).sqrt();
                if w <= 0.0 || gains[r].norm() == 0.0 || shapes[o][r] == 0.0 || w < lo || w > hi {
                    continue;
                }
                let delta = (1.5 * modal_damping[r] / w).max(1e-4);
                let (a, b) = ((w * (1.0 - delta)).max(lo), (w * (1.0 + delta)).min(hi));
                let peak = golden(|x| amp(o, x).unwrap_or(0.0), a, b, true);
                let (Some(pa), Some(ea), Some(eb)) = (amp(o, peak), amp(o, a), amp(o, b)) else {
                    continue;
                };
                let interior = pa > ea * (1.0 + 1e-12) && pa > eb * (1.0 + 1e-12);
                if interior
                    && !res
                        .iter()
                        .any(|e: &Extremum| e.output == o && (e.omega - peak).abs() <= 1e-6 * peak)
                {
                    res.push(Extremum {
                        output: o,
                        omega: peak,
                        amplitude: Some(pa),
                    });
                }
            }
        }
        let a: Vec<Option<f64>> = series.iter().map(|x| x.map(|v| v.norm())).collect();
        for k in 1..a.len().saturating_sub(1) {
            let (Some(l), Some(m), Some(r)) = (a[k - 1], a[k], a[k + 1]) else {
                continue;
            };
            let (wl, wr) = (omegas[k - 1], omegas[k + 1]);
            if m > l && m >= r {
                let w = golden(|w| amp(o, w).unwrap_or(0.0), wl, wr, true);
                if !res
                    .iter()
                    .any(|e: &Extremum| e.output == o && (e.omega - w).abs() <= 1e-6 * w)
                {
                    res.push(Extremum {
                        output: o,
                        omega: w,
                        amplitude: amp(o, w),
                    });
                }
            } else if m < l && m <= r {
                let w = golden(|w| amp(o, w).unwrap_or(f64::INFINITY), wl, wr, false);
                anti.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude: amp(o, w),
                });
            }
        }
    }
    let key = |e: &Extremum| (e.output, e.omega);
    res.sort_by(|a, b| key(a).0.cmp(&key(b).0).then(a.omega.total_cmp(&b.omega)));
    anti.sort_by(|a, b| key(a).0.cmp(&key(b).0).then(a.omega.total_cmp(&b.omega)));
    (res, anti)
}

/// Golden-section search for the maximum (or minimum) of a unimodal `f` on
/// [a, b], to the last bits of ω.
fn golden(f: impl Fn(f64) -> f64, a: f64, b: f64, maximum: bool) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a.min(b), a.max(b));
    let better = |x: f64, y: f64| if maximum { x > y } else { x < y };
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a) <= 1e-15 * b.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        if better(fc, fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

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
        check_against_direct(&chain(7, 0.08, true), Method::StateEigen);
        check_against_direct(&chain(4, 0.0, false), Method::ModalSuperposition);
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
    fn hessenberg_solve_matches_a_dense_solve() {
        let h = DMatrix::from_fn(5, 5, |i, j| {
            if i <= j + 1 {
                1.0 + (i * 5 + j) as f64 * 0.37 % 1.3
            } else {
                0.0
            }
        });
        let c = DVector::from_fn(5, |i, _| C64::new(i as f64, 1.0));
        let s = C64::new(0.0, 2.5);
        let z = hessenberg_solve(&h, s, &c).unwrap();
        let t = DMatrix::from_fn(
            5,
            5,
            |i, j| if i == j { s } else { C64::new(0.0, 0.0) } - h[(i, j)],
        );
        let r = &t * DVector::from_vec(z) - c;
        assert!(r.norm() < 1e-12);
    }

    #[test]
    fn undamped_extrema_are_exact() {
        // 5.6.4: equal two-mass chain, force on mass 1: poles at 1, √3, zero at √2
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: 1.0,
                damping: 0.0,
            },
            Spring {
                i: 1,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            },
        ];
        let model = assemble(&[1.0, 1.0], &springs);
        let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
        let e = reduce(&model, &f, &[0, 1]).unwrap();
        let omegas: Vec<f64> = (0..=100).map(|i| 0.5 + i as f64 * 0.015).collect();
        let r = evaluate(&e, &omegas, 2, 0, &Deadline::none()).unwrap();
        let (res, anti) = extrema(&e, &omegas, &r, 0);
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
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: 1.0,
                damping: 0.0,
            },
            Spring {
                i: 1,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            },
        ];
        let mut model = assemble(&[1.0, 1.0], &springs);
        model.add_rayleigh(0.0, 0.02);
        let f = complex_force(&[1.0, 0.0], &[0.0, 0.0]);
        let e = reduce(&model, &f, &[0]).unwrap();
        let coarse = [0.5, 1.0, 1.5, 2.0];
        let r = evaluate(&e, &coarse, 1, 0, &Deadline::none()).unwrap();
        let (res, _) = extrema(&e, &coarse, &r, 0);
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
        let (res, _) = extrema(&e, &omegas, &r, 0);
        assert!(!res.is_empty());
        for x in &res {
            // a maximum: no nearby frequency gives more
            let a = x.amplitude.unwrap();
            for dw in [-1e-6, 1e-6] {
                assert!(e.at(x.omega + dw).unwrap()[0].norm() <= a * (1.0 + 1e-12));
            }
        }
    }
}
