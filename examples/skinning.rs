//! Skin a glTF model (or the built-in twisted cylinder) with LBS or DQS.
//!
//! ```text
//! cargo run --release --example skinning -- MODEL.{gltf,glb} --animation NAME_OR_INDEX \
//!     --time SECONDS --method lbs|dqs --obj OUT.obj [--png OUT.png] [--node NAME_OR_INDEX]
//! cargo run --release --example skinning [-- --png OUT.png]   # the built-in cylinder
//! cargo run --release --example skinning -- MODEL --instances N [--method lbs|dqs] \
//!     [--animation NAME_OR_INDEX] [--frames F]                # a game's frame loop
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
//! `--instances N` runs a frame loop of N characters (each its own animation time, cursor,
//! local pose, model space and palette; the animation given, else the model's animations in
//! turn), skinning positions and normals (computed from the triangles when the file has
//! none) into one stride-8 float vertex buffer per instance, and prints the median ms a frame
//! of sampling, palettes and skinning, serial and parallel, and the allocations a frame.

use dualquat::skinning::gltf::{Cursor, LoadOptions, Model, SampleItem};
use dualquat::skinning::{
    demo, BatchItem, DqPalette, MatrixPalette, OutputLayout, PaletteItem, Skin, Trs,
};
use dualquat::{Engine, Points};
use glam::{Affine3A, Mat3, Vec3};
use std::process::ExitCode;
use std::time::Instant;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Transform};

const USAGE: &str = "usage: skinning MODEL.{gltf,glb} --animation NAME_OR_INDEX --time SECONDS \
                     --method lbs|dqs --obj OUT.obj [--png OUT.png] [--node NAME_OR_INDEX]\n       skinning MODEL --instances N [--method lbs|dqs] [--animation NAME_OR_INDEX] [--frames F]   (frame loop)\n       skinning [--png OUT.png]   (built-in twisted cylinder, LBS and DQS side by side)";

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

/// One character of the frame loop: everything it needs, allocated once.
struct Instance {
    cursor: Option<Cursor>,
    phase: f32,
    local: Vec<Trs>,
    lbs: MatrixPalette,
    dqs: DqPalette,
    out: Vec<f32>,
}

/// The same allocation, emptied, for items of another lifetime: the items borrow the
/// instances for one frame only, and the list is kept for the next (std collects a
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

/// The item lists of one engine's frames, kept between frames (see [`recycle`]).
#[derive(Default)]
struct Lists {
    sample: Vec<SampleItem<'static>>,
    lbs_pal: Vec<PaletteItem<'static, MatrixPalette>>,
    dqs_pal: Vec<PaletteItem<'static, DqPalette>>,
    lbs: Vec<BatchItem<'static, MatrixPalette>>,
    dqs: Vec<BatchItem<'static, DqPalette>>,
}

