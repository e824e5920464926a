// The BVH traversal of the pick shader (pick_bvh.comp), one for its three walks: the flat
// scene's tree, and an instanced scene's top level (world space, instances at the leaves)
// and each instance's bottom level (the mesh's tree in the instance's local space). Node
// format, margin and the two-level rules: shared/bvh.h.
//
// The pieces: the ray in the slab test's form (safe reciprocal, near planes), the box
// margin, the widened accepted interval, the scene-box test, a node's children entered and
// sorted nearest first, and the stack walk (shared/walk.glsl, once per kind of leaf). Every
// box test is conservative (pick_bvh.comp says why), so the walk only decides which
// triangles are tested; the answer is the triangle test's.
//
// GLSL only. The including shader declares, beyond what shared/cast.glsl needs, `steps`
// (the walk's loop iterations, both levels together) and defines walk_scene (declared
// below) after this #include: the walk from the scene's root.
#ifndef VKPICK_SHARED_TRAVERSE_GLSL
#define VKPICK_SHARED_TRAVERSE_GLSL

// A ray (o, d) in the form the slab test takes.
struct SlabRay {
  vec3 inv;   // 1 / d, with (nearly) zero components of d replaced (safe_inverse)
  vec3 ainv;  // |inv|
  vec3 oi;    // o * inv
  uint nx;    // texel of the near plane per axis: lo for a positive direction, hi for a
  uint ny;    // negative one (bvh.h: x 0/1, y 2/3, z 4/5)
  uint nz;
};

float max_abs(vec3 v) { return max(abs(v.x), max(abs(v.y), abs(v.z))); }

// 1 / d with direction components of (nearly) zero replaced by a tiny one of the same
// sign, so the reciprocal stays finite; over any distance inside the scene the ray moves by
// far less than the box margin. -0 counts as positive (d < 0 is false), as in the near
// plane's choice below.
vec3 safe_inverse(vec3 d) {
  float dmin = max_abs(d) * 9.094947e-13;  // 2^-40
  vec3 dd = vec3(abs(d.x) < dmin ? (d.x < 0.0 ? -dmin : dmin) : d.x,
                 abs(d.y) < dmin ? (d.y < 0.0 ? -dmin : dmin) : d.y,
                 abs(d.z) < dmin ? (d.z < 0.0 ? -dmin : dmin) : d.z);
  return 1.0 / dd;
}

SlabRay slab_ray(vec3 o, vec3 d) {
  SlabRay r;
  r.inv = safe_inverse(d);
  r.ainv = abs(r.inv);
  r.oi = o * r.inv;
  r.nx = d.x >= 0.0 ? 0u : 1u;
  r.ny = d.y >= 0.0 ? 2u : 3u;
  r.nz = d.z >= 0.0 ? 4u : 5u;
  return r;
}

// Whether no slab value of a box within `extent` of 0 overflows: a zero direction or
// extreme coordinates fail (also when NaN), and the ray is cast again by brute force.
bool slab_in_reach(SlabRay r, float extent) {
  return extent * max(r.ainv.x, max(r.ainv.y, r.ainv.z)) < 1.2676506e30;  // 2^100
}

// The per-ray box margin in world units for coordinates within `extent` (times each
// child's amplification, bvh.h). The slab planes of a box grown by g move by g * |inv| in t.
float slab_margin(float extent) {
  return max(extent, 7.888609e-31) * BVH_MARGIN;  // floor 2^-100: never a denormal
}

// The interval a hit may lie in, in t, widened by 2^-20 so rounding in in_range never culls
// a hit.
void widened_interval(float depth_scale, float lo, float hi, out float t_lo, out float t_hi) {
  t_lo = lo > 0.0 ? (lo / depth_scale) * (1.0 - 9.536743e-7) : 0.0;  // 1 - 2^-20
  t_hi = (hi / depth_scale) * (1.0 + 9.536743e-7);
}

// The scene box (push constants) with the root children's arithmetic: a child's box lies
// inside it and its margin is no larger, and every operation is monotonic, so a ray that
// misses it misses every child of the root. The margin is doubled: the added g * |inv| is
// at least 2^8 ulps of any slab value, so the implication survives a compiler fusing
// multiplies and adds differently here and in the node test. Most rays of a frame around
// one object miss this box, and leave before any texel fetch.
bool enters_scene_box(SlabRay r, float delta, float t_lo, float t_hi) {
  float g = 2.0 * delta * pc.root_amp;
  vec3 lo_plane = vec3(pc.scene_lo_x, pc.scene_lo_y, pc.scene_lo_z);
  vec3 hi_plane = vec3(pc.scene_hi_x, pc.scene_hi_y, pc.scene_hi_z);
  vec3 near_plane = vec3(r.nx == 0u ? lo_plane.x : hi_plane.x, r.ny == 2u ? lo_plane.y : hi_plane.y,
                         r.nz == 4u ? lo_plane.z : hi_plane.z);
  vec3 far_plane = vec3(r.nx == 0u ? hi_plane.x : lo_plane.x, r.ny == 2u ? hi_plane.y : lo_plane.y,
                        r.nz == 4u ? hi_plane.z : lo_plane.z);
  vec3 t_near = near_plane * r.inv - (r.oi + g * r.ainv);
  vec3 t_far = far_plane * r.inv - (r.oi - g * r.ainv);
  float enter = max(max(t_near.x, t_near.y), max(t_near.z, t_lo));
  float exit = min(min(t_far.x, t_far.y), min(t_far.z, min(cull_t, t_hi)));
  return enter <= exit;
}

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

