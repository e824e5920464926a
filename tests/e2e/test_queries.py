"""Queries beyond the nearest hit (docs/conventions.md, "Queries") through the command line:
`pick --hits`, `cast --hits` / `--query any`, `frames --layers`. Hand-computed nested cubes
and rays along shared edges, an even number of distinct crossings on closed meshes, the
BVH against brute force and the CPU backend, and every bad value."""
import json
import math
import pathlib
import random
import struct
from collections import Counter

import numpy as np
import pytest

from conftest import shared_meshes
from frames_support import HIT_DTYPE, ROOM_CAMERA
from npy_support import load_hits, save_f32

INF = math.inf


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def cube_faces(lo, hi):
    """The six faces of the box [lo, hi]^3 as quads (outward order), each split by OBJ's fan
    into (v0, v1, v2), (v0, v2, v3): the diagonal v0-v2 of every face passes through its
    centre."""
    def v(x, y, z):
        return (hi if x else lo, hi if y else lo, hi if z else lo)
    return [
        [v(0, 0, 0), v(0, 0, 1), v(0, 1, 1), v(0, 1, 0)],  # x = lo
        [v(1, 0, 0), v(1, 1, 0), v(1, 1, 1), v(1, 0, 1)],  # x = hi
        [v(0, 0, 0), v(1, 0, 0), v(1, 0, 1), v(0, 0, 1)],  # y = lo
        [v(0, 1, 0), v(0, 1, 1), v(1, 1, 1), v(1, 1, 0)],  # y = hi
        [v(0, 0, 0), v(0, 1, 0), v(1, 1, 0), v(1, 0, 0)],  # z = lo
        [v(0, 0, 1), v(1, 0, 1), v(1, 1, 1), v(0, 1, 1)],  # z = hi
    ]


def obj_text(objects):
    """OBJ text of [(name, quads)], each quad its own four vertices; and the triangles in
    vkpick's numbering (file order, fans) as (object name, (p0, p1, p2))."""
    lines, triangles, n = [], [], 0
    for name, quads in objects:
        lines.append(f"o {name}")
        for q in quads:
            for p in q:
                lines.append("v %r %r %r" % p)
            lines.append(f"f {n + 1} {n + 2} {n + 3} {n + 4}")
            triangles += [(name, (q[0], q[1], q[2])), (name, (q[0], q[2], q[3]))]
            n += 4
    return "\n".join(lines) + "\n", triangles


NESTED, NESTED_TRIANGLES = obj_text([("outer", cube_faces(-2.0, 2.0)), ("inner", cube_faces(-1.0, 1.0))])


def triangles_containing(triangles, x, p):
    """Indices of the triangles in the plane x = x (all of them axis-aligned) whose closed
    area holds p = (y, z), by exact 2D edge functions."""
    out = []
    for i, (_, tri) in enumerate(triangles):
        if any(v[0] != x for v in tri):
            continue
        e = []
        for j in range(3):
            (ay, az), (by, bz) = tri[j][1:], tri[(j + 1) % 3][1:]
            e.append((by - ay) * (p[1] - az) - (bz - az) * (p[0] - ay))
        if all(v >= 0 for v in e) or all(v <= 0 for v in e):
            out.append(i)
    return out


@pytest.fixture
def nested(write):
    return write("nested.obj", NESTED)


def cast(vk, mesh, rays, tmp_path, *args, name="q"):
    path = tmp_path / f"{name}_rays.npy"
    save_f32(path, rays)
    out = tmp_path / f"{name}_out.npy"
    r = vk("cast", "--mesh", mesh, "--rays", path, "--out", out, *args)
    return r, out


def load_u8(path):
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x93NUMPY\x01\x00"
    arr = np.load(path)
    assert arr.dtype == np.uint8
    return arr


# A ray along +x through both cubes, off every face diagonal: it crosses x = -2, -1, 1, 2.
THROUGH = [-5, 0.3, 0.1, 1, 0, 0]


