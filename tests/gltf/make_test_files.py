#!/usr/bin/env python3
"""Writes the small glTF inputs of crates/fdt-scene/tests/gltf_import.rs.

hierarchy_morph.gltf (embedded base64 buffer) and hierarchy_morph.glb (the same document
as binary glTF): a node hierarchy with TRS and matrix nodes (one with shear), a quad mesh
with normals, texture coordinates, a material and two morph targets named in
extras.targetNames, and a one-triangle mesh used by two nodes.
Run from this folder: python3 make_test_files.py
"""
import base64, json, math, struct

def f32(vals):
    return struct.pack("<%df" % len(vals), *vals)

quad_pos = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]
quad_nrm = [0, 0, 1] * 4
quad_uv = [0, 1, 1, 1, 1, 0, 0, 0]
quad_idx = struct.pack("<6H", 0, 1, 2, 0, 2, 3)
t0 = [0, 0, 0, 0, 0, 0, 0, -0.5, 0, 0, -0.5, 0]       # "fap3.open_jaw": top edge down
t1 = [0.1, 0, 0, -0.1, 0, 0, 0, 0, 0.25, 0, 0, 0]      # "smile"
tri_pos = [0, 0, 0, 0.5, 0, 0, 0, 0.5, 0]

chunks = []
def add(data, target=None):
    off = sum(len(c) for c in chunks)
    pad = (-off) % 4
    if pad:
        chunks.append(b"\0" * pad)
        off += pad
    chunks.append(data)
    view = {"buffer": 0, "byteOffset": off, "byteLength": len(data)}
    if target:
        view["target"] = target
    views.append(view)
    return len(views) - 1

views, accessors = [], []
def acc(data, ctype, count, typ, mn=None, mx=None, target=34962):
    v = add(data, target)
    a = {"bufferView": v, "componentType": ctype, "count": count, "type": typ}
    if mn is not None:
        a["min"], a["max"] = mn, mx
    accessors.append(a)
    return len(accessors) - 1

def bounds(vals):
    xs, ys, zs = vals[0::3], vals[1::3], vals[2::3]
    return [min(xs), min(ys), min(zs)], [max(xs), max(ys), max(zs)]

a_pos = acc(f32(quad_pos), 5126, 4, "VEC3", *bounds(quad_pos))
a_nrm = acc(f32(quad_nrm), 5126, 4, "VEC3")
a_uv = acc(f32(quad_uv), 5126, 4, "VEC2")
a_idx = acc(quad_idx, 5123, 6, "SCALAR", target=34963)
a_t0 = acc(f32(t0), 5126, 4, "VEC3", *bounds(t0))
a_t1 = acc(f32(t1), 5126, 4, "VEC3", *bounds(t1))
a_tri = acc(f32(tri_pos), 5126, 3, "VEC3", *bounds(tri_pos))
buf = b"".join(chunks)

def quat_y(deg):
    h = math.radians(deg) / 2
    return [0, math.sin(h), 0, math.cos(h)]

# LeftEye: T(0.3, 0.2, 0.1) * Rz(90) * S(1, 2, 1), column-major.
eye = [0, 1, 0, 0,  -2, 0, 0, 0,  0, 0, 1, 0,  0.3, 0.2, 0.1, 1]
# Sheared: x' = x + 0.5 y (a shear), translated by (0, 0, -1).
shear = [1, 0, 0, 0,  0.5, 1, 0, 0,  0, 0, 1, 0,  0, 0, -1, 1]

doc = {
    "asset": {"version": "2.0", "generator": "fdt-build tests/gltf/make_test_files.py"},
    "scene": 0,
    "scenes": [{"name": "HeadScene", "nodes": [0]}],
    "nodes": [
        {"name": "Head", "translation": [0, 1.5, 0], "rotation": quat_y(30), "scale": [2, 2, 2],
         "children": [1, 2, 4]},
        {"name": "LeftEye", "matrix": eye, "mesh": 1},
        {"name": "Jaw", "translation": [0, -0.25, 0.1], "children": [3]},
        {"mesh": 0},
        {"name": "Sheared", "matrix": shear, "mesh": 1},
    ],
    "meshes": [
        {"name": "FaceMesh", "extras": {"targetNames": ["fap3.open_jaw", "smile"]},
         "weights": [0, 0],
         "primitives": [{"attributes": {"POSITION": a_pos, "NORMAL": a_nrm, "TEXCOORD_0": a_uv},
                         "indices": a_idx, "material": 0,
                         "targets": [{"POSITION": a_t0}, {"POSITION": a_t1}]}]},
        {"name": "EyeMesh", "primitives": [{"attributes": {"POSITION": a_tri}}]},
    ],
    "materials": [{"name": "Skin", "doubleSided": True,
                   "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.5, 1.0],
                                            "metallicFactor": 0.0, "roughnessFactor": 0.7}}],
    "accessors": accessors,
    "bufferViews": views,
    "buffers": [{"byteLength": len(buf),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
}
with open("hierarchy_morph.gltf", "w") as f:
    json.dump(doc, f, indent=1)
    f.write("\n")

# The same document as GLB: the buffer becomes the BIN chunk.
doc["buffers"] = [{"byteLength": len(buf)}]
js = json.dumps(doc, separators=(",", ":")).encode()
js += b" " * ((-len(js)) % 4)
bin_ = buf + b"\0" * ((-len(buf)) % 4)
total = 12 + 8 + len(js) + 8 + len(bin_)
with open("hierarchy_morph.glb", "wb") as f:
    f.write(struct.pack("<4sII", b"glTF", 2, total))
    f.write(struct.pack("<I4s", len(js), b"JSON") + js)
    f.write(struct.pack("<I4s", len(bin_), b"BIN\0") + bin_)
