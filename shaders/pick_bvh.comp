#version 460
// Nearest hit through the BVH (format in shared/bvh.h): one invocation per ray, a
// nearest-first traversal of the 4-wide tree with a short fixed stack, shrinking the
// accepted distance as hits are found (shared/traverse.glsl and shared/walk.glsl).
//
// The other queries (pc.query, shared/types.h) walk the same tree with the same tests:
// QUERY_HITS keeps the first pc.slots accepted hits in (t, prim) order in the ray's slots of
// the hit buffer and culls past the last of them once they are full; QUERY_ANY stops at the
// first accepted triangle.
//
// The same shader is brute force (pc.brute = 1, --accel brute and the re-cast of the rays
// the traversal gave up on): every ray against triangles tri_begin .. tri_end of the bound
// triangle window, in the chunks the engine plans for llvmpipe's loop limit.
//
// The traversal's answer is brute force's exactly: the same ray (pixel_ray), the same
// triangle test on the same float vertices (intersect_triangle), the same depth clip
// (in_range) and the same order (hit_closer: t, then the lowest original index). The BVH
// only skips triangles that cannot win, and the skip is conservative:
// - boxes are grown per ray by BVH_MARGIN * max(scene_extent, |o|) times the child's
//   amplification (see bvh.h), so a triangle the triangle test hits is never outside its
//   grown box;
// - a box is kept when its entry distance EQUALS the best t (<=), since an equal t with a
//   lower index wins the tie;
// - the accepted interval [lo, hi] is widened by 2^-20 before it is used to cull.
// The leaf order of the triangles does not matter: hit_closer compares (t, prim).
//
// Compiled a second time with INSTANCED (pick_inst.comp.spv, the pipeline of instanced
// scenes): a top-level BVH over instances, each entered in its local space (pick_inst.glsl;
// format and margin in shared/bvh.h). The flat pipeline's SPIR-V has no double arithmetic
// and no instance table: everything of the instanced variant is under INSTANCED.
#extension GL_GOOGLE_include_directive : require
// texelFetch on a texture buffer without a sampler: a uniform texel buffer descriptor.
#extension GL_EXT_samplerless_texture_functions : require
#ifdef INSTANCED
#extension GL_ARB_gpu_shader_fp64 : require
#endif

#include "shared/types.h"
#include "shared/raytrace.h"
#include "shared/bvh.h"

layout(local_size_x = BVH_TILE, local_size_y = BVH_TILE) in;

layout(std140, set = 0, binding = BVH_BINDING_VIEW) uniform ViewBlock { View view; };
layout(set = 0, binding = BVH_BINDING_NODES) uniform utextureBuffer nodes;
layout(set = 0, binding = BVH_BINDING_TRIANGLES) uniform utextureBuffer tris;
layout(std430, set = 0, binding = BVH_BINDING_PIXELS) readonly buffer Pixels { uvec2 pixels[]; };
layout(std430, set = 0, binding = BVH_BINDING_RAYS) readonly buffer Rays { Ray rays[]; };
layout(std430, set = 0, binding = BVH_BINDING_HITS) buffer Hits { Hit hits[]; };
layout(push_constant) uniform Push { BvhDispatch pc; };
#ifdef INSTANCED
layout(set = 0, binding = BVH_BINDING_INSTANCES) uniform utextureBuffer instances;
layout(set = 0, binding = BVH_BINDING_TOP) uniform utextureBuffer top;
#endif

// The answer so far of this invocation's ray (shared/cast.glsl says what each means).
Hit best;
uint list_base;
uint list_n;
float cull_t;
uint spent;
// The traversal's loop iterations, both levels of an instanced walk together (against
// pc.max_iterations, llvmpipe's limit; shared/walk.glsl).
uint steps;

#include "shared/cast.glsl"
#include "shared/traverse.glsl"

#ifdef INSTANCED
#include "pick_inst.glsl"
#else
// Triangle j of the triangle buffer (the leaf order, or the index order for brute force),
// at j - tri_base in the bound window; it carries its original index (zero-area triangles
// are left out).
bool load_triangle(uint j, out vec3 p0, out vec3 p1, out vec3 p2, out int prim) {
  uint base = (j - pc.tri_base) * BVH_TRI_TEXELS;
  uvec4 t0 = texelFetch(tris, int(base));
  uvec4 t1 = texelFetch(tris, int(base + 1u));
  uvec4 t2 = texelFetch(tris, int(base + 2u));
  p0 = uintBitsToFloat(t0.xyz);
  p1 = uintBitsToFloat(t1.xyz);
  p2 = uintBitsToFloat(t2.xyz);
  prim = int(t0.w);
  return true;
}

