//! Hessenberg reduction A = Q H Qᵀ (faer, blocked Householder) and shifted
//! solves (sI − H) z = c for many shifts at once, O(N²) each (Laub's
//! frequency-response method).
//!
//! The solve eliminates the subdiagonal from the last column to the first
//! with 2 × 2 column operations and pivoting between adjacent columns
//! (Gaussian elimination with partial pivoting on the flipped transpose, so
//! its stability is that of ordinary Hessenberg LU): (sI − H) G = R, R upper
//! triangular, z = G R⁻¹c. Column i of R is final once row i is eliminated,
//! so the back substitution runs alongside and only O(N) storage per shift
//! is live: a batch of shifts streams through H once, one SIMD lane each.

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

/// Shifts solved side by side: one SIMD lane each.
const LANES: usize = 8;
type Lane = [f64; LANES];

/// zⱼ = (sⱼI − H)⁻¹c for every shift sⱼ; `None` where sⱼI − H is singular.
pub fn solve_shifted(h: &DMatrix<f64>, shifts: &[C64], c: &[C64]) -> Vec<Option<Vec<C64>>> {
    let mut work = Work::new(h.nrows());
    shifts
        .chunks(LANES)
        .flat_map(|batch| work.batch(h, batch, c))
        .collect()
}

/// Per-batch buffers, reused from batch to batch.
struct Work {
    /// The running (not yet final) column, re and im.
    r: (Vec<Lane>, Vec<Lane>),
    /// The right-hand side as the back substitution consumes it.
    rhs: (Vec<Lane>, Vec<Lane>),
    /// w = R⁻¹c.
    w: (Vec<Lane>, Vec<Lane>),
    /// Multiplier and swap flag (0 or 1) of each column operation.
    m: (Vec<Lane>, Vec<Lane>),
    swap: Vec<Lane>,
}

impl Work {
    fn new(n: usize) -> Self {
        let v = || vec![[0.0; LANES]; n];
        Work {
            r: (v(), v()),
            rhs: (v(), v()),
            w: (v(), v()),
            m: (v(), v()),
            swap: v(),
        }
    }

    fn batch(&mut self, h: &DMatrix<f64>, shifts: &[C64], c: &[C64]) -> Vec<Option<Vec<C64>>> {
        let n = h.nrows();
        let mut s = (LANES_ZERO, LANES_ZERO);
        for (l, sl) in shifts.iter().enumerate() {
            (s.0[l], s.1[l]) = (sl.re, sl.im);
        }
        let ok = eliminate_dispatch(h.as_slice(), n, s, c, self);
        let mut out: Vec<Option<Vec<C64>>> = Vec::with_capacity(shifts.len());
        for (l, &good) in ok.iter().enumerate().take(shifts.len()) {
            out.push(good.then(|| self.unwind(n, l)).flatten());
        }
        out
    }

    /// z = G₍N−1₎ ⋯ G₁ w for lane l.
    fn unwind(&self, n: usize, l: usize) -> Option<Vec<C64>> {
        let mut z: Vec<C64> = (0..n)
            .map(|i| C64::new(self.w.0[i][l], self.w.1[i][l]))
            .collect();
        for i in 1..n {
            let m = C64::new(self.m.0[i][l], self.m.1[i][l]);
            let (lo, hi) = (z[i - 1], z[i]);
            if self.swap[i][l] != 0.0 {
                (z[i - 1], z[i]) = (hi - m * lo, lo);
            } else {
                z[i] = hi - m * lo;
            }
        }
        z.iter()
            .all(|v| v.re.is_finite() && v.im.is_finite())
            .then_some(z)
    }
}

const LANES_ZERO: Lane = [0.0; LANES];

/// Runs [`eliminate`] with AVX2 and FMA where the CPU has them.
fn eliminate_dispatch(
    h: &[f64],
    n: usize,
    s: (Lane, Lane),
    c: &[C64],
    work: &mut Work,
) -> [bool; LANES] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports the features the function is compiled for.
        return unsafe { eliminate_avx2(h, n, s, c, work) };
    }
    eliminate(h, n, s, c, work)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn eliminate_avx2(
    h: &[f64],
    n: usize,
    s: (Lane, Lane),
    c: &[C64],
    work: &mut Work,
) -> [bool; LANES] {
    eliminate(h, n, s, c, work)
}

