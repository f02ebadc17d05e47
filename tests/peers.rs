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

/// f32 to nalgebra's f32 types (and the point's transforms of f64 nalgebra of the same
/// input, which bound both): the f32 algebra computes in f32, within DESIGN's
/// `4 ε · max(1, |p|, |t|)` of the f64 result; nalgebra's f32 result is within its own few ε.
/// Random isometries and the degenerate angles 0, 1e-7, π − 1e-7 and π.
#[test]
fn f32_transforms_match_nalgebra_f32_and_f64() {
    let mut rng = Rng(6);
    let budget = 4.0 * f32::EPSILON as f64;
    for i in 0..2000 {
        let (mut r, t) = rng.isometry();
        if i % 5 < 4 {
            let axis = rng.unit_vec();
            let pi = core::f64::consts::PI;
            r = DQuat::from_axis_angle(axis, [0.0, 1e-7, pi - 1e-7, pi][i % 5]);
        }
        let (r32, t32) = (r.as_quat(), t.as_vec3());
        let q = DualQuat::from_rotation_translation(r32, t32);
        let na32 = na::UnitDualQuaternion::<f32>::from_parts(
            na::Translation3::new(t32.x, t32.y, t32.z),
            na::UnitQuaternion::new_unchecked(na::Quaternion::new(r32.w, r32.x, r32.y, r32.z)),
        );
        // nalgebra in f64 on the same f32 input: the reference.
        let (rr, tt) = (r32.as_dquat(), q.translation().as_dvec3());
        let na64 = to_na(rr, tt);
        let p = glam::Vec3::new(
            rng.range(-100.0, 100.0) as f32,
            rng.range(-100.0, 100.0) as f32,
            rng.range(-100.0, 100.0) as f32,
        );
        let p64 = na::Point3::new(p.x as f64, p.y as f64, p.z as f64);
        let p32 = na::Point3::new(p.x, p.y, p.z);
        let scale = 1f64.max(p.length() as f64).max(t.length());
        let near = |got: glam::Vec3, want: na::Vector3<f64>, what: &str| {
            let e = (got.as_dvec3() - DVec3::new(want.x, want.y, want.z))
                .abs()
                .max_element();
            assert!(
                e <= budget * scale,
                "{what}: {got} vs nalgebra f64 {want}: {e:e}"
            );
        };
        near(
            q.transform_point3(p),
            (na64 * p64).coords,
            "transform_point3",
        );
        near(
            q.transform_vector3(p),
            na64 * p64.coords,
            "transform_vector3",
        );
        near(
            q.inverse_transform_point3(p),
            na64.inverse_transform_point(&p64).coords,
            "inverse_transform_point3",
        );
        // And within a few ε of nalgebra's own f32 result.
        let w = na32 * p32;
        let got = q.transform_point3(p);
        let e = (got - glam::Vec3::new(w.x, w.y, w.z)).abs().max_element() as f64;
        assert!(e <= 2.0 * budget * scale, "vs nalgebra f32: {got} vs {w}");
    }
}

/// The polar (nearest) rotation of a sheared or non-uniformly scaled matrix against
/// nalgebra's `UnitQuaternion::from_matrix` (Müller et al.'s iteration for the rotation part),
/// and a uniformly scaled one against the rotation it was built from.
#[test]
fn from_mat4_rotation_matches_nalgebra_from_matrix() {
    let mut rng = Rng(7);
    for i in 0..500 {
        let (r, t) = rng.isometry();
        let k = rng.range(-0.4, 0.4);
        let mut m3 = glam::DMat3::from_quat(r);
        match i % 3 {
            0 => m3 *= glam::DMat3::from_diagonal(DVec3::new(1.0 + k, 1.0, 1.0 - k * 0.5)),
            1 => m3.x_axis += m3.y_axis * k,
            _ => m3 *= 1.0 + k.abs() * 5.0,
        }
        let m = glam::DMat4::from_cols(
            m3.x_axis.extend(0.0),
            m3.y_axis.extend(0.0),
            m3.z_axis.extend(0.0),
            t.extend(1.0),
        );
        let nm = na::Matrix3::from_column_slice(&m3.to_cols_array());
        let want =
            na::UnitQuaternion::from_matrix_eps(&nm, 1e-15, 1000, na::UnitQuaternion::identity());
        let got = DDualQuat::from_mat4(m);
        let w = want.quaternion();
        let wq = DQuat::from_xyzw(w.i, w.j, w.k, w.w);
        assert!(
            got.real.abs_diff_eq(wq, 1e-9) || got.real.abs_diff_eq(-wq, 1e-9),
            "case {}: {} vs nalgebra {wq}",
            i % 3,
            got.real
        );
        assert!(got.translation().abs_diff_eq(t, 1e-12));
        if i % 3 == 2 {
            assert!(got.real.abs_diff_eq(r, 1e-12) || got.real.abs_diff_eq(-r, 1e-12));
        }
    }
}

