"""Animated glTF (docs/conventions.md, "Animated glTF"), checked against independent truth:

- the world matrices vkpick records in frames.json against a float64 sampler written here
  from the glTF 2.0 specification (STEP, LINEAR with spherical interpolation, CUBICSPLINE),
  sharing no code with vkpick;
- the scene at tau against the same file flattened by hand at tau (every mesh node a root
  with `matrix` = its world matrix as vkpick recorded it, same order, same names): pick
  output and frame NPY files byte-identical, for --accel bvh, --accel brute and
  --backend cpu, before the first key, on keys, between keys and after the last;
- glTF cameras against the same camera written as a camera file;
- the refusals (skins, morph targets, weights, bad keys, bad cameras, unknown animations);
- builtin:orbit.
The glTF files are written by the tests (JSON with a base64 data: buffer)."""
import base64
import json
import math
import os
import struct

import numpy as np
import pytest

from suite_support import SANITIZED

# Under the sanitizers (scripts/sanitize) without brute force: its host side is the BVH's
# (the same engine client with another --accel), and the engine is the same library in both
# builds; the main run compares all three. With VKPICK_INSTANCES set (the ctest entries
# e2e.animation.flat and .instanced) the BVH alone: the variable changes only how the
# Vulkan BVH casts a glTF scene, and brute force and the CPU reference cast the flattened
# soup whatever it says (docs/conventions.md, "Instances"), as e2e.animation checks.
INSTANCING_VARIANT = os.environ.get("VKPICK_INSTANCES", "auto") != "auto"
BACKENDS = [("--accel", "bvh")] + ([] if INSTANCING_VARIANT else
                                   [("--backend", "cpu")] + ([] if SANITIZED else [("--accel", "brute")]))


# ---- writing glTF ---------------------------------------------------------------------

