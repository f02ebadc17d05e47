//! The optional ecosystem traits: `approx`, `serde` and `mint` (each module runs when its
//! feature is on; CI runs `cargo test --features approx,serde,mint --lib --tests`). Expected
//! values are written here: JSON field names from the type definitions, component values from
//! the constructors' inputs.

#[cfg(feature = "approx")]
mod approx_traits {
    use approx::{assert_abs_diff_eq, assert_relative_eq, assert_ulps_eq, RelativeEq, UlpsEq};
    use dualquat::{
        DDualQuat, DDualVec3, DLine, DScrew, DTwist, DWrench, Dual, DualQuat, DualVec3, Line,
        Screw, Twist, Wrench,
    };
    use glam::{DQuat, DVec3, Quat, Vec3};

    /// `a` against itself, against `a` nudged by `nudge` in one component (within a loose
    /// tolerance, outside a tight one) and a relative/ulps check, for any approx type.
    fn check<T>(a: T, nudged: T, loose: T::Epsilon, tight: T::Epsilon)
    where
        T: RelativeEq + UlpsEq + core::fmt::Debug,
        T::Epsilon: Copy,
    {
        assert!(a.abs_diff_eq(&a, T::default_epsilon()));
        assert!(
            a.abs_diff_eq(&nudged, loose),
            "{a:?} vs {nudged:?} within the loose tolerance"
        );
        assert!(
            !a.abs_diff_eq(&nudged, tight),
            "{a:?} vs {nudged:?} outside the tight one"
        );
        assert!(a.relative_eq(&a, T::default_epsilon(), T::default_max_relative()));
        assert!(!a.relative_eq(&nudged, tight, tight));
        assert!(a.ulps_eq(&a, T::default_epsilon(), T::default_max_ulps()));
        assert!(!a.ulps_eq(&nudged, tight, 4));
    }

    #[test]
    fn every_algebra_type_f64() {
        let q = DDualQuat::from_rotation_translation(DQuat::from_rotation_x(0.3), DVec3::ONE);
        let mut q2 = q;
        q2.dual.z += 1e-6;
        check(q, q2, 1e-5, 1e-8);
        check(
            Dual::new(1.0f64, 2.0),
            Dual::new(1.0, 2.0 + 1e-6),
            1e-5,
            1e-8,
        );
        let v = DDualVec3::new(DVec3::X, DVec3::Y);
        check(
            v,
            DDualVec3::new(DVec3::X, DVec3::new(0.0, 1.0 + 1e-6, 0.0)),
            1e-5,
            1e-8,
        );
        let l = DLine::from_point_direction(DVec3::Y, DVec3::X);
        let l2 = DLine::from_point_direction(DVec3::new(0.0, 1.0 + 1e-6, 0.0), DVec3::X);
        check(l, l2, 1e-5, 1e-8);
        let s = DScrew::new(l, Dual::new(1.0, 2.0));
        check(s, DScrew::new(l, Dual::new(1.0 + 1e-6, 2.0)), 1e-5, 1e-8);
        let t = DTwist::new(DVec3::Z, DVec3::X);
        check(
            t,
            DTwist::new(DVec3::Z, DVec3::new(1.0 + 1e-6, 0.0, 0.0)),
            1e-5,
            1e-8,
        );
        let w = DWrench::new(DVec3::Z, DVec3::X);
        check(
            w,
            DWrench::new(DVec3::new(0.0, 0.0, 1.0 + 1e-6), DVec3::X),
            1e-5,
            1e-8,
        );
        // The macros work on them.
        assert_abs_diff_eq!(q * q.inverse(), DDualQuat::IDENTITY, epsilon = 1e-12);
        assert_relative_eq!(q.ln().exp(), q, epsilon = 1e-12);
        assert_ulps_eq!(q, q);
    }

    #[test]
    fn every_algebra_type_f32() {
        let q = DualQuat::from_rotation_translation(Quat::from_rotation_x(0.3), Vec3::ONE);
        let mut q2 = q;
        q2.real.w += 1e-3;
        check(q, q2, 1e-2, 1e-5);
        check(Dual::new(1.0f32, 2.0), Dual::new(1.001, 2.0), 1e-2, 1e-5);
        check(
            DualVec3::new(Vec3::X, Vec3::Y),
            DualVec3::new(Vec3::X * 1.001, Vec3::Y),
            1e-2,
            1e-5,
        );
        let l = Line::from_point_direction(Vec3::Y, Vec3::X);
        check(
            l,
            Line::from_point_direction(Vec3::Y * 1.001, Vec3::X),
            1e-2,
            1e-5,
        );
        let s = Screw::new(l, Dual::new(1.0, 2.0));
        check(s, Screw::new(l, Dual::new(1.0, 2.001)), 1e-2, 1e-5);
        check(
            Twist::new(Vec3::Z, Vec3::X),
            Twist::new(Vec3::Z, Vec3::X * 1.001),
            1e-2,
            1e-5,
        );
        check(
            Wrench::new(Vec3::Z, Vec3::X),
            Wrench::new(Vec3::Z * 1.001, Vec3::X),
            1e-2,
            1e-5,
        );
        assert_relative_eq!(q * q.conjugate(), DualQuat::IDENTITY, epsilon = 1e-6);
    }
}

