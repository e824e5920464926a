"""`vkpick serve`'s queries beyond the nearest hit: pick and cast with "hits": K | "all" and
"query": "any", over stdio and HTTP, against hand-computed nested cubes and against the CPU
reference (`--backend cpu --accel brute`); mixed batches; the errors and the --max-rays
bound on hit slots; and select-through."""
import json
import random

import pytest

from conftest import STATIC_CAMERA
from serve_support import HttpServer, StdioServer

ROOM_PIXELS = [[x, y] for x in range(5, 640, 53) for y in range(9, 480, 61)]
CPU = ["--backend", "cpu", "--accel", "brute"]


def cube(name, c, h):
    """An axis-aligned cube of centre c and half-size h: 8 vertices, 6 quads (12 triangles)."""
    lines = [f"o {name}"]
    for z in (-1, 1):
        for y in (-1, 1):
            for x in (-1, 1):
                lines.append(f"v {c[0] + x * h} {c[1] + y * h} {c[2] + z * h}")
    return lines


def nested_cubes_obj():
    # Outer: [-2, 2]^2 x [-12, -8]; inner: [-1, 1]^2 x [-11, -9]. Vertex numbers 1..8 and
    # 9..16; the faces' winding does not matter (the triangle test is two-sided).
    out = cube("outer", (0, 0, -10), 2)
    faces = [(1, 2, 4, 3), (5, 6, 8, 7), (1, 2, 6, 5), (3, 4, 8, 7), (1, 3, 7, 5), (2, 4, 8, 6)]
    out += [f"f {a} {b} {c} {d}" for a, b, c, d in faces]
    out += cube("inner", (0, 0, -10), 1)
    out += [f"f {a + 8} {b + 8} {c + 8} {d + 8}" for a, b, c, d in faces]
    return "\n".join(out) + "\n"


@pytest.fixture
def cubes(write):
    return write("cubes.obj", nested_cubes_obj()), write("cam.json", STATIC_CAMERA)


# Along -z from (0.3, 0.2, 0), off every edge and diagonal: the outer cube's front face at
# t = 8, the inner's at 9 and 11, the outer's back face at 12 (a unit direction).
RAY = [0.3, 0.2, 0, 0, 0, -1]


def lists(answer):
    return [[(h["t"], h["object"]["name"]) for h in r["hits"]] for r in answer["hits"]]


def test_cast_hits_hand_computed(cubes):
    mesh, cam = cubes
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        r = s.request({"id": 1, "op": "cast", "hits": 3, "rays": [RAY]})
        assert lists(r) == [[(8.0, "outer"), (9.0, "inner"), (11.0, "inner")]]
        one = r["hits"][0]
        assert "truncated" not in one and all(h["shared"] is False for h in one["hits"])
        # The nearest hit's fields stay, and equal the nearest cast's.
        nearest = s.request({"id": 2, "op": "cast", "rays": [RAY]})["hits"][0]
        assert {k: v for k, v in one.items() if k != "hits"} == nearest
        assert one["hits"][0] == {**{k: nearest[k] for k in ("triangle", "object", "t", "point",
                                                              "barycentric", "normal")},
                                  "shared": False}

        r = s.request({"op": "cast", "hits": "all", "rays": [RAY, [0.3, 0.2, 0, 0, 0, 1]]})
        assert lists(r) == [[(8.0, "outer"), (9.0, "inner"), (11.0, "inner"), (12.0, "outer")], []]
        assert [h["truncated"] for h in r["hits"]] == [False, False]
        assert r["hits"][1]["hit"] is False
        r = s.request({"op": "cast", "hits": "all", "max_hits": 2, "rays": [RAY]})
        assert lists(r) == [[(8.0, "outer"), (9.0, "inner")]] and r["hits"][0]["truncated"] is True
        r = s.request({"op": "cast", "hits": "all", "max_hits": 4, "rays": [RAY]})
        assert len(lists(r)[0]) == 4 and r["hits"][0]["truncated"] is False
        # K past the hits: the list is what there is.
        r = s.request({"op": "cast", "hits": 1024, "rays": [RAY]})
        assert len(lists(r)[0]) == 4

        # Any hit of segments: [0, 7.5] and [8.5, 8.9] are empty, [0, 8.5] and [11.5, 13] are not.
        segs = [RAY + [0, 7.5], RAY + [8.5, 8.9], RAY + [0, 8.5], RAY + [11.5, 13], RAY + [12.5, 100]]
        r = s.request({"op": "cast", "query": "any", "rays": segs})
        assert r["hits"] == [{"hit": False}, {"hit": False}, {"hit": True}, {"hit": True}, {"hit": False}]
        r = s.request({"op": "cast", "query": "nearest", "rays": [RAY]})
        assert r["hits"] == [nearest]
        # A pixel ray: the centre of the 100x100 view is off every edge of the cubes.
        r = s.request({"op": "pick", "hits": "all", "pixels": [[50, 50]]})
        rec = r["hits"][0]
        assert [h["object"]["name"] for h in rec["hits"]] == ["outer", "inner", "inner", "outer"]
        assert set(rec) >= {"pixel", "time", "ray", "hits", "truncated"}
        r = s.request({"op": "pick", "query": "any", "pixels": [[50, 50], [0, 0]]})
        assert [sorted(h) for h in r["hits"]] == [["hit", "pixel", "ray", "time"]] * 2
        assert [h["hit"] for h in r["hits"]] == [True, False]
        assert s.close() == 0


