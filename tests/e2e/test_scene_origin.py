"""Geometry far from the origin (docs/conventions.md, "Scene origin"): a mesh and its camera
translated to UTM-sized coordinates pick what the copy near the origin picks, with points to
the millimetre; the float64 oracle's answers hold at offsets up to 4e6; the automatic origin
follows the documented rule; non-finite and overflowing inputs are refused by name."""
import base64
import json
import math
import struct

import numpy as np
import pytest

import float64_oracle as oracle
from conftest import shared_meshes
from test_float64_oracle import check_cast, check_pixels, random_bounds, random_camera, random_rays, soup

UTM = (512345, 4012345, 0)  # metres
SIZE = (48, 36)


def bunny_micrometres():
    """The shared bunny scaled to 1.5 m, centred on 0, as integer micrometres (F, 3, 3)."""
    meshes = shared_meshes()
    if meshes is None:
        pytest.skip("../shared/meshes is not beside this checkout")
    tris = oracle.read_obj(meshes / "stanford-bunny.obj")
    flat = tris.reshape(-1, 3)
    lo, hi = flat.min(0), flat.max(0)
    scaled = (tris - (lo + hi) / 2) * (1.5 / (hi - lo).max())
    return np.round(scaled * 1e6).astype(np.int64)


def micro_text(v):
    """An integer number of micrometres as a decimal with 6 places, exactly."""
    sign = "-" if v < 0 else ""
    return f"{sign}{abs(v) // 10**6}.{abs(v) % 10**6:06d}"