def test_nested_cubes_hand_computed(vk, nested, tmp_path):
    r, out = cast(vk, nested, [THROUGH], tmp_path, "--hits", "all")
    assert r.code == 0, r.err
    assert "1 rays, 4 hits, 0 truncated at --max-hits 64" in r.err
    shape, hits = load_hits(out)
    assert shape == (1, 64)
    p = (f32(0.3), f32(0.1))
    want = []
    for x in (-2.0, -1.0, 1.0, 2.0):
        [tri] = triangles_containing(NESTED_TRIANGLES, x, p)
        want.append((x + 5, tri))
    assert [(h[0], h[1]) for h in hits[:4]] == want
    assert [NESTED_TRIANGLES[h[1]][0] for h in hits[:4]] == ["outer", "inner", "inner", "outer"]
    assert all(h == (INF, -1, 0, 0) for h in hits[4:])
    # K = 2: the first two of the list, in a (1, 2) array.
    r, out2 = cast(vk, nested, [THROUGH], tmp_path, "--hits", "2", name="k2")
    assert r.code == 0, r.err
    shape, hits2 = load_hits(out2)
    assert shape == (1, 2) and hits2 == hits[:2]
    # tmax cuts the list; tmin too.
    segs = [THROUGH + [0, 5.5], THROUGH + [3.5, INF], THROUGH + [0, 2.5]]
    r, out3 = cast(vk, nested, segs, tmp_path, "--hits", "4", name="seg")
    assert r.code == 0, r.err
    shape, hits3 = load_hits(out3)
    assert shape == (3, 4)
    assert hits3[0:4] == hits[:2] + [(INF, -1, 0, 0)] * 2
    assert hits3[4:8] == hits[1:4] + [(INF, -1, 0, 0)]
    assert hits3[8:12] == [(INF, -1, 0, 0)] * 4


def test_nested_cubes_any(vk, nested, tmp_path):
    rays = [THROUGH + [0, INF], [-5, 3, 0.1, 1, 0, 0, 0, INF], THROUGH + [0, 2.5],
            THROUGH + [0, 3.0], THROUGH + [6.5, INF]]
    r, out = cast(vk, nested, rays, tmp_path, "--query", "any")
    assert r.code == 0, r.err
    # The face at t = 3 counts for tmax = 3 (the interval is closed), t = 7 for tmin 6.5.
    assert load_u8(out).tolist() == [1, 0, 0, 1, 1]
    assert load_u8(out).shape == (5,)
    assert "5 rays, 3 hits (rays that hit something)" in r.err


def test_pick_lists_on_nested_cubes(vk, nested, write):
    # The centre pixel of an odd viewport looks straight down -z from z = 10.
    cam = write("cam.json", {"eye": [0.3, 0.1, 10], "at": [0.3, 0.1, 0], "width": 101, "height": 101,
                             "fovy_deg": 30, "near": 0.5, "far": 100})
    base = ["pick", "--mesh", nested, "--camera", cam, "--pixel", "50,50"]
    r = vk(*base, "--hits", "all")
    assert r.code == 0, r.err
    [p] = r.json_lines()
    assert p["hit"] is True and p["truncated"] is False
    assert [h["t"] for h in p["hits"]] == pytest.approx([8, 9, 11, 12], abs=1e-5)
    assert [h["object"]["name"] for h in p["hits"]] == ["outer", "inner", "inner", "outer"]
    assert [h["shared"] for h in p["hits"]] == [False] * 4
    assert p["hits"][0]["triangle"] == p["triangle"] and p["hits"][0]["t"] == p["t"]
    r = vk(*base, "--hits", "all", "--max-hits", "3")
    [p3] = r.json_lines()
    assert p3["truncated"] is True and p3["hits"] == p["hits"][:3]
    r = vk(*base, "--hits", "2")
    [p2] = r.json_lines()
    assert "truncated" not in p2 and p2["hits"] == p["hits"][:2]
    r = vk(*base, "--query", "any")
    assert r.code == 0, r.err
    [pa] = r.json_lines()
    assert set(pa) == {"pixel", "time", "hit", "ray"} and pa["hit"] is True
    # Text: today's line, the list's size, then one line per further hit.
    plain = vk(*base, "--format", "text").out.splitlines()
    text = vk(*base, "--format", "text", "--hits", "all").out.splitlines()
    assert len(plain) == 1 and len(text) == 4
    assert text[0] == plain[0] + "; 4 hits"
    assert text[1].startswith("  hit 1: triangle ") and "'inner'" in text[1]
    assert vk(*base, "--format", "text", "--hits", "all", "--max-hits", "2").out.splitlines()[0] == \
        plain[0] + "; 2 hits (truncated: more than --max-hits)"
    assert vk(*base, "--format", "text", "--query", "any").out == "pixel (50, 50) at time 0: hit\n"


