//! Hessenberg reduction A = Q H Qᵀ (faer, blocked Householder) and shifted
//! solves (sI − H) z = c for many shifts at once, O(N²) each (Laub's
//! frequency-response method).
//!
//! The solve eliminates the subdiagonal from the last column to the first
//! with 2 × 2 column operations and pivoting between adjacent columns
//! (Gaussian elimination with partial pivoting on the flipped transpose, so
//! its stability is that of ordinary Hessenberg LU): (sI − H) G = R, R upper
//! triangular, z = G R⁻¹c. Column i of R is final once row i is eliminated,
//! so the back substitution runs alongside: only O(N) storage per shift is
//! live (in L1), H is only read, and each step is a vectorised column
//! update.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::{
    apply_block_householder_sequence_transpose_on_the_left_in_place_scratch,
    apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj,
};
use faer::linalg::qr::no_pivoting::factor::recommended_block_size;
use faer::{Conj, Mat, Par};
use nalgebra::DMatrix;

use super::{C64, view, view_mut};

/// A = Q H Qᵀ with Q orthogonal, H upper Hessenberg.
pub struct Hessenberg {
    /// H, zero below the subdiagonal.
    pub h: DMatrix<f64>,
    /// faer's in-place result: the reflectors below the subdiagonal.
    reflectors: DMatrix<f64>,
    /// The block Householder factors.
    factor: Mat<f64>,
}

impl Hessenberg {
    /// Reduces a square A.
    pub fn new(a: &DMatrix<f64>) -> Self {
        let n = a.nrows();
        super::parallelism(0);
        let mut reflectors = a.clone();
        let bs = recommended_block_size::<f64>(n.saturating_sub(1), n.saturating_sub(1)).max(1);
        let mut factor = Mat::<f64>::zeros(bs, n.saturating_sub(1));
        if n > 1 {
            let scratch = hessenberg_in_place_scratch::<f64>(n, bs, Par::Seq, Default::default());
            hessenberg_in_place(
                view_mut(&mut reflectors),
                factor.as_mut(),
                Par::Seq,
                MemStack::new(&mut MemBuffer::new(scratch)),
                Default::default(),
            );
        }
        let h = DMatrix::from_fn(
            n,
            n,
            |i, j| if i <= j + 1 { reflectors[(i, j)] } else { 0.0 },
        );
        Hessenberg {
            h,
            reflectors,
            factor,
        }
    }

    /// QᵀX for a real X with N rows.
    pub fn q_transpose_times(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let n = self.h.nrows();
        let mut out = x.clone();
        if n < 2 {
            return out;
        }
        let k = x.ncols();
        let bs = self.factor.nrows();
        let reflectors = view(&self.reflectors).submatrix(1, 0, n - 1, n - 1);
        let scratch = apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<f64>(
            n - 1,
            bs,
            k,
        );
        apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
            reflectors,
            self.factor.as_ref(),
            Conj::No,
            view_mut(&mut out).subrows_mut(1, n - 1),
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(scratch)),
        );
        out
    }
}

/// zⱼ = (sⱼI − H)⁻¹c for every shift sⱼ; `None` where sⱼI − H is singular.
/// The elimination is compiled for the CPU's best instruction set (`pulp`:
/// AVX2 and FMA on x86-64-v3).
pub fn solve_shifted(h: &DMatrix<f64>, shifts: &[C64], c: &[C64]) -> Vec<Option<Vec<C64>>> {
    pulp::Arch::new().dispatch(SolveShifted { h, shifts, c })
}

/// [`solve_shifted`]'s loop, to be compiled once per instruction set: its
/// body (and [`eliminate`]) inlined into pulp's `#[target_feature]` entry.
struct SolveShifted<'a> {
    h: &'a DMatrix<f64>,
    shifts: &'a [C64],
    c: &'a [C64],
}

impl pulp::WithSimd for SolveShifted<'_> {
    type Output = Vec<Option<Vec<C64>>>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        let n = self.h.nrows();
        let mut work = Work::new(n);
        let mut out = Vec::with_capacity(self.shifts.len());
        for &s in self.shifts {
            let solved = eliminate(self.h.as_slice(), n, s, self.c, &mut work);
            out.push(if solved { work.unwind() } else { None });
        }
        out
    }
}

