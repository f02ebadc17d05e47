//! DESIGN.md's "Precise meanings", one test each, for f32 and f64. Expected values are worked
//! out by hand in the comments (or follow from an identity), never taken from the code.

use dualquat::{DDualQuat, DLine, DScrew, Dual, DualQuat, Line, Screw};
use glam::{DMat4, DQuat, DVec3, Mat4, Quat, Vec3};

macro_rules! contract_tests {
    ($mod:ident, $t:ident, $dq:ident, $quat:ident, $vec:ident, $line:ident, $screw:ident, $mat4:ident, $eps:expr) => {
        mod $mod {
            use super::*;
            const EPS: $t = $eps;

            fn assert_copy<T: Copy>() {}

            #[test]
            fn types_are_copy_and_reexported() {
                assert_copy::<Dual<$t>>();
                assert_copy::<$dq>();
                assert_copy::<$line>();
                assert_copy::<$screw>();
                let _: $mat4 = $dq::IDENTITY.to_mat4();
                let _: $vec = $dq::IDENTITY.translation();
                let _: Dual<$t> = $dq::IDENTITY.norm();
                let _: Dual<$t> = $dq::IDENTITY.norm_squared();
            }

            #[test]
            fn rotation_is_not_canonicalised() {
                let r = -$quat::from_rotation_x(0.5);
                assert!(r.w < 0.0);
                let q = $dq::from_rotation_translation(r, $vec::new(1.0, 2.0, 3.0));
                assert_eq!(q.rotation(), r);
            }

            #[test]
            fn normalize_divides_by_the_dual_norm() {
                // real = (0, 0, 0, 2) (w = 2), dual = (1, 0, 0, 1): |r| = 2, r·d = 2.
                // real/|r| = (0,0,0,1); dual/|r| − r (r·d)/|r|³ = (½,0,0,½) − (0,0,0,2)·2/8
                // = (½, 0, 0, 0).
                let q = $dq::from_real_dual(
                    $quat::from_xyzw(0.0, 0.0, 0.0, 2.0),
                    $quat::from_xyzw(1.0, 0.0, 0.0, 1.0),
                );
                let n = q.normalize();
                assert!(n.real.abs_diff_eq($quat::IDENTITY, EPS));
                assert!(n
                    .dual
                    .abs_diff_eq($quat::from_xyzw(0.5, 0.0, 0.0, 0.0), EPS));
                assert!(n.is_normalized());
                assert!(!q.is_normalized());
                // |r| = 1 but r·d ≠ 0: not normalised in our sense.
                let skew =
                    $dq::from_real_dual($quat::IDENTITY, $quat::from_xyzw(0.0, 0.0, 0.0, 0.1));
                assert!(!skew.is_normalized());
                assert_eq!($dq::ZERO.try_normalize(), None);
                assert_eq!(
                    $dq::from_real_dual($quat::from_xyzw($t::NAN, 0.0, 0.0, 1.0), $quat::IDENTITY)
                        .try_normalize(),
                    None
                );
            }

            #[test]
            fn inverse_is_the_general_inverse() {
                // A non-unit dual quaternion: the conjugate is not its inverse.
                let q = $dq::from_real_dual(
                    $quat::from_xyzw(1.0, 2.0, 0.0, 3.0),
                    $quat::from_xyzw(0.5, -1.0, 2.0, 0.0),
                );
                let i = q.inverse();
                assert!((q * i).abs_diff_eq($dq::IDENTITY, EPS));
                assert!((i * q).abs_diff_eq($dq::IDENTITY, EPS));
                assert!(!(q * q.conjugate()).abs_diff_eq($dq::IDENTITY, 0.1));
                // For a unit dual quaternion it equals the conjugate.
                let u = $dq::from_rotation_translation(
                    $quat::from_rotation_y(1.0),
                    $vec::new(1.0, 2.0, 3.0),
                );
                assert!(u.inverse().abs_diff_eq(u.conjugate(), EPS));
            }

            #[test]
            fn conjugates() {
                let q = $dq::from_wxyz([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
                assert_eq!(
                    q.conjugate().to_wxyz(),
                    [1.0, -2.0, -3.0, -4.0, 5.0, -6.0, -7.0, -8.0]
                );
                assert_eq!(
                    q.dual_conjugate().to_wxyz(),
                    [1.0, 2.0, 3.0, 4.0, -5.0, -6.0, -7.0, -8.0]
                );
                assert_eq!(
                    q.combined_conjugate().to_wxyz(),
                    [1.0, -2.0, -3.0, -4.0, -5.0, 6.0, 7.0, 8.0]
                );
                // norm_squared = Q Q*: |r|² = 30, 2 r·d = 2 (5 + 12 + 21 + 32) = 140.
                assert_eq!(q.norm_squared(), Dual::new(30.0, 140.0));
            }

            #[test]
            fn point_transform_is_the_combined_conjugate_sandwich() {
                let q = $dq::from_rotation_translation(
                    $quat::from_rotation_z(0.7),
                    $vec::new(-1.0, 4.0, 2.0),
                );
                let p = $vec::new(3.0, 1.0, -2.0);
                // Q (1 + ε p) Q‡: the dual part's vector is the moved point.
                let x = $dq::from_real_dual($quat::IDENTITY, $quat::from_xyzw(p.x, p.y, p.z, 0.0));
                let s = q * x * q.combined_conjugate();
                let moved = $vec::new(s.dual.x, s.dual.y, s.dual.z);
                assert!(moved.abs_diff_eq(q.transform_point3(p), EPS * 10.0));
                assert!(s.real.abs_diff_eq($quat::IDENTITY, EPS));
            }

            #[test]
            fn line_transform_convention() {
                // A half turn about z moves the x axis through (0,1,0) to the −x direction through
                // (0,−1,0); then a translation (0,0,5) lifts it: moment = p × n with p = (0,−1,5),
                // n = (−1,0,0): p × n = (−1·0 − 5·0, 5·(−1) − 0·0, 0·0 − (−1)(−1)) = (0, −5, −1).
                let q = $dq::from_rotation_translation(
                    $quat::from_rotation_z(core::$t::consts::PI),
                    $vec::new(0.0, 0.0, 5.0),
                );
                let l = $line::from_point_direction($vec::Y, $vec::X);
                let m = q.transform_line(&l);
                assert!(m.direction().abs_diff_eq(-$vec::X, EPS));
                assert!(m
                    .moment()
                    .abs_diff_eq($vec::new(0.0, -5.0, -1.0), EPS * 10.0));
                // Passing the line by value works too.
                assert_eq!(q.transform_line(l), m);
            }

            #[test]
            fn screw_of_the_identity_and_of_a_translation() {
                let s = $dq::IDENTITY.to_screw();
                assert_eq!(s.angle, Dual::new(0.0, 0.0));
                assert_eq!(s.axis.direction(), $vec::X);
                assert_eq!(s.axis.moment(), $vec::ZERO);
                assert_eq!(s.pitch(), 0.0);
                let t = $vec::new(0.0, 3.0, 4.0);
                let s = $dq::from_translation(t).to_screw();
                assert_eq!(s.angle.real, 0.0);
                assert!((s.angle.dual - 5.0).abs() < EPS * 10.0);
                assert!(s
                    .axis
                    .direction()
                    .abs_diff_eq($vec::new(0.0, 0.6, 0.8), EPS));
                assert_eq!(s.pitch(), $t::INFINITY);
                // Fields are exactly `axis` and `angle`.
                let $screw { axis, angle } = s;
                let _ = (axis, angle);
            }

            #[test]
            fn screw_angle_range_uses_the_same_motion() {
                // −Q has real.w < 0; to_screw and ln take θ in [0, π] from Q.
                let q = $dq::from_rotation_translation(
                    $quat::from_rotation_x(2.5),
                    $vec::new(1.0, 0.0, 0.0),
                );
                let s = (-q).to_screw();
                assert!((s.angle.real - 2.5).abs() < EPS * 10.0);
                // A 350° turn is a 10° turn the other way.
                let r = $dq::from_rotation($quat::from_rotation_z((350.0 as $t).to_radians()));
                let s = r.to_screw();
                assert!((s.angle.real - (10.0 as $t).to_radians()).abs() < EPS * 10.0);
                assert!(s.axis.direction().abs_diff_eq(-$vec::Z, EPS));
                assert!(r.ln().exp().same_motion(r, EPS * 10.0));
                assert_eq!($dq::IDENTITY.ln(), $dq::ZERO);
            }

            #[test]
            fn plucker_lines() {
                let l = $line::from_plucker($vec::new(0.0, 0.0, 2.0), $vec::new(4.0, 0.0, 0.0));
                assert_eq!(l.direction(), $vec::Z);
                assert_eq!(l.moment(), $vec::new(2.0, 0.0, 0.0));
                // m = p × n with n = z: p = n × m = z × (2,0,0) = (0, 2, 0).
                assert!(l
                    .closest_point_to_origin()
                    .abs_diff_eq($vec::new(0.0, 2.0, 0.0), EPS));
                assert!($line::try_from_plucker($vec::ZERO, $vec::X).is_none());
                assert!($line::try_through($vec::ONE, $vec::ONE).is_none());
                assert!(
                    $line::try_from_point_direction($vec::ZERO, $vec::new($t::NAN, 0.0, 1.0))
                        .is_none()
                );
            }

            #[test]
            fn dual_angle_sign_and_special_cases() {
                // Skew: x axis, and the y direction through (0,0,h): d = +h along x × y = z.
                let a = $line::from_point_direction($vec::ZERO, $vec::X);
                let b = $line::from_point_direction($vec::new(0.0, 0.0, 3.0), $vec::Y);
                let d = a.dual_angle(&b);
                assert!((d.real - core::$t::consts::FRAC_PI_2).abs() < EPS);
                assert!((d.dual - 3.0).abs() < EPS * 10.0);
                // From b to a the cross product flips (y × x = −z), and a lies at −3 along −z... which
                // is +3 again: d measures along direction₁ × direction₂.
                let back = b.dual_angle(&a);
                assert!((back.dual - 3.0).abs() < EPS * 10.0);
                // Reversing one line flips the cross product: d = −3.
                assert!((a.dual_angle(&b.reversed()).dual + 3.0).abs() < EPS * 10.0);
                // Parallel: θ = 0, d = the distance (|(0,3,4)| = 5).
                let c = $line::from_point_direction($vec::new(7.0, 3.0, 4.0), $vec::X);
                let d = a.dual_angle(&c);
                assert_eq!(d.real, 0.0);
                assert!((d.dual - 5.0).abs() < EPS * 10.0);
                assert!((a.distance(&c) - 5.0).abs() < EPS * 10.0);
                // Antiparallel: θ = π.
                assert!((a.dual_angle(&c.reversed()).real - core::$t::consts::PI).abs() < EPS);
                // Intersecting at (1, 0, 0) at 45°: d = 0.
                let e = $line::from_point_direction($vec::X, $vec::new(1.0, 1.0, 0.0));
                let d = a.dual_angle(&e);
                assert!((d.real - core::$t::consts::FRAC_PI_4).abs() < EPS);
                assert!(d.dual.abs() < EPS);
                let perp = a.common_perpendicular(&b).unwrap();
                assert!(perp.direction().abs_diff_eq($vec::Z, EPS));
                assert!(perp.closest_point_to_origin().abs_diff_eq($vec::ZERO, EPS));
                assert!(a.common_perpendicular(&c).is_none());
            }

            #[test]
            fn blend_aligns_signs_to_the_first_weighted_influence() {
                let a = $dq::from_rotation_translation(
                    $quat::from_rotation_z(0.2),
                    $vec::new(1.0, 0.0, 0.0),
                );
                let b = $dq::from_rotation_translation(
                    $quat::from_rotation_z(0.4),
                    $vec::new(3.0, 0.0, 0.0),
                );
                // The zero-weight first influence (−a) must not be the sign pivot.
                let m = dualquat::blend(&[(0.0, -a), (0.5, a), (0.5, -b)]).unwrap();
                let want = (a + b).normalize();
                assert!(m.abs_diff_eq(want, EPS * 10.0), "{m} vs {want}");
                assert_eq!(dualquat::blend::<$dq>(&[]), None);
                assert_eq!(dualquat::blend(&[(1.0, a), (-1.0, b)]), None);
                assert_eq!(dualquat::blend(&[($t::NAN, a), (1.0, b)]), None);
            }

            #[test]
            fn wxyz_arrays() {
                let q = $dq::from_rotation_translation(
                    $quat::from_rotation_x(1.0),
                    $vec::new(1.0, 2.0, 3.0),
                );
                let a = q.to_wxyz();
                assert_eq!(a[0], q.real.w);
                assert_eq!(a[1..4], [q.real.x, q.real.y, q.real.z]);
                assert_eq!(a[4], q.dual.w);
                assert_eq!($dq::from_wxyz(a), q);
            }

            #[test]
            fn try_from_mat4_rejects_non_rigid() {
                let q = $dq::from_rotation_translation(
                    $quat::from_rotation_y(0.3),
                    $vec::new(1.0, 2.0, 3.0),
                );
                let m = q.to_mat4();
                assert!($dq::try_from_mat4(&m).unwrap().abs_diff_eq(q, EPS * 10.0));
                assert!($dq::try_from_mat4(&(m * $mat4::from_scale($vec::splat(2.0)))).is_none());
                assert!(
                    $dq::try_from_mat4(&$mat4::from_scale($vec::new(1.0, 1.0, -1.0))).is_none()
                );
                assert!($dq::try_from_mat4(&$mat4::from_cols_array(&[$t::NAN; 16])).is_none());
            }

            #[test]
            fn sclerp_bad_input() {
                let a = $dq::IDENTITY;
                assert!(a.try_sclerp(a, $t::NAN).is_none());
                assert!(a.try_sclerp($dq::ZERO, 0.5).is_none());
                assert!(a
                    .try_sclerp(a, 0.5)
                    .unwrap()
                    .abs_diff_eq($dq::IDENTITY, EPS));
                // ScLERP between equal poses is that pose, not NaN.
                let b = $dq::from_rotation_translation(
                    $quat::from_rotation_x(1.0),
                    $vec::new(1.0, 2.0, 3.0),
                );
                assert!(b.sclerp(b, 0.3).abs_diff_eq(b, EPS * 10.0));
            }
        }
    };
}

contract_tests!(
    f32_contract,
    f32,
    DualQuat,
    Quat,
    Vec3,
    Line,
    Screw,
    Mat4,
    1e-6
);
contract_tests!(
    f64_contract,
    f64,
    DDualQuat,
    DQuat,
    DVec3,
    DLine,
    DScrew,
    DMat4,
    1e-13
);

/// DESIGN's accuracy budget: the f32 point and vector transforms compute in f32 and stay within
/// `4 ε · max(1, |p|, |t|)` (ε = `f32::EPSILON`) of an f64 computation of the same f32 input:
/// here the sandwich `r p r* + 2 d r*` with f64 quaternion products (glam's `DQuat * DQuat`,
/// not the crate), per component, on random isometries with translations up to 1e3 and points
/// up to 1e4, and the same through the `Vec3A` forms.
#[test]
fn f32_transforms_are_within_the_scaled_budget_against_f64() {
    let mut s = 0x1234_5678_9abc_def0u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let budget = 4.0 * f32::EPSILON as f64;
    let mut worst = 0.0f64;
    for i in 0..50_000 {
        let axis = DVec3::new(next(), next(), next()).normalize_or(DVec3::X);
        // Every 16th angle next to 0 or π, the rest anywhere in (-3.2, 3.2).
        let angle = match i % 16 {
            0 => next() * 1e-6,
            1 => core::f64::consts::PI - next().abs() * 1e-6,
            _ => next() * 3.2,
        };
        let r = DQuat::from_axis_angle(axis, angle).as_quat();
        let mag = [1e-2, 1.0, 1e2, 1e3][i % 4];
        let t = Vec3::new(next() as f32, next() as f32, next() as f32) * mag;
        let p = Vec3::new(next() as f32, next() as f32, next() as f32) * [1.0, 1e2, 1e4][i % 3];
        let q = DualQuat::from_rotation_translation(r, t);
        let (rr, dd) = (q.real.as_dquat(), q.dual.as_dquat());
        let quat = |v: DVec3| DQuat::from_xyzw(v.x, v.y, v.z, 0.0);
        let xyz = |q: DQuat| DVec3::new(q.x, q.y, q.z);
        let t64 = xyz(dd * rr.conjugate() * 2.0);
        let p64 = p.as_dvec3();
        let rot = xyz(rr * quat(p64) * rr.conjugate());
        let back = xyz(rr.conjugate() * quat(p64 - t64) * rr);
        let back_v = xyz(rr.conjugate() * quat(p64) * rr);
        let scale = 1f64.max(p64.length()).max(t64.length());
        let cases = [
            ("transform_point3", q.transform_point3(p), rot + t64),
            ("transform_vector3", q.transform_vector3(p), rot),
            (
                "inverse_transform_point3",
                q.inverse_transform_point3(p),
                back,
            ),
            (
                "inverse_transform_vector3",
                q.inverse_transform_vector3(p),
                back_v,
            ),
            (
                "transform_point3a",
                q.transform_point3a(p.into()).into(),
                rot + t64,
            ),
            (
                "transform_vector3a",
                q.transform_vector3a(p.into()).into(),
                rot,
            ),
            (
                "inverse_transform_point3a",
                q.inverse_transform_point3a(p.into()).into(),
                back,
            ),
            (
                "inverse_transform_vector3a",
                q.inverse_transform_vector3a(p.into()).into(),
                back_v,
            ),
        ];
        for (what, got, exact) in cases {
            let err = (got.as_dvec3() - exact).abs().max_element() / scale;
            assert!(
                err <= budget,
                "{what}: {got} vs f64 {exact}: {:.2} ε scaled (q = {q}, p = {p})",
                err / f32::EPSILON as f64
            );
            worst = worst.max(err);
        }
    }
    // The budget is not vacuous: f32 rounding does show (a computation in f64 rounded once
    // would stay near ½ ε).
    assert!(worst > 0.5 * f32::EPSILON as f64, "worst {worst:e}");
}
