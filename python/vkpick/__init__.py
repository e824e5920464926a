"""vkpick from Python: nearest hits of rays against a triangle mesh, on a Vulkan device.

A third front end over the same requests as the ``vkpick`` command and service (the
contract is docs/python.md):

    import vkpick
    scene = vkpick.Scene("bunny.obj")
    hits = scene.cast_rays(rays)          # Open3D RaycastingScene.cast_rays names
    cam = vkpick.Camera(eye=[0, 0, 3], at=[0, 0, 0], width=640, height=480,
                        fovy_deg=45, near=0.1, far=100)
    frame = scene.frame(cam, 0.0)         # the bytes `vkpick frames` writes
"""
from __future__ import annotations

import json
import os
import warnings
from typing import Any, NamedTuple

import numpy as np

from . import _vkpick

#: The package's version (the native module's; its stub leaves dunder names out).
__version__: str = getattr(_vkpick, "__version__")
__all__ = ["Scene", "Camera", "View", "HIT_DTYPE", "INVALID_ID", "DEFAULT_FPS", "__version__"]


def __dir__() -> list[str]:
    """The API only (PEP 562): not the modules and typing names this file imports."""
    return sorted(__all__)

#: Open3D's miss value of ``primitive_ids`` and ``geometry_ids``.
INVALID_ID = int(_vkpick.INVALID_ID)
#: Frames per second where none is given, as `vkpick frames` (docs/frames.md, ``--fps``).
DEFAULT_FPS = float(_vkpick.DEFAULT_FPS)

#: One hit of a frame, the layout of the NPY files of ``vkpick frames``: ray parameter t
#: (+inf on a miss), triangle index prim (-1 on a miss), barycentrics a, b.
HIT_DTYPE = np.dtype([("t", "<f4"), ("prim", "<i4"), ("a", "<f4"), ("b", "<f4")])

# A Scene's arguments, from which a pickled one is made again: mesh, backend, accel,
# device, animation.
_SceneArgs = tuple[str, str, str, str | int | None, int | str | None]
_CAMERA_VECTOR_KEYS = ("o0", "o1", "a0", "a1", "eye", "at", "up")


def _as_array(x: Any, what: str) -> np.ndarray:
    """x as a numpy array without a copy where its layout allows (DLPack, buffer protocol,
    __array__)."""
    if isinstance(x, np.ndarray):
        return x
    if hasattr(x, "__dlpack__") and hasattr(x, "__dlpack_device__"):
        try:
            return np.from_dlpack(x)
        except (TypeError, BufferError, RuntimeError) as e:
            raise ValueError(f"{what}: cannot be read as a CPU array ({e})") from None
    try:
        return np.asarray(x)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{what}: not an array ({e})") from None