/// Buffers for one shift, reused from shift to shift.
struct Work {
    /// The running (not yet final) column, re and im.
    r: (Vec<f64>, Vec<f64>),
    /// The right-hand side as the back substitution consumes it.
    rhs: (Vec<f64>, Vec<f64>),
    /// w = R⁻¹c.
    w: Vec<C64>,
    /// Multiplier and swap flag of each column operation.
    m: Vec<C64>,
    swap: Vec<bool>,
}

impl Work {
    fn new(n: usize) -> Self {
        Work {
            r: (vec![0.0; n], vec![0.0; n]),
            rhs: (vec![0.0; n], vec![0.0; n]),
            w: vec![C64::new(0.0, 0.0); n],
            m: vec![C64::new(0.0, 0.0); n],
            swap: vec![false; n],
        }
    }

    /// z = G₍N−1₎ ⋯ G₁ w.
    fn unwind(&self) -> Option<Vec<C64>> {
        let mut z = self.w.clone();
        for i in 1..z.len() {
            let (lo, hi) = (z[i - 1], z[i]);
            if self.swap[i] {
                (z[i - 1], z[i]) = (hi - self.m[i] * lo, lo);
            } else {
                z[i] = hi - self.m[i] * lo;
            }
        }
        z.iter()
            .all(|v| v.re.is_finite() && v.im.is_finite())
            .then_some(z)
    }
}

