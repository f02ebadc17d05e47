//! Skinning: every fast path against the reference and against an f64 computation
//! written here, the properties of LBS and DQS, the twisted cylinder, the glTF assets, and
//! bad input.

#![allow(clippy::needless_range_loop)] // index loops over parallel arrays read best in tests

mod rng;

#[cfg(feature = "gltf")]
use dualquat::skinning::gltf::Model;
use dualquat::skinning::{
    demo, validate, DqPalette, IndexFormat, MatrixPalette, Skin, VertexLayout, WeightFormat,
};
use dualquat::{Backend, DualQuat, Engine, Error, Points};
use glam::{Affine3A, DMat3, DQuat, DVec3, Mat3, Quat, Vec3};
use rng::Rng;

const LENGTHS: [usize; 7] = [0, 1, 15, 16, 17, 1000, 4097];

impl Rng {
    fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
    fn rotation(&mut self) -> Quat {
        let axis = self.unit();
        Quat::from_axis_angle(axis.as_vec3(), self.range(-3.1, 3.1) as f32)
    }
    fn vec3(&mut self, r: f64) -> Vec3 {
        Vec3::new(
            self.range(-r, r) as f32,
            self.range(-r, r) as f32,
            self.range(-r, r) as f32,
        )
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// 64 random rigid joints as matrices.
fn rigid_palette(rng: &mut Rng, joints: usize) -> Vec<Affine3A> {
    (0..joints)
        .map(|_| Affine3A::from_rotation_translation(rng.rotation(), rng.vec3(2.0)))
        .collect()
}

/// `joints` rigid joints within 0.6 rad of one random rotation, as matrices and as dual
/// quaternions of random sign: a palette [`DqPalette::is_coherent`] holds for (every pair
/// of joints in one hemisphere once each is taken with its canonical sign).
fn coherent_palette(rng: &mut Rng, joints: usize) -> (Vec<Affine3A>, DqPalette) {
    let base = rng.rotation();
    let mats: Vec<Affine3A> = (0..joints)
        .map(|_| {
            let axis = rng.unit().as_vec3();
            let q = base * Quat::from_axis_angle(axis, rng.range(-0.6, 0.6) as f32);
            Affine3A::from_rotation_translation(q, rng.vec3(2.0))
        })
        .collect();
    let dqs: Vec<DualQuat> = mats
        .iter()
        .map(|m| {
            let (_, r, t) = m.to_scale_rotation_translation();
            let d = DualQuat::from_rotation_translation(r, t);
            if rng.below(2) == 0 {
                d
            } else {
                -d
            }
        })
        .collect();
    let dp = DqPalette::from_dual_quats(&dqs).unwrap();
    assert!(dp.is_coherent());
    (mats, dp)
}

/// Every kernel: palettes of random rotations (not coherent: DQS aligns signs per vertex)
/// and coherent ones (DQS blends as stored), of 12, 30 and 64 joints (AVX-512 permutes one,
/// two or four vectors a field) and of 100 (past the register lookup: rows and transposes,
/// as on every other backend). LBS runs on all of them.
fn palettes(rng: &mut Rng) -> Vec<(Vec<Affine3A>, DqPalette)> {
    let mut out = Vec::new();
    for (joints, coherent) in [
        (64, false),
        (64, true),
        (12, false),
        (30, true),
        (100, false),
        (100, true),
    ] {
        if coherent {
            out.push(coherent_palette(rng, joints));
        } else {
            let mats = rigid_palette(rng, joints);
            let dp = DqPalette::from_affines(&mats).unwrap();
            assert!(!dp.is_coherent());
            out.push((mats, dp));
        }
    }
    out
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum WKind {
    F32,
    U8,
    U16,
}

struct Mesh {
    pos: Vec<Vec3>,
    nrm: Vec<Vec3>,
    joints: Vec<[u16; 4]>,
    /// The weights as the skin will read them (after quantisation).
    w: Vec<[f32; 4]>,
    skin: Skin,
}

/// A random mesh: `k` influences, joints below `joints`, weights of kind `wk` (some vertices
/// with a zero first weight, so the DQS pivot is not always slot 0).
fn random_mesh(rng: &mut Rng, n: usize, k: usize, joints: usize, u16_idx: bool, wk: WKind) -> Mesh {
    let pos: Vec<Vec3> = (0..n).map(|_| rng.vec3(3.0)).collect();
    let nrm: Vec<Vec3> = (0..n).map(|_| rng.unit().as_vec3()).collect();
    let mut jv = Vec::new();
    let mut raw = Vec::new();
    for i in 0..n {
        let mut j = [0u16; 4];
        let mut w = [0f64; 4];
        for s in 0..k {
            j[s] = rng.below(joints) as u16;
            w[s] = rng.range(0.05, 1.0);
        }
        if k > 1 && i % 3 == 0 {
            w[0] = 0.0;
        }
        let sum: f64 = w.iter().sum();
        jv.push(j);
        raw.push(w.map(|x| x / sum));
    }
    let (w, b) = {
        let b = Skin::builder(&pos).normals(&nrm).influences(k);
        let b = if u16_idx {
            b.joints_u16(&jv)
        } else {
            b.joints_u8(&jv.iter().map(|j| j.map(|c| c as u8)).collect::<Vec<_>>())
        };
        match wk {
            WKind::F32 => {
                let w: Vec<[f32; 4]> = raw.iter().map(|w| w.map(|x| x as f32)).collect();
                (w.clone(), b.weights_f32(&w))
            }
            WKind::U8 => {
                let q: Vec<[u8; 4]> = raw
                    .iter()
                    .map(|w| w.map(|x| (x * 255.0).round() as u8))
                    .collect();
                // keep at least one non-zero weight per vertex
                let q: Vec<[u8; 4]> = q
                    .into_iter()
                    .map(|mut c| {
                        if c[..k].iter().all(|&x| x == 0) {
                            c[k - 1] = 1;
                        }
                        c
                    })
                    .collect();
                let w = q.iter().map(|c| c.map(|x| f32::from(x) / 255.0)).collect();
                (w, b.weights_unorm8(&q))
            }
            WKind::U16 => {
                let q: Vec<[u16; 4]> = raw
                    .iter()
                    .map(|w| w.map(|x| (x * 65535.0).round() as u16))
                    .collect();
                let w = q
                    .iter()
                    .map(|c| c.map(|x| f32::from(x) / 65535.0))
                    .collect();
                (w, b.weights_unorm16(&q))
            }
        }
    };
    let skin = b.build(joints).expect("valid skin");
    Mesh {
        pos,
        nrm,
        joints: jv,
        w,
        skin,
    }
}

fn dmat(m: &Affine3A) -> (DMat3, DVec3) {
    (
        DMat3::from_cols(
            m.matrix3.x_axis.as_dvec3(),
            m.matrix3.y_axis.as_dvec3(),
            m.matrix3.z_axis.as_dvec3(),
        ),
        m.translation.as_dvec3(),
    )
}

/// f64 LBS of vertex `i`: Σ wᵢ (Aᵢ p + tᵢ), normal Σ wᵢ Aᵢ n.
fn lbs64(m: &Mesh, mats: &[Affine3A], i: usize, k: usize) -> (DVec3, DVec3) {
    let (mut p, mut n) = (DVec3::ZERO, DVec3::ZERO);
    for s in 0..k {
        let (a, t) = dmat(&mats[m.joints[i][s] as usize]);
        let w = f64::from(m.w[i][s]);
        p += w * (a * m.pos[i].as_dvec3() + t);
        n += w * (a * m.nrm[i].as_dvec3());
    }
    (p, n)
}

/// f64 DQS of vertex `i` (Kavan's DLB), from the palette's f32 dual quaternions.
fn dqs64(m: &Mesh, pal: &DqPalette, i: usize, k: usize) -> (DVec3, DVec3) {
    let dq = |j: usize| {
        let q = pal.dual_quats()[j];
        (q.real.as_dquat(), q.dual.as_dquat())
    };
    let pivot = (0..k)
        .find(|&s| m.w[i][s] != 0.0)
        .map(|s| dq(m.joints[i][s] as usize).0)
        .unwrap();
    let (mut br, mut bd) = (
        DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
        DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
    );
    for s in 0..k {
        let (r, d) = dq(m.joints[i][s] as usize);
        let w = f64::from(m.w[i][s]) * if r.dot(pivot) < 0.0 { -1.0 } else { 1.0 };
        br += r * w;
        bd += d * w;
    }
    let len = br.length();
    let (r, d) = (br * (1.0 / len), bd * (1.0 / len));
    let t = (d * r.conjugate()) * 2.0;
    let p = r * m.pos[i].as_dvec3() + DVec3::new(t.x, t.y, t.z);
    (p, r * m.nrm[i].as_dvec3())
}

fn check_close(what: &str, got: Vec3, want: DVec3, scale: f64, tol: f64) {
    let e = (got.as_dvec3() - want).abs().max_element();
    assert!(
        e <= tol * scale.max(1.0),
        "{what}: got {got}, want {want}, error {e:e} > {tol:e} x {scale}"
    );
}

fn run_lbs(e: &Engine, skin: &Skin, pal: &MatrixPalette) -> (Points, Points) {
    let (mut p, mut n) = (Points::zeros(skin.len()), Points::zeros(skin.len()));
    e.skin_lbs(skin, pal, &mut p, Some(&mut n)).unwrap();
    (p, n)
}

fn run_dqs(e: &Engine, skin: &Skin, pal: &DqPalette) -> (Points, Points) {
    let (mut p, mut n) = (Points::zeros(skin.len()), Points::zeros(skin.len()));
    e.skin_dqs(skin, pal, &mut p, Some(&mut n)).unwrap();
    (p, n)
}

#[test]
fn every_backend_matches_reference_and_f64() {
    let mut rng = Rng(7);
    for (mats, dp) in palettes(&mut rng) {
        every_backend_matches_reference_and_f64_with(&mut rng, &mats, &dp);
    }
}

fn every_backend_matches_reference_and_f64_with(rng: &mut Rng, mats: &[Affine3A], dp: &DqPalette) {
    let lp = MatrixPalette::from_affines(mats);
    let mut case = 0;
    for &n in &LENGTHS {
        for k in 1..=4 {
            for u16_idx in [false, true] {
                let wk = [WKind::F32, WKind::U8, WKind::U16][case % 3];
                case += 1;
                let m = random_mesh(rng, n, k, mats.len(), u16_idx, wk);
                for b in Backend::available() {
                    let r = validate::skin_lbs(b, &m.skin, &lp).unwrap();
                    assert!(
                        r.max_scaled <= 16.0 * f32::EPSILON,
                        "lbs n={n} k={k} {wk:?}: {r}"
                    );
                    let r = validate::skin_dqs(b, &m.skin, dp).unwrap();
                    assert!(
                        r.max_scaled <= 32.0 * f32::EPSILON,
                        "dqs n={n} k={k} {wk:?}: {r}"
                    );
                    let e = Engine::new().serial().with_backend(b).unwrap();
                    let (p, nn) = run_lbs(&e, &m.skin, &lp);
                    let (q, qn) = run_dqs(&e, &m.skin, dp);
                    for i in 0..n {
                        let sc = f64::from(m.pos[i].length()) + 2.0 * 3f64.sqrt();
                        let (wp, wn) = lbs64(&m, mats, i, k);
                        check_close("lbs p", p.get(i).unwrap(), wp, sc, 1e-6);
                        check_close("lbs n", nn.get(i).unwrap(), wn, 1.0, 1e-6);
                        let (wp, wn) = dqs64(&m, dp, i, k);
                        check_close("dqs p", q.get(i).unwrap(), wp, sc, 2e-6);
                        check_close("dqs n", qn.get(i).unwrap(), wn, 1.0, 2e-6);
                    }
                }
            }
        }
    }
}

#[test]
fn parallel_is_bit_identical_to_serial() {
    let mut rng = Rng(11);
    for (mats, dp) in palettes(&mut rng) {
        let lp = MatrixPalette::from_affines(&mats);
        let m = random_mesh(&mut rng, 40_000 + 13, 4, mats.len(), false, WKind::F32);
        parallel_is_bit_identical_to_serial_with(&m, &lp, &dp);
    }
}

fn parallel_is_bit_identical_to_serial_with(m: &Mesh, lp: &MatrixPalette, dp: &DqPalette) {
    for b in Backend::available() {
        // Threshold 0: every call long enough to split is shared by the team.
        let e = Engine::new()
            .with_backend(b)
            .unwrap()
            .with_parallel_threshold(std::time::Duration::ZERO);
        let (a, an) = run_lbs(&e.serial(), &m.skin, lp);
        let (c, cn) = run_lbs(&e, &m.skin, lp);
        assert_eq!(a.to_vec3s(), c.to_vec3s());
        assert_eq!(an.to_vec3s(), cn.to_vec3s());
        let (a, an) = run_dqs(&e.serial(), &m.skin, dp);
        let (c, cn) = run_dqs(&e, &m.skin, dp);
        assert_eq!(a.to_vec3s(), c.to_vec3s());
        assert_eq!(an.to_vec3s(), cn.to_vec3s());
    }
}

#[test]
fn one_joint_vertex_is_the_joints_rigid_transform() {
    let mut rng = Rng(3);
    let mats = rigid_palette(&mut rng, 8);
    let pos: Vec<Vec3> = (0..37).map(|_| rng.vec3(3.0)).collect();
    let nrm: Vec<Vec3> = (0..37).map(|_| rng.unit().as_vec3()).collect();
    let joints: Vec<[u8; 4]> = (0..37).map(|i| [(i % 8) as u8, 3, 5, 1]).collect();
    let w = vec![[1.0f32, 0.0, 0.0, 0.0]; 37];
    let skin = Skin::builder(&pos)
        .normals(&nrm)
        .joints_u8(&joints)
        .weights_f32(&w)
        .build(8)
        .unwrap();
    let lp = MatrixPalette::from_affines(&mats);
    let dp = DqPalette::from_affines(&mats).unwrap();
    for b in Backend::available() {
        let e = Engine::new().with_backend(b).unwrap();
        let (p, n) = run_lbs(&e, &skin, &lp);
        let (q, qn) = run_dqs(&e, &skin, &dp);
        for i in 0..37 {
            let (a, t) = dmat(&mats[i % 8]);
            let want = a * pos[i].as_dvec3() + t;
            let sc = f64::from(pos[i].length()) + 4.0;
            check_close("lbs", p.get(i).unwrap(), want, sc, 1e-6);
            check_close("dqs", q.get(i).unwrap(), want, sc, 1e-6);
            check_close("lbs n", n.get(i).unwrap(), a * nrm[i].as_dvec3(), 1.0, 1e-6);
            check_close(
                "dqs n",
                qn.get(i).unwrap(),
                a * nrm[i].as_dvec3(),
                1.0,
                1e-6,
            );
        }
    }
}

#[test]
fn all_joints_equal_move_the_mesh_rigidly() {
    let mut rng = Rng(5);
    let one = Affine3A::from_rotation_translation(rng.rotation(), rng.vec3(2.0));
    let mats = vec![one; 16];
    let m = random_mesh(&mut rng, 1000, 4, 16, true, WKind::F32);
    // The weights sum to 1 (up to f32 rounding) and DQS divides it out.
    let (a, t) = dmat(&one);
    for b in Backend::available() {
        let e = Engine::new().with_backend(b).unwrap();
        let (p, _) = run_lbs(&e, &m.skin, &MatrixPalette::from_affines(&mats));
        let (q, _) = run_dqs(&e, &m.skin, &DqPalette::from_affines(&mats).unwrap());
        for i in 0..1000 {
            let ws: f64 = m.w[i].iter().map(|&x| f64::from(x)).sum();
            let want = a * m.pos[i].as_dvec3() + t;
            let sc = f64::from(m.pos[i].length()) + 4.0;
            check_close("lbs", p.get(i).unwrap(), want * ws, sc, 1e-6);
            check_close("dqs", q.get(i).unwrap(), want, sc, 2e-6);
        }
    }
}

#[test]
fn antipodal_influences_are_the_same_motion() {
    let mut rng = Rng(9);
    let q = DualQuat::from_rotation_translation(rng.rotation(), rng.vec3(2.0));
    let r = DualQuat::from_rotation_translation(rng.rotation(), rng.vec3(2.0));
    let same = DqPalette::from_dual_quats(&[q, q, r]).unwrap();
    let anti = DqPalette::from_dual_quats(&[q, -q, -r]).unwrap();
    let pos: Vec<Vec3> = (0..100).map(|_| rng.vec3(3.0)).collect();
    let nrm: Vec<Vec3> = (0..100).map(|_| rng.unit().as_vec3()).collect();
    let w: Vec<[f32; 4]> = (0..100)
        .map(|i| {
            let a = (i as f32 + 1.0) / 101.0;
            [a * 0.5, a * 0.5, 1.0 - a, 0.0]
        })
        .collect();
    let skin = Skin::builder(&pos)
        .normals(&nrm)
        .joints_u8(&vec![[0, 1, 2, 0]; 100])
        .weights_f32(&w)
        .influences(3)
        .build(3)
        .unwrap();
    for b in Backend::available() {
        let e = Engine::new().with_backend(b).unwrap();
        let (a, an) = run_dqs(&e, &skin, &same);
        let (c, cn) = run_dqs(&e, &skin, &anti);
        for i in 0..100 {
            let sc = f64::from(pos[i].length()) + 4.0;
            check_close(
                "p",
                c.get(i).unwrap(),
                a.get(i).unwrap().as_dvec3(),
                sc,
                1e-6,
            );
            check_close(
                "n",
                cn.get(i).unwrap(),
                an.get(i).unwrap().as_dvec3(),
                1.0,
                1e-6,
            );
        }
    }
}

/// Mean distance of each ring's vertices from the ring's centroid, in f64.
fn ring_radii(p: &Points, rings: usize, segs: usize) -> Vec<f64> {
    let v: Vec<DVec3> = p.to_vec3s().iter().map(|x| x.as_dvec3()).collect();
    (0..rings)
        .map(|r| {
            let ring = &v[r * segs..(r + 1) * segs];
            let c = ring.iter().copied().sum::<DVec3>() / segs as f64;
            ring.iter().map(|x| x.distance(c)).sum::<f64>() / segs as f64
        })
        .collect()
}

#[test]
fn twisted_cylinder_dqs_keeps_radius_lbs_does_not() {
    let c = demo::cylinder(61, 48);
    let skin = c.skin().unwrap();
    let mats = demo::cylinder_pose(150.0, 0.0);
    for b in Backend::available() {
        let e = Engine::new().with_backend(b).unwrap();
        let (p, _) = run_dqs(&e, &skin, &DqPalette::from_affines(&mats).unwrap());
        let radii = ring_radii(&p, c.rings, c.segments);
        for (r, x) in radii.iter().enumerate() {
            assert!((x - 1.0).abs() <= 0.02, "{b}: DQS ring {r} radius {x}");
        }
        let (p, _) = run_lbs(&e, &skin, &MatrixPalette::from_affines(&mats));
        let lo = ring_radii(&p, c.rings, c.segments)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        assert!(
            lo < 0.5,
            "{b}: LBS should collapse at 150° twist, smallest radius {lo}"
        );
    }
    // With the bend of the example's picture too: DQS within 2 %, LBS far from it.
    let mats = demo::cylinder_pose(150.0, 40.0);
    let e = Engine::new();
    let (p, _) = run_dqs(&e, &skin, &DqPalette::from_affines(&mats).unwrap());
    for x in ring_radii(&p, c.rings, c.segments) {
        assert!((x - 1.0).abs() <= 0.02, "bent DQS ring radius {x}");
    }
}

#[test]
fn lbs_normals_rigid_by_matrix_else_inverse_transpose() {
    // Rigid palette: the normal goes through A itself (checked against f64 above). A
    // non-uniform scale: the normal of the plane spanned by two tangents stays perpendicular
    // to the skinned tangents (it goes by the cofactor matrix det(A) A^-T).
    let s = Affine3A::from_scale_rotation_translation(
        Vec3::new(2.0, 0.5, 1.0),
        Quat::from_rotation_z(0.3),
        Vec3::X,
    );
    let pal = MatrixPalette::from_affines(&[s, Affine3A::IDENTITY]);
    assert!(!pal.is_rigid());
    assert!(MatrixPalette::from_affines(&[Affine3A::from_rotation_x(1.0)]).is_rigid());
    let (t1, t2) = (
        Vec3::new(1.0, 1.0, 0.0).normalize(),
        Vec3::new(0.0, 1.0, 1.0).normalize(),
    );
    let n = t1.cross(t2).normalize();
    let skin = Skin::builder(&[Vec3::ZERO])
        .normals(&[n])
        .joints_u8(&[[0, 1, 0, 0]])
        .weights_f32(&[[0.7, 0.3, 0.0, 0.0]])
        .influences(2)
        .build(2)
        .unwrap();
    // The blended 3x3 in f64, applied to the tangents.
    let (a, _) = dmat(&s);
    let blended = a * 0.7 + DMat3::IDENTITY * 0.3;
    for b in Backend::available() {
        let e = Engine::new().with_backend(b).unwrap();
        let (_, out) = run_lbs(&e, &skin, &pal);
        let got = out.get(0).unwrap().as_dvec3();
        for t in [t1, t2] {
            let tt = blended * t.as_dvec3();
            assert!(
                got.dot(tt).abs() < 1e-6 * got.length() * tt.length(),
                "{b}: {got}"
            );
        }
        let want = blended.inverse().transpose() * n.as_dvec3() * blended.determinant();
        check_close("cofactor", out.get(0).unwrap(), want, 1.0, 1e-6);
    }
}

#[test]
fn dqs_uniform_scale_is_blended_and_applied_first() {
    let a = Affine3A::from_scale_rotation_translation(
        Vec3::splat(2.0),
        Quat::from_rotation_y(0.5),
        Vec3::Y,
    );
    let b = Affine3A::from_scale_rotation_translation(
        Vec3::splat(0.5),
        Quat::from_rotation_y(0.5),
        Vec3::Y,
    );
    let pal = DqPalette::from_affines(&[a, b]).unwrap();
    assert!((pal.scales()[0] - 2.0).abs() < 1e-5 && (pal.scales()[1] - 0.5).abs() < 1e-5);
    let p = Vec3::new(1.0, 2.0, 3.0);
    let skin = Skin::builder(&[p])
        .joints_u8(&[[0, 1, 0, 0]])
        .weights_f32(&[[0.25, 0.75, 0.0, 0.0]])
        .influences(2)
        .build(2)
        .unwrap();
    // s = 0.25 * 2 + 0.75 * 0.5 = 0.875; same rotation: p' = R (0.875 p) + t.
    let want = DQuat::from_rotation_y(0.5) * (p.as_dvec3() * 0.875) + DVec3::Y;
    for be in Backend::available() {
        let mut out = Points::zeros(1);
        Engine::new()
            .with_backend(be)
            .unwrap()
            .skin_dqs(&skin, &pal, &mut out, None)
            .unwrap();
        check_close("scaled dqs", out.get(0).unwrap(), want, 4.0, 1e-6);
    }
}

#[test]
fn weights_are_used_as_stored_unless_renormalised() {
    let pal = MatrixPalette::from_affines(&[Affine3A::IDENTITY, Affine3A::IDENTITY]);
    let b = Skin::builder(&[Vec3::ONE])
        .joints_u8(&[[0, 1, 0, 0]])
        .weights_f32(&[[1.0, 1.0, 0.0, 0.0]])
        .influences(2);
    let mut out = Points::zeros(1);
    let e = Engine::new();
    e.skin_lbs(&b.clone().build(2).unwrap(), &pal, &mut out, None)
        .unwrap();
    assert_eq!(out.get(0).unwrap(), Vec3::splat(2.0));
    e.skin_lbs(&b.renormalize(true).build(2).unwrap(), &pal, &mut out, None)
        .unwrap();
    assert_eq!(out.get(0).unwrap(), Vec3::ONE);
    // Finite weights whose sum overflows f32 (3e38 + 3e38): an error, never stored zeros.
    let big = Skin::builder(&[Vec3::ONE])
        .joints_u8(&[[0, 1, 0, 0]])
        .weights_f32(&[[3e38, 3e38, 0.0, 0.0]])
        .influences(2)
        .renormalize(true)
        .build(2);
    assert!(
        matches!(big, Err(Error::BadWeights { vertex: 0, .. })),
        "{big:?}"
    );
}

#[test]
fn interleaved_in_place_matches_f64() {
    let mut rng = Rng(21);
    let mats = rigid_palette(&mut rng, 64);
    let lp = MatrixPalette::from_affines(&mats);
    let dp = DqPalette::from_affines(&mats).unwrap();
    // pos 0..12, normal 12..24, joints u16x4 24..32, weights unorm16x4 32..40,
    // out pos 40..52, out normal 52..64.
    let layout = VertexLayout {
        stride: 64,
        position: 0,
        normal: Some(12),
        joints: 24,
        joint_format: IndexFormat::U16,
        weights: 32,
        weight_format: WeightFormat::Unorm16,
        influences: 4,
        out_position: 40,
        out_normal: Some(52),
    };
    for &n in &LENGTHS {
        let m = random_mesh(&mut rng, n, 4, 64, true, WKind::U16);
        // The buffer ends right after the last vertex's last field (64 bytes: no slack).
        let mut buf = vec![0u8; n * 64];
        for i in 0..n {
            let v = &mut buf[i * 64..];
            for c in 0..3 {
                v[4 * c..4 * c + 4].copy_from_slice(&m.pos[i][c].to_le_bytes());
                v[12 + 4 * c..16 + 4 * c].copy_from_slice(&m.nrm[i][c].to_le_bytes());
            }
            for s in 0..4 {
                v[24 + 2 * s..26 + 2 * s].copy_from_slice(&m.joints[i][s].to_le_bytes());
                let q = (f64::from(m.w[i][s]) * 65535.0).round() as u16;
                v[32 + 2 * s..34 + 2 * s].copy_from_slice(&q.to_le_bytes());
            }
        }
        let rd = |b: &[u8], i: usize, o: usize| {
            let f = |k: usize| {
                f32::from_le_bytes(
                    b[i * 64 + o + 4 * k..i * 64 + o + 4 * k + 4]
                        .try_into()
                        .unwrap(),
                )
            };
            Vec3::new(f(0), f(1), f(2))
        };
        for be in Backend::available() {
            let e = Engine::new().with_backend(be).unwrap();
            let mut b1 = buf.clone();
            e.skin_lbs_interleaved(&mut b1, &layout, n, &lp).unwrap();
            let mut b2 = buf.clone();
            e.skin_dqs_interleaved(&mut b2, &layout, n, &dp).unwrap();
            // Shared by the team (threshold 0) or serial: the same bytes.
            let team = e.with_parallel_threshold(std::time::Duration::ZERO);
            let (mut b3, mut b4) = (buf.clone(), buf.clone());
            team.skin_lbs_interleaved(&mut b3, &layout, n, &lp).unwrap();
            e.serial()
                .skin_lbs_interleaved(&mut b4, &layout, n, &lp)
                .unwrap();
            assert_eq!(b3, b4);
            assert_eq!(b3, b1);
            for i in 0..n {
                let sc = f64::from(m.pos[i].length()) + 4.0;
                let (wp, wn) = lbs64(&m, &mats, i, 4);
                check_close("il lbs", rd(&b1, i, 40), wp, sc, 1e-6);
                check_close("il lbs n", rd(&b1, i, 52), wn, 1.0, 1e-6);
                let (wp, wn) = dqs64(&m, &dp, i, 4);
                check_close("il dqs", rd(&b2, i, 40), wp, sc, 2e-6);
                check_close("il dqs n", rd(&b2, i, 52), wn, 1.0, 2e-6);
                // the inputs are untouched
                assert_eq!(&b1[i * 64..i * 64 + 40], &buf[i * 64..i * 64 + 40]);
            }
        }
    }
}

#[test]
fn interleaved_bad_layouts_are_refused_without_writing() {
    let layout = VertexLayout {
        stride: 32,
        position: 0,
        normal: None,
        joints: 12,
        joint_format: IndexFormat::U8,
        weights: 16,
        weight_format: WeightFormat::F32,
        influences: 4,
        out_position: 0,
        out_normal: None,
    };
    let pal = MatrixPalette::from_affines(&[Affine3A::IDENTITY; 4]);
    let mut buf = vec![0u8; 10 * 32];
    for i in 0..10 {
        buf[i * 32 + 16..i * 32 + 20].copy_from_slice(&1.0f32.to_le_bytes());
    }
    let e = Engine::new();
    let orig = buf.clone();
    // 11 vertices do not fit in 10 * 32 bytes (the 11th would run past the end).
    assert!(matches!(
        e.skin_lbs_interleaved(&mut buf, &layout, 11, &pal),
        Err(Error::InvalidSkin(_))
    ));
    // A huge count: no overflow, an error.
    assert!(matches!(
        e.skin_lbs_interleaved(&mut buf, &layout, usize::MAX, &pal),
        Err(Error::InvalidSkin(_))
    ));
    // A field past the stride.
    let wide = VertexLayout {
        weights: 20,
        ..layout
    };
    assert!(matches!(
        e.skin_lbs_interleaved(&mut buf, &wide, 1, &pal),
        Err(Error::InvalidSkin(_))
    ));
    let off = VertexLayout {
        out_position: usize::MAX - 4,
        ..layout
    };
    assert!(matches!(
        e.skin_lbs_interleaved(&mut buf, &off, 1, &pal),
        Err(Error::InvalidSkin(_))
    ));
    // An index past the palette, a NaN weight: refused, nothing written.
    buf[5 * 32 + 13] = 4;
    buf[5 * 32 + 20..5 * 32 + 24].copy_from_slice(&0.5f32.to_le_bytes());
    let err = e
        .skin_lbs_interleaved(&mut buf, &layout, 10, &pal)
        .unwrap_err();
    assert_eq!(
        err,
        Error::JointOutOfRange {
            joint: 4,
            palette_len: 4
        }
    );
    buf[5 * 32 + 13] = 0;
    buf[7 * 32 + 16..7 * 32 + 20].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(matches!(
        e.skin_lbs_interleaved(&mut buf, &layout, 10, &pal),
        Err(Error::BadWeights { vertex: 7, .. })
    ));
    buf[5 * 32 + 20..5 * 32 + 24].copy_from_slice(&0.0f32.to_le_bytes());
    buf[7 * 32 + 16..7 * 32 + 20].copy_from_slice(&1.0f32.to_le_bytes());
    assert_eq!(buf, orig);
    // 10 vertices fit exactly: works.
    e.skin_lbs_interleaved(&mut buf, &layout, 10, &pal).unwrap();
}

#[test]
fn bad_skins_are_refused() {
    let p = [Vec3::ZERO, Vec3::X];
    let j = [[0u8, 1, 0, 0], [2, 0, 0, 0]];
    let ok_w = [[0.5f32, 0.5, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]];
    let b = || Skin::builder(&p).joints_u8(&j).influences(2);
    assert_eq!(
        b().weights_f32(&ok_w).build(2).unwrap_err(),
        Error::JointOutOfRange {
            joint: 2,
            palette_len: 2
        }
    );
    let skin = b().weights_f32(&ok_w).build(3).unwrap();
    assert_eq!(skin.joint_bound(), 3);
    for (w, vertex) in [
        ([[f32::NAN, 0.5, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]], 0),
        ([[0.5, 0.5, 0.0, 0.0], [1.0, -0.1, 0.0, 0.0]], 1),
        ([[0.5, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]], 1), // the weight in slot 2 is not used
        ([[0.5, f32::INFINITY, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]], 0),
    ] {
        let e = b().weights_f32(&w).build(3).unwrap_err();
        assert!(
            matches!(e, Error::BadWeights { vertex: v, .. } if v == vertex),
            "{e}"
        );
    }
    assert!(matches!(
        b().weights_f32(&ok_w).influences(5).build(3),
        Err(Error::InvalidSkin(_))
    ));
    assert!(matches!(
        b().weights_f32(&ok_w[..1]).build(3),
        Err(Error::InvalidSkin(_))
    ));
    // A palette shorter than the skin needs, at call time: refused, output untouched.
    let small = MatrixPalette::from_affines(&[Affine3A::IDENTITY; 2]);
    let mut out = Points::from_vec3s(&[Vec3::splat(7.0); 2]);
    assert_eq!(
        Engine::new()
            .skin_lbs(&skin, &small, &mut out, None)
            .unwrap_err(),
        Error::JointOutOfRange {
            joint: 2,
            palette_len: 2
        }
    );
    let dsmall = DqPalette::from_dual_quats(&[DualQuat::IDENTITY; 2]).unwrap();
    assert!(Engine::new()
        .skin_dqs(&skin, &dsmall, &mut out, None)
        .is_err());
    assert_eq!(out.to_vec3s(), vec![Vec3::splat(7.0); 2]);
    // Wrong output length; normals asked of a skin without them.
    let pal = MatrixPalette::from_affines(&[Affine3A::IDENTITY; 3]);
    let mut short = Points::zeros(1);
    assert!(matches!(
        Engine::new().skin_lbs(&skin, &pal, &mut short, None),
        Err(Error::LengthMismatch { .. })
    ));
    let mut n = Points::zeros(2);
    assert!(matches!(
        Engine::new().skin_lbs(&skin, &pal, &mut out, Some(&mut n)),
        Err(Error::InvalidSkin(_))
    ));
}

#[test]
fn dqs_refuses_non_uniform_scale_shear_and_reflection_naming_the_joint() {
    let good = Affine3A::from_rotation_translation(Quat::from_rotation_x(0.4), Vec3::ONE);
    let cases = [
        (
            Affine3A::from_scale(Vec3::new(1.0, 2.0, 1.0)),
            "non-uniform",
        ),
        (
            Affine3A::from_mat3(Mat3::from_cols(Vec3::X, Vec3::new(0.3, 1.0, 0.0), Vec3::Z)),
            "non-uniform",
        ),
        (
            Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0)),
            "reflection",
        ),
        (Affine3A::from_scale(Vec3::ZERO), "singular"),
        (Affine3A::from_translation(Vec3::NAN), "non-finite"),
    ];
    for (bad, what) in cases {
        let e = DqPalette::from_affines(&[good, good, bad, good]).unwrap_err();
        match &e {
            Error::UnsupportedJoint { joint: 2, reason } => assert!(reason.contains(what), "{e}"),
            _ => panic!("{e:?}"),
        }
        assert!(e.to_string().contains("joint 2"), "{e}");
    }
    // A uniform scale is fine.
    DqPalette::from_affines(&[Affine3A::from_scale(Vec3::splat(3.0))]).unwrap();
}

#[cfg(feature = "gltf")]
fn skin_all(model: &Model, anim: Option<usize>, t: f32) -> (Vec<Vec3>, Vec<Vec3>) {
    let mats = model.joint_matrices(anim, t);
    let s = model.skin();
    let (mut a, mut b) = (Points::zeros(s.len()), Points::zeros(s.len()));
    let e = Engine::new();
    e.skin_lbs(s, &MatrixPalette::from_affines(&mats), &mut a, None)
        .unwrap();
    e.skin_dqs(s, &DqPalette::from_affines(&mats).unwrap(), &mut b, None)
        .unwrap();
    (a.to_vec3s(), b.to_vec3s())
}

#[cfg(feature = "gltf")]
#[test]
fn simple_skin_loads_animates_and_skins() {
    let m = Model::load("tests/data/simple_skin_assimp.gltf").unwrap();
    assert_eq!(
        (m.skin().len(), m.joint_count(), m.animations().len()),
        (10, 2, 1)
    );
    assert_eq!(m.triangles().len(), 8);
    assert_eq!(m.find_animation("0"), Some(0));
    assert_eq!(m.find_animation("1"), None);
    let bind = m.skin().positions().to_vec3s();
    assert_eq!(bind[9], Vec3::new(1.0, 2.0, 0.0));
    // Rest pose: this file's inverse bind matrices are T(-0.5, -1, 0) for both joints while
    // the joint nodes sit at T(0, 1, 0): every vertex moves by (-0.5, 0, 0).
    let (l, d) = skin_all(&m, None, 0.0);
    for i in 0..10 {
        let want = bind[i].as_dvec3() + DVec3::new(-0.5, 0.0, 0.0);
        check_close("rest lbs", l[i], want, 2.0, 1e-6);
        check_close("rest dqs", d[i], want, 2.0, 1e-6);
    }
    // The bind pose (M_j = IBM_j⁻¹ · IBM_j = I) reproduces the mesh.
    let ident = MatrixPalette::from_affines(&[Affine3A::IDENTITY; 2]);
    let mut out = Points::zeros(10);
    Engine::new()
        .skin_lbs(m.skin(), &ident, &mut out, None)
        .unwrap();
    assert_eq!(out.to_vec3s(), bind);
    // Joint 1 (node 2, child of node 1 at (0,1,0)) rotates about z. Vertex 9 (1, 2, 0) has
    // weight 1 on joint 1: p' = T(0,1,0) R (p + (-0.5, -1, 0)).
    let at = |q: DQuat| q * DVec3::new(0.5, 1.0, 0.0) + DVec3::new(0.0, 1.0, 0.0);
    let key = |z: f64, w: f64| DQuat::from_xyzw(0.0, 0.0, z, w).normalize();
    let k1 = key(0.382999986410141, 0.9240000247955322);
    let k2 = key(0.7070000171661377, 0.7070000171661377);
    let (_, d) = skin_all(&m, Some(0), 1.0);
    check_close("t=1", d[9], at(k2), 2.0, 1e-6);
    // t = 0.75: halfway between keys 1 (0.5 s) and 2 (1.0 s), by slerp.
    let mid = k1.slerp(k2, 0.5);
    let (l, d) = skin_all(&m, Some(0), 0.75);
    check_close("t=0.75 lbs", l[9], at(mid), 2.0, 1e-6);
    check_close("t=0.75 dqs", d[9], at(mid), 2.0, 1e-6);
    // Vertex 5 (1, 1, 0), weights 0.5 / 0.5 of joint 0 (fixed) and joint 1: LBS is the mean.
    let p5 = DVec3::new(0.5, 0.0, 0.0);
    let lbs5 = 0.5 * (p5 + DVec3::Y) + 0.5 * (mid * p5 + DVec3::Y);
    check_close("t=0.75 lbs v5", l[5], lbs5, 2.0, 1e-6);
    // Clamped to the channel's range: before the start = key 0, after the end = key 11.
    let (_, d0) = skin_all(&m, Some(0), -3.0);
    let (_, d1) = skin_all(&m, Some(0), 99.0);
    check_close("t<0", d0[9], at(DQuat::IDENTITY), 2.0, 1e-6);
    check_close("t>end", d1[9], at(DQuat::IDENTITY), 2.0, 1e-6);
}

#[cfg(feature = "gltf")]
#[test]
fn fox_loads_bind_pose_reproduces_mesh_and_stays_finite() {
    let m = Model::load("tests/data/Fox.glb").unwrap();
    assert_eq!((m.skin().len(), m.joint_count()), (1728, 24));
    assert!(m.skin().normals().is_none());
    let names: Vec<_> = m
        .animations()
        .iter()
        .map(|a| a.name.clone().unwrap())
        .collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    assert_eq!(m.find_animation("Walk"), Some(1));
    assert_eq!(m.find_animation("2"), Some(2));
    let bind = m.skin().positions().to_vec3s();
    let size = bind.iter().map(|p| p.length()).fold(0.0f32, f32::max);
    let (l, d) = skin_all(&m, None, 0.0);
    for i in 0..bind.len() {
        check_close(
            "fox rest lbs",
            l[i],
            bind[i].as_dvec3(),
            f64::from(size),
            1e-5,
        );
        check_close(
            "fox rest dqs",
            d[i],
            bind[i].as_dvec3(),
            f64::from(size),
            1e-5,
        );
    }
    for a in 0..3 {
        let (t0, t1) = m.animations()[a].time_range();
        for k in 0..=20 {
            let t = t0 + (t1 - t0) * k as f32 / 20.0;
            let (l, d) = skin_all(&m, Some(a), t);
            assert!(
                l.iter().chain(&d).all(|p| p.is_finite()),
                "animation {a} t {t}"
            );
            // The skinned fox stays about its size (no vertex thrown away).
            assert!(
                d.iter().all(|p| p.length() < 4.0 * size),
                "animation {a} t {t}"
            );
        }
        // Animated is not the rest pose.
        let (_, d) = skin_all(&m, Some(a), (t0 + t1) / 2.0);
        assert!(d
            .iter()
            .zip(&bind)
            .any(|(x, y)| x.distance(*y) > 0.01 * size));
    }
}

#[cfg(feature = "gltf")]
#[test]
fn broken_gltf_files_are_errors_not_panics() {
    let glb = std::fs::read("tests/data/Fox.glb").unwrap();
    let mut cuts: Vec<usize> = vec![0, 1, 4, 11, 12, 19, 20, 21, 100, 1000];
    cuts.extend((1..40).map(|k| glb.len() * k / 40));
    cuts.push(glb.len() - 1);
    for c in cuts {
        match Model::from_slice(&glb[..c], None) {
            Err(Error::Gltf(_)) => {}
            other => panic!("cut at {c}: {:?}", other.map(|_| "loaded")),
        }
    }
    let text = std::fs::read_to_string("tests/data/simple_skin_assimp.gltf").unwrap();
    for c in [0, 1, 10, text.len() / 2, text.len() - 2] {
        assert!(matches!(
            Model::from_slice(&text.as_bytes()[..c], None),
            Err(Error::Gltf(_))
        ));
    }
    // Garbage, a data URI cut short, buffers shorter than declared.
    assert!(Model::from_slice(b"glTF\x02\0\0\0garbage", None).is_err());
    let short = text.replacen("\"byteLength\" : 168", "\"byteLength\" : 999", 1);
    let e = Model::from_slice(short.as_bytes(), None).unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");
    // Morph targets: applied at the default weights (none given: zeros, the base mesh);
    // tests/skinning_loader.rs checks non-zero weights.
    let morph = text.replacen(
        "\"indices\" : 0",
        "\"indices\" : 0, \"targets\" : [ { \"POSITION\" : 1 } ]",
        1,
    );
    assert_ne!(morph, text);
    let base = Model::from_slice(text.as_bytes(), None).unwrap();
    let m = Model::from_slice(morph.as_bytes(), None).unwrap();
    assert_eq!(
        m.skin().positions().to_vec3s(),
        base.skin().positions().to_vec3s()
    );
    let sparse = text.replacen(
        "\"count\" : 10,\n    \"type\" : \"VEC3\",",
        "\"count\" : 10, \"sparse\" : { \"count\" : 1, \"indices\" : { \"bufferView\" : 4, \"componentType\" : 5125 }, \"values\" : { \"bufferView\" : 4 } },\n    \"type\" : \"VEC3\",",
        1,
    );
    assert_ne!(sparse, text);
    // Sparse accessors are decoded (glTF 2.0 §3.6.2.3): view 4 starts with the key times
    // 0, 0.5, 1 (u32 index 0 = the bits of 0.0), so vertex 0 becomes (0, 0.5, 1).
    let m = Model::from_slice(sparse.as_bytes(), None).unwrap();
    let p = m.skin().positions().to_vec3s();
    assert_eq!(p[0], Vec3::new(0.0, 0.5, 1.0));
    assert_eq!(p[1..], base.skin().positions().to_vec3s()[1..]);
    // Key times that go backwards: an error, not a panic when sampling.
    let back = text.replacen("\"input\" : 5", "\"input\" : 6", 1);
    assert!(Model::from_slice(back.as_bytes(), None).is_err());
    // Accessors of the wrong shape (POSITION as VEC4 u16, JOINTS as VEC3 f32, IBMs as
    // SCALAR): errors naming them, not a panic in the reader.
    for (from, to, what) in [
        ("\"POSITION\" : 1", "\"POSITION\" : 2", "POSITION"),
        ("\"JOINTS_0\" : 2", "\"JOINTS_0\" : 1", "JOINTS"),
        (
            "\"inverseBindMatrices\" : 4",
            "\"inverseBindMatrices\" : 5",
            "inverseBindMatrices",
        ),
    ] {
        let bad = text.replacen(from, to, 1);
        assert_ne!(bad, text);
        let e = Model::from_slice(bad.as_bytes(), None).unwrap_err();
        assert!(e.to_string().contains(what), "{e}");
    }
    // An index past the palette in the file: the skin refuses it.
    let bad_joint = text.replacen("\"joints\" : [ 1, 2 ]", "\"joints\" : [ 1 ]", 1);
    let bad_ibm = bad_joint.replacen("\"count\" : 2,", "\"count\" : 1,", 1);
    let e = Model::from_slice(bad_ibm.as_bytes(), None).unwrap_err();
    assert!(
        matches!(
            e,
            Error::JointOutOfRange {
                joint: 1,
                palette_len: 1
            }
        ),
        "{e}"
    );
}

#[test]
fn non_uniformly_scaled_joint_under_dqs_is_an_error() {
    // A glTF-shaped case: joint 1 of the cylinder scaled non-uniformly.
    let mut mats = demo::cylinder_pose(30.0, 10.0);
    mats[1] *= Affine3A::from_scale(Vec3::new(1.0, 1.5, 1.0));
    let e = DqPalette::from_affines(&mats).unwrap_err();
    assert!(matches!(e, Error::UnsupportedJoint { joint: 1, .. }), "{e}");
    // LBS takes it (normals then go by the inverse transpose).
    let p = MatrixPalette::from_affines(&mats);
    assert!(!p.is_rigid());
}

#[cfg(feature = "gltf")]
fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                s.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A one-vertex glTF whose joint's translation is animated with CUBICSPLINE (animation 0) and
/// STEP (animation 1) samplers, keys at t = 0 and 1.
#[cfg(feature = "gltf")]
fn spline_model(a0: Vec3, v0: Vec3, b0: Vec3, a1: Vec3, v1: Vec3, b1: Vec3) -> Model {
    let mut bin = Vec::new();
    for f in [0.0f32, 1.0] {
        bin.extend_from_slice(&f.to_le_bytes());
    }
    for v in [a0, v0, b0, a1, v1, b1] {
        for c in v.to_array() {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for c in [0.0f32; 3] {
        bin.extend_from_slice(&c.to_le_bytes());
    }
    bin.extend_from_slice(&[0, 0, 0, 0]);
    for c in [1.0f32, 0.0, 0.0, 0.0] {
        bin.extend_from_slice(&c.to_le_bytes());
    }
    assert_eq!(bin.len(), 112);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0,1]}}],
        "nodes":[{{"mesh":0,"skin":0}},{{}}],
        "skins":[{{"joints":[1]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":2,"JOINTS_0":3,"WEIGHTS_0":4}}}}]}}],
        "animations":[
          {{"channels":[{{"sampler":0,"target":{{"node":1,"path":"translation"}}}}],
            "samplers":[{{"input":0,"output":1,"interpolation":"CUBICSPLINE"}}]}},
          {{"channels":[{{"sampler":0,"target":{{"node":1,"path":"translation"}}}}],
            "samplers":[{{"input":0,"output":5,"interpolation":"STEP"}}]}}],
        "buffers":[{{"byteLength":112,"uri":"data:application/octet-stream;base64,{}"}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":8}},{{"buffer":0,"byteOffset":8,"byteLength":72}},
          {{"buffer":0,"byteOffset":80,"byteLength":12}},{{"buffer":0,"byteOffset":92,"byteLength":4}},
          {{"buffer":0,"byteOffset":96,"byteLength":16}}],
        "accessors":[
          {{"bufferView":0,"componentType":5126,"count":2,"type":"SCALAR","min":[0],"max":[1]}},
          {{"bufferView":1,"componentType":5126,"count":6,"type":"VEC3"}},
          {{"bufferView":2,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}},
          {{"bufferView":3,"componentType":5121,"count":1,"type":"VEC4"}},
          {{"bufferView":4,"componentType":5126,"count":1,"type":"VEC4"}},
          {{"bufferView":1,"componentType":5126,"count":2,"type":"VEC3"}}]}}"#,
        base64(&bin)
    );
    Model::from_slice(json.as_bytes(), None).unwrap()
}

