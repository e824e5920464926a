"""Scenes cast as instances (docs/conventions.md, "Animated glTF"; docs/architecture.md,
"Two-level BVH (instances)"): on the Vulkan BVH backend a glTF scene cast as instances
keeps each mesh on the device once and places it per node (VKPICK_INSTANCES=always here,
or auto on a large scene whose meshes repeat). The answers must be the flattened soup's,
byte for byte (brute force and the CPU reference cast that soup), and the device must
hold one copy of the mesh plus the instances. (ctest's e2e.instances also runs
test_animation.py with every scene as instances.)"""
import json

import numpy as np
import pytest

from test_animation import Doc, run_frames

NODES = 100
CAMERA = {"eye": [0, 4, 30], "at": [0, 0, 0], "width": 96, "height": 72, "fovy_deg": 50, "near": 0.5,
          "far": 200}


def uv_sphere(rings=20, segments=20):
    """A closed UV sphere of radius 1: 2 * segments * (rings - 1) triangles."""
    pos = [[0.0, 1.0, 0.0]]
    for i in range(1, rings):
        th = np.pi * i / rings
        for j in range(segments):
            ph = 2 * np.pi * j / segments
            pos.append([np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)])
    pos.append([0.0, -1.0, 0.0])
    ring = lambda i, j: 1 + (i - 1) * segments + j % segments
    idx = []
    for j in range(segments):
        idx += [0, ring(1, j + 1), ring(1, j)]
        idx += [len(pos) - 1, ring(rings - 1, j), ring(rings - 1, j + 1)]
    for i in range(1, rings - 1):
        for j in range(segments):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            idx += [a, b, d, a, d, c]
    return pos, idx


