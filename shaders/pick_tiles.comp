#version 460
// Nearest hit through screen-tile bins: the pixel rays of one bin against the triangles
// binned to it (engine/src/accel/tiles/), nearest first. The engine's bins are the 8x8
// workgroup tiles (bvh.h), so every invocation of a workgroup walks the same list in the
// same order and a SIMD batch tests one triangle at a time with no divergence until the
// rays leave the loop (the per-ray traversal of pick_bvh.comp diverges at every node).
//
// The answer is brute force's exactly: the same ray (pixel_ray), triangle test, depth clip
// and order (test_triangle in shared/cast.glsl). The bins are conservative: a tile's list
// holds every triangle the triangle test can accept for any of its pixels (the triangle's
// box grown by the BVH's margin, projected and grown by a pixel; see tiles/binning.rs),
// in ascending order of a depth key that no accepted hit of the triangle is nearer than. A
// ray leaves its list at the first entry whose key lies beyond its best hit's depth by
// more than rounding: no later triangle can be nearer or tie.
//
// Mode: MODE_FRAME only (frame pixels first .. first + count - 1; the workgroup grid starts
// at a tile row, so a workgroup's pixels are one bin). The pixel and ray buffers are
// declared because the batch layer binds them for every pipeline; pixel lists and rays are
// traversed. Queries: QUERY_NEAREST and QUERY_ANY.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require

#include "shared/types.h"
#include "shared/raytrace.h"
#include "shared/bvh.h"

layout(local_size_x = BVH_TILE, local_size_y = BVH_TILE) in;

layout(std140, set = 0, binding = BVH_BINDING_VIEW) uniform ViewBlock { View view; };
layout(set = 0, binding = BVH_BINDING_TRIANGLES) uniform utextureBuffer tris;
layout(std430, set = 0, binding = BVH_BINDING_PIXELS) readonly buffer Pixels { uvec2 pixels[]; };
layout(std430, set = 0, binding = BVH_BINDING_RAYS) readonly buffer Rays { Ray rays[]; };
layout(std430, set = 0, binding = BVH_BINDING_HITS) buffer Hits { Hit hits[]; };
layout(std430, set = 0, binding = TILE_BINDING_RANGES) readonly buffer Ranges { uvec2 ranges[]; };
layout(std430, set = 0, binding = TILE_BINDING_ENTRIES) readonly buffer Entries { uvec2 entries[]; };
layout(push_constant) uniform Push { BvhDispatch pc; };

Hit best;
uint list_base;
uint list_n;
float cull_t;
uint spent;

#include "shared/cast.glsl"

// Triangle j of the leaf-ordered triangle buffer (the BVH's), with its original index.
bool load_triangle(uint j, out vec3 p0, out vec3 p1, out vec3 p2, out int prim) {
  uint base = j * BVH_TRI_TEXELS;
  uvec4 t0 = texelFetch(tris, int(base));
  uvec4 t1 = texelFetch(tris, int(base + 1u));
  uvec4 t2 = texelFetch(tris, int(base + 2u));
  p0 = uintBitsToFloat(t0.xyz);
  p1 = uintBitsToFloat(t1.xyz);
  p2 = uintBitsToFloat(t2.xyz);
  prim = int(t0.w);
  return true;
}

void main() {
  // MODE_FRAME, in the same 4x2 blocks per SIMD batch as pick_bvh.comp's frames.
  uint li = gl_LocalInvocationIndex;
  uvec2 lq = uvec2((li & 3u) | ((li >> 3u) & 1u) << 2u, ((li >> 2u) & 1u) | (li >> 4u) << 1u);
  uvec2 q = gl_WorkGroupID.xy * BVH_TILE + lq;
  uvec2 p = uvec2(q.x, pc.first_row + q.y);
  if (p.x >= view.size.x) return;
  uint k = p.y * view.size.x + p.x;
  if (k < pc.first || k - pc.first >= pc.count) return;
  uint i = k - pc.first;

  vec3 o;
  vec3 d;
  float depth_scale;
  float lo;
  float hi;
  cast_ray(i, p, o, d, depth_scale, lo, hi);
  best = miss_hit();
  cull_t = best.t;
  spent = 0u;
  list_base = i;
  list_n = 0u;

  uvec2 range = ranges[(p.y >> pc.bin_shift_y) * pc.tiles_x + (p.x >> pc.bin_shift_x)];
  if (range.y == TILE_OVERFLOW) {
    hits[i].prim = HIT_RETRY;
    return;
  }
  for (uint e = range.x; e < range.x + range.y; ++e) {
    uvec2 entry = entries[e];
    // Sorted by key: once the best hit's depth is below this key (by more than the
    // rounding of t * depth_scale), every later triangle is farther.
    precise float best_depth = best.t * depth_scale;
    if (best_depth < uintBitsToFloat(entry.y) * (1.0 - 9.536743e-7)) break;  // 1 - 2^-20
    test_triangle(entry.x, o, d, depth_scale, lo, hi);
    if (answered()) break;
  }
  // A miss writes only prim = -1, as the traversal's (bvh.h).
  if (best.prim == -1) {
    hits[i].prim = -1;
  } else {
    hits[i] = best;
  }
}
