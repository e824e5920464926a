"""`vkpick select` end to end: a whole-viewport rect, a small rect and a polygon against an
aggregation, written here in numpy, of the NPY frame `vkpick frames --backend cpu` writes
(object ids from `vkpick pick`), with the polygon rule of docs/conventions.md written here
too; bad input; and the service's select over stdio and HTTP against the CLI's answer."""
import json

import numpy as np
import pytest

from conftest import STATIC_CAMERA
from frames_support import ROOM_CAMERA
from serve_support import HttpServer, StdioServer

FPS = 4
K = 3  # frame 3 of the room camera: tau = 0.75
TAU = K / FPS

# Three objects at three depths in front of STATIC_CAMERA (100x100, x and y in [-5, 5] at
# z = -5), so that each hides part of another and part of the frame is background.
LAYERS_OBJ = """# layers
o wall
v -6 -6 -10
v 6 -6 -10
v 6 6 -10
v -6 6 -10
f 1 2 3 4
o panel
v -4 -3 -5
v 0.3 -3 -5
v 0.3 3 -5
v -4 3 -5
f 5 6 7 8
o wedge
v 0 0 -3
v 2 0 -3
v 0 2.2 -3
f 9 10 11
"""


@pytest.fixture
def room_cam(write):
    return write("room_cam.json", ROOM_CAMERA)


@pytest.fixture
def layers(write):
    return write("layers.obj", LAYERS_OBJ), write("cam.json", STATIC_CAMERA)


def select(vk, mesh, cam, *args, time=None):
    cmd = ["select", "--mesh", mesh, "--camera", cam, *args]
    if time is not None:
        cmd += ["--time", time]
    r = vk(*cmd)
    assert r.code == 0, r.err
    [answer] = r.json_lines()
    return answer


def frame_prims(vk, tmp_path, mesh, cam, k):
    """The prim field of frame k (at k / FPS) as `vkpick frames --backend cpu` writes it."""
    out = tmp_path / "frames"
    r = vk("frames", "--mesh", mesh, "--camera", cam, "--fps", FPS, "--out", out, "--backend", "cpu")
    assert r.code == 0, r.err
    return np.load(out / f"frame_{k:05d}.npy")["prim"]


def triangle_objects(vk, mesh, cam, time, prims):
    """{triangle: (object id, name)} for every triangle in prims, from `vkpick pick` at one
    pixel showing each."""
    pixels = {}
    for y, x in zip(*np.nonzero(prims >= 0)):
        pixels.setdefault(int(prims[y, x]), (int(x), int(y)))
    args = [a for x, y in pixels.values() for a in ("--pixel", f"{x},{y}")]
    r = vk("pick", "--mesh", mesh, "--camera", cam, "--time", time, "--backend", "cpu", *args)
    assert r.code == 0, r.err
    objects = {}
    for tri, pick in zip(pixels, r.json_lines()):
        assert pick["triangle"] == tri
        objects[tri] = (pick["object"]["id"], pick["object"]["name"])
    return objects


def aggregate(prims, mask, objects, time):
    """The answer select must give for the pixels of mask, counted here."""
    seen = prims[mask]
    tris, counts = np.unique(seen[seen >= 0], return_counts=True)
    triangles = [{"triangle": int(t), "object": objects[int(t)][0], "pixels": int(n)}
                 for t, n in zip(tris, counts)]
    triangles.sort(key=lambda e: (-e["pixels"], e["triangle"]))
    by_object = {}
    for e in triangles:
        by_object[e["object"]] = by_object.get(e["object"], 0) + e["pixels"]
    names = dict(objects.values())
    objs = [{"id": i, "name": names[i], "pixels": n} for i, n in by_object.items()]
    objs.sort(key=lambda e: (-e["pixels"], e["id"]))
    return {"time": time, "pixels": int(mask.sum()), "background": int((seen < 0).sum()),
            "objects": objs, "triangles": triangles}


