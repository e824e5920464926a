"""`vkpick frames` end to end: NPY files against `vkpick pick`, frames.json against hand
computed view frames, numpy's view of the files, shards and merge-manifests, --resume
after a killed run, PNG pictures, bad input, and a 7680x4320 frame in bounded memory."""
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import SANITIZED, SQUARE_OBJ, STATIC_CAMERA, VKPICK
from frames_support import HIT_DTYPE, ROOM_CAMERA, check_png_stream, f32, read_png, view_frame

FPS = 4  # duration 2 s: frames 0 .. 8
N_FRAMES = 9
TIMINGS = ("ms", "ms_parts")


@pytest.fixture
def room_cam(write):
    return write("room_cam.json", ROOM_CAMERA)


def frames(vk, out, *extra, cam=None, mesh="builtin:room", fps=FPS, **kw):
    args = ["frames", "--mesh", mesh, "--fps", fps, "--out", out]
    if cam:
        args += ["--camera", cam]
    return vk(*args, *extra, **kw)


def npy_files(folder):
    return {p.name: p.read_bytes() for p in sorted(pathlib.Path(folder).glob("frame_*.npy"))}


def manifest(folder):
    return json.loads((pathlib.Path(folder) / "frames.json").read_text())


def without_timings(entries):
    return [{k: v for k, v in e.items() if k not in TIMINGS} for e in entries]


def test_npy_files_match_pick(vk, room_cam, tmp_path):
    out = tmp_path / "out"
    r = frames(vk, out, cam=room_cam)
    assert r.code == 0, r.err
    assert sorted(npy_files(out)) == [f"frame_{k:05d}.npy" for k in range(N_FRAMES)]
    rng = np.random.default_rng(4)
    for k in (0, 3, 8):
        hits = np.load(out / f"frame_{k:05d}.npy")
        pixels = [(0, 0), (63, 47), (32, 24)] + [(int(x), int(y)) for x, y in
                                                 zip(rng.integers(0, 64, 13), rng.integers(0, 48, 13))]
        args = [a for x, y in pixels for a in ("--pixel", f"{x},{y}")]
        p = vk("pick", "--mesh", "builtin:room", "--camera", room_cam, "--time", k / FPS, *args)
        assert p.code == 0, p.err
        picks = p.json_lines()
        n_hits = 0
        for (x, y), pick in zip(pixels, picks):
            h = hits[y, x]
            if pick["hit"]:
                n_hits += 1
                assert h["prim"] == pick["triangle"], (k, x, y)
                assert h["t"] == np.float32(pick["t"])
                assert h["a"] == np.float32(pick["barycentric"][0])
                assert h["b"] == np.float32(pick["barycentric"][1])
            else:
                assert h["prim"] == -1 and np.isinf(h["t"]) and h["t"] > 0 and h["a"] == 0 and h["b"] == 0
        assert n_hits >= 8, "the sample should mostly see the room"


def test_manifest_matches_hand_computed_frames(vk, room_cam, tmp_path):
    out = tmp_path / "out"
    r = frames(vk, out, "--backend", "cpu", cam=room_cam)
    assert r.code == 0, r.err
    m = manifest(out)
    assert m["fps"] == FPS
    assert m["mesh"]["path"] == "builtin:room" and m["mesh"]["triangles"] > 1000
    assert len(m["mesh"]["hash"]) == 16
    assert m["camera"]["o0"] == ROOM_CAMERA["o0"] and m["camera"]["width"] == 64
    assert m["npy"]["shape"] == [48, 64]
    assert [e["k"] for e in m["frames"]] == list(range(N_FRAMES))
    c = ROOM_CAMERA
    for k in (0, 4, 8):  # first, middle, last
        e = m["frames"][k]
        tau = k / FPS
        assert e["tau"] == tau
        want = view_frame(c["o0"], c["o1"], c["a0"], c["a1"], c["duration"], tau)
        for key in ("eye", "at", "x", "y", "z"):
            assert e[key] == pytest.approx(want[key], abs=2e-6), (k, key)
        for row, want_row in zip(e["view"], want["view"]):
            assert row == pytest.approx(want_row, abs=1e-5), k
        assert e["npy"] == f"frame_{k:05d}.npy"
        hits = np.load(out / e["npy"])
        assert e["hits"] == int((hits["prim"] >= 0).sum())
        assert e["ms"] > 0 and set(e["ms_parts"]) == {"cast", "npy", "png"}
    # The endpoints are the camera file's own points.
    assert f32(m["frames"][0]["eye"]) == f32(c["o0"]) and f32(m["frames"][8]["eye"]) == f32(c["o1"])
    assert f32(m["frames"][8]["at"]) == f32(c["a1"])
    assert m["run"]["frames_rendered"] == N_FRAMES and m["run"]["rays"] == N_FRAMES * 64 * 48


