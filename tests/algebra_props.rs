//! Property tests of the scalar algebra, written once and instantiated for f32 and f64 with
//! `impl_tests!` (as glam's `impl_quat_tests!`).
//!
//! Unit dual quaternions are drawn from random isometries (a unit axis, an angle in (−π, π]
//! with extra weight on 0, tiny angles and angles next to ±π, a translation in ±100 with
//! extra weight on zero and tiny ones, and a random overall sign), never from 8 random floats.
//! Every assertion compares with a value computed by something other than the code under
//! test: glam matrices and affines, an f64 computation written in `common/mod.rs`, or an
//! identity of the mathematics.
//!
//! Tolerances: `tol(scale) = K · ε · max(1, scale)` with ε the type's machine epsilon and
//! `scale` the magnitude that the rounding errors are proportional to (|p| + |t| for a point
//! transform, |t| for the dual part of a motion, …), divided by the conditioning where an
//! operation is ill-conditioned (1/sin of the angle between two lines, …). K = 64 ulp: each
//! property chains fewer than ~10 operations with a few ulp of rounding each, on operands of
//! that magnitude; any formula bug gives an O(1) relative error, orders above the tolerance.

mod common;

use common::{apply64, err_v64, ln_closed64, nanmax, screw_params64, screw_power64, Dq64, Prec};
use dualquat::{DDualQuat, DualQuat};
use glam::{DVec3, Quat};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Fails the property unless `err <= tol` (a NaN error fails).
macro_rules! near {
    ($err:expr, $tol:expr, $($what:tt)+) => {{
        let (err, tol) = ($err, $tol);
        if err.is_nan() || err > tol {
            return Err(TestCaseError::fail(format!(
                "{}: error {:e} > tolerance {:e}",
                format!($($what)+),
                err,
                tol
            )));
        }
    }};
}

/// Runs a plain test body written with `near!` / `prop_assert!`.
fn run(f: impl FnOnce() -> Result<(), TestCaseError>) {
    if let Err(e) = f() {
        panic!("{e}");
    }
}

