// The BVH the engine builds (engine/src/bvh/) and shaders/pick_bvh.comp traverses: the GPU
// node format, the traversal's fixed sizes and the dispatch parameters, written once for
// GLSL, C++ and C (the modes of types.h); engine/build.rs generates the engine's Rust items
// (engine/src/bvh/gpu.rs) from the C mode.
//
// A node is 4-wide with the four child boxes side by side, one coordinate plane per texel
// (RGBA32UI, float bits), so one texel fetch gives the same plane of all four children and
// the slab test runs on vec4s:
//   texel 0: lo.x of children 0..3   texel 1: hi.x
//   texel 2: lo.y                    texel 3: hi.y
//   texel 4: lo.z                    texel 5: hi.z
//   texel 6: the four child references
//   texel 7: the four children's margin amplification (float; see BVH_MARGIN)
// A child reference is BVH_EMPTY (no child; its box is empty, lo = +inf, hi = -inf), an
// internal node index, or a leaf: BVH_LEAF_BIT | (count - 1) << BVH_LEAF_COUNT_SHIFT |
// first, naming triangles first .. first + count - 1 of the leaf-ordered triangle buffer.
// A triangle is three texels: v0.xyz with the ORIGINAL triangle index in w, v1.xyz, v2.xyz;
// zero-area triangles are left out (they never hit).
#ifndef VKPICK_SHARED_BVH_H
#define VKPICK_SHARED_BVH_H

#include "types.h"

