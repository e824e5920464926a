"""The examples of docs/python.md run: the quickstart on the room and on the bunny, and the
Dask example (docs/examples/dask_frames.py) on a LocalCluster of two worker processes, which
writes the same files, byte for byte, as one `vkpick frames` run."""
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import BUNNY_CAMERA, ROOM_CAMERA, mesh_path, run_cli, write_json

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "docs/examples"


@pytest.mark.parametrize("mesh", ["room", "bunny"])
def test_quickstart_runs(tmp_path, mesh):
    args = [] if mesh == "room" else [mesh_path("stanford-bunny.obj"),
                                      write_json(tmp_path / "cam.json", BUNNY_CAMERA)]
    proc = subprocess.run([sys.executable, EXAMPLES / "quickstart.py", *args], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "of the pixels hit" in proc.stdout


def test_dask_frames_equal_one_vkpick_frames_run(tmp_path):
    cam = write_json(tmp_path / "cam.json", ROOM_CAMERA)
    run_cli("frames", "--mesh", "builtin:room", "--camera", cam, "--fps", "3", "--out",
            tmp_path / "cli", "--images", "ids", "--quiet")
    proc = subprocess.run([sys.executable, EXAMPLES / "dask_frames.py", "builtin:room", cam, "3", tmp_path / "dask",
                           "--images", "ids", "--workers", "2"],
                          capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "7 frames in" in proc.stdout
    cli = sorted(p.name for p in (tmp_path / "cli").iterdir() if p.name != "frames.json")
    dask = sorted(p.name for p in (tmp_path / "dask").iterdir())
    assert dask == cli and len(cli) == 14  # 7 frames: NPY and ids picture each
    for name in cli:
        assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