def test_numpy_sees_the_documented_dtype_and_shape(vk, write, tmp_path):
    # A far plane inside the room, so each frame has misses as well as hits.
    cam = write("cam.json", dict(ROOM_CAMERA, frustum=dict(ROOM_CAMERA["frustum"], f=5.5)))
    out = tmp_path / "out"
    assert frames(vk, out, "--frames", "2:5", cam=cam).code == 0
    files = sorted(out.glob("*.npy"))
    assert [f.name for f in files] == ["frame_00002.npy", "frame_00003.npy", "frame_00004.npy"]
    for f in files:
        a = np.load(f)
        assert a.dtype == HIT_DTYPE and a.shape == (48, 64)
        miss = a["prim"] == -1
        assert miss.any() and (~miss).any()
        assert np.all(np.isposinf(a["t"][miss])) and np.all(a["a"][miss] == 0) and np.all(a["b"][miss] == 0)
        assert np.all(a["t"][~miss] > 0) and np.all(a["prim"][~miss] >= 0)
        assert np.all(a["a"][~miss] >= 0) and np.all(a["a"][~miss] + a["b"][~miss] <= 1.0001)


def test_shards_union_is_the_full_run_and_merges(vk, room_cam, tmp_path):
    full = tmp_path / "full"
    assert frames(vk, full, cam=room_cam).code == 0
    reference = npy_files(full)
    union = {}
    shards = []
    for k in range(3):
        d = tmp_path / f"shard-{k}"
        # Different tile sizes too: one row per device call in shard 1.
        extra = ["--tile-pixels", "64"] if k == 1 else []
        r = frames(vk, d, "--shard", f"{k}/3", *extra, cam=room_cam)
        assert r.code == 0, r.err
        got = npy_files(d)
        assert all(int(name[6:11]) % 3 == k for name in got)
        assert not set(got) & set(union)
        union.update(got)
        shards.append(d / "frames.json")
    assert union == reference  # byte for byte
    merged_path = tmp_path / "merged" / "frames.json"
    merged_path.parent.mkdir()
    r = vk("merge-manifests", "--out", merged_path, *shards)
    assert r.code == 0, r.err
    merged, whole = json.loads(merged_path.read_text()), manifest(full)
    for key in ("mesh", "camera", "fps", "npy"):
        assert merged[key] == whole[key]
    for e in merged["frames"]:
        assert e["npy"] == f"../shard-{e['k'] % 3}/frame_{e['k']:05d}.npy"
        assert (merged_path.parent / e["npy"]).read_bytes() == reference[pathlib.Path(e["npy"]).name]
        e["npy"] = pathlib.Path(e["npy"]).name
    assert without_timings(merged["frames"]) == without_timings(whole["frames"])


