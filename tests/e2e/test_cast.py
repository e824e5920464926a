"""`vkpick cast`: arbitrary rays from an NPY file, hits to an NPY file; hand-computed hits,
the CPU backend, the service's cast, and every bad input."""
import math
import random
import struct

import pytest

from conftest import SQUARE_OBJ
from npy_support import load_hits, save_f32, save_raw
from serve_support import StdioServer

INF, NAN = math.inf, math.nan


def f32(x):
    """x rounded to float32, as the NPY file holds it."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


@pytest.fixture
def mesh(write):
    return write("square.obj", SQUARE_OBJ)


def cast(vk, mesh, rays, tmp_path, *args, name="rays.npy", descr="<f4"):
    path = tmp_path / name
    save_f32(path, rays, descr)
    out = tmp_path / ("hits_" + name)
    r = vk("cast", "--mesh", mesh, "--rays", path, "--out", out, *args)
    return r, out


def hits_of(out, n):
    shape, hits = load_hits(out)
    assert shape == (n,)
    return hits


def test_hand_computed_n6(vk, mesh, tmp_path):
    rays = [
        [0.5, -0.5, 0, 0, 0, -2],   # triangle 0 at t = 2.5 (|d| = 2): p = (0.5, -0.5, -5)
        [-0.5, 0.5, 0, 0, 0, -1],   # triangle 1 at t = 5
        [0, 0, 0, 0, 0, 1],         # away: a miss
        [3, 0, 0, 0, 0, -1],        # beside: a miss
        [0.5, -0.5, -10, 0, 0, 0.5],  # from behind (both faces count): t = 10
    ]
    r, out = cast(vk, mesh, rays, tmp_path)
    assert r.code == 0, r.err
    assert "5 rays, 3 hits" in r.err
    hits = hits_of(out, 5)
    t, prim, a, b = hits[0]
    assert prim == 0 and t == 2.5
    # p - v0 = (1.5, 0.5) = a (2, 0) + b (2, 2): a = 0.5, b = 0.25.
    assert a == pytest.approx(0.5, abs=1e-6) and b == pytest.approx(0.25, abs=1e-6)
    assert hits[1][:2] == (5, 1)
    for miss in hits[2:4]:
        assert miss == (INF, -1, 0, 0)
    assert hits[4][1] == 0 and hits[4][0] == pytest.approx(10, rel=1e-6)


def test_n8_tmin_tmax(vk, mesh, tmp_path):
    rays = [
        [0.5, -0.5, 0, 0, 0, -1, 0, INF],    # hit at 5
        [0.5, -0.5, 0, 0, 0, -1, 0, 4.9],    # tmax before the square
        [0.5, -0.5, 0, 0, 0, -1, 5.1, INF],  # tmin past it
        [0.5, -0.5, 0, 0, 0, -1, 4.9, 5.1],  # bracketing: hit
        [0.5, -0.5, 0, 0, 0, -2, 2.4, 2.6],  # in units of |d| = 2: hit at 2.5
    ]
    r, out = cast(vk, mesh, rays, tmp_path)
    assert r.code == 0, r.err
    hits = hits_of(out, 5)
    assert [h[1] for h in hits] == [0, -1, -1, 0, 0]
    assert hits[4][0] == 2.5


def test_gpu_equals_cpu_and_service(vk, tmp_path):
    rng = random.Random(11)
    n = 2000
    rays = [[f32(v) for v in (rng.uniform(-1, 1), rng.uniform(0.5, 2.5), rng.uniform(-1, 4),
                              rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3))] for _ in range(n)]
    r, out = cast(vk, "builtin:room", rays, tmp_path)
    assert r.code == 0, r.err
    gpu = hits_of(out, n)
    r, out_cpu = cast(vk, "builtin:room", rays, tmp_path, "--backend", "cpu", name="rays_cpu.npy")
    assert r.code == 0, r.err
    cpu = hits_of(out_cpu, n)
    r, out_brute = cast(vk, "builtin:room", rays, tmp_path, "--accel", "brute", name="rays_brute.npy")
    assert r.code == 0, r.err
    assert [h[1] for h in hits_of(out_brute, n)] == [g[1] for g in gpu]
    assert sum(g[1] >= 0 for g in gpu) > n // 2
    for g, c in zip(gpu, cpu):
        assert g[1] == c[1]
        if g[1] >= 0:
            assert g[0] == pytest.approx(c[0], rel=1e-5)
    # The service's cast answers the same rays the same way.
    with StdioServer(["--mesh", "builtin:room"]) as s:
        answer = s.request({"op": "cast", "rays": rays[:500]})["hits"]
        assert s.close() == 0
    for h, (t, prim, a, b) in zip(answer, gpu[:500]):
        assert h["triangle"] == (prim if prim >= 0 else None)
        if h["hit"]:
            assert f32(h["t"]) == t and f32(h["barycentric"][0]) == a and f32(h["barycentric"][1]) == b


def test_empty_rays(vk, mesh, tmp_path):
    r, out = cast(vk, mesh, [], tmp_path)
    assert r.code == 0, r.err
    assert hits_of(out, 0) == []


@pytest.mark.parametrize("row, message", [
    ([0, 0, NAN, 0, 0, -1], "ray 1: origin has a NaN"),
    ([0, 0, 0, 0, NAN, -1], "ray 1: direction has a NaN"),
    ([0, 0, 0, 0, 0, 0], "ray 1: direction is zero"),
    ([INF, 0, 0, 0, 0, -1], "ray 1: origin is not finite"),
])
def test_bad_rays_name_the_ray(vk, mesh, tmp_path, row, message):
    rays = [[0, 0, 0, 0, 0, -1], row]
    r, out = cast(vk, mesh, rays, tmp_path)
    assert r.code == 2 and message in r.err, r.err
    assert not out.exists()


def test_bad_tmin_tmax(vk, mesh, tmp_path):
    r, _ = cast(vk, mesh, [[0, 0, 0, 0, 0, -1, NAN, 1]], tmp_path)
    assert r.code == 2 and "ray 0: tmin is NaN" in r.err
    rays = [[0, 0, 0, 0, 0, -1, 2, 1]]
    r, _ = cast(vk, mesh, rays, tmp_path)
    assert r.code == 2 and "tmin > tmax" in r.err


@pytest.mark.parametrize("shape, descr, message", [
    ((3, 5), "<f4", "shape (N, 6) or (N, 8), not (3, 5)"),
    ((6,), "<f4", "not (6)"),
    ((2, 6), "<f2", "dtype is '<f2', expected '<f4' (float32) or '<f8' (float64)"),
    ((2, 6), ">f8", "dtype is '>f8'"),
])
def test_bad_arrays(vk, mesh, tmp_path, shape, descr, message):
    save_raw(tmp_path / "r.npy", shape, [0.0] * math.prod(shape), descr)
    r = vk("cast", "--mesh", mesh, "--rays", tmp_path / "r.npy", "--out", tmp_path / "h.npy")
    assert r.code == 2 and message in r.err, r.err


def test_missing_files(vk, mesh, tmp_path):
    r = vk("cast", "--mesh", mesh, "--rays", tmp_path / "none.npy", "--out", tmp_path / "h.npy")
    assert r.code == 2 and "none.npy" in r.err
    save_f32(tmp_path / "r.npy", [[0, 0, 0, 0, 0, -1]])
    r = vk("cast", "--mesh", tmp_path / "none.obj", "--rays", tmp_path / "r.npy", "--out", tmp_path / "h.npy")
    assert r.code == 2
    r = vk("cast", "--mesh", mesh, "--rays", tmp_path / "r.npy")
    assert r.code == 2 and "--out" in r.err
