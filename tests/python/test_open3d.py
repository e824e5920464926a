"""vkpick.open3d.RaycastingScene against Open3D 0.20's own RaycastingScene (open3d-cpu, the
same library without CUDA, pinned in python/requirements.txt), on random soups, closed
meshes and the bunny, with the float64 oracle (tests/e2e/float64_oracle.py: numpy only,
written from the docs) as the judge wherever the two answer differently: a difference is
allowed only where the oracle cannot decide, or where it rules Open3D wrong; each kind is
counted and printed (pytest -rP shows them)."""
import numpy as np
import pytest

import float64_oracle as oracle
import vkpick
from conftest import DLPackOnly, mesh_path
from vkpick.open3d import RaycastingScene

o3d = pytest.importorskip("open3d", reason="open3d-cpu (python/requirements.txt) is not installed")
O3DScene = o3d.t.geometry.RaycastingScene
INVALID = vkpick.INVALID_ID


def tensor(a):
    return o3d.core.Tensor(np.ascontiguousarray(a))


def numpy_of(answer):
    return {k: v.numpy() for k, v in answer.items()} if isinstance(answer, dict) else answer.numpy()


def soup(rng, n=300):
    """Random triangles in the unit cube, some of them sharing vertices."""
    v = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    f = rng.integers(0, n, (n, 3))
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    return v, f


def sphere(center, radius, n=12):
    """A closed UV sphere: (V, 3) float32 and (F, 3) int64."""
    th, ph = np.meshgrid(np.linspace(0, np.pi, n + 1)[1:-1], np.linspace(0, 2 * np.pi, 2 * n, endpoint=False),
                         indexing="ij")
    ring = np.stack([np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)], -1).reshape(-1, 3)
    v = np.concatenate([[[0, 1, 0]], ring, [[0, -1, 0]]]) * radius + center
    m = 2 * n
    f = [(0, 1 + (j + 1) % m, 1 + j) for j in range(m)]
    for i in range(n - 2):
        for j in range(m):
            a, b = 1 + i * m + j, 1 + i * m + (j + 1) % m
            f += [(a, b, b + m), (a, b + m, a + m)]
    last = 1 + (n - 2) * m
    f += [(last + j, last + (j + 1) % m, len(v) - 1) for j in range(m)]
    return v.astype(np.float32), np.array(f, np.int64)


def random_rays(rng, n, spread=1.5):
    o = rng.uniform(-spread, spread, (n, 3))
    d = rng.normal(size=(n, 3)) * rng.uniform(0.2, 3, (n, 1))
    return np.concatenate([o, d], 1).astype(np.float32)


def both(geometries):
    """The same geometries added to vkpick's scene and to Open3D's; the ids returned."""
    ours, theirs = RaycastingScene(), O3DScene()
    for v, f in geometries:
        assert ours.add_triangles(v, f) == theirs.add_triangles(tensor(v), tensor(f.astype(np.uint32)))
    return ours, theirs


def scene_triangles(geometries):
    """(F, 3, 3) float64 triangles of all geometries in scene order, and each one's first."""
    tris = np.concatenate([v.astype(np.float64)[f] for v, f in geometries])
    first = np.cumsum([0] + [len(f) for _, f in geometries])
    return tris, first


def test_create_rays_pinhole_are_open3ds_rays_bit_for_bit():
    rng = np.random.default_rng(7)
    for trial in range(60):
        w, h = int(rng.integers(1, 50)), int(rng.integers(1, 50))
        if trial % 2:
            args = (float(rng.uniform(5, 150)), rng.normal(size=3), rng.normal(size=3) * 4, rng.normal(size=3))
            want = O3DScene.create_rays_pinhole(args[0], *map(tensor, args[1:]), w, h).numpy()
            got = RaycastingScene.create_rays_pinhole(*args, w, h)
        else:
            f = rng.uniform(20, 900)
            k = np.array([[f, rng.uniform(-2, 2), rng.uniform(0, w)], [0, f * rng.uniform(0.7, 1.3), rng.uniform(0, h)],
                          [0, 0, 1]])
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            e = np.eye(4)
            e[:3, :3], e[:3, 3] = q, rng.normal(size=3) * 3
            want = O3DScene.create_rays_pinhole(tensor(k), tensor(e), w, h).numpy()
            got = RaycastingScene.create_rays_pinhole(k, e, w, h)
        assert got.dtype == np.float32 and got.shape == (h, w, 6)
        np.testing.assert_array_equal(got, want, err_msg=f"trial {trial}")
    # Open3D tensors in, an Open3D tensor out.
    t = RaycastingScene.create_rays_pinhole(60.0, tensor([0.0, 0, 0]), tensor([0.0, 0, 5]), tensor([0.0, 1, 0]), 4, 3)
    assert isinstance(t, o3d.core.Tensor) and tuple(t.shape) == (3, 4, 6)