def write_micro_obj(path, tris_um, offset_m):
    """A triangle soup OBJ of tris_um + offset (whole metres), written with 6 decimals: the
    two files hold the same decimals but for the integer part."""
    off = np.asarray(offset_m, dtype=np.int64) * 10**6
    with open(path, "w") as f:
        for x, y, z in (tris_um.reshape(-1, 3) + off).tolist():
            f.write(f"v {micro_text(x)} {micro_text(y)} {micro_text(z)}\n")
        f.writelines(f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n" for i in range(len(tris_um)))
    return path


def camera(offset, eye=(0.4, 0.3, 2.2), at=(0.0, 0.0, 0.0)):
    return {"eye": [e + o for e, o in zip(eye, offset)], "at": [a + o for a, o in zip(at, offset)],
            "width": SIZE[0], "height": SIZE[1], "fovy_deg": 40, "near": 0.5, "far": 10}


def pick_all(vk, mesh, cam_args, *extra):
    pixels = [a for y in range(SIZE[1]) for x in range(SIZE[0]) for a in ("--pixel", f"{x},{y}")]
    r = vk("pick", "--mesh", mesh, *cam_args, *pixels, *extra)
    assert r.code == 0, r.err
    lines = r.json_lines()
    assert len(lines) == SIZE[0] * SIZE[1]
    return lines


def compare_picks(local, far, offset):
    """The share of hit pixels (hit in either) whose triangle is the same, and the largest
    distance between the points (the far one less the offset) where it is."""
    hits = same = 0
    worst = 0.0
    for a, b in zip(local, far):
        assert a["pixel"] == b["pixel"]
        if not (a["hit"] or b["hit"]):
            continue
        hits += 1
        if a["hit"] and b["hit"] and a["triangle"] == b["triangle"]:
            same += 1
            d = np.array(b["point"], dtype=np.float64) - offset - np.array(a["point"])
            worst = max(worst, float(np.linalg.norm(d)))
    assert hits > 0.3 * len(local), hits
    return same / hits, worst


def expected_origin(lo, hi):
    """The documented rule: per axis, the centre rounded to a multiple of
    g = 2^(ceil(log2 e) + 6), e the box's largest side (at least 2^-20), halves away from 0."""
    e = max(float((hi - lo).max()), 2.0**-20)
    g = 2.0 ** (math.ceil(math.log2(e)) + 6)
    centre = (lo + hi) / 2
    return [g * math.copysign(math.floor(abs(c) / g + 0.5), c) for c in centre]


def test_utm_bunny_picks_as_its_local_copy(vk, tmp_path):
    tris = bunny_micrometres()
    local = write_micro_obj(tmp_path / "local.obj", tris, (0, 0, 0))
    far = write_micro_obj(tmp_path / "utm.obj", tris, UTM)
    # The origin follows the rule; zero-area triangles are those of the local copy.
    info_local = json.loads(vk("info", "--mesh", local).out)
    info_far = json.loads(vk("info", "--mesh", far).out)
    assert "origin" not in info_local
    lo, hi = (np.array(info_far["bounds"][k]) for k in ("min", "max"))
    assert info_far["origin"] == expected_origin(lo, hi), info_far["origin"]
    assert np.allclose(lo - UTM, info_local["bounds"]["min"], atol=1e-5)
    assert info_far["zero_area_triangles"] == info_local["zero_area_triangles"]
    # The default camera frames the far copy as it frames the local one, written at UTM.
    for key in ("eye", "at"):
        assert np.allclose(np.array(info_far["default_camera"][key]) - UTM,
                           info_local["default_camera"][key], rtol=0, atol=1e-5), key
    assert math.isclose(info_far["default_camera"]["far"], info_local["default_camera"]["far"],
                        rel_tol=1e-5)
    zero = json.loads(vk("info", "--mesh", far, "--origin", "zero").out)
    assert "origin" not in zero and zero["zero_area_triangles"] > 40000, zero["zero_area_triangles"]
    (tmp_path / "cam_local.json").write_text(json.dumps(camera((0, 0, 0))))
    (tmp_path / "cam_far.json").write_text(json.dumps(camera(UTM)))
    a = pick_all(vk, local, ["--camera", tmp_path / "cam_local.json"])
    b = pick_all(vk, far, ["--camera", tmp_path / "cam_far.json"])
    share, worst = compare_picks(a, b, UTM)
    assert share >= 0.99 and worst <= 1e-3, (share, worst)
    # The pixel rays start at the eye, in world coordinates.
    for p in b[:5]:
        assert np.allclose(p["ray"]["origin"], camera(UTM)["eye"], rtol=0, atol=1e-5), p["ray"]
    # The text format gives the world point's digits (not %g's six).
    hit = next(p for p in b if p["hit"])
    r = vk("pick", "--mesh", far, "--camera", tmp_path / "cam_far.json", "--pixel",
           f"{hit['pixel'][0]},{hit['pixel'][1]}", "--format", "text")
    assert r.code == 0 and "point (" + ", ".join(repr(c) for c in hit["point"]) + ")" in r.out, r.out
    # The same files about origin zero: the float rounding that the origin avoids.
    c = pick_all(vk, far, ["--camera", tmp_path / "cam_far.json"], "--origin", "zero")
    share_zero, _ = compare_picks(a, c, UTM)
    assert share_zero < 0.5, share_zero


def gltf_file(path, tris, site, cam_eye, animated=False):
    """A glTF of float32 triangles under a node "site" translated by `site` (double), with a
    perspective camera node at cam_eye (local) looking along -z; animated: the triangles'
    node moves by (0.2, 0.1, 0) over one second (LINEAR)."""
    pos = tris.reshape(-1, 3).astype("<f4")
    times = np.array([0, 1], dtype="<f4")
    moves = np.array([[0, 0, 0], [0.2, 0.1, 0]], dtype="<f4")
    data = pos.tobytes() + times.tobytes() + moves.tobytes()
    doc = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "site", "translation": list(site), "children": [1, 2]},
                  {"name": "bunny", "mesh": 0},
                  {"name": "eye", "camera": 0, "translation": list(cam_eye)}],
        "cameras": [{"type": "perspective",
                     "perspective": {"yfov": 0.7, "znear": 0.5, "zfar": 10}}],
        "meshes": [{"name": "bunny", "primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
                       "min": pos.min(0).tolist(), "max": pos.max(0).tolist()}],
        "bufferViews": [{"buffer": 0, "byteLength": pos.nbytes},
                        {"buffer": 0, "byteOffset": pos.nbytes, "byteLength": 8},
                        {"buffer": 0, "byteOffset": pos.nbytes + 8, "byteLength": 24}],
        "buffers": [{"byteLength": len(data),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
    }
    if animated:
        doc["accessors"] += [
            {"bufferView": 1, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0],
             "max": [1]},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "VEC3"}]
        doc["animations"] = [{"samplers": [{"input": 1, "output": 2}],
                              "channels": [{"sampler": 0,
                                            "target": {"node": 1, "path": "translation"}}]}]
    path.write_text(json.dumps(doc))
    return path


