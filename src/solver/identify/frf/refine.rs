//! Poles refined to the data: nonlinear least squares over the poles with
//! the residues eliminated (variable projection).
//!
//! With the poles θ = (σᵣ, ωdᵣ), λᵣ = −σᵣ + iωdᵣ, the LSFD model is linear
//! in its residues: h = A(θ) x (see [`super::basis`]). For each θ the best
//! x is the least-squares one, which leaves the projected residual
//! r(θ) = (I − P_A) b, P_A the projector onto A's columns; Σₒ ‖rₒ(θ)‖² is
//! minimised over θ alone by Levenberg–Marquardt with Kaufman's Jacobian
//! Jₒ = −(I − P_A) (∂A/∂θ) xₒ (Golub & Pereyra 2003; Kaufman 1975).
//!
//! The uncertainty of θ is the Gauss–Newton covariance
//! s² (JᵀJ)⁻¹, s² = Σ‖r‖²/(N − n_θ − n_x), carried to ωn = |λ| and
//! ζ = σ/|λ| by their first derivatives.

use nalgebra::{DMatrix, DVector};

use super::{basis, real};
use crate::solver::linalg::C64;
use crate::solver::{Deadline, SolverResult};

/// Levenberg–Marquardt iterations at most.
const MAX_ITERATIONS: usize = 50;
/// Relative decrease of the cost below which the iteration stops.
const TOLERANCE: f64 = 1e-12;

/// The refined poles and the standard deviations of their modal values.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    pub poles: Vec<C64>,
    /// Standard deviation of each ωn [rad/s].
    pub omega_n_sd: Vec<f64>,
    /// Standard deviation of each ζ.
    pub zeta_sd: Vec<f64>,
    /// Σ‖r‖² (weighted) before and after.
    pub cost: (f64, f64),
    /// Per output the weighted least-squares coefficients of the basis at
    /// the refined poles: Re R, Im R per pole, then per fixed pole, then
    /// the two residual terms.
    pub coefficients: Vec<DVector<f64>>,
}

/// One output's data: the receptance as a real right-hand side (re and im
/// interleaved) and each point's weight 1/|H| (floored at 10⁻⁶ of the
/// largest |H|): the maximum-likelihood weighting for noise proportional
/// to the FRF, which is what averaged FRF estimates carry.
struct Output {
    b: DVector<f64>,
    weight: Vec<f64>,
}

fn outputs(h: &[Vec<C64>]) -> Vec<Output> {
    h.iter()
        .map(|ho| {
            let top = ho.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let floor = (1e-6 * top).max(f64::MIN_POSITIVE);
            let weight: Vec<f64> = ho.iter().map(|c| 1.0 / c.norm().max(floor)).collect();
            let b = DVector::from_fn(2 * ho.len(), |i, _| {
                let c = ho[i / 2] * weight[i / 2];
                if i % 2 == 0 { c.re } else { c.im }
            });
            Output { b, weight }
        })
        .collect()
}

/// λ from θ = (σ₀, ωd₀, σ₁, …).
fn poles_of(theta: &[f64]) -> Vec<C64> {
    theta.chunks(2).map(|p| C64::new(-p[0], p[1])).collect()
}

/// Every quantity of one evaluation at θ.
struct Evaluation {
    cost: f64,
    /// JᵀJ and Jᵀr summed over the outputs.
    jtj: DMatrix<f64>,
    jtr: DVector<f64>,
    /// The weighted least-squares residues of each output.
    x: Vec<DVector<f64>>,
}

/// Cost, JᵀJ, Jᵀr and residues at θ (None when a weighted A is not of
/// full rank there).
fn evaluate(w: &[f64], data: &[Output], theta: &[f64], fixed: &[C64]) -> Option<Evaluation> {
    let poles = poles_of(theta);
    let all: Vec<C64> = poles.iter().chain(fixed).copied().collect();
    let a0 = real(&basis(w, &all));
    let np = theta.len();
    let mut jtj = DMatrix::zeros(np, np);
    let mut jtr = DVector::zeros(np);
    let mut cost = 0.0;
    let mut residues = Vec::with_capacity(data.len());
    for out in data {
        let scale = |i: usize| out.weight[i / 2];
        let a = DMatrix::from_fn(a0.nrows(), a0.ncols(), |i, j| a0[(i, j)] * scale(i));
        let qr = a.qr();
        let r = qr.r();
        let diag = r.diagonal().map(f64::abs);
        if diag.max().is_nan() || diag.max() <= 0.0 || diag.min() <= 1e-13 * diag.max() {
            return None;
        }
        let q = qr.q();
        let x = r.solve_upper_triangular(&(q.transpose() * &out.b))?;
        let project_out = |v: &DVector<f64>| v - &q * (q.transpose() * v);
        let res = project_out(&out.b);
        cost += res.norm_squared();
        let mut j = DMatrix::zeros(res.len(), np);
        for (m, &l) in poles.iter().enumerate() {
            let (mut ds, mut dw) = derivatives(w, l, x[2 * m], x[2 * m + 1]);
            for i in 0..ds.len() {
                ds[i] *= scale(i);
                dw[i] *= scale(i);
            }
            j.set_column(2 * m, &-project_out(&ds));
            j.set_column(2 * m + 1, &-project_out(&dw));
        }
        jtj += j.transpose() * &j;
        jtr += j.transpose() * &res;
        residues.push(x);
    }
    cost.is_finite().then_some(Evaluation {
        cost,
        jtj,
        jtr,
        x: residues,
    })
}