#[cfg(feature = "serde")]
mod serde_traits {
    use dualquat::{DDualQuat, DLine, DScrew, DTwist, DWrench, Dual, DualQuat, DualVec3, Line};
    use glam::{DQuat, DVec3, Quat, Vec3};

    fn round_trip<T>(x: &T) -> String
    where
        T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + core::fmt::Debug,
    {
        let json = serde_json::to_string(x).unwrap();
        let back: T = serde_json::from_str(&json).unwrap();
        assert_eq!(&back, x, "{json}");
        json
    }

    #[test]
    fn field_names_as_they_are() {
        let q = DDualQuat::from_wxyz([1.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.5]);
        // glam writes a quaternion as [x, y, z, w].
        assert_eq!(
            round_trip(&q),
            r#"{"real":[0.0,0.0,0.0,1.0],"dual":[0.5,1.0,1.5,0.0]}"#
        );
        assert_eq!(
            round_trip(&Dual::new(1.5f64, -2.0)),
            r#"{"real":1.5,"dual":-2.0}"#
        );
        let l = DLine::from_point_direction(DVec3::Y, DVec3::X);
        assert_eq!(
            round_trip(&l),
            r#"{"direction":[1.0,0.0,0.0],"moment":[0.0,0.0,-1.0]}"#
        );
        let s = DScrew::new(l, Dual::new(0.5, 2.0));
        assert_eq!(
            round_trip(&s),
            r#"{"axis":{"direction":[1.0,0.0,0.0],"moment":[0.0,0.0,-1.0]},"angle":{"real":0.5,"dual":2.0}}"#
        );
        let t = DTwist::new(DVec3::Z, DVec3::X);
        assert_eq!(
            round_trip(&t),
            r#"{"angular":[0.0,0.0,1.0],"linear":[1.0,0.0,0.0]}"#
        );
        let w = DWrench::new(DVec3::Z, DVec3::X);
        assert_eq!(
            round_trip(&w),
            r#"{"moment":[0.0,0.0,1.0],"force":[1.0,0.0,0.0]}"#
        );
        round_trip(&DualQuat::from_rotation_translation(
            Quat::from_rotation_y(0.2),
            Vec3::ONE,
        ));
        round_trip(&DualVec3::new(Vec3::X, Vec3::Z));
        let _ = DQuat::IDENTITY;
    }

    #[test]
    fn a_line_is_checked_on_the_way_in() {
        // A non-unit direction is divided out (from_plucker), as the type requires ...
        let l: Line =
            serde_json::from_str(r#"{"direction":[0.0,0.0,2.0],"moment":[4.0,0.0,0.0]}"#).unwrap();
        assert_eq!(l.direction(), Vec3::Z);
        assert_eq!(l.moment(), Vec3::new(2.0, 0.0, 0.0));
        // ... and a zero direction is an error, not a NaN line.
        let e =
            serde_json::from_str::<Line>(r#"{"direction":[0.0,0.0,0.0],"moment":[1.0,0.0,0.0]}"#);
        assert!(e.unwrap_err().to_string().contains("non-zero"));
    }
}

#[cfg(feature = "mint")]
mod mint_traits {
    use dualquat::{DDualQuat, DTwist, DualQuat, DualVec3};
    use glam::{DQuat, DVec3, Quat, Vec3};

    #[test]
    fn rotation_translation_pairs() {
        let r = mint::Quaternion {
            v: mint::Vector3 {
                x: 0.0,
                y: 0.0,
                z: 1.0,
            },
            s: 0.0,
        };
        let t = mint::Vector3 {
            x: 1.0f32,
            y: 2.0,
            z: 3.0,
        };
        let q = DualQuat::from((r, t));
        assert_eq!(q.rotation(), Quat::from_xyzw(0.0, 0.0, 1.0, 0.0));
        assert_eq!(q.translation(), Vec3::new(1.0, 2.0, 3.0));
        let (r2, t2): (mint::Quaternion<f32>, mint::Vector3<f32>) = q.into();
        assert_eq!((r2.s, r2.v.z, t2.x, t2.y, t2.z), (0.0, 1.0, 1.0, 2.0, 3.0));
        let d = DDualQuat::from_rotation_translation(DQuat::from_rotation_x(0.5), DVec3::ONE);
        let pair: (mint::Quaternion<f64>, mint::Vector3<f64>) = d.into();
        assert!(DDualQuat::from(pair).abs_diff_eq(d, 1e-15));
        let x = DTwist::new(DVec3::Z, DVec3::X);
        let p: (mint::Vector3<f64>, mint::Vector3<f64>) = x.into();
        assert_eq!((p.0.z, p.1.x), (1.0, 1.0));
        assert_eq!(DTwist::from(p), x);
        let v = DualVec3::new(Vec3::X, Vec3::Y);
        let p: (mint::Vector3<f32>, mint::Vector3<f32>) = v.into();
        assert_eq!(DualVec3::from(p), v);
    }
}