def test_gltf_node_translation_to_utm(vk, tmp_path):
    tris = bunny_micrometres() / 1e6
    local = gltf_file(tmp_path / "local.gltf", tris, (0, 0, 0), (0.1, 0.05, 2.4))
    far = gltf_file(tmp_path / "utm.gltf", tris, UTM, (0.1, 0.05, 2.4))
    info = json.loads(vk("info", "--mesh", far).out)
    assert info["origin"] != [0, 0, 0] and info["zero_area_triangles"] == \
        json.loads(vk("info", "--mesh", local).out)["zero_area_triangles"]
    size = ["--size", f"{SIZE[0]}x{SIZE[1]}"]
    a = pick_all(vk, local, ["--camera", "gltf", *size])
    b = pick_all(vk, far, ["--camera", "gltf", *size])
    share, worst = compare_picks(a, b, UTM)
    assert share >= 0.99 and worst <= 1e-3, (share, worst)
    # And a camera file at UTM coordinates over the same file.
    (tmp_path / "cam_far.json").write_text(json.dumps(camera(UTM)))
    (tmp_path / "cam_local.json").write_text(json.dumps(camera((0, 0, 0))))
    share, worst = compare_picks(pick_all(vk, local, ["--camera", tmp_path / "cam_local.json"]),
                                 pick_all(vk, far, ["--camera", tmp_path / "cam_far.json"]), UTM)
    assert share >= 0.99 and worst <= 1e-3, (share, worst)


def test_animated_gltf_under_a_utm_node(vk, tmp_path):
    """The origin is chosen at time 0 and kept: at time 0.7 the moved triangles still pick
    as the local file's, by the glTF camera and by a camera file."""
    tris = bunny_micrometres() / 1e6
    local = gltf_file(tmp_path / "local.gltf", tris, (0, 0, 0), (0.1, 0.05, 2.4), animated=True)
    far = gltf_file(tmp_path / "utm.gltf", tris, UTM, (0.1, 0.05, 2.4), animated=True)
    (tmp_path / "cam_far.json").write_text(json.dumps(camera(UTM)))
    (tmp_path / "cam_local.json").write_text(json.dumps(camera((0, 0, 0))))
    size = ["--size", f"{SIZE[0]}x{SIZE[1]}"]
    for local_cam, far_cam in [(["--camera", "gltf", *size], ["--camera", "gltf", *size]),
                               (["--camera", tmp_path / "cam_local.json"],
                                ["--camera", tmp_path / "cam_far.json"])]:
        a = pick_all(vk, local, local_cam, "--time", "0.7")
        b = pick_all(vk, far, far_cam, "--time", "0.7")
        share, worst = compare_picks(a, b, UTM)
        assert share >= 0.99 and worst <= 1e-3, (share, worst)
        still = pick_all(vk, local, local_cam, "--time", "0")
        assert sum(x["triangle"] != y["triangle"] for x, y in zip(a, still)) > 100  # it moved


OFFSETS = [1e3, 1e5, 1e6, 4e6]


