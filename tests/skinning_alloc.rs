//! A game's frame loop allocates nothing in steady state: sampling with a cursor, model
//! space, palettes updated in place and skinning into the caller's buffers, counted by a
//! global allocator (this test binary's own, which counts every thread's allocations, the
//! engine's helper threads included). Serial frames one instance at a time, then batch frames
//! (`sample_batch`, `dq_palettes_batch` / `matrix_palettes_batch`, `skin_*_batch`, and the
//! one-call `frame_dqs_batch` / `frame_lbs_batch`) serial and on an engine that splits every
//! call (threshold 0), so the parallel team runs in every step. Also here: the helpers' spin
//! after a call is the engine's. The tests of this binary run one at a time (the counter is
//! process-wide), each well under a minute even in a debug build on a busy machine (the
//! harness allocates on its main thread when a test passes 60 s).
#![cfg(feature = "gltf")]

use dualquat::skinning::gltf::{Cursor, FrameItem, FrameMesh, Model, SampleItem};
use dualquat::skinning::{BatchItem, DqPalette, MatrixPalette, OutputLayout, PaletteItem, Trs};
use dualquat::{DualQuat, Engine, Points};
use glam::Affine3A;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Held by each test: the allocation counter and the helper threads are process-wide.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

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

/// Fills the kept allocation `store` with `items`, hands them to `call`, and keeps the
/// allocation again: one batch call of a frame without allocating.
fn reuse<T, U>(
    store: &mut Vec<U>,
    items: impl IntoIterator<Item = T>,
    call: impl FnOnce(&mut [T]),
) {
    let mut v: Vec<T> = recycle(std::mem::take(store));
    v.extend(items);
    call(&mut v);
    *store = recycle(v);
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

/// The one-call frame (`frame_dqs_batch` or, on odd frames, `frame_lbs_batch`) of `inst`
/// into `outs`, with the item lists kept in `meshes` / `dq` / `lbs` between frames.
#[allow(
    clippy::too_many_arguments,
    reason = "the frame loop's state, passed as it is"
)]
fn one_call_frame(
    m: &Model,
    e: &Engine,
    f: usize,
    inst: &mut [Instance],
    outs: &mut [Vec<f32>],
    meshes: &mut Vec<FrameMesh<'static>>,
    dq: &mut Vec<FrameItem<'static, 'static, DqPalette>>,
    lbs: &mut Vec<FrameItem<'static, 'static, MatrixPalette>>,
    layout: &OutputLayout,
) {
    let t = 0.016 * f as f32;
    let mut ms: Vec<FrameMesh<'_>> = recycle(std::mem::take(meshes));
    ms.extend(outs.iter_mut().map(|o| FrameMesh {
        skin: m.skin(),
        out: o,
    }));
    if f.is_multiple_of(2) {
        let mut it: Vec<FrameItem<'_, '_, DqPalette>> = recycle(std::mem::take(dq));
        it.extend(
            inst.iter_mut()
                .zip(ms.chunks_mut(1))
                .enumerate()
                .map(|(i, (x, mesh))| FrameItem {
                    time: t + 0.3 * i as f32,
                    cursor: Some(&mut x.cursor),
                    local: &mut x.local,
                    palette: &mut x.dqs,
                    meshes: mesh,
                }),
        );
        m.frame_dqs_batch(e, &mut it, layout).unwrap();
        *dq = recycle(it);
    } else {
        let mut it: Vec<FrameItem<'_, '_, MatrixPalette>> = recycle(std::mem::take(lbs));
        it.extend(
            inst.iter_mut()
                .zip(ms.chunks_mut(1))
                .enumerate()
                .map(|(i, (x, mesh))| FrameItem {
                    time: t + 0.3 * i as f32,
                    cursor: (i != 1).then_some(&mut x.cursor),
                    local: &mut x.local,
                    palette: &mut x.lbs,
                    meshes: mesh,
                }),
        );
        m.frame_lbs_batch(e, &mut it, layout).unwrap();
        *lbs = recycle(it);
    }
    *meshes = recycle(ms);
}