def random_rays(n, seed):
    rng = random.Random(seed)
    rays = []
    for _ in range(n):
        o = [rng.uniform(-4, 4), rng.uniform(0.2, 3), rng.uniform(-4, 4)]
        d = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)]
        # Half are segments, short enough to end in the room's air now and then.
        rays.append(o + d + ([0, rng.uniform(0.05, 3)] if rng.random() < 0.5 else []))
    return rays


QUERIES = [{"hits": 3}, {"hits": "all"}, {"hits": "all", "max_hits": 2}, {"query": "any"}, {"hits": 1}]


def test_room_equals_cpu_reference_stdio_and_http():
    rays = random_rays(300, 15)
    asked = [({"op": "pick", "time": 1.5, "pixels": ROOM_PIXELS}, q) for q in QUERIES] + \
            [({"op": "cast", "rays": rays}, q) for q in QUERIES + [{}]] + \
            [({"op": "select", "time": 1.5, "rect": [300, 190, 379, 269]}, {"through": True, "max_hits": 2})]
    with StdioServer(["--mesh", "builtin:room", *CPU]) as ref:
        expect = [ref.request({**body, **q}) for body, q in asked]
        assert ref.close() == 0
    # The lists are real: several hits per ray, some lists cut by max_hits 2, any answers
    # mixed (the room is closed: every pixel sees something, but segments may not).
    all_pick = expect[1]["hits"]
    assert max(len(h["hits"]) for h in all_pick) >= 3
    assert any(h["truncated"] for h in expect[2]["hits"])
    assert {h["hit"] for h in expect[3]["hits"]} == {True}
    assert {h["hit"] for h in expect[8]["hits"]} == {True, False}
    assert expect[11]["through"] is True and expect[11]["truncated"] > 0
    # hits 1 is the nearest cast's answer, with it in a list of one.
    assert [{k: v for k, v in h.items() if k != "hits"} for h in expect[9]["hits"]] == expect[10]["hits"]
    assert [[h["t"] for h in r["hits"]] for r in expect[9]["hits"]] == \
        [[h["t"]] if h["hit"] else [] for h in expect[10]["hits"]]
    with StdioServer(["--mesh", "builtin:room"]) as s:
        for (body, q), e in zip(asked, expect):
            assert s.request({**body, **q}) == e, q
        assert s.close() == 0
    with HttpServer(["--mesh", "builtin:room"]) as h:
        for (body, q), e in zip(asked, expect):
            path = "/v1/" + body["op"]
            status, answer, _ = h.call("POST", path, {k: v for k, v in {**body, **q}.items() if k != "op"})
            assert status == 200, answer
            assert answer == {**e, "id": None}, q
        assert h.stop() == 0


