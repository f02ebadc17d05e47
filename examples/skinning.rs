//! Skin a glTF model (or the built-in twisted cylinder) with LBS or DQS.
//!
//! ```text
//! cargo run --release --example skinning -- MODEL.{gltf,glb} --animation NAME_OR_INDEX \
//!     --time SECONDS --method lbs|dqs --obj OUT.obj [--png OUT.png] [--node NAME_OR_INDEX]
//! cargo run --release --example skinning [-- --png OUT.png]   # the built-in cylinder
//! cargo run --release --example skinning -- MODEL --instances N [--method lbs|dqs] \
//!     [--animation NAME_OR_INDEX] [--frames F] [--spin-us US]  # a game's frame loop
//! ```
//!
//! `--renormalize` divides each vertex's weights by their sum when loading (off: as stored);
//! `--keep-largest-four` keeps the 4 largest influences of a vertex that has more (and
//! renormalises them; off: such a vertex is an error). Every node with a mesh and a skin is
//! skinned and drawn (instances sharing a skin share its palette); `--node NAME_OR_INDEX`
//! picks one: a node's exact name, else its index in the file's `nodes`.
//! NAME_OR_INDEX is an animation's exact name, else its decimal index (without
//! `--animation`: the rest pose). OUT.obj gets one `v x y z` line per vertex (world space,
//! primitive order then vertex order, shortest round-trip digits) and the triangles as `f`
//! lines. Without MODEL, a cylinder of 3 joints whose middle joint twists by 150° and bends by
//! 40° is drawn with LBS and DQS side by side (default `skinning_cylinder.png`).
//!
//! `--instances N` runs a frame loop of N characters, each with every instance of every
//! model of the file (each model its own animation time, cursor, local pose and palette;
//! the animation given, else the model's animations in turn; `--node` picks one instance),
//! skinning positions and normals (computed from the triangles when the file has none)
//! into one stride-8 float vertex buffer per instance. Four ways, their frames interleaved:
//! step by step (`sample_batch`, `*_palettes_batch`, `skin_*_batch`: three splits a model)
//! and in one call a model (`Model::frame_{lbs,dqs}_batch`: one split), each serial and
//! parallel. It prints the median ms a frame (and of each step), the allocations a frame,
//! and whether the four outputs agree bit for bit. `--spin-us US`: the parallel engines'
//! helper threads spin US µs after each call (`Engine::with_helper_spin`; default 200, or
//! `DUALQUAT_HELPER_SPIN_US`); the loop sleeps 500 µs between frames.

use dualquat::skinning::gltf::{Cursor, FrameItem, FrameMesh, LoadOptions, Model, SampleItem};
use dualquat::skinning::{
    demo, BatchItem, DqPalette, MatrixPalette, OutputLayout, PaletteItem, Skin, Trs,
};
use dualquat::{Engine, Points};
use glam::{Affine3A, Mat3, Vec3};
use std::process::ExitCode;
use std::time::Instant;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Transform};

const USAGE: &str = "usage: skinning MODEL.{gltf,glb} --animation NAME_OR_INDEX --time SECONDS \
                     --method lbs|dqs --obj OUT.obj [--png OUT.png] [--node NAME_OR_INDEX]\n       skinning MODEL --instances N [--method lbs|dqs] [--animation NAME_OR_INDEX] [--frames F] [--spin-us US]   (frame loop)\n       skinning [--png OUT.png]   (built-in twisted cylinder, LBS and DQS side by side)";

#[path = "../tests/alloc_count/mod.rs"]
mod alloc_count;
use alloc_count::allocations;

