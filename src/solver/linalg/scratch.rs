//! The per-thread scratch of faer's matrix products, taken ahead of time.
//!
//! On x86-64 faer multiplies through private-gemm-x86, which on a thread's
//! first product past the smallest sizes reserves a thread-local packing
//! buffer of twice the L3 cache it detects: 960 MiB on a machine that
//! reports a 480 MiB L3. That is address space, mostly never touched, but a
//! worker's memory budget is a data limit (`RLIMIT_DATA`), which counts it:
//! a 20-DOF modal analysis then ran out of a 256 MiB budget. [`reserve`]
//! makes every thread that multiplies (the caller and rayon's) take its
//! buffer before the limit is set, so that the budget counts only what a
//! computation itself allocates.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// Order of the warm-up product: past the sizes faer multiplies without
/// the packing buffer.
const ORDER: usize = 256;

/// Runs one matrix product on this thread and on every thread of rayon's
/// global pool, so that each holds its packing buffer from now on.
pub fn reserve() {
    product();
    rayon::broadcast(|_| product());
}

/// C = A·A for an ORDER × ORDER matrix A, sequentially.
fn product() {
    let _clean = super::avx::Clean;
    let a = Mat::<f64>::from_fn(ORDER, ORDER, |i, j| (i + 2 * j) as f64);
    let mut c = Mat::<f64>::zeros(ORDER, ORDER);
    matmul(
        c.as_mut(),
        Accum::Replace,
        a.as_ref(),
        a.as_ref(),
        1.0,
        Par::Seq,
    );
    std::hint::black_box(&c);
}