def judge_nearest(rays, tris, first, ours, theirs):
    """Per ray: 'same', or why the answers differ: 'undecided' (the oracle accepts both)
    or 'open3d wrong' (the oracle rules Open3D's out and accepts vkpick's). A ray where
    the oracle rejects vkpick's answer fails the test."""
    g_ours = np.where(ours["primitive_ids"] == INVALID, -1,
                      ours["primitive_ids"].astype(np.int64) + first[np.minimum(ours["geometry_ids"], len(first) - 1)])
    g_theirs = np.where(theirs["primitive_ids"] == INVALID, -1,
                        theirs["primitive_ids"].astype(np.int64) + first[np.minimum(theirs["geometry_ids"], len(first) - 1)])
    verdict = np.array(["same"] * len(rays), dtype=object)
    differ = np.nonzero(g_ours != g_theirs)[0]
    if len(differ):
        extent = float(np.abs(tris).max())
        o, d = rays[differ, :3].astype(np.float64), rays[differ, 3:].astype(np.float64)
        prim, _, _, _, certain, accept, _ = oracle.cast_rays(o, d, tris, extent, np.zeros(len(differ)),
                                                             np.full(len(differ), np.inf))
        for k, r in enumerate(differ):
            ok = accept[k] if not certain[k] else [int(prim[k])]
            assert g_ours[r] in ok, (r, g_ours[r], g_theirs[r], ok)
            verdict[r] = "undecided" if g_theirs[r] in ok else "open3d wrong"
    return verdict, g_ours


@pytest.mark.parametrize("kind", ["soups", "spheres"])
def test_cast_rays_agree_with_open3d_or_open3d_is_wrong(kind):
    rng = np.random.default_rng({"soups": 1, "spheres": 2}[kind])
    if kind == "soups":
        geometries = [soup(rng) for _ in range(3)]
    else:
        geometries = [sphere(rng.uniform(-1, 1, 3), rng.uniform(0.3, 0.9), int(rng.integers(4, 20))) for _ in range(4)]
    ours, theirs = both(geometries)
    rays = random_rays(rng, 4000)
    got = ours.cast_rays(rays)
    want = numpy_of(theirs.cast_rays(tensor(rays)))
    for key in ("t_hit", "geometry_ids", "primitive_ids", "primitive_uvs", "primitive_normals"):
        assert got[key].dtype == want[key].dtype and got[key].shape == want[key].shape, key
    tris, first = scene_triangles(geometries)
    verdict, prim = judge_nearest(rays, tris, first, got, want)
    same = verdict == "same"
    hit = same & (got["primitive_ids"] != INVALID)
    # Where both name the same triangle: t and the barycentrics against float64's, as the
    # distance of the point they give from float64's, in units of the point's magnitude.
    o, d = rays[hit, :3].astype(np.float64), rays[hit, 3:].astype(np.float64)
    t64, a64, b64, _ = oracle.intersect(o, d, tris[prim[hit]])
    scale = np.maximum(np.linalg.norm(o + t64[:, None] * d, axis=1), 1.0)
    err = {name: np.abs(ans["t_hit"][hit] - t64) * np.linalg.norm(d, axis=1) / scale for name, ans in
           (("vkpick", got), ("open3d", want))}
    print(f"{kind}: |t - t64| |d| / |p|: vkpick at most {err['vkpick'].max():.2e}, "
          f"Open3D at most {err['open3d'].max():.2e}")
    assert err["vkpick"].max() < 2e-6
    for ans in (got, want):
        np.testing.assert_allclose(ans["primitive_uvs"][hit], np.stack([a64, b64], 1), atol=1e-4)
    np.testing.assert_allclose(got["primitive_normals"][hit], want["primitive_normals"][hit], atol=2e-6)
    miss = same & (got["primitive_ids"] == INVALID)
    assert np.isinf(got["t_hit"][miss]).all() and (got["geometry_ids"][miss] == INVALID).all()
    assert not got["primitive_uvs"][miss].any() and not got["primitive_normals"][miss].any()
    counts = {v: int((verdict == v).sum()) for v in ("same", "undecided", "open3d wrong")}
    print(f"{kind}: {len(rays)} rays, {int(hit.sum())} hits the same; {counts}")
    assert hit.sum() > 0.2 * len(rays) and counts["same"] >= 0.99 * len(rays), counts