/// ScLERP and powf in f32 against nalgebra's `sclerp` in f64 on the same f32 inputs (powf as
/// the ScLERP from the identity), on random isometries away from nalgebra's refusal (real
/// parts ~90° apart). (nalgebra's own f32 ScLERP is not the reference: its `2 acos(w)` loses
/// most digits at small angles, where ours evaluates series.)
#[test]
fn f32_sclerp_and_powf_match_nalgebra() {
    let mut rng = Rng(8);
    let mut compared = 0;
    while compared < 500 {
        let (ra, ta) = rng.isometry();
        let (rb, tb) = rng.isometry();
        if ra.dot(rb).abs() < 0.05 {
            continue;
        }
        let t = rng.range(-0.5, 1.5) as f32;
        let a = DualQuat::from_rotation_translation(ra.as_quat(), ta.as_vec3());
        let b = DualQuat::from_rotation_translation(rb.as_quat(), tb.as_vec3());
        let na64 = |q: DualQuat| {
            let q = q.as_ddualquat();
            na::UnitDualQuaternion::new_normalize(na::DualQuaternion::from_real_and_dual(
                na::Quaternion::new(q.real.w, q.real.x, q.real.y, q.real.z),
                na::Quaternion::new(q.dual.w, q.dual.x, q.dual.y, q.dual.z),
            ))
        };
        // f32 against f64: a few ε of the translation's size per component (observed
        // 1.7 ε (1 + |t|) at worst over these inputs).
        let tol = 8.0 * f32::EPSILON * (1.0 + ta.length().max(tb.length())) as f32;
        let want = from_na(&na64(a).sclerp(&na64(b), f64::from(t))).as_dualquat();
        let got = a.sclerp(b, t);
        assert!(
            got.same_motion(want, tol),
            "sclerp t = {t}: {got} vs nalgebra {want}"
        );
        // nalgebra takes the shortest path from the identity: compare with ±a's power.
        let want = from_na(&na::UnitDualQuaternion::identity().sclerp(&na64(a), f64::from(t)))
            .as_dualquat();
        let got = if a.real.w < 0.0 {
            (-a).powf(t)
        } else {
            a.powf(t)
        };
        assert!(
            got.same_motion(want, tol),
            "powf t = {t}: {got} vs nalgebra {want}"
        );
        compared += 1;
    }
    // The degenerate ends nalgebra computes: angle 0 (its translation-only path) and 3.0
    // (nalgebra refuses closer to π, where w → 0). (Tiny non-zero angles and π are checked
    // against the f64 closed forms in algebra_props.rs: nalgebra's acos loses digits there.)
    for angle in [0.0, 3.0] {
        for _ in 0..50 {
            let (_, t) = rng.isometry();
            let axis = rng.unit_vec();
            let q64 = DDualQuat::from_rotation_translation(DQuat::from_axis_angle(axis, angle), t);
            let q = q64.as_dualquat();
            let tau = rng.range(-1.5, 1.5);
            let qq = q.as_ddualquat();
            let want = from_na(
                &na::UnitDualQuaternion::identity()
                    .sclerp(&to_na(qq.real.normalize(), qq.translation()), tau),
            )
            .as_dualquat();
            let got = q.powf(tau as f32);
            let tol = 8.0 * f32::EPSILON * (1.0 + t.length()) as f32;
            assert!(
                got.same_motion(want, tol),
                "angle {angle} τ {tau}: {got} vs nalgebra {want}"
            );
            let got = DualQuat::IDENTITY.sclerp(q, tau as f32);
            assert!(
                got.same_motion(want, tol),
                "sclerp, angle {angle} τ {tau}: {got} vs {want}"
            );
        }
    }
}
