//! One output of an expansion of independent terms as partial fractions,
//! evaluated a SIMD register at a time (compiled for the CPU's best
//! instruction set through `pulp`): the inner loop of the resonance search.

use nalgebra::DMatrix;
use pulp::Simd;

use super::params::SweepParams;
use super::terms::{Term, ZERO};
use super::{Coefficients, Evaluator};
use crate::solver::linalg::C64;

/// One output of an expansion of independent terms as partial fractions,
/// X_o(ω) = Σⱼ rⱼ / (αⱼ − γⱼω² + i(βⱼ + δⱼω)):
/// - a mode: r = B_or gᵣ over λᵣ − ω² + iωdᵣ (5.6.5);
/// - a pole: r = B_ok ρ s over iω − μ;
/// - a conjugate pair in columns k, k+1, B_ok(u + ũ) + B_o,k+1·i(u − ũ) with
///   u = s/(iω − μ), ũ = s̃/(iω − μ̄): the poles μ and μ̄ with residues
///   s(B_ok + iB_o,k+1) and s̃(B_ok − iB_o,k+1).
///
/// Each fraction costs one real reciprocal, r·d̄/|d|², a register's width
/// at a time (four on AVX2), where [`Evaluator::at_output`] takes a complex
/// division per column (two per pair); the resonance search evaluates
/// single outputs thousands of times.
pub struct Fractions {
    /// αⱼ, γⱼ, βⱼ, δⱼ, Re rⱼ, Im rⱼ, each padded to a multiple of
    /// [`PADDED_TO`] with r = 0 over d = 1.
    alpha: Vec<f64>,
    gamma: Vec<f64>,
    beta: Vec<f64>,
    delta: Vec<f64>,
    r_re: Vec<f64>,
    r_im: Vec<f64>,
    /// The instruction sets found on this CPU, detected once.
    arch: pulp::Arch,
}

/// The columns' lengths are a multiple of this, so that every register
/// width pulp chooses (1, 2, 4 or 8 doubles) divides them: no tail.
const PADDED_TO: usize = 8;

impl Fractions {
    /// Output `o` of `terms` with basis `b`, for ω ≤ `omega_max`; `None`
    /// when a coefficient is too large for the products to stay finite.
    fn of(b: &DMatrix<f64>, terms: &[Term], o: usize, omega_max: f64) -> Option<Fractions> {
        let w = omega_max.abs().max(1.0);
        let fits = |x: f64, scale: f64| x.abs() * scale <= SweepParams::DEFAULT.fraction_range;
        let mut f = Fractions {
            alpha: Vec::new(),
            gamma: Vec::new(),
            beta: Vec::new(),
            delta: Vec::new(),
            r_re: Vec::new(),
            r_im: Vec::new(),
            arch: pulp::Arch::new(),
        };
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
            f.push(alpha, gamma, beta, delta, r);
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
        if !ok {
            return None;
        }
        while !f.alpha.len().is_multiple_of(PADDED_TO) {
            f.push(1.0, 0.0, 0.0, 0.0, ZERO);
        }
        Some(f)
    }

    fn push(&mut self, alpha: f64, gamma: f64, beta: f64, delta: f64, r: C64) {
        self.alpha.push(alpha);
        self.gamma.push(gamma);
        self.beta.push(beta);
        self.delta.push(delta);
        self.r_re.push(r.re);
        self.r_im.push(r.im);
    }

    /// X_o(ω); `None` when some |d|² is below
    /// [`fraction_floor`](SweepParams::fraction_floor) (then the
    /// caller divides exactly). [`Fractions::sum`], compiled for the CPU's
    /// best instruction set (AVX2 and FMA on x86-64-v3).
    pub fn at(&self, omega: f64) -> Option<C64> {
        self.arch.dispatch(Sum {
            fractions: self,
            omega,
        })
    }

    /// Σ r·d̄/|d|² with d = α − γω² + i(β + δω), a register at a time
    /// (`simd`'s width); `None` when some |d|² is below
    /// [`fraction_floor`](SweepParams::fraction_floor) or the sum is not
    /// finite.
    #[inline(always)]
    pub(super) fn sum<S: Simd>(&self, simd: S, omega: f64) -> Option<C64> {
        let (alpha, gamma, beta, delta) = (
            S::as_simd_f64s(&self.alpha).0,
            S::as_simd_f64s(&self.gamma).0,
            S::as_simd_f64s(&self.beta).0,
            S::as_simd_f64s(&self.delta).0,
        );
        let (r_re, r_im) = (S::as_simd_f64s(&self.r_re).0, S::as_simd_f64s(&self.r_im).0);
        let (w, w2) = (simd.splat_f64s(omega), simd.splat_f64s(omega * omega));
        let one = simd.splat_f64s(1.0);
        let (mut re, mut im) = (simd.splat_f64s(0.0), simd.splat_f64s(0.0));
        let mut floor = simd.splat_f64s(f64::INFINITY);
        for j in 0..alpha.len() {
            // a = α − γω², b = β + δω, |d|² = a² + b²
            let a = simd.negate_mul_add_e_f64s(gamma[j], w2, alpha[j]);
            let b = simd.mul_add_e_f64s(delta[j], w, beta[j]);
            let q = simd.mul_add_e_f64s(a, a, simd.mul_f64s(b, b));
            floor = simd.min_f64s(floor, q);
            let inv = simd.div_f64s(one, q);
            // r·d̄ = (r_re a + r_im b) + i(r_im a − r_re b)
            let x_re = simd.mul_add_e_f64s(r_re[j], a, simd.mul_f64s(r_im[j], b));
            let x_im = simd.negate_mul_add_e_f64s(r_re[j], b, simd.mul_f64s(r_im[j], a));
            re = simd.mul_add_e_f64s(x_re, inv, re);
            im = simd.mul_add_e_f64s(x_im, inv, im);
        }
        let x = C64::new(simd.reduce_sum_f64s(re), simd.reduce_sum_f64s(im));
        (simd.reduce_min_f64s(floor) >= SweepParams::DEFAULT.fraction_floor
            && x.re.is_finite()
            && x.im.is_finite())
        .then_some(x)
    }
}

/// [`Fractions::sum`] at one ω, to be compiled once per instruction set:
/// inlined into pulp's `#[target_feature]` entry.
struct Sum<'a> {
    fractions: &'a Fractions,
    omega: f64,
}

impl pulp::WithSimd for Sum<'_> {
    type Output = Option<C64>;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Option<C64> {
        self.fractions.sum(simd, self.omega)
    }
}

impl Evaluator {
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
}

/// One output's response, by partial fractions where the expansion has
/// independent terms, else by [`Evaluator::at_output`].
pub struct OutputResponse<'a> {
    eval: &'a Evaluator,
    output: usize,
    pub(super) fractions: Option<Fractions>,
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
