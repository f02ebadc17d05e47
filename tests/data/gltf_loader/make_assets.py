#!/usr/bin/env python3
"""Writes the glTF loader's small test assets (tests/skinning_loader.rs) from real files.

Run from this folder with numpy installed: `python3 make_assets.py`. It reads
../simple_skin_assimp.gltf and the Asset-Generator / Khronos files copied here, and writes
the *.gltf files listed in ../README.md ("glTF loader"), each with the values a test
compares with in its `extras` where the test needs them. Everything is computed here, in
numpy, from the glTF 2.0 specification: nothing here calls the crate.
"""
import base64
import copy
import json
import struct

import numpy as np

F32, U8, U16, U32, I8, I16 = 5126, 5121, 5123, 5125, 5120, 5122


def load(path):
    with open(path) as f:
        return json.load(f)


def save(doc, path):
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def data_uri(b):
    return "data:application/octet-stream;base64," + base64.b64encode(b).decode()


def buffer_bytes(doc, i, base="."):
    uri = doc["buffers"][i]["uri"]
    if uri.startswith("data:"):
        return base64.b64decode(uri.split(",", 1)[1])
    with open(f"{base}/{uri}", "rb") as f:
        return f.read()


NP = {F32: "<f4", U8: "u1", U16: "<u2", U32: "<u4", I8: "i1", I16: "<i2"}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_accessor(doc, i, base="."):
    """A dense accessor (no sparse, no normalization) as an (count, comps) array."""
    a = doc["accessors"][i]
    assert "sparse" not in a
    v = doc["bufferViews"][a["bufferView"]]
    b = buffer_bytes(doc, v["buffer"], base)
    dt = np.dtype(NP[a["componentType"]])
    n = NCOMP[a["type"]]
    stride = v.get("byteStride", dt.itemsize * n)
    start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    out = np.zeros((a["count"], n), dtype=dt)
    for k in range(a["count"]):
        out[k] = np.frombuffer(b, dtype=dt, count=n, offset=start + k * stride)
    return out


class Appender:
    """Appends views and accessors to a document, in one new data-URI buffer."""

    def __init__(self, doc):
        self.doc = doc
        self.data = bytearray()
        self.buffer = len(doc["buffers"])
        doc["buffers"].append({"byteLength": 0, "uri": ""})

    def view(self, raw):
        while len(self.data) % 4:
            self.data.append(0)
        self.doc["bufferViews"].append(
            {"buffer": self.buffer, "byteOffset": len(self.data), "byteLength": len(raw)}
        )
        self.data += raw
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, arr, ctype, typ, normalized=False, minmax=False):
        arr = np.ascontiguousarray(arr, dtype=NP[ctype])
        a = {
            "bufferView": self.view(arr.tobytes()),
            "componentType": ctype,
            "count": int(arr.shape[0]),
            "type": typ,
        }
        if normalized:
            a["normalized"] = True
        if minmax:
            a["min"] = [float(x) for x in arr.reshape(arr.shape[0], -1).min(axis=0)]
            a["max"] = [float(x) for x in arr.reshape(arr.shape[0], -1).max(axis=0)]
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def finish(self):
        self.doc["buffers"][self.buffer] = {
            "byteLength": len(self.data),
            "uri": data_uri(bytes(self.data)),
        }


def sparse_of(app, values, indices, ictype, vctype):
    """A `sparse` object: `indices` (increasing) and `values` in new views."""
    idx = np.asarray(indices, dtype=NP[ictype])
    val = np.ascontiguousarray(values, dtype=NP[vctype])
    return {
        "count": int(len(idx)),
        "indices": {"bufferView": app.view(idx.tobytes()), "componentType": ictype},
        "values": {"bufferView": app.view(val.tobytes())},
    }