def hits_bounds(rays, tris):
    """The oracle's count of each ray's triangle hits (t > 0): (certain, possible), where a
    hit within float error of an edge (a ray through an edge or vertex) is possible but
    not certain."""
    certain, possible = np.zeros(len(rays), int), np.zeros(len(rays), int)
    extent = float(np.abs(tris).max())
    for lo in range(0, len(rays), 64):
        o, d = rays[lo:lo + 64, :3].astype(np.float64), rays[lo:lo + 64, 3:].astype(np.float64)
        ray, tri = oracle.all_pairs(len(o), len(tris))
        t, _, _, margin = oracle.intersect(o[ray], d[ray], tris[tri])
        scale = oracle.EDGE_EPS * np.maximum(np.maximum(np.nan_to_num(t) * np.linalg.norm(d[ray], axis=1),
                                                        np.linalg.norm(o[ray], axis=1)), extent)
        ok = np.isfinite(t) & (t > 0)
        certain[lo:lo + len(o)] = np.bincount(ray[ok & (margin > scale)], minlength=len(o))
        possible[lo:lo + len(o)] = np.bincount(ray[ok & (margin > -scale)], minlength=len(o))
    return certain, possible


def test_count_and_list_intersections_agree_with_open3d_or_open3d_is_wrong():
    rng = np.random.default_rng(3)
    geometries = [sphere(rng.uniform(-0.5, 0.5, 3), rng.uniform(0.3, 0.8), int(rng.integers(5, 16))) for _ in range(3)]
    geometries.append(soup(rng, 200))
    ours, theirs = both(geometries)
    # A third of the rays aimed at a sphere's vertices and edge midpoints: through a shared
    # edge or vertex, where casters count differently.
    aimed = random_rays(rng, 1000, spread=3.0)
    v0, f0 = geometries[0]
    targets = np.concatenate([v0, 0.5 * (v0[f0[:, 0]] + v0[f0[:, 1]])]).astype(np.float64)
    aimed[:, 3:] = targets[rng.integers(0, len(targets), len(aimed))] - aimed[:, :3]
    rays = np.concatenate([random_rays(rng, 2000), aimed]).astype(np.float32)
    count = ours.count_intersections(rays)
    assert count.dtype == np.int32 and count.shape == (len(rays),)
    tris, _ = scene_triangles(geometries)
    certain, possible = hits_bounds(rays, tris)
    decided = certain == possible
    # Where float64 decides every hit, vkpick's count is its count; elsewhere it counts at
    # least the certain hits. Where the two then differ on a decided ray, Open3D is wrong.
    np.testing.assert_array_equal(count[decided], certain[decided])
    assert (count[~decided] >= certain[~decided]).all()
    theirs_count = theirs.count_intersections(tensor(rays)).numpy()
    differ = count != theirs_count
    wrong = differ & decided
    print(f"count_intersections: {len(rays)} rays ({int((~decided).sum())} through an edge or vertex), "
          f"{int(count.sum())} hits; Open3D counts differently on {int(differ.sum())}: "
          f"{int(wrong.sum())} where float64 decides (Open3D wrong), {int((differ & ~decided).sum())} at an edge "
          f"or vertex, fewer there on {int((theirs_count < count)[differ & ~decided].sum())}")
    assert decided[:2000].mean() > 0.99 and (~decided[2000:]).mean() > 0.5 and count.sum() > len(rays)

    listed = ours.list_intersections(rays)
    want = numpy_of(theirs.list_intersections(tensor(rays)))
    assert set(listed) == set(want)
    for key in listed:
        assert listed[key].dtype == want[key].dtype, key
    np.testing.assert_array_equal(np.diff(listed["ray_splits"].astype(np.int64)), count)
    assert (np.diff(listed["ray_ids"].astype(np.int64)) >= 0).all()
    s = listed["ray_splits"].astype(np.int64)
    for r in np.nonzero(~differ)[0][:500]:  # the same hits, listed in (t, triangle) order
        mine = list(zip(listed["geometry_ids"][s[r]:s[r + 1]].tolist(), listed["primitive_ids"][s[r]:s[r + 1]].tolist()))
        ws, we = want["ray_splits"][r], want["ray_splits"][r + 1]
        theirs_hits = sorted(zip(want["geometry_ids"][ws:we].tolist(), want["primitive_ids"][ws:we].tolist()))
        assert sorted(mine) == theirs_hits, r
        assert (np.diff(listed["t_hit"][s[r]:s[r + 1]]) >= 0).all()


