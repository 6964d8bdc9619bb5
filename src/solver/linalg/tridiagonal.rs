//! Tridiagonal–diagonal reduction of a symmetric indefinite pair (B, J),
//! J = diag(±1) (Tisseur, SIAM J. Matrix Anal. Appl. 26, 2004): HᵀBH = T
//! tridiagonal and HᵀJH = J₂ another signature, with H J-orthogonal; then
//! (J + sB)⁻¹ = H (J₂ + sT)⁻¹ Hᵀ, so each shift s costs one O(N)
//! tridiagonal solve.
//!
//! Column k is reduced by a Householder reflector on the trailing indices
//! of each sign (orthogonal, and J-orthogonal since J is constant there),
//! then one hyperbolic rotation between the two survivors, and a swap that
//! brings the survivor to k + 1. The trailing indices stay sorted, +1
//! before −1, so both reflectors act on contiguous ranges. The hyperbolic
//! rotation of t = min/max of the two survivors has condition
//! √((1 + t)/(1 − t)): the reduction declines beyond [`ROTATION_LIMIT`]
//! (a breakdown, as in non-symmetric Lanczos); H is not orthogonal, so
//! the caller checks what it computes through it.
//!
//! The pencil J₂ + λT then gives its eigenvalues to the Ehrlich–Aberth
//! iteration, O(N) per root and sweep through the three-term recurrence of
//! det(J₂ + λT), and its eigenvectors to inverse iteration, O(N) each
//! ([`Reduction::eigenvalues`], [`Reduction::eigenpairs`]): the eigenpairs
//! of a symmetric quadratic eigenproblem in O(N²) after the O(N³)
//! reduction, where a dense eigensolver's Schur iteration costs ~10N³.

use nalgebra::DMatrix;

use super::C64;

/// Largest condition number of one hyperbolic rotation.
pub const ROTATION_LIMIT: f64 = 1e3;

/// One J-orthogonal factor of H = G₁G₂⋯G_K.
enum Step {
    /// I − τvvᵀ with v supported on `start..start + v.len()`, v₀ = 1.
    Reflector { start: usize, tau: f64, v: Vec<f64> },
    /// [[c, −s], [−s, c]] on indices (p, q), c² − s² = 1.
    Rotation { p: usize, q: usize, c: f64, s: f64 },
    /// Exchange of indices i and j.
    Swap(usize, usize),
}

/// HᵀBH = T = tridiag(off, diag, off), HᵀJH = diag(signature).
pub struct Reduction {
    pub diag: Vec<f64>,
    pub off: Vec<f64>,
    pub signature: Vec<f64>,
    steps: Vec<Step>,
}

/// Reduces (B, J) with B symmetric (only its lower triangle is read) and
/// J = diag(+1 × `positives`, −1 × rest). `None` when a hyperbolic
/// rotation's condition exceeds [`ROTATION_LIMIT`] or B is not finite.
pub fn reduce(b: DMatrix<f64>, positives: usize) -> Option<Reduction> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports the features the function is compiled for.
        return unsafe { reduce_avx2(b, positives) };
    }
    reduce_with(b, positives)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn reduce_avx2(b: DMatrix<f64>, positives: usize) -> Option<Reduction> {
    reduce_with(b, positives)
}

/// [`reduce`], inlined into each instruction-set variant.
#[inline(always)]
fn reduce_with(mut b: DMatrix<f64>, positives: usize) -> Option<Reduction> {
    let n = b.nrows();
    for j in 0..n {
        for i in 0..j {
            b[(i, j)] = b[(j, i)];
        }
    }
    if b.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut signature: Vec<f64> = (0..n)
        .map(|i| if i < positives { 1.0 } else { -1.0 })
        .collect();
    let mut steps = Vec::new();
    for k in 0..n.saturating_sub(2) {
        let t0 = k + 1;
        // the first −1 among the trailing indices
        let q0 = (t0..n).find(|&i| signature[i] < 0.0).unwrap_or(n);
        let pair: Vec<Step> = [(t0, q0), (q0, n)]
            .into_iter()
            .filter(|&(lo, hi)| hi > lo + 1)
            .filter_map(|(lo, hi)| reflector(&b, k, lo, hi))
            .collect();
        apply_two_sided(&mut b, t0, &pair);
        steps.extend(pair);
        let (beta, gamma) = (b[(t0, k)], if q0 < n { b[(q0, k)] } else { 0.0 });
        let mut survivor = t0;
        if q0 > t0 && q0 < n && gamma != 0.0 {
            if beta == 0.0 {
                survivor = q0;
            } else {
                let (t, keep_p) = if beta.abs() > gamma.abs() {
                    (gamma / beta, true)
                } else {
                    (beta / gamma, false)
                };
                let kappa = ((1.0 + t.abs()) / (1.0 - t.abs())).sqrt();
                if kappa.is_nan() || kappa > ROTATION_LIMIT {
                    return None;
                }
                let c = 1.0 / ((1.0 - t) * (1.0 + t)).sqrt();
                let step = Step::Rotation {
                    p: t0,
                    q: q0,
                    c,
                    s: t * c,
                };
                mirror(&mut b, &[t0, q0]);
                rotate_two_sided(&mut b, k, &step);
                steps.push(step);
                if !keep_p {
                    survivor = q0;
                }
            }
        }
        if survivor != t0 {
            mirror(&mut b, &[t0, survivor]);
            swap_two_sided(&mut b, t0, survivor);
            signature.swap(t0, survivor);
            steps.push(Step::Swap(t0, survivor));
        }
        for i in t0 + 1..n {
            b[(i, k)] = 0.0;
            b[(k, i)] = 0.0;
        }
    }
    Some(Reduction {
        diag: (0..n).map(|i| b[(i, i)]).collect(),
        off: (0..n.saturating_sub(1)).map(|i| b[(i + 1, i)]).collect(),
        signature,
        steps,
    })
}