def test_merge_manifests_refuses_gaps_and_strangers(vk, room_cam, write, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert frames(vk, a, "--shard", "0/2", "--backend", "cpu", cam=room_cam).code == 0
    r = vk("merge-manifests", "--out", tmp_path / "m.json", a / "frames.json")
    assert r.code == 2 and "4 of the animation's 9 frames" in r.err and "1, 3, 5, 7" in r.err
    r = vk("merge-manifests", "--allow-partial", "--out", tmp_path / "m.json", a / "frames.json")
    assert r.code == 0, r.err
    assert [e["k"] for e in json.loads((tmp_path / "m.json").read_text())["frames"]] == [0, 2, 4, 6, 8]
    r = vk("merge-manifests", "--out", tmp_path / "m.json", a / "frames.json", a / "frames.json")
    assert r.code == 2 and "frame 0 is in both" in r.err
    other = write("other.json", dict(ROOM_CAMERA, o1=[2, 1.6, 4]))
    assert frames(vk, b, "--shard", "1/2", "--backend", "cpu", cam=other).code == 0
    r = vk("merge-manifests", "--out", tmp_path / "m.json", a / "frames.json", b / "frames.json")
    assert r.code == 2 and "another camera" in r.err
    (a / "frame_00002.npy").write_bytes(b"truncated")
    r = vk("merge-manifests", "--allow-partial", "--out", tmp_path / "m.json", a / "frames.json")
    assert r.code == 2 and "frame_00002.npy is missing or incomplete" in r.err


def long_run(out, cam):
    """A run with many frames, started in the background."""
    env = dict(os.environ)
    return subprocess.Popen([VKPICK, "frames", "--mesh", "builtin:room", "--camera", cam, "--fps", "100",
                             "--out", out, "--images", "ids"], env=env, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_frames(out, n, proc, timeout=120):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if len(list(pathlib.Path(out).glob("frame_*.npy"))) >= n:
            return
        assert proc.poll() is None, "the run ended before it could be interrupted"
        time.sleep(0.01)
    raise AssertionError("no progress")


@pytest.fixture(scope="module")
def big_cam(tmp_path_factory):
    path = tmp_path_factory.mktemp("resume") / "big_cam.json"
    path.write_text(json.dumps(dict(ROOM_CAMERA, width=48, height=32)))  # 201 frames at 100 fps
    return path


@pytest.fixture(scope="module")
def uninterrupted(big_cam):
    from conftest import run
    out = big_cam.parent / "uninterrupted"
    r = run("frames", "--mesh", "builtin:room", "--camera", big_cam, "--fps", 100, "--out", out, "--images", "ids")
    assert r.code == 0, r.err
    return out


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_resume_after_an_interrupted_run(vk, big_cam, uninterrupted, tmp_path, sig):
    out = tmp_path / "out"
    proc = long_run(out, big_cam)
    wait_for_frames(out, 10, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    done = npy_files(out)
    assert 10 <= len(done) < 201, "the run was not interrupted mid-way"
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 1, err
        name = "SIGTERM" if sig == signal.SIGTERM else "SIGINT"
        assert f"interrupted by {name}" in err and "--resume" in err
        assert not list(out.glob("*.tmp.*")), "temporary files left behind"
        # Every frame whose NPY is there is in the manifest, which is valid JSON.
        assert [e["npy"] for e in manifest(out)["frames"]] == sorted(done)
    # What is there is valid: complete NPY files, identical to an uninterrupted run's.
    reference = npy_files(uninterrupted)
    for name, data in done.items():
        assert data == reference[name], name
    r = vk("frames", "--mesh", "builtin:room", "--camera", big_cam, "--fps", 100, "--out", out,
           "--images", "ids")
    assert r.code == 2 and "--resume" in r.err  # not empty: no overwrite without --resume
    r = vk("frames", "--mesh", "builtin:room", "--camera", big_cam, "--fps", 100, "--out", out,
           "--images", "ids", "--resume")
    assert r.code == 0, r.err
    assert "already done" in r.err
    assert npy_files(out) == reference
    for name in (p.name for p in uninterrupted.glob("*.png")):
        assert (out / name).read_bytes() == (uninterrupted / name).read_bytes(), name
    assert not list(out.glob("*.tmp.*"))
    m, ref = manifest(out), manifest(uninterrupted)
    assert without_timings(m["frames"]) == without_timings(ref["frames"])
    # Frames in the manifest with a complete NPY are skipped. A graceful stop writes the
    # manifest last; SIGKILL can land between a frame's NPY and the manifest's rewrite, and
    # that one frame is then rendered again (docs/frames.md).
    if sig == signal.SIGKILL:
        assert len(done) - 1 <= m["run"]["frames_skipped"] <= len(done)
    else:
        assert m["run"]["frames_skipped"] == len(done)


def test_resume_of_another_animation_is_refused(vk, room_cam, write, tmp_path):
    out = tmp_path / "out"
    assert frames(vk, out, "--frames", "0:2", "--backend", "cpu", cam=room_cam).code == 0
    r = frames(vk, out, "--resume", "--backend", "cpu", fps=5, cam=room_cam)
    assert r.code == 2 and "another fps" in r.err
    r = frames(vk, out, "--resume", "--backend", "cpu", mesh="builtin:tri", cam=room_cam)
    assert r.code == 2 and "another mesh" in r.err


def test_png_pictures(vk, room_cam, tmp_path):
    out = tmp_path / "out"
    r = frames(vk, out, "--images", "ids,objects,depth,shaded", cam=room_cam)
    assert r.code == 0, r.err
    m = manifest(out)
    tri_colour, obj_colour = {}, {}
    mesh_objects = None
    for e in m["frames"]:
        hits = np.load(out / e["npy"])
        assert set(e["images"]) == {"ids", "objects", "depth", "shaded"}
        prim = hits["prim"]
        miss = prim < 0
        for kind, name in e["images"].items():
            assert name == f"frame_{e['k']:05d}.{kind}.png"
            w, h, depth, colour, px = read_png(out / name)
            assert (w, h) == (64, 48)
            assert (depth, colour) == ((16, 0) if kind == "depth" else (8, 2))
            if kind == "depth":
                assert np.all(px[miss] == 0) and np.all(px[~miss] > 0)
                # Nearer is brighter.
                eye_depth_order = np.argsort(hits["t"][~miss], kind="stable")
                assert px[~miss][eye_depth_order[0], 0] >= px[~miss][eye_depth_order[-1], 0]
                continue
            assert np.all(px[miss] == 0), kind
            assert np.all(px[~miss].max(axis=1) > 0), kind
            if kind == "ids":
                for p_id, c in zip(prim[~miss], px[~miss]):
                    assert tri_colour.setdefault(int(p_id), tuple(c)) == tuple(c), "colour changed"
            if kind == "objects":
                obj_colour.setdefault(e["k"], px)
    # Same triangle, same colour across frames, and different triangles mostly differ.
    assert len(tri_colour) > 20
    assert len(set(tri_colour.values())) > 0.9 * len(tri_colour)
    # Fewer colours in the object picture than in the triangle picture.
    ids_px = read_png(out / "frame_00004.ids.png")[4].reshape(-1, 3)
    obj_px = obj_colour[4].reshape(-1, 3)
    assert len({tuple(c) for c in obj_px}) < len({tuple(c) for c in ids_px})
    # Deterministic pictures: a second run writes the same bytes.
    again = tmp_path / "again"
    assert frames(vk, again, "--images", "all", "--frames", "4:5", cam=room_cam).code == 0
    for kind in ("ids", "objects", "depth", "shaded"):
        name = f"frame_00004.{kind}.png"
        assert (again / name).read_bytes() == (out / name).read_bytes()


def test_static_camera_renders_one_frame(vk, tmp_path):
    out = tmp_path / "out"
    r = vk("frames", "--mesh", "builtin:tri", "--fps", 30, "--out", out)
    assert r.code == 0, r.err
    m = manifest(out)
    assert [e["k"] for e in m["frames"]] == [0] and m["frames"][0]["tau"] == 0
    assert np.load(out / "frame_00000.npy").shape == (120, 160)


def test_progress_lines_summary_and_quiet(vk, room_cam, tmp_path):
    r = frames(vk, tmp_path / "a", "--backend", "cpu", cam=room_cam)
    assert r.code == 0
    lines = r.err.splitlines()
    assert any(l.startswith("vkpick: frame 0 done: 1/9 frames") for l in lines), r.err
    assert any("9/9 frames" in l for l in lines)
    assert "\r" not in r.err  # not a terminal: plain lines, no bar
    summary = [l for l in lines if "Mrays/s" in l]
    assert len(summary) == 1 and "9 frames of 64x48" in summary[0] and str(9 * 64 * 48) + " rays" in summary[0]
    assert any(l.startswith("vkpick: device ") and "host" in l and "png" in l for l in lines)
    r = frames(vk, tmp_path / "b", "--backend", "cpu", "--quiet", cam=room_cam)
    assert r.code == 0 and r.err == "" and r.out == ""


@pytest.mark.parametrize("args, words", [
    (["--fps", "0"], ["--fps", "greater than 0"]),
    (["--fps", "-2"], ["--fps", "greater than 0"]),
    (["--fps", "nan"], ["--fps", "finite"]),
    (["--fps", "inf"], ["--fps", "finite"]),
    (["--frames", "0:10"], ["outside the animation", "0..8"]),
    (["--frames", "9:"], ["outside the animation"]),
    (["--frames", "3:3"], ["empty"]),
    (["--frames", "3"], ["bad --frames"]),
    (["--shard", "3/3"], ["--shard", "less than N"]),
    (["--shard", "0/0"], ["--shard"]),
    (["--shard", "1"], ["--shard", "K/N"]),
    (["--shard", "-1/3"], ["--shard"]),
    (["--images", "ids,bogus"], ["--images", "bogus"]),
])
def test_bad_input(vk, room_cam, tmp_path, args, words):
    full = ["frames", "--mesh", "builtin:room", "--camera", room_cam, "--fps", "4", "--out", tmp_path / "out"]
    i = full.index("--fps")
    if args[0] == "--fps":
        del full[i:i + 2]
    r = vk(*full, *args, "--backend", "cpu")
    assert r.code == 2, (r.code, r.err)
    assert len(r.err.strip().splitlines()) == 1, r.err
    for w in words:
        assert w in r.err, (w, r.err)
    assert not (tmp_path / "out").exists(), "bad input must not create the output folder"


def test_unwritable_or_unusable_out(vk, room_cam, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = frames(vk, blocker / "out", "--backend", "cpu", cam=room_cam)
    assert r.code == 2 and "cannot create --out" in r.err, r.err
    r = frames(vk, blocker, "--backend", "cpu", cam=room_cam)
    assert r.code == 2 and "not a folder" in r.err, r.err
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    r = frames(vk, tmp_path / "full", "--backend", "cpu", cam=room_cam)
    assert r.code == 2 and "not empty" in r.err
    assert (tmp_path / "full" / "notes.txt").read_text() == "mine"


def test_degenerate_frame_is_bad_input_before_anything_is_written(vk, write, tmp_path):
    # Halfway the eye meets the look-at point.
    cam = write("cam.json", dict(ROOM_CAMERA, o0=[0, 0, 2], o1=[0, 0, -2], a0=[0, 0, -2], a1=[0, 0, 2]))
    r = frames(vk, tmp_path / "out", "--backend", "cpu", cam=cam)
    assert r.code == 2 and "tau=1" in r.err, r.err
    assert not (tmp_path / "out").exists()


# Runs argv[1:] as its only child and prints the child's peak resident set (KiB).
PEAK_RSS = """import os, sys
pid = os.fork()
if pid == 0:
    os.execv(sys.argv[1], sys.argv[1:])
_, status, usage = os.wait4(pid, 0)
print(usage.ru_maxrss)
sys.exit(os.waitstatus_to_exitcode(status))
"""


def test_8k_frame_in_bounded_memory(tmp_path, write):
    # 7680 x 4320 = 33 million rays: a whole-frame hit buffer would be 530 MB.
    mesh = write("square.obj", SQUARE_OBJ)
    cam = write("cam.json", dict(STATIC_CAMERA, width=7680, height=4320,
                                 frustum={"l": -0.32, "r": 0.32, "b": -0.18, "t": 0.18, "n": 1, "f": 100}))
    out = tmp_path / "out"
    # The bound is on the frame's buffers, not on llvmpipe compiling the shader (about
    # 70 MB, transient, once a machine): a small pick first fills this test's pipeline
    # cache, so the measured run loads the pipeline instead of compiling it.
    warm = subprocess.run([VKPICK, "pick", "--mesh", mesh, "--camera", cam, "--pixel", "0,0"],
                          capture_output=True, text=True, timeout=300)
    assert warm.returncode == 0, warm.stderr
    # The peak is measured from a small parent of its own: a child forked straight from
    # pytest starts with pytest's resident pages, which ru_maxrss would count.
    proc = subprocess.run([sys.executable, "-c", PEAK_RSS, VKPICK, "frames", "--mesh", mesh,
                           "--camera", cam, "--fps", "1", "--out", out, "--images", "ids", "--quiet"],
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=600)
    err = proc.stderr
    assert proc.returncode == 0, err
    assert "validation:" not in err
    peak_mb = int(proc.stdout.split()[-1]) / 1024
    if not SANITIZED:
        assert peak_mb < 200, f"peak RSS {peak_mb:.0f} MB"
    a = np.load(out / "frame_00000.npy", mmap_mode="r")
    assert a.dtype == HIT_DTYPE and a.shape == (4320, 7680)
    # The square spans |x|, |y| <= 1 at depth 5: x_n in [-0.2, 0.2] of [-0.32, 0.32].
    assert a[2160, 3840]["prim"] >= 0 and a[0, 0]["prim"] == -1 and a[4319, 7679]["prim"] == -1
    cols = np.nonzero(a[2160]["prim"] >= 0)[0]
    assert abs(cols[0] - 7680 * (0.12 / 0.64)) <= 1 and abs(cols[-1] + 1 - 7680 * (0.52 / 0.64)) <= 1
    assert check_png_stream(out / "frame_00000.ids.png") == (7680, 4320)


def test_progress_bar_on_a_terminal(room_cam, tmp_path):
    import pty
    master, slave = pty.openpty()
    proc = subprocess.Popen([VKPICK, "frames", "--mesh", "builtin:room", "--camera", str(room_cam), "--fps", str(FPS),
                             "--out", str(tmp_path / "out"), "--backend", "cpu"], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=60) == 0
    text = b"".join(chunks).decode()
    assert "\r[" in text and "9/9 frames" in text and "frames/s" in text and "ETA" in text, text
    assert "frame 0 done" not in text  # the bar, not the plain lines
    assert "Mrays/s" in text