#ifdef __cplusplus
namespace vkpick::gpu {
#endif

// Descriptor bindings of the pick pipeline (set 0). A brute-force scene binds windows of
// its triangles (each at most maxTexelBufferElements texels), one set per window, and has
// no nodes: its triangle view fills the node binding too, unread.
VKP_CONST uint BVH_BINDING_VIEW = 0;       // uniform View
VKP_CONST uint BVH_BINDING_NODES = 1;      // usamplerBuffer, RGBA32UI, BVH_NODE_TEXELS per node
VKP_CONST uint BVH_BINDING_TRIANGLES = 2;  // usamplerBuffer, RGBA32UI, BVH_TRI_TEXELS per triangle
VKP_CONST uint BVH_BINDING_PIXELS = 3;     // readonly uvec2[] (MODE_PIXELS)
VKP_CONST uint BVH_BINDING_RAYS = 4;       // readonly Ray[] (MODE_RAYS)
VKP_CONST uint BVH_BINDING_HITS = 5;       // Hit[]
// The tile pipeline (pick_tiles.comp) binds the view, triangles and batch buffers at the
// same numbers, and its screen-tile bins here (no nodes).
VKP_CONST uint TILE_BINDING_RANGES = 6;    // readonly uvec2[] per tile: first entry, count
VKP_CONST uint TILE_BINDING_ENTRIES = 7;   // readonly uvec2[]: triangle, depth key (float bits)
// The instanced variant (pick_bvh.comp compiled with INSTANCED, an instanced scene's
// pipeline) binds every mesh's bottom-level nodes at BVH_BINDING_NODES and their
// leaf-ordered triangles at BVH_BINDING_TRIANGLES, one after another, and here:
VKP_CONST uint BVH_BINDING_INSTANCES = 8;  // usamplerBuffer, RGBA32UI, INST_TEXELS per instance
VKP_CONST uint BVH_BINDING_TOP = 9;        // usamplerBuffer: the top-level nodes (node format)

VKP_CONST uint BVH_NODE_TEXELS = 8u;
VKP_CONST uint BVH_TRI_TEXELS = 3u;
VKP_CONST uint BVH_WIDTH = 4u;
VKP_CONST uint BVH_MAX_LEAF = 4u;  // triangles per leaf; the shader tests them unrolled
VKP_CONST uint BVH_EMPTY = 0xffffffffu;
VKP_CONST uint BVH_LEAF_BIT = 0x80000000u;
VKP_CONST uint BVH_LEAF_COUNT_SHIFT = 29u;
VKP_CONST uint BVH_LEAF_FIRST_MASK = 0x1fffffffu;

// The builder caps the depth of its binary tree at BVH_MAX_DEPTH2 (root at depth 0). The
// 4-wide tree takes grandchildren, so an internal node sits at 4-wide depth <= 19, and the
// traversal stack holds at most 3 entries per level above it plus the 3 it pushes:
// 3 * 20 = 60 <= BVH_STACK_SIZE. An overflow is impossible by construction (tested).
VKP_CONST uint BVH_MAX_DEPTH2 = 40u;
VKP_CONST uint BVH_STACK_SIZE = 60u;

// llvmpipe ends a shader invocation's loops after 65,535 iterations in total. The traversal
// is one loop (leaves are unrolled) that stops itself after max_iterations (at most this);
// an unfinished ray reports prim = HIT_RETRY and the engine casts it again by brute force.
VKP_CONST uint BVH_MAX_ITERATIONS = 60000u;
VKP_CONST int HIT_RETRY = -2;

// Pixels of MODE_FRAME go to workgroups in BVH_TILE x BVH_TILE tiles, so the rays of one
// workgroup are neighbours and traverse the same nodes.
VKP_CONST uint BVH_TILE = 8u;

// Screen-tile bins (pick_tiles.comp, engine/src/accel/tiles/): the frame is cut into
// bins of 2^bin_shift_x x 2^bin_shift_y pixels (push constants), row-major, tiles_x a row,
// each inside one BVH_TILE x BVH_TILE workgroup (the engine bins whole tiles). A bin's range names its entries, sorted by depth key; a bin with
// more than TILE_MAX_ENTRIES has the count TILE_OVERFLOW and its rays come back as
// HIT_RETRY (the engine casts them through the BVH). The cap keeps a bin's loop inside
// llvmpipe's iteration limit.
VKP_CONST uint TILE_MAX_ENTRIES = 49152u;
VKP_CONST uint TILE_OVERFLOW = 0xffffffffu;

// Box tests are made conservative by growing every child box, per ray, by
// BVH_MARGIN * max(scene_extent, |origin|_inf) * amplification in each axis. The watertight
// test reports a hit for a ray within a few ulps of those magnitudes of a triangle's edges,
// but near an acute corner the moved edge lines meet far out: the displacement grows like
// 1 / sin(smallest angle). A triangle's amplification is 2 / sin(its smallest angle)
// (>= 2), a subtree's the largest of its triangles', so the margin covers the rounding of
// the slab test and of the triangle test with room to spare, and a triangle the triangle
// test hits is never culled with its box.
VKP_CONST float BVH_MARGIN = 1.52587890625e-05f;  // 2^-16

// Two-level BVH (instancing; docs/architecture.md, "Two-level BVH (instances)"). The
// top-level tree is in the node format above, in world space, one instance a leaf (a leaf's
// first is the instance's slot in the instance table, which is in the top level's leaf
// order). An instance is INST_TEXELS texels:
//   texels 0..5:  the world matrix M, row-major 3x4, as 12 doubles (uvec2 halves, low
//                 word first: packDouble2x32)
//   texels 6..11: its inverse, the same way: local = Minv * (world, 1)
//   texel 12:     uint: the mesh's first node, its first triangle (both in the bound
//                 buffers), the instance's first_triangle (its triangle j reports
//                 first_triangle + j), the mesh's triangle count
//   texel 13:     float: the mesh's local extent E_l (max |local coordinate|), INST_C0,
//                 INST_C1, the instance's world extent E_i (max |world coordinate| of its
//                 world box)
// A triangle of an instance is tested by the flat path's own test, on world vertices
// computed in double in the host's operation order and rounded once to float:
//   w_r = float((M[r][0] x + M[r][1] y) + (M[r][2] z + M[r][3])),
// with the host's zero-area rule (an exactly zero float cross product never hits) applied
// to those. Only the culling runs in local space, on the ray Minv * (o, 1), Minv * (d, 0)
// computed in double and rounded once, with each child box grown by D * amplification:
//   D = BVH_MARGIN * max(E_l, |o_local|) + c1 * max(E_i, |o_world|) + c0,
// c1 = 4 s BVH_MARGIN |Minv|_inf and c0 = |Minv|_inf * eps_v, where s bounds
// sigma_max^2 / (sigma_min sigma_mid) of the 3x3 part A (the smaller of kappa^2, kappa =
// n(A) n(A^-1) with n the smaller of the Frobenius norm and sqrt(|A|_1 |A|_inf), and
// |A^T A|_inf^1.5 / |det A|; 1 for a rotation) and eps_v = 2^-23 E_i + the double
// rounding bounds how far a rounded world vertex lies from the exact image. The first term
// is the flat rule for the local slab test (and covers the rounding of the local ray); the
// second is the flat rule for the WORLD triangle test mapped into local space (a linear map
// shrinks a triangle's smallest sine by at most s, the vertex rounding by at most
// 1.32x); the third the world vertices' rounding. Where the rounding bound does not hold
// (eps_v above 1/32 of the image's smallest altitude) or the mesh has a triangle without
// area (whose image may get one), the instance is exhaustive: c0 = +inf and its top-level
// amplification +inf, so every ray that reaches it tests all its triangles. The engine
// refuses non-finite, singular and ill-conditioned matrices (kappa > 2^20).
VKP_CONST uint INST_TEXELS = 14u;

// A triangle window starts at triangle tri_base of the triangle buffer (texel
// tri_base * BVH_TRI_TEXELS); the traversal binds the whole buffer (tri_base = 0).
//
// A traversal dispatch (brute == 0) that misses writes only the prim of its Hit (-1); the
// engine fills in the rest of the miss record (t = +inf, a = b = 0) as it reads the hits
// back. A brute-force dispatch writes whole records (the chunks read them back).

// Per-dispatch parameters (push constants).
struct BvhDispatch {
  uint mode;            // MODE_*
  uint count;           // rays in this dispatch
  uint first;           // MODE_FRAME: index of the first pixel, row-major
  uint first_row;       // MODE_FRAME: the row of tile row 0
  uint tiles_x;         // MODE_FRAME: tiles per row, ceil(w / BVH_TILE)
  uint brute;           // 1: test triangles tri_begin .. tri_end instead of traversing
                        // (--accel brute, and the re-cast of HIT_RETRY rays)
  uint tri_begin;
  uint tri_end;
  uint init;            // brute: 1 for the first chunk (start from a miss)
  uint tri_base;        // index of the first triangle in the bound triangle window
  uint max_iterations;  // traversal loop limit, <= BVH_MAX_ITERATIONS
  float scene_extent;   // max |coordinate| of any triangle vertex in the BVH
  float root_amp;       // the largest amplification of any triangle in the BVH
  float scene_lo_x;     // the box of every triangle in the BVH (floats, not vec3s,
  float scene_lo_y;     // so the layout is the same for GLSL and C++)
  float scene_lo_z;
  float scene_hi_x;
  float scene_hi_y;
  float scene_hi_z;
  uint query;           // QUERY_*
  uint slots;           // Hit slots per ray in the hit buffer: 1, or QUERY_HITS' list length
  uint bin_shift_x;     // pick_tiles.comp: a bin is 2^bin_shift_x x 2^bin_shift_y pixels
  uint bin_shift_y;
  uint instance;        // pick_inst brute mode: the instance (table slot) whose triangles
                        // tri_begin .. tri_end (in the bound buffer) are cast
};

#ifdef __cplusplus
static_assert(sizeof(BvhDispatch) == 96);
}  // namespace vkpick::gpu
#endif

#endif  // VKPICK_SHARED_BVH_H
