//! The data of one table: reproducible inputs (SplitMix64), the buffers the timed calls share,
//! and the error of an output against the reference backend's.

use std::cell::{OnceCell, RefCell, RefMut};

use dualquat::glam::{Affine3A, Quat, Vec3, Vec4};
use dualquat::{DualQuat, DualQuats, Points};

/// The seeded SplitMix64 the tests share (`tests/rng`); the samplers below are the harness's.
#[allow(dead_code)]
#[path = "../../tests/rng/mod.rs"]
mod rng;
pub use rng::Rng;

impl Rng {
    /// Uniform in [-1, 1).
    pub fn signed(&mut self) -> f32 {
        ((self.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }
    pub fn vec3(&mut self, scale: f32) -> Vec3 {
        Vec3::new(self.signed(), self.signed(), self.signed()) * scale
    }
    /// Uniform on S³ (rejection from the 4-cube).
    pub fn quat(&mut self) -> Quat {
        loop {
            let q = Quat::from_xyzw(self.signed(), self.signed(), self.signed(), self.signed());
            let n = q.length_squared();
            if n > 1e-3 && n <= 1.0 {
                return q.normalize();
            }
        }
    }
    /// A unit rotation and a translation in the ±10 cube.
    pub fn rigid(&mut self) -> DualQuat {
        DualQuat::from_rotation_translation(self.quat(), self.vec3(10.0))
    }
    /// Off the unit manifold, for `normalize`: scaled by 0.5..2.5, with r·d != 0.
    pub fn unnormalized(&mut self) -> DualQuat {
        let q = self.rigid();
        let s = 1.5 + self.signed();
        let noise = Quat::from_xyzw(self.signed(), self.signed(), self.signed(), self.signed());
        DualQuat::from_real_dual(q.real * s, q.dual * s + noise * 0.1)
    }
}

/// What a workload's inputs are, besides one rigid motion `q` and `n` points.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Needs {
    /// Points only.
    Points,
    /// One dual quaternion per point (`a`).
    Each,
    /// Two batches of unit dual quaternions (`a`, `b`).
    Pairs,
    /// One batch off the unit manifold (`a`).
    Unnormalized,
    /// A skinned mesh and its palettes (`skin()`, [`super::skin::data`]).
    Skin,
}

/// The inputs of one table, and the buffers its timed calls write (shared by every cell, so
/// that a table at 1e7 holds one output, not one per row).
pub struct Data {
    pub n: usize,
    pub q: DualQuat,
    pub aff: Affine3A,
    pub pts: Vec<Vec3>,
    pub soa: Points,
    pub a: Vec<DualQuat>,
    pub b: Vec<DualQuat>,
    pub qa: DualQuats,
    pub qb: DualQuats,
    /// `max(1, |p_i|, |t_i|)`: the scale of DESIGN's error budget for point `i` (empty for
    /// dual-quaternion outputs).
    pub scale: Vec<f32>,
    soa_out: OnceCell<RefCell<Points>>,
    soa_io: OnceCell<RefCell<Points>>,
    vec3_out: OnceCell<RefCell<Vec<Vec3>>>,
    vec3_io: OnceCell<RefCell<Vec<Vec3>>>,
    dq_out: OnceCell<RefCell<DualQuats>>,
    dq_vec_out: OnceCell<RefCell<Vec<DualQuat>>>,
    cols_in: OnceCell<Columns>,
    cols_io: OnceCell<RefCell<Columns>>,
    strided_io: OnceCell<RefCell<Vec<f32>>>,
    skin: OnceCell<super::skin::SkinData>,
    skin_out: OnceCell<RefCell<(Points, Points)>>,
    skin_aos_out: OnceCell<RefCell<Vec<(Vec3, Vec3)>>>,
}

/// Three plain `Vec<f32>` a user owns; each column starts 1, 2, 3 floats into its allocation
/// (`COL_OFFSET`), so no column is 64-byte aligned.
pub struct Columns(pub [Vec<f32>; 3]);

pub const COL_OFFSET: [usize; 3] = [1, 2, 3];

impl Columns {
    fn from_points(p: &[Vec3]) -> Columns {
        let col = |k: usize| {
            let mut v = vec![0.0; p.len() + COL_OFFSET[k]];
            for (o, p) in v[COL_OFFSET[k]..].iter_mut().zip(p) {
                *o = p[k];
            }
            v
        };
        Columns([col(0), col(1), col(2)])
    }
    pub fn get(&self) -> [&[f32]; 3] {
        let [x, y, z] = &self.0;
        [
            &x[COL_OFFSET[0]..],
            &y[COL_OFFSET[1]..],
            &z[COL_OFFSET[2]..],
        ]
    }
    pub fn get_mut(&mut self) -> [&mut [f32]; 3] {
        let [x, y, z] = &mut self.0;
        [
            &mut x[COL_OFFSET[0]..],
            &mut y[COL_OFFSET[1]..],
            &mut z[COL_OFFSET[2]..],
        ]
    }
    pub fn to_vec3s(&self) -> Vec<Vec3> {
        let [x, y, z] = self.get();
        (0..x.len()).map(|i| Vec3::new(x[i], y[i], z[i])).collect()
    }
}

impl Data {
    /// The inputs of size `n`, the same for every run (seeded by `n`).
    pub fn new(n: usize, needs: Needs) -> Data {
        let mut rng = Rng(0x5EED_0000 + n as u64);
        let q = rng.rigid();
        // The skinning tables read their own mesh (`skin()`), not these points.
        let pts: Vec<Vec3> = if needs == Needs::Skin {
            Vec::new()
        } else {
            (0..n).map(|_| rng.vec3(100.0)).collect()
        };
        let mut gen = |f: fn(&mut Rng) -> DualQuat| (0..n).map(|_| f(&mut rng)).collect();
        let (a, b): (Vec<DualQuat>, Vec<DualQuat>) = match needs {
            Needs::Points | Needs::Skin => (Vec::new(), Vec::new()),
            Needs::Each => (gen(Rng::rigid), Vec::new()),
            Needs::Pairs => (gen(Rng::rigid), gen(Rng::rigid)),
            Needs::Unnormalized => (gen(Rng::unnormalized), Vec::new()),
        };
        let t = q.translation().length();
        let scale = match needs {
            Needs::Points => pts.iter().map(|p| p.length().max(t).max(1.0)).collect(),
            Needs::Each => pts
                .iter()
                .zip(&a)
                .map(|(p, q)| p.length().max(q.translation().length()).max(1.0))
                .collect(),
            Needs::Pairs | Needs::Unnormalized => Vec::new(),
            // Bind positions in the unit cube, joint translations in the ±2 cube.
            Needs::Skin => vec![1.0 + 2.0 * 3f32.sqrt(); n],
        };
        Data {
            n,
            q,
            aff: q.to_affine3(),
            soa: Points::from_vec3s(&pts),
            qa: DualQuats::from_slice(&a),
            qb: DualQuats::from_slice(&b),
            pts,
            a,
            b,
            scale,
            soa_out: OnceCell::new(),
            soa_io: OnceCell::new(),
            vec3_out: OnceCell::new(),
            vec3_io: OnceCell::new(),
            dq_out: OnceCell::new(),
            dq_vec_out: OnceCell::new(),
            cols_in: OnceCell::new(),
            cols_io: OnceCell::new(),
            strided_io: OnceCell::new(),
            skin: OnceCell::new(),
            skin_out: OnceCell::new(),
            skin_aos_out: OnceCell::new(),
        }
    }

