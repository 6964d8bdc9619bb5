//! Free response of M ẍ + C ẋ + K x = 0 by the matrix exponential of the
//! state matrix (ERRATA 6: no modal expansion, so no failure for repeated or
//! defective eigenvalues, rigid-body modes or unequal masses).

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};

use super::Model;
use super::state::state_form;
use crate::solver::linalg::{self, view};
use crate::solver::{Deadline, SolverResult, all_finite};

/// Motion per DOF: `displacement[dof][sample]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub displacement: Vec<Vec<f64>>,
    pub velocity: Vec<Vec<f64>>,
}

/// Name of the method, reported to clients.
pub const METHOD: &str = "state-space matrix exponential";

/// Samples per block of the blocked recurrence on uniform grids.
const BLOCK: usize = 64;

/// y(t) = e^{At} y₀ with y = [x; ẋ] (5.6.5). The grid is walked in time
/// order with one e^{AΔ} per distinct step Δ; on a uniform grid the first
/// block of B states is stepped and each next block is Y ← e^{ABh} Y, one
/// matrix product per B samples.
pub fn free_response(
    model: &Model,
    x0: &[f64],
    v0: &[f64],
    times: &[f64],
    deadline: &Deadline,
) -> SolverResult<Motion> {
    let n = model.dofs();
    let a = state_form(model)?.a;
    let y0 = DVector::from_iterator(2 * n, x0.iter().chain(v0).copied());
    let states = match uniform_step(times) {
        Some(h) if times.len() > 2 * BLOCK => blocked(&a, &y0, times[0], h, times.len(), deadline)?,
        _ => walk(&a, &y0, times, deadline)?,
    };
    let mut displacement = crate::solver::empty_series(n, times.len());
    let mut velocity = crate::solver::empty_series(n, times.len());
    for col in states.column_iter() {
        for d in 0..n {
            displacement[d].push(col[d]);
            velocity[d].push(col[n + d]);
        }
    }
    for series in displacement.iter().chain(&velocity) {
        all_finite("displacement", series)?;
    }
    Ok(Motion {
        displacement,
        velocity,
    })
}

/// The step h when t_i = t₀ + i h for all i (to 1e-12 relative).
fn uniform_step(times: &[f64]) -> Option<f64> {
    if times.len() < 3 {
        return None;
    }
    let h = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    let tol = 1e-12
        * times[times.len() - 1]
            .abs()
            .max(times[0].abs())
            .max(h.abs());
    (h > 0.0
        && times
            .iter()
            .enumerate()
            .all(|(i, &t)| (t - (times[0] + i as f64 * h)).abs() <= tol))
    .then_some(h)
}

/// Any grid: visit times in ascending order, caching e^{AΔ} by Δ.
fn walk(
    a: &DMatrix<f64>,
    y0: &DVector<f64>,
    times: &[f64],
    deadline: &Deadline,
) -> SolverResult<DMatrix<f64>> {
    let mut order: Vec<usize> = (0..times.len()).collect();
    order.sort_by(|&i, &j| times[i].total_cmp(&times[j]));
    let mut cache: HashMap<u64, DMatrix<f64>> = HashMap::new();
    let mut out = DMatrix::zeros(y0.len(), times.len());
    let (mut t, mut y) = (0.0, y0.clone());
    for &i in &order {
        deadline.check()?;
        let dt = times[i] - t;
        if dt != 0.0 {
            if cache.len() > 256 {
                cache.clear();
            }
            let phi = cache
                .entry(dt.to_bits())
                .or_insert_with(|| linalg::expm(&(a * dt)));
            y = &*phi * y;
            t = times[i];
        }
        out.set_column(i, &y);
    }
    Ok(out)
}

