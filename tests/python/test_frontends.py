"""The Python front end answers as the CLI does: the same pick records, the same frame
bytes and files, the same info; and vkpick.Camera's view frame and rays against float64 math
written from docs/conventions.md (tests/e2e/float64_oracle.py)."""
import json

import numpy as np
import pytest

import float64_oracle as oracle
import vkpick
from conftest import BUNNY_CAMERA, ROOM_CAMERA, mesh_path, run_cli, write_json


def npy_bytes(path):
    return path.read_bytes()


def test_pick_records_are_the_clis(tmp_path):
    cam_file = write_json(tmp_path / "cam.json", ROOM_CAMERA)
    pixels = [(0, 0), (47, 31), (95, 63), (10, 50)]
    out, _ = run_cli("pick", "--mesh", "builtin:room", "--camera", cam_file, "--time", "0.75",
                     *[a for p in pixels for a in ("--pixel", f"{p[0]},{p[1]}")])
    want = [json.loads(line) for line in out.splitlines()]
    got = vkpick.Scene("builtin:room").pick(vkpick.Camera(**ROOM_CAMERA), 0.75, pixels)
    assert got == want
    assert sum(r["hit"] for r in got) >= 3


def test_pick_errors_use_the_clis_words():
    scene = vkpick.Scene("builtin:room")
    cam = vkpick.Camera(**ROOM_CAMERA)
    with pytest.raises(ValueError, match=r"pixel \(96, 0\) is outside the 96x64 viewport"):
        scene.pick(cam, 0.0, [(1, 1), (96, 0)])
    with pytest.raises(ValueError, match="time"):
        scene.pick(cam, 2.5, [(1, 1)])
    with pytest.raises(ValueError, match="pixels: entry 0"):
        scene.pick(cam, 0.0, [(-1, 0)])


def test_select_is_the_clis(tmp_path):
    cam_file = write_json(tmp_path / "cam.json", ROOM_CAMERA)
    scene = vkpick.Scene("builtin:room")
    cam = vkpick.Camera(**ROOM_CAMERA)
    polygon = [(2.5, 3.5), (80, 2), (90.5, 50.5), (30.5, 20.5), (12, 60.5)]
    for args, kwargs in [
        (["--rect", "10,5,70,50"], {"rect": (10, 5, 70, 50)}),
        (["--rect", "-5,-5,200,200"], {"rect": np.array([-5, -5, 200, 200])}),
        (["--polygon", " ".join(f"{x},{y}" for x, y in polygon)], {"polygon": polygon}),
    ]:
        out, _ = run_cli("select", "--mesh", "builtin:room", "--camera", cam_file, "--time", "0.75", *args)
        want = json.loads(out)
        got = scene.select(camera=cam, time=0.75, **kwargs)
        assert got == want, args
        assert len(got["objects"]) >= 2 and got["pixels"] > got["background"]
    # Without camera: the scene's own, as the CLI without --camera.
    out, _ = run_cli("select", "--mesh", "builtin:room", "--rect", "100,100,300,200")
    assert scene.select(rect=[100, 100, 300, 200]) == json.loads(out)


def test_select_errors_use_the_clis_words():
    scene = vkpick.Scene("builtin:room")
    cam = vkpick.Camera(**ROOM_CAMERA)
    with pytest.raises(ValueError, match="exactly one of rect and polygon"):
        scene.select(camera=cam)
    with pytest.raises(ValueError, match="exactly one of rect and polygon"):
        scene.select(camera=cam, rect=(0, 0, 1, 1), polygon=[(0, 0), (1, 0), (0, 1)])
    with pytest.raises(ValueError, match=r"rect \(5, 0, 3, 3\): x0 5 > x1 3"):
        scene.select(camera=cam, rect=(5, 0, 3, 3))
    with pytest.raises(ValueError, match=r"rect \(96, 0, 99, 3\) is outside the 96x64 viewport"):
        scene.select(camera=cam, rect=(96, 0, 99, 3))
    with pytest.raises(ValueError, match="polygon has 2 vertices"):
        scene.select(camera=cam, polygon=[(0, 0), (4, 0)])
    with pytest.raises(ValueError, match="not finite"):
        scene.select(camera=cam, polygon=[(0, 0), (4, 0), (0, np.inf)])
    with pytest.raises(ValueError, match="time"):
        scene.select(camera=cam, time=2.5, rect=(0, 0, 1, 1))