    /// The skinned mesh of the `lbs` / `dqs` tables (`n` vertices, coherent palette).
    pub fn skin(&self) -> &super::skin::SkinData {
        self.skin
            .get_or_init(|| super::skin::data(self.n, super::skin::Flips::Random, false))
    }
    /// The shared outputs (positions, normals) of the engine's skinning calls.
    pub fn skin_out(&self) -> RefMut<'_, (Points, Points)> {
        cell(&self.skin_out, || {
            (Points::zeros(self.n), Points::zeros(self.n))
        })
    }
    /// The shared output of the glam skinning loops.
    pub fn skin_aos_out(&self) -> RefMut<'_, Vec<(Vec3, Vec3)>> {
        cell(&self.skin_aos_out, || {
            vec![(Vec3::ZERO, Vec3::ZERO); self.n]
        })
    }

    /// The shared output of out-of-place `Points` calls.
    pub fn soa_out(&self) -> RefMut<'_, Points> {
        cell(&self.soa_out, || Points::zeros(self.n))
    }
    /// The shared buffer of in-place `Points` calls (starts as `soa`; every call moves it on).
    pub fn soa_io(&self) -> RefMut<'_, Points> {
        cell(&self.soa_io, || self.soa.clone())
    }
    pub fn vec3_out(&self) -> RefMut<'_, Vec<Vec3>> {
        cell(&self.vec3_out, || vec![Vec3::ZERO; self.n])
    }
    pub fn vec3_io(&self) -> RefMut<'_, Vec<Vec3>> {
        cell(&self.vec3_io, || self.pts.clone())
    }
    pub fn dq_out(&self) -> RefMut<'_, DualQuats> {
        cell(&self.dq_out, || DualQuats::zeros(self.n))
    }
    pub fn dq_vec_out(&self) -> RefMut<'_, Vec<DualQuat>> {
        cell(&self.dq_vec_out, || vec![DualQuat::IDENTITY; self.n])
    }
    /// The points as three user-owned, unaligned columns (input of out-of-place calls).
    pub fn cols_in(&self) -> &Columns {
        self.cols_in.get_or_init(|| Columns::from_points(&self.pts))
    }
    /// Fresh unaligned columns holding the points.
    pub fn cols_fresh(&self) -> Columns {
        Columns::from_points(&self.pts)
    }
    /// The shared columns of in-place and out-of-place column calls.
    pub fn cols_io(&self) -> RefMut<'_, Columns> {
        cell(&self.cols_io, || self.cols_fresh())
    }
    /// Where the user-owned columns start within their 4 KiB pages (x, y, z; input columns
    /// then the in-place / output ones), when a table made them: columns at the same offset
    /// alias (4K aliasing between their loads and stores), as `vec![0.0; n]`s of mmap size do.
    pub fn column_pages(&self) -> Option<String> {
        let page = |c: &Columns| {
            let [x, y, z] = c.get();
            [x, y, z].map(|v| v.as_ptr() as usize % 4096)
        };
        let io = self.cols_io.get().map(|c| page(&c.borrow()));
        let input = self.cols_in.get().map(page);
        match (input, io) {
            (None, None) => None,
            (i, o) => Some(format!(
                "user columns at page offsets (x, y, z): {}",
                [
                    i.map(|p| format!("in {p:?}")),
                    o.map(|p| format!("out {p:?}"))
                ]
                .into_iter()
                .flatten()
                .collect::<Vec<_>>()
                .join(", ")
            )),
        }
    }

    /// A vertex buffer of `stride` floats a vertex, the point at `offset`, the other floats
    /// 0.5 (a normal, a uv, ...).
    pub fn strided_fresh(&self, stride: usize, offset: usize) -> Vec<f32> {
        let mut v = vec![0.5f32; self.n * stride];
        for (c, p) in v.chunks_exact_mut(stride).zip(&self.pts) {
            c[offset..offset + 3].copy_from_slice(&p.to_array());
        }
        v
    }
    pub fn strided_io(&self, stride: usize, offset: usize) -> RefMut<'_, Vec<f32>> {
        cell(&self.strided_io, || self.strided_fresh(stride, offset))
    }
}