/// The reflector I − τvvᵀ on `lo..hi` with (I − τvvᵀ) x = β e_lo for
/// x = B[lo..hi, k] (LAPACK's dlarfg); `None` when x is already β e_lo.
#[inline(always)]
fn reflector(b: &DMatrix<f64>, k: usize, lo: usize, hi: usize) -> Option<Step> {
    let n = b.nrows();
    let x = &b.as_slice()[k * n + lo..k * n + hi];
    let alpha = x[0];
    let tail = x[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
    if tail == 0.0 {
        return None;
    }
    let beta = -alpha.signum() * alpha.hypot(tail);
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    let mut v: Vec<f64> = x.iter().map(|x| x * scale).collect();
    v[0] = 1.0;
    Some(Step::Reflector { start: lo, tau, v })
}

/// B ← G B G for the product G = I − VTVᵀ of reflectors on disjoint
/// ranges of the trailing block t0.. (V = [v₁ v₂ …], T = diag(τ)), and
/// column and row k, which become Σ βᵣ e_loᵣ: Y = BV,
/// W = YT − ½VT(VᵀY)T, B −= VWᵀ + WVᵀ, in one pass over B for Y and one
/// for the update (each column sits in at most one range).
#[inline(always)]
fn apply_two_sided(b: &mut DMatrix<f64>, t0: usize, pair: &[Step]) {
    let n = b.nrows();
    let k = t0 - 1;
    let parts: Vec<(usize, f64, &[f64])> = pair
        .iter()
        .filter_map(|s| match s {
            Step::Reflector { start, tau, v } => Some((*start, *tau, v.as_slice())),
            _ => None,
        })
        .collect();
    if parts.is_empty() {
        return;
    }
    // column k: G x = β e_lo per range, β = x₀ − τ vᵀx (v₀ = 1)
    for &(lo, tau, v) in &parts {
        let x_dot: f64 = (lo..lo + v.len()).map(|i| b[(i, k)] * v[i - lo]).sum();
        let beta = b[(lo, k)] - tau * x_dot;
        for i in lo..lo + v.len() {
            b[(i, k)] = 0.0;
            b[(k, i)] = 0.0;
        }
        b[(lo, k)] = beta;
        b[(k, lo)] = beta;
    }
    let data = b.as_mut_slice();
    let len = n - t0;
    // Y = BV from the lower triangle alone (as in dsymv): column j gives
    // yᵣ[j..] += B[j.., j] vᵣ[j] and yᵣ[j] += B[j+1.., j]·vᵣ[j+1..]
    let mut y: Vec<Vec<f64>> = vec![vec![0.0; len]; parts.len()];
    for j in t0..n {
        let col = &data[j * n + j..(j + 1) * n];
        for (r, &(lo, _, v)) in parts.iter().enumerate() {
            let hi = lo + v.len();
            let from = lo.max(j + 1);
            if from < hi {
                y[r][j - t0] += dot(&col[from - j..hi - j], &v[from - lo..]);
            }
            if (lo..hi).contains(&j) {
                let vj = v[j - lo];
                for (yi, &a) in y[r][j - t0..].iter_mut().zip(col) {
                    *yi = vj.mul_add(a, *yi);
                }
            }
        }
    }
    // W = YT − ½ V T M T with M = VᵀY
    let mut w = y.clone();
    for (r, &(_, tau_r, _)) in parts.iter().enumerate() {
        w[r].iter_mut().for_each(|x| *x *= tau_r);
    }
    for &(lo_s, tau_s, v_s) in &parts {
        for (r, &(_, tau_r, _)) in parts.iter().enumerate() {
            let m_sr = dot(v_s, &y[r][lo_s - t0..lo_s - t0 + v_s.len()]);
            let c = 0.5 * tau_s * m_sr * tau_r;
            for (x, &vi) in w[r][lo_s - t0..].iter_mut().zip(v_s) {
                *x -= c * vi;
            }
        }
    }
    // B −= VWᵀ + WVᵀ on the lower triangle
    for j in t0..n {
        let col = &mut data[j * n + j..(j + 1) * n];
        for (r, &(lo, _, v)) in parts.iter().enumerate() {
            let hi = lo + v.len();
            let from = lo.max(j);
            let wj = w[r][j - t0];
            if from < hi {
                for (a, &vi) in col[from - j..hi - j].iter_mut().zip(&v[from - lo..]) {
                    *a = (-vi).mul_add(wj, *a);
                }
            }
            if (lo..hi).contains(&j) {
                let vj = v[j - lo];
                for (a, &wi) in col.iter_mut().zip(&w[r][j - t0..]) {
                    *a = (-wi).mul_add(vj, *a);
                }
            }
        }
    }
}

/// Copies the lower triangle of rows and columns `idx` into the upper, so
/// that they are whole before a rotation or swap touches them.
#[inline(always)]
fn mirror(b: &mut DMatrix<f64>, idx: &[usize]) {
    let n = b.nrows();
    for &p in idx {
        for j in p + 1..n {
            b[(p, j)] = b[(j, p)];
        }
        for i in 0..p {
            b[(i, p)] = b[(p, i)];
        }
    }
}

/// B ← G B G for a hyperbolic rotation G on (p, q), rows and columns k..
/// (G is symmetric).
#[inline(always)]
fn rotate_two_sided(b: &mut DMatrix<f64>, k: usize, step: &Step) {
    let &Step::Rotation { p, q, c, s } = step else {
        return;
    };
    let n = b.nrows();
    for j in k..n {
        let (x, y) = (b[(p, j)], b[(q, j)]);
        b[(p, j)] = c * x - s * y;
        b[(q, j)] = c * y - s * x;
    }
    for i in k..n {
        let (x, y) = (b[(i, p)], b[(i, q)]);
        b[(i, p)] = c * x - s * y;
        b[(i, q)] = c * y - s * x;
    }
}

/// Exchanges indices i and j of B (rows and columns).
#[inline(always)]
fn swap_two_sided(b: &mut DMatrix<f64>, i: usize, j: usize) {
    b.swap_rows(i, j);
    b.swap_columns(i, j);
}

impl Reduction {
    /// Y·H, in place, for the rows of y (N columns).
    pub fn times_h(&self, y: &mut DMatrix<f64>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { self.times_h_avx2(y) };
        }
        self.times_h_with(y)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn times_h_avx2(&self, y: &mut DMatrix<f64>) {
        self.times_h_with(y)
    }

    /// [`Reduction::times_h`], inlined into each instruction-set variant.
    #[inline(always)]
    fn times_h_with(&self, y: &mut DMatrix<f64>) {
        let rows = y.nrows();
        for step in &self.steps {
            match step {
                Step::Reflector { start, tau, v } => {
                    let data = y.as_mut_slice();
                    let mut u = vec![0.0; rows];
                    for (j, &vj) in (*start..).zip(v) {
                        for (ui, &a) in u.iter_mut().zip(&data[j * rows..(j + 1) * rows]) {
                            *ui = vj.mul_add(a, *ui);
                        }
                    }
                    for (j, &vj) in (*start..).zip(v) {
                        let t = tau * vj;
                        for (a, &ui) in data[j * rows..(j + 1) * rows].iter_mut().zip(&u) {
                            *a = (-t).mul_add(ui, *a);
                        }
                    }
                }
                &Step::Rotation { p, q, c, s } => {
                    for i in 0..rows {
                        let (x, z) = (y[(i, p)], y[(i, q)]);
                        y[(i, p)] = c * x - s * z;
                        y[(i, q)] = c * z - s * x;
                    }
                }
                &Step::Swap(i, j) => y.swap_columns(i, j),
            }
        }
    }

    /// (J₂ + sT) y = c by Gaussian elimination with partial pivoting
    /// (LAPACK's zgtsv), each pivot inverted once; `None` when singular.
    pub fn solve_shifted(&self, s: C64, c: &[C64]) -> Option<Vec<C64>> {
        let n = self.diag.len();
        if n == 0 {
            return Some(Vec::new());
        }
        let zero = C64::new(0.0, 0.0);
        let mut d: Vec<C64> = (0..n)
            .map(|i| s * self.diag[i] + self.signature[i])
            .collect();
        let mut du: Vec<C64> = self.off.iter().map(|&b| s * b).collect();
        let mut du2 = vec![zero; n];
        let mut x = c.to_vec();
        for i in 0..n - 1 {
            let dl = s * self.off[i];
            if d[i].l1_norm() >= dl.l1_norm() {
                let inv = reciprocal(d[i]);
                let fact = dl * inv;
                d[i] = inv;
                d[i + 1] -= fact * du[i];
                let xi = x[i];
                x[i + 1] -= fact * xi;
            } else {
                let inv = reciprocal(dl);
                let fact = d[i] * inv;
                d[i] = inv;
                let temp = d[i + 1];
                d[i + 1] = du[i] - fact * temp;
                if i + 2 < n {
                    du2[i] = du[i + 1];
                    du[i + 1] = -fact * du[i + 1];
                }
                du[i] = temp;
                let temp = x[i];
                x[i] = x[i + 1];
                x[i + 1] = temp - fact * x[i + 1];
            }
        }
        d[n - 1] = reciprocal(d[n - 1]);
        // d now holds the pivots' inverses
        x[n - 1] *= d[n - 1];
        if n > 1 {
            x[n - 2] = (x[n - 2] - du[n - 2] * x[n - 1]) * d[n - 2];
        }
        for i in (0..n.saturating_sub(2)).rev() {
            x[i] = (x[i] - du[i] * x[i + 1] - du2[i] * x[i + 2]) * d[i];
        }
        (d.iter().chain(&x).all(|v| v.is_finite())).then_some(x)
    }
}

/// Sweeps of the Aberth iteration before [`Reduction::eigenvalues`] gives up.
const ABERTH_SWEEPS: usize = 80;

/// A correction below this, relative, ends a root's iteration (its next
/// one would be at rounding level: the convergence is cubic).
const ABERTH_TOLERANCE: f64 = 1e-11;

/// Points per [`Reduction::newton_steps`] call, side by side.
const LANES: usize = 8;

/// Σⱼ 1/(z − zⱼ) + Σ_{zⱼ not real} 1/(z − z̄ⱼ), each zero denominator
/// (z itself) left out.
#[inline(always)]
fn aberth_sum(zr: &[f64], zi: &[f64], xr: f64, xi: f64) -> C64 {
    let (mut sr, mut si) = (0.0, 0.0);
    for (&r, &i) in zr.iter().zip(zi) {
        let dx = xr - r;
        let (dy, dc) = (xi - i, xi + i);
        let (d1, d2) = (dx * dx + dy * dy, dx * dx + dc * dc);
        let w1 = if d1 > 0.0 { 1.0 / d1 } else { 0.0 };
        let w2 = if d2 > 0.0 && i != 0.0 { 1.0 / d2 } else { 0.0 };
        sr += dx * (w1 + w2);
        si -= dy * w1 + dc * w2;
    }
    C64::new(sr, si)
}

impl Reduction {
    /// f/f′ for f(λ) = det(J₂ + λT) at [`LANES`] points at once, by the
    /// ratios rᵢ = fᵢ/fᵢ₋₁ of the leading minors: r₁ = σ₁ + λa₁,
    /// rᵢ = σᵢ + λaᵢ − λ²bᵢ₋₁²/rᵢ₋₁, and f′/f = Σ rᵢ′/rᵢ with
    /// rᵢ′ = aᵢ − (2λbᵢ₋₁² − λ²bᵢ₋₁²rᵢ₋₁′/rᵢ₋₁)/rᵢ₋₁: O(N), one complex
    /// reciprocal per row and lane. A lane whose ratio vanishes or
    /// overflows comes out not finite.
    #[inline(always)]
    fn newton_steps(&self, lr: [f64; LANES], li: [f64; LANES]) -> [C64; LANES] {
        let n = self.diag.len();
        let mut l2r = [0.0; LANES];
        let mut l2i = [0.0; LANES];
        for l in 0..LANES {
            l2r[l] = lr[l] * lr[l] - li[l] * li[l];
            l2i[l] = 2.0 * lr[l] * li[l];
        }
        // 1/r and r′ of the previous row, and Σ r′/r
        let (mut ir, mut ii) = ([0.0; LANES], [0.0; LANES]);
        let (mut dr, mut di) = ([0.0; LANES], [0.0; LANES]);
        let (mut sr, mut si) = ([0.0; LANES], [0.0; LANES]);
        for i in 0..n {
            let (a, sigma) = (self.diag[i], self.signature[i]);
            let b2 = if i == 0 {
                0.0
            } else {
                self.off[i - 1] * self.off[i - 1]
            };
            for l in 0..LANES {
                // λ²b²/r_{i−1} and λ²b² r′_{i−1}/r_{i−1}
                let (pr, pi) = (l2r[l] * b2, l2i[l] * b2);
                let (qr, qi) = (pr * ir[l] - pi * ii[l], pr * ii[l] + pi * ir[l]);
                let nr = lr[l] * a + sigma - qr;
                let ni = li[l] * a - qi;
                let (ur, ui) = (qr * dr[l] - qi * di[l], qr * di[l] + qi * dr[l]);
                // r′ = a − (2λb² − λ²b² r′/r)/r
                let (vr, vi) = (2.0 * lr[l] * b2 - ur, 2.0 * li[l] * b2 - ui);
                let ndr = a - (vr * ir[l] - vi * ii[l]);
                let ndi = -(vr * ii[l] + vi * ir[l]);
                let t = 1.0 / (nr * nr + ni * ni);
                (ir[l], ii[l]) = (nr * t, -ni * t);
                (dr[l], di[l]) = (ndr, ndi);
                sr[l] += ndr * ir[l] - ndi * ii[l];
                si[l] += ndr * ii[l] + ndi * ir[l];
            }
        }
        std::array::from_fn(|l| C64::new(sr[l], si[l]).inv())
    }

    /// The eigenvalues of J₂ + λT (det = 0) by the Ehrlich–Aberth iteration
    /// (Bini, Gemignani and Tisseur, SIAM J. Matrix Anal. Appl. 27, 2005),
    /// in its Jacobi form, λₖ ← λₖ − Nₖ/(1 − Nₖ Σⱼ≠ₖ 1/(λₖ − λⱼ)) with
    /// Nₖ = f/f′(λₖ), from `guesses` in the closed upper half plane: a real
    /// guess stands for one eigenvalue, a complex one for it and its
    /// conjugate (the iteration keeps that pattern, T and J₂ being real).
    /// `None` unless the guesses count N eigenvalues and all converge
    /// (|Δλₖ| ≤ [`ABERTH_TOLERANCE`]|λₖ|) within [`ABERTH_SWEEPS`].
    pub fn eigenvalues(&self, guesses: &[C64]) -> Option<Vec<C64>> {
        let n = self.diag.len();
        let real = guesses.iter().filter(|g| g.im == 0.0).count();
        if guesses.iter().any(|g| g.im < 0.0) || real + 2 * (guesses.len() - real) != n {
            return None;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { self.eigenvalues_avx2(guesses) };
        }
        self.eigenvalues_with(guesses)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn eigenvalues_avx2(&self, guesses: &[C64]) -> Option<Vec<C64>> {
        self.eigenvalues_with(guesses)
    }

    /// [`Reduction::eigenvalues`], inlined into each instruction-set
    /// variant.
    #[inline(always)]
    fn eigenvalues_with(&self, guesses: &[C64]) -> Option<Vec<C64>> {
        let count = guesses.len();
        let mut zr: Vec<f64> = guesses.iter().map(|g| g.re).collect();
        let mut zi: Vec<f64> = guesses.iter().map(|g| g.im).collect();
        let mut done = vec![false; count];
        for _ in 0..ABERTH_SWEEPS {
            let open: Vec<usize> = (0..count).filter(|&k| !done[k]).collect();
            if open.is_empty() {
                return Some((0..count).map(|k| C64::new(zr[k], zi[k])).collect());
            }
            let mut steps = Vec::with_capacity(open.len());
            for chunk in open.chunks(LANES) {
                let lane = |l: usize, z: &[f64]| chunk.get(l).map_or(z[chunk[0]], |&k| z[k]);
                let lr = std::array::from_fn(|l| lane(l, &zr));
                let li = std::array::from_fn(|l| lane(l, &zi));
                let s = self.newton_steps(lr, li);
                steps.extend_from_slice(&s[..chunk.len()]);
            }
            let mut deltas = Vec::with_capacity(open.len());
            for (&k, &step) in open.iter().zip(&steps) {
                let sum = aberth_sum(&zr, &zi, zr[k], zi[k]);
                let mut delta = step / (C64::new(1.0, 0.0) - step * sum);
                if zi[k] == 0.0 {
                    delta.im = 0.0;
                }
                if !delta.is_finite() {
                    return None;
                }
                deltas.push(delta);
            }
            for (&k, delta) in open.iter().zip(deltas) {
                zr[k] -= delta.re;
                zi[k] = (zi[k] - delta.im).abs();
                let size = zr[k] * zr[k] + zi[k] * zi[k];
                done[k] = delta.norm_sqr() <= ABERTH_TOLERANCE * ABERTH_TOLERANCE * size;
            }
        }
        None
    }

    /// Eigenpairs of J₂ + λT from approximate eigenvalues λₖ: refined
    /// eigenvalues and null vectors ψₖ (unit 2-norm). An eigenvalue alone
    /// gets one step of inverse iteration, the Rayleigh quotient
    /// λ = −ψᵀJ₂ψ/ψᵀTψ (bilinear: J₂ + λT is complex symmetric), and one
    /// more step from it. Eigenvalues chained within [`CLUSTER`] of each
    /// other, which inverse iteration cannot tell apart, are one cluster of
    /// c: subspace iteration on c vectors from their mean shift, kept
    /// T-orthogonal in the bilinear sense (ψᵢᵀTψⱼ = 0, as eigenvectors of
    /// distinct eigenvalues are), then Rayleigh–Ritz, the c × c pencil
    /// YᵀJ₂Y + λYᵀTY. `None` for a cluster above [`MAX_CLUSTER`] or at a
    /// breakdown.
    pub fn eigenpairs(&self, lambda: &[C64]) -> Option<(Vec<C64>, Vec<Vec<C64>>)> {
        let mut values = lambda.to_vec();
        let mut vectors: Vec<Option<Vec<C64>>> = vec![None; lambda.len()];
        for cluster in clusters(lambda) {
            if cluster.len() > MAX_CLUSTER {
                return None;
            }
            let shift = cluster.iter().map(|&j| lambda[j]).sum::<C64>() / cluster.len() as f64;
            if let [j] = cluster[..] {
                let y = self.inverse_step(shift, &start_vector(self.diag.len(), 0))?;
                let l = self.rayleigh_quotient(&y);
                let y = self.inverse_step(l, &y)?;
                values[j] = self.rayleigh_quotient(&y);
                vectors[j] = Some(y);
                continue;
            }
            let mut basis: Vec<Vec<C64>> = (0..cluster.len())
                .map(|c| start_vector(self.diag.len(), c))
                .collect();
            // the shift is off each eigenvalue by up to the cluster's width,
            // so the space converges at the rate width / distance to the
            // nearest other eigenvalue: enough steps for 10⁻¹⁶
            let width = cluster
                .iter()
                .map(|&j| (lambda[j] - shift).norm())
                .fold(0.0, f64::max);
            let gap = (0..lambda.len())
                .filter(|j| !cluster.contains(j))
                .map(|j| (lambda[j] - shift).norm())
                .fold(f64::INFINITY, f64::min);
            let rate = width / gap;
            if rate.is_nan() || rate >= 0.1 {
                return None;
            }
            let steps = ((-16.0 / rate.log10()).ceil() as usize).clamp(2, 16);
            for _ in 0..steps {
                for c in 0..basis.len() {
                    let mut y = self.inverse_step(shift, &basis[c])?;
                    for b in &basis[..c] {
                        let proj = self.t_product(b, &y) / self.t_product(b, b);
                        y.iter_mut().zip(b).for_each(|(v, w)| *v -= proj * w);
                    }
                    normalise(&mut y)?;
                    basis[c] = y;
                }
            }
            let (ritz, x) = self.ritz(&basis)?;
            for (c, &j) in cluster.iter().enumerate() {
                let mut v: Vec<C64> = (0..self.diag.len())
                    .map(|i| (0..basis.len()).map(|b| basis[b][i] * x[(b, c)]).sum())
                    .collect();
                normalise(&mut v)?;
                values[j] = ritz[c];
                vectors[j] = Some(v);
            }
        }
        Some((values, vectors.into_iter().collect::<Option<_>>()?))
    }

    /// Rayleigh–Ritz in span(Y): the eigenpairs of A + λB, A = YᵀJ₂Y,
    /// B = YᵀTY, as those of −B⁻¹A (complex Schur form, nalgebra, then
    /// back substitution on the triangle).
    /// When −B⁻¹A is a multiple of I to [`SEMISIMPLE`], the cluster is one
    /// semisimple eigenvalue (the eigenvectors of a nearly scalar matrix
    /// are set by its rounding): its space is the basis itself, whose
    /// vectors are T-orthogonal as eigenvectors must be.
    fn ritz(&self, basis: &[Vec<C64>]) -> Option<(Vec<C64>, DMatrix<C64>)> {
        let c = basis.len();
        let a = DMatrix::from_fn(c, c, |i, j| self.j_product(&basis[i], &basis[j]));
        let b = DMatrix::from_fn(c, c, |i, j| self.t_product(&basis[i], &basis[j]));
        let m = -b.lu().solve(&a)?;
        let mean = m.trace() / c as f64;
        let off_scalar = (&m - DMatrix::identity(c, c) * mean)
            .iter()
            .fold(0.0f64, |acc, v| acc.max(v.norm()));
        if off_scalar <= SEMISIMPLE * mean.norm() {
            return Some((vec![mean; c], DMatrix::identity(c, c)));
        }
        let (q, t) = nalgebra::Schur::try_new(m, f64::EPSILON, 100 * c)?.unpack();
        let values: Vec<C64> = (0..c).map(|k| t[(k, k)]).collect();
        let mut y = DMatrix::<C64>::zeros(c, c);
        let tiny = f64::EPSILON * t.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for k in 0..c {
            y[(k, k)] = C64::new(1.0, 0.0);
            for i in (0..k).rev() {
                let sum: C64 = (i + 1..=k).map(|j| t[(i, j)] * y[(j, k)]).sum();
                let mut den = t[(i, i)] - t[(k, k)];
                if den.norm() < tiny {
                    den = C64::new(tiny.max(f64::MIN_POSITIVE), 0.0);
                }
                y[(i, k)] = -sum / den;
            }
        }
        let x = q * y;
        x.iter().all(|v| v.is_finite()).then_some((values, x))
    }

    /// (J₂ + sT)⁻¹Ty normalised, the step of inverse iteration for the
    /// pencil ((J₂ + sT)⁻¹Tψ = ψ/(s − λ) for an eigenpair). A shift that
    /// is an eigenvalue to the last bit can leave an exact zero pivot or
    /// overflow; s then moves by ±10⁻¹³|s|.
    fn inverse_step(&self, s: C64, y: &[C64]) -> Option<Vec<C64>> {
        let ty = self.t_times(y);
        [1.0, 1.0 + 1e-13, 1.0 - 1e-13].into_iter().find_map(|f| {
            let mut x = self.solve_shifted(s * f, &ty)?;
            normalise(&mut x)?;
            Some(x)
        })
    }

    /// T y.
    fn t_times(&self, y: &[C64]) -> Vec<C64> {
        let n = self.diag.len();
        (0..n)
            .map(|i| {
                let mut ty = y[i] * self.diag[i];
                if i > 0 {
                    ty += y[i - 1] * self.off[i - 1];
                }
                if i + 1 < n {
                    ty += y[i + 1] * self.off[i];
                }
                ty
            })
            .collect()
    }

    /// −ψᵀJ₂ψ / ψᵀTψ.
    fn rayleigh_quotient(&self, y: &[C64]) -> C64 {
        -self.j_product(y, y) / self.t_product(y, y)
    }

    /// xᵀJ₂y (bilinear, no conjugate).
    fn j_product(&self, x: &[C64], y: &[C64]) -> C64 {
        x.iter()
            .zip(y)
            .zip(&self.signature)
            .map(|((a, b), s)| a * b * *s)
            .sum()
    }

    /// xᵀT y (bilinear, no conjugate).
    fn t_product(&self, x: &[C64], y: &[C64]) -> C64 {
        x.iter().zip(self.t_times(y)).map(|(a, b)| a * b).sum()
    }
}

/// Eigenvalues closer than this, relative, are one cluster for
/// [`Reduction::eigenpairs`].
const CLUSTER: f64 = 1e-5;

/// A cluster whose Ritz matrix is a multiple of I to this, relative, is
/// one semisimple eigenvalue for [`Reduction::eigenpairs`].
const SEMISIMPLE: f64 = 1e-9;

/// The largest cluster [`Reduction::eigenpairs`] takes.
const MAX_CLUSTER: usize = 32;

/// The indices of `lambda` grouped by single linkage: k and j in one group
/// when a chain of steps |λₐ − λ_b| ≤ [`CLUSTER`]|λₐ| joins them.
fn clusters(lambda: &[C64]) -> Vec<Vec<usize>> {
    let n = lambda.len();
    let mut group: Vec<usize> = (0..n).collect();
    let root = |group: &Vec<usize>, mut k: usize| {
        while group[k] != k {
            k = group[k];
        }
        k
    };
    for k in 0..n {
        for j in 0..k {
            if (lambda[j] - lambda[k]).norm_sqr() <= CLUSTER * CLUSTER * lambda[k].norm_sqr() {
                let (a, b) = (root(&group, j), root(&group, k));
                group[a.max(b)] = a.min(b);
            }
        }
    }
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut slot = vec![usize::MAX; n];
    for k in 0..n {
        let r = root(&group, k);
        if slot[r] == usize::MAX {
            slot[r] = out.len();
            out.push(Vec::new());
        }
        out[slot[r]].push(k);
    }
    out
}

/// 1/z with one real division (not finite for z = 0).
#[inline(always)]
fn reciprocal(z: C64) -> C64 {
    let t = 1.0 / z.norm_sqr();
    C64::new(z.re * t, -z.im * t)
}

/// Scales x to unit 2-norm; `None` when it is zero or not finite.
fn normalise(x: &mut [C64]) -> Option<()> {
    let norm = x.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    x.iter_mut().for_each(|v| *v /= norm);
    Some(())
}

/// The c-th start vector of inverse iteration: ones for c = 0, then
/// pseudo-random entries in (−1, 1).
fn start_vector(n: usize, c: usize) -> Vec<C64> {
    let mut s = 0x9e37_79b9_7f4a_7c15u64.wrapping_mul(c as u64 + 1);
    (0..n)
        .map(|_| {
            if c == 0 {
                return C64::new(1.0, 0.0);
            }
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            C64::new(2.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 1.0, 0.0)
        })
        .collect()
}

/// xᵀy with four partial sums (so that it vectorises).
#[inline(always)]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let tail: f64 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] = a[l].mul_add(b[l], acc[l]);
        }
    }
    acc.iter().sum::<f64>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_symmetric(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        let a = DMatrix::from_fn(n, n, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        });
        &a + a.transpose()
    }

    /// H formed from the steps: H = H·I.
    fn explicit_h(r: &Reduction, n: usize) -> DMatrix<f64> {
        let mut h = DMatrix::identity(n, n);
        r.times_h(&mut h);
        h
    }

    #[test]
    fn the_reduction_is_a_j_orthogonal_congruence_to_tridiagonal_form() {
        for (n, positives) in [
            (1, 1),
            (2, 1),
            (3, 0),
            (6, 3),
            (40, 20),
            (41, 13),
            (120, 60),
        ] {
            let b = random_symmetric(n, 11 + n as u64);
            let j = DMatrix::from_fn(n, n, |i, k| {
                if i != k {
                    0.0
                } else if i < positives {
                    1.0
                } else {
                    -1.0
                }
            });
            let r = reduce(b.clone(), positives).expect("no breakdown on this matrix");
            let h = explicit_h(&r, n);
            let t = DMatrix::from_fn(n, n, |i, k| match i.abs_diff(k) {
                0 => r.diag[i],
                1 => r.off[i.min(k)],
                _ => 0.0,
            });
            let j2 = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(r.signature.clone()));
            let scale = b.amax() * h.norm_squared();
            let e_b = (h.transpose() * &b * &h - &t).amax();
            let e_j = (h.transpose() * &j * &h - &j2).amax();
            assert!(
                e_b <= 1e-13 * scale && e_j <= 1e-13 * h.norm_squared(),
                "n={n}, p={positives}: ‖HᵀBH − T‖ = {e_b:e}, ‖HᵀJH − J₂‖ = {e_j:e}, ‖H‖² = {:e}",
                h.norm_squared()
            );
            let (p2, p) = (r.signature.iter().filter(|&&s| s > 0.0).count(), positives);
            assert_eq!(p2, p, "the signature's inertia is kept (Sylvester)");
        }
    }

    #[test]
    fn aberth_and_inverse_iteration_give_the_pencil_s_eigenpairs() {
        // truth: det(J₂ + λT) = 0 ⇔ T⁻¹J₂ψ = −λψ, by the dense eigensolver
        let (n, positives) = (24, 12);
        let r = reduce(random_symmetric(n, 3), positives).expect("no breakdown");
        let t = DMatrix::from_fn(n, n, |i, k| match i.abs_diff(k) {
            0 => r.diag[i],
            1 => r.off[i.min(k)],
            _ => 0.0,
        });
        let j2 = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(r.signature.clone()));
        let tj = t.clone().lu().solve(&j2).expect("T is invertible");
        let (mu, _) = crate::solver::linalg::eigen(&tj).unwrap();
        let truth: Vec<C64> = mu.iter().map(|m| -m).filter(|l| l.im >= 0.0).collect();
        // seeds 10⁻³ off, as the sweep's modal guesses are
        let seeds: Vec<C64> = truth
            .iter()
            .enumerate()
            .map(|(k, l)| {
                let off = C64::new(1e-3 * (k % 3) as f64, if l.im > 0.0 { 1e-3 } else { 0.0 });
                l * (C64::new(1.0, 0.0) + off)
            })
            .collect();
        let found = r.eigenvalues(&seeds).expect("converges");
        let (values, vectors) = r.eigenpairs(&found).expect("pairs");
        for l in &truth {
            let near = values
                .iter()
                .map(|v| (v - l).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                near <= 1e-10 * l.norm().max(1.0),
                "λ = {l}: nearest found {near:e} away"
            );
        }
        let t_norm = t.amax();
        for (l, psi) in values.iter().zip(&vectors) {
            let res = r
                .t_times(psi)
                .iter()
                .zip(psi)
                .zip(&r.signature)
                .map(|((tp, p), s)| (tp * l + p * *s).norm())
                .fold(0.0, f64::max);
            assert!(
                res <= 1e-12 * (1.0 + l.norm() * t_norm),
                "λ = {l}: ‖(J₂ + λT)ψ‖ = {res:e}"
            );
        }
        // a seed pattern that cannot be right (too few eigenvalues) is refused
        assert!(r.eigenvalues(&seeds[1..]).is_none());
    }

    #[test]
    fn shifted_solves_match_a_dense_solve() {
        let (n, positives) = (30, 15);
        let b = random_symmetric(n, 5);
        let r = reduce(b, positives).expect("no breakdown");
        let c: Vec<C64> = (0..n)
            .map(|i| C64::new(i as f64 - 7.0, 0.3 * i as f64))
            .collect();
        for s in [
            C64::new(0.0, 0.01),
            C64::new(0.0, 1.7),
            C64::new(0.2, -30.0),
        ] {
            let y = r.solve_shifted(s, &c).expect("nonsingular");
            let a = DMatrix::from_fn(n, n, |i, k| match i.abs_diff(k) {
                0 => s * r.diag[i] + r.signature[i],
                1 => s * r.off[i.min(k)],
                _ => C64::new(0.0, 0.0),
            });
            let res = &a * nalgebra::DVector::from_vec(y.clone())
                - nalgebra::DVector::from_vec(c.clone());
            let res = res.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let scale = a.iter().map(|z| z.norm()).fold(0.0, f64::max)
                * y.iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(res <= 1e-14 * n as f64 * scale, "s={s}: {res:e}");
        }
        // a singular shift: J₂ + sT with T = 0 and J₂ = 0 is not possible,
        // but a zero pivot is reported, not divided by
        let zero = Reduction {
            diag: vec![0.0, 1.0],
            off: vec![0.0],
            signature: vec![0.0, 1.0],
            steps: Vec::new(),
        };
        assert!(zero.solve_shifted(C64::new(0.0, 1.0), &c[..2]).is_none());
    }
}