def make_sparse():
    """simple_skin with POSITION, JOINTS_0, WEIGHTS_0, the IBMs and the animation output as
    sparse accessors (bases of zeros, or wrong dense values the sparse ones overwrite). The
    test compares it with the dense original: every value must be the same."""
    doc = load("../simple_skin_assimp.gltf")
    pos = read_accessor(doc, 1).astype(np.float32)
    joints = read_accessor(doc, 2)
    weights = read_accessor(doc, 3).astype(np.float32)
    ibm = read_accessor(doc, 4).astype(np.float32)
    rot = read_accessor(doc, 6).astype(np.float32)
    out = copy.deepcopy(doc)
    app = Appender(out)
    acc = out["accessors"]
    # POSITION: no bufferView (zeros), the non-zero rows sparse with u8 indices.
    nz = [i for i in range(len(pos)) if np.any(pos[i] != 0)]
    p = acc[1]
    del p["bufferView"], p["byteOffset"]
    p["sparse"] = sparse_of(app, pos[nz], nz, U8, F32)
    # JOINTS_0: zeros base, the rows with a non-zero index sparse (u16 indices).
    nzj = [i for i in range(len(joints)) if np.any(joints[i] != 0)]
    j = acc[2]
    del j["bufferView"], j["byteOffset"]
    j["sparse"] = sparse_of(app, joints[nzj], nzj, U16, U16)
    # WEIGHTS_0: a dense base whose rows 2..6 are wrong, restored by sparse values (u32).
    wrong = weights.copy()
    wrong[2:7] = 0.25
    w = acc[3]
    w["bufferView"] = app.view(wrong.tobytes())
    w["byteOffset"] = 0
    w["sparse"] = sparse_of(app, weights[2:7], list(range(2, 7)), U32, F32)
    # IBMs: identity base, matrix 1 sparse.
    ident = np.tile(np.eye(4, dtype=np.float32).reshape(1, 16), (len(ibm), 1))
    ib = acc[4]
    ib["bufferView"] = app.view(ident.tobytes())
    ib["byteOffset"] = 0
    changed = [k for k in range(len(ibm)) if np.any(ibm[k] != ident[k])]
    ib["sparse"] = sparse_of(app, ibm[changed], changed, U8, F32)
    # Animation output: keys 3 and 7 corrupted in the base, restored sparse.
    bad = rot.copy()
    bad[[3, 7]] = [0.0, 0.0, 0.0, 1.0]
    r = acc[6]
    r["bufferView"] = app.view(bad.tobytes())
    r["byteOffset"] = 0
    r["sparse"] = sparse_of(app, rot[[3, 7]], [3, 7], U16, F32)
    app.finish()
    save(out, "sparse_skin.gltf")
    # Refused variants: indices not increasing; an index past `count`.
    bad1 = copy.deepcopy(out)
    app = Appender(bad1)
    bad1["accessors"][3]["sparse"] = sparse_of(app, weights[[4, 2]], [4, 2], U32, F32)
    app.finish()
    save(bad1, "sparse_unordered.gltf")
    bad2 = copy.deepcopy(out)
    app = Appender(bad2)
    bad2["accessors"][3]["sparse"] = sparse_of(app, weights[[2]], [10], U32, F32)
    app.finish()
    save(bad2, "sparse_out_of_range.gltf")


def make_instances():
    """simple_skin with a second node sharing its mesh and skin, and a second skin over a
    copy of the joint chain translated by +3 in x (same IBMs, the same animation on its
    joints): model 1's vertices are model 0's plus (3, 0, 0) at every time."""
    doc = load("../simple_skin_assimp.gltf")
    n = doc["nodes"]
    n[0]["name"] = "mesh_a"
    n.append({"name": "mesh_a_copy", "mesh": 0, "skin": 0, "translation": [9.0, 9.0, 9.0]})  # 3
    n.append({"name": "root_b", "children": [5], "translation": [3.0, 1.0, 0.0]})  # 4
    n.append({"name": "child_b", "rotation": [0.0, 0.0, 0.0, 1.0]})  # 5
    n.append({"name": "mesh_b", "mesh": 0, "skin": 1})  # 6
    doc["skins"].append({"inverseBindMatrices": 4, "joints": [4, 5]})
    doc["scenes"][0]["nodes"] = [0, 3, 4, 6]
    a = doc["animations"][0]
    a["channels"].append({"sampler": 0, "target": {"node": 5, "path": "rotation"}})
    doc["extras"] = {"offset_of_skin_1": [3.0, 0.0, 0.0]}
    save(doc, "two_skins.gltf")


