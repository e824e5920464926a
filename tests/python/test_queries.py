"""Queries beyond the nearest hit from Python: cast_rays(hits=K | "all"), test_occlusions
(Open3D's name and signature), pick(hits=...) and select(through=True), against hand-computed
nested cubes, the nearest cast, the CPU backend and the CLI."""
import json

import numpy as np
import pytest

import vkpick
from conftest import ROOM_CAMERA, run_cli, write_json

KEYS = ("t_hit", "primitive_ids", "geometry_ids", "primitive_uvs", "primitive_normals", "points")


def cube(c, h):
    """An axis-aligned cube's 8 vertices and 12 triangles."""
    v = np.array([[c[0] + x * h, c[1] + y * h, c[2] + z * h]
                  for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)], np.float32)
    quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    f = [t for a, b, c_, d in quads for t in ((a, b, c_), (a, c_, d))]
    return v, np.array(f, np.int64)


@pytest.fixture(scope="module")
def cubes():
    # Outer [-2, 2]^2 x [-12, -8] (object 0), inner [-1, 1]^2 x [-11, -9] (object 1).
    vo, fo = cube((0, 0, -10), 2)
    vi, fi = cube((0, 0, -10), 1)
    v = np.concatenate([vo, vi])
    f = np.concatenate([fo, fi + 8])
    ids = np.repeat([0, 1], 12)
    return {b: vkpick.Scene.from_arrays(v, f, object_ids=ids, object_names=["outer", "inner"], backend=b)
            for b in ("vulkan", "cpu")}


# Along -z from (0.3, 0.2, 0), off every edge and diagonal: t = 8 (outer), 9, 11 (inner), 12.
RAY = np.array([0.3, 0.2, 0, 0, 0, -1], np.float32)


def test_cast_rays_hits_hand_computed(cubes):
    scene = cubes["vulkan"]
    rays = np.stack([RAY, RAY * [1, 1, 1, 1, 1, -1]])  # the second points away: no hit
    a = scene.cast_rays(rays, hits=3)
    assert a["t_hit"].shape == (2, 3) and a["primitive_uvs"].shape == (2, 3, 2)
    assert a["points"].shape == (2, 3, 3) and a["primitive_ids"].dtype == np.uint32
    np.testing.assert_array_equal(a["t_hit"], [[8, 9, 11], [np.inf] * 3])
    np.testing.assert_array_equal(a["geometry_ids"], [[0, 1, 1], [vkpick.INVALID_ID] * 3])
    assert "truncated" not in a
    np.testing.assert_allclose(a["points"][0, :, 2], [-8, -9, -11])
    assert np.isnan(a["points"][1]).all() and (a["primitive_normals"][1] == 0).all()
    # Past the hits: misses (Open3D's inf and INVALID_ID) in the columns after the last.
    b = scene.cast_rays(rays[:1], hits=6)
    np.testing.assert_array_equal(b["t_hit"], [[8, 9, 11, 12, np.inf, np.inf]])
    np.testing.assert_array_equal(b["primitive_ids"][0, 4:], [vkpick.INVALID_ID] * 2)
    c = scene.cast_rays(rays, hits="all")
    assert c["t_hit"].shape == (2, 64) and c["truncated"].dtype == bool
    np.testing.assert_array_equal(c["t_hit"][0, :5], [8, 9, 11, 12, np.inf])
    np.testing.assert_array_equal(c["truncated"], [False, False])
    d = scene.cast_rays(rays, hits="all", max_hits=2)
    np.testing.assert_array_equal(d["t_hit"], [[8, 9], [np.inf, np.inf]])
    np.testing.assert_array_equal(d["truncated"], [True, False])
    # The interval clips the list.
    e = scene.cast_rays(rays[:1], hits=4, tmin=8.5, tmax=11.5)
    np.testing.assert_array_equal(e["t_hit"], [[9, 11, np.inf, np.inf]])


def test_hits_k_column_0_is_the_nearest_and_the_cpu_backends():
    rng = np.random.default_rng(15)
    n = 3000
    rays = np.concatenate([rng.uniform([-4, 0.2, -4], [4, 3, 4], (n, 3)),
                           rng.uniform(-1, 1, (n, 3))], axis=1).astype(np.float32)
    # The last 300 start far outside the room and point away from it: misses.
    rays[-300:, :3] *= 100
    rays[-300:, 3:] = rays[-300:, :3]
    rays = rays.reshape(50, 60, 6)
    gpu, cpu = vkpick.Scene("builtin:room"), vkpick.Scene("builtin:room", backend="cpu")
    nearest = gpu.cast_rays(rays)
    for hits in (1, 4, "all"):
        got = gpu.cast_rays(rays, hits=hits)
        want = cpu.cast_rays(rays, hits=hits)
        k = 64 if hits == "all" else hits
        for key in KEYS:
            assert got[key].shape[:3] == (50, 60, k), key
            np.testing.assert_array_equal(got[key], want[key], err_msg=f"{key} hits={hits}")
            np.testing.assert_array_equal(got[key][:, :, 0], nearest[key], err_msg=f"{key} hits={hits}")
        if hits == "all":
            np.testing.assert_array_equal(got["truncated"], want["truncated"])
    lists = gpu.cast_rays(rays, hits=4)
    layers = (lists["primitive_ids"] != vkpick.INVALID_ID).sum(axis=-1)
    assert (layers >= 2).sum() > 50 and (layers == 0).sum() >= 300
    # Sorted by t, misses last.
    t = lists["t_hit"]
    assert (t[..., 1:] >= t[..., :-1]).all()


