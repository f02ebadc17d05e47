//! glTF loader coverage: every skinned node as an instance, sparse accessors,
//! KHR_mesh_quantization, strips and fans, morph targets at default weights, more than 4
//! influences (the keep-4-largest option), renormalisation, non-finite key times.
//!
//! The files are in `tests/data/gltf_loader/` (README.md there and in `tests/data`): real
//! files (Asset-Generator, Khronos samples), files made from them by an independent writer
//! (gltf-transform's `quantize`), and files written by `make_assets.py` with numpy, whose
//! expected values (computed there) sit in each file's `extras`.
#![cfg(feature = "gltf")]

use dualquat::skinning::gltf::{LoadOptions, Model};
use dualquat::skinning::{DqPalette, MatrixPalette, Skin};
use dualquat::{Engine, Error, Points};
use glam::{Vec3, Vec4};

const DIR: &str = "tests/data/gltf_loader";

fn path(name: &str) -> String {
    format!("{DIR}/{name}")
}

fn load(name: &str) -> Model {
    Model::load(path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn load_err(name: &str, options: &LoadOptions) -> String {
    match Model::load_with(path(name), options) {
        Err(e @ Error::Gltf(_)) => e.to_string(),
        Err(e) => panic!("{name}: not a glTF error: {e}"),
        Ok(_) => panic!("{name}: loaded"),
    }
}

fn extras(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(path(name)).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["extras"].clone()
}

/// A JSON array of number arrays, as `f32` rows.
fn rows(v: &serde_json::Value) -> Vec<Vec<f32>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            p.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() as f32)
                .collect()
        })
        .collect()
}

fn vec3s(v: &serde_json::Value) -> Vec<Vec3> {
    rows(v)
        .iter()
        .map(|a| Vec3::new(a[0], a[1], a[2]))
        .collect()
}

fn lbs(skin: &Skin, model: &Model, anim: Option<usize>, t: f32) -> Vec<Vec3> {
    let mats = model.joint_matrices(anim, t);
    let mut out = Points::zeros(skin.len());
    Engine::new()
        .skin_lbs(skin, &MatrixPalette::from_affines(&mats), &mut out, None)
        .unwrap();
    out.to_vec3s()
}

fn dqs(skin: &Skin, model: &Model, anim: Option<usize>, t: f32) -> Vec<Vec3> {
    let mats = model.joint_matrices(anim, t);
    let mut out = Points::zeros(skin.len());
    Engine::new()
        .skin_dqs(
            skin,
            &DqPalette::from_affines(&mats).unwrap(),
            &mut out,
            None,
        )
        .unwrap();
    out.to_vec3s()
}

fn max_dist(a: &[Vec3], b: &[Vec3]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| x.distance(*y))
        .fold(0.0, f32::max)
}

fn influences(s: &Skin, i: usize) -> Vec<(usize, f32)> {
    (0..s.influences())
        .map(|k| s.influence(i, k))
        .filter(|x| x.1 != 0.0)
        .collect()
}

// ---------------------------------------------------------------- sparse accessors

#[test]
fn sparse_accessors_decode_to_the_dense_values() {
    let dense = Model::load("tests/data/simple_skin_assimp.gltf").unwrap();
    let sparse = load("sparse_skin.gltf");
    let (a, b) = (dense.skin(), sparse.skin());
    assert_eq!(a.len(), b.len());
    assert_eq!(a.positions().to_vec3s(), b.positions().to_vec3s());
    for i in 0..a.len() {
        for k in 0..4 {
            assert_eq!(a.influence(i, k), b.influence(i, k), "vertex {i} slot {k}");
        }
    }
    assert_eq!(
        dense.skeleton().inverse_bind_matrices(),
        sparse.skeleton().inverse_bind_matrices()
    );
    // The animation output (two keys restored by sparse values) samples the same.
    for t in [0.0, 0.7, 1.5, 2.3, 3.9, 5.5] {
        assert_eq!(
            dense.joint_matrices(Some(0), t),
            sparse.joint_matrices(Some(0), t),
            "t = {t}"
        );
    }
    // Not all equal to the bind pose: the sparse keys matter.
    assert_ne!(
        sparse.joint_matrices(Some(0), 1.5),
        sparse.joint_matrices(None, 0.0)
    );
    for bad in ["sparse_unordered.gltf", "sparse_out_of_range.gltf"] {
        let e = load_err(bad, &LoadOptions::default());
        assert!(e.contains("sparse index"), "{bad}: {e}");
    }
}

