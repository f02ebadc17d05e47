//! A prepared call: one call already made (its output kept for the error check), and a
//! closure that makes the same call again on the table's shared buffers, for the timer.
//!
//! Every path of a table (engine rows and peers) is built by one of these helpers, named
//! after the memory it works on.

use std::hint::black_box as bb;

use dualquat::glam::Vec3;
use dualquat::{DualQuat, DualQuats, Points};

use super::data::{strided_points, Data, Output};

pub struct Call<'a> {
    /// The output of the first call from the pristine inputs (`None`: nothing to check).
    pub out: Option<Output>,
    pub run: Box<dyn FnMut() + 'a>,
}

/// `Points` in, `Points` out (`d.soa` -> the shared output).
pub fn soa_out<'a>(d: &'a Data, f: impl Fn(&Points, &mut Points) + 'a) -> Call<'a> {
    let mut out = Points::zeros(d.n);
    f(&d.soa, &mut out);
    let out = Some(Output::Points(out.to_vec3s()));
    let run = Box::new(move || f(bb(&d.soa), bb(&mut *d.soa_out())));
    Call { out, run }
}

/// `Points` in place (the shared copy of `d.soa`).
pub fn soa_in_place<'a>(d: &'a Data, f: impl Fn(&mut Points) + 'a) -> Call<'a> {
    let mut p = d.soa.clone();
    f(&mut p);
    let out = Some(Output::Points(p.to_vec3s()));
    drop(p);
    let run = Box::new(move || f(bb(&mut *d.soa_io())));
    Call { out, run }
}

/// `&[Vec3]` in, `&mut [Vec3]` out (AoS peers).
pub fn vec3s_out<'a>(d: &'a Data, f: impl Fn(&[Vec3], &mut [Vec3]) + 'a) -> Call<'a> {
    let mut out = vec![Vec3::ZERO; d.n];
    f(&d.pts, &mut out);
    let out = Some(Output::Points(out));
    let run = Box::new(move || f(bb(&d.pts), bb(&mut d.vec3_out()[..])));
    Call { out, run }
}

/// `&mut [Vec3]` in place.
pub fn vec3s_in_place<'a>(d: &'a Data, f: impl Fn(&mut [Vec3]) + 'a) -> Call<'a> {
    let mut v = d.pts.clone();
    f(&mut v);
    let out = Some(Output::Points(v));
    let run = Box::new(move || f(bb(&mut d.vec3_io()[..])));
    Call { out, run }
}

/// Dual-quaternion batches (inputs in `d.qa`, `d.qb`) into a `DualQuats`.
pub fn dqs_out<'a>(d: &'a Data, f: impl Fn(&mut DualQuats) + 'a) -> Call<'a> {
    let mut out = DualQuats::zeros(d.n);
    f(&mut out);
    let out = Some(Output::Dqs(out.to_vec()));
    let run = Box::new(move || f(bb(&mut *d.dq_out())));
    Call { out, run }
}

/// The same into a `&mut [DualQuat]` (scalar loops; inputs in `d.a`, `d.b`).
pub fn dq_vec_out<'a>(d: &'a Data, f: impl Fn(&mut [DualQuat]) + 'a) -> Call<'a> {
    let mut out = vec![DualQuat::IDENTITY; d.n];
    f(&mut out);
    let out = Some(Output::Dqs(out));
    let run = Box::new(move || f(bb(&mut d.dq_vec_out()[..])));
    Call { out, run }
}

/// Three user-owned unaligned columns in, three out.
pub fn cols_out<'a>(d: &'a Data, f: impl Fn([&[f32]; 3], [&mut [f32]; 3]) + 'a) -> Call<'a> {
    let mut o = d.cols_fresh();
    f(d.cols_in().get(), o.get_mut());
    let out = Some(Output::Points(o.to_vec3s()));
    drop(o);
    let run = Box::new(move || f(bb(d.cols_in().get()), bb(d.cols_io().get_mut())));
    Call { out, run }
}

/// Three user-owned unaligned columns in place.
pub fn cols_in_place<'a>(d: &'a Data, f: impl Fn([&mut [f32]; 3]) + 'a) -> Call<'a> {
    let mut c = d.cols_fresh();
    f(c.get_mut());
    let out = Some(Output::Points(c.to_vec3s()));
    drop(c);
    let run = Box::new(move || f(bb(d.cols_io().get_mut())));
    Call { out, run }
}

/// An interleaved vertex buffer (`stride` floats a vertex, the point at `offset`) in place.
pub fn strided_in_place<'a>(
    d: &'a Data,
    stride: usize,
    offset: usize,
    f: impl Fn(&mut [f32]) + 'a,
) -> Call<'a> {
    let mut buf = d.strided_fresh(stride, offset);
    f(&mut buf);
    let out = Some(Output::Points(strided_points(&buf, stride, offset)));
    drop(buf);
    let run = Box::new(move || f(bb(&mut d.strided_io(stride, offset)[..])));
    Call { out, run }
}

/// A peer's own buffers (other crates' types): `f` once, `snap` of its output, then `f` again
/// for the timer.
pub fn owned<'a, T: 'a>(
    mut buf: T,
    mut f: impl FnMut(&mut T) + 'a,
    snap: impl FnOnce(&T) -> Output,
) -> Call<'a> {
    f(&mut buf);
    let out = Some(snap(&buf));
    let run = Box::new(move || f(bb(&mut buf)));
    Call { out, run }
}

/// A skinning call of the engine: the skin (`d.skin()`) to positions and normals (the shared
/// outputs); the check compares positions.
pub fn skin_call<'a>(d: &'a Data, f: impl Fn(&mut Points, &mut Points) + 'a) -> Call<'a> {
    let (mut p, mut n) = (Points::zeros(d.n), Points::zeros(d.n));
    f(&mut p, &mut n);
    let out = Some(Output::Points(p.to_vec3s()));
    let run = Box::new(move || {
        let o = &mut *d.skin_out();
        f(bb(&mut o.0), bb(&mut o.1));
    });
    Call { out, run }
}

/// A glam skinning loop: AoS `(position, normal)` out.
pub fn skin_aos_call<'a>(d: &'a Data, f: impl Fn(&mut [(Vec3, Vec3)]) + 'a) -> Call<'a> {
    let mut o = vec![(Vec3::ZERO, Vec3::ZERO); d.n];
    f(&mut o);
    let out = Some(Output::Points(o.iter().map(|x| x.0).collect()));
    drop(o);
    let run = Box::new(move || f(bb(&mut d.skin_aos_out()[..])));
    Call { out, run }
}
