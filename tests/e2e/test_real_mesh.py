"""A pick on the real meshes of ../shared/meshes agrees with an independent ray caster.

The independent caster is a vectorised Moller-Trumbore written here in numpy (float64),
sharing no code with vkpick; it casts the very ray vkpick reports for each pixel."""
import numpy as np
import pytest

from conftest import shared_meshes


def load_obj(path):
    verts, tris = [], []
    for line in open(path):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = []
            for tok in parts[1:]:
                i = int(tok.split("/")[0])
                idx.append(i - 1 if i > 0 else len(verts) + i)
            for k in range(1, len(idx) - 1):
                tris.append([idx[0], idx[k], idx[k + 1]])
    return np.array(verts, dtype=np.float64), np.array(tris, dtype=np.int64)


def nearest(v, t, o, d, near, far, depth_scale):
    p0, p1, p2 = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    e1, e2 = p1 - p0, p2 - p0
    pv = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pv)
    ok = np.abs(det) > 1e-300
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tv = o - p0
    a = np.einsum("ij,ij->i", tv, pv) * inv
    qv = np.cross(tv, e1)
    b = (qv @ d) * inv
    th = np.einsum("ij,ij->i", e2, qv) * inv
    depth = th * depth_scale
    hit = ok & (a >= 0) & (b >= 0) & (a + b <= 1) & (th > 0) & (depth >= near) & (depth <= far)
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
    v, t = load_obj(path)
    lo, hi = v[np.unique(t)].min(axis=0), v[np.unique(t)].max(axis=0)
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
        k, th = nearest(v, t, o, d, near, far, float(-d @ z))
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