macro_rules! impl_tests {
    ($m:ident, $t:ident, $dq:ident, $quat:ident, $vec:ident, $mat4:ident, $affine:ident,
     $line:ident, $dvec:ident, $screw:ident) => {
        mod $m {
            use super::*;
            use dualquat::{blend, Dual, $dq, $dvec, $line, $screw};
            use glam::{$affine, $mat4, $quat, $vec};

            type T = $t;
            type Dq = $dq;
            type Q = $quat;
            type V = $vec;
            type L = $line;
            type DV = $dvec;
            type M4 = $mat4;
            type Aff = $affine;
            #[allow(dead_code)]
            type Sc = $screw;

            const EPS: T = T::EPSILON;
            const PI: T = core::$t::consts::PI;
            const PI64: f64 = core::f64::consts::PI;
            /// 64 ulp: see the file header.
            const K: T = 64.0;

            fn tol(scale: T) -> T {
                K * EPS * scale.max(1.0)
            }
            fn tol64(scale: T) -> f64 {
                tol(scale).wide()
            }

            // ------------------------------------------------------------ errors

            fn fmax(a: T, b: T) -> T {
                if a.is_nan() || b.is_nan() {
                    T::NAN
                } else {
                    a.max(b)
                }
            }
            fn err_arr(a: &[T], b: &[T]) -> T {
                a.iter().zip(b).fold(0.0, |m, (x, y)| fmax(m, (x - y).abs()))
            }
            fn err_v(a: V, b: V) -> T {
                err_arr(&a.to_array(), &b.to_array())
            }
            fn err_q(a: Q, b: Q) -> T {
                err_arr(&a.to_array(), &b.to_array())
            }
            fn err_dq(a: Dq, b: Dq) -> T {
                fmax(err_q(a.real, b.real), err_q(a.dual, b.dual))
            }
            /// Error as rigid motions: to `b` or to `-b`, whichever is closer.
            fn err_motion(a: Dq, b: Dq) -> T {
                let (p, n) = (err_dq(a, b), err_dq(a, -b));
                if p.is_nan() || n.is_nan() {
                    T::NAN
                } else {
                    p.min(n)
                }
            }
            fn w8(q: Dq) -> Dq64 {
                Dq64 {
                    r: q.real.wide(),
                    d: q.dual.wide(),
                }
            }
            fn xyz(q: Q) -> V {
                V::new(q.x, q.y, q.z)
            }
            /// `got` moves the origin and three points at distance 10 as `(r, t)` does (f64):
            /// the whole motion, without the sign ambiguity of the quaternion.
            fn motion_vs64(got: Dq, r: glam::DQuat, t: glam::DVec3, scale: T, what: &str)
                -> Result<(), TestCaseError> {
                for p in [V::ZERO, V::X * 10.0, V::Y * 10.0, V::Z * 10.0] {
                    let g = got.transform_point3(p).wide();
                    let e = apply64(r, t, p.wide());
                    near!(err_v64(g, e), tol64(scale + 10.0), "{what}: point {p:?}: {g:?} vs {e:?}");
                }
                Ok(())
            }

            // ------------------------------------------------------------ strategies

            fn sc(lo: f64, hi: f64) -> impl Strategy<Value = T> {
                (lo..hi).prop_map(|x| x as T)
            }
            fn signed_log(lo_exp: f64, hi_exp: f64) -> impl Strategy<Value = f64> {
                (lo_exp..hi_exp, any::<bool>()).prop_map(|(e, neg)| {
                    let x = 10f64.powf(e);
                    if neg {
                        -x
                    } else {
                        x
                    }
                })
            }
            fn vbox(r: f64) -> impl Strategy<Value = V> {
                (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| V::new(x as T, y as T, z as T))
            }
            fn point() -> impl Strategy<Value = V> {
                vbox(100.0)
            }
            /// Uniform on the sphere (z uniform, azimuth uniform).
            fn unit_vec() -> impl Strategy<Value = V> {
                (-1.0f64..1.0, 0.0f64..core::f64::consts::TAU).prop_map(|(z, phi)| {
                    let r = (1.0 - z * z).sqrt();
                    V::narrow(glam::DVec3::new(r * phi.cos(), r * phi.sin(), z)).normalize()
                })
            }
            /// An angle in (−π, π], with weight on the degenerate ends.
            fn angle() -> impl Strategy<Value = T> {
                prop_oneof![
                    10 => (-PI64..PI64).prop_map(|a| (-a) as T),
                    1 => Just(0.0 as T),
                    2 => signed_log(-9.0, -1.0).prop_map(|a| a as T),
                    2 => signed_log(-9.0, -2.0).prop_map(|d| {
                        let a = PI64 - d.abs();
                        (if d < 0.0 { -a } else { a }) as T
                    }),
                    1 => Just(PI),
                ]
            }
            fn translation() -> impl Strategy<Value = V> {
                prop_oneof![8 => vbox(100.0), 1 => Just(V::ZERO), 1 => vbox(1e-3)]
            }

            /// A rigid motion drawn as an isometry: `q` (with a random overall sign), and the
            /// rotation `r` and translation `t` it was built from.
            #[derive(Clone, Copy, Debug)]
            struct Motion {
                q: Dq,
                r: Q,
                t: V,
            }
            fn motion() -> impl Strategy<Value = Motion> {
                (unit_vec(), angle(), translation(), any::<bool>()).prop_map(|(n, a, t, neg)| {
                    let r = Q::from_axis_angle(n, a);
                    let q = Dq::from_rotation_translation(r, t);
                    Motion {
                        q: if neg { -q } else { q },
                        r,
                        t,
                    }
                })
            }
            /// A general (non-unit) dual quaternion: real part a rotation scaled by 0.2..5,
            /// dual part anything in ±10.
            fn general_dq() -> impl Strategy<Value = Dq> {
                (unit_vec(), angle(), 0.2f64..5.0, vbox(10.0), -10.0f64..10.0).prop_map(
                    |(n, a, s, dv, dw)| {
                        Dq::from_real_dual(
                            Q::from_axis_angle(n, a) * (s as T),
                            Q::from_xyzw(dv.x, dv.y, dv.z, dw as T),
                        )
                    },
                )
            }

            // ------------------------------------------------------------ dual quaternions

            proptest! {
                #[test]
                fn product_is_the_product_of_mat4s(a in motion(), b in motion(), p in point()) {
                    let m = M4::from_rotation_translation(a.r, a.t)
                        * M4::from_rotation_translation(b.r, b.t);
                    let ab = a.q * b.q;
                    let scale = a.t.length() + b.t.length() + p.length();
                    near!(err_arr(&ab.to_mat4().to_cols_array(), &m.to_cols_array()), tol(scale),
                        "(a*b).to_mat4() vs glam ma*mb");
                    near!(err_v(ab.transform_point3(p), m.transform_point3(p)), tol(scale),
                        "(a*b) p vs (ma*mb) p");
                    near!(err_motion(Dq::from_mat4(&m), ab), tol(scale), "from_mat4(ma*mb) vs a*b");
                    let prod: Dq = [a.q, b.q].into_iter().product();
                    let mut acc = a.q;
                    acc *= b.q;
                    prop_assert_eq!(prod, ab);
                    prop_assert_eq!(acc, ab);
                    prop_assert_eq!(&a.q * &b.q, ab);
                }

                #[test]
                fn mat4_and_affine_round_trips(m in motion()) {
                    let s = m.t.length();
                    let gm = M4::from_rotation_translation(m.r, m.t);
                    near!(err_arr(&m.q.to_mat4().to_cols_array(), &gm.to_cols_array()), tol(s),
                        "to_mat4 vs glam");
                    near!(err_motion(Dq::from_mat4(&gm), m.q), tol(s), "from_mat4(glam)");
                    near!(err_motion(Dq::from_mat4(&m.q.to_mat4()), m.q), tol(s),
                        "from_mat4(to_mat4)");
                    let tm = Dq::try_from_mat4(&gm);
                    prop_assert!(tm.is_some(), "try_from_mat4 rejected a rigid matrix {gm:?}");
                    near!(err_motion(tm.unwrap(), m.q), tol(s), "try_from_mat4(glam)");
                    let ga = Aff::from_rotation_translation(m.r, m.t);
                    let a = m.q.to_affine3();
                    near!(err_arr(&a.to_cols_array(), &ga.to_cols_array()), tol(s),
                        "to_affine3 vs glam");
                    near!(err_motion(Dq::from_affine3(&ga), m.q), tol(s), "from_affine3(glam)");
                    near!(err_motion(Dq::from_affine3(&a), m.q), tol(s),
                        "from_affine3(to_affine3)");
                }

                #[test]
                fn try_from_mat4_rejects_non_rigid(
                    m in motion(),
                    k in prop_oneof![-0.5f64..-0.01, 0.01f64..0.5].prop_map(|k| k as T),
                    axis in 0usize..3,
                    other in 1usize..3,
                ) {
                    let gm = M4::from_rotation_translation(m.r, m.t);
                    // Uniform and single-axis scale by 1 + k, |k| >= 1 %.
                    let uniform = gm * M4::from_scale(V::splat(1.0 + k));
                    prop_assert!(Dq::try_from_mat4(&uniform).is_none(), "uniform scale {k}");
                    let mut sv = V::ONE;
                    sv[axis] = 1.0 + k;
                    let single = gm * M4::from_scale(sv);
                    prop_assert!(Dq::try_from_mat4(&single).is_none(), "scale {sv:?}");
                    // Shear: one column gets k times another added.
                    let mut sh = M4::IDENTITY;
                    let (i, j) = (axis, (axis + other) % 3);
                    sh.col_mut(i)[j] = k;
                    prop_assert!(Dq::try_from_mat4(&(gm * sh)).is_none(), "shear {sh:?}");
                    // A reflection and a projective last row.
                    let refl = gm * M4::from_scale(V::new(-1.0, 1.0, 1.0));
                    prop_assert!(Dq::try_from_mat4(&refl).is_none(), "reflection");
                    let mut proj = gm;
                    proj.col_mut(axis)[3] = k;
                    prop_assert!(Dq::try_from_mat4(&proj).is_none(), "projective row");
                }

                #[test]
                fn inverse_of_any_dual_quaternion(g in general_dq(), m in motion()) {
                    // Source 4.6: the general inverse, for non-unit dual quaternions too. The
                    // products carry terms of size |d|/|r|.
                    let s = g.dual.length() / g.real.length() + 1.0;
                    let inv = g.inverse();
                    near!(err_dq(g * inv, Dq::IDENTITY), tol(s), "g * g.inverse() {g:?}");
                    near!(err_dq(inv * g, Dq::IDENTITY), tol(s), "g.inverse() * g {g:?}");
                    // Unit: the inverse is the conjugate, and the inverse matrix.
                    let st = m.t.length();
                    near!(err_dq(m.q.inverse(), m.q.conjugate()), tol(st), "inverse vs conjugate");
                    near!(err_dq(m.q * m.q.inverse(), Dq::IDENTITY), tol(st), "q * q.inverse()");
                    let gi = M4::from_rotation_translation(m.r, m.t).inverse();
                    near!(err_arr(&m.q.inverse().to_mat4().to_cols_array(), &gi.to_cols_array()),
                        tol(st), "inverse().to_mat4() vs glam inverse");
                }

                #[test]
                fn transforms_match_glam_and_the_sandwich(m in motion(), p in point(), v in point()) {
                    let aff = Aff::from_rotation_translation(m.r, m.t);
                    let s = p.length() + m.t.length();
                    let got = m.q.transform_point3(p);
                    near!(err_v(got, aff.transform_point3(p)), tol(s), "transform_point3 vs glam");
                    // The source's Q̂ (1 + ε p) Q̂‡ with the combined conjugate.
                    let x = Dq::from_real_dual(Q::IDENTITY, Q::from_xyzw(p.x, p.y, p.z, 0.0));
                    let y = m.q * x * m.q.combined_conjugate();
                    near!(err_q(y.real, Q::IDENTITY), tol(1.0), "sandwich real part");
                    near!(y.dual.w.abs(), tol(s), "sandwich dual w");
                    near!(err_v(xyz(y.dual), got), tol(s), "sandwich vs transform_point3");
                    near!(err_v(m.q.inverse_transform_point3(got), p), tol(s),
                        "inverse_transform_point3 undoes it");
                    near!(err_v(m.q.inverse_transform_point3(p), aff.inverse().transform_point3(p)),
                        tol(s), "inverse_transform_point3 vs glam");
                    near!(err_v(m.q.transform_vector3(v), aff.transform_vector3(v)),
                        tol(v.length()), "transform_vector3 vs glam");
                    near!(err_v(m.q.inverse_transform_vector3(v), aff.inverse().transform_vector3(v)),
                        tol(v.length()), "inverse_transform_vector3 vs glam");
                }

                #[test]
                fn transform_line_is_the_line_through_moved_points(
                    m in motion(), a in point(), dir in unit_vec(), len in sc(1.0, 100.0),
                ) {
                    let b = a + dir * len;
                    let aff = Aff::from_rotation_translation(m.r, m.t);
                    let (pa, pb) = (aff.transform_point3(a), aff.transform_point3(b));
                    let l = L::through(a, b);
                    let got = m.q.transform_line(l);
                    // The test's direction comes from pb - pa, which cancels: error ~ ε |p| / len.
                    let sd = (a.length() + b.length() + 2.0 * m.t.length()) / len;
                    let n = (pb - pa).normalize();
                    near!(err_v(got.direction(), n), tol(sd), "direction");
                    near!(err_v(got.moment(), pa.cross(n)), tol(sd * (pa.length() + pb.length())),
                        "moment");
                    let dv = m.q.transform_dual_vec(l.to_dual_vec());
                    near!(err_v(dv.real, got.direction()), tol(1.0), "transform_dual_vec direction");
                    near!(err_v(dv.dual, got.moment()), tol(pa.length() + m.t.length()),
                        "transform_dual_vec moment");
                    // A non-unit direction scales both parts.
                    let dk = m.q.transform_dual_vec(DV::from_point_direction(a, dir * len));
                    let nk = aff.transform_vector3(dir * len);
                    near!(err_v(dk.real, nk), tol(len), "scaled direction");
                    near!(err_v(dk.dual, pa.cross(nk)), tol(len * (pa.length() + a.length() + m.t.length())),
                        "scaled moment");
                }

                #[test]
                fn screw_round_trip_and_axis_invariance(m in motion()) {
                    let s = m.q.to_screw();
                    let (theta, d) = (s.angle.real, s.angle.dual);
                    prop_assert!((0.0..=PI).contains(&theta), "θ = {theta} outside [0, π]");
                    let st = m.t.length();
                    near!(err_motion(Dq::from_screw(s), m.q), tol(st), "from_screw(to_screw(q))");
                    let pitch = s.pitch();
                    if theta > 0.0 {
                        near!((pitch - d / theta).abs(), tol((d / theta).abs()), "pitch = d/θ");
                    } else {
                        prop_assert!(pitch == 0.0 || pitch == T::INFINITY, "pitch {pitch} at θ = 0");
                    }
                    let n = s.axis.direction();
                    near!((n.length() - 1.0).abs(), tol(1.0), "unit axis direction");
                    near!(n.dot(s.axis.moment()).abs(), tol(s.axis.moment().length()), "n · m = 0");
                    // Points of the axis move along it by d (glam's affine moves them).
                    let aff = Aff::from_rotation_translation(m.r, m.t);
                    let c = n.cross(s.axis.moment());
                    for lam in [-10.0 as T, 0.0, 7.5] {
                        let p = c + n * lam;
                        near!(err_v(aff.transform_point3(p), p + n * d), tol(p.length() + st),
                            "axis point {p:?} moves by d n");
                    }
                    // θ and d against the rotation's own axis (f64), where that axis is defined:
                    // below |v| ~ ε the crate takes the motion as a pure translation (correct
                    // to ε, see the round trip above; its axis is then t/|t|). The axis is
                    // v/|v| with v rounded to ε: direction and d are known to ε/|v|.
                    let r = m.r.wide();
                    let r = if r.w < 0.0 { -r } else { r };
                    let sv = r.xyz().length();
                    if sv > 1e3 * EPS.wide() {
                        let nr = r.xyz() / sv;
                        near!((theta.wide() - 2.0 * sv.atan2(r.w)).abs(), tol64(PI), "θ vs f64");
                        near!(err_v64(n.wide(), nr), tol64(1.0) / sv.min(1.0),
                            "axis direction vs f64");
                        near!((d.wide() - m.t.wide().dot(nr)).abs(), tol64(st) / sv.min(1.0),
                            "d vs f64");
                    }
                }

                #[test]
                fn ln_exp(m in motion()) {
                    let l = m.q.ln();
                    prop_assert!(l.real.w == 0.0 && l.dual.w == 0.0, "ln not pure: {l:?}");
                    let st = m.t.length();
                    near!(err_motion(l.exp(), m.q), tol(st), "exp(ln q)");
                    // The test's own power series of exp, on ln q.
                    near!(w8(l).exp_series().motion_err(w8(m.q)), tol64(st), "exp_series(ln q)");
                    // ln against its closed form in f64.
                    let (lr, ld) = ln_closed64(m.q.real.wide(), m.t.wide());
                    near!(err_v64(xyz(l.real).wide(), lr), tol64(1.0), "ln real vs closed form");
                    near!(err_v64(xyz(l.dual).wide(), ld), tol64(st), "ln dual vs closed form");
                }

                #[test]
                fn powf(m in motion(), a in sc(-2.0, 2.0), b in sc(-2.0, 2.0), tau in sc(-2.0, 2.0)) {
                    let q = m.q;
                    let st = m.t.length();
                    near!(err_motion(q.powf(1.0), q), tol(st), "powf(1)");
                    near!(err_dq(q.powf(0.0), Dq::IDENTITY), tol(1.0), "powf(0)");
                    let h = q.powf(0.5);
                    near!(err_motion(h * h, q), tol(st), "powf(½)²");
                    near!(err_motion(q.powf(a) * q.powf(b), q.powf(a + b)),
                        tol(st * (1.0 + a.abs() + b.abs())), "powf(a) powf(b) = powf(a+b)");
                    let (r, t) = screw_power64(q.real.wide(), m.t.wide(), tau.wide());
                    motion_vs64(q.powf(tau), r, t, st * (1.0 + tau.abs()), "powf vs f64 screw")?;
                }

                #[test]
                fn sclerp(a in motion(), b in motion(), t in sc(0.0, 1.0), u1 in sc(0.0, 0.9),
                          u2 in sc(0.0, 0.9), h in sc(0.01, 0.1)) {
                    let (qa, qb) = (a.q, b.q);
                    let bp = if qa.real.dot(qb.real) < 0.0 { -qb } else { qb };
                    let st = a.t.length() + b.t.length();
                    near!(err_dq(qa.sclerp(qb, 0.0), qa), tol(st), "sclerp(0) = a");
                    near!(err_motion(qa.sclerp(qb, 1.0), qb), tol(st), "sclerp(1) = ±b");
                    let mid = qa.sclerp(qb, 0.5);
                    near!(err_dq(mid, qa * (qa.conjugate() * bp).powf(0.5)), tol(st), "sclerp(½)");
                    let rel = qa.conjugate() * mid;
                    near!(err_motion(rel * rel, qa.conjugate() * qb), tol(st), "(a* mid)² = a* b");
                    // Equidistant: a → mid and mid → b are the same motion.
                    near!(err_motion(rel, mid.conjugate() * qb), tol(st), "midpoint equidistant");
                    let (t1, _, _) = screw_params64(w8(rel));
                    let (t2, _, _) = screw_params64(w8(mid.conjugate() * qb));
                    near!((t1 - t2).abs(), tol64(1.0), "equal θ either side of the midpoint");
                    // Constant speed: the motion from u to u + h does not depend on u, and is
                    // h times the whole screw. Each step is a product of two ScLERP results,
                    // each a chain of ~4 products and ln/exp (≈ tol each): 4 tol.
                    let step = |u: T| qa.sclerp(qb, u).conjugate() * qa.sclerp(qb, u + h);
                    let (s1, s2) = (step(u1), step(u2));
                    near!(err_motion(s1, s2), 4.0 * tol(st), "steps at {u1} and {u2} differ");
                    let (th_all, d_all, sin_all) = screw_params64(w8(qa.conjugate() * bp));
                    prop_assert!(th_all <= PI64 + 1e-6, "not the shortest path: θ = {th_all}");
                    let (th_h, d_h, sin_h) = screw_params64(w8(s1));
                    near!((th_h - h.wide() * th_all).abs(), 4.0 * tol64(1.0), "step θ = h θ");
                    if sin_all > 0.05 {
                        // d of the step is read along an axis known to ~ε/sin(hθ/2).
                        near!((d_h - h.wide() * d_all).abs(), 4.0 * tol64(st) / sin_h, "step d = h d");
                    }
                    // Shortest path: -b is the same motion and gives the same path.
                    near!(err_motion(qa.sclerp(-qb, t), qa.sclerp(qb, t)), tol(st), "sclerp(a, -b)");
                    // The f64 closed form of a (a* b')^t.
                    let rel_all = w8(qa.conjugate() * bp);
                    let (rr, rt) = screw_power64(rel_all.r, rel_all.translation(), t.wide());
                    let ra = a.r.wide();
                    let (r, tr) = (ra * rr, ra.mul_vec3(rt) + a.t.wide());
                    motion_vs64(qa.sclerp(qb, t), r, tr, 2.0 * st, "sclerp vs f64 screw")?;
                }

                #[test]
                fn bottema_roth_is_the_same_motion(
                    ang in angle(), n in unit_vec(), len in sc(0.1, 10.0), d in translation(), p in point(),
                ) {
                    let axis = n * len;
                    let br = Dq::try_spatial_bottema_roth(ang, axis, d).unwrap();
                    let sp = Dq::try_spatial(ang, axis, d).unwrap();
                    near!(err_dq(br, sp.to_bottema_roth()), tol(d.length()), "B&R vs to_bottema_roth");
                    near!(err_q(br.dual, -sp.dual), tol(d.length()), "B&R dual part has the other sign");
                    let aff = Aff::from_rotation_translation(Q::from_axis_angle(axis.normalize(), ang), d);
                    let s = p.length() + d.length();
                    near!(err_v(Dq::from_bottema_roth(br).transform_point3(p), aff.transform_point3(p)),
                        tol(s), "from_bottema_roth moves points like glam");
                    near!(err_v(sp.transform_point3(p), aff.transform_point3(p)), tol(s),
                        "try_spatial moves points like glam");
                    prop_assert!(Dq::try_spatial(ang, V::ZERO, d).is_none());
                    prop_assert!(Dq::try_spatial_bottema_roth(ang, V::ZERO, d).is_none());
                }

                #[test]
                fn normalize_and_norm(g in general_dq(), m in motion(), a in sc(0.2, 5.0), b in sc(-5.0, 5.0)) {
                    let n = g.normalize();
                    let sg = g.dual.length() / g.real.length();
                    near!((n.real.length() - 1.0).abs(), tol(1.0), "|r| = 1");
                    near!(n.real.dot(n.dual).abs(), tol(sg), "r·d = 0");
                    prop_assert!(n.is_normalized(), "not is_normalized: {n:?}");
                    if (g.real.length_squared() - 1.0).abs() > 1e-2 {
                        prop_assert!(!g.is_normalized(), "is_normalized of {g:?}");
                    }
                    let st = m.t.length();
                    near!(err_dq(m.q.normalize(), m.q), tol(st), "normalize leaves a unit DQ");
                    // q times the dual number a + εb, written out: normalize divides it out.
                    let scaled = Dq::from_real_dual(m.q.real * a, m.q.dual * a + m.q.real * b);
                    near!(err_dq(m.q * Dual::new(a, b), scaled), tol(st * a + b.abs()), "Q̂ * Dual");
                    // w-first arrays and the dual-vector embedding.
                    let w = m.q.to_wxyz();
                    prop_assert_eq!(w, [m.q.real.w, m.q.real.x, m.q.real.y, m.q.real.z,
                                        m.q.dual.w, m.q.dual.x, m.q.dual.y, m.q.dual.z]);
                    prop_assert_eq!(Dq::from_wxyz(w), m.q);
                    let dv = DV::new(xyz(g.real), xyz(g.dual));
                    prop_assert_eq!(Dq::from_dual_vec(dv).to_dual_vec(), dv);
                    prop_assert!(Dq::from_dual_vec(dv).real.w == 0.0 && Dq::from_dual_vec(dv).dual.w == 0.0);
                    near!(err_dq(scaled.normalize(), m.q), tol(st + b.abs() / a), "normalize(q (a + εb))");
                    // norm² = norm_squared (dual numbers), = Q̂ Q̂* (source 4.5), = |r|² + ε 2 r·d.
                    let (nn, ns) = (g.norm(), g.norm_squared());
                    let sq = nn * nn;
                    near!((sq.real - ns.real).abs(), tol(ns.real), "norm² real");
                    near!((sq.dual - ns.dual).abs(), tol(g.real.length() * g.dual.length()), "norm² dual");
                    let (r, d) = (g.real.wide(), g.dual.wide());
                    near!((ns.real.wide() - r.length_squared()).abs(), tol64(ns.real), "norm_squared real vs f64");
                    near!((ns.dual.wide() - 2.0 * r.dot(d)).abs(), tol64(g.real.length() * g.dual.length()),
                        "norm_squared dual vs f64");
                    let p = g * g.conjugate();
                    let sp = g.real.length() * (g.real.length() + g.dual.length());
                    near!((p.real.w - ns.real).abs(), tol(sp), "Q̂ Q̂* real");
                    near!((p.dual.w - ns.dual).abs(), tol(sp), "Q̂ Q̂* dual");
                    near!(xyz(p.real).length() + xyz(p.dual).length(), tol(sp), "Q̂ Q̂* has no vector part");
                }

                // -------------------------------------------------------- blending

                #[test]
                fn blend_single_and_degenerate_weights(a in motion(), b in motion(), w in sc(0.1, 10.0)) {
                    let st = a.t.length();
                    let one = blend(&[(w, a.q)]).unwrap();
                    near!(err_dq(one, a.q), tol(st), "blend of one influence");
                    near!(err_motion(blend(&[(-w, a.q)]).unwrap(), a.q), tol(st), "negative weight");
                    near!(err_dq(blend(&[(1.0, a.q), (0.0, b.q)]).unwrap(), a.q), tol(st), "weights (1, 0)");
                    near!(err_motion(blend(&[(0.0, b.q), (1.0, a.q)]).unwrap(), a.q), tol(st), "weights (0, 1)");
                    near!(err_motion(blend(&[(0.5, a.q), (0.5, -a.q)]).unwrap(), a.q), tol(st), "antipodal copies");
                    prop_assert!(blend(&[(w, a.q), (-w, b.q)]).is_none(), "weights summing to zero");
                    prop_assert!(blend::<Dq>(&[]).is_none());
                    prop_assert!(blend(&[(0.0, a.q), (0.0, b.q)]).is_none());
                    prop_assert!(blend(&[(T::NAN, a.q)]).is_none());
                }

                #[test]
                fn blend_is_kavans_dlb(
                    ms in proptest::collection::vec(motion(), 1..6),
                    ws in proptest::collection::vec(sc(0.01, 1.0), 6),
                    flips in proptest::collection::vec(any::<bool>(), 6),
                ) {
                    let inf: Vec<(T, Dq)> = ms.iter().zip(&ws).map(|(m, &w)| (w, m.q)).collect();
                    let got = blend(&inf).unwrap();
                    near!((got.real.length() - 1.0).abs(), tol(1.0), "blend |r| = 1");
                    let st = ms.iter().map(|m| m.t.length()).fold(0.0, T::max);
                    near!(got.real.dot(got.dual).abs(), tol(st), "blend r·d = 0");
                    prop_assert!(got.is_normalized());
                    // Kavan's DLB written here in f64.
                    let pivot = w8(inf[0].1).r;
                    let mut acc = Dq64::ONE.scale(0.0);
                    let mut wsum = 0.0;
                    for &(w, q) in &inf {
                        let q = w8(q);
                        let w = w.wide();
                        let sw = if q.r.dot(pivot) < 0.0 { -w } else { w };
                        acc = acc.add(q.scale(sw));
                        wsum += w;
                    }
                    // The blend is ill-conditioned where the aligned real parts nearly cancel.
                    let cond = wsum / acc.r.length();
                    prop_assume!(cond < 10.0);
                    near!(w8(got).motion_err(acc.normalize_dual()), tol64(st) * cond, "blend vs f64 DLB");
                    // Negating any input changes nothing.
                    let neg: Vec<(T, Dq)> = inf.iter().zip(&flips)
                        .map(|(&(w, q), &f)| (w, if f { -q } else { q })).collect();
                    near!(err_motion(blend(&neg).unwrap(), got), tol(st) * cond as T, "blend with negated inputs");
                }

                #[test]
                fn blend_of_translations_is_the_weighted_mean(
                    t1 in point(), t2 in point(), w1 in sc(0.01, 1.0), w2 in sc(0.01, 1.0),
                    f1 in any::<bool>(), f2 in any::<bool>(),
                ) {
                    let sgn = |f: bool, q: Dq| if f { -q } else { q };
                    let q1 = sgn(f1, Dq::from_translation(t1));
                    let q2 = sgn(f2, Dq::from_translation(t2));
                    let got = blend(&[(w1, q1), (w2, q2)]).unwrap();
                    let mean = (t1.wide() * w1.wide() + t2.wide() * w2.wide()) / (w1.wide() + w2.wide());
                    let s = t1.length() + t2.length();
                    near!(err_v64(got.translation().wide(), mean), tol64(s), "weighted mean");
                    near!(err_motion(Dq::from_real_dual(got.real, Q::from_xyzw(0.0, 0.0, 0.0, 0.0)), Dq::IDENTITY),
                        tol(1.0), "no rotation");
                }

                // -------------------------------------------------------- dual numbers

                #[test]
                fn dual_sin_cos_exp(a in sc(-10.0, 10.0), b in sc(-10.0, 10.0)) {
                    check_fn("sin", Dual::<T>::sin, f64::sin, a, b, 1.0)?;
                    check_fn("cos", Dual::<T>::cos, f64::cos, a, b, 1.0)?;
                    check_fn("exp", Dual::<T>::exp, f64::exp, a, b, 1.0)?;
                }

                #[test]
                fn dual_tan_cot(a in sc(-1.4, 1.4), c in sc(0.1, 3.0), neg in any::<bool>(), b in sc(-10.0, 10.0)) {
                    check_fn("tan", Dual::<T>::tan, f64::tan, a, b, a.wide().cos())?;
                    let c = if neg { -c } else { c };
                    check_fn("cot", Dual::<T>::cot, |x: f64| 1.0 / x.tan(), c, b, c.wide().sin().abs())?;
                }

                #[test]
                fn dual_ln_sqrt_recip(a in (-2.0f64..2.0).prop_map(|e| 10f64.powf(e) as T), neg in any::<bool>(),
                                      b in sc(-10.0, 10.0)) {
                    check_fn("ln", Dual::<T>::ln, f64::ln, a, b, a.wide())?;
                    check_fn("sqrt", Dual::<T>::sqrt, f64::sqrt, a, b, a.wide())?;
                    let r = if neg { -a } else { a };
                    check_fn("recip", Dual::<T>::recip, f64::recip, r, b, a.wide())?;
                }

                #[test]
                fn dual_powi_powf(a in (-1.0f64..1.0).prop_map(|e| 10f64.powf(e) as T), neg in any::<bool>(),
                                  n in -6i32..=6, p in sc(-3.0, 3.0), b in sc(-10.0, 10.0)) {
                    let ai = if neg { -a } else { a };
                    check_fn("powi", |d: Dual<T>| d.powi(n), |x: f64| x.powi(n), ai, b, a.wide())?;
                    check_fn("powf", |d: Dual<T>| d.powf(p), |x: f64| x.powf(p.wide()), a, b, a.wide())?;
                }

                #[test]
                fn dual_acos_atan2(a in sc(-0.99, 0.99), y in sc(-10.0, 10.0), x in sc(-10.0, 10.0),
                                   b in sc(-10.0, 10.0), d in sc(-10.0, 10.0)) {
                    check_fn("acos", Dual::<T>::acos, f64::acos, a, b, 1.0 - a.wide().abs())?;
                    let r = y.wide().hypot(x.wide());
                    prop_assume!(r > 0.1);
                    // The directional derivative of atan2 along (b, d), by central difference.
                    let got = Dual::new(y, b).atan2(Dual::new(x, d));
                    // For x < 0 the step could cross the branch cut on the negative x axis: there,
                    // difference atan2(−y, −x), which differs by a constant (±π) and has its cut
                    // on the positive x axis.
                    let sgn = if x < 0.0 { -1.0 } else { 1.0 };
                    let f = |h: f64| (sgn * (y.wide() + h * b.wide())).atan2(sgn * (x.wide() + h * d.wide()));
                    let hh = 1e-5 * r;
                    let deriv = (f(hh) - f(-hh)) / (2.0 * hh);
                    near!((got.real.wide() - y.wide().atan2(x.wide())).abs(), tol64(PI), "atan2 real");
                    let mag = (b.abs() + d.abs()).wide() / r;
                    near!((got.dual.wide() - deriv).abs(), (tol64(1.0) + 1e-8) * (mag + 1.0), "atan2 dual");
                }

                #[test]
                fn dual_identities(a in sc(-10.0, 10.0), b in sc(-10.0, 10.0),
                                   ap in (-2.0f64..2.0).prop_map(|e| 10f64.powf(e) as T), n in 0i32..6) {
                    let d = Dual::new(a, b);
                    let (s, c) = (d.sin(), d.cos());
                    let one = s * s + c * c;
                    near!((one.real - 1.0).abs(), tol(1.0), "sin² + cos² real");
                    near!(one.dual.abs(), tol(b.abs()), "sin² + cos² dual");
                    let (s2, c2) = d.sin_cos();
                    prop_assert!(s2 == s && c2 == c);
                    let dp = Dual::new(ap, b);
                    // b/a terms: relative errors of ε |b| / a.
                    let rel = b.abs() / ap;
                    let e = dp.ln().exp();
                    near!((e.real - ap).abs(), tol(ap), "exp(ln d) real");
                    near!((e.dual - b).abs(), tol(b.abs()), "exp(ln d) dual");
                    let q = dp.sqrt() * dp.sqrt();
                    near!((q.real - ap).abs(), tol(ap), "sqrt² real");
                    near!((q.dual - b).abs(), tol(b.abs()), "sqrt² dual");
                    for x in [dp, -dp] {
                        let u = x * x.recip();
                        near!((u.real - 1.0).abs(), tol(1.0), "d recip(d) real");
                        near!(u.dual.abs(), tol(rel), "d recip(d) dual");
                        let v = x / x;
                        near!((v.real - 1.0).abs() + v.dual.abs(), tol(rel), "d / d");
                        // powi against repeated products, powf at integers against powi.
                        let mut prod = Dual::<T>::ONE;
                        for _ in 0..n { prod *= x; }
                        let pw = x.powi(n);
                        let big = ap.powi(n).max(1.0) * (1.0 + rel * n as T);
                        near!((pw.real - prod.real).abs() + (pw.dual - prod.dual).abs(), tol(big), "powi vs products");
                    }
                    let pf = dp.powf(n as T);
                    let pi = dp.powi(n);
                    let big = ap.powi(n).max(1.0) * (1.0 + rel * n as T);
                    near!((pf.real - pi.real).abs() + (pf.dual - pi.dual).abs(), tol(big), "powf(n) vs powi(n)");
                }

                // -------------------------------------------------------- dual vectors, lines

                #[test]
                fn dual_vectors(p in point(), n in unit_vec(), len in sc(0.1, 10.0),
                                v1 in vbox(10.0), w1 in vbox(10.0), v2 in vbox(10.0), w2 in vbox(10.0),
                                da in sc(-5.0, 5.0), db in sc(-5.0, 5.0)) {
                    let l = DV::from_point_direction(p, n);
                    let dd = l.dot(l);
                    near!((dd.real - 1.0).abs(), tol(1.0), "unit line · itself real");
                    near!(dd.dual.abs(), tol(p.length()), "unit line · itself dual");
                    let (a, b) = (DV::new(v1, w1), DV::new(v2, w2));
                    let (ab, ba) = (a.cross(b), b.cross(a));
                    near!(err_v(ab.real, -ba.real) + err_v(ab.dual, -ba.dual), tol(100.0), "cross anticommutes");
                    let (x, y) = (a.dot(b), b.dot(a));
                    near!((x.real - y.real).abs() + (x.dual - y.dual).abs(), tol(100.0), "dot commutes");
                    // The source's 2.4 / 2.5 components, in f64.
                    let (v1w, w1w, v2w, w2w) = (v1.wide(), w1.wide(), v2.wide(), w2.wide());
                    near!((x.real.wide() - v1w.dot(v2w)).abs() + (x.dual.wide() - (v1w.dot(w2w) + w1w.dot(v2w))).abs(),
                        tol64(300.0), "dot vs source 2.4");
                    near!(err_v64(ab.real.wide(), v1w.cross(v2w)) + err_v64(ab.dual.wide(), v1w.cross(w2w) + w1w.cross(v2w)),
                        tol64(300.0), "cross vs source 2.5");
                    // Product with a dual number commutes with the dot product: (d a)·b = d (a·b).
                    let dn = Dual::new(da, db);
                    let (lhs, rhs) = ((a * dn).dot(b), dn * x);
                    near!((lhs.real - rhs.real).abs() + (lhs.dual - rhs.dual).abs(), tol(3000.0), "(d a)·b = d (a·b)");
                    // The closest point to the origin of a non-unit bivector lies on the line and
                    // is perpendicular to it: the foot of the perpendicular, p − n (p·n).
                    let lv = DV::from_point_direction(p, n * len);
                    let c = lv.closest_point_to_origin();
                    near!(err_v((c - p).cross(n), V::ZERO), tol(p.length()), "on the line");
                    near!(c.dot(n).abs(), tol(p.length()), "perpendicular to the direction");
                    let pw = p.wide();
                    let nw = n.wide();
                    near!(err_v64(c.wide(), pw - nw * pw.dot(nw)), tol64(p.length()), "foot of the perpendicular");
                    let lc = L::from_point_direction(p, n * len).closest_point_to_origin();
                    near!(err_v64(lc.wide(), pw - nw * pw.dot(nw)), tol64(p.length()), "Line::closest_point_to_origin");
                }

                #[test]
                fn skew_lines(p1 in point(), n1 in unit_vec(), p2 in point(), n2 in unit_vec(), m in motion()) {
                    let (l1, l2) = (L::from_point_direction(p1, n1), L::from_point_direction(p2, n2));
                    let (pw1, pw2) = (p1.wide(), p2.wide());
                    let (nw1, nw2) = (n1.wide().normalize(), n2.wide().normalize());
                    let c = nw1.cross(nw2);
                    let s = c.length();
                    prop_assume!(s > 1e-2);
                    let theta = nw1.dot(nw2).clamp(-1.0, 1.0).acos();
                    let d_ref = (pw2 - pw1).dot(c) / s;
                    let da = l1.dual_angle(&l2);
                    // Rounding of the moments (ε |p|) divided by sin θ, then by sin θ again for
                    // the closest points.
                    let sd = (p1.length() + p2.length()) / s as T;
                    let sc2 = sd / s as T;
                    near!((da.real.wide() - theta).abs(), tol64(1.0 / s as T), "θ vs acos");
                    near!((da.dual.wide() - d_ref).abs(), tol64(sd), "d vs |(p2−p1)·(n1×n2)|/|n1×n2| (signed)");
                    near!((l1.distance(&l2).wide() - d_ref.abs()).abs(), tol64(sd), "distance");
                    near!((l1.distance(&l2) - l2.distance(&l1)).abs(), tol(sd), "distance symmetric");
                    // Symmetric as a dual angle; reversing one line gives π − θ − ε d.
                    let ba = l2.dual_angle(&l1);
                    near!((ba.real - da.real).abs() + (ba.dual - da.dual).abs(), tol(sd), "dual angle symmetric");
                    let rv = l1.dual_angle(&l2.reversed());
                    near!((rv.real - (PI - da.real)).abs(), tol(1.0 / s as T), "reversed: π − θ");
                    near!((rv.dual + da.dual).abs(), tol(sd), "reversed: −d");
                    // A rigid motion keeps the dual angle.
                    let (q1, q2) = (m.q.transform_line(l1), m.q.transform_line(l2));
                    let mv = q1.dual_angle(&q2);
                    let sm = sd + 2.0 * m.t.length() / s as T;
                    near!((mv.real - da.real).abs(), tol(1.0 / s as T), "moved lines: θ");
                    near!((mv.dual - da.dual).abs(), tol(sm), "moved lines: d");
                    let cd = da.cos();
                    let dot = l1.to_dual_vec().dot(l2.to_dual_vec());
                    near!((cd.real - dot.real).abs(), tol(1.0), "cos θ̂ = dual dot (real)");
                    near!((cd.dual - dot.dual).abs(), tol(sd), "cos θ̂ = dual dot (dual)");
                    let (c1, c2) = l1.closest_points(&l2).unwrap();
                    let (cw1, cw2) = (c1.wide(), c2.wide());
                    near!((cw1 - pw1).cross(nw1).length(), tol64(sc2), "closest point 1 on line 1");
                    near!((cw2 - pw2).cross(nw2).length(), tol64(sc2), "closest point 2 on line 2");
                    near!((cw1 - cw2).dot(nw1).abs() + (cw1 - cw2).dot(nw2).abs(), tol64(sc2), "c1 − c2 ⟂ both");
                    near!(((cw1 - cw2).length() - d_ref.abs()).abs(), tol64(sc2), "|c1 − c2| = distance");
                    // Dual cross = sin θ̂ × the common perpendicular (its direction n1×n2).
                    let cp = l1.common_perpendicular(&l2).unwrap();
                    let sn = da.sin();
                    let cr = l1.to_dual_vec().cross(l2.to_dual_vec());
                    near!(err_v(cr.real, cp.direction() * sn.real), tol(1.0), "dual cross real");
                    near!(err_v(cr.dual, cp.moment() * sn.real + cp.direction() * sn.dual), tol(sc2),
                        "dual cross = sin θ̂ ŝ12");
                }

                #[test]
                fn parallel_and_intersecting_lines(p in point(), n in unit_vec(), off in point(), anti in any::<bool>(),
                                                   n2 in unit_vec(), lam1 in sc(-50.0, 50.0), lam2 in sc(-50.0, 50.0)) {
                    let l1 = L::from_point_direction(p, n);
                    let l2 = L::from_point_direction(p + off, if anti { -n } else { n });
                    let da = l1.dual_angle(&l2);
                    let nw = n.wide().normalize();
                    let ow = off.wide();
                    let dperp = (ow - nw * ow.dot(nw)).length();
                    let s = p.length() + off.length();
                    near!((da.real - if anti { PI } else { 0.0 }).abs(), tol(1.0), "parallel θ");
                    near!((da.dual.wide() - dperp).abs(), tol64(s), "parallel d = perpendicular distance");
                    near!((l1.distance(&l2).wide() - dperp).abs(), tol64(s), "parallel distance");
                    prop_assert!(l1.closest_points(&l2).is_none());
                    // Intersecting at x = p: lines through p + λ n along n.
                    let li1 = L::from_point_direction(p + n * lam1, n);
                    let li2 = L::from_point_direction(p + n2 * lam2, n2);
                    let sn = n.wide().cross(n2.wide()).length();
                    prop_assume!(sn > 1e-2);
                    let si = (p.length() + lam1.abs() + lam2.abs()) / sn as T;
                    let di = li1.dual_angle(&li2);
                    near!(di.dual.abs(), tol(si), "intersecting d = 0");
                    near!((di.real.wide() - n.wide().dot(n2.wide()).clamp(-1.0, 1.0).acos()).abs(), tol64(1.0 / sn as T),
                        "intersecting θ");
                    let (c1, c2) = li1.closest_points(&li2).unwrap();
                    near!(err_v(c1, p) + err_v(c2, p), tol(si / sn as T), "closest points are the intersection");
                }
            }

            // More of the algebra: non-unit inputs, screws built directly, quaternions,
            // nlerp, Plücker constructors, general dual vectors.
            proptest! {
                #[test]
                fn ln_screw_powf_normalise_first(m in motion(), a in sc(0.2, 5.0), b in sc(-5.0, 5.0)) {
                    // Q̂ times the dual number a + εb (written out) is not a unit; the contract
                    // says ln, to_screw and powf normalise first, so nothing changes.
                    let q = m.q;
                    let g = Dq::from_real_dual(q.real * a, q.dual * a + q.real * b);
                    let s = m.t.length() + b.abs() / a;
                    near!(err_dq(g.ln(), q.ln()), tol(s), "ln(q â) = ln(q)");
                    let (s1, s2) = (g.to_screw(), q.to_screw());
                    near!((s1.angle.real - s2.angle.real).abs(), tol(PI), "to_screw θ of q â");
                    near!(err_motion(Dq::from_screw(s1), q), tol(s), "to_screw(q â) is q's motion");
                    near!(err_motion(g.powf(0.5), q.powf(0.5)), tol(s), "powf(q â)");
                    let ts = g.try_sclerp(Dq::IDENTITY, 0.25);
                    prop_assert!(ts.is_some());
                    near!(err_motion(ts.unwrap(), q.sclerp(Dq::IDENTITY, 0.25)), tol(s), "try_sclerp normalises");
                }

                #[test]
                fn from_screw_is_the_screw_motion(c0 in point(), n in unit_vec(), th in sc(-6.0, 6.0),
                                                  d in sc(-50.0, 50.0), p in point()) {
                    // Rotation θ about the line through c0 along n, then d along it (f64, glam).
                    let axis = L::from_point_direction(c0, n);
                    let q = Dq::from_screw(Sc::new(axis, Dual::new(th, d)));
                    let (cw, nw) = (c0.wide(), n.wide().normalize());
                    let rw = glam::DQuat::from_axis_angle(nw, th.wide());
                    let want = rw.mul_vec3(p.wide() - cw) + cw + nw * d.wide();
                    let s = p.length() + 2.0 * c0.length() + d.abs();
                    near!(err_v64(q.transform_point3(p).wide(), want), tol64(s), "from_screw moves p");
                    prop_assert!(q.is_normalized());
                    // And back: θ in [0, π] (the same motion as θ − 2π or −θ about −n).
                    let thw = th.wide().rem_euclid(core::f64::consts::TAU);
                    let (th_c, d_c, flip) = if thw <= PI64 {
                        (thw, d.wide(), 1.0)
                    } else {
                        (core::f64::consts::TAU - thw, -d.wide(), -1.0)
                    };
                    prop_assume!(th_c > 1e-2 && th_c < PI64 - 1e-2);
                    let back = q.to_screw();
                    near!((back.angle.real.wide() - th_c).abs(), tol64(PI), "θ back");
                    near!((back.angle.dual.wide() - d_c).abs(), tol64(s) / th_c.min(1.0), "d back");
                    near!(err_v64(back.axis.direction().wide(), nw * flip), tol64(1.0) / th_c.min(1.0), "axis back");
                    near!(back.axis.distance_to_point(c0), tol(s) / th_c.min(1.0) as T, "axis through c0");
                }

                #[test]
                fn quaternion_ext(n in unit_vec(), a in angle(), tau in sc(-2.0, 2.0), k in sc(0.2, 5.0), v in point()) {
                    use dualquat::QuatExt;
                    let r = Q::from_axis_angle(n, a);
                    let l = QuatExt::ln(r);
                    // w ≥ 0 here, so ln r = ½ a n.
                    near!(err_v(xyz(l), n * (0.5 * a)), tol(PI), "ln of a unit quaternion");
                    near!(l.w.abs(), tol(1.0), "ln |r| = 0");
                    near!(err_q(QuatExt::exp(l), r), tol(1.0), "exp(ln r)");
                    let want = glam::DQuat::from_axis_angle(n.wide(), tau.wide() * a.wide());
                    let got = QuatExt::powf(r, tau).wide();
                    near!((got - want).length().min((got + want).length()), tol64(4.0), "powf vs from_axis_angle(n, τ a)");
                    let g = r * k;
                    near!(err_q(g * g.general_inverse(), Q::IDENTITY), tol(1.0), "general inverse");
                    near!(err_q(QuatExt::ln(g), Q::from_xyzw(l.x, l.y, l.z, k.ln())), tol(PI), "ln of a non-unit");
                    let x = r.sandwich(Q::from_xyzw(v.x, v.y, v.z, 0.0));
                    near!(err_v(xyz(x), r.mul_vec3(v)), tol(v.length()), "sandwich = rotation");
                    prop_assert_eq!(Q::from_wxyz(r.to_wxyz()), r);
                    prop_assert_eq!(r.to_wxyz(), [r.w, r.x, r.y, r.z]);
                }

                #[test]
                fn nlerp(a in motion(), b in motion(), t in sc(0.0, 1.0)) {
                    let st = a.t.length() + b.t.length();
                    near!(err_dq(a.q.nlerp(b.q, 0.0), a.q), tol(st), "nlerp(0)");
                    near!(err_motion(a.q.nlerp(b.q, 1.0), b.q), tol(st), "nlerp(1)");
                    let m = a.q.nlerp(b.q, t);
                    prop_assert!(m.is_normalized());
                    near!(err_motion(a.q.nlerp(-b.q, t), m), tol(st), "nlerp(a, -b)");
                    let (wa, wb) = (w8(a.q), w8(b.q));
                    let wb = if wa.r.dot(wb.r) < 0.0 { wb.neg() } else { wb };
                    let lin = wa.scale(1.0 - t.wide()).add(wb.scale(t.wide()));
                    let cond = 1.0 / lin.r.length();
                    prop_assume!(cond < 10.0);
                    near!(w8(m).motion_err(lin.normalize_dual()), tol64(st) * cond, "nlerp vs f64");
                }

                #[test]
                fn plucker_constructors(p in point(), n in unit_vec(), k in sc(0.1, 10.0), lam in sc(-20.0, 20.0),
                                        m in motion(), q in point()) {
                    let l = L::from_point_direction(p, n);
                    let sp = p.length();
                    let pl = L::from_plucker(n * k, l.moment() * k + n * lam);
                    near!(err_v(pl.direction(), l.direction()), tol(1.0), "from_plucker direction / |direction|");
                    near!(err_v(pl.moment(), l.moment()), tol(sp + lam.abs()), "from_plucker moment, component along n removed");
                    prop_assert!(L::try_from_point_direction(p, V::ZERO).is_none());
                    prop_assert!(L::try_through(p, p).is_none());
                    prop_assert!(L::try_from_plucker(V::ZERO, p).is_none());
                    prop_assert!(L::try_from_point_direction(p, V::new(T::NAN, 0.0, 1.0)).is_none());
                    let lt = L::try_through(p, p + n * k).unwrap();
                    near!(err_v(lt.direction(), n), tol(sp / k), "through direction");
                    near!(err_v(lt.moment(), p.cross(n)), tol(sp * (1.0 + sp / k)), "through moment");
                    // point_at, distance_to_point, reversed.
                    near!(l.distance_to_point(l.point_at(lam)), tol(sp + lam.abs()), "point_at is on the line");
                    let perp = n.any_orthonormal_vector();
                    near!((l.distance_to_point(p + n * lam + perp * k) - k).abs(), tol(sp + lam.abs() + k), "distance_to_point");
                    let rv = l.reversed();
                    prop_assert_eq!((rv.direction(), rv.moment()), (-l.direction(), -l.moment()));
                    // inverse_transform_line undoes transform_line; the moved line holds the moved point.
                    let st = m.t.length();
                    let back = m.q.inverse_transform_line(m.q.transform_line(l));
                    near!(err_v(back.direction(), l.direction()), tol(1.0), "inverse_transform_line direction");
                    near!(err_v(back.moment(), l.moment()), tol(sp + st), "inverse_transform_line moment");
                    let ml = m.q.transform_line(&l);
                    near!(ml.distance_to_point(m.q.transform_point3(p)), tol(sp + st), "moved line holds the moved point");
                    let _ = q;
                }

                #[test]
                fn transform_general_dual_vec(m in motion(), v in vbox(10.0), w in vbox(10.0)) {
                    // Q̂ (v + ε w) Q̂* for any dual vector: r v r* + ε (r w r* + t × r v r*).
                    let got = m.q.transform_dual_vec(DV::new(v, w));
                    let (r, t) = (m.r.wide(), m.t.wide());
                    let vr = r.mul_vec3(v.wide());
                    let wr = r.mul_vec3(w.wide()) + t.cross(vr);
                    let s = 10.0 * (1.0 + m.t.length());
                    near!(err_v64(got.real.wide(), vr), tol64(10.0), "real");
                    near!(err_v64(got.dual.wide(), wr), tol64(s), "dual");
                    let x = m.q.sandwich(Dq::from_dual_vec(DV::new(v, w)));
                    near!(x.real.w.abs() + x.dual.w.abs(), tol(s), "sandwich of a dual vector is pure");
                }

                #[test]
                fn common_perpendicular(p1 in point(), n1 in unit_vec(), p2 in point(), n2 in unit_vec()) {
                    let (l1, l2) = (L::from_point_direction(p1, n1), L::from_point_direction(p2, n2));
                    let s = n1.wide().cross(n2.wide()).length();
                    prop_assume!(s > 1e-2);
                    let sc2 = (p1.length() + p2.length()) / (s * s) as T;
                    let (c1, c2) = l1.closest_points(&l2).unwrap();
                    let cp = l1.common_perpendicular(&l2).unwrap();
                    let nw = (n1.wide().cross(n2.wide())).normalize();
                    near!(err_v64(cp.direction().wide(), nw), tol64(1.0 / s as T), "direction n1 × n2");
                    near!(cp.distance_to_point(c1) + cp.distance_to_point(c2), tol(sc2), "through both closest points");
                    // It meets both lines at right angles: dual angle π/2 + ε 0 with each.
                    for l in [l1, l2] {
                        let da = cp.dual_angle(&l);
                        near!((da.real - PI / 2.0).abs(), tol(1.0 / s as T), "right angle");
                        near!(da.dual.abs(), tol(sc2), "meets the line");
                    }
                }
            }

            /// `fd(a + εb)` against `f(a) + ε b f'(a)` with f' by a central difference in f64;
            /// `scale` is the distance to the nearest singularity (the step is 1e-5 of it, the
            /// truncation error ~1e-10 relative).
            fn check_fn(name: &str, fd: impl Fn(Dual<T>) -> Dual<T>, f: impl Fn(f64) -> f64, a: T, b: T, scale: f64)
                -> Result<(), TestCaseError> {
                let got = fd(Dual::new(a, b));
                let x = a.wide();
                let h = 1e-5 * scale;
                let fx = f(x);
                let deriv = (f(x + h) - f(x - h)) / (2.0 * h);
                near!((got.real.wide() - fx).abs(), tol64(fx.abs() as T), "{name}({a}) real: {} vs {fx}", got.real);
                let mag = b.abs().wide() * (deriv.abs() + fx.abs() / scale + 1.0);
                near!((got.dual.wide() - b.wide() * deriv).abs(), (tol64(1.0) + 1e-8) * mag,
                    "{name}({a} + ε{b}) dual: {} vs {}", got.dual, b.wide() * deriv);
                Ok(())
            }


            // Dual numbers over the whole exponent range: where the exact result (computed in
            // f64 by a well-scaled formula) is a normal number of the type, the code gives it.
            proptest! {
                #[test]
                fn dual_functions_over_the_exponent_range(
                    m in 1.0f64..10.0, k in -0.9f64..0.9, neg in any::<bool>(), n in -4i32..=4,
                    t in -3.0f64..3.0, b in -10.0f64..10.0, m2 in 1.0f64..10.0, k2 in -0.9f64..0.9,
                    d in -10.0f64..10.0, u in -1.0f64..1.0, v in -1.0f64..1.0,
                ) {
                    let e10 = f64::from(T::MAX_10_EXP);
                    let pos = T::narrow(m * 10f64.powf((k * e10).round()));
                    let a = if neg { -pos } else { pos };
                    let a2 = T::narrow(m2 * 10f64.powf((k2 * e10).round()));
                    let (b, d) = (T::narrow(b), T::narrow(d));
                    let t = T::narrow(t);
                    // A value we can compare with: finite, and zero or normal in T.
                    let ok = |x: f64| {
                        x.is_finite()
                            && (x == 0.0 || (x.abs() >= T::MIN_POSITIVE.wide() && x.abs() <= T::MAX.wide()))
                    };
                    // Relative to `mag`, the size of the terms that a difference cancels.
                    let rel = |got: T, want: f64, mag: f64| ((got.wide() - want) / mag.max(T::MIN_POSITIVE.wide())).abs();
                    let check_m = |what: &str, got: T, want: f64, mag: f64| -> Result<(), TestCaseError> {
                        let mag = mag.max(want.abs());
                        if ok(want) && ok(mag) && (want == 0.0 || ok(want * 16.0) && ok(want / 16.0)) {
                            near!(rel(got, want, mag), tol64(4.0), "{what}: {got:e} vs {want:e}");
                        }
                        Ok(())
                    };
                    let check = |what: &str, got: T, want: f64| check_m(what, got, want, 0.0);
                    let (aw, bw, a2w, dw) = (a.wide(), b.wide(), a2.wide(), d.wide());
                    // powi: aⁿ + ε n b aⁿ⁻¹ (f64 has the range for f32's values; for f64 the
                    // reference is only taken where its own intermediate aⁿ⁻¹ is normal).
                    let p = Dual::new(a, b).powi(n);
                    check("powi real", p.real, aw.powi(n))?;
                    if ok(aw.powi(n - 1)) {
                        check("powi dual", p.dual, f64::from(n) * bw * aw.powi(n - 1))?;
                    }
                    // powf on a > 0.
                    let p = Dual::new(pos, b).powf(t);
                    let pw = pos.wide();
                    check("powf real", p.real, pw.powf(t.wide()))?;
                    if ok(pw.powf(t.wide() - 1.0)) {
                        check("powf dual", p.dual, t.wide() * bw * pw.powf(t.wide() - 1.0))?;
                    }
                    // recip and division: b₁/a₂ − (a₁/a₂)(b₂/a₂).
                    let r = Dual::new(a, b).recip();
                    check("recip real", r.real, 1.0 / aw)?;
                    check("recip dual", r.dual, -(bw / aw) / aw)?;
                    let q = Dual::new(a, b) / Dual::new(a2, d);
                    check("div real", q.real, aw / a2w)?;
                    check_m("div dual", q.dual, bw / a2w - (aw / a2w) * (dw / a2w),
                        (bw / a2w).abs() + ((aw / a2w) * (dw / a2w)).abs())?;
                    // atan2 of (u s + ε b, v s + ε d): (v b − u d) / ((u² + v²) s).
                    prop_assume!(u.hypot(v) > 0.1);
                    let (y, x) = (T::narrow(u * pw), T::narrow(v * pw));
                    let at = Dual::new(y, b).atan2(Dual::new(x, d));
                    let (yw, xw) = (y.wide() / pw, x.wide() / pw);
                    check("atan2 real", at.real, yw.atan2(xw))?;
                    let r2 = yw * yw + xw * xw;
                    check_m("atan2 dual", at.dual, (xw * bw - yw * dw) / r2 / pw,
                        ((xw * bw).abs() + (yw * dw).abs()) / r2 / pw)?;
                }
            }

            #[test]
            fn powf_of_zero_follows_the_real_function() {
                run(|| {
                    for t in [0.5 as T, 1.0, 2.0, 3.5] {
                        let p = Dual::new(0.0 as T, 0.0).powf(t);
                        prop_assert_eq!(p.real, (0.0 as T).powf(t), "0^{}", t);
                        let p = Dual::new(0.0 as T, 1.0).powi(2);
                        prop_assert_eq!(p, Dual::new(0.0, 0.0));
                    }
                    Ok(())
                });
            }


            // Homogeneity: normalize, ln, to_screw and the inverse of s·Q̂ for s over a wide
            // range of magnitudes (|r|² stays a normal number of the type).
            proptest! {
                #[test]
                fn scale_invariance_over_the_exponent_range(m in motion(), h in general_dq(), k in -0.4f64..0.4) {
                    let s = T::narrow(10f64.powf((k * f64::from(T::MAX_10_EXP)).round()));
                    let g = m.q * s;
                    let st = m.t.length();
                    let sh = h.dual.length() / h.real.length();
                    near!(err_dq((h * s).normalize(), h.normalize()), tol(sh), "normalize(s h), s = {s:e}");
                    near!(err_dq((h * s).inverse() * s, h.inverse()), tol(sh) * (1.0 + sh) / h.real.length(),
                        "inverse(s h) s, s = {s:e}");
                    near!(err_dq(g.normalize(), m.q), tol(st), "normalize(s q), s = {s:e}");
                    prop_assert!(g.try_normalize().is_some(), "try_normalize(s q), s = {s:e}");
                    near!(err_dq(g.ln(), m.q.ln()), tol(st), "ln(s q), s = {s:e}");
                    near!(err_motion(Dq::from_screw(g.to_screw()), m.q), tol(st), "to_screw(s q), s = {s:e}");
                    // (s Q̂)⁻¹ = Q̂⁻¹ / s: compare s · inverse with the conjugate.
                    near!(err_dq(g.inverse() * s, m.q.conjugate()), tol(st), "inverse(s q) s, s = {s:e}");
                    let n = g.norm();
                    near!((n.real / s - 1.0).abs() + (n.dual / s).abs(), tol(st), "norm(s q) = s, s = {s:e}");
                }
            }

            // ------------------------------------------------------------ degenerate cases

            /// Angles next to 0 and to π, in both types (the f32 run takes them rounded).
            const SMALL: [f64; 14] =
                [1e-12, 1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 0.05, 0.1, 0.2, 0.3, 1.0];
            const NEAR_PI: [f64; 5] = [1e-3, 1e-5, 1e-7, 1e-9, 0.0];

            fn degenerate_motions() -> Vec<(T, V, V)> {
                let axes = [V::X, V::new(1.0, 1.0, 1.0).normalize(), V::new(-0.3, 0.8, 0.52).normalize()];
                let ts = [V::ZERO, V::new(1.0, 2.0, 3.0), V::new(100.0, -50.0, 20.0), V::new(0.0, 0.0, 1e-3)];
                let mut angles: Vec<T> = SMALL.iter().map(|&a| a as T).collect();
                angles.extend(NEAR_PI.iter().map(|&d| (PI64 - d) as T));
                angles.push(PI);
                angles.push(0.0);
                let mut out = Vec::new();
                for &a in &angles {
                    for sa in [a, -a] {
                        for &n in &axes {
                            for &t in &ts {
                                out.push((sa, n, t));
                            }
                        }
                    }
                }
                out
            }

            #[test]
            fn degenerate_angles_are_finite_and_right() {
                run(|| {
                    for (ang, n, t) in degenerate_motions() {
                        let r = Q::from_axis_angle(n, ang);
                        for q in [Dq::from_rotation_translation(r, t), -Dq::from_rotation_translation(r, t)] {
                            let st = t.length();
                            let what = format!("angle {ang:e} axis {n:?} t {t:?} q {q:?}");
                            let l = q.ln();
                            prop_assert!(l.is_finite(), "ln: {what}");
                            near!(err_motion(l.exp(), q), tol(st), "exp(ln q): {what}");
                            let (lr, ld) = ln_closed64(q.real.wide(), t.wide());
                            near!(err_v64(xyz(l.real).wide(), lr), tol64(1.0), "ln real: {what}");
                            near!(err_v64(xyz(l.dual).wide(), ld), tol64(st), "ln dual: {what}");
                            for tau in [0.3 as T, -1.7, 0.5] {
                                let p = q.powf(tau);
                                prop_assert!(p.is_finite(), "powf({tau}): {what}");
                                let (rr, tt) = screw_power64(q.real.wide(), t.wide(), tau.wide());
                                motion_vs64(p, rr, tt, st * 2.0, &format!("powf({tau}): {what}"))?;
                                let s = Dq::IDENTITY.sclerp(q, tau);
                                prop_assert!(s.is_finite(), "sclerp(1, q, {tau}): {what}");
                                motion_vs64(s, rr, tt, st * 2.0, &format!("sclerp(1, q, {tau}): {what}"))?;
                                near!(err_dq(q.sclerp(q, tau), q), tol(st), "sclerp(q, q): {what}");
                                near!(err_motion(q.sclerp(-q, tau), q), tol(st), "sclerp(q, -q): {what}");
                            }
                            let s = q.to_screw();
                            prop_assert!(s.axis.is_finite() && s.angle.is_finite(), "to_screw: {what}");
                            prop_assert!((0.0..=PI).contains(&s.angle.real), "θ: {what}");
                            near!(err_motion(Dq::from_screw(s), q), tol(st), "from_screw(to_screw): {what}");
                        }
                    }
                    Ok(())
                });
            }

            /// A relative half-turn with w exactly ±0 is a tie: both ways round are shortest
            /// paths, and the sign of the zero picks one (so `sclerp(a, -b)` may take the other
            /// way round here, the one place where it differs from `sclerp(a, b)`). Either way
            /// the path is a screw of angle t·π ending at ±b.
            #[test]
            fn half_turn_tie_is_a_shortest_path() {
                run(|| {
                    let t = V::new(3.0, -1.0, 2.0);
                    let b = Dq::from_rotation_translation(Q::from_xyzw(0.0, 0.0, 1.0, 0.0), t);
                    for bb in [b, -b] {
                        near!(err_motion(Dq::IDENTITY.sclerp(bb, 1.0), b), tol(t.length()), "end at ±b");
                        for u in [0.25 as T, 0.5, 0.75] {
                            let m = Dq::IDENTITY.sclerp(bb, u);
                            prop_assert!(m.is_finite() && m.is_normalized());
                            let (th, _, _) = screw_params64(w8(m));
                            near!((th - u.wide() * PI64).abs(), tol64(PI), "θ(t) = t π at t = {u}");
                            // The same |d| per unit angle: the screw of b has |d| = |t·z| = 2.
                            near!((m.to_screw().angle.dual.wide().abs() - 2.0 * u.wide()).abs(), tol64(t.length()),
                                "d(t) = t d at t = {u}");
                        }
                    }
                    Ok(())
                });
            }

            /// DESIGN "Bad input": NaN and infinities propagate, nothing panics, and the `try_`
            /// forms say `None`.
            #[test]
            fn non_finite_input_propagates() {
                run(|| {
                    let good = Dq::from_rotation_translation(Q::from_rotation_y(0.7), V::new(1.0, 2.0, 3.0));
                    for bad in [T::NAN, T::INFINITY, T::NEG_INFINITY] {
                        let cases = [
                            Dq::from_real_dual(Q::from_xyzw(bad, 0.0, 0.0, 1.0), good.dual),
                            Dq::from_real_dual(good.real, Q::from_xyzw(0.0, bad, 0.0, 0.0)),
                        ];
                        for q in cases {
                            prop_assert!(!q.ln().is_finite(), "ln {q:?}");
                            prop_assert!(!q.exp().is_finite(), "exp {q:?}");
                            prop_assert!(!q.powf(0.5).is_finite(), "powf {q:?}");
                            prop_assert!(!good.sclerp(q, 0.5).is_finite(), "sclerp {q:?}");
                            prop_assert!(good.try_sclerp(q, 0.5).is_none(), "try_sclerp {q:?}");
                            prop_assert!(q.try_normalize().is_none(), "try_normalize {q:?}");
                            prop_assert!(q.try_to_screw().is_none(), "try_to_screw {q:?}");
                            let s = q.to_screw();
                            prop_assert!(!(s.angle.is_finite() && s.axis.is_finite()), "to_screw {q:?}");
                            prop_assert!(blend(&[(1.0, good), (1.0, q)]).is_none(), "blend {q:?}");
                            prop_assert!(!q.transform_point3(V::ONE).is_finite(), "transform_point3 {q:?}");
                            prop_assert!(!q.inverse().is_finite(), "inverse {q:?}");
                            let _ = (q.normalize(), q.norm(), q.transform_line(L::X_AXIS), q.to_mat4());
                        }
                        prop_assert!(good.try_sclerp(good, bad).is_none());
                        prop_assert!(blend(&[(bad, good)]).is_none());
                        prop_assert!(Dq::try_spatial(bad, V::X, V::ZERO).is_none());
                        prop_assert!(Dq::try_spatial(0.5, V::X, V::splat(bad)).is_none());
                        let m = M4::from_cols_array(&[bad; 16]);
                        prop_assert!(Dq::try_from_mat4(&m).is_none());
                        prop_assert!(Dual::new(bad, 1.0).sin().is_nan() || !Dual::new(bad, 1.0).sin().is_finite());
                    }
                    Ok(())
                });
            }

            #[test]
            fn identity_and_pure_translation() {
                run(|| {
                    prop_assert_eq!(Dq::IDENTITY.ln(), Dq::ZERO);
                    prop_assert_eq!((-Dq::IDENTITY).ln(), Dq::ZERO);
                    prop_assert_eq!(Dq::ZERO.exp(), Dq::IDENTITY);
                    let s = Dq::IDENTITY.to_screw();
                    prop_assert_eq!(s.angle, Dual::new(0.0, 0.0));
                    prop_assert_eq!(s.axis.direction(), V::X);
                    prop_assert_eq!(s.axis.moment(), V::ZERO);
                    prop_assert_eq!(s.pitch(), 0.0);
                    for t in [V::new(1.0, 2.0, 1.5), V::new(-100.0, 3.0, 0.0), V::new(0.0, 0.0, 1e-4)] {
                        let q = Dq::from_translation(t);
                        let l = q.ln();
                        near!(err_q(l.real, Q::from_xyzw(0.0, 0.0, 0.0, 0.0)), 0.0, "ln real of a translation");
                        near!(err_v(xyz(l.dual), t * 0.5), tol(t.length()), "ln of a translation = ε t/2");
                        let s = q.to_screw();
                        near!(s.angle.real, 0.0, "θ of a translation");
                        near!((s.angle.dual - t.length()).abs(), tol(t.length()), "d = |t|");
                        near!(err_v(s.axis.direction(), t.normalize()), tol(1.0), "axis along t");
                        prop_assert_eq!(s.pitch(), T::INFINITY);
                        for tau in [0.25 as T, -1.5, 2.0] {
                            let p = q.powf(tau);
                            near!(err_dq(p, Dq::from_translation(t * tau)), tol(t.length() * 2.0), "powf of a translation");
                        }
                        let b = Dq::from_translation(t * -2.0 + V::X);
                        for u in [0.0 as T, 0.3, 1.0] {
                            let m = q.sclerp(b, u);
                            let lerp = t + (t * -2.0 + V::X - t) * u;
                            near!(err_v(m.translation(), lerp), tol(3.0 * t.length() + 1.0), "sclerp of translations");
                            near!(err_q(m.real, Q::IDENTITY), tol(1.0), "sclerp of translations: no rotation");
                        }
                    }
                    Ok(())
                });
            }

            /// The series branches of ln/exp (the crate switches at a half-angle of 0.1 in f32
            /// and 1e-3 in f64) against f64: exp of general pure dual quaternions (a·b ≠ 0, and
            /// with w components) against the test's power series, ln of motions against its
            /// closed form, for half-angles swept across both cut-offs.
            #[test]
            fn series_branches_vs_f64() {
                run(|| {
                    let u1 = glam::DVec3::new(0.36, -0.48, 0.8);
                    let u2 = glam::DVec3::new(0.8, 0.6, 0.0);
                    let mut phis: Vec<f64> = (0..=200).map(|i| 10f64.powf(-9.0 + 9.0 * f64::from(i) / 200.0)).collect();
                    for cut in [0.1f64, 1e-3] {
                        for k in [-2.0, -1.0, 0.0, 1.0, 2.0] {
                            phis.push(cut * (1.0 + k * 1e-6));
                        }
                    }
                    let t = V::new(30.0, -20.0, 10.0);
                    for phi in phis {
                        let a = V::narrow(u1 * phi);
                        let b = V::narrow(u2 * 3.0 + u1 * 2.0);
                        for (w, wd) in [(0.0, 0.0), (0.3, -0.7)] {
                            let xi = Dq::from_real_dual(Q::from_xyzw(a.x, a.y, a.z, w), Q::from_xyzw(b.x, b.y, b.z, wd));
                            let got = w8(xi.exp());
                            let want = w8(xi).exp_series();
                            let e = got.r.to_array().iter().zip(want.r.to_array())
                                .chain(got.d.to_array().iter().zip(want.d.to_array()))
                                .fold(0.0f64, |m, (x, y)| nanmax(m, (x - y).abs()));
                            near!(e, tol64(4.0), "exp at φ = {phi:e}, w = {w}: {got:?} vs {want:?}");
                        }
                        let r = Q::from_axis_angle(V::narrow(u1), (2.0 * phi) as T);
                        let q = Dq::from_rotation_translation(r, t);
                        let l = q.ln();
                        let (lr, ld) = ln_closed64(r.wide(), t.wide());
                        near!(err_v64(xyz(l.real).wide(), lr), tol64(1.0), "ln real at φ = {phi:e}");
                        near!(err_v64(xyz(l.dual).wide(), ld), tol64(t.length()), "ln dual at φ = {phi:e}");
                    }
                    Ok(())
                });
            }
        }
    };
}

