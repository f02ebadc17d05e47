//! The x86 backends: AVX2 + FMA (`__m256`, 8 lanes) and AVX-512F + VL (`__m512`, 16 lanes).
//! All of the crate's arch `unsafe` lives under this module.
//!
//! - this file: the register types [`F32x8`] and [`F32x16`], CPU detection, and the tokens
//!   [`Avx2`] and [`Avx512`] with their `run`, the only `#[target_feature]` entries;
//! - `avx2.rs`: [`Lanes`] for [`F32x8`] (loads, stores, arithmetic, the AoS and strided
//!   transposes);
//! - `avx512.rs`: [`Lanes`] for [`F32x16`];
//! - `skin.rs`: [`SkinLanes`](super::lanes::SkinLanes) for both (the skinning kernels' row
//!   blends, gathers, transposes and register palette lookups).
//!
//! Soundness argument, once: [`F32x8`] and [`F32x16`] are private to this module and its
//! children (code elsewhere cannot name them, so it cannot call their safe `Lanes`
//! constructors), and the only place that instantiates a workload with them is the
//! `#[target_feature]` function inside each token's `run`. A token has a private field and
//! only its `new` makes one, after `is_x86_feature_detected!` has found the features; so
//! whenever `run` executes, the CPU has them, and every intrinsic here runs on a CPU that
//! supports it (the generic workloads and the lane methods are `#[inline(always)]` and
//! compile inside that function; the free helpers that execute intrinsics carry
//! `#[target_feature]` themselves). Loads and stores check the slice length before touching
//! memory.
//!
//! Where the implementations' contracts differ (both meet the trait's):
//! - `load_strided`: AVX2 reads 4 floats a point (the 4th, between points, only where it lies
//!   inside the slice; masked 3-float loads for the vector that ends the slice); AVX-512
//!   reads whole vectors (strides 4 and 8) or 4 floats a point. Both may read the floats
//!   between points, never past the last point's `z`; neither writes anything but the points'
//!   `x, y, z` (AVX2 with 8- and 4-byte stores, AVX-512 with masked stores). Both transpose
//!   4 points a register, one a 128-bit lane, with the same `in_lane_transposes!` code.
//! - `recip`: AVX2 refines a 12-bit estimate, AVX-512 a 14-bit one (one Newton step each).
//! - `lookup`: AVX2 permutes within 8-joint vectors and blends by index bits, AVX-512 permutes
//!   across two 16-joint vectors; both read registers only.

#[cfg(target_arch = "x86")]
use core::arch::x86::*;
#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

use super::Workload;

mod avx2;
mod avx512;
mod skin;

/// Eight `f32` lanes in an AVX register. Private to this module and its children: no code
/// elsewhere can name it, so none can make one outside a function compiled for AVX2.
#[derive(Clone, Copy)]
struct F32x8(__m256);

/// Sixteen `f32` lanes in an AVX-512 register (private, as [`F32x8`]).
#[derive(Clone, Copy)]
struct F32x16(__m512);

/// `true` when the CPU has AVX2 and FMA.
#[inline]
fn has_avx2() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
}

/// `true` when the CPU has AVX-512F and VL (and AVX2 + FMA, which every AVX-512 CPU has).
#[inline]
fn has_avx512() -> bool {
    is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512vl") && has_avx2()
}

/// Defines a token type: proof that this CPU has `$features`, made only by its `new` (which
/// asks the CPU), and able to run any [`Workload`] at lane type `$lanes` inside one
/// `#[target_feature]` function.
macro_rules! token {
    ($(#[$doc:meta])* $name:ident, $lanes:ty, $features:literal, $check:path) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub(crate) struct $name(());

        impl $name {
            /// The token, when the CPU has the features (asked here; the answer is cached
            /// by the standard library).
            #[inline]
            pub(crate) fn new() -> Option<Self> {
                $check().then_some(Self(()))
            }

            /// Runs `w` with the lane type of this token, the whole workload compiled with
            #[doc = $features]
            #[inline]
            pub(crate) fn run<W: Workload>(self, w: W) {
                #[target_feature(enable = $features)]
                fn inner<W: Workload>(w: W) {
                    w.simd::<$lanes>();
                }
                // SAFETY: `self` exists, so `new` found the features `inner` is compiled for
                // on this CPU (the field is private: nothing else can make a token).
                unsafe { inner(w) }
            }
        }
    };
}

/// Defines `transpose_in_lanes` / `untranspose_in_lanes` for one register type, the shape
/// the strided paths of both instruction sets share: four registers of points, one point
/// (`x y z` and one more float) in each 128-bit lane, transposed inside each 128-bit lane.
/// Lane `4 j + q` of `transpose_in_lanes(r)`'s results is component `x`, `y`, `z` of 128-bit
/// lane `j` of register `q`; `untranspose_in_lanes` is its inverse for `x, y, z` (the 4th
/// float of each point undefined: the callers store only the first three). Both are compiled
/// for `$feature` (callers outside such code need `unsafe` and must know the CPU has it).
macro_rules! in_lane_transposes {
    ($feature:literal, $reg:ty, $lanes:ident, $unpacklo_ps:ident, $unpackhi_ps:ident,
     $unpacklo_pd:ident, $unpackhi_pd:ident, $castps_pd:ident, $castpd_ps:ident) => {
        /// The 4x4 transpose inside each 128-bit lane (see `in_lane_transposes!`).
        #[inline]
        #[target_feature(enable = $feature)]
        fn transpose_in_lanes(r: [$reg; 4]) -> [$lanes; 3] {
            let t0 = $castps_pd($unpacklo_ps(r[0], r[1])); // x0 x1 y0 y1
            let t1 = $castps_pd($unpackhi_ps(r[0], r[1])); // z0 z1 w0 w1
            let t2 = $castps_pd($unpacklo_ps(r[2], r[3])); // x2 x3 y2 y3
            let t3 = $castps_pd($unpackhi_ps(r[2], r[3])); // z2 z3 w2 w3
            [
                $lanes($castpd_ps($unpacklo_pd(t0, t2))),
                $lanes($castpd_ps($unpackhi_pd(t0, t2))),
                $lanes($castpd_ps($unpacklo_pd(t1, t3))),
            ]
        }

        /// The inverse of `transpose_in_lanes` for `x, y, z` (see `in_lane_transposes!`).
        #[inline]
        #[target_feature(enable = $feature)]
        #[allow(dead_code)]
        fn untranspose_in_lanes([x, y, z]: [$reg; 3]) -> [$reg; 4] {
            let s0 = $castps_pd($unpacklo_ps(x, y)); // x0 y0 x1 y1
            let s1 = $castps_pd($unpackhi_ps(x, y)); // x2 y2 x3 y3
            let s2 = $castps_pd($unpacklo_ps(z, z)); // z0 z0 z1 z1
            let s3 = $castps_pd($unpackhi_ps(z, z)); // z2 z2 z3 z3
            [
                $castpd_ps($unpacklo_pd(s0, s2)),
                $castpd_ps($unpackhi_pd(s0, s2)),
                $castpd_ps($unpacklo_pd(s1, s3)),
                $castpd_ps($unpackhi_pd(s1, s3)),
            ]
        }
    };
}
use in_lane_transposes;

token!(
    /// Proof that this CPU has AVX2 and FMA.
    Avx2, F32x8, "avx2,fma", has_avx2
);
token!(
    /// Proof that this CPU has AVX-512F and VL (and AVX2 + FMA).
    Avx512, F32x16, "avx512f,avx512vl,avx2,fma", has_avx512
);
