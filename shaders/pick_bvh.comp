#version 460
// Nearest hit through the BVH (format in shared/bvh.h): one invocation per ray, a
// nearest-first traversal of the 4-wide tree with a short fixed stack, shrinking the
// accepted distance as hits are found (Aila and Laine 2009, "Understanding the efficiency
// of ray traversal on GPUs", for the while-while structure's cost model).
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
// format and margin in shared/bvh.h). Without INSTANCED this file compiles as before.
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

#include "shared/cast.glsl"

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
#endif

// Compare-and-swap of two (distance, child) pairs, nearer first.
void order(inout float ta, inout uint ca, inout float tb, inout uint cb) {
  if (tb < ta) {
    float t = ta;
    ta = tb;
    tb = t;
    uint c = ca;
    ca = cb;
    cb = c;
  }
}

#ifndef INSTANCED
// Returns false when the traversal ran out of iterations (the ray must be cast again).
bool traverse(vec3 o, vec3 d, float depth_scale, float lo, float hi) {
  // Direction components of (nearly) zero are replaced by a tiny one of the same sign so
  // the reciprocal stays finite; over any distance inside the scene the ray moves by far
  // less than the box margin.
  float dmax = max(abs(d.x), max(abs(d.y), abs(d.z)));
  float dmin = dmax * 9.094947e-13;  // 2^-40
  vec3 dd = vec3(abs(d.x) < dmin ? (d.x < 0.0 ? -dmin : dmin) : d.x,
                 abs(d.y) < dmin ? (d.y < 0.0 ? -dmin : dmin) : d.y,
                 abs(d.z) < dmin ? (d.z < 0.0 ? -dmin : dmin) : d.z);
  vec3 inv = 1.0 / dd;
  // Per-ray box margin in world units (times each child's amplification), turned into a t
  // offset per axis: the slab planes of a box grown by g are moved by g * |inv| in t.
  float extent = max(pc.scene_extent, max(abs(o.x), max(abs(o.y), abs(o.z))));
  float delta = max(extent, 7.888609e-31) * BVH_MARGIN;  // floor 2^-100: never a denormal
  vec3 ainv = abs(inv);
  // Every plane is within extent of 0, so no slab value below overflows when this bound
  // holds; a zero direction or extreme coordinates fail it (also when NaN) and the ray is
  // cast again by brute force.
  float reach = extent * max(ainv.x, max(ainv.y, ainv.z));
  if (!(reach < 1.2676506e30)) return false;  // 2^100
  vec3 oi = o * inv;
  // Texel of the near plane per axis (lo for a positive direction, hi for a negative one).
  uint nx = dd.x >= 0.0 ? 0u : 1u;
  uint ny = dd.y >= 0.0 ? 2u : 3u;
  uint nz = dd.z >= 0.0 ? 4u : 5u;
  // The interval a hit may lie in, widened so rounding in in_range never culls a hit.
  float t_lo = lo > 0.0 ? (lo / depth_scale) * (1.0 - 9.536743e-7) : 0.0;  // 1 - 2^-20
  float t_hi = (hi / depth_scale) * (1.0 + 9.536743e-7);

  // The scene box with the root children's arithmetic: a child's box lies inside it and
  // its margin is no larger, and every operation is monotonic, so a ray that misses it
  // misses every child of the root. The margin is doubled: the added g * |inv| is at least
  // 2^8 ulps of any slab value, so the implication survives a compiler fusing multiplies and
  // adds differently here and in the node test. Most rays of a frame around one object
  // miss this box, and leave before any texel fetch.
  {
    float g = 2.0 * delta * pc.root_amp;
    vec3 lo_plane = vec3(pc.scene_lo_x, pc.scene_lo_y, pc.scene_lo_z);
    vec3 hi_plane = vec3(pc.scene_hi_x, pc.scene_hi_y, pc.scene_hi_z);
    vec3 near_plane = vec3(nx == 0u ? lo_plane.x : hi_plane.x, ny == 2u ? lo_plane.y : hi_plane.y,
                           nz == 4u ? lo_plane.z : hi_plane.z);
    vec3 far_plane = vec3(nx == 0u ? hi_plane.x : lo_plane.x, ny == 2u ? hi_plane.y : lo_plane.y,
                          nz == 4u ? hi_plane.z : lo_plane.z);
    vec3 t_near = near_plane * inv - (oi + g * ainv);
    vec3 t_far = far_plane * inv - (oi - g * ainv);
    float enter = max(max(t_near.x, t_near.y), max(t_near.z, t_lo));
    float exit = min(min(t_far.x, t_far.y), min(t_far.z, min(cull_t, t_hi)));
    if (!(enter <= exit)) return true;
  }

  uint stack_node[BVH_STACK_SIZE];
  float stack_t[BVH_STACK_SIZE];
  uint sp = 0u;
  uint cur = 0u;  // the root, an internal node
  float cur_t = 0.0;
  // The list's insertions and its final fill (QUERY_HITS) count against the same total.
  uint reserve = pc.query == QUERY_HITS ? pc.slots : 0u;
  for (uint it = 0u; it + spent + reserve < pc.max_iterations; ++it) {
    if (cur == BVH_EMPTY) {
      if (sp == 0u) return true;
      --sp;
      cur = stack_node[sp];
      cur_t = stack_t[sp];
    }
    float limit = min(cull_t, t_hi);
    if (cur_t > limit) {  // entered after a hit nearer than this box was found
      cur = BVH_EMPTY;
      continue;
    }
    if ((cur & BVH_LEAF_BIT) != 0u) {
      uint first = cur & BVH_LEAF_FIRST_MASK;
      uint count = ((cur & ~BVH_LEAF_BIT) >> BVH_LEAF_COUNT_SHIFT) + 1u;
      if (pc.query == QUERY_HITS) {
        // A loop, so the list's insertion is in the shader once (unrolled, its four copies
        // doubled llvmpipe's compile time); its iterations count against the budget.
        for (uint j = 0u; j < count; ++j) list_triangle(first + j, o, d, depth_scale, lo, hi);
        spent += count;
      } else {
        // Unrolled by hand: a loop here would count against llvmpipe's iteration limit.
        test_triangle(first, o, d, depth_scale, lo, hi);
        if (count > 1u) test_triangle(first + 1u, o, d, depth_scale, lo, hi);
        if (count > 2u) test_triangle(first + 2u, o, d, depth_scale, lo, hi);
        if (count > 3u) test_triangle(first + 3u, o, d, depth_scale, lo, hi);
        if (answered()) return true;
      }
      cur = BVH_EMPTY;
      continue;
    }
    int base = int(cur * BVH_NODE_TEXELS);
    vec4 g = delta * uintBitsToFloat(texelFetch(nodes, base + 7));
    vec4 t_near_x = uintBitsToFloat(texelFetch(nodes, base + int(nx))) * inv.x - (oi.x + g * ainv.x);
    vec4 t_far_x = uintBitsToFloat(texelFetch(nodes, base + int(nx ^ 1u))) * inv.x - (oi.x - g * ainv.x);
    vec4 t_near_y = uintBitsToFloat(texelFetch(nodes, base + int(ny))) * inv.y - (oi.y + g * ainv.y);
    vec4 t_far_y = uintBitsToFloat(texelFetch(nodes, base + int(ny ^ 1u))) * inv.y - (oi.y - g * ainv.y);
    vec4 t_near_z = uintBitsToFloat(texelFetch(nodes, base + int(nz))) * inv.z - (oi.z + g * ainv.z);
    vec4 t_far_z = uintBitsToFloat(texelFetch(nodes, base + int(nz ^ 1u))) * inv.z - (oi.z - g * ainv.z);
    vec4 t_enter = max(max(t_near_x, t_near_y), max(t_near_z, vec4(t_lo)));
    vec4 t_exit = min(min(t_far_x, t_far_y), min(t_far_z, vec4(limit)));
    bvec4 hit = lessThanEqual(t_enter, t_exit);
    uvec4 child = texelFetch(nodes, base + 6);
    const float INF = uintBitsToFloat(0x7f800000u);
    float t0 = hit.x ? t_enter.x : INF;
    float t1 = hit.y ? t_enter.y : INF;
    float t2 = hit.z ? t_enter.z : INF;
    float t3 = hit.w ? t_enter.w : INF;
    uint c0 = hit.x ? child.x : BVH_EMPTY;
    uint c1 = hit.y ? child.y : BVH_EMPTY;
    uint c2 = hit.z ? child.z : BVH_EMPTY;
    uint c3 = hit.w ? child.w : BVH_EMPTY;
    // Sorting network for four: nearest first.
    order(t0, c0, t1, c1);
    order(t2, c2, t3, c3);
    order(t0, c0, t2, c2);
    order(t1, c1, t3, c3);
    order(t1, c1, t2, c2);
    // Farther children wait on the stack, nearest on top; the nearest is visited next.
    if (c3 != BVH_EMPTY) {
      stack_node[sp] = c3;
      stack_t[sp] = t3;
      ++sp;
    }
    if (c2 != BVH_EMPTY) {
      stack_node[sp] = c2;
      stack_t[sp] = t2;
      ++sp;
    }
    if (c1 != BVH_EMPTY) {
      stack_node[sp] = c1;
      stack_t[sp] = t1;
      ++sp;
    }
    cur = c0;
    cur_t = t0;
  }
  return cur == BVH_EMPTY && sp == 0u;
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
