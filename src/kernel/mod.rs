//! Kernels and their dispatch: the [`Backend`] enum and one dispatch point per batch call.
//!
//! - `reference.rs`: the scalar oracle, per element through the algebra types.
//! - `lanes.rs`: each workload written once, generic over a small lane trait.
//! - `portable.rs`: that trait for glam's `Vec4` (4 lanes), everywhere glam runs.
//! - `x86.rs`: that trait for AVX2 + FMA (8 lanes) and AVX-512F (16 lanes), and the
//!   `#[target_feature]` entry points chosen at run time; all arch `unsafe` is there.
//!
//! The [`Engine`](crate::Engine) picks a backend once per call (and checks it is available
//! when it is chosen); the functions here match on it once per chunk of work, never per
//! element.

pub(crate) mod lanes;
pub(crate) mod portable;
pub(crate) mod reference;
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
#[allow(unsafe_code)]
pub(crate) mod x86;

use crate::error::Error;
use crate::DualQuat;

/// Outputs larger than this many bytes per column are written with non-temporal stores
/// (AVX2 / AVX-512 only): they bypass the caches, which pays once the output no longer fits
/// in L2 but costs about 3x in cache. Measured on the 2-core AVX-512 development machine
/// (see ARCHITECTURE.md, "Non-temporal store threshold").
pub const STREAM_MIN_BYTES: usize = 512 << 10;

/// Which implementation of the kernels runs a batch call.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Scalar loops through the algebra types: the oracle the others are tested against.
    Reference,
    /// glam `Vec4` lanes (4 wide): any CPU glam supports.
    Portable,
    /// AVX2 + FMA, 8 lanes (x86 / x86_64, detected at run time).
    Avx2,
    /// AVX-512F, 16 lanes (x86 / x86_64, detected at run time).
    Avx512,
}

impl Backend {
    /// Every backend, slowest first.
    pub const ALL: [Backend; 4] = [
        Backend::Reference,
        Backend::Portable,
        Backend::Avx2,
        Backend::Avx512,
    ];

    /// The fastest backend this CPU can run (checked at run time, so a default build reaches
    /// AVX-512).
    ///
    /// ```
    /// use dualquat::Backend;
    /// assert!(Backend::detect().is_available());
    /// ```
    #[must_use]
    pub fn detect() -> Backend {
        if Backend::Avx512.is_available() {
            Backend::Avx512
        } else if Backend::Avx2.is_available() {
            Backend::Avx2
        } else {
            Backend::Portable
        }
    }

    /// `true` when this CPU can run the backend.
    #[must_use]
    pub fn is_available(self) -> bool {
        match self {
            Backend::Reference | Backend::Portable => true,
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Backend::Avx2 => x86::has_avx2(),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Backend::Avx512 => x86::has_avx512(),
            #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
            Backend::Avx2 | Backend::Avx512 => false,
        }
    }

    /// The backends this CPU can run, slowest first.
    #[must_use]
    pub fn available() -> Vec<Backend> {
        Backend::ALL
            .into_iter()
            .filter(|b| b.is_available())
            .collect()
    }

    /// The backend named by the environment variable `DUALQUAT_BACKEND`
    /// (`reference`, `portable`, `avx2` or `avx512`, any case), or [`detect`](Self::detect)
    /// when it is unset or empty. An unknown name is [`Error::UnknownBackend`]; a backend
    /// this CPU lacks is [`Error::BackendUnavailable`].
    pub fn from_env() -> Result<Backend, Error> {
        match std::env::var("DUALQUAT_BACKEND") {
            Ok(s) if !s.trim().is_empty() => {
                let b: Backend = s.parse()?;
                if b.is_available() {
                    Ok(b)
                } else {
                    Err(Error::BackendUnavailable(b))
                }
            }
            _ => Ok(Backend::detect()),
        }
    }

    /// The lower-case name (`"avx512"`), as `DUALQUAT_BACKEND` spells it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Backend::Reference => "reference",
            Backend::Portable => "portable",
            Backend::Avx2 => "avx2",
            Backend::Avx512 => "avx512",
        }
    }

    /// Lanes per vector (1 for the reference).
    #[must_use]
    pub fn lanes(self) -> usize {
        match self {
            Backend::Reference => 1,
            Backend::Portable => 4,
            Backend::Avx2 => 8,
            Backend::Avx512 => 16,
        }
    }
}

impl core::fmt::Display for Backend {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for Backend {
    type Err = Error;

