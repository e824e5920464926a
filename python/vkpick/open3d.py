"""Open3D's ``open3d.t.geometry.RaycastingScene`` on vkpick: a script written for Open3D
0.20 changes one import,

    # from open3d.t.geometry import RaycastingScene
    from vkpick.open3d import RaycastingScene

and runs (docs/python.md, "Open3D's RaycastingScene"). The methods keep Open3D's names,
arguments, result keys, dtypes, shapes and miss values; the answers are vkpick's, exact
(watertight, the lowest index winning ties) where Open3D's are within a few float ulps.
Outputs are Open3D tensors when the rays came as Open3D tensors, numpy arrays otherwise.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import INVALID_ID as _INVALID_ID
from . import Scene, _float32, _indices

__all__ = ["RaycastingScene"]

# Hit columns (rays x columns) a K-hit call answers at most: its answer allocates each.
_CHUNK_HITS = 1 << 21
# hits="all" caps a ray's hits per call at this; a ray with more is cast again past them.
_MAX_HITS = 1023


def _is_open3d(x: Any) -> bool:
    return type(x).__module__.split(".")[0] == "open3d"


def _tensor(a: np.ndarray) -> Any:
    """An Open3D tensor of the array (open3d imported only here, when the input was one)."""
    import open3d.core as o3c  # noqa: PLC0415 (a peer, imported only for its own tensors)

    return o3c.Tensor.from_numpy(np.ascontiguousarray(a))


def _answer(out: np.ndarray, like: Any) -> Any:
    """The answer as the input came: an Open3D tensor for an Open3D tensor, else numpy."""
    return _tensor(out) if _is_open3d(like) else out


def _answers(out: dict[str, np.ndarray], like: Any) -> dict[str, Any]:
    return {k: _answer(v, like) for k, v in out.items()}


def _mesh_arrays(mesh: Any) -> tuple[Any, Any]:
    """(positions, triangle indices) of an Open3D tensor mesh (``mesh.vertex.positions``,
    ``mesh.triangle.indices``) or a legacy one (``mesh.vertices``, ``mesh.triangles``)."""
    if hasattr(mesh, "vertex") and hasattr(mesh, "triangle"):
        return mesh.vertex["positions"], mesh.triangle["indices"]
    if hasattr(mesh, "vertices") and hasattr(mesh, "triangles"):
        return np.asarray(mesh.vertices), np.asarray(mesh.triangles)
    raise TypeError(f"add_triangles: expected (vertex_positions, triangle_indices) or a triangle mesh, "
                    f"got {type(mesh).__name__}")


class RaycastingScene:
    """Open3D 0.20's RaycastingScene: geometries added by ``add_triangles`` (ids 0, 1, ...),
    one vkpick scene built from all of them at the first query after an addition."""

    INVALID_ID: int = _INVALID_ID

    def __init__(self, nthreads: int = 0, device: Any = None) -> None:
        """``nthreads`` is Open3D's and ignored (the device decides). ``device`` is a vkpick
        device (an index or a name substring, as ``vkpick.Scene`` takes it); an Open3D
        ``Device`` (CPU:0, SYCL) names Open3D's, not a Vulkan device, and is ignored."""
        del nthreads
        self._device = device if isinstance(device, (int, str)) and not isinstance(device, bool) else None
        self._vertices: list[np.ndarray] = []
        self._triangles: list[np.ndarray] = []
        self._scene: Scene | None = None
        self._first: np.ndarray = np.zeros(1, np.int64)  # each geometry's first triangle

    def add_triangles(self, vertex_positions: Any, triangle_indices: Any = None) -> int:
        """Adds a mesh: (V, 3) vertex positions and (F, 3) triangle indices (any real and any
        integer dtype; Open3D itself wants float32 and uint32), or one Open3D triangle mesh
        (``open3d.t.geometry.TriangleMesh``, or the legacy ``open3d.geometry.TriangleMesh``).
        Returns its geometry id: 0 for the first, then 1, 2, ..."""
        if triangle_indices is None:
            vertex_positions, triangle_indices = _mesh_arrays(vertex_positions)
        v = _float32(vertex_positions, "vertex_positions", 3)
        if v.ndim != 2:
            raise ValueError(f"vertex_positions: expected shape (V, 3), got {v.shape}")
        t = _indices(triangle_indices, "triangle_indices", (3,))
        if t.size and t.max() >= len(v):  # within this geometry's vertices
            bad = int(np.argmax((t >= len(v)).any(axis=1)))
            raise ValueError(f"triangle_indices: triangle {bad} is {t[bad].tolist()}, "
                             f"outside the {len(v)} vertices")
        self._vertices.append(v)
        self._triangles.append(t.astype(np.int64))
        self._scene = None
        return len(self._vertices) - 1

    def _built(self) -> Scene | None:
        """The vkpick scene of every geometry added (None while no triangle is)."""
        if self._scene is None and any(len(t) for t in self._triangles):
            offsets = np.cumsum([0] + [len(v) for v in self._vertices])
            counts = [len(t) for t in self._triangles]
            self._first = np.cumsum([0] + counts)
            triangles = np.concatenate([t + o for t, o in zip(self._triangles, offsets)])
            ids = np.repeat(np.arange(len(counts), dtype=np.uint32), counts)
            self._scene = Scene.from_arrays(np.concatenate(self._vertices), triangles, object_ids=ids,
                                            object_names=[f"geometry_{i}" for i in range(len(counts))],
                                            device=self._device)
        return self._scene

    def _local(self, prim: np.ndarray, geom: np.ndarray) -> np.ndarray:
        """Scene triangle indices as Open3D numbers them: within their geometry."""
        hit = prim != _INVALID_ID
        local = prim.astype(np.int64) - self._first[np.where(hit, geom, 0).astype(np.int64)]
        return np.where(hit, local, _INVALID_ID).astype(np.uint32)

    def cast_rays(self, rays: Any, nthreads: int = 0) -> dict[str, Any]:
        """The first hit of each ray (..., 6): t_hit, geometry_ids, primitive_ids (within its
        geometry), primitive_uvs (..., 2), primitive_normals (..., 3); misses inf,
        INVALID_ID and zeros, as Open3D's."""
        del nthreads
        r = _float32(rays, "rays", 6)
        scene = self._built()
        if scene is None:
            out = _misses(r.shape[:-1])
        else:
            ans = scene.cast_rays(r)
            out = {k: ans[k] for k in ("t_hit", "geometry_ids", "primitive_uvs", "primitive_normals")}
            out["primitive_ids"] = self._local(ans["primitive_ids"], ans["geometry_ids"])
        return _answers(out, rays)

    def test_occlusions(self, rays: Any, tnear: float = 0.0, tfar: float = math.inf, nthreads: int = 0) -> Any:
        """True where the ray (..., 6) hits anything with tnear <= t <= tfar (t > 0)."""
        del nthreads
        r = _float32(rays, "rays", 6)
        scene = self._built()
        out = np.zeros(r.shape[:-1], bool) if scene is None else scene.test_occlusions(r, tnear, tfar)
        return _answer(out, rays)

    def count_intersections(self, rays: Any, nthreads: int = 0) -> Any:
        """How many triangles each ray (..., 6) hits at t > 0 (int32): every one the test
        accepts, at a shared edge or vertex too (docs/conventions.md, "Queries")."""
        del nthreads
        r = _float32(rays, "rays", 6)
        counts = np.zeros(r.shape[:-1], np.int32)
        if (scene := self._built()) is not None:
            counts.reshape(-1)[:] = np.diff(_all_hits(scene, r.reshape(-1, 6))["ray_splits"])
        return _answer(counts, rays)

    def list_intersections(self, rays: Any, nthreads: int = 0) -> dict[str, Any]:
        """Every hit of every ray (..., 6), as count_intersections counts them, flattened in
        ray order and, within a ray, in (t, triangle) order: ray_splits (rays + 1,), ray_ids,
        t_hit, geometry_ids, primitive_ids (within its geometry), primitive_uvs (hits, 2);
        ids uint32, as Open3D's."""
        del nthreads
        r = _float32(rays, "rays", 6).reshape(-1, 6)
        scene = self._built()
        if scene is None:
            out = {"ray_splits": np.zeros(len(r) + 1, np.uint32), "ray_ids": np.zeros(0, np.uint32),
                   "t_hit": np.zeros(0, np.float32), "geometry_ids": np.zeros(0, np.uint32),
                   "primitive_ids": np.zeros(0, np.uint32), "primitive_uvs": np.zeros((0, 2), np.float32)}
        else:
            out = _all_hits(scene, r)
            out["primitive_ids"] = self._local(out["primitive_ids"], out["geometry_ids"])
            out["ray_splits"] = out["ray_splits"].astype(np.uint32)
        return _answers(out, rays)

    @staticmethod
    def create_rays_pinhole(*args: Any, **kwargs: Any) -> Any:
        """Open3D's two forms: ``(intrinsic_matrix, extrinsic_matrix, width_px, height_px)``
        (3x3 K, 4x4 world-to-camera), or ``(fov_deg, center, eye, up, width_px, height_px)``
        (horizontal field of view). Returns (height_px, width_px, 6) float32 rays through
        the pixel centres, from the camera centre, directions not normalised (camera z = 1)."""
        from ._pinhole import create_rays_pinhole  # noqa: PLC0415

        rays = create_rays_pinhole(*args, **kwargs)
        return _tensor(rays) if any(map(_is_open3d, (*args, *kwargs.values()))) else rays