class Doc:
    """A glTF document under construction: one buffer, one view and accessor per array."""

    def __init__(self):
        self.bin = bytearray()
        self.gltf = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}], "nodes": [],
                     "meshes": [], "accessors": [], "bufferViews": [], "buffers": []}

    def array(self, values, type_, component=5126):
        fmt = {5126: "<f", 5123: "<H"}[component]
        data = b"".join(struct.pack(fmt, v) for v in np.ravel(values).tolist())
        while len(self.bin) % 4:
            self.bin.append(0)
        self.gltf["bufferViews"].append({"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)})
        self.bin += data
        per = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[type_]
        self.gltf["accessors"].append({"bufferView": len(self.gltf["bufferViews"]) - 1, "componentType": component,
                                       "count": len(np.ravel(values)) // per, "type": type_})
        return len(self.gltf["accessors"]) - 1

    def mesh(self, name, positions, indices):
        pos = self.array(positions, "VEC3")
        idx = self.array(indices, "SCALAR", 5123)
        self.gltf["meshes"].append({"name": name, "primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]})
        return len(self.gltf["meshes"]) - 1

    def node(self, **fields):
        self.gltf["nodes"].append(fields)
        return len(self.gltf["nodes"]) - 1

    def animation(self, name, channels):
        """channels: [(node, path, interpolation, times, values)]; values per key (3 per key
        for CUBICSPLINE: in-tangent, value, out-tangent)."""
        samplers, chans = [], []
        for node, path, interp, times, values in channels:
            t = self.array(times, "SCALAR")
            v = self.array(values, "VEC4" if path == "rotation" else "VEC3")
            samplers.append({"input": t, "output": v, "interpolation": interp})
            chans.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})
        self.gltf.setdefault("animations", []).append({"name": name, "samplers": samplers, "channels": chans})

    def json(self):
        g = json.loads(json.dumps(self.gltf))
        g["buffers"] = [{"byteLength": len(self.bin),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()}]
        return g


CUBE_POS = [[x, y, z] for z in (-0.5, 0.5) for y in (-0.5, 0.5) for x in (-0.5, 0.5)]
CUBE_IDX = [0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5]
QUAD_POS = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
QUAD_IDX = [0, 1, 2, 0, 2, 3]


def zrot(deg):
    h = math.radians(deg) / 2
    return [0.0, 0.0, math.sin(h), math.cos(h)]


def yrot(deg):
    h = math.radians(deg) / 2
    return [0.0, math.sin(h), 0.0, math.cos(h)]


def animated_doc():
    """A static floor; an animated arm (translation LINEAR, rotation LINEAR across a negative
    dot product, scale STEP) carrying a static hand, which carries a finger (CUBICSPLINE
    translation); a spinner (CUBICSPLINE rotation). Keys end at different times."""
    d = Doc()
    cube = d.mesh("cube", CUBE_POS, CUBE_IDX)
    quad = d.mesh("quad", QUAD_POS, QUAD_IDX)
    floor = d.node(name="floor", mesh=cube, translation=[0, -2.5, -9], scale=[12, 0.2, 12])
    finger = d.node(name="finger", mesh=cube, translation=[0.8, 0.8, 0.2], scale=[0.4, 0.4, 0.4])
    hand = d.node(name="hand", mesh=quad, translation=[1.6, 0, 0], scale=[0.7, 0.7, 0.7], children=[finger])
    arm = d.node(name="arm", mesh=cube, translation=[0, 0, -8], children=[hand])
    spinner = d.node(name="spinner", mesh=cube, translation=[-3, 1, -9], rotation=yrot(10))
    d.gltf["scenes"][0]["nodes"] = [floor, arm, spinner]
    q2 = [-c for c in zrot(200)]  # the same rotation as zrot(200); dot(zrot(100), q2) < 0
    d.animation("wave", [
        (arm, "translation", "LINEAR", [0.5, 1.0, 2.0], [[0, 0, -8], [1, 0.5, -8], [-1, -0.5, -7]]),
        (arm, "rotation", "LINEAR", [0.0, 1.0, 2.0], [zrot(0), zrot(100), q2]),
        (arm, "scale", "STEP", [0.0, 0.75, 1.5], [[1, 1, 1], [1.5, 0.8, 1], [0.7, 1.2, 1]]),
        (finger, "translation", "CUBICSPLINE", [0.25, 1.25],
         [[0, 0, 0], [0.8, 0.8, 0.2], [2, -1, 0], [1, 3, 0], [-0.5, 1.5, 0.5], [0, 0, 0]]),
        (spinner, "rotation", "CUBICSPLINE", [0.0, 1.0, 1.75],
         [[0, 0, 0, 0], yrot(10), [0, 1, 0, 0.2], [0, 0.5, 0, 0], yrot(120), [0, 0.5, 0, 0],
          [0, 0.3, 0, 0], yrot(250), [0, 0, 0, 0]]),
    ])
    d.gltf["animations"].append({"name": "idle", "samplers": [], "channels": []})
    return d


CAMERA = {"eye": [0, 1, 6], "at": [0, -0.5, -8], "width": 48, "height": 36, "fovy_deg": 60, "near": 0.1,
          "far": 100}
# Frames at tau = k / 4: 0 (before the arm's first translation key), 0.25, 0.5 .. 2.0 (keys
# and between them; the finger's last key is 1.25, the spinner's 1.75).
FPS = 4
PICK_TIMES = [-0.5, 0.0, 0.3, 0.75, 1.0, 1.37, 2.0, 2.6]


# ---- the independent float64 sampler (glTF 2.0 specification, Appendix C) -------------

def f32(values):
    return np.asarray(values, dtype=np.float32).astype(np.float64)


def spec_sample(interp, times, values, path, tau):
    times = f32(times)
    per = 3 if interp == "CUBICSPLINE" else 1
    vals = f32(values).reshape(len(times), per, -1)
    v = vals[:, 1 if per == 3 else 0]
    if tau <= times[0]:
        return v[0]
    if tau >= times[-1]:
        return v[-1]
    k = int(np.searchsorted(times, tau, side="right")) - 1
    td = times[k + 1] - times[k]
    t = (tau - times[k]) / td
    if interp == "STEP":
        return v[k]
    if interp == "LINEAR":
        if path != "rotation":
            return (1 - t) * v[k] + t * v[k + 1]
        q0, q1 = v[k], v[k + 1]
        d = float(np.dot(q0, q1))
        s = -1.0 if d < 0 else 1.0
        a = math.acos(min(1.0, abs(d)))
        return (math.sin(a * (1 - t)) * q0 + s * math.sin(a * t) * q1) / math.sin(a)
    b_k, a_k1 = vals[k, 2], vals[k + 1, 0]
    p = ((2 * t**3 - 3 * t**2 + 1) * v[k] + td * (t**3 - 2 * t**2 + t) * b_k
         + (-2 * t**3 + 3 * t**2) * v[k + 1] + td * (t**3 - t**2) * a_k1)
    return p / np.linalg.norm(p) if path == "rotation" else p


def trs(t, r, s):
    x, y, z, w = r
    rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = rot @ np.diag(s)
    m[:3, 3] = t
    return m


def spec_world_matrices(doc, animation, tau):
    """{node index: world matrix (4x4, row-major numpy)} of the scene's nodes at tau."""
    g = doc.gltf
    local = {}
    for i, n in enumerate(g["nodes"]):
        local[i] = {"translation": np.array(n.get("translation", [0, 0, 0]), float),
                    "rotation": np.array(n.get("rotation", [0, 0, 0, 1]), float),
                    "scale": np.array(n.get("scale", [1, 1, 1]), float)}
    for node, path, interp, times, values in animation:
        local[node][path] = spec_sample(interp, times, values, path, tau)
    world = {}

    def visit(i, parent):
        n = local[i]
        world[i] = parent @ trs(n["translation"], n["rotation"], n["scale"])
        for c in g["nodes"][i].get("children", []):
            visit(c, world[i])
    for r in g["scenes"][0]["nodes"]:
        visit(r, np.eye(4))
    return world


WAVE = None


def wave_channels():
    """The channels animated_doc() gives its "wave" animation, as the sampler takes them."""
    global WAVE
    if WAVE is None:
        d = animated_doc()
        g = d.json()
        acc = g["accessors"]
        raw = base64.b64decode(g["buffers"][0]["uri"].split(",", 1)[1])

        def read(a):
            view = g["bufferViews"][acc[a]["bufferView"]]
            n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc[a]["type"]] * acc[a]["count"]
            return list(struct.unpack_from(f"<{n}f", raw, view["byteOffset"]))
        anim = g["animations"][0]
        WAVE = [(c["target"]["node"], c["target"]["path"], anim["samplers"][c["sampler"]]["interpolation"],
                 read(anim["samplers"][c["sampler"]]["input"]), read(anim["samplers"][c["sampler"]]["output"]))
                for c in anim["channels"]]
    return WAVE


# ---- the flattened static file --------------------------------------------------------

def preorder(g):
    out = []

    def visit(i):
        out.append(i)
        for c in g["nodes"][i].get("children", []):
            visit(c)
    for r in g["scenes"][0]["nodes"]:
        visit(r)
    return out


def flattened(doc_json, recorded):
    """The document with each mesh node a root in pre-order: a moving node with `matrix` =
    its world matrix as recorded (16 numbers, column-major), a static root as it is."""
    g = json.loads(json.dumps(doc_json))
    g.pop("animations", None)
    nodes = []
    for i in preorder(doc_json):
        n = doc_json["nodes"][i]
        if "mesh" not in n:
            continue
        if i in recorded:
            nodes.append({"name": n["name"], "mesh": n["mesh"], "matrix": recorded[i]})
        else:
            assert not any(i in doc_json["nodes"][p].get("children", []) for p in range(len(doc_json["nodes"])))
            nodes.append({k: v for k, v in n.items() if k != "children"})
    g["nodes"] = nodes
    g["scenes"] = [{"nodes": list(range(len(nodes)))}]
    return g


def pixels(cam, step=5):
    return [f"{x},{y}" for y in range(1, cam["height"], step) for x in range(2, cam["width"], step)]


def pick_args(mesh, cam_path, tau, backend, px):
    out = ["pick", "--mesh", mesh, "--camera", cam_path, "--time", repr(tau), *backend]
    for p in px:
        out += ["--pixel", p]
    return out


@pytest.fixture
def animated(tmp_path):
    doc = animated_doc()
    path = tmp_path / "animated.gltf"
    path.write_text(json.dumps(doc.json()))
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(CAMERA))
    return doc, path, cam


def run_frames(vk, mesh, cam, out, *extra):
    fps = [] if "--fps" in extra else ["--fps", FPS]
    r = vk("frames", "--mesh", mesh, "--camera", cam, *fps, "--out", out, "--quiet", *extra)
    assert r.code == 0, r.err
    return json.loads((out / "frames.json").read_text())


def test_world_matrices_match_the_specification(vk, animated, tmp_path):
    doc, path, cam = animated
    m = run_frames(vk, path, cam, tmp_path / "out", "--backend", "cpu")
    # "wave" and "idle" (no channels) target no property twice: both play by default.
    assert m["animation"] == {"index": "all", "name": None, "duration": 2.0, "channels": 5}
    assert [f["tau"] for f in m["frames"]] == [k / FPS for k in range(9)]
    for f in m["frames"]:
        want = spec_world_matrices(doc, wave_channels(), f["tau"])
        # The moving nodes: the animated ones and their descendants, in pre-order.
        assert [(n["node"], n["name"]) for n in f["nodes"]] == [(3, "arm"), (2, "hand"), (1, "finger"),
                                                                (4, "spinner")]
        for n in f["nodes"]:
            got = np.array(n["world"], float).reshape(4, 4).T  # column-major
            np.testing.assert_allclose(got, want[n["node"]], rtol=1e-12, atol=1e-12,
                                       err_msg=f"node {n['name']} at tau {f['tau']}")


def test_frames_equal_the_flattened_file(vk, animated, tmp_path):
    doc, path, cam = animated
    runs = {b: run_frames(vk, path, cam, tmp_path / f"anim_{b[1]}", *b) for b in BACKENDS}
    seen = set()
    for f in runs[BACKENDS[0]]["frames"]:
        recorded = {n["node"]: n["world"] for n in f["nodes"]}
        static = tmp_path / f"static_{f['k']}.gltf"
        static.write_text(json.dumps(flattened(doc.json(), recorded)))
        for b in BACKENDS:
            out = tmp_path / f"static_{f['k']}_{b[1]}"
            m = run_frames(vk, static, cam, out, *b)
            assert len(m["frames"]) == 1 and "animation" not in m
            anim_npy = (tmp_path / f"anim_{b[1]}" / f["npy"]).read_bytes()
            assert anim_npy == (out / m["frames"][0]["npy"]).read_bytes(), (f["tau"], b)
            seen.add(anim_npy)
    assert len(seen) >= 6  # the scene moves: the frames differ


def test_picks_equal_the_flattened_file(vk, animated, tmp_path):
    doc, path, cam = animated
    px = pixels(CAMERA)
    moved = set()
    for tau in PICK_TIMES:
        # The world matrices at tau as vkpick records them: frame 1 of a run at fps 1 / tau
        # is at (about) tau, and is then picked at its exact time. Before every first key
        # (tau <= 0) the poses are frame 0's, after every last key (tau > 2) the last's:
        # the values held are the same doubles.
        d = tmp_path / f"rec_{tau}"
        if tau <= 0:
            m = run_frames(vk, path, cam, d, "--backend", "cpu", "--frames", "0:1")
        else:
            fps = repr(1 / min(tau, 2.0))
            m = run_frames(vk, path, cam, d, "--backend", "cpu", "--fps", fps, "--frames", "1:2")
        frame = m["frames"][0]
        recorded = {n["node"]: n["world"] for n in frame["nodes"]}
        if 0 < tau <= 2:
            assert abs(frame["tau"] - tau) <= 1e-15 * tau, (frame["tau"], tau)
            tau = frame["tau"]
        static = tmp_path / f"static_{tau}.gltf"
        static.write_text(json.dumps(flattened(doc.json(), recorded)))
        for b in BACKENDS:
            a = vk(*pick_args(path, cam, tau, b, px))
            s = vk(*pick_args(static, cam, tau, b, px))
            assert a.code == 0 and s.code == 0, (a.err, s.err)
            assert a.out == s.out, (tau, b)
            moved.add(a.out)
        if tau < 0:
            # Before every first key: the same as at 0 (the first values are held).
            a0 = vk(*pick_args(path, cam, 0.0, ("--backend", "cpu"), px)).out
            neg = vk(*pick_args(path, cam, tau, ("--backend", "cpu"), px)).out
            assert neg.replace('"time":-0.5', '"time":0.0') == a0
    assert len(moved) >= 5


def test_select_equals_the_flattened_file(vk, animated, tmp_path):
    doc, path, cam = animated
    tau = 1.5
    m = run_frames(vk, path, cam, tmp_path / "rec", "--backend", "cpu", "--frames", "6:7")
    assert m["frames"][0]["tau"] == tau
    static = tmp_path / "static.gltf"
    static.write_text(json.dumps(flattened(doc.json(), {n["node"]: n["world"] for n in m["frames"][0]["nodes"]})))
    for extra in ([], ["--through"]):
        a = vk("select", "--mesh", path, "--camera", cam, "--time", tau, "--rect", "0,0,47,35", *extra)
        s = vk("select", "--mesh", static, "--camera", cam, "--time", tau, "--rect", "0,0,47,35", *extra)
        assert a.code == 0 and a.out == s.out, (a.err, s.err)
    at0 = vk("select", "--mesh", path, "--camera", cam, "--rect", "0,0,47,35")
    assert at0.out != a.out


def test_nested_hierarchy_moves_a_static_child(vk, animated, tmp_path):
    """The hand has no channel of its own: it moves only with the arm."""
    doc, path, cam = animated
    m = run_frames(vk, path, cam, tmp_path / "out", "--backend", "cpu")
    hands = [tuple(n["world"]) for f in m["frames"] for n in f["nodes"] if n["name"] == "hand"]
    assert len(set(hands)) >= 5


def test_animation_none_and_a_static_file_are_as_before(vk, animated, tmp_path):
    doc, path, cam = animated
    rest = vk("info", "--mesh", path, "--animation", "none")
    assert rest.code == 0, rest.err
    g = doc.json()
    g.pop("animations")
    static = tmp_path / "rest.gltf"
    static.write_text(json.dumps(g))
    plain = vk("info", "--mesh", static)
    assert plain.code == 0, plain.err
    assert json.loads(rest.out)["hash"] == json.loads(plain.out)["hash"]
    assert "animations" not in json.loads(plain.out)
    info = json.loads(vk("info", "--mesh", path).out)
    assert info["animations"] == [{"index": 0, "name": "wave", "duration": 2.0, "channels": 5},
                                  {"index": 1, "name": "idle", "duration": 0.0, "channels": 0}]
    assert info["animation"] == "all"
    assert json.loads(vk("info", "--mesh", path, "--animation", "wave").out)["animation"] == 0
    px = pixels(CAMERA, 7)
    a = vk(*pick_args(path, cam, 1.0, ("--backend", "cpu"), px), "--animation", "none")
    s = vk(*pick_args(static, cam, 1.0, ("--backend", "cpu"), px))
    assert a.code == 0 and a.out == s.out
    # By name and index: "idle" has no channels, the rest pose at every time.
    for choice in ("idle", "1"):
        i = vk(*pick_args(path, cam, 1.0, ("--backend", "cpu"), px), "--animation", choice)
        assert i.out == s.out


def test_cast_time(vk, animated, tmp_path):
    doc, path, cam = animated
    rays = np.array([[0, 1, 6, x, y, -1] for x in np.linspace(-0.6, 0.6, 9) for y in np.linspace(-0.5, 0.3, 7)],
                    dtype="<f4")
    rays_path = tmp_path / "rays.npy"
    np.save(rays_path, rays)
    tau = 1.37
    d = tmp_path / "rec"
    m = run_frames(vk, path, cam, d, "--backend", "cpu", "--fps", repr(1 / tau), "--frames", "1:2")
    static = tmp_path / "static.gltf"
    static.write_text(json.dumps(flattened(doc.json(), {n["node"]: n["world"] for n in m["frames"][0]["nodes"]})))
    outs = []
    for mesh, extra in ((path, ["--time", repr(m["frames"][0]["tau"])]), (static, [])):
        out = tmp_path / f"hits_{len(outs)}.npy"
        r = vk("cast", "--mesh", mesh, "--rays", rays_path, "--out", out, "--quiet", *extra)
        assert r.code == 0, r.err
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    at0 = tmp_path / "hits_0s.npy"
    assert vk("cast", "--mesh", path, "--rays", rays_path, "--out", at0, "--quiet").code == 0
    assert at0.read_bytes() != outs[0]  # --time moves the scene


def test_resume_and_merge_refuse_another_animation(vk, animated, tmp_path):
    doc, path, cam = animated
    out = tmp_path / "out"
    run_frames(vk, path, cam, out, "--backend", "cpu", "--frames", "0:3")
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", out, "--quiet", "--backend", "cpu",
           "--resume", "--animation", "none")
    assert r.code == 2 and "another --animation" in r.err, r.err
    r = vk("frames", "--mesh", path, "--camera", cam, "--fps", FPS, "--out", out, "--quiet", "--backend", "cpu",
           "--resume")
    assert r.code == 0, r.err
    m = json.loads((out / "frames.json").read_text())
    assert len(m["frames"]) == 9 and m["run"]["frames_skipped"] == 3
    other = tmp_path / "other"
    run_frames(vk, path, cam, other, "--backend", "cpu", "--animation", "idle")
    r = vk("merge-manifests", "--out", tmp_path / "merged.json", out / "frames.json", other / "frames.json")
    assert r.code == 2 and "another --animation" in r.err, r.err


# ---- cameras from the file ------------------------------------------------------------

def camera_doc(camera, parent_translation=(0, 1, 0), channels=None):
    d = Doc()
    cube = d.mesh("cube", CUBE_POS, CUBE_IDX)
    quad = d.mesh("quad", QUAD_POS, QUAD_IDX)
    box = d.node(name="box", mesh=cube, translation=[-1.5, 2.5, 5], scale=[2, 2, 2])
    wall = d.node(name="wall", mesh=quad, translation=[0, 3, 0], scale=[8, 8, 1])
    cam_node = d.node(name="eye", camera=0, translation=[1, 2, 10], rotation=[0, 0.28, 0, 0.96])
    rig = d.node(name="rig", translation=list(parent_translation), children=[cam_node])
    d.gltf["scenes"][0]["nodes"] = [box, wall, rig]
    d.gltf["cameras"] = [camera]
    if channels:
        d.animation("dolly", [(cam_node if c[0] == "eye" else rig, *c[1:]) for c in channels])
    return d


PERSPECTIVE = {"name": "lens", "type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.05, "zfar": 50}}


def minus_z(x, y, z, w):
    """-Z of a node rotated by the unit quaternion (x, y, z, w)."""
    return (-(2 * (x * z + w * y)), -(2 * (y * z - w * x)), -(1 - 2 * (x * x + y * y)))


def camera_file(eye, forward, up, w, h, yfov=0.7, near=0.05, far=50):
    return {"eye": list(eye), "at": [e + f for e, f in zip(eye, forward)], "up": list(up), "width": w, "height": h,
            "fovy_deg": yfov * (180.0 / math.pi), "near": near, "far": far}


def test_gltf_camera_equals_the_camera_file(vk, tmp_path):
    doc = camera_doc(PERSPECTIVE)
    path = tmp_path / "cam.gltf"
    path.write_text(json.dumps(doc.json()))
    # Rotation (0, 0.28, 0, 0.96) about y; eye = parent (0, 1, 0) + (1, 2, 10). -Z of the
    # node: -(2 (xz + wy), 2 (yz - wx), 1 - 2 (x^2 + y^2)) = (-0.5376, 0, -0.8432); +Y: (0, 1, 0).
    forward = minus_z(0.0, 0.28, 0.0, 0.96)
    assert forward == pytest.approx((-0.5376, 0, -0.8432))
    cam = tmp_path / "same.json"
    cam.write_text(json.dumps(camera_file((1, 3, 10), forward, (0, 1, 0), 80, 60)))
    px = pixels({"width": 80, "height": 60}, 6)
    hits = None
    for spec in ("gltf", "gltf:eye", "gltf:lens"):
        for b in BACKENDS:
            a = vk("pick", "--mesh", path, "--camera", spec, "--size", "80x60", *b, *sum([["--pixel", p] for p in px], []))
            s = vk("pick", "--mesh", path, "--camera", cam, *b, *sum([["--pixel", p] for p in px], []))
            assert a.code == 0 and s.code == 0, (a.err, s.err)
            assert a.out == s.out, (spec, b)
            hits = a.json_lines()
    assert {h["object"]["name"] for h in hits if h["hit"]} == {"box", "wall"}
    # Default size 640x480.
    a = vk("pick", "--mesh", path, "--camera", "gltf", "--pixel", "639,479", "--backend", "cpu")
    assert a.code == 0, a.err
    assert vk("pick", "--mesh", path, "--camera", "gltf", "--pixel", "640,0").code == 2


def test_animated_gltf_camera_over_frames(vk, tmp_path):
    # The rig slides along x (LINEAR); the camera node turns (STEP) at 1 s.
    doc = camera_doc(PERSPECTIVE, channels=[
        ("rig", "translation", "LINEAR", [0.0, 2.0], [[0, 1, 0], [-2, 1, 0]]),
        ("eye", "rotation", "STEP", [0.0, 1.0], [[0, 0.28, 0, 0.96], [0, 0, 0, 1]]),
    ])
    path = tmp_path / "cam.gltf"
    path.write_text(json.dumps(doc.json()))
    out = tmp_path / "out"
    r = vk("frames", "--mesh", path, "--camera", "gltf", "--size", "40x30", "--fps", 2, "--out", out, "--quiet",
           "--backend", "cpu")
    assert r.code == 0, r.err
    m = json.loads((out / "frames.json").read_text())
    assert m["camera"]["gltf_camera"]["name"] == "lens" and m["camera"]["duration"] == 2.0
    assert [f["tau"] for f in m["frames"]] == [0, 0.5, 1.0, 1.5, 2.0]
    for f in m["frames"]:
        tau = f["tau"]
        rig_x = -2 * tau / 2
        eye = (1 + rig_x, 3, 10)
        # Before 1 s the rotation of test_gltf_camera_equals_the_camera_file (as float32, the
        # buffer's values), then none.
        forward = minus_z(*f32([0, 0.28, 0, 0.96])) if tau < 1 else (0, 0, -1)
        cam = tmp_path / f"cam_{tau}.json"
        cam.write_text(json.dumps(camera_file(eye, forward, (0, 1, 0), 40, 30)))
        s_out = tmp_path / f"s_{tau}"
        r = vk("frames", "--mesh", path, "--camera", cam, "--animation", "none", "--fps", 1, "--out", s_out,
               "--quiet", "--backend", "cpu")
        assert r.code == 0, r.err
        s = json.loads((s_out / "frames.json").read_text())["frames"][0]
        for key in ("eye", "at", "x", "y", "z", "view"):
            assert f[key] == s[key], (tau, key)
        assert (out / f["npy"]).read_bytes() == (s_out / s["npy"]).read_bytes(), tau
    # The camera moved: frames differ.
    assert len({(out / f["npy"]).read_bytes() for f in m["frames"]}) >= 4
    # Only the camera moves: the triangles are those at rest, so the service takes the scene
    # (its requests' times move the camera).
    r = vk("serve", "--mesh", path, "--camera", "gltf", "--backend", "cpu")
    assert r.code == 0, r.err


# ---- refusals ----------------------------------------------------------------------------

def expect_input_error(r, *words):
    assert r.code == 2, (r.code, r.out, r.err)
    assert r.out == ""
    assert len([l for l in r.err.splitlines() if l.strip()]) == 1, r.err
    for w in words:
        assert w.lower() in r.err.lower(), (w, r.err)


def bad_docs():
    def skin(g):
        g["nodes"][1]["skin"] = 0
        g["skins"] = [{"joints": [0]}]

    def morph(g):
        g["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": 0}]

    def weights(g):
        g["animations"][0]["channels"][0]["target"]["path"] = "weights"

    def matrix_node(g):
        n = g["nodes"][3]
        for k in ("translation", "rotation", "scale"):
            n.pop(k, None)
        n["matrix"] = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -8, 1]

    def target_out_of_range(g):
        g["animations"][0]["channels"][0]["target"]["node"] = 99

    def count_mismatch(g):
        s = g["animations"][0]["samplers"][0]
        s["output"] = g["animations"][0]["samplers"][2]["input"]  # SCALAR, not VEC3
    return [
        (skin, ["animated.gltf", "node 1 'finger'", "skins are not supported"]),
        (morph, ["animated.gltf", "morph targets are not supported"]),
        (weights, ["animated.gltf", "animation 0 'wave' channel 0", "node 3 'arm'", "weights"]),
        (matrix_node, ["animated.gltf", "node 3 'arm'", "has a matrix"]),
        (target_out_of_range, ["animated.gltf", "channel 0", "target node 99"]),
        (count_mismatch, ["animated.gltf", "sampler 0 output", "translation needs vec3"]),
    ]