    /// Parses `reference`, `portable`, `avx2` or `avx512` (any case, surrounding spaces
    /// ignored; `avx-512` and `avx512f` accepted too).
    fn from_str(s: &str) -> Result<Self, Error> {
        match s.trim().to_ascii_lowercase().as_str() {
            "reference" | "ref" | "scalar" => Ok(Backend::Reference),
            "portable" | "glam" => Ok(Backend::Portable),
            "avx2" => Ok(Backend::Avx2),
            "avx512" | "avx-512" | "avx512f" => Ok(Backend::Avx512),
            _ => Err(Error::UnknownBackend(s.to_string())),
        }
    }
}

/// One rigid motion prepared for the kernels: the dual quaternion (for the reference) and its
/// 3x4 matrix `[R | t]`, row-major (for the SIMD paths), computed once per call in f64 from
/// the f32 dual quaternion and rounded, so the matrix adds no error of its own.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Affine {
    pub(crate) dq: DualQuat,
    pub(crate) m: [f32; 12],
}

impl Affine {
    /// The matrix of `q`: `R v = r v r*` without assuming `|r| = 1` (glam's `mul_vec3`
    /// formula `v (w² − b·b) + 2 b (b·v) + 2 w (b × v)` written out), `t = 2 (d r*).xyz`, both in
    /// f64 and rounded once.
    #[inline]
    pub(crate) fn new(q: &DualQuat) -> Self {
        let [x, y, z, w] = q.real.to_array().map(f64::from);
        let [dx, dy, dz, dw] = q.dual.to_array().map(f64::from);
        let s = w * w - (x * x + y * y + z * z);
        let (xx, yy, zz) = (2.0 * x * x, 2.0 * y * y, 2.0 * z * z);
        let (xy, xz, yz) = (2.0 * x * y, 2.0 * x * z, 2.0 * y * z);
        let (wx, wy, wz) = (2.0 * w * x, 2.0 * w * y, 2.0 * w * z);
        // t = 2 (w dv − dw rv + rv × dv)
        let tx = 2.0 * (w * dx - dw * x + (y * dz - z * dy));
        let ty = 2.0 * (w * dy - dw * y + (z * dx - x * dz));
        let tz = 2.0 * (w * dz - dw * z + (x * dy - y * dx));
        let m = [
            s + xx,
            xy - wz,
            xz + wy,
            tx,
            xy + wz,
            s + yy,
            yz - wx,
            ty,
            xz - wy,
            yz + wx,
            s + zz,
            tz,
        ]
        .map(|v| v as f32);
        Self { dq: *q, m }
    }
}

/// Calls the entry point `$name` of the backend `$b`.
macro_rules! dispatch {
    ($b:expr, $name:ident($($arg:expr),*), reference => $reference:expr) => {
        match $b {
            Backend::Reference => $reference,
            Backend::Portable => portable::$name($($arg),*),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Backend::Avx2 => x86::avx2::$name($($arg),*),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Backend::Avx512 => x86::avx512::$name($($arg),*),
            #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
            Backend::Avx2 | Backend::Avx512 => portable::$name($($arg),*),
        }
    };
}

/// `dst = a(src)` for points.
pub(crate) fn points(b: Backend, a: &Affine, src: [&[f32]; 3], dst: [&mut [f32]; 3], stream: bool) {
    dispatch!(b, points(a, src, dst, stream), reference => reference::points(&a.dq, src, dst))
}

/// `cols = a(cols)` for points.
pub(crate) fn points_in_place(b: Backend, a: &Affine, cols: [&mut [f32]; 3]) {
    dispatch!(b, points_in_place(a, cols), reference => reference::in_place(&a.dq, cols, false))
}

/// `cols = rotation(a)(cols)` for vectors.
pub(crate) fn vectors_in_place(b: Backend, a: &Affine, cols: [&mut [f32]; 3]) {
    dispatch!(b, vectors_in_place(a, cols), reference => reference::in_place(&a.dq, cols, true))
}

/// `dst[i] = q[i](p[i])`.
pub(crate) fn points_each(
    b: Backend,
    q: [&[f32]; 8],
    p: [&[f32]; 3],
    dst: [&mut [f32]; 3],
    stream: bool,
) {
    dispatch!(b, points_each(q, p, dst, stream), reference => reference::points_each(q, p, dst))
}

/// `out[i] = x[i] * y[i]`.
pub(crate) fn compose(
    b: Backend,
    x: [&[f32]; 8],
    y: [&[f32]; 8],
    out: [&mut [f32]; 8],
    stream: bool,
) {
    dispatch!(b, compose(x, y, out, stream), reference => reference::binary(x, y, out, |p, q| p * q))
}

/// `out[i] = x[i].normalize()`.
pub(crate) fn normalize(b: Backend, x: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    dispatch!(b, normalize(x, out, stream), reference => reference::unary(x, out, DualQuat::normalize))
}

