//! One output of an expansion of independent terms as partial fractions,
//! evaluated four at a time in SIMD registers: the inner loop of the
//! resonance search.

use nalgebra::DMatrix;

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
    pub(super) fn sum(&self, omega: f64) -> Option<C64> {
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