// ---------------------------------------------------------------- instances

#[test]
fn every_skinned_node_is_an_instance_sharing_its_skin() {
    let models = Model::load_all(path("two_skins.gltf"), &LoadOptions::default()).unwrap();
    assert_eq!(models.len(), 2);
    let (a, b) = (&models[0], &models[1]);
    let nodes = |m: &Model| m.instances().iter().map(|i| i.node()).collect::<Vec<_>>();
    assert_eq!(nodes(a), [0, 3]);
    assert_eq!(nodes(b), [6]);
    assert_eq!((a.gltf_skin(), b.gltf_skin()), (0, 1));
    assert_eq!(a.instances()[1].name(), Some("mesh_a_copy"));
    assert_eq!(a.instances()[1].gltf_skin(), 0);
    assert_eq!(a.mesh_node(), 0);
    assert_eq!(b.mesh_node(), 6);
    // `load` is the first model.
    let first = load("two_skins.gltf");
    assert_eq!(nodes(&first), [0, 3]);
    // Lookups by name, else by node index.
    assert_eq!(a.find_instance("mesh_a_copy"), Some(1));
    assert_eq!(a.find_instance("3"), Some(1));
    assert_eq!(a.find_instance("0"), Some(0));
    assert_eq!(a.find_instance("mesh_b"), None);
    assert_eq!(b.find_instance("mesh_b"), Some(0));
    let offset = vec3s(&serde_json::json!([
        extras("two_skins.gltf")["offset_of_skin_1"]
    ]))[0];
    for t in [0.0, 1.0, 2.75, 5.5] {
        // Instances of one skin share the palette; the copy's own node transform (9, 9, 9)
        // is ignored as glTF says.
        let p0 = lbs(a.instances()[0].skin(), a, Some(0), t);
        let p1 = lbs(a.instances()[1].skin(), a, Some(0), t);
        assert_eq!(p0, p1);
        // The second skin's chain is the first's moved by +3 in x, with the same IBMs.
        let q = lbs(b.instances()[0].skin(), b, Some(0), t);
        let moved: Vec<Vec3> = p0.iter().map(|p| *p + offset).collect();
        assert!(
            max_dist(&q, &moved) < 1e-5,
            "t = {t}: {}",
            max_dist(&q, &moved)
        );
        let q = dqs(b.instances()[0].skin(), b, Some(0), t);
        let d0: Vec<Vec3> = dqs(a.skin(), a, Some(0), t)
            .iter()
            .map(|p| *p + offset)
            .collect();
        assert!(max_dist(&q, &d0) < 1e-5);
    }
    // Picking one instance.
    let picked = Model::pick(models.clone(), "mesh_b").unwrap();
    assert_eq!(nodes(&picked), [6]);
    let picked = Model::pick(models.clone(), "3").unwrap();
    assert_eq!(nodes(&picked), [3]);
    assert_eq!(picked.gltf_skin(), 0);
    let e = Model::pick(models, "nope").unwrap_err().to_string();
    assert!(
        e.contains("nope") && e.contains("mesh_b") && e.contains("mesh_a_copy"),
        "{e}"
    );
}

// ---------------------------------------------------------------- primitive modes

/// Signed area of each triangle in the z = 0 plane (the Asset-Generator square faces +z).
fn signed_areas(m: &Model) -> Vec<f32> {
    let p = m.skin().positions().to_vec3s();
    m.triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|k| p[k as usize]);
            0.5 * (b - a).cross(c - a).z
        })
        .collect()
}

