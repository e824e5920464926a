"""vkpick from Python in a dozen lines (docs/python.md): load a mesh, cast the rays of a
camera's frame, pick two pixels, and check the rays' hits against the frame.

    python quickstart.py [MESH] [CAMERA.json]     (default: builtin:room and its camera)"""
import sys

import numpy as np

import vkpick

mesh = sys.argv[1] if len(sys.argv) > 1 else "builtin:room"
scene = vkpick.Scene(mesh)  # backend="vulkan", accel="bvh"
camera = vkpick.Camera.from_json(sys.argv[2]) if len(sys.argv) > 2 else scene.camera
print(scene, scene.info()["triangles"], "triangles")

rays = camera.rays(0.0)                 # (h, w, 6): origin, unit direction per pixel
hits = scene.cast_rays(rays)            # Open3D's names: t_hit, primitive_ids, ...
hit = hits["primitive_ids"] != vkpick.INVALID_ID
print(f"{hit.mean():.0%} of the pixels hit; nearest t {hits['t_hit'][hit].min():.3f}")

frame = scene.frame(camera, 0.0)        # what `vkpick frames` writes for this frame
assert (np.where(hit, hits["primitive_ids"].astype(np.int64), -1) == frame["prim"]).all()

w, h = camera.width, camera.height
for record in scene.pick(camera, 0.0, [(w // 2, h // 2), (0, 0)]):
    print(record["pixel"], record["hit"] and (record["triangle"], record["object"]["name"], record["t"]))
