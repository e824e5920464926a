"""vkpick.Scene.cast_rays and Scene.from_arrays against hand-computed cases and the
independent float64 oracle (tests/e2e/float64_oracle.py), the Open3D names and miss values,
the array inputs it accepts, its errors, and its use from several threads."""
import array
import threading

import numpy as np
import pytest

import float64_oracle as oracle
import vkpick
from conftest import DLPackOnly, mesh_path

# One triangle in z = -2: (0,0,-2), (2,0,-2), (0,2,-2); a second one behind it in z = -4.
VERTS = np.array([[0, 0, -2], [2, 0, -2], [0, 2, -2], [0, 0, -4], [4, 0, -4], [0, 4, -4]],
                 dtype=np.float32)
TRIS = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64)


@pytest.fixture(scope="module", params=["vulkan", "cpu"])
def two(request):
    return vkpick.Scene.from_arrays(VERTS, TRIS, object_ids=[0, 1], object_names=["front", "back"],
                                    backend=request.param)


def test_hand_computed_hit_has_open3d_names_dtypes_and_values(two):
    # From (0.5, 0.25, 0) along -z with |d| = 2: the front triangle at distance 2, t = 1.
    rays = np.array([[0.5, 0.25, 0, 0, 0, -2]], dtype=np.float32)
    h = two.cast_rays(rays)
    assert set(h) == {"t_hit", "primitive_ids", "geometry_ids", "primitive_uvs",
                      "primitive_normals", "points"}
    assert h["t_hit"].dtype == np.float32 and h["t_hit"].shape == (1,)
    assert h["primitive_ids"].dtype == np.uint32 and h["geometry_ids"].dtype == np.uint32
    assert h["primitive_uvs"].shape == (1, 2) and h["primitive_normals"].shape == (1, 3)
    assert h["t_hit"][0] == 1.0
    assert h["primitive_ids"][0] == 0 and h["geometry_ids"][0] == 0
    # p - v0 = a (v1 - v0) + b (v2 - v0): (0.5, 0.25) = a (2, 0) + b (0, 2).
    np.testing.assert_allclose(h["primitive_uvs"][0], [0.25, 0.125], rtol=1e-6)
    np.testing.assert_array_equal(h["primitive_normals"][0], [0, 0, 1])
    np.testing.assert_allclose(h["points"][0], [0.5, 0.25, -2], atol=1e-6)


def test_miss_values_are_open3ds(two):
    h = two.cast_rays(np.array([[5, 5, 0, 0, 0, -1]], dtype=np.float32))
    assert h["t_hit"][0] == np.inf
    assert h["primitive_ids"][0] == vkpick.INVALID_ID == 4294967295
    assert h["geometry_ids"][0] == vkpick.INVALID_ID
    np.testing.assert_array_equal(h["primitive_uvs"][0], [0, 0])
    np.testing.assert_array_equal(h["primitive_normals"][0], [0, 0, 0])
    assert np.isnan(h["points"][0]).all()


def test_tmin_tmax_and_object_ids(two):
    ray = np.array([[1.5, 1.5, 0, 0, 0, -1]], dtype=np.float32)  # misses the front triangle
    h = two.cast_rays(ray)
    assert (h["primitive_ids"][0], h["geometry_ids"][0], h["t_hit"][0]) == (1, 1, 4.0)
    inside = np.array([[0.5, 0.5, 0, 0, 0, -1]], dtype=np.float32)
    assert two.cast_rays(inside, tmax=1.999)["t_hit"][0] == np.inf
    assert two.cast_rays(inside, tmax=2.0)["t_hit"][0] == 2.0
    assert two.cast_rays(inside, tmin=2.001)["primitive_ids"][0] == 1  # skips to the back one
    assert two.cast_rays(inside, tmin=4.001)["primitive_ids"][0] == vkpick.INVALID_ID


def test_leading_shape_and_float64_input_are_kept(two):
    rays = np.zeros((3, 4, 6), dtype=np.float64)
    rays[..., 0] = 0.25
    rays[..., 1] = 0.25
    rays[..., 5] = -1
    rays[1, 2, 0] = 9  # one miss
    h = two.cast_rays(rays)
    assert h["t_hit"].shape == (3, 4) and h["primitive_uvs"].shape == (3, 4, 2)
    assert h["points"].shape == (3, 4, 3)
    assert h["t_hit"][1, 2] == np.inf and (np.delete(h["t_hit"].ravel(), 6) == 2.0).all()