/// One frame of `inst` at time `t`: sampling, palettes and skinning, each one batch call;
/// the three times in ms.
#[allow(
    clippy::too_many_arguments,
    reason = "the frame loop's state, passed as it is"
)]
fn frame(
    engine: &Engine,
    model: &Model,
    skin: &Skin,
    layout: &OutputLayout,
    lbs: bool,
    inst: &mut [Instance],
    lists: &mut Lists,
    t: f32,
) -> Result<[f64; 3], dualquat::Error> {
    let sk = model.skeleton();
    let c0 = Instant::now();
    let mut items: Vec<SampleItem<'_>> = recycle(std::mem::take(&mut lists.sample));
    for x in inst.iter_mut() {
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
    let c1 = Instant::now();
    if lbs {
        let mut items = recycle(std::mem::take(&mut lists.lbs_pal));
        items.extend(inst.iter_mut().map(|x| PaletteItem {
            local: &x.local,
            palette: &mut x.lbs,
        }));
        engine.matrix_palettes_batch(sk, &mut items)?;
        lists.lbs_pal = recycle(items);
    } else {
        let mut items = recycle(std::mem::take(&mut lists.dqs_pal));
        items.extend(inst.iter_mut().map(|x| PaletteItem {
            local: &x.local,
            palette: &mut x.dqs,
        }));
        engine.dq_palettes_batch(sk, &mut items)?;
        lists.dqs_pal = recycle(items);
    }
    let c2 = Instant::now();
    if lbs {
        let mut items = recycle(std::mem::take(&mut lists.lbs));
        items.extend(inst.iter_mut().map(|x| BatchItem {
            palette: &x.lbs,
            skin,
            out: &mut x.out,
        }));
        engine.skin_lbs_batch(&mut items, layout)?;
        lists.lbs = recycle(items);
    } else {
        let mut items = recycle(std::mem::take(&mut lists.dqs));
        items.extend(inst.iter_mut().map(|x| BatchItem {
            palette: &x.dqs,
            skin,
            out: &mut x.out,
        }));
        engine.skin_dqs_batch(&mut items, layout)?;
        lists.dqs = recycle(items);
    }
    let c3 = Instant::now();
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    Ok([ms(c0, c1), ms(c1, c2), ms(c2, c3)])
}

fn run_instances(a: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let path = a.model.as_deref().expect("checked");
    let n = a.instances.expect("checked");
    let frames = a.frames.unwrap_or(300);
    let method = a.method.as_deref().unwrap_or("dqs");
    if method != "lbs" && method != "dqs" {
        return Err(format!("--method must be lbs or dqs, not `{method}`").into());
    }
    let model = Model::load_with(
        path,
        &LoadOptions {
            renormalize: a.renormalize,
            ..LoadOptions::default()
        },
    )?;
    let sk = model.skeleton();
    let skin = match model.skin().normals() {
        Some(_) => model.skin().clone(),
        None => model.skin().clone().with_normals(&vertex_normals(
            &model.skin().positions().to_vec3s(),
            model.triangles(),
        ))?,
    };
    let anim = a
        .animation
        .as_deref()
        .map(|k| find_animation(&model, k))
        .transpose()?;
    let count = model.animations().len();
    let layout = OutputLayout::POSITION_NORMAL_8;
    let ident = vec![Affine3A::IDENTITY; sk.palette_len()];
    let make = || -> Result<Vec<Instance>, dualquat::Error> {
        (0..n)
            .map(|i| {
                let which = anim.or((count > 0).then_some(i % count.max(1)));
                Ok(Instance {
                    cursor: which.and_then(|w| model.cursor(w)),
                    phase: 0.37 * i as f32,
                    local: vec![Trs::IDENTITY; sk.len()],
                    lbs: MatrixPalette::from_affines(&ident),
                    dqs: DqPalette::from_affines(&ident)?,
                    out: vec![0.0; skin.len() * layout.stride],
                })
            })
            .collect()
    };
    // One set of characters per engine, the two engines' frames interleaved (serial, then
    // parallel, at the same animation time), so both see the same machine.
    let engines = [
        ("serial", Engine::new().serial()),
        ("parallel", Engine::new()),
    ];
    let mut sets = [make()?, make()?];
    let mut lists: [Lists; 2] = Default::default();
    println!(
        "{path}: {n} instances x {} vertices, {} joints, {method} with normals into a stride-{} \
         float buffer, {frames} frames, serial and parallel interleaved ({} backend)",
        skin.len(),
        sk.palette_len(),
        layout.stride,
        Engine::new().backend()
    );
    let lbs = method == "lbs";
    let mut ts: [[Vec<f64>; 4]; 2] = Default::default();
    let mut allocs = [0usize; 2];
    let mut same = true;
    for f in 0..frames + 10 {
        let t = f as f32 / 60.0;
        for (k, (_, engine)) in engines.iter().enumerate() {
            let a0 = allocations();
            let c = frame(
                engine,
                &model,
                &skin,
                &layout,
                lbs,
                &mut sets[k],
                &mut lists[k],
                t,
            )?;
            let used = allocations() - a0;
            if f >= 10 {
                allocs[k] += used;
                for (i, v) in c.into_iter().chain([c.iter().sum()]).enumerate() {
                    ts[k][i].push(v);
                }
            }
            // Idle time between frames, as a game has (the engine's workers may sleep).
            std::thread::sleep(std::time::Duration::from_micros(500));
        }
        same &= sets[0].iter().zip(&sets[1]).all(|(x, y)| {
            x.out
                .iter()
                .map(|v| v.to_bits())
                .eq(y.out.iter().map(|v| v.to_bits()))
        });
    }
    println!(
        "| engine | sampling ms | palettes ms | skinning ms | frame ms | allocations a frame |"
    );
    println!("|---|---|---|---|---|---|");
    let mut frame_ms = [0.0; 2];
    for (k, (name, _)) in engines.iter().enumerate() {
        let m: Vec<f64> = ts[k].iter_mut().map(|v| median(v)).collect();
        frame_ms[k] = m[3];
        println!(
            "| {name} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} |",
            m[0],
            m[1],
            m[2],
            m[3],
            allocs[k] as f64 / frames as f64
        );
    }
    println!(
        "parallel frame: {:.2}x the serial one (medians of {frames} frames)",
        frame_ms[0] / frame_ms[1]
    );
    if !lbs {
        let coherent = sets[1].iter().filter(|x| x.dqs.is_coherent()).count();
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
        let by_skin = sets[1]
            .iter()
            .filter(|x| {
                let q = x.dqs.dual_quats();
                let r0 = q[0].real;
                let c = |j: usize| q[j].real * q[j].real.dot(r0).signum();
                pairs.iter().all(|&(a, b)| c(a).dot(c(b)) > 1e-4)
            })
            .count();
        println!(
            "coherent DQ palettes in the last frame (DQS without per-vertex sign alignment): \
             {coherent} of {n}; coherent over the {} joint pairs that share a vertex: {by_skin} of {n}",
            pairs.len()
        );
    }
    let finite = sets
        .iter()
        .all(|s| s.iter().all(|x| x.out.iter().all(|v| v.is_finite())));
    println!("every skinned value finite: {finite}; parallel output = serial output, bit for bit: {same}");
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