def polygon_mask(polygon, w, h):
    """docs/conventions.md's rule: pixel centres inside by the even-odd crossing test."""
    py, px = np.mgrid[0:h, 0:w].astype(np.float64) + 0.5
    inside = np.zeros((h, w), dtype=bool)
    for i in range(len(polygon)):
        (xi, yi), (xj, yj) = polygon[i], polygon[i - 1]
        crosses = (yi > py) != (yj > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = xi + (py - yi) * (xj - xi) / (yj - yi)
        inside ^= crosses & (px < x)
    return inside


def polygon_arg(polygon):
    return " ".join(f"{x},{y}" for x, y in polygon)


@pytest.fixture
def room(vk, room_cam, tmp_path):
    prims = frame_prims(vk, tmp_path, "builtin:room", room_cam, K)
    return prims, triangle_objects(vk, "builtin:room", room_cam, TAU, prims)


@pytest.fixture
def layered(vk, layers, tmp_path):
    mesh, cam = layers
    prims = frame_prims(vk, tmp_path, mesh, cam, 0)
    return prims, triangle_objects(vk, mesh, cam, 0, prims)


def test_whole_viewport_rect_equals_the_frame_room(vk, room_cam, room):
    prims, objects = room
    h, w = prims.shape
    want = aggregate(prims, np.ones((h, w), dtype=bool), objects, TAU)
    assert len(want["objects"]) > 3  # (a closed room: every pixel hits; the layers have background)
    got = select(vk, "builtin:room", room_cam, "--rect", f"0,0,{w - 1},{h - 1}", time=TAU)
    assert got == want
    # A rect past the viewport on every side is clipped to it.
    assert select(vk, "builtin:room", room_cam, "--rect", "-20,-5,1000,999", time=TAU) == want


def test_whole_viewport_rect_equals_the_frame_layers(vk, layers, layered):
    mesh, cam = layers
    prims, objects = layered
    want = aggregate(prims, np.ones(prims.shape, dtype=bool), objects, 0)
    assert {o["name"] for o in want["objects"]} == {"wall", "panel", "wedge"}
    assert want["background"] > 0
    assert select(vk, mesh, cam, "--rect", "0,0,99,99") == want


def test_small_rect_counts_its_pixels(vk, room_cam, room):
    prims, objects = room
    got = select(vk, "builtin:room", room_cam, "--rect", "10,5,29,16", time=TAU)
    mask = np.zeros(prims.shape, dtype=bool)
    mask[5:17, 10:30] = True
    assert got["pixels"] == 20 * 12
    assert sum(o["pixels"] for o in got["objects"]) == got["pixels"] - got["background"]
    assert sum(t["pixels"] for t in got["triangles"]) == got["pixels"] - got["background"]
    assert got == aggregate(prims, mask, objects, TAU)
    # One pixel.
    one = select(vk, "builtin:room", room_cam, "--rect", "31,20,31,20", time=TAU)
    assert one["pixels"] == 1 and one == aggregate(prims, mask_of(prims, 31, 20), objects, TAU)


def mask_of(prims, x, y):
    m = np.zeros(prims.shape, dtype=bool)
    m[y, x] = True
    return m


@pytest.mark.parametrize("polygon", [
    # Concave, with vertices on pixel centres and edges through them.
    [(2.5, 3.5), (40, 2), (60.5, 30.5), (30.5, 20.5), (12, 44.5), (2.5, 30)],
    # Self-intersecting (a bow tie): the even-odd rule leaves its middle in once.
    [(5, 5), (55, 40), (55, 5), (5, 40)],
    # Reaching outside the viewport.
    [(-10, -10), (80, 10.5), (20.25, 70)],
])
def test_polygon_follows_the_even_odd_rule_room(vk, room_cam, room, polygon):
    prims, objects = room
    h, w = prims.shape
    mask = polygon_mask(polygon, w, h)
    assert 0 < mask.sum() < w * h
    got = select(vk, "builtin:room", room_cam, "--polygon", polygon_arg(polygon), time=TAU)
    assert got == aggregate(prims, mask, objects, TAU)


def test_polygon_follows_the_even_odd_rule_layers(vk, layers, layered):
    mesh, cam = layers
    prims, objects = layered
    polygon = [(10, 10), (90, 20.5), (50.5, 50.5), (85, 88), (15, 80)]
    got = select(vk, mesh, cam, "--polygon", polygon_arg(polygon))
    assert got == aggregate(prims, polygon_mask(polygon, 100, 100), objects, 0)
    assert len(got["objects"]) == 3


@pytest.mark.parametrize("args, words", [
    ([], "exactly one of --rect"),
    (["--rect", "0,0,3,3", "--polygon", "0,0 4,0 0,4"], "exactly one of --rect"),
    (["--rect", "5,0,3,3"], "rect (5, 0, 3, 3): x0 5 > x1 3"),
    (["--rect", "0,4,3,3"], "rect (0, 4, 3, 3): y0 4 > y1 3"),
    (["--rect", "64,0,70,3"], "rect (64, 0, 70, 3) is outside the 64x48 viewport"),
    (["--rect", "0,0,3"], "bad --rect '0,0,3'"),
    (["--rect", "0,0,3,x"], "bad --rect '0,0,3,x'"),
    (["--polygon", "0,0 4,0"], "polygon has 2 vertices; at least 3 are needed"),
    (["--polygon", "0,0 4,0 nan,4"], "polygon vertex 2 (nan, 4) is not finite"),
    (["--polygon", "0,0 4;0 0,4"], "bad --polygon vertex '4;0'"),
    (["--polygon", "100,100 140,100 100,140"], "is outside the 64x48 viewport"),
])
def test_bad_input(vk, room_cam, args, words):
    r = vk("select", "--mesh", "builtin:room", "--camera", room_cam, *args)
    assert r.code == 2, (r.out, r.err)
    assert words in r.err, r.err
    assert r.out == ""


def test_bad_time(vk, room_cam):
    r = vk("select", "--mesh", "builtin:room", "--camera", room_cam, "--rect", "0,0,3,3", "--time", "2.5")
    assert r.code == 2 and "2.5" in r.err, r.err


def test_help(vk):
    r = vk("select", "--help")
    assert r.code == 0
    for option in ("--rect", "--polygon", "--time", "--backend", "--accel", "--device", "--camera"):
        assert option in r.out, option
    assert "select" in vk("--help").out


def test_service_select_equals_the_cli(vk, room_cam):
    rect = [10, 5, 50, 40]
    polygon = [[2.5, 3.5], [40, 2], [60.5, 30.5], [30.5, 20.5], [12, 44.5]]
    want_rect = select(vk, "builtin:room", room_cam, "--rect", ",".join(map(str, rect)), time=TAU)
    want_poly = select(vk, "builtin:room", room_cam, "--polygon", polygon_arg(polygon), time=TAU)
    want_zero = select(vk, "builtin:room", room_cam, "--rect", "0,0,63,47")
    args = ["--mesh", "builtin:room", "--camera", room_cam]
    with StdioServer(args) as s:
        r = s.request({"id": 1, "op": "select", "time": TAU, "rect": rect})
        assert r.pop("id") == 1 and len(r.pop("mesh_hash")) == 16
        assert r == want_rect
        r = s.request({"id": 2, "op": "select", "time": TAU, "polygon": polygon})
        assert r.pop("id") == 2 and r.pop("mesh_hash")
        assert r == want_poly
        r = s.request({"op": "select", "rect": [0, 0, 63, 47]})
        assert r.pop("id") is None and r.pop("mesh_hash")
        assert r == want_zero
        for bad, code in [
            ({"op": "select", "rect": rect, "polygon": polygon}, "bad_request"),
            ({"op": "select"}, "bad_request"),
            ({"op": "select", "rect": [5, 0, 3, 3]}, "bad_request"),
            ({"op": "select", "rect": [0, 0, 3]}, "bad_request"),
            ({"op": "select", "rect": [0, 0, 3, 1.5]}, "bad_request"),
            ({"op": "select", "polygon": [[0, 0], [4, 0]]}, "bad_request"),
            ({"op": "select", "polygon": [[0, 0], [4, 0], [0, "4"]]}, "bad_request"),
            ({"op": "select", "rect": [64, 0, 70, 3]}, "out_of_viewport"),
            ({"op": "select", "rect": rect, "time": 9}, "bad_request"),
            ({"op": "select", "rect": rect, "pixels": []}, "bad_request"),
        ]:
            r = s.request(bad)
            assert r["error"]["code"] == code, (bad, r)
        info = s.request({"op": "info"})
        assert info["counters"]["by_op"]["select"] >= 3
        assert s.close() == 0
    with HttpServer(args) as s:
        status, body, _ = s.call("POST", "/v1/select", {"id": "h", "time": TAU, "polygon": polygon})
        assert status == 200, body
        assert body.pop("id") == "h" and body.pop("mesh_hash")
        assert body == want_poly
        status, body, _ = s.call("POST", "/v1/select", {"op": "select", "time": TAU, "rect": rect})
        assert status == 200 and body.pop("mesh_hash") and body.pop("id") is None
        assert body == want_rect
        status, body, _ = s.call("POST", "/v1/select", {"rect": [64, 0, 70, 3]})
        assert status == 400 and body["error"]["code"] == "out_of_viewport", body
        assert "outside the 64x48 viewport" in body["error"]["message"]
        status, body, headers = s.call("GET", "/v1/select")
        assert status == 405 and headers.get("Allow") == "POST", (status, body)
        status, body, _ = s.call("POST", "/v1/select", {"op": "pick", "rect": rect})
        assert status == 400 and body["error"]["code"] == "bad_request"
        assert s.stop() == 0