def test_dlpack_and_buffer_protocol_inputs_are_read_without_a_copy(two):
    rays = np.tile(np.array([0.5, 0.25, 0, 0, 0, -2], dtype=np.float32), (5, 1))
    want = two.cast_rays(rays)["t_hit"]
    dl = DLPackOnly(rays)
    assert np.shares_memory(vkpick._as_array(dl, "rays"), rays)
    np.testing.assert_array_equal(two.cast_rays(dl)["t_hit"], want)
    buf = array.array("f", rays.ravel().tolist())
    view = memoryview(buf).cast("B").cast("f", shape=[5, 6])
    assert np.shares_memory(vkpick._as_array(view, "rays"), np.frombuffer(buf, dtype=np.float32))
    np.testing.assert_array_equal(two.cast_rays(view)["t_hit"], want)


@pytest.mark.parametrize("rays, message", [
    (np.zeros((2, 5), np.float32), r"rays: expected shape \(\.\.\., 6\), got \(2, 5\)"),
    (np.zeros((2, 6), np.complex64), r"rays: expected a real \(float or integer\) array, got dtype complex64"),
    (np.array([["a"] * 6]), "rays: expected a real"),
    (np.array([[0, 0, 0, 0, 0, 0]], np.float32), "ray 0"),
    (np.array([[0, 0, 0, 0, 0, -1], [np.nan, 0, 0, 0, 0, -1]], np.float32), "ray 1"),
])
def test_bad_rays_are_value_errors_naming_them(two, rays, message):
    with pytest.raises(ValueError, match=message):
        two.cast_rays(rays)


@pytest.mark.parametrize("bad, named", [
    ({60_000: "zero", 150_000: "nan"}, "ray 60000: direction is zero"),
    ({150_000: "nan", 190_000: "zero"}, "ray 150000: origin has a NaN"),
    ({199_999: "inf"}, "ray 199999: direction is not finite"),
])
def test_in_a_large_cast_the_first_bad_ray_is_named(two, bad, named):
    # Large enough that rays are packed and checked on several threads, each taking a
    # block of them: the message still names the lowest bad index, as one thread would.
    rays = np.tile(np.array([[0.2, 0.2, 1, 0, 0, -1]], np.float32), (200_000, 1))
    for i, kind in bad.items():
        if kind == "zero":
            rays[i, 3:] = 0
        elif kind == "nan":
            rays[i, 0] = np.nan
        else:
            rays[i, 4] = np.inf
    with pytest.raises(ValueError, match=named):
        two.cast_rays(rays)


def test_tmin_above_tmax_is_a_value_error(two):
    with pytest.raises(ValueError, match="tmin"):
        two.cast_rays(np.array([[0, 0, 0, 0, 0, -1]], np.float32), tmin=2, tmax=1)


@pytest.mark.parametrize("kwargs, message", [
    (dict(vertices=np.zeros((3, 2), np.float32), triangles=[[0, 1, 2]]), "vertices: expected shape"),
    (dict(vertices=VERTS, triangles=[[0, 1, 9]]), "index|range"),
    (dict(vertices=VERTS, triangles=[[0, 1, -1]]), "triangles: entry 0"),
    (dict(vertices=VERTS, triangles=[[0.0, 1.0, 2.0]]), "triangles: expected an integer array"),
    (dict(vertices=VERTS, triangles=TRIS, object_ids=[0]), "object_ids has 1 entries for 2 triangles"),
    (dict(vertices=VERTS, triangles=TRIS, object_ids=[0, 3], object_names=["a"]), "object_names"),
    (dict(vertices=np.full((3, 3), np.nan, np.float32), triangles=[[0, 1, 2]]), "finite|NaN|nan"),
    (dict(vertices=VERTS, triangles=np.zeros((0, 3), np.int32)), "triangle"),
])
def test_bad_arrays_are_value_errors(kwargs, message):
    with pytest.raises(ValueError, match=message):
        vkpick.Scene.from_arrays(**kwargs)


