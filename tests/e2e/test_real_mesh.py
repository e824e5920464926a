"""A pick on the real meshes of ../shared/meshes agrees with an independent ray caster.

The independent caster is the float64 oracle's Moller-Trumbore (float64_oracle.py, numpy,
sharing no code with vkpick); it casts the very ray vkpick reports for each pixel."""
import numpy as np
import pytest

import float64_oracle as oracle

from conftest import shared_meshes


def nearest(tris, o, d, near, far, depth_scale):
    """The nearest triangle the float64 test hits within the eye-depth clip, and its t."""
    n = len(tris)
    th, a, b, margin = oracle.intersect(np.broadcast_to(o, (n, 3)), np.broadcast_to(d, (n, 3)), tris)
    depth = th * depth_scale
    with np.errstate(invalid="ignore"):
        hit = (margin >= 0) & (th > 0) & (depth >= near) & (depth <= far)
    if not hit.any():
        return -1, np.inf
    th = np.where(hit, th, np.inf)
    k = int(np.argmin(th))
    return k, th[k]


@pytest.mark.parametrize("name", ["stanford-bunny.obj", "CornellBox-Original.obj", "suzanne.obj"])
def test_pick_agrees_with_independent_caster(vk, write, name):
    meshes = shared_meshes()
    if meshes is None:
        pytest.skip("../shared/meshes is absent: real-mesh test skipped")
    path = meshes / name
    tris = oracle.read_obj(path)
    lo, hi = tris.reshape(-1, 3).min(axis=0), tris.reshape(-1, 3).max(axis=0)
    centre = (lo + hi) / 2
    radius = float(np.linalg.norm(hi - lo)) / 2
    eye = centre + radius * np.array([0.3, 0.2, 1.6])
    near, far = 0.1 * radius, 10 * radius
    cam = {"eye": eye.tolist(), "at": centre.tolist(), "width": 64, "height": 48,
           "fovy_deg": 50, "near": near, "far": far}
    cam_path = write("cam.json", cam)
    pixels = [(x, y) for x in range(2, 64, 9) for y in range(1, 48, 7)]
    args = ["pick", "--mesh", path, "--camera", cam_path]
    for x, y in pixels:
        args += ["--pixel", f"{x},{y}"]
    r = vk(*args)
    assert r.code == 0, r.err
    picks = r.json_lines()
    assert len(picks) == len(pixels)
    z = (eye - centre) / np.linalg.norm(eye - centre)
    hits = 0
    for p in picks:
        o = np.array(p["ray"]["origin"], dtype=np.float64)
        d = np.array(p["ray"]["direction"], dtype=np.float64)
        k, th = nearest(tris, o, d, near, far, float(-d @ z))
        if k < 0:
            assert p["hit"] is False, p
            continue
        hits += 1
        assert p["hit"] is True, (p, k, th)
        assert p["t"] == pytest.approx(th, rel=1e-4), (p, k, th)
        # At a shared edge both casters may pick either neighbour; the distance is what
        # must agree there, and away from edges the triangle too.
        if p["triangle"] != k:
            assert abs(p["t"] - th) <= 1e-5 * th, (p, k, th)
    assert hits >= len(pixels) // 5, f"the camera should see {name}"
