//! The check every complex-mode expansion passes before it is used: its
//! response is put back into the equation it solves, at the frequencies
//! where it is most sensitive, and the error that leaves is estimated by
//! the expansion itself. A failing check sends the sweep to an exact path.

use nalgebra::{DMatrix, DVector};

use super::params::SweepParams;
use super::state_eigen::times;
use crate::solver::linalg::{self, C64};
use crate::solver::mdof::Model;

/// Z(ω) = K − ω²M + iωC, the dynamic stiffness of the equation an
/// expansion solves: the model's own (physical coordinates) or Λ − ω²I +
/// iωD (modal coordinates).
pub(super) struct Dynamic<'a> {
    pub(super) k: &'a DMatrix<f64>,
    pub(super) m: &'a DMatrix<f64>,
    pub(super) c: Option<&'a DMatrix<f64>>,
}

impl Dynamic<'_> {
    /// The model's own K − ω²M + iωC.
    pub(super) fn of(model: &Model) -> Dynamic<'_> {
        Dynamic {
            k: &model.stiffness,
            m: &model.mass,
            c: model.damping.as_ref(),
        }
    }

    /// Z(ωⱼ) xⱼ for each column j of X, as real matrix products.
    fn times(&self, omegas: &[f64], x: &DMatrix<C64>) -> DMatrix<C64> {
        let (kx, mx) = (times(self.k, x), times(self.m, x));
        let cx = self.c.map(|c| times(c, x));
        DMatrix::from_fn(x.nrows(), x.ncols(), |i, j| {
            let w = omegas[j];
            let iw_c = cx
                .as_ref()
                .map_or(C64::new(0.0, 0.0), |c| c[(i, j)] * C64::new(0.0, w));
            kx[(i, j)] - mx[(i, j)] * (w * w) + iw_c
        })
    }
}

/// An expansion for any force f, in the coordinates of its [`Dynamic`]:
/// X(ω) f = Σₖ φₖ (ℓₖᵀf)/(iω − λₖ) (and, for a pole marked `conj`, its
/// conjugate φ̄ₖ (ℓ̄ₖᵀf)/(iω − λ̄ₖ)), + Σᵣ uᵣ (uᵣᵀf)/(λᵣ − ω² + iωdᵣ) over
/// the undamped modes on their own. For symmetric M, C, K the left
/// vectors are ℓₖ = φₖ/aₖ with aₖ = 2λₖφₖᵀMφₖ + φₖᵀCφₖ (5.6.5).
pub(super) struct Spectral {
    pub(super) lambda: Vec<C64>,
    /// φₖ as columns.
    pub(super) shapes: DMatrix<C64>,
    /// ℓₖ as columns.
    pub(super) lefts: DMatrix<C64>,
    pub(super) conj: Vec<bool>,
    /// Undamped modes on their own: shapes uᵣ as columns, λᵣ and dᵣ.
    pub(super) alone: Alone,
}

/// Modes of an expansion that keep their undamped form,
/// uᵣ (uᵣᵀf)/(λᵣ − ω² + iωdᵣ).
#[derive(Clone)]
pub(super) struct Alone {
    pub(super) shapes: DMatrix<f64>,
    pub(super) lambda: Vec<f64>,
    pub(super) damping: Vec<f64>,
}

impl Alone {
    pub(super) fn none(n: usize) -> Alone {
        Alone {
            shapes: DMatrix::zeros(n, 0),
            lambda: Vec::new(),
            damping: Vec::new(),
        }
    }

    /// 1/(λᵣ − ω² + iωdᵣ).
    fn inverse_denominator(&self, r: usize, omega: f64) -> C64 {
        C64::new(self.lambda[r] - omega * omega, omega * self.damping[r]).inv()
    }
}