def _misses(lead: tuple[int, ...]) -> dict[str, np.ndarray]:
    return {"t_hit": np.full(lead, np.inf, np.float32),
            "geometry_ids": np.full(lead, _INVALID_ID, np.uint32),
            "primitive_ids": np.full(lead, _INVALID_ID, np.uint32),
            "primitive_uvs": np.zeros(lead + (2,), np.float32),
            "primitive_normals": np.zeros(lead + (3,), np.float32)}


_Hits = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # ray, t, geometry, triangle, uv


def _columns(ans: dict[str, np.ndarray], rows: np.ndarray, keep: np.ndarray) -> _Hits:
    """The hits of a K-hit answer's rows where ``keep``, flattened in row order and, within
    a row, in column ((t, triangle)) order."""
    got = (ans["primitive_ids"] != _INVALID_ID) & keep[:, None]
    ray = np.broadcast_to(rows[:, None], got.shape)[got]
    return ray, ans["t_hit"][got], ans["geometry_ids"][got], ans["primitive_ids"][got], ans["primitive_uvs"][got]


def _all_hits(scene: Scene, rays: np.ndarray) -> dict[str, np.ndarray]:
    """Every hit of the (N, 6) rays, in ray order and (t, triangle) order within a ray:
    hits="all" in chunks, with 8 columns, then 64, then 1023 for the rays that had more (a
    ray with more than 1023 is cast again from its last hit's t: _continue_past)."""
    parts: list[_Hits] = []
    width, todo = 8, np.arange(len(rays))
    while len(todo):
        last = width == _MAX_HITS
        again: list[np.ndarray] = []  # the truncated rows
        ends: list[tuple[float, int]] = []  # and their last hit's (t, triangle)
        step = max(1, _CHUNK_HITS // width)
        for s in range(0, len(todo), step):
            rows = todo[s:s + step]
            ans = scene.cast_rays(rays[rows], hits="all", max_hits=width)
            cut = ans["truncated"]
            parts.append(_columns(ans, rows, np.ones_like(cut) if last else ~cut))
            again.append(rows[cut])
            ends += zip(ans["t_hit"][cut, -1].tolist(), ans["primitive_ids"][cut, -1].tolist())
        todo = np.concatenate(again)
        if last:
            for i, (t, prim) in zip(todo.tolist(), ends):
                _continue_past(scene, rays[i], i, t, prim, parts)
            break
        width = min(_MAX_HITS, width * 8)
    ray = np.concatenate([p[0] for p in parts])
    order = np.argsort(ray, kind="stable")  # each ray's hits stay in the order found
    ray = ray[order]
    counts = np.bincount(ray, minlength=len(rays))
    return {"ray_splits": np.concatenate([[0], np.cumsum(counts)]),
            "ray_ids": ray.astype(np.uint32),
            "t_hit": np.concatenate([p[1] for p in parts])[order].astype(np.float32),
            "geometry_ids": np.concatenate([p[2] for p in parts])[order].astype(np.uint32),
            "primitive_ids": np.concatenate([p[3] for p in parts])[order].astype(np.uint32),
            "primitive_uvs": np.concatenate([p[4] for p in parts])[order].astype(np.float32).reshape(-1, 2)}


def _continue_past(scene: Scene, ray: np.ndarray, index: int, last_t: float, last_prim: int,
                   parts: list[_Hits]) -> None:
    """A ray with more hits than one call answers, the last found at (last_t, last_prim):
    cast again from last_t, keeping the hits after that (t, triangle), until a call is not
    truncated."""
    while True:
        ans = scene.cast_rays(ray[None], tmin=last_t, hits="all", max_hits=_MAX_HITS)
        hits = _columns(ans, np.array([index]), np.ones(1, bool))
        new = (hits[1] > last_t) | (hits[3].astype(np.int64) > last_prim)
        if not new.any():
            raise RuntimeError(f"ray {index}: more than {_MAX_HITS} hits at one t ({last_t})")
        parts.append((hits[0][new], hits[1][new], hits[2][new], hits[3][new], hits[4][new]))
        last_t, last_prim = float(parts[-1][1][-1]), int(parts[-1][3][-1])
        if not ans["truncated"][0]:
            return