#[test]
fn strips_and_fans_become_the_triangles_of_the_same_square() {
    // 06 and 13 are TRIANGLES (13 indexed); 04 / 11 strips, 05 / 12 fans (11, 12 indexed).
    // The Asset-Generator draws the same unit square, facing the viewer, in every one.
    let reference = signed_areas(&load("Mesh_PrimitiveMode_06_skinned.gltf"));
    assert_eq!(reference.len(), 2);
    let facing = reference[0].signum();
    assert!(reference.iter().all(|a| a.signum() == facing));
    for k in ["04", "05", "11", "12", "13"] {
        let m = load(&format!("Mesh_PrimitiveMode_{k}_skinned.gltf"));
        let areas = signed_areas(&m);
        assert_eq!(areas.len(), 2, "mode file {k}: {:?}", m.triangles());
        for a in &areas {
            assert!((a.abs() - 0.5).abs() < 1e-6, "file {k}: area {a}");
            assert_eq!(a.signum(), facing, "file {k}: winding flipped");
        }
        let total: f32 = areas.iter().sum();
        assert!((total.abs() - 1.0).abs() < 1e-6, "file {k}: {total}");
    }
    // Lines (01) and points: refused, naming the primitive and its mode.
    let e = load_err(
        "Mesh_PrimitiveMode_01_skinned.gltf",
        &LoadOptions::default(),
    );
    assert!(e.contains("primitive 0") && e.contains("Lines"), "{e}");
    let text = std::fs::read_to_string(path("Mesh_PrimitiveMode_06_skinned.gltf")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["meshes"][0]["primitives"][0]["mode"] = 0.into();
    let e = Model::from_slice(v.to_string().as_bytes(), Some(DIR.as_ref()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("primitive 0") && e.contains("Points"), "{e}");
}

// ---------------------------------------------------------------- morph targets

#[test]
fn morph_targets_apply_at_the_default_weights() {
    let m = load("AnimatedMorphCube_skinned.gltf");
    let x = extras("AnimatedMorphCube_skinned.gltf");
    let s = m.skin();
    let want = vec3s(&x["expected_positions"]);
    assert!(max_dist(&s.positions().to_vec3s(), &want) < 1e-6);
    let want_n = vec3s(&x["expected_normals"]);
    assert!(max_dist(&s.normals().unwrap().to_vec3s(), &want_n) < 1e-6);
    let (t, w) = s.tangents().unwrap();
    let want_t: Vec<Vec4> = rows(&x["expected_tangents"])
        .iter()
        .map(|a| Vec4::new(a[0], a[1], a[2], a[3]))
        .collect();
    let got_t = t.to_vec3s();
    for i in 0..want_t.len() {
        assert!(
            got_t[i].distance(want_t[i].truncate()) < 1e-6,
            "tangent {i}"
        );
        assert_eq!(w[i], want_t[i].w);
    }
    // The skinned result at rest is the morphed bind pose (one joint, identity).
    assert!(max_dist(&lbs(s, &m, None, 0.0), &want) < 1e-6);
    // A weight count that does not match the targets: refused, naming the primitive.
    let text = std::fs::read_to_string(path("AnimatedMorphCube_skinned.gltf")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["meshes"][0]["weights"] = serde_json::json!([0.25, 0.5, 1.0]);
    let e = Model::from_slice(v.to_string().as_bytes(), Some(DIR.as_ref()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("primitive 0") && e.contains("morph"), "{e}");
    // Node weights override the mesh's (glTF 2.0 §5.25): zeros give the base mesh.
    v["meshes"][0]["weights"] = serde_json::json!([0.25, 0.5]);
    v["nodes"][0]["weights"] = serde_json::json!([0.0, 0.0]);
    let base = Model::from_slice(v.to_string().as_bytes(), Some(DIR.as_ref())).unwrap();
    let orig = std::fs::read_to_string(path("AnimatedMorphCube.gltf")).unwrap();
    let orig: serde_json::Value = serde_json::from_str(&orig).unwrap();
    let pmax = &orig["accessors"][orig["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize]["max"];
    let bp = base.skin().positions().to_vec3s();
    let top = bp.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    assert_eq!(top, pmax[1].as_f64().unwrap() as f32);
    assert!(max_dist(&bp, &want) > 0.01);
}

// ---------------------------------------------------------------- KHR_mesh_quantization

fn glb_json(name: &str) -> serde_json::Value {
    let b = std::fs::read(path(name)).unwrap();
    let n = u32::from_le_bytes([b[12], b[13], b[14], b[15]]) as usize;
    serde_json::from_slice(&b[20..20 + n]).unwrap()
}

/// The float model and its quantized version (gltf-transform 4.5.1 `quantize`, defaults:
/// POSITION 14 bits, NORMAL/TANGENT 10 bits, WEIGHTS 8 bits) skin to the same vertices
/// within the quantization steps.
fn quantized_matches(float: &Model, quant: &Model, position_bits: u32, what: &str) {
    let p = float.skin().positions().to_vec3s();
    let (lo, hi) = p
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    let step = (hi - lo).max_element() / ((1u32 << position_bits) - 1) as f32;
    for anim in std::iter::once(None).chain((0..float.animations().len()).map(Some)) {
        let (t0, t1) = anim.map_or((0.0, 0.0), |a| float.animations()[a].time_range());
        for k in 0..5 {
            let t = t0 + (t1 - t0) * k as f32 / 4.0;
            let mats = float.joint_matrices(anim, t);
            // Weight steps of 1/255 (rounded: half a step per weight) move a vertex by at most
            // 4 * (0.5/255) times the spread of its joints' images of it.
            let fs = float.skin();
            let mut tol = 0f32;
            for i in 0..fs.len() {
                let imgs: Vec<Vec3> = (0..4)
                    .map(|s| mats[fs.influence(i, s).0].transform_point3(p[i]))
                    .collect();
                let spread = imgs
                    .iter()
                    .flat_map(|a| imgs.iter().map(move |b| a.distance(*b)))
                    .fold(0.0, f32::max);
                tol = tol.max(4.0 * 0.5 / 255.0 * spread);
            }
            // Position step through the joints (rigid or scaled: the largest column).
            let scale = mats
                .iter()
                .map(|m| {
                    m.matrix3
                        .x_axis
                        .length()
                        .max(m.matrix3.y_axis.length())
                        .max(m.matrix3.z_axis.length())
                })
                .fold(0.0, f32::max);
            let tol = tol
                + 2.0 * step * scale
                + 1e-5 * (1.0 + hi.abs().max(lo.abs()).max_element() * scale);
            let a = lbs(fs, float, anim, t);
            let b = lbs(quant.skin(), quant, anim, t);
            let d = max_dist(&a, &b);
            assert!(d <= tol, "{what} {anim:?} t = {t}: {d} > {tol}");
        }
    }
}

#[test]
fn quantized_fox_skins_like_the_float_fox() {
    let j = glb_json("Fox_quantized.glb");
    assert_eq!(j["extensionsRequired"][0], "KHR_mesh_quantization");
    let pos = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    assert_eq!(j["accessors"][pos]["componentType"], 5122);
    assert_eq!(j["accessors"][pos]["normalized"], true);
    let float = Model::load("tests/data/Fox.glb").unwrap();
    let quant = load("Fox_quantized.glb");
    assert_eq!(float.skin().len(), quant.skin().len());
    quantized_matches(&float, &quant, 14, "Fox");
}

#[test]
fn quantized_normals_tangents_and_weights_decode() {
    let float = load("simple_skin_normals.gltf");
    let quant = load("simple_skin_normals_q.glb");
    let j = glb_json("simple_skin_normals_q.glb");
    let att = &j["meshes"][0]["primitives"][0]["attributes"];
    for (a, ty) in [
        ("POSITION", 5122),
        ("NORMAL", 5122),
        ("TANGENT", 5122),
        ("WEIGHTS_0", 5121),
    ] {
        let i = att[a].as_u64().unwrap() as usize;
        assert_eq!(j["accessors"][i]["componentType"], ty, "{a}");
        assert_eq!(j["accessors"][i]["normalized"], true, "{a}");
    }
    quantized_matches(&float, &quant, 14, "simple_skin");
    // Normals and tangents of 10 bits: within 2 steps of 1/511 a component.
    let (nf, nq) = (
        float.skin().normals().unwrap().to_vec3s(),
        quant.skin().normals().unwrap().to_vec3s(),
    );
    assert!(
        max_dist(&nf, &nq) < 2.0 * 3f32.sqrt() / 511.0,
        "{}",
        max_dist(&nf, &nq)
    );
    let ((tf, wf), (tq, wq)) = (
        float.skin().tangents().unwrap(),
        quant.skin().tangents().unwrap(),
    );
    assert!(max_dist(&tf.to_vec3s(), &tq.to_vec3s()) < 2.0 * 3f32.sqrt() / 511.0);
    assert_eq!(wf, wq);
    // u8 weights are kept as stored: each a multiple of 1/255.
    let s = quant.skin();
    for i in 0..s.len() {
        for k in 0..4 {
            let w = s.influence(i, k).1 * 255.0;
            assert!((w - w.round()).abs() < 1e-3, "vertex {i}: {w}");
        }
    }
}

#[test]
fn integer_positions_with_the_dequantisation_in_the_inverse_bind_matrices() {
    let float = Model::load("tests/data/simple_skin_assimp.gltf").unwrap();
    let quant = load("simple_skin_u16_positions.gltf");
    // The stored positions are integers (1000 per unit), not the float ones.
    let q = quant.skin().positions().to_vec3s();
    assert!(q.iter().all(|p| *p == p.round()));
    assert!(q.iter().any(|p| p.max_element() > 100.0));
    for t in [0.0, 1.0, 2.5, 4.0, 5.5] {
        let a = lbs(float.skin(), &float, Some(0), t);
        let b = lbs(quant.skin(), &quant, Some(0), t);
        assert!(max_dist(&a, &b) < 1e-5, "t = {t}: {}", max_dist(&a, &b));
        let a = dqs(float.skin(), &float, Some(0), t);
        let b = dqs(quant.skin(), &quant, Some(0), t);
        assert!(max_dist(&a, &b) < 1e-5, "DQS t = {t}: {}", max_dist(&a, &b));
    }
}

// ---------------------------------------------------------------- influences

#[test]
fn up_to_eight_influences_load_or_keep_the_four_largest() {
    // Up to 8 influences load as they are (JOINTS_0/1, WEIGHTS_0/1): vertex 3 keeps all 8,
    // and the skinned result is the numpy oracle's over every influence.
    let x = extras("influences8.gltf");
    let m = load("influences8.gltf");
    assert_eq!(m.skin().influences(), 8);
    assert_eq!(influences(m.skin(), 3).len(), 8);
    assert!(max_dist(&lbs(m.skin(), &m, None, 0.0), &vec3s(&x["skinned_all"])) < 1e-5);
    let keep = LoadOptions {
        keep_largest_four: true,
        ..LoadOptions::default()
    };
    let m = Model::load_with(path("influences8.gltf"), &keep).unwrap();
    let s = m.skin();
    for (i, want) in x["keep4"].as_array().unwrap().iter().enumerate() {
        let want: Vec<(usize, f32)> = want
            .as_array()
            .unwrap()
            .iter()
            .map(|e| {
                (
                    e[0].as_u64().unwrap() as usize,
                    e[1].as_f64().unwrap() as f32,
                )
            })
            .collect();
        let got = influences(s, i);
        assert_eq!(got.len(), want.len(), "vertex {i}: {got:?} vs {want:?}");
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.0, w.0, "vertex {i}");
            assert!((g.1 - w.1).abs() < 1e-6, "vertex {i}: {got:?} vs {want:?}");
        }
    }
    let want = vec3s(&x["skinned_keep4"]);
    assert!(max_dist(&lbs(s, &m, None, 0.0), &want) < 1e-5);
    // Without the option: a different result (the test can tell them apart).
    let all = vec3s(&x["skinned_all"]);
    assert!(max_dist(&all, &want) > 0.1);
}

#[test]
fn two_influence_sets_of_at_most_four_compact_into_one() {
    let m = load("influences_two_sets.gltf");
    let x = extras("influences_two_sets.gltf");
    let want = vec3s(&x["skinned_all"]);
    assert!(max_dist(&lbs(m.skin(), &m, None, 0.0), &want) < 1e-5);
    assert_eq!(
        influences(m.skin(), 1),
        [(0, 0.5), (1, 0.25), (4, 0.125), (5, 0.125)]
    );
    assert_eq!(influences(m.skin(), 2), [(2, 0.5), (3, 0.5)]);
}

#[test]
fn renormalize_divides_stored_weights_by_their_sum() {
    let name = "simple_skin_unorm8_sums.gltf";
    let x = extras(name);
    let plain = load(name);
    let opts = LoadOptions {
        renormalize: true,
        ..LoadOptions::default()
    };
    let renorm = Model::load_with(path(name), &opts).unwrap();
    let (a, b) = (plain.skin(), renorm.skin());
    for i in 0..a.len() {
        let codes = &x["codes"][i];
        let want = &x["renormalized"][i];
        for k in 0..4 {
            // As stored: code / 255; renormalised: code / sum of codes (numpy).
            let c = codes[k].as_f64().unwrap() as f32;
            assert_eq!(a.influence(i, k).1, c / 255.0, "vertex {i} slot {k}");
            let w = want[k].as_f64().unwrap() as f32;
            assert!(
                (b.influence(i, k).1 - w).abs() < 1e-6,
                "vertex {i} slot {k}"
            );
        }
        let sb: f32 = (0..4).map(|k| b.influence(i, k).1).sum();
        assert!((sb - 1.0).abs() < 1e-6, "vertex {i}: {sb}");
    }
}

// ---------------------------------------------------------------- key times

#[test]
fn non_finite_key_times_are_refused() {
    for f in ["nan_time.gltf", "inf_time.gltf"] {
        let e = load_err(f, &LoadOptions::default());
        assert!(e.contains("not finite"), "{f}: {e}");
    }
}

#[test]
fn non_finite_sample_time_is_refused() {
    let m = Model::load("tests/data/simple_skin_assimp.gltf").unwrap();
    let mut cursor = m.cursor(0).unwrap();
    let mut local = m.skeleton().rest_pose().to_vec();
    for t in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert!(m.sample_into(t, &mut cursor, &mut local).is_err(), "{t}");
    }
    assert_eq!(local, m.skeleton().rest_pose());
}

// ---------------------------------------------------------------- extensions

#[test]
fn required_extensions_other_than_quantization_are_refused() {
    let text = std::fs::read_to_string(path("simple_skin_u16_positions.gltf")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["extensionsRequired"] =
        serde_json::json!(["KHR_mesh_quantization", "KHR_draco_mesh_compression"]);
    let e = Model::from_slice(v.to_string().as_bytes(), None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("extensionsRequired[1]") && e.contains("KHR_draco_mesh_compression"),
        "{e}"
    );
    assert!(!e.contains("extensionsRequired[0]"), "{e}");
    // Without declaring the extension, the integer positions still decode.
    v["extensionsRequired"] = serde_json::json!([]);
    assert!(Model::from_slice(v.to_string().as_bytes(), None).is_ok());
}

// ---------------------------------------------------------------- robustness

/// Every asset here cut short, and with bytes of its binary data or its JSON numbers
/// changed: an error or a model, never a panic.
#[test]
fn damaged_assets_are_errors_not_panics() {
    let mut names: Vec<String> = std::fs::read_dir(DIR)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".gltf") || n.ends_with(".glb"))
        .collect();
    names.sort();
    let dir: &std::path::Path = DIR.as_ref();
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for name in &names {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        for k in 1..24 {
            let cut = bytes.len() * k / 24;
            let r = std::panic::catch_unwind(|| {
                Model::from_slice(&bytes[..cut], Some(dir)).map(|_| ())
            });
            assert!(r.is_ok(), "{name} cut at {cut}: panicked");
        }
        for _ in 0..200 {
            let mut b = bytes.clone();
            if name.ends_with(".glb") {
                // A byte of the BIN chunk (past the JSON chunk).
                let json = u32::from_le_bytes([b[12], b[13], b[14], b[15]]) as usize;
                let start = 20 + json + 8;
                let i = start + (next() as usize) % (b.len() - start);
                b[i] = next() as u8;
            } else {
                // A digit of the JSON (counts, offsets, indices, component types).
                let digits: Vec<usize> = (0..b.len()).filter(|&i| b[i].is_ascii_digit()).collect();
                let i = digits[(next() as usize) % digits.len()];
                b[i] = b'0' + (next() % 10) as u8;
            }
            let r = std::panic::catch_unwind(|| Model::from_slice(&b, Some(dir)).map(|_| ()));
            assert!(r.is_ok(), "{name}: a changed byte panicked");
        }
    }
}
