"""PLY, STL and glTF through the CLI: `vkpick info` and `vkpick pick` on files written here
give the same triangles as the OBJ of the same shape, and hostile files are refused
quickly with exit 2 and a message saying how large they are."""
import base64
import json
import struct
import time

import pytest

from conftest import SANITIZED, STATIC_CAMERA

# Two triangles of the square z = -5 seen by STATIC_CAMERA, plus a quad behind it.
VERTS = [(-1, -1, -5), (1, -1, -5), (1, 1, -5), (-1, 1, -5),
         (-3, -3, -9), (3, -3, -9), (3, 3, -9), (-3, 3, -9)]
FACES = [(0, 1, 2, 3), (4, 5, 6, 7)]
TRIS = [(f[0], f[i], f[i + 1]) for f in FACES for i in range(1, len(f) - 1)]


def obj_text():
    return "".join(f"v {x} {y} {z}\n" for x, y, z in VERTS) + "".join(
        "f " + " ".join(str(i + 1) for i in f) + "\n" for f in FACES)


def ply_bytes(fmt):
    head = (f"ply\nformat {fmt} 1.0\nelement vertex {len(VERTS)}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {len(FACES)}\nproperty list uchar int vertex_indices\nend_header\n")
    if fmt == "ascii":
        return (head + "".join(f"{x} {y} {z}\n" for x, y, z in VERTS)
                + "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in FACES)).encode()
    o = "<" if fmt == "binary_little_endian" else ">"
    return (head.encode() + b"".join(struct.pack(o + "3f", *v) for v in VERTS)
            + b"".join(struct.pack(o + "B4i", 4, *f) for f in FACES))


def stl_binary():
    out = b"vkpick e2e".ljust(80) + struct.pack("<I", len(TRIS))
    for t in TRIS:
        out += struct.pack("<3f", 0, 0, 1) + b"".join(struct.pack("<3f", *VERTS[i]) for i in t) + b"\0\0"
    return out


def stl_ascii():
    s = "solid default\n"
    for t in TRIS:
        s += "facet normal 0 0 1\nouter loop\n" + "".join(
            "vertex {} {} {}\n".format(*VERTS[i]) for i in t) + "endloop\nendfacet\n"
    return (s + "endsolid default\n").encode()


def gltf_model():
    pos = b"".join(struct.pack("<3f", *v) for v in VERTS)
    idx = b"".join(struct.pack("<I", i) for t in TRIS for i in t)
    model = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
             "meshes": [{"name": "default", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
             "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(VERTS), "type": "VEC3"},
                           {"bufferView": 1, "componentType": 5125, "count": len(idx) // 4, "type": "SCALAR"}],
             "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
                             {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}],
             "buffers": [{"byteLength": len(pos) + len(idx)}]}
    return model, pos + idx


def gltf_data_uri():
    model, buf = gltf_model()
    model["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
    return json.dumps(model).encode()


def glb():
    model, buf = gltf_model()
    j = json.dumps(model).encode()
    j += b" " * (-len(j) % 4)
    return (b"glTF" + struct.pack("<II", 2, 28 + len(j) + len(buf)) + struct.pack("<I", len(j)) + b"JSON" + j
            + struct.pack("<I", len(buf)) + b"BIN\0" + buf)


FILES = {
    "ascii.ply": lambda: ply_bytes("ascii"),
    "le.ply": lambda: ply_bytes("binary_little_endian"),
    "be.PLY": lambda: ply_bytes("binary_big_endian"),
    "binary.stl": stl_binary,
    "ascii.stl": stl_ascii,
    "data.gltf": gltf_data_uri,
    "scene.glb": glb,
}


@pytest.fixture
def files(tmp_path):
    out = {}
    for name, make in FILES.items():
        (tmp_path / name).write_bytes(make())
        out[name] = tmp_path / name
    (tmp_path / "same.obj").write_text(obj_text())
    (tmp_path / "cam.json").write_text(json.dumps(STATIC_CAMERA))
    return out, tmp_path / "same.obj", tmp_path / "cam.json"


def info(vk, path, *extra):
    r = vk("info", "--mesh", path, *extra)
    assert r.code == 0, r.err
    return r


def test_info_reports_counts_bounds_and_hash(vk, files):
    _, obj, _ = files
    j = json.loads(info(vk, obj).out)
    assert j["triangles"] == 4 and j["vertices"] == 8
    assert j["objects"] == [{"id": 0, "name": "default", "triangles": 4}]
    assert j["bounds"] == {"min": [-3, -3, -9], "max": [3, 3, -5]}
    assert j["zero_area_triangles"] == 0
    assert len(j["hash"]) == 16
    text = info(vk, obj, "--format", "text").out
    assert "triangles: 4" in text and "hash: " + j["hash"] in text


def test_info_counts_zero_area_triangles(vk, write):
    mesh = write("deg.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n")
    assert json.loads(info(vk, mesh).out)["zero_area_triangles"] == 1


@pytest.mark.parametrize("name", sorted(FILES))
def test_every_format_reads_as_the_obj_does(vk, files, name):
    paths, obj, cam = files
    want, got = json.loads(info(vk, obj).out), json.loads(info(vk, paths[name]).out)
    assert got["hash"] == want["hash"], (name, got)  # same triangles, order and object
    assert got["triangles"] == want["triangles"] and got["bounds"] == want["bounds"]
    for backend in ("vulkan", "cpu"):
        pix = ["--pixel", "50,50", "--pixel", "5,5", "--pixel", "80,20", "--pixel", "0,99"]
        a = vk("pick", "--mesh", obj, "--camera", cam, "--backend", backend, *pix)
        b = vk("pick", "--mesh", paths[name], "--camera", cam, "--backend", backend, *pix)
        assert a.code == 0 and b.code == 0, (a.err, b.err)
        assert a.out == b.out  # byte-identical picks


def expect_refused(r, *words):
    assert r.code == 2, (r.code, r.out, r.err)
    assert r.out == ""
    for w in words:
        assert w in r.err, (w, r.err)
    assert len([l for l in r.err.splitlines() if l.strip()]) == 1, r.err


def test_unsupported_extension_lists_the_formats(vk, write):
    expect_refused(vk("info", "--mesh", write("m.3ds", "x")), ".3ds", ".ply", ".stl", ".gltf", ".glb")


# Headers that claim billions of elements: refused at once from the file size, before any
# array is allocated (an allocation of the claimed size would take many GiB or fail).
def test_ply_claiming_billions_of_faces_is_refused_before_allocating(vk, tmp_path):
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 3000000000\nproperty list uchar int vertex_indices\nend_header\n")
    path = tmp_path / "huge.ply"
    path.write_bytes(head.encode() + struct.pack("<9f", 0, 0, -5, 1, 0, -5, 0, 1, -5) + struct.pack("<B3i", 3, 0, 1, 2))
    t0 = time.monotonic()
    r = vk("info", "--mesh", path)
    expect_refused(r, "huge.ply", "3000000000 entries", "2.8 GiB", "but only 49 bytes follow the header")
    if not SANITIZED:  # no wall-clock bound on the sanitized binary
        assert time.monotonic() - t0 < 10


def test_stl_claiming_billions_of_triangles_is_refused_before_allocating(vk, tmp_path):
    path = tmp_path / "huge.stl"
    data = bytearray(stl_binary())
    data[80:84] = struct.pack("<I", 4000000000)
    path.write_bytes(bytes(data))
    expect_refused(vk("info", "--mesh", path), "huge.stl", "claims 4000000000 triangles (186.3 GiB)",
                   "room for 4 triangles")


def test_gltf_instancing_past_the_host_budget_is_refused(vk, tmp_path):
    # 100000 nodes instancing one mesh: small file, big scene; counted before allocating.
    model, buf = gltf_model()
    model["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
    model["nodes"] = [{"mesh": 0}] * 100000
    model["scenes"] = [{"nodes": list(range(100000))}]
    path = tmp_path / "instanced.gltf"
    path.write_text(json.dumps(model))
    r = vk("info", "--mesh", path, env={"VKPICK_HOST_MEMORY_LIMIT": str(16 << 20)})
    expect_refused(r, "instanced.gltf", "400000 triangles", "16.0 MiB is available, room for")


def test_mesh_over_the_host_memory_budget_is_refused(vk, files):
    paths, _, cam = files
    # The file (284 bytes) fits in 300 bytes; its 12 vertices and 4 triangles (688 bytes) do not.
    r = vk("pick", "--mesh", paths["binary.stl"], "--camera", cam, "--pixel", "1,1",
           env={"VKPICK_HOST_MEMORY_LIMIT": "300"})
    expect_refused(r, "binary.stl", "(12 vertices, 4 triangles) needs 688 bytes of host memory",
                   "300 bytes is available, room for 0 triangles")
    r = vk("info", "--mesh", paths["le.ply"], env={"VKPICK_HOST_MEMORY_LIMIT": "200"})
    expect_refused(r, "le.ply", "is 299 bytes; 200 bytes of host memory is available")


@pytest.mark.parametrize("w,h,words", [
    (100000, 10, ["width", "32768", "100000"]),
    (32768, 32768, ["32768x32768", "2^28 pixels"]),
])
def test_huge_viewport_is_refused(vk, files, w, h, words):
    paths, obj, _ = files
    cam = dict(STATIC_CAMERA, width=w, height=h)
    path = obj.parent / "huge_cam.json"
    path.write_text(json.dumps(cam))
    expect_refused(vk("pick", "--mesh", obj, "--camera", path, "--pixel", "1,1"), *words)