#[derive(Default)]
struct Args {
    model: Option<String>,
    animation: Option<String>,
    time: f32,
    method: Option<String>,
    obj: Option<String>,
    png: Option<String>,
    instances: Option<usize>,
    frames: Option<usize>,
    spin_us: Option<u64>,
    renormalize: bool,
    keep_largest_four: bool,
    node: Option<String>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args::default();
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        let mut val = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match s.as_str() {
            "--animation" => a.animation = Some(val("--animation")?),
            "--time" => {
                let v = val("--time")?;
                a.time = v
                    .parse()
                    .ok()
                    .filter(|t: &f32| t.is_finite())
                    .ok_or(format!("--time: `{v}` is not a finite number"))?;
            }
            "--instances" => {
                let v = val("--instances")?;
                a.instances = Some(
                    v.parse()
                        .ok()
                        .filter(|&n: &usize| n > 0)
                        .ok_or(format!("--instances: `{v}` is not a positive integer"))?,
                );
            }
            "--frames" => {
                let v = val("--frames")?;
                a.frames = Some(
                    v.parse()
                        .ok()
                        .filter(|&n: &usize| n > 0)
                        .ok_or(format!("--frames: `{v}` is not a positive integer"))?,
                );
            }
            "--spin-us" => {
                let v = val("--spin-us")?;
                a.spin_us = Some(
                    v.parse()
                        .map_err(|_| format!("--spin-us: `{v}` is not a whole number"))?,
                );
            }
            "--method" => a.method = Some(val("--method")?),
            "--obj" => a.obj = Some(val("--obj")?),
            "--png" => a.png = Some(val("--png")?),
            "--renormalize" => a.renormalize = true,
            "--keep-largest-four" => a.keep_largest_four = true,
            "--node" => a.node = Some(val("--node")?),
            "-h" | "--help" => return Err(String::new()),
            _ if s.starts_with("--") => return Err(format!("unknown option {s}")),
            _ if a.model.is_none() => a.model = Some(s),
            _ => return Err(format!("unexpected argument {s}")),
        }
    }
    Ok(a)
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("error: {e}");
            }
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    let r = if args.model.is_some() && args.instances.is_some() {
        run_instances(&args)
    } else if args.instances.is_some() {
        Err("--instances needs a MODEL".into())
    } else if args.model.is_some() {
        run_model(&args)
    } else {
        run_cylinder(&args)
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Skins `skin` with `method`; the positions.
fn skin_with(
    skin: &Skin,
    mats: &[Affine3A],
    method: &str,
) -> Result<Vec<Vec3>, Box<dyn std::error::Error>> {
    let engine = Engine::new();
    let mut out = Points::zeros(skin.len());
    match method {
        "lbs" => engine.skin_lbs(skin, &MatrixPalette::from_affines(mats), &mut out, None)?,
        "dqs" => engine.skin_dqs(skin, &DqPalette::from_affines(mats)?, &mut out, None)?,
        m => return Err(format!("--method must be lbs or dqs, not `{m}`").into()),
    }
    Ok(out.to_vec3s())
}

fn run_model(a: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let path = a.model.as_deref().expect("checked");
    let method = a
        .method
        .as_deref()
        .ok_or("--method lbs|dqs is required with a MODEL")?;
    let obj = a
        .obj
        .as_deref()
        .ok_or("--obj OUT.obj is required with a MODEL")?;
    let models = load_models(a)?;
    let anim = a
        .animation
        .as_deref()
        .map(|k| find_animation(&models[0], k))
        .transpose()?;
    // Every instance (or the one --node picks), skinned by its model's palette, in one
    // vertex list.
    let (mut v, mut tris) = (Vec::new(), Vec::new());
    let mut joints = 0;
    for model in &models {
        let mats = model.joint_matrices(anim, a.time);
        joints += model.joint_count();
        for inst in model.instances() {
            let base = u32::try_from(v.len())?;
            tris.extend(inst.triangles().iter().map(|t| t.map(|k| k + base)));
            v.extend(skin_with(inst.skin(), &mats, method)?);
        }
    }
    write_obj(obj, &v, &tris)?;
    println!(
        "{path}: {} skinned node(s) of {} skin(s), {} vertices, {joints} joints, {} by {method} at t = {} s -> {obj}",
        models.iter().map(|m| m.instances().len()).sum::<usize>(),
        models.len(),
        v.len(),
        anim.map_or("rest pose".to_string(), |i| format!(
            "animation {i} ({})",
            models[0].animations()[i].name.as_deref().unwrap_or("unnamed")
        )),
        a.time
    );
    if let Some(png) = a.png.as_deref() {
        let mut pm = Pixmap::new(800, 800).ok_or("pixmap")?;
        pm.fill(Color::from_rgba8(250, 250, 247, 255));
        let view = view_matrix(30.0, -15.0);
        let flat = vec![[200u8, 120, 70]; tris.len()];
        draw_mesh(
            &mut pm,
            &v,
            &tris,
            &flat,
            view,
            fit(&v, view),
            (0.0, 0.0, 800.0, 800.0),
        );
        save_png(&pm, png)?;
        println!("picture -> {png}");
    }
    Ok(())
}

/// The models of every skinned node of `a.model` (one per glTF skin, each with the nodes
/// using it as instances), or, with `--node NAME_OR_INDEX`, the one model holding only that
/// node.
fn load_models(a: &Args) -> Result<Vec<Model>, Box<dyn std::error::Error>> {
    let options = LoadOptions {
        renormalize: a.renormalize,
        keep_largest_four: a.keep_largest_four,
    };
    let models = Model::load_all(a.model.as_deref().expect("checked"), &options)?;
    Ok(match a.node.as_deref() {
        Some(key) => vec![Model::pick(models, key)?],
        None => models,
    })
}

/// The model's animation named or numbered `key`, or an error listing them.
fn find_animation(model: &Model, k: &str) -> Result<usize, String> {
    model.find_animation(k).ok_or_else(|| {
        let names: Vec<String> = model
            .animations()
            .iter()
            .enumerate()
            .map(|(i, x)| format!("{i}: {}", x.name.as_deref().unwrap_or("(unnamed)")))
            .collect();
        format!("no animation `{k}` (the model has: {})", names.join(", "))
    })
}

/// Area-weighted vertex normals of a triangle mesh (`+Y` where a vertex has no triangle).
fn vertex_normals(p: &[Vec3], tris: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; p.len()];
    for t in tris {
        let [a, b, c] = t.map(|k| p[k as usize]);
        let f = (b - a).cross(c - a);
        for &k in t {
            n[k as usize] += f;
        }
    }
    n.into_iter().map(|v| v.normalize_or(Vec3::Y)).collect()
}