/// `out[i] = x[i].inverse()`.
pub(crate) fn inverse(b: Backend, x: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    dispatch!(b, inverse(x, out, stream), reference => reference::unary(x, out, DualQuat::inverse))
}

/// `out[i] = x[i].sclerp(y[i], t)`.
pub(crate) fn sclerp(
    b: Backend,
    x: [&[f32]; 8],
    y: [&[f32]; 8],
    t: f32,
    out: [&mut [f32]; 8],
    stream: bool,
) {
    dispatch!(b, sclerp(x, y, t, out, stream), reference => reference::binary(x, y, out, |p, q| p.sclerp(q, t)))
}

/// AoS `x, y, z` triples into three columns (the [`Points`](crate::Points) transposes).
pub(crate) fn deinterleave3(b: Backend, flat: &[f32], cols: [&mut [f32]; 3]) {
    dispatch!(b, deinterleave3(flat, cols), reference => reference::deinterleave3(flat, cols))
}

/// Three columns into AoS `x, y, z` triples.
pub(crate) fn interleave3(b: Backend, cols: [&[f32]; 3], flat: &mut [f32]) {
    dispatch!(b, interleave3(cols, flat), reference => reference::interleave3(cols, flat))
}

/// AoS `x, y, z` triples in place.
pub(crate) fn aos_points_in_place(b: Backend, a: &Affine, flat: &mut [f32], rotate_only: bool) {
    dispatch!(b, aos_points_in_place(a, flat, rotate_only),
        reference => reference::aos_in_place(&a.dq, flat, rotate_only))
}

/// AoS `x, y, z` triples out of place.
pub(crate) fn aos_points(b: Backend, a: &Affine, src: &[f32], dst: &mut [f32]) {
    dispatch!(b, aos_points(a, src, dst), reference => reference::aos(&a.dq, src, dst))
}

/// Points (or vectors) at `stride` floats from each other in `buf` (element `i`'s `x` at
/// `i * stride`; `buf` ends with the last element's `z`), in place: L1-sized blocks are
/// gathered into stack columns, run through the column kernel and scattered back.
pub(crate) fn strided_in_place(
    b: Backend,
    a: &Affine,
    buf: &mut [f32],
    stride: usize,
    rotate_only: bool,
) {
    if stride == 3 {
        return aos_points_in_place(b, a, buf, rotate_only);
    }
    const B: usize = 256;
    let count = if buf.len() < 3 {
        0
    } else {
        (buf.len() - 3) / stride + 1
    };
    let (mut x, mut y, mut z) = ([0f32; B], [0f32; B], [0f32; B]);
    let mut i0 = 0;
    while i0 < count {
        let m = B.min(count - i0);
        let base = i0 * stride;
        for i in 0..m {
            let s = &buf[base + i * stride..][..3];
            (x[i], y[i], z[i]) = (s[0], s[1], s[2]);
        }
        let cols = [&mut x[..m], &mut y[..m], &mut z[..m]];
        if rotate_only {
            vectors_in_place(b, a, cols);
        } else {
            points_in_place(b, a, cols);
        }
        for i in 0..m {
            let s = &mut buf[base + i * stride..][..3];
            (s[0], s[1], s[2]) = (x[i], y[i], z[i]);
        }
        i0 += m;
    }
}

#[cfg(test)]
mod tests {
    //! The kernels on raw columns at every alignment: results must not depend on where a
    //! column starts (head, body, streaming, tail all agree bit for bit), must match the
    //! reference, and must not touch a float outside the output range.
    use super::*;
    use glam::{Quat, Vec3};

    const SENTINEL: f32 = -12345.0;

    fn motion() -> DualQuat {
        DualQuat::from_rotation_translation(
            Quat::from_axis_angle(Vec3::new(0.3, -0.5, 0.8).normalize(), 2.1),
            Vec3::new(1.5, -2.0, 0.25),
        )
    }

    fn column(n: usize, seed: usize, off: usize) -> Vec<f32> {
        let mut v = vec![SENTINEL; n + off + 20];
        for i in 0..n {
            v[off + i] = ((i * 37 + seed * 11) % 101) as f32 * 0.37 - 18.0;
        }
        v
    }

