//! The coefficient model shared by the methods: X_o(ω) = Σₖ B_ok zₖ(ω),
//! each zₖ a [`Term`] (a mode, a pole, or half of a conjugate pair), or
//! all of them at once for [`LowRank`] coupling.

use super::LowRank;
use super::params::SweepParams;
use crate::solver::linalg::C64;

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

pub(super) const ZERO: C64 = C64::new(0.0, 0.0);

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
    pub(super) fn peak_window(&self) -> Option<(f64, f64)> {
        match *self {
            Term::Mode {
                lambda,
                damping,
                gain,
            } if lambda > 0.0 && gain != ZERO => {
                let w = lambda.sqrt();
                Some((
                    w,
                    (1.5 * damping / w).max(SweepParams::DEFAULT.narrowest_window),
                ))
            }
            Term::Pair {
                mu,
                imaginary: false,
                ..
            } if mu.im > 0.0 => {
                let w = mu.norm();
                Some((
                    w,
                    (-3.0 * mu.re / w).max(SweepParams::DEFAULT.narrowest_window),
                ))
            }
            _ => None,
        }
    }
}