#[cfg(feature = "gltf")]
#[test]
fn cubic_spline_and_step_sampling_follow_gltf() {
    let (a0, v0, b0) = (
        Vec3::new(9.0, 9.0, 9.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(3.0, 0.0, -1.0),
    );
    let (a1, v1, b1) = (
        Vec3::new(0.0, 6.0, 2.0),
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(7.0, 7.0, 7.0),
    );
    let m = spline_model(a0, v0, b0, a1, v1, b1);
    let at = |anim: usize, t: f32| {
        let mut out = Points::zeros(1);
        let pal = MatrixPalette::from_affines(&m.joint_matrices(Some(anim), t));
        Engine::new()
            .skin_lbs(m.skin(), &pal, &mut out, None)
            .unwrap();
        out.get(0).unwrap()
    };
    // Hermite with tangents scaled by the key interval (1 s), written out in f64.
    for s in [0.0f64, 0.25, 0.5, 0.9, 1.0] {
        let (s2, s3) = (s * s, s * s * s);
        let want = v0.as_dvec3() * (2.0 * s3 - 3.0 * s2 + 1.0)
            + b0.as_dvec3() * (s3 - 2.0 * s2 + s)
            + v1.as_dvec3() * (-2.0 * s3 + 3.0 * s2)
            + a1.as_dvec3() * (s3 - s2);
        check_close("cubic", at(0, s as f32), want, 4.0, 1e-6);
    }
    // Clamped: before the start and after the end, the end values (not the tangents).
    check_close("cubic t<0", at(0, -1.0), v0.as_dvec3(), 4.0, 1e-6);
    check_close("cubic t>1", at(0, 5.0), v1.as_dvec3(), 4.0, 1e-6);
    // STEP over the values (a0, v0) at t = 0, 1.
    check_close("step 0.5", at(1, 0.5), a0.as_dvec3(), 10.0, 1e-6);
    check_close("step 0.99", at(1, 0.99), a0.as_dvec3(), 10.0, 1e-6);
    check_close("step 1", at(1, 1.0), v0.as_dvec3(), 10.0, 1e-6);
}

#[test]
fn subnormal_weights_are_stored_as_zero() {
    let b = |w: [f32; 4]| {
        Skin::builder(&[Vec3::ONE])
            .joints_u8(&[[0, 1, 0, 0]])
            .weights_f32(&[w])
            .influences(2)
            .build(2)
    };
    let s = b([1.0, 1e-40, 0.0, 0.0]).unwrap();
    assert_eq!(s.influence(0, 1), (1, 0.0));
    assert!(matches!(
        b([1e-40, 1e-41, 0.0, 0.0]),
        Err(Error::BadWeights { vertex: 0, .. })
    ));
    // The result is that of the weight 1 alone: joint 0's translation.
    let pal = MatrixPalette::from_affines(&[
        Affine3A::from_translation(Vec3::X),
        Affine3A::from_translation(Vec3::Y * 1e30),
    ]);
    let mut out = Points::zeros(1);
    Engine::new().skin_lbs(&s, &pal, &mut out, None).unwrap();
    assert_eq!(out.get(0).unwrap(), Vec3::new(2.0, 1.0, 1.0));
}