def test_mixed_batches_each_get_their_own_answer():
    """Nearest, list and any requests in flight together (pipelined over stdio): each answer
    equals the same request answered alone."""
    rays = random_rays(40, 7)
    requests = []
    for i in range(48):
        q = [{}, {"hits": 3}, {"query": "any"}, {"hits": "all", "max_hits": 5}][i % 4]
        if i % 3 == 0:
            body = {"op": "pick", "time": [0, 1.5][i % 2], "pixels": ROOM_PIXELS[i % 7::5]}
        else:
            body = {"op": "cast", "rays": rays[i % 5::3]}
        requests.append({"id": i, **body, **q})
    with StdioServer(["--mesh", "builtin:room", "--batch-window-us", "20000"]) as s:
        alone = {r["id"]: s.request(r) for r in requests}
        for r in requests:
            s.send(r)
        together = [s.receive() for _ in requests]
        info = s.request({"op": "info"})
        assert s.close() == 0
    assert sorted(a["id"] for a in together) == list(range(len(requests)))
    for a in together:
        assert a == alone[a["id"]], requests[a["id"]]
    # They did travel together.
    assert info["counters"]["largest_batch"] > 4


@pytest.mark.parametrize("extra, code, words", [
    ({"hits": 0}, "bad_request", "hits is 0; give a count of 1 to 1024"),
    ({"hits": 1025}, "bad_request", "hits is 1025"),
    ({"hits": -3}, "bad_request", "hits is -3"),
    ({"hits": "3"}, "bad_request", "hits must be a count or \"all\""),
    ({"hits": 2.5}, "bad_request", "hits must be an integer"),
    ({"query": "x"}, "bad_request", "query must be \"nearest\" or \"any\""),
    ({"query": 1}, "bad_request", "query must be \"nearest\" or \"any\""),
    ({"hits": 3, "query": "any"}, "bad_request", "\"hits\" and \"query\": \"any\" do not go together"),
    ({"hits": "all", "query": "any"}, "bad_request", "\"hits\" and \"query\": \"any\""),
    ({"max_hits": 3}, "bad_request", "\"max_hits\" is the cap of \"hits\": \"all\""),
    ({"hits": 4, "max_hits": 3}, "bad_request", "\"max_hits\" is the cap"),
    ({"hits": "all", "max_hits": 0}, "bad_request", "max_hits is 0; give a count of 1 to 1023"),
    ({"hits": "all", "max_hits": 1024}, "bad_request", "max_hits is 1024"),
    ({"hitz": 3}, "bad_request", "unknown key 'hitz'"),
])
def test_query_errors(extra, code, words):
    with StdioServer(["--mesh", "builtin:tri"]) as s:
        for body in ({"op": "cast", "rays": [[0, 0, 3, 0, 0, -1]]}, {"op": "pick", "pixels": [[1, 1]]}):
            r = s.request({"id": "e", **body, **extra})
            assert r["id"] == "e" and r["error"]["code"] == code, r
            assert words in r["error"]["message"], r
        # The service serves on.
        assert s.request({"op": "cast", "rays": [[0, 0, 3, 0, 0, -1]]})["hits"][0]["hit"] is True
        assert s.close() == 0


def test_hit_slots_count_against_max_rays():
    ray = [0, 0, 3, 0, 0, -1]
    with StdioServer(["--mesh", "builtin:tri", "--max-rays", "100"]) as s:
        ok = [({"hits": 10}, 10), ({"hits": "all", "max_hits": 9}, 10), ({"query": "any"}, 100), ({}, 100)]
        for q, n in ok:
            r = s.request({"op": "cast", "rays": [ray] * n, **q})
            assert len(r["hits"]) == n, r
        too = [({"hits": 11}, 10, "10 rays of 11 hit slots each"),
               ({"hits": "all", "max_hits": 10}, 10, "10 rays of 11 hit slots each"),
               ({"hits": "all"}, 2, "2 rays of 65 hit slots each"),
               ({"hits": 1024}, 1, "1 rays of 1024 hit slots each")]
        for q, n, words in too:
            r = s.request({"op": "cast", "rays": [ray] * n, **q})
            assert r["error"]["code"] == "too_large", r
            assert words in r["error"]["message"] and "the limit is 100 (--max-rays)" in r["error"]["message"], r
        r = s.request({"op": "pick", "pixels": [[1, 1]] * 20, "hits": 6})
        assert r["error"]["code"] == "too_large" and "20 pixels of 6 hit slots each" in r["error"]["message"] \
            and "are 120 hits in one request" in r["error"]["message"], r
        assert s.close() == 0


