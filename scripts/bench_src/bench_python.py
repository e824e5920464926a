"""scripts/bench-python's body: the same primary rays cast by vkpick.Scene.cast_rays, Open3D's
RaycastingScene.cast_rays and trimesh's embreex intersector (intersects_first), interleaved
in one process, each timed --repeats times after one warm-up; medians, Mrays/s and the
ratio to Open3D, plus how often the three agree on the triangle (pixels where all hit
something or all miss; ties and edges may differ).

Each mesh is framed close (its bounding sphere filling the frame) from the front, at
--width x --height (default 1920x1080: about 2M rays)."""
import argparse
import json
import os
import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests/e2e"))
import float64_oracle  # noqa: E402  (its OBJ reader: the triangles in vkpick's order)

import vkpick  # noqa: E402

MESHES = ["stanford-bunny.obj", "armadillo-50k.obj", "teapot.obj", "CornellBox-Original.obj"]


def camera_for(tris, width, height):
    pts = tris.reshape(-1, 3)
    lo, hi = pts.min(0), pts.max(0)
    c, r = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    fovy = 40.0
    dist = r / np.sin(np.radians(fovy) / 2) * 0.8  # a little inside: the mesh fills the frame
    return vkpick.Camera(eye=c + [0, 0, dist], at=c, width=width, height=height, fovy_deg=fovy,
                         near=dist * 1e-3, far=dist * 10)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default=os.environ.get("VKPICK_SHARED_MESHES",
                    str(pathlib.Path(__file__).resolve().parents[3] / "shared/meshes")))
    ap.add_argument("--only", help="comma-separated mesh file names (default: %s)" % ",".join(MESHES))
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default="bench-python.json")
    args = ap.parse_args()

    import open3d as o3d
    import trimesh

    names = args.only.split(",") if args.only else MESHES
    rows = []
    for name in names:
        path = pathlib.Path(args.meshes) / name
        if not path.is_file():
            print(f"bench-python: {path} is not there, skipped", file=sys.stderr)
            continue
        tris = float64_oracle.read_obj(path).astype(np.float32)
        verts = tris.reshape(-1, 3)
        faces = np.arange(len(verts), dtype=np.uint32).reshape(-1, 3)
        cam = camera_for(tris.astype(np.float64), args.width, args.height)
        rays = cam.rays(0.0).reshape(-1, 6)

        vk = vkpick.Scene(path)
        o3d_scene = o3d.t.geometry.RaycastingScene()
        o3d_scene.add_triangles(o3d.core.Tensor(verts), o3d.core.Tensor(faces))
        o3d_rays = o3d.core.Tensor(rays)
        tm = trimesh.Trimesh(vertices=verts, faces=faces, process=False)
        intersector = trimesh.ray.ray_pyembree.RayMeshIntersector(tm)

        results = {}
        contenders = {
            "vkpick": lambda: results.__setitem__("vkpick", vk.cast_rays(rays)["primitive_ids"]),
            "open3d": lambda: results.__setitem__(
                "open3d", o3d_scene.cast_rays(o3d_rays)["primitive_ids"].numpy()),
            "embreex": lambda: results.__setitem__(
                "embreex", intersector.intersects_first(rays[:, :3], rays[:, 3:])),
        }
        times = {k: [] for k in contenders}
        for k, fn in contenders.items():
            fn()  # warm-up
        for _ in range(args.repeats):  # interleaved: the machine's noise hits all alike
            for k, fn in contenders.items():
                t0 = time.perf_counter()
                fn()
                times[k].append(time.perf_counter() - t0)
        ids = {k: np.where(v.astype(np.int64) >= 4294967295, -1, v.astype(np.int64))
               for k, v in results.items()}
        ids["embreex"] = results["embreex"].astype(np.int64)  # -1 on a miss already
        n = len(rays)
        med = {k: statistics.median(v) for k, v in times.items()}
        row = {
            "mesh": name, "triangles": len(faces), "rays": n,
            "hit_fraction": float((ids["vkpick"] >= 0).mean()),
            "median_s": med,
            "mrays_per_s": {k: n / v / 1e6 for k, v in med.items()},
            "vkpick_over_open3d": med["open3d"] / med["vkpick"],
            "vkpick_over_embreex": med["embreex"] / med["vkpick"],
            "same_triangle": {k: float((ids[k] == ids["vkpick"]).mean()) for k in ("open3d", "embreex")},
            "device": vk.device, "repeats": args.repeats,
        }
        rows.append(row)
        print(f"{name}: {n} rays, {row['hit_fraction']:.0%} hit; Mrays/s vkpick "
              f"{row['mrays_per_s']['vkpick']:.2f}, Open3D {row['mrays_per_s']['open3d']:.2f}, "
              f"embreex {row['mrays_per_s']['embreex']:.2f}; vkpick/Open3D "
              f"{row['vkpick_over_open3d']:.2f}x; same triangle as Open3D "
              f"{row['same_triangle']['open3d']:.4%}, as embreex {row['same_triangle']['embreex']:.4%}",
              flush=True)

    print("\n| mesh | rays | hit | vkpick Mrays/s | Open3D Mrays/s | embreex Mrays/s | vkpick / Open3D | vkpick / embreex |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        m = r["mrays_per_s"]
        print(f"| {r['mesh']} | {r['rays']} | {r['hit_fraction']:.0%} | {m['vkpick']:.2f} | {m['open3d']:.2f} "
              f"| {m['embreex']:.2f} | {r['vkpick_over_open3d']:.2f}x | {r['vkpick_over_embreex']:.2f}x |")
    with open(args.json, "w") as f:
        json.dump({"rows": rows, "open3d": o3d.__version__, "trimesh": trimesh.__version__}, f, indent=1)


if __name__ == "__main__":
    main()
