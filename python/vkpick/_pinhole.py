"""Open3D 0.20's ``RaycastingScene.create_rays_pinhole``, both forms, in float64 rounded
once to float32 (the arithmetic of Open3D's RaycastingScene.cpp, so the rays are its
rays)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _as_array


def _matrix(x: Any, what: str, shape: tuple[int, int]) -> np.ndarray:
    m = np.asarray(_as_array(x, what), dtype=np.float64)
    if m.shape != shape or not np.isfinite(m).all():
        raise ValueError(f"{what}: expected a finite {shape[0]}x{shape[1]} matrix, got shape {m.shape}")
    return m


def _vector(x: Any, what: str) -> np.ndarray:
    v = np.asarray(_as_array(x, what), dtype=np.float64).reshape(-1)
    if v.shape != (3,) or not np.isfinite(v).all():
        raise ValueError(f"{what}: expected 3 finite numbers, got {v.tolist()}")
    return v


def _size(x: Any, what: str) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or int(x) <= 0:
        raise ValueError(f"{what}: expected a positive pixel count, got {x!r}")
    return int(x)


def _inverse3(m: np.ndarray) -> np.ndarray:
    """The inverse of a 3x3 matrix as Eigen computes it (cofactors, one reciprocal of the
    determinant), operation for operation."""
    def cof(i: int, j: int) -> float:
        i1, i2, j1, j2 = (i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3
        return float(m[i1, j1] * m[i2, j2] - m[i1, j2] * m[i2, j1])

    col0 = [cof(0, 0), cof(1, 0), cof(2, 0)]
    det = (col0[0] * m[0, 0] + col0[1] * m[1, 0]) + col0[2] * m[2, 0]
    if det == 0 or not math.isfinite(det):
        raise ValueError("intrinsic_matrix is not invertible")
    invdet = 1.0 / det
    return np.array([[c * invdet for c in col0],
                     [cof(0, 1) * invdet, cof(1, 1) * invdet, cof(2, 1) * invdet],
                     [cof(0, 2) * invdet, cof(1, 2) * invdet, cof(2, 2) * invdet]])


def _product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b for 3x3 and 3x3 or 3-vectors, each entry summed left to right, as Eigen's
    fixed-size products do."""
    cols = b.reshape(3, -1)
    out = np.empty((3, cols.shape[1]), dtype=np.result_type(a, b))
    for i in range(3):
        for j in range(cols.shape[1]):
            out[i, j] = (a[i, 0] * cols[0, j] + a[i, 1] * cols[1, j]) + a[i, 2] * cols[2, j]
    return out.reshape((3,) + b.shape[1:])


def rays_from_matrices(intrinsic: Any, extrinsic: Any, width_px: Any, height_px: Any) -> np.ndarray:
    """(height, width, 6) rays: origin the camera centre -R^T t, direction M (x + 0.5, y +
    0.5, 1) for pixel (x, y) with M = R^T K^-1 rounded to float32, where the extrinsic matrix [R t] maps
    world to camera."""
    k = _matrix(intrinsic, "intrinsic_matrix", (3, 3))
    e = _matrix(extrinsic, "extrinsic_matrix", (4, 4))
    w, h = _size(width_px, "width_px"), _size(height_px, "height_px")
    rt = e[:3, :3].T.copy()
    centre = _product(-rt, e[:3, 3].copy()).astype(np.float32)
    m = _product(rt, _inverse3(k)).astype(np.float32)
    x = np.arange(w, dtype=np.float32) + np.float32(0.5)
    y = np.arange(h, dtype=np.float32) + np.float32(0.5)
    rays = np.empty((h, w, 6), np.float32)
    rays[..., :3] = centre
    for i in range(3):  # float32 throughout, in Open3D's order: m0 x + (m1 y + m2)
        rays[..., 3 + i] = m[i, 0] * x[None, :] + (m[i, 1] * y[:, None] + m[i, 2])
    return rays


def _unit(v: np.ndarray) -> np.ndarray:
    n = math.sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2])
    return np.array([v[0] / n, v[1] / n, v[2] / n])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def rays_from_look_at(fov_deg: Any, center: Any, eye: Any, up: Any, width_px: Any, height_px: Any) -> np.ndarray:
    """(height, width, 6) rays of a camera at ``eye`` looking at ``center``, ``fov_deg``
    the horizontal field of view: focal length (w / 2) / tan(fov / 2), principal point the
    image centre, and the rows of R: x = y0 x z, y = z x x, z = (center - eye) unit, where
    y0 = up unit (Open3D's construction)."""
    fov = float(fov_deg)
    if not 0 < fov < 180:
        raise ValueError(f"fov_deg: expected a horizontal field of view in (0, 180) degrees, got {fov_deg!r}")
    c, o, u = _vector(center, "center"), _vector(eye, "eye"), _vector(up, "up")
    w, h = _size(width_px, "width_px"), _size(height_px, "height_px")
    if not np.any(u):
        raise ValueError("up is the zero vector")
    if np.array_equal(c, o):
        raise ValueError("center and eye are the same point: no direction to look in")
    z = _unit(c - o)
    x = _cross(_unit(u), z)
    if not np.any(x):
        raise ValueError(f"up {u.tolist()} is parallel to the view direction")
    x = _unit(x)
    r = np.stack([x, _cross(z, x), z])
    focal = 0.5 * w / math.tan(0.5 * (math.pi / 180) * fov)
    k = np.array([[focal, 0, 0.5 * w], [0, focal, 0.5 * h], [0, 0, 1]])
    extrinsic = np.eye(4)
    extrinsic[:3, :3] = r
    extrinsic[:3, 3] = _product(-r, o)
    return rays_from_matrices(k, extrinsic, w, h)


def create_rays_pinhole(*args: Any, **kwargs: Any) -> np.ndarray:
    """Either form, chosen as Open3D's overloads are: by the number of arguments."""
    n = len(args) + len(kwargs)
    if n == 4:
        return rays_from_matrices(*args, **kwargs)
    if n == 6:
        return rays_from_look_at(*args, **kwargs)
    raise TypeError("create_rays_pinhole: expected (intrinsic_matrix, extrinsic_matrix, width_px, height_px) "
                    f"or (fov_deg, center, eye, up, width_px, height_px), got {n} arguments")