def test_test_occlusions_is_any_hit(cubes):
    scene = cubes["vulkan"]
    # Segments of the hand-computed ray: [0, 7.9] ends before the outer cube, [8.5, 8.9] is
    # between the cubes' faces, [0, 8.1] reaches the outer face, [12.5, inf) is past all.
    rays = np.stack([RAY] * 5)
    for tnear, tfar, want in [(0, 7.9, False), (8.5, 8.9, False), (0, 8.1, True), (11.5, 13, True),
                              (12.5, np.inf, False), (0.0, np.inf, True)]:
        got = scene.test_occlusions(rays, tnear=tnear, tfar=tfar)
        assert got.dtype == bool and got.shape == (5,)
        assert got.tolist() == [want] * 5, (tnear, tfar)
    # Open3D's positional signature: rays, tnear, tfar, nthreads.
    assert scene.test_occlusions(rays[:1], 0.0, 7.9, 4).tolist() == [False]
    # A segment from o to p is the ray (o, p - o) with tfar 1.
    o, p = np.array([0.3, 0.2, 0]), np.array([0.3, 0.2, -8.5])
    assert scene.test_occlusions(np.concatenate([o, p - o])[None], tfar=1.0).tolist() == [True]
    assert scene.test_occlusions(np.concatenate([o, (p - o) * 0.9])[None], tfar=1.0).tolist() == [False]

    rng = np.random.default_rng(3)
    n = 4000
    rays = np.concatenate([rng.uniform(-4, 4, (n, 3)), rng.uniform(-1, 1, (n, 3))], axis=1).reshape(40, 100, 6)
    for s, centre in [(vkpick.Scene("builtin:room"), 0), (vkpick.Scene("builtin:room", backend="cpu"), 0),
                      (scene, -10)]:
        moved = rays + [0, 0, centre, 0, 0, 0]  # around the scene
        for tnear, tfar in [(0.0, np.inf), (0.5, 3.0)]:
            occ = s.test_occlusions(moved, tnear, tfar)
            hit = s.cast_rays(moved, tmin=tnear, tmax=tfar)["primitive_ids"] != vkpick.INVALID_ID
            assert occ.shape == (40, 100)
            np.testing.assert_array_equal(occ, hit)
            assert 0 < occ.sum() < occ.size


def test_pick_hits_are_the_services_records(cubes):
    scene = vkpick.Scene("builtin:room")
    cam = vkpick.Camera(**ROOM_CAMERA)
    pixels = [(x, y) for x in range(0, 96, 4) for y in range(0, 64, 4)]
    nearest = scene.pick(cam, 0.75, pixels)
    lists = scene.pick(cam, 0.75, pixels, hits=3)
    for n, rec in zip(nearest, lists):
        assert {k: v for k, v in rec.items() if k != "hits"} == n
        assert len(rec["hits"]) <= 3 and (not rec["hits"] or rec["hits"][0]["t"] == n["t"])
    every = scene.pick(cam, 0.75, pixels, hits="all", max_hits=2)
    assert all(len(r["hits"]) <= 2 and "truncated" in r for r in every)
    assert any(r["truncated"] for r in every)
    with pytest.raises(ValueError, match="hits is \"0\""):
        scene.pick(cam, 0.75, pixels, hits=0)
    with pytest.raises(ValueError, match="max_hits is the cap"):
        scene.pick(cam, 0.75, pixels, hits=3, max_hits=5)


def test_cast_rays_bad_hits_are_value_errors(cubes):
    scene = cubes["vulkan"]
    for kwargs, words in [({"hits": 0}, "hits is \"0\""), ({"hits": 1025}, "hits is \"1025\""),
                          ({"hits": "some"}, "hits: expected None"),
                          ({"hits": "all", "max_hits": 1024}, "max hits 1024"),
                          ({"hits": 3, "max_hits": 5}, "max_hits is the cap")]:
        with pytest.raises(ValueError, match=words):
            scene.cast_rays(RAY[None], **kwargs)


def test_select_through_is_the_clis(tmp_path):
    cam_file = write_json(tmp_path / "cam.json", ROOM_CAMERA)
    scene = vkpick.Scene("builtin:room")
    cam = vkpick.Camera(**ROOM_CAMERA)
    for args, kwargs in [
        (["--rect", "10,5,70,50", "--through"], {"rect": (10, 5, 70, 50), "through": True}),
        (["--rect", "0,0,95,63", "--through", "--max-hits", "2"],
         {"rect": (0, 0, 95, 63), "through": True, "max_hits": 2}),
        (["--polygon", "2.5,3.5 80,2 90.5,50.5 30.5,20.5", "--through"],
         {"polygon": [(2.5, 3.5), (80, 2), (90.5, 50.5), (30.5, 20.5)], "through": True}),
    ]:
        out, _ = run_cli("select", "--mesh", "builtin:room", "--camera", cam_file, "--time", "0.75", *args)
        want = json.loads(out)
        got = scene.select(camera=cam, time=0.75, **kwargs)
        assert got == want, args
        assert got["through"] is True
        plain = scene.select(camera=cam, time=0.75, **{k: v for k, v in kwargs.items()
                                                       if k not in ("through", "max_hits")})
        assert "through" not in plain
        assert len(got["triangles"]) > len(plain["triangles"])
    assert scene.select(camera=cam, rect=(0, 0, 95, 63), through=True, max_hits=2)["truncated"] > 0
    with pytest.raises(ValueError, match="max_hits is the cap of through=True"):
        scene.select(camera=cam, rect=(0, 0, 9, 9), max_hits=3)
