//! Hot loops compiled for the CPU they run on: on x86-64, a second copy with AVX2 (and
//! the SSE4, AVX and three-operand encodings it implies) is chosen at run time where the
//! CPU has it, instead of the SSE2 that the x86-64 baseline target allows.
//!
//! **The same bits on every path.** Only instruction selection changes: the enabled
//! features include no FMA, so no multiply and add can fuse (Rust never contracts them
//! without it either); `sqrt` and division are correctly rounded in SSE2 and AVX alike,
//! and no approximate reciprocal is used. Each user's tests compare the output bits of
//! both copies: MikkTSpace's direct path (`cpu_paths_give_the_same_bits`), its weld test,
//! Lengyel's and the seed's f32 methods (`cpu_copies_give_the_same_bits`), every
//! method's finiteness scan (`max_magnitude_bits_equals_a_plain_loop_on_both_copies`) and
//! the index list's check (`largest_index_equals_a_plain_maximum_on_both_copies`).
//!
//! **Closures are inlined where they are passed** (`#[inline(always)]` on the closure):
//! one called out of line is compiled once, with the baseline's instructions, whichever
//! copy calls it. Measured with callgrind on the 200K torus (4 calls), inlining the
//! seed's closures into its copies took it from 144.1 M to 124.9 M instructions, and
//! Lengyel's per-vertex closures took lengyel-uniform from 262.0 M to 254.5 M.
//!
//! The lane helpers (`[f32; 8]` loops) are where it pays: each operation over 8 lanes is
//! one AVX instruction instead of two SSE2 ones, and selects are blends.

/// Which copy of a hot loop runs: [`Cpu::detected`] (the best this CPU runs) or
/// `Cpu::baseline` (the build's target features only). Only `detected` can choose AVX2,
/// which is what makes [`for_cpu`]'s call of the AVX2 copy sound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Cpu {
    avx2: bool,
}

impl Cpu {
    /// The best copy this CPU runs: AVX2 where it has it (detected once, then cached by
    /// the standard library).
    #[inline]
    pub(crate) fn detected() -> Cpu {
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        Cpu { avx2 }
    }

    /// The build's target features only (for tests that compare the copies).
    #[cfg(test)]
    pub(crate) fn baseline() -> Cpu {
        Cpu { avx2: false }
    }

    /// Whether this copy uses AVX2 (true only on a CPU that has it).
    #[inline(always)]
    pub(crate) fn uses_avx2(self) -> bool {
        self.avx2
    }
}

/// Defines `fn $name(cpu: Cpu, args…) -> R`, which runs `$body(args…)` as `cpu`'s copy:
/// on x86-64 with AVX2, inside a function compiled with AVX2 (`$body` must be
/// `#[inline(always)]`, with the hot functions it calls, or it runs as the baseline copy).
macro_rules! for_cpu {
    ($(#[$attr:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $body:path;) => {
        $(#[$attr])*
        #[allow(clippy::too_many_arguments)]
        fn $name(cpu: $crate::tangents::cpu::Cpu, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[allow(clippy::too_many_arguments)]
            fn avx2($($arg: $ty),*) -> $ret {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if cpu.uses_avx2() {
                // SAFETY: `uses_avx2` is true only where `is_x86_feature_detected!("avx2")`
                // said this CPU has AVX2 (`Cpu::detected`, the one constructor that sets
                // it), which is the one precondition of calling an AVX2 function.
                #[allow(unsafe_code)]
                return unsafe { avx2($($arg),*) };
            }
            let _ = cpu;
            $body($($arg),*)
        }
    };
}
pub(crate) use for_cpu;

/// Asks the CPU to bring the cache line of `items[i]` into its caches, ahead of a read or
/// an add whose index is known early but whose data is needed only later: a hint, which
/// changes no value. No bounds check: a prefetch never faults, whatever the address (an
/// `i` past the end names memory nobody reads). A no-op off x86-64.
#[inline(always)]
pub(crate) fn prefetch_at<T>(items: &[T], i: usize) {
    // `wrapping_add`: computing the address is safe for any `i`, and only the hint uses it.
    let at = items.as_ptr().wrapping_add(i);
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `_mm_prefetch` (SSE, in the x86-64 baseline) reads no memory into the
    // program and cannot fault on any address.
    #[allow(unsafe_code)]
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>(at.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = at;
}