def test_list_intersections_past_one_calls_columns(monkeypatch):
    """A ray through more triangles than hits="all" answers at once (1023 columns) gets
    them all, in (t, triangle) order, with the hits at the boundary's t counted once."""
    import vkpick.open3d as mirror
    monkeypatch.setattr(mirror, "_MAX_HITS", 16)
    monkeypatch.setattr(mirror, "_CHUNK_HITS", 64)
    # 40 parallel squares along z, 2 triangles each: the axis ray goes through each
    # square's diagonal (both triangles at one t), the second ray through the lower
    # triangles, the third beside them.
    quads = [np.array([[-1, -1, z], [1, -1, z], [1, 1, z], [-1, 1, z]], np.float32) for z in range(40)]
    v = np.concatenate(quads)
    f = np.concatenate([np.array([[0, 1, 2], [0, 2, 3]]) + 4 * i for i in range(40)])
    scene = RaycastingScene()
    scene.add_triangles(v, f)
    rays = np.array([[0, 0, -1, 0, 0, 1], [0.5, -0.25, -1, 0, 0, 1], [5, 5, -1, 0, 0, 1]], np.float32)
    out = scene.list_intersections(rays)
    np.testing.assert_array_equal(out["ray_splits"], [0, 80, 120, 120])
    np.testing.assert_array_equal(out["primitive_ids"][:80], np.arange(80))
    np.testing.assert_array_equal(out["t_hit"][:80], np.repeat(np.arange(1, 41, dtype=np.float32), 2))
    np.testing.assert_array_equal(out["primitive_ids"][80:], np.arange(40) * 2)
    np.testing.assert_array_equal(out["ray_ids"], np.repeat([0, 1], [80, 40]))
    np.testing.assert_array_equal(scene.count_intersections(rays), [80, 40, 0])
    # Open3D merges the two hits at each diagonal (one geometry, one t): 40.
    theirs = O3DScene()
    theirs.add_triangles(tensor(v), tensor(f.astype(np.uint32)))
    np.testing.assert_array_equal(theirs.count_intersections(tensor(rays)).numpy(), [40, 40, 0])