def _float32(x: Any, what: str, last: int) -> np.ndarray:
    a = _as_array(x, what)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{what}: expected a real (float or integer) array, got dtype {a.dtype}")
    if a.ndim < 1 or a.shape[-1] != last:
        raise ValueError(f"{what}: expected shape (..., {last}), got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float32)


def _indices(x: Any, what: str, shape_tail: tuple[int, ...]) -> np.ndarray:
    a = _as_array(x, what)
    if a.dtype.kind not in "iu":
        raise ValueError(f"{what}: expected an integer array, got dtype {a.dtype}")
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail:
        want = "(N" + "".join(f", {n}" for n in shape_tail) + ")"
        raise ValueError(f"{what}: expected shape {want}, got {a.shape}")
    if a.size and (a.min() < 0 or a.max() > 0xFFFFFFFF):
        bad = int(np.argmax((a < 0) | (a > 0xFFFFFFFF)).item() // max(1, int(np.prod(shape_tail))))
        raise ValueError(f"{what}: entry {bad} is {a[bad].tolist()}, outside 0 .. 4294967295")
    return np.ascontiguousarray(a, dtype=np.uint32)


class View(NamedTuple):
    """The camera at one time: eye, the view frame axes x, y, z (the camera looks along
    -z), and the 4x4 world-to-eye matrix (row-major numpy; glm::lookAtRH)."""

    eye: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    matrix: np.ndarray


class Camera:
    """A camera as the camera files of docs/conventions.md give it. Keyword arguments are
    the file's keys: either ``eye``/``at`` (static) or ``o0``/``o1``/``a0``/``a1`` with
    ``duration``; ``up`` (default (0, 1, 0)); ``width``, ``height``; and either
    ``frustum={"l":..,"r":..,"b":..,"t":..,"n":..,"f":..}`` or ``fovy_deg``, ``near``,
    ``far``. Checked at once: a bad camera raises ValueError with vkpick's message."""

    def __init__(self, **keys: Any) -> None:
        spec = {}
        for k, v in keys.items():
            if k in _CAMERA_VECTOR_KEYS:
                v = [float(c) for c in np.asarray(v, dtype=np.float64).reshape(-1)]
            elif isinstance(v, np.generic):
                v = v.item()
            spec[k] = v
        self._json = _vkpick.camera_normalize(json.dumps(spec))

    @classmethod
    def from_json(cls, source: str | os.PathLike[str] | dict[str, Any]) -> "Camera":
        """A camera from a camera file (a path) or its parsed JSON (a dict)."""
        if isinstance(source, dict):
            return cls(**source)
        path = os.fspath(source)
        try:
            with open(path, "rb") as f:
                data = json.loads(f.read())
        except OSError as e:
            raise ValueError(f"cannot read camera file {path}: {e.strerror}") from None
        except ValueError as e:
            raise ValueError(f"{path}: not JSON: {e}") from None
        if not isinstance(data, dict):
            raise ValueError(f"{path}: a camera file holds a JSON object")
        return cls(**data)

    @classmethod
    def _from_normalized(cls, text: str) -> "Camera":
        cam = cls.__new__(cls)
        cam._json = text
        return cam

    def to_dict(self) -> dict[str, Any]:
        """The camera in the file schema, as `vkpick frames` writes it in frames.json."""
        return _json_object(self._json)

    @property
    def width(self) -> int:
        return int(self.to_dict()["width"])

    @property
    def height(self) -> int:
        return int(self.to_dict()["height"])

    def view(self, time: float) -> View:
        """The view frame at ``time`` (ValueError outside the animation or when degenerate)."""
        return View(*_vkpick.camera_view(self._json, float(time)))

    def rays(self, time: float) -> np.ndarray:
        """The (height, width, 6) float32 rays vkpick casts for the frame at ``time``:
        origin (the eye) and unit direction through each pixel centre, row 0 at the top.
        A frame also clips hits to eye depth [near, far]; cast_rays does not."""
        return _vkpick.camera_rays(self._json, float(time))

    def frame_times(self, fps: float = DEFAULT_FPS) -> np.ndarray:
        """tau_k = k / fps for every frame k of the animation (`vkpick frames --fps`, 30
        frames per second by default as there)."""
        return np.asarray(_vkpick.frame_times(self._json, float(fps)), dtype=np.float64)

    def __repr__(self) -> str:
        return f"vkpick.Camera(**{self._json})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Camera) and self.to_dict() == other.to_dict()

    def __reduce__(self) -> tuple[Any, ...]:  # picklable, for process pools and Dask
        return (Camera._from_normalized, (self._json,))


class Scene:
    """A mesh uploaded once to a device (or to the CPU reference, ``backend="cpu"``).

    ``mesh`` is a mesh file (.obj, .ply, .stl, .gltf, .glb) or a built-in scene
    ("builtin:room"). ``accel`` is "bvh" or "brute" (the same answers); ``device`` an index
    or a name substring as ``--device`` takes it (None: automatic, or VKPICK_DEVICE).
    A Scene may be used from several threads; it casts one request at a time and releases
    the GIL while it does.

    A glTF file with animations (and "builtin:orbit") moves: every request is answered at
    its ``time``, on the same clock as the camera's (seconds), as `vkpick pick --time` and
    `vkpick frames` answer it (docs/conventions.md, "Animated glTF"). ``animation`` chooses
    as `--animation` does: an index or a name; "all" every animation together (ValueError
    where two target the same node property); "none" the rest pose; None (the default) all
    where no two target the same node property, else the first, with a UserWarning saying
    so."""

    def __init__(self, mesh: str | os.PathLike[str], *, backend: str = "vulkan", accel: str = "bvh",
                 device: str | int | None = None, animation: int | str | None = None) -> None:
        if isinstance(animation, bool) or not (animation is None or isinstance(animation, (int, np.integer, str))):
            raise ValueError(f"animation: expected None, an index or a name, got {animation!r}")
        choice = "" if animation is None else str(int(animation) if not isinstance(animation, str) else animation)
        self._args: _SceneArgs | None = (os.fspath(mesh), backend, accel, device, animation)
        self._native = _vkpick.Scene.load(os.fspath(mesh), backend, accel, _device(device), choice)
        if note := self._native.animation_note():
            warnings.warn(note, stacklevel=2)

    @classmethod
    def from_arrays(cls, vertices: Any, triangles: Any, *, object_ids: Any = None,
                    object_names: list[str] | None = None, backend: str = "vulkan",
                    accel: str = "bvh", device: str | int | None = None) -> "Scene":
        """A scene from a (V, 3) float array of vertices and an (F, 3) integer array of
        vertex indices; ``object_ids`` (F,) gives each triangle's object (its geometry_id),
        ``object_names`` their names (default: one object "mesh", or "object_<i>")."""
        v = _float32(vertices, "vertices", 3)
        if v.ndim != 2:
            raise ValueError(f"vertices: expected shape (V, 3), got {v.shape}")
        t = _indices(triangles, "triangles", (3,))
        ids = None if object_ids is None else _indices(object_ids, "object_ids", ())
        names = [str(n) for n in object_names] if object_names is not None else []
        scene = cls.__new__(cls)
        scene._args = None
        scene._native = _vkpick.Scene.from_arrays(v, t, ids, names, backend, accel,
                                                  _device(device))
        return scene

    @property
    def camera(self) -> Camera | None:
        """The camera `vkpick pick` uses without --camera: a built-in scene's own, else the
        default camera framing the mesh (docs/conventions.md, "Default camera"); None for a
        mesh too large for a camera in float."""
        text = self._native.camera_json()
        return None if text is None else Camera._from_normalized(text)

    @property
    def moves(self) -> bool:
        """Whether the scene's triangles move with time (an animated glTF file)."""
        return self._native.moves()

    @property
    def duration(self) -> float:
        """How long the scene's animation lasts, in seconds (0 for a static scene)."""
        return self._native.duration()

    @property
    def animation(self) -> int | str | None:
        """What plays: the index of the one animation, "all" for several together, None for
        none (a static mesh, or ``animation="none"``)."""
        playing: int | str | None = json.loads(self._native.animation())
        return playing

    @property
    def device(self) -> str:
        """What answers: the Vulkan device's name, or "cpu reference"."""
        return self._native.device()

    def info(self) -> dict[str, Any]:
        """What `vkpick info` prints for the mesh."""
        return _json_object(self._native.info())

    def cast_rays(self, rays: Any, *, tmin: float = 0.0, tmax: float = float("inf"),
                  hits: int | str | None = None, max_hits: int = 64, time: float = 0.0) -> dict[str, np.ndarray]:
        """Nearest hits of rays of shape (..., 6): origin xyz, direction xyz (any float
        dtype; the direction need not be unit, t is in its units). A hit counts for
        tmin <= t <= tmax and t > 0. Returns numpy arrays of shape rays.shape[:-1] named as
        Open3D's RaycastingScene.cast_rays: t_hit (inf on a miss), primitive_ids and
        geometry_ids (INVALID_ID on a miss), primitive_uvs (..., 2) (barycentrics a, b),
        primitive_normals (..., 3) (unit geometric normals; 0 on a miss), and points
        (..., 3) (on the triangle; NaN on a miss).

        ``hits=K`` (1..1024) answers each ray's first K accepted hits in (t, triangle)
        order instead (docs/conventions.md, "Queries"): every array gains a K axis after
        the ray's, t_hit (..., K), primitive_uvs (..., K, 2) and so on, column 0 the nearest
        hit; a ray with fewer hits has misses (inf, INVALID_ID) in the columns after its
        last. ``hits="all"`` answers every accepted hit up to ``max_hits`` (1..1023) in
        max_hits columns, and adds truncated (...,) bool: the ray had more. A moving scene is
        cast as it is at ``time`` (`vkpick cast --time`)."""
        r = _float32(rays, "rays", 6)
        lead = r.shape[:-1]
        if hits is None:
            text, tail = "", ()  # type: tuple[str, tuple[int, ...]]
        elif hits == "all":
            text, tail = "all", (int(max_hits),)
        elif isinstance(hits, (int, np.integer)) and not isinstance(hits, bool):
            text, tail = str(int(hits)), (int(hits),)
        else:
            raise ValueError(f"hits: expected None, a count or \"all\", got {hits!r}")
        if max_hits != 64 and hits != "all":
            raise ValueError('max_hits is the cap of hits="all" and goes only with it')
        if int(max_hits) < 0 or (tail and tail[0] < 0):
            raise ValueError(f"hits {hits!r} / max_hits {max_hits!r}: counts are positive")
        t, prim, geom, uv, nrm, pts, cut = self._native.cast_rays(
            r.reshape(-1, 6), float(tmin), float(tmax), text, int(max_hits), float(time))
        shape = lead + tail
        out = {
            "t_hit": t.reshape(shape),
            "primitive_ids": prim.reshape(shape),
            "geometry_ids": geom.reshape(shape),
            "primitive_uvs": uv.reshape(shape + (2,)),
            "primitive_normals": nrm.reshape(shape + (3,)),
            "points": pts.reshape(shape + (3,)),
        }
        if hits == "all":
            out["truncated"] = cut.reshape(lead).astype(bool)
        return out

    def test_occlusions(self, rays: Any, tnear: float = 0.0, tfar: float = float("inf"),
                        nthreads: int = 0, *, time: float = 0.0) -> np.ndarray:
        """Open3D's RaycastingScene.test_occlusions: a bool array of shape rays.shape[:-1],
        True where the ray (..., 6) hits something with tnear <= t <= tfar (and t > 0), t in
        units of the direction: a segment from origin to origin + tfar * direction. An
        any-hit query (docs/conventions.md, "Queries"): it stops at the first hit it finds.
        ``nthreads`` is Open3D's and ignored (the device decides). A moving scene is cast as
        it is at ``time``."""
        del nthreads
        r = _float32(rays, "rays", 6)
        lead = r.shape[:-1]
        return self._native.test_occlusions(r.reshape(-1, 6), float(tnear), float(tfar), float(time)) \
            .reshape(lead).astype(bool)

    def pick(self, camera: Camera, time: float, pixels: Any, *, hits: int | str | None = None,
             max_hits: int = 64) -> list[dict[str, Any]]:
        """The records `vkpick pick --format json` prints for the (N, 2) pixels (x, y;
        (0, 0) is the top-left) at ``time``. ``hits=K`` or ``hits="all"`` (with
        ``max_hits``) adds each record's "hits" list (and "truncated" for "all"), as
        `vkpick pick --hits`."""
        p = _as_array(pixels, "pixels")
        if p.ndim == 1 and p.shape == (2,):
            p = p.reshape(1, 2)
        p = _indices(p, "pixels", (2,))
        if hits is None:
            text = ""
        elif hits == "all" or (isinstance(hits, (int, np.integer)) and not isinstance(hits, bool)):
            text = str(hits if hits == "all" else int(hits))
        else:
            raise ValueError(f"hits: expected None, a count or \"all\", got {hits!r}")
        if max_hits != 64 and hits != "all":
            raise ValueError('max_hits is the cap of hits="all" and goes only with it')
        if int(max_hits) < 0:
            raise ValueError(f"max_hits {max_hits!r}: a count is positive")
        return [json.loads(s) for s in self._native.pick(_camera(camera)._json, float(time), p,
                                                         text, int(max_hits))]

    def select(self, *, rect: Any = None, polygon: Any = None, time: float = 0.0,
               camera: Camera | None = None, through: bool = False, max_hits: int = 64) -> dict[str, Any]:
        """The object `vkpick select` prints for a pixel rectangle ``rect`` (x0, y0, x1, y1,
        inclusive integers) or a ``polygon`` (V, 2) of vertices in pixel coordinates (a
        pixel is in it when its centre is, by the even-odd rule; docs/conventions.md,
        "Selection"), exactly one of them, at ``time`` of ``camera`` (default: the scene's
        camera). Keys: time, pixels, background (pixels that hit nothing), objects (a list
        of {"id", "name", "pixels"}) and triangles (a list of {"triangle", "object",
        "pixels"}), most pixels first. ``through=True`` counts every triangle and object
        a pixel's ray hits at any depth, each once per pixel, up to ``max_hits`` hits a
        pixel, and adds through, max_hits and truncated (pixels with more hits), as
        `vkpick select --through`."""
        if max_hits != 64 and not through:
            raise ValueError("select: max_hits is the cap of through=True and goes only with it")
        if int(max_hits) < 0:
            raise ValueError(f"select: max_hits {max_hits!r}: a count is positive")
        if (rect is None) == (polygon is None):
            raise ValueError("select: give exactly one of rect and polygon")
        cam = self.camera if camera is None else _camera(camera)
        if cam is None:
            raise ValueError("select: the scene has no camera of its own; give camera")
        r = p = None
        if rect is not None:
            a = _as_array(rect, "rect")
            if a.dtype.kind not in "iu" or a.shape != (4,):
                raise ValueError(f"rect: expected 4 integers (x0, y0, x1, y1), got {a.dtype} {a.shape}")
            r = [int(v) for v in a.tolist()]
        else:
            a = _as_array(polygon, "polygon")
            if a.dtype.kind not in "fiu" or a.ndim != 2 or a.shape[1] != 2:
                raise ValueError(f"polygon: expected shape (V, 2) of numbers, got {a.dtype} {a.shape}")
            p = np.ascontiguousarray(a, dtype=np.float64)
        return _json_object(self._native.select(cam._json, float(time), r, p, bool(through),
                                                int(max_hits)))

    def frame(self, camera: Camera, time: float) -> np.ndarray:
        """Every pixel's hit at ``time``: a (height, width) array of HIT_DTYPE, the same
        bytes as the frame's NPY file from `vkpick frames`."""
        raw = self._native.frame(_camera(camera)._json, float(time))
        h, w, _ = raw.shape
        return raw.reshape(-1).view(HIT_DTYPE).reshape(h, w)

    def render_frames(self, camera: Camera, out: str | os.PathLike[str], *, fps: float = DEFAULT_FPS,
                      frames: Any = None, images: str = "") -> list[list[str]]:
        """Writes frames k (default: all) of the animation at ``fps`` (default 30, as
        `vkpick frames`) into the folder ``out`` exactly as `vkpick frames` names and
        writes them (frame_KKKKK.npy, and the pictures listed in ``images``, e.g.
        "ids,depth"); no manifest. Returns each frame's file names. A moving scene seen by
        a static camera has frames for as long as its animation lasts, as in `vkpick
        frames`."""
        cam = _camera(camera)
        ks = (range(self._native.frame_count(cam._json, float(fps))) if frames is None else frames)
        ks = [int(k) for k in ks]
        if any(k < 0 for k in ks):
            raise ValueError(f"frames: negative frame index {min(ks)}")
        return self._native.render_frames(cam._json, float(fps), ks, os.fspath(out), images)

    def __reduce__(self) -> tuple[Any, ...]:  # a Scene travels as its arguments (each process uploads its own)
        if self._args is None:
            raise TypeError("a Scene made from arrays cannot be pickled; send the arrays")
        return (_rebuild_scene, self._args)

    def __repr__(self) -> str:
        return f"<vkpick.Scene {self._native.triangle_count()} triangles on {self.device!r}>"


def _json_object(text: str) -> dict[str, Any]:
    """A JSON object of the native module's, as a dict."""
    value: dict[str, Any] = json.loads(text)
    return value


def _rebuild_scene(mesh: str, backend: str, accel: str, device: str | int | None,
                   animation: int | str | None = None) -> Scene:
    return Scene(mesh, backend=backend, accel=accel, device=device, animation=animation)


def _camera(camera: Any) -> Camera:
    if isinstance(camera, Camera):
        return camera
    if isinstance(camera, (dict, str, os.PathLike)):
        return Camera.from_json(camera)
    raise ValueError(f"camera: expected a vkpick.Camera, a dict or a camera file, got {type(camera).__name__}")


def _device(device: str | int | None) -> str:
    if device is None:
        return ""
    if isinstance(device, int):
        if device < 0:
            raise ValueError(f"device: index {device} is negative")
        return str(device)
    return str(device)

