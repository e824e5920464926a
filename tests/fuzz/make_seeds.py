#!/usr/bin/env python3
"""Writes the fuzz seed corpus (tests/fuzz/corpus/<target>/): small valid inputs made here,
one per feature a reader has, so the fuzzers start from every branch. Run it again after
changing it; the files it writes are committed."""
import base64
import json
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent / "corpus"


def write(target, name, data):
    d = HERE / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


VERTS = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.5, 0.5, 1.25)]
FACES = [(0, 1, 2, 3), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)]
TRIS = [(f[0], f[i], f[i + 1]) for f in FACES for i in range(1, len(f) - 1)]

# OBJ
write("obj", "square.obj", "o square\nv -1 -1 -5\nv 1 -1 -5\nv 1 1 -5\nv -1 1 -5\nf 1 2 3 4\n")
write("obj", "pyramid.obj", "# pyramid\nmtllib x.mtl\n" + "".join(f"v {x} {y} {z}\n" for x, y, z in VERTS)
      + "vt 0 0\nvn 0 0 1\ng base\nusemtl m\ns 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\ng sides\n"
      + "f -5//1 -4//1 -1//1\nf 2/1 3/1 5/1\r\nf 3 4 5\no other\nf 4 1 5\n")

# PLY
def ply(fmt, body_fn, extras=False):
    head = f"ply\nformat {fmt} 1.0\ncomment seed\nelement vertex {len(VERTS)}\n"
    head += "property float x\nproperty float y\nproperty float z\n"
    if extras:
        head += "property uchar red\n"
    head += f"element face {len(FACES)}\nproperty list uchar int vertex_indices\n"
    if extras:
        head += "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
    return head.encode() + b"end_header\n" + body_fn(extras)


def ascii_body(extras):
    s = "".join(f"{x} {y} {z}" + (" 7" if extras else "") + "\n" for x, y, z in VERTS)
    s += "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in FACES)
    return (s + ("0 1\n" if extras else "")).encode()


def binary_body(order):
    def body(extras):
        b = b"".join(struct.pack(order + "fff", *v) + (b"\x07" if extras else b"") for v in VERTS)
        b += b"".join(struct.pack(order + "B" + "i" * len(f), len(f), *f) for f in FACES)
        return b + (struct.pack(order + "ii", 0, 1) if extras else b"")
    return body