fn cell<T>(c: &OnceCell<RefCell<T>>, init: impl FnOnce() -> T) -> RefMut<'_, T> {
    c.get_or_init(|| RefCell::new(init())).borrow_mut()
}

/// The positions of a strided buffer.
pub fn strided_points(buf: &[f32], stride: usize, offset: usize) -> Vec<Vec3> {
    buf.chunks_exact(stride)
        .map(|c| Vec3::from_slice(&c[offset..offset + 3]))
        .collect()
}

/// What one call produced, for the error check.
pub enum Output {
    Points(Vec<Vec3>),
    Dqs(Vec<DualQuat>),
}

/// The error of one path against the reference backend: the max abs difference and, for
/// points, the max over points of `|err_i| / (4 f32::EPSILON max(1, |p_i|, |t_i|))`
/// (DESIGN's budget: <= 1 is within it; NaN for dual quaternions).
#[derive(Clone, Copy, Debug)]
pub struct Err2 {
    pub abs: f32,
    pub tol: f32,
}

impl Output {
    pub fn err(&self, reference: &Output, scale: &[f32]) -> Err2 {
        match (self, reference) {
            (Output::Points(a), Output::Points(b)) => {
                assert_eq!(a.len(), b.len(), "output length");
                let mut e = Err2 { abs: 0.0, tol: 0.0 };
                for (i, (a, b)) in a.iter().zip(b).enumerate() {
                    let d = (*a - *b).abs().max_element();
                    e.abs = e.abs.max(d);
                    let s = scale.get(i).copied().unwrap_or(1.0);
                    e.tol = e.tol.max(d / (4.0 * f32::EPSILON * s));
                }
                e
            }
            (Output::Dqs(a), Output::Dqs(b)) => {
                assert_eq!(a.len(), b.len(), "output length");
                let abs = a.iter().zip(b).fold(0.0f32, |m, (x, y)| {
                    let r = (Vec4::from(x.real) - Vec4::from(y.real)).abs();
                    let d = (Vec4::from(x.dual) - Vec4::from(y.dual)).abs();
                    m.max(r.max(d).max_element())
                });
                Err2 { abs, tol: f32::NAN }
            }
            _ => panic!("output kinds differ"),
        }
    }
}