/// ∂(A x)/∂σ and ∂(A x)/∂ωd of one mode's columns a = p + q,
/// b = i(p − q), p = 1/(iω − λ), q = 1/(iω − λ̄), weighted by its residue
/// (xr, xi): with ∂p/∂λ = p², λ = −σ + iωd,
/// ∂a/∂σ = −(p² + q²), ∂b/∂σ = i(q² − p²), ∂a/∂ωd = i(p² − q²),
/// ∂b/∂ωd = −(p² + q²).
fn derivatives(w: &[f64], l: C64, xr: f64, xi: f64) -> (DVector<f64>, DVector<f64>) {
    let i = C64::new(0.0, 1.0);
    let mut ds = DVector::zeros(2 * w.len());
    let mut dw = DVector::zeros(2 * w.len());
    for (k, &wk) in w.iter().enumerate() {
        let s = C64::new(0.0, wk);
        let p2 = (1.0 / (s - l)).powi(2);
        let q2 = (1.0 / (s - l.conj())).powi(2);
        let vs = -(p2 + q2) * xr + i * (q2 - p2) * xi;
        let vw = i * (p2 - q2) * xr - (p2 + q2) * xi;
        ds[2 * k] = vs.re;
        ds[2 * k + 1] = vs.im;
        dw[2 * k] = vw.re;
        dw[2 * k + 1] = vw.im;
    }
    (ds, dw)
}

/// Refines `poles` of the receptances `h[o][k]` at `w[k]` [rad/s], with
/// the `fixed` poles also in the model (their residues fitted, the poles
/// not: the diagram's poles outside the band, which stand for the modes
/// beyond it); returns None when the start is degenerate (two
/// poles alike). Poles that would leave the upper half plane's stable
/// quarter are never accepted. The coefficients are ordered as the poles,
/// then the fixed ones, then the two residual terms.
pub fn refine(
    w: &[f64],
    h: &[Vec<C64>],
    poles: &[C64],
    fixed: &[C64],
    deadline: &Deadline,
) -> SolverResult<Option<Refined>> {
    let b = outputs(h);
    let mut theta: Vec<f64> = poles.iter().flat_map(|l| [-l.re, l.im]).collect();
    let Some(mut now) = evaluate(w, &b, &theta, fixed) else {
        return Ok(None);
    };
    let start = now.cost;
    let mut mu = 1e-3;
    for _ in 0..MAX_ITERATIONS {
        deadline.check()?;
        let Some(step) = step(&now, mu) else { break };
        let trial: Vec<f64> = theta.iter().zip(step.iter()).map(|(t, d)| t + d).collect();
        let admissible = trial.iter().all(|&v| v > 0.0);
        match admissible.then(|| evaluate(w, &b, &trial, fixed)).flatten() {
            Some(next) if next.cost <= now.cost => {
                let gain = (now.cost - next.cost) / now.cost.max(f64::MIN_POSITIVE);
                theta = trial;
                now = next;
                mu = (mu / 3.0).max(1e-12);
                if gain < TOLERANCE {
                    break;
                }
            }
            _ => {
                mu *= 4.0;
                if mu > 1e12 {
                    break;
                }
            }
        }
    }
    let n = (b.len() * 2 * w.len()) as f64;
    let unknowns = (theta.len() + b.len() * (theta.len() + 2 * fixed.len() + 2)) as f64;
    let s2 = now.cost / (n - unknowns).max(1.0);
    let cov = now
        .jtj
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(theta.len(), theta.len(), f64::NAN))
        * s2;
    let poles = poles_of(&theta);
    let (omega_n_sd, zeta_sd) = poles
        .iter()
        .enumerate()
        .map(|(m, &l)| modal_sd(l, &cov.view((2 * m, 2 * m), (2, 2)).into_owned()))
        .unzip();
    Ok(Some(Refined {
        poles,
        omega_n_sd,
        zeta_sd,
        cost: (start, now.cost),
        coefficients: now.x,
    }))
}