write("ply", "ascii.ply", ply("ascii", ascii_body))
write("ply", "ascii_extras.ply", ply("ascii", ascii_body, True))
write("ply", "binary_le.ply", ply("binary_little_endian", binary_body("<")))
write("ply", "binary_be.ply", ply("binary_big_endian", binary_body(">"), True))
write("ply", "double.ply",
      b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      b"property double z\nelement face 1\nproperty list ushort uint vertex_index\nend_header\n"
      + struct.pack("<9d", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<H3I", 3, 0, 1, 2))

# STL
def stl_binary(header=b"seed"):
    out = header.ljust(80, b" ") + struct.pack("<I", len(TRIS))
    for t in TRIS:
        out += struct.pack("<3f", 0, 0, 1) + b"".join(struct.pack("<3f", *VERTS[i]) for i in t) + b"\0\0"
    return out


def stl_ascii(names):
    s = ""
    for name in names:
        s += f"solid {name}\n"
        for t in TRIS:
            s += "facet normal 0 0 1\n outer loop\n" + "".join(
                f"  vertex {VERTS[i][0]} {VERTS[i][1]} {VERTS[i][2]}\n" for i in t) + " endloop\nendfacet\n"
        s += f"endsolid {name}\n"
    return s


write("stl", "binary.stl", stl_binary())
write("stl", "binary_solid_header.stl", stl_binary(b"solid but binary"))
write("stl", "ascii.stl", stl_ascii(["pyramid"]))
write("stl", "ascii_two_solids.stl", stl_ascii(["a", ""]))

# glTF
pos = b"".join(struct.pack("<3f", *v) for v in VERTS)
idx16 = b"".join(struct.pack("<H", i) for t in TRIS for i in t)
idx8 = b"".join(struct.pack("<B", i) for t in TRIS for i in t)
pad = lambda b: b + b"\0" * (-len(b) % 4)
binbuf = pad(pos) + pad(idx16) + pad(idx8)
o_idx16 = len(pad(pos))
o_idx8 = o_idx16 + len(pad(idx16))
gltf = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [
        {"name": "root", "translation": [1, 0, 0], "rotation": [0, 0.7071068, 0, 0.7071068],
         "scale": [1, 2, 1], "children": [1], "mesh": 0},
        {"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 5, 0, 1], "mesh": 1},
    ],
    "meshes": [
        {"name": "pyramid", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]},
        {"primitives": [{"attributes": {"POSITION": 0}, "indices": 2},
                        {"attributes": {"POSITION": 0}, "mode": 1}]},
    ],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": len(VERTS), "type": "VEC3",
         "min": [0, 0, 0], "max": [1, 1, 1.25]},
        {"bufferView": 1, "componentType": 5123, "count": 3 * len(TRIS), "type": "SCALAR"},
        {"bufferView": 2, "componentType": 5121, "count": 3 * len(TRIS), "type": "SCALAR"},
    ],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
        {"buffer": 0, "byteOffset": o_idx16, "byteLength": len(idx16)},
        {"buffer": 0, "byteOffset": o_idx8, "byteLength": len(idx8)},
    ],
    "buffers": [{"byteLength": len(binbuf)}],
}
with_uri = json.loads(json.dumps(gltf))
with_uri["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(binbuf).decode()
write("gltf", "data_uri.gltf", json.dumps(with_uri, indent=1))
j = json.dumps(gltf).encode()
j += b" " * (-len(j) % 4)
glb = b"glTF" + struct.pack("<II", 2, 12 + 8 + len(j) + 8 + len(binbuf))
glb += struct.pack("<I", len(j)) + b"JSON" + j + struct.pack("<I", len(binbuf)) + b"BIN\0" + binbuf
write("gltf", "scene.glb", glb)

# Camera files
write("camera", "static.json", json.dumps({"eye": [0, 0, 0], "at": [0, 0, -1], "width": 100, "height": 100,
                                           "frustum": {"l": -1, "r": 1, "b": -1, "t": 1, "n": 1, "f": 100}}))
write("camera", "animated.json", json.dumps({"o0": [0, 1, 5], "o1": [5, 1, 0], "a0": [0, 0, 0], "a1": [0, 0.5, 0],
                                             "duration": 2.5, "up": [0, 1, 0], "width": 640, "height": 480,
                                             "fovy_deg": 60, "near": 0.1, "far": 100}))
# Found by fuzz_camera: a number past double range is nlohmann's out_of_range, not a
# parse_error, and once escaped load_camera_file.
write("camera", "number_out_of_range.json", '{"eye": [0, 0, 0], "at": [0, 0, 4e631], "width": 1, "height": 1, '
                                            '"fovy_deg": 45, "near": 1, "far": 2}')
write("camera", "bad_key.json", '{"eye": [0,0,0], "at": [0,0,-1], "width": 1, "height": 1, "fovy_deg": 45, '
                                '"near": 1, "far": 2, "fov": 3}')

# Service requests: byte 0 < 128 is a stdio line, >= 128 an HTTP body for op (byte % 8):
# 0 pick, 1 cast, 2 camera, 3 frame, 4 info, 5 health, 6 shutdown, 7 select.
line = lambda s: b"\x00" + s.encode()
body = lambda op, s: bytes([128 + op]) + s.encode()
write("service_request", "pick.line", line('{"id": 7, "op": "pick", "time": 0.5, "pixels": [[320, 240], [0, 0]]}'))
write("service_request", "cast.line", line('{"id": "c", "op": "cast", "rays": [{"origin": [0,0,0], "direction": [0,0,-1], "tmin": 0, "tmax": 10}]}'))
write("service_request", "camera.line", line('{"op": "camera", "camera": ' + json.dumps(
    {"eye": [0, 0, 3], "at": [0, 0, 0], "width": 64, "height": 48, "fovy_deg": 45, "near": 0.1, "far": 10}) + "}"))
write("service_request", "frame.line", line('{"id": 1, "op": "frame", "time": 0, "path": "out/f.npy", "overwrite": true}'))
write("service_request", "health.line", line('{"op": "health"}'))
write("service_request", "select_rect.line", line('{"id": 3, "op": "select", "time": 0.5, "rect": [0, 0, 63, 47]}'))
write("service_request", "select_polygon.body", body(7, '{"polygon": [[0.5, 0], [40, 2.5], [20, 30]]}'))
write("service_request", "pick.body", body(0, '{"pixels": [[1, 2]]}'))
write("service_request", "pick_hits.line", line('{"op": "pick", "hits": "all", "max_hits": 8, "pixels": [[3, 4]]}'))
write("service_request", "cast_any.body", body(1, '{"query": "any", "hits": 3, "rays": [[0, 0, 3, 0, 0, -1, 0, 2]]}'))
write("service_request", "select_through.line", line('{"op": "select", "rect": [0, 0, 9, 9], "through": true, "max_hits": 2}'))
write("service_request", "camera.body", body(2, json.dumps(
    {"o0": [0, 0, 3], "o1": [1, 0, 3], "a0": [0, 0, 0], "a1": [0, 0, 0], "duration": 1, "width": 8, "height": 8,
     "frustum": {"l": -1, "r": 1, "b": -1, "t": 1, "n": 1, "f": 10}})))
write("service_request", "empty.body", body(5, ""))