def placements(seed=7):
    """NODES random placements: rotations, non-uniform scales (some mirrored), spread
    over the view."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(NODES):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        s = rng.uniform(0.4, 1.3, size=3)
        if i % 7 == 0:
            s[0] = -s[0]  # a mirror
        t = [float(rng.uniform(-14, 14)), float(rng.uniform(-9, 9)), float(rng.uniform(-12, 6))]
        out.append({"translation": t, "rotation": [float(v) for v in q], "scale": [float(v) for v in s]})
    return out


def scene_file(tmp_path, name, shared):
    """NODES placements of one sphere: one mesh for all (shared) or a copy per node."""
    doc = Doc()
    pos, idx = uv_sphere()
    mesh = doc.mesh("ball", pos, idx) if shared else None
    for i, p in enumerate(placements()):
        m = mesh if shared else doc.mesh(f"ball {i}", pos, idx)
        doc.gltf["scenes"][0]["nodes"].append(doc.node(name=f"ball_{i}", mesh=m, **p))
    path = tmp_path / name
    path.write_text(json.dumps(doc.json()))
    return path


@pytest.fixture
def cam(tmp_path):
    path = tmp_path / "cam.json"
    path.write_text(json.dumps(CAMERA))
    return path


def frame_bytes(out, manifest):
    return (out / manifest["frames"][0]["npy"]).read_bytes()


def test_repeated_meshes_are_instances_and_exact(vk, tmp_path, cam, monkeypatch):
    monkeypatch.setenv("VKPICK_INSTANCES", "always")
    shared = scene_file(tmp_path, "shared.gltf", shared=True)
    runs = {}
    for b in [("--accel", "bvh"), ("--accel", "brute"), ("--backend", "cpu")]:
        out = tmp_path / f"out_{b[1]}"
        runs[b[1]] = (out, run_frames(vk, shared, cam, out, "--frames", "0:1", *b))
    out, m = runs["bvh"]
    assert m["run"]["instances"] == NODES
    assert runs["brute"][1]["run"]["instances"] == 0  # brute force casts the flattened soup
    assert "instances" not in runs["cpu"][1]["run"]
    want = frame_bytes(*runs["cpu"])
    hits = np.load(out / m["frames"][0]["npy"])
    assert (hits["prim"] >= 0).mean() > 0.1  # the balls fill a good part of the view
    assert len(np.unique(hits["prim"][hits["prim"] >= 0] // 760)) > NODES // 3
    for name, (o, mm) in runs.items():
        assert frame_bytes(o, mm) == want, name


def test_a_mesh_used_by_many_nodes_is_stored_once(vk, tmp_path, cam, monkeypatch):
    monkeypatch.setenv("VKPICK_INSTANCES", "always")
    shared = scene_file(tmp_path, "shared.gltf", shared=True)
    copies = scene_file(tmp_path, "copies.gltf", shared=False)
    a = run_frames(vk, shared, cam, tmp_path / "a", "--frames", "0:1")
    monkeypatch.setenv("VKPICK_INSTANCES", "never")  # the copies as one flat soup
    b = run_frames(vk, copies, cam, tmp_path / "b", "--frames", "0:1")
    assert a["run"]["instances"] == NODES and b["run"]["instances"] == 0
    # The same triangles, numbered the same, so the same bytes; a quarter of the memory at
    # most (one 760-triangle mesh and its BVH against 76,000 triangles and theirs).
    assert frame_bytes(tmp_path / "a", a) == frame_bytes(tmp_path / "b", b)
    assert a["run"]["device_bytes"] * 4 < b["run"]["device_bytes"], (a["run"], b["run"])


def test_a_moving_scene_is_instances(vk, tmp_path, monkeypatch):
    monkeypatch.setenv("VKPICK_INSTANCES", "always")
    out = tmp_path / "orbit"
    r = vk("frames", "--mesh", "builtin:orbit", "--fps", "2", "--frames", "0:2", "--out", out, "--quiet")
    assert r.code == 0, r.err
    assert json.loads((out / "frames.json").read_text())["run"]["instances"] > 0


def test_auto_casts_small_scenes_flat_and_large_repeated_ones_as_instances(vk, tmp_path, cam,
                                                                           monkeypatch):
    shared = scene_file(tmp_path, "shared.gltf", shared=True)
    monkeypatch.delenv("VKPICK_INSTANCES", raising=False)
    assert run_frames(vk, shared, cam, tmp_path / "auto", "--frames", "0:1")["run"]["instances"] == 0
    monkeypatch.setenv("VKPICK_INSTANCES", "never")
    assert run_frames(vk, shared, cam, tmp_path / "never", "--frames", "0:1")["run"]["instances"] == 0
    monkeypatch.setenv("VKPICK_INSTANCES", "sometimes")
    r = vk("frames", "--mesh", shared, "--camera", cam, "--fps", "1", "--out", tmp_path / "bad", "--quiet")
    assert r.code == 2 and "VKPICK_INSTANCES" in r.err and "auto, always or never" in r.err, r.err
    # 5,600 placements of the 760-triangle sphere: 4.26M triangles flattened, over
    # kInstancingMinTriangles (host/scene/scene_instances.h), so auto places instances.
    monkeypatch.setenv("VKPICK_INSTANCES", "auto")
    doc = Doc()
    pos, idx = uv_sphere()
    mesh = doc.mesh("ball", pos, idx)
    for i in range(5600):
        doc.gltf["scenes"][0]["nodes"].append(
            doc.node(name=f"b{i}", mesh=mesh, translation=[(i % 75) * 2.5 - 92, (i // 75) * 2.5 - 92, -150]))
    big = tmp_path / "big.gltf"
    big.write_text(json.dumps(doc.json()))
    small_cam = tmp_path / "small_cam.json"
    small_cam.write_text(json.dumps(dict(CAMERA, width=24, height=18, eye=[0, 0, 0], at=[0, 0, -1],
                                         fovy_deg=40, far=400)))
    m = run_frames(vk, big, small_cam, tmp_path / "big", "--frames", "0:1")
    assert m["run"]["instances"] == 5600
    assert m["frames"][0]["hits"] > 0