/// One character's pose state for one model (skin) of the file, allocated once.
struct Character {
    cursor: Option<Cursor>,
    phase: f32,
    local: Vec<Trs>,
    lbs: MatrixPalette,
    dqs: DqPalette,
}

/// The characters of one way of running the frame: per model, each character's pose state
/// and its vertex buffers (one per instance of the model: `outs[c * instances + k]`), and
/// the item lists kept between frames.
struct Set {
    chars: Vec<Vec<Character>>,
    outs: Vec<Vec<Vec<f32>>>,
    lists: Lists,
}

/// The same allocation, emptied, for items of another lifetime: the items borrow the
/// characters for one frame only, and the list is kept for the next (std collects a
/// `Vec`'s `into_iter` of a same-sized type into the same allocation; the allocation count
/// printed would show it if it did not).
fn recycle<T, U>(mut v: Vec<T>) -> Vec<U> {
    v.clear();
    v.into_iter().map(|_| unreachable!("emptied")).collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The item lists of one set's frames, kept between frames (see [`recycle`]).
#[derive(Default)]
struct Lists {
    sample: Vec<SampleItem<'static>>,
    lbs_pal: Vec<PaletteItem<'static, MatrixPalette>>,
    dqs_pal: Vec<PaletteItem<'static, DqPalette>>,
    lbs: Vec<BatchItem<'static, MatrixPalette>>,
    dqs: Vec<BatchItem<'static, DqPalette>>,
    meshes: Vec<FrameMesh<'static>>,
    frame_lbs: Vec<FrameItem<'static, 'static, MatrixPalette>>,
    frame_dqs: Vec<FrameItem<'static, 'static, DqPalette>>,
}

/// What the frame loop runs on: the models, each instance's skin (with normals), the layout.
struct Scene {
    models: Vec<Model>,
    skins: Vec<Vec<Skin>>,
    layout: OutputLayout,
    lbs: bool,
}

/// One frame at time `t`, step by step: per model, sampling, palettes and skinning, each one
/// batch call (three splits a model); the three times in ms.
fn frame_steps(
    engine: &Engine,
    sc: &Scene,
    set: &mut Set,
    t: f32,
) -> Result<[f64; 3], dualquat::Error> {
    let mut ms = [0.0; 3];
    let since = |a: Instant| a.elapsed().as_secs_f64() * 1e3;
    let lists = &mut set.lists;
    for (((model, skins), chars), outs) in sc
        .models
        .iter()
        .zip(&sc.skins)
        .zip(&mut set.chars)
        .zip(&mut set.outs)
    {
        let (sk, ni) = (model.skeleton(), skins.len());
        let c0 = Instant::now();
        let mut items: Vec<SampleItem<'_>> = recycle(std::mem::take(&mut lists.sample));
        for x in chars.iter_mut() {
            match x.cursor.as_mut() {
                Some(c) => items.push(SampleItem {
                    time: t + x.phase,
                    cursor: c,
                    local: &mut x.local,
                }),
                None => x.local.copy_from_slice(sk.rest_pose()),
            }
        }
        model.sample_batch(engine, &mut items)?;
        lists.sample = recycle(items);
        ms[0] += since(c0);
        let c1 = Instant::now();
        macro_rules! palettes {
            ($list:ident, $pal:ident, $batch:ident) => {{
                let mut items = recycle(std::mem::take(&mut lists.$list));
                items.extend(chars.iter_mut().map(|x| PaletteItem {
                    local: &x.local,
                    palette: &mut x.$pal,
                }));
                engine.$batch(sk, &mut items)?;
                lists.$list = recycle(items);
            }};
        }
        if sc.lbs {
            palettes!(lbs_pal, lbs, matrix_palettes_batch);
        } else {
            palettes!(dqs_pal, dqs, dq_palettes_batch);
        }
        ms[1] += since(c1);
        let c2 = Instant::now();
        let outs = outs.iter_mut().enumerate();
        macro_rules! skinning {
            ($list:ident, $pal:ident, $batch:ident) => {{
                let mut items = recycle(std::mem::take(&mut lists.$list));
                items.extend(outs.map(|(i, o)| BatchItem {
                    palette: &chars[i / ni].$pal,
                    skin: &skins[i % ni],
                    out: o,
                }));
                engine.$batch(&mut items, &sc.layout)?;
                lists.$list = recycle(items);
            }};
        }
        if sc.lbs {
            skinning!(lbs, lbs, skin_lbs_batch);
        } else {
            skinning!(dqs, dqs, skin_dqs_batch);
        }
        ms[2] += since(c2);
    }
    Ok(ms)
}

/// One frame at time `t` in one call a model (`Model::frame_{lbs,dqs}_batch`: sampling,
/// palette and skinning of each character on one thread, one split); the time in ms.
fn frame_one_split(
    engine: &Engine,
    sc: &Scene,
    set: &mut Set,
    t: f32,
) -> Result<f64, dualquat::Error> {
    let c0 = Instant::now();
    let lists = &mut set.lists;
    for (((model, skins), chars), outs) in sc
        .models
        .iter()
        .zip(&sc.skins)
        .zip(&mut set.chars)
        .zip(&mut set.outs)
    {
        let ni = skins.len();
        let mut meshes: Vec<FrameMesh<'_>> = recycle(std::mem::take(&mut lists.meshes));
        meshes.extend(outs.iter_mut().enumerate().map(|(i, o)| FrameMesh {
            skin: &skins[i % ni],
            out: o,
        }));
        let mut rest = &mut meshes[..];
        macro_rules! items {
            ($list:ident, $pal:ident) => {{
                let mut items = recycle(std::mem::take(&mut lists.$list));
                for x in chars.iter_mut() {
                    let (mine, r) = std::mem::take(&mut rest).split_at_mut(ni);
                    rest = r;
                    items.push(FrameItem {
                        time: t + x.phase,
                        cursor: x.cursor.as_mut(),
                        local: &mut x.local,
                        palette: &mut x.$pal,
                        meshes: mine,
                    });
                }
                items
            }};
        }
        if sc.lbs {
            let mut items = items!(frame_lbs, lbs);
            model.frame_lbs_batch(engine, &mut items, &sc.layout)?;
            lists.frame_lbs = recycle(items);
        } else {
            let mut items = items!(frame_dqs, dqs);
            model.frame_dqs_batch(engine, &mut items, &sc.layout)?;
            lists.frame_dqs = recycle(items);
        }
        lists.meshes = recycle(meshes);
    }
    Ok(c0.elapsed().as_secs_f64() * 1e3)
}

fn run_instances(a: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let path = a.model.as_deref().expect("checked");
    let n = a.instances.expect("checked");
    let frames = a.frames.unwrap_or(300);
    let method = a.method.as_deref().unwrap_or("dqs");
    if method != "lbs" && method != "dqs" {
        return Err(format!("--method must be lbs or dqs, not `{method}`").into());
    }
    let models = load_models(a)?;
    // Every instance of every model, with normals (from its triangles where the file has none).
    let mut skins = Vec::new();
    for m in &models {
        let mut v = Vec::new();
        for inst in m.instances() {
            let s = inst.skin();
            v.push(match s.normals() {
                Some(_) => s.clone(),
                None => s
                    .clone()
                    .with_normals(&vertex_normals(&s.positions().to_vec3s(), inst.triangles()))?,
            });
        }
        skins.push(v);
    }
    let anims = models
        .iter()
        .map(|m| {
            a.animation
                .as_deref()
                .map(|k| find_animation(m, k))
                .transpose()
        })
        .collect::<Result<Vec<_>, _>>()?;
    let sc = Scene {
        models,
        skins,
        layout: OutputLayout::POSITION_NORMAL_8,
        lbs: method == "lbs",
    };
    let make = || -> Result<Set, dualquat::Error> {
        let (mut chars, mut outs) = (Vec::new(), Vec::new());
        for ((m, skins), anim) in sc.models.iter().zip(&sc.skins).zip(&anims) {
            let sk = m.skeleton();
            let count = m.animations().len();
            let ident = vec![Affine3A::IDENTITY; sk.palette_len()];
            chars.push(
                (0..n)
                    .map(|i| {
                        let which = anim.or((count > 0).then_some(i % count.max(1)));
                        Ok(Character {
                            cursor: which.and_then(|w| m.cursor(w)),
                            phase: 0.37 * i as f32,
                            local: vec![Trs::IDENTITY; sk.len()],
                            lbs: MatrixPalette::from_affines(&ident),
                            dqs: DqPalette::from_affines(&ident)?,
                        })
                    })
                    .collect::<Result<Vec<_>, dualquat::Error>>()?,
            );
            outs.push(
                (0..n)
                    .flat_map(|_| skins.iter().map(|s| vec![0.0; s.len() * sc.layout.stride]))
                    .collect(),
            );
        }
        Ok(Set {
            chars,
            outs,
            lists: Lists::default(),
        })
    };
    // Four sets of characters, their frames interleaved at the same animation time, so every
    // way sees the same machine: step by step and in one call, each serial and parallel.
    let par = match a.spin_us {
        Some(us) => Engine::new().with_helper_spin(std::time::Duration::from_micros(us)),
        None => Engine::new(),
    };
    let ways = [
        ("steps, serial", Engine::new().serial(), false),
        ("steps, parallel", par, false),
        ("one call, serial", Engine::new().serial(), true),
        ("one call, parallel", par, true),
    ];
    let mut sets = Vec::new();
    for _ in &ways {
        sets.push(make()?);
    }
    let meshes: usize = sc.skins.iter().map(Vec::len).sum();
    let vertices: usize = sc.skins.iter().flatten().map(Skin::len).sum();
    println!(
        "{path}: {n} characters x {} skin(s), {meshes} mesh(es), {vertices} vertices and {} joints a character, {method} with normals into a stride-{} \
         float buffer, {frames} frames, four ways interleaved ({} backend, helper spin {:?})",
        sc.models.len(),
        sc.models.iter().map(|m| m.skeleton().palette_len()).sum::<usize>(),
        sc.layout.stride,
        Engine::new().backend(),
        par.helper_spin()
    );
    let mut ts: Vec<[Vec<f64>; 4]> = (0..ways.len()).map(|_| Default::default()).collect();
    let mut allocs = [0usize; 4];
    let mut same = true;
    for f in 0..frames + 10 {
        let t = f as f32 / 60.0;
        for (k, (_, engine, one)) in ways.iter().enumerate() {
            let a0 = allocations();
            let c = if *one {
                let ms = frame_one_split(engine, &sc, &mut sets[k], t)?;
                [f64::NAN, f64::NAN, f64::NAN, ms]
            } else {
                let c = frame_steps(engine, &sc, &mut sets[k], t)?;
                [c[0], c[1], c[2], c.iter().sum()]
            };
            let used = allocations() - a0;
            if f >= 10 {
                allocs[k] += used;
                for (i, v) in c.into_iter().enumerate() {
                    ts[k][i].push(v);
                }
            }
            // Idle time between frames, as a game has (the engine's workers may sleep).
            std::thread::sleep(std::time::Duration::from_micros(500));
        }
        let bits = |s: &Set| -> Vec<u32> {
            s.outs
                .iter()
                .flatten()
                .flatten()
                .map(|v| v.to_bits())
                .collect()
        };
        let b0 = bits(&sets[0]);
        same &= sets[1..].iter().all(|s| bits(s) == b0);
    }
    println!("| way | sampling ms | palettes ms | skinning ms | frame ms | allocations a frame |");
    println!("|---|---|---|---|---|---|");
    let mut frame_ms = [0.0; 4];
    for (k, (name, _, _)) in ways.iter().enumerate() {
        let m: Vec<f64> = ts[k].iter_mut().map(|v| median(v)).collect();
        frame_ms[k] = m[3];
        let cell = |x: f64| {
            if x.is_nan() {
                "-".to_string()
            } else {
                format!("{x:.3}")
            }
        };
        println!(
            "| {name} | {} | {} | {} | {:.3} | {:.1} |",
            cell(m[0]),
            cell(m[1]),
            cell(m[2]),
            m[3],
            allocs[k] as f64 / frames as f64
        );
    }
    println!(
        "parallel frame: steps {:.2}x their serial frame, one call {:.2}x its serial frame; one call parallel {:.2}x the steps parallel (medians of {frames} frames)",
        frame_ms[0] / frame_ms[1],
        frame_ms[2] / frame_ms[3],
        frame_ms[1] / frame_ms[3]
    );
    if !sc.lbs {
        let (skin, chars) = (&sc.skins[0][0], &sets[1].chars[0]);
        let coherent = chars.iter().filter(|x| x.dqs.is_coherent()).count();
        // Whether the palette would need no sign flip on this skin: every pair of joints
        // that share a vertex (with non-zero weights) in one hemisphere.
        let mut pairs = std::collections::BTreeSet::new();
        for i in 0..skin.len() {
            let used: Vec<usize> = (0..skin.influences())
                .map(|s| skin.influence(i, s))
                .filter(|&(_, w)| w > 0.0)
                .map(|(j, _)| j)
                .collect();
            for (k, &a) in used.iter().enumerate() {
                for &b in &used[k + 1..] {
                    pairs.insert((a.min(b), a.max(b)));
                }
            }
        }
        // In the table's signs (each joint canonical to joint 0's hemisphere).
        let by_skin = chars
            .iter()
            .filter(|x| {
                let q = x.dqs.dual_quats();
                let r0 = q[0].real;
                let c = |j: usize| q[j].real * q[j].real.dot(r0).signum();
                pairs.iter().all(|&(a, b)| c(a).dot(c(b)) > 1e-4)
            })
            .count();
        println!(
            "coherent DQ palettes of the first skin in the last frame (DQS without per-vertex sign alignment): \
             {coherent} of {n}; coherent over the {} joint pairs that share a vertex of its first mesh: {by_skin} of {n}",
            pairs.len()
        );
    }
    let finite = sets
        .iter()
        .all(|s| s.outs.iter().flatten().flatten().all(|v| v.is_finite()));
    println!(
        "every skinned value finite: {finite}; all four ways' outputs equal, bit for bit: {same}"
    );
    Ok(())
}

fn run_cylinder(a: &Args) -> Result<(), Box<dyn std::error::Error>> {
    if a.obj.is_some() || a.method.is_some() || a.animation.is_some() {
        return Err("--method/--obj/--animation need a MODEL (without one: the cylinder picture, --png only)".into());
    }
    let png = a.png.as_deref().unwrap_or("skinning_cylinder.png");
    let c = demo::cylinder(61, 48);
    let skin = c.skin()?;
    let mats = demo::cylinder_pose(150.0, 40.0);
    let lbs = skin_with(&skin, &mats, "lbs")?;
    let dqs = skin_with(&skin, &mats, "dqs")?;
    // Stripes along the cylinder show the twist.
    let colors: Vec<[u8; 3]> = (0..c.triangles.len())
        .map(|t| {
            let seg = (t / 2) % c.segments;
            if (seg / 4).is_multiple_of(2) {
                [70, 120, 200]
            } else {
                [230, 190, 80]
            }
        })
        .collect();
    let (w, h) = (1400u32, 760u32);
    let mut pm = Pixmap::new(w, h).ok_or("pixmap")?;
    pm.fill(Color::from_rgba8(250, 250, 247, 255));
    let view = view_matrix(25.0, -20.0);
    let both: Vec<Vec3> = lbs.iter().chain(&dqs).copied().collect();
    let f = fit(&both, view);
    let half = w as f32 / 2.0;
    draw_mesh(
        &mut pm,
        &lbs,
        &c.triangles,
        &colors,
        view,
        f,
        (0.0, 60.0, half, h as f32 - 60.0),
    );
    draw_mesh(
        &mut pm,
        &dqs,
        &c.triangles,
        &colors,
        view,
        f,
        (half, 60.0, half, h as f32 - 60.0),
    );
    draw_label(&mut pm, "LBS", half / 2.0, 20.0, 8.0);
    draw_label(&mut pm, "DQS", half * 1.5, 20.0, 8.0);
    save_png(&pm, png)?;
    for (name, v) in [("LBS", &lbs), ("DQS", &dqs)] {
        let (lo, hi) = ring_radius_range(v, c.rings, c.segments);
        println!(
            "{name}: ring radius {lo:.3} .. {hi:.3} (bind pose {:.3})",
            demo::RADIUS
        );
    }
    println!("twisted cylinder (150° twist, 40° bend), LBS | DQS -> {png}");
    Ok(())
}

/// The smallest and largest mean distance of a ring's vertices from the ring's centroid.
fn ring_radius_range(v: &[Vec3], rings: usize, segs: usize) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    for r in 0..rings {
        let ring = &v[r * segs..(r + 1) * segs];
        let c = ring.iter().copied().sum::<Vec3>() / segs as f32;
        let rad = ring.iter().map(|p| p.distance(c)).sum::<f32>() / segs as f32;
        lo = lo.min(rad);
        hi = hi.max(rad);
    }
    (lo, hi)
}

