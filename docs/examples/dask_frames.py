"""An animation's frames rendered over a Dask `distributed` cluster (docs/python.md): one
vkpick.Scene per worker process (a worker plugin uploads the mesh once), frames mapped by
index, each frame's files written as `vkpick frames` writes them (frame_KKKKK.npy, and
pictures when asked for), so the folder holds what one `vkpick frames` run would (less the
manifest).

    python dask_frames.py MESH CAMERA.json FPS OUT [--images ids,depth] [--workers 2]
                          [--scheduler tcp://host:8786]

Without --scheduler it starts a LocalCluster of worker processes on this machine."""
import argparse
import os

from distributed import Client, LocalCluster, WorkerPlugin, get_worker

import vkpick


class ScenePlugin(WorkerPlugin):
    """Loads the scene once in each worker, when the worker starts (or joins)."""

    def __init__(self, mesh, backend="vulkan"):
        self.mesh, self.backend = mesh, backend

    def setup(self, worker):
        worker.vkpick_scene = vkpick.Scene(self.mesh, backend=self.backend)


def render_frame(k, camera, fps, out, images):
    """Frame k on this worker's scene; returns the names of the files written."""
    scene = get_worker().vkpick_scene
    (names,) = scene.render_frames(camera, out, fps=fps, frames=[k], images=images)
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh")
    ap.add_argument("camera")
    ap.add_argument("fps", type=float)
    ap.add_argument("out")
    ap.add_argument("--images", default="")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scheduler", help="address of a running scheduler (default: a LocalCluster)")
    args = ap.parse_args()

    camera = vkpick.Camera.from_json(args.camera)
    count = len(camera.frame_times(args.fps))
    os.makedirs(args.out, exist_ok=True)
    if args.scheduler:
        cluster, client = None, Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        mesh = args.mesh if args.mesh.startswith("builtin:") else os.path.abspath(args.mesh)
        client.register_plugin(ScenePlugin(mesh))
        futures = client.map(render_frame, range(count), camera=camera, fps=args.fps,
                             out=os.path.abspath(args.out), images=args.images)
        written = client.gather(futures)
        print(f"{len(written)} frames in {args.out}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


if __name__ == "__main__":
    main()