# --- select-through ---------------------------------------------------------------------

# A rectangle "front" [-1, 1] x [-0.5, 0.5] at z = -5 and a smaller one "hidden" at z = -8
# wholly behind it, seen by STATIC_CAMERA (100x100, the frustum [-1, 1] at n = 1): pixel
# (x, y)'s centre is at 5 ((x + 0.5) / 50 - 1, 1 - (y + 0.5) / 50) on the plane z = -5, in
# the front rectangle for x = 40..59, y = 45..54 (200 pixels); on z = -8 at 8 (...), in the
# hidden one for x = 44..55, y = 47..52 (72 pixels), all behind the front one. No pixel
# centre lies on an edge or on a rectangle's diagonal (the line between its two
# triangles: x + 2 y or x - 2 y would have to be 148.5 or -49.5), so each pixel's list is one
# hit per rectangle.
HIDDEN_OBJ = """o front
v -1 -0.5 -5
v 1 -0.5 -5
v 1 0.5 -5
v -1 0.5 -5
f 1 2 3 4
o hidden
v -1 -0.5 -8
v 1 -0.5 -8
v 1 0.5 -8
v -1 0.5 -8
f 5 6 7 8
"""


def objects(selection):
    return {o["name"]: o["pixels"] for o in selection["objects"]}


def through_of_lists(records, triangle_object, names):
    """select-through's answer from per-pixel lists: each triangle and object once a pixel."""
    by_triangle, by_object, background = {}, {}, 0
    for rec in records:
        tris = {h["triangle"] for h in rec["hits"]}
        assert len(tris) == len(rec["hits"])  # a ray meets a triangle once
        background += not tris
        for t in tris:
            by_triangle[t] = by_triangle.get(t, 0) + 1
        for o in {h["object"]["id"] for h in rec["hits"]}:
            by_object[o] = by_object.get(o, 0) + 1
    objs = sorted(({"id": o, "name": names[o], "pixels": n} for o, n in by_object.items()),
                  key=lambda o: (-o["pixels"], o["id"]))
    tris = sorted(({"triangle": t, "object": triangle_object[t], "pixels": n} for t, n in by_triangle.items()),
                  key=lambda t: (-t["pixels"], t["triangle"]))
    return len(records), background, objs, tris