/// The column elimination of sI − H (H column-major, n × n) with the back
/// substitution of R w = c alongside; fills `work.w`, `work.m`,
/// `work.swap`. `false` at a zero pivot (singular).
#[inline(always)]
fn eliminate(h: &[f64], n: usize, s: C64, c: &[C64], work: &mut Work) -> bool {
    if n == 0 {
        return true;
    }
    let Work {
        r: (r_re, r_im),
        rhs: (b_re, b_im),
        w,
        m,
        swap,
    } = work;
    let col = |j: usize| &h[j * n..(j + 1) * n];
    // the running column starts as column n−1 of sI − H
    for (k, &hk) in col(n - 1).iter().enumerate() {
        (r_re[k], r_im[k]) = (-hk, 0.0);
        (b_re[k], b_im[k]) = (c[k].re, c[k].im);
    }
    r_re[n - 1] += s.re;
    r_im[n - 1] += s.im;
    for i in (1..n).rev() {
        let fresh = col(i - 1);
        // pivot on row i: the fresh column's −h[i, i−1] or the running r_i
        let a_i = C64::new(-fresh[i], 0.0);
        let r_i = C64::new(r_re[i], r_im[i]);
        let swapped = a_i.norm_sqr() > r_i.norm_sqr();
        let (pivot, other) = if swapped { (a_i, r_i) } else { (r_i, a_i) };
        if pivot.norm_sqr() == 0.0 {
            return false;
        }
        let mi = other / pivot;
        let wi = C64::new(b_re[i], b_im[i]) / pivot;
        (m[i], w[i], swap[i]) = (mi, wi, swapped);
        // row i−1 of the fresh column carries the shift
        let d = i - 1;
        let a_d = C64::new(s.re - fresh[d], s.im);
        let r_d = C64::new(r_re[d], r_im[d]);
        let (x, y) = if swapped { (a_d, r_d) } else { (r_d, a_d) };
        let b_d = C64::new(b_re[d], b_im[d]) - x * wi;
        let r_new = y - mi * x;
        // rows 0..i−1: R's column i is the pivot column x; the other, minus
        // m times it, becomes the running column; rhs −= x wᵢ
        let rows = ..d;
        let (rr, ri, br, bi, hf) = (
            &mut r_re[rows],
            &mut r_im[rows],
            &mut b_re[rows],
            &mut b_im[rows],
            &fresh[rows],
        );
        if swapped {
            // x = a (real), y = r
            for k in 0..d {
                let h = hf[k];
                rr[k] = mi.re.mul_add(h, rr[k]);
                ri[k] = mi.im.mul_add(h, ri[k]);
                br[k] = wi.re.mul_add(h, br[k]);
                bi[k] = wi.im.mul_add(h, bi[k]);
            }
        } else {
            // x = r, y = a (real)
            for k in 0..d {
                let (xr, xi) = (rr[k], ri[k]);
                rr[k] = mi.im.mul_add(xi, (-mi.re).mul_add(xr, -hf[k]));
                ri[k] = (-mi.re).mul_add(xi, -mi.im * xr);
                br[k] = wi.im.mul_add(xi, (-wi.re).mul_add(xr, br[k]));
                bi[k] = (-wi.re).mul_add(xi, (-wi.im).mul_add(xr, bi[k]));
            }
        }
        (r_re[d], r_im[d]) = (r_new.re, r_new.im);
        (b_re[d], b_im[d]) = (b_d.re, b_d.im);
    }
    let p = C64::new(r_re[0], r_im[0]);
    if p.norm_sqr() == 0.0 {
        return false;
    }
    w[0] = C64::new(b_re[0], b_im[0]) / p;
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        DMatrix::from_fn(n, n, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
    }

    #[test]
    fn reduction_is_an_orthogonal_similarity() {
        for n in [1, 2, 5, 40, 130] {
            let a = random(n, 7 + n as u64);
            let hs = Hessenberg::new(&a);
            // Qᵀ A Q = H  ⇔  Qᵀ (Qᵀ Aᵀ)ᵀ = H
            let qt_a = hs.q_transpose_times(&a);
            let qt_a_q = hs.q_transpose_times(&qt_a.transpose()).transpose();
            let err = (&qt_a_q - &hs.h).amax();
            assert!(
                err <= 1e-13 * a.amax() * n as f64,
                "n={n}: ‖QᵀAQ − H‖ = {err:e}"
            );
            for j in 0..n {
                for i in j + 2..n {
                    assert_eq!(hs.h[(i, j)], 0.0);
                }
            }
        }
    }

    #[test]
    fn shifted_solves_match_dense_solves() {
        // sizes around the lane count, shifts beside eigenvalues and zero
        for n in [1, 2, 3, 9, 64] {
            let hs = Hessenberg::new(&random(n, n as u64));
            let c: Vec<C64> = (0..n)
                .map(|i| C64::new(1.0 + i as f64, -0.5 * i as f64))
                .collect();
            let shifts: Vec<C64> = (0..19)
                .map(|k| C64::new(0.01 * k as f64 - 0.05, 0.3 * k as f64 - 2.0))
                .collect();
            let got = solve_shifted(&hs.h, &shifts, &c);
            assert_eq!(got.len(), shifts.len());
            for (s, z) in shifts.iter().zip(&got) {
                let a = DMatrix::from_fn(n, n, |i, j| {
                    (if i == j { *s } else { C64::new(0.0, 0.0) }) - hs.h[(i, j)]
                });
                let z = z.as_ref().expect("regular");
                let residual = (&a * nalgebra::DVector::from_column_slice(z))
                    - nalgebra::DVector::from_column_slice(&c);
                let scale = a.norm() * z.iter().map(|v| v.norm()).fold(0.0, f64::max);
                assert!(
                    residual.norm() <= 1e-13 * scale,
                    "n={n} s={s}: residual {:e}",
                    residual.norm()
                );
            }
        }
    }

    #[test]
    fn a_shift_at_an_eigenvalue_is_singular() {
        // H = [[1, 2], [0, 3]] has eigenvalue 3 (and h₁₀ = 0)
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 0.0, 3.0]);
        let c = [C64::new(1.0, 0.0), C64::new(1.0, 0.0)];
        let got = solve_shifted(&h, &[C64::new(3.0, 0.0), C64::new(2.0, 0.0)], &c);
        assert!(got[0].is_none());
        // (2I − H) z = c: z₁ = −1, z₀ = (1 + 2 z₁)/1 = −1
        let z = got[1].as_ref().unwrap();
        assert!(
            (z[0] - C64::new(-1.0, 0.0)).norm() < 1e-15
                && (z[1] - C64::new(-1.0, 0.0)).norm() < 1e-15
        );
    }
}