def test_occlusions_agree_with_open3d():
    rng = np.random.default_rng(4)
    geometries = [sphere(rng.uniform(-1, 1, 3), 0.5, 10) for _ in range(3)]
    ours, theirs = both(geometries)
    rays = random_rays(rng, 3000)
    for tnear, tfar in [(0.0, np.inf), (0.5, 2.0), (0.0, 0.3)]:
        got = ours.test_occlusions(rays, tnear, tfar)
        want = theirs.test_occlusions(tensor(rays), tnear, tfar).numpy()
        nearest = ours._built().cast_rays(rays, tmin=tnear, tmax=tfar)["primitive_ids"] != INVALID
        np.testing.assert_array_equal(got, nearest)
        assert got.dtype == want.dtype == np.bool_
        assert (got != want).mean() < 0.005, (tnear, tfar, int((got != want).sum()))


def test_the_bunny_as_open3d_meshes():
    """The bunny read by Open3D as a tensor mesh and a legacy mesh, cast by both scenes
    through Open3D's own camera rays: the same triangle on every pixel but the undecided."""
    path = str(mesh_path("stanford-bunny.obj"))
    legacy = o3d.io.read_triangle_mesh(path)
    mesh = o3d.t.geometry.TriangleMesh.from_legacy(legacy)
    ours = RaycastingScene()
    assert ours.add_triangles(mesh) == 0 and ours.add_triangles(legacy) == 1
    theirs = O3DScene()
    theirs.add_triangles(mesh)
    rays = O3DScene.create_rays_pinhole(40.0, tensor([-0.02, 0.1, 0.0]), tensor([-0.02, 0.11, 0.25]),
                                        tensor([0.0, 1, 0]), 160, 120)
    got = ours.cast_rays(rays)
    assert isinstance(got["t_hit"], o3d.core.Tensor)  # tensors in, tensors out
    got = numpy_of(got)
    want = numpy_of(theirs.cast_rays(rays))
    assert set(np.unique(got["geometry_ids"]).tolist()) <= {0, INVALID}  # geometry 1 is a copy: 0 wins ties
    hit = got["primitive_ids"] != INVALID
    same = got["primitive_ids"] == want["primitive_ids"]
    print(f"bunny: {hit.sum()} of {hit.size} pixels hit, {int((~same).sum())} differ")
    assert hit.mean() > 0.2 and (~same).sum() <= 0.002 * hit.size
    np.testing.assert_allclose(got["t_hit"][same & hit], want["t_hit"][same & hit], rtol=1e-5)


def test_inputs_and_errors():
    v, f = sphere(np.zeros(3), 1.0, 6)
    scene = RaycastingScene(nthreads=4, device=o3d.core.Device("CPU:0"))
    assert scene.INVALID_ID == RaycastingScene.INVALID_ID == O3DScene.INVALID_ID
    empty = scene.cast_rays(np.zeros((2, 3, 6), np.float32))  # no geometry yet: all misses
    assert empty["t_hit"].shape == (2, 3) and np.isinf(empty["t_hit"]).all()
    assert (scene.count_intersections(np.zeros((5, 6), np.float32)) == 0).all()
    assert scene.add_triangles(v.astype(np.float64), f.astype(np.int32)) == 0

    rays = np.array([[[0, 0, 5, 0, 0, -1], [3, 3, 5, 0, 0, -1]]], np.float32)
    for r in (rays, DLPackOnly(rays), rays.tolist()):
        out = scene.cast_rays(r)
        assert isinstance(out["t_hit"], np.ndarray) and out["t_hit"].shape == (1, 2)
        np.testing.assert_array_equal(out["primitive_ids"][0, 1], INVALID)
    with pytest.raises(ValueError, match=r"rays: expected shape \(\.\.\., 6\)"):
        scene.cast_rays(np.zeros((4, 3), np.float32))
    with pytest.raises(ValueError, match="triangle 0 is .* outside the 3 vertices"):
        scene.add_triangles(np.zeros((3, 3)), np.array([[0, 1, 3]]))
    with pytest.raises(TypeError, match="add_triangles: expected"):
        scene.add_triangles(object())
    with pytest.raises(TypeError, match="create_rays_pinhole: expected"):
        RaycastingScene.create_rays_pinhole(1, 2, 3)
    with pytest.raises(ValueError, match="parallel to the view direction"):
        RaycastingScene.create_rays_pinhole(60.0, [0, 0, 0], [0, 5, 0], [0, 1, 0], 4, 3)
