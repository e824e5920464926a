"""vkpick against the independent float64 oracle (float64_oracle.py, written from
docs/conventions.md alone): every pixel of frames cast for seeded random animated cameras
(random up vectors, asymmetric frusta and fovy, near/far planes cutting the mesh, eyes far
from the origin), on generated soups and the shared meshes, for the Vulkan backend with
both accelerations and the CPU reference; and random rays through `vkpick cast` and the
service's cast.

Where the oracle has one right answer the triangle must match exactly, t within T_REL and
the barycentrics' point within POINT_REL; elsewhere (a hit within the oracle's epsilons of an edge,
a tie or the clip planes) vkpick must give one of the oracle's candidates."""
import json
import math
import os

import numpy as np
import pytest

import float64_oracle as oracle
from conftest import shared_meshes
from serve_support import StdioServer

T_REL = 1e-4  # relative error of t (float32 frame, ray and vertices against float64)
# Distance between the points the barycentrics give, relative to max(t, |eye|, extent) and
# over the cosine of the ray's angle to the surface: float32 rounding of an eye far from
# the origin moves every hit point by its ulp, and a grazing ray moves it further.
POINT_REL = 2e-6
# At least this share of all pixels must have one right answer, and half of every frame's
# (a frame looking along coplanar overlapping faces, as the Cornell box has, is mostly ties).
MIN_CERTAIN = 0.9
SIZE = (32, 24)
# 20 cameras with `scripts/test --long` (VKPICK_LONG=1), 10 in a normal run (CI's 20-minute
# budget). (The sanitized run leaves this file out: conftest.py, SANITIZED_LEAVES_OUT.)
CAMERAS = 20 if os.environ.get("VKPICK_LONG") == "1" else 10
CONFIGS = [("vulkan", "bvh"), ("vulkan", "brute"), ("cpu", "bvh")]


