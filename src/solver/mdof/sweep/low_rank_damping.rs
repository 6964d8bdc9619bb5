//! `"modal coordinates with low-rank damping"`: non-classical damping of
//! low rank r (a few dashpots) in M-orthonormal modal coordinates, solved
//! per frequency by the Woodbury identity in O(n r²); its resonance search
//! may run on the complex modes instead ([`Evaluator::for_refinement`]).

use std::time::Duration;

use nalgebra::{DMatrix, DVector};

use super::modal_superposition::Coupled;
use super::params::SweepParams;
use super::state_eigen::modal_state_expansion;
use super::{Coefficients, Evaluator};
use crate::solver::linalg::{self, C64};
use crate::solver::{Deadline, SolverResult};

/// (Λ − ω²I + iω ŨSŨᵀ) q = g in M-orthonormal modal coordinates, with
/// C = U diag(s) Uᵀ of rank r and Ũ = ΦᵀU.
pub struct LowRank {
    pub(super) lambda: Vec<f64>,
    pub(super) gain: Vec<C64>,
    pub(super) u: DMatrix<f64>,
    pub(super) s: Vec<f64>,
    /// diag(ΦᵀCΦ), for the peak windows.
    pub(super) modal_damping: Vec<f64>,
}

impl LowRank {
    /// Woodbury with D = Λ − ω² kept away from zero: modes J at resonance get
    /// D_jj = ρⱼ and the difference moves into the update, so
    /// A = D' + V T Vᵀ with V = [Ũ, e_J], T = diag(iωs, dⱼ − ρⱼ), and
    /// q = D'⁻¹g − D'⁻¹V T (I + VᵀD'⁻¹V T)⁻¹ VᵀD'⁻¹g: O(n(r + |J|)²).
    pub(super) fn at(&self, w: f64) -> Option<Vec<C64>> {
        let (n, r) = (self.lambda.len(), self.s.len());
        let w2 = w * w;
        let mut near = Vec::new();
        let inv_d: Vec<f64> = (0..n)
            .map(|j| {
                let d = self.lambda[j] - w2;
                let tau = SweepParams::DEFAULT.near_resonance * (self.lambda[j].abs() + w2);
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

/// C = U diag(s) Uᵀ from the DOFs C touches, when they are few (at most
/// n/8, or one): the eigen-decomposition of that block, eigenvalues below
/// 10⁻¹³ of the largest dropped; returns Ũ = ΦᵀU (n × r) and s.
pub(super) fn low_rank(c: &DMatrix<f64>, phi: &DMatrix<f64>) -> Option<(DMatrix<f64>, Vec<f64>)> {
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
        .filter(|&k| sigma[k].abs() > SweepParams::DEFAULT.low_rank_drop * big)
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
    /// The evaluator for the resonance search, when it is not this one: the
    /// low-rank path's complex modes (of the state form in modal
    /// coordinates, D = ŨSŨᵀ) once [`expansion_pays`] for these outputs,
    /// since Woodbury costs O(n r²) per output and frequency where the
    /// complex modes' partial fractions cost O(n); `None` otherwise, when
    /// the eigendecomposition (which cannot stop at the deadline) would not
    /// end before it, or when an eigenvalue is ill-conditioned.
    pub(super) fn for_refinement(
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
        let outputs: Vec<usize> = (0..outputs).collect();
        // the search locates on these modes; Woodbury gives the amplitudes
        Ok(modal_state_expansion(&coupled, &outputs)?.map(|(e, _)| e))
    }
}

/// Seconds per N³ of the N × N state eigendecomposition (re-tuned as
/// docs/BENCHMARKS.md says, like the two below).
const STATE_EIGEN_SECONDS_PER_N3: f64 = 1e-9;

/// Nanoseconds per n(1 + r²) of one Woodbury evaluation of one output.
const WOODBURY_NS_PER_N_R2: f64 = 12.0;

/// Nanoseconds per pole of one output's partial fractions.
const FRACTION_NS_PER_POLE: f64 = 0.27;

/// Whether the resonance search over `outputs` DOFs of an n-DOF model
/// with damping of rank r costs more by Woodbury than by the complex
/// modes: up to 2n extrema per output, ~15 evaluations each; one costs
/// [`WOODBURY_NS_PER_N_R2`] · n(1 + r²) by Woodbury and
/// [`FRACTION_NS_PER_POLE`] · 2n as partial fractions, after an
/// eigendecomposition of [`STATE_EIGEN_SECONDS_PER_N3`] · (2n)³.
pub(super) fn expansion_pays(n: usize, r: usize, outputs: usize) -> bool {
    let (n, r) = (n as f64, r as f64);
    let evaluations = outputs as f64 * 2.0 * n * 15.0;
    let woodbury = evaluations * WOODBURY_NS_PER_N_R2 * n * (1.0 + r * r);
    let eigen_ns = STATE_EIGEN_SECONDS_PER_N3 * 1e9 * (2.0 * n).powi(3);
    let modes = eigen_ns + evaluations * FRACTION_NS_PER_POLE * 2.0 * n;
    woodbury > modes
}