#[test]
fn steady_state_frames_allocate_nothing_serial_and_parallel() {
    let _one = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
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
        let samples_in = inst.iter_mut().enumerate().map(|(i, x)| SampleItem {
            time: t + 0.3 * i as f32,
            cursor: &mut x.cursor,
            local: &mut x.local,
        });
        reuse(&mut samples, samples_in, |s| m.sample_batch(&e, s).unwrap());
        let dq_in = inst.iter_mut().map(|x| PaletteItem {
            local: &x.local,
            palette: &mut x.dqs,
        });
        reuse(&mut dq_pal, dq_in, |p| e.dq_palettes_batch(sk, p).unwrap());
        let m_in = inst.iter_mut().map(|x| PaletteItem {
            local: &x.local,
            palette: &mut x.lbs,
        });
        reuse(&mut m_pal, m_in, |p| {
            e.matrix_palettes_batch(sk, p).unwrap()
        });
        if f.is_multiple_of(2) {
            let b = inst.iter_mut().map(|x| BatchItem {
                palette: &x.dqs,
                skin: m.skin(),
                out: &mut x.out,
            });
            reuse(&mut dq_items, b, |b| e.skin_dqs_batch(b, &layout).unwrap());
        } else {
            let b = inst.iter_mut().map(|x| BatchItem {
                palette: &x.lbs,
                skin: m.skin(),
                out: &mut x.out,
            });
            reuse(&mut m_items, b, |b| e.skin_lbs_batch(b, &layout).unwrap());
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

// A test of its own (each test of this binary stays well under the harness's 60-s warning,
// which allocates on its main thread while a test runs).
#[test]
fn steady_state_one_call_frames_allocate_nothing_serial_and_parallel() {
    let _one = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let m = Model::load("tests/data/Fox.glb").unwrap();
    let layout = OutputLayout {
        stride: 3,
        position: Some(0),
        normal: None,
        tangent: None,
    };
    // Serial and split (threshold 0).
    for e in [
        Engine::new().serial(),
        Engine::new().with_parallel_threshold(Duration::ZERO),
    ] {
        let mut inst = instances(&m, 6);
        let mut outs = vec![vec![0.0f32; 3 * m.skin().len()]; inst.len()];
        let mut meshes = Vec::with_capacity(inst.len());
        let mut dq = Vec::with_capacity(inst.len());
        let mut lbs = Vec::with_capacity(inst.len());
        let during = count(|f| {
            one_call_frame(
                &m,
                &e,
                f,
                &mut inst,
                &mut outs,
                &mut meshes,
                &mut dq,
                &mut lbs,
                &layout,
            );
        });
        assert_eq!(
            during,
            0,
            "{during} allocations in 196 one-call frames ({}); the first {}",
            if e.is_parallel() {
                "parallel"
            } else {
                "serial"
            },
            seen()
        );
    }
}

/// The scheduler states (`R` running or runnable, `S` sleeping, ...) of the crate's helper
/// threads (named `dualquat-team-N`), from `/proc`.
#[cfg(target_os = "linux")]
fn helper_states() -> Vec<char> {
    let mut v = Vec::new();
    for e in std::fs::read_dir("/proc/self/task").unwrap().flatten() {
        let d = e.path();
        let comm = std::fs::read_to_string(d.join("comm")).unwrap_or_default();
        if comm.starts_with("dualquat-team") {
            let stat = std::fs::read_to_string(d.join("stat")).unwrap_or_default();
            // The state is the field after the `)` that closes the thread's name.
            if let Some(c) = stat
                .rsplit_once(')')
                .and_then(|(_, r)| r.trim_start().chars().next())
            {
                v.push(c);
            }
        }
    }
    v
}

/// The helpers spin after a split call for as long as its engine says, then park: with a
/// spin of 0 they are soon asleep; with 400 ms they stay runnable (spinning) for that long
/// and are asleep only after it.
#[cfg(target_os = "linux")]
#[test]
fn helpers_spin_as_long_as_the_engine_says() {
    let _one = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let e = Engine::new().with_parallel_threshold(Duration::ZERO);
    assert_eq!(
        e.with_helper_spin(Duration::from_millis(3)).helper_spin(),
        Duration::from_millis(3)
    );
    if std::env::var_os("DUALQUAT_HELPER_SPIN_US").is_none() {
        assert_eq!(e.helper_spin(), Duration::from_micros(200));
    }
    let q = DualQuat::from_translation(glam::Vec3::X);
    let mut p = Points::zeros(100_000);
    // When the call started (a helper's spin starts after the blocks it ran, so no earlier).
    let mut call = |spin: Duration| {
        let start = Instant::now();
        e.with_helper_spin(spin)
            .transform_points_in_place(&q, &mut p)
            .unwrap();
        start
    };
    call(Duration::ZERO);
    if helper_states().is_empty() {
        // One core (or RAYON_NUM_THREADS=1): no helper threads, nothing spins.
        assert_eq!(
            std::thread::available_parallelism().map_or(1, usize::from),
            1,
            "a split call on a machine of several cores started no helper"
        );
        return;
    }
    let asleep = || {
        let s = helper_states();
        !s.is_empty() && s.iter().all(|&c| c == 'S')
    };
    let wait_asleep = |from: Instant| -> Duration {
        while !asleep() {
            assert!(
                from.elapsed() < Duration::from_secs(10),
                "helpers still awake: {:?}",
                helper_states()
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        from.elapsed()
    };
    // Spin 0: asleep soon (within seconds even on a busy machine).
    wait_asleep(call(Duration::ZERO));
    // Spin 400 ms: never asleep before it has passed; asleep after.
    let spin = Duration::from_millis(400);
    let start = call(spin);
    std::thread::sleep(Duration::from_millis(50));
    let states = helper_states();
    if start.elapsed() < Duration::from_millis(300) {
        assert!(states.iter().all(|&c| c == 'R'), "{states:?}");
    }
    let slept = wait_asleep(start);
    assert!(
        slept >= spin,
        "asleep after {slept:?}, the spin is {spin:?}"
    );
    // And 0 again: asleep soon, not 400 ms later.
    let start = call(Duration::ZERO);
    let slept = wait_asleep(start);
    assert!(slept < Duration::from_secs(5), "{slept:?}");
}