def soup_obj(path, seed, n=400):
    """Random triangles of mixed sizes in a unit-ish box, as an OBJ file."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1, 1, (n, 1, 3))
    sizes = 10 ** rng.uniform(-2.5, -0.5, (n, 1, 1))
    verts = (centres + sizes * rng.normal(size=(n, 3, 3))).reshape(-1, 3).astype(np.float32)
    with open(path, "w") as f:
        f.writelines(f"v {x!r} {y!r} {z!r}\n" for x, y, z in verts.tolist())
        f.writelines(f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n" for i in range(n))
    return path


def random_camera(rng, lo, hi):
    """An animated camera around the box [lo, hi]: see the module docstring."""
    centre, extent = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    far_away = rng.random() < 0.15
    dist = extent * (rng.uniform(15, 40) if far_away else rng.uniform(0.9, 2.5))

    def eye():
        v = rng.normal(size=3)
        return centre + dist * v / np.linalg.norm(v)

    o0, a0 = eye(), centre + rng.uniform(-0.2, 0.2, 3) * extent
    o1 = o0 + rng.uniform(-0.3, 0.3, 3) * extent
    a1 = a0 + rng.uniform(-0.2, 0.2, 3) * extent
    while True:
        up = rng.normal(size=3)
        up /= np.linalg.norm(up)
        if all(np.linalg.norm(np.cross(up, o - a)) > 0.2 * np.linalg.norm(o - a)
               for o, a in ((o0, a0), (o1, a1))):
            break
    w, h = SIZE
    cam = {"o0": o0.tolist(), "o1": o1.tolist(), "a0": a0.tolist(), "a1": a1.tolist(),
           "duration": float(rng.uniform(0.5, 3)), "up": up.tolist(), "width": w, "height": h}
    # Near and far: sometimes through the mesh (oblique cuts), else around it.
    if rng.random() < 0.5:
        near = dist - extent * rng.uniform(0.0, 0.25)
        far = dist + extent * rng.uniform(0.05, 0.5)
    else:
        near, far = dist * rng.uniform(0.01, 0.3), dist + extent * 2
    half = math.atan(0.3 * extent / dist) * rng.uniform(0.6, 1.3)  # half of a view angle
    if rng.random() < 0.5:
        cam.update(fovy_deg=math.degrees(2 * half), near=near, far=far)
    else:  # an asymmetric frustum
        t = near * math.tan(half)
        l, r = sorted(rng.uniform(-1.3, 1.3, 2) * t * w / h)
        b, tt = sorted(rng.uniform(-1.3, 1.3, 2) * t)
        if r - l < 0.2 * t or tt - b < 0.2 * t:
            l, r, b, tt = -t, t * 0.5, -t * 0.7, t
        cam["frustum"] = {"l": l, "r": r, "b": b, "t": tt, "n": near, "f": far}
    tau = float(rng.uniform(0, cam["duration"]))
    return cam, tau


def scenes(tmp_path):
    out = [("soup", soup_obj(tmp_path / "soup.obj", 7), CAMERAS)]
    meshes = shared_meshes()
    if meshes is None:
        pytest.skip("../shared/meshes is not beside this checkout")
    out.append(("teapot", meshes / "teapot.obj", CAMERAS))
    out.append(("cornell", meshes / "CornellBox-Original.obj", CAMERAS // 2))
    out.append(("bunny", meshes / "stanford-bunny.obj", max(2, CAMERAS // 5)))
    return out


def check_pixels(label, hits, cam, tau, tris, extent):
    """Compares one frame's (h, w) hits with the oracle; returns (certain, hit) counts."""
    (prim, t, a, b, certain, accept), (orig, dirs) = oracle.cast_pixels(cam, tau, tris, extent)
    got = hits.reshape(-1)
    for i in range(len(got)):
        gp = int(got["prim"][i])
        where = f"{label}: pixel ({i % SIZE[0]}, {i // SIZE[0]}) at tau {tau}"
        if not certain[i]:
            assert gp in accept[i], f"{where}: vkpick {gp}, oracle candidates {accept[i]}"
            continue
        assert gp == prim[i], f"{where}: vkpick triangle {gp}, float64 {prim[i]}"
        if gp >= 0:
            assert abs(got["t"][i] - t[i]) <= T_REL * t[i], f"{where}: t {got['t'][i]} vs {t[i]}"
            v0, e1, e2 = tris[gp, 0], tris[gp, 1] - tris[gp, 0], tris[gp, 2] - tris[gp, 0]
            err = np.linalg.norm((got["a"][i] - a[i]) * e1 + (got["b"][i] - b[i]) * e2)
            # A grazing ray moves the point along the surface by the error over cos(angle).
            normal = np.cross(e1, e2)
            cos = abs(dirs[i] @ normal) / np.linalg.norm(normal)
            bound = POINT_REL * max(t[i], np.linalg.norm(orig[i]), extent) / max(cos, 1e-3)
            assert err <= bound, f"{where}: barycentrics ({got['a'][i]}, {got['b'][i]}) vs " \
                                 f"({a[i]}, {b[i]}): the points {err} apart"
    return int(certain.sum()), int((prim >= 0).sum())


@pytest.mark.parametrize("backend,accel", CONFIGS)
def test_frames_match_float64(backend, accel, tmp_path):
    total = certain_total = hit_total = 0
    for name, mesh, count in scenes(tmp_path):
        tris = oracle.read_obj(mesh)
        lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
        extent = float(np.linalg.norm(hi - lo))
        rng = np.random.default_rng(1000 + len(name))
        root = tmp_path / f"out_{name}"
        root.mkdir()
        first, _ = random_camera(np.random.default_rng(0), lo, hi)
        (tmp_path / "camera.json").write_text(json.dumps(first))
        with StdioServer(["--mesh", mesh, "--camera", tmp_path / "camera.json",
                          "--backend", backend, "--accel", accel, "--out-root", root]) as srv:
            for k in range(count):
                cam, tau = random_camera(rng, lo, hi)
                r = srv.request({"op": "camera", "camera": cam})
                assert "error" not in r, r
                r = srv.request({"op": "frame", "time": tau, "path": f"f{k}.npy"})
                assert "error" not in r, r
                hits = np.load(root / f"f{k}.npy")
                assert hits.shape == (SIZE[1], SIZE[0])
                c, h = check_pixels(f"{name} camera {k} {json.dumps(cam)}", hits, cam, tau,
                                    tris, extent)
                assert c >= 0.5 * hits.size, f"{name} camera {k}: only {c} pixels certain"
                total += hits.size
                certain_total += c
                hit_total += h
    # The cameras must look at the meshes: a frame of background proves nothing.
    assert hit_total > 0.3 * total, (hit_total, total)
    assert certain_total >= MIN_CERTAIN * total, (certain_total, total)