def make_nan_time():
    """simple_skin with key time 5 set to NaN (and a copy with +inf)."""
    for name, value in (("nan_time.gltf", np.nan), ("inf_time.gltf", np.inf)):
        doc = load("../simple_skin_assimp.gltf")
        t = read_accessor(doc, 5).astype(np.float32)
        t[5] = value
        app = Appender(doc)
        doc["accessors"][5]["bufferView"] = app.view(t.tobytes())
        doc["accessors"][5]["byteOffset"] = 0
        app.finish()
        save(doc, name)


def add_skin(doc, app, n_vertices):
    """Makes node 0 (the mesh's) skinned by one root joint at the origin: every vertex
    weighted 1 to joint 0, IBM identity, so skinned positions equal the bind pose."""
    doc["nodes"].append({"name": "joint"})
    j = len(doc["nodes"]) - 1
    doc["scenes"][0]["nodes"].append(j)
    doc["nodes"][0]["skin"] = len(doc.setdefault("skins", []))
    doc["skins"].append({"joints": [j]})
    ja = app.accessor(np.zeros((n_vertices, 4)), U8, "VEC4")
    wa = app.accessor(np.tile([1.0, 0, 0, 0], (n_vertices, 1)), F32, "VEC4")
    for p in doc["meshes"][0]["primitives"]:
        p["attributes"]["JOINTS_0"] = ja
        p["attributes"]["WEIGHTS_0"] = wa


def make_modes():
    """The Asset-Generator Mesh_PrimitiveMode files (unchanged, with their .bin), each given
    a one-joint skin: the same square as strips, fans, triangles, and points/lines."""
    for k in (1, 4, 5, 6, 11, 12, 13):
        src = f"Mesh_PrimitiveMode_{k:02}.gltf"
        doc = load(src)
        n = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]["count"]
        app = Appender(doc)
        add_skin(doc, app, n)
        app.finish()
        save(doc, f"Mesh_PrimitiveMode_{k:02}_skinned.gltf")


def make_morph():
    """Khronos AnimatedMorphCube (unchanged .bin) skinned by one joint, with default weights
    (0.25, 0.5); `extras` holds the positions, normals and tangents that follow (glTF 2.0
    §3.7.2.2: base + sum of w_k times target k's deltas; normals and tangents' xyz then
    normalized, tangent w kept)."""
    doc = load("AnimatedMorphCube.gltf")
    prim = doc["meshes"][0]["primitives"][0]
    w = [0.25, 0.5]
    doc["meshes"][0]["weights"] = w
    att = prim["attributes"]
    pos = read_accessor(doc, att["POSITION"]).astype(np.float64)
    nrm = read_accessor(doc, att["NORMAL"]).astype(np.float64)
    tan = read_accessor(doc, att["TANGENT"]).astype(np.float64)
    for wk, t in zip(w, prim["targets"]):
        pos += wk * read_accessor(doc, t["POSITION"])
        nrm += wk * read_accessor(doc, t["NORMAL"])
        tan[:, :3] += wk * read_accessor(doc, t["TANGENT"])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    tan[:, :3] /= np.linalg.norm(tan[:, :3], axis=1, keepdims=True)
    app = Appender(doc)
    add_skin(doc, app, len(pos))
    app.finish()
    doc["extras"] = {
        "expected_positions": pos.tolist(),
        "expected_normals": nrm.tolist(),
        "expected_tangents": tan.tolist(),
    }
    save(doc, "AnimatedMorphCube_skinned.gltf")