/// The column elimination of sI − H (H column-major, n × n) for one batch,
/// with the back substitution of R w = c alongside; fills `work.w`,
/// `work.m`, `work.swap`. Returns which lanes had no zero pivot.
#[inline(always)]
fn eliminate(h: &[f64], n: usize, s: (Lane, Lane), c: &[C64], work: &mut Work) -> [bool; LANES] {
    let mut ok = [true; LANES];
    if n == 0 {
        return ok;
    }
    let Work {
        r: (r_re, r_im),
        rhs: (b_re, b_im),
        w: (w_re, w_im),
        m: (m_re, m_im),
        swap,
    } = work;
    let col = |j: usize| &h[j * n..(j + 1) * n];
    // the running column starts as column n−1 of sI − H
    for (k, &hk) in col(n - 1).iter().enumerate() {
        r_re[k] = [-hk; LANES];
        r_im[k] = LANES_ZERO;
        b_re[k] = [c[k].re; LANES];
        b_im[k] = [c[k].im; LANES];
    }
    for l in 0..LANES {
        r_re[n - 1][l] += s.0[l];
        r_im[n - 1][l] += s.1[l];
    }
    for i in (1..n).rev() {
        let fresh = col(i - 1);
        // pivot on row i: the fresh column's −h[i, i−1] or the running r_i
        let a_i = -fresh[i];
        let (mut p, mut mr, mut mi, mut wr, mut wi) =
            (LANES_ZERO, LANES_ZERO, LANES_ZERO, LANES_ZERO, LANES_ZERO);
        for l in 0..LANES {
            let (rr, ri) = (r_re[i][l], r_im[i][l]);
            let swapped = a_i * a_i > rr * rr + ri * ri;
            // pivot (pr, pi), other (or, oi)
            let (pr, pi, or, oi) = if swapped {
                (a_i, 0.0, rr, ri)
            } else {
                (rr, ri, a_i, 0.0)
            };
            let d = pr * pr + pi * pi;
            if d == 0.0 {
                ok[l] = false;
            }
            let inv = 1.0 / d;
            p[l] = if swapped { 1.0 } else { 0.0 };
            mr[l] = (or * pr + oi * pi) * inv;
            mi[l] = (oi * pr - or * pi) * inv;
            let (br, bi) = (b_re[i][l], b_im[i][l]);
            wr[l] = (br * pr + bi * pi) * inv;
            wi[l] = (bi * pr - br * pi) * inv;
        }
        (m_re[i], m_im[i], swap[i], w_re[i], w_im[i]) = (mr, mi, p, wr, wi);
        // rows 0..i: R's column i is the pivot column, the other minus m
        // times it becomes the running column; rhs −= R[.., i] wᵢ
        for k in 0..i {
            let a_re = -fresh[k];
            let (sr, si) = if k == i - 1 {
                (s.0, s.1)
            } else {
                (LANES_ZERO, LANES_ZERO)
            };
            let (rr, ri) = (&mut r_re[k], &mut r_im[k]);
            let (br, bi) = (&mut b_re[k], &mut b_im[k]);
            for l in 0..LANES {
                let (ar, ai) = (a_re + sr[l], si[l]);
                // pivot column x = r + p(a − r), other y = a + r − x
                let xr = rr[l] + p[l] * (ar - rr[l]);
                let xi = ri[l] + p[l] * (ai - ri[l]);
                let yr = ar + rr[l] - xr;
                let yi = ai + ri[l] - xi;
                rr[l] = yr - (mr[l] * xr - mi[l] * xi);
                ri[l] = yi - (mr[l] * xi + mi[l] * xr);
                br[l] -= xr * wr[l] - xi * wi[l];
                bi[l] -= xr * wi[l] + xi * wr[l];
            }
        }
    }
    for l in 0..LANES {
        let (pr, pi) = (r_re[0][l], r_im[0][l]);
        let d = pr * pr + pi * pi;
        if d == 0.0 {
            ok[l] = false;
        }
        let (br, bi) = (b_re[0][l], b_im[0][l]);
        w_re[0][l] = (br * pr + bi * pi) / d;
        w_im[0][l] = (bi * pr - br * pi) / d;
    }
    ok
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