def moved_obj(path, tris, offset):
    """tris + offset along (1, -1, 0.5) axes as doubles, written exactly (repr)."""
    shift = offset * np.array([1.0, -1.0, 0.5])
    with open(path, "w") as f:
        f.writelines(f"v {x!r} {y!r} {z!r}\n" for x, y, z in (tris.reshape(-1, 3) + shift).tolist())
        f.writelines(f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n" for i in range(len(tris)))
    return path, shift


@pytest.mark.parametrize("offset", OFFSETS)
def test_float64_oracle_cast_far_from_the_origin(vk, tmp_path, offset):
    tris = soup(11, 300).astype(np.float64)
    mesh, shift = moved_obj(tmp_path / "soup.obj", tris, offset)
    rng = np.random.default_rng(5)
    orig, dirs = random_rays(rng, tris, 1200)
    tmin, tmax = random_bounds(rng, orig, dirs, tris)
    # The rays in world coordinates, float64: the oracle's rays moved with the mesh.
    rays = np.column_stack([orig.astype(np.float64) + shift, dirs, tmin, tmax]).astype("<f8")
    np.save(tmp_path / "rays.npy", rays)
    r = vk("cast", "--mesh", mesh, "--rays", tmp_path / "rays.npy", "--out", tmp_path / "h.npy")
    assert r.code == 0, r.err
    h = np.load(tmp_path / "h.npy")
    check_cast(f"offset {offset:g}", (h["prim"], h["t"], h["a"], h["b"]), orig, dirs, tris,
               tmin, tmax)


def static_at(cam, tau):
    """The animated camera's pose at tau as a static camera (the same view)."""
    lam = tau / cam["duration"]
    out = {k: v for k, v in cam.items() if k not in ("o0", "o1", "a0", "a1", "duration")}
    out["eye"] = [(1 - lam) * p + lam * q for p, q in zip(cam["o0"], cam["o1"])]
    out["at"] = [(1 - lam) * p + lam * q for p, q in zip(cam["a0"], cam["a1"])]
    return out


@pytest.mark.parametrize("offset", OFFSETS)
def test_float64_oracle_frames_far_from_the_origin(vk, tmp_path, offset):
    tris = soup(7, 400).astype(np.float64)
    mesh, shift = moved_obj(tmp_path / "soup.obj", tris, offset)
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    extent = float(np.linalg.norm(hi - lo))
    rng = np.random.default_rng(2000)
    certain = total = 0
    for k in range(3):
        for _ in range(100):
            cam, tau = random_camera(rng, lo, hi)
            cam = static_at(cam, tau)
            result = oracle.cast_pixels(cam, 0.0, tris, extent)
            if (result[0][0] >= 0).mean() >= 0.2:
                break
        moved = dict(cam, eye=(np.array(cam["eye"]) + shift).tolist(),
                     at=(np.array(cam["at"]) + shift).tolist())
        (tmp_path / "cam.json").write_text(json.dumps(moved))
        out = tmp_path / f"out{k}"
        r = vk("frames", "--mesh", mesh, "--camera", tmp_path / "cam.json", "--fps", 1,
               "--out", out, "--quiet")
        assert r.code == 0, r.err
        hits = np.load(out / "frame_00000.npy")
        w, h = cam["width"], cam["height"]
        assert hits.shape == (h, w)
        c, _, _, _ = check_pixels(f"offset {offset:g} camera {k} {json.dumps(moved)}", hits,
                                  result, tris, extent)
        certain += c
        total += hits.size
    assert certain >= 0.9 * total, (certain, total)


def save_f8(path, rows):
    np.save(path, np.asarray(rows, dtype="<f8"))


def test_non_finite_and_overflowing_inputs_are_refused(vk, write, tmp_path):
    square = write("square.obj", "v -1 -1 -5\nv 1 -1 -5\nv 1 1 -5\nf 1 2 3\n")
    for bad in ["nan,0,0", "inf,0,0", "1e400,0,0", "1,2", "1,2,3,4", "x", ""]:
        r = vk("info", "--mesh", square, "--origin", bad)
        assert r.code == 2 and "--origin" in r.err and "X,Y,Z" in r.err, (bad, r.err)
    r = vk("info", "--mesh", square, "--origin", "1e39,0,0")
    assert r.code == 2 and "not a finite float offset from the origin (1e+39, 0, 0)" in r.err, r.err
    r = vk("info", "--mesh", write("big.obj", "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"))
    assert r.code == 2 and "out of float range" in r.err, r.err
    # A camera whose eye is no float offset from the scene's origin.
    far = write("far.obj", "v 4e6 0 0\nv 4000001 0 0\nv 4e6 1 0\nf 1 2 3\n")
    cam = write("cam.json", {"eye": [1e300, 0, 5], "at": [4e6, 0, 0], "width": 4, "height": 4,
                             "fovy_deg": 60, "near": 0.1, "far": 100})
    r = vk("pick", "--mesh", far, "--camera", cam, "--pixel", "1,1")
    assert r.code == 2 and '"eye[0]" is out of float range as an offset' in r.err, r.err
    # float64 rays: far beyond float, NaN, infinite.
    for row, message in [([1e300, 0, 5, 0, 0, -1], "ray 0: value 0 (1e+300) is out of float range"),
                         ([0, 0, 5, 0, 0, 1e300], "ray 0: value 5 (1e+300) is out of float range"),
                         ([math.nan, 0, 5, 0, 0, -1], "ray 0"),
                         ([math.inf, 0, 5, 0, 0, -1], "ray 0")]:
        save_f8(tmp_path / "r.npy", [row])
        r = vk("cast", "--mesh", square, "--rays", tmp_path / "r.npy", "--out", tmp_path / "h.npy")
        assert r.code == 2 and message in r.err, (row, r.err)


def test_float64_rays_near_the_origin_are_the_float32_rays(vk, write, tmp_path):
    """With origin (0, 0, 0), float64 rays are rounded once: the same hits as float32."""
    square = write("square.obj", "v -1 -1 -5\nv 1 -1 -5\nv 1 1 -5\nv -1 1 -5\nf 1 2 3 4\n")
    rng = np.random.default_rng(3)
    rays = np.column_stack([rng.uniform(-1, 1, (200, 2)), np.zeros(200),
                            rng.uniform(-0.3, 0.3, (200, 2)), -np.ones(200)])
    outs = []
    for dtype in ("<f4", "<f8"):
        np.save(tmp_path / "r.npy", rays.astype(np.float32).astype(dtype))
        r = vk("cast", "--mesh", square, "--rays", tmp_path / "r.npy", "--out", tmp_path / "h.npy")
        assert r.code == 0, r.err
        outs.append((tmp_path / "h.npy").read_bytes())
    assert outs[0] == outs[1]
    assert (np.load(tmp_path / "h.npy")["prim"] >= 0).sum() > 50


def test_every_text_and_double_format_reads_far_positions_in_double(vk, tmp_path):
    """Two millimetre triangles at UTM coordinates: OBJ, ASCII STL and PLY (ASCII, binary
    double) give the same stored triangles about the same origin, none of zero area; about
    origin zero they round to float where they lie and vanish."""
    corners = [[(512345.001, 4012345.002, 1.5), (512345.002, 4012345.002, 1.5),
                (512345.001, 4012345.003, 1.5)],
               [(512345.002, 4012345.002, 1.5), (512345.002, 4012345.003, 1.5),
                (512345.001, 4012345.003, 1.5)]]
    text = [[f"{c:.6f}" for c in v] for tri in corners for v in tri]
    obj = tmp_path / "m.obj"
    obj.write_text("".join(f"v {' '.join(v)}\n" for v in text) + "f 1 2 3\nf 4 5 6\n")
    stl = tmp_path / "m.stl"
    stl.write_text("solid default\n" + "".join(
        "facet normal 0 0 1\nouter loop\n" + "".join(f"vertex {' '.join(v)}\n" for v in text[3 * i:3 * i + 3])
        + "endloop\nendfacet\n" for i in range(2)) + "endsolid default\n")
    header = ("ply\nformat {}\nelement vertex 6\nproperty double x\nproperty double y\n"
              "property double z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n")
    ply = tmp_path / "m.ply"
    ply.write_text(header.format("ascii 1.0") + "".join(f"{' '.join(v)}\n" for v in text)
                   + "3 0 1 2\n3 3 4 5\n")
    plyb = tmp_path / "mb.ply"
    body = b"".join(struct.pack("<3d", *(float(c) for c in v)) for v in text)
    body += b"".join(struct.pack("<B3i", 3, *f) for f in [(0, 1, 2), (3, 4, 5)])
    plyb.write_bytes(header.format("binary_little_endian 1.0").encode() + body)
    infos = [json.loads(vk("info", "--mesh", m).out) for m in (obj, stl, ply, plyb)]
    for i in infos:
        assert i["zero_area_triangles"] == 0 and i["origin"] == infos[0]["origin"], i
        assert i["hash"] == infos[0]["hash"], (i["mesh"], i["hash"], infos[0]["hash"])
    for m in (obj, stl, ply, plyb):
        zero = json.loads(vk("info", "--mesh", m, "--origin", "zero").out)
        assert zero["zero_area_triangles"] == 2, zero