    #[test]
    fn points_at_every_alignment() {
        let a = Affine::new(&motion());
        for b in Backend::available() {
            for n in [0, 1, 3, 7, 8, 15, 16, 17, 31, 33, 100] {
                let src: Vec<Vec<f32>> = (0..3).map(|c| column(n, c, 0)).collect();
                let mut base: Vec<Vec<f32>> = (0..3).map(|_| vec![0.0; n]).collect();
                {
                    let [x, y, z] = &mut base[..] else {
                        unreachable!()
                    };
                    reference::points(&a.dq, [&src[0][..n], &src[1][..n], &src[2][..n]], [x, y, z]);
                }
                let mut first: Option<Vec<Vec<f32>>> = None;
                for offs in [
                    [0, 0, 0],
                    [1, 1, 1],
                    [3, 3, 3],
                    [1, 2, 3],
                    [5, 0, 9],
                    [15, 15, 15],
                ] {
                    for stream in [false, true] {
                        let s: Vec<Vec<f32>> = (0..3).map(|c| column(n, c, offs[c] + 2)).collect();
                        let mut d: Vec<Vec<f32>> = (0..3).map(|_| vec![SENTINEL; n + 40]).collect();
                        {
                            let sv = [0, 1, 2].map(|c| &s[c][offs[c] + 2..offs[c] + 2 + n]);
                            let [x, y, z] = &mut d[..] else {
                                unreachable!()
                            };
                            points(
                                b,
                                &a,
                                sv,
                                [
                                    &mut x[offs[0]..offs[0] + n],
                                    &mut y[offs[1]..offs[1] + n],
                                    &mut z[offs[2]..offs[2] + n],
                                ],
                                stream,
                            );
                        }
                        let mut got = Vec::new();
                        for c in 0..3 {
                            let o = offs[c];
                            assert!(
                                d[c][..o].iter().all(|v| *v == SENTINEL),
                                "{b}: wrote before"
                            );
                            assert!(
                                d[c][o + n..].iter().all(|v| *v == SENTINEL),
                                "{b}: wrote after"
                            );
                            let g = d[c][o..o + n].to_vec();
                            for (i, (x, y)) in g.iter().zip(&base[c]).enumerate() {
                                assert!(
                                    (x - y).abs() <= 4.0 * f32::EPSILON * 40.0,
                                    "{b} n={n} i={i}: {x} vs {y}"
                                );
                            }
                            got.push(g);
                        }
                        match &first {
                            None => first = Some(got),
                            Some(f) => assert!(
                                f.iter().zip(&got).all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())),
                                "{b} n={n} offs={offs:?} stream={stream}: result depends on alignment"
                            ),
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn in_place_and_compose_at_every_alignment() {
        let a = Affine::new(&motion());
        for b in Backend::available() {
            for n in [1, 15, 17, 40] {
                let mut first: Option<Vec<u32>> = None;
                for off in [0, 1, 2, 7] {
                    let mut c: Vec<Vec<f32>> = (0..3).map(|k| column(n, k, off)).collect();
                    {
                        let [x, y, z] = &mut c[..] else {
                            unreachable!()
                        };
                        points_in_place(
                            b,
                            &a,
                            [
                                &mut x[off..off + n],
                                &mut y[off..off + n],
                                &mut z[off..off + n],
                            ],
                        );
                    }
                    for col in &c {
                        assert!(col[..off]
                            .iter()
                            .chain(&col[off + n..])
                            .all(|v| *v == SENTINEL));
                    }
                    let bits: Vec<u32> = c
                        .iter()
                        .flat_map(|col| col[off..off + n].iter().map(|v| v.to_bits()))
                        .collect();
                    match &first {
                        None => first = Some(bits),
                        Some(f) => assert_eq!(f, &bits, "{b}: in place depends on alignment"),
                    }
                }
                let mut firstc: Option<Vec<u32>> = None;
                for off in [0, 3, 8] {
                    let q: Vec<Vec<f32>> = (0..8).map(|k| column(n, k, off)).collect();
                    let qs: [&[f32]; 8] = core::array::from_fn(|k| &q[k][off..off + n]);
                    let mut o: Vec<Vec<f32>> =
                        (0..8).map(|_| vec![SENTINEL; n + off + 20]).collect();
                    {
                        let mut it = o.iter_mut();
                        let os: [&mut [f32]; 8] =
                            core::array::from_fn(|_| &mut it.next().unwrap()[off..off + n]);
                        compose(b, qs, qs, os, true);
                    }
                    for col in &o {
                        assert!(col[..off]
                            .iter()
                            .chain(&col[off + n..])
                            .all(|v| *v == SENTINEL));
                    }
                    let bits: Vec<u32> = o
                        .iter()
                        .flat_map(|col| col[off..off + n].iter().map(|v| v.to_bits()))
                        .collect();
                    match &firstc {
                        None => firstc = Some(bits),
                        Some(f) => assert_eq!(f, &bits, "{b}: compose depends on alignment"),
                    }
                }
            }
        }
    }
}
