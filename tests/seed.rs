//! The worked values of the source document, each asserted against the number the source
//! prints (to the 3 decimals it shows) or, where the source leaves a value blank, against the
//! closed form computed here by hand.
//!
//! Section 1: d1 = dual(π/3, 2), d2 = dual(π/7, 5).
//! Section 5, cases 1-4: Q = (R, ½ d R) (`dualquat_spatial`), p = the dual vector
//! (10, 0, 0) + ε 0, P = Q p Q* (`dualquat_transform`), R = `dualquat_getRad(P)`.

use dualquat::{DDualQuat, DDualVec3, DLine, Dual, DualQuat, DualVec3, Line, QuatExt};
use glam::{DQuat, DVec3, Quat, Vec3};

/// The source prints 3 decimals: a printed value v stands for the interval v ± 0.0005.
fn near3(got: f64, printed: f64) -> bool {
    (got - printed).abs() <= 5e-4 + 1e-9
}

macro_rules! seed_tests {
    ($mod:ident, $t:ident, $dq:ident, $quat:ident, $vec:ident, $dvec:ident, $line:ident) => {
        mod $mod {
            use super::*;
            use core::$t::consts::PI;

            fn d1() -> Dual<$t> {
                Dual::new(PI / 3.0, 2.0)
            }
            fn d2() -> Dual<$t> {
                Dual::new(PI / 7.0, 5.0)
            }
            #[track_caller]
            fn check(got: Dual<$t>, real: f64, dual: f64) {
                assert!(
                    near3(got.real as f64, real) && near3(got.dual as f64, dual),
                    "got ({}, {}), the source prints ({real}, {dual})",
                    got.real,
                    got.dual
                );
            }

            #[test]
            fn section_1_2_addition() {
                check(d1() + d2(), 1.496, 7.0);
                assert_eq!(d1() + d2(), d2() + d1());
            }

            #[test]
            fn section_1_3_multiplication() {
                check(d1() * d2(), 0.47, 6.134);
                assert_eq!(d1() * d2(), d2() * d1());
            }

            #[test]
            fn section_1_4_division() {
                check(d1() / d2(), 2.333, -21.539);
            }

            #[test]
            fn section_1_5_reciprocal() {
                check(d1().recip(), 0.955, -1.824);
            }

            #[test]
            fn section_1_6_power() {
                check(d1().powi(3), 1.148, 6.58);
                check(d1().powf(3.0), 1.148, 6.58);
            }

            #[test]
            fn section_1_6_sqrt() {
                // The source leaves dual_sqrt(d1) blank; by hand: √(π/3) = 1.0233267,
                // 2 / (2 √(π/3)) = 0.9772050.
                let s = d1().sqrt();
                assert!((s.real as f64 - 1.0233267079).abs() < 1e-6);
                assert!((s.dual as f64 - 0.9772050238).abs() < 1e-6);
            }

            #[test]
            fn section_1_7_functions() {
                check(d1().sin(), 0.866, 1.0);
                check(d1().cos(), 0.5, -1.732);
                // cot(π/3) = 1/√3 = 0.57735, dual part −2 / sin²(π/3) = −8/3.
                let c = d1().cot();
                assert!((c.real as f64 - 0.5773502692).abs() < 1e-5);
                assert!((c.dual as f64 + 8.0 / 3.0).abs() < 1e-5);
            }

            /// Q = dualquat_spatial(t, n, d), P = Q p Q*, R = dualquat_getRad(P).
            fn case(deg: $t, d: $vec) -> ($dvec, $vec) {
                let q = $dq::try_spatial(deg.to_radians(), $vec::Z, d).unwrap();
                let p = $dvec::new($vec::new(10.0, 0.0, 0.0), $vec::ZERO);
                let big_p = q.transform_dual_vec(p);
                (big_p, big_p.closest_point_to_origin())
            }

            #[track_caller]
            fn check_vec(got: $vec, want: [f64; 3]) {
                for i in 0..3 {
                    assert!(
                        (got[i] as f64 - want[i]).abs() <= 5e-4,
                        "got {got:?}, the source prints {want:?}"
                    );
                }
            }

            #[test]
            fn section_5_case_1_null_transformation() {
                let (p, r) = case(0.0, $vec::ZERO);
                check_vec(p.real, [10.0, 0.0, 0.0]);
                check_vec(p.dual, [0.0, 0.0, 0.0]);
                check_vec(r, [0.0, 0.0, 0.0]);
            }

            #[test]
            fn section_5_case_2_rotation_45_about_z() {
                let (p, r) = case(45.0, $vec::ZERO);
                check_vec(p.real, [7.071, 7.071, 0.0]);
                check_vec(p.dual, [0.0, 0.0, 0.0]);
                check_vec(r, [0.0, 0.0, 0.0]);
            }

            #[test]
            fn section_5_case_3_translation() {
                let (p, r) = case(0.0, $vec::new(1.0, 2.0, 1.5));
                check_vec(p.real, [10.0, 0.0, 0.0]);
                check_vec(p.dual, [0.0, 15.0, -20.0]);
                check_vec(r, [0.0, 2.0, 1.5]);
            }

            #[test]
            fn section_5_case_4_translation_and_rotation() {
                let (p, r) = case(45.0, $vec::new(1.0, 1.0, 1.0));
                check_vec(p.real, [7.071, 7.071, 0.0]);
                check_vec(p.dual, [-7.071, 7.071, 0.0]);
                check_vec(r, [0.0, 0.0, 1.0]);
            }

            /// The same cases through the unit-direction line type and `transform_line`: the
            /// closest point of the moved line is the source's R.
            #[test]
            fn section_5_cases_as_lines() {
                let cases: [($t, [$t; 3], [f64; 3]); 4] = [
                    (0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
                    (45.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
                    (0.0, [1.0, 2.0, 1.5], [0.0, 2.0, 1.5]),
                    (45.0, [1.0, 1.0, 1.0], [0.0, 0.0, 1.0]),
                ];
                for (deg, d, r) in cases {
                    let q = $dq::from_rotation_translation(
                        $quat::from_rotation_z(deg.to_radians()),
                        $vec::from_array(d),
                    );
                    let l = q.transform_line($line::from_point_direction($vec::ZERO, $vec::X));
                    check_vec(l.closest_point_to_origin(), r);
                }
            }

            /// Section 4.7.8: P = R p R* + T as a point, and the matrix form [R T; 0 1].
            #[test]
            fn section_4_7_8_point_transform_matches_matrix() {
                let q = $dq::try_spatial((45.0 as $t).to_radians(), $vec::Z, $vec::ONE).unwrap();
                let p = q.transform_point3($vec::new(10.0, 0.0, 0.0));
                let h = (50.0 as f64).sqrt();
                check_vec(p, [1.0 + h, 1.0 + h, 1.0]);
                let m = q.to_mat4().transform_point3($vec::new(10.0, 0.0, 0.0));
                check_vec(m, [1.0 + h, 1.0 + h, 1.0]);
            }

            /// Bottema & Roth (p. 522) writes the dual part with the opposite sign; both
            /// forms describe the same motion once read with the matching convention.
            #[test]
            fn bottema_roth_is_the_dual_conjugate() {
                let (angle, axis, d) = (
                    (45.0 as $t).to_radians(),
                    $vec::new(1.0, 2.0, 2.0),
                    $vec::new(1.0, 1.0, 1.0),
                );
                let ours = $dq::try_spatial(angle, axis, d).unwrap();
                let br = $dq::try_spatial_bottema_roth(angle, axis, d).unwrap();
                assert!(br.abs_diff_eq(ours.to_bottema_roth(), 1e-6));
                let back = $dq::from_bottema_roth(br);
                let p = $vec::new(3.0, -1.0, 2.0);
                assert!(back
                    .transform_point3(p)
                    .abs_diff_eq(ours.transform_point3(p), 1e-5));
            }

            /// Section 3.2: the rotation quaternion {cos(θ/2), sin(θ/2) s}; `quat_rot`
            /// normalises its axis.
            #[test]
            fn section_3_quat_rot_normalises() {
                let q = $quat::try_from_axis_angle($vec::new(0.0, 0.0, 5.0), PI / 2.0).unwrap();
                let h = (0.5 as $t).sqrt();
                let [w, x, y, z] = q.to_wxyz();
                assert!((w - h).abs() < 1e-6 && x == 0.0 && y == 0.0 && (z - h).abs() < 1e-6);
                assert!($quat::try_from_axis_angle($vec::ZERO, 1.0).is_none());
            }
        }
    };
}

seed_tests!(f32_seed, f32, DualQuat, Quat, Vec3, DualVec3, Line);
seed_tests!(f64_seed, f64, DDualQuat, DQuat, DVec3, DDualVec3, DLine);
