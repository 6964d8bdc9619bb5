//! The upper halves of the AVX registers after faer's products.
//!
//! gemm's AVX kernels (under faer's matrix products and the decompositions
//! built on them) return with the upper halves of the YMM registers dirty.
//! Until some routine clears them (`vzeroupper`), every call into the C
//! library's SSE-encoded math wrappers (glibc's `atan2`, `exp`, `sin`, …)
//! pays a transition penalty: on the CI machine a sweep's 200 000 phases
//! took longer than the sweep (docs/BENCHMARKS.md, "Measurements behind
//! the code"). Every solver function that calls faer clears them on its way
//! out, early returns included, with a [`Clean`] guard.

/// Clears the upper halves of the YMM registers (`vzeroupper`) where the
/// CPU has AVX; nothing elsewhere.
pub fn clear_upper() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked above), which is all
        // `vzeroupper` needs; it changes no value a caller can see.
        unsafe { std::arch::x86_64::_mm256_zeroupper() }
    }
}

/// Calls [`clear_upper`] when dropped: `let _clean = Clean;` first in a
/// function that calls faer.
pub struct Clean;

impl Drop for Clean {
    fn drop(&mut self) {
        clear_upper();
    }
}