def write_cam(tmp_path):
    """A camera on the z axis whose centre pixel (of an odd viewport) looks exactly along -z."""
    path = tmp_path / "axis_cam.json"
    path.write_text(json.dumps({"eye": [0, 0, 10], "at": [0, 0, 0], "width": 101, "height": 101,
                                "fovy_deg": 30, "near": 0.5, "far": 100}))
    return path


def test_shared_edge_and_vertex_report_every_triangle(vk, nested, tmp_path):
    # y = z = 0 is on the diagonal v0-v2 of the x faces (through their centres); a ray there
    # crosses both triangles of each of the four x faces at the same t.
    rays = [[-5, 0, 0, 1, 0, 0], [-5, 0.5, 0.5, 1, 0, 0]]
    r, out = cast(vk, nested, rays, tmp_path, "--hits", "all", "--truncated", tmp_path / "trunc.npy")
    assert r.code == 0, r.err
    shape, hits = load_hits(out)
    for row in range(2):
        mine = [h for h in hits[row * 64:(row + 1) * 64] if h[1] >= 0]
        p = (f32(rays[row][1]), f32(rays[row][2]))
        want = [(x + 5, tri) for x in (-2.0, -1.0, 1.0, 2.0)
                for tri in triangles_containing(NESTED_TRIANGLES, x, p)]
        assert len(want) == 8  # two triangles at each face
        assert [(h[0], h[1]) for h in mine] == want
    assert load_u8(tmp_path / "trunc.npy").tolist() == [0, 0]
    # The same through pick: shared marks the second triangle of each face.
    r = vk("pick", "--mesh", nested, "--camera", write_cam(tmp_path), "--pixel", "50,50", "--hits", "all")
    assert r.code == 0, r.err
    [p] = r.json_lines()
    assert [h["shared"] for h in p["hits"]] == [False, True] * 4
    ts = [h["t"] for h in p["hits"]]
    assert ts[0::2] == ts[1::2]


def distinct_t_counts(hits, n, width):
    counts = []
    for i in range(n):
        ts = {h[0] for h in hits[i * width:(i + 1) * width] if h[1] >= 0}
        counts.append(len(ts))
    return counts


def rays_from_outside(rng, centre, radius, target_half, n):
    """Rays from a sphere of `radius` around `centre` (outside every mesh within it) towards
    random points of the box centre +- target_half."""
    rays = []
    for _ in range(n):
        while True:
            u = [rng.gauss(0, 1) for _ in range(3)]
            norm = math.sqrt(sum(c * c for c in u))
            if norm > 1e-6:
                break
        o = [c + radius * x / norm for c, x in zip(centre, u)]
        t = [c + rng.uniform(-h, h) for c, h in zip(centre, target_half)]
        rays.append([f32(v) for v in o + [a - b for a, b in zip(t, o)]])
    return rays



def rays_around(info, margin, seed, count):
    """rays_from_outside on a sphere around the mesh of `info` (vkpick info's bounds): twice
    the box's half diagonal plus `margin` from its centre."""
    lo, hi = info["bounds"]["min"], info["bounds"]["max"]
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    half = [(b - a) / 2 for a, b in zip(lo, hi)]
    radius = 2 * math.sqrt(sum(h * h for h in half)) + margin
    return rays_from_outside(random.Random(seed), centre, radius, half, count)

def obj_is_closed(path):
    """Every edge of the OBJ's fan triangles (by vertex position index) is shared by exactly
    two triangles."""
    edges = Counter()
    nv = 0
    for line in open(path, errors="replace"):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            nv += 1
        elif parts[0] == "f":
            idx = [int(p.split("/")[0]) for p in parts[1:]]
            idx = [i - 1 if i > 0 else nv + i for i in idx]
            for k in range(1, len(idx) - 1):
                tri = (idx[0], idx[k], idx[k + 1])
                for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
                    edges[(min(a, b), max(a, b))] += 1
    return bool(edges) and all(c == 2 for c in edges.values())