@pytest.mark.parametrize("backend, accel", [("vulkan", "bvh"), ("vulkan", "brute"), ("cpu", "bvh")])
def test_frame_and_render_frames_are_the_bytes_of_vkpick_frames(tmp_path, backend, accel):
    cam_file = write_json(tmp_path / "cam.json", ROOM_CAMERA)
    cli_out = tmp_path / "cli"
    run_cli("frames", "--mesh", "builtin:room", "--camera", cam_file, "--fps", "2", "--out", cli_out,
            "--images", "ids,depth", "--backend", backend, "--accel", accel, "--quiet")
    scene = vkpick.Scene("builtin:room", backend=backend, accel=accel)
    cam = vkpick.Camera.from_json(cam_file)
    times = cam.frame_times(2)
    manifest = json.loads((cli_out / "frames.json").read_text())
    assert [f["tau"] for f in manifest["frames"]] == times.tolist() == [0.0, 0.5, 1.0, 1.5, 2.0]
    for k, t in enumerate(times):
        frame = scene.frame(cam, t)
        assert frame.dtype == vkpick.HIT_DTYPE and frame.shape == (64, 96)
        raw = npy_bytes(cli_out / f"frame_{k:05d}.npy")
        assert frame.tobytes() == raw[-frame.nbytes:]
        np.testing.assert_array_equal(np.load(cli_out / f"frame_{k:05d}.npy"), frame)
    py_out = tmp_path / "py"
    py_out.mkdir()
    names = scene.render_frames(cam, py_out, fps=2, frames=[3, 1], images="ids,depth")
    assert names == [[f"frame_{k:05d}.ids.png", f"frame_{k:05d}.depth.png", f"frame_{k:05d}.npy"]
                     for k in (3, 1)]
    assert sorted(p.name for p in py_out.iterdir()) == sorted(n for f in names for n in f)
    for f in names:
        for name in f:
            assert (py_out / name).read_bytes() == (cli_out / name).read_bytes(), name


def test_without_fps_frames_are_vkpick_frames_at_its_default(tmp_path):
    """30 frames per second by default (docs/frames.md), as `vkpick frames` without --fps."""
    cam_file = write_json(tmp_path / "cam.json", ROOM_CAMERA)
    cli_out = tmp_path / "cli"
    run_cli("frames", "--mesh", "builtin:room", "--camera", cam_file, "--frames", "45:46", "--out", cli_out,
            "--quiet")
    cam = vkpick.Camera.from_json(cam_file)
    assert vkpick.DEFAULT_FPS == 30.0
    assert cam.frame_times().tolist() == [k / 30 for k in range(61)]  # a 2 s animation
    py_out = tmp_path / "py"
    py_out.mkdir()
    assert vkpick.Scene("builtin:room").render_frames(cam, py_out, frames=[45]) == [["frame_00045.npy"]]
    assert (py_out / "frame_00045.npy").read_bytes() == (cli_out / "frame_00045.npy").read_bytes()


def test_render_frames_refuses_frames_outside_the_animation(tmp_path):
    scene = vkpick.Scene("builtin:room")
    with pytest.raises(ValueError, match="frame 5 is outside the animation's 5 frames"):
        scene.render_frames(vkpick.Camera(**ROOM_CAMERA), tmp_path, fps=2, frames=[5])
    with pytest.raises(ValueError, match="not a folder"):
        scene.render_frames(vkpick.Camera(**ROOM_CAMERA), tmp_path / "nope", fps=2)


def test_info_is_the_clis():
    out, _ = run_cli("info", "--mesh", "builtin:spheres?n=3")
    assert vkpick.Scene("builtin:spheres?n=3").info() == json.loads(out)
    bunny = mesh_path("stanford-bunny.obj")
    out, _ = run_cli("info", "--mesh", bunny)
    scene = vkpick.Scene(bunny)
    assert scene.info() == json.loads(out)


def test_a_mesh_file_has_the_clis_default_camera(tmp_path):
    bunny = mesh_path("stanford-bunny.obj")
    scene = vkpick.Scene(bunny)
    cam_out, _ = run_cli("info", "--mesh", bunny, "--format", "camera")
    assert scene.camera.to_dict() == json.loads(cam_out)
    out, err = run_cli("pick", "--mesh", bunny, "--pixel", "320,240", "--pixel", "10,10")
    assert "default camera" in err
    assert scene.pick(scene.camera, 0.0, [(320, 240), (10, 10)]) == [json.loads(x) for x in out.splitlines()]


