//! A game's frame loop allocates nothing in steady state: sampling with a cursor, model
//! space, palettes updated in place and skinning into the caller's buffers, counted by a
//! global allocator (this test binary's own, which counts every thread's allocations, the
//! engine's helper threads included). Serial frames one instance at a time, then batch frames
//! (`sample_batch`, `dq_palettes_batch` / `matrix_palettes_batch`, `skin_*_batch`) on an
//! engine that splits every call (threshold 0), so the parallel team runs in every step.
#![cfg(feature = "gltf")]

use dualquat::skinning::gltf::{Cursor, Model, SampleItem};
use dualquat::skinning::{BatchItem, DqPalette, MatrixPalette, OutputLayout, PaletteItem, Trs};
use dualquat::{Engine, Points};
use glam::Affine3A;
use std::time::Duration;

#[path = "alloc_count/mod.rs"]
mod alloc_count;
use alloc_count::{allocations, first_seen, watch};

struct Instance {
    cursor: Cursor,
    local: Vec<Trs>,
    model: Vec<Affine3A>,
    lbs: MatrixPalette,
    dqs: DqPalette,
    pos: Points,
    nrm: Points,
    out: Vec<f32>,
}

fn instances(m: &Model, k: usize) -> Vec<Instance> {
    let sk = m.skeleton();
    let n = m.skin().len();
    (0..k)
        .map(|i| Instance {
            cursor: m.cursor(i % m.animations().len()).unwrap(),
            local: vec![Trs::IDENTITY; sk.len()],
            model: vec![Affine3A::IDENTITY; sk.len()],
            lbs: MatrixPalette::from_affines(&vec![Affine3A::IDENTITY; sk.palette_len()]),
            dqs: DqPalette::from_affines(&vec![Affine3A::IDENTITY; sk.palette_len()]).unwrap(),
            pos: Points::zeros(n),
            nrm: Points::zeros(n),
            out: vec![0.0; 3 * n],
        })
        .collect()
}

/// The same allocation, emptied, for items of another lifetime (std collects a `Vec`'s
/// `into_iter` of a same-sized type in place; the count below would see it if not).
fn recycle<T, U>(mut v: Vec<T>) -> Vec<U> {
    v.clear();
    v.into_iter().map(|_| unreachable!("emptied")).collect()
}

/// Runs `frame` 4 times to warm up (with a pause, so threads started in the first frames,
/// rayon's included, have finished starting), then 196 times counting allocations.
fn count(mut frame: impl FnMut(usize)) -> usize {
    frame(0);
    frame(1);
    std::thread::sleep(Duration::from_millis(100));
    frame(2);
    frame(3);
    let before = allocations();
    watch(true);
    for f in 4..200 {
        frame(f);
    }
    watch(false);
    allocations() - before
}

/// Where the first counted allocation came from, for the failure message.
fn seen() -> String {
    first_seen().unwrap_or_default()
}

// One test function: the counter is process-wide, so the two loops must not overlap.
#[test]
fn steady_state_frames_allocate_nothing_serial_and_parallel() {
    let m = Model::load("tests/data/Fox.glb").unwrap();
    let sk = m.skeleton();

    // Serial, one instance at a time, every pose path.
    let e = Engine::new().serial();
    let mut inst = instances(&m, 4);
    let during = count(|f| {
        for (i, x) in inst.iter_mut().enumerate() {
            let t = 0.016 * f as f32 + 0.3 * i as f32;
            m.sample_into(t, &mut x.cursor, &mut x.local).unwrap();
            sk.local_to_model(&x.local, &mut x.model).unwrap();
            x.lbs.update_from_model(sk, &x.model).unwrap();
            x.dqs.update_from_model(sk, &x.model).unwrap();
            x.lbs.update_from_local(sk, &x.local).unwrap();
            x.dqs.update_from_local(sk, &x.local).unwrap();
            // Fox.glb has no normals.
            let nrm = m.skin().normals().map(|_| &mut x.nrm);
            if i.is_multiple_of(2) {
                e.skin_lbs(m.skin(), &x.lbs, &mut x.pos, nrm).unwrap();
            } else {
                e.skin_dqs(m.skin(), &x.dqs, &mut x.pos, nrm).unwrap();
            }
        }
    });
    assert_eq!(
        during,
        0,
        "{during} allocations in 196 serial frames; the first {}",
        seen()
    );

    // Batches on an engine that splits every call: the team (helper threads started in the
    // warm-up frames) allocates nothing either.
    let e = Engine::new().with_parallel_threshold(Duration::ZERO);
    let layout = OutputLayout {
        stride: 3,
        position: Some(0),
        normal: None,
        tangent: None,
    };
    let mut inst = instances(&m, 12);
    let mut samples: Vec<SampleItem<'static>> = Vec::with_capacity(inst.len());
    let mut dq_pal: Vec<PaletteItem<'static, DqPalette>> = Vec::with_capacity(inst.len());
    let mut m_pal: Vec<PaletteItem<'static, MatrixPalette>> = Vec::with_capacity(inst.len());
    let mut dq_items: Vec<BatchItem<'static, DqPalette>> = Vec::with_capacity(inst.len());
    let mut m_items: Vec<BatchItem<'static, MatrixPalette>> = Vec::with_capacity(inst.len());
    let during = count(|f| {
        let t = 0.016 * f as f32;
        let mut s: Vec<SampleItem<'_>> = recycle(std::mem::take(&mut samples));
        s.extend(inst.iter_mut().enumerate().map(|(i, x)| SampleItem {
            time: t + 0.3 * i as f32,
            cursor: &mut x.cursor,
            local: &mut x.local,
        }));
        m.sample_batch(&e, &mut s).unwrap();
        samples = recycle(s);
        let mut p = recycle(std::mem::take(&mut dq_pal));
        p.extend(inst.iter_mut().map(|x| PaletteItem {
            local: &x.local,
            palette: &mut x.dqs,
        }));
        e.dq_palettes_batch(sk, &mut p).unwrap();
        dq_pal = recycle(p);
        let mut p = recycle(std::mem::take(&mut m_pal));
        p.extend(inst.iter_mut().map(|x| PaletteItem {
            local: &x.local,
            palette: &mut x.lbs,
        }));
        e.matrix_palettes_batch(sk, &mut p).unwrap();
        m_pal = recycle(p);
        if f.is_multiple_of(2) {
            let mut b = recycle(std::mem::take(&mut dq_items));
            b.extend(inst.iter_mut().map(|x| BatchItem {
                palette: &x.dqs,
                skin: m.skin(),
                out: &mut x.out,
            }));
            e.skin_dqs_batch(&mut b, &layout).unwrap();
            dq_items = recycle(b);
        } else {
            let mut b = recycle(std::mem::take(&mut m_items));
            b.extend(inst.iter_mut().map(|x| BatchItem {
                palette: &x.lbs,
                skin: m.skin(),
                out: &mut x.out,
            }));
            e.skin_lbs_batch(&mut b, &layout).unwrap();
            m_items = recycle(b);
        }
    });
    assert_eq!(
        during, 0,
        "{during} allocations in 196 parallel batch frames"
    );

    // The counter sees allocations (so the zeros above mean something), on any thread.
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 3]);
    assert_eq!(allocations() - before, 1);
    drop(v);
    let before = allocations();
    std::thread::spawn(|| drop(std::hint::black_box(vec![1u8; 3])))
        .join()
        .unwrap();
    assert!(allocations() - before >= 1);
}