def check_even_crossings(vk, mesh, rays, tmp_path, name):
    r, out = cast(vk, mesh, rays, tmp_path, "--hits", "all", "--max-hits", "1023", name=name)
    assert r.code == 0, r.err
    assert " 0 truncated" in r.err
    shape, hits = load_hits(out)
    counts = distinct_t_counts(hits, len(rays), shape[1])
    odd = [i for i, c in enumerate(counts) if c % 2]
    assert not odd, f"rays with an odd number of distinct crossings: {odd[:10]} {[counts[i] for i in odd[:10]]}"
    assert sum(c > 0 for c in counts) > len(rays) // 4  # most rays cross something
    return counts


def test_closed_cube_even_crossings_through_edges_and_vertices(vk, tmp_path, write):
    text, _ = obj_text([("cube", cube_faces(-1.0, 1.0))])
    cube = write("cube.obj", text)
    rays = [[-5, 0, 0, 1, 0, 0],          # face centres: the diagonals' shared edge
            [-5, -5, -5, 1, 1, 1],        # in at the corner (-1,-1,-1), out at (1,1,1)
            [-5, 0, -5, 1, 0, 1],         # in at the cube's edge x = z = -1, out at x = z = 1
            [0.25, -5, 0.25, 0, 1, 0]]    # on the diagonal of the y faces
    counts = check_even_crossings(vk, cube, rays, tmp_path, "cube")
    assert counts[:4] == [2, 2, 2, 2]
    rng = random.Random(7)
    check_even_crossings(vk, cube, rays_from_outside(rng, (0, 0, 0), 6, (1.2, 1.2, 1.2), 3000),
                         tmp_path, "cube_random")


def test_builtin_spheres_even_crossings(vk, tmp_path):
    mesh = "builtin:spheres?n=9"
    info = json.loads(vk("info", "--mesh", mesh).out)
    # Closed genus-0 spheres: V - E + F = 2 each, with E = 3F/2 when every edge has two
    # triangles.
    assert info["vertices"] - info["triangles"] / 2 == 2 * 9, info
    rays = rays_around(info, margin=1, seed=3, count=4000)
    check_even_crossings(vk, mesh, rays, tmp_path, "spheres")


def test_real_closed_mesh_even_crossings(vk, tmp_path):
    folder = shared_meshes()
    if folder is None:
        pytest.skip("no ../shared/meshes")
    path = folder / "spot_triangulated.obj"
    if not path.exists() or not obj_is_closed(path):
        pytest.skip("spot_triangulated.obj is not there or not closed")
    info = json.loads(vk("info", "--mesh", path).out)
    rays = rays_around(info, margin=0.1, seed=5, count=3000)
    check_even_crossings(vk, path, rays, tmp_path, "spot")


def same_as_cpu(vk):
    """The CPU reference gives lavapipe's bytes; another device agrees in triangle and in t
    to rounding (docs/conventions.md, "Determinism")."""
    return [line for line in vk("devices").out.splitlines() if line.startswith("*")][0].find("llvmpipe") >= 0


def check_against_cpu(bvh, cpu, exact):
    if exact:
        assert bvh == cpu
    else:
        assert [h[1] for h in bvh] == [h[1] for h in cpu]
        assert [h[0] for h in bvh] == pytest.approx([h[0] for h in cpu], rel=1e-5)


