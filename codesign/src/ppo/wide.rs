//! Element-wise loops compiled for the widest vectors the processor has.
//!
//! The build targets baseline x86-64 (SSE2, two f64 lanes). [`widest`] runs a closure through a
//! function compiled with AVX-512F or AVX2 enabled when the processor has them, so the loop the
//! closure inlines into is vectorised four or eight lanes wide. Bits do not change: each lane
//! does the IEEE operations the scalar code does, in the same order (Rust never fuses a multiply
//! and an add, and never reorders a floating-point sum, so reductions stay sequential).

/// Runs `f`, compiled for AVX-512F or AVX2 if the processor has them.
#[inline(always)]
pub fn widest<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, the only feature `avx512` enables.
            return unsafe { avx512(f) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, the only feature `avx2` enables.
            return unsafe { avx2(f) };
        }
    }
    f()
}

/// `f` compiled with AVX-512F.
///
/// # Safety
/// The processor must have AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
pub unsafe fn avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `f` compiled with AVX2.
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}
