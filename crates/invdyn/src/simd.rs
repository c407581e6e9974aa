//! After the dense factorisations: leave the vector registers' upper halves clean.
//!
//! faer's matrix kernels (the `gemm` crate's AVX-512 micro-kernels) return with the upper
//! halves of the vector registers dirty. On x86 the SSE code that runs next on that thread —
//! glibc's `exp`, `sin`, `cos`, everything compiled for the baseline target — then pays a
//! state-transition penalty on every instruction: measured here, a GP's predictions after a
//! fit ran 6–12× slower (1.9 ms against 0.19 ms per row) until the state was cleared.
//! `vzeroupper` clears it; every function that calls faer holds a [`CleanUpperOnDrop`].

/// Issues `vzeroupper` when dropped (on x86-64 machines with AVX; nothing elsewhere).
#[derive(Debug)]
pub(crate) struct CleanUpperOnDrop;

impl Drop for CleanUpperOnDrop {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: AVX is present (checked above); vzeroupper only zeroes the upper
            // halves of the vector registers, which no live Rust value occupies across
            // this call boundary.
            unsafe { zero_upper() }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}