def test_select_through_finds_the_hidden_object(vk, write):
    mesh, cam = write("hidden.obj", HIDDEN_OBJ), write("cam.json", STATIC_CAMERA)
    with StdioServer(["--mesh", mesh, "--camera", cam]) as s:
        plain = s.request({"op": "select", "rect": [0, 0, 99, 99]})
        assert objects(plain) == {"front": 200} and plain["background"] == 9800
        assert "through" not in plain and "truncated" not in plain
        through = s.request({"op": "select", "rect": [0, 0, 99, 99], "through": True})
        assert objects(through) == {"front": 200, "hidden": 72}
        assert through["background"] == 9800 and through["pixels"] == 10000
        assert (through["through"], through["max_hits"], through["truncated"]) == (True, 64, 0)
        # Each rectangle is two triangles: 100 pixels each for the front one's, 36 for the
        # hidden one's (the halves below and above a diagonal, symmetric).
        assert sorted(t["pixels"] for t in through["triangles"]) == [36, 36, 100, 100]
        # max_hits 1 cuts every list of two.
        cut = s.request({"op": "select", "rect": [0, 0, 99, 99], "through": True, "max_hits": 1})
        assert objects(cut) == {"front": 200} and cut["truncated"] == 72
        r = s.request({"op": "select", "rect": [0, 0, 9, 9], "max_hits": 3})
        assert r["error"]["code"] == "bad_request" and "goes only with \"through\": true" in r["error"]["message"]
        r = s.request({"op": "select", "rect": [0, 0, 9, 9], "through": 1})
        assert r["error"]["code"] == "bad_request" and "through must be true or false" in r["error"]["message"]
        r = s.request({"op": "select", "rect": [0, 0, 9, 9], "through": True, "max_hits": 1023})
        assert "error" not in r
        r = s.request({"op": "select", "rect": [0, 0, 9, 9], "through": True, "max_hits": 1024})
        assert r["error"]["code"] == "bad_request" and "max_hits is 1024" in r["error"]["message"]
        assert s.close() == 0
    # The CLI: the same answer; without --through, today's.
    r = vk("select", "--mesh", mesh, "--camera", cam, "--rect", "0,0,99,99", "--through")
    assert r.code == 0, r.err
    assert json.loads(r.out) == {k: v for k, v in through.items() if k not in ("id", "mesh_hash")}
    r = vk("select", "--mesh", mesh, "--camera", cam, "--rect", "0,0,99,99")
    assert json.loads(r.out) == {k: v for k, v in plain.items() if k not in ("id", "mesh_hash")}
    r = vk("select", "--mesh", mesh, "--camera", cam, "--rect", "0,0,99,99", "--max-hits", "4")
    assert r.code != 0 and "--max-hits requires --through" in r.err, r.err
    r = vk("select", "--mesh", mesh, "--camera", cam, "--rect", "0,0,99,99", "--through", "--max-hits", "0")
    assert r.code != 0 and "max hits 0" in r.err, r.err


@pytest.mark.parametrize("region", [{"rect": [300, 190, 379, 269]},
                                    {"polygon": [[240, 230], [360, 215], [420, 290], [280, 320]]}])
def test_select_through_equals_per_pixel_lists_of_the_cpu_backend(region):
    """select-through on the room against the CPU reference's per-pixel lists (a pick with
    "hits": "all" of every selected pixel), aggregated here."""
    # Every pixel's list in one pick: 65 hit slots a pixel.
    with StdioServer(["--mesh", "builtin:room", *CPU, "--max-rays", "2000000"]) as ref:
        info = ref.request({"op": "info"})
        cam = info["camera"]
        if "rect" in region:
            x0, y0, x1, y1 = region["rect"]
            pixels = [[x, y] for y in range(y0, y1 + 1) for x in range(x0, x1 + 1)]
        else:
            # The pixels whose centre the polygon holds, by the even-odd rule.
            poly = region["polygon"]

            def inside(px, py):
                c = False
                for (ax, ay), (bx, by) in zip(poly, poly[1:] + poly[:1]):
                    if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
                        c = not c
                return c
            pixels = [[x, y] for y in range(cam["height"]) for x in range(cam["width"])
                      if inside(x + 0.5, y + 0.5)]
        records = ref.request({"op": "pick", "time": 2, "hits": "all", "pixels": pixels})["hits"]
        ref_through = ref.request({"op": "select", "time": 2, "through": True, **region})
        assert ref.close() == 0
    names, tri_object = {}, {}
    for rec in records:
        for h in rec["hits"]:
            names[h["object"]["id"]] = h["object"]["name"]
            tri_object[h["triangle"]] = h["object"]["id"]
    n, background, objs, tris = through_of_lists(records, tri_object, names)
    assert max(len(r["hits"]) for r in records) >= 2  # there is something behind
    with StdioServer(["--mesh", "builtin:room"]) as s:
        through = s.request({"op": "select", "time": 2, "through": True, **region})
        plain = s.request({"op": "select", "time": 2, **region})
        assert s.close() == 0
    assert through == ref_through
    assert (through["pixels"], through["background"], through["objects"], through["triangles"]) == \
        (n, background, objs, tris)
    assert through["truncated"] == sum(r["truncated"] for r in records) == 0
    # Through sees more than the nearest layer, and everything the nearest layer sees.
    seen = {o["id"]: o["pixels"] for o in plain["objects"]}
    assert all(objects(through)[o["name"]] >= o["pixels"] for o in plain["objects"])
    assert len(through["triangles"]) > len(plain["triangles"]) and len(through["objects"]) >= len(seen)
