"""vkpick against the independent float64 oracle (float64_oracle.py, written from
docs/conventions.md alone): every pixel of frames cast for seeded random animated cameras
(random up vectors, asymmetric frusta and fovy, near/far planes cutting the mesh, eyes far
from the origin), on generated soups and the shared meshes, for the Vulkan backend with
both accelerations and the CPU reference; and random rays through `vkpick cast` and the
service's cast.

Where the oracle has one right answer the triangle must match exactly, t within T_REL and
the barycentrics' point within POINT_REL; elsewhere (a hit within the oracle's epsilons of an edge,
a tie or the clip planes) vkpick must give one of the oracle's candidates. Exact ties (the
same triangle again, or coplanar triangles whose t every step computes exactly) have one
right answer, the lowest index; exactly computed hits have exact t and barycentrics. Every
frame has at least MIN_HITS of its pixels on the mesh; cast rays carry random tmin and tmax,
and bounds exactly at a hit vkpick reported (inclusive: the same hit again)."""
import json
import math
import os

import numpy as np
import pytest

import float64_oracle as oracle
from conftest import shared_meshes
from serve_support import StdioServer

# The error of t: T_REL times max(t |d|, |origin|, extent) / |d|, over the cosine of the
# ray's angle to the surface. float32 rounds the eye and the frame (1 ulp of |eye| each,
# ulp = 2^-24 relative), the pixel ray's direction (a few ulps: the interpolation, the sum
# of three scaled axes and the square root), the vertices' translation to the origin (1 ulp
# of max(|v|, |origin|)) and the watertight test's own steps (its t is within 7 ulps of the
# exact t of its rounded operands, pbrt-v4's bound): about 16 ulps of the scale, 1e-6. A
# direction error moves the hit along a grazing surface by the error over the cosine. Twice
# that: 2e-6 (what vkpick shows on these scenes is below 1e-6; a steady 5e-5 relative error
# of t is caught on any ray that meets the surface at a cosine above 0.2 from an eye within
# 5 extents).
T_REL = 2e-6
# Distance between the points the barycentrics give, relative to max(t, |eye|, extent) and
# over the cosine of the ray's angle to the surface: float32 rounding of an eye far from
# the origin moves every hit point by its ulp, and a grazing ray moves it further.
POINT_REL = 2e-6
# At least this share of all pixels must have one right answer, and half of every frame's
# (a frame looking along coplanar overlapping faces, as the Cornell box has, is mostly ties).
MIN_CERTAIN = 0.9
SIZE = (32, 24)
# Every frame must have this share of its pixels on the mesh (the cameras are drawn again
# until the oracle says so): a frame of background proves nothing.
MIN_HITS = 0.2
# 20 cameras with `scripts/test --long` (VKPICK_LONG=1), 10 in a normal run: 20 cost about
# 55 s more per run of this file on a loaded 2-core machine (10: ~95 s of frames, 20:
# ~145 s), and CI runs it twice (e2e.float64_oracle, e2e.tiles), past CI's 20-minute budget.
# (The sanitized run leaves this file out: conftest.py, SANITIZED_LEAVES_OUT.)
CAMERAS = 20 if os.environ.get("VKPICK_LONG") == "1" else 10
CONFIGS = [("vulkan", "bvh"), ("vulkan", "brute"), ("cpu", "bvh")]


def soup(seed, n=400):
    """Random triangles (n, 3, 3) float32 of mixed sizes in a unit-ish box."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1, 1, (n, 1, 3))
    sizes = 10 ** rng.uniform(-2.5, -0.5, (n, 1, 1))
    return (centres + sizes * rng.normal(size=(n, 3, 3))).astype(np.float32)


def with_copies(tris, seed, copies=80):
    """tris with `copies` of its triangles again (identical vertices, same order), all
    shuffled: exact ties, with the first copy at a lower or a higher index at random."""
    rng = np.random.default_rng(seed)
    out = np.concatenate([tris, tris[rng.choice(len(tris), copies, replace=False)]])
    return out[rng.permutation(len(out))]


def dyadic_planes(seed, n=120):
    """Overlapping right triangles in the planes z = -10 and x = 10, vertices on a 1/8 grid,
    legs along the axes whose product is a power of two: cast along -z or +x, their t is
    exact in float32 (float64_oracle.exactly_computed), so overlapping ones tie exactly."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        u0, v0 = rng.integers(-16, 16, 2) / 8
        lu, lv = rng.choice([0.5, 1, 2, 4]), rng.choice([0.5, 1, 2, 4])
        su, sv = rng.choice([-1, 1], 2)
        uv = [(u0, v0), (u0 + su * lu, v0), (u0, v0 + sv * lv)]
        if k % 2 == 0:
            out.append([(u, v, -10.0) for u, v in uv])
        else:
            out.append([(10.0, u, v) for u, v in uv])
    return np.asarray(out, dtype=np.float32)