def make_influences():
    """Six joints at the root (joint j translated by t_j, IBM identity, so M_j = T(t_j)) and
    four vertices with JOINTS_0/WEIGHTS_0 and JOINTS_1/WEIGHTS_1: skinned v = v + sum w_j t_j.
    influences8.gltf has vertices of 4, 4 (2 + 2), 6 and 8 non-zero influences;
    influences_two_sets.gltf at most 4 a vertex over the two sets. extras: the skinned
    positions with all influences, and with the four largest kept and renormalised."""
    t = np.array([[1, 0, 0], [0, 2, 0], [0, 0, 4], [8, 0, 0], [0, 16, 0], [0, 0, 32]], float)
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    sets8 = [
        ([0, 1, 2, 3], [0.4, 0.3, 0.2, 0.1], [0, 0, 0, 0], [0, 0, 0, 0]),
        ([0, 1, 0, 0], [0.5, 0.25, 0, 0], [4, 5, 0, 0], [0.125, 0.125, 0, 0]),
        ([0, 1, 2, 3], [0.05, 0.3, 0.1, 0.2], [4, 5, 0, 0], [0.15, 0.2, 0, 0]),
        ([0, 1, 2, 3], [0.1, 0.2, 0.05, 0.15], [4, 5, 2, 1], [0.25, 0.1, 0.1, 0.05]),
    ]
    sets4 = [
        ([0, 1, 2, 3], [0.4, 0.3, 0.2, 0.1], [0, 0, 0, 0], [0, 0, 0, 0]),
        ([0, 1, 0, 0], [0.5, 0.25, 0, 0], [4, 5, 0, 0], [0.125, 0.125, 0, 0]),
        ([2, 0, 0, 0], [0.5, 0, 0, 0], [0, 3, 0, 0], [0, 0.5, 0, 0]),
        ([5, 0, 0, 0], [1.0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]),
    ]
    for name, sets in (("influences8.gltf", sets8), ("influences_two_sets.gltf", sets4)):
        all_inf, top4 = [], []
        for j0, w0, j1, w1 in sets:
            inf = [(j, w) for j, w in zip(j0 + j1, w0 + w1) if w != 0]
            all_inf.append(inf)
            keep = sorted(range(len(inf)), key=lambda k: (-inf[k][1], k))[:4]
            keep.sort()
            s = sum(inf[k][1] for k in keep)
            top4.append(
                [(inf[k][0], inf[k][1] / s) for k in keep] if len(inf) > 4 else inf
            )

        def skinned(infl):
            return [
                (v[i] + sum(w * t[j] for j, w in infl[i])).tolist() for i in range(len(v))
            ]

        doc = {
            "asset": {"version": "2.0", "generator": "dualquat tests/data/gltf_loader/make_assets.py"},
            "scene": 0,
            "scenes": [{"nodes": [0, 1, 2, 3, 4, 5, 6]}],
            "nodes": [{"name": "mesh", "mesh": 0, "skin": 0}]
            + [{"name": f"j{k}", "translation": t[k].tolist()} for k in range(6)],
            "skins": [{"joints": [1, 2, 3, 4, 5, 6]}],
            "buffers": [],
            "bufferViews": [],
            "accessors": [],
        }
        app = Appender(doc)
        pa = app.accessor(v, F32, "VEC3", minmax=True)
        j0 = app.accessor([s[0] for s in sets], U8, "VEC4")
        w0 = app.accessor([s[1] for s in sets], F32, "VEC4")
        j1 = app.accessor([s[2] for s in sets], U8, "VEC4")
        w1 = app.accessor([s[3] for s in sets], F32, "VEC4")
        ix = app.accessor([[0], [1], [2], [1], [3], [2]], U16, "SCALAR")
        app.finish()
        doc["meshes"] = [
            {
                "primitives": [
                    {
                        "attributes": {
                            "POSITION": pa,
                            "JOINTS_0": j0,
                            "WEIGHTS_0": w0,
                            "JOINTS_1": j1,
                            "WEIGHTS_1": w1,
                        },
                        "indices": ix,
                    }
                ]
            }
        ]
        doc["extras"] = {
            "skinned_all": skinned(all_inf),
            "skinned_keep4": skinned(top4),
            "keep4": [[[j, w] for j, w in x] for x in top4],
        }
        save(doc, name)


