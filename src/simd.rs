//! Running a kernel compiled for the CPU's vector unit.
//!
//! The build targets baseline x86-64 (SSE2), where f64 vectors hold two lanes. A kernel
//! passed to [`wide`] is compiled a second time for AVX2 (four lanes) and that build runs
//! when the CPU has it. Rust never fuses a multiply and an add on its own and never
//! reorders float operations, so both builds do the same operations in the same order and
//! give the same bits: output does not depend on the machine. Unit tests of each kernel
//! compare the two builds.

/// Runs `kernel`, compiled for AVX2 when the CPU has it (checked once per call, a load and
/// a branch). The kernel must be a closure marked `#[inline(always)]` that calls only
/// `#[inline(always)]` code, so that all of it is compiled inside the AVX2 function.
#[inline(always)]
pub(crate) fn wide<R>(kernel: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has just been found to support AVX2, the only feature `avx2` is
        // compiled for.
        return unsafe { avx2(kernel) };
    }
    kernel()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn avx2<R>(kernel: impl FnOnce() -> R) -> R {
    kernel()
}