def random_rays(rng, tris, n):
    """Rays from around the mesh towards points on random triangles (most of them hit),
    with non-unit directions; a few point away."""
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    extent = np.linalg.norm(hi - lo)
    v = rng.normal(size=(n, 3))
    orig = (lo + hi) / 2 + 1.5 * extent * v / np.linalg.norm(v, axis=1, keepdims=True)
    pick = tris[rng.integers(0, len(tris), n)]
    w = rng.dirichlet([1, 1, 1], n)
    target = np.einsum("nk,nkd->nd", w, pick)
    dirs = (target - orig) * rng.uniform(0.1, 10, (n, 1))
    dirs[::10] *= -1  # every tenth points away
    return orig.astype(np.float32), dirs.astype(np.float32)


def check_cast(label, got_prim, got_t, orig, dirs, tris):
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    extent = float(np.linalg.norm(hi - lo))
    o64, d64 = orig.astype(np.float64), dirs.astype(np.float64)
    n = len(o64)
    prim, t, _, _, certain, accept = oracle.cast_rays(o64, d64, tris, extent, np.zeros(n),
                                                      np.full(n, np.inf))
    for i in range(n):
        if not certain[i]:
            assert got_prim[i] in accept[i], f"{label} ray {i}: {got_prim[i]} vs {accept[i]}"
            continue
        assert got_prim[i] == prim[i], f"{label} ray {i}: vkpick {got_prim[i]}, float64 {prim[i]}"
        if prim[i] >= 0:
            assert abs(got_t[i] - t[i]) <= T_REL * t[i], f"{label} ray {i}: t {got_t[i]} vs {t[i]}"
    assert certain.sum() >= MIN_CERTAIN * n and (prim >= 0).sum() > 0.5 * n


def test_cast_matches_float64(vk, tmp_path):
    meshes = [("soup", soup_obj(tmp_path / "soup.obj", 11))]
    shared = shared_meshes()
    if shared is None:
        pytest.skip("../shared/meshes is not beside this checkout")
    meshes.append(("teapot", shared / "teapot.obj"))
    for name, mesh in meshes:
        tris = oracle.read_obj(mesh)
        rng = np.random.default_rng(5)
        orig, dirs = random_rays(rng, tris, 1500)
        src, out = tmp_path / f"{name}_rays.npy", tmp_path / f"{name}_hits.npy"
        np.save(src, np.concatenate([orig, dirs], 1))
        r = vk("cast", "--mesh", mesh, "--rays", src, "--out", out)
        assert r.code == 0, r.err
        hits = np.load(out)
        check_cast(f"{name} cast", hits["prim"], hits["t"], orig, dirs, tris)
        camera = tmp_path / "camera.json"
        camera.write_text(json.dumps({"eye": [0, 0, 5], "at": [0, 0, 0], "width": 8, "height": 8,
                                      "fovy_deg": 60, "near": 0.1, "far": 100}))
        with StdioServer(["--mesh", mesh, "--camera", camera]) as srv:
            rows = np.concatenate([orig, dirs], 1)[:300].tolist()
            reply = srv.request({"op": "cast", "rays": rows})
            got = reply["hits"]
            prims = np.array([h["triangle"] if h["hit"] else -1 for h in got])
            ts = np.array([h["t"] if h["hit"] else np.inf for h in got])
            check_cast(f"{name} service cast", prims, ts, orig[:300], dirs[:300], tris)