// Texel `texel` of the node at `base` of `tree` as floats: one plane of its four children's
// boxes, or their amplifications (bvh.h).
vec4 plane(utextureBuffer tree, int base, uint texel) {
  return uintBitsToFloat(texelFetch(tree, base + int(texel)));
}

// The children of node `base` (its first texel) of `tree` whose boxes, grown by delta
// times their amplification, the ray enters within [t_lo, limit]: their entry distances
// and references, nearest first (BVH_EMPTY and +inf for the others). A box whose entry
// EQUALS limit is kept: an equal t with a lower index wins the tie.
void enter_children(utextureBuffer tree, int base, float delta, SlabRay r, float t_lo,
                    float limit, out float t0, out float t1, out float t2, out float t3,
                    out uint c0, out uint c1, out uint c2, out uint c3) {
  vec4 g = delta * plane(tree, base, 7u);
  vec4 t_near_x = plane(tree, base, r.nx) * r.inv.x - (r.oi.x + g * r.ainv.x);
  vec4 t_far_x = plane(tree, base, r.nx ^ 1u) * r.inv.x - (r.oi.x - g * r.ainv.x);
  vec4 t_near_y = plane(tree, base, r.ny) * r.inv.y - (r.oi.y + g * r.ainv.y);
  vec4 t_far_y = plane(tree, base, r.ny ^ 1u) * r.inv.y - (r.oi.y - g * r.ainv.y);
  vec4 t_near_z = plane(tree, base, r.nz) * r.inv.z - (r.oi.z + g * r.ainv.z);
  vec4 t_far_z = plane(tree, base, r.nz ^ 1u) * r.inv.z - (r.oi.z - g * r.ainv.z);
  vec4 t_enter = max(max(t_near_x, t_near_y), max(t_near_z, vec4(t_lo)));
  vec4 t_exit = min(min(t_far_x, t_far_y), min(t_far_z, vec4(limit)));
  bvec4 hit = lessThanEqual(t_enter, t_exit);
  uvec4 child = texelFetch(tree, base + 6);
  const float INF = uintBitsToFloat(0x7f800000u);
  t0 = hit.x ? t_enter.x : INF;
  t1 = hit.y ? t_enter.y : INF;
  t2 = hit.z ? t_enter.z : INF;
  t3 = hit.w ? t_enter.w : INF;
  c0 = hit.x ? child.x : BVH_EMPTY;
  c1 = hit.y ? child.y : BVH_EMPTY;
  c2 = hit.z ? child.z : BVH_EMPTY;
  c3 = hit.w ? child.w : BVH_EMPTY;
  // Sorting network for four: nearest first.
  order(t0, c0, t1, c1);
  order(t2, c2, t3, c3);
  order(t0, c0, t2, c2);
  order(t1, c1, t3, c3);
  order(t1, c1, t2, c2);
}

// What a leaf tells the walk (shared/walk.glsl): go on, or stop with the answer complete
// (true) or the ray given up (false, cast again by brute force).
const uint WALK_ON = 0u;
const uint WALK_ANSWERED = 1u;
const uint WALK_GAVE_UP = 2u;

// A leaf of a mesh's tree: triangles first .. first + count - 1 of the bound triangles.
uint leaf_triangles(uint first, uint count, vec3 o, vec3 d, float depth_scale, float lo, float hi,
                    float t_lo, float t_hi) {
  if (pc.query == QUERY_HITS) {
    // A loop, so the list's insertion is in the shader once (unrolled, its four copies
    // doubled llvmpipe's compile time); its iterations count against the budget.
    for (uint j = 0u; j < count; ++j) list_triangle(first + j, o, d, depth_scale, lo, hi);
    spent += count;
    return WALK_ON;
  }
  // Unrolled by hand: a loop here would count against llvmpipe's iteration limit.
  test_triangle(first, o, d, depth_scale, lo, hi);
  if (count > 1u) test_triangle(first + 1u, o, d, depth_scale, lo, hi);
  if (count > 2u) test_triangle(first + 2u, o, d, depth_scale, lo, hi);
  if (count > 3u) test_triangle(first + 3u, o, d, depth_scale, lo, hi);
  return answered() ? WALK_ANSWERED : WALK_ON;
}

// walk_mesh(tree, node_base, leaf_base, ...): a mesh's tree, nodes from node_base and
// triangles from leaf_base of the bound buffers.
#define WALK_NAME walk_mesh
#define WALK_LEAF leaf_triangles
#include "walk.glsl"

// The walk from the scene's root (defined by the including shader).
bool walk_scene(SlabRay r, float delta, vec3 o, vec3 d, float depth_scale, float lo, float hi,
                float t_lo, float t_hi);

// The ray (o, d) through the scene: the answer so far (cast.glsl) holds its answer after.
// Returns false when the traversal gave up (ran out of iterations, or the slab test would
// overflow): the ray must be cast again.
bool traverse(vec3 o, vec3 d, float depth_scale, float lo, float hi) {
  steps = 0u;
  SlabRay r = slab_ray(o, d);
  float extent = max(pc.scene_extent, max_abs(o));
  if (!slab_in_reach(r, extent)) return false;
  float delta = slab_margin(extent);
  float t_lo;
  float t_hi;
  widened_interval(depth_scale, lo, hi, t_lo, t_hi);
  if (!enters_scene_box(r, delta, t_lo, t_hi)) return true;
  return walk_scene(r, delta, o, d, depth_scale, lo, hi, t_lo, t_hi);
}

#endif  // VKPICK_SHARED_TRAVERSE_GLSL