def dyadic_rays(rng, n):
    """Rays along -z onto z = -10 from z = -6, and along +x onto x = 10 from x = 6 (distance
    4, directions of length 1 or 2), from odd multiples of 1/16 inside [-2, 2]^2."""
    uv = (2 * rng.integers(-32, 32, (n, 2)) + 1) / 16
    length = rng.choice([1.0, 2.0], n)
    orig, dirs = np.zeros((n, 3)), np.zeros((n, 3))
    down = np.arange(n) % 2 == 0
    orig[down] = np.column_stack([uv[down], np.full(down.sum(), -6.0)])
    dirs[down, 2] = -length[down]
    orig[~down] = np.column_stack([np.full((~down).sum(), 6.0), uv[~down]])
    dirs[~down, 0] = length[~down]
    return orig.astype(np.float32), dirs.astype(np.float32)


def write_obj(path, tris):
    with open(path, "w") as f:
        f.writelines(f"v {x!r} {y!r} {z!r}\n" for x, y, z in tris.reshape(-1, 3).tolist())
        f.writelines(f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n" for i in range(len(tris)))
    return path


def soup_obj(path, seed, n=400):
    return write_obj(path, soup(seed, n))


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
    out = [("soup", soup_obj(tmp_path / "soup.obj", 7), CAMERAS),
           ("copies", write_obj(tmp_path / "copies.obj", with_copies(soup(3, 300), 4)), CAMERAS // 2)]
    meshes = shared_meshes()
    if meshes is None:
        pytest.skip("../shared/meshes is not beside this checkout")
    out.append(("teapot", meshes / "teapot.obj", CAMERAS))
    out.append(("cornell", meshes / "CornellBox-Original.obj", CAMERAS // 2))
    out.append(("bunny", meshes / "stanford-bunny.obj", max(2, CAMERAS // 5)))
    return out


def t_bound(t, orig, dirs, normal, extent):
    """The error of t allowed (T_REL) for hits at t of rays orig + t dirs on a surface of
    this normal."""
    dn = np.linalg.norm(dirs, axis=-1)
    cos = np.abs(np.sum(dirs * normal, axis=-1)) / (dn * np.linalg.norm(normal, axis=-1))
    scale = np.maximum(np.maximum(t * dn, np.linalg.norm(orig, axis=-1)), extent) / dn
    return T_REL * scale / np.maximum(cos, 1e-3), cos


def check_hit(where, tris, gp, got_t, got_a, got_b, t, a, b, orig, dirs, extent, exact=False):
    """One hit vkpick and the oracle agree on the triangle of: t within t_bound (exact when
    every step is exact), the barycentrics' point within POINT_REL of the oracle's."""
    v0, e1, e2 = tris[gp, 0], tris[gp, 1] - tris[gp, 0], tris[gp, 2] - tris[gp, 0]
    normal = np.cross(e1, e2)
    if exact:
        assert (got_t, got_a, got_b) == (t, a, b), f"{where}: exactly computed hit: vkpick " \
            f"t {got_t}, ({got_a}, {got_b}), exact {t}, ({a}, {b})"
        return 0.0
    bound, cos = t_bound(t, orig, dirs, normal, extent)
    assert abs(got_t - t) <= bound, f"{where}: t {got_t} vs {t} (allowed {bound})"
    err = np.linalg.norm((got_a - a) * e1 + (got_b - b) * e2)
    # A grazing ray moves the point along the surface by the error over cos(angle).
    dn = np.linalg.norm(dirs)
    point_bound = POINT_REL * max(t * dn, np.linalg.norm(orig), extent) / max(cos, 1e-3)
    assert err <= point_bound, f"{where}: barycentrics ({got_a}, {got_b}) vs ({a}, {b}): " \
                               f"the points {err} apart"
    return abs(got_t - t) / bound * T_REL


def check_pixels(label, hits, oracle_result, tris, extent):
    """Compares one frame's (h, w) hits with the oracle's answer; returns the counts of
    certain pixels, hits and decided exact ties, and the largest t error in T_REL's units."""
    (prim, t, a, b, certain, accept, tied), (orig, dirs) = oracle_result
    got = hits.reshape(-1)
    worst = 0.0
    for i in range(len(got)):
        gp = int(got["prim"][i])
        where = f"{label}: pixel ({i % SIZE[0]}, {i // SIZE[0]})"
        if not certain[i]:
            assert gp in accept[i], f"{where}: vkpick {gp}, oracle candidates {accept[i]}"
            continue
        assert gp == prim[i], f"{where}: vkpick triangle {gp}, float64 {prim[i]}" + \
            (" (an exact tie: the lowest index wins)" if tied[i] else "")
        if gp >= 0:
            worst = max(worst, check_hit(where, tris, gp, float(got["t"][i]), float(got["a"][i]),
                                         float(got["b"][i]), t[i], a[i], b[i], orig[i], dirs[i],
                                         extent))
    return int(certain.sum()), int((prim >= 0).sum()), int(tied.sum()), worst


def looking_camera(rng, lo, hi, tris, extent):
    """A random camera (random_camera) whose frame the oracle finds MIN_HITS on the mesh,
    and the oracle's answer for it."""
    for _ in range(100):
        cam, tau = random_camera(rng, lo, hi)
        result = oracle.cast_pixels(cam, tau, tris, extent)
        if (result[0][0] >= 0).mean() >= MIN_HITS:
            return cam, tau, result
    raise AssertionError("no camera of 100 looks at the mesh")


@pytest.mark.parametrize("backend,accel", CONFIGS)
def test_frames_match_float64(backend, accel, tmp_path):
    total = certain_total = tied_total = 0
    worst = 0.0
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
                cam, tau, result = looking_camera(rng, lo, hi, tris, extent)
                r = srv.request({"op": "camera", "camera": cam})
                assert "error" not in r, r
                r = srv.request({"op": "frame", "time": tau, "path": f"f{k}.npy"})
                assert "error" not in r, r
                hits = np.load(root / f"f{k}.npy")
                assert hits.shape == (SIZE[1], SIZE[0])
                c, h, tied, err = check_pixels(f"{name} camera {k} at tau {tau} {json.dumps(cam)}",
                                               hits, result, tris, extent)
                assert c >= 0.5 * hits.size, f"{name} camera {k}: only {c} pixels certain"
                assert h >= MIN_HITS * hits.size, (name, k, h)
                total += hits.size
                certain_total += c
                tied_total += tied
                worst = max(worst, err)
    print(f"\n{backend}/{accel}: {total} pixels, {certain_total} certain, {tied_total} exact ties "
          f"decided; largest t error {worst:.2e} of the scale (T_REL {T_REL:.0e})")
    assert certain_total >= MIN_CERTAIN * total, (certain_total, total)
    # The copies scene's frames judge the tie rule on many pixels.
    assert tied_total >= 50, tied_total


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


def random_bounds(rng, orig, dirs, tris):
    """float32 tmin and tmax per ray: a third [0, inf), the others random intervals around
    the distance to the mesh's centre (cutting the hits off in front, behind or both)."""
    n = len(dirs)
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    reach = np.linalg.norm((lo + hi) / 2 - orig, axis=1) / np.linalg.norm(dirs, axis=1)
    tmin = np.where(rng.random(n) < 0.5, 0.0, reach * rng.uniform(0, 1.2, n))
    tmax = np.where(rng.random(n) < 0.5, np.inf, tmin + reach * rng.uniform(0.05, 1.5, n))
    plain = np.arange(n) % 3 == 0
    tmin[plain], tmax[plain] = 0.0, np.inf
    return tmin.astype(np.float32), tmax.astype(np.float32)


def check_cast(label, got, orig, dirs, tris, tmin, tmax):
    """got: (prim, t, a, b) arrays of vkpick's answers; returns the count of decided ties."""
    got_prim, got_t, got_a, got_b = got
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    extent = float(np.linalg.norm(hi - lo))
    o64, d64 = orig.astype(np.float64), dirs.astype(np.float64)
    n = len(o64)
    prim, t, a, b, certain, accept, tied = oracle.cast_rays(o64, d64, tris, extent,
                                                            tmin.astype(np.float64),
                                                            tmax.astype(np.float64))
    for i in range(n):
        where = f"{label} ray {i} [{tmin[i]}, {tmax[i]}]"
        if not certain[i]:
            assert got_prim[i] in accept[i], f"{where}: {got_prim[i]} vs {accept[i]}"
            continue
        assert got_prim[i] == prim[i], f"{where}: vkpick {got_prim[i]}, float64 {prim[i]}" + \
            (" (an exact tie: the lowest index wins)" if tied[i] else "")
        if prim[i] >= 0:
            exact = bool(oracle.exactly_computed(o64[i:i + 1], d64[i:i + 1], tris[prim[i]:prim[i] + 1])[0])
            check_hit(where, tris, prim[i], float(got_t[i]), float(got_a[i]), float(got_b[i]),
                      t[i], a[i], b[i], o64[i], d64[i], extent, exact)
    assert certain.sum() >= MIN_CERTAIN * n and (prim >= 0).sum() > 0.3 * n
    return int(tied.sum())


def check_bounds_at_hits(label, cast_fn, orig, dirs, tmin, tmax, first):
    """Bounds exactly at the t vkpick reported are inclusive: for the rays of [0, inf) that
    hit, tmin = t and tmax = t both give the same hit again, bit for bit (one cast)."""
    prim, t = first[0], first[1]
    hit = np.nonzero((prim >= 0) & (tmin == 0) & np.isinf(tmax))[0]
    assert len(hit) > 0.2 * len(prim), len(hit)
    n = len(hit)
    again = cast_fn(np.concatenate([orig[hit]] * 2), np.concatenate([dirs[hit]] * 2),
                    np.concatenate([t[hit], np.zeros(n, np.float32)]),
                    np.concatenate([np.full(n, np.inf, np.float32), t[hit]]))
    for j, i in enumerate(np.concatenate([hit, hit])):
        name = "tmin" if j < n else "tmax"
        assert (again[0][j], again[1][j]) == (prim[i], t[i]), \
            f"{label} ray {i}: {name} = its hit's t {t[i]}: vkpick {again[0][j]} at {again[1][j]}, " \
            f"not the same hit {prim[i]} again"


def cli_cast(vk, mesh, tmp_path, name):
    def cast_fn(orig, dirs, tmin, tmax):
        src, out = tmp_path / f"{name}_rays.npy", tmp_path / f"{name}_hits.npy"
        np.save(src, np.column_stack([orig, dirs, tmin, tmax]).astype(np.float32))
        r = vk("cast", "--mesh", mesh, "--rays", src, "--out", out)
        assert r.code == 0, r.err
        h = np.load(out)
        return h["prim"], h["t"], h["a"], h["b"]
    return cast_fn


def service_cast(srv):
    def cast_fn(orig, dirs, tmin, tmax):
        # An infinite tmax is left out (JSON has no infinity).
        rows = [{"origin": o, "direction": d, "tmin": float(lo), **({} if math.isinf(hi) else {"tmax": float(hi)})}
                for o, d, lo, hi in zip(orig.tolist(), dirs.tolist(), tmin, tmax)]
        got = srv.request({"op": "cast", "rays": rows})["hits"]
        return (np.array([h["triangle"] if h["hit"] else -1 for h in got]),
                np.array([h["t"] if h["hit"] else np.inf for h in got], dtype=np.float32),
                np.array([h["barycentric"][0] if h["hit"] else 0 for h in got], dtype=np.float32),
                np.array([h["barycentric"][1] if h["hit"] else 0 for h in got], dtype=np.float32))
    return cast_fn


def test_cast_matches_float64(vk, tmp_path):
    copies, planes = with_copies(soup(11, 300), 12), dyadic_planes(13)
    ties = np.concatenate([copies, planes])
    meshes = [("soup", soup_obj(tmp_path / "soup.obj", 11)),
              ("ties", write_obj(tmp_path / "ties.obj", ties))]
    shared = shared_meshes()
    if shared is None:
        pytest.skip("../shared/meshes is not beside this checkout")
    meshes.append(("teapot", shared / "teapot.obj"))
    camera = tmp_path / "camera.json"
    camera.write_text(json.dumps({"eye": [0, 0, 5], "at": [0, 0, 0], "width": 8, "height": 8,
                                  "fovy_deg": 60, "near": 0.1, "far": 100}))
    tied_total = 0
    for name, mesh in meshes:
        tris = oracle.read_obj(mesh)
        rng = np.random.default_rng(5)
        # Towards the soups (the coplanar planes of the ties mesh tie exactly only along
        # the axes: dyadic_rays).
        orig, dirs = random_rays(rng, tris[:len(copies)] if name == "ties" else tris, 1200)
        if name == "ties":
            o2, d2 = dyadic_rays(rng, 600)
            orig, dirs = np.concatenate([orig, o2]), np.concatenate([dirs, d2])
        tmin, tmax = random_bounds(rng, orig, dirs, tris)
        cli = cli_cast(vk, mesh, tmp_path, name)
        got = cli(orig, dirs, tmin, tmax)
        tied_total += check_cast(f"{name} cast", got, orig, dirs, tris, tmin, tmax)
        check_bounds_at_hits(f"{name} cast", cli, orig, dirs, tmin, tmax, got)
        with StdioServer(["--mesh", mesh, "--camera", camera]) as srv:
            sl = slice(0, 300) if name != "ties" else slice(1000, 1300)
            o, d, lo, hi = orig[sl], dirs[sl], tmin[sl], tmax[sl]
            got = service_cast(srv)(o, d, lo, hi)
            tied_total += check_cast(f"{name} service cast", got, o, d, tris, lo, hi)
            check_bounds_at_hits(f"{name} service cast", service_cast(srv), o, d, lo, hi, got)
    # The copies and the coplanar exactly computed triangles judge the tie rule.
    assert tied_total >= 100, tied_total