impl Spectral {
    /// X(ωⱼ) fⱼ for each column j of F.
    fn apply(&self, omegas: &[f64], f: &DMatrix<C64>) -> DMatrix<C64> {
        let lt = self.lefts.transpose();
        let (lf, lf_conj) = (
            complex_times(&lt, f),
            complex_times(&lt, &f.map(|v| v.conj())),
        );
        let c = DMatrix::from_fn(lf.nrows(), lf.ncols(), |k, j| {
            lf[(k, j)] / (C64::new(0.0, omegas[j]) - self.lambda[k])
        });
        // conj(φ̄ (ℓ̄ᵀf)/(iω − λ̄)) = φ (ℓᵀf̄)/(−iω − λ)
        let c_conj = DMatrix::from_fn(lf.nrows(), lf.ncols(), |k, j| {
            if self.conj[k] {
                lf_conj[(k, j)] / (C64::new(0.0, -omegas[j]) - self.lambda[k])
            } else {
                C64::new(0.0, 0.0)
            }
        });
        let mut x = complex_times(&self.shapes, &c)
            + complex_times(&self.shapes, &c_conj).map(|v| v.conj());
        if !self.alone.lambda.is_empty() {
            let u = &self.alone.shapes;
            let uf = times(&u.transpose(), f);
            let q = DMatrix::from_fn(uf.nrows(), uf.ncols(), |r, j| {
                uf[(r, j)] * self.alone.inverse_denominator(r, omegas[j])
            });
            x += times(u, &q);
        }
        x
    }

    /// The same expansion in coordinates x = Φy: shapes and left vectors
    /// multiplied by Φ (for symmetric modes φ = Φq, ℓ = Φq/a).
    pub(super) fn mapped(&self, phi: &DMatrix<f64>) -> Spectral {
        let map = |m: &DMatrix<C64>| times(phi, m);
        Spectral {
            lambda: self.lambda.clone(),
            shapes: map(&self.shapes),
            lefts: map(&self.lefts),
            conj: self.conj.clone(),
            alone: Alone {
                shapes: linalg::matmul(phi, &self.alone.shapes),
                ..self.alone.clone()
            },
        }
    }

    /// The frequencies to check: ω = Im λ of every peak, where the response
    /// is most sensitive to an error in λ (|λ| for a real pole); not at a
    /// rigid-body pole (|λ| ≤ [`rigid_pole`](SweepParams::rigid_pole) |λ|ₘₐₓ, rounding noise about 0).
    fn check_frequencies(&self) -> Vec<f64> {
        let undamped_poles: Vec<C64> = self
            .alone
            .lambda
            .iter()
            .zip(&self.alone.damping)
            .map(|(&l, &d)| C64::new(-0.5 * d, 0.0) + C64::new(0.25 * d * d - l, 0.0).sqrt())
            .collect();
        let top = self
            .lambda
            .iter()
            .fold(0.0f64, |m, l| m.max(l.norm()))
            .max(undamped_poles.iter().fold(0.0f64, |m, l| m.max(l.norm())));
        let poles: Vec<f64> = self
            .lambda
            .iter()
            .chain(&undamped_poles)
            .filter(|l| l.norm() > SweepParams::DEFAULT.rigid_pole * top)
            .map(|l| if l.im != 0.0 { l.im.abs() } else { l.norm() })
            .collect();
        let mut chosen = poles;
        chosen.sort_by(f64::total_cmp);
        chosen.dedup();
        chosen
    }

    /// Whether X(ω)F solves Z(ω)x = F to
    /// [`expansion`](SweepParams::expansion): at each
    /// check frequency the residual r = Z x − F, mapped back through the
    /// expansion, e = X(ω) r, estimates x's error to first order. Accepted
    /// when every ‖e‖∞ ≤ tolerance · max ‖x‖∞. The rounding in r is part of
    /// e, so a problem too ill-conditioned for that accuracy in double
    /// precision fails too, and goes to an exact path.
    pub(super) fn solves(&self, z: &Dynamic, force: &DVector<C64>) -> bool {
        let omegas = self.check_frequencies();
        let f = DMatrix::from_fn(force.len(), omegas.len(), |i, _| force[i]);
        let x = self.apply(&omegas, &f);
        let r = z.times(&omegas, &x) - f;
        let e = self.apply(&omegas, &r);
        let amax = |m: &DMatrix<C64>| m.iter().fold(0.0f64, |a, v| a.max(v.norm()));
        let (error, size) = (amax(&e), amax(&x));
        error.is_finite() && size.is_finite() && error <= SweepParams::DEFAULT.expansion * size
    }
}

/// A·B for complex A and B, as four real products.
fn complex_times(a: &DMatrix<C64>, b: &DMatrix<C64>) -> DMatrix<C64> {
    let (ar, ai) = (a.map(|v| v.re), a.map(|v| v.im));
    let (br, bi) = (b.map(|v| v.re), b.map(|v| v.im));
    let re = linalg::matmul(&ar, &br) - linalg::matmul(&ai, &bi);
    let im = linalg::matmul(&ar, &bi) + linalg::matmul(&ai, &br);
    re.zip_map(&im, C64::new)
}
