//! Matrix and array conversions, never silently wrong: scaled, mirrored, sheared, singular,
//! projective and NaN matrices through every conversion, for f32 and f64.
//!
//! Expected values come from elsewhere: the rotation and translation a matrix was built from
//! (glam's `from_scale_rotation_translation`), the polar rotation `U Vᵀ` of nalgebra's SVD, and
//! the memory layout (bytemuck) for the arrays.

use dualquat::{DDualQuat, DualQuat, MatrixError};
use glam::{Affine3A, DAffine3, DMat3, DMat4, DQuat, DVec3, Mat3, Mat4, Quat, Vec3};
use nalgebra as na;

mod rng;
use rng::Rng;

/// The nearest rotation `U Vᵀ` of a 3x3 matrix with a positive determinant, by nalgebra's SVD
/// (f64), as a glam matrix.
fn polar_by_svd(m: DMat3) -> DMat3 {
    let a = m.to_cols_array();
    let nm = na::Matrix3::from_column_slice(&a);
    let svd = nm.svd(true, true);
    let r = svd.u.unwrap() * svd.v_t.unwrap();
    assert!(r.determinant() > 0.0, "the test's matrix must not mirror");
    let mut out = [0.0; 9];
    out.copy_from_slice(r.as_slice());
    DMat3::from_cols_array(&out)
}

