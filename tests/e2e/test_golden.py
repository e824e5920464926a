"""Golden outputs: SHA-256 of what vkpick wrote for fixed inputs before the casting core, the
GPU interface and the request layer were redesigned (commit 9c36392). Every front end's bytes
must stay the same: pick JSON and text, cast NPY, frames NPY and PNG (and frames.json less
its timings and device), and the service's replies. A changed hash means a changed output:
if the change is meant, say why in the commit that updates the hash.

Run with VKPICK_GOLDEN_PRINT=1 to print the hashes of the binary under test."""
import hashlib
import json
import os
import re
import subprocess

import numpy as np
import pytest

from conftest import VKPICK, shared_meshes

ANIMATED = {"o0": [0, 1.2, 5], "o1": [2, 1, 4], "a0": [0, 0.8, 0], "a1": [0.2, 0.8, 0],
            "duration": 1, "up": [0, 1, 0], "width": 96, "height": 72, "fovy_deg": 55,
            "near": 0.1, "far": 100}
BUNNY_CAMERA = {"eye": [0.1, 0.15, 0.35], "at": [-0.02, 0.1, 0], "width": 120, "height": 90,
                "fovy_deg": 45, "near": 0.01, "far": 10}

GOLDEN = {
    "pick_room_default": "47badbbbca50cd8fe20f8bd027e155430350f155c27e495f21300d32d4d34328",
    "pick_room_text": "401969f79b5cb8300ba5972f2f2fcd96ba3e826d0b8e87f41940d978ee99a561",
    "pick_spheres_default": "ce731cfd15bdd89d06d6a8ce29ccaaec001888f452e79f67cc953fcbc10ad3c6",
    "pick_tri_default": "a338cbc5f1b8cd95305ea75a2cb24d843cd5d2a7be69262dd40013e404615d0c",
    "pick_room_animated_bvh": "e1a469e554a716baeb0e982747822091ae33645db992688a8d298ea64c9eed67",
    "pick_room_animated_brute": "e1a469e554a716baeb0e982747822091ae33645db992688a8d298ea64c9eed67",
    "pick_room_animated_cpu": "e1a469e554a716baeb0e982747822091ae33645db992688a8d298ea64c9eed67",
    "pick_bunny": "7d82d6b69535c1d2b35a165bcc3f1a3d15466381f9311eb1022fab07045bf21f",
    "cast_room": "c15bd8685a5f844494e72930b9c7624035aa2529bc865e6e21934898468bbc54",
    "cast_room_brute": "c15bd8685a5f844494e72930b9c7624035aa2529bc865e6e21934898468bbc54",
    "cast_bunny": "3447b3229bf70de8f82ad0ab420b224bfde8549e548b35ad00825a0bb8004bed",
    "frames_room": "db9017e551baf36db5712d1d82ecba8f231b843025557f851b4bdd6617c943ca",
    "frames_bunny_tiled": "390ed69923f045dcb4b69fb5a11df42a8875f7c98767f6cb6a527563b9f7ee7c",
    "serve_stdio": "8075760f80f925f0f22d0bc2471ceefd76c1e1bcc055ee4bb9005df5f4d22c9b",
}

SERVE_REQUESTS = [
    {"id": 1, "op": "pick", "time": 0.5, "pixels": [[320, 240], [0, 0], [639, 479]]},
    {"id": "c", "op": "cast", "rays": [{"origin": [0, 1, 4], "direction": [0, 0, -2], "tmax": 10},
                                       [0, 1, 4, 0, 0, -1], [0, 1, 4, 0, 1, 0, 0, 5]]},
    {"id": 2, "op": "pick", "pixels": [[640, 0]]},
    {"id": 3, "op": "bogus"},
    {"id": 4, "op": "pick", "pixels": [[1, 2]], "extra": 1},
    {"id": 5, "op": "camera", "camera": {"eye": [0, 1, 5], "at": [0, 0.5, 0], "width": 64,
                                         "height": 48, "fovy_deg": 60, "near": 0.1, "far": 100}},
    {"id": 6, "op": "pick", "pixels": [[32, 24], [0, 47]]},
    {"id": 7, "op": "frame", "time": 0, "path": "run/f0.npy"},
    {"id": 8, "op": "frame", "time": 0, "path": "../escape.npy"},
    {"id": 9, "op": "cast", "rays": [[0, 0, 0, 0, 0, 0]]},
]

PIXELS = ["--pixel", "320,240", "--pixel", "0,0", "--pixel", "639,479", "--pixel", "100,300"]


def sha(data):
    return hashlib.sha256(data).hexdigest()