impl_tests!(f32_props, f32, DualQuat, Quat, Vec3, Mat4, Affine3A, Line, DualVec3, Screw);
impl_tests!(f64_props, f64, DDualQuat, DQuat, DVec3, DMat4, DAffine3, DLine, DDualVec3, DScrew);

// f32 against f64 on the same input (DESIGN: "f32 paths vs an f64 computation of the same
// input: relative error ≤ 1e-6", relative to max(1, |p|, |t|)).
proptest! {
    #[test]
    fn f32_agrees_with_f64(
        ax in (-1.0f64..1.0, 0.0f64..core::f64::consts::TAU),
        ang in -3.1f64..3.1, t in (-100.0f64..100.0, -100.0f64..100.0, -100.0f64..100.0),
        p in (-100.0f64..100.0, -100.0f64..100.0, -100.0f64..100.0), u in 0.0f64..1.0,
    ) {
        let r = (1.0 - ax.0 * ax.0).sqrt();
        let n = DVec3::new(r * ax.1.cos(), r * ax.1.sin(), ax.0).as_vec3().normalize();
        let (t, p) = (DVec3::new(t.0, t.1, t.2).as_vec3(), DVec3::new(p.0, p.1, p.2).as_vec3());
        let q = DualQuat::from_rotation_translation(Quat::from_axis_angle(n, ang as f32), t);
        let qd = q.as_ddualquat();
        let scale = 1.0f64.max(p.length().into()).max(t.length().into());
        let (a, b) = (q.transform_point3(p).as_dvec3(), qd.transform_point3(p.as_dvec3()));
        near!(err_v64(a, b) / scale, 1e-6, "transform_point3 f32 vs f64");
        let (a, b) = ((q * q).transform_point3(p).as_dvec3(), (qd * qd).transform_point3(p.as_dvec3()));
        near!(err_v64(a, b) / scale, 1e-6, "q² f32 vs f64");
        let e = DualQuat::IDENTITY.sclerp(q, u as f32).transform_point3(p).as_dvec3();
        let f = DDualQuat::IDENTITY.sclerp(qd, u).transform_point3(p.as_dvec3());
        near!(err_v64(e, f) / scale, 1e-6, "sclerp f32 vs f64");
    }
}