/// The Levenberg–Marquardt step δ: (JᵀJ + μ diag JᵀJ) δ = −Jᵀr.
fn step(now: &Evaluation, mu: f64) -> Option<DVector<f64>> {
    let mut m = now.jtj.clone();
    for i in 0..m.nrows() {
        m[(i, i)] *= 1.0 + mu;
    }
    m.cholesky().map(|c| c.solve(&-&now.jtr))
}

/// Standard deviations of ωn = √(σ² + ωd²) and ζ = σ/ωn from the
/// covariance of (σ, ωd): g Σ gᵀ with g = ∇ωn = (σ, ωd)/ωn and
/// ∇ζ = (ωd², −σωd)/ωn³.
fn modal_sd(l: C64, cov: &DMatrix<f64>) -> (f64, f64) {
    let (s, wd) = (-l.re, l.im);
    let wn = l.norm();
    let quad = |g: [f64; 2]| {
        let v =
            g[0] * g[0] * cov[(0, 0)] + 2.0 * g[0] * g[1] * cov[(0, 1)] + g[1] * g[1] * cov[(1, 1)];
        v.max(0.0).sqrt()
    };
    (
        quad([s / wn, wd / wn]),
        quad([wd * wd / wn.powi(3), -s * wd / wn.powi(3)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Receptances Σᵣ Rₒᵣ/(iω − λᵣ) + conj of two modes with complex
    /// residues, plus an upper residual.
    fn modal_sum(w: &[f64], poles: &[C64], residues: &[[C64; 2]]) -> Vec<Vec<C64>> {
        (0..2)
            .map(|o| {
                w.iter()
                    .map(|&wk| {
                        let s = C64::new(0.0, wk);
                        poles
                            .iter()
                            .zip(residues)
                            .map(|(&l, r)| r[o] / (s - l) + r[o].conj() / (s - l.conj()))
                            .sum::<C64>()
                            + 1e-3
                    })
                    .collect()
            })
            .collect()
    }

    fn pole(wn: f64, zeta: f64) -> C64 {
        C64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
    }

    #[test]
    fn exact_data_give_back_the_poles_from_a_rough_start() {
        let w: Vec<f64> = (1..=300).map(|k| 0.1 * k as f64).collect();
        let truth = [pole(8.0, 0.02), pole(19.0, 0.035)];
        let residues = [
            [C64::new(0.0, -0.05), C64::new(0.002, -0.03)],
            [C64::new(0.0, -0.02), C64::new(-0.001, 0.04)],
        ];
        let h = modal_sum(&w, &truth, &residues);
        let start = [pole(8.08, 0.025), pole(18.9, 0.028)];
        let r = refine(&w, &h, &start, &[], &Deadline::none())
            .unwrap()
            .expect("a regular start");
        for (found, want) in r.poles.iter().zip(&truth) {
            assert!(
                (found - want).norm() < 1e-9 * want.norm(),
                "{found} vs {want}"
            );
        }
        assert!(r.cost.1 < 1e-20 * r.cost.0.max(1.0), "{:?}", r.cost);
        // no noise: the covariance vanishes with the residual
        assert!(
            r.omega_n_sd.iter().chain(&r.zeta_sd).all(|&s| s < 1e-9),
            "{r:?}"
        );
        for (x, want) in r.coefficients[1]
            .iter()
            .zip([0.002, -0.03, -0.001, 0.04, 1e-3])
        {
            assert!((x - want).abs() < 1e-9, "{x} vs {want}");
        }
    }

    #[test]
    fn two_equal_poles_are_not_refined_and_a_deadline_stops_it() {
        let w: Vec<f64> = (1..=100).map(|k| 0.2 * k as f64).collect();
        let p = pole(8.0, 0.02);
        let h = modal_sum(&w, &[p], &[[C64::new(0.0, -0.05), C64::new(0.0, -0.03)]]);
        assert_eq!(refine(&w, &h, &[p, p], &[], &Deadline::none()), Ok(None));
        let late = Deadline::after(std::time::Duration::ZERO);
        assert_eq!(
            refine(&w, &h, &[pole(8.1, 0.03)], &[], &late),
            Err(crate::solver::SolverError::DeadlineExceeded)
        );
    }
}