@pytest.mark.parametrize("case", range(len(bad_docs())))
def test_refused_documents(vk, tmp_path, case):
    edit, words = bad_docs()[case]
    g = animated_doc().json()
    edit(g)
    path = tmp_path / "animated.gltf"
    path.write_text(json.dumps(g))
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(CAMERA))
    # Every command refuses it, also with --animation none and info.
    expect_input_error(vk("pick", "--mesh", path, "--camera", cam, "--pixel", "1,1"), *words)
    expect_input_error(vk("info", "--mesh", path, "--animation", "none"), *words)


def keyed_doc(times, values, interp="LINEAR"):
    d = Doc()
    cube = d.mesh("cube", CUBE_POS, CUBE_IDX)
    n = d.node(name="box", mesh=cube, translation=[0, 0, -5])
    d.gltf["scenes"][0]["nodes"] = [n]
    d.animation("keys", [(n, "translation", interp, times, values)])
    return d.json()


@pytest.mark.parametrize("times,values,interp,words", [
    ([0, 1, 1], [[0, 0, 0]] * 3, "LINEAR", ["sampler 0 input: key 2 time 1 is not after key 1 time 1",
                                            "increase strictly"]),
    ([0, 2, 1], [[0, 0, 0]] * 3, "STEP", ["key 2 time 1 is not after key 1 time 2"]),
    ([0, float("nan")], [[0, 0, 0]] * 2, "LINEAR", ["key 1 time is not finite"]),
    ([0, 1], [[0, 0, 0]] * 3, "LINEAR", ["3 values for 2 key times; LINEAR needs 2"]),
    ([0, 1], [[0, 0, 0]] * 2, "CUBICSPLINE", ["2 values for 2 key times; CUBICSPLINE needs 6"]),
    ([0, 1], [[0, 0, 0], [0, float("inf"), 0]], "LINEAR", ["output: value 1 is not finite"]),
])
def test_refused_keys(vk, tmp_path, times, values, interp, words):
    path = tmp_path / "keys.gltf"
    path.write_text(json.dumps(keyed_doc(times, values, interp)))
    expect_input_error(vk("info", "--mesh", path), "keys.gltf", "animation 0 'keys'", *words)