def test_bad_scene_arguments_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="missing.obj"):
        vkpick.Scene(tmp_path / "missing.obj")
    with pytest.raises(ValueError, match="unknown backend 'gpu'"):
        vkpick.Scene("builtin:tri", backend="gpu")
    with pytest.raises(ValueError, match="unknown accel 'kd'"):
        vkpick.Scene("builtin:tri", accel="kd")
    with pytest.raises(ValueError, match="builtin"):
        vkpick.Scene("builtin:nope")


def test_a_device_that_is_not_there_is_a_runtime_error():
    with pytest.raises(RuntimeError, match="device"):
        vkpick.Scene("builtin:tri", device="no such device")


def random_rays(rng, n, tris):
    """Rays from points around the mesh towards random points of its box."""
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    c, r = (lo + hi) / 2, np.linalg.norm(hi - lo)
    orig = c + rng.normal(size=(n, 3)) * r
    target = lo + rng.random((n, 3)) * (hi - lo)
    return orig, (target - orig) * rng.uniform(0.2, 3, size=(n, 1))  # not unit length


@pytest.mark.parametrize("accel", ["bvh", "brute"])
def test_random_rays_agree_with_the_float64_oracle(accel):
    path = mesh_path("teapot.obj")
    tris = oracle.read_obj(path)
    rng = np.random.default_rng(11)
    orig, dirs = random_rays(rng, 300, tris)
    rays = np.concatenate([orig, dirs], axis=1).astype(np.float32)
    o32, d32 = rays[:, :3].astype(np.float64), rays[:, 3:].astype(np.float64)
    extent = np.abs(tris).max()
    n = len(rays)
    prim, t, a, b, certain, accept, _ = oracle.cast_rays(o32, d32, tris, extent, np.zeros(n),
                                                         np.full(n, np.inf))
    h = vkpick.Scene(path, accel=accel).cast_rays(rays)
    got = np.where(h["primitive_ids"] == vkpick.INVALID_ID, -1, h["primitive_ids"].astype(np.int64))
    assert certain.sum() > 0.9 * n and (prim >= 0).sum() > 0.3 * n
    for i in range(n):
        assert got[i] in accept[i], (i, got[i], accept[i])
    sure = certain & (prim >= 0)
    assert (got[sure] == prim[sure]).all()
    np.testing.assert_allclose(h["t_hit"][sure], t[sure], rtol=2e-5)
    np.testing.assert_allclose(h["primitive_uvs"][sure], np.stack([a[sure], b[sure]], 1), atol=2e-4)


def test_from_arrays_equals_the_mesh_file():
    path = mesh_path("stanford-bunny.obj")
    tris = oracle.read_obj(path).astype(np.float32)
    verts = tris.reshape(-1, 3)  # unshared vertices: the same triangles in the same order
    idx = np.arange(len(verts)).reshape(-1, 3)
    rng = np.random.default_rng(5)
    orig, dirs = random_rays(rng, 2000, tris.astype(np.float64))
    rays = np.concatenate([orig, dirs], axis=1).astype(np.float32)
    want = vkpick.Scene(path).cast_rays(rays)
    got = vkpick.Scene.from_arrays(verts, idx).cast_rays(rays)
    for k in ("t_hit", "primitive_ids", "primitive_uvs"):
        np.testing.assert_array_equal(got[k], want[k])
    assert (want["primitive_ids"] != vkpick.INVALID_ID).sum() > 500


def test_one_scene_from_many_threads_gives_the_serial_answers():
    scene = vkpick.Scene("builtin:room")
    cam = scene.camera
    rays = [cam.rays(t) for t in (0.0, 1.0, 2.0, 3.0)]
    serial = [scene.cast_rays(r)["primitive_ids"] for r in rays]
    out = [None] * 8
    errors = []

    def work(i):
        try:
            out[i] = scene.cast_rays(rays[i % 4])["primitive_ids"]
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=300)
    assert not errors
    for i in range(8):
        np.testing.assert_array_equal(out[i], serial[i % 4])