/// Uniform grid t₀ + i h, i < count, in blocks of B columns.
fn blocked(
    a: &DMatrix<f64>,
    y0: &DVector<f64>,
    t0: f64,
    h: f64,
    count: usize,
    deadline: &Deadline,
) -> SolverResult<DMatrix<f64>> {
    let dim = y0.len();
    let phi = linalg::expm(&(a * h));
    let first = if t0 == 0.0 {
        let _clean = crate::solver::linalg::avx::Clean;
        y0.clone()
    } else {
        linalg::expm(&(a * t0)) * y0
    };
    let mut out = faer::Mat::<f64>::zeros(dim, count);
    let mut y = first;
    for i in 0..BLOCK {
        if i > 0 {
            y = &phi * &y;
        }
        for (r, v) in y.iter().enumerate() {
            out[(r, i)] = *v;
        }
    }
    // e^{A B h} by squaring e^{A h} (B = 64 = 2⁶)
    let mut jump = phi;
    for _ in 0..BLOCK.trailing_zeros() {
        jump = &jump * &jump;
    }
    let jump = view(&jump);
    let mut start = BLOCK;
    while start < count {
        deadline.check()?;
        let width = BLOCK.min(count - start);
        let (done, rest) = out.as_mut().split_at_col_mut(start);
        faer::linalg::matmul::matmul(
            rest.subcols_mut(0, width),
            faer::Accum::Replace,
            jump,
            done.as_ref().subcols(start - BLOCK, width),
            1.0,
            faer::Par::Seq,
        );
        start += width;
    }
    Ok(linalg::to_dmatrix(out.as_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::mdof::model::{Spring, assemble};

    /// RK4 on M ẍ + C ẋ + K x = 0 with a fine step: the independent reference.
    fn rk4(model: &Model, x0: &[f64], v0: &[f64], t: f64, steps: usize) -> Vec<f64> {
        let n = model.dofs();
        let sf = state_form(model).unwrap();
        let mut y = DVector::from_iterator(2 * n, x0.iter().chain(v0).copied());
        let h = t / steps as f64;
        for _ in 0..steps {
            let k1 = &sf.a * &y;
            let k2 = &sf.a * (&y + &k1 * (0.5 * h));
            let k3 = &sf.a * (&y + &k2 * (0.5 * h));
            let k4 = &sf.a * (&y + &k3 * h);
            y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        y.iter().copied().collect()
    }

    #[test]
    fn damped_chain_with_unequal_masses_matches_rk4_on_both_grids() {
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: 3.0,
                damping: 0.1,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: 1.0,
                damping: 0.05,
            },
            Spring {
                i: 1,
                j: Some(2),
                stiffness: 2.0,
                damping: 0.0,
            },
        ];
        let model = assemble(&[1.0, 2.0, 0.5], &springs);
        let (x0, v0) = ([0.1, -0.2, 0.3], [0.0, 0.5, -0.1]);
        let uniform: Vec<f64> = (0..400).map(|i| i as f64 * 0.025).collect();
        let m = free_response(&model, &x0, &v0, &uniform, &Deadline::none()).unwrap();
        let listed = [7.3, 0.0, 2.5];
        let l = free_response(&model, &x0, &v0, &listed, &Deadline::none()).unwrap();
        for (k, t) in [(0usize, 0.0f64), (150, 3.75), (399, 9.975)] {
            let k = &k;
            let r = rk4(&model, &x0, &v0, t, 20_000);
            for d in 0..3 {
                assert!(
                    (m.displacement[d][*k] - r[d]).abs() < 1e-10,
                    "t={t} dof {d}"
                );
                assert!(
                    (m.velocity[d][*k] - r[3 + d]).abs() < 1e-10,
                    "t={t} dof {d}"
                );
            }
        }
        let r = rk4(&model, &x0, &v0, 7.3, 20_000);
        for d in 0..3 {
            assert!((l.displacement[d][0] - r[d]).abs() < 1e-10);
            assert_eq!(l.displacement[d][1], x0[d]);
        }
    }

    #[test]
    fn rigid_body_drift_is_a_plus_b_t() {
        // free-free pair: the centre of mass moves as a + b t
        let model = assemble(
            &[1.0, 3.0],
            &[Spring {
                i: 0,
                j: Some(1),
                stiffness: 4.0,
                damping: 0.0,
            }],
        );
        let (x0, v0) = ([0.0, 0.0], [1.0, 1.0]);
        let times: Vec<f64> = (0..200).map(|i| i as f64 * 0.1).collect();
        let m = free_response(&model, &x0, &v0, &times, &Deadline::none()).unwrap();
        for (k, t) in times.iter().enumerate() {
            assert!(
                (m.displacement[0][k] - t).abs() < 1e-10
                    && (m.displacement[1][k] - t).abs() < 1e-10
            );
        }
    }

    #[test]
    fn undamped_motion_conserves_energy() {
        let springs = [
            Spring {
                i: 0,
                j: None,
                stiffness: 5.0,
                damping: 0.0,
            },
            Spring {
                i: 0,
                j: Some(1),
                stiffness: 2.0,
                damping: 0.0,
            },
            Spring {
                i: 1,
                j: None,
                stiffness: 1.0,
                damping: 0.0,
            },
        ];
        let model = assemble(&[2.0, 1.0], &springs);
        let times: Vec<f64> = (0..5000).map(|i| i as f64 * 0.01).collect();
        let m =
            free_response(&model, &[1.0, -0.5], &[0.0, 0.3], &times, &Deadline::none()).unwrap();
        let energy = |k: usize| {
            let x = DVector::from_vec(vec![m.displacement[0][k], m.displacement[1][k]]);
            let v = DVector::from_vec(vec![m.velocity[0][k], m.velocity[1][k]]);
            0.5 * v.dot(&(&model.mass * &v)) + 0.5 * x.dot(&(&model.stiffness * &x))
        };
        let e0 = energy(0);
        for k in (0..times.len()).step_by(97) {
            assert!((energy(k) / e0 - 1.0).abs() < 1e-10, "k={k}");
        }
    }
}