@pytest.mark.parametrize("choice,words", [
    ("walk", ["no animation named 'walk'", "0 'wave'", "1 'idle'", "or none"]),
    ("2", ["--animation 2 does not exist", "it has 2"]),
])
def test_unknown_animation(vk, animated, choice, words):
    doc, path, cam = animated
    expect_input_error(vk("pick", "--mesh", path, "--camera", cam, "--pixel", "1,1", "--animation", choice),
                       "animated.gltf", *words)


def test_animation_of_a_static_format(vk, tmp_path, write):
    obj = write("square.obj", "v -1 -1 -5\nv 1 -1 -5\nv 1 1 -5\nf 1 2 3\n")
    expect_input_error(vk("info", "--mesh", obj, "--animation", "0"), "square.obj", "no animations")
    assert vk("info", "--mesh", obj, "--animation", "none").code == 0


@pytest.mark.parametrize("camera,extra,words", [
    ({"name": "flat", "type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}, [],
     ["camera 0 'flat' (node 2)", "orthographic", "only perspective"]),
    ({"name": "far", "type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.05}}, [],
     ["camera 0 'far'", "no zfar", "infinite"]),
    (PERSPECTIVE, ["--size", "0x10"], ["--size", "wxh"]),
])
def test_refused_cameras(vk, tmp_path, camera, extra, words):
    path = tmp_path / "cam.gltf"
    path.write_text(json.dumps(camera_doc(camera).json()))
    expect_input_error(vk("pick", "--mesh", path, "--camera", "gltf", "--pixel", "1,1", *extra), *words)


def test_gltf_camera_needs_a_camera(vk, animated, tmp_path, write):
    doc, path, cam = animated
    expect_input_error(vk("pick", "--mesh", path, "--camera", "gltf", "--pixel", "1,1"),
                       "animated.gltf", "--camera gltf", "no camera")
    cpath = tmp_path / "cam.gltf"
    cpath.write_text(json.dumps(camera_doc(PERSPECTIVE).json()))
    expect_input_error(vk("pick", "--mesh", cpath, "--camera", "gltf:nope", "--pixel", "1,1"),
                       "no camera node or camera named 'nope'", "'eye' (camera 'lens')")
    obj = write("square.obj", "v -1 -1 -5\nv 1 -1 -5\nv 1 1 -5\nf 1 2 3\n")
    expect_input_error(vk("pick", "--mesh", obj, "--camera", "gltf", "--pixel", "1,1"), "not a glTF file")
    expect_input_error(vk("pick", "--mesh", obj, "--camera", cam, "--size", "10x10", "--pixel", "1,1"),
                       "--size applies to --camera gltf")


# ---- builtin:orbit -----------------------------------------------------------------------

ORBIT_CUBE = [-0.5, -0.5, -0.5, 0.5, -0.5, -0.5, 0.5, 0.5, -0.5, -0.5, 0.5, -0.5,
              -0.5, -0.5, 0.5, 0.5, -0.5, 0.5, 0.5, 0.5, 0.5, -0.5, 0.5, 0.5]
ORBIT_CUBE_IDX = [0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                  3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5]
ORBIT_GROUND = [-8, 0, -8, -8, 0, 8, 8, 0, 8, 8, 0, -8]


def orbit_static(recorded):
    """builtin:orbit flattened by hand: its geometry as builtin_scenes.h describes it, the
    moving nodes at their recorded world matrices."""
    d = Doc()
    cube = d.mesh("cube", np.reshape(ORBIT_CUBE, (-1, 3)), ORBIT_CUBE_IDX)
    ground = d.mesh("ground", np.reshape(ORBIT_GROUND, (-1, 3)), [0, 1, 2, 0, 2, 3])
    nodes = [d.node(name="ground", mesh=ground), d.node(name="sun", mesh=cube, translation=[0, 1, 0], scale=[2, 2, 2])]
    for node, name in ((3, "planet"), (4, "moon"), (5, "comet")):
        nodes.append(d.node(name=name, mesh=cube, matrix=recorded[node]))
    d.gltf["scenes"][0]["nodes"] = nodes
    return d.json()


def test_orbit_moves_and_equals_its_flattened_scene(vk, tmp_path):
    out = tmp_path / "orbit"
    r = vk("frames", "--mesh", "builtin:orbit", "--fps", 2, "--out", out, "--quiet")
    assert r.code == 0, r.err
    m = json.loads((out / "frames.json").read_text())
    assert m["animation"]["name"] == "orbit" and len(m["frames"]) == 9
    info = json.loads(vk("info", "--mesh", "builtin:orbit").out)
    camera = info["default_camera"]
    cam = tmp_path / "orbit_cam.json"
    cam.write_text(json.dumps(camera))
    px = pixels(camera, 23)
    objects = []
    for f in m["frames"][::2]:
        recorded = {n["node"]: n["world"] for n in f["nodes"]}
        assert {n["name"] for n in f["nodes"]} == {"pivot", "planet", "moon", "rider", "comet"}
        static = tmp_path / f"orbit_{f['k']}.gltf"
        static.write_text(json.dumps(orbit_static(recorded)))
        if f["k"] == 0:
            assert json.loads(vk("info", "--mesh", static).out)["hash"] == info["hash"]
        for b in BACKENDS:
            a = vk(*pick_args("builtin:orbit", cam, f["tau"], b, px))
            s = vk(*pick_args(static, cam, f["tau"], b, px))
            assert a.code == 0 and s.code == 0, (a.err, s.err)
            assert a.out == s.out, (f["tau"], b)
        objects.append(a.out)
    assert len(set(objects)) == len(objects)  # different hits at every time shown
    assert len({(out / f["npy"]).read_bytes() for f in m["frames"]}) == 9
    # Its riding camera.
    r = vk("pick", "--mesh", "builtin:orbit", "--camera", "gltf:rider", "--time", "1.5", "--pixel", "320,240")
    assert r.code == 0 and r.json_lines()[0]["hit"], r.err
