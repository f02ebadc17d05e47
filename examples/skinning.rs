//! Skin a glTF model (or the built-in twisted cylinder) with LBS or DQS.
//!
//! ```text
//! cargo run --release --example skinning -- MODEL.{gltf,glb} --animation NAME_OR_INDEX \
//!     --time SECONDS --method lbs|dqs --obj OUT.obj [--png OUT.png]
//! cargo run --release --example skinning [-- --png OUT.png]   # the built-in cylinder
//! ```
//!
//! NAME_OR_INDEX is an animation's exact name, else its decimal index (without
//! `--animation`: the rest pose). OUT.obj gets one `v x y z` line per vertex (world space,
//! primitive order then vertex order, shortest round-trip digits) and the triangles as `f`
//! lines. Without MODEL, a cylinder of 3 joints whose middle joint twists by 150° and bends by
//! 40° is drawn with LBS and DQS side by side (default `skinning_cylinder.png`).

use dualquat::skinning::gltf::Model;
use dualquat::skinning::{demo, DqPalette, MatrixPalette, Skin};
use dualquat::{Engine, Points};
use glam::{Affine3A, Mat3, Vec3};
use std::process::ExitCode;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Transform};

const USAGE: &str = "usage: skinning MODEL.{gltf,glb} --animation NAME_OR_INDEX --time SECONDS \
                     --method lbs|dqs --obj OUT.obj [--png OUT.png]\n       skinning [--png OUT.png]   (built-in twisted cylinder, LBS and DQS side by side)";

#[derive(Default)]
struct Args {
    model: Option<String>,
    animation: Option<String>,
    time: f32,
    method: Option<String>,
    obj: Option<String>,
    png: Option<String>,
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
                    .map_err(|_| format!("--time: `{v}` is not a number"))?;
            }
            "--method" => a.method = Some(val("--method")?),
            "--obj" => a.obj = Some(val("--obj")?),
            "--png" => a.png = Some(val("--png")?),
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
    let r = if args.model.is_some() {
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
    let model = Model::load(path)?;
    let anim = match a.animation.as_deref() {
        None => None,
        Some(k) => Some(model.find_animation(k).ok_or_else(|| {
            let names: Vec<String> = model
                .animations()
                .iter()
                .enumerate()
                .map(|(i, x)| format!("{i}: {}", x.name.as_deref().unwrap_or("(unnamed)")))
                .collect();
            format!("no animation `{k}` (the model has: {})", names.join(", "))
        })?),
    };
    let mats = model.joint_matrices(anim, a.time);
    let v = skin_with(model.skin(), &mats, method)?;
    write_obj(obj, &v, model.triangles())?;
    println!(
        "{path}: {} vertices, {} joints, {} by {method} at t = {} s -> {obj}",
        v.len(),
        model.joint_count(),
        anim.map_or("rest pose".to_string(), |i| format!(
            "animation {i} ({})",
            model.animations()[i].name.as_deref().unwrap_or("unnamed")
        )),
        a.time
    );
    if let Some(png) = a.png.as_deref() {
        let mut pm = Pixmap::new(800, 800).ok_or("pixmap")?;
        pm.fill(Color::from_rgba8(250, 250, 247, 255));
        let view = view_matrix(30.0, -15.0);
        let flat = vec![[200u8, 120, 70]; model.triangles().len()];
        draw_mesh(
            &mut pm,
            &v,
            model.triangles(),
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