// The flat scene's tree is the whole node buffer, its leaves the whole triangle buffer.
bool walk_scene(SlabRay r, float delta, vec3 o, vec3 d, float depth_scale, float lo, float hi,
                float t_lo, float t_hi) {
  return walk_mesh(nodes, 0u, 0u, r, delta, o, d, depth_scale, lo, hi, t_lo, t_hi);
}
#endif

void main() {
  uint i;
  uvec2 p;
  if (pc.mode == MODE_FRAME && pc.brute == 0u) {
    // Workgroup (gx, gy) is a tile; pixels outside the frame range do nothing. Within the
    // tile, each run of 8 invocations (one SIMD batch on llvmpipe's 256-bit lanes) takes a
    // 4x2 block rather than a row of 8: squarer bundles of rays visit the same nodes.
    uint li = gl_LocalInvocationIndex;
    uvec2 lq = uvec2((li & 3u) | ((li >> 3u) & 1u) << 2u, ((li >> 2u) & 1u) | (li >> 4u) << 1u);
    uvec2 q = gl_WorkGroupID.xy * BVH_TILE + lq;
    p = uvec2(q.x, pc.first_row + q.y);
    if (p.x >= view.size.x) return;
    uint k = p.y * view.size.x + p.x;
    if (k < pc.first || k - pc.first >= pc.count) return;
    i = k - pc.first;
  } else {
    i = gl_WorkGroupID.x * (BVH_TILE * BVH_TILE) + gl_LocalInvocationIndex;
    if (i >= pc.count) return;
    if (pc.mode == MODE_PIXELS) {
      p = pixels[i];
    } else if (pc.mode == MODE_FRAME) {  // brute force: frame pixels in row-major order
      uint k = pc.first + i;
      p = uvec2(k % view.size.x, k / view.size.x);
    }
  }

  vec3 o;
  vec3 d;
  float depth_scale;
  float lo;
  float hi;
  cast_ray(i, p, o, d, depth_scale, lo, hi);

  const float INF = uintBitsToFloat(0x7f800000u);
  bool resume = pc.brute != 0u && pc.init == 0u;  // a later brute-force chunk
  best = miss_hit();
  cull_t = INF;
  spent = 0u;
  list_base = i * pc.slots;
  list_n = 0u;
  if (pc.query == QUERY_HITS) {
    if (pc.init != 0u || pc.brute == 0u) {
      // A brute-force batch starts from empty slots; the traversal fills them at the end.
      if (pc.brute != 0u) {
        for (uint j = 0u; j < pc.slots; ++j) hits[list_base + j] = best;
      }
    } else {
      // The slots hold the earlier chunks' hits, nearest first, then misses.
      while (list_n < pc.slots && hits[list_base + list_n].prim >= 0) ++list_n;
      if (list_n == pc.slots) cull_t = hits[list_base + list_n - 1u].t;
    }
  } else if (resume) {
    best = hits[i];
    cull_t = best.t;
  }
  if (pc.brute != 0u) {
    // Triangles tri_begin .. tri_end (all of them for --accel brute, the leaf order for the
    // rays the traversal gave up on; of instance pc.instance in the instanced variant).
#ifdef INSTANCED
    load_instance(pc.instance);
#endif
    brute_range(pc.tri_begin, pc.tri_end, o, d, depth_scale, lo, hi);
  } else if (!traverse(o, d, depth_scale, lo, hi)) {
    best = miss_hit();
    best.prim = HIT_RETRY;
    list_n = 0u;
    if (pc.query == QUERY_HITS) {
      hits[list_base] = best;
      return;
    }
  }
  if (pc.query == QUERY_HITS) {
    if (pc.brute == 0u) {
      for (uint j = list_n; j < pc.slots; ++j) hits[list_base + j] = miss_hit();
    }
    return;
  }
  // A miss of the traversal writes only prim = -1 (bvh.h): one store instead of four,
  // which on llvmpipe is a per-lane scatter, for what is most rays of most frames.
  if (pc.brute == 0u && best.prim == -1) {
    hits[i].prim = -1;
  } else {
    hits[i] = best;
  }
}