fn write_obj(path: &str, v: &[Vec3], tris: &[[u32; 3]]) -> std::io::Result<()> {
    use std::io::Write;
    let tmp = format!("{path}.tmp{}", std::process::id());
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        writeln!(
            f,
            "# skinned by dualquat: {} vertices, world space",
            v.len()
        )?;
        for p in v {
            // `{}` on f32 prints the shortest digits that read back to the same float.
            writeln!(f, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for t in tris {
            writeln!(f, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        f.flush()?;
    }
    std::fs::rename(&tmp, path)
}

fn save_png(pm: &Pixmap, path: &str) -> Result<(), Box<dyn std::error::Error>> {
    let tmp = format!("{path}.tmp{}", std::process::id());
    pm.save_png(&tmp)?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// A rotation about Y by `yaw`, then about X by `pitch` (degrees): world to view.
fn view_matrix(yaw: f32, pitch: f32) -> Mat3 {
    Mat3::from_rotation_x(pitch.to_radians()) * Mat3::from_rotation_y(yaw.to_radians())
}

/// Centre and half-extent of the view-space bounding box (x, y).
fn fit(v: &[Vec3], view: Mat3) -> (Vec3, f32) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in v.iter().filter(|p| p.is_finite()) {
        let q = view * *p;
        lo = lo.min(q);
        hi = hi.max(q);
    }
    let c = (lo + hi) * 0.5;
    let e = ((hi - lo) * 0.5).truncate().max_element().max(1e-6);
    (c, e)
}

/// Flat-shaded triangles, painter's order (far first), orthographic, into `rect`.
fn draw_mesh(
    pm: &mut Pixmap,
    v: &[Vec3],
    tris: &[[u32; 3]],
    colors: &[[u8; 3]],
    view: Mat3,
    (c, e): (Vec3, f32),
    (x0, y0, w, h): (f32, f32, f32, f32),
) {
    let s = 0.45 * w.min(h) / e;
    let q: Vec<Vec3> = v.iter().map(|p| view * *p - c).collect();
    let mut order: Vec<(f32, usize)> = tris
        .iter()
        .enumerate()
        .filter(|(_, t)| t.iter().all(|&k| q[k as usize].is_finite()))
        .map(|(i, t)| (t.iter().map(|&k| q[k as usize].z).sum::<f32>(), i))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0)); // +z towards the viewer: far (small z) first
    let light = Vec3::new(-0.4, 0.6, 1.0).normalize();
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    for (_, i) in order {
        let t = tris[i];
        let [a, b, d] = t.map(|k| q[k as usize]);
        let n = (b - a).cross(d - a).normalize_or_zero();
        let shade = 0.25 + 0.75 * n.dot(light).abs();
        let [r, g, bl] = colors[i].map(|x| (f32::from(x) * shade).min(255.0) as u8);
        paint.set_color_rgba8(r, g, bl, 255);
        let mut pb = PathBuilder::new();
        let px = |p: Vec3| (x0 + w / 2.0 + p.x * s, y0 + h / 2.0 - p.y * s);
        let (p0, p1, p2) = (px(a), px(b), px(d));
        pb.move_to(p0.0, p0.1);
        pb.line_to(p1.0, p1.1);
        pb.line_to(p2.0, p2.1);
        pb.close();
        if let Some(path) = pb.finish() {
            pm.fill_path(
                &path,
                &paint,
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
}

/// Draws `text` (letters B D L Q S only) in a 5x7 pixel font, centred at `cx`.
fn draw_label(pm: &mut Pixmap, text: &str, cx: f32, y: f32, px: f32) {
    const GLYPHS: [(char, [u8; 7]); 5] = [
        ('B', [0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e]),
        ('D', [0x1e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1e]),
        ('L', [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f]),
        ('Q', [0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d]),
        ('S', [0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e]),
    ];
    let mut paint = Paint::default();
    paint.set_color_rgba8(40, 40, 40, 255);
    let x0 = cx - text.len() as f32 * 6.0 * px / 2.0;
    for (k, ch) in text.chars().enumerate() {
        let Some((_, rows)) = GLYPHS.iter().find(|g| g.0 == ch) else {
            continue;
        };
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) != 0 {
                    let x = x0 + (k * 6 + col) as f32 * px;
                    if let Some(rect) = tiny_skia::Rect::from_xywh(x, y + r as f32 * px, px, px) {
                        pm.fill_rect(rect, &paint, Transform::identity(), None);
                    }
                }
            }
        }
    }
}