def make_integer_positions():
    """simple_skin with POSITION as plain (not normalized) u16 integers q = round((p - o) / s)
    and the dequantisation p = o + s q folded into every inverse bind matrix
    (IBM' = IBM * T(o) * S(s)), as KHR_mesh_quantization prescribes for skinned meshes (the
    node transform of a skinned mesh is ignored); `extras.step` is s."""
    doc = load("../simple_skin_assimp.gltf")
    pos = read_accessor(doc, 1).astype(np.float64)
    o = pos.min(axis=0)
    s = 1.0 / 1000.0
    q = np.round((pos - o) / s).astype(np.uint16)
    ibm = read_accessor(doc, 4).astype(np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)
    deq = np.eye(4)
    deq[:3, :3] *= s
    deq[:3, 3] = o
    ibm2 = (ibm @ deq).transpose(0, 2, 1).reshape(-1, 16).astype(np.float32)
    app = Appender(doc)
    doc["accessors"][1] = {
        "bufferView": app.view(q.tobytes()),
        "componentType": U16,
        "count": len(q),
        "type": "VEC3",
        "min": q.min(axis=0).astype(float).tolist(),
        "max": q.max(axis=0).astype(float).tolist(),
    }
    doc["accessors"][4]["bufferView"] = app.view(ibm2.tobytes())
    doc["accessors"][4]["byteOffset"] = 0
    app.finish()
    doc["extensionsUsed"] = ["KHR_mesh_quantization"]
    doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    doc["extras"] = {"step": s}
    save(doc, "simple_skin_u16_positions.gltf")


def make_normals():
    """simple_skin with unit NORMAL and TANGENT attributes (arbitrary unit vectors: the
    direction from (0.5, 1, -1) to each position, and its cross product with +y; tangent
    w = -1), the float input of gltf-transform's `quantize` (simple_skin_normals_q.glb)."""
    doc = load("../simple_skin_assimp.gltf")
    pos = read_accessor(doc, 1).astype(np.float64)
    n = pos - np.array([0.5, 1.0, -1.0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t = np.cross(n, [0.0, 1.0, 0.0])
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    t4 = np.concatenate([t, -np.ones((len(t), 1))], axis=1)
    app = Appender(doc)
    prim = doc["meshes"][0]["primitives"][0]
    prim["attributes"]["NORMAL"] = app.accessor(n, F32, "VEC3")
    prim["attributes"]["TANGENT"] = app.accessor(t4, F32, "VEC4")
    app.finish()
    save(doc, "simple_skin_normals.gltf")


def make_unorm8_weights():
    """simple_skin with WEIGHTS_0 as normalized u8 codes whose sums are 253..257 (as
    exporters leave them: CesiumMan's sum to 0.996..1.004); extras: the renormalised
    weights code / sum(codes) per vertex."""
    doc = load("../simple_skin_assimp.gltf")
    w = read_accessor(doc, 3).astype(np.float64)
    codes = np.round(w * 255).astype(np.int64)
    for i in range(len(codes)):
        k = int(np.argmax(codes[i]))
        codes[i, k] += (i % 5) - 2  # -2 .. +2
    codes = np.clip(codes, 0, 255).astype(np.uint8)
    app = Appender(doc)
    doc["accessors"][3] = {
        "bufferView": app.view(codes.tobytes()),
        "componentType": U8,
        "normalized": True,
        "count": len(codes),
        "type": "VEC4",
    }
    app.finish()
    sums = codes.astype(np.float64).sum(axis=1, keepdims=True)
    doc["extras"] = {"renormalized": (codes / sums).tolist(), "codes": codes.tolist()}
    save(doc, "simple_skin_unorm8_sums.gltf")


if __name__ == "__main__":
    make_unorm8_weights()
    make_sparse()
    make_instances()
    make_nan_time()
    make_modes()
    make_morph()
    make_influences()
    make_integer_positions()
    make_normals()
