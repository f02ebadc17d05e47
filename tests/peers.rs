//! The algebra against a peer library: nalgebra's `UnitDualQuaternion` and `Isometry3`, which
//! use the same convention for the dual part (`½ t r`) and the same shortest-path ScLERP.
//! nalgebra computes every expected value here; the inputs are seeded random isometries.

use dualquat::{DDualQuat, DualQuat};
use glam::{DQuat, DVec3};
use nalgebra as na;

mod rng;
use rng::Rng;

impl Rng {
    fn unit_vec(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if let Some(n) = v.try_normalize() {
                if v.length() <= 1.0 {
                    return n;
                }
            }
        }
    }
    /// A random isometry: rotation about a random axis by an angle in (-π, π], translation
    /// in ±50.
    fn isometry(&mut self) -> (DQuat, DVec3) {
        let axis = self.unit_vec();
        let angle = self.range(-core::f64::consts::PI, core::f64::consts::PI);
        let t = DVec3::new(
            self.range(-50.0, 50.0),
            self.range(-50.0, 50.0),
            self.range(-50.0, 50.0),
        );
        (DQuat::from_axis_angle(axis, angle), t)
    }
}

fn to_na(r: DQuat, t: DVec3) -> na::UnitDualQuaternion<f64> {
    let q = na::UnitQuaternion::from_quaternion(na::Quaternion::new(r.w, r.x, r.y, r.z));
    na::UnitDualQuaternion::from_parts(na::Translation3::new(t.x, t.y, t.z), q)
}

fn from_na(q: &na::UnitDualQuaternion<f64>) -> DDualQuat {
    let d = q.dual_quaternion();
    let (r, e) = (d.real.coords, d.dual.coords); // (i, j, k, w)
    DDualQuat::from_real_dual(
        DQuat::from_xyzw(r[0], r[1], r[2], r[3]),
        DQuat::from_xyzw(e[0], e[1], e[2], e[3]),
    )
}

#[test]
fn construction_matches_nalgebra() {
    let mut rng = Rng(1);
    for _ in 0..500 {
        let (r, t) = rng.isometry();
        let ours = DDualQuat::from_rotation_translation(r, t);
        assert!(
            ours.abs_diff_eq(from_na(&to_na(r, t)), 1e-12),
            "{ours} vs nalgebra"
        );
    }
}

#[test]
fn product_inverse_and_points_match_nalgebra() {
    let mut rng = Rng(2);
    for _ in 0..500 {
        let (ra, ta) = rng.isometry();
        let (rb, tb) = rng.isometry();
        let (a, b) = (
            DDualQuat::from_rotation_translation(ra, ta),
            DDualQuat::from_rotation_translation(rb, tb),
        );
        let (na_a, na_b) = (to_na(ra, ta), to_na(rb, tb));
        assert!((a * b).abs_diff_eq(from_na(&(na_a * na_b)), 1e-10));
        assert!(a.inverse().abs_diff_eq(from_na(&na_a.inverse()), 1e-10));
        let p = DVec3::new(
            rng.range(-100.0, 100.0),
            rng.range(-100.0, 100.0),
            rng.range(-100.0, 100.0),
        );
        let want = na_a.to_isometry() * na::Point3::new(p.x, p.y, p.z);
        let got = a.transform_point3(p);
        assert!(
            got.abs_diff_eq(DVec3::new(want.x, want.y, want.z), 1e-10),
            "{got} vs {want}"
        );
        let back = a.inverse_transform_point3(got);
        assert!(back.abs_diff_eq(p, 1e-10));
    }
}

#[test]
fn f32_point_transform_matches_nalgebra_f32() {
    let mut rng = Rng(3);
    for _ in 0..500 {
        let (r, t) = rng.isometry();
        let q = DualQuat::from_rotation_translation(r.as_quat(), t.as_vec3());
        let iso = na::Isometry3::<f32>::from_parts(
            na::Translation3::new(t.x as f32, t.y as f32, t.z as f32),
            na::UnitQuaternion::from_quaternion(na::Quaternion::new(
                r.w as f32, r.x as f32, r.y as f32, r.z as f32,
            )),
        );
        let p = glam::Vec3::new(
            rng.range(-100.0, 100.0) as f32,
            rng.range(-100.0, 100.0) as f32,
            rng.range(-100.0, 100.0) as f32,
        );
        let want = iso * na::Point3::new(p.x, p.y, p.z);
        let got = q.transform_point3(p);
        // Both are f32 computations of a 150-unit result: a few ulps of 150.
        assert!(
            got.abs_diff_eq(glam::Vec3::new(want.x, want.y, want.z), 1e-4),
            "{got} vs {want}"
        );
    }
}

#[test]
fn sclerp_matches_nalgebra() {
    let mut rng = Rng(4);
    let mut compared = 0;
    while compared < 300 {
        let (ra, ta) = rng.isometry();
        let (rb, tb) = rng.isometry();
        // nalgebra refuses (None) when the real parts are nearly orthogonal.
        if ra.dot(rb).abs() < 0.05 {
            continue;
        }
        let t = rng.range(-0.5, 1.5);
        let a = DDualQuat::from_rotation_translation(ra, ta);
        let b = DDualQuat::from_rotation_translation(rb, tb);
        let want = from_na(&to_na(ra, ta).sclerp(&to_na(rb, tb), t));
        let got = a.sclerp(b, t);
        assert!(
            got.same_motion(want, 1e-9),
            "t = {t}: {got} vs nalgebra {want}"
        );
        compared += 1;
    }
}

#[test]
fn nlerp_matches_nalgebra_direction() {
    // nalgebra's nlerp divides by |r| only; ours by the dual norm. The real parts (rotations)
    // must agree, and ours must be normalised in DESIGN's stronger sense.
    let mut rng = Rng(5);
    for _ in 0..300 {
        let (ra, ta) = rng.isometry();
        let (rb, tb) = rng.isometry();
        // nalgebra's nlerp takes no shortest path; compare where both agree on the hemisphere.
        if ra.dot(rb) < 0.0 {
            continue;
        }
        let t = rng.range(0.0, 1.0);
        let got = DDualQuat::from_rotation_translation(ra, ta)
            .nlerp(DDualQuat::from_rotation_translation(rb, tb), t);
        let want = from_na(&to_na(ra, ta).nlerp(&to_na(rb, tb), t));
        assert!(got.real.abs_diff_eq(want.real, 1e-12) || got.real.abs_diff_eq(-want.real, 1e-12));
        assert!(got.is_normalized() && got.real.dot(got.dual).abs() < 1e-12);
    }
}