def vkpick(*args, stdin=None):
    proc = subprocess.run([VKPICK, *map(str, args)], capture_output=True, timeout=300,
                          input=stdin, stdin=None if stdin is not None else subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr.decode()
    assert b"validation:" not in proc.stderr, proc.stderr.decode()
    return proc.stdout


def files_digest(folder):
    """One hash over every file below folder (names and bytes); frames.json less its run
    record (timings, device name), its mesh path and each frame's timings."""
    h = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        data = path.read_bytes()
        if path.name == "frames.json":
            manifest = json.loads(data)
            manifest.pop("run")
            manifest["mesh"].pop("path")  # where the checkout is, not what was written
            for frame in manifest["frames"]:
                frame.pop("ms")
                frame.pop("ms_parts")
            data = json.dumps(manifest, sort_keys=True).encode()
        h.update(str(path.relative_to(folder)).encode() + b"\0" + sha(data).encode())
    return h.hexdigest()


def bunny():
    meshes = shared_meshes()
    if meshes is None:
        pytest.skip("../shared/meshes is not beside this checkout")
    return meshes / "stanford-bunny.obj"


def rays(path, kind):
    """Fixed rays (no random generator: its stream is not promised across numpy versions)."""
    i = np.arange(997, dtype=np.float64)
    if kind == "room":
        o = np.stack([np.sin(i * 0.7) * 2, 1 + np.cos(i * 0.3), np.full_like(i, 4.0)], 1)
        d = np.stack([np.sin(i * 0.05) * 0.5, np.cos(i * 0.07) * 0.4 - 0.2, -np.ones_like(i)], 1)
    else:
        o = np.stack([np.sin(i * 0.37) * 0.3, 0.1 + np.cos(i * 0.11) * 0.05, np.full_like(i, 0.4)], 1)
        d = np.stack([np.sin(i * 0.013) * 0.3, np.cos(i * 0.029) * 0.2 - 0.1, -np.ones_like(i)], 1)
    np.save(path, np.concatenate([o, d], 1).astype("<f4"))
    return path


def produce(name, tmp_path):
    cam = tmp_path / "animated.json"
    cam.write_text(json.dumps(ANIMATED))
    bunny_cam = tmp_path / "bunny_camera.json"
    bunny_cam.write_text(json.dumps(BUNNY_CAMERA))
    picks = ["--pixel", "48,36", "--pixel", "10,60", "--pixel", "95,71"]
    if name == "pick_room_default":
        return sha(vkpick("pick", "--mesh", "builtin:room", *PIXELS))
    if name == "pick_room_text":
        return sha(vkpick("pick", "--mesh", "builtin:room", *PIXELS, "--format", "text"))
    if name == "pick_spheres_default":
        return sha(vkpick("pick", "--mesh", "builtin:spheres?n=50", *PIXELS, "--time", "0.25"))
    if name == "pick_tri_default":
        return sha(vkpick("pick", "--mesh", "builtin:tri", "--pixel", "80,60", "--pixel", "0,0",
                          "--pixel", "159,119", "--pixel", "40,30"))
    if name.startswith("pick_room_animated_"):
        how = {"bvh": [], "brute": ["--accel", "brute"], "cpu": ["--backend", "cpu"]}
        return sha(vkpick("pick", "--mesh", "builtin:room", "--camera", cam, "--time", "0.5",
                          *picks, *how[name.rsplit("_", 1)[1]]))
    if name == "pick_bunny":
        return sha(vkpick("pick", "--mesh", bunny(), "--camera", bunny_cam, "--pixel", "60,45",
                          "--pixel", "30,30", "--pixel", "100,80", "--pixel", "61,44"))
    if name.startswith("cast_"):
        mesh = bunny() if name == "cast_bunny" else "builtin:room"
        src = rays(tmp_path / "rays.npy", "bunny" if name == "cast_bunny" else "room")
        out = tmp_path / "hits.npy"
        extra = ["--accel", "brute"] if name.endswith("_brute") else []
        vkpick("cast", "--mesh", mesh, "--rays", src, "--out", out, *extra)
        return sha(out.read_bytes())
    if name == "frames_room":
        out = tmp_path / "frames"
        vkpick("frames", "--mesh", "builtin:room", "--camera", cam, "--fps", "3", "--out", out,
               "--images", "all", "--quiet")
        return files_digest(out)
    if name == "frames_bunny_tiled":
        out = tmp_path / "frames"
        vkpick("frames", "--mesh", bunny(), "--camera", bunny_cam, "--fps", "1", "--out", out,
               "--images", "all", "--quiet", "--tile-pixels", "1000")
        return files_digest(out)
    if name == "serve_stdio":
        root = tmp_path / "out_root"
        root.mkdir()
        lines = "".join(json.dumps(r) + "\n" for r in SERVE_REQUESTS) + "not json\n"
        replies = vkpick("serve", "--mesh", "builtin:room", "--out-root", root,
                         stdin=lines.encode())
        # Answers gained the hash of the mesh they were answered from (reload); it must be
        # the room's, and the rest of the bytes are those of before.
        room_hash = json.loads(vkpick("info", "--mesh", "builtin:room"))["hash"].encode()
        assert set(re.findall(rb'"mesh_hash":"([0-9a-f]{16})"', replies)) == {room_hash}, replies
        replies = re.sub(rb',"mesh_hash":"[0-9a-f]{16}"', b"", replies)
        return sha(replies + b"\0" + (root / "run/f0.npy").read_bytes())
    raise KeyError(name)


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_output_unchanged(name, tmp_path):
    digest = produce(name, tmp_path)
    if os.environ.get("VKPICK_GOLDEN_PRINT") == "1":
        print(f'\n    "{name}": "{digest}",')
    assert digest == GOLDEN[name], f"{name}: the output's bytes changed"