macro_rules! conversion_tests {
    ($mod:ident, $t:ident, $dq:ident, $quat:ident, $vec:ident, $mat3:ident, $mat4:ident,
     $affine:ident, $tol:expr) => {
        #[allow(clippy::unnecessary_cast)]
        mod $mod {
            use super::*;
            const TOL: $t = $tol;

            trait Sample {
                fn unit(&mut self) -> $vec;
                fn motion(&mut self) -> ($quat, $vec);
            }
            impl Sample for Rng {
                fn unit(&mut self) -> $vec {
                    loop {
                        let v = $vec::new(
                            self.range(-1.0, 1.0) as $t,
                            self.range(-1.0, 1.0) as $t,
                            self.range(-1.0, 1.0) as $t,
                        );
                        if v.length() > 0.1 && v.length() <= 1.0 {
                            return v.normalize();
                        }
                    }
                }
                fn motion(&mut self) -> ($quat, $vec) {
                    let axis = self.unit();
                    let angle = self.range(-core::f64::consts::PI, core::f64::consts::PI) as $t;
                    let t = self.unit() * self.range(0.0, 50.0) as $t;
                    ($quat::from_axis_angle(axis, angle), t)
                }
            }
            fn to64(m: $mat3) -> DMat3 {
                DMat3::from_cols_array(&m.to_cols_array().map(f64::from))
            }
            fn from64(m: DMat3) -> $mat3 {
                $mat3::from_cols_array(&m.to_cols_array().map(|x| x as $t))
            }

            /// Every plain conversion of a 4x4 matrix (and of its affine, when it has one).
            fn plain(m: &$mat4) -> [$dq; 4] {
                let a = $affine::from_mat4(*m);
                [
                    $dq::from_mat4(m),
                    $dq::from(*m),
                    $dq::from_affine3(&a),
                    $dq::from(a),
                ]
            }

            fn rot_err(q: $quat, m: $mat3) -> $t {
                let d = ($mat3::from_quat(q) - m).abs();
                d.x_axis
                    .max_element()
                    .max(d.y_axis.max_element())
                    .max(d.z_axis.max_element())
            }

            #[test]
            fn rigid_matrices_round_trip_through_every_conversion() {
                let mut rng = Rng(11);
                for _ in 0..300 {
                    let (r, t) = rng.motion();
                    let want = $dq::from_rotation_translation(r, t);
                    let m = $mat4::from_rotation_translation(r, t);
                    let a = $affine::from_rotation_translation(r, t);
                    let scale = TOL * t.length().max(1.0);
                    for got in plain(&m) {
                        assert!(got.same_motion(want, scale), "{got} vs {want}");
                    }
                    assert!($dq::try_from_mat4(&m).unwrap().same_motion(want, scale));
                    assert!($dq::try_from_affine3(&a).unwrap().same_motion(want, scale));
                    let (s, q) = $dq::try_split_mat4(&m).unwrap();
                    assert!((s - 1.0).abs() <= TOL && q.same_motion(want, scale));
                    let (s, q) = $dq::try_split_affine3(&a).unwrap();
                    assert!((s - 1.0).abs() <= TOL && q.same_motion(want, scale));
                }
            }

            #[test]
            fn uniform_scale_gives_the_rotation_and_translation_it_was_built_from() {
                let mut rng = Rng(12);
                for i in 0..300 {
                    let (r, t) = rng.motion();
                    let s = [2.0 as $t, 0.5, 1e-2, 37.0][i % 4];
                    let want = $dq::from_rotation_translation(r, t);
                    let m = $mat4::from_scale_rotation_translation($vec::splat(s), r, t);
                    let a = $affine::from_scale_rotation_translation($vec::splat(s), r, t);
                    let tol = TOL * t.length().max(1.0);
                    for got in plain(&m) {
                        assert!(got.same_motion(want, tol), "scale {s}: {got} vs {want}");
                        assert!(got.is_normalized());
                    }
                    // The strict forms refuse a scale (a unit dual quaternion has none) ...
                    assert_eq!($dq::try_from_mat4(&m), None, "scale {s}");
                    assert_eq!($dq::try_from_affine3(&a), None, "scale {s}");
                    // ... and the split keeps it beside the motion.
                    for (got_s, q) in [
                        $dq::try_split_mat4(&m).unwrap(),
                        $dq::try_split_affine3(&a).unwrap(),
                    ] {
                        assert!((got_s - s).abs() <= TOL * s, "scale {got_s} vs {s}");
                        assert!(q.same_motion(want, tol));
                        let back = q.to_scaled_mat4(got_s);
                        assert!(back.abs_diff_eq(m, tol * s.max(1.0)), "{back} vs {m}");
                        let back = q.to_scaled_affine3(got_s);
                        assert!(back.abs_diff_eq(a, tol * s.max(1.0)));
                    }
                }
            }

            #[test]
            fn mirrors_are_refused_or_nan() {
                let mut rng = Rng(13);
                for i in 0..200 {
                    let (r, t) = rng.motion();
                    let mut sv = $vec::ONE;
                    sv[i % 3] = -1.0;
                    let s = [1.0 as $t, 2.0][i % 2];
                    let m = $mat4::from_scale_rotation_translation(sv * s, r, t);
                    for got in plain(&m) {
                        assert!(got.is_nan(), "a mirror gave {got}");
                    }
                    assert_eq!($dq::try_split_mat4(&m), Err(MatrixError::Reflection));
                    assert_eq!(
                        $dq::try_split_affine3($affine::from_mat4(m)),
                        Err(MatrixError::Reflection)
                    );
                    assert_eq!($dq::try_from_mat4(&m), None);
                    assert_eq!($dq::try_from_affine3($affine::from_mat4(m)), None);
                    // The full point reflection -I too.
                    let p = $mat4::from_scale($vec::splat(-s));
                    assert_eq!($dq::try_split_mat4(&p), Err(MatrixError::Reflection));
                    assert!($dq::from_mat4(&p).is_nan());
                }
            }

            #[test]
            fn shear_and_non_uniform_scale_are_refused_or_the_nearest_rotation() {
                let mut rng = Rng(14);
                for i in 0..200 {
                    let (r, t) = rng.motion();
                    let k = (rng.range(0.05, 0.6) * if i % 2 == 0 { 1.0 } else { -1.0 }) as $t;
                    let mut sh = $mat3::IDENTITY;
                    if i % 3 == 0 {
                        sh.x_axis[0] = 1.0 + k; // a non-uniform scale
                    } else {
                        sh.col_mut(i % 3)[(i + 1) % 3] = k; // a shear
                    }
                    let m3 = $mat3::from_quat(r) * sh;
                    let m = $mat4::from_cols(
                        m3.x_axis.extend(0.0),
                        m3.y_axis.extend(0.0),
                        m3.z_axis.extend(0.0),
                        t.extend(1.0),
                    );
                    assert_eq!(
                        $dq::try_split_mat4(&m),
                        Err(MatrixError::NotUniform),
                        "{m3}"
                    );
                    assert_eq!(
                        $dq::try_split_affine3($affine::from_mat4(m)),
                        Err(MatrixError::NotUniform)
                    );
                    assert_eq!($dq::try_from_mat4(&m), None);
                    assert_eq!($dq::try_from_affine3($affine::from_mat4(m)), None);
                    // The plain forms: the polar rotation, nalgebra's U Vᵀ.
                    let want = polar_by_svd(to64(m3));
                    for got in plain(&m) {
                        let e = rot_err(got.real, from64(want));
                        assert!(e <= TOL * 16.0, "polar rotation off by {e}: {got}");
                        assert!(got.translation().abs_diff_eq(t, TOL * t.length().max(1.0)));
                    }
                }
            }

            #[test]
            fn singular_projective_and_nan_matrices() {
                let (r, t) = ($quat::from_rotation_y(0.4), $vec::new(1.0, 2.0, 3.0));
                let good = $mat4::from_rotation_translation(r, t);
                let mut flat = good;
                flat.z_axis = $vec::ZERO.extend(0.0); // rank 2
                let mut line = flat;
                line.y_axis = line.x_axis * 2.0; // rank 1
                for (what, m) in [
                    ("rank 2", flat),
                    ("rank 1", line),
                    (
                        "zero",
                        $mat4::from_cols(
                            $mat4::ZERO.x_axis,
                            $mat4::ZERO.x_axis,
                            $mat4::ZERO.x_axis,
                            $mat4::IDENTITY.w_axis,
                        ),
                    ),
                ] {
                    assert_eq!(
                        $dq::try_split_mat4(&m),
                        Err(MatrixError::Singular),
                        "{what}"
                    );
                    assert_eq!(
                        $dq::try_split_affine3($affine::from_mat4(m)),
                        Err(MatrixError::Singular),
                        "{what}"
                    );
                    assert_eq!($dq::try_from_mat4(&m), None, "{what}");
                    for got in plain(&m) {
                        assert!(got.is_nan(), "{what}: {got}");
                    }
                }
                let mut proj = good;
                proj.x_axis.w = 0.5;
                assert_eq!($dq::try_split_mat4(&proj), Err(MatrixError::NotAffine));
                assert_eq!($dq::try_from_mat4(&proj), None);
                for bad in [$t::NAN, $t::INFINITY] {
                    let mut m = good;
                    m.y_axis.z = bad;
                    assert_eq!($dq::try_split_mat4(&m), Err(MatrixError::NonFinite));
                    assert_eq!(
                        $dq::try_split_affine3($affine::from_mat4(m)),
                        Err(MatrixError::NonFinite)
                    );
                    assert_eq!($dq::try_from_mat4(&m), None);
                    assert_eq!($dq::try_from_affine3($affine::from_mat4(m)), None);
                    for got in plain(&m) {
                        assert!(got.is_nan(), "{bad}: {got}");
                    }
                    let mut m = good;
                    m.w_axis.x = bad;
                    assert_eq!($dq::try_split_mat4(&m), Err(MatrixError::NonFinite));
                }
                // The error says what it is.
                assert!(MatrixError::Reflection.to_string().contains("reflection"));
            }

            #[test]
            fn arrays_are_in_glam_order_unless_the_name_says_wxyz() {
                let q = $dq::from_rotation_translation(
                    $quat::from_rotation_x(1.0),
                    $vec::new(1.0, 2.0, 3.0),
                );
                let a = q.to_array();
                // glam's order is the memory layout and glam's own Quat::to_array.
                let raw: [$t; 8] = bytemuck::cast(q);
                assert_eq!(a, raw);
                assert_eq!(a[..4], q.real.to_array());
                assert_eq!(a[4..], q.dual.to_array());
                assert_eq!($dq::from_array(a), q);
                // w-first only by name.
                let w = q.to_wxyz();
                assert_eq!([w[0], w[4]], [q.real.w, q.dual.w]);
                assert_eq!($dq::from_wxyz(w), q);
            }
        }
    };
}

conversion_tests!(
    f32_conversions,
    f32,
    DualQuat,
    Quat,
    Vec3,
    Mat3,
    Mat4,
    Affine3A,
    2e-5
);
conversion_tests!(
    f64_conversions,
    f64,
    DDualQuat,
    DQuat,
    DVec3,
    DMat3,
    DMat4,
    DAffine3,
    1e-11
);

/// The reproduction: a 2x uniformly scaled matrix gave the wrong rotation and a mirror
/// gave the identity.
#[test]
fn the_reported_cases() {
    let r = Quat::from_rotation_z(0.8);
    let t = Vec3::new(4.0, 5.0, 6.0);
    let m = Mat4::from_scale_rotation_translation(Vec3::splat(2.0), r, t);
    let q = DualQuat::from(Affine3A::from_mat4(m));
    assert!(
        q.same_motion(DualQuat::from_rotation_translation(r, t), 1e-5),
        "{q}"
    );
    let mirror = Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    assert!(DualQuat::from(mirror).is_nan());
    assert!(!DualQuat::from(mirror).abs_diff_eq(DualQuat::IDENTITY, 0.5));
    let _ = (DQuat::IDENTITY, DVec3::ZERO);
}