@pytest.mark.parametrize("hits", ["4", "all"])
def test_room_bvh_brute_cpu_identical(vk, tmp_path, write, hits):
    exact = same_as_cpu(vk)
    rng = random.Random(11)
    rays = [[f32(v) for v in (rng.uniform(-1, 1), rng.uniform(0.5, 2.5), rng.uniform(-1, 4),
                              rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3))] for _ in range(1500)]
    outs = {}
    for label, extra in (("bvh", []), ("brute", ["--accel", "brute"]), ("cpu", ["--backend", "cpu"])):
        r, out = cast(vk, "builtin:room", rays, tmp_path, "--hits", hits, *extra, name=label)
        assert r.code == 0, r.err
        outs[label] = out.read_bytes()
    assert outs["bvh"] == outs["brute"]
    shape, h = load_hits(tmp_path / "bvh_out.npy")
    check_against_cpu(h, load_hits(tmp_path / "cpu_out.npy")[1], exact)
    assert sum(x[1] >= 0 for x in h[1::shape[1]]) > 20  # some rays have a second hit
    # Picks and frames of the room, the same three ways.
    cam = write("room_cam.json", ROOM_CAMERA)
    pixels = [a for x, y in ((0, 0), (10, 20), (32, 24), (63, 47), (40, 5)) for a in ("--pixel", f"{x},{y}")]
    picks, layers = {}, {}
    for label, extra in (("bvh", []), ("brute", ["--accel", "brute"]), ("cpu", ["--backend", "cpu"])):
        r = vk("pick", "--mesh", "builtin:room", "--camera", cam, "--time", "0.5", "--hits", hits, *pixels, *extra)
        assert r.code == 0, r.err
        picks[label] = r.json_lines()
        if hits == "4":
            out = tmp_path / f"frames_{label}"
            r = vk("frames", "--mesh", "builtin:room", "--camera", cam, "--fps", "1", "--frames", "1:2",
                   "--layers", "4", "--out", out, "--quiet", *extra)
            assert r.code == 0, r.err
            layers[label] = np.load(out / "frame_00001.npy")
    assert picks["bvh"] == picks["brute"]
    assert sum(len(p["hits"]) for p in picks["bvh"]) > len(picks["bvh"])
    if exact:
        assert picks["bvh"] == picks["cpu"]
    else:
        assert [[h["triangle"] for h in p["hits"]] for p in picks["bvh"]] == \
            [[h["triangle"] for h in p["hits"]] for p in picks["cpu"]]
    if layers:
        assert layers["bvh"].tobytes() == layers["brute"].tobytes()
        flat = [tuple(x) for x in layers["bvh"].reshape(-1).tolist()]
        check_against_cpu(flat, [tuple(x) for x in layers["cpu"].reshape(-1).tolist()], exact)


def test_frames_layers(vk, tmp_path, write):
    cam = write("room_cam.json", ROOM_CAMERA)
    base = ["frames", "--mesh", "builtin:room", "--camera", cam, "--fps", "2", "--frames", "1:3", "--quiet"]
    r = vk(*base, "--out", tmp_path / "plain", "--images", "ids")
    assert r.code == 0, r.err
    # Small tiles: rows are split across tiles, as a large frame's are.
    r = vk(*base, "--out", tmp_path / "layers", "--layers", "3", "--images", "ids", "--tile-pixels", "500")
    assert r.code == 0, r.err
    m_plain = json.loads((tmp_path / "plain" / "frames.json").read_text())
    m = json.loads((tmp_path / "layers" / "frames.json").read_text())
    h, w = ROOM_CAMERA["height"], ROOM_CAMERA["width"]
    assert m["npy"]["shape"] == [h, w, 3] and m["layers"] == 3 and "layers" not in m_plain
    for k in (1, 2):
        plain = np.load(tmp_path / "plain" / f"frame_{k:05d}.npy")
        layered = np.load(tmp_path / "layers" / f"frame_{k:05d}.npy")
        assert layered.dtype == HIT_DTYPE and layered.shape == (h, w, 3)
        assert np.ascontiguousarray(layered[:, :, 0]).tobytes() == plain.tobytes()
        t, prim = layered["t"], layered["prim"]
        hit = prim >= 0
        # Misses only after the last hit, hits sorted by (t, prim).
        assert not (~hit[:, :, :-1] & hit[:, :, 1:]).any()
        both = hit[:, :, :-1] & hit[:, :, 1:]
        t0, t1, p0, p1 = t[:, :, :-1], t[:, :, 1:], prim[:, :, :-1], prim[:, :, 1:]
        assert ((t0 < t1) | ((t0 == t1) & (p0 < p1)))[both].all()
        assert (t[~hit] == np.inf).all()
        assert hit[:, :, 1].sum() > 0  # some pixel sees a second surface
        # The pictures come from layer 0, the manifest's hits too.
        assert (tmp_path / "layers" / f"frame_{k:05d}.ids.png").read_bytes() == \
            (tmp_path / "plain" / f"frame_{k:05d}.ids.png").read_bytes()
        entry = [e for e in m["frames"] if e["k"] == k][0]
        assert entry["hits"] == int(hit[:, :, 0].sum())
    # --layers 1 is the plain run's files exactly.
    r = vk(*base, "--out", tmp_path / "one", "--layers", "1", "--images", "ids")
    assert r.code == 0, r.err
    for k in (1, 2):
        assert (tmp_path / "one" / f"frame_{k:05d}.npy").read_bytes() == \
            (tmp_path / "plain" / f"frame_{k:05d}.npy").read_bytes()
    # --resume with another --layers is refused, leaving the files be; with the same one it
    # finishes the run.
    plain2 = (tmp_path / "plain" / "frame_00002.npy").read_bytes()
    r = vk(*base, "--out", tmp_path / "layers", "--layers", "2", "--resume")
    assert r.code == 2 and "--layers differs" in r.err, r.err
    r = vk(*base, "--out", tmp_path / "plain", "--layers", "3", "--resume")
    assert r.code == 2 and "--layers differs" in r.err, r.err
    assert (tmp_path / "plain" / "frame_00002.npy").read_bytes() == plain2
    (tmp_path / "layers" / "frame_00002.npy").unlink()
    r = vk(*base, "--out", tmp_path / "layers", "--layers", "3", "--images", "ids", "--resume")
    assert r.code == 0, r.err
    layered = np.load(tmp_path / "layers" / "frame_00002.npy")
    assert layered.shape == (h, w, 3)
    assert np.ascontiguousarray(layered[:, :, 0]).tobytes() == np.load(tmp_path / "plain" / "frame_00002.npy").tobytes()
    # merge-manifests checks the (h, w, K) files.
    r = vk("merge-manifests", "--allow-partial", "--out", tmp_path / "merged.json",
           tmp_path / "layers" / "frames.json")
    assert r.code == 0, r.err
    r = vk("merge-manifests", "--allow-partial", "--out", tmp_path / "mixed.json",
           tmp_path / "layers" / "frames.json", tmp_path / "plain" / "frames.json")
    assert r.code == 2 and "--layers differs" in r.err, r.err