def test_the_rays_of_a_frame_cast_give_the_frame():
    """Done means: cast the rays of camera.rays(t) and get the triangles of `vkpick frames`."""
    path = mesh_path("stanford-bunny.obj")
    scene = vkpick.Scene(path)
    cam = vkpick.Camera(**BUNNY_CAMERA)
    frame = scene.frame(cam, 0.0)
    hits = scene.cast_rays(cam.rays(0.0))
    prim = np.where(hits["primitive_ids"] == vkpick.INVALID_ID, -1, hits["primitive_ids"].astype(np.int64))
    assert (frame["prim"] >= 0).mean() > 0.2
    np.testing.assert_array_equal(prim, frame["prim"])
    np.testing.assert_array_equal(hits["t_hit"], frame["t"])
    np.testing.assert_array_equal(hits["primitive_uvs"][..., 0], frame["a"])


CAMERAS = [
    ROOM_CAMERA,
    {"o0": [30, -5, 12], "o1": [-8, 9, 40], "a0": [1, 2, 3], "a1": [-2, 0, 1], "duration": 3,
     "up": [0.3, 0.9, -0.2], "width": 33, "height": 21, "fovy_deg": 70, "near": 0.5, "far": 90},
    {"eye": [0.1, 0.2, 5], "at": [0, 0, 0], "up": [1, 0, 0], "width": 7, "height": 11,
     "frustum": {"l": -0.2, "r": 0.6, "b": -0.5, "t": 0.1, "n": 0.3, "f": 20}},
]


@pytest.mark.parametrize("spec", CAMERAS)
def test_camera_view_and_rays_match_float64_math(spec):
    cam = vkpick.Camera(**spec)
    for tau in (0.0, 0.37 * spec.get("duration", 1), spec.get("duration", 0)):
        truth = oracle.Camera(spec, tau)
        view = cam.view(tau)
        for got, want in ((view.eye, truth.eye), (view.x, truth.x), (view.y, truth.y), (view.z, truth.z)):
            np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-5 * np.abs(truth.eye).max())
        m = np.eye(4)
        m[:3, :3] = np.stack([truth.x, truth.y, truth.z])
        m[:3, 3] = -m[:3, :3] @ truth.eye
        np.testing.assert_allclose(view.matrix, m, rtol=1e-5, atol=1e-5 * np.abs(truth.eye).max())
        rays = cam.rays(tau)
        assert rays.shape == (spec["height"], spec["width"], 6) and rays.dtype == np.float32
        orig, dirs = truth.rays()
        np.testing.assert_allclose(rays[..., :3].reshape(-1, 3), orig, rtol=1e-5,
                                   atol=1e-5 * np.abs(truth.eye).max())
        np.testing.assert_allclose(rays[..., 3:].reshape(-1, 3), dirs, atol=2e-5)


def test_camera_errors_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown|colour"):
        vkpick.Camera(eye=[0, 0, 1], at=[0, 0, 0], width=8, height=8, fovy_deg=40, near=0.1,
                      far=9, colour="red")
    cam = vkpick.Camera(eye=[0, 0, 1], at=[0, 0, 1], width=8, height=8, fovy_deg=40, near=0.1, far=9)
    with pytest.raises(ValueError, match="look-at"):
        cam.view(0)
    with pytest.raises(ValueError, match="outside"):
        vkpick.Camera(**ROOM_CAMERA).rays(3.0)
    with pytest.raises(ValueError, match="cannot read camera file"):
        vkpick.Camera.from_json(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ValueError, match="bad.json: not JSON"):
        vkpick.Camera.from_json(tmp_path / "bad.json")


def test_camera_from_json_round_trips_and_pickles(tmp_path):
    import pickle
    cam = vkpick.Camera.from_json(write_json(tmp_path / "c.json", ROOM_CAMERA))
    assert cam == vkpick.Camera.from_json(cam.to_dict()) == pickle.loads(pickle.dumps(cam))
    assert (cam.width, cam.height) == (96, 64)
    assert vkpick.Scene("builtin:room").camera.to_dict()["width"] == 640
    tri = vkpick.Scene.from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    assert tri.camera.to_dict() == tri.info()["default_camera"]