@pytest.mark.parametrize("args, message", [
    (["--hits", "0"], '--hits is "0"'),
    (["--hits", "abc"], '--hits is "abc"'),
    (["--hits", "2000"], '--hits is "2000"'),
    (["--hits", "-3"], '--hits is "-3"'),
    (["--hits", ""], '--hits is ""'),
    (["--hits", "all", "--max-hits", ""], '--max-hits is ""'),
    (["--hits", "all", "--max-hits", "1024"], '--max-hits is "1024"'),
    (["--hits", "all", "--max-hits", "0"], '--max-hits is "0"'),
    (["--max-hits", "8"], "--max-hits applies to --hits all"),
    (["--hits", "4", "--max-hits", "8"], "--max-hits applies to --hits all"),
    (["--hits", "4", "--query", "any"], "--hits 4 and --query any exclude each other"),
    (["--query", "all"], "--query: all not in {nearest,any}"),
])
@pytest.mark.parametrize("command", ["pick", "cast"])
def test_bad_query_options(vk, tmp_path, args, message, command):
    if command == "pick":
        r = vk("pick", "--mesh", "builtin:tri", "--pixel", "1,1", *args)
    else:
        r, out = cast(vk, "builtin:tri", [[0, 0, 5, 0, 0, -1]], tmp_path, *args)
        assert not out.exists()
    assert r.code == 2 and message in r.err, r.err
    assert r.out == ""


def test_bad_layers_and_truncated(vk, tmp_path):
    for bad in ("0", "1025"):
        r = vk("frames", "--mesh", "builtin:tri", "--fps", "1", "--out", tmp_path / f"o{bad}", "--layers", bad)
        assert r.code == 2 and f"--layers is {bad}" in r.err, r.err
        assert not (tmp_path / f"o{bad}").exists()
    r, out = cast(vk, "builtin:tri", [[0, 0, 5, 0, 0, -1]], tmp_path, "--hits", "4",
                  "--truncated", tmp_path / "t.npy")
    assert r.code == 2 and "--truncated applies to --hits all" in r.err, r.err
